"""Pictures and animations for chapter 8 (velocity obstacles, RVO, ORCA).

Plain :class:`matplotlib.figure.Figure` objects (see :mod:`animlib.viz._common`);
the maths lives in :mod:`animlib.rvo`.
"""

from __future__ import annotations

import numpy as np

from animlib.viz._common import new_figure

__all__ = [
    "plot_velocity_obstacles",
    "plot_orca_velocity_space",
    "plot_trails_side_by_side",
    "plot_lateral_velocity",
    "plot_clearance",
    "animate_circle",
]


def _cone(ax, apex, left, right, length, color, label):
    apex = np.asarray(apex)
    tip_l = apex + length * np.asarray(left)
    tip_r = apex + length * np.asarray(right)
    ax.fill([apex[0], tip_l[0], tip_r[0]], [apex[1], tip_l[1], tip_r[1]], color=color, alpha=0.25,
            label=label)
    ax.plot([tip_l[0], apex[0], tip_r[0]], [tip_l[1], apex[1], tip_r[1]], color=color, lw=1.5)
    ax.plot(*apex, "o", color=color, ms=4)


def plot_velocity_obstacles(position_a, velocity_a, position_b, velocity_b, combined_radius, *,
                            length=4.0, figsize=(9.0, 4.5)):
    """Left: the two agents in the plane. Right: VO and RVO of A induced by B in velocity space.

    Parameters
    ----------
    position_a, velocity_a : array_like, shape (2,)
        Position (m) and velocity (m/s) of agent A.
    position_b, velocity_b : array_like, shape (2,)
        Position (m) and velocity (m/s) of agent B.
    combined_radius : float
        Sum of the two radii, in m (each agent is drawn with half of it).
    length : float, optional
        Length of the drawn cone edges, in m/s.
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        Left, both agents with velocity arrows; right, A's velocity space (m/s) with the cone VO
        (apex v_B, red) and RVO (apex (v_A + v_B)/2, green).

    See Also
    --------
    animlib.rvo.velocity_obstacle : the red cone.
    animlib.rvo.reciprocal_velocity_obstacle : the green cone.
    course/08_rvo.ipynb : the chapter notebook.
    """
    from animlib import rvo

    fig = new_figure(figsize)
    ax_pos, ax_vel = fig.subplots(1, 2)
    pa, pb = np.asarray(position_a, float), np.asarray(position_b, float)
    va, vb = np.asarray(velocity_a, float), np.asarray(velocity_b, float)
    for p, v, c, name in ((pa, va, "tab:blue", "A"), (pb, vb, "tab:orange", "B")):
        ax_pos.add_patch(_circle(p, combined_radius / 2, c))
        ax_pos.arrow(*p, *v, width=0.03, color=c, length_includes_head=True)
        ax_pos.annotate(name, p, ha="center", va="center", color="white", weight="bold")
    ax_pos.set_aspect("equal")
    ax_pos.autoscale_view()
    lims = np.array([pa, pb])
    ax_pos.set_xlim(lims[:, 0].min() - 2, lims[:, 0].max() + 2)
    ax_pos.set_ylim(lims[:, 1].min() - 2, lims[:, 1].max() + 2)
    ax_pos.set_title("positions (m)")
    apex, left, right = rvo.velocity_obstacle(pa, pb, vb, combined_radius)
    _cone(ax_vel, apex, left, right, length, "tab:red", r"$VO^A_B(\mathbf{v}_B)$, apex $\mathbf{v}_B$")
    apex_r, left_r, right_r = rvo.reciprocal_velocity_obstacle(pa, va, pb, vb, combined_radius)
    _cone(ax_vel, apex_r, left_r, right_r, length, "tab:green",
          r"$RVO^A_B$, apex $(\mathbf{v}_A+\mathbf{v}_B)/2$")
    ax_vel.plot(*va, "s", color="tab:blue", label=r"$\mathbf{v}_A$")
    ax_vel.plot(*vb, "s", color="tab:orange", label=r"$\mathbf{v}_B$")
    ax_vel.axhline(0, color="0.8", lw=0.8)
    ax_vel.axvline(0, color="0.8", lw=0.8)
    ax_vel.set_aspect("equal")
    ax_vel.set_xlim(-3, 3)
    ax_vel.set_ylim(-3, 3)
    ax_vel.set_title("velocity space of A (m/s)")
    ax_vel.legend(loc="lower left", fontsize=7)
    return fig


def _circle(center, radius, color):
    from matplotlib.patches import Circle

    return Circle(center, radius, color=color, alpha=0.8)


def plot_orca_velocity_space(points, directions, v_pref, v_new, max_speed, *, extent=3.0,
                             figsize=(4.5, 4.5)):
    """One agent's ORCA half-planes (forbidden side shaded), speed disc, preferred and new velocity.

    Parameters
    ----------
    points : array_like, shape (k, 2)
        A point on each ORCA line, in m/s.
    directions : array_like, shape (k, 2)
        Unit direction of each line; the permitted side is to its left.
    v_pref : array_like, shape (2,)
        Preferred velocity, in m/s.
    v_new : array_like, shape (2,)
        Velocity chosen by the linear program, in m/s.
    max_speed : float
        Radius of the speed disc, in m/s.
    extent : float, optional
        Half-width of the velocity window drawn, in m/s.
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        Velocity space with each half-plane's forbidden side shaded (darker where several
        overlap), the speed circle, v_pref and v_new.

    See Also
    --------
    animlib.rvo.orca_half_planes : the lines drawn.
    animlib.rvo.solve_orca_lp : the new velocity.
    course/08_rvo.ipynb : the chapter notebook.
    """
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    grid = np.linspace(-extent, extent, 301)
    gx, gy = np.meshgrid(grid, grid)
    forbidden = np.zeros(gx.shape)
    for p, d in zip(points, directions):
        side = d[0] * (p[1] - gy) - d[1] * (p[0] - gx)     # det(d, p - v) > 0: forbidden
        forbidden += side > 0
        t = np.linspace(-2 * extent, 2 * extent, 2)
        ax.plot(p[0] + t * d[0], p[1] + t * d[1], color="0.3", lw=1)
    ax.contourf(gx, gy, forbidden, levels=np.arange(0.5, len(points) + 1.5), cmap="Reds", alpha=0.6)
    theta = np.linspace(0, 2 * np.pi, 200)
    ax.plot(max_speed * np.cos(theta), max_speed * np.sin(theta), "k--", lw=1, label="max speed")
    ax.plot(*v_pref, "o", color="tab:blue", label=r"$\mathbf{v}^{pref}$")
    ax.plot(*v_new, "*", color="tab:green", ms=12, label=r"$\mathbf{v}^{new}$ (LP)")
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)
    ax.set_aspect("equal")
    ax.set_title("ORCA half-planes (shade: forbidden)")
    ax.legend(loc="lower left", fontsize=7)
    return fig


def plot_trails_side_by_side(trajectories, titles, *, every=1, figsize=None, equal=True):
    """Paths of every agent, one panel per method: ``trajectories[k]`` is ``(frames, n, 2)``.

    Parameters
    ----------
    trajectories : sequence of array_like, shape (f, n, 2)
        One run per panel: positions of n agents over f frames, in m.
    titles : sequence of str
        One title per panel.
    every : int, optional
        Draw every ``every``-th frame.
    figsize : tuple of float, optional
        Figure size in inches (4 in per panel if None).
    equal : bool, optional
        Equal scales on x and y.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per run: a line per agent, black dots at the start positions.

    See Also
    --------
    animlib.rvo.simulate : the runs drawn.
    course/08_rvo.ipynb : the chapter notebook.
    """
    k = len(trajectories)
    fig = new_figure(figsize or (4.0 * k, 4.0))
    axes = np.atleast_1d(fig.subplots(1, k))
    for ax, frames, title in zip(axes, trajectories, titles):
        frames = np.asarray(frames)[::every]
        n = frames.shape[1]
        colors = [f"C{i % 10}" for i in range(n)]
        for i in range(n):
            ax.plot(frames[:, i, 0], frames[:, i, 1], color=colors[i], lw=0.8)
        ax.plot(frames[0, :, 0], frames[0, :, 1], "k.", ms=3)
        if equal:
            ax.set_aspect("equal")
        ax.set_title(title)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    return fig


def plot_lateral_velocity(series, *, dt=0.25, figsize=(6.0, 3.0)):
    """Lateral velocity of agent A over time for several methods (``{label: values}``).

    Parameters
    ----------
    series : dict of str to array_like, shape (f,)
        ``label -> values``, one line per method, one value per frame.
    dt : float, optional
        Time between two values, in s.
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        v_y of agent A (m/s) against time (s), one line per method.

    See Also
    --------
    animlib.rvo.simulate : the runs measured.
    course/08_rvo.ipynb : the chapter notebook.
    """
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    for label, values in series.items():
        values = np.asarray(values)
        ax.plot(np.arange(len(values)) * dt, values, label=label, lw=1.2)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(r"$v_y$ of agent A (m/s)")
    ax.legend()
    return fig


def plot_clearance(series, *, dt=0.25, figsize=(6.0, 3.0)):
    """Smallest gap between two agents' discs over time (``{label: values}``); < 0 is overlap.

    Parameters
    ----------
    series : dict of str to array_like, shape (f,)
        ``label -> values``, one line per method, one value per frame.
    dt : float, optional
        Time between two values, in s.
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        Smallest clearance (m) against time (s), one line per method, a black line at 0 (below
        it the discs overlap).

    See Also
    --------
    animlib.rvo.min_clearance : the values plotted.
    course/08_rvo.ipynb : the chapter notebook.
    """
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    for label, values in series.items():
        values = np.asarray(values)
        ax.plot(np.arange(len(values)) * dt, values, label=label, lw=1.2)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("min clearance (m)")
    ax.legend()
    return fig


def animate_circle(frames, radii, *, interval=80, figsize=(5.0, 5.0), title=None):
    """A :class:`matplotlib.animation.FuncAnimation` of agents (``frames`` of shape ``(f, n, 2)``).

    Parameters
    ----------
    frames : array_like, shape (f, n, 2)
        Positions of n agents over f frames, in m.
    radii : float or array_like, shape (n,)
        Radius of each agent's disc, in m.
    interval : int, optional
        Milliseconds between frames.
    figsize : tuple of float, optional
        Figure size in inches.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        f frames of the agents as coloured discs. Show it with ``to_jshtml()``.

    See Also
    --------
    animlib.rvo.circle_scenario : the usual scene.
    animlib.rvo.simulate : the frames.
    course/08_rvo.ipynb : the chapter notebook.
    """
    from matplotlib.animation import FuncAnimation
    from matplotlib.collections import EllipseCollection

    frames = np.asarray(frames)
    radii = np.broadcast_to(np.asarray(radii, float), frames.shape[1:2])
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    limit = np.abs(frames).max() * 1.05 + radii.max()
    ax.set_xlim(-limit, limit)
    ax.set_ylim(-limit, limit)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title)
    colors = [f"C{i % 10}" for i in range(frames.shape[1])]
    discs = EllipseCollection(2 * radii, 2 * radii, np.zeros_like(radii), units="xy",
                              offsets=frames[0], offset_transform=ax.transData, facecolors=colors)
    ax.add_collection(discs)

    def update(k):
        discs.set_offsets(frames[k])
        return (discs,)

    return FuncAnimation(fig, update, frames=len(frames), interval=interval, blit=False)
