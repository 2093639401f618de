"""Spec of the social force exercise, solutions/07_social_force/social_force.ipynb (12 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _pairs_inputs(rng):
    dim = int(rng.choice([2, 3]))
    positions = rng.uniform(0, 3, size=(50, dim))
    radii = rng.uniform(0.25, 0.35, 50)
    pairs = np.column_stack([rng.integers(0, 50, 200), rng.integers(0, 50, 200)])
    return positions, radii, pairs[pairs[:, 0] != pairs[:, 1]]


def _driving_inputs(rng):
    velocities = rng.normal(size=(40, 2))
    directions = rng.normal(size=(40, 2))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return velocities, directions, rng.uniform(0.5, 3.0, 40), float(rng.uniform(50, 90)), float(rng.uniform(0.3, 1.0))


SPEC = ExerciseSpec(
    assignment="07_social_force",
    notebook="social_force.ipynb",
    mirrors={
        "social_repulsion": "animlib.social_force.social_repulsion",
        "driving_force": "animlib.social_force.driving_force",
    },
    input_makers={
        "social_repulsion": _pairs_inputs,
        "driving_force": _driving_inputs,
    },
    compare={},
    variants=[
        Variant(
            name="repulsion_wrong_normal",
            description="uses n_ji = (x_j - x_i)/d: the pedestrians attract each other",
            patch={"social_repulsion": replace("offset = positions[i] - positions[j]",
                                               "offset = positions[j] - positions[i]")},
            expected={"test_social_repulsion": 0, "test_social_repulsion_laws": 0},
        ),
        Variant(
            name="repulsion_centre_distance",
            description="exp(-d/B) without the radii: ignores the bodies' size",
            patch={"social_repulsion": replace("np.exp((radii[i] + radii[j] - distance) / B)",
                                               "np.exp(-distance / B)")},
            expected={"test_social_repulsion": 0, "test_social_repulsion_laws": 0},
        ),
        Variant(
            name="driving_without_mass",
            description="returns the acceleration (v0 e0 - v)/tau, forgetting the mass",
            patch={"driving_force": replace("return mass * (speed * directions - velocities) / tau",
                                            "return (speed * directions - velocities) / tau")},
            expected={"test_driving_force": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="gravity counted as a social force; pure herding at p = 0",
            patch={
                "answer_influences": 'ANSWER_INFLUENCES = {"other pedestrians", "obstacles", "gravity"}',
                "answer_herding": "ANSWER_HERDING_P = 0.0",
            },
            expected={"test_answer_influences": 0, "test_answer_herding": 0},
        ),
        Variant(
            name="uses_animlib_social_force",
            visible_miss=FORBIDDEN_IMPORT,
            description="driving_force delegates to animlib.social_force (forbidden)",
            patch={"driving_force": replace_solution(
                "import animlib.social_force\n\n"
                "return animlib.social_force.driving_force(velocities, desired_directions, desired_speed, mass, tau)")},
            expected={"test_driving_force": 0},
        ),
    ],
)
