"""Motion graphs: Kovar's closed-form alignment, the all-pairs distance, transitions, pruning, walks."""

from importlib.resources import files

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from animlib.motion_graph import (
    align_frames,
    blend_transition,
    blend_weights,
    build_graph,
    distance_matrix,
    find_transitions,
    follow_path,
    make_turning_walk,
    random_walk,
    walk_motion,
)
from animlib.rotations import quat_rotate
from animlib.skeleton import (
    Clip,
    Skeleton,
    clip_forward_kinematics,
    forward_kinematics,
    load_clip,
    read_bvh,
    write_bvh,
)


def _rz(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _objective(params, a, b, w):
    theta, tx, ty = params
    moved = b @ _rz(theta).T + np.array([tx, ty, 0.0])
    return float(np.sum(w[None, :] * np.sum((a - moved) ** 2, axis=-1)))


@pytest.fixture(scope="module")
def graph():
    """A graph over straight and turning walks (built once)."""
    return build_graph([make_turning_walk(r) for r in (0.0, 0.5, -0.5, 1.0, -1.0)], window=5)


def test_alignment_recovers_a_known_rigid_motion():
    """A copy turned about z and moved in the ground plane is aligned back to distance 0."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        a = rng.normal(size=(5, 7, 3))
        theta = rng.uniform(-np.pi, np.pi)
        shift = np.array([*rng.normal(size=2), 0.0])
        b = (a - shift) @ _rz(theta)  # b = R^-1 (a - t): R b + t = a
        found, tx, ty, distance = align_frames(a, b)
        assert np.isclose(np.angle(np.exp(1j * (found - theta))), 0.0, atol=1e-10)
        np.testing.assert_allclose([tx, ty], shift[:2], atol=1e-10)
        assert distance < 1e-18


def test_alignment_is_the_minimiser():
    """The closed form equals a numerical minimiser of Kovar's objective, for random weights."""
    rng = np.random.default_rng(2)
    for _ in range(10):
        a, b = rng.normal(size=(2, 4, 6, 3))
        w = rng.uniform(0.1, 2.0, 6)
        theta, tx, ty, distance = align_frames(a, b, w)
        assert np.isclose(distance, _objective((theta, tx, ty), a, b, w), rtol=1e-12)
        best = min((minimize(_objective, x0, args=(a, b, w), method="BFGS", options={"gtol": 1e-10})
                    for x0 in ([0, 0, 0], [np.pi / 2, 0, 0], [np.pi, 0, 0], [-np.pi / 2, 0, 0])),
                   key=lambda r: r.fun)
        assert distance <= best.fun + 1e-9
        assert np.isclose(distance, best.fun, rtol=1e-7, atol=1e-10)


def test_distance_matrix_equals_pairwise_alignment():
    """Every entry of the vectorised matrix is align_frames of its two windows."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(12, 5, 3))
    b = rng.normal(size=(9, 5, 3))
    w = rng.uniform(0.5, 1.5, 5)
    d, theta, tx, ty = distance_matrix(a, b, window=3, weights=w, return_alignment=True)
    assert d.shape == (10, 7)
    for i in range(10):
        for j in range(7):
            ref = align_frames(a[i:i + 3], b[j:j + 3], w)
            assert np.isclose(d[i, j], ref[3], rtol=1e-9, atol=1e-9)
            assert np.isclose(np.cos(theta[i, j] - ref[0]), 1.0)
            np.testing.assert_allclose([tx[i, j], ty[i, j]], ref[1:3], atol=1e-9)


def test_distance_is_invariant_to_ground_plane_motion_of_either_motion():
    """Turning and moving one whole motion about z leaves D unchanged (the point of the alignment)."""
    _, positions = clip_forward_kinematics(load_clip("walk"))
    moved = positions @ _rz(1.1).T + np.array([3.0, -2.0, 0.0])
    np.testing.assert_allclose(distance_matrix(positions, moved, 4), distance_matrix(positions, window=4),
                               atol=1e-9)


def test_find_transitions_returns_local_minima_below_threshold():
    """Each returned pair is below the threshold and minimal in its 3x3 neighbourhood."""
    rng = np.random.default_rng(4)
    d = rng.uniform(0.0, 1.0, (30, 30))
    pairs = find_transitions(d, 0.3, exclude_diagonal=2)
    assert len(pairs)
    for i, j in pairs:
        assert d[i, j] <= 0.3 and abs(i - j) > 2
        assert d[i, j] == d[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2].min()
    brute = [(i, j) for i in range(30) for j in range(30) if d[i, j] <= 0.3 and abs(i - j) > 2
             and d[i, j] == d[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2].min()]
    assert sorted(map(tuple, pairs.tolist())) == sorted(brute)


def test_blend_weights_fall_smoothly_from_one_to_zero():
    """alpha(p) decreases to 0 at the last frame, and equals the cubic at p = -1 (1) and midway."""
    for k in (1, 3, 10):
        alpha = blend_weights(k)
        assert alpha[-1] == 0.0 and np.all(np.diff(alpha) <= 0)
    assert np.isclose(blend_weights(2)[0], 0.5)


def test_blend_of_a_clip_with_itself_is_the_clip():
    """Blending a window into the same window changes nothing (alignment is the identity)."""
    walk = load_clip("walk")
    rotations, root, (theta, tx, ty) = blend_transition(walk, 3, walk, 3, 6)
    assert abs(theta) < 1e-9 and abs(tx) < 1e-9 and abs(ty) < 1e-9
    np.testing.assert_allclose(np.abs(np.sum(rotations * walk.local_rotations[3:9], axis=-1)), 1.0,
                               atol=1e-9)
    np.testing.assert_allclose(root, walk.root_translation[3:9], atol=1e-12)


def test_graph_is_strongly_connected_and_edges_are_valid(graph):
    """After pruning, every node reaches every other; each transition's cost is its windows' distance."""
    n = graph.n_nodes
    src = np.concatenate([np.full(len(s), i) for i, s in enumerate(graph.successors)])
    dst = np.concatenate(graph.successors)
    adjacency = coo_matrix((np.ones(src.size), (src, dst)), shape=(n, n))
    count, _ = connected_components(adjacency, directed=True, connection="strong")
    assert count == 1
    assert all(len(s) >= 1 for s in graph.successors), "no dead ends"
    k = graph.window
    for (a, b), cost in zip(graph.transitions[:20], graph.cost[:20]):
        ca, cb = graph.clips[graph.frame_clip[a]], graph.clips[graph.frame_clip[b]]
        fa, fb = graph.frame_index[a] - k + 1, graph.frame_index[b] - k
        _, pa = clip_forward_kinematics(ca)
        _, pb = clip_forward_kinematics(cb)
        assert np.isclose(align_frames(pa[fa:fa + k], pb[fb:fb + k])[3], cost, rtol=1e-6, atol=1e-9)
        assert graph.transition(a, b) >= 0 and graph.transition(a, a) == -1


def test_random_walk_follows_edges(graph):
    """A random walk only takes edges of the graph and does take transitions."""
    walk = random_walk(graph, 400, rng=5, transition_probability=0.3)
    assert all(b in graph.successors[a] for a, b in zip(walk[:-1], walk[1:]))
    jumps = sum(graph.play_on(a) != b for a, b in zip(walk[:-1], walk[1:]))
    assert jumps > 5


def test_walk_motion_is_continuous_across_transitions(graph):
    """The blended, aligned walk has no jump of the root larger than a normal step."""
    walk = random_walk(graph, 300, rng=6, transition_probability=0.3)
    rotations, root = walk_motion(graph, walk)
    steps = np.linalg.norm(np.diff(root[:, :2], axis=0), axis=1)
    assert steps.max() < 3 * np.median(steps)
    skeleton = graph.clips[0].skeleton
    _, joints = forward_kinematics(skeleton.parents, skeleton.offsets, rotations, root)
    joint_steps = np.linalg.norm(np.diff(joints, axis=0), axis=-1).max(axis=1)
    assert joint_steps.max() < 0.15  # m per frame at 30 fps: no popping


def test_follow_path_stays_on_a_drawn_path(graph):
    """Path synthesis follows a straight-then-curved path to within a few centimetres."""
    path = np.array([[0.0, 0.0], [3.0, 0.0], [5.0, 2.0]])
    walk, error, origin = follow_path(graph, path, graph.first_node(0))
    assert error < 0.05
    _, root = walk_motion(graph, walk, origin)
    offset = graph.clips[0].skeleton.offsets[0]
    xy = root[:, :2] + offset[:2]
    # every root position is near the polyline
    seg_a, seg_b = path[:-1], path[1:]
    d = seg_b - seg_a
    t = np.clip(np.einsum("fsk,sk->fs", xy[:, None] - seg_a[None], d) / np.sum(d * d, axis=1), 0, 1)
    nearest = np.min(np.linalg.norm(xy[:, None] - (seg_a + t[..., None] * d), axis=-1), axis=1)
    assert nearest.max() < 0.5


def test_turning_walk_turns_at_its_rate():
    """The root's heading changes by turn_rate * duration; turn 0 is the repeated straight walk."""
    clip = make_turning_walk(0.8, cycles=3)
    forward = quat_rotate(clip.local_rotations[:, 0], np.array([1.0, 0.0, 0.0]))
    heading = np.unwrap(np.arctan2(forward[:, 1], forward[:, 0]))
    duration = (clip.n_frames - 1) * clip.frame_time
    assert np.isclose(heading[-1] - heading[0], 0.8 * duration, atol=1e-9)
    straight = make_turning_walk(0.0, cycles=2)
    walk = load_clip("walk")
    np.testing.assert_allclose(straight.root_translation[:walk.n_frames], walk.root_translation, atol=1e-4)


def test_bad_input_is_named():
    """Wrong shapes, negative weights, windows out of range, other skeletons: clear errors."""
    a = np.zeros((3, 4, 3))
    with pytest.raises(ValueError, match="`points_b`"):
        align_frames(a, np.zeros((3, 5, 3)))
    with pytest.raises(ValueError, match="`weights` >= 0"):
        align_frames(a, a, [1.0, -1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="`points_a` to be finite"):
        align_frames(np.full((3, 4, 3), np.nan), a)
    with pytest.raises(ValueError, match="`window`"):
        distance_matrix(a, window=4)
    with pytest.raises(ValueError, match="`threshold`"):
        find_transitions(np.zeros((3, 3)), -1.0)
    with pytest.raises(ValueError, match="`clips`"):
        build_graph([])
    with pytest.raises(ValueError, match="`path`"):
        follow_path(build_graph([make_turning_walk(0.0)], window=5), np.zeros((1, 2)), 0)


def test_graph_of_bvh_clips_of_two_skeletons_is_refused(tmp_path):
    """A shipped BVH walk and a BVH written for a 1.3x taller character cannot share one motion graph."""
    walk = load_clip("walk")
    tall = Skeleton.create(walk.skeleton.names, walk.skeleton.parents, walk.skeleton.offsets * [1.0, 1.0, 1.3],
                           walk.skeleton.rest_rotations, walk.skeleton.channels, walk.skeleton.limits)
    path = tmp_path / "tall_walk.bvh"
    write_bvh(Clip.create(tall, walk.local_rotations, walk.root_translation, walk.frame_time, name="tall"), path)
    shipped = read_bvh(files("animlib") / "data" / "skeleton_walk.bvh")
    other = read_bvh(path)
    assert other.skeleton.names == shipped.skeleton.names            # same joints, other proportions
    assert build_graph([walk, shipped], window=5, quantile=0.5).n_nodes > 0   # one skeleton: accepted
    with pytest.raises(ValueError, match="Expected clips of one skeleton"):
        build_graph([shipped, other], window=5)
