"""Spec of the shape-blending and morphing exercise, solutions/04_morphing/morphing.ipynb (20 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _star(rng):
    n = int(rng.integers(4, 14))
    angles = np.sort(rng.uniform(0, 2 * np.pi, n)) + np.linspace(0, 0.3 / n, n)
    polygon = (1 + rng.random(n))[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return (polygon if rng.random() < 0.5 else polygon[::-1],)


def _tweak_inputs(rng):
    n = int(rng.integers(3, 20))
    return np.cumsum(rng.uniform(0.2, 1.5, n)), rng.uniform(0.5, 2.0, n), rng.uniform(1e-3, 1.0, n)


_UNSIGNED = (
    "unit = edges / lengths[:, None]\n"
    "    thetas = np.arccos(np.clip(np.sum(unit[:-1] * unit[1:], axis=1), -1.0, 1.0))"
)

SPEC = ExerciseSpec(
    assignment="04_morphing",
    notebook="morphing.ipynb",
    mirrors={
        "intrinsic_pairs": "animlib.blending.intrinsic_pairs",
        "lagrange_multipliers": "animlib.blending.lagrange_multipliers",
        "tweaks_from_multipliers": "animlib.blending.tweaks_from_multipliers",
        "map_one_pair": "animlib.morphing.line_pair_map",
    },
    input_makers={
        "intrinsic_pairs": _star,
        "lagrange_multipliers": _tweak_inputs,
        "tweaks_from_multipliers": lambda rng: (lambda a, b, c: (a, c, rng.normal(size=2)))(*_tweak_inputs(rng)),
        "map_one_pair": lambda rng: (rng.uniform(-50, 150, (40, 2)), rng.uniform(0, 100, (2, 2)),
                                     rng.uniform(0, 100, (2, 2))),
    },
    variants=[
        Variant(
            name="unsigned_turns",
            description="turns from arccos of the dot product: right for convex counter-clockwise polygons, "
            "but every turn comes out positive",
            patch={"intrinsic_pairs": replace(
                "thetas = (np.diff(direction) + np.pi) % (2 * np.pi) - np.pi", _UNSIGNED)},
            expected={"test_intrinsic_turns": 0},
        ),
        Variant(
            name="sheet_lagrangian_without_s0",
            description="the sheet's Lagrangian Phi(lambda, S_1..S_m): no weight and no tweak for edge 0; "
            "the in-between still closes, but edge 0 keeps its excess",
            patch={"lagrange_multipliers": replace(
                "w = np.asarray(length_scales, dtype=float) ** 2",
                "w = np.asarray(length_scales, dtype=float) ** 2\n    w[0] = 0.0  # no S_0, as on the sheet")},
            expected={"test_lagrange_multipliers": 0},
        ),
        Variant(
            name="u_v_without_factor_2",
            description="U and V without the factor 2 from dPhi/dS_i: the tweaks are half as large and the "
            "polygon does not close",
            patch={"lagrange_multipliers": replace("U = 2.0 * np.sum(base * c)\n    V = 2.0 * np.sum(base * s)",
                                                   "U = np.sum(base * c)\n    V = np.sum(base * s)")},
            expected={"test_lagrange_multipliers": 0},
        ),
        Variant(
            name="tweak_sign_flipped",
            description="S_i = +1/2 L_AB^2 (...): the sign lost when solving dPhi/dS_i = 0; the tweaks push the "
            "turtle further from closing",
            patch={"tweaks_from_multipliers": replace("return -0.5 * w", "return 0.5 * w")},
            expected={"test_edge_tweaks": 0},
        ),
        Variant(
            name="sheet_typo_x_prime",
            description="the sheet's printed X' = P + u (Q' - P) + v Perp(Q' - P) / |Q' - P|",
            patch={"map_one_pair": replace(
                "return p2 + u[:, None] * d2 + v[:, None] * perp2 / np.linalg.norm(d2)",
                "typo = q2 - p\n    return p + u[:, None] * typo + v[:, None] * np.array([-typo[1], typo[0]]) / np.linalg.norm(typo)")},
            expected={"test_one_pair": 0},
        ),
        Variant(
            name="v_not_normalised",
            description="v = (X - P) . Perp(Q - P) without dividing by |Q - P|: the offset grows with the line's length",
            patch={"map_one_pair": replace("v = (points - p) @ perp / np.linalg.norm(d)", "v = (points - p) @ perp")},
            expected={"test_one_pair": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="edge tweaking named as a sub-problem; hair style put in the coarse styles "
            "(visible tests check only the answers' form, by design: only the hidden test knows the answer)",
            patch={
                "answer_subproblems": 'ANSWER_SUBPROBLEMS = {"vertex correspondence", "edge tweaking"}',
                "answer_styles": 'ANSWER_STYLES = {"pose": "coarse", "hair style": "coarse", "colour": "fine"}',
            },
            expected={"test_answer_subproblems": 0, "test_answer_styles": 0},
        ),
        Variant(
            name="uses_animlib_morphing",
            visible_miss=FORBIDDEN_IMPORT,
            description="map_one_pair delegates to animlib.morphing (forbidden) and is otherwise right "
            "(its results are correct, so only the hidden groundrule check can catch it)",
            patch={"map_one_pair": replace_solution(
                "import animlib.morphing\n\nreturn animlib.morphing.line_pair_map(points, line_from, line_to)")},
            expected={"test_one_pair": 0},
        ),
    ],
)
