"""Spec of the rotations exercise, solutions/03_rotations/rotations.ipynb (30 points)."""

import numpy as np

from animlib.testing import assert_array_close

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution

ORDERS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")


def _unit_quats(rng, n=64):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _matrices(rng):
    from animlib.rotations import matrix_from_quat

    q = _unit_quats(rng)
    q[:3] = np.concatenate([np.zeros((3, 1)), np.eye(3)], axis=-1)  # 180 degrees about x, y, z
    return (matrix_from_quat(q),)


def _same_rotation(actual, expected):
    """Quaternions agree up to the double cover (q and -q)."""
    sign = np.where(np.sum(actual * expected, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    assert_array_close(sign * actual, expected, atol=1e-9)


_TRACE_ONLY = '''
R = np.asarray(R, dtype=float)
# the sheet's formula: q_w from the (homogeneous) trace, then divide by 4 q_w
w = 0.5 * np.sqrt(1.0 + R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2])
x = (R[..., 2, 1] - R[..., 1, 2]) / (4 * w)
y = (R[..., 0, 2] - R[..., 2, 0]) / (4 * w)
z = (R[..., 1, 0] - R[..., 0, 1]) / (4 * w)
return np.stack([w, x, y, z], axis=-1)
'''

SPEC = ExerciseSpec(
    assignment="03_rotations",
    notebook="rotations.ipynb",
    mirrors={
        "quat_multiply": "animlib.rotations.quat_multiply",
        "quat_rotate": "animlib.rotations.quat_rotate",
        "matrix_from_quat": "animlib.rotations.matrix_from_quat",
        "quat_from_matrix": "animlib.rotations.quat_from_matrix",
        "slerp": "animlib.rotations.slerp",
        "matrix_from_euler_angles": "animlib.rotations.matrix_from_euler_angles",
    },
    input_makers={
        "quat_multiply": lambda rng: (rng.normal(size=(64, 4)), rng.normal(size=(64, 4))),
        "quat_rotate": lambda rng: (_unit_quats(rng), rng.normal(size=(64, 3))),
        "matrix_from_quat": lambda rng: (rng.normal(size=(8, 8, 4)),),
        "quat_from_matrix": _matrices,
        "slerp": lambda rng: (_unit_quats(rng), _unit_quats(rng), rng.uniform(0, 1, size=64)),
        "matrix_from_euler_angles": lambda rng: (rng.uniform(-np.pi, np.pi, size=(64, 3)), str(rng.choice(ORDERS))),
    },
    compare={"quat_from_matrix": _same_rotation},
    variants=[
        Variant(
            name="cross_sign_flipped",
            description="quat_multiply uses v2 x v1: the product of the rotations in the wrong order, "
            "and quat_rotate (built on it) turns the wrong way",
            patch={"quat_multiply": replace("np.cross(v1, v2)", "np.cross(v2, v1)")},
            expected={"test_quat_multiply": 0, "test_quat_rotate": 0},
        ),
        Variant(
            name="trace_only_quat_from_matrix",
            description="the sheet's trace-only formula: right for generic rotations, NaN at 180 degrees",
            patch={"quat_from_matrix": replace_solution(_TRACE_ONLY)},
            expected={"test_quat_from_matrix_180": 0},
        ),
        Variant(
            name="slerp_long_arc",
            description="slerp without the shortest-arc flip",
            patch={
                "slerp": replace(
                    "    if shortest_path:\n        q1 = np.where(np.sum(q0 * q1, axis=-1, keepdims=True) < 0, -q1, q1)\n", ""
                )
            },
            expected={"test_slerp_shortest_arc": 0},
        ),
        Variant(
            name="euler_order_reversed",
            description="composes about the global axes (R = R3 R2 R1), i.e. fixed angles, not Euler angles",
            patch={"matrix_from_euler_angles": replace("R = R @ about(axis, angle)", "R = about(axis, angle) @ R")},
            expected={"test_matrix_from_euler_angles": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="quaternions listed as suffering gimbal lock; fixed order not reversed",
            patch={
                "answer_gimbal": 'ANSWER_GIMBAL = {"fixed_angles", "euler_angles", "quaternion"}',
                "answer_fixed_order": 'ANSWER_FIXED_ORDER = "xyz"',
            },
            expected={"test_answer_gimbal": 0, "test_answer_fixed_order": 0},
        ),
        Variant(
            name="uses_animlib_rotations",
            description="quat_multiply delegates to animlib.rotations (forbidden), which also taints quat_rotate",
            patch={
                "quat_multiply": replace_solution(
                    "import animlib.rotations\n\nreturn animlib.rotations.quat_multiply(q1, q2)"
                )
            },
            expected={"test_quat_multiply": 0, "test_quat_rotate": 0},
        ),
        Variant(
            name="uses_scipy_rotation",
            visible_miss=FORBIDDEN_IMPORT,
            description="matrix_from_quat calls scipy.spatial.transform.Rotation (forbidden) and is otherwise right",
            patch={
                "matrix_from_quat": replace_solution(
                    "from scipy.spatial.transform import Rotation\n\n"
                    "q = np.asarray(q, dtype=float)\n"
                    "return Rotation.from_quat(q.reshape(-1, 4), scalar_first=True).as_matrix().reshape(q.shape[:-1] + (3, 3))"
                )
            },
            expected={"test_matrix_from_quat": 0},
        ),
    ],
)
