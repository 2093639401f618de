"""animlib.viz.blending and animlib.viz.morphing draw what the maths computes (smoke and content checks)."""

import numpy as np
from matplotlib.figure import Figure

from animlib import blending as bl
from animlib import morphing as mo
from animlib.viz import blending as vb
from animlib.viz import morphing as vm


def test_blending_figures_show_both_methods():
    """The comparison plots one curve per t per method; the area plot has both methods and the keyframes."""
    a, b = bl.arm_polygon(0.0), bl.arm_polygon(np.radians(200))
    fig = vb.plot_blend_comparison(a, b, ts=(0.0, 0.5, 1.0))
    assert isinstance(fig, Figure)
    linear_ax, intrinsic_ax = fig.axes[:2]
    mid = intrinsic_ax.lines[1].get_xydata()[:-1]
    np.testing.assert_allclose(mid, bl.intrinsic_blend(a, b, 0.5))
    assert "linear" in linear_ax.get_title() and "intrinsic" in intrinsic_ax.get_title()
    area = vb.plot_area_along_t(a, b)
    np.testing.assert_allclose(area.axes[0].lines[0].get_ydata(), bl.polygon_area(bl.linear_blend(a, b, np.linspace(0, 1, 41))))
    tweaks = vb.plot_edge_tweaks(a, b, 0.3)
    heights = [patch.get_height() for patch in tweaks.axes[0].patches][a.shape[0]:]
    np.testing.assert_allclose(heights, bl.edge_tweaks(a, b, 0.3).tweaks)
    assert isinstance(vb.plot_turtle(a), Figure)


def test_blending_widgets_render_and_follow_the_slider():
    """The t slider and the correspondence widget render PNGs and re-render on change."""
    a, b = bl.arm_polygon(0.0), bl.arm_polygon(np.radians(120))
    box = vb.blend_widget(a, b)
    slider, image = box.children
    before = image.value
    slider.value = 0.9
    assert image.value != before and image.value[:4] == b"\x89PNG"
    match = vb.correspondence_widget(a, b[::-1], 20)
    (shift, reverse), picture = match.children[0].children, match.children[1]
    before = picture.value
    shift.value = (shift.value + 3) % 20
    assert picture.value != before


def test_morphing_figures_and_animation():
    """Image grids, digits, curves and the frame animation build without error and keep their data."""
    rng = np.random.default_rng(61)
    images = [rng.random((16, 16, 3)) for _ in range(3)]
    lines = np.array([[[2.0, 2.0], [12.0, 3.0]]])
    fig = vm.plot_images(images, ["a", "b", "c"], lines=[lines, None, None], meshes=[None, mo.regular_mesh((16, 16), 2, 2), None])
    assert [ax.get_title() for ax in fig.axes[:3]] == ["a", "b", "c"]
    assert isinstance(vm.plot_digits(rng.random((4, 64)), ["0", "1", "2", "3"]), Figure)
    curves = vm.plot_curves(np.arange(3), {"x": np.arange(3.0)}, xlabel="t", ylabel="y", title="c")
    np.testing.assert_allclose(curves.axes[0].lines[0].get_ydata(), [0.0, 1.0, 2.0])
    anim = vm.animate_frames(np.stack(images))
    assert anim.to_jshtml().count("data:image/png") == 3
    widget = vm.morph_widget(lambda t: images[0] * t, dissolve=lambda t: images[1] * t)
    slider, picture = widget.children
    before = picture.value
    slider.value = 0.2
    assert picture.value != before
