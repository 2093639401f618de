"""The particle state: one row per particle, and births, selection and deaths (chapter 5).

:class:`ParticleState` holds the attributes of Reeves's particles (position,
velocity, size, colour, transparency, age, lifetime, mass) as arrays with one
row per particle; :func:`concatenate_states` adds newborn particles,
:func:`select` keeps some, :func:`remove_dead` applies the sheet's step 3
(particles older than their lifetime are deleted). SI units; z is up. The
chapter notebook is ``course/05_particles.ipynb``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from animlib._validation import check_array, check_scalar

__all__ = [
    "ParticleState",
    "concatenate_states",
    "select",
    "remove_dead",
]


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
    >>> from animlib.particles import Emitter, emit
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
    >>> from animlib.particles import Emitter, emit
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
    >>> from animlib.particles import Emitter, emit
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
