"""Tests of animlib.social_force: the force terms, Newton's third law, walls, herding, evacuation."""

import dataclasses

import numpy as np
import pytest

from animlib import social_force as sf
from animlib.testing import assert_array_close


def _random_crowd(rng, n, dim=2, spread=2.0):
    positions = rng.uniform(0, spread, size=(n, dim))
    velocities = rng.normal(size=(n, dim))
    radii = rng.uniform(0.25, 0.35, size=n)
    return positions, velocities, radii


def test_repulsion_is_minus_gradient_of_potential():
    """The exponential term equals minus the finite-difference gradient of A B exp((r - d)/B), 2D and 3D."""
    rng = np.random.default_rng(0)
    for dim in (2, 3):
        positions, _, radii = _random_crowd(rng, 6, dim)
        pairs = np.array([[0, k] for k in range(1, 6)])
        force = sf.social_repulsion(positions, radii, pairs)
        h = 1e-6
        gradient = np.zeros_like(force)
        for c in range(dim):
            plus, minus = positions.copy(), positions.copy()
            plus[0, c] += h
            minus[0, c] -= h
            gradient[:, c] = (sf.repulsion_potential(plus, radii, pairs)
                              - sf.repulsion_potential(minus, radii, pairs)) / (2 * h)
        assert_array_close(force, -gradient, rtol=1e-6, atol=1e-6)


def test_newtons_third_law_without_walls():
    """The pairwise forces of a crowd sum to zero and each pair's forces are opposite."""
    rng = np.random.default_rng(1)
    for dim in (2, 3):
        positions, velocities, radii = _random_crowd(rng, 120, dim, spread=4.0)
        total = sf.agent_forces(positions, velocities, radii, sf.Params())
        scale = np.abs(total).max()
        assert scale > 1000.0  # the crowd is dense enough to be pushing
        assert_array_close(total.sum(axis=0), np.zeros(dim), atol=1e-9 * scale * len(total))
        pairs = np.array([[0, 1], [1, 0]])
        pair = sf.pair_forces(positions, velocities, radii, pairs, sf.Params())
        assert_array_close(pair[0], -pair[1])


def test_agent_forces_equal_sum_of_terms_over_all_pairs():
    """The tree-based total equals the three terms summed over every pair (all-pairs reference)."""
    rng = np.random.default_rng(2)
    positions, velocities, radii = _random_crowd(rng, 40, 2, spread=3.0)
    n = len(positions)
    pairs = np.array([(i, j) for i in range(n) for j in range(n) if i != j])
    terms = (sf.social_repulsion(positions, radii, pairs) + sf.body_force(positions, radii, pairs)
             + sf.sliding_friction(positions, velocities, radii, pairs))
    reference = np.zeros((n, 2))
    np.add.at(reference, pairs[:, 0], terms)
    # the tree cuts off the exponential below force_tolerance (1 N) per pair
    params = sf.Params(force_tolerance=1e-6)
    assert_array_close(sf.agent_forces(positions, velocities, radii, params), reference,
                       rtol=1e-9, atol=1e-4)


def test_friction_acts_along_tangent():
    """Sliding friction is perpendicular to the normal, equals kappa g dv_ji t_ij in 2D, zero apart."""
    rng = np.random.default_rng(3)
    positions = np.array([[0.0, 0.0], [0.5, 0.0]]) @ np.linalg.qr(rng.normal(size=(2, 2)))[0].T
    velocities = rng.normal(size=(2, 2))
    radii = np.array([0.3, 0.3])
    force = sf.sliding_friction(positions, velocities, radii, [[0, 1]])[0]
    normal = (positions[0] - positions[1]) / 0.5
    tangent = np.array([-normal[1], normal[0]])
    assert abs(force @ normal) < 1e-9
    expected = 2.4e5 * 0.1 * ((velocities[1] - velocities[0]) @ tangent) * tangent
    assert_array_close(force, expected, rtol=1e-9)
    apart = positions * 3
    assert np.array_equal(sf.sliding_friction(apart, velocities, radii, [[0, 1]]), np.zeros((1, 2)))


def test_body_force_only_in_contact():
    """The body force is k times the overlap along n_ij, and zero without contact."""
    rng = np.random.default_rng(4)
    overlap = rng.uniform(0.01, 0.1)
    positions = np.array([[0.0, 0.0], [0.6 - overlap, 0.0]])
    radii = np.array([0.3, 0.3])
    assert_array_close(sf.body_force(positions, radii, [[0, 1]]),
                       np.array([[-1.2e5 * overlap, 0.0]]), rtol=1e-9)
    far = np.array([[0.0, 0.0], [0.6 + overlap, 0.0]])
    assert np.array_equal(sf.body_force(far, radii, [[0, 1]]), np.zeros((1, 2)))


def test_wall_force_matches_pair_force_with_fixed_point():
    """A point wall acts on an agent like an agent of radius 0 at rest, friction opposing the slide."""
    rng = np.random.default_rng(5)
    position = rng.normal(size=2) * 0.1 + np.array([0.0, 0.25])
    velocity = rng.normal(size=2)
    params = sf.Params(walls=np.zeros((1, 2, 2)))
    wall = sf.wall_forces(position[None], velocity[None], [0.3], params)
    tiny = 1e-12  # a vanishing radius for the point "agent"
    pair = sf.pair_forces(np.array([position, [0.0, 0.0]]), np.array([velocity, [0.0, 0.0]]),
                          [0.3, tiny], [[0, 1]], params)
    assert_array_close(wall, pair, rtol=1e-8, atol=1e-6)


def test_wall_distance_to_segments_and_columns():
    """Distances to a segment and to a column (zero-length segment with thickness) are geometric."""
    rng = np.random.default_rng(6)
    points = rng.uniform(-3, 3, size=(50, 2))
    walls = np.array([[[-1.0, 0.0], [1.0, 0.0]], [[2.0, 2.0], [2.0, 2.0]]])
    distance = sf.wall_distances(points, walls, [0.0, 0.5])
    clamped = np.column_stack([np.clip(points[:, 0], -1, 1), np.zeros(50)])
    assert_array_close(distance[:, 0], np.linalg.norm(points - clamped, axis=1))
    assert_array_close(distance[:, 1], np.linalg.norm(points - 2.0, axis=1) - 0.5)


def test_driving_force_relaxes_to_desired_velocity():
    """Without others, the velocity relaxes to v0 e0 with time constant tau."""
    rng = np.random.default_rng(7)
    direction = rng.normal(size=2)
    direction /= np.linalg.norm(direction)
    state = sf.make_state(np.zeros((1, 2)), [0.3], desired_directions=direction[None])
    params = sf.Params(desired_speed=1.3)  # no exits: it keeps its initial desired direction
    dt, tau = 0.001, params.tau
    for _ in range(int(round(tau / dt))):
        state = sf.step(state, params, dt, rng=0)
    # after one tau, 1 - exp(-1) of the way (first order in dt)
    expected = 1.3 * (1 - np.exp(-1.0)) * direction
    assert_array_close(state.velocities[0], expected, atol=2e-3)


def test_herding_mixes_own_and_neighbour_directions():
    """p = 0 keeps the own direction, p = 1 takes the neighbours' mean, in between the normalised mix."""
    rng = np.random.default_rng(8)
    positions = rng.uniform(0, 1, size=(5, 2))
    own = rng.normal(size=(5, 2))
    own /= np.linalg.norm(own, axis=1, keepdims=True)
    previous = rng.normal(size=(5, 2))
    assert_array_close(sf.herding_directions(positions, own, previous, 0.0, 5.0), own)
    mean_others = (previous.sum(axis=0) - previous) / 4
    full = sf.herding_directions(positions, own, previous, 1.0, 5.0)
    assert_array_close(full, mean_others / np.linalg.norm(mean_others, axis=1, keepdims=True))
    half = sf.herding_directions(positions, own, previous, 0.3, 5.0)
    mix = 0.7 * own + 0.3 * mean_others
    assert_array_close(half, mix / np.linalg.norm(mix, axis=1, keepdims=True))
    lonely = sf.herding_directions(positions * 100, own, previous, 0.6, 1.0)
    assert_array_close(lonely, own)


def test_evacuation_empties_room_and_agents_stay_inside_walls():
    """A small room empties through the door; no agent ever crosses a wall elsewhere."""
    rng = np.random.default_rng(9)
    state, params = sf.room_with_door(12, room_size=4.0, door_width=1.2, desired_speed=1.2, rng=rng)
    result = sf.evacuate(state, params, dt=0.01, t_max=40.0, rng=rng, record_every=10)
    assert result.escaped_fraction == 1.0
    assert np.isfinite(result.evacuation_time)
    for frame, active in zip(result.frames, result.frame_active):
        inside = frame[active]
        assert np.all(inside[:, 0] > 0.0) and np.all(inside[:, 1] > 0.0) and np.all(inside[:, 1] < 4.0)
        beyond = inside[:, 0] > 4.0
        assert np.all(np.abs(inside[beyond, 1] - 2.0) < 0.6)  # only through the door


def test_overlapping_agents_are_pushed_apart():
    """Agents that start overlapping are separated by the body force (documented behaviour)."""
    rng = np.random.default_rng(11)
    positions = np.array([[0.0, 0.0], [0.3, 0.0]]) + rng.normal(size=2) * 0.01
    state = sf.make_state(positions, [0.3, 0.3])
    params = sf.Params(desired_speed=0.5)
    for _ in range(300):
        state = sf.step(state, params, 0.005, rng=rng)
    assert np.linalg.norm(state.positions[0] - state.positions[1]) > 0.6


def test_smoke_visibility_and_herding_directions():
    """In smoke, only agents within sight of an exit head for it; herding pulls the others along."""
    rng = np.random.default_rng(12)
    state, params = sf.smoky_room(30, panic=0.0, room_size=10.0, heading_noise=0.0, rng=rng)
    directions = sf.desired_directions(state, params, 0.01, rng=rng)
    to_exit, distance = sf.exit_directions(state.positions, params.exits)
    sees = distance <= params.visibility
    assert_array_close(directions[sees], to_exit[sees])
    assert_array_close(directions[~sees], state.desired_directions[~sees])
    herd = dataclasses.replace(params, panic=1.0, herding_radius=100.0)
    pulled = sf.desired_directions(state, herd, 0.01, rng=rng)
    mean_others = (state.desired_directions.sum(axis=0) - state.desired_directions) / 29
    assert_array_close(pulled, mean_others / np.linalg.norm(mean_others, axis=1, keepdims=True))


def test_column_is_never_entered():
    """With a column in front of the door, no pedestrian's disc ever overlaps the column by much."""
    rng = np.random.default_rng(13)
    state, params = sf.room_with_door(25, room_size=5.0, door_width=1.0, desired_speed=1.5,
                                      column=True, rng=rng)
    centre, radius = params.walls[-1, 0], params.wall_thickness[-1]
    result = sf.evacuate(state, params, dt=0.01, t_max=8.0, rng=rng, record_every=5)
    for frame, active in zip(result.frames, result.frame_active):
        gap = np.linalg.norm(frame[active] - centre, axis=1) - radius - state.radii[active]
        assert gap.min() > -0.05


def test_bad_input_raises():
    """Zero or negative radii and speeds, non-finite positions and coincident agents raise clear errors."""
    rng = np.random.default_rng(10)
    positions, velocities, radii = _random_crowd(rng, 4)
    with pytest.raises(ValueError, match="radii"):
        sf.agent_forces(positions, velocities, [0.3, 0.0, 0.3, 0.3], sf.Params())
    with pytest.raises(ValueError, match="radii"):
        sf.make_state(positions, -radii)
    with pytest.raises(ValueError, match="positions"):
        sf.make_state(np.full((4, 2), np.nan), radii)
    with pytest.raises(ValueError, match="desired_speed"):
        sf.Params(desired_speed=0.0)
    with pytest.raises(ValueError, match="tau"):
        sf.Params(tau=-0.5)
    with pytest.raises(ValueError, match="B"):
        sf.Params(B=0.0)
    with pytest.raises(ValueError, match="panic"):
        sf.Params(panic=1.5)
    with pytest.raises(ValueError, match="dt"):
        sf.step(sf.make_state(positions, radii), sf.Params(), 0.0)
    with pytest.raises(ValueError, match="coincident"):
        sf.agent_forces(np.zeros((2, 2)), np.zeros((2, 2)), [0.3, 0.3], sf.Params())
    with pytest.raises(ValueError, match="door_width"):
        sf.room_with_door(5, room_size=4.0, door_width=5.0)
    with pytest.raises(ValueError, match="n_agents"):
        sf.room_with_door(500, room_size=3.0)


def test_seeds_and_strengths_are_refused_by_name():
    """A float seed in a sweep, a NaN rng and a NaN Helbing strength name the argument."""
    with pytest.raises(TypeError, match=r"`seeds\[1\]`"):
        sf.sweep_desired_speed([1.0], seeds=[0, 1.5], n_agents=2, room_size=3.0, t_max=1.0)
    with pytest.raises(TypeError, match="`rng`"):
        sf.room_with_door(4, room_size=3.0, rng=np.nan)
    with pytest.raises(ValueError, match="`A` to be finite"):
        sf.interaction_cutoff(0.3, A=np.nan)
