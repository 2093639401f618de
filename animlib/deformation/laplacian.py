r"""Laplacian coordinates (拉普拉斯坐标), Laplacian editing and as-rigid-as-possible deformation.

The sheet's principle: *the Laplacian coordinates of the points after the
deformation should be as close as possible to those before it*.  With the
mesh Laplacian :math:`L` (uniform or cotangent weights) the differential or
δ-coordinates of a vertex are

.. math:: \delta_i = v_i - \frac{\sum_{j \in N(i)} w_{ij} v_j}{\sum_{j \in N(i)} w_{ij}},

and Laplacian editing (Sorkine et al. 2004) solves the least-squares problem

.. math:: \min_{x} \lVert \Delta x - \delta \rVert^2
          \quad\text{subject to}\quad x_c = \text{given for } c \in H \cup F,

for the handle vertices :math:`H` (moved by the user) and the fixed vertices
:math:`F` (anchored); every other vertex is in the region of interest.  With
the constrained vertices eliminated the normal equations
:math:`\Delta_f^T \Delta_f\, x_f = \Delta_f^T(\delta - \Delta_c x_c)` have a
constant matrix: :class:`LaplacianEditor` factorises it once and each drag of
the handles is one back-substitution.

Plain Laplacian editing keeps δ in its original orientation, so a rotated
region shears its details (the rotation artefact).  As-rigid-as-possible
(ARAP, Sorkine & Alexa 2007) alternates a local step (the best rotation
:math:`R_i` of each vertex's spokes, from an SVD) and a global step (one
prefactorised Poisson solve), see :class:`ARAPEditor`.

Matrices follow libigl's conventions: :func:`laplacian_matrix` is symmetric
with off-diagonal weights :math:`w_{ij}` and diagonal :math:`-\sum_j w_{ij}`
(negative semi-definite), like ``igl.cotmatrix``.  The sparse factorisation is
CHOLMOD's Cholesky from the self-contained ``cholespy`` wheel when it is
installed (scikit-sparse needs SuiteSparse built from source), SciPy's SuperLU
(``scipy.sparse.linalg.splu``) otherwise or on request (``solver=``).  The chapter notebook is ``course/13_deformation.ipynb``.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from animlib._validation import check_array, check_indices, check_scalar
from animlib.errors import ConvergenceWarning

from .meshes import check_mesh

__all__ = [
    "cotangent_weights",
    "laplacian_matrix",
    "delta_coordinates",
    "LaplacianEditor",
    "laplacian_edit",
    "ARAPEditor",
    "arap",
    "arap_energy",
]

_WEIGHTS = ("cotangent", "uniform")
_SOLVERS = ("auto", "cholmod", "superlu")


class _Factor:
    """A factorised symmetric positive definite matrix: ``solve(b)`` for b of shape (n, k).

    ``"cholmod"`` is CHOLMOD's supernodal Cholesky as shipped, self-contained,
    by the ``cholespy`` wheel; ``"superlu"`` is SciPy's SuperLU with a minimum
    degree ordering of A^T + A; ``"auto"`` takes CHOLMOD when ``cholespy`` is
    importable.
    """

    def __init__(self, A, solver):
        if solver not in _SOLVERS:
            raise ValueError(f"Expected `solver` to be one of {_SOLVERS}, got {solver!r}")
        if solver == "auto":
            try:
                import cholespy  # noqa: F401
                solver = "cholmod"
            except ImportError:
                solver = "superlu"
        self.solver = solver
        self.n = A.shape[0]
        if solver == "cholmod":
            try:
                import cholespy
            except ImportError as exc:
                raise ImportError("solver='cholmod' needs the cholespy package (pip install cholespy); "
                                  "use solver='superlu' or 'auto' without it") from exc

            A = A.tocsc()
            A.sort_indices()
            self._chol = cholespy.CholeskySolverD(
                self.n, A.indptr.astype(np.int32), A.indices.astype(np.int32),
                np.ascontiguousarray(A.data, dtype=np.float64), cholespy.MatrixType.CSC)
        else:
            self._lu = splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A")

    def solve(self, b):
        if self.solver == "cholmod":
            b = np.ascontiguousarray(b, dtype=np.float64)
            x = np.empty_like(b)
            self._chol.solve(b, x)
            return x
        return self._lu.solve(b)


def _edges(faces):
    """Directed half-edges (i, j) of each triangle and the corner opposite them."""
    i = np.concatenate([faces[:, 1], faces[:, 2], faces[:, 0]])
    j = np.concatenate([faces[:, 2], faces[:, 0], faces[:, 1]])
    k = np.concatenate([faces[:, 0], faces[:, 1], faces[:, 2]])
    return i, j, k


def cotangent_weights(vertices, faces):
    r"""Per-corner cotangent weights: ``(i, j, w)`` with :math:`w = \tfrac12\cot\alpha` per half-edge.

    Summing ``w`` over the two triangles of an edge gives
    :math:`w_{ij} = \tfrac12(\cot\alpha_{ij} + \cot\beta_{ij})`.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Vertex positions, metres.
    faces : array_like of int, shape (F, 3)
        An edge-manifold triangle mesh without zero-area triangles.

    Returns
    -------
    i, j : numpy.ndarray, shape (3F,)
        The half-edges (the edge opposite each corner).
    w : numpy.ndarray, shape (3F,)
        :math:`\tfrac12 \cot` of each corner's angle.

    Raises
    ------
    ValueError
        If the mesh is malformed (see `check_mesh`).

    See Also
    --------
    laplacian_matrix : the weights summed into a matrix.
    igl.cotmatrix : libigl's cotangent Laplacian.
    course/13_deformation.ipynb : the deformation chapter (Laplacian editing).

    Examples
    --------
    >>> from animlib.deformation import icosphere
    >>> i, j, w = cotangent_weights(*icosphere(0))     # equilateral triangles: cot 60 deg / 2
    >>> w.shape, bool(np.allclose(w, 0.5 / np.sqrt(3.0)))
    ((60,), True)
    """
    vertices, faces = check_mesh(vertices, faces)
    i, j, k = _edges(faces)
    a = vertices[i] - vertices[k]
    b = vertices[j] - vertices[k]
    cot = np.sum(a * b, axis=1) / np.linalg.norm(np.cross(a, b), axis=1)
    return i, j, 0.5 * cot


def _check_weights(weights):
    if weights not in _WEIGHTS:
        raise ValueError(f"Expected `weights` to be 'cotangent' or 'uniform', got {weights!r}")
    return weights


def laplacian_matrix(vertices, faces, weights="cotangent"):
    r"""The mesh Laplacian, sparse (V, V), in libigl's sign convention.

    .. math::

        L_{ij} = w_{ij}\ (j \in N(i)), \qquad L_{ii} = -\sum_{j} w_{ij},

    with :math:`w_{ij} = \tfrac12(\cot\alpha_{ij} + \cot\beta_{ij})`
    (``"cotangent"``, equal to ``igl.cotmatrix``) or :math:`w_{ij} = 1`
    (``"uniform"``, the graph Laplacian).

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Vertex positions, metres.
    faces : array_like, shape (F, 3)
        An edge-manifold triangle mesh without zero-area triangles.
    weights : {"cotangent", "uniform"}, optional
        The edge weights :math:`w_{ij}`.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (V, V)
        Symmetric; rows sum to zero.

    Raises
    ------
    ValueError
        If the mesh is malformed (see :func:`~animlib.deformation.check_mesh`)
        or ``weights`` is unknown.

    See Also
    --------
    cotangent_weights : the per-corner weights.
    delta_coordinates : :math:`\delta` from the normalised Laplacian.
    course/13_deformation.ipynb : the deformation chapter (Laplacian editing).

    Examples
    --------
    >>> from animlib.deformation import icosphere
    >>> L = laplacian_matrix(*icosphere(1), weights="uniform")
    >>> L.shape, float(abs(L.sum(axis=1)).max())
    ((42, 42), 0.0)
    """
    _check_weights(weights)
    vertices, faces = check_mesh(vertices, faces)
    n = len(vertices)
    if weights == "cotangent":
        i, j, w = cotangent_weights(vertices, faces)
    else:
        i, j, _ = _edges(faces)
        pairs = np.unique(np.sort(np.stack([i, j], 1), axis=1), axis=0)
        i, j, w = pairs[:, 0], pairs[:, 1], np.ones(len(pairs))
    W = sp.coo_matrix((w, (i, j)), shape=(n, n)).tocsr()
    W = W + W.T
    return (W - sp.diags(np.asarray(W.sum(axis=1)).ravel())).tocsr()


def _normalised_laplacian(vertices, faces, weights):
    """Delta = I - D^-1 W (rows sum to zero, +1 on the diagonal), checked."""
    L = laplacian_matrix(vertices, faces, weights)
    degree = -L.diagonal()
    if np.any(degree <= 0):
        bad = int(np.argmax(degree <= 0))
        raise ValueError(f"Expected `vertices` and `faces` to give every vertex a positive total "
                         f"{weights} weight, got {degree[bad]:.3g} at vertex {bad} (an isolated "
                         "vertex or very obtuse triangles; try weights='uniform')")
    return sp.diags(-1.0 / degree) @ L


def delta_coordinates(vertices, faces, weights="cotangent"):
    r"""Differential (δ-) coordinates of every vertex, shape (V, 3).

    .. math:: \delta_i = v_i - \frac{\sum_j w_{ij} v_j}{\sum_j w_{ij}}

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Vertex positions, metres.
    faces : array_like of int, shape (F, 3)
        An edge-manifold triangle mesh without zero-area triangles.
    weights : {"cotangent", "uniform"}, optional
        The weights :math:`w_{ij}`.

    Returns
    -------
    numpy.ndarray, shape (V, 3)
        :math:`\delta_i`, metres.

    Raises
    ------
    ValueError
        If the mesh is malformed (see `check_mesh`) or ``weights`` is unknown.

    See Also
    --------
    laplacian_matrix : the (unnormalised) Laplacian.
    laplacian_edit : keeps these coordinates.
    course/13_deformation.ipynb : the deformation chapter (Laplacian editing).

    Examples
    --------
    >>> from animlib.deformation import icosphere
    >>> V, F = icosphere(2)
    >>> d = delta_coordinates(V, F, "uniform")
    >>> bool(np.all(np.sum(d * V, axis=1) > 0))          # they point outwards on a sphere
    True
    """
    vertices, faces = check_mesh(vertices, faces)
    return _normalised_laplacian(vertices, faces, _check_weights(weights)) @ vertices


def _index_array(value, name, n):
    """A 1-D array of vertex indices (empty allowed), checked and named."""
    array = check_array(value, name, dtype=None, finite=False)
    if array.size == 0:
        return np.zeros(0, np.int64)
    if not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
        raise TypeError(f"Expected `{name}` to hold integer vertex indices, got dtype {array.dtype}")
    return check_indices(np.atleast_1d(array), name, n, shape=(None,))


def _constraints(n, handle_indices, fixed_indices):
    handle = _index_array(handle_indices, "handle_indices", n)
    fixed = _index_array(fixed_indices, "fixed_indices", n)
    if len(np.unique(handle)) != len(handle):
        raise ValueError("Expected `handle_indices` to hold distinct vertices, got repeats")
    if len(np.unique(fixed)) != len(fixed):
        raise ValueError("Expected `fixed_indices` to hold distinct vertices, got repeats")
    common = np.intersect1d(handle, fixed)
    if len(common):
        raise ValueError(f"Expected `handle_indices` and `fixed_indices` to be disjoint, got "
                         f"{len(common)} vertex/vertices in both (first: {int(common[0])})")
    if len(handle) + len(fixed) == 0:
        raise ValueError("Expected at least one vertex in `handle_indices` or `fixed_indices`: "
                         "without a constraint the system is singular (any translation solves it)")
    return handle, fixed


def _check_components(faces, n, constrained):
    """Every connected component needs a constrained vertex, or the system is singular."""
    i, j, _ = _edges(faces)
    graph = sp.coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    has = np.zeros(count, bool)
    has[label[constrained]] = True
    if not np.all(has):
        free = int(np.argmin(has))
        vertex = int(np.argmax(label == free))
        raise ValueError(f"Expected `handle_indices` or `fixed_indices` to constrain every "
                         f"connected component of the mesh, got {int((~has).sum())} of {count} "
                         f"component(s) without one (first contains vertex {vertex}): the system "
                         "is singular there")


class LaplacianEditor:
    r"""Laplacian editing (Sorkine et al. 2004) with a prefactorised sparse solver.

    Set-up factorises :math:`\Delta_f^T \Delta_f` once (SuperLU with a minimum
    degree ordering of :math:`A^T + A`); :meth:`solve` is then a sparse product
    and one back-substitution for the three coordinates.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        The rest mesh (m).
    faces : array_like, shape (F, 3)
        Triangles of an edge-manifold mesh.
    handle_indices : array_like of int, shape (H,)
        Vertices the user drags.
    fixed_indices : array_like of int, shape (K,), optional
        Vertices kept at their rest position (may be empty).
    weights : {"cotangent", "uniform"}, optional
        The Laplacian's edge weights.
    solver : {"auto", "cholmod", "superlu"}, optional
        The sparse factorisation: CHOLMOD's Cholesky (from the ``cholespy``
        wheel; ``"auto"`` picks it when installed) or SciPy's SuperLU.

    Attributes
    ----------
    factor_seconds : float
        Wall time of the set-up (matrix assembly and factorisation).
    free : numpy.ndarray of int, shape (V_free,)
        The vertices solved for (the region of interest).

    Raises
    ------
    ValueError
        Malformed mesh; bad, repeated or overlapping indices; no handle and no
        fixed vertex, or a connected component without either (singular).

    See Also
    --------
    laplacian_edit : one-shot editing.
    ARAPEditor : the rotation-invariant alternative.
    course/13_deformation.ipynb : the deformation chapter (Laplacian editing).

    Examples
    --------
    >>> from animlib.deformation import cylinder_mesh
    >>> V, F = cylinder_mesh(n_around=12, n_along=12)
    >>> top, bottom = np.flatnonzero(V[:, 2] > 0.99), np.flatnonzero(V[:, 2] < -0.99)
    >>> editor = LaplacianEditor(V, F, top, bottom)
    >>> out = editor.solve(V[top] + [0.3, 0.0, 0.0])
    >>> bool(np.allclose(out[bottom], V[bottom])), bool(np.allclose(out[top, 0], V[top, 0] + 0.3))
    (True, True)
    """

    def __init__(self, vertices, faces, handle_indices, fixed_indices=(), weights="cotangent", *,
                 solver="auto"):
        start = time.perf_counter()
        _check_weights(weights)
        if solver not in _SOLVERS:
            raise ValueError(f"Expected `solver` to be one of {_SOLVERS}, got {solver!r}")
        vertices, faces = check_mesh(vertices, faces)
        n = len(vertices)
        handle, fixed = _constraints(n, handle_indices, fixed_indices)
        constrained = np.concatenate([handle, fixed])
        _check_components(faces, n, constrained)
        is_free = np.ones(n, bool)
        is_free[constrained] = False
        free = np.flatnonzero(is_free)
        Delta = _normalised_laplacian(vertices, faces, weights).tocsc()
        delta = Delta @ vertices
        D_f, D_h, D_x = Delta[:, free], Delta[:, handle], Delta[:, fixed]
        self.vertices, self.faces, self.weights = vertices, faces, weights
        self.handle, self.fixed, self.free = handle, fixed, free
        self.delta = delta
        self._K_h = (D_f.T @ D_h).tocsr()
        self._b = D_f.T @ (delta - D_x @ vertices[fixed])
        A = (D_f.T @ D_f).tocsc()
        self._lu = _Factor(A, solver) if len(free) else None
        self.solver = self._lu.solver if self._lu is not None else solver
        self.factor_seconds = time.perf_counter() - start

    def solve(self, handle_positions):
        r"""The edited mesh for new handle positions, shape (V, 3).

        Parameters
        ----------
        handle_positions : array_like, shape (H, 3)
            Positions of ``handle_indices`` in order (m).
        """
        handle_positions = check_array(handle_positions, "handle_positions",
                                       shape=(len(self.handle), 3))
        out = self.vertices.copy()
        out[self.handle] = handle_positions
        if self._lu is not None:
            out[self.free] = self._lu.solve(self._b - self._K_h @ handle_positions)
        return out


def laplacian_edit(vertices, faces, handle_indices, handle_positions, fixed_indices,
                   weights="cotangent"):
    r"""Laplacian editing (Sorkine et al. 2004): keep δ-coordinates, move handles, anchor fixed vertices.

    .. math:: \min_x \lVert \Delta x - \delta \rVert^2 \quad\text{s.t.}\quad
              x_H = \text{handle\_positions},\ x_F = v_F .

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Rest positions (m).
    faces : array_like, shape (F, 3)
        Triangles of an edge-manifold mesh.
    handle_indices : array_like of int, shape (H,)
        Vertices moved to ``handle_positions``.
    handle_positions : array_like, shape (H, 3)
        Targets of the handle vertices (m).
    fixed_indices : array_like of int, shape (K,)
        Anchored vertices; may be empty (then the handles alone pin the mesh).
    weights : {"cotangent", "uniform"}, optional
        The Laplacian's edge weights.

    Returns
    -------
    numpy.ndarray, shape (V, 3)
        The edited vertices, metres.

    Raises
    ------
    ValueError
        See :class:`LaplacianEditor`.

    See Also
    --------
    LaplacianEditor : factorise once, drag many times.
    arap : the rotation-aware fix.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> from animlib.deformation import icosphere
    >>> V, F = icosphere(2)
    >>> out = laplacian_edit(V, F, [0], V[[0]] + 0.1, [])
    >>> bool(np.allclose(out, V + 0.1))          # a lone handle translates the mesh
    True
    """
    return LaplacianEditor(vertices, faces, handle_indices, fixed_indices, weights).solve(
        handle_positions)


# --------------------------------------------------------------------------
# ARAP
# --------------------------------------------------------------------------

def _best_rotations(S):
    """Rotations R (n, 3, 3) maximising tr(R S), from the SVD S = U s V^T: R = V U^T (det +1)."""
    U, _, Vt = np.linalg.svd(S)
    R = np.swapaxes(Vt, 1, 2) @ np.swapaxes(U, 1, 2)
    flip = np.linalg.det(R) < 0
    if np.any(flip):
        Vt = Vt.copy()
        Vt[flip, 2, :] *= -1
        R[flip] = np.swapaxes(Vt[flip], 1, 2) @ np.swapaxes(U[flip], 1, 2)
    return R


def arap_energy(rest, deformed, faces, rotations=None):
    r"""ARAP energy :math:`\sum_i \sum_{j\in N(i)} w_{ij}\lVert (x_i - x_j) - R_i (v_i - v_j)\rVert^2`.

    .. math::

        E = \sum_i \sum_{j \in N(i)} w_{ij} \bigl\lVert (x_i - x_j) - R_i (v_i - v_j) \bigr\rVert^2

    With ``rotations=None`` the best rotations are used.  Cotangent weights.

    Parameters
    ----------
    rest : array_like, shape (V, 3)
        Rest positions :math:`v`, metres.
    deformed : array_like, shape (V, 3)
        Deformed positions :math:`x`, metres.
    faces : array_like of int, shape (F, 3)
        The triangles.
    rotations : array_like, shape (V, 3, 3), optional
        Per-vertex rotations :math:`R_i` (default: the best ones, by SVD).

    Returns
    -------
    float
        The energy :math:`E`, square metres.

    Raises
    ------
    ValueError
        If the mesh is malformed (see `check_mesh`), ``deformed`` does not have the shape of
        ``rest``, ``rotations`` is not ``(V, 3, 3)`` or a value is not finite.

    See Also
    --------
    ARAPEditor : minimises this energy.
    course/13_deformation.ipynb : the deformation chapter (Laplacian editing).

    Examples
    --------
    >>> from animlib.deformation import icosphere
    >>> V, F = icosphere(1)
    >>> round(arap_energy(V, V @ np.diag([1, -1, -1.0]) + 2.0, F), 12)    # a rigid motion
    0.0
    """
    rest, faces = check_mesh(rest, faces, vertices_name="rest")
    deformed = check_array(deformed, "deformed", shape=rest.shape)
    i, j, w = cotangent_weights(rest, faces)
    e0, e1 = rest[i] - rest[j], deformed[i] - deformed[j]
    if rotations is None:
        S = np.zeros((len(rest), 3, 3))
        np.add.at(S, i, w[:, None, None] * e0[:, :, None] * e1[:, None, :])
        np.add.at(S, j, w[:, None, None] * e0[:, :, None] * e1[:, None, :])
        rotations = _best_rotations(S)
    else:
        rotations = check_array(rotations, "rotations", shape=(len(rest), 3, 3))
    r = (e1 - np.einsum("nab,nb->na", rotations[i], e0))
    r2 = (e1 - np.einsum("nab,nb->na", rotations[j], e0))
    return float(np.sum(w * np.sum(r * r, axis=1)) + np.sum(w * np.sum(r2 * r2, axis=1)))


class ARAPEditor:
    r"""As-rigid-as-possible surface deformation (Sorkine & Alexa 2007), prefactorised.

    Energy (spokes, cotangent weights, each edge seen from both ends):

    .. math:: E = \sum_i \sum_{j \in N(i)} w_{ij}
              \lVert (x_i - x_j) - R_i (v_i - v_j) \rVert^2 .

    Local step: :math:`S_i = \sum_j w_{ij} (v_i - v_j)(x_i - x_j)^T`,
    :math:`R_i = V U^T` from :math:`S_i = U \Sigma V^T` (the sign of the last
    column flipped if needed).  Global step: :math:`-L x = b`,
    :math:`b_i = \sum_j \tfrac{w_{ij}}2 (R_i + R_j)(v_i - v_j)`, with the
    constrained vertices eliminated; the matrix is factorised once.

    Negative cotangent weights (corners above 90 degrees) are clamped to zero
    (their count is in ``clamped``), so the energy is non-negative and the
    iteration cannot run off; libigl does not clamp, and the two agree on
    meshes without obtuse angles.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        The rest mesh :math:`v` (m).
    faces : array_like of int, shape (F, 3)
        Triangles of an edge-manifold mesh.
    handle_indices : array_like of int, shape (H,)
        Vertices the user drags.
    fixed_indices : array_like of int, shape (K,), optional
        Vertices kept at their rest positions (may be empty).
    solver : {"auto", "cholmod", "superlu"}, optional
        The sparse factorisation of the global step, as for `LaplacianEditor`.

    See Also
    --------
    arap : one-shot ARAP.
    LaplacianEditor : the linear editor.
    arap_energy : the energy minimised.
    course/13_deformation.ipynb : the deformation chapter (Laplacian editing).

    Examples
    --------
    >>> from animlib.deformation import cylinder_mesh
    >>> V, F = cylinder_mesh(n_around=12, n_along=12)
    >>> top, bottom = np.flatnonzero(V[:, 2] > 0.99), np.flatnonzero(V[:, 2] < -0.99)
    >>> out, report = ARAPEditor(V, F, top, bottom).solve(V[top] + [0.5, 0.0, 0.0])
    >>> bool(report["energy"][-1] < report["energy"][0]), report["converged"]
    (True, True)
    """

    def __init__(self, vertices, faces, handle_indices, fixed_indices=(), *, solver="auto"):
        start = time.perf_counter()
        if solver not in _SOLVERS:
            raise ValueError(f"Expected `solver` to be one of {_SOLVERS}, got {solver!r}")
        vertices, faces = check_mesh(vertices, faces)
        n = len(vertices)
        handle, fixed = _constraints(n, handle_indices, fixed_indices)
        constrained = np.concatenate([handle, fixed])
        _check_components(faces, n, constrained)
        is_free = np.ones(n, bool)
        is_free[constrained] = False
        free = np.flatnonzero(is_free)
        i, j, w = cotangent_weights(vertices, faces)
        self.clamped = int(np.sum(w < 0))
        w = np.maximum(w, 0.0)           # obtuse corners: keep the energy non-negative
        self._i, self._j, self._w = i, j, w
        self._e0 = vertices[i] - vertices[j]
        self._scale = float(np.sum(w * np.sum(self._e0 ** 2, axis=1)))
        W = sp.coo_matrix((w, (i, j)), shape=(n, n)).tocsr()
        W = W + W.T
        L = (sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W).tocsc()   # positive semi-definite
        self.vertices, self.faces = vertices, faces
        self.handle, self.fixed, self.free = handle, fixed, free
        self._L_fc = L[free][:, constrained]
        self._constrained = constrained
        self._lu = _Factor(L[free][:, free], solver) if len(free) else None
        self.factor_seconds = time.perf_counter() - start

    def _rotations(self, x):
        i, j, w, e0 = self._i, self._j, self._w, self._e0
        e1 = x[i] - x[j]
        outer = (w[:, None] * e0)[:, :, None] * e1[:, None, :]
        S = np.zeros((len(x), 9))
        n = len(x)
        flat = outer.reshape(-1, 9)
        for c in range(9):
            S[:, c] = np.bincount(i, flat[:, c], minlength=n) + np.bincount(j, flat[:, c], minlength=n)
        return _best_rotations(S.reshape(n, 3, 3))

    def _energy(self, x, R):
        i, j, w, e0 = self._i, self._j, self._w, self._e0
        e1 = x[i] - x[j]
        ri = e1 - np.einsum("nab,nb->na", R[i], e0)
        rj = e1 - np.einsum("nab,nb->na", R[j], e0)
        return float(np.sum(w * (np.sum(ri * ri, axis=1) + np.sum(rj * rj, axis=1))))

    def _rhs(self, R):
        i, j, w, e0 = self._i, self._j, self._w, self._e0
        # each half-edge contributes to both endpoints: sum over the two triangles gives w_ij
        contrib = 0.5 * w[:, None] * np.einsum("nab,nb->na", R[i] + R[j], e0)
        n = len(R)
        b = np.zeros((n, 3))
        for c in range(3):
            b[:, c] = np.bincount(i, contrib[:, c], minlength=n) - np.bincount(j, contrib[:, c], minlength=n)
        return b

    def solve(self, handle_positions, *, initial=None, iterations=50, tol=1e-10):
        r"""Deform for new handle positions; returns ``(vertices (V, 3), report)``.

        Parameters
        ----------
        handle_positions : array_like, shape (H, 3)
        initial : array_like, shape (V, 3), optional
            Starting guess (default: the rest mesh with the handles moved).
        iterations : int, optional
            Local-global iterations at most (>= 1).
        tol : float, optional
            Stop when the energy decreases by less than ``tol`` times its value,
            or falls below 1e-12 of the rest mesh's total weighted squared edge length.

        Returns
        -------
        vertices : numpy.ndarray, shape (V, 3)
        report : dict
            ``"energy"`` (the ARAP energy after each iteration's global step,
            with that iteration's rotations; it never increases), ``"iterations"``,
            ``"converged"``.
        """
        handle_positions = check_array(handle_positions, "handle_positions",
                                       shape=(len(self.handle), 3))
        iterations = check_scalar(iterations, "iterations", low=1, integer=True)
        tol = check_scalar(tol, "tol", low=0.0)
        x = self.vertices.copy() if initial is None else check_array(
            initial, "initial", shape=self.vertices.shape, copy=True)
        x[self.handle] = handle_positions
        x[self.fixed] = self.vertices[self.fixed]
        xc = x[self._constrained]
        energy = []
        converged = False
        for _ in range(iterations):
            R = self._rotations(x)
            if self._lu is not None:
                b = self._rhs(R)[self.free] - self._L_fc @ xc
                x[self.free] = self._lu.solve(b)
            energy.append(self._energy(x, R))
            floor = 1e-12 * self._scale            # energies below this count as zero
            if energy[-1] <= floor or (len(energy) > 1 and energy[-2] - energy[-1] <= tol * energy[-2]):
                converged = True
                break
        if not converged and iterations > 1:
            import warnings
            warnings.warn(f"ARAP stopped at its cap of {iterations} iterations; the last energy "
                          f"decrease was {energy[-2] - energy[-1]:.3g} (energy {energy[-1]:.3g})",
                          ConvergenceWarning, stacklevel=2)
        return x, {"energy": np.asarray(energy), "iterations": len(energy), "converged": converged}


def arap(vertices, faces, handle_indices, handle_positions, fixed_indices=(), *,
         iterations=50, tol=1e-10, initial=None):
    r"""As-rigid-as-possible deformation (Sorkine & Alexa 2007), shape (V, 3).

    See :class:`ARAPEditor` for the energy and the local-global iteration; this
    function builds one and calls :meth:`ARAPEditor.solve`.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        The rest mesh, metres.
    faces : array_like of int, shape (F, 3)
        Its triangles.
    handle_indices : array_like of int, shape (H,)
        Vertices the user drags.
    handle_positions : array_like, shape (H, 3)
        Their new positions, metres.
    fixed_indices : array_like of int, shape (K,), optional
        Vertices kept at their rest positions.
    iterations : int, optional (keyword only)
        Local-global iterations at most, ``>= 1``.
    tol : float, optional (keyword only)
        Relative energy decrease at which to stop, ``>= 0``.
    initial : array_like, shape (V, 3), optional (keyword only)
        Starting guess (default: the rest mesh with the handles moved).

    Returns
    -------
    numpy.ndarray, shape (V, 3)
        The deformed vertices, metres.

    Raises
    ------
    ValueError
        As :class:`LaplacianEditor`.

    Warns
    -----
    ConvergenceWarning
        If ``iterations`` ran out before the energy settled.

    See Also
    --------
    laplacian_edit : the linear editor.
    ARAPEditor : the prefactorised editor this builds.
    course/13_deformation.ipynb : the deformation chapter (ARAP).

    Examples
    --------
    >>> from animlib.deformation import icosphere
    >>> V, F = icosphere(2)
    >>> out = arap(V, F, [0, 1, 2], V[[0, 1, 2]] + 0.2, iterations=300, tol=1e-6)
    >>> bool(np.abs(out - (V + 0.2)).max() < 1e-3)     # the handles' rigid translation
    True
    """
    editor = ARAPEditor(vertices, faces, handle_indices, fixed_indices)
    return editor.solve(handle_positions, initial=initial, iterations=iterations, tol=tol)[0]
