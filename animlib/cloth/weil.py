"""Weil's (1986) geometric draping: catenaries between hanging points.

A chain of length :math:`L` hung between two points at the same height a
horizontal distance :math:`d < L` apart takes the shape of a catenary
(悬链线) :math:`z = a\\cosh(\\xi/a) + C` whose parameter solves

.. math:: 2a\\sinh\\frac{d}{2a} = L ,

and whose sag (depth of the lowest point below the ends) is
:math:`a(\\cosh\\frac{d}{2a} - 1)`.  With ends at different heights
(:math:`\\Delta z`) the same equation holds with :math:`L` replaced by
:math:`\\sqrt{L^2 - \\Delta z^2}`.

Weil drapes a cloth hung from constraint points by subdividing each triangle
of hanging points into two triangles along a new edge from a vertex to the
midpoint of the opposite edge's catenary, and hanging a new catenary along the
new edge (用悬链线细分三角形).  The method is purely geometric: no masses, no
stiffness, no dynamics (the sheet's 该方法不考虑布料的质量、弹性系数).
"""

from __future__ import annotations

import numpy as np

from .._validation import check_array, check_indices, check_scalar

__all__ = [
    "catenary_parameter",
    "catenary_sag",
    "catenary_points",
    "weil_drape",
]


def _log_sinhc(t):
    """log(sinh(t)/t), accurate for small and large t."""
    t = np.asarray(t, float)
    small = t < 0.5
    ts = np.where(small, t, 0.0)
    t2 = ts * ts
    series = np.log1p(t2 / 6 + t2 * t2 / 120 + t2 ** 3 / 5040 + t2 ** 4 / 362880)
    tl = np.where(small, 1.0, t)
    large = tl + np.log1p(-np.exp(-2 * tl)) - np.log(2 * tl)
    return np.where(small, series, large)


def _dlog_sinhc(t):
    """d/dt log(sinh t / t) = coth t - 1/t."""
    t = np.asarray(t, float)
    small = t < 0.05
    ts = np.where(small, t, 0.0)
    series = ts / 3 - ts ** 3 / 45 + 2 * ts ** 5 / 945
    tl = np.where(small, 1.0, t)
    exact = 1.0 / np.tanh(tl) - 1.0 / tl
    return np.where(small, series, exact)


def _solve_t(log_ratio):
    """Solve log(sinh t / t) = log_ratio >= 0 for t >= 0 (bracketed Newton, vectorised)."""
    log_ratio = np.asarray(log_ratio, float)
    ratio_m1 = np.expm1(log_ratio)
    t = np.sqrt(6.0 * ratio_m1)  # small-sag start: sinh t / t ~ 1 + t^2/6
    lo = np.zeros_like(t)
    hi = 2.0 * (log_ratio + np.log(2.0)) + 2.0 + 2.0 * np.log1p(log_ratio)
    t = np.clip(t, lo, hi)
    for _ in range(100):
        g = _log_sinhc(t) - log_ratio
        lo = np.where(g < 0, t, lo)
        hi = np.where(g >= 0, t, hi)
        dg = _dlog_sinhc(t)
        with np.errstate(divide="ignore", invalid="ignore"):
            new = t - g / dg
        bad = ~np.isfinite(new) | (new <= lo) | (new >= hi)
        new = np.where(bad, 0.5 * (lo + hi), new)
        done = np.abs(new - t) <= 4e-16 * np.maximum(t, 1e-300)
        t = new
        if np.all(done | (hi - lo <= 4e-16 * np.maximum(hi, 1e-300))):
            break
    return np.where(log_ratio == 0, 0.0, t)


def catenary_parameter(span, length):
    """Solve :math:`2a\\sinh(d/2a) = L` for the catenary parameter :math:`a` (m).

    With :math:`t = d/(2a)` the equation is :math:`\\sinh t / t = L/d`, whose
    left side increases monotonically; it is solved in log form by Newton's
    method safeguarded by bisection on a bracket that always contains the
    root, so it converges for every :math:`L > d`, from a nearly taut chain
    (:math:`a \\to \\infty`) to a very slack one (:math:`a \\to 0`).

    Parameters
    ----------
    span : float or array_like
        Horizontal distance :math:`d > 0` between the hanging points (m).
    length : float or array_like
        Chain length :math:`L \\ge d` (m).

    Returns
    -------
    ndarray
        :math:`a`, ``inf`` where :math:`L = d` (taut).

    Raises
    ------
    ValueError
        If ``span <= 0`` or ``length < span``.

    See Also
    --------
    catenary_sag, course/10_cloth.ipynb

    Examples
    --------
    >>> a = catenary_parameter(2.0, 3.0)
    >>> round(float(2 * a * np.sinh(2.0 / (2 * a))), 12)
    3.0
    """
    span = check_array(span, "span")
    length = check_array(length, "length")
    if np.any(span <= 0):
        raise ValueError(f"Expected `span` > 0, got minimum {span.min()}")
    if np.any(length < span):
        raise ValueError(
            "Expected `length` >= `span` (a chain cannot be shorter than the gap it spans), "
            f"got length/span down to {np.min(length / span):.6g}"
        )
    t = _solve_t(np.log1p((length - span) / span))
    with np.errstate(divide="ignore"):
        a = np.where(t > 0, span / (2.0 * np.where(t > 0, t, 1.0)), np.inf)
    return a[()] if a.ndim == 0 else a


def catenary_sag(span, length):
    """Sag :math:`a(\\cosh\\frac{d}{2a} - 1)` of a catenary of length :math:`L` over span :math:`d` (m).

    Evaluated as :math:`d\\,\\sinh^2(t/2)/t` with :math:`t = d/2a` (no
    cancellation for nearly taut chains).

    Parameters
    ----------
    span, length : float or array_like
        As for :func:`catenary_parameter`.

    Returns
    -------
    ndarray
        Sag in m.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> round(float(catenary_sag(2.0, 2.0)), 12)
    0.0
    >>> a = catenary_parameter(2.0, 3.0)
    >>> bool(np.isclose(catenary_sag(2.0, 3.0), a * (np.cosh(1 / a) - 1)))
    True
    """
    span = check_array(span, "span")
    length = check_array(length, "length")
    a = catenary_parameter(span, length)
    t = np.where(np.isfinite(a), span / (2 * np.where(np.isfinite(a), a, 1.0)), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        sag = np.where(t > 0, span * np.sinh(t / 2) ** 2 / np.where(t > 0, t, 1.0), 0.0)
    return sag[()] if sag.ndim == 0 else sag


def catenary_points(start, end, length, fractions):
    """Points at given arc-length fractions along a catenary hung between two points.

    The chain hangs in the vertical plane through ``start`` and ``end``
    (z is up).  With horizontal span :math:`d` and height difference
    :math:`\\Delta z`, :math:`a` solves
    :math:`2a\\sinh(d/2a) = \\sqrt{L^2 - \\Delta z^2}`; the lowest point lies at
    :math:`\\xi_c = d/2 - a\\,\\operatorname{asinh}(\\Delta z/\\sqrt{L^2-\\Delta z^2})`
    and the point at arc length :math:`s` from ``start`` at
    :math:`\\xi = \\xi_c + a\\,\\operatorname{asinh}(s/a - \\sinh(\\xi_c/a))`.
    A chain not longer than the straight distance is taut (a straight line).

    Parameters
    ----------
    start, end : (..., 3) array_like
        Hanging points (m); they must not be vertically aligned unless taut.
    length : (...,) array_like
        Chain lengths (m).
    fractions : (k,) array_like
        Arc-length fractions in [0, 1].

    Returns
    -------
    ndarray, shape (..., k, 3)

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> mid = catenary_points([0., 0, 0], [2., 0, 0], 3.0, [0.5])[0]
    >>> bool(np.isclose(-mid[2], catenary_sag(2.0, 3.0)))
    True
    """
    start = check_array(start, "start", (..., 3))
    end = check_array(end, "end", (..., 3))
    length = check_array(length, "length")
    fractions = check_array(fractions, "fractions", (None,))
    if np.any(length <= 0):
        raise ValueError(f"Expected `length` > 0, got minimum {np.min(length)}")
    start, end, length = np.broadcast_arrays(start, end, length[..., None])
    length = length[..., 0]
    chord = end - start
    dz = chord[..., 2]
    horizontal = chord.copy()
    horizontal[..., 2] = 0.0
    d = np.linalg.norm(horizontal, axis=-1)
    straight = np.linalg.norm(chord, axis=-1)
    slack = length > straight * (1 + 1e-12)
    if np.any(slack & (d <= 1e-12 * np.maximum(straight, 1e-300))):
        raise ValueError("Expected `start` and `end` not vertically aligned for a slack chain")
    d_safe = np.where(slack, d, 1.0)
    S = np.sqrt(np.maximum(length ** 2 - dz ** 2, 0.0))
    S_safe = np.where(slack, np.maximum(S, d_safe * (1 + 1e-15)), 2.0)
    a = np.asarray(catenary_parameter(d_safe, np.maximum(S_safe, d_safe)))
    a = np.where(np.isfinite(a), a, 1e300)
    xi_c = d_safe / 2 - a * np.arcsinh(np.where(slack, dz, 0.0) / S_safe)
    s = fractions * length[..., None]
    xi = xi_c[..., None] + a[..., None] * np.arcsinh(s / a[..., None] - np.sinh(xi_c / a)[..., None])
    # z relative to start: a (cosh((xi - xi_c)/a) - cosh(xi_c/a))
    z = a[..., None] * (np.cosh((xi - xi_c[..., None]) / a[..., None]) - np.cosh(xi_c / a)[..., None])
    direction = horizontal / d_safe[..., None]
    curve = start[..., None, :] + xi[..., None] * direction[..., None, :]
    curve[..., 2] = start[..., None, 2] + z
    line = start[..., None, :] + fractions[:, None] * chord[..., None, :]
    return np.where(slack[..., None, None], curve, line)


def weil_drape(hang_uv, hang_positions, triangles, levels=6):
    """Weil's draping: recursive triangle subdivision with catenaries.

    The cloth is described in its flat material coordinates ``uv`` (m); the
    hanging points have material coordinates ``hang_uv`` and are fixed at
    ``hang_positions``.  Each level splits every triangle along its longest
    material edge: the new vertex is the midpoint (in arc length) of the
    catenary hung along that edge, whose chain length is the edge's material
    length, and the new edge from the opposite vertex carries its own catenary
    once it is split in a later level.  Shared edges are split once, so the
    mesh stays conforming.  All levels are vectorised over triangles.

    Parameters
    ----------
    hang_uv : (k, 2) array_like
        Material coordinates of the hanging points (m).
    hang_positions : (k, 3) array_like
        Their positions in space (m).
    triangles : (t, 3) array_like of int
        Triangles of hanging points (indices into ``hang_uv``).
    levels : int
        Number of subdivision rounds (triangles double each round).

    Returns
    -------
    positions : ndarray, shape (n, 3)
    uv : ndarray, shape (n, 2)
    faces : ndarray of int, shape (t * 2**levels, 3)

    Raises
    ------
    ValueError
        Triangles indexing past the hanging points, degenerate material
        triangles, non-finite input.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> uv = np.array([[0., 0], [1, 0], [0, 1]])
    >>> P = np.array([[0., 0, 0], [0.8, 0, 0], [0, 0.8, 0]])
    >>> X, UV, F = weil_drape(uv, P, [[0, 1, 2]], levels=3)
    >>> F.shape, bool(X[:, 2].max() <= 1e-12)
    ((8, 3), True)
    """
    uv = check_array(hang_uv, "hang_uv", (None, 2))
    positions = check_array(hang_positions, "hang_positions", (uv.shape[0], 3))
    faces = check_indices(triangles, "triangles", uv.shape[0], shape=(None, 3))
    levels = check_scalar(levels, "levels", low=0, integer=True)
    e1, e2 = uv[faces[:, 1]] - uv[faces[:, 0]], uv[faces[:, 2]] - uv[faces[:, 0]]
    area2 = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    if np.any(area2 <= 1e-14 * np.max(np.abs(uv)) ** 2):
        raise ValueError("Expected `triangles` to be non-degenerate in `hang_uv`, got a zero-area triangle")
    for _ in range(levels):
        n = uv.shape[0]
        # corners (a, b, c): split edge (b, c), the longest in material space
        lengths = np.stack([np.linalg.norm(uv[faces[:, (k + 2) % 3]] - uv[faces[:, (k + 1) % 3]], axis=1)
                            for k in range(3)], axis=1)
        opposite = np.argmax(lengths, axis=1)
        rows = np.arange(faces.shape[0])
        a = faces[rows, opposite]
        b = faces[rows, (opposite + 1) % 3]
        c = faces[rows, (opposite + 2) % 3]
        key = np.minimum(b, c) * n + np.maximum(b, c)
        unique, inverse = np.unique(key, return_inverse=True)
        lo, hi = unique // n, unique % n
        chain = np.linalg.norm(uv[hi] - uv[lo], axis=1)
        mid = catenary_points(positions[lo], positions[hi], chain, np.array([0.5]))[:, 0, :]
        uv = np.concatenate([uv, 0.5 * (uv[lo] + uv[hi])])
        positions = np.concatenate([positions, mid])
        m = n + inverse
        faces = np.concatenate([np.stack([a, b, m], 1), np.stack([a, m, c], 1)])
    return positions, uv, faces
