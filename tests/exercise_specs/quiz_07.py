"""Spec of the review quiz on the social force model, solutions/quiz_07/quiz_07.ipynb (10 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_07" / "quiz_07.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_07",
    notebook="quiz_07.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's herding direction and driving force (literal values)",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_herding": 0, "test_driving": 0},
        ),
        Variant(
            name="herding_not_normalised",
            description="forgets Norm[...]: the mixed direction is shorter than 1",
            patch={"answer_herding": replace("list(_mix / np.linalg.norm(_mix))", "list(_mix)")},
            expected={"test_herding": 0},
        ),
        Variant(
            name="driving_times_tau",
            description="multiplies by the relaxation time instead of dividing",
            patch={"answer_driving": replace(") / TAU)", ") * TAU)")},
            expected={"test_driving": 0},
        ),
        Variant(
            name="physical_forces",
            description="picks gravity, friction and wind",
            patch={"answer_factors": replace('"b"', '"a"')},
            expected={"test_factors": 0},
        ),
    ],
)
