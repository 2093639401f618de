"""Pictures and animations of the image-morphing chapter (``course/04_image_morphing.ipynb``).

All the maths comes from :mod:`animlib.morphing` and :mod:`animlib.latent`; this
module only draws. ``plot_*`` return a :class:`matplotlib.figure.Figure` not
registered with ``pyplot``; ``animate_*`` return a ``FuncAnimation`` (show it with
``IPython.display.HTML(anim.to_jshtml())``); ``*_widget`` return ipywidgets boxes.
"""

from __future__ import annotations

import numpy as np
from matplotlib import animation

from animlib.viz._common import figure_to_png, new_figure

__all__ = [
    "show_image",
    "draw_lines",
    "draw_mesh",
    "plot_images",
    "plot_digits",
    "plot_curves",
    "animate_frames",
    "morph_widget",
]


def show_image(ax, image, title=None):
    """Show an image (grey or RGB, values in [0, 1]) with pixel axes."""
    image = np.clip(np.asarray(image, float), 0.0, 1.0)
    ax.imshow(image, cmap="gray" if image.ndim == 2 else None, vmin=0.0, vmax=1.0)
    if title:
        ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (pixels)", fontsize=7)
    ax.set_ylabel("y (pixels)", fontsize=7)
    ax.tick_params(labelsize=6)


def draw_lines(ax, lines, color="yellow"):
    """Directed feature lines (K, 2, 2): a segment from P with an arrow head at Q."""
    for k, (p, q) in enumerate(np.asarray(lines, float)):
        ax.annotate("", xy=q, xytext=p, arrowprops={"arrowstyle": "->", "color": color, "lw": 1.5})
        ax.text(*p, str(k), color=color, fontsize=7)


def draw_mesh(ax, mesh, color="cyan"):
    """A control mesh (R + 1, C + 1, 2) as its grid lines."""
    mesh = np.asarray(mesh, float)
    for row in mesh:
        ax.plot(row[:, 0], row[:, 1], color=color, lw=0.8)
    for col in mesh.transpose(1, 0, 2):
        ax.plot(col[:, 0], col[:, 1], color=color, lw=0.8)


def plot_images(images, titles, *, lines=None, meshes=None, ncols=None, size=2.6, suptitle=None):
    """A row (or grid) of images with optional feature lines or meshes drawn on each."""
    n = len(images)
    ncols = ncols or n
    nrows = int(np.ceil(n / ncols))
    fig = new_figure((size * ncols, size * nrows + (0.3 if suptitle else 0)))
    axes = np.atleast_1d(fig.subplots(nrows, ncols)).ravel()
    for k, ax in enumerate(axes):
        if k >= n:
            ax.set_axis_off()
            continue
        show_image(ax, images[k], titles[k])
        if lines is not None and lines[k] is not None:
            draw_lines(ax, lines[k])
        if meshes is not None and meshes[k] is not None:
            draw_mesh(ax, meshes[k])
    if suptitle:
        fig.suptitle(suptitle)
    return fig


def plot_digits(images, titles=None, *, ncols=None, size=1.1, suptitle=None):
    """8x8 digits ``(n, 64)`` in [0, 1] in a grid (dark ink on white)."""
    images = np.asarray(images, float).reshape(-1, 8, 8)
    n = images.shape[0]
    ncols = ncols or n
    nrows = int(np.ceil(n / ncols))
    fig = new_figure((size * ncols, size * nrows + (0.4 if suptitle else 0.1)))
    axes = np.atleast_1d(fig.subplots(nrows, ncols)).ravel()
    for k, ax in enumerate(axes):
        ax.set_axis_off()
        if k < n:
            ax.imshow(1.0 - np.clip(images[k], 0, 1), cmap="gray", vmin=0, vmax=1)
            if titles is not None:
                ax.set_title(titles[k], fontsize=7)
    if suptitle:
        fig.suptitle(suptitle, fontsize=9)
    return fig


def plot_curves(x, curves, *, xlabel, ylabel, title, figsize=(6.0, 3.4)):
    """Several labelled curves ``{label: y}`` against ``x``."""
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    for label, y in curves.items():
        ax.plot(x, y, marker="o", ms=3, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    return fig


def animate_frames(frames, *, title="", interval=120, size=3.0):
    """A small animation of images ``(T, H, W[, 3])`` (a morph sequence)."""
    frames = np.clip(np.asarray(frames, float), 0.0, 1.0)
    fig = new_figure((size, size))
    ax = fig.add_subplot()
    ax.set_axis_off()
    artist = ax.imshow(frames[0], cmap="gray" if frames.ndim == 3 else None, vmin=0, vmax=1)
    ax.set_title(title, fontsize=9)

    def update(k):
        artist.set_data(frames[k])
        return (artist,)

    return animation.FuncAnimation(fig, update, frames=len(frames), interval=interval, blit=True)


def morph_widget(make_frame, *, t=0.5, titles=("morph", "cross-dissolve"), dissolve=None):
    """A t slider showing ``make_frame(t)`` (and, optionally, ``dissolve(t)`` beside it)."""
    import ipywidgets as widgets

    image = widgets.Image(format="png")
    slider = widgets.FloatSlider(value=t, min=0.0, max=1.0, step=0.05, description="t")

    def render(change=None):
        shown = [make_frame(slider.value)] + ([dissolve(slider.value)] if dissolve else [])
        fig = plot_images(shown, [f"{name}, t = {slider.value:.2f}" for name in titles[: len(shown)]], size=3.2)
        image.value = figure_to_png(fig)

    slider.observe(render, names="value")
    render()
    return widgets.VBox([slider, image])
