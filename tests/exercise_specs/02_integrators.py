"""Spec of the integrators exercise, solutions/02_integrators/integrators.ipynb (20 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _pendulum(x, v):
    return -np.sin(x)


def _damped(x, v):
    return -x - 0.4 * v


def _step_args(rng):
    acceleration = (_pendulum, _damped)[int(rng.integers(2))]
    return rng.normal(size=(16, 3)), rng.normal(size=(16, 3)), acceleration, float(rng.uniform(0.01, 0.5))


def _integrate_args(rng):
    from animlib.integrators import rk4_step, velocity_verlet_step

    step = (rk4_step, velocity_verlet_step)[int(rng.integers(2))]
    return step, rng.normal(size=(4, 2)), rng.normal(size=(4, 2)), _damped, 0.05, int(rng.integers(0, 30))


SPEC = ExerciseSpec(
    assignment="02_integrators",
    notebook="integrators.ipynb",
    mirrors={
        "symplectic_euler_step": "animlib.integrators.symplectic_euler_step",
        "velocity_verlet_step": "animlib.integrators.velocity_verlet_step",
        "integrate": "animlib.integrators.integrate",
    },
    input_makers={
        "symplectic_euler_step": _step_args,
        "velocity_verlet_step": _step_args,
        "integrate": _integrate_args,
    },
    variants=[
        Variant(
            name="explicit_euler_position",
            description="symplectic Euler that moves x with the old velocity: plain explicit Euler, "
            "which gains energy every step",
            patch={"symplectic_euler_step": replace("x_next = x + dt * v_next", "x_next = x + dt * v")},
            expected={"test_symplectic_euler": 0, "test_symplectic_euler_energy": 0},
        ),
        Variant(
            name="verlet_stale_acceleration",
            description="velocity Verlet that reuses a(t) in step 4 instead of computing a(t+h)",
            patch={"velocity_verlet_step": replace(
                "np.asarray(acceleration(x_next, v_half), dtype=float)",
                "np.asarray(acceleration(x, v), dtype=float)")},
            expected={"test_velocity_verlet": 0, "test_velocity_verlet_energy_order": 0},
        ),
        Variant(
            name="verlet_old_velocity_in_force",
            description="velocity Verlet that evaluates a(t+h) with v(t) instead of the half-step "
            "velocity: right for position-only forces, wrong with drag",
            patch={"velocity_verlet_step": replace("acceleration(x_next, v_half)", "acceleration(x_next, v)")},
            expected={"test_velocity_verlet": 0},
        ),
        Variant(
            name="integrate_drops_first_state",
            description="integrate returns the states after each step but not the initial one",
            patch={"integrate": replace_solution(
                "x = np.asarray(x0, dtype=float)\n"
                "v = np.asarray(v0, dtype=float)\n"
                "xs, vs = [], []\n"
                "for k in range(n_steps):\n"
                "    x, v = step(x, v, acceleration, dt, **step_kwargs)\n"
                "    xs.append(x)\n"
                "    vs.append(v)\n"
                "return np.array(xs), np.array(vs)")},
            expected={"test_integrate": 0},
        ),
        Variant(
            name="uses_animlib_integrators",
            visible_miss=FORBIDDEN_IMPORT,
            description="symplectic Euler delegates to animlib.integrators (forbidden)",
            patch={"symplectic_euler_step": replace_solution(
                "from animlib import integrators\n\n"
                "return integrators.symplectic_euler_step(x, v, acceleration, dt)")},
            expected={"test_symplectic_euler": 0, "test_symplectic_euler_energy": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="RK4 counted as energy-conserving, the sheet's v(h) taken literally, "
            "the growth factor per step taken as 1 + omega h",
            patch={
                "answer_bounded": 'ANSWER_BOUNDED = {"symplectic_euler", "velocity_verlet", "rk4"}',
                "answer_typo": 'ANSWER_TYPO = "a"',
                "answer_growth": "ANSWER_GROWTH = 1.2",
            },
            expected={"test_answer_bounded": 0, "test_answer_typo": 0, "test_answer_growth": 0},
        ),
    ],
)
