"""Spec of the review quiz on integrators, solutions/quiz_02/quiz_02.ipynb (10 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_02" / "quiz_02.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_02",
    notebook="quiz_02.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's numeric answers (literal values): wrong for this student's numbers, "
            "right on the question without per-student numbers",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_h_crit": 0, "test_verlet_energy": 0},
        ),
        Variant(
            name="provot_rule",
            description="takes Provot's rule of thumb pi sqrt(M/K) for the exact critical step 2 sqrt(M/K)",
            patch={"answer_h_crit": replace("2.0 * np.sqrt(MASS / STIFFNESS)", "np.pi * np.sqrt(MASS / STIFFNESS)")},
            expected={"test_h_crit": 0},
        ),
        Variant(
            name="explicit_euler_energy",
            description="gives explicit Euler's energy growth (omega h)^2 instead of Verlet's (omega h)^2 / 4",
            patch={"answer_verlet_energy": replace("STEP ** 2 / 4", "STEP ** 2")},
            expected={"test_verlet_energy": 0},
        ),
        Variant(
            name="verlet_always_unstable",
            description="names velocity Verlet as unstable for every step",
            patch={"answer_unstable": replace('"explicit_euler"', '"velocity_verlet"')},
            expected={"test_unstable": 0},
        ),
    ],
)
