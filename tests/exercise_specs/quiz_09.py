"""Spec of the review quiz on continuum crowds, solutions/quiz_09/quiz_09.ipynb (10 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_09" / "quiz_09.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_09",
    notebook="quiz_09.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's unit cost and potential (literal values)",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_unit_cost": 0, "test_potential": 0},
        ),
        Variant(
            name="discomfort_not_divided",
            description="adds the discomfort term without dividing it by the speed",
            patch={"answer_unit_cost": replace("(ALPHA * SPEED + BETA + GAMMA * DISCOMFORT) / SPEED",
                                               "(ALPHA * SPEED + BETA) / SPEED + GAMMA * DISCOMFORT")},
            expected={"test_unit_cost": 0},
        ),
        Variant(
            name="potential_is_distance",
            description="gives the distance itself as the potential (forgets the cost)",
            patch={"answer_potential": "ANSWER_POTENTIAL = DISTANCE\n"},
            expected={"test_potential": 0},
        ),
        Variant(
            name="pairwise_vo",
            description="believes continuum crowds solve pairwise velocity obstacles",
            patch={"answer_collisions": replace('"b"', '"a"')},
            expected={"test_collisions": 0},
        ),
    ],
)
