"""Barr's tapering, twisting and bending against finite differences and the sheet's laws."""

import numpy as np
import pytest

from animlib import deformation as dm
from animlib.testing import assert_array_close


def _fd_jacobian(func, points, h=1e-6):
    """Central-difference Jacobian J[i, a, b] = d func(points)[i, a] / d points[i, b]."""
    J = np.empty((len(points), 3, 3))
    for b in range(3):
        step = np.zeros(3)
        step[b] = h
        J[:, :, b] = (func(points + step) - func(points - step)) / (2 * h)
    return J


def _points(rng, n=500):
    return rng.uniform(-1.0, 1.0, size=(n, 3))


def r_profile(z):
    return 1.0 + 0.4 * np.sin(1.3 * z)


def dr_profile(z):
    return 0.4 * 1.3 * np.cos(1.3 * z)


def angle_profile(z):
    return 0.8 * z + 0.3 * z ** 2


def dangle_profile(z):
    return 0.8 + 0.6 * z


def test_taper_jacobian_matches_finite_differences():
    """The analytic tapering Jacobian equals central differences."""
    rng = np.random.default_rng(0)
    p = _points(rng)
    J = dm.taper_jacobian(p, r_profile, dr_profile)
    assert_array_close(J, _fd_jacobian(lambda q: dm.taper(q, r_profile), p), atol=1e-7)


def test_taper_det_is_r_squared():
    """Tapering x and y by r(z) has det J = r(z)^2."""
    rng = np.random.default_rng(1)
    p = _points(rng)
    J = dm.taper_jacobian(p, r_profile, dr_profile)
    assert_array_close(np.linalg.det(J), r_profile(p[:, 2]) ** 2, atol=1e-12)


def test_taper_without_derivative_uses_difference():
    """Omitting dr gives the analytic Jacobian up to the difference error."""
    rng = np.random.default_rng(2)
    p = _points(rng)
    assert_array_close(dm.taper_jacobian(p, r_profile), dm.taper_jacobian(p, r_profile, dr_profile),
                       atol=1e-8)


def test_twist_jacobian_matches_finite_differences_and_sheet():
    """The twisting Jacobian equals central differences (the sheet's matrix)."""
    rng = np.random.default_rng(3)
    p = _points(rng)
    J = dm.twist_jacobian(p, angle_profile, dangle_profile)
    assert_array_close(J, _fd_jacobian(lambda q: dm.twist(q, angle_profile), p), atol=1e-7)


def test_twist_det_is_one_and_radius_kept():
    """Twisting has det J = 1 and keeps every point's distance to the z axis."""
    rng = np.random.default_rng(4)
    p = _points(rng)
    out = dm.twist(p, angle_profile)
    assert_array_close(np.linalg.det(dm.twist_jacobian(p, angle_profile, dangle_profile)),
                       np.ones(len(p)), atol=1e-12)
    assert_array_close(np.hypot(out[:, 0], out[:, 1]), np.hypot(p[:, 0], p[:, 1]), atol=1e-12)


def test_constant_twist_is_a_rotation_about_z():
    """A constant angle is the rotation matrix about z."""
    rng = np.random.default_rng(5)
    p = _points(rng)
    a = 0.7
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    assert_array_close(dm.twist(p, a), p @ R.T, atol=1e-14)


@pytest.mark.parametrize("k", [1.7, -0.9, 1e-9])
def test_bend_jacobian_matches_finite_differences(k):
    """The bending Jacobian equals central differences inside and outside the region."""
    rng = np.random.default_rng(6)
    p = rng.uniform(-2.0, 2.0, size=(600, 3))
    y_min, y_max = -0.8, 1.1
    p = p[(np.abs(p[:, 1] - y_min) > 1e-3) & (np.abs(p[:, 1] - y_max) > 1e-3)]
    J = dm.bend_jacobian(p, k, 0.2, y_min, y_max)
    fd = _fd_jacobian(lambda q: dm.bend(q, k, 0.2, y_min, y_max), p)
    assert_array_close(J, fd, atol=1e-7)


def test_bend_keeps_centre_line_length():
    """The centre line z = 0 keeps its length (a polyline of 20,001 points)."""
    y = np.linspace(-3.0, 3.0, 20001)
    line = np.stack([np.zeros_like(y), y, np.zeros_like(y)], axis=1)
    out = dm.bend(line, 1.3, 0.4, -1.0, 2.0)
    length = np.sum(np.linalg.norm(np.diff(out, axis=0), axis=1))
    assert abs(length - 6.0) < 1e-7
    # and it really bends: the bent region's end turned by k (y_max - y0)
    tangent = out[-1] - out[-2]
    assert np.isclose(np.arctan2(tangent[2], tangent[1]), 1.3 * 1.6, atol=1e-6)


def test_bend_centre_line_is_an_arc_of_radius_one_over_k():
    """Inside the region the centre line lies on the circle about (y0, 1/k)."""
    k, y0 = 2.0, 0.1
    y = np.linspace(-0.5, 0.7, 50)
    line = np.stack([np.zeros_like(y), y, np.zeros_like(y)], axis=1)
    out = dm.bend(line, k, y0, -0.5, 0.7)
    dist = np.hypot(out[:, 1] - y0, out[:, 2] - 1 / k)
    assert_array_close(dist, np.full(len(y), 1 / k), atol=1e-12)


def test_zero_curvature_is_identity():
    """k = 0 (and tiny k) leave the points in place."""
    rng = np.random.default_rng(7)
    p = _points(rng)
    assert_array_close(dm.bend(p, 0.0, 0.0, -0.5, 0.5), p, atol=0)
    assert_array_close(dm.bend(p, 1e-12, 0.0, -0.5, 0.5), p, atol=1e-11)


def test_transformed_normals_stay_orthogonal_to_transformed_tangents():
    """n' = det(J) J^-T n satisfies (J t) . n' = det(J) (t . n) for every operator."""
    rng = np.random.default_rng(8)
    p = _points(rng, 300)
    n = rng.normal(size=(300, 3))
    t = np.cross(n, rng.normal(size=(300, 3)))
    for J in [dm.taper_jacobian(p, r_profile, dr_profile),
              dm.twist_jacobian(p, angle_profile, dangle_profile),
              dm.bend_jacobian(p, 1.2, 0.0, -0.5, 0.5)]:
        n2 = dm.transform_normals(n, J, normalize=False)
        t2 = np.einsum("nab,nb->na", J, t)
        assert_array_close(np.sum(t2 * n2, axis=1), np.zeros(300), atol=1e-12)
        expected = np.linalg.det(J)[:, None] * np.einsum("nba,nb->na", np.linalg.inv(J), n)
        assert_array_close(n2, expected, atol=1e-10)


def test_transformed_normals_match_deformed_mesh_normals():
    """Normals of a twisted sphere from n' agree with libigl's normals of the deformed mesh."""
    import igl

    V, F = dm.icosphere(4)
    out = dm.twist(V, lambda z: 0.9 * z)
    n0 = igl.per_vertex_normals(V, F)
    n1 = dm.transform_normals(n0, dm.twist_jacobian(V, lambda z: 0.9 * z, 0.9))
    ref = igl.per_vertex_normals(out, F)
    assert np.min(np.sum(n1 * ref, axis=1)) > 0.995


def test_profiles_as_values_per_point_equal_callables():
    """r, angle and their derivatives given as (N,) arrays of f(z_i) equal the callables."""
    rng = np.random.default_rng(9)
    p = _points(rng)
    z = p[:, 2]
    assert_array_close(dm.twist(p, angle_profile(z)), dm.twist(p, angle_profile), atol=0)
    assert_array_close(dm.twist_jacobian(p, angle_profile(z), dangle_profile(z)),
                       dm.twist_jacobian(p, angle_profile, dangle_profile), atol=0)
    assert_array_close(dm.taper_jacobian(p, r_profile(z), dr_profile),
                       dm.taper_jacobian(p, r_profile, dr_profile), atol=0)
    with pytest.raises(ValueError, match="`dangle`"):
        dm.twist_jacobian(p, angle_profile(z))
    with pytest.raises(ValueError, match="`angle`"):
        dm.twist(p, angle_profile(z)[:-1])


def test_barr_bad_input():
    """Bad shapes, non-callables, bad profiles and a reversed region are rejected by name."""
    with pytest.raises(ValueError, match="`points`"):
        dm.taper(np.zeros((4, 2)), 1.0)
    with pytest.raises(TypeError, match="`r`"):
        dm.taper(np.zeros((4, 3)), "wide")
    with pytest.raises(ValueError, match="`r` to return shape"):
        dm.taper(np.zeros((4, 3)), lambda z: np.zeros(3))
    with pytest.raises(ValueError, match="`angle` to give finite values"):
        dm.twist(np.ones((4, 3)), lambda z: np.full_like(z, np.nan))
    with pytest.raises(ValueError, match="`y_min` <= `y_max`"):
        dm.bend(np.zeros((4, 3)), 1.0, 0.0, 1.0, -1.0)
    with pytest.raises(ValueError, match="`curvature`"):
        dm.bend_jacobian(np.zeros((4, 3)), np.inf, 0.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="`jacobians`"):
        dm.transform_normals(np.zeros((4, 3)), np.zeros((3, 3, 3)))
