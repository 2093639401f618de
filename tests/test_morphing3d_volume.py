"""animlib.morphing3d.volume: Lerios feature elements, the field warp, volume blending, ray casting.

Orientations are compared with SciPy's Slerp (an independent quaternion
slerp); the warp with the laws it must satisfy (a single pair is exactly its
affine map, identity at the ends), the blend with its endpoints, the ray
caster with empty and opaque media.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from animlib import morphing3d as m3
from animlib.testing import assert_array_close

BOX = ([-1.5] * 3, [1.5] * 3)


def _feature(rng, kind="box"):
    R = Rotation.random(random_state=rng.integers(1 << 30)).as_matrix()
    return m3.make_feature(kind, rng.normal(size=3), R.T, rng.uniform(0.5, 2.0, size=3))


def test_feature_transform_maps_frame_to_frame():
    """c_m -> c_f and c_m + s_m,k e_m,k -> c_f + s_f,k e_f,k; the inverse pair undoes it."""
    rng = np.random.default_rng(0)
    a, b = _feature(rng), _feature(rng)
    corners = a.centre + a.scales[:, None] * a.axes
    expected = b.centre + b.scales[:, None] * b.axes
    assert_array_close(m3.feature_transform(a.centre, a, b), b.centre, atol=1e-12)
    assert_array_close(m3.feature_transform(corners, a, b), expected, atol=1e-12)
    p = rng.normal(size=(100, 3))
    assert_array_close(m3.feature_transform(m3.feature_transform(p, a, b), b, a), p, atol=1e-12)


def test_point_features_translate_only():
    """A point feature moves points by c_f - c_m, whatever its axes and scales."""
    rng = np.random.default_rng(1)
    a, b = _feature(rng, "point"), _feature(rng, "point")
    p = rng.normal(size=(10, 3))
    assert_array_close(m3.feature_transform(p, a, b), p + b.centre - a.centre, atol=1e-12)


def test_interpolated_orientation_is_scipy_slerp():
    """The frame at t is SciPy's Slerp of the two frames; c and s are linear."""
    rng = np.random.default_rng(2)
    a, b = _feature(rng), _feature(rng)
    key = Rotation.from_matrix(np.stack([a.axes.T, b.axes.T]))
    for t in np.linspace(0, 1, 7):
        m = m3.interpolate_feature(a, b, t)
        assert_array_close(m.axes.T, Slerp([0, 1], key)(t).as_matrix(), atol=1e-9)
        assert_array_close(m.centre, (1 - t) * a.centre + t * b.centre)
        assert_array_close(m.scales, (1 - t) * a.scales + t * b.scales)


def test_feature_distance_matches_dense_sampling():
    """Distance to point, segment, rectangle and box equals the minimum over a dense sample of the element."""
    rng = np.random.default_rng(3)
    g = np.linspace(-0.5, 0.5, 26)
    for kind, n in m3.FEATURE_KINDS.items():
        f = _feature(rng, kind)
        u = np.stack(np.meshgrid(*([g if k < n else [0.0] for k in range(3)]), indexing="ij"), -1).reshape(-1, 3)
        samples = f.centre + (u * f.scales) @ f.axes
        p = f.centre + rng.normal(size=(30, 3)) * 2
        brute = np.min(np.linalg.norm(p[:, None] - samples[None], axis=-1), axis=1)
        assert np.all(m3.feature_distance(p, f) <= brute + 1e-12)
        assert_array_close(m3.feature_distance(p, f), brute, atol=0.05 * f.scales.max())


def test_single_pair_warp_is_its_affine_map():
    """With one pair, the weights cancel: the warp is the feature transform; identity at t = 0 and 1."""
    rng = np.random.default_rng(4)
    a, b = _feature(rng), _feature(rng)
    p = rng.normal(size=(200, 3))
    for t in (0.0, 0.4, 1.0):
        ps, pt = m3.warp_points(p, [a], [b], t)
        now = m3.interpolate_feature(a, b, t)
        assert_array_close(ps, m3.feature_transform(p, now, a), atol=1e-12)
        assert_array_close(pt, m3.feature_transform(p, now, b), atol=1e-12)
    assert_array_close(m3.warp_points(p, [a], [b], 0.0)[0], p, atol=1e-12)
    assert_array_close(m3.warp_points(p, [a], [b], 1.0)[1], p, atol=1e-12)


def test_warp_near_a_feature_follows_it():
    """Close to feature i (and far from the other) the warp approaches feature i's transform."""
    rng = np.random.default_rng(5)
    s = [m3.make_feature("point", [-1, 0, 0]), m3.make_feature("point", [1, 0, 0])]
    t = [m3.make_feature("point", [-1, 0.5, 0]), m3.make_feature("point", [1, -0.5, 0])]
    ps, _ = m3.warp_points(np.array([[-1.0, 0.5, 0.0]]), s, t, 1.0, a=1e-6, b=4)
    assert_array_close(ps, np.array([[-1.0, 0.0, 0.0]]), atol=1e-9)


def test_grid_warp_equals_point_warp():
    """The separable grid evaluation of the warp equals the pointwise one."""
    from animlib.morphing3d.volume import _warp_field

    rng = np.random.default_rng(6)
    vol = m3.Volume(np.zeros((9, 7, 5)), np.array([-1.0, -0.5, 0.0]), np.array([0.2, 0.15, 0.3]))
    fs = [_feature(rng, k) for k in ("point", "line", "box")]
    ft = [_feature(rng, k) for k in ("point", "line", "box")]
    grid = _warp_field(vol, fs, ft, 0.3, 0.05, 2.0)
    ps, pt = m3.warp_points(vol.coordinates(), fs, ft, 0.3)
    assert_array_close(np.moveaxis(grid[0], 0, -1), ps, atol=1e-12)
    assert_array_close(np.moveaxis(grid[1], 0, -1), pt, atol=1e-12)


def test_morph_endpoints_are_the_volumes():
    """At t = 0 the morph is the source and at t = 1 the target (density and colour)."""
    S = m3.voxelize_sdf(m3.sdf_sphere, *BOX, 24, color=(1.0, 0.0, 0.0))
    T = m3.voxelize_sdf(m3.sdf_torus, *BOX, 24, color=(0.0, 0.0, 1.0))
    rng = np.random.default_rng(7)
    fs, ft = [_feature(rng)], [_feature(rng)]
    assert_array_close(m3.morph_volumes(S, T, fs, ft, 0.0).density, S.density, atol=1e-9)
    end = m3.morph_volumes(S, T, fs, ft, 1.0)
    assert_array_close(end.density, T.density, atol=1e-9)
    assert_array_close(end.color, T.color, atol=1e-9)


def test_translated_sphere_morph_is_the_sphere_halfway():
    """Two spheres paired by a point feature: the in-between is the sphere at the midpoint."""
    shift = np.array([0.6, 0, 0])
    S = m3.voxelize_sdf(lambda x: m3.sdf_sphere(x, 0.5, -shift), *BOX, 41)
    T = m3.voxelize_sdf(lambda x: m3.sdf_sphere(x, 0.5, shift), *BOX, 41)
    mid = m3.voxelize_sdf(lambda x: m3.sdf_sphere(x, 0.5), *BOX, 41)
    M = m3.morph_volumes(S, T, [m3.make_feature("point", -shift)], [m3.make_feature("point", shift)], 0.5)
    assert_array_close(M.density, mid.density, atol=1e-9)


def test_voxelize_mesh_agrees_with_sdf():
    """libigl signed distance of a fine icosphere gives the same volume as the analytic sphere SDF."""
    V, F = m3.icosphere(4)
    a = m3.voxelize_mesh(V, F, *BOX, 20)
    b = m3.voxelize_sdf(m3.sdf_sphere, *BOX, 20)
    assert np.abs(a.density - b.density).max() < 0.05


def test_render_empty_and_opaque():
    """An empty volume shows the background; an opaque unshaded cube shows its colour."""
    empty = m3.Volume(np.zeros((16, 16, 16)), np.full(3, -1.0), np.full(3, 2 / 15))
    assert_array_close(m3.render_volume(empty, image_size=8, background=0.3), np.full((8, 8, 3), 0.3))
    cube = m3.Volume(np.ones((16, 16, 16)), np.full(3, -1.0), np.full(3, 2 / 15),
                     np.broadcast_to([0.2, 0.4, 0.6], (16, 16, 16, 3)).copy())
    image = m3.render_volume(cube, image_size=9, shading=False, azimuth=0.3, elevation=0.2)
    assert_array_close(image[4, 4], np.array([0.2, 0.4, 0.6]), atol=1e-9)


def test_render_is_viewpoint_and_light_dependent():
    """The same in-between rendered from two cameras, or with two lights, gives different images."""
    vol = m3.voxelize_sdf(m3.sdf_animal, *BOX, 24, color=(0.8, 0.6, 0.4))
    a = m3.render_volume(vol, image_size=24)
    b = m3.render_volume(vol, image_size=24, azimuth=1.2)
    c = m3.render_volume(vol, image_size=24, light=(-1.0, 0.5, -0.2))
    assert np.abs(a - b).max() > 0.1 and np.abs(a - c).max() > 0.1


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: m3.make_feature("sphere", [0, 0, 0]), r"`kind` to be one of"),
        (lambda: m3.make_feature("box", [0, 0, 0], np.diag([1.0, 1, -1])), r"`axes` to be a right-handed"),
        (lambda: m3.make_feature("box", [0, 0, 0], scales=[1, 0, 1]), r"`scales` > 0"),
        (lambda: m3.make_feature("box", [0, 0]), r"`centre` to have shape \(3,\)"),
        (lambda: m3.interpolate_feature(m3.make_feature("box", [0, 0, 0]), m3.make_feature("line", [0, 0, 0]), 0.5),
         r"features of one kind"),
        (lambda: m3.warp_points(np.zeros((1, 3)), [], [], 0.5), r"pair up"),
        (lambda: m3.warp_points(np.zeros((1, 3)), [1], [2], 0.5), r"`source_features\[0\]` to be a Feature"),
        (lambda: m3.morph_volumes(m3.Volume(np.zeros((4, 4, 4)), np.zeros(3), np.ones(3)),
                                  m3.Volume(np.zeros((5, 4, 4)), np.zeros(3), np.ones(3)),
                                  [m3.make_feature("point", [0, 0, 0])], [m3.make_feature("point", [0, 0, 0])], 0.5),
         r"same grid"),
        (lambda: m3.voxelize_sdf(m3.sdf_sphere, [0, 0, 0], [1, 1, 1], 1), r"`resolution` >= 2"),
        (lambda: m3.render_volume(np.zeros((4, 4, 4))), r"`volume` to be a Volume"),
        (lambda: m3.sample_volume(m3.Volume(np.zeros((4, 4, 4)), np.zeros(3), np.ones(3)), np.zeros((1, 3)), order=7),
         r"`order` <= 5"),
    ],
)
def test_bad_input(call, match):
    """Wrong input raises ValueError/TypeError naming the argument."""
    with pytest.raises((ValueError, TypeError), match=match):
        call()


def test_frame_transform_is_the_feature_transform():
    """The plain-array form equals feature_transform of the same frames, and refuses bad frames."""
    rng = np.random.default_rng(8)
    a, b = _feature(rng), _feature(rng)
    p = rng.normal(size=(20, 3))
    ours = m3.frame_transform(p, a.centre, a.axes, a.scales, b.centre, b.axes, b.scales)
    assert_array_close(ours, m3.feature_transform(p, a, b), atol=1e-12)
    with pytest.raises(ValueError, match="`axes_from` to be a right-handed"):
        m3.frame_transform(p, a.centre, 2 * a.axes, a.scales, b.centre, b.axes, b.scales)
