"""Pictures and animations of chapter 1 (frames, frame rates, aliasing, the uncanny valley, video tokens).

The maths is in :mod:`animlib.intro`; these functions only draw it.
"""

from __future__ import annotations

import numpy as np

from animlib import intro
from animlib.viz._common import new_figure

__all__ = [
    "plot_frame_rates",
    "plot_wagon_wheel",
    "animate_wagon_wheel",
    "plot_uncanny_valley",
    "plot_video_tokens",
]


def plot_frame_rates(rates=(4, 12, 24, 60), duration=1.0, frequency=1.5):
    """The same motion (a swinging pendulum angle) sampled at different frame rates.

    Parameters
    ----------
    rates : sequence of float, optional
        Frame rates to sample at, in frames per second.
    duration : float, optional
        Length of the motion shown, in s.
    frequency : float, optional
        Frequency of the swing sin(2 pi f t), in Hz.

    Returns
    -------
    matplotlib.figure.Figure
        The continuous angle (rad) against time (s) in grey and, per rate, the sampled frames
        drawn as steps (each held until the next).

    See Also
    --------
    animlib.intro.sample_rotation : sampling a motion at a frame rate.
    course/01_introduction.ipynb : the chapter notebook.
    """
    fig = new_figure((10.0, 3.6))
    ax = fig.subplots()
    t = np.linspace(0, duration, 1000)
    ax.plot(t, np.sin(2 * np.pi * frequency * t), color="0.75", lw=3, label="the motion")
    for fps in rates:
        frames = np.arange(int(duration * fps) + 1) / fps
        ax.step(frames, np.sin(2 * np.pi * frequency * frames), where="post", label=f"{fps} frames/s")
    ax.set(title="one motion, shown at different frame rates (each frame held until the next)",
           xlabel="time (s)", ylabel="angle (rad)")
    ax.legend(fontsize=8, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.15))
    return fig


def plot_wagon_wheel(fps=24.0, n_spokes=8, max_turns_per_second=8.0):
    """True against apparent rotation speed of an ``n_spokes``-spoke wheel filmed at ``fps``.

    Parameters
    ----------
    fps : float, optional
        Frame rate of the camera, in frames per second.
    n_spokes : int, optional
        Number of identical spokes (the picture repeats every 2 pi / n rad).
    max_turns_per_second : float, optional
        Largest true speed on the x axis, in turns per second.

    Returns
    -------
    matplotlib.figure.Figure
        Apparent against true speed (turns/s), the diagonal of the true speed and a dashed line
        at the Nyquist speed fps / (2 n).

    See Also
    --------
    animlib.intro.apparent_angular_velocity : the apparent speed plotted.
    animate_wagon_wheel : the effect as a film.
    course/01_introduction.ipynb : the chapter notebook.
    """
    omega = np.linspace(0, 2 * np.pi * max_turns_per_second, 2000)
    apparent = intro.apparent_angular_velocity(omega, fps, n_spokes)
    fig = new_figure((7.0, 4.0))
    ax = fig.subplots()
    ax.plot(omega / (2 * np.pi), omega / (2 * np.pi), color="0.7", label="true speed")
    ax.plot(omega / (2 * np.pi), apparent / (2 * np.pi), ".", ms=2, label="seen on film")
    nyquist = fps / (2 * n_spokes)
    ax.axvline(nyquist, color="tab:red", ls="--", label=f"f/(2n) = {nyquist:g} turn/s")
    ax.set(title=f"wagon-wheel effect: {n_spokes} spokes at {fps:g} frames/s",
           xlabel="true speed (turns/s)", ylabel="apparent speed (turns/s)")
    ax.legend(fontsize=8)
    return fig


def _spokes(ax, angle, n_spokes, colour):
    lines = []
    for k in range(n_spokes):
        a = angle + 2 * np.pi * k / n_spokes
        (line,) = ax.plot([0, np.cos(a)], [0, np.sin(a)], color="tab:red" if k == 0 and colour else "k", lw=2)
        lines.append(line)
    return lines


def animate_wagon_wheel(turns_per_second=2.9, fps=24.0, n_spokes=8, duration=1.0, mark_one_spoke=True):
    """Animation of a wheel filmed at ``fps``: near ``fps / n`` turns per second it seems to crawl backwards.

    Parameters
    ----------
    turns_per_second : float, optional
        True speed of the wheel, in turns per second.
    fps : float, optional
        Frame rate of the film (and of the animation), in frames per second.
    n_spokes : int, optional
        Number of spokes.
    duration : float, optional
        Length of the film, in s.
    mark_one_spoke : bool, optional
        Draw the first spoke red, so the true motion can be followed.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        One frame per sample of the wheel, played at ``fps``. Show it with ``to_jshtml()``.

    See Also
    --------
    animlib.intro.sample_rotation : the sampled angles.
    plot_wagon_wheel : true against apparent speed.
    course/01_introduction.ipynb : the chapter notebook.
    """
    from matplotlib.animation import FuncAnimation
    from matplotlib.patches import Circle

    _, angles = intro.sample_rotation(2 * np.pi * turns_per_second, duration, fps)
    fig = new_figure((3.2, 3.2), dpi=72)
    ax = fig.subplots()
    ax.set(xlim=(-1.1, 1.1), ylim=(-1.1, 1.1), title=f"{turns_per_second} turn/s at {fps:g} fps")
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.add_patch(Circle((0, 0), 1.0, fill=False, lw=2))
    lines = _spokes(ax, angles[0], n_spokes, mark_one_spoke)

    def update(i):
        for k, line in enumerate(lines):
            a = angles[i] + 2 * np.pi * k / n_spokes
            line.set_data([0, np.cos(a)], [0, np.sin(a)])
        return lines

    return FuncAnimation(fig, update, frames=len(angles), interval=1000 / fps, blit=False)


def plot_uncanny_valley():
    """Mori's uncanny valley (恐怖谷), sketched: a QUALITATIVE curve, not data.

    Returns
    -------
    matplotlib.figure.Figure
        A hand-drawn curve of affinity against human likeness with four labelled examples and no
        ticks: it is an illustration, not measured data.

    See Also
    --------
    course/01_introduction.ipynb : the chapter notebook.
    """
    x = np.linspace(0, 1, 400)
    # a hand-made smooth sketch: rise, sharp dip near 0.85, recovery at 1
    y = 0.9 * x - 1.6 * np.exp(-((x - 0.86) / 0.05) ** 2) + 0.4 * np.exp(-((x - 1.0) / 0.04) ** 2)
    fig = new_figure((7.0, 4.0))
    ax = fig.subplots()
    ax.plot(x, y, lw=2)
    ax.axhline(0, color="0.6", lw=1)
    for xi, label in ((0.25, "industrial robot"), (0.6, "cartoon character"), (0.86, "near-human CG face,\ncorpse, zombie"),
                      (1.0, "healthy person")):
        yi = np.interp(xi, x, y)
        ax.annotate(label, (xi, yi), (xi - 0.18, yi + 0.35) if xi != 0.86 else (0.45, yi + 0.3), fontsize=8,
                    arrowprops={"arrowstyle": "->", "color": "0.4"})
    ax.set(title="the uncanny valley (Mori 1970): a qualitative sketch, no measured data",
           xlabel="human likeness (qualitative)", ylabel="affinity / familiarity (qualitative)",
           xticks=[], yticks=[])
    ax.text(0.90, -1.1, "the valley", color="tab:red")
    return fig


def plot_video_tokens(video, model, latent, patch=(2, 2, 2), frames=(0, 1, 2, 3)):
    """Frames of a video, its PCA reconstruction, the latent grid and the space-time patch grid.

    Parameters
    ----------
    video : array_like, shape (T, H, W)
        Grey-level frames with values in [0, 1].
    model : animlib.intro.PatchPCA
        The patch PCA that encoded ``video``.
    latent : ndarray, shape (T, H/p, W/p, c)
        The latent grid, from :func:`animlib.intro.encode_video`.
    patch : tuple of 3 int, optional
        Space-time patch size (frames, rows, columns) of the tokens drawn as a grid.
    frames : sequence of int, optional
        Frames shown, one column each.

    Returns
    -------
    matplotlib.figure.Figure
        Three rows per frame: the pixels, the PCA reconstruction, and latent channel 0 with the
        token grid in white.

    See Also
    --------
    animlib.intro.encode_video : the latent grid.
    animlib.intro.decode_video : the reconstruction.
    animlib.intro.spacetime_tokens : the tokens.
    course/01_introduction.ipynb : the chapter notebook.
    """
    decoded = intro.decode_video(latent, model)
    pt, ph, pw = patch
    fig = new_figure((2.2 * len(frames), 7.0))
    axes = fig.subplots(3, len(frames))
    for col, f in enumerate(frames):
        axes[0, col].imshow(video[f], cmap="gray", vmin=0, vmax=1)
        axes[0, col].set_title(f"frame {f}")
        axes[1, col].imshow(decoded[f], cmap="gray", vmin=0, vmax=1)
        axes[1, col].set_title(f"PCA decoded, {model.components.shape[0]} ch")
        lat = latent[f, :, :, 0]
        axes[2, col].imshow(lat, cmap="viridis")
        for r in range(0, lat.shape[0] + 1, ph):
            axes[2, col].axhline(r - 0.5, color="w", lw=1)
        for c in range(0, lat.shape[1] + 1, pw):
            axes[2, col].axvline(c - 0.5, color="w", lw=1)
        axes[2, col].set_title(f"latent ch 0; token t={f // pt}")
        for row in range(3):
            axes[row, col].set_xticks([])
            axes[row, col].set_yticks([])
    axes[0, 0].set_ylabel("pixels")
    axes[1, 0].set_ylabel("reconstruction")
    axes[2, 0].set_ylabel("latent + patches")
    return fig
