"""Spec of the review quiz on RVO, solutions/quiz_08/quiz_08.ipynb (10 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_08" / "quiz_08.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_08",
    notebook="quiz_08.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's apex and angle (literal values)",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_apex": 0, "test_half_angle": 0},
        ),
        Variant(
            name="plain_vo_apex",
            description="gives the apex of the plain velocity obstacle, v_B, not (v_A + v_B) / 2",
            patch={"answer_apex": replace("[(a + b) / 2 for a, b in zip(VEL_A, VEL_B)]", "list(VEL_B)")},
            expected={"test_apex": 0},
        ),
        Variant(
            name="arctan_opening",
            description="uses arctan(r / d) for the half angle (a leg through the disc's edge point, not a tangent)",
            patch={"answer_half_angle": replace("np.arcsin(RADIUS_SUM / DISTANCE)", "np.arctan(RADIUS_SUM / DISTANCE)")},
            expected={"test_half_angle": 0},
        ),
        Variant(
            name="narrower_cone",
            description="thinks RVO exists to make the cone narrower",
            patch={"answer_why": replace('"b"', '"a"')},
            expected={"test_why": 0},
        ),
    ],
)
