"""Spec of the IK exercise, solutions/11_ik/ik.ipynb (20 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _chain(rng):
    n = int(rng.integers(1, 8))
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return axes, rng.normal(size=(n + 1, 3)), rng.uniform(-np.pi, np.pi, n)


def _dls_args(rng):
    m, n = (3, 6)[int(rng.integers(2))], int(rng.integers(1, 9))
    return rng.normal(size=(m, n)), rng.normal(size=m), float(rng.uniform(0.01, 2.0))


def _ccd_args(rng):
    return (*_chain(rng), rng.normal(size=3))


SPEC = ExerciseSpec(
    assignment="11_ik",
    notebook="ik.ipynb",
    mirrors={
        "chain_positions": "animlib.ik.chain_positions",
        "chain_jacobian": "animlib.ik.chain_jacobian",
        "dls_step": "animlib.ik.dls_step",
        "ccd_sweep": "animlib.ik.chain_ccd_sweep",
    },
    input_makers={
        "chain_positions": _chain,
        "chain_jacobian": _chain,
        "dls_step": _dls_args,
        "ccd_sweep": _ccd_args,
    },
    variants=[
        Variant(
            name="fk_rotation_order",
            description="composes R_i = Rot(a_i, theta_i) R_{i-1} (the new rotation on the left, as if the "
            "axes were world axes): right for a planar chain, wrong in 3-D; the Jacobian and CCD use this FK",
            patch={"chain_positions": replace("rotation = rotation @ local", "rotation = local @ rotation")},
            expected={"test_fk": 0, "test_fk_axes": 0, "test_jacobian": 0, "test_ccd": 0},
        ),
        Variant(
            name="jacobian_local_axes",
            description="uses the joint axis a_j as given (parent frame) instead of the world axis R_{j-1} a_j",
            patch={"chain_jacobian": replace("world_axes[i] = rotation @ a", "world_axes[i] = a")},
            expected={"test_jacobian": 0, "test_jacobian_orientation": 0},
        ),
        Variant(
            name="jacobian_lever_from_origin",
            description="takes z_j x p_e (lever from the world origin) instead of z_j x (p_e - p_j)",
            patch={"chain_jacobian": replace("np.cross(world_axes, positions[-1] - positions[:-1])",
                                             "np.cross(world_axes, positions[-1])")},
            expected={"test_jacobian": 0},
        ),
        Variant(
            name="dls_damping_not_squared",
            description="adds lambda I instead of lambda^2 I to J J^T",
            patch={"dls_step": replace("damping ** 2 * np.eye", "damping * np.eye")},
            expected={"test_dls": 0, "test_dls_bounded": 0},
        ),
        Variant(
            name="dls_is_pseudo_inverse",
            description="returns the undamped pseudo-inverse step J^+ e: finite at an exact singularity, "
            "but not the DLS step and unbounded near one",
            patch={"dls_step": replace_solution(
                "J = np.asarray(jacobian, dtype=float)\n"
                "return np.linalg.pinv(J) @ np.asarray(error, dtype=float)\n")},
            expected={"test_dls": 0, "test_dls_bounded": 0},
        ),
        Variant(
            name="ccd_proximal_first",
            description="sweeps from the root to the tip instead of from the most distal joint to the root",
            patch={"ccd_sweep": replace("for j in range(n - 1, -1, -1):", "for j in range(n):")},
            expected={"test_ccd": 0, "test_ccd_order": 0},
        ),
        Variant(
            name="ccd_no_projection",
            description="measures the angle between the full vectors a and b instead of their projections "
            "onto the plane normal to the axis: right for planar chains only",
            patch={"ccd_sweep": replace("a_p = a - (a @ z) * z\n        b_p = b - (b @ z) * z",
                                        "a_p = a\n        b_p = b")},
            expected={"test_ccd": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="CCD's sweeps read as 1-2, the pseudo-inverse taken for the bounded step",
            patch={"answer_sweeps": "ANSWER_SWEEPS = (1, 2)",
                   "answer_singular": 'ANSWER_SINGULAR = "pseudo_inverse"'},
            expected={"test_answer_sweeps": 0, "test_answer_singular": 0},
        ),
        Variant(
            name="uses_animlib_ik",
            visible_miss=FORBIDDEN_IMPORT,
            description="delegates the CCD sweep to animlib.ik (forbidden; the sandbox blocks the import, so "
            "every cell that calls it fails)",
            patch={"ccd_sweep": replace_solution(
                "import animlib.ik\n\n"
                "return animlib.ik.chain_ccd_sweep(axes, offsets, angles, target_position)\n")},
            expected={"test_ccd": 0, "test_ccd_order": 0},
        ),
    ],
)
