"""The social force model of pedestrian dynamics (Helbing & Molnár 1995; Helbing, Farkas & Vicsek 2000).

Each pedestrian ``i`` (行人) of mass :math:`m_i` and radius :math:`r_i` obeys
Newton's law (牛顿动力学) with forces standing for its motives and contacts
(社会力):

.. math::

    m_i \\frac{d\\mathbf{v}_i}{dt} = m_i \\frac{v_i^0 \\mathbf{e}_i^0 - \\mathbf{v}_i}{\\tau_i}
        + \\sum_{j \\ne i} \\mathbf{f}_{ij} + \\sum_W \\mathbf{f}_{iW},

with :math:`d_{ij} = |\\mathbf{x}_i - \\mathbf{x}_j|`, :math:`r_{ij} = r_i + r_j`,
:math:`\\mathbf{n}_{ij} = (\\mathbf{x}_i - \\mathbf{x}_j)/d_{ij}`, the tangent
:math:`\\mathbf{t}_{ij}` and :math:`g(x) = \\max(x, 0)` (contact only):

.. math::

    \\mathbf{f}_{ij} = \\left[A e^{(r_{ij} - d_{ij})/B} + k\\, g(r_{ij} - d_{ij})\\right]\\mathbf{n}_{ij}
        + \\kappa\\, g(r_{ij} - d_{ij})\\, \\Delta v_{ji}^t\\, \\mathbf{t}_{ij},
    \\qquad \\Delta v_{ji}^t = (\\mathbf{v}_j - \\mathbf{v}_i)\\cdot\\mathbf{t}_{ij},

the psychological repulsion (社会排斥力), the body force (身体挤压力) and the
sliding friction (滑动摩擦力); walls act likewise with :math:`d_{iW}` the
distance to the wall. In any dimension the friction is written
:math:`\\kappa\\, g\\, [\\Delta\\mathbf{v}_{ji} - (\\Delta\\mathbf{v}_{ji}\\cdot\\mathbf{n}_{ij})\\mathbf{n}_{ij}]`,
which in 2D equals the formula above. Panic herding (羊群效应) mixes one's own
direction with the neighbours' mean desired direction,

.. math:: \\mathbf{e}_i^0 = \\operatorname{Norm}\\left[(1 - p_i)\\mathbf{e}_i + p_i \\langle \\mathbf{e}_j^0 \\rangle_i\\right].

Parameters default to the 2000 paper's: A = 2000 N, B = 0.08 m,
k = 1.2·10⁵ kg/s², κ = 2.4·10⁵ kg/(m·s), m = 80 kg, τ = 0.5 s, radii
0.25–0.35 m. Agent pairs come from :meth:`scipy.spatial.cKDTree.query_pairs`
within a cut-off beyond which the exponential term is below
``force_tolerance`` newtons; each pair's force is added to ``i`` and
subtracted from ``j`` (Newton's third law holds exactly) with
:func:`numpy.bincount`.

See Also
--------
course/07_social_force.ipynb : evacuation, faster-is-slower, clogging and herding.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import cKDTree

from animlib._arrays import scatter_sum, unit_vectors
from animlib._progress import progress_iter, progress_range
from animlib._validation import (check_array, check_points, check_indices, check_rng, check_scalar,
                                 check_time_step)

__all__ = [
    "HELBING_2000",
    "State",
    "Params",
    "Evacuation",
    "make_state",
    "repulsion_potential",
    "social_repulsion",
    "body_force",
    "sliding_friction",
    "pair_forces",
    "agent_forces",
    "wall_distances",
    "wall_forces",
    "driving_force",
    "exit_directions",
    "herding_directions",
    "desired_directions",
    "interaction_cutoff",
    "step",
    "evacuate",
    "room_with_door",
    "smoky_room",
    "sweep_desired_speed",
    "sweep_panic",
]

#: The parameters of Helbing, Farkas & Vicsek (2000), the defaults of :class:`Params` (SI units).
HELBING_2000 = dict(A=2000.0, B=0.08, k=1.2e5, kappa=2.4e5, mass=80.0, tau=0.5)


# ----------------------------------------------------------------------------- data

def _check_radii(radii, n):
    radii = check_array(radii, "radii", (n,))
    if radii.size and radii.min() <= 0.0:
        raise ValueError(f"Expected `radii` > 0, got minimum {radii.min()}")
    return radii


def _check_segments(value, name, d):
    array = check_array(value, name, (None, 2, d))
    return array


@dataclasses.dataclass(frozen=True)
class State:
    """Pedestrians.

    Attributes
    ----------
    positions, velocities : ndarray, shape (n, d)
        m and m/s, d = 2 or 3 (the scenarios are 2D).
    radii : ndarray, shape (n,)
        m (> 0).
    desired_directions : ndarray, shape (n, d)
        The last step's :math:`\\mathbf{e}_i^0` (unit vectors, or zero); the
        herding average reads them.
    active : ndarray of bool, shape (n,)
        False once a pedestrian has left through an exit; inactive pedestrians
        are frozen and exert no force.
    time : float
        s.

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.
    """

    positions: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray
    desired_directions: np.ndarray
    active: np.ndarray
    time: float = 0.0

    def __post_init__(self):
        positions = check_points(self.positions, "positions")
        n, d = positions.shape
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "velocities", check_array(self.velocities, "velocities", (n, d)))
        object.__setattr__(self, "radii", _check_radii(self.radii, n))
        object.__setattr__(self, "desired_directions",
                           check_array(self.desired_directions, "desired_directions", (n, d)))
        active = np.asarray(self.active)
        if active.shape != (n,) or active.dtype != bool:
            raise ValueError(f"Expected `active` to be a bool array of shape ({n},), "
                             f"got {active.dtype} {active.shape}")
        object.__setattr__(self, "active", active)
        object.__setattr__(self, "time", check_scalar(self.time, "time"))


@dataclasses.dataclass(frozen=True)
class Params:
    """Parameters of the social force model (defaults: Helbing, Farkas & Vicsek 2000).

    Attributes
    ----------
    desired_speed : float
        :math:`v^0`, m/s (> 0).
    tau : float
        Relaxation time τ, s (> 0).
    mass : float
        m, kg (> 0).
    A : float
        Repulsion strength, N (>= 0).
    B : float
        Repulsion range, m (> 0).
    k : float
        Body-force constant, kg/s² (>= 0).
    kappa : float
        Sliding-friction constant, kg/(m·s) (>= 0).
    walls : ndarray, shape (w, 2, d)
        Wall segments (start, end); a zero-length segment is a point.
    wall_thickness : ndarray, shape (w,)
        Half-thickness of each wall in m (>= 0); a column is a zero-length
        segment with its radius here.
    exits : ndarray, shape (e, 2, d)
        Target segments just beyond the doors; a pedestrian heads for the
        nearest point of the nearest exit it knows and leaves (becomes
        inactive) when it touches one.
    panic : float
        Herding parameter p in [0, 1].
    herding_radius : float
        Radius of the neighbourhood of the herding average, m (> 0).
    visibility : float or None
        In smoke, a pedestrian knows an exit only within this distance (m);
        None: every exit is known.
    heading_noise : float
        Without a known exit a pedestrian keeps its walking direction, turned
        by this much noise (1/sqrt(s), >= 0) per unit time.
    max_speed : float or None
        Speed limit :math:`v^{\\max}` in m/s, None for none.
    force_tolerance : float
        The pairwise exponential term is cut off where it falls below this
        force (N, > 0); see :func:`interaction_cutoff`.

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.
    """

    desired_speed: float = 1.0
    tau: float = 0.5
    mass: float = 80.0
    A: float = 2000.0
    B: float = 0.08
    k: float = 1.2e5
    kappa: float = 2.4e5
    walls: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 2, 2)))
    wall_thickness: np.ndarray | None = None
    exits: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 2, 2)))
    panic: float = 0.0
    herding_radius: float = 2.0
    visibility: float | None = None
    heading_noise: float = 0.0
    max_speed: float | None = None
    force_tolerance: float = 1.0

    def __post_init__(self):
        check_scalar(self.desired_speed, "desired_speed", low=0.0, low_inclusive=False)
        check_scalar(self.tau, "tau", low=0.0, low_inclusive=False)
        check_scalar(self.mass, "mass", low=0.0, low_inclusive=False)
        check_scalar(self.A, "A", low=0.0)
        check_scalar(self.B, "B", low=0.0, low_inclusive=False)
        check_scalar(self.k, "k", low=0.0)
        check_scalar(self.kappa, "kappa", low=0.0)
        walls = check_array(self.walls, "walls", (None, 2, None))
        d = walls.shape[2]
        if d not in (2, 3):
            raise ValueError(f"Expected `walls` to have shape (w, 2, 2) or (w, 2, 3), got {walls.shape}")
        object.__setattr__(self, "walls", walls)
        thickness = (np.zeros(len(walls)) if self.wall_thickness is None
                     else check_array(self.wall_thickness, "wall_thickness", (len(walls),)))
        if thickness.size and thickness.min() < 0:
            raise ValueError(f"Expected `wall_thickness` >= 0, got minimum {thickness.min()}")
        object.__setattr__(self, "wall_thickness", thickness)
        exits = check_array(self.exits, "exits")
        if exits.size == 0:
            exits = np.zeros((0, 2, d))
        object.__setattr__(self, "exits", _check_segments(exits, "exits", d))
        check_scalar(self.panic, "panic", low=0.0, high=1.0)
        check_scalar(self.herding_radius, "herding_radius", low=0.0, low_inclusive=False)
        if self.visibility is not None:
            check_scalar(self.visibility, "visibility", low=0.0, low_inclusive=False)
        check_scalar(self.heading_noise, "heading_noise", low=0.0)
        if self.max_speed is not None:
            check_scalar(self.max_speed, "max_speed", low=0.0, low_inclusive=False)
        check_scalar(self.force_tolerance, "force_tolerance", low=0.0, low_inclusive=False)


def make_state(positions, radii, velocities=None, desired_directions=None):
    """A :class:`State` with everyone active at time 0 (velocities and directions default to zero).

    Parameters
    ----------
    positions : array_like, shape (n, 2)
        Agent centres in m.
    radii : array_like, shape (n,)
        Agent radii in m (> 0).
    velocities, desired_directions : array_like, shape (n, 2), optional
        In m/s and unit vectors; zero by default.

    Returns
    -------
    State

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> make_state([[0.0, 0.0], [1.0, 0.0]], [0.3, 0.3]).active.tolist()
    [True, True]
    """
    positions = check_points(positions, "positions")
    zeros = np.zeros_like(positions)
    return State(
        positions,
        zeros if velocities is None else velocities,
        radii,
        zeros if desired_directions is None else desired_directions,
        np.ones(len(positions), dtype=bool),
    )


# ----------------------------------------------------------------------------- pair terms

def _pair_geometry(positions, radii, pairs):
    positions = check_points(positions, "positions")
    n = len(positions)
    radii = _check_radii(radii, n)
    pairs = check_indices(pairs, "pairs", n, (None, 2))
    i, j = pairs[:, 0], pairs[:, 1]
    offset = positions[i] - positions[j]
    distance = np.linalg.norm(offset, axis=1)
    if np.any(distance == 0.0):
        raise ValueError("Expected the agents of each pair in `pairs` at distinct positions, "
                         f"got {int(np.sum(distance == 0.0))} coincident pair(s)")
    normal = offset / distance[:, None]
    return i, j, normal, distance, radii[i] + radii[j]


def repulsion_potential(positions, radii, pairs, A=2000.0, B=0.08):
    """The potential of the psychological repulsion, :math:`V_{ij} = A B\\, e^{(r_{ij} - d_{ij})/B}`.

    Its negative gradient with respect to :math:`\\mathbf{x}_i` is
    :func:`social_repulsion`.

    Parameters
    ----------
    positions : array_like, shape (n, d)
    radii : array_like, shape (n,)
    pairs : array_like of int, shape (m, 2)
    A : float
        N.
    B : float
        m (> 0).

    Returns
    -------
    ndarray, shape (m,)
        J.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> repulsion_potential([[0.0, 0.0], [0.6, 0.0]], [0.3, 0.3], [[0, 1]]).tolist()  # touching: A B
    [160.0]
    """
    B = check_scalar(B, "B", low=0.0, low_inclusive=False)
    A = check_scalar(A, "A", low=0.0)
    _, _, _, distance, radius_sum = _pair_geometry(positions, radii, pairs)
    return A * B * np.exp((radius_sum - distance) / B)


def social_repulsion(positions, radii, pairs, A=2000.0, B=0.08):
    """Psychological repulsion on ``i`` from ``j``: :math:`A e^{(r_{ij} - d_{ij})/B}\\, \\mathbf{n}_{ij}`.

    Parameters
    ----------
    positions : array_like, shape (n, d)
        m.
    radii : array_like, shape (n,)
        m (> 0).
    pairs : array_like of int, shape (m, 2)
        Rows ``(i, j)`` at distinct positions.
    A : float
        N (>= 0).
    B : float
        m (> 0).

    Returns
    -------
    ndarray, shape (m, d)
        The force on ``pairs[:, 0]`` in N (the force on ``j`` is its negative).

    Raises
    ------
    ValueError
        Bad shapes, non-positive radii or B, or coincident agents (no direction).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> social_repulsion([[0.0, 0.0], [0.6, 0.0]], [0.3, 0.3], [[0, 1]]).tolist()
    [[-2000.0, -0.0]]
    """
    A = check_scalar(A, "A", low=0.0)
    B = check_scalar(B, "B", low=0.0, low_inclusive=False)
    _, _, normal, distance, radius_sum = _pair_geometry(positions, radii, pairs)
    return (A * np.exp((radius_sum - distance) / B))[:, None] * normal


def body_force(positions, radii, pairs, k=1.2e5):
    """Body force (counteracting compression) on ``i``: :math:`k\\, g(r_{ij} - d_{ij})\\, \\mathbf{n}_{ij}`.

    Parameters
    ----------
    positions : array_like, shape (n, d)
    radii : array_like, shape (n,)
    pairs : array_like of int, shape (m, 2)
    k : float
        kg/s² (>= 0).

    Returns
    -------
    ndarray, shape (m, d)
        N; zero for pairs not in contact.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> body_force([[0.0, 0.0], [0.5, 0.0]], [0.3, 0.3], [[0, 1]]).round(6).tolist()  # overlap 0.1 m
    [[-12000.0, 0.0]]
    """
    k = check_scalar(k, "k", low=0.0)
    _, _, normal, distance, radius_sum = _pair_geometry(positions, radii, pairs)
    return (k * np.maximum(radius_sum - distance, 0.0))[:, None] * normal


def sliding_friction(positions, velocities, radii, pairs, kappa=2.4e5):
    """Sliding friction on ``i``: :math:`\\kappa\\, g(r_{ij} - d_{ij})\\, \\Delta v^t_{ji}\\, \\mathbf{t}_{ij}`.

    The tangential part of the relative velocity :math:`\\mathbf{v}_j - \\mathbf{v}_i`
    (in 2D :math:`\\Delta v^t_{ji}\\mathbf{t}_{ij}`, :math:`\\mathbf{t}_{ij} = (-n_2, n_1)`),
    so the force is perpendicular to :math:`\\mathbf{n}_{ij}` and drags ``i``
    along with ``j``.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    radii : array_like, shape (n,)
    pairs : array_like of int, shape (m, 2)
    kappa : float
        kg/(m·s) (>= 0).

    Returns
    -------
    ndarray, shape (m, d)
        N; zero for pairs not in contact.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> sliding_friction([[0.0, 0.0], [0.5, 0.0]], [[0.0, 0.0], [0.0, 1.0]], [0.3, 0.3],
    ...                  [[0, 1]]).round(6).tolist()
    [[0.0, 24000.0]]
    """
    kappa = check_scalar(kappa, "kappa", low=0.0)
    i, j, normal, distance, radius_sum = _pair_geometry(positions, radii, pairs)
    velocities = check_array(velocities, "velocities", np.shape(positions))
    relative = velocities[j] - velocities[i]
    tangential = relative - np.einsum("md,md->m", relative, normal)[:, None] * normal
    return (kappa * np.maximum(radius_sum - distance, 0.0))[:, None] * tangential


def _pair_force_kernel(offset, distance, radius_sum, relative_velocity, params):
    normal = offset / distance[:, None]
    overlap = np.maximum(radius_sum - distance, 0.0)
    magnitude = params.A * np.exp((radius_sum - distance) / params.B) + params.k * overlap
    force = magnitude[:, None] * normal
    touching = overlap > 0.0
    if params.kappa > 0.0 and np.any(touching):
        n_t, dv = normal[touching], relative_velocity[touching]
        tangential = dv - np.einsum("md,md->m", dv, n_t)[:, None] * n_t
        force[touching] += (params.kappa * overlap[touching])[:, None] * tangential
    return force


def pair_forces(positions, velocities, radii, pairs, params):
    """The full pairwise force :math:`\\mathbf{f}_{ij}` (repulsion + body force + friction) on ``i``.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    radii : array_like, shape (n,)
    pairs : array_like of int, shape (m, 2)
    params : Params

    Returns
    -------
    ndarray, shape (m, d)
        N.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> f = pair_forces([[0.0, 0.0], [0.6, 0.0]], np.zeros((2, 2)), [0.3, 0.3], [[0, 1]], Params())
    >>> f.tolist()
    [[-2000.0, -0.0]]
    """
    i, j, normal, distance, radius_sum = _pair_geometry(positions, radii, pairs)
    velocities = check_array(velocities, "velocities", np.shape(positions))
    return _pair_force_kernel(normal * distance[:, None], distance, radius_sum,
                              velocities[j] - velocities[i], params)


def interaction_cutoff(max_radius, A=2000.0, B=0.08, force_tolerance=1.0):
    """Centre distance beyond which the pairwise exponential force is below ``force_tolerance``.

    .. math:: d_{\\mathrm{cut}} = 2 r_{\\max} + B \\ln(A / f_{\\mathrm{tol}})

    (at least :math:`2 r_{\\max}`, so every contact is found).

    Parameters
    ----------
    max_radius : float
        Largest agent radius :math:`r_{\\max}` in m (> 0).
    A, B : float
        Helbing's strength (N) and range (m) of the repulsion.
    force_tolerance : float
        Force (N) below which a pair is ignored (> 0).

    Returns
    -------
    float
        :math:`d_{\\mathrm{cut}}` in m.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> round(interaction_cutoff(0.35), 3)
    1.308
    """
    max_radius = check_scalar(max_radius, "max_radius", low=0.0, low_inclusive=False)
    A = check_scalar(A, "A", low=0.0)
    B = check_scalar(B, "B", low=0.0)
    force_tolerance = check_scalar(force_tolerance, "force_tolerance", low=0.0, low_inclusive=False)
    reach = B * float(np.log(A / force_tolerance)) if A > force_tolerance else 0.0
    return 2.0 * max_radius + reach


def agent_forces(positions, velocities, radii, params):
    """Sum of the pairwise forces on every agent, :math:`\\sum_{j \\ne i} \\mathbf{f}_{ij}`.

    Pairs within :func:`interaction_cutoff` come from a
    :class:`scipy.spatial.cKDTree`; each unordered pair is evaluated once and
    added to ``i`` and subtracted from ``j``, so the forces sum to zero.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    radii : array_like, shape (n,)
    params : Params

    Returns
    -------
    ndarray, shape (n, d)
        N.

    Raises
    ------
    ValueError
        Bad shapes, non-finite values, non-positive radii, or two agents at
        exactly the same position.

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> f = agent_forces([[0.0, 0.0], [0.6, 0.0], [9.0, 9.0]], np.zeros((3, 2)), [0.3] * 3, Params())
    >>> f.round(6).tolist()
    [[-2000.0, 0.0], [2000.0, 0.0], [0.0, 0.0]]
    """
    positions = check_points(positions, "positions")
    n, d = positions.shape
    velocities = check_array(velocities, "velocities", (n, d))
    radii = _check_radii(radii, n)
    if n < 2:
        return np.zeros((n, d))
    return _agent_forces(positions, velocities, radii, params)


def _agent_forces(positions, velocities, radii, params):
    n = len(positions)
    cutoff = interaction_cutoff(radii.max(), params.A, params.B, params.force_tolerance)
    tree = cKDTree(positions, balanced_tree=False, compact_nodes=False)
    pairs = tree.query_pairs(cutoff, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    offset = positions[i] - positions[j]
    distance = np.sqrt(np.einsum("md,md->m", offset, offset))
    if np.any(distance == 0.0):
        raise ValueError("Expected distinct agent `positions`, got "
                         f"{int(np.sum(distance == 0.0))} coincident pair(s)")
    force = _pair_force_kernel(offset, distance, radii[i] + radii[j],
                               velocities[j] - velocities[i], params)
    return scatter_sum(np.concatenate([i, j]), np.concatenate([force, -force]), n)


# ----------------------------------------------------------------------------- walls

def _closest_on_segments(points, segments):
    """Nearest points of every segment to every point: (n, w, d) feet and offsets, (n, w) distances.

    Written per component on (n, w) arrays (d is 2 or 3), which is much faster
    than einsum over (n, w, d).
    """
    d = points.shape[1]
    start, edge = segments[:, 0], segments[:, 1] - segments[:, 0]
    length_squared = np.sum(edge * edge, axis=1)
    inverse = np.divide(1.0, length_squared, out=np.zeros_like(length_squared),
                        where=length_squared > 0)
    rel = [points[:, c, None] - start[None, :, c] for c in range(d)]
    t = sum(rel[c] * edge[None, :, c] for c in range(d)) * inverse[None]
    np.clip(t, 0.0, 1.0, out=t)
    away = np.stack([rel[c] - t * edge[None, :, c] for c in range(d)], axis=-1)
    distance = np.sqrt(sum(away[..., c] ** 2 for c in range(d)))
    return points[:, None, :] - away, away, distance


def wall_distances(positions, walls, wall_thickness=None):
    """Distance :math:`d_{iW}` from each agent's centre to each wall's surface.

    Parameters
    ----------
    positions : array_like, shape (n, d)
    walls : array_like, shape (w, 2, d)
    wall_thickness : array_like, shape (w,), optional
        Half-thickness (a column's radius), default 0.

    Returns
    -------
    ndarray, shape (n, w)
        m (negative inside a thick wall).

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> wall_distances([[1.0, 2.0]], [[[0.0, 0.0], [5.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]]],
    ...                [0.0, 1.0]).round(6).tolist()
    [[2.0, 1.236068]]
    """
    positions = check_points(positions, "positions")
    walls = _check_segments(walls, "walls", positions.shape[1])
    thickness = (np.zeros(len(walls)) if wall_thickness is None
                 else check_array(wall_thickness, "wall_thickness", (len(walls),)))
    _, _, distance = _closest_on_segments(positions, walls)
    return distance - thickness[None]


def wall_forces(positions, velocities, radii, params):
    """Forces of the walls on the agents, summed over walls.

    .. math::

        \\mathbf{f}_{iW} = \\left[A e^{(r_i - d_{iW})/B} + k\\, g(r_i - d_{iW})\\right]\\mathbf{n}_{iW}
            - \\kappa\\, g(r_i - d_{iW})\\, (\\mathbf{v}_i\\cdot\\mathbf{t}_{iW})\\, \\mathbf{t}_{iW}

    with :math:`\\mathbf{n}_{iW}` from the wall to the agent and the friction
    opposing the tangential velocity. Vectorised over agents × walls (the
    walls are few); in large crowds only the agents within the cut-off of a
    wall's bounding box are evaluated, where the exponential term is above
    ``params.force_tolerance``.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    radii : array_like, shape (n,)
    params : Params
        Uses ``walls``, ``wall_thickness``, ``A``, ``B``, ``k``, ``kappa``.

    Returns
    -------
    ndarray, shape (n, d)
        N.

    Raises
    ------
    ValueError
        When an agent's centre lies on a wall (no normal).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> p = Params(walls=[[[-5.0, 0.0], [5.0, 0.0]]])
    >>> wall_forces([[0.0, 0.3]], [[0.0, 0.0]], [0.3], p).tolist()  # touching: A upwards
    [[0.0, 2000.0]]
    """
    positions = check_points(positions, "positions")
    n, d = positions.shape
    velocities = check_array(velocities, "velocities", (n, d))
    radii = _check_radii(radii, n)
    if params.walls.shape[2] != d:
        raise ValueError(f"Expected `walls` in {d}D like `positions`, got shape {params.walls.shape}")
    return _wall_forces(positions, velocities, radii, params)


def _wall_forces_all(positions, velocities, radii, params):
    """All agents against all walls at once: (n, w) arrays; best for small crowds."""
    _, away, centre_distance = _closest_on_segments(positions, params.walls)
    if np.any(centre_distance == 0.0):
        raise ValueError("Expected no agent centre on a wall in `positions`, got "
                         f"{int(np.sum(centre_distance == 0.0))} agent-wall contact(s) at distance 0")
    normal = away / centre_distance[..., None]
    gap = radii[:, None] - (centre_distance - params.wall_thickness[None])
    overlap = np.maximum(gap, 0.0)
    magnitude = params.A * np.exp(np.minimum(gap, 50.0 * params.B) / params.B) + params.k * overlap
    force = np.sum(magnitude[..., None] * normal, axis=1)
    if params.kappa > 0.0 and np.any(overlap > 0.0):
        along = np.sum(velocities[:, None, :] * normal, axis=2)
        tangential = velocities[:, None, :] - along[..., None] * normal
        force -= np.sum((params.kappa * overlap)[..., None] * tangential, axis=1)
    return force


def _wall_forces(positions, velocities, radii, params):
    n, d = positions.shape
    force = np.zeros((n, d))
    if len(params.walls) == 0 or n == 0:
        return force
    if n * len(params.walls) <= 20_000:
        return _wall_forces_all(positions, velocities, radii, params)
    # beyond this surface distance the exponential is below force_tolerance: skip those agents
    reach = radii.max() + (params.B * float(np.log(params.A / params.force_tolerance))
                           if params.A > params.force_tolerance else 0.0)
    for (start, end), thickness in zip(params.walls, params.wall_thickness):  # the few walls
        low = np.minimum(start, end) - thickness - reach
        high = np.maximum(start, end) + thickness + reach
        near = np.flatnonzero(np.all((positions >= low) & (positions <= high), axis=1))
        if len(near) == 0:
            continue
        _, away, centre_distance = _closest_on_segments(positions[near], np.array([[start, end]]))
        away, centre_distance = away[:, 0], centre_distance[:, 0]
        if np.any(centre_distance == 0.0):
            raise ValueError("Expected no agent centre on a wall in `positions`, got "
                             f"{int(np.sum(centre_distance == 0.0))} agent-wall contact(s) "
                             "at distance 0")
        normal = away / centre_distance[:, None]
        gap = radii[near] - (centre_distance - thickness)
        overlap = np.maximum(gap, 0.0)
        magnitude = (params.A * np.exp(np.minimum(gap, 50.0 * params.B) / params.B)
                     + params.k * overlap)
        wall_force = magnitude[:, None] * normal
        touching = overlap > 0.0
        if params.kappa > 0.0 and np.any(touching):
            v, n_t = velocities[near[touching]], normal[touching]
            tangential = v - np.sum(v * n_t, axis=1)[:, None] * n_t
            wall_force[touching] -= (params.kappa * overlap[touching])[:, None] * tangential
        force[near] += wall_force
    return force


# ----------------------------------------------------------------------------- directions

def driving_force(velocities, desired_directions, desired_speed, mass=80.0, tau=0.5):
    """The driving force :math:`m (v^0 \\mathbf{e}^0 - \\mathbf{v}) / \\tau`.

    Parameters
    ----------
    velocities, desired_directions : array_like, shape (n, d)
    desired_speed : float or array_like, shape (n,)
        :math:`v^0`, m/s (> 0).
    mass : float
        kg (> 0).
    tau : float
        s (> 0).

    Returns
    -------
    ndarray, shape (n, d)
        N.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> driving_force([[0.0, 0.0]], [[1.0, 0.0]], 1.5).tolist()
    [[240.0, 0.0]]
    """
    velocities = check_points(velocities, "velocities")
    directions = check_array(desired_directions, "desired_directions", velocities.shape)
    speed = check_array(desired_speed, "desired_speed", None)
    if speed.ndim > 1 or (speed.ndim == 1 and speed.shape != (len(velocities),)):
        raise ValueError(f"Expected `desired_speed` to be a scalar or shape ({len(velocities)},), "
                         f"got {speed.shape}")
    if np.any(speed <= 0):
        raise ValueError(f"Expected `desired_speed` > 0, got minimum {speed.min()}")
    mass = check_scalar(mass, "mass", low=0.0, low_inclusive=False)
    tau = check_scalar(tau, "tau", low=0.0, low_inclusive=False)
    return mass * (np.reshape(speed, (-1, 1)) * directions - velocities) / tau


def exit_directions(positions, exits):
    """Unit directions to the nearest point of the nearest exit, and the distance to it.

    Parameters
    ----------
    positions : array_like, shape (n, d)
    exits : array_like, shape (e, 2, d), e >= 1

    Returns
    -------
    directions : ndarray, shape (n, d)
    distances : ndarray, shape (n,)

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> e, dist = exit_directions([[0.0, 0.0]], [[[3.0, -1.0], [3.0, 1.0]]])
    >>> e.tolist(), dist.tolist()
    ([[1.0, 0.0]], [3.0])
    """
    positions = check_points(positions, "positions")
    exits = _check_segments(exits, "exits", positions.shape[1])
    if len(exits) == 0:
        raise ValueError("Expected at least one exit in `exits`, got none")
    foot, _, distance = _closest_on_segments(positions, exits)
    nearest = np.argmin(distance, axis=1)
    rows = np.arange(len(positions))
    direction, _ = unit_vectors(foot[rows, nearest] - positions)
    return direction, distance[rows, nearest]


def herding_directions(positions, individual, previous, panic, radius, active=None):
    """Panic herding: :math:`\\mathbf{e}_i^0 = \\operatorname{Norm}[(1 - p)\\mathbf{e}_i + p \\langle \\mathbf{e}_j^0 \\rangle_i]`.

    :math:`\\langle \\mathbf{e}_j^0 \\rangle_i` is the mean of the neighbours'
    (previous) desired directions within ``radius``, ``i`` excluded; an agent
    without neighbours keeps its own direction, and so does one whose mix is
    the zero vector.

    Parameters
    ----------
    positions : array_like, shape (n, d)
    individual : array_like, shape (n, d)
        Own directions :math:`\\mathbf{e}_i`.
    previous : array_like, shape (n, d)
        The neighbours' desired directions :math:`\\mathbf{e}_j^0` (last step).
    panic : float
        p in [0, 1].
    radius : float
        m (> 0).
    active : array_like of bool, shape (n,), optional
        Only active agents are neighbours.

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
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> x = [[0.0, 0.0], [1.0, 0.0]]
    >>> herding_directions(x, [[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]], 0.5, 2.0).round(4).tolist()
    [[0.7071, 0.7071], [0.7071, 0.7071]]
    """
    positions = check_points(positions, "positions")
    n, d = positions.shape
    individual = check_array(individual, "individual", (n, d))
    previous = check_array(previous, "previous", (n, d))
    panic = check_scalar(panic, "panic", low=0.0, high=1.0)
    radius = check_scalar(radius, "radius", low=0.0, low_inclusive=False)
    active = np.ones(n, dtype=bool) if active is None else np.asarray(active, dtype=bool)
    return _herding(positions, individual, previous, panic, radius, active)


def _herding(positions, individual, previous, panic, radius, active):
    n = len(positions)
    if panic == 0.0:
        return individual.copy()
    index = np.flatnonzero(active)
    pairs = cKDTree(positions[index]).query_pairs(radius, output_type="ndarray")
    i = index[np.concatenate([pairs[:, 0], pairs[:, 1]])]
    j = index[np.concatenate([pairs[:, 1], pairs[:, 0]])]
    count = np.bincount(i, minlength=n).astype(float)
    mean = scatter_sum(i, previous[j], n)
    has = count > 0
    mean[has] /= count[has, None]
    mixed, length = unit_vectors((1.0 - panic) * individual + panic * mean)
    keep_own = ~has | (length == 0.0)
    mixed[keep_own] = individual[keep_own]
    return mixed


def desired_directions(state, params, dt, rng=None):
    """Desired directions :math:`\\mathbf{e}_i^0` of the active agents for the next step.

    An agent that knows an exit (all agents when ``params.visibility`` is
    None, else those within that distance of one) heads for the nearest point
    of the nearest exit; one that does not keeps its current walking direction
    (its last desired direction when at rest), turned by
    ``params.heading_noise``·sqrt(dt) of Gaussian noise. Then panic herding
    (:func:`herding_directions`) mixes in the neighbours' directions.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        s (> 0).
    rng : None, int or numpy.random.Generator

    Returns
    -------
    ndarray, shape (n, d)
        Zero rows for inactive agents.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.
    """
    dt = check_time_step(dt)
    rng = check_rng(rng)
    n, d = state.positions.shape
    active = state.active
    own, speed = unit_vectors(state.velocities)
    own = np.where((speed > 1e-6)[:, None], own, state.desired_directions)
    if params.heading_noise > 0.0:
        own = own + params.heading_noise * np.sqrt(dt) * rng.normal(size=(n, d))
        own, length = unit_vectors(own)
        if np.any(length == 0.0):
            own[length == 0.0], _ = unit_vectors(rng.normal(size=(int(np.sum(length == 0.0)), d)))
    if len(params.exits):
        to_exit, distance = exit_directions(state.positions, params.exits)
        knows = np.ones(n, dtype=bool) if params.visibility is None else distance <= params.visibility
        own = np.where(knows[:, None], to_exit, own)
    directions = _herding(state.positions, own, state.desired_directions, params.panic,
                          params.herding_radius, active)
    directions[~active] = 0.0
    return directions


# ----------------------------------------------------------------------------- dynamics

def step(state, params, dt, rng=None):
    """One semi-implicit Euler step of the social force model.

    .. math::

        \\mathbf{v} \\leftarrow \\operatorname{truncate}\\left(\\mathbf{v} + \\frac{\\Delta t}{m}
            \\Big[m\\frac{v^0\\mathbf{e}^0 - \\mathbf{v}}{\\tau} + \\sum_j \\mathbf{f}_{ij}
            + \\sum_W \\mathbf{f}_{iW}\\Big],\\ v^{\\max}\\right),\\qquad
        \\mathbf{x} \\leftarrow \\mathbf{x} + \\mathbf{v}\\,\\Delta t

    Agents that touch an exit segment afterwards become inactive. Agents that
    start overlapping are pushed apart by the body force :math:`k\\,g` (and the
    repulsion); two agents at exactly the same position, or an agent centre on
    a wall, have no normal and raise ``ValueError``. The body force makes the
    system stiff: :math:`\\Delta t \\lesssim 0.2\\sqrt{m/k}`
    (about 5 ms with the 2000 paper's constants) keeps it stable under strong
    pushing.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        s (> 0).
    rng : None, int or numpy.random.Generator
        For the heading noise.

    Returns
    -------
    State
        A new state.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = room_with_door(20, rng=0)
    >>> state2 = step(state, params, 0.01, rng=0)
    >>> bool(np.all(np.linalg.norm(state2.velocities, axis=1) > 0))
    True
    """
    if not isinstance(state, State):
        raise TypeError(f"Expected `state` to be a social_force.State, got {type(state).__name__}")
    if not isinstance(params, Params):
        raise TypeError(f"Expected `params` to be a social_force.Params, got {type(params).__name__}")
    dt = check_time_step(dt)
    if params.walls.shape[2] != state.positions.shape[1]:
        raise ValueError(f"Expected `walls` in {state.positions.shape[1]}D like the state, got "
                         f"shape {params.walls.shape}")
    directions = desired_directions(state, params, dt, rng)
    index = np.flatnonzero(state.active)
    x, v, r = state.positions[index], state.velocities[index], state.radii[index]
    force = params.mass * (params.desired_speed * directions[index] - v) / params.tau
    if len(index) > 1:
        force += _agent_forces(x, v, r, params)
    force += _wall_forces(x, v, r, params)
    v_new = v + force * (dt / params.mass)
    if params.max_speed is not None:
        speed = np.linalg.norm(v_new, axis=1, keepdims=True)
        v_new *= np.divide(params.max_speed, speed, out=np.ones_like(speed),
                           where=speed > params.max_speed)
    x_new = x + v_new * dt
    positions = state.positions.copy()
    velocities = state.velocities.copy()
    positions[index], velocities[index] = x_new, v_new
    active = state.active.copy()
    if len(params.exits) and len(index):
        low = params.exits.min(axis=(0, 1)) - r.max()
        high = params.exits.max(axis=(0, 1)) + r.max()
        near = np.flatnonzero(np.all((x_new >= low) & (x_new <= high), axis=1))
        _, _, distance = _closest_on_segments(x_new[near], params.exits)
        left = index[near[distance.min(axis=1) <= r[near]]]
        active[left] = False
        velocities[left] = 0.0
    return State(positions, velocities, state.radii, directions, active, state.time + dt)


@dataclasses.dataclass(frozen=True)
class Evacuation:
    """Result of :func:`evacuate`.

    Attributes
    ----------
    escape_times : ndarray, shape (n,)
        When each agent left (s); NaN for those still inside at the end.
    evacuation_time : float
        When the last agent left, NaN if some never did.
    final : State
    frames : list of ndarray
        Positions of the active agents every ``record_every`` steps (empty if not asked).
    frame_active : list of ndarray
        The matching active masks.

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.
    """

    escape_times: np.ndarray
    evacuation_time: float
    final: State
    frames: list
    frame_active: list

    @property
    def escaped_fraction(self):
        """Fraction of agents that left."""
        return float(np.mean(np.isfinite(self.escape_times)))


def evacuate(state, params, dt=0.005, t_max=120.0, *, rng=None, record_every=None, progress=False):
    """Run :func:`step` until everyone has left or ``t_max`` is reached.

    The loop over time steps is sequential; each step is vectorised.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        s (> 0).
    t_max : float
        s (> 0).
    rng : None, int or numpy.random.Generator
    record_every : int, optional
        Keep the positions every this many steps.
    progress : bool
        Show a tqdm progress bar (simulated seconds).

    Returns
    -------
    Evacuation

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = room_with_door(10, room_size=4.0, door_width=1.2, rng=1)
    >>> result = evacuate(state, params, dt=0.01, t_max=30.0, rng=1)
    >>> result.escaped_fraction
    1.0
    """
    dt = check_time_step(dt)
    t_max = check_scalar(t_max, "t_max", low=0.0, low_inclusive=False)
    if record_every is not None:
        record_every = check_scalar(record_every, "record_every", low=1, integer=True)
    rng = check_rng(rng)
    n_steps = int(np.ceil(t_max / dt))
    escape = np.where(state.active, np.nan, state.time)
    frames, frame_active = [], []
    for count in progress_range(n_steps, progress, desc="evacuation"):  # time stepping is sequential
        if record_every is not None and count % record_every == 0:
            frames.append(state.positions.copy())
            frame_active.append(state.active.copy())
        previous = state.active
        state = step(state, params, dt, rng)
        escape[previous & ~state.active] = state.time
        if not state.active.any():
            break
    if record_every is not None:
        frames.append(state.positions.copy())
        frame_active.append(state.active.copy())
    done = np.all(np.isfinite(escape))
    return Evacuation(escape, float(np.nanmax(escape)) if done else float("nan"), state,
                      frames, frame_active)


# ----------------------------------------------------------------------------- scenarios

def _place_agents(n, low, high, radii, rng, obstacles_fn=None):
    """Random non-overlapping placement: a random subset of a hexagonal lattice, jittered (2D)."""
    r_max = radii.max()
    spacing = 2.0 * r_max + 0.02
    xs = np.arange(low[0] + r_max + 0.01, high[0] - r_max - 0.01 + 1e-9, spacing)
    ys = np.arange(low[1] + r_max + 0.01, high[1] - r_max - 0.01 + 1e-9, spacing * np.sqrt(3) / 2)
    grid_x, grid_y = np.meshgrid(xs, ys, indexing="xy")
    grid_x = grid_x + 0.5 * spacing * (np.arange(len(ys)) % 2)[:, None]
    sites = np.column_stack([grid_x.ravel(), grid_y.ravel()])
    sites = sites[sites[:, 0] <= high[0] - r_max - 0.01]
    if obstacles_fn is not None:
        sites = sites[obstacles_fn(sites, np.full(len(sites), r_max))]
    if len(sites) < n:
        raise ValueError(f"Expected room for `n_agents`={n} without overlaps, the room holds "
                         f"{len(sites)}; use a larger room or fewer agents")
    chosen = sites[rng.choice(len(sites), size=n, replace=False)]
    return chosen + rng.uniform(-0.01, 0.01, size=chosen.shape)


def _room_walls(room_size, doors):
    """Walls of the square [0, L]^2 with door gaps: doors = list of (side, centre, width)."""
    L = room_size
    corners = {"bottom": ((0.0, 0.0), (L, 0.0)), "right": ((L, 0.0), (L, L)),
               "top": ((L, L), (0.0, L)), "left": ((0.0, L), (0.0, 0.0))}
    walls, exits = [], []
    for side, (start, end) in corners.items():
        start, end = np.array(start), np.array(end)
        direction = (end - start) / L
        outward = np.array([direction[1], -direction[0]])
        cuts = sorted((c, w) for s, c, w in doors if s == side)
        position = 0.0
        for centre, width in cuts:
            walls.append([start + position * direction, start + (centre - width / 2) * direction])
            position = centre + width / 2
            mid = start + centre * direction + 0.5 * outward
            exits.append([mid - 0.5 * width * direction, mid + 0.5 * width * direction])
        walls.append([start + position * direction, end])
    return np.array(walls), np.array(exits)


def room_with_door(n_agents=50, *, room_size=10.0, door_width=1.0, desired_speed=1.0,
                   column=False, column_radius=0.4, column_offset=(1.0, 0.3),
                   radius_range=(0.25, 0.35), rng=None, **overrides):
    """A square room with one door in the right wall (Helbing, Farkas & Vicsek 2000, Fig. 1).

    The room is :math:`[0, L]^2`; the door of width ``door_width`` is centred
    on the wall ``x = L``; the exit target is 0.5 m outside. With
    ``column=True`` a column of radius ``column_radius`` stands in front of the
    door, ``column_offset = (distance in front, shift sideways)`` from the door's
    centre (the 2000 paper's asymmetric column that eases clogging).

    Parameters
    ----------
    n_agents : int
    room_size : float
        L, m.
    door_width : float
        m (> 0).
    desired_speed : float
        :math:`v^0`, m/s (> 0); ``max_speed`` defaults to 1.3 :math:`v^0` (Helbing & Molnár).
    column : bool
    column_radius : float
    column_offset : (float, float)
    radius_range : (float, float)
        Radii are uniform in this range (0.25–0.35 m in the paper).
    rng : None, int or numpy.random.Generator
    **overrides
        Further :class:`Params` fields (e.g. ``panic``, ``A``).

    Returns
    -------
    state : State
    params : Params

    Raises
    ------
    ValueError
        If the agents do not fit, the door is not narrower than the wall, or a
        size is not positive.

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = room_with_door(30, door_width=1.2, rng=0)
    >>> state.positions.shape, params.walls.shape, params.exits.shape
    ((30, 2), (5, 2, 2), (1, 2, 2))
    """
    n_agents = check_scalar(n_agents, "n_agents", low=1, integer=True)
    room_size = check_scalar(room_size, "room_size", low=0.0, low_inclusive=False)
    door_width = check_scalar(door_width, "door_width", low=0.0, low_inclusive=False,
                              high=room_size, high_inclusive=False)
    desired_speed = check_scalar(desired_speed, "desired_speed", low=0.0, low_inclusive=False)
    r_low = check_scalar(radius_range[0], "radius_range[0]", low=0.0, low_inclusive=False)
    r_high = check_scalar(radius_range[1], "radius_range[1]", low=r_low)
    rng = check_rng(rng)
    walls, exits = _room_walls(room_size, [("right", room_size / 2, door_width)])
    thickness = np.zeros(len(walls))
    column_centre = None
    if column:
        column_radius = check_scalar(column_radius, "column_radius", low=0.0, low_inclusive=False)
        front, side = column_offset
        column_centre = np.array([room_size - front, room_size / 2 + side])
        walls = np.concatenate([walls, [[column_centre, column_centre]]])
        thickness = np.concatenate([thickness, [column_radius]])
    radii = rng.uniform(r_low, r_high, size=n_agents)

    def clear_of_column(points, r):
        if column_centre is None:
            return np.ones(len(points), dtype=bool)
        return np.linalg.norm(points - column_centre, axis=1) > r + column_radius + 0.05

    positions = _place_agents(n_agents, np.zeros(2), np.full(2, room_size), radii, rng,
                              clear_of_column)
    kwargs = dict(desired_speed=desired_speed, walls=walls, wall_thickness=thickness, exits=exits,
                  max_speed=1.3 * desired_speed)
    kwargs.update(overrides)
    params = Params(**kwargs)
    directions, _ = exit_directions(positions, exits)
    return make_state(positions, radii, desired_directions=directions), params


def smoky_room(n_agents=60, *, panic=0.0, room_size=15.0, door_width=1.5, desired_speed=1.0,
               visibility=2.0, heading_noise=0.5, herding_radius=2.0,
               radius_range=(0.25, 0.35), rng=None, **overrides):
    """A smoky room with two exits, for panic herding (Helbing, Farkas & Vicsek 2000, Fig. 3).

    Two doors sit on the left wall, near its two ends; the smoke hides an exit beyond
    ``visibility`` metres. A pedestrian who sees no exit walks on in its own
    direction (initially random), turned by noise and deflected along the
    walls; herding with ``panic`` p mixes in the neighbours' directions.
    Individualism (p = 0) finds the exits only by chance, pure herding
    (p = 1) follows the crowd's random consensus; a mixture evacuates fastest.

    Parameters
    ----------
    n_agents : int
    panic : float
        p in [0, 1].
    room_size, door_width, desired_speed, visibility, heading_noise, herding_radius : float
    radius_range : (float, float)
    rng : None, int or numpy.random.Generator
    **overrides
        Further :class:`Params` fields.

    Returns
    -------
    state : State
    params : Params

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = smoky_room(40, panic=0.4, rng=0)
    >>> params.exits.shape, params.panic
    ((2, 2, 2), 0.4)
    """
    n_agents = check_scalar(n_agents, "n_agents", low=1, integer=True)
    room_size = check_scalar(room_size, "room_size", low=0.0, low_inclusive=False)
    door_width = check_scalar(door_width, "door_width", low=0.0, low_inclusive=False,
                              high=room_size / 2, high_inclusive=False)
    r_low = check_scalar(radius_range[0], "radius_range[0]", low=0.0, low_inclusive=False)
    r_high = check_scalar(radius_range[1], "radius_range[1]", low=r_low)
    rng = check_rng(rng)
    margin = 0.15 * room_size
    doors = [("left", margin, door_width), ("left", room_size - margin, door_width)]
    walls, exits = _room_walls(room_size, doors)
    radii = rng.uniform(r_low, r_high, size=n_agents)
    positions = _place_agents(n_agents, np.zeros(2), np.full(2, room_size), radii, rng)
    headings = rng.normal(size=(n_agents, 2))
    headings /= np.linalg.norm(headings, axis=1, keepdims=True)
    kwargs = dict(desired_speed=desired_speed, walls=walls, exits=exits, panic=panic,
                  visibility=visibility, heading_noise=heading_noise,
                  herding_radius=herding_radius, max_speed=1.3 * desired_speed)
    kwargs.update(overrides)
    params = Params(**kwargs)
    return make_state(positions, radii, desired_directions=headings), params


def _check_seeds(seeds):
    if isinstance(seeds, (str, bytes)) or not hasattr(seeds, "__iter__"):
        raise TypeError(f"Expected `seeds` to be a sequence of integer seeds, got {type(seeds).__name__}")
    seeds = list(seeds)
    for i, seed in enumerate(seeds):
        check_rng(seed, f"seeds[{i}]")
    return seeds


def _sweep(make, values, seeds, dt, t_max, quantile, progress, desc):
    times = np.full((len(values), len(seeds)), np.nan)
    runs = [(a, b, value, seed) for a, value in enumerate(values) for b, seed in enumerate(seeds)]
    # the runs of a parameter sweep (each sequential in time)
    for a, b, value, seed in progress_iter(runs, progress, total=len(runs), desc=desc, unit="run"):
        state, params = make(value, seed)
        result = evacuate(state, params, dt=dt, t_max=t_max, rng=seed)
        escaped = np.sort(result.escape_times[np.isfinite(result.escape_times)])
        need = int(np.ceil(quantile * len(result.escape_times)))
        if len(escaped) >= need:
            times[a, b] = escaped[need - 1]
    return times


def sweep_desired_speed(speeds, seeds=(0, 1, 2), *, n_agents=150, room_size=10.0, door_width=1.0,
                        column=False, dt=0.01, t_max=150.0, quantile=1.0, progress=False,
                        **overrides):
    """Evacuation time of :func:`room_with_door` against the desired speed ("faster is slower").

    For each speed and seed, run :func:`evacuate` and record the time at which
    the fraction ``quantile`` of the agents has left (NaN if not by ``t_max``).

    Parameters
    ----------
    speeds : array_like, shape (k,)
        Desired speeds :math:`v^0` in m/s.
    seeds : sequence of int
    n_agents, room_size, door_width, column, **overrides
        Passed to :func:`room_with_door`.
    dt, t_max : float
        s.
    quantile : float
        In (0, 1].
    progress : bool
        A tqdm bar over the runs.

    Returns
    -------
    ndarray, shape (k, len(seeds))
        s.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> times = sweep_desired_speed([1.0], seeds=[0], n_agents=6, room_size=3.0, door_width=1.2,
    ...                             t_max=20.0)
    >>> times.shape, bool(np.isfinite(times).all())
    ((1, 1), True)
    """
    speeds = check_array(speeds, "speeds", (None,))
    quantile = check_scalar(quantile, "quantile", low=0.0, high=1.0, low_inclusive=False)

    def make(speed, seed):
        return room_with_door(n_agents, room_size=room_size, door_width=door_width,
                              desired_speed=float(speed), column=column, rng=seed, **overrides)

    return _sweep(make, speeds, _check_seeds(seeds), dt, t_max, quantile, progress, "v0 sweep")


def sweep_panic(panics, seeds=(0, 1, 2), *, n_agents=60, room_size=15.0, dt=0.02, t_max=120.0,
                quantile=1.0, progress=False, **overrides):
    """Evacuation time of :func:`smoky_room` against the herding parameter p.

    Parameters
    ----------
    panics : array_like, shape (k,)
        p values in [0, 1].
    seeds : sequence of int
    n_agents, room_size, **overrides
        Passed to :func:`smoky_room`.
    dt, t_max, quantile, progress
        As for :func:`sweep_desired_speed`.

    Returns
    -------
    ndarray, shape (k, len(seeds))
        s (NaN where the fraction did not leave by ``t_max``).

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/07_social_force.ipynb : the chapter notebook.

    Examples
    --------
    >>> times = sweep_panic([0.5], seeds=[0], n_agents=4, room_size=3.0, door_width=1.2,
    ...                     visibility=10.0, t_max=20.0)
    >>> times.shape, bool(np.isfinite(times).all())
    ((1, 1), True)
    """
    panics = check_array(panics, "panics", (None,))
    quantile = check_scalar(quantile, "quantile", low=0.0, high=1.0, low_inclusive=False)

    def make(panic, seed):
        return smoky_room(n_agents, panic=float(panic), room_size=room_size, rng=seed, **overrides)

    return _sweep(make, panics, _check_seeds(seeds), dt, t_max, quantile, progress, "panic sweep")
