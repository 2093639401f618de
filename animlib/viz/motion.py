"""Pictures and animations of the motion chapter (course/12_motion.ipynb).

Motion capture clean-up, retargeting (:mod:`animlib.retarget`) and motion graphs
(:mod:`animlib.motion_graph`). All the maths comes from :mod:`animlib`; this module
only draws (z-up, metres, seconds; centimetres only in labels). ``plot_*`` return a
:class:`matplotlib.figure.Figure` not registered with pyplot (end a cell with it to
show it once); ``animate_*`` return a :class:`matplotlib.animation.FuncAnimation`
(show it with ``IPython.display.HTML(anim.to_jshtml())``; keep ``step`` and ``dpi``
small so the page stays light).
"""

from __future__ import annotations

import numpy as np
from matplotlib import animation

from animlib._validation import check_array
from animlib.viz._common import new_figure

__all__ = [
    "skeleton_bones",
    "plot_pose_strip",
    "animate_skeleton",
    "plot_joint_curves",
    "plot_capture_cleanup",
    "plot_alignment",
    "plot_distance_matrix",
    "plot_foot_heights",
    "plot_foot_skate",
    "plot_retarget_summary",
    "plot_path_following",
    "skeleton_scene",
]

_VIEWS = {"side": (0, 2, "x [m] (forward)", "z [m] (up)"), "top": (0, 1, "x [m]", "y [m]"),
          "front": (1, 2, "y [m]", "z [m] (up)")}


def skeleton_bones(parents):
    """The ``(parent, child)`` joint pairs of a skeleton (one per bone).

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Parent index of each joint, -1 for the root (``Skeleton.parents``).

    Returns
    -------
    list of (int, int)
        ``(parent, child)`` per non-root joint, in joint order.

    See Also
    --------
    animlib.skeleton.Skeleton : whose ``parents`` these are.
    course/12_motion.ipynb : the chapter notebook.

    Examples
    --------
    >>> skeleton_bones([-1, 0, 1, 0])
    [(0, 1), (1, 2), (0, 3)]
    """
    parents = np.asarray(parents)
    return [(int(p), j) for j, p in enumerate(parents) if p >= 0]


def _view(view):
    if view not in _VIEWS:
        raise ValueError(f"Expected `view` in {sorted(_VIEWS)}, got {view!r}")
    return _VIEWS[view]


def _positions(positions, parents):
    positions = check_array(positions, "positions", shape=(None, None, 3))
    if positions.shape[1] != len(parents):
        raise ValueError(f"Expected `positions` with {len(parents)} joints (one per parent), "
                         f"got {positions.shape[1]}")
    return positions


def _draw_pose(ax, bones, pose, a, b, label=None, **style):
    """Draw one pose's bones; only the first segment carries ``label`` (one legend entry)."""
    return [ax.plot(pose[[p, j], a], pose[[p, j], b], label=label if k == 0 else None, **style)[0]
            for k, (p, j) in enumerate(bones)]


def plot_pose_strip(parents, positions, frame_time, frames=6, *, view="side", title="Poses over time",
                    compare=None, compare_label="other", label="motion"):
    """Stick figures of a motion at ``frames`` evenly spaced frames, side by side in one view.

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Parent index of each joint, -1 for the root (``Skeleton.parents``).
    positions : array_like, shape (F, J, 3)
        World joint positions in m (z up) of F frames, e.g. from
        :func:`animlib.skeleton.clip_forward_kinematics`.
    frame_time : float
        Seconds per frame.
    frames : int, optional
        Number of evenly spaced poses drawn, each labelled with its time (s).
    view : {"side", "top", "front"}, optional
        The plane drawn: x-z, x-y or y-z.
    title : str, optional
        Axes title.
    compare : array_like, shape (F, J', 3), optional
        A second motion drawn dashed at the same frames (e.g. the naive reuse).
    compare_label : str, optional
        Legend label of ``compare``.
    label : str, optional
        Legend label of the motion.

    Returns
    -------
    matplotlib.figure.Figure
        One axes with a colour per pose, the floor line (except from the top), m on both axes.

    Raises
    ------
    ValueError
        If ``positions`` does not have shape (F, J, 3) for the J joints of ``parents`` or is not
        finite, or ``view`` is not one of the three names.

    See Also
    --------
    animlib.skeleton.clip_forward_kinematics : the positions.
    animlib.retarget.naive_retarget : a motion to compare.
    course/12_motion.ipynb : the chapter notebook.
    """
    positions = _positions(positions, parents)
    a, b, xlabel, ylabel = _view(view)
    bones = skeleton_bones(parents)
    picks = np.linspace(0, positions.shape[0] - 1, frames).round().astype(int)
    fig = new_figure((8.0, 3.2), 80)
    ax = fig.add_subplot()
    for k, f in enumerate(picks):
        color = f"C{k % 10}"
        _draw_pose(ax, bones, positions[f], a, b, color=color, linewidth=2,
                   label=label if k == 0 else None)
        ax.text(positions[f, :, a].mean(), positions[..., b].min() - 0.1, f"{f * frame_time:.2f} s",
                color=color, ha="center", fontsize=8)
    if compare is not None:
        other = np.asarray(compare, dtype=float)
        for k, f in enumerate(picks):
            _draw_pose(ax, bones, other[f], a, b, color="k", linewidth=1, linestyle="--", alpha=0.6,
                       label=compare_label if k == 0 else None)
        ax.legend(fontsize=8, loc="upper right")
    if view != "top":
        ax.axhline(0.0, color="k", linewidth=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    return fig


def animate_skeleton(parents, positions, frame_time, *, view="side", step=1, dpi=60, title="Motion",
                     path=None, compare=None, follow=False):
    """A stick-figure animation of a motion (small: for ``to_jshtml``).

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Parent index of each joint, -1 for the root (``Skeleton.parents``).
    positions : array_like, shape (F, J, 3)
        World joint positions in m (z up) of F frames, e.g. from
        :func:`animlib.skeleton.clip_forward_kinematics`.
    frame_time : float
        Seconds per frame.
    view : {"side", "top", "front"}, optional
        The plane drawn: x-z, x-y or y-z.
    step : int, optional
        Draw every ``step``-th frame (played at the real speed).
    dpi : float, optional
        Resolution of the frames.
    title : str, optional
        Axes title.
    path : array_like, shape (P, 2), optional
        A ground-plane path drawn in red (meant for the top view), in m.
    compare : array_like, shape (F, J, 3), optional
        A second motion of the same skeleton, drawn in grey.
    follow : bool, optional
        Keep the view centred on the root (long walks seen from the side).

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Stick figure per shown frame (with the root's trail from the top). Show it with
        ``to_jshtml()``.

    Raises
    ------
    ValueError
        If ``positions`` does not have shape (F, J, 3) for the J joints of ``parents`` or is not
        finite, or ``view`` is not one of the three names, or ``path`` does not have shape
        (P, 2).

    See Also
    --------
    animlib.skeleton.clip_forward_kinematics : the positions.
    animlib.motion_graph.walk_motion : a walk to animate.
    course/12_motion.ipynb : the chapter notebook.
    """
    positions = _positions(positions, parents)
    a, b, xlabel, ylabel = _view(view)
    bones = skeleton_bones(parents)
    fig = new_figure((4.8, 3.4) if view != "top" else (4.6, 4.6), dpi)
    ax = fig.add_subplot()
    stacks = [positions] + ([np.asarray(compare, dtype=float)] if compare is not None else [])
    everything = np.concatenate([s.reshape(-1, 3) for s in stacks])
    if path is not None:
        path = check_array(path, "path", shape=(None, 2))
        ax.plot(path[:, 0], path[:, 1], "-", color="#d62728", linewidth=1.5, label="drawn path")
        everything = np.concatenate([everything, np.column_stack([path, np.zeros(len(path))])])
    trail = ax.plot([], [], "-", color="#7f7f7f", linewidth=1)[0] if view == "top" else None
    lines = [ax.plot([], [], color="#1f77b4", linewidth=2)[0] for _ in bones]
    others = ([ax.plot([], [], color="#7f7f7f", linewidth=1.5, alpha=0.8)[0] for _ in bones]
              if compare is not None else [])
    if view != "top":
        ax.axhline(0.0, color="k", linewidth=0.8)
    pad = 0.3
    lo, hi = everything.min(axis=0) - pad, everything.max(axis=0) + pad
    width = 1.2 if follow else None
    ax.set_xlim(lo[a], hi[a])
    ax.set_ylim(lo[b], hi[b])
    ax.set_aspect("equal")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    if path is not None:
        ax.legend(fontsize=8, loc="upper left")
    root = int(np.flatnonzero(np.asarray(parents) < 0)[0])

    def update(f):
        for line, (p, j) in zip(lines, bones):
            line.set_data(positions[f, [p, j], a], positions[f, [p, j], b])
        for line, (p, j) in zip(others, bones):
            line.set_data(stacks[1][f, [p, j], a], stacks[1][f, [p, j], b])
        if trail is not None:
            trail.set_data(positions[:f + 1, root, a], positions[:f + 1, root, b])
        if width is not None:
            centre = positions[f, root, a]
            ax.set_xlim(centre - width, centre + width)
        return lines + others + ([trail] if trail is not None else [])

    return animation.FuncAnimation(fig, update, frames=range(0, positions.shape[0], step),
                                   interval=1000 * frame_time * step, blit=width is None)


def plot_joint_curves(times, curves, *, ylabel="angle [deg]", title="Joint curves", shade=None):
    """Curves over time, one line each (a clip's joint angles or a joint's coordinates).

    Parameters
    ----------
    times : array_like, shape (F,)
        Times, in s.
    curves : dict of str to array_like, shape (F,)
        ``label -> values``, one line each.
    ylabel : str, optional
        Label (with unit) of the values.
    title : str, optional
        Axes title.
    shade : sequence of (float, float), optional
        Time intervals to shade (e.g. foot contacts), in s.

    Returns
    -------
    matplotlib.figure.Figure
        The curves against t (s), the intervals shaded grey.

    Raises
    ------
    ValueError
        If ``times`` is not a finite 1-D array or a curve does not have its length.

    See Also
    --------
    animlib.motion_graph.blend_weights : a curve drawn in the notebook.
    animlib.retarget.retarget : the displacement curves drawn.
    course/12_motion.ipynb : the chapter notebook.
    """
    times = check_array(times, "times", shape=(None,))
    fig = new_figure((7.5, 3.2), 80)
    ax = fig.add_subplot()
    for label, values in curves.items():
        values = check_array(values, "curves", shape=(times.size,))
        ax.plot(times, values, label=label, linewidth=1.5)
    for t0, t1 in shade or ():
        ax.axvspan(t0, t1, color="#bbbbbb", alpha=0.3, linewidth=0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2, loc="best")
    return fig


def plot_capture_cleanup(times, clean, noisy, filtered, *, label="marker", ylabel="z [m]",
                         title="Capture noise and its clean-up"):
    """One marker coordinate: the true motion, the captured one (jitter, dropouts as gaps), the filtered one.

    The lower panel is the error of the captured and of the filtered signal against
    the truth (cm).

    Parameters
    ----------
    times : array_like, shape (F,)
        Times, in s.
    clean : array_like, shape (F,)
        The true coordinate, in m.
    noisy : array_like, shape (F,)
        The captured coordinate, in m; NaN at dropouts (drawn as red bands).
    filtered : array_like, shape (F,)
        The cleaned-up coordinate (gaps filled, low-pass filtered), in m.
    label : str, optional
        Name of the marker, in the title.
    ylabel : str, optional
        Label of the coordinate axis.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Top, the three signals against t (s); bottom, the error of the captured and of the
        filtered signal against the truth, in cm.

    Raises
    ------
    ValueError
        If ``times``, ``clean`` or ``filtered`` are not finite arrays of shape (F,), or
        ``noisy`` does not have shape (F,).

    See Also
    --------
    animlib.mocap.add_capture_noise : the captured signal.
    animlib.mocap.clean_markers : the clean-up (gap filling and low-pass).
    course/12_motion.ipynb : the chapter notebook.
    """
    times = check_array(times, "times", shape=(None,))
    clean = check_array(clean, "clean", shape=(times.size,))
    noisy = np.asarray(noisy, dtype=float)
    if noisy.shape != times.shape:
        raise ValueError(f"Expected `noisy` to have shape {times.shape}, got {noisy.shape}")
    filtered = check_array(filtered, "filtered", shape=(times.size,))
    fig = new_figure((7.5, 4.6), 80)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    top.plot(times, noisy, ".", color="#ff7f0e", markersize=3, label="captured (jitter, gaps = dropouts)")
    top.plot(times, clean, "-", color="k", linewidth=1, label="true")
    top.plot(times, filtered, "-", color="#1f77b4", linewidth=1.8, label="gaps filled + low-pass")
    gaps = ~np.isfinite(noisy)
    for t in times[gaps]:
        top.axvline(t, color="#d62728", alpha=0.08, linewidth=2)
    top.set_ylabel(ylabel)
    top.set_title(f"{title} ({label})")
    top.legend(fontsize=8, loc="best")
    top.grid(alpha=0.3)
    bottom.plot(times, 100 * (noisy - clean), ".", color="#ff7f0e", markersize=3, label="captured")
    bottom.plot(times, 100 * (filtered - clean), "-", color="#1f77b4", label="filtered")
    bottom.axhline(0.0, color="k", linewidth=0.8)
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("error [cm]")
    bottom.grid(alpha=0.3)
    return fig


def plot_alignment(points_a, points_b, theta, tx, ty, *, title="Closed-form alignment of two windows (top view)"):
    """Top view of two windows of joint positions before and after moving ``points_b`` by (theta, tx, ty).

    Parameters
    ----------
    points_a, points_b : array_like, shape (W, K, 3)
        Windows of joint positions (m).
    theta, tx, ty : float
        The ground-plane rigid motion applied to ``points_b`` (rad, m), e.g. from
        :func:`animlib.motion_graph.align_frames`.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Two top views (m): window A with window B as captured, and with B moved by the rigid
        motion (titled with theta and t).

    Raises
    ------
    ValueError
        If ``points_a`` or ``points_b`` do not have shape (W, K, 3) or are not finite.

    See Also
    --------
    animlib.motion_graph.align_frames : the rigid motion.
    course/12_motion.ipynb : the chapter notebook.
    """
    a = check_array(points_a, "points_a", shape=(None, None, 3)).reshape(-1, 3)
    b = check_array(points_b, "points_b", shape=(None, None, 3)).reshape(-1, 3)
    c, s = np.cos(theta), np.sin(theta)
    moved = np.column_stack([c * b[:, 0] - s * b[:, 1] + tx, s * b[:, 0] + c * b[:, 1] + ty])
    fig = new_figure((8.0, 3.8), 80)
    axes = fig.subplots(1, 2)
    for ax, other, name in ((axes[0], b[:, :2], "window B as captured"), (axes[1], moved, "window B aligned")):
        ax.plot(a[:, 0], a[:, 1], ".", color="#1f77b4", markersize=3, label="window A")
        ax.plot(other[:, 0], other[:, 1], ".", color="#ff7f0e", markersize=3, label=name)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[1].set_title(f"theta = {theta:+.3f} rad, t = ({tx:+.2f}, {ty:+.2f}) m", fontsize=9)
    fig.suptitle(title)
    return fig


def plot_distance_matrix(distances, transitions=None, *, frame_time=None, title="Frame distance D(i, j)",
                         labels=("frames of motion A", "frames of motion B"), boundaries=None):
    """The distance matrix as an image, the chosen transitions marked.

    Parameters
    ----------
    distances : array_like, shape (M, N)
        :math:`D(i, j)` (m²) from :func:`animlib.motion_graph.distance_matrix`.
    transitions : array_like of int, shape (T, 2), optional
        ``(i, j)`` pairs, e.g. from :func:`animlib.motion_graph.find_transitions`.
    frame_time : float, optional
        Given, the axes are in seconds rather than frames.
    boundaries : sequence of int, optional
        Frame indices where one clip ends and the next begins (drawn as lines).
    title : str, optional
        Axes title.
    labels : tuple of 2 str, optional
        Names of the two motions (rows i, columns j) for the axis labels.

    Returns
    -------
    matplotlib.figure.Figure
        sqrt(D) (m) as an image with a colour bar, transitions as red circles, clip boundaries
        as white lines.

    Raises
    ------
    ValueError
        If ``distances`` is not a finite 2-D array.

    See Also
    --------
    animlib.motion_graph.distance_matrix : the matrix drawn.
    animlib.motion_graph.find_transitions : the transitions marked.
    course/12_motion.ipynb : the chapter notebook.
    """
    distances = check_array(distances, "distances", shape=(None, None))
    scale = 1.0 if frame_time is None else float(frame_time)
    unit = "frame" if frame_time is None else "s"
    fig = new_figure((5.6, 4.8), 80)
    ax = fig.add_subplot()
    extent = (-0.5 * scale, (distances.shape[1] - 0.5) * scale, (distances.shape[0] - 0.5) * scale,
              -0.5 * scale)
    image = ax.imshow(np.sqrt(distances), cmap="viridis", extent=extent, interpolation="nearest")
    fig.colorbar(image, ax=ax, label=r"$\sqrt{D}$ [m]")
    if transitions is not None and len(transitions):
        pairs = np.asarray(transitions)
        ax.plot(pairs[:, 1] * scale, pairs[:, 0] * scale, "o", markerfacecolor="none",
                markeredgecolor="#ff4040", markersize=6, markeredgewidth=1.5,
                label=f"transitions ({len(pairs)})")
        ax.legend(fontsize=8, loc="lower left")
    for edge in boundaries or ():
        ax.axhline((edge - 0.5) * scale, color="w", linewidth=0.8)
        ax.axvline((edge - 0.5) * scale, color="w", linewidth=0.8)
    ax.set_xlabel(f"{labels[1]} j [{unit}]")
    ax.set_ylabel(f"{labels[0]} i [{unit}]")
    ax.set_title(title)
    return fig


def plot_foot_heights(times, heights, *, title="Foot height over time"):
    """Foot height z(t) of several characters: below 0 is floor penetration, above is floating.

    Parameters
    ----------
    times : array_like, shape (F,)
        Times, in s.
    heights : dict of str to array_like, shape (F,)
        ``label -> foot height`` in m.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
        Foot heights in cm against t (s), the region below the floor shaded red.

    Raises
    ------
    ValueError
        If ``times`` is not a finite 1-D array or a height curve does not have its length.

    See Also
    --------
    animlib.retarget.floor_penetration : the penetration measured.
    course/12_motion.ipynb : the chapter notebook.
    """
    times = check_array(times, "times", shape=(None,))
    fig = new_figure((7.5, 3.0), 80)
    ax = fig.add_subplot()
    for label, z in heights.items():
        z = check_array(z, "heights", shape=(times.size,))
        ax.plot(times, 100 * z, label=label)
    ax.axhspan(-100, 0, color="#d62728", alpha=0.08, linewidth=0)
    ax.axhline(0.0, color="k", linewidth=0.8)
    ymin = min(-2.0, min(100 * np.min(np.asarray(z)) for z in heights.values()) - 1)
    ymax = max(100 * np.max(np.asarray(z)) for z in heights.values()) + 1
    ax.set_ylim(ymin, ymax)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("height [cm]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig


def plot_foot_skate(times, feet, intervals, *, title="Foot slide during contacts"):
    """Slide of a foot along x (the walking direction) since the start of each contact, per character (cm).

    A planted foot stays at 0 during a contact; a skating foot drifts away, forwards
    (> 0) or backwards (< 0).

    Parameters
    ----------
    times : array_like, shape (F,)
        Times, in s.
    feet : dict of str to array_like, shape (F, 3)
        ``label -> the foot joint's world positions`` in m.
    intervals : sequence of (int, int)
        The contact intervals (inclusive frames) of the original motion.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
        The slide (cm) of each foot since touch-down during each contact, contact intervals
        shaded grey.

    Raises
    ------
    ValueError
        If ``times`` is not a finite 1-D array or a foot's positions do not have shape (F, 3).

    See Also
    --------
    animlib.retarget.foot_contacts : the intervals.
    animlib.retarget.foot_skate : the skate measure.
    course/12_motion.ipynb : the chapter notebook.
    """
    times = check_array(times, "times", shape=(None,))
    fig = new_figure((7.5, 3.2), 80)
    ax = fig.add_subplot()
    for k, (label, p) in enumerate(feet.items()):
        p = check_array(p, "feet", shape=(times.size, 3))
        for n, (first, last) in enumerate(intervals):
            slide = p[first:last + 1, 0] - p[first, 0]
            ax.plot(times[first:last + 1], 100 * slide, color=f"C{k}", linewidth=2,
                    label=label if n == 0 else None)
    for first, last in intervals:
        ax.axvspan(times[first], times[last], color="#bbbbbb", alpha=0.25, linewidth=0)
    ax.set_xlabel("t [s] (grey: contact intervals)")
    ax.axhline(0.0, color="k", linewidth=0.8)
    ax.set_ylabel("slide along x since touch-down [cm]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return fig


def plot_retarget_summary(rows, *, title="Naive reuse against retargeting"):
    """Bars of foot skate (cm per contact frame) and floor penetration (cm) per character and method.

    Parameters
    ----------
    rows : sequence of dict
        Each with keys ``"character"``, ``"method"``, ``"skate"`` (m per contact frame)
        and ``"penetration"`` (m).
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Two grouped bar charts, foot skate (cm per contact frame) and floor penetration (cm),
        one group per character, one bar per method.

    Raises
    ------
    ValueError
        If ``rows`` is empty.

    See Also
    --------
    animlib.retarget.retarget : the retargeted motions.
    animlib.retarget.foot_skate : the skate measured.
    course/12_motion.ipynb : the chapter notebook.
    """
    rows = list(rows)
    if not rows:
        raise ValueError("Expected `rows` to hold at least one row, got none")
    characters = list(dict.fromkeys(r["character"] for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    fig = new_figure((8.0, 3.2), 80)
    axes = fig.subplots(1, 2)
    width = 0.8 / len(methods)
    x = np.arange(len(characters))
    for ax, key, label in zip(axes, ("skate", "penetration"),
                              ("foot skate [cm / contact frame]", "floor penetration [cm]")):
        for m, method in enumerate(methods):
            values = [100 * next((r[key] for r in rows if r["character"] == c and r["method"] == method),
                                 np.nan) for c in characters]
            ax.bar(x + (m - (len(methods) - 1) / 2) * width, values, width, label=method, color=f"C{m}")
        ax.set_xticks(x, characters)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=8, loc="upper center")
    fig.suptitle(title)
    return fig


def plot_path_following(path, roots, *, title="Walks through the motion graph (top view)"):
    """Top view of a drawn path and the root trajectories of walks.

    Parameters
    ----------
    path : array_like, shape (P, 2) or None
        The drawn path in m, or None for none.
    roots : dict of str to array_like, shape (F, 2) or (F, 3)
        ``label -> the root's positions`` in m (only x and y are drawn).
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
        Top view (m): the path in red and one root trajectory per walk, its start marked.

    Raises
    ------
    ValueError
        If ``path`` does not have shape (P, 2) or is not finite.

    See Also
    --------
    animlib.motion_graph.follow_path : walks along a path.
    animlib.motion_graph.random_walk : random walks.
    course/12_motion.ipynb : the chapter notebook.
    """
    fig = new_figure((5.2, 5.0), 80)
    ax = fig.add_subplot()
    if path is not None:
        path = check_array(path, "path", shape=(None, 2))
        ax.plot(path[:, 0], path[:, 1], "-o", color="#d62728", linewidth=2.5, markersize=4, label="drawn path")
    for k, (label, xy) in enumerate(roots.items()):
        xy = np.asarray(xy, dtype=float)
        ax.plot(xy[:, 0], xy[:, 1], "-", color=f"C{k}", linewidth=1.5, label=label)
        ax.plot(xy[0, 0], xy[0, 1], "o", color=f"C{k}")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig


def skeleton_scene(parents, poses, *, colors=None, radius=0.025, window_size=(640, 420)):
    """A PyVista scene of skeleton poses as tubes on a floor, for :func:`animlib.viz.interactive.show`.

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Parent index of each joint, -1 for the root (``Skeleton.parents``).
    poses : dict of str to array_like, shape (J, 3)
        ``label -> world joint positions`` of one pose (m, z up); the labels are drawn above the
        heads.
    colors : sequence of str, optional
        One Matplotlib colour per pose (the default cycle if None).
    radius : float, optional
        Bone tube radius, in m.
    window_size : tuple of 2 int, optional
        Width and height of the render window, in pixels.

    Returns
    -------
    pyvista.Plotter
        Off-screen, with one tube mesh per pose and a floor plane at z = 0.

    Raises
    ------
    ValueError
        If a pose does not have shape (J, 3) or is not finite.

    See Also
    --------
    animlib.viz.interactive.show : displays the scene.
    course/12_motion.ipynb : the chapter notebook.
    """
    import pyvista as pv

    bones = skeleton_bones(parents)
    colors = list(colors) if colors is not None else [f"C{k}" for k in range(len(poses))]
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    everything = []
    for (label, pose), color in zip(poses.items(), colors):
        pose = check_array(pose, "poses", shape=(len(parents), 3))
        lines = np.concatenate([[2, p, j] for p, j in bones])
        tubes = pv.PolyData(pose, lines=lines).tube(radius=radius, n_sides=10)
        plotter.add_mesh(tubes, color=_hex(color), smooth_shading=True)
        plotter.add_point_labels(pose[[int(np.argmax(pose[:, 2]))]] + [0.0, 0.0, 0.15], [label],
                                 font_size=12, shape=None, show_points=False)
        everything.append(pose)
    points = np.concatenate(everything)
    low, high = points.min(axis=0) - 0.4, points.max(axis=0) + 0.4
    floor = pv.Plane(center=((low[0] + high[0]) / 2, (low[1] + high[1]) / 2, 0.0), direction=(0, 0, 1),
                     i_size=high[0] - low[0], j_size=high[1] - low[1])
    plotter.add_mesh(floor, color="#dddddd", opacity=0.6)
    plotter.camera_position = "xz"
    plotter.camera.azimuth = -30
    plotter.camera.elevation = 15
    plotter.camera.zoom(1.3)
    return plotter


def _hex(color):
    from matplotlib.colors import to_hex

    return to_hex(color)
