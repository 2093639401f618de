"""Linear solvers of the Baraff–Witkin implicit step: free-DOF system, block-Jacobi PCG, direct solve."""

import dataclasses
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from animlib import cloth
from animlib.errors import ConvergenceWarning
from animlib.cloth.implicit import _assemble_blocks, _coarse_solver, _inverse_3x3, implicit_solve as raw_implicit_step
from animlib.testing import assert_array_close


def _moving_cloth(rng, shape=(6, 7), pinned="top_corners", **kwargs):
    state, params = cloth.build_grid_cloth(shape, pinned=pinned, **kwargs)
    x = state.positions + 0.02 * rng.normal(size=state.positions.shape)
    v = rng.normal(size=x.shape) * (params.inv_mass > 0)[:, None]
    return cloth.State(x, v), params


def _stiff_system(rng):
    """A moving stiff 12x12 cloth at h = 1/30: its free system, the direct solution and the coarse space."""
    state, params = _moving_cloth(rng, shape=(12, 12), stiffness=(1000.0, 1000.0, 100.0))
    h = 1 / 30
    A, b, blocks, _ = cloth.free_system(state, params, h)
    return state, params, h, A, b, blocks, spla.spsolve(A.tocsc(), b), cloth.coarse_space(params)


def test_free_system_is_the_full_system_restricted_to_free_particles():
    """free_system's A, b and diagonal blocks equal assemble_system's rows/columns of the free particles."""
    rng = np.random.default_rng(41)
    state, params = _moving_cloth(rng)
    params = cloth.pin(params, rng.choice(params.n_particles, size=5, replace=False))  # pins after make_params
    h = 1 / 30
    A, b = cloth.assemble_system(state, params, h)
    Af, bf, blocks, free_particles = cloth.free_system(state, params, h)
    free_dofs = np.repeat(params.inv_mass > 0, 3)
    assert free_particles.tolist() == np.flatnonzero(params.inv_mass > 0).tolist()
    dense = A.toarray()
    assert_array_close(Af.toarray(), dense[free_dofs][:, free_dofs], atol=1e-15)
    assert_array_close(bf, b[free_dofs], atol=0)
    want_blocks = np.stack([dense[3 * i:3 * i + 3, 3 * i:3 * i + 3] for i in free_particles])
    assert_array_close(blocks, want_blocks, atol=0)
    assert Af.has_sorted_indices and (Af - Af.T).count_nonzero() == 0
    assert np.linalg.eigvalsh(Af.toarray()).min() > 0  # SPD with definite=True


def test_free_system_structure_is_memoised_per_pinned_set():
    """The CSR structure is built once per set of pinned particles and reused; a new pin set gets its own."""
    rng = np.random.default_rng(42)
    state, params = _moving_cloth(rng, shape=(4, 4))
    first = cloth.free_system(state, params, 0.01)[0]
    again = cloth.free_system(state, params, 0.01)[0]
    assert again.indices is first.indices or np.shares_memory(again.indices, first.indices)
    repinned = cloth.pin(params, [5])
    other, _, _, free = cloth.free_system(state, repinned, 0.01)
    assert other.shape[0] == 3 * free.size == 3 * (params.n_particles - 3)
    assert len(cloth.precompute(params).pattern.cache) == 2


def test_block_jacobi_pcg_matches_a_direct_solve_and_meets_its_stopping_test():
    """PCG equals spsolve at a tight tolerance, and at a loose one stops only once r^T P^-1 r <= tol^2 b^T P^-1 b."""
    rng = np.random.default_rng(43)
    nb = 30
    R = sp.random(3 * nb, 3 * nb, density=0.08, random_state=np.random.RandomState(43))
    A = (R @ R.T + 0.3 * sp.eye(3 * nb)).tocsr()
    b = rng.normal(size=3 * nb)
    blocks = np.stack([A[3 * k:3 * k + 3, 3 * k:3 * k + 3].toarray() for k in range(nb)])
    direct = spla.spsolve(A.tocsc(), b)
    x, iterations = cloth.block_jacobi_pcg(A, b, blocks, tol=1e-12, max_iter=1000)
    assert 0 < iterations < 1000
    assert_array_close(x, direct, rtol=1e-8, atol=1e-10)
    inverse = sp.block_diag([np.linalg.inv(block) for block in blocks]).tocsr()
    for tol in (1e-1, 1e-3):
        x, iterations = cloth.block_jacobi_pcg(A, b, blocks, tol=tol, max_iter=1000)
        r = b - A @ x
        assert r @ (inverse @ r) <= tol ** 2 * (b @ (inverse @ b)) * (1 + 1e-9)
    # a warm start at the answer needs no iteration; a poor one still reaches it
    assert cloth.block_jacobi_pcg(A, b, blocks, tol=1e-6, x0=direct)[1] == 0
    x, _ = cloth.block_jacobi_pcg(A, b, blocks, tol=1e-12, x0=rng.normal(size=3 * nb) * 10)
    assert_array_close(x, direct, rtol=1e-8, atol=1e-9)


def test_inverse_3x3_matches_numpy():
    """The adjugate inverse of random well-conditioned 3x3 blocks equals np.linalg.inv."""
    rng = np.random.default_rng(44)
    M = rng.normal(size=(50, 3, 3))
    blocks = M @ np.swapaxes(M, 1, 2) + np.eye(3)
    assert_array_close(_inverse_3x3(blocks), np.linalg.inv(blocks), rtol=1e-10, atol=1e-12)


def test_implicit_step_pcg_direct_and_filtered_pcg_agree():
    """An implicit step by deflated, two-level or block-Jacobi PCG equals the LU step and the paper's filtered PCG."""
    rng = np.random.default_rng(45)
    state, params = _moving_cloth(rng, shape=(8, 8), stiffness=(800.0, 800.0, 80.0))
    h = 1 / 30
    tight = dataclasses.replace(params, cg_tol=1e-11, cg_max_iter=5000)
    x_pcg, v_pcg, iterations = raw_implicit_step(state, tight, h)  # default: deflated
    _, v_jacobi, _ = raw_implicit_step(state, dataclasses.replace(tight, linear_solver="block_jacobi"), h)
    _, v_two, _ = raw_implicit_step(state, dataclasses.replace(tight, linear_solver="two_level"), h)
    x_lu, v_lu, zero = raw_implicit_step(state, dataclasses.replace(tight, linear_solver="direct"), h)
    assert zero == 0 and 0 < iterations < 5000
    A, b = cloth.assemble_system(state, params, h)
    free = np.repeat(params.inv_mass > 0, 3)
    dv, _ = cloth.filtered_pcg(A, b, free, tol=1e-11, max_iter=5000, block_diagonal=A.data[cloth.precompute(params).pattern.diagonal])
    v_filtered = state.velocities + dv.reshape(-1, 3)
    scale = np.abs(v_lu - state.velocities).max()
    assert_array_close(v_pcg, v_lu, atol=1e-7 * scale)
    assert_array_close(v_jacobi, v_lu, atol=1e-7 * scale)
    assert_array_close(v_two, v_lu, atol=1e-7 * scale)
    assert_array_close(v_filtered, v_lu, atol=1e-7 * scale)
    assert_array_close(x_pcg, state.positions + h * v_pcg, atol=1e-14)


def test_pinned_particles_stay_fixed_with_both_solvers():
    """Over 20 implicit steps the pinned particles do not move, with PCG and with the direct solver."""
    rng = np.random.default_rng(46)
    state, params = cloth.build_grid_cloth((7, 7), pinned="top_edge", stiffness=(1000.0, 1000.0, 100.0))
    pinned = params.inv_mass == 0
    for solver in cloth.LINEAR_SOLVERS:
        p = dataclasses.replace(params, linear_solver=solver, wind=rng.normal(size=3), drag=0.5)
        final = cloth.simulate(cloth.step, state, p, 1 / 30, 20).final
        assert_array_close(final.positions[pinned], state.positions[pinned], atol=0)
        assert_array_close(final.velocities[pinned], 0.0 * final.velocities[pinned], atol=0)
        assert np.abs(final.positions[~pinned] - state.positions[~pinned]).max() > 1e-3  # the rest moved


def test_make_params_rejects_an_unknown_linear_solver():
    """An unknown linear_solver raises a ValueError naming the argument."""
    rng = np.random.default_rng(47)
    positions = rng.normal(size=(2, 3))
    with pytest.raises(ValueError, match="linear_solver"):
        cloth.make_params(positions, [[0, 1]], mass=1.0, linear_solver="amg")
    with pytest.raises(ValueError, match="coarse_spacing"):
        cloth.make_params(positions, [[0, 1]], mass=1.0, coarse_spacing=0.0)
    _, params = cloth.build_grid_cloth((3, 3))
    with pytest.raises(ValueError, match="spacing"):
        cloth.coarse_space(params, spacing=-1.0)


def test_a_capped_pcg_warns_and_a_converged_one_does_not():
    """implicit_step warns with ConvergenceWarning when cg_max_iter stops the PCG, and not with the default cap."""
    rng = np.random.default_rng(48)
    state, params = _moving_cloth(rng, shape=(10, 10), stiffness=(1000.0, 1000.0, 100.0))
    with pytest.warns(ConvergenceWarning, match="cg_max_iter"):
        cloth.implicit_step(state, dataclasses.replace(params, cg_max_iter=3), 1 / 30)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        cloth.implicit_step(state, params, 1 / 30)
        cloth.implicit_step(state, dataclasses.replace(params, linear_solver="direct", cg_max_iter=1), 1 / 30)


def test_coarse_space_partitions_the_free_particles_and_sums_blocks_into_z_t_a_z():
    """Every free particle lies in one aggregate, and coarse_matrix equals Z^T A_ff Z computed densely."""
    rng = np.random.default_rng(49)
    state, params = _moving_cloth(rng, shape=(9, 11))
    params = cloth.pin(params, rng.choice(params.n_particles, size=4, replace=False))
    for spacing in (1.0, 2.5, 4.0):
        space = cloth.coarse_space(params, spacing)
        Z = space.prolongation.toarray()
        nf = int((params.inv_mass > 0).sum())
        assert Z.shape == (3 * nf, 3 * space.n_aggregates)
        assert_array_close(Z.sum(axis=1), np.ones(3 * nf), atol=0)  # one aggregate per degree of freedom
        counts = np.bincount(space.aggregates, minlength=space.n_aggregates)
        assert counts.min() >= 1 and counts.max() <= int(np.ceil(spacing + 1)) ** 2
        blocks, _ = cloth.implicit._assemble_blocks(state, params, 1 / 30, True)
        Af = cloth.free_system(state, params, 1 / 30)[0].toarray()
        assert_array_close(space.coarse_matrix(blocks).toarray(), Z.T @ Af @ Z, rtol=1e-12, atol=1e-15)


def test_two_level_pcg_solves_exactly_even_with_a_stale_coarse_matrix():
    """Two-level PCG reaches the direct solution with the current and with an out-of-date coarse matrix."""
    rng = np.random.default_rng(50)
    state, params, h, A, b, blocks, direct, space = _stiff_system(rng)
    Z = space.prolongation
    current = (Z.T @ A @ Z).tocsc()
    other_state = cloth.State(state.positions + 0.05 * rng.normal(size=state.positions.shape), state.velocities)
    A_old = cloth.free_system(other_state, params, h)[0]
    stale = (Z.T @ A_old @ Z).tocsc()
    for coarse_matrix in (current, stale):
        x, iterations = cloth.block_jacobi_pcg(A, b, blocks, tol=1e-12, max_iter=2000, coarse=(Z, coarse_matrix))
        assert iterations < 2000
        assert_array_close(x, direct, rtol=1e-8, atol=1e-10 * np.abs(direct).max())


def test_two_level_needs_far_fewer_iterations_than_block_jacobi_on_a_stiff_cloth():
    """On a stiff 32x32 cloth at h = 1/30 the coarse correction cuts the PCG iterations at least threefold."""
    rng = np.random.default_rng(51)
    state, params = _moving_cloth(rng, shape=(32, 32), stiffness=(1000.0, 1000.0, 100.0))
    counts = {}
    for solver in ("block_jacobi", "two_level", "deflated"):
        counts[solver] = raw_implicit_step(state, dataclasses.replace(params, linear_solver=solver, cg_max_iter=5000),
                                           1 / 30)[2]
    assert 3 * counts["two_level"] <= counts["block_jacobi"]
    assert counts["deflated"] < counts["two_level"]  # the reason it is the default (64x64: 18 vs 26)


def test_deflated_pcg_matches_a_direct_solve_and_meets_its_stopping_test():
    """Deflated PCG equals spsolve at a tight tolerance (from 0, from a warm start, with Z^T A
    and Z^T A Z computed or given), and at a loose one stops only once r^T P^-1 r <= tol^2 b^T P^-1 b."""
    rng = np.random.default_rng(52)
    state, params, h, A, b, blocks, direct, space = _stiff_system(rng)
    Z = space.prolongation
    all_blocks = _assemble_blocks(state, params, h, True)[0]
    given = dict(restricted=space.restricted_matrix(all_blocks), coarse_matrix=space.coarse_matrix(all_blocks))
    for kwargs in ({}, given, dict(given, x0=rng.normal(size=b.size))):
        x, iterations = cloth.deflated_pcg(A, b, blocks, Z, tol=1e-12, max_iter=2000, **kwargs)
        assert 0 < iterations < 2000
        assert_array_close(x, direct, rtol=1e-8, atol=1e-10 * np.abs(direct).max())
    inverse = sp.block_diag([np.linalg.inv(block) for block in blocks]).tocsr()
    for tol in (1e-1, 1e-3):
        x, _ = cloth.deflated_pcg(A, b, blocks, Z, tol=tol, **given)
        r = b - A @ x
        assert r @ (inverse @ r) <= tol ** 2 * (b @ (inverse @ b)) * (1 + 1e-9)
    assert cloth.deflated_pcg(A, b, blocks, Z, tol=1e-6, x0=direct)[1] == 0  # started at the answer


def test_deflation_keeps_residuals_orthogonal_to_the_coarse_space():
    """Every deflated residual r_k satisfies Z^T r_k = 0 (to round-off), the property that makes the
    coarse error vanish; the additive two-level iterates do not have it."""
    rng = np.random.default_rng(53)
    state, params = _moving_cloth(rng, shape=(12, 12), stiffness=(1000.0, 1000.0, 100.0))
    A, b, blocks, _ = cloth.free_system(state, params, 1 / 30)
    Z = cloth.coarse_space(params).prolongation
    scale = np.abs(Z.T @ b).max()
    for k in (1, 3, 6):
        x, _ = cloth.deflated_pcg(A, b, blocks, Z, tol=1e-30, max_iter=k)
        assert np.abs(Z.T @ (b - A @ x)).max() <= 1e-9 * scale
    x, _ = cloth.block_jacobi_pcg(A, b, blocks, tol=1e-30, max_iter=3, coarse=(Z, (Z.T @ A @ Z).tocsc()))
    assert np.abs(Z.T @ (b - A @ x)).max() > 1e-6 * scale


def test_restricted_matrix_is_z_t_a_ff():
    """CoarseSpace.restricted_matrix sums the blocks into Z^T A_ff, as the dense product does."""
    rng = np.random.default_rng(54)
    state, params = _moving_cloth(rng, shape=(9, 7))
    params = cloth.pin(params, rng.choice(params.n_particles, size=4, replace=False))
    blocks = _assemble_blocks(state, params, 0.02, True)[0]
    Af = cloth.free_system(state, params, 0.02)[0].toarray()
    for spacing in (1.5, 3.0):
        space = cloth.coarse_space(params, spacing)
        Z = space.prolongation.toarray()
        restricted = space.restricted_matrix(blocks)
        assert restricted.has_sorted_indices
        assert_array_close(restricted.toarray(), Z.T @ Af, rtol=1e-12, atol=1e-15)


def test_coarse_solver_banded_and_superlu_paths_solve_alike():
    """A banded SPD matrix is solved by the banded Cholesky, the same matrix with its unknowns
    shuffled (bandwidth ~ n) by SuperLU, an indefinite banded one falls back to SuperLU: all
    equal numpy's dense solve."""
    rng = np.random.default_rng(55)
    n = 240
    M = sp.diags([rng.uniform(-1, 1, n - k) for k in range(1, 7)], range(1, 7), shape=(n, n))
    banded = (M + M.T + 20 * sp.eye(n)).tocsr()
    shuffle = rng.permutation(n)
    shuffled = banded[shuffle][:, shuffle].tocsr()
    indefinite = (M + M.T + sp.diags(rng.choice([-20.0, 20.0], n))).tocsr()
    rhs = rng.normal(size=n)
    for matrix in (banded, shuffled, indefinite):
        solve = _coarse_solver(matrix)
        assert_array_close(solve(rhs), np.linalg.solve(matrix.toarray(), rhs), rtol=1e-9, atol=1e-12)
    assert type(_coarse_solver(banded)).__name__ == "function"  # the banded path (a closure)
    assert type(_coarse_solver(shuffled)).__name__ != "function"  # SuperLU's bound method
    assert type(_coarse_solver(indefinite)).__name__ != "function"


def test_deflated_pcg_rejects_a_prolongation_of_the_wrong_shape():
    """A dense or wrongly sized prolongation, or given matrices of the wrong shape: ValueError naming it."""
    rng = np.random.default_rng(56)
    state, params = _moving_cloth(rng, shape=(4, 4))
    A, b, blocks, _ = cloth.free_system(state, params, 0.01)
    Z = cloth.coarse_space(params).prolongation
    with pytest.raises(ValueError, match="prolongation"):
        cloth.deflated_pcg(A, b, blocks, Z.toarray())
    with pytest.raises(ValueError, match="prolongation"):
        cloth.deflated_pcg(A, b, blocks, Z[:-3])
    with pytest.raises(ValueError, match="restricted"):
        cloth.deflated_pcg(A, b, blocks, Z, restricted=Z)
    with pytest.raises(ValueError, match="coarse_matrix"):
        cloth.deflated_pcg(A, b, blocks, Z, coarse_matrix=Z)
