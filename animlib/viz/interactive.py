"""3D views a student can turn with the mouse, in JupyterLab, with no server and no network.

:func:`show` displays a PyVista scene as an interactive view: the surfaces of the
plotter's actors (triangulated, with their colours, opacities and scalars) become
Plotly ``Mesh3d`` traces, drawn by plotly.js in the notebook through the
``jupyterlab-plotly`` renderer that ships inside the ``plotly`` package. It needs no
kernel-side server (PyVista's trame backends start one, and trame-vtklocal tries
to download a WebAssembly build at start-up, which this course must never do) and
fetches nothing. Drag to rotate, scroll to zoom, right-drag to pan; the figure
stays live in the saved notebook.

Where interactivity is not wanted (``interactive=False``, the environment variable
``ANIMLIB_STATIC_3D=1``, or plotly missing), the same call returns a static
off-screen screenshot by VTK, so a notebook runs unchanged headless and still
shows a picture.
"""

from __future__ import annotations

import os

__all__ = ["show", "interactive_available"]


def interactive_available():
    """Whether the interactive (Plotly ``Mesh3d``) view of :func:`show` can be built here.

    Returns
    -------
    bool
        False when ``ANIMLIB_STATIC_3D`` is set to a true value (``1``, ``true``, ``yes``) or
        plotly is not installed; :func:`show` then returns a static screenshot.

    See Also
    --------
    show : the view it decides about.
    course/12_motion.ipynb : the notebook that shows interactive skeletons.

    Examples
    --------
    >>> isinstance(interactive_available(), bool)
    True
    """
    if os.environ.get("ANIMLIB_STATIC_3D", "").strip().lower() in {"1", "true", "yes"}:
        return False
    try:
        import plotly.graph_objects  # noqa: F401
    except ImportError:
        return False
    return True


def _mesh_traces(plotter):
    """Plotly traces of the visible surfaces of ``plotter``'s actors (one per actor)."""
    import numpy as np
    import plotly.graph_objects as go
    import pyvista as pv

    traces = []
    for actor in plotter.renderer.actors.values():
        mapper = getattr(actor, "mapper", None)
        dataset = getattr(mapper, "dataset", None)
        if dataset is None or not actor.GetVisibility():
            continue
        surface = pv.wrap(dataset).extract_surface(algorithm=None).triangulate()
        if surface.n_cells == 0:
            continue
        triangles = surface.faces.reshape(-1, 4)[:, 1:]
        x, y, z = np.asarray(surface.points, dtype=float).T
        style = {"opacity": float(actor.prop.opacity), "flatshading": True,
                 "lighting": {"ambient": 0.45, "diffuse": 0.8, "specular": 0.1},
                 "hoverinfo": "skip"}
        scalars = surface.point_data.active_scalars
        if mapper.scalar_visibility and scalars is not None and np.ndim(scalars) == 1:
            style.update(intensity=np.asarray(scalars, dtype=float), colorscale="Viridis",
                         showscale=False)
        else:
            style["color"] = actor.prop.color.hex_rgb
        traces.append(go.Mesh3d(x=x, y=y, z=z, i=triangles[:, 0], j=triangles[:, 1],
                                k=triangles[:, 2], **style))
        if actor.prop.show_edges and surface.n_cells <= 20_000:
            edges = surface.extract_all_edges()
            lines = edges.lines.reshape(-1, 3)[:, 1:]
            ends = np.asarray(edges.points)[lines]               # (segments, 2, 3)
            gaps = np.full((len(lines), 1, 3), np.nan)             # NaN breaks the polyline
            path = np.concatenate([ends, gaps], axis=1).reshape(-1, 3)
            traces.append(go.Scatter3d(x=path[:, 0], y=path[:, 1], z=path[:, 2], mode="lines",
                                       line={"color": "black", "width": 1}, hoverinfo="skip",
                                       showlegend=False))
    return traces


def show(plotter, *, interactive=None, width=640, height=420, title=None):
    """Display a PyVista plotter as a view the student can turn, or as a picture.

    Parameters
    ----------
    plotter : pyvista.Plotter
        A plotter with its scene set up (create it with ``off_screen=True``).
    interactive : bool, optional
        ``True``: the interactive vtk.js view (raises if it is unavailable);
        ``False``: a static screenshot; ``None`` (default): interactive when
        :func:`interactive_available`.
    width, height : int
        Size of the view in pixels (> 0).
    title : str, optional
        A title above the interactive view.

    Returns
    -------
    plotly.graph_objects.Figure or IPython.display.Image
        The interactive figure (displayed when it is a cell's last value), or a
        PNG image.

    Raises
    ------
    TypeError
        If ``plotter`` is not a ``pyvista.Plotter``.
    ValueError
        If ``width`` or ``height`` is not a positive integer.
    RuntimeError
        If ``interactive=True`` but the interactive view cannot be built here.

    See Also
    --------
    course/10_cloth.ipynb, course/13_deformation.ipynb

    Examples
    --------
    >>> import pyvista as pv
    >>> plotter = pv.Plotter(off_screen=True)
    >>> _ = plotter.add_mesh(pv.Cube())
    >>> type(show(plotter, interactive=False)).__name__
    'Image'
    """
    import pyvista as pv

    from animlib._validation import check_scalar

    if not isinstance(plotter, pv.Plotter):
        raise TypeError(f"Expected `plotter` to be a pyvista.Plotter, got {type(plotter).__name__}")
    width = check_scalar(width, "width", low=1, integer=True)
    height = check_scalar(height, "height", low=1, integer=True)
    if interactive is None:
        interactive = interactive_available()
    elif interactive and not interactive_available():
        raise RuntimeError(
            "Expected an interactive 3D view, but plotly is missing or ANIMLIB_STATIC_3D "
            "is set; pass interactive=False for a picture"
        )
    if interactive:
        import plotly.graph_objects as go

        figure = go.Figure(_mesh_traces(plotter))
        background = plotter.background_color.hex_rgb
        figure.update_layout(
            width=width, height=height, margin={"l": 0, "r": 0, "t": 30 if title else 0, "b": 0},
            title=title, paper_bgcolor=background, showlegend=False,
            scene={"aspectmode": "data", "bgcolor": background,
                   "xaxis": {"title": {"text": "x (m)"}}, "yaxis": {"title": {"text": "y (m)"}},
                   "zaxis": {"title": {"text": "z (m)"}}},
        )
        return figure
    from IPython.display import Image

    import io

    from PIL import Image as PILImage

    plotter.window_size = (width, height)
    pixels = plotter.screenshot(return_img=True)  # (height, width, 3) uint8
    buffer = io.BytesIO()
    PILImage.fromarray(pixels).save(buffer, format="PNG")
    return Image(data=buffer.getvalue(), format="png")
