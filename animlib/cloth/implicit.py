"""Baraff & Witkin (1998) large-step implicit Euler with a filtered PCG.

One backward-Euler step, linearised about the current state
(大步长隐式方法):

.. math::

    \\Big(M - h\\frac{\\partial\\mathbf{f}}{\\partial\\mathbf{v}}
          - h^2\\frac{\\partial\\mathbf{f}}{\\partial\\mathbf{x}}\\Big)\\,\\Delta\\mathbf{v}
      = h\\Big(\\mathbf{f}_0 + h\\frac{\\partial\\mathbf{f}}{\\partial\\mathbf{x}}\\mathbf{v}_0\\Big),
    \\qquad \\mathbf{v}^{t+h} = \\mathbf{v}^t + \\Delta\\mathbf{v},
    \\quad \\mathbf{x}^{t+h} = \\mathbf{x}^t + h\\,\\mathbf{v}^{t+h}.

The matrix is assembled as a block-sparse (BSR, 3x3 blocks) matrix whose
sparsity pattern and scatter indices are computed once
(:func:`build_pattern`); each step only fills the block values with one sparse
product.  Pinned particles are handled as in the paper by the filter
:math:`S` (here :math:`S_i = 0` for pinned and :math:`I` for free particles)
inside a modified preconditioned conjugate gradient (:func:`filtered_pcg`,
block-Jacobi preconditioned: the 3x3 diagonal blocks instead of the paper's
scalar diagonal).

:func:`implicit_step` solves the same system faster, by elimination instead of
filtering: pinned particles have :math:`\\Delta\\mathbf{v} = 0`, so their rows
and columns are dropped and the free block :math:`A_{ff}` (symmetric positive
definite) is solved by PCG (:func:`deflated_pcg` by default, or
:func:`block_jacobi_pcg`, see below) or, with ``params.linear_solver == "direct"``, by SuperLU.  The free block is a CSR
matrix whose structure and gather indices are computed once per set of pinned
particles (:func:`free_system`), so a step only gathers values.  On the free
degrees of freedom block-Jacobi PCG is the filtered PCG with :math:`S = I`
and :math:`\\mathbf{z} = 0`: the iterates agree.

The default solver deflates block-Jacobi PCG by a coarse space, the
translations of aggregates of particles (:func:`coarse_space`,
:func:`deflated_pcg`): the coarse part of the solution is solved exactly and
every search direction is kept :math:`A`-orthogonal to the coarse space. Its
matrices :math:`Z^T A` and :math:`Z^T A Z` are sums of the step's blocks
(:class:`BlockSum`) and the coarse system, banded when the aggregates are
numbered along the cloth, is factorised by LAPACK's banded Cholesky every step.
``linear_solver="two_level"`` uses the same coarse space as an additive
correction to block Jacobi instead (:func:`block_jacobi_pcg`).

Performance notes (64x64 cloth, k = 1000 N/m, h = 1/30 s, one thread; see
``benchmarks/bench_cloth.py``): the stiff system (:math:`h^2k/m \\approx
2\\cdot 10^4`) needs 260-290 block-Jacobi PCG iterations for ``cg_tol = 1e-3``,
about 25 with the additive coarse correction and about 18 deflated
(aggregates of 4 x 4 particles; 17-35 over the first 30 steps of the falling cloth).
Smaller aggregates were measured with deflation over the same 30 steps:
3 x 3 particles cut the iterations by a quarter for the same time per step,
2 x 2 by half for 10 % more time (the coarse system grows faster than the
iterations shrink).
Other preconditioners were measured and not adopted: smoothed-aggregation
AMG (PyAMG) cuts the count to about 10 but costs 60-150 ms to set up and
5-10 ms per V-cycle; a SuperLU factorisation costs 340-580 ms and 9 ms per
solve; and neither survives reuse across steps of a falling cloth (a hierarchy
or factor kept from an earlier step needs 100-1000 iterations within 2-10
steps, because the spring directions rotate); a warm start from the previous
:math:`\\Delta\\mathbf{v}` starts with a residual 2.5 times larger than
:math:`\\mathbf{b}`.  Incomplete LU (``spilu``) is not symmetric and not
usable with CG.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg.lapack import dpbtrf, dpbtrs

from .._validation import check_array, check_scalar, check_time_step
from .forces import _geometry, _spring_magnitudes
from .model import _check_state
from .topology import precompute

_EYE = np.eye(3)
_AXES = np.arange(3)

__all__ = [
    "assemble_system",
    "filtered_pcg",
    "free_system",
    "BlockSum",
    "CoarseSpace",
    "coarse_space",
    "block_jacobi_pcg",
    "deflated_pcg",
    "implicit_solve",
]


def assemble_system(state, params, dt, definite=True):
    """The matrix :math:`A = M - h\\,\\partial f/\\partial v - h^2\\,\\partial f/\\partial x`
    and the right-hand side :math:`b = h(\\mathbf{f}_0 + h\\,\\partial f/\\partial x\\,\\mathbf{v}_0)`.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        :math:`h` in s.
    definite : bool
        Clamp indefinite spring terms (see
        :func:`animlib.cloth.force_jacobian_blocks`) so that ``A`` is
        symmetric positive definite.

    Returns
    -------
    A : scipy.sparse.bsr_matrix, shape (3n, 3n)
    b : ndarray, shape (3n,)

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> from animlib.cloth import make_params, rest_state
    >>> p = make_params([[0., 0, 0], [1, 0, 0]], [[0, 1]], mass=2.0, stiffness=10.0, gravity=[0, 0, 0])
    >>> A, b = assemble_system(rest_state([[0., 0, 0], [1, 0, 0]]), p, 0.1)
    >>> A.toarray()[0, :4].tolist()   # m + h^2 k on x, -h^2 k to the other end
    [2.1, 0.0, 0.0, -0.1]
    """
    _check_state(state, params)
    dt = check_time_step(dt)
    blocks, b = _assemble_blocks(state, params, dt, definite)
    n = params.n_particles
    pattern = precompute(params).pattern
    A = sp.bsr_matrix((blocks, pattern.indices, pattern.indptr), shape=(3 * n, 3 * n))
    return A, b


def _assemble_blocks(state, params, dt, definite):
    """The 3x3 blocks of A in pattern order, shape (n_blocks, 3, 3), and b, shape (3n,)."""
    x, v = state.positions, state.velocities
    pattern = precompute(params).pattern
    d, length = _geometry(x, params)
    u = d / length[:, None]
    phi, dphi = _spring_magnitudes(params, length)
    across = phi / length  # transverse coefficient phi / l of df_i/dx_j
    along = dphi - across  # coefficient of u u^T
    if definite:
        across = np.maximum(across, 0.0)
        along = np.maximum(dphi, 0.0) - across
    # per-spring block B_s = h dfdv + h^2 dfdx = alpha u u^T + beta I, as 9 columns;
    # A gets +B on (i,i), (j,j) and -B on (i,j), (j,i)
    alpha = dt * params.damping + dt * dt * along
    beta = dt * dt * across
    per_spring = alpha[:, None, None] * (u[:, :, None] * u[:, None, :])  # exactly symmetric
    per_spring = per_spring.reshape(-1, 9)
    per_spring[:, ::4] += beta[:, None]
    blocks = (pattern.scatter @ per_spring).reshape(-1, 3, 3)
    diag = params.mass * (1.0 + dt * params.drag)
    blocks[pattern.diagonal[:, None], _AXES, _AXES] += diag[:, None]
    # b = h (f0 + h df/dx v): spring by spring, f0 = (phi + c (dv.u)) u and
    # df/dx v = J_s dv with dv = v_j - v_i, on i and negated on j (one incidence product)
    dv = precompute(params).difference @ v
    dv_along = np.einsum("ij,ij->i", u, dv)
    per_spring_rhs = ((phi + params.damping * dv_along + dt * along * dv_along)[:, None] * u
                      + (dt * across)[:, None] * dv)
    f = precompute(params).incidence @ per_spring_rhs
    f += params.mass[:, None] * (params.gravity - params.drag * (v - params.wind))
    return blocks, (dt * f).ravel()


def filtered_pcg(A, b, free, z=None, tol=1e-4, max_iter=200, block_diagonal=None):
    """Baraff & Witkin's modified preconditioned conjugate gradient.

    Solves :math:`A\\,\\Delta v = b` on the free degrees of freedom while the
    constrained ones keep the prescribed value :math:`z` (0 for pinned
    particles).  The filter :math:`S` zeroes constrained components; the
    preconditioner is Jacobi, :math:`P = \\operatorname{diag}(A)`, as in the
    paper, or, given ``block_diagonal``, block Jacobi with the particles'
    3x3 diagonal blocks :math:`P = \\operatorname{blockdiag}(A_{ii})` (about half
    the iterations on cloth, whose stiffness is strongly directional).

    .. code-block:: text

        dv = z;  r = S(b - A dv);  c = S(P^-1 r);  delta = r.c;  delta0 = S(b).P^-1 S(b)
        while delta > tol^2 delta0:
            q = S(A c);  alpha = delta / (c.q);  dv += alpha c;  r -= alpha q
            s = P^-1 r;  delta_old, delta = delta, r.s;  c = S(s + delta/delta_old c)

    Parameters
    ----------
    A : sparse matrix, shape (N, N)
        Symmetric, positive definite on the free subspace.
    b : ndarray, shape (N,)
    free : ndarray of bool, shape (N,)
        The filter's diagonal (``True`` = free degree of freedom).
    z : ndarray, shape (N,), optional
        Prescribed values of the constrained degrees of freedom.
    tol : float
        Relative residual tolerance (in the preconditioned norm).
    max_iter : int
    block_diagonal : ndarray, shape (N // 3, 3, 3), optional
        The diagonal 3x3 blocks of ``A`` for the block-Jacobi preconditioner.

    Returns
    -------
    dv : ndarray, shape (N,)
    iterations : int

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> A = sp.csr_matrix(np.array([[4., 1, 0], [1, 3, 1], [0, 1, 2]]))
    >>> dv, _ = filtered_pcg(A, np.array([1., 2, 3]), np.array([True, True, False]), tol=1e-12)
    >>> np.round(dv, 10).tolist()  # third entry held at 0
    [0.0909090909, 0.6363636364, 0.0]
    """
    size = A.shape[0]
    b = check_array(b, "b", (size,))
    free = np.asarray(free, dtype=bool)
    if free.shape != (size,):
        raise ValueError(f"Expected `free` to have shape ({size},), got {free.shape}")
    if z is not None:
        z = check_array(z, "z", (size,))
    if block_diagonal is not None:
        block_diagonal = check_array(block_diagonal, "block_diagonal", (size // 3, 3, 3))
    tol = check_scalar(tol, "tol", low=0.0, low_inclusive=False)
    max_iter = check_scalar(max_iter, "max_iter", low=0, integer=True)
    filt = free.astype(float)
    dv = np.zeros_like(b) if z is None else np.where(free, 0.0, z)
    if block_diagonal is None:
        diag = A.diagonal()
        inv_diag = np.where(diag > 0, 1.0 / np.where(diag > 0, diag, 1.0), 0.0) * filt

        def precondition(residual):
            return inv_diag * residual
    else:
        mask = filt.reshape(-1, 3)
        inv_blocks = np.linalg.inv(block_diagonal) * mask[:, :, None] * mask[:, None, :]

        def precondition(residual):
            return np.einsum("nij,nj->ni", inv_blocks, residual.reshape(-1, 3)).ravel()
    sb = b * filt
    delta0 = float(sb @ precondition(sb))
    r = (b - A @ dv) * filt
    c = precondition(r)
    delta = float(r @ c)
    iterations = 0
    if delta0 == 0.0:
        return dv, 0
    threshold = tol * tol * delta0
    while delta > threshold and iterations < max_iter:
        q = (A @ c) * filt
        cq = float(c @ q)
        if cq <= 0:  # not positive definite along c: stop with the best iterate
            break
        alpha = delta / cq
        dv += alpha * c
        r -= alpha * q
        s = precondition(r)
        delta_old, delta = delta, float(r @ s)
        c = s + (delta / delta_old) * c
        iterations += 1
    return dv, iterations


@dataclass(frozen=True, eq=False)
class _FreeStructure:
    """CSR structure of the free block A_ff and where its values sit in the block list."""

    particles: np.ndarray  # free particles, shape (nf,)
    dofs: np.ndarray  # their degrees of freedom, shape (3 nf,)
    indptr: np.ndarray
    indices: np.ndarray
    gather: np.ndarray  # A_ff.data = blocks.reshape(-1)[gather]
    diagonal: np.ndarray  # block index of (i, i) for every free particle
    kept: np.ndarray  # blocks coupling two free particles, in pattern order
    kept_rows: np.ndarray  # their free block-row and block-column indices
    kept_cols: np.ndarray


def _free_structure(pattern, free_particles):
    """The :class:`_FreeStructure` of ``pattern`` for the mask ``free_particles`` (memoised)."""
    key = free_particles.tobytes()
    cached = pattern.cache.get(key)
    if cached is not None:
        return cached
    n = pattern.n
    particles = np.flatnonzero(free_particles)
    nf = particles.size
    new_index = np.full(n, -1, dtype=np.int64)
    new_index[particles] = np.arange(nf)
    block_row = np.repeat(np.arange(n), np.diff(pattern.indptr))
    kept = np.flatnonzero(free_particles[block_row] & free_particles[pattern.indices])  # row-major order
    rows, cols = new_index[block_row[kept]], new_index[pattern.indices[kept]]
    indptr, indices, gather = _block_csr_structure(kept, rows, cols, nf)
    structure = _FreeStructure(
        particles=particles, dofs=(3 * particles[:, None] + _AXES).ravel(),
        indptr=indptr, indices=indices, gather=gather, diagonal=pattern.diagonal[particles],
        kept=kept, kept_rows=rows, kept_cols=cols)
    pattern.cache[key] = structure
    return structure


def _block_csr_structure(entries, rows, cols, n_rows):
    """CSR structure of the matrix whose 3x3 block ``(rows[k], cols[k])`` is ``values[entries[k]]``.

    Returns ``indptr``, ``indices`` and ``gather`` such that
    ``csr_matrix((values.reshape(-1)[gather], indices, indptr))`` is that
    matrix, with sorted column indices (the pairs must be distinct).
    """
    a, b = _AXES[None, :, None], _AXES[None, None, :]
    shape = (rows.size, 3, 3)
    dof_rows = np.broadcast_to(3 * rows[:, None, None] + a, shape).ravel()
    dof_cols = np.broadcast_to(3 * cols[:, None, None] + b, shape).ravel()
    source = (9 * np.asarray(entries)[:, None, None] + 3 * a + b).ravel()
    order = np.lexsort((dof_cols, dof_rows))
    indptr = np.concatenate([[0], np.cumsum(np.bincount(dof_rows, minlength=3 * n_rows))])
    return indptr.astype(np.int32), dof_cols[order].astype(np.int32), source[order]


@dataclass(frozen=True, eq=False)
class BlockSum:
    """A matrix each of whose 3x3 blocks is a fixed sum of blocks of ``A``.

    Attributes
    ----------
    summation : scipy.sparse.csr_matrix, shape (n_sums, n_blocks)
        0/1 matrix: row ``k`` sums the blocks of ``A`` (block list of
        :class:`animlib.cloth.SparsityPattern`) that make the ``k``-th block.
    indptr, indices, gather : ndarray of int
        CSR structure of the result, and where each stored entry sits in the
        summed blocks (``sums.reshape(-1)[gather]``).
    shape : tuple of int
        ``(3 rows, 3 columns)`` of blocks.

    See Also
    --------
    CoarseSpace, course/10_cloth.ipynb
    """

    summation: sp.csr_matrix
    indptr: np.ndarray
    indices: np.ndarray
    gather: np.ndarray
    shape: tuple

    @classmethod
    def from_pairs(cls, block_rows, block_cols, kept, n_blocks, shape):
        """The sums over the blocks ``kept`` (indices into the block list, ``n_blocks`` in all)
        that fall on the result's block ``(block_rows[k], block_cols[k])``; ``shape`` in blocks."""
        pairs = block_rows * shape[1] + block_cols
        unique, target = np.unique(pairs, return_inverse=True)
        summation = sp.csr_matrix((np.ones(pairs.size), (target.ravel(), kept)),
                                  shape=(unique.size, n_blocks))
        indptr, indices, gather = _block_csr_structure(np.arange(unique.size), unique // shape[1],
                                                       unique % shape[1], shape[0])
        return cls(summation=summation, indptr=indptr, indices=indices, gather=gather,
                   shape=(3 * shape[0], 3 * shape[1]))

    def matrix(self, blocks):
        """The matrix (CSR) from all the 3x3 blocks of ``A``, shape (n_blocks, 3, 3) (one sparse product)."""
        sums = self.summation @ blocks.reshape(-1, 9)
        return sp.csr_matrix((sums.reshape(-1)[self.gather], self.indices, self.indptr),
                             shape=self.shape)


@dataclass(frozen=True, eq=False)
class CoarseSpace:
    """Aggregates of free particles and the operators of the two-level preconditioner.

    Attributes
    ----------
    aggregates : ndarray of int, shape (nf,)
        Aggregate of every free particle (in :func:`free_system` order).
    prolongation : scipy.sparse.csr_matrix, shape (3 nf, 3 na)
        :math:`Z`: copies an aggregate's x, y, z value to its particles
        (piecewise-constant translations).
    restriction : scipy.sparse.csr_matrix, shape (3 na, 3 nf)
        :math:`Z^T`.
    coarse : BlockSum
        :math:`A_c = Z^T A_{ff} Z` (shape (3 na, 3 na)) as sums of the 3x3
        blocks of ``A`` that couple free particles.
    restricted : BlockSum
        :math:`Z^T A_{ff}` (shape (3 na, 3 nf)), for :func:`deflated_pcg`.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.
    """

    aggregates: np.ndarray
    prolongation: sp.csr_matrix
    restriction: sp.csr_matrix
    coarse: BlockSum
    restricted: BlockSum

    @property
    def n_aggregates(self) -> int:
        """Number of aggregates ``na``."""
        return int(self.prolongation.shape[1] // 3)

    def coarse_matrix(self, blocks):
        """:math:`Z^T A_{ff} Z` (CSR) from all the 3x3 blocks of ``A``, shape (n_blocks, 3, 3) (one sparse product)."""
        return self.coarse.matrix(blocks)

    def restricted_matrix(self, blocks):
        """:math:`Z^T A_{ff}` (CSR) from all the 3x3 blocks of ``A``, shape (n_blocks, 3, 3) (one sparse product)."""
        return self.restricted.matrix(blocks)


def coarse_space(params, spacing=4.0):
    """Aggregate the free particles into cells of ``spacing`` rest lengths for the deflated and two-level PCG.

    The free particles are grouped by the cubic cell of side
    :math:`H = \\text{spacing}\\cdot L_s` (:math:`L_s` the median rest length
    of the structural springs) that holds their rest position; each aggregate
    contributes the three translations of its particles to the coarse space
    :math:`Z` (unsmoothed aggregation).  Computed once per set of pinned
    particles and spacing, memoised on the pattern of :func:`animlib.cloth.precompute`.

    Parameters
    ----------
    params : Params
    spacing : float
        Cell side in rest lengths, > 0 (4: up to 16 particles an aggregate
        on a grid).

    Returns
    -------
    CoarseSpace

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    block_jacobi_pcg, course/10_cloth.ipynb

    Examples
    --------
    >>> from animlib.cloth import build_grid_cloth
    >>> _, params = build_grid_cloth((8, 8), pinned="top_corners")
    >>> space = coarse_space(params)
    >>> space.n_aggregates, space.prolongation.shape
    (4, (186, 12))
    """
    spacing = check_scalar(spacing, "spacing", low=0.0, low_inclusive=False)
    free_particles = params.inv_mass > 0
    key = (free_particles.tobytes(), "coarse", float(spacing))
    pattern = precompute(params).pattern
    cached = pattern.cache.get(key)
    if cached is not None:
        return cached
    structure = _free_structure(pattern, free_particles)
    rest = params.rest_positions[structure.particles]
    structural = params.rest_lengths[params.kinds == 0]
    length = float(np.median(structural if structural.size else params.rest_lengths))
    cells = np.floor((rest - rest.min(axis=0)) / (spacing * length) + 1e-9).astype(np.int64)
    _, aggregates = np.unique(cells, axis=0, return_inverse=True)
    aggregates = aggregates.ravel()
    nf, na = structure.particles.size, int(aggregates.max()) + 1
    fine_dofs = (3 * np.arange(nf)[:, None] + _AXES).ravel()
    coarse_dofs = (3 * aggregates[:, None] + _AXES).ravel()
    prolongation = sp.csr_matrix((np.ones(3 * nf), (fine_dofs, coarse_dofs)), shape=(3 * nf, 3 * na))
    n_blocks, rows = pattern.indices.size, aggregates[structure.kept_rows]
    space = CoarseSpace(
        aggregates=aggregates, prolongation=prolongation, restriction=prolongation.T.tocsr(),
        coarse=BlockSum.from_pairs(rows, aggregates[structure.kept_cols], structure.kept, n_blocks, (na, na)),
        restricted=BlockSum.from_pairs(rows, structure.kept_cols, structure.kept, n_blocks, (na, nf)))
    pattern.cache[key] = space
    return space


def _inverse_3x3(blocks):
    """Inverses of a stack of 3x3 matrices by the adjugate (several times faster than ``np.linalg.inv``)."""
    a, b, c = blocks[:, 0, 0], blocks[:, 0, 1], blocks[:, 0, 2]
    d, e, f = blocks[:, 1, 0], blocks[:, 1, 1], blocks[:, 1, 2]
    g, h, i = blocks[:, 2, 0], blocks[:, 2, 1], blocks[:, 2, 2]
    adjugate = np.stack([e * i - f * h, c * h - b * i, b * f - c * e,
                         f * g - d * i, a * i - c * g, c * d - a * f,
                         d * h - e * g, b * g - a * h, a * e - b * d], axis=1).reshape(-1, 3, 3)
    determinant = a * adjugate[:, 0, 0] + b * adjugate[:, 1, 0] + c * adjugate[:, 2, 0]
    return adjugate / determinant[:, None, None]


def free_system(state, params, dt, definite=True):
    """The Baraff–Witkin system restricted to the free particles, as CSR.

    With :math:`\\Delta\\mathbf{v}_i = 0` for every pinned particle (the
    constraint the paper's filter imposes), the system
    :math:`A\\,\\Delta\\mathbf{v} = \\mathbf{b}` of :func:`assemble_system`
    reduces to its free block

    .. math::

        A_{ff}\\,\\Delta\\mathbf{v}_f = \\mathbf{b}_f,

    symmetric positive definite when ``definite`` (the mass matrix plus
    positive semi-definite spring terms).  The CSR structure is computed once
    per set of pinned particles and memoised on the pattern of :func:`animlib.cloth.precompute`; a call only
    assembles the blocks and gathers their values.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        :math:`h` in s.
    definite : bool
        As in :func:`assemble_system`.

    Returns
    -------
    A : scipy.sparse.csr_matrix, shape (3 nf, 3 nf)
        :math:`A_{ff}`, rows in the order of ``free_particles`` and then x, y, z.
    b : ndarray, shape (3 nf,)
    block_diagonal : ndarray, shape (nf, 3, 3)
        The diagonal 3x3 blocks of ``A`` (for :func:`block_jacobi_pcg`).
    free_particles : ndarray of int, shape (nf,)
        Indices of the free particles.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    assemble_system, block_jacobi_pcg, course/10_cloth.ipynb

    Examples
    --------
    >>> from animlib.cloth import build_grid_cloth
    >>> state, params = build_grid_cloth((3, 3), pinned="top_corners")
    >>> A, b, blocks, free = free_system(state, params, 0.01)
    >>> A.shape, free.size
    ((21, 21), 7)
    """
    _check_state(state, params)
    dt = check_time_step(dt)
    blocks, b = _assemble_blocks(state, params, dt, definite)
    structure = _free_structure(precompute(params).pattern, params.inv_mass > 0)
    size = structure.dofs.size
    A = sp.csr_matrix((blocks.reshape(-1)[structure.gather], structure.indices, structure.indptr),
                      shape=(size, size))
    return A, b[structure.dofs], blocks[structure.diagonal], structure.particles


def block_jacobi_pcg(A, b, block_diagonal, tol=1e-3, max_iter=1000, x0=None, coarse=None):
    """Conjugate gradients on an SPD system, preconditioned by its 3x3 diagonal blocks (and a coarse space).

    The preconditioner is block Jacobi, :math:`P = \\operatorname{blockdiag}(A_{ii})`,
    or, given ``coarse = (Z, A_c)``, the two-level additive preconditioner

    .. math::

        B = P^{-1} + Z A_c^{-1} Z^T, \\qquad A_c = Z^T A Z,

    symmetric positive definite whenever :math:`Z` has full column rank; the
    coarse correction removes the smooth, slowly converging error that block
    Jacobi leaves (on the 64x64 benchmark cloth about 25 instead of 289 iterations).

    Stops at the first iterate whose residual :math:`\\mathbf{r}` satisfies
    Baraff & Witkin's test in the preconditioned norm, relative to the
    right-hand side (not to the first residual, so a warm start ``x0`` does not
    loosen it):

    .. math::

        \\mathbf{r}^T P^{-1}\\mathbf{r} \\le \\varepsilon^2\\,\\mathbf{b}^T P^{-1}\\mathbf{b},
        \\qquad P = \\operatorname{blockdiag}(A_{ii}), \\quad \\varepsilon = \\text{tol},

    or after ``max_iter`` iterations.  With ``x0 = 0`` the iterates equal
    :func:`filtered_pcg`'s on a system without constraints.

    Parameters
    ----------
    A : sparse matrix, shape (N, N)
        Symmetric positive definite, ``N`` a multiple of 3.
    b : ndarray, shape (N,)
    block_diagonal : ndarray, shape (N // 3, 3, 3)
        The diagonal blocks of ``A``, each positive definite.
    tol : float
        :math:`\\varepsilon`.
    max_iter : int
    x0 : ndarray, shape (N,), optional
        Initial guess (default 0).
    coarse : tuple (Z, A_c), optional
        Prolongation ``Z`` (sparse, shape (N, Nc)) and the coarse matrix
        ``A_c`` (sparse, shape (Nc, Nc), normally :math:`Z^T A Z`; any SPD
        matrix gives a valid preconditioner).  The stopping test stays in the
        block-Jacobi norm, so tolerances mean the same with and without it.

    Returns
    -------
    x : ndarray, shape (N,)
    iterations : int
        The test above holds on return unless ``iterations == max_iter``.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    filtered_pcg, free_system, course/10_cloth.ipynb

    Examples
    --------
    >>> A = sp.csr_matrix(np.diag([2., 2, 2, 4, 4, 4]) + 0.5 * np.eye(6, k=3) + 0.5 * np.eye(6, k=-3))
    >>> blocks = np.stack([2 * np.eye(3), 4 * np.eye(3)])
    >>> x, _ = block_jacobi_pcg(A, np.ones(6), blocks, tol=1e-12)
    >>> np.round(A @ x, 10).tolist()
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    """
    block_diagonal, b, x0, tol, max_iter = _check_pcg(A, b, block_diagonal, x0, tol, max_iter)
    size = b.size
    inverse = _block_inverse(block_diagonal)
    if coarse is None:
        def precondition(residual):
            """(B r, r^T P^-1 r): the preconditioned residual and the stopping test's quantity."""
            jacobi = inverse @ residual
            return jacobi, float(residual @ jacobi)
    else:
        prolongation, coarse_matrix = coarse
        coarse_solve = _coarse_solver(coarse_matrix)
        # P^-1 r and Z^T r in one sparse product: stack P^-1 on Z^T
        restriction = sp.csr_matrix(prolongation.T)
        stacked = sp.csr_matrix((np.concatenate([inverse.data, restriction.data]),
                                 np.concatenate([inverse.indices, restriction.indices]),
                                 np.concatenate([inverse.indptr, inverse.indptr[-1] + restriction.indptr[1:]])),
                                shape=(size + restriction.shape[0], size))

        def precondition(residual):
            """(B r, r^T P^-1 r): the preconditioned residual and the stopping test's quantity."""
            both = stacked @ residual
            jacobi = both[:size]
            test = float(residual @ jacobi)
            jacobi += prolongation @ coarse_solve(both[size:])  # in place: `both` is new every call
            return jacobi, test

    x = np.zeros_like(b) if x0 is None else np.array(x0, dtype=float)
    r = b - A @ x if x0 is not None else b.copy()
    return _pcg(A, x, r, precondition, tol * tol * float(b @ (inverse @ b)), max_iter)


def deflated_pcg(A, b, block_diagonal, prolongation, tol=1e-3, max_iter=1000, x0=None, *,
                 restricted=None, coarse_matrix=None):
    """Deflated conjugate gradients, block-Jacobi preconditioned, on an SPD system.

    Deflation (Nicolaides 1987; Saad, Yeung, Erhel & Guyomarc'h 2000)
    solves exactly on the coarse space :math:`\\operatorname{range}(Z)` and
    runs preconditioned CG on what is left: with :math:`E = Z^T A Z`,

    .. math::

        \\mathbf{x}_0 = \\tilde{\\mathbf{x}} + Z E^{-1} Z^T (\\mathbf{b} - A\\tilde{\\mathbf{x}}),
        \\qquad
        \\mathbf{p}_{k+1} = \\mathbf{z}_{k+1} + \\beta_k \\mathbf{p}_k
            - Z E^{-1} (A Z)^T \\mathbf{z}_{k+1},
        \\quad \\mathbf{z} = P^{-1}\\mathbf{r},

    so every residual is orthogonal to :math:`Z` and every search direction
    :math:`A`-orthogonal to it: the smooth error that block Jacobi leaves is
    never searched for again.  Per iteration this costs one product with
    :math:`(AZ)^T` and one coarse solve more than block Jacobi, the same as the
    additive two-level preconditioner of :func:`block_jacobi_pcg`, and it
    needs fewer iterations (on the 64x64 benchmark cloth about 18 instead of 26).

    Stops at the first iterate whose residual satisfies Baraff & Witkin's test
    in the block-Jacobi norm relative to the right-hand side, exactly as
    :func:`block_jacobi_pcg`:
    :math:`\\mathbf{r}^T P^{-1}\\mathbf{r} \\le \\varepsilon^2\\,\\mathbf{b}^T P^{-1}\\mathbf{b}`.

    Parameters
    ----------
    A : sparse matrix, shape (N, N)
        Symmetric positive definite, ``N`` a multiple of 3.
    b : ndarray, shape (N,)
    block_diagonal : ndarray, shape (N // 3, 3, 3)
        The diagonal blocks of ``A``, each positive definite.
    prolongation : sparse matrix, shape (N, Nc)
        :math:`Z`, full column rank (for example ``coarse_space(...).prolongation``).
    tol : float
        :math:`\\varepsilon`.
    max_iter : int
    x0 : ndarray, shape (N,), optional
        Initial guess :math:`\\tilde{\\mathbf{x}}` (default 0).
    restricted : sparse matrix, shape (Nc, N), optional
        :math:`Z^T A = (AZ)^T` if already known (:meth:`CoarseSpace.restricted_matrix`);
        computed otherwise.
    coarse_matrix : sparse matrix, shape (Nc, Nc), optional
        :math:`E = Z^T A Z` if already known (:meth:`CoarseSpace.coarse_matrix`);
        computed otherwise.

    Returns
    -------
    x : ndarray, shape (N,)
    iterations : int
        The test above holds on return unless ``iterations == max_iter``.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    block_jacobi_pcg, coarse_space, course/10_cloth.ipynb

    Examples
    --------
    >>> A = sp.csr_matrix(np.diag([2., 2, 2, 4, 4, 4]) + 0.5 * np.eye(6, k=3) + 0.5 * np.eye(6, k=-3))
    >>> blocks = np.stack([2 * np.eye(3), 4 * np.eye(3)])
    >>> Z = sp.csr_matrix(np.vstack([np.eye(3), np.eye(3)]))  # one aggregate: the translations
    >>> x, _ = deflated_pcg(A, np.ones(6), blocks, Z, tol=1e-12)
    >>> np.round(A @ x, 10).tolist()
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    """
    block_diagonal, b, x0, tol, max_iter = _check_pcg(A, b, block_diagonal, x0, tol, max_iter)
    size = b.size
    if not sp.issparse(prolongation) or prolongation.ndim != 2 or prolongation.shape[0] != size:
        raise ValueError(f"Expected `prolongation` to be a sparse matrix with {size} rows, got "
                         f"{type(prolongation).__name__} of shape {getattr(prolongation, 'shape', None)}")
    prolongation = sp.csr_matrix(prolongation)
    n_coarse = prolongation.shape[1]
    if restricted is None:
        restricted = sp.csr_matrix(prolongation.T) @ A
    elif restricted.shape != (n_coarse, size):
        raise ValueError(f"Expected `restricted` to have shape ({n_coarse}, {size}), got {restricted.shape}")
    restricted = sp.csr_matrix(restricted)
    if coarse_matrix is None:
        coarse_matrix = restricted @ prolongation
    elif coarse_matrix.shape != (n_coarse, n_coarse):
        raise ValueError(f"Expected `coarse_matrix` to have shape ({n_coarse}, {n_coarse}), "
                         f"got {coarse_matrix.shape}")
    coarse_solve = _coarse_solver(coarse_matrix)
    inverse = _block_inverse(block_diagonal)

    def precondition(residual):
        """(P^-1 r, r^T P^-1 r)."""
        jacobi = inverse @ residual
        return jacobi, float(residual @ jacobi)

    def deflate(z):
        """Z E^-1 (AZ)^T z: the part of z that is not A-orthogonal to Z."""
        return prolongation @ coarse_solve(restricted @ z)

    x = np.zeros_like(b) if x0 is None else np.array(x0, dtype=float)
    r = b - A @ x if x0 is not None else b.copy()
    correction = prolongation @ coarse_solve(prolongation.T @ r)  # x_0: exact on range(Z)
    x += correction
    r -= A @ correction
    return _pcg(A, x, r, precondition, tol * tol * float(b @ (inverse @ b)), max_iter, deflate)


def _check_pcg(A, b, block_diagonal, x0, tol, max_iter):
    """The checked arguments shared by the PCG solvers."""
    block_diagonal = check_array(block_diagonal, "block_diagonal", (None, 3, 3))
    size = 3 * block_diagonal.shape[0]
    b = check_array(b, "b", (size,))
    if A.shape != (size, size):
        raise ValueError(f"Expected `A` to have shape ({size}, {size}), got {A.shape}")
    if x0 is not None:
        x0 = check_array(x0, "x0", (size,))
    tol = check_scalar(tol, "tol", low=0.0, low_inclusive=False)
    max_iter = check_scalar(max_iter, "max_iter", low=0, integer=True)
    return block_diagonal, b, x0, tol, max_iter


@lru_cache(maxsize=8)
def _block_diagonal_structure(nb):
    """CSR ``indices, indptr`` of a 3x3 block-diagonal matrix of ``nb`` blocks (read-only, shared)."""
    indices = np.repeat((3 * np.arange(nb)[:, None] + _AXES).reshape(nb, 1, 3), 3, axis=1).reshape(-1)
    indptr = np.arange(0, 9 * nb + 1, 3)
    indices, indptr = indices.astype(np.int32), indptr.astype(np.int32)
    indices.flags.writeable = indptr.flags.writeable = False
    return indices, indptr


def _block_inverse(block_diagonal):
    """:math:`P^{-1} = \\operatorname{blockdiag}(A_{ii})^{-1}` as CSR (row 3i + a holds inv_i[a, :])."""
    nb = block_diagonal.shape[0]
    indices, indptr = _block_diagonal_structure(nb)
    return sp.csr_matrix((_inverse_3x3(block_diagonal).reshape(-1), indices, indptr), shape=(3 * nb, 3 * nb))


BANDED_FILL = 4
"""A coarse matrix is factorised in band storage when that holds at most this many
times its number of stored entries (otherwise by SuperLU)."""


def _coarse_solver(matrix):
    """``solve(rhs)`` with the SPD coarse matrix.

    Aggregates numbered along the cloth give a banded matrix (bandwidth about
    3 x the aggregates of one row of the grid): then LAPACK's banded Cholesky
    (``dpbtrf``/``dpbtrs``; on the benchmark cloth 0.3 ms to factorise and
    0.02 ms a solve against SuperLU's 1.6 ms and 0.06 ms). Otherwise, or if the
    banded factorisation finds the matrix not positive definite, SuperLU.
    """
    csr = sp.csr_matrix(matrix)
    if not csr.has_canonical_format:  # duplicates summed (sorting costs more than the factorisation)
        csr = csr.copy()
        csr.sum_duplicates()
    coo = csr.tocoo()
    n = coo.shape[0]
    upper = coo.row <= coo.col
    rows, cols = coo.row[upper], coo.col[upper]
    width = int((cols - rows).max()) if rows.size else 0
    if (width + 1) * n <= BANDED_FILL * max(coo.nnz, n):
        band = np.zeros((width + 1, n))
        band[width + rows - cols, cols] = coo.data[upper]  # LAPACK upper band storage
        factor, info = dpbtrf(band)
        if info == 0:
            return lambda rhs: dpbtrs(factor, rhs)[0]
    return spla.splu(sp.csc_matrix(matrix), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options={"SymmetricMode": True}).solve


def _pcg(A, x, r, precondition, threshold, max_iter, deflate=None):
    """Preconditioned CG from ``x`` with residual ``r`` (both updated in place) until
    ``precondition``'s test quantity is at most ``threshold``; ``deflate(z)``, if
    given, is removed from every new search direction (:func:`deflated_pcg`)."""
    s, test = precondition(r)
    delta = float(r @ s)
    c = s - deflate(s) if deflate is not None else s.copy()
    step = np.empty_like(c)
    iterations = 0
    while test > threshold and iterations < max_iter:
        q = A @ c
        cq = float(c @ q)
        if cq <= 0:  # A not positive definite along c (only through round-off): stop
            break
        alpha = delta / cq
        x += np.multiply(c, alpha, out=step)
        r -= np.multiply(q, alpha, out=q)
        s, test = precondition(r)
        delta_old, delta = delta, float(r @ s)
        c *= delta / delta_old
        c += s
        if deflate is not None:
            c -= deflate(s)
        iterations += 1
    return x, iterations


def implicit_solve(state, params, dt):
    """One Baraff–Witkin implicit Euler step (no collisions, no validation).

    Prefer :func:`animlib.cloth.step` (validates, resolves collisions, detects
    blow-ups).  Solves the free block (:func:`free_system`) with
    ``params.linear_solver``: ``"deflated"`` (the default:
    :func:`deflated_pcg` with the coarse space of :func:`coarse_space`,
    spacing ``params.coarse_spacing``, its matrices rebuilt from the current
    blocks every step), ``"two_level"`` (:func:`block_jacobi_pcg` with the
    same coarse space as an additive correction), ``"block_jacobi"`` (the
    same PCG without a coarse space), each to
    ``params.cg_tol`` in at most ``params.cg_max_iter`` iterations from
    :math:`\\Delta\\mathbf{v} = 0` (deflation: from its exact coarse part), or ``"direct"`` (SuperLU, minimum-degree
    ordering on :math:`A + A^T`).  Returns the new positions and velocities and
    the CG iteration count (0 for the direct solver).

    A warm start from the previous step's :math:`\\Delta\\mathbf{v}` is not used:
    on the benchmark's falling cloth its residual was about 2.5 times
    :math:`\\lVert\\mathbf{b}\\rVert`, worse than zero.

    Parameters
    ----------
    state : State
    params : Params
    dt : float
        :math:`h` in s.

    Returns
    -------
    positions, velocities : ndarray, shape (n, 3)
        After the step.
    iterations : int
        CG iterations (0 for the direct solver).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.
    """
    blocks, b_full = _assemble_blocks(state, params, dt, True)
    structure = _free_structure(precompute(params).pattern, params.inv_mass > 0)
    size = structure.dofs.size
    A = sp.csr_matrix((blocks.reshape(-1)[structure.gather], structure.indices, structure.indptr), shape=(size, size))
    b = b_full[structure.dofs]
    free_particles = structure.particles
    if params.linear_solver == "direct":
        lu = spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
        dv, iterations = lu.solve(b), 0
    elif params.linear_solver == "deflated":
        space = coarse_space(params, params.coarse_spacing)
        dv, iterations = deflated_pcg(A, b, blocks[structure.diagonal], space.prolongation, tol=params.cg_tol,
                                      max_iter=params.cg_max_iter, restricted=space.restricted_matrix(blocks),
                                      coarse_matrix=space.coarse_matrix(blocks))
    else:
        coarse = None
        if params.linear_solver == "two_level":
            space = coarse_space(params, params.coarse_spacing)
            coarse = (space.prolongation, space.coarse_matrix(blocks))
        dv, iterations = block_jacobi_pcg(A, b, blocks[structure.diagonal], tol=params.cg_tol,
                                          max_iter=params.cg_max_iter, coarse=coarse)
    v_new = state.velocities.copy()
    v_new[free_particles] += dv.reshape(-1, 3)
    x_new = state.positions + dt * v_new
    return x_new, v_new, iterations
