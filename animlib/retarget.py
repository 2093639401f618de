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
Jacobian), and :math:`\partial p / \partial t_{root} = I`; their second derivatives are
as simple, :math:`\partial^2 p / \partial\delta_r \partial\delta_s = a_r \times (a_s \times
(p - x_s))` for :math:`\delta_r` on the chain before :math:`\delta_s`. The problem is solved
by sequential quadratic programming (SQP): at each iterate the constraints are linearised
with these analytic Jacobians (through forward kinematics), the QP's Hessian is the
Hessian of the Lagrangian (the objective's plus the constraints' curvature weighted by
the multipliers, kept positive definite on the constraints' tangent space), the floor
rows enter by an exact active set (the QP's dual is a non-negative least-squares
problem), and every trial point is projected back onto the constraints by Newton's
method in the metric of the objective (feasibility restoration: the minimum-norm
correction :math:`d \leftarrow d - M^{-1} J^T (J M^{-1} J^T)^{-1} r`, quadratic near a
feasible point) and kept if it lowers :math:`\int d^2`. The constraints are met to
about 1e-12 m where they can be met at all; constraints that cannot be met give a
best effort and a :class:`animlib.errors.ConvergenceWarning` with the residual.

Motions are :class:`animlib.skeleton.Clip` objects (z-up, metres). The chapter notebook
is ``course/12_motion.ipynb``.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import scipy.linalg
import scipy.optimize
from scipy.interpolate import BSpline

from animlib._validation import check_array, check_scalar
from animlib.errors import ConvergenceWarning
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

    See Also
    --------
    retarget, scale_legs, course/12_motion.ipynb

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

    Raises
    ------
    ValueError
        If ``positions`` is not of shape (F, 3) or finite, an interval lies outside
        the frames, or ``frame_time`` <= 0.

    See Also
    --------
    foot_contacts, retarget, course/12_motion.ipynb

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

    Parameters
    ----------
    positions : array_like, shape (..., 3)
        Joint positions, m (z up).

    Returns
    -------
    float
        ``max(0, -min z)``.

    Raises
    ------
    ValueError
        If ``positions`` does not end in 3 components or is not finite.

    See Also
    --------
    foot_skate, retarget, course/12_motion.ipynb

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
        Largest constraint violation left (m): the largest plant residual and the
        deepest point of a constrained foot below the floor.
    success : bool
        Whether every constraint is met to ``tol`` (otherwise :func:`retarget` has
        warned with a :class:`animlib.errors.ConvergenceWarning`).
    message : str
        The solver's report.

    See Also
    --------
    retarget, course/12_motion.ipynb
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


def _default_controls(n_frames):
    """One B-spline control point per two frames (at least 4)."""
    return max(4, (n_frames + 1) // 2)


def retarget(clip, skeleton, contacts=None, *, joints=LEG_JOINTS, feet=FEET, n_controls=None,
             tol=1e-4, max_iterations=100):
    r"""Retarget ``clip`` to ``skeleton`` with foot plants and no floor penetration (Gleicher 1998).

    Solves the problem of the module docstring: the displacement :math:`d(t)` of the
    root translation and of the rotations of ``joints`` is a cubic B-spline with
    ``n_controls`` control points per DOF; the unknowns are the control points and the
    footprint of each contact; SQP (see the module docstring) minimises
    :math:`\sum_t |d(t)|^2 \Delta t` subject to the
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
        B-spline control points per DOF (>= 4; default one per two frames). Fewer
        leave too few DOFs for the plants: with one per four frames the plant rows
        are nearly dependent and the course's walk is met only by bending the legs
        by 50-80 degrees. Many more (one per frame) make the sampled
        :math:`\sum_t |d(t)|^2` blind to oscillations of the end control points
        between frames, and the solve ill-conditioned.
    tol : float
        Constraint tolerance (m, > 0).
    max_iterations : int
        SQP iteration cap (>= 1).

    Returns
    -------
    RetargetResult

    Raises
    ------
    ValueError
        If the skeletons have different joints, a joint is unknown, or an interval is
        outside the clip.

    Warns
    -----
    animlib.errors.ConvergenceWarning
        If the constraints are not met to ``tol`` (they contradict each other, or the
        DOFs cannot reach them); the result is the best effort and
        ``result.success`` is False.

    See Also
    --------
    naive_retarget, foot_skate, course/12_motion.ipynb

    Examples
    --------
    >>> walk = make_planted_walk(cycles=1)
    >>> short = scale_legs(walk.skeleton, 0.7)
    >>> result = retarget(walk, short)
    >>> bool(result.success and result.max_violation <= 1e-4)   # naive reuse misses by ~5 cm
    True
    """
    from animlib.skeleton import Clip

    if tuple(skeleton.names) != tuple(clip.skeleton.names):
        raise ValueError("Expected `skeleton` with the joints of `clip.skeleton`, got other joint names")
    tol = check_scalar(tol, "tol", low=0.0, low_inclusive=False)
    max_iterations = check_scalar(max_iterations, "max_iterations", low=1, integer=True)
    n_frames = clip.n_frames
    n_controls = (_default_controls(n_frames) if n_controls is None
                  else check_scalar(n_controls, "n_controls", low=4, integer=True))
    problem = _RetargetProblem(clip, skeleton, contacts, joints, feet, n_controls)
    x, message = _sqp(problem.initial_guess(), problem.hessian, problem.evaluate, problem.lagrangian_hessian,
                      tol, max_iterations, metric_qp=problem.metric_qp)
    c, _, g, _ = problem.evaluate(x, jacobians=False)
    violation = _violation(c, g)
    success = violation <= tol
    if not success:
        warnings.warn(f"retarget: constraints met only to {violation:.2e} m > tol = {tol:.1e} m ({message}); "
                      "best effort returned", ConvergenceWarning, stacklevel=2)
    d, plant_xy = problem.unpack(x)
    rotations, translation = problem.pose(d)
    result_clip = Clip.create(skeleton, rotations, translation, clip.frame_time, name=f"{clip.name}_retargeted")
    names = ("root_x", "root_y", "root_z") + tuple(f"{j}_{c}" for j in joints for c in "xyz")
    plants = (np.column_stack([plant_xy, problem.plant_heights]) if problem.n_plants else np.zeros((0, 3)))
    return RetargetResult(result_clip, d, names, plants, problem.objective(x), violation, bool(success), message)


def _violation(c, g):
    """Largest equality residual or inequality violation (the constraint measure of the report)."""
    return max(float(np.max(np.abs(c), initial=0.0)), float(max(0.0, -np.min(g, initial=0.0))))


class _RetargetProblem:
    r"""The constraints of :func:`retarget` and their Jacobians, over x = (B-spline controls, footprints).

    ``evaluate(x)`` runs forward kinematics once and returns the plant residuals ``c``
    (3 per planted frame), their Jacobian, the floor heights ``g`` of the unplanted
    feet frames and theirs. The Jacobians are assembled per frame from the IK columns
    :math:`a \times (p - x_j)` of every displaced joint (vectorised over frames and
    targets) and chained through the B-spline basis.
    """

    def __init__(self, clip, skeleton, contacts, joints, feet, n_controls):
        from animlib.skeleton import clip_forward_kinematics

        n_frames = clip.n_frames
        self.clip, self.skeleton = clip, skeleton
        if contacts is None:
            contacts = {foot: foot_contacts(clip, foot) for foot in ("LeftToe_end", "RightToe_end")}
        self.joint_ids = np.array([skeleton.index(j) for j in joints], dtype=int)
        feet_ids = [skeleton.index(f) for f in feet]
        _, original = clip_forward_kinematics(clip)
        plants = []  # (joint index, first, last, height)
        for foot, intervals in contacts.items():
            j = skeleton.index(foot)
            for first, last in intervals:
                first = check_scalar(first, "contacts", low=0, high=n_frames - 1, integer=True)
                last = check_scalar(last, "contacts", low=first, high=n_frames - 1, integer=True)
                plants.append((j, first, last, float(np.mean(original[first:last + 1, j, 2]))))
        self.n_plants = len(plants)
        self.plant_heights = np.array([h for *_, h in plants]).reshape(-1, 1)
        self.basis = _bspline_basis(n_frames, n_controls)                 # (F, C)
        self.n_controls = n_controls
        self.n_dofs = 3 + 3 * len(self.joint_ids)
        self.n_spline = n_controls * self.n_dofs
        self.n_vars = self.n_spline + 2 * len(plants)
        parents = skeleton.parents
        targets = sorted({j for j, *_ in plants} | set(feet_ids))
        self.targets = np.array(targets, dtype=int)
        column = {j: k for k, j in enumerate(targets)}
        # moves[k, t]: does displaced joint k move target t (is it a proper ancestor of it)?
        self.moves = np.zeros((len(self.joint_ids), len(targets)), dtype=bool)
        for t, j in enumerate(targets):
            a = parents[j]
            while a >= 0:
                self.moves[self.joint_ids == a, t] = True
                a = parents[a]
        # the plant rows: (frame, target, component) and the footprint column of each
        frames, tcol, comp, prow = [], [], [], []
        planted = np.zeros((len(targets), n_frames), dtype=bool)
        for p, (j, a, b, _) in enumerate(plants):
            f = np.repeat(np.arange(a, b + 1), 3)
            frames.append(f)
            tcol.append(np.full(f.size, column[j]))
            comp.append(np.tile(np.arange(3), b - a + 1))
            prow.append(np.full(f.size, p))
            planted[column[j], a:b + 1] = True
        cat = (lambda v: np.concatenate(v).astype(int) if v else np.zeros(0, dtype=int))
        self.eq_frame, self.eq_target, self.eq_comp, self.eq_plant = cat(frames), cat(tcol), cat(comp), cat(prow)
        self.eq_height = np.where(self.eq_comp == 2, self.plant_heights.ravel()[self.eq_plant]
                                  if plants else 0.0, 0.0)
        # the floor rows: every (foot, frame) a plant of that joint does not already fix
        feet_cols = np.array([column[j] for j in feet_ids], dtype=int)
        free = ~planted[feet_cols]                                           # (feet, F)
        fi, ff = np.nonzero(free)
        self.in_target, self.in_frame = feet_cols[fi], ff
        # _before[r, s]: rotation DOF r precedes s on a chain (ancestor joint, or same joint, earlier axis)
        k = len(self.joint_ids)
        ancestor = np.zeros((k, k), dtype=bool)
        for s_, joint in enumerate(self.joint_ids):
            a = parents[joint]
            while a >= 0:
                ancestor[self.joint_ids == a, s_] = True
                a = parents[a]
        same = np.eye(k, dtype=bool)
        axis_order = np.triu(np.ones((3, 3), dtype=bool))
        self._before = np.kron(ancestor, np.ones((3, 3), dtype=bool)) | np.kron(same, axis_order)
        gram = self.basis.T @ self.basis * clip.frame_time                   # the discrete integral of d^2
        self.gram = gram
        self.hessian = np.zeros((self.n_vars, self.n_vars))
        self.hessian[:self.n_spline, :self.n_spline] = 2.0 * np.kron(np.eye(self.n_dofs), gram)

    def metric_qp(self, a_eq, g_jac, shift):
        """The :class:`_MetricQP` of the objective's Hessian plus ``shift`` times the identity."""
        return _MetricQP(2.0 * self.gram + shift * np.eye(self.n_controls), self.n_dofs, shift, a_eq, g_jac)

    def unpack(self, x):
        controls = x[:self.n_spline].reshape(self.n_dofs, self.n_controls)
        return self.basis @ controls.T, x[self.n_spline:].reshape(-1, 2)  # d (F, D), footprints (P, 2)

    def objective(self, x):
        controls = x[:self.n_spline].reshape(self.n_dofs, self.n_controls)
        return float(np.einsum("dc,ce,de->", controls, self.gram, controls))

    def _extra(self, d):
        """The displacement rotations R_x R_y R_z of each displaced joint and the partial products."""
        axes = np.eye(3)
        angles = d[:, 3:].reshape(len(d), -1, 3)                             # (F, K, 3)
        qx = quat_from_axis_angle(axes[0], angles[..., 0])
        qy = quat_from_axis_angle(axes[1], angles[..., 1])
        qz = quat_from_axis_angle(axes[2], angles[..., 2])
        qxy = quat_multiply(qx, qy)
        return qx, qxy, quat_multiply(qxy, qz)

    def pose(self, d):
        rotations = np.array(self.clip.local_rotations)
        extra = self._extra(d)[2]
        rotations[:, self.joint_ids] = quat_multiply(extra, rotations[:, self.joint_ids])
        return rotations, self.clip.root_translation + d[:, :3]

    def initial_guess(self):
        """Zero displacement; each footprint where the naive motion puts the foot on average."""
        from animlib.skeleton import forward_kinematics

        x0 = np.zeros(self.n_vars)
        if self.n_plants:
            rotations, translation = self.pose(np.zeros((self.clip.n_frames, self.n_dofs)))
            _, positions = forward_kinematics(self.skeleton.parents, self.skeleton.offsets, rotations, translation)
            targets = self.targets[self.eq_target]
            xy = positions[self.eq_frame, targets, :2][self.eq_comp == 0]    # one row per planted frame
            plant = self.eq_plant[self.eq_comp == 0]
            counts = np.bincount(plant, minlength=self.n_plants)[:, None]
            sums = np.stack([np.bincount(plant, xy[:, c], minlength=self.n_plants) for c in range(2)], axis=1)
            x0[self.n_spline:] = (sums / counts).ravel()
        return x0

    def evaluate(self, x, jacobians=True):
        """Plant residuals c (m), their Jacobian, floor heights g (m), theirs (None without ``jacobians``).

        The last result is kept: the solver asks for the same point again (the accepted
        trial of a line search is the next iterate), with or without Jacobians.
        """
        key = x.tobytes()
        cached = getattr(self, "_cached", None)
        if cached is not None and cached[0] == key and (cached[1][1] is not None or not jacobians):
            return cached[1]
        result = self._evaluate(x, jacobians)
        self._cached = (key, result)
        return result

    def _evaluate(self, x, jacobians):
        from animlib.skeleton import forward_kinematics

        parents = self.skeleton.parents
        key = x.tobytes()
        kinematics = getattr(self, "_kinematics", None)
        if kinematics is None or kinematics[0] != key:
            d, plant_xy = self.unpack(x)
            rotations, translation = self.pose(d)
            world_rot, world_pos = forward_kinematics(parents, self.skeleton.offsets, rotations, translation)
            self._kinematics = kinematics = (key, d, plant_xy, world_rot, world_pos)
        _, d, plant_xy, world_rot, world_pos = kinematics
        eq_targets = self.targets[self.eq_target]
        footprint = np.zeros((len(self.eq_frame), 3))
        if self.n_plants:
            footprint[:, :2] = plant_xy[self.eq_plant]
        c = world_pos[self.eq_frame, eq_targets, self.eq_comp] - footprint[np.arange(len(footprint)), self.eq_comp] \
            - self.eq_height
        g = world_pos[self.in_frame, self.targets[self.in_target], 2]
        if not jacobians:
            return c, None, g, None
        n_frames = len(d)
        # d target position / d DOF, per frame: (F, T, 3, D)
        jac = np.zeros((n_frames, len(self.targets), 3, self.n_dofs))
        jac[:, :, :, :3] = np.eye(3)
        qx, qxy, _ = self._extra(d)
        identity = np.array([1.0, 0.0, 0.0, 0.0])
        parent_ids = parents[self.joint_ids]
        parent_rot = np.where((parent_ids >= 0)[None, :, None], world_rot[:, np.maximum(parent_ids, 0)], identity)
        frames_axes = np.stack([quat_rotate(parent_rot, np.array([1.0, 0.0, 0.0])),
                                quat_rotate(quat_multiply(parent_rot, qx), np.array([0.0, 1.0, 0.0])),
                                quat_rotate(quat_multiply(parent_rot, qxy), np.array([0.0, 0.0, 1.0]))],
                               axis=2)                                       # (F, K, 3 axes, 3)
        lever = world_pos[:, None, self.targets] - world_pos[:, self.joint_ids, None]   # (F, K, T, 3)
        columns = np.cross(frames_axes[:, :, None], lever[:, :, :, None])    # (F, K, T, 3 axes, 3)
        columns = columns * self.moves[None, :, :, None, None]
        # (F, K, T, axis, comp) -> (F, T, comp, K * 3 + axis)
        jac[..., 3:] = columns.transpose(0, 2, 4, 1, 3).reshape(n_frames, len(self.targets), 3, -1)

        def chain(rows_f, rows_t, rows_c):
            per_dof = jac[rows_f, rows_t, rows_c]                             # (m, D)
            full = np.zeros((len(rows_f), self.n_vars))
            full[:, :self.n_spline] = (per_dof[:, :, None] * self.basis[rows_f][:, None, :]).reshape(
                len(rows_f), self.n_spline)
            return full

        self._second = (x.tobytes(), frames_axes, columns)
        a_eq = chain(self.eq_frame, self.eq_target, self.eq_comp)
        planar = self.eq_comp < 2
        a_eq[np.flatnonzero(planar), self.n_spline + 2 * self.eq_plant[planar] + self.eq_comp[planar]] = -1.0
        g_jac = chain(self.in_frame, self.in_target, np.full(len(self.in_frame), 2))
        return c, a_eq, g, g_jac


    def lagrangian_hessian(self, x, nu_eq, nu_in):
        r"""Hessian of :math:`\nu_{eq}^T c(x) + \nu_{in}^T g(x)` over x (the constraints' curvature).

        For rotation DOFs :math:`r \preceq s` (joint of r an ancestor of the joint of s,
        or the same joint and an earlier axis) a target p moved by s has
        :math:`\partial^2 p / \partial\theta_r \partial\theta_s = a_r \times (a_s \times (p - x_s))`;
        translations enter linearly. Summed over the constraint rows with their weights
        per frame, then chained through the B-spline basis. Uses the kinematics of the
        last :meth:`evaluate` at ``x``.
        """
        if getattr(self, "_second", (None,))[0] != x.tobytes():
            self._evaluate(x, True)
        _, frames_axes, columns = self._second
        n_frames, n_rot = len(self.basis), 3 * len(self.joint_ids)
        weights = np.zeros((n_frames, len(self.targets), 3))
        np.add.at(weights, (self.eq_frame, self.eq_target, self.eq_comp), nu_eq)
        np.add.at(weights, (self.in_frame, self.in_target, 2), nu_in)
        axes = frames_axes.reshape(n_frames, n_rot, 3)                       # a_r, world
        lever_cols = columns.transpose(0, 1, 3, 2, 4).reshape(n_frames, n_rot, len(self.targets), 3)
        # w[f, s] = sum_t (a_s x (p_t - x_s)) x weight_t  (columns are already masked by `moves`)
        w = np.cross(lever_cols, weights[:, None]).sum(axis=2)               # (F, R, 3)
        ordered = np.einsum("fri,fsi->frs", axes, w) * self._before[None]    # r before s
        per_frame = np.zeros((n_frames, self.n_dofs, self.n_dofs))
        per_frame[:, 3:, 3:] = ordered + ordered.transpose(0, 2, 1) - ordered * np.eye(n_rot)
        hessian = np.zeros((self.n_vars, self.n_vars))
        pairs = self.basis[:, :, None] * self.basis[:, None, :]              # (F, C, C)
        hessian[:self.n_spline, :self.n_spline] = np.tensordot(per_frame, pairs, axes=(0, 0)).transpose(
            0, 2, 1, 3).reshape(self.n_spline, self.n_spline)
        return hessian


def _convexified(curvature, hessian, a_eq, margin=0.3):
    r"""``s * curvature`` with the largest s <= 1 that keeps H + s C positive definite on null(A).

    With Z a basis of the null space of the active constraints' Jacobian ``a_eq``, the smallest generalised
    eigenvalue :math:`\lambda` of :math:`(Z^T C Z, Z^T H Z)` gives
    :math:`s = \min(1, (1 - \text{margin}) / (-\lambda))` where :math:`\lambda < 0`
    (s = 1: Newton's model, s = 0: Gauss-Newton).
    """
    if len(a_eq):
        q, r, _ = scipy.linalg.qr(a_eq.T, pivoting=True, check_finite=False)   # rank-revealing QR of A^T
        diagonal = np.abs(np.diag(r))
        rank = int(np.sum(diagonal > 1e-10 * diagonal[0]))
        null = q[:, rank:]
    else:
        null = np.eye(len(hessian))
    reduced_h = null.T @ hessian @ null
    reduced_h += 1e-12 * max(float(np.trace(reduced_h)), 1e-300) * np.eye(len(reduced_h))
    lowest = float(scipy.linalg.eigh(null.T @ curvature @ null, reduced_h, eigvals_only=True,
                                     subset_by_index=[0, 0])[0])
    return curvature if lowest >= -(1.0 - margin) else curvature * ((1.0 - margin) / -lowest)


class _QP:
    r"""The SQP subproblem at one iterate: min gradᵀp + ½pᵀHp, c + A p = 0, g + G p >= 0.

    The equality-constrained KKT matrix :math:`[[H, A^T], [A, -\delta I]]` is LU-factorised
    once (``δ = 1e-10`` keeps dependent plant rows solvable in the least-squares sense)
    and reused by every :meth:`solve`. The floor rows enter through their multipliers
    :math:`\mu \ge 0`: with :math:`p(\mu) = p_0 + Y\mu` (``Y`` the response of the step to
    a unit push of each floor row) the slacks are :math:`s = b + Q\mu`, :math:`Q = G Y`
    (symmetric positive semi-definite where H is convex on the constraints' tangent
    space), and :math:`\mu` solves the dual :math:`\min_{\mu \ge 0} \tfrac12 \mu^T Q \mu +
    b^T \mu` -- a non-negative least-squares problem after a Cholesky factorisation of
    ``Q`` (``scipy.optimize.nnls``, Lawson-Hanson: an exact, finite active set). Only
    the rows the step would break, and those they bring in, are formed.
    """

    def __init__(self, hessian, a_eq, g_jac, regular=1e-10):
        n, k = hessian.shape[0], a_eq.shape[0]
        kkt = np.zeros((n + k, n + k))
        kkt[:n, :n] = hessian
        kkt[:n, n:] = a_eq.T
        kkt[n:, :n] = a_eq
        kkt[n:, n:] = -regular * np.eye(k)
        self.n, self.k, self.g_jac = n, k, g_jac
        self.factors = scipy.linalg.lu_factor(kkt, check_finite=False)

    def _kkt_solve(self, rhs):
        return scipy.linalg.lu_solve(self.factors, rhs, check_finite=False)

    def solve(self, gradient, c, g, max_rounds=20):
        """Step, equality multipliers ν (KKT sign) and floor multipliers μ >= 0; None if not convex."""
        n, k = self.n, self.k
        base = self._kkt_solve(np.concatenate([-gradient, -c]))
        mu = np.zeros(len(g))
        linear = g + self.g_jac @ base[:n]
        rows = linear < 0.0
        step = base
        for _ in range(max_rounds):  # the working set only grows; sequential by nature
            if not rows.any():
                break
            index = np.flatnonzero(rows)
            push = np.zeros((n + k, len(index)))
            push[:n] = self.g_jac[index].T
            response = self._kkt_solve(push)
            quadratic = self.g_jac[index] @ response[:n]
            quadratic = 0.5 * (quadratic + quadratic.T)
            scale = max(float(np.max(np.diag(quadratic), initial=0.0)), 1e-300)
            try:
                chol = np.linalg.cholesky(quadratic + 1e-11 * scale * np.eye(len(index)))
            except np.linalg.LinAlgError:
                return None
            rhs = -scipy.linalg.solve_triangular(chol, linear[index], lower=True)
            mu_rows, _ = scipy.optimize.nnls(chol.T, rhs, maxiter=50 * len(index))
            step = base + response @ mu_rows
            slack = g + self.g_jac @ step[:n]
            broken = (~rows) & (slack < -1e-12)
            mu = np.zeros(len(g))
            mu[index] = mu_rows
            if not broken.any():
                break
            rows |= broken
        return step[:n], step[n:], mu


class _MetricQP(_QP):
    r""":class:`_QP` for the objective's own Hessian, solved through its Schur complement.

    The spline block of the metric is :math:`I_D \otimes K` (``K = 2 G + \epsilon I``, G the
    B-spline Gram matrix) and the footprints have ``footprint_weight``; eliminating
    the spline block leaves the system
    :math:`[[\epsilon_u I, A_u^T], [A_u, -(A_s M_s^{-1} A_s^T + \delta I)]]` of the
    footprints and the plant multipliers, a few hundred rows instead of the full KKT
    matrix (the projections of the feasibility restoration use it).
    """

    def __init__(self, spline_block, n_dofs, footprint_weight, a_eq, g_jac, regular=1e-10):
        self.block_inverse = np.linalg.inv(spline_block)                    # (C, C)
        self.n_dofs, self.n_controls = n_dofs, len(spline_block)
        n_spline = n_dofs * self.n_controls
        self.n, self.k, self.g_jac = a_eq.shape[1], a_eq.shape[0], g_jac
        self.n_spline = n_spline
        self.a_s, self.a_u = a_eq[:, :n_spline], a_eq[:, n_spline:]
        self.m_inv_at = self._m_inv(self.a_s.T)                             # (n_spline, k)
        n_u = self.n - n_spline
        reduced = np.zeros((n_u + self.k, n_u + self.k))
        reduced[:n_u, :n_u] = footprint_weight * np.eye(n_u)
        reduced[:n_u, n_u:] = self.a_u.T
        reduced[n_u:, :n_u] = self.a_u
        reduced[n_u:, n_u:] = -(self.a_s @ self.m_inv_at) - regular * np.eye(self.k)
        self.factors = scipy.linalg.lu_factor(reduced, check_finite=False)

    def _m_inv(self, v):
        """M_s^{-1} v for v of shape (n_spline, ...)."""
        shaped = v.reshape(self.n_dofs, self.n_controls, -1)
        return np.einsum("ce,dex->dcx", self.block_inverse, shaped).reshape(v.shape)

    def _kkt_solve(self, rhs):
        top_s, top_u, bottom = rhs[:self.n_spline], rhs[self.n_spline:self.n], rhs[self.n:]
        m_inv_top = self._m_inv(top_s)
        reduced = scipy.linalg.lu_solve(self.factors, np.concatenate([top_u, bottom - self.a_s @ m_inv_top]),
                                        check_finite=False)
        n_u = self.n - self.n_spline
        p_u, nu = reduced[:n_u], reduced[n_u:]
        p_s = m_inv_top - self.m_inv_at @ nu
        return np.concatenate([p_s, p_u, nu])


def _sqp(x, hessian, evaluate, curvature, tol, max_iterations, radius=0.3, curved=True, metric_qp=None):
    r"""Minimise xᵀHx/2 subject to c(x) = 0, g(x) >= 0 (see :func:`retarget`).

    Sequential quadratic programming that keeps its iterates feasible. Each iteration
    linearises the constraints (``evaluate`` gives values and Jacobians) and solves
    the QP of :class:`_QP` (the floor rows by their non-negative least-squares dual,
    so the active set is exact). The QP's Hessian is the Hessian of the Lagrangian,
    :math:`H + s \sum_i \nu_i \nabla^2 c_i` (``curvature``: the constraints' exact
    second derivatives through forward kinematics; ``s <= 1`` keeps it positive
    definite on the constraints' tangent space, :func:`_convexified`), so the end of
    the convergence is fast rather than the linear one of Gauss-Newton (``s = 0``).
    The trial point is then projected back onto the constraints by Newton's method
    in the metric M of the objective (the feasibility restoration
    :math:`x \leftarrow x - M^{-1} J^T (J M^{-1} J^T)^{-1} r`, active floor rows as
    equalities, fresh Jacobians at every step: quadratic near a feasible point;
    ``metric_qp`` solves it, :class:`_MetricQP` through the Schur complement of the
    B-spline block), and accepted if it lowers the objective (the step is halved
    otherwise; before the first feasible point, if it lowers the violation). The
    step is capped at ``radius`` per variable. The loop stops when the step vanishes
    or the objective has settled (a relative decrease below 1e-5 over five
    iterations) with the constraints met; a last projection polishes the residual
    to about 1e-12.
    """
    n = x.size
    shift = 1e-9 * max(float(np.max(np.diag(hessian))), 1.0)
    metric = hessian + shift * np.eye(n)
    if metric_qp is None:
        metric_qp = (lambda a_eq, g_jac, shift: _QP(hessian + shift * np.eye(n), a_eq, g_jac))
    nu = mu = None
    message = f"iteration cap ({max_iterations}) reached"

    def objective(z):
        return 0.5 * z @ hessian @ z

    def project(z, max_steps=6, target=1e-12):
        """Newton projection onto the constraints (fresh Jacobians); the point and its violation."""
        best, best_violation = z, np.inf
        for _ in range(max_steps):  # sequential by nature
            c, _, g, _ = evaluate(z, jacobians=False)
            violation = _violation(c, g)
            if violation < best_violation:
                best, best_violation = z, violation
            if violation <= target or violation > best_violation:
                break
            _, a_eq, _, g_jac = evaluate(z)
            out = metric_qp(a_eq, g_jac, shift).solve(np.zeros(n), c, g)
            if out is None:
                break
            z = z + out[0]
        return best, best_violation

    x, violation = project(x)
    history = []
    for iteration in range(1, max_iterations + 1):  # sequential by nature
        c, a_eq, g, g_jac = evaluate(x)
        gradient = hessian @ x
        out = None
        if curved and nu is not None:
            active = np.concatenate([a_eq, g_jac[mu > 0.0]])    # the floor rows that pushed last time
            out = _QP(metric + _convexified(curvature(x, nu, -mu), hessian, active), a_eq, g_jac).solve(
                gradient, c, g)
        if out is None:
            out = metric_qp(a_eq, g_jac, shift).solve(gradient, c, g)
        if out is None:
            message = f"stopped after {iteration} iterations: the subproblem is not convex"
            break
        step, nu, mu = out
        longest = float(np.max(np.abs(step), initial=0.0))
        if longest > radius:
            step, longest = step * (radius / longest), radius
        base, alpha, accepted = objective(x), 1.0, None
        while alpha > 1e-6:
            trial, trial_violation = project(x + alpha * step, target=1e-4 * tol)
            if (trial_violation <= max(1e-2 * tol, violation) and objective(trial) <= base) or \
                    (violation > 1e-2 * tol and trial_violation < violation):
                accepted = trial
                break
            alpha *= 0.5
        if accepted is None:
            message = (f"converged in {iteration} iterations (no step lowers the objective)" if violation <= tol
                       else f"stopped after {iteration} iterations: no step lowers the violation")
            break
        x, violation = accepted, trial_violation
        history.append(objective(x))
        settled = len(history) > 5 and history[-6] - history[-1] <= 1e-5 * history[-1]
        if violation <= tol and (alpha * longest <= 1e-7 or settled):
            message = f"converged in {iteration} iterations"
            break
    return project(x)[0], message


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
