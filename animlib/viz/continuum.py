"""Pictures and animations for chapter 9 (continuum crowds).

Fields (potential, density, speed) are drawn as images under the people.
Plain :class:`matplotlib.figure.Figure` objects; the maths lives in
:mod:`animlib.continuum`.
"""

from __future__ import annotations

import numpy as np

from animlib.viz._common import new_figure

__all__ = [
    "GROUP_COLORS",
    "plot_crowd",
    "plot_field_panels",
    "animate_crowd",
    "plot_lane_order",
]

#: Colour of each group.
GROUP_COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")


def _field_image(fields, params, field, group):
    if field == "potential":
        image = np.where(np.isfinite(fields.potential[group]), fields.potential[group], np.nan)
        return image, "viridis", rf"potential $\phi$ of group {group}"
    if field == "density":
        return fields.density, "magma", r"density $\rho$"
    if field == "speed":
        return fields.speeds.mean(axis=0), "cividis", "mean speed $f$ (m/s)"
    raise ValueError(f"Expected `field` to be 'potential', 'density' or 'speed', got {field!r}")


def _draw(ax, state, params, fields, field, group, point_size):
    image, cmap, title = _field_image(fields, params, field, group)
    ax.imshow(image, origin="lower", extent=params.extent, cmap=cmap, interpolation="nearest")
    if params.obstacles.any():
        walls = np.ma.masked_where(~params.obstacles, params.obstacles.astype(float))
        ax.imshow(walls, origin="lower", extent=params.extent, cmap="Greys", vmin=0, vmax=1)
    colors = np.asarray(GROUP_COLORS)[state.groups % len(GROUP_COLORS)]
    scatter = ax.scatter(state.positions[:, 0], state.positions[:, 1], s=point_size, c=colors,
                         edgecolors="none")
    ax.set_xlim(params.extent[:2])
    ax.set_ylim(params.extent[2:])
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    return scatter


def plot_crowd(state, params, fields, *, field="potential", group=0, point_size=4.0,
               figsize=(5.0, 5.0)):
    """People over one field: ``"potential"`` (of ``group``), ``"density"`` or ``"speed"``.

    Parameters
    ----------
    state : animlib.continuum.State
        The people: ``positions`` (n, 2) in m and ``groups`` (n,) int.
    params : animlib.continuum.Params
        The grid (its ``extent`` in m, ``obstacles`` drawn grey).
    fields : animlib.continuum.Fields
        Fields of this state, from :func:`animlib.continuum.compute_fields`.
    field : {"potential", "density", "speed"}, optional
        The image under the people: the potential phi of ``group``, the density rho, or the
        speed f averaged over the four directions (m/s).
    group : int, optional
        Group whose potential is drawn.
    point_size : float, optional
        Marker area of a person, in points².
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        One axes over the grid's extent: the field as an image, the people as dots coloured by
        group (:data:`GROUP_COLORS`).

    Raises
    ------
    ValueError
        If ``field`` is not one of the three names.

    See Also
    --------
    animlib.continuum.compute_fields : the fields drawn.
    plot_field_panels : density and every potential at once.
    course/09_continuum_crowds.ipynb : the chapter notebook.
    """
    fig = new_figure(figsize)
    _draw(fig.add_subplot(), state, params, fields, field, group, point_size)
    return fig


def plot_field_panels(state, params, fields, *, point_size=3.0, figsize=None):
    """Density and every group's potential side by side, people drawn on top.

    Parameters
    ----------
    state : animlib.continuum.State
        The people: ``positions`` (n, 2) in m and ``groups`` (n,) int.
    params : animlib.continuum.Params
        The grid (its ``extent`` in m, ``obstacles`` drawn grey).
    fields : animlib.continuum.Fields
        Fields of this state, from :func:`animlib.continuum.compute_fields`.
    point_size : float, optional
        Marker area of a person, in points².
    figsize : tuple of float, optional
        Figure size in inches (3.2 in per panel if None).

    Returns
    -------
    matplotlib.figure.Figure
        1 + ``params.n_groups`` panels: the density, then each group's potential, with the
        people on top.

    See Also
    --------
    animlib.continuum.compute_fields : the fields drawn.
    plot_crowd : one field.
    course/09_continuum_crowds.ipynb : the chapter notebook.
    """
    panels = [("density", 0)] + [("potential", g) for g in range(params.n_groups)]
    fig = new_figure(figsize or (3.2 * len(panels), 3.4))
    axes = fig.subplots(1, len(panels))
    for ax, (field, group) in zip(np.atleast_1d(axes), panels):
        _draw(ax, state, params, fields, field, group, point_size)
    return fig


def animate_crowd(frames, groups, params, *, backgrounds=None, interval=100, point_size=4.0,
                  figsize=(5.0, 5.0), title=None):
    """Animate positions ``(f, n, 2)``, optionally over per-frame images ``(f, ny, nx)``.

    Parameters
    ----------
    frames : array_like, shape (f, n, 2)
        Positions of the n people in each of f frames, in m.
    groups : array_like of int, shape (n,)
        Group of each person (its colour).
    params : animlib.continuum.Params
        The grid (extent and obstacles).
    backgrounds : array_like, shape (f, ny, nx), optional
        A field per frame drawn under the people (e.g. the density), on one colour scale from 0
        to its largest finite value.
    interval : int, optional
        Milliseconds between frames.
    point_size : float, optional
        Marker area of a person, in points².
    figsize : tuple of float, optional
        Figure size in inches.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        f frames moving the people (and changing the background). Show it with ``to_jshtml()``.

    See Also
    --------
    animlib.continuum.step : the simulation step that makes the frames.
    course/09_continuum_crowds.ipynb : the chapter notebook.
    """
    from matplotlib.animation import FuncAnimation

    frames = np.asarray(frames)
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    image = None
    if backgrounds is not None:
        backgrounds = np.asarray(backgrounds)
        finite = backgrounds[np.isfinite(backgrounds)]
        image = ax.imshow(backgrounds[0], origin="lower", extent=params.extent, cmap="magma",
                          vmin=0.0, vmax=finite.max() if finite.size else 1.0)
    if params.obstacles.any():
        walls = np.ma.masked_where(~params.obstacles, params.obstacles.astype(float))
        ax.imshow(walls, origin="lower", extent=params.extent, cmap="Greys", vmin=0, vmax=1)
    colors = np.asarray(GROUP_COLORS)[np.asarray(groups) % len(GROUP_COLORS)]
    scatter = ax.scatter(frames[0, :, 0], frames[0, :, 1], s=point_size, c=colors, edgecolors="none")
    ax.set_xlim(params.extent[:2])
    ax.set_ylim(params.extent[2:])
    ax.set_aspect("equal")
    if title:
        ax.set_title(title)

    def update(k):
        scatter.set_offsets(frames[k])
        if image is not None:
            image.set_data(backgrounds[k])
        return (scatter,)

    return FuncAnimation(fig, update, frames=len(frames), interval=interval, blit=False)


def plot_lane_order(times, orders, baselines, counts, *, others=None, min_count=20,
                    figsize=(7.0, 3.2)):
    """Lane order over time against its shuffled-label baseline (:func:`animlib.continuum.lane_order`).

    Times where fewer than ``min_count`` people are in the passing zone are left
    out (the measure is noise there); the grey bars show that count. ``others``
    maps a label to ``(orders, counts)`` of further runs at the same times (for
    example a control run), drawn as extra lines.

    Parameters
    ----------
    times : array_like, shape (k,)
        Times of the measurements, in s.
    orders : array_like, shape (k,)
        Lane order Lambda at each time, in [0, 1].
    baselines : array_like, shape (k,)
        Lane order of the same positions with shuffled group labels.
    counts : array_like, shape (k,)
        People in the passing zone at each time (grey bars).
    others : dict of str to (array_like, array_like), optional
        ``label -> (orders, counts)`` of further runs at the same ``times``.
    min_count : int, optional
        Times with fewer people than this in the passing zone are not plotted.
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        Lambda and its baseline against time (s), a line per extra run, a reference line at 0.5,
        and the passing-zone count on a twin axis.

    See Also
    --------
    course/09_continuum_crowds.ipynb : the chapter notebook.
    animlib.continuum.lane_order : the measure plotted.
    """
    times, orders, baselines, counts = (np.asarray(a, dtype=float)
                                        for a in (times, orders, baselines, counts))
    shown = counts >= min_count
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    zone = ax.twinx()
    zone.bar(times, counts, width=0.8 * np.min(np.diff(times)) if len(times) > 1 else 1.0,
             color="0.85", zorder=0)
    zone.set_ylabel("people in the passing zone", color="0.45")
    ax.set_zorder(zone.get_zorder() + 1)
    ax.patch.set_visible(False)
    ax.plot(times[shown], orders[shown], "o-", ms=3, color="tab:purple",
            label="lane order $\\Lambda$")
    ax.plot(times[shown], baselines[shown], "s--", ms=3, color="tab:gray",
            label="same positions, labels shuffled")
    for (label, (other, other_counts)), color in zip((others or {}).items(),
                                                     ("tab:orange", "tab:green", "tab:brown")):
        other = np.asarray(other, dtype=float)
        keep = np.asarray(other_counts) >= min_count
        ax.plot(times[keep], other[keep], "^-", ms=3, color=color, label=label)
    ax.axhline(0.5, color="k", lw=0.5)
    ax.set_ylim(0.0, 1.05)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("same-group lateral neighbours")
    ax.legend(loc="lower left", fontsize=8)
    return fig
