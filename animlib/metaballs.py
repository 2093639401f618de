r"""Metaballs (元球): implicit surfaces from summed radial fields, and their fusion.

Each ball :math:`i` with centre :math:`c_i`, radius :math:`R_i` and strength
:math:`b_i` contributes a radial field :math:`b_i f(r/R_i)` that falls off with
the distance :math:`r = \|x - c_i\|`; the surface is the iso-surface

.. math::

    F(x) = \sum_i b_i f\!\left(\frac{\|x - c_i\|}{R_i}\right) = T.

Field functions (:func:`field_function`), with :math:`s = r/R`:

* Blinn (1982), "blobby molecules": :math:`f = e^{B(1 - s^2)}` with
  blobbiness :math:`B > 0`, so :math:`f(1) = 1`: with :math:`T = b` an isolated
  ball has radius :math:`R`. Never exactly zero.
* Wyvill, McPheeters & Wyvill (1986), "soft objects":
  :math:`f = 1 - \tfrac49 s^6 + \tfrac{17}9 s^4 - \tfrac{22}9 s^2` for
  :math:`s \le 1`, else 0 (:math:`f(\tfrac12) = \tfrac12`, zero slope at 0 and 1).
* Murakami & Ichihashi (1987): :math:`f = (1 - s^2)^2` for :math:`s \le 1`, else 0.
* Nishimura et al. (1985), the original "metaball": :math:`1 - 3s^2` for
  :math:`s \le \tfrac13`, :math:`\tfrac32(1 - s)^2` for
  :math:`\tfrac13 \le s \le 1`, else 0.

Iso-surfaces come from a well-kept marching cubes (scikit-image's, or
libigl's ``igl.copyleft.marching_cubes``) in 3D and marching squares
(``skimage.measure.find_contours``) in 2D. :func:`fusion_shape` measures and
classifies the fusion of two equal balls as they approach — the sheet's
sequence *apart, bulging, peanut, capsule, one ball*.

See Also
--------
course/05_particles.ipynb : metaball fusion in 2D and 3D.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from animlib._validation import check_array, check_indices, check_scalar

__all__ = [
    "FIELD_KINDS",
    "FUSION_STAGES",
    "field_function",
    "iso_radius",
    "field",
    "sample_grid",
    "isosurface",
    "isocontours",
    "mesh_volume",
    "FusionShape",
    "fusion_shape",
    "fusion_sequence",
]

FIELD_KINDS = ("blinn", "wyvill", "murakami", "nishimura")
"""The field functions, by the names of their authors."""

FUSION_STAGES = ("apart", "bulging", "peanut", "capsule", "one ball")
"""The sheet's stages of two metaballs fusing, in order."""


def _check_kind(kind):
    if kind not in FIELD_KINDS:
        raise ValueError(f"Expected `kind` to be one of {FIELD_KINDS}, got {kind!r}")
    return kind


def field_function(s, kind="wyvill", blobbiness=2.0):
    r"""A radial field function :math:`f(s)` of the normalised distance :math:`s = r/R`.

    .. math::

        f_{Blinn} = e^{B(1-s^2)},\quad
        f_{Wyvill} = 1 - \tfrac49 s^6 + \tfrac{17}9 s^4 - \tfrac{22}9 s^2,\quad
        f_{Murakami} = (1 - s^2)^2,\quad
        f_{Nishimura} = \begin{cases}1 - 3s^2 & s \le \frac13\\
                        \frac32(1-s)^2 & \frac13 \le s \le 1\end{cases}

    The last three are 0 for :math:`s \ge 1` (compact support).

    Parameters
    ----------
    s : array_like
        Normalised distances :math:`s \ge 0`.
    kind : {"blinn", "wyvill", "murakami", "nishimura"}
    blobbiness : float, optional
        Blinn's :math:`B > 0`.

    Returns
    -------
    numpy.ndarray
        Shaped like ``s``.

    Raises
    ------
    ValueError
        Unknown ``kind``, negative or non-finite ``s``, non-positive ``blobbiness``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> float(field_function(0.5, "wyvill")), float(field_function(1.0, "murakami"))
    (0.5, 0.0)
    """
    _check_kind(kind)
    s = check_array(s, "s")
    if np.any(s < 0):
        raise ValueError(f"Expected `s` >= 0, got minimum {np.min(s)}")
    blobbiness = check_scalar(blobbiness, "blobbiness", low=0.0, low_inclusive=False)
    return _kernel(s, kind, blobbiness)


def _kernel(s, kind, blobbiness):
    s2 = s * s
    if kind == "blinn":
        return np.exp(blobbiness * (1.0 - s2))
    inside = s < 1.0
    if kind == "wyvill":
        value = 1.0 + s2 * (-22.0 / 9.0 + s2 * (17.0 / 9.0 - 4.0 / 9.0 * s2))
    elif kind == "murakami":
        value = (1.0 - s2) ** 2
    else:  # nishimura
        value = np.where(s <= 1.0 / 3.0, 1.0 - 3.0 * s2, 1.5 * (1.0 - s) ** 2)
    return np.where(inside, value, 0.0)


def iso_radius(threshold, radius=1.0, kind="wyvill", strength=1.0, blobbiness=2.0):
    r"""Radius of the iso-surface :math:`b f(r/R) = T` of one isolated ball.

    Solved in closed form: Blinn :math:`r = R\sqrt{1 - \ln(T/b)/B}`;
    Murakami :math:`r = R\sqrt{1 - \sqrt{T/b}}`; Nishimura by its two
    quadratic pieces; Wyvill as the root in :math:`[0, 1]` of the cubic in
    :math:`s^2` (``numpy.roots``).

    Parameters
    ----------
    threshold : float
        :math:`T > 0`.
    radius : float, optional
        :math:`R > 0`.
    kind : str, optional
        See :func:`field_function`.
    strength : float, optional
        :math:`b > 0`.
    blobbiness : float, optional
        Blinn's :math:`B`.

    Returns
    -------
    float
        0 when :math:`T \ge b f(0)` (the ball is invisible).

    Raises
    ------
    ValueError
        Non-positive ``threshold``, ``radius``, ``strength`` or ``blobbiness``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> iso_radius(0.5, radius=2.0, kind="wyvill")
    1.0
    >>> iso_radius(1.0, radius=3.0, kind="blinn")
    3.0
    """
    _check_kind(kind)
    t = check_scalar(threshold, "threshold", low=0.0, low_inclusive=False)
    radius = check_scalar(radius, "radius", low=0.0, low_inclusive=False)
    b = check_scalar(strength, "strength", low=0.0, low_inclusive=False)
    blob = check_scalar(blobbiness, "blobbiness", low=0.0, low_inclusive=False)
    q = t / b
    if kind == "blinn":
        s2 = 1.0 - np.log(q) / blob
        return float(radius * np.sqrt(s2)) if s2 > 0 else 0.0
    if q >= 1.0:
        return 0.0
    if kind == "murakami":
        return float(radius * np.sqrt(1.0 - np.sqrt(q)))
    if kind == "nishimura":
        if q >= 2.0 / 3.0:  # inner piece 1 - 3 s^2 (f(1/3) = 2/3)
            return float(radius * np.sqrt((1.0 - q) / 3.0))
        return float(radius * (1.0 - np.sqrt(2.0 * q / 3.0)))
    roots = np.roots([-4.0 / 9.0, 17.0 / 9.0, -22.0 / 9.0, 1.0 - q])
    real = roots[np.abs(roots.imag) < 1e-9].real
    s2 = real[(real >= -1e-12) & (real <= 1.0 + 1e-12)].min()
    return float(radius * np.sqrt(max(s2, 0.0)))


def _check_balls(centers, radii, strengths, dim=None):
    centers = check_array(centers, "centers", (None, None))
    if dim is not None and centers.shape[1] != dim:
        raise ValueError(f"Expected `centers` to have shape (m, {dim}), got {centers.shape}")
    if centers.shape[1] not in (2, 3):
        raise ValueError(f"Expected `centers` to have shape (m, 2) or (m, 3), got {centers.shape}")
    m = centers.shape[0]
    if m == 0:
        raise ValueError("Expected `centers` to hold at least one ball, got 0")
    def per_ball(value, name):
        array = check_array(value, name)
        if array.shape not in ((), (m,)):
            raise ValueError(f"Expected `{name}` to be a scalar or have shape ({m},), "
                             f"got {array.shape}")
        return np.broadcast_to(array, (m,)).astype(float)

    radii = per_ball(radii, "radii")
    if np.any(radii <= 0):
        raise ValueError(f"Expected `radii` > 0, got minimum {np.min(radii)}")
    strengths = per_ball(1.0 if strengths is None else strengths, "strengths")
    return centers, radii, strengths


def field(points, centers, radii, kind="wyvill", strengths=None, blobbiness=2.0):
    r"""The summed field :math:`F(x) = \sum_i b_i f(\|x - c_i\|/R_i)`.

    Vectorised over points; the sum runs over balls one at a time (memory
    :math:`O(\text{points})`, not points × balls).

    Parameters
    ----------
    points : array_like, shape (..., d)
        d = 2 or 3 (m).
    centers : array_like, shape (m, d)
        Ball centres :math:`c_i`.
    radii : float or array_like, shape (m,)
        :math:`R_i > 0`.
    kind : str, optional
        See :func:`field_function`.
    strengths : float or array_like, shape (m,), optional
        :math:`b_i` (default 1; negative values carve).
    blobbiness : float, optional
        Blinn's :math:`B`.

    Returns
    -------
    numpy.ndarray, shape (...)

    Raises
    ------
    ValueError
        Mismatched dimensions, non-positive radii, unknown ``kind``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> float(field([[0.5, 0, 0]], [[0, 0, 0], [1, 0, 0]], 1.0, "murakami")[0])
    1.125
    """
    _check_kind(kind)
    centers, radii, strengths = _check_balls(centers, radii, strengths)
    points = check_array(points, "points", (..., centers.shape[1]))
    blobbiness = check_scalar(blobbiness, "blobbiness", low=0.0, low_inclusive=False)
    total = np.zeros(points.shape[:-1])
    for center, radius, strength in zip(centers, radii, strengths):  # accumulate ball by ball
        s = np.sqrt(np.sum((points - center) ** 2, axis=-1)) / radius
        total += strength * _kernel(s, kind, blobbiness)
    return total


def _reach(threshold, radii, strengths, kind, blobbiness):
    """Per ball, the distance beyond which its field is below T / m (m positive balls).

    Outside every ball's reach the total field is below T, so the union of the
    reaches encloses the surface.
    """
    positive = strengths > 0
    share = threshold / max(int(np.count_nonzero(positive)), 1)
    return np.array([
        iso_radius(share, radius, kind, strength, blobbiness) if strength > 0 else 0.0
        for radius, strength in zip(radii, strengths)  # one closed form per ball
    ])


def sample_grid(centers, radii, threshold, kind="wyvill", resolution=64, bounds=None,
                strengths=None, blobbiness=2.0):
    r"""The field sampled on a regular grid that encloses the iso-surface.

    Without ``bounds`` the box is the union of the balls' *reach*: the
    distance at which one ball's field drops to :math:`T/m` (:math:`m` balls),
    beyond which the sum cannot reach :math:`T`; plus two cells of margin.

    Parameters
    ----------
    centers : array_like, shape (m, d)
        d = 2 or 3.
    radii : float or array_like, shape (m,)
    threshold : float
        :math:`T > 0`.
    kind : str, optional
    resolution : int, optional
        Samples along the longest side (>= 8).
    bounds : array_like, shape (2, d), optional
        Lower and upper corners.
    strengths : float or array_like, optional
    blobbiness : float, optional

    Returns
    -------
    values : numpy.ndarray, shape (n_1, ..., n_d)
        ``values[i, j, (k)]`` at ``origin + (i, j, (k)) * spacing`` ("ij" indexing).
    origin : numpy.ndarray, shape (d,)
    spacing : numpy.ndarray, shape (d,)

    Raises
    ------
    ValueError
        Bad balls, non-positive threshold, resolution < 8, bad bounds.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> values, origin, spacing = sample_grid([[0.0, 0.0]], 1.0, 0.5, resolution=32)
    >>> values.shape[0] >= 32, bool(values.max() > 0.9)
    (True, True)
    """
    _check_kind(kind)
    centers, radii, strengths = _check_balls(centers, radii, strengths)
    threshold = check_scalar(threshold, "threshold", low=0.0, low_inclusive=False)
    resolution = check_scalar(resolution, "resolution", low=8, integer=True)
    dim = centers.shape[1]
    if bounds is None:
        reach = _reach(threshold, radii, strengths, kind, blobbiness)
        lower = np.min(centers - reach[:, None], axis=0)
        upper = np.max(centers + reach[:, None], axis=0)
        cell = np.max(upper - lower) / (resolution - 5)
        lower, upper = lower - 2 * cell, upper + 2 * cell
    else:
        lower, upper = check_array(bounds, "bounds", (2, dim))
        if np.any(upper <= lower):
            raise ValueError("Expected `bounds` to have upper > lower in every axis")
    spacing_target = np.max(upper - lower) / (resolution - 1)
    counts = np.maximum(np.ceil((upper - lower) / spacing_target).astype(int) + 1, 2)
    spacing = (upper - lower) / (counts - 1)
    axes = [lower[k] + spacing[k] * np.arange(counts[k]) for k in range(dim)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    values = field(grid, centers, radii, kind, strengths, blobbiness)
    return values, lower, spacing


def isosurface(centers, radii, threshold, kind="wyvill", resolution=64, bounds=None,
               strengths=None, blobbiness=2.0, method="skimage"):
    r"""Triangle mesh of the metaball surface :math:`F(x) = T` by marching cubes.

    Parameters
    ----------
    centers : array_like, shape (m, 3)
    radii : float or array_like, shape (m,)
    threshold : float
        :math:`T > 0`.
    kind, resolution, bounds, strengths, blobbiness
        See :func:`sample_grid`.
    method : {"skimage", "igl"}
        ``skimage.measure.marching_cubes`` (Lewiner) or
        ``igl.copyleft.marching_cubes``.

    Returns
    -------
    vertices : numpy.ndarray, shape (n, 3)
        m.
    faces : numpy.ndarray of int, shape (f, 3)
        Oriented with outward normals (towards decreasing :math:`F`), so
        :func:`mesh_volume` is positive.

    Raises
    ------
    ValueError
        See :func:`sample_grid`; also when the surface is empty
        (:math:`T` above the field everywhere) or ``method`` is unknown.

    See Also
    --------
    course/05_particles.ipynb

    Examples
    --------
    >>> V, F = isosurface([[0.0, 0.0, 0.0]], 2.0, 0.5, resolution=40)
    >>> r = np.linalg.norm(V, axis=1)
    >>> bool(np.all(np.abs(r - 1.0) < 0.02))
    True
    """
    if method not in ("skimage", "igl"):
        raise ValueError(f"Expected `method` to be 'skimage' or 'igl', got {method!r}")
    centers = check_array(centers, "centers", (None, 3))
    values, origin, spacing = sample_grid(centers, radii, threshold, kind, resolution, bounds,
                                          strengths, blobbiness)
    if not (values.max() > threshold > values.min()):
        raise ValueError(
            f"Expected `threshold` between the field's minimum and maximum on the grid "
            f"({values.min():.3g}, {values.max():.3g}), got {threshold}: the surface is empty"
        )
    if method == "skimage":
        from skimage.measure import marching_cubes

        vertices, faces, _, _ = marching_cubes(values, level=threshold, spacing=tuple(spacing))
        vertices = vertices + origin
    else:
        import igl.copyleft

        axes = [origin[k] + spacing[k] * np.arange(values.shape[k]) for k in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
        # libigl wants x fastest and values < 0 inside
        points = grid.transpose(2, 1, 0, 3).reshape(-1, 3)
        signed = (threshold - values).transpose(2, 1, 0).ravel()
        vertices, faces = igl.copyleft.marching_cubes(
            np.ascontiguousarray(signed), np.ascontiguousarray(points),
            values.shape[0], values.shape[1], values.shape[2], 0.0)
    faces = np.asarray(faces, dtype=np.int64)
    if mesh_volume(vertices, faces) < 0:
        faces = faces[:, ::-1].copy()
    return np.asarray(vertices, float), faces


def mesh_volume(vertices, faces):
    r"""Signed volume enclosed by a closed triangle mesh (divergence theorem).

    .. math::

        V = \frac16\sum_f (a_f \times b_f)\cdot c_f.

    Parameters
    ----------
    vertices : array_like, shape (n, 3)
    faces : array_like of int, shape (f, 3)

    Returns
    -------
    float
        Positive for outward-oriented faces.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    >>> F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> round(mesh_volume(V, F), 12)
    0.166666666667
    """
    vertices = check_array(vertices, "vertices", (None, 3))
    faces = check_indices(faces, "faces", vertices.shape[0], (None, 3))
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", np.cross(a, b), c).sum() / 6.0)


def isocontours(centers, radii, threshold, kind="wyvill", resolution=128, bounds=None,
                strengths=None, blobbiness=2.0):
    r"""Closed curves :math:`F(x, y) = T` of 2D metaballs by marching squares.

    Parameters
    ----------
    centers : array_like, shape (m, 2)
    radii, threshold, kind, resolution, bounds, strengths, blobbiness
        See :func:`sample_grid`.

    Returns
    -------
    list of numpy.ndarray, each shape (k, 2)
        One polyline per connected curve, in world coordinates; closed curves
        repeat their first point at the end (``skimage.measure.find_contours``).

    Raises
    ------
    ValueError
        See :func:`sample_grid`.

    See Also
    --------
    course/05_particles.ipynb

    Examples
    --------
    >>> len(isocontours([[0.0, 0.0], [3.0, 0.0]], 1.0, 0.5)), len(isocontours([[0.0, 0.0], [0.6, 0.0]], 1.0, 0.5))
    (2, 1)
    """
    from skimage.measure import find_contours

    centers = check_array(centers, "centers", (None, 2))
    values, origin, spacing = sample_grid(centers, radii, threshold, kind, resolution, bounds,
                                          strengths, blobbiness)
    return [origin + c * spacing for c in find_contours(values, threshold)]


# =========================================================================== fusion
@dataclass(frozen=True)
class FusionShape:
    """Measurements of the surface of two equal balls at distance ``distance``.

    The balls sit at :math:`(\\pm d/2, 0, 0)`; the surface is rotationally
    symmetric about the x axis.

    Attributes
    ----------
    distance : float
        :math:`d`.
    stage : str
        One of :data:`FUSION_STAGES`.
    connected : bool
        One surface (the field at the midpoint reaches :math:`T`).
    inner_extent, outer_extent : float
        Distance from a centre to the surface along the axis towards / away
        from the other ball (for a connected surface ``inner_extent`` is
        :math:`d/2`).
    waist_radius : float
        Radius of the cross-section at the midplane (0 when apart).
    max_radius : float
        Largest cross-section radius.
    half_length : float
        Half the surface's extent along the axis.
    isolated_radius : float
        :func:`iso_radius` of one ball alone.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    """

    distance: float
    stage: str
    connected: bool
    inner_extent: float
    outer_extent: float
    waist_radius: float
    max_radius: float
    half_length: float
    isolated_radius: float


def _bisect(func, low, high, iterations=80):
    """Vectorised bisection for a function positive at ``low`` and negative at ``high``."""
    low, high = np.array(low, float), np.array(high, float)
    for _ in range(iterations):  # bisection is sequential; vectorised over all roots
        mid = 0.5 * (low + high)
        positive = func(mid) > 0
        low = np.where(positive, mid, low)
        high = np.where(positive, high, mid)
    return 0.5 * (low + high)


def fusion_shape(distance, radius=1.0, threshold=0.5, kind="wyvill", blobbiness=2.0,
                 tolerance=1e-3, round_tolerance=0.05, n_sections=256):
    r"""Measure and classify two equal metaballs at centre distance :math:`d`.

    The balls sit at :math:`(\pm d/2, 0, 0)`. With :math:`F(x, \rho)` the
    field at axial coordinate :math:`x` and distance :math:`\rho` from the
    axis (strictly decreasing in :math:`\rho`), and :math:`r_0` the isolated
    radius (:func:`iso_radius`), the stages are, in the order they happen as
    :math:`d` decreases:

    * **apart** — :math:`F(0, 0) < T` and the facing sides are undeformed:
      inner extent :math:`-` outer extent :math:`\le` ``tolerance`` :math:`\cdot r_0`;
    * **bulging** — still two surfaces, but the facing sides bulge towards
      each other (inner extent larger than the outer one);
    * **peanut** — one surface with a waist: the midplane radius is below the
      largest cross-section radius by more than ``tolerance`` (relative);
    * **capsule** — one surface without a waist, still elongated: half
      length :math:`>` (1 + ``round_tolerance``) :math:`\times` the largest radius;
    * **one ball** — round within ``round_tolerance``.

    The extents and radii are found by vectorised bisection on the exact field
    (no mesh), so the classification does not depend on a grid.

    Parameters
    ----------
    distance : float
        :math:`d \ge 0` (m).
    radius : float, optional
        :math:`R` of both balls.
    threshold : float, optional
        :math:`T` (strength :math:`b = 1`).
    kind : str, optional
        See :func:`field_function`.
    blobbiness : float, optional
    tolerance, round_tolerance : float, optional
        Relative tolerances of the classification.
    n_sections : int, optional
        Cross-sections sampled along the axis for the largest radius.

    Returns
    -------
    FusionShape

    Raises
    ------
    ValueError
        Negative ``distance``; a threshold at which a single ball is empty.

    See Also
    --------
    fusion_sequence, course/05_particles.ipynb

    Examples
    --------
    >>> [fusion_shape(d, kind="wyvill").stage for d in (2.0, 1.45, 1.0, 0.6, 0.0)]
    ['apart', 'bulging', 'peanut', 'capsule', 'one ball']
    """
    _check_kind(kind)
    d = check_scalar(distance, "distance", low=0.0)
    radius = check_scalar(radius, "radius", low=0.0, low_inclusive=False)
    threshold = check_scalar(threshold, "threshold", low=0.0, low_inclusive=False)
    tolerance = check_scalar(tolerance, "tolerance", low=0.0)
    round_tolerance = check_scalar(round_tolerance, "round_tolerance", low=0.0)
    n_sections = check_scalar(n_sections, "n_sections", low=8, integer=True)
    r0 = iso_radius(threshold, radius, kind, 1.0, blobbiness)
    if r0 <= 0:
        raise ValueError(f"Expected `threshold` below a single ball's peak field, got {threshold}")
    half = 0.5 * d

    def F(x, rho):
        s1 = np.sqrt((x - half) ** 2 + rho**2) / radius
        s2 = np.sqrt((x + half) ** 2 + rho**2) / radius
        return _kernel(s1, kind, blobbiness) + _kernel(s2, kind, blobbiness)

    reach = iso_radius(threshold / 2.0, radius, kind, 1.0, blobbiness) + 1e-9
    far = half + reach
    # outer extent along +x from the right centre: F decreases beyond the centre
    outer = float(_bisect(lambda x: F(x, 0.0) - threshold, half, max(far, half + r0))) - half
    connected = bool(F(0.0, 0.0) >= threshold)
    if not connected:
        # inner extent: first crossing walking from the right centre towards the midpoint
        ts = np.linspace(0.0, half, 2049)
        below = np.flatnonzero(F(half - ts, 0.0) < threshold)
        k = below[0]
        inner = float(_bisect(lambda t: F(half - t, 0.0) - threshold, ts[k - 1], ts[k]))
        stage = "bulging" if inner - outer > tolerance * r0 else "apart"
        return FusionShape(d, stage, False, inner, outer, 0.0, float(_max_section(
            F, half - inner, half + outer, threshold, reach + half, n_sections)),
            0.5 * (inner + outer), r0)
    length = half + outer
    xs = np.linspace(0.0, length, n_sections)
    sections = _sections(F, xs, threshold, reach + half)
    waist, biggest = float(sections[0]), float(sections.max())
    if waist < biggest * (1.0 - tolerance):
        stage = "peanut"
    elif length > biggest * (1.0 + round_tolerance):
        stage = "capsule"
    else:
        stage = "one ball"
    return FusionShape(d, stage, True, half, outer, waist, biggest, length, r0)


def _sections(F, xs, threshold, rho_max):
    """Cross-section radii rho(x) with F(x, rho) = T (0 where F(x, 0) < T)."""
    inside = F(xs, 0.0) >= threshold
    rho = _bisect(lambda r: F(xs, r) - threshold, np.zeros_like(xs), np.full_like(xs, rho_max))
    return np.where(inside, rho, 0.0)


def _max_section(F, x_low, x_high, threshold, rho_max, n):
    xs = np.linspace(x_low, x_high, n)
    return _sections(F, xs, threshold, rho_max).max()


def fusion_sequence(distances, radius=1.0, threshold=0.5, kind="wyvill", **kwargs):
    """The fusion stage at each distance (see :func:`fusion_shape`).

    Parameters
    ----------
    distances : array_like, shape (k,)
        Centre distances (m).
    radius, threshold, kind, **kwargs
        Passed to :func:`fusion_shape`.

    Returns
    -------
    list of str
        One of :data:`FUSION_STAGES` per distance.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> stages = fusion_sequence(np.linspace(2.0, 0.0, 41))
    >>> list(dict.fromkeys(stages)) == list(FUSION_STAGES)
    True
    """
    distances = check_array(distances, "distances", (None,))
    return [fusion_shape(d, radius, threshold, kind, **kwargs).stage for d in distances]
