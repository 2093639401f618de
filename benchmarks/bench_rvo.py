"""Benchmark: ORCA (and sampled RVO) on RVO2's Circle scenario, single thread.

RVO2's C++ library, serial, was measured at 2.0e6 agent-steps/s with 1,000
agents (issue 5); the target here is a quarter of that, 0.5e6. The circle is
scaled to 1,000 agents on a radius of 800 m (RVO2's spacing, 5 m between
neighbours). Rows:

* approach: medians of 5 windows of 40 steps from the start;
* central jam: medians of 5 windows of 20 steps from step 3000, where most
  agents' half-planes are infeasible and ``linearProgram3`` runs;
* full run: one run from the start until every agent is at its goal, total
  agent-steps over total time of the steps (min_clearance is measured outside
  the timing), with the smallest clearance and the number of steps with
  overlaps (clearance < -1e-4 m and < -0.01 m) over the whole run;
* RVO2's own Circle (250 agents, radius 200) and the sampled RVO step;
* RVO2 itself (its C++ 2.0.3, compiled inside the ``pyrvo`` wheel) on the same
  1,000-agent circle in the same run: only ``do_step`` is timed (setting the
  preferred velocities agent by agent from Python is not), which is RVO2's
  serial C++ throughput; the ratio animlib / RVO2 is printed.

The seed of the preferred-velocity perturbation is fixed (0).

Run: ``.venv/bin/python benchmarks/bench_rvo.py`` (about 3 minutes), or with ``--circle`` only the
250-agent comparison with RVO2 (target: animlib >= 0.25x RVO2).
"""

from __future__ import annotations

import os
import time

import numpy as np
from threadpoolctl import threadpool_limits

from animlib import rvo

RVO2_AGENT_STEPS_PER_S = 2.0e6
TARGET = RVO2_AGENT_STEPS_PER_S / 4


def _time_window(step, state, params, n_steps, **kwargs):
    start = time.perf_counter()
    for _ in range(n_steps):
        state = step(state, params, rvo.CIRCLE_TIME_STEP, **kwargs)
    elapsed = time.perf_counter() - start
    return state, elapsed / n_steps, rvo.min_clearance(state.positions, state.radii)


def _windows(step, state, params, n_windows, n_steps, **kwargs):
    times, clearances = [], []
    for _ in range(n_windows):
        state, per_step, clearance = _time_window(step, state, params, n_steps, **kwargs)
        times.append(per_step)
        clearances.append(clearance)
    return state, float(np.median(times)), float(np.min(clearances))


def _full_run(state, params, rng, max_steps=20000):
    elapsed, clearances = 0.0, []
    for _ in range(max_steps):
        start = time.perf_counter()
        state = rvo.orca_step(state, params, rvo.CIRCLE_TIME_STEP, rng=rng)
        elapsed += time.perf_counter() - start
        clearances.append(rvo.min_clearance(state.positions, state.radii))
        if rvo.goals_reached(state).all():
            break
    return state, elapsed, np.asarray(clearances)


def _rvo2_full_run(state, params, rng, max_steps=20000):
    """RVO2's Circle on the same start, perturbed as Circle.cpp does; time do_step only."""
    import pyrvo

    sim = pyrvo.RVOSimulator()
    sim.set_time_step(rvo.CIRCLE_TIME_STEP)
    sim.set_agent_defaults(params.neighbor_dist, params.max_neighbors, params.time_horizon,
                           10.0, float(state.radii[0]), params.max_speed)
    for position in state.positions:
        sim.add_agent((float(position[0]), float(position[1])))
    positions, goals = state.positions.copy(), state.goals
    n = len(positions)
    elapsed, steps = 0.0, 0
    for steps in range(1, max_steps + 1):
        preferred = rvo.preferred_velocities(positions, goals, params.pref_speed)
        angle = rng.uniform(0.0, 2.0 * np.pi, n)
        preferred = preferred + rng.uniform(0.0, 1e-4, n)[:, None] * np.column_stack(
            [np.cos(angle), np.sin(angle)])
        for i in range(n):
            sim.set_agent_pref_velocity(i, (float(preferred[i, 0]), float(preferred[i, 1])))
        start = time.perf_counter()
        sim.do_step()
        elapsed += time.perf_counter() - start
        for i in range(n):
            position = sim.get_agent_position(i)
            positions[i] = (position.x, position.y)
        if np.all(np.sum((positions - goals) ** 2, axis=1) <= state.radii**2):
            break
    return steps, elapsed


CIRCLE_RATIO_TARGET = 0.25


def circle_250():
    """RVO2's own Circle (250 agents, radius 200): animlib's ORCA and RVO2 over the full run, same process."""
    with threadpool_limits(1):
        state, params = rvo.circle_scenario()
        n = len(state.radii)
        ours, rvo2 = [], []
        for _ in range(3):  # three full runs each, interleaved; medians
            last, elapsed, clear = _full_run(state, params, np.random.default_rng(0))
            ours.append(len(clear) * n / elapsed)
            steps, rvo2_elapsed = _rvo2_full_run(state, params, np.random.default_rng(0))
            rvo2.append(steps * n / rvo2_elapsed)
    ours, rvo2 = float(np.median(ours)), float(np.median(rvo2))
    print(f"RVO2 Circle, 250 agents, full run ({len(clear)} steps): animlib ORCA {ours:.3g} agent-steps/s, "
          f"RVO2 2.0.3 C++ {rvo2:.3g} agent-steps/s, ratio {ours / rvo2:.2f} (target >= {CIRCLE_RATIO_TARGET}); "
          f"medians of 3 runs, single thread")
    return ours / rvo2


def main():
    rows, notes = [], []
    with threadpool_limits(1):
        start_state, params = rvo.circle_scenario(n_agents=1000, radius=800.0)
        n = len(start_state.radii)
        rng = np.random.default_rng(0)
        state, t_approach, c_approach = _windows(rvo.orca_step, start_state, params, 5, 40,
                                                 rng=rng)
        rows.append(("ORCA 1000 approach (steps 0-200)", n, t_approach, c_approach))
        for _ in range(2800):
            state = rvo.orca_step(state, params, rvo.CIRCLE_TIME_STEP, rng=rng)
        state, t_jam, c_jam = _windows(rvo.orca_step, state, params, 5, 20, rng=rng)
        rows.append(("ORCA 1000 central jam (steps 3000-3100)", n, t_jam, c_jam))

        last, elapsed, clear = _full_run(start_state, params, np.random.default_rng(0))
        steps = len(clear)
        rows.append((f"ORCA 1000 full run ({steps} steps)", n, elapsed / steps, clear.min()))
        notes.append(f"full run, 1000 agents: {int(rvo.goals_reached(last).sum())}/1000 at their "
                     f"goals after {steps} steps; steps with an overlap: "
                     f"{int((clear < -1e-4).sum())} (> 0.1 mm), {int((clear < -0.01).sum())} "
                     f"(> 1 cm); deepest {-clear.min():.3f} m of 2r = 3 m")

        rvo2_steps, rvo2_elapsed = _rvo2_full_run(start_state, params, np.random.default_rng(0))
        rows.append((f"RVO2 2.0.3 C++ full run ({rvo2_steps} steps)", n, rvo2_elapsed / rvo2_steps,
                     float("nan")))
        notes.append(f"same run: animlib ORCA / RVO2 C++ over the full 1000-agent run = "
                     f"{(n * steps / elapsed) / (n * rvo2_steps / rvo2_elapsed):.2f} "
                     f"(the issue's bar is 0.25)")

        small, small_params = rvo.circle_scenario()
        _, t_small, c_small = _windows(rvo.orca_step, small, small_params, 5, 40,
                                       rng=np.random.default_rng(0))
        rows.append(("ORCA RVO2 Circle 250 agents (approach)", 250, t_small, c_small))
        _, t_rvo, c_rvo = _windows(rvo.rvo_step, small, small_params, 5, 4,
                                   rng=np.random.default_rng(0))
        rows.append(("RVO sampled (250 cand.) 250 agents", 250, t_rvo, c_rvo))

    print(f"{'case':<42}{'agents':>7}{'ms/step':>10}{'agent-steps/s':>15}{'/ target':>10}"
          f"{'min clearance (m)':>19}")
    for name, n_agents, per_step, clearance in rows:
        rate = n_agents / per_step
        print(f"{name:<42}{n_agents:>7}{1e3 * per_step:>10.2f}{rate:>15.3g}{rate / TARGET:>10.2f}"
              f"{clearance:>19.3g}")
    for note in notes:
        print(note)
    print(f"target: {TARGET:.2g} agent-steps/s (a quarter of RVO2's serial C++, "
          f"{RVO2_AGENT_STEPS_PER_S:.2g}); medians of 5 windows, single thread")
    circle_250()
    _print_load()


def _print_load():
    load = os.getloadavg()
    print(f"machine load average (1, 5, 15 min) during the run: {load[0]:.1f}, {load[1]:.1f}, "
          f"{load[2]:.1f} on {os.cpu_count()} cores (shared machines: compare ratios, not absolutes)")


if __name__ == "__main__":
    import sys

    if "--circle" in sys.argv[1:]:  # only the 250-agent comparison (about 30 s)
        circle_250()
        _print_load()
    else:
        main()
