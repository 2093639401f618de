r"""2D shape blending (形状混合): vertex correspondence and vertex interpolation (sheet chapter 4).

The sheet splits shape blending into two sub-problems: the vertex correspondence
(顶点的对应关系) and the vertex interpolation (顶点的插值). This module has

* the correspondence helpers :func:`resample_polygon` (equal arc-length
  samples) and :func:`match_polygons` (the cyclic start vertex and direction that
  minimise the matching cost);
* the baseline :func:`linear_blend`, whose in-betweens shrink (收缩) and kink
  (纽结); :func:`polygon_area` and :func:`self_intersections` measure both;
* intrinsic shape interpolation (内在形状插值, Sederberg, Gao, Wang & Mu 1993):
  the polygon in turtle geometry (乌龟几何) :func:`intrinsic_representation`,
  angles interpolated and edge lengths tweaked (edge tweaking) by the
  closed-form Lagrange solution :func:`edge_tweaks`, and :func:`intrinsic_blend`.

Conventions: a polygon is an ``(n, 2)`` array of vertices ``P_0 .. P_{n-1}`` of a
*closed* polygon (the closing edge ``P_{n-1} P_0`` is implied, the first vertex
is not repeated); edge ``i`` runs from ``P_i`` to ``P_{i+1}`` (indices modulo
``n``), so with the sheet's ``m = n - 1`` there are edges ``L_0 .. L_m``.
Counter-clockwise angles are positive; angles are in radians.

Errata and gaps of the sheet handled here (see :func:`edge_tweaks`): it uses
``E, F, G, U, V`` without defining them, its Lagrangian
``Phi(lambda_1, lambda_2, S_1, ..., S_m)`` omits ``S_0`` (the derivative it then
writes runs over ``i = 0 .. m``, as it must), and interpolated turning angles need
unwrapping so that +179 and -179 degrees do not blend through 0.
The chapter notebook is ``course/04_shape_blending.ipynb``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from animlib._validation import check_array, check_scalar

__all__ = [
    "polygon_area",
    "polygon_perimeter",
    "self_intersections",
    "is_simple",
    "resample_polygon",
    "Correspondence",
    "match_polygons",
    "linear_blend",
    "intrinsic_representation",
    "intrinsic_pairs",
    "polygon_from_intrinsic",
    "EdgeTweaks",
    "solve_edge_tweaks",
    "lagrange_multipliers",
    "tweaks_from_multipliers",
    "edge_tweaks",
    "intrinsic_blend",
    "L_TOL_FACTOR",
    "arm_polygon",
]

#: The sheet's ``L_tol = 0.0001 * max_i |L_Ai - L_Bi|``.
L_TOL_FACTOR = 1e-4


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------

def _check_polygon(polygon, name, *, min_vertices=3, allow_zero_edges=True):
    polygon = check_array(polygon, name, (None, 2))
    n = polygon.shape[0]
    if n < min_vertices:
        raise ValueError(f"Expected `{name}` to have at least {min_vertices} vertices, got {n}")
    if not allow_zero_edges:
        lengths = np.linalg.norm(np.roll(polygon, -1, axis=0) - polygon, axis=1)
        scale = max(float(np.max(np.abs(polygon))), 1.0)
        bad = np.flatnonzero(lengths <= 1e-12 * scale)
        if bad.size:
            raise ValueError(
                f"Expected `{name}` to have no repeated consecutive vertices (zero-length edges), "
                f"got {bad.size} zero-length edge(s), the first from vertex {int(bad[0])} "
                f"to vertex {int((bad[0] + 1) % n)}"
            )
    return polygon


def _check_pair(polygon_a, polygon_b, *, allow_zero_edges=True):
    polygon_a = _check_polygon(polygon_a, "polygon_a", allow_zero_edges=allow_zero_edges)
    polygon_b = _check_polygon(polygon_b, "polygon_b", allow_zero_edges=allow_zero_edges)
    if polygon_a.shape != polygon_b.shape:
        raise ValueError(
            f"Expected `polygon_b` to have the same number of vertices as `polygon_a` "
            f"({polygon_a.shape[0]}, in corresponding order), got {polygon_b.shape[0]}; "
            f"use match_polygons to resample both to one count"
        )
    return polygon_a, polygon_b


def _check_t(t):
    t = check_array(t, "t")
    if t.ndim > 1:
        raise ValueError(f"Expected `t` to be a scalar or have shape (T,), got {t.shape}")
    return t


def _wrap(angle):
    """Angles wrapped to [-pi, pi)."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


# --------------------------------------------------------------------------
# measures
# --------------------------------------------------------------------------

def polygon_area(polygon):
    r"""Signed area of closed polygons (shoelace formula).

    .. math:: A = \tfrac12 \sum_{i=0}^{m} (x_i y_{i+1} - x_{i+1} y_i)

    Positive for counter-clockwise vertex order.

    Parameters
    ----------
    polygon : array_like, shape (..., n, 2)
        Vertices of closed polygons (the closing edge is implied).

    Returns
    -------
    numpy.ndarray or float, shape (...)
        Signed area (shoelace formula), positive for counter-clockwise vertices, in squared units of ``polygon``.

    Raises
    ------
    ValueError
        If the shape is not ``(..., n, 2)`` with ``n >= 3`` or a value is not finite.

    See Also
    --------
    course/04_shape_blending.ipynb : the shrinkage of linear blending, measured by area.

    Examples
    --------
    >>> float(polygon_area([[0, 0], [2, 0], [2, 1], [0, 1]]))
    2.0
    """
    polygon = check_array(polygon, "polygon", (..., None, 2))
    if polygon.shape[-2] < 3:
        raise ValueError(f"Expected `polygon` to have at least 3 vertices, got {polygon.shape[-2]}")
    x, y = polygon[..., 0], polygon[..., 1]
    xn, yn = np.roll(x, -1, axis=-1), np.roll(y, -1, axis=-1)
    area = 0.5 * np.sum(x * yn - xn * y, axis=-1)
    return area[()] if area.ndim == 0 else area


def polygon_perimeter(polygon):
    r"""Perimeter of closed polygons, shape ``(..., n, 2)`` -> ``(...)``.

    .. math::

        L = \sum_{i=0}^{n-1} \lVert P_{i+1} - P_i \rVert, \qquad P_n = P_0

    Parameters
    ----------
    polygon : array_like, shape (..., n, 2)
        Vertices of closed polygons (the last vertex joins the first).

    Returns
    -------
    float or numpy.ndarray, shape (...)
        :math:`\sum_i \lVert P_{i+1} - P_i\rVert` with :math:`P_n = P_0`, in the
        units of ``polygon``.

    Raises
    ------
    ValueError
        If ``polygon`` does not end in ``(n, 2)`` or is not finite.
    TypeError
        If ``polygon`` is not numeric.

    See Also
    --------
    polygon_area : the signed area.
    course/04_shape_blending.ipynb : the shape blending chapter.

    Examples
    --------
    >>> float(polygon_perimeter([[0, 0], [2, 0], [2, 1], [0, 1]]))
    6.0
    """
    polygon = check_array(polygon, "polygon", (..., None, 2))
    edges = np.roll(polygon, -1, axis=-2) - polygon
    perimeter = np.sum(np.linalg.norm(edges, axis=-1), axis=-1)
    return perimeter[()] if perimeter.ndim == 0 else perimeter


def self_intersections(polygon, *, block=512):
    r"""Pairs of non-adjacent edges of a closed polygon that cross (kinks, 纽结).

    Edge ``i`` is the segment ``P_i P_{i+1}``. Two segments cross when the
    orientation tests
    ``orient(a, b, c) = (b - a) \times (c - a)`` of each segment against the
    other's end points have opposite signs (touching counts as crossing).
    All pairs are tested, vectorised in blocks of ``block`` rows (O(n^2) work).

    Parameters
    ----------
    polygon : array_like, shape (n, 2)
        Vertices of a closed polygon, ``n >= 3``.
    block : int, optional
        Rows of the pair matrix tested at once (memory ``~ block * n``).

    Returns
    -------
    numpy.ndarray of int, shape (k, 2)
        Edge index pairs ``(i, j)`` with ``i < j``, sorted.

    Raises
    ------
    ValueError
        If ``polygon`` is not ``(n, 2)`` with ``n >= 3`` or not finite.

    See Also
    --------
    is_simple
    course/04_shape_blending.ipynb : kinks of linear blending.

    Examples
    --------
    >>> self_intersections([[0, 0], [1, 1], [1, 0], [0, 1]])  # a bow tie
    array([[0, 2]])
    >>> self_intersections([[0, 0], [1, 0], [1, 1], [0, 1]]).shape
    (0, 2)
    """
    polygon = _check_polygon(polygon, "polygon")
    block = check_scalar(block, "block", low=1, integer=True)
    n = polygon.shape[0]
    start = polygon
    end = np.roll(polygon, -1, axis=0)
    direction = end - start

    def orient(origin, d, points):
        rel = points - origin
        return d[..., 0] * rel[..., 1] - d[..., 1] * rel[..., 0]

    found = []
    j = np.arange(n)
    for first in range(0, n, block):
        i = np.arange(first, min(first + block, n))[:, None]
        s_i, d_i = start[i[:, 0]][:, None], direction[i[:, 0]][:, None]
        o1 = orient(s_i, d_i, start[None])
        o2 = orient(s_i, d_i, end[None])
        o3 = orient(start[None], direction[None], s_i)
        o4 = orient(start[None], direction[None], end[i[:, 0]][:, None])
        cross = (o1 * o2 <= 0) & (o3 * o4 <= 0)
        # collinear, non-overlapping segments pass the sign test: reject by bounding boxes
        lo_i = np.minimum(start[i[:, 0]], end[i[:, 0]])[:, None]
        hi_i = np.maximum(start[i[:, 0]], end[i[:, 0]])[:, None]
        lo_j = np.minimum(start, end)[None]
        hi_j = np.maximum(start, end)[None]
        cross &= np.all((lo_i <= hi_j) & (lo_j <= hi_i), axis=-1)
        adjacent = (j[None] == i) | (j[None] == (i + 1) % n) | (j[None] == (i - 1) % n)
        cross &= (j[None] > i) & ~adjacent
        rows, cols = np.nonzero(cross)
        found.append(np.stack([rows + first, cols], axis=1))
    return np.concatenate(found, axis=0).astype(np.int64)


def is_simple(polygon):
    """True if the closed polygon has no crossing non-adjacent edges.

    Parameters
    ----------
    polygon : array_like, shape (n, 2)
        Vertices of a closed polygon, ``n >= 3``.

    Returns
    -------
    bool
        True if `self_intersections` finds no crossing pair of edges.

    Raises
    ------
    ValueError
        If ``polygon`` is not ``(n, 2)`` with ``n >= 3`` or not finite.

    See Also
    --------
    self_intersections : the crossing edge pairs.
    course/04_shape_blending.ipynb : the shape blending chapter.

    Examples
    --------
    >>> is_simple([[0, 0], [1, 0], [1, 1], [0, 1]])
    True
    """
    return bool(self_intersections(polygon).shape[0] == 0)


def arm_polygon(bend, n_segments=8, *, length=2.0, width=0.2):
    r"""A test shape: a strip (an "arm") of ``length`` and ``width`` bent by ``bend`` radians.

    The centre line is a circular arc turning counter-clockwise by ``bend``
    over its length, starting at the origin along +x; the polygon walks the
    right side forward and the left side back (counter-clockwise, ``2 (n_segments + 1)``
    vertices, corresponding vertex for vertex for every ``bend``). Blending a
    straight arm with a bent one is the classic case where linear blending
    shrinks and kinks.

    Parameters
    ----------
    bend : float
        Total turn of the centre line, radians (``|bend| < 2 pi``).
    n_segments : int, optional
        Segments along the centre line, ``>= 1``.
    length, width : float, optional
        Length of the centre line and width of the strip, ``> 0``.

    Returns
    -------
    numpy.ndarray, shape (2 * n_segments + 2, 2)
        The strip's vertices, counter-clockwise.

    Raises
    ------
    ValueError
        If ``|bend| >= 2 pi``, ``n_segments < 1`` or ``length`` or ``width`` is
        not positive.
    TypeError
        If ``n_segments`` is not an integer or a size is not a real number.

    See Also
    --------
    linear_blend, intrinsic_blend : the blends it is a test case for.
    course/04_shape_blending.ipynb : the shape blending chapter.

    Examples
    --------
    >>> round(float(polygon_area(arm_polygon(0.0))), 12)
    0.4
    """
    bend = check_scalar(bend, "bend", low=-2 * np.pi, high=2 * np.pi, low_inclusive=False,
                        high_inclusive=False)
    n_segments = check_scalar(n_segments, "n_segments", low=1, integer=True)
    length = check_scalar(length, "length", low=0.0, low_inclusive=False)
    width = check_scalar(width, "width", low=0.0, low_inclusive=False)
    s = np.linspace(0.0, length, n_segments + 1)
    phi = bend * s / length
    if abs(bend) < 1e-12:
        centre = np.stack([s, np.zeros_like(s)], axis=1)
    else:
        radius = length / bend
        centre = np.stack([radius * np.sin(phi), radius * (1.0 - np.cos(phi))], axis=1)
    normal = np.stack([-np.sin(phi), np.cos(phi)], axis=1)
    return np.vstack([centre - 0.5 * width * normal, (centre + 0.5 * width * normal)[::-1]])


# --------------------------------------------------------------------------
# correspondence
# --------------------------------------------------------------------------

def resample_polygon(polygon, n):
    r"""Resample a closed polygon to ``n`` vertices equally spaced in arc length.

    The samples start at vertex ``P_0`` and follow the vertex order; sample
    ``k`` lies at arc length ``k \ell / n`` along the boundary of perimeter ``\ell``.

    Parameters
    ----------
    polygon : array_like, shape (m, 2)
        A closed polygon, ``m >= 3``.
    n : int
        Number of output vertices, ``n >= 3``.

    Returns
    -------
    numpy.ndarray, shape (n, 2)
        ``n`` vertices at equal arc-length spacing along the perimeter, starting at ``polygon[0]``.

    Raises
    ------
    ValueError
        If the polygon is malformed or has zero perimeter, or ``n < 3``.

    See Also
    --------
    match_polygons
    course/04_shape_blending.ipynb : vertex correspondence.

    Examples
    --------
    >>> resample_polygon([[0, 0], [2, 0], [2, 2], [0, 2]], 8)[:3]
    array([[0., 0.],
           [1., 0.],
           [2., 0.]])
    """
    polygon = _check_polygon(polygon, "polygon")
    n = check_scalar(n, "n", low=3, integer=True)
    closed = np.vstack([polygon, polygon[:1]])
    cumulative = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
    perimeter = cumulative[-1]
    if not perimeter > 0:
        raise ValueError("Expected `polygon` to have a positive perimeter, got 0")
    s = np.arange(n) * (perimeter / n)
    return np.stack([np.interp(s, cumulative, closed[:, 0]), np.interp(s, cumulative, closed[:, 1])], axis=1)


class Correspondence(NamedTuple):
    """Result of :func:`match_polygons`.

    Attributes
    ----------
    polygon_a : numpy.ndarray, shape (n, 2)
        The first polygon (resampled).
    polygon_b : numpy.ndarray, shape (n, 2)
        The second polygon, reordered so that vertex ``i`` corresponds to
        ``polygon_a[i]``.
    shift : int
        The cyclic shift :math:`s` chosen.
    reversed : bool
        Whether the second polygon's order was reversed.
    cost : float
        The minimum :math:`C(s)` (squared units of the polygons).

    See Also
    --------
    match_polygons : the matcher that returns it.
    linear_blend : blend the matched polygons.
    course/04_shape_blending.ipynb : the shape blending chapter.
    """

    #: ``(n, 2)`` the first polygon, resampled.
    polygon_a: np.ndarray
    #: ``(n, 2)`` the second polygon, resampled, rotated to the best start and direction.
    polygon_b: np.ndarray
    #: index of the resampled second polygon's vertex matched to ``polygon_a[0]``.
    shift: int
    #: True if the second polygon's vertex order was reversed.
    reversed: bool
    #: the matching cost (mean squared distance after removing centroids).
    cost: float


def match_polygons(polygon_a, polygon_b, n=None, *, allow_reverse=True, resample=True):
    r"""Vertex correspondence: equal arc-length samples and the best start vertex and direction.

    Both polygons are resampled to ``n`` vertices by arc length
    (:func:`resample_polygon`); then, over every cyclic shift ``s`` of the second
    polygon (and, with ``allow_reverse``, of its reversed order), the cost

    .. math:: C(s) = \frac1n \sum_{i=0}^{n-1}
              \lVert (A_i - \bar A) - (B_{(i+s) \bmod n} - \bar B) \rVert^2

    is minimised. All shifts are evaluated at once by a circular
    cross-correlation (FFT), ``O(n log n)``.

    Parameters
    ----------
    polygon_a, polygon_b : array_like, shape (n_a, 2) and (n_b, 2)
        Closed polygons; the counts may differ.
    n : int, optional
        Common vertex count (default ``max(n_a, n_b)``).
    allow_reverse : bool, optional
        Also try the reversed vertex order of ``polygon_b``.
    resample : bool, optional
        Resample by arc length (default). With False the polygons must have the
        same count and only the start vertex and direction are chosen.

    Returns
    -------
    Correspondence
        ``(polygon_a, polygon_b, shift, reversed, cost)``: two ``(n, 2)`` arrays in
        corresponding order, ready for :func:`linear_blend` or :func:`intrinsic_blend`.

    Raises
    ------
    ValueError
        If a polygon is malformed or ``n < 3``.

    See Also
    --------
    course/04_shape_blending.ipynb : the correspondence widget.

    Examples
    --------
    >>> square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    >>> match = match_polygons(square, np.roll(square, 1, axis=0), resample=False)
    >>> match.shift, match.reversed, round(match.cost, 12)
    (1, False, 0.0)
    """
    polygon_a = _check_polygon(polygon_a, "polygon_a")
    polygon_b = _check_polygon(polygon_b, "polygon_b")
    if not resample:
        polygon_a, polygon_b = _check_pair(polygon_a, polygon_b)
    if n is None:
        n = max(polygon_a.shape[0], polygon_b.shape[0])
    n = check_scalar(n, "n", low=3, integer=True)
    if resample:
        a, b = resample_polygon(polygon_a, n), resample_polygon(polygon_b, n)
    else:
        a, b = polygon_a, polygon_b
        n = a.shape[0]
    a_c = a - a.mean(axis=0)
    candidates = [b, b[::-1]] if allow_reverse else [b]
    best = None
    for is_reversed, candidate in enumerate(candidates):  # at most two directions
        b_c = candidate - candidate.mean(axis=0)
        # corr[s] = sum_i a_i . b_{i+s}
        corr = np.sum(np.fft.ifft(np.conj(np.fft.fft(a_c, axis=0)) * np.fft.fft(b_c, axis=0), axis=0).real,
                      axis=1)
        cost = (np.sum(a_c**2) + np.sum(b_c**2) - 2.0 * corr) / n
        shift = int(np.argmin(cost))
        if best is None or cost[shift] < best[0] - 1e-12 * max(1.0, abs(best[0])):
            best = (float(max(cost[shift], 0.0)), shift, bool(is_reversed), candidate)
    cost, shift, is_reversed, candidate = best
    return Correspondence(a, np.roll(candidate, -shift, axis=0), shift, is_reversed, cost)


# --------------------------------------------------------------------------
# linear blending
# --------------------------------------------------------------------------

def linear_blend(polygon_a, polygon_b, t):
    r"""Linear vertex interpolation, the baseline: :math:`P_i(t) = (1 - t) P_{A_i} + t P_{B_i}`.

    .. math::

        P_i(t) = (1 - t)\, P_{A_i} + t\, P_{B_i}

    Its in-betweens may shrink (收缩, see :func:`polygon_area`) and kink
    (纽结, see :func:`self_intersections`) when the shapes turn.

    Parameters
    ----------
    polygon_a, polygon_b : array_like, shape (n, 2)
        Closed polygons in corresponding vertex order (see :func:`match_polygons`).
    t : float or array_like, shape (T,)
        Blend parameter(s); 0 gives ``polygon_a``, 1 gives ``polygon_b``.

    Returns
    -------
    numpy.ndarray, shape (n, 2) or (T, n, 2)
        :math:`(1 - t) P_A + t P_B` for a scalar ``t``, or one polygon per ``t``.

    Raises
    ------
    ValueError
        If a polygon is malformed, the vertex counts differ or ``t`` is not a
        finite scalar or 1-D array.

    See Also
    --------
    intrinsic_blend
    course/04_shape_blending.ipynb : linear against intrinsic blending.

    Examples
    --------
    >>> linear_blend([[0, 0], [2, 0], [0, 2]], [[0, 0], [4, 0], [0, 4]], 0.5)
    array([[0., 0.],
           [3., 0.],
           [0., 3.]])
    """
    polygon_a, polygon_b = _check_pair(polygon_a, polygon_b)
    t = _check_t(t)
    tt = t[..., None, None]
    return (1.0 - tt) * polygon_a + tt * polygon_b


# --------------------------------------------------------------------------
# intrinsic shape interpolation
# --------------------------------------------------------------------------

def intrinsic_representation(polygon):
    r"""The intrinsic definition (多边形的内在定义) of a closed polygon in turtle geometry.

    .. math::

        \alpha_0 = \theta(x, P_0, P_1), \qquad
        \theta_i = \theta(P_{i-1}, P_i, P_{i+1}), \qquad
        L_i = \lvert P_{i+1} - P_i \rvert

    ``alpha_0`` is the direction of the first edge against the x axis,
    ``theta_i`` (``i = 1 .. m``) the signed turning angle at vertex ``i``
    between edge ``i - 1`` and edge ``i`` (counter-clockwise positive, in
    ``[-pi, pi)``), ``L_i`` (``i = 0 .. m``) the edge lengths, with edge ``m``
    the closing edge ``P_m P_0``. Edge directions are
    :math:`\alpha_i = \alpha_{i-1} + \theta_i`.

    Parameters
    ----------
    polygon : array_like, shape (n, 2)
        A closed polygon without repeated consecutive vertices.

    Returns
    -------
    alpha0 : float
        Radians, in ``[-pi, pi)``.
    lengths : numpy.ndarray, shape (n,)
        ``L_0 .. L_m``.
    thetas : numpy.ndarray, shape (n - 1,)
        ``theta_1 .. theta_m`` in radians.

    Raises
    ------
    ValueError
        If the polygon is malformed or has a zero-length edge (a repeated vertex).

    See Also
    --------
    polygon_from_intrinsic, intrinsic_blend
    course/04_shape_blending.ipynb : turtle geometry.

    Examples
    --------
    >>> alpha0, lengths, thetas = intrinsic_representation([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> float(alpha0), lengths, np.degrees(thetas)
    (0.0, array([2., 1., 2., 1.]), array([90., 90., 90.]))
    """
    polygon = _check_polygon(polygon, "polygon", allow_zero_edges=False)
    return _intrinsic(polygon)


def intrinsic_pairs(polygon):
    r"""The intrinsic definition as the sheet lists it, :math:`\{\alpha_0, L_0, (\theta_i, L_i)_{i=1}^m\}`, in one array.

    Row 0 is ``(alpha_0, L_0)`` and row ``i`` is ``(theta_i, L_i)``; see
    :func:`intrinsic_representation` for the definitions.

    Parameters
    ----------
    polygon : array_like, shape (n, 2)
        Vertices of a closed polygon, ``n >= 3``.

    Returns
    -------
    numpy.ndarray, shape (n, 2)
        Angles (radians) in column 0, lengths in column 1.

    Raises
    ------
    ValueError
        As :func:`intrinsic_representation`.

    See Also
    --------
    intrinsic_representation : the same data as separate arrays.
    polygon_from_intrinsic : the inverse.
    course/04_shape_blending.ipynb : the shape blending chapter.

    Examples
    --------
    >>> pairs = intrinsic_pairs([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> np.degrees(pairs[:, 0]), pairs[:, 1]
    (array([ 0., 90., 90., 90.]), array([2., 1., 2., 1.]))
    """
    alpha0, lengths, thetas = intrinsic_representation(polygon)
    return np.stack([np.concatenate([[alpha0], thetas]), lengths], axis=1)


def _intrinsic(polygon):
    edges = np.roll(polygon, -1, axis=-2) - polygon
    direction = np.arctan2(edges[..., 1], edges[..., 0])
    lengths = np.hypot(edges[..., 0], edges[..., 1])
    thetas = _wrap(np.diff(direction, axis=-1))
    return _wrap(direction[..., 0]), lengths, thetas


def polygon_from_intrinsic(alpha0, lengths, thetas, anchor=(0.0, 0.0)):
    r"""Vertices from the turtle description ``{alpha_0, L_0, (theta_i, L_i)}``.

    .. math::

        \alpha_i = \alpha_{i-1} + \theta_i, \qquad
        x_i = x_{i-1} + L_{i-1} \cos\alpha_{i-1}, \qquad
        y_i = y_{i-1} + L_{i-1} \sin\alpha_{i-1}

    starting at the anchor ``P_0``. The last edge ``L_m`` is not walked: the
    result is a closed polygon only if the description closes
    (:math:`\sum_i L_i (\cos\alpha_i, \sin\alpha_i) = 0`).

    Parameters
    ----------
    alpha0 : float
        Direction :math:`\alpha_0` of the first edge, radians.
    lengths : array_like, shape (n,)
        Edge lengths :math:`L_0 .. L_m`.
    thetas : array_like, shape (n - 1,)
        Turning angles :math:`\theta_1 .. \theta_m` at vertices 1 .. m, radians.
    anchor : array_like, shape (2,)
        The first vertex :math:`P_0`.

    Returns
    -------
    numpy.ndarray, shape (n, 2)
        The vertices :math:`P_0 .. P_m`.

    Raises
    ------
    ValueError
        If the shapes disagree or a value is not finite.

    See Also
    --------
    intrinsic_representation : the inverse.
    intrinsic_blend : blends in this description.
    course/04_shape_blending.ipynb : the shape blending chapter.

    Examples
    --------
    >>> square = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    >>> np.allclose(polygon_from_intrinsic(*intrinsic_representation(square)), square)
    True
    """
    alpha0 = check_scalar(alpha0, "alpha0")
    lengths = check_array(lengths, "lengths", (None,))
    thetas = check_array(thetas, "thetas", (lengths.shape[0] - 1,))
    anchor = check_array(anchor, "anchor", (2,))
    alphas = alpha0 + np.concatenate([[0.0], np.cumsum(thetas)])
    return _walk(anchor, alphas, lengths)


def _walk(anchor, alphas, lengths):
    steps = lengths[..., :-1, None] * np.stack([np.cos(alphas[..., :-1]), np.sin(alphas[..., :-1])], axis=-1)
    walked = np.cumsum(steps, axis=-2)
    return np.concatenate([np.zeros(walked.shape[:-2] + (1, 2)), walked], axis=-2) + anchor[..., None, :]


class EdgeTweaks(NamedTuple):
    """The in-between's intrinsic data from :func:`edge_tweaks` (shapes for scalar ``t``).

    Attributes
    ----------
    alphas : numpy.ndarray, shape (n,) or (T, n)
        Edge directions :math:`\\alpha_i` of the in-between, radians.
    base_lengths : numpy.ndarray, shape (n,) or (T, n)
        Interpolated lengths :math:`(1 - t) L_{A_i} + t L_{B_i}`.
    length_scales : numpy.ndarray, shape (n,)
        The scales :math:`L_{AB_i}`.
    tweaks : numpy.ndarray, shape (n,) or (T, n)
        The tweaks :math:`S_i` that close the polygon.
    multipliers : numpy.ndarray, shape (2,) or (T, 2)
        :math:`(\\lambda_1, \\lambda_2)`.

    See Also
    --------
    edge_tweaks : the function that returns it.
    solve_edge_tweaks : the closed form.
    course/04_shape_blending.ipynb : the shape blending chapter.
    """

    #: ``(n,)`` interpolated edge directions alpha_i (radians).
    alphas: np.ndarray
    #: ``(n,)`` linearly interpolated lengths (1 - t) L_Ai + t L_Bi.
    base_lengths: np.ndarray
    #: ``(n,)`` the weights L_ABi = max(|L_Ai - L_Bi|, L_tol).
    length_scales: np.ndarray
    #: ``(n,)`` the tweaks S_i; the in-between's lengths are base_lengths + tweaks.
    tweaks: np.ndarray
    #: ``(2,)`` the Lagrange multipliers (lambda_1, lambda_2).
    multipliers: np.ndarray


def solve_edge_tweaks(alphas, base_lengths, length_scales):
    r"""The closed-form Lagrange solution of edge tweaking for given directions and lengths.

    With :math:`\bar L_i` = ``base_lengths`` and :math:`L_{AB_i}` = ``length_scales``,

    .. math::

        E = \sum L_{AB_i}^2\cos^2\alpha_i,\; F = \sum L_{AB_i}^2\sin\alpha_i\cos\alpha_i,\;
        G = \sum L_{AB_i}^2\sin^2\alpha_i,\; U = 2\sum \bar L_i\cos\alpha_i,\; V = 2\sum \bar L_i\sin\alpha_i,

        \lambda_1 = \frac{UG - FV}{EG - F^2},\quad \lambda_2 = \frac{EV - FU}{EG - F^2},\quad
        S_i = -\tfrac12 L_{AB_i}^2(\lambda_1\cos\alpha_i + \lambda_2\sin\alpha_i),

    the minimiser of :math:`\sum_i S_i^2/L_{AB_i}^2` subject to
    :math:`\sum_i(\bar L_i + S_i)(\cos\alpha_i, \sin\alpha_i) = 0`, all sums over
    ``i = 0 .. m`` (see :func:`edge_tweaks` for the derivation).

    Parameters
    ----------
    alphas : array_like, shape (..., n)
        Edge directions, radians.
    base_lengths : array_like, shape (..., n)
        :math:`(1-t)L_{A_i} + tL_{B_i}`.
    length_scales : array_like, shape (..., n)
        :math:`L_{AB_i} > 0`.

    Returns
    -------
    multipliers : numpy.ndarray, shape (..., 2)
        :math:`(\lambda_1, \lambda_2)`.
    tweaks : numpy.ndarray, shape (..., n)
        :math:`S_0 .. S_m`.

    Raises
    ------
    ValueError
        On shapes that do not broadcast, non-positive scales, or ``EG - F^2 = 0``
        (all directions parallel).

    See Also
    --------
    edge_tweaks : the tweaks of an in-between.
    lagrange_multipliers, tweaks_from_multipliers : the two halves of the solution.
    course/04_shape_blending.ipynb : the shape blending chapter.

    Examples
    --------
    >>> alphas = np.radians([0.0, 90.0, 180.0, 270.0])
    >>> multipliers, tweaks = solve_edge_tweaks(alphas, [2.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0])
    >>> np.round(tweaks, 12) + 0.0  # the long edge gives up half the excess, its opposite takes half
    array([-0.5,  0. ,  0.5,  0. ])
    """
    alphas = check_array(alphas, "alphas", (..., None))
    base_lengths = check_array(base_lengths, "base_lengths", (..., alphas.shape[-1]))
    length_scales = check_array(length_scales, "length_scales", (..., alphas.shape[-1]))
    if np.any(length_scales <= 0):
        raise ValueError("Expected `length_scales` > 0 everywhere, got a value <= 0")
    try:
        alphas, base_lengths, length_scales = np.broadcast_arrays(alphas, base_lengths, length_scales)
    except ValueError as exc:
        raise ValueError(f"Expected `alphas`, `base_lengths` and `length_scales` to broadcast, got "
                         f"{alphas.shape}, {base_lengths.shape}, {length_scales.shape}") from exc
    return _solve(alphas, base_lengths, length_scales)


def lagrange_multipliers(alphas, base_lengths, length_scales):
    r"""The Lagrange multipliers :math:`(\lambda_1, \lambda_2)` of edge tweaking.

    .. math::

        \lambda_1 = \frac{UG - FV}{EG - F^2}, \qquad \lambda_2 = \frac{EV - FU}{EG - F^2}

    :math:`\lambda_1 = (UG - FV)/(EG - F^2)`, :math:`\lambda_2 = (EV - FU)/(EG - F^2)`
    with ``E, F, G, U, V`` as in :func:`solve_edge_tweaks`.

    Parameters
    ----------
    alphas, base_lengths, length_scales : array_like, shape (..., n)
        Edge directions (radians), interpolated lengths and length scales, as in `solve_edge_tweaks`.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`(\lambda_1, \lambda_2)`.

    Raises
    ------
    ValueError
        As :func:`solve_edge_tweaks`.

    See Also
    --------
    solve_edge_tweaks : multipliers and tweaks.
    tweaks_from_multipliers : the tweaks from these multipliers.
    course/04_shape_blending.ipynb : the shape blending chapter.

    Examples
    --------
    >>> lagrange_multipliers(np.radians([0.0, 90.0, 180.0, 270.0]), [2.0, 1.0, 1.0, 1.0], [1.0] * 4)
    array([1., 0.])
    """
    return solve_edge_tweaks(alphas, base_lengths, length_scales)[0]


def tweaks_from_multipliers(alphas, length_scales, multipliers):
    r"""The tweaks :math:`S_i = -\tfrac12 L_{AB_i}^2(\lambda_1\cos\alpha_i + \lambda_2\sin\alpha_i)`.

    .. math::

        S_i = -\tfrac12 L_{AB_i}^2\,(\lambda_1\cos\alpha_i + \lambda_2\sin\alpha_i)

    Parameters
    ----------
    alphas, length_scales : array_like, shape (..., n)
        Edge directions :math:`\alpha_i` (radians) and scales :math:`L_{AB_i}`.
    multipliers : array_like, shape (..., 2)
        :math:`(\lambda_1, \lambda_2)`.

    Returns
    -------
    numpy.ndarray, shape (..., n)
        The tweaks :math:`S_i` (units of length).

    Raises
    ------
    ValueError
        On shapes that do not fit.

    See Also
    --------
    lagrange_multipliers : the multipliers.
    solve_edge_tweaks : both at once.
    course/04_shape_blending.ipynb : the shape blending chapter.

    Examples
    --------
    >>> tweaks_from_multipliers(np.radians([0.0, 180.0]), [1.0, 1.0], [1.0, 0.0])
    array([-0.5,  0.5])
    """
    alphas = check_array(alphas, "alphas", (..., None))
    length_scales = check_array(length_scales, "length_scales", (..., alphas.shape[-1]))
    multipliers = check_array(multipliers, "multipliers", (..., 2))
    return -0.5 * length_scales**2 * (multipliers[..., 0:1] * np.cos(alphas) + multipliers[..., 1:2] * np.sin(alphas))


def _solve(alphas, base, scales, t=None):
    w = scales**2
    c, s = np.cos(alphas), np.sin(alphas)
    E = np.sum(w * c * c, axis=-1)
    F = np.sum(w * s * c, axis=-1)
    G = np.sum(w * s * s, axis=-1)
    U = 2.0 * np.sum(base * c, axis=-1)
    V = 2.0 * np.sum(base * s, axis=-1)
    det = E * G - F * F
    singular = det <= 1e-14 * (E + G) ** 2
    if np.any(singular):
        where = "" if t is None else f" at `t` = {np.atleast_1d(t)[np.flatnonzero(np.atleast_1d(singular))[0]]:g}"
        raise ValueError(
            f"Every weighted edge direction of the in-between is parallel{where} "
            f"(EG - F^2 = 0): closure cannot be enforced by tweaking lengths"
        )
    lam1 = (U * G - F * V) / det
    lam2 = (E * V - F * U) / det
    tweaks = -0.5 * w * (lam1[..., None] * c + lam2[..., None] * s)
    return np.stack([lam1, lam2], axis=-1), tweaks


def edge_tweaks(polygon_a, polygon_b, t):
    r"""Edge tweaking (Sederberg et al. 1993): the closed-form Lagrange solution for ``S_i``.

    The in-between's directions interpolate the keyframes' turtle angles,
    :math:`\alpha_0(t) = \alpha_{A_0} + t\,\mathrm{wrap}(\alpha_{B_0} - \alpha_{A_0})`,
    :math:`\theta_i(t) = \theta_{A_i} + t\,\mathrm{wrap}(\theta_{B_i} - \theta_{A_i})`
    (unwrapped: the difference is taken in ``[-pi, pi)``, so +179 and -179
    degrees blend through 180, not through 0), and
    :math:`\alpha_i = \alpha_{i-1} + \theta_i`. The lengths are tweaked,
    :math:`L_i = (1-t)L_{A_i} + tL_{B_i} + S_i`, by the ``S_i`` that minimise

    .. math::

        f = \sum_{i=0}^m \frac{S_i^2}{L_{AB_i}^2}, \qquad
        L_{AB_i} = \max\{\lvert L_{A_i} - L_{B_i}\rvert, L_{tol}\}, \qquad
        L_{tol} = 10^{-4} \max_i \lvert L_{A_i} - L_{B_i}\rvert

    subject to closure, :math:`\varphi_1 = \sum_i L_i \cos\alpha_i = 0` and
    :math:`\varphi_2 = \sum_i L_i \sin\alpha_i = 0`. The Lagrangian
    :math:`\Phi = f + \lambda_1\varphi_1 + \lambda_2\varphi_2` depends on
    ``S_0 .. S_m`` (the sheet's ``Phi(lambda_1, lambda_2, S_1, ..., S_m)`` omits
    ``S_0``); :math:`\partial\Phi/\partial S_i = 0` gives

    .. math:: S_i = -\tfrac12 L_{AB_i}^2 (\lambda_1\cos\alpha_i + \lambda_2\sin\alpha_i),

    and substituting into the constraints the 2x2 system
    :math:`E\lambda_1 + F\lambda_2 = U`, :math:`F\lambda_1 + G\lambda_2 = V` with
    the quantities the sheet leaves undefined,

    .. math::

        E = \sum_i L_{AB_i}^2\cos^2\alpha_i, \quad
        F = \sum_i L_{AB_i}^2\sin\alpha_i\cos\alpha_i, \quad
        G = \sum_i L_{AB_i}^2\sin^2\alpha_i,

        U = 2\sum_i [(1-t)L_{A_i} + tL_{B_i}]\cos\alpha_i, \quad
        V = 2\sum_i [(1-t)L_{A_i} + tL_{B_i}]\sin\alpha_i,

    solved by Cramer's rule, :math:`\lambda_1 = (UG - FV)/(EG - F^2)`,
    :math:`\lambda_2 = (EV - FU)/(EG - F^2)`. If every edge has the same length in
    both keyframes the sheet's ``L_tol`` is 0; then ``L_tol = 1e-4 max_i L_Ai``
    is used (all weights equal).

    Parameters
    ----------
    polygon_a, polygon_b : array_like, shape (n, 2)
        Closed keyframe polygons in corresponding vertex order, without repeated
        consecutive vertices.
    t : float or array_like, shape (T,)
        Blend parameter(s) in ``[0, 1]``.

    Returns
    -------
    EdgeTweaks
        ``(alphas, base_lengths, length_scales, tweaks, multipliers)`` with
        shapes ``(n,)`` (``(T, n)`` for an array ``t``; ``length_scales`` is
        always ``(n,)``), multipliers ``(2,)`` or ``(T, 2)``.

    Raises
    ------
    ValueError
        If the polygons are malformed, their counts differ, an edge has zero
        length, or at some ``t`` all edge directions are parallel
        (``EG - F^2 = 0``: closure cannot be enforced by lengths).

    See Also
    --------
    intrinsic_blend
    course/04_shape_blending.ipynb : the derivation and the scipy.optimize check.

    Examples
    --------
    >>> a = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    >>> b = np.array([[0, 0], [2, 0], [2, 3], [0, 3]], float)
    >>> float(np.abs(edge_tweaks(a, b, 0.5).tweaks).max())  # a closing in-between needs no tweak
    0.0
    """
    polygon_a, polygon_b = _check_pair(polygon_a, polygon_b, allow_zero_edges=False)
    t = _check_t(t)
    return _edge_tweaks(polygon_a, polygon_b, t)


def _edge_tweaks(polygon_a, polygon_b, t):
    alpha_a, length_a, theta_a = _intrinsic(polygon_a)
    alpha_b, length_b, theta_b = _intrinsic(polygon_b)
    # directions of A's edges and the (unwrapped) per-vertex change towards B
    dir_a = alpha_a + np.concatenate([[0.0], np.cumsum(theta_a)])
    ddir = np.concatenate([[_wrap(alpha_b - alpha_a)], _wrap(theta_b - theta_a)])
    ddir = np.cumsum(ddir)
    tt = t[..., None]
    alphas = dir_a + tt * ddir
    base = (1.0 - tt) * length_a + tt * length_b
    diff = np.abs(length_a - length_b)
    l_tol = L_TOL_FACTOR * diff.max()
    if not l_tol > 0:
        l_tol = L_TOL_FACTOR * max(length_a.max(), length_b.max())
    scales = np.maximum(diff, l_tol)
    multipliers, tweaks = _solve(alphas, base, np.broadcast_to(scales, base.shape), t)
    return EdgeTweaks(alphas, base, scales, tweaks, multipliers)


def intrinsic_blend(polygon_a, polygon_b, t):
    r"""Intrinsic shape interpolation (内在形状插值) with edge tweaking (Sederberg et al. 1993).

    Interpolates the keyframes' turtle angles and edge lengths, tweaks the
    lengths by the closed-form Lagrange solution of :func:`edge_tweaks` so the
    in-between closes, and walks the turtle from the anchor
    :math:`P_0(t) = (1-t)P_{A_0} + tP_{B_0}`:

    .. math::

        L_i = (1-t)L_{A_i} + tL_{B_i} + S_i, \qquad
        P_i = P_{i-1} + L_{i-1}(\cos\alpha_{i-1}, \sin\alpha_{i-1}).

    At ``t = 0`` and ``t = 1`` the keyframes come back exactly (``S = 0``).
    Weakness (as the sheet says): where the keyframes have short edges, their
    directions are unstable, and a small move of a vertex can turn the whole
    in-between (see the notebook).

    Parameters
    ----------
    polygon_a, polygon_b : array_like, shape (n, 2)
        Closed keyframe polygons in corresponding vertex order (see
        :func:`match_polygons`), no repeated consecutive vertices.
    t : float or array_like, shape (T,)
        Blend parameter(s); several values are solved at once.

    Returns
    -------
    numpy.ndarray, shape (n, 2) or (T, n, 2)
        The in-between polygon(s); each closes to round-off.

    Raises
    ------
    ValueError
        If the polygons are malformed, have different vertex counts or a
        zero-length edge, or closure cannot be enforced (see :func:`edge_tweaks`).

    See Also
    --------
    linear_blend, edge_tweaks
    course/04_shape_blending.ipynb : linear against intrinsic blending.

    Examples
    --------
    >>> a = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    >>> b = a @ np.array([[0.0, 1.0], [-1.0, 0.0]])  # a turned by 90 degrees
    >>> mid = intrinsic_blend(a, b, 0.5)
    >>> round(float(polygon_area(mid)), 12)  # a rigidly turned rectangle: no shrinkage
    2.0
    """
    polygon_a, polygon_b = _check_pair(polygon_a, polygon_b, allow_zero_edges=False)
    t = _check_t(t)
    tweak = _edge_tweaks(polygon_a, polygon_b, t)
    anchor = (1.0 - t[..., None]) * polygon_a[0] + t[..., None] * polygon_b[0]
    return _walk(anchor, tweak.alphas, tweak.base_lengths + tweak.tweaks)
