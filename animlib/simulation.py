r"""The one simulation contract of :mod:`animlib`: :func:`simulate` and :class:`Trajectory`.

Every chapter that steps a state in time (particles, RVO/ORCA, cloth, and the
chapters that copy them) has a step function

.. math::

    s_{k+1} = \mathrm{step}(s_k, p, h), \qquad t_k = t_0 + k h,

with ``state`` a frozen dataclass of named arrays and ``params`` a frozen
dataclass of plain data, and runs it with

``simulate(step, state, params, dt, n_steps, *, record_every=1, observe=None,
until=None, progress=False, **step_kwargs) -> Trajectory``.

The chapter modules re-export :func:`simulate` under their own name (for
example :func:`animlib.rvo.simulate` adds ``until_goals``), always with this
argument order and this return type. :data:`GRAVITY` is the one gravity
constant of the library (read-only, z up).

See Also
--------
course/00_conventions.ipynb : the simulation contract with an example.
animlib.errors : the warnings and errors a simulation raises.

Examples
--------
>>> import dataclasses
>>> @dataclasses.dataclass(frozen=True)
... class Ball:
...     height: float
...     speed: float
>>> def fall(state, params, dt):
...     speed = state.speed - params * dt
...     return Ball(state.height + dt * speed, speed)
>>> run = simulate(fall, Ball(10.0, 0.0), 9.81, 0.1, 10, record_every=5)
>>> run.times.tolist(), len(run.states), round(run.final.speed, 3)
([0.0, 0.5, 1.0], 3, -9.81)
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from animlib._progress import progress_range
from animlib._validation import check_scalar, check_time_step
from animlib.errors import DivergenceError, StabilityWarning

__all__ = ["GRAVITY", "Trajectory", "simulate", "read_only"]


def read_only(values):
    """A read-only float copy of ``values`` (for module constants and frozen parameters).

    Parameters
    ----------
    values : array_like

    Returns
    -------
    numpy.ndarray
        A new array with ``flags.writeable == False``; ``values`` is untouched.

    See Also
    --------
    GRAVITY : a constant built with it.

    Examples
    --------
    >>> a = read_only([1.0, 2.0])
    >>> bool(a.flags.writeable)
    False
    """
    array = np.array(values, dtype=float)
    array.flags.writeable = False
    return array


GRAVITY = read_only([0.0, 0.0, -9.81])
"""Gravitational acceleration in m/s², z up (read-only: copy it to change it)."""


@dataclasses.dataclass(frozen=True, eq=False)
class Trajectory:
    """What :func:`simulate` returns: the recorded states and the last one.

    Attributes
    ----------
    times : numpy.ndarray, shape (f,)
        Simulated time of each recorded state in s (``times[0] == 0``).
    states : tuple
        The ``f`` recorded states: the initial state, then every
        ``record_every``-th state.
    final : object
        The state after the last step taken (recorded or not).
    n_steps : int
        Number of steps taken (fewer than asked when ``until`` stopped the run).
    observed : numpy.ndarray or None
        ``observe(state)`` after every step, index 0 the initial state, shape
        ``(n_steps + 1, ...)``; ``None`` without ``observe``.

    See Also
    --------
    simulate : builds it.

    Examples
    --------
    >>> run = Trajectory(np.array([0.0]), ("s0",), "s0", 0, None)
    >>> len(run), run.final
    (1, 's0')
    """

    times: np.ndarray
    states: tuple
    final: object
    n_steps: int
    observed: np.ndarray | None = None

    def __len__(self):
        return len(self.states)

    def stack(self, name):
        """Stack the field ``name`` of every recorded state along a new first axis.

        Parameters
        ----------
        name : str
            A field of the state dataclass, e.g. ``"positions"``.

        Returns
        -------
        numpy.ndarray, shape (f, ...)

        Raises
        ------
        ValueError
            If the states have no field ``name`` or its shape changes between
            states (particle systems, whose counts vary: use ``states``).

        See Also
        --------
        Trajectory.states : the states themselves.

        Examples
        --------
        >>> import collections
        >>> S = collections.namedtuple("S", "positions")
        >>> Trajectory(np.array([0.0, 1.0]), (S([0.0]), S([1.0])), S([1.0]), 1).stack("positions").tolist()
        [[0.0], [1.0]]
        """
        try:
            values = [np.asarray(getattr(state, name)) for state in self.states]
        except AttributeError:
            raise ValueError(f"Expected `name` to be a field of the states, got {name!r}") from None
        shapes = {value.shape for value in values}
        if len(shapes) > 1:
            raise ValueError(f"Expected field {name!r} to keep one shape over the run, got {sorted(shapes)}")
        return np.stack(values)


def simulate(step, state, params, dt, n_steps, *, record_every=1, observe=None, until=None,
             progress=False, **step_kwargs):
    r"""Run ``state = step(state, params, dt, **step_kwargs)`` for ``n_steps`` steps.

    .. math::

        s_{k+1} = \mathrm{step}(s_k, p, h), \qquad k = 0, \dots, n - 1

    Time stepping is sequential (one Python loop over steps; each step is
    vectorised). A :class:`~animlib.errors.StabilityWarning` is shown once
    per run, not once per step; a :class:`~animlib.errors.DivergenceError`
    raised by a step is re-raised with the step index and time.

    Parameters
    ----------
    step : callable
        ``step(state, params, dt, **step_kwargs) -> state``.
    state : object
        The initial state (a frozen dataclass of arrays).
    params : object
        The parameters (plain data), passed unchanged to every step.
    dt : float
        Time step :math:`h` in s (> 0).
    n_steps : int
        Largest number of steps (>= 0).
    record_every : int, optional
        Record every ``record_every``-th state (>= 1); the initial state is
        always recorded, the final state is always in ``Trajectory.final``.
    observe : callable, optional
        ``observe(state)`` evaluated on the initial state and after every step
        (not only the recorded ones); the values are stacked in
        ``Trajectory.observed``.
    until : callable, optional
        ``until(state) -> bool``: stop after the first step at which it holds.
    progress : bool, optional
        Show a transient tqdm bar (:mod:`animlib._progress`).
    **step_kwargs
        Passed to ``step``. An ``rng`` (None, int seed or Generator) is turned
        into one :class:`numpy.random.Generator` for the whole run.

    Returns
    -------
    Trajectory

    Raises
    ------
    TypeError
        If ``step`` (or ``observe``, ``until``) is not callable.
    ValueError
        For a bad ``dt``, ``n_steps`` or ``record_every``.
    DivergenceError
        Re-raised from a step, its message prefixed with the step and the time.

    See Also
    --------
    Trajectory : the return type.
    course/00_conventions.ipynb : the contract.

    Examples
    --------
    >>> run = simulate(lambda s, p, dt: s + p * dt, 0.0, 2.0, 0.5, 4, observe=lambda s: s)
    >>> run.final, run.observed.tolist(), run.times.tolist()
    (4.0, [0.0, 1.0, 2.0, 3.0, 4.0], [0.0, 0.5, 1.0, 1.5, 2.0])
    """
    for name, function in (("step", step), ("observe", observe), ("until", until)):
        if function is not None and not callable(function):
            raise TypeError(f"Expected `{name}` to be callable, got {type(function).__name__}")
    if step is None:
        raise TypeError("Expected `step` to be callable, got NoneType")
    dt = check_time_step(dt)
    n_steps = check_scalar(n_steps, "n_steps", low=0, integer=True)
    record_every = check_scalar(record_every, "record_every", low=1, integer=True)
    if "rng" in step_kwargs:
        step_kwargs["rng"] = np.random.default_rng(step_kwargs["rng"])
    states, steps = [state], [0]
    observed = None if observe is None else [observe(state)]
    taken = 0
    with warnings.catch_warnings():
        for k in progress_range(n_steps, progress, desc=getattr(step, "__name__", "simulate")):
            if k == 1:  # one stability warning per run is enough
                warnings.simplefilter("ignore", StabilityWarning)
            try:
                state = step(state, params, dt, **step_kwargs)
            except DivergenceError as exc:
                if exc.step is not None:  # already located (a nested simulation)
                    raise
                raise DivergenceError(f"step {k + 1} of {n_steps} (t = {(k + 1) * dt:.4g} s): {exc}",
                                      step=k + 1, quantity=exc.quantity) from exc
            taken = k + 1
            if observed is not None:
                observed.append(observe(state))
            if taken % record_every == 0:
                states.append(state)
                steps.append(taken)
            if until is not None and until(state):
                break
    return Trajectory(times=np.asarray(steps, dtype=float) * dt, states=tuple(states), final=state,
                      n_steps=taken, observed=None if observed is None else np.asarray(observed))
