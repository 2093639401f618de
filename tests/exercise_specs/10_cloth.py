"""Spec of the cloth exercise, solutions/10_cloth/cloth.ipynb (23 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _spring_args(rng):
    n = int(rng.integers(1, 20))
    xi, xj, vi, vj = rng.normal(size=(4, n, 3))
    return xi, xj, vi, vj, rng.uniform(1, 100, n), rng.uniform(0.1, 3.0, n), rng.uniform(0, 5, n)


def _step_args(rng):
    from animlib import cloth

    state, params = cloth.build_grid_cloth((4, 5), pinned="top_corners", stiffness=(300, 200, 30),
                                           damping=(1, 1, 0.1))
    x = state.positions + 0.02 * rng.normal(size=state.positions.shape)
    v = rng.normal(size=x.shape)
    return (x, v, params.springs, params.rest_lengths, params.stiffness, params.damping, params.inv_mass,
            params.gravity, float(rng.uniform(1e-4, 1e-2)))


def _catenary_args(rng):
    span = rng.uniform(0.1, 5.0, int(rng.integers(1, 30)))
    return span, span * rng.uniform(1.001, 6.0, span.shape)


SPEC = ExerciseSpec(
    assignment="10_cloth",
    notebook="cloth.ipynb",
    mirrors={
        "spring_force": "animlib.cloth.spring_force",
        "spring_jacobians": "animlib.cloth.spring_jacobians",
        "mass_spring_step": "animlib.cloth.mass_spring_step",
        "catenary_parameter": "animlib.cloth.catenary_parameter",
    },
    input_makers={
        "spring_force": _spring_args,
        "spring_jacobians": _spring_args,
        "mass_spring_step": _step_args,
        "catenary_parameter": _catenary_args,
    },
    variants=[
        Variant(
            name="explicit_euler_position",
            description="the step moves x with the old velocity: plain explicit Euler, not the sheet's step",
            patch={"mass_spring_step": replace("x_next = x + dt * v_next", "x_next = x + dt * v")},
            expected={"test_step": 0},
        ),
        Variant(
            name="jacobian_without_transverse_term",
            description="df_i/dx_j = k u u^T only: the geometric-stiffness term k (1 - L/l)(I - u u^T) is dropped",
            patch={"spring_jacobians": replace(
                "dfdx = k * uu + k * (1.0 - ratio) * (np.eye(3) - uu)", "dfdx = k * uu")},
            expected={"test_spring_jacobians": 0, "test_spring_jacobians_fd": 0},
        ),
        Variant(
            name="force_direction_flipped",
            description="u taken from j to i: every spring pushes when stretched (and the step built on it breaks)",
            patch={"spring_force": replace("d = xj - xi", "d = xi - xj")},
            expected={"test_spring_force": 0, "test_spring_force_laws": 0, "test_step": 0},
        ),
        Variant(
            name="damping_on_full_velocity",
            description="damping c (v_j - v_i) on the whole relative velocity, not only its component along the spring",
            patch={"spring_force": replace_solution(
                "xi, xj = np.asarray(xi, dtype=float), np.asarray(xj, dtype=float)\n"
                "vi, vj = np.asarray(vi, dtype=float), np.asarray(vj, dtype=float)\n"
                "d = xj - xi\n"
                "length = np.linalg.norm(d, axis=-1)\n"
                "u = d / length[..., None]\n"
                "elastic = (np.asarray(stiffness) * (length - np.asarray(rest_length)))[..., None] * u\n"
                "return elastic + np.asarray(damping)[..., None] * (vj - vi)")},
            expected={"test_spring_force": 0, "test_step": 0},
        ),
        Variant(
            name="pinned_particles_fall",
            description="gravity added to every particle, pinned ones included",
            patch={"mass_spring_step": replace(
                "a = inv_mass[:, None] * force + np.where(free, np.asarray(gravity, dtype=float), 0.0)",
                "a = inv_mass[:, None] * force + np.asarray(gravity, dtype=float)")},
            expected={"test_step": 0, "test_step_pinned": 0},
        ),
        Variant(
            name="uses_animlib_cloth",
            visible_miss=FORBIDDEN_IMPORT,
            description="the spring force delegates to animlib.cloth (forbidden)",
            patch={"spring_force": replace_solution(
                "from animlib import cloth\n\n"
                "return cloth.spring_force(xi, xj, vi, vj, stiffness, rest_length, damping)")},
            # the grader forbids animlib in the student's process: every cell that calls it fails
            expected={"test_spring_force": 0, "test_spring_force_laws": 0, "test_step": 0, "test_step_pinned": 0},
        ),
        Variant(
            name="catenary_without_the_halves",
            description="a sinh(d / a) = L instead of 2a sinh(d / 2a) = L (the half-span forgotten)",
            patch={"catenary_parameter": replace("return span / (2.0 * t)", "return span / (4.0 * t)")},
            expected={"test_catenary": 0},
        ),
        Variant(
            name="catenary_returns_t",
            description="returns t = d / (2a), the bisection variable, instead of a",
            patch={"catenary_parameter": replace("return span / (2.0 * t)", "return t")},
            expected={"test_catenary": 0},
        ),
        Variant(
            name="catenary_bracket_too_small",
            description="bisection on [0, 1]: for slack threads (L/d > sinh(1)/1 = 1.175) the root lies outside and a is wrong",
            patch={"catenary_parameter": replace("high = 1.0 + 2.0 * np.log1p(2.0 * ratio)  # sinh(high) / high > ratio",
                                                 "high = np.ones(ratio.shape)")},
            expected={"test_catenary": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="gravity's accuracy blamed for the small steps, shear springs dropped, Provot's pi sqrt(M/K) as the limit",
            patch={
                "answer_small_steps": 'ANSWER_SMALL_STEPS = "b"',
                "answer_choi_ko": 'ANSWER_CHOI_KO = "a"',
                "answer_critical_step": "ANSWER_CRITICAL_STEP = float(np.pi * np.sqrt(0.01 / 100))",
            },
            expected={"test_answer_small_steps": 0, "test_answer_choi_ko": 0, "test_answer_critical_step": 0},
        ),
    ],
)
