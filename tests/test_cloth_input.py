"""animlib.cloth bad input: each raises a clear error naming the argument before simulating."""

import numpy as np
import pytest

from animlib import cloth


def _small():
    return cloth.build_grid_cloth((3, 3), pinned="top_corners")


@pytest.mark.parametrize("dt", [0.0, -0.01, np.nan, np.inf])
def test_bad_time_step_is_rejected(dt):
    """Non-positive or non-finite dt raises ValueError naming `dt` for every integrator."""
    rng = np.random.default_rng(50)
    state, params = _small()
    state = cloth.State(state.positions + 1e-3 * rng.normal(size=state.positions.shape), state.velocities)
    for stepper in (cloth.explicit_step, cloth.symplectic_step, cloth.provot_step, cloth.implicit_step):
        with pytest.raises(ValueError, match="`dt`"):
            stepper(state, params, dt)
    with pytest.raises(ValueError, match="`dt`"):
        cloth.simulate(cloth.step, state, params, dt, 5).states


def test_non_finite_state_is_rejected():
    """A NaN position or an infinite velocity raises ValueError naming the field."""
    rng = np.random.default_rng(51)
    state, params = _small()
    x = state.positions.copy()
    x[rng.integers(9), rng.integers(3)] = np.nan
    with pytest.raises(ValueError, match="`state.positions` to be finite"):
        cloth.step(cloth.State(x, state.velocities), params, 0.01)
    v = state.velocities.copy()
    v[rng.integers(9), 0] = np.inf
    with pytest.raises(ValueError, match="`state.velocities` to be finite"):
        cloth.step(cloth.State(state.positions, v), params, 0.01)
    with pytest.raises(ValueError, match=r"`state.positions` to have shape \(9, 3\)"):
        cloth.step(cloth.State(state.positions[:5], state.velocities[:5]), params, 0.01)


def test_non_positive_masses_are_rejected():
    """Zero or negative masses (and densities) raise ValueError naming `mass` / `density`."""
    rng = np.random.default_rng(52)
    rest = rng.normal(size=(3, 3))
    springs = [[0, 1], [1, 2]]
    with pytest.raises(ValueError, match="`mass` > 0"):
        cloth.make_params(rest, springs, mass=[1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="`mass` > 0"):
        cloth.make_params(rest, springs, mass=-1.0)
    with pytest.raises(ValueError, match="`density`"):
        cloth.build_grid_cloth((3, 3), density=0.0)
    with pytest.raises(ValueError, match="`mass` to be finite"):
        cloth.make_params(rest, springs, mass=[1.0, np.nan, 1.0])


def test_zero_length_springs_are_rejected():
    """A spring whose ends coincide at rest raises ValueError naming `springs` and the index."""
    rng = np.random.default_rng(53)
    rest = rng.normal(size=(4, 3))
    rest[3] = rest[1]
    with pytest.raises(ValueError, match=r"`springs` to have positive rest length.*\[1\]"):
        cloth.make_params(rest, [[0, 1], [1, 3], [2, 3]], mass=1.0)
    with pytest.raises(ValueError, match="`springs` to join two different particles"):
        cloth.make_params(rest, [[0, 1], [2, 2]], mass=1.0)
    with pytest.raises(ValueError, match="coincident"):
        cloth.spring_force(rest[1], rest[3], rest[0], rest[0], 1.0, 1.0)


def test_degenerate_triangles_are_rejected():
    """A zero-area triangle raises ValueError naming `faces` and its index."""
    rng = np.random.default_rng(54)
    V = rng.normal(size=(5, 3))
    V[4] = 0.5 * (V[0] + V[1])  # collinear with 0 and 1
    F = np.array([[0, 1, 2], [0, 4, 1], [1, 2, 3]])
    with pytest.raises(ValueError, match=r"`faces` to be non-degenerate.*\[1\]"):
        cloth.build_mesh_cloth(V, F)
    with pytest.raises(ValueError, match="`faces` to be non-degenerate"):
        cloth.lumped_masses(V, [[2, 2, 3]])


def test_faces_indexing_past_the_vertices_are_rejected():
    """Face indices outside 0..n-1 raise ValueError naming `faces` and the range."""
    rng = np.random.default_rng(55)
    V = rng.normal(size=(4, 3))
    with pytest.raises(ValueError, match=r"`faces` to index 4 items"):
        cloth.build_mesh_cloth(V, [[0, 1, 2], [1, 2, 4]])
    with pytest.raises(ValueError, match=r"`faces` to index 4 items"):
        cloth.build_mesh_cloth(V, [[0, 1, -1]])
    with pytest.raises(ValueError, match=r"`springs` to index 4 items"):
        cloth.make_params(V, [[0, 7]], mass=1.0)


def test_other_bad_parameters_are_rejected():
    """Unknown methods, negative stiffness, bad catenaries and raw Params raise clear errors."""
    rng = np.random.default_rng(56)
    rest = rng.normal(size=(2, 3))
    with pytest.raises(ValueError, match="`method`"):
        cloth.make_params(rest, [[0, 1]], mass=1.0, method="verlet")
    with pytest.raises(ValueError, match="`stiffness` > 0"):
        cloth.make_params(rest, [[0, 1]], mass=1.0, stiffness=-3.0)
    with pytest.raises(ValueError, match="`length` >= `span`"):
        cloth.catenary_parameter(2.0, 1.5)
    with pytest.raises(ValueError, match="`span` > 0"):
        cloth.catenary_parameter(0.0, 1.5)
    state, params = _small()
    with pytest.raises(TypeError, match="`colliders`"):
        cloth.make_params(rest, [[0, 1]], mass=1.0, colliders=("sphere",))


def test_replaced_params_and_state_fields_are_refused_by_name():
    """dataclasses.replace with a NaN stiffness, and a NaN state position, name the field."""
    import dataclasses
    state, params = cloth.build_grid_cloth((3, 3), pinned="top_corners")
    with pytest.raises(ValueError, match="`stiffness` to be finite"):
        dataclasses.replace(params, stiffness=np.full_like(params.stiffness, np.nan))
    with pytest.raises(ValueError, match="`max_speed` to be finite"):
        dataclasses.replace(params, max_speed=np.inf)
    positions = state.positions.copy()
    positions[0, 0] = np.nan
    with pytest.raises(ValueError, match=r"`state\.positions` to be finite"):
        cloth.total_energy(cloth.State(positions, state.velocities), params)
    A, b, blocks, _ = cloth.free_system(state, params, 0.01)
    with pytest.raises(ValueError, match="`b` to be finite"):
        cloth.block_jacobi_pcg(A, np.full_like(b, np.nan), blocks)
