"""animlib.morphing.view (Seitz & Dyer view morphing) on a scene rendered by project code, cameras known."""

import numpy as np
import pytest

from animlib import morphing as mo
from animlib.morphing import view as vw
from animlib.testing import assert_array_close

SHAPE = (120, 160)


def _cameras():
    K = vw.intrinsics(140.0, SHAPE[1], SHAPE[0])
    c0_centre, c1_centre = np.array([-1.5, -5.0, 1.6]), np.array([1.8, -4.5, 1.2])
    camera_0 = vw.Camera(K, vw.look_at(c0_centre, [0.0, 0.5, 0.6]), c0_centre)
    camera_1 = vw.Camera(K, vw.look_at(c1_centre, [0.2, 0.8, 0.5]), c1_centre)
    return camera_0, camera_1


def _scene_points(rng, n=200):
    """Points on the box and the wall (all in front of both cameras)."""
    box = rng.uniform([-0.6, -0.4, 0.0], [0.4, -0.4, 1.0], size=(n // 2, 3))  # the box's front face
    wall = rng.uniform([-2.5, 2.0, 0.0], [2.5, 2.0, 2.0], size=(n - n // 2, 3))
    return np.vstack([box, wall])


def test_view_morph_points_land_on_the_interpolated_camera():
    """Prewarp + linear morph + postwarp = the projection by Pi_t, to far below 1 pixel, for every t."""
    rng = np.random.default_rng(41)
    camera_0, camera_1 = _cameras()
    X = _scene_points(rng)
    x0, x1 = vw.project(X, camera_0)[0], vw.project(X, camera_1)[0]
    for t in (0.0, 0.25, 0.5, 0.8, 1.0):
        camera_t = vw.interpolate_camera(camera_0, camera_1, t)
        truth = vw.project(X, camera_t)[0]
        morphed = vw.view_morph_points(x0, x1, camera_0, camera_1, t)
        assert np.abs(morphed - truth).max() < 1e-6
        plain = (1 - t) * x0 + t * x1
        if 0 < t < 1:
            assert np.abs(plain - truth).max() > 1.0  # plain morphing puts points elsewhere


def test_any_in_between_orientation_and_intrinsics():
    """With a given camera_t (other K_t, R_t, same interpolated centre) the points still match its projection."""
    rng = np.random.default_rng(42)
    camera_0, camera_1 = _cameras()
    X = _scene_points(rng)
    t = 0.4
    centre = (1 - t) * camera_0.C + t * camera_1.C
    camera_t = vw.Camera(vw.intrinsics(180.0, SHAPE[1], SHAPE[0]), vw.look_at(centre, [0.5, 1.0, 1.0]), centre)
    morphed = vw.view_morph_points(vw.project(X, camera_0)[0], vw.project(X, camera_1)[0], camera_0, camera_1, t,
                                   camera_t)
    assert np.abs(morphed - vw.project(X, camera_t)[0]).max() < 1e-6


def test_prewarp_makes_the_cameras_parallel():
    """After the prewarp corresponding points share their row: the epipolar lines are the image rows."""
    rng = np.random.default_rng(43)
    camera_0, camera_1 = _cameras()
    X = _scene_points(rng)
    pre_0, pre_1, _ = vw._homographies(camera_0, camera_1, camera_0)
    r0 = vw.apply_homography(pre_0, vw.project(X, camera_0)[0])
    r1 = vw.apply_homography(pre_1, vw.project(X, camera_1)[0])
    assert_array_close(r0[:, 1], r1[:, 1], atol=1e-8)
    assert np.abs(r0[:, 0] - r1[:, 0]).max() > 5.0  # the disparity is along the rows


def _bend(points):
    """RMS distance (pixels) of points from their best-fitting straight line."""
    centred = points - points.mean(axis=0)
    return np.linalg.svd(centred, compute_uv=False)[1] / np.sqrt(len(points))


def test_plain_morphing_bends_straight_lines():
    """Images of a straight 3D line: straight after view morphing, bent after plain point interpolation."""
    camera_0, camera_1 = _cameras()
    s = np.linspace(0, 1, 50)[:, None]
    bends_plain, bends_view = [], []
    for start, end in vw.scene_edges():
        X = start + s * (end - start)
        x0, x1 = vw.project(X, camera_0)[0], vw.project(X, camera_1)[0]
        bends_plain.append(_bend(0.5 * (x0 + x1)))
        bends_view.append(_bend(vw.view_morph_points(x0, x1, camera_0, camera_1, 0.5)))
    assert max(bends_view) < 1e-6
    assert max(bends_plain) > 0.5  # pixels (RMS distance from the best line)


def test_renderer_agrees_with_the_projection():
    """The ray-cast depth at a projected scene point equals that point's depth."""
    rng = np.random.default_rng(44)
    camera_0, _ = _cameras()
    image, depth = vw.render_scene(camera_0, SHAPE)
    assert image.shape == SHAPE + (3,) and np.all((image >= 0) & (image <= 1))
    # points exactly at pixel centres on the wall: cast through the pixel and intersect y = 2
    pixels = np.stack([rng.integers(20, 140, 50), rng.integers(5, 40, 50)], axis=1).astype(float)
    rays = np.c_[pixels, np.ones(50)] @ np.linalg.inv(camera_0.K).T @ camera_0.R
    scale = (2.0 - camera_0.C[1]) / rays[:, 1]
    X = camera_0.C + scale[:, None] * rays
    on_wall = (np.abs(X[:, 0]) < 2.9) & (X[:, 2] > 0.05) & (X[:, 2] < 2.4)
    projected, point_depth = vw.project(X[on_wall], camera_0)
    assert_array_close(projected, pixels[on_wall], atol=1e-8)
    rows, cols = pixels[on_wall, 1].astype(int), pixels[on_wall, 0].astype(int)
    visible = depth[rows, cols] < point_depth + 1e-6
    assert visible.mean() > 0.5
    assert_array_close(depth[rows, cols][visible], point_depth[visible], rtol=1e-9)


def test_view_morph_images_end_at_the_keyframes():
    """The image-level view morph at t = 0 reproduces image_0 where the prewarp keeps pixels inside."""
    camera_0, camera_1 = _cameras()
    image_0, _ = vw.render_scene(camera_0, SHAPE)
    image_1, _ = vw.render_scene(camera_1, SHAPE)
    edges = vw.scene_edges()
    lines_0 = np.stack([vw.project(edges[:, k], camera_0)[0] for k in range(2)], axis=1)
    lines_1 = np.stack([vw.project(edges[:, k], camera_1)[0] for k in range(2)], axis=1)
    out = vw.view_morph(image_0, image_1, lines_0, lines_1, camera_0, camera_1, 0.0, cval=-1.0)
    inside = np.all(out >= 0, axis=-1)
    inside[:2], inside[-2:], inside[:, :2], inside[:, -2:] = False, False, False, False
    assert inside.mean() > 0.5
    # two bilinear resamplings (prewarp and its inverse) blur a little: compare means of absolute error
    assert np.abs(out[inside] - image_0[inside]).mean() < 0.03


def test_bad_cameras_raise():
    """No baseline, malformed cameras and out-of-range t raise errors naming the argument."""
    camera_0, camera_1 = _cameras()
    with pytest.raises(ValueError, match="`camera_1.C` to differ from `camera_0.C`"):
        vw.view_morph_points([[0.0, 0.0]], [[1.0, 1.0]], camera_0, camera_0, 0.5)
    with pytest.raises(TypeError, match="`camera_0` to be a Camera"):
        vw.view_morph_points([[0.0, 0.0]], [[1.0, 1.0]], "camera", camera_1, 0.5)
    with pytest.raises(ValueError, match=r"`camera_0.K` to have shape \(3, 3\)"):
        vw.view_morph_points([[0.0, 0.0]], [[1.0, 1.0]], vw.Camera(np.eye(2), camera_0.R, camera_0.C), camera_1, 0.5)
    with pytest.raises(ValueError, match="`t` <= 1"):
        vw.view_morph_points([[0.0, 0.0]], [[1.0, 1.0]], camera_0, camera_1, 2.0)
    with pytest.raises(ValueError, match=r"`points_1` to have shape \(1, 2\)"):
        vw.view_morph_points([[0.0, 0.0]], [[1.0, 1.0], [2.0, 2.0]], camera_0, camera_1, 0.5)
    with pytest.raises(ValueError, match="`target` to differ from `centre`"):
        vw.look_at([0, 0, 0], [0, 0, 0])
    image = np.zeros(SHAPE + (3,))
    with pytest.raises(ValueError, match="`image_1` to have the same shape"):
        vw.view_morph(image, image[:-1], np.ones((1, 2, 2)) * [[0.0], [5.0]], np.ones((1, 2, 2)) * [[0.0], [5.0]],
                      camera_0, camera_1, 0.5)
    assert mo.view is vw
