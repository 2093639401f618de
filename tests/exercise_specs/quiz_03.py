"""Spec of the review quiz on rotations, solutions/quiz_03/quiz_03.ipynb (10 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_03" / "quiz_03.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_03",
    notebook="quiz_03.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's slerp and matrix (literal values): wrong for this student's angles",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_slerp": 0, "test_gimbal": 0},
        ),
        Variant(
            name="slerp_full_angle",
            description="uses the rotation angle as the quaternions' angle theta (forgets the half angle)",
            patch={"answer_slerp": replace("np.radians(THETA_DEG) / 2", "np.radians(THETA_DEG)")},
            expected={"test_slerp": 0},
        ),
        Variant(
            name="gimbal_degrees",
            description="feeds the angle r + h to np.cos and np.sin in degrees",
            patch={"answer_gimbal": replace("np.radians(HEADING_DEG + ROLL_DEG)", "HEADING_DEG + ROLL_DEG")},
            expected={"test_gimbal": 0},
        ),
        Variant(
            name="trace_fails_at_zero",
            description="believes the trace formula fails near the identity",
            patch={"answer_trace": replace('"180"', '"0"')},
            expected={"test_trace": 0},
        ),
    ],
)
