r"""Skeletons, poses and forward kinematics (正向运动学); BVH reading and writing.

A skeleton is plain data (:class:`Skeleton`): joint names, a parent index
array in topological order (every parent comes before its children; the one
root has parent ``-1``), rest offsets ``(J, 3)`` in metres (the joint's origin
in its parent's frame), rest rotations ``(J, 4)`` and per-DOF joint limits.
A pose is a set of *local* rotations, scalar-first quaternions ``(w, x, y, z)``
of shape ``(frames, J, 4)``, plus a root translation ``(frames, 3)``; a
:class:`Clip` holds a skeleton, a pose per frame and the frame time.

Forward kinematics walks the tree from the root (the sheet's "depth-first
traversal of the whole tree"); here every level of the tree is one vectorised
step over all its joints and all frames:

.. math::

    q^w_j = q^w_{p(j)}\, q_j, \qquad
    x_j = x_{p(j)} + \operatorname{Rot}_{q^w_{p(j)}}(o_j), \qquad
    x_{root} = t + o_{root}, \quad q^w_{root} = q_{root}.

Conventions: the course's up axis is **z** (right-handed, metres, radians).
BVH files are y-up (and usually in centimetres). :func:`read_bvh` converts
every vector and rotation of the file to z-up with the rotation
:math:`C = R_x(+90^\circ)`:

.. math:: (x, y, z)_{\text{BVH}} \mapsto (x, -z, y)_{\text{course}}, \qquad
          q \mapsto c\, q\, c^{-1},

(y-up becomes z-up, the BVH forward axis +z becomes -y; this is Blender's
default BVH import, ``axis_up="Y", axis_forward="-Z"``), and multiplies
lengths by ``scale``; :func:`write_bvh` applies the inverse. Because the
conversion is one global rotation, forward kinematics commutes with it: the
z-up world positions are :math:`C` times the y-up ones.

BVH ``End Site`` blocks become leaf joints named ``<parent>_end`` with no
channels. Rotation channels in any order ``Xrotation Yrotation Zrotation``
compose about the joint's local axes in the order listed (``"Zrotation
Xrotation Yrotation"`` is :math:`R_z R_x R_y`); position channels are read on
the root only. The shipped clips (``walk``, ``run``, ``jump``, ``reach``) are
made by :func:`make_clip` from keyframes and stored as
``animlib/data/skeleton_<name>.bvh``; :func:`load_clip` reads them.

The chapter notebook is ``course/11_ik.ipynb``.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import io
import os
import re

import numpy as np
from scipy.interpolate import CubicSpline

from animlib._validation import check_array, check_scalar
from animlib.rotations import (
    euler_angles_from_matrix,
    matrix_from_quat,
    quat_from_rotation_vector,
    quat_multiply,
    quat_normalize,
    quat_rotate,
)

__all__ = [
    "Skeleton",
    "Clip",
    "CLIP_NAMES",
    "BVH_TO_Z_UP",
    "check_parents",
    "tree_levels",
    "forward_kinematics",
    "skeleton_forward_kinematics",
    "clip_forward_kinematics",
    "rest_pose",
    "make_humanoid",
    "make_clip",
    "load_clip",
    "read_bvh",
    "write_bvh",
    "bvh_text",
]

CLIP_NAMES = ("walk", "run", "jump", "reach")

#: Rotation taking BVH's y-up coordinates to the course's z-up ones, ``R_x(+90 deg)``.
BVH_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
_C_QUAT = np.array([np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0])
_C_QUAT_INV = np.array([np.sqrt(0.5), -np.sqrt(0.5), 0.0, 0.0])

_ROT_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
_POS_CHANNELS = ("Xposition", "Yposition", "Zposition")


# --------------------------------------------------------------------------- trees
def check_parents(parents, name="parents"):
    """Check that a parent array describes one tree in topological order.

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        ``parents[j]`` is the index of joint ``j``'s parent, ``-1`` for the
        root. Every parent must come before its child (``parents[j] < j``).
    name : str, optional
        Argument name used in error messages.

    Returns
    -------
    numpy.ndarray of int64, shape (J,)
        The parent indices, checked to form one tree in topological order.

    Raises
    ------
    ValueError
        If the array is empty or not 1-D, an index is out of range (below
        ``-1`` or ``>= J``), a joint is its own parent, the parents form a
        cycle, there is not exactly one root, or the order is not
        topological (the message says which joints and how to fix it).
    TypeError
        If the indices are not integers.

    See Also
    --------
    tree_levels, forward_kinematics
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> check_parents([-1, 0, 1, 1])
    array([-1,  0,  1,  1])
    >>> check_parents([-1, 0, -1])
    Traceback (most recent call last):
        ...
    ValueError: Expected `parents` to have exactly one root (-1), got 2 roots at joints [0, 2]
    """
    array = check_array(parents, name, shape=(None,), dtype=None, finite=False)
    if array.size == 0:
        raise ValueError(f"Expected `{name}` to hold at least one joint, got shape {array.shape}")
    if not np.issubdtype(array.dtype, np.integer):
        if not (np.issubdtype(array.dtype, np.floating) and np.all(np.isfinite(array))
                and np.all(np.mod(array, 1) == 0)):
            raise TypeError(f"Expected `{name}` to hold integer indices, got dtype {array.dtype}")
    array = array.astype(np.int64)
    n = array.size
    bad = np.flatnonzero((array < -1) | (array >= n))
    if bad.size:
        raise ValueError(
            f"Expected `{name}` to hold -1 or indices in 0..{n - 1}, got "
            f"{array[bad[0]]} at joint {bad[0]}")
    selfish = np.flatnonzero(array == np.arange(n))
    if selfish.size:
        raise ValueError(f"Expected `{name}` to form a tree, joint {selfish[0]} is its own parent")
    # Pointer jumping: after k rounds jump[j] is the 2^k-th ancestor of j (or -1);
    # in a tree every joint has fewer than n ancestors, so log2(n) + 1 rounds reach -1.
    jump = array.copy()
    for _ in range(int(np.ceil(np.log2(n))) + 1):
        jump = np.where(jump >= 0, jump[np.maximum(jump, 0)], -1)
    cyclic = np.flatnonzero(jump >= 0)
    if cyclic.size:
        raise ValueError(
            f"Expected `{name}` to form a tree, got a cycle through joints {cyclic[:8].tolist()}")
    roots = np.flatnonzero(array == -1)
    if roots.size != 1:
        raise ValueError(
            f"Expected `{name}` to have exactly one root (-1), got {roots.size} roots at joints "
            f"{roots[:8].tolist()}")
    late = np.flatnonzero(array >= np.arange(n))
    if late.size:
        j = late[0]
        raise ValueError(
            f"Expected `{name}` in topological order (parents[j] < j), got parents[{j}] = "
            f"{array[j]}; reorder the joints so that every parent comes first")
    return array


def tree_levels(parents):
    """Group the joints of a tree by depth (root at depth 0).

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Parent indices in topological order, ``-1`` for the root.

    Returns
    -------
    list of numpy.ndarray
        ``levels[d]`` holds the indices of the joints at depth ``d``, sorted.

    Raises
    ------
    ValueError
        If ``parents`` is not a tree in topological order (see `check_parents`).

    See Also
    --------
    check_parents : the tree check.
    forward_kinematics : walks the levels root first.
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> [level.tolist() for level in tree_levels([-1, 0, 1, 0])]
    [[0], [1, 3], [2]]
    """
    parents = check_parents(parents)
    depth = np.zeros(parents.size, dtype=np.int64)
    for j in range(1, parents.size):  # sequential: a child's depth needs its parent's
        depth[j] = depth[parents[j]] + 1
    return [np.flatnonzero(depth == d) for d in range(depth.max() + 1)]


# ---------------------------------------------------------------- forward kinematics
def forward_kinematics(parents, offsets, local_rotations, root_translation=None):
    r"""World rotations and positions of every joint (正向运动学, forward kinematics).

    .. math::

        q^w_j = q^w_{p(j)}\, q_j, \qquad
        x_j = x_{p(j)} + \operatorname{Rot}_{q^w_{p(j)}}(o_j), \qquad
        x_{root} = t + o_{root},\ q^w_{root} = q_{root}.

    The tree is walked from the root level by level (each level is one
    vectorised step over its joints and every frame).

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Parent indices in topological order, ``-1`` for the root.
    offsets : array_like, shape (J, 3)
        Rest offset of each joint in its parent's frame, metres (for the root:
        its position when ``root_translation`` is zero).
    local_rotations : array_like, shape (..., J, 4)
        Local rotation of each joint relative to its parent, scalar-first
        quaternions ``(w, x, y, z)``, non-zero (normalised here).
    root_translation : array_like, shape (..., 3), optional
        Translation added to the root's offset, metres; default zero. Its
        batch dimensions broadcast with those of ``local_rotations``.

    Returns
    -------
    world_rotations : numpy.ndarray, shape (..., J, 4)
        Unit quaternions of each joint's frame in the world.
    world_positions : numpy.ndarray, shape (..., J, 3)
        Origin of each joint in the world, metres.

    Raises
    ------
    ValueError
        If ``parents`` is not one tree in topological order, a shape does not
        match (``offsets`` must be ``(J, 3)``, ``local_rotations``
        ``(..., J, 4)``), a value is not finite or a quaternion is zero.
    TypeError
        If an input is not numeric.

    See Also
    --------
    skeleton_forward_kinematics, clip_forward_kinematics
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    A two-bone arm along x, the shoulder turned 90 degrees about z:

    >>> from animlib.rotations import quat_from_axis_angle
    >>> q = np.stack([quat_from_axis_angle([0, 0, 1], np.pi / 2), [1, 0, 0, 0], [1, 0, 0, 0]])
    >>> rot, pos = forward_kinematics([-1, 0, 1], [[0, 0, 1], [1, 0, 0], [1, 0, 0]], q)
    >>> np.round(pos, 12) + 0.0
    array([[0., 0., 1.],
           [0., 1., 1.],
           [0., 2., 1.]])
    """
    parents = check_parents(parents)
    n = parents.size
    offsets = check_array(offsets, "offsets", shape=(n, 3))
    local_rotations = check_array(local_rotations, "local_rotations", shape=(..., n, 4))
    norms = np.linalg.norm(local_rotations, axis=-1)
    if local_rotations.size and not np.all(norms > 0):
        index = np.unravel_index(np.argmin(norms), norms.shape)
        raise ValueError(
            f"Expected `local_rotations` to have non-zero norm, got a zero quaternion at "
            f"index {tuple(int(i) for i in index)}")
    batch = local_rotations.shape[:-2]
    if root_translation is None:
        root_translation = np.zeros(3)
    root_translation = check_array(root_translation, "root_translation", shape=(..., 3))
    try:
        batch = np.broadcast_shapes(batch, root_translation.shape[:-1])
    except ValueError:
        raise ValueError(
            f"Expected `root_translation` of shape (..., 3) with batch dimensions broadcasting "
            f"against `local_rotations` {local_rotations.shape[:-2]}, got "
            f"{root_translation.shape}") from None
    local = np.broadcast_to(local_rotations / norms[..., None], batch + (n, 4))
    world_rotations = np.empty(batch + (n, 4))
    world_positions = np.empty(batch + (n, 3))
    levels = tree_levels(parents)
    root = levels[0][0]
    world_rotations[..., root, :] = local[..., root, :]
    world_positions[..., root, :] = root_translation + offsets[root]
    for level in levels[1:]:  # sequential over depth, vectorised over joints and frames
        p = parents[level]
        parent_rotations = world_rotations[..., p, :]
        world_rotations[..., level, :] = quat_normalize(
            quat_multiply(parent_rotations, local[..., level, :]))
        world_positions[..., level, :] = world_positions[..., p, :] + quat_rotate(
            parent_rotations, np.broadcast_to(offsets[level], batch + (level.size, 3)))
    return world_rotations, world_positions


# ----------------------------------------------------------------------- data types
@dataclasses.dataclass(frozen=True, eq=False)
class Skeleton:
    """A joint hierarchy as plain data (see the module docstring).

    Build one with ``Skeleton.create(names, parents, offsets, ...)`` (or the
    class itself); the fields are validated when the skeleton is built, also
    by ``dataclasses.replace``.

    Attributes
    ----------
    names : tuple of str, length J
        Unique joint names (no white space).
    parents : numpy.ndarray of int, shape (J,)
        Parent indices in topological order, ``-1`` for the one root.
    offsets : numpy.ndarray, shape (J, 3)
        Rest offsets in the parent's frame, metres, z-up.
    rest_rotations : numpy.ndarray, shape (J, 4)
        Local rotations of the rest (bind) pose, scalar-first unit quaternions.
    channels : tuple of tuple of str, length J
        The joint's BVH channels in file order, e.g.
        ``("Zrotation", "Xrotation", "Yrotation")``; ``()`` for end sites.
    limits : numpy.ndarray, shape (J, 3, 2)
        Per-DOF limits ``(low, high)`` in radians of the joint's rotation
        channels in channel order (rows past the joint's rotation channels are
        unused); default ``(-pi, pi)``.

    See Also
    --------
    Clip : a motion on a skeleton.
    make_humanoid : the course's skeleton.
    skeleton_forward_kinematics : world poses of a skeleton.
    course/11_ik.ipynb : the skeleton and IK chapter.
    """

    names: tuple
    parents: np.ndarray
    offsets: np.ndarray
    rest_rotations: np.ndarray
    channels: tuple
    limits: np.ndarray

    def __post_init__(self):
        names, parents, offsets = self.names, self.parents, self.offsets
        rest_rotations, channels, limits = self.rest_rotations, self.channels, self.limits
        names = tuple(str(name) for name in names)
        parents = check_parents(parents)
        n = parents.size
        if len(names) != n:
            raise ValueError(f"Expected `names` to have {n} entries (one per joint), got {len(names)}")
        for name in names:
            if not name or re.search(r"\s", name):
                raise ValueError(f"Expected `names` without white space, got {name!r}")
        if len(set(names)) != n:
            dup = sorted({x for x in names if names.count(x) > 1})
            raise ValueError(f"Expected `names` to be unique, got repeated {dup}")
        offsets = check_array(offsets, "offsets", shape=(n, 3), copy=True)
        rest_rotations = check_array(rest_rotations, "rest_rotations", shape=(n, 4), copy=True)
        norms = np.linalg.norm(rest_rotations, axis=-1)
        if not np.all(norms > 0):
            raise ValueError(
                f"Expected `rest_rotations` to have non-zero norm, got a zero quaternion at joint "
                f"{int(np.argmin(norms))}")
        rest_rotations /= norms[:, None]
        if channels is None:
            raise TypeError("Expected `channels` to be a sequence of channel-name tuples, got None")
        channels = tuple(tuple(str(c) for c in chans) for chans in channels)
        if len(channels) != n:
            raise ValueError(f"Expected `channels` to have {n} entries, got {len(channels)}")
        for j, chans in enumerate(channels):
            for c in chans:
                if c not in _ROT_CHANNELS + _POS_CHANNELS:
                    raise ValueError(
                        f"Expected `channels` of joint {names[j]!r} among {_POS_CHANNELS + _ROT_CHANNELS}"
                        f", got {c!r}")
            if len(set(chans)) != len(chans):
                raise ValueError(f"Expected `channels` of joint {names[j]!r} without repeats, got {chans}")
            if parents[j] >= 0 and any(c in _POS_CHANNELS for c in chans):
                raise ValueError(
                    f"Expected position channels on the root only, got {chans} on joint {names[j]!r}")
        limits = check_array(limits, "limits", shape=(n, 3, 2), copy=True)
        if np.any(limits[..., 0] > limits[..., 1]):
            j, k = np.argwhere(limits[..., 0] > limits[..., 1])[0]
            raise ValueError(f"Expected `limits` with low <= high, got {limits[j, k].tolist()} "
                             f"at joint {j}, DOF {k}")
        for array in (parents, offsets, rest_rotations, limits):
            array.flags.writeable = False

        for field, value in (("names", names), ("parents", parents), ("offsets", offsets),
                             ("rest_rotations", rest_rotations), ("channels", channels),
                             ("limits", limits)):
            object.__setattr__(self, field, value)

    @classmethod
    def create(cls, names, parents, offsets, rest_rotations=None, channels=None, limits=None):
        """Validate the fields and build a :class:`Skeleton`.

        ``channels`` defaults to ``Zrotation Xrotation Yrotation`` on every
        joint with children (plus ``X/Y/Zposition`` first on the root) and
        ``()`` on leaves; ``rest_rotations`` to identities; ``limits`` to
        ``(-pi, pi)``.

        Raises
        ------
        ValueError
            If ``parents`` is not a tree in topological order, a shape does not
            match ``J = len(names)``, a name repeats or holds white space, a
            channel name is unknown or repeated, position channels appear off
            the root, or a limit has ``low > high``.

        Examples
        --------
        >>> arm = Skeleton.create(["shoulder", "elbow", "elbow_end"], [-1, 0, 1],
        ...                       [[0, 0, 1.4], [0, 0.3, 0], [0, 0.25, 0]])
        >>> arm.channels
        (('Xposition', 'Yposition', 'Zposition', 'Zrotation', 'Xrotation', 'Yrotation'), ('Zrotation', 'Xrotation', 'Yrotation'), ())
        """
        parents_checked = check_parents(parents)
        n = parents_checked.size
        if rest_rotations is None:
            rest_rotations = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
        if limits is None:
            limits = np.tile([-np.pi, np.pi], (n, 3, 1))
        if channels is None:
            has_child = np.zeros(n, bool)
            has_child[parents_checked[parents_checked >= 0]] = True
            channels = tuple(
                (_POS_CHANNELS if parents_checked[j] < 0 else ()) + ("Zrotation", "Xrotation",
                                                                      "Yrotation")
                if has_child[j] or parents_checked[j] < 0 else () for j in range(n))
        return cls(names, parents, offsets, rest_rotations, channels, limits)

    @property
    def n_joints(self):
        """Number of joints J (end sites included)."""
        return len(self.names)

    def index(self, name):
        """Index of the joint called ``name`` (ValueError naming the known joints otherwise)."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(f"Unknown joint {name!r}; the skeleton has {list(self.names)}") from None

    def bone_lengths(self):
        """Length of each joint's offset, metres, shape (J,) (0 for the root)."""
        lengths = np.linalg.norm(self.offsets, axis=-1)
        lengths[self.parents < 0] = 0.0
        return lengths

    def equals(self, other, atol=0.0):
        """True if names, parents, channels are equal and arrays agree within ``atol``."""
        return (self.names == other.names and self.channels == other.channels
                and np.array_equal(self.parents, other.parents)
                and all(np.allclose(a, b, rtol=0, atol=atol) for a, b in (
                    (self.offsets, other.offsets), (self.rest_rotations, other.rest_rotations),
                    (self.limits, other.limits))))


@dataclasses.dataclass(frozen=True, eq=False)
class Clip:
    """A motion: a skeleton, a pose per frame and the frame time.

    Build one with ``Clip.create(...)`` (or the class itself); the fields are
    validated when the clip is built, also by ``dataclasses.replace``.

    Attributes
    ----------
    skeleton : Skeleton
        The joint hierarchy the motion animates.
    local_rotations : numpy.ndarray, shape (F, J, 4)
        Local joint rotations per frame, scalar-first unit quaternions, z-up.
    root_translation : numpy.ndarray, shape (F, 3)
        Root translation per frame (added to the root's offset), metres, z-up.
    frame_time : float
        Seconds per frame.
    name : str
        A label (the clip's name for the shipped clips).

    See Also
    --------
    Skeleton : the joint hierarchy of a clip.
    read_bvh, write_bvh : BVH files.
    clip_forward_kinematics : world poses of every frame.
    course/11_ik.ipynb : the skeleton and IK chapter.
    """

    skeleton: Skeleton
    local_rotations: np.ndarray
    root_translation: np.ndarray
    frame_time: float
    name: str = ""

    def __post_init__(self):
        skeleton = self.skeleton
        if not isinstance(skeleton, Skeleton):
            raise TypeError(f"Expected `skeleton` to be a Skeleton, got {type(skeleton).__name__}")
        n = skeleton.n_joints
        local_rotations = check_array(self.local_rotations, "local_rotations", shape=(None, n, 4),
                                      copy=True)
        frames = local_rotations.shape[0]
        root_translation = check_array(self.root_translation, "root_translation",
                                       shape=(frames, 3), copy=True)
        norms = np.linalg.norm(local_rotations, axis=-1)
        if local_rotations.size and not np.all(norms > 0):
            f, j = np.unravel_index(np.argmin(norms), norms.shape)
            raise ValueError(f"Expected `local_rotations` non-zero, got a zero quaternion at "
                             f"frame {f}, joint {j}")
        local_rotations /= norms[..., None]
        frame_time = check_scalar(self.frame_time, "frame_time", low=0.0, low_inclusive=False)
        local_rotations.flags.writeable = False
        root_translation.flags.writeable = False
        object.__setattr__(self, "local_rotations", local_rotations)
        object.__setattr__(self, "root_translation", root_translation)
        object.__setattr__(self, "frame_time", frame_time)
        object.__setattr__(self, "name", str(self.name))

    @classmethod
    def create(cls, skeleton, local_rotations, root_translation, frame_time, name=""):
        """Validate and build a :class:`Clip` (rotations are normalised).

        Raises
        ------
        ValueError
            If a shape does not match the skeleton and the number of frames,
            a value is not finite, a quaternion is zero or ``frame_time <= 0``.
        TypeError
            If ``skeleton`` is not a :class:`Skeleton`.

        Examples
        --------
        >>> skel = make_humanoid()
        >>> clip = Clip.create(skel, np.tile(rest_pose(skel), (2, 1, 1)), np.zeros((2, 3)), 1 / 30)
        >>> clip.n_frames
        2
        """
        return cls(skeleton, local_rotations, root_translation, frame_time, name)

    @property
    def n_frames(self):
        """Number of frames F."""
        return self.local_rotations.shape[0]


def skeleton_forward_kinematics(skeleton, local_rotations, root_translation=None):
    """`forward_kinematics` for a :class:`Skeleton` (its parents and offsets).

    Returns ``(world_rotations (..., J, 4), world_positions (..., J, 3))``.

    Parameters
    ----------
    skeleton : Skeleton
        The joint hierarchy (parents and rest offsets in metres).
    local_rotations : array_like, shape (..., J, 4)
        Local joint rotations, scalar-first quaternions ``(w, x, y, z)``.
    root_translation : array_like, shape (..., 3), optional
        Root translation added to the root's offset, metres (default zero).

    Returns
    -------
    world_rotations : numpy.ndarray, shape (..., J, 4)
        World rotation of each joint, unit quaternions.
    world_positions : numpy.ndarray, shape (..., J, 3)
        World position of each joint, metres, z-up.

    Raises
    ------
    TypeError
        If ``skeleton`` is not a `Skeleton`.
    ValueError
        If ``local_rotations`` or ``root_translation`` has the wrong shape or
        is not finite.

    See Also
    --------
    forward_kinematics : the same on plain arrays.
    clip_forward_kinematics : every frame of a clip.
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> skel = make_humanoid()
    >>> rot, pos = skeleton_forward_kinematics(skel, rest_pose(skel))
    >>> round(float(pos[skel.index("Head_end"), 2]), 3)
    1.73
    """
    if not isinstance(skeleton, Skeleton):
        raise TypeError(f"Expected `skeleton` to be a Skeleton, got {type(skeleton).__name__}")
    return forward_kinematics(skeleton.parents, skeleton.offsets, local_rotations,
                              root_translation)


def clip_forward_kinematics(clip):
    """World rotations ``(F, J, 4)`` and positions ``(F, J, 3)`` of every frame of a clip.

    Parameters
    ----------
    clip : Clip
        The motion (local rotations and root translation per frame).

    Returns
    -------
    world_rotations : numpy.ndarray, shape (F, J, 4)
        World joint rotations per frame, unit quaternions.
    world_positions : numpy.ndarray, shape (F, J, 3)
        World joint positions per frame, metres, z-up.

    Raises
    ------
    TypeError
        If ``clip`` is not a `Clip`.

    See Also
    --------
    skeleton_forward_kinematics : one skeleton, any poses.
    forward_kinematics : the plain-array form.
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> rot, pos = clip_forward_kinematics(load_clip("walk"))
    >>> rot.shape, pos.shape
    ((31, 24, 4), (31, 24, 3))
    """
    if not isinstance(clip, Clip):
        raise TypeError(f"Expected `clip` to be a Clip, got {type(clip).__name__}")
    return skeleton_forward_kinematics(clip.skeleton, clip.local_rotations, clip.root_translation)


def rest_pose(skeleton):
    """The skeleton's rest local rotations, shape (J, 4) (a copy).

    Parameters
    ----------
    skeleton : Skeleton
        The joint hierarchy.

    Returns
    -------
    numpy.ndarray, shape (J, 4)
        A copy of ``skeleton.rest_rotations``, unit quaternions ``(w, x, y, z)``.

    Raises
    ------
    TypeError
        If ``skeleton`` is not a `Skeleton`.

    See Also
    --------
    skeleton_forward_kinematics : pose the rest rotations.
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> rest_pose(make_humanoid())[0]
    array([1., 0., 0., 0.])
    """
    if not isinstance(skeleton, Skeleton):
        raise TypeError(f"Expected `skeleton` to be a Skeleton, got {type(skeleton).__name__}")
    return np.array(skeleton.rest_rotations)


# ---------------------------------------------------------------- the procedural character
_HUMANOID = [
    # name, parent, offset (z-up, facing +x, left = +y), metres; T-pose
    ("Hips", None, (0.0, 0.0, 0.95)),
    ("Spine", "Hips", (0.0, 0.0, 0.1)),
    ("Chest", "Spine", (0.0, 0.0, 0.2)),
    ("Neck", "Chest", (0.0, 0.0, 0.2)),
    ("Head", "Neck", (0.0, 0.0, 0.1)),
    ("Head_end", "Head", (0.0, 0.0, 0.18)),
    ("LeftUpperArm", "Chest", (0.0, 0.18, 0.15)),
    ("LeftForeArm", "LeftUpperArm", (0.0, 0.28, 0.0)),
    ("LeftHand", "LeftForeArm", (0.0, 0.25, 0.0)),
    ("LeftHand_end", "LeftHand", (0.0, 0.08, 0.0)),
    ("RightUpperArm", "Chest", (0.0, -0.18, 0.15)),
    ("RightForeArm", "RightUpperArm", (0.0, -0.28, 0.0)),
    ("RightHand", "RightForeArm", (0.0, -0.25, 0.0)),
    ("RightHand_end", "RightHand", (0.0, -0.08, 0.0)),
    ("LeftUpLeg", "Hips", (0.0, 0.1, -0.05)),
    ("LeftLeg", "LeftUpLeg", (0.0, 0.0, -0.42)),
    ("LeftFoot", "LeftLeg", (0.0, 0.0, -0.42)),
    ("LeftToe", "LeftFoot", (0.14, 0.0, -0.06)),
    ("LeftToe_end", "LeftToe", (0.05, 0.0, 0.0)),
    ("RightUpLeg", "Hips", (0.0, -0.1, -0.05)),
    ("RightLeg", "RightUpLeg", (0.0, 0.0, -0.42)),
    ("RightFoot", "RightLeg", (0.0, 0.0, -0.42)),
    ("RightToe", "RightFoot", (0.14, 0.0, -0.06)),
    ("RightToe_end", "RightToe", (0.05, 0.0, 0.0)),
]


def make_humanoid():
    """The course's procedural humanoid: 24 joints (5 end sites), 1.73 m, T-pose, z-up.

    It faces +x with its left on +y; the hips are 0.95 m above the ground
    and the toes touch it in the rest pose. The root has the channels
    ``Xposition Yposition Zposition Zrotation Yrotation Xrotation`` and the
    other joints ``Zrotation Xrotation Yrotation`` (BVH's usual order), so
    that both a common and a less common order are exercised.

    Returns
    -------
    Skeleton
        24 joints, z-up, metres, identity rest rotations.

    See Also
    --------
    make_clip : the course's clips on this skeleton.
    Skeleton : the data type.
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> skel = make_humanoid()
    >>> skel.n_joints, skel.names[skel.parents[skel.index("LeftHand")]]
    (24, 'LeftForeArm')
    """
    names = [row[0] for row in _HUMANOID]
    parents = [-1 if row[1] is None else names.index(row[1]) for row in _HUMANOID]
    offsets = [row[2] for row in _HUMANOID]
    channels = []
    for j, name in enumerate(names):
        if parents[j] < 0:
            channels.append(_POS_CHANNELS + ("Zrotation", "Yrotation", "Xrotation"))
        elif name.endswith("_end"):
            channels.append(())
        else:
            channels.append(("Zrotation", "Xrotation", "Yrotation"))
    return Skeleton.create(names, parents, offsets, channels=channels)


def _deg(*values):
    return np.radians(np.array(values, dtype=float))


def _clip_keys(name):
    """Keyframes of a clip: (duration s, periodic, key times, {joint: rotvecs}, root keys)."""
    down = 80.0  # arms from the T-pose down along the body, about x
    if name in ("walk", "run"):
        fast = name == "run"
        period = 0.7 if fast else 1.0
        hip, knee, arm, elbow = (45.0, 100.0, 40.0, 90.0) if fast else (28.0, 55.0, 20.0, 20.0)
        lean = 12.0 if fast else 3.0
        times = np.linspace(0.0, period, 5)
        s = np.array([0.0, 1.0, 0.0, -1.0, 0.0])  # swing phase of the left leg
        bend_l = np.array([0.0, 0.2, 1.0, 0.3, 0.0])  # left knee bend, peaks while swinging forward
        bend_r = np.roll(bend_l, 2)
        bend_r[-1] = bend_r[0]
        keys = {
            "LeftUpLeg": [(0.0, -hip * v, 0.0) for v in s],
            "RightUpLeg": [(0.0, hip * v, 0.0) for v in s],
            "LeftLeg": [(0.0, knee * b, 0.0) for b in bend_l],
            "RightLeg": [(0.0, knee * b, 0.0) for b in bend_r],
            "LeftUpperArm": [(-down, arm * v, 0.0) for v in s],
            "RightUpperArm": [(down, -arm * v, 0.0) for v in s],
            "LeftForeArm": [(0.0, 0.0, elbow) for _ in s],
            "RightForeArm": [(0.0, 0.0, -elbow) for _ in s],
            "Spine": [(0.0, lean, 6.0 * v) for v in s],
            "Hips": [(0.0, 0.0, -5.0 * v) for v in s],
        }
        speed = 3.2 if fast else 1.3
        bob = 0.06 if fast else 0.025
        root = [(speed * t, 0.0, bob * np.cos(4 * np.pi * t / period) - bob) for t in times]
        return period, True, times, keys, root
    if name == "jump":
        times = np.array([0.0, 0.3, 0.55, 0.8, 1.05, 1.3, 1.6])
        crouch = np.array([0.0, 1.0, 0.0, -0.1, 0.0, 0.8, 0.0])
        keys = {
            "LeftUpLeg": [(0.0, -70.0 * c, 0.0) for c in crouch],
            "RightUpLeg": [(0.0, -70.0 * c, 0.0) for c in crouch],
            "LeftLeg": [(0.0, 110.0 * c, 0.0) for c in crouch],
            "RightLeg": [(0.0, 110.0 * c, 0.0) for c in crouch],
            "LeftFoot": [(0.0, -40.0 * c, 0.0) for c in crouch],
            "RightFoot": [(0.0, -40.0 * c, 0.0) for c in crouch],
            "Spine": [(0.0, 30.0 * c, 0.0) for c in crouch],
            "LeftUpperArm": [(-down + (down + 60.0) * a, 0.0, -60.0 * a)
                             for a in (0.0, 0.0, 1.0, 1.0, 0.6, 0.1, 0.0)],
            "RightUpperArm": [(down - (down + 60.0) * a, 0.0, 60.0 * a)
                              for a in (0.0, 0.0, 1.0, 1.0, 0.6, 0.1, 0.0)],
        }
        height = [0.0, -0.32, 0.0, 0.45, 0.05, -0.26, 0.0]
        root = [(0.5 * min(max(t - 0.3, 0.0), 0.75), 0.0, h) for t, h in zip(times, height)]
        return 1.6, False, times, keys, root
    if name == "reach":
        times = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
        r = np.array([0.0, 0.6, 1.0, 0.6, 0.0])
        keys = {
            "RightUpperArm": [(down * (1 - v) - 40.0 * v, 0.0, 70.0 * v) for v in r],
            "RightForeArm": [(0.0, 0.0, -30.0 * (1 - v)) for v in r],
            "LeftUpperArm": [(-down, 0.0, 0.0) for _ in r],
            "Spine": [(0.0, 20.0 * v, 10.0 * v) for v in r],
            "Chest": [(0.0, 10.0 * v, 0.0) for v in r],
            "Head": [(0.0, 15.0 * v, -10.0 * v) for v in r],
            "RightUpLeg": [(0.0, 0.0, 0.0) for _ in r],
        }
        root = [(0.0, 0.0, -0.03 * v) for v in r]
        return 2.0, False, times, keys, root
    raise ValueError(f"Expected `name` in {CLIP_NAMES}, got {name!r}")


def make_clip(name, fps=30):
    """Generate one of the course's clips from its keyframes (deterministic).

    The keyframes (rotation vectors per joint, root positions) are
    interpolated by cubic splines (periodic for ``walk`` and ``run``) and
    sampled at ``fps``. The files ``animlib/data/skeleton_<name>.bvh`` are
    ``write_bvh(make_clip(name))``; a test checks they still are.

    Parameters
    ----------
    name : {"walk", "run", "jump", "reach"}
        The clip (one of `CLIP_NAMES`).
    fps : int, optional
        Frames per second, default 30.

    Returns
    -------
    Clip
        On :func:`make_humanoid`, z-up, frame time ``1 / fps``.

    Raises
    ------
    ValueError
        If ``name`` is not a shipped clip or ``fps`` is not positive.

    See Also
    --------
    load_clip : read the shipped BVH of a clip.
    make_humanoid : the skeleton it animates.
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> clip = make_clip("walk")
    >>> clip.n_frames, clip.skeleton.n_joints
    (31, 24)
    """
    fps = check_scalar(fps, "fps", low=1, integer=True)
    duration, periodic, times, keys, root = _clip_keys(name)
    skeleton = make_humanoid()
    frames = int(round(duration * fps)) + 1
    t = np.arange(frames) / fps
    bc = "periodic" if periodic else "clamped"
    rotvecs = np.zeros((frames, skeleton.n_joints, 3))
    for joint, values in keys.items():
        spline = CubicSpline(times, np.radians(np.asarray(values, float)), axis=0, bc_type=bc)
        rotvecs[:, skeleton.index(joint)] = spline(t)
    root = np.asarray(root, float)
    if periodic:  # the forward travel is linear, the bob periodic
        drift = (root[-1] - root[0]) / duration
        wobble = CubicSpline(times, root - np.outer(times, drift), axis=0, bc_type=bc)
        root_translation = wobble(t) + np.outer(t, drift)
    else:
        root_translation = CubicSpline(times, root, axis=0, bc_type=bc)(t)
    # Rotation vectors are composed as fixed rotations about the parent's axes
    # in the listed order x, y, z (one rotation vector per axis).
    quats = np.tile([1.0, 0.0, 0.0, 0.0], (frames, skeleton.n_joints, 1))
    for axis in range(3):
        v = np.zeros_like(rotvecs)
        v[..., axis] = rotvecs[..., axis]
        quats = quat_multiply(quat_from_rotation_vector(v), quats)
    # Ground contact: lift the root so that no foot goes below z = 0, and for
    # the walk and the reach keep the lowest foot on the ground in every frame.
    _, positions = forward_kinematics(skeleton.parents, skeleton.offsets, quats, root_translation)
    feet = [skeleton.index(j) for j in ("LeftFoot", "LeftToe", "LeftToe_end",
                                        "RightFoot", "RightToe", "RightToe_end")]
    lowest = positions[:, feet, 2].min(axis=1)
    root_translation[:, 2] -= lowest if name in ("walk", "reach") else np.minimum(lowest, 0.0)
    return Clip.create(skeleton, quats, root_translation, 1.0 / fps, name=name)


def load_clip(name):
    """Read the shipped clip ``animlib/data/skeleton_<name>.bvh`` (z-up, metres).

    Parameters
    ----------
    name : str
        One of `CLIP_NAMES` (``"walk"``, ``"run"``, ...).

    Returns
    -------
    Clip
        The clip on the course's humanoid, z-up, metres, seconds per frame.

    Raises
    ------
    ValueError
        If ``name`` is not one of ``CLIP_NAMES``.

    See Also
    --------
    make_clip : regenerate the clip from its keyframes.
    read_bvh : read any BVH file.
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> load_clip("run").n_frames
    22
    """
    if name not in CLIP_NAMES:
        raise ValueError(f"Expected `name` in {CLIP_NAMES}, got {name!r}")
    resource = importlib.resources.files("animlib") / "data" / f"skeleton_{name}.bvh"
    clip = read_bvh(resource.read_text(encoding="utf-8"))
    return dataclasses.replace(clip, name=name)


# ----------------------------------------------------------------------------- BVH
class _Tokens:
    """Whitespace tokens with their line numbers, for error messages."""

    def __init__(self, text, source):
        self.items = []
        self.source = source
        for number, line in enumerate(text.splitlines(), start=1):
            for token in line.split():
                self.items.append((token, number))
        self.pos = 0

    def error(self, message, line=None):
        if line is None:
            line = self.items[min(self.pos, len(self.items) - 1)][1] if self.items else 1
        return ValueError(f"{self.source}, line {line}: {message}")

    def next(self, what):
        if self.pos >= len(self.items):
            last = self.items[-1][1] if self.items else 1
            raise self.error(f"unexpected end of file, expected {what}", last)
        token, line = self.items[self.pos]
        self.pos += 1
        return token, line

    def expect(self, word):
        token, line = self.next(repr(word))
        if token != word:
            raise self.error(f"expected {word!r}, got {token!r}", line)
        return line

    def number(self, what, kind=float):
        token, line = self.next(what)
        try:
            value = kind(token)
        except ValueError:
            raise self.error(f"expected {what}, got {token!r}", line) from None
        if kind is float and not np.isfinite(value):
            raise self.error(f"expected a finite {what}, got {token!r}", line)
        return value


def _rotation_from_channels(values, axes):
    """Quaternion of rotations about local axes in listed order, values in radians (..., k)."""
    q = np.zeros(values.shape[:-1] + (4,))
    q[..., 0] = 1.0
    for k, axis in enumerate(axes):
        half = 0.5 * values[..., k]
        r = np.zeros(values.shape[:-1] + (4,))
        r[..., 0] = np.cos(half)
        r[..., 1 + axis] = np.sin(half)
        q = quat_multiply(q, r)
    return q


def read_bvh(source, scale=1.0):
    r"""Read a BVH motion file into a z-up :class:`Clip`.

    The hierarchy (``ROOT``/``JOINT``/``End Site`` with ``OFFSET`` and
    ``CHANNELS``, any order of the rotation channels) and the motion
    (``Frames``, ``Frame Time``, one row of channel values per frame, angles
    in degrees) are parsed by this module (a small recursive-descent parser).
    Vectors are converted from BVH's y-up to z-up by
    :math:`(x, y, z) \mapsto (x, -z, y)` and rotations by
    :math:`q \mapsto c q c^{-1}` with :math:`c = R_x(90^\circ)` (see the
    module docstring), and lengths are multiplied by ``scale``.

    Parameters
    ----------
    source : str or os.PathLike or file object
        A path, an open text file, or the BVH text itself (a string starting
        with ``HIERARCHY``).
    scale : float, optional
        Factor from file units to metres (``0.01`` for centimetres); default 1.

    Returns
    -------
    Clip
        Local rotations ``(F, J, 4)`` and root translation ``(F, 3)``
        (the root's position channels; zero if it has none).

    Raises
    ------
    ValueError
        For a malformed file; the message gives the line number, e.g.
        ``<text>, line 7: expected a number for OFFSET, got 'x'``.
    TypeError
        If ``source`` is not a path, a file or BVH text.

    See Also
    --------
    write_bvh, load_clip
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> text = bvh_text(make_clip("walk"))
    >>> clip = read_bvh(text)
    >>> bvh_text(clip) == text
    True
    """
    scale = check_scalar(scale, "scale", low=0.0, low_inclusive=False)
    if hasattr(source, "read"):
        text, label = source.read(), getattr(source, "name", "<file>")
    elif isinstance(source, str) and source.lstrip().startswith("HIERARCHY"):
        text, label = source, "<text>"
    elif isinstance(source, (str, os.PathLike)):
        with open(source, encoding="utf-8") as handle:
            text, label = handle.read(), os.fspath(source)
    else:
        raise TypeError(f"Expected `source` to be a path, a file or BVH text, got "
                        f"{type(source).__name__}")
    tokens = _Tokens(text, label)
    tokens.expect("HIERARCHY")
    names, parents, offsets, channels = [], [], [], []

    def parse_joint(parent, keyword_line):
        token, line = tokens.next("a joint name")
        name = token
        if name in names:
            raise tokens.error(f"joint name {name!r} repeats", line)
        index = len(names)
        names.append(name)
        parents.append(parent)
        offsets.append(None)
        channels.append(())
        tokens.expect("{")
        tokens.expect("OFFSET")
        offsets[index] = [tokens.number("a number for OFFSET") for _ in range(3)]
        tokens.expect("CHANNELS")
        count_line = tokens.items[tokens.pos][1] if tokens.pos < len(tokens.items) else line
        count = tokens.number("a channel count", int)
        if count < 0 or count > 6:
            raise tokens.error(f"expected a channel count in 0..6, got {count}", count_line)
        chans = []
        for _ in range(count):
            c, cline = tokens.next("a channel name")
            if c not in _POS_CHANNELS + _ROT_CHANNELS:
                raise tokens.error(f"unknown channel {c!r}", cline)
            if c in chans:
                raise tokens.error(f"channel {c!r} repeats", cline)
            if parent >= 0 and c in _POS_CHANNELS:
                raise tokens.error(f"position channel {c!r} off the root is not supported", cline)
            chans.append(c)
        channels[index] = tuple(chans)
        while True:
            token, tline = tokens.next("JOINT, End or '}'")
            if token == "}":
                return
            if token == "JOINT":
                parse_joint(index, tline)
            elif token == "End":
                tokens.expect("Site")
                tokens.expect("{")
                tokens.expect("OFFSET")
                end_offset = [tokens.number("a number for OFFSET") for _ in range(3)]
                tokens.expect("}")
                end_name = name + "_end"
                if end_name in names:
                    raise tokens.error(f"joint name {end_name!r} repeats", tline)
                names.append(end_name)
                parents.append(index)
                offsets.append(end_offset)
                channels.append(())
            else:
                raise tokens.error(f"expected JOINT, End or '}}', got {token!r}", tline)

    line = tokens.expect("ROOT")
    parse_joint(-1, line)
    token, line = tokens.next("MOTION")
    if token == "ROOT":
        raise tokens.error("a second ROOT: only one skeleton per file is supported", line)
    if token != "MOTION":
        raise tokens.error(f"expected 'MOTION', got {token!r}", line)
    line = tokens.expect("Frames:")
    frames = tokens.number("a frame count", int)
    if frames < 0:
        raise tokens.error(f"expected a frame count >= 0, got {frames}", line)
    tokens.expect("Frame")
    line = tokens.expect("Time:")
    frame_time = tokens.number("a frame time")
    if frame_time <= 0:
        raise tokens.error(f"expected a frame time > 0, got {frame_time}", line)
    n_channels = sum(len(c) for c in channels)
    start = tokens.pos
    values = tokens.items[start:]
    if len(values) != frames * n_channels:
        got_frames, rest = divmod(len(values), max(n_channels, 1))
        line = values[-1][1] if values else tokens.items[-1][1]
        raise tokens.error(
            f"expected {frames} frames of {n_channels} channel values, got {len(values)} values "
            f"({got_frames} frames and {rest} left over)", line)
    # Each motion line must hold exactly one frame.
    if frames:
        lines = np.array([line for _, line in values]).reshape(frames, n_channels) \
            if n_channels else np.zeros((frames, 0), int)
        if n_channels and not np.all(lines == lines[:, :1]):
            f = int(np.flatnonzero(np.any(lines != lines[:, :1], axis=1))[0])
            raise tokens.error(f"frame {f} does not fill one line with {n_channels} values",
                               int(lines[f, 0]))
    try:
        motion = np.array([float(v) for v, _ in values], dtype=float).reshape(frames, n_channels)
    except ValueError:
        for v, line in values:
            try:
                float(v)
            except ValueError:
                raise tokens.error(f"expected a number in the motion, got {v!r}", line) from None
    if not np.all(np.isfinite(motion)):
        index = int(np.flatnonzero(~np.isfinite(motion.ravel()))[0])
        raise tokens.error("expected finite motion values, got " + values[index][0],
                           values[index][1])

    n = len(names)
    local = np.zeros((frames, n, 4))
    local[..., 0] = 1.0
    root_translation = np.zeros((frames, 3))
    column = 0
    for j, chans in enumerate(channels):
        block = np.radians(motion[:, column:column + len(chans)])
        rot = [k for k, c in enumerate(chans) if c in _ROT_CHANNELS]
        if rot:
            axes = [_ROT_CHANNELS.index(chans[k]) for k in rot]
            local[:, j] = _rotation_from_channels(block[:, rot], axes)
        for k, c in enumerate(chans):
            if c in _POS_CHANNELS:
                root_translation[:, _POS_CHANNELS.index(c)] = motion[:, column + k] * scale
        column += len(chans)
    offsets = np.asarray(offsets, float) * scale
    skeleton = Skeleton.create(names, parents, offsets @ BVH_TO_Z_UP.T, channels=channels)
    local = quat_multiply(quat_multiply(_C_QUAT, local), _C_QUAT_INV)
    return Clip.create(skeleton, local, root_translation @ BVH_TO_Z_UP.T, frame_time)


def _channels_from_rotation(q, axes):
    """Angles (radians, (F, k)) of rotations about local axes in the listed order."""
    k = len(axes)
    if k == 0:
        return np.zeros(q.shape[:-1] + (0,))
    if k == 1:
        axis = axes[0]
        return (2.0 * np.arctan2(q[..., 1 + axis], q[..., 0]))[..., None]
    if k == 3:
        order = "".join("xyz"[a] for a in axes)
        return euler_angles_from_matrix(matrix_from_quat(q), order)
    raise ValueError(f"Cannot write a joint with {k} rotation channels; use 0, 1 or 3")


def _fmt(value):
    text = f"{value:.6f}"
    return "0.000000" if text == "-0.000000" else text


def bvh_text(clip, scale=1.0):
    """The BVH text of a clip (see `write_bvh`).

    Parameters
    ----------
    clip : Clip
        The clip to write (identity rest rotations).
    scale : float, optional
        Factor from file units to metres, ``> 0``.

    Returns
    -------
    str
        The BVH file's text, y-up, angles in degrees.

    Raises
    ------
    ValueError
        As for `write_bvh`.
    TypeError
        If ``clip`` is not a `Clip`.

    See Also
    --------
    write_bvh : write the text to a file.
    read_bvh : parse it back.
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> text = bvh_text(make_clip("walk"))
    >>> text.splitlines()[:2]
    ['HIERARCHY', 'ROOT Hips']
    """
    out = io.StringIO()
    write_bvh(clip, out, scale=scale)
    return out.getvalue()


def write_bvh(clip, destination, scale=1.0):
    r"""Write a :class:`Clip` as a y-up BVH file.

    The inverse of :func:`read_bvh`: z-up vectors become y-up by
    :math:`(x, y, z) \mapsto (x, z, -y)`, rotations by
    :math:`q \mapsto c^{-1} q c`, lengths are divided by ``scale``, angles are
    written in degrees with 6 decimals in each joint's channel order (Euler
    angles about the local axes). Leaf joints without channels whose name is
    ``<parent>_end`` are written as ``End Site``. BVH lists joints depth
    first: a skeleton in another topological order is read back in depth-first
    order (same tree, permuted indices). Reading the file back gives
    the clip to within 1e-6 degrees and metres, and writing that again gives
    the same text (except at gimbal lock of a joint's middle channel, where
    the Euler angles are not unique).

    Parameters
    ----------
    clip : Clip
        The motion to write (identity rest rotations).
    destination : str or os.PathLike or file object
        A path, or an open text file to write to.
    scale : float, optional
        Factor from file units to metres, as in `read_bvh`.

    Returns
    -------
    None
        The text of `bvh_text` is written to ``destination``.

    Raises
    ------
    ValueError
        If the skeleton has non-identity rest rotations (BVH has none), a
        joint has 2 rotation channels, or a channel-less leaf is not named
        ``<parent>_end``.
    TypeError
        If ``clip`` is not a :class:`Clip`.

    See Also
    --------
    read_bvh : the inverse.
    bvh_text : the text without a file.
    course/11_ik.ipynb : the skeleton and IK chapter.

    Examples
    --------
    >>> text = bvh_text(make_clip("reach"))
    >>> text.splitlines()[:3]
    ['HIERARCHY', 'ROOT Hips', '{']
    """
    if not isinstance(clip, Clip):
        raise TypeError(f"Expected `clip` to be a Clip, got {type(clip).__name__}")
    scale = check_scalar(scale, "scale", low=0.0, low_inclusive=False)
    skel = clip.skeleton
    if not np.allclose(np.abs(skel.rest_rotations[:, 0]), 1.0, rtol=0, atol=1e-12):
        raise ValueError("Expected a skeleton with identity `rest_rotations` (BVH has no rest "
                         "rotations); bake them into the clip's local rotations")
    children = [[] for _ in skel.names]
    for j, p in enumerate(skel.parents):
        if p >= 0:
            children[p].append(j)
    offsets = skel.offsets @ BVH_TO_Z_UP / scale   # row vectors: C^T o
    lines = ["HIERARCHY"]

    def emit(j, depth):
        pad = "\t" * depth
        name, chans = skel.names[j], skel.channels[j]
        if skel.parents[j] >= 0 and not chans and not children[j]:
            if name != skel.names[skel.parents[j]] + "_end":
                raise ValueError(f"Expected a channel-less leaf to be named "
                                 f"{skel.names[skel.parents[j]] + '_end'!r}, got {name!r}")
            lines.extend([pad + "End Site", pad + "{",
                          pad + "\tOFFSET " + " ".join(_fmt(v) for v in offsets[j]), pad + "}"])
            return
        lines.append(pad + ("ROOT " if skel.parents[j] < 0 else "JOINT ") + name)
        lines.append(pad + "{")
        lines.append(pad + "\tOFFSET " + " ".join(_fmt(v) for v in offsets[j]))
        lines.append(pad + f"\tCHANNELS {len(chans)}" + "".join(" " + c for c in chans))
        for child in children[j]:
            emit(child, depth + 1)
        lines.append(pad + "}")

    emit(int(np.flatnonzero(skel.parents < 0)[0]), 0)
    local = quat_multiply(quat_multiply(_C_QUAT_INV, clip.local_rotations), _C_QUAT)
    root_translation = clip.root_translation @ BVH_TO_Z_UP / scale
    columns = []
    for j, chans in enumerate(skel.channels):
        rot = [c for c in chans if c in _ROT_CHANNELS]
        angles = np.round(np.degrees(_channels_from_rotation(
            local[:, j], [_ROT_CHANNELS.index(c) for c in rot])), 6)
        angles = np.where(angles <= -180.0, angles + 360.0, angles)  # one text for +-180
        for c in chans:
            if c in _POS_CHANNELS:
                columns.append(root_translation[:, _POS_CHANNELS.index(c)])
            else:
                columns.append(angles[:, rot.index(c)])
    motion = np.stack(columns, axis=1) if columns else np.zeros((clip.n_frames, 0))
    lines.append("MOTION")
    lines.append(f"Frames: {clip.n_frames}")
    lines.append(f"Frame Time: {clip.frame_time:.10g}")
    for row in motion:
        lines.append(" ".join(_fmt(v) for v in row))
    text = "\n".join(lines) + "\n"
    if hasattr(destination, "write"):
        destination.write(text)
    else:
        with open(destination, "w", encoding="utf-8", newline="\n") as handle:
            handle.write(text)
