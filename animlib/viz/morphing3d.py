"""Pictures and widgets of the 3D-morphing chapter (``course/05_morphing_3d.ipynb``).

Meshes are drawn with Matplotlib's ``Poly3DCollection``, flat-shaded by a
Lambert term per face (so a light can be moved: an in-between of a 3D morph is
a model, not an image); volumes are shown as images from
:func:`animlib.morphing3d.render_volume`. Figures are plain
:class:`matplotlib.figure.Figure` objects (see ``animlib.viz._common``). The
maths lives in :mod:`animlib.morphing3d`.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_array, check_direction, check_indices, check_scalar
from animlib.viz._common import figure_to_png, new_figure, style_axes_3d

__all__ = [
    "shade_faces",
    "draw_mesh",
    "plot_meshes",
    "plot_thin_plate",
    "plot_spherical_overlay",
    "plot_images",
    "plot_feature_pair",
    "morph_slider",
]


def shade_faces(V, F, color=(0.55, 0.7, 0.85), light=(0.4, -0.5, 0.75), ambient=0.3):
    """RGB colour of each face: ``color * (ambient + (1 - ambient) max(0, n . l))``.

    Parameters
    ----------
    V : array_like, shape (n, 3)
        Vertex positions, in m.
    F : array_like of int, shape (m, 3)
        Triangles indexing ``V``, counter-clockwise seen from outside.
    color : sequence of 3 float, optional
        Base RGB colour in [0, 1].
    light : sequence of 3 float, optional
        Direction towards the light (normalised here).
    ambient : float, optional
        Ambient share in [0, 1]: the brightness of a face turned away from the light.

    Returns
    -------
    ndarray, shape (m, 3)
        RGB colour of each face, in [0, 1].

    Raises
    ------
    ValueError
        If ``V`` does not have shape (n, 3) or is not finite, ``F`` does not have shape (m, 3)
        or indexes outside ``V``, ``light`` is zero or not of shape (3,), ``color`` is not of
        shape (3,), or ``ambient`` is outside [0, 1].

    See Also
    --------
    draw_mesh : draws the faces in these colours.
    course/05_morphing_3d.ipynb : the chapter notebook.

    Examples
    --------
    >>> V = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    >>> shade_faces(V, [[0, 1, 2], [0, 2, 1]], color=(1.0, 1.0, 1.0), light=(0, 0, 1),
    ...             ambient=0.3).tolist()  # facing the light, then facing away
    [[1.0, 1.0, 1.0], [0.3, 0.3, 0.3]]
    """
    V = check_array(V, "V", (None, 3))
    F = check_indices(F, "F", len(V), (None, 3))
    light = check_direction(light, "light")
    ambient = check_scalar(ambient, "ambient", low=0.0, high=1.0)
    color = check_array(color, "color", (3,))
    normal = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    lambert = ambient + (1 - ambient) * np.clip(normal @ light, 0.0, 1.0)
    return np.clip(color[None, :] * lambert[:, None], 0, 1)


def draw_mesh(ax, V, F, *, color=(0.55, 0.7, 0.85), light=(0.4, -0.5, 0.75), edges=False, alpha=1.0):
    """Add a flat-shaded triangle mesh to a 3D axes; returns the ``Poly3DCollection``.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    V : array_like, shape (n, 3)
        Vertex positions, in m.
    F : array_like of int, shape (m, 3)
        Triangles indexing ``V``, counter-clockwise seen from outside.
    color : sequence of 3 float, optional
        Base RGB colour in [0, 1].
    light : sequence of 3 float, optional
        Direction towards the light (normalised here).
    edges : bool, optional
        Draw thin translucent triangle edges.
    alpha : float, optional
        Opacity in [0, 1].

    Returns
    -------
    mpl_toolkits.mplot3d.art3d.Poly3DCollection
        The faces added to ``ax``, coloured by :func:`shade_faces`.

    Raises
    ------
    ValueError
        If ``V`` does not have shape (n, 3) or is not finite, ``F`` does not have shape (m, 3)
        or indexes outside ``V``, ``light`` is zero or not of shape (3,), ``color`` is not of
        shape (3,), or ``ambient`` is outside [0, 1] (raised by :func:`shade_faces`).

    See Also
    --------
    shade_faces : the face colours.
    plot_meshes : a row of meshes.
    course/05_morphing_3d.ipynb : the chapter notebook.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    V, F = np.asarray(V, float), np.asarray(F)
    faces = Poly3DCollection(V[F], facecolors=shade_faces(V, F, color, light),
                             edgecolors=(0, 0, 0, 0.35) if edges else "none",
                             linewidths=0.3 if edges else 0.0, alpha=alpha)
    ax.add_collection3d(faces)
    return faces


def plot_meshes(meshes, titles=None, *, limit=1.3, color=(0.55, 0.7, 0.85), light=(0.4, -0.5, 0.75),
                elev=20.0, azim=-60.0, edges=False, suptitle=None, size=2.6):
    """A row of meshes ``[(V, F), ...]`` (e.g. the in-betweens of a morph) with titles.

    Parameters
    ----------
    meshes : sequence of (V, F)
        Meshes to draw, V of shape (n, 3) in m and F of shape (m, 3).
    titles : sequence of str, optional
        One title per mesh.
    limit : float, optional
        Half-width of the cube shown in each panel, in m.
    color : sequence of 3 float, optional
        Base RGB colour in [0, 1].
    light : sequence of 3 float, optional
        Direction towards the light (normalised here).
    elev, azim : float, optional
        Camera angles in degrees.
    edges : bool, optional
        Draw the triangle edges.
    suptitle : str, optional
        Title of the figure.
    size : float, optional
        Side of each panel, in inches.

    Returns
    -------
    matplotlib.figure.Figure
        One orthographic 3D panel per mesh, all with the same limits.

    See Also
    --------
    animlib.morphing3d.implicit_morph_4d : in-betweens of an implicit morph.
    animlib.morphing3d.interpolate_vertices : in-betweens of a star-shaped morph.
    course/05_morphing_3d.ipynb : the chapter notebook.
    """
    fig = new_figure(figsize=(size * len(meshes), size + 0.4))
    for i, (V, F) in enumerate(meshes):
        ax = fig.add_subplot(1, len(meshes), i + 1, projection="3d")
        style_axes_3d(ax, limit, elev=elev, azim=azim)
        draw_mesh(ax, V, F, color=color, light=light, edges=edges)
        if titles is not None:
            ax.set_title(titles[i], fontsize=10)
    if suptitle:
        fig.suptitle(suptitle)
    return fig


def plot_thin_plate(points, values, f, *, extent=1.5, resolution=60, title="Thin-plate interpolation"):
    """The thin-plate surface ``z = f(x, y)`` over a square, with the constraints ``(c_i, h_i)``.

    Parameters
    ----------
    points : ndarray, shape (k, 2)
        Constraint positions c_i, in m.
    values : ndarray, shape (k,)
        Constraint heights h_i, in m.
    f : callable
        ``f(xy) -> z`` for xy of shape (..., 2), e.g. from
        :func:`animlib.morphing3d.thin_plate_2d`.
    extent : float, optional
        Half-width of the square drawn, in m.
    resolution : int, optional
        Samples per side of the square.
    title : str, optional
        Title of the 3D panel.

    Returns
    -------
    matplotlib.figure.Figure
        Left, the surface z = f(x, y) with the constraints as red dots; right, its filled
        contours with a colour bar.

    See Also
    --------
    animlib.morphing3d.thin_plate_2d : the interpolant drawn.
    course/05_morphing_3d.ipynb : the chapter notebook.
    """
    g = np.linspace(-extent, extent, resolution)
    X, Y = np.meshgrid(g, g, indexing="xy")
    Z = f(np.stack([X, Y], axis=-1))
    fig = new_figure(figsize=(9.5, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(X, Y, Z, cmap="viridis", linewidth=0, antialiased=True, alpha=0.85)
    ax.scatter(points[:, 0], points[:, 1], values, color="red", s=18, depthshade=False, label="constraints")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("f (m)")
    ax.set_title(title)
    ax.legend(loc="upper left")
    ax2 = fig.add_subplot(1, 2, 2)
    contour = ax2.contourf(X, Y, Z, levels=20, cmap="viridis")
    ax2.scatter(points[:, 0], points[:, 1], c="red", s=14)
    ax2.set_aspect("equal")
    ax2.set_xlabel("x (m)")
    ax2.set_ylabel("y (m)")
    ax2.set_title("height f(x, y) (m) and constraint points")
    fig.colorbar(contour, ax=ax2, shrink=0.8)
    return fig


def _edges(F):
    return np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)


def _arcs(U, F, samples=8):
    e = _edges(F)
    s = np.linspace(0, 1, samples)[None, :, None]
    arcs = (1 - s) * U[e[:, 0], None] + s * U[e[:, 1], None]
    return arcs / np.linalg.norm(arcs, axis=-1, keepdims=True)


def plot_spherical_overlay(UA, FA, UB, FB, D, F, *, elev=25.0, azim=-50.0):
    """The two projected meshes' edges on the unit sphere, and their merged mesh (the overlay).

    Parameters
    ----------
    UA : array_like, shape (na, 3)
        Mesh A's vertices projected on the unit sphere.
    FA : array_like of int, shape (ma, 3)
        Mesh A's triangles.
    UB : array_like, shape (nb, 3)
        Mesh B's vertices projected on the unit sphere.
    FB : array_like of int, shape (mb, 3)
        Mesh B's triangles.
    D : array_like, shape (nd, 3)
        Vertices of the merged mesh on the sphere.
    F : array_like of int, shape (md, 3)
        Triangles of the merged mesh.
    elev, azim : float, optional
        Camera angles in degrees; only the edges of the visible hemisphere are drawn.

    Returns
    -------
    matplotlib.figure.Figure
        Four panels of great-circle edges: A (blue), B (red), both overlaid, and the merged
        re-triangulated mesh.

    See Also
    --------
    animlib.morphing3d.project_to_sphere : the projection.
    animlib.morphing3d.overlay_spherical_meshes : the merged mesh.
    course/05_morphing_3d.ipynb : the chapter notebook.
    """
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    fig = new_figure(figsize=(11, 3.9))
    panels = [("A projected (blue)", [(UA, FA, "#1f77b4")]), ("B projected (red)", [(UB, FB, "#d62728")]),
              ("both: the arrangement", [(UA, FA, "#1f77b4"), (UB, FB, "#d62728")]),
              ("merged mesh, re-triangulated", [(D, F, "#444444")])]
    for i, (title, layers) in enumerate(panels):
        ax = fig.add_subplot(1, 4, i + 1, projection="3d")
        style_axes_3d(ax, 0.8, elev=elev, azim=azim)
        view = np.array([np.cos(np.radians(elev)) * np.cos(np.radians(azim)),
                         np.cos(np.radians(elev)) * np.sin(np.radians(azim)), np.sin(np.radians(elev))])
        for U, FF, colour in layers:
            arcs = _arcs(np.asarray(U), np.asarray(FF))
            front = arcs.mean(axis=1) @ view > 0.05  # only the visible hemisphere
            ax.add_collection3d(Line3DCollection(arcs[front], colors=colour, linewidths=0.6))
        ax.set_title(title, fontsize=10)
    fig.suptitle("Star-shaped morphing: merging two topologies on the unit sphere")
    return fig


def plot_images(images, titles=None, *, suptitle=None, size=2.6):
    """A row of RGB images (e.g. ray-cast renderings of a volume morph).

    Parameters
    ----------
    images : sequence of array_like, shape (H, W, 3)
        RGB images in [0, 1] (or uint8).
    titles : sequence of str, optional
        One title per image.
    suptitle : str, optional
        Title of the figure.
    size : float, optional
        Side of each panel, in inches.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per image, without axes.

    See Also
    --------
    animlib.morphing3d.render_volume : the renderings shown.
    animlib.morphing3d.morph_volumes : the volume morph.
    course/05_morphing_3d.ipynb : the chapter notebook.
    """
    fig = new_figure(figsize=(size * len(images), size + 0.4))
    for i, image in enumerate(images):
        ax = fig.add_subplot(1, len(images), i + 1)
        ax.imshow(image, interpolation="nearest")
        ax.set_axis_off()
        if titles is not None:
            ax.set_title(titles[i], fontsize=10)
    if suptitle:
        fig.suptitle(suptitle)
    return fig


def _box_lines(feature):
    from animlib.morphing3d import FEATURE_KINDS

    n = FEATURE_KINDS[feature.kind]
    half = np.where(np.arange(3) < n, feature.scales / 2, 0.0)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    world = feature.centre + corners @ feature.axes
    pairs = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
    return np.array([[world[i], world[j]] for i, j in pairs])


def plot_feature_pair(source_mesh, target_mesh, source_features, target_features, *, limit=1.4):
    """Source and target with their feature elements (boxes, rectangles, lines, points) and frames.

    Parameters
    ----------
    source_mesh, target_mesh : tuple (V, F)
        The two meshes, V of shape (n, 3) in m and F of shape (m, 3).
    source_features, target_features : sequence of animlib.morphing3d.Feature
        Corresponding feature elements of each mesh.
    limit : float, optional
        Half-width of the cube shown, in m.

    Returns
    -------
    matplotlib.figure.Figure
        Two 3D panels: each translucent mesh with its features' boxes (black) and local frames
        (x red, y green, z blue).

    See Also
    --------
    animlib.morphing3d.make_feature : the feature elements.
    animlib.morphing3d.warp_points : the warp they drive.
    course/05_morphing_3d.ipynb : the chapter notebook.
    """
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    from animlib.viz._common import draw_frame

    fig = new_figure(figsize=(8.5, 4.0))
    for i, ((V, F), features, title) in enumerate(((source_mesh, source_features, "source S"),
                                                   (target_mesh, target_features, "target T"))):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        style_axes_3d(ax, limit)
        draw_mesh(ax, V, F, alpha=0.35)
        for f in features:
            ax.add_collection3d(Line3DCollection(_box_lines(f), colors="black", linewidths=1.2))
            draw_frame(ax, f.axes.T, f.centre, 0.35, labels=None, linewidth=2.0)
        ax.set_title(f"{title} with feature elements (c, x, y, z; s)", fontsize=10)
    return fig


def morph_slider(frames, ts, *, description="t", width=520):
    """An ipywidgets slider over precomputed frames (Figures or RGB arrays), one per ``t`` in ``ts``.

    Parameters
    ----------
    frames : sequence of matplotlib.figure.Figure or array_like, shape (H, W, 3)
        The frames, rendered to PNG once.
    ts : sequence of float
        The t of each frame (the slider's labels).
    description : str, optional
        Label of the slider.
    width : int, optional
        Width of the image, in pixels.

    Returns
    -------
    ipywidgets.VBox
        The slider above an ``ipywidgets.Image``; moving it swaps the precomputed PNG, so the
        morph is not recomputed.

    See Also
    --------
    plot_meshes : frames to put on the slider.
    course/05_morphing_3d.ipynb : the chapter notebook.
    """
    import io

    import ipywidgets as widgets
    from matplotlib.figure import Figure

    pngs = []
    for frame in frames:
        if isinstance(frame, Figure):
            pngs.append(figure_to_png(frame))
        else:
            fig = new_figure(figsize=(4, 4))
            ax = fig.add_subplot(1, 1, 1)
            ax.imshow(frame)
            ax.set_axis_off()
            buffer = io.BytesIO()
            fig.savefig(buffer, format="png")
            pngs.append(buffer.getvalue())
    image = widgets.Image(value=pngs[0], format="png", width=width)
    slider = widgets.SelectionSlider(options=[(f"{t:.2f}", i) for i, t in enumerate(ts)], value=0,
                                     description=description, continuous_update=True)

    def update(change):
        image.value = pngs[change["new"]]

    slider.observe(update, names="value")
    return widgets.VBox([slider, image])
