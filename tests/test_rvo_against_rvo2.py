"""ORCA agrees with RVO2 itself (the C++ library, through its pyrvo bindings) step by step."""

import numpy as np
import pyrvo  # RVO2 2.0.3 compiled inside its wheel; a test dependency (pyproject [test])

from animlib import rvo


def _rvo2_velocities(state, params, preferred):
    """One RVO2 step from the same positions, velocities and preferred velocities."""
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(rvo.CIRCLE_TIME_STEP)
    sim.set_agent_defaults(params.neighbor_dist, params.max_neighbors, params.time_horizon,
                           10.0, float(state.radii[0]), params.max_speed)  # timeHorizonObst: RVO2 default, no obstacles
    for position, velocity, pref in zip(state.positions, state.velocities, preferred):
        index = sim.add_agent((float(position[0]), float(position[1])))
        sim.set_agent_velocity(index, (float(velocity[0]), float(velocity[1])))
        sim.set_agent_pref_velocity(index, (float(pref[0]), float(pref[1])))
    sim.do_step()
    return np.array([[sim.get_agent_velocity(i).x, sim.get_agent_velocity(i).y]
                     for i in range(len(preferred))])


def test_orca_step_matches_rvo2_along_a_circle_run():
    """From approach to jam, animlib's new velocities equal RVO2's (RVO2 computes in float32)."""
    rng = np.random.default_rng(7)
    state, params = rvo.circle_scenario(100, radius=80.0, pref_perturbation=0.0)
    perturbed = rvo.Params(**{**params.__dict__, "pref_perturbation": 1e-4})
    errors = []
    for step in range(1401):
        if step % 100 == 0:
            preferred = rvo.preferred_velocities(state.positions, state.goals, params.pref_speed)
            ours = rvo.orca_step(state, params, rvo.CIRCLE_TIME_STEP).velocities
            theirs = _rvo2_velocities(state, params, preferred)
            errors.append(np.linalg.norm(ours - theirs, axis=1))
        state = rvo.orca_step(state, perturbed, rvo.CIRCLE_TIME_STEP, rng=rng)
    errors = np.concatenate(errors)
    assert np.median(errors) < 1e-5
    assert np.mean(errors > 1e-3) < 0.01  # rare ill-conditioned linearProgram3 cases
    assert errors.max() < 1e-2
