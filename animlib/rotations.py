"""Rotations: the five representations of the review sheet (chapter 3).

Conventions (the same in every function of this module):

* quaternions are scalar-first ``(w, x, y, z)`` with the Hamilton product;
  ``q`` and ``-q`` are the same rotation (the double cover);
* rotations are active, frames right-handed, vectors are columns,
  ``p' = R p``; a point set ``P`` of shape ``(n, 3)`` rotates as ``P @ R.T``;
* angles are in radians;
* batch dimensions lead, components trail: quaternions ``(..., 4)``,
  matrices ``(..., 3, 3)``, vectors and angle triples ``(..., 3)``. Every
  function broadcasts over the leading dimensions, and a single ``(4,)``
  input gives a single ``(3, 3)`` output;
* ``order="xyz"`` lists the axes *in the order the rotations are applied*,
  and ``angles[..., i]`` is the angle of the i-th applied rotation. Fixed
  angles turn about the global (world) axes, Euler angles about the body's
  local axes. Euler order ``"xyz"`` equals fixed order ``"zyx"`` with the
  angles reversed (the sheet's "reverse ordering").

Where the review sheet is wrong or numerically unsafe, the functions say so:
`quat_from_matrix` (the trace-only formula fails near 180 degrees; Shepperd's
method is used), `slerp` (``q1 . q2 = theta`` should read ``cos(theta)``; the
shorter arc and a small-angle fallback are added). Large batches are processed
in cache-sized blocks of component-wise arithmetic (no Python loop over items).
The chapter notebook is ``course/03_rotations.ipynb``.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_array

__all__ = [
    "QUAT_IDENTITY",
    "AXIS_ORDERS",
    "check_rotation_matrix",
    "check_quat",
    "rotation_matrix_x",
    "rotation_matrix_y",
    "rotation_matrix_z",
    "compose_rotations",
    "matrix_from_fixed_angles",
    "fixed_angles_from_matrix",
    "matrix_from_euler_angles",
    "euler_angles_from_matrix",
    "quat_from_fixed_angles",
    "quat_from_euler_angles",
    "matrix_from_axis_angle",
    "matrix_from_rotation_vector",
    "axis_angle_from_matrix",
    "rotation_vector_from_matrix",
    "quat_from_axis_angle",
    "axis_angle_from_quat",
    "quat_from_rotation_vector",
    "rotation_vector_from_quat",
    "quat_multiply",
    "quat_conjugate",
    "quat_inverse",
    "quat_normalize",
    "quat_rotate",
    "matrix_from_quat",
    "quat_from_matrix",
    "quat_exp",
    "quat_log",
    "lerp",
    "nlerp",
    "slerp",
    "rotation_angle",
    "quat_angle_between",
    "gimbal_lock_distance",
    "locked_combination",
    "quat_spline",
    "quat_mean",
]

#: The identity rotation as a quaternion ``(w, x, y, z) = (1, 0, 0, 0)`` (read-only).
QUAT_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
QUAT_IDENTITY.flags.writeable = False

_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}
#: The 12 valid axis orders: 6 Tait-Bryan and 6 proper (symmetric) ones.
AXIS_ORDERS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx",
               "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")

# Below this value of |cos(middle)| (Tait-Bryan) or |sin(middle)| (proper)
# an angle triple is treated as exactly locked by the *_from_matrix functions.
_LOCK_TOLERANCE = 1e-14
# Below this half-angle (rad) slerp falls back to normalised lerp.
_SLERP_SMALL_ANGLE = 1e-6


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------

def _index(flat, shape):
    """A flat index as a tuple of Python ints (for error messages)."""
    return tuple(int(i) for i in np.unravel_index(flat, shape))


def check_rotation_matrix(R, tolerance=1e-6, *, name="R"):
    r"""Check that ``R`` holds rotation matrices and return it as a float array.

    A rotation matrix (旋转矩阵) has orthonormal columns and determinant +1:

    .. math:: R^T R = I, \qquad \det R = +1 .

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Candidate rotation matrices (column-vector convention, ``p' = R p``).
    tolerance : float, optional
        Largest accepted entry of ``|R^T R - I|``; ``|det R - 1|`` may be up
        to ``3 * tolerance``.
    name : str, optional (keyword only)
        Argument name used in error messages.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        ``R`` as a float64 array (not copied when already one).

    Raises
    ------
    ValueError
        If ``R`` does not have shape ``(..., 3, 3)``, holds NaN or infinite
        values, is not orthonormal, or is a reflection (``det R = -1``).
    TypeError
        If ``R`` is not numeric.

    See Also
    --------
    check_quat : the quaternion check.
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> R = check_rotation_matrix(rotation_matrix_z(0.3))
    >>> R.shape
    (3, 3)
    >>> check_rotation_matrix(np.diag([1.0, 1.0, -1.0]))
    Traceback (most recent call last):
        ...
    ValueError: Expected `R` to be rotation matrices (orthonormal, det +1) within tolerance 1e-06, got det = -1 at batch index () (a reflection?)
    """
    R = check_array(R, name, shape=(..., 3, 3))
    if R.size == 0:
        return R
    errors = _blocked(_k_rotation_errors, [R], [2], (2,))
    orth, det = errors[..., 0], errors[..., 1]
    worst = float(np.max(orth))
    if not worst <= tolerance:
        index = _index(np.argmax(orth), orth.shape)
        raise ValueError(
            f"Expected `{name}` to be rotation matrices (orthonormal, det +1) within "
            f"tolerance {tolerance:g}, got max |R^T R - I| = {worst:.3g} at batch index {index}")
    worst = float(np.max(np.abs(det - 1.0)))
    if not worst <= 3 * tolerance:
        index = _index(np.argmax(np.abs(det - 1.0)), det.shape)
        raise ValueError(
            f"Expected `{name}` to be rotation matrices (orthonormal, det +1) within "
            f"tolerance {tolerance:g}, got det = {float(det[index]):.6g} at batch index {index} "
            "(a reflection?)")
    return R


def _k_rotation_errors(R, out):
    """out[..., 0] = max |R^T R - I| (entrywise), out[..., 1] = det R."""
    m00, m01, m02 = R[..., 0, 0], R[..., 0, 1], R[..., 0, 2]
    m10, m11, m12 = R[..., 1, 0], R[..., 1, 1], R[..., 1, 2]
    m20, m21, m22 = R[..., 2, 0], R[..., 2, 1], R[..., 2, 2]
    err = np.abs(m00 * m00 + m10 * m10 + m20 * m20 - 1.0)
    np.maximum(err, np.abs(m01 * m01 + m11 * m11 + m21 * m21 - 1.0), out=err)
    np.maximum(err, np.abs(m02 * m02 + m12 * m12 + m22 * m22 - 1.0), out=err)
    np.maximum(err, np.abs(m00 * m01 + m10 * m11 + m20 * m21), out=err)
    np.maximum(err, np.abs(m00 * m02 + m10 * m12 + m20 * m22), out=err)
    np.maximum(err, np.abs(m01 * m02 + m11 * m12 + m21 * m22), out=err)
    out[..., 0] = err
    out[..., 1] = (m00 * (m11 * m22 - m12 * m21) - m01 * (m10 * m22 - m12 * m20)
                   + m02 * (m10 * m21 - m11 * m20))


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


class _ZeroNorm(Exception):
    """Raised by a kernel that met a zero quaternion (turned into a ValueError)."""


def _require_nonzero(n2):
    if not np.all(n2 > 0):
        raise _ZeroNorm


def _with_quat_check(func, q, name, *args):
    """Run ``func(q, *args)``; if a kernel met a zero quaternion, raise check_quat's error."""
    try:
        return func(q, *args)
    except _ZeroNorm:
        check_quat(q, name)
        raise ValueError(f"Expected `{name}` to have non-zero norm, got a zero quaternion") from None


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


def _check_vector(v, name):
    v = check_array(v, name, shape=(..., 3))
    return v


def _check_axis(axis):
    axis = check_array(axis, "axis", shape=(..., 3))
    n = np.sqrt(axis[..., 0] ** 2 + axis[..., 1] ** 2 + axis[..., 2] ** 2)
    if axis.size and not np.all(n > 0):
        raise ValueError("Expected `axis` to be non-zero vectors, got a zero vector")
    return axis / n[..., None]


def _check_angle(angle, name="angle"):
    return check_array(angle, name)


def _parity(i, j, k):
    """+1 if (i, j, k) is a cyclic permutation of (0, 1, 2), else -1."""
    return 1 if (j - i) % 3 == 1 else -1


# Large batches are processed in blocks of this many items so that the
# temporaries of the component-wise arithmetic stay in the CPU cache (a loop
# over blocks, not over items; about 3x faster than whole-array temporaries).
_BLOCK = 4096


def _blocked(kernel, arrays, cores, out_core, **kwargs):
    """Apply ``kernel(*arrays, out=out, **kwargs)`` blockwise over broadcast batch dims.

    ``cores[m]`` is the number of trailing core dimensions of ``arrays[m]``;
    the output has shape ``batch + out_core``.
    """
    leads = [a.shape[:a.ndim - c] for a, c in zip(arrays, cores)]
    batch = np.broadcast_shapes(*leads)
    n = int(np.prod(batch, dtype=np.int64))
    if n <= _BLOCK:
        out = np.empty(batch + out_core)
        if batch == ():  # kernels work on arrays: give single items a batch axis
            kernel(*(a[None] for a in arrays), out=out[None], **kwargs)
        elif n:
            kernel(*arrays, out=out, **kwargs)
        return out
    flat = []
    for a, c, lead in zip(arrays, cores, leads):
        core = a.shape[a.ndim - c:]
        if lead == batch:
            flat.append(a.reshape((n,) + core))
        elif int(np.prod(lead, dtype=np.int64)) == 1:
            flat.append(a.reshape((1,) + core))
        else:
            flat.append(np.broadcast_to(a, batch + core).reshape((n,) + core))
    out = np.empty((n,) + out_core)
    for start in range(0, n, _BLOCK):
        stop = start + _BLOCK
        kernel(*(f[start:stop] if f.shape[0] == n else f for f in flat),
               out=out[start:stop], **kwargs)
    return out.reshape(batch + out_core)


# --------------------------------------------------------------------------
# rotation matrices
# --------------------------------------------------------------------------

def _axis_matrix(angle, axis):
    angle = _check_angle(angle)
    c = np.cos(angle)
    s = np.sin(angle)
    out = np.zeros(angle.shape + (3, 3))
    i = axis
    j = (axis + 1) % 3
    k = (axis + 2) % 3
    out[..., i, i] = 1.0
    out[..., j, j] = c
    out[..., k, k] = c
    out[..., j, k] = -s
    out[..., k, j] = s
    return out


def rotation_matrix_x(angle):
    r"""Rotation matrix about the x-axis by ``angle``.

    .. math:: R_x(\theta) = \begin{pmatrix} 1 & 0 & 0 \\ 0 & \cos\theta & -\sin\theta \\ 0 & \sin\theta & \cos\theta \end{pmatrix}

    Parameters
    ----------
    angle : array_like, shape (...)
        Rotation angle(s) in radians (right-hand rule, active rotation).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Raises
    ------
    ValueError
        If ``angle`` is not finite.

    See Also
    --------
    rotation_matrix_y, rotation_matrix_z, matrix_from_axis_angle
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(rotation_matrix_x(np.pi / 2) @ [0.0, 1.0, 0.0], 12) + 0.0
    array([0., 0., 1.])
    >>> rotation_matrix_x(np.zeros((2, 5))).shape
    (2, 5, 3, 3)
    """
    return _axis_matrix(angle, 0)


def rotation_matrix_y(angle):
    r"""Rotation matrix about the y-axis by ``angle``.

    .. math:: R_y(\theta) = \begin{pmatrix} \cos\theta & 0 & \sin\theta \\ 0 & 1 & 0 \\ -\sin\theta & 0 & \cos\theta \end{pmatrix}

    Parameters
    ----------
    angle : array_like, shape (...)
        Rotation angle(s) in radians (right-hand rule, active rotation).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Raises
    ------
    ValueError
        If ``angle`` is not finite.

    See Also
    --------
    rotation_matrix_x, rotation_matrix_z, matrix_from_axis_angle
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(rotation_matrix_y(np.pi / 2) @ [0.0, 0.0, 1.0], 12) + 0.0
    array([1., 0., 0.])
    >>> rotation_matrix_y(np.zeros((2, 5))).shape
    (2, 5, 3, 3)
    """
    return _axis_matrix(angle, 1)


def rotation_matrix_z(angle):
    r"""Rotation matrix about the z-axis by ``angle``.

    .. math:: R_z(\theta) = \begin{pmatrix} \cos\theta & -\sin\theta & 0 \\ \sin\theta & \cos\theta & 0 \\ 0 & 0 & 1 \end{pmatrix}

    Parameters
    ----------
    angle : array_like, shape (...)
        Rotation angle(s) in radians (right-hand rule, active rotation).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Raises
    ------
    ValueError
        If ``angle`` is not finite.

    See Also
    --------
    rotation_matrix_x, rotation_matrix_y, matrix_from_axis_angle
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> np.round(rotation_matrix_z(np.pi / 2) @ [1.0, 0.0, 0.0], 12) + 0.0
    array([0., 1., 0.])
    >>> rotation_matrix_z(np.zeros((2, 5))).shape
    (2, 5, 3, 3)
    """
    return _axis_matrix(angle, 2)


def compose_rotations(*matrices):
    r"""Compose rotation matrices in the order they are applied.

    ``compose_rotations(R1, R2, ..., Rn)`` applies ``R1`` first and ``Rn``
    last:

    .. math:: R = R_n \cdots R_2 R_1, \qquad p' = R p = R_n(\cdots(R_1 p)).

    Parameters
    ----------
    *matrices : array_like, each shape (..., 3, 3)
        Rotation matrices; their batch dimensions broadcast.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Raises
    ------
    ValueError
        If no matrix is given or one is not a rotation (the message names
        ``matrices[i]``).

    See Also
    --------
    quat_multiply : the same composition with quaternions.
    course/03_rotations.ipynb : the rotations chapter (sheet chapter 3).

    Examples
    --------
    >>> R = compose_rotations(rotation_matrix_x(0.3), rotation_matrix_z(0.5))
    >>> bool(np.allclose(R, rotation_matrix_z(0.5) @ rotation_matrix_x(0.3)))
    True
    """
    if not matrices:
        raise ValueError("Expected at least one rotation matrix, got none")
    result = check_rotation_matrix(matrices[0], name="matrices[0]")
    for index, R in enumerate(matrices[1:], start=1):
        R = check_rotation_matrix(R, name=f"matrices[{index}]")
        result = np.matmul(R, result)
    return result


# --------------------------------------------------------------------------
# fixed angles and Euler angles
# --------------------------------------------------------------------------

def _matrix_from_fixed(angles, order):
    """R = R_{o2}(c) R_{o1}(b) R_{o0}(a) with (a, b, c) = angles (fixed / extrinsic)."""
    return _blocked(_k_matrix_from_fixed, [angles], [1], (3, 3), order=order)


def _k_matrix_from_fixed(angles, out, order):
    i, j, k = (_AXIS_INDEX[ch] for ch in order)
    proper = i == k
    if proper:
        k = 3 - i - j
    e = _parity(i, j, k)
    ca, cb, cc = np.cos(angles[..., 0]), np.cos(angles[..., 1]), np.cos(angles[..., 2])
    sa, sb, sc = np.sin(angles[..., 0]), np.sin(angles[..., 1]), np.sin(angles[..., 2])
    if e < 0:
        sa, sb, sc = -sa, -sb, -sc
    if not proper:
        # reference order xyz: R = Rz(c) Ry(b) Rx(a)
        out[..., i, i] = cb * cc
        out[..., i, j] = sa * sb * cc - ca * sc
        out[..., i, k] = ca * sb * cc + sa * sc
        out[..., j, i] = cb * sc
        out[..., j, j] = sa * sb * sc + ca * cc
        out[..., j, k] = ca * sb * sc - sa * cc
        out[..., k, i] = -sb
        out[..., k, j] = sa * cb
        out[..., k, k] = ca * cb
    else:
        # reference order xyx: R = Rx(c) Ry(b) Rx(a)
        out[..., i, i] = cb
        out[..., i, j] = sb * sa
        out[..., i, k] = sb * ca
        out[..., j, i] = sc * sb
        out[..., j, j] = cc * ca - sc * cb * sa
        out[..., j, k] = -cc * sa - sc * cb * ca
        out[..., k, i] = -cc * sb
        out[..., k, j] = sc * ca + cc * cb * sa
        out[..., k, k] = cc * cb * ca - sc * sa


def _fixed_from_matrix(R, order, zero_first=False, reverse=False):
    """Inverse of _matrix_from_fixed; at lock the third (or, with zero_first, first) angle is 0.

    With ``reverse`` the angles are returned in reversed order.
    """
    return _blocked(_k_fixed_from_matrix, [R], [2], (3,), order=order, zero_first=zero_first,
                    reverse=reverse)


def _k_fixed_from_matrix(R, out, order, zero_first, reverse):
    """Kernel of _fixed_from_matrix.

    Works on the reference order (xyz or xyx) of the relabelled matrix
    ``R'[m, n] = R[p_m, p_n]``; for an odd permutation the reference angles are
    the negated true angles.
    """
    i, j, k = (_AXIS_INDEX[ch] for ch in order)
    proper = i == k
    if proper:
        k = 3 - i - j
    e = _parity(i, j, k)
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
    >>> Rx, Ry, Rz = rotation_matrix_x(0.1), rotation_matrix_y(0.2), rotation_matrix_z(0.3)
    >>> bool(np.allclose(R, Rz @ Ry @ Rx))
    True
    """
    order = _check_order(order)
    angles = check_array(angles, "angles", shape=(..., 3))
    return _matrix_from_fixed(angles, order)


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
    i, j, k = (_AXIS_INDEX[ch] for ch in order)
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
    return _canonical(_qmul(qc, _qmul(qb, qa)))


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
    >>> bool(np.allclose(matrix_from_quat(q), matrix_from_euler_angles([0.1, 0.2, 0.3], "xyz")))
    True
    """
    order = _check_order(order)
    angles = check_array(angles, "angles", shape=(..., 3))
    return _quat_from_fixed(angles[..., ::-1], order[::-1])


# --------------------------------------------------------------------------
# quaternion algebra
# --------------------------------------------------------------------------

def _qmul(p, q):
    return _blocked(_k_qmul, [p, q], [1, 1], (4,))


def _k_qmul(p, q, out):
    pw, px, py, pz = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qw, qx, qy, qz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out[..., 0] = pw * qw - px * qx - py * qy - pz * qz
    out[..., 1] = pw * qx + qw * px + py * qz - pz * qy
    out[..., 2] = pw * qy + qw * py + pz * qx - px * qz
    out[..., 3] = pw * qz + qw * pz + px * qy - py * qx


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
    return _qmul(q1, q2)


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
    >>> q = quat_from_axis_angle([0.0, 0.0, 1.0], np.pi / 2)
    >>> np.round(quat_rotate(q, [1.0, 0.0, 0.0]), 12) + 0.0
    array([0., 1., 0.])
    """
    q = check_array(q, "q", shape=(..., 4))
    v = _check_vector(v, "v")
    return _with_quat_check(_qrotate, q, "q", v)


def _qrotate(q, v):
    return _blocked(_k_qrotate, [q, v], [1, 1], (3,))


def _k_qrotate(q, v, out):
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    n2 = w * w + x * x + y * y + z * z
    _require_nonzero(n2)
    s = 2.0 / n2
    # t = 2 (u x v) / |q|^2 ; v' = v + w t + u x t
    tx = s * (y * vz - z * vy)
    ty = s * (z * vx - x * vz)
    tz = s * (x * vy - y * vx)
    out[..., 0] = vx + w * tx + (y * tz - z * ty)
    out[..., 1] = vy + w * ty + (z * tx - x * tz)
    out[..., 2] = vz + w * tz + (x * ty - y * tx)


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
    return _blocked(_k_matrix_from_quat, [q], [1], (3, 3))


def _k_matrix_from_quat(q, out):
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    n2 = w * w + x * x + y * y + z * z
    _require_nonzero(n2)
    s = 2.0 / n2
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    np.subtract(1.0, yy + zz, out=out[..., 0, 0])
    np.subtract(xy, wz, out=out[..., 0, 1])
    np.add(xz, wy, out=out[..., 0, 2])
    np.add(xy, wz, out=out[..., 1, 0])
    np.subtract(1.0, xx + zz, out=out[..., 1, 1])
    np.subtract(yz, wx, out=out[..., 1, 2])
    np.subtract(xz, wy, out=out[..., 2, 0])
    np.add(yz, wx, out=out[..., 2, 1])
    np.subtract(1.0, xx + yy, out=out[..., 2, 2])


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
    return _blocked(_k_quat_from_matrix, [R], [2], (4,))


def _k_quat_from_matrix(R, out):
    """Shepperd: the rows of K = 4 q q^T; take the one with the largest diagonal."""
    m00, m01, m02 = R[..., 0, 0], R[..., 0, 1], R[..., 0, 2]
    m10, m11, m12 = R[..., 1, 0], R[..., 1, 1], R[..., 1, 2]
    m20, m21, m22 = R[..., 2, 0], R[..., 2, 1], R[..., 2, 2]
    t0 = 1.0 + m00 + m11 + m22      # 4 w^2
    t1 = 1.0 + m00 - m11 - m22      # 4 x^2
    t2 = 1.0 - m00 + m11 - m22      # 4 y^2
    t3 = 1.0 - m00 - m11 + m22      # 4 z^2
    d0, d1, d2 = m21 - m12, m02 - m20, m10 - m01   # 4 w (x, y, z)
    s0, s1, s2 = m01 + m10, m02 + m20, m12 + m21   # 4 xy, 4 xz, 4 yz
    best = np.where(t0 >= t1, 0, 1)
    top = np.maximum(t0, t1)
    best = np.where(t2 > top, 2, best)
    np.maximum(top, t2, out=top)
    best = np.where(t3 > top, 3, best)
    comp = (np.choose(best, (t0, d0, d1, d2)), np.choose(best, (d0, t1, s0, s1)),
            np.choose(best, (d1, s0, t2, s2)), np.choose(best, (d2, s1, s2, t3)))
    # normalise, with w >= 0 (canonical sign)
    scale = 1.0 / np.sqrt(comp[0] ** 2 + comp[1] ** 2 + comp[2] ** 2 + comp[3] ** 2)
    scale = np.where(comp[0] < 0, -scale, scale)
    for m in range(4):
        np.multiply(comp[m], scale, out=out[..., m])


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
    s = q[..., 0]
    v = q[..., 1:]
    nv = np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2 + v[..., 2] ** 2)
    nq = np.sqrt(s * s + nv * nv)
    half = np.arctan2(nv, s)
    safe = np.where(nv > 0, nv, 1.0)
    # half / nv -> 1 / s as nv -> 0 (s > 0)
    factor = np.where(nv > 0, half / safe, 1.0 / np.where(s > 0, s, 1.0))
    out = np.empty(q.shape)
    out[..., 0] = np.log(nq)
    out[..., 1:] = v * factor[..., None]
    # a negative real quaternion: the axis is undefined, use the x-axis
    out[..., 1] = np.where((nv == 0) & (s < 0), np.pi, out[..., 1])
    return out


# --------------------------------------------------------------------------
# axis-angle and rotation vectors
# --------------------------------------------------------------------------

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
    rotvec = _check_vector(rotvec, "rotvec")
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
    >>> bool(np.allclose(matrix_from_rotation_vector([0.0, 0.0, 0.3]), rotation_matrix_z(0.3)))
    True
    """
    return _matrix_from_quat(quat_from_rotation_vector(rotvec))


def _axis_angle_from_unit_quat(q):
    q = _canonical(q)
    v = q[..., 1:]
    nv = np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2 + v[..., 2] ** 2)
    angle = 2.0 * np.arctan2(nv, q[..., 0])
    zero = nv == 0
    axis = v / np.where(zero, 1.0, nv)[..., None]
    axis[..., 0] = np.where(zero, 1.0, axis[..., 0])
    return axis, angle, nv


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
        Non-zero quaternions ``(w, x, y, z)`` (normalised here).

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
    axis, angle, _ = _axis_angle_from_unit_quat(_normalize(q))
    return axis, angle


def rotation_vector_from_quat(q):
    r"""Rotation vectors ``theta * axis`` of quaternions, ``theta`` in ``[0, pi]``.

    .. math:: \mathrm{rotvec} = 2 \log q = \frac{2 \operatorname{atan2}(\lVert v \rVert, w)}
              {\lVert v \rVert}\, v \quad (w \ge 0)

    with the limit ``2 v / w`` for tiny ``|v|``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero quaternions ``(w, x, y, z)`` (normalised here).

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
    q = _canonical(_normalize(q))
    v = q[..., 1:]
    nv = np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2 + v[..., 2] ** 2)
    angle = 2.0 * np.arctan2(nv, q[..., 0])
    # angle / nv -> 2 / w for small nv (w ~ 1)
    factor = np.where(nv > 1e-8, angle / np.where(nv > 1e-8, nv, 1.0), 2.0 / q[..., 0])
    return v * factor[..., None]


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
    >>> axis, angle = axis_angle_from_matrix(rotation_matrix_y(0.5))
    >>> np.round(axis, 12) + 0.0, round(float(angle), 12)
    (array([0., 1., 0.]), 0.5)
    """
    R = check_rotation_matrix(R)
    axis, angle, _ = _axis_angle_from_unit_quat(_quat_from_matrix(R))
    return axis, angle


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
    >>> np.round(rotation_vector_from_matrix(rotation_matrix_z(0.25)), 12) + 0.0
    array([0.  , 0.  , 0.25])
    """
    R = check_rotation_matrix(R)
    return rotation_vector_from_quat(_quat_from_matrix(R))


# --------------------------------------------------------------------------
# interpolation
# --------------------------------------------------------------------------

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
    return _blocked(_k_slerp, [q0, q1, t], [1, 1, 0], (4,), shortest_path=shortest_path,
                    normalize=normalize)


def _k_slerp(q0, q1, t, out, shortest_path, normalize):
    w0, x0, y0, z0 = q0[..., 0], q0[..., 1], q0[..., 2], q0[..., 3]
    w1, x1, y1, z1 = q1[..., 0], q1[..., 1], q1[..., 2], q1[..., 3]
    dot = w0 * w1 + x0 * x1 + y0 * y1 + z0 * z1
    if normalize:
        n0 = w0 * w0 + x0 * x0 + y0 * y0 + z0 * z0
        n1 = w1 * w1 + x1 * x1 + y1 * y1 + z1 * z1
        dot = dot / np.sqrt(n0 * n1)
    if shortest_path:
        sign = np.where(dot < 0, -1.0, 1.0)
        dot = dot * sign
    else:
        sign = None
    dot = np.clip(dot, -1.0, 1.0)
    # The coefficient ratios sin(u theta)/sin(theta) hardly depend on rounding
    # errors of theta, so sqrt(1 - dot^2) is accurate enough here.
    sin2 = np.maximum(1.0 - dot * dot, 0.0)
    theta = np.arctan2(np.sqrt(sin2), dot)
    sin_theta = np.sin(theta)
    small = theta < _SLERP_SMALL_ANGLE
    antipodal = (theta > np.pi - _SLERP_SMALL_ANGLE)
    safe = np.where(small | antipodal, 1.0, sin_theta)
    c0 = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) / safe)
    c1 = np.where(small, t, np.sin(t * theta) / safe)
    if sign is not None:
        c1 = c1 * sign
    if normalize:
        c0 = c0 / np.sqrt(n0)
        c1 = c1 / np.sqrt(n1)
    if np.any(antipodal):
        # q1 = -q0 without shortest path: turn through a perpendicular quaternion
        # p = (-x0, w0, -z0, y0), q(t) = cos(pi t) q0 + sin(pi t) p
        ang = np.pi * t
        c0 = np.where(antipodal, np.cos(ang), c0)
        cp = np.where(antipodal, np.sin(ang), 0.0)
        c1 = np.where(antipodal, 0.0, c1)
        if normalize:
            c0 = np.where(antipodal, c0 / np.sqrt(n0), c0)
            cp = cp / np.sqrt(n0)
        out[..., 0] = c0 * w0 + c1 * w1 - cp * x0
        out[..., 1] = c0 * x0 + c1 * x1 + cp * w0
        out[..., 2] = c0 * y0 + c1 * y1 - cp * z0
        out[..., 3] = c0 * z0 + c1 * z1 + cp * y0
    else:
        out[..., 0] = c0 * w0 + c1 * w1
        out[..., 1] = c0 * x0 + c1 * x1
        out[..., 2] = c0 * y0 + c1 * y1
        out[..., 3] = c0 * z0 + c1 * z1
    # renormalise (removes rounding drift and the small-angle lerp's shrinkage)
    n = np.sqrt(out[..., 0] ** 2 + out[..., 1] ** 2 + out[..., 2] ** 2 + out[..., 3] ** 2)
    out /= n[..., None]


def rotation_angle(q0, q1):
    r"""Angle of the relative rotation between quaternions (geodesic distance on SO(3)).

    .. math:: \theta = 2 \operatorname{atan2}\left(\lVert v_r \rVert, |s_r|\right)
              \in [0, \pi], \qquad [s_r, v_r] = q_0^{*} q_1

    Sign-blind (``q`` and ``-q`` give the same angle); inputs need not be
    unit. ``quat_angle_between`` is the same function.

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
    >>> q1 = quat_from_axis_angle([0.0, 1.0, 0.0], 0.75)
    >>> round(float(rotation_angle(QUAT_IDENTITY, q1)), 12)
    0.75
    >>> round(float(quat_angle_between(QUAT_IDENTITY, -q1)), 12)  # the alias, sign-blind
    0.75
    """
    q0 = check_quat(q0, "q0")
    q1 = check_quat(q1, "q1")
    conj = q0 * np.array([1.0, -1.0, -1.0, -1.0])
    rel = _qmul(conj, q1)
    nv = np.sqrt(rel[..., 1] ** 2 + rel[..., 2] ** 2 + rel[..., 3] ** 2)
    return 2.0 * np.arctan2(nv, np.abs(rel[..., 0]))


quat_angle_between = rotation_angle


# --------------------------------------------------------------------------
# gimbal lock
# --------------------------------------------------------------------------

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
    i, j, k = (_AXIS_INDEX[ch] for ch in order)
    if i == k:
        sign = np.where(np.cos(b) >= 0, 1.0, -1.0)
    else:
        e = _parity(i, j, k)
        s = np.where(np.sin(b) >= 0, 1.0, -1.0)
        sign = -e * s if kind == "fixed" else e * s
    return _wrap(a + sign * c)


# --------------------------------------------------------------------------
# beyond the sheet: splines and means
# --------------------------------------------------------------------------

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


def _log_unit(q):
    """Vector part of log of unit quaternions with w >= -1: (theta/2) axis."""
    v = q[..., 1:]
    nv = np.sqrt(np.sum(v * v, axis=-1))
    half = np.arctan2(nv, q[..., 0])
    factor = np.where(nv > 1e-12, half / np.where(nv > 1e-12, nv, 1.0), 1.0)
    return v * factor[..., None]


def _inner_quats(keys, dt):
    """Shoemake's intermediate quaternions, generalised to non-uniform times."""
    conj = keys * np.array([1.0, -1.0, -1.0, -1.0])
    rel = _qmul(conj[:-1], keys[1:])           # q_i^{-1} q_{i+1}
    logs = _log_unit(rel)                     # L_i, (n-1, 3)
    inner = keys.copy()
    if keys.shape[0] > 2:
        l_minus, l_plus = logs[:-1], logs[1:]
        d_minus, d_plus = dt[:-1, None], dt[1:, None]
        x = (d_plus * l_minus - d_minus * l_plus) / (2.0 * (d_minus + d_plus))
        inner[1:-1] = _qmul(keys[1:-1], quat_exp(x))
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
