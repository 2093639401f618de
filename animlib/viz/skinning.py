"""Pictures and the twist widget of the skinning chapter (``course/12_skinning.ipynb``).

All the maths comes from :mod:`animlib.skinning` (bone transforms ``B_i M_i^-1``
as 4x4 matrices, weights ``(V, B)``, metres, radians); this module only draws.
Degrees appear only on slider labels. Every ``plot_*`` function returns a
:class:`matplotlib.figure.Figure` not registered with ``pyplot``;
`render_weights` returns a PyVista off-screen screenshot as an image array.
"""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np
from matplotlib import colormaps
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from animlib import skinning as sk
from animlib._validation import check_array, check_direction, check_indices, check_scalar
from animlib.viz._common import figure_to_png, new_figure

__all__ = [
    "BONE_COLORS",
    "twist_transforms",
    "draw_mesh",
    "draw_bones",
    "plot_binding",
    "plot_vertex_blending",
    "plot_candy_wrapper",
    "plot_candy_wrapper_law",
    "CandyWrapperWidget",
    "render_weights",
    "plot_weight_renders",
    "plot_weight_profiles",
]

#: One colour per bone (cycled).
BONE_COLORS = ("#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948")


def twist_transforms(twist, joint=(1.0, 0.0, 0.0), axis=(1.0, 0.0, 0.0)):
    """Skinning transforms ``(2, 4, 4)`` of a two-bone limb: bone 0 still, bone 1 twisted.

    Bone 1 turns by ``twist`` (rad) about the line through ``joint`` along ``axis``.

    Parameters
    ----------
    twist : float
        Twist angle of bone 1, in rad.
    joint : array_like, shape (3,), optional
        A point on the twist axis (the head of bone 1), in m.
    axis : array_like, shape (3,), optional
        Direction of the twist axis (normalised here, non-zero).

    Returns
    -------
    ndarray, shape (2, 4, 4)
        Skinning transforms ``B_i M_i^-1``: the identity for bone 0 and, for bone 1, the
        rotation by ``twist`` about the line through ``joint`` along ``axis``.

    Raises
    ------
    ValueError
        If ``twist`` is not a finite scalar, ``axis`` is not a non-zero finite vector of shape
        (3,) or ``joint`` does not have shape (3,).
    TypeError
        If ``twist`` is not a real number.

    See Also
    --------
    animlib.skinning.skinning_transforms : the transforms built.
    plot_candy_wrapper : the limb twisted with them.
    course/12_skinning.ipynb : the chapter notebook.

    Examples
    --------
    >>> T = twist_transforms(np.pi / 2)          # a quarter turn about x
    >>> (T[1, :3, :3] @ [0.0, 1.0, 0.0]).round(12).tolist()
    [0.0, 0.0, 1.0]
    """
    twist = check_scalar(twist, "twist")
    axis = check_direction(axis, "axis")
    joint = check_array(joint, "joint", shape=(3,))
    q = np.concatenate([[np.cos(0.5 * twist)], np.sin(0.5 * twist) * axis])
    quats = np.array([[1.0, 0.0, 0.0, 0.0], q])
    rest = np.tile([1.0, 0.0, 0.0, 0.0], (2, 1))
    heads = np.array([[0.0, 0.0, 0.0], joint])
    return sk.skinning_transforms(quats, heads, rest, heads)


def _equal_axes(ax, points, pad=0.1):
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) + pad
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))


def draw_mesh(ax, vertices, faces, values=None, *, cmap="viridis", color="#c9cdd2",
              vmin=0.0, vmax=1.0, edges=False, alpha=1.0):
    """Add a triangle mesh to a 3D axes, coloured by per-vertex ``values`` or plain.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    vertices : array_like, shape (V, 3)
        Vertex positions, in m.
    faces : array_like of int, shape (T, 3)
        Triangles indexing ``vertices``.
    values : array_like, shape (V,), optional
        Per-vertex values (e.g. a bone's weights) averaged per face and coloured with ``cmap``;
        plain ``color`` if None.
    cmap : str, optional
        Matplotlib colour map name.
    color : colour, optional
        Face colour when ``values`` is None.
    vmin, vmax : float, optional
        Values mapped to the ends of the colour map.
    edges : bool, optional
        Draw faint triangle edges.
    alpha : float, optional
        Opacity in [0, 1].

    Returns
    -------
    mpl_toolkits.mplot3d.art3d.Poly3DCollection
        The faces added to ``ax``.

    Raises
    ------
    ValueError
        If ``vertices`` does not have shape (V, 3) or is not finite, ``faces`` does not have
        shape (T, 3) or indexes outside ``vertices``, ``values`` does not have shape (V,), or
        ``vmax`` is not greater than ``vmin``.

    See Also
    --------
    render_weights : the PyVista version for weights.
    course/12_skinning.ipynb : the chapter notebook.
    """
    vertices = check_array(vertices, "vertices", shape=(None, 3))
    faces = check_indices(faces, "faces", len(vertices), (None, 3))
    if values is None:
        colors = color
    else:
        values = check_array(values, "values", shape=(len(vertices),))
        vmin = check_scalar(vmin, "vmin")
        vmax = check_scalar(vmax, "vmax", low=vmin, low_inclusive=False)
        face_values = values[faces].mean(axis=1)
        colors = colormaps[cmap]((face_values - vmin) / (vmax - vmin))
    poly = Poly3DCollection(vertices[faces], facecolors=colors, alpha=alpha,
                            edgecolors="#55555540" if edges else "none", linewidths=0.2)
    ax.add_collection3d(poly)
    return poly


def draw_bones(ax, heads, tails, *, width=3.0):
    """Draw bones as coloured segments with their joints.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    heads, tails : array_like, shape (B, 3)
        Joint (head) and tip (tail) of each bone, in m.
    width : float, optional
        Line width of the bones, in points.

    Returns
    -------
    None
        Draws a segment per bone in :data:`BONE_COLORS` and a black dot at each head.

    See Also
    --------
    animlib.skinning.bone_handles : bones of a limb.
    course/12_skinning.ipynb : the chapter notebook.
    """
    for i, (head, tail) in enumerate(zip(np.asarray(heads), np.asarray(tails))):
        color = BONE_COLORS[i % len(BONE_COLORS)]
        ax.plot(*np.stack([head, tail]).T, color=color, lw=width, zorder=5)
        ax.scatter(*head, color="k", s=14, zorder=6)


def _axes3d(fig, *args, elev=18.0, azim=-64.0):
    ax = fig.add_subplot(*args, projection="3d")
    ax.view_init(elev=elev, azim=azim)
    ax.set_proj_type("ortho")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    return ax


def plot_binding(vertices, faces, heads, tails, weights, *, titles=None):
    """The rest pose (静止姿势): the skin, the embedded skeleton and each vertex's strongest bone.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Rest-pose vertex positions, in m.
    faces : array_like of int, shape (T, 3)
        Triangles indexing ``vertices``.
    heads, tails : array_like, shape (B, 3)
        Joint (head) and tip (tail) of each bone, in m.
    weights : array_like or scipy.sparse matrix, shape (V, B)
        Skinning weights, rows summing to 1.
    titles : sequence of str, optional
        Its first entry replaces the left panel's title.

    Returns
    -------
    matplotlib.figure.Figure
        Left, the translucent skin with the skeleton; right, the vertices coloured by their
        strongest bone.

    Raises
    ------
    ValueError
        If ``vertices`` does not have shape (V, 3) or is not finite.

    See Also
    --------
    animlib.skinning.bounded_biharmonic_weights : weights to show.
    animlib.skinning.check_weights : the weight rules.
    course/12_skinning.ipynb : the chapter notebook.
    """
    vertices = check_array(vertices, "vertices", shape=(None, 3))
    weights = np.asarray(weights.toarray() if hasattr(weights, "toarray") else weights)
    fig = new_figure((9.0, 3.6))
    ax = _axes3d(fig, 1, 2, 1)
    draw_mesh(ax, vertices, faces, alpha=0.25, edges=True)
    draw_bones(ax, heads, tails)
    _equal_axes(ax, vertices)
    ax.set_title((titles or ("rest pose: skin + skeleton",))[0])
    ax = _axes3d(fig, 1, 2, 2)
    strongest = np.argmax(weights, axis=1)
    colors = np.array([BONE_COLORS[b % len(BONE_COLORS)] for b in strongest])
    ax.scatter(*vertices.T, c=colors, s=4)
    draw_bones(ax, heads, tails)
    _equal_axes(ax, vertices)
    ax.set_title("binding: each vertex's largest weight")
    return fig


def plot_vertex_blending(point, weights, bone_transforms, *, labels=None):
    """One vertex blended step by step: its image under each bone, then the weighted sum.

    ``point`` (3,), ``weights`` (B,), ``bone_transforms`` (B, 4, 4). The images
    ``B_i M_i^-1 P`` are drawn with their weights; the LBS result is their
    weighted average (a point inside their convex hull).

    Parameters
    ----------
    point : array_like, shape (3,)
        The rest vertex P, in m.
    weights : array_like, shape (B,)
        Its weights w_i.
    bone_transforms : array_like, shape (B, 4, 4)
        Skinning transforms ``B_i M_i^-1``.
    labels : sequence of str, optional
        Bone names for the legend.

    Returns
    -------
    matplotlib.figure.Figure
        Top view (x-y, m): P, its image under each bone with the weight, the LBS result (their
        weighted average) and the DQS result.

    Raises
    ------
    ValueError
        If ``point`` does not have shape (3,), ``weights`` is not 1-D or ``bone_transforms``
        does not have shape (B, 4, 4), or a value is not finite (and as
        :func:`animlib.skinning.linear_blend_skinning` checks the weights).

    See Also
    --------
    animlib.skinning.linear_blend_skinning : the LBS point.
    animlib.skinning.dual_quaternion_skinning : the DQS point.
    course/12_skinning.ipynb : the chapter notebook.
    """
    point = check_array(point, "point", shape=(3,))
    weights = check_array(weights, "weights", shape=(None,))
    transforms = check_array(bone_transforms, "bone_transforms", shape=(len(weights), 4, 4))
    images = transforms[:, :3, :3] @ point + transforms[:, :3, 3]
    blended = sk.linear_blend_skinning(point[None], weights[None], transforms)[0]
    dqs = sk.dual_quaternion_skinning(point[None], weights[None], transforms)[0]
    fig = new_figure((5.2, 4.4))
    ax = fig.add_subplot()
    ax.scatter(*point[:2], marker="s", color="k", label="rest vertex P")
    for i, image in enumerate(images):
        color = BONE_COLORS[i % len(BONE_COLORS)]
        name = labels[i] if labels else f"bone {i}"
        ax.annotate("", image[:2], point[:2], arrowprops=dict(arrowstyle="->", color=color,
                                                            alpha=0.5))
        ax.scatter(*image[:2], color=color, s=60,
                   label=f"$B_{i}M_{i}^{{-1}}P$ ({name}), $w_{i}$ = {weights[i]:.2f}")
    ax.scatter(*blended[:2], marker="*", s=180, color="#e15759", zorder=5,
               label=r"LBS: $\sum_i w_i B_i M_i^{-1} P$")
    ax.scatter(*dqs[:2], marker="P", s=120, color="#59a14f", zorder=5, label="DQS")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("vertex blending of one vertex")
    ax.legend(fontsize=7, loc="best")
    return fig


def plot_candy_wrapper(vertices, faces, weights, twist, *, heads=None, tails=None,
                       figure=None):
    """LBS and DQS of a twisted limb side by side, coloured by the radius left at each vertex.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Rest-pose vertices of a limb along x, joint at x = 1 m.
    faces : array_like of int, shape (T, 3)
        Triangles indexing ``vertices``.
    weights : array_like, shape (V, 2)
        Weights of the two bones.
    twist : float
        Twist of bone 1 about x, in rad.
    heads, tails : array_like, shape (2, 3), optional
        Bones to draw on top.
    figure : matplotlib.figure.Figure, optional
        Redraw into this figure (cleared first) instead of a new one.

    Returns
    -------
    matplotlib.figure.Figure
        LBS (left) and DQS (right) of the twisted limb, coloured by the radius left at each
        vertex as a fraction of the rest radius, black lines of constant rest angle, titled with
        the smallest radius at the joint.

    Raises
    ------
    ValueError
        If ``twist`` is not finite, or the mesh or weights are malformed (raised by
        :func:`twist_transforms` and the skinning functions).

    See Also
    --------
    animlib.skinning.linear_blend_skinning : the left panel.
    animlib.skinning.dual_quaternion_skinning : the right panel.
    animlib.skinning.candy_wrapper_radius : the law it shows.
    course/12_skinning.ipynb : the chapter notebook.
    """
    transforms = twist_transforms(twist)
    lbs = sk.linear_blend_skinning(vertices, weights, transforms)
    dqs = sk.dual_quaternion_skinning(vertices, weights, transforms)
    rest_radius = np.linalg.norm(vertices[:, 1:], axis=1)
    rest_angle = np.arctan2(vertices[:, 2], vertices[:, 1])
    seams = (-np.pi / 2, 0.0, np.pi / 2, np.pi)
    fig = figure if figure is not None else new_figure((9.0, 3.4))
    fig.clear()
    for k, (name, skinned) in enumerate((("linear blend skinning", lbs),
                                         ("dual-quaternion skinning", dqs))):
        ax = _axes3d(fig, 1, 2, k + 1, elev=14.0, azim=-58.0)
        radius = np.linalg.norm(skinned[:, 1:], axis=1)
        ratio = np.divide(radius, rest_radius, out=np.ones_like(radius), where=rest_radius > 0)
        draw_mesh(ax, skinned, faces, ratio, cmap="RdYlGn", vmin=0.0, vmax=1.0, alpha=0.85)
        for phi in seams:  # lines of constant rest angle show how the skin turns
            on = np.flatnonzero(np.abs(np.angle(np.exp(1j * (rest_angle - phi)))) < 1e-6)
            on = on[np.argsort(vertices[on, 0])]
            ax.plot(*skinned[on].T, color="k", lw=1.2, zorder=4)
        if heads is not None:
            draw_bones(ax, heads, tails)
        _equal_axes(ax, vertices, pad=0.0)
        joint = np.abs(vertices[:, 0] - 1.0) < 0.02
        ax.set_title(f"{name}\nradius at the joint: {ratio[joint].min():.3f} "
                     f"(twist {np.degrees(twist):.0f}°)", fontsize=9)
    return fig


def plot_candy_wrapper_law(measured_twists=None, measured_lbs=None, measured_dqs=None):
    """The candy-wrapper law: radius |cos(θ/2)| under LBS, 1 under DQS, with measured points.

    Parameters
    ----------
    measured_twists : array_like, shape (k,), optional
        Twists at which the mesh was measured, in rad.
    measured_lbs, measured_dqs : array_like, shape (k,), optional
        Measured joint-ring radius (fraction of rest) under LBS and DQS.

    Returns
    -------
    matplotlib.figure.Figure
        The radius |cos(theta / 2)| (LBS) and 1 (DQS) against the twist in degrees, with the
        measured points.

    See Also
    --------
    animlib.skinning.candy_wrapper_radius : the curves.
    course/12_skinning.ipynb : the chapter notebook.
    """
    theta = np.linspace(0.0, 2.0 * np.pi, 361)
    fig = new_figure((5.6, 3.4))
    ax = fig.add_subplot()
    ax.plot(np.degrees(theta), sk.candy_wrapper_radius(theta, "lbs"), color="#e15759",
            label=r"LBS: $|\cos(\theta/2)|$")
    ax.plot(np.degrees(theta), sk.candy_wrapper_radius(theta, "dqs"), color="#59a14f",
            label="DQS: 1")
    if measured_twists is not None:
        ax.scatter(np.degrees(measured_twists), measured_lbs, color="#e15759", s=18,
                   label="LBS, measured on the mesh")
        ax.scatter(np.degrees(measured_twists), measured_dqs, color="#59a14f", s=18,
                   marker="s", label="DQS, measured on the mesh")
    ax.set_xlabel("twist θ of the second bone [°]")
    ax.set_ylabel("skin radius at the 0.5/0.5 joint ring [× rest]")
    ax.set_xlim(0, 360)
    ax.set_ylim(-0.05, 1.1)
    ax.set_title("the candy wrapper")
    ax.legend(fontsize=8)
    return fig


class CandyWrapperWidget(widgets.VBox):
    """A twist slider (degrees) driving `plot_candy_wrapper`, LBS and DQS side by side.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Rest-pose vertex positions, in m.
    faces : array_like of int, shape (T, 3)
        Triangles indexing ``vertices``.
    weights : array_like, shape (V, 2)
        Weights of the two bones.
    heads, tails : array_like, shape (2, 3), optional
        Bones to draw.
    twist : float, optional
        Initial twist, in rad (the slider shows degrees).
    dpi : float, optional
        Resolution of the rendered figure.

    Attributes
    ----------
    slider : ipywidgets.FloatSlider
    image : ipywidgets.Image
        PNG re-rendered on every change.

    See Also
    --------
    plot_candy_wrapper : the picture redrawn.
    course/12_skinning.ipynb : the chapter notebook.
    """

    def __init__(self, vertices, faces, weights, *, heads=None, tails=None, twist=np.pi / 2,
                 dpi=70):
        self._mesh = (vertices, faces, weights, heads, tails)
        self.figure = new_figure((9.0, 3.4), dpi=dpi)
        self.slider = widgets.FloatSlider(value=float(np.degrees(twist)), min=0.0, max=360.0,
                                          step=5.0, description="twist [°]",
                                          continuous_update=False,
                                          layout=widgets.Layout(width="420px"))
        self.image = widgets.Image(format="png")
        super().__init__([self.slider, self.image])
        self.add_class("animlib-candy-wrapper")
        self.slider.observe(lambda _: self.render(), names="value")
        self.render()

    def render(self):
        """Draw the current twist into the image."""
        vertices, faces, weights, heads, tails = self._mesh
        plot_candy_wrapper(vertices, faces, weights, np.radians(self.slider.value),
                           heads=heads, tails=tails, figure=self.figure)
        self.image.value = figure_to_png(self.figure)


def render_weights(vertices, faces, values, *, heads=None, tails=None, window_size=(520, 300),
                   cmap="viridis", camera_position=None):
    """Paint per-vertex weights on the mesh with PyVista, off screen; returns the image (H, W, 3).

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Vertex positions, in m.
    faces : array_like of int, shape (T, 3)
        Triangles indexing ``vertices``.
    values : array_like, shape (V,)
        Per-vertex weights in [0, 1] painted with ``cmap``.
    heads, tails : array_like, shape (B, 3), optional
        Bones drawn as white lines.
    window_size : tuple of 2 int, optional
        Image width and height in pixels.
    cmap : str, optional
        Colour map name.
    camera_position : optional
        A PyVista camera position (a view from the front-right if None).

    Returns
    -------
    ndarray of uint8, shape (H, W, 3)
        The screenshot.

    See Also
    --------
    animlib.skinning.bounded_biharmonic_weights : weights to paint.
    animlib.skinning.heat_weights : weights to paint.
    plot_weight_renders : a grid of these images.
    course/12_skinning.ipynb : the chapter notebook.
    """
    import pyvista as pv

    pv.OFF_SCREEN = True
    faces = np.asarray(faces)
    mesh = pv.PolyData(np.asarray(vertices, float),
                       np.hstack([np.full((len(faces), 1), 3), faces]).ravel())
    mesh.point_data["weight"] = np.asarray(values, float)
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.add_mesh(mesh, scalars="weight", cmap=cmap, clim=(0.0, 1.0), smooth_shading=True,
                     show_scalar_bar=False)
    if heads is not None:
        for head, tail in zip(np.asarray(heads), np.asarray(tails)):
            plotter.add_mesh(pv.Line(head, tail), color="white", line_width=4)
    if camera_position is not None:
        plotter.camera_position = camera_position
    else:
        plotter.view_vector((0.35, -1.0, 0.55), viewup=(0.0, 0.0, 1.0))
        plotter.reset_camera()
        plotter.camera.zoom(1.3)
    image = plotter.screenshot(return_img=True)
    plotter.close()
    return image


def plot_weight_renders(images, titles, *, ncols=3):
    """Show `render_weights` screenshots in a grid with titles and one colour bar.

    Parameters
    ----------
    images : sequence of ndarray, shape (H, W, 3)
        Screenshots from :func:`render_weights`.
    titles : sequence of str
        One title per image.
    ncols : int, optional
        Images per row.

    Returns
    -------
    matplotlib.figure.Figure
        The images in a grid and one viridis colour bar for w_i in [0, 1].

    See Also
    --------
    render_weights : the images.
    course/12_skinning.ipynb : the chapter notebook.
    """
    import matplotlib as mpl

    n = len(images)
    nrows = int(np.ceil(n / ncols))
    fig = new_figure((3.3 * ncols, 2.2 * nrows + 0.4))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax, image, title in zip(axes.ravel(), images, titles):
        ax.imshow(image)
        ax.set_title(title, fontsize=9)
    for ax in axes.ravel():
        ax.set_axis_off()
    mappable = mpl.cm.ScalarMappable(norm=mpl.colors.Normalize(0.0, 1.0), cmap="viridis")
    fig.colorbar(mappable, ax=axes.ravel().tolist(), shrink=0.6, label="weight $w_i$")
    return fig


def plot_weight_profiles(vertices, weight_sets, names, *, joints=(1.0, 2.0)):
    """Weights along the limb's axis (x), one panel per method, one curve per bone.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Vertices of a limb along x, in m.
    weight_sets : sequence of array_like, shape (V, B)
        One weight matrix per method.
    names : sequence of str
        One name per method.
    joints : sequence of float, optional
        x of the joints (dashed lines), in m.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per method: each bone's weight against x (m).

    See Also
    --------
    animlib.skinning.bounded_biharmonic_weights : one method.
    animlib.skinning.heat_weights : another.
    course/12_skinning.ipynb : the chapter notebook.
    """
    x = np.asarray(vertices)[:, 0]
    order = np.argsort(x)
    fig = new_figure((3.4 * len(weight_sets), 3.0))
    axes = fig.subplots(1, len(weight_sets), squeeze=False, sharey=True)[0]
    for ax, W, name in zip(axes, weight_sets, names):
        W = np.asarray(W)
        for b in range(W.shape[1]):
            ax.plot(x[order], W[order, b], ".", ms=2, color=BONE_COLORS[b % len(BONE_COLORS)],
                    label=f"bone {b}")
        for joint in joints:
            ax.axvline(joint, color="0.6", lw=0.8, ls="--")
        ax.set_xlabel("x along the limb [m]")
        ax.set_title(name, fontsize=9)
    axes[0].set_ylabel("weight $w_i$")
    axes[0].legend(fontsize=7, markerscale=4)
    return fig
