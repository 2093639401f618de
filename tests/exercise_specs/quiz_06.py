"""Spec of the review quiz on flocking and steering, solutions/quiz_06/quiz_06.ipynb (10 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_06" / "quiz_06.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_06",
    notebook="quiz_06.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's predicted point and steering (literal values)",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_predicted": 0, "test_steering": 0},
        ),
        Variant(
            name="seek_the_present",
            description="seeks the quarry's present position (plain seek, no prediction) for the steering",
            patch={"answer_steering": replace(
                "np.add(QUARRY, HORIZON * np.asarray(QUARRY_VEL)) - np.asarray(PURSUER)",
                "np.asarray(QUARRY) - np.asarray(PURSUER)")},
            expected={"test_steering": 0},
        ),
        Variant(
            name="desired_velocity_only",
            description="gives the desired velocity and forgets to subtract the current one",
            patch={"answer_steering": replace(" - np.asarray(PURSUER_VEL))", ")")},
            expected={"test_steering": 0},
        ),
        Variant(
            name="centering_first",
            description="puts flock centering first",
            patch={"answer_priority": 'ANSWER_PRIORITY = ["flock_centering", "velocity_matching", "collision_avoidance"]\n'},
            expected={"test_priority": 0},
        ),
    ],
)
