"""Pictures and widgets of the shape-blending chapter (``course/04_shape_blending.ipynb``).

All the maths comes from :mod:`animlib.blending`; this module only draws.
Every ``plot_*`` function returns a :class:`matplotlib.figure.Figure` not
registered with ``pyplot``; ``*_widget`` functions return ipywidgets boxes.
"""

from __future__ import annotations

import numpy as np

from animlib import blending as bl
from animlib.viz._common import figure_to_png, new_figure

__all__ = [
    "draw_polygon",
    "plot_blend_comparison",
    "plot_area_along_t",
    "plot_edge_tweaks",
    "plot_turtle",
    "blend_widget",
    "correspondence_widget",
]


def draw_polygon(ax, polygon, *, color="C0", label=None, fill=False, alpha=1.0, vertices=False, lw=1.5):
    """Draw a closed polygon on a 2D axes; red crosses mark crossing edges (kinks).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The 2D axes to draw on.
    polygon : array_like, shape (n, 2)
        Vertices of the closed polygon, in order (the last one joins the first).
    color : str, optional
        Matplotlib colour of the outline.
    label : str, optional
        Legend label of the outline.
    fill : bool, optional
        Fill the inside lightly.
    alpha : float, optional
        Opacity in [0, 1].
    vertices : bool, optional
        Mark the vertices with dots and the first one with a black square.
    lw : float, optional
        Line width in points.

    Returns
    -------
    None
        Draws on ``ax``; a red cross marks the middle of every edge that crosses another.

    See Also
    --------
    animlib.blending.self_intersections : the crossing edges marked.
    course/04_shape_blending.ipynb : the chapter notebook.
    """
    polygon = np.asarray(polygon, float)
    closed = np.vstack([polygon, polygon[:1]])
    ax.plot(closed[:, 0], closed[:, 1], color=color, label=label, alpha=alpha, lw=lw)
    if fill:
        ax.fill(polygon[:, 0], polygon[:, 1], color=color, alpha=0.15 * alpha)
    if vertices:
        ax.plot(polygon[:, 0], polygon[:, 1], "o", color=color, ms=3, alpha=alpha)
        ax.plot(*polygon[0], "s", color="k", ms=5)
    crossing = bl.self_intersections(polygon)
    if crossing.size:
        mid = 0.5 * (polygon[crossing[:, 0]] + np.roll(polygon, -1, axis=0)[crossing[:, 0]])
        ax.plot(mid[:, 0], mid[:, 1], "x", color="red", ms=7, mew=2)


def _style(ax, title):
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.set_xlabel("x (units)")
    ax.set_ylabel("y (units)")


def plot_blend_comparison(polygon_a, polygon_b, ts=(0.0, 0.25, 0.5, 0.75, 1.0), *, figsize=(10.0, 4.2)):
    """Linear (left) against intrinsic (right) in-betweens at the given ``ts``, with their areas.

    Parameters
    ----------
    polygon_a, polygon_b : array_like, shape (n, 2)
        The two keyframe polygons, vertices in order, in drawing units; they must have the same
        number of vertices in correspondence (see :func:`animlib.blending.match_polygons`).
    ts : sequence of float, optional
        Blend parameters t in [0, 1] to draw (0 is ``polygon_a``).
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels, linear blending left and intrinsic blending right, one polygon per t with
        its signed area in the legend.

    See Also
    --------
    animlib.blending.linear_blend : the left panel.
    animlib.blending.intrinsic_blend : the right panel.
    course/04_shape_blending.ipynb : the chapter notebook.
    """
    fig = new_figure(figsize)
    axes = fig.subplots(1, 2, sharex=True, sharey=True)
    ts = np.asarray(ts, float)
    colors = [f"C{i % 10}" for i in range(len(ts))]
    for ax, name, func in ((axes[0], "linear", bl.linear_blend), (axes[1], "intrinsic", bl.intrinsic_blend)):
        for t, color, poly in zip(ts, colors, func(polygon_a, polygon_b, ts)):
            draw_polygon(ax, poly, color=color, label=f"t={t:.2f}, area {bl.polygon_area(poly):.3f}")
        _style(ax, f"{name} blending (red x: edges cross)")
        ax.legend(fontsize=7, loc="best")
    return fig


def plot_area_along_t(polygon_a, polygon_b, *, n=41, figsize=(6.0, 3.4)):
    """Area of the in-between against t for both methods, with the keyframes' areas.

    Parameters
    ----------
    polygon_a, polygon_b : array_like, shape (n, 2)
        The two keyframe polygons, vertices in order, in drawing units; they must have the same
        number of vertices in correspondence (see :func:`animlib.blending.match_polygons`).
    n : int, optional
        Number of values of t sampled in [0, 1].
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        One axes: the signed area (units²) of the linear and intrinsic in-betweens against t,
        dotted lines at the two keyframes' areas.

    See Also
    --------
    animlib.blending.polygon_area : the areas plotted.
    plot_blend_comparison : the in-betweens themselves.
    course/04_shape_blending.ipynb : the chapter notebook.
    """
    ts = np.linspace(0, 1, n)
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    ax.plot(ts, bl.polygon_area(bl.linear_blend(polygon_a, polygon_b, ts)), label="linear")
    ax.plot(ts, bl.polygon_area(bl.intrinsic_blend(polygon_a, polygon_b, ts)), label="intrinsic")
    ax.axhline(bl.polygon_area(polygon_a), color="gray", ls=":", label="keyframe areas")
    ax.axhline(bl.polygon_area(polygon_b), color="gray", ls=":")
    ax.set_xlabel("t")
    ax.set_ylabel("signed area (units²)")
    ax.set_title("shrinkage: area of the in-between")
    ax.legend()
    return fig


def plot_edge_tweaks(polygon_a, polygon_b, t, *, figsize=(10.0, 3.6)):
    """The tweaks S_i beside |L_Ai - L_Bi| (left) and the in-between with untweaked lengths (right).

    Parameters
    ----------
    polygon_a, polygon_b : array_like, shape (n, 2)
        The two keyframe polygons, vertices in order, in drawing units; they must have the same
        number of vertices in correspondence (see :func:`animlib.blending.match_polygons`).
    t : float
        Blend parameter in [0, 1].
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        Left, bars of the tweaks S_i next to |L_Ai - L_Bi| per edge; right, the open turtle walk
        with untweaked lengths and the closed tweaked in-between.

    See Also
    --------
    animlib.blending.edge_tweaks : the tweaks drawn.
    animlib.blending.intrinsic_representation : the edge lengths L_i.
    course/04_shape_blending.ipynb : the chapter notebook.
    """
    tw = bl.edge_tweaks(polygon_a, polygon_b, t)
    difference = np.abs(bl.intrinsic_representation(polygon_a)[1] - bl.intrinsic_representation(polygon_b)[1])
    fig = new_figure(figsize)
    left, right = fig.subplots(1, 2)
    index = np.arange(tw.tweaks.shape[-1])
    left.bar(index - 0.2, difference, width=0.4, label="|L_Ai - L_Bi|")
    left.bar(index + 0.2, tw.tweaks, width=0.4, label="S_i")
    left.set_xlabel("edge i")
    left.set_ylabel("length (units)")
    left.set_title(f"edge tweaking at t = {t:.2f}")
    left.legend()
    anchor = (1 - t) * np.asarray(polygon_a, float)[0] + t * np.asarray(polygon_b, float)[0]
    steps = tw.base_lengths[:, None] * np.stack([np.cos(tw.alphas), np.sin(tw.alphas)], axis=1)
    walked = anchor + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])
    right.plot(walked[:, 0], walked[:, 1], "--", color="gray", label="no tweak: the turtle misses P_0")
    draw_polygon(right, bl.intrinsic_blend(polygon_a, polygon_b, t), color="C1", label="tweaked: closed")
    _style(right, "closure by edge tweaking")
    right.legend(fontsize=8)
    return fig


def plot_turtle(polygon, *, figsize=(4.5, 4.5)):
    """A polygon with its turtle description: alpha_0, edge lengths L_i and turning angles theta_i.

    Parameters
    ----------
    polygon : array_like, shape (n, 2)
        Vertices of the closed polygon, in order.
    figsize : tuple of float, optional
        Figure size in inches.

    Returns
    -------
    matplotlib.figure.Figure
        The polygon annotated with alpha_0, every edge length L_i and every turning angle
        theta_i (the angles in degrees).

    See Also
    --------
    animlib.blending.intrinsic_representation : the values annotated.
    course/04_shape_blending.ipynb : the chapter notebook.
    """
    alpha0, lengths, thetas = bl.intrinsic_representation(polygon)
    polygon = np.asarray(polygon, float)
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    draw_polygon(ax, polygon, vertices=True)
    mids = 0.5 * (polygon + np.roll(polygon, -1, axis=0))
    for i, (mid, length) in enumerate(zip(mids, lengths)):
        ax.annotate(f"L{i}={length:.2f}", mid, fontsize=7, color="C0")
    for i, (vertex, theta) in enumerate(zip(polygon[1:], thetas), start=1):
        ax.annotate(f"θ{i}={np.degrees(theta):.0f}°", vertex, fontsize=7, color="C3",
                    xytext=(4, 4), textcoords="offset points")
    ax.annotate(f"α0={np.degrees(alpha0):.0f}°", polygon[0], fontsize=8, xytext=(-10, -14),
                textcoords="offset points")
    _style(ax, "turtle geometry")
    return fig


def blend_widget(polygon_a, polygon_b, *, t=0.5):
    """A t slider showing the linear and the intrinsic in-between side by side.

    Parameters
    ----------
    polygon_a, polygon_b : array_like, shape (n, 2)
        The two keyframe polygons, vertices in order, in drawing units; they must have the same
        number of vertices in correspondence (see :func:`animlib.blending.match_polygons`).
    t : float, optional
        Initial blend parameter in [0, 1].

    Returns
    -------
    ipywidgets.VBox
        A t slider above a PNG image of the linear and intrinsic in-betweens at that t (the
        keyframes in grey), redrawn on every change.

    See Also
    --------
    animlib.blending.intrinsic_blend : the in-between drawn.
    plot_blend_comparison : the static version.
    course/04_shape_blending.ipynb : the chapter notebook.
    """
    import ipywidgets as widgets

    image = widgets.Image(format="png")
    slider = widgets.FloatSlider(value=t, min=0.0, max=1.0, step=0.02, description="t")

    def render(change=None):
        value = slider.value
        fig = new_figure((9.0, 4.0))
        axes = fig.subplots(1, 2, sharex=True, sharey=True)
        for ax, name, func in ((axes[0], "linear", bl.linear_blend), (axes[1], "intrinsic", bl.intrinsic_blend)):
            draw_polygon(ax, polygon_a, color="gray", alpha=0.4)
            draw_polygon(ax, polygon_b, color="gray", alpha=0.4)
            poly = func(polygon_a, polygon_b, value)
            draw_polygon(ax, poly, color="C1", fill=True, vertices=True)
            _style(ax, f"{name}, t = {value:.2f}, area {bl.polygon_area(poly):.3f}")
        image.value = figure_to_png(fig)

    slider.observe(render, names="value")
    render()
    return widgets.VBox([slider, image])


def correspondence_widget(polygon_a, polygon_b, n=None):
    """Move the correspondence: a start-vertex shift slider and a reverse box; the blend follows.

    Parameters
    ----------
    polygon_a, polygon_b : array_like, shape (n, 2)
        The two keyframe polygons, vertices in order, in drawing units; any vertex counts.
    n : int, optional
        Number of vertices both are resampled to (as for
        :func:`animlib.blending.match_polygons`).

    Returns
    -------
    ipywidgets.VBox
        A start-vertex shift slider and a reverse check box above an image of both polygons,
        grey lines joining corresponding vertices and the t = 0.5 intrinsic blend; the title
        says when the choice is the best match.

    See Also
    --------
    animlib.blending.match_polygons : the best correspondence.
    animlib.blending.resample_polygon : the resampling.
    course/04_shape_blending.ipynb : the chapter notebook.
    """
    import ipywidgets as widgets

    match = bl.match_polygons(polygon_a, polygon_b, n)
    a = match.polygon_a
    b_original = bl.resample_polygon(polygon_b, a.shape[0])
    image = widgets.Image(format="png")
    shift = widgets.IntSlider(value=match.shift, min=0, max=a.shape[0] - 1, description="start of B")
    reverse = widgets.Checkbox(value=match.reversed, description="reverse B")

    def render(change=None):
        b = b_original[::-1] if reverse.value else b_original
        b = np.roll(b, -shift.value, axis=0)
        fig = new_figure((5.0, 4.4))
        ax = fig.add_subplot()
        draw_polygon(ax, a, color="C0", vertices=True)
        draw_polygon(ax, b, color="C2", vertices=True)
        for k in range(0, a.shape[0], max(1, a.shape[0] // 12)):
            ax.plot([a[k, 0], b[k, 0]], [a[k, 1], b[k, 1]], color="gray", lw=0.6)
        draw_polygon(ax, bl.intrinsic_blend(a, b, 0.5), color="C1", fill=True)
        best = " (best)" if (shift.value, reverse.value) == (match.shift, match.reversed) else ""
        _style(ax, f"correspondence: shift {shift.value}{best}")
        image.value = figure_to_png(fig)

    shift.observe(render, names="value")
    reverse.observe(render, names="value")
    render()
    return widgets.VBox([widgets.HBox([shift, reverse]), image])
