"""Continuum crowds (Treuille, Cooper & Popović 2006).

The crowd is seen as a continuum on a grid of square cells (离散网格结构) of
side :math:`h`. Every step:

1. **density conversion** (密度转换): each person splats onto the four nearest
   cell centres, :math:`\\rho_A = \\min(1-\\Delta x, 1-\\Delta y)^\\lambda`,
   :math:`\\rho_B = \\min(\\Delta x, 1-\\Delta y)^\\lambda`,
   :math:`\\rho_C = \\min(\\Delta x, \\Delta y)^\\lambda`,
   :math:`\\rho_D = \\min(1-\\Delta x, \\Delta y)^\\lambda`, with the exponent
   :math:`\\lambda = \\log\\bar\\rho / \\log\\tfrac12` so that a person adds at least
   :math:`\\bar\\rho` to their own cell and at most :math:`\\bar\\rho` to the others;
   the same weights give the **average velocity** :math:`\\bar{\\mathbf{v}} =
   \\sum_i \\rho_i \\mathbf{v}_i / \\rho`;
2. **speed field** (最大速度场) per cell and direction :math:`\\theta \\in \\{E, N, W, S\\}`,
   evaluated at the neighbour cell :math:`M = x + \\mathbf{n}_\\theta`: the
   topographical speed :math:`f_T` (slope of the height field) blended with the
   flow speed :math:`f_{\\bar v} = \\bar{\\mathbf{v}}(M)\\cdot\\mathbf{n}_\\theta` by density,

   .. math::

       f = f_T + \\frac{\\rho(M) - \\rho_{min}}{\\rho_{max} - \\rho_{min}}(f_{\\bar v} - f_T)

   (:math:`f_T` below :math:`\\rho_{min}`, :math:`f_{\\bar v}` above :math:`\\rho_{max}`);
3. **unit cost** (单位代价场) on the faces, with discomfort :math:`g` (不舒服场),

   .. math:: C = \\frac{\\alpha f + \\beta + \\gamma g}{f}

4. **potential** (动态势能场) per group: :math:`\\phi = 0` on the group's goal,
   :math:`\\|\\nabla\\phi\\| = C` elsewhere, discretised upwind as in the paper: per
   axis the neighbour :math:`m = \\arg\\min(\\phi_m + C_{\\to m})` is chosen and

   .. math::

       \\left(\\frac{\\phi - \\phi_{m_x}}{h C_{m_x}}\\right)^2 +
       \\left(\\frac{\\phi - \\phi_{m_y}}{h C_{m_y}}\\right)^2 = 1

   (one-sided when only one axis is upwind);
5. **velocity** :math:`\\mathbf{v} = -f(\\theta)\\,\\nabla\\phi/\\|\\nabla\\phi\\|`, interpolated
   at each person, **advection**, then a minimum-distance enforcement (pairs
   closer than ``min_distance`` pushed apart, found with
   :class:`scipy.spatial.cKDTree`) and the obstacles (no one enters a blocked cell).

The potential solver (:func:`solve_potential`) is fast marching in its
*group-marching* form, vectorised over the cells of the band and over all
groups at once. A heap-based fast-marching loop settles one cell at a time,
which is inherently sequential and far too slow in Python; group marching
settles every band cell within a causality width of its group's band minimum
together. The speed and cost fields do not depend on the group (only the goals
do), so they are computed once per step for all groups, and :func:`step` solves
only the potentials of groups with someone still walking.

:func:`lane_order` measures lanes in a two-way flow (the fraction of
same-group nearest lateral neighbours where the groups meet, against shuffled
labels); :func:`counterflow_scenario` is the corridor where they form.

Cells are indexed ``[row, column] = [y, x]``; cell ``(i, j)`` has its centre at
``origin + h (j + 1/2, i + 1/2)``. SI units: m, s, m/s.

See Also
--------
course/09_continuum_crowds.ipynb : the chapter notebook (lanes in a corridor, crossing,
    four groups, corridor with pillars).
benchmarks/bench_continuum.py : a step on 256 x 256 cells, 4 groups, 10,000 people.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
from scipy.spatial import cKDTree

from animlib._validation import check_array, check_rng, check_scalar, check_time_step
from animlib.errors import UnreachableWarning

__all__ = [
    "Params",
    "State",
    "Fields",
    "make_params",
    "make_state",
    "density_exponent",
    "splat_density",
    "speed_field",
    "unit_cost",
    "upwind_update",
    "solve_potential",
    "potential_gradient",
    "velocity_field",
    "compute_fields",
    "step",
    "crossing_scenario",
    "four_groups_scenario",
    "corridor_scenario",
    "counterflow_scenario",
    "lane_order",
]

#: Directions E, N, W, S as (row, column) offsets.
_OFFSETS = ((0, 1), (1, 0), (0, -1), (-1, 0))


@dataclasses.dataclass(frozen=True)
class Params:
    """Grid, goals and model constants. Build it with :func:`make_params`.

    Attributes
    ----------
    cell_size : float
        :math:`h` in m.
    origin : ndarray, shape (2,)
        Lower-left corner of the grid in m.
    obstacles : ndarray of bool, shape (ny, nx)
        Blocked cells.
    goals : ndarray of bool, shape (groups, ny, nx)
        Goal cells of each group.
    discomfort : ndarray, shape (ny, nx)
        Static discomfort :math:`g` (>= 0).
    height : ndarray, shape (ny, nx)
        Height field in m (slopes slow people down).
    rho_bar, rho_min, rho_max : float
        Splat threshold :math:`\\bar\\rho` in (0, 1) and the density band of the
        speed blend, ``0 <= rho_min < rho_max``, in people per cell. The paper
        fixes how they relate, not their values: the splat exponent follows from
        :math:`\\bar\\rho` (:func:`density_exponent`, :math:`(1/2)^\\lambda =
        \\bar\\rho`), and :math:`\\bar\\rho \\le \\rho_{min}` keeps a person alone from
        being slowed by their own splat (they add at most :math:`\\bar\\rho` to the
        cells around their own). The defaults 0.6 / 0.6 / 1.2 are this library's
        choice under that rule (with 1 m cells: the flow speed starts to matter
        at 0.6 people/m² and takes over at 1.2 people/m²), not numbers quoted
        from the paper.
    f_min, f_max : float
        Speeds in m/s on the steepest up- and down-slopes; ``f_max`` is the speed
        on flat, empty ground.
    s_min, s_max : float
        Slope range of the topographical speed.
    alpha, beta, gamma : float
        Weights of path length, time and discomfort in the unit cost (>= 0,
        ``alpha + beta > 0``); the paper's :math:`\\alpha, \\beta, \\gamma` of
        :math:`C = (\\alpha f + \\beta + \\gamma g)/f`, which it sets per scenario.
        The defaults weigh them equally (a library choice).
    min_distance : float
        People closer than this (m) are pushed apart (0 disables).

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.
    """

    cell_size: float
    origin: np.ndarray
    obstacles: np.ndarray
    goals: np.ndarray
    discomfort: np.ndarray
    height: np.ndarray
    rho_bar: float = 0.6
    rho_min: float = 0.6
    rho_max: float = 1.2
    f_min: float = 0.1
    f_max: float = 1.4
    s_min: float = 0.0
    s_max: float = 1.0
    alpha: float = 1.0
    beta: float = 1.0
    gamma: float = 1.0
    min_distance: float = 0.5

    def __post_init__(self):
        # Every float field is checked here, so that a Params edited with
        # dataclasses.replace is refused by name as make_params refuses it.
        check_scalar(self.cell_size, "cell_size", low=0.0, low_inclusive=False)
        check_array(self.origin, "origin", (2,))
        shape = np.shape(self.obstacles)
        discomfort = check_array(self.discomfort, "discomfort", shape)
        if discomfort.size and discomfort.min() < 0:
            raise ValueError(f"Expected `discomfort` >= 0, got minimum {discomfort.min()}")
        check_array(self.height, "height", shape)
        check_scalar(self.rho_bar, "rho_bar", low=0.0, high=1.0, low_inclusive=False,
                     high_inclusive=False)
        check_scalar(self.rho_min, "rho_min", low=0.0)
        check_scalar(self.rho_max, "rho_max", low=self.rho_min, low_inclusive=False)
        check_scalar(self.f_max, "f_max", low=0.0, low_inclusive=False)
        check_scalar(self.f_min, "f_min", low=0.0, low_inclusive=False, high=self.f_max)
        check_scalar(self.s_min, "s_min")
        check_scalar(self.s_max, "s_max", low=self.s_min, low_inclusive=False)
        for name in ("alpha", "beta", "gamma", "min_distance"):
            check_scalar(getattr(self, name), name, low=0.0)
        if self.alpha + self.beta <= 0:
            raise ValueError(f"Expected `alpha + beta` > 0, got {self.alpha + self.beta}")

    @property
    def shape(self):
        """Grid shape ``(ny, nx)``."""
        return self.obstacles.shape

    @property
    def n_groups(self):
        """Number of groups."""
        return self.goals.shape[0]

    @property
    def extent(self):
        """``(x_min, x_max, y_min, y_max)`` of the grid in m."""
        ny, nx = self.shape
        x0, y0 = self.origin
        return (x0, x0 + nx * self.cell_size, y0, y0 + ny * self.cell_size)


def _check_shape(shape):
    if isinstance(shape, (str, bytes)) or np.ndim(shape) != 1:
        raise TypeError(f"Expected `shape` to be (ny, nx), got {shape!r}")
    if len(shape) != 2:
        raise ValueError(f"Expected `shape` to be (ny, nx), got {shape}")
    return (check_scalar(shape[0], "shape[0]", low=2, integer=True),
            check_scalar(shape[1], "shape[1]", low=2, integer=True))


def make_params(shape, cell_size, goals, *, origin=(0.0, 0.0), obstacles=None, discomfort=None,
                height=None, **constants):
    """Build and validate :class:`Params`.

    Parameters
    ----------
    shape : tuple of int
        ``(ny, nx)``, both >= 2.
    cell_size : float
        :math:`h` in m (> 0).
    goals : array_like of bool, shape (groups, ny, nx) or (ny, nx)
        Goal cells per group.
    origin : array_like, shape (2,)
    obstacles : array_like of bool, shape (ny, nx), optional
    discomfort, height : array_like, shape (ny, nx), optional
    **constants
        Any scalar field of :class:`Params`.

    Returns
    -------
    Params

    Raises
    ------
    ValueError
        On wrong shapes, a group without goal cells, goal cells inside
        obstacles, or constants out of range.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> goals = np.zeros((8, 8), bool); goals[:, -1] = True
    >>> params = make_params((8, 8), 1.0, goals)
    >>> params.n_groups, params.shape
    (1, (8, 8))
    """
    ny, nx = _check_shape(shape)
    cell_size = check_scalar(cell_size, "cell_size", low=0.0, low_inclusive=False)
    origin = check_array(origin, "origin", (2,))
    goals = np.asarray(goals, dtype=bool)
    if goals.shape == (ny, nx):
        goals = goals[None]
    if goals.ndim != 3 or goals.shape[1:] != (ny, nx) or goals.shape[0] < 1:
        raise ValueError(f"Expected `goals` to have shape (groups, {ny}, {nx}), got {goals.shape}")
    obstacles = np.zeros((ny, nx), bool) if obstacles is None else np.asarray(obstacles, dtype=bool)
    if obstacles.shape != (ny, nx):
        raise ValueError(f"Expected `obstacles` to have shape ({ny}, {nx}), got {obstacles.shape}")
    empty = np.flatnonzero(~goals.any(axis=(1, 2)))
    if empty.size:
        raise ValueError(f"Expected every group to have goal cells, group {empty[0]} has none")
    inside = np.argwhere(goals & obstacles[None])
    if inside.size:
        g, i, j = inside[0]
        raise ValueError(f"Expected goals outside obstacles, group {g} has a goal cell inside "
                         f"an obstacle at cell ({i}, {j}) ({len(inside)} such cells)")
    discomfort = np.zeros((ny, nx)) if discomfort is None else \
        check_array(discomfort, "discomfort", (ny, nx))
    if discomfort.min() < 0:
        raise ValueError(f"Expected `discomfort` >= 0, got minimum {discomfort.min()}")
    height = np.zeros((ny, nx)) if height is None else check_array(height, "height", (ny, nx))
    fields = {f.name for f in dataclasses.fields(Params)} - {
        "cell_size", "origin", "obstacles", "goals", "discomfort", "height"}
    unknown = set(constants) - fields
    if unknown:
        raise TypeError(f"Unknown constant(s) {sorted(unknown)}; expected some of {sorted(fields)}")
    return Params(cell_size, origin, obstacles, goals, discomfort, height, **constants)


@dataclasses.dataclass(frozen=True)
class State:
    """People: positions and velocities ``(n, 2)``, group ``(n,)`` and arrival flags ``(n,)``.

    Arrived people (standing on a goal cell of their group) stop and no longer
    count in the density.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.
    """

    positions: np.ndarray
    velocities: np.ndarray
    groups: np.ndarray
    arrived: np.ndarray


def make_state(positions, groups, params, velocities=None):
    """Build a :class:`State` and check every person is on a free cell of the grid.

    Parameters
    ----------
    positions : array_like, shape (n, 2)
        In m, inside the grid.
    groups : array_like of int, shape (n,)
        Group index of each person.
    params : Params
    velocities : array_like, shape (n, 2), optional
        In m/s (zero by default).

    Returns
    -------
    State

    Raises
    ------
    ValueError
        On non-finite positions, people outside the grid or inside obstacles,
        or group indices out of range.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> goals = np.zeros((4, 4), bool); goals[:, -1] = True
    >>> params = make_params((4, 4), 1.0, goals)
    >>> make_state([[0.5, 0.5]], [0], params).arrived
    array([False])
    """
    positions = check_array(positions, "positions", (None, 2))
    n = positions.shape[0]
    groups = np.asarray(groups)
    if not (np.issubdtype(groups.dtype, np.integer) or np.issubdtype(groups.dtype, np.floating)):
        raise TypeError(f"Expected `groups` to hold integer group indices, got dtype {groups.dtype}")
    if groups.ndim == 0:
        groups = np.full(n, check_scalar(groups.item(), "groups", integer=True))
    if groups.shape != (n,) or (n and not np.issubdtype(groups.dtype, np.integer)):
        raise ValueError(f"Expected `groups` to be integers of shape ({n},), got {groups.shape} "
                         f"{groups.dtype}")
    if n and (groups.min() < 0 or groups.max() >= params.n_groups):
        raise ValueError(f"Expected `groups` in 0..{params.n_groups - 1}, got "
                         f"[{groups.min()}, {groups.max()}]")
    velocities = np.zeros((n, 2)) if velocities is None else \
        check_array(velocities, "velocities", (n, 2))
    rows, cols = _cells_of(positions, params, "positions")
    blocked = params.obstacles[rows, cols]
    if np.any(blocked):
        k = int(np.flatnonzero(blocked)[0])
        raise ValueError(f"Expected `positions` outside obstacles, person {k} at {positions[k]} "
                         f"is in blocked cell ({rows[k]}, {cols[k]})")
    arrived = params.goals[groups.astype(np.int64), rows, cols]
    return State(positions, velocities, groups.astype(np.int64), arrived)


def _cells_of(positions, params, name):
    x0, x1, y0, y1 = params.extent
    outside = ((positions[:, 0] < x0) | (positions[:, 0] >= x1)
               | (positions[:, 1] < y0) | (positions[:, 1] >= y1))
    if np.any(outside):
        k = int(np.flatnonzero(outside)[0])
        raise ValueError(f"Expected `{name}` inside the grid [{x0}, {x1}) x [{y0}, {y1}), "
                         f"{int(outside.sum())} outside, e.g. person {k} at {positions[k]}")
    cols = ((positions[:, 0] - x0) / params.cell_size).astype(np.int64)
    rows = ((positions[:, 1] - y0) / params.cell_size).astype(np.int64)
    ny, nx = params.shape
    return np.minimum(rows, ny - 1), np.minimum(cols, nx - 1)


# ---------------------------------------------------------------------------- density
def density_exponent(rho_bar):
    """The splat exponent :math:`\\lambda` with :math:`(1/2)^\\lambda = \\bar\\rho`.

    Parameters
    ----------
    rho_bar : float
        The splat threshold :math:`\\bar\\rho` in (0, 1): the most a person alone
        adds to a cell's density.

    Returns
    -------
    float
        :math:`\\lambda`.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> float(density_exponent(0.5))
    1.0
    """
    rho_bar = check_scalar(rho_bar, "rho_bar", low=0.0, high=1.0, low_inclusive=False,
                           high_inclusive=False)
    return np.log(rho_bar) / np.log(0.5)


def splat_density(positions, velocities, params, weights=None):
    """Density and average velocity fields from people's positions and velocities.

    .. math::

        \\rho(x) = \\sum_i \\rho_i(x), \\qquad
        \\bar{\\mathbf{v}}(x) = \\frac{\\sum_i \\rho_i(x)\\,\\mathbf{v}_i}{\\rho(x)}

    with the four splat weights of the module docstring (exponent
    :func:`density_exponent` of ``params.rho_bar``).

    Parameters
    ----------
    positions, velocities : array_like, shape (n, 2)
    params : Params
    weights : array_like of bool, shape (n,), optional
        Who counts (everyone by default).

    Returns
    -------
    density : ndarray, shape (ny, nx)
    mean_velocity : ndarray, shape (ny, nx, 2)
        Zero where the density is zero.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    One person exactly on a cell centre adds 1 there and nothing elsewhere:

    >>> goals = np.zeros((4, 4), bool); goals[0, 0] = True
    >>> params = make_params((4, 4), 1.0, goals)
    >>> rho, vbar = splat_density([[1.5, 2.5]], [[1.0, 0.0]], params)
    >>> float(rho[2, 1]), float(rho.sum()), vbar[2, 1]
    (1.0, 1.0, array([1., 0.]))
    """
    positions = check_array(positions, "positions", (None, 2))
    velocities = check_array(velocities, "velocities", positions.shape)
    if weights is not None:
        keep = np.asarray(weights, dtype=bool)
        positions, velocities = positions[keep], velocities[keep]
    ny, nx = params.shape
    lam = density_exponent(params.rho_bar)
    u = (positions[:, 0] - params.origin[0]) / params.cell_size - 0.5
    v = (positions[:, 1] - params.origin[1]) / params.cell_size - 0.5
    j0 = np.floor(u).astype(np.int64)
    i0 = np.floor(v).astype(np.int64)
    dx = u - j0
    dy = v - i0
    corners = (
        (i0, j0, np.minimum(1 - dx, 1 - dy)),
        (i0, j0 + 1, np.minimum(dx, 1 - dy)),
        (i0 + 1, j0 + 1, np.minimum(dx, dy)),
        (i0 + 1, j0, np.minimum(1 - dx, dy)),
    )
    rows = np.concatenate([c[0] for c in corners])
    cols = np.concatenate([c[1] for c in corners])
    w = np.concatenate([c[2] for c in corners]) ** lam
    vel = np.concatenate([velocities] * 4)
    inside = (rows >= 0) & (rows < ny) & (cols >= 0) & (cols < nx)
    flat = (rows * nx + cols)[inside]
    w = w[inside]
    density = np.bincount(flat, w, minlength=ny * nx).astype(float)
    mom_x = np.bincount(flat, w * vel[inside, 0], minlength=ny * nx).astype(float)
    mom_y = np.bincount(flat, w * vel[inside, 1], minlength=ny * nx).astype(float)
    safe = np.where(density > 0, density, 1.0)
    mean_velocity = np.stack([mom_x / safe, mom_y / safe], axis=-1)
    return density.reshape(ny, nx), mean_velocity.reshape(ny, nx, 2)


def _check_faces(value, name, shape, *, low=None, allow_inf=False, off_grid_nan=False):
    """Check a face field ``(4, ny, nx)``: no NaN (except on off-grid faces if allowed)."""
    array = check_array(value, name, (4,) + tuple(shape), finite=False)
    values = array
    if off_grid_nan:
        off = np.stack([_neighbor(np.zeros(shape, bool), d, True) for d in range(4)])
        if np.any(np.isinf(array[off])):
            raise ValueError(f"Expected `{name}` to be NaN or finite on the faces off the grid, got inf")
        values = array[~off]
    _check_no_nan(values, name, low=low, allow_inf=allow_inf)
    return array


def _check_no_nan(values, name, *, low=None, allow_inf=False):
    if np.any(np.isnan(values)):
        raise ValueError(f"Expected `{name}` to hold no NaN, got {int(np.isnan(values).sum())}")
    if not allow_inf and not np.all(np.isfinite(values)):
        raise ValueError(f"Expected `{name}` to be finite, got "
                         f"{int(np.size(values) - np.isfinite(values).sum())} non-finite value(s)")
    if np.any(values == -np.inf):
        raise ValueError(f"Expected `{name}` to hold no -inf")
    if low is not None and np.any(values < low):
        raise ValueError(f"Expected `{name}` >= {low}, got minimum {float(np.min(values))}")


def _neighbor(field, direction, fill):
    """``field`` at the neighbour cell in direction E, N, W, S (``fill`` off the grid)."""
    di, dj = _OFFSETS[direction]
    out = np.full_like(field, fill)
    ny, nx = field.shape[:2]
    src = (slice(max(di, 0), ny + min(di, 0)), slice(max(dj, 0), nx + min(dj, 0)))
    dst = (slice(max(-di, 0), ny + min(-di, 0)), slice(max(-dj, 0), nx + min(-dj, 0)))
    out[dst] = field[src]
    return out


def _neighbor_stack(fields, direction, fill):
    """:func:`_neighbor` for a stack ``(groups, ny, nx)``."""
    di, dj = _OFFSETS[direction]
    out = np.full_like(fields, fill)
    ny, nx = fields.shape[1:3]
    src = (slice(None), slice(max(di, 0), ny + min(di, 0)), slice(max(dj, 0), nx + min(dj, 0)))
    dst = (slice(None), slice(max(-di, 0), ny + min(-di, 0)), slice(max(-dj, 0), nx + min(-dj, 0)))
    out[dst] = fields[src]
    return out


def speed_field(density, mean_velocity, params):
    """Speed :math:`f` for moving out of each cell in each direction E, N, W, S.

    .. math::

        f_T = f_{max} + \\frac{s - s_{min}}{s_{max} - s_{min}}(f_{min} - f_{max}),\\quad
        f_{\\bar v} = \\bar{\\mathbf{v}}(M)\\cdot\\mathbf{n}_\\theta,\\quad
        f = f_T + \\frac{\\rho(M) - \\rho_{min}}{\\rho_{max} - \\rho_{min}}(f_{\\bar v} - f_T)

    with the slope :math:`s = (h(M) - h(x))/\\Delta` clamped to
    :math:`[s_{min}, s_{max}]` (the defaults 0 and 1 make flat ground and
    downhill walk at :math:`f_{max}`), the blend factor clamped to [0, 1], and
    :math:`f` clamped to :math:`[f_{min}, f_{max}]` (flow against the
    direction does not make the speed negative).

    Parameters
    ----------
    density : ndarray, shape (ny, nx)
    mean_velocity : ndarray, shape (ny, nx, 2)
    params : Params

    Returns
    -------
    ndarray, shape (4, ny, nx)
        In m/s; NaN where the neighbour is off the grid.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    On empty flat ground people walk at ``f_max`` in every direction:

    >>> goals = np.zeros((3, 3), bool); goals[0, 0] = True
    >>> params = make_params((3, 3), 1.0, goals)
    >>> f = speed_field(np.zeros((3, 3)), np.zeros((3, 3, 2)), params)
    >>> float(f[0, 1, 1])
    1.4
    """
    density = check_array(density, "density", params.shape)
    if density.size and density.min() < 0:
        raise ValueError(f"Expected `density` >= 0, got minimum {density.min()}")
    mean_velocity = check_array(mean_velocity, "mean_velocity", params.shape + (2,))
    h = params.cell_size
    speeds = np.empty((4,) + params.shape)
    band = params.rho_max - params.rho_min
    flat = not np.any(params.height)
    for d in range(4):
        if flat:      # slope 0 everywhere: f_T is the speed at slope 0 (NaN off the grid)
            f_topo = _neighbor(np.full(params.shape, _topographic_speed(0.0, params)), d, np.nan)
        else:
            height_m = _neighbor(params.height, d, np.nan)
            f_topo = _topographic_speed((height_m - params.height) / h, params)
        rho_m = _neighbor(density, d, np.nan)
        axis, sign = d % 2, 1.0 - 2.0 * (d >= 2)           # E +x, N +y, W -x, S -y
        f_flow = sign * _neighbor(mean_velocity[..., axis], d, np.nan)
        blend = np.clip((rho_m - params.rho_min) / band, 0.0, 1.0)
        speeds[d] = np.clip(f_topo + blend * (f_flow - f_topo), params.f_min, params.f_max)
    return speeds


def _topographic_speed(slope, params):
    slope = np.clip(slope, params.s_min, params.s_max)
    return params.f_max + (slope - params.s_min) / (params.s_max - params.s_min) * (
        params.f_min - params.f_max)


def unit_cost(speeds, params):
    """Unit cost :math:`C = (\\alpha f + \\beta + \\gamma g)/f` on the faces.

    :math:`g` is the discomfort of the cell moved into. Moves into an obstacle,
    off the grid, or out of an obstacle cost ``inf``.

    Parameters
    ----------
    speeds : ndarray, shape (4, ny, nx)
        From :func:`speed_field`.
    params : Params

    Returns
    -------
    ndarray, shape (4, ny, nx)
        Cost per metre (s/m when ``alpha = 0``).

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> goals = np.zeros((3, 3), bool); goals[0, 0] = True
    >>> params = make_params((3, 3), 1.0, goals, alpha=0.0, beta=1.0)
    >>> f = speed_field(np.zeros((3, 3)), np.zeros((3, 3, 2)), params)
    >>> float(unit_cost(f, params)[0, 1, 1]) == 1 / 1.4
    True
    """
    speeds = _check_faces(speeds, "speeds", params.shape, low=0.0, off_grid_nan=True)
    cost = np.empty_like(speeds)
    for d in range(4):
        g_m = _neighbor(params.discomfort, d, np.nan)
        blocked_m = _neighbor(params.obstacles, d, True)
        with np.errstate(invalid="ignore"):
            c = (params.alpha * speeds[d] + params.beta + params.gamma * g_m) / speeds[d]
        cost[d] = np.where(blocked_m | params.obstacles | ~np.isfinite(c), np.inf, c)
    return cost


# -------------------------------------------------------------------------- potential
def upwind_update(phi_x, phi_y, cost_x, cost_y):
    """The upwind update of one cell: the discrete :math:`\\|\\nabla\\phi\\| = C` (readable reference).

    Given, per axis, the potential of the chosen upwind neighbour :math:`\\phi_{m_x}`,
    :math:`\\phi_{m_y}` (``inf`` when that axis has none) and the step costs
    :math:`c_x = hC_{m_x}`, :math:`c_y = hC_{m_y}` of moving there,

    .. math::

        \\phi = \\frac{\\phi_{m_x} c_y^2 + \\phi_{m_y} c_x^2
                + c_x c_y\\sqrt{c_x^2 + c_y^2 - (\\phi_{m_x} - \\phi_{m_y})^2}}{c_x^2 + c_y^2}

    when that root is causal (:math:`\\phi_{m_y} \\le \\phi_{m_x} + c_x` and
    :math:`\\phi_{m_x} \\le \\phi_{m_y} + c_y`), else the one-sided
    :math:`\\min(\\phi_{m_x} + c_x, \\phi_{m_y} + c_y)`. :func:`solve_potential`
    applies the same update, vectorised over the band, inside its marching loop.

    Parameters
    ----------
    phi_x, phi_y : array_like
        Upwind neighbours' potentials (``inf`` for none), broadcast together.
    cost_x, cost_y : array_like
        The step costs :math:`hC` to them (> 0, ``inf`` when blocked).

    Returns
    -------
    numpy.ndarray
        The cell's potential.

    Raises
    ------
    ValueError
        If a cost is not positive or a value is NaN.

    See Also
    --------
    solve_potential : the whole grid.
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> float(upwind_update(0.0, 0.0, 1.0, 1.0))   # both neighbours at 0: 1 / sqrt(2)
    0.7071067811865476
    >>> float(upwind_update(0.0, 5.0, 1.0, 1.0))   # the y neighbour is too high: one-sided
    1.0
    """
    phi_x, phi_y, cost_x, cost_y = (check_array(v, n, finite=False) for v, n in (
        (phi_x, "phi_x"), (phi_y, "phi_y"), (cost_x, "cost_x"), (cost_y, "cost_y")))
    for value, name in ((phi_x, "phi_x"), (phi_y, "phi_y"), (cost_x, "cost_x"), (cost_y, "cost_y")):
        if np.any(np.isnan(value)):
            raise ValueError(f"Expected `{name}` without NaN, got {int(np.isnan(value).sum())} NaN value(s)")
    for value, name in ((phi_x, "phi_x"), (phi_y, "phi_y")):
        if np.any(value == -np.inf):
            raise ValueError(f"Expected `{name}` without -inf (inf marks an unknown neighbour)")
    if np.any(cost_x <= 0) or np.any(cost_y <= 0):
        raise ValueError("Expected `cost_x` and `cost_y` > 0 (inf when blocked), got non-positive values")
    with np.errstate(invalid="ignore", over="ignore"):
        tx, ty = phi_x + cost_x, phi_y + cost_y
        one_sided = np.minimum(tx, ty)
        causal = (phi_y <= tx) & (phi_x <= ty) & np.isfinite(phi_x) & np.isfinite(phi_y)
        total = cost_x ** 2 + cost_y ** 2
        gap = phi_x - phi_y
        two_sided = (phi_x * cost_y ** 2 + phi_y * cost_x ** 2
                     + cost_x * cost_y * np.sqrt(np.maximum(total - gap * gap, 0.0))) / total
        result = np.where(causal, two_sided, one_sided)
    return result[()] if result.ndim == 0 else result


def solve_potential(cost, goals, cell_size, *, passes=1, max_iterations=None):
    """Anisotropic potential of every group by upwind group marching (batched fast marching).

    Solves :math:`\\phi = 0` on the goal cells and, elsewhere, the paper's upwind
    discretisation of :math:`\\|\\nabla\\phi\\| = C`: per axis, among the neighbours
    already settled, the one of least :math:`\\phi_m + h C_{\\to m}`, and

    .. math::

        \\left(\\frac{\\phi - \\phi_{m_x}}{h C_{m_x}}\\right)^2 +
        \\left(\\frac{\\phi - \\phi_{m_y}}{h C_{m_y}}\\right)^2 = 1

    taking the larger root when it is causal (:math:`\\phi \\ge \\max(\\phi_{m_x},
    \\phi_{m_y})`, which holds exactly when :math:`\\phi_{m_y} \\le \\phi_{m_x} + hC_{m_x}`
    and :math:`\\phi_{m_x} \\le \\phi_{m_y} + hC_{m_y}`), the one-sided
    :math:`\\min(\\phi_{m_x} + hC_{m_x}, \\phi_{m_y} + hC_{m_y})` otherwise. The root is

    .. math::

        \\phi = \\frac{\\phi_{m_x} c_y^2 + \\phi_{m_y} c_x^2
                + c_x c_y\\sqrt{c_x^2 + c_y^2 - (\\phi_{m_x} - \\phi_{m_y})^2}}{c_x^2 + c_y^2},
        \\qquad c = hC.

    Fast marching settles one cell at a time from a heap, which is inherently
    sequential (a Python loop over every cell, far too slow here). This solver
    is the *group marching* variant (Kim 2001), vectorised over cells and over
    all groups at once: each iteration settles every band cell whose value is
    within :math:`\\delta = h\\min C/\\sqrt2` of its group's band minimum (so
    a group's result does not depend on the groups solved with it), re-updates them
    ``passes`` times against each other (a two-sided update can sit just above
    its larger neighbour, so cells settled together may still improve each
    other), then updates their neighbours. It is not heap-ordered fast marching:
    a batch settles before all its upwind neighbours are final, so the result
    satisfies the discrete equations only approximately. Measured against a
    heap-ordered march with the same discrete update (48 x 48 grids, 3 goal
    layouts each; differences in units of a cell's cost :math:`hC`): with an
    isotropic cost ``passes=2`` differs by at most 1.4e-4 to 8.1e-4 cells
    (relative 1e-5) and ``passes=1`` (the default, about a quarter faster) by
    1.6e-2 to 3.7e-2 cells (relative 1.2e-3); with strongly anisotropic costs
    (face costs uniform in [0.5, 3]) both differ by 0.06 to 0.16 cells
    (relative 0.2 % to 1.3 %). ``tests/test_continuum.py`` checks these bounds.
    The loop runs about :math:`\\max\\phi/\\delta` iterations
    (at least the grid's diameter in cells), each a few dozen NumPy calls on
    the band: the grid is padded with a border of blocked cells so that the
    neighbours of flat cell ``k`` are ``k + (1, W, -1, -W)`` without a table, and
    every gather is laid out ``(4, band)`` so that NumPy's inner loops run over
    the band.

    Parameters
    ----------
    cost : ndarray, shape (4, ny, nx)
        Face costs for E, N, W, S moves (:func:`unit_cost`), ``inf`` when blocked.
    goals : ndarray of bool, shape (groups, ny, nx)
    cell_size : float
        :math:`h` in m.
    passes : {1, 2}
        Jacobi re-update sweeps over each settled batch (the second only over
        cells next to one the first improved).
    max_iterations : int, optional
        Safety bound (the number of cells by default); reaching it raises.

    Returns
    -------
    potential : ndarray, shape (groups, ny, nx)
        ``inf`` on cells that cannot reach the goal (obstacles included).
    reachable : ndarray of bool, shape (groups, ny, nx)
        ``isfinite(potential)``: the mask of cells that can reach the goal.

    Raises
    ------
    ValueError
        For NaN or non-positive costs, goals of the wrong shape, or ``passes``
        not 1 or 2.
    RuntimeError
        If the iteration did not settle within ``max_iterations``.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the comparison with ``scikit-fmm``.

    Examples
    --------
    Unit cost, a goal in one corner: along the edge the potential is the distance.

    >>> cost = np.ones((4, 5, 5)); goals = np.zeros((1, 5, 5), bool); goals[0, 0, 0] = True
    >>> phi, ok = solve_potential(cost, goals, 1.0)
    >>> phi[0, 0, :3], bool(ok.all())
    (array([0., 1., 2.]), True)
    """
    cost = check_array(cost, "cost", (4, None, None), finite=False)
    if np.any(np.isnan(cost)) or np.any(cost <= 0):
        raise ValueError("Expected `cost` > 0 (inf for blocked faces), got NaN or non-positive values")
    ny, nx = cost.shape[1:]
    goals = np.asarray(goals, dtype=bool)
    if goals.ndim == 2:
        goals = goals[None]
    if goals.ndim != 3 or goals.shape[1:] != (ny, nx):
        raise ValueError(f"Expected `goals` to have shape (groups, {ny}, {nx}), got {goals.shape}")
    h = check_scalar(cell_size, "cell_size", low=0.0, low_inclusive=False)
    if passes not in (1, 2):
        raise ValueError(f"Expected `passes` to be 1 or 2, got {passes!r}")
    if max_iterations is None:
        max_iterations = goals.size + 1
    final = _march(h * cost, goals, passes, max_iterations)
    return final, np.isfinite(final)


def _march(step_cost, goals, passes, max_iterations):
    """Group marching on the padded, flattened grids of all groups (see :func:`solve_potential`).

    ``step_cost`` is ``h C`` of shape ``(4, ny, nx)``; returns ``phi (groups, ny, nx)``.
    Group ``g``'s padded grid occupies flat cells ``g P .. (g + 1) P - 1``.
    """
    ny, nx = step_cost.shape[1:]
    n_groups = goals.shape[0]
    width = nx + 2
    plane = (ny + 2) * width
    size = n_groups * plane
    offsets = np.array([1, width, -1, -width], dtype=np.int64)        # E, N, W, S
    padded = np.full((4, ny + 2, width), np.inf)
    padded[:, 1:-1, 1:-1] = step_cost
    padded = padded.reshape(4, plane)
    # face costs of every group's cells, one row (E, N, W, S) per flat cell
    face_cost = np.tile(np.ascontiguousarray(padded.T), (n_groups, 1))
    finite_cost = padded[np.isfinite(padded)]
    # Group-marching width: cells within delta of their group's band minimum settle together.
    delta = (finite_cost.min() if finite_cost.size else 1.0) / np.sqrt(2.0)

    final = np.full(size, np.inf)        # settled values only: what updates may use
    phi = np.full(size, np.inf)          # tentative values of the band
    open_cells = np.tile(np.isfinite(padded).any(axis=0), n_groups)   # free and not settled
    in_band = np.zeros(size, dtype=bool)
    in_batch = np.zeros(size, dtype=bool)
    stamp = np.empty(size, dtype=np.int64)
    counter = np.arange(4 * size, dtype=np.int64)
    padded_goals = np.zeros((n_groups, ny + 2, width), dtype=bool)
    padded_goals[:, 1:-1, 1:-1] = goals
    sources = np.flatnonzero(padded_goals.ravel())
    final[sources] = 0.0
    phi[sources] = 0.0
    open_cells[sources] = False

    def update(cells):
        # upwind_update (the readable reference) on the band, laid out for speed
        c = face_cost.take(cells, axis=0).T                              # (4, m)
        via = final.take(np.add.outer(offsets, cells))
        via += c
        tx = np.minimum(via[0], via[2])
        cx = np.where(via[0] <= via[2], c[0], c[2])
        ty = np.minimum(via[1], via[3])
        cy = np.where(via[1] <= via[3], c[1], c[3])
        one_sided = np.minimum(tx, ty)
        ax = tx - cx                     # phi of the chosen x neighbour (NaN if none)
        ay = ty - cy
        causal = (ay <= tx) & (ax <= ty)
        cx2 = cx * cx
        cy2 = cy * cy
        total = cx2 + cy2
        gap = ax - ay
        two_sided = (ax * cy2 + ay * cx2 + cx * cy * np.sqrt(total - gap * gap)) / total
        return np.where(causal, two_sided, one_sided)

    def neighbours_of(cells, among):
        candidates = np.add.outer(offsets, cells).ravel()
        candidates = candidates[among.take(candidates)]
        # Deduplicate without sorting: the last write of each index wins.
        order = counter[:candidates.size]
        stamp[candidates] = order
        return candidates[stamp.take(candidates) == order]

    with np.errstate(invalid="ignore", over="ignore"):
        band = neighbours_of(sources, open_cells)
        phi[band] = update(band)
        in_band[band] = True
        iterations = 0
        while band.size:
            iterations += 1
            if iterations > max_iterations:
                raise RuntimeError(f"solve_potential did not settle in {max_iterations} iterations")
            values = phi.take(band)
            # each group settles the cells within delta of its own band minimum, so
            # a group's potential does not depend on which groups march beside it
            group = band // plane
            lowest = np.full(n_groups, np.inf)
            np.minimum.at(lowest, group, values)
            accept = values <= lowest.take(group) + delta
            accepted = band[accept]
            band = band[~accept]
            final[accepted] = values[accept]
            open_cells[accepted] = False
            # Group marching's second pass: cells settled together may improve each
            # other. One or two Jacobi sweeps over the batch, the second restricted
            # to the cells next to one the first improved (the others would
            # recompute their current value).
            again = update(accepted)
            lower = again < values[accept]
            final[accepted[lower]] = again[lower]
            if passes == 2 and lower.any():
                improved = accepted[lower]
                in_batch[accepted] = True
                cells = neighbours_of(improved, in_batch)
                in_batch[accepted] = False
                again = update(cells)
                final[cells] = np.minimum(final.take(cells), again)
            fresh = neighbours_of(accepted, open_cells)
            if fresh.size:
                phi[fresh] = np.minimum(phi.take(fresh), update(fresh))
                newcomers = fresh[~in_band.take(fresh)]
                in_band[newcomers] = True
                band = np.concatenate([band, newcomers])
    return final.reshape(n_groups, ny + 2, width)[:, 1:-1, 1:-1].copy()


def potential_gradient(potential, cost, cell_size):
    """Upwind gradient :math:`\\nabla\\phi` of each group's potential, per cell.

    Per axis the upwind neighbour :math:`m` (among those lower than the cell, the
    one of least :math:`\\phi_m + hC_{\\to m}`) gives :math:`\\partial_x\\phi = (\\phi -
    \\phi_W)/h` or :math:`(\\phi_E - \\phi)/h`; zero when neither neighbour is
    lower (goals, local minima) and on unreachable cells.

    Parameters
    ----------
    potential : ndarray, shape (groups, ny, nx)
    cost : ndarray, shape (4, ny, nx)
    cell_size : float

    Returns
    -------
    gradient : ndarray, shape (groups, ny, nx, 2)
    upwind : ndarray of int, shape (groups, ny, nx, 2)
        The direction index (0 E, 1 N, 2 W, 3 S) taken per axis.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> cost = np.ones((4, 3, 3)); goals = np.zeros((1, 3, 3), bool); goals[0, 1, 0] = True
    >>> phi, _ = solve_potential(cost, goals, 1.0)
    >>> grad, _ = potential_gradient(phi, cost, 1.0)
    >>> grad[0, 1, 2]
    array([1., 0.])
    """
    potential, cost, h = _check_potential_cost(potential, cost, cell_size)
    steps = [_neighbor_stack(potential, d, np.inf) for d in range(4)]
    grads, picks = [], []
    for pos, neg in ((0, 2), (1, 3)):
        # Only neighbours lower than the cell are upwind; among them the one of
        # least phi_m + h C.
        with np.errstate(invalid="ignore"):
            via_pos = np.where(steps[pos] < potential, steps[pos] + h * cost[pos], np.inf)
            via_neg = np.where(steps[neg] < potential, steps[neg] + h * cost[neg], np.inf)
        take_pos = via_pos <= via_neg
        lower = np.where(take_pos, steps[pos], steps[neg])
        usable = np.isfinite(potential) & np.isfinite(np.minimum(via_pos, via_neg))
        with np.errstate(invalid="ignore"):
            diff = np.where(take_pos, lower - potential, potential - lower) / h
        grads.append(np.where(usable, diff, 0.0))
        picks.append(np.where(take_pos, pos, neg))
    return np.stack(grads, axis=-1), np.stack(picks, axis=-1)


def _check_potential_cost(potential, cost, cell_size):
    potential = check_array(potential, "potential", (None, None, None), finite=False)
    _check_no_nan(potential, "potential", allow_inf=True)
    cost = _check_faces(cost, "cost", potential.shape[1:], low=0.0, allow_inf=True)
    cell_size = check_scalar(cell_size, "cell_size", low=0.0, low_inclusive=False)
    return potential, cost, cell_size


def velocity_field(potential, cost, speeds, cell_size):
    """Velocity :math:`\\mathbf{v} = -f\\,\\nabla\\phi/\\|\\nabla\\phi\\|` per group and cell.

    The speed in the direction of motion :math:`\\mathbf{d}` blends the two upwind
    face speeds, :math:`f = d_x^2 f_{m_x} + d_y^2 f_{m_y}`. Zero where the
    gradient vanishes (goals) or the cell is unreachable.

    Parameters
    ----------
    potential : ndarray, shape (groups, ny, nx)
    cost : ndarray, shape (4, ny, nx)
    speeds : ndarray, shape (4, ny, nx)
        Face speeds :math:`f` in m/s.
    cell_size : float
        :math:`h` in m.

    Returns
    -------
    ndarray, shape (groups, ny, nx, 2)

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> goals = np.zeros((3, 3), bool); goals[1, 0] = True
    >>> params = make_params((3, 3), 1.0, goals)
    >>> fields = compute_fields(np.zeros((0, 2)), np.zeros((0, 2)), params)
    >>> fields.velocity[0, 1, 2]
    array([-1.4,  0. ])
    """
    potential, cost, cell_size = _check_potential_cost(potential, cost, cell_size)
    groups, ny, nx = potential.shape
    speeds = _check_faces(speeds, "speeds", (ny, nx), low=0.0, off_grid_nan=True)
    g, i, j = np.meshgrid(np.arange(groups), np.arange(ny), np.arange(nx), indexing="ij")
    padded = np.pad(potential, ((0, 0), (1, 1), (1, 1)), constant_values=np.inf)
    velocity = _cell_velocities(padded, cost, speeds, cell_size, g.ravel(), i.ravel(), j.ravel())
    return velocity.reshape(groups, ny, nx, 2)


def _cell_velocities(padded, cost, speeds, h, g, i, j):
    """Velocity ``(m, 2)`` of group ``g`` at cells ``(i, j)`` (index arrays ``(m,)``).

    ``padded`` is the potential ``(groups, ny + 2, nx + 2)`` with a border of ``inf``.
    Same upwind choice as :func:`potential_gradient`; only the cells asked for are
    computed (a step needs the four cells around each person, not the whole grid).
    """
    phi = padded[g, i + 1, j + 1]
    parts = []
    # (direction index, row offset, column offset) of the +/- neighbour per axis
    for (pos, pi, pj), (neg, ni, nj) in (((0, 1, 2), (2, 1, 0)), ((1, 2, 1), (3, 0, 1))):
        a = padded[g, i + pi, j + pj]
        b = padded[g, i + ni, j + nj]
        with np.errstate(invalid="ignore"):
            via_a = np.where(a < phi, a + h * cost[pos, i, j], np.inf)
            via_b = np.where(b < phi, b + h * cost[neg, i, j], np.inf)
            take = via_a <= via_b
            lower = np.where(take, a, b)
            usable = np.isfinite(phi) & np.isfinite(np.minimum(via_a, via_b))
            grad = np.where(usable, np.where(take, lower - phi, phi - lower) / h, 0.0)
        speed = np.where(take, speeds[pos, i, j], speeds[neg, i, j])
        parts.append((grad, np.where(np.isfinite(speed), speed, 0.0)))
    (gx, sx), (gy, sy) = parts
    norm = np.hypot(gx, gy)
    moving = norm > 0
    safe = np.where(moving, norm, 1.0)
    dx = -gx / safe
    dy = -gy / safe
    f = np.where(moving, dx * dx * sx + dy * dy * sy, 0.0)
    return np.stack([dx * f, dy * f], axis=-1)


@dataclasses.dataclass(frozen=True)
class Fields:
    """All grid fields of one step (for plotting and inspection).

    ``density (ny, nx)``, ``mean_velocity (ny, nx, 2)``, ``speeds (4, ny, nx)``,
    ``cost (4, ny, nx)``, ``potential (groups, ny, nx)``, ``reachable (groups, ny, nx)``
    and ``velocity (groups, ny, nx, 2)``.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.
    """

    density: np.ndarray
    mean_velocity: np.ndarray
    speeds: np.ndarray
    cost: np.ndarray
    potential: np.ndarray
    reachable: np.ndarray
    velocity: np.ndarray


def compute_fields(positions, velocities, params, weights=None):
    """Density, speed, cost, potential and velocity fields for the current crowd.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, 2)
        In m and m/s.
    params : Params
    weights : array_like, shape (n,), optional
        Each person's share of the density (1 by default).

    Returns
    -------
    Fields
        Density, average velocity, speeds, costs, potentials, velocities and the reachable mask.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> goals = np.zeros((4, 6), bool); goals[:, -1] = True
    >>> params = make_params((4, 6), 1.0, goals)
    >>> fields = compute_fields([[0.5, 0.5]], [[0.0, 0.0]], params)
    >>> fields.potential.shape, bool(fields.reachable.all())
    ((1, 4, 6), True)
    """
    density, mean_velocity = splat_density(positions, velocities, params, weights)
    speeds = speed_field(density, mean_velocity, params)
    cost = unit_cost(speeds, params)
    potential, reachable = solve_potential(cost, params.goals, params.cell_size)
    velocity = velocity_field(potential, cost, speeds, params.cell_size)
    return Fields(density, mean_velocity, speeds, cost, potential, reachable, velocity)


def _interpolate_velocity(groups, positions, params, velocity=None, padded=None, cost=None,
                          speeds=None):
    """Bilinear interpolation of each person's group velocity over free cells.

    Uses the full field ``velocity (groups, ny, nx, 2)`` when given, otherwise
    computes the velocity at the four cells around each person only.
    """
    ny, nx = params.shape
    u = (positions[:, 0] - params.origin[0]) / params.cell_size - 0.5
    v = (positions[:, 1] - params.origin[1]) / params.cell_size - 0.5
    j0 = np.floor(u).astype(np.int64)
    i0 = np.floor(v).astype(np.int64)
    dx = u - j0
    dy = v - i0
    corners = ((0, 0, (1 - dx) * (1 - dy)), (0, 1, dx * (1 - dy)),
               (1, 0, (1 - dx) * dy), (1, 1, dx * dy))
    rows = np.concatenate([np.clip(i0 + di, 0, ny - 1) for di, _, _ in corners])
    cols = np.concatenate([np.clip(j0 + dj, 0, nx - 1) for _, dj, _ in corners])
    weights = np.concatenate([w for _, _, w in corners]) * ~params.obstacles[rows, cols]
    groups4 = np.tile(groups, 4)
    if velocity is not None:
        corner_velocity = velocity[groups4, rows, cols]
    else:
        corner_velocity = _cell_velocities(padded, cost, speeds, params.cell_size, groups4, rows, cols)
    m = len(positions)
    total = (weights[:, None] * corner_velocity).reshape(4, m, 2).sum(axis=0)
    weight = weights.reshape(4, m).sum(axis=0)
    return total / np.where(weight > 0, weight, 1.0)[:, None]


def step(state, params, dt, fields=None):
    """One continuum-crowds step: fields, velocities, advection and constraints.

    People move with their group's velocity field (bilinear over free cells),
    then pairs closer than ``params.min_distance`` are pushed apart symmetrically
    (one pass over :meth:`scipy.spatial.cKDTree.query_pairs`), and a move that
    would enter an obstacle or leave the grid slides along the blocking axis or
    is cancelled. People on a goal cell of their group are marked arrived and stop.
    Without ``fields`` the step solves the potentials only of the groups with
    someone still walking, and evaluates the velocity only at the four cells
    around each person (the same values as the full field, see the tests).

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        Time step in s (> 0).
    fields : Fields, optional
        Precomputed :func:`compute_fields` for this state (recomputed otherwise).

    Returns
    -------
    State

    Raises
    ------
    ValueError
        For a bad ``dt`` or people outside the grid.

    Warns
    -----
    UnreachableWarning
        When someone stands on a cell from which their goal cannot be reached;
        they stay where they are (zero velocity, never NaN).

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = crossing_scenario(n_per_group=20, shape=(16, 16), rng=0)
    >>> new = step(state, params, 0.2)
    >>> bool(np.isfinite(new.positions).all())
    True
    """

    dt = check_time_step(dt)
    positions = check_array(state.positions, "positions", (None, 2))
    rows, cols = _cells_of(positions, params, "positions")
    active = ~state.arrived
    if fields is None:
        density, mean_velocity = splat_density(positions, state.velocities, params, active)
        speeds = speed_field(density, mean_velocity, params)
        cost = unit_cost(speeds, params)
        # Only the groups with someone still walking need a potential.
        needed = np.zeros(params.n_groups, dtype=bool)
        needed[state.groups[active]] = True
        padded = np.full((params.n_groups,) + tuple(np.add(params.shape, 2)), np.inf)
        if needed.any():
            padded[needed, 1:-1, 1:-1] = solve_potential(cost, params.goals[needed],
                                                         params.cell_size)[0]
        reachable = np.isfinite(padded[:, 1:-1, 1:-1])
        velocity_args = dict(padded=padded, cost=cost, speeds=speeds)
    else:
        reachable = fields.reachable
        velocity_args = dict(velocity=fields.velocity)
    stuck = active & ~reachable[state.groups, rows, cols]
    if np.any(stuck):
        warnings.warn(f"{int(stuck.sum())} person(s) cannot reach their goal; they stay put",
                      UnreachableWarning, stacklevel=2)
    velocities = _interpolate_velocity(state.groups, positions, params, **velocity_args)
    mobile = active & ~stuck
    velocities[~mobile] = 0.0
    new = positions + dt * velocities

    if params.min_distance > 0 and len(new) > 1:
        pairs = cKDTree(new).query_pairs(params.min_distance, output_type="ndarray")
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            gap = new[j] - new[i]
            dist = np.hypot(gap[:, 0], gap[:, 1])
            safe = np.where(dist > 1e-12, dist, 1.0)
            unit = np.where((dist > 1e-12)[:, None], gap / safe[:, None], [1.0, 0.0])
            push = 0.5 * (params.min_distance - dist)[:, None] * unit
            movable = mobile[i] & mobile[j]
            push = push * movable[:, None]
            n = len(new)
            shift = np.column_stack([np.bincount(j, push[:, k], minlength=n)
                                     - np.bincount(i, push[:, k], minlength=n) for k in range(2)])
            new = new + shift

    new = _respect_obstacles(positions, new, params)
    new_rows, new_cols = _cells_of(new, params, "positions")
    arrived = state.arrived | params.goals[state.groups, new_rows, new_cols]
    return State(new, (new - positions) / dt, state.groups, arrived)


def _blocked(points, params):
    x0, x1, y0, y1 = params.extent
    eps = 1e-9 * params.cell_size
    inside = ((points[:, 0] >= x0) & (points[:, 0] < x1 - eps)
              & (points[:, 1] >= y0) & (points[:, 1] < y1 - eps))
    ny, nx = params.shape
    cols = np.clip(((points[:, 0] - x0) / params.cell_size).astype(np.int64), 0, nx - 1)
    rows = np.clip(((points[:, 1] - y0) / params.cell_size).astype(np.int64), 0, ny - 1)
    return ~inside | params.obstacles[rows, cols]


def _respect_obstacles(old, new, params):
    """Cancel the parts of moves that enter blocked cells or leave the grid."""
    bad = _blocked(new, params)
    if not np.any(bad):
        return new
    result = new.copy()
    only_x = np.column_stack([new[:, 0], old[:, 1]])
    only_y = np.column_stack([old[:, 0], new[:, 1]])
    use_x = bad & ~_blocked(only_x, params)
    use_y = bad & ~use_x & ~_blocked(only_y, params)
    neither = bad & ~use_x & ~use_y
    result[use_x] = only_x[use_x]
    result[use_y] = only_y[use_y]
    result[neither] = old[neither]
    return result


# --------------------------------------------------------------------------- analysis
def lane_order(positions, groups, *, axis=0, slice_width=1.0, rng=None):
    """Lane order of a two-way flow: how often a person's nearest lateral neighbours share their group.

    People walk along ``axis``. Cut the crowd into slices :math:`|\\Delta x| \\le w/2`
    across the walking direction (``w = slice_width``). The *passing zone* is the
    set of people with someone of another group in their slice. For each of them
    take the nearest neighbour on each side across the flow (the closest above and
    the closest below in the lateral coordinate, within the slice) and count how
    many belong to the same group:

    .. math::

        \\Lambda = \\frac{\\#\\{\\text{same-group nearest lateral neighbours}\\}}
                        {\\#\\{\\text{nearest lateral neighbours}\\}}

    over the passing zone. Lanes (bands of one group side by side with bands of
    the other) give :math:`\\Lambda` near 1, a random mixture about 1/2 for equal
    groups, alternating single files 0. ``baseline`` is the same measure after
    the group labels of the passing zone are shuffled at random: the value a
    random mixture would have at the same positions.

    Parameters
    ----------
    positions : array_like, shape (n, 2)
        In m.
    groups : array_like of int, shape (n,)
    axis : {0, 1}
        Walking axis (0: along x, 1: along y).
    slice_width : float
        :math:`w` in m (> 0).
    rng : int or numpy.random.Generator, optional
        For the shuffled baseline.

    Returns
    -------
    order : float
        :math:`\\Lambda`; NaN when nobody is in the passing zone.
    baseline : float
        :math:`\\Lambda` with shuffled labels (NaN likewise).
    count : int
        People in the passing zone.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/09_continuum_crowds.ipynb : lanes in a corridor, measured over time.

    Examples
    --------
    Two lanes, two rows each, in every column: 4 of the 6 nearest lateral
    neighbours are of the same group.

    >>> x, y = np.meshgrid(np.arange(10.0), np.arange(4.0))
    >>> points = np.column_stack([x.ravel(), y.ravel()])
    >>> order, baseline, count = lane_order(points, (points[:, 1] >= 2).astype(int), rng=0)
    >>> round(order, 4), count
    (0.6667, 40)
    """
    positions = check_array(positions, "positions", (None, 2))
    n = positions.shape[0]
    groups = check_array(groups, "groups", (n,), dtype=None)
    if not (np.issubdtype(groups.dtype, np.integer) or np.issubdtype(groups.dtype, np.bool_)):
        if not np.issubdtype(groups.dtype, np.number) or np.any(np.mod(groups, 1) != 0):
            raise TypeError(f"Expected `groups` to hold integer labels, got dtype {groups.dtype}")
    if axis not in (0, 1):
        raise ValueError(f"Expected `axis` to be 0 or 1, got {axis!r}")
    slice_width = check_scalar(slice_width, "slice_width", low=0.0, low_inclusive=False)
    rng = check_rng(rng)
    along = positions[:, axis]
    across = positions[:, 1 - axis]
    # pairs in the same slice: |d along| <= w / 2 (a 1-D tree on the walking coordinate)
    tree = cKDTree(np.column_stack([along, np.zeros(n)]))
    pairs = tree.query_pairs(0.5 * slice_width, output_type="ndarray")
    first = np.concatenate([pairs[:, 0], pairs[:, 1]])
    second = np.concatenate([pairs[:, 1], pairs[:, 0]])
    zone = np.zeros(n, dtype=bool)
    zone[first[groups[first] != groups[second]]] = True
    # nearest neighbour above and below each person, within the slice
    lateral = across[second] - across[first]
    nearest = []
    for side in (lateral > 0, lateral < 0):
        a, b, gap = first[side], second[side], np.abs(lateral[side])
        order = np.lexsort((gap, a))
        a, b = a[order], b[order]
        head = np.ones(a.size, dtype=bool)
        head[1:] = a[1:] != a[:-1]
        keep = zone[a[head]]
        nearest.append((a[head][keep], b[head][keep]))
    a = np.concatenate([p[0] for p in nearest])
    b = np.concatenate([p[1] for p in nearest])
    count = int(zone.sum())
    if a.size == 0:
        return np.nan, np.nan, count

    def measure(labels):
        return float(np.mean(labels[a] == labels[b]))

    shuffled = groups.copy()
    members = np.flatnonzero(zone)
    shuffled[members] = rng.permutation(groups[members])
    return measure(groups), measure(shuffled), count


# -------------------------------------------------------------------------- scenarios
def _check_scenario(n_per_group, shape, cell_size):
    n_per_group = check_scalar(n_per_group, "n_per_group", low=1, integer=True)
    shape = _check_shape(shape)
    cell_size = check_scalar(cell_size, "cell_size", low=0.0, low_inclusive=False)
    return n_per_group, shape, cell_size


def _scatter(rng, n, box, params, taken=None):
    """``n`` random points in ``box = (x0, x1, y0, y1)`` on free cells."""
    points = np.empty((0, 2))
    while len(points) < n:
        trial = np.column_stack([rng.uniform(box[0], box[1], 2 * n), rng.uniform(box[2], box[3], 2 * n)])
        points = np.concatenate([points, trial[~_blocked(trial, params)]])
    return points[:n]


def crossing_scenario(n_per_group=400, shape=(64, 64), cell_size=1.0, rng=None, **constants):
    """Two groups crossing: one walks left to right, the other bottom to top.

    Lanes form where the streams cross. People start walking at ``f_max``
    (with zero start velocities a dense group would see zero flow speed and
    crawl at ``f_min``). Returns ``(state, params)``.

    Parameters
    ----------
    n_per_group : int
        People per group (>= 1; 400 by default).
    shape : (int, int)
        Grid ``(ny, nx)`` in cells.
    cell_size : float
        Cell edge in m (> 0).
    rng : None, int or numpy.random.Generator
        Source of the start positions.
    **constants
        Model constants passed to :func:`make_params` (``f_max``, ``alpha``, ...).

    Returns
    -------
    state : State
    params : Params

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = crossing_scenario(10, shape=(16, 16), rng=1)
    >>> state.positions.shape, params.n_groups
    ((20, 2), 2)
    """
    n_per_group, shape, cell_size = _check_scenario(n_per_group, shape, cell_size)
    rng = check_rng(rng)
    ny, nx = shape
    goals = np.zeros((2, ny, nx), bool)
    goals[0, :, -2:] = True
    goals[1, -2:, :] = True
    params = make_params(shape, cell_size, goals, **constants)
    w, hgt = nx * cell_size, ny * cell_size
    a = _scatter(rng, n_per_group, (0.0, 0.25 * w, 0.3 * hgt, 0.7 * hgt), params)
    b = _scatter(rng, n_per_group, (0.3 * w, 0.7 * w, 0.0, 0.25 * hgt), params)
    groups = np.repeat([0, 1], n_per_group)
    return _walking(np.concatenate([a, b]), groups, params, [[1.0, 0.0], [0.0, 1.0]]), params


def _walking(positions, groups, params, headings):
    """A state whose people already walk at ``f_max`` along their group's heading."""
    velocities = params.f_max * np.asarray(headings, float)[groups]
    return make_state(positions, groups, params, velocities=velocities)


def four_groups_scenario(n_per_group=400, shape=(64, 64), cell_size=1.0, rng=None, **constants):
    """Four groups start at the four sides of a square and head for the opposite side.

    Parameters
    ----------
    n_per_group : int
        People per group (>= 1; 400 by default).
    shape : (int, int)
        Grid ``(ny, nx)`` in cells.
    cell_size : float
        Cell edge in m (> 0).
    rng : None, int or numpy.random.Generator
        Source of the start positions.
    **constants
        Model constants passed to :func:`make_params` (``f_max``, ``alpha``, ...).

    Returns
    -------
    state : State
    params : Params

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = four_groups_scenario(5, shape=(20, 20), rng=2)
    >>> params.n_groups, int(state.groups.max())
    (4, 3)
    """
    n_per_group, shape, cell_size = _check_scenario(n_per_group, shape, cell_size)
    rng = check_rng(rng)
    ny, nx = shape
    goals = np.zeros((4, ny, nx), bool)
    goals[0, :, -2:] = True       # from the west to the east side
    goals[1, -2:, :] = True       # from the south to the north
    goals[2, :, :2] = True        # from the east to the west
    goals[3, :2, :] = True        # from the north to the south
    params = make_params(shape, cell_size, goals, **constants)
    w, hgt = nx * cell_size, ny * cell_size
    m = 0.2
    boxes = [(0.03 * w, m * w, m * hgt, (1 - m) * hgt), (m * w, (1 - m) * w, 0.03 * hgt, m * hgt),
             ((1 - m) * w, 0.97 * w, m * hgt, (1 - m) * hgt), (m * w, (1 - m) * w, (1 - m) * hgt, 0.97 * hgt)]
    points = [_scatter(rng, n_per_group, box, params) for box in boxes]
    groups = np.repeat(np.arange(4), n_per_group)
    headings = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]
    return _walking(np.concatenate(points), groups, params, headings), params


def corridor_scenario(n_per_group=300, shape=(32, 96), cell_size=1.0, rng=None, **constants):
    """A corridor with pillars; one group walks east, the other west.

    Parameters
    ----------
    n_per_group : int
        People per group (>= 1; 300 by default).
    shape : (int, int)
        Grid ``(ny, nx)`` in cells.
    cell_size : float
        Cell edge in m (> 0).
    rng : None, int or numpy.random.Generator
        Source of the start positions.
    **constants
        Model constants passed to :func:`make_params` (``f_max``, ``alpha``, ...).

    Returns
    -------
    state : State
    params : Params

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = corridor_scenario(10, shape=(16, 48), rng=3)
    >>> bool(params.obstacles.any()), state.positions.shape
    (True, (20, 2))
    """
    n_per_group, shape, cell_size = _check_scenario(n_per_group, shape, cell_size)
    rng = check_rng(rng)
    ny, nx = shape
    obstacles = np.zeros(shape, bool)
    obstacles[0, :] = obstacles[-1, :] = True
    for k, cx in enumerate(range(nx // 4, 3 * nx // 4 + 1, max(nx // 8, 2))):
        cy = ny // 3 if k % 2 == 0 else 2 * ny // 3
        obstacles[max(cy - ny // 10, 1):cy + ny // 10 + 1, cx - 1:cx + 2] = True
    goals = np.zeros((2, ny, nx), bool)
    goals[0, 1:-1, -2:] = True
    goals[1, 1:-1, :2] = True
    params = make_params(shape, cell_size, goals, obstacles=obstacles, **constants)
    w, hgt = nx * cell_size, ny * cell_size
    a = _scatter(rng, n_per_group, (0.02 * w, 0.2 * w, 0.0, hgt), params)
    b = _scatter(rng, n_per_group, (0.8 * w, 0.98 * w, 0.0, hgt), params)
    groups = np.repeat([0, 1], n_per_group)
    return _walking(np.concatenate([a, b]), groups, params, [[1.0, 0.0], [-1.0, 0.0]]), params


def counterflow_scenario(n_per_group=300, shape=(24, 120), cell_size=1.0, rng=None, **constants):
    """Two groups cross a walled corridor in opposite directions (east and west).

    Each group starts in a block at one end (the outer 30 % of the length) and
    heads for the far end. Where the streams meet, the flow-speed term makes
    cells of people walking your way cheap and cells of people walking against
    you dear, so the groups separate across the corridor and pass each other in
    lanes (measured by :func:`lane_order`). Returns ``(state, params)``.

    Parameters
    ----------
    n_per_group : int
        People per group (>= 1; 300 by default).
    shape : (int, int)
        Grid ``(ny, nx)`` in cells.
    cell_size : float
        Cell edge in m (> 0).
    rng : None, int or numpy.random.Generator
        Source of the start positions.
    **constants
        Model constants passed to :func:`make_params` (``f_max``, ``alpha``, ...).

    Returns
    -------
    state : State
    params : Params

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = counterflow_scenario(10, shape=(12, 40), rng=4)
    >>> state.positions.shape, bool(params.obstacles[0].all())
    ((20, 2), True)
    """
    n_per_group, shape, cell_size = _check_scenario(n_per_group, shape, cell_size)
    rng = check_rng(rng)
    ny, nx = shape
    obstacles = np.zeros(shape, bool)
    obstacles[0, :] = obstacles[-1, :] = True
    goals = np.zeros((2, ny, nx), bool)
    goals[0, 1:-1, -2:] = True
    goals[1, 1:-1, :2] = True
    params = make_params(shape, cell_size, goals, obstacles=obstacles, **constants)
    w, hgt = nx * cell_size, ny * cell_size
    a = _scatter(rng, n_per_group, (0.02 * w, 0.3 * w, 0.0, hgt), params)
    b = _scatter(rng, n_per_group, (0.7 * w, 0.98 * w, 0.0, hgt), params)
    groups = np.repeat([0, 1], n_per_group)
    return _walking(np.concatenate([a, b]), groups, params, [[1.0, 0.0], [-1.0, 0.0]]), params
