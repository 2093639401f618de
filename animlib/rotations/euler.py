r"""Fixed angles (定角), Euler angles (欧拉角) and gimbal lock (万向节死锁) (chapter 3).

``order="xyz"`` lists the axes *in the order the rotations are applied*, and
``angles[..., i]`` is the angle (rad) of the i-th applied rotation. Fixed
angles turn about the global (world) axes, ``R = R_k(c) R_j(b) R_i(a)``;
Euler angles about the body's local axes, ``R = R_i(a) R_j(b) R_k(c)``. Euler
order ``"xyz"`` equals fixed order ``"zyx"`` with the angles reversed (the
sheet's "reverse ordering"). All 12 orders are accepted (6 Tait-Bryan, 6
proper). The inverse conversions use ``arctan2`` only and define the angles
at gimbal lock; :func:`gimbal_lock_distance` and :func:`locked_combination`
measure and name the lost degree of freedom. The chapter notebook is
``course/03_rotations.ipynb``.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_array

from . import _kernels
from ._kernels import AXIS_INDEX, parity
from .matrices import _axis_matrix, check_rotation_matrix
from .quaternions import _canonical, _hamilton

__all__ = [
    "AXIS_ORDERS",
    "matrix_from_fixed_angles",
    "fixed_angles_from_matrix",
    "matrix_from_euler_angles",
    "euler_angles_from_matrix",
    "quat_from_fixed_angles",
    "quat_from_euler_angles",
    "gimbal_lock_distance",
    "locked_combination",
]


#: The 12 valid axis orders: 6 Tait-Bryan and 6 proper (symmetric) ones.
AXIS_ORDERS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx",
               "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")


# Below this value of |cos(middle)| (Tait-Bryan) or |sin(middle)| (proper)
# an angle triple is treated as exactly locked by the *_from_matrix functions.
_LOCK_TOLERANCE = 1e-14


def _check_order(order):
    if not isinstance(order, str):
        raise TypeError(f"Expected `order` to be a string such as 'xyz', got {type(order).__name__}")
    if order not in AXIS_ORDERS:
        raise ValueError(
            f"Expected `order` to be one of the 12 axis orders {AXIS_ORDERS} "
            f"(lower case, no axis repeated twice in a row), got {order!r}")
    return order


def _check_kind(kind):
    if kind not in ("euler", "fixed"):
        raise ValueError(f"Expected `kind` to be 'euler' or 'fixed', got {kind!r}")
    return kind


def _wrap(angle):
    """Wrap angles to [-pi, pi)."""
    return np.where((angle >= -np.pi) & (angle < np.pi), angle,
                    np.mod(angle + np.pi, 2 * np.pi) - np.pi)


def matrix_from_fixed_angles(angles, order="xyz"):
    r"""Rotation matrix from fixed angles (定角, rotations about the global axes).

    For ``order = "ijk"`` and ``angles = (a, b, c)`` the body turns by ``a``
    about the world axis ``i``, then by ``b`` about the world axis ``j``, then
    by ``c`` about the world axis ``k``; each later rotation multiplies from
    the left:

    .. math:: R = R_k(c)\, R_j(b)\, R_i(a).

    ``order`` lists the axes in the order the rotations are applied and
    ``angles[..., i]`` is the angle of the i-th applied rotation; all 12
    orders are accepted: the 6 Tait-Bryan orders (``"xyz"``, ``"xzy"``,
    ``"yxz"``, ``"yzx"``, ``"zxy"``, ``"zyx"``) and the 6 proper ones
    (``"xyx"``, ``"xzx"``, ``"yxy"``, ``"yzy"``, ``"zxz"``, ``"zyz"``).
    Fixed order ``"ijk"`` equals Euler order ``"kji"`` with the angles
    reversed (the sheet's "reverse ordering"). SciPy calls these extrinsic
    angles (``Rotation.from_euler("xyz", ...)``, lower case).

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in radians, in application order.
    order : str, optional
        Axis order, default ``"xyz"``.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Raises
    ------
    ValueError
        If ``order`` is not one of the 12 orders, or ``angles`` has the
        wrong shape or non-finite values.
    TypeError
        If ``order`` is not a string.

    See Also
    --------
    fixed_angles_from_matrix, matrix_from_euler_angles, quat_from_fixed_angles
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> R = matrix_from_fixed_angles([0.1, 0.2, 0.3], "xyz")
    >>> from animlib.rotations import rotation_matrix_x, rotation_matrix_y, rotation_matrix_z
    >>> Rx, Ry, Rz = rotation_matrix_x(0.1), rotation_matrix_y(0.2), rotation_matrix_z(0.3)
    >>> bool(np.allclose(R, Rz @ Ry @ Rx))
    True
    """
    order = _check_order(order)
    angles = check_array(angles, "angles", shape=(..., 3))
    return _matrix_from_fixed(angles, order)


def _matrix_from_fixed(angles, order):
    """``R_k(c) R_j(b) R_i(a)`` for ``order = "ijk"`` and validated ``angles = (a, b, c)``."""
    if _kernels.is_large(angles.shape[:-1]):
        return _kernels.matrix_from_fixed(angles, order)   # the product multiplied out
    i, j, k = (AXIS_INDEX[ch] for ch in order)
    return (_axis_matrix(angles[..., 2], k) @ _axis_matrix(angles[..., 1], j)
            @ _axis_matrix(angles[..., 0], i))


def fixed_angles_from_matrix(R, order="xyz"):
    r"""Fixed angles (global axes) of rotation matrices; inverse of `matrix_from_fixed_angles`.

    For Tait-Bryan orders, with the reference order ``"xyz"``
    (``R = R_z(c) R_y(b) R_x(a)``):

    .. math::

        b = \operatorname{atan2}\!\left(-r_{20}, \sqrt{r_{21}^2 + r_{22}^2}\right),\quad
        a = \operatorname{atan2}(r_{21}, r_{22}),\quad
        c - a = \operatorname{atan2}(r_{12} - r_{01},\, r_{11} + r_{02})

    (for ``b >= 0``; ``a + c`` from ``(-(r_{12} + r_{01}), r_{11} - r_{02})``
    for ``b < 0``). The combined angle comes from entries scaled by
    ``1 +- sin b``, which stay large at lock, so it is accurate where ``a``
    and ``c`` separately are not. Other orders relabel the axes (an odd
    permutation negates the angles); proper orders use the analogous
    formulas of ``R_x(c) R_y(b) R_x(a)``. Only ``arctan2`` is used, never
    ``arcsin``/``arccos``.

    At gimbal lock (万向节死锁) the first and third rotation axes coincide
    and only one combination of the first and third angle is determined
    (see `locked_combination`). The result is then defined as: third angle
    ``0`` and the whole combined angle in the first. "Locked" means that
    ``|cos b|`` (Tait-Bryan) or ``|sin b|`` (proper) of the matrix is at most
    1e-14, which catches every numerically exact lock; the matrix rebuilt
    from the angles then differs from ``R`` by at most about 2e-14. Closer
    to lock the split between first and third angle is ill-conditioned
    (only their combination is accurate), but the angles still rebuild
    ``R`` to machine precision. No warning is issued.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (checked with `check_rotation_matrix`).
    order : str, optional
        Axis order in application order, default ``"xyz"`` (12 orders).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Angles in radians: first and third in ``[-pi, pi)``; the middle one in
        ``[-pi/2, pi/2]`` (Tait-Bryan) or ``[0, pi]`` (proper orders).

    Raises
    ------
    ValueError
        If ``R`` is not a rotation matrix or ``order`` is not valid.

    See Also
    --------
    matrix_from_fixed_angles, euler_angles_from_matrix, locked_combination
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> R = matrix_from_fixed_angles([0.1, 0.2, 0.3], "zxz")
    >>> np.round(fixed_angles_from_matrix(R, "zxz"), 12)
    array([0.1, 0.2, 0.3])

    At lock the third angle is 0 and the first holds ``a - c`` here:

    >>> R = matrix_from_fixed_angles([0.5, np.pi / 2, 0.2], "xyz")
    >>> np.round(fixed_angles_from_matrix(R, "xyz"), 12) + 0.0
    array([0.3       , 1.57079633, 0.        ])
    """
    order = _check_order(order)
    R = check_rotation_matrix(R)
    return _fixed_from_matrix(R, order)


def _fixed_from_matrix(R, order, zero_first=False, reverse=False):
    """Inverse of _matrix_from_fixed; at lock the third (or, with zero_first, first) angle is 0.

    With ``reverse`` the angles are returned in reversed order.
    """
    return _kernels.blocked(_fixed_from_matrix_block, [R], [2], (3,), order=order, zero_first=zero_first,
                    reverse=reverse)


def _fixed_from_matrix_block(R, out, order, zero_first, reverse):
    """The formulas of `fixed_angles_from_matrix`, written into ``out`` (one block of a batch).

    Works on the reference order (xyz or xyx) of the relabelled matrix
    ``R'[m, n] = R[p_m, p_n]``; for an odd permutation the reference angles are
    the negated true angles.
    """
    i, j, k = (AXIS_INDEX[ch] for ch in order)
    proper = i == k
    if proper:
        k = 3 - i - j
    e = parity(i, j, k)
    r00, r01, r02 = R[..., i, i], R[..., i, j], R[..., i, k]
    r11, r12 = R[..., j, j], R[..., j, k]
    r20, r21, r22 = R[..., k, i], R[..., k, j], R[..., k, k]
    if not proper:
        # reference xyz: R' = Rz(c) Ry(b) Rx(a)
        cb = np.hypot(r21, r22)
        b_ref = np.arctan2(-r20, cb)
        a_ref = np.arctan2(r21, r22)
        # (1 + sin b)(cos, sin)(c - a) and (1 - sin b)(cos, sin)(a + c): well-conditioned at lock
        near = -r20 >= 0                      # b_ref in [0, pi/2]: use c - a, else a + c
        combo = np.arctan2(np.where(near, r12 - r01, -(r12 + r01)),
                           np.where(near, r11 + r02, r11 - r02))
        c_ref = np.where(near, a_ref + combo, combo - a_ref)
        combo_first = np.where(near, -combo, combo)   # first angle when the third is 0
        combo_third = combo                           # third angle when the first is 0
        locked = cb <= _LOCK_TOLERANCE
        b = e * b_ref
    else:
        # reference xyx: R' = Rx(c) Ry(b) Rx(a); for odd permutations take the
        # reference branch with b_ref <= 0 so that the true middle angle is >= 0
        sb = np.hypot(r01, r02)
        b = np.arctan2(sb, r00)
        a_ref = np.arctan2(e * r01, e * r02)
        # (1 + cos b)(cos, sin)(a + c) and (1 - cos b)(cos, sin)(c - a)
        near = r00 >= 0                       # b near 0: use a + c, else c - a
        combo = np.arctan2(np.where(near, r21 - r12, r21 + r12),
                           np.where(near, r11 + r22, r11 - r22))
        c_ref = np.where(near, combo - a_ref, a_ref + combo)
        combo_first = np.where(near, combo, -combo)
        combo_third = combo
        locked = sb <= _LOCK_TOLERANCE
    if zero_first:
        a_ref = np.where(locked, 0.0, a_ref)
        c_ref = np.where(locked, combo_third, c_ref)
    else:
        a_ref = np.where(locked, combo_first, a_ref)
        c_ref = np.where(locked, 0.0, c_ref)
    first, third = (2, 0) if reverse else (0, 2)
    out[..., first] = _wrap(e * a_ref)
    out[..., 1] = b
    out[..., third] = _wrap(e * c_ref)


def matrix_from_euler_angles(angles, order="xyz"):
    r"""Rotation matrix from Euler angles (欧拉角, rotations about the body's local axes).

    For ``order = "ijk"`` and ``angles = (a, b, c)`` the body turns by ``a``
    about its axis ``i``, then by ``b`` about its (already turned) axis ``j``,
    then by ``c`` about its newest axis ``k``; each later rotation multiplies
    from the right:

    .. math:: R = R_i(a)\, R_j(b)\, R_k(c).

    ``order`` lists the axes in the order the rotations are applied and
    ``angles[..., i]`` is the angle of the i-th applied rotation; all 12
    orders are accepted: the 6 Tait-Bryan orders (``"xyz"``, ``"xzy"``,
    ``"yxz"``, ``"yzx"``, ``"zxy"``, ``"zyx"``) and the 6 proper ones
    (``"xyx"``, ``"xzx"``, ``"yxy"``, ``"yzy"``, ``"zxz"``, ``"zyz"``).
    Euler order ``"ijk"`` equals fixed order ``"kji"`` with the angles
    reversed (the sheet's "reverse ordering"). SciPy calls these intrinsic
    angles (``Rotation.from_euler("XYZ", ...)``, upper case). The sheet's
    ``E(h, p, r) = R_z(r) R_x(p) R_y(h)`` is Euler order ``"zxy"`` with angles
    ``(r, p, h)`` (or fixed ``"yxz"`` with ``(h, p, r)``).

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in radians, in application order.
    order : str, optional
        Axis order, default ``"xyz"``.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Raises
    ------
    ValueError
        If ``order`` is not one of the 12 orders, or ``angles`` has the
        wrong shape or non-finite values.
    TypeError
        If ``order`` is not a string.

    See Also
    --------
    euler_angles_from_matrix, matrix_from_fixed_angles, quat_from_euler_angles
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> R = matrix_from_euler_angles([0.1, 0.2, 0.3], "xyz")
    >>> from animlib.rotations import rotation_matrix_x, rotation_matrix_y, rotation_matrix_z
    >>> Rx, Ry, Rz = rotation_matrix_x(0.1), rotation_matrix_y(0.2), rotation_matrix_z(0.3)
    >>> bool(np.allclose(R, Rx @ Ry @ Rz))
    True
    >>> bool(np.allclose(R, matrix_from_fixed_angles([0.3, 0.2, 0.1], "zyx")))
    True
    """
    order = _check_order(order)
    angles = check_array(angles, "angles", shape=(..., 3))
    return _matrix_from_fixed(angles[..., ::-1], order[::-1])


def euler_angles_from_matrix(R, order="xyz"):
    r"""Euler angles (local axes) of rotation matrices; inverse of `matrix_from_euler_angles`.

    Computed as the fixed angles of the reversed order (see
    `fixed_angles_from_matrix` for the formulas):
    Euler ``(a, b, c)`` in order ``"ijk"`` are fixed ``(c, b, a)`` in ``"kji"``.

    At gimbal lock (万向节死锁) the first and third rotation axes coincide
    and only one combination of the first and third angle is determined
    (see `locked_combination`). The result is then defined as: third angle
    ``0`` and the whole combined angle in the first. "Locked" means that
    ``|cos b|`` (Tait-Bryan) or ``|sin b|`` (proper) of the matrix is at most
    1e-14, which catches every numerically exact lock; the matrix rebuilt
    from the angles then differs from ``R`` by at most about 2e-14. Closer
    to lock the split between first and third angle is ill-conditioned
    (only their combination is accurate), but the angles still rebuild
    ``R`` to machine precision. No warning is issued.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (checked with `check_rotation_matrix`).
    order : str, optional
        Axis order in application order, default ``"xyz"`` (12 orders).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Angles in radians: first and third in ``[-pi, pi)``; the middle one in
        ``[-pi/2, pi/2]`` (Tait-Bryan) or ``[0, pi]`` (proper orders).

    Raises
    ------
    ValueError
        If ``R`` is not a rotation matrix or ``order`` is not valid.

    See Also
    --------
    matrix_from_euler_angles, fixed_angles_from_matrix, locked_combination
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> R = matrix_from_euler_angles([0.1, 0.2, 0.3], "xyz")
    >>> np.round(euler_angles_from_matrix(R, "xyz"), 12)
    array([0.1, 0.2, 0.3])

    The sheet's gimbal lock: at pitch pi/2 only ``r + h`` is determined.

    >>> E = matrix_from_euler_angles([0.2, np.pi / 2, 0.5], "zxy")   # (r, p, h)
    >>> np.round(euler_angles_from_matrix(E, "zxy"), 12) + 0.0
    array([0.7       , 1.57079633, 0.        ])
    """
    order = _check_order(order)
    R = check_rotation_matrix(R)
    return _fixed_from_matrix(R, order[::-1], zero_first=True, reverse=True)


def _quat_from_fixed(angles, order):
    i, j, k = (AXIS_INDEX[ch] for ch in order)
    half = 0.5 * angles
    c = np.cos(half)
    s = np.sin(half)
    shape = angles.shape[:-1] + (4,)
    qa = np.zeros(shape)
    qb = np.zeros(shape)
    qc = np.zeros(shape)
    qa[..., 0], qa[..., 1 + i] = c[..., 0], s[..., 0]
    qb[..., 0], qb[..., 1 + j] = c[..., 1], s[..., 1]
    qc[..., 0], qc[..., 1 + k] = c[..., 2], s[..., 2]
    return _canonical(_hamilton(qc, _hamilton(qb, qa)))


def quat_from_fixed_angles(angles, order="xyz"):
    r"""Unit quaternion of fixed angles (global axes), same convention as `matrix_from_fixed_angles`.

    .. math:: q = q_k(c)\, q_j(b)\, q_i(a), \qquad
              q_i(\theta) = [\cos(\theta/2),\ \sin(\theta/2)\, e_i].

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in radians, in application order.
    order : str, optional
        Axis order, default ``"xyz"`` (12 orders).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions ``(w, x, y, z)`` with ``w >= 0``.

    Raises
    ------
    ValueError
        If ``order`` or ``angles`` is not valid.

    See Also
    --------
    matrix_from_fixed_angles, quat_from_euler_angles
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> q = quat_from_fixed_angles([0.0, 0.0, np.pi / 2], "xyz")
    >>> np.round(q, 12)
    array([0.70710678, 0.        , 0.        , 0.70710678])
    """
    order = _check_order(order)
    angles = check_array(angles, "angles", shape=(..., 3))
    return _quat_from_fixed(angles, order)


def quat_from_euler_angles(angles, order="xyz"):
    r"""Unit quaternion of Euler angles (local axes), same convention as `matrix_from_euler_angles`.

    .. math:: q = q_i(a)\, q_j(b)\, q_k(c), \qquad
              q_i(\theta) = [\cos(\theta/2),\ \sin(\theta/2)\, e_i].

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in radians, in application order.
    order : str, optional
        Axis order, default ``"xyz"`` (12 orders).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions ``(w, x, y, z)`` with ``w >= 0``.

    Raises
    ------
    ValueError
        If ``order`` or ``angles`` is not valid.

    See Also
    --------
    matrix_from_euler_angles, quat_from_fixed_angles
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> q = quat_from_euler_angles([0.1, 0.2, 0.3], "xyz")
    >>> from animlib.rotations import matrix_from_quat
    >>> bool(np.allclose(matrix_from_quat(q), matrix_from_euler_angles([0.1, 0.2, 0.3], "xyz")))
    True
    """
    order = _check_order(order)
    angles = check_array(angles, "angles", shape=(..., 3))
    return _quat_from_fixed(angles[..., ::-1], order[::-1])


def gimbal_lock_distance(angles, order="xyz", kind="euler"):
    r"""Angular distance of the middle angle from gimbal lock.

    Gimbal lock (万向节死锁) happens when the middle rotation lines the third
    axis up with the first, so one degree of freedom is lost: at
    ``b = pi/2 + k pi`` for Tait-Bryan orders (``"xyz"``, ...) and at
    ``b = k pi`` for proper orders (``"xyx"``, ...). This returns the
    distance in radians from ``b = angles[..., 1]`` to the nearest lock value:

    .. math::

        d = \operatorname{atan2}(|\cos b|, |\sin b|) \ \text{(Tait-Bryan)}, \qquad
        d = \operatorname{atan2}(|\sin b|, |\cos b|) \ \text{(proper)},

    ``d`` in ``[0, pi/2]``, 0 exactly at lock. The smallest singular value
    of the Jacobian of ``R(angles)`` (as a 9-vector) is ``2 sin(d/2)``: it
    measures how much of the lost freedom is left. Fixed and Euler angles
    lock at the same middle angle, so ``kind`` (``"euler"`` or ``"fixed"``)
    is only checked.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angle triples in radians.
    order : str, optional
        Axis order (12 orders), default ``"xyz"``.
    kind : {"euler", "fixed"}, optional
        Which angles ``angles`` are (default ``"euler"``).

    Returns
    -------
    numpy.ndarray, shape (...)
        Distances in radians.

    Raises
    ------
    ValueError
        If ``order``, ``kind`` or ``angles`` is not valid.

    See Also
    --------
    locked_combination, euler_angles_from_matrix
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> round(float(gimbal_lock_distance([0.3, np.pi / 2 - 0.1, 0.2], "xyz")), 12)
    0.1
    >>> round(float(gimbal_lock_distance([0.3, 0.0, 0.2], "zxz")), 12)
    0.0
    """
    order = _check_order(order)
    _check_kind(kind)
    angles = check_array(angles, "angles", shape=(..., 3))
    b = angles[..., 1]
    cb, sb = np.abs(np.cos(b)), np.abs(np.sin(b))
    if order[0] == order[2]:
        return np.arctan2(sb, cb)
    return np.arctan2(cb, sb)


def locked_combination(angles, order="xyz", kind="euler"):
    r"""The single angle that a gimbal-locked rotation depends on.

    At lock the first and third rotation axes coincide, so the matrix
    depends only on ``gamma = a +- c``. The sheet's example (Euler order
    ``"zxy"``, angles ``(r, p, h)``, i.e. ``E(h, p, r) = R_z(r) R_x(p) R_y(h)``):

    .. math::

        E\left(h, \tfrac{\pi}{2}, r\right) =
        \begin{pmatrix} \cos(r+h) & 0 & \sin(r+h) \\
                        \sin(r+h) & 0 & -\cos(r+h) \\
                        0 & 1 & 0 \end{pmatrix}.

    With the middle angle moved to its nearest lock value ``b*``, the
    returned ``gamma`` satisfies ``matrix(a, b*, c) == matrix(gamma, b*, 0)``,
    where ``matrix`` is `matrix_from_euler_angles` (``kind="euler"``) or
    `matrix_from_fixed_angles` (``kind="fixed"``). This is the angle that
    `euler_angles_from_matrix` / `fixed_angles_from_matrix` put first at lock.
    For proper orders ``gamma = a + c`` at ``b* = 0`` and ``a - c`` at
    ``b* = pi``; for Tait-Bryan orders the sign depends on the order's
    parity, the sign of ``b*`` and ``kind``.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angle triples in radians.
    order : str, optional
        Axis order (12 orders), default ``"xyz"``.
    kind : {"euler", "fixed"}, optional
        Which angles ``angles`` are (default ``"euler"``).

    Returns
    -------
    numpy.ndarray, shape (...)
        ``gamma`` wrapped to ``[-pi, pi)``.

    Raises
    ------
    ValueError
        If ``order``, ``kind`` or ``angles`` is not valid.

    See Also
    --------
    gimbal_lock_distance, euler_angles_from_matrix
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> r, h = 0.3, 0.4
    >>> round(float(locked_combination([r, np.pi / 2, h], "zxy")), 12)  # r + h
    0.7
    >>> E = matrix_from_euler_angles([r, np.pi / 2, h], "zxy")
    >>> bool(np.allclose(E, matrix_from_euler_angles([0.7, np.pi / 2, 0.0], "zxy")))
    True
    """
    order = _check_order(order)
    _check_kind(kind)
    angles = check_array(angles, "angles", shape=(..., 3))
    a, b, c = angles[..., 0], angles[..., 1], angles[..., 2]
    i, j, k = (AXIS_INDEX[ch] for ch in order)
    if i == k:
        sign = np.where(np.cos(b) >= 0, 1.0, -1.0)
    else:
        e = parity(i, j, k)
        s = np.where(np.sin(b) >= 0, 1.0, -1.0)
        sign = -e * s if kind == "fixed" else e * s
    return _wrap(a + sign * c)
