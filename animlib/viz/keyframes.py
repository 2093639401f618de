"""Pictures and animations of chapter 2 (the principles of animation and keyframes).

The maths is in :mod:`animlib.keyframes`; these functions only draw it. Each
returns a :class:`matplotlib.figure.Figure` (or a ``FuncAnimation`` to show with
``to_jshtml``).
"""

from __future__ import annotations

import numpy as np

from animlib import keyframes as kf
from animlib.viz._common import new_figure

__all__ = [
    "plot_easings",
    "plot_spacing_charts",
    "plot_bouncing_ball",
    "animate_bouncing_ball",
    "plot_follow_through",
    "plot_arcs",
    "plot_timing",
    "plot_tcb",
    "plot_straight_ahead_vs_pose_to_pose",
    "plot_arc_length",
    "plot_exaggeration",
    "plot_depth_of_field",
    "plot_balance",
]


def plot_easings(names=("linear", "in", "out", "in_out", "sine")):
    """Easing curves e(u) and their speeds de/du (finite differences) side by side.

    Parameters
    ----------
    names : sequence of str, optional
        Easing names from :data:`animlib.keyframes.EASINGS`.

    Returns
    -------
    matplotlib.figure.Figure
        Left, e(u) for u in [0, 1]; right, the finite-difference speed de/du.

    Raises
    ------
    ValueError
        If a name is not an easing (raised by :func:`animlib.keyframes.ease`).

    See Also
    --------
    animlib.keyframes.ease : the curves drawn.
    course/02_principles.ipynb : the chapter notebook.
    """
    fig = new_figure((10.0, 4.0))
    ax_pos, ax_vel = fig.subplots(1, 2)
    u = np.linspace(0.0, 1.0, 401)
    for name in names:
        e = kf.ease(name, u)
        ax_pos.plot(u, e, label=name)
        ax_vel.plot(0.5 * (u[1:] + u[:-1]), np.diff(e) / np.diff(u), label=name)
    ax_pos.set(title="easing curves e(u)", xlabel="normalised time u", ylabel="normalised progress e(u)")
    ax_vel.set(title="speed de/du (slow in/out: zero at the ends)", xlabel="normalised time u",
               ylabel="normalised speed")
    ax_pos.legend()
    return fig


def plot_spacing_charts(names=("linear", "in", "out", "in_out"), n_frames=9):
    """Spacing charts: where each of ``n_frames`` evenly timed frames lies along the move.

    Parameters
    ----------
    names : sequence of str, optional
        Easing names from :data:`animlib.keyframes.EASINGS`, one row each.
    n_frames : int, optional
        Frames evenly spaced in time (>= 2).

    Returns
    -------
    matplotlib.figure.Figure
        One row per easing with a tick at the fraction of the move done at each frame.

    Raises
    ------
    ValueError
        If a name is not an easing or ``n_frames`` is out of range (raised by
        :func:`animlib.keyframes.spacing`).

    See Also
    --------
    animlib.keyframes.spacing : the tick positions.
    course/02_principles.ipynb : the chapter notebook.
    """
    fig = new_figure((8.0, 0.8 + 0.7 * len(names)))
    ax = fig.subplots()
    for row, name in enumerate(names):
        positions = kf.spacing(name, n_frames)
        ax.plot([0, 1], [row, row], color="0.7", lw=1)
        ax.plot(positions, np.full(n_frames, row), "|", ms=18, mew=2)
    ax.set_yticks(range(len(names)), names)
    ax.set(title=f"spacing charts, {n_frames} frames", xlabel="fraction of the move done", ylim=(-0.6, len(names) - 0.4))
    return fig


def _ball_outline(S, centre, radius, n=64):
    a = np.linspace(0, 2 * np.pi, n)
    circle = radius * np.stack([np.cos(a), np.zeros(n), np.sin(a)], axis=-1)
    points = circle @ S.T + centre
    return points[:, 0], points[:, 2]


def _ball_states(duration, fps, drop_height, restitution, radius, speed_x, gain):
    t = np.arange(int(duration * fps) + 1) / fps
    z, vz = kf.bouncing_ball(t, drop_height, restitution, radius=radius)
    # the contact squash: let the centre dip below the radius for a frame around each impact
    dip = radius * 0.35 * np.exp(-((z - radius) / (0.05 * drop_height)) ** 2) * (np.abs(vz) > 0.5)
    centre_z = z - dip
    velocity = np.stack([np.full_like(vz, speed_x), np.zeros_like(vz), vz], axis=-1)
    S = kf.ball_deformation(centre_z, velocity, radius, gain=gain, max_stretch=1.6)
    x = speed_x * t
    return t, x, centre_z, S


def plot_bouncing_ball(duration=2.5, fps=24, drop_height=1.5, restitution=0.7, radius=0.15,
                       speed_x=1.0, gain=0.08):
    """Frames of a bouncing ball with volume-keeping squash and stretch, and det S of every frame.

    Parameters
    ----------
    duration : float, optional
        Length of the motion, in s.
    fps : float, optional
        Frame rate, in frames per second.
    drop_height : float, optional
        Height of the ball's centre at the start, in m.
    restitution : float, optional
        Coefficient of restitution in [0, 1): the speed kept at each bounce.
    radius : float, optional
        Ball radius, in m.
    speed_x : float, optional
        Constant horizontal speed, in m/s.
    gain : float, optional
        Stretch per unit speed of :func:`animlib.keyframes.ball_deformation`, in s/m.

    Returns
    -------
    matplotlib.figure.Figure
        Left, the ball's outline at every frame in the x-z plane (m); right, det S - 1 of every
        frame against time (s), zero up to rounding since the squash and stretch keeps the
        volume.

    See Also
    --------
    animlib.keyframes.bouncing_ball : the height and vertical speed.
    animlib.keyframes.ball_deformation : the squash and stretch S.
    course/02_principles.ipynb : the chapter notebook.
    """
    t, x, z, S = _ball_states(duration, fps, drop_height, restitution, radius, speed_x, gain)
    fig = new_figure((11.0, 4.0))
    ax, ax_det = fig.subplots(1, 2, width_ratios=(3, 1))
    for i in range(len(t)):
        bx, bz = _ball_outline(S[i], np.array([x[i], 0.0, z[i]]), radius)
        ax.fill(bx, bz, alpha=0.35, color="tab:red")
    ax.axhline(0.0, color="k", lw=1)
    ax.set_aspect("equal")
    ax.set(title=f"squash and stretch, {fps} frames/s", xlabel="x (m)", ylabel="z (m)")
    ax_det.plot(t, np.linalg.det(S) - 1.0, "k.")
    ax_det.set(title="volume: det S - 1", xlabel="time (s)", ylabel="det S - 1")
    ax_det.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    return fig


def animate_bouncing_ball(duration=2.0, fps=24, drop_height=1.5, restitution=0.7, radius=0.15,
                          speed_x=1.0, gain=0.08, squash=True):
    """A small animation of the bouncing ball, with or without squash and stretch.

    Parameters
    ----------
    duration : float, optional
        Length of the motion, in s.
    fps : float, optional
        Frame rate, in frames per second.
    drop_height : float, optional
        Height of the ball's centre at the start, in m.
    restitution : float, optional
        Coefficient of restitution in [0, 1): the speed kept at each bounce.
    radius : float, optional
        Ball radius, in m.
    speed_x : float, optional
        Constant horizontal speed, in m/s.
    gain : float, optional
        Stretch per unit speed of :func:`animlib.keyframes.ball_deformation`, in s/m.
    squash : bool, optional
        Deform the ball; False animates a rigid ball for comparison.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        One frame per sample, played at ``fps``. Show it with ``to_jshtml()``.

    See Also
    --------
    animlib.keyframes.bouncing_ball : the height and vertical speed.
    animlib.keyframes.ball_deformation : the squash and stretch S.
    course/02_principles.ipynb : the chapter notebook.
    """
    from matplotlib.animation import FuncAnimation

    t, x, z, S = _ball_states(duration, fps, drop_height, restitution, radius, speed_x, gain)
    if not squash:
        S = np.broadcast_to(np.eye(3), S.shape)
        z = np.maximum(z, radius)
    fig = new_figure((6.0, 3.2), dpi=72)
    ax = fig.subplots()
    ax.axhline(0.0, color="k", lw=1)
    ax.set(xlim=(-0.2, x[-1] + 0.3), ylim=(-0.05, drop_height + 0.3), xlabel="x (m)", ylabel="z (m)",
           title="squash and stretch" if squash else "rigid ball")
    ax.set_aspect("equal")
    (patch,) = ax.fill([], [], color="tab:red")

    def update(i):
        bx, bz = _ball_outline(S[i], np.array([x[i], 0.0, z[i]]), radius)
        patch.set_xy(np.stack([bx, bz], axis=-1))
        return (patch,)

    return FuncAnimation(fig, update, frames=len(t), interval=1000 / fps, blit=False)


def plot_follow_through(dt=1 / 240, duration=2.0, n_nodes=5, stiffness=150.0, damping=10.0):
    """A chain dragged sideways that stops at t = 0.6 s: the nodes lag, overshoot and settle.

    Parameters
    ----------
    dt : float, optional
        Simulation time step, in s.
    duration : float, optional
        Simulated time, in s.
    n_nodes : int, optional
        Nodes of the chain, the root included.
    stiffness : float, optional
        Spring stiffness per unit mass, in 1/s².
    damping : float, optional
        Damping per unit mass, in 1/s.

    Returns
    -------
    matplotlib.figure.Figure
        Left, x (m) of every node against time (s), the stop at 0.6 s dashed; right, poses of
        the chain every 1/8 s from blue (early) to red (late).

    See Also
    --------
    animlib.keyframes.follow_through : the chain simulated.
    course/02_principles.ipynb : the chapter notebook.
    """
    steps = int(duration / dt)
    t = np.arange(steps) * dt
    root = np.stack([0.8 * kf.smoothstep(np.clip(t / 0.6, 0, 1)), np.zeros(steps)], axis=-1)
    chain = kf.follow_through(root, dt, n_nodes, stiffness, damping, offset=[0.0, -0.15])
    fig = new_figure((11.0, 4.0))
    ax_x, ax_pose = fig.subplots(1, 2)
    for i in range(n_nodes):
        ax_x.plot(t, chain[:, i, 0], label="root" if i == 0 else f"node {i}")
    ax_x.axvline(0.6, color="0.6", ls="--")
    ax_x.set(title="follow-through: x of each node", xlabel="time (s)", ylabel="x (m)")
    ax_x.legend(fontsize=7)
    for frame in range(0, steps, steps // 16):
        ax_pose.plot(chain[frame, :, 0], chain[frame, :, 1], "-o", ms=3,
                     color=(frame / steps, 0.2, 1 - frame / steps))
    ax_pose.set(title="poses every 1/8 s (blue early, red late)", xlabel="x (m)", ylabel="y (m)")
    ax_pose.set_aspect("equal")
    return fig


def plot_arcs(length=1.0, angle_start=-0.3, angle_end=2.4, n_frames=9):
    """Interpolating a joint angle moves the hand on an arc; interpolating the hand's position cuts the chord.

    Parameters
    ----------
    length : float, optional
        Arm length, in m.
    angle_start, angle_end : float, optional
        Joint angles of the two keys, in rad.
    n_frames : int, optional
        Frames of the move.

    Returns
    -------
    matplotlib.figure.Figure
        Left, the hand on the arc (angle interpolated) and on the chord (position interpolated);
        right, the shoulder-hand distance (m) of both against u.

    See Also
    --------
    animlib.keyframes.interpolate : interpolation of keyed values.
    course/02_principles.ipynb : the chapter notebook.
    """
    u = np.linspace(0.0, 1.0, n_frames)
    angles = angle_start + u * (angle_end - angle_start)
    on_arc = length * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    ends = on_arc[[0, -1]]
    chord = (1 - u)[:, None] * ends[0] + u[:, None] * ends[1]
    fig = new_figure((9.0, 4.5))
    ax, ax_len = fig.subplots(1, 2)
    for p in on_arc:
        ax.plot([0, p[0]], [0, p[1]], color="tab:blue", alpha=0.4)
    ax.plot(*on_arc.T, "o-", color="tab:blue", label="angle interpolated: arc")
    ax.plot(*chord.T, "s--", color="tab:orange", label="position interpolated: chord")
    ax.set_aspect("equal")
    ax.set(title="arcs", xlabel="x (m)", ylabel="y (m)")
    ax.legend(fontsize=8)
    ax_len.plot(u, np.linalg.norm(on_arc, axis=-1), "o-", label="arc")
    ax_len.plot(u, np.linalg.norm(chord, axis=-1), "s--", label="chord")
    ax_len.set(title="distance shoulder-hand (the arm's length)", xlabel="u", ylabel="length (m)")
    ax_len.legend()
    return fig


def plot_timing(frame_counts=(6, 12, 24)):
    """One path, different frame counts: the same move takes 6, 12 or 24 frames (0.25, 0.5, 1 s at 24 fps).

    Parameters
    ----------
    frame_counts : sequence of int, optional
        Number of frames of the move, one panel each (at 24 frames per second).

    Returns
    -------
    matplotlib.figure.Figure
        One panel per count: the Catmull-Rom path in grey and the frames, eased with smoothstep,
        as dots.

    See Also
    --------
    animlib.keyframes.sample_frames : the frames.
    animlib.keyframes.catmull_rom : the path.
    course/02_principles.ipynb : the chapter notebook.
    """
    keys_t = np.array([0.0, 0.3, 0.7, 1.0])
    keys = np.array([[0.0, 0.0], [0.3, 0.5], [0.7, 0.5], [1.0, 0.0]])
    path = kf.catmull_rom(keys_t, keys)
    fig = new_figure((4.0 * len(frame_counts), 3.2))
    axes = np.atleast_1d(fig.subplots(1, len(frame_counts)))
    for ax, n in zip(axes, frame_counts):
        _, frames = kf.sample_frames(path, n / 24.0, 24.0, easing="smoothstep")
        ax.plot(*path(np.linspace(0, 1, 200)).T, color="0.8")
        ax.plot(*frames.T, "o", ms=4)
        ax.set(title=f"{n} frames = {n / 24:.2f} s at 24 fps", xlabel="x (m)", ylabel="y (m)")
        ax.set_aspect("equal")
    return fig


def plot_tcb(values=None, settings=((0, 0, 0), (0.7, 0, 0), (-0.7, 0, 0), (0, 0.7, 0), (0, 0, 0.7))):
    """The same keys interpolated with different tension, continuity and bias.

    Parameters
    ----------
    values : array_like, shape (k, 2), optional
        Key positions in m, at times 0, 1, ..., k - 1 s (five zig-zag keys if None).
    settings : sequence of (float, float, float), optional
        (tension, continuity, bias) of each curve, each in [-1, 1].

    Returns
    -------
    matplotlib.figure.Figure
        One curve per setting through the keys (black dots), x-y in m.

    Raises
    ------
    ValueError
        If a parameter is outside [-1, 1] or the keys are malformed (raised by
        :func:`animlib.keyframes.kochanek_bartels`).

    See Also
    --------
    animlib.keyframes.kochanek_bartels : the splines drawn.
    course/02_principles.ipynb : the chapter notebook.
    """
    values = np.array([[0, 0], [1, 1.5], [2, 0.2], [3, 1.2], [4, 0]], dtype=float) if values is None else values
    times = np.arange(len(values), dtype=float)
    t = np.linspace(times[0], times[-1], 400)
    fig = new_figure((7.0, 4.0))
    ax = fig.subplots()
    for tension, continuity, bias in settings:
        curve = kf.kochanek_bartels(times, values, tension, continuity, bias)(t)
        ax.plot(*curve.T, label=f"T={tension}, C={continuity}, B={bias}")
    ax.plot(*values.T, "ko", label="keys")
    ax.set(title="Kochanek-Bartels (TCB) splines through the same keys", xlabel="x (m)", ylabel="y (m)")
    ax.legend(fontsize=7)
    return fig


def plot_straight_ahead_vs_pose_to_pose(dt=1 / 24, duration=1.2, launch=(2.0, 4.5), gravity=9.81):
    """Straight-ahead (each frame from the previous: a simulation) against pose-to-pose (keys, then in-betweens).

    Parameters
    ----------
    dt : float, optional
        Time between frames, in s.
    duration : float, optional
        Length of the throw, in s.
    launch : tuple of 2 float, optional
        Initial velocity (x, z), in m/s.
    gravity : float, optional
        Gravitational acceleration, in m/s².

    Returns
    -------
    matplotlib.figure.Figure
        The frame-by-frame (straight-ahead) trajectory, four key poses and their Catmull-Rom
        in-betweens (pose to pose), x-z in m.

    See Also
    --------
    animlib.keyframes.catmull_rom : the in-betweens.
    course/02_principles.ipynb : the chapter notebook.
    """
    steps = int(duration / dt) + 1
    x = np.zeros((steps, 2))
    v = np.array(launch, dtype=float)
    for i in range(1, steps):  # frame after frame, as an animator working straight ahead
        v = v + dt * np.array([0.0, -gravity])
        x[i] = x[i - 1] + dt * v
    key_idx = np.array([0, steps // 3, 2 * steps // 3, steps - 1])
    spline = kf.catmull_rom(key_idx * dt, x[key_idx])
    inbetween = spline(np.arange(steps) * dt)
    fig = new_figure((7.0, 4.0))
    ax = fig.subplots()
    ax.plot(*x.T, "o", ms=5, label="straight ahead: frame by frame")
    ax.plot(*inbetween.T, ".-", label="pose to pose: in-betweens (Catmull-Rom)")
    ax.plot(*x[key_idx].T, "ks", ms=9, mfc="none", label="key poses")
    ax.set(title="straight-ahead vs pose-to-pose", xlabel="x (m)", ylabel="z (m)")
    ax.legend(fontsize=8)
    return fig


def plot_arc_length(times=None, values=None, n_frames=25):
    """Frames at even times along a spline against frames at even arc length (constant speed).

    Parameters
    ----------
    times : array_like, shape (k,), optional
        Key times in s, increasing (uneven by default, to show the speed changes).
    values : array_like, shape (k, 2), optional
        Key positions, in m.
    n_frames : int, optional
        Frames drawn on each panel.

    Returns
    -------
    matplotlib.figure.Figure
        Left, frames at even times; right, frames at even arc length (constant speed).

    Raises
    ------
    ValueError
        If the keys are malformed (raised by :func:`animlib.keyframes.catmull_rom`).

    See Also
    --------
    animlib.keyframes.arc_length_reparametrize : the constant-speed frames.
    animlib.keyframes.catmull_rom : the spline.
    course/02_principles.ipynb : the chapter notebook.
    """
    times = np.array([0.0, 0.2, 1.5, 1.8, 3.0]) if times is None else times
    values = np.array([[0, 0], [1, 0.8], [2, 0.9], [3, 0], [4, 1]], dtype=float) if values is None else values
    spline = kf.catmull_rom(times, values)
    even_t = spline(np.linspace(times[0], times[-1], n_frames))
    g = kf.arc_length_reparametrize(spline, times[0], times[-1])
    even_s = g(np.linspace(0, 1, n_frames))
    fig = new_figure((10.0, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    for ax, pts, title in ((ax1, even_t, "even time steps"), (ax2, even_s, "even arc length")):
        ax.plot(*spline(np.linspace(times[0], times[-1], 300)).T, color="0.8")
        ax.plot(*pts.T, "o", ms=4)
        ax.plot(*values.T, "ks", mfc="none")
        ax.set(title=title, xlabel="x (m)", ylabel="y (m)")
    return fig


def plot_exaggeration(gains=(0.0, 0.04, 0.08, 0.16), speed=8.0, radius=0.2):
    """The same falling ball stretched with growing gains: exaggeration with a number on it, volume kept.

    Parameters
    ----------
    gains : sequence of float, optional
        Stretch per unit speed, in s/m, one panel each.
    speed : float, optional
        Falling speed of the ball, in m/s.
    radius : float, optional
        Ball radius, in m.

    Returns
    -------
    matplotlib.figure.Figure
        One stretched ball per gain, titled with det S (1: volume kept).

    See Also
    --------
    animlib.keyframes.ball_deformation : the stretch S.
    course/02_principles.ipynb : the chapter notebook.
    """
    fig = new_figure((2.2 * len(gains), 3.4))
    axes = np.atleast_1d(fig.subplots(1, len(gains)))
    for ax, gain in zip(axes, gains):
        S = kf.ball_deformation([1.0], [[0.0, 0.0, -speed]], radius, gain=gain, max_stretch=3.0)[0]
        bx, bz = _ball_outline(S, np.zeros(3), radius)
        ax.fill(bx, bz, color="tab:red", alpha=0.6)
        ax.set_aspect("equal")
        ax.set(xlim=(-0.3, 0.3), ylim=(-0.45, 0.45), title=f"gain {gain}\ndet S = {np.linalg.det(S):.3f}",
               xlabel="x (m)")
    axes[0].set_ylabel("z (m)")
    return fig


def plot_depth_of_field(focus_distance=3.0, f_numbers=(1.4, 2.8, 8.0), focal_length=0.05):
    """Thin-lens blur against distance for a few apertures: a wide aperture isolates the subject.

    Parameters
    ----------
    focus_distance : float, optional
        Distance the lens is focused at, in m.
    f_numbers : sequence of float, optional
        Apertures N (focal length / diameter), one curve each.
    focal_length : float, optional
        Focal length, in m.

    Returns
    -------
    matplotlib.figure.Figure
        Blur-circle diameter on the sensor (mm) against object distance (m), one curve per
        aperture, the focus distance dashed.

    See Also
    --------
    animlib.keyframes.circle_of_confusion : the blur plotted.
    course/02_principles.ipynb : the chapter notebook.
    """
    d = np.linspace(0.5, 15.0, 600)
    fig = new_figure((7.0, 4.0))
    ax = fig.subplots()
    for n in f_numbers:
        ax.plot(d, kf.circle_of_confusion(d, focus_distance, focal_length, n) * 1e3, label=f"f/{n}")
    ax.axvline(focus_distance, color="0.6", ls="--", label="in focus")
    ax.set(title=f"depth of field: blur of a {focal_length * 1e3:g} mm lens focused at {focus_distance:g} m",
           xlabel="object distance (m)", ylabel="blur circle on the sensor (mm)")
    ax.legend()
    return fig


def plot_balance():
    """Balance and weight: a pose stands when its centre of mass is over the support (the feet).

    Returns
    -------
    matplotlib.figure.Figure
        Two stick figures, balanced and falling, with the centre of mass, its vertical and the
        support under the feet (an illustration, heights in m).

    See Also
    --------
    course/02_principles.ipynb : the chapter notebook.
    """
    from matplotlib.patches import Circle

    fig = new_figure((8.0, 3.8))
    axes = fig.subplots(1, 2)
    poses = {
        "balanced: centre of mass over the feet": np.array([[-0.15, 0.0], [0.0, 0.9], [0.15, 0.0], [0.0, 0.9], [0.05, 1.5]]),
        "falling: centre of mass outside": np.array([[-0.15, 0.0], [0.2, 0.85], [0.15, 0.0], [0.2, 0.85], [0.55, 1.35]]),
    }
    for ax, (title, joints) in zip(axes, poses.items()):
        ax.plot(joints[[0, 1, 2]][:, 0], joints[[0, 1, 2]][:, 1], "k-", lw=3)
        ax.plot(joints[[3, 4]][:, 0], joints[[3, 4]][:, 1], "k-", lw=3)
        ax.add_patch(Circle(joints[4] + [0.0, 0.12], 0.12, fill=False, lw=3))
        com = np.array([0.45 * joints[1, 0] + 0.55 * joints[4, 0], 1.05])
        ax.plot(*com, "o", color="tab:red", ms=10, label="centre of mass")
        ax.plot([com[0], com[0]], [com[1], 0.0], ":", color="tab:red")
        ax.fill_between([-0.15, 0.15], -0.03, 0.0, color="tab:green", alpha=0.6, label="support")
        ax.set_aspect("equal")
        ax.set(title=title, xlim=(-0.6, 0.9), ylim=(-0.1, 1.9), xlabel="x (m)", ylabel="height (m)")
        ax.legend(fontsize=7, loc="upper left")
    return fig
