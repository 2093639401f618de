"""Laplacians against libigl, Laplacian editing against igl.min_quad_with_fixed, ARAP against igl.arap_solve."""

import warnings

import igl
import numpy as np
import pytest
import scipy.sparse as sp

from animlib import deformation as dm
from animlib.errors import ConvergenceWarning
from animlib.testing import assert_array_close


def _bumpy_sphere(rng, k=3):
    V, F = dm.icosphere(k)
    return V * (1.0 + 0.05 * rng.uniform(-1, 1, size=(len(V), 1))), F


def _bar():
    V, F = dm.cylinder_mesh(0.2, 2.0, 16, 24)
    top = np.flatnonzero(V[:, 2] > 0.99)
    bottom = np.flatnonzero(V[:, 2] < -0.99)
    return V, F, top, bottom


def test_cotangent_laplacian_matches_igl_cotmatrix():
    """laplacian_matrix(..., 'cotangent') equals igl.cotmatrix on a bumpy sphere."""
    rng = np.random.default_rng(0)
    V, F = _bumpy_sphere(rng)
    L = dm.laplacian_matrix(V, F)
    ref = igl.cotmatrix(V, F)
    assert abs(L - ref).max() < 1e-12


def test_uniform_laplacian_is_graph_laplacian():
    """The uniform Laplacian is adjacency minus degree (libigl's adjacency matrix)."""
    rng = np.random.default_rng(1)
    V, F = _bumpy_sphere(rng, 2)
    A = igl.adjacency_matrix(F).astype(float)
    ref = A - sp.diags(np.asarray(A.sum(axis=1)).ravel())
    assert abs(dm.laplacian_matrix(V, F, "uniform") - ref).max() == 0


def test_uniform_delta_coordinates_are_vertex_minus_neighbour_mean():
    """Uniform delta_i = v_i - mean of the one-ring (neighbours from libigl)."""
    rng = np.random.default_rng(2)
    V, F = _bumpy_sphere(rng, 2)
    A = igl.adjacency_matrix(F).astype(float)
    mean = (A @ V) / np.asarray(A.sum(axis=1))
    assert_array_close(dm.delta_coordinates(V, F, "uniform"), V - mean, atol=1e-13)


def test_zero_drag_reproduces_the_rest_mesh():
    """Handles left at rest give back the rest mesh (delta coordinates preserved exactly)."""
    V, F, top, bottom = _bar()
    for weights in ("cotangent", "uniform"):
        assert_array_close(dm.laplacian_edit(V, F, top, V[top], bottom, weights), V, atol=1e-10)


def test_handles_alone_translate_the_mesh():
    """With no fixed vertex, translated handles translate the whole mesh."""
    V, F, top, _ = _bar()
    out = dm.laplacian_edit(V, F, top, V[top] + [0.3, -0.1, 0.2], [])
    assert_array_close(out, V + [0.3, -0.1, 0.2], atol=1e-9)


@pytest.mark.parametrize("solver", ["cholmod", "superlu"])
def test_laplacian_edit_matches_igl_min_quad_with_fixed(solver):
    """The edit minimises |Delta x - delta|^2 with fixed rows: same as igl.min_quad_with_fixed."""
    rng = np.random.default_rng(3)
    V, F, top, bottom = _bar()
    target = V[top] + rng.normal(scale=0.2, size=3)
    editor = dm.LaplacianEditor(V, F, top, bottom, solver=solver)
    out = editor.solve(target)
    Delta = sp.diags(-1.0 / dm.laplacian_matrix(V, F).diagonal()) @ dm.laplacian_matrix(V, F)
    delta = Delta @ V
    known = np.concatenate([top, bottom]).astype(np.int64)
    Y = np.vstack([target, V[bottom]])
    ref = igl.min_quad_with_fixed((Delta.T @ Delta).tocsc(), -(Delta.T @ delta), known, Y,
                                  sp.csc_matrix((0, len(V))), np.zeros((0, 3)), True)
    assert editor.solver == solver
    assert_array_close(out, ref, atol=1e-8)


def test_editor_drags_are_independent_solves():
    """A prefactorised editor gives the same mesh as a fresh solve for each drag."""
    rng = np.random.default_rng(4)
    V, F, top, bottom = _bar()
    editor = dm.LaplacianEditor(V, F, top, bottom, "uniform")
    for _ in range(3):
        target = V[top] + rng.normal(scale=0.3, size=3)
        assert_array_close(editor.solve(target),
                           dm.laplacian_edit(V, F, top, target, bottom, "uniform"), atol=1e-10)


def _rotate_top(V, top, angle):
    """The top ring moved rigidly to the end of an arc of the bar's length (2 m) turning by angle."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    r = 2.0 / angle
    end = np.array([r * (1 - c), 0.0, -1.0 + r * s])
    return (V[top] - [0.0, 0.0, 1.0]) @ R.T + end


def test_arap_matches_igl_arap_solve():
    """ARAP (spokes energy, cotangent weights) converges to libigl's arap_solve result."""
    V, F, top, bottom = _bar()
    target = _rotate_top(V, top, np.pi / 3)
    out, report = dm.ARAPEditor(V, F, top, bottom).solve(target, iterations=300, tol=1e-12)
    data = igl.ARAPData()
    data.energy = igl.ARAP_ENERGY_TYPE_SPOKES
    data.max_iter = 300
    b = np.concatenate([top, bottom]).astype(np.int32)
    igl.arap_precomputation(V, F, 3, b, data)
    U0 = V.copy()
    U0[top] = target
    ref = igl.arap_solve(np.vstack([target, V[bottom]]), data, U0)
    assert report["converged"]
    assert np.abs(out - ref).max() < 1e-4
    assert np.all(np.diff(report["energy"]) <= 1e-12)           # the energy never rises


def test_arap_reproduces_a_rigid_motion():
    """Handles moved by one rigid motion give that rigid motion of the whole mesh (energy 0)."""
    rng = np.random.default_rng(5)
    V, F = dm.icosphere(2)
    q = rng.normal(size=4)
    from animlib.rotations import matrix_from_quat

    R = matrix_from_quat(q / np.linalg.norm(q))
    handles = np.array([0, 5, 17, 40])
    target = V[handles] @ R.T + [0.5, 0.2, -0.1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        out = dm.arap(V, F, handles, target, iterations=400, tol=1e-14)
    assert_array_close(out, V @ R.T + [0.5, 0.2, -0.1], atol=1e-4)


def test_arap_warns_when_its_iterations_run_out():
    """Stopping at the iteration cap before convergence emits a ConvergenceWarning."""
    V, F, top, bottom = _bar()
    with pytest.warns(ConvergenceWarning, match="cap of 3 iterations"):
        dm.arap(V, F, top, _rotate_top(V, top, np.pi / 2), bottom, iterations=3)


def test_arap_preserves_edge_lengths_better_than_laplacian_editing():
    """Bending a bar by 90 degrees: ARAP distorts edge lengths far less (the rotation artefact)."""
    V, F, top, bottom = _bar()
    target = _rotate_top(V, top, np.pi / 2)
    edges = np.unique(np.sort(np.concatenate([F[:, :2], F[:, 1:], F[:, ::2]]), axis=1), axis=0)

    def distortion(X):
        l0 = np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1)
        l1 = np.linalg.norm(X[edges[:, 0]] - X[edges[:, 1]], axis=1)
        return np.mean(np.abs(l1 / l0 - 1))

    lap = dm.laplacian_edit(V, F, top, target, bottom)
    rigid = dm.arap(V, F, top, target, bottom, iterations=100, tol=1e-8, initial=lap)
    assert distortion(rigid) < 0.5 * distortion(lap)


def test_laplacian_bad_input():
    """Singular systems, overlapping or repeated indices, malformed meshes and wrong rotations are refused by name."""
    V, F, top, bottom = _bar()
    with pytest.raises(ValueError, match="at least one vertex in `handle_indices` or `fixed_indices`"):
        dm.laplacian_edit(V, F, [], np.zeros((0, 3)), [])
    with pytest.raises(ValueError, match="disjoint"):
        dm.laplacian_edit(V, F, top, V[top], top[:2])
    with pytest.raises(ValueError, match="`handle_indices` to hold distinct"):
        dm.laplacian_edit(V, F, [0, 0], V[[0, 0]], [])
    with pytest.raises(ValueError, match="`handle_indices` to index"):
        dm.laplacian_edit(V, F, [len(V)], V[:1], [])
    with pytest.raises(ValueError, match="`handle_positions`"):
        dm.laplacian_edit(V, F, top, V[top][:-1], bottom)
    with pytest.raises(ValueError, match="`weights`"):
        dm.laplacian_edit(V, F, top, V[top], bottom, weights="mean")
    with pytest.raises(ValueError, match="`solver`"):
        dm.LaplacianEditor(V, F, top, bottom, solver="cg")
    S, G = dm.icosphere(1)
    two = np.vstack([S, S + 3.0]), np.vstack([G, G + len(S)])
    with pytest.raises(ValueError, match="every connected component"):
        dm.laplacian_edit(*two, [0], S[:1], [])
    bad = F.copy()
    bad[0, 1] = bad[0, 0]
    with pytest.raises(ValueError, match="`faces`.*distinct"):
        dm.laplacian_matrix(V, bad)
    flat = V.copy()
    flat[F[0, 2]] = (flat[F[0, 0]] + flat[F[0, 1]]) / 2
    with pytest.raises(ValueError, match="`faces`.*non-zero area"):
        dm.laplacian_edit(flat, F, top, V[top], bottom)
    with pytest.raises(ValueError, match="`faces`.*edge-manifold"):
        dm.arap(V, np.vstack([F, [[F[0, 0], F[0, 1], len(V) - 1]]]), top, V[top], bottom)
    with pytest.raises(ValueError, match=r"`rotations` to have shape \(%d, 3, 3\), got \(2, 3, 3\)" % len(V)):
        dm.arap_energy(V, V, F, rotations=np.tile(np.eye(3), (2, 1, 1)))
    with pytest.raises(ValueError, match="`rotations` to be finite"):
        dm.arap_energy(V, V, F, rotations=np.full((len(V), 3, 3), np.nan))
