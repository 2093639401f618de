"""Drawing helpers shared by the plotting modules of :mod:`animlib.viz` (private).

Figures are plain :class:`matplotlib.figure.Figure` objects, not figures managed
by ``pyplot``: a notebook cell that ends with one displays it exactly once, a
widget can render it to PNG on every change, and nothing accumulates in
``pyplot``'s figure registry. Colours follow the usual axis convention:
x red, y green, z blue.
"""

from __future__ import annotations

import io

import numpy as np
from matplotlib.figure import Figure

__all__ = [
    "AXIS_COLORS",
    "new_figure",
    "new_axes_3d",
    "style_axes_3d",
    "draw_frame",
    "figure_to_png",
    "airplane_mesh",
    "circle_points",
]

#: Colour of each coordinate axis, by letter.
AXIS_COLORS = {"x": "#d62728", "y": "#2ca02c", "z": "#1f77b4"}


def new_figure(figsize=(5.0, 5.0), dpi=100):
    """Return a new :class:`~matplotlib.figure.Figure` (not registered with pyplot).

    Parameters
    ----------
    figsize : tuple of float, optional
        Width and height in inches.
    dpi : float, optional
        Dots per inch (the PNG of a ``figsize=(5, 5)`` figure is 500 x 500 pixels at 100).

    Returns
    -------
    matplotlib.figure.Figure
        An empty figure with the ``"constrained"`` layout engine, not in pyplot's registry.

    See Also
    --------
    new_axes_3d : add a styled 3D axes to the figure.
    figure_to_png : render the figure for a widget.
    course/03_rotations.ipynb : the rotations chapter, whose pictures use these helpers.
    """
    return Figure(figsize=figsize, dpi=dpi, layout="constrained")


def style_axes_3d(ax, limit=1.2, *, elev=22.0, azim=-58.0, axis_off=True):
    """Give a 3D axes equal scales on all axes, fixed limits and an orthographic view.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to style (changed in place).
    limit : float, optional
        Half-width of the cube ``[-limit, limit]^3`` shown, in scene units (m).
    elev, azim : float, optional
        Camera elevation and azimuth in degrees (Matplotlib's ``view_init``).
    axis_off : bool, optional
        Hide the axes box; otherwise label the axes x, y, z.

    Returns
    -------
    mpl_toolkits.mplot3d.axes3d.Axes3D
        ``ax`` itself, for chaining.

    See Also
    --------
    new_axes_3d : create and style in one call.
    course/03_rotations.ipynb : the rotations chapter, whose pictures use these helpers.
    """
    ax.set_xlim(-limit, limit)
    ax.set_ylim(-limit, limit)
    ax.set_zlim(-limit, limit)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_proj_type("ortho")
    ax.view_init(elev=elev, azim=azim)
    if axis_off:
        ax.set_axis_off()
    else:
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_zlabel("z")
    return ax


def new_axes_3d(fig, *args, limit=1.2, **kwargs):
    """Add a styled 3D axes to ``fig`` (``args`` as for ``Figure.add_subplot``).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to add the axes to.
    *args
        Subplot position, as for ``Figure.add_subplot`` (``(1, 1, 1)`` if empty).
    limit : float, optional
        Half-width of the cube shown, in scene units (m).
    **kwargs
        ``elev``, ``azim`` and ``axis_off``, passed to :func:`style_axes_3d`.

    Returns
    -------
    mpl_toolkits.mplot3d.axes3d.Axes3D
        The new axes, orthographic, with equal scales.

    See Also
    --------
    style_axes_3d : the styling applied.
    new_figure : the figure to add it to.
    course/03_rotations.ipynb : the rotations chapter, whose pictures use these helpers.
    """
    ax = fig.add_subplot(*(args or (1, 1, 1)), projection="3d")
    return style_axes_3d(ax, limit, **kwargs)


def draw_frame(ax, matrix=None, origin=(0.0, 0.0, 0.0), length=1.0, *, labels=("x", "y", "z"),
               linewidth=2.0, alpha=1.0, linestyle="-", label_offset=1.12):
    """Draw the three axes of a frame (the columns of ``matrix``) from ``origin``.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    matrix : array_like, shape (3, 3), optional
        Rotation matrix whose columns are the frame's x, y, z axes (identity if None).
    origin : array_like, shape (3,), optional
        Origin of the frame, in scene units (m).
    length : float, optional
        Length of each drawn axis.
    labels : sequence of 3 str, optional
        Text at the tip of each axis; empty or None draws no labels.
    linewidth, alpha : float, optional
        Line width (points) and opacity of the axes.
    linestyle : str, optional
        Matplotlib line style.
    label_offset : float, optional
        Where the labels sit, as a fraction of ``length``.

    Returns
    -------
    list of mpl_toolkits.mplot3d.art3d.Line3D
        The x, y and z axis lines, coloured red, green, blue; their data are ``origin`` and
        ``origin + length * matrix[:, k]``.

    See Also
    --------
    animlib.rotations.matrix_from_quat : a frame's matrix from a quaternion.
    course/03_rotations.ipynb : the rotations chapter, whose pictures use these helpers.
    """
    matrix = np.eye(3) if matrix is None else np.asarray(matrix, dtype=float)
    origin = np.asarray(origin, dtype=float)
    lines = []
    for k, name in enumerate("xyz"):
        tip = origin + length * matrix[:, k]
        (line,) = ax.plot(*np.stack([origin, tip], axis=1), color=AXIS_COLORS[name],
                          linewidth=linewidth, alpha=alpha, linestyle=linestyle)
        lines.append(line)
        if labels:
            ax.text(*(origin + label_offset * length * matrix[:, k]), labels[k],
                    color=AXIS_COLORS[name], fontsize=11, ha="center", va="center", alpha=alpha)
    return lines


def figure_to_png(fig, dpi=None):
    r"""Render ``fig`` to PNG bytes (used by widgets that show an ``ipywidgets.Image``).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to render.
    dpi : float, optional
        Resolution; the figure's own when None.

    Returns
    -------
    bytes
        The PNG file's content (starts with ``b"\x89PNG"``).

    See Also
    --------
    new_figure : the figures it renders.
    course/03_rotations.ipynb : the rotations chapter, whose pictures use these helpers.

    Examples
    --------
    >>> figure_to_png(new_figure((1.0, 1.0)))[:4]
    b'\x89PNG'
    """
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()


def airplane_mesh(scale=1.0):
    """A small airplane in its body frame: nose along +x, wings along y, fin along +z.

    Parameters
    ----------
    scale : float, optional
        Length of the nose (``x = scale``); the plane is about ``1.8 * scale`` long.

    Returns
    -------
    vertices : ndarray, shape (n, 3)
    faces : ndarray, shape (m, 3)
        Triangles indexing ``vertices``.
    parts : ndarray, shape (m,)
        0 fuselage, 1 wings, 2 tail fin (for colouring).

    See Also
    --------
    animlib.viz.rotations.draw_body : draws this mesh rotated.
    course/03_rotations.ipynb : the rotations chapter, whose pictures use these helpers.
    """
    vertices = np.array([
        [1.00, 0.00, 0.00],    # 0 nose
        [-0.80, 0.00, 0.00],   # 1 tail
        [0.05, 0.13, 0.00],    # 2 fuselage left
        [0.05, -0.13, 0.00],   # 3 fuselage right
        [0.05, 0.00, 0.11],    # 4 fuselage top
        [0.05, 0.00, -0.11],   # 5 fuselage bottom
        [0.25, 0.00, 0.00],    # 6 wing root front
        [-0.30, 0.95, 0.00],   # 7 left wing tip front
        [-0.48, 0.95, 0.00],   # 8 left wing tip back
        [-0.25, 0.00, 0.00],   # 9 wing root back
        [-0.30, -0.95, 0.00],  # 10 right wing tip front
        [-0.48, -0.95, 0.00],  # 11 right wing tip back
        [-0.55, 0.00, 0.00],   # 12 fin root front
        [-0.88, 0.00, 0.42],   # 13 fin tip back
        [-0.72, 0.00, 0.42],   # 14 fin tip front
    ]) * float(scale)
    faces = np.array([
        [0, 2, 4], [0, 4, 3], [0, 3, 5], [0, 5, 2],   # nose cone
        [1, 4, 2], [1, 3, 4], [1, 5, 3], [1, 2, 5],   # tail cone
        [6, 7, 8], [6, 8, 9], [6, 10, 11], [6, 11, 9],  # wings
        [12, 14, 13], [12, 13, 1],                    # fin
    ])
    parts = np.array([0] * 8 + [1] * 4 + [2] * 2)
    return vertices, faces, parts


def circle_points(n=97, plane=(0, 1), radius=1.0):
    """Points of a closed circle of ``radius`` in the coordinate plane ``plane``.

    Parameters
    ----------
    n : int, optional
        Number of points, the last one repeating the first.
    plane : tuple of 2 int, optional
        The two coordinate axes spanning the circle's plane: ``(0, 1)`` is the x-y plane,
        ``(1, 2)`` the y-z plane; the first point lies on the first axis.
    radius : float, optional
        Radius, in scene units.

    Returns
    -------
    ndarray, shape (n, 3)
        The points, centred at the origin, so that a line through them is closed.

    See Also
    --------
    animlib.viz.rotations.draw_gimbal : draws the gimbal rings with it.
    course/03_rotations.ipynb : the rotations chapter, whose pictures use these helpers.

    Examples
    --------
    >>> circle_points(5, plane=(1, 2)).round(12)[1].tolist()  # a quarter turn: on the z axis
    [0.0, 0.0, 1.0]
    """
    phi = np.linspace(0.0, 2.0 * np.pi, n)
    points = np.zeros((n, 3))
    points[:, plane[0]] = radius * np.cos(phi)
    points[:, plane[1]] = radius * np.sin(phi)
    return points
