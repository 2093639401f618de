"""Pictures and animations of the cloth chapter.

Matplotlib figures are plain :class:`matplotlib.figure.Figure` objects; 3D
renders use PyVista off screen and return an RGB image (show it with
``matplotlib``'s ``imshow`` or ``IPython.display.Image``).  The maths is in
:mod:`animlib.cloth`.

See Also
--------
course/10_cloth.ipynb
"""

from __future__ import annotations

import numpy as np

from animlib import cloth
from animlib.viz._common import new_figure

__all__ = [
    "KIND_COLORS",
    "plot_spring_diagram",
    "draw_cloth",
    "plot_cloth",
    "animate_cloth",
    "render_cloth",
    "plot_catenaries",
    "plot_weil_drape",
]

#: Colour of each spring kind (structural, shear, bend).
KIND_COLORS = ("#d62728", "#2ca02c", "#1f77b4")


def plot_spring_diagram(shape=(5, 5), scheme="provot", center=None):
    """The sheet's diagram of spring kinds, drawn from the model's own springs.

    ``scheme="provot"``: three panels (structural, shear, bend springs of the
    particle ``center``, grey for the whole grid's springs of that kind).
    ``scheme="choi_ko"``: two panels, type-1 (sequential, red) and type-2
    (interlaced, blue) connections.

    Parameters
    ----------
    shape : tuple of 2 int, optional
        Grid size ``(rows, cols)`` of particles, spaced 1 m apart.
    scheme : {"provot", "choi_ko"}, optional
        Spring scheme passed to :func:`animlib.cloth.grid_springs`.
    center : int, optional
        Index of the particle whose springs are highlighted (the middle one if None).

    Returns
    -------
    matplotlib.figure.Figure
        One panel per spring kind, titled with the number of springs of that kind.

    See Also
    --------
    animlib.cloth.grid_springs : the springs drawn.
    course/10_cloth.ipynb : the chapter notebook.
    """
    rows, cols = shape
    positions = cloth.grid_positions(shape, size=(cols - 1, rows - 1))
    springs, kinds = cloth.grid_springs(shape, scheme=scheme)
    center = (rows // 2) * cols + cols // 2 if center is None else center
    if scheme == "provot":
        panels = [("structural springs", kinds == cloth.STRUCTURAL, KIND_COLORS[0]),
                  ("shear springs", kinds == cloth.SHEAR, KIND_COLORS[1]),
                  ("bend springs", kinds == cloth.BEND, KIND_COLORS[2])]
    else:
        panels = [("type 1: sequential", kinds != cloth.BEND, "#d62728"),
                  ("type 2: interlaced", kinds == cloth.BEND, "#1f77b4")]
    fig = new_figure(figsize=(3.2 * len(panels), 3.4))
    for k, (title, mask, color) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), k + 1)
        for i, j in springs[mask]:
            ax.plot(*positions[[i, j], :2].T, color="0.85", lw=0.8, zorder=1)
        mine = mask & ((springs[:, 0] == center) | (springs[:, 1] == center))
        for i, j in springs[mine]:
            ax.plot(*positions[[i, j], :2].T, color=color, lw=2.5, zorder=2)
        ax.scatter(*positions[:, :2].T, s=18, color="k", zorder=3)
        ax.scatter(*positions[center, :2], s=60, color=color, zorder=4)
        ax.set_title(f"{title}\n{int(mask.sum())} springs", fontsize=9)
        ax.set_aspect("equal")
        ax.set_axis_off()
    return fig


def draw_cloth(ax, positions, faces, *, color="#6a9fd4", alpha=1.0, edges=False):
    """Draw a cloth as a shaded triangle surface on a Matplotlib 3D axes.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    positions : ndarray, shape (n, 3)
        Particle positions, in m.
    faces : array_like of int, shape (m, 3)
        Triangles indexing ``positions``.
    color : str, optional
        Matplotlib colour of the surface.
    alpha : float, optional
        Opacity in [0, 1].
    edges : bool, optional
        Draw thin black triangle edges.

    Returns
    -------
    mpl_toolkits.mplot3d.art3d.Poly3DCollection
        The shaded surface added to ``ax``.

    See Also
    --------
    plot_cloth : still frames built from it.
    animlib.cloth.grid_faces : the triangles of a grid cloth.
    course/10_cloth.ipynb : the chapter notebook.
    """
    return ax.plot_trisurf(positions[:, 0], positions[:, 1], positions[:, 2], triangles=faces,
                           color=color, alpha=alpha, linewidth=0.2 if edges else 0.0,
                           edgecolor="k" if edges else None, shade=True)


def _set_limits(ax, positions, pad=0.05):
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    mid, half = (lo + hi) / 2, (hi - lo).max() / 2 + pad
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))


def plot_cloth(states, faces, titles=None, *, elev=20, azim=-60, ncols=None):
    """Still frames of one or several cloth states side by side.

    Parameters
    ----------
    states : sequence of animlib.cloth.State or of array_like, shape (n, 3)
        Cloth states (their ``positions`` are drawn) or particle positions, in m.
    faces : array_like of int, shape (m, 3)
        Triangles indexing the particles (``animlib.cloth.grid_faces``).
    titles : sequence of str, optional
        One title per state.
    elev, azim : float, optional
        Camera angles in degrees.
    ncols : int, optional
        Panels per row (all in one row if None).

    Returns
    -------
    matplotlib.figure.Figure
        One 3D panel per state, all with the same limits so the frames compare.

    See Also
    --------
    animlib.cloth.simulate : the states drawn.
    animate_cloth : the same states as an animation.
    course/10_cloth.ipynb : the chapter notebook.
    """
    frames = [s.positions if hasattr(s, "positions") else np.asarray(s) for s in states]
    ncols = ncols or len(frames)
    nrows = int(np.ceil(len(frames) / ncols))
    fig = new_figure(figsize=(3.0 * ncols, 3.0 * nrows))
    allpos = np.concatenate(frames)
    for k, x in enumerate(frames):
        ax = fig.add_subplot(nrows, ncols, k + 1, projection="3d")
        draw_cloth(ax, x, faces)
        _set_limits(ax, allpos)
        ax.view_init(elev=elev, azim=azim)
        ax.set_axis_off()
        if titles is not None:
            ax.set_title(titles[k], fontsize=9)
    return fig


def animate_cloth(states, faces, *, interval=80, elev=20, azim=-60, title=None, frame_time=None):
    """A :class:`matplotlib.animation.FuncAnimation` of cloth states (show with ``to_jshtml``).

    Parameters
    ----------
    states : sequence of State or (n, 3) arrays
    faces : (m, 3) array of int
    interval : int
        Milliseconds between frames of the animation.
    elev, azim : float
        Camera angles (degrees).
    title : str, optional
        Shown above the cloth, with the simulated time when ``frame_time`` is given.
    frame_time : float, optional
        Simulated seconds between two of ``states``.

    Returns
    -------
    matplotlib.animation.FuncAnimation

    See Also
    --------
    animlib.cloth.simulate : the states animated.
    plot_cloth : the same states as still frames.
    course/10_cloth.ipynb : the chapter notebook.
    """
    from matplotlib.animation import FuncAnimation

    frames = [s.positions if hasattr(s, "positions") else np.asarray(s) for s in states]
    fig = new_figure(figsize=(4.4, 4.4))
    ax = fig.add_subplot(projection="3d")
    allpos = np.concatenate(frames)

    def update(k):
        ax.clear()
        draw_cloth(ax, frames[k], faces)
        _set_limits(ax, allpos)
        ax.view_init(elev=elev, azim=azim)
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
        ax.set_zlabel("z (m)", fontsize=8)
        ax.tick_params(labelsize=6)
        label = title or ""
        if frame_time is not None:
            label = f"{label}  t = {k * frame_time:.2f} s".strip()
        if label:
            ax.set_title(label, fontsize=9)
        return ()

    return FuncAnimation(fig, update, frames=len(frames), interval=interval, blit=False)


def render_cloth(positions, faces, *, colliders=(), window_size=(640, 480), camera_position=None,
                 color="#6a9fd4", show_edges=False):
    """Render a cloth (and its sphere / plane obstacles) off screen with PyVista.

    Parameters
    ----------
    positions : array_like, shape (n, 3)
        Particle positions, in m.
    faces : array_like of int, shape (m, 3)
        Triangles indexing ``positions``.
    colliders : sequence of animlib.cloth.Sphere or animlib.cloth.Plane, optional
        Obstacles drawn with the cloth (spheres gold, planes grey).
    window_size : tuple of 2 int, optional
        Image width and height in pixels.
    camera_position : optional
        A PyVista camera position; an isometric view if None.
    color : str, optional
        Colour of the cloth.
    show_edges : bool, optional
        Draw the triangle edges.

    Returns
    -------
    ndarray of uint8, shape (height, width, 3)
        The screenshot.

    See Also
    --------
    animlib.cloth.resolve_collisions : the collisions with these obstacles.
    animlib.cloth.simulate : the states rendered.
    course/10_cloth.ipynb : the chapter notebook.
    """
    import pyvista as pv

    pv.OFF_SCREEN = True
    faces = np.asarray(faces)
    mesh = pv.PolyData(np.asarray(positions, float),
                       np.hstack([np.full((len(faces), 1), 3), faces]).ravel())
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.add_mesh(mesh, color=color, smooth_shading=True, show_edges=show_edges)
    extent = float(np.ptp(positions, axis=0).max())
    for collider in colliders:
        if isinstance(collider, cloth.Sphere):
            plotter.add_mesh(pv.Sphere(radius=collider.radius * 0.985, center=collider.center,
                                       theta_resolution=48, phi_resolution=48), color="#d9a441")
        elif isinstance(collider, cloth.Plane):
            plotter.add_mesh(pv.Plane(center=collider.point, direction=collider.normal,
                                      i_size=3 * extent, j_size=3 * extent), color="#bbbbbb")
    if camera_position is not None:
        plotter.camera_position = camera_position
    else:
        plotter.view_isometric()
    image = plotter.screenshot(return_img=True)
    plotter.close()
    return image


def plot_catenaries(span=1.0, ratios=(1.05, 1.2, 1.5, 2.0)):
    """Catenaries of several cloth lengths hung between two points, with their analytic sags.

    Parameters
    ----------
    span : float, optional
        Distance d between the two hanging points, in m.
    ratios : sequence of float, optional
        Cloth lengths as multiples L/d of the span (each > 1).

    Returns
    -------
    matplotlib.figure.Figure
        One x-z axes with a curve per ratio, its sag in the legend and a grey line at that
        depth.

    See Also
    --------
    animlib.cloth.catenary_points : the curves drawn.
    animlib.cloth.catenary_sag : the sags in the legend.
    course/10_cloth.ipynb : the chapter notebook.
    """
    fig = new_figure(figsize=(5.0, 3.2))
    ax = fig.add_subplot()
    fractions = np.linspace(0, 1, 201)
    for ratio in ratios:
        curve = cloth.catenary_points([0, 0, 0], [span, 0, 0], ratio * span, fractions)
        sag = cloth.catenary_sag(span, ratio * span)
        ax.plot(curve[:, 0], curve[:, 2], label=f"L/d = {ratio:g}, sag = {sag:.3f} m")
        ax.axhline(-sag, color="0.8", lw=0.6)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    return fig


def plot_weil_drape(hang_uv, hang_positions, triangles, levels=(0, 1, 2, 8)):
    """Weil's subdivision after several levels (wire frames) and the draped surface.

    Parameters
    ----------
    hang_uv : array_like, shape (k, 2)
        Cloth (u, v) coordinates of the hanging points.
    hang_positions : array_like, shape (k, 3)
        Positions of the hanging points in space, in m (drawn red).
    triangles : array_like of int, shape (t, 3)
        Triangles over the hanging points.
    levels : sequence of int, optional
        Subdivision levels to show; levels >= 6 are drawn as a shaded surface.

    Returns
    -------
    matplotlib.figure.Figure
        One 3D panel per level, titled with its number of triangles.

    See Also
    --------
    animlib.cloth.weil_drape : the subdivision drawn.
    course/10_cloth.ipynb : the chapter notebook.
    """
    fig = new_figure(figsize=(3.0 * len(levels), 3.0))
    for k, level in enumerate(levels):
        X, _, F = cloth.weil_drape(hang_uv, hang_positions, triangles, levels=level)
        ax = fig.add_subplot(1, len(levels), k + 1, projection="3d")
        if level >= 6:
            draw_cloth(ax, X, F)
        else:
            for tri in F:
                loop = X[np.append(tri, tri[0])]
                ax.plot(*loop.T, color="k", lw=0.7)
        ax.scatter(*np.asarray(hang_positions).T, color="r", s=20)
        _set_limits(ax, X)
        ax.view_init(elev=15, azim=-60)
        ax.set_axis_off()
        ax.set_title(f"level {level}: {len(F)} triangles", fontsize=9)
    return fig
