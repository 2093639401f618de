"""Spec of the face-IK exercise, solutions/12_faces/faces.ipynb (10 points)."""

import numpy as np

from . import CONCEPT_ANSWER, ExerciseSpec, Variant, replace, replace_solution


def _face_ik_args(rng):
    n_shapes = int(rng.integers(2, 10))
    shapes = rng.normal(size=(n_shapes, 25, 3))
    if rng.uniform() < 0.5:   # well-determined, lambda = 0 or > 0
        controls = rng.choice(25, int(np.ceil(n_shapes / 3)) + int(rng.integers(1, 4)), replace=False)
        regularisation = float(rng.choice([0.0, 0.01, 1.0]))
    else:                     # under-determined, lambda > 0
        controls = rng.choice(25, int(rng.integers(1, 3)), replace=False)
        regularisation = float(10.0 ** rng.uniform(-3, 1))
    targets = shapes[0, controls] + 0.5 * rng.normal(size=(len(controls), 3))
    return shapes, controls, targets, regularisation


_HEAD = (
    "shapes = np.asarray(shapes, dtype=float)\n"
    "idx = np.asarray(control_indices, dtype=int)\n"
    "n = shapes.shape[0]\n"
    "A = shapes[:, idx, :].reshape(n, -1).T\n"
    "b = np.asarray(targets, dtype=float).ravel()\n"
    "R = np.eye(n)\n"
    "R[0, 0] = 0.0\n"
)

SPEC = ExerciseSpec(
    assignment="12_faces",
    notebook="faces.ipynb",
    mirrors={"face_ik_unbounded": "animlib.blendshapes.face_ik_unbounded"},
    input_makers={"face_ik_unbounded": _face_ik_args},
    variants=[
        Variant(
            name="no_sum_constraint",
            description="regularised least squares without the sum-to-one row and column: exact data is still "
            "recovered, but unreachable targets and lambda > 0 give weights that do not sum to 1",
            patch={"face_ik_unbounded": replace_solution(
                _HEAD + "return np.linalg.solve(A.T @ A + regularisation * R, A.T @ b)\n")},
            expected={"test_face_ik_sum_to_one": 0, "test_face_ik_regularised": 0},
        ),
        Variant(
            name="normalised_afterwards",
            description="unconstrained least squares, then the weights divided by their sum (a common hack: "
            "it sums to 1 but is not the constrained minimum)",
            patch={"face_ik_unbounded": replace_solution(
                _HEAD + "C = np.linalg.lstsq(A.T @ A + regularisation * R, A.T @ b, rcond=None)[0]\n"
                "return C / C.sum()\n")},
            expected={"test_face_ik_sum_to_one": 0, "test_face_ik_regularised": 0},
        ),
        Variant(
            name="regularises_the_neutral_weight",
            description="Tikhonov on all weights (R = I): pulls toward uniform weights, not toward the neutral face",
            patch={"face_ik_unbounded": replace("    R[0, 0] = 0.0\n", "")},
            expected={"test_face_ik_regularised": 0},
        ),
        Variant(
            name="coordinates_transposed",
            description="A stacks the x's of all controls, then the y's and z's, while the targets are interleaved "
            "(x, y, z per point): with one control point it happens to be right",
            patch={"face_ik_unbounded": replace(
                "A = shapes[:, idx, :].reshape(n, -1).T",
                "A = shapes[:, idx, :].transpose(0, 2, 1).reshape(n, -1).T")},
            expected={"test_face_ik_recovers": 0, "test_face_ik_sum_to_one": 0, "test_face_ik_regularised": 0},
        ),
        Variant(
            name="one_control_per_shape",
            visible_miss=CONCEPT_ANSWER,
            description="answers one control point per shape (13) instead of ceil(12 / 3) = 4",
            patch={"answer_min_controls": "ANSWER_MIN_CONTROLS = 13"},
            expected={"test_answer_min_controls": 0},
        ),
    ],
)
