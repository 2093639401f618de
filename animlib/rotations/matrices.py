r"""Rotation matrices (旋转矩阵): the check, the axis rotations and composition (chapter 3).

The first representation of the review sheet: ``R`` with ``R^T R = I`` and
``det R = +1``, acting on column vectors, ``p' = R p`` (a point set ``P`` of
shape ``(n, 3)`` rotates as ``P @ R.T``). :func:`rotation_matrix_x`,
:func:`rotation_matrix_y`, :func:`rotation_matrix_z` are the sheet's
``R_x, R_y, R_z``; :func:`compose_rotations` multiplies them in the order they
are applied. Angles are in radians; batch dimensions lead. The chapter
notebook is ``course/03_rotations.ipynb``.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_array
from . import _kernels

__all__ = [
    "check_rotation_matrix",
    "rotation_matrix_x",
    "rotation_matrix_y",
    "rotation_matrix_z",
    "compose_rotations",
]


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
    if _kernels.is_large(R.shape[:-2]):
        errors = _kernels.rotation_errors(R)
        orth, det = errors[..., 0], errors[..., 1]
    else:
        gram = np.swapaxes(R, -1, -2) @ R                      # R^T R
        orth = np.max(np.abs(gram - np.eye(3)), axis=(-2, -1))
        det = np.linalg.det(R)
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


def _check_angle(angle, name="angle"):
    return check_array(angle, name)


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
