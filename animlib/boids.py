"""Boids: Reynolds' (1987) distributed flocking model.

Each boid sees only its neighbours: the other boids within the neighbourhood
``radius`` (邻域半径) and inside its field of view (视野), a cone of half-angle
``fov`` about its velocity. Three rules, in the review sheet's order of
decreasing priority (优先级递减), request accelerations:

1. collision avoidance (碰撞避免): :func:`separation`, away from boids closer
   than ``separation_radius``;
2. velocity matching (速度匹配): :func:`alignment`, towards the neighbours'
   mean velocity;
3. flock centering (群体合群): :func:`cohesion`, towards the neighbours'
   centroid.

The requests are combined either by **prioritised acceleration allocation**
(Reynolds 1987, :func:`allocate_priority`: the weighted requests are accumulated
in priority order until their magnitudes use up the acceleration budget
``max_acceleration``; the last one is trimmed, the rest are dropped) or by a
plain **weighted sum** truncated to the budget (:func:`combine_weighted`).
Under crowding the weighted sum lets cohesion cancel separation; the
prioritised allocation keeps collision avoidance whole.

Agents are arrays: positions and velocities of shape ``(n, d)`` with ``d`` 2
or 3, SI units (m, m/s, m/s²). Neighbours are found with
:class:`scipy.spatial.cKDTree` (``query_pairs``), optionally in a periodic box.

See Also
--------
course/06_flocking.ipynb : the chapter notebook (boids and steering playground).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import cKDTree

from animlib._arrays import scatter_sum
from animlib._validation import check_array, check_indices, check_rng, check_scalar, check_time_step

__all__ = [
    "State",
    "Params",
    "neighbour_pairs",
    "separation",
    "alignment",
    "cohesion",
    "rule_accelerations",
    "allocate_priority",
    "combine_weighted",
    "accelerations",
    "step",
    "random_flock",
]

_COMBINE_MODES = ("priority", "weighted")


@dataclasses.dataclass(frozen=True)
class State:
    """The flock: positions ``(n, d)`` in m and velocities ``(n, d)`` in m/s.

    See Also
    --------
    step : one step of the flock.
    course/06_flocking.ipynb : the chapter notebook.
    """

    positions: np.ndarray
    velocities: np.ndarray

    def __post_init__(self):
        positions = check_array(self.positions, "positions", (None, None))
        if positions.shape[1] not in (2, 3):
            raise ValueError(
                f"Expected `positions` to have shape (n, 2) or (n, 3), got {positions.shape}"
            )
        velocities = check_array(self.velocities, "velocities", positions.shape)
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "velocities", velocities)


@dataclasses.dataclass(frozen=True)
class Params:
    """Parameters of the boids model.

    Attributes
    ----------
    radius : float
        Neighbourhood radius in m (> 0).
    separation_radius : float
        Collision-avoidance radius in m, ``0 < separation_radius <= radius``.
    fov : float
        Half-angle of the field of view in radians, in ``(0, pi]``; ``pi``
        sees all round. The default ``3 pi / 4`` leaves a 90° blind spot behind.
    w_separation, w_alignment, w_cohesion : float
        Weights (>= 0) that turn each rule's vector into an acceleration
        request in m/s² (see :func:`rule_accelerations`).
    max_acceleration : float
        Acceleration budget in m/s² (> 0).
    max_speed, min_speed : float
        Speed limits in m/s, ``0 <= min_speed <= max_speed``, ``max_speed > 0``.
    mode : {"priority", "weighted"}
        How the requests are combined.
    box : float or None
        Side of a periodic cube ``[0, box)^d`` in m, or None for open space.

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.
    """

    radius: float = 2.0
    separation_radius: float = 0.7
    fov: float = 0.75 * np.pi
    w_separation: float = 1.5
    w_alignment: float = 1.0
    w_cohesion: float = 0.5
    max_acceleration: float = 4.0
    max_speed: float = 2.0
    min_speed: float = 0.5
    mode: str = "priority"
    box: float | None = None

    def __post_init__(self):
        check_scalar(self.radius, "radius", low=0.0, low_inclusive=False)
        check_scalar(self.separation_radius, "separation_radius", low=0.0,
                     low_inclusive=False, high=self.radius)
        check_scalar(self.fov, "fov", low=0.0, low_inclusive=False, high=np.pi)
        for name in ("w_separation", "w_alignment", "w_cohesion"):
            check_scalar(getattr(self, name), name, low=0.0)
        check_scalar(self.max_acceleration, "max_acceleration", low=0.0, low_inclusive=False)
        check_scalar(self.max_speed, "max_speed", low=0.0, low_inclusive=False)
        check_scalar(self.min_speed, "min_speed", low=0.0, high=self.max_speed)
        if self.mode not in _COMBINE_MODES:
            raise ValueError(f"Expected `mode` to be one of {_COMBINE_MODES}, got {self.mode!r}")
        if self.box is not None:
            check_scalar(self.box, "box", low=2.0 * self.radius, low_inclusive=False)


def _check_positions(positions, name="positions"):
    positions = check_array(positions, name, (None, None))
    if positions.shape[1] not in (2, 3):
        raise ValueError(f"Expected `{name}` to have shape (n, 2) or (n, 3), got {positions.shape}")
    return positions


def _check_pairs(pairs, n):
    return check_indices(pairs, "pairs", n, (None, 2))


def _wrap(positions, box):
    """Wrap positions into [0, box) (np.mod can round up to box itself)."""
    wrapped = np.mod(positions, box)
    wrapped[wrapped >= box] = 0.0
    return wrapped


def _offsets(positions, i, j, box):
    """Displacements x_j - x_i, by the minimum image in a periodic box."""
    offset = positions[j] - positions[i]
    if box is not None:
        offset -= box * np.round(offset / box)
    return offset


def _periodic_pairs(positions, radius, box):
    """Unordered pairs within ``radius`` in a periodic box, and their offsets x_second - x_first.

    Instead of a periodic k-d tree (slower), the boids within ``radius`` of a
    face get ghost copies shifted by ``±box`` (a loop over the 3^d - 1 shifts,
    not over boids); an ordinary tree over boids and ghosts finds every pair
    once as boid-boid, or twice as boid-ghost (kept once, for the lower index).
    """
    n, d = positions.shape
    shifts = np.array(np.meshgrid(*[[-1, 0, 1]] * d, indexing="ij")).reshape(d, -1).T
    shifts = shifts[np.any(shifts != 0, axis=1)]
    low, high = positions < radius, positions >= box - radius
    ghost_index, ghost_points = [np.arange(n)], [positions]
    for shift in shifts:  # the 8 (2D) or 26 (3D) neighbouring images of the box
        near = np.ones(n, dtype=bool)
        for axis, step in enumerate(shift):
            if step == 1:
                near &= low[:, axis]
            elif step == -1:
                near &= high[:, axis]
        index = np.flatnonzero(near)
        ghost_index.append(index)
        ghost_points.append(positions[index] + box * shift)
    origin = np.concatenate(ghost_index)
    points = np.concatenate(ghost_points)
    unordered = cKDTree(points, balanced_tree=False, compact_nodes=False).query_pairs(
        radius, output_type="ndarray")
    a, b = unordered[:, 0], unordered[:, 1]  # a < b, so a ghost pair has b >= n
    keep = (a < n) & ((b < n) | (origin[a] < origin[b]))
    a, b = a[keep], b[keep]
    return origin[a], origin[b], points[b] - points[a]


def _directed_pairs(positions, velocities, radius, fov, box):
    """Directed pairs (i, j) with offsets x_j - x_i and squared distances (positions pre-wrapped)."""
    if box is not None:
        first, second, offset = _periodic_pairs(positions, radius, box)
    else:
        unordered = cKDTree(positions, balanced_tree=False, compact_nodes=False).query_pairs(
            radius, output_type="ndarray")
        first, second = unordered[:, 0], unordered[:, 1]
        offset = positions[second] - positions[first]
    squared = np.einsum("md,md->m", offset, offset)
    distinct = squared > 0.0
    if fov < np.pi:
        # j is visible to i when (x_j - x_i) . v_i >= cos(fov) |x_j - x_i| |v_i|
        speed = np.sqrt(np.einsum("nd,nd->n", velocities, velocities))
        reach = np.cos(fov) * np.sqrt(squared)
        keep_first = distinct & (np.einsum("md,md->m", offset, velocities[first])
                                 >= reach * speed[first])
        keep_second = distinct & (-np.einsum("md,md->m", offset, velocities[second])
                                  >= reach * speed[second])
    else:
        keep_first = keep_second = distinct
    i = np.concatenate([first[keep_first], second[keep_second]])
    j = np.concatenate([second[keep_first], first[keep_second]])
    return (i, j, np.concatenate([offset[keep_first], -offset[keep_second]]),
            np.concatenate([squared[keep_first], squared[keep_second]]))


def neighbour_pairs(positions, velocities, radius, fov=np.pi, *, box=None):
    """Directed neighbour pairs ``(i, j)``: boid ``i`` sees boid ``j``.

    ``j`` is a neighbour of ``i`` when :math:`0 < |x_j - x_i| <= r` and ``j``
    lies inside ``i``'s field of view,

    .. math::

        (x_j - x_i) \\cdot v_i \\ge \\cos(\\mathrm{fov})\\, |x_j - x_i|\\, |v_i|,

    a cone of half-angle ``fov`` about the velocity; a boid at rest sees all
    round. Found with :meth:`scipy.spatial.cKDTree.query_pairs`.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
        d = 2 or 3; m and m/s.
    radius : float
        Neighbourhood radius in m (> 0).
    fov : float, optional
        Half-angle of the view cone in radians, in ``(0, pi]``.
    box : float, optional
        Side of a periodic box ``[0, box)^d`` (positions are wrapped into it).

    Returns
    -------
    pairs : ndarray of int, shape (m, 2)
        Rows ``(i, j)``, sorted by ``i`` then ``j``; an unordered pair appears in
        one direction only when just one of the two sees the other.

    Raises
    ------
    ValueError
        On bad shapes, non-finite values, a non-positive radius or fov outside
        ``(0, pi]``.

    See Also
    --------
    course/06_flocking.ipynb

    Examples
    --------
    >>> x = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0]])
    >>> v = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    >>> neighbour_pairs(x, v, radius=1.5, fov=np.pi / 2).tolist()  # 0 sees 1, 2 sees 0
    [[0, 1], [2, 0]]
    """
    positions = _check_positions(positions)
    velocities = check_array(velocities, "velocities", positions.shape)
    radius = check_scalar(radius, "radius", low=0.0, low_inclusive=False)
    fov = check_scalar(fov, "fov", low=0.0, low_inclusive=False, high=np.pi)
    if box is not None:
        box = check_scalar(box, "box", low=2.0 * radius, low_inclusive=False)
        positions = _wrap(positions, box)
    i, j, _, _ = _directed_pairs(positions, velocities, radius, fov, box)
    order = np.lexsort((j, i))
    return np.stack([i[order], j[order]], axis=1)


def separation(positions, pairs, *, box=None):
    """Collision avoidance (碰撞避免): push away from each neighbour, weighted by 1/distance.

    .. math::

        a^{\\mathrm{sep}}_i = \\sum_{j \\in N_i} \\frac{x_i - x_j}{|x_i - x_j|^2}

    (unit direction away from ``j`` divided by the distance, Reynolds 1999).
    Coincident pairs (distance 0) have no direction and are skipped.

    Parameters
    ----------
    positions : array_like, shape (n, d)
        m.
    pairs : array_like of int, shape (m, 2)
        Directed neighbour pairs ``(i, j)``, e.g. from :func:`neighbour_pairs`
        restricted to the separation radius.
    box : float, optional
        Side of a periodic box (minimum-image displacements).

    Returns
    -------
    ndarray, shape (n, d)
        Zero for a boid without neighbours.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.

    Examples
    --------
    >>> separation([[0.0, 0.0], [2.0, 0.0]], [[0, 1], [1, 0]]).tolist()
    [[-0.5, 0.0], [0.5, 0.0]]
    """
    positions = _check_positions(positions)
    pairs = _check_pairs(pairs, len(positions))
    i, j = pairs[:, 0], pairs[:, 1]
    offset = _offsets(positions, i, j, box)
    squared = np.einsum("md,md->m", offset, offset)
    return _separation_kernel(i, offset, squared, len(positions))


def alignment(velocities, pairs):
    """Velocity matching (速度匹配): the neighbours' mean velocity minus one's own.

    .. math::

        a^{\\mathrm{ali}}_i = \\frac{1}{|N_i|} \\sum_{j \\in N_i} v_j - v_i

    Parameters
    ----------
    velocities : array_like, shape (n, d)
        m/s.
    pairs : array_like of int, shape (m, 2)
        Directed neighbour pairs ``(i, j)``.

    Returns
    -------
    ndarray, shape (n, d)
        Zero for a boid without neighbours.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.

    Examples
    --------
    >>> alignment([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]], [[0, 1], [0, 2]]).tolist()
    [[2.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
    """
    velocities = _check_positions(velocities, "velocities")
    n = len(velocities)
    pairs = _check_pairs(pairs, n)
    i, j = pairs[:, 0], pairs[:, 1]
    count = np.bincount(i, minlength=n).astype(float)
    mean_velocity = _mean_kernel(i, velocities[j], count, n)
    return np.where(count[:, None] > 0, mean_velocity - velocities, 0.0)


def cohesion(positions, pairs, *, box=None):
    """Flock centering (群体合群): towards the centroid of one's neighbours.

    .. math::

        a^{\\mathrm{coh}}_i = \\frac{1}{|N_i|} \\sum_{j \\in N_i} x_j - x_i

    Parameters
    ----------
    positions : array_like, shape (n, d)
        m.
    pairs : array_like of int, shape (m, 2)
        Directed neighbour pairs ``(i, j)``.
    box : float, optional
        Side of a periodic box (the centroid of minimum-image offsets).

    Returns
    -------
    ndarray, shape (n, d)
        Zero for a boid without neighbours.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.

    Examples
    --------
    >>> cohesion([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]], [[0, 1], [0, 2]])[0].tolist()
    [1.0, 1.0]
    """
    positions = _check_positions(positions)
    n = len(positions)
    pairs = _check_pairs(pairs, n)
    i, j = pairs[:, 0], pairs[:, 1]
    count = np.bincount(i, minlength=n).astype(float)
    return _mean_kernel(i, _offsets(positions, i, j, box), count, n)


def _separation_kernel(i, offset, squared, n):
    weight = np.divide(-1.0, squared, out=np.zeros_like(squared), where=squared > 0.0)
    return scatter_sum(i, offset * weight[:, None], n)


def _mean_kernel(i, values, count, n):
    total = scatter_sum(i, values, n)
    return np.divide(total, count[:, None], out=np.zeros_like(total), where=count[:, None] > 0)


def _rule_requests(state, params):
    positions, velocities = state.positions, state.velocities
    n = len(positions)
    if params.box is not None:
        positions = _wrap(positions, params.box)
    i, j, offset, squared = _directed_pairs(positions, velocities, params.radius, params.fov,
                                            params.box)
    close = squared <= params.separation_radius**2
    count = np.bincount(i, minlength=n).astype(float)
    mean_velocity = _mean_kernel(i, velocities[j], count, n)
    aligned = np.where(count[:, None] > 0, mean_velocity - velocities, 0.0)
    return np.stack([
        params.w_separation * _separation_kernel(i[close], offset[close], squared[close], n),
        params.w_alignment * aligned,
        params.w_cohesion * _mean_kernel(i, offset, count, n),
    ])


def rule_accelerations(state, params):
    """The three rules' weighted acceleration requests, in priority order.

    .. math::

        a_1 = w_{\\mathrm{sep}}\\, a^{\\mathrm{sep}},\\quad
        a_2 = w_{\\mathrm{ali}}\\, a^{\\mathrm{ali}},\\quad
        a_3 = w_{\\mathrm{coh}}\\, a^{\\mathrm{coh}}

    Separation uses the neighbours within ``params.separation_radius``;
    alignment and cohesion all neighbours (radius and field of view).

    Parameters
    ----------
    state : State
    params : Params

    Returns
    -------
    ndarray, shape (3, n, d)
        Collision avoidance, velocity matching, flock centering.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.

    Examples
    --------
    >>> s = State([[0.0, 0.0], [0.5, 0.0]], [[1.0, 0.0], [1.0, 0.0]])
    >>> rule_accelerations(s, Params(fov=np.pi)).shape
    (3, 2, 2)
    """
    if not isinstance(state, State):
        raise TypeError(f"Expected `state` to be a boids.State, got {type(state).__name__}")
    if not isinstance(params, Params):
        raise TypeError(f"Expected `params` to be a boids.Params, got {type(params).__name__}")
    return _rule_requests(state, params)


def allocate_priority(requests, max_acceleration):
    """Prioritised acceleration allocation (Reynolds 1987).

    The requests are taken in priority order and their magnitudes accumulated;
    each is added whole while the budget lasts, the one that crosses the budget
    is trimmed to what is left, and the rest are ignored:

    .. math::

        a = \\sum_k \\min\\left(1, \\frac{\\max(0, a_{\\max} - \\sum_{l<k} |a_l|)}{|a_k|}\\right) a_k

    so that :math:`\\sum` of the used magnitudes is at most :math:`a_{\\max}`.
    The loop runs over the few requests, vectorised over agents.

    Parameters
    ----------
    requests : array_like, shape (k, n, d)
        Acceleration requests in decreasing priority.
    max_acceleration : float
        The budget in m/s² (> 0).

    Returns
    -------
    ndarray, shape (n, d)

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.

    Examples
    --------
    >>> allocate_priority([[[3.0, 0.0]], [[0.0, 4.0]]], 5.0).tolist()
    [[3.0, 2.0]]
    """
    requests = check_array(requests, "requests", (None, None, None))
    budget = check_scalar(max_acceleration, "max_acceleration", low=0.0, low_inclusive=False)
    remaining = np.full(requests.shape[1], budget)
    total = np.zeros(requests.shape[1:])
    for request in requests:  # loop over the k rules, in priority order
        magnitude = np.linalg.norm(request, axis=1)
        scale = np.divide(remaining, magnitude, out=np.ones_like(magnitude), where=magnitude > remaining)
        total += request * scale[:, None]
        remaining = np.maximum(remaining - magnitude, 0.0)
    return total


def combine_weighted(requests, max_acceleration):
    """Weighted-sum combination: add the (already weighted) requests, truncate to the budget.

    .. math::

        a = \\operatorname{truncate}\\left(\\sum_k a_k,\\ a_{\\max}\\right)

    Parameters
    ----------
    requests : array_like, shape (k, n, d)
    max_acceleration : float
        m/s² (> 0).

    Returns
    -------
    ndarray, shape (n, d)

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.

    Examples
    --------
    >>> combine_weighted([[[3.0, 0.0]], [[0.0, 4.0]]], 2.5).tolist()
    [[1.5, 2.0]]
    """
    requests = check_array(requests, "requests", (None, None, None))
    budget = check_scalar(max_acceleration, "max_acceleration", low=0.0, low_inclusive=False)
    return _truncate(requests.sum(axis=0), budget)


def _truncate(vectors, limit):
    length = np.linalg.norm(vectors, axis=-1, keepdims=True)
    scale = np.divide(limit, length, out=np.ones_like(length), where=length > limit)
    return vectors * scale


def accelerations(state, params):
    """The boids' accelerations: the rules' requests combined as ``params.mode`` says.

    Parameters
    ----------
    state : State
    params : Params

    Returns
    -------
    ndarray, shape (n, d)
        m/s², each of length at most ``params.max_acceleration``.

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.

    Examples
    --------
    >>> s = State([[0.0, 0.0], [0.5, 0.0]], [[1.0, 0.0], [1.0, 0.0]])
    >>> a = accelerations(s, Params(fov=np.pi))
    >>> bool(a[0, 0] < 0 < a[1, 0])  # collision avoidance pushes them apart
    True
    """
    requests = rule_accelerations(state, params)
    if params.mode == "priority":
        return allocate_priority(requests, params.max_acceleration)
    return combine_weighted(requests, params.max_acceleration)


def step(state, params, dt):
    """Advance the flock by one semi-implicit Euler step.

    .. math::

        v \\leftarrow \\operatorname{clamp}(v + a\\, \\Delta t,\\ v_{\\min}, v_{\\max}),\\qquad
        x \\leftarrow x + v\\, \\Delta t

    where the speed (not the direction) is clamped; a boid at rest stays
    pointing nowhere until it is accelerated. In a periodic box the positions
    are wrapped into ``[0, box)``.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        Time step in s (> 0).

    Returns
    -------
    State
        A new state; the input is not modified.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.

    Examples
    --------
    >>> s = random_flock(50, dim=3, rng=0)
    >>> s2 = step(s, Params(), 0.1)
    >>> s2.positions.shape
    (50, 3)
    """
    dt = check_time_step(dt)
    acceleration = accelerations(state, params)
    velocities = state.velocities + acceleration * dt
    speed = np.linalg.norm(velocities, axis=1, keepdims=True)
    clamped = np.clip(speed, params.min_speed, params.max_speed)
    velocities = velocities * np.divide(clamped, speed, out=np.ones_like(speed), where=speed > 0)
    positions = state.positions + velocities * dt
    if params.box is not None:
        positions = _wrap(positions, params.box)
    return State(positions, velocities)


def random_flock(n, *, dim=2, extent=10.0, speed=1.0, rng=None):
    """A random flock: positions uniform in ``[0, extent)^dim``, random headings at ``speed``.

    Parameters
    ----------
    n : int
        Number of boids (>= 1).
    dim : {2, 3}
    extent : float
        Side of the cube in m (> 0).
    speed : float
        Initial speed in m/s (>= 0).
    rng : None, int or numpy.random.Generator

    Returns
    -------
    State

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.

    Examples
    --------
    >>> s = random_flock(4, dim=2, speed=1.5, rng=1)
    >>> np.allclose(np.linalg.norm(s.velocities, axis=1), 1.5)
    True
    """
    n = check_scalar(n, "n", low=1, integer=True)
    if dim not in (2, 3):
        raise ValueError(f"Expected `dim` to be 2 or 3, got {dim!r}")
    extent = check_scalar(extent, "extent", low=0.0, low_inclusive=False)
    speed = check_scalar(speed, "speed", low=0.0)
    rng = check_rng(rng)
    positions = rng.uniform(0.0, extent, size=(n, dim))
    headings = rng.normal(size=(n, dim))
    headings /= np.linalg.norm(headings, axis=1, keepdims=True)
    return State(positions, speed * headings)
