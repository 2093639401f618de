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
    """Show an image (grey or RGB, values in [0, 1]) with pixel axes.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    image : array_like, shape (H, W) or (H, W, 3)
        Grey or RGB image, values in [0, 1] (clipped to it).
    title : str, optional
        Axes title.

    Returns
    -------
    None
        Draws on ``ax``, with axes labelled in pixels (y pointing down).

    See Also
    --------
    plot_images : a row of images.
    course/04_image_morphing.ipynb : the chapter notebook.
    """
    image = np.clip(np.asarray(image, float), 0.0, 1.0)
    ax.imshow(image, cmap="gray" if image.ndim == 2 else None, vmin=0.0, vmax=1.0)
    if title:
        ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (pixels)", fontsize=7)
    ax.set_ylabel("y (pixels)", fontsize=7)
    ax.tick_params(labelsize=6)


def draw_lines(ax, lines, color="yellow"):
    """Directed feature lines ``(K, 2, 2)``: a segment from P with an arrow head at Q.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    lines : array_like, shape (K, 2, 2)
        K lines, each as its start P and end Q in (x, y) pixels.
    color : str, optional
        Colour of the arrows and of the index written at each P.

    Returns
    -------
    None
        Draws on ``ax``.

    See Also
    --------
    animlib.morphing.beier_neely_warp : the warp these lines drive.
    course/04_image_morphing.ipynb : the chapter notebook.
    """
    for k, (p, q) in enumerate(np.asarray(lines, float)):
        ax.annotate("", xy=q, xytext=p, arrowprops={"arrowstyle": "->", "color": color, "lw": 1.5})
        ax.text(*p, str(k), color=color, fontsize=7)


def draw_mesh(ax, mesh, color="cyan"):
    """A control mesh ``(R + 1, C + 1, 2)`` as its grid lines.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    mesh : array_like, shape (R + 1, C + 1, 2)
        Mesh vertex positions in (x, y) pixels.
    color : str, optional
        Colour of the grid lines.

    Returns
    -------
    None
        Draws on ``ax``.

    See Also
    --------
    animlib.morphing.regular_mesh : a mesh to start from.
    animlib.morphing.mesh_warp : the warp this mesh drives.
    course/04_image_morphing.ipynb : the chapter notebook.
    """
    mesh = np.asarray(mesh, float)
    for row in mesh:
        ax.plot(row[:, 0], row[:, 1], color=color, lw=0.8)
    for col in mesh.transpose(1, 0, 2):
        ax.plot(col[:, 0], col[:, 1], color=color, lw=0.8)


def plot_images(images, titles, *, lines=None, meshes=None, ncols=None, size=2.6, suptitle=None):
    """A row (or grid) of images with optional feature lines or meshes drawn on each.

    Parameters
    ----------
    images : sequence of array_like, shape (H, W) or (H, W, 3)
        Images with values in [0, 1].
    titles : sequence of str
        One title per image.
    lines : sequence of (array_like, shape (K, 2, 2)) or None, optional
        Feature lines to draw on each image (None for none on that image).
    meshes : sequence of (array_like, shape (R + 1, C + 1, 2)) or None, optional
        Control meshes to draw on each image.
    ncols : int, optional
        Images per row (all in one row if None).
    size : float, optional
        Side of each panel, in inches.
    suptitle : str, optional
        Title of the whole figure.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per image, unused panels of the last row hidden.

    See Also
    --------
    animlib.morphing.beier_neely_morph : the field morph drawn.
    animlib.morphing.mesh_morph : the mesh morph drawn.
    course/04_image_morphing.ipynb : the chapter notebook.
    """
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
    """8x8 digits ``(n, 64)`` with values in [0, 1] in a grid (dark ink on white).

    Parameters
    ----------
    images : array_like, shape (n, 64) or (n, 8, 8)
        Digit images, 1 meaning ink.
    titles : sequence of str, optional
        One title per digit.
    ncols : int, optional
        Digits per row (all in one row if None).
    size : float, optional
        Side of each panel, in inches.
    suptitle : str, optional
        Title of the whole figure.

    Returns
    -------
    matplotlib.figure.Figure
        One small panel per digit, without axes.

    See Also
    --------
    animlib.latent.interpolate_latent : the latent in-betweens drawn.
    animlib.latent.style_mix : the style-mixing grid drawn.
    course/04_image_morphing.ipynb : the chapter notebook.
    """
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
    """Several labelled curves ``{label: y}`` against ``x``.

    Parameters
    ----------
    x : array_like, shape (k,)
        Shared abscissa.
    curves : dict of str to array_like, shape (k,)
        ``label -> y``, one line with dots per entry.
    xlabel, ylabel, title : str
        Axis labels (with units) and title.
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        One axes with the labelled curves and a legend.

    See Also
    --------
    animlib.latent.interpolate_latent : the paths compared in the notebook.
    course/04_image_morphing.ipynb : the chapter notebook.
    """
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
    """A small animation of images ``(T, H, W[, 3])`` (a morph sequence).

    Parameters
    ----------
    frames : array_like, shape (T, H, W) or (T, H, W, 3)
        Grey or RGB frames, values in [0, 1] (clipped to it).
    title : str, optional
        Axes title.
    interval : int, optional
        Milliseconds between frames.
    size : float, optional
        Figure side, in inches.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        T frames of the sequence. Show it with ``to_jshtml()``.

    See Also
    --------
    animlib.morphing.beier_neely_morph : a morph sequence to animate.
    animlib.morphing.cross_dissolve : the plain dissolve.
    course/04_image_morphing.ipynb : the chapter notebook.
    """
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
    """A t slider showing ``make_frame(t)`` (and, optionally, ``dissolve(t)`` beside it).

    Parameters
    ----------
    make_frame : callable
        ``make_frame(t) -> image`` for t in [0, 1], an (H, W) or (H, W, 3) array in [0, 1].
    t : float, optional
        Initial value of the slider.
    titles : tuple of 2 str, optional
        Titles of the morph and of the dissolve panel.
    dissolve : callable, optional
        ``dissolve(t) -> image`` drawn beside the morph (e.g. a cross-dissolve).

    Returns
    -------
    ipywidgets.VBox
        A t slider above a PNG of the frame(s) at that t, redrawn on every change.

    See Also
    --------
    animlib.morphing.beier_neely_morph : a typical ``make_frame``.
    animlib.morphing.cross_dissolve : a typical ``dissolve``.
    course/04_image_morphing.ipynb : the chapter notebook.
    """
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
