"""Pictures and the face-IK widget of the faces chapter (``course/12_faces.ipynb``).

All the maths comes from :mod:`animlib.blendshapes` (shapes ``(F, V, 3)`` in
metres, ``shapes[0]`` neutral, z up, the face looking along -y); this module
only draws. Slider values are in millimetres. Every ``plot_*`` function returns
a :class:`matplotlib.figure.Figure` not registered with ``pyplot``.
"""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np
from matplotlib import colormaps
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from animlib import blendshapes as bs
from animlib._validation import check_array
from animlib.viz._common import figure_to_png, new_figure

__all__ = [
    "draw_face",
    "plot_expressions",
    "plot_face_ik",
    "plot_ik_cases",
    "FaceIKWidget",
]

_LIGHT = np.array([-0.4, -1.0, 0.6]) / np.linalg.norm([-0.4, -1.0, 0.6])


def _face_axes(fig, *args):
    ax = fig.add_subplot(*args, projection="3d")
    ax.view_init(elev=8.0, azim=-90.0)          # from the front: the face looks along -y
    ax.set_proj_type("ortho")
    ax.set_xlim(-0.085, 0.085)
    ax.set_ylim(-0.12, 0.05)
    ax.set_zlim(-0.115, 0.085)
    ax.set_box_aspect((0.17, 0.17, 0.2))
    ax.set_axis_off()
    return ax


def draw_face(ax, vertices, faces, *, displacement=None, controls=None, targets=None):
    """Draw a face, shaded, optionally coloured by displacement (mm) from the neutral face.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on (see the front view of :func:`plot_expressions`).
    vertices : array_like, shape (V, 3)
        Vertex positions, in m.
    faces : array_like of int, shape (T, 3)
        Triangles indexing ``vertices``.
    displacement : array_like, shape (V,), optional
        Per-vertex displacement in mm; the skin tone turns to the colour map, fully at 10 mm.
        Plain skin if None.
    controls : array_like, shape (L, 3), optional
        Control-point positions in m, drawn as blue dots.
    targets : array_like, shape (L, 3), optional
        Their targets in m, drawn as red crosses, each joined to its control point.

    Returns
    -------
    None
        Draws on ``ax``.

    See Also
    --------
    animlib.blendshapes.blend_shapes : the face to draw.
    course/12_faces.ipynb : the chapter notebook.
    """
    vertices = np.asarray(vertices, float)
    tris = vertices[np.asarray(faces)]
    normal = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-15)
    shade = 0.35 + 0.65 * np.clip(np.abs(normal @ _LIGHT), 0.0, 1.0)
    base = np.array([0.93, 0.80, 0.70])
    if displacement is None:
        colors = np.clip(base[None] * shade[:, None], 0, 1)
    else:   # skin tone blended toward the colour map by the displacement (full at 10 mm)
        value = np.asarray(displacement, float)[np.asarray(faces)].mean(axis=1)
        t = np.clip(value / 10.0, 0, 1)[:, None]
        hot = colormaps["plasma"](0.25 + 0.6 * t[:, 0])[:, :3]
        colors = np.clip(((1 - t) * base + t * hot) * shade[:, None], 0, 1)
    ax.add_collection3d(Poly3DCollection(tris, facecolors=colors, edgecolors="none"))
    if controls is not None:
        controls = np.asarray(controls)
        ax.scatter(*(controls + [0, -0.004, 0]).T, color="#1f77b4", s=22, depthshade=False,
                   zorder=10)
    if targets is not None:
        targets = np.asarray(targets)
        ax.scatter(*(targets + [0, -0.004, 0]).T, color="#d62728", marker="x", s=40,
                   depthshade=False, zorder=11)
        if controls is not None:
            for a, b in zip(controls, targets):
                ax.plot(*np.stack([a, b]).T + np.array([[0], [-0.004], [0]]), color="#d62728",
                        lw=1.0, zorder=11)


def plot_expressions(model, *, ncols=5):
    """The neutral face and each expression shape, coloured by displacement (mm).

    Parameters
    ----------
    model : animlib.blendshapes.FaceModel
        The face: ``names`` (F,), ``shapes`` (F, V, 3) in m with ``shapes[0]`` neutral,
        ``faces`` (T, 3) and ``landmarks``.
    ncols : int, optional
        Faces per row.

    Returns
    -------
    matplotlib.figure.Figure
        One front view per shape, the expressions coloured by their displacement from the
        neutral face and titled with its largest value (mm).

    See Also
    --------
    animlib.blendshapes.face_model : the course's face.
    course/12_faces.ipynb : the chapter notebook.
    """
    n = len(model.names)
    nrows = int(np.ceil(n / ncols))
    fig = new_figure((2.1 * ncols, 2.4 * nrows))
    for k, name in enumerate(model.names):
        ax = _face_axes(fig, nrows, ncols, k + 1)
        moved = 1e3 * np.linalg.norm(model.shapes[k] - model.shapes[0], axis=1)
        draw_face(ax, model.shapes[k], model.faces, displacement=moved if k else None)
        ax.set_title(f"{k}: {name}" + (f"\nmax {moved.max():.0f} mm" if k else ""), fontsize=8)
    return fig


def plot_face_ik(model, controls, targets, weights, *, figure=None, title=None):
    """The solved face with its control points and targets, and the weights as bars.

    Parameters
    ----------
    model : animlib.blendshapes.FaceModel
        The face: ``names`` (F,), ``shapes`` (F, V, 3) in m with ``shapes[0]`` neutral,
        ``faces`` (T, 3) and ``landmarks``.
    controls : array_like of int, shape (L,)
        Vertex indices of the control points.
    targets : array_like, shape (L, 3)
        Their targets, in m.
    weights : array_like, shape (F,)
        Blend weights C_f, the solution of face IK (sum 1).
    figure : matplotlib.figure.Figure, optional
        Redraw into this figure (cleared first) instead of a new one.
    title : str, optional
        Title of the face panel (the largest miss in mm if None).

    Returns
    -------
    matplotlib.figure.Figure
        Left, the blended face with control points and targets; right, the weights as horizontal
        bars titled with their sum.

    Raises
    ------
    ValueError
        If ``weights`` does not have shape (F,) for the F shapes of ``model`` or is not finite.

    See Also
    --------
    animlib.blendshapes.face_ik : the weights drawn.
    animlib.blendshapes.blend_shapes : the face drawn.
    course/12_faces.ipynb : the chapter notebook.
    """
    weights = check_array(weights, "weights", shape=(len(model.names),))
    face = bs.blend_shapes(model.shapes, weights)
    fig = figure if figure is not None else new_figure((8.6, 3.8))
    fig.clear()
    ax = _face_axes(fig, 1, 2, 1)
    controls = np.asarray(controls)
    draw_face(ax, face, model.faces, controls=face[controls], targets=targets)
    error = 1e3 * np.linalg.norm(face[controls] - np.asarray(targets), axis=1).max()
    ax.set_title(title or f"face IK: largest miss {error:.2f} mm", fontsize=9)
    bar = fig.add_subplot(1, 2, 2)
    colors = ["0.6"] + ["#4e79a7"] * (len(weights) - 1)
    bar.barh(np.arange(len(weights)), weights, color=colors)
    bar.set_yticks(np.arange(len(weights)), model.names, fontsize=7)
    bar.invert_yaxis()
    bar.set_xlim(min(0.0, weights.min() - 0.05), max(1.0, weights.max() + 0.05))
    bar.axvline(0, color="k", lw=0.6)
    bar.set_xlabel("weight $C_f$ (sum = 1)")
    bar.set_title(f"weights, sum {weights.sum():.6f}", fontsize=9)
    return fig


def plot_ik_cases(model, cases):
    """Several face-IK solves side by side: ``cases`` is a list of (title, controls, targets, weights).

    Parameters
    ----------
    model : animlib.blendshapes.FaceModel
        The face: ``names`` (F,), ``shapes`` (F, V, 3) in m with ``shapes[0]`` neutral,
        ``faces`` (T, 3) and ``landmarks``.
    cases : sequence of (str, array_like, array_like, array_like)
        ``(title, controls, targets, weights)`` per panel: control vertex indices (L,), targets
        (L, 3) in m and weights (F,).

    Returns
    -------
    matplotlib.figure.Figure
        One front view per case, titled with the largest miss (mm) and the two largest weights.

    See Also
    --------
    animlib.blendshapes.face_ik : the solves drawn.
    course/12_faces.ipynb : the chapter notebook.
    """
    fig = new_figure((2.6 * len(cases), 3.4))
    for k, (title, controls, targets, weights) in enumerate(cases):
        ax = _face_axes(fig, 1, len(cases), k + 1)
        face = bs.blend_shapes(model.shapes, weights)
        controls = np.asarray(controls)
        draw_face(ax, face, model.faces, controls=face[controls], targets=targets)
        miss = 1e3 * np.linalg.norm(face[controls] - targets, axis=1).max()
        top = np.argsort(weights)[::-1][:2]
        ax.set_title(f"{title}\nmiss {miss:.2f} mm; " +
                     ", ".join(f"{model.names[i]} {weights[i]:.2f}" for i in top), fontsize=7)
    return fig


class FaceIKWidget(widgets.VBox):
    """Three control points moved by sliders (mm); face IK re-solved and drawn on each change.

    Parameters
    ----------
    model : animlib.blendshapes.FaceModel
        The face.
    landmarks : sequence of three str
        Names in ``model.landmarks`` of the controlled vertices.
    bounds : tuple of 2 float or None, optional
        Bounds on every weight, passed to :func:`animlib.blendshapes.face_ik`.
    regularisation : float, optional
        Initial Tikhonov weight lambda (m²) of the solve; a log slider from 1e-9 to 1e-3.
    dpi : float, optional
        Resolution of the rendered figure.

    Attributes
    ----------
    sliders : dict
        ``(landmark, axis) -> FloatSlider`` of the offsets in mm (axes x and z).
    image : ipywidgets.Image
    weights : numpy.ndarray
        The current solution.

    See Also
    --------
    animlib.blendshapes.face_ik : the solve on every change.
    plot_face_ik : the picture drawn.
    course/12_faces.ipynb : the chapter notebook.
    """

    def __init__(self, model, landmarks=("mouth_left", "chin", "brow_right"), *,
                 bounds=(0.0, 1.0), regularisation=1e-6, dpi=70):
        self.model = model
        self.landmarks = tuple(landmarks)
        self.controls = np.array([model.landmarks[name] for name in self.landmarks])
        self.bounds = bounds
        self.figure = new_figure((8.6, 3.8), dpi=dpi)
        self.sliders = {}
        rows = []
        for name in self.landmarks:
            row = []
            for axis in ("x", "z"):
                slider = widgets.FloatSlider(value=0.0, min=-20.0, max=20.0, step=0.5,
                                             description=f"{name} {axis} [mm]",
                                             continuous_update=False,
                                             style={"description_width": "130px"},
                                             layout=widgets.Layout(width="330px"))
                slider.observe(lambda _: self.render(), names="value")
                self.sliders[(name, axis)] = slider
                row.append(slider)
            rows.append(widgets.HBox(row))
        self.regularisation = widgets.FloatLogSlider(value=regularisation, base=10, min=-9,
                                                     max=-3, description="λ [m²]",
                                                     continuous_update=False)
        self.regularisation.observe(lambda _: self.render(), names="value")
        self.image = widgets.Image(format="png")
        super().__init__([*rows, self.regularisation, self.image])
        self.add_class("animlib-face-ik")
        self.render()

    @property
    def targets(self):
        """The control points' targets (L, 3) in metres."""
        targets = self.model.shapes[0, self.controls].copy()
        for k, name in enumerate(self.landmarks):
            targets[k, 0] += 1e-3 * self.sliders[(name, "x")].value
            targets[k, 2] += 1e-3 * self.sliders[(name, "z")].value
        return targets

    def render(self):
        """Solve face IK for the sliders' targets and draw the face and the weights."""
        self.weights = bs.face_ik(self.model.shapes, self.controls, self.targets,
                                  bounds=self.bounds, regularisation=self.regularisation.value)
        plot_face_ik(self.model, self.controls, self.targets, self.weights, figure=self.figure)
        self.image.value = figure_to_png(self.figure)
