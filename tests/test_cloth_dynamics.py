"""animlib.cloth time stepping: stability limits, implicit solver, energy, Provot, Choi-Ko, collisions."""

import dataclasses
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from animlib import cloth
from animlib.errors import ConvergenceWarning, DivergenceError, StabilityWarning
from animlib.testing import assert_array_close


def _single_spring(mass, stiffness, damping=0.0, method="symplectic"):
    rest = np.array([[0.0, 0, 0], [0, 0, -1.0]])
    return cloth.make_params(rest, [[0, 1]], mass=mass, stiffness=stiffness, damping=damping,
                             pinned=[0], gravity=[0, 0, 0], method=method)


def _spring_amplitude_after(params, dt, n_steps, stepper):
    """Largest stretch reached over n_steps from a 10 micrometre initial stretch."""
    state = cloth.State(np.array([[0.0, 0, 0], [0, 0, -1.00001]]), np.zeros((2, 3)))
    peak = 0.0
    for _ in range(n_steps):
        state = stepper(state, params, dt, warn=False)
        peak = max(peak, abs(np.linalg.norm(state.positions[1]) - 1.0))
    return peak


def test_single_spring_bisection_finds_two_sqrt_m_over_k():
    """Bisection on symplectic Euler finds 2 sqrt(M/K), below Provot's pi sqrt(M/K)."""
    rng = np.random.default_rng(20)
    M, K = rng.uniform(0.5, 2.0), rng.uniform(50, 200)
    params = _single_spring(M, K)

    def stable(h):
        try:
            return _spring_amplitude_after(params, h, 2000, cloth.symplectic_step) < 1e-2  # growth < 1000
        except DivergenceError:
            return False

    h_star = cloth.find_largest_stable_step(stable, 0.1 * np.sqrt(M / K), 3.0 * np.sqrt(M / K), rtol=1e-3)
    exact = cloth.single_spring_critical_step(M, K)
    assert abs(h_star - exact) < 2e-3 * exact
    assert cloth.provot_critical_step(M, K) > 1.5 * exact
    assert np.isclose(cloth.critical_time_step("symplectic", params), exact, rtol=1e-9)


def test_explicit_euler_multiplies_spring_energy_by_one_plus_omega_h_squared():
    """Plain explicit Euler on an undamped spring gains energy by exactly 1 + (omega h)^2 per step."""
    rng = np.random.default_rng(21)
    M, K = rng.uniform(0.5, 2.0), rng.uniform(50, 200)
    params = _single_spring(M, K)
    h = 0.01 * np.sqrt(M / K)  # far below any "limit": still unstable
    state = cloth.State(np.array([[0.0, 0, 0], [0, 0, -1.01]]), np.zeros((2, 3)))
    energies = []
    for _ in range(20):
        energies.append(cloth.total_energy(state, params)["total"])
        state = cloth.explicit_step(state, params, h, warn=False)
    ratios = np.array(energies[1:]) / np.array(energies[:-1])
    assert_array_close(ratios, np.full(19, 1 + (h * np.sqrt(K / M)) ** 2), rtol=1e-9)


@pytest.mark.parametrize("damping", [2.0, 40.0])
def test_damped_single_spring_limits_match_bisection(damping):
    """With damping, bisection finds the computed explicit and symplectic limits (under- and overdamped)."""
    rng = np.random.default_rng(36)
    M, K = rng.uniform(0.5, 2.0), rng.uniform(50, 200)
    for method, stepper in (("explicit", cloth.explicit_step), ("symplectic", cloth.symplectic_step)):
        params = _single_spring(M, K, damping=damping)

        def stable(h, n=1000):
            """The stretch neither grows 100-fold nor grows from the first to the last tenth of the run."""
            state = cloth.State(np.array([[0.0, 0, 0], [0, 0, -1.00001]]), np.zeros((2, 3)))
            stretch = np.empty(n)
            for k in range(n):
                try:
                    state = stepper(state, params, h, warn=False)
                except DivergenceError:
                    return False
                stretch[k] = abs(np.linalg.norm(state.positions[1]) - 1.0)
            return stretch.max() < 1e-3 and stretch[-n // 10:].max() <= 1.2 * stretch[: n // 10].max()

        limit = cloth.critical_time_step(method, params)
        found = cloth.find_largest_stable_step(stable, 0.5 * limit, 1.5 * limit, rtol=5e-3)
        assert abs(found - limit) < 0.03 * limit, method


def test_cloth_symplectic_limit_is_the_computed_critical_step():
    """A cloth under symplectic Euler is stable at 0.9 h_crit and blows up at 1.3 h_crit."""
    rng = np.random.default_rng(22)
    state, params = cloth.build_grid_cloth((6, 6), stiffness=(200, 200, 20), damping=0.0,
                                           gravity=[0, 0, 0], pinned="top_corners")
    h_crit = cloth.critical_time_step("symplectic", params)
    kick = cloth.State(state.positions + 1e-4 * rng.normal(size=state.positions.shape) * (params.inv_mass > 0)[:, None],
                       state.velocities)
    x0 = kick.positions

    def growth(h, n=3000):
        s = kick
        for _ in range(n):
            s = cloth.symplectic_step(s, params, h, warn=False)
        return np.abs(s.positions - state.positions).max() / np.abs(x0 - state.positions).max()

    assert growth(0.9 * h_crit) < 20
    with pytest.raises(DivergenceError):
        params_big = dataclasses.replace(params, max_speed=1.0)
        s = kick
        for _ in range(3000):
            s = cloth.symplectic_step(s, params_big, 1.3 * h_crit, warn=False)


def test_explicit_step_above_limit_warns_with_the_critical_step():
    """An explicit step above the limit warns and the message states the computed critical step."""
    rng = np.random.default_rng(23)
    state, params = cloth.build_grid_cloth((4, 4), stiffness=rng.uniform(500, 1000), damping=0.0)
    h_crit = cloth.critical_time_step("symplectic", params)
    with pytest.warns(StabilityWarning, match=f"critical step {h_crit:.4g} s"):
        cloth.symplectic_step(state, params, 2 * h_crit)
    with pytest.warns(StabilityWarning, match="unstable for every step"):
        cloth.explicit_step(state, params, 0.5 * h_crit)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cloth.symplectic_step(state, params, 0.5 * h_crit)


def test_blow_up_stops_with_the_step_and_quantity():
    """A diverging run raises DivergenceError naming the step number and the quantity."""
    rng = np.random.default_rng(24)
    state, params = cloth.build_grid_cloth((5, 5), stiffness=1e4, pinned="top_corners", method="symplectic")
    h = 5 * cloth.critical_time_step("symplectic", params)
    state = cloth.State(state.positions + 1e-3 * rng.normal(size=state.positions.shape), state.velocities)
    with pytest.warns(StabilityWarning):
        with pytest.raises(DivergenceError, match=r"step \d+ of 10000 .*`velocities`") as info:
            cloth.simulate(cloth.step, state, params, h, 10_000).states
    assert 1 < info.value.step < 10_000 and info.value.quantity == "velocities"


def test_implicit_is_stable_at_a_frame_step_where_explicit_explodes():
    """At h = 1/30 and k = 1e4 N/m, symplectic Euler diverges while Baraff-Witkin stays bounded."""
    rng = np.random.default_rng(25)
    state, params = cloth.build_grid_cloth((10, 10), stiffness=(1e4, 1e4, 1e3), damping=(1, 1, 0.1),
                                           pinned="top_corners")
    h = 1 / 30
    assert h > 100 * cloth.critical_time_step("symplectic", params)
    state = cloth.State(state.positions + 1e-4 * rng.normal(size=state.positions.shape), state.velocities)
    with pytest.raises(DivergenceError):
        s = state
        for _ in range(50):
            s = cloth.symplectic_step(s, params, h, warn=False)
    states = cloth.simulate(cloth.implicit_step, state, params, h, 60).states
    final = states[-1]
    assert np.isfinite(final.positions).all()
    assert np.abs(cloth.strains(final.positions, params)).max() < 0.2
    assert np.abs(final.positions - state.positions).max() < 1.5  # hangs within its own size


def test_filtered_pcg_matches_a_direct_solve_on_the_free_dofs():
    """The filtered PCG equals spsolve on the free block and keeps the constrained entries at z."""
    rng = np.random.default_rng(26)
    n = 60
    R = sp.random(n, n, density=0.1, random_state=np.random.RandomState(26))
    A = (R @ R.T + sp.eye(n) * 0.5).tocsr()
    b = rng.normal(size=n)
    free = rng.uniform(size=n) > 0.2
    z = rng.normal(size=n)
    Aff = A[free][:, free]
    rhs = b[free] - A[free][:, ~free] @ z[~free]
    direct = spla.spsolve(Aff.tocsc(), rhs)
    blocks = np.stack([A[3 * k:3 * k + 3, 3 * k:3 * k + 3].toarray() for k in range(n // 3)])
    for block_diagonal in (None, blocks):
        dv, _ = cloth.filtered_pcg(A, b, free, z=z, tol=1e-12, max_iter=1000, block_diagonal=block_diagonal)
        assert_array_close(dv[free], direct, rtol=1e-8, atol=1e-10)
        assert_array_close(dv[~free], z[~free], atol=0)


def test_implicit_system_is_the_baraff_witkin_matrix():
    """Assembled A and b equal M - h df/dv - h^2 df/dx and h (f + h df/dx v) from finite-difference Jacobians."""
    rng = np.random.default_rng(27)
    state, params = cloth.build_grid_cloth((3, 4), stiffness=(80, 60, 10), damping=(0.5, 0.3, 0.1), drag=0.2)
    x = 1.1 * state.positions + 0.01 * rng.normal(size=state.positions.shape)  # stretched: no clamp active
    v = rng.normal(size=x.shape)
    h = 0.02
    A, b = cloth.assemble_system(cloth.State(x, v), params, h, definite=False)
    eps = 1e-6

    def jac(fun, z):
        cols = []
        for k in range(z.size):
            dz = np.zeros(z.size)
            dz[k] = eps
            cols.append((fun((z.ravel() + dz).reshape(z.shape)) - fun((z.ravel() - dz).reshape(z.shape))).ravel() / (2 * eps))
        return np.stack(cols, 1)

    v0 = np.zeros_like(v)
    dfdx = jac(lambda z: cloth.cloth_forces(z, v0, params), x)  # damping's x-term is not in B&W's matrix
    dfdv = jac(lambda z: cloth.cloth_forces(x, z, params), v)
    M = np.diag(np.repeat(params.mass, 3))
    assert_array_close(A.toarray(), M - h * dfdv - h * h * dfdx, rtol=1e-6, atol=1e-9)
    f = cloth.cloth_forces(x, v, params)
    assert_array_close(b, h * (f.ravel() + h * dfdx @ v.ravel()), rtol=1e-6, atol=1e-9)


def test_implicit_step_never_gains_energy():
    """Undamped implicit Euler on a falling pinned cloth never exceeds its initial energy (kinetic + elastic + gravity)."""
    rng = np.random.default_rng(28)
    state, params = cloth.build_grid_cloth((8, 8), stiffness=(500, 500, 50), damping=0.0,
                                           pinned="top_corners", cg_tol=1e-8, cg_max_iter=2000)
    state = cloth.State(state.positions, 0.01 * rng.normal(size=state.positions.shape) * (params.inv_mass > 0)[:, None])
    e0 = cloth.total_energy(state, params)["total"]
    energies = [cloth.total_energy(s, params)["total"] for s in cloth.simulate(cloth.step, state, params, 1 / 60, 60).states]
    scale = abs(cloth.total_energy(state, params)["gravity"]) + 1.0
    assert max(energies) <= e0 + 1e-6 * scale
    assert energies[-1] < e0  # it does fall and lose energy numerically


def test_symplectic_energy_is_bounded_and_damping_dissipates():
    """Undamped symplectic Euler keeps the energy within a small band (no drift); damping makes it decrease."""
    rng = np.random.default_rng(29)
    state, params = cloth.build_grid_cloth((5, 5), stiffness=(100, 100, 10), damping=0.0,
                                           pinned="top_corners", orientation="vertical")
    h = 0.2 * cloth.critical_time_step("symplectic", params)
    state = cloth.State(state.positions, 0.05 * rng.normal(size=state.positions.shape) * (params.inv_mass > 0)[:, None])
    run = cloth.simulate(cloth.symplectic_step, state, params, h, 4000, record_every=20).states
    e = np.array([cloth.total_energy(s, params)["total"] for s in run])
    exchanged = max(cloth.total_energy(s, params)["kinetic"] for s in run)  # energy that sloshes around
    error = np.abs(e - e[0])
    half = len(e) // 2
    assert error.max() < 0.1 * exchanged
    assert error[half:].max() < 1.5 * error[:half].max() + 1e-12  # bounded oscillation, no drift
    damped = dataclasses.replace(params, damping=np.full_like(params.damping, 0.05))
    ed = [cloth.total_energy(s, damped)["total"] for s in cloth.simulate(cloth.symplectic_step, state, damped, h, 4000, record_every=400).states]
    assert np.all(np.diff(ed) < 0)


def test_pinned_particles_never_move():
    """Particles with inv_mass == 0 stay put under every integrator."""
    rng = np.random.default_rng(30)
    for method in ("explicit", "symplectic", "provot", "implicit"):
        state, params = cloth.build_grid_cloth((5, 5), pinned="top_edge", stiffness=(50, 50, 5),
                                               damping=(2, 2, 0.2), method=method)
        state = cloth.State(state.positions, rng.normal(size=state.positions.shape) * (params.inv_mass > 0)[:, None])
        h = 0.5 * cloth.critical_time_step("symplectic", params)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StabilityWarning)
            final = cloth.simulate(cloth.step, state, params, h, 50).final
        assert_array_close(final.positions[params.pinned], state.positions[params.pinned], atol=0)


def test_provot_constraint_holds_the_largest_strain_at_ten_percent():
    """Soft springs stretch past 10 %; Provot's constraint keeps every spring within 10 % (+1e-6)."""
    rng = np.random.default_rng(31)
    state, params = cloth.build_grid_cloth((6, 6), size=(0.5, 0.5), orientation="vertical", pinned="top_corners",
                                           stiffness=(5.0, 5.0, 0.5), damping=(0.02, 0.02, 0.002), drag=2.0,
                                           provot_iterations=300)
    state = cloth.State(state.positions + 1e-3 * rng.normal(size=state.positions.shape) * (params.inv_mass > 0)[:, None],
                        state.velocities)
    h = 0.5 * cloth.critical_time_step("symplectic", params)
    n = int(0.6 / h)
    plain = cloth.simulate(cloth.symplectic_step, state, params, h, n).final
    assert cloth.strains(plain.positions, params).max() > 0.3
    constrained = cloth.simulate(cloth.provot_step, state, params, h, n).states
    worst = max(cloth.strains(s.positions, params).max() for s in constrained[1:])
    assert worst <= 0.1 + 1e-6
    assert_array_close(constrained[-1].positions[params.pinned], state.positions[params.pinned], atol=0)


def test_provot_correction_moves_free_ends_fully_and_shares_between_free_ends():
    """One over-stretched spring: a free end next to a pinned one moves all the way, two free ends share it."""
    rng = np.random.default_rng(32)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    rest = np.array([np.zeros(3), direction])
    stretched = np.array([np.zeros(3), 1.5 * direction])
    pinned = cloth.make_params(rest, [[0, 1]], mass=1.0, pinned=[0], tau_c=0.1)
    out = cloth.enforce_max_elongation(stretched, pinned)
    assert_array_close(out, np.array([np.zeros(3), 1.1 * direction]))
    free = cloth.make_params(rest, [[0, 1]], mass=1.0, tau_c=0.1)
    out = cloth.enforce_max_elongation(stretched, free)
    assert_array_close(out, np.array([0.2 * direction, 1.3 * direction]))


def test_choi_ko_cloth_is_stable_at_frame_steps():
    """Choi-Ko's buckling cloth with implicit integration stays finite and within 20 % strain at h = 1/30."""
    rng = np.random.default_rng(33)
    state, params = cloth.build_choi_ko_cloth((10, 10), stiffness=(2e3, 2e3, 2e3), bending_stiffness=1e-4,
                                              pinned="top_edge", method="implicit")
    state = cloth.State(state.positions + 1e-4 * rng.normal(size=state.positions.shape), state.velocities)
    final = cloth.simulate(cloth.step, state, params, 1 / 30, 45).final
    assert np.isfinite(final.positions).all()
    assert cloth.strains(final.positions, params).max() < 0.2
    assert final.positions[:, 2].min() < -0.5  # it has fallen and hangs


def test_drape_over_sphere_and_ground_never_penetrates():
    """A cloth dropped on a sphere above the ground ends outside the sphere and above the plane."""
    rng = np.random.default_rng(34)
    sphere = cloth.Sphere(center=np.array([0.5, 0.5, 0.3]), radius=0.25, friction=0.5)
    ground = cloth.Plane(point=np.zeros(3), normal=np.array([0, 0, 1.0]))
    state, params = cloth.build_grid_cloth((12, 12), origin=(0, 0, 0.6), stiffness=(500, 500, 20),
                                           damping=(1, 1, 0.1), colliders=(sphere, ground))
    state = cloth.State(state.positions + 1e-4 * rng.normal(size=state.positions.shape), state.velocities)
    states = cloth.simulate(cloth.implicit_step, state, params, 1 / 60, 90).states
    for s in states:
        dist = np.linalg.norm(s.positions - sphere.center, axis=1)
        assert dist.min() >= sphere.radius - 1e-12
        assert s.positions[:, 2].min() >= -1e-12
    final = states[-1].positions
    assert final[:, 2].max() > 0.5  # resting on the sphere, not fallen through


def test_collision_response_removes_inward_normal_velocity_only():
    """Frictionless contact keeps the tangential velocity and removes the inward normal one; outward is kept."""
    rng = np.random.default_rng(35)
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    plane = cloth.Plane(point=np.zeros(3), normal=normal, friction=0.0)
    tangent = np.cross(normal, rng.normal(size=3))
    x = np.array([-0.1 * normal, -0.1 * normal, 0.3 * normal])
    v = np.array([tangent - 2 * normal, tangent + 2 * normal, -normal])
    xn, vn = cloth.resolve_collisions(x, v, [plane])
    assert_array_close(xn[:2] @ normal, np.zeros(2), atol=1e-12)
    assert_array_close(vn, np.array([tangent, tangent + 2 * normal, -normal]), atol=1e-12)
    assert_array_close(x, np.array([-0.1 * normal, -0.1 * normal, 0.3 * normal]))  # input untouched


def test_plain_array_step_equals_the_params_step():
    """mass_spring_step (bincount sums on arrays) equals symplectic_step (sparse incidence on Params)."""
    rng = np.random.default_rng(37)
    state, params = cloth.build_grid_cloth((5, 6), pinned="top_corners", stiffness=(300, 200, 30), damping=(1, 1, 0.1))
    x = state.positions + 0.02 * rng.normal(size=state.positions.shape)
    v = rng.normal(size=x.shape)
    h = 0.5 * cloth.critical_time_step("symplectic", params)
    lib = cloth.symplectic_step(cloth.State(x, v), params, h)
    xs, vs = cloth.mass_spring_step(x, v, params.springs, params.rest_lengths, params.stiffness, params.damping,
                                    params.inv_mass, params.gravity, h)
    assert_array_close(xs, lib.positions, rtol=1e-13, atol=1e-13)
    assert_array_close(vs, lib.velocities, rtol=1e-13, atol=1e-13)


def test_compare_methods_measures_the_sheet_claims():
    """The measured table: explicit methods unstable at a frame step, implicit ones stable, Provot caps strain."""
    rng = np.random.default_rng(38)
    rows = {r["method"]: r for r in cloth.compare_methods((6, 6), stiffness=float(rng.uniform(800, 1200)),
                                                          duration=0.05)}
    assert not rows["symplectic Euler (the sheet's 'explicit')"]["stable_at_frame_step"]
    assert rows["Baraff & Witkin implicit"]["stable_at_frame_step"]
    assert rows["Baraff & Witkin implicit"]["steps_per_frame"] == 1
    assert rows["explicit Euler"]["steps_per_frame"] > 10
    assert rows["Provot: 20x softer + 10 % constraint"]["max_strain"] <= 0.1 + 1e-6


def test_provot_keeps_its_promise_on_the_reported_cloth():
    """8x8 vertical cloth, k = 5, c = 0.05, h = 0.01: every step keeps every strain <= 10 % + 1e-6 (defaults)."""
    rng = np.random.default_rng(60)
    state, params = cloth.build_grid_cloth((8, 8), pinned="top_corners", stiffness=5.0, damping=0.05,
                                           orientation="vertical")
    state = cloth.State(state.positions + 1e-4 * rng.normal(size=state.positions.shape) * (params.inv_mass > 0)[:, None],
                        state.velocities)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StabilityWarning)
        warnings.simplefilter("error", ConvergenceWarning)
        run = cloth.simulate(cloth.provot_step, state, params, 0.01, 60,
                             observe=lambda s: cloth.strains(s.positions, params).max())
    assert run.observed[12:].max() > 0.1 - 1e-9  # the constraint is active ...
    assert run.observed.max() <= 0.1 + 1e-6  # ... and holds


def test_provot_warns_with_the_residual_when_its_sweeps_run_out():
    """Capped at 2 sweeps, Provot's correction warns and reports the excess strain it left."""
    state, params = cloth.build_grid_cloth((8, 8), pinned="top_corners", stiffness=5.0, damping=0.05,
                                           orientation="vertical")
    stretched = state.positions * np.array([1.0, 1.0, 1.12])
    with pytest.warns(ConvergenceWarning, match=r"stopped at `iterations` = 2 sweeps with a spring [0-9.e-]+ \(strain\)"):
        fixed = cloth.enforce_max_elongation(stretched, params, iterations=2)
    assert cloth.strains(fixed, params).max() > 0.1 + 1e-6
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        assert cloth.strains(cloth.enforce_max_elongation(stretched, params), params).max() <= 0.1 + 1e-6
