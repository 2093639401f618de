"""Spec of the RVO exercise, solutions/08_rvo/rvo.ipynb (14 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _ttc_inputs(rng):
    b = rng.normal(scale=4.0, size=(64, 2))
    radius = rng.uniform(0.5, 1.5, 64)
    # keep the discs apart now (the exercise's time to collision is for free pairs)
    scale = np.maximum(1.0, 1.1 * radius / np.maximum(np.hypot(b[:, 0], b[:, 1]), 1e-9))
    return b * scale[:, None], rng.normal(size=(64, 2)), radius


def _selection_inputs(rng):
    k = int(rng.integers(1, 7))
    radius = float(rng.uniform(0.3, 0.8))
    nb_rad = rng.uniform(0.3, 0.8, k)
    angles = rng.uniform(0, 2 * np.pi, k)
    dist = radius + nb_rad + rng.uniform(0.2, 6.0, k)
    position = rng.normal(size=2)
    nb_pos = position + dist[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
    velocity, pref = rng.normal(size=(2, 2))
    candidates = np.concatenate([rng.uniform(-2, 2, (60, 2)), pref[None]])
    return (position, velocity, radius, pref, nb_pos, rng.normal(size=(k, 2)), nb_rad, candidates)


SPEC = ExerciseSpec(
    assignment="08_rvo",
    notebook="rvo.ipynb",
    mirrors={
        "time_to_collision": "animlib.rvo.time_to_collision",
        "select_velocity": "animlib.rvo.select_velocity",
    },
    input_makers={
        "time_to_collision": _ttc_inputs,
        "select_velocity": _selection_inputs,
    },
    variants=[
        Variant(
            name="vo_apex",
            description="plain VO: the relative velocity v' - v_B instead of 2 v' - v_A - v_B",
            patch={
                "select_velocity": replace(
                    "relative_velocity = (2.0 * candidates[:, None, :] - velocity\n"
                    "                         - neighbor_velocities[None, :, :])",
                    "relative_velocity = candidates[:, None, :] - neighbor_velocities[None, :, :]",
                )
            },
            expected={"test_select_velocity": 0, "test_select_velocity_reciprocal": 0},
        ),
        Variant(
            name="exit_time",
            description="time to collision takes the + root (when the discs separate again)",
            patch={
                "time_to_collision": replace(
                    "first = (np.sum(w * b, axis=-1) - np.sqrt(",
                    "first = (np.sum(w * b, axis=-1) + np.sqrt(",
                )
            },
            expected={"test_time_to_collision": 0, "test_select_velocity": 0},
        ),
        Variant(
            name="no_safety_factor",
            description="the penalty uses 1 / tc, ignoring the safety factor w",
            patch={
                "select_velocity": replace(
                    "danger = np.where(first == 0.0, np.inf, safety_factor / first)",
                    "danger = np.where(first == 0.0, np.inf, 1.0 / first)",
                )
            },
            expected={"test_select_velocity": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="the VO's apex for the RVO; 'RVO is larger' for the oscillation",
            patch={
                "answer_apex": 'ANSWER_APEX = "a"',
                "answer_oscillation": 'ANSWER_OSCILLATION = "a"',
            },
            expected={"test_answer_apex": 0, "test_answer_oscillation": 0},
        ),
        Variant(
            name="uses_animlib_rvo",
            visible_miss=FORBIDDEN_IMPORT,
            description="select_velocity delegates to animlib.rvo (forbidden) and is otherwise right",
            patch={
                "select_velocity": replace_solution(
                    "import animlib.rvo\n\n"
                    "return animlib.rvo.select_velocity(position, velocity, radius, pref_velocity,\n"
                    "                                   neighbor_positions, neighbor_velocities,\n"
                    "                                   neighbor_radii, candidates,\n"
                    "                                   safety_factor=safety_factor)"
                )
            },
            expected={"test_select_velocity": 0, "test_select_velocity_reciprocal": 0},
        ),
    ],
)
