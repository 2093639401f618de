"""Spec of the skinning exercise, solutions/12_skinning/skinning.ipynb (10 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _lbs_args(rng):
    n_vertices, n_bones = int(rng.integers(1, 40)), int(rng.integers(1, 7))
    weights = rng.uniform(size=(n_vertices, n_bones))
    weights /= weights.sum(axis=1, keepdims=True)
    transforms = np.tile(np.eye(4), (2, n_bones, 1, 1))
    transforms[..., :3, :] = rng.normal(size=(2, n_bones, 3, 4))
    return rng.normal(size=(n_vertices, 3)), weights, transforms


_EINSUM = 'np.einsum("...vij,vj->...vi", blended[..., :3], P) + blended[..., 3]'

SPEC = ExerciseSpec(
    assignment="12_skinning",
    notebook="skinning.ipynb",
    mirrors={"linear_blend_skinning": "animlib.skinning.linear_blend_skinning"},
    input_makers={"linear_blend_skinning": _lbs_args},
    variants=[
        Variant(
            name="rotation_transposed",
            description="applies R^T instead of R to the vertices (P @ R, a row-vector habit)",
            patch={"linear_blend_skinning": replace(_EINSUM, 'np.einsum("...vij,vi->...vj", blended[..., :3], P) + blended[..., 3]')},
            expected={"test_lbs": 0, "test_lbs_laws": 0, "test_lbs_frames": 0},
        ),
        Variant(
            name="translation_dropped",
            description="blends only the 3x3 parts: the vertex is treated as a direction (w = 0), bones never translate it",
            patch={"linear_blend_skinning": replace(_EINSUM, 'np.einsum("...vij,vj->...vi", blended[..., :3], P)')},
            expected={"test_lbs": 0, "test_lbs_laws": 0, "test_lbs_frames": 0},
        ),
        Variant(
            name="single_frame_only",
            description="indexes the transforms as (B, 4, 4): right for one frame, wrong for a batch of frames",
            patch={"linear_blend_skinning": replace_solution(
                "P = np.asarray(rest_vertices, dtype=float)\n"
                "W = np.asarray(weights, dtype=float)\n"
                "T = np.asarray(bone_transforms, dtype=float)\n"
                "moved = np.einsum('bij,vj->vbi', T[:, :3, :3], P) + T[:, :3, 3]\n"
                "return np.einsum('vb,vbi->vi', W, moved)\n")},
            expected={"test_lbs_frames": 0},
        ),
        Variant(
            name="unweighted_average",
            description="averages the bones' images with equal weights 1/B instead of the vertex's weights",
            patch={"linear_blend_skinning": replace(
                'W = np.asarray(weights, dtype=float)',
                'W = np.full(np.shape(weights), 1.0 / np.shape(weights)[1])')},
            expected={"test_lbs": 0, "test_lbs_frames": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="M_i taken in the current pose; the candy-wrapper radius as cos(theta) = -0.5 clipped to 0",
            patch={"answer_binding": 'ANSWER_BINDING = "current pose"',
                   "answer_candy": "ANSWER_CANDY_RADIUS = 0.0"},
            expected={"test_answer_binding": 0, "test_answer_candy": 0},
        ),
        Variant(
            name="uses_animlib_skinning",
            visible_miss=FORBIDDEN_IMPORT,
            description="delegates to animlib.skinning (forbidden; the sandbox blocks the import, so every "
            "cell that calls the function fails)",
            patch={"linear_blend_skinning": replace_solution(
                "import animlib.skinning\n\n"
                "return animlib.skinning.linear_blend_skinning(rest_vertices, weights, bone_transforms)\n")},
            expected={"test_lbs": 0, "test_lbs_laws": 0, "test_lbs_frames": 0},
        ),
    ],
)
