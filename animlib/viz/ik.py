"""Pictures, animations and the drag-the-target widget of the IK chapter (course/11_ik.ipynb).

All the maths comes from :mod:`animlib.ik` and :mod:`animlib.skeleton`
(z-up, metres, radians; degrees only in labels); this module only draws.
``plot_*`` return a :class:`matplotlib.figure.Figure` not registered with
pyplot (end a cell with it to show it once); ``animate_*`` return a
:class:`matplotlib.animation.FuncAnimation` (show it with
``IPython.display.HTML(anim.to_jshtml())``).
"""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np
from matplotlib import animation

from animlib import ik
from animlib import skeleton as sk
from animlib._validation import check_array
from animlib.viz._common import figure_to_png, new_figure

__all__ = [
    "METHOD_COLORS",
    "draw_chain",
    "plot_chain",
    "plot_solver_iterations",
    "plot_convergence",
    "plot_singularity_steps",
    "plot_follow_path",
    "plot_skeleton_frames",
    "animate_clip",
    "comparison_markdown",
    "IKWidget",
    "ik_widget",
]

METHOD_COLORS = {
    "jacobian_inverse": "#8c564b", "pseudo_inverse": "#d62728", "transpose": "#9467bd",
    "dls": "#1f77b4", "sdls": "#17becf", "ccd": "#2ca02c", "fabrik": "#ff7f0e",
    "optimisation": "#7f7f7f",
}


def draw_chain(ax, chain, angles, *, color="#1f77b4", alpha=1.0, linewidth=2.5, joints=True,
               label=None):
    """Draw a chain's bones in the x-y plane (top view) and return its end position.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The 2D axes to draw on (x-y plane, m).
    chain : animlib.ik.Chain
        A planar chain (joint axes along z, bones in the x-y plane), lengths in m.
    angles : array_like, shape (n_joints,)
        Joint angles, in rad.
    color : str, optional
        Colour of the bones.
    alpha : float, optional
        Opacity in [0, 1].
    linewidth : float, optional
        Bone line width, in points.
    joints : bool, optional
        Mark the joints with dots.
    label : str, optional
        Legend label.

    Returns
    -------
    ndarray, shape (3,)
        The end-effector position p_e, in m.

    See Also
    --------
    animlib.ik.chain_forward_kinematics : the joint positions drawn.
    course/11_ik.ipynb : the chapter notebook.
    """
    positions = ik.chain_forward_kinematics(chain, angles)[0]
    ax.plot(positions[:, 0], positions[:, 1], "-", color=color, alpha=alpha,
            linewidth=linewidth, label=label, solid_capstyle="round")
    if joints:
        ax.plot(positions[:-1, 0], positions[:-1, 1], "o", color=color, alpha=alpha,
                markersize=4)
    return positions[-1]


def _style_plane(ax, limit, title):
    ax.set_xlim(-limit, limit)
    ax.set_ylim(-limit, limit)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)


def plot_chain(chain, angles, target=None, title="Forward kinematics of a planar chain"):
    """A chain at ``angles`` (top view), its joints, end effector and an optional target.

    Parameters
    ----------
    chain : animlib.ik.Chain
        A planar chain (joint axes along z, bones in the x-y plane), lengths in m.
    angles : array_like, shape (n_joints,)
        Joint angles, in rad.
    target : array_like, shape (2,) or (3,), optional
        Target p_g in m, drawn as a red star (its x and y).
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
        Top view of the chain, a black square at the end effector, axes in m.

    See Also
    --------
    animlib.ik.chain_forward_kinematics : the positions drawn.
    animlib.ik.serial_chain : build a chain.
    course/11_ik.ipynb : the chapter notebook.
    """
    fig = new_figure((4.6, 4.6), 90)
    ax = fig.add_subplot()
    end = draw_chain(ax, chain, angles, label="chain")
    ax.plot(*end[:2], "s", color="k", label="end effector $p_e$")
    if target is not None:
        ax.plot(target[0], target[1], "*", color="#d62728", markersize=14, label="target $p_g$")
    _style_plane(ax, 1.1 * chain.length, title)
    ax.legend(fontsize=8, loc="lower left")
    return fig


def plot_solver_iterations(chain, target, methods=("pseudo_inverse", "dls", "ccd", "fabrik"),
                           angles0=None, iterations=6):
    """One panel per method: the first ``iterations`` iterates, fading from start to last.

    Parameters
    ----------
    chain : animlib.ik.Chain
        A planar chain (joint axes along z, bones in the x-y plane), lengths in m.
    target : array_like, shape (3,)
        Target position, in m.
    methods : sequence of str, optional
        Names from :data:`animlib.ik.METHODS`, one panel each.
    angles0 : array_like, shape (n_joints,), optional
        Start angles in rad (zeros if None).
    iterations : int, optional
        Iterations recorded per solver.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per method: the iterates fading from light (start) to dark (last), titled with
        the iteration count and final error (m).

    Raises
    ------
    ValueError
        If ``target`` does not have shape (3,) or is not finite, or a method name is unknown
        (raised by :func:`animlib.ik.solve`).

    See Also
    --------
    animlib.ik.solve : the solves drawn.
    course/11_ik.ipynb : the chapter notebook.
    """
    target = check_array(target, "target", shape=(3,))
    fig = new_figure((3.0 * len(methods), 3.3), 80)
    for k, method in enumerate(methods):
        ax = fig.add_subplot(1, len(methods), k + 1)
        result = ik.solve(chain, target, angles0=angles0, method=method, record=True,
                          max_iterations=iterations, warn=False)
        history = result.history
        for i, angles in enumerate(history):
            draw_chain(ax, chain, angles, color=METHOD_COLORS[method],
                       alpha=0.15 + 0.85 * i / max(len(history) - 1, 1), linewidth=1.8,
                       joints=i == len(history) - 1)
        ax.plot(target[0], target[1], "*", color="k", markersize=12)
        _style_plane(ax, 1.1 * chain.length,
                     f"{method}: {len(history) - 1} it., error {result.error:.1e} m")
    fig.suptitle("Iterates of each solver from the same start (light: early, dark: late)",
                 fontsize=11)
    return fig


def plot_convergence(chain, targets, methods=ik.METHODS, angles0=None, max_iterations=60):
    """Median position error against iteration, each method, over ``targets`` (semilog).

    Parameters
    ----------
    chain : animlib.ik.Chain
        A planar chain (joint axes along z, bones in the x-y plane), lengths in m.
    targets : array_like, shape (k, 3)
        Targets in m.
    methods : sequence of str, optional
        Names from :data:`animlib.ik.METHODS` (``jacobian_inverse`` is skipped unless the chain
        has 3 joints).
    angles0 : array_like, shape (n_joints,), optional
        Start angles in rad (zeros if None).
    max_iterations : int, optional
        Iterations per solve.

    Returns
    -------
    matplotlib.figure.Figure
        Semilog plot of the median over targets of the best position error so far (m) against
        iteration, one line per method, a dotted line at 1e-6 m.

    Raises
    ------
    ValueError
        If ``targets`` does not have shape (k, 3) or is not finite, or a method name is unknown.

    See Also
    --------
    animlib.ik.solve : the solves measured.
    animlib.ik.compare_methods : the full comparison.
    course/11_ik.ipynb : the chapter notebook.
    """
    targets = check_array(targets, "targets", shape=(None, 3))
    fig = new_figure((6.4, 4.0), 90)
    ax = fig.add_subplot()
    for method in methods:
        if method == "jacobian_inverse" and chain.n_joints != 3:
            continue
        curves = []
        for target in targets:
            result = ik.solve(chain, target, angles0=angles0, method=method, record=True,
                              max_iterations=max_iterations, warn=False, tolerance=1e-12)
            ends = ik.chain_forward_kinematics(chain, result.history)[0][:, -1]
            errors = np.linalg.norm(ends - target, axis=1)
            padded = np.full(max_iterations + 1, errors[-1])
            padded[:errors.size] = errors
            curves.append(np.minimum.accumulate(padded))
        ax.semilogy(np.median(curves, axis=0), color=METHOD_COLORS[method], label=method)
    ax.axhline(1e-6, color="k", linestyle=":", linewidth=1, label="1e-6 m")
    ax.set_xlabel("iteration (sweep for CCD, pass for FABRIK)")
    ax.set_ylabel("median best position error [m]")
    ax.set_title(f"Convergence on {len(targets)} targets, {chain.n_joints}-joint chain")
    ax.legend(fontsize=8, ncol=2)
    ax.grid(alpha=0.3, which="both")
    return fig


def plot_singularity_steps(bends=None, damping=0.05):
    """|Δθ| of one pseudo-inverse and one DLS step as a 2-link arm approaches full stretch.

    Parameters
    ----------
    bends : array_like, shape (k,), optional
        Elbow angles theta_2 in rad, > 0 (0 is the singular stretched arm);
        ``np.logspace(-6, -0.5, 40)`` if None.
    damping : float, optional
        Damping lambda of DLS, in m.

    Returns
    -------
    matplotlib.figure.Figure
        Log-log plot of the joint step |delta theta| (rad) of the pseudo-inverse and of DLS
        against the bend of a 2 x 0.5 m arm, with DLS's bound |e| / (2 lambda).

    See Also
    --------
    animlib.ik.pseudo_inverse_step : the step that blows up.
    animlib.ik.dls_step : the damped step.
    course/11_ik.ipynb : the chapter notebook.
    """
    bends = np.logspace(-6, -0.5, 40) if bends is None else bends
    chain = ik.serial_chain(np.tile([0.0, 0.0, 1.0], (2, 1)), [[0, 0, 0], [0.5, 0, 0], [0.5, 0, 0]])
    error = np.array([0.01, 0.0, 0.0])  # 1 cm further along the arm
    pinv, dls, sigma = [], [], []
    for bend in bends:
        jac = ik.jacobian(chain, [0.0, bend])[:3]
        sigma.append(np.linalg.svd(jac, compute_uv=False)[1])
        pinv.append(np.linalg.norm(ik.pseudo_inverse_step(jac, error, cutoff=1e-12)))
        dls.append(np.linalg.norm(ik.dls_step(jac, error, damping)))
    fig = new_figure((6.0, 3.8), 90)
    ax = fig.add_subplot()
    ax.loglog(bends, pinv, color=METHOD_COLORS["pseudo_inverse"], label="pseudo-inverse $J^+e$")
    ax.loglog(bends, dls, color=METHOD_COLORS["dls"], label=f"DLS, λ = {damping} m")
    ax.axhline(np.linalg.norm(error) / (2 * damping), color=METHOD_COLORS["dls"], linestyle=":",
               label="DLS bound |e|/(2λ)")
    ax.set_xlabel("elbow bend θ₂ [rad] (0 = fully stretched, singular)")
    ax.set_ylabel("joint step |Δθ| [rad]")
    ax.set_title("One step towards a target 1 cm beyond the stretched arm")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    return fig


def plot_follow_path(chain, path, angles0, dt, gains=(0.0, 1.0)):
    """Open- and closed-loop tracking of a path by the incremental scheme, one panel per gain.

    Parameters
    ----------
    chain : animlib.ik.Chain
        A planar chain (joint axes along z, bones in the x-y plane), lengths in m.
    path : array_like, shape (f, 3)
        Desired end-effector positions, one per frame, in m.
    angles0 : array_like, shape (n_joints,)
        Start angles in rad (should put the end effector on ``path[0]``).
    dt : float
        Time between path samples, in s.
    gains : sequence of float, optional
        Feedback gains, one panel each (0 is open loop), in 1/s.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per gain: a few poses, the desired path dashed and the end effector's path in
        red, titled with the largest drift (mm).

    Raises
    ------
    ValueError
        If ``path`` does not have shape (f, 3) or is not finite, or an argument of
        :func:`animlib.ik.follow_path` is out of range.

    See Also
    --------
    animlib.ik.follow_path : the tracking drawn.
    course/11_ik.ipynb : the chapter notebook.
    """
    path = check_array(path, "path", shape=(None, 3))
    fig = new_figure((4.0 * len(gains), 3.6), 85)
    for k, gain in enumerate(gains):
        ax = fig.add_subplot(1, len(gains), k + 1)
        angles = ik.follow_path(chain, path, angles0, dt=dt, gain=gain)
        for pose in angles[::max(len(angles) // 6, 1)]:
            draw_chain(ax, chain, pose, color="#1f77b4", alpha=0.35, linewidth=1.5, joints=False)
        ends = ik.chain_forward_kinematics(chain, angles)[0][:, -1]
        ax.plot(path[:, 0], path[:, 1], "k--", label="desired path")
        ax.plot(ends[:, 0], ends[:, 1], color="#d62728", label="end effector")
        drift = np.linalg.norm(ends - path, axis=1).max()
        kind = "open loop" if gain == 0 else f"closed loop (gain {gain:g})"
        _style_plane(ax, 1.05 * chain.length, f"{kind}: max drift {drift * 1e3:.1f} mm")
        ax.legend(fontsize=8, loc="lower left")
    return fig


def _bones(skeleton):
    return [(int(p), j) for j, p in enumerate(skeleton.parents) if p >= 0]


def plot_skeleton_frames(clip, frames=6, title=None):
    """Side view (x-z) of a clip's skeleton at ``frames`` evenly spaced frames.

    Parameters
    ----------
    clip : animlib.skeleton.Clip
        The motion (z up, m).
    frames : int, optional
        Number of evenly spaced frames drawn.
    title : str, optional
        Axes title (the clip's name and frame count if None).

    Returns
    -------
    matplotlib.figure.Figure
        Side view (x forward, z up, m) of the skeleton at each picked frame, one colour per
        frame, labelled with its time (s).

    See Also
    --------
    animlib.skeleton.clip_forward_kinematics : the joint positions drawn.
    animate_clip : the clip as an animation.
    course/11_ik.ipynb : the chapter notebook.
    """
    _, positions = sk.clip_forward_kinematics(clip)
    picks = np.linspace(0, clip.n_frames - 1, frames).round().astype(int)
    fig = new_figure((8.0, 3.4), 80)
    ax = fig.add_subplot()
    colors = [f"C{i}" for i in range(frames)]
    for color, f in zip(colors, picks):
        for p, j in _bones(clip.skeleton):
            ax.plot(positions[f, [p, j], 0], positions[f, [p, j], 2], color=color, linewidth=2)
        ax.text(positions[f, 0, 0], -0.12, f"{f * clip.frame_time:.2f} s", color=color,
                ha="center", fontsize=8)
    ax.axhline(0.0, color="k", linewidth=0.8)
    ax.set_aspect("equal")
    ax.set_ylim(-0.2, 2.0)
    ax.set_xlabel("x [m] (forward)")
    ax.set_ylabel("z [m] (up)")
    ax.set_title(title or f"Clip '{clip.name}' ({clip.n_frames} frames, side view)")
    return fig


def animate_clip(clip, step=1, dpi=60):
    """A side-view stick-figure animation of a clip (small: for ``to_jshtml``).

    Parameters
    ----------
    clip : animlib.skeleton.Clip
        The motion (z up, m).
    step : int, optional
        Show every ``step``-th frame (played at the clip's real speed).
    dpi : float, optional
        Resolution of the frames.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Side-view stick figure, one frame per ``step`` frames of the clip. Show it with
        ``to_jshtml()``.

    See Also
    --------
    animlib.skeleton.clip_forward_kinematics : the joint positions.
    plot_skeleton_frames : still frames.
    course/11_ik.ipynb : the chapter notebook.
    """
    _, positions = sk.clip_forward_kinematics(clip)
    fig = new_figure((4.5, 3.2), dpi)
    ax = fig.add_subplot()
    lines = [ax.plot([], [], color="#1f77b4", linewidth=2)[0] for _ in _bones(clip.skeleton)]
    ax.axhline(0.0, color="k", linewidth=0.8)
    low, high = positions[..., 0].min() - 0.3, positions[..., 0].max() + 0.3
    ax.set_xlim(low, high)
    ax.set_ylim(-0.1, 2.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"Clip '{clip.name}'")
    bones = _bones(clip.skeleton)

    def update(f):
        for line, (p, j) in zip(lines, bones):
            line.set_data(positions[f, [p, j], 0], positions[f, [p, j], 2])
        return lines

    return animation.FuncAnimation(fig, update, frames=range(0, clip.n_frames, step),
                                   interval=1000 * clip.frame_time * step, blit=True)


def comparison_markdown(rows):
    """A Markdown table of :func:`animlib.ik.compare_methods` rows.

    Parameters
    ----------
    rows : sequence of dict
        Rows of :func:`animlib.ik.compare_methods`.

    Returns
    -------
    str
        A Markdown table, one line per row: joints, method, success rate (%), iterations, ms per
        solve, median and largest error (m), unreachable gap (m), NaN and exception counts (show
        it with ``IPython.display.Markdown``).

    See Also
    --------
    animlib.ik.compare_methods : the rows.
    course/11_ik.ipynb : the chapter notebook.
    """
    lines = ["| joints | method | success | iterations | ms / solve | median error (m) | "
             "max error (m) | unreachable gap (m) | NaN | exceptions |",
             "|---:|:---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['joints']} | {r['method']} | {100 * r['success']:.1f} % | "
                     f"{r['iterations']:.0f} | {r['time_ms']:.2f} | {r['error_median']:.1e} | "
                     f"{r['error_max']:.1e} | {r['unreachable_gap']:.2e} | {r['nan']} | "
                     f"{r['exceptions']} |")
    return "\n".join(lines)


class IKWidget(widgets.VBox):
    """Drag a target with two sliders and watch a solver, iteration by iteration.

    Parameters
    ----------
    chain : animlib.ik.Chain
        A planar chain (joint axes along z, bones in the x-y plane), lengths in m.
    angles0 : array_like, shape (n_joints,), optional
        Start angles of every solve, in rad (zeros if None).
    target : tuple of 2 float, optional
        Initial target (x, y), in m.
    method : str, optional
        Initial solver, a name from :data:`animlib.ik.METHODS`.
    max_iterations : int, optional
        Iterations of each solve (and the range of the iteration slider).
    figsize : tuple of float, optional
        Size of the drawn figure, in inches.
    dpi : float, optional
        Resolution of the drawn figure.

    Attributes
    ----------
    target_x, target_y : ipywidgets.FloatSlider
        The target in metres (the chain is planar, in the x-y plane).
    method : ipywidgets.Dropdown
        One of ``animlib.ik.METHODS`` that works for the chain.
    iteration : ipywidgets.IntSlider
        Which iterate to show (the solve restarts from ``angles0`` on every change).
    image : ipywidgets.Image
    readout : ipywidgets.HTML
        Error, iterations and status of the solve.
    result : animlib.ik.IKResult
        The last solve.

    See Also
    --------
    animlib.ik.solve : the solve on every change.
    ik_widget : the default arm.
    course/11_ik.ipynb : the chapter notebook.
    """

    def __init__(self, chain, angles0=None, target=(0.5, 0.4), method="dls", *,
                 max_iterations=30, figsize=(4.4, 4.4), dpi=80):
        self.chain = chain
        self.angles0 = np.zeros(chain.n_joints) if angles0 is None else np.asarray(angles0, float)
        reach = 1.2 * chain.length
        options = [m for m in ik.METHODS if m != "jacobian_inverse" or chain.n_joints == 3]
        style = {"description_width": "80px"}
        layout = widgets.Layout(width="330px")
        self.target_x = widgets.FloatSlider(value=target[0], min=-reach, max=reach, step=0.01,
                                            description="target x [m]", style=style, layout=layout)
        self.target_y = widgets.FloatSlider(value=target[1], min=-reach, max=reach, step=0.01,
                                            description="target y [m]", style=style, layout=layout)
        self.method = widgets.Dropdown(options=options, value=method, description="method",
                                       style=style, layout=layout)
        self.iteration = widgets.IntSlider(value=max_iterations, min=0, max=max_iterations,
                                           description="iteration", style=style, layout=layout)
        self.image = widgets.Image(format="png",
                                   layout=widgets.Layout(width=f"{int(figsize[0] * dpi)}px"))
        self.readout = widgets.HTML(layout=layout)
        self._figsize, self._dpi = figsize, dpi
        self.max_iterations = max_iterations
        controls = widgets.VBox([widgets.HTML("<b>Drag the target</b>"), self.target_x,
                                 self.target_y, self.method, self.iteration, self.readout])
        super().__init__([widgets.HBox([self.image, controls])])
        self.add_class("animlib-ik")
        for control in (self.target_x, self.target_y, self.method, self.iteration):
            control.observe(lambda _: self.render(), names="value")
        self.render()

    @property
    def target(self):
        """The target position (x, y, 0) in metres."""
        return np.array([self.target_x.value, self.target_y.value, 0.0])

    def render(self):
        """Solve from ``angles0`` and redraw the chosen iterate."""
        target = self.target
        self.result = ik.solve(self.chain, target, angles0=self.angles0, method=self.method.value,
                               record=True, max_iterations=self.max_iterations, warn=False)
        history = self.result.history
        shown = min(self.iteration.value, len(history) - 1)
        fig = new_figure(self._figsize, self._dpi)
        ax = fig.add_subplot()
        draw_chain(ax, self.chain, self.angles0, color="#bbbbbb", linewidth=1.5, joints=False,
                   label="start")
        end = draw_chain(ax, self.chain, history[shown], color=METHOD_COLORS[self.method.value],
                         label=f"iterate {shown}")
        ax.plot(target[0], target[1], "*", color="k", markersize=13, label="target")
        reach = np.linspace(0, 2 * np.pi, 200)
        base = self.chain.offsets[0]
        ax.plot(base[0] + self.chain.length * np.cos(reach),
                base[1] + self.chain.length * np.sin(reach), ":", color="k", linewidth=0.8,
                label="reach")
        _style_plane(ax, 1.25 * self.chain.length, f"{self.method.value}")
        ax.legend(fontsize=7, loc="lower left")
        self.image.value = figure_to_png(fig)
        error = np.linalg.norm(end - target)
        self.readout.value = (f"iterate {shown}: error {error:.2e} m<br>solve: "
                              f"{self.result.iterations} iterations, {self.result.status}, "
                              f"best error {self.result.error:.2e} m")


def ik_widget(chain=None, **kwargs):
    """The drag-the-target widget on ``chain`` (default: a planar 4-joint arm of 1 m).

    Parameters
    ----------
    chain : animlib.ik.Chain, optional
        A planar chain; if None, a 4-joint arm of bones 0.35, 0.3, 0.2, 0.15 m starting at
        angles 0.4 rad.
    **kwargs
        Passed to :class:`IKWidget`.

    Returns
    -------
    IKWidget
        The widget (a ``VBox``), already drawn once.

    See Also
    --------
    IKWidget : the widget and its attributes.
    course/11_ik.ipynb : the chapter notebook.

    Examples
    --------
    >>> w = ik_widget()
    >>> w.target_x.value = 0.2
    >>> "error" in w.readout.value
    True
    """
    if chain is None:
        chain = ik.serial_chain(np.tile([0.0, 0.0, 1.0], (4, 1)),
                                [[0, 0, 0], [0.35, 0, 0], [0.3, 0, 0], [0.2, 0, 0], [0.15, 0, 0]])
        kwargs.setdefault("angles0", [0.4, 0.4, 0.4, 0.4])
    return IKWidget(chain, **kwargs)
