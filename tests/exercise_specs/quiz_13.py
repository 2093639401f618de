"""Spec of the review quiz on deformation, solutions/quiz_13/quiz_13.ipynb (10 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_13" / "quiz_13.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_13",
    notebook="quiz_13.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's determinant and twisted point (literal values)",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_taper_det": 0, "test_twist": 0},
        ),
        Variant(
            name="taper_det_r",
            description="gives r instead of r^2 (forgets that two axes are scaled)",
            patch={"answer_taper_det": replace("** 2)", ")")},
            expected={"test_taper_det": 0},
        ),
        Variant(
            name="twist_clockwise",
            description="rotates (x, y) by -theta (the sine terms' signs swapped)",
            patch={"answer_twist": lambda src: src.replace("- POINT[1] * np.sin(_theta)", "+ POINT[1] * np.sin(_theta)").replace(
                "POINT[0] * np.sin(_theta) + POINT[1]", "-POINT[0] * np.sin(_theta) + POINT[1]")},
            expected={"test_twist": 0},
        ),
        Variant(
            name="iterative_solve",
            description="names EFFD's own drawback (an iterative solve per point) as FFD's",
            patch={"answer_ffd_cons": replace('"b"', '"c"')},
            expected={"test_ffd_cons": 0},
        ),
    ],
)
