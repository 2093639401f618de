"""Tests of animlib.boids: the three rules, the neighbourhood, the two combinations, the step."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animlib import boids
from animlib.testing import assert_array_close


def _brute_force_requests(positions, velocities, params):
    """Per-agent double loop: the rules straight from their definitions."""
    n, d = positions.shape
    requests = np.zeros((3, n, d))
    for i in range(n):
        seen, close = [], []
        for j in range(n):
            offset = positions[j] - positions[i]
            distance = np.linalg.norm(offset)
            if j == i or distance == 0 or distance > params.radius:
                continue
            speed = np.linalg.norm(velocities[i])
            if speed > 0:
                angle = np.arccos(np.clip(offset @ velocities[i] / (distance * speed), -1, 1))
                if angle > params.fov + 1e-12:
                    continue
            seen.append(j)
            if distance <= params.separation_radius:
                close.append(j)
        for j in close:
            away = positions[i] - positions[j]
            requests[0, i] += params.w_separation * away / (away @ away)
        if seen:
            requests[1, i] = params.w_alignment * (velocities[seen].mean(axis=0) - velocities[i])
            requests[2, i] = params.w_cohesion * (positions[seen].mean(axis=0) - positions[i])
    return requests


def test_batch_equals_loop_2d_and_3d():
    """The vectorised rules equal a per-agent loop over all others, in 2D and 3D."""
    rng = np.random.default_rng(0)
    for dim in (2, 3):
        state = boids.random_flock(60, dim=dim, extent=4.0, rng=rng)
        params = boids.Params(radius=1.5, separation_radius=0.6, fov=0.7 * np.pi)
        assert_array_close(boids.rule_accelerations(state, params),
                           _brute_force_requests(state.positions, state.velocities, params),
                           rtol=1e-10, atol=1e-12)


def test_separation_pushes_apart():
    """Separation points away from a single neighbour, with magnitude 1/distance."""
    rng = np.random.default_rng(1)
    for dim in (2, 3):
        positions = rng.normal(size=(2, dim))
        push = boids.separation(positions, [[0, 1], [1, 0]])
        away = positions[0] - positions[1]
        assert push[0] @ away > 0 and push[1] @ away < 0
        assert_array_close(np.linalg.norm(push, axis=1), np.full(2, 1 / np.linalg.norm(away)))


def test_alignment_is_mean_velocity_difference():
    """Alignment is the neighbours' mean velocity minus one's own; zero without neighbours."""
    rng = np.random.default_rng(2)
    velocities = rng.normal(size=(5, 3))
    pairs = [[0, 1], [0, 2], [0, 3], [4, 0]]
    result = boids.alignment(velocities, pairs)
    assert_array_close(result[0], velocities[1:4].mean(axis=0) - velocities[0])
    assert_array_close(result[4], velocities[0] - velocities[4])
    assert_array_close(result[1:4], np.zeros((3, 3)))


def test_cohesion_points_to_centroid():
    """Cohesion is the vector from a boid to its neighbours' centroid."""
    rng = np.random.default_rng(3)
    positions = rng.normal(size=(6, 2))
    pairs = [[5, 0], [5, 1], [5, 2], [5, 3]]
    result = boids.cohesion(positions, pairs)
    assert_array_close(positions[5] + result[5], positions[:4].mean(axis=0))


def test_field_of_view_excludes_agents_behind():
    """A boid flying +x sees a boid ahead but not one behind inside its blind spot."""
    rng = np.random.default_rng(4)
    heading = rng.normal(size=3)
    heading /= np.linalg.norm(heading)
    positions = np.array([np.zeros(3), 0.5 * heading, -0.5 * heading])
    velocities = np.array([heading, heading, heading])
    pairs = boids.neighbour_pairs(positions, velocities, 1.0, fov=0.75 * np.pi)
    seen_by_0 = set(pairs[pairs[:, 0] == 0, 1])
    assert seen_by_0 == {1}
    all_round = boids.neighbour_pairs(positions, velocities, 1.0, fov=np.pi)
    assert set(all_round[all_round[:, 0] == 0, 1]) == {1, 2}


def test_radius_limits_neighbours():
    """Only boids within the radius are neighbours: pairs agree with the distance matrix."""
    rng = np.random.default_rng(5)
    positions = rng.uniform(0, 5, size=(80, 2))
    velocities = rng.normal(size=(80, 2))
    pairs = boids.neighbour_pairs(positions, velocities, 1.0)
    distance = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    expected = np.argwhere((distance <= 1.0) & (distance > 0))
    assert sorted(map(tuple, pairs)) == sorted(map(tuple, expected))


def test_rotation_and_translation_invariance():
    """Rotating and translating the flock rotates the accelerations (3D) and leaves them (shift)."""
    rng = np.random.default_rng(6)
    state = boids.random_flock(80, dim=3, extent=4.0, rng=rng)
    params = boids.Params(radius=1.5, separation_radius=0.5)
    base = boids.accelerations(state, params)
    rotation = Rotation.random(random_state=7).as_matrix()
    shift = rng.normal(size=3) * 10
    moved = boids.State(state.positions @ rotation.T + shift, state.velocities @ rotation.T)
    assert_array_close(boids.accelerations(moved, params), base @ rotation.T, rtol=1e-9, atol=1e-9)


def test_priority_allocation_hand_case():
    """Priority allocation: the first request whole, the second trimmed, the third dropped."""
    rng = np.random.default_rng(7)
    requests = np.array([[[3.0, 0.0]], [[0.0, 4.0]], [[10.0, 10.0]]])
    assert_array_close(boids.allocate_priority(requests, 5.0), np.array([[3.0, 2.0]]))
    # a budget larger than all requests gives the plain sum
    random_requests = rng.normal(size=(3, 10, 2))
    assert_array_close(boids.allocate_priority(random_requests, 1e6), random_requests.sum(axis=0))


def test_priority_keeps_separation_where_weighted_sum_loses_it():
    """Under a tight budget priority allocation keeps collision avoidance; the weighted sum may cancel it."""
    rng = np.random.default_rng(8)
    separation_request = np.array([[[1.0, 0.0]]])
    cohesion_request = np.array([[[-1.0, 0.0]]])
    requests = np.concatenate([separation_request, np.zeros((1, 1, 2)), cohesion_request])
    priority = boids.allocate_priority(requests, 1.0)
    weighted = boids.combine_weighted(requests, 1.0)
    assert_array_close(priority, separation_request[0])
    assert_array_close(weighted, np.zeros((1, 2)))
    many = rng.normal(size=(3, 50, 3)) * 5
    used = np.linalg.norm(boids.allocate_priority(many, 2.0), axis=1)
    assert np.all(used <= 2.0 + 1e-12)


def test_step_respects_speed_limits_and_does_not_mutate():
    """A step keeps speeds within [min_speed, max_speed] and leaves the input state alone."""
    rng = np.random.default_rng(9)
    state = boids.random_flock(100, dim=2, extent=5.0, speed=1.0, rng=rng)
    before = state.positions.copy()
    params = boids.Params(min_speed=0.5, max_speed=1.2, box=20.0)
    new = boids.step(state, params, 0.1)
    speed = np.linalg.norm(new.velocities, axis=1)
    assert np.all(speed >= 0.5 - 1e-12) and np.all(speed <= 1.2 + 1e-12)
    assert np.array_equal(state.positions, before)
    assert np.all((new.positions >= 0) & (new.positions < 20.0))


def test_periodic_box_matches_unwrapped_images():
    """In a periodic box, a pair across the boundary interacts like the nearest images."""
    rng = np.random.default_rng(10)
    offset = rng.uniform(0.1, 0.3)
    positions = np.array([[0.05, 5.0], [10.0 - offset, 5.0]])
    velocities = np.array([[1.0, 0.0], [1.0, 0.0]])
    pairs = boids.neighbour_pairs(positions, velocities, 1.0, box=10.0)
    push = boids.separation(positions, pairs, box=10.0)
    unwrapped = np.array([[0.05, 5.0], [-offset, 5.0]])
    assert_array_close(push, boids.separation(unwrapped, [[0, 1], [1, 0]]))


def test_flock_aligns_over_time():
    """Alignment makes a random flock's headings more coherent (polarisation grows)."""
    rng = np.random.default_rng(11)
    state = boids.random_flock(60, dim=2, extent=8.0, rng=rng)
    params = boids.Params(radius=2.0, box=8.0, fov=np.pi)

    def polarisation(s):
        unit = s.velocities / np.linalg.norm(s.velocities, axis=1, keepdims=True)
        return np.linalg.norm(unit.mean(axis=0))

    start = polarisation(state)
    for _ in range(150):
        state = boids.step(state, params, 0.1)
    assert polarisation(state) > max(0.8, start + 0.3)


def test_bad_input_raises():
    """Bad shapes, non-finite values and non-positive radii, speeds or steps raise clear errors."""
    rng = np.random.default_rng(12)
    positions = rng.normal(size=(4, 2))
    with pytest.raises(ValueError, match="radius"):
        boids.Params(radius=0.0)
    with pytest.raises(ValueError, match="separation_radius"):
        boids.Params(radius=1.0, separation_radius=-1.0)
    with pytest.raises(ValueError, match="max_speed"):
        boids.Params(max_speed=-1.0)
    with pytest.raises(ValueError, match="fov"):
        boids.Params(fov=4.0)
    with pytest.raises(ValueError, match="mode"):
        boids.Params(mode="sum")
    with pytest.raises(ValueError, match="positions"):
        boids.State(np.full((3, 2), np.nan), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="positions"):
        boids.State(np.zeros((3, 4)), np.zeros((3, 4)))
    with pytest.raises(ValueError, match="velocities"):
        boids.State(positions, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="dt"):
        boids.step(boids.State(positions, positions), boids.Params(), 0.0)
    with pytest.raises(ValueError, match="pairs"):
        boids.separation(positions, [[0, 9]])
    with pytest.raises(ValueError, match="radius"):
        boids.neighbour_pairs(positions, positions, -1.0)


def test_periodic_neighbours_match_periodic_kdtree():
    """Neighbour pairs in a periodic box (ghost images) equal SciPy's periodic cKDTree, 2D and 3D."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(13)
    for dim in (2, 3):
        box = rng.uniform(2.5, 6.0)
        positions = rng.uniform(0, box, size=(200, dim))
        velocities = rng.normal(size=(200, dim))
        pairs = boids.neighbour_pairs(positions, velocities, 1.0, box=box)
        reference = cKDTree(positions, boxsize=box).query_pairs(1.0, output_type="ndarray")
        expected = np.concatenate([reference, reference[:, ::-1]])
        assert sorted(map(tuple, pairs)) == sorted(map(tuple, expected))


def test_random_flock_names_a_bad_seed():
    """random_flock refuses a float or NaN seed naming `rng`, and a seed reproduces the flock."""
    with pytest.raises(TypeError, match="`rng`"):
        boids.random_flock(4, rng=np.nan)
    assert_array_close(boids.random_flock(4, rng=2).positions, boids.random_flock(4, rng=2).positions,
                       atol=0)
