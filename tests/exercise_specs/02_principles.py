"""Spec of the keyframes exercise, solutions/02_principles/principles.ipynb (14 points)."""

import numpy as np

from . import CONCEPT_ANSWER, ExerciseSpec, Variant, replace


def _keys(rng):
    k = int(rng.integers(3, 8))
    times = np.cumsum(rng.uniform(0.1, 2.0, k))
    return times, rng.normal(size=(k, 2)), np.sort(rng.uniform(times[0], times[-1], 30))


def _directions(rng):
    return rng.normal(size=(20, 3)) * rng.uniform(0.2, 5, size=(20, 1)), np.exp(rng.uniform(-1, 1, 20))


SPEC = ExerciseSpec(
    assignment="02_principles",
    notebook="principles.ipynb",
    mirrors={
        "ease_in_out": "animlib.keyframes.ease_in_out",
        "interpolate": "animlib.keyframes.interpolate",
        "squash_stretch": "animlib.keyframes.squash_stretch",
    },
    input_makers={
        "ease_in_out": lambda rng: (rng.uniform(0, 1, 64), float(rng.uniform(1, 4))),
        "interpolate": _keys,
        "squash_stretch": _directions,
    },
    variants=[
        Variant(
            name="uniform_tangents",
            description="the classic (p[i+1] - p[i-1]) / 2 tangents: right for unit-spaced keys only "
            "(the visible line test with uneven times catches it)",
            patch={"interpolate": replace(
                "tangents[1:-1] = (values[2:] - values[:-2]) / (times[2:] - times[:-2])[:, None]",
                "tangents[1:-1] = (values[2:] - values[:-2]) / 2")},
            expected={"test_interpolate_uneven": 0},
        ),
        Variant(
            name="squash_one_over_s",
            description="squashes the cross-section by 1/s instead of 1/sqrt(s): the volume shrinks to 1/s",
            patch={"squash_stretch": replace("(np.eye(3) - outer) / np.sqrt(s)", "(np.eye(3) - outer) / s")},
            expected={"test_squash_stretch": 0, "test_squash_stretch_volume": 0},
        ),
        Variant(
            name="direction_not_normalised",
            description="uses the direction as given: right only for unit vectors (the visible test's (0, 3, 4) catches it)",
            patch={"squash_stretch": replace(
                "d = direction / np.linalg.norm(direction, axis=-1, keepdims=True)", "d = direction")},
            expected={"test_squash_stretch": 0, "test_squash_stretch_volume": 0},
        ),
        Variant(
            name="ease_power_two_only",
            description="hard-codes the square in the slow-out half: right for power 2 only",
            patch={"ease_in_out": replace("1.0 - 0.5 * (2.0 - 2.0 * u) ** power", "1.0 - 0.5 * (2.0 - 2.0 * u) ** 2")},
            expected={"test_ease_in_out": 0},
        ),
        Variant(
            name="tcb_is_linear",
            visible_miss=CONCEPT_ANSWER,
            description="believes zero tension, continuity and bias give linear interpolation",
            patch={"answer_tcb": 'ANSWER_TCB = "a"\n'},
            expected={"test_answer_tcb": 0},
        ),
    ],
)
