"""animlib.skeleton: forward kinematics against a per-joint homogeneous-matrix walk with SciPy,
BVH reading/writing (channel orders against SciPy's intrinsic Euler angles, y-up to z-up,
round trips, line-numbered errors), the shipped clips and bad input."""

import io

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animlib import skeleton as sk
from animlib.testing import assert_array_close, assert_quat_close


def _random_tree(rng, n):
    """A random tree in topological order (parent of j drawn from 0..j-1)."""
    parents = np.array([-1] + [int(rng.integers(0, j)) for j in range(1, n)])
    offsets = rng.normal(size=(n, 3))
    return parents, offsets


def _random_dfs_tree(rng, n):
    """A random tree in depth-first order (BVH's order): each parent is on the path to j - 1."""
    parents = [-1]
    for j in range(1, n):
        path = [j - 1]
        while parents[path[-1]] >= 0:
            path.append(parents[path[-1]])
        parents.append(int(path[rng.integers(0, len(path))]))
    return np.array(parents), rng.normal(size=(n, 3))


def _random_quats(rng, shape):
    q = rng.normal(size=shape + (4,))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _fk_reference(parents, offsets, quats, root_translation):
    """World 4x4 transforms as products of local transforms along each joint's path (SciPy)."""
    n = len(parents)
    local = np.zeros((n, 4, 4))
    local[:, :3, :3] = Rotation.from_quat(quats, scalar_first=True).as_matrix()
    local[:, :3, 3] = offsets
    local[:, 3, 3] = 1.0
    world = np.zeros((n, 4, 4))
    for j in range(n):
        path = []
        k = j
        while k >= 0:
            path.append(k)
            k = parents[k]
        transform = np.eye(4)
        for k in reversed(path):
            transform = transform @ local[k]
        world[j] = transform
    world[:, :3, 3] += root_translation
    return world


def test_fk_matches_products_of_local_transforms():
    """World transforms equal the product of the 4x4 local transforms from the root (SciPy)."""
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 30):
        parents, offsets = _random_tree(rng, n)
        quats = _random_quats(rng, (n,))
        t = rng.normal(size=3)
        rot, pos = sk.forward_kinematics(parents, offsets, quats, t)
        ref = _fk_reference(parents, offsets, quats, t)
        assert_array_close(pos, ref[:, :3, 3], atol=1e-12)
        assert_array_close(Rotation.from_quat(rot, scalar_first=True).as_matrix(),
                           ref[:, :3, :3], atol=1e-12)


def test_fk_batch_equals_loop_and_broadcasts_root_translation():
    """A (frames, J, 4) batch gives the loop over frames; a single root translation broadcasts."""
    rng = np.random.default_rng(1)
    parents, offsets = _random_tree(rng, 12)
    quats = _random_quats(rng, (5, 12))
    t = rng.normal(size=(5, 3))
    rot, pos = sk.forward_kinematics(parents, offsets, quats, t)
    assert rot.shape == (5, 12, 4) and pos.shape == (5, 12, 3)
    for f in range(5):
        r1, p1 = sk.forward_kinematics(parents, offsets, quats[f], t[f])
        assert_array_close(rot[f], r1, atol=1e-14)
        assert_array_close(pos[f], p1, atol=1e-14)
    _, pos_one = sk.forward_kinematics(parents, offsets, quats, t[0])
    _, pos_loop = sk.forward_kinematics(parents, offsets, quats[2], t[0])
    assert_array_close(pos_one[2], pos_loop, atol=1e-14)


def test_fk_root_position_bone_lengths_and_double_cover():
    """Root at t + offsets[root]; |x_j - x_parent| = |o_j|; q, -q and 3q give the same pose."""
    rng = np.random.default_rng(2)
    parents, offsets = _random_tree(rng, 15)
    quats = _random_quats(rng, (4, 15))
    t = rng.normal(size=(4, 3))
    rot, pos = sk.forward_kinematics(parents, offsets, quats, t)
    assert_array_close(pos[:, 0], t + offsets[0], atol=1e-14)
    lengths = np.linalg.norm(pos[:, 1:] - pos[:, parents[1:]], axis=-1)
    assert_array_close(lengths, np.broadcast_to(np.linalg.norm(offsets[1:], axis=-1), (4, 14)),
                       atol=1e-12)
    flipped = quats * np.where(rng.random((4, 15, 1)) < 0.5, -3.0, 3.0)
    rot2, pos2 = sk.forward_kinematics(parents, offsets, flipped, t)
    assert_array_close(pos2, pos, atol=1e-12)
    assert_quat_close(rot2, rot, atol=1e-12)
    _, pos0 = sk.forward_kinematics(parents, offsets, quats[0])
    assert_array_close(pos0[0], offsets[0], atol=0)


def test_fk_zero_length_bones_coincide():
    """A zero offset puts a joint on its parent (allowed: ball joints, end sites at the joint)."""
    parents = [-1, 0, 1]
    offsets = [[0, 0, 1], [0, 0, 0], [1, 0, 0]]
    _, pos = sk.forward_kinematics(parents, offsets, _random_quats(np.random.default_rng(3), (3,)))
    assert_array_close(pos[1], pos[0], atol=0)


@pytest.mark.parametrize("parents, match", [
    ([-1, 0, 1, 1, 2, 0, 9], r"indices in 0\.\.6, got 9 at joint 6"),
    ([-1, 0, -2], r"got -2 at joint 2"),
    ([-1, 0, -1], r"exactly one root \(-1\), got 2 roots at joints \[0, 2\]"),
    ([1, 2, 0], r"cycle through joints \[0, 1, 2\]"),
    ([-1, 2, 1], r"cycle through joints \[1, 2\]"),
    ([-1, 1], r"joint 1 is its own parent"),
    ([2, 0, -1], r"topological order \(parents\[j\] < j\), got parents\[0\] = 2"),
    ([], r"at least one joint"),
])
def test_parents_not_a_tree_rejected(parents, match):
    """Out-of-range, two roots, cycles, self-parents, non-topological and empty parents raise."""
    n = max(len(parents), 1)
    with pytest.raises(ValueError, match=match):
        sk.forward_kinematics(parents, np.zeros((n, 3)), np.tile([1.0, 0, 0, 0], (n, 1)))


def test_fk_bad_shapes_and_values_rejected():
    """Mismatched shapes, NaN, zero quaternions and non-integer parents name the argument."""
    parents, offsets, q = [-1, 0, 1], np.ones((3, 3)), np.tile([1.0, 0, 0, 0], (3, 1))
    with pytest.raises(ValueError, match=r"`offsets` to have shape \(3, 3\), got \(2, 3\)"):
        sk.forward_kinematics(parents, offsets[:2], q)
    with pytest.raises(ValueError, match=r"`local_rotations` to have shape \(\.\.\., 3, 4\)"):
        sk.forward_kinematics(parents, offsets, q[:, :3])
    with pytest.raises(ValueError, match=r"`root_translation` to have shape \(\.\.\., 3\)"):
        sk.forward_kinematics(parents, offsets, q, [0.0, 1.0])
    with pytest.raises(ValueError, match=r"`root_translation` of shape \(\.\.\., 3\) with batch"):
        sk.forward_kinematics(parents, offsets, np.stack([q] * 4), np.zeros((3, 3)))
    bad = q.copy()
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"`local_rotations` to be finite"):
        sk.forward_kinematics(parents, offsets, bad)
    zero = q.copy()
    zero[2] = 0.0
    with pytest.raises(ValueError, match=r"zero quaternion at index \(2,\)"):
        sk.forward_kinematics(parents, offsets, zero)
    with pytest.raises(TypeError, match=r"`parents` to hold integer indices"):
        sk.forward_kinematics([-1, 0.5, 1], offsets, q)
    with pytest.raises(ValueError, match=r"`offsets` to be finite"):
        sk.forward_kinematics(parents, np.full((3, 3), np.inf), q)


def test_tree_levels_group_by_depth():
    """Every joint is one level deeper than its parent."""
    rng = np.random.default_rng(4)
    parents, _ = _random_tree(rng, 40)
    levels = sk.tree_levels(parents)
    depth = np.empty(40, int)
    for d, level in enumerate(levels):
        depth[level] = d
    assert depth[0] == 0 and np.all(depth[1:] == depth[parents[1:]] + 1)


def test_skeleton_create_rejects_bad_fields():
    """Name count, duplicates, white space, channel names, position channels off the root."""
    with pytest.raises(ValueError, match=r"`names` to have 2 entries"):
        sk.Skeleton.create(["a"], [-1, 0], np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"`names` to be unique, got repeated \['a'\]"):
        sk.Skeleton.create(["a", "a"], [-1, 0], np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"without white space"):
        sk.Skeleton.create(["a", "b c"], [-1, 0], np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"got 'Wrotation'"):
        sk.Skeleton.create(["a", "b"], [-1, 0], np.zeros((2, 3)), channels=[("Wrotation",), ()])
    with pytest.raises(ValueError, match=r"position channels on the root only"):
        sk.Skeleton.create(["a", "b"], [-1, 0], np.zeros((2, 3)),
                           channels=[(), ("Xposition",)])
    with pytest.raises(ValueError, match=r"low <= high"):
        sk.Skeleton.create(["a", "b"], [-1, 0], np.zeros((2, 3)),
                           limits=np.tile([1.0, -1.0], (2, 3, 1)))
    with pytest.raises(ValueError, match=r"Unknown joint 'Tail'"):
        sk.make_humanoid().index("Tail")
    with pytest.raises(TypeError, match=r"`skeleton` to be a Skeleton"):
        sk.Clip.create("not a skeleton", np.zeros((1, 1, 4)), np.zeros((1, 3)), 0.1)
    with pytest.raises(ValueError, match=r"`frame_time` > 0.0"):
        skel = sk.make_humanoid()
        sk.Clip.create(skel, np.tile([1.0, 0, 0, 0], (2, 24, 1)), np.zeros((2, 3)), 0.0)


# ------------------------------------------------------------------------------- BVH
ONE_JOINT = """HIERARCHY
ROOT Root
{{
\tOFFSET 1.0 2.0 3.0
\tCHANNELS 6 Xposition Yposition Zposition {order}
\tJOINT Arm
\t{{
\t\tOFFSET 0.0 0.0 10.0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{{
\t\t\tOFFSET 0.0 5.0 0.0
\t\t}}
\t}}
}}
MOTION
Frames: 1
Frame Time: 0.04
0.5 -1.0 2.0 {a} {b} {c} 30.0 -45.0 60.0
"""


@pytest.mark.parametrize("order", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"])
def test_bvh_channel_order_and_y_up_conversion_against_scipy(order):
    """Channels compose about local axes in file order (SciPy intrinsic Euler); z-up = C * y-up."""
    a, b, c = 20.0, -35.0, 110.0
    text = ONE_JOINT.format(order=" ".join(ax + "rotation" for ax in order), a=a, b=b, c=c)
    clip = sk.read_bvh(text, scale=0.01)
    C = sk.BVH_TO_Z_UP
    r_root = Rotation.from_euler(order, [a, b, c], degrees=True)  # upper case: intrinsic
    r_arm = Rotation.from_euler("ZXY", [30.0, -45.0, 60.0], degrees=True)
    conj = Rotation.from_matrix(C)
    assert_quat_close(clip.local_rotations[0, 0],
                      (conj * r_root * conj.inv()).as_quat(scalar_first=True), atol=1e-12)
    assert_quat_close(clip.local_rotations[0, 1],
                      (conj * r_arm * conj.inv()).as_quat(scalar_first=True), atol=1e-12)
    assert_array_close(clip.skeleton.offsets, 0.01 * np.array([[1, 2, 3], [0, 0, 10], [0, 5, 0]]) @ C.T,
                       atol=1e-15)
    assert_array_close(clip.root_translation[0], C @ (0.01 * np.array([0.5, -1.0, 2.0])), atol=1e-15)
    # World positions in y-up computed directly, then rotated, equal the z-up FK.
    p_root = 0.01 * np.array([1.5, 1.0, 5.0])
    p_arm = p_root + r_root.apply(0.01 * np.array([0, 0, 10.0]))
    p_end = p_arm + (r_root * r_arm).apply(0.01 * np.array([0, 5.0, 0]))
    _, pos = sk.clip_forward_kinematics(clip)
    assert_array_close(pos[0], np.stack([p_root, p_arm, p_end]) @ C.T, atol=1e-14)
    assert clip.skeleton.names == ("Root", "Arm", "Arm_end") and clip.frame_time == 0.04


def test_bvh_write_read_round_trip_any_channel_order():
    """write -> read returns the clip (1e-6 deg) for random orders, 1- and 0-channel joints."""
    rng = np.random.default_rng(5)
    n = 9
    parents, offsets = _random_dfs_tree(rng, n)
    orders = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
    channels = [("Yposition", "Zrotation", "Xposition", "Yrotation", "Xrotation", "Zposition")]
    single = {}
    for j in range(1, n):
        kind = j % 4
        if kind == 0:
            channels.append(())
        elif kind == 1:
            axis = "XYZ"[j % 3]
            single[j] = np.eye(3)[j % 3]
            channels.append((axis + "rotation",))
        else:
            channels.append(tuple(ax + "rotation" for ax in orders[j % 6]))
    names = [f"j{j}" for j in range(n)]
    has_child = np.zeros(n, bool)
    has_child[parents[1:]] = True
    for j in range(1, n):  # channel-less leaves must be named <parent>_end
        if not channels[j] and not has_child[j]:
            names[j] = names[parents[j]] + "_end"
    skel = sk.Skeleton.create(names, parents, np.round(offsets, 6), channels=channels)
    frames = 7
    q = _random_quats(rng, (frames, n))
    # Constrain joints to what their channels can express.
    C = sk.BVH_TO_Z_UP
    for j in range(1, n):
        if not channels[j]:
            q[:, j] = [1.0, 0, 0, 0]
        elif j in single:
            angle = rng.uniform(-3, 3, frames)
            axis_z = C @ single[j]  # the BVH axis seen in z-up
            q[:, j] = Rotation.from_rotvec(angle[:, None] * axis_z).as_quat(scalar_first=True)
    clip = sk.Clip.create(skel, q, rng.normal(size=(frames, 3)), 1 / 24)
    text = sk.bvh_text(clip, scale=0.01)
    back = sk.read_bvh(text, scale=0.01)
    assert back.skeleton.equals(skel, atol=1e-8)
    assert_quat_close(back.local_rotations, clip.local_rotations, atol=1e-7)
    assert_array_close(back.root_translation, clip.root_translation, atol=1e-8)
    assert sk.bvh_text(back, scale=0.01) == text


@pytest.mark.parametrize("name", sk.CLIP_NAMES)
def test_shipped_clips_are_what_the_generator_writes(name):
    """animlib/data/skeleton_<name>.bvh == write_bvh(make_clip(name)), and re-reading is exact."""
    import importlib.resources
    shipped = (importlib.resources.files("animlib") / "data" / f"skeleton_{name}.bvh").read_text()
    generated = sk.make_clip(name)
    assert sk.bvh_text(generated) == shipped
    loaded = sk.load_clip(name)
    assert sk.bvh_text(loaded) == shipped
    assert_quat_close(loaded.local_rotations, generated.local_rotations, atol=1e-7)
    assert loaded.skeleton.equals(generated.skeleton, atol=1e-12)


@pytest.mark.parametrize("name", sk.CLIP_NAMES)
def test_clips_stay_on_or_above_the_ground_with_rigid_bones(name):
    """Feet never go below z = 0 (1e-6 m), bone lengths stay those of the skeleton."""
    clip = sk.load_clip(name)
    _, pos = sk.clip_forward_kinematics(clip)
    assert pos[..., 2].min() >= -1e-6
    parents = clip.skeleton.parents
    lengths = np.linalg.norm(pos[:, 1:] - pos[:, parents[1:]], axis=-1)
    assert_array_close(lengths, np.broadcast_to(clip.skeleton.bone_lengths()[1:], lengths.shape),
                       atol=1e-9)


def test_walk_and_run_cycles_are_periodic():
    """First and last frame of a cycle have the same pose (root advanced by one stride)."""
    for name in ("walk", "run"):
        clip = sk.make_clip(name)
        assert_quat_close(clip.local_rotations[-1], clip.local_rotations[0], atol=1e-9)
        assert abs(clip.root_translation[-1, 2] - clip.root_translation[0, 2]) < 1e-9
        assert clip.root_translation[-1, 0] > clip.root_translation[0, 0] + 0.5


def _broken(text, old, new):
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize("old, new, match", [
    ("OFFSET 0.0 0.0 10.0", "OFFSET 0.0 x 10.0", r"line 8: expected a number for OFFSET, got 'x'"),
    ("CHANNELS 3 Zrotation", "CHANNELS 3 Wrotation", r"line 9: unknown channel 'Wrotation'"),
    ("CHANNELS 3 Zrotation Xrotation Yrotation",
     "CHANNELS 3 Zrotation Xposition Yrotation", r"line 9: position channel 'Xposition' off"),
    ("Frames: 1", "Frames: 2", r"line 19: expected 2 frames of 9 channel values, got 9 values"),
    ("30.0 -45.0", "30.0 abc", r"line 19: expected a number in the motion, got 'abc'"),
    ("\t}\n}\nMOTION", "\t}\nMOTION", r"line 15: expected JOINT, End or '}', got 'MOTION'"),
    ("HIERARCHY\nROOT", "HIERARCHY\nROOOT", r"line 2: expected 'ROOT', got 'ROOOT'"),
    ("Frame Time: 0.04", "Frame Time: -1", r"line 18: expected a frame time > 0"),
    ("0.5 -1.0 2.0", "0.5 nan 2.0", r"line 19: expected finite motion values, got nan"),
])
def test_malformed_bvh_reports_line_numbers(old, new, match):
    """Every malformed file raises ValueError naming the line of the fault."""
    text = ONE_JOINT.format(order="Zrotation Xrotation Yrotation", a=1, b=2, c=3)
    with pytest.raises(ValueError, match=match):
        sk.read_bvh(_broken(text, old, new))


def test_malformed_bvh_truncated_and_bad_sources():
    """A truncated file reports the end of file; bad sources and scales are rejected."""
    text = ONE_JOINT.format(order="Zrotation Xrotation Yrotation", a=1, b=2, c=3)
    with pytest.raises(ValueError, match=r"line 7: unexpected end of file"):
        sk.read_bvh("\n".join(text.splitlines()[:7]))
    two = _broken(text, "0.5 -1.0 2.0 1 2 3 30.0 -45.0 60.0", "0.5 -1.0 2.0 1 2 3\n30.0 -45.0 60.0")
    with pytest.raises(ValueError, match=r"line 19: frame 0 does not fill one line"):
        sk.read_bvh(two)
    with pytest.raises(TypeError, match=r"`source` to be a path, a file or BVH text"):
        sk.read_bvh(42)
    with pytest.raises(ValueError, match=r"`scale` > 0.0"):
        sk.read_bvh(text, scale=0.0)
    clip = sk.read_bvh(io.StringIO(text))
    assert clip.n_frames == 1
    with pytest.raises(ValueError, match=r"2 rotation channels"):
        skel = sk.Skeleton.create(["a", "a_end"], [-1, 0], np.ones((2, 3)),
                                  channels=[("Xrotation", "Yrotation"), ()])
        sk.bvh_text(sk.Clip.create(skel, np.tile([1.0, 0, 0, 0], (1, 2, 1)), np.zeros((1, 3)), 1.0))


def test_bvh_file_path_round_trip(tmp_path):
    """write_bvh to a path and read_bvh from it give the same text."""
    clip = sk.make_clip("jump")
    path = tmp_path / "jump.bvh"
    sk.write_bvh(clip, path)
    assert sk.bvh_text(sk.read_bvh(path)) == path.read_text()


def test_check_parents_large_trees_and_long_cycles():
    """A 5000-joint chain is a tree; a cycle of 5000 joints hanging off a root is found."""
    n = 5000
    chain = np.arange(-1, n - 1)
    assert np.array_equal(sk.check_parents(chain), chain)
    cycle = np.concatenate([[-1], np.arange(2, n), [1]])  # 1 -> 2 -> ... -> n-1 -> 1
    with pytest.raises(ValueError, match=r"cycle through joints \[1, 2, 3"):
        sk.check_parents(cycle)
