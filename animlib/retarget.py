r"""Motion retargeting (运动重定向; Gleicher 1998): move a motion to a character of other proportions.

Reusing a captured motion as it is on a character with other limb lengths fails where
the character meets the world: feet slide over the floor (foot skate, 打滑), sink into
it or float above it. Gleicher's answer, as the sheet states it, is a constrained
optimisation over a displacement of the motion:

.. math::

    m(t) = m_o(t) + d(t), \qquad
    \min_d\; g(m) = \int_t d(t)^2 \quad \text{s.t.} \quad f(m(t)) \diamond c,
    \;\; \diamond \in \{\le, \ge, =\}.

Here :math:`m` is the vector of the motion's degrees of freedom at time :math:`t` (the
root translation and small rotations of chosen joints), :math:`d(t)` a displacement per
DOF that is a cubic B-spline in time (its smoothness is the B-spline's; few control
points keep the change low-frequency, as Gleicher does), and the constraints are

* **foot plants** (equality): during each contact interval of the original motion the
  foot joint stays at one point of the floor -- the point is an unknown of the problem,
  so the new, shorter or longer stride finds its own footprints;
* **no floor penetration** (inequality): every foot joint stays at or above ``z = 0``.

A rotation DOF of joint :math:`j` is an extra rotation :math:`R_x(\delta_x) R_y(\delta_y)
R_z(\delta_z)` in the joint's parent frame, before the joint's own rotation, so its
Jacobian columns are exact: :math:`\partial p / \partial \delta = a \times (p - x_j)`
with :math:`a` the world axis of that elementary rotation (the same columns as an IK
Jacobian), and :math:`\partial p / \partial t_{root} = I`. The problem is solved by
sequential quadratic programming: at each iterate the constraints are linearised with
these analytic Jacobians (through forward kinematics), the quadratic objective is kept
exact, and the equality-constrained QP of the active set is solved from its KKT system
(floor constraints enter the active set when the step would break them and leave it
when their multiplier says so), with a backtracking line search on an exact-penalty
merit function. Constraints that cannot all be met give a least-squares best effort
and a report, never an exception.

Motions are :class:`animlib.skeleton.Clip` objects (z-up, metres). The chapter notebook
is ``course/12_motion.ipynb``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.interpolate import BSpline

from animlib._validation import check_array, check_scalar
from animlib.rotations import quat_from_axis_angle, quat_multiply, quat_rotate

__all__ = [
    "make_planted_walk",
    "FEET",
    "LEG_JOINTS",
    "scale_legs",
    "naive_retarget",
    "foot_contacts",
    "foot_skate",
    "floor_penetration",
    "RetargetResult",
    "retarget",
    "least_norm_displacement",
]

#: The foot joints of the course's humanoid whose plants and floor contact are constrained.
FEET = ("LeftToe_end", "RightToe_end", "LeftToe", "RightToe", "LeftFoot", "RightFoot")
#: The joints whose rotation is adjusted (with the root translation) by default.
LEG_JOINTS = ("LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot")
_LEG_BONES = ("LeftLeg", "LeftFoot", "LeftToe", "LeftToe_end",
              "RightLeg", "RightFoot", "RightToe", "RightToe_end")


def _sagittal_leg(hip, ankle, thigh, shin):
    """Hip and knee pitch (about y) that put the ankle at ``ankle`` (x, z), knee forward; shin pitch."""
    r = ankle - hip
    d = np.minimum(np.hypot(r[..., 0], r[..., 1]), 0.999 * (thigh + shin))
    psi = np.arctan2(-r[..., 0], -r[..., 1])  # direction of hip -> ankle, 0 = straight down
    gamma = np.arccos(np.clip((thigh**2 + d**2 - shin**2) / (2 * thigh * d), -1.0, 1.0))
    phi1 = psi - gamma                         # thigh pitch: the knee points forward (+x)
    knee = hip + thigh * np.stack([-np.sin(phi1), -np.cos(phi1)], axis=-1)
    to_ankle = hip + d[..., None] * np.stack([-np.sin(psi), -np.cos(psi)], axis=-1) - knee
    phi_shin = np.arctan2(-to_ankle[..., 0], -to_ankle[..., 1])
    return phi1, phi_shin - phi1, phi_shin


def make_planted_walk(cycles=2, speed=1.0, period=1.1, stance=0.6, fps=30):
    """A walk of the course's humanoid whose feet are planted exactly, made by leg IK.

    A motion capture of a walk has feet that stay put while they carry the body; the
    keyframed clips do not. This walk is built from its footprints: the hips move at a
    constant ``speed`` along +x with a small bob, each ankle rests on its footprint
    (foot flat, toes on the floor ``z = 0``) for the ``stance`` fraction of the
    ``period`` and swings to the next footprint on an arc, and the hip and knee angles
    come from the two-bone leg in the sagittal plane (law of cosines, knee forward).
    It is the "captured" motion of the retargeting demonstration.

    Parameters
    ----------
    cycles : int
        Gait cycles (>= 1).
    speed : float
        Walking speed (m/s, > 0).
    period : float
        Duration of one cycle, two steps (s, > 0).
    stance : float
        Fraction of the cycle a foot is on the floor (0.5 < stance < 1: both feet are
        down for a moment).
    fps : int
        Frames per second.

    Returns
    -------
    animlib.skeleton.Clip
        On :func:`animlib.skeleton.make_humanoid`, z-up.

    Raises
    ------
    ValueError
        If an argument is out of range.

    See Also
    --------
    retarget, foot_contacts, course/12_motion.ipynb

    Examples
    --------
    >>> walk = make_planted_walk()
    >>> from animlib.skeleton import clip_forward_kinematics
    >>> _, p = clip_forward_kinematics(walk)
    >>> toe = walk.skeleton.index("LeftToe")
    >>> bool(abs(p[:, toe, 2].min()) < 1e-9)
    True
    """
    from animlib.skeleton import Clip, make_humanoid

    cycles = check_scalar(cycles, "cycles", low=1, integer=True)
    speed = check_scalar(speed, "speed", low=0.0, low_inclusive=False)
    period = check_scalar(period, "period", low=0.0, low_inclusive=False)
    stance = check_scalar(stance, "stance", low=0.5, high=1.0, low_inclusive=False, high_inclusive=False)
    fps = check_scalar(fps, "fps", low=1, integer=True)
    skeleton = make_humanoid()
    offsets = skeleton.offsets
    n_frames = int(round(cycles * period * fps)) + 1
    t = np.arange(n_frames) / fps
    idx = {name: skeleton.index(name) for name in skeleton.names}
    thigh = -offsets[idx["LeftLeg"], 2]
    shin = -offsets[idx["LeftFoot"], 2]
    ankle_height = -offsets[idx["LeftToe"], 2]
    hip_drop = -offsets[idx["LeftUpLeg"], 2]
    stride = speed * period                        # one foot moves this far per cycle
    reach = 0.5 * stance * stride                   # footprint ahead of / behind the hip
    hips_z = np.sqrt((0.95 * (thigh + shin)) ** 2 - reach**2) + ankle_height + hip_drop - 0.01
    bob = 0.015
    root_world = np.column_stack([speed * t, np.zeros(n_frames),
                                  hips_z - bob + bob * np.cos(4 * np.pi * t / period)])
    rotations = np.tile([1.0, 0.0, 0.0, 0.0], (n_frames, skeleton.n_joints, 1))
    y_axis = np.array([0.0, 1.0, 0.0])
    for side, phase in (("Left", 0.0), ("Right", 0.5)):
        u = (t / period + phase) % 1.0               # 0 .. stance: on the floor; then swinging
        cycle = np.floor(t / period + phase)
        touch = (cycle + 0.5 * stance) * stride - phase * stride  # hip x at mid-stance + ...
        footprint = touch                              # ankle x of the current stance
        swing = np.clip((u - stance) / (1.0 - stance), 0.0, 1.0)
        smooth = 0.5 - 0.5 * np.cos(np.pi * swing)
        ankle_x = np.where(u < stance, footprint, footprint + smooth * stride)
        ankle_z = ankle_height + 0.08 * np.sin(np.pi * swing) * (u >= stance)
        hip = np.column_stack([root_world[:, 0], root_world[:, 2] - hip_drop])
        phi_hip, phi_knee, phi_shin = _sagittal_leg(hip, np.column_stack([ankle_x, ankle_z]), thigh, shin)
        rotations[:, idx[f"{side}UpLeg"]] = quat_from_axis_angle(y_axis, phi_hip)
        rotations[:, idx[f"{side}Leg"]] = quat_from_axis_angle(y_axis, phi_knee)
        rotations[:, idx[f"{side}Foot"]] = quat_from_axis_angle(y_axis, -phi_shin)  # foot flat
        arm = idx[f"{side}UpperArm"]
        down = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), np.radians(-80.0 if side == "Left" else 80.0))
        swing_arm = quat_from_axis_angle(y_axis, 0.35 * np.sin(2 * np.pi * (t / period + phase)))
        rotations[:, arm] = quat_multiply(swing_arm, down)
    root = int(np.flatnonzero(skeleton.parents < 0)[0])
    return Clip.create(skeleton, rotations, root_world - offsets[root], 1.0 / fps, name="planted_walk")


def scale_legs(skeleton, factor):
    """A character like ``skeleton`` whose legs are ``factor`` times as long.

    The thigh, shin and foot bones of the course's humanoid are scaled, and the hips'
    rest height with them, so that the new character stands on the floor in its rest
    pose too.

    Parameters
    ----------
    skeleton : animlib.skeleton.Skeleton
        The course's humanoid (:func:`animlib.skeleton.make_humanoid`) or one with its
        leg joint names.
    factor : float
        Leg length ratio (> 0).

    Returns
    -------
    animlib.skeleton.Skeleton

    Raises
    ------
    ValueError
        If ``factor`` <= 0 or a leg joint is missing.

    See Also
    --------
    naive_retarget, retarget, course/12_motion.ipynb

    Examples
    --------
    >>> from animlib.skeleton import make_humanoid
    >>> tall = scale_legs(make_humanoid(), 1.3)
    >>> round(float(tall.offsets[tall.index("LeftLeg"), 2]), 3)
    -0.546
    """
    from animlib.skeleton import Skeleton

    factor = check_scalar(factor, "factor", low=0.0, low_inclusive=False)
    offsets = np.array(skeleton.offsets)
    indices = [skeleton.index(name) for name in _LEG_BONES]
    leg_height = -sum(offsets[skeleton.index(n), 2] for n in ("LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe"))
    offsets[indices] *= factor
    root = int(np.flatnonzero(skeleton.parents < 0)[0])
    new_leg = -sum(offsets[skeleton.index(n), 2] for n in ("LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe"))
    offsets[root, 2] += new_leg - leg_height
    return Skeleton.create(skeleton.names, skeleton.parents, offsets, skeleton.rest_rotations,
                           skeleton.channels, skeleton.limits)


def naive_retarget(clip, skeleton):
    """Reuse a motion as it is: the same joint rotations and root path on another skeleton.

    This is the baseline that fails: with other leg lengths the feet skate, float or
    sink (the sheet: "simply reusing the original motion makes the interaction of the
    character with other objects fail").

    Parameters
    ----------
    clip : animlib.skeleton.Clip
    skeleton : animlib.skeleton.Skeleton
        Same joints as ``clip.skeleton`` (other offsets).

    Returns
    -------
    animlib.skeleton.Clip

    Raises
    ------
    ValueError
        If the joint names differ.

    Examples
    --------
    >>> walk = make_planted_walk(cycles=1)
    >>> naive_retarget(walk, scale_legs(walk.skeleton, 0.7)).n_frames == walk.n_frames
    True
    """
    from animlib.skeleton import Clip

    if tuple(skeleton.names) != tuple(clip.skeleton.names):
        raise ValueError("Expected `skeleton` with the joints of `clip.skeleton`, got other joint names")
    return Clip.create(skeleton, clip.local_rotations, clip.root_translation, clip.frame_time,
                       name=f"{clip.name}_naive")


def foot_contacts(clip, joint, *, height=0.005, speed=None):
    """Contact intervals of a foot joint: frames where it is near the floor (and, optionally, slow).

    Parameters
    ----------
    clip : animlib.skeleton.Clip
    joint : str
        A joint name (e.g. ``"LeftToe"``).
    height : float
        Largest height above ``z = 0`` of a contact (m, >= 0).
    speed : float, optional
        Largest horizontal speed of a contact (m/s, >= 0); no speed test by default
        (a foot on the floor is in contact, even where the motion lets it slide:
        that slide is the foot skate the plants remove).

    Returns
    -------
    list of (int, int)
        ``(first, last)`` frames of each interval (inclusive).

    Raises
    ------
    ValueError
        If the joint is unknown or a threshold is negative.

    See Also
    --------
    foot_skate, retarget

    Examples
    --------
    >>> from animlib.skeleton import load_clip
    >>> len(foot_contacts(load_clip("walk"), "LeftToe_end")) >= 1
    True
    """
    from animlib.skeleton import clip_forward_kinematics

    height = check_scalar(height, "height", low=0.0)
    speed = np.inf if speed is None else check_scalar(speed, "speed", low=0.0)
    j = clip.skeleton.index(joint)
    _, positions = clip_forward_kinematics(clip)
    p = positions[:, j]
    v = np.zeros(len(p))
    v[1:] = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1) / clip.frame_time
    v[0] = v[1] if len(v) > 1 else 0.0
    on = (p[:, 2] <= height) & (v <= speed)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2]) if b - a >= 2]


def foot_skate(positions, intervals, frame_time=None):
    """Foot skate: mean horizontal slide of a foot per contact frame (m; m/s with ``frame_time``).

    Parameters
    ----------
    positions : array_like, shape (F, 3)
        The foot joint's world positions.
    intervals : sequence of (int, int)
        Contact intervals (inclusive), e.g. from :func:`foot_contacts`.
    frame_time : float, optional
        Seconds per frame; given, the result is a speed.

    Returns
    -------
    float
        0 when the foot stays put during every contact.

    Examples
    --------
    >>> round(foot_skate(np.array([[0, 0, 0], [0.01, 0, 0], [0.02, 0, 0]]), [(0, 2)]), 12)
    0.01
    """
    p = check_array(positions, "positions", shape=(None, 3))
    checked = []
    for interval in intervals:
        first, last = (check_scalar(v, "intervals", low=0, high=len(p) - 1, integer=True) for v in interval)
        checked.append((first, last))
    intervals = checked
    if frame_time is not None:
        frame_time = check_scalar(frame_time, "frame_time", low=0.0, low_inclusive=False)
    slides = [np.linalg.norm(np.diff(p[a:b + 1, :2], axis=0), axis=1) for a, b in intervals if b > a]
    if not slides:
        return 0.0
    mean = float(np.mean(np.concatenate(slides)))
    return mean / frame_time if frame_time else mean


def floor_penetration(positions):
    """Deepest point below the floor ``z = 0`` of some joint positions (m, >= 0).

    Examples
    --------
    >>> floor_penetration(np.array([[0.0, 0.0, 0.1], [0.0, 0.0, -0.03]]))
    0.03
    """
    positions = check_array(positions, "positions", shape=(..., 3))
    return float(max(0.0, -np.min(positions[..., 2], initial=0.0)))


@dataclasses.dataclass(frozen=True)
class RetargetResult:
    """What :func:`retarget` returns.

    Attributes
    ----------
    clip : animlib.skeleton.Clip
        The retargeted motion :math:`m = m_o + d`.
    displacement : numpy.ndarray, shape (F, D)
        :math:`d(t)` per frame and DOF (root translation in m, then joint rotations in rad).
    dof_names : tuple of str
    plants : numpy.ndarray, shape (P, 3)
        The footprint of each constrained contact interval (m).
    objective : float
        :math:`\\sum_t |d(t)|^2 \\Delta t` (the discrete :math:`\\int d^2`).
    max_violation : float
        Largest constraint violation left (m).
    success : bool
        Whether every constraint is met to ``tol`` (the solver's end is linear: at its
        default 60 iterations it meets the course's plants to a few millimetres, not
        always to ``tol``; ``max_violation`` says how far).
    message : str
        The solver's report.
    """

    clip: object
    displacement: np.ndarray
    dof_names: tuple
    plants: np.ndarray
    objective: float
    max_violation: float
    success: bool
    message: str


def _bspline_basis(n_frames, n_controls):
    degree = 3
    n_controls = max(n_controls, degree + 1)
    inner = np.linspace(0.0, 1.0, n_controls - degree + 1)
    knots = np.concatenate([[0.0] * degree, inner, [1.0] * degree])
    t = np.linspace(0.0, 1.0, n_frames)
    return BSpline.design_matrix(t, knots, degree).toarray()


def retarget(clip, skeleton, contacts=None, *, joints=LEG_JOINTS, feet=FEET, n_controls=None,
             tol=1e-4, max_iterations=60):
    r"""Retarget ``clip`` to ``skeleton`` with foot plants and no floor penetration (Gleicher 1998).

    Solves the problem of the module docstring: the displacement :math:`d(t)` of the
    root translation and of the rotations of ``joints`` is a cubic B-spline with
    ``n_controls`` control points per DOF; the unknowns are the control points and the
    footprint of each contact; SQP (see the module docstring) minimises
    :math:`\sum_t |d(t)|^2` subject to the
    plants (each foot of ``contacts`` at its footprint throughout its interval, at the
    height it had in the original) and ``z >= 0`` for every joint of ``feet``.

    Parameters
    ----------
    clip : animlib.skeleton.Clip
        The original motion :math:`m_o`.
    skeleton : animlib.skeleton.Skeleton
        The new character (same joints, other proportions).
    contacts : dict, optional
        ``{foot joint: [(first, last), ...]}``; by default :func:`foot_contacts` of the
        original motion for ``LeftToe_end`` and ``RightToe_end``.
    joints : sequence of str
        Joints whose rotation is displaced (three DOFs each).
    feet : sequence of str
        Joints kept above the floor.
    n_controls : int, optional
        B-spline control points per DOF (default: one per 4 frames, at least 4).
    tol : float
        Constraint tolerance (m).
    max_iterations : int
        SQP iteration cap.

    Returns
    -------
    RetargetResult

    Raises
    ------
    ValueError
        If the skeletons have different joints, a joint is unknown, or an interval is
        outside the clip.

    See Also
    --------
    naive_retarget, foot_skate, course/12_motion.ipynb

    Examples
    --------
    >>> walk = make_planted_walk(cycles=1)
    >>> short = scale_legs(walk.skeleton, 0.7)
    >>> result = retarget(walk, short)
    >>> bool(result.max_violation < 5e-3)   # the naive reuse misses by about 5 cm
    True
    """
    from animlib.skeleton import Clip, clip_forward_kinematics, forward_kinematics

    if tuple(skeleton.names) != tuple(clip.skeleton.names):
        raise ValueError("Expected `skeleton` with the joints of `clip.skeleton`, got other joint names")
    tol = check_scalar(tol, "tol", low=0.0, low_inclusive=False)
    max_iterations = check_scalar(max_iterations, "max_iterations", low=1, integer=True)
    n_frames = clip.n_frames
    if contacts is None:
        contacts = {foot: foot_contacts(clip, foot) for foot in ("LeftToe_end", "RightToe_end")}
    joint_ids = [skeleton.index(j) for j in joints]
    feet_ids = [skeleton.index(f) for f in feet]
    plants = []  # (joint index, first, last, height)
    _, original = clip_forward_kinematics(clip)
    for foot, intervals in contacts.items():
        j = skeleton.index(foot)
        for first, last in intervals:
            first = check_scalar(first, "contacts", low=0, high=n_frames - 1, integer=True)
            last = check_scalar(last, "contacts", low=first, high=n_frames - 1, integer=True)
            plants.append((j, first, last, float(np.mean(original[first:last + 1, j, 2]))))
    n_controls = (max(4, n_frames // 4) if n_controls is None
                  else check_scalar(n_controls, "n_controls", low=4, integer=True))
    basis = _bspline_basis(n_frames, n_controls)               # (F, C)
    n_dofs = 3 + 3 * len(joint_ids)
    n_spline = n_controls * n_dofs
    n_vars = n_spline + 2 * len(plants)
    parents, offsets = skeleton.parents, skeleton.offsets
    root = int(np.flatnonzero(parents < 0)[0])
    axes = np.eye(3)
    gram = basis.T @ basis * clip.frame_time                   # the discrete integral of d^2

    def unpack(x):
        controls = x[:n_spline].reshape(n_dofs, n_controls)
        return basis @ controls.T, x[n_spline:].reshape(-1, 2)  # d (F, D), plant xy (P, 2)

    def pose(d):
        rotations = np.array(clip.local_rotations)
        for k, j in enumerate(joint_ids):  # R_x(dx) R_y(dy) R_z(dz) before the joint's rotation
            extra = quat_multiply(quat_multiply(
                quat_from_axis_angle(axes[0], d[:, 3 + 3 * k]),
                quat_from_axis_angle(axes[1], d[:, 4 + 3 * k])),
                quat_from_axis_angle(axes[2], d[:, 5 + 3 * k]))
            rotations[:, j] = quat_multiply(extra, rotations[:, j])
        return rotations, clip.root_translation + d[:, :3]

    cache = {}

    def kinematics(x):
        key = x.tobytes()
        if key not in cache:
            d, plant_xy = unpack(x)
            rotations, translation = pose(d)
            world_rot, world_pos = forward_kinematics(parents, offsets, rotations, translation)
            cache.clear()
            cache[key] = (d, plant_xy, rotations, world_rot, world_pos)
        return cache[key]

    def ancestors(j):
        chain = []
        while j >= 0:
            chain.append(j)
            j = parents[j]
        return chain

    def point_jacobian(x, j, frames):
        """d position of joint j at ``frames`` / d spline variables, shape (len(frames), 3, n_vars)."""
        d, _, rotations, world_rot, world_pos = kinematics(x)
        jac_dof = np.zeros((len(frames), 3, n_dofs))
        jac_dof[:, :, :3] = np.eye(3)
        chain = set(ancestors(j))
        p = world_pos[frames, j]
        for k, a in enumerate(joint_ids):
            if a not in chain:
                continue
            parent_rot = (world_rot[frames, parents[a]] if parents[a] >= 0
                          else np.tile([1.0, 0.0, 0.0, 0.0], (len(frames), 1)))
            qx = quat_from_axis_angle(axes[0], d[frames, 3 + 3 * k])
            qy = quat_from_axis_angle(axes[1], d[frames, 4 + 3 * k])
            world_axes = [quat_rotate(parent_rot, axes[0]),
                          quat_rotate(quat_multiply(parent_rot, qx), axes[1]),
                          quat_rotate(quat_multiply(quat_multiply(parent_rot, qx), qy), axes[2])]
            lever = p - world_pos[frames, a]
            for c in range(3):
                jac_dof[:, :, 3 + 3 * k + c] = np.cross(world_axes[c], lever)
        # chain rule through the B-spline: d d_f / d controls = basis[f]
        jac = np.einsum("fid,fc->fidc", jac_dof, basis[frames]).reshape(len(frames), 3, n_spline)
        return np.concatenate([jac, np.zeros((len(frames), 3, n_vars - n_spline))], axis=2)

    def objective(x):
        controls = x[:n_spline].reshape(n_dofs, n_controls)
        return float(np.einsum("dc,ce,de->", controls, gram, controls))

    def objective_grad(x):
        controls = x[:n_spline].reshape(n_dofs, n_controls)
        return np.concatenate([(2.0 * controls @ gram).ravel(), np.zeros(n_vars - n_spline)])

    def eq(x):
        _, plant_xy, _, _, world_pos = kinematics(x)
        out = [world_pos[a:b + 1, j] - np.array([*plant_xy[p], h])
               for p, (j, a, b, h) in enumerate(plants)]
        return np.concatenate(out).ravel() if out else np.zeros(0)

    def eq_jac(x):
        rows = []
        for p, (j, a, b, _) in enumerate(plants):
            jac = point_jacobian(x, j, np.arange(a, b + 1))
            jac[:, 0, n_spline + 2 * p] -= 1.0
            jac[:, 1, n_spline + 2 * p + 1] -= 1.0
            rows.append(jac.reshape(-1, n_vars))
        return np.concatenate(rows) if rows else np.zeros((0, n_vars))

    planted = np.zeros((len(feet_ids), n_frames), dtype=bool)  # rows already fixed by a plant
    for j, a, b, _ in plants:
        if j in feet_ids:
            planted[feet_ids.index(j), a:b + 1] = True
    free = ~planted.ravel()

    def ineq(x):
        _, _, _, _, world_pos = kinematics(x)
        return world_pos[:, feet_ids, 2].T.ravel()[free]

    def ineq_jac(x):
        frames = np.arange(n_frames)
        return np.concatenate([point_jacobian(x, j, frames)[:, 2, :] for j in feet_ids])[free]

    x0 = np.zeros(n_vars)
    if plants:  # start each footprint where the naive motion puts the foot
        _, _, _, _, pos0 = kinematics(x0)
        x0[n_spline:] = np.array([pos0[a:b + 1, j, :2].mean(axis=0) for j, a, b, _ in plants]).ravel()
    hessian = np.zeros((n_vars, n_vars))
    hessian[:n_spline, :n_spline] = 2.0 * np.kron(np.eye(n_dofs), gram)
    x, message = _sqp(x0, hessian, eq, eq_jac, ineq, ineq_jac, tol, max_iterations)
    violation = max(float(np.max(np.abs(eq(x)), initial=0.0)),
                    float(max(0.0, -np.min(ineq(x), initial=0.0))))
    d, plant_xy = unpack(x)
    rotations, translation = pose(d)
    heights = np.array([h for *_, h in plants]).reshape(-1, 1)
    result_clip = Clip.create(skeleton, rotations, translation, clip.frame_time, name=f"{clip.name}_retargeted")
    names = ("root_x", "root_y", "root_z") + tuple(f"{j}_{c}" for j in joints for c in "xyz")
    return RetargetResult(result_clip, d, names, np.column_stack([plant_xy, heights]) if plants else
                          np.zeros((0, 3)), objective(x), violation, bool(violation <= tol),
                          message)


def _sqp(x, hessian, eq, eq_jac, ineq, ineq_jac, tol, max_iterations, penalty=1e3, radius=0.2):
    """Minimise x^T H x / 2 subject to eq(x) = 0, ineq(x) >= 0 (see :func:`retarget`).

    Sequential quadratic programming with the objective's exact Hessian (Gauss-Newton:
    the constraints' curvature is left out, so the end of the convergence is linear):
    each iteration linearises the constraints at the iterate and solves one
    equality-constrained QP from its KKT system, with the floor rows that are violated
    or were binding (positive multiplier) treated as equalities. The KKT matrix is
    regularised (``-1e-10 I`` in its constraint block) so that dependent or
    contradictory constraints give a least-squares compromise, not a singular matrix.
    The step is capped at ``radius`` per variable (the linearisation of forward
    kinematics holds near the iterate) and shortened by backtracking on the
    exact-penalty merit ``x^T H x / 2 + penalty * |violation|_1``.
    """
    n = x.size
    regular = hessian + 1e-9 * np.eye(n)

    def measure(z):
        c, g = eq(z), ineq(z)
        return (np.abs(c).sum() + np.maximum(-g, 0.0).sum(),
                max(float(np.max(np.abs(c), initial=0.0)), float(max(0.0, -np.min(g, initial=0.0)))))

    def merit(z):
        return 0.5 * z @ hessian @ z + penalty * measure(z)[0]

    binding = None
    message = f"iteration cap ({max_iterations}) reached"
    for iteration in range(1, max_iterations + 1):  # sequential by nature
        c, a = eq(x), eq_jac(x)
        g, big_g = ineq(x), ineq_jac(x)
        active = g < 1e-9 if binding is None else (g < 1e-9) | binding
        m = np.concatenate([a, big_g[active]])
        k = len(m)
        kkt = np.block([[regular, m.T], [m, -1e-10 * np.eye(k)]])
        sol = np.linalg.solve(kkt, np.concatenate([-hessian @ x, -c, -g[active]]))
        step, nu = sol[:n], sol[n:]
        binding = np.zeros_like(active)
        binding[np.flatnonzero(active)[-nu[len(c):] > 0.0]] = True  # floor rows that push
        longest = np.max(np.abs(step), initial=0.0)
        if longest > radius:
            step = step * (radius / longest)
        alpha, base = 1.0, merit(x)
        while alpha > 1e-3 and merit(x + alpha * step) > base:
            alpha *= 0.5
        if alpha <= 1e-3:
            if measure(x)[1] <= tol:
                message = f"converged in {iteration} iterations (constraints met; no step lowers the objective further)"
            else:
                message = (f"stopped after {iteration} iterations: no step lowers the merit "
                           "(the constraints may contradict); best effort returned")
            break
        x = x + alpha * step
        if measure(x)[1] <= tol and alpha * longest <= 1e-6 * max(1.0, np.max(np.abs(x))):
            message = f"converged in {iteration} iterations"
            break
    return x, message


def least_norm_displacement(jacobian, residual, metric=None):
    r"""The smallest displacement that meets linearised constraints: one step of the retargeting solve.

    For constraints linearised at the original motion, :math:`J d = r` (``r = c - f(m_o)``),
    the displacement of least :math:`d^T M d` is

    .. math:: d = M^{-1} J^T (J M^{-1} J^T)^{-1} r ,

    the minimum-norm solution (:math:`M = I`: the pseudo-inverse :math:`J^+ r`). It is
    what :func:`retarget`'s QP gives for a single equality constraint with no floor.

    Parameters
    ----------
    jacobian : array_like, shape (k, n)
        Constraint Jacobian, full row rank (k <= n).
    residual : array_like, shape (k,)
        What the constraints lack, :math:`c - f(m_o)`.
    metric : array_like, shape (n, n), optional
        Symmetric positive definite :math:`M` (identity by default).

    Returns
    -------
    numpy.ndarray, shape (n,)

    Raises
    ------
    ValueError
        If the shapes disagree, a value is not finite, ``k > n``, the rows of the
        Jacobian are dependent or ``metric`` is not positive definite.

    See Also
    --------
    retarget, course/12_motion.ipynb

    Examples
    --------
    >>> d = least_norm_displacement([[1.0, 1.0]], [2.0])
    >>> d.tolist()
    [1.0, 1.0]
    """
    j = check_array(jacobian, "jacobian", shape=(None, None))
    k, n = j.shape
    r = check_array(residual, "residual", shape=(k,))
    if k > n:
        raise ValueError(f"Expected `jacobian` with at most as many rows as columns, got shape {j.shape}")
    if metric is None:
        m_inv_jt = j.T
    else:
        m = check_array(metric, "metric", shape=(n, n))
        if not np.allclose(m, m.T, rtol=1e-10, atol=1e-12):
            raise ValueError("Expected `metric` to be symmetric, got an asymmetric matrix")
        try:
            chol = np.linalg.cholesky(m)
        except np.linalg.LinAlgError:
            raise ValueError("Expected `metric` to be positive definite, got one that is not") from None
        m_inv_jt = np.linalg.solve(chol.T, np.linalg.solve(chol, j.T))
    gram = j @ m_inv_jt
    if np.linalg.matrix_rank(gram) < k:
        raise ValueError(f"Expected `jacobian` with independent rows, got rank {np.linalg.matrix_rank(gram)} < {k}")
    return m_inv_jt @ np.linalg.solve(gram, r)
