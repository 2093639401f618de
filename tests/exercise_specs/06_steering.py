"""Spec of the obstacle-avoidance and flow-field exercise, solutions/06_steering/steering.ipynb (13 points).

Every code variant that scores 0 on a cell also fails a visible test of that cell, except the two
whose ``visible_miss`` says why: ``wrong_answer`` (the visible test of a question checks only the
answer's form) and ``uses_animlib_steering`` (a forbidden import, refused by the grader, which names
it; in a plain kernel only the hidden ``assert_does_not_use`` catches it).
"""

import numpy as np

from . import CONCEPT_ANSWER, FORBIDDEN_IMPORT, ExerciseSpec, Variant, replace, replace_solution


def _sample_grid_field(axes, values, points):
    """The reference for ``sample_grid_field``: :func:`animlib.steering.grid_flow_field` evaluated at ``points``."""
    from animlib.steering import grid_flow_field

    return grid_flow_field(axes, values)(points)


def _avoidance_args(rng):
    d = int(rng.choice([2, 3]))
    n, m = int(rng.integers(1, 80)), int(rng.integers(0, 30))
    velocities = rng.normal(size=(n, d)) * rng.uniform(0.2, 2.0)
    velocities[rng.uniform(size=n) < 0.1] = 0.0  # some at rest
    return (rng.uniform(-6, 6, size=(n, d)), velocities, float(rng.uniform(0.1, 0.8)),
            rng.uniform(-8, 8, size=(m, d)), rng.uniform(0.2, 1.5, size=m),
            float(rng.uniform(0.5, 3.0)), float(rng.uniform(1.0, 6.0)))


def _grid(rng):
    xs = np.cumsum(rng.uniform(0.1, 1.0, int(rng.integers(2, 12)))) - 2.0
    ys = np.cumsum(rng.uniform(0.1, 1.0, int(rng.integers(2, 12)))) - 1.0
    return (xs, ys), rng.normal(size=(len(xs), len(ys), 2))


def _sample_args(rng):
    (xs, ys), values = _grid(rng)
    points = np.column_stack([rng.uniform(xs[0] - 1, xs[-1] + 1, 200), rng.uniform(ys[0] - 1, ys[-1] + 1, 200)])
    points[:5, 0] = xs[-1]  # on the last grid line
    return (xs, ys), values, points


def _flow_args(rng):
    from animlib.steering import grid_flow_field

    axes, values = _grid(rng)
    return (rng.uniform(-3, 3, size=(60, 2)), rng.normal(size=(60, 2)), grid_flow_field(axes, values),
            float(rng.uniform(0.1, 2.0)))


# two edits of the same cell: neither coordinate is clamped to the grid
_UNCLAMPED = (
    replace("px = np.clip(points[:, 0], xs[0], xs[-1])", "px = points[:, 0]"),
    replace("py = np.clip(points[:, 1], ys[0], ys[-1])", "py = points[:, 1]"),
)

_BOTH_AVOIDANCE_CELLS = {"test_avoidance_one": 0, "test_avoidance_many": 0}

SPEC = ExerciseSpec(
    assignment="06_steering",
    notebook="steering.ipynb",
    mirrors={
        "obstacle_avoidance": "animlib.steering.obstacle_avoidance",
        # animlib builds a sampler, grid_flow_field(axes, values); the adapter above calls it at the points
        "sample_grid_field": f"{__name__}._sample_grid_field",
        "flow_field_following": "animlib.steering.flow_field_following",
    },
    input_makers={
        "obstacle_avoidance": _avoidance_args,
        "sample_grid_field": _sample_args,
        "flow_field_following": _flow_args,
    },
    trials=5,
    variants=[
        Variant(
            name="avoid_toward_obstacle",
            description="the lateral push points towards the obstacle's centre (+l) instead of away from it",
            patch={"obstacle_avoidance": replace("away = np.divide(-l, ", "away = np.divide(l, ")},
            expected=_BOTH_AVOIDANCE_CELLS,
        ),
        Variant(
            name="avoid_obstacles_behind",
            description="no forward test: obstacles behind the vehicle threaten it too",
            patch={"obstacle_avoidance": replace("(along > -radii) & ", "")},
            expected=_BOTH_AVOIDANCE_CELLS,
        ),
        Variant(
            name="avoid_reach_without_obstacle_radius",
            description="the cylinder's reach is L, not L + r_o: a large obstacle whose centre is just beyond L is missed",
            patch={"obstacle_avoidance": replace("(along <= look_ahead + radii)", "(along <= look_ahead)")},
            expected=_BOTH_AVOIDANCE_CELLS,
        ),
        Variant(
            name="avoid_without_agent_radius",
            description="the lateral test forgets the vehicle's own radius: |l| < r_o instead of r_a + r_o",
            patch={"obstacle_avoidance": replace("(side < agent_radius + radii)", "(side < radii)")},
            expected=_BOTH_AVOIDANCE_CELLS,
        ),
        Variant(
            name="avoid_nearest_by_distance",
            description="the most threatening obstacle is the threat nearest in distance |o|, not the first one hit (smallest a)",
            patch={"obstacle_avoidance": replace("np.where(threat, along, np.inf)",
                                                 "np.where(threat, np.linalg.norm(offset, axis=2), np.inf)")},
            expected={"test_avoidance_many": 0},
        ),
        Variant(
            name="avoid_desired_minus_velocity",
            description="the avoidance is written as desired - v (max_speed * away - v) instead of a pure sideways push",
            patch={"obstacle_avoidance": replace("steering[hit] = max_speed * away[hit]",
                                                 "steering[hit] = max_speed * away[hit] - v[hit]")},
            expected=_BOTH_AVOIDANCE_CELLS,
        ),
        Variant(
            name="sample_nearest_node",
            description="the field is sampled at the nearest grid node (no bilinear interpolation)",
            patch={"sample_grid_field": replace_solution(
                """
                xs, ys = (np.asarray(axis, dtype=float) for axis in axes)
                values = np.asarray(values, dtype=float)
                points = np.asarray(points, dtype=float).reshape(-1, 2)
                i = np.argmin(np.abs(points[:, 0, None] - xs[None, :]), axis=1)
                j = np.argmin(np.abs(points[:, 1, None] - ys[None, :]), axis=1)
                return values[i, j]
                """)},
            expected={"test_sample_field": 0},
        ),
        Variant(
            name="sample_without_clamping",
            description="points outside the grid are not clamped: the edge cells' bilinear formula extrapolates",
            patch={"sample_grid_field": lambda source: _UNCLAMPED[1](_UNCLAMPED[0](source))},
            expected={"test_sample_field": 0},
        ),
        Variant(
            name="sample_assumes_even_spacing",
            description="the cell index and t are computed from the first spacing xs[1] - xs[0], as if the grid were even",
            patch={"sample_grid_field": replace_solution(
                """
                xs, ys = (np.asarray(axis, dtype=float) for axis in axes)
                values = np.asarray(values, dtype=float)
                points = np.asarray(points, dtype=float).reshape(-1, 2)
                px = np.clip(points[:, 0], xs[0], xs[-1])
                py = np.clip(points[:, 1], ys[0], ys[-1])
                hx, hy = xs[1] - xs[0], ys[1] - ys[0]
                i = np.clip(np.floor((px - xs[0]) / hx).astype(int), 0, len(xs) - 2)
                j = np.clip(np.floor((py - ys[0]) / hy).astype(int), 0, len(ys) - 2)
                tx = ((px - xs[0]) / hx - i)[:, None]
                ty = ((py - ys[0]) / hy - j)[:, None]
                return ((1 - tx) * (1 - ty) * values[i, j] + tx * (1 - ty) * values[i + 1, j]
                        + (1 - tx) * ty * values[i, j + 1] + tx * ty * values[i + 1, j + 1])
                """)},
            expected={"test_sample_field": 0},
        ),
        Variant(
            name="flow_at_current_position",
            description="the field is sampled at the current position instead of the predicted one",
            patch={"flow_field_following": replace("field(x + horizon * v)", "field(x)")},
            expected={"test_flow_field": 0},
        ),
        Variant(
            name="flow_ignores_horizon",
            description="the look-ahead point is x + v (one second ahead) whatever the horizon T",
            patch={"flow_field_following": replace("field(x + horizon * v)", "field(x + v)")},
            expected={"test_flow_field": 0},
        ),
        Variant(
            name="flow_returns_desired",
            description="returns the desired velocity F instead of the steering F - v",
            patch={"flow_field_following": replace("return desired - v", "return desired")},
            expected={"test_flow_field": 0},
        ),
        Variant(
            name="wrong_answer",
            description="answers that obstacle avoidance brakes (-v) when no collision is imminent",
            patch={"answer_no_threat": 'ANSWER_NO_THREAT = "minus the velocity"'},
            expected={"test_answer_no_threat": 0},
            visible_miss=CONCEPT_ANSWER,
        ),
        Variant(
            name="uses_animlib_steering",
            description="flow_field_following delegates to animlib.steering (forbidden)",
            patch={"flow_field_following": replace_solution(
                "import animlib.steering\n\nreturn animlib.steering.flow_field_following(positions, velocities, field, horizon)")},
            expected={"test_flow_field": 0},
            visible_miss=FORBIDDEN_IMPORT,
        ),
    ],
)
