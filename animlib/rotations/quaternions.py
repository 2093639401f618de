r"""Quaternions (四元数): the algebra, rotating vectors and the matrix conversions (chapter 3).

A quaternion ``q = [s, v] = (s, x, y, z)`` is stored scalar-first as
``(w, x, y, z)`` and multiplied with the Hamilton product; a unit quaternion
``[cos(theta/2), sin(theta/2) n]`` is the rotation by ``theta`` about ``n``,
and ``q`` and ``-q`` are the same rotation (the double cover). This module
holds the sheet's product, conjugate and inverse, ``v' = q v q^{-1}``, the
matrix ``M^q`` and Shepperd's inverse of it (the sheet's trace formula fails
near 180 degrees), and the angle between two rotations.

Each public function evaluates its formula right there (or in the private
helper just below it) on whole arrays; batches of more than
``_kernels.BLOCK`` items go to the component-wise kernels of
:mod:`animlib.rotations._kernels` instead (same formula, faster). The chapter
notebook is ``course/03_rotations.ipynb``.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_array

from . import _kernels
from .matrices import _index, check_rotation_matrix

__all__ = [
    "QUAT_IDENTITY",
    "check_quat",
    "quat_multiply",
    "quat_conjugate",
    "quat_inverse",
    "quat_normalize",
    "quat_rotate",
    "matrix_from_quat",
    "quat_from_matrix",
    "rotation_angle",
]


#: The identity rotation as a quaternion ``(w, x, y, z) = (1, 0, 0, 0)`` (read-only).
QUAT_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
QUAT_IDENTITY.flags.writeable = False


def check_quat(q, name="q"):
    r"""Check quaternions and return them as a float array.

    A quaternion (四元数) ``q = (s, x, y, z) = [s, v]`` is stored scalar-first
    as ``(w, x, y, z)``. Any non-zero ``q`` describes the rotation of
    ``q / |q|``; ``q`` and ``-q`` are the same rotation.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions ``(w, x, y, z)``.
    name : str, optional
        Argument name used in error messages.

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        If the shape is not ``(..., 4)``, a value is not finite, or a
        quaternion is zero (its squared norm is 0, possibly by underflow).
    TypeError
        If ``q`` is not numeric.

    See Also
    --------
    check_rotation_matrix : the matrix check.
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> check_quat([1.0, 0.0, 0.0, 0.0])
    array([1., 0., 0., 0.])
    >>> check_quat(np.zeros(4))
    Traceback (most recent call last):
        ...
    ValueError: Expected `q` to have non-zero norm, got a zero quaternion at batch index ()
    """
    q = check_array(q, name, shape=(..., 4))
    n2 = np.einsum("...i,...i->...", q, q)
    if q.size and not np.all(n2 > 0):
        index = _index(np.argmin(n2), n2.shape)
        raise ValueError(
            f"Expected `{name}` to have non-zero norm, got a zero quaternion at batch index {index}")
    return q


def _with_quat_check(func, q, name, *args):
    """Run ``func(q, *args)``; if a kernel met a zero quaternion, raise check_quat's error."""
    try:
        return func(q, *args)
    except _kernels._ZeroNorm:
        check_quat(q, name)
        raise ValueError(f"Expected `{name}` to have non-zero norm, got a zero quaternion") from None


def _norm4(q):
    return np.sqrt(q[..., 0] ** 2 + q[..., 1] ** 2 + q[..., 2] ** 2 + q[..., 3] ** 2)


def _normalize(q):
    return q / _norm4(q)[..., None]


def _canonical(q):
    """Flip quaternions with w < 0 (w >= 0 representative of the double cover)."""
    return np.where(q[..., :1] < 0, -q, q)


def quat_multiply(q1, q2):
    r"""Hamilton product of quaternions, the sheet's formula.

    .. math:: [s_1, v_1][s_2, v_2] = [s_1 s_2 - v_1 \cdot v_2,\;
              s_1 v_2 + s_2 v_1 + v_1 \times v_2]

    The product is associative but not commutative. As rotations, ``q1 q2``
    applies ``q2`` first, then ``q1`` (like ``R1 @ R2``).

    Parameters
    ----------
    q1, q2 : array_like, shape (..., 4)
        Quaternions ``(w, x, y, z)``, not necessarily unit; batch
        dimensions broadcast.

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        If a shape is not ``(..., 4)``, a value is not finite, or a
        quaternion is zero.

    See Also
    --------
    quat_conjugate, quat_inverse, compose_rotations
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> quat_multiply([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0])  # i j = k
    array([0., 0., 0., 1.])
    >>> quat_multiply([0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 0.0])  # j i = -k
    array([ 0.,  0.,  0., -1.])
    """
    q1 = check_quat(q1, "q1")
    q2 = check_quat(q2, "q2")
    return _hamilton(q1, q2)


def _hamilton(p, q):
    """The sheet's product ``[s1 s2 - v1 . v2, s1 v2 + s2 v1 + v1 x v2]`` on validated arrays."""
    if _kernels.is_large(p.shape[:-1], q.shape[:-1]):
        return _kernels.qmul(p, q)
    s1, v1 = p[..., :1], p[..., 1:]
    s2, v2 = q[..., :1], q[..., 1:]
    return np.concatenate([s1 * s2 - np.sum(v1 * v2, axis=-1, keepdims=True),
                           s1 * v2 + s2 * v1 + np.cross(v1, v2)], axis=-1)


def quat_conjugate(q):
    r"""Quaternion conjugate.

    .. math:: q^* = [s, -v]

    For a unit quaternion the conjugate is the inverse rotation.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions ``(w, x, y, z)`` (a zero quaternion is allowed here).

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        If the shape is not ``(..., 4)`` or a value is not finite.

    See Also
    --------
    quat_inverse
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> quat_conjugate([1.0, 2.0, 3.0, 4.0])
    array([ 1., -2., -3., -4.])
    """
    q = check_array(q, "q", shape=(..., 4))
    out = -q
    out[..., 0] = q[..., 0]
    return out


def quat_inverse(q):
    r"""Quaternion inverse.

    .. math:: q^{-1} = \frac{q^*}{\lVert q \rVert^2}, \qquad q\, q^{-1} = [1, 0].

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)``.

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        If the shape is not ``(..., 4)``, a value is not finite, or a
        quaternion is zero.

    See Also
    --------
    quat_conjugate, quat_multiply
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> quat_inverse([0.0, 0.0, 0.0, 2.0])
    array([ 0. ,  0. ,  0. , -0.5])
    """
    q = check_quat(q)
    out = -q
    out[..., 0] = q[..., 0]
    return out / (_norm4(q) ** 2)[..., None]


def quat_normalize(q):
    r"""Unit quaternions.

    .. math:: \hat q = \frac{q}{\lVert q \rVert}, \qquad
              \lVert q \rVert = \sqrt{s^2 + x^2 + y^2 + z^2}.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)``.

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        If the shape is not ``(..., 4)``, a value is not finite, or a
        quaternion is zero.

    See Also
    --------
    check_quat
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> quat_normalize([0.0, 3.0, 0.0, 4.0])
    array([0. , 0.6, 0. , 0.8])
    """
    q = check_quat(q)
    return _normalize(q)


def quat_rotate(q, v):
    r"""Rotate vectors by quaternions, the sheet's ``v' = q v q^{-1}``.

    The vector is the pure quaternion ``[0, v]``; the product's scalar part is
    always 0. Evaluated without forming the products, for ``q = [s, u]``:

    .. math::

        v' = \operatorname{Rot}_q(v) = q\,[0, v]\,q^{-1}
           = v + s\, t + u \times t, \qquad
        t = \frac{2\, u \times v}{\lVert q \rVert^2}.

    ``q`` need not be unit length: its scale cancels in ``q v q^{-1}``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)``.
    v : array_like, shape (..., 3)
        Vectors; batch dimensions broadcast with those of ``q``.

    Returns
    -------
    numpy.ndarray, shape (..., 3)

    Raises
    ------
    ValueError
        If a shape is wrong, a value is not finite, or a quaternion is zero.

    See Also
    --------
    matrix_from_quat
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> from animlib.rotations import quat_from_axis_angle
    >>> q = quat_from_axis_angle([0.0, 0.0, 1.0], np.pi / 2)
    >>> np.round(quat_rotate(q, [1.0, 0.0, 0.0]), 12) + 0.0
    array([0., 1., 0.])
    """
    q = check_array(q, "q", shape=(..., 4))
    v = check_array(v, "v", shape=(..., 3))
    return _with_quat_check(_rotate, q, "q", v)


def _rotate(q, v):
    """``v + s t + u x t`` with ``t = 2 (u x v) / |q|^2`` for ``q = [s, u]``."""
    if _kernels.is_large(q.shape[:-1], v.shape[:-1]):
        return _kernels.qrotate(q, v)
    s, u = q[..., :1], q[..., 1:]
    n2 = np.sum(q * q, axis=-1, keepdims=True)
    _kernels.require_nonzero(n2)
    t = 2.0 * np.cross(u, v) / n2
    return v + s * t + np.cross(u, t)


def matrix_from_quat(q):
    r"""Rotation matrices of quaternions, the sheet's ``M^q``.

    For a unit ``q = (q_w, q_x, q_y, q_z)``:

    .. math::

        M^q = \begin{pmatrix}
        1 - 2(q_y^2 + q_z^2) & 2(q_x q_y - q_w q_z) & 2(q_x q_z + q_w q_y) \\
        2(q_x q_y + q_w q_z) & 1 - 2(q_x^2 + q_z^2) & 2(q_y q_z - q_w q_x) \\
        2(q_x q_z - q_w q_y) & 2(q_y q_z + q_w q_x) & 1 - 2(q_x^2 + q_y^2)
        \end{pmatrix}

    Non-unit quaternions are normalised first (the factor 2 becomes
    ``2 / |q|^2``). ``q`` and ``-q`` give the same matrix. The sheet's 4x4
    homogeneous form adds a last row and column ``(0, 0, 0, 1)``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)``.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Raises
    ------
    ValueError
        If the shape is not ``(..., 4)``, a value is not finite, or a
        quaternion is zero.

    See Also
    --------
    quat_from_matrix, quat_rotate
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(matrix_from_quat([0.0, 0.0, 0.0, 2.0]), 12) + 0.0  # 180 deg about z
    array([[-1.,  0.,  0.],
           [ 0., -1.,  0.],
           [ 0.,  0.,  1.]])
    """
    q = check_array(q, "q", shape=(..., 4))
    return _with_quat_check(_matrix_from_quat, q, "q")


def _matrix_from_quat(q):
    """The sheet's ``M^q`` with ``2 / |q|^2`` in place of 2, on validated arrays."""
    if _kernels.is_large(q.shape[:-1]):
        return _kernels.matrix_from_quat(q)
    n2 = np.sum(q * q, axis=-1)
    _kernels.require_nonzero(n2)
    w, x, y, z = np.moveaxis(q, -1, 0)
    s = 2.0 / n2
    return np.stack([
        np.stack([1.0 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)], axis=-1),
        np.stack([s * (x * y + w * z), 1.0 - s * (x * x + z * z), s * (y * z - w * x)], axis=-1),
        np.stack([s * (x * z - w * y), s * (y * z + w * x), 1.0 - s * (x * x + y * y)], axis=-1),
    ], axis=-2)


def quat_from_matrix(R):
    r"""Unit quaternions of rotation matrices by Shepperd's method.

    From ``M^q`` (see `matrix_from_quat`) the symmetric matrix
    ``K = 4 q q^T`` has the entries

    .. math::

        4q_w^2 = 1 + m_{00} + m_{11} + m_{22},\quad
        4q_x^2 = 1 + m_{00} - m_{11} - m_{22},\ \ldots \\
        4q_w q_x = m_{21} - m_{12},\quad
        4q_w q_y = m_{02} - m_{20},\quad
        4q_w q_z = m_{10} - m_{01},\quad
        4q_x q_y = m_{01} + m_{10},\ \ldots

    The row of ``K`` with the largest diagonal entry is ``4 q_c q`` with
    ``|q_c| >= 1/2``, so normalising it never divides by a small number.

    Erratum of the sheet: its formula ``q_w = sqrt(tr M^q) / 2`` (with the
    4x4 trace, ``1 + tr R``) followed by ``q_x = (m_21 - m_12) / (4 q_w)``
    divides by ``q_w = cos(theta/2) -> 0`` and loses all accuracy for
    rotations near 180 degrees (and fails at exactly 180 degrees). Shepperd's
    branch on the largest of ``q_w, q_x, q_y, q_z`` is robust everywhere.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (checked with `check_rotation_matrix`).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions ``(w, x, y, z)``, canonical sign ``w >= 0``.

    Raises
    ------
    ValueError
        If ``R`` is not a rotation matrix.

    See Also
    --------
    matrix_from_quat, axis_angle_from_matrix
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(quat_from_matrix(np.diag([1.0, -1.0, -1.0])), 12) + 0.0  # 180 deg about x
    array([0., 1., 0., 0.])
    """
    R = check_rotation_matrix(R)
    return _quat_from_matrix(R)


def _quat_from_matrix(R):
    """Shepperd: the row of ``K = 4 q q^T`` with the largest diagonal entry, normalised, ``w >= 0``."""
    if _kernels.is_large(R.shape[:-2]):
        return _kernels.quat_from_matrix(R)
    m00, m01, m02 = R[..., 0, 0], R[..., 0, 1], R[..., 0, 2]
    m10, m11, m12 = R[..., 1, 0], R[..., 1, 1], R[..., 1, 2]
    m20, m21, m22 = R[..., 2, 0], R[..., 2, 1], R[..., 2, 2]
    K = np.stack([
        np.stack([1.0 + m00 + m11 + m22, m21 - m12, m02 - m20, m10 - m01], axis=-1),
        np.stack([m21 - m12, 1.0 + m00 - m11 - m22, m01 + m10, m02 + m20], axis=-1),
        np.stack([m02 - m20, m01 + m10, 1.0 - m00 + m11 - m22, m12 + m21], axis=-1),
        np.stack([m10 - m01, m02 + m20, m12 + m21, 1.0 - m00 - m11 + m22], axis=-1),
    ], axis=-2)
    best = np.argmax(np.diagonal(K, axis1=-2, axis2=-1), axis=-1)      # |q_best| >= 1/2
    row = np.take_along_axis(K, best[..., None, None], axis=-2)[..., 0, :]  # 4 q_best q
    return _canonical(_normalize(row))


def rotation_angle(q0, q1):
    r"""Angle of the relative rotation between quaternions (geodesic distance on SO(3)).

    .. math:: \theta = 2 \operatorname{atan2}\left(\lVert v_r \rVert, |s_r|\right)
              \in [0, \pi], \qquad [s_r, v_r] = q_0^{*} q_1

    Sign-blind (``q`` and ``-q`` give the same angle); inputs need not be
    unit.

    Parameters
    ----------
    q0, q1 : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)``; batch dimensions broadcast.

    Returns
    -------
    numpy.ndarray, shape (...)
        Angles in radians.

    Raises
    ------
    ValueError
        If a shape is wrong, a value is not finite or a quaternion is zero.

    See Also
    --------
    slerp
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> from animlib.rotations import quat_from_axis_angle
    >>> q1 = quat_from_axis_angle([0.0, 1.0, 0.0], 0.75)
    >>> round(float(rotation_angle(QUAT_IDENTITY, q1)), 12)
    0.75
    >>> round(float(rotation_angle(QUAT_IDENTITY, -q1)), 12)  # sign-blind
    0.75
    """
    q0 = check_quat(q0, "q0")
    q1 = check_quat(q1, "q1")
    conj = q0 * np.array([1.0, -1.0, -1.0, -1.0])
    rel = _hamilton(conj, q1)
    nv = np.sqrt(rel[..., 1] ** 2 + rel[..., 2] ** 2 + rel[..., 3] ** 2)
    return 2.0 * np.arctan2(nv, np.abs(rel[..., 0]))
