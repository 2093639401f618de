"""animlib.viz.motion: the chapter's pictures draw the library's data, and bad inputs are refused."""

import re

import numpy as np
import pytest

from animlib import motion_graph as mg
from animlib import retarget as rt
from animlib.skeleton import clip_forward_kinematics
from animlib.viz import motion as vm


def _walk():
    walk = mg.make_turning_walk(0.0, cycles=1)
    return walk, clip_forward_kinematics(walk)[1]


def test_bones_are_the_parent_child_pairs():
    """One bone per non-root joint, from its parent."""
    parents = np.array([-1, 0, 1, 0, 3])
    assert vm.skeleton_bones(parents) == [(0, 1), (1, 2), (0, 3), (3, 4)]


def test_pose_strip_draws_fk_positions_in_the_chosen_view():
    """The first bone of the first pose is the FK (x, z) of its two joints; the top view uses (x, y)."""
    walk, positions = _walk()
    parents = walk.skeleton.parents
    p, j = vm.skeleton_bones(parents)[0]
    fig = vm.plot_pose_strip(parents, positions, walk.frame_time, frames=3)
    line = fig.axes[0].lines[0]
    np.testing.assert_allclose(line.get_xdata(), positions[0, [p, j], 0])
    np.testing.assert_allclose(line.get_ydata(), positions[0, [p, j], 2])
    top = vm.plot_pose_strip(parents, positions, walk.frame_time, frames=3, view="top").axes[0].lines[0]
    np.testing.assert_allclose(top.get_ydata(), positions[0, [p, j], 1])


def test_pose_strip_compare_has_one_legend_entry_per_motion():
    """A compared motion adds dashed bones and exactly two legend entries."""
    walk, positions = _walk()
    fig = vm.plot_pose_strip(walk.skeleton.parents, positions, walk.frame_time, frames=2,
                             compare=positions + [0.0, 0.0, 0.1])
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["motion", "other"]
    dashed = [line for line in fig.axes[0].lines if line.get_linestyle() == "--"]
    assert len(dashed) == 2 * len(vm.skeleton_bones(walk.skeleton.parents))


def test_animation_has_one_frame_per_step_and_ends_on_the_last_pose():
    """The animation's frames are every step-th frame; after the last update the bones show that pose."""
    walk, positions = _walk()
    parents = walk.skeleton.parents
    anim = vm.animate_skeleton(parents, positions, walk.frame_time, step=10, dpi=30)
    frames = list(anim.new_frame_seq())
    assert frames == list(range(0, walk.n_frames, 10))
    html = anim.to_jshtml()
    assert len(re.findall(r'frames\[\d+\] = "data:image', html)) == len(frames)
    p, j = vm.skeleton_bones(parents)[0]
    line = next(line for line in anim._fig.axes[0].lines if line.get_color() == "#1f77b4")
    np.testing.assert_allclose(line.get_xdata(), positions[frames[-1], [p, j], 0])


def test_top_view_animation_draws_the_path_and_root_trail():
    """In the top view the path is drawn as given and the trail is the root's (x, y) so far."""
    walk, positions = _walk()
    path = np.array([[0.0, 0.0], [1.0, 0.5]])
    anim = vm.animate_skeleton(walk.skeleton.parents, positions, walk.frame_time, view="top", step=15,
                               path=path, dpi=30)
    ax = anim._fig.axes[0]
    np.testing.assert_allclose(np.c_[ax.lines[0].get_xdata(), ax.lines[0].get_ydata()], path)
    anim._func(15)
    trail = ax.lines[1]
    np.testing.assert_allclose(trail.get_xdata(), positions[:16, 0, 0])
    assert anim.to_jshtml().count('"data:image') == len(range(0, walk.n_frames, 15))


def test_distance_matrix_image_and_transition_markers():
    """The image is sqrt(D); the markers sit at the (j, i) of the transitions."""
    _, positions = _walk()
    D = mg.distance_matrix(positions, window=3)
    pairs = mg.find_transitions(D, np.quantile(D, 0.3), exclude_diagonal=2)
    fig = vm.plot_distance_matrix(D, pairs)
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.images[0].get_array(), np.sqrt(D))
    np.testing.assert_allclose(ax.lines[0].get_xdata(), pairs[:, 1])
    np.testing.assert_allclose(ax.lines[0].get_ydata(), pairs[:, 0])


def test_alignment_picture_moves_window_b_onto_a():
    """Aligning a turned, shifted copy with align_frames' answer draws B exactly on top of A."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(4, 5, 3))
    c, s = np.cos(0.7), np.sin(0.7)
    b = a @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T + [0.5, -1.0, 0.0]
    theta, tx, ty, _ = mg.align_frames(a, b)
    fig = vm.plot_alignment(a, b, theta, tx, ty)
    moved = fig.axes[1].lines[1]
    np.testing.assert_allclose(np.c_[moved.get_xdata(), moved.get_ydata()], a.reshape(-1, 3)[:, :2], atol=1e-12)


def test_capture_cleanup_error_panel_is_in_centimetres():
    """The lower panel's filtered curve is 100 (filtered - true)."""
    t = np.linspace(0.0, 1.0, 50)
    clean = np.sin(t)
    noisy = clean + 0.01
    noisy[10:14] = np.nan
    filtered = clean + 0.002
    fig = vm.plot_capture_cleanup(t, clean, noisy, filtered)
    np.testing.assert_allclose(fig.axes[1].lines[1].get_ydata(), 100 * (filtered - clean))


def test_foot_skate_plot_is_the_slide_since_touch_down():
    """Each contact's curve starts at 0 and is the signed x distance (cm) from the touch-down point."""
    walk = rt.make_planted_walk()
    skeleton = rt.scale_legs(walk.skeleton, 0.7)
    positions = clip_forward_kinematics(rt.naive_retarget(walk, skeleton))[1]
    toe = skeleton.index("LeftToe_end")
    contacts = rt.foot_contacts(walk, "LeftToe_end")
    times = np.arange(walk.n_frames) * walk.frame_time
    fig = vm.plot_foot_skate(times, {"naive": positions[:, toe]}, contacts)
    first, last = contacts[0]
    line = fig.axes[0].lines[0]
    expected = 100 * (positions[first:last + 1, toe, 0] - positions[first, toe, 0])
    np.testing.assert_allclose(line.get_ydata(), expected)
    assert line.get_ydata()[0] == 0.0
    assert line.get_ydata()[-1] > 1.0, "shorter legs drag the planted foot forwards"


def test_foot_heights_and_summary_bars_show_centimetres():
    """Heights are drawn in cm; the summary's bar heights are 100 x the rows' values."""
    t = np.linspace(0.0, 1.0, 11)
    fig = vm.plot_foot_heights(t, {"a": 0.01 * t})
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), t)
    rows = [{"character": "short", "method": "naive", "skate": 0.01, "penetration": 0.04},
            {"character": "short", "method": "retargeted", "skate": 0.0, "penetration": 0.0},
            {"character": "tall", "method": "naive", "skate": 0.02, "penetration": 0.0}]
    fig = vm.plot_retarget_summary(rows)
    heights = [patch.get_height() for patch in fig.axes[0].patches]
    np.testing.assert_allclose(sorted(np.nan_to_num(heights)), sorted([1.0, 0.0, 2.0, 0.0]))


def test_path_following_plot_draws_path_and_roots():
    """The drawn path and each root trajectory appear as given."""
    path = np.array([[0.0, 0.0], [2.0, 1.0]])
    root = np.column_stack([np.linspace(0, 2, 5), np.linspace(0, 1, 5), np.ones(5)])
    fig = vm.plot_path_following(path, {"walk": root})
    lines = fig.axes[0].lines
    np.testing.assert_allclose(lines[0].get_xydata(), path)
    np.testing.assert_allclose(lines[1].get_xydata(), root[:, :2])


def test_skeleton_scene_has_one_tube_mesh_per_pose_and_a_floor():
    """Each pose becomes a tube mesh around its joints; a floor plane lies at z = 0."""
    walk, positions = _walk()
    poses = {"a": positions[0], "b": positions[5] + [0.0, 1.0, 0.0]}
    plotter = vm.skeleton_scene(walk.skeleton.parents, poses, radius=0.02)
    meshes = [actor.mapper.dataset for actor in plotter.renderer.actors.values()
              if getattr(getattr(actor, "mapper", None), "dataset", None) is not None
              and actor.mapper.dataset.n_cells > 0]
    tubes = [m for m in meshes if m.bounds[5] > 0.5]
    floors = [m for m in meshes if abs(m.bounds[4]) < 1e-12 and abs(m.bounds[5]) < 1e-12]
    assert len(tubes) == 2 and len(floors) == 1
    for tube, pose in zip(tubes, poses.values()):
        low, high = np.array(tube.bounds[::2]), np.array(tube.bounds[1::2])
        assert np.all(low <= pose.min(axis=0) + 1e-9) and np.all(high >= pose.max(axis=0) - 1e-9)
        assert np.all(low >= pose.min(axis=0) - 0.021) and np.all(high <= pose.max(axis=0) + 0.021)
    plotter.close()


def test_bad_inputs_are_refused_with_the_argument_named():
    """Wrong shapes, joint counts, views and empty rows raise ValueError naming the argument."""
    walk, positions = _walk()
    parents = walk.skeleton.parents
    with pytest.raises(ValueError, match="view"):
        vm.plot_pose_strip(parents, positions, walk.frame_time, view="bottom")
    with pytest.raises(ValueError, match="positions"):
        vm.animate_skeleton(parents, positions[:, :5], walk.frame_time)
    with pytest.raises(ValueError, match="positions"):
        vm.plot_pose_strip(parents, positions[..., :2], walk.frame_time)
    with pytest.raises(ValueError, match="distances"):
        vm.plot_distance_matrix(np.zeros(4))
    with pytest.raises(ValueError, match="path"):
        vm.plot_path_following(np.zeros((3, 3)), {})
    with pytest.raises(ValueError, match="rows"):
        vm.plot_retarget_summary([])
    with pytest.raises(ValueError, match="noisy"):
        vm.plot_capture_cleanup(np.arange(3.0), np.zeros(3), np.zeros(4), np.zeros(3))
