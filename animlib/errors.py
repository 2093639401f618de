r"""The exceptions and warnings every chapter of :mod:`animlib` raises.

One vocabulary for the whole library, so that a student (or a test) catches the
same class whichever chapter a simulation comes from:

- wrong input is a plain :class:`ValueError` or :class:`TypeError` whose message
  names the argument, what was expected and what came (see
  ``animlib._validation``); it is never one of the classes below;
- :class:`DivergenceError` -- a time integration blew up (non-finite or
  exploding state); it carries the step at which it happened;
- :class:`ConvergenceError` -- an iterative solver was asked to converge and
  could not (only where a best effort would be meaningless);
- :class:`AnimlibWarning` and its children are :class:`RuntimeWarning`\ s: the
  call returned a result, but it may not be what you want:

  - :class:`StabilityWarning` -- a time step above the method's stability limit;
  - :class:`ConvergenceWarning` -- an iterative solver stopped at its iteration
    cap before its tolerance; the result is its best effort and the message
    reports the residual;
  - :class:`UnreachableWarning` -- a goal or target cannot be reached (a cell
    of a crowd grid cut off from the goal, an IK target beyond the chain);
  - :class:`OverlapWarning` -- agents or bodies overlap.

Examples
--------
>>> import warnings
>>> from animlib.errors import AnimlibWarning, StabilityWarning
>>> issubclass(StabilityWarning, RuntimeWarning) and issubclass(StabilityWarning, AnimlibWarning)
True
>>> err = DivergenceError("state is not finite", step=12)
>>> err.step
12
"""

from __future__ import annotations

__all__ = [
    "AnimlibError",
    "DivergenceError",
    "ConvergenceError",
    "AnimlibWarning",
    "StabilityWarning",
    "ConvergenceWarning",
    "UnreachableWarning",
    "OverlapWarning",
]


class AnimlibError(Exception):
    """Base class of the errors :mod:`animlib` raises besides bad input.

    See Also
    --------
    AnimlibWarning : the base class of the warnings.
    course/00_conventions.ipynb : the vocabulary, section 10.
    """


class DivergenceError(AnimlibError, FloatingPointError):
    """A time integration diverged (non-finite or exploding state).

    Parameters
    ----------
    message : str
        What diverged and, where known, the stable time step to use instead.
    step : int, optional
        The index of the step at which the divergence was detected (1-based:
        the state after ``step`` steps was the first bad one).
    quantity : str, optional
        The field that diverged, e.g. ``"velocities"``.

    See Also
    --------
    course/00_conventions.ipynb : the chapter notebook.
    """

    def __init__(self, message, step=None, quantity=None):
        super().__init__(message)
        self.step = step
        self.quantity = quantity


class ConvergenceError(AnimlibError, ArithmeticError):
    """An iterative solver could not meet a tolerance it was required to meet.

    See Also
    --------
    ConvergenceWarning : the best-effort alternative.
    """


class AnimlibWarning(RuntimeWarning):
    """Base class of the warnings :mod:`animlib` emits.

    ``warnings.simplefilter("error", AnimlibWarning)`` turns all of them into errors.

    See Also
    --------
    AnimlibError : the base class of the errors.
    course/00_conventions.ipynb : the vocabulary, section 10.
    """


class StabilityWarning(AnimlibWarning):
    """A time step lies above the integration method's stability limit.

    See Also
    --------
    animlib.integrators.critical_time_step, animlib.cloth.critical_time_step : the limits.
    """


class ConvergenceWarning(AnimlibWarning):
    """An iterative solver stopped at its cap; the result is a best effort.

    The message reports the residual and the tolerance.

    See Also
    --------
    ConvergenceError : when a best effort would be meaningless.
    """


class UnreachableWarning(AnimlibWarning):
    """A goal or target cannot be reached; the result is a best effort.

    See Also
    --------
    animlib.continuum.step : people cut off from their goal stay put.
    """


class OverlapWarning(AnimlibWarning):
    """Agents or bodies overlap.

    See Also
    --------
    animlib.rvo.make_state : warns when agents start overlapping.
    """
