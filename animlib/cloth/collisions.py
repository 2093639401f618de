"""Cloth against a ground plane and a sphere (碰撞检测和响应).

After each step every particle found inside an obstacle is moved back to its
surface (plus ``offset``), the normal component of its velocity is removed if
it points inwards (a perfectly inelastic contact, as cloth does not bounce),
and Coulomb friction reduces the tangential velocity by ``friction`` times the
removed normal speed (at most to zero).  Pinned particles are not moved.
"""

from __future__ import annotations

import numpy as np

from .._validation import check_array
from .model import Plane, Sphere

__all__ = ["resolve_collisions"]


def _respond(x, v, inside, point, normal, friction):
    vn = np.einsum("ij,ij->i", v, normal)
    inward = inside & (vn < 0)
    v_normal = np.where(inward[:, None], vn[:, None] * normal, 0.0)
    v_tangent = v - np.einsum("ij,ij->i", v, normal)[:, None] * normal
    speed_t = np.linalg.norm(v_tangent, axis=1)
    lost = friction * np.abs(np.where(inward, vn, 0.0))
    keep = np.where(speed_t > 0, np.maximum(speed_t - lost, 0.0) / np.where(speed_t > 0, speed_t, 1.0), 1.0)
    v_new = np.where(inside[:, None],
                     v - v_normal - (1.0 - keep)[:, None] * v_tangent,
                     v)
    x_new = np.where(inside[:, None], point, x)
    return x_new, v_new


def resolve_collisions(positions, velocities, colliders, inv_mass=None):
    """Push particles out of planes and spheres and apply the contact response.

    .. math::

        \\text{plane: } \\mathbf{N}\\cdot(\\mathbf{x} - \\mathbf{P}_0) < \\epsilon, \\qquad
        \\text{sphere: } |\\mathbf{x} - \\mathbf{c}| < r + \\epsilon

    Parameters
    ----------
    positions, velocities : (n, 3) ndarray
    colliders : sequence of Plane / Sphere
    inv_mass : (n,) ndarray, optional
        Particles with ``inv_mass == 0`` (pinned) are left alone.

    Returns
    -------
    positions, velocities : ndarray, shape (n, 3)
        New arrays (the inputs are not modified).

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> x, v = resolve_collisions(np.array([[0., 0, -0.1]]), np.array([[1., 0, -2]]),
    ...                           [Plane(friction=0.0)])
    >>> x.tolist(), v.tolist()
    ([[0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]])
    """
    x = check_array(positions, "positions", (None, 3), copy=True)
    v = check_array(velocities, "velocities", x.shape, copy=True)
    movable = np.ones(x.shape[0], bool) if inv_mass is None else \
        check_array(inv_mass, "inv_mass", (x.shape[0],)) > 0
    for collider in colliders:
        if isinstance(collider, Plane):
            normal = np.asarray(collider.normal, float)
            normal = normal / np.linalg.norm(normal)
            depth = (x - collider.point) @ normal - collider.offset
            inside = (depth < 0) & movable
            surface = x - np.minimum(depth, 0.0)[:, None] * normal
            normals = np.broadcast_to(normal, x.shape)
        elif isinstance(collider, Sphere):
            rel = x - collider.center
            dist = np.linalg.norm(rel, axis=1)
            radius = collider.radius + collider.offset
            inside = (dist < radius) & movable
            safe = np.where(dist > 0, dist, 1.0)
            normals = np.where((dist > 0)[:, None], rel / safe[:, None], np.array([0.0, 0.0, 1.0]))
            surface = collider.center + radius * normals
        else:
            raise TypeError(f"Expected `colliders` to hold Plane or Sphere objects, got {type(collider).__name__}")
        x, v = _respond(x, v, inside, surface, normals, collider.friction)
    return x, v
