"""Pictures and widgets of the deformation chapter (Barr, FFD, EFFD, cages, Laplacian editing).

Matplotlib figures are plain :class:`matplotlib.figure.Figure` objects; the
3D render :func:`render_meshes` uses PyVista off screen and returns an RGB
image.  Widgets are functions of slider values meant for
``ipywidgets.interact``; the maths is in :mod:`animlib.deformation`.

See Also
--------
course/13_deformation.ipynb
"""

from __future__ import annotations

import functools
import warnings

import numpy as np

from animlib import deformation as dm
from animlib.viz._common import new_figure

__all__ = [
    "draw_mesh",
    "draw_lattice",
    "plot_barr",
    "plot_ffd",
    "plot_effd",
    "plot_cage_2d",
    "plot_laplacian_vs_arap",
    "plot_comparison",
    "render_meshes",
]


def _limits(ax, points, pad=0.1):
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2 + pad
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")


def draw_mesh(ax, vertices, faces, *, color="#6a9fd4", alpha=1.0, edges=False):
    """Draw a triangle mesh as a shaded surface on a Matplotlib 3D axes.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    vertices : ndarray, shape (n, 3)
        Vertex positions, in m.
    faces : array_like of int, shape (m, 3)
        Triangles indexing ``vertices``.
    color : str, optional
        Colour of the surface.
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
    render_meshes : the PyVista render of the same meshes.
    course/13_deformation.ipynb : the chapter notebook.
    """
    return ax.plot_trisurf(vertices[:, 0], vertices[:, 1], vertices[:, 2], triangles=faces,
                           color=color, alpha=alpha, linewidth=0.15 if edges else 0.0,
                           edgecolor="k" if edges else None, shade=True)


def draw_lattice(ax, control_points, *, color="#d62728", periodic=False, size=12):
    """Draw a lattice of control points ``(I, J, K, 3)`` with its lines along the three directions.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    control_points : array_like, shape (I, J, K, 3)
        Control points P_ijk, in m.
    color : str, optional
        Colour of the points and lines.
    periodic : bool, optional
        Close the lines of the first index (the angular direction of a cylindrical lattice).
    size : float, optional
        Marker area of a control point, in points².

    Returns
    -------
    None
        Draws on ``ax``.

    See Also
    --------
    animlib.deformation.lattice_control_points : an FFD lattice.
    animlib.deformation.cylindrical_lattice : an EFFD lattice.
    course/13_deformation.ipynb : the chapter notebook.
    """
    P = np.asarray(control_points)
    for axis in range(3):
        lines = np.moveaxis(P, axis, 0)
        if periodic and axis == 0:
            lines = np.concatenate([lines, lines[:1]])
        flat = lines.reshape(lines.shape[0], -1, 3)
        for k in range(flat.shape[1]):
            ax.plot(*flat[:, k].T, color=color, lw=0.7, alpha=0.7)
    ax.scatter(*P.reshape(-1, 3).T, color=color, s=size, depthshade=False)


def plot_barr(taper_slope=-0.3, twist_rate=1.2, bend_angle_deg=90.0):
    r"""Barr's three operators on a bar: original, tapered, twisted, bent (four panels).

    ``taper_slope`` is :math:`f'(z)` of :math:`r = 1 + f'(z)\,(z + 1)`;
    ``twist_rate`` (rad/m) is :math:`f'(z)` of :math:`\theta = f'(z)\, z`;
    the bend turns the whole bar (y from -1 to 1) by ``bend_angle_deg``.

    Parameters
    ----------
    taper_slope : float, optional
        Slope f'(z) of the taper, in 1/m.
    twist_rate : float, optional
        Twist rate f'(z), in rad/m.
    bend_angle_deg : float, optional
        Total bend angle of the bar, in degrees (converted to a curvature k = angle / 2 in 1/m
        for the 2 m bar).

    Returns
    -------
    matplotlib.figure.Figure
        Four 3D panels of a 0.4 x 0.4 x 2 m bar: original, tapered, twisted and bent, each
        titled with its formula.

    See Also
    --------
    animlib.deformation.taper : tapering.
    animlib.deformation.twist : twisting.
    animlib.deformation.bend : bending.
    course/13_deformation.ipynb : the chapter notebook.
    """
    V, F = dm.bar_mesh((0.4, 0.4, 2.0), (4, 4, 20))
    Vy, Fy = dm.bar_mesh((0.4, 2.0, 0.4), (4, 20, 4))
    k = np.deg2rad(bend_angle_deg) / 2.0
    panels = [
        ("original", V, F),
        (f"tapering, r = 1 {taper_slope:+.2f}(z+1)", dm.taper(V, lambda z: 1 + taper_slope * (z + 1)), F),
        (f"twisting, θ = {twist_rate:.2f} z rad", dm.twist(V, lambda z: twist_rate * z), F),
        (f"bending along y, k = {k:.2f} 1/m", dm.bend(Vy, k, -1.0, -1.0, 1.0), Fy),
    ]
    fig = new_figure(figsize=(12, 3.6))
    for n, (title, verts, faces) in enumerate(panels):
        ax = fig.add_subplot(1, 4, n + 1, projection="3d")
        draw_mesh(ax, verts, faces, edges=True)
        _limits(ax, np.vstack([V, Vy]), pad=0.2)
        ax.set_title(title, fontsize=9)
        ax.view_init(elev=18, azim=-60 if n < 3 else 0)
    fig.suptitle("Barr's global deformations (1984)")
    return fig


@functools.lru_cache(maxsize=1)
def _animal():
    V, F, _ = dm.animal_mesh()
    return V, F


def plot_ffd(lift=0.25, shear=0.2, bulge=0.0):
    """FFD of the animal with a 4x4x3 lattice: the front layer lifted, the top layer sheared.

    ``lift`` raises the front (head) layer of control points (m), ``shear``
    moves the top layer along x (m) and ``bulge`` pushes the middle control
    points outwards (m).

    Parameters
    ----------
    lift : float, optional
        Rise of the front layer of control points, in m.
    shear : float, optional
        Shift of the top layer along x, in m.
    bulge : float, optional
        Outward push of the middle control points along y, in m.

    Returns
    -------
    matplotlib.figure.Figure
        Two 3D panels: the animal in its rest lattice, and the deformed animal in the moved
        lattice.

    See Also
    --------
    animlib.deformation.ffd : the deformation drawn.
    animlib.deformation.lattice_control_points : the rest lattice.
    course/13_deformation.ipynb : the chapter notebook.
    """
    V, F = _animal()
    origin = V.min(axis=0) - 0.05
    axes = np.diag(V.max(axis=0) - V.min(axis=0) + 0.1)
    rest = dm.lattice_control_points(origin, axes, (4, 4, 3))
    P = rest.copy()
    P[-1, :, :, 2] += lift
    P[:, :, -1, 0] += shear
    P[1:3, 1:3, :, 1] += bulge * np.sign(P[1:3, 1:3, :, 1] - V[:, 1].mean())
    out = dm.ffd(V, origin, axes, P)
    fig = new_figure(figsize=(10, 4.2))
    for n, (title, verts, lattice) in enumerate([("embedded in the rest lattice", V, rest),
                                                 ("lattice moved: the animal follows", out, P)]):
        ax = fig.add_subplot(1, 2, n + 1, projection="3d")
        draw_mesh(ax, verts, F, color="#c49a6c")
        draw_lattice(ax, lattice)
        _limits(ax, np.vstack([rest.reshape(-1, 3), P.reshape(-1, 3)]))
        ax.set_title(title, fontsize=10)
        ax.view_init(elev=15, azim=-70)
    fig.suptitle("Free-form deformation (Sederberg & Parry 1986), trivariate Bernstein, degree (3, 3, 2)")
    return fig


@functools.lru_cache(maxsize=1)
def _effd_setup():
    V, F = dm.cylinder_mesh(0.8, 1.8, 32, 18)
    lattice = dm.cylindrical_lattice(1.0, 2.0, height_degree=3)
    return V, F, lattice, dm.effd_parameters(V, lattice)


def plot_effd(twist_deg=45.0, squeeze=0.4, enforce_c1=True):
    """EFFD of a cylinder with a cylindrical lattice: the top rings twisted, the middle squeezed.

    With ``enforce_c1=False`` the middle ring's seam points are left as moved,
    so the four blocks meet with a kink (the continuity the sheet warns about).

    Parameters
    ----------
    twist_deg : float, optional
        Twist of the top ring of control points, in degrees (the rings below turn in proportion
        to their height).
    squeeze : float, optional
        Fraction by which the inner control points of each block move towards the axis.
    enforce_c1 : bool, optional
        Restore C1 continuity across the block seams with
        :func:`animlib.deformation.enforce_continuity`.

    Returns
    -------
    matplotlib.figure.Figure
        Two 3D panels: the cylinder in its cylindrical lattice, and the deformed cylinder titled
        with the largest C1 defect (m); the figure title says how many vertices were inverted by
        Newton's method.

    See Also
    --------
    animlib.deformation.effd : the deformation drawn.
    animlib.deformation.continuity_error : the defect in the title.
    course/13_deformation.ipynb : the chapter notebook.
    """
    V, F, lattice, params = _effd_setup()
    P = lattice.control_points.copy()
    z_levels = np.linspace(0, 1, P.shape[2])
    for k, level in enumerate(z_levels):
        a = np.deg2rad(twist_deg) * level
        c, s = np.cos(a), np.sin(a)
        P[:, :, k, :2] = P[:, :, k, :2] @ np.array([[c, s], [-s, c]])
    middle = slice(1, P.shape[2] - 1)
    P[1::3, -1, middle, :2] *= 1.0 - squeeze           # squeeze inner control points of each block
    if enforce_c1:
        P = dm.enforce_continuity(lattice, P)
    out = dm.effd(V, lattice, P, params=params)
    fig = new_figure(figsize=(10, 4.2))
    for n, (title, verts, net) in enumerate([("cylindrical lattice (4 merged blocks)", V, lattice.control_points),
                                             (f"moved, C1 defect {dm.continuity_error(lattice, P).max():.2f} m", out, P)]):
        ax = fig.add_subplot(1, 2, n + 1, projection="3d")
        draw_mesh(ax, verts, F, color="#9ecae1")
        draw_lattice(ax, net, periodic=True)
        _limits(ax, lattice.control_points.reshape(-1, 3))
        ax.set_title(title, fontsize=10)
        ax.view_init(elev=25, azim=-60)
    summary = params.summary()
    fig.suptitle(f"EFFD (Coquillart 1990): {summary['inside']} of {summary['points']} vertices inverted "
                 f"by Newton, at most {summary['max_iterations']} iterations")
    return fig


_CAGE = np.array([[-1.0, -1.0], [0.0, -1.2], [1.0, -1.0], [1.2, 0.0], [1.0, 1.0], [0.0, 1.2],
                  [-1.0, 1.0], [-1.2, 0.0]])


@functools.lru_cache(maxsize=1)
def _cage_setup():
    t = np.linspace(0, 2 * np.pi, 200)
    shape = np.stack([0.55 * np.cos(t) * (1 + 0.25 * np.cos(5 * t)),
                      0.55 * np.sin(t) * (1 + 0.25 * np.cos(5 * t))], 1)
    g = np.linspace(-0.9, 0.9, 10)
    grid = [np.stack([np.full(50, x), np.linspace(-0.9, 0.9, 50)], 1) for x in g]
    grid += [np.stack([np.linspace(-0.9, 0.9, 50), np.full(50, y)], 1) for y in g]
    points = np.vstack([shape] + grid)
    coords = {"mean value": dm.mean_value_coordinates(points, _CAGE),
              "harmonic": dm.harmonic_coordinates(points, _CAGE, 96),
              "Green": dm.green_coordinates(points, _CAGE)}
    return shape, grid, points, coords


def plot_cage_2d(vertex=4, dx=0.6, dy=0.5):
    """A 2D cage edit with mean value, harmonic and Green coordinates side by side.

    Cage vertex ``vertex`` moves by (``dx``, ``dy``) m; the star-shaped figure
    and a grid of lines inside the cage follow.

    Parameters
    ----------
    vertex : int, optional
        Index of the moved vertex of the 8-vertex cage (taken modulo 8).
    dx, dy : float, optional
        Displacement of that vertex, in m.

    Returns
    -------
    matplotlib.figure.Figure
        Three panels (mean value, harmonic, Green coordinates), each with the rest cage in grey,
        the moved cage in red, the deformed shape and the grid inside.

    See Also
    --------
    animlib.deformation.mean_value_coordinates : the first panel.
    animlib.deformation.harmonic_coordinates : the second panel.
    animlib.deformation.green_coordinates : the third panel.
    course/13_deformation.ipynb : the chapter notebook.
    """
    shape, grid, points, coords = _cage_setup()
    new = _CAGE.copy()
    new[int(vertex) % len(new)] += [dx, dy]
    fig = new_figure(figsize=(12, 4.2))
    n_shape = len(shape)
    for n, (name, c) in enumerate(coords.items()):
        out = dm.green_deform(*c, _CAGE, new) if name == "Green" else dm.cage_deform(c, new)
        ax = fig.add_subplot(1, 3, n + 1)
        ax.fill(*np.vstack([_CAGE, _CAGE[:1]]).T, color="0.92", zorder=0)
        ax.plot(*np.vstack([new, new[:1]]).T, "o-", color="#d62728", lw=1.5, ms=4)
        start = n_shape
        for line in grid:
            ax.plot(*out[start:start + len(line)].T, color="0.6", lw=0.6)
            start += len(line)
        ax.fill(*out[:n_shape].T, color="#6a9fd4", alpha=0.8)
        ax.set_aspect("equal")
        ax.set_xlim(-1.6, 2.2)
        ax.set_ylim(-1.6, 2.2)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{name} coordinates", fontsize=10)
    fig.suptitle("Cage-based deformation in 2D: the same cage edit, three kinds of coordinates")
    return fig


@functools.lru_cache(maxsize=1)
def _bar_editors():
    V, F = dm.comparison_mesh(24, 24)
    top = np.flatnonzero(V[:, 2] > 1 - 1e-9)
    bottom = np.flatnonzero(V[:, 2] < -1 + 1e-9)
    return V, F, top, bottom, dm.LaplacianEditor(V, F, top, bottom), dm.ARAPEditor(V, F, top, bottom)


def _laplacian_and_arap(angle_deg, arap_iterations):
    V, F, top, bottom, lap, rigid = _bar_editors()
    target = dm.bend_bar(V, np.deg2rad(angle_deg) if angle_deg else 1e-9)[top]
    plain = lap.solve(target)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arap, _ = rigid.solve(target, initial=plain, iterations=arap_iterations, tol=1e-6)
    return V, F, plain, arap


def plot_laplacian_vs_arap(angle_deg=90.0, arap_iterations=15):
    """The bar's top ring dragged along Barr's bend: Laplacian editing vs ARAP (matplotlib 3D).

    Parameters
    ----------
    angle_deg : float, optional
        Angle the top ring is turned by along Barr's bend, in degrees.
    arap_iterations : int, optional
        Local-global iterations of ARAP (started from the Laplacian solution).

    Returns
    -------
    matplotlib.figure.Figure
        Two 3D panels: the Laplacian-edited bar (sheared and thinned) and the ARAP bar.

    See Also
    --------
    animlib.deformation.LaplacianEditor : the left panel.
    animlib.deformation.ARAPEditor : the right panel.
    animlib.deformation.bend_bar : the handle's target.
    course/13_deformation.ipynb : the chapter notebook.
    """
    V, F, plain, arap = _laplacian_and_arap(angle_deg, arap_iterations)
    fig = new_figure(figsize=(10, 4.4))
    for n, (title, verts) in enumerate([("Laplacian editing: details keep their orientation "
                                         "(sheared, thinned)", plain),
                                        (f"ARAP ({arap_iterations} local-global iterations)", arap)]):
        ax = fig.add_subplot(1, 2, n + 1, projection="3d")
        draw_mesh(ax, verts, F, color="#c49a6c", edges=True)
        _limits(ax, np.vstack([V, plain, arap]))
        ax.set_title(title, fontsize=9)
        ax.view_init(elev=5, azim=-90)
    fig.suptitle(f"Handle (top ring) turned by {angle_deg:.0f}°, bottom ring fixed")
    return fig


def plot_comparison(rows):
    """The bent bar of every method of :func:`animlib.deformation.compare_methods`, one panel each.

    Parameters
    ----------
    rows : sequence of dict
        Rows of :func:`animlib.deformation.compare_methods`, each with ``"method"``,
        ``"vertices"`` (n, 3) in m and ``"faces"`` (m, 3).

    Returns
    -------
    matplotlib.figure.Figure
        One 3D panel per method, titled with its name, on the first row's limits.

    See Also
    --------
    animlib.deformation.compare_methods : the rows drawn.
    course/13_deformation.ipynb : the chapter notebook.
    """
    fig = new_figure(figsize=(3.0 * len(rows), 3.4))
    for n, row in enumerate(rows):
        ax = fig.add_subplot(1, len(rows), n + 1, projection="3d")
        draw_mesh(ax, row["vertices"], row["faces"], color="#9ecae1")
        _limits(ax, rows[0]["vertices"], pad=0.3)
        ax.view_init(elev=5, azim=-90)
        ax.set_title(row["method"], fontsize=8)
    fig.suptitle("The same 90° bend of the ridged bar, every method")
    return fig


def render_meshes(meshes, *, window_size=(900, 420), colors=None, titles=None):
    """Render meshes side by side with PyVista off screen; returns an RGB image (H, W, 3).

    ``meshes`` is a list of ``(vertices, faces)``.

    Parameters
    ----------
    meshes : sequence of (vertices, faces)
        Meshes to render, vertices of shape (n, 3) in m and faces of shape (m, 3).
    window_size : tuple of 2 int, optional
        Image width and height in pixels.
    colors : sequence of str, optional
        One colour per mesh.
    titles : sequence of str, optional
        One caption per mesh.

    Returns
    -------
    ndarray of uint8, shape (H, W, 3)
        The screenshot, one viewport per mesh, seen along y (camera ``"xz"``).

    See Also
    --------
    plot_comparison : the same meshes with Matplotlib.
    course/13_deformation.ipynb : the chapter notebook.
    """
    import pyvista as pv

    pv.OFF_SCREEN = True
    colors = colors or ["#c49a6c"] * len(meshes)
    plotter = pv.Plotter(off_screen=True, shape=(1, len(meshes)), window_size=window_size)
    for n, (V, F) in enumerate(meshes):
        plotter.subplot(0, n)
        faces = np.hstack([np.full((len(F), 1), 3), F]).ravel()
        plotter.add_mesh(pv.PolyData(np.asarray(V), faces), color=colors[n], smooth_shading=True,
                         show_edges=True, edge_color="#555555", line_width=0.3)
        if titles:
            plotter.add_text(titles[n], font_size=9)
        plotter.camera_position = "xz"
    image = plotter.screenshot(return_img=True)
    plotter.close()
    return image
