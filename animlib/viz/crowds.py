"""Pictures, animations and widgets for the crowd chapters (boids, steering, social force).

Shared drawing of agents as discs with headings, walls as segments, trails and
animations. Figures are plain :class:`matplotlib.figure.Figure` objects (see
:mod:`animlib.viz._common`); animations are
:class:`matplotlib.animation.FuncAnimation` (show them with
``IPython.display.HTML(anim.to_jshtml())``, keep the frame count small).
"""

from __future__ import annotations

import numpy as np

from animlib.viz._common import new_figure

__all__ = [
    "draw_agents",
    "draw_walls",
    "plot_agents",
    "animate_agents",
    "plot_trails",
    "plot_evacuation_sweep",
    "plot_escape_curves",
    "plot_flock_run",
    "flocking_widget",
    "BEHAVIOURS",
    "plot_behaviour",
    "steering_widget",
]


def draw_agents(ax, positions, radii=None, velocities=None, *, colors=None, arrow_scale=0.4,
                default_radius=0.15):
    """Draw 2D agents as discs (true radii in data units) with heading arrows.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    positions : array_like, shape (n, 2) or (n, 3)
        Agent positions in m (only x and y are drawn).
    radii : array_like, shape (n,), optional
        Disc radii in m (``default_radius`` for all if None).
    velocities : array_like, shape (n, 2) or (n, 3), optional
        Drawn as black arrows ``arrow_scale`` × velocity long (m/s × s).
    colors : colour or sequence of colours, optional
        Face colour(s) of the discs.
    arrow_scale : float, optional
        Seconds of motion an arrow shows.
    default_radius : float, optional
        Radius used when ``radii`` is None, in m.

    Returns
    -------
    matplotlib.collections.EllipseCollection
        The discs (move them with ``set_offsets``).

    See Also
    --------
    plot_agents : a whole picture of agents.
    course/06_flocking.ipynb : the flocking and steering notebook.
    """
    from matplotlib.collections import EllipseCollection

    positions = np.asarray(positions, dtype=float)[:, :2]
    n = len(positions)
    radii = np.full(n, default_radius) if radii is None else np.asarray(radii, dtype=float)
    colors = "#4c72b0" if colors is None else colors
    discs = EllipseCollection(2 * radii, 2 * radii, np.zeros(n), units="xy", offsets=positions,
                              offset_transform=ax.transData, facecolors=colors,
                              edgecolors="k", linewidths=0.3, alpha=0.85)
    ax.add_collection(discs)
    if velocities is not None and n:
        velocities = np.asarray(velocities, dtype=float)[:, :2]
        ax.quiver(positions[:, 0], positions[:, 1], velocities[:, 0], velocities[:, 1],
                  angles="xy", scale_units="xy", scale=1.0 / arrow_scale, width=0.004, color="k")
    return discs


def draw_walls(ax, walls, thickness=None, color="0.25"):
    """Draw wall segments ``(w, 2, 2)``; zero-length segments with a thickness as columns.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    walls : array_like, shape (w, 2, 2)
        Wall segments (start, end) in m.
    thickness : array_like, shape (w,), optional
        Radius of each zero-length wall, drawn as a disc (at least 0.05 m), in m.
    color : str, optional
        Colour of the walls.

    Returns
    -------
    None
        Draws on ``ax``.

    See Also
    --------
    animlib.social_force.room_with_door : walls of a room with an exit.
    course/07_social_force.ipynb : the social-force notebook (evacuations).
    """
    from matplotlib.patches import Circle

    walls = np.asarray(walls, dtype=float)
    thickness = np.zeros(len(walls)) if thickness is None else np.asarray(thickness)
    for (start, end), radius in zip(walls, thickness):
        if np.allclose(start, end):
            ax.add_patch(Circle(start, max(radius, 0.05), color=color))
        else:
            ax.plot([start[0], end[0]], [start[1], end[1]], color=color, linewidth=3,
                    solid_capstyle="round")


def _style(ax, limits, title):
    if limits is not None:
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title, fontsize=10)


def plot_agents(positions, radii=None, velocities=None, *, walls=None, wall_thickness=None,
                limits=None, title=None, colors=None, figsize=(5.0, 5.0), ax=None):
    """A picture of 2D agents (and walls).

    Parameters
    ----------
    positions : array_like, shape (n, 2)
        Agent positions in m.
    radii : array_like, shape (n,), optional
        Disc radii in m (0.15 m if None).
    velocities : array_like, shape (n, 2), optional
        Drawn as heading arrows, in m/s.
    walls : array_like, shape (w, 2, 2), optional
        Wall segments (start, end) in m, as for :func:`draw_walls`.
    wall_thickness : array_like, shape (w,), optional
        Radius of each zero-length wall (a column), in m.
    limits : ((xmin, xmax), (ymin, ymax)), optional
        Axis limits in m (the data's bounding box plus 1 m if None).
    title : str, optional
        Axes title.
    colors : colour or sequence of colours, optional
        Face colour(s) of the discs.
    figsize : tuple of float, optional
        Figure size in inches (unused with ``ax``).
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or the figure of ``ax``.

    See Also
    --------
    draw_agents : the discs.
    animlib.boids.random_flock : agents to draw.
    course/06_flocking.ipynb : the flocking and steering notebook.

    Examples
    --------
    >>> fig = plot_agents(np.zeros((3, 2)) + [[0, 0], [1, 0], [0, 1]], limits=((-1, 2), (-1, 2)))
    >>> len(fig.axes)
    1
    """
    if ax is None:
        fig = new_figure(figsize)
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    if walls is not None:
        draw_walls(ax, walls, wall_thickness)
    draw_agents(ax, positions, radii, velocities, colors=colors)
    if limits is None:
        points = np.asarray(positions, dtype=float)[:, :2]
        if walls is not None and len(walls):
            points = np.concatenate([points, np.asarray(walls, dtype=float).reshape(-1, 2)])
        low, high = points.min(axis=0) - 1.0, points.max(axis=0) + 1.0
        limits = ((low[0], high[0]), (low[1], high[1]))
    _style(ax, limits, title)
    return fig


def animate_agents(frames, radii=None, *, velocities=None, actives=None, walls=None,
                   wall_thickness=None, limits=None, title=None, interval=80, figsize=(4.5, 4.5),
                   colors=None, extra=None):
    """Animate 2D agents from a list of position arrays.

    Parameters
    ----------
    frames : list of array_like, shape (n, 2)
        Agent positions in m, one array per frame.
    radii : array_like, shape (n,), optional
        Disc radii in m (0.15 m if None).
    velocities : list of array_like, shape (n, 2), optional
        One per frame, drawn as arrows (m/s).
    actives : list of array_like of bool, shape (n,), optional
        Only the active agents of a frame are drawn (the others have left).
    walls : array_like, shape (w, 2, 2), optional
        Wall segments (start, end) in m, as for :func:`draw_walls`.
    wall_thickness : array_like, shape (w,), optional
        Radius of each zero-length wall (a column), in m.
    limits : ((xmin, xmax), (ymin, ymax)), optional
        Axis limits in m (the data's bounding box plus 1 m if None).
    title : str, optional
        Axes title.
    interval : int, optional
        Milliseconds between frames.
    figsize : tuple of float, optional
        Figure size in inches.
    colors : colour or sequence of colours, optional
        Face colour(s) of the discs.
    extra : callable, optional
        ``extra(ax, k)`` draws more on frame ``k`` (targets, a leader, a path).

    Returns
    -------
    matplotlib.animation.FuncAnimation
        One frame per entry of ``frames``, titled with the frame number. Show it with
        ``to_jshtml()``.

    See Also
    --------
    animlib.boids.step : steps that make the frames.
    animlib.social_force.evacuate : an evacuation's frames.
    course/06_flocking.ipynb : the flocking and steering notebook.
    course/07_social_force.ipynb : the social-force notebook (evacuations).

    Examples
    --------
    >>> anim = animate_agents([np.zeros((2, 2)), np.ones((2, 2))], limits=((-1, 2), (-1, 2)))
    >>> "<script" in anim.to_jshtml()
    True
    """
    from matplotlib import animation

    fig = new_figure(figsize, 80)
    ax = fig.add_subplot(1, 1, 1)
    frames = [np.asarray(f, dtype=float) for f in frames]
    if limits is None:
        stacked = np.concatenate(frames)[:, :2]
        low, high = stacked.min(axis=0) - 1.0, stacked.max(axis=0) + 1.0
        limits = ((low[0], high[0]), (low[1], high[1]))

    n = len(frames[0])
    radii_all = np.full(n, 0.15) if radii is None else np.asarray(radii, dtype=float)
    if walls is not None:
        draw_walls(ax, walls, wall_thickness)
    discs = draw_agents(ax, frames[0], radii_all, colors=colors)
    arrows = None
    if velocities is not None:
        v0 = np.asarray(velocities[0], dtype=float)[:, :2]
        arrows = ax.quiver(frames[0][:, 0], frames[0][:, 1], v0[:, 0], v0[:, 1], angles="xy",
                           scale_units="xy", scale=1.0 / 0.4, width=0.004, color="k")
    _style(ax, limits, title)
    far = np.array([limits[0][1] + 1e3, limits[1][1] + 1e3])
    extra_artists = []

    def draw(k):
        offsets = frames[k][:, :2].copy()
        if actives is not None:
            offsets[~np.asarray(actives[k], dtype=bool)] = far  # gone: park off-screen
        discs.set_offsets(offsets)
        if arrows is not None:
            vk = np.asarray(velocities[k], dtype=float)[:, :2]
            arrows.set_offsets(offsets)
            arrows.set_UVC(vk[:, 0], vk[:, 1])
        while extra_artists:
            extra_artists.pop().remove()
        if extra is not None:
            before = set(ax.get_children())
            extra(ax, k)
            extra_artists.extend(a for a in ax.get_children() if a not in before)
        ax.set_title(f"{title + '  ' if title else ''}frame {k}", fontsize=10)
        return []

    draw(0)
    return animation.FuncAnimation(fig, draw, frames=len(frames), interval=interval, blit=False)


def plot_trails(trajectories, *, limits=None, title=None, figsize=(5.0, 5.0), ax=None,
                color=None, label=None, markers=True):
    """Draw trajectories ``(steps, n, 2)`` as lines with the final positions marked.

    Parameters
    ----------
    trajectories : array_like, shape (steps, n, 2)
        Positions of n agents over time, in m.
    limits : ((xmin, xmax), (ymin, ymax)), optional
        Axis limits in m (the data's bounding box plus 1 m if None).
    title : str, optional
        Axes title.
    figsize : tuple of float, optional
        Figure size in inches (unused with ``ax``).
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.
    color : str, optional
        Colour of every line (Matplotlib's cycle if None).
    label : str, optional
        Legend label (given to the first line only).
    markers : bool, optional
        Mark the final positions with dots.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or the figure of ``ax``.

    See Also
    --------
    plot_behaviour : trails of steering behaviours.
    course/06_flocking.ipynb : the flocking and steering notebook.
    """
    trajectories = np.asarray(trajectories, dtype=float)
    if ax is None:
        fig = new_figure(figsize)
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    for k in range(trajectories.shape[1]):  # one line per drawn agent (a plot, not the maths)
        ax.plot(trajectories[:, k, 0], trajectories[:, k, 1], color=color, linewidth=1,
                alpha=0.8, label=label if k == 0 else None)
    if markers:
        ax.plot(trajectories[-1, :, 0], trajectories[-1, :, 1], "o", color=color or "k", ms=3)
    _style(ax, limits, title)
    return fig


def plot_evacuation_sweep(values, times, *, xlabel="desired speed $v^0$ (m/s)",
                          ylabel="evacuation time (s)", title=None, figsize=(5.5, 3.5), ax=None):
    """Mean and spread of evacuation times over seeds, against a swept parameter.

    Parameters
    ----------
    values : array_like, shape (k,)
        The swept parameter's values (e.g. desired speed v0 in m/s).
    times : array_like, shape (k, seeds)
        Evacuation time of each run, in s; NaN where a run did not finish (drawn as a cross at
        the top).
    xlabel, ylabel : str, optional
        Axis labels with units.
    title : str, optional
        Axes title.
    figsize : tuple of float, optional
        Figure size in inches (unused with ``ax``).
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        Grey dots per run, the mean over seeds in red; the new figure or that of ``ax``.

    See Also
    --------
    animlib.social_force.sweep_desired_speed : the times plotted.
    animlib.social_force.sweep_panic : a sweep of the panic parameter.
    course/07_social_force.ipynb : the social-force notebook (evacuations).
    """
    values = np.asarray(values, dtype=float)
    times = np.atleast_2d(np.asarray(times, dtype=float))
    if ax is None:
        fig = new_figure(figsize)
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    for column in times.T:
        ax.plot(values, column, "o", color="0.6", ms=3)
    mean = np.nanmean(np.where(np.isfinite(times), times, np.nan), axis=1)
    ax.plot(values, mean, "-o", color="#c44e52", label="mean over seeds")
    unfinished = ~np.all(np.isfinite(times), axis=1)
    if unfinished.any():
        top = np.nanmax(times) if np.isfinite(times).any() else 1.0
        ax.plot(values[unfinished], np.full(unfinished.sum(), top * 1.05), "x", color="k",
                label="some runs did not finish")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_escape_curves(escape_times, labels, *, title=None, figsize=(5.5, 3.5), ax=None):
    """Number of escaped agents against time, one curve per run (bursts show clogging).

    Parameters
    ----------
    escape_times : sequence of array_like, shape (n,)
        Per run, the time (s) each agent got out; inf or NaN for those who did not.
    labels : sequence of str
        One legend label per run.
    title : str, optional
        Axes title.
    figsize : tuple of float, optional
        Figure size in inches (unused with ``ax``).
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        Step curves of agents out against time (s); flat steps followed by bursts show clogging
        at the door. The new figure or that of ``ax``.

    See Also
    --------
    animlib.social_force.evacuate : the escape times.
    course/07_social_force.ipynb : the social-force notebook (evacuations).
    """
    if ax is None:
        fig = new_figure(figsize)
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    for times, label in zip(escape_times, labels):
        done = np.sort(np.asarray(times, dtype=float)[np.isfinite(times)])
        ax.step(np.concatenate([[0.0], done]), np.arange(len(done) + 1), where="post", label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("agents out")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


# ----------------------------------------------------------------------------- widgets

def plot_flock_run(mode="priority", w_separation=1.5, w_alignment=1.0, w_cohesion=0.5, radius=2.0,
                   separation_radius=0.7, fov_degrees=135.0, n_boids=60, n_steps=60, dt=0.1,
                   seed=0):
    """Run a seeded 2D flock in a periodic 12 m box and draw its last positions with trails.

    Parameters
    ----------
    mode : {"priority", "weighted"}, optional
        How the three rules are combined (:class:`animlib.boids.Params`).
    w_separation, w_alignment, w_cohesion : float, optional
        Weights of the three rules.
    radius : float, optional
        Neighbourhood radius, in m.
    separation_radius : float, optional
        Separation radius in m (clipped to ``radius``).
    fov_degrees : float, optional
        Field of view in degrees (converted to radians for the model).
    n_boids : int, optional
        Number of boids.
    n_steps : int, optional
        Time steps simulated.
    dt : float, optional
        Time step, in s.
    seed : int, optional
        Seed of the initial flock.

    Returns
    -------
    matplotlib.figure.Figure
        The boids with velocity arrows and their last 25 positions as grey trails, titled with
        the polarisation |mean unit velocity| (1 = all aligned) and the number of pairs closer
        than the separation radius.

    Raises
    ------
    ValueError
        If a parameter is out of the range :class:`animlib.boids.Params` accepts.

    See Also
    --------
    animlib.boids.step : the flock's time step.
    animlib.boids.random_flock : the initial flock.
    course/06_flocking.ipynb : the flocking and steering notebook.
    """
    from animlib import boids

    box = 12.0
    params = boids.Params(radius=radius, separation_radius=min(separation_radius, radius),
                          fov=np.radians(fov_degrees), w_separation=w_separation,
                          w_alignment=w_alignment, w_cohesion=w_cohesion, mode=mode, box=box)
    state = boids.random_flock(n_boids, dim=2, extent=box, rng=seed)
    path = [state.positions]
    for _ in range(n_steps):  # time steps (sequential)
        state = boids.step(state, params, dt)
        path.append(state.positions)
    path = np.array(path)
    # break trails where they wrap around the periodic box
    jump = np.abs(np.diff(path, axis=0)).max(axis=2) > box / 2
    trails = path.copy()
    trails[1:][jump] = np.nan
    fig = new_figure((4.8, 4.8))
    ax = fig.add_subplot(1, 1, 1)
    for k in range(n_boids):  # one line per drawn boid
        ax.plot(trails[-25:, k, 0], trails[-25:, k, 1], color="0.7", linewidth=0.8)
    draw_agents(ax, state.positions, np.full(n_boids, 0.12), state.velocities, arrow_scale=0.5)
    unit = state.velocities / np.linalg.norm(state.velocities, axis=1, keepdims=True)
    pairs = boids.neighbour_pairs(state.positions, state.velocities, params.separation_radius,
                                  box=box)
    _style(ax, ((0, box), (0, box)),
           f"{mode}: polarisation {np.linalg.norm(unit.mean(axis=0)):.2f}, "
           f"{len(pairs) // 2} close pairs")
    return fig


def flocking_widget(n_boids=60, n_steps=60):
    """Sliders for the boids' weights, radii and field of view, and the combination mode.

    Each change re-runs a seeded flock for ``n_steps`` steps and draws its last
    positions with short trails; the title reports the polarisation (1 = all
    aligned) and the number of pairs closer than the separation radius.

    Parameters
    ----------
    n_boids : int, optional
        Number of boids.
    n_steps : int, optional
        Time steps simulated per redraw.

    Returns
    -------
    ipywidgets.HBox
        The controls (mode, weights, radii in m, field of view in degrees) beside an ``Output``
        showing :func:`plot_flock_run`.

    See Also
    --------
    plot_flock_run : the picture redrawn.
    animlib.boids.step : the simulation.
    course/06_flocking.ipynb : the flocking and steering notebook.
    """
    import ipywidgets as widgets
    from IPython.display import display

    controls = dict(
        mode=widgets.ToggleButtons(options=["priority", "weighted"], value="priority"),
        w_separation=widgets.FloatSlider(value=1.5, min=0.0, max=5.0, step=0.1, description="w sep"),
        w_alignment=widgets.FloatSlider(value=1.0, min=0.0, max=5.0, step=0.1, description="w ali"),
        w_cohesion=widgets.FloatSlider(value=0.5, min=0.0, max=5.0, step=0.1, description="w coh"),
        radius=widgets.FloatSlider(value=2.0, min=0.5, max=5.0, step=0.1, description="radius (m)"),
        separation_radius=widgets.FloatSlider(value=0.7, min=0.1, max=2.0, step=0.05,
                                              description="sep r (m)"),
        fov_degrees=widgets.FloatSlider(value=135.0, min=10.0, max=180.0, step=5.0,
                                        description="fov (°)"),
    )
    output = widgets.Output()

    def redraw(_=None):
        fig = plot_flock_run(**{k: c.value for k, c in controls.items()}, n_boids=n_boids,
                            n_steps=n_steps)
        output.clear_output(wait=True)
        with output:
            display(fig)

    for control in controls.values():
        control.observe(redraw, names="value")
    redraw()
    return widgets.HBox([widgets.VBox(list(controls.values())), output])


BEHAVIOURS = ("seek", "flee", "arrive", "pursuit", "evasion", "wander", "obstacle avoidance",
               "path following", "flow field", "leader following")


def plot_behaviour(behaviour, max_speed=1.5, max_force=2.0, horizon=1.0, slowing_radius=3.0,
                   n_steps=160, dt=0.05, seed=0, ax=None):
    """Trails of six vehicles driven by one of :data:`BEHAVIOURS` for ``n_steps`` steps.

    Parameters
    ----------
    behaviour : str
        One of :data:`BEHAVIOURS`.
    max_speed : float, optional
        Vehicle speed limit, in m/s.
    max_force : float, optional
        Vehicle steering force limit (per unit mass), in m/s².
    horizon : float, optional
        Prediction time T of pursuit, evasion, obstacle avoidance and path following, in s.
    slowing_radius : float, optional
        Radius where ``arrive`` and leader following slow down, in m.
    n_steps : int, optional
        Time steps simulated.
    dt : float, optional
        Time step, in s.
    seed : int, optional
        Seed of the start positions and of wander.
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or the figure of ``ax``.

    Raises
    ------
    ValueError
        If ``behaviour`` is not one of :data:`BEHAVIOURS`, or if a vehicle parameter is out of
        range (non-positive speed or force); the message names the argument.

    See Also
    --------
    animlib.steering.locomotion : the vehicle update.
    animlib.steering.seek : one of the behaviours.
    course/06_flocking.ipynb : the flocking and steering notebook.

    Examples
    --------
    >>> fig = plot_behaviour("arrive", n_steps=5)
    >>> len(fig.axes)
    1
    >>> grid = new_figure((8.0, 3.0))
    >>> plot_behaviour("seek", n_steps=5, ax=grid.add_subplot(1, 2, 1)) is grid
    True
    """
    from animlib import steering

    rng = np.random.default_rng(seed)
    n = 6
    start = np.column_stack([rng.uniform(-6, -4, n), rng.uniform(-3, 3, n)])
    state = steering.State(start, np.tile([0.5, 0.0], (n, 1)))
    vehicle = steering.Vehicle(max_speed=max_speed, max_force=max_force)
    target = np.array([5.0, 0.0])
    quarry_velocity = np.array([0.0, 0.6])
    centres = np.array([[0.0, 0.4], [2.5, -1.5], [-1.5, -2.0]])
    obstacle_radii = np.array([1.0, 0.7, 0.6])
    path = np.array([[-6.0, -3.0], [-2.0, 2.0], [2.0, -2.0], [6.0, 2.0]])
    wander_points = rng.normal(size=(n, 2))

    def field(points):
        return np.stack([np.ones(len(points)), np.sin(points[:, 0])], axis=1)

    history = [state.positions]
    extras = []
    for k in range(n_steps):  # time steps (sequential)
        quarry = np.array([2.0, -3.0]) + quarry_velocity * k * dt
        leader = np.array([-3.0, 0.0]) + np.array([0.6, 0.2]) * k * dt
        x, v = state.positions, state.velocities
        if behaviour == "seek":
            force = steering.seek(x, v, target, max_speed)
        elif behaviour == "flee":
            force = steering.flee(x, v, np.array([-5.0, 0.0]), max_speed)
        elif behaviour == "arrive":
            force = steering.arrive(x, v, target, max_speed, slowing_radius)
        elif behaviour == "pursuit":
            force = steering.pursuit(x, v, quarry, quarry_velocity, max_speed, horizon)
        elif behaviour == "evasion":
            force = steering.evasion(x, v, quarry, quarry_velocity, max_speed, horizon)
        elif behaviour == "wander":
            force, wander_points = steering.wander(v, wander_points, rng=rng)
        elif behaviour == "obstacle avoidance":
            avoid = steering.obstacle_avoidance(x, v, 0.3, centres, obstacle_radii, max_speed,
                                                horizon * max_speed + 0.5)
            force = np.where(np.any(avoid != 0, axis=1, keepdims=True), avoid,
                             steering.seek(x, v, target, max_speed))
        elif behaviour == "path following":
            follow = steering.path_following(x, v, path, 0.5, max_speed, horizon)
            force = np.where(np.any(follow != 0, axis=1, keepdims=True), follow,
                             steering.truncate(v * 10.0, max_speed) - v)
        elif behaviour == "flow field":
            force = steering.flow_field_following(x, v, field, horizon)
        elif behaviour == "leader following":
            force = steering.leader_following(x, v, leader, np.array([0.6, 0.2]), max_speed,
                                              slowing_radius=slowing_radius)
        else:
            raise ValueError(f"Expected `behaviour` to be one of {BEHAVIOURS}, got {behaviour!r}")
        state = steering.locomotion(state, force, vehicle, dt)
        history.append(state.positions)
        extras.append((quarry, leader))
    history = np.array(history)
    if ax is None:
        fig = new_figure((5.2, 4.4))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    plot_trails(history, ax=ax, color="#4c72b0")
    if behaviour in ("seek", "arrive", "obstacle avoidance"):
        ax.plot(*target, "*", color="#c44e52", ms=12)
    if behaviour == "arrive":
        ax.add_patch(__import__("matplotlib.patches", fromlist=["Circle"]).Circle(
            target, slowing_radius, fill=False, linestyle="--", color="#c44e52"))
    if behaviour in ("pursuit", "evasion"):
        quarries = np.array([e[0] for e in extras])
        ax.plot(quarries[:, 0], quarries[:, 1], color="#c44e52", linewidth=2, label="quarry")
    if behaviour == "leader following":
        leaders = np.array([e[1] for e in extras])
        ax.plot(leaders[:, 0], leaders[:, 1], color="#c44e52", linewidth=2, label="leader")
    if behaviour == "obstacle avoidance":
        draw_walls(ax, np.repeat(centres[:, None], 2, axis=1), obstacle_radii, color="0.6")
    if behaviour == "path following":
        ax.plot(path[:, 0], path[:, 1], color="#c44e52", linewidth=8, alpha=0.25)
    if behaviour == "flow field":
        gx, gy = np.meshgrid(np.linspace(-7, 7, 15), np.linspace(-4, 4, 9))
        flow = field(np.column_stack([gx.ravel(), gy.ravel()]))
        ax.quiver(gx.ravel(), gy.ravel(), flow[:, 0], flow[:, 1], color="0.7")
    _style(ax, ((-7, 8), (-5, 5)), behaviour)
    return fig


def steering_widget():
    """A behaviour picker with sliders for max speed, max force, horizon T and slowing radius.

    Returns
    -------
    ipywidgets.HBox
        A behaviour drop-down and sliders (max speed m/s, max force m/s², horizon T s, slowing
        radius m) beside an ``Output`` showing :func:`plot_behaviour`.

    See Also
    --------
    plot_behaviour : the picture redrawn.
    course/06_flocking.ipynb : the flocking and steering notebook.
    """
    import ipywidgets as widgets
    from IPython.display import display

    controls = dict(
        behaviour=widgets.Dropdown(options=BEHAVIOURS, value="arrive", description="behaviour"),
        max_speed=widgets.FloatSlider(value=1.5, min=0.2, max=3.0, step=0.1, description="max speed"),
        max_force=widgets.FloatSlider(value=2.0, min=0.2, max=6.0, step=0.1, description="max force"),
        horizon=widgets.FloatSlider(value=1.0, min=0.1, max=4.0, step=0.1, description="T (s)"),
        slowing_radius=widgets.FloatSlider(value=3.0, min=0.5, max=6.0, step=0.1,
                                           description="slow r (m)"),
    )
    output = widgets.Output()

    def redraw(_=None):
        fig = plot_behaviour(**{k: c.value for k, c in controls.items()})
        output.clear_output(wait=True)
        with output:
            display(fig)

    for control in controls.values():
        control.observe(redraw, names="value")
    redraw()
    return widgets.HBox([widgets.VBox(list(controls.values())), output])
