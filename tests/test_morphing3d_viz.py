"""animlib.viz.morphing3d: the chapter's pictures build headless and shade by Lambert's law."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from animlib import morphing3d as m3
from animlib.testing import assert_array_close
from animlib.viz import morphing3d as vm


def test_shade_faces_is_lambert():
    """A face facing the light gets the full colour; one facing away only the ambient part."""
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2], [0, 2, 1]])
    colours = vm.shade_faces(V, F, color=(1.0, 0.5, 0.2), light=(0, 0, 1), ambient=0.3)
    assert_array_close(colours, np.array([[1.0, 0.5, 0.2], [0.3, 0.15, 0.06]]))


def test_figures_build():
    """Every plotting function returns a Figure with the expected panels; the slider is a VBox."""
    import ipywidgets

    V, F = m3.icosphere(1)
    assert len(vm.plot_meshes([(V, F), (2 * V, F)], ["a", "b"]).axes) == 2
    rng = np.random.default_rng(0)
    points = rng.normal(size=(10, 2))
    f = m3.thin_plate_2d(points, points[:, 0])
    assert isinstance(vm.plot_thin_plate(points, points[:, 0], f, resolution=12), Figure)
    assert len(vm.plot_spherical_overlay(V, F, V, F, V, F).axes) == 4
    assert len(vm.plot_images([np.zeros((4, 4, 3))] * 3).axes) == 3
    feature = m3.make_feature("box", [0, 0, 0])
    assert len(vm.plot_feature_pair((V, F), (V, F), [feature], [feature]).axes) == 2
    slider = vm.morph_slider([np.zeros((4, 4, 3)), np.ones((4, 4, 3))], [0.0, 1.0])
    assert isinstance(slider, ipywidgets.VBox)


def test_shade_faces_rejects_bad_input_by_name():
    """A zero light (was a silent NaN colour), out-of-range faces, an ambient outside [0, 1] and a bad V raise by name."""
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2]])
    with pytest.raises(ValueError, match="`light` to be a non-zero vector"):
        vm.shade_faces(V, F, light=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="`F`"):
        vm.shade_faces(V, np.array([[0, 1, 3]]))
    with pytest.raises(ValueError, match="`ambient`"):
        vm.shade_faces(V, F, ambient=1.5)
    with pytest.raises(ValueError, match=r"`V` to have shape \(n, 3\)"):
        vm.shade_faces(V[:, :2], F)
    with pytest.raises(ValueError, match=r"`color` to have shape \(3,\)"):
        vm.shade_faces(V, F, color=(1.0, 0.0))
