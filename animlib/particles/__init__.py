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

The chapter in parts, each module holding the formulas of one part:

* :mod:`~animlib.particles.state` -- :class:`ParticleState` and births,
  selection and deaths (steps 2-3);
* :mod:`~animlib.particles.emitters` -- Reeves's random attributes, the
  emitter shapes, :class:`Emitter` and :func:`emit` (steps 1-2);
* :mod:`~animlib.particles.forces` -- the turbulence field;
* :mod:`~animlib.particles.collisions` -- planes and spheres (step 4);
* :mod:`~animlib.particles.system` -- :class:`ParticleParams`,
  :func:`particle_acceleration`, :func:`step` and :func:`simulate`;
* :mod:`~animlib.particles._kernels` (private) -- the swap-remove compaction
  of the particle arrays.

Import from the package (``from animlib.particles import emit``); the
submodules are its layout, not a second API.

See Also
--------
course/05_particles.ipynb : fountain, fireworks, smoke and fire, emitter widgets.
animlib.metaballs : rendering particles as metaballs that fuse.
"""

from animlib.simulation import GRAVITY

from .collisions import (
    Plane,
    Sphere,
    bounce_off_plane,
    collide_plane,
    collide_sphere,
    collision_response,
    detect_plane_collision,
)
from .emitters import (
    Emitter,
    emit,
    particle_count,
    reeves_random,
    sample_cone,
    sample_disc,
    sample_mesh_surface,
    sample_sphere,
)
from .forces import TurbulenceField, make_turbulence, turbulence
from .state import ParticleState, concatenate_states, remove_dead, select
from .system import ParticleParams, particle_acceleration, simulate, step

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
