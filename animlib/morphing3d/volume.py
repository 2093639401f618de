"""Feature-based volume morphing (Lerios, Garfinkle & Levoy 1995) and a ray caster (体变形).

Source ``S`` and target ``T`` are volumes (density/opacity and colour on a
regular grid). The animator pairs feature elements (特征元素) -- points,
lines, rectangles and boxes -- each with a local frame: a position ``c`` and
three orthonormal axes ``x, y, z`` (stored as the rows of ``axes``) and scales
``s_x, s_y, s_z`` (its extent along each axis, m). At time ``t`` each pair
is interpolated (``c`` and ``s`` linearly, the orientation by quaternion
slerp), and a point ``p`` of the in-between volume is pulled back into ``S``
(and likewise into ``T``) through every feature,

.. math::

    u = \\mathrm{diag}(s(t))^{-1} R(t)^T (p - c(t)), \\qquad
    p_S^{(i)} = c_S + R_S \\, \\mathrm{diag}(s_S) \\, u ,

and the results are averaged with weights that fall off with the distance of
``p`` to the feature element at time ``t``,
:math:`w_i = (a + d_i)^{-b}` -- the 3D generalisation of Beier & Neely's
line pairs. The two warped volumes ``S'`` and ``T'`` are aligned; their
colours and opacities are cross-dissolved, ``(1 - t) S' + t T'``, and the
result is rendered by volume ray casting with front-to-back compositing
(:func:`render_volume`).

Each feature's map is affine, so on a grid it is evaluated separably (a sum
of three broadcast axis terms) instead of a 3x3 product per voxel. The chapter
notebook is ``course/05_morphing_3d.ipynb``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import map_coordinates

from animlib._validation import check_array, check_indices, check_scalar
from animlib.rotations import matrix_from_quat, quat_from_matrix, slerp

__all__ = [
    "FEATURE_KINDS",
    "Feature",
    "make_feature",
    "interpolate_feature",
    "feature_transform",
    "frame_transform",
    "feature_distance",
    "warp_points",
    "Volume",
    "voxelize_sdf",
    "voxelize_mesh",
    "density_from_sdf",
    "sample_volume",
    "warp_volume",
    "morph_volumes",
    "render_volume",
]

#: The feature element types and the local axes along which each has extent.
FEATURE_KINDS = {"point": 0, "line": 1, "rectangle": 2, "box": 3}


@dataclass(frozen=True)
class Feature:
    """A Lerios feature element: kind, centre ``c`` (3,), ``axes`` (3, 3) rows ``x, y, z``, ``scales`` (3,).

    Attributes
    ----------
    kind : {"point", "line", "rectangle", "box"}
        The element's dimension (0 to 3 spanned axes).
    centre : numpy.ndarray, shape (3,)
        Centre :math:`c`, metres.
    axes : numpy.ndarray, shape (3, 3)
        Rows ``x, y, z``: a right-handed orthonormal frame.
    scales : numpy.ndarray, shape (3,)
        Extents :math:`s` along the axes, metres.

    See Also
    --------
    make_feature : build and check one.
    interpolate_feature, feature_transform : use one.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).
    """

    kind: str
    centre: np.ndarray
    axes: np.ndarray
    scales: np.ndarray


def make_feature(kind, centre, axes=None, scales=(1.0, 1.0, 1.0)):
    """Build and check a feature element.

    Parameters
    ----------
    kind : {"point", "line", "rectangle", "box"}
        The element spans ``[-s/2, s/2]`` along its first 0, 1, 2 or 3 axes.
    centre : array_like (3,)
        ``c`` (m).
    axes : array_like (3, 3), optional
        Rows ``x, y, z``: a right-handed orthonormal frame (default: the world axes).
    scales : array_like (3,)
        ``s_x, s_y, s_z`` > 0 (m).

    Returns
    -------
    Feature
        The checked feature (arrays copied).

    Raises
    ------
    ValueError
        Unknown kind, non-orthonormal or left-handed axes, non-positive scales.

    See Also
    --------
    interpolate_feature : the in-between feature.
    warp_points : the warp the features drive.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> f = make_feature("line", [0, 0, 0], scales=[2.0, 1.0, 1.0])
    >>> f.kind, f.scales.tolist()
    ('line', [2.0, 1.0, 1.0])
    """
    if kind not in FEATURE_KINDS:
        raise ValueError(f"Expected `kind` to be one of {list(FEATURE_KINDS)}, got {kind!r}")
    centre = check_array(centre, "centre", (3,))
    axes = np.eye(3) if axes is None else check_array(axes, "axes", (3, 3))
    if not np.allclose(axes @ axes.T, np.eye(3), atol=1e-6) or np.linalg.det(axes) < 0:
        raise ValueError("Expected `axes` to be a right-handed orthonormal frame (rows x, y, z)")
    scales = check_array(scales, "scales", (3,))
    if np.any(scales <= 0):
        raise ValueError(f"Expected `scales` > 0, got {scales}")
    return Feature(kind, centre.copy(), axes.copy(), scales.copy())


def _check_feature(feature, name):
    if not isinstance(feature, Feature):
        raise TypeError(f"Expected `{name}` to be a Feature (see make_feature), got {type(feature).__name__}")
    if feature.kind not in FEATURE_KINDS:
        raise ValueError(f"Expected `{name}.kind` to be one of {list(FEATURE_KINDS)}, got {feature.kind!r}")
    check_array(feature.centre, f"{name}.centre", (3,))
    check_array(feature.axes, f"{name}.axes", (3, 3))
    scales = check_array(feature.scales, f"{name}.scales", (3,))
    if np.any(scales <= 0):
        raise ValueError(f"Expected `{name}.scales` > 0, got {scales}")
    return feature


def interpolate_feature(source, target, t):
    """The feature at time ``t``: ``c`` and ``s`` linear, the frame by quaternion slerp.

    .. math::

        c(t) = (1 - t) c_S + t c_T, \\quad s(t) = (1 - t) s_S + t s_T, \\quad
        q(t) = \\mathrm{slerp}(q_S, q_T, t)

    where ``q`` is the quaternion of the rotation whose columns are ``x, y, z``.

    Parameters
    ----------
    source, target : Feature
        Features of the same kind at ``t = 0`` and ``t = 1``.
    t : float
        In ``[0, 1]``.

    Returns
    -------
    Feature
        The feature at ``t`` (same kind).

    Raises
    ------
    TypeError
        If ``source`` or ``target`` is not a `Feature`.
    ValueError
        If ``source`` or ``target`` has an unknown kind, the kinds differ or ``t`` is outside
        ``[0, 1]``.

    See Also
    --------
    animlib.rotations.slerp : the frame interpolation.
    warp_points : uses the in-between features.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> a = make_feature("box", [0, 0, 0])
    >>> b = make_feature("box", [2, 0, 0], [[0, 1, 0], [-1, 0, 0], [0, 0, 1]], [3, 1, 1])
    >>> m = interpolate_feature(a, b, 0.5)
    >>> m.centre.tolist(), m.scales.tolist(), np.round(m.axes[0], 6).tolist()
    ([1.0, 0.0, 0.0], [2.0, 1.0, 1.0], [0.707107, 0.707107, 0.0])
    """
    _check_feature(source, "source")
    _check_feature(target, "target")
    if source.kind != target.kind:
        raise ValueError(f"Expected features of one kind, got {source.kind!r} and {target.kind!r}")
    t = check_scalar(t, "t", low=0.0, high=1.0)
    q = slerp(quat_from_matrix(source.axes.T), quat_from_matrix(target.axes.T), t)
    return Feature(source.kind, (1 - t) * source.centre + t * target.centre,
                   matrix_from_quat(q).T, (1 - t) * source.scales + t * target.scales)


def feature_transform(points, moving, fixed):
    """Map points through a feature pair: local coordinates in ``moving``, rebuilt in ``fixed``.

    .. math::

        u = \\mathrm{diag}(s_m)^{-1} R_m^T (p - c_m), \\qquad p' = c_f + R_f \\, \\mathrm{diag}(s_f) \\, u

    with :math:`R` the matrix whose columns are the feature's axes. For a
    point feature only the translation is used (``R`` and ``s`` are ignored).

    Parameters
    ----------
    points : array_like (..., 3)
        Points in ``moving``'s neighbourhood, metres.
    moving, fixed : Feature
        The feature the points follow and the feature they are mapped to (same kind).

    Returns
    -------
    ndarray (..., 3)
        The mapped points :math:`p'`, metres.

    Raises
    ------
    TypeError
        If ``moving`` or ``fixed`` is not a `Feature`.
    ValueError
        If ``moving`` or ``fixed`` has an unknown kind, or ``points`` does not end in 3 or
        is not finite.

    See Also
    --------
    frame_transform : the same from plain arrays.
    warp_points : the weighted average over feature pairs.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> a = make_feature("box", [1, 0, 0], scales=[1, 1, 1])
    >>> b = make_feature("box", [0, 0, 0], [[0, 1, 0], [-1, 0, 0], [0, 0, 1]], [2, 2, 2])
    >>> feature_transform([[2.0, 0, 0]], a, b).round(12).tolist()  # +x in a -> 2 * (new x axis)
    [[0.0, 2.0, 0.0]]
    """
    points = check_array(points, "points", (..., 3))
    _check_feature(moving, "moving")
    _check_feature(fixed, "fixed")
    if moving.kind == "point":
        return points - moving.centre + fixed.centre
    local = ((points - moving.centre) @ moving.axes.T) / moving.scales
    return fixed.centre + (local * fixed.scales) @ fixed.axes


def frame_transform(points, centre_from, axes_from, scales_from, centre_to, axes_to, scales_to):
    """Lerios's transform between two feature frames, from plain arrays.

    .. math::

        u = \\mathrm{diag}(s_{from})^{-1} R_{from}^T (p - c_{from}), \\qquad
        p' = c_{to} + R_{to} \\, \\mathrm{diag}(s_{to}) \\, u ,

    where the *rows* of ``axes`` are the frame's unit vectors ``x, y, z`` (so
    :math:`R = ` ``axes.T`` has them as columns).

    Parameters
    ----------
    points : array_like, shape (..., 3)
        Points, metres.
    centre_from : array_like, shape (3,)
        Origin :math:`c_{from}` of the source frame, metres.
    axes_from : array_like, shape (3, 3)
        Source frame: a right-handed orthonormal frame, rows ``x, y, z``.
    scales_from : array_like, shape (3,)
        Source frame scales :math:`s_{from}`, each ``> 0`` (metres).
    centre_to : array_like, shape (3,)
        Origin :math:`c_{to}` of the target frame, metres.
    axes_to : array_like, shape (3, 3)
        Target frame, rows ``x, y, z``.
    scales_to : array_like, shape (3,)
        Target frame scales :math:`s_{to}`, each ``> 0`` (metres).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        The mapped points :math:`p'`, metres.

    Raises
    ------
    ValueError
        If ``points`` does not end in 3, an axes matrix is not a right-handed
        orthonormal ``(3, 3)``, a scale is not positive or a value is not finite.

    See Also
    --------
    feature_transform : the same on `Feature` objects.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> turn = [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]  # x axis along +y
    >>> frame_transform([[1.0, 0, 0]], [0, 0, 0], np.eye(3), [1, 1, 1], [0, 0, 5], turn, [2, 2, 2]).round(12).tolist()
    [[0.0, 2.0, 5.0]]
    """
    points = check_array(points, "points", (..., 3))
    moving = _frame_feature(centre_from, axes_from, scales_from, "from")
    fixed = _frame_feature(centre_to, axes_to, scales_to, "to")
    return feature_transform(points, moving, fixed)


def _frame_feature(centre, axes, scales, suffix):
    centre = check_array(centre, f"centre_{suffix}", (3,))
    axes = check_array(axes, f"axes_{suffix}", (3, 3))
    scales = check_array(scales, f"scales_{suffix}", (3,))
    if not np.allclose(axes @ axes.T, np.eye(3), atol=1e-6) or np.linalg.det(axes) < 0:
        raise ValueError(f"Expected `axes_{suffix}` to be a right-handed orthonormal frame (rows x, y, z)")
    if np.any(scales <= 0):
        raise ValueError(f"Expected `scales_{suffix}` > 0, got {scales}")
    return Feature("box", centre, axes, scales)


def feature_distance(points, feature):
    """Distance (m) from points ``(..., 3)`` to the feature element (point, segment, rectangle, box).

    Parameters
    ----------
    points : array_like, shape (..., 3)
        Query points, metres.
    feature : Feature
        The feature element.

    Returns
    -------
    numpy.ndarray, shape (...)
        Euclidean distance to the element, metres (0 on or inside it).

    Raises
    ------
    TypeError
        If ``feature`` is not a `Feature`.
    ValueError
        If ``feature`` has an unknown kind, or ``points`` does not end in 3 or is
        not finite.

    See Also
    --------
    warp_points : the weights :math:`(a + d)^{-b}` use it.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> f = make_feature("line", [0, 0, 0], scales=[2.0, 1, 1])
    >>> feature_distance([[3.0, 0, 0], [0, 4.0, 0]], f).tolist()
    [2.0, 4.0]
    """
    points = check_array(points, "points", (..., 3))
    _check_feature(feature, "feature")
    local = (points - feature.centre) @ feature.axes.T
    n = FEATURE_KINDS[feature.kind]
    half = np.where(np.arange(3) < n, feature.scales / 2, 0.0)
    excess = np.maximum(np.abs(local) - half, 0.0)
    return np.linalg.norm(excess, axis=-1)


def _affine(moving, fixed):
    """``(A, b)`` with ``feature_transform(p, moving, fixed) == A p + b``."""
    if moving.kind == "point":
        return np.eye(3), fixed.centre - moving.centre
    A = fixed.axes.T @ np.diag(fixed.scales / moving.scales) @ moving.axes
    return A, fixed.centre - A @ moving.centre


def _apply_affine(A, b, points=None, grid_axes=None):
    """``A p + b`` for points ``(..., 3)``, or separably on a grid of three 1D axes as ``(3, n0, n1, n2)``."""
    if grid_axes is None:
        return points @ A.T + b
    X, Y, Z = grid_axes
    return np.stack([(A[k, 0] * X + b[k])[:, None, None] + (A[k, 1] * Y)[None, :, None]
                     + (A[k, 2] * Z)[None, None, :] for k in range(3)])


def _check_features(source_features, target_features):
    source_features, target_features = list(source_features), list(target_features)
    if len(source_features) == 0 or len(source_features) != len(target_features):
        raise ValueError(
            f"Expected `source_features` and `target_features` to pair up (same length >= 1), "
            f"got {len(source_features)} and {len(target_features)}"
        )
    for i, (fs, ft) in enumerate(zip(source_features, target_features)):
        _check_feature(fs, f"source_features[{i}]")
        _check_feature(ft, f"target_features[{i}]")
    return source_features, target_features


def _warp(source_features, target_features, t, a, b, points=None, grid_axes=None):
    """Pulled-back points: ``(..., 3)`` for points, ``(3, n0, n1, n2)`` on a grid."""
    if grid_axes is None:
        comps = np.moveaxis(points, -1, 0)
        shape = comps.shape
        affine = lambda A, off: np.moveaxis(_apply_affine(A, off, points), -1, 0)  # noqa: E731
    else:
        shape = (3,) + tuple(len(g) for g in grid_axes)
        affine = lambda A, off: _apply_affine(A, off, grid_axes=grid_axes)  # noqa: E731
    total_w = np.zeros(shape[1:])
    in_source = np.zeros(shape)
    in_target = np.zeros(shape)
    for fs, ft in zip(source_features, target_features):  # loop over the (few) features
        now = interpolate_feature(fs, ft, t)
        # distance to the element e(t): its local coordinates are affine in p
        local = affine(now.axes, -now.axes @ now.centre)
        half = np.where(np.arange(3) < FEATURE_KINDS[now.kind], now.scales / 2, 0.0)
        np.abs(local, out=local)
        local -= half.reshape((3,) + (1,) * (local.ndim - 1))
        np.maximum(local, 0.0, out=local)
        w = (a + np.sqrt(local[0] ** 2 + local[1] ** 2 + local[2] ** 2)) ** (-b)
        total_w += w
        for result, fixed in ((in_source, fs), (in_target, ft)):
            result += w * affine(*_affine(now, fixed))
    in_source /= total_w
    in_target /= total_w
    if grid_axes is None:
        return np.moveaxis(in_source, 0, -1), np.moveaxis(in_target, 0, -1)
    return in_source, in_target


def warp_points(points, source_features, target_features, t, *, a=0.05, b=2.0):
    """Pull points of the in-between (at ``t``) back into the source and the target.

    Each feature pair ``i`` interpolated to ``e_i(t)`` maps ``p`` to
    :math:`p_S^{(i)}` and :math:`p_T^{(i)}` (:func:`feature_transform`); the
    results are averaged with weights

    .. math::

        w_i = (a + d_i)^{-b}, \\qquad
        p_S = \\frac{\\sum_i w_i \\, p_S^{(i)}}{\\sum_i w_i},

    ``d_i`` the distance of ``p`` to ``e_i(t)`` (:func:`feature_distance`).

    Parameters
    ----------
    points : array_like (..., 3)
        Points of the in-between, metres.
    source_features, target_features : sequences of Feature, same length >= 1, kinds pairwise equal
        Corresponding feature elements of the source and the target.
    t : float in [0, 1]
        The in-between's time.
    a : float > 0
        Softening distance (m).
    b : float >= 0
        Fall-off exponent.

    Returns
    -------
    in_source, in_target : ndarray (..., 3)
        The pulled-back points :math:`p_S` and :math:`p_T`, metres.

    Raises
    ------
    TypeError
        If an element of a feature sequence is not a `Feature`.
    ValueError
        If ``points`` does not end in 3, the sequences are empty, of different
        lengths or of unequal kinds, ``t`` is outside ``[0, 1]``, ``a <= 0`` or
        ``b < 0``.

    See Also
    --------
    feature_transform, feature_distance : the pieces.
    morph_volumes : the volume morph built on it.
    animlib.morphing.field.beier_neely_map : the 2D original.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> s = [make_feature("point", [0, 0, 0])]
    >>> g = [make_feature("point", [1, 0, 0])]
    >>> ps, pt = warp_points([[0.5, 0, 0]], s, g, 0.5)
    >>> ps.tolist(), pt.tolist()
    ([[0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]])
    """
    points = check_array(points, "points", (..., 3))
    source_features, target_features = _check_features(source_features, target_features)
    t = check_scalar(t, "t", low=0.0, high=1.0)
    a = check_scalar(a, "a", low=0.0, low_inclusive=False)
    b = check_scalar(b, "b", low=0.0)
    return _warp(source_features, target_features, t, a, b, points=points)


@dataclass(frozen=True)
class Volume:
    """A volume on a regular grid: ``density`` (n0, n1, n2) in [0, 1], optional ``color`` (n0, n1, n2, 3).

    Node ``(i, j, k)`` is at ``lower + (i, j, k) * spacing`` (m).

    Attributes
    ----------
    density : numpy.ndarray, shape (n0, n1, n2)
        Opacity per node in ``[0, 1]``.
    lower : numpy.ndarray, shape (3,)
        Position of node ``(0, 0, 0)``, metres.
    spacing : numpy.ndarray, shape (3,)
        Node spacing per axis, metres.
    color : numpy.ndarray, shape (n0, n1, n2, 3) or None
        RGB per node in ``[0, 1]``.

    See Also
    --------
    voxelize_sdf, voxelize_mesh : make one.
    sample_volume, render_volume : use one.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).
    """

    density: np.ndarray
    lower: np.ndarray
    spacing: np.ndarray
    color: np.ndarray | None = None

    @property
    def shape(self):
        """Grid shape ``(n0, n1, n2)``."""
        return self.density.shape

    def coordinates(self):
        """World coordinates of every node, ``(n0, n1, n2, 3)``."""
        axes = [self.lower[a] + self.spacing[a] * np.arange(self.shape[a]) for a in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)


def density_from_sdf(sdf, width):
    """Opacity from a signed distance: 1 inside, 0 outside, a linear ramp of ``width`` (m) across.

    .. math::

        \\rho = \\mathrm{clip}\\left(\\tfrac12 - \\frac{d}{w},\\ 0,\\ 1\\right)

    Parameters
    ----------
    sdf : array_like, shape (...)
        Signed distances, metres (negative inside).
    width : float
        Width of the ramp, metres, ``> 0``.

    Returns
    -------
    numpy.ndarray, shape (...)
        :math:`\\rho = \\mathrm{clip}(1/2 - d / w, 0, 1)`, the shape of ``sdf``.

    Raises
    ------
    ValueError
        If ``sdf`` is not finite or ``width <= 0``.

    See Also
    --------
    voxelize_sdf : density volumes from a signed distance.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> density_from_sdf([-1.0, 0.0, 0.05, 1.0], 0.2)
    array([1.  , 0.5 , 0.25, 0.  ])
    """
    sdf = check_array(sdf, "sdf", None)
    width = check_scalar(width, "width", low=0.0, low_inclusive=False)
    return np.clip(0.5 - sdf / width, 0.0, 1.0)


def _box(lower, upper, resolution):
    lower = check_array(lower, "lower", (3,))
    upper = check_array(upper, "upper", (3,))
    if np.any(upper <= lower):
        raise ValueError(f"Expected `upper` > `lower` on every axis, got {lower} and {upper}")
    resolution = check_scalar(resolution, "resolution", low=2, integer=True)
    return lower, (upper - lower) / (resolution - 1), resolution


def voxelize_sdf(sdf, lower, upper, resolution, *, color=None, width=None):
    """Voxelise a signed-distance function (negative inside) as a density volume.

    Parameters
    ----------
    sdf : callable
        ``(..., 3) -> (...)`` (m).
    lower, upper : array_like (3,)
        Corners of the grid's box, metres.
    resolution : int
        Nodes per axis.
    color : array_like (3,) or callable, optional
        A constant RGB colour or ``(..., 3) -> (..., 3)``.
    width : float, optional
        Ramp width; default 1.5 voxels.

    Returns
    -------
    Volume
        Density ``(n, n, n)`` in ``[0, 1]`` and the optional colour.

    Raises
    ------
    TypeError
        If ``sdf`` is not callable.
    ValueError
        If ``upper <= lower`` on an axis, ``resolution < 2``, ``width <= 0``, ``sdf`` returns non-finite values or
        ``color`` is not ``(3,)``.

    See Also
    --------
    voxelize_mesh : the same for a triangle mesh.
    density_from_sdf : the density ramp.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> vol = voxelize_sdf(lambda x: np.linalg.norm(x, axis=-1) - 1, [-1.5] * 3, [1.5] * 3, 31)
    >>> float(vol.density[15, 15, 15]), float(vol.density[0, 0, 0])
    (1.0, 0.0)
    """
    if not callable(sdf):
        raise TypeError("Expected `sdf` to be a callable of x (..., 3)")
    lower, spacing, n = _box(lower, upper, resolution)
    width = 1.5 * float(spacing.max()) if width is None else width
    volume = Volume(np.zeros((n, n, n)), lower, spacing)
    x = volume.coordinates()
    density = density_from_sdf(np.asarray(sdf(x), dtype=float), width)
    rgb = None
    if color is not None:
        rgb = np.asarray(color(x), dtype=float) if callable(color) else np.broadcast_to(
            check_array(color, "color", (3,)), x.shape).copy()
    return Volume(density, lower, spacing, rgb)


def voxelize_mesh(V, F, lower, upper, resolution, *, color=None, width=None):
    """Voxelise a closed triangle mesh through its signed distance (libigl ``signed_distance``).

    This is the step the sheet calls expensive (几何模型转换为体素表示的计算时间较费):
    one point-to-mesh query per voxel.

    Parameters
    ----------
    V : array_like, shape (nv, 3)
        Vertices, metres.
    F : array_like of int, shape (nf, 3)
        Triangles of a closed mesh.
    lower, upper : array_like, shape (3,)
        Corners of the grid's box, metres.
    resolution : int
        Nodes per axis, ``>= 2``.
    color : array_like, shape (3,), optional (keyword only)
        A constant RGB colour in ``[0, 1]``.
    width : float, optional (keyword only)
        Ramp width, metres (default 1.5 voxels).

    Returns
    -------
    Volume
        Density ``(n, n, n)`` in ``[0, 1]`` and the optional colour.

    Raises
    ------
    ValueError
        If ``V`` is not a finite ``(nv, 3)``, ``F`` not ``(nf, 3)`` indices into
        ``V``, ``upper <= lower`` on an axis, ``resolution < 2``, ``width <= 0`` or ``color`` not ``(3,)``.

    See Also
    --------
    voxelize_sdf : the same for a signed distance.
    igl.signed_distance : the distance queries.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import icosphere
    >>> V, F = icosphere(2)
    >>> vol = voxelize_mesh(V, F, [-1.5] * 3, [1.5] * 3, 9)
    >>> float(vol.density[4, 4, 4]), float(vol.density[0, 0, 0])
    (1.0, 0.0)
    """
    import igl

    V = check_array(V, "V", (None, 3))
    F = np.ascontiguousarray(check_indices(F, "F", len(V), (None, 3)))
    lower, spacing, n = _box(lower, upper, resolution)
    width = 1.5 * float(spacing.max()) if width is None else width
    volume = Volume(np.zeros((n, n, n)), lower, spacing)
    x = volume.coordinates().reshape(-1, 3)
    sdf = igl.signed_distance(x, V, F)[0]
    density = density_from_sdf(np.asarray(sdf).reshape(n, n, n), width)
    rgb = None if color is None else np.broadcast_to(check_array(color, "color", (3,)), (n, n, n, 3)).copy()
    return Volume(density, lower, spacing, rgb)


def _check_volume(volume, name):
    if not isinstance(volume, Volume):
        raise TypeError(f"Expected `{name}` to be a Volume, got {type(volume).__name__}")
    density = check_array(volume.density, f"{name}.density", (None, None, None))
    if min(density.shape) < 2:
        raise ValueError(f"Expected `{name}.density` to have at least 2 nodes per axis, got {density.shape}")
    check_array(volume.lower, f"{name}.lower", (3,))
    spacing = check_array(volume.spacing, f"{name}.spacing", (3,))
    if np.any(spacing <= 0):
        raise ValueError(f"Expected `{name}.spacing` > 0, got {spacing}")
    if volume.color is not None:
        check_array(volume.color, f"{name}.color", density.shape + (3,))
    return volume


def sample_volume(volume, points, order=1):
    """Trilinear samples of density (and colour) at world points ``(..., 3)``; zero outside.

    Parameters
    ----------
    volume : Volume
        The density (and colour) grid.
    points : array_like, shape (..., 3)
        World points, metres.
    order : int, optional
        Spline order of the interpolation, 0 to 5 (1: trilinear).

    Returns
    -------
    density : numpy.ndarray, shape (...)
        Density at the points (0 outside the grid).
    color : numpy.ndarray, shape (..., 3) or None
        Colour at the points (the nearest edge value outside), None without a
        colour grid.

    Raises
    ------
    TypeError
        If ``volume`` is not a `Volume`.
    ValueError
        If ``volume`` has fewer than 2 nodes per axis, ``points`` does not end in 3 or is not
        finite, or ``order`` is outside ``[0, 5]``.

    See Also
    --------
    warp_volume : resample at pulled-back points.
    scipy.ndimage.map_coordinates : the interpolation.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> vol = Volume(np.ones((3, 3, 3)), np.zeros(3), np.ones(3))
    >>> density, color = sample_volume(vol, [[1.0, 1.0, 1.0], [5.0, 0.0, 0.0]])
    >>> density.tolist(), color
    ([1.0, 0.0], None)
    """
    _check_volume(volume, "volume")
    points = check_array(points, "points", (..., 3))
    order = check_scalar(order, "order", low=0, high=5, integer=True)
    idx = ((points - volume.lower) / volume.spacing).reshape(-1, 3).T
    density = map_coordinates(volume.density, idx, order=order, mode="constant", cval=0.0)
    color = None
    if volume.color is not None:
        color = np.stack([map_coordinates(volume.color[..., c], idx, order=order, mode="nearest")
                          for c in range(3)], axis=-1).reshape(points.shape)
    return density.reshape(points.shape[:-1]), color


def _warp_field(volume, source_features, target_features, t, a, b):
    """The pulled-back points of every node, computed separably on the grid."""
    grid_axes = [volume.lower[k] + volume.spacing[k] * np.arange(volume.shape[k]) for k in range(3)]
    return _warp(source_features, target_features, t, a, b, grid_axes=grid_axes)


def _sample_components(volume, comps):
    """Trilinear samples at world points given component-first, ``(3, ...)``."""
    idx = ((comps.reshape(3, -1) - volume.lower[:, None]) / volume.spacing[:, None])
    density = map_coordinates(volume.density, idx, order=1, mode="constant", cval=0.0)
    color = None
    if volume.color is not None:
        color = np.stack([map_coordinates(volume.color[..., c], idx, order=1, mode="nearest")
                          for c in range(3)], axis=-1).reshape(comps.shape[1:] + (3,))
    return density.reshape(comps.shape[1:]), color


def warp_volume(volume, moving_points):
    """Resample ``volume`` at the pulled-back points ``(n0, n1, n2, 3)``: the warped volume.

    Parameters
    ----------
    volume : Volume
        The density (and colour) grid.
    moving_points : array_like, shape (n0, n1, n2, 3)
        For every node, the world point to sample (metres).

    Returns
    -------
    Volume
        The resampled volume on the same grid.

    Raises
    ------
    TypeError
        If ``volume`` is not a `Volume`.
    ValueError
        If ``volume`` has fewer than 2 nodes per axis, or ``moving_points`` is not
        ``volume.shape + (3,)`` or not finite.

    See Also
    --------
    warp_points : the pulled-back points.
    morph_volumes : warp and cross-dissolve.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> vol = voxelize_sdf(lambda x: np.linalg.norm(x, axis=-1) - 1, [-1.5] * 3, [1.5] * 3, 11)
    >>> bool(np.allclose(warp_volume(vol, vol.coordinates()).density, vol.density))
    True
    """
    _check_volume(volume, "volume")
    moving_points = check_array(moving_points, "moving_points", volume.shape + (3,))
    density, color = _sample_components(volume, np.moveaxis(moving_points, -1, 0))
    return Volume(density, volume.lower, volume.spacing, color)


def morph_volumes(source, target, source_features, target_features, t, *, a=0.05, b=2.0):
    """Lerios et al.'s volume morph at ``t``: warp both volumes by the features, then cross-dissolve.

    .. math::

        V_t(p) = (1 - t) \\, S(p_S(p)) + t \\, T(p_T(p))

    for density (opacity) and, when both volumes have one, colour.

    Parameters
    ----------
    source, target : Volume
        On the same grid.
    source_features, target_features : sequences of Feature
        Corresponding feature elements (same length, kinds pairwise equal).
    t : float in [0, 1]
        The in-between's time.
    a, b : float
        Weight parameters (see :func:`warp_points`).

    Returns
    -------
    Volume
        The in-between :math:`V_t` on the common grid.

    Raises
    ------
    TypeError
        If ``source`` or ``target`` is not a `Volume` or a feature is not a
        `Feature`.
    ValueError
        If the volumes are on different grids, ``t`` is outside ``[0, 1]``,
        the feature sequences do not pair up, ``a <= 0`` or ``b < 0``.

    See Also
    --------
    warp_points : the feature warp.
    render_volume : look at the result.
    animlib.morphing.cross_dissolve : the 2D cross-dissolve.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> sdf = lambda c: (lambda x: np.linalg.norm(x - c, axis=-1) - 0.5)
    >>> S = voxelize_sdf(sdf(np.array([-0.5, 0, 0])), [-1.5] * 3, [1.5] * 3, 31)
    >>> T = voxelize_sdf(sdf(np.array([0.5, 0, 0])), [-1.5] * 3, [1.5] * 3, 31)
    >>> M = morph_volumes(S, T, [make_feature("point", [-0.5, 0, 0])], [make_feature("point", [0.5, 0, 0])], 0.5)
    >>> float(M.density[15, 15, 15])  # the sphere is halfway, at the origin
    1.0
    """
    _check_volume(source, "source")
    _check_volume(target, "target")
    if source.shape != target.shape or not (np.allclose(source.lower, target.lower)
                                            and np.allclose(source.spacing, target.spacing)):
        raise ValueError(f"Expected `source` and `target` on the same grid, got {source.shape} and {target.shape}")
    t = check_scalar(t, "t", low=0.0, high=1.0)
    source_features, target_features = _check_features(source_features, target_features)
    a = check_scalar(a, "a", low=0.0, low_inclusive=False)
    b = check_scalar(b, "b", low=0.0)
    ps, pt = _warp_field(source, source_features, target_features, t, a, b)
    ds, cs = _sample_components(source, ps)
    dt, ct = _sample_components(target, pt)
    density = (1 - t) * ds + t * dt
    color = None
    if cs is not None and ct is not None:
        color = (1 - t) * cs + t * ct
    return Volume(density, source.lower, source.spacing, color)


def render_volume(volume, *, azimuth=0.0, elevation=0.3, image_size=128, n_samples=None,
                  light=(0.4, -0.3, 0.85), opacity_scale=1.0, shading=True, background=1.0,
                  half_width=None):
    """Render a volume by orthographic ray casting with front-to-back compositing.

    Each ray samples ``density`` (opacity per voxel length ``alpha``) and colour;
    the image is

    .. math::

        C = \\sum_k c_k \\alpha_k \\prod_{j<k} (1 - \\alpha_j), \\qquad
        \\alpha_k = 1 - (1 - \\rho_k)^{\\Delta / h}

    (``Delta`` the sample step, ``h`` the voxel size), plus the background
    times the remaining transmittance. With ``shading`` each colour is lit by
    a Lambert term with the density gradient as normal (so the morph can be
    relit: a 3D in-between is a model, not an image).

    Parameters
    ----------
    volume : Volume
        The density (and colour) grid to render.
    azimuth, elevation : float
        Camera direction (rad): the camera looks towards the box centre from
        ``(cos e cos a, cos e sin a, sin e)``; z is up.
    image_size : int
        Image side in pixels, ``>= 2``.
    n_samples : int, optional
        Samples per ray (default: 1.5 x the grid size).
    light : array_like (3,)
        Direction towards the light (world).
    opacity_scale : float
        Factor on the opacity per voxel length, ``>= 0``.
    shading : bool
        Lambert shading with the density gradient as normal.
    background : float
        Grey level behind the volume.
    half_width : float, optional
        Half the width of the (square) picture in m; default: half the box diagonal.

    Returns
    -------
    image : ndarray (image_size, image_size, 3)
        RGB in [0, 1]; row 0 at the top.

    Raises
    ------
    TypeError
        If ``volume`` is not a `Volume`.
    ValueError
        If ``volume`` has fewer than 2 nodes per axis, ``image_size`` or ``n_samples`` is below
        2, ``light`` is zero, ``opacity_scale < 0``, ``background`` outside
        ``[0, 1]``, ``half_width <= 0`` or a value is not finite.

    See Also
    --------
    sample_volume : the samples along each ray.
    morph_volumes : volumes worth rendering.
    course/05_morphing_3d.ipynb : feature-based volume morphing (sheet chapter 5).

    Examples
    --------
    >>> empty = Volume(np.zeros((4, 4, 4)), np.zeros(3), np.ones(3))
    >>> float(render_volume(empty, image_size=4, background=0.5).max())
    0.5
    """
    _check_volume(volume, "volume")
    azimuth = check_scalar(azimuth, "azimuth")
    elevation = check_scalar(elevation, "elevation")
    image_size = check_scalar(image_size, "image_size", low=2, integer=True)
    light = check_array(light, "light", (3,))
    if np.linalg.norm(light) == 0:
        raise ValueError("Expected `light` to be a non-zero direction")
    light = light / np.linalg.norm(light)
    opacity_scale = check_scalar(opacity_scale, "opacity_scale", low=0.0)
    background = check_scalar(background, "background", low=0.0, high=1.0)
    n = np.array(volume.shape)
    n_samples = int(1.5 * n.max()) if n_samples is None else check_scalar(n_samples, "n_samples", low=2, integer=True)
    extent = volume.spacing * (n - 1)
    centre = volume.lower + extent / 2
    radius = 0.5 * float(np.linalg.norm(extent))
    view = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    right = np.cross([0.0, 0.0, 1.0], view)
    right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-9 else np.array([0.0, 1.0, 0.0])
    up = np.cross(view, right)
    half_width = radius if half_width is None else check_scalar(half_width, "half_width", low=0.0,
                                                                  low_inclusive=False)
    s = np.linspace(-half_width, half_width, image_size)
    depth = np.linspace(radius, -radius, n_samples)  # front (camera side) to back
    pixel = centre + s[None, :, None] * right + s[::-1, None, None] * up  # row 0 at the top
    pts = pixel[:, :, None, :] + depth[None, None, :, None] * view
    base = np.full(volume.shape + (3,), 0.8) if volume.color is None else volume.color
    if shading:  # Lambert term per voxel, the normal from the density gradient
        grads = np.stack(np.gradient(volume.density, *volume.spacing), axis=-1)
        normal = -grads / np.maximum(np.linalg.norm(grads, axis=-1, keepdims=True), 1e-12)
        lambert = 0.25 + 0.75 * np.clip(normal @ light, 0.0, 1.0)
        base = base * lambert[..., None]
    density, rgb = _sample_components(Volume(volume.density, volume.lower, volume.spacing, base),
                                      np.moveaxis(pts, -1, 0))
    step = 2 * radius / (n_samples - 1)
    rho = np.clip(density * opacity_scale, 0.0, 1.0 - 1e-12)
    alpha = 1.0 - (1.0 - rho) ** (step / float(volume.spacing.min()))
    transmittance = np.cumprod(1.0 - alpha, axis=-1)
    before = np.concatenate([np.ones(alpha.shape[:-1] + (1,)), transmittance[..., :-1]], axis=-1)
    image = np.einsum("hwk,hwkc->hwc", alpha * before, rgb) + background * transmittance[..., -1:]
    return np.clip(image, 0.0, 1.0)
