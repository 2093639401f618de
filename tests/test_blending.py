"""animlib.blending against scipy.optimize (SLSQP), shapely and the laws of shape blending."""

import numpy as np
import pytest
import shapely
from scipy.optimize import minimize

from animlib import blending as bl
from animlib.testing import assert_array_close


def _star(rng, n, radius=1.0, wobble=0.4):
    """A random star-shaped, counter-clockwise polygon (simple by construction)."""
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    angles += np.linspace(0, 0.5 / n, n)  # no two angles equal
    r = radius * (1.0 + wobble * rng.random(n))
    return np.stack([r * np.cos(angles), r * np.sin(angles)], axis=1)


def _rotation(phi):
    return np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])


def _pair(rng, n=9):
    a = _star(rng, n)
    b = _star(rng, n, radius=1.5) @ _rotation(rng.uniform(-1, 1)).T + rng.normal(size=2)
    return a, b


# --------------------------------------------------------------------------
# measures and correspondence
# --------------------------------------------------------------------------

def test_polygon_area_matches_shapely():
    """Shoelace area equals shapely's (with the sign of the orientation)."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        p = _star(rng, 11)
        assert np.isclose(bl.polygon_area(p), shapely.Polygon(p).area)
        assert np.isclose(bl.polygon_area(p[::-1]), -shapely.Polygon(p).area)
    batch = np.stack([_star(rng, 7) for _ in range(4)])
    assert_array_close(bl.polygon_area(batch), np.array([bl.polygon_area(p) for p in batch]))


def test_self_intersections_agree_with_shapely():
    """The crossing detector says 'simple' exactly when shapely's LinearRing does."""
    rng = np.random.default_rng(2)
    for _ in range(200):
        p = rng.uniform(-1, 1, size=(int(rng.integers(4, 9)), 2))
        assert bl.is_simple(p) == shapely.LinearRing(p).is_simple
    assert bl.is_simple(_star(rng, 200))
    pairs = bl.self_intersections([[0, 0], [2, 0], [2, 2], [1, -1], [0, 2]])
    assert pairs.tolist() == [[0, 2], [0, 3]]


def test_self_intersections_blocks_equal_one_pass():
    """Blocked evaluation finds the same pairs as a single block."""
    rng = np.random.default_rng(3)
    p = rng.uniform(-1, 1, size=(40, 2))
    assert_array_close(bl.self_intersections(p, block=7), bl.self_intersections(p, block=1000))


def test_resample_polygon_equal_arc_length():
    """Resampled vertices lie on the boundary at equal arc-length steps."""
    rng = np.random.default_rng(4)
    p = _star(rng, 13)
    q = bl.resample_polygon(p, 101)
    assert q.shape == (101, 2)
    assert_array_close(q[0], p[0])
    ring = shapely.LinearRing(p)
    s = np.array([ring.project(shapely.Point(x)) for x in q])
    assert np.allclose(np.diff(s), ring.length / 101, rtol=1e-9)
    assert np.allclose([ring.distance(shapely.Point(x)) for x in q], 0, atol=1e-12)


def test_match_polygons_recovers_shift_and_direction():
    """A cyclically shifted, reversed copy is matched back with zero cost."""
    rng = np.random.default_rng(5)
    a = _star(rng, 30)
    for shift in (0, 7, 29):
        for reverse in (False, True):
            b = np.roll(a, -shift, axis=0)
            if reverse:
                b = b[::-1]
            match = bl.match_polygons(a, b + [3.0, -1.0], resample=False)
            assert match.reversed == reverse
            assert match.cost < 1e-20
            assert_array_close(match.polygon_b - [3.0, -1.0], match.polygon_a, atol=1e-12)


def test_match_polygons_cost_is_brute_force_minimum():
    """The FFT cost equals a direct evaluation and is the minimum over shifts."""
    rng = np.random.default_rng(6)
    a, b = _star(rng, 12), _star(rng, 17)
    match = bl.match_polygons(a, b, 20, allow_reverse=False)
    ra, rb = bl.resample_polygon(a, 20), bl.resample_polygon(b, 20)
    costs = [np.mean(np.sum(((ra - ra.mean(0)) - (np.roll(rb, -s, 0) - rb.mean(0))) ** 2, axis=1))
             for s in range(20)]
    assert match.shift == int(np.argmin(costs))
    assert np.isclose(match.cost, min(costs))


# --------------------------------------------------------------------------
# linear blending
# --------------------------------------------------------------------------

def test_linear_blend_shrinks_a_turning_shape_by_cos_squared():
    """Blending a shape with its copy turned by phi: linear area * cos^2(phi/2), intrinsic keeps it."""
    rng = np.random.default_rng(7)
    a = _star(rng, 15)
    a -= a.mean(axis=0)
    area = bl.polygon_area(a)
    for phi in (0.5, 2.0, 3.0):
        b = a @ _rotation(phi).T
        assert np.isclose(bl.polygon_area(bl.linear_blend(a, b, 0.5)), area * np.cos(phi / 2) ** 2)
        assert np.isclose(bl.polygon_area(bl.intrinsic_blend(a, b, 0.5)), area)
        turned = a @ _rotation(phi / 2).T
        assert_array_close(bl.intrinsic_blend(a, b, 0.5), turned - turned[0] + 0.5 * (a[0] + b[0]), atol=1e-12)


def test_linear_blend_batch_and_endpoints():
    """Array t gives the stack of scalar results; t = 0, 1 give the keyframes."""
    rng = np.random.default_rng(8)
    a, b = _pair(rng)
    ts = np.linspace(0, 1, 5)
    out = bl.linear_blend(a, b, ts)
    assert out.shape == (5, 9, 2)
    for k, t in enumerate(ts):
        assert_array_close(out[k], bl.linear_blend(a, b, t))
    assert_array_close(out[0], a)
    assert_array_close(out[-1], b)


def test_linear_blend_kinks_where_intrinsic_does_not():
    """Bending an arm by 300 degrees: linear in-betweens cross themselves and lose area, intrinsic ones do not."""
    a, b = bl.arm_polygon(0.0), bl.arm_polygon(np.radians(300))
    assert bl.is_simple(a) and bl.is_simple(b)
    ts = np.linspace(0.05, 0.95, 19)
    linear, intrinsic = bl.linear_blend(a, b, ts), bl.intrinsic_blend(a, b, ts)
    assert sum(not bl.is_simple(p) for p in linear) >= 3
    assert all(bl.is_simple(p) for p in intrinsic)
    keyframe_area = min(bl.polygon_area(a), bl.polygon_area(b))
    assert bl.polygon_area(linear).min() < 0.5 * keyframe_area
    assert bl.polygon_area(intrinsic).min() > 0.99 * keyframe_area


# --------------------------------------------------------------------------
# intrinsic blending: the laws
# --------------------------------------------------------------------------

def test_intrinsic_representation_round_trip():
    """Turtle description -> vertices gives the polygon back; angles sum to the winding."""
    rng = np.random.default_rng(9)
    p = _star(rng, 10) + [2.0, -3.0]
    alpha0, lengths, thetas = bl.intrinsic_representation(p)
    assert_array_close(bl.polygon_from_intrinsic(alpha0, lengths, thetas, p[0]), p, atol=1e-12)
    closing = bl.intrinsic_representation(np.roll(p, -1, axis=0))[2][-1]  # turn at P_0
    assert np.isclose(np.sum(thetas) + closing, 2 * np.pi)
    e0 = p[1] - p[0]
    assert np.isclose(alpha0, np.arctan2(e0[1], e0[0]))
    assert_array_close(lengths, np.linalg.norm(np.roll(p, -1, 0) - p, axis=1))


def test_intrinsic_blend_closes_to_round_off():
    """The tweaked edges sum to zero and the returned polygon has exactly those edges."""
    rng = np.random.default_rng(10)
    for _ in range(20):
        a, b = _pair(rng, int(rng.integers(4, 30)))
        t = rng.uniform(0, 1)
        tw = bl.edge_tweaks(a, b, t)
        lengths = tw.base_lengths + tw.tweaks
        gap = np.hypot(np.sum(lengths * np.cos(tw.alphas)), np.sum(lengths * np.sin(tw.alphas)))
        assert gap < 1e-13 * np.sum(lengths)
        p = bl.intrinsic_blend(a, b, t)
        edges = np.roll(p, -1, axis=0) - p
        assert_array_close(edges, lengths[:, None] * np.c_[np.cos(tw.alphas), np.sin(tw.alphas)], atol=1e-12)


def test_intrinsic_blend_endpoints_are_the_keyframes():
    """t = 0 and t = 1 give the keyframes (here exactly, not only up to a rigid motion)."""
    rng = np.random.default_rng(11)
    for _ in range(10):
        a, b = _pair(rng, 12)
        assert_array_close(bl.intrinsic_blend(a, b, 0.0), a, atol=1e-12)
        assert_array_close(bl.intrinsic_blend(a, b, 1.0), b, atol=1e-12)


def test_intrinsic_blend_commutes_with_rigid_motions():
    """Rotating and translating both keyframes rotates and translates every in-between."""
    rng = np.random.default_rng(12)
    a, b = _pair(rng, 14)
    ts = np.linspace(0, 1, 7)
    for _ in range(5):
        R = _rotation(rng.uniform(-np.pi, np.pi))
        c = rng.normal(size=2) * 5
        moved = bl.intrinsic_blend(a @ R.T + c, b @ R.T + c, ts)
        assert_array_close(moved, bl.intrinsic_blend(a, b, ts) @ R.T + c, atol=1e-11)


def test_intrinsic_blend_batch_equals_loop():
    """An array of t equals the stack of scalar calls."""
    rng = np.random.default_rng(13)
    a, b = _pair(rng, 8)
    ts = rng.uniform(0, 1, 6)
    assert_array_close(bl.intrinsic_blend(a, b, ts), np.stack([bl.intrinsic_blend(a, b, t) for t in ts]))
    tw = bl.edge_tweaks(a, b, ts)
    assert tw.tweaks.shape == (6, 8) and tw.multipliers.shape == (6, 2) and tw.length_scales.shape == (8,)


def test_tweaks_vanish_on_edges_of_equal_length():
    """S_i = 0 (to the L_tol floor, ~1e-8 relative) where L_Ai = L_Bi."""
    rng = np.random.default_rng(14)
    for _ in range(10):
        a = _star(rng, 12)
        b = a.copy()
        b[6:] = _star(rng, 12, radius=1.3)[6:]  # vertices 0..5 shared: edges 0..4 keep their lengths
        tw = bl.edge_tweaks(a, b, rng.uniform(0.2, 0.8))
        big = np.abs(tw.tweaks).max()
        assert big > 0
        assert np.all(np.abs(tw.tweaks[:5]) <= 1e-6 * big)


def _slsqp_tweaks(tw):
    """Minimise sum S_i^2 / L_ABi^2 under closure with scipy's SLSQP (independent of the closed form)."""
    c, s, base, w = np.cos(tw.alphas), np.sin(tw.alphas), tw.base_lengths, tw.length_scales**2
    scale = np.sqrt(w.max())
    result = minimize(
        lambda x: np.sum((x * scale) ** 2 / w),
        np.zeros_like(base),
        jac=lambda x: 2 * x * scale**2 / w,
        constraints=[{"type": "eq", "fun": lambda x: [np.sum((base + x * scale) * c), np.sum((base + x * scale) * s)],
                      "jac": lambda x: np.stack([c * scale, s * scale])}],
        method="SLSQP",
        options={"ftol": 1e-15, "maxiter": 500},
    )
    assert result.success, result.message
    return result.x * scale


def test_closed_form_equals_slsqp_minimiser():
    """The Lagrange closed form equals scipy.optimize's SLSQP minimiser of the same problem."""
    rng = np.random.default_rng(15)
    for _ in range(10):
        a, b = _pair(rng, int(rng.integers(5, 15)))
        tw = bl.edge_tweaks(a, b, rng.uniform(0.1, 0.9))
        numeric = _slsqp_tweaks(tw)
        assert_array_close(tw.tweaks, numeric, rtol=0, atol=1e-6 * np.abs(tw.tweaks).max())
        objective = np.sum(tw.tweaks**2 / tw.length_scales**2)
        assert objective <= np.sum(numeric**2 / tw.length_scales**2) * (1 + 1e-9)


def test_multipliers_solve_the_stationarity_conditions():
    """dPhi/dS_i = 2 S_i / L_AB^2 + lambda_1 cos a_i + lambda_2 sin a_i = 0 for every i, including i = 0."""
    rng = np.random.default_rng(16)
    a, b = _pair(rng, 10)
    tw = bl.edge_tweaks(a, b, 0.4)
    lam1, lam2 = tw.multipliers
    grad = 2 * tw.tweaks / tw.length_scales**2 + lam1 * np.cos(tw.alphas) + lam2 * np.sin(tw.alphas)
    assert np.abs(grad).max() < 1e-9 * np.abs(lam1 * np.cos(tw.alphas)).max()


def test_solve_edge_tweaks_is_the_core_of_edge_tweaks():
    """solve_edge_tweaks on edge_tweaks' own alphas and lengths returns its S_i and multipliers; batches broadcast."""
    rng = np.random.default_rng(17)
    a, b = _pair(rng, 11)
    ts = rng.uniform(0, 1, 4)
    tw = bl.edge_tweaks(a, b, ts)
    multipliers, tweaks = bl.solve_edge_tweaks(tw.alphas, tw.base_lengths, tw.length_scales)
    assert_array_close(tweaks, tw.tweaks)
    assert_array_close(multipliers, tw.multipliers)
    assert_array_close(bl.lagrange_multipliers(tw.alphas, tw.base_lengths, tw.length_scales), tw.multipliers)
    assert_array_close(bl.tweaks_from_multipliers(tw.alphas, tw.length_scales, tw.multipliers), tw.tweaks)
    pairs = bl.intrinsic_pairs(a)
    alpha0, lengths, thetas = bl.intrinsic_representation(a)
    assert_array_close(pairs, np.stack([np.r_[alpha0, thetas], lengths], axis=1))
    with pytest.raises(ValueError, match=r"`multipliers` to have shape \(\.\.\., 2\)"):
        bl.tweaks_from_multipliers(tw.alphas[0], tw.length_scales, [1.0])
    with pytest.raises(ValueError, match="`length_scales` > 0"):
        bl.solve_edge_tweaks(tw.alphas[0], tw.base_lengths[0], np.zeros(11))
    with pytest.raises(ValueError, match=r"`base_lengths` to have shape \(\.\.\., 11\)"):
        bl.solve_edge_tweaks(tw.alphas[0], np.ones(3), tw.length_scales)


def test_turning_angles_unwrapped_through_180():
    """+179 and -179 degree turns blend through 180 degrees, not through 0."""
    spike_a = np.array([[0, 0], [1, 0], [0.0, 0.0175]])
    spike_b = np.array([[0, 0], [1, 0], [0.0, -0.0175]])
    theta_a = bl.intrinsic_representation(spike_a)[2][0]
    theta_b = bl.intrinsic_representation(spike_b)[2][0]
    assert theta_a > np.radians(178) and theta_b < np.radians(-178)
    tw = bl.edge_tweaks(spike_a, spike_b, 0.25)
    turn = tw.alphas[1] - tw.alphas[0]
    assert np.isclose(turn, theta_a + 0.25 * (theta_b + 2 * np.pi - theta_a), atol=1e-12)
    assert turn > np.radians(179)  # through 0 it would be about 90 degrees


def test_short_edges_make_the_in_between_distort():
    """The sheet's weakness: flipping a 1%-sized tooth (keyframes 0.02 apart) ruins the in-between."""
    eps = 0.01

    def tooth(dx, tip):
        return np.array([[0, 0], [0.5 - eps, 0], [0.5 + dx, tip], [0.5 + eps, 0], [1, 0], [1, 1], [0, 1]], float)

    a, b = tooth(0.002, eps), tooth(-0.002, -eps)
    assert bl.is_simple(a) and bl.is_simple(b)
    assert np.abs(a - b).max() <= 2 * eps
    mid = bl.intrinsic_blend(a, b, 0.5)
    assert np.abs(mid - bl.linear_blend(a, b, 0.5)).max() > 1.0  # 100x the keyframes' difference
    # the same tip displacement (0.02) on a tooth ten times longer does no harm
    eps = 0.1
    a, b = tooth(0.002, eps), tooth(-0.002, eps - 0.02)
    assert np.abs(bl.intrinsic_blend(a, b, 0.5) - bl.linear_blend(a, b, 0.5)).max() < 0.02


# --------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------

def test_bad_input_raises_naming_the_argument():
    """Different counts, repeated vertices, bad shapes and bad t raise clear errors."""
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    pentagon = bl.resample_polygon(square, 5)
    for func in (bl.linear_blend, bl.intrinsic_blend, bl.edge_tweaks):
        with pytest.raises(ValueError, match="`polygon_b` to have the same number of vertices"):
            func(square, pentagon, 0.5)
        with pytest.raises(ValueError, match=r"`polygon_a` to have shape \(n, 2\)"):
            func(np.zeros((4, 3)), square, 0.5)
        with pytest.raises(ValueError, match="`polygon_a` to have at least 3 vertices"):
            func(square[:2], square[:2], 0.5)
        with pytest.raises(ValueError, match="`t` to be finite"):
            func(square, square, np.nan)
        with pytest.raises(ValueError, match=r"`t` to be a scalar or have shape \(T,\)"):
            func(square, square, np.zeros((2, 2)))
    repeated = np.array([[0, 0], [1, 0], [1, 0], [0, 1]], float)
    for func in (bl.intrinsic_blend, bl.edge_tweaks):
        with pytest.raises(ValueError, match="`polygon_b` to have no repeated consecutive vertices"):
            func(square, repeated, 0.5)
    with pytest.raises(ValueError, match="`polygon` to have no repeated"):
        bl.intrinsic_representation(np.vstack([square, square[:1]]))
    with pytest.raises(ValueError, match="`n` >= 3"):
        bl.resample_polygon(square, 2)
    with pytest.raises(ValueError, match="positive perimeter"):
        bl.resample_polygon(np.zeros((4, 2)), 5)
    with pytest.raises(TypeError, match="`polygon_a` to be a numeric array"):
        bl.match_polygons("abc", square)
    with pytest.raises(ValueError, match=r"`thetas` to have shape \(3,\)"):
        bl.polygon_from_intrinsic(0.0, [1, 1, 1, 1], [0.1, 0.2])
    with pytest.raises(ValueError, match=r"weighted edge direction of the in-between is parallel at `t` = 0.5"):
        bl.intrinsic_blend([[0, 0], [1, 0], [2, 0]], [[0, 0], [2, 0], [3, 0]], 0.5)
