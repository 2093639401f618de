"""animlib.viz.ik: pictures are drawn from the library's results and the widget re-solves on a drag."""

import re

import numpy as np

from animlib import ik
from animlib import skeleton as sk
from animlib.viz import ik as ikviz


def _arm():
    return ik.serial_chain(np.tile([0.0, 0.0, 1.0], (3, 1)),
                           [[0, 0, 0], [0.4, 0, 0], [0.35, 0, 0], [0.25, 0, 0]])


def test_draw_chain_plots_the_fk_positions():
    """The drawn polyline is the chain's FK (x, y) and the returned point its end effector."""
    rng = np.random.default_rng(0)
    arm, angles = _arm(), rng.uniform(-2, 2, 3)
    fig = ikviz.plot_chain(arm, angles, target=[0.3, 0.2, 0.0])
    line = fig.axes[0].lines[0]
    positions = ik.chain_forward_kinematics(arm, angles)[0]
    np.testing.assert_allclose(np.c_[line.get_xdata(), line.get_ydata()], positions[:, :2])


def test_solver_iterations_one_panel_per_method_with_its_history():
    """Each panel draws one chain per recorded iterate of that method (start included)."""
    arm = _arm()
    methods = ("dls", "ccd")
    fig = ikviz.plot_solver_iterations(arm, [0.4, 0.5, 0.0], methods=methods,
                                       angles0=[0.3, 0.3, 0.3], iterations=4)
    for ax, method in zip(fig.axes, methods):
        result = ik.solve(arm, [0.4, 0.5, 0.0], angles0=[0.3, 0.3, 0.3], method=method,
                          record=True, max_iterations=4, warn=False)
        bones = [line for line in ax.lines if line.get_linestyle() == "-"]
        assert len(bones) == len(result.history)


def test_widget_resolves_when_the_target_moves():
    """Moving a slider re-solves: the readout's error is the FK distance of the shown iterate."""
    widget = ikviz.ik_widget(max_iterations=20)
    widget.target_x.value = 0.2
    widget.target_y.value = -0.5
    widget.method.value = "ccd"
    result = widget.result
    shown = result.history[min(widget.iteration.value, len(result.history) - 1)]
    end = ik.chain_forward_kinematics(widget.chain, shown)[0][-1]
    assert f"{np.linalg.norm(end - [0.2, -0.5, 0.0]):.2e}" in widget.readout.value
    assert widget.image.value[:4] == b"\x89PNG"


def test_skeleton_frames_and_animation_follow_the_clip():
    """Side-view bones are the clip's FK (x, z); the animation has one frame per step."""
    clip = sk.load_clip("reach")
    fig = ikviz.plot_skeleton_frames(clip, frames=2)
    _, positions = sk.clip_forward_kinematics(clip)
    first = fig.axes[0].lines[0]
    p, j = int(clip.skeleton.parents[1]), 1
    np.testing.assert_allclose(first.get_xdata(), positions[0, [p, j], 0])
    np.testing.assert_allclose(first.get_ydata(), positions[0, [p, j], 2])
    anim = ikviz.animate_clip(clip, step=10)
    assert len(list(anim.new_frame_seq())) == len(range(0, clip.n_frames, 10))
    html = anim.to_jshtml()
    assert len(re.findall(r'frames\[\d+\] = "data:image', html)) == len(range(0, clip.n_frames, 10))


def test_comparison_markdown_has_one_row_per_result():
    """The Markdown table has a header, a rule and one line per compare_methods row."""
    rows = ik.compare_methods((3,), reachable=2, unreachable=1, methods=("dls", "ccd"))
    text = ikviz.comparison_markdown(rows)
    assert len(text.splitlines()) == 2 + len(rows)
    assert "| 3 | dls |" in text and "| 3 | ccd |" in text
