r"""Interpolating rotations: lerp, nlerp, slerp, the squad spline and the mean (chapter 3).

The sheet's slerp (球面线性插值) ``sin((1-u) theta)/sin(theta) q_1 +
sin(u theta)/sin(theta) q_2`` (its ``q_1 . q_2 = theta`` should read
``cos(theta)``), with the shorter arc and a small-angle fallback; plain and
normalised lerp to compare it with; beyond the sheet, a C1 quaternion spline
(Shoemake's squad, with tangents from the chapter's one quaternion log) and
Markley's weighted mean. Quaternions ``(w, x, y, z)``, scalar first;
interpolation parameters broadcast over the batch. The chapter notebook is
``course/03_rotations.ipynb``.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_array

from . import _kernels
from .axis_angle import _log_axis_half_angle, quat_exp
from .quaternions import _canonical, _hamilton, _norm4, _normalize, check_quat

# Below this half-angle (rad) slerp falls back to normalised lerp.
_SLERP_SMALL_ANGLE = 1e-6

__all__ = [
    "lerp",
    "nlerp",
    "slerp",
    "quat_spline",
    "quat_mean",
]


def _broadcast_t(t):
    t = check_array(t, "t")
    return t


def lerp(q0, q1, t):
    r"""Plain linear interpolation of quaternions (not normalised; for comparison).

    .. math:: \mathrm{lerp}(q_1, q_2, u) = (1 - u)\, q_1 + u\, q_2

    The result leaves the unit sphere: its norm at ``u = 1/2`` is
    ``cos(theta/2)`` for unit inputs with ``q_1 . q_2 = cos(theta)``.

    Parameters
    ----------
    q0, q1 : array_like, shape (..., 4)
        Quaternions ``(w, x, y, z)``.
    t : array_like, shape (...)
        Interpolation parameter(s); broadcasts with the batch dimensions.

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        If a shape is wrong, a value is not finite or a quaternion is zero.

    See Also
    --------
    nlerp, slerp
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> lerp([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], 0.5)
    array([0.5, 0. , 0. , 0.5])
    """
    q0 = check_quat(q0, "q0")
    q1 = check_quat(q1, "q1")
    t = _broadcast_t(t)[..., None]
    return (1.0 - t) * q0 + t * q1


def nlerp(q0, q1, t, shortest_path=True):
    r"""Normalised linear interpolation of unit quaternions.

    .. math:: \mathrm{nlerp}(q_1, q_2, u) = \frac{(1 - u)\, q_1 + u\, q_2}
              {\lVert (1 - u)\, q_1 + u\, q_2 \rVert}

    Same path as `slerp` but not at constant angular speed (fastest in the
    middle). Inputs are normalised; with ``shortest_path`` ``q1`` is
    negated where ``q0 . q1 < 0``.

    Parameters
    ----------
    q0, q1 : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)``.
    t : array_like, shape (...)
        Interpolation parameter(s); broadcasts with the batch dimensions.
    shortest_path : bool, optional
        Take the shorter arc (default True).

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        If a shape is wrong, a value is not finite or a quaternion is zero.

    See Also
    --------
    lerp, slerp
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(nlerp([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], 0.5), 12)
    array([0.70710678, 0.        , 0.        , 0.70710678])
    """
    q0 = _normalize(check_quat(q0, "q0"))
    q1 = _normalize(check_quat(q1, "q1"))
    t = _broadcast_t(t)[..., None]
    if shortest_path:
        dot = np.sum(q0 * q1, axis=-1, keepdims=True)
        q1 = np.where(dot < 0, -q1, q1)
    out = (1.0 - t) * q0 + t * q1
    n = _norm4(out)[..., None]
    return out / np.where(n > 0, n, 1.0)


def slerp(q0, q1, t, shortest_path=True):
    r"""Spherical linear interpolation (Slerp) of unit quaternions.

    With ``q = alpha q_1 + beta q_2``, ``|q| = 1``, ``q_1 . q_2 = cos(theta)``
    and ``q_1 . q = cos(u theta)``:

    .. math::

        \mathrm{slerp}(q_1, q_2, u) = \frac{\sin((1-u)\theta)}{\sin\theta}\, q_1
                                   + \frac{\sin(u\theta)}{\sin\theta}\, q_2

    Erratum of the sheet: its conditions ``q_1 . q_2 = theta`` and
    ``q_1 . q = u theta`` must read ``cos(theta)`` and ``cos(u theta)``.

    The inputs are normalised. With ``shortest_path`` ``q2`` is negated
    where ``q_1 . q_2 < 0``, so the rotation takes the shorter arc (at most
    180 degrees). For ``theta < 1e-6`` the formula's ``0/0`` is replaced by
    normalised lerp (exact to ``O(theta^2)``). Without ``shortest_path`` and
    antipodal inputs (``q_2 = -q_1``, a full turn) the path goes through the
    perpendicular quaternion ``(-x, w, -z, y)`` of ``q_1``.

    Parameters
    ----------
    q0, q1 : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)`` (the sheet's ``q_1, q_2``).
    t : array_like, shape (...)
        Interpolation parameter(s) ``u`` (usually in ``[0, 1]``); a scalar
        or an array that broadcasts with the batch dimensions of ``q0``,
        ``q1``.
    shortest_path : bool, optional
        Take the shorter arc (default True).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions.

    Raises
    ------
    ValueError
        If a shape is wrong, a value is not finite or a quaternion is zero.

    See Also
    --------
    nlerp, quat_spline, rotation_angle
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> from animlib.rotations import QUAT_IDENTITY, quat_from_axis_angle
    >>> q1 = quat_from_axis_angle([0.0, 0.0, 1.0], np.pi / 2)
    >>> np.round(slerp(QUAT_IDENTITY, q1, 0.5), 12)  # 45 deg about z
    array([0.92387953, 0.        , 0.        , 0.38268343])
    >>> slerp(QUAT_IDENTITY, q1, np.linspace(0, 1, 5)).shape
    (5, 4)
    """
    q0 = check_quat(q0, "q0")
    q1 = check_quat(q1, "q1")
    t = _broadcast_t(t)
    return _slerp(q0, q1, t, shortest_path, normalize=True)


def _slerp(q0, q1, t, shortest_path, normalize=False):
    """The sheet's slerp on validated arrays (``t`` without a component axis)."""
    if _kernels.is_large(q0.shape[:-1], q1.shape[:-1], t.shape):
        return _kernels.slerp(q0, q1, t, shortest_path, normalize, _SLERP_SMALL_ANGLE)
    if normalize:
        q0, q1 = _normalize(q0), _normalize(q1)
    dot = np.sum(q0 * q1, axis=-1)
    if shortest_path:                                  # q and -q: take the shorter arc
        q1 = np.where(dot[..., None] < 0, -q1, q1)
        dot = np.abs(dot)
    dot = np.clip(dot, -1.0, 1.0)
    theta = np.arctan2(np.sqrt(np.maximum(1.0 - dot * dot, 0.0)), dot)   # q_1 . q_2 = cos(theta)
    antipodal = theta > np.pi - _SLERP_SMALL_ANGLE
    if np.any(antipodal):
        # q1 = -q0 without the shortest path: turn through the perpendicular
        # p = (-x0, w0, -z0, y0), i.e. slerp(q0, p, 2u) with theta = pi/2
        perpendicular = q0[..., [1, 0, 3, 2]] * np.array([-1.0, 1.0, -1.0, 1.0])
        q1 = np.where(antipodal[..., None], perpendicular, q1)
        theta = np.where(antipodal, 0.5 * np.pi, theta)
        t = np.where(antipodal, 2.0 * t, t)
    small = theta < _SLERP_SMALL_ANGLE                 # 0/0: normalised lerp instead
    sin_theta = np.where(small, 1.0, np.sin(theta))
    c0 = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) / sin_theta)
    c1 = np.where(small, t, np.sin(t * theta) / sin_theta)
    return _normalize(c0[..., None] * q0 + c1[..., None] * q1)


def quat_spline(keyframes, times, t_query):
    r"""C1 quaternion spline through keyframes (squad with Shoemake's intermediate quaternions).

    On segment ``[t_i, t_{i+1}]`` with ``h = (t - t_i) / (t_{i+1} - t_i)``:

    .. math::

        \mathrm{squad}(q_i, q_{i+1}, s_i, s_{i+1}, h) =
        \mathrm{slerp}\big(\mathrm{slerp}(q_i, q_{i+1}, h),\,
                          \mathrm{slerp}(s_i, s_{i+1}, h),\, 2h(1-h)\big),

        s_i = q_i \exp\left(\frac{\Delta_{i} L_{i-1} - \Delta_{i-1} L_i}
                               {2(\Delta_{i-1} + \Delta_i)}\right),
        \qquad L_i = \log(q_i^{-1} q_{i+1}),\ \Delta_i = t_{i+1} - t_i.

    For uniform times this is Shoemake's
    ``s_i = q_i exp(-(log(q_i^{-1} q_{i+1}) + log(q_i^{-1} q_{i-1})) / 4)``;
    the weights generalise it to non-uniform times so that the angular
    velocity is continuous (C1) at every interior key, equal to
    ``2 (L_{i-1} + L_i) / (t_{i+1} - t_{i-1})`` in the body frame (a
    Catmull-Rom-like tangent). The end keys use ``s = q``. Keys are first
    put into one hemisphere (each negated if its dot product with the
    previous one is negative) so that every segment takes the short arc.

    Parameters
    ----------
    keyframes : array_like, shape (n, 4)
        Key quaternions ``(w, x, y, z)``, ``n >= 2`` (normalised here).
    times : array_like, shape (n,)
        Strictly increasing key times (s).
    t_query : array_like, shape (...)
        Query times in ``[times[0], times[-1]]``.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions; at a key time the key (up to sign).

    Raises
    ------
    ValueError
        If shapes are wrong, ``times`` is not increasing, or a query time is
        outside the key range.

    See Also
    --------
    slerp, quat_exp, quat_log
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> from animlib.rotations import quat_from_axis_angle
    >>> keys = quat_from_axis_angle([0.0, 0.0, 1.0], [0.0, 0.5, 1.5])
    >>> q = quat_spline(keys, [0.0, 1.0, 2.0], [0.0, 1.0, 2.0])
    >>> bool(np.allclose(q, keys))
    True
    """
    keys = check_quat(keyframes, "keyframes")
    if keys.ndim != 2 or keys.shape[0] < 2:
        raise ValueError(f"Expected `keyframes` to have shape (n, 4) with n >= 2, got {keys.shape}")
    n = keys.shape[0]
    times = check_array(times, "times", shape=(n,))
    dt = np.diff(times)
    if not np.all(dt > 0):
        raise ValueError("Expected `times` to be strictly increasing, got a non-increasing step")
    t_query = check_array(t_query, "t_query")
    if t_query.size and (t_query.min() < times[0] or t_query.max() > times[-1]):
        raise ValueError(
            f"Expected `t_query` in [{times[0]:g}, {times[-1]:g}], "
            f"got values in [{t_query.min():g}, {t_query.max():g}]")
    keys = _normalize(keys)
    # same hemisphere as the previous key (shortest arcs between keys)
    dots = np.sum(keys[1:] * keys[:-1], axis=-1)
    flips = np.concatenate([[1.0], np.cumprod(np.where(dots < 0, -1.0, 1.0))])
    keys = keys * flips[:, None]
    inner = _inner_quats(keys, dt)
    seg = np.clip(np.searchsorted(times, t_query, side="right") - 1, 0, n - 2)
    h = (t_query - times[seg]) / dt[seg]
    qa, qb = keys[seg], keys[seg + 1]
    sa, sb = inner[seg], inner[seg + 1]
    p = _slerp(qa, qb, h, False)
    s = _slerp(sa, sb, h, False)
    return _slerp(p, s, 2.0 * h * (1.0 - h), False)


def _inner_quats(keys, dt):
    """Shoemake's intermediate quaternions, generalised to non-uniform times."""
    conj = keys * np.array([1.0, -1.0, -1.0, -1.0])
    rel = _hamilton(conj[:-1], keys[1:])       # q_i^{-1} q_{i+1}
    axis, half = _log_axis_half_angle(rel)
    logs = half[:, None] * axis               # L_i = log(q_i^{-1} q_{i+1}), (n-1, 3)
    inner = keys.copy()
    if keys.shape[0] > 2:
        l_minus, l_plus = logs[:-1], logs[1:]
        d_minus, d_plus = dt[:-1, None], dt[1:, None]
        x = (d_plus * l_minus - d_minus * l_plus) / (2.0 * (d_minus + d_plus))
        inner[1:-1] = _hamilton(keys[1:-1], quat_exp(x))
    return inner


def quat_mean(quats, weights=None):
    r"""Weighted mean rotation by Markley's eigenvector method.

    The mean minimises the weighted sum of squared chordal distances
    ``sum_i w_i ||R(q) - R(q_i)||_F^2``; it is the eigenvector of the largest
    eigenvalue of

    .. math:: M = \sum_i w_i\, q_i q_i^T \quad (4 \times 4),

    which is blind to the sign of each ``q_i`` (Markley et al., 2007).

    Parameters
    ----------
    quats : array_like, shape (..., n, 4)
        Non-zero quaternions ``(w, x, y, z)`` (normalised here); leading
        dimensions are independent sets.
    weights : array_like, shape (..., n), optional
        Non-negative weights with a positive sum (default: all 1).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions with ``w >= 0``.

    Raises
    ------
    ValueError
        If shapes are wrong, a value is not finite, a quaternion is zero, or
        the weights are negative or sum to 0.

    See Also
    --------
    slerp
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> from animlib.rotations import quat_from_axis_angle, rotation_vector_from_quat
    >>> q = quat_from_axis_angle([0.0, 0.0, 1.0], [0.2, 0.4])
    >>> np.round(rotation_vector_from_quat(quat_mean(q)), 12) + 0.0
    array([0. , 0. , 0.3])
    """
    quats = check_quat(quats, "quats")
    if quats.ndim < 2 or quats.shape[-2] < 1:
        raise ValueError(f"Expected `quats` to have shape (..., n, 4) with n >= 1, got {quats.shape}")
    quats = _normalize(quats)
    if weights is None:
        weights = np.ones(quats.shape[:-1])
    else:
        weights = check_array(weights, "weights")
        try:
            weights = np.broadcast_to(weights, quats.shape[:-1])
        except ValueError:
            raise ValueError(
                f"Expected `weights` to have shape {quats.shape[:-1]}, got {weights.shape}") from None
        if np.any(weights < 0) or not np.all(np.sum(weights, axis=-1) > 0):
            raise ValueError("Expected `weights` to be non-negative with a positive sum")
    M = np.einsum("...n,...ni,...nj->...ij", weights, quats, quats)
    _, vectors = np.linalg.eigh(M)
    return _canonical(vectors[..., :, -1])
