"""Spec of the continuum-crowds exercise, solutions/09_continuum_crowds/continuum.ipynb (6 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _upwind_args(rng):
    n = int(rng.integers(1, 60))
    phi_x, phi_y = rng.uniform(0, 3, n), rng.uniform(0, 3, n)
    phi_x[rng.uniform(size=n) < 0.1] = np.inf
    return phi_x, phi_y, rng.uniform(0.2, 2, n), rng.uniform(0.2, 2, n)


SPEC = ExerciseSpec(
    assignment="09_continuum_crowds",
    notebook="continuum.ipynb",
    mirrors={"upwind_update": "animlib.continuum.upwind_update"},
    input_makers={"upwind_update": _upwind_args},
    variants=[
        Variant(
            name="always_two_sided",
            description="the two-sided root used even when it is not causal (a neighbour far above the other)",
            patch={"upwind_update": replace("return np.where(causal, two_sided, one_sided)",
                                            "return np.where(np.isfinite(phi_x) & np.isfinite(phi_y), two_sided, one_sided)")},
            expected={"test_upwind_update": 0},
        ),
        Variant(
            name="smaller_root",
            description="the smaller root of the quadratic (minus the square root): below the neighbours, not causal",
            patch={"upwind_update": replace("+ cost_x * cost_y * root) / total", "- cost_x * cost_y * root) / total")},
            expected={"test_upwind_update": 0},
        ),
        Variant(
            name="inf_not_handled",
            description="no isfinite test: an axis without a neighbour (inf) turns the two-sided root into NaN",
            patch={"upwind_update": replace(
                "causal = (phi_y <= phi_x + cost_x) & (phi_x <= phi_y + cost_y) & np.isfinite(phi_x) & np.isfinite(phi_y)",
                "causal = (phi_y <= phi_x + cost_x) & (phi_x <= phi_y + cost_y)")},
            expected={"test_upwind_update": 0},
        ),
        Variant(
            name="uses_animlib_continuum",
            visible_miss=FORBIDDEN_IMPORT,
            description="delegates to animlib.continuum (forbidden)",
            patch={"upwind_update": replace_solution(
                "from animlib import continuum\n\nreturn continuum.upwind_update(phi_x, phi_y, cost_x, cost_y)")},
            expected={"test_upwind_update": 0},
        ),
        Variant(
            name="wrong_answer",
            visible_miss=CONCEPT_ANSWER,
            description="the recomputation blamed on fast marching's accuracy",
            patch={"answer_recompute": 'ANSWER_RECOMPUTE = "b"'},
            expected={"test_answer_recompute": 0},
        ),
    ],
)
