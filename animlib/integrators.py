r"""Time integrators for second-order systems :math:`\ddot x = a(x, \dot x)`.

Every step function has the same small interface::

    x_next, v_next = step(x, v, acceleration, dt)

where ``x`` and ``v`` are arrays of any one shape (typically ``(n, d)``: ``n``
points in ``d`` dimensions, in m and m/s), ``acceleration(x, v)`` returns an
array shaped like ``x`` (m/s²) and ``dt`` is the step :math:`h` (s). The
inputs are never modified.

================================  =====  ==========================================
step                              order  energy on an undamped oscillator
================================  =====  ==========================================
:func:`explicit_euler_step`       1      grows by :math:`1 + (\omega h)^2` a step
:func:`symplectic_euler_step`     1      bounded (symplectic) for :math:`\omega h < 2`
:func:`velocity_verlet_step`      2      bounded (symplectic) for :math:`\omega h < 2`
:func:`rk4_step`                  4      slowly decays for :math:`\omega h < 2\sqrt 2`
:func:`implicit_euler_step`       1      shrinks by :math:`1/(1 + (\omega h)^2)` a step
================================  =====  ==========================================

:func:`integrate` runs any of them for ``n_steps`` and stops with a
:class:`DivergenceError` naming the step and the quantity when the state stops
being finite. :func:`critical_time_step` gives the stability limit of each
method on the harmonic oscillator :math:`\ddot x = -\omega^2 x`; passing
``omega=`` to a step warns (:class:`StabilityWarning`) above it.

See Also
--------
course/02_integrators.ipynb : the chapter notebook (energy plots, stability
    limits, order of accuracy by step halving, the sheet's ``v(h)`` typo).
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from animlib._progress import progress_range
from animlib._validation import check_array, check_scalar, check_time_step
from animlib.errors import DivergenceError, StabilityWarning

__all__ = [
    "critical_time_step",
    "explicit_euler_step",
    "symplectic_euler_step",
    "velocity_verlet_step",
    "velocity_verlet_as_printed_step",
    "rk4_step",
    "implicit_euler_step",
    "integrate",
    "convergence_order",
    "STEPS",
]


# --------------------------------------------------------------------------- helpers
def _check_state(x, v, x_name="x", v_name="v"):
    x = check_array(x, x_name)
    v = check_array(v, v_name)
    if v.shape != x.shape:
        raise ValueError(
            f"Expected `{v_name}` to have the shape of `{x_name}` {x.shape}, got {v.shape}")
    return x, v


def _accelerate(acceleration, x, v):
    """Call ``acceleration(x, v)`` and check that it returns a finite array shaped like x."""
    a = np.asarray(acceleration(x, v), dtype=float)
    if a.shape != x.shape:
        raise ValueError(
            f"Expected `acceleration(x, v)` to return an array of shape {x.shape} "
            f"(the shape of `x`), got {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        bad = int(a.size - np.count_nonzero(np.isfinite(a)))
        raise DivergenceError(f"`acceleration(x, v)` returned {bad} non-finite value(s)",
                              quantity="acceleration")
    return a


def _check_callable(acceleration):
    if not callable(acceleration):
        raise TypeError(
            f"Expected `acceleration` to be a callable acceleration(x, v), "
            f"got {type(acceleration).__name__}"
        )


_CRITICAL = {
    # omega * h limits on x'' = -omega^2 x (undamped)
    "explicit_euler": 0.0,
    "symplectic_euler": 2.0,
    "velocity_verlet": 2.0,
    "rk4": 2.0 * np.sqrt(2.0),
    "implicit_euler": np.inf,
}


def _method_name(method):
    if callable(method):
        name = getattr(method, "__name__", "")
        name = name[: -len("_step")] if name.endswith("_step") else name
    else:
        name = str(method)
    if name not in _CRITICAL:
        raise ValueError(
            f"Expected `method` to be one of {sorted(_CRITICAL)} (or its step function), "
            f"got {method!r}"
        )
    return name


def critical_time_step(method, omega, damping_ratio=0.0):
    r"""Largest stable step of a method on the harmonic oscillator.

    For :math:`\ddot x = -\omega^2 x - 2\zeta\omega\dot x` the step :math:`h`
    is stable when the one-step map has spectral radius at most 1:

    .. math::

        h_c = \frac{2}{\omega}\ \text{(symplectic Euler, velocity Verlet)},\quad
        h_c = \frac{2\sqrt 2}{\omega}\ \text{(RK4)},\quad
        h_c = \frac{2\zeta}{\omega}\ \text{(explicit Euler, } \zeta \le 1),\quad
        h_c = \infty\ \text{(implicit Euler)}.

    Undamped explicit Euler (:math:`\zeta = 0`) is unstable for every step:
    its energy grows by :math:`1 + (\omega h)^2` a step, so :math:`h_c = 0`.

    Parameters
    ----------
    method : str or callable
        ``"explicit_euler"``, ``"symplectic_euler"``, ``"velocity_verlet"``,
        ``"rk4"``, ``"implicit_euler"`` or the step function itself.
    omega : float
        Angular frequency :math:`\omega > 0` (rad/s), e.g. ``sqrt(k/m)``.
    damping_ratio : float, optional
        :math:`\zeta \ge 0`; used by explicit Euler only (the other limits are
        those of the undamped oscillator, which damping only relaxes slightly).

    Returns
    -------
    float
        :math:`h_c` in seconds.

    Raises
    ------
    ValueError
        If ``omega`` is not positive and finite, ``damping_ratio`` is negative,
        or ``method`` is unknown.

    See Also
    --------
    course/02_integrators.ipynb : stability limits measured numerically.

    Examples
    --------
    >>> critical_time_step("velocity_verlet", omega=10.0)
    0.2
    >>> critical_time_step(explicit_euler_step, omega=1.0)
    0.0
    """
    name = _method_name(method)
    omega = check_scalar(omega, "omega", low=0.0, low_inclusive=False)
    zeta = check_scalar(damping_ratio, "damping_ratio", low=0.0)
    if name == "explicit_euler":
        if zeta <= 1.0:
            return 2.0 * zeta / omega
        # overdamped: real eigenvalues, the fastest is -omega (zeta + sqrt(zeta^2 - 1))
        return 2.0 / (omega * (zeta + np.sqrt(zeta * zeta - 1.0)))
    return float(_CRITICAL[name] / omega)


def _warn_if_unstable(name, dt, omega, damping_ratio):
    if omega is None:
        return
    h_c = critical_time_step(name, omega, damping_ratio)
    if dt > h_c:
        warnings.warn(
            f"{name} step dt={dt:g} s exceeds its stability limit h_c={h_c:g} s "
            f"for omega={float(omega):g} rad/s (damping ratio {float(damping_ratio):g}); "
            "the simulation will blow up",
            StabilityWarning,
            stacklevel=3,
        )


# --------------------------------------------------------------------------- steps
def explicit_euler_step(x, v, acceleration, dt, *, omega=None, damping_ratio=0.0):
    r"""One explicit (forward) Euler step.

    .. math::

        x(t+h) = x(t) + h\,v(t), \qquad v(t+h) = v(t) + h\,a(x(t), v(t)).

    Both updates use the old state. First order; on the undamped oscillator
    the energy grows by :math:`1 + (\omega h)^2` every step, whatever ``h``.

    Parameters
    ----------
    x, v : array_like, shape (...)
        Positions (m) and velocities (m/s), any one shape, typically (n, d).
    acceleration : callable
        ``acceleration(x, v) -> a`` shaped like ``x`` (m/s²).
    dt : float
        Step :math:`h > 0` (s).
    omega : float, optional
        Known highest angular frequency of the system; when given, a step above
        :func:`critical_time_step` warns with :class:`StabilityWarning`.
    damping_ratio : float, optional
        Damping ratio :math:`\zeta` used with ``omega``.

    Returns
    -------
    x_next, v_next : numpy.ndarray, shaped like ``x``

    Raises
    ------
    ValueError
        Non-positive or non-finite ``dt``, non-finite states, ``v`` not shaped
        like ``x``, or ``acceleration`` returning another shape.
    DivergenceError
        ``acceleration`` returned non-finite values.

    See Also
    --------
    course/02_integrators.ipynb

    Examples
    --------
    >>> x, v = explicit_euler_step([1.0], [0.0], lambda x, v: -x, 0.1)
    >>> float(x[0]), float(v[0])
    (1.0, -0.1)
    """
    _check_callable(acceleration)
    dt = check_time_step(dt)
    x, v = _check_state(x, v)
    _warn_if_unstable("explicit_euler", dt, omega, damping_ratio)
    a = _accelerate(acceleration, x, v)
    return x + dt * v, v + dt * a


def symplectic_euler_step(x, v, acceleration, dt, *, omega=None, damping_ratio=0.0):
    r"""One semi-implicit (symplectic) Euler step: velocity first, then position.

    .. math::

        v(t+h) = v(t) + h\,a(x(t), v(t)), \qquad x(t+h) = x(t) + h\,v(t+h).

    This is what the sheet's cloth section calls "explicit Euler" (it updates
    :math:`x` with :math:`v(t+h)`). First order, symplectic: on the undamped
    oscillator the energy stays bounded for :math:`\omega h < 2`.

    Parameters
    ----------
    x, v : array_like, shape (...)
        Positions (m) and velocities (m/s).
    acceleration : callable
        ``acceleration(x, v) -> a`` shaped like ``x`` (m/s²).
    dt : float
        Step :math:`h > 0` (s).
    omega, damping_ratio : float, optional
        See :func:`explicit_euler_step`.

    Returns
    -------
    x_next, v_next : numpy.ndarray, shaped like ``x``

    Raises
    ------
    ValueError
        See :func:`explicit_euler_step`.
    DivergenceError
        ``acceleration`` returned non-finite values.

    See Also
    --------
    course/02_integrators.ipynb

    Examples
    --------
    >>> x, v = symplectic_euler_step([1.0], [0.0], lambda x, v: -x, 0.1)
    >>> round(float(x[0]), 12), float(v[0])
    (0.99, -0.1)
    """
    _check_callable(acceleration)
    dt = check_time_step(dt)
    x, v = _check_state(x, v)
    _warn_if_unstable("symplectic_euler", dt, omega, damping_ratio)
    v_next = v + dt * _accelerate(acceleration, x, v)
    return x + dt * v_next, v_next


def velocity_verlet_step(x, v, acceleration, dt, *, omega=None, damping_ratio=0.0):
    r"""One velocity Verlet step, the sheet's four steps.

    .. math::

        v(t+\tfrac12 h) &= v(t) + a(t)\tfrac12 h \\
        x(t+h) &= x(t) + v(t+\tfrac12 h)\,h \\
        a(t+h) &= a\big(x(t+h), v(t+\tfrac12 h)\big) \\
        v(t+h) &= v(t+\tfrac12 h) + a(t+h)\tfrac12 h

    The sheet writes :math:`v(h)` in steps 1 and 4: it should read
    :math:`v(t)` (the notebook shows that the literal :math:`v(h)` — the
    velocity after the first step, frozen — is not even consistent).
    For velocity-dependent forces step 3 uses the half-step velocity, which
    keeps the method explicit (second order for position-only forces).
    On the oscillator from rest the largest relative energy error is
    :math:`(\omega h)^2/4`; it diverges for :math:`\omega h > 2`.

    Parameters
    ----------
    x, v : array_like, shape (...)
        Positions (m) and velocities (m/s).
    acceleration : callable
        ``acceleration(x, v) -> a`` shaped like ``x`` (m/s²).
    dt : float
        Step :math:`h > 0` (s).
    omega, damping_ratio : float, optional
        See :func:`explicit_euler_step`.

    Returns
    -------
    x_next, v_next : numpy.ndarray, shaped like ``x``

    Raises
    ------
    ValueError
        See :func:`explicit_euler_step`.
    DivergenceError
        ``acceleration`` returned non-finite values.

    See Also
    --------
    course/02_integrators.ipynb

    Examples
    --------
    >>> x, v = velocity_verlet_step([1.0], [0.0], lambda x, v: -x, 0.1)
    >>> round(float(x[0]), 12), round(float(v[0]), 12)
    (0.995, -0.09975)
    """
    _check_callable(acceleration)
    dt = check_time_step(dt)
    x, v = _check_state(x, v)
    _warn_if_unstable("velocity_verlet", dt, omega, damping_ratio)
    v_half = v + 0.5 * dt * _accelerate(acceleration, x, v)
    x_next = x + dt * v_half
    v_next = v_half + 0.5 * dt * _accelerate(acceleration, x_next, v_half)
    return x_next, v_next


def velocity_verlet_as_printed_step(x, v, acceleration, dt, *, v_h):
    r"""The sheet's velocity Verlet *as printed*, with :math:`v(h)` in steps 1 and 4 (wrong on purpose).

    .. math::

        v(t+\tfrac12 h) = v(h) + a(t)\tfrac12 h, \qquad
        x(t+h) = x(t) + v(t+\tfrac12 h)\,h, \qquad
        v(t+h) = v(h) + a(t)\tfrac12 h + a(t+h)\tfrac12 h,

    where :math:`v(h)` is read literally as the velocity at time :math:`h`,
    a constant. The current velocity :math:`v(t)` is ignored, so the velocity
    never accumulates the accelerations of earlier steps and the method does
    not converge as :math:`h \to 0`. It exists only so that the chapter
    notebook can show the typo numerically; use :func:`velocity_verlet_step`.

    Parameters
    ----------
    x, v : array_like
        State; ``v`` is ignored, which is the point.
    acceleration : callable
        ``acceleration(x, v)``.
    dt : float
        Step :math:`h`.
    v_h : array_like
        The frozen velocity :math:`v(h)`, shaped like ``x``.

    Returns
    -------
    x_next, v_next : numpy.ndarray

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    velocity_verlet_step, course/02_integrators.ipynb

    Examples
    --------
    >>> x, v = velocity_verlet_as_printed_step([1.0], [5.0], lambda x, v: -x, 0.1, v_h=[0.0])
    >>> round(float(v[0]), 6)  # v(t) = 5 played no role
    -0.09975
    """
    _check_callable(acceleration)
    dt = check_time_step(dt)
    x, v = _check_state(x, v)
    v_h = check_array(v_h, "v_h", x.shape)
    a_t = _accelerate(acceleration, x, v)
    v_half = v_h + 0.5 * dt * a_t
    x_next = x + dt * v_half
    return x_next, v_half + 0.5 * dt * _accelerate(acceleration, x_next, v_half)


def rk4_step(x, v, acceleration, dt, *, omega=None, damping_ratio=0.0):
    r"""One classical fourth-order Runge–Kutta step on :math:`(x, v)`.

    With :math:`y = (x, v)` and :math:`f(y) = (v, a(x, v))`:

    .. math::

        k_1 = f(y),\ k_2 = f(y + \tfrac h2 k_1),\ k_3 = f(y + \tfrac h2 k_2),\
        k_4 = f(y + h k_3),\quad
        y(t+h) = y + \tfrac h6 (k_1 + 2k_2 + 2k_3 + k_4).

    Fourth order, not symplectic (energy slowly decays); stable on the
    oscillator for :math:`\omega h \le 2\sqrt 2`.

    Parameters
    ----------
    x, v : array_like, shape (...)
        Positions (m) and velocities (m/s).
    acceleration : callable
        ``acceleration(x, v) -> a`` shaped like ``x`` (m/s²).
    dt : float
        Step :math:`h > 0` (s).
    omega, damping_ratio : float, optional
        See :func:`explicit_euler_step`.

    Returns
    -------
    x_next, v_next : numpy.ndarray, shaped like ``x``

    Raises
    ------
    ValueError
        See :func:`explicit_euler_step`.
    DivergenceError
        ``acceleration`` returned non-finite values.

    See Also
    --------
    course/02_integrators.ipynb

    Examples
    --------
    >>> x, v = rk4_step([1.0], [0.0], lambda x, v: -x, 0.1)
    >>> bool(abs(x[0] - np.cos(0.1)) < 1e-7)
    True
    """
    _check_callable(acceleration)
    dt = check_time_step(dt)
    x, v = _check_state(x, v)
    _warn_if_unstable("rk4", dt, omega, damping_ratio)
    half = 0.5 * dt
    k1x, k1v = v, _accelerate(acceleration, x, v)
    k2x = v + half * k1v
    k2v = _accelerate(acceleration, x + half * k1x, k2x)
    k3x = v + half * k2v
    k3v = _accelerate(acceleration, x + half * k2x, k3x)
    k4x = v + dt * k3v
    k4v = _accelerate(acceleration, x + dt * k3x, k4x)
    sixth = dt / 6.0
    return (
        x + sixth * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
        v + sixth * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
    )


def _numerical_jacobians(acceleration, x, v):
    """Central-difference ∂a/∂x and ∂a/∂v as dense (N, N) matrices, N = x.size.

    One pair of evaluations per column (a loop over degrees of freedom: give an
    analytic ``jacobian`` for large systems).
    """
    n = x.size
    dadx = np.empty((n, n))
    dadv = np.empty((n, n))
    for k in range(n):
        for base, out, moves_x in ((x, dadx, True), (v, dadv, False)):
            flat = base.ravel()
            step = 1e-6 * max(1.0, abs(flat[k]))
            plus, minus = flat.copy(), flat.copy()
            plus[k] += step
            minus[k] -= step
            plus, minus = plus.reshape(x.shape), minus.reshape(x.shape)
            if moves_x:
                difference = _accelerate(acceleration, plus, v) - _accelerate(acceleration, minus, v)
            else:
                difference = _accelerate(acceleration, x, plus) - _accelerate(acceleration, x, minus)
            out[:, k] = difference.ravel() / (2.0 * step)
    return dadx, dadv


def _as_matrix(value, name, n):
    if scipy.sparse.issparse(value):
        if value.shape != (n, n):
            raise ValueError(f"Expected `{name}` to have shape ({n}, {n}), got {value.shape}")
        return scipy.sparse.csr_matrix(value, dtype=float)
    array = np.asarray(value, dtype=float)
    if array.shape != (n, n):
        raise ValueError(f"Expected `{name}` to have shape ({n}, {n}), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"Expected `{name}` to be finite")
    return array


def implicit_euler_step(x, v, acceleration, dt, *, jacobian=None, tol=1e-12, max_iter=50):
    r"""One implicit (backward) Euler step, solved by Newton's method.

    .. math::

        v(t+h) = v(t) + h\,a\big(x(t+h), v(t+h)\big), \qquad x(t+h) = x(t) + h\,v(t+h).

    With :math:`x(t+h) = x + h v'` the unknown is :math:`v'`, the root of
    :math:`R(v') = v' - v - h\,a(x + h v', v')`, whose Jacobian is

    .. math::

        \frac{\partial R}{\partial v'} = I - h\frac{\partial a}{\partial v}
            - h^2\frac{\partial a}{\partial x}

    (Baraff & Witkin's :math:`M - h\,\partial f/\partial v - h^2\,\partial f/\partial x`
    divided by the mass). For a linear (affine) acceleration the first Newton
    step is the exact solution of the linear system; the second residual
    evaluation only confirms it. Nonlinear steps use Newton with a
    backtracking line search (the step is halved until the residual drops). First order; unconditionally stable; on the
    undamped oscillator the energy shrinks by :math:`1/(1 + (\omega h)^2)` a step.

    Parameters
    ----------
    x, v : array_like, shape (...)
        Positions (m) and velocities (m/s).
    acceleration : callable
        ``acceleration(x, v) -> a`` shaped like ``x`` (m/s²).
    dt : float
        Step :math:`h > 0` (s).
    jacobian : callable, optional
        ``jacobian(x, v) -> (da_dx, da_dv)``, each an (N, N) dense array or
        SciPy sparse matrix with ``N = x.size`` (row-major flattening of ``x``).
        Without it both are taken by central differences (2N evaluations per
        column pair, so give it for large systems).
    tol : float, optional
        Newton stops when :math:`\|R\|_\infty \le tol\,(1 + \max(\|v'\|_\infty, \|h a\|_\infty))`.
    max_iter : int, optional
        Most Newton iterations.

    Returns
    -------
    x_next, v_next : numpy.ndarray, shaped like ``x``

    Raises
    ------
    ValueError
        See :func:`explicit_euler_step`; also a Jacobian of the wrong shape.
    DivergenceError
        Newton did not converge in ``max_iter`` iterations, or non-finite values.

    See Also
    --------
    course/02_integrators.ipynb

    Examples
    --------
    >>> x, v = implicit_euler_step([1.0], [0.0], lambda x, v: -x, 0.1)
    >>> round(float(v[0]), 12) == round(-0.1 / 1.01, 12)
    True
    """
    _check_callable(acceleration)
    dt = check_time_step(dt)
    tol = check_scalar(tol, "tol", low=0.0, low_inclusive=False)
    max_iter = check_scalar(max_iter, "max_iter", low=1, integer=True)
    if jacobian is not None and not callable(jacobian):
        raise TypeError(
            f"Expected `jacobian` to be a callable jacobian(x, v) or None, "
            f"got {type(jacobian).__name__}"
        )
    x, v = _check_state(x, v)
    n = x.size
    v_new = v.copy()
    def evaluate(v_trial):
        x_trial = x + dt * v_trial
        impulse = dt * _accelerate(acceleration, x_trial, v_trial)
        return x_trial, impulse, v_trial - v - impulse

    x_new, impulse, residual = evaluate(v_new)
    for iteration in range(max_iter + 1):  # Newton is sequential
        norm = np.max(np.abs(residual), initial=0.0)
        scale = 1.0 + max(np.max(np.abs(v_new), initial=0.0), np.max(np.abs(impulse), initial=0.0))
        if norm <= tol * scale:
            return x_new, v_new
        if iteration == max_iter:
            break
        if jacobian is None:
            dadx, dadv = _numerical_jacobians(acceleration, x_new, v_new)
        else:
            parts = jacobian(x_new, v_new)
            if not isinstance(parts, (tuple, list)) or len(parts) != 2:
                raise ValueError("Expected `jacobian(x, v)` to return a pair (da_dx, da_dv)")
            dadx = _as_matrix(parts[0], "jacobian(x, v)[0]", n)
            dadv = _as_matrix(parts[1], "jacobian(x, v)[1]", n)
        if scipy.sparse.issparse(dadx) or scipy.sparse.issparse(dadv):
            system = scipy.sparse.identity(n, format="csr") - dt * scipy.sparse.csr_matrix(dadv) \
                - dt * dt * scipy.sparse.csr_matrix(dadx)
            delta = scipy.sparse.linalg.spsolve(system.tocsc(), residual.ravel())
        else:
            system = np.eye(n) - dt * dadv - dt * dt * dadx
            try:
                delta = scipy.linalg.solve(system, residual.ravel())
            except np.linalg.LinAlgError as exc:
                raise DivergenceError(
                    f"implicit Euler: singular Newton system at iteration {iteration}"
                ) from exc
        delta = np.asarray(delta).reshape(x.shape)
        if not np.all(np.isfinite(delta)):
            raise DivergenceError(f"implicit Euler: non-finite Newton step at iteration {iteration}")
        # backtracking line search: halve the Newton step until the residual decreases
        # (the full step is taken at once for linear systems and near the solution)
        fraction = 1.0
        for _ in range(30):
            trial = v_new - fraction * delta
            try:
                x_trial, impulse_trial, residual_trial = evaluate(trial)
            except DivergenceError:
                fraction *= 0.5
                continue
            if np.max(np.abs(residual_trial), initial=0.0) < norm:
                break
            fraction *= 0.5
        else:
            raise DivergenceError(
                f"implicit Euler: Newton did not converge (line search failed at iteration "
                f"{iteration}, residual {norm:.3g})"
            )
        v_new, x_new, impulse, residual = trial, x_trial, impulse_trial, residual_trial
    raise DivergenceError(
        f"implicit Euler: Newton did not converge in {max_iter} iterations "
        f"(residual {np.max(np.abs(residual)):.3g})"
    )


STEPS = {
    "explicit_euler": explicit_euler_step,
    "symplectic_euler": symplectic_euler_step,
    "velocity_verlet": velocity_verlet_step,
    "rk4": rk4_step,
    "implicit_euler": implicit_euler_step,
}
"""The five step functions by name, in the order of the chapter."""


# --------------------------------------------------------------------------- driver
def integrate(step, x0, v0, acceleration, dt, n_steps, *, max_abs=None, progress=False,
              **step_kwargs):
    r"""Run ``step`` for ``n_steps`` steps and return every state, the first included.

    .. math::

        (x_{k+1}, v_{k+1}) = \mathrm{step}(x_k, v_k, a, h), \qquad k = 0, \dots, n-1.

    Parameters
    ----------
    step : callable
        One of the step functions (or any with the same signature).
    x0, v0 : array_like, shape (...)
        Initial positions (m) and velocities (m/s).
    acceleration : callable
        ``acceleration(x, v) -> a`` shaped like ``x`` (m/s²).
    dt : float
        Step :math:`h > 0` (s).
    n_steps : int
        Number of steps (>= 0).
    max_abs : float, optional
        Also stop when any |x| or |v| exceeds this (a blow-up caught early).
    progress : bool, optional
        Show a ``tqdm.auto`` progress bar (for long runs).
    **step_kwargs
        Passed to ``step`` (e.g. ``omega=``, ``jacobian=``).

    Returns
    -------
    xs, vs : numpy.ndarray, shape (n_steps + 1, *x0.shape)
        ``xs[0] == x0`` and ``xs[k]`` the state after ``k`` steps.

    Raises
    ------
    ValueError
        Bad ``dt``, ``n_steps`` or states (before anything is simulated).
    DivergenceError
        The simulation blew up: the message says at which step and whether
        ``x``, ``v`` or ``acceleration`` stopped being finite (or exceeded
        ``max_abs``).

    See Also
    --------
    course/02_integrators.ipynb

    Examples
    --------
    >>> xs, vs = integrate(velocity_verlet_step, [1.0], [0.0], lambda x, v: -x, 0.01, 628)
    >>> xs.shape, bool(abs(xs[-1, 0] - np.cos(6.28)) < 1e-4)
    ((629, 1), True)
    """
    if not callable(step):
        raise TypeError(f"Expected `step` to be a step function, got {type(step).__name__}")
    _check_callable(acceleration)
    dt = check_time_step(dt)
    n_steps = check_scalar(n_steps, "n_steps", low=0, integer=True)
    if max_abs is not None:
        max_abs = check_scalar(max_abs, "max_abs", low=0.0, low_inclusive=False)
    x, v = _check_state(x0, v0, "x0", "v0")
    xs = np.empty((n_steps + 1,) + x.shape)
    vs = np.empty((n_steps + 1,) + x.shape)
    xs[0], vs[0] = x, v
    with np.errstate(over="ignore", invalid="ignore"):
        # time stepping is sequential
        for k in progress_range(n_steps, progress, desc=getattr(step, "__name__", "integrate")):
            try:
                x, v = step(x, v, acceleration, dt, **step_kwargs)
            except DivergenceError as exc:
                raise DivergenceError(f"step {k + 1} of {n_steps} (t = {(k + 1) * dt:g} s): {exc}",
                                      step=k + 1, quantity=exc.quantity) from exc
            for name, value in (("x", x), ("v", v)):
                value = np.asarray(value)
                if value.shape != xs.shape[1:]:
                    raise ValueError(
                        f"Expected `step` to return arrays of shape {xs.shape[1:]}, "
                        f"got {name} of shape {value.shape}"
                    )
                if not np.all(np.isfinite(value)):
                    raise DivergenceError(
                        f"step {k + 1} of {n_steps} (t = {(k + 1) * dt:g} s): "
                        f"{name} became non-finite (the simulation diverged)", step=k + 1, quantity=name
                    )
                if max_abs is not None and np.max(np.abs(value), initial=0.0) > max_abs:
                    raise DivergenceError(
                        f"step {k + 1} of {n_steps} (t = {(k + 1) * dt:g} s): "
                        f"|{name}| = {np.max(np.abs(value)):.3g} exceeded max_abs = {max_abs:g}",
                        step=k + 1, quantity=name,
                    )
            xs[k + 1], vs[k + 1] = x, v
    return xs, vs


def convergence_order(step, x0, v0, acceleration, t_end, n_steps, x_ref, v_ref, **step_kwargs):
    r"""Measured order of accuracy by step halving.

    The global error at ``t_end`` with :math:`n` steps of :math:`h = t_{end}/n`
    is :math:`e(h) = \max(\|x_n - x_{ref}\|_\infty, \|v_n - v_{ref}\|_\infty)`;
    for a method of order :math:`p`, :math:`e(h) \approx C h^p` and

    .. math::

        p \approx \log_2 \frac{e(h)}{e(h/2)}.

    Parameters
    ----------
    step : callable
        A step function.
    x0, v0 : array_like
        Initial state.
    acceleration : callable
        ``acceleration(x, v)``.
    t_end : float
        Final time (s).
    n_steps : sequence of int
        Increasing step counts, each double the previous (e.g. ``[100, 200, 400]``).
    x_ref, v_ref : array_like
        Accurate reference state at ``t_end`` (e.g. from ``scipy.integrate.solve_ivp``).
    **step_kwargs
        Passed to ``step``.

    Returns
    -------
    errors : numpy.ndarray, shape (len(n_steps),)
        :math:`e(h)` for each step count.
    orders : numpy.ndarray, shape (len(n_steps) - 1,)
        :math:`\log_2(e_k / e_{k+1})`.

    Raises
    ------
    ValueError
        If ``n_steps`` is not a sequence of at least two positive integers, or
        ``x_ref``/``v_ref`` are not shaped like ``x0``.

    See Also
    --------
    course/02_integrators.ipynb

    Examples
    --------
    >>> x0, v0 = np.array([1.0]), np.array([0.0])
    >>> xr, vr = np.cos([1.0]), -np.sin([1.0])
    >>> errors, orders = convergence_order(rk4_step, x0, v0, lambda x, v: -x, 1.0,
    ...                                    [10, 20, 40], xr, vr)
    >>> bool(np.all(np.abs(orders - 4) < 0.2))
    True
    """
    t_end = check_scalar(t_end, "t_end", low=0.0, low_inclusive=False)
    counts = [check_scalar(n, "n_steps", low=1, integer=True)
              for n in check_array(n_steps, "n_steps", (None,), dtype=None).tolist()]
    if len(counts) < 2:
        raise ValueError(f"Expected `n_steps` to hold at least two step counts, got {len(counts)}")
    x0, v0 = _check_state(x0, v0, "x0", "v0")
    x_ref = check_array(x_ref, "x_ref", x0.shape)
    v_ref = check_array(v_ref, "v_ref", x0.shape)
    errors = np.empty(len(counts))
    for i, n in enumerate(counts):
        xs, vs = integrate(step, x0, v0, acceleration, t_end / n, n, **step_kwargs)
        errors[i] = max(np.max(np.abs(xs[-1] - x_ref)), np.max(np.abs(vs[-1] - v_ref)))
    ratios = np.asarray(counts[1:], dtype=float) / np.asarray(counts[:-1], dtype=float)
    orders = np.log(errors[:-1] / errors[1:]) / np.log(ratios)
    return errors, orders
