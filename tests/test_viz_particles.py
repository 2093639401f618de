"""animlib.viz.particles: the metaball mesh is shaded by Lambert's law and its input is checked."""

import numpy as np
import pytest
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from animlib import metaballs as mb
from animlib.viz import _common
from animlib.viz import particles as vp


def test_draw_mesh_shades_by_lambert():
    """A face facing the light gets the full colour, one facing away 0.35 of it (the ambient part)."""
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    for face, shade in (([0, 1, 2], 1.0), ([0, 2, 1], 0.35)):   # normal +z, then -z
        ax = _common.new_figure().add_subplot(projection="3d")
        collection = vp.draw_mesh(ax, V, np.array([face]), colour="#ffffff", light=(0.0, 0.0, 2.0))
        assert isinstance(collection, Poly3DCollection)
        np.testing.assert_allclose(collection.get_facecolor()[:, :3], [[shade] * 3], atol=1e-12)


def test_draw_mesh_draws_a_metaball_surface():
    """Every triangle of a marching-cubes isosurface becomes one face of the collection."""
    vertices, faces = mb.isosurface(np.array([[-0.3, 0, 0], [0.3, 0, 0]]), 1.0, 0.5, "wyvill", 12)
    ax = _common.new_figure().add_subplot(projection="3d")
    assert len(vp.draw_mesh(ax, vertices, faces).get_facecolor()) == len(faces)


def test_draw_mesh_rejects_bad_input_by_name():
    """A zero light (was a silent NaN shade), out-of-range faces and 2D vertices raise, naming the argument."""
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2]])
    ax = _common.new_figure().add_subplot(projection="3d")
    with pytest.raises(ValueError, match="`light` to be a non-zero vector"):
        vp.draw_mesh(ax, V, F, light=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="`faces`"):
        vp.draw_mesh(ax, V, np.array([[0, 1, 5]]))
    with pytest.raises(ValueError, match=r"`vertices` to have shape \(n, 3\)"):
        vp.draw_mesh(ax, V[:, :2], F)
