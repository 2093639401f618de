"""animlib.viz.interactive: the interactive view is built offline, the static fallback is a picture."""

import io

import numpy as np
import pytest
import pyvista as pv

from animlib.viz.interactive import interactive_available, show


def _plotter():
    plotter = pv.Plotter(off_screen=True)
    plotter.add_mesh(pv.Cone(), color="tomato")
    return plotter


def test_interactive_view_carries_the_scene_without_network(monkeypatch):
    """The figure holds the actors' own triangles and colours; building it uses no network."""
    import socket

    import plotly.graph_objects as go

    def refuse(*args, **kwargs):
        raise AssertionError(f"the interactive view tried to use the network: {args}")

    monkeypatch.setattr(socket, "getaddrinfo", refuse)
    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket.socket, "bind", refuse)
    cone = pv.Cone(resolution=12).triangulate()
    plotter = pv.Plotter(off_screen=True)
    plotter.add_mesh(cone, color="tomato", show_edges=True)
    assert interactive_available()
    figure = show(plotter, interactive=True, width=300, height=200)
    assert isinstance(figure, go.Figure)
    mesh = [t for t in figure.data if t.type == "mesh3d"]
    assert len(mesh) == 1 and len(mesh[0].i) == cone.n_cells
    points = np.column_stack([mesh[0].x, mesh[0].y, mesh[0].z])
    np.testing.assert_allclose(np.sort(points, axis=0), np.sort(np.asarray(cone.points), axis=0))
    assert mesh[0].color.lower() == pv.Color("tomato").hex_rgb.lower()
    assert any(t.type == "scatter3d" for t in figure.data), "edges are drawn"
    assert figure.layout.width == 300 and figure.layout.height == 200


def test_scalars_become_the_colour_intensity():
    """A mesh coloured by point scalars keeps those scalars in the interactive view."""
    sphere = pv.Sphere(theta_resolution=8, phi_resolution=8)
    sphere["height"] = np.asarray(sphere.points)[:, 2]
    plotter = pv.Plotter(off_screen=True)
    plotter.add_mesh(sphere, scalars="height")
    mesh = show(plotter, interactive=True).data[0]
    surface = sphere.extract_surface(algorithm=None).triangulate()
    np.testing.assert_allclose(mesh.intensity, np.asarray(surface.points)[:, 2])


def test_static_fallback_is_the_rendered_picture(monkeypatch):
    """With ANIMLIB_STATIC_3D=1 the same call returns a PNG of the requested size that is not blank."""
    from PIL import Image

    monkeypatch.setenv("ANIMLIB_STATIC_3D", "1")
    assert not interactive_available()
    picture = show(_plotter(), width=160, height=120)
    pixels = np.asarray(Image.open(io.BytesIO(picture.data)))
    assert pixels.shape[:2] == (120, 160)
    assert pixels.std() > 5
    with pytest.raises(RuntimeError, match="interactive=False"):
        show(_plotter(), interactive=True)


def test_bad_arguments_are_named():
    """A non-plotter or a non-positive size raises an error naming the argument."""
    with pytest.raises(TypeError, match="`plotter`"):
        show(pv.Cube())
    with pytest.raises(ValueError, match="`width`"):
        show(_plotter(), width=0)
    with pytest.raises(TypeError, match="`height`"):
        show(_plotter(), height=2.5)
