"""Tests for animlib.integrators: exact laws on the harmonic oscillator, orders of accuracy
against SciPy's DOP853, stability limits, the implicit solver, and bad input."""

import warnings

import numpy as np
import pytest
import scipy.sparse
from scipy.integrate import solve_ivp

from animlib import integrators as it
from animlib.errors import DivergenceError, StabilityWarning
from animlib.testing import assert_array_close

STEP_ORDERS = [
    (it.explicit_euler_step, 1),
    (it.symplectic_euler_step, 1),
    (it.velocity_verlet_step, 2),
    (it.rk4_step, 4),
    (it.implicit_euler_step, 1),
]


def oscillator(x, v):
    """Harmonic oscillator with omega = 1."""
    return -x


def energy(xs, vs, omega=1.0):
    """Energy of a unit-mass oscillator, summed over trailing axes."""
    axes = tuple(range(1, xs.ndim))
    with np.errstate(over="ignore", invalid="ignore"):
        return 0.5 * np.sum(vs**2, axis=axes) + 0.5 * omega**2 * np.sum(xs**2, axis=axes)


def pendulum(x, v):
    """Pendulum theta'' = -sin(theta) (g / L = 1)."""
    return -np.sin(x)


def kepler(x, v):
    """Kepler problem with GM = 1, x of shape (2,)."""
    return -x / np.linalg.norm(x) ** 3


def reference(acceleration, x0, v0, t_end):
    """DOP853 solution at t_end with rtol 1e-12."""
    n = np.size(x0)

    def rhs(t, y):
        return np.concatenate([y[n:], acceleration(y[:n].reshape(np.shape(x0)), y[n:]).ravel()])

    sol = solve_ivp(rhs, (0.0, t_end), np.concatenate([np.ravel(x0), np.ravel(v0)]),
                    method="DOP853", rtol=1e-12, atol=1e-12)
    return sol.y[:n, -1].reshape(np.shape(x0)), sol.y[n:, -1].reshape(np.shape(x0))


# ----------------------------------------------------------------------- exact laws
@pytest.mark.parametrize("h", [0.1, 0.3, 0.7])
def test_verlet_max_energy_error_from_rest_is_omega_h_squared_over_4(h):
    """Velocity Verlet from rest: the largest relative energy error is (omega h)^2 / 4."""
    rng = np.random.default_rng(0)
    x0 = rng.uniform(0.5, 2.0, size=(1,))
    n = int(round(200 * 2 * np.pi / h)) + 7  # many periods so the extremum is sampled closely
    xs, vs = it.integrate(it.velocity_verlet_step, x0, np.zeros(1), oscillator, h, n)
    e = energy(xs, vs)
    rel = np.max(np.abs(e - e[0])) / e[0]
    assert rel == pytest.approx(h**2 / 4, rel=1e-3)


def test_verlet_max_energy_error_from_full_speed():
    """Verlet started at x = 0 at full speed: the error is (h^2/4) / (1 - h^2/4)."""
    rng = np.random.default_rng(1)
    h = 0.5
    v0 = rng.uniform(0.5, 2.0, size=(1,))
    xs, vs = it.integrate(it.velocity_verlet_step, np.zeros(1), v0, oscillator, h, 3000)
    e = energy(xs, vs)
    rel = np.max(np.abs(e - e[0])) / e[0]
    assert rel == pytest.approx((h**2 / 4) / (1 - h**2 / 4), rel=1e-3)


@pytest.mark.parametrize("step", [it.velocity_verlet_step, it.symplectic_euler_step])
def test_symplectic_methods_diverge_above_omega_h_2_and_stay_bounded_below(step):
    """Verlet and symplectic Euler stay bounded at omega h = 1.99 and blow up at 2.01."""
    rng = np.random.default_rng(2)
    x0 = rng.normal(size=(5, 3))
    v0 = rng.normal(size=(5, 3))
    xs, vs = it.integrate(step, x0, v0, oscillator, 1.99, 2000)
    e = energy(xs, vs)
    assert np.max(e) < 200 * e[0]
    xs, vs = it.integrate(step, x0, v0, oscillator, 2.01, 2000)
    e = energy(xs, vs)
    assert e[-1] > 1e10 * e[0]


def test_explicit_euler_multiplies_energy_by_one_plus_h_squared():
    """Explicit Euler: E_{k+1} = (1 + (omega h)^2) E_k at every step, for any omega."""
    rng = np.random.default_rng(3)
    omega, h = 3.0, 0.05
    x0, v0 = rng.normal(size=(4, 2)), rng.normal(size=(4, 2))
    xs, vs = it.integrate(it.explicit_euler_step, x0, v0, lambda x, v: -omega**2 * x, h, 50)
    e = energy(xs, vs, omega)
    assert_array_close(e[1:] / e[:-1], np.full(50, 1 + (omega * h) ** 2), rtol=1e-12)


def test_implicit_euler_divides_energy_by_one_plus_h_squared():
    """Backward Euler: E_{k+1} = E_k / (1 + (omega h)^2) at every step."""
    rng = np.random.default_rng(4)
    omega, h = 2.0, 0.3
    x0, v0 = rng.normal(size=(3, 2)), rng.normal(size=(3, 2))
    xs, vs = it.integrate(it.implicit_euler_step, x0, v0, lambda x, v: -omega**2 * x, h, 20)
    e = energy(xs, vs, omega)
    assert_array_close(e[1:] / e[:-1], np.full(20, 1 / (1 + (omega * h) ** 2)), rtol=1e-9)


def test_rk4_stability_limit_is_2_sqrt_2():
    """RK4 on the oscillator is stable just below omega h = 2 sqrt 2 and unstable just above."""
    rng = np.random.default_rng(5)
    x0, v0 = rng.normal(size=(1,)), rng.normal(size=(1,))
    limit = it.critical_time_step("rk4", 1.0)
    assert limit == pytest.approx(2 * np.sqrt(2))
    xs, vs = it.integrate(it.rk4_step, x0, v0, oscillator, 0.99 * limit, 500)
    assert energy(xs, vs)[-1] <= energy(xs, vs)[0]
    xs, vs = it.integrate(it.rk4_step, x0, v0, oscillator, 1.01 * limit, 3000)
    assert energy(xs, vs)[-1] > 10 * energy(xs, vs)[0]


# ----------------------------------------------------------------------- orders of accuracy
@pytest.mark.parametrize("step,order", STEP_ORDERS, ids=lambda s: getattr(s, "__name__", str(s)))
def test_order_of_accuracy_on_a_pendulum(step, order):
    """Step halving against DOP853 on a pendulum gives orders 1, 1, 2, 4, 1."""
    rng = np.random.default_rng(6)
    x0 = rng.uniform(0.5, 1.5, size=(1,))
    v0 = rng.uniform(-0.5, 0.5, size=(1,))
    t_end = 2.0
    x_ref, v_ref = reference(pendulum, x0, v0, t_end)
    counts = [50, 100] if order == 4 else [800, 1600]
    _, orders = it.convergence_order(step, x0, v0, pendulum, t_end, counts, x_ref, v_ref)
    assert orders[0] == pytest.approx(order, abs=0.1)


@pytest.mark.parametrize("step,order", STEP_ORDERS, ids=lambda s: getattr(s, "__name__", str(s)))
def test_order_of_accuracy_on_a_kepler_orbit(step, order):
    """Step halving against DOP853 on an eccentric Kepler orbit gives orders 1, 1, 2, 4, 1."""
    rng = np.random.default_rng(7)
    e = rng.uniform(0.3, 0.5)
    x0 = np.array([1 - e, 0.0])
    v0 = np.array([0.0, np.sqrt((1 + e) / (1 - e))])
    t_end = 1.5
    x_ref, v_ref = reference(kepler, x0, v0, t_end)
    counts = [100, 200] if order == 4 else [1000, 2000]
    _, orders = it.convergence_order(step, x0, v0, kepler, t_end, counts, x_ref, v_ref)
    assert orders[0] == pytest.approx(order, abs=0.1)


# ----------------------------------------------------------------------- implicit solver
def test_implicit_euler_with_analytic_sparse_jacobian_matches_numerical():
    """A sparse analytic Jacobian and the numerical one give the same implicit step."""
    rng = np.random.default_rng(8)
    n = 6
    x, v = rng.normal(size=(n, 1)), rng.normal(size=(n, 1))
    k, c = 40.0, 0.5

    def chain(x, v):  # a damped spring chain with a cubic spring: nonlinear
        xf = x[:, 0]
        a = -k * (2 * xf - np.roll(xf, 1) - np.roll(xf, -1)) - c * v[:, 0] - xf**3
        return a[:, None]

    def jacobian(x, v):
        lap = scipy.sparse.diags([2.0] * n) - scipy.sparse.diags([1.0] * (n - 1), 1) \
            - scipy.sparse.diags([1.0] * (n - 1), -1)
        lap = lap.tolil()
        lap[0, n - 1] = lap[n - 1, 0] = -1.0
        dadx = -k * lap.tocsr() - scipy.sparse.diags(3 * x[:, 0] ** 2)
        return dadx, -c * scipy.sparse.identity(n)

    x1, v1 = it.implicit_euler_step(x, v, chain, 0.1, jacobian=jacobian)
    x2, v2 = it.implicit_euler_step(x, v, chain, 0.1)
    assert_array_close(x1, x2, rtol=1e-9, atol=1e-11)
    assert_array_close(v1, v2, rtol=1e-9, atol=1e-11)
    # the result solves the backward Euler equations
    assert_array_close(v1, v + 0.1 * chain(x1, v1), rtol=1e-10, atol=1e-11)
    assert_array_close(x1, x + 0.1 * v1, rtol=1e-12, atol=1e-14)


def test_implicit_euler_linear_system_solved_in_one_newton_step():
    """For a linear acceleration the step equals the direct solve of (I - h C - h^2 K) v' = v + h K x."""
    rng = np.random.default_rng(9)
    n = 4
    stiffness = rng.normal(size=(n, n))
    stiffness = -(stiffness @ stiffness.T) - np.eye(n)
    damping = -0.3 * np.eye(n)
    x, v = rng.normal(size=n), rng.normal(size=n)
    h = 0.7
    calls = []

    def linear(x, v):
        calls.append(1)
        return stiffness @ x + damping @ v

    x1, v1 = it.implicit_euler_step(x, v, linear, h, jacobian=lambda x, v: (stiffness, damping))
    direct = np.linalg.solve(np.eye(n) - h * damping - h * h * stiffness, v + h * stiffness @ x)
    assert_array_close(v1, direct, rtol=1e-10)
    assert len(calls) == 2  # one residual, one Newton solve, one confirming residual


def test_steps_work_on_any_shape_and_batch_equals_loop():
    """An (n, d) batch of independent oscillators equals stepping each one alone."""
    rng = np.random.default_rng(10)
    x, v = rng.normal(size=(7, 3)), rng.normal(size=(7, 3))
    for step, _ in STEP_ORDERS:
        xb, vb = step(x, v, pendulum, 0.05)
        for i in range(7):
            xi, vi = step(x[i], v[i], pendulum, 0.05)
            assert_array_close(xb[i], xi, rtol=1e-8, atol=1e-10)
            assert_array_close(vb[i], vi, rtol=1e-8, atol=1e-10)


def test_steps_do_not_mutate_inputs():
    """No step modifies x or v in place."""
    rng = np.random.default_rng(11)
    x, v = rng.normal(size=(3, 2)), rng.normal(size=(3, 2))
    x_copy, v_copy = x.copy(), v.copy()
    for step, _ in STEP_ORDERS:
        step(x, v, pendulum, 0.1)
        assert np.array_equal(x, x_copy) and np.array_equal(v, v_copy)


def test_integrate_returns_every_state_including_the_first():
    """integrate returns (n_steps + 1, *shape) arrays that repeat the step function."""
    rng = np.random.default_rng(12)
    x0, v0 = rng.normal(size=(2, 3)), rng.normal(size=(2, 3))
    xs, vs = it.integrate(it.rk4_step, x0, v0, pendulum, 0.1, 5)
    assert xs.shape == vs.shape == (6, 2, 3)
    assert_array_close(xs[0], x0)
    x, v = x0, v0
    for k in range(5):
        x, v = it.rk4_step(x, v, pendulum, 0.1)
    assert_array_close(xs[-1], x, rtol=1e-14)
    assert_array_close(vs[-1], v, rtol=1e-14)


# ----------------------------------------------------------------------- bad input
@pytest.mark.parametrize("dt", [0.0, -0.1, np.inf, np.nan])
def test_bad_time_step_raises(dt):
    """A non-positive or non-finite dt raises a ValueError naming dt."""
    rng = np.random.default_rng(13)
    x = rng.normal(size=3)
    for step, _ in STEP_ORDERS:
        with pytest.raises(ValueError, match="`dt`"):
            step(x, x, oscillator, dt)
    with pytest.raises(ValueError, match="`dt`"):
        it.integrate(it.rk4_step, x, x, oscillator, dt, 10)


def test_non_finite_state_and_wrong_shapes_raise():
    """Non-finite x or v, mismatched v, and a wrong-shaped acceleration raise clear errors."""
    rng = np.random.default_rng(14)
    x = rng.normal(size=(4, 3))
    bad = x.copy()
    bad[1, 2] = np.nan
    for step, _ in STEP_ORDERS:
        with pytest.raises(ValueError, match="`x` to be finite"):
            step(bad, x, oscillator, 0.1)
        with pytest.raises(ValueError, match="`v` to be finite"):
            step(x, bad, oscillator, 0.1)
        with pytest.raises(ValueError, match="`v` to have the shape of `x`"):
            step(x, x[:, :2], oscillator, 0.1)
        with pytest.raises(ValueError, match=r"acceleration\(x, v\)` to return an array of shape \(4, 3\)"):
            step(x, x, lambda x, v: x[:, 0], 0.1)
        with pytest.raises(TypeError, match="`acceleration`"):
            step(x, x, "gravity", 0.1)


def test_blow_up_stops_with_step_and_quantity():
    """A diverging run raises DivergenceError naming the step and the quantity."""
    rng = np.random.default_rng(15)
    x0 = rng.normal(size=(2,))
    with pytest.raises(DivergenceError, match=r"step \d+ of 100000 .*x became non-finite|step \d+ of 100000 .*acceleration"):
        it.integrate(it.explicit_euler_step, x0, x0, lambda x, v: -(x**3) * 1e3, 0.1, 100000)
    with pytest.raises(DivergenceError, match=r"step \d+ of 5000 .*\|x\| = .* exceeded max_abs"):
        it.integrate(it.velocity_verlet_step, x0, x0, oscillator, 2.5, 5000, max_abs=1e6)


def test_stability_warning_with_known_omega():
    """Passing omega warns above the critical step and stays silent below it."""
    rng = np.random.default_rng(16)
    x = rng.normal(size=3)
    omega = 50.0
    with pytest.warns(StabilityWarning, match=r"h_c=0.04"):
        it.velocity_verlet_step(x, x, lambda x, v: -omega**2 * x, 0.05, omega=omega)
    with pytest.warns(StabilityWarning, match=r"h_c=0 "):
        it.explicit_euler_step(x, x, lambda x, v: -omega**2 * x, 1e-4, omega=omega)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        it.symplectic_euler_step(x, x, lambda x, v: -omega**2 * x, 0.039, omega=omega)
        it.implicit_euler_step(x, x, lambda x, v: -omega**2 * x, 10.0)


def test_critical_time_step_explicit_euler_damped_matches_eigenvalues():
    """Explicit Euler's damped limit 2 zeta / omega puts |1 + h lambda| exactly at 1."""
    rng = np.random.default_rng(17)
    for _ in range(5):
        omega, zeta = rng.uniform(0.5, 5), rng.uniform(0.05, 2.0)
        h = it.critical_time_step("explicit_euler", omega, zeta)
        lam = np.roots([1.0, 2 * zeta * omega, omega**2])
        assert np.max(np.abs(1 + h * lam)) == pytest.approx(1.0, rel=1e-9)
    with pytest.raises(ValueError, match="`omega`"):
        it.critical_time_step("rk4", -1.0)
    with pytest.raises(ValueError, match="`method`"):
        it.critical_time_step("leapfrog", 1.0)


def test_implicit_euler_reports_newton_failure():
    """A Newton iteration that cannot converge raises DivergenceError, not NaNs."""
    rng = np.random.default_rng(18)
    x = rng.uniform(1, 2, size=1)
    with pytest.raises(DivergenceError, match="Newton did not converge"):
        it.implicit_euler_step(x, x, lambda x, v: np.sign(x + 0.1 * v) * 10.0 + 1e3 * np.sin(50 * x),
                               1.0, max_iter=3)


def test_the_sheets_printed_verlet_does_not_converge():
    """With v(h) read literally the error does not shrink with h; with v(t) it falls as h^2."""
    rng = np.random.default_rng(19)
    x0, v0 = rng.uniform(0.5, 1.5, size=1), rng.uniform(-0.5, 0.5, size=1)
    t_end = 3.0
    x_ref, v_ref = reference(oscillator, x0, v0, t_end)
    errors = []
    for n in (300, 600, 1200):
        h = t_end / n
        _, v_h = it.velocity_verlet_step(x0, v0, oscillator, h)  # the velocity at time h
        xs, _ = it.integrate(it.velocity_verlet_as_printed_step, x0, v0, oscillator, h, n, v_h=v_h)
        errors.append(abs(xs[-1, 0] - x_ref[0]))
    assert min(errors) > 0.1 and errors[-1] > 0.5 * errors[0]
    _, orders = it.convergence_order(it.velocity_verlet_step, x0, v0, oscillator, t_end,
                                     [300, 600], x_ref, v_ref)
    assert orders[0] == pytest.approx(2, abs=0.05)


def test_integrate_and_convergence_order_name_x0_and_v0():
    """A NaN initial state is refused naming the public argument `x0` / `v0`, not an internal name."""
    accel = lambda x, v: -x  # noqa: E731
    with pytest.raises(ValueError, match="`x0`"):
        it.integrate(it.symplectic_euler_step, [np.nan], [0.0], accel, 0.1, 3)
    with pytest.raises(ValueError, match="`v0`"):
        it.integrate(it.symplectic_euler_step, [1.0], [np.inf], accel, 0.1, 3)
    with pytest.raises(ValueError, match="`v0`"):
        it.convergence_order(it.rk4_step, [1.0], [np.nan], accel, 1.0, [10, 20], [0.5], [0.0])
    with pytest.raises((TypeError, ValueError), match="`n_steps`"):
        it.convergence_order(it.rk4_step, [1.0], [0.0], accel, 1.0, None, [0.5], [0.0])
