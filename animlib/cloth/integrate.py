"""Time stepping of mass-spring cloth: explicit, symplectic, Provot, implicit.

* :func:`explicit_step` -- explicit (forward) Euler,
  :math:`\\mathbf{x}^{t+h} = \\mathbf{x}^t + h\\mathbf{v}^t`,
  :math:`\\mathbf{v}^{t+h} = \\mathbf{v}^t + hM^{-1}\\mathbf{f}^t`.
* :func:`symplectic_step` -- the sheet's "显式欧拉法",
  :math:`\\mathbf{a}^{t+h} = M^{-1}\\mathbf{f}^t`,
  :math:`\\mathbf{v}^{t+h} = \\mathbf{v}^t + h\\mathbf{a}^{t+h}`,
  :math:`\\mathbf{x}^{t+h} = \\mathbf{x}^t + h\\mathbf{v}^{t+h}`
  (erratum: because :math:`\\mathbf{x}` uses the *new* velocity this is
  semi-implicit / symplectic Euler, not explicit Euler).
* :func:`provot_step` -- symplectic Euler followed by Provot's (1995)
  inverse-dynamics constraint on over-stretched springs.
* :func:`implicit_step` -- Baraff & Witkin (1998), see
  :mod:`animlib.cloth.implicit`.

Every step validates its input, resolves collisions with ``params.colliders``
and raises :class:`DivergenceError` instead of returning NaNs.
"""

from __future__ import annotations

import warnings

import numpy as np

from .._validation import check_array, check_indices, check_scalar, check_time_step
from ..errors import ConvergenceWarning, DivergenceError, StabilityWarning
from ..simulation import simulate as _simulate
from .collisions import resolve_collisions
from .forces import _cloth_forces, spring_force
from .implicit import implicit_solve
from .model import Params, State
from .topology import precompute
from .stability import critical_time_step

__all__ = [
    "explicit_step",
    "symplectic_step",
    "provot_step",
    "implicit_step",
    "enforce_max_elongation",
    "step",
    "STEPS",
    "simulate",
    "mass_spring_step",
]


def _check(state, params, dt):
    if not isinstance(params, Params):
        raise TypeError(f"Expected `params` to be a cloth Params, got {type(params).__name__}")
    if not isinstance(state, State):
        raise TypeError(f"Expected `state` to be a cloth State, got {type(state).__name__}")
    n = params.n_particles
    check_array(state.positions, "state.positions", (n, 3))
    check_array(state.velocities, "state.velocities", (n, 3))
    return check_time_step(dt)


def _warn_if_unstable(params, dt, method):
    h_crit = critical_time_step(method, params)
    if dt > h_crit:
        if h_crit == 0.0:
            detail = ("explicit Euler on undamped springs is unstable for every step "
                      "(critical step 0 s); add damping or use method='symplectic'")
        else:
            detail = f"critical step {h_crit:.4g} s"
        warnings.warn(f"`dt` = {dt:.4g} s exceeds the stability limit of {method} Euler: {detail}",
                      StabilityWarning, stacklevel=3)


def _finish(x, v, params):
    if params.colliders:
        x, v = resolve_collisions(x, v, params.colliders, params.inv_mass)
    for name, value in (("positions", x), ("velocities", v)):
        if not np.all(np.isfinite(value)):
            raise DivergenceError(f"cloth simulation diverged: `{name}` became non-finite",
                                  quantity=name)
    speed = float(np.sqrt(np.max(np.einsum("ij,ij->i", v, v))))
    if speed > params.max_speed:
        raise DivergenceError(
            f"cloth simulation diverged: `velocities` reached {speed:.3g} m/s "
            f"(> max_speed {params.max_speed:.3g} m/s)", quantity="velocities")
    return State(x, v)


def explicit_step(state, params, dt, *, warn=True):
    """One explicit (forward) Euler step.

    .. math::

        \\mathbf{x}^{t+h} = \\mathbf{x}^t + h\\,\\mathbf{v}^t, \\qquad
        \\mathbf{v}^{t+h} = \\mathbf{v}^t + h\\,M^{-1}\\mathbf{f}(\\mathbf{x}^t, \\mathbf{v}^t)

    Unstable for every ``dt`` on undamped springs; warns with
    :class:`StabilityWarning` when ``dt`` exceeds
    :func:`animlib.cloth.critical_time_step`.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        Time step :math:`h` in s, positive.
    warn : bool
        Emit the stability warning.

    Returns
    -------
    State

    Raises
    ------
    ValueError
        Bad ``dt`` or non-finite state.
    DivergenceError
        If the result is non-finite or faster than ``params.max_speed``.

    See Also
    --------
    symplectic_step, course/10_cloth.ipynb

    Examples
    --------
    >>> from animlib.cloth import build_grid_cloth
    >>> state, params = build_grid_cloth((4, 4), pinned="top_corners", damping=5.0)
    >>> new = explicit_step(state, params, 5e-5)
    >>> round(float(new.velocities[5, 2]), 7)   # free fall for one step
    -0.0004905
    """
    dt = _check(state, params, dt)
    if warn:
        _warn_if_unstable(params, dt, "explicit")
    a = params.inv_mass[:, None] * _cloth_forces(state.positions, state.velocities, params)
    x = state.positions + dt * state.velocities
    v = state.velocities + dt * a
    return _finish(x, v, params)


def symplectic_step(state, params, dt, *, warn=True):
    """One symplectic (semi-implicit) Euler step: the sheet's "explicit Euler".

    .. math::

        \\mathbf{a}^{t+h} = M^{-1}\\mathbf{f}^t, \\quad
        \\mathbf{v}^{t+h} = \\mathbf{v}^t + h\\,\\mathbf{a}^{t+h}, \\quad
        \\mathbf{x}^{t+h} = \\mathbf{x}^t + h\\,\\mathbf{v}^{t+h}

    Stable on the linearised cloth for ``dt < critical_time_step(params)``
    (:math:`2/\\omega_{max}` when undamped); warns above it.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        Time step :math:`h` in s, positive.
    warn : bool
        Emit the stability warning.

    Returns
    -------
    State

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> from animlib.cloth import build_grid_cloth
    >>> state, params = build_grid_cloth((4, 4), pinned="top_corners")
    >>> new = symplectic_step(state, params, 1e-3)
    >>> round(float(new.positions[5, 2]), 8)   # x uses the new velocity
    -9.81e-06
    """
    dt = _check(state, params, dt)
    if warn:
        _warn_if_unstable(params, dt, "symplectic")
    a = params.inv_mass[:, None] * _cloth_forces(state.positions, state.velocities, params)
    v = state.velocities + dt * a
    x = state.positions + dt * v
    return _finish(x, v, params)


def enforce_max_elongation(positions, params, tau_c=None, iterations=None):
    """Provot's inverse-dynamics correction of over-stretched springs.

    Every spring whose elongation rate exceeds :math:`\\tau_c`
    (:math:`\\ell > (1 + \\tau_c)L`) is shortened to :math:`(1 + \\tau_c)L`
    by moving its ends towards each other: both by half if both are free, the
    free end only if the other is pinned, neither if both are pinned.  Springs
    are processed in groups that share no particle (an edge colouring computed
    once), group after group (Gauss–Seidel), for ``iterations`` sweeps or until
    no spring is longer than :math:`(1 + \\tau_c + 10^{-9})L`.

    .. math::

        \\Delta\\mathbf{x}_i = \\frac{w_i}{w_i + w_j}\\,(\\ell - (1+\\tau_c)L)\\,\\mathbf{u}, \\quad
        \\Delta\\mathbf{x}_j = -\\frac{w_j}{w_i + w_j}\\,(\\ell - (1+\\tau_c)L)\\,\\mathbf{u}

    with :math:`w = 1` for free and :math:`0` for pinned particles.

    Parameters
    ----------
    positions : (n, 3) ndarray
    params : Params
    tau_c : float, optional
        Default ``params.tau_c`` (0.1, Provot's 10 %).
    iterations : int, optional
        Largest number of sweeps, default ``params.provot_iterations`` (500);
        the sweeps stop as soon as every spring is within the limit, which
        usually takes a few dozen.

    Returns
    -------
    ndarray, shape (n, 3)
        Corrected positions (a new array).

    Warns
    -----
    ConvergenceWarning
        If the sweeps stop at ``iterations`` with a spring still longer than
        :math:`(1 + \\tau_c + 10^{-6})L`; the message reports the largest
        remaining excess strain (the result is the best effort so far).

    Raises
    ------
    ValueError
        For a non-positive ``tau_c`` or ``iterations``.

    See Also
    --------
    provot_step : the step that applies it.
    course/10_cloth.ipynb : super-elasticity and Provot's fix.

    Examples
    --------
    >>> from animlib.cloth import make_params
    >>> p = make_params([[0., 0, 0], [0, 0, -1]], [[0, 1]], mass=1.0, pinned=[0])
    >>> enforce_max_elongation(np.array([[0., 0, 0], [0, 0, -2]]), p)[1].tolist()
    [0.0, 0.0, -1.1]
    """
    tau_c = params.tau_c if tau_c is None else check_scalar(tau_c, "tau_c", low=0.0, low_inclusive=False)
    iterations = params.provot_iterations if iterations is None else check_scalar(
        iterations, "iterations", low=1, integer=True)
    x = check_array(positions, "positions", (params.n_particles, 3), copy=True)
    free = (params.inv_mass > 0).astype(float)
    springs, limit = params.springs, (1.0 + tau_c) * params.rest_lengths
    slack = 1e-9 * params.rest_lengths  # strains within 1e-9 of tau_c count as satisfied
    d = precompute(params).difference @ x
    if np.all(np.einsum("ij,ij->i", d, d) <= (limit + slack) ** 2):  # nothing to do: skip the sweeps
        return x
    for _ in range(iterations):
        changed = False
        for group in precompute(params).colors:
            i, j = springs[group, 0], springs[group, 1]
            d = x[j] - x[i]
            length = np.sqrt(np.einsum("ij,ij->i", d, d))
            excess = length - limit[group]
            wi, wj = free[i], free[j]
            wsum = wi + wj
            over = (excess > slack[group]) & (wsum > 0)
            if not np.any(over):
                continue
            changed = True
            i, j, d, length, excess = i[over], j[over], d[over], length[over], excess[over]
            wi, wj, wsum = wi[over], wj[over], wsum[over]
            corr = (excess / length)[:, None] * d
            x[i] += (wi / wsum)[:, None] * corr
            x[j] -= (wj / wsum)[:, None] * corr
        if not changed:
            break
    else:
        d = x[springs[:, 1]] - x[springs[:, 0]]
        excess = np.sqrt(np.einsum("ij,ij->i", d, d)) / params.rest_lengths - (1.0 + tau_c)
        worst = float(excess.max())
        if worst > 1e-6:  # the tolerance this function promises
            warnings.warn(f"Provot's constraint stopped at `iterations` = {iterations} sweeps with a spring "
                          f"{worst:.3g} (strain) above tau_c = {tau_c:g}; raise `provot_iterations`",
                          ConvergenceWarning, stacklevel=2)
    return x


def provot_step(state, params, dt, *, warn=True):
    """Symplectic Euler followed by Provot's constraint (:func:`enforce_max_elongation`).

    The velocities are then recomputed from the corrected positions,
    :math:`\\mathbf{v}^{t+h} = (\\mathbf{x}^{t+h}_{corrected} - \\mathbf{x}^t)/h`,
    as Provot's "inverse dynamics" prescribes.

    Parameters
    ----------
    state : State
    params : Params
        ``params.tau_c`` and ``params.provot_iterations`` set the constraint.
    dt : float
    warn : bool

    Returns
    -------
    State

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> from animlib.cloth import build_grid_cloth, strains
    >>> state, params = build_grid_cloth((6, 6), pinned="top_corners", stiffness=5.0,
    ...                                  damping=0.05, orientation="vertical")
    >>> for _ in range(100):
    ...     state = provot_step(state, params, 0.01)
    >>> bool(strains(state.positions, params).max() <= 0.1 + 1e-6)
    True
    """
    dt = _check(state, params, dt)
    if warn:
        _warn_if_unstable(params, dt, "provot")
    a = params.inv_mass[:, None] * _cloth_forces(state.positions, state.velocities, params)
    v = state.velocities + dt * a
    x = enforce_max_elongation(state.positions + dt * v, params)
    v = (x - state.positions) / dt
    return _finish(x, v, params)


def implicit_step(state, params, dt):
    """One Baraff & Witkin (1998) implicit Euler step (linearised, filtered PCG).

    .. math::

        \\Big(M - h\\frac{\\partial\\mathbf{f}}{\\partial\\mathbf{v}}
          - h^2\\frac{\\partial\\mathbf{f}}{\\partial\\mathbf{x}}\\Big)\\Delta\\mathbf{v}
          = h\\Big(\\mathbf{f}_0 + h\\frac{\\partial\\mathbf{f}}{\\partial\\mathbf{x}}\\mathbf{v}_0\\Big)

    Stable for large steps (no stability warning); see
    :mod:`animlib.cloth.implicit`.  The linear system is solved on the free
    particles by block-Jacobi PCG until Baraff & Witkin's relative residual
    test holds, :math:`\\mathbf{r}^T P^{-1}\\mathbf{r} \\le \\varepsilon^2\\,
    \\mathbf{b}^T P^{-1}\\mathbf{b}` with :math:`\\varepsilon` = ``params.cg_tol``
    (:func:`animlib.cloth.block_jacobi_pcg`), or exactly with
    ``params.linear_solver == "direct"``.

    Parameters
    ----------
    state : State
    params : Params
        ``params.cg_tol``, ``params.cg_max_iter`` and ``params.linear_solver``
        control the solver.
    dt : float

    Returns
    -------
    State

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    Warns
    -----
    ConvergenceWarning
        If the PCG reached ``params.cg_max_iter`` iterations before the test
        held (the step is then an inexact solve).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> from animlib.cloth import build_grid_cloth
    >>> state, params = build_grid_cloth((8, 8), pinned="top_corners", stiffness=1e5)
    >>> for _ in range(30):
    ...     state = implicit_step(state, params, 1 / 30)
    >>> bool(np.isfinite(state.positions).all())
    True
    """
    dt = _check(state, params, dt)
    x, v, iterations = implicit_solve(state, params, dt)
    if params.linear_solver != "direct" and iterations >= params.cg_max_iter:
        warnings.warn(f"implicit step: PCG stopped at `cg_max_iter` = {params.cg_max_iter} iterations before "
                      f"reaching `cg_tol` = {params.cg_tol:g}; raise cg_max_iter or use linear_solver='direct'",
                      ConvergenceWarning, stacklevel=2)
    return _finish(x, v, params)


STEPS = {
    "explicit": explicit_step,
    "symplectic": symplectic_step,
    "provot": provot_step,
    "implicit": implicit_step,
}
"""The four cloth steps by the names ``Params.method`` takes."""


def step(state, params, dt):
    """Advance the cloth by ``dt`` with the integrator ``params.method``.

    Parameters
    ----------
    state : State
    params : Params
    dt : float

    Returns
    -------
    State

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> from animlib.cloth import build_grid_cloth
    >>> state, params = build_grid_cloth((4, 4), method="implicit")
    >>> step(state, params, 0.01).positions.shape
    (16, 3)
    """
    return STEPS[params.method](state, params, dt)


def simulate(step, state, params, dt, n_steps, *, record_every=1, observe=None, progress=False):
    """Run a cloth ``step`` for ``n_steps`` steps (the library's one simulate contract).

    :func:`animlib.simulation.simulate` after checking the cloth's state and
    parameters once: one :class:`~animlib.errors.StabilityWarning` per run, and
    a :class:`~animlib.errors.DivergenceError` that names the step (1-based),
    the time and the quantity that diverged.

    Parameters
    ----------
    step : callable
        :func:`explicit_step`, :func:`symplectic_step`, :func:`provot_step`,
        :func:`implicit_step`, or :func:`step` (which uses ``params.method``).
    state : State
    params : Params
    dt : float
        Time step in s (> 0).
    n_steps : int
        Number of steps (>= 0).
    record_every : int, optional
        Keep every ``record_every``-th state (the first is always kept).
    observe : callable, optional
        ``observe(state)`` after every step, stacked in ``Trajectory.observed``
        (e.g. the energy).
    progress : bool, optional
        Show a transient tqdm bar.

    Returns
    -------
    animlib.simulation.Trajectory
        ``states`` the recorded :class:`State` objects, ``final`` the last one,
        ``stack("positions")`` an array ``(f, n, 3)``.

    Raises
    ------
    TypeError
        If ``state`` or ``params`` is not a cloth State / Params.
    ValueError
        For a bad ``dt``, ``n_steps`` or ``record_every``.
    DivergenceError
        Naming the step (1-based) and the quantity that diverged.

    See Also
    --------
    animlib.simulation.simulate : the contract shared by every chapter.
    course/10_cloth.ipynb : the four integrators compared.

    Examples
    --------
    >>> from animlib.cloth import build_grid_cloth
    >>> state, params = build_grid_cloth((4, 4), pinned="top_corners")
    >>> run = simulate(implicit_step, state, params, 0.01, 10, record_every=5)
    >>> len(run.states), run.times.tolist()
    (3, [0.0, 0.05, 0.1])
    """
    _check(state, params, dt)
    return _simulate(step, state, params, dt, n_steps, record_every=record_every, observe=observe,
                     progress=progress)


def mass_spring_step(positions, velocities, springs, rest_lengths, stiffness, damping, inv_mass, gravity, dt):
    """One step of the sheet's "explicit Euler" on plain arrays (it is symplectic Euler).

    .. math::

        \\mathbf a^{t+h}_i = m_i^{-1}\\mathbf f^t_i + \\mathbf g, \\quad
        \\mathbf v^{t+h} = \\mathbf v^t + h\\,\\mathbf a^{t+h}, \\quad
        \\mathbf x^{t+h} = \\mathbf x^t + h\\,\\mathbf v^{t+h}

    with :math:`\\mathbf f_i` the sum of the damped spring forces
    (:func:`animlib.cloth.spring_force`) and :math:`\\mathbf a_i = 0` for pinned
    particles (``inv_mass == 0``).  The same step as :func:`symplectic_step`
    without collisions, for arrays instead of :class:`State` / :class:`Params`
    (the exercise's interface).

    Parameters
    ----------
    positions, velocities : (n, 3) array_like
        m and m/s.
    springs : (s, 2) array_like of int
    rest_lengths, stiffness, damping : (s,) array_like or float
        m, N/m, N s/m.
    inv_mass : (n,) array_like
        1/kg, 0 for pinned particles.
    gravity : (3,) array_like
        m/s^2.
    dt : float
        s.

    Returns
    -------
    positions, velocities : ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> x, v = mass_spring_step([[0., 0, 0], [0, 0, -1.5]], np.zeros((2, 3)), [[0, 1]], 1.0, 10.0, 0.0,
    ...                         [0.0, 2.0], [0, 0, -10.0], 0.1)
    >>> v[1].tolist(), x[1].tolist()   # a = 2 * 5 - 10 = 0 upward net
    ([0.0, 0.0, 0.0], [0.0, 0.0, -1.5])
    """
    x = check_array(positions, "positions", (None, 3))
    n = x.shape[0]
    v = check_array(velocities, "velocities", (n, 3))
    springs = check_indices(springs, "springs", n, shape=(None, 2))
    inv_mass = check_array(inv_mass, "inv_mass", (n,))
    if np.any(inv_mass < 0):
        raise ValueError(f"Expected `inv_mass` >= 0, got minimum {inv_mass.min()}")
    gravity = check_array(gravity, "gravity", (3,))
    dt = check_time_step(dt)
    rest_lengths = check_array(rest_lengths, "rest_lengths")
    stiffness = check_array(stiffness, "stiffness")
    damping = check_array(damping, "damping")
    i, j = springs[:, 0], springs[:, 1]
    f_i = spring_force(x[i], x[j], v[i], v[j], stiffness, rest_lengths, damping)
    force = np.stack([np.bincount(i, f_i[:, k], minlength=n) - np.bincount(j, f_i[:, k], minlength=n)
                      for k in range(3)], axis=1)
    a = inv_mass[:, None] * force + np.where(inv_mass[:, None] > 0, gravity, 0.0)
    v_next = v + dt * a
    x_next = x + dt * v_next
    return x_next, v_next
