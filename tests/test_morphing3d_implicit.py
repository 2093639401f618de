"""animlib.morphing3d.implicit: thin-plate splines against SciPy, variational implicit surfaces, 4D morphs.

Thin-plate interpolation is compared with scipy.interpolate.RBFInterpolator
(kernel="thin_plate_spline"), an independent implementation of the same
minimiser; the 3D and 4D fits are checked by the laws they must satisfy
(interpolation, rigid-motion equivariance, linear precision, topology of the
extracted surfaces).
"""

import numpy as np
import pytest
from scipy.interpolate import RBFInterpolator
from scipy.spatial.transform import Rotation

from animlib import morphing3d as m3
from animlib.testing import assert_array_close

BOX = ([-1.6] * 3, [1.6] * 3)


def _sphere_fit(n=200, radius=0.9):
    points, normals = m3.sphere_samples(n, radius)
    return points, normals, m3.variational_implicit(points, np.zeros(n), normals)


def test_thin_plate_matches_scipy():
    """thin_plate_2d equals SciPy's thin-plate RBFInterpolator to round-off."""
    rng = np.random.default_rng(0)
    points = rng.uniform(-2, 3, size=(80, 2))
    values = rng.normal(size=80)
    ours = m3.thin_plate_2d(points, values)
    theirs = RBFInterpolator(points, values, kernel="thin_plate_spline")
    x = rng.uniform(-4, 5, size=(2000, 2))
    scale = np.abs(theirs(x)).max()
    assert_array_close(ours(x), theirs(x), rtol=0, atol=1e-10 * scale)


def test_thin_plate_interpolates_and_keeps_planes():
    """f(c_i) = h_i, and data from a plane (zero bending energy) give that plane everywhere."""
    rng = np.random.default_rng(1)
    points = rng.normal(size=(30, 2))
    values = rng.normal(size=30)
    assert_array_close(m3.thin_plate_2d(points, values)(points), values, atol=1e-11)
    plane = m3.thin_plate_2d(points, 0.5 + points @ [2.0, -3.0])
    x = rng.normal(size=(500, 2)) * 3
    assert_array_close(plane(x), 0.5 + x @ [2.0, -3.0], atol=1e-9)


def test_thin_plate_batch_shape_and_chunks():
    """Leading batch dimensions are kept, and the chunk size does not change the values."""
    rng = np.random.default_rng(2)
    f = m3.thin_plate_2d(rng.normal(size=(20, 2)), rng.normal(size=20))
    x = rng.normal(size=(4, 5, 2))
    assert f(x).shape == (4, 5)
    assert_array_close(f(x, chunk=3), np.array([[f(p) for p in row] for row in x]), atol=1e-12)


@pytest.mark.parametrize("kernel", ["cubic", "thin_plate"])
def test_gradient_matches_finite_differences(kernel):
    """RBFInterpolant.gradient agrees with central differences."""
    rng = np.random.default_rng(3)
    d = 3 if kernel == "cubic" else 2
    f = m3.fit_rbf(rng.normal(size=(40, d)), rng.normal(size=40), kernel)
    x = rng.normal(size=(10, d))
    eps = 1e-6
    fd = np.stack([(f(x + eps * e) - f(x - eps * e)) / (2 * eps) for e in np.eye(d)], axis=-1)
    assert_array_close(f.gradient(x), fd, atol=1e-6)


def test_variational_implicit_interpolates_constraints():
    """Zero on the boundary constraints, +offset at the normal constraints, negative inside."""
    points, normals, f = _sphere_fit()
    offset = 0.01 * np.linalg.norm(np.ptp(points, axis=0))
    assert_array_close(f(points), np.zeros(len(points)), atol=1e-10)
    assert_array_close(f(points + offset * normals), np.full(len(points), offset), atol=1e-10)
    assert f(np.zeros(3)) < 0 < f(np.array([2.0, 0, 0]))


def test_variational_implicit_both_sides():
    """side='both' adds inside points with value -offset."""
    points, normals = m3.sphere_samples(100)
    f = m3.variational_implicit(points, np.zeros(100), normals, offset=0.05, side="both")
    assert_array_close(f(points - 0.05 * normals), np.full(100, -0.05), atol=1e-10)
    assert len(f.centres) == 300


def test_variational_implicit_is_rigid_motion_equivariant():
    """Fitting rotated and shifted constraints gives the rotated and shifted function."""
    rng = np.random.default_rng(4)
    points, normals = m3.sphere_samples(120)
    points = points * [1.0, 0.7, 0.5]
    R = Rotation.random(random_state=5).as_matrix()
    shift = rng.normal(size=3)
    f = m3.variational_implicit(points, np.zeros(120), normals, offset=0.02)
    g = m3.variational_implicit(points @ R.T + shift, np.zeros(120), normals @ R.T, offset=0.02)
    x = rng.normal(size=(300, 3))
    assert_array_close(g(x @ R.T + shift), f(x), atol=1e-9)


def test_cubic_fit_reproduces_linear_functions():
    """r^3 + linear polynomial reproduces affine data exactly in 3D and 4D."""
    rng = np.random.default_rng(6)
    for d in (3, 4):
        points = rng.normal(size=(50, d))
        coeffs = rng.normal(size=d)
        f = m3.fit_rbf(points, 1.0 + points @ coeffs, "cubic")
        x = rng.normal(size=(100, d))
        assert_array_close(f(x), 1.0 + x @ coeffs, atol=1e-9)


def test_coincident_points_are_refused_with_indices():
    """Coincident constraints raise a ValueError naming both indices."""
    points = np.array([[0.0, 0], [1, 0], [0, 1], [1, 0], [0.5, 0.5]])
    with pytest.raises(ValueError, match=r"constraint points 1 and 3 coincide \("):
        m3.thin_plate_2d(points, [0.0, 1.0, 2.0, 1.0, 3.0])


def test_contradictory_values_are_refused():
    """Coincident points with different values are named as contradictory."""
    points = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 0]])
    with pytest.raises(ValueError, match=r"1 and 4 coincide with contradictory `values` 0.0 and 0.5"):
        m3.variational_implicit(points, [0.0, 0.0, 0.0, 0.0, 0.5])


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: m3.thin_plate_2d([[0, 0], [1, np.nan], [0, 1]], [0, 1, 2]), r"`points` to be finite"),
        (lambda: m3.thin_plate_2d([[0, 0], [1, 0], [0, 1]], [0, np.nan, 2]), r"`values` to be finite"),
        (lambda: m3.thin_plate_2d([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [0, 1, 2]), r"`points` to have shape \(n, 2\)"),
        (lambda: m3.thin_plate_2d([[0, 0], [1, 0], [0, 1]], [0, 1]), r"`values` to have shape \(3,\)"),
        (lambda: m3.thin_plate_2d([[0, 0], [1, 1], [2, 2], [3, 3]], [0, 1, 2, 3]), r"lower-dimensional"),
        (lambda: m3.thin_plate_2d([[0, 0], [1, 0]], [0, 1]), r"at least 3 constraint points"),
        (lambda: m3.variational_implicit(np.eye(3).tolist() + [[1, 1, 1]], np.zeros(4), np.zeros((4, 3))),
         r"`normals` to be non-zero"),
        (lambda: m3.variational_implicit(np.eye(4)[:, :3], np.zeros(4), np.eye(4)[:, :3], offset=-1.0),
         r"`offset` > 0"),
        (lambda: m3.variational_implicit(np.eye(4)[:, :3], np.zeros(4), np.eye(4)[:, :3], side="up"),
         r"`side` to be"),
        (lambda: m3.fit_rbf(np.eye(4)[:, :3], np.zeros(4), kernel="gauss"), r"`kernel` to be one of"),
        (lambda: m3.blend_implicit(np.sin, np.cos, 1.5), r"`t` <= 1"),
        (lambda: m3.blend_implicit(1, np.cos, 0.5), r"`f` and `g` to be callables"),
        (lambda: m3.evaluate_grid(np.sin, [0, 0, 0], [1, 1, -1], 8), r"`upper` > `lower`"),
        (lambda: m3.evaluate_grid(np.sin, [0, 0, 0], [1, 1, 1], 8, coarse_stride=3), r"power of two"),
        (lambda: m3.implicit_morph_4d(np.eye(3), np.eye(3), np.eye(3), np.eye(3), time_scale=0), r"`time_scale` > 0"),
    ],
)
def test_bad_input(call, match):
    """Wrong input raises ValueError/TypeError naming the argument."""
    with pytest.raises((ValueError, TypeError), match=match):
        call()


def test_narrow_band_grid_matches_dense_grid():
    """Narrow-band evaluation: exact values where evaluated, the same signs and the same marching-cubes mesh."""
    from skimage.measure import marching_cubes

    P, N = m3.torus_samples(20, 8)
    f = m3.variational_implicit(P, np.zeros(len(P)), N)
    band, exact, _ = m3.evaluate_grid(f, *BOX, 41, coarse_stride=8)
    dense, all_exact, _ = m3.evaluate_grid(f, *BOX, 41, narrow_band=False)
    assert all_exact.all() and exact.mean() < 0.6
    assert_array_close(band[exact], dense[exact], atol=1e-12)
    assert np.array_equal(np.sign(band), np.sign(dense))
    Vb, Fb, _, _ = marching_cubes(band, 0.0)
    Vd, Fd, _, _ = marching_cubes(dense, 0.0)
    assert np.array_equal(Fb, Fd)
    assert_array_close(Vb, Vd, atol=1e-9)


def test_extract_surface_of_a_sphere():
    """Marching cubes of a sphere's fit: vertices near radius 0.9, closed, genus 0, outward."""
    _, _, f = _sphere_fit()
    V, F = m3.extract_surface(f, *BOX, 33)
    assert_array_close(np.linalg.norm(V, axis=1), np.full(len(V), 0.9), atol=0.01)
    assert m3.euler_characteristic(V, F) == 2
    normal = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    assert np.all(np.einsum("ij,ij->i", normal, V[F].mean(1)) > 0)
    with pytest.raises(ValueError, match="cross the grid"):
        m3.extract_surface(lambda x: np.ones(x.shape[:-1]), *BOX, 9)


def test_blend_is_the_sheets_formula():
    """(1 - t) f + t g, equal to f at t = 0 and to g at t = 1."""
    rng = np.random.default_rng(7)
    x = rng.normal(size=(50, 3))
    f, g = m3.sdf_sphere, m3.sdf_torus
    assert_array_close(m3.blend_implicit(f, g, 0.0)(x), f(x))
    assert_array_close(m3.blend_implicit(f, g, 1.0)(x), g(x))
    assert_array_close(m3.blend_implicit(f, g, 0.3)(x), 0.7 * f(x) + 0.3 * g(x))


def test_4d_morph_sphere_to_torus_changes_topology():
    """Turk & O'Brien's 4D fit: the shapes at t = 0 and 1, genus 0 then genus 1."""
    P, N = m3.sphere_samples(150, 0.9)
    Q, M = m3.torus_samples(18, 8, 1.0, 0.4)
    F = m3.implicit_morph_4d(P, N, Q, M)
    assert_array_close(F(P, 0.0), np.zeros(len(P)), atol=1e-10)
    assert_array_close(F(Q, 1.0), np.zeros(len(Q)), atol=1e-10)
    chi = [m3.euler_characteristic(*m3.extract_surface(F.at(t), *BOX, 33)) for t in (0.0, 1.0)]
    assert chi == [2, 0]


def test_extract_surface_of_a_density_faces_outward():
    """inside_above=True (a density, inside > level) still gives outward triangles."""
    g = np.linspace(-1.5, 1.5, 25)
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1)
    density = np.clip(0.5 - m3.sdf_sphere(x) / 0.2, 0, 1)
    V, F = m3.extract_surface(density, [-1.5] * 3, [1.5] * 3, None, level=0.5, inside_above=True)
    normal = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    assert np.all(np.einsum("ij,ij->i", normal, V[F].mean(1)) > 0)


def test_thin_plate_values_is_fit_then_evaluate():
    """thin_plate_values(points, values, x) == thin_plate_2d(points, values)(x)."""
    rng = np.random.default_rng(9)
    points, values, x = rng.normal(size=(12, 2)), rng.normal(size=12), rng.normal(size=(3, 4, 2))
    assert_array_close(m3.thin_plate_values(points, values, x), m3.thin_plate_2d(points, values)(x))


def test_narrow_band_on_a_4d_slice_during_the_topology_change():
    """Near the change of topology (the hole opening) the narrow band still gives the dense grid's signs."""
    P, N = m3.sphere_samples(100, 0.9)
    Q, M = m3.torus_samples(16, 8, 1.0, 0.4)
    F = m3.implicit_morph_4d(P, N, Q, M)
    for t in (0.5, 0.6):
        band, _, _ = m3.evaluate_grid(F.at(t), *BOX, 33)
        dense, _, _ = m3.evaluate_grid(F.at(t), *BOX, 33, narrow_band=False)
        assert np.array_equal(np.sign(band), np.sign(dense))
