"""Tests of animlib.steering: Reynolds' (1999) behaviours and the locomotion model."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animlib import steering
from animlib.testing import assert_array_close


def _simulate(state, vehicle, behaviour, dt, n_steps):
    params = steering.Params(vehicle, behaviour)
    trajectory = [state]
    for _ in range(n_steps):
        state = steering.step(state, params, dt)
        trajectory.append(state)
    return trajectory


def test_locomotion_limits_force_and_speed():
    """Locomotion truncates the force to max_force and the speed to max_speed."""
    rng = np.random.default_rng(0)
    state = steering.State(rng.normal(size=(50, 3)), rng.normal(size=(50, 3)))
    vehicle = steering.Vehicle(max_speed=1.0, max_force=2.0, mass=2.0)
    force = rng.normal(size=(50, 3)) * 10
    new = steering.locomotion(state, force, vehicle, 0.1)
    assert np.all(np.linalg.norm(new.velocities, axis=1) <= 1.0 + 1e-12)
    # for the unsaturated vehicles, dv = truncate(f, 2) / m * dt exactly
    expected = state.velocities + steering.truncate(force, 2.0) / 2.0 * 0.1
    slow = np.linalg.norm(expected, axis=1) <= 1.0
    assert_array_close(new.velocities[slow], expected[slow])
    assert_array_close(new.positions, state.positions + 0.1 * new.velocities)


def test_seek_and_flee_are_opposite_desired_velocities():
    """Seek's desired velocity points at the target at max speed; flee's points away."""
    rng = np.random.default_rng(1)
    for dim in (2, 3):
        x, v, t = rng.normal(size=(3, 20, dim))
        desired = steering.seek(x, v, t, 1.5) + v
        assert_array_close(np.linalg.norm(desired, axis=1), np.full(20, 1.5))
        assert np.all(np.einsum("nd,nd->n", desired, t - x) > 0)
        assert_array_close(steering.flee(x, v, t, 1.5) + v, -desired)


def test_arrive_speed_law():
    """Arrive's desired speed is max_speed * d / r inside the slowing radius and max_speed outside."""
    rng = np.random.default_rng(2)
    x = rng.normal(size=(100, 2)) * 5
    target = np.zeros(2)
    desired = steering.arrive(x, np.zeros_like(x), target, 2.0, 3.0)
    distance = np.linalg.norm(x, axis=1)
    assert_array_close(np.linalg.norm(desired, axis=1), 2.0 * np.minimum(distance / 3.0, 1.0))


def test_arrive_reaches_target_without_overshoot():
    """With r >= 4 m v_max the vehicle comes to rest on the target and never passes it (2D and 3D)."""
    rng = np.random.default_rng(3)
    for dim in (2, 3):
        start = rng.normal(size=(8, dim)) * 10
        target = rng.normal(size=dim)
        vehicle = steering.Vehicle(max_speed=1.0, max_force=5.0, mass=1.0)
        trajectory = _simulate(
            steering.State(start, np.zeros_like(start)), vehicle,
            lambda s: steering.arrive(s.positions, s.velocities, target, 1.0, 4.5), 0.05, 1200)
        axis = target - start
        progress = np.array([np.einsum("nd,nd->n", s.positions - start, axis) for s in trajectory])
        progress /= np.einsum("nd,nd->n", axis, axis)
        assert np.all(progress <= 1.0 + 1e-9)  # never beyond the target along the approach
        final = trajectory[-1]
        assert np.all(np.linalg.norm(final.positions - target, axis=1) < 1e-2)
        assert np.all(np.linalg.norm(final.velocities, axis=1) < 1e-2)


def test_pursuit_closes_on_straight_moving_target():
    """A faster pursuer catches a target moving in a straight line, sooner than with plain seek."""
    rng = np.random.default_rng(4)
    dt = 0.05
    target_velocity = np.array([0.8, 0.3])
    target_start = rng.normal(size=2) + np.array([6.0, 0.0])

    def catch_time(horizon):
        state = steering.State(np.zeros((1, 2)), np.zeros((1, 2)))
        vehicle = steering.Vehicle(max_speed=1.2, max_force=3.0)
        for k in range(4000):
            target = target_start + target_velocity * k * dt
            if horizon is None:
                force = steering.seek(state.positions, state.velocities, target, 1.2)
            else:
                force = steering.pursuit(state.positions, state.velocities, target,
                                         target_velocity, 1.2, horizon)
            state = steering.locomotion(state, force, vehicle, dt)
            if np.linalg.norm(state.positions[0] - target - target_velocity * dt) < 0.1:
                return k * dt
        return np.inf

    pursuit_time, seek_time = catch_time(2.0), catch_time(None)
    assert np.isfinite(pursuit_time) and pursuit_time < seek_time


def test_evasion_opens_distance():
    """A faster evader keeps increasing its distance from a straight-moving pursuer."""
    rng = np.random.default_rng(5)
    state = steering.State(rng.normal(size=(1, 3)), np.zeros((1, 3)))
    vehicle = steering.Vehicle(max_speed=1.5, max_force=3.0)
    threat, threat_velocity = np.zeros(3), np.array([1.0, 0.0, 0.0])
    distances = []
    for k in range(400):
        position = threat + threat_velocity * k * 0.05
        force = steering.evasion(state.positions, state.velocities, position, threat_velocity, 1.5, 1.0)
        state = steering.locomotion(state, force, vehicle, 0.05)
        distances.append(np.linalg.norm(state.positions[0] - position))
    assert distances[-1] > distances[0] + 5.0


def test_obstacle_avoidance_zero_without_threat():
    """No obstacle inside the free cylinder ahead gives exactly zero steering (behind, aside, far)."""
    rng = np.random.default_rng(6)
    for dim in (2, 3):
        heading = rng.normal(size=dim)
        heading /= np.linalg.norm(heading)
        side = rng.normal(size=dim)
        side -= (side @ heading) * heading
        side /= np.linalg.norm(side)
        centres = np.array([-3.0 * heading, 2.0 * heading + 3.0 * side, 20.0 * heading])
        result = steering.obstacle_avoidance(
            np.zeros((1, dim)), heading[None], 0.5, centres, [1.0, 1.0, 1.0], 2.0, 5.0)
        assert np.array_equal(result, np.zeros((1, dim)))


def test_obstacle_avoidance_steers_laterally_away_from_nearest_threat():
    """The correction is perpendicular to the heading and away from the nearest threatening centre."""
    rng = np.random.default_rng(7)
    rotation = Rotation.random(random_state=8).as_matrix()
    heading = rotation @ np.array([1.0, 0.0, 0.0])
    side = rotation @ np.array([0.0, 1.0, 0.0])
    centres = np.array([4.0 * heading + 0.5 * side, 2.0 * heading - 0.3 * side])
    position = rng.normal(size=3)
    result = steering.obstacle_avoidance(position[None], 1.7 * heading[None], 0.4,
                                         centres + position, [1.0, 0.6], 2.0, 6.0)[0]
    assert abs(result @ heading) < 1e-12
    assert_array_close(result, 2.0 * side)  # away from the nearer one, which sits at -side


def test_obstacle_avoidance_prevents_collision():
    """Vehicles heading at a field of spheres using avoidance plus seek never enter a sphere."""
    rng = np.random.default_rng(9)
    centres = np.column_stack([rng.uniform(3, 17, 12), rng.uniform(-3, 3, 12)])
    radii = rng.uniform(0.5, 0.9, 12)
    start = np.column_stack([np.zeros(10), np.linspace(-3, 3, 10)])
    goal = np.array([25.0, 0.0])
    vehicle = steering.Vehicle(max_speed=1.0, max_force=4.0)

    def behaviour(s):
        avoid = steering.obstacle_avoidance(s.positions, s.velocities, 0.3, centres, radii, 1.0, 3.0)
        seeking = steering.seek(s.positions, s.velocities, goal, 1.0)
        threatened = np.any(avoid != 0.0, axis=1, keepdims=True)
        return np.where(threatened, 2.0 * avoid, seeking)

    state = steering.State(start, np.tile([1.0, 0.0], (10, 1)))
    for s in _simulate(state, vehicle, behaviour, 0.05, 600):
        gap = np.linalg.norm(s.positions[:, None] - centres[None], axis=2) - radii[None]
        assert gap.min() > 0.0


def test_path_following_zero_inside_radius():
    """No correction while the predicted position stays within the path radius; seek otherwise."""
    rng = np.random.default_rng(10)
    path = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 5.0], [10.0, 5.0]])
    x = rng.uniform(-1, 11, size=(300, 2))
    v = rng.normal(size=(300, 2)) * 0.5
    result = steering.path_following(x, v, path, 0.8, 1.5, 1.0)
    projection, distance, _ = steering.closest_point_on_path(x + v, path)
    inside = distance <= 0.8
    assert inside.any() and (~inside).any()
    assert np.array_equal(result[inside], np.zeros((inside.sum(), 2)))
    assert_array_close(result[~inside], steering.seek(x, v, projection, 1.5)[~inside])


def test_closest_point_on_path_against_dense_sampling():
    """The projection onto the polyline matches the nearest of densely sampled path points."""
    rng = np.random.default_rng(11)
    path = rng.normal(size=(5, 3)) * 3
    points = rng.normal(size=(40, 3)) * 3
    t = np.linspace(0, 1, 4001)[:, None]
    samples = np.concatenate([a + t * (b - a) for a, b in zip(path[:-1], path[1:])])
    dense = np.min(np.linalg.norm(points[:, None] - samples[None], axis=2), axis=1)
    _, distance, _ = steering.closest_point_on_path(points, path)
    assert np.all(distance <= dense + 1e-12) and np.all(dense - distance < 5e-3)


def test_path_following_keeps_vehicles_near_path():
    """Path following plus a forward drive keeps the vehicles close to a straight spine."""
    rng = np.random.default_rng(12)
    path = np.array([[0.0, 0.0], [40.0, 0.0]])
    start = np.column_stack([np.zeros(6), rng.uniform(-3, 3, 6)])
    vehicle = steering.Vehicle(max_speed=1.0, max_force=1.0)

    def behaviour(s):
        follow = steering.path_following(s.positions, s.velocities, path, 0.5, 1.0, 1.0)
        drive = np.array([1.0, 0.0]) - s.velocities
        return np.where(np.any(follow != 0, axis=1, keepdims=True), follow, drive)

    final = _simulate(steering.State(start, np.tile([1.0, 0.0], (6, 1))), vehicle, behaviour,
                      0.05, 500)[-1]
    assert np.all(np.abs(final.positions[:, 1]) < 1.0)


def test_flow_field_following_uses_predicted_position():
    """Steering equals the field at x + T v minus the velocity; a grid field interpolates linearly."""
    rng = np.random.default_rng(13)
    x, v = rng.normal(size=(2, 30, 2))
    matrix = rng.normal(size=(2, 2))

    def field(points):
        return points @ matrix.T

    result = steering.flow_field_following(x, v, field, 0.7)
    assert_array_close(result, field(x + 0.7 * v) - v)
    axes = (np.linspace(-6, 6, 13), np.linspace(-6, 6, 13))
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    interpolated = steering.grid_flow_field(axes, grid @ matrix.T)
    assert_array_close(steering.flow_field_following(x, v, interpolated, 0.7), result, atol=1e-9)


def test_wander_is_seeded_and_stays_on_sphere():
    """Wander is reproducible from a seed and keeps its point on the sphere of the given radius."""
    rng = np.random.default_rng(14)
    v = rng.normal(size=(20, 3))
    w = rng.normal(size=(20, 3))
    s1, w1 = steering.wander(v, w, distance=2.0, radius=0.7, jitter=0.2, rng=5)
    s2, w2 = steering.wander(v, w, distance=2.0, radius=0.7, jitter=0.2, rng=5)
    assert np.array_equal(s1, s2) and np.array_equal(w1, w2)
    assert_array_close(np.linalg.norm(w1, axis=1), np.full(20, 0.7))
    heading = v / np.linalg.norm(v, axis=1, keepdims=True)
    assert_array_close(s1 - w1, 2.0 * heading)


def test_leader_following_clears_path_and_arrives_behind():
    """Followers ahead of the leader sidestep out of its path; the others gather behind it."""
    rng = np.random.default_rng(15)
    leader, leader_velocity = np.zeros(2), np.array([1.0, 0.0])
    ahead = np.column_stack([rng.uniform(0.5, 3.5, 5), rng.uniform(-0.9, 0.9, 5)])
    force = steering.leader_following(ahead, np.zeros_like(ahead), leader, leader_velocity, 1.0,
                                      separation_weight=0.0)
    assert_array_close(force[:, 0], np.zeros(5))
    assert np.all(np.sign(force[:, 1]) == np.sign(ahead[:, 1]))
    # followers moving with a leader end up behind it, apart from each other
    start = rng.normal(size=(6, 2)) * 3 + np.array([-5.0, 0.0])
    state = steering.State(start, np.zeros_like(start))
    vehicle = steering.Vehicle(max_speed=1.5, max_force=3.0)
    for k in range(600):
        position = leader + leader_velocity * 0.5 * k * 0.05
        force = steering.leader_following(state.positions, state.velocities, position,
                                          0.5 * leader_velocity, 1.5, separation_radius=1.0)
        state = steering.locomotion(state, force, vehicle, 0.05)
    offset = state.positions - position
    assert np.all(offset[:, 0] < 0.0)  # all behind the leader
    gaps = np.linalg.norm(state.positions[:, None] - state.positions[None], axis=2)
    assert gaps[np.triu_indices(6, 1)].min() > 0.3


def test_behaviours_batch_equals_loop():
    """Each behaviour over a batch equals the behaviour applied agent by agent."""
    rng = np.random.default_rng(16)
    x, v, t, tv = rng.normal(size=(4, 12, 3))
    centres, radii = rng.normal(size=(5, 3)) * 2, rng.uniform(0.3, 1.0, 5)
    path = rng.normal(size=(4, 3)) * 3
    batched = {
        "seek": steering.seek(x, v, t, 1.3),
        "arrive": steering.arrive(x, v, t, 1.3, 2.0),
        "pursuit": steering.pursuit(x, v, t, tv, 1.3, 0.8),
        "avoid": steering.obstacle_avoidance(x, v, 0.4, centres, radii, 1.3, 4.0),
        "path": steering.path_following(x, v, path, 0.5, 1.3, 1.0),
    }
    for i in range(12):
        xi, vi, ti, tvi = x[i:i + 1], v[i:i + 1], t[i:i + 1], tv[i:i + 1]
        assert_array_close(batched["seek"][i:i + 1], steering.seek(xi, vi, ti, 1.3))
        assert_array_close(batched["arrive"][i:i + 1], steering.arrive(xi, vi, ti, 1.3, 2.0))
        assert_array_close(batched["pursuit"][i:i + 1], steering.pursuit(xi, vi, ti, tvi, 1.3, 0.8))
        assert_array_close(batched["avoid"][i:i + 1],
                           steering.obstacle_avoidance(xi, vi, 0.4, centres, radii, 1.3, 4.0))
        assert_array_close(batched["path"][i:i + 1], steering.path_following(xi, vi, path, 0.5, 1.3, 1.0))


def test_bad_input_raises():
    """Non-positive speeds, radii and horizons and non-finite positions raise clear errors."""
    rng = np.random.default_rng(17)
    x, v = rng.normal(size=(2, 3, 2))
    with pytest.raises(ValueError, match="max_speed"):
        steering.seek(x, v, np.zeros(2), 0.0)
    with pytest.raises(ValueError, match="slowing_radius"):
        steering.arrive(x, v, np.zeros(2), 1.0, -1.0)
    with pytest.raises(ValueError, match="horizon"):
        steering.pursuit(x, v, np.zeros(2), np.zeros(2), 1.0, 0.0)
    with pytest.raises(ValueError, match="horizon"):
        steering.path_following(x, v, [[0.0, 0.0], [1.0, 0.0]], 1.0, 1.0, -2.0)
    with pytest.raises(ValueError, match="path_radius"):
        steering.path_following(x, v, [[0.0, 0.0], [1.0, 0.0]], 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="obstacle_radii"):
        steering.obstacle_avoidance(x, v, 0.5, [[1.0, 1.0]], [0.0], 1.0, 2.0)
    with pytest.raises(ValueError, match="agent_radius"):
        steering.obstacle_avoidance(x, v, -0.5, [[1.0, 1.0]], [1.0], 1.0, 2.0)
    with pytest.raises(ValueError, match="positions"):
        steering.seek(np.array([[np.inf, 0.0]]), [[0.0, 0.0]], np.zeros(2), 1.0)
    with pytest.raises(ValueError, match="targets"):
        steering.seek(x, v, np.zeros(3), 1.0)
    with pytest.raises(ValueError, match="max_force"):
        steering.Vehicle(max_force=0.0)
    with pytest.raises(ValueError, match="path"):
        steering.closest_point_on_path(x, [[0.0, 0.0]])
    with pytest.raises(TypeError, match="behaviour"):
        steering.Params(steering.Vehicle(), behaviour=3)


def test_pursuit_per_agent_horizon_equals_single_calls():
    """A per-agent horizon array gives each pursuer the result of its own scalar horizon."""
    rng = np.random.default_rng(18)
    x, v, t, tv = rng.normal(size=(4, 7, 2))
    horizons = rng.uniform(0.1, 3.0, 7)
    batched = steering.pursuit(x, v, t, tv, 1.0, horizons)
    for i in range(7):
        assert_array_close(batched[i], steering.pursuit(x[i:i + 1], v[i:i + 1], t[i:i + 1],
                                                        tv[i:i + 1], 1.0, horizons[i])[0])
    with pytest.raises(ValueError, match="horizon"):
        steering.pursuit(x, v, t, tv, 1.0, -horizons)


def test_bad_seeds_limits_axes_and_steps_are_named():
    """wander's seed, truncate's limit, grid_flow_field's axes and step's dt are refused by name."""
    with pytest.raises(TypeError, match="`rng`"):
        steering.wander([[1.0, 0.0]], [[0.0, 1.0]], rng=1.5)
    with pytest.raises((TypeError, ValueError), match="`limit`"):
        steering.truncate([[3.0, 4.0]], "abc")
    with pytest.raises(TypeError, match="`axes`"):
        steering.grid_flow_field(None, np.zeros((3, 3, 2)))
    calls = []
    p = steering.Params(steering.Vehicle(), lambda s: calls.append(s) or np.zeros((1, 2)))
    with pytest.raises(ValueError, match="`dt`"):
        steering.step(steering.State([[0.0, 0.0]], [[0.0, 0.0]]), p, np.nan)
    assert not calls  # dt is checked before the behaviour runs
