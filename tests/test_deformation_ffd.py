"""FFD (Sederberg & Parry 1986) against the laws: identity, affine precision, volume = integral of det J."""

from math import comb

import numpy as np
import pytest

from animlib import deformation as dm
from animlib.testing import assert_array_close


def _lattice(rng):
    origin = rng.normal(size=3)
    axes = np.diag([1.5, 0.8, 1.2]) + 0.2 * rng.normal(size=(3, 3))
    return origin, axes


def _inside(rng, origin, axes, n=2000):
    return origin + rng.uniform(size=(n, 3)) @ axes


@pytest.mark.parametrize("shape", [(2, 2, 2), (4, 4, 4), (3, 5, 2)])
def test_undisplaced_lattice_is_identity(shape):
    """The undisplaced lattice of any degree maps every point to itself (inside and outside)."""
    rng = np.random.default_rng(0)
    origin, axes = _lattice(rng)
    P = dm.lattice_control_points(origin, axes, shape)
    p = origin + rng.uniform(-0.5, 1.5, size=(3000, 3)) @ axes
    assert_array_close(dm.ffd(p, origin, axes, P), p, atol=1e-12)


def test_affinely_moved_lattice_gives_the_affine_map():
    """Moving every control point by x -> M x + c moves every point by the same affine map."""
    rng = np.random.default_rng(1)
    origin, axes = _lattice(rng)
    M, c = rng.normal(size=(3, 3)), rng.normal(size=3)
    P = dm.lattice_control_points(origin, axes, (4, 3, 5)) @ M.T + c
    p = _inside(rng, origin, axes)
    assert_array_close(dm.ffd(p, origin, axes, P), p @ M.T + c, atol=1e-12)
    J = dm.ffd_jacobian(p, origin, axes, P)
    assert_array_close(J, np.broadcast_to(M, J.shape), atol=1e-12)


def test_ffd_matches_direct_bernstein_sum():
    """The fast evaluation equals the triple Bernstein sum written out with binomials."""
    rng = np.random.default_rng(2)
    origin, axes = _lattice(rng)
    P = dm.lattice_control_points(origin, axes, (4, 3, 5)) + 0.2 * rng.normal(size=(4, 3, 5, 3))
    p = _inside(rng, origin, axes, 9000)          # more than one block of points
    stu = (p - origin) @ np.linalg.inv(axes)

    def basis(n, s):
        return np.stack([comb(n, i) * s ** i * (1 - s) ** (n - i) for i in range(n + 1)], axis=1)

    expected = np.einsum("ni,nj,nk,ijkd->nd", basis(3, stu[:, 0]), basis(2, stu[:, 1]),
                         basis(4, stu[:, 2]), P)
    assert_array_close(dm.ffd(p, origin, axes, P), expected, atol=1e-12)


def test_parameters_are_the_sheets_cross_product_formulas():
    """(s, t, u) equal Sederberg & Parry's (T x U).(X - X0) / (T x U).S etc."""
    rng = np.random.default_rng(3)
    origin, axes = _lattice(rng)
    S, T, U = axes
    p = _inside(rng, origin, axes)
    d = p - origin
    expected = np.stack([d @ np.cross(T, U) / np.cross(T, U).dot(S),
                         d @ np.cross(S, U) / np.cross(S, U).dot(T),
                         d @ np.cross(S, T) / np.cross(S, T).dot(U)], axis=1)
    assert_array_close(dm.ffd_parameters(p, origin, axes), expected, atol=1e-12)


def test_ffd_jacobian_matches_finite_differences():
    """The FFD Jacobian equals central differences of ffd."""
    rng = np.random.default_rng(4)
    origin, axes = _lattice(rng)
    P = dm.lattice_control_points(origin, axes, (3, 4, 3)) + 0.15 * rng.normal(size=(3, 4, 3, 3))
    p = _inside(rng, origin, axes, 200)
    J = dm.ffd_jacobian(p, origin, axes, P)
    h = 1e-6
    fd = np.stack([(dm.ffd(p + h * e, origin, axes, P) - dm.ffd(p - h * e, origin, axes, P)) / (2 * h)
                   for e in np.eye(3)], axis=2)
    assert_array_close(J, fd, atol=1e-7)


def test_volume_change_equals_integral_of_jacobian_determinant():
    """The deformed cube's mesh volume equals the Gauss-Legendre integral of det J over the cube."""
    rng = np.random.default_rng(5)
    origin, axes = np.zeros(3), np.eye(3)
    P = dm.lattice_control_points(origin, axes, (4, 4, 4)) + 0.08 * rng.normal(size=(4, 4, 4, 3))
    V, F = dm.bar_mesh((1.0, 1.0, 1.0), (40, 40, 40), center=(0.5, 0.5, 0.5))
    volume = dm.mesh_volume(dm.ffd(V, origin, axes, P), F)
    x, w = np.polynomial.legendre.leggauss(10)
    x, w = (x + 1) / 2, w / 2
    q = np.stack(np.meshgrid(x, x, x, indexing="ij"), -1).reshape(-1, 3)
    wq = np.einsum("i,j,k->ijk", w, w, w).ravel()
    integral = np.sum(wq * np.linalg.det(dm.ffd_jacobian(q, origin, axes, P)))
    assert abs(volume - integral) < 2e-4 * abs(integral)
    assert abs(integral - 1.0) > 1e-3                    # the lattice really changed the volume


def test_outside_modes():
    """Points outside: extrapolated by default, kept with outside='keep', refused with 'raise'."""
    rng = np.random.default_rng(6)
    origin, axes = np.zeros(3), np.eye(3)
    P = dm.lattice_control_points(origin, axes, (3, 3, 3))
    P[1, 1, 1] += 0.3
    p = np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5]])
    kept = dm.ffd(p, origin, axes, P, outside="keep")
    assert_array_close(kept[1], p[1], atol=0)
    assert not np.allclose(kept[0], p[0])
    with pytest.raises(ValueError, match="`points` inside the lattice"):
        dm.ffd(p, origin, axes, P, outside="raise")
    with pytest.raises(ValueError, match="`outside`"):
        dm.ffd(p, origin, axes, P, outside="clip")


def test_ffd_bad_input():
    """Degenerate lattices and wrong shapes are rejected by name."""
    P = dm.lattice_control_points(np.zeros(3), np.eye(3), (2, 2, 2))
    flat = np.array([[1.0, 0, 0], [0, 1.0, 0], [1.0, 1.0, 0]])
    with pytest.raises(ValueError, match="`axes`.*degenerate"):
        dm.ffd(np.zeros((3, 3)), np.zeros(3), flat, P)
    with pytest.raises(ValueError, match="`control_points`"):
        dm.ffd(np.zeros((3, 3)), np.zeros(3), np.eye(3), np.zeros((1, 2, 2, 3)))
    with pytest.raises(ValueError, match="`control_points`"):
        dm.ffd(np.zeros((3, 3)), np.zeros(3), np.eye(3), np.zeros((2, 2, 3)))
    with pytest.raises(ValueError, match="`origin`"):
        dm.ffd(np.zeros((3, 3)), np.zeros(2), np.eye(3), P)
    with pytest.raises(ValueError, match="`points`"):
        dm.ffd(np.full((3, 3), np.nan), np.zeros(3), np.eye(3), P)
