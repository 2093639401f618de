"""Derived data of a cloth: incidence, sparsity pattern, spring colouring.

Everything here depends only on the springs and the number of particles, never
on the physics (stiffness, masses, damping). :func:`precompute` builds it once
per spring array and memoises it on that array (which :func:`make_params`
makes read-only, so the memo cannot go stale); a new spring array gets a new
:class:`Topology`. The physics lives in :class:`~animlib.cloth.Params`, which
holds no derived fields: ``dataclasses.replace(params, stiffness=...)`` is
always consistent. The largest frequency that the stability limits need is
memoised the same way per ``Params`` object
(:func:`animlib.cloth.largest_frequency`).

See Also
--------
course/10_cloth.ipynb : the cloth chapter.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .._validation import check_indices, check_scalar

__all__ = ["SparsityPattern", "Topology", "build_pattern", "build_topology", "precompute"]


@dataclass(frozen=True, eq=False)
class SparsityPattern:
    """Block-CSR structure of the implicit system and its scatter matrix.

    Attributes
    ----------
    indptr, indices : ndarray of int
        Block-row pointers and block-column indices (n x n blocks).
    diagonal : ndarray of int, shape (n,)
        Position of block ``(i, i)`` in the block list.
    scatter : scipy.sparse.csr_matrix, shape (n_blocks, s)
        ``+1`` at the two diagonal blocks and ``-1`` at the two off-diagonal
        blocks touched by each spring: ``blocks = scatter @ B.reshape(s, 9)``.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.
    """

    indptr: np.ndarray
    indices: np.ndarray
    diagonal: np.ndarray
    scatter: sp.csr_matrix
    n: int
    cache: dict = field(default_factory=dict, repr=False)


def build_pattern(springs, n):
    """Precompute the block sparsity pattern of :math:`M - h\\,\\partial f/\\partial v - h^2\\,\\partial f/\\partial x`.

    Parameters
    ----------
    springs : (s, 2) ndarray of int
    n : int
        Number of particles.

    Returns
    -------
    SparsityPattern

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
    >>> pattern = build_pattern(np.array([[0, 1], [1, 2]]), 3)
    >>> pattern.indptr.tolist(), pattern.indices.tolist()
    ([0, 2, 5, 7], [0, 1, 0, 1, 2, 1, 2])
    """
    n = check_scalar(n, "n", low=1, integer=True)
    springs = check_indices(springs, "springs", n, shape=(None, 2))
    s = springs.shape[0]
    i, j = springs[:, 0], springs[:, 1]
    rows = np.concatenate([np.arange(n), i, j, i, j])
    cols = np.concatenate([np.arange(n), i, j, j, i])
    keys = rows * n + cols
    unique, inverse = np.unique(keys, return_inverse=True)
    block_rows = unique // n
    indices = (unique % n).astype(np.int64)
    indptr = np.concatenate([[0], np.cumsum(np.bincount(block_rows, minlength=n))]).astype(np.int64)
    diagonal = inverse[:n]
    entry_block = inverse[n:]
    entry_spring = np.tile(np.arange(s), 4)
    entry_sign = np.concatenate([np.ones(2 * s), -np.ones(2 * s)])
    scatter = sp.csr_matrix((entry_sign, (entry_block, entry_spring)), shape=(unique.size, s))
    return SparsityPattern(indptr=indptr, indices=indices, diagonal=diagonal, scatter=scatter, n=n)


def _incidence(springs, n):
    """Sparse (n, s) matrix B with +1 at (i, s) and -1 at (j, s): f = B @ f_spring."""
    s = springs.shape[0]
    rows = np.concatenate([springs[:, 0], springs[:, 1]])
    cols = np.concatenate([np.arange(s), np.arange(s)])
    vals = np.concatenate([np.ones(s), -np.ones(s)])
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, s))


def _edge_colors(springs, n):
    """Greedy edge colouring: groups of springs that share no particle.

    Sequential by nature (each spring takes the smallest colour free at both
    ends); run once at set-up.  Within a group, Provot's corrections are
    independent and can be applied at once.
    """
    used = [set() for _ in range(n)]
    color = np.empty(springs.shape[0], dtype=np.int64)
    for k, (i, j) in enumerate(springs.tolist()):
        taken = used[i] | used[j]
        c = 0
        while c in taken:
            c += 1
        color[k] = c
        used[i].add(c)
        used[j].add(c)
    return tuple(np.flatnonzero(color == c) for c in range(int(color.max()) + 1))



@dataclass(frozen=True, eq=False)
class Topology:
    """Derived, physics-free data of a spring set (build it with :func:`build_topology`).

    Attributes
    ----------
    incidence : scipy.sparse.csr_matrix, shape (n, s)
        :math:`B` with ``+1`` at ``(i, k)`` and ``-1`` at ``(j, k)`` for spring
        ``k = (i, j)``: per-particle forces are ``B @ f_spring``.
    difference : scipy.sparse.csr_matrix, shape (s, n)
        :math:`-B^T`: ``difference @ x`` gives ``x_j - x_i`` per spring.
    pattern : SparsityPattern
        Block structure of the implicit system.
    colors : tuple of ndarray
        Groups of springs that share no particle (Provot's parallel sweeps).

    See Also
    --------
    precompute : the memoised builder the steps call.
    """

    incidence: sp.csr_matrix
    difference: sp.csr_matrix
    pattern: SparsityPattern
    colors: tuple


def build_topology(springs, n):
    """Build the :class:`Topology` of ``springs`` over ``n`` particles (no memo).

    Parameters
    ----------
    springs : (s, 2) ndarray of int
    n : int

    Returns
    -------
    Topology

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    precompute : the memoised version.

    Examples
    --------
    >>> topology = build_topology(np.array([[0, 1], [1, 2]]), 3)
    >>> topology.incidence.toarray().tolist(), len(topology.colors)
    ([[1.0, 0.0], [-1.0, 1.0], [0.0, -1.0]], 2)
    """
    n = check_scalar(n, "n", low=1, integer=True)
    springs = check_indices(springs, "springs", n, shape=(None, 2))
    incidence = _incidence(springs, n)
    return Topology(incidence=incidence, difference=(-incidence.T).tocsr(),
                    pattern=build_pattern(springs, n), colors=_edge_colors(springs, n))


_MEMO = {}


def precompute(params):
    """The :class:`Topology` of ``params.springs``, built on first use and memoised.

    The memo is keyed on the (read-only) spring array itself, so parameter sets
    made with :func:`dataclasses.replace` that keep the springs share it (and
    the free-particle structures cached on its pattern), and a new spring
    array gets a new one. Call it once after building a cloth to pay the
    set-up cost up front; every step calls it again for free.

    Parameters
    ----------
    params : Params

    Returns
    -------
    Topology

    See Also
    --------
    build_topology : the builder without the memo.

    Examples
    --------
    >>> from animlib.cloth import build_grid_cloth
    >>> _, params = build_grid_cloth((3, 3))
    >>> precompute(params) is precompute(params)
    True
    """
    springs = params.springs
    n = int(params.mass.shape[0])
    key = (id(springs), n)
    hit = _MEMO.get(key)
    if hit is not None and hit[0]() is springs:
        return hit[1]
    topology = build_topology(springs, n)
    _MEMO[key] = (weakref.ref(springs), topology)
    weakref.finalize(springs, _MEMO.pop, key, None)
    return topology
