"""The chapter's generated meshes: closed, manifold, outward, with the right sizes and volumes."""

import igl
import numpy as np
import pytest

from animlib import deformation as dm


def _edge_counts(F):
    edges = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    return np.unique(edges, axis=0, return_counts=True)[1]


@pytest.mark.parametrize("mesh", [
    dm.icosphere(3), dm.cylinder_mesh(0.5, 2.0, 20, 7), dm.bar_mesh((0.4, 2.0, 0.3), (3, 9, 2)),
    dm.comparison_mesh(12, 6)], ids=["icosphere", "cylinder", "bar", "ridged bar"])
def test_meshes_are_closed_manifold_and_outward(mesh):
    """Every edge is shared by exactly two triangles, no boundary, positive volume, consistent winding."""
    V, F = mesh
    dm.check_mesh(V, F)
    assert np.all(_edge_counts(F) == 2)
    assert len(igl.boundary_loop(F)) == 0
    assert dm.mesh_volume(V, F) > 0
    # consistent orientation: each directed edge appears once
    directed = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    assert len(np.unique(directed, axis=0)) == len(directed)


def test_mesh_sizes_and_volumes():
    """Icosphere 10 4^k + 2 vertices; bar volume is the box's; cylinder volume tends to pi r^2 h."""
    for k in range(4):
        assert len(dm.icosphere(k)[0]) == 10 * 4 ** k + 2
    V, F = dm.bar_mesh((0.4, 2.0, 0.3), (3, 9, 2), center=(1.0, -2.0, 0.5))
    assert np.isclose(dm.mesh_volume(V, F), 0.4 * 2.0 * 0.3)
    assert np.allclose((V.min(axis=0) + V.max(axis=0)) / 2, [1.0, -2.0, 0.5])
    V, F = dm.cylinder_mesh(0.5, 2.0, 256, 3)
    assert abs(dm.mesh_volume(V, F) / (np.pi * 0.25 * 2.0) - 1) < 1e-3
    V, F = dm.icosphere(2, radius=2.0, center=(1, 1, 1))
    assert np.allclose(np.linalg.norm(V - 1.0, axis=1), 2.0)


def test_animal_parts_are_closed_and_it_stands_on_the_ground():
    """The animal: eight closed parts, feet on z = 0, facing +x."""
    V, F, part = dm.animal_mesh()
    assert set(np.unique(part)) == set(range(8))
    assert np.isclose(V[:, 2].min(), 0.0)
    assert V[part == 1, 0].mean() > 0.3                      # the head is in front
    assert np.all(_edge_counts(F) == 2)


def test_mesh_bad_input():
    """Bad sizes and counts are refused by name."""
    with pytest.raises(ValueError, match="`radius`"):
        dm.icosphere(2, radius=0.0)
    with pytest.raises(ValueError, match="`n_around`"):
        dm.cylinder_mesh(n_around=2)
    with pytest.raises(ValueError, match="`size`"):
        dm.bar_mesh((0.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="`axis`"):
        dm.cylinder_mesh(axis="w")
    with pytest.raises(ValueError, match="`faces`"):
        dm.check_mesh(np.zeros((3, 3)), np.zeros((0, 3), int))
    V, F = dm.icosphere(0)
    with pytest.raises(ValueError, match="`area_tolerance` >= 0"):
        dm.check_mesh(V, F, area_tolerance=-1.0)
    with pytest.raises(TypeError, match="`area_tolerance` to be a real number"):
        dm.check_mesh(V, F, area_tolerance="small")
