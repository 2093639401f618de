"""animlib.cloth: models, springs, masses, forces and their Jacobians, statics."""

import dataclasses

import igl
import numpy as np
import scipy.optimize
import scipy.sparse as sp

from animlib import cloth
from animlib.testing import assert_array_close


def _perturbed_grid(rng, shape=(4, 5), noise=0.05, **kwargs):
    state, params = cloth.build_grid_cloth(shape, size=(1.0, 0.8), **kwargs)
    x = state.positions + noise * rng.normal(size=state.positions.shape)
    return x, params


def _dense_jacobians(x, params, definite=False):
    """The full (3n, 3n) df/dx and df/dv assembled from the per-spring blocks."""
    n = params.n_particles
    dfdx_blocks, dfdv_blocks = cloth.force_jacobian_blocks(x, params, definite=definite)
    out = []
    for blocks in (dfdx_blocks, dfdv_blocks):
        dense = np.zeros((3 * n, 3 * n))
        for (i, j), block in zip(params.springs, blocks):
            for a, b, sign in ((i, j, 1), (j, i, 1), (i, i, -1), (j, j, -1)):
                dense[3 * a:3 * a + 3, 3 * b:3 * b + 3] += sign * block
        out.append(dense)
    return out


def _fd_jacobian(fun, z, eps=1e-6):
    """Central finite differences of a vector function of a flat vector."""
    z = z.ravel().astype(float)
    cols = []
    for k in range(z.size):
        dz = np.zeros_like(z)
        dz[k] = eps
        cols.append((fun(z + dz) - fun(z - dz)).ravel() / (2 * eps))
    return np.stack(cols, axis=1)


def test_grid_spring_counts_and_rest_lengths():
    """Grid springs: counts follow the grid's formulas and each kind has its geometric rest length."""
    rng = np.random.default_rng(0)
    for _ in range(3):
        rows, cols = rng.integers(3, 9, size=2)
        width, height = rng.uniform(0.5, 2.0, size=2)
        _, params = cloth.build_grid_cloth((rows, cols), size=(width, height))
        counts = np.bincount(params.kinds, minlength=3)
        assert counts[cloth.STRUCTURAL] == rows * (cols - 1) + (rows - 1) * cols
        assert counts[cloth.SHEAR] == 2 * (rows - 1) * (cols - 1)
        assert counts[cloth.BEND] == rows * (cols - 2) + (rows - 2) * cols
        dx, dy = width / (cols - 1), height / (rows - 1)
        L = params.rest_lengths
        structural = L[params.kinds == cloth.STRUCTURAL]
        assert np.all(np.isclose(structural, dx) | np.isclose(structural, dy))
        assert_array_close(L[params.kinds == cloth.SHEAR], np.full(counts[1], np.hypot(dx, dy)))
        bend = L[params.kinds == cloth.BEND]
        assert np.all(np.isclose(bend, 2 * dx) | np.isclose(bend, 2 * dy))


def test_choi_ko_connections_match_the_sheet():
    """Choi-Ko type 1 joins (i±1, j), (i, j±1), (i±1, j±1); type 2 joins (i±2, j), (i, j±2), (i±2, j±2)."""
    rng = np.random.default_rng(1)
    rows, cols = 6, 7
    springs, kinds = cloth.grid_springs((rows, cols), scheme="choi_ko")
    r, c = np.divmod(springs, cols)
    offsets = np.abs(np.stack([r[:, 1] - r[:, 0], c[:, 1] - c[:, 0]], 1))
    type1 = {tuple(o) for o in offsets[kinds != cloth.BEND]}
    type2 = {tuple(o) for o in offsets[kinds == cloth.BEND]}
    assert type1 == {(0, 1), (1, 0), (1, 1)}
    assert type2 == {(0, 2), (2, 0), (2, 2)}
    # every particle pair at those offsets appears exactly once
    expected = 0
    for dr, dc in [(0, 2), (2, 0), (2, 2), (2, -2)]:
        expected += (rows - abs(dr)) * (cols - abs(dc))
    assert (kinds == cloth.BEND).sum() == expected
    i = rng.integers(0, len(springs))
    assert springs[i, 0] != springs[i, 1]


def test_mesh_springs_on_a_triangulated_grid_match_the_grid():
    """A grid given as a triangle mesh yields exactly the grid's structural and shear springs."""
    rng = np.random.default_rng(2)
    shape = (5, 6)
    positions = cloth.grid_positions(shape, size=(1.0, 1.0))
    faces = cloth.grid_faces(shape)
    faces = faces[rng.permutation(len(faces))]
    springs, kinds = cloth.mesh_springs(positions, faces)
    grid, grid_kinds = cloth.grid_springs(shape)
    for kind in (cloth.STRUCTURAL, cloth.SHEAR):
        got = {tuple(sorted(p)) for p in springs[kinds == kind].tolist()}
        want = {tuple(sorted(p)) for p in grid[grid_kinds == kind].tolist()}
        assert got == want
    assert (kinds == cloth.BEND).sum() > 0


def test_lumped_masses_match_libigl_barycentric_mass_matrix():
    """Lumped masses equal libigl's barycentric mass matrix times the density; the total is rho * area."""
    rng = np.random.default_rng(3)
    x, params = _perturbed_grid(rng, shape=(6, 7), noise=0.02)
    faces = params.faces
    density = 0.37
    mass = cloth.lumped_masses(x, faces, density)
    M = igl.massmatrix(x, faces, igl.MASSMATRIX_TYPE_BARYCENTRIC)
    assert_array_close(mass, density * np.asarray(M.diagonal()).ravel(), rtol=1e-12)
    _, mesh_params = cloth.build_mesh_cloth(x, faces, density=density)
    area = 0.5 * np.linalg.norm(np.cross(x[faces[:, 1]] - x[faces[:, 0]], x[faces[:, 2]] - x[faces[:, 0]]), axis=1).sum()
    assert np.isclose(mesh_params.mass.sum(), density * area, rtol=1e-12)


def test_spring_force_is_minus_energy_gradient():
    """The elastic spring force is the negative gradient of 1/2 k (l - L)^2 (central differences)."""
    rng = np.random.default_rng(4)
    for _ in range(5):
        xi, xj = rng.normal(size=(2, 3))
        k, L = rng.uniform(1, 100), rng.uniform(0.2, 2.0)
        zero = np.zeros(3)

        def energy(p):
            return 0.5 * k * (np.linalg.norm(xj - p) - L) ** 2

        grad = np.array([(energy(xi + e) - energy(xi - e)) / 2e-6 for e in 1e-6 * np.eye(3)])
        assert_array_close(cloth.spring_force(xi, xj, zero, zero, k, L), -grad, rtol=1e-6, atol=1e-6)


def test_spring_force_batch_equals_loop():
    """Batched spring forces equal the forces computed one spring at a time."""
    rng = np.random.default_rng(5)
    xi, xj, vi, vj = rng.normal(size=(4, 10, 3))
    k, L, c = rng.uniform(1, 10, size=(3, 10))
    batch = cloth.spring_force(xi, xj, vi, vj, k, L, c)
    loop = np.stack([cloth.spring_force(xi[s], xj[s], vi[s], vj[s], k[s], L[s], c[s]) for s in range(10)])
    assert_array_close(batch, loop, rtol=1e-14)


def test_spring_jacobians_match_finite_differences():
    """df_i/dx_j and df_i/dv_j of a damped spring match central differences of the force."""
    rng = np.random.default_rng(6)
    for _ in range(5):
        xi, xj, vi, vj = rng.normal(size=(4, 3))
        k, L, c = rng.uniform(1, 50), rng.uniform(0.3, 3.0), rng.uniform(0.1, 5.0)
        dfdx, dfdv = cloth.spring_jacobians(xi, xj, vi, vj, k, L, c)
        # x-derivative exactly where it is claimed exact: equal end velocities
        fd_x = _fd_jacobian(lambda z: cloth.spring_force(xi, z, vi, vi, k, L, c), xj)
        assert_array_close(dfdx, fd_x, rtol=1e-6, atol=1e-6)
        fd_v = _fd_jacobian(lambda z: cloth.spring_force(xi, xj, vi, z, k, L, c), vj)
        assert_array_close(dfdv, fd_v, rtol=1e-6, atol=1e-8)
        # the other blocks by Newton's third law
        fd_xi = _fd_jacobian(lambda z: cloth.spring_force(z, xj, vi, vi, k, L, c), xi)
        assert_array_close(-dfdx, fd_xi, rtol=1e-6, atol=1e-6)


def test_cloth_jacobian_matches_finite_differences_including_buckling():
    """The assembled cloth Jacobian (linear and buckling springs) matches finite differences of the forces."""
    rng = np.random.default_rng(7)
    state, params = cloth.build_choi_ko_cloth((4, 4), size=(1.0, 1.0), bending_stiffness=0.05)
    x = state.positions + 0.04 * rng.normal(size=state.positions.shape)
    strain = cloth.strains(x, params)
    assert np.any(params.buckling & (strain < 0)) and np.any(params.buckling & (strain > 0))
    v = np.zeros_like(x)
    dfdx, _ = _dense_jacobians(x, params)
    fd = _fd_jacobian(lambda z: cloth.cloth_forces(z.reshape(-1, 3), v, params), x)
    assert_array_close(dfdx, fd, rtol=1e-5, atol=1e-4)
    assert_array_close(dfdx, dfdx.T, atol=1e-10)  # conservative forces: symmetric Jacobian
    w = rng.normal(size=x.shape)
    _, dfdv = _dense_jacobians(x, params)
    fdv = _fd_jacobian(lambda z: cloth.cloth_forces(x, z.reshape(-1, 3), params), w)
    assert_array_close(dfdv, fdv, rtol=1e-6, atol=1e-6)


def test_definite_jacobian_is_negative_semidefinite():
    """With the definiteness clamp, -df/dx has no negative eigenvalue even for a compressed cloth."""
    rng = np.random.default_rng(8)
    state, params = cloth.build_choi_ko_cloth((4, 4), bending_stiffness=0.05)
    x = 0.8 * state.positions + 0.03 * rng.normal(size=state.positions.shape)
    exact, _ = _dense_jacobians(x, params, definite=False)
    clamped, _ = _dense_jacobians(x, params, definite=True)
    assert np.linalg.eigvalsh(-exact).min() < -1e-6  # the exact one is indefinite here
    assert np.linalg.eigvalsh(-clamped).min() > -1e-9


def test_buckling_force_is_the_energy_derivative():
    """Choi-Ko buckling: f_b = -dE/dl, onset 12 k_b/L^2, 4 pi^2 k_b/L^2 when the ends meet, df_b/dl by differences."""
    rng = np.random.default_rng(9)
    L, kb = rng.uniform(0.5, 2.0), rng.uniform(0.1, 3.0)
    length = rng.uniform(0.05, 0.99, size=20) * L
    f, df = cloth.buckling_force(length, L, kb)
    h = 1e-6
    dE = (cloth.buckling_energy(length + h, L, kb) - cloth.buckling_energy(length - h, L, kb)) / (2 * h)
    assert_array_close(f, -dE, rtol=1e-6)
    f_plus, _ = cloth.buckling_force(length + h, L, kb)
    f_minus, _ = cloth.buckling_force(length - h, L, kb)
    assert_array_close(df, (f_plus - f_minus) / (2 * h), rtol=1e-5)
    assert np.all(df < 0)
    f_onset, _ = cloth.buckling_force(L * (1 - 1e-9), L, kb)
    f_meet, _ = cloth.buckling_force(1e-9 * L, L, kb)
    assert np.isclose(f_onset, 12 * kb / L ** 2, rtol=1e-6)
    assert np.isclose(f_meet, 4 * np.pi ** 2 * kb / L ** 2, rtol=1e-6)


def test_buckling_springs_have_no_compression_resistance_beyond_buckling():
    """A compressed Choi-Ko type-2 spring pushes with the buckling force, whatever its linear stiffness."""
    rng = np.random.default_rng(10)
    kb = 0.01
    forces = []
    for k in (10.0, 1e4):
        p = cloth.make_params([[0., 0, 0], [1, 0, 0]], [[0, 1]], mass=1.0, stiffness=k,
                              gravity=[0, 0, 0], buckling=[True], bending_stiffness=kb)
        x = np.array([[0., 0, 0], [rng.uniform(0.6, 0.95), 0, 0]])
        forces.append(cloth.cloth_forces(x, np.zeros_like(x), p))
        fb, _ = cloth.buckling_force(x[1, 0], 1.0, kb)
        assert_array_close(forces[-1][1], np.array([fb, 0, 0]), rtol=1e-12)
    # stretched, it is an ordinary Hooke spring again
    x = np.array([[0., 0, 0], [1.2, 0, 0]])
    assert np.isclose(cloth.cloth_forces(x, np.zeros_like(x), p)[1, 0], -1e4 * 0.2)


def test_internal_forces_have_zero_net_force_and_torque():
    """Spring and damping forces are internal: their sum and total torque vanish."""
    rng = np.random.default_rng(11)
    x, params = _perturbed_grid(rng, noise=0.1, gravity=[0, 0, 0])
    v = rng.normal(size=x.shape)
    f = cloth.cloth_forces(x, v, params)
    assert_array_close(f.sum(axis=0), np.zeros(3), atol=1e-9)
    assert_array_close(np.cross(x, f).sum(axis=0), np.zeros(3), atol=1e-9)


def test_hanging_chain_extensions_carry_the_weight_below():
    """A chain pinned at the top: spring s stretches by (weight of the masses below) / k."""
    rng = np.random.default_rng(12)
    n, k, m, g = 8, rng.uniform(50, 200), rng.uniform(0.05, 0.2), 9.81
    rest = np.zeros((n, 3))
    rest[:, 2] = -np.arange(n) * 0.1
    springs = np.stack([np.arange(n - 1), np.arange(1, n)], 1)
    params = cloth.make_params(rest, springs, mass=m, stiffness=k, pinned=[0])
    x, residual = cloth.solve_static_equilibrium(rest, params)
    extension = -np.diff(x[:, 2]) - 0.1
    below = np.arange(n - 1, 0, -1)
    assert_array_close(extension, below * m * g / k, rtol=1e-9)
    assert residual < 1e-8


def test_pinned_cloth_at_rest_satisfies_force_balance():
    """Static equilibrium of a curtain: forces balance at the free particles and L-BFGS on the energy agrees."""
    rng = np.random.default_rng(13)
    state, params = cloth.build_grid_cloth((5, 5), size=(0.4, 0.4), orientation="vertical",
                                           pinned="top_edge", stiffness=(50, 50, 5), density=0.3)
    guess = state.positions + 1e-3 * rng.normal(size=state.positions.shape) * (params.inv_mass > 0)[:, None]
    x, residual = cloth.solve_static_equilibrium(guess, params)
    f = cloth.cloth_forces(x, np.zeros_like(x), params)
    weight = params.mass.max() * 9.81
    assert np.abs(f[params.inv_mass > 0]).max() < 1e-8 * weight
    assert_array_close(x[params.pinned], state.positions[params.pinned], atol=0)
    free = params.inv_mass > 0

    def energy(z):
        y = x.copy()
        y[free] = z.reshape(-1, 3)
        e = cloth.total_energy(cloth.State(y, np.zeros_like(y)), params)["total"]
        grad = -cloth.cloth_forces(y, np.zeros_like(y), params)[free].ravel()
        return e, grad

    result = scipy.optimize.minimize(energy, guess[free].ravel(), jac=True, method="L-BFGS-B",
                                     options={"ftol": 1e-14, "gtol": 1e-10, "maxiter": 3000})
    assert_array_close(result.x.reshape(-1, 3), x[free], atol=1e-4)


def test_sparse_pattern_holds_exactly_the_coupled_blocks():
    """The block pattern has the diagonal and one block per coupled pair, with scatter signs +1 / -1."""
    rng = np.random.default_rng(14)
    n = 9
    springs = np.array([[0, 1], [1, 2], [3, 4], [0, 8], [8, 5], [2, 7]])
    springs = springs[rng.permutation(len(springs))]
    pattern = cloth.build_pattern(springs, n)
    A = sp.csr_matrix((np.ones(len(pattern.indices)), pattern.indices, pattern.indptr), shape=(n, n))
    dense = A.toarray()
    want = np.eye(n)
    want[springs[:, 0], springs[:, 1]] = want[springs[:, 1], springs[:, 0]] = 1
    assert_array_close(dense, want, atol=0)
    assert_array_close(np.asarray(pattern.scatter.sum(axis=0)).ravel(), np.zeros(len(springs)), atol=0)
    assert_array_close(A.toarray()[np.arange(n), np.arange(n)], np.ones(n), atol=0)
    assert pattern.indices[pattern.diagonal].tolist() == list(range(n))


def test_pin_raises_the_critical_step_conservatively():
    """Pinning particles never lowers the symplectic critical step (fewer free degrees of freedom)."""
    rng = np.random.default_rng(15)
    _, params = cloth.build_grid_cloth((5, 5))
    pinned = cloth.pin(params, rng.choice(25, size=5, replace=False))
    assert cloth.critical_time_step("symplectic", pinned) >= cloth.critical_time_step("symplectic", params) * (1 - 1e-9)
    assert dataclasses.is_dataclass(pinned) and pinned.pinned.sum() == 5
