r"""Collisions of particles with planes and spheres (chapter 5, step 4).

The sheet's detection :math:`N \cdot (P - P_0) < 0` and response (the normal
velocity reversed and scaled by the restitution :math:`e`, the tangential
velocity reduced by Coulomb friction :math:`\mu`), for a plane
(:func:`detect_plane_collision`, :func:`collision_response`,
:func:`bounce_off_plane`, :func:`collide_plane` with the contact found on the
segment travelled this step) and for a solid sphere (:func:`collide_sphere`).
Particles do not collide with each other (Reeves's assumption). SI units; z
up. The chapter notebook is ``course/05_particles.ipynb``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from animlib._validation import check_array, check_direction as _check_direction, check_scalar

from ._kernels import _EPS

__all__ = [
    "Plane",
    "Sphere",
    "collision_response",
    "detect_plane_collision",
    "collide_plane",
    "bounce_off_plane",
    "collide_sphere",
]


@dataclass(frozen=True)
class Plane:
    """An infinite plane through ``point`` with unit ``normal`` (the free side).

    A particle collides when :math:`N\\cdot(P - P_0) < 0`.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    """

    point: np.ndarray = field(default_factory=lambda: np.zeros(3))
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def __post_init__(self):
        object.__setattr__(self, "point", check_array(self.point, "point", (3,)))
        object.__setattr__(self, "normal", _check_direction(self.normal, "normal"))


@dataclass(frozen=True)
class Sphere:
    """A solid sphere obstacle; particles stay outside it.

    See Also
    --------
    collide_sphere : the collision test and response.
    course/05_particles.ipynb : the chapter notebook.
    """

    center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    radius: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "center", check_array(self.center, "center", (3,)))
        object.__setattr__(self, "radius", check_scalar(self.radius, "radius", low=0.0,
                                                        low_inclusive=False))


def _response(v, normals, restitution, friction):
    """Velocity response on validated rows (unit normals per row)."""
    vn_scalar = np.einsum("ij,ij->i", v, normals)
    approaching = vn_scalar < 0.0
    vn = vn_scalar[:, None] * normals
    vt = v - vn
    vt_norm = np.sqrt(np.einsum("ij,ij->i", vt, vt))
    # Coulomb friction: the tangential impulse is at most mu times the normal one
    normal_change = (1.0 + restitution) * np.abs(vn_scalar)
    keep = np.clip(1.0 - friction * normal_change / np.maximum(vt_norm, _EPS), 0.0, 1.0)
    return np.where(approaching[:, None], -restitution * vn + keep[:, None] * vt, v)


def collision_response(velocities, normals, restitution=1.0, friction=0.0):
    r"""New velocities after a collision: restitution on the normal part, friction on the tangential.

    With :math:`v_N = (v\cdot N)N` and :math:`v_T = v - v_N`, for a particle
    that approaches the surface (:math:`v\cdot N < 0`)

    .. math::

        v' = -e\,v_N + \max\!\Big(0,\ 1 - \mu\frac{(1+e)\,|v\cdot N|}{\|v_T\|}\Big)\,v_T,

    so the normal kinetic energy is multiplied by :math:`e^2` and the tangential
    speed drops by the Coulomb bound :math:`\mu(1+e)|v\cdot N|` (to 0 at most).
    A particle already moving away (:math:`v\cdot N \ge 0`) keeps its velocity.

    Parameters
    ----------
    velocities : array_like, shape (n, 3)
        m/s.
    normals : array_like, shape (3,) or (n, 3)
        Surface normals :math:`N` (normalised here), one or one per particle.
    restitution : float, optional
        :math:`0 \le e \le 1`.
    friction : float, optional
        :math:`\mu \ge 0`.

    Returns
    -------
    numpy.ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        Wrong shapes, zero normals, ``restitution`` outside [0, 1], negative ``friction``.

    See Also
    --------
    collide_plane, course/05_particles.ipynb

    Examples
    --------
    >>> collision_response([[2.0, 0.0, -1.0]], [0, 0, 1], restitution=0.5, friction=0.5).tolist()
    [[1.25, 0.0, 0.5]]
    """
    velocities = check_array(velocities, "velocities", (None, 3))
    normals = check_array(normals, "normals", (..., 3))
    if normals.ndim == 1:
        normals = np.broadcast_to(normals, velocities.shape)
    elif normals.shape != velocities.shape:
        raise ValueError(f"Expected `normals` to have shape (3,) or {velocities.shape}, "
                         f"got {normals.shape}")
    norms = np.linalg.norm(normals, axis=1, keepdims=True)
    if normals.size and np.min(norms) < _EPS:
        raise ValueError("Expected `normals` to be non-zero vectors")
    restitution = check_scalar(restitution, "restitution", low=0.0, high=1.0)
    friction = check_scalar(friction, "friction", low=0.0)
    return _response(velocities, normals / norms, restitution, friction)


def detect_plane_collision(positions, point, normal):
    r"""Which particles have collided with a plane: :math:`N\cdot(P - P_0) < 0` (the sheet's test).

    Parameters
    ----------
    positions : array_like, shape (n, 3)
        :math:`P` (m).
    point : array_like, shape (3,)
        :math:`P_0` on the plane.
    normal : array_like, shape (3,)
        :math:`N`, pointing to the free side (any non-zero length).

    Returns
    -------
    numpy.ndarray of bool, shape (n,)

    Raises
    ------
    ValueError
        Wrong shapes, non-finite values, zero ``normal``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> detect_plane_collision([[0, 0, -0.1], [0, 0, 0.0], [5, 1, 0.2]], [0, 0, 0], [0, 0, 2]).tolist()
    [True, False, False]
    """
    positions = check_array(positions, "positions", (None, 3))
    point = check_array(point, "point", (3,))
    normal = _check_direction(normal, "normal")
    return _signed_distance(positions, point, normal) < 0.0


def _signed_distance(positions, point, normal):
    """:math:`d = N\\cdot(P - P_0)` with a unit ``normal``: the one formula detection and response share."""
    return (positions - point) @ normal


def _respond(positions, velocities, contact, normals, hit, restitution, friction, inplace):
    """Shared collision response on the rows ``hit`` (integer indices; unit normals per row)."""
    if not inplace:
        positions = positions.copy()
        velocities = velocities.copy()
    positions[hit] = contact
    velocities[hit] = _response(velocities[hit], normals, restitution, friction)
    return positions, velocities


def _check_response(positions, velocities, previous_positions, restitution, friction):
    positions = check_array(positions, "positions", (None, 3))
    velocities = check_array(velocities, "velocities", positions.shape)
    if previous_positions is not None:
        previous_positions = check_array(previous_positions, "previous_positions",
                                         positions.shape)
    restitution = check_scalar(restitution, "restitution", low=0.0, high=1.0)
    friction = check_scalar(friction, "friction", low=0.0)
    return positions, velocities, previous_positions, restitution, friction


def collide_plane(positions, velocities, point, normal, restitution=1.0, friction=0.0,
                  previous_positions=None):
    r"""Detect and answer particle–plane collisions (the sheet's test and response).

    Detection (:func:`detect_plane_collision`): a particle has collided when

    .. math::

        N\cdot(P - P_0) < 0.

    Response (only the position and the velocity change):

    1. move back to the contact point — on the segment from
       ``previous_positions`` at the fraction :math:`d_0/(d_0 - d_1)`
       (:math:`d = N\cdot(P - P_0)`), or, without a previous position or when
       it was already behind the plane, the closest point :math:`P - dN`;
    2. split :math:`v = v_N + v_T` with :math:`v_N = (v\cdot N)N`; if the
       particle approaches (:math:`v\cdot N < 0`) reflect the normal part with
       restitution :math:`e`: :math:`v_N' = -e\,v_N`, so the normal kinetic
       energy is multiplied by :math:`e^2`;
    3. Coulomb friction on the tangential part: the tangential impulse is at
       most :math:`\mu` times the normal one,
       :math:`v_T' = \max\big(0, 1 - \mu(1+e)|v\cdot N|/\|v_T\|\big)\,v_T`
       (steps 2 and 3 are :func:`collision_response`).

    Parameters
    ----------
    positions, velocities : array_like, shape (n, 3)
        Particles after the move (m, m/s).
    point : array_like, shape (3,)
        :math:`P_0` on the plane.
    normal : array_like, shape (3,)
        :math:`N`, pointing to the free side (normalised here).
    restitution : float, optional
        :math:`0 \le e \le 1`.
    friction : float, optional
        Coulomb coefficient :math:`\mu \ge 0`.
    previous_positions : array_like, shape (n, 3), optional
        Positions before the move, for the true contact point.

    Returns
    -------
    positions, velocities : numpy.ndarray, shape (n, 3)
        New arrays (the inputs are not modified).
    hit : numpy.ndarray of bool, shape (n,)
        Which particles collided.

    Raises
    ------
    ValueError
        Wrong shapes, non-finite values, ``restitution`` outside [0, 1],
        negative ``friction``, zero ``normal``.

    See Also
    --------
    course/05_particles.ipynb

    Examples
    --------
    >>> p, v, hit = collide_plane([[0.0, 0.0, -0.1]], [[1.0, 0.0, -2.0]], [0, 0, 0], [0, 0, 1],
    ...                           restitution=0.5)
    >>> p.tolist(), v.tolist(), hit.tolist()
    ([[0.0, 0.0, 0.0]], [[1.0, 0.0, 1.0]], [True])
    """
    positions, velocities, previous_positions, restitution, friction = _check_response(
        positions, velocities, previous_positions, restitution, friction)
    point = check_array(point, "point", (3,))
    normal = _check_direction(normal, "normal")
    return _collide_plane(positions, velocities, point, normal, restitution, friction,
                          previous_positions, inplace=False)


def bounce_off_plane(positions, velocities, point, normal, restitution=1.0, friction=0.0,
                     previous_positions=None):
    r""":func:`collide_plane` without the hit mask: the particles' new positions and velocities.

    Detection :math:`N\cdot(P - P_0) < 0`, move back to the contact point,
    :func:`collision_response` (see :func:`collide_plane` for the details).

    Parameters
    ----------
    positions, velocities : array_like, shape (n, 3)
    point, normal : array_like, shape (3,)
    restitution, friction : float, optional
    previous_positions : array_like, shape (n, 3), optional

    Returns
    -------
    positions, velocities : numpy.ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        See :func:`collide_plane`.

    See Also
    --------
    collide_plane, course/05_particles.ipynb

    Examples
    --------
    >>> p, v = bounce_off_plane([[0.0, 0.0, -0.5]], [[0.0, 0.0, -1.0]], [0, 0, 0], [0, 0, 1], 0.5)
    >>> p.tolist(), v.tolist()
    ([[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.5]])
    """
    positions, velocities, _ = collide_plane(positions, velocities, point, normal, restitution,
                                             friction, previous_positions)
    return positions, velocities


def _collide_plane(positions, velocities, point, normal, restitution, friction,
                   previous_positions, inplace):
    """:func:`collide_plane` on validated inputs (``normal`` unit); ``inplace`` overwrites."""
    distance = _signed_distance(positions, point, normal)
    hit_mask = distance < 0.0
    hit = np.flatnonzero(hit_mask)
    if hit.size == 0:
        if inplace:
            return positions, velocities, hit_mask
        return positions.copy(), velocities.copy(), hit_mask
    d1 = distance[hit]
    contact = positions[hit] - d1[:, None] * normal
    if previous_positions is not None:
        prev = previous_positions[hit]
        d0 = (prev - point) @ normal
        crossing = d0 >= 0.0
        fraction = np.where(crossing, d0 / np.where(crossing, d0 - d1, 1.0), 0.0)
        along = prev + fraction[:, None] * (positions[hit] - prev)
        contact = np.where(crossing[:, None], along, contact)
    # never leave a particle behind the plane because of rounding: the test below is the
    # detection test itself, and each pass pushes the stragglers out by their residual
    # plus a few ulps (rarely more than one pass)
    for _ in range(8):
        residual = _signed_distance(contact, point, normal)
        behind = residual < 0.0
        if not behind.any():
            break
        ulp = 4.0 * np.spacing(np.abs(contact).max(axis=1) + np.abs(point).max())
        contact = contact - np.where(behind, residual - ulp, 0.0)[:, None] * normal
    normals = np.broadcast_to(normal, contact.shape)
    positions, velocities = _respond(positions, velocities, contact, normals, hit, restitution,
                                     friction, inplace)
    return positions, velocities, hit_mask


def collide_sphere(positions, velocities, center, radius, restitution=1.0, friction=0.0,
                   previous_positions=None):
    r"""Detect and answer collisions with a solid sphere (particles stay outside).

    Detection: :math:`\|P - C\| < R`. Response as in :func:`collide_plane`
    with the local normal :math:`N = (P_c - C)/R` at the contact point
    :math:`P_c`: the first intersection of the segment from
    ``previous_positions`` with the sphere, or the radial projection
    :math:`C + R\,(P - C)/\|P - C\|`.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, 3)
    center : array_like, shape (3,)
    radius : float
        :math:`R > 0` (m).
    restitution, friction : float, optional
        See :func:`collide_plane`.
    previous_positions : array_like, shape (n, 3), optional

    Returns
    -------
    positions, velocities : numpy.ndarray, shape (n, 3)
    hit : numpy.ndarray of bool, shape (n,)

    Raises
    ------
    ValueError
        See :func:`collide_plane`; non-positive ``radius``.

    See Also
    --------
    course/05_particles.ipynb

    Examples
    --------
    >>> p, v, hit = collide_sphere([[0.0, 0.0, 0.9]], [[0.0, 0.0, -1.0]], [0, 0, 0], 1.0)
    >>> np.round(p, 12).tolist(), np.round(v, 12).tolist()
    ([[0.0, 0.0, 1.0]], [[0.0, 0.0, 1.0]])
    """
    positions, velocities, previous_positions, restitution, friction = _check_response(
        positions, velocities, previous_positions, restitution, friction)
    center = check_array(center, "center", (3,))
    radius = check_scalar(radius, "radius", low=0.0, low_inclusive=False)
    return _collide_sphere(positions, velocities, center, radius, restitution, friction,
                           previous_positions, inplace=False)


def _collide_sphere(positions, velocities, center, radius, restitution, friction,
                    previous_positions, inplace):
    """:func:`collide_sphere` on validated inputs; ``inplace`` overwrites the arrays."""
    offset = positions - center
    dist = np.sqrt(np.einsum("ij,ij->i", offset, offset))
    hit_mask = dist < radius
    hit = np.flatnonzero(hit_mask)
    if hit.size == 0:
        if inplace:
            return positions, velocities, hit_mask
        return positions.copy(), velocities.copy(), hit_mask
    off = offset[hit]
    d = dist[hit]
    # radial projection (a particle exactly at the centre is pushed up the z axis)
    radial = np.where(d[:, None] > _EPS, off / np.maximum(d, _EPS)[:, None], [[0.0, 0.0, 1.0]])
    contact = center + radius * radial
    if previous_positions is not None:
        p0 = previous_positions[hit] - center
        seg = off - p0
        a = np.einsum("ij,ij->i", seg, seg)
        b = 2.0 * np.einsum("ij,ij->i", p0, seg)
        c = np.einsum("ij,ij->i", p0, p0) - radius * radius
        disc = b * b - 4 * a * c
        outside_before = (c >= 0.0) & (a > _EPS) & (disc >= 0.0)
        root = (-b - np.sqrt(np.maximum(disc, 0.0))) / (2 * np.where(a > _EPS, a, 1.0))
        root = np.clip(root, 0.0, 1.0)
        along = p0 + root[:, None] * seg
        contact = np.where(outside_before[:, None], center + along, contact)
    normals = contact - center
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    # never leave a particle inside because of rounding
    contact = center + normals * np.maximum(np.linalg.norm(contact - center, axis=1),
                                            radius)[:, None]
    positions, velocities = _respond(positions, velocities, contact, normals, hit, restitution,
                                     friction, inplace)
    return positions, velocities, hit_mask
