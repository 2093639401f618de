r"""Line-pair field morphing (基于线对的图像变形, Beier & Neely 1992).

Points and lines are in pixel coordinates ``(x, y) = (column, row)`` (image
coordinates, ``y`` pointing down). A line is a directed segment ``(P, Q)``;
``K`` lines are an array of shape ``(K, 2, 2)``: ``lines[k, 0]`` is ``P`` and
``lines[k, 1]`` is ``Q``.

The mapping direction. :func:`beier_neely_map` takes points ``X`` measured
against ``lines_from`` (the lines ``PQ``) to the points ``X'`` that have the same
``(u, v)`` against ``lines_to`` (the lines ``P'Q'``). :func:`beier_neely_warp`
moves image content: what lies on ``lines_from`` in the input lies on
``lines_to`` in the output. Like the paper it works backwards, output pixel by
output pixel: each output pixel ``X`` (measured against ``lines_to``) is
coloured with the input at ``beier_neely_map(X, lines_to, lines_from)``.

Erratum of the sheet: its line-pair formula reads
``X' = P + u (Q' - P) + v Perpendicular(Q' - P) / |Q' - P|``; with the paper it
must be ``X' = P' + u (Q' - P') + v Perpendicular(Q' - P') / |Q' - P'|``.
The chapter notebook is ``course/04_image_morphing.ipynb``.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_array, check_scalar

from ._images import check_image, check_same_size, sample

__all__ = [
    "perpendicular",
    "line_coordinates",
    "line_pair_map",
    "beier_neely_map",
    "beier_neely_warp",
    "beier_neely_morph",
]

# pixels processed at once by beier_neely_map (bounds the (block, K) temporaries)
_BLOCK = 4096


def perpendicular(vectors):
    """The sheet's ``Perpendicular()``: same length, turned by +90 degrees, ``(x, y) -> (-y, x)``.

    .. math::

        \\mathrm{Perpendicular}(x, y) = (-y, x)

    Parameters
    ----------
    vectors : array_like, shape (..., 2)
        2D vectors ``(x, y)`` (pixels).

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        ``(-y, x)``: the vectors turned counter-clockwise by 90 degrees (in
        ``y``-up axes; clockwise on screen, ``y`` down).

    Raises
    ------
    ValueError
        If ``vectors`` does not end in 2 or is not finite.

    See Also
    --------
    line_coordinates : uses it for ``v``.
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> perpendicular([3.0, 4.0])
    array([-4.,  3.])
    """
    vectors = check_array(vectors, "vectors", (..., 2))
    return np.stack([-vectors[..., 1], vectors[..., 0]], axis=-1)


def check_lines(lines, name, *, count=None):
    """Check ``(K, 2, 2)`` directed segments ``(P, Q)`` with ``P != Q``; return a float array.

    Raises
    ------
    ValueError
        If the shape is wrong, a value is not finite, the count differs from
        ``count`` or a segment is degenerate (``P == Q``).
    """
    lines = check_array(lines, name, (None, 2, 2))
    if lines.shape[0] == 0:
        raise ValueError(f"Expected `{name}` to hold at least one line, got shape {lines.shape}")
    if count is not None and lines.shape[0] != count:
        raise ValueError(f"Expected `{name}` to hold {count} lines (one per line of the pair), "
                         f"got {lines.shape[0]}")
    length = np.linalg.norm(lines[:, 1] - lines[:, 0], axis=-1)
    scale = max(1.0, float(np.abs(lines).max()))
    bad = np.flatnonzero(length <= 1e-12 * scale)
    if bad.size:
        raise ValueError(f"Expected `{name}` to have P != Q in every line, got a degenerate (zero-length) "
                         f"line at index {int(bad[0])}")
    return lines


def line_coordinates(points, lines):
    r"""The sheet's ``(u, v)`` of points against directed lines ``PQ``.

    .. math::

        u = \frac{(X - P)\cdot(Q - P)}{\lVert Q - P\rVert^2}, \qquad
        v = \frac{(X - P)\cdot \mathrm{Perpendicular}(Q - P)}{\lVert Q - P\rVert}

    ``u`` is the fraction along the line (0 at ``P``, 1 at ``Q``), ``v`` the signed
    distance from the line in pixels.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Pixels ``X`` as ``(x, y)``.
    lines : array_like, shape (K, 2, 2)
        Directed segments ``(P, Q)``, ``P != Q``.

    Returns
    -------
    u, v : numpy.ndarray, shape (N, K)
        Fraction along and signed distance (pixels) from each line.

    Raises
    ------
    ValueError
        On bad shapes or a degenerate line.

    See Also
    --------
    line_pair_map : the map built on ``(u, v)``.
    perpendicular : the sheet's ``Perpendicular()``.
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> u, v = line_coordinates([[1.0, 2.0]], [[[0.0, 0.0], [4.0, 0.0]]])
    >>> float(u[0, 0]), float(v[0, 0])
    (0.25, 2.0)
    """
    points = check_array(points, "points", (None, 2))
    lines = check_lines(lines, "lines")
    return _uv(points, lines)


def _uv(points, lines):
    p, d = lines[:, 0], lines[:, 1] - lines[:, 0]
    length = np.hypot(d[:, 0], d[:, 1])
    rel_x = points[:, 0:1] - p[:, 0]
    rel_y = points[:, 1:2] - p[:, 1]
    along = rel_x * d[:, 0] + rel_y * d[:, 1]
    across = rel_y * d[:, 0] - rel_x * d[:, 1]  # (X - P) . (-d_y, d_x)
    return along / length**2, across / length


def line_pair_map(points, line_from, line_to):
    r"""The transformation by one pair of lines (由一对直线确定的变换), the sheet's formulas.

    .. math::

        u = \frac{(X - P)\cdot(Q - P)}{\lVert Q - P\rVert^2},\quad
        v = \frac{(X - P)\cdot\mathrm{Perpendicular}(Q - P)}{\lVert Q - P\rVert},\quad
        X' = P' + u\,(Q' - P') + v\,\frac{\mathrm{Perpendicular}(Q' - P')}{\lVert Q' - P'\rVert}

    (the sheet prints ``P + u (Q' - P) ...``; it must be ``P'`` and ``Q' - P'``).
    The same as :func:`beier_neely_map` with one line in each set.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Pixels ``X`` as ``(x, y)``.
    line_from, line_to : array_like, shape (2, 2)
        ``(P, Q)`` and ``(P', Q')``.

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        The mapped pixels ``X'``.

    Raises
    ------
    ValueError
        On bad shapes or a degenerate line.

    See Also
    --------
    beier_neely_map : many line pairs.
    line_coordinates : the ``(u, v)`` of a point.
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> line_pair_map([[1.0, 1.0]], [[0.0, 0.0], [2.0, 0.0]], [[0.0, 0.0], [0.0, 2.0]])  # a quarter turn
    array([[-1.,  1.]])
    """
    line_from = check_array(line_from, "line_from", (2, 2))
    line_to = check_array(line_to, "line_to", (2, 2))
    return beier_neely_map(points, check_lines(line_from[None], "line_from"), check_lines(line_to[None], "line_to"))


def beier_neely_map(points, lines_from, lines_to, a=1.0, b=2.0, p=0.5):
    r"""Beier-Neely point mapping by one or several line pairs.

    For one pair, with ``(u, v)`` of ``X`` against ``P Q`` (:func:`line_coordinates`),

    .. math:: X' = P' + u\,(Q' - P') + v\,\frac{\mathrm{Perpendicular}(Q' - P')}{\lVert Q' - P'\rVert}.

    For several pairs each gives a displacement :math:`D_k = X'_k - X`, and

    .. math::

        X' = X + \frac{\sum_k w_k D_k}{\sum_k w_k}, \qquad
        w_k = \left(\frac{\mathrm{length}_k^p}{a + \mathrm{dist}_k}\right)^b,

    with ``length_k = |Q_k - P_k|`` and ``dist_k`` the distance from ``X`` to the
    segment ``P_k Q_k`` (``|v|`` for ``0 <= u <= 1``, else the distance to the
    nearer end point). One pair maps rigid motions of the line exactly; a
    change of length scales only along the line (``v`` stays in pixels).

    Direction: ``X`` is measured against ``lines_from`` and the result lies
    against ``lines_to`` (see the module docstring for the image warp).

    Parameters
    ----------
    points : array_like, shape (N, 2)
        ``(x, y)`` pixel coordinates.
    lines_from, lines_to : array_like, shape (K, 2, 2)
        Corresponding directed lines ``(P, Q)`` and ``(P', Q')``.
    a : float, optional
        Distance offset in pixels (> 0): small values let lines hold
        their pixels firmly, large values make the field smoother.
    b : float, optional
        Falloff exponent (>= 0; the paper uses 0.5 .. 2).
    p : float, optional
        Length exponent (0 .. 1): longer lines weigh more for ``p > 0``.

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        The mapped points ``X'``.

    Raises
    ------
    ValueError
        On bad shapes, different line counts, a degenerate line (``P == Q``) or
        out-of-range ``a``, ``b``, ``p``.

    See Also
    --------
    beier_neely_warp, line_coordinates
    course/04_image_morphing.ipynb : line-pair morphing.

    Examples
    --------
    >>> line = [[[0.0, 0.0], [1.0, 0.0]]]
    >>> shifted = [[[5.0, 1.0], [6.0, 1.0]]]
    >>> beier_neely_map([[0.5, 2.0]], line, shifted)  # one pair: a translation
    array([[5.5, 3. ]])
    """
    points = check_array(points, "points", (None, 2))
    lines_from = check_lines(lines_from, "lines_from")
    lines_to = check_lines(lines_to, "lines_to", count=lines_from.shape[0])
    a = check_scalar(a, "a", low=0.0, low_inclusive=False)
    b = check_scalar(b, "b", low=0.0)
    p = check_scalar(p, "p", low=0.0, high=1.0)
    return _map(points, lines_from, lines_to, a, b, p)


def _map(points, lines_from, lines_to, a, b, p, dtype=np.float64):
    return _map_many(points[:, 0], points[:, 1], lines_from, [lines_to], a, b, p, dtype)[0]


def _grid_xy(shape, dtype):
    """Pixel centres of an image, row-major, as two flat arrays x (column) and y (row)."""
    xs = np.tile(np.arange(shape[1], dtype=dtype), shape[0])
    ys = np.repeat(np.arange(shape[0], dtype=dtype), shape[1])
    return xs, ys


def _map_many(xs, ys, lines_from, targets, a, b, p, dtype=np.float64):
    """X' for several target line sets at once (the weights depend on ``lines_from`` only).

    The weighted average is linear in the per-line coordinates, so with
    ``W`` the ``(N, K)`` weights, ``sum_k w_k X'_k = W P' + (W * u) D' + (W * v) N'``:
    three matrix products for all targets together.
    """
    d_from = lines_from[:, 1] - lines_from[:, 0]
    len_from = np.hypot(d_from[:, 0], d_from[:, 1])
    n_from = np.stack([-d_from[:, 1], d_from[:, 0]], axis=-1) / len_from[:, None]
    # u and v are affine in X: u = X . d / |d|^2 - P . d / |d|^2, v = X . n - P . n
    # (K, 1) columns: the arrays below are (K, block), pixels along the fast axis
    a_u = (d_from / len_from[:, None] ** 2).astype(dtype)
    c_u = (-np.sum(lines_from[:, 0] * d_from, axis=1) / len_from**2).astype(dtype)[:, None]
    a_v = n_from.astype(dtype)
    c_v = (-np.sum(lines_from[:, 0] * n_from, axis=1)).astype(dtype)[:, None]
    au0, au1, av0, av1 = a_u[:, 0:1], a_u[:, 1:2], a_v[:, 0:1], a_v[:, 1:2]
    strength = (len_from**p).astype(dtype)[:, None]
    len_d = len_from.astype(dtype)[:, None]
    k = lines_from.shape[0]
    starts, dirs, normals = [], [], []
    for lines_to in targets:  # a handful of line sets, not pixels
        d_to = lines_to[:, 1] - lines_to[:, 0]
        starts.append(lines_to[:, 0])
        dirs.append(d_to)
        normals.append(np.stack([-d_to[:, 1], d_to[:, 0]], axis=-1) / np.hypot(d_to[:, 0], d_to[:, 1])[:, None])
    start_rows = np.concatenate(starts + [np.ones((k, 1))], axis=1).T.astype(dtype)  # last row: sum of w
    dir_rows = np.concatenate(dirs, axis=1).T.astype(dtype)
    normal_rows = np.concatenate(normals, axis=1).T.astype(dtype)
    xs = np.ascontiguousarray(xs, dtype=dtype)
    ys = np.ascontiguousarray(ys, dtype=dtype)
    result = np.empty((2 * len(targets), xs.shape[0]), dtype=dtype)
    for first in range(0, xs.shape[0], _BLOCK):  # cache-sized blocks of pixels, vectorised within
        x0, x1 = xs[first : first + _BLOCK], ys[first : first + _BLOCK]
        u = au0 * x0
        u += au1 * x1
        u += c_u
        v = av0 * x0
        v += av1 * x1
        v += c_v
        if k == 1:
            weight = np.ones_like(u)
        else:
            # distance to the segment: |v| beside it, to P (u < 0) or Q (u > 1) beyond its ends:
            # dist^2 = v^2 + (len * max(|u - 1/2| - 1/2, 0))^2   (in place, to spare memory traffic)
            excess = np.abs(u - 0.5)
            excess -= 0.5
            np.maximum(excess, 0.0, out=excess)
            excess *= len_d
            excess *= excess
            weight = v * v
            weight += excess
            np.sqrt(weight, out=weight)
            weight += a
            np.divide(strength, weight, out=weight)
            if b == 2.0:
                weight *= weight
            elif b != 1.0:
                weight **= b
        summed = start_rows @ weight
        u *= weight
        v *= weight
        summed[:-1] += dir_rows @ u
        summed[:-1] += normal_rows @ v
        result[:, first : first + _BLOCK] = summed[:-1] / summed[-1:]
    return [result[2 * i : 2 * i + 2].T for i in range(len(targets))]


#: The boundary modes of scipy.ndimage.map_coordinates (how samples outside an image are filled).
_SAMPLING_MODES = ("nearest", "constant", "reflect", "mirror", "wrap", "grid-constant",
                   "grid-mirror", "grid-wrap")


def _check_float_dtype(dtype, name="dtype"):
    """``numpy.float32`` or ``numpy.float64`` (as a dtype), else an error naming ``name``."""
    try:
        checked = np.dtype(dtype)
    except TypeError as exc:
        raise TypeError(f"Expected `{name}` to be numpy.float32 or numpy.float64, got {dtype!r}") from exc
    if checked not in (np.dtype(np.float32), np.dtype(np.float64)):
        raise ValueError(f"Expected `{name}` to be numpy.float32 or numpy.float64, got {checked}")
    return checked.type


def beier_neely_warp(image, lines_from, lines_to, a=1.0, b=2.0, p=0.5, *, mode="nearest", cval=0.0,
                     dtype=np.float64):
    r"""Warp an image so that its content on ``lines_from`` moves onto ``lines_to``.

    Each output pixel ``X`` is coloured with the input sampled bilinearly
    (``scipy.ndimage.map_coordinates``, ``order=1``) at
    ``beier_neely_map(X, lines_to, lines_from, a, b, p)`` (backward mapping, as
    in the paper, so there are no holes).

    Parameters
    ----------
    image : array_like, shape (H, W) or (H, W, C)
        The image to warp.
    lines_from, lines_to : array_like, shape (K, 2, 2)
        Lines ``(P, Q)`` in ``(x, y)`` pixel coordinates.
    a, b, p : float, optional
        Weights, see :func:`beier_neely_map`.
    mode, cval : optional
        How samples outside the input are filled (``scipy.ndimage`` modes).
    dtype : numpy dtype, optional
        Precision of the field computation and of the sampling (``np.float32``
        is about 1.3-2x faster; sample positions stay within ~1e-4 px for images
        up to 1000 px). The result is returned as float64 either way.

    Returns
    -------
    numpy.ndarray, shape of ``image``, float
        The warped image (bilinear sampling).

    Raises
    ------
    ValueError
        On a malformed image or bad lines (see :func:`beier_neely_map`), an
        unknown ``mode``, a non-finite ``cval`` or a ``dtype`` other than
        float32 and float64.
    TypeError
        If ``cval`` is not a real number or ``dtype`` is not a dtype.

    See Also
    --------
    beier_neely_morph
    course/04_image_morphing.ipynb : line-pair morphing and its ghosts and folds.

    Examples
    --------
    >>> image = np.arange(16.0).reshape(4, 4)
    >>> lines = [[[0.0, 0.0], [3.0, 0.0]]]
    >>> np.array_equal(beier_neely_warp(image, lines, lines), image)  # identity lines
    True
    """
    image = check_image(image, "image")
    lines_from = check_lines(lines_from, "lines_from")
    lines_to = check_lines(lines_to, "lines_to", count=lines_from.shape[0])
    a = check_scalar(a, "a", low=0.0, low_inclusive=False)
    b = check_scalar(b, "b", low=0.0)
    p = check_scalar(p, "p", low=0.0, high=1.0)
    if not isinstance(mode, str) or mode not in _SAMPLING_MODES:
        raise ValueError(f"Expected `mode` to be one of {_SAMPLING_MODES}, got {mode!r}")
    cval = check_scalar(cval, "cval")
    dtype = _check_float_dtype(dtype)
    source = _map_many(*_grid_xy(image.shape, dtype), lines_to, [lines_from], a, b, p, dtype)[0]
    return sample(image.astype(dtype, copy=False), source.reshape(image.shape[:2] + (2,)), mode=mode,
                  cval=cval).astype(float, copy=False)


def beier_neely_morph(image_0, image_1, lines_0, lines_1, t, a=1.0, b=2.0, p=0.5, *, dtype=np.float64):
    r"""One in-between frame of a line-pair morph.

    The sheet's warps with the feature correspondence given by the lines: the
    in-between lines are :math:`L_t = (1-t) L_0 + t L_1`; ``I_0`` is ``image_0``
    warped from ``L_0`` to ``L_t`` (:math:`W_0`), ``I_1`` is ``image_1`` warped
    from ``L_1`` to ``L_t`` (:math:`W_1`), and the frame is the cross-dissolve
    :math:`(1-t) I_0 + t I_1`.

    Parameters
    ----------
    image_0, image_1 : array_like, same shape (H, W) or (H, W, C)
        The two images, grey or colour, same size.
    lines_0, lines_1 : array_like, shape (K, 2, 2)
        Corresponding feature lines in each image, ``(x, y)`` pixels.
    t : float
        In ``[0, 1]``.
    a, b, p : float, optional
        See :func:`beier_neely_map`.
    dtype : numpy dtype, optional
        See :func:`beier_neely_warp`.

    Returns
    -------
    numpy.ndarray, shape of the images, float
        Both images warped to the in-between lines and cross-dissolved.

    Raises
    ------
    ValueError
        If the images differ in size, the lines are malformed or ``t`` lies
        outside ``[0, 1]``.

    See Also
    --------
    beier_neely_warp, animlib.morphing.cross_dissolve
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> zero, one = np.zeros((4, 4)), np.ones((4, 4))
    >>> lines = [[[0.0, 0.0], [3.0, 3.0]]]
    >>> float(beier_neely_morph(zero, one, lines, lines, 0.25).mean())
    0.25
    """
    image_0 = check_image(image_0, "image_0")
    image_1 = check_image(image_1, "image_1")
    check_same_size(image_0, image_1)
    lines_0 = check_lines(lines_0, "lines_0")
    lines_1 = check_lines(lines_1, "lines_1", count=lines_0.shape[0])
    t = check_scalar(t, "t", low=0.0, high=1.0)
    a = check_scalar(a, "a", low=0.0, low_inclusive=False)
    b = check_scalar(b, "b", low=0.0)
    p = check_scalar(p, "p", low=0.0, high=1.0)
    lines_t = check_lines((1.0 - t) * lines_0 + t * lines_1, "(1 - t) lines_0 + t lines_1")
    # both warps measure the output pixels against the same lines L_t: one set of weights
    source_0, source_1 = _map_many(*_grid_xy(image_0.shape, dtype), lines_t, [lines_0, lines_1], a, b, p, dtype)
    shape = image_0.shape[:2] + (2,)
    warped_0 = sample(image_0.astype(dtype, copy=False), source_0.reshape(shape))
    warped_1 = sample(image_1.astype(dtype, copy=False), source_1.reshape(shape))
    warped_0 *= 1.0 - t
    warped_1 *= t
    warped_0 += warped_1
    return warped_0.astype(float, copy=False)
