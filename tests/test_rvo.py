"""Tests of animlib.rvo: velocity obstacles, RVO (2008) and ORCA (2011, RVO2)."""

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from animlib import rvo
from animlib.errors import OverlapWarning

EPS = 1e-5


# --------------------------------------------------------------- scalar RVO2 reference
def _det(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _lp1(lines, k, radius, opt, direction_opt):
    p, d = lines[k]
    dot = p @ d
    disc = dot**2 + radius**2 - p @ p
    if disc < 0:
        return None
    t_left, t_right = -dot - np.sqrt(disc), -dot + np.sqrt(disc)
    for i in range(k):
        pi, di = lines[i]
        den = _det(d, di)
        num = _det(di, p - pi)
        if abs(den) <= EPS:
            if num < 0:
                return None
            continue
        t = num / den
        if den >= 0:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return None
    if direction_opt:
        return p + (t_right if opt @ d > 0 else t_left) * d
    t = d @ (opt - p)
    return p + min(max(t, t_left), t_right) * d


def _lp2(lines, radius, opt, direction_opt):
    if direction_opt:
        result = opt * radius
    elif opt @ opt > radius**2:
        result = opt / np.linalg.norm(opt) * radius
    else:
        result = opt.copy()
    for i, (p, d) in enumerate(lines):
        if _det(d, p - result) > 0:
            new = _lp1(lines, i, radius, opt, direction_opt)
            if new is None:
                return i, result
            result = new
    return len(lines), result


def _lp3(lines, begin, radius, result):
    distance = 0.0
    for i in range(begin, len(lines)):
        pi, di = lines[i]
        if _det(di, pi - result) > distance:
            proj = []
            for j in range(i):
                pj, dj = lines[j]
                det = _det(di, dj)
                if abs(det) <= EPS:
                    if di @ dj > 0:
                        continue
                    point = 0.5 * (pi + pj)
                else:
                    point = pi + (_det(dj, pi - pj) / det) * di
                direction = dj - di
                proj.append((point, direction / np.linalg.norm(direction)))
            fail, new = _lp2(proj, radius, np.array([-di[1], di[0]]), True)
            if fail == len(proj):
                result = new
            distance = _det(di, pi - result)
    return result


def _solve_scalar(lines, pref, radius):
    fail, result = _lp2(lines, radius, pref, False)
    if fail < len(lines):
        result = _lp3(lines, fail, radius, result)
    return result, fail < len(lines)


def _orca_line_scalar(pa, va, ra, pb, vb, rb, tau, time_step):
    """One ORCA line of agent A for neighbour B, transcribed from RVO2's Agent.cpp."""
    rel_p, rel_v = pb - pa, va - vb
    dist_sq, comb = rel_p @ rel_p, ra + rb
    if dist_sq > comb**2:
        w = rel_v - rel_p / tau
        w_len_sq, dot1 = w @ w, w @ rel_p
        if dot1 < 0 and dot1**2 > comb**2 * w_len_sq:
            w_len = np.sqrt(w_len_sq)
            unit = w / w_len
            direction = np.array([unit[1], -unit[0]])
            u = (comb / tau - w_len) * unit
        else:
            leg = np.sqrt(dist_sq - comb**2)
            x, y = rel_p
            if _det(rel_p, w) > 0:
                direction = np.array([x * leg - y * comb, x * comb + y * leg]) / dist_sq
            else:
                direction = -np.array([x * leg + y * comb, -x * comb + y * leg]) / dist_sq
            u = (rel_v @ direction) * direction - rel_v
    else:
        w = rel_v - rel_p / time_step
        w_len = np.linalg.norm(w)
        unit = w / w_len
        direction = np.array([unit[1], -unit[0]])
        u = (comb / time_step - w_len) * unit
    return va + 0.5 * u, direction


def _random_lines(rng, n, k, spread):
    points = rng.normal(scale=spread, size=(n, k, 2))
    angles = rng.uniform(0, 2 * np.pi, (n, k))
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    counts = rng.integers(0, k + 1, n)
    mask = np.arange(k)[None, :] < counts[:, None]
    return points, directions, mask


# ----------------------------------------------------------------------------- tests
def test_batched_lp_equals_scalar_rvo2_loop():
    """The batched LP gives exactly RVO2's sequential linearProgram2/3 result per agent."""
    rng = np.random.default_rng(0)
    for spread in (0.5, 2.0, 4.0):
        points, directions, mask = _random_lines(rng, 300, 8, spread)
        pref = rng.normal(scale=2.0, size=(300, 2))
        result, infeasible = rvo.solve_orca_lp(points, directions, mask, pref, 2.0)
        for a in range(300):
            lines = [(points[a, j], directions[a, j]) for j in range(8) if mask[a, j]]
            expected, bad = _solve_scalar(lines, pref[a], 2.0)
            np.testing.assert_allclose(result[a], expected, atol=1e-10)
            assert infeasible[a] == bad


def _stacked_lines(points, directions, mask):
    """The LP kernels' layout: (4, k, n) line components and the (k, n) mask."""
    lines = np.ascontiguousarray(np.concatenate([points, directions], axis=-1).transpose(2, 1, 0))
    return lines, np.ascontiguousarray(mask.T)


def test_fast_lp3_equals_readable_reference_bit_for_bit():
    """The batched linearProgram3 (_lp3) returns exactly _lp3_reference's velocities."""
    rng = np.random.default_rng(11)
    compared = 0
    for spread in (1.0, 3.0, 6.0):
        points, directions, mask = _random_lines(rng, 400, 10, spread)
        lines, line_mask = _stacked_lines(points, directions, mask)
        pref = rng.normal(scale=2.0, size=(400, 2))
        radius = rng.uniform(0.5, 3.0, 400)
        x, y, fail = rvo._lp2(lines, line_mask, radius, pref[:, 0].copy(), pref[:, 1].copy(), False)
        bad = np.flatnonzero(fail < 10)
        sub = (lines[:, :, bad], line_mask[:, bad], fail[bad], radius[bad], x[bad], y[bad])
        fast, reference = rvo._lp3(*sub), rvo._lp3_reference(*sub)
        np.testing.assert_array_equal(fast[0], reference[0])
        np.testing.assert_array_equal(fast[1], reference[1])
        compared += bad.size
    assert compared > 100


def test_fast_lp3_equals_reference_in_the_circle_jam():
    """In RVO2's Circle jam (where linearProgram3 runs), the fast path equals the reference."""
    rng = np.random.default_rng(12)
    state, params = rvo.circle_scenario(100, radius=80.0)
    dt = rvo.CIRCLE_TIME_STEP
    calls = []
    for step in range(700):
        if step >= 500 and step % 10 == 0:
            idx, mask = rvo.find_neighbors(state.positions, params.neighbor_dist, params.max_neighbors)
            points, directions = rvo.orca_half_planes(state.positions, state.velocities, state.radii,
                                                      idx, mask, params.time_horizon, dt)
            lines, line_mask = _stacked_lines(points, directions, mask)
            pref = rvo.preferred_velocities(state.positions, state.goals, params.pref_speed)
            speed = np.full(100, params.max_speed)
            x, y, fail = rvo._lp2(lines, line_mask, speed, pref[:, 0].copy(), pref[:, 1].copy(), False)
            bad = np.flatnonzero(fail < line_mask.shape[0])
            if bad.size:
                sub = (lines[:, :, bad], line_mask[:, bad], fail[bad], speed[bad], x[bad], y[bad])
                fast, reference = rvo._lp3(*sub), rvo._lp3_reference(*sub)
                np.testing.assert_array_equal(np.stack(fast), np.stack(reference))
                calls.append(bad.size)
        state = rvo.orca_step(state, params, dt, rng=rng)
    assert len(calls) > 5


def test_lp_feasible_is_optimal_against_scipy():
    """Feasible programs: every half-plane holds, linprog agrees on feasibility, SLSQP on optimum."""
    rng = np.random.default_rng(1)
    points, directions, mask = _random_lines(rng, 60, 6, 1.0)
    pref = rng.normal(scale=2.0, size=(60, 2))
    vmax = 2.0
    result, infeasible = rvo.solve_orca_lp(points, directions, mask, pref, vmax)
    ang = np.linspace(0, 2 * np.pi, 256, endpoint=False)
    normals = np.column_stack([np.cos(ang), np.sin(ang)])
    checked = 0
    for a in range(60):
        p, d = points[a][mask[a]], directions[a][mask[a]]
        # det(d, p - v) <= 0  <=>  d_y v_x - d_x v_y <= d_y p_x - d_x p_y
        a_ub = np.column_stack([d[:, 1], -d[:, 0]])
        b_ub = d[:, 1] * p[:, 0] - d[:, 0] * p[:, 1]
        inner = linprog([0, 0], A_ub=np.vstack([a_ub, normals]),
                        b_ub=np.concatenate([b_ub, np.full(256, vmax * np.cos(np.pi / 256))]),
                        bounds=[(None, None)] * 2)
        outer = linprog([0, 0], A_ub=np.vstack([a_ub, normals]),
                        b_ub=np.concatenate([b_ub, np.full(256, vmax)]), bounds=[(None, None)] * 2)
        if inner.status == 0:
            assert not infeasible[a]
        if outer.status == 2:
            assert infeasible[a]
        if infeasible[a]:
            continue
        checked += 1
        assert np.all(a_ub @ result[a] <= b_ub + 1e-9)
        assert np.linalg.norm(result[a]) <= vmax + 1e-9
        cons = [{"type": "ineq", "fun": lambda v, A=a_ub, b=b_ub: b - A @ v},
                {"type": "ineq", "fun": lambda v: vmax**2 - v @ v}]
        best = minimize(lambda v, t=pref[a]: np.sum((v - t) ** 2), result[a] * 0.5,
                        constraints=cons, method="SLSQP", options={"ftol": 1e-12, "maxiter": 200})
        assert np.linalg.norm(result[a] - pref[a]) <= np.linalg.norm(best.x - pref[a]) + 1e-5
    assert checked > 20


def test_lp3_minimises_largest_violation():
    """Infeasible programs: the result minimises the largest half-plane violation (vs linprog)."""
    rng = np.random.default_rng(2)
    points, directions, mask = _random_lines(rng, 200, 6, 4.0)
    pref = rng.normal(size=(200, 2))
    result, infeasible = rvo.solve_orca_lp(points, directions, mask, pref, 2.0)
    ang = np.linspace(0, 2 * np.pi, 512, endpoint=False)
    normals = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(512)])
    tested = 0
    for a in np.flatnonzero(infeasible):
        p, d = points[a][mask[a]], directions[a][mask[a]]
        a_ub = np.column_stack([d[:, 1], -d[:, 0], -np.ones(len(d))])
        b_ub = d[:, 1] * p[:, 0] - d[:, 0] * p[:, 1]
        best = linprog([0, 0, 1], A_ub=np.vstack([a_ub, normals]),
                       b_ub=np.concatenate([b_ub, np.full(512, 2.0)]), bounds=[(None, None)] * 3)
        mine = np.max(rvo._det(d, p - result[a]))
        assert mine <= best.fun + 1e-3
        assert np.linalg.norm(result[a]) <= 2.0 + 1e-7
        tested += 1
    assert tested > 10


def test_orca_half_planes_are_reciprocal():
    """For a pair, the ORCA half-planes of A and B are mirror images: u_A = -u_B."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        positions = rng.normal(scale=4.0, size=(2, 2))
        velocities = rng.normal(size=(2, 2))
        radii = rng.uniform(0.3, 1.0, 2)
        pts, dirs = rvo.orca_half_planes(positions, velocities, radii, [[1], [0]],
                                         [[True], [True]], 5.0, 0.25)
        half_u_a = pts[0, 0] - velocities[0]
        half_u_b = pts[1, 0] - velocities[1]
        np.testing.assert_allclose(half_u_a, -half_u_b, atol=1e-12)
        np.testing.assert_allclose(dirs[0, 0], -dirs[1, 0], atol=1e-12)


def test_orca_half_planes_equal_rvo2_agent_formulas():
    """Batched lines equal a scalar transcription of RVO2's computeNewVelocity (all 3 cases)."""
    rng = np.random.default_rng(16)
    n, k = 60, 6
    positions = rng.uniform(-6.0, 6.0, (n, 2))
    velocities = rng.normal(scale=1.5, size=(n, 2))
    radii = rng.uniform(0.5, 1.5, n)
    idx, mask = rvo.find_neighbors(positions, 8.0, k)
    pts, dirs = rvo.orca_half_planes(positions, velocities, radii, idx, mask, 4.0, 0.25)
    cases = set()
    for a in range(n):
        for j in np.flatnonzero(mask[a]):
            b = idx[a, j]
            point, direction = _orca_line_scalar(positions[a], velocities[a], radii[a],
                                                 positions[b], velocities[b], radii[b], 4.0, 0.25)
            np.testing.assert_allclose(pts[a, j], point, atol=1e-10)
            np.testing.assert_allclose(dirs[a, j], direction, atol=1e-10)
            gap = np.linalg.norm(positions[b] - positions[a]) - radii[a] - radii[b]
            rel_p = positions[b] - positions[a]
            w = velocities[a] - velocities[b] - rel_p / 4.0
            on_circle = w @ rel_p < 0 and (w @ rel_p) ** 2 > (radii[a] + radii[b]) ** 2 * (w @ w)
            cases.add("collision" if gap < 0 else "circle" if on_circle else "leg")
    assert cases == {"collision", "circle", "leg"}


def test_circle_perturbation_is_rvo2s_small_random_offset():
    """Isolated agents move at v_pref plus an offset of length < pref_perturbation, seeded."""
    rng = np.random.default_rng(17)
    seed = int(rng.integers(1000))
    state, params = rvo.circle_scenario(8, radius=100.0)
    assert params.pref_perturbation == 1e-4
    pref = rvo.preferred_velocities(state.positions, state.goals, params.pref_speed)
    one = rvo.orca_step(state, params, rvo.CIRCLE_TIME_STEP, rng=seed).velocities
    offset = np.linalg.norm(one - pref, axis=1)
    assert np.all(offset < 1e-4) and np.all(offset > 0.0)
    np.testing.assert_array_equal(one, rvo.orca_step(state, params, rvo.CIRCLE_TIME_STEP, rng=seed).velocities)
    assert not np.array_equal(one, rvo.orca_step(state, params, rvo.CIRCLE_TIME_STEP, rng=seed + 1).velocities)
    plain = rvo.Params(pref_perturbation=0.0)
    np.testing.assert_allclose(rvo.orca_step(state, plain, rvo.CIRCLE_TIME_STEP).velocities, pref, atol=1e-15)


def test_rvo_membership_is_symmetric():
    """v is in RVO^A_B exactly when v_A + v_B - v is in RVO^B_A (apex (v_A+v_B)/2)."""
    rng = np.random.default_rng(4)
    pa, pb = rng.normal(scale=3.0, size=(2, 500, 2))
    va, vb = rng.normal(size=(2, 500, 2))
    combined = rng.uniform(0.5, 1.5, 500)
    v = rng.normal(scale=2.0, size=(500, 2))
    apex_ab, left_ab, right_ab = rvo.reciprocal_velocity_obstacle(pa, va, pb, vb, combined)
    apex_ba, left_ba, right_ba = rvo.reciprocal_velocity_obstacle(pb, vb, pa, va, combined)
    np.testing.assert_allclose(apex_ab, 0.5 * (va + vb))
    np.testing.assert_allclose(apex_ab, apex_ba)
    apart = np.hypot(*(pb - pa).T) > combined
    np.testing.assert_allclose(left_ab[apart], -left_ba[apart], atol=1e-12)
    np.testing.assert_allclose(right_ab[apart], -right_ba[apart], atol=1e-12)
    in_ab = rvo.in_velocity_obstacle(pa, pb, apex_ab, combined, v)
    in_ba = rvo.in_velocity_obstacle(pb, pa, apex_ba, combined, va + vb - v)
    np.testing.assert_array_equal(in_ab, in_ba)
    assert 0 < in_ab.sum() < 500


def test_velocity_obstacle_membership_matches_sampled_trajectories():
    """in_velocity_obstacle equals 'the discs touch at some t >= 0' checked on a fine time grid."""
    rng = np.random.default_rng(5)
    pa, pb = rng.normal(scale=3.0, size=(2, 400, 2))
    vb = rng.normal(size=(400, 2))
    v = rng.normal(scale=2.0, size=(400, 2))
    combined = rng.uniform(0.5, 1.5, 400)
    inside = rvo.in_velocity_obstacle(pa, pb, vb, combined, v)
    t = np.linspace(0, 60, 30001)
    gap = (pa - pb)[:, None, :] + t[None, :, None] * (v - vb)[:, None, :]
    touch = (np.hypot(gap[..., 0], gap[..., 1]) < combined[:, None]).any(axis=1)
    agree = inside == touch
    assert agree.mean() > 0.97  # disagreements only for grazing rays / collisions after t = 60


def test_time_to_collision_is_first_contact():
    """time_to_collision puts the discs exactly in contact, and never earlier."""
    rng = np.random.default_rng(6)
    b = rng.normal(scale=4.0, size=(300, 2))
    w = rng.normal(size=(300, 2))
    radius = rng.uniform(0.5, 1.0, 300)
    free = np.hypot(*b.T) > radius
    t = rvo.time_to_collision(b[free], w[free], radius[free])
    hit = np.isfinite(t)
    assert hit.any() and (~hit).any()
    contact = t[hit, None] * w[free][hit] - b[free][hit]
    np.testing.assert_allclose(np.hypot(*contact.T), radius[free][hit], rtol=1e-9)
    earlier = 0.999 * t[hit, None] * w[free][hit] - b[free][hit]
    assert np.all(np.hypot(*earlier.T) > radius[free][hit] * (1 - 1e-9))


def test_select_velocity_batch_equals_loop():
    """RVO velocity selection over a batch equals selecting agent by agent."""
    rng = np.random.default_rng(7)
    n, k, s = 12, 4, 30
    position = rng.normal(scale=3.0, size=(n, 2))
    velocity = rng.normal(size=(n, 2))
    radius = rng.uniform(0.3, 0.6, n)
    pref = rng.normal(size=(n, 2))
    nb_pos = position[:, None, :] + rng.normal(scale=2.0, size=(n, k, 2))
    nb_vel = rng.normal(size=(n, k, 2))
    nb_rad = rng.uniform(0.3, 0.6, (n, k))
    mask = rng.random((n, k)) < 0.8
    cands = rng.normal(size=(n, s, 2))
    batch = rvo.select_velocity(position, velocity, radius, pref, nb_pos, nb_vel, nb_rad, cands,
                                neighbor_mask=mask)
    for a in range(n):
        one = rvo.select_velocity(position[a], velocity[a], radius[a], pref[a], nb_pos[a][mask[a]],
                                  nb_vel[a][mask[a]], nb_rad[a][mask[a]], cands[a])
        np.testing.assert_allclose(batch[a], one)


def _ring_room_steps(n_agents, radius, agent_radius, pref_speed, dt):
    """Steps until the shrinking ring of n discs (spacing 2 pi R / n) has no room: R = n r / pi."""
    return int((radius - n_agents * agent_radius / np.pi) / (pref_speed * dt))


@pytest.mark.slow
def test_orca_circle_100_agents_arrive_and_overlap_only_where_a_half_plane_fails():
    """100-agent circle: all arrive; feasible agents satisfy their half-planes; no overlap
    while the ring has room; a new overlap only where a pair's own half-plane was violated."""
    rng = np.random.default_rng(8)
    state, params = rvo.circle_scenario(100, radius=80.0)
    dt = rvo.CIRCLE_TIME_STEP
    room = _ring_room_steps(100, 80.0, 1.5, params.pref_speed, dt)
    new_overlaps = 0
    for step in range(2500):
        seed = int(rng.integers(2**31))
        perturb = np.random.default_rng(seed)
        angle = perturb.random(100) * 2.0 * np.pi
        length = perturb.random(100) * params.pref_perturbation
        pref = rvo.preferred_velocities(state.positions, state.goals, params.pref_speed)
        pref += length[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
        idx, mask = rvo.find_neighbors(state.positions, params.neighbor_dist, params.max_neighbors)
        pts, dirs = rvo.orca_half_planes(state.positions, state.velocities, state.radii, idx, mask,
                                         params.time_horizon, dt)
        v, bad = rvo.solve_orca_lp(pts, dirs, mask, pref, params.max_speed)
        if step % 50 == 0:
            np.testing.assert_allclose(rvo.orca_step(state, params, dt, rng=seed).velocities, v)
        assert np.all(np.hypot(*v.T) <= params.max_speed + 1e-9)
        violation = np.where(mask, rvo._det(dirs, pts - v[:, None, :]), -np.inf)
        assert np.all(violation[~bad] <= 1e-9)
        nxt = rvo.State(state.positions + dt * v, v, state.goals, state.radii)
        if step < room:
            assert rvo.min_clearance(nxt.positions, nxt.radii) >= -1e-6
        before = {tuple(p) for p in rvo.overlapping_pairs(state.positions, state.radii)}
        for a, b in rvo.overlapping_pairs(nxt.positions, nxt.radii, tolerance=1e-6):
            if (a, b) in before:
                continue
            new_overlaps += 1
            col_a, col_b = np.flatnonzero(idx[a] == b), np.flatnonzero(idx[b] == a)
            mutual = mask[a, col_a].any() and mask[b, col_b].any()
            assert not mutual or violation[a, col_a].max() > 1e-9 or violation[b, col_b].max() > 1e-9
        state = nxt
        if rvo.goals_reached(state).all():
            break
    assert rvo.goals_reached(state).all()
    assert new_overlaps > 0   # the jam does produce overlaps (as in RVO2): the check ran


@pytest.mark.slow
def test_orca_default_circle_250_agents():
    """RVO2's Circle (250 agents, radius 200): everyone arrives, no overlap while the ring has room."""
    rng = np.random.default_rng(18)
    state, params = rvo.circle_scenario()
    run = rvo.simulate(rvo.orca_step, state, params, rvo.CIRCLE_TIME_STEP, 5000, until_goals=True,
                       rng=rng)
    last, clearances = run.final, run.observed
    assert rvo.goals_reached(last).all()
    room = _ring_room_steps(250, 200.0, 1.5, params.pref_speed, rvo.CIRCLE_TIME_STEP)
    assert clearances[:room + 1].min() >= -1e-6


def test_orca_two_rows_swap_without_overlap():
    """Two staggered rows walking through each other never overlap and all arrive."""
    rng = np.random.default_rng(9)
    left = np.column_stack([np.zeros(4), 3.0 * np.arange(4)]) + rng.uniform(-0.2, 0.2, (4, 2))
    right = np.column_stack([np.full(4, 20.0), 3.0 * np.arange(4) + 1.5])
    positions = np.concatenate([left, right])
    goals = positions + np.repeat([[20.0, 0.0], [-20.0, 0.0]], 4, axis=0)
    state = rvo.make_state(positions, goals, radii=1.0)
    run = rvo.simulate(rvo.orca_step, state, rvo.Params(), rvo.CIRCLE_TIME_STEP, 2000, until_goals=True)
    last, clear = run.final, run.observed
    assert clear.min() >= -1e-6
    assert rvo.goals_reached(last).all()


def test_overlapping_start_is_reported_and_separated():
    """Overlapping (even coincident) agents are warned about and pushed apart, not frozen."""
    rng = np.random.default_rng(10)
    positions = np.array([[0.0, 0.0], [1.0, 0.2], [1.0, 0.2], [20.0, 0.0]])
    positions[3] += rng.normal(scale=0.1, size=2)
    goals = positions + np.array([5.0, 0.0])
    with pytest.warns(OverlapWarning, match="overlap"):
        state = rvo.make_state(positions, goals, radii=1.0)
    params = rvo.Params()
    for _ in range(12):
        state = rvo.orca_step(state, params, rvo.CIRCLE_TIME_STEP)
    assert rvo.min_clearance(state.positions, state.radii) >= -1e-6
    assert np.all(np.isfinite(state.positions))
    assert np.all(state.positions[:, 0] > positions[:, 0])


def test_rvo_step_separates_overlapping_agents():
    """RVO's collision mode also pushes overlapping agents apart."""
    rng = np.random.default_rng(11)
    positions = np.array([[0.0, 0.0], [1.2, 0.0]])
    with pytest.warns(OverlapWarning):
        state = rvo.make_state(positions, positions, radii=1.0)
    params = rvo.Params(n_samples=200)
    for _ in range(10):
        state = rvo.rvo_step(state, params, rvo.CIRCLE_TIME_STEP, rng=rng)
    assert rvo.min_clearance(state.positions, state.radii) > -0.05


def test_vo_oscillates_rvo_does_not():
    """Head-on pair: plain VO keeps swerving back to the preferred velocity, RVO rarely does."""
    rng = np.random.default_rng(12)
    positions = np.array([[-10.0, 0.0], [10.0, 0.05]])
    params = rvo.Params(n_samples=400, max_speed=1.5)

    def swerves_back(step):
        state = rvo.make_state(positions, positions[::-1], radii=1.0)
        lateral, approaching = [], []
        for _ in range(100):
            state = step(state, params, rvo.CIRCLE_TIME_STEP, rng=rng)
            lateral.append(abs(state.velocities[0, 1]))
            approaching.append(state.positions[0, 0] < state.positions[1, 0])
        lateral, approaching = np.asarray(lateral), np.asarray(approaching)
        return np.sum((lateral[:-1] > 0.2) & (lateral[1:] < 0.1) & approaching[1:])

    vo_count = np.median([swerves_back(rvo.vo_step) for _ in range(3)])
    rvo_count = np.median([swerves_back(rvo.rvo_step) for _ in range(3)])
    assert vo_count >= 2 * rvo_count + 3


def test_find_neighbors_matches_brute_force():
    """cKDTree neighbours equal the brute-force nearest agents within the distance."""
    rng = np.random.default_rng(13)
    positions = rng.uniform(0, 30, (200, 2))
    idx, mask = rvo.find_neighbors(positions, 4.0, 5)
    dist = np.hypot(*(positions[:, None] - positions[None]).transpose(2, 0, 1))
    np.fill_diagonal(dist, np.inf)
    for a in range(200):
        order = np.argsort(dist[a])
        expected = [j for j in order[:5] if dist[a, j] < 4.0]
        assert list(idx[a][mask[a]]) == expected


def test_circle_scenario_defaults_and_overrides():
    """circle_scenario has RVO2's Circle defaults and scales with overrides."""
    state, params = rvo.circle_scenario()
    assert state.positions.shape == (250, 2)
    np.testing.assert_allclose(np.hypot(*state.positions.T), 200.0)
    np.testing.assert_allclose(state.goals, -state.positions)
    np.testing.assert_allclose(state.radii, 1.5)
    assert (rvo.CIRCLE_TIME_STEP, params.neighbor_dist, params.max_neighbors, params.time_horizon,
            params.max_speed, params.pref_speed,
            params.pref_perturbation) == (0.25, 15.0, 10, 10.0, 2.0, 1.0, 1e-4)
    assert not hasattr(params, "dt")  # the time step is an argument of the steps, never a parameter
    big, big_params = rvo.circle_scenario(n_agents=1000, radius=800.0, time_horizon=5.0)
    assert big.positions.shape == (1000, 2) and big_params.time_horizon == 5.0
    with pytest.raises(TypeError, match="Unknown override"):
        rvo.circle_scenario(speed=3.0)


def test_bad_input_errors():
    """Zero/negative radii, speeds, horizons and non-finite positions raise clear errors."""
    rng = np.random.default_rng(14)
    positions = rng.normal(size=(3, 2))
    with pytest.raises(ValueError, match="radii"):
        rvo.make_state(positions, positions, radii=0.0)
    with pytest.raises(ValueError, match="radii"):
        rvo.make_state(positions, positions, radii=[1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match="finite"):
        rvo.make_state([[np.nan, 0.0]], [[0.0, 0.0]])
    with pytest.raises(ValueError, match="goals"):
        rvo.make_state(positions, positions[:2])
    for name in ("max_speed", "time_horizon", "neighbor_dist", "pref_speed"):
        with pytest.raises(ValueError, match=name):
            rvo.Params(**{name: 0.0})
        with pytest.raises(ValueError, match=name):
            rvo.Params(**{name: -1.0})
    with pytest.raises(ValueError, match="max_neighbors"):
        rvo.Params(max_neighbors=0)
    with pytest.raises(ValueError, match="pref_perturbation"):
        rvo.Params(pref_perturbation=-1e-4)
    state, params = rvo.circle_scenario(5, radius=10.0)
    with pytest.raises(ValueError, match="dt"):
        rvo.orca_step(state, params, 0.0)
    with pytest.raises(ValueError, match="dt"):
        rvo.rvo_step(state, params, -0.1)
    with pytest.raises(ValueError, match="finite"):
        rvo.orca_step(state, params, np.inf)


def test_steps_do_not_mutate_input():
    """The steps return new states and leave their input untouched."""
    rng = np.random.default_rng(15)
    state, params = rvo.circle_scenario(12, radius=10.0, n_samples=20)
    before = state.positions.copy()
    for step in (rvo.orca_step, rvo.rvo_step, rvo.vo_step):
        kwargs = {} if step is rvo.orca_step else {"rng": rng}
        new = step(state, params, rvo.CIRCLE_TIME_STEP, **kwargs)
        assert new is not state
        np.testing.assert_array_equal(state.positions, before)


def test_collision_mode_backs_out_even_with_a_distant_neighbour_behind():
    """Overlapping B with C 20 m behind: RVO backs away from B instead of pushing through it."""
    candidates = np.array([[-1.0, 0.0], [1.0, 0.0]])
    chosen = rvo.select_velocity([0.0, 0.0], [0.0, 0.0], 1.5, [1.0, 0.0], [[2.0, 0.0], [-20.0, 0.0]],
                                 [[0.0, 0.0], [0.0, 0.0]], [1.5, 1.5], candidates)
    np.testing.assert_array_equal(chosen, [-1.0, 0.0])


def _deepest_rvo_overlap(seed):
    state, params = rvo.circle_scenario(40, radius=40.0)
    run = rvo.simulate(rvo.rvo_step, state, params, rvo.CIRCLE_TIME_STEP, 1500, until_goals=True, rng=seed)
    assert rvo.goals_reached(run.final).all()
    return -float(run.observed.min())


@pytest.mark.slow
def test_rvo_circle_of_40_deepest_overlap_over_many_seeds():
    """On the issue's six seeds the sampled RVO's deepest overlap (40-agent circle) stays below 0.3 m (radii 1.5 m).

    Before the collision-mode fix these seeds gave 0.05-2.93 m (agents passed almost through each other);
    after it 0.02-0.15 m, and 0.01-0.16 m over seeds 0-15 (measured outside the suite, which keeps six for time).
    """
    deepest = [_deepest_rvo_overlap(seed) for seed in range(6)]
    assert max(deepest) < 0.3, deepest


@pytest.mark.parametrize("args, match", [
    (([4.0, 0.0, 0.0], [1.0, 0.0], 2.0), r"`relative_position` to have shape \(\.\.\., 2\)"),
    (([4.0, 0.0], [np.nan, 0.0], 2.0), "`relative_velocity` to be finite"),
    (([4.0, 0.0], [1.0, 0.0], -1.0), "`combined_radius` to be >= 0"),
])
def test_time_to_collision_refuses_bad_input_by_name(args, match):
    """A 3D position, a NaN velocity and a negative radius are refused naming the argument (issue 9)."""
    with pytest.raises(ValueError, match=match):
        rvo.time_to_collision(*args)


def test_select_velocity_and_orca_half_planes_refuse_nan_by_name():
    """A NaN neighbour position or a NaN neighbour index is refused naming the argument."""
    cands = np.array([[1.0, 0.0], [0.7, 0.7]])
    with pytest.raises(ValueError, match="`neighbor_positions` to be finite"):
        rvo.select_velocity([0, 0], [1, 0], 0.5, [1, 0], [[np.nan, 0]], [[-1, 0]], [0.5], cands)
    with pytest.raises(TypeError, match="`neighbor_indices`"):
        rvo.orca_half_planes([[0, 0], [4, 0]], [[1, 0], [-1, 0]], [1, 1], [[1.0], [np.nan]],
                             [[True], [True]], 10.0, 0.25)
    with pytest.raises(TypeError, match="`rng`"):
        rvo.vo_step(*rvo.circle_scenario(4, radius=10.0), 0.25, rng=0.5)


def test_step_state_is_the_validated_state_and_rejects_non_finite_values():
    """The step's unchecked State equals State(...) built with validation, and a non-finite velocity raises."""
    rng = np.random.default_rng(13)
    state, _ = rvo.circle_scenario(12, radius=10.0)
    velocities = rng.normal(size=(12, 2))
    fast = rvo._advance(state, velocities, 0.25)
    checked = rvo.State(state.positions + 0.25 * velocities, velocities, state.goals, state.radii)
    for name in ("positions", "velocities", "goals", "radii"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(checked, name))
    velocities[3, 1] = np.nan
    with pytest.raises(ValueError, match="positions"):
        rvo._advance(state, velocities, 0.25)
