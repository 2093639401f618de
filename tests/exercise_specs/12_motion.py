"""Spec of the motion-graph and retargeting exercise, solutions/12_motion/motion.ipynb (16 points).

Every code variant that scores 0 somewhere also fails a visible test of that cell; the two question variants
do not, since the visible tests of questions check only the answer's form (docs/authoring-exercises.md).
"""

import numpy as np

from animlib.testing import assert_array_close

from . import CONCEPT_ANSWER, ExerciseSpec, Variant, replace, replace_solution

_FORBIDDEN_CELLS = {"test_align_frames": 0, "test_align_frames_weights": 0, "test_distance_matrix": 0}


def _windows(rng):
    w, k = int(rng.integers(1, 6)), int(rng.integers(2, 8))
    return rng.normal(size=(w, k, 3)) + 2 * rng.normal(size=3), rng.normal(size=(w, k, 3)) + 2 * rng.normal(size=3)


def _align_args(rng):
    a, b = _windows(rng)
    return (a, b) if rng.uniform() < 0.5 else (a, b, rng.uniform(0.0, 2.0, a.shape[1]))


def _distance_args(rng):
    k, window = int(rng.integers(2, 6)), int(rng.integers(1, 5))
    a = np.cumsum(rng.normal(scale=0.2, size=(int(rng.integers(window, 10)), k, 3)), axis=0)
    b = np.cumsum(rng.normal(scale=0.2, size=(int(rng.integers(window, 10)), k, 3)), axis=0)
    return a, b, window


def _plant_args(rng):
    n = int(rng.integers(1, 9))
    m = int(rng.integers(1, n + 1))
    return rng.normal(size=(m, n)), rng.normal(size=m)


def _same_alignment(actual, expected):
    """theta compared modulo 2 pi; translation and distance as numbers."""
    assert abs(np.angle(np.exp(1j * (actual[0] - expected[0])))) < 1e-9
    assert_array_close(actual[1:], expected[1:], rtol=1e-9, atol=1e-10)


_ALIGN_HEAD = (
    "a = np.asarray(points_a, dtype=float)\n"
    "b = np.asarray(points_b, dtype=float)\n"
    "w = np.ones(a.shape[1]) if weights is None else np.asarray(weights, dtype=float)\n"
    "wf = np.broadcast_to(w, a.shape[:2])\n"
)

SPEC = ExerciseSpec(
    assignment="12_motion",
    notebook="motion.ipynb",
    mirrors={
        "align_frames": "animlib.motion_graph.align_frames",
        "distance_matrix": "animlib.motion_graph.distance_matrix",
        # the least-norm solution J^T (J J^T)^-1 r = J^+ r for a full-row-rank J
        "plant_displacement": "animlib.retarget.least_norm_displacement",
    },
    input_makers={"align_frames": _align_args, "distance_matrix": _distance_args,
                  "plant_displacement": _plant_args},
    compare={
        "align_frames": _same_alignment,
        "distance_matrix": lambda a, b: assert_array_close(a, b, rtol=1e-7, atol=1e-9),
        "plant_displacement": lambda a, b: assert_array_close(a, b, rtol=1e-8, atol=1e-10),
    },
    variants=[
        Variant(
            name="atan2_arguments_swapped",
            description="theta = arctan2(cos-sum, sin-sum): the angle measured from the wrong axis; the distance "
            "matrix built on it is wrong too",
            patch={"align_frames": replace("theta = float(np.arctan2(q, p))", "theta = float(np.arctan2(p, q))")},
            expected=dict(_FORBIDDEN_CELLS),
        ),
        Variant(
            name="no_centring",
            description="the cross sums of the raw coordinates instead of the centred ones: right only when both "
            "centroids are at the origin",
            patch={"align_frames": replace("ac, bc = a - abar, b - bbar", "ac, bc = a, b")},
            expected=dict(_FORBIDDEN_CELLS),
        ),
        Variant(
            name="translation_without_rotation",
            description="(tx, ty) = centroid of a - centroid of b, forgetting that b's centroid turns with b",
            patch={"align_frames": replace_solution(
                _ALIGN_HEAD
                + "total = wf.sum()\n"
                "abar = np.einsum('fk,fkc->c', wf, a) / total\n"
                "bbar = np.einsum('fk,fkc->c', wf, b) / total\n"
                "ac, bc = a - abar, b - bbar\n"
                "p = np.sum(wf * (ac[..., 0] * bc[..., 0] + ac[..., 1] * bc[..., 1]))\n"
                "q = np.sum(wf * (ac[..., 1] * bc[..., 0] - ac[..., 0] * bc[..., 1]))\n"
                "theta = float(np.arctan2(q, p))\n"
                "tx, ty = float(abar[0] - bbar[0]), float(abar[1] - bbar[1])\n"
                "moved = turn_z(b, theta, (tx, ty))\n"
                "return theta, tx, ty, float(np.sum(wf * np.sum((a - moved) ** 2, axis=-1)))\n")},
            expected=dict(_FORBIDDEN_CELLS),
        ),
        Variant(
            name="unweighted_centroids",
            description="plain means as centroids while the cross sums are weighted: right for unit weights only",
            patch={"align_frames": replace_solution(
                _ALIGN_HEAD
                + "abar = a.reshape(-1, 3).mean(axis=0)\n"
                "bbar = b.reshape(-1, 3).mean(axis=0)\n"
                "ac, bc = a - abar, b - bbar\n"
                "p = np.sum(wf * (ac[..., 0] * bc[..., 0] + ac[..., 1] * bc[..., 1]))\n"
                "q = np.sum(wf * (ac[..., 1] * bc[..., 0] - ac[..., 0] * bc[..., 1]))\n"
                "theta = float(np.arctan2(q, p))\n"
                "c, s = np.cos(theta), np.sin(theta)\n"
                "tx = float(abar[0] - (c * bbar[0] - s * bbar[1]))\n"
                "ty = float(abar[1] - (s * bbar[0] + c * bbar[1]))\n"
                "moved = turn_z(b, theta, (tx, ty))\n"
                "return theta, tx, ty, float(np.sum(wf * np.sum((a - moved) ** 2, axis=-1)))\n")},
            expected={"test_align_frames_weights": 0},
        ),
        Variant(
            name="frames_not_windows",
            description="D compares single frames: the window is ignored (shape F_a x F_b)",
            patch={"distance_matrix": replace_solution(
                "a = np.asarray(points_a, dtype=float)\n"
                "b = np.asarray(points_b, dtype=float)\n"
                "D = np.empty((a.shape[0], b.shape[0]))\n"
                "for i in range(a.shape[0]):\n"
                "    for j in range(b.shape[0]):\n"
                "        D[i, j] = align_frames(a[i:i + 1], b[j:j + 1])[3]\n"
                "return D\n")},
            expected={"test_distance_matrix": 0},
        ),
        Variant(
            name="distance_without_alignment",
            description="the plain sum of squared differences of the windows, without the ground-plane alignment",
            patch={"distance_matrix": replace(
                "D[i, j] = align_frames(a[i:i + window], b[j:j + window])[3]",
                "D[i, j] = np.sum((a[i:i + window] - b[j:j + window]) ** 2)")},
            expected={"test_distance_matrix": 0},
        ),
        Variant(
            name="jacobian_transpose_step",
            description="d = J^T r (the transpose method of chapter 11): a direction, not a solution of J d = r",
            patch={"plant_displacement": replace_solution(
                "return np.asarray(jacobian, dtype=float).T @ np.asarray(residual, dtype=float)\n")},
            expected={"test_plant_displacement_meets_constraint": 0, "test_plant_displacement_least_norm": 0},
        ),
        Variant(
            name="damped_least_squares",
            description="the DLS step of chapter 11 with lambda = 0.01 copied over: close, but J d != r",
            patch={"plant_displacement": replace("np.linalg.solve(J @ J.T, r)",
                                                 "np.linalg.solve(J @ J.T + 1e-4 * np.eye(len(r)), r)")},
            expected={"test_plant_displacement_meets_constraint": 0, "test_plant_displacement_least_norm": 0},
        ),
        Variant(
            name="move_the_first_dofs_only",
            description="solves J[:, :m] d_m = r and leaves the other DOFs alone (here: move only the root): meets "
            "the constraint, but is not the least-norm displacement",
            patch={"plant_displacement": replace_solution(
                "J = np.asarray(jacobian, dtype=float)\n"
                "r = np.asarray(residual, dtype=float)\n"
                "d = np.zeros(J.shape[1])\n"
                "d[:J.shape[0]] = np.linalg.solve(J[:, :J.shape[0]], r)\n"
                "return d\n")},
            expected={"test_plant_displacement_least_norm": 0},
        ),
        Variant(
            name="graph_by_frame_number",
            visible_miss=CONCEPT_ANSWER,
            description="answers that clips are joined at equal frame numbers",
            patch={"answer_graph_edges": 'ANSWER_GRAPH_EDGES = "a"'},
            expected={"test_answer_graph_edges": 0},
        ),
        Variant(
            name="skate_sign",
            visible_miss=CONCEPT_ANSWER,
            description="gives the slide speed without its sign (+0.3 m/s: forwards, as for shorter legs)",
            patch={"answer_skate_speed": "ANSWER_SKATE_SPEED = 0.3"},
            expected={"test_answer_skate_speed": 0},
        ),
    ],
)
