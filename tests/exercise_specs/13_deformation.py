"""Spec of the deformation exercise, solutions/13_deformation/deformation.ipynb (20 points)."""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _twist_args(rng):
    points = rng.normal(size=(int(rng.integers(1, 40)), 3))
    return points, rng.uniform(-4, 4, len(points))


def _twist_jacobian_args(rng):
    points, theta = _twist_args(rng)
    return points, theta, rng.uniform(-2, 2, len(points))


def _ffd_args(rng):
    from animlib import deformation as dm

    shape = tuple(int(n) for n in rng.integers(2, 6, size=3))
    origin = rng.normal(size=3)
    axes = np.diag(rng.uniform(0.5, 2.0, 3)) + 0.3 * rng.normal(size=(3, 3))
    P = dm.lattice_control_points(origin, axes, shape) + 0.2 * rng.normal(size=shape + (3,))
    return origin + rng.uniform(size=(50, 3)) @ axes, origin, axes, P


def _mvc_args(rng):
    from matplotlib.path import Path

    angle = np.sort(rng.uniform(0, 2 * np.pi, 9))
    polygon = np.stack([np.cos(angle), np.sin(angle)], 1) * rng.uniform(0.5, 1.2, (9, 1))
    x = rng.uniform(-1.2, 1.2, (200, 2))
    return x[Path(polygon).contains_points(x)], polygon


def _laplacian_args(rng):
    from animlib import deformation as dm

    V, F = dm.cylinder_mesh(0.3, 2.0, 10, 8)
    top, bottom = np.flatnonzero(V[:, 2] > 0.99), np.flatnonzero(V[:, 2] < -0.99)
    return V, F, top, V[top] + rng.normal(scale=0.3, size=3), bottom, "uniform"


# two edits of the same cell: constrain the handles only, and only their positions
_FIXED_IGNORED = (
    replace("constrained = np.concatenate([handle, fixed])", "constrained = handle"),
    replace("x_c = np.vstack([np.asarray(handle_positions, dtype=float).reshape(-1, 3), V[fixed]])",
            "x_c = np.asarray(handle_positions, dtype=float).reshape(-1, 3)"),
)


SPEC = ExerciseSpec(
    assignment="13_deformation",
    notebook="deformation.ipynb",
    mirrors={
        "twist": "animlib.deformation.twist",
        "twist_jacobian": "animlib.deformation.twist_jacobian",
        "ffd": "animlib.deformation.ffd",
        "mean_value_coordinates": "animlib.deformation.mean_value_coordinates",
        "laplacian_edit": "animlib.deformation.laplacian_edit",
    },
    input_makers={
        "twist": _twist_args,
        "twist_jacobian": _twist_jacobian_args,
        "ffd": _ffd_args,
        "mean_value_coordinates": _mvc_args,
        "laplacian_edit": _laplacian_args,
    },
    variants=[
        Variant(
            name="twist_jacobian_without_f_prime",
            description="theta treated as a constant: the Jacobian's third column (the f'(z) terms) is dropped",
            patch={"twist_jacobian": replace(
                "    J[:, 0, 2] = (-x * s - y * c) * dtheta\n    J[:, 1, 2] = (x * c - y * s) * dtheta\n", "")},
            expected={"test_twist_jacobian": 0},
        ),
        Variant(
            name="ffd_without_binomials",
            description="Bernstein basis without the binomial coefficients (s^i (1-s)^(n-i) only)",
            patch={"ffd": replace(
                "return comb(degree, i) * s[:, None] ** i * (1.0 - s[:, None]) ** (degree - i)",
                "return s[:, None] ** i * (1.0 - s[:, None]) ** (degree - i)")},
            # degree 1 has binomials 1, so the visible trilinear test passes; the visible
            # identity test of a cubic lattice (test_ffd_laws) catches it
            expected={"test_ffd": 0, "test_ffd_laws": 0},
        ),
        Variant(
            name="ffd_transposed_axes",
            description="lattice coordinates from (X - X0) A^-T, right only for symmetric axes matrices",
            patch={"ffd": replace("@ np.linalg.inv(np.asarray(axes, dtype=float))",
                                  "@ np.linalg.inv(np.asarray(axes, dtype=float).T)")},
            expected={"test_ffd": 0, "test_ffd_laws": 0},
        ),
        Variant(
            name="mvc_unsigned_angles",
            description="tan(alpha/2) from the unsigned angle: wrong wherever an edge is seen clockwise (non-convex cages)",
            patch={"mean_value_coordinates": replace(
                "tan_half = det / (r * r1 + np.sum(s * s1, axis=2))",
                "tan_half = np.abs(det) / (r * r1 + np.sum(s * s1, axis=2))")},
            expected={"test_mvc": 0, "test_mvc_laws": 0},
        ),
        Variant(
            name="mvc_not_normalised",
            description="the weights w_i returned without dividing by their sum",
            patch={"mean_value_coordinates": replace("return w / w.sum(axis=1, keepdims=True)", "return w")},
            expected={"test_mvc": 0, "test_mvc_laws": 0},
        ),
        Variant(
            name="laplacian_fixed_ignored",
            description="only the handles are constrained: the fixed vertices drift",
            patch={"laplacian_edit": lambda source: _FIXED_IGNORED[1](_FIXED_IGNORED[0](source))},
            expected={"test_laplacian_edit": 0},
        ),
        Variant(
            name="laplacian_not_normalised",
            description="Delta = D - A instead of I - D^-1 A: rows weighted by degree in the least squares",
            patch={"laplacian_edit": replace(
                "Delta = (sp.identity(n) - sp.diags(1.0 / degree) @ A).tocsc()",
                "Delta = (sp.diags(degree) - A).tocsc()")},
            # not caught by the visible tests: on the octahedron every degree is 4, so the two
            # operators differ by a constant factor and give the same solution; the hidden
            # cylinder (degrees 4 to 10) and sphere (5 and 6) catch it
            expected={"test_laplacian_edit": 0},
        ),
        Variant(
            name="uses_animlib_deformation",
            visible_miss=FORBIDDEN_IMPORT,
            description="twist delegates to animlib.deformation (forbidden)",
            patch={"twist": replace_solution(
                "from animlib import deformation\n\nreturn deformation.twist(points, theta)")},
            expected={"test_twist": 0},
        ),
        Variant(
            name="wrong_answer",
            visible_miss=CONCEPT_ANSWER,
            description="the rotation artefact blamed on negative cotangent weights",
            patch={"answer_artefact": 'ANSWER_ARTEFACT = "a"'},
            expected={"test_answer_artefact": 0},
        ),
    ],
)
