"""Spec of the review quiz on FK and IK, solutions/quiz_11/quiz_11.ipynb (10 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_11" / "quiz_11.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_11",
    notebook="quiz_11.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's end effector and Jacobian (literal values)",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_fk": 0, "test_jacobian": 0},
        ),
        Variant(
            name="absolute_second_angle",
            description="treats the second angle as absolute, not relative to the first link",
            patch={"answer_fk": lambda src: src.replace("np.cos(_a + _b)", "np.cos(_b)").replace("np.sin(_a + _b)", "np.sin(_b)")},
            expected={"test_fk": 0},
        ),
        Variant(
            name="jacobian_transposed",
            description="writes the Jacobian transposed (rows per joint)",
            patch={"answer_jacobian": lambda src: src.replace(
                "ANSWER_JACOBIAN = [[-LENGTHS[0] * np.sin(_a) - LENGTHS[1] * np.sin(_a + _b), -LENGTHS[1] * np.sin(_a + _b)],\n"
                "                   [LENGTHS[0] * np.cos(_a) + LENGTHS[1] * np.cos(_a + _b), LENGTHS[1] * np.cos(_a + _b)]]",
                "ANSWER_JACOBIAN = [[-LENGTHS[0] * np.sin(_a) - LENGTHS[1] * np.sin(_a + _b), LENGTHS[0] * np.cos(_a) + LENGTHS[1] * np.cos(_a + _b)],\n"
                "                   [-LENGTHS[1] * np.sin(_a + _b), LENGTHS[1] * np.cos(_a + _b)]]")},
            expected={"test_jacobian": 0},
        ),
        Variant(
            name="ccd_root_first",
            description="sweeps CCD from the root to the tip",
            patch={"answer_ccd": replace('"tip_to_root"', '"root_to_tip"')},
            expected={"test_ccd": 0},
        ),
    ],
)
