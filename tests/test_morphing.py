"""animlib.morphing (warps, line pairs, meshes) against scikit-image, SciPy and the sheet's formulas."""

import numpy as np
import pytest
from scipy import ndimage
from skimage import data, transform

from animlib import morphing as mo
from animlib.testing import assert_array_close


def _lines(rng, k, low=40.0, high=200.0):
    p = rng.uniform(low, high, size=(k, 2))
    q = p + rng.uniform(20, 60, size=(k, 1)) * np.stack([np.cos(th := rng.uniform(0, 2 * np.pi, k)),
                                                           np.sin(th)], axis=1)
    return np.stack([p, q], axis=1)


def _rigid(lines, phi, shift, scale=1.0):
    R = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    return scale * lines @ R.T + shift, R


def _small_image():
    return data.astronaut()[::4, ::4] / 255.0  # 128 x 128 x 3, shipped with scikit-image


# --------------------------------------------------------------------------
# the sheet's point mapping
# --------------------------------------------------------------------------

def test_one_pair_equals_the_sheet_formulas():
    """One pair: X' = P' + u (Q' - P') + v Perp(Q' - P') / |Q' - P'| with the sheet's u, v (loop reference)."""
    rng = np.random.default_rng(21)
    src, dst = _lines(rng, 1), _lines(rng, 1)
    points = rng.uniform(0, 256, size=(50, 2))
    expected = []
    for x in points:  # the sheet's formulas, one point at a time
        P, Q = src[0]
        P2, Q2 = dst[0]
        perp = lambda w: np.array([-w[1], w[0]])  # noqa: E731
        u = np.dot(x - P, Q - P) / np.dot(Q - P, Q - P)
        v = np.dot(x - P, perp(Q - P)) / np.linalg.norm(Q - P)
        expected.append(P2 + u * (Q2 - P2) + v * perp(Q2 - P2) / np.linalg.norm(Q2 - P2))
    assert_array_close(mo.beier_neely_map(points, src, dst), np.array(expected), rtol=1e-10, atol=1e-9)
    u, v = mo.line_coordinates(points, src)
    assert u.shape == v.shape == (50, 1)
    assert_array_close(mo.line_pair_map(points, src[0], dst[0]), np.array(expected), rtol=1e-10, atol=1e-9)


def test_many_pairs_equal_a_loop_over_the_paper_weights():
    """Several pairs: X + sum w D / sum w with w = (len^p / (a + dist))^b, against a plain loop."""
    rng = np.random.default_rng(22)
    src = _lines(rng, 6)
    dst = src + rng.normal(0, 8, size=src.shape)
    points = rng.uniform(0, 256, size=(40, 2))
    a, b, p = 0.7, 1.3, 0.6
    expected = []
    for x in points:
        total_w, total_d = 0.0, np.zeros(2)
        for (P, Q), (P2, Q2) in zip(src, dst):
            d, d2 = Q - P, Q2 - P2
            u = np.dot(x - P, d) / np.dot(d, d)
            v = np.dot(x - P, [-d[1], d[0]]) / np.linalg.norm(d)
            xp = P2 + u * d2 + v * np.array([-d2[1], d2[0]]) / np.linalg.norm(d2)
            dist = abs(v) if 0 <= u <= 1 else min(np.linalg.norm(x - P), np.linalg.norm(x - Q))
            w = (np.linalg.norm(d) ** p / (a + dist)) ** b
            total_w += w
            total_d += w * (xp - x)
        expected.append(x + total_d / total_w)
    assert_array_close(mo.beier_neely_map(points, src, dst, a=a, b=b, p=p), np.array(expected), rtol=1e-10, atol=1e-9)


def test_identity_lines_give_the_identity_map_and_warp():
    """lines_to == lines_from maps every point to itself and leaves the image unchanged."""
    rng = np.random.default_rng(23)
    lines = _lines(rng, 5, 0, 120)
    points = rng.uniform(-20, 150, size=(500, 2))
    assert_array_close(mo.beier_neely_map(points, lines, lines), points, atol=1e-10)
    image = _small_image()
    assert_array_close(mo.beier_neely_warp(image, lines, lines), image, atol=1e-10)


def test_one_pair_reproduces_rigid_motions_exactly():
    """One line pair related by a rotation + translation maps the whole plane by that motion."""
    rng = np.random.default_rng(24)
    src = _lines(rng, 1)
    points = rng.uniform(-100, 400, size=(300, 2))
    for _ in range(5):
        phi, shift = rng.uniform(-np.pi, np.pi), rng.normal(0, 30, 2)
        dst, R = _rigid(src, phi, shift)
        reference = transform.EuclideanTransform(rotation=phi, translation=shift)
        assert_array_close(mo.beier_neely_map(points, src, dst), reference(points), atol=1e-9)
        # several lines all moved by the same motion: the weighted average is that motion too
        many = _lines(rng, 4)
        assert_array_close(mo.beier_neely_map(points, many, _rigid(many, phi, shift)[0]), reference(points), atol=1e-9)


def test_one_pair_scales_along_the_line_only():
    """A line scaled by s about P: u is kept (scaled along the line), v stays in pixels (the paper's remark)."""
    rng = np.random.default_rng(25)
    src = _lines(rng, 1)
    P, Q = src[0]
    s = 2.5
    dst = np.array([[P, P + s * (Q - P)]])
    points = rng.uniform(0, 256, size=(100, 2))
    mapped = mo.beier_neely_map(points, src, dst)
    d = (Q - P) / np.linalg.norm(Q - P)
    n = np.array([-d[1], d[0]])
    assert_array_close((mapped - P) @ d, s * ((points - P) @ d), rtol=1e-10, atol=1e-9)
    assert_array_close((mapped - P) @ n, (points - P) @ n, rtol=1e-10, atol=1e-9)
    # same direction and P, doubled length everywhere: a similarity only when the image is also scaled across
    sim = transform.SimilarityTransform(scale=s, translation=P - s * P)
    assert not np.allclose(mapped, sim(points))


def test_weights_pin_points_on_their_line():
    """With a -> 0 and large b, a point on line k follows line k's own mapping."""
    src = np.array([[[20.0, 20.0], [80.0, 20.0]], [[20.0, 150.0], [80.0, 200.0]]])
    dst = src + [[[5.0, 3.0]], [[-10.0, 8.0]]]
    on_first = src[0, 0] + np.linspace(0.1, 0.9, 7)[:, None] * (src[0, 1] - src[0, 0])
    mapped = mo.beier_neely_map(on_first, src, dst, a=1e-9, b=2.0, p=0.5)
    assert_array_close(mapped, on_first + [5.0, 3.0], atol=1e-6)


# --------------------------------------------------------------------------
# image warps
# --------------------------------------------------------------------------

def test_warp_matches_skimage_warp_for_a_rigid_pair():
    """One rigid line pair warps like skimage.transform.warp with the same Euclidean motion (bilinear)."""
    rng = np.random.default_rng(27)
    image = _small_image()
    src = _lines(rng, 1, 30, 90)
    phi, shift = 0.3, np.array([6.0, -4.0])
    dst, _ = _rigid(src, phi, shift)
    motion = transform.EuclideanTransform(rotation=phi, translation=shift)
    expected = transform.warp(image, motion.inverse, order=1, mode="edge")
    assert_array_close(mo.beier_neely_warp(image, src, dst), expected, atol=1e-9)
    fast = mo.beier_neely_warp(image, src, dst, dtype=np.float32)
    assert fast.dtype == np.float64 and np.abs(fast - expected).max() < 1e-3


def test_warp_moves_content_from_lines_from_to_lines_to():
    """A bright dot beside lines_from ends up beside lines_to (the documented direction)."""
    image = np.zeros((64, 64))
    image[20, 10] = 1.0  # (x, y) = (10, 20)
    src = np.array([[[10.0, 10.0], [10.0, 30.0]]])
    dst = src + [17.0, 5.0]
    out = mo.beier_neely_warp(image, src, dst)
    assert np.unravel_index(np.argmax(out), out.shape) == (25, 27)


def test_morph_endpoints_and_dissolve():
    """t = 0 gives image_0, t = 1 gives image_1; equal lines give the plain cross-dissolve."""
    rng = np.random.default_rng(28)
    image_0 = _small_image()
    image_1 = data.coffee()[::3, ::3][:128, :128] / 255.0
    lines_0, lines_1 = _lines(rng, 4, 10, 80), _lines(rng, 4, 10, 80)
    assert_array_close(mo.beier_neely_morph(image_0, image_1, lines_0, lines_1, 0.0), image_0, atol=1e-9)
    assert_array_close(mo.beier_neely_morph(image_0, image_1, lines_0, lines_1, 1.0), image_1, atol=1e-9)
    assert_array_close(mo.beier_neely_morph(image_0, image_1, lines_0, lines_0, 0.3),
                       mo.cross_dissolve(image_0, image_1, 0.3), atol=1e-9)
    stack = mo.cross_dissolve(image_0, image_1, np.array([0.0, 0.5, 1.0]))
    assert stack.shape == (3,) + image_0.shape
    assert_array_close(stack[1], 0.5 * (image_0 + image_1))


def test_morph_equals_the_two_warps_blended():
    """The frame is (1 - t) W_0 + t W_1 with both images warped to the in-between lines."""
    rng = np.random.default_rng(29)
    image_0, image_1 = _small_image(), _small_image()[::-1]
    lines_0 = _lines(rng, 3, 10, 80)
    lines_1 = lines_0 + rng.normal(0, 5, lines_0.shape)
    t = 0.4
    lines_t = (1 - t) * lines_0 + t * lines_1
    expected = (1 - t) * mo.beier_neely_warp(image_0, lines_0, lines_t) + t * mo.beier_neely_warp(image_1, lines_1, lines_t)
    assert_array_close(mo.beier_neely_morph(image_0, image_1, lines_0, lines_1, t), expected, atol=1e-9)


def test_warp_points_are_the_sheets_w0_w1():
    """W_0(P_0, t) = W_1(C_0(P_0), t): both images meet at the same in-between positions."""
    rng = np.random.default_rng(30)
    p0, p1 = rng.normal(size=(20, 2)), rng.normal(size=(20, 2))
    for t in (0.0, 0.3, 1.0):
        assert_array_close(mo.warp_points(p0, p1, t), mo.warp_points(p1, p0, t, source=1))
    assert_array_close(mo.warp_points(p0, p1, 0.0), p0)
    assert_array_close(mo.warp_points(p0, p1, 1.0), p1)


# --------------------------------------------------------------------------
# meshes
# --------------------------------------------------------------------------

def _distorted_mesh(rng, shape=(128, 128), rows=4, cols=5, amount=6.0):
    mesh = mo.regular_mesh(shape, rows, cols)
    mesh[1:-1, 1:-1] += rng.uniform(-amount, amount, size=mesh[1:-1, 1:-1].shape)
    return mesh


def test_mesh_inverse_solves_the_bilinear_map():
    """(u, v) from mesh_inverse reproduce the pixel, and forward(inverse) / inverse(forward) round-trip."""
    rng = np.random.default_rng(31)
    mesh = _distorted_mesh(rng)
    uv = np.stack([rng.uniform(0, 5, 400), rng.uniform(0, 4, 400)], axis=1)
    points = mo.mesh_points(mesh, uv)
    solved, inside = mo.mesh_inverse(mesh, points)
    assert inside.all()
    assert_array_close(solved, uv, atol=1e-8)
    outside, inside = mo.mesh_inverse(mesh, [[-30.0, 40.0], [60.0, 300.0]])
    assert not inside.any() and outside.shape == (2, 2)


def test_mesh_cell_is_the_bernstein_bilinear_patch():
    """On one cell the surface is sum_ij P_ij B_i(v) B_j(u) with degree-1 Bernstein B_0 = 1 - s, B_1 = s."""
    rng = np.random.default_rng(32)
    corners = np.array([[[0.0, 0.0], [10.0, 1.0]], [[1.0, 9.0], [12.0, 13.0]]])
    u, v = rng.uniform(0, 1, 50), rng.uniform(0, 1, 50)
    bern = lambda s: np.stack([1 - s, s])  # noqa: E731
    expected = np.einsum("in,jn,ijc->nc", bern(v), bern(u), corners)
    assert_array_close(mo.mesh_points(corners, np.stack([u, v], axis=1)), expected)


def test_affine_mesh_warp_matches_scipy_affine_transform():
    """Meshes related by an affine map warp the image exactly like scipy.ndimage.affine_transform."""
    image = _small_image()[..., 1]
    mesh_from = mo.regular_mesh(image.shape, 3, 3)
    A = np.array([[0.9, 0.1], [-0.05, 0.95]])
    c = np.array([5.0, 3.0])
    mesh_to = mesh_from @ A.T + c
    out = mo.mesh_warp(image, mesh_from, mesh_to, cval=-1.0)
    # output pixel X comes from A^-1 (X - c); scipy works in (row, col)
    inverse = np.linalg.inv(A)
    swap = np.array([[0, 1], [1, 0]])
    matrix = swap @ inverse @ swap
    offset = swap @ (-inverse @ c)
    expected = ndimage.affine_transform(image, matrix, offset=offset, order=1, mode="nearest")
    inside = out != -1.0
    assert inside.mean() > 0.8
    assert_array_close(out[inside], expected[inside], atol=1e-7)


def test_mesh_morph_endpoints_and_identity():
    """Identical meshes leave images in place; t = 0 and 1 give the keyframes."""
    rng = np.random.default_rng(33)
    image_s, image_d = _small_image(), _small_image()[:, ::-1]
    mesh = mo.regular_mesh(image_s.shape, 3, 4)
    assert_array_close(mo.mesh_warp(image_s, mesh, mesh), image_s, atol=1e-9)
    mesh_s, mesh_d = _distorted_mesh(rng, rows=3, cols=4), _distorted_mesh(rng, rows=3, cols=4)
    assert_array_close(mo.mesh_morph(image_s, image_d, mesh_s, mesh_d, 0.0), image_s, atol=1e-7)
    assert_array_close(mo.mesh_morph(image_s, image_d, mesh_s, mesh_d, 1.0), image_d, atol=1e-7)


# --------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------

def test_bad_input_raises_naming_the_argument():
    """Degenerate lines, line counts, image sizes, meshes and parameters raise clear errors."""
    image = np.zeros((16, 16))
    line = np.array([[[0.0, 0.0], [5.0, 0.0]]])
    degenerate = np.array([[[3.0, 3.0], [3.0, 3.0]]])
    with pytest.raises(ValueError, match="`lines_to` to have P != Q .* index 0"):
        mo.beier_neely_map([[1.0, 1.0]], line, degenerate)
    with pytest.raises(ValueError, match="`lines_from` to have P != Q"):
        mo.beier_neely_warp(image, degenerate, line)
    with pytest.raises(ValueError, match="`lines_to` to hold 1 lines"):
        mo.beier_neely_map([[1.0, 1.0]], line, np.concatenate([line, line]))
    with pytest.raises(ValueError, match=r"`lines_from` to have shape \(n, 2, 2\)"):
        mo.beier_neely_map([[1.0, 1.0]], np.zeros((2, 2)), line)
    with pytest.raises(ValueError, match=r"`points` to have shape \(n, 2\)"):
        mo.beier_neely_map(np.zeros((3, 3)), line, line)
    with pytest.raises(ValueError, match="`a` > 0"):
        mo.beier_neely_map([[1.0, 1.0]], line, line, a=0.0)
    with pytest.raises(ValueError, match="`p` <= 1"):
        mo.beier_neely_map([[1.0, 1.0]], line, line, p=2.0)
    with pytest.raises(ValueError, match="`image_1` to have the same shape as `image_0`"):
        mo.beier_neely_morph(image, np.zeros((16, 17)), line, line, 0.5)
    with pytest.raises(ValueError, match="`image_1` to have the same shape"):
        mo.cross_dissolve(image, np.zeros((15, 16)), 0.5)
    with pytest.raises(ValueError, match="`image_d` to have the same shape as `image_s`"):
        mo.mesh_morph(image, np.zeros((16, 17)), mo.regular_mesh(image.shape, 1, 1), mo.regular_mesh(image.shape, 1, 1), 0.5)
    with pytest.raises(ValueError, match=r"`image` to have shape \(H, W\) or \(H, W, C\)"):
        mo.beier_neely_warp(np.zeros(5), line, line)
    with pytest.raises(ValueError, match="`t` <= 1"):
        mo.beier_neely_morph(image, image, line, line, 1.5)
    folded = mo.regular_mesh(image.shape, 2, 2)
    folded[1, 1] = [20.0, 20.0]
    with pytest.raises(ValueError, match=r"`mesh_to` to have no folded or degenerate cells, got .* \(row, col\)"):
        mo.mesh_warp(image, mo.regular_mesh(image.shape, 2, 2), folded)
    with pytest.raises(ValueError, match="`mesh_to` to have the shape of `mesh_from`"):
        mo.mesh_warp(image, mo.regular_mesh(image.shape, 2, 2), mo.regular_mesh(image.shape, 2, 3))
    with pytest.raises(ValueError, match=r"`uv` in \[0, 2\] x \[0, 2\]"):
        mo.mesh_points(mo.regular_mesh(image.shape, 2, 2), [[3.0, 0.0]])
    with pytest.raises(ValueError, match="`source` to be 0 or 1"):
        mo.warp_points([[0.0, 0.0]], [[1.0, 1.0]], 0.5, source=2)
    lines = [[[0.0, 0.0], [3.0, 0.0]]]
    with pytest.raises(ValueError, match="`mode` to be one of"):
        mo.beier_neely_warp(np.zeros((4, 4)), lines, lines, mode="clamp")
    with pytest.raises(ValueError, match="`cval` to be finite"):
        mo.beier_neely_warp(np.zeros((4, 4)), lines, lines, cval=np.nan)
    with pytest.raises(ValueError, match="`dtype` to be numpy.float32 or numpy.float64, got int32"):
        mo.beier_neely_warp(np.zeros((4, 4)), lines, lines, dtype=np.int32)


def test_images_ship_with_scikit_image():
    """The chapter's photographs are files inside the scikit-image package: nothing is downloaded."""
    import pathlib

    import skimage.data

    folder = pathlib.Path(skimage.data.__file__).parent
    for name in ("astronaut.png", "chelsea.png", "coffee.png"):
        assert (folder / name).is_file(), name
    assert data.astronaut().shape == (512, 512, 3) and data.chelsea().shape == (300, 451, 3)
