"""Spec of the particle-collision exercise, solutions/05_particles/particles.ipynb (21 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _plane(rng):
    return rng.normal(size=3) * 0.2, rng.normal(size=3) * rng.uniform(0.5, 3)


def _detect_args(rng):
    return (rng.normal(size=(64, 3)),) + _plane(rng)


def _response_args(rng):
    normals = rng.normal(size=3) if rng.uniform() < 0.5 else rng.normal(size=(64, 3))
    return rng.normal(size=(64, 3)), normals, float(rng.uniform(0, 1)), float(rng.uniform(0, 2))


def _collide_args(rng):
    before = rng.normal(size=(64, 3))
    after = before + rng.normal(size=(64, 3)) * 0.7
    point, normal = _plane(rng)
    return (after, (after - before) / 0.1, point, normal, float(rng.uniform(0, 1)),
            float(rng.uniform(0, 1)), before)


def _metaball_args(rng):
    d = int(rng.choice([2, 3]))
    m = int(rng.integers(1, 8))
    return 1.5 * rng.normal(size=(50, d)), rng.normal(size=(m, d)), rng.uniform(0.3, 1.5, m)


def _same_mask(actual, expected):
    assert np.array_equal(np.asarray(actual), expected)


SPEC = ExerciseSpec(
    assignment="05_particles",
    notebook="particles.ipynb",
    mirrors={
        "detect_plane_collision": "animlib.particles.detect_plane_collision",
        "collision_response": "animlib.particles.collision_response",
        "bounce_off_plane": "animlib.particles.bounce_off_plane",
        "metaball_field": "animlib.metaballs.field",
    },
    input_makers={
        "detect_plane_collision": _detect_args,
        "collision_response": _response_args,
        "bounce_off_plane": _collide_args,
        "metaball_field": _metaball_args,
    },
    compare={"detect_plane_collision": _same_mask},
    variants=[
        Variant(
            name="detection_sign_flipped",
            description="tests N . (P - P0) > 0: every particle on the free side counts as collided, "
            "which also breaks the whole collision built on it",
            patch={"detect_plane_collision": replace("(positions - point) @ normal < 0.0",
                                                     "(positions - point) @ normal > 0.0")},
            expected={"test_detect": 0, "test_bounce": 0, "test_bounce_contact": 0},
        ),
        Variant(
            name="no_friction",
            description="collision_response ignores the friction coefficient",
            patch={"collision_response": replace(
                "keep = np.clip(keep, 0.0, 1.0)", "keep = np.ones_like(vt_norm)")},
            expected={"test_response_friction": 0},
        ),
        Variant(
            name="bounces_receding_particles",
            description="collision_response also reflects particles already moving away from the plane",
            patch={"collision_response": replace("return np.where((vn_scalar < 0.0)[:, None], new, v)",
                                                 "return new")},
            expected={"test_response_restitution": 0, "test_bounce": 0, "test_bounce_contact": 0},
        ),
        Variant(
            name="always_projects",
            description="bounce_off_plane ignores previous_positions and projects onto the plane",
            patch={"bounce_off_plane": replace("if previous_positions is not None:", "if False:")},
            expected={"test_bounce_contact": 0},
        ),
        Variant(
            name="uses_animlib_particles",
            visible_miss=FORBIDDEN_IMPORT,
            description="bounce_off_plane delegates to animlib.particles (forbidden)",
            patch={"bounce_off_plane": replace_solution(
                "import animlib.particles as library\n\n"
                "return library.bounce_off_plane(positions, velocities, point, normal, restitution, "
                "friction, previous_positions)")},
            expected={"test_bounce": 0, "test_bounce_contact": 0},
        ),
        Variant(
            name="metaball_wyvill_sign",
            description="Wyvill's s^4 term with the wrong sign (f(1/2) is no longer 1/2)",
            patch={"metaball_field": replace("+ 17.0 / 9.0 * s2 ** 2", "- 17.0 / 9.0 * s2 ** 2")},
            expected={"test_metaballs": 0},
        ),
        Variant(
            name="metaball_no_compact_support",
            description="the polynomial used beyond s = 1 (it turns negative and the balls reach everywhere)",
            patch={"metaball_field": replace("total += np.where(s2 < 1.0, value, 0.0)", "total += value")},
            expected={"test_metaballs": 0},
        ),
        Variant(
            name="metaball_distance_not_normalised",
            description="s = |x - c| instead of |x - c| / R: every ball has radius 1",
            patch={"metaball_field": replace("s2 = np.sum((points - center) ** 2, axis=-1) / radius ** 2",
                                             "s2 = np.sum((points - center) ** 2, axis=-1)")},
            expected={"test_metaballs": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="the sheet's test read as <=, the energy fraction taken as e, "
            "mutual shadowing counted as an assumption",
            patch={
                "answer_sign": 'ANSWER_SIGN = "<="',
                "answer_kept": "ANSWER_KEPT = 0.5",
                "answer_assumptions": 'ANSWER_ASSUMPTIONS = {"a", "b", "c"}',
            },
            expected={"test_answer_sign": 0, "test_answer_kept": 0, "test_answer_assumptions": 0},
        ),
    ],
)
