"""Spec of the flocking exercise, solutions/06_flocking/flocking.ipynb (23 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _flock(rng):
    from animlib.boids import neighbour_pairs

    dim = int(rng.choice([2, 3]))
    positions = rng.uniform(0, 4, size=(80, dim))
    velocities = rng.normal(size=(80, dim))
    return positions, velocities, neighbour_pairs(positions, velocities, 1.2, fov=0.7 * np.pi)


def _separation_inputs(rng):
    positions, _, pairs = _flock(rng)
    return positions, pairs


def _alignment_inputs(rng):
    _, velocities, pairs = _flock(rng)
    return velocities, pairs


def _agents(rng, count):
    dim = int(rng.choice([2, 3]))
    return tuple(rng.normal(size=(40, dim)) * 3 for _ in range(count))


def _path_inputs(rng):
    d = int(rng.choice([2, 3]))
    n = int(rng.integers(1, 30))
    path = np.cumsum(rng.normal(size=(int(rng.integers(2, 7)), d)), axis=0)
    return (2.0 * rng.normal(size=(n, d)), rng.normal(size=(n, d)), path, float(rng.uniform(0.1, 1.0)),
            float(rng.uniform(0.5, 2.0)), float(rng.uniform(0.2, 2.0)))


SPEC = ExerciseSpec(
    assignment="06_flocking",
    notebook="flocking.ipynb",
    mirrors={
        "separation": "animlib.boids.separation",
        "alignment": "animlib.boids.alignment",
        "cohesion": "animlib.boids.cohesion",
        "seek": "animlib.steering.seek",
        "arrive": "animlib.steering.arrive",
        "pursuit": "animlib.steering.pursuit",
        "path_following": "animlib.steering.path_following",
    },
    input_makers={
        "separation": _separation_inputs,
        "alignment": _alignment_inputs,
        "cohesion": _separation_inputs,
        "seek": lambda rng: _agents(rng, 3) + (float(rng.uniform(0.5, 2.0)),),
        "arrive": lambda rng: _agents(rng, 3) + (float(rng.uniform(0.5, 2.0)), float(rng.uniform(1.0, 4.0))),
        "pursuit": lambda rng: _agents(rng, 4) + (float(rng.uniform(0.5, 2.0)), float(rng.uniform(0.2, 3.0))),
        "path_following": _path_inputs,
    },
    variants=[
        Variant(
            name="separation_unit_weight",
            description="separation pushes with unit vectors (weight 1/d on x_i - x_j) instead of 1/distance pushes (weight 1/d^2)",
            patch={"separation": replace("np.divide(1.0, squared, out=weight, where=squared > 0)",
                                         "np.divide(1.0, np.sqrt(squared), out=weight, where=squared > 0)")},
            expected={"test_separation": 0},
        ),
        Variant(
            name="alignment_mean_only",
            description="alignment returns the neighbours' mean velocity without subtracting one's own",
            patch={"alignment": replace("total[has] / count[has, None] - velocities[has]",
                                        "total[has] / count[has, None]")},
            expected={"test_alignment": 0},
        ),
        Variant(
            name="cohesion_returns_centroid",
            description="cohesion returns the neighbours' centroid (a point) instead of the vector to it",
            patch={"cohesion": replace("np.add.at(total, i, positions[j] - positions[i])",
                                       "np.add.at(total, i, positions[j])")},
            expected={"test_cohesion": 0},
        ),
        Variant(
            name="arrive_without_slowing",
            description="arrive never slows down: it is seek",
            patch={"arrive": replace("speed = max_speed * np.minimum(distance / slowing_radius, 1.0)",
                                     "speed = max_speed")},
            expected={"test_arrive": 0},
        ),
        Variant(
            name="pursuit_without_prediction",
            description="pursuit seeks the quarry's current position (no prediction)",
            patch={"pursuit": replace_solution(
                "return seek(positions, velocities, target_positions, max_speed)")},
            expected={"test_pursuit": 0},
        ),
        Variant(
            name="path_current_position",
            description="path following projects the current position instead of the predicted one",
            patch={"path_following": replace("predicted = x + horizon * v", "predicted = x")},
            expected={"test_path": 0},
        ),
        Variant(
            name="path_unclamped_projection",
            description="the foot of the perpendicular is not clamped to the segment: points project onto the infinite lines",
            patch={"path_following": replace(
                "t = np.clip(np.sum(rel * edge, axis=2) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)",
                "t = np.sum(rel * edge, axis=2) / np.where(length2 > 0, length2, 1.0)")},
            expected={"test_path": 0},
        ),
        Variant(
            name="path_always_steers",
            description="seeks the projection even inside the path's radius",
            patch={"path_following": replace("return np.where((off > path_radius)[:, None], desired - v, 0.0)",
                                             "return desired - v")},
            expected={"test_path": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="the rules listed in increasing priority; locomotion put on top",
            patch={
                "answer_levels": 'ANSWER_LEVELS = ["locomotion", "steering", "action selection"]',
                "answer_priority": 'ANSWER_PRIORITY = ["flock centering", "velocity matching", "collision avoidance"]',
            },
            expected={"test_answer_levels": 0, "test_answer_priority": 0},
        ),
        Variant(
            name="uses_animlib_boids",
            visible_miss=FORBIDDEN_IMPORT,
            description="separation delegates to animlib.boids (forbidden)",
            patch={"separation": replace_solution(
                "import animlib.boids\n\nreturn animlib.boids.separation(positions, pairs)")},
            expected={"test_separation": 0},
        ),
    ],
)
