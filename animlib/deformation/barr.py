r"""Barr's global deformations (1984): tapering, twisting and bending.

Barr generalised the classical modelling transformations to *global and local
deformations* (整体和局部变形): a map :math:`F(\mathbf x)` whose parameters vary
with position.  The sheet names two advantages: they model shapes the classical
operations cannot, and the deformed object's normals follow analytically from
the original normals and the Jacobian :math:`J = \partial F / \partial \mathbf x`
(see :func:`transform_normals`, :math:`n' = \det(J)\, J^{-T} n`).

Every operator takes points of shape ``(N, 3)`` and has a ``*_jacobian`` twin
with the same arguments that returns ``(N, 3, 3)`` with
``J[i, a, b] = d out[i, a] / d points[i, b]``.  The functions ``r`` (tapering)
and ``angle`` (twisting) are callables of ``z`` (vectorised: an ``(N,)`` array
in, an ``(N,)`` array or a scalar out), plain numbers (constants), or arrays of
shape ``(N,)`` holding :math:`f(z_i)` for each point (then the derivative must
be passed the same way or as a callable).  Their
derivatives, needed by the Jacobians, are passed as ``dr`` / ``dangle``; without
them a central difference of the callable is used (accurate to about 1e-8).

The chapter notebook is ``course/13_deformation.ipynb``.
"""

from __future__ import annotations

import numbers

import numpy as np

from animlib._validation import check_array, check_scalar

__all__ = [
    "taper",
    "taper_jacobian",
    "twist",
    "twist_jacobian",
    "bend",
    "bend_jacobian",
    "bend_angle",
    "transform_normals",
]

_DIFF_STEP = 1e-5


def _check_points(points, name="points"):
    return check_array(points, name, shape=(None, 3))


def _profile(func, z, name):
    """Evaluate a callable (or constant) of z as an (N,) float array, checked."""
    if isinstance(func, numbers.Real) and not isinstance(func, bool):
        value = np.full(z.shape, float(func))
    elif isinstance(func, (np.ndarray, list, tuple)):
        value = check_array(func, name, shape=z.shape)
    elif callable(func):
        try:
            value = np.asarray(func(z), dtype=float)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"Expected `{name}` to be a vectorised callable of z returning "
                            f"numbers, calling it raised {type(exc).__name__}: {exc}") from exc
        if value.shape == ():
            value = np.full(z.shape, float(value))
        if value.shape != z.shape:
            raise ValueError(f"Expected `{name}` to return shape {z.shape} (one value f(z) per "
                             f"point) or a scalar, got {value.shape}")
    else:
        raise TypeError(f"Expected `{name}` to be a callable of z, a real number or an array of "
                        f"one value per point, got {type(func).__name__}")
    if not np.all(np.isfinite(value)):
        raise ValueError(f"Expected `{name}` to give finite values f(z), got "
                         f"{int(np.sum(~np.isfinite(value)))} non-finite value(s)")
    return value


def _derivative(func, dfunc, z, name):
    if dfunc is not None:
        return _profile(dfunc, z, "d" + name)
    if isinstance(func, numbers.Real):
        return np.zeros_like(z)
    if not callable(func):
        raise ValueError(f"Expected `d{name}` (the derivative f'(z)) when `{name}` is given as "
                         "values per point: it cannot be differenced")
    h = _DIFF_STEP * np.maximum(1.0, np.abs(z))
    return (_profile(func, z + h, name) - _profile(func, z - h, name)) / (2.0 * h)


# --------------------------------------------------------------------------
# tapering
# --------------------------------------------------------------------------

def taper(points, r):
    r"""Taper points along z (渐细): scale x and y by ``r = f(z)``.

    .. math::

        x' = r\,x, \qquad y' = r\,y, \qquad z' = z, \qquad r = f(z).

    Where :math:`f'(z) > 0` the object grows along z, where :math:`f'(z) < 0`
    it shrinks.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Points (m).
    r : callable or float
        Scale factor as a vectorised function of z (``(N,)`` in, ``(N,)`` out),
        or a constant.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        The tapered points, metres.

    Raises
    ------
    ValueError
        If ``points`` is not ``(N, 3)`` or finite, or ``r(z)`` is not finite or
        has the wrong shape.
    TypeError
        If ``r`` is neither callable nor a number.

    See Also
    --------
    taper_jacobian : its Jacobian, with :math:`\det J = r(z)^2`.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> taper([[1.0, 2.0, 0.5]], lambda z: 1.0 + z)
    array([[1.5, 3. , 0.5]])
    """
    points = _check_points(points)
    scale = _profile(r, points[:, 2], "r")
    out = points.copy()
    out[:, :2] *= scale[:, None]
    return out


def taper_jacobian(points, r, dr=None):
    r"""Jacobian of :func:`taper`, shape (N, 3, 3).

    .. math::

        J = \begin{pmatrix} r & 0 & f'(z)\,x \\ 0 & r & f'(z)\,y \\ 0 & 0 & 1
        \end{pmatrix}, \qquad \det J = r^2 .

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Points, metres.
    r : callable or float
        As for :func:`taper`.
    dr : callable or float, optional
        :math:`f'(z)`; a central difference of ``r`` when omitted.

    Returns
    -------
    numpy.ndarray, shape (N, 3, 3)
        ``J[i, a, b] = d out_a / d x_b``.

    Raises
    ------
    ValueError
        If ``points`` is not a finite ``(N, 3)``, or ``r`` or ``dr`` gives a wrong shape or
        non-finite values.
    TypeError
        If ``r`` or ``dr`` is neither a number, an array nor a vectorised callable of z.

    See Also
    --------
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> J = taper_jacobian([[1.0, 2.0, 0.5]], lambda z: 1.0 + z, dr=1.0)
    >>> float(np.linalg.det(J[0]))
    2.25
    """
    points = _check_points(points)
    z = points[:, 2]
    scale = _profile(r, z, "r")
    slope = _derivative(r, dr, z, "r")
    J = np.zeros((len(points), 3, 3))
    J[:, 0, 0] = scale
    J[:, 1, 1] = scale
    J[:, 0, 2] = slope * points[:, 0]
    J[:, 1, 2] = slope * points[:, 1]
    J[:, 2, 2] = 1.0
    return J


# --------------------------------------------------------------------------
# twisting
# --------------------------------------------------------------------------

def twist(points, angle):
    r"""Twist points about the z axis (扭曲 / 螺旋形) by :math:`\theta = f(z)`.

    .. math::

        x' = x\cos\theta - y\sin\theta, \qquad
        y' = x\sin\theta + y\cos\theta, \qquad z' = z .

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Points (m).
    angle : callable or float
        Twist angle (rad) as a vectorised function of z, or a constant.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        The twisted points, metres.

    Raises
    ------
    ValueError, TypeError
        As for :func:`taper`, naming ``angle``.

    See Also
    --------
    twist_jacobian : its Jacobian, with :math:`\det J = 1`.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> np.round(twist([[1.0, 0.0, 2.0]], lambda z: np.pi / 4 * z), 12)
    array([[0., 1., 2.]])
    """
    points = _check_points(points)
    theta = _profile(angle, points[:, 2], "angle")
    c, s = np.cos(theta), np.sin(theta)
    x, y = points[:, 0], points[:, 1]
    return np.stack([x * c - y * s, x * s + y * c, points[:, 2]], axis=1)


def twist_jacobian(points, angle, dangle=None):
    r"""Jacobian of :func:`twist`, shape (N, 3, 3) (the sheet's matrix).

    .. math::

        J = \begin{pmatrix}
        c_\theta & -s_\theta & -x s_\theta f'(z) - y c_\theta f'(z) \\
        s_\theta & c_\theta & x c_\theta f'(z) - y s_\theta f'(z) \\
        0 & 0 & 1 \end{pmatrix}, \qquad \det J = 1 .

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Points, metres.
    angle : callable or float
        As for :func:`twist`.
    dangle : callable or float, optional
        :math:`f'(z)` (rad/m); a central difference of ``angle`` when omitted.

    Returns
    -------
    numpy.ndarray, shape (N, 3, 3)
        ``J[i, a, b] = d out_a / d x_b``.

    Raises
    ------
    ValueError
        If ``points`` is not a finite ``(N, 3)``, or ``angle`` or ``dangle`` gives a wrong shape or
        non-finite values.
    TypeError
        If ``angle`` or ``dangle`` is neither a number, an array nor a vectorised callable of z.

    See Also
    --------
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> J = twist_jacobian([[1.0, 2.0, 0.3]], lambda z: 2.0 * z, dangle=2.0)
    >>> round(float(np.linalg.det(J[0])), 12)
    1.0
    """
    points = _check_points(points)
    z = points[:, 2]
    theta = _profile(angle, z, "angle")
    slope = _derivative(angle, dangle, z, "angle")
    c, s = np.cos(theta), np.sin(theta)
    x, y = points[:, 0], points[:, 1]
    J = np.zeros((len(points), 3, 3))
    J[:, 0, 0] = c
    J[:, 0, 1] = -s
    J[:, 0, 2] = -x * s * slope - y * c * slope
    J[:, 1, 0] = s
    J[:, 1, 1] = c
    J[:, 1, 2] = x * c * slope - y * s * slope
    J[:, 2, 2] = 1.0
    return J


# --------------------------------------------------------------------------
# bending
# --------------------------------------------------------------------------

def _check_bend(curvature, y0, y_min, y_max):
    k = check_scalar(curvature, "curvature")
    y0 = check_scalar(y0, "y0")
    y_min = check_scalar(y_min, "y_min")
    y_max = check_scalar(y_max, "y_max")
    if y_max < y_min:
        raise ValueError(f"Expected `y_min` <= `y_max` (the bent region), got y_min={y_min}, "
                         f"y_max={y_max}")
    return k, y0, y_min, y_max


def bend_angle(y, curvature, y0, y_min, y_max):
    r"""The bending angle :math:`\theta = k(\hat y - y_0)` with the clamped :math:`\hat y`.

    .. math::

        \hat y = \min(\max(y, y_{\min}), y_{\max}).

    Parameters
    ----------
    y : array_like, shape (...)
        Coordinates along the bent axis (m).
    curvature : float
        :math:`k` (1/m).
    y0 : float
        Centre of the bend (m), where :math:`\theta = 0`.
    y_min, y_max : float
        The bent region (m), ``y_min <= y_max``.

    Returns
    -------
    numpy.ndarray, shape (...)
        :math:`\theta` in radians, the shape of ``y``.

    Raises
    ------
    ValueError
        If ``y`` is not finite, a parameter is not finite or ``y_min > y_max``.
    TypeError
        If a parameter is not a real number.

    See Also
    --------
    bend : uses this angle.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> bend_angle(np.array([-2.0, 0.5, 3.0]), 1.0, 0.0, -1.0, 1.0)
    array([-1. ,  0.5,  1. ])
    """
    y = check_array(y, "y")
    k, y0, y_min, y_max = _check_bend(curvature, y0, y_min, y_max)
    return k * (np.clip(y, y_min, y_max) - y0)


def bend(points, curvature, y0, y_min, y_max):
    r"""Bend points along the y axis in the y-z plane (弯曲), Barr (1984).

    The region :math:`y_{\min} \le y \le y_{\max}` is bent about the centre
    :math:`y_0` with radius of curvature :math:`1/k` (centre of curvature at
    :math:`(y_0, 1/k)` in the y-z plane); outside the region the bar continues
    as a rigidly rotated straight piece.  With
    :math:`\theta = k(\hat y - y_0)`, :math:`C = \cos\theta`, :math:`S = \sin\theta`:

    .. math::

        x' = x, \qquad
        y' = -S\,(z - 1/k) + y_0 + C\,(y - \hat y), \qquad
        z' = C\,(z - 1/k) + 1/k + S\,(y - \hat y).

    The centre line (:math:`z = 0`) keeps its length: its bent part is an arc
    of radius :math:`1/k` and angle :math:`k (y_{\max} - y_{\min})`.  The
    :math:`1/k` terms are evaluated as :math:`\sin\theta / k` and
    :math:`(1 - \cos\theta)/k` through ``np.sinc``, so ``curvature = 0`` is the
    identity and small curvatures lose no precision.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Points (m).
    curvature : float
        :math:`k` (1/m); negative bends towards -z.
    y0 : float
        Centre of the bend (m), where :math:`\theta = 0`.
    y_min, y_max : float
        The bent region (m), ``y_min <= y_max``.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        The bent points, metres.

    Raises
    ------
    ValueError
        If ``points`` is not ``(N, 3)``, a parameter is not finite, or
        ``y_min > y_max``.

    See Also
    --------
    bend_jacobian : its Jacobian.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> out = bend([[0.0, np.pi / 2, 0.0]], 1.0, 0.0, 0.0, np.pi / 2)
    >>> np.round(out, 12)
    array([[0., 1., 1.]])
    """
    points = _check_points(points)
    k, y0, y_min, y_max = _check_bend(curvature, y0, y_min, y_max)
    x, y, z = points.T
    y_hat = np.clip(y, y_min, y_max)
    arm = y_hat - y0
    theta = k * arm
    c, s = np.cos(theta), np.sin(theta)
    sin_over_k = arm * np.sinc(theta / np.pi)                        # sin(theta) / k
    one_minus_cos_over_k = arm * np.sin(theta / 2.0) * np.sinc(theta / (2.0 * np.pi))
    rest = y - y_hat
    y_new = -s * z + sin_over_k + y0 + c * rest
    z_new = c * z + one_minus_cos_over_k + s * rest
    return np.stack([x, y_new, z_new], axis=1)


def bend_jacobian(points, curvature, y0, y_min, y_max):
    r"""Jacobian of :func:`bend`, shape (N, 3, 3).

    With :math:`\hat k = k` inside the bent region and 0 outside it:

    .. math::

        J = \begin{pmatrix} 1 & 0 & 0 \\
        0 & C\,(1 - \hat k z) & -S \\
        0 & S\,(1 - \hat k z) & C \end{pmatrix},
        \qquad \det J = 1 - \hat k z .

    On the region's boundary ``y == y_min`` or ``y == y_max`` the derivative
    from inside the region is returned.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Points (m).
    curvature : float
        :math:`k` (1/m).
    y0 : float
        Centre of the bend (m), where :math:`\theta = 0`.
    y_min, y_max : float
        The bent region (m), ``y_min <= y_max``.

    Returns
    -------
    numpy.ndarray, shape (N, 3, 3)
        ``J[i, a, b] = d out_a / d x_b``.

    Raises
    ------
    ValueError
        If ``points`` is not a finite ``(N, 3)``, a parameter is not finite or ``y_min > y_max``.
    TypeError
        If a parameter is not a real number.

    See Also
    --------
    bend : the deformation.
    transform_normals : normals through these Jacobians.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> J = bend_jacobian([[0.0, 0.2, 0.1]], 2.0, 0.0, -1.0, 1.0)
    >>> round(float(np.linalg.det(J[0])), 12)
    0.8
    """
    points = _check_points(points)
    k, y0, y_min, y_max = _check_bend(curvature, y0, y_min, y_max)
    y, z = points[:, 1], points[:, 2]
    inside = (y >= y_min) & (y <= y_max)
    theta = k * (np.clip(y, y_min, y_max) - y0)
    c, s = np.cos(theta), np.sin(theta)
    stretch = 1.0 - np.where(inside, k, 0.0) * z
    J = np.zeros((len(points), 3, 3))
    J[:, 0, 0] = 1.0
    J[:, 1, 1] = c * stretch
    J[:, 1, 2] = -s
    J[:, 2, 1] = s * stretch
    J[:, 2, 2] = c
    return J


# --------------------------------------------------------------------------
# normals
# --------------------------------------------------------------------------

def transform_normals(normals, jacobians, *, normalize=True):
    r"""Transform surface normals through a deformation's Jacobians (Barr 1984).

    Tangents map as :math:`t' = J t`; normals as the cofactor matrix

    .. math:: n' = \det(J)\, J^{-T} n ,

    computed without an inverse from the columns :math:`j_0, j_1, j_2` of
    :math:`J` as :math:`n' = (j_1\times j_2) n_0 + (j_2\times j_0) n_1 +
    (j_0\times j_1) n_2`, so that :math:`(J t)\cdot n' = \det(J)\,(t\cdot n)`
    even where :math:`J` is singular.

    Parameters
    ----------
    normals : array_like, shape (N, 3)
        Surface normals at the undeformed points (need not be unit).
    jacobians : array_like, shape (N, 3, 3)
        ``J[i, a, b] = d out_a / d x_b`` (as the ``*_jacobian`` functions return).
    normalize : bool, optional
        Return unit normals (default); zero normals stay zero.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        The deformed normals :math:`n'` (unit with ``normalize``).

    Raises
    ------
    ValueError
        If the shapes do not match.

    See Also
    --------
    taper_jacobian, twist_jacobian, bend_jacobian : the Jacobians.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> J = taper_jacobian([[1.0, 0.0, 0.0]], lambda z: 1.0 + z, dr=1.0)
    >>> np.round(transform_normals([[1.0, 0.0, 0.0]], J), 6)
    array([[ 0.707107,  0.      , -0.707107]])
    """
    normals = check_array(normals, "normals", shape=(None, 3))
    jacobians = check_array(jacobians, "jacobians", shape=(len(normals), 3, 3))
    j0, j1, j2 = jacobians[:, :, 0], jacobians[:, :, 1], jacobians[:, :, 2]
    out = (np.cross(j1, j2) * normals[:, 0:1] + np.cross(j2, j0) * normals[:, 1:2]
           + np.cross(j0, j1) * normals[:, 2:3])
    if normalize:
        length = np.linalg.norm(out, axis=1, keepdims=True)
        out = np.divide(out, length, out=np.zeros_like(out), where=length > 0)
    return out
