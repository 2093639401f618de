"""A measured comparison of the cloth methods (the sheet's 各种方法的比较 table)."""

from __future__ import annotations

import dataclasses
import time
import warnings

import numpy as np

from .._validation import check_scalar
from ..errors import DivergenceError, StabilityWarning
from .integrate import STEPS, simulate
from .model import build_choi_ko_cloth, build_grid_cloth
from .forces import strains, total_energy
from .stability import critical_time_step
from .weil import weil_drape

__all__ = ["compare_methods"]


def _stable_at(state, params, method, dt, n_steps):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StabilityWarning)
            simulate(STEPS[method], state, params, dt, n_steps)
        return True
    except DivergenceError:
        return False


def compare_methods(shape=(12, 12), *, stiffness=1000.0, damping=0.5, duration=0.5, frame=1 / 30,
                    safety=0.9):
    """Simulate one hanging cloth with every method and measure speed, stability and look.

    The cloth (``shape`` particles over 1 m x 1 m, pinned at its two top
    corners, falling from horizontal) is run for ``duration`` simulated seconds:
    explicit methods at ``safety`` times their computed critical step, implicit
    ones at the frame step.  Weil's geometric drape is timed on the same
    vertex count.

    Parameters
    ----------
    shape : (int, int)
        Grid of the cloth.
    stiffness, damping : float
        Structural/shear values; bend springs get a tenth.
    duration : float
        Simulated seconds per run.
    frame : float
        The frame step (s) at which stability is tested.
    safety : float
        Fraction of the critical step used by the explicit methods.

    Returns
    -------
    list of dict
        One row per method with ``method``, ``step_s`` (time step used),
        ``steps_per_frame``, ``wall_s_per_sim_s`` (seconds of computation per
        simulated second, single run; for Weil's row the time of the whole drape), ``stable_at_frame_step`` (does a run at
        ``frame`` stay finite for 1 s), ``max_strain`` (largest spring
        elongation over the run, sampled once a frame: Provot's super-elasticity)
        and ``final_kinetic_J`` (kinetic energy left at the end: implicit Euler's
        numerical damping shows as a smaller value).

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> rows = compare_methods((4, 4), duration=0.02)
    >>> [r["stable_at_frame_step"] for r in rows if "implicit" in r["method"]]
    [True, True]
    """
    duration = check_scalar(duration, "duration", low=0.0, low_inclusive=False)
    frame = check_scalar(frame, "frame", low=0.0, low_inclusive=False)
    k = (stiffness, stiffness, 0.1 * stiffness)
    c = (damping, damping, 0.1 * damping)
    base_state, base = build_grid_cloth(shape, pinned="top_corners", stiffness=k, damping=c)
    _, choi_ko = build_choi_ko_cloth(shape, pinned="top_corners", stiffness=(stiffness,) * 3, damping=c,
                                     bending_stiffness=1e-5)
    rows = []

    # geometric: Weil's catenary drape from the same two corners and the bottom edge's loose ends
    levels = int(np.ceil(np.log2(max(shape[0] * shape[1] / 2, 1))))
    uv = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    hang = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.8, 0.3, -0.6], [0.2, 0.3, -0.6]])
    start = time.perf_counter()
    weil_drape(uv, hang, [[0, 1, 2], [0, 2, 3]], levels=levels)
    rows.append({"method": "Weil catenaries (geometric)", "step_s": float("nan"), "steps_per_frame": 0,
                 "wall_s_per_sim_s": (time.perf_counter() - start), "stable_at_frame_step": True,
                 "max_strain": float("nan"), "final_kinetic_J": float("nan")})

    soft = dataclasses.replace(base, stiffness=base.stiffness / 20.0, damping=base.damping / 20.0)
    runs = [
        ("explicit Euler", base, "explicit"),
        ("symplectic Euler (the sheet's 'explicit')", base, "symplectic"),
        ("symplectic Euler, springs 20x softer", soft, "symplectic"),
        ("Provot: 20x softer + 10 % constraint", soft, "provot"),
        ("Baraff & Witkin implicit", base, "implicit"),
        ("Choi & Ko implicit (buckling)", choi_ko, "implicit"),
    ]
    frame_steps = int(round(1.0 / frame))
    for name, params, method in runs:
        dt = frame if method == "implicit" else safety * critical_time_step(method, params)
        n_steps = max(int(np.ceil(duration / dt)), 1)
        every = max(int(round(frame / dt)), 1)
        stable = _stable_at(base_state, params, method, frame, frame_steps)
        start = time.perf_counter()
        try:
            states = simulate(STEPS[method], base_state, params, dt, n_steps, record_every=every).states
            wall = (time.perf_counter() - start) / (n_steps * dt)
            max_strain = max(float(strains(s.positions, params).max()) for s in states)
            kinetic = total_energy(states[-1], params)["kinetic"]
        except DivergenceError:
            wall, max_strain, kinetic = float("nan"), float("nan"), float("nan")
        rows.append({"method": name, "step_s": dt, "steps_per_frame": int(np.ceil(frame / dt - 1e-9)),
                     "wall_s_per_sim_s": wall, "stable_at_frame_step": stable,
                     "max_strain": max_strain, "final_kinetic_J": kinetic})
    return rows
