"""Spec of the 3D-morphing exercise, solutions/05_morphing_3d/morphing3d.ipynb (18 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _thin_plate_args(rng):
    k = int(rng.integers(3, 40))
    return rng.uniform(-2, 2, size=(k, 2)), rng.normal(size=k), rng.uniform(-3, 3, size=(5, 7, 2))


def _projection_args(rng):
    return rng.normal(size=(64, 3)) * 2, rng.normal(size=3) * 0.3


def _star_args(rng):
    from animlib.morphing3d import star_blob

    V, F = star_blob(2, rng=int(rng.integers(1 << 30)), amplitude=0.3)
    return V, F, rng.normal(size=3) * float(rng.choice([0.2, 1.5]))


def _frame(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 2] = -q[:, 2]
    return rng.normal(size=3), q.T, rng.uniform(0.3, 3.0, size=3)


def _frame_args(rng):
    return (rng.normal(size=(40, 3)), *_frame(rng), *_frame(rng))


def _same_bool(actual, expected):
    assert bool(actual) == bool(expected)


SPEC = ExerciseSpec(
    assignment="05_morphing_3d",
    notebook="morphing3d.ipynb",
    mirrors={
        "thin_plate_interpolate": "animlib.morphing3d.thin_plate_values",
        "project_to_sphere": "animlib.morphing3d.project_to_sphere",
        "is_star_shaped": "animlib.morphing3d.is_star_shaped",
        "frame_transform": "animlib.morphing3d.frame_transform",
    },
    input_makers={
        "thin_plate_interpolate": _thin_plate_args,
        "project_to_sphere": _projection_args,
        "is_star_shaped": _star_args,
        "frame_transform": _frame_args,
    },
    compare={
        "is_star_shaped": _same_bool,
        "thin_plate_interpolate": lambda a, e: np.testing.assert_allclose(a, e, rtol=1e-7, atol=1e-8),
    },
    variants=[
        Variant(
            name="tps_log_of_zero",
            description="phi(r) = r^2 log r without the r = 0 case: NaN on the diagonal of Phi, so "
            "every value is NaN",
            patch={"thin_plate_interpolate": replace(
                "        safe = np.where(r > 0, r, 1.0)\n        return np.where(r > 0, r * r * np.log(safe), 0.0)",
                "        return r * r * np.log(r)")},
            expected={"test_thin_plate_interpolates": 0, "test_thin_plate_matches": 0},
        ),
        Variant(
            name="tps_no_polynomial",
            description="solves Phi w = h without the linear polynomial and its side conditions: it "
            "interpolates, but is not the thin plate (a plane is not reproduced; caught by the "
            "visible plane test)",
            patch={"thin_plate_interpolate": replace_solution('''
points = np.asarray(points, dtype=float)
values = np.asarray(values, dtype=float)
x = np.asarray(x, dtype=float)

def phi(r):
    safe = np.where(r > 0, r, 1.0)
    return np.where(r > 0, r * r * np.log(safe), 0.0)

w = np.linalg.solve(phi(np.linalg.norm(points[:, None] - points[None], axis=-1)), values)
flat = x.reshape(-1, 2)
return (phi(np.linalg.norm(flat[:, None] - points[None], axis=-1)) @ w).reshape(x.shape[:-1])
''')},
            expected={"test_thin_plate_matches": 0},
        ),
        Variant(
            name="tps_cubic_kernel",
            visible_miss=("r^3 interpolates and reproduces planes as the thin plate does; telling them apart takes the thin "
                          "plate's own values, which a visible test would give away"),
            description="uses the 3D kernel phi(r) = r^3 in 2D: it interpolates and even reproduces "
            "planes (so no visible test can catch it), but it is not the minimiser of the 2D "
            "bending energy; the hidden comparison with the thin plate catches it",
            patch={"thin_plate_interpolate": replace(
                "        safe = np.where(r > 0, r, 1.0)\n        return np.where(r > 0, r * r * np.log(safe), 0.0)",
                "        return r ** 3")},
            expected={"test_thin_plate_matches": 0},
        ),
        Variant(
            name="tps_uses_scipy",
            visible_miss=FORBIDDEN_IMPORT,
            description="delegates to scipy.interpolate.RBFInterpolator (forbidden) and is otherwise right",
            patch={"thin_plate_interpolate": replace_solution('''
from scipy.interpolate import RBFInterpolator

x = np.asarray(x, dtype=float)
f = RBFInterpolator(np.asarray(points, dtype=float), np.asarray(values, dtype=float), kernel="thin_plate_spline")
return f(x.reshape(-1, 2)).reshape(x.shape[:-1])
''')},
            expected={"test_thin_plate_interpolates": 0, "test_thin_plate_matches": 0},
        ),
        Variant(
            name="projection_ignores_centre",
            description="normalises the vertices themselves instead of v - c",
            patch={"project_to_sphere": replace(
                "d = np.asarray(V, dtype=float) - np.asarray(centre, dtype=float)",
                "d = np.asarray(V, dtype=float)")},
            expected={"test_project_to_sphere": 0},
        ),
        Variant(
            name="star_boundary_counts",
            description="accepts a centre on a face plane (distance >= 0): a corner of the mesh "
            "passes as a kernel point",
            patch={"is_star_shaped": replace("return bool(np.all(distance > tolerance))",
                                             "return bool(np.all(distance >= 0.0))")},
            expected={"test_is_star_shaped": 0},
        ),
        Variant(
            name="frame_axes_as_columns",
            description="reads the axes as columns instead of rows (R = axes, not axes.T): the "
            "frames turn the wrong way",
            patch={"frame_transform": lambda source: source.replace(
                "@ axes_from.T) /", "@ axes_from) /").replace(") @ axes_to", ") @ axes_to.T")},
            expected={"test_frame_transform": 0},
        ),
        Variant(
            name="frame_without_scales",
            description="moves and turns the frames but forgets the scales s_x, s_y, s_z",
            patch={"frame_transform": replace_solution('''
points = np.asarray(points, dtype=float)
local = (points - np.asarray(centre_from, dtype=float)) @ np.asarray(axes_from, dtype=float).T
return np.asarray(centre_to, dtype=float) + local @ np.asarray(axes_to, dtype=float)
''')},
            expected={"test_frame_transform": 0},
        ),
        Variant(
            name="wrong_answers",
            visible_miss=CONCEPT_ANSWER,
            description="counts 'same topology only' as a con of volume morphing; thinks 3D morphs "
            "are just smoother",
            patch={
                "answer_volume_cons": 'ANSWER_VOLUME_CONS = {"a", "b", "c"}',
                "answer_in_between": 'ANSWER_IN_BETWEEN = "c"',
            },
            expected={"test_answer_volume_cons": 0, "test_answer_in_between": 0},
        ),
    ],
)
