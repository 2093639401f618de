"""Spec of the review quiz on particle systems, solutions/quiz_05/quiz_05.ipynb (10 points, per-student numbers)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_05" / "quiz_05.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_05",
    notebook="quiz_05.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's bounce height and plane test (literal values)",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_apex": 0, "test_plane": 0},
        ),
        Variant(
            name="restitution_not_squared",
            description="multiplies the height by e per bounce instead of e^2 (the velocity, not the energy, scales by e)",
            patch={"answer_apex": replace("2 * BOUNCE", "BOUNCE")},
            expected={"test_apex": 0},
        ),
        Variant(
            name="plane_sign_flipped",
            description="computes N . (P0 - P): the sign of the collision test flipped",
            patch={"answer_plane": replace("np.subtract(POINT, [1.0, 2.0, 0.0])", "np.subtract([1.0, 2.0, 0.0], POINT)")},
            expected={"test_plane": 0},
        ),
        Variant(
            name="wrong_assumption",
            description="picks 'particles do not collide with each other', which the sheet does assume",
            patch={"answer_assumption": replace('"c"', '"a"')},
            expected={"test_assumption": 0},
        ),
    ],
)
