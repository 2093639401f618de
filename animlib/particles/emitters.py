r"""Emitters: how many particles are born and with which attributes (chapter 5, steps 1-2).

Reeves's stochastic attributes ``mean + Rand() * variance`` with ``Rand()``
uniform on :math:`[-1, 1]` (:func:`reeves_random`; his *variance* is the
half-width of a uniform distribution), the number of new particles per frame
(:func:`particle_count`, optionally per unit of screen area), the emitter
shapes (point, disc, sphere, mesh surface, cone of directions) and the
:class:`Emitter` that :func:`emit` turns into new particles. Randomness
through ``rng=None`` (a seed or a ``numpy.random.Generator``); SI units, z up.
The chapter notebook is ``course/05_particles.ipynb``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from animlib._validation import (
    check_array,
    check_direction as _check_direction,
    check_indices,
    check_rng,
    check_scalar,
)

from ._kernels import _EPS
from .state import ParticleState

__all__ = [
    "reeves_random",
    "particle_count",
    "sample_disc",
    "sample_sphere",
    "sample_mesh_surface",
    "sample_cone",
    "Emitter",
    "emit",
]


def reeves_random(mean, variance, size=None, rng=None):
    r"""Reeves's stochastic parameter :math:`\text{mean} + \text{Rand}()\cdot\text{variance}`.

    .. math::

        p = \bar p + \text{Rand}()\,\Delta p, \qquad \text{Rand}() \sim U[-1, 1].

    Parameters
    ----------
    mean : float or array_like
        :math:`\bar p`.
    variance : float or array_like
        :math:`\Delta p \ge 0`, Reeves's "variance": the half-width, so the
        statistical variance is :math:`\Delta p^2 / 3`.
    size : int or tuple, optional
        Output shape (broadcast with ``mean`` and ``variance``).
    rng : None, int or numpy.random.Generator

    Returns
    -------
    numpy.ndarray or float

    Raises
    ------
    ValueError
        If ``variance`` is negative or a value is not finite.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> p = reeves_random(2.0, 0.5, size=1000, rng=0)
    >>> bool(p.min() >= 1.5 and p.max() <= 2.5)
    True
    """
    rng = check_rng(rng)
    mean = check_array(mean, "mean")
    variance = check_array(variance, "variance")
    if np.any(variance < 0):
        raise ValueError(f"Expected `variance` >= 0, got {np.min(variance)}")
    if size is not None:
        shape = check_array(size, "size", dtype=None)
        if shape.ndim > 1 or (shape.size and not np.issubdtype(shape.dtype, np.integer)) \
                or np.any(shape < 0):
            raise TypeError(f"Expected `size` to be a non-negative int or a tuple of them, "
                            f"got {size!r}")
        size = int(shape) if shape.ndim == 0 else tuple(int(d) for d in shape)
    else:
        size = np.broadcast_shapes(mean.shape, variance.shape)
    value = mean + rng.uniform(-1.0, 1.0, size=size) * variance
    return value.item() if np.ndim(value) == 0 else value


def particle_count(mean, variance, rng=None, screen_area=None):
    r"""Number of particles generated in one frame (Reeves 1983).

    .. math::

        N = \bar N + \text{Rand}()\cdot\mathrm{Var}N
        \quad\text{or, per screen area,}\quad
        N = (\bar N_{sa} + \text{Rand}()\cdot\mathrm{Var}N_{sa})\cdot\text{ScreenArea},

    with :math:`\text{Rand}() \sim U[-1, 1]`. The real number is turned into an
    integer by *stochastic rounding* (:math:`\lfloor N + U\rfloor`, :math:`U \sim U[0, 1)`)
    so that the expected count equals :math:`\bar N` exactly, even for
    :math:`\bar N < 1` particle a frame; negative draws give 0. The count's
    statistical variance is :math:`\mathrm{Var}N^2/3` plus the rounding's
    :math:`E[f(1-f)]` (:math:`f` the fractional part; 1/6 when :math:`2\mathrm{Var}N`
    is an integer).

    Parameters
    ----------
    mean : float
        :math:`\bar N \ge 0` (per frame, or per unit screen area).
    variance : float
        :math:`\mathrm{Var}N \ge 0`, the half-width of the uniform spread.
    rng : None, int or numpy.random.Generator
    screen_area : float, optional
        Screen area covered by the system (e.g. pixels or fraction of the
        screen); when given, ``mean`` and ``variance`` are per unit area.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        If ``mean`` or ``variance`` is negative or not finite, or ``screen_area`` < 0.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> counts = [particle_count(10.0, 4.0, rng=seed) for seed in range(2000)]
    >>> bool(abs(np.mean(counts) - 10.0) < 0.2)
    True
    """
    mean = check_scalar(mean, "mean", low=0.0)
    variance = check_scalar(variance, "variance", low=0.0)
    rng = check_rng(rng)
    value = mean + rng.uniform(-1.0, 1.0) * variance
    if screen_area is not None:
        value *= check_scalar(screen_area, "screen_area", low=0.0)
    return int(max(0.0, np.floor(value + rng.uniform())))


def _orthonormal_basis(normal):
    """Two unit vectors spanning the plane perpendicular to unit ``normal``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(normal, u)


def sample_disc(n, center, normal, radius, rng=None):
    r"""Points uniformly distributed on a disc.

    With :math:`r = R\sqrt{\xi_1}` and :math:`\phi = 2\pi\xi_2` (the square
    root makes the density uniform in area).

    Parameters
    ----------
    n : int
        Number of points.
    center : array_like, shape (3,)
        m.
    normal : array_like, shape (3,)
        Disc normal (any length > 0).
    radius : float
        :math:`R \ge 0` (m).
    rng : None, int or numpy.random.Generator

    Returns
    -------
    numpy.ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        Negative ``n`` or ``radius``, zero ``normal``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> p = sample_disc(500, [0, 0, 1], [0, 0, 1], 2.0, rng=0)
    >>> bool(np.allclose(p[:, 2], 1.0) and np.all(np.hypot(p[:, 0], p[:, 1]) <= 2.0))
    True
    """
    n = check_scalar(n, "n", low=0, integer=True)
    center = check_array(center, "center", (3,))
    normal = _check_direction(normal, "normal")
    radius = check_scalar(radius, "radius", low=0.0)
    rng = check_rng(rng)
    u, w = _orthonormal_basis(normal)
    r = radius * np.sqrt(rng.uniform(size=n))
    phi = rng.uniform(0.0, 2 * np.pi, size=n)
    return center + (r * np.cos(phi))[:, None] * u + (r * np.sin(phi))[:, None] * w


def sample_sphere(n, center, radius, rng=None):
    r"""Points uniformly distributed on a sphere's surface, with outward normals.

    Normalised Gaussian vectors :math:`g/\|g\|` are uniform on the unit sphere.

    Parameters
    ----------
    n : int
    center : array_like, shape (3,)
    radius : float
        :math:`R \ge 0` (m).
    rng : None, int or numpy.random.Generator

    Returns
    -------
    points, normals : numpy.ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        Negative ``n`` or ``radius``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> p, nrm = sample_sphere(100, [1, 0, 0], 0.5, rng=0)
    >>> bool(np.allclose(np.linalg.norm(p - [1, 0, 0], axis=1), 0.5))
    True
    """
    n = check_scalar(n, "n", low=0, integer=True)
    center = check_array(center, "center", (3,))
    radius = check_scalar(radius, "radius", low=0.0)
    rng = check_rng(rng)
    g = rng.normal(size=(n, 3))
    normals = g / np.maximum(np.linalg.norm(g, axis=1, keepdims=True), _EPS)
    return center + radius * normals, normals


def _triangle_areas(vertices, faces):
    cross = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]],
                     vertices[faces[:, 2]] - vertices[faces[:, 0]])
    return 0.5 * np.linalg.norm(cross, axis=1), cross


def sample_mesh_surface(n, vertices, faces, rng=None):
    r"""Points uniformly distributed (area-weighted) on a triangle mesh, with face normals.

    A face is chosen with probability :math:`A_f / \sum A`, then a point
    inside it with barycentric coordinates
    :math:`(1-\sqrt{\xi_1},\ \sqrt{\xi_1}(1-\xi_2),\ \sqrt{\xi_1}\xi_2)`.

    Parameters
    ----------
    n : int
    vertices : array_like, shape (v, 3)
        libigl's ``V`` (m).
    faces : array_like of int, shape (f, 3)
        libigl's ``F``, counter-clockwise seen from outside.
    rng : None, int or numpy.random.Generator

    Returns
    -------
    points, normals : numpy.ndarray, shape (n, 3)
        ``normals`` are the unit normals of the chosen faces.

    Raises
    ------
    ValueError
        Wrong shapes, ``faces`` indexing past ``vertices``, or a degenerate
        (zero-area) face.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    >>> F = np.array([[0, 1, 2], [0, 2, 3]])
    >>> p, nrm = sample_mesh_surface(1000, V, F, rng=0)
    >>> bool(np.all((p >= 0) & (p <= 1))), nrm[0].tolist()
    (True, [0.0, 0.0, 1.0])
    """
    n = check_scalar(n, "n", low=0, integer=True)
    vertices = check_array(vertices, "vertices", (None, 3))
    faces = check_indices(faces, "faces", vertices.shape[0], (None, 3))
    if faces.shape[0] == 0:
        raise ValueError("Expected `faces` to hold at least one triangle, got 0")
    areas, cross = _triangle_areas(vertices, faces)
    scale = max(np.max(np.abs(vertices)), 1.0)
    degenerate = np.flatnonzero(areas <= 1e-14 * scale * scale)
    if degenerate.size:
        raise ValueError(
            f"Expected `faces` to have non-zero area, got {degenerate.size} degenerate "
            f"triangle(s), first at index {degenerate[0]}"
        )
    rng = check_rng(rng)
    chosen = rng.choice(faces.shape[0], size=n, p=areas / areas.sum())
    s = np.sqrt(rng.uniform(size=n))
    t = rng.uniform(size=n)
    a, b, c = (vertices[faces[chosen, k]] for k in range(3))
    points = (1 - s)[:, None] * a + (s * (1 - t))[:, None] * b + (s * t)[:, None] * c
    normals = cross[chosen] / (2.0 * areas[chosen])[:, None]
    return points, normals


def sample_cone(n, axis, half_angle, rng=None):
    r"""Unit vectors uniformly distributed in a cone (a spherical cap) around ``axis``.

    :math:`\cos\theta \sim U[\cos\alpha, 1]`, :math:`\phi \sim U[0, 2\pi)`;
    ``half_angle`` :math:`\alpha = \pi` gives the whole sphere (a firework burst).

    Parameters
    ----------
    n : int
    axis : array_like, shape (3,) or (n, 3)
        Cone axis (one, or one per vector).
    half_angle : float
        :math:`0 \le \alpha \le \pi` (rad).
    rng : None, int or numpy.random.Generator

    Returns
    -------
    numpy.ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        ``half_angle`` outside [0, pi], zero ``axis``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> d = sample_cone(200, [0, 0, 1], 0.1, rng=0)
    >>> bool(np.all(d[:, 2] >= np.cos(0.1) - 1e-12))
    True
    """
    n = check_scalar(n, "n", low=0, integer=True)
    half_angle = check_scalar(half_angle, "half_angle", low=0.0, high=np.pi)
    axis = check_array(axis, "axis", (..., 3))
    axis = np.broadcast_to(axis, (n, 3))
    norms = np.linalg.norm(axis, axis=1, keepdims=True)
    if n and np.min(norms) < _EPS:
        raise ValueError("Expected `axis` to be non-zero")
    axis = axis / np.where(norms < _EPS, 1.0, norms)
    rng = check_rng(rng)
    cos_t = rng.uniform(np.cos(half_angle), 1.0, size=n)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
    phi = rng.uniform(0.0, 2 * np.pi, size=n)
    # per-row orthonormal basis (vectorised version of _orthonormal_basis)
    helper = np.where(np.abs(axis[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(axis, u)
    return (cos_t[:, None] * axis + (sin_t * np.cos(phi))[:, None] * u
            + (sin_t * np.sin(phi))[:, None] * w)


_SHAPES = ("point", "disc", "sphere", "mesh")


@dataclass(frozen=True)
class Emitter:
    r"""Where and how particles are born (Reeves's generation shape and initial attributes).

    Every stochastic attribute is ``mean + Rand() * variance`` with
    ``Rand()`` uniform on [-1, 1] (see :func:`reeves_random`).

    Attributes
    ----------
    shape : {"point", "disc", "sphere", "mesh"}
        Generation shape. Births are on the disc, on the sphere's surface, or
        area-weighted on the mesh's surface.
    center : array_like, shape (3,)
        Point / disc / sphere centre (m).
    radius : float
        Disc or sphere radius (m).
    normal : array_like, shape (3,)
        Disc normal.
    vertices, faces : array_like, optional
        The mesh (``shape="mesh"``).
    mean_count, count_variance : float
        Particles per frame (or per unit screen area with ``per_area=True``),
        :func:`particle_count`.
    per_area : bool
        Use Reeves's per-screen-area count (needs ``ParticleParams.screen_area``).
    direction : array_like, shape (3,), optional
        Ejection axis. ``None`` ejects along the shape's outward normal
        (sphere, disc, mesh) or uniformly in all directions (point).
    spread : float
        Ejection cone half angle around the axis (rad), see :func:`sample_cone`.
    speed_mean, speed_variance : float
        Initial speed (m/s).
    size_mean, size_variance : float
        Initial size (m).
    colour_mean : array_like, shape (3,)
        Initial RGB.
    colour_variance : float
        Per-channel spread (clipped to [0, 1]).
    transparency_mean, transparency_variance : float
        Initial transparency (clipped to [0, 1]).
    lifetime_mean, lifetime_variance : float
        Lifetime (s), at least a tiny positive value.
    mass : float
        Mass of every particle (kg).

    Raises
    ------
    ValueError
        At construction: an unknown shape, negative variances (the emitter
        rate's included), negative radius, non-positive mass, a bad mesh.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    """

    shape: str = "point"
    center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    radius: float = 0.0
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    mean_count: float = 100.0
    count_variance: float = 0.0
    per_area: bool = False
    direction: np.ndarray | None = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    spread: float = 0.0
    speed_mean: float = 1.0
    speed_variance: float = 0.0
    size_mean: float = 0.02
    size_variance: float = 0.0
    colour_mean: np.ndarray = field(default_factory=lambda: np.ones(3))
    colour_variance: float = 0.0
    transparency_mean: float = 0.0
    transparency_variance: float = 0.0
    lifetime_mean: float = 1.0
    lifetime_variance: float = 0.0
    mass: float = 1.0

    def __post_init__(self):
        if self.shape not in _SHAPES:
            raise ValueError(f"Expected `shape` to be one of {_SHAPES}, got {self.shape!r}")
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("center", check_array(self.center, "center", (3,)))
        put("normal", _check_direction(self.normal, "normal"))
        put("radius", check_scalar(self.radius, "radius", low=0.0))
        if self.direction is not None:
            put("direction", _check_direction(self.direction, "direction"))
        put("spread", check_scalar(self.spread, "spread", low=0.0, high=np.pi))
        put("colour_mean", check_array(self.colour_mean, "colour_mean", (3,)))
        for name in ("mean_count", "speed_mean", "size_mean", "lifetime_mean"):
            put(name, check_scalar(getattr(self, name), name, low=0.0))
        put("transparency_mean", check_scalar(self.transparency_mean, "transparency_mean",
                                              low=0.0, high=1.0))
        for name in ("count_variance", "speed_variance", "size_variance", "colour_variance",
                     "transparency_variance", "lifetime_variance"):
            put(name, check_scalar(getattr(self, name), name, low=0.0))
        put("mass", check_scalar(self.mass, "mass", low=0.0, low_inclusive=False))
        if self.shape == "mesh":
            if self.vertices is None or self.faces is None:
                raise ValueError("Expected `vertices` and `faces` for shape='mesh', got None")
            vertices = check_array(self.vertices, "vertices", (None, 3))
            faces = check_indices(self.faces, "faces", vertices.shape[0], (None, 3))
            sample_mesh_surface(0, vertices, faces)  # validates degenerate faces now
            put("vertices", vertices)
            put("faces", faces)


def emit(emitter, n, rng=None, time=0.0):
    r"""``n`` new particles with their initial attributes.

    Position on the emitter's shape; velocity
    :math:`\text{speed}\cdot d` with :math:`d` in the ejection cone; size,
    colour, transparency and lifetime from :func:`reeves_random`; age 0.

    Parameters
    ----------
    emitter : Emitter
    n : int
    rng : None, int or numpy.random.Generator
    time : float, optional
        Birth time stored in the returned state.

    Returns
    -------
    ParticleState
        ``n`` particles.

    Raises
    ------
    TypeError
        If ``emitter`` is not an :class:`Emitter`.
    ValueError
        Negative ``n``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> s = emit(Emitter(speed_mean=2.0), 5, rng=0)
    >>> s.n, bool(np.allclose(np.linalg.norm(s.velocity, axis=1), 2.0))
    (5, True)
    """
    if not isinstance(emitter, Emitter):
        raise TypeError(f"Expected `emitter` to be an Emitter, got {type(emitter).__name__}")
    n = check_scalar(n, "n", low=0, integer=True)
    rng = check_rng(rng)
    e = emitter
    if e.shape == "point":
        position = np.broadcast_to(e.center, (n, 3)).copy()
        outward = None
    elif e.shape == "disc":
        position = sample_disc(n, e.center, e.normal, e.radius, rng)
        outward = e.normal
    elif e.shape == "sphere":
        position, outward = sample_sphere(n, e.center, e.radius, rng)
    else:
        position, outward = sample_mesh_surface(n, e.vertices, e.faces, rng)
    if e.direction is not None:
        direction = sample_cone(n, e.direction, e.spread, rng)
    elif outward is None:
        direction = sample_cone(n, [0.0, 0.0, 1.0], np.pi, rng)
    else:
        direction = sample_cone(n, outward, e.spread, rng)
    speed = np.maximum(reeves_random(e.speed_mean, e.speed_variance, n, rng), 0.0)
    size = np.maximum(reeves_random(e.size_mean, e.size_variance, n, rng), 0.0)
    colour = np.clip(reeves_random(e.colour_mean, e.colour_variance, (n, 3), rng), 0.0, 1.0)
    transparency = np.clip(reeves_random(e.transparency_mean, e.transparency_variance, n, rng),
                           0.0, 1.0)
    lifetime = np.maximum(reeves_random(e.lifetime_mean, e.lifetime_variance, n, rng), 1e-9)
    return ParticleState(
        position=position,
        velocity=speed[:, None] * direction,
        size=size,
        colour=colour,
        transparency=transparency,
        age=np.zeros(n),
        lifetime=lifetime,
        mass=np.full(n, e.mass),
        time=float(time),
    )
