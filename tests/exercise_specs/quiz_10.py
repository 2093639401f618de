"""Spec of the review quiz on cloth, solutions/quiz_10/quiz_10.ipynb (10 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_10" / "quiz_10.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_10",
    notebook="quiz_10.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's sag and spring counts (literal values)",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_sag": 0, "test_springs": 0},
        ),
        Variant(
            name="sag_without_minus_one",
            description="gives a cosh(d/2a), the height of the end points above the catenary's base, not the sag",
            patch={"answer_sag": replace("(np.cosh(SPAN / (2 * _a)) - 1)", "np.cosh(SPAN / (2 * _a))")},
            expected={"test_sag": 0},
        ),
        Variant(
            name="shear_counted_once",
            description="counts one diagonal per grid cell instead of two",
            patch={"answer_springs": replace("2 * (ROWS - 1) * (COLS - 1)", "(ROWS - 1) * (COLS - 1)")},
            expected={"test_springs": 0},
        ),
        Variant(
            name="explicit_row",
            description="picks the explicit method's row for the implicit one",
            patch={"answer_table": replace('"implicit"', '"explicit"')},
            expected={"test_table": 0},
        ),
    ],
)
