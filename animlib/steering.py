"""Steering behaviours for autonomous characters (Reynolds 1999).

Reynolds splits a character's motion into three levels, the three levels of
behaviour of a flocking system on the review sheet (群体系统的三个层次):

1. **action selection** (行为选择): choose goals and which behaviours to run
   (here: a Python callable ``behaviour(state) -> steering`` stored in
   :class:`Params`, combining the functions of this module);
2. **steering** (导航): turn a goal into a steering vector; the functions
   :func:`seek`, :func:`flee`, :func:`arrive`, :func:`pursuit`, :func:`evasion`,
   :func:`wander`, :func:`obstacle_avoidance`, :func:`path_following`,
   :func:`flow_field_following`, :func:`leader_following`, :func:`separation`;
3. **locomotion** (运动): the vehicle's body turns the steering vector into
   motion under a maximum force and a maximum speed (:func:`locomotion`).

Every behaviour is vectorised over agents: positions and velocities have shape
``(n, d)`` with ``d`` 2 or 3, SI units. Most return Reynolds' steering vector
``desired_velocity - velocity`` (m/s, used as a force by :func:`locomotion`):

.. math::

    \\mathbf{s} = \\mathbf{v}_{\\mathrm{desired}} - \\mathbf{v},\\qquad
    \\mathbf{f} = \\operatorname{truncate}(\\mathbf{s}, f_{\\max}),\\qquad
    \\mathbf{v} \\leftarrow \\operatorname{truncate}(\\mathbf{v} + \\tfrac{\\mathbf{f}}{m}\\Delta t, v_{\\max}),\\qquad
    \\mathbf{x} \\leftarrow \\mathbf{x} + \\mathbf{v}\\,\\Delta t.

See Also
--------
course/06_flocking.ipynb : the chapter notebook (behaviour picker and animations).
animlib.boids : flocking built from separation, alignment and cohesion.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np
from scipy.interpolate import RegularGridInterpolator
from scipy.spatial import cKDTree

from animlib import boids
from animlib._arrays import unit_vectors
from animlib._validation import (check_array, check_points, check_rng, check_scalar,
                                 check_time_step)

__all__ = [
    "State",
    "Vehicle",
    "Params",
    "truncate",
    "locomotion",
    "step",
    "seek",
    "flee",
    "arrive",
    "pursuit",
    "evasion",
    "wander",
    "obstacle_avoidance",
    "closest_point_on_path",
    "path_following",
    "flow_field_following",
    "grid_flow_field",
    "separation",
    "leader_following",
]


# ----------------------------------------------------------------------------- validation

def _check_like(value, name, shape):
    """A (n, d) array, or one (d,) row broadcast to all n agents."""
    array = check_array(value, name, None)
    if array.shape == shape[1:]:
        return np.broadcast_to(array, shape)
    if array.shape != shape:
        raise ValueError(
            f"Expected `{name}` to have shape {shape} or ({shape[1]},), got {array.shape}"
        )
    return array


def _positive(value, name):
    return check_scalar(value, name, low=0.0, low_inclusive=False)


def truncate(vectors, limit):
    """Scale each row down to length ``limit`` if it is longer.

    .. math:: \\operatorname{truncate}(\\mathbf{u}, l) = \\mathbf{u}\\,\\min(1, l / |\\mathbf{u}|)

    Parameters
    ----------
    vectors : array_like, shape (..., d)
    limit : float or array_like, shape (...)
        Non-negative.

    Returns
    -------
    ndarray, shape (..., d)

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
    >>> truncate([[3.0, 4.0], [0.3, 0.4]], 1.0).tolist()
    [[0.6000000000000001, 0.8], [0.3, 0.4]]
    """
    vectors = check_array(vectors, "vectors", (..., None))
    limit = check_array(limit, "limit", finite=False)
    if np.any(limit < 0) or not np.all(np.isfinite(limit)):
        raise ValueError(f"Expected `limit` to be finite and >= 0, got {limit}")
    length = np.linalg.norm(vectors, axis=-1)
    scale = np.divide(limit, length, out=np.ones_like(length), where=length > limit)
    return vectors * scale[..., None]


# ----------------------------------------------------------------------------- locomotion

@dataclasses.dataclass(frozen=True)
class State:
    """Vehicles: positions ``(n, d)`` in m, velocities ``(n, d)`` in m/s.

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.
    """

    positions: np.ndarray
    velocities: np.ndarray

    def __post_init__(self):
        positions = check_points(self.positions, "positions")
        velocities = check_array(self.velocities, "velocities", positions.shape)
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "velocities", velocities)


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """The locomotion level: a point mass with a maximum force and a maximum speed.

    Attributes
    ----------
    max_speed : float
        m/s (> 0).
    max_force : float
        Largest steering force, in the units of the steering vector (> 0).
    mass : float
        kg (> 0).

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.
    """

    max_speed: float = 2.0
    max_force: float = 4.0
    mass: float = 1.0

    def __post_init__(self):
        _positive(self.max_speed, "max_speed")
        _positive(self.max_force, "max_force")
        _positive(self.mass, "mass")


@dataclasses.dataclass(frozen=True)
class Params:
    """A steering simulation: the vehicle and the action-selection callable.

    Attributes
    ----------
    vehicle : Vehicle
        Locomotion limits.
    behaviour : callable
        ``behaviour(state) -> ndarray (n, d)``: action selection and steering,
        e.g. ``lambda s: arrive(s.positions, s.velocities, goal, 2.0, 3.0)``.

    See Also
    --------
    course/06_flocking.ipynb : the chapter notebook.
    """

    vehicle: Vehicle
    behaviour: Callable

    def __post_init__(self):
        if not isinstance(self.vehicle, Vehicle):
            raise TypeError(f"Expected `vehicle` to be a Vehicle, got {type(self.vehicle).__name__}")
        if not callable(self.behaviour):
            raise TypeError(f"Expected `behaviour` to be callable, got {type(self.behaviour).__name__}")


def locomotion(state, steering, vehicle, dt):
    """Locomotion: apply a steering vector to the vehicles for one step.

    .. math::

        \\mathbf{a} = \\operatorname{truncate}(\\mathbf{s}, f_{\\max}) / m,\\quad
        \\mathbf{v}' = \\operatorname{truncate}(\\mathbf{v} + \\mathbf{a}\\Delta t, v_{\\max}),\\quad
        \\mathbf{x}' = \\mathbf{x} + \\mathbf{v}'\\Delta t

    Parameters
    ----------
    state : State
    steering : array_like, shape (n, d)
        The steering vectors (force units).
    vehicle : Vehicle
    dt : float
        s (> 0).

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
    course/06_flocking.ipynb : the chapter notebook.

    Examples
    --------
    >>> s = State([[0.0, 0.0]], [[0.0, 0.0]])
    >>> locomotion(s, [[10.0, 0.0]], Vehicle(max_speed=2.0, max_force=4.0), 0.1).velocities.tolist()
    [[0.4, 0.0]]
    """
    if not isinstance(state, State):
        raise TypeError(f"Expected `state` to be a steering.State, got {type(state).__name__}")
    if not isinstance(vehicle, Vehicle):
        raise TypeError(f"Expected `vehicle` to be a Vehicle, got {type(vehicle).__name__}")
    dt = check_time_step(dt)
    steering = check_array(steering, "steering", state.positions.shape)
    force = truncate(steering, vehicle.max_force)
    velocities = truncate(state.velocities + force / vehicle.mass * dt, vehicle.max_speed)
    return State(state.positions + velocities * dt, velocities)


def step(state, params, dt):
    """One step of all three levels: action selection and steering by ``params.behaviour``, then locomotion.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        s (> 0).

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
    >>> goal = np.array([10.0, 0.0])
    >>> p = Params(Vehicle(), lambda s: arrive(s.positions, s.velocities, goal, 2.0, 8.0))
    >>> s = State([[0.0, 0.0]], [[0.0, 0.0]])
    >>> for _ in range(400):
    ...     s = step(s, p, 0.05)
    >>> bool(np.linalg.norm(s.positions[0] - goal) < 0.05)
    True
    """
    if not isinstance(params, Params):
        raise TypeError(f"Expected `params` to be a steering.Params, got {type(params).__name__}")
    check_time_step(dt)
    steering = params.behaviour(state)
    return locomotion(state, steering, params.vehicle, dt)


# ----------------------------------------------------------------------------- seek family

def seek(positions, velocities, targets, max_speed):
    """Seek (寻找): steer towards a target at full speed.

    .. math:: \\mathbf{s} = v_{\\max}\\frac{\\mathbf{t} - \\mathbf{x}}{|\\mathbf{t} - \\mathbf{x}|} - \\mathbf{v}

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    targets : array_like, shape (n, d) or (d,)
    max_speed : float
        m/s (> 0).

    Returns
    -------
    ndarray, shape (n, d)
        ``-v`` for an agent already on its target.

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
    >>> seek([[0.0, 0.0]], [[0.0, 1.0]], [3.0, 0.0], 2.0).tolist()
    [[2.0, -1.0]]
    """
    positions = check_points(positions, "positions")
    velocities = check_array(velocities, "velocities", positions.shape)
    targets = _check_like(targets, "targets", positions.shape)
    max_speed = _positive(max_speed, "max_speed")
    direction, _ = unit_vectors(targets - positions)
    return max_speed * direction - velocities


def flee(positions, velocities, threats, max_speed):
    """Flee: steer directly away from a point at full speed (the opposite of :func:`seek`).

    .. math:: \\mathbf{s} = v_{\\max}\\frac{\\mathbf{x} - \\mathbf{t}}{|\\mathbf{x} - \\mathbf{t}|} - \\mathbf{v}

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    threats : array_like, shape (n, d) or (d,)
    max_speed : float
        m/s (> 0).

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
    >>> flee([[0.0, 0.0]], [[0.0, 0.0]], [3.0, 0.0], 2.0).tolist()
    [[-2.0, 0.0]]
    """
    positions = check_points(positions, "positions")
    velocities = check_array(velocities, "velocities", positions.shape)
    threats = _check_like(threats, "threats", positions.shape)
    max_speed = _positive(max_speed, "max_speed")
    direction, _ = unit_vectors(positions - threats)
    return max_speed * direction - velocities


def arrive(positions, velocities, targets, max_speed, slowing_radius):
    """Arrival (到达): seek, but slow down linearly inside the slowing radius.

    .. math::

        d = |\\mathbf{t} - \\mathbf{x}|,\\quad
        v_{\\mathrm{desired}} = v_{\\max}\\min(1, d / r),\\quad
        \\mathbf{s} = v_{\\mathrm{desired}}\\frac{\\mathbf{t} - \\mathbf{x}}{d} - \\mathbf{v}

    Inside the radius the desired velocity is :math:`(v_{\\max}/r)(\\mathbf{t}-\\mathbf{x})`,
    so with the unsaturated :func:`locomotion` the approach is the damped
    oscillator :math:`m\\ddot e + \\dot e + (v_{\\max}/r) e = 0`: it comes to
    rest at the target without overshoot when :math:`r \\ge 4 m v_{\\max}`
    (critical damping) and oscillates about it otherwise.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    targets : array_like, shape (n, d) or (d,)
    max_speed : float
        m/s (> 0).
    slowing_radius : float
        m (> 0).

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
    >>> arrive([[0.0, 0.0]], [[0.0, 0.0]], [1.0, 0.0], 2.0, 4.0).tolist()  # speed 2 * 1/4
    [[0.5, 0.0]]
    """
    positions = check_points(positions, "positions")
    velocities = check_array(velocities, "velocities", positions.shape)
    targets = _check_like(targets, "targets", positions.shape)
    max_speed = _positive(max_speed, "max_speed")
    slowing_radius = _positive(slowing_radius, "slowing_radius")
    direction, distance = unit_vectors(targets - positions)
    speed = max_speed * np.minimum(distance / slowing_radius, 1.0)
    return speed[:, None] * direction - velocities


def _check_horizon(horizon, n=None):
    """A positive prediction interval: a scalar, or one per agent (shape (n,)) when n is given."""
    if n is not None and np.ndim(horizon) == 1:
        horizon = check_array(horizon, "horizon", (n,))
        if np.any(horizon <= 0):
            raise ValueError(f"Expected `horizon` > 0, got minimum {horizon.min()}")
        return horizon[:, None]
    return _positive(horizon, "horizon")


def pursuit(positions, velocities, target_positions, target_velocities, max_speed, horizon):
    """Pursuit (追逐): seek the quarry's position predicted ``horizon`` seconds ahead.

    The quarry is assumed not to turn within the prediction interval T:

    .. math:: \\mathbf{x}_{\\mathrm{pred}} = \\mathbf{x}_q + T\\,\\mathbf{v}_q,\\qquad
              \\mathbf{s} = \\operatorname{seek}(\\mathbf{x}_{\\mathrm{pred}})

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
        The pursuers.
    target_positions, target_velocities : array_like, shape (n, d) or (d,)
        The quarries.
    max_speed : float
        m/s (> 0).
    horizon : float or array_like, shape (n,)
        Prediction interval T in s (> 0). A fixed T much longer than the time
        to reach the quarry makes the pursuer run ahead of it; Reynolds
        suggests T proportional to the distance, e.g. ``T = d / max_speed``
        per pursuer.

    Returns
    -------
    ndarray, shape (n, d)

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
    >>> pursuit([[0.0, 0.0]], [[0.0, 0.0]], [4.0, -2.0], [0.0, 1.0], 1.0, 2.0).tolist()
    [[1.0, 0.0]]
    """
    positions = check_points(positions, "positions")
    target_positions = _check_like(target_positions, "target_positions", positions.shape)
    target_velocities = _check_like(target_velocities, "target_velocities", positions.shape)
    horizon = _check_horizon(horizon, len(positions))
    return seek(positions, velocities, target_positions + horizon * target_velocities, max_speed)


def evasion(positions, velocities, threat_positions, threat_velocities, max_speed, horizon):
    """Evasion (躲避): flee from the pursuer's position predicted ``horizon`` seconds ahead.

    .. math:: \\mathbf{s} = \\operatorname{flee}(\\mathbf{x}_p + T\\,\\mathbf{v}_p)

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    threat_positions, threat_velocities : array_like, shape (n, d) or (d,)
    max_speed : float
        m/s (> 0).
    horizon : float or array_like, shape (n,)
        s (> 0).

    Returns
    -------
    ndarray, shape (n, d)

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
    >>> evasion([[0.0, 0.0]], [[0.0, 0.0]], [4.0, -2.0], [0.0, 1.0], 1.0, 2.0).tolist()
    [[-1.0, -0.0]]
    """
    positions = check_points(positions, "positions")
    threat_positions = _check_like(threat_positions, "threat_positions", positions.shape)
    threat_velocities = _check_like(threat_velocities, "threat_velocities", positions.shape)
    horizon = _check_horizon(horizon, len(positions))
    return flee(positions, velocities, threat_positions + horizon * threat_velocities, max_speed)


def wander(velocities, wander_points, *, distance=2.0, radius=1.0, jitter=0.3, rng=None):
    """Wander (漫游): seek a point that random-walks on a sphere ahead of the vehicle.

    Each step the wander point :math:`\\mathbf{w}` (an offset on the sphere of
    radius ``radius``) receives a small random displacement and is projected
    back onto the sphere; the steering vector points from the vehicle to the
    sphere's centre ``distance`` ahead plus :math:`\\mathbf{w}`:

    .. math::

        \\mathbf{w}' = \\rho\\,\\frac{\\mathbf{w} + \\sigma \\boldsymbol\\xi}{|\\mathbf{w} + \\sigma \\boldsymbol\\xi|},\\qquad
        \\mathbf{s} = \\ell\\,\\hat{\\mathbf{v}} + \\mathbf{w}'

    Parameters
    ----------
    velocities : array_like, shape (n, d)
    wander_points : array_like, shape (n, d)
        Current offsets on the sphere (any non-zero vectors; they are projected).
    distance : float
        Distance ℓ of the sphere's centre ahead, m (>= 0).
    radius : float
        Sphere radius ρ, m (> 0).
    jitter : float
        Standard deviation σ of the per-step displacement, m (>= 0).
    rng : None, int or numpy.random.Generator

    Returns
    -------
    steering : ndarray, shape (n, d)
    wander_points : ndarray, shape (n, d)
        The new offsets, each of length ``radius`` (keep them in the agent's state).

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
    >>> s, w = wander([[1.0, 0.0]], [[0.0, 1.0]], jitter=0.0, rng=0)
    >>> s.tolist(), w.tolist()
    ([[2.0, 1.0]], [[0.0, 1.0]])
    """
    velocities = check_points(velocities, "velocities")
    wander_points = check_array(wander_points, "wander_points", velocities.shape)
    distance = check_scalar(distance, "distance", low=0.0)
    radius = _positive(radius, "radius")
    jitter = check_scalar(jitter, "jitter", low=0.0)
    rng = check_rng(rng)
    moved = wander_points + jitter * rng.normal(size=wander_points.shape)
    direction, length = unit_vectors(moved)
    if np.any(length == 0.0):  # a degenerate offset: restart it at a random direction
        fresh, _ = unit_vectors(rng.normal(size=moved.shape))
        direction = np.where(length[:, None] == 0.0, fresh, direction)
    points = radius * direction
    heading, _ = unit_vectors(velocities)
    return distance * heading + points, points


# ----------------------------------------------------------------------------- obstacles

def _perpendicular(forward):
    """A unit vector perpendicular to each (unit) row of ``forward``."""
    if forward.shape[1] == 2:
        return np.stack([-forward[:, 1], forward[:, 0]], axis=1)
    helper = np.zeros_like(forward)
    helper[np.arange(len(forward)), np.argmin(np.abs(forward), axis=1)] = 1.0
    side, _ = unit_vectors(np.cross(forward, helper))
    return side


def obstacle_avoidance(positions, velocities, agent_radius, obstacle_centers, obstacle_radii,
                       max_speed, look_ahead):
    """Obstacle avoidance (障碍避免): keep a free cylinder ahead of each vehicle.

    The cylinder has the vehicle's radius :math:`r_a` and extends
    ``look_ahead`` metres along its heading :math:`\\hat{\\mathbf{v}}`. For a
    spherical obstacle with centre :math:`\\mathbf{c}` and radius :math:`r_o`,
    write :math:`\\mathbf{o} = \\mathbf{c} - \\mathbf{x}`, its forward distance
    :math:`a = \\mathbf{o}\\cdot\\hat{\\mathbf{v}}` and lateral offset
    :math:`\\mathbf{l} = \\mathbf{o} - a\\hat{\\mathbf{v}}`. It is a threat when

    .. math:: -r_o < a \\le L + r_o \\quad\\text{and}\\quad |\\mathbf{l}| < r_a + r_o

    (some of the sphere lies ahead of the vehicle and within the cylinder's reach).

    The most threatening obstacle is the nearest threat (smallest ``a``); the
    steering is lateral, away from its centre,

    .. math:: \\mathbf{s} = -v_{\\max}\\, \\mathbf{l} / |\\mathbf{l}|

    (an obstacle dead ahead is passed on an arbitrary fixed side). When no
    collision is imminent the result is the zero vector ("no correction
    needed"). A vehicle at rest has no heading and is never threatened.
    Candidates come from a :class:`scipy.spatial.cKDTree` of the obstacles.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    agent_radius : float
        m (> 0).
    obstacle_centers : array_like, shape (m, d)
    obstacle_radii : array_like, shape (m,)
        m (> 0).
    max_speed : float
        m/s (> 0).
    look_ahead : float
        Cylinder length L, m (> 0).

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
    >>> obstacle_avoidance([[0.0, 0.0]], [[1.0, 0.0]], 0.5, [[3.0, 0.2]], [1.0], 2.0, 5.0).tolist()
    [[0.0, -2.0]]
    >>> obstacle_avoidance([[0.0, 0.0]], [[1.0, 0.0]], 0.5, [[3.0, 4.0]], [1.0], 2.0, 5.0).tolist()
    [[0.0, 0.0]]
    """
    positions = check_points(positions, "positions")
    velocities = check_array(velocities, "velocities", positions.shape)
    agent_radius = _positive(agent_radius, "agent_radius")
    centers = check_array(obstacle_centers, "obstacle_centers", (None, positions.shape[1]))
    radii = check_array(obstacle_radii, "obstacle_radii", (len(centers),))
    if np.any(radii <= 0):
        raise ValueError(f"Expected `obstacle_radii` > 0, got minimum {radii.min()}")
    max_speed = _positive(max_speed, "max_speed")
    look_ahead = _positive(look_ahead, "look_ahead")
    steering = np.zeros_like(positions)
    if len(centers) == 0:
        return steering
    reach = look_ahead + 2.0 * radii.max() + agent_radius
    candidates = cKDTree(positions).sparse_distance_matrix(
        cKDTree(centers), reach, output_type="ndarray")
    agent, obstacle = candidates["i"].astype(np.intp), candidates["j"].astype(np.intp)
    forward, speed = unit_vectors(velocities)
    offset = centers[obstacle] - positions[agent]
    along = np.einsum("md,md->m", offset, forward[agent])
    lateral = offset - along[:, None] * forward[agent]
    lateral_distance = np.linalg.norm(lateral, axis=1)
    threat = ((speed[agent] > 0.0) & (along > -radii[obstacle])
              & (along <= look_ahead + radii[obstacle])
              & (lateral_distance < agent_radius + radii[obstacle]))
    agent, along, lateral, lateral_distance = (
        agent[threat], along[threat], lateral[threat], lateral_distance[threat])
    if len(agent) == 0:
        return steering
    # the nearest threat per agent: sort by (agent, along), keep each agent's first
    order = np.lexsort((along, agent))
    first = order[np.r_[True, agent[order][1:] != agent[order][:-1]]]
    chosen_agent = agent[first]
    away, _ = unit_vectors(-lateral[first])
    dead_ahead = lateral_distance[first] == 0.0
    if np.any(dead_ahead):
        away[dead_ahead] = _perpendicular(forward[chosen_agent[dead_ahead]])
    steering[chosen_agent] = max_speed * away
    return steering


# ----------------------------------------------------------------------------- paths and fields

def closest_point_on_path(points, path):
    """Project points onto a polyline: the nearest point of its segments.

    Parameters
    ----------
    points : array_like, shape (n, d)
    path : array_like, shape (k, d)
        The spine's vertices, k >= 2.

    Returns
    -------
    projections : ndarray, shape (n, d)
    distances : ndarray, shape (n,)
        The projection distances (投影距离).
    segments : ndarray of int, shape (n,)
        Index of the segment holding the projection.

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
    >>> p, d, s = closest_point_on_path([[1.0, 2.0]], [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]])
    >>> p.tolist(), d.tolist(), s.tolist()
    ([[1.0, 0.0]], [2.0], [0])
    """
    points = check_points(points, "points")
    path = check_array(path, "path", (None, points.shape[1]))
    if len(path) < 2:
        raise ValueError(f"Expected `path` to have at least 2 vertices, got {len(path)}")
    start, end = path[:-1], path[1:]
    edge = end - start
    length_squared = np.einsum("kd,kd->k", edge, edge)
    rel = points[:, None, :] - start[None, :, :]
    t = np.divide(np.einsum("nkd,kd->nk", rel, edge), length_squared,
                  out=np.zeros((len(points), len(edge))), where=length_squared > 0)
    t = np.clip(t, 0.0, 1.0)
    foot = start[None] + t[..., None] * edge[None]
    distance_squared = np.einsum("nkd,nkd->nk", points[:, None] - foot, points[:, None] - foot)
    segment = np.argmin(distance_squared, axis=1)
    rows = np.arange(len(points))
    return foot[rows, segment], np.sqrt(distance_squared[rows, segment]), segment


def path_following(positions, velocities, path, path_radius, max_speed, horizon):
    """Path following (路径跟随): stay within ``path_radius`` of a polyline spine.

    Predict the position ``horizon`` seconds ahead, project it onto the path;
    if the projection distance (投影距离) is at most the path radius no
    correction is needed (zero), otherwise seek the projected point:

    .. math::

        \\mathbf{p} = \\mathbf{x} + T\\mathbf{v},\\quad
        \\mathbf{s} = \\begin{cases} \\mathbf{0} & |\\mathbf{p} - \\pi(\\mathbf{p})| \\le r \\\\
        \\operatorname{seek}(\\pi(\\mathbf{p})) & \\text{otherwise} \\end{cases}

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    path : array_like, shape (k, d)
    path_radius : float
        m (> 0).
    max_speed : float
        m/s (> 0).
    horizon : float
        Prediction interval T, s (> 0).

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
    >>> path = [[0.0, 0.0], [10.0, 0.0]]
    >>> path_following([[0.0, 0.5]], [[1.0, 0.0]], path, 1.0, 1.0, 1.0).tolist()
    [[0.0, 0.0]]
    >>> path_following([[0.0, 3.0]], [[1.0, 0.0]], path, 1.0, 1.0, 1.0).round(3).tolist()  # seek (1, 0)
    [[-0.684, -0.949]]
    """
    positions = check_points(positions, "positions")
    velocities = check_array(velocities, "velocities", positions.shape)
    path_radius = _positive(path_radius, "path_radius")
    horizon = _check_horizon(horizon)
    max_speed = _positive(max_speed, "max_speed")
    predicted = positions + horizon * velocities
    projection, distance, _ = closest_point_on_path(predicted, path)
    steering = seek(positions, velocities, projection, max_speed)
    return np.where((distance > path_radius)[:, None], steering, 0.0)


def flow_field_following(positions, velocities, field, horizon):
    """Flow-field following (流场跟随): match the field's velocity at the predicted position.

    .. math:: \\mathbf{F} = \\mathbf{f}(\\mathbf{x} + T\\mathbf{v}),\\qquad \\mathbf{S} = \\mathbf{F} - \\mathbf{v}

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
    field : callable
        ``field(points (n, d)) -> velocities (n, d)`` in m/s, e.g. from
        :func:`grid_flow_field`.
    horizon : float
        s (> 0).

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
    >>> swirl = lambda p: np.stack([-p[:, 1], p[:, 0]], axis=1)
    >>> flow_field_following([[1.0, 0.0]], [[0.0, 1.0]], swirl, 1.0).tolist()  # F at (1, 1)
    [[-1.0, 0.0]]
    """
    positions = check_points(positions, "positions")
    velocities = check_array(velocities, "velocities", positions.shape)
    horizon = _check_horizon(horizon)
    if not callable(field):
        raise TypeError(f"Expected `field` to be callable, got {type(field).__name__}")
    desired = check_array(field(positions + horizon * velocities), "field(points)", positions.shape)
    return desired - velocities


def grid_flow_field(axes, values):
    """A flow field sampled on a regular grid, interpolated (multi)linearly.

    Points outside the grid take the value of the nearest grid point.

    Parameters
    ----------
    axes : sequence of d 1-D arrays
        Strictly increasing grid coordinates, e.g. ``(xs, ys)``.
    values : array_like, shape (len(xs), len(ys)[, len(zs)], d)
        The velocities at the grid points (``indexing="ij"``).

    Returns
    -------
    callable
        ``field(points (n, d)) -> (n, d)``.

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
    >>> xs = ys = np.linspace(0.0, 1.0, 3)
    >>> X, Y = np.meshgrid(xs, ys, indexing="ij")
    >>> f = grid_flow_field((xs, ys), np.stack([X, np.zeros_like(X)], axis=-1))
    >>> f(np.array([[0.25, 0.5], [5.0, 0.0]])).tolist()
    [[0.25, 0.0], [1.0, 0.0]]
    """
    try:
        axes = list(axes)
    except TypeError:
        raise TypeError(f"Expected `axes` to be a sequence of 1-D arrays, "
                        f"got {type(axes).__name__}") from None
    axes = tuple(check_array(axis, f"axes[{k}]", (None,)) for k, axis in enumerate(axes))
    d = len(axes)
    if d not in (2, 3):
        raise ValueError(f"Expected 2 or 3 `axes`, got {d}")
    values = check_array(values, "values", tuple(len(a) for a in axes) + (d,))
    interpolator = RegularGridInterpolator(axes, values, method="linear")
    low = np.array([a[0] for a in axes])
    high = np.array([a[-1] for a in axes])

    def field(points):
        return interpolator(np.clip(np.asarray(points, dtype=float), low, high))

    return field


# ----------------------------------------------------------------------------- groups

def separation(positions, radius):
    """Separation among vehicles: the sum of 1/distance pushes from those within ``radius``.

    .. math:: \\mathbf{s}_i = \\sum_{0 < |\\mathbf{x}_i - \\mathbf{x}_j| \\le r}
              \\frac{\\mathbf{x}_i - \\mathbf{x}_j}{|\\mathbf{x}_i - \\mathbf{x}_j|^2}

    Same rule as :func:`animlib.boids.separation` with an all-round view.

    Parameters
    ----------
    positions : array_like, shape (n, d)
    radius : float
        m (> 0).

    Returns
    -------
    ndarray, shape (n, d)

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
    >>> separation([[0.0, 0.0], [0.5, 0.0], [9.0, 0.0]], 1.0).tolist()
    [[-2.0, 0.0], [2.0, 0.0], [0.0, 0.0]]
    """
    positions = check_points(positions, "positions")
    radius = _positive(radius, "radius")
    pairs = cKDTree(positions).query_pairs(radius, output_type="ndarray")
    directed = np.concatenate([pairs, pairs[:, ::-1]])
    return boids.separation(positions, directed)


def leader_following(positions, velocities, leader_position, leader_velocity, max_speed, *,
                     behind=2.0, ahead_length=4.0, ahead_width=2.0, slowing_radius=2.0,
                     separation_radius=1.0, separation_weight=1.0):
    """Leader following (跟随领导): arrive behind the leader, clear its path, keep apart.

    With the leader's heading :math:`\\hat{\\mathbf{u}}`, each follower's offset
    :math:`\\mathbf{o} = \\mathbf{x} - \\mathbf{x}_L` splits into
    :math:`a = \\mathbf{o}\\cdot\\hat{\\mathbf{u}}` and
    :math:`\\mathbf{l} = \\mathbf{o} - a\\hat{\\mathbf{u}}`. A follower in the
    rectangle (box in 3D) ahead of the leader, :math:`0 \\le a \\le` ``ahead_length``
    and :math:`|\\mathbf{l}| \\le` ``ahead_width``/2, steers sideways out of the
    leader's path, :math:`\\mathbf{s} = v_{\\max}\\hat{\\mathbf{l}} - \\mathbf{v}`;
    every other follower arrives at the point ``behind`` metres behind the
    leader, :math:`\\operatorname{arrive}(\\mathbf{x}_L - b\\hat{\\mathbf{u}})`. All
    followers add ``separation_weight`` × :func:`separation`.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, d)
        The followers.
    leader_position, leader_velocity : array_like, shape (d,)
    max_speed : float
        m/s (> 0).
    behind, ahead_length, ahead_width, slowing_radius, separation_radius : float
        m (> 0).
    separation_weight : float
        >= 0.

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
    >>> s = leader_following([[1.0, 0.5], [-5.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]],
    ...                      [0.0, 0.0], [1.0, 0.0], 1.0, separation_weight=0.0)
    >>> s.tolist()  # the first is ahead: sidestep; the second arrives behind at (-2, 0)
    [[0.0, 1.0], [1.0, 0.0]]
    """
    positions = check_points(positions, "positions")
    velocities = check_array(velocities, "velocities", positions.shape)
    d = positions.shape[1]
    leader_position = check_array(leader_position, "leader_position", (d,))
    leader_velocity = check_array(leader_velocity, "leader_velocity", (d,))
    max_speed = _positive(max_speed, "max_speed")
    for name, value in (("behind", behind), ("ahead_length", ahead_length),
                        ("ahead_width", ahead_width), ("slowing_radius", slowing_radius),
                        ("separation_radius", separation_radius)):
        _positive(value, name)
    separation_weight = check_scalar(separation_weight, "separation_weight", low=0.0)
    heading, speed = unit_vectors(leader_velocity[None])
    heading = heading[0]
    if speed[0] == 0.0:  # a leader at rest has no "ahead": everyone just arrives behind it
        heading = np.zeros(d)
    offset = positions - leader_position
    along = offset @ heading
    lateral = offset - along[:, None] * heading
    side, lateral_distance = unit_vectors(lateral)
    if speed[0] > 0.0 and np.any(lateral_distance == 0.0):
        fallback = _perpendicular(np.broadcast_to(heading, positions.shape).copy())
        side = np.where((lateral_distance == 0.0)[:, None], fallback, side)
    in_front = (speed[0] > 0.0) & (along >= 0.0) & (along <= ahead_length) & (
        lateral_distance <= 0.5 * ahead_width)
    behind_point = leader_position - behind * heading
    arriving = arrive(positions, velocities, behind_point, max_speed, slowing_radius)
    dodging = max_speed * side - velocities
    steering = np.where(in_front[:, None], dodging, arriving)
    if separation_weight > 0.0 and len(positions) > 1:
        steering = steering + separation_weight * separation(positions, separation_radius)
    return steering
