"""The chapter 1-2 pictures: every figure has titled, labelled axes; the drawn data are the library's."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from animlib import intro
from animlib.viz import intro as vi
from animlib.viz import keyframes as vk

PLOTS = [vk.plot_easings, vk.plot_spacing_charts, vk.plot_bouncing_ball, vk.plot_follow_through, vk.plot_arcs,
         vk.plot_timing, vk.plot_tcb, vk.plot_straight_ahead_vs_pose_to_pose, vk.plot_arc_length, vk.plot_exaggeration,
         vk.plot_depth_of_field, vk.plot_balance,
         vi.plot_frame_rates, vi.plot_wagon_wheel, vi.plot_uncanny_valley]


@pytest.mark.parametrize("plot", PLOTS, ids=lambda f: f.__name__)
def test_figures_have_titles_and_labels(plot):
    """Each figure is a plain Figure whose axes all have a title, and an x label where they have ticks."""
    fig = plot()
    assert isinstance(fig, Figure)
    for ax in fig.axes:
        assert ax.get_title(), f"{plot.__name__}: an axes without a title"
        if ax.get_xticks().size and ax.xaxis.get_visible():
            assert ax.get_xlabel(), f"{plot.__name__}: {ax.get_title()!r} has no x label"


def test_bouncing_ball_figure_draws_volume_kept_shapes():
    """The det panel of the bouncing-ball figure plots det S - 1 at rounding level."""
    fig = vk.plot_bouncing_ball()
    det_axes = fig.axes[1]
    values = np.concatenate([line.get_ydata() for line in det_axes.get_lines()])
    assert values.size > 10 and np.max(np.abs(values)) < 1e-12


def test_uncanny_valley_is_marked_qualitative():
    """The uncanny-valley sketch says it is qualitative and shows no numeric ticks."""
    ax = vi.plot_uncanny_valley().axes[0]
    assert "qualitative" in ax.get_title() and "qualitative" in ax.get_xlabel()
    assert not len(ax.get_xticks()) and not len(ax.get_yticks())


def test_animations_have_one_frame_per_sample():
    """The animations step through every sampled frame."""
    anim = vk.animate_bouncing_ball(duration=0.5, fps=10)
    assert len(list(anim.new_frame_seq())) == 6
    wheel = vi.animate_wagon_wheel(duration=0.5, fps=12)
    assert len(list(wheel.new_frame_seq())) == len(intro.sample_rotation(1.0, 0.5, 12)[0])
    for animation in (anim, wheel):  # not rendered here on purpose: silence matplotlib's reminder
        animation._draw_was_started = True


def test_token_figure_shows_the_decoded_video():
    """The token figure's middle row is the PCA reconstruction of the video."""
    video = intro.toy_video(4, 16, rng=1)
    model = intro.fit_patch_pca(video, 4, 4)
    latent = intro.encode_video(video, model)
    fig = vi.plot_video_tokens(video, model, latent)
    shown = fig.axes[4].get_images()[0].get_array()
    assert np.allclose(shown, intro.decode_video(latent, model)[0])
