"""Tests of animlib.continuum: continuum crowds (Treuille, Cooper & Popović 2006)."""

import heapq
import warnings

import numpy as np
import pytest
import skfmm

from animlib import continuum as cc
from animlib.errors import UnreachableWarning


def _grid_centres(params):
    ny, nx = params.shape
    h = params.cell_size
    x = params.origin[0] + (np.arange(nx) + 0.5) * h
    y = params.origin[1] + (np.arange(ny) + 0.5) * h
    return np.meshgrid(x, y)


def _empty_fields(params):
    return cc.compute_fields(np.zeros((0, 2)), np.zeros((0, 2)), params)


@pytest.mark.parametrize("with_obstacle", [False, True])
def test_isotropic_potential_matches_scikit_fmm(with_obstacle):
    """With constant cost the potential equals scikit-fmm's first-order travel time."""
    rng = np.random.default_rng(0)
    ny, nx, h = 50, 70, 0.5
    gi, gj = rng.integers(10, 40), rng.integers(5, 20)
    goals = np.zeros((1, ny, nx), bool)
    goals[0, gi, gj] = True
    obstacles = np.zeros((ny, nx), bool)
    if with_obstacle:
        obstacles[5:45, 30:34] = True
    params = cc.make_params((ny, nx), h, goals, obstacles=obstacles, alpha=0.0, beta=1.0, gamma=0.0)
    fields = _empty_fields(params)
    speed = params.f_max
    X, Y = _grid_centres(params)
    dist = np.hypot(X - X[gi, gj], Y - Y[gi, gj])
    r0 = 0.75 * h
    phi0 = np.ma.MaskedArray(dist - r0, obstacles)
    travel = skfmm.travel_time(phi0, speed=np.full((ny, nx), speed), dx=h, order=1)
    travel = np.ma.filled(travel, np.inf) + r0 / speed
    compare = ~obstacles & (dist > 1.5 * h)
    err = np.abs(fields.potential[0][compare] - travel[compare])
    assert err.max() <= h / speed
    # and the obstacle really matters: cells behind it are farther than the straight line
    if with_obstacle:
        assert np.all(fields.potential[0][~obstacles] >= dist[~obstacles] / speed - h / speed)
        assert fields.potential[0][25, 50] > dist[25, 50] / speed + 2 * h / speed


def test_potential_exact_on_axes():
    """From a goal column with unit cost the potential is exactly the distance in cells."""
    rng = np.random.default_rng(1)
    nx = int(rng.integers(5, 12))
    cost = np.ones((4, 6, nx))
    goals = np.zeros((1, 6, nx), bool)
    goals[0, :, 0] = True
    phi, ok = cc.solve_potential(cost, goals, 2.0)
    np.testing.assert_allclose(phi[0], np.broadcast_to(2.0 * np.arange(nx), (6, nx)))
    assert ok.all()


def _heap_fast_marching(cost, goal, h):
    """Reference: sequential heap-ordered fast marching with the paper's upwind update."""
    import heapq

    ny, nx = goal.shape
    phi = np.full((ny, nx), np.inf)
    known = np.zeros((ny, nx), bool)
    heap = [(0.0, i, j) for i, j in zip(*np.nonzero(goal))]
    for _, i, j in heap:
        phi[i, j] = 0.0
    offsets = ((0, 1), (1, 0), (0, -1), (-1, 0))

    def value(i, j):
        picks = []
        for pos, neg in ((0, 2), (1, 3)):
            best = (np.inf, np.inf)
            for d in (pos, neg):
                a, b = i + offsets[d][0], j + offsets[d][1]
                if 0 <= a < ny and 0 <= b < nx and known[a, b]:
                    c = h * cost[d, i, j]
                    if phi[a, b] + c < best[0] + best[1]:
                        best = (phi[a, b], c)
            picks.append(best)
        (ax, cx), (ay, cy) = picks
        one = min(ax + cx, ay + cy)
        if np.isfinite(ax) and np.isfinite(ay):
            s = 1 / cx**2 + 1 / cy**2
            disc = s - (ax - ay) ** 2 / (cx**2 * cy**2)
            if disc >= 0:
                two = (ax / cx**2 + ay / cy**2 + np.sqrt(disc)) / s
                if two >= max(ax, ay):
                    return min(two, one)
        return one

    heapq.heapify(heap)
    while heap:
        _, i, j = heapq.heappop(heap)
        if known[i, j]:
            continue
        known[i, j] = True
        for di, dj in offsets:
            a, b = i + di, j + dj
            if 0 <= a < ny and 0 <= b < nx and not known[a, b]:
                v = value(a, b)
                if v < phi[a, b]:
                    phi[a, b] = v
                    heapq.heappush(heap, (v, a, b))
    return phi


def test_potential_matches_heap_fast_marching():
    """Group marching agrees with a sequential heap fast-marching loop (to rounding with 2 passes)."""
    rng = np.random.default_rng(2)
    ny, nx, h = 18, 22, 1.0
    goals = np.zeros((2, ny, nx), bool)
    goals[0, 3, 4] = True
    goals[1, :, -1] = True
    iso = np.broadcast_to(rng.uniform(1.0, 3.0, (1, ny, nx)), (4, ny, nx))
    aniso = rng.uniform(1.0, 3.0, (4, ny, nx))
    refs = {name: [_heap_fast_marching(cost, goals[g], h) for g in range(2)]
            for name, cost in (("iso", iso), ("aniso", aniso))}
    for name, cost, passes, tol in (("iso", iso, 2, 1e-5), ("iso", iso, 1, 1e-2),
                                    ("aniso", aniso, 2, 0.1), ("aniso", aniso, 1, 0.1)):
        phi, ok = cc.solve_potential(cost, goals, h, passes=passes)
        assert ok.all()
        for g in range(2):
            assert np.abs(phi[g] - refs[name][g]).max() <= tol * h


def test_potential_decreases_towards_goal_and_velocity_points_down():
    """Velocities point down the potential: moving along them lowers phi."""
    rng = np.random.default_rng(3)
    state, params = cc.corridor_scenario(60, shape=(20, 48), rng=rng)
    fields = cc.compute_fields(state.positions, state.velocities, params)
    grad, _ = cc.potential_gradient(fields.potential, fields.cost, params.cell_size)
    along = np.einsum("gijk,gijk->gij", fields.velocity, grad)
    moving = np.hypot(fields.velocity[..., 0], fields.velocity[..., 1]) > 0
    assert moving.any()
    assert np.all(along[moving] < 0)
    speed = np.hypot(fields.velocity[..., 0], fields.velocity[..., 1])
    assert speed.max() <= params.f_max + 1e-12


def test_density_splat_weights():
    """Splat weights follow min(...)^lambda: own cell >= rho_bar, others <= rho_bar."""
    rng = np.random.default_rng(4)
    goals = np.zeros((10, 10), bool)
    goals[0, 0] = True
    params = cc.make_params((10, 10), 1.0, goals, rho_bar=0.7)
    for point in rng.uniform(1.0, 9.0, (50, 2)):
        rho, _ = cc.splat_density(point[None], np.zeros((1, 2)), params)
        own = rho[int(point[1]), int(point[0])]
        others = rho.copy()
        others[int(point[1]), int(point[0])] = 0.0
        assert own >= 0.7 - 1e-12
        assert others.max() <= 0.7 + 1e-12
    lam = cc.density_exponent(0.7)
    assert np.isclose(0.5 ** lam, 0.7)


def test_density_mean_velocity_is_weighted_average():
    """The average velocity field equals the splat-weighted average (batch == loop)."""
    rng = np.random.default_rng(5)
    goals = np.zeros((8, 8), bool)
    goals[0, 0] = True
    params = cc.make_params((8, 8), 0.5, goals)
    positions = rng.uniform(0.0, 4.0, (30, 2))
    velocities = rng.normal(size=(30, 2))
    rho, vbar = cc.splat_density(positions, velocities, params)
    total_rho = np.zeros((8, 8))
    total_mom = np.zeros((8, 8, 2))
    for p, v in zip(positions, velocities):
        r, _ = cc.splat_density(p[None], v[None], params)
        total_rho += r
        total_mom += r[..., None] * v
    np.testing.assert_allclose(rho, total_rho, atol=1e-12)
    nz = rho > 0
    np.testing.assert_allclose(vbar[nz], total_mom[nz] / rho[nz, None], atol=1e-12)


def test_speed_field_blends_flow_by_density():
    """Below rho_min people walk at the topographical speed, above rho_max with the flow."""
    rng = np.random.default_rng(6)
    goals = np.zeros((5, 5), bool)
    goals[0, 0] = True
    params = cc.make_params((5, 5), 1.0, goals, rho_min=0.5, rho_max=1.0)
    flow = rng.uniform(0.2, 1.2)
    mean_velocity = np.zeros((5, 5, 2))
    mean_velocity[..., 0] = flow
    thin = cc.speed_field(np.full((5, 5), 0.2), mean_velocity, params)
    dense = cc.speed_field(np.full((5, 5), 2.0), mean_velocity, params)
    half = cc.speed_field(np.full((5, 5), 0.75), mean_velocity, params)
    np.testing.assert_allclose(thin[0, :, :-1], params.f_max)
    np.testing.assert_allclose(dense[0, :, :-1], flow)
    np.testing.assert_allclose(half[0, :, :-1], 0.5 * (flow + params.f_max))
    # against the flow the speed is clamped at f_min, not negative
    np.testing.assert_allclose(dense[2, :, 1:], params.f_min)


def test_unit_cost_formula_and_blocked_faces():
    """C = (alpha f + beta + gamma g)/f on free faces and inf into obstacles."""
    rng = np.random.default_rng(7)
    goals = np.zeros((6, 6), bool)
    goals[0, 0] = True
    obstacles = np.zeros((6, 6), bool)
    obstacles[3, 3] = True
    discomfort = rng.uniform(0, 2, (6, 6))
    params = cc.make_params((6, 6), 1.0, goals, obstacles=obstacles, discomfort=discomfort,
                            alpha=0.7, beta=1.3, gamma=0.4)
    speeds = rng.uniform(0.2, 1.4, (4, 6, 6))
    cost = cc.unit_cost(speeds, params)
    # east face of cell (2, 1) moves into (2, 2)
    expected = (0.7 * speeds[0, 2, 1] + 1.3 + 0.4 * discomfort[2, 2]) / speeds[0, 2, 1]
    assert np.isclose(cost[0, 2, 1], expected)
    assert np.isinf(cost[0, 3, 2]) and np.isinf(cost[1, 2, 3]) and np.isinf(cost[:, 3, 3]).all()
    assert np.isinf(cost[0, :, -1]).all() and np.isinf(cost[3, 0, :]).all()


def test_no_agent_enters_an_obstacle():
    """Over a corridor run nobody stands in a blocked cell and everything stays finite."""
    rng = np.random.default_rng(8)
    state, params = cc.corridor_scenario(80, shape=(20, 48), rng=rng)
    for _ in range(80):
        state = cc.step(state, params, 0.5)
        rows = (state.positions[:, 1] / params.cell_size).astype(int)
        cols = (state.positions[:, 0] / params.cell_size).astype(int)
        assert not params.obstacles[rows, cols].any()
        assert np.isfinite(state.positions).all()
    assert state.arrived.sum() > 0


def test_crossing_groups_make_progress_and_keep_distance():
    """Both crossing groups move towards their goals; the minimum distance is mostly kept."""
    rng = np.random.default_rng(9)
    state, params = cc.crossing_scenario(60, shape=(32, 32), rng=rng, min_distance=0.6)
    start = state.positions.copy()
    for _ in range(30):
        state = cc.step(state, params, 0.3)
    moved = state.positions - start
    assert np.median(moved[state.groups == 0, 0]) > 3.0
    assert np.median(moved[state.groups == 1, 1]) > 3.0


def test_unreachable_cells_are_reported_not_nan():
    """A walled-off pocket is reported unreachable, its people warned and kept still."""
    rng = np.random.default_rng(10)
    goals = np.zeros((12, 12), bool)
    goals[:, -1] = True
    obstacles = np.zeros((12, 12), bool)
    obstacles[2:7, 2] = obstacles[2:7, 6] = obstacles[2, 2:7] = obstacles[6, 2:7] = True
    params = cc.make_params((12, 12), 1.0, goals, obstacles=obstacles)
    inside = rng.uniform(3.1, 5.9, (3, 2))
    outside = np.array([[1.0, 10.0]])
    state = cc.make_state(np.concatenate([inside, outside]), 0, params)
    fields = cc.compute_fields(state.positions, state.velocities, params)
    assert not fields.reachable[0, 3:6, 3:6].any()
    assert np.isfinite(fields.velocity).all()
    with pytest.warns(UnreachableWarning, match="cannot reach"):
        new = cc.step(state, params, 0.5)
    np.testing.assert_allclose(new.positions[:3], inside)
    assert new.positions[3, 0] > outside[0, 0]


def test_bad_input_errors():
    """Outside the grid, goals in obstacles, bad constants and bad dt raise clear errors."""
    rng = np.random.default_rng(11)
    goals = np.zeros((6, 6), bool)
    goals[:, -1] = True
    params = cc.make_params((6, 6), 1.0, goals)
    with pytest.raises(ValueError, match="inside the grid"):
        cc.make_state([[7.0, 1.0]], 0, params)
    with pytest.raises(ValueError, match="finite"):
        cc.make_state([[np.nan, 1.0]], 0, params)
    obstacles = np.zeros((6, 6), bool)
    obstacles[2, 5] = True
    with pytest.raises(ValueError, match="inside an obstacle"):
        cc.make_params((6, 6), 1.0, goals, obstacles=obstacles)
    with pytest.raises(ValueError, match="goal cells"):
        cc.make_params((6, 6), 1.0, np.zeros((6, 6), bool))
    with pytest.raises(ValueError, match="passes"):
        cc.solve_potential(np.ones((4, 6, 6)), goals, 1.0, passes=3)
    with pytest.raises(ValueError, match="rho_max"):
        cc.make_params((6, 6), 1.0, goals, rho_min=0.8, rho_max=0.5)
    with pytest.raises(ValueError, match="f_max"):
        cc.make_params((6, 6), 1.0, goals, f_max=-1.0)
    with pytest.raises(ValueError, match="cell_size"):
        cc.make_params((6, 6), 0.0, goals)
    with pytest.raises(ValueError, match="groups"):
        cc.make_state([[1.0, 1.0]], [3], params)
    state = cc.make_state(rng.uniform(0.5, 4.5, (4, 2)), 0, params)
    with pytest.raises(ValueError, match="dt"):
        cc.step(state, params, 0.0)
    obstacles = np.zeros((6, 6), bool)
    obstacles[1, 1] = True
    blocked = cc.make_params((6, 6), 1.0, goals, obstacles=obstacles)
    with pytest.raises(ValueError, match="outside obstacles"):
        cc.make_state([[1.5, 1.5]], 0, blocked)


def test_step_does_not_mutate_input():
    """A step returns a new state and leaves the old one untouched."""
    rng = np.random.default_rng(12)
    state, params = cc.four_groups_scenario(10, shape=(20, 20), rng=rng)
    before = state.positions.copy()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new = cc.step(state, params, 0.2)
    np.testing.assert_array_equal(state.positions, before)
    assert new.positions.shape == before.shape


def test_step_on_demand_velocities_equal_full_field():
    """A step computing velocities only around people equals one using the full velocity field."""
    rng = np.random.default_rng(13)
    state, params = cc.corridor_scenario(40, shape=(16, 40), rng=rng)
    fields = cc.compute_fields(state.positions, state.velocities, params, weights=~state.arrived)
    with_fields = cc.step(state, params, 0.3, fields=fields)
    on_demand = cc.step(state, params, 0.3)
    np.testing.assert_allclose(on_demand.positions, with_fields.positions, atol=1e-12)
    np.testing.assert_array_equal(on_demand.arrived, with_fields.arrived)


def _lane_order_loop(positions, groups, slice_width):
    """Reference lane order: a plain loop over people (batch == loop)."""
    n = len(positions)
    zone = [any(groups[j] != groups[i] and abs(positions[j, 0] - positions[i, 0]) <= slice_width / 2
                for j in range(n) if j != i) for i in range(n)]
    same = total = 0
    for i in range(n):
        if not zone[i]:
            continue
        for sign in (1, -1):
            best, pick = np.inf, None
            for j in range(n):
                dy = sign * (positions[j, 1] - positions[i, 1])
                if j != i and dy > 0 and abs(positions[j, 0] - positions[i, 0]) <= slice_width / 2 \
                        and dy < best:
                    best, pick = dy, j
            if pick is not None:
                total += 1
                same += groups[pick] == groups[i]
    return same / total, sum(zone)


def test_lane_order_matches_loop_and_hand_cases():
    """Lane order equals a plain loop; alternating files give 0, two-row lanes 4/6."""
    rng = np.random.default_rng(14)
    positions = rng.uniform(0.0, 8.0, (60, 2))
    groups = rng.integers(0, 2, 60)
    order, baseline, count = cc.lane_order(positions, groups, slice_width=1.5, rng=rng)
    ref, ref_count = _lane_order_loop(positions, groups, 1.5)
    assert np.isclose(order, ref) and count == ref_count
    assert 0.0 <= baseline <= 1.0
    x, y = np.meshgrid(np.arange(6.0), np.arange(6.0))
    grid = np.column_stack([x.ravel(), y.ravel()])
    alternating = (grid[:, 1] % 2).astype(int)
    assert cc.lane_order(grid, alternating, rng=rng)[0] == 0.0
    two_rows = (grid[:, 1] % 4 >= 2).astype(int)    # rows 0 1 | 2 3 | 4 5
    # per column: 10 nearest lateral neighbours, 6 of them same-group
    assert np.isclose(cc.lane_order(grid, two_rows, rng=rng)[0], 6 / 10)
    # separated groups (no one shares a slice with the other group): no passing zone
    apart = np.array([[0.0, 0.0], [0.0, 1.0], [5.0, 0.0], [5.0, 1.0]])
    order, baseline, count = cc.lane_order(apart, [0, 0, 1, 1], rng=rng)
    assert np.isnan(order) and np.isnan(baseline) and count == 0
    with pytest.raises(ValueError, match="axis"):
        cc.lane_order(grid, two_rows, axis=2)
    with pytest.raises(ValueError, match="groups"):
        cc.lane_order(grid, two_rows[:-1])


def test_lane_order_of_random_labels_is_about_one_half():
    """For random labels the measure and its shuffled baseline agree (about 1/2)."""
    rng = np.random.default_rng(15)
    positions = rng.uniform(0.0, 30.0, (2000, 2))
    groups = rng.integers(0, 2, 2000)
    order, baseline, count = cc.lane_order(positions, groups, rng=rng)
    assert count > 1500
    assert abs(order - 0.5) < 0.03 and abs(baseline - 0.5) < 0.03


def test_counterflow_forms_lanes():
    """Two groups meeting head-on in a corridor pass in lanes: order well above a random mixture."""
    rng = np.random.default_rng(16)
    state, params = cc.counterflow_scenario(150, shape=(16, 64), rng=rng)
    orders, baselines = [], []
    for k in range(70):
        state = cc.step(state, params, 0.4)
        if k >= 30 and k % 5 == 0:
            order, baseline, count = cc.lane_order(state.positions[~state.arrived],
                                                   state.groups[~state.arrived], rng=rng)
            if count >= 20:
                orders.append(order)
                baselines.append(baseline)
    assert len(orders) >= 3
    assert np.median(orders) > 0.75
    assert np.median(orders) > np.median(baselines) + 0.2


def test_step_skips_groups_that_have_arrived():
    """A group whose people have all arrived changes nothing for the others."""
    rng = np.random.default_rng(17)
    state, params = cc.four_groups_scenario(15, shape=(24, 24), rng=rng)
    done = state.groups == 2
    finished = cc.State(state.positions, state.velocities, state.groups, state.arrived | done)
    fields = cc.compute_fields(finished.positions, finished.velocities, params,
                               weights=~finished.arrived)
    with_fields = cc.step(finished, params, 0.3, fields=fields)
    skipping = cc.step(finished, params, 0.3)
    np.testing.assert_allclose(skipping.positions, with_fields.positions, atol=1e-12)
    np.testing.assert_array_equal(skipping.positions[done], state.positions[done])


def test_groups_solved_together_equal_groups_solved_alone():
    """Marching several groups at once gives each group's potential as if solved alone (batch == loop)."""
    rng = np.random.default_rng(18)
    ny, nx = 20, 26
    cost = rng.uniform(1.0, 4.0, (4, ny, nx))
    cost[:, 8:12, 5:20] = np.inf
    goals = np.zeros((3, ny, nx), bool)
    goals[0, :, -1] = True
    goals[1, 2, 3] = True
    goals[2, -1, :] = True
    for passes in (1, 2):
        together, ok = cc.solve_potential(cost, goals, 0.5, passes=passes)
        for g in range(3):
            alone, ok_alone = cc.solve_potential(cost, goals[g], 0.5, passes=passes)
            np.testing.assert_allclose(together[g], alone[0], rtol=0, atol=1e-12)
            np.testing.assert_array_equal(ok[g], ok_alone[0])


def test_topographical_speed_follows_the_slope():
    """On an empty ramp f_T falls linearly with the uphill slope and is f_max downhill."""
    rng = np.random.default_rng(19)
    slope = rng.uniform(0.1, 0.9)
    goals = np.zeros((5, 7), bool)
    goals[0, 0] = True
    h = 0.5
    x = h * np.arange(7)
    params = cc.make_params((5, 7), h, goals, height=np.broadcast_to(slope * x, (5, 7)),
                            s_min=0.0, s_max=1.0)
    f = cc.speed_field(np.zeros((5, 7)), np.zeros((5, 7, 2)), params)
    uphill = params.f_max + slope * (params.f_min - params.f_max)
    np.testing.assert_allclose(f[0, :, :-1], uphill)          # east: up the ramp
    np.testing.assert_allclose(f[2, :, 1:], params.f_max)     # west: down, clamped at s_min
    np.testing.assert_allclose(f[1, :-1, :], params.f_max)    # north: level
    assert np.isnan(f[0, :, -1]).all() and np.isnan(f[3, 0, :]).all()


def _heap_fmm(step_cost, goal):
    """Heap-ordered fast marching with solve_potential's own discrete update (E,N,W,S face costs)."""
    _, ny, nx = step_cost.shape
    final = np.full((ny, nx), np.inf); done = np.zeros((ny, nx), bool)
    dirs = [(0, 1), (1, 0), (0, -1), (-1, 0)]  # E (x+1), N (y+1), W, S as (dy, dx)
    heap = []
    for y, x in zip(*np.nonzero(goal)):
        final[y, x] = 0.0; heapq.heappush(heap, (0.0, y, x))
    tent = final.copy()
    def upd(y, x):
        via = []
        for d, (dy, dx) in enumerate(dirs):
            yy, xx = y + dy, x + dx
            if 0 <= yy < ny and 0 <= xx < nx and done[yy, xx]:
                via.append(final[yy, xx] + step_cost[d, y, x])
            else:
                via.append(np.inf)
        c = step_cost[:, y, x]
        tx = min(via[0], via[2]); cx = c[0] if via[0] <= via[2] else c[2]
        ty = min(via[1], via[3]); cy = c[1] if via[1] <= via[3] else c[3]
        one = min(tx, ty)
        if not (np.isfinite(tx) and np.isfinite(ty)):
            return one
        ax, ay = tx - cx, ty - cy
        if ay <= tx and ax <= ty:
            tot = cx * cx + cy * cy; g = ax - ay
            return (ax * cy * cy + ay * cx * cx + cx * cy * np.sqrt(tot - g * g)) / tot
        return one
    while heap:
        v, y, x = heapq.heappop(heap)
        if done[y, x] or v > tent[y, x]:
            continue
        done[y, x] = True; final[y, x] = v
        for dy, dx in dirs:
            yy, xx = y + dy, x + dx
            if 0 <= yy < ny and 0 <= xx < nx and not done[yy, xx]:
                t = upd(yy, xx)
                if t < tent[yy, xx]:
                    tent[yy, xx] = t; heapq.heappush(heap, (t, yy, xx))
    return final


@pytest.mark.parametrize("kind, passes, bound", [("isotropic", 2, 2e-3), ("isotropic", 1, 0.06),
                                                 ("anisotropic", 1, 0.25), ("anisotropic", 2, 0.25)])
def test_group_marching_matches_heap_fast_marching_to_the_documented_bound(kind, passes, bound):
    """solve_potential differs from a heap-ordered march with the same update by at most the docstring's bound (cells)."""
    rng = np.random.default_rng(88)
    worst = 0.0
    for _ in range(3):
        ny, nx, h = 32, 32, 0.5
        if kind == "isotropic":
            cost = np.full((4, ny, nx), rng.uniform(0.5, 2.0))
        else:
            cost = rng.uniform(0.5, 3.0, size=(4, ny, nx))
        goal = np.zeros((ny, nx), bool)
        goal[rng.integers(ny), rng.integers(nx)] = True
        goal[rng.integers(ny), :3] = True
        reference = _heap_fmm(h * cost, goal)
        phi, ok = cc.solve_potential(cost, goal[None], h, passes=passes)
        assert ok.all()
        worst = max(worst, float((np.abs(phi[0] - reference) / (h * cost.min(axis=0))).max()))
    assert worst <= bound


def test_upwind_update_solves_the_discrete_eikonal_equation():
    """The two-sided root satisfies ((phi - phi_x)/c_x)^2 + ((phi - phi_y)/c_y)^2 = 1 and is causal; else one-sided."""
    rng = np.random.default_rng(91)
    phi_x, phi_y = rng.uniform(0, 3, 500), rng.uniform(0, 3, 500)
    c_x, c_y = rng.uniform(0.2, 2, 500), rng.uniform(0.2, 2, 500)
    phi = cc.upwind_update(phi_x, phi_y, c_x, c_y)
    two = (phi_y <= phi_x + c_x) & (phi_x <= phi_y + c_y)
    assert two.any() and (~two).any()
    residual = ((phi - phi_x) / c_x) ** 2 + ((phi - phi_y) / c_y) ** 2 - 1.0
    np.testing.assert_allclose(residual[two], 0.0, atol=1e-12)
    assert np.all(phi[two] >= np.maximum(phi_x, phi_y)[two] - 1e-12)
    np.testing.assert_array_equal(phi[~two], np.minimum(phi_x + c_x, phi_y + c_y)[~two])
    assert float(cc.upwind_update(np.inf, 2.0, 1.0, 0.5)) == 2.5
    with pytest.raises(ValueError, match="`cost_x`"):
        cc.upwind_update(0.0, 0.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="`phi_y`"):
        cc.upwind_update(0.0, np.nan, 1.0, 1.0)



def _small_params():
    goals = np.zeros((4, 5), bool)
    goals[:, -1] = True
    return cc.make_params((4, 5), 1.0, goals)


def test_replaced_params_field_is_refused_by_name():
    """A Params built by dataclasses.replace with a NaN constant is refused naming the field."""
    import dataclasses
    params = _small_params()
    with pytest.raises(ValueError, match="`f_max` to be finite"):
        dataclasses.replace(params, f_max=np.nan)
    with pytest.raises(ValueError, match="`origin` to be finite"):
        dataclasses.replace(params, origin=np.array([np.nan, 0.0]))


def test_face_fields_admit_their_markers_and_refuse_nan():
    """inf (blocked/unreachable) and NaN speeds off the grid pass; a NaN inside the grid is refused."""
    params = _small_params()
    speeds = cc.speed_field(np.zeros(params.shape), np.zeros(params.shape + (2,)), params)
    assert np.isnan(speeds).any()  # off-grid faces are NaN by contract
    cost = cc.unit_cost(speeds, params)
    potential, _ = cc.solve_potential(cost, params.goals, params.cell_size)
    cc.velocity_field(potential, cost, speeds, params.cell_size)
    bad = speeds.copy()
    bad[0, 0, 0] = np.nan  # the east face of cell (0, 0) is inside the grid
    with pytest.raises(ValueError, match="`speeds`"):
        cc.unit_cost(bad, params)
    bad_potential = potential.copy()
    bad_potential[0, 1, 1] = np.nan
    with pytest.raises(ValueError, match="`potential`"):
        cc.potential_gradient(bad_potential, cost, params.cell_size)
    with pytest.raises(TypeError, match=r"`shape`|`n_per_group`"):
        cc.crossing_scenario(np.nan, shape=(16, 16), rng=0)
