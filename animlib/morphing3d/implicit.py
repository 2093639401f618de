"""Variational implicit surfaces and thin-plate interpolation (sheet chapter 5).

Scattered-data interpolation (散乱数据插值): given constraint points
:math:`c_1, \\dots, c_k` and values :math:`h_1, \\dots, h_k`, find the smoothest
function with :math:`f(c_i) = h_i`. "Smoothest" means least bending energy; in 2D

.. math::

    E = \\int_\\Omega f_{xx}^2 + 2 f_{xy}^2 + f_{yy}^2 \\, d\\mathbf{x},

whose minimiser (the thin-plate spline, 薄板插值) is a sum of radial basis
functions plus a linear polynomial,

.. math::

    f(\\mathbf{x}) = \\sum_j w_j \\, \\phi(\\lVert \\mathbf{x} - c_j \\rVert)
    + p_0 + \\mathbf{p} \\cdot \\mathbf{x}, \\qquad \\phi(r) = r^2 \\log r ,

with the side conditions :math:`\\sum_j w_j = 0`, :math:`\\sum_j w_j c_j = 0`.
In 3D the same energy (with all second derivatives) is minimised by
:math:`\\phi(r) = r^3` (Turk & O'Brien 1999, "Shape transformation using
variational implicit functions"): a variational implicit surface
(变分隐式曲面) is the zero set of such an ``f`` fitted to boundary constraints
(``f = 0`` on the surface) and normal constraints (points moved a small
distance along the outward normal, where ``f`` takes that distance, so that
``f`` is negative inside and positive outside, like a signed distance).

Shape transformation: either blend two fitted functions,
``(1 - t) f + t g = 0`` (the sheet's formula), or fit *one* function in 4D
with the first shape's constraints at ``w = 0`` and the second's at ``w = 1``,
and slice it at ``w = t`` (Turk & O'Brien's method; it changes topology
smoothly, e.g. a sphere into a torus).

Evaluation is chunked (cache-sized blocks of ``|x|^2 + |c|^2 - 2 x.c``
matrix products); :func:`evaluate_grid` evaluates on a grid coarse to fine and
computes exact values only near the zero set (a narrow band), which is what
marching cubes needs. The chapter notebook is ``course/05_morphing_3d.ipynb``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.spatial import cKDTree

from animlib._validation import check_array, check_scalar

__all__ = [
    "RBFInterpolant",
    "fit_rbf",
    "thin_plate_2d",
    "thin_plate_values",
    "variational_implicit",
    "normal_constraints",
    "Implicit4D",
    "implicit_morph_4d",
    "blend_implicit",
    "evaluate_grid",
    "extract_surface",
]

_KERNELS = {"thin_plate": 2, "cubic": 3}
_CHUNK = 256


def _kernel(r2, kernel):
    """phi(r) from squared distances ``r2`` (in place where possible)."""
    np.maximum(r2, 0.0, out=r2)
    if kernel == "cubic":
        r = np.sqrt(r2)
        r2 *= r
        return r2
    # thin plate: r^2 log r = 0.5 r^2 log r^2, with phi(0) = 0
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 0.5 * r2 * np.log(r2)
    out[r2 == 0.0] = 0.0
    return out


def _squared_distances(x, centres, centre_norms):
    """|x - c|^2 for x (m, d), centres (k, d) via one matrix product."""
    r2 = x @ (-2.0 * centres.T)
    r2 += np.einsum("ij,ij->i", x, x)[:, None]
    r2 += centre_norms[None, :]
    return r2


@dataclass(frozen=True)
class RBFInterpolant:
    """A fitted radial-basis interpolant ``f(x) = sum_j w_j phi(|x - c_j|) + p0 + p.x``.

    Coordinates are stored shifted and scaled (``(x - shift) / scale``) for
    conditioning; the interpolant itself does not depend on that choice.
    Call it on points of shape ``(..., d)``; the result has shape ``(...)``.

    Attributes
    ----------
    centres : ndarray, shape (k, d)
        The constraint points (original coordinates).
    weights : ndarray, shape (k,)
        RBF weights ``w_j`` (for the normalised coordinates).
    poly : ndarray, shape (d + 1,)
        ``(p0, p_1, ..., p_d)`` for the normalised coordinates.
    kernel : {"thin_plate", "cubic"}
        :math:`\\phi(r) = r^2 \\log r` (2D) or :math:`\\phi(r) = r^3` (3D).
    shift, scale : ndarray, float
        The normalisation.

    See Also
    --------
    fit_rbf : fit one.
    scipy.interpolate.RBFInterpolator : SciPy's equivalent.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.
    """

    centres: np.ndarray
    weights: np.ndarray
    poly: np.ndarray
    kernel: str
    shift: np.ndarray
    scale: float

    @property
    def dim(self):
        """The dimension ``d`` of the domain."""
        return self.centres.shape[1]

    def __call__(self, x, *, chunk=_CHUNK):
        """Evaluate at ``x`` of shape ``(..., d)``; returns shape ``(...)``."""
        x = check_array(x, "x", (..., self.dim))
        flat = (x.reshape(-1, self.dim) - self.shift) / self.scale
        local = (self.centres - self.shift) / self.scale
        norms = np.einsum("ij,ij->i", local, local)
        out = np.empty(len(flat))
        for start in range(0, len(flat), chunk):  # chunks of points (cache-sized)
            block = flat[start:start + chunk]
            phi = _kernel(_squared_distances(block, local, norms), self.kernel)
            out[start:start + chunk] = phi @ self.weights + self.poly[0] + block @ self.poly[1:]
        return out.reshape(x.shape[:-1])

    def gradient(self, x, *, chunk=_CHUNK):
        """The gradient of ``f`` at ``x`` of shape ``(..., d)``; returns ``(..., d)``."""
        x = check_array(x, "x", (..., self.dim))
        flat = (x.reshape(-1, self.dim) - self.shift) / self.scale
        local = (self.centres - self.shift) / self.scale
        norms = np.einsum("ij,ij->i", local, local)
        out = np.empty_like(flat)
        for start in range(0, len(flat), chunk):
            block = flat[start:start + chunk]
            r2 = np.maximum(_squared_distances(block, local, norms), 0.0)
            if self.kernel == "cubic":
                dphi_over_r = 3.0 * np.sqrt(r2)  # phi'(r)/r = 3 r
            else:
                with np.errstate(divide="ignore"):
                    dphi_over_r = np.where(r2 > 0, np.log(np.where(r2 > 0, r2, 1.0)) + 1.0, 0.0)
            a = dphi_over_r * self.weights[None, :]
            out[start:start + chunk] = (block * a.sum(1)[:, None] - a @ local + self.poly[1:])
        return (out / self.scale).reshape(x.shape)


def _check_constraints(points, values, name_points="points", name_values="values"):
    points = check_array(points, name_points, (None, None))
    k, d = points.shape
    values = check_array(values, name_values, (k,))
    if k < d + 1:
        raise ValueError(
            f"Expected `{name_points}` to hold at least {d + 1} constraint points in {d}D, got {k}"
        )
    extent = float(np.max(np.ptp(points, axis=0))) if k else 0.0
    tol = 1e-9 * max(extent, 1e-300)
    pairs = cKDTree(points).query_pairs(tol, output_type="ndarray")
    if len(pairs):
        i, j = (int(v) for v in pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))][0])
        if values[i] != values[j]:
            raise ValueError(
                f"Expected distinct `{name_points}`: constraint points {i} and {j} coincide "
                f"with contradictory `{name_values}` {float(values[i])!r} and {float(values[j])!r} "
                f"({len(pairs)} coincident pair(s) in all)"
            )
        raise ValueError(
            f"Expected distinct `{name_points}`: constraint points {i} and {j} coincide "
            f"({len(pairs)} coincident pair(s) in all); remove the duplicates"
        )
    centred = points - points.mean(axis=0)
    if np.linalg.matrix_rank(centred, tol=1e-9 * max(extent, 1e-300)) < d:
        raise ValueError(
            f"Expected `{name_points}` to span {d}D (the linear polynomial needs {d + 1} points "
            f"in general position), got points that lie in a lower-dimensional subspace"
        )
    return points, values


def fit_rbf(points, values, kernel="cubic"):
    """Fit ``f(x) = sum_j w_j phi(|x - c_j|) + p0 + p.x`` with ``f(points) = values``.

    Solves the symmetric saddle-point system

    .. math::

        \\begin{pmatrix} \\Phi & P \\\\ P^T & 0 \\end{pmatrix}
        \\begin{pmatrix} w \\\\ p \\end{pmatrix} =
        \\begin{pmatrix} h \\\\ 0 \\end{pmatrix},
        \\qquad \\Phi_{ij} = \\phi(\\lVert c_i - c_j \\rVert),\\;
        P = (1, c_i^T).

    Parameters
    ----------
    points : array_like, shape (k, d)
        Distinct constraint points, spanning ``d`` dimensions.
    values : array_like, shape (k,)
        ``h_i``.
    kernel : {"cubic", "thin_plate"}
        ``phi(r) = r^3`` or ``r^2 log r``.

    Returns
    -------
    RBFInterpolant
        The fitted interpolant; call it on points ``(..., d)``.

    Raises
    ------
    ValueError
        Wrong shapes, non-finite input, coincident points (naming their
        indices, and saying when their values contradict each other), or points
        in a lower-dimensional subspace.

    See Also
    --------
    thin_plate_2d : the 2D thin-plate spline.
    variational_implicit : the 3D implicit surface.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.

    Examples
    --------
    >>> f = fit_rbf([[0, 0], [1, 0], [0, 1], [1, 1]], [0.0, 1.0, 1.0, 3.0])
    >>> round(float(f([1.0, 1.0])), 12)
    3.0
    """
    if kernel not in _KERNELS:
        raise ValueError(f"Expected `kernel` to be one of {sorted(_KERNELS)}, got {kernel!r}")
    points, values = _check_constraints(points, values)
    k, d = points.shape
    shift = points.mean(axis=0)
    scale = float(np.sqrt(np.mean(np.sum((points - shift) ** 2, axis=1))))
    local = (points - shift) / scale
    norms = np.einsum("ij,ij->i", local, local)
    system = np.zeros((k + d + 1, k + d + 1))
    system[:k, :k] = _kernel(_squared_distances(local, local, norms), kernel)
    np.fill_diagonal(system[:k, :k], 0.0)
    system[:k, k] = 1.0
    system[:k, k + 1:] = local
    system[k:, :k] = system[:k, k:].T
    rhs = np.concatenate([values, np.zeros(d + 1)])
    try:
        solution = scipy.linalg.solve(system, rhs, assume_a="sym", check_finite=False)
    except (np.linalg.LinAlgError, scipy.linalg.LinAlgError) as exc:  # pragma: no cover
        raise ValueError("The constraint system is singular: check `points` for duplicates") from exc
    return RBFInterpolant(points.copy(), solution[:k], solution[k:], kernel, shift, scale)


def thin_plate_2d(points, values):
    """Thin-plate interpolation in 2D: the minimiser of the sheet's bending energy.

    .. math::

        \\min_f E = \\int f_{xx}^2 + 2 f_{xy}^2 + f_{yy}^2
        \\quad\\text{s.t.}\\quad f(c_i) = h_i ,

        f(\\mathbf{x}) = \\sum_j w_j \\lVert \\mathbf{x} - c_j \\rVert^2
        \\log \\lVert \\mathbf{x} - c_j \\rVert + p_0 + p_1 x + p_2 y .

    Parameters
    ----------
    points : array_like, shape (k, 2)
        Distinct constraint points ``c_i``, not all on one line (``k >= 3``).
    values : array_like, shape (k,)
        Heights ``h_i``.

    Returns
    -------
    RBFInterpolant
        A callable ``f(x)`` for ``x`` of shape ``(..., 2)`` returning ``(...)``.

    Raises
    ------
    ValueError
        Wrong shapes, NaN, coincident points (naming the indices) or collinear points.

    See Also
    --------
    scipy.interpolate.RBFInterpolator : ``kernel="thin_plate_spline"`` is the same function.
    variational_implicit : the same energy in 3D.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.

    Examples
    --------
    A plane is reproduced exactly (it has zero bending energy):

    >>> f = thin_plate_2d([[0, 0], [1, 0], [0, 1], [0.3, 0.8]], [1.0, 3.0, 0.0, 0.8])
    >>> round(float(f([0.5, 0.5])), 12)  # 1 + 2 x - y
    1.5
    """
    points = check_array(points, "points", (None, 2))
    return fit_rbf(points, values, kernel="thin_plate")


def thin_plate_values(points, values, x):
    """Fit the 2D thin plate to ``(points, values)`` and evaluate it at ``x`` (..., 2).

    The array-in, array-out form of :func:`thin_plate_2d` (what the chapter's
    exercise asks for).

    Parameters
    ----------
    points : array_like, shape (k, 2)
        Constraint points, distinct and not all collinear.
    values : array_like, shape (k,)
        Values :math:`h_i` at the points.
    x : array_like, shape (..., 2)
        Query points.

    Returns
    -------
    numpy.ndarray, shape (...)
        The thin-plate spline at ``x``.

    Raises
    ------
    ValueError
        As `thin_plate_2d` (wrong shapes, NaN, coincident or collinear points),
        or if ``x`` does not end in 2.

    See Also
    --------
    thin_plate_2d : the fitted interpolant.
    scipy.interpolate.RBFInterpolator : ``kernel="thin_plate_spline"``.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.

    Examples
    --------
    >>> thin_plate_values([[0, 0], [1, 0], [0, 1]], [0.0, 1.0, 2.0], [[1.0, 1.0]]).round(12).tolist()
    [3.0]
    """
    return thin_plate_2d(points, values)(x)


def normal_constraints(points, normals, offset, side="outside"):
    """Off-surface constraints: points moved by ``offset`` along the unit normals.

    Outside points ``p + offset n`` get value ``+offset``, inside points
    ``p - offset n`` get ``-offset`` (``f`` then approximates a signed distance
    near the surface).

    Parameters
    ----------
    points, normals : array_like, shape (k, 3)
        Surface points and outward normals (normalised here; zero normals are refused).
    offset : float
        Distance along the normal, > 0.
    side : {"outside", "inside", "both"}
        Off-surface points outside, inside or on both sides.

    Returns
    -------
    (points, values) : ndarray (m, 3), ndarray (m,)
        The moved points (metres) and their values :math:`\\pm` ``offset``.

    Raises
    ------
    ValueError
        If ``points`` is not 2-D, ``normals`` not of its shape, a normal is
        zero, ``offset <= 0``, ``side`` unknown or a value is not finite.

    See Also
    --------
    variational_implicit : fits these constraints.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.

    Examples
    --------
    >>> p, v = normal_constraints([[1.0, 0, 0]], [[2.0, 0, 0]], 0.1)
    >>> p.tolist(), v.tolist()
    ([[1.1, 0.0, 0.0]], [0.1])
    """
    points = check_array(points, "points", (None, None))
    normals = check_array(normals, "normals", points.shape)
    offset = check_scalar(offset, "offset", low=0.0, low_inclusive=False)
    if side not in ("outside", "inside", "both"):
        raise ValueError(f"Expected `side` to be 'outside', 'inside' or 'both', got {side!r}")
    length = np.linalg.norm(normals, axis=1)
    if np.any(length < 1e-12):
        bad = np.flatnonzero(length < 1e-12)
        raise ValueError(f"Expected `normals` to be non-zero, got zero normals at indices {bad[:5].tolist()}")
    unit = normals / length[:, None]
    signs = {"outside": [1.0], "inside": [-1.0], "both": [1.0, -1.0]}[side]
    new_points = np.concatenate([points + s * offset * unit for s in signs])
    new_values = np.concatenate([np.full(len(points), s * offset) for s in signs])
    return new_points, new_values


def _default_offset(points):
    return 0.01 * float(np.linalg.norm(np.ptp(points, axis=0)))


def variational_implicit(points, values, normals=None, *, offset=None, side="outside"):
    """A variational implicit function in 3D (Turk & O'Brien 1999), zero on the surface.

    .. math::

        f(\\mathbf{x}) = \\sum_j w_j \\lVert \\mathbf{x} - c_j \\rVert^3
        + p_0 + \\mathbf{p}\\cdot\\mathbf{x}, \\qquad f(c_j) = h_j ,

    with boundary constraints (``values == 0`` on the surface) and, when
    ``normals`` are given, normal constraints: each point moved by ``offset``
    along its outward normal with value ``+offset`` (``side="outside"``;
    ``"inside"`` and ``"both"`` add ``-offset`` points inside). ``f < 0``
    inside, ``f > 0`` outside.

    Parameters
    ----------
    points : array_like, shape (k, 3)
        Constraint points.
    values : array_like, shape (k,)
        Values of ``f`` at ``points`` (zeros for points on the surface).
    normals : array_like, shape (k, 3), optional
        Outward normals at ``points``.
    offset : float, optional
        Normal-constraint distance; default 1 % of the bounding-box diagonal.
    side : {"outside", "inside", "both"}
        Where the normal constraints go (see `normal_constraints`).

    Returns
    -------
    RBFInterpolant
        A callable ``f(x)`` for ``x`` of shape ``(..., 3)``.

    Raises
    ------
    ValueError
        Wrong shapes, NaN, zero normals, coincident constraints (naming the
        indices; in the numbering of ``points`` followed by the offset points),
        contradictory values at coincident points, coplanar points.

    See Also
    --------
    implicit_morph_4d, blend_implicit : shape transformation with it.
    extract_surface : its zero set as a mesh.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.

    Examples
    --------
    >>> d = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1.0]])
    >>> f = variational_implicit(d, np.zeros(6), normals=d)
    >>> bool(f([0.0, 0.0, 0.0]) < 0 < f([2.0, 0.0, 0.0]))
    True
    """
    points = check_array(points, "points", (None, 3))
    values = check_array(values, "values", (len(points),))
    if normals is not None:
        offset = _default_offset(points) if offset is None else offset
        extra_points, extra_values = normal_constraints(points, normals, offset, side)
        extra_values = extra_values + np.tile(values, len(extra_values) // len(points))
        points = np.concatenate([points, extra_points])
        values = np.concatenate([values, extra_values])
    return fit_rbf(points, values, kernel="cubic")


@dataclass(frozen=True)
class Implicit4D:
    """Turk & O'Brien's 4D implicit function ``F(x, t)``; ``F(., 0)`` and ``F(., 1)`` are the shapes.

    Call ``F(x, t)`` with ``x`` of shape ``(..., 3)`` and a scalar ``t`` (or
    ``t`` broadcastable to ``x.shape[:-1]``); ``F.at(t)`` is the 3D callable
    of the in-between at ``t``.

    Attributes
    ----------
    interpolant : RBFInterpolant
        The fitted 4D function of ``(x, y, z, w)``.
    time_scale : float
        The ``w`` of shape B (shape A is at ``w = 0``).

    See Also
    --------
    implicit_morph_4d : build one.
    extract_surface : mesh of ``F.at(t)``.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.
    """

    interpolant: RBFInterpolant
    time_scale: float

    def __call__(self, x, t):
        """Evaluate ``F(x, t)``; returns shape ``x.shape[:-1]``."""
        x = check_array(x, "x", (..., 3))
        t = check_array(t, "t", None)
        tt = np.broadcast_to(t * self.time_scale, x.shape[:-1])
        return self.interpolant(np.concatenate([x, tt[..., None]], axis=-1))

    def at(self, t):
        """The 3D function ``x -> F(x, t)``."""
        t = check_scalar(t, "t")
        return lambda x: self(x, t)


def implicit_morph_4d(points_a, normals_a, points_b, normals_b, *, offset=None, time_scale=1.0):
    """Shape transformation by one variational implicit function in 4D (Turk & O'Brien 1999).

    The constraints of shape A are placed at ``w = 0`` and those of shape B at
    ``w = time_scale``; ``F(x, w)`` uses :math:`\\phi(r) = r^3` in 4D with a
    linear polynomial. The in-between at ``t`` is :math:`\\{x : F(x, t) = 0\\}`.

    Parameters
    ----------
    points_a, normals_a : array_like, shape (k, 3)
        Surface points and outward normals of shape A.
    points_b, normals_b : array_like, shape (m, 3)
        The same for shape B.
    offset : float, optional
        Normal-constraint distance; default 1 % of the joint bounding-box diagonal.
    time_scale : float
        Distance in ``w`` between the two shapes, > 0 (larger: the shapes
        influence each other less).

    Returns
    -------
    Implicit4D
        ``F(x, t)``; ``F.at(t)`` is the in-between's implicit function.

    Raises
    ------
    ValueError
        If a point set is not ``(k, 3)``, its normals not of the same shape, a
        normal is zero, ``offset`` or ``time_scale`` is not positive, or a value
        is not finite.

    See Also
    --------
    blend_implicit : the sheet's ``(1 - t) f + t g``.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.

    Examples
    --------
    >>> d = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1.0]])
    >>> F = implicit_morph_4d(d, d, 2 * d, d)
    >>> round(float(F(d[0], 0.0)), 9), round(float(F(2 * d[0], 1.0)), 9)
    (0.0, 0.0)
    """
    points_a = check_array(points_a, "points_a", (None, 3))
    normals_a = check_array(normals_a, "normals_a", points_a.shape)
    points_b = check_array(points_b, "points_b", (None, 3))
    normals_b = check_array(normals_b, "normals_b", points_b.shape)
    time_scale = check_scalar(time_scale, "time_scale", low=0.0, low_inclusive=False)
    if offset is None:
        offset = _default_offset(np.concatenate([points_a, points_b]))
    blocks, values = [], []
    for points, normals, w in ((points_a, normals_a, 0.0), (points_b, normals_b, time_scale)):
        extra, extra_values = normal_constraints(points, normals, offset)
        p = np.concatenate([points, extra])
        blocks.append(np.concatenate([p, np.full((len(p), 1), w)], axis=1))
        values.append(np.concatenate([np.zeros(len(points)), extra_values]))
    return Implicit4D(fit_rbf(np.concatenate(blocks), np.concatenate(values), "cubic"), time_scale)


def blend_implicit(f, g, t):
    """The sheet's in-between ``(1 - t) f + t g`` of two implicit functions, as a callable.

    Parameters
    ----------
    f, g : callable
        Implicit functions of ``x`` (``(..., 3)`` -> ``(...)``), zero on the surfaces.
    t : float
        In ``[0, 1]``.

    Returns
    -------
    callable
        :math:`x \\mapsto (1 - t) f(x) + t g(x)`.

    Raises
    ------
    TypeError
        If ``f`` or ``g`` is not callable.
    ValueError
        If ``t`` is outside ``[0, 1]``.

    See Also
    --------
    implicit_morph_4d : one 4D function instead of a blend.
    extract_surface : mesh of the in-between.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.

    Examples
    --------
    >>> h = blend_implicit(lambda x: x[..., 0] - 1, lambda x: x[..., 0] - 3, 0.5)
    >>> float(h(np.array([2.0, 0, 0])))
    0.0
    """
    if not (callable(f) and callable(g)):
        raise TypeError("Expected `f` and `g` to be callables of x")
    t = check_scalar(t, "t", low=0.0, high=1.0)
    return lambda x: (1.0 - t) * np.asarray(f(x)) + t * np.asarray(g(x))


def _check_bounds(lower, upper, resolution):
    lower = check_array(lower, "lower", (3,))
    upper = check_array(upper, "upper", (3,))
    if np.any(upper <= lower):
        raise ValueError(f"Expected `upper` > `lower` on every axis, got {lower} and {upper}")
    resolution = check_scalar(resolution, "resolution", low=2, integer=True)
    return lower, upper, resolution


def _interp_matrix(coarse, fine):
    """Dense 1D linear interpolation matrix from node indices ``coarse`` to ``fine``."""
    j = np.clip(np.searchsorted(coarse, fine, side="right") - 1, 0, len(coarse) - 2)
    a = (fine - coarse[j]) / (coarse[j + 1] - coarse[j])
    matrix = np.zeros((len(fine), len(coarse)))
    matrix[np.arange(len(fine)), j] = 1.0 - a
    matrix[np.arange(len(fine)), j + 1] += a
    return matrix


def _flag_cells(values, sign_change_only=False):
    """Cells (between neighbouring nodes) that may hold the zero set.

    A cell is flagged when its corner values change sign or, unless
    ``sign_change_only``, come closer to zero than their spread.
    """
    n0, n1, n2 = (m - 1 for m in values.shape)
    low = values[:n0, :n1, :n2].copy()
    high = low.copy()
    for i in (0, 1):
        for j in (0, 1):
            for k in (0, 1):
                if i or j or k:
                    corner = values[i:i + n0, j:j + n1, k:k + n2]
                    np.minimum(low, corner, out=low)
                    np.maximum(high, corner, out=high)
    flags = (low <= 0) & (high >= 0)
    if not sign_change_only:
        flags |= np.minimum(np.abs(low), np.abs(high)) < (high - low)
    return flags


def evaluate_grid(f, lower, upper, resolution, *, narrow_band=True, coarse_stride=8):
    """Sample ``f`` on a ``resolution^3`` grid, exactly near the zero set.

    With ``narrow_band=False`` every node is evaluated (chunked). With
    ``narrow_band=True`` the grid is evaluated coarse to fine (strides
    ``coarse_stride, coarse_stride / 2, ..., 1``): on the coarser levels a
    cell is refined only if its corner values change sign or come closer to
    zero than their spread; on the finest level, the corners of every cell
    whose values change sign are evaluated, repeatedly, until the sign-change
    cells (the ones marching cubes uses) all have exact corners. Elsewhere the
    values are interpolated trilinearly from the coarser level. Marching cubes of the
    result equals that of the dense grid for smooth functions; the nodes not
    evaluated exactly are reported in the returned mask.

    Parameters
    ----------
    f : callable
        ``(..., 3) -> (...)``.
    lower, upper : array_like, shape (3,)
        Corners of the box (m).
    resolution : int
        Nodes per axis, >= 2.
    narrow_band : bool
        Evaluate exactly only near the zero set (default) or everywhere.
    coarse_stride : int
        A power of two >= 1.

    Returns
    -------
    values : ndarray, shape (resolution, resolution, resolution)
        ``values[i, j, k] = f(lower + (i, j, k) * spacing)``.
    exact : ndarray of bool, same shape
        Where ``f`` was evaluated (all True for a dense grid).
    spacing : ndarray, shape (3,)
        Node spacing per axis, metres.

    Raises
    ------
    TypeError
        If ``f`` is not callable or ``resolution``/``coarse_stride`` not an
        integer.
    ValueError
        If ``upper <= lower`` on an axis, ``resolution < 2`` or
        ``coarse_stride`` is not a power of two.

    See Also
    --------
    extract_surface : marching cubes of the grid.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.

    Examples
    --------
    >>> values, exact, spacing = evaluate_grid(lambda x: np.linalg.norm(x, axis=-1) - 1,
    ...                                        [-1.5] * 3, [1.5] * 3, 33)
    >>> bool(np.all(exact[np.abs(values) < 0.1]))
    True
    """
    if not callable(f):
        raise TypeError("Expected `f` to be a callable of x (..., 3)")
    lower, upper, n = _check_bounds(lower, upper, resolution)
    coarse_stride = check_scalar(coarse_stride, "coarse_stride", low=1, integer=True)
    if coarse_stride & (coarse_stride - 1):
        raise ValueError(f"Expected `coarse_stride` to be a power of two, got {coarse_stride}")
    spacing = (upper - lower) / (n - 1)
    axes = [lower[a] + spacing[a] * np.arange(n) for a in range(3)]

    def eval_nodes(idx):  # idx (m, 3) integer node indices
        return np.asarray(f(lower + idx * spacing), dtype=float).reshape(len(idx))

    if not narrow_band or coarse_stride == 1:
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
        values = np.asarray(f(grid), dtype=float).reshape(n, n, n)
        return values, np.ones(values.shape, bool), spacing
    stride = coarse_stride
    nodes = np.unique(np.r_[0:n:stride, n - 1])
    idx = np.stack(np.meshgrid(nodes, nodes, nodes, indexing="ij"), -1).reshape(-1, 3)
    values = eval_nodes(idx).reshape((len(nodes),) * 3)
    exact = np.ones(values.shape, bool)
    while stride > 1:
        stride //= 2
        fine = np.unique(np.r_[0:n:stride, n - 1])
        m = _interp_matrix(nodes, fine)
        new = np.einsum("ai,bj,ck,ijk->abc", m, m, m, values, optimize=True)
        is_old = np.isin(fine, nodes)
        old = np.ix_(is_old, is_old, is_old)
        new[old] = values
        new_exact = np.zeros(new.shape, bool)
        new_exact[old] = exact
        while True:  # grow the exact region until every flagged cell has exact corners
            flags = _flag_cells(new, sign_change_only=stride == 1)
            todo = np.zeros(new.shape, bool)
            for i in (0, 1):
                for j in (0, 1):
                    for k in (0, 1):
                        todo[i:i + flags.shape[0], j:j + flags.shape[1], k:k + flags.shape[2]] |= flags
            todo &= ~new_exact
            if not todo.any():
                break
            new[todo] = eval_nodes(fine[np.argwhere(todo)])
            new_exact |= todo
        values, exact, nodes = new, new_exact, fine
    return values, exact, spacing


def extract_surface(f, lower, upper, resolution, *, narrow_band=True, level=0.0, inside_above=False):
    """Triangle mesh of ``{x : f(x) = level}`` by marching cubes (scikit-image).

    Parameters
    ----------
    f : callable or ndarray
        An implicit function ``(..., 3) -> (...)``, or an already sampled
        ``(n, n, n)`` grid on the box.
    lower, upper : array_like, shape (3,)
        Corners of the box, metres.
    resolution : int
        Nodes per axis (ignored for a sampled grid).
    narrow_band : bool
        See :func:`evaluate_grid`.
    level : float
        The iso-value (0 for a signed distance).
    inside_above : bool
        True when the inside is where ``f > level`` (a density); the triangles
        are then flipped so that they still face outward.

    Returns
    -------
    V : ndarray (nv, 3)
        Vertices in world coordinates (m).
    F : ndarray (nf, 3)
        Triangles, counter-clockwise seen from outside.

    Raises
    ------
    ValueError
        If the level set does not cross the grid.

    See Also
    --------
    evaluate_grid : the grid sampling.
    skimage.measure.marching_cubes : the mesher used.
    course/05_morphing_3d.ipynb : the 3D morphing chapter.

    Examples
    --------
    >>> V, F = extract_surface(lambda x: np.linalg.norm(x, axis=-1) - 1, [-1.5] * 3, [1.5] * 3, 32)
    >>> bool(np.allclose(np.linalg.norm(V, axis=1), 1, atol=0.01))
    True
    """
    from skimage.measure import marching_cubes

    if callable(f):
        values, _, spacing = evaluate_grid(f, lower, upper, resolution, narrow_band=narrow_band)
        lower = np.asarray(lower, dtype=float)
    else:
        values = check_array(f, "f", (None, None, None))
        lower = check_array(lower, "lower", (3,))
        upper = check_array(upper, "upper", (3,))
        spacing = (upper - lower) / (np.array(values.shape) - 1)
    level = check_scalar(level, "level")
    if not (values.min() < level < values.max()):
        raise ValueError(
            f"Expected the level set f = {level} to cross the grid, got values in "
            f"[{values.min():.3g}, {values.max():.3g}]"
        )
    V, F, _, _ = marching_cubes(values, level=level, spacing=tuple(spacing))
    F = F[:, ::-1] if inside_above else F
    return V + lower, np.ascontiguousarray(F, dtype=np.int64)
