"""Spec of the review quiz on skinning and face IK, solutions/quiz_12/quiz_12.ipynb (13 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_12" / "quiz_12.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_12",
    notebook="quiz_12.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's radius, blended vertex and face weights (literal values)",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_candy": 0, "test_blend": 0, "test_face_ik": 0},
        ),
        Variant(
            name="full_angle_radius",
            description="gives |cos(theta)| for the collapse instead of |cos(theta / 2)|",
            patch={"answer_candy": replace("np.radians(TWIST_DEG) / 2", "np.radians(TWIST_DEG)")},
            expected={"test_candy": 0},
        ),
        Variant(
            name="weights_dropped",
            description="adds the two transformed copies without the weights",
            patch={"answer_blend": replace(
                "WEIGHT * _rz(BONE_ANGLES_DEG[0]) @ VERTEX + (1 - WEIGHT) * _rz(BONE_ANGLES_DEG[1]) @ VERTEX",
                "_rz(BONE_ANGLES_DEG[0]) @ VERTEX + _rz(BONE_ANGLES_DEG[1]) @ VERTEX")},
            expected={"test_blend": 0},
        ),
        Variant(
            name="face_weights_swapped",
            description="gives the weights in the wrong order, [C2, C1]",
            patch={"answer_face_ik": replace("ANSWER_FACE_WEIGHTS = [1.0 - _c2, _c2]", "ANSWER_FACE_WEIGHTS = [_c2, 1.0 - _c2]")},
            expected={"test_face_ik": 0},
        ),
        Variant(
            name="rigid_fix",
            description="believes rigid binding avoids the collapse (it cracks the joint instead)",
            patch={"answer_fix": replace('"dqs"', '"rigid"')},
            expected={"test_fix": 0},
        ),
    ],
)
