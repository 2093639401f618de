r"""Free-form deformation (自由变形, FFD), Sederberg & Parry (1986).

The object is embedded in a lattice (a parallelepiped with origin
:math:`X_0` and edge vectors :math:`S, T, U`); deforming the lattice deforms
the object.  The sheet's three steps:

1. parametrise each point in the lattice's frame,
   :math:`X = X_0 + sS + tT + uU` (a *linear* map, solved once);
2. move the control points :math:`P_{ijk}` (``control_points``);
3. evaluate the trivariate Bernstein (Bezier) volume

.. math::

    X_{ffd} = \sum_{i=0}^{l}\sum_{j=0}^{m}\sum_{k=0}^{n}
    \binom{l}{i}(1-s)^{l-i}s^i \binom{m}{j}(1-t)^{m-j}t^j
    \binom{n}{k}(1-u)^{n-k}u^k \; P_{ijk}.

The undisplaced lattice :func:`lattice_control_points` reproduces the identity
(Bernstein polynomials reproduce linear functions).  The chapter notebook is
``course/13_deformation.ipynb``.
"""

from __future__ import annotations

import numpy as np
from scipy.special import comb

from animlib._validation import check_array, check_scalar

__all__ = [
    "bernstein",
    "bernstein_derivative",
    "lattice_control_points",
    "ffd_parameters",
    "ffd",
    "ffd_jacobian",
    "bezier_volume",
    "bezier_volume_jacobian",
]

_CHUNK = 8192


def bernstein(degree, s):
    r"""Bernstein basis :math:`B_i^n(s) = \binom{n}{i}(1-s)^{n-i}s^i`, shape (N, degree + 1).

    .. math::

        B_i^n(s) = \binom{n}{i} (1 - s)^{n - i} s^i, \qquad i = 0, \dots, n

    Parameters
    ----------
    degree : int
        :math:`n \ge 0`.
    s : array_like, shape (N,)
        Parameters, usually in ``[0, 1]``.

    Returns
    -------
    numpy.ndarray, shape (N, degree + 1)
        ``B[k, i]`` = :math:`B_i^n(s_k)`.

    Raises
    ------
    ValueError
        If ``degree < 0`` or ``s`` is not a finite ``(N,)``.
    TypeError
        If ``degree`` is not an integer.

    See Also
    --------
    bernstein_derivative : the derivatives.
    bezier_volume : the trivariate sum.
    course/13_deformation.ipynb : the deformation chapter (FFD).

    Examples
    --------
    >>> bernstein(2, np.array([0.5]))
    array([[0.25, 0.5 , 0.25]])
    """
    degree = check_scalar(degree, "degree", low=0, integer=True)
    s = check_array(s, "s", shape=(None,))[:, None]
    i = np.arange(degree + 1)
    return comb(degree, i) * s ** i * (1.0 - s) ** (degree - i)


def bernstein_derivative(degree, s):
    r"""Derivatives :math:`dB_i^n/ds = n (B_{i-1}^{n-1} - B_i^{n-1})`, shape (N, degree + 1).

    .. math::

        \frac{d B_i^n}{ds} = n\,\bigl(B_{i-1}^{n-1}(s) - B_i^{n-1}(s)\bigr), \qquad B_{-1}^{n-1} = B_n^{n-1} = 0

    Parameters
    ----------
    degree : int
        :math:`n \ge 0` (degree 0 has zero derivatives).
    s : array_like, shape (N,)
        Parameters.

    Returns
    -------
    numpy.ndarray, shape (N, degree + 1)
        ``dB[k, i]`` = :math:`dB_i^n/ds` at :math:`s_k`.

    Raises
    ------
    ValueError
        If ``degree < 0`` or ``s`` is not a finite ``(N,)``.
    TypeError
        If ``degree`` is not an integer.

    See Also
    --------
    bernstein : the basis.
    bezier_volume_jacobian : uses these derivatives.
    course/13_deformation.ipynb : the deformation chapter (FFD).

    Examples
    --------
    >>> bernstein_derivative(2, np.array([0.5]))
    array([[-1.,  0.,  1.]])
    """
    degree = check_scalar(degree, "degree", low=0, integer=True)
    s = check_array(s, "s", shape=(None,))
    out = np.zeros((len(s), degree + 1))
    if degree == 0:
        return out
    low = bernstein(degree - 1, s)
    out[:, 1:] += degree * low
    out[:, :-1] -= degree * low
    return out


def _check_axes(axes):
    axes = check_array(axes, "axes", shape=(3, 3))
    lengths = np.linalg.norm(axes, axis=1)
    det = np.linalg.det(axes)
    if np.min(lengths) == 0.0 or abs(det) <= 1e-12 * np.prod(lengths):
        raise ValueError("Expected `axes` (rows S, T, U) to span a parallelepiped of non-zero "
                         f"volume, got det = {det:.3g} (a degenerate lattice)")
    return axes


def _check_control_points(control_points, name="control_points"):
    control_points = check_array(control_points, name, shape=(None, None, None, 3))
    if min(control_points.shape[:3]) < 2:
        raise ValueError(f"Expected `{name}` to have at least 2 control points along each "
                         f"lattice direction (degree >= 1), got shape {control_points.shape}")
    return control_points


def lattice_control_points(origin, axes, shape):
    r"""The undisplaced control points :math:`P_{ijk} = X_0 + \frac il S + \frac jm T + \frac kn U`.

    .. math::

        P_{ijk} = X_0 + \frac{i}{l} S + \frac{j}{m} T + \frac{k}{n} U

    Parameters
    ----------
    origin : array_like, shape (3,)
        The lattice corner :math:`X_0`, metres.
    axes : array_like, shape (3, 3)
        Rows S, T, U (the lattice's edges, m).
    shape : sequence of 3 int
        ``(l + 1, m + 1, n + 1)``, each >= 2.

    Returns
    -------
    numpy.ndarray, shape (l + 1, m + 1, n + 1, 3)
        The control points :math:`P_{ijk}`, metres.

    Raises
    ------
    ValueError
        If ``origin`` is not a finite ``(3,)`` or ``axes`` is not a finite
        ``(3, 3)`` spanning a non-zero volume, or a count in ``shape`` is below 2.
    TypeError
        If ``shape`` is not 3 integer counts.

    See Also
    --------
    ffd : deform with the (moved) control points.
    course/13_deformation.ipynb : the deformation chapter (FFD).

    Examples
    --------
    >>> P = lattice_control_points([0, 0, 0], np.eye(3), (2, 3, 4))
    >>> P.shape, P[1, 2, 3].tolist()
    ((2, 3, 4, 3), [1.0, 1.0, 1.0])
    """
    origin = check_array(origin, "origin", shape=(3,))
    axes = _check_axes(axes)
    if not isinstance(shape, (list, tuple, np.ndarray)) or len(shape) != 3:
        raise TypeError(f"Expected `shape` to be 3 control point counts, got {shape!r}")
    shape = tuple(check_scalar(n, "shape", low=2, integer=True) for n in shape)
    s, t, u = np.meshgrid(*(np.linspace(0.0, 1.0, n) for n in shape), indexing="ij")
    return origin + s[..., None] * axes[0] + t[..., None] * axes[1] + u[..., None] * axes[2]


def ffd_parameters(points, origin, axes):
    r"""Step 1: the lattice coordinates :math:`(s, t, u)` of each point, shape (N, 3).

    .. math::

        s = \frac{(T\times U)\cdot(X - X_0)}{(T\times U)\cdot S}, \quad
        t = \frac{(S\times U)\cdot(X - X_0)}{(S\times U)\cdot T}, \quad
        u = \frac{(S\times T)\cdot(X - X_0)}{(S\times T)\cdot U},

    i.e. :math:`(s, t, u) = (X - X_0)\,A^{-1}` with :math:`A` the matrix of rows
    S, T, U.  Points inside the lattice have all three in [0, 1].

    Parameters
    ----------
    points : array_like, shape (N, 3)
        World points, metres.
    origin : array_like, shape (3,)
        The lattice corner :math:`X_0`, metres.
    axes : array_like, shape (3, 3)
        Rows S, T, U: the lattice's edges, metres (non-degenerate).

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        :math:`(s, t, u)` of each point.

    Raises
    ------
    ValueError
        If ``origin`` is not a finite ``(3,)`` or ``axes`` is not a finite
        ``(3, 3)`` spanning a non-zero volume, or ``points`` is not a finite ``(N, 3)``.

    See Also
    --------
    ffd : steps 1 to 3 together.
    bezier_volume : step 3.
    course/13_deformation.ipynb : the deformation chapter (FFD).

    Examples
    --------
    >>> ffd_parameters([[1.0, 1.0, 3.0]], [0, 0, 0], np.diag([2.0, 4.0, 6.0]))
    array([[0.5 , 0.25, 0.5 ]])
    """
    points = check_array(points, "points", shape=(None, 3))
    origin = check_array(origin, "origin", shape=(3,))
    axes = _check_axes(axes)
    return (points - origin) @ np.linalg.inv(axes)


def _bernstein_rows(degree, s, t, out):
    """Bernstein basis by de Casteljau's recurrence into ``out`` (degree + 1, n), rows contiguous."""
    out[0] = 1.0
    for d in range(1, degree + 1):
        np.multiply(s, out[d - 1], out=out[d])
        for i in range(d - 1, 0, -1):
            out[i] *= t
            out[i] += s * out[i - 1]
        out[0] *= t
    return out


def bezier_volume(stu, control_points):
    r"""Step 3: evaluate the trivariate Bernstein volume at parameters ``stu`` (N, 3).

    .. math::

        X(s, t, u) = \sum_{i=0}^{l} \sum_{j=0}^{m} \sum_{k=0}^{n} B_i^l(s)\, B_j^m(t)\, B_k^n(u)\, P_{ijk}

    Sum factorisation in blocks of 8,192 points that stay in cache, every
    array stored component-major so each operation is contiguous: the
    Bernstein values from de Casteljau's recurrence (no powers), the (t, u)
    weights times the control points in one matrix product, then the s
    weights.

    Parameters
    ----------
    stu : array_like, shape (N, 3)
        Lattice parameters :math:`(s, t, u)`.
    control_points : array_like, shape (l + 1, m + 1, n + 1, 3)
        Control points :math:`P_{ijk}`, metres.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        :math:`\sum_{ijk} B_i^l(s) B_j^m(t) B_k^n(u) P_{ijk}`, metres.

    Raises
    ------
    ValueError
        If ``stu`` is not a finite ``(N, 3)`` or ``control_points`` not a finite
        ``(l + 1, m + 1, n + 1, 3)`` with at least 2 points along each axis.

    See Also
    --------
    bezier_volume_jacobian : its derivatives.
    ffd : the full deformation.
    course/13_deformation.ipynb : the deformation chapter (FFD).

    Examples
    --------
    >>> P = lattice_control_points([0, 0, 0], np.eye(3), (4, 4, 4))
    >>> bezier_volume(np.array([[0.2, 0.5, 0.9]]), P)
    array([[0.2, 0.5, 0.9]])
    """
    stu = check_array(stu, "stu", shape=(None, 3))
    control_points = _check_control_points(control_points)
    I, J, K = control_points.shape[:3]
    flat = np.ascontiguousarray(control_points.transpose(0, 3, 1, 2).reshape(I * 3, J * K))
    out = np.empty((len(stu), 3))
    columns = np.ascontiguousarray(stu.T)
    chunk = min(_CHUNK, max(len(stu), 1))
    Bs, Bt, Bu = np.empty((I, chunk)), np.empty((J, chunk)), np.empty((K, chunk))
    W, Q, R = np.empty((J, K, chunk)), np.empty((I * 3, chunk)), np.empty((3, chunk))
    for start in range(0, len(stu), chunk):
        n = min(chunk, len(stu) - start)
        if n < chunk:                                   # the last, shorter block
            Bs, Bt, Bu = Bs[:, :n], Bt[:, :n], Bu[:, :n]
            W, Q, R = np.empty((J, K, n)), Q[:, :n], R[:, :n]
        s, t, u = (columns[k, start:start + n] for k in range(3))
        _bernstein_rows(I - 1, s, 1.0 - s, Bs)
        _bernstein_rows(J - 1, t, 1.0 - t, Bt)
        _bernstein_rows(K - 1, u, 1.0 - u, Bu)
        np.multiply(Bt[:, None, :], Bu[None, :, :], out=W)
        np.matmul(flat, W.reshape(J * K, n), out=Q)
        Q3 = Q.reshape(I, 3, n)
        np.multiply(Bs[0], Q3[0], out=R)
        for i in range(1, I):
            R += Bs[i] * Q3[i]
        out[start:start + n] = R.T
    return out


def bezier_volume_jacobian(stu, control_points):
    r"""Derivatives of :func:`bezier_volume` with respect to ``(s, t, u)``, shape (N, 3, 3).

    ``D[i, a, b] = d X_a / d stu_b``.

    Parameters
    ----------
    stu : array_like, shape (N, 3)
        Lattice parameters :math:`(s, t, u)`.
    control_points : array_like, shape (l + 1, m + 1, n + 1, 3)
        Control points, metres.

    Returns
    -------
    numpy.ndarray, shape (N, 3, 3)
        ``D[i, a, b] = d X_a / d stu_b``, metres.

    Raises
    ------
    ValueError
        If ``stu`` is not a finite ``(N, 3)`` or ``control_points`` not a finite
        ``(l + 1, m + 1, n + 1, 3)`` with at least 2 points along each axis.

    See Also
    --------
    bezier_volume : the map.
    ffd_jacobian : the Jacobian in world coordinates.
    course/13_deformation.ipynb : the deformation chapter (FFD).

    Examples
    --------
    >>> P = lattice_control_points([0, 0, 0], np.diag([2.0, 1.0, 1.0]), (3, 2, 2))
    >>> bezier_volume_jacobian(np.array([[0.3, 0.3, 0.3]]), P)[0, 0, 0]
    np.float64(2.0)
    """
    stu = check_array(stu, "stu", shape=(None, 3))
    control_points = _check_control_points(control_points)
    l, m, n = (d - 1 for d in control_points.shape[:3])
    B = [bernstein(l, stu[:, 0]), bernstein(m, stu[:, 1]), bernstein(n, stu[:, 2])]
    dB = [bernstein_derivative(l, stu[:, 0]), bernstein_derivative(m, stu[:, 1]),
          bernstein_derivative(n, stu[:, 2])]
    D = np.empty((len(stu), 3, 3))
    D[:, :, 0] = np.einsum("ni,nj,nk,ijkd->nd", dB[0], B[1], B[2], control_points)
    D[:, :, 1] = np.einsum("ni,nj,nk,ijkd->nd", B[0], dB[1], B[2], control_points)
    D[:, :, 2] = np.einsum("ni,nj,nk,ijkd->nd", B[0], B[1], dB[2], control_points)
    return D


def _check_outside(stu, outside):
    if outside not in ("extrapolate", "keep", "raise"):
        raise ValueError(f"Expected `outside` to be 'extrapolate', 'keep' or 'raise', got {outside!r}")
    mask = np.any((stu < -1e-12) | (stu > 1.0 + 1e-12), axis=1)
    if outside == "raise" and np.any(mask):
        raise ValueError(f"Expected `points` inside the lattice (0 <= s, t, u <= 1), got "
                         f"{int(mask.sum())} point(s) outside (first: index {int(np.argmax(mask))})")
    return mask


def ffd(points, origin, axes, control_points, *, outside="extrapolate"):
    r"""Free-form deformation of points by a displaced lattice (Sederberg & Parry 1986).

    .. math::

        X_{ffd} = \sum_{ijk} B_i^l(s) B_j^m(t) B_k^n(u)\, P_{ijk}, \qquad
        (s, t, u) = (X - X_0) A^{-1}.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Points to deform (m).
    origin : array_like, shape (3,)
        The lattice's corner :math:`X_0`.
    axes : array_like, shape (3, 3)
        Rows S, T, U: the undeformed lattice's edge vectors (m).
    control_points : array_like, shape (l + 1, m + 1, n + 1, 3)
        The (moved) control points :math:`P_{ijk}`; any degree >= 1 per direction.
        :func:`lattice_control_points` gives the undisplaced ones.
    outside : {"extrapolate", "keep", "raise"}, optional
        Points outside the lattice: evaluate the polynomial there (default;
        continuous, and the identity for an undisplaced lattice), leave them
        where they are (continuous only if the lattice's outer control points
        did not move), or raise ``ValueError``.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        The deformed points, metres.

    Raises
    ------
    ValueError
        If a shape is wrong, ``axes`` is degenerate (zero volume), the lattice
        has fewer than 2 control points along a direction, or (with
        ``outside="raise"``) a point lies outside.

    See Also
    --------
    ffd_jacobian, lattice_control_points, animlib.deformation.effd
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> P = lattice_control_points([0, 0, 0], np.eye(3), (2, 2, 2))
    >>> P[1, 1, 1] += [0.5, 0.5, 0.5]
    >>> ffd([[0.5, 0.5, 0.5]], [0, 0, 0], np.eye(3), P)
    array([[0.5625, 0.5625, 0.5625]])
    """
    points = check_array(points, "points", shape=(None, 3))
    control_points = _check_control_points(control_points)
    stu = ffd_parameters(points, origin, axes)
    mask = _check_outside(stu, outside)
    out = bezier_volume(stu, control_points)
    if outside == "keep":
        out[mask] = points[mask]
    return out


def ffd_jacobian(points, origin, axes, control_points):
    r"""Jacobian of :func:`ffd`, shape (N, 3, 3): :math:`J = D\,A^{-T}`.

    .. math::

        J = \frac{\partial X}{\partial (s, t, u)}\, A^{-T}, \qquad A = \begin{pmatrix} S & T & U \end{pmatrix}^T

    :math:`D = \partial X_{ffd} / \partial(s, t, u)` from the Bernstein
    derivatives; :math:`\det J` is the local volume ratio.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        World points, metres.
    origin : array_like, shape (3,)
        The lattice corner :math:`X_0`, metres.
    axes : array_like, shape (3, 3)
        Rows S, T, U: the lattice's edges, metres (non-degenerate).
    control_points : array_like, shape (l + 1, m + 1, n + 1, 3)
        The moved control points, metres.

    Returns
    -------
    numpy.ndarray, shape (N, 3, 3)
        ``J[i, a, b] = d out_a / d x_b``.

    Raises
    ------
    ValueError
        If ``origin`` is not a finite ``(3,)`` or ``axes`` is not a finite
        ``(3, 3)`` spanning a non-zero volume, ``points`` is not a finite ``(N, 3)`` or
        ``control_points`` has fewer than 2 points along an axis.

    See Also
    --------
    ffd : the map.
    animlib.deformation.barr.transform_normals : normals through the Jacobian.
    course/13_deformation.ipynb : the deformation chapter (FFD).

    Examples
    --------
    >>> P = lattice_control_points([0, 0, 0], np.eye(3), (3, 3, 3)) * 2.0
    >>> round(float(np.linalg.det(ffd_jacobian([[0.3, 0.6, 0.2]], [0, 0, 0], np.eye(3), P)[0])), 12)
    8.0
    """
    axes = _check_axes(axes)
    stu = ffd_parameters(points, origin, axes)
    D = bezier_volume_jacobian(stu, control_points)
    return D @ np.linalg.inv(axes).T
