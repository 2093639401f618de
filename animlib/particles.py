r"""Particle systems after Reeves (1983), vectorised for 10⁵ particles.

A particle system (粒子系统) models fuzzy natural phenomena — fire, smoke,
fountains, fireworks — as many simple particles, each born, ageing and dying,
every parameter controlled by a random process. Reeves's assumptions (the
review sheet's list): particles do not collide with each other, do not cast
shadows on each other (only on the environment), do not reflect light, and have
a finite lifetime.

Each frame (:func:`step`), following the sheet's five steps:

1. new particles are generated (:func:`particle_count`, :func:`emit`),
2. each new particle gets its attributes (position on the emitter's shape,
   velocity, size, colour, transparency, lifetime, mass),
3. particles older than their lifetime are deleted (:func:`remove_dead`),
4. the living ones move under forces (gravity, drag, wind, turbulence) and
   collide with planes and spheres, and their attributes change with age,
5. they are drawn (:mod:`animlib.viz.particles`, kept apart from the maths).

Stochastic attributes follow Reeves's convention ``mean + Rand() * variance``
with ``Rand()`` uniform on :math:`[-1, 1]`: his *variance* is the half-width of
a uniform distribution (its statistical variance is :math:`\mathrm{var}^2/3`).

Conventions: SI units (m, s, kg), z up (``GRAVITY = (0, 0, -9.81)``), positions
``(n, 3)``, colours RGB in [0, 1]; randomness through ``rng=None`` (a seed or a
``numpy.random.Generator``).

See Also
--------
course/05_particles.ipynb : fountain, fireworks, smoke and fire, emitter widgets.
animlib.metaballs : rendering particles as metaballs that fuse.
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
    check_time_step,
)
from animlib.integrators import symplectic_euler_step
from animlib.simulation import GRAVITY
from animlib.simulation import simulate as _simulate

__all__ = [
    "GRAVITY",
    "ParticleState",
    "Emitter",
    "Plane",
    "Sphere",
    "TurbulenceField",
    "ParticleParams",
    "reeves_random",
    "particle_count",
    "sample_disc",
    "sample_sphere",
    "sample_mesh_surface",
    "sample_cone",
    "emit",
    "concatenate_states",
    "select",
    "remove_dead",
    "make_turbulence",
    "turbulence",
    "particle_acceleration",
    "detect_plane_collision",
    "collision_response",
    "collide_plane",
    "bounce_off_plane",
    "collide_sphere",
    "step",
    "simulate",
]


_EPS = 1e-12


# =========================================================================== state
@dataclass(frozen=True)
class ParticleState:
    """The living particles: one row per particle, attributes as arrays.

    Attributes
    ----------
    position : numpy.ndarray, shape (n, 3)
        m.
    velocity : numpy.ndarray, shape (n, 3)
        m/s.
    size : numpy.ndarray, shape (n,)
        Radius used for drawing (m).
    colour : numpy.ndarray, shape (n, 3)
        RGB in [0, 1].
    transparency : numpy.ndarray, shape (n,)
        0 opaque … 1 invisible (drawn with alpha ``1 - transparency``).
    age : numpy.ndarray, shape (n,)
        Time since birth (s).
    lifetime : numpy.ndarray, shape (n,)
        Age at which the particle dies (s).
    mass : numpy.ndarray, shape (n,)
        kg, positive.
    time : float
        Simulation time (s).

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    """

    position: np.ndarray
    velocity: np.ndarray
    size: np.ndarray
    colour: np.ndarray
    transparency: np.ndarray
    age: np.ndarray
    lifetime: np.ndarray
    mass: np.ndarray
    time: float = 0.0

    @property
    def n(self):
        """Number of particles."""
        return self.position.shape[0]

    @classmethod
    def empty(cls, time=0.0):
        """A system with no particles.

        Examples
        --------
        >>> ParticleState.empty().n
        0
        """
        z3, z1 = np.zeros((0, 3)), np.zeros(0)
        return cls(z3, z3.copy(), z1, z3.copy(), z1.copy(), z1.copy(), z1.copy(), z1.copy(),
                   float(time))

    def validate(self, name="state"):
        """Check shapes and values; return ``self``.

        Parameters
        ----------
        name : str, optional
            The argument's name in error messages (``state.position``, ...).

        Raises
        ------
        ValueError
            Wrong shapes, non-finite values or non-positive masses.
        """
        n = check_array(self.position, f"{name}.position", (None, 3)).shape[0]
        check_array(self.velocity, f"{name}.velocity", (n, 3))
        check_array(self.colour, f"{name}.colour", (n, 3))
        for field_name in ("size", "transparency", "age", "lifetime"):
            check_array(getattr(self, field_name), f"{name}.{field_name}", (n,))
        mass = check_array(self.mass, f"{name}.mass", (n,))
        if n and np.min(mass) <= 0:
            raise ValueError(f"Expected `{name}.mass` > 0, got minimum {np.min(mass)}")
        check_scalar(self.time, f"{name}.time")
        return self


_ARRAY_FIELDS = ("position", "velocity", "size", "colour", "transparency", "age", "lifetime",
                 "mass")


def _check_state(state, name="state"):
    """Check that ``state`` is a valid :class:`ParticleState` (errors name ``name.field``)."""
    if not isinstance(state, ParticleState):
        raise TypeError(f"Expected `{name}` to be a ParticleState, got {type(state).__name__}")
    return state.validate(name)


def concatenate_states(first, second):
    """Join two particle sets (the time of ``first`` is kept).

    Parameters
    ----------
    first, second : ParticleState

    Returns
    -------
    ParticleState
        ``first.n + second.n`` particles, ``first``'s rows first.

    Raises
    ------
    ValueError
        If a field of ``first`` or ``second`` has the wrong shape or is not finite
        (the message names it, e.g. `first.position`).

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> a = emit(Emitter(), 3, rng=0)
    >>> concatenate_states(a, emit(Emitter(), 2, rng=1)).n
    5
    """
    _check_state(first, "first")
    _check_state(second, "second")
    return ParticleState(
        *(np.concatenate([getattr(first, f), getattr(second, f)]) for f in _ARRAY_FIELDS),
        time=first.time,
    )


def select(state, mask):
    """The particles where ``mask`` is true (compaction; arrays are copied).

    Parameters
    ----------
    state : ParticleState
    mask : array_like of bool, shape (n,)

    Returns
    -------
    ParticleState

    Raises
    ------
    ValueError
        If ``mask`` is not a boolean array of shape (n,).

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> s = emit(Emitter(), 4, rng=0)
    >>> select(s, [True, False, True, False]).n
    2
    """
    _check_state(state)
    mask = np.asarray(mask)
    if mask.dtype != bool or mask.shape != (state.n,):
        raise ValueError(
            f"Expected `mask` to be a boolean array of shape ({state.n},), "
            f"got {mask.dtype} {mask.shape}"
        )
    index = np.flatnonzero(mask)
    return ParticleState(*(np.take(getattr(state, f), index, axis=0) for f in _ARRAY_FIELDS),
                         time=state.time)


def remove_dead(state):
    r"""Delete the particles whose age reached their lifetime (:math:`\text{age} \ge \text{lifetime}`).

    Parameters
    ----------
    state : ParticleState

    Returns
    -------
    ParticleState
        The particles with ``age < lifetime`` (a new state).

    Raises
    ------
    ValueError
        If a field of ``state`` has the wrong shape or is not finite.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> import dataclasses
    >>> s = emit(Emitter(lifetime_mean=1.0), 3, rng=0)
    >>> s = dataclasses.replace(s, age=np.array([0.5, 1.0, 2.0]))
    >>> remove_dead(s).n
    1
    """
    _check_state(state)
    alive = state.age < state.lifetime
    if np.all(alive):
        return state
    return select(state, alive)


# =========================================================================== random numbers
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


# =========================================================================== emitter shapes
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


# =========================================================================== emitter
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


# =========================================================================== forces
@dataclass(frozen=True)
class TurbulenceField:
    r"""A smooth, seeded, divergence-free random acceleration field (turbulence).

    .. math::

        \mathbf a(\mathbf x, t) = A\sqrt{2/K}\sum_{k=1}^{K} \mathbf d_k
            \sin(\mathbf k_k\cdot\mathbf x + \omega_k t + \varphi_k),
        \qquad \mathbf d_k \perp \mathbf k_k,\ \|\mathbf d_k\| = 1,

    a sum of :math:`K` random Fourier modes (random-flow generation); each mode
    is divergence-free because :math:`\mathbf d_k \perp \mathbf k_k`, so the
    field swirls without sources or sinks, like smoke. Built by
    :func:`make_turbulence`, evaluated by :func:`turbulence`.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    """

    wavevectors: np.ndarray  # (K, 3), 1/m
    directions: np.ndarray  # (K, 3), unit, perpendicular to the wavevectors
    phases: np.ndarray  # (K,)
    frequencies: np.ndarray  # (K,), rad/s
    amplitude: float  # m/s^2 (RMS of each component ≈ amplitude / sqrt(3))

    def __post_init__(self):
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("wavevectors", check_array(self.wavevectors, "wavevectors", (None, 3)))
        k = self.wavevectors.shape[0]
        put("directions", check_array(self.directions, "directions", (k, 3)))
        put("phases", check_array(self.phases, "phases", (k,)))
        put("frequencies", check_array(self.frequencies, "frequencies", (k,)))
        put("amplitude", check_scalar(self.amplitude, "amplitude", low=0.0))


def make_turbulence(amplitude, length_scale, n_modes=8, frequency=1.0, rng=None):
    r"""Build a :class:`TurbulenceField`.

    Parameters
    ----------
    amplitude : float
        :math:`A \ge 0` (m/s²); the field's RMS magnitude.
    length_scale : float
        Typical eddy size :math:`\ell > 0` (m): :math:`\|\mathbf k_k\| \approx 2\pi/\ell`.
    n_modes : int, optional
        :math:`K \ge 1`.
    frequency : float, optional
        Typical temporal angular frequency (rad/s); 0 gives a frozen field.
    rng : None, int or numpy.random.Generator

    Returns
    -------
    TurbulenceField

    Raises
    ------
    ValueError
        Negative amplitude or frequency, non-positive length scale or ``n_modes``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> f = make_turbulence(1.0, 0.5, rng=0)
    >>> bool(np.allclose(np.einsum('ij,ij->i', f.wavevectors, f.directions), 0.0))
    True
    """
    amplitude = check_scalar(amplitude, "amplitude", low=0.0)
    length_scale = check_scalar(length_scale, "length_scale", low=0.0, low_inclusive=False)
    n_modes = check_scalar(n_modes, "n_modes", low=1, integer=True)
    frequency = check_scalar(frequency, "frequency", low=0.0)
    rng = check_rng(rng)
    k_dir = sample_cone(n_modes, [0.0, 0.0, 1.0], np.pi, rng)
    k_mag = (2 * np.pi / length_scale) * rng.uniform(0.5, 1.5, size=n_modes)
    wavevectors = k_dir * k_mag[:, None]
    helper = rng.normal(size=(n_modes, 3))
    directions = np.cross(k_dir, helper)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return TurbulenceField(
        wavevectors=wavevectors,
        directions=directions,
        phases=rng.uniform(0.0, 2 * np.pi, size=n_modes),
        frequencies=frequency * rng.uniform(0.5, 1.5, size=n_modes),
        amplitude=amplitude,
    )


def turbulence(field_, positions, time=0.0):
    r"""Evaluate a :class:`TurbulenceField` at ``positions`` (m/s²).

    Parameters
    ----------
    field_ : TurbulenceField
    positions : array_like, shape (n, 3)
    time : float, optional

    Returns
    -------
    numpy.ndarray, shape (n, 3)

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
    >>> f = make_turbulence(2.0, 1.0, n_modes=64, rng=0)
    >>> a = turbulence(f, np.random.default_rng(1).uniform(-5, 5, (4000, 3)))
    >>> bool(abs(np.sqrt(np.mean(np.sum(a**2, axis=1))) - 2.0) < 0.2)
    True
    """
    positions = check_array(positions, "positions", (None, 3))
    k = field_.wavevectors.shape[0]
    arg = positions @ field_.wavevectors.T + (field_.frequencies * time + field_.phases)
    return (field_.amplitude * np.sqrt(2.0 / k)) * (np.sin(arg) @ field_.directions)


# =========================================================================== colliders
@dataclass(frozen=True)
class Plane:
    """An infinite plane through ``point`` with unit ``normal`` (the free side).

    A particle collides when :math:`N\\cdot(P - P_0) < 0`.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    """

    point: np.ndarray = field(default_factory=lambda: np.zeros(3))
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def __post_init__(self):
        object.__setattr__(self, "point", check_array(self.point, "point", (3,)))
        object.__setattr__(self, "normal", _check_direction(self.normal, "normal"))


@dataclass(frozen=True)
class Sphere:
    """A solid sphere obstacle; particles stay outside it.

    See Also
    --------
    collide_sphere : the collision test and response.
    course/05_particles.ipynb : the chapter notebook.
    """

    center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    radius: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "center", check_array(self.center, "center", (3,)))
        object.__setattr__(self, "radius", check_scalar(self.radius, "radius", low=0.0,
                                                        low_inclusive=False))


def _response(v, normals, restitution, friction):
    """Velocity response on validated rows (unit normals per row)."""
    vn_scalar = np.einsum("ij,ij->i", v, normals)
    approaching = vn_scalar < 0.0
    vn = vn_scalar[:, None] * normals
    vt = v - vn
    vt_norm = np.sqrt(np.einsum("ij,ij->i", vt, vt))
    # Coulomb friction: the tangential impulse is at most mu times the normal one
    normal_change = (1.0 + restitution) * np.abs(vn_scalar)
    keep = np.clip(1.0 - friction * normal_change / np.maximum(vt_norm, _EPS), 0.0, 1.0)
    return np.where(approaching[:, None], -restitution * vn + keep[:, None] * vt, v)


def collision_response(velocities, normals, restitution=1.0, friction=0.0):
    r"""New velocities after a collision: restitution on the normal part, friction on the tangential.

    With :math:`v_N = (v\cdot N)N` and :math:`v_T = v - v_N`, for a particle
    that approaches the surface (:math:`v\cdot N < 0`)

    .. math::

        v' = -e\,v_N + \max\!\Big(0,\ 1 - \mu\frac{(1+e)\,|v\cdot N|}{\|v_T\|}\Big)\,v_T,

    so the normal kinetic energy is multiplied by :math:`e^2` and the tangential
    speed drops by the Coulomb bound :math:`\mu(1+e)|v\cdot N|` (to 0 at most).
    A particle already moving away (:math:`v\cdot N \ge 0`) keeps its velocity.

    Parameters
    ----------
    velocities : array_like, shape (n, 3)
        m/s.
    normals : array_like, shape (3,) or (n, 3)
        Surface normals :math:`N` (normalised here), one or one per particle.
    restitution : float, optional
        :math:`0 \le e \le 1`.
    friction : float, optional
        :math:`\mu \ge 0`.

    Returns
    -------
    numpy.ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        Wrong shapes, zero normals, ``restitution`` outside [0, 1], negative ``friction``.

    See Also
    --------
    collide_plane, course/05_particles.ipynb

    Examples
    --------
    >>> collision_response([[2.0, 0.0, -1.0]], [0, 0, 1], restitution=0.5, friction=0.5).tolist()
    [[1.25, 0.0, 0.5]]
    """
    velocities = check_array(velocities, "velocities", (None, 3))
    normals = check_array(normals, "normals", (..., 3))
    if normals.ndim == 1:
        normals = np.broadcast_to(normals, velocities.shape)
    elif normals.shape != velocities.shape:
        raise ValueError(f"Expected `normals` to have shape (3,) or {velocities.shape}, "
                         f"got {normals.shape}")
    norms = np.linalg.norm(normals, axis=1, keepdims=True)
    if normals.size and np.min(norms) < _EPS:
        raise ValueError("Expected `normals` to be non-zero vectors")
    restitution = check_scalar(restitution, "restitution", low=0.0, high=1.0)
    friction = check_scalar(friction, "friction", low=0.0)
    return _response(velocities, normals / norms, restitution, friction)


def detect_plane_collision(positions, point, normal):
    r"""Which particles have collided with a plane: :math:`N\cdot(P - P_0) < 0` (the sheet's test).

    Parameters
    ----------
    positions : array_like, shape (n, 3)
        :math:`P` (m).
    point : array_like, shape (3,)
        :math:`P_0` on the plane.
    normal : array_like, shape (3,)
        :math:`N`, pointing to the free side (any non-zero length).

    Returns
    -------
    numpy.ndarray of bool, shape (n,)

    Raises
    ------
    ValueError
        Wrong shapes, non-finite values, zero ``normal``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> detect_plane_collision([[0, 0, -0.1], [0, 0, 0.0], [5, 1, 0.2]], [0, 0, 0], [0, 0, 2]).tolist()
    [True, False, False]
    """
    positions = check_array(positions, "positions", (None, 3))
    point = check_array(point, "point", (3,))
    normal = _check_direction(normal, "normal")
    return _signed_distance(positions, point, normal) < 0.0


def _signed_distance(positions, point, normal):
    """:math:`d = N\\cdot(P - P_0)` with a unit ``normal``: the one formula detection and response share."""
    return (positions - point) @ normal


def _respond(positions, velocities, contact, normals, hit, restitution, friction, inplace):
    """Shared collision response on the rows ``hit`` (integer indices; unit normals per row)."""
    if not inplace:
        positions = positions.copy()
        velocities = velocities.copy()
    positions[hit] = contact
    velocities[hit] = _response(velocities[hit], normals, restitution, friction)
    return positions, velocities


def _check_response(positions, velocities, previous_positions, restitution, friction):
    positions = check_array(positions, "positions", (None, 3))
    velocities = check_array(velocities, "velocities", positions.shape)
    if previous_positions is not None:
        previous_positions = check_array(previous_positions, "previous_positions",
                                         positions.shape)
    restitution = check_scalar(restitution, "restitution", low=0.0, high=1.0)
    friction = check_scalar(friction, "friction", low=0.0)
    return positions, velocities, previous_positions, restitution, friction


def collide_plane(positions, velocities, point, normal, restitution=1.0, friction=0.0,
                  previous_positions=None):
    r"""Detect and answer particle–plane collisions (the sheet's test and response).

    Detection (:func:`detect_plane_collision`): a particle has collided when

    .. math::

        N\cdot(P - P_0) < 0.

    Response (only the position and the velocity change):

    1. move back to the contact point — on the segment from
       ``previous_positions`` at the fraction :math:`d_0/(d_0 - d_1)`
       (:math:`d = N\cdot(P - P_0)`), or, without a previous position or when
       it was already behind the plane, the closest point :math:`P - dN`;
    2. split :math:`v = v_N + v_T` with :math:`v_N = (v\cdot N)N`; if the
       particle approaches (:math:`v\cdot N < 0`) reflect the normal part with
       restitution :math:`e`: :math:`v_N' = -e\,v_N`, so the normal kinetic
       energy is multiplied by :math:`e^2`;
    3. Coulomb friction on the tangential part: the tangential impulse is at
       most :math:`\mu` times the normal one,
       :math:`v_T' = \max\big(0, 1 - \mu(1+e)|v\cdot N|/\|v_T\|\big)\,v_T`
       (steps 2 and 3 are :func:`collision_response`).

    Parameters
    ----------
    positions, velocities : array_like, shape (n, 3)
        Particles after the move (m, m/s).
    point : array_like, shape (3,)
        :math:`P_0` on the plane.
    normal : array_like, shape (3,)
        :math:`N`, pointing to the free side (normalised here).
    restitution : float, optional
        :math:`0 \le e \le 1`.
    friction : float, optional
        Coulomb coefficient :math:`\mu \ge 0`.
    previous_positions : array_like, shape (n, 3), optional
        Positions before the move, for the true contact point.

    Returns
    -------
    positions, velocities : numpy.ndarray, shape (n, 3)
        New arrays (the inputs are not modified).
    hit : numpy.ndarray of bool, shape (n,)
        Which particles collided.

    Raises
    ------
    ValueError
        Wrong shapes, non-finite values, ``restitution`` outside [0, 1],
        negative ``friction``, zero ``normal``.

    See Also
    --------
    course/05_particles.ipynb

    Examples
    --------
    >>> p, v, hit = collide_plane([[0.0, 0.0, -0.1]], [[1.0, 0.0, -2.0]], [0, 0, 0], [0, 0, 1],
    ...                           restitution=0.5)
    >>> p.tolist(), v.tolist(), hit.tolist()
    ([[0.0, 0.0, 0.0]], [[1.0, 0.0, 1.0]], [True])
    """
    positions, velocities, previous_positions, restitution, friction = _check_response(
        positions, velocities, previous_positions, restitution, friction)
    point = check_array(point, "point", (3,))
    normal = _check_direction(normal, "normal")
    return _collide_plane(positions, velocities, point, normal, restitution, friction,
                          previous_positions, inplace=False)


def bounce_off_plane(positions, velocities, point, normal, restitution=1.0, friction=0.0,
                     previous_positions=None):
    r""":func:`collide_plane` without the hit mask: the particles' new positions and velocities.

    Detection :math:`N\cdot(P - P_0) < 0`, move back to the contact point,
    :func:`collision_response` (see :func:`collide_plane` for the details).

    Parameters
    ----------
    positions, velocities : array_like, shape (n, 3)
    point, normal : array_like, shape (3,)
    restitution, friction : float, optional
    previous_positions : array_like, shape (n, 3), optional

    Returns
    -------
    positions, velocities : numpy.ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        See :func:`collide_plane`.

    See Also
    --------
    collide_plane, course/05_particles.ipynb

    Examples
    --------
    >>> p, v = bounce_off_plane([[0.0, 0.0, -0.5]], [[0.0, 0.0, -1.0]], [0, 0, 0], [0, 0, 1], 0.5)
    >>> p.tolist(), v.tolist()
    ([[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.5]])
    """
    positions, velocities, _ = collide_plane(positions, velocities, point, normal, restitution,
                                             friction, previous_positions)
    return positions, velocities


def _collide_plane(positions, velocities, point, normal, restitution, friction,
                   previous_positions, inplace):
    """:func:`collide_plane` on validated inputs (``normal`` unit); ``inplace`` overwrites."""
    distance = _signed_distance(positions, point, normal)
    hit_mask = distance < 0.0
    hit = np.flatnonzero(hit_mask)
    if hit.size == 0:
        if inplace:
            return positions, velocities, hit_mask
        return positions.copy(), velocities.copy(), hit_mask
    d1 = distance[hit]
    contact = positions[hit] - d1[:, None] * normal
    if previous_positions is not None:
        prev = previous_positions[hit]
        d0 = (prev - point) @ normal
        crossing = d0 >= 0.0
        fraction = np.where(crossing, d0 / np.where(crossing, d0 - d1, 1.0), 0.0)
        along = prev + fraction[:, None] * (positions[hit] - prev)
        contact = np.where(crossing[:, None], along, contact)
    # never leave a particle behind the plane because of rounding: the test below is the
    # detection test itself, and each pass pushes the stragglers out by their residual
    # plus a few ulps (rarely more than one pass)
    for _ in range(8):
        residual = _signed_distance(contact, point, normal)
        behind = residual < 0.0
        if not behind.any():
            break
        ulp = 4.0 * np.spacing(np.abs(contact).max(axis=1) + np.abs(point).max())
        contact = contact - np.where(behind, residual - ulp, 0.0)[:, None] * normal
    normals = np.broadcast_to(normal, contact.shape)
    positions, velocities = _respond(positions, velocities, contact, normals, hit, restitution,
                                     friction, inplace)
    return positions, velocities, hit_mask


def collide_sphere(positions, velocities, center, radius, restitution=1.0, friction=0.0,
                   previous_positions=None):
    r"""Detect and answer collisions with a solid sphere (particles stay outside).

    Detection: :math:`\|P - C\| < R`. Response as in :func:`collide_plane`
    with the local normal :math:`N = (P_c - C)/R` at the contact point
    :math:`P_c`: the first intersection of the segment from
    ``previous_positions`` with the sphere, or the radial projection
    :math:`C + R\,(P - C)/\|P - C\|`.

    Parameters
    ----------
    positions, velocities : array_like, shape (n, 3)
    center : array_like, shape (3,)
    radius : float
        :math:`R > 0` (m).
    restitution, friction : float, optional
        See :func:`collide_plane`.
    previous_positions : array_like, shape (n, 3), optional

    Returns
    -------
    positions, velocities : numpy.ndarray, shape (n, 3)
    hit : numpy.ndarray of bool, shape (n,)

    Raises
    ------
    ValueError
        See :func:`collide_plane`; non-positive ``radius``.

    See Also
    --------
    course/05_particles.ipynb

    Examples
    --------
    >>> p, v, hit = collide_sphere([[0.0, 0.0, 0.9]], [[0.0, 0.0, -1.0]], [0, 0, 0], 1.0)
    >>> np.round(p, 12).tolist(), np.round(v, 12).tolist()
    ([[0.0, 0.0, 1.0]], [[0.0, 0.0, 1.0]])
    """
    positions, velocities, previous_positions, restitution, friction = _check_response(
        positions, velocities, previous_positions, restitution, friction)
    center = check_array(center, "center", (3,))
    radius = check_scalar(radius, "radius", low=0.0, low_inclusive=False)
    return _collide_sphere(positions, velocities, center, radius, restitution, friction,
                           previous_positions, inplace=False)


def _collide_sphere(positions, velocities, center, radius, restitution, friction,
                    previous_positions, inplace):
    """:func:`collide_sphere` on validated inputs; ``inplace`` overwrites the arrays."""
    offset = positions - center
    dist = np.sqrt(np.einsum("ij,ij->i", offset, offset))
    hit_mask = dist < radius
    hit = np.flatnonzero(hit_mask)
    if hit.size == 0:
        if inplace:
            return positions, velocities, hit_mask
        return positions.copy(), velocities.copy(), hit_mask
    off = offset[hit]
    d = dist[hit]
    # radial projection (a particle exactly at the centre is pushed up the z axis)
    radial = np.where(d[:, None] > _EPS, off / np.maximum(d, _EPS)[:, None], [[0.0, 0.0, 1.0]])
    contact = center + radius * radial
    if previous_positions is not None:
        p0 = previous_positions[hit] - center
        seg = off - p0
        a = np.einsum("ij,ij->i", seg, seg)
        b = 2.0 * np.einsum("ij,ij->i", p0, seg)
        c = np.einsum("ij,ij->i", p0, p0) - radius * radius
        disc = b * b - 4 * a * c
        outside_before = (c >= 0.0) & (a > _EPS) & (disc >= 0.0)
        root = (-b - np.sqrt(np.maximum(disc, 0.0))) / (2 * np.where(a > _EPS, a, 1.0))
        root = np.clip(root, 0.0, 1.0)
        along = p0 + root[:, None] * seg
        contact = np.where(outside_before[:, None], center + along, contact)
    normals = contact - center
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    # never leave a particle inside because of rounding
    contact = center + normals * np.maximum(np.linalg.norm(contact - center, axis=1),
                                            radius)[:, None]
    positions, velocities = _respond(positions, velocities, contact, normals, hit, restitution,
                                     friction, inplace)
    return positions, velocities, hit_mask


# =========================================================================== simulation
@dataclass(frozen=True)
class ParticleParams:
    """Everything that drives a particle system besides its state.

    Attributes
    ----------
    emitters : tuple of Emitter
        Sources of new particles (each frame, :func:`particle_count` of each).
    gravity : array_like, shape (3,)
        m/s² (``GRAVITY`` by default).
    drag : float
        Linear drag coefficient :math:`k` (kg/s): :math:`F = -k(v - w)`.
    wind : array_like, shape (3,)
        Air velocity :math:`w` (m/s) the drag pulls towards.
    turbulence : TurbulenceField, optional
        Extra acceleration field (m/s²).
    planes : tuple of Plane
    spheres : tuple of Sphere
    restitution : float
        :math:`e \\in [0, 1]`.
    friction : float
        Coulomb :math:`\\mu \\ge 0`.
    size_rate : float
        d(size)/dt (m/s), sizes are kept >= 0.
    colour_rate : array_like, shape (3,)
        d(colour)/dt (1/s), colours clipped to [0, 1].
    transparency_rate : float
        d(transparency)/dt (1/s), clipped to [0, 1] (fading out).
    screen_area : float, optional
        For emitters with ``per_area=True``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    """

    emitters: tuple = ()
    gravity: np.ndarray = field(default_factory=lambda: GRAVITY)
    drag: float = 0.0
    wind: np.ndarray = field(default_factory=lambda: np.zeros(3))
    turbulence: TurbulenceField | None = None
    planes: tuple = ()
    spheres: tuple = ()
    restitution: float = 0.5
    friction: float = 0.0
    size_rate: float = 0.0
    colour_rate: np.ndarray = field(default_factory=lambda: np.zeros(3))
    transparency_rate: float = 0.0
    screen_area: float | None = None

    def __post_init__(self):
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        emitters = (self.emitters,) if isinstance(self.emitters, Emitter) else tuple(self.emitters)
        for e in emitters:
            if not isinstance(e, Emitter):
                raise TypeError(f"Expected `emitters` to hold Emitter objects, got {type(e).__name__}")
        put("emitters", emitters)
        put("gravity", check_array(self.gravity, "gravity", (3,), copy=True))
        put("wind", check_array(self.wind, "wind", (3,), copy=True))
        put("colour_rate", check_array(self.colour_rate, "colour_rate", (3,)))
        put("drag", check_scalar(self.drag, "drag", low=0.0))
        put("restitution", check_scalar(self.restitution, "restitution", low=0.0, high=1.0))
        put("friction", check_scalar(self.friction, "friction", low=0.0))
        put("size_rate", check_scalar(self.size_rate, "size_rate"))
        put("transparency_rate", check_scalar(self.transparency_rate, "transparency_rate"))
        planes = (self.planes,) if isinstance(self.planes, Plane) else tuple(self.planes)
        spheres = (self.spheres,) if isinstance(self.spheres, Sphere) else tuple(self.spheres)
        if not all(isinstance(p, Plane) for p in planes):
            raise TypeError("Expected `planes` to hold Plane objects")
        if not all(isinstance(s, Sphere) for s in spheres):
            raise TypeError("Expected `spheres` to hold Sphere objects")
        put("planes", planes)
        put("spheres", spheres)
        if self.turbulence is not None and not isinstance(self.turbulence, TurbulenceField):
            raise TypeError("Expected `turbulence` to be a TurbulenceField or None")
        if self.screen_area is not None:
            put("screen_area", check_scalar(self.screen_area, "screen_area", low=0.0))
        if any(e.per_area for e in emitters) and self.screen_area is None:
            raise ValueError("Expected `screen_area` for emitters with per_area=True, got None")


def particle_acceleration(positions, velocities, mass, params, time=0.0):
    r"""Acceleration of every particle: gravity, drag towards the wind, turbulence.

    .. math::

        a = g - \frac{k}{m}(v - w) + a_{turb}(x, t).

    Parameters
    ----------
    positions, velocities : numpy.ndarray, shape (n, 3)
    mass : numpy.ndarray, shape (n,)
    params : ParticleParams
    time : float, optional

    Returns
    -------
    numpy.ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        If ``positions`` and ``velocities`` differ in shape, a value is not finite or
        ``mass`` is not positive (the message names the argument).

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> a = particle_acceleration(np.zeros((1, 3)), np.zeros((1, 3)), np.ones(1), ParticleParams())
    >>> a.tolist()
    [[0.0, 0.0, -9.81]]
    """
    positions = check_array(positions, "positions", (None, 3))
    velocities = check_array(velocities, "velocities", positions.shape)
    mass = check_array(mass, "mass", positions.shape[:1])
    if mass.size and np.min(mass) <= 0:
        raise ValueError(f"Expected `mass` > 0, got minimum {np.min(mass)}")
    if not isinstance(params, ParticleParams):
        raise TypeError(f"Expected `params` to be ParticleParams, got {type(params).__name__}")
    time = check_scalar(time, "time")
    return _particle_acceleration(positions, velocities, mass, params, time)


def _particle_acceleration(positions, velocities, mass, params, time):
    """:func:`particle_acceleration` without the checks (the step's inner loop)."""
    if params.drag:
        acceleration = velocities - params.wind
        acceleration *= (-params.drag / mass)[:, None]
        acceleration += params.gravity
    else:
        acceleration = np.broadcast_to(params.gravity, positions.shape).copy()
    if params.turbulence is not None and params.turbulence.amplitude:
        acceleration += turbulence(params.turbulence, positions, time)
    return acceleration


def _compaction_plan(alive_mask):
    """Swap-remove plan: keep rows [0, n_alive) and fill their holes from living rows beyond.

    Returns ``(n_alive, holes, sources)``: the output is ``values[:n_alive]`` with
    ``out[holes] = values[sources]`` — one contiguous copy plus O(deaths) moves,
    instead of a gather of every row (the particles' order is not kept).
    """
    n_alive = int(np.count_nonzero(alive_mask))
    holes = np.flatnonzero(~alive_mask[:n_alive])
    sources = n_alive + np.flatnonzero(alive_mask[n_alive:])
    return n_alive, holes, sources


def _compact(values, plan, extra):
    """The living rows of ``values`` (by ``plan``) followed by the rows of ``extra``, one copy."""
    n_alive, holes, sources = plan
    total = n_alive + sum(e.shape[0] for e in extra)
    out = np.empty((total,) + values.shape[1:], dtype=values.dtype)
    out[:n_alive] = values[:n_alive]
    if holes.size:
        out[holes] = values[sources]
    start = n_alive
    for e in extra:
        out[start:start + e.shape[0]] = e
        start += e.shape[0]
    return out


def step(state, params, dt, rng=None):
    r"""Advance a particle system by one frame (Reeves's per-frame steps).

    1. generate :func:`particle_count` new particles per emitter and give
       them their attributes (:func:`emit`);
    2. delete the particles whose age reached their lifetime (swap-remove
       compaction: the survivors' order is not kept);
    3. move all particles one symplectic Euler step
       (:func:`animlib.integrators.symplectic_euler_step`)
       under :func:`particle_acceleration`:
       :math:`v \leftarrow v + h a`, :math:`x \leftarrow x + h v`;
    4. collide with every plane and sphere (:func:`collide_plane`,
       :func:`collide_sphere`, with the pre-move positions for the contact point);
    5. change the rendering attributes with age (size, colour, transparency
       rates) and add :math:`h` to every age and to the time.

    Parameters
    ----------
    state : ParticleState
    params : ParticleParams
    dt : float
        Frame step :math:`h > 0` (s).
    rng : None, int or numpy.random.Generator
        Randomness of the births.

    Returns
    -------
    ParticleState
        A new state; the input is not modified.

    Raises
    ------
    ValueError
        Bad ``dt``, or a state with wrong shapes, non-finite values or
        non-positive masses.

    See Also
    --------
    course/05_particles.ipynb

    Examples
    --------
    >>> params = ParticleParams(emitters=(Emitter(mean_count=50, speed_mean=3.0),),
    ...                         planes=(Plane(),))
    >>> s = ParticleState.empty()
    >>> for frame in range(10):
    ...     s = step(s, params, 1 / 30, rng=frame)
    >>> s.n, bool(np.all(s.position[:, 2] >= 0))
    (500, True)
    """
    if not isinstance(state, ParticleState):
        raise TypeError(f"Expected `state` to be a ParticleState, got {type(state).__name__}")
    if not isinstance(params, ParticleParams):
        raise TypeError(f"Expected `params` to be ParticleParams, got {type(params).__name__}")
    dt = check_time_step(dt)
    state.validate()
    rng = check_rng(rng)
    # 1. births
    births = []
    for emitter in params.emitters:
        count = particle_count(emitter.mean_count, emitter.count_variance, rng,
                               params.screen_area if emitter.per_area else None)
        if count:
            births.append(emit(emitter, count, rng, state.time))
    # 2. deaths (a newborn with a lifetime is alive), compacted in the same copy as the births
    alive = state.age < state.lifetime
    plan = _compaction_plan(alive)
    if births or plan[0] < state.n:
        state = ParticleState(*(_compact(getattr(state, f), plan, [getattr(b, f) for b in births])
                                for f in _ARRAY_FIELDS), time=state.time)
    # 3. motion
    mass, time = state.mass, state.time
    previous = state.position
    position, velocity = symplectic_euler_step(
        state.position, state.velocity,
        lambda x, v: _particle_acceleration(x, v, mass, params, time), dt)
    # 4. collisions
    for plane in params.planes:
        position, velocity, _ = _collide_plane(position, velocity, plane.point, plane.normal,
                                               params.restitution, params.friction, previous,
                                               inplace=True)
    for sphere in params.spheres:
        position, velocity, _ = _collide_sphere(position, velocity, sphere.center,
                                                sphere.radius, params.restitution,
                                                params.friction, previous, inplace=True)
    # 5. attributes change with age (arrays are shared between states, never written to)
    size, colour, transparency = state.size, state.colour, state.transparency
    if params.size_rate:
        size = np.maximum(size + params.size_rate * dt, 0.0)
    if np.any(params.colour_rate):
        colour = np.minimum(np.maximum(colour + params.colour_rate * dt, 0.0), 1.0)
    if params.transparency_rate:
        transparency = np.minimum(np.maximum(transparency + params.transparency_rate * dt, 0.0),
                                  1.0)
    return ParticleState(
        position=position,
        velocity=velocity,
        size=size,
        colour=colour,
        transparency=transparency,
        age=state.age + dt,
        lifetime=state.lifetime,
        mass=state.mass,
        time=state.time + dt,
    )


def simulate(step, state, params, dt, n_steps, *, rng=None, record_every=1, progress=False):
    """Run a particle ``step`` for ``n_steps`` frames (the library's one simulate contract).

    :func:`animlib.simulation.simulate` with one random generator for the whole
    run: frame :math:`k+1` is ``step(state_k, params, dt, rng=rng)``.

    Parameters
    ----------
    step : callable
        :func:`step` (or one with its signature).
    state : ParticleState
        The initial particles (``ParticleState.empty()`` for none).
    params : ParticleParams
    dt : float
        Frame time in s (> 0).
    n_steps : int
        Number of frames (>= 0).
    rng : None, int or numpy.random.Generator
        Source of the emitters' randomness.
    record_every : int, optional
        Keep every ``record_every``-th frame (the first is always kept).
    progress : bool, optional
        Show a transient tqdm bar.

    Returns
    -------
    animlib.simulation.Trajectory
        ``states`` holds the recorded :class:`ParticleState` objects (their
        particle counts vary, so use ``states`` rather than ``stack``).

    Raises
    ------
    ValueError
        For a bad ``dt``, ``n_steps`` or ``record_every``.

    See Also
    --------
    animlib.simulation.simulate : the contract shared by every chapter.
    course/05_particles.ipynb : fountain, fireworks, smoke and fire.

    Examples
    --------
    >>> run = simulate(step, ParticleState.empty(), ParticleParams(emitters=(Emitter(mean_count=10),)),
    ...                0.1, 3, rng=0)
    >>> [f.n for f in run.states]
    [0, 10, 20, 30]
    """
    return _simulate(step, state, params, dt, n_steps, record_every=record_every, progress=progress,
                     rng=check_rng(rng))
