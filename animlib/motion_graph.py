r"""Motion graphs (运动图; Kovar, Gleicher & Pighin 2002).

A motion graph joins captured clips at frames where two poses are alike, so that
walks through the graph are new, continuous motions (the sheet: "each clip is a piece
of the graph, the links are decided by the similarity of poses and velocities, and a
path through the graph gives a new animation without recording anything new").

The pieces, in the order a student meets them:

1. :func:`align_frames` -- the distance between two windows of frames after the
   best rigid motion of the ground plane (Kovar's closed form):

   .. math::

       D(i, j) = \min_{\theta, x_0, y_0} \sum_k w_k \,\bigl|p_{i,k} -
       T_{\theta, x_0, y_0}\, p_{j,k}\bigr|^2 ,

   :math:`T` a rotation by :math:`\theta` about the vertical axis :math:`z` (the
   course's up axis) followed by a translation :math:`(x_0, y_0)` in the ground plane,
   the sum over the joints :math:`k` of every frame of the window (the window is what
   makes velocities match as well as poses). With the weighted centroids
   :math:`\bar a, \bar b` and centred ground-plane coordinates :math:`a', b'`,

   .. math::

       \theta = \operatorname{atan2}\Bigl(\sum w (a'_y b'_x - a'_x b'_y),\;
                \sum w (a'_x b'_x + a'_y b'_y)\Bigr), \qquad
       (x_0, y_0) = \bar a - R_\theta \bar b

   (the paper writes it y-up, with :math:`x` and :math:`z`; it is the same formula).
2. :func:`distance_matrix` -- :math:`D(i, j)` for every pair of frames of two
   motions, as a handful of matrix products (no loop over pairs).
3. :func:`find_transitions` -- local minima of :math:`D` below a threshold.
4. :func:`blend_transition` -- the transition motion: frames of the second motion
   aligned to the first, joint rotations blended by slerp with Kovar's weights
   :math:`\alpha(p) = 2(\tfrac{p+1}{k})^3 - 3(\tfrac{p+1}{k})^2 + 1`.
5. :func:`build_graph` -- a frame-level graph (each frame to the next of its clip,
   plus the transitions), pruned to its largest strongly connected component
   (``scipy.sparse.csgraph``) so that no walk runs into a dead end.
6. :func:`random_walk` and :func:`follow_path` -- new motions: a random walk, and a
   branch-and-bound search for the walk whose root follows a drawn path.

Positions are in metres, z-up; motions are :class:`animlib.skeleton.Clip` objects.
The chapter notebook is ``course/12_motion.ipynb``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from animlib._validation import check_array, check_rng, check_scalar
from animlib.rotations import quat_from_axis_angle, quat_multiply, quat_rotate, slerp

__all__ = [
    "align_frames",
    "distance_matrix",
    "find_transitions",
    "blend_weights",
    "blend_transition",
    "MotionGraph",
    "build_graph",
    "random_walk",
    "walk_motion",
    "follow_path",
    "make_turning_walk",
]


# ------------------------------------------------------------------ alignment
def _rotate_xy(points, theta):
    c, s = np.cos(theta), np.sin(theta)
    x, y = points[..., 0], points[..., 1]
    return np.stack([c * x - s * y, s * x + c * y, points[..., 2]], axis=-1)


def align_frames(points_a, points_b, weights=None):
    r"""The best ground-plane rigid motion of ``points_b`` onto ``points_a`` and the distance left.

    Kovar, Gleicher & Pighin's closed form (see the module docstring):

    .. math::

        \min_{\theta, t_x, t_y} \sum_{f, k} w_k \,\bigl|a_{f,k} -
        (R_z(\theta)\, b_{f,k} + (t_x, t_y, 0))\bigr|^2 .

    Parameters
    ----------
    points_a, points_b : array_like, shape (W, K, 3)
        A window of ``W`` frames of ``K`` joint positions each (m, z-up); a single
        frame ``(K, 3)`` is a window of one.
    weights : array_like, shape (K,), optional
        Non-negative joint weights :math:`w_k` (not all zero); ones by default.

    Returns
    -------
    theta : float
        Rotation about z (rad, in :math:`(-\pi, \pi]`) applied to ``points_b``.
    tx, ty : float
        Translation in the ground plane applied after the rotation (m).
    distance : float
        The minimum of the weighted sum of squared distances (m²).

    Raises
    ------
    ValueError
        If the shapes differ, a value is not finite, or a weight is negative, or all
        weights are zero.

    See Also
    --------
    distance_matrix : the same for every pair of windows of two motions.
    course/12_motion.ipynb : the motion graphs chapter.

    Examples
    --------
    A copy turned by 0.5 rad and moved is aligned back exactly:

    >>> rng = np.random.default_rng(0)
    >>> a = rng.normal(size=(4, 6, 3))
    >>> c, s = np.cos(0.5), np.sin(0.5)
    >>> b = a @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T + [1.0, 2.0, 0.0]
    >>> theta, tx, ty, d = align_frames(a, b)
    >>> round(theta, 6), bool(d < 1e-20)
    (-0.5, True)
    """
    a = check_array(points_a, "points_a")
    b = check_array(points_b, "points_b")
    if a.ndim == 2:
        a = a[None]
    if b.ndim == 2:
        b = b[None]
    if a.ndim != 3 or a.shape[-1] != 3:
        raise ValueError(f"Expected `points_a` to have shape (W, K, 3), got {np.shape(points_a)}")
    if b.shape != a.shape:
        raise ValueError(f"Expected `points_b` to have the shape of `points_a` {a.shape}, got {b.shape}")
    if a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"Expected `points_a` to hold at least one frame and one joint, got {a.shape}")
    w = _check_weights(weights, a.shape[1])
    wf = np.broadcast_to(w, a.shape[:2])
    total = wf.sum()
    abar = np.einsum("fk,fkc->c", wf, a) / total
    bbar = np.einsum("fk,fkc->c", wf, b) / total
    ac, bc = a - abar, b - bbar
    p = np.einsum("fk,fk->", wf, ac[..., 0] * bc[..., 0] + ac[..., 1] * bc[..., 1])
    q = np.einsum("fk,fk->", wf, ac[..., 1] * bc[..., 0] - ac[..., 0] * bc[..., 1])
    theta = float(np.arctan2(q, p))
    rotated = _rotate_xy(bbar, theta)
    tx, ty = float(abar[0] - rotated[0]), float(abar[1] - rotated[1])
    moved = _rotate_xy(b, theta) + np.array([tx, ty, 0.0])
    distance = float(np.einsum("fk,fk->", wf, np.sum((a - moved) ** 2, axis=-1)))
    return theta, tx, ty, distance


def _check_weights(weights, n_joints):
    if weights is None:
        return np.ones(n_joints)
    w = check_array(weights, "weights", shape=(n_joints,))
    if np.any(w < 0):
        raise ValueError(f"Expected `weights` >= 0, got negative weights at joints {np.flatnonzero(w < 0).tolist()}")
    if not np.any(w > 0):
        raise ValueError("Expected `weights` to have at least one positive weight, got all zeros")
    return w


def _windows(points, window):
    """(F - W + 1, W * K, 3) stacked windows of a (F, K, 3) motion."""
    f, k, _ = points.shape
    idx = np.arange(f - window + 1)[:, None] + np.arange(window)[None, :]
    return points[idx].reshape(f - window + 1, window * k, 3)


def distance_matrix(points_a, points_b=None, window=10, weights=None, *, return_alignment=False):
    r"""Kovar's frame distance :math:`D(i, j)` for every pair of windows of two motions.

    .. math::

        D(i, j) = \min_{\theta, t_x, t_y} \sum_{f = 0}^{W - 1} \sum_k w_k \,\bigl|a_{i+f,k} -
        (R_z(\theta)\, b_{j+f,k} + (t_x, t_y, 0))\bigr|^2

    ``D[i, j]`` is :func:`align_frames` of the windows ``points_a[i:i+window]`` and
    ``points_b[j:j+window]``. All pairs are computed at once from weighted cross sums
    of the stacked windows (six matrix products of size
    ``(F_a, W K) x (W K, F_b)``), then the closed form; nothing loops over pairs.

    Parameters
    ----------
    points_a : array_like, shape (F_a, K, 3)
        Joint positions per frame (m, z-up).
    points_b : array_like, shape (F_b, K, 3), optional
        The second motion (``points_a`` itself by default).
    window : int
        Frames per window, ``1 <= window <= min(F_a, F_b)``.
    weights : array_like, shape (K,), optional
        Joint weights (ones by default).
    return_alignment : bool
        Also return the optimal ``theta``, ``tx``, ``ty`` of every pair.

    Returns
    -------
    D : numpy.ndarray, shape (F_a - window + 1, F_b - window + 1)
        Distances (m²), >= 0.
    theta, tx, ty : numpy.ndarray, same shape, optional
        The alignment of window ``j`` of ``points_b`` onto window ``i`` of ``points_a``.

    Raises
    ------
    ValueError
        If a shape is wrong, the motions have different joint counts, ``window`` is out
        of range, or a value is not finite.

    See Also
    --------
    align_frames, find_transitions
    course/12_motion.ipynb : the motion graphs chapter.

    Examples
    --------
    >>> from animlib.skeleton import clip_forward_kinematics, load_clip
    >>> _, positions = clip_forward_kinematics(load_clip("walk"))
    >>> D = distance_matrix(positions, window=5)
    >>> D.shape, bool(np.allclose(np.diag(D), 0.0, atol=1e-9))
    ((27, 27), True)
    """
    a = check_array(points_a, "points_a", shape=(None, None, 3))
    b = a if points_b is None else check_array(points_b, "points_b", shape=(None, None, 3))
    if b.shape[1] != a.shape[1]:
        raise ValueError(
            f"Expected `points_b` to have the joint count of `points_a` ({a.shape[1]}), got {b.shape[1]}")
    window = check_scalar(window, "window", low=1, integer=True)
    if window > min(a.shape[0], b.shape[0]):
        raise ValueError(
            f"Expected `window` <= the number of frames ({min(a.shape[0], b.shape[0])}), got {window}")
    w = _check_weights(weights, a.shape[1])
    wa, wb = _windows(a, window), _windows(b, window)
    ww = np.tile(w, window)                       # weight of each (frame, joint) column
    total = ww.sum()
    abar = np.einsum("m,imc->ic", ww, wa) / total  # (Na, 3)
    bbar = np.einsum("m,jmc->jc", ww, wb) / total  # (Nb, 3)
    wa_w = wa * ww[None, :, None]
    sxx = wa_w[..., 0] @ wb[..., 0].T
    syy = wa_w[..., 1] @ wb[..., 1].T
    sxy = wa_w[..., 0] @ wb[..., 1].T
    syx = wa_w[..., 1] @ wb[..., 0].T
    szz = wa_w[..., 2] @ wb[..., 2].T
    # centred cross sums: sum w (a - abar)(b - bbar) = S - W abar bbar
    p = (sxx + syy) - total * (np.outer(abar[:, 0], bbar[:, 0]) + np.outer(abar[:, 1], bbar[:, 1]))
    q = (syx - sxy) - total * (np.outer(abar[:, 1], bbar[:, 0]) - np.outer(abar[:, 0], bbar[:, 1]))
    norm_a = np.einsum("m,imc->i", ww, wa[..., :2] ** 2) - total * np.sum(abar[:, :2] ** 2, axis=1)
    norm_b = np.einsum("m,jmc->j", ww, wb[..., :2] ** 2) - total * np.sum(bbar[:, :2] ** 2, axis=1)
    vertical = (np.einsum("m,im->i", ww, wa[..., 2] ** 2)[:, None]
                + np.einsum("m,jm->j", ww, wb[..., 2] ** 2)[None, :] - 2.0 * szz)
    distance = norm_a[:, None] + norm_b[None, :] - 2.0 * np.hypot(p, q) + vertical
    distance = np.maximum(distance, 0.0)  # round-off of the expanded sums
    if not return_alignment:
        return distance
    theta = np.arctan2(q, p)
    c, s = np.cos(theta), np.sin(theta)
    tx = abar[:, 0][:, None] - (c * bbar[:, 0][None, :] - s * bbar[:, 1][None, :])
    ty = abar[:, 1][:, None] - (s * bbar[:, 0][None, :] + c * bbar[:, 1][None, :])
    return distance, theta, tx, ty


def find_transitions(distances, threshold, *, exclude_diagonal=0):
    """Candidate transitions: local minima of a distance matrix below ``threshold``.

    A pair ``(i, j)`` is a candidate when ``D[i, j] <= threshold`` and no entry of
    its 3 x 3 neighbourhood is smaller (Kovar et al. keep only local minima, since
    neighbouring pairs describe the same transition).

    Parameters
    ----------
    distances : array_like, shape (M, N)
        A matrix from :func:`distance_matrix` (m²), >= 0.
    threshold : float
        Largest accepted distance (m², >= 0).
    exclude_diagonal : int
        Ignore pairs with ``|i - j| <= exclude_diagonal`` (for a motion against
        itself: a jump to the same or a neighbouring frame is not a transition).
        Negative: keep everything.

    Returns
    -------
    numpy.ndarray, shape (n, 2) of int
        The ``(i, j)`` pairs, sorted by distance.

    Raises
    ------
    ValueError
        If ``distances`` is not a finite non-negative 2-D array or ``threshold < 0``.

    See Also
    --------
    distance_matrix, build_graph
    course/12_motion.ipynb : the motion graphs chapter.

    Examples
    --------
    >>> D = np.array([[0.0, 5.0, 5.0], [5.0, 3.0, 0.5], [5.0, 0.2, 4.0]])
    >>> find_transitions(D, 1.0, exclude_diagonal=0).tolist()
    [[2, 1]]
    """
    d = check_array(distances, "distances", shape=(None, None))
    if np.any(d < 0):
        raise ValueError("Expected `distances` >= 0, got negative entries")
    threshold = check_scalar(threshold, "threshold", low=0.0)
    exclude = check_scalar(exclude_diagonal, "exclude_diagonal", integer=True)
    padded = np.pad(d, 1, constant_values=np.inf)
    neighbourhood = np.min(np.stack([padded[1 + di:1 + di + d.shape[0], 1 + dj:1 + dj + d.shape[1]]
                                     for di in (-1, 0, 1) for dj in (-1, 0, 1)]), axis=0)
    keep = (d <= threshold) & (d <= neighbourhood)
    if exclude >= 0:
        i, j = np.indices(d.shape)
        keep &= np.abs(i - j) > exclude
    pairs = np.argwhere(keep)
    order = np.argsort(d[keep], kind="stable")
    return pairs[order].astype(np.int64)


# ------------------------------------------------------------------- blending
def blend_weights(window):
    r"""Kovar's blend weights :math:`\alpha(p) = 2(\frac{p+1}{k})^3 - 3(\frac{p+1}{k})^2 + 1`.

    .. math::

        \alpha(p) = 2\left(\frac{p+1}{k}\right)^3 - 3\left(\frac{p+1}{k}\right)^2 + 1,
        \qquad p = 0, \dots, k - 1

    Parameters
    ----------
    window : int
        Transition length :math:`k` in frames (>= 1).

    Returns
    -------
    numpy.ndarray, shape (window,)
        Weight of the outgoing motion at frames ``p = 0 .. k-1``: from near 1 to 0,
        with zero slope at both ends (C1 blending).

    Raises
    ------
    ValueError
        If ``window`` is not a positive integer.

    See Also
    --------
    blend_transition : the blend these weights drive.
    course/12_motion.ipynb : the motion graphs chapter.

    Examples
    --------
    >>> np.round(blend_weights(4), 4).tolist()
    [0.8438, 0.5, 0.1562, 0.0]
    """
    k = check_scalar(window, "window", low=1, integer=True)
    u = (np.arange(k) + 1.0) / k
    return 2 * u**3 - 3 * u**2 + 1


def _root_index(skeleton):
    return int(np.flatnonzero(skeleton.parents < 0)[0])


def _transform_root(local_rotations, root_translation, root_offset, root, theta, tx, ty):
    """Apply the ground-plane rigid motion (theta, tx, ty) to a pose sequence."""
    turn = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), theta)
    rotations = local_rotations.copy()
    rotations[:, root] = quat_multiply(turn, rotations[:, root])
    world_root = root_translation + root_offset
    moved = _rotate_xy(world_root, theta) + np.array([tx, ty, 0.0])
    return rotations, moved - root_offset


def blend_transition(clip_a, frame_a, clip_b, frame_b, window):
    """The transition motion from ``clip_a`` at ``frame_a`` into ``clip_b`` at ``frame_b``.

    .. math::

        r_p = (1 - \\alpha(p))\\, r^{B}_p + \\alpha(p)\\, r^{A}_p, \\qquad
        q_{p,j} = \\mathrm{slerp}(q^{B}_{p,j}, q^{A}_{p,j}, \\alpha(p))

    Frames ``clip_b[frame_b : frame_b + window]`` are aligned onto
    ``clip_a[frame_a : frame_a + window]`` with :func:`align_frames` (joint positions
    by forward kinematics), then blended frame by frame: the root position linearly
    and every joint rotation by slerp, with :func:`blend_weights` as the weight of
    ``clip_a``. The result runs on from the aligned ``clip_b``.

    Parameters
    ----------
    clip_a : animlib.skeleton.Clip
        The motion the transition leaves.
    frame_a : int
        First frame of its window.
    clip_b : animlib.skeleton.Clip
        The motion it enters (same skeleton).
    frame_b : int
        First frame of its window.
    window : int
        Transition length in frames (>= 1, both windows inside their clips).

    Returns
    -------
    local_rotations : numpy.ndarray, shape (window, J, 4)
        Blended local rotations (slerp with the weights of `blend_weights`), unit quaternions.
    root_translation : numpy.ndarray, shape (window, 3)
        Blended root translations, metres (``clip_b`` aligned to ``clip_a``).
    alignment : tuple (theta, tx, ty)
        The rigid motion applied to ``clip_b`` (to apply to the rest of it).

    Raises
    ------
    ValueError
        If the skeletons differ or a window leaves its clip.

    See Also
    --------
    build_graph, walk_motion
    course/12_motion.ipynb : the motion graphs chapter.

    Examples
    --------
    >>> from animlib.skeleton import load_clip
    >>> walk = load_clip("walk")
    >>> rotations, root, (theta, tx, ty) = blend_transition(walk, 0, walk, 0, 5)
    >>> rotations.shape, bool(np.allclose(root, walk.root_translation[:5]))
    ((5, 24, 4), True)
    """
    from animlib.skeleton import clip_forward_kinematics

    _check_same_skeleton(clip_a, clip_b)
    window = check_scalar(window, "window", low=1, integer=True)
    frame_a = _check_frame(frame_a, "frame_a", clip_a, window)
    frame_b = _check_frame(frame_b, "frame_b", clip_b, window)
    _, pa = clip_forward_kinematics(clip_a)
    _, pb = clip_forward_kinematics(clip_b)
    sa, sb = slice(frame_a, frame_a + window), slice(frame_b, frame_b + window)
    theta, tx, ty, _ = align_frames(pa[sa], pb[sb])
    skeleton = clip_a.skeleton
    root = _root_index(skeleton)
    rb, tb = _transform_root(clip_b.local_rotations[sb], clip_b.root_translation[sb],
                             skeleton.offsets[root], root, theta, tx, ty)
    alpha = blend_weights(window)
    ra = clip_a.local_rotations[sa]
    rotations = slerp(ra, rb, (1.0 - alpha)[:, None])
    translation = alpha[:, None] * clip_a.root_translation[sa] + (1.0 - alpha)[:, None] * tb
    return rotations, translation, (theta, tx, ty)


def _check_same_skeleton(*clips):
    first = clips[0].skeleton
    for clip in clips[1:]:
        if not first.equals(clip.skeleton, atol=1e-12):
            raise ValueError(
                f"Expected clips of one skeleton, got {clip.name or 'a clip'!r} with another skeleton "
                f"({clip.skeleton.n_joints} joints against {first.n_joints})")


def _check_frame(frame, name, clip, window):
    frame = check_scalar(frame, name, low=0, integer=True)
    if frame + window > clip.n_frames:
        raise ValueError(
            f"Expected `{name}` + window <= {clip.n_frames} frames of the clip, got {frame} + {window}")
    return frame


# ---------------------------------------------------------------------- graph
@dataclasses.dataclass(frozen=True, eq=False)
class MotionGraph:
    """A frame-level motion graph (plain data; build it with :func:`build_graph`).

    Attributes
    ----------
    clips : tuple of animlib.skeleton.Clip
        The motions whose frames are the nodes.
    frame_clip, frame_index : numpy.ndarray of int, shape (N,)
        Clip and frame of each graph node (a node is one frame of one clip).
    successors : tuple of numpy.ndarray
        ``successors[n]``: the nodes one step after node ``n`` -- the next frame of its
        clip and the targets of its transitions.
    transitions : numpy.ndarray, shape (T, 2) of int
        Transition edges ``(from node, to node)``, sorted by both. The edge from frame ``i + window - 1``
        of clip A to frame ``j + window`` of clip B comes from a small
        :math:`D(i, j)`: the last ``window`` frames played of A are blended into
        frames ``j .. j + window - 1`` of B, aligned, and B plays on.
    alignment : numpy.ndarray, shape (T, 3)
        ``(theta, tx, ty)``: the ground-plane motion that puts clip B onto clip A.
    cost : numpy.ndarray, shape (T,)
        :math:`D(i, j)` of each transition (m²).
    window : int
        Transition length in frames (the blend window).
    removed : int
        Nodes dropped by the pruning to the largest strongly connected component.

    See Also
    --------
    build_graph : build a graph from clips.
    random_walk, walk_motion, follow_path : motions from a graph.
    course/12_motion.ipynb : the motion graphs chapter.
    """

    clips: tuple
    frame_clip: np.ndarray
    frame_index: np.ndarray
    successors: tuple
    transitions: np.ndarray
    alignment: np.ndarray
    cost: np.ndarray
    window: int
    removed: int

    def __post_init__(self):
        for name in ("alignment", "cost"):
            check_array(getattr(self, name), name)  # finite, numeric

    @property
    def n_nodes(self):
        """Number of nodes (frames kept)."""
        return int(self.frame_clip.size)

    def node(self, clip, frame):
        """The node of ``frame`` of clip number ``clip`` (ValueError if it is not in the graph)."""
        hit = np.flatnonzero((self.frame_clip == clip) & (self.frame_index == frame))
        if hit.size == 0:
            raise ValueError(f"Expected a frame kept in the graph, got clip {clip} frame {frame}")
        return int(hit[0])

    def first_node(self, clip):
        """The earliest frame of clip number ``clip`` kept in the graph."""
        hit = np.flatnonzero(self.frame_clip == clip)
        if hit.size == 0:
            raise ValueError(f"Expected a clip with frames in the graph, got clip {clip} (pruned)")
        return int(hit[np.argmin(self.frame_index[hit])])

    def play_on(self, node):
        """The next frame of the same clip after ``node`` (or -1 at a clip's end)."""
        nxt = self.successors[node]
        same = nxt[(self.frame_clip[nxt] == self.frame_clip[node])
                   & (self.frame_index[nxt] == self.frame_index[node] + 1)]
        return int(same[0]) if same.size else -1

    def transition(self, a, b):
        """Index of the transition edge ``a -> b`` in :attr:`transitions` (or -1).

        A binary search: :func:`build_graph` stores the transitions sorted by
        ``(from node, to node)``.
        """
        keys = self.transitions[:, 0] * self.n_nodes + self.transitions[:, 1]
        key = int(a) * self.n_nodes + int(b)
        k = int(np.searchsorted(keys, key))
        return k if k < keys.size and keys[k] == key else -1


def build_graph(clips, window=10, threshold=None, weights=None, *, quantile=0.1, progress=False):
    """Build a motion graph: transitions at local minima of the frame distance, pruned.

    For every ordered pair of clips (a clip with itself included) :func:`distance_matrix`
    gives :math:`D`; :func:`find_transitions` keeps its local minima below ``threshold``
    (by default the ``quantile`` of all distances). Nodes are frames; each frame leads
    to the next of its clip, and a transition ``(i, j)`` adds the edge described in
    :class:`MotionGraph`. The graph is then pruned to its largest strongly connected
    component (``scipy.sparse.csgraph.connected_components(connection="strong")``),
    so that every walk can go on forever.

    Parameters
    ----------
    clips : sequence of animlib.skeleton.Clip
        Motions of one skeleton.
    window : int
        Frames per comparison window and blend (>= 1).
    threshold : float, optional
        Largest transition distance (m²).
    weights : array_like, shape (J,), optional
        Joint weights of the distance.
    quantile : float
        Default threshold as a quantile of all distances (0 < quantile <= 1).
    progress : bool
        A progress bar over the pairs of clips.

    Returns
    -------
    MotionGraph
        The graph pruned to its largest strongly connected component.

    Raises
    ------
    ValueError
        If ``clips`` is empty, the skeletons differ, a clip has fewer than
        ``2 * window`` frames, or nothing is left after the pruning.

    See Also
    --------
    random_walk, follow_path
    course/12_motion.ipynb : the motion graphs chapter.

    Examples
    --------
    >>> graph = build_graph([make_turning_walk(0.0), make_turning_walk(0.4)], window=5)
    >>> graph.n_nodes > 0 and len(graph.transitions) > 0
    True
    """
    from animlib._progress import progress_iter
    from animlib.skeleton import clip_forward_kinematics

    clips = tuple(clips)
    if not clips:
        raise ValueError("Expected `clips` to hold at least one clip, got none")
    _check_same_skeleton(*clips)
    window = check_scalar(window, "window", low=1, integer=True)
    quantile = check_scalar(quantile, "quantile", low=0.0, high=1.0, low_inclusive=False)
    for c, clip in enumerate(clips):
        if clip.n_frames < 2 * window:
            raise ValueError(
                f"Expected every clip of `clips` to have >= 2 * window = {2 * window} frames, "
                f"got {clip.n_frames} in clip {c}")
    positions = [clip_forward_kinematics(clip)[1] for clip in clips]
    starts = np.cumsum([0] + [clip.n_frames for clip in clips])
    pairs = [(a, b) for a in range(len(clips)) for b in range(len(clips))]
    blocks = {}
    for a, b in progress_iter(pairs, progress, total=len(pairs), desc="frame distances", unit="pair"):
        blocks[a, b] = distance_matrix(positions[a], positions[b], window, weights, return_alignment=True)
    if threshold is None:
        threshold = float(np.quantile(np.concatenate([blk[0].ravel() for blk in blocks.values()]), quantile))
    threshold = check_scalar(threshold, "threshold", low=0.0)
    src, dst, align, cost = [], [], [], []
    for (a, b), (d, theta, tx, ty) in blocks.items():
        found = find_transitions(d, threshold, exclude_diagonal=window if a == b else -1)
        found = found[found[:, 1] + window <= clips[b].n_frames - 1]
        src.append(starts[a] + found[:, 0] + window - 1)
        dst.append(starts[b] + found[:, 1] + window)
        align.append(np.column_stack([theta[tuple(found.T)], tx[tuple(found.T)], ty[tuple(found.T)]]))
        cost.append(d[tuple(found.T)])
    src, dst = np.concatenate(src).astype(np.int64), np.concatenate(dst).astype(np.int64)
    align, cost = np.concatenate(align).reshape(-1, 3), np.concatenate(cost)
    n = int(starts[-1])
    within = np.concatenate([np.arange(starts[c], starts[c + 1] - 1) for c in range(len(clips))])
    all_src = np.concatenate([within, src])
    all_dst = np.concatenate([within + 1, dst])
    adjacency = coo_matrix((np.ones(all_src.size), (all_src, all_dst)), shape=(n, n)).tocsr()
    _, labels = connected_components(adjacency, directed=True, connection="strong")
    keep = labels == np.argmax(np.bincount(labels))
    if keep.sum() < 2 or not np.any(keep[src] & keep[dst]):
        raise ValueError(
            "Expected transitions that join the clips into a cycle, got none after pruning: "
            "raise `threshold` (or `quantile`)")
    new_id = np.full(n, -1, dtype=np.int64)
    new_id[keep] = np.arange(keep.sum())
    frame_clip = np.repeat(np.arange(len(clips)), np.diff(starts))[keep]
    frame_index = np.concatenate([np.arange(clip.n_frames) for clip in clips])[keep]
    ok = keep[all_src] & keep[all_dst]
    s_k, d_k = new_id[all_src[ok]], new_id[all_dst[ok]]
    order = np.argsort(s_k, kind="stable")
    bounds = np.searchsorted(s_k[order], np.arange(keep.sum() + 1))
    successors = tuple(np.unique(d_k[order][bounds[m]:bounds[m + 1]]) for m in range(keep.sum()))
    t_ok = keep[src] & keep[dst]
    transitions = np.column_stack([new_id[src[t_ok]], new_id[dst[t_ok]]])
    order = np.lexsort((transitions[:, 1], transitions[:, 0]))  # MotionGraph.transition searches it
    return MotionGraph(clips, frame_clip, frame_index, successors, transitions[order],
                       align[t_ok][order], cost[t_ok][order], window, int(n - keep.sum()))


def random_walk(graph, n_frames, start=None, rng=None, *, transition_probability=0.2):
    """A random walk of ``n_frames`` nodes through a motion graph.

    At each node with a transition the walk takes one (chosen uniformly) with
    probability ``transition_probability``, else it plays on. The pruned graph has no
    dead end, so the walk never stops early.

    Parameters
    ----------
    graph : MotionGraph
        The graph to walk.
    n_frames : int
        Number of nodes in the walk (>= 1).
    start : int, optional
        First node (random by default).
    rng : None, int or numpy.random.Generator
        Seed or generator of the choices.
    transition_probability : float
        In [0, 1].

    Returns
    -------
    numpy.ndarray, shape (n_frames,) of int
        The visited nodes; consecutive nodes are joined by an edge of the graph.

    Raises
    ------
    ValueError
        If ``n_frames`` < 1, ``start`` is not a node or the probability is outside [0, 1].

    See Also
    --------
    walk_motion, follow_path
    course/12_motion.ipynb : the motion graphs chapter.

    Examples
    --------
    >>> graph = build_graph([make_turning_walk(0.0), make_turning_walk(0.4)], window=5)
    >>> walk = random_walk(graph, 100, rng=1)
    >>> walk.shape, all(b in graph.successors[a] for a, b in zip(walk[:-1], walk[1:]))
    ((100,), True)
    """
    n_frames = check_scalar(n_frames, "n_frames", low=1, integer=True)
    p = check_scalar(transition_probability, "transition_probability", low=0.0, high=1.0)
    rng = check_rng(rng)
    node = int(rng.integers(graph.n_nodes)) if start is None else check_scalar(
        start, "start", low=0, high=graph.n_nodes - 1, integer=True)
    walk = np.empty(n_frames, dtype=np.int64)
    for step in range(n_frames):  # sequential by nature
        walk[step] = node
        nxt = graph.play_on(node)
        jumps = graph.successors[node][graph.successors[node] != nxt]
        if jumps.size and (nxt < 0 or rng.random() < p):
            node = int(rng.choice(jumps))
        else:
            node = nxt
    return walk


def _compose(frame, alignment):
    """world <- piece(prev) composed with piece(prev) <- piece(next)."""
    theta_g, tx_g, ty_g = frame
    theta, tx, ty = alignment
    c, s = np.cos(theta_g), np.sin(theta_g)
    return (theta_g + theta, tx_g + c * tx - s * ty, ty_g + s * tx + c * ty)


def walk_motion(graph, walk, origin=(0.0, 0.0, 0.0)):
    """Poses and root trajectory of a walk through the graph, transitions aligned and blended.

    Every transition applies its ground-plane alignment to all that follows, and the
    ``window`` frames played before it are blended into the aligned target frames
    (Kovar's transition: slerp of every joint rotation, linear root, with
    :func:`blend_weights` as the weight of the outgoing clip).

    Parameters
    ----------
    graph : MotionGraph
        The graph the walk belongs to.
    walk : array_like of int, shape (F,)
        Nodes, consecutive ones joined by an edge.
    origin : tuple (theta, tx, ty)
        Ground-plane rigid motion of the first clip into the world (rad, m); the
        identity by default; :func:`follow_path` returns the one it used.

    Returns
    -------
    local_rotations : numpy.ndarray, shape (F, J, 4)
        Local joint rotations of every frame, unit quaternions (transitions blended).
    root_translation : numpy.ndarray, shape (F, 3)
        A pose sequence of the graph's skeleton (m, z-up).

    Raises
    ------
    ValueError
        If a node is out of range or two consecutive nodes are not joined.
    TypeError
        If ``walk`` does not hold integers.

    See Also
    --------
    random_walk, follow_path
    course/12_motion.ipynb : the motion graphs chapter.

    Examples
    --------
    >>> graph = build_graph([make_turning_walk(0.0), make_turning_walk(0.4)], window=5)
    >>> rotations, root = walk_motion(graph, random_walk(graph, 60, rng=2))
    >>> rotations.shape, root.shape
    ((60, 24, 4), (60, 3))
    """
    walk = check_array(walk, "walk", shape=(None,), dtype=None)
    if walk.size and not np.issubdtype(walk.dtype, np.integer):
        raise TypeError(f"Expected `walk` to hold integer nodes, got dtype {walk.dtype}")
    walk = walk.astype(np.int64)
    if walk.size and (walk.min() < 0 or walk.max() >= graph.n_nodes):
        raise ValueError(f"Expected `walk` to hold nodes 0..{graph.n_nodes - 1}, "
                         f"got [{walk.min()}, {walk.max()}]")
    skeleton = graph.clips[0].skeleton
    root = _root_index(skeleton)
    offset = skeleton.offsets[root]
    rotations = np.empty((walk.size, skeleton.n_joints, 4))
    translation = np.empty((walk.size, 3))
    origin = check_array(origin, "origin", shape=(3,))
    frame = tuple(float(v) for v in origin)
    last_jump = 0
    for step, node in enumerate(walk):  # sequential: each transition moves what follows
        clip = graph.clips[graph.frame_clip[node]]
        f = int(graph.frame_index[node])
        if step and graph.play_on(walk[step - 1]) != node:
            edge = graph.transition(walk[step - 1], node)
            if edge < 0:
                raise ValueError(
                    f"Expected consecutive nodes of `walk` to be joined, got {walk[step - 1]} -> {node}")
            frame = _compose(frame, graph.alignment[edge])
            k = graph.window
            lo = max(step - k, last_jump)
            if lo < step:  # blend the played frames into the aligned target window
                target = np.arange(f - k, f)[lo - step + k:]
                rb, tb = _transform_root(clip.local_rotations[target], clip.root_translation[target],
                                         offset, root, *frame)
                alpha = blend_weights(k)[lo - step + k:]
                rotations[lo:step] = slerp(rotations[lo:step], rb, (1.0 - alpha)[:, None])
                translation[lo:step] = (alpha[:, None] * translation[lo:step]
                                        + (1.0 - alpha)[:, None] * tb)
            last_jump = step
        r, t = _transform_root(clip.local_rotations[f:f + 1], clip.root_translation[f:f + 1],
                               offset, root, *frame)
        rotations[step], translation[step] = r[0], t[0]
    return rotations, translation


def _root_paths(graph):
    """Per clip, the root's ground-plane position per frame (clip coordinates)."""
    skeleton = graph.clips[0].skeleton
    offset = skeleton.offsets[_root_index(skeleton)]
    return [clip.root_translation[:, :2] + offset[:2] for clip in graph.clips]


def follow_path(graph, path, start, *, horizon=4, min_segment=None, max_frames=None):
    r"""A walk through the graph whose root follows a drawn path (Kovar's path synthesis).

    The path is a polyline in the ground plane. The error of a walk is Kovar's
    :math:`\sum_i |P(s_i) - r_i|^2` (m²): the squared distance between the root
    :math:`r_i` at frame :math:`i` and the point :math:`P(s_i)` of the path at the arc
    length :math:`s_i` the root has travelled. The search is branch and bound over the
    graph's choices: from the current node, every sequence of ``horizon`` choices
    (a transition, or playing on for ``min_segment`` frames) is scored, branches whose
    error already exceeds the best complete one are cut, the first choice of the best
    sequence is kept, and the search starts again from there, until the root has
    travelled the path's length.

    Parameters
    ----------
    graph : MotionGraph
        The graph to search.
    path : array_like, shape (P, 2)
        The path's points (m), at least two, starting near the root of ``start``.
    start : int
        First node.
    horizon : int
        Choices looked ahead (>= 1). Four is the default: with three, an S-shaped path
        is missed (the search commits to a turn before it sees the path bend back).
    min_segment : int, optional
        Frames played between two choices (``2 * graph.window`` by default).
    max_frames : int, optional
        Safety cap on the walk's length (default: enough for twice the path at the
        slowest speed of the clips).

    Returns
    -------
    walk : numpy.ndarray of int, shape (F,)
        Graph nodes, one per frame.
    error : float
        :math:`\sum_i |P(s_i) - r_i|^2 / F`, the mean squared distance to the path (m²).
    origin : tuple (theta, tx, ty)
        The rigid motion that puts the start on the path; pass it to
        :func:`walk_motion` to get the motion that was scored.

    Raises
    ------
    ValueError
        If the path has fewer than two points or zero length, or ``start`` is not a node.

    See Also
    --------
    walk_motion, random_walk
    course/12_motion.ipynb : the motion graphs chapter.

    Examples
    --------
    >>> graph = build_graph([make_turning_walk(0.0), make_turning_walk(0.5),
    ...                      make_turning_walk(-0.5)], window=5)
    >>> path = np.array([[0.0, 0.0], [3.0, 0.0], [5.0, 2.0]])
    >>> walk, error, origin = follow_path(graph, path, graph.first_node(0))
    >>> bool(error < 0.05)
    True
    """
    path = check_array(path, "path", shape=(None, 2))
    if path.shape[0] < 2:
        raise ValueError(f"Expected `path` to have at least two points, got {path.shape[0]}")
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    if arc[-1] <= 0:
        raise ValueError("Expected `path` to have a positive length, got all points equal")
    start = check_scalar(start, "start", low=0, high=graph.n_nodes - 1, integer=True)
    horizon = check_scalar(horizon, "horizon", low=1, integer=True)
    min_segment = 2 * graph.window if min_segment is None else check_scalar(
        min_segment, "min_segment", low=1, integer=True)
    roots = _root_paths(graph)
    speeds = [np.median(np.linalg.norm(np.diff(r, axis=0), axis=1)) for r in roots]
    slowest = max(min(s for s in speeds if s > 0), 1e-6) if any(s > 0 for s in speeds) else 1e-3
    max_frames = (int(2 * arc[-1] / slowest) + 10 * min_segment if max_frames is None
                  else check_scalar(max_frames, "max_frames", low=1, integer=True))

    def point_at(s):
        s = np.clip(s, 0.0, arc[-1])
        return np.column_stack([np.interp(s, arc, path[:, 0]), np.interp(s, arc, path[:, 1])])

    # align the start: the walk's world is the clip's frame moved so the root sits on path[0]
    first = roots[graph.frame_clip[start]][graph.frame_index[start]]
    heading = np.arctan2(*(path[1] - path[0])[::-1])
    clip_dir = _clip_heading(roots[graph.frame_clip[start]], int(graph.frame_index[start]))
    theta0 = heading - clip_dir
    c, s = np.cos(theta0), np.sin(theta0)
    frame0 = (theta0, path[0, 0] - (c * first[0] - s * first[1]), path[0, 1] - (s * first[0] + c * first[1]))

    def play(node, frame, n_steps, travelled, prev_xy):
        """Play ``n_steps`` frames from ``node`` (fewer at a clip's end): nodes, error, last, state."""
        nodes, cost, last = [], 0.0, node
        for _ in range(n_steps):
            xy = _apply(frame, roots[graph.frame_clip[node]][graph.frame_index[node]])
            if prev_xy is not None:
                travelled += float(np.hypot(*(xy - prev_xy)))
            cost += float(np.sum((point_at(travelled)[0] - xy) ** 2))
            nodes.append(node)
            prev_xy, last = xy, node
            node = graph.play_on(node)
            if node < 0:
                break
        return nodes, cost, last, travelled, prev_xy

    def options(node):
        nxt = graph.play_on(node)
        found = [(nxt, None)] if nxt >= 0 else []
        return found + [(int(j), graph.transition(node, j)) for j in graph.successors[node] if j != nxt]

    best = {}

    def search(last, frame, travelled, prev_xy, depth, cost, first):
        """Branch and bound over the next ``horizon`` choices after node ``last``."""
        for target, edge in options(last):
            new_frame = frame if edge is None else _compose(frame, graph.alignment[edge])
            nodes, seg_cost, end, trav, pxy = play(target, new_frame, min_segment, travelled, prev_xy)
            total = cost + seg_cost
            if total >= best["cost"]:
                continue  # bound: this branch cannot beat the best sequence found
            choice = first if first is not None else (nodes, seg_cost, end, new_frame, trav, pxy)
            if depth == horizon or trav >= arc[-1]:
                best["cost"], best["first"] = total, choice
                continue
            search(end, new_frame, trav, pxy, depth + 1, total, choice)

    walk, total, last, travelled, prev_xy = play(start, frame0, min_segment, 0.0, None)
    frame = frame0
    while travelled < arc[-1] and len(walk) < max_frames:  # sequential: commit, then look again
        best.update(cost=np.inf, first=None)
        search(last, frame, travelled, prev_xy, 1, 0.0, None)
        if best["first"] is None:
            break
        nodes, seg_cost, last, frame, travelled, prev_xy = best["first"]
        walk.extend(nodes)
        total += seg_cost
    walk = np.asarray(walk[:max_frames], dtype=np.int64)
    return walk, total / max(walk.size, 1), frame0


def _apply(frame, xy):
    theta, tx, ty = frame
    c, s = np.cos(theta), np.sin(theta)
    return np.array([c * xy[0] - s * xy[1] + tx, s * xy[0] + c * xy[1] + ty])


def _clip_heading(root_xy, frame):
    lo, hi = max(frame - 2, 0), min(frame + 3, len(root_xy) - 1)
    d = root_xy[hi] - root_xy[lo]
    return float(np.arctan2(d[1], d[0])) if np.hypot(*d) > 1e-9 else 0.0


# ------------------------------------------------------------- motion data
def make_turning_walk(turn_rate, cycles=4, fps=30):
    """A walk that turns at ``turn_rate`` rad/s, made from the course's walk cycle.

    The shipped walk cycle (``animlib/data/skeleton_walk.bvh``) is repeated ``cycles``
    times; the root's heading turns at a constant rate about z and the root's forward
    displacement of every frame is turned with it, so the character walks a circle of
    radius ``speed / turn_rate`` (straight for 0). Project code, nothing downloaded.

    Parameters
    ----------
    turn_rate : float
        Yaw rate (rad/s), positive to the left.
    cycles : int
        Walk cycles (>= 1).
    fps : int
        Frame rate of the cycle (frames per second, >= 1).

    Returns
    -------
    animlib.skeleton.Clip
        A walk whose root turns at ``turn_rate`` (rad/s), z-up.

    Raises
    ------
    ValueError
        If an argument is out of range.

    See Also
    --------
    build_graph
    course/12_motion.ipynb : the motion graphs chapter.

    Examples
    --------
    >>> clip = make_turning_walk(0.5, cycles=2)
    >>> clip.n_frames
    61
    """
    from animlib.skeleton import Clip, make_clip

    turn_rate = check_scalar(turn_rate, "turn_rate")
    cycles = check_scalar(cycles, "cycles", low=1, integer=True)
    base = make_clip("walk", fps=fps)
    period = base.n_frames - 1  # the last frame repeats the first pose, one stride on
    frames = cycles * period + 1
    idx = np.arange(frames) % period
    idx[-1] = period if frames > 1 else 0
    stride = base.root_translation[period] - base.root_translation[0]
    cycle_of = np.arange(frames) // period
    cycle_of[-1] = cycles - 1
    straight = base.root_translation[idx] + cycle_of[:, None] * stride
    straight[-1] = base.root_translation[period] + (cycles - 1) * stride
    t = np.arange(frames) * base.frame_time
    yaw = turn_rate * t
    step = np.diff(straight, axis=0)
    turned = _rotate_xy(step, yaw[:-1])
    root_translation = np.concatenate([straight[:1], straight[:1] + np.cumsum(turned, axis=0)])
    root_translation[:, 2] = straight[:, 2]
    rotations = base.local_rotations[idx].copy()
    root = _root_index(base.skeleton)
    turn = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw)
    rotations[:, root] = quat_multiply(turn, rotations[:, root])
    name = "walk" if turn_rate == 0 else f"walk_turn_{turn_rate:+.2f}"
    return Clip.create(base.skeleton, rotations, root_translation, base.frame_time, name=name)
