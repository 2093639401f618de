"""Pictures, animations and widgets of the particles-and-metaballs chapter.

Plain :class:`matplotlib.figure.Figure` objects (not pyplot figures), animations
as :class:`matplotlib.animation.FuncAnimation` (show them with
``HTML(anim.to_jshtml())``) and an ``ipywidgets`` emitter widget. The maths is
in :mod:`animlib.particles` and :mod:`animlib.metaballs`.

See Also
--------
course/05_particles.ipynb
"""

from __future__ import annotations

import numpy as np

from animlib import metaballs as mb
from animlib import particles as pt
from animlib._validation import check_array, check_direction, check_indices
from animlib.viz._common import figure_to_png, new_figure

__all__ = [
    "particle_rgba",
    "draw_particles",
    "plot_particles",
    "animate_particles",
    "plot_count_histogram",
    "plot_emitter_samples",
    "plot_field_functions",
    "plot_fusion_2d",
    "plot_fusion_3d",
    "draw_mesh",
    "EmitterWidget",
    "emitter_widget",
]

_VIEWS = {"xz": (0, 2), "xy": (0, 1), "yz": (1, 2)}


def particle_rgba(state):
    """RGBA colours of the particles: their colour with alpha ``1 - transparency``.

    Parameters
    ----------
    state : animlib.particles.ParticleState
        The particles: ``position`` (n, 3) in m, ``size`` (n,) radii in m, ``colour`` (n, 3) RGB
        in [0, 1] and ``transparency`` (n,) in [0, 1].

    Returns
    -------
    ndarray, shape (n, 4)
        RGBA per particle, alpha ``1 - transparency``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    draw_particles : uses these colours.

    Examples
    --------
    >>> s = pt.emit(pt.Emitter(transparency_mean=0.25), 2, rng=0)
    >>> particle_rgba(s)[:, 3].tolist()
    [0.75, 0.75]
    """
    return np.column_stack([state.colour, 1.0 - state.transparency])


def draw_particles(ax, state, view="xz", points_per_metre=150.0, background=None):
    """Scatter the particles of ``state`` on ``ax`` (2D projection ``view`` or a 3D axes).

    Parameters
    ----------
    ax : matplotlib.axes.Axes or mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on; a 3D axes gets the 3D positions.
    state : animlib.particles.ParticleState
        The particles: ``position`` (n, 3) in m, ``size`` (n,) radii in m, ``colour`` (n, 3) RGB
        in [0, 1] and ``transparency`` (n,) in [0, 1].
    view : {"xz", "xy", "yz"}, optional
        Projection plane of a 2D axes.
    points_per_metre : float, optional
        Scale of the discs: a particle of radius r is drawn with a diameter of
        ``2 r points_per_metre`` points (at least 1 pt).
    background : colour, optional
        Face colour of the axes (unchanged if None).

    Returns
    -------
    matplotlib.collections.PathCollection
        The scatter artist.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    particle_rgba : the colours.
    plot_particles : a still frame.
    """
    rgba = particle_rgba(state)
    sizes = np.maximum(2.0 * state.size * points_per_metre, 1.0) ** 2
    if background is not None:
        ax.set_facecolor(background)
    if getattr(ax, "name", "") == "3d":
        return ax.scatter(*state.position.T, c=rgba, s=sizes, linewidths=0, depthshade=False)
    i, j = _VIEWS[view]
    return ax.scatter(state.position[:, i], state.position[:, j], c=rgba, s=sizes, linewidths=0)


def _style_2d(ax, view, limits, title):
    i, j = _VIEWS[view]
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_aspect("equal")
    ax.set_xlabel("xyz"[i] + " (m)")
    ax.set_ylabel("xyz"[j] + " (m)")
    if title:
        ax.set_title(title, fontsize=10)


def plot_particles(state, view="xz", limits=((-2, 2), (0, 4)), title=None, background="black",
                   planes=(), figsize=(4.5, 4.5)):
    """A still frame of a particle system in a 2D projection.

    Parameters
    ----------
    state : animlib.particles.ParticleState
        The particles: ``position`` (n, 3) in m, ``size`` (n,) radii in m, ``colour`` (n, 3) RGB
        in [0, 1] and ``transparency`` (n,) in [0, 1].
    view : {"xz", "xy", "yz"}, optional
        Projection plane.
    limits : ((lo, hi), (lo, hi)), optional
        Limits of the two drawn axes, in m.
    title : str, optional
        Axes title.
    background : colour, optional
        Face colour of the axes.
    planes : tuple of animlib.particles.Plane, optional
        Collision planes, drawn as grey lines (their trace in the view plane).
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        One axes with the particles, m on both axes.

    See Also
    --------
    animlib.particles.simulate : states to draw.
    animate_particles : a sequence of states.
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> fig = plot_particles(pt.emit(pt.Emitter(), 10, rng=0))
    >>> len(fig.axes)
    1
    """
    fig = new_figure(figsize, 100)
    ax = fig.add_subplot(1, 1, 1)
    draw_particles(ax, state, view, background=background)
    _draw_planes(ax, planes, view, limits)
    _style_2d(ax, view, limits, title)
    return fig


def _draw_planes(ax, planes, view, limits):
    i, j = _VIEWS[view]
    for plane in planes:
        n2 = np.array([plane.normal[i], plane.normal[j]])
        if np.linalg.norm(n2) < 1e-9:
            continue
        tangent = np.array([-n2[1], n2[0]]) / np.linalg.norm(n2)
        p0 = np.array([plane.point[i], plane.point[j]])
        span = 10 * max(abs(np.asarray(limits)).max(), 1.0)
        line = np.stack([p0 - span * tangent, p0 + span * tangent])
        ax.plot(line[:, 0], line[:, 1], color="0.6", linewidth=2)


def animate_particles(frames, view="xz", limits=((-2, 2), (0, 4)), title=None,
                      background="black", planes=(), interval=80, figsize=(4.5, 4.5)):
    """Animate particle states: a :class:`~animlib.simulation.Trajectory` or a list of states.

    Parameters
    ----------
    frames : animlib.simulation.Trajectory or sequence of animlib.particles.ParticleState
        E.g. what :func:`animlib.particles.simulate` returns.
    view : {"xz", "xy", "yz"}, optional
        Projection plane.
    limits : ((lo, hi), (lo, hi)), optional
        Limits of the two drawn axes, in m.
    title : str, optional
        Prefix of each frame's title (which gives the time in s and the particle count).
    background : colour, optional
        Face colour of the axes.
    planes : tuple of animlib.particles.Plane, optional
        Collision planes, drawn as grey lines.
    interval : int, optional
        Milliseconds between frames.
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Show with ``HTML(anim.to_jshtml())``; keep the frame count small.

    See Also
    --------
    animlib.particles.simulate : the frames.
    plot_particles : one frame.
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> frames = pt.simulate(pt.step, pt.ParticleState.empty(), pt.ParticleParams(
    ...     emitters=(pt.Emitter(mean_count=5),)), 0.1, 3, rng=0)
    >>> anim = animate_particles(frames)
    >>> "<script" in anim.to_jshtml()
    True
    """
    from matplotlib import animation

    frames = list(getattr(frames, "states", frames))
    fig = new_figure(figsize, 64)
    ax = fig.add_subplot(1, 1, 1)

    def draw(k):
        ax.clear()
        draw_particles(ax, frames[k], view, background=background)
        _draw_planes(ax, planes, view, limits)
        label = f"{title}  " if title else ""
        _style_2d(ax, view, limits, f"{label}t = {frames[k].time:.2f} s, {frames[k].n} particles")
        return []

    draw(0)
    return animation.FuncAnimation(fig, draw, frames=len(frames), interval=interval, blit=False)


def plot_count_histogram(counts, mean, variance, screen_area=None):
    """Histogram of per-frame counts against Reeves's ``mean ± variance`` range.

    Parameters
    ----------
    counts : array_like of int, shape (f,)
        Particles generated in each frame.
    mean, variance : float
        Reeves's mean and variance (the half-width of the uniform range) of the count, per unit
        screen area if ``screen_area`` is given.
    screen_area : float, optional
        Screen area the count scales with (1 if None).

    Returns
    -------
    matplotlib.figure.Figure
        The normalised histogram of ``counts``, the range mean ± variance shaded, the expected
        and the sample mean as vertical lines.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    animlib.particles.particle_count : the counts.
    animlib.particles.reeves_random : the uniform law.

    Examples
    --------
    >>> fig = plot_count_histogram([3, 4, 5, 4], 4.0, 1.0)
    >>> len(fig.axes)
    1
    """
    counts = np.asarray(counts)
    scale = 1.0 if screen_area is None else screen_area
    fig = new_figure((5.5, 3.2), 100)
    ax = fig.add_subplot(1, 1, 1)
    bins = np.arange(counts.min(), counts.max() + 2) - 0.5
    ax.hist(counts, bins=bins, density=True, color="#1f77b4", alpha=0.7, label="generated")
    lo, hi = (mean - variance) * scale, (mean + variance) * scale
    ax.axvspan(lo, hi, color="orange", alpha=0.15, label="mean ± variance")
    ax.axvline(mean * scale, color="k", linestyle="--", label=f"mean {mean * scale:g}")
    ax.axvline(counts.mean(), color="r", label=f"sample mean {counts.mean():.2f}")
    ax.set_xlabel("particles generated in a frame")
    ax.set_ylabel("probability")
    ax.legend(fontsize=8)
    return fig


def plot_emitter_samples(samples, figsize=(11, 3.2)):
    """3D scatter of emitter samples, one panel per shape.

    Parameters
    ----------
    samples : dict of str to (ndarray, ndarray or None)
        ``title -> (points, directions)``: points (n, 3) in m and unit directions (n, 3), or
        None for none.
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        One 3D panel per shape: points coloured by height, the first 60 directions as red
        arrows.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    animlib.particles.sample_disc : a disc emitter.
    animlib.particles.sample_cone : directions in a cone.

    Examples
    --------
    >>> p = pt.sample_disc(20, [0, 0, 0], [0, 0, 1], 1.0, rng=0)
    >>> len(plot_emitter_samples({"disc": (p, None)}).axes)
    1
    """
    fig = new_figure(figsize, 100)
    for k, (title, (points, directions)) in enumerate(samples.items()):
        ax = fig.add_subplot(1, len(samples), k + 1, projection="3d")
        ax.scatter(*points.T, s=3, c=points[:, 2], cmap="viridis", depthshade=False)
        if directions is not None:
            m = min(60, len(points))
            ax.quiver(*points[:m].T, *(0.3 * directions[:m]).T, color="r", linewidth=0.6)
        lo, hi = points.min(axis=0), points.max(axis=0)
        center, half = 0.5 * (lo + hi), 0.5 * np.max(hi - lo) + 0.3
        ax.set_xlim(center[0] - half, center[0] + half)
        ax.set_ylim(center[1] - half, center[1] + half)
        ax.set_zlim(center[2] - half, center[2] + half)
        ax.set_box_aspect((1, 1, 1), zoom=0.85)  # room for the z label
        ax.set_title(title, fontsize=10)
        ax.tick_params(labelsize=6)
        for axis in "xyz":
            getattr(ax, f"set_{axis}label")(f"{axis} (m)", fontsize=7)
    return fig


def plot_field_functions(threshold=0.5, blobbiness=2.0):
    """The four field functions f(s) with the threshold line.

    Parameters
    ----------
    threshold : float, optional
        Iso-value T drawn as a dotted line.
    blobbiness : float, optional
        Blobbiness B of Blinn's field (its curve is divided by e^B for the same peak).

    Returns
    -------
    matplotlib.figure.Figure
        f(s) against s = r / R for every kind of :data:`animlib.metaballs.FIELD_KINDS`.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    animlib.metaballs.field_function : the curves.

    Examples
    --------
    >>> len(plot_field_functions().axes[0].lines)
    5
    """
    fig = new_figure((5.5, 3.4), 100)
    ax = fig.add_subplot(1, 1, 1)
    s = np.linspace(0, 1.6, 400)
    for kind in mb.FIELD_KINDS:
        values = mb.field_function(s, kind, blobbiness)
        if kind == "blinn":
            values = values / np.exp(blobbiness)  # same peak as the others
        ax.plot(s, values, label=kind if kind != "blinn" else f"blinn / e^B (B = {blobbiness:g})")
    ax.axhline(threshold, color="k", linestyle=":", label=f"threshold T = {threshold:g}")
    ax.set_xlabel("s = r / R")
    ax.set_ylabel("f(s)")
    ax.legend(fontsize=8)
    return fig


def plot_fusion_2d(distances, radius=1.0, threshold=0.5, kind="wyvill", resolution=160):
    """Marching-squares contours of two balls at each distance, titled with their stage.

    Parameters
    ----------
    distances : sequence of float
        Distances d between the two centres, in m, one panel each.
    radius : float, optional
        Radius of influence R of each ball, in m.
    threshold : float, optional
        Iso-value T of the surface.
    kind : str, optional
        Field function, one of :data:`animlib.metaballs.FIELD_KINDS`.
    resolution : int, optional
        Grid samples along each axis of marching squares.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per distance: the field as an image, the iso-contours in red, titled with the
        fusion stage.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    animlib.metaballs.isocontours : the contours.
    animlib.metaballs.fusion_shape : the stage.

    Examples
    --------
    >>> len(plot_fusion_2d([2.0, 0.5], resolution=40).axes)
    2
    """
    fig = new_figure((2.2 * len(distances), 2.6), 100)
    for k, d in enumerate(distances):
        ax = fig.add_subplot(1, len(distances), k + 1)
        centers = np.array([[-d / 2, 0.0], [d / 2, 0.0]])
        half_width = max(d / 2 + 1.3 * radius, 1.6 * radius + 0.6)  # fill the whole panel
        bounds = np.array([[-half_width, -1.3 * radius], [half_width, 1.3 * radius]])
        values, origin, spacing = mb.sample_grid(centers, radius, threshold, kind, resolution,
                                                 bounds)
        extent = [origin[0], origin[0] + spacing[0] * (values.shape[0] - 1),
                  origin[1], origin[1] + spacing[1] * (values.shape[1] - 1)]
        ax.imshow(values.T, origin="lower", extent=extent, cmap="Blues", vmin=0,
                  vmax=max(2 * threshold, values.max()))
        for curve in mb.isocontours(centers, radius, threshold, kind, resolution, bounds):
            ax.plot(curve[:, 0], curve[:, 1], color="crimson", linewidth=1.5)
        ax.plot(centers[:, 0], centers[:, 1], "k+", markersize=6)
        shape = mb.fusion_shape(d, radius, threshold, kind)
        ax.set_title(f"d = {d:.2f}\n{shape.stage}", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(-1.6 * radius - 0.6, 1.6 * radius + 0.6)
        ax.set_ylim(-1.1 * radius, 1.1 * radius)
        ax.set_xticks([])
        ax.set_yticks([])
    return fig


def draw_mesh(ax, vertices, faces, colour="#8fb3d9", light=(0.3, -0.5, 0.8)):
    """Draw a triangle mesh on a 3D axes with simple Lambert shading.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The axes to draw on.
    vertices : ndarray, shape (n, 3)
        Vertex positions, in m.
    faces : ndarray of int, shape (m, 3)
        Triangles indexing ``vertices``.
    colour : colour, optional
        Base colour.
    light : sequence of 3 float, optional
        Direction towards the light (normalised here).

    Returns
    -------
    mpl_toolkits.mplot3d.art3d.Poly3DCollection
        The faces added to ``ax``, brightness ``0.35 + 0.65 max(0, n . l)``.

    Raises
    ------
    ValueError
        If ``vertices`` does not have shape (n, 3) or is not finite, ``faces`` does not have
        shape (m, 3) or indexes outside ``vertices``, or ``light`` is zero or not of shape (3,).

    See Also
    --------
    animlib.metaballs.isosurface : a mesh to draw.
    course/05_particles.ipynb : the chapter notebook.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    vertices = check_array(vertices, "vertices", (None, 3))
    faces = check_indices(faces, "faces", len(vertices), (None, 3))
    light = check_direction(light, "light")
    triangles = vertices[faces]
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    shade = 0.35 + 0.65 * np.clip(normals @ light, 0, 1)
    from matplotlib.colors import to_rgb

    base = np.array(to_rgb(colour))
    collection = Poly3DCollection(triangles, facecolors=shade[:, None] * base, linewidths=0)
    ax.add_collection3d(collection)
    return collection


def plot_fusion_3d(distances, radius=1.0, threshold=0.5, kind="wyvill", resolution=36):
    """Marching-cubes surfaces of two balls at each distance (matplotlib 3D).

    Parameters
    ----------
    distances : sequence of float
        Distances d between the two centres, in m, one panel each.
    radius : float, optional
        Radius of influence R of each ball, in m.
    threshold : float, optional
        Iso-value T of the surface.
    kind : str, optional
        Field function, one of :data:`animlib.metaballs.FIELD_KINDS`.
    resolution : int, optional
        Grid samples along each axis of marching cubes.

    Returns
    -------
    matplotlib.figure.Figure
        One 3D panel per distance with the shaded iso-surface, all on the same scale, titled
        with the fusion stage.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    animlib.metaballs.isosurface : the surfaces.
    animlib.metaballs.fusion_shape : the stage.

    Examples
    --------
    >>> len(plot_fusion_3d([0.5], resolution=16).axes)
    1
    """
    fig = new_figure((2.4 * len(distances), 2.8), 90)
    half = 0.5 * max(distances) + radius  # the same scale in every panel
    for k, d in enumerate(distances):
        ax = fig.add_subplot(1, len(distances), k + 1, projection="3d")
        centers = np.array([[-d / 2, 0.0, 0.0], [d / 2, 0.0, 0.0]])
        vertices, faces = mb.isosurface(centers, radius, threshold, kind, resolution)
        draw_mesh(ax, vertices, faces)
        for set_limits in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
            set_limits(-half, half)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=20, azim=-70)
        ax.set_axis_off()
        ax.set_title(f"d = {d:.2f}: {mb.fusion_shape(d, radius, threshold, kind).stage}",
                     fontsize=9)
    return fig


class EmitterWidget:
    """Sliders for a fountain's emitter and collision parameters, and its picture.

    Every change re-runs a short simulation (``n_frames`` frames, seeded) and
    redraws the last frame into an ``ipywidgets.Image``.

    Parameters
    ----------
    n_frames : int, optional
        Frames simulated on every change.
    dt : float, optional
        Time step, in s.
    seed : int, optional
        Seed of every run (the same particles for the same sliders).

    Attributes
    ----------
    sliders : dict of ipywidgets sliders
    image : ipywidgets.Image
    readout : ipywidgets.HTML
    widget : ipywidgets.VBox
        Display this.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    animlib.particles.step : the simulation.
    """

    def __init__(self, n_frames=45, dt=1 / 30, seed=0):
        import ipywidgets as widgets

        self.n_frames, self.dt, self.seed = n_frames, dt, seed
        spec = {
            "mean_count": (60.0, 0.0, 300.0, 10.0, "mean / frame"),
            "count_variance": (20.0, 0.0, 100.0, 5.0, "variance"),
            "speed_mean": (5.0, 0.5, 10.0, 0.5, "speed (m/s)"),
            "spread_deg": (15.0, 0.0, 90.0, 5.0, "spread (°)"),
            "lifetime_mean": (1.5, 0.2, 4.0, 0.1, "lifetime (s)"),
            "restitution": (0.5, 0.0, 1.0, 0.05, "restitution e"),
            "friction": (0.2, 0.0, 1.0, 0.05, "friction μ"),
            "wind": (0.0, -5.0, 5.0, 0.5, "wind x (m/s)"),
            "drag": (0.5, 0.0, 2.0, 0.1, "drag k (1/s)"),
        }
        self.sliders = {
            name: widgets.FloatSlider(value=v, min=lo, max=hi, step=st, description=label,
                                      continuous_update=False,
                                      style={"description_width": "initial"})
            for name, (v, lo, hi, st, label) in spec.items()
        }
        self.image = widgets.Image(format="png", width=420)
        self.readout = widgets.HTML()
        for slider in self.sliders.values():
            slider.observe(self._on_change, names="value")
        controls = widgets.VBox(list(self.sliders.values()))
        self.widget = widgets.VBox([widgets.HBox([controls, self.image]), self.readout])
        self.update()

    def params(self):
        """The ParticleParams the sliders describe."""
        v = {name: slider.value for name, slider in self.sliders.items()}
        emitter = pt.Emitter(shape="disc", radius=0.05, mean_count=v["mean_count"],
                             count_variance=v["count_variance"], speed_mean=v["speed_mean"],
                             speed_variance=0.1 * v["speed_mean"],
                             spread=np.radians(v["spread_deg"]),
                             lifetime_mean=v["lifetime_mean"],
                             lifetime_variance=0.2 * v["lifetime_mean"],
                             colour_mean=[0.5, 0.75, 1.0], colour_variance=0.1, size_mean=0.02)
        # the wind acts through the drag, a = k (w - v): with k = 0 it does nothing
        return pt.ParticleParams(emitters=(emitter,), drag=v["drag"], wind=[v["wind"], 0, 0],
                                 planes=(pt.Plane(),), restitution=v["restitution"],
                                 friction=v["friction"])

    def update(self):
        """Re-simulate and redraw."""
        params = self.params()
        rng = np.random.default_rng(self.seed)
        state = pt.ParticleState.empty()
        for _ in range(self.n_frames):  # time stepping is sequential
            state = pt.step(state, params, self.dt, rng)
        fig = plot_particles(state, limits=((-3, 3), (-0.2, 5)), planes=params.planes,
                             title="fountain after %.1f s" % (self.n_frames * self.dt))
        self.image.value = figure_to_png(fig)
        self.readout.value = (f"{state.n} living particles; "
                              f"highest {state.position[:, 2].max() if state.n else 0:.2f} m")

    def _on_change(self, change):
        self.update()


def emitter_widget(**kwargs):
    """An :class:`EmitterWidget`'s box, ready to display (see the class for arguments).

    Parameters
    ----------
    **kwargs
        ``n_frames``, ``dt`` and ``seed``, passed to :class:`EmitterWidget`.

    Returns
    -------
    ipywidgets.VBox
        The sliders beside the fountain's picture, above the readout.

    See Also
    --------
    EmitterWidget : the widget and its attributes.
    course/05_particles.ipynb : the chapter notebook.
    """
    return EmitterWidget(**kwargs).widget
