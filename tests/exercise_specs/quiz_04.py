"""Spec of the review quiz on shape blending and line-pair morphing, solutions/quiz_04/quiz_04.ipynb (10 points)."""

from . import QUIZ_ANSWER, REPO, ExerciseSpec, Variant, replace
from ._quiz import copied_patch

_SOURCE = REPO / "solutions" / "quiz_04" / "quiz_04.ipynb"

SPEC = ExerciseSpec(
    assignment="quiz_04",
    notebook="quiz_04.ipynb",
    mirrors={},
    input_makers={},
    visible_miss=QUIZ_ANSWER,
    variants=[
        Variant(
            name="copied_from_alice",
            description="hands in alice's u, v and X' (literal values)",
            patch=copied_patch(_SOURCE, "alice"),
            expected={"test_uv": 0, "test_x_prime": 0},
        ),
        Variant(
            name="sheet_misprint",
            description="uses the sheet's misprinted X' = P + u (Q' - P) + v Perp(Q' - P) / |Q' - P|",
            patch={"answer_x_prime": lambda src: src.replace(
                "_e = np.subtract(Q, P), np.subtract(Q_DST, P_DST)", "_e = np.subtract(Q, P), np.subtract(Q_DST, P)").replace(
                "np.asarray(P_DST) + _u * _e", "np.asarray(P) + _u * _e")},
            expected={"test_x_prime": 0},
        ),
        Variant(
            name="u_not_normalised",
            description="divides by |Q - P| instead of |Q - P|^2 for u (the length along the line, not the fraction)",
            patch={"answer_uv": replace("float(_w @ _d / (_d @ _d))", "float(_w @ _d / np.linalg.norm(_d))")},
            expected={"test_uv": 0},
        ),
        Variant(
            name="warp_and_dissolve",
            description="names image morphing's two steps instead of shape blending's two subproblems",
            patch={"answer_subproblems": replace('"b"', '"d"')},
            expected={"test_subproblems": 0},
        ),
    ],
)
