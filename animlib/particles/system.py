r"""The particle system: parameters, accelerations, one frame, a run (chapter 5).

:class:`ParticleParams` collects the emitters, forces and colliders;
:func:`particle_acceleration` is :math:`a = g - \frac{k}{m}(v - w) + a_{turb}`;
:func:`step` is one frame of Reeves's loop (generate, delete the dead, move and
collide, age the attributes) as ``step(state, params, dt, rng=None) -> State``;
:func:`simulate` runs it under the library's one simulate contract
(:func:`animlib.simulation.simulate`). SI units; z up. The chapter notebook is
``course/05_particles.ipynb``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from animlib._validation import check_array, check_rng, check_scalar, check_time_step
from animlib.integrators import symplectic_euler_step
from animlib.simulation import GRAVITY
from animlib.simulation import simulate as _simulate

from ._kernels import _compact, _compaction_plan
from .collisions import Plane, Sphere, _collide_plane, _collide_sphere
from .emitters import Emitter, emit, particle_count
from .forces import TurbulenceField, turbulence
from .state import _ARRAY_FIELDS, ParticleState

__all__ = [
    "ParticleParams",
    "particle_acceleration",
    "step",
    "simulate",
]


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
