r"""Axis-angle (轴线角), rotation vectors and the quaternion exp and log (chapter 3).

A rotation by ``theta`` about the unit axis ``n`` is the unit quaternion
``[cos(theta/2), sin(theta/2) n] = exp[0, (theta/2) n]``, the rotation vector
``theta n`` and, by Rodrigues' formula, a matrix. :func:`quat_exp` and
:func:`quat_log` are inverse to each other. The chapter has *one* quaternion
logarithm, :func:`_log_axis_half_angle` (``atan2`` of the vector and scalar
parts, never ``arccos``): :func:`quat_log`, :func:`rotation_vector_from_quat`,
:func:`axis_angle_from_quat`, the matrix versions and the squad tangents of
:func:`animlib.rotations.quat_spline` all use it. Angles are in radians;
quaternions ``(w, x, y, z)``, scalar first. The chapter notebook is
``course/03_rotations.ipynb``.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_array

from .matrices import _check_angle, check_rotation_matrix
from .quaternions import _canonical, _matrix_from_quat, _quat_from_matrix, check_quat

__all__ = [
    "quat_exp",
    "quat_log",
    "quat_from_axis_angle",
    "matrix_from_axis_angle",
    "quat_from_rotation_vector",
    "matrix_from_rotation_vector",
    "axis_angle_from_quat",
    "rotation_vector_from_quat",
    "axis_angle_from_matrix",
    "rotation_vector_from_matrix",
]


def quat_exp(v):
    r"""Quaternion exponential.

    .. math::

        \exp([s, v]) = e^{s} \left[\cos\lVert v \rVert,\;
        \frac{\sin\lVert v \rVert}{\lVert v \rVert}\, v\right]

    with ``sin|v|/|v| -> 1`` as ``v -> 0`` (evaluated with ``np.sinc``). A
    pure quaternion ``[0, (theta/2) n]`` with unit ``n`` maps to the rotation
    by ``theta`` about ``n``; `quat_log` is the inverse.

    Parameters
    ----------
    v : array_like, shape (..., 3) or (..., 4)
        Pure vectors ``v`` (scalar part 0) or quaternions ``(s, x, y, z)``.

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        If the last dimension is not 3 or 4 or a value is not finite.

    See Also
    --------
    quat_log, quat_from_rotation_vector
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(quat_exp([0.0, 0.0, np.pi / 4]), 12)
    array([0.70710678, 0.        , 0.        , 0.70710678])
    """
    v = check_array(v, "v")
    if v.ndim == 0 or v.shape[-1] not in (3, 4):
        raise ValueError(f"Expected `v` to have shape (..., 3) or (..., 4), got {v.shape}")
    if v.shape[-1] == 4:
        scale = np.exp(v[..., 0])
        vec = v[..., 1:]
    else:
        scale = None
        vec = v
    n = np.sqrt(vec[..., 0] ** 2 + vec[..., 1] ** 2 + vec[..., 2] ** 2)
    out = np.empty(v.shape[:-1] + (4,))
    out[..., 0] = np.cos(n)
    out[..., 1:] = vec * np.sinc(n / np.pi)[..., None]
    if scale is not None:
        out *= scale[..., None]
    return out


def quat_log(q):
    r"""Quaternion logarithm (principal branch).

    .. math::

        \log q = \left[\ln\lVert q \rVert,\;
        \operatorname{atan2}(\lVert v \rVert, s)\, \frac{v}{\lVert v \rVert}\right]

    Pure-quaternion convention: for a unit ``q = [cos(theta/2), sin(theta/2) n]``
    the result is ``(0, (theta/2) n)``, half the rotation vector. ``log(-q)``
    differs from ``log(q)`` (the principal branch has ``atan2`` in
    ``[0, pi]``). For ``v = 0`` the vector part is 0 if ``s > 0`` and
    ``(pi, 0, 0)`` (x-axis) if ``s < 0``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)``.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        ``exp(log q) = q``.

    Raises
    ------
    ValueError
        If the shape is not ``(..., 4)``, a value is not finite, or a
        quaternion is zero.

    See Also
    --------
    quat_exp, rotation_vector_from_quat
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(quat_log(quat_from_axis_angle([0.0, 0.0, 1.0], 1.0)), 12) + 0.0
    array([0. , 0. , 0. , 0.5])
    """
    q = check_quat(q)
    axis, half = _log_axis_half_angle(q)
    out = np.empty(q.shape)
    out[..., 0] = np.log(np.sqrt(np.sum(q * q, axis=-1)))
    out[..., 1:] = half[..., None] * axis
    return out


def _log_axis_half_angle(q):
    r"""The chapter's one quaternion log: ``log(q / |q|) = [0, half * axis]`` for ``q = [s, v]``.

    ``half = atan2(|v|, s)`` in ``[0, pi]`` (accurate near 0 and near pi, for
    any norm of ``q``) and ``axis = v / |v|``, the x-axis ``(1, 0, 0)`` where
    ``v = 0``: so ``-1`` has the log ``(pi, 0, 0)`` and ``1`` the log 0.
    ``half * axis`` is ``atan2(|v|, s) v / |v|``, which stays accurate for tiny
    ``|v|`` (no ``0/0`` and no Taylor branch needed; ``|v|`` by ``hypot``, so
    even ``|v| = 1e-200`` keeps its digits). Validated, non-zero input.
    """
    v = q[..., 1:]
    nv = np.hypot(np.hypot(v[..., 0], v[..., 1]), v[..., 2])      # |v| without underflow
    half = np.arctan2(nv, q[..., 0])
    zero = nv == 0
    axis = v / np.where(zero, 1.0, nv)[..., None]
    axis[..., 0] = np.where(zero, 1.0, axis[..., 0])
    return axis, half


def _check_axis(axis):
    axis = check_array(axis, "axis", shape=(..., 3))
    n = np.sqrt(axis[..., 0] ** 2 + axis[..., 1] ** 2 + axis[..., 2] ** 2)
    if axis.size and not np.all(n > 0):
        raise ValueError("Expected `axis` to be non-zero vectors, got a zero vector")
    return axis / n[..., None]


def quat_from_axis_angle(axis, angle):
    r"""Unit quaternions of axis-angle rotations (轴线角).

    .. math:: q = \left[\cos\frac{\theta}{2},\; \sin\frac{\theta}{2}\, \hat a\right],
              \qquad \hat a = a / \lVert a \rVert

    Rotating by ``-theta`` about ``a`` is the same as by ``theta`` about ``-a``.

    Parameters
    ----------
    axis : array_like, shape (..., 3)
        Rotation axes, normalised here (they must be non-zero).
    angle : array_like, shape (...)
        Angles in radians; broadcasts with the batch dimensions of ``axis``.

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        If ``axis`` has the wrong shape or is zero, or a value is not finite.

    See Also
    --------
    axis_angle_from_quat, matrix_from_axis_angle
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(quat_from_axis_angle([0.0, 0.0, 2.0], np.pi), 12) + 0.0
    array([0., 0., 0., 1.])
    """
    axis = _check_axis(axis)
    angle = _check_angle(angle)
    half = 0.5 * angle
    shape = np.broadcast_shapes(axis.shape[:-1], angle.shape)
    out = np.empty(shape + (4,))
    out[..., 0] = np.cos(half)
    out[..., 1:] = axis * np.sin(half)[..., None]
    return out


def matrix_from_axis_angle(axis, angle):
    r"""Rotation matrices of axis-angle rotations (Rodrigues' formula).

    .. math:: R = I + \sin\theta\, K + (1 - \cos\theta)\, K^2, \qquad
              K = [\hat a]_\times

    evaluated through the quaternion of `quat_from_axis_angle` (same result,
    no cancellation in ``1 - cos(theta)`` for small angles).

    Parameters
    ----------
    axis : array_like, shape (..., 3)
        Rotation axes, normalised here (non-zero).
    angle : array_like, shape (...)
        Angles in radians; broadcasts with the batch dimensions of ``axis``.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Raises
    ------
    ValueError
        If ``axis`` has the wrong shape or is zero, or a value is not finite.

    See Also
    --------
    axis_angle_from_matrix, quat_from_axis_angle
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> from animlib.rotations import rotation_matrix_x
    >>> bool(np.allclose(matrix_from_axis_angle([1.0, 0.0, 0.0], 0.4), rotation_matrix_x(0.4)))
    True
    """
    return _matrix_from_quat(quat_from_axis_angle(axis, angle))


def quat_from_rotation_vector(rotvec):
    r"""Unit quaternions of rotation vectors ``rotvec = theta * axis``.

    .. math:: q = \exp\left[0, \tfrac{1}{2}\,\mathrm{rotvec}\right]
              = \left[\cos\frac{\theta}{2},\;
                \frac{\sin(\theta/2)}{\theta}\, \mathrm{rotvec}\right],
              \qquad \theta = \lVert \mathrm{rotvec} \rVert

    Stable for tiny angles (``sin(theta/2)/theta -> 1/2``).

    Parameters
    ----------
    rotvec : array_like, shape (..., 3)
        Rotation vectors in radians.

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        If the shape is not ``(..., 3)`` or a value is not finite.

    See Also
    --------
    rotation_vector_from_quat, quat_exp
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(quat_from_rotation_vector([0.0, np.pi / 2, 0.0]), 12) + 0.0
    array([0.70710678, 0.        , 0.70710678, 0.        ])
    """
    rotvec = check_array(rotvec, "rotvec", shape=(..., 3))
    return quat_exp(0.5 * rotvec)


def matrix_from_rotation_vector(rotvec):
    r"""Rotation matrices of rotation vectors ``rotvec = theta * axis``.

    .. math:: R = \exp([\mathrm{rotvec}]_\times)
              = I + \frac{\sin\theta}{\theta} K + \frac{1 - \cos\theta}{\theta^2} K^2,
              \qquad K = [\mathrm{rotvec}]_\times

    evaluated through `quat_from_rotation_vector` (stable for tiny angles).

    Parameters
    ----------
    rotvec : array_like, shape (..., 3)
        Rotation vectors in radians.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Raises
    ------
    ValueError
        If the shape is not ``(..., 3)`` or a value is not finite.

    See Also
    --------
    rotation_vector_from_matrix
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> from animlib.rotations import rotation_matrix_z
    >>> bool(np.allclose(matrix_from_rotation_vector([0.0, 0.0, 0.3]), rotation_matrix_z(0.3)))
    True
    """
    return _matrix_from_quat(quat_from_rotation_vector(rotvec))


def axis_angle_from_quat(q):
    r"""Axis and angle of quaternions.

    With the canonical sign ``w >= 0``:

    .. math:: \theta = 2 \operatorname{atan2}(\lVert v \rVert, w) \in [0, \pi],
              \qquad \hat a = v / \lVert v \rVert

    (``atan2`` rather than ``arccos(w)``, accurate near 0 and near pi).
    For the identity (zero angle) the axis is the x-axis ``(1, 0, 0)``. At an
    angle of exactly pi, ``axis`` and ``-axis`` are the same rotation.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)`` (any norm: the result depends on the direction only).

    Returns
    -------
    axis : numpy.ndarray, shape (..., 3)
        Unit axes.
    angle : numpy.ndarray, shape (...)
        Angles in ``[0, pi]`` (radians).

    Raises
    ------
    ValueError
        If the shape is not ``(..., 4)``, a value is not finite, or a
        quaternion is zero.

    See Also
    --------
    quat_from_axis_angle, rotation_vector_from_quat
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> axis, angle = axis_angle_from_quat([0.0, 0.0, 0.0, 1.0])
    >>> axis, round(float(angle), 12)
    (array([0., 0., 1.]), 3.14159265359)
    """
    q = check_quat(q)
    axis, half = _log_axis_half_angle(_canonical(q))
    return axis, 2.0 * half


def rotation_vector_from_quat(q):
    r"""Rotation vectors ``theta * axis`` of quaternions, ``theta`` in ``[0, pi]``.

    .. math:: \mathrm{rotvec} = 2 \log q = \frac{2 \operatorname{atan2}(\lVert v \rVert, w)}
              {\lVert v \rVert}\, v \quad (w \ge 0)

    the vector part of `quat_log` of the canonical ``q`` (``w >= 0``), doubled;
    the same as SciPy's ``Rotation.as_rotvec``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)`` (any norm: the result depends on the direction only).

    Returns
    -------
    numpy.ndarray, shape (..., 3)

    Raises
    ------
    ValueError
        If the shape is not ``(..., 4)``, a value is not finite, or a
        quaternion is zero.

    See Also
    --------
    quat_from_rotation_vector, quat_log
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(rotation_vector_from_quat(quat_from_rotation_vector([0.1, 0.2, 0.3])), 12)
    array([0.1, 0.2, 0.3])
    """
    q = check_quat(q)
    return _rotation_vector(q)


def _rotation_vector(q):
    """``2 log q`` of the canonical ``q`` on validated arrays."""
    axis, half = _log_axis_half_angle(_canonical(q))
    return (2.0 * half)[..., None] * axis


def axis_angle_from_matrix(R):
    r"""Axis and angle of rotation matrices, stable near 0 and near pi.

    Computed as `axis_angle_from_quat` of Shepperd's `quat_from_matrix`;
    unlike ``theta = arccos((tr R - 1) / 2)`` this is accurate near 0 and pi,
    and the axis near pi does not come from the vanishing ``R - R^T``:

    .. math:: \theta = 2 \operatorname{atan2}(\lVert v \rVert, w), \qquad
              \hat a = v / \lVert v \rVert, \qquad (w, v) = \mathrm{shepperd}(R)

    For the identity the axis is the x-axis ``(1, 0, 0)``.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (checked with `check_rotation_matrix`).

    Returns
    -------
    axis : numpy.ndarray, shape (..., 3)
        Unit axes.
    angle : numpy.ndarray, shape (...)
        Angles in ``[0, pi]`` (radians).

    Raises
    ------
    ValueError
        If ``R`` is not a rotation matrix.

    See Also
    --------
    matrix_from_axis_angle, quat_from_matrix
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> from animlib.rotations import rotation_matrix_y
    >>> axis, angle = axis_angle_from_matrix(rotation_matrix_y(0.5))
    >>> np.round(axis, 12) + 0.0, round(float(angle), 12)
    (array([0., 1., 0.]), 0.5)
    """
    R = check_rotation_matrix(R)
    axis, half = _log_axis_half_angle(_quat_from_matrix(R))
    return axis, 2.0 * half


def rotation_vector_from_matrix(R):
    r"""Rotation vectors ``theta * axis`` (``theta`` in ``[0, pi]``) of rotation matrices.

    .. math:: \mathrm{rotvec} = \log(R)^\vee = 2 \log(\mathrm{shepperd}(R))

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (checked with `check_rotation_matrix`).

    Returns
    -------
    numpy.ndarray, shape (..., 3)

    Raises
    ------
    ValueError
        If ``R`` is not a rotation matrix.

    See Also
    --------
    matrix_from_rotation_vector
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> from animlib.rotations import rotation_matrix_z
    >>> np.round(rotation_vector_from_matrix(rotation_matrix_z(0.25)), 12) + 0.0
    array([0.  , 0.  , 0.25])
    """
    R = check_rotation_matrix(R)
    return _rotation_vector(_quat_from_matrix(R))
