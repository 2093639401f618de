"""Velocity obstacles, reciprocal velocity obstacles (RVO) and ORCA.

Each agent ``A`` (position :math:`\\mathbf{p}_A`, velocity :math:`\\mathbf{v}_A`,
radius :math:`r_A`) sees its neighbours ``B`` as obstacles *in velocity space*:

* the **velocity obstacle** (速度障碍物) :math:`VO^A_B(\\mathbf{v}_B)` is the set of
  velocities of ``A`` that lead to a collision with ``B`` (moving at
  :math:`\\mathbf{v}_B`) at some time :math:`t \\ge 0`: a cone with apex
  :math:`\\mathbf{v}_B` around the direction :math:`\\mathbf{p}_B - \\mathbf{p}_A`,
  half-angle :math:`\\arcsin\\frac{r_A + r_B}{|\\mathbf{p}_B - \\mathbf{p}_A|}`;
* the **reciprocal velocity obstacle** (相互速度障碍物, van den Berg, Lin &
  Manocha 2008)

  .. math::

      RVO^A_B(\\mathbf{v}_B, \\mathbf{v}_A) =
      \\{\\mathbf{v}'_A \\mid 2\\mathbf{v}'_A - \\mathbf{v}_A \\in VO^A_B(\\mathbf{v}_B)\\}

  is the same cone moved to the apex :math:`(\\mathbf{v}_A + \\mathbf{v}_B)/2`: each
  agent takes half of the avoidance, which removes the oscillation of plain
  velocity obstacles (both agents swerving, then both swerving back);
* **ORCA** (van den Berg, Guy, Lin & Manocha 2011) replaces each cone, truncated
  at the time horizon :math:`\\tau`, by a half-plane of permitted velocities and
  picks the velocity closest to the preferred one inside all half-planes and the
  maximum-speed disc by a 2-D linear program, exactly as the RVO2 library does
  (``linearProgram1/2/3``).

Agents are arrays: positions, velocities and goals ``(n, 2)`` in m and m/s,
radii ``(n,)`` in m. Neighbours are the ``max_neighbors`` nearest agents closer
than ``neighbor_dist``, found with :class:`scipy.spatial.cKDTree`. Everything is
vectorised over agents (and over candidates and neighbours for RVO); the linear
programs are *batched incremental* LPs: the k-th constraint is processed for all
agents at once, and agents whose current solution already satisfies it skip it.
``linearProgram3``'s projected programs depend on the lines only, so they are
solved ahead in a few large batches and RVO2's scan then only picks them
(``_lp3``; the line-by-line form ``_lp3_reference`` is kept and tested equal
bit for bit).
No polygonal (static) obstacles are modelled, so RVO2's ``timeHorizonObst`` has
no counterpart in :class:`Params` (pass RVO2 its default 10 s when comparing).

Fidelity: :func:`orca_step` follows RVO2 2.0's ``RVOSimulator::doStep`` (neighbours,
ORCA lines, ``linearProgram2/3`` with ``RVO_EPSILON = 1e-5``, then a synchronous
update ``v <- v_new``, ``p <- p + v dt``) and :func:`circle_scenario` its
``examples/Circle.cpp`` (unit preferred velocity, the 1e-4 perturbation). Its new
velocities agree with RVO2's (float32) step by step to 1e-8 - 5e-4 m/s (up to
2e-3 m/s in ill-conditioned ``linearProgram3`` cases). RVO2 itself
is not collision-free on its Circle example: where an agent's half-planes have no
common point (the dense centre), ``linearProgram3`` is used and agents overlap
(RVO2 2.0.3 measured: minimum clearance -0.41 m with 100 agents, -0.70 m with
250, -0.84 m with 1,000 on radius 800); small symmetric circles (about 50 agents
or fewer at RVO2's spacing) stall in a ring, in RVO2 as here.

See Also
--------
course/08_rvo.ipynb : the chapter notebook (VO vs RVO vs ORCA on the circle).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
from scipy.spatial import cKDTree

from animlib._validation import check_array, check_indices, check_rng, check_scalar, check_time_step
from animlib.errors import OverlapWarning
from animlib.simulation import simulate as _simulate

__all__ = [
    "State",
    "Params",
    "CIRCLE_TIME_STEP",
    "make_state",
    "circle_scenario",
    "preferred_velocities",
    "find_neighbors",
    "overlapping_pairs",
    "min_clearance",
    "goals_reached",
    "velocity_obstacle",
    "reciprocal_velocity_obstacle",
    "in_velocity_obstacle",
    "time_to_collision",
    "select_velocity",
    "orca_half_planes",
    "solve_orca_lp",
    "vo_step",
    "rvo_step",
    "orca_step",
    "simulate",
]

#: RVO2's ``RVO_EPSILON``: lines closer to parallel than this are treated as parallel.
_EPSILON = 1e-5

#: Penalty added, in collision mode, to a candidate that would push two overlapping
#: discs deeper into each other (see :func:`select_velocity`).
_DEEPER_SURCHARGE = 1e6


#: RVO2's Circle example time step ``timeStep`` in s: the ``dt`` to pass with
#: :func:`circle_scenario` (the time step is an argument of every step, never a
#: field of :class:`Params`).
CIRCLE_TIME_STEP = 0.25


@dataclasses.dataclass(frozen=True)
class State:
    """Agents: positions, velocities, goals ``(n, 2)`` (m, m/s, m) and radii ``(n,)`` (m).

    Radii must be positive and every value finite. Building a state does not warn
    about overlaps (the steps build states every step); :func:`make_state` does.

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.
    """

    positions: np.ndarray
    velocities: np.ndarray
    goals: np.ndarray
    radii: np.ndarray

    def __post_init__(self):
        positions = check_array(self.positions, "positions", (None, 2))
        n = positions.shape[0]
        velocities = check_array(self.velocities, "velocities", (n, 2))
        goals = check_array(self.goals, "goals", (n, 2))
        radii = check_array(self.radii, "radii", (n,))
        if n and radii.min() <= 0.0:
            raise ValueError(f"Expected `radii` > 0, got minimum {radii.min()}")
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "velocities", velocities)
        object.__setattr__(self, "goals", goals)
        object.__setattr__(self, "radii", radii)


@dataclasses.dataclass(frozen=True)
class Params:
    """Parameters shared by VO, RVO and ORCA (RVO2's agent defaults).

    Attributes
    ----------
    neighbor_dist : float
        Neighbours are the agents whose centres are closer than this, in m (> 0).
    max_neighbors : int
        At most this many (nearest) neighbours are considered (>= 1).
    time_horizon : float
        ORCA's time horizon :math:`\\tau` in s (> 0): velocities safe for at
        least this long are permitted.
    max_speed : float
        Maximum speed in m/s (> 0).
    pref_speed : float
        Preferred speed towards the goal in m/s (> 0); RVO2's Circle example
        uses a unit vector towards the goal.
    n_samples : int
        RVO/VO: number of random candidate velocities per agent (>= 1); the
        preferred velocity is always added as one more candidate.
    safety_factor : float
        RVO/VO: weight :math:`w` of the time-to-collision term in the penalty
        (>= 0).
    max_accel : float or None
        RVO/VO: largest change of velocity per second in m/s² (> 0), or None
        for no limit.
    pref_perturbation : float
        ORCA: each step, every preferred velocity is moved by a random vector
        of uniform direction and uniform length in ``[0, pref_perturbation)``
        m/s (>= 0), as RVO2's Circle example does with 1e-4 "to avoid deadlocks
        due to perfect symmetry". 0 (the default; RVO2's library itself adds
        nothing) makes :func:`orca_step` deterministic; :func:`circle_scenario`
        sets RVO2's 1e-4.

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.
    """

    neighbor_dist: float = 15.0
    max_neighbors: int = 10
    time_horizon: float = 10.0
    max_speed: float = 2.0
    pref_speed: float = 1.0
    n_samples: int = 250
    safety_factor: float = 7.5
    max_accel: float | None = None
    pref_perturbation: float = 0.0

    def __post_init__(self):
        positive = ("neighbor_dist", "time_horizon", "max_speed", "pref_speed")
        for name in positive:
            check_scalar(getattr(self, name), name, low=0.0, low_inclusive=False)
        check_scalar(self.max_neighbors, "max_neighbors", low=1, integer=True)
        check_scalar(self.n_samples, "n_samples", low=1, integer=True)
        check_scalar(self.safety_factor, "safety_factor", low=0.0)
        check_scalar(self.pref_perturbation, "pref_perturbation", low=0.0)
        if self.max_accel is not None:
            check_scalar(self.max_accel, "max_accel", low=0.0, low_inclusive=False)


# --------------------------------------------------------------------------- helpers
def _check_non_negative(array, name):
    if np.any(array < 0.0):
        raise ValueError(f"Expected `{name}` to be >= 0, got minimum {float(np.min(array))}")
    return array


def _det(a, b):
    """2-D cross product ``a_x b_y - a_y b_x`` over the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def make_state(positions, goals, radii=1.5, velocities=None):
    """Build a :class:`State`, warning when agents start overlapping.

    Parameters
    ----------
    positions, goals : array_like, shape (n, 2)
        Start positions and goals in m.
    radii : float or array_like, shape (n,)
        Agent radii in m (> 0).
    velocities : array_like, shape (n, 2), optional
        Start velocities in m/s (zero by default).

    Returns
    -------
    State

    Raises
    ------
    ValueError
        On wrong shapes, non-finite values or non-positive radii.

    Warns
    -----
    OverlapWarning
        When two agents overlap; ORCA and RVO separate them in the next steps.

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> state = make_state([[0.0, 0.0], [5.0, 0.0]], [[5.0, 0.0], [0.0, 0.0]], radii=1.0)
    >>> state.radii
    array([1., 1.])
    """
    positions = check_array(positions, "positions", (None, 2))
    n = positions.shape[0]
    radii = check_array(radii, "radii")
    if radii.ndim == 0:
        radii = np.full(n, float(radii))
    if velocities is None:
        velocities = np.zeros((n, 2))
    state = State(positions, velocities, goals, radii)
    pairs = overlapping_pairs(state.positions, state.radii)
    if len(pairs):
        warnings.warn(
            f"{len(pairs)} pair(s) of agents overlap at the start, e.g. agents "
            f"{pairs[0, 0]} and {pairs[0, 1]}; they will be pushed apart",
            OverlapWarning, stacklevel=2)
    return state


def circle_scenario(n_agents=250, radius=200.0, **overrides):
    """RVO2's Circle example: agents on a circle heading for the antipodal points.

    Agent ``i`` starts at ``radius (cos 2 pi i / n, sin 2 pi i / n)`` with its goal
    at the opposite point. Defaults are RVO2's: 250 agents, circle radius 200 m,
    time step 0.25 s, neighbour distance 15 m, at most 10 neighbours, time horizons
    10 s, agent radius 1.5 m, maximum speed 2 m/s (preferred speed 1 m/s), and
    the Circle example's random perturbation of the preferred velocities by up
    to 1e-4 m/s (``pref_perturbation``) that breaks the perfect symmetry.

    Parameters
    ----------
    n_agents : int
        Number of agents (>= 1).
    radius : float
        Circle radius in m (> 0). ``n_agents=1000, radius=800.0`` keeps the spacing.
    **overrides
        Any :class:`Params` field, or ``agent_radius`` (m).

    Returns
    -------
    state : State
    params : Params

    Raises
    ------
    TypeError
        For an unknown override.

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = circle_scenario(4, radius=10.0)
    >>> state.goals[0], CIRCLE_TIME_STEP
    (array([-10.,  -0.]), 0.25)
    """
    n_agents = check_scalar(n_agents, "n_agents", low=1, integer=True)
    radius = check_scalar(radius, "radius", low=0.0, low_inclusive=False)
    agent_radius = check_scalar(overrides.pop("agent_radius", 1.5), "agent_radius",
                                low=0.0, low_inclusive=False)
    fields = {f.name for f in dataclasses.fields(Params)}
    unknown = set(overrides) - fields
    if unknown:
        raise TypeError(f"Unknown override(s) {sorted(unknown)}; expected `agent_radius` "
                        f"or Params fields {sorted(fields)}")
    overrides.setdefault("pref_perturbation", 1e-4)
    params = Params(**overrides)
    angles = np.arange(n_agents) * (2.0 * np.pi / n_agents)
    positions = radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    state = make_state(positions, -positions, np.full(n_agents, agent_radius))
    return state, params


def preferred_velocities(positions, goals, pref_speed=1.0):
    """Preferred velocity towards the goal, as RVO2's Circle example sets it.

    .. math::

        \\mathbf{v}^{pref} = \\mathbf{g} - \\mathbf{p}, \\text{ scaled to length }
        v_{pref} \\text{ when } |\\mathbf{g} - \\mathbf{p}| > v_{pref}

    Parameters
    ----------
    positions, goals : array_like, shape (n, 2)
        In m.
    pref_speed : float
        In m/s (> 0).

    Returns
    -------
    ndarray, shape (n, 2)
        In m/s.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> preferred_velocities([[0.0, 0.0], [0.0, 0.0]], [[3.0, 4.0], [0.3, 0.4]])
    array([[0.6, 0.8],
           [0.3, 0.4]])
    """
    positions = check_array(positions, "positions", (None, 2))
    goals = check_array(goals, "goals", positions.shape)
    pref_speed = check_scalar(pref_speed, "pref_speed", low=0.0, low_inclusive=False)
    return _preferred_velocities(positions, goals, pref_speed)


def _preferred_velocities(positions, goals, pref_speed):
    """:func:`preferred_velocities` on validated arrays (the steps' inner call)."""
    to_goal = goals - positions
    dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
    scale = np.where(dist > pref_speed, pref_speed / np.maximum(dist, 1e-300), 1.0)
    return to_goal * scale[:, None]


def find_neighbors(positions, neighbor_dist, max_neighbors):
    """The nearest other agents closer than ``neighbor_dist``, nearest first.

    A :class:`scipy.spatial.cKDTree` query with ``k = max_neighbors + 1`` and
    ``distance_upper_bound = neighbor_dist``; the agent itself is dropped.

    Parameters
    ----------
    positions : array_like, shape (n, 2)
    neighbor_dist : float
        In m (> 0).
    max_neighbors : int
        (>= 1).

    Returns
    -------
    indices : ndarray of int, shape (n, max_neighbors)
        Neighbour indices (padding entries hold the agent's own index).
    mask : ndarray of bool, shape (n, max_neighbors)
        Which entries are real neighbours.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> idx, mask = find_neighbors([[0.0, 0.0], [1.0, 0.0], [9.0, 0.0]], 2.0, 2)
    >>> idx[0, mask[0]], idx[2, mask[2]]
    (array([1]), array([], dtype=int64))
    """
    positions = check_array(positions, "positions", (None, 2))
    neighbor_dist = check_scalar(neighbor_dist, "neighbor_dist", low=0.0, low_inclusive=False)
    k = check_scalar(max_neighbors, "max_neighbors", low=1, integer=True)
    return _find_neighbors(positions, neighbor_dist, k)


def _find_neighbors(positions, neighbor_dist, k):
    """:func:`find_neighbors` on validated arguments (the steps' inner call)."""
    n = positions.shape[0]
    own = np.arange(n)
    if n <= 1:
        return np.repeat(own[:, None], k, axis=1), np.zeros((n, k), dtype=bool)
    tree = cKDTree(positions)
    _, idx = tree.query(positions, k=min(k + 1, n), distance_upper_bound=neighbor_dist)
    idx = idx.reshape(n, -1)
    mask = (idx < n) & (idx != own[:, None])
    if np.any(idx[:, 0] != own):
        # Coincident agents can come before the agent itself: compact stably.
        order = np.argsort(~mask, axis=1, kind="stable")
        idx = np.take_along_axis(idx, order, axis=1)
        mask = np.take_along_axis(mask, order, axis=1)
    else:
        idx, mask = idx[:, 1:], mask[:, 1:]
    idx, mask = idx[:, :k], mask[:, :k]
    if idx.shape[1] < k:
        pad = k - idx.shape[1]
        idx = np.concatenate([idx, np.repeat(own[:, None], pad, axis=1)], axis=1)
        mask = np.concatenate([mask, np.zeros((n, pad), dtype=bool)], axis=1)
    idx = np.where(mask, idx, own[:, None])
    return idx, mask


def overlapping_pairs(positions, radii, tolerance=0.0):
    """Pairs of agents whose discs overlap by more than ``tolerance``.

    Parameters
    ----------
    positions : array_like, shape (n, 2)
    radii : array_like, shape (n,)
    tolerance : float
        Allowed overlap in m (>= 0).

    Returns
    -------
    ndarray of int, shape (m, 2)
        Index pairs ``i < j`` with :math:`|\\mathbf{p}_i - \\mathbf{p}_j| < r_i + r_j - tol`.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> overlapping_pairs([[0.0, 0.0], [1.0, 0.0], [5.0, 0.0]], [1.0, 1.0, 1.0])
    array([[0, 1]])
    """
    positions = check_array(positions, "positions", (None, 2))
    radii = check_array(radii, "radii", (positions.shape[0],))
    tolerance = check_scalar(tolerance, "tolerance", low=0.0)
    if positions.shape[0] < 2:
        return np.zeros((0, 2), dtype=np.int64)
    pairs = cKDTree(positions).query_pairs(2.0 * radii.max(), output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    gap = positions[pairs[:, 0]] - positions[pairs[:, 1]]
    dist = np.hypot(gap[:, 0], gap[:, 1])
    keep = dist < radii[pairs[:, 0]] + radii[pairs[:, 1]] - tolerance
    pairs = np.sort(pairs[keep], axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))].astype(np.int64)


def min_clearance(positions, radii):
    """Smallest :math:`|\\mathbf{p}_i - \\mathbf{p}_j| - (r_i + r_j)` over all pairs.

    Negative when two agents overlap; ``inf`` for fewer than two agents. Exact
    whenever it is negative or all radii are equal (nearest centres otherwise).

    Parameters
    ----------
    positions : array_like, shape (n, 2)
        Agent centres in m.
    radii : array_like, shape (n,)
        Agent radii in m.

    Returns
    -------
    float
        In m.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> float(min_clearance([[0.0, 0.0], [3.0, 0.0], [10.0, 0.0]], [1.0, 1.0, 1.0]))
    1.0
    """
    positions = check_array(positions, "positions", (None, 2))
    radii = check_array(radii, "radii", (positions.shape[0],))
    if positions.shape[0] < 2:
        return np.inf
    tree = cKDTree(positions)
    dist, idx = tree.query(positions, k=2)
    clearance = float(np.min(dist[:, 1] - radii - radii[idx[:, 1]]))
    pairs = tree.query_pairs(2.0 * radii.max(), output_type="ndarray")
    if len(pairs):
        gap = positions[pairs[:, 0]] - positions[pairs[:, 1]]
        pair_clear = np.hypot(gap[:, 0], gap[:, 1]) - radii[pairs[:, 0]] - radii[pairs[:, 1]]
        clearance = min(clearance, float(pair_clear.min()))
    return clearance


def goals_reached(state):
    """Boolean ``(n,)``: agent within its own radius of its goal (RVO2's test).

    Parameters
    ----------
    state : State

    Returns
    -------
    ndarray of bool, shape (n,)

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> state = make_state([[0.0, 0.0], [5.0, 0.0]], [[1.0, 0.0], [0.0, 0.0]], radii=1.5)
    >>> goals_reached(state)
    array([ True, False])
    """
    gap = state.positions - state.goals
    return gap[:, 0] ** 2 + gap[:, 1] ** 2 <= state.radii ** 2


# ------------------------------------------------------------------ velocity obstacles
def velocity_obstacle(position_a, position_b, velocity_b, combined_radius):
    """The velocity obstacle :math:`VO^A_B(\\mathbf{v}_B)` as a cone.

    .. math::

        VO^A_B(\\mathbf{v}_B) = \\{\\mathbf{v} \\mid \\exists t \\ge 0:
        |\\mathbf{p}_A + t(\\mathbf{v} - \\mathbf{v}_B) - \\mathbf{p}_B| < r_A + r_B\\}

    Parameters
    ----------
    position_a, position_b, velocity_b : array_like, shape (..., 2)
    combined_radius : array_like, shape (...)
        :math:`r_A + r_B` in m (> 0).

    Returns
    -------
    apex : ndarray, shape (..., 2)
        :math:`\\mathbf{v}_B`.
    left, right : ndarray, shape (..., 2)
        Unit directions of the cone's legs (left leg counter-clockwise from the
        axis :math:`\\mathbf{p}_B - \\mathbf{p}_A`). When the agents overlap the
        obstacle is the whole plane and both legs are NaN.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    reciprocal_velocity_obstacle, in_velocity_obstacle

    Examples
    --------
    >>> apex, left, right = velocity_obstacle([0, 0], [2, 0], [0, 1], np.sqrt(2))
    >>> np.round(left, 6), np.round(right, 6)
    (array([0.707107, 0.707107]), array([ 0.707107, -0.707107]))
    """
    position_a = check_array(position_a, "position_a", (..., 2))
    position_b = check_array(position_b, "position_b", (..., 2))
    apex = check_array(velocity_b, "velocity_b", (..., 2))
    combined_radius = check_array(combined_radius, "combined_radius")
    if np.any(combined_radius <= 0):
        raise ValueError("Expected `combined_radius` > 0, got a non-positive value")
    axis = position_b - position_a
    dist = np.hypot(axis[..., 0], axis[..., 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        half = np.arcsin(combined_radius / dist)  # NaN when overlapping
        angle = np.arctan2(axis[..., 1], axis[..., 0])
    left = np.stack([np.cos(angle + half), np.sin(angle + half)], axis=-1)
    right = np.stack([np.cos(angle - half), np.sin(angle - half)], axis=-1)
    apex = np.broadcast_to(apex, left.shape).copy()
    return apex, left, right


def reciprocal_velocity_obstacle(position_a, velocity_a, position_b, velocity_b, combined_radius):
    """The reciprocal velocity obstacle :math:`RVO^A_B(\\mathbf{v}_B, \\mathbf{v}_A)`.

    .. math::

        RVO^A_B(\\mathbf{v}_B, \\mathbf{v}_A) =
        \\{\\mathbf{v}'_A \\mid 2\\mathbf{v}'_A - \\mathbf{v}_A \\in VO^A_B(\\mathbf{v}_B)\\}

    the cone of :func:`velocity_obstacle` moved to the apex
    :math:`(\\mathbf{v}_A + \\mathbf{v}_B)/2`. It is symmetric: ``v`` lies in
    :math:`RVO^A_B` exactly when :math:`\\mathbf{v}_A + \\mathbf{v}_B - \\mathbf{v}` lies
    in :math:`RVO^B_A` (point reflection through the common apex).

    Parameters
    ----------
    position_a, velocity_a, position_b, velocity_b : array_like, shape (..., 2)
        Positions (m) and velocities (m/s) of agents A and B.
    combined_radius : array_like, shape (...)
        :math:`r_A + r_B` in m.

    Returns
    -------
    apex, left, right : ndarray, shape (..., 2)
        As in :func:`velocity_obstacle`.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> apex, _, _ = reciprocal_velocity_obstacle([0, 0], [1, 0], [4, 0], [-1, 0], 2.0)
    >>> apex
    array([0., 0.])
    """
    velocity_a = check_array(velocity_a, "velocity_a", (..., 2))
    velocity_b = check_array(velocity_b, "velocity_b", (..., 2))
    _, left, right = velocity_obstacle(position_a, position_b, velocity_b, combined_radius)
    apex = np.broadcast_to(0.5 * (velocity_a + velocity_b), left.shape).copy()
    return apex, left, right


def time_to_collision(relative_position, relative_velocity, combined_radius, colliding=False):
    """First time at which two discs moving at constant velocity touch.

    With :math:`\\mathbf{b} = \\mathbf{p}_B - \\mathbf{p}_A`, relative velocity
    :math:`\\mathbf{w}` (of ``A`` w.r.t. ``B``) and :math:`R = r_A + r_B`, the
    smallest :math:`t \\ge 0` with :math:`|t\\mathbf{w} - \\mathbf{b}| = R`:

    .. math::

        t = \\frac{\\mathbf{w}\\cdot\\mathbf{b} - \\sqrt{R^2|\\mathbf{w}|^2 -
        (\\mathbf{w}\\times\\mathbf{b})^2}}{|\\mathbf{w}|^2}

    (``inf`` when the ray misses or the contact lies in the past). With
    ``colliding=True`` (discs already overlapping) it returns the time at which
    they *separate* (the ``+`` root), or ``-inf`` when that is undefined, as the
    RVO library does.

    Parameters
    ----------
    relative_position, relative_velocity : array_like, shape (..., 2)
    combined_radius : array_like, shape (...)
    colliding : bool or array_like of bool, shape (...)

    Returns
    -------
    ndarray, shape (...)
        In s.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> float(time_to_collision([4.0, 0.0], [1.0, 0.0], 2.0))
    2.0
    >>> float(time_to_collision([4.0, 0.0], [0.0, 1.0], 2.0))
    inf
    """
    b = check_array(relative_position, "relative_position", (..., 2))
    w = check_array(relative_velocity, "relative_velocity", (..., 2))
    radius = _check_non_negative(check_array(combined_radius, "combined_radius"), "combined_radius")
    return _time_to_collision(b, w, radius, np.asarray(colliding, dtype=bool))


def _time_to_collision(b, w, radius, colliding):
    w2 = _dot(w, w)
    cross = _det(w, b)
    disc = radius * radius * w2 - cross * cross
    hit = disc > 0.0
    root = np.sqrt(np.where(hit, disc, 0.0))
    proj = _dot(w, b)
    safe_w2 = np.where(hit, w2, 1.0)
    enter = (proj - root) / safe_w2
    leave = (proj + root) / safe_w2
    free_time = np.where(hit & (enter >= 0.0), enter, np.inf)
    coll_time = np.where(hit & (leave >= 0.0), leave, -np.inf)
    return np.where(colliding, coll_time, free_time)


def in_velocity_obstacle(position_a, position_b, apex, combined_radius, velocity):
    """Whether ``velocity`` lies in the (reciprocal) velocity obstacle with ``apex``.

    ``v`` is in the cone when the ray :math:`\\mathbf{p}_A + t(\\mathbf{v} - \\text{apex})`,
    :math:`t \\ge 0`, meets the disc of radius :math:`r_A + r_B` about
    :math:`\\mathbf{p}_B`. Use ``apex = v_B`` for :math:`VO^A_B` and
    ``apex = (v_A + v_B)/2`` with ``velocity = v'`` for :math:`RVO^A_B`
    (then :math:`2(\\mathbf{v}' - \\text{apex}) = 2\\mathbf{v}' - \\mathbf{v}_A - \\mathbf{v}_B`
    points the same way).

    Parameters
    ----------
    position_a, position_b : array_like, shape (..., 2)
        Agent positions in m.
    apex : array_like, shape (..., 2)
        The cone's apex in m/s.
    combined_radius : array_like, shape (...)
        :math:`r_A + r_B` in m.
    velocity : array_like, shape (..., 2)
        The velocity tested, in m/s.

    Returns
    -------
    ndarray of bool, shape (...)

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> bool(in_velocity_obstacle([0, 0], [4, 0], [0, 0], 2.0, [1, 0.1]))
    True
    >>> bool(in_velocity_obstacle([0, 0], [4, 0], [0, 0], 2.0, [-1, 0]))
    False
    """
    position_a = check_array(position_a, "position_a", (..., 2))
    position_b = check_array(position_b, "position_b", (..., 2))
    apex = check_array(apex, "apex", (..., 2))
    velocity = check_array(velocity, "velocity", (..., 2))
    radius = check_array(combined_radius, "combined_radius")
    b = position_b - position_a
    inside = _dot(b, b) < radius ** 2
    t = _time_to_collision(b, velocity - apex, radius, False)
    return inside | np.isfinite(t)


def select_velocity(position, velocity, radius, pref_velocity, neighbor_positions,
                    neighbor_velocities, neighbor_radii, candidates, *, safety_factor=7.5,
                    time_step=0.25, max_speed=2.0, neighbor_mask=None, reciprocal=True):
    """RVO velocity selection (van den Berg et al. 2008): least-penalty candidate.

    For each candidate :math:`\\mathbf{v}'` and neighbour ``B`` the time to
    collision :math:`tc_B(\\mathbf{v}')` is that of the relative velocity
    :math:`2\\mathbf{v}' - \\mathbf{v}_A - \\mathbf{v}_B` (RVO) or
    :math:`\\mathbf{v}' - \\mathbf{v}_B` (plain VO); the penalty is

    .. math::

        penalty(\\mathbf{v}') = \\frac{w}{\\min_B tc_B(\\mathbf{v}')} +
        \\|\\mathbf{v}^{pref} - \\mathbf{v}'\\|

    and the candidate of least penalty is chosen (the first on ties). An agent
    that already overlaps a neighbour is in *collision mode* (as in the RVO
    library): for each *overlapping* neighbour the term becomes
    :math:`w/tc_B` with :math:`tc_B = -\\lceil t_{exit}/\\Delta t\\rceil -
    |\\mathbf{v}'|^2/v_{max}^2` (negative: the sooner the discs separate, the
    lower), the slowest exit counts, and the distance term is dropped, so the
    agent picks the velocity that gets it out fastest. The neighbours it does
    *not* overlap keep their ordinary :math:`w/tc_B`, added to it, and a
    candidate whose relative velocity closes in on an overlapping neighbour
    (:math:`\\mathbf{w}\\cdot\\mathbf{b} > 0`) is ranked after every candidate
    that does not. Why: the RVO library applies the exit time to every
    neighbour, so a candidate whose ray crosses a distant neighbour gets that
    neighbour's long "exit" time; and in a crowd backing out of one overlap
    runs into the next neighbour, whose ordinary penalty is unbounded while the
    exit penalty lies in :math:`[-w, 0)`. Either way pushing deeper into the
    overlapping agent looked cheapest, and on ``circle_scenario(40,
    radius=40.0)`` agents passed almost through each other (deepest overlap
    0.05 to 2.93 m over seeds 0-5 with 1.5 m radii; 0.01 to 0.16 m over
    seeds 0-15 now, see ``tests/test_rvo.py``).

    Vectorised over agents (leading dimensions), candidates and neighbours.

    Parameters
    ----------
    position, velocity, pref_velocity : array_like, shape (..., 2)
        Agent A, in m and m/s.
    radius : array_like, shape (...)
        :math:`r_A` in m.
    neighbor_positions, neighbor_velocities : array_like, shape (..., k, 2)
    neighbor_radii : array_like, shape (..., k)
    candidates : array_like, shape (..., s, 2)
        Candidate velocities in m/s.
    safety_factor : float
        :math:`w` (>= 0).
    time_step : float
        :math:`\\Delta t` in s (> 0), used in collision mode.
    max_speed : float
        :math:`v_{max}` in m/s (> 0), used in collision mode.
    neighbor_mask : array_like of bool, shape (..., k), optional
        Which neighbour entries are real (all by default).
    reciprocal : bool
        RVO (True) or plain VO (False).

    Returns
    -------
    ndarray, shape (..., 2)
        The chosen velocity.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    Two agents approaching head-on: the RVO choice swerves, the preferred
    velocity (straight on) would collide.

    >>> cands = np.array([[1.0, 0.0], [0.7, 0.7], [0.7, -0.7]])
    >>> select_velocity([0, 0], [1, 0], 0.5, [1, 0], [[4, 0]], [[-1, 0]], [0.5], cands)
    array([0.7, 0.7])
    """
    position = check_array(position, "position", (..., 2))
    velocity = check_array(velocity, "velocity", (..., 2))
    pref_velocity = check_array(pref_velocity, "pref_velocity", (..., 2))
    radius = _check_non_negative(check_array(radius, "radius"), "radius")
    nb_pos = check_array(neighbor_positions, "neighbor_positions")
    nb_vel = check_array(neighbor_velocities, "neighbor_velocities", (..., 2))
    nb_rad = _check_non_negative(check_array(neighbor_radii, "neighbor_radii"), "neighbor_radii")
    candidates = check_array(candidates, "candidates", (..., None, 2))
    safety_factor = check_scalar(safety_factor, "safety_factor", low=0.0)
    time_step = check_time_step(time_step, "time_step")
    max_speed = check_scalar(max_speed, "max_speed", low=0.0, low_inclusive=False)
    if nb_pos.shape[-1:] != (2,) or nb_pos.ndim < 2:
        raise ValueError(f"Expected `neighbor_positions` to have shape (..., k, 2), got {nb_pos.shape}")
    if neighbor_mask is None:
        neighbor_mask = np.ones(nb_pos.shape[:-1], dtype=bool)
    neighbor_mask = np.asarray(neighbor_mask, dtype=bool)

    rel_pos = nb_pos - position[..., None, :]                      # (..., k, 2)
    combined = nb_rad + radius[..., None]                            # (..., k)
    overlap = neighbor_mask & (_dot(rel_pos, rel_pos) < combined ** 2)
    colliding = np.any(overlap, axis=-1)                             # (...)
    if reciprocal:
        shift = velocity[..., None, :] + nb_vel                      # (..., k, 2)
        rel_vel = 2.0 * candidates[..., :, None, :] - shift[..., None, :, :]
    else:
        rel_vel = candidates[..., :, None, :] - nb_vel[..., None, :, :]
    b = rel_pos[..., None, :, :]                                     # (..., 1, k, 2)
    combined_b = combined[..., None, :]                              # (..., 1, k)
    # Neighbours that do not overlap A: the usual time to collision, the nearest one counts.
    apart = (neighbor_mask & ~overlap)[..., None, :]
    t_free = np.where(apart, _time_to_collision(b, rel_vel, combined_b, False), np.inf)
    t_free = t_free.min(axis=-1, initial=np.inf)                     # (..., s)
    with np.errstate(divide="ignore"):
        free_penalty = np.where(t_free == 0.0, np.inf, safety_factor / t_free)
    # Neighbours that overlap A (collision mode): time until the discs separate, in
    # steps, minus a speed bonus; the slowest exit (least negative penalty) counts.
    t_exit = _time_to_collision(b, rel_vel, combined_b, True)       # -inf: never separates
    speed2 = _dot(candidates, candidates) / max_speed ** 2          # (..., s)
    with np.errstate(invalid="ignore", divide="ignore"):
        exit_tc = -np.ceil(t_exit / time_step) - speed2[..., :, None]
        per_neighbour = np.where(np.isfinite(exit_tc), safety_factor / exit_tc, 0.0)
    # A candidate that closes in on an overlapping neighbour (w . b > 0) would push
    # the discs deeper into each other: it is ranked after every candidate that
    # does not (a large finite surcharge keeps the exit ranking among them).
    closing = _dot(rel_vel, b) > 0.0
    per_neighbour = np.where(closing, per_neighbour + _DEEPER_SURCHARGE, per_neighbour)
    per_neighbour = np.where(overlap[..., None, :], per_neighbour, -np.inf)
    exit_penalty = per_neighbour.max(axis=-1, initial=-np.inf)
    exit_penalty = np.where(colliding[..., None], exit_penalty, 0.0)
    # Away from collisions the distance to the preferred velocity counts; in
    # collision mode only getting out does.
    diff = pref_velocity[..., None, :] - candidates
    distance = np.where(colliding[..., None], 0.0, np.hypot(diff[..., 0], diff[..., 1]))
    penalty = free_penalty + exit_penalty + distance
    penalty = np.where(np.isnan(penalty), np.inf, penalty)
    best = np.argmin(penalty, axis=-1)
    return np.take_along_axis(candidates, best[..., None, None], axis=-2)[..., 0, :]


def _sample_disc(rng, shape, max_speed):
    """Uniform samples in the disc of radius ``max_speed``, shape ``shape + (2,)``."""
    r = max_speed * np.sqrt(rng.random(shape))
    a = 2.0 * np.pi * rng.random(shape)
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)


def _sampled_step(state, params, dt, rng, reciprocal):
    dt = check_time_step(dt)
    rng = check_rng(rng)
    n = state.positions.shape[0]
    pref = preferred_velocities(state.positions, state.goals, params.pref_speed)
    idx, mask = find_neighbors(state.positions, params.neighbor_dist, params.max_neighbors)
    candidates = np.concatenate(
        [_sample_disc(rng, (n, params.n_samples), params.max_speed), pref[:, None, :]], axis=1)
    new_v = select_velocity(
        state.positions, state.velocities, state.radii, pref, state.positions[idx],
        state.velocities[idx], state.radii[idx], candidates,
        safety_factor=params.safety_factor, time_step=dt, max_speed=params.max_speed,
        neighbor_mask=mask, reciprocal=reciprocal)
    if params.max_accel is not None:
        change = new_v - state.velocities
        size = np.hypot(change[:, 0], change[:, 1])
        limit = params.max_accel * dt
        scale = np.where(size > limit, limit / np.maximum(size, 1e-300), 1.0)
        new_v = state.velocities + change * scale[:, None]
    return State(state.positions + dt * new_v, new_v, state.goals, state.radii)


def vo_step(state, params, dt, rng=None):
    """One step with plain velocity obstacles (apex at :math:`\\mathbf{v}_B`).

    Same sampled selection as :func:`rvo_step` but each agent assumes the others
    keep their velocity, so two agents both swerve fully and then both swerve
    back: the oscillation that RVO removes.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        Time step in s (> 0).
    rng : None, int or numpy.random.Generator
        Source of the candidate samples; pass one Generator through a run for
        reproducibility.

    Returns
    -------
    State

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = circle_scenario(8, radius=6.0, n_samples=50)
    >>> vo_step(state, params, CIRCLE_TIME_STEP, rng=0).positions.shape
    (8, 2)
    """
    return _sampled_step(state, params, dt, rng, reciprocal=False)


def rvo_step(state, params, dt, rng=None):
    """One step of reciprocal velocity obstacles (van den Berg et al. 2008).

    Every agent samples ``params.n_samples`` candidate velocities uniformly in
    the disc of radius ``max_speed`` plus its preferred velocity, and moves with
    the least-penalty candidate of :func:`select_velocity`:

    .. math::

        \\mathbf{v}^{new}_A = \\arg\\min_{\\mathbf{v}'} \\frac{w}{tc_A(\\mathbf{v}')} +
        \\|\\mathbf{v}^{pref}_A - \\mathbf{v}'\\|, \\qquad
        \\mathbf{p}_A \\leftarrow \\mathbf{p}_A + \\Delta t\\, \\mathbf{v}^{new}_A

    Vectorised over agents x candidates x neighbours. Parameters and Returns as
    in :func:`vo_step`.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        Time step in s (> 0).
    rng : None, int or numpy.random.Generator
        Source of the candidate samples.

    Returns
    -------
    State

    Raises
    ------
    ValueError
        For a non-positive ``dt``.

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = circle_scenario(8, radius=6.0, n_samples=50)
    >>> new = rvo_step(state, params, CIRCLE_TIME_STEP, rng=0)
    >>> bool(np.all(np.hypot(*new.velocities.T) <= params.max_speed + 1e-12))
    True
    """
    return _sampled_step(state, params, dt, rng, reciprocal=True)


# ------------------------------------------------------------------------------ ORCA
def orca_half_planes(positions, velocities, radii, neighbor_indices, neighbor_mask,
                     time_horizon, time_step):
    """ORCA half-planes of permitted velocities, exactly as RVO2 computes them.

    For agent A and neighbour B let :math:`\\mathbf{b} = \\mathbf{p}_B - \\mathbf{p}_A`,
    :math:`\\mathbf{v} = \\mathbf{v}_A - \\mathbf{v}_B`, :math:`R = r_A + r_B`. The
    truncated velocity obstacle :math:`VO^\\tau_{A|B}` is the cone of
    :math:`\\mathbf{b}` cut off by the disc of radius :math:`R/\\tau` about
    :math:`\\mathbf{b}/\\tau`. With :math:`\\mathbf{u}` the smallest change of
    relative velocity that leaves it (projection on the cut-off circle or on a
    leg) and :math:`\\mathbf{n}` its outward normal,

    .. math::

        ORCA^\\tau_{A|B} = \\{\\mathbf{v}' \\mid (\\mathbf{v}' - (\\mathbf{v}_A +
        \\tfrac12\\mathbf{u}))\\cdot\\mathbf{n} \\ge 0\\}

    When the agents already overlap, the cut-off circle of time ``time_step``
    (not :math:`\\tau`) is used, so the pair separates within one step.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, 2)
    radii : array_like, shape (n,)
    neighbor_indices : array_like of int, shape (n, k)
    neighbor_mask : array_like of bool, shape (n, k)
    time_horizon : float
        :math:`\\tau` in s (> 0).
    time_step : float
        In s (> 0).

    Returns
    -------
    points, directions : ndarray, shape (n, k, 2)
        Line ``j`` of agent ``i`` passes through ``points[i, j]`` along the unit
        vector ``directions[i, j]``; the permitted side is on its left:
        :math:`\\det(\\mathbf{d}, \\mathbf{p} - \\mathbf{v}') \\le 0`. Masked
        entries are meaningless.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    Two agents 4 m apart closing at 2 m/s with R = 2, tau = 10: each takes half.

    >>> pts, dirs = orca_half_planes([[0, 0], [4, 0]], [[1, 0], [-1, 0]], [1, 1],
    ...                              [[1], [0]], [[True], [True]], 10.0, 0.25)
    >>> bool(np.allclose(pts[0, 0] + pts[1, 0], 0))
    True
    """
    positions = check_array(positions, "positions", (None, 2))
    n = positions.shape[0]
    velocities = check_array(velocities, "velocities", (n, 2))
    radii = check_array(radii, "radii", (n,))
    idx = check_indices(neighbor_indices, "neighbor_indices", n, (n, None))
    mask = np.asarray(neighbor_mask, dtype=bool)
    if mask.shape != idx.shape:
        raise ValueError(f"Expected `neighbor_mask` to have shape {idx.shape}, got {mask.shape}")
    time_horizon = check_scalar(time_horizon, "time_horizon", low=0.0, low_inclusive=False)
    time_step = check_time_step(time_step, "time_step")
    px, py, dx, dy = _orca_lines(positions, velocities, radii, idx, mask, time_horizon,
                                 time_step)
    return np.stack([px.T, py.T], axis=-1), np.stack([dx.T, dy.T], axis=-1)


def _orca_lines(positions, velocities, radii, idx, mask, tau, time_step):
    """RVO2's ``Agent::computeNewVelocity`` ORCA lines, on the padded ``(n, k)`` layout.

    Branch-free: both projections (cut-off circle, legs) are computed for every
    entry and the right one is selected, with RVO2's tests. Padding entries
    (``mask`` False, neighbour = the agent itself) give finite junk. Returns the
    components ``point_x, point_y, dir_x, dir_y`` stacked, shape ``(4, k, n)``:
    neighbour slot before agent, so that each slot is one contiguous row for
    the batched LPs.
    """
    idx = np.ascontiguousarray(idx.T)
    mask = np.ascontiguousarray(mask.T)
    x = np.ascontiguousarray(positions[:, 0])
    y = np.ascontiguousarray(positions[:, 1])
    vxa = np.ascontiguousarray(velocities[:, 0])
    vya = np.ascontiguousarray(velocities[:, 1])
    px = x[idx] - x
    py = y[idx] - y
    vx = vxa - vxa[idx]
    vy = vya - vya[idx]
    dist_sq = px * px + py * py
    combined = radii + radii[idx]
    combined_sq = combined * combined
    free = dist_sq > combined_sq

    # Colliding pairs use the cut-off circle of one time step; free pairs that of tau.
    # (Selections are arithmetic blends with 0/1 masks: faster than np.where.)
    free_f = free.astype(float)
    inv_t = 1.0 / time_step + free_f * (1.0 / tau - 1.0 / time_step)
    wx = vx - inv_t * px
    wy = vy - inv_t * py
    w_len_sq = wx * wx + wy * wy
    dot1 = wx * px + wy * py
    on_circle = ~free | ((dot1 < 0.0) & (dot1 * dot1 > combined_sq * w_len_sq))
    w_len = np.sqrt(w_len_sq)
    nonzero = w_len > 1e-12
    inv_len = 1.0 / (w_len + ~nonzero)
    ux = wx * inv_len
    uy = wy * inv_len
    degenerate = mask & ~nonzero
    if degenerate.any():
        # Coincident agents at equal velocity: push apart along a fixed axis,
        # opposite for the two agents of the pair (lower index goes -x).
        lower = idx > np.arange(idx.shape[1])
        ux = np.where(degenerate, np.where(lower, -1.0, 1.0), ux)
        uy = np.where(degenerate, 0.0, uy)
    # Projection on the cut-off circle: u = (R / t - |w|) w / |w|.
    shift = combined * inv_t - w_len * nonzero

    # Projection on the legs (used where free and not on the circle).
    leg = np.sqrt(np.maximum(dist_sq - combined_sq, 0.0))
    inv_dsq = 1.0 / (dist_sq + (dist_sq <= 0.0))
    sign = 2.0 * (px * wy - py * wx > 0.0) - 1.0   # left leg: +1, right leg: -1
    sign_r = sign * combined
    dx_l = (px * leg - py * sign_r) * (sign * inv_dsq)
    dy_l = (px * sign_r + py * leg) * (sign * inv_dsq)
    dot2 = vx * dx_l + vy * dy_l

    circle = on_circle.astype(float)
    # u (on the legs) = dot2 d - v_rel; (on the circle) = shift unit(w); point = v + u / 2
    ux_l = dot2 * dx_l - vx
    uy_l = dot2 * dy_l - vy
    point_x = vxa + 0.5 * (ux_l + circle * (shift * ux - ux_l))
    point_y = vya + 0.5 * (uy_l + circle * (shift * uy - uy_l))
    dir_x = dx_l + circle * (uy - dx_l)
    dir_y = dy_l + circle * (-ux - dy_l)
    return np.stack([point_x, point_y, dir_x, dir_y])


def _lp1(lines, mask, k, radius, ox, oy, direction_opt):
    """RVO2's linearProgram1 for line ``k`` of a batch of ``m`` agents.

    ``lines`` stacks the components ``(point_x, point_y, dir_x, dir_y)`` of
    the lines ``0..k`` (at least), shape ``(4, >= k + 1, m)`` (line before
    agent); ``mask`` is ``(>= k + 1, m)``, ``radius, ox, oy`` are ``(m,)``.
    Returns ``(ok, x, y)``; ``ok`` is False where the lines ``< k`` and the
    disc leave nothing of line ``k``.
    """
    pkx, pky, dkx, dky = lines[:, k]
    # Line k cut by the disc |v| <= radius: the interval [t_left, t_right].
    dot = pkx * dkx + pky * dky
    disc = dot * dot + radius * radius - (pkx * pkx + pky * pky)
    ok = disc >= 0.0
    root = np.sqrt(np.maximum(disc, 0.0))
    t_left = -dot - root
    t_right = root - dot
    if k > 0:
        # ... and by the half-planes of the lines j < k.
        pjx, pjy, djx, djy = lines[:, :k]
        denominator = dkx * djy - dky * djx
        numerator = djx * (pky - pjy) - djy * (pkx - pjx)
        parallel = np.abs(denominator) <= _EPSILON
        mj = mask[:k]
        if np.logical_or.reduce(parallel, axis=None):
            # Lines k and j (almost) parallel: line k is outside half-plane j, or no bound.
            ok &= ~np.logical_or.reduce(mj & parallel & (numerator < 0.0), axis=0)
            t = numerator / (denominator + parallel)
            bounded = mj & ~parallel
        else:  # the common case, with the same values
            t = numerator / denominator
            bounded = mj
        right = bounded & (denominator >= 0.0)  # half-plane j bounds line k on the right
        t_right = np.minimum(t_right, np.minimum.reduce(t, axis=0, where=right, initial=np.inf))
        t_left = np.maximum(t_left, np.maximum.reduce(t, axis=0, where=bounded ^ right,
                                                      initial=-np.inf))
        ok &= t_left <= t_right
    if direction_opt:
        # Optimise direction: take the end of the interval furthest along (ox, oy).
        t = np.where(ox * dkx + oy * dky > 0.0, t_right, t_left)
    else:
        # Optimise closest point: project (ox, oy) on line k, clamp to the interval.
        t = np.minimum(np.maximum(dkx * (ox - pkx) + dky * (oy - pky), t_left), t_right)
    return ok, pkx + t * dkx, pky + t * dky


def _take(lines, mask, agents, stop=None):
    """The first ``stop`` lines (all by default) of the columns ``agents``: ``(lines, mask)``."""
    return lines[:, :stop].take(agents, axis=2), mask[:stop].take(agents, axis=1)


def _lp2(lines, mask, radius, ox, oy, direction_opt):
    """RVO2's linearProgram2, batched over ``m`` agents: returns ``(x, y, fail)``.

    ``lines`` is ``(4, k_lines, m)`` (see :func:`_lp1`), ``mask``
    ``(k_lines, m)``. ``fail[i]`` is the index of the first line that made
    agent i's program infeasible (its result is then the one before that line,
    as in RVO2), or ``k_lines`` when it succeeded. Lines are processed in
    order; at line ``k`` only the agents whose current result violates it are
    solved.
    """
    px, py, dx, dy = lines
    k_lines, m = mask.shape
    if direction_opt:
        rx, ry = ox * radius, oy * radius
    else:
        speed_sq = ox * ox + oy * oy
        too_fast = speed_sq > radius * radius
        scale = np.where(too_fast, radius / np.sqrt(np.where(too_fast, speed_sq, 1.0)), 1.0)
        rx, ry = ox * scale, oy * scale
    fail = np.full(m, k_lines, dtype=np.int64)
    active = np.ones(m, dtype=bool)
    for k in range(k_lines):
        violated = mask[k] & active & (dx[k] * (py[k] - ry) - dy[k] * (px[k] - rx) > 0.0)
        rows = violated.nonzero()[0]
        if rows.size == 0:
            continue
        ok, x, y = _lp1(*_take(lines, mask, rows, k + 1), k, radius[rows], ox[rows], oy[rows],
                        direction_opt)
        if np.logical_and.reduce(ok):
            rx[rows] = x
            ry[rows] = y
        else:
            good = rows[ok]
            rx[good] = x[ok]
            ry[good] = y[ok]
            bad = rows[~ok]
            fail[bad] = k
            active[bad] = False
    return rx, ry, fail


def _lp3_reference(lines, mask, begin, radius, rx, ry):
    """RVO2's linearProgram3, batched: least-violation velocity when infeasible.

    For each line ``i >= begin`` (in order) violated by more than the current
    largest violation, the largest violation is minimised on the lines
    ``< i`` projected onto line ``i`` (a 2-D program along its normal).
    ``lines`` is ``(4, k_lines, m)``. This is the readable form, line by line
    as RVO2's loop (the projected program itself is :func:`_projected_lp`, shared);
    :func:`_lp3` computes the same result, bit for bit, faster.
    """
    px, py, dx, dy = lines
    k_lines, m = mask.shape
    rx, ry = rx.copy(), ry.copy()
    distance = np.zeros(m)
    for i in range(k_lines):
        need = (mask[i] & (i >= begin)
                & (dx[i] * (py[i] - ry) - dy[i] * (px[i] - rx) > distance))
        rows = np.flatnonzero(need)
        if rows.size == 0:
            continue
        dix, diy, pix, piy = dx[i, rows], dy[i, rows], px[i, rows], py[i, rows]
        if i > 0:
            x, y, keep = _projected_lp(lines, mask, radius, np.full(rows.size, i), rows)
            # A failure is floating-point noise (the result is feasible by
            # construction): keep the current result then, as RVO2 does.
            rx[rows] = np.where(keep, rx[rows], x)
            ry[rows] = np.where(keep, ry[rows], y)
        else:
            rx[rows] = -diy * radius[rows]
            ry[rows] = dix * radius[rows]
        distance[rows] = dix * (piy - ry[rows]) - diy * (pix - rx[rows])
    return rx, ry


def _projected_lp(lines, mask, radius, line, agents):
    """The projected program of linearProgram3 for pairs (agent, line), batched.

    For pair ``p``, agent ``agents[p]`` and its line ``i = line[p]``: the
    lines ``j < i`` seen on line ``i`` (through the intersection of lines
    ``i`` and ``j``, or the midpoint of their points where they are parallel,
    along the unit vector of :math:`\\mathbf{d}_j - \\mathbf{d}_i`; lines
    parallel to line ``i`` and pointing the same way are dropped) are solved
    by ``linearProgram2`` in the direction of line ``i``'s normal. Lines
    ``j >= i`` of a pair are masked out, so pairs of different lines share one
    call; each pair's arithmetic is exactly :func:`_lp3_reference`'s. Returns
    ``(x, y, failed)`` of shape ``(P,)``; ``failed`` marks a program that had
    no solution (floating-point noise: RVO2 keeps the current result then).
    """
    stop = int(line.max(initial=0))
    (pjx, pjy, djx, djy), mj = _take(lines, mask, agents, stop)
    pix, piy, dix, diy = lines[:, line, agents]
    determinant = dix * djy - diy * djx
    parallel = np.abs(determinant) <= _EPSILON
    same = parallel & (dix * djx + diy * djy > 0.0)
    along = (djx * (piy - pjy) - djy * (pix - pjx)) / (determinant + parallel)
    qx = np.where(parallel, 0.5 * (pix + pjx), pix + along * dix)
    qy = np.where(parallel, 0.5 * (piy + pjy), piy + along * diy)
    ex = djx - dix
    ey = djy - diy
    norm = np.hypot(ex, ey)
    norm = 1.0 / (norm + (norm <= 0.0))
    ex *= norm
    ey *= norm
    usable = mj & (np.arange(stop)[:, None] < line) & ~same
    projected = np.empty((4,) + qx.shape)
    projected[0], projected[1], projected[2], projected[3] = qx, qy, ex, ey
    x, y, fail = _lp2(projected, usable, radius[agents], -diy, dix, True)
    return x, y, fail < line


def _lp3(lines, mask, begin, radius, rx, ry):
    """RVO2's linearProgram3, batched: equals :func:`_lp3_reference` bit for bit, faster.

    The same scan over the lines in order as RVO2's. What makes it faster: the
    projected program of a line (:func:`_projected_lp`) depends on the lines
    only, not on the current result, so the programs can be solved ahead, in
    a few large batches instead of one small batch per line:

    1. every agent's line ``begin``, where ``linearProgram2`` failed (the
       current result violates it: the scan's first update);
    2. the later lines that the result after step 1 violates by more than
       line ``begin`` (a prediction, right for about 98 % of the later updates
       in RVO2's Circle);
    3. the scan itself, which solves on demand only what 1 and 2 missed.
    """
    px, py, dx, dy = lines
    k_lines, m = mask.shape
    agents = np.arange(m)
    solution_x = np.zeros((k_lines, m))
    solution_y = np.zeros((k_lines, m))
    failed = np.zeros((k_lines, m), dtype=bool)
    known = np.zeros((k_lines, m), dtype=bool)

    def solve(line, who):
        solution_x[line, who], solution_y[line, who], failed[line, who] = _projected_lp(
            lines, mask, radius, line, who)
        known[line, who] = True

    solve(begin, agents)
    first_x = np.where(failed[begin, agents], rx, solution_x[begin, agents])
    first_y = np.where(failed[begin, agents], ry, solution_y[begin, agents])
    first_violation = (dx[begin, agents] * (py[begin, agents] - first_y)
                       - dy[begin, agents] * (px[begin, agents] - first_x))
    line, who = np.nonzero(mask & (np.arange(k_lines)[:, None] > begin)
                           & (dx * (py - first_y) - dy * (px - first_x) > first_violation))
    if line.size:
        solve(line, who)

    rx, ry = rx.copy(), ry.copy()
    distance = np.zeros(m)
    for i in range(k_lines):
        need = (mask[i] & (i >= begin)
                & (dx[i] * (py[i] - ry) - dy[i] * (px[i] - rx) > distance))
        rows = need.nonzero()[0]
        if rows.size == 0:
            continue
        missing = rows[~known[i, rows]]
        if missing.size:
            solve(np.full(missing.size, i), missing)
        keep = failed[i, rows]
        rx[rows] = np.where(keep, rx[rows], solution_x[i, rows])
        ry[rows] = np.where(keep, ry[rows], solution_y[i, rows])
        distance[rows] = dx[i, rows] * (py[i, rows] - ry[rows]) - dy[i, rows] * (px[i, rows] - rx[rows])
    return rx, ry


def solve_orca_lp(points, directions, mask, pref_velocities, max_speed):
    """Velocity closest to the preferred one in every half-plane and the speed disc.

    .. math::

        \\mathbf{v}^{new} = \\arg\\min_{\\mathbf{v} \\in ORCA^\\tau_A \\cap D(0, v_{max})}
        \\|\\mathbf{v} - \\mathbf{v}^{pref}\\|

    solved as RVO2 does, batched over agents: an incremental 2-D linear program
    (``linearProgram2``, each violated line solved as a 1-D program on that line,
    ``linearProgram1``); where the half-planes have no common point inside the
    disc, ``linearProgram3`` returns the velocity that minimises the largest
    violation distance instead.

    Parameters
    ----------
    points, directions : array_like, shape (n, k, 2)
        Lines from :func:`orca_half_planes` (permitted side on the left).
    mask : array_like of bool, shape (n, k)
        Which lines are real.
    pref_velocities : array_like, shape (n, 2)
    max_speed : float or array_like, shape (n,)

    Returns
    -------
    velocities : ndarray, shape (n, 2)
    infeasible : ndarray of bool, shape (n,)
        Where ``linearProgram3`` was needed.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    One half-plane ``y >= 1`` (line through (0, 1) pointing -x), preferred (1, 0):

    >>> v, bad = solve_orca_lp([[[0.0, 1.0]]], [[[-1.0, 0.0]]], [[True]], [[1.0, 0.0]], 2.0)
    >>> v, bad
    (array([[1., 1.]]), array([False]))
    """
    points = check_array(points, "points", (None, None, 2))
    n, k = points.shape[:2]
    directions = check_array(directions, "directions", (n, k, 2))
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != (n, k):
        raise ValueError(f"Expected `mask` to have shape ({n}, {k}), got {mask.shape}")
    pref = check_array(pref_velocities, "pref_velocities", (n, 2))
    max_speed = np.broadcast_to(check_array(max_speed, "max_speed"), (n,))
    if np.any(max_speed <= 0):
        raise ValueError("Expected `max_speed` > 0, got a non-positive value")
    lines = np.ascontiguousarray(np.concatenate([points, directions], axis=-1).transpose(2, 1, 0))
    return _solve_lp(lines, np.ascontiguousarray(mask.T), pref,
                     np.ascontiguousarray(max_speed, dtype=float))


def _solve_lp(lines, mask, pref, max_speed):
    """linearProgram2 then linearProgram3, run only on the agents that need them.

    Agents whose (speed-clipped) preferred velocity already satisfies all
    their lines keep it without entering the incremental program. ``lines``
    stacks ``(point_x, point_y, dir_x, dir_y)``, shape ``(4, k, n)`` (line
    before agent), ``mask`` is ``(k, n)``, ``pref`` ``(n, 2)``, ``max_speed`` ``(n,)``.
    """
    px, py, dx, dy = lines
    ox = np.ascontiguousarray(pref[:, 0])
    oy = np.ascontiguousarray(pref[:, 1])
    speed_sq = ox * ox + oy * oy
    too_fast = speed_sq > max_speed * max_speed
    scale = np.where(too_fast, max_speed / np.sqrt(np.where(too_fast, speed_sq, 1.0)), 1.0)
    rx, ry = ox * scale, oy * scale
    violated = mask & (dx * (py - ry) - dy * (px - rx) > 0.0)
    rows = np.flatnonzero(violated.any(axis=0))
    infeasible = np.zeros(len(pref), dtype=bool)
    if rows.size:
        sub_lines, sub_mask = _take(lines, mask, rows)
        speed = max_speed[rows]
        x, y, fail = _lp2(sub_lines, sub_mask, speed, ox[rows], oy[rows], False)
        bad = np.flatnonzero(fail < mask.shape[0])
        if bad.size:
            x[bad], y[bad] = _lp3(*_take(sub_lines, sub_mask, bad), fail[bad], speed[bad],
                                  x[bad], y[bad])
        rx[rows] = x
        ry[rows] = y
        infeasible[rows[bad]] = True
    return np.stack([rx, ry], axis=-1), infeasible


def orca_step(state, params, dt, rng=None):
    """One ORCA step (van den Berg, Guy, Lin & Manocha 2011), as RVO2's ``doStep``.

    Preferred velocities point to the goals (:func:`preferred_velocities`),
    moved by RVO2's Circle perturbation when ``params.pref_perturbation > 0``;
    each
    agent's new velocity solves :func:`solve_orca_lp` over the half-planes of
    its neighbours (:func:`orca_half_planes`), then

    .. math::

        \\mathbf{p} \\leftarrow \\mathbf{p} + \\Delta t\\, \\mathbf{v}^{new}

    for all agents at once (new velocities first, then positions, as RVO2).
    Agents that overlap are pushed apart (the collision case of the half-plane).
    ORCA, and RVO2 itself, can still leave agents overlapping where the
    half-planes have no common point (the dense centre of the circle, solved by
    ``linearProgram3``); see the chapter notebook for the measured depth.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        Time step in s (> 0); RVO2's Circle uses :data:`CIRCLE_TIME_STEP` = 0.25 s.
    rng : None, int or numpy.random.Generator
        Source of the preferred-velocity perturbation (unused when
        ``params.pref_perturbation == 0``).

    Returns
    -------
    State

    Raises
    ------
    ValueError
        For a non-positive or non-finite ``dt``.

    See Also
    --------
    course/08_rvo.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = circle_scenario(20, radius=16.0)
    >>> for _ in range(5):
    ...     state = orca_step(state, params, CIRCLE_TIME_STEP)
    >>> min_clearance(state.positions, state.radii) > 0
    True
    """
    dt = check_time_step(dt)
    # state and params validated themselves when they were built
    pref = _preferred_velocities(state.positions, state.goals, params.pref_speed)
    if params.pref_perturbation > 0.0:
        rng = check_rng(rng)
        angle = rng.random(len(pref)) * (2.0 * np.pi)
        length = rng.random(len(pref)) * params.pref_perturbation
        pref[:, 0] += length * np.cos(angle)
        pref[:, 1] += length * np.sin(angle)
    idx, mask = _find_neighbors(state.positions, params.neighbor_dist, params.max_neighbors)
    # Real neighbours fill a prefix of each row: drop the slots nobody uses.
    used = int(mask.sum(axis=1).max(initial=0))
    idx, mask = idx[:, :used], mask[:, :used]
    lines = _orca_lines(state.positions, state.velocities, state.radii, idx, mask,
                        params.time_horizon, dt)
    new_v, _ = _solve_lp(lines, np.ascontiguousarray(mask.T), pref,
                         np.full(len(pref), params.max_speed))
    return _advance(state, new_v, dt)


def _advance(state, velocities, dt):
    """The :class:`State` after a step: positions ``p + dt v`` and velocities ``v``.

    Goals and radii are those of ``state``, validated when it was built, so
    only the two new arrays are checked (finite, with :class:`State`'s message).
    """
    positions = state.positions + dt * velocities
    for name, value in (("positions", positions), ("velocities", velocities)):
        finite = np.isfinite(value)
        if not finite.all():
            raise ValueError(f"Expected `{name}` to be finite, got {int(finite.size - finite.sum())} "
                             f"non-finite value(s)")
    new = object.__new__(State)  # the fields as State.__init__ would set them, without re-checking
    for name, value in (("positions", positions), ("velocities", velocities),
                        ("goals", state.goals), ("radii", state.radii)):
        object.__setattr__(new, name, value)
    return new


def simulate(step, state, params, dt, n_steps, *, record_every=1, until_goals=False,
             progress=False, **step_kwargs):
    """Run a VO/RVO/ORCA ``step`` for up to ``n_steps`` steps (the library's simulate contract).

    :func:`animlib.simulation.simulate` that also records the smallest
    clearance (:func:`min_clearance`) after every step and can stop when every
    agent is at its goal.

    Parameters
    ----------
    step : callable
        :func:`orca_step`, :func:`rvo_step` or :func:`vo_step`.
    state : State
    params : Params
    dt : float
        Time step in s (> 0); RVO2's Circle uses :data:`CIRCLE_TIME_STEP`.
    n_steps : int
        Largest number of steps (>= 0).
    record_every : int
        Keep every ``record_every``-th state (>= 1); the first is always kept.
    until_goals : bool
        Stop as soon as every agent has reached its goal (:func:`goals_reached`).
    progress : bool
        Show a transient tqdm bar.
    **step_kwargs
        Passed to ``step`` (e.g. ``rng`` for the sampled methods; an int seed
        is turned into one Generator for the whole run).

    Returns
    -------
    animlib.simulation.Trajectory
        ``final`` the last state, ``stack("positions")`` the recorded
        positions ``(f, n, 2)`` and ``observed`` the smallest clearance in m
        after every step, shape ``(n_steps + 1,)`` (index 0: the start).

    Raises
    ------
    ValueError
        For a bad ``dt``, ``n_steps`` or ``record_every``.

    See Also
    --------
    animlib.simulation.simulate : the contract shared by every chapter.
    course/08_rvo.ipynb : VO, RVO and ORCA on RVO2's Circle.

    Examples
    --------
    Two agents swapping places:

    >>> state = make_state([[0.0, 0.0], [10.0, 0.5]], [[10.0, 0.0], [0.0, 0.5]], radii=1.0)
    >>> run = simulate(orca_step, state, Params(), CIRCLE_TIME_STEP, 200, until_goals=True)
    >>> bool(goals_reached(run.final).all()), bool(run.observed.min() > -1e-6)
    (True, True)
    """
    return _simulate(step, state, params, dt, n_steps, record_every=record_every,
                     observe=lambda s: min_clearance(s.positions, s.radii),
                     until=(lambda s: bool(goals_reached(s).all())) if until_goals else None,
                     progress=progress, **step_kwargs)
