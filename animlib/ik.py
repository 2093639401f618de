r"""Inverse kinematics (逆向运动学) of serial chains of revolute joints.

A chain (:func:`serial_chain`) is ``n`` revolute joints with unit axes given
in each joint's parent frame, ``n + 1`` offsets (base to joint 0, joint
``i - 1`` to joint ``i``, last joint to the end effector) and optional joint
limits in radians. A ball joint is three joints with zero offsets between
them. Forward kinematics (正向运动学) maps joint space to Cartesian space,
:math:`X = f(\theta)`; its derivative is the Jacobian (雅克比矩阵)

.. math::

    \dot X = V = J(\theta)\, \dot\theta, \qquad
    J_{:, j} = \begin{pmatrix} z_j \times (p_e - p_j) \\ z_j \end{pmatrix},

with :math:`z_j` the world axis and :math:`p_j` the world position of joint
``j`` and :math:`p_e` the end effector (rows: position, then orientation).
Inverse kinematics inverts :math:`f` numerically by the incremental scheme
:math:`\theta_{k+1} = \theta_k + \Delta\theta_k`, with the step given by one
of the methods of :func:`solve`:

==================== =====================================================
``jacobian_inverse`` :math:`\Delta\theta = J^{-1} e` (square ``J`` only)
``pseudo_inverse``   :math:`\Delta\theta = J^{+} e`, SVD with a singular-value cut-off
``transpose``        :math:`\Delta\theta = \alpha J^T e` (Buss's optimal :math:`\alpha`)
``dls``              :math:`\Delta\theta = J^T (J J^T + \lambda^2 I)^{-1} e`, damped least squares
``sdls``             selectively damped least squares (Buss & Kim 2005)
``ccd``              cyclic coordinate descent (循环坐标下降法), distal to proximal
``fabrik``           FABRIK (Aristidou & Lasenby 2011) with the hinges fitted after each pass
``optimisation``     minimise the sheet's :math:`G(\theta)` with SciPy (analytic gradient)
==================== =====================================================

where :math:`e` stacks the position error :math:`p_g - p_e` and, with a
target orientation, :math:`L\,\omega_{err}` (the rotation vector of
:math:`R_g R_e^T`, scaled by the chain length ``L`` so that both parts are in
metres). Unreachable targets are solved best effort: no exception, no NaN;
:class:`animlib.errors.UnreachableWarning` is emitted when the target lies
provably outside the chain's reach sphere.

The chapter notebook is ``course/11_ik.ipynb``.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import scipy.optimize
from scipy.spatial import cKDTree

from animlib._validation import check_array, check_rng, check_scalar
from animlib.errors import UnreachableWarning
from animlib.rotations import (
    check_quat,
    matrix_from_quat,
    rotation_vector_from_matrix,
)

__all__ = [
    "METHODS",
    "Chain",
    "IKResult",
    "BatchResult",
    "ExampleMap",
    "serial_chain",
    "random_chain",
    "chain_forward_kinematics",
    "jacobian",
    "jacobian_inverse_step",
    "pseudo_inverse_step",
    "transpose_step",
    "dls_step",
    "sdls_step",
    "ccd_sweep",
    "fabrik_points",
    "objective",
    "solve",
    "solve_batch",
    "follow_path",
    "build_example_map",
    "example_warm_start",
    "random_targets",
    "compare_methods",
    "chain_positions",
    "chain_jacobian",
    "chain_ccd_sweep",
]

METHODS = ("jacobian_inverse", "pseudo_inverse", "transpose", "dls", "sdls", "ccd", "fabrik",
           "optimisation")
_DEFAULT_ITERATIONS = {"jacobian_inverse": 200, "pseudo_inverse": 200, "transpose": 20000,
                       "dls": 200, "sdls": 2000, "ccd": 5000, "fabrik": 2000,
                       "optimisation": 2000}


# ---------------------------------------------------------------------- the chain
@dataclasses.dataclass(frozen=True, eq=False)
class Chain:
    """A serial chain of revolute joints (build it with :func:`serial_chain`).

    The fields are validated (and copied, axes normalised) when the chain is
    built, also by ``dataclasses.replace``.

    Attributes
    ----------
    axes : numpy.ndarray, shape (n, 3)
        Unit rotation axis of each joint in its parent's frame.
    offsets : numpy.ndarray, shape (n + 1, 3)
        Base to joint 0, joint ``i - 1`` to joint ``i``, last joint to the
        end effector, metres, in the parent's frame.
    limits : numpy.ndarray, shape (n, 2)
        ``(low, high)`` per joint, radians (``-inf, inf`` when free).

    See Also
    --------
    serial_chain : build and validate a chain.
    random_chain : a seeded random chain.
    chain_forward_kinematics : joint positions of a chain.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).
    """

    axes: np.ndarray
    offsets: np.ndarray
    limits: np.ndarray

    def __post_init__(self):
        axes = check_array(self.axes, "axes", shape=(None, 3), copy=True)
        n = axes.shape[0]
        if n == 0:
            raise ValueError("Expected `axes` to have at least one joint, got shape (0, 3)")
        norms = np.linalg.norm(axes, axis=1)
        if not np.all(norms > 1e-12):
            raise ValueError(f"Expected `axes` to be non-zero, got a zero axis at joint "
                             f"{int(np.argmin(norms))}")
        axes /= norms[:, None]
        offsets = check_array(self.offsets, "offsets", shape=(n + 1, 3), copy=True)
        lengths = np.linalg.norm(offsets[1:], axis=1)
        if not np.any(lengths > 0):
            raise ValueError("Expected `offsets[1:]` to hold at least one bone of non-zero "
                             "length, got only zero-length bones")
        limits = check_array(self.limits, "limits", shape=(n, 2), finite=False, copy=True)
        if np.any(np.isnan(limits)):
            raise ValueError("Expected `limits` without NaN, got NaN")
        if np.any(limits[:, 0] == np.inf) or np.any(limits[:, 1] == -np.inf):
            raise ValueError("Expected `limits` with low < inf and high > -inf (inf means no "
                             "limit on that side), got an empty range")
        if np.any(limits[:, 0] > limits[:, 1]):
            j = int(np.flatnonzero(limits[:, 0] > limits[:, 1])[0])
            raise ValueError(f"Expected `limits` with low <= high, got {limits[j].tolist()} at "
                             f"joint {j}")
        skew = _skew(axes)
        skew2 = skew @ skew
        for array in (axes, offsets, limits, skew, skew2):
            array.flags.writeable = False
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "offsets", offsets)
        object.__setattr__(self, "limits", limits)
        # Precomputed for the solvers (not fields: derived from `axes`).
        object.__setattr__(self, "_skew", skew)
        object.__setattr__(self, "_skew2", skew2)
        object.__setattr__(self, "_length", float(lengths.sum()))

    @property
    def n_joints(self):
        """Number of joints n."""
        return self.axes.shape[0]

    @property
    def length(self):
        """Sum of the bone lengths ``|offsets[1:]|`` (the reach from joint 0), metres."""
        return self._length

    @property
    def limited(self):
        """True if any joint has a finite limit."""
        return bool(np.any(np.isfinite(self.limits)))


def serial_chain(axes, offsets, limits=None):
    r"""A chain of revolute joints (1-DOF axes; a ball joint is 3 axes with zero offsets).

    .. math::

        p_0 = o_0,\quad p_i = p_{i-1} + R_{i-1} o_i,\quad
        R_i = R_{i-1} \operatorname{Rot}(a_i, \theta_i),\quad
        p_e = p_{n-1} + R_{n-1} o_n

    Parameters
    ----------
    axes : array_like, shape (n, 3)
        Rotation axis of each joint in its parent's frame (normalised here).
    offsets : array_like, shape (n + 1, 3)
        ``offsets[0]`` from the base to joint 0, ``offsets[i]`` from joint
        ``i - 1`` to joint ``i``, ``offsets[n]`` from the last joint to the
        end effector; metres. Zero offsets are allowed (coincident joints)
        but not all of ``offsets[1:]``.
    limits : array_like, shape (n, 2), optional
        ``(low, high)`` joint limits in radians; ``inf`` for no limit.

    Returns
    -------
    Chain
        The validated chain (axes normalised, arrays copied).

    Raises
    ------
    ValueError
        If a shape does not match, a value is NaN, an axis is zero, a limit
        has ``low > high``, or every bone has zero length.

    See Also
    --------
    chain_forward_kinematics, jacobian, solve
    course/11_ik.ipynb : the IK chapter.

    Examples
    --------
    >>> chain = serial_chain(np.tile([0, 0, 1.0], (3, 1)), [[0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0]])
    >>> chain.n_joints, chain.length
    (3, 3.0)
    """
    if limits is None:
        limits = np.tile([-np.inf, np.inf], (np.shape(axes)[0] if np.ndim(axes) == 2 else 0, 1))
    return Chain(axes, offsets, limits)


def _check_rng(rng):
    """``rng=None`` (fresh entropy), a non-negative int seed or a Generator, as a Generator."""
    return check_rng(rng)


def random_chain(n, rng=None, *, length=1.0, planar=False, limits=None):
    """A random chain of ``n`` joints and total length ``length`` (for tests and tables).

    Axes are random unit vectors (all along z with ``planar=True``); bone
    lengths are random positive numbers scaled to sum to ``length``, the
    bones along random directions (along x when planar).

    Parameters
    ----------
    n : int
        Number of revolute joints, ``n >= 1``.
    rng : None, int or numpy.random.Generator, optional
        Seed or generator for the axes and bone lengths.
    length : float, optional (keyword only)
        Total bone length in metres, ``> 0`` (default 1 m).
    planar : bool, optional (keyword only)
        All axes along z and all bones along x (a planar arm).
    limits : array_like, shape (n, 2), optional (keyword only)
        Joint limits ``(low, high)`` in radians, passed to `serial_chain`.

    Returns
    -------
    Chain
        A chain of ``n`` joints with ``chain.length == length``.

    Raises
    ------
    ValueError
        If ``n < 1``, ``length <= 0``, ``limits`` has the wrong shape or ``rng``
        is a negative seed.
    TypeError
        If ``n`` is not an integer or ``rng`` is not a seed or a Generator.

    See Also
    --------
    serial_chain : a chain from given axes and offsets.
    random_targets : seeded targets for a chain.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> round(random_chain(7, rng=0).length, 12)
    1.0
    """
    n = check_scalar(n, "n", low=1, integer=True)
    length = check_scalar(length, "length", low=0.0, low_inclusive=False)
    rng = _check_rng(rng)
    bones = rng.uniform(0.5, 1.5, n)
    bones *= length / bones.sum()
    if planar:
        axes = np.tile([0.0, 0.0, 1.0], (n, 1))
        directions = np.tile([1.0, 0.0, 0.0], (n, 1))
    else:
        axes = rng.normal(size=(n, 3))
        directions = rng.normal(size=(n, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    offsets = np.vstack([np.zeros(3), directions * bones[:, None]])
    return serial_chain(axes, offsets, limits)


def _check_chain(chain):
    if not isinstance(chain, Chain):
        raise TypeError(f"Expected `chain` to be a Chain (see serial_chain), got "
                        f"{type(chain).__name__}")
    return chain


def _check_angles(chain, angles, name="angles", batch=True):
    shape = (..., chain.n_joints) if batch else (chain.n_joints,)
    return check_array(angles, name, shape=shape)


# ------------------------------------------------------------------- kinematics
def _skew(v):
    s = np.zeros(v.shape[:-1] + (3, 3))
    s[..., 0, 1], s[..., 0, 2] = -v[..., 2], v[..., 1]
    s[..., 1, 0], s[..., 1, 2] = v[..., 2], -v[..., 0]
    s[..., 2, 0], s[..., 2, 1] = -v[..., 1], v[..., 0]
    return s


_EYE3 = np.eye(3)


def _rodrigues(chain, angles):
    """Rot(axes[i], angles[..., i]) as (..., n, 3, 3): I + sin K + (1 - cos) K^2."""
    s = np.sin(angles)[..., None, None]
    c = np.cos(angles)[..., None, None]
    return _EYE3 + s * chain._skew + (1.0 - c) * chain._skew2


def _fk1(chain, angles):
    """`_fk` for one pose (angles (n,)): the single-target solvers' fast path."""
    n = chain.n_joints
    local = _rodrigues(chain, angles)
    offsets, axes = chain.offsets, chain.axes
    positions = np.empty((n + 1, 3))
    world_axes = np.empty((n, 3))
    rotation = _EYE3
    point = offsets[0]
    for i in range(n):  # sequential along the chain
        if i:
            point = point + rotation.dot(offsets[i])
        positions[i] = point
        world_axes[i] = rotation.dot(axes[i])
        rotation = rotation.dot(local[i])
    positions[n] = point + rotation.dot(offsets[n])
    return positions, world_axes, rotation


def _fk(chain, angles):
    """Positions (..., n+1, 3) (joints, then end), world axes (..., n, 3), end rotation."""
    if angles.ndim == 1:
        return _fk1(chain, angles)
    n = chain.n_joints
    local = _rodrigues(chain, angles)
    batch = angles.shape[:-1]
    positions = np.empty(batch + (n + 1, 3))
    world_axes = np.empty(batch + (n, 3))
    rotation = np.broadcast_to(np.eye(3), batch + (3, 3))
    point = np.broadcast_to(chain.offsets[0], batch + (3,))
    for i in range(n):  # sequential along the chain, vectorised over the batch
        if i:
            point = point + rotation @ chain.offsets[i]
        positions[..., i, :] = point
        world_axes[..., i, :] = rotation @ chain.axes[i]
        rotation = rotation @ local[..., i, :, :]
    positions[..., n, :] = point + rotation @ chain.offsets[n]
    return positions, world_axes, rotation


def chain_forward_kinematics(chain, angles):
    r"""Joint and end-effector positions, world joint axes and end rotation of a chain.

    .. math::

        p_i = p_{i-1} + R_{i-1} o_i,\quad z_i = R_{i-1} a_i,\quad
        R_i = R_{i-1}\operatorname{Rot}(a_i, \theta_i)

    Parameters
    ----------
    chain : Chain
        A serial chain of ``n`` revolute joints (from `serial_chain`).
    angles : array_like, shape (..., n)
        Joint angles in radians.

    Returns
    -------
    positions : numpy.ndarray, shape (..., n + 1, 3)
        Joints 0..n-1, then the end effector (metres).
    axes : numpy.ndarray, shape (..., n, 3)
        World axis of each joint.
    end_rotation : numpy.ndarray, shape (..., 3, 3)
        Orientation of the end effector (the last joint's frame).

    Raises
    ------
    ValueError
        If ``angles`` does not end in ``n`` or is not finite.

    See Also
    --------
    jacobian : its derivative.
    chain_positions : the plain-array form.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain = serial_chain([[0, 0, 1.0]], [[0, 0, 0], [1, 0, 0]])
    >>> positions, axes, R = chain_forward_kinematics(chain, [np.pi / 2])
    >>> np.round(positions[-1], 12) + 0.0
    array([0., 1., 0.])
    """
    chain = _check_chain(chain)
    angles = _check_angles(chain, angles)
    return _fk(chain, angles)


def _cross(a, b):
    """Cross product along the last axis (faster than np.cross for small arrays)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _jacobian(positions, world_axes):
    lever = positions[..., -1:, :] - positions[..., :-1, :]
    linear = _cross(world_axes, lever)
    return np.concatenate([np.swapaxes(linear, -1, -2), np.swapaxes(world_axes, -1, -2)], axis=-2)


def jacobian(chain, angles):
    r"""Analytic Jacobian (雅克比矩阵) of a chain's end effector.

    .. math::

        J_{:, j} = \begin{pmatrix} z_j \times (p_e - p_j) \\ z_j \end{pmatrix}

    so that :math:`V = J(\theta)\dot\theta` (linear velocity of the end
    effector, then its angular velocity).

    Parameters
    ----------
    chain : Chain
        A serial chain of ``n`` revolute joints (from `serial_chain`).
    angles : array_like, shape (..., n)
        Joint angles, radians.

    Returns
    -------
    numpy.ndarray, shape (..., 6, n)
        Rows 0-2: metres per radian; rows 3-5: dimensionless.

    Raises
    ------
    ValueError
        If ``angles`` does not end in ``n`` or is not finite.

    See Also
    --------
    chain_forward_kinematics : the map it differentiates.
    pseudo_inverse_step, dls_step, transpose_step : steps built on it.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain = serial_chain([[0, 0, 1.0]], [[0, 0, 0], [2, 0, 0]])
    >>> jacobian(chain, [0.0])[:, 0]
    array([0., 2., 0., 0., 0., 1.])
    """
    chain = _check_chain(chain)
    angles = _check_angles(chain, angles)
    positions, world_axes, _ = _fk(chain, angles)
    return _jacobian(positions, world_axes)


# ----------------------------------------------------------------------- steps
def _check_system(jacobian, error):
    jacobian = check_array(jacobian, "jacobian", shape=(None, None))
    error = check_array(error, "error", shape=(jacobian.shape[0],))
    return jacobian, error


def jacobian_inverse_step(jacobian, error):
    r"""Inverse-Jacobian step :math:`\Delta\theta = J^{-1} e` (the sheet's :math:`\dot\theta = J^{-1} V`).

    .. math::

        \Delta\theta = J^{-1} e

    Parameters
    ----------
    jacobian : array_like, shape (m, m)
        Square Jacobian.
    error : array_like, shape (m,)
        The task-space error ``e`` (metres; rotation parts scaled to metres).

    Returns
    -------
    numpy.ndarray, shape (m,)
        The step; huge near a singularity, non-finite entries never (a
        singular ``J`` raises).

    Raises
    ------
    ValueError
        If ``jacobian`` is not square or is singular.

    See Also
    --------
    pseudo_inverse_step : the non-square generalisation.
    dls_step : the damped step that stays bounded.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> jacobian_inverse_step([[2.0, 0.0], [0.0, 4.0]], [1.0, 1.0])
    array([0.5 , 0.25])
    """
    jacobian, error = _check_system(jacobian, error)
    if jacobian.shape[0] != jacobian.shape[1]:
        raise ValueError(f"Expected a square `jacobian` for the inverse-Jacobian method, got "
                         f"shape {jacobian.shape}; use pseudo_inverse or dls")
    try:
        step = np.linalg.solve(jacobian, error)
    except np.linalg.LinAlgError:
        raise ValueError("Expected a non-singular `jacobian`, got a singular one") from None
    if not np.all(np.isfinite(step)):
        raise ValueError("Expected a non-singular `jacobian`, got a numerically singular one")
    return step


def pseudo_inverse_step(jacobian, error, cutoff=1e-6):
    r"""Pseudo-inverse step :math:`\Delta\theta = J^{+} e = V \Sigma^{+} U^T e` by SVD.

    .. math::

        \Delta\theta = J^{+} e = \sum_{\sigma_i \ge c\,\sigma_{max}} \frac{u_i^T e}{\sigma_i}\, v_i

    Singular values below ``cutoff * sigma_max`` are treated as zero
    (their directions get no motion); just above it, :math:`1/\sigma` makes
    the step blow up near singularities.

    Parameters
    ----------
    jacobian : array_like, shape (m, n)
        The Jacobian: position rows in metres per radian, orientation rows dimensionless.
    error : array_like, shape (m,)
        The task-space error ``e`` (metres; rotation parts scaled to metres).
    cutoff : float, optional
        Relative singular-value cut-off, default 1e-6.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The joint step :math:`\Delta\theta`, radians. Directions below the cut-off get no motion.

    Raises
    ------
    ValueError
        If ``error`` does not have ``m`` entries, a value is not finite or
        ``cutoff < 0``.
    TypeError
        If an input is not numeric.

    See Also
    --------
    jacobian_inverse_step : the square case.
    dls_step : damped least squares.
    numpy.linalg.pinv : the same pseudo-inverse.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> pseudo_inverse_step([[1.0, 1.0]], [2.0])
    array([1., 1.])
    """
    jacobian, error = _check_system(jacobian, error)
    cutoff = check_scalar(cutoff, "cutoff", low=0.0)
    return _pinv_step(jacobian, error, cutoff)


def _pinv_step(jacobian, error, cutoff):
    u, s, vt = np.linalg.svd(jacobian, full_matrices=False)
    keep = s > cutoff * (s[0] if s.size else 0.0)
    inv = np.zeros_like(s)
    inv[keep] = 1.0 / s[keep]
    return vt.T @ (inv * (u.T @ error))


def transpose_step(jacobian, error):
    r"""Jacobian-transpose step :math:`\Delta\theta = \alpha J^T e`, :math:`\alpha = \frac{\langle e, J J^T e\rangle}{\langle J J^T e, J J^T e\rangle}`.

    .. math::

        \Delta\theta = \alpha J^T e, \qquad
        \alpha = \frac{\langle e, J J^T e\rangle}{\langle J J^T e, J J^T e\rangle}

    ``alpha`` is Buss's choice: the step along :math:`J^T e` whose linear
    prediction :math:`\alpha J J^T e` comes closest to ``e``.

    Parameters
    ----------
    jacobian : array_like, shape (m, n)
        The Jacobian (rows 0-2 in metres per radian).
    error : array_like, shape (m,)
        The task-space error ``e`` (metres).

    Returns
    -------
    numpy.ndarray, shape (n,)
        The joint step, radians (zero when :math:`J J^T e = 0`).

    Raises
    ------
    ValueError
        If ``error`` does not have ``m`` entries or a value is not finite.
    TypeError
        If an input is not numeric.

    See Also
    --------
    pseudo_inverse_step, dls_step : the other Jacobian steps.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> transpose_step([[2.0, 0.0], [0.0, 1.0]], [1.0, 0.0])
    array([0.5, 0. ])
    """
    jacobian, error = _check_system(jacobian, error)
    return _transpose_step(jacobian, error)


def _transpose_step(jacobian, error):
    g = jacobian.T @ error
    jjte = jacobian @ g
    denom = jjte @ jjte
    if denom <= 0.0:
        return np.zeros(jacobian.shape[1])
    return (error @ jjte / denom) * g


def dls_step(jacobian, error, damping):
    r"""Damped-least-squares step :math:`\Delta\theta = J^T (J J^T + \lambda^2 I)^{-1} e`.

    .. math::

        \Delta\theta = J^T (J J^T + \lambda^2 I)^{-1} e
        = \arg\min_{\Delta\theta} \lVert J\Delta\theta - e\rVert^2 + \lambda^2\lVert\Delta\theta\rVert^2

    It minimises :math:`\lVert J\Delta\theta - e\rVert^2 + \lambda^2\lVert\Delta\theta\rVert^2`;
    per singular value the gain is :math:`\sigma / (\sigma^2 + \lambda^2) \le 1 / (2\lambda)`,
    so the step stays bounded at singularities (unlike :math:`1/\sigma`).

    Parameters
    ----------
    jacobian : array_like, shape (m, n)
        The Jacobian: position rows in metres per radian, orientation rows dimensionless.
    error : array_like, shape (m,)
        The task-space error ``e`` (metres; rotation parts scaled to metres).
    damping : float
        :math:`\lambda >= 0`, in the units of ``error`` (metres).

    Returns
    -------
    numpy.ndarray, shape (n,)
        The joint step :math:`\Delta\theta`, radians. Bounded by :math:`\lVert e\rVert / (2\lambda)`.

    Raises
    ------
    ValueError
        If ``error`` does not have ``m`` entries, a value is not finite or
        ``damping < 0``.
    TypeError
        If an input is not numeric.

    See Also
    --------
    sdls_step : selectively damped least squares.
    pseudo_inverse_step : the undamped step (:math:`\lambda = 0`).
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> dls_step([[1.0, 0.0], [0.0, 0.0]], [1.0, 1.0], 1.0)
    array([0.5, 0. ])
    """
    jacobian, error = _check_system(jacobian, error)
    damping = check_scalar(damping, "damping", low=0.0)
    return _dls_step(jacobian, error, damping)


def _solve3(a, b):
    """Solve a 3x3 system by Cramer's rule in Python floats (None if singular)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a.tolist()
    b0, b1, b2 = b.tolist()
    c0 = a11 * a22 - a12 * a21
    c1 = a12 * a20 - a10 * a22
    c2 = a10 * a21 - a11 * a20
    det = a00 * c0 + a01 * c1 + a02 * c2
    if not det > 1e-300 * (abs(a00) + abs(a11) + abs(a22)) ** 3 or not math.isfinite(det):
        return None
    x0 = (b0 * c0 + a01 * (a12 * b2 - b1 * a22) + a02 * (b1 * a21 - a11 * b2)) / det
    x1 = (a00 * (b1 * a22 - a12 * b2) + b0 * c1 + a02 * (a10 * b2 - b1 * a20)) / det
    x2 = (a00 * (a11 * b2 - b1 * a21) + a01 * (b1 * a20 - a10 * b2) + b0 * c2) / det
    return np.array([x0, x1, x2])


def _dls_step(jacobian, error, damping):
    m = jacobian.shape[0]
    a = jacobian @ jacobian.T
    a[np.diag_indices(m)] += damping * damping
    if m == 3:
        x = _solve3(a, error)
        if x is not None:
            return jacobian.T @ x
    try:
        return jacobian.T @ np.linalg.solve(a, error)
    except np.linalg.LinAlgError:  # lambda = 0 at a singularity
        return _pinv_step(jacobian, error, 1e-12)


def _clamp_max_abs(v, bound):
    largest = np.max(np.abs(v)) if v.size else 0.0
    return v if largest <= bound else v * (bound / largest)


def sdls_step(jacobian, error, gamma_max=np.pi / 4, blocks=None):
    r"""Selectively damped least squares step (Buss & Kim 2005).

    For each singular triple :math:`(\sigma_i, u_i, v_i)` of ``J``:
    :math:`\alpha_i = u_i^T e`, :math:`N_i = \sum_k \lVert u_{i,k}\rVert`,
    :math:`M_i = \sigma_i^{-1}\sum_j |v_{ji}|\,\rho_j` with
    :math:`\rho_j = \sum_k \lVert J_{k,j}\rVert` (``k`` over the row blocks
    of the end effector), :math:`\gamma_i = \min(1, N_i / M_i)\,\gamma_{max}`,
    :math:`\varphi_i = \mathrm{ClampMaxAbs}(\sigma_i^{-1}\alpha_i v_i, \gamma_i)`
    and :math:`\Delta\theta = \mathrm{ClampMaxAbs}(\sum_i \varphi_i, \gamma_{max})`.
    Each direction is damped by how far its joint motion would move the end
    effector relative to the requested motion.

    Parameters
    ----------
    jacobian : array_like, shape (m, n)
        The Jacobian: position rows in metres per radian, orientation rows dimensionless.
    error : array_like, shape (m,)
        The task-space error ``e`` (metres; rotation parts scaled to metres).
    gamma_max : float, optional
        Largest joint change per step, radians (default pi/4, the paper's).
    blocks : sequence of slices, optional
        Row blocks of the end effectors (default: rows in blocks of 3).

    Returns
    -------
    numpy.ndarray, shape (n,)
        The joint step :math:`\Delta\theta`, radians. Each entry at most ``gamma_max`` in magnitude.

    Raises
    ------
    ValueError
        If ``error`` does not have ``m`` entries, a value is not finite or
        ``gamma_max <= 0``.
    TypeError
        If an input is not numeric.

    See Also
    --------
    dls_step : one damping for every direction.
    solve : ``method="sdls"`` iterates this step.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> np.round(sdls_step([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.1, 0.0, 0.0]), 12)
    array([0.1, 0. , 0. ])
    """
    jacobian, error = _check_system(jacobian, error)
    gamma_max = check_scalar(gamma_max, "gamma_max", low=0.0, low_inclusive=False)
    if blocks is None:
        blocks = [slice(i, i + 3) for i in range(0, jacobian.shape[0], 3)]
    return _sdls_step(jacobian, error, gamma_max, blocks)


def _sdls_step(jacobian, error, gamma_max, blocks):
    u, s, vt = np.linalg.svd(jacobian, full_matrices=False)
    rho = sum(np.linalg.norm(jacobian[b], axis=0) for b in blocks)  # (n,)
    total = np.zeros(jacobian.shape[1])
    tiny = 1e-12 * (s[0] if s.size else 0.0)
    for i in range(s.size):  # over singular values (at most 6)
        if s[i] <= tiny:
            continue
        alpha = u[:, i] @ error
        big_n = sum(np.linalg.norm(u[b, i]) for b in blocks)
        big_m = (np.abs(vt[i]) @ rho) / s[i]
        gamma = gamma_max * min(1.0, big_n / big_m) if big_m > 0 else gamma_max
        total += _clamp_max_abs((alpha / s[i]) * vt[i], gamma)
    return _clamp_max_abs(total, gamma_max)


def _axis_rotate(axis, angle, v):
    """Rodrigues: rotate v about the unit axis by angle (3-vectors)."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + _cross(axis, v) * s + axis * (axis @ v) * (1.0 - c)


def _ccd_sweep(chain, angles, goal, positions=None, world_axes=None):
    """One distal-to-proximal CCD sweep (sequential by nature); returns new angles."""
    if positions is None:
        positions, world_axes, _ = _fk(chain, angles)
    angles = angles.copy()
    end = positions[-1].copy()
    low, high = chain.limits[:, 0], chain.limits[:, 1]
    for i in range(chain.n_joints - 1, -1, -1):
        z = world_axes[i]
        a = end - positions[i]
        b = goal - positions[i]
        a_p = a - (a @ z) * z
        b_p = b - (b @ z) * z
        if a_p @ a_p < 1e-24 or b_p @ b_p < 1e-24:
            continue  # the end (or the goal) lies on this joint's axis
        turn = math.atan2(z @ _cross(a_p, b_p), a_p @ b_p)
        new = min(max(angles[i] + turn, low[i]), high[i])
        turn = new - angles[i]
        angles[i] = new
        end = positions[i] + _axis_rotate(z, turn, a)
    return angles


def ccd_sweep(chain, angles, target_position):
    r"""One sweep of cyclic coordinate descent (循环坐标下降法), exactly as the sheet says.

    From the most distal joint to the root, each joint turns about its axis
    so that the line from the joint to the end effector points at the target
    (in the plane normal to the axis):

    .. math::

        \Delta\theta_j = \operatorname{atan2}\big(z_j\cdot(a_\perp \times b_\perp),\;
        a_\perp\cdot b_\perp\big),\quad a = p_e - p_j,\ b = p_g - p_j,

    clamped to the joint's limits. Joints proximal to ``j`` do not move when
    ``j`` turns, so one forward kinematics per sweep suffices.

    Parameters
    ----------
    chain : Chain
        A serial chain of ``n`` revolute joints (from `serial_chain`).
    angles : array_like, shape (n,)
        Joint angles before the sweep, radians.
    target_position : array_like, shape (3,)
        Goal :math:`p_g` of the end effector, metres.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The angles after the sweep.

    Raises
    ------
    TypeError
        If ``chain`` is not a `Chain`.
    ValueError
        If ``angles`` does not have shape ``(n,)``, ``target_position`` not
        ``(3,)``, or a value is not finite.

    See Also
    --------
    chain_ccd_sweep : the plain-array form.
    solve : ``method="ccd"`` repeats sweeps.
    fabrik_points : the other heuristic solver.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain = serial_chain([[0, 0, 1.0]], [[0, 0, 0], [1, 0, 0]])
    >>> np.round(ccd_sweep(chain, [0.0], [0.0, 2.0, 0.0]), 12)
    array([1.57079633])
    """
    chain = _check_chain(chain)
    angles = _check_angles(chain, angles, batch=False)
    goal = check_array(target_position, "target_position", shape=(3,))
    return _ccd_sweep(chain, angles, goal)


def fabrik_points(points, target_position, iterations=1):
    r"""FABRIK on a chain of points with fixed segment lengths (ball joints, no limits).

    .. math::

        p_n \leftarrow p_g, \quad
        p_i \leftarrow p_{i+1} + d_i \frac{p_i - p_{i+1}}{\lVert p_i - p_{i+1}\rVert}
        \quad (i = n - 1, \dots, 0), \qquad d_i = \lVert p^{0}_{i+1} - p^{0}_i\rVert

    One iteration is the backward pass from the target to the base
    (:math:`p_n \leftarrow p_g`, :math:`p_i \leftarrow p_{i+1} + d_i\,\widehat{p_i - p_{i+1}}`)
    and the forward pass from the fixed base back out. A target farther than
    the chain's length gives the chain stretched towards it. Zero-length
    segments keep their two points together.

    Parameters
    ----------
    points : array_like, shape (k, 3)
        Joint positions from the base to the end effector.
    target_position : array_like, shape (3,)
        Goal of the last point, metres.
    iterations : int, optional
        Backward-forward passes, ``>= 0`` (default 1).

    Returns
    -------
    numpy.ndarray, shape (k, 3)
        The moved points; ``points[0]`` and every segment length are kept.

    Raises
    ------
    ValueError
        If ``points`` is not ``(k, 3)`` with ``k >= 2``, ``target_position`` not
        ``(3,)``, a value is not finite or ``iterations < 0``.
    TypeError
        If ``iterations`` is not an integer.

    See Also
    --------
    ccd_sweep : cyclic coordinate descent.
    solve : ``method="fabrik"`` for chains with hinges.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> p = fabrik_points([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [1.0, 1.0, 0.0], iterations=20)
    >>> bool(np.linalg.norm(p[-1] - [1, 1, 0]) < 1e-6)
    True
    """
    points = check_array(points, "points", shape=(None, 3), copy=True)
    if points.shape[0] < 2:
        raise ValueError(f"Expected `points` to have at least 2 points, got {points.shape[0]}")
    goal = check_array(target_position, "target_position", shape=(3,))
    iterations = check_scalar(iterations, "iterations", low=0, integer=True)
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    for _ in range(iterations):
        points = _fabrik_pass(points, lengths, goal)
    return points


def _direction(v, fallback):
    norm = math.sqrt(v @ v)
    return v / norm if norm > 1e-15 else fallback


def _fabrik_pass(points, lengths, goal):
    """One backward + forward FABRIK pass (sequential along the chain)."""
    base = points[0].copy()
    new = points.copy()
    new[-1] = goal
    fallback = np.array([1.0, 0.0, 0.0])
    for i in range(len(points) - 2, -1, -1):
        d = _direction(new[i] - new[i + 1], _direction(points[i] - points[i + 1], fallback))
        new[i] = new[i + 1] + lengths[i] * d
    new[0] = base
    for i in range(1, len(points)):
        d = _direction(new[i] - new[i - 1], _direction(points[i] - points[i - 1], fallback))
        new[i] = new[i - 1] + lengths[i - 1] * d
    return new


def _fabrik_iteration(chain, angles, goal, positions, world_axes):
    """A FABRIK pass on the joint points, then each hinge turned (proximal to distal)
    so that its next distinct point goes towards the FABRIK point."""
    n = chain.n_joints
    lengths = np.linalg.norm(chain.offsets[1:], axis=1)
    wanted = _fabrik_pass(positions, lengths, goal)
    positions = positions.copy()
    world_axes = world_axes.copy()
    angles = angles.copy()
    low, high = chain.limits[:, 0], chain.limits[:, 1]
    for i in range(n):  # proximal to distal: each hinge turns its sub-chain
        k = i + 1
        while k < n and lengths[k - 1] == 0:
            k += 1
        z = world_axes[i]
        # Align the next distinct point with its FABRIK position and the end
        # effector with the goal (the sum of both 1-D Procrustes terms).
        cross = dot = 0.0
        for a, b in ((positions[k] - positions[i], wanted[k] - positions[i]),
                     (positions[n] - positions[i], goal - positions[i])):
            a_p = a - (a @ z) * z
            b_p = b - (b @ z) * z
            cross += z @ _cross(a_p, b_p)
            dot += a_p @ b_p
        if cross * cross + dot * dot < 1e-30:
            continue
        turn = math.atan2(cross, dot)
        new = min(max(angles[i] + turn, low[i]), high[i])
        turn = new - angles[i]
        if turn == 0.0:
            continue
        angles[i] = new
        c, s = math.cos(turn), math.sin(turn)
        rel = positions[i + 1:] - positions[i]
        positions[i + 1:] = positions[i] + rel * c + _cross(z, rel) * s + \
            np.outer(rel @ z, z) * (1.0 - c)
        ax = world_axes[i + 1:]
        world_axes[i + 1:] = ax * c + _cross(z, ax) * s + np.outer(ax @ z, z) * (1.0 - c)
    return angles


# ------------------------------------------------------------------- objective
def objective(chain, angles, target_position, target_orientation=None, weight=None):
    r"""The sheet's objective :math:`G(\theta)` and its analytic gradient.

    .. math::

        G(\theta) = \omega\lVert p_g - p_e\rVert^2 + (1 - \omega)
        \left(\lVert r^g_x - r^e_x\rVert^2 + \lVert r^g_y - r^e_y\rVert^2\right),

    :math:`r_x, r_y` the first two columns of the orientation matrices (the
    pair of orthogonal vectors defining an orientation);
    :math:`\partial p_e/\partial\theta_j = z_j \times (p_e - p_j)`,
    :math:`\partial r/\partial\theta_j = z_j \times r`.

    Parameters
    ----------
    chain : Chain
        A serial chain of ``n`` revolute joints (from `serial_chain`).
    angles : array_like, shape (n,)
        Joint angles :math:`\theta`, radians.
    target_position : array_like, shape (3,)
        Goal :math:`p_g` of the end effector, metres.
    target_orientation : array_like, shape (4,), optional
        Scalar-first quaternion.
    weight : float, optional
        :math:`\omega \in [0, 1]`; default 1 without a target orientation,
        0.5 with one.

    Returns
    -------
    value : float
        :math:`G(\theta)`, square metres.
    gradient : numpy.ndarray, shape (n,)
        :math:`\partial G / \partial\theta_j`, square metres per radian.

    Raises
    ------
    TypeError
        If ``chain`` is not a `Chain`.
    ValueError
        If ``angles`` is not ``(n,)``, ``target_position`` not ``(3,)``,
        ``target_orientation`` not a non-zero ``(4,)`` quaternion, ``weight``
        outside [0, 1] or a value is not finite.

    See Also
    --------
    solve : ``method="optimisation"`` minimises it.
    scipy.optimize.minimize : the optimiser used.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain = serial_chain([[0, 0, 1.0]], [[0, 0, 0], [1, 0, 0]])
    >>> value, gradient = objective(chain, [0.0], [0.0, 1.0, 0.0])
    >>> round(value, 12), np.round(gradient, 12)
    (2.0, array([-2.]))
    """
    chain = _check_chain(chain)
    angles = _check_angles(chain, angles, batch=False)
    goal = check_array(target_position, "target_position", shape=(3,))
    goal_rotation = None
    if target_orientation is not None:
        goal_rotation = matrix_from_quat(check_quat(target_orientation, "target_orientation"))
    if weight is None:
        weight = 1.0 if goal_rotation is None else 0.5
    weight = check_scalar(weight, "weight", low=0.0, high=1.0)
    return _objective(chain, angles, goal, goal_rotation, weight)


def _objective(chain, angles, goal, goal_rotation, weight):
    positions, world_axes, rotation = _fk(chain, angles)
    diff = goal - positions[-1]
    value = weight * (diff @ diff)
    lever = positions[-1] - positions[:-1]
    gradient = -2.0 * weight * (_cross(world_axes, lever) @ diff)
    if goal_rotation is not None and weight < 1.0:
        for column in (0, 1):
            r_e = rotation[:, column]
            d = goal_rotation[:, column] - r_e
            value += (1.0 - weight) * (d @ d)
            gradient += -2.0 * (1.0 - weight) * (_cross(world_axes, r_e) @ d)
    return float(value), gradient


# --------------------------------------------------------------------- results
@dataclasses.dataclass(frozen=True)
class IKResult:
    """The outcome of :func:`solve`.

    Attributes
    ----------
    angles : numpy.ndarray, shape (n,)
        The best joint angles found (radians).
    error : float
        Position error ``|p_g - p_e|`` at ``angles``, metres.
    orientation_error : float
        Angle between target and end orientation, radians (0 without a target orientation).
    iterations : int
        Iterations (sweeps for CCD, passes for FABRIK, optimiser iterations).
    converged : bool
        True if the tolerances were met.
    method : str
        The method that produced the result (one of `METHODS`).
    status : str
        Why it stopped: "converged", "max_iterations", "stalled", "singular".
    history : numpy.ndarray, shape (iterations + 1, n), or None
        Angles after every iteration (radians), with ``record=True``.

    See Also
    --------
    solve : the solver that returns it.
    BatchResult : the vectorised counterpart.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).
    """

    angles: np.ndarray
    error: float
    orientation_error: float
    iterations: int
    converged: bool
    method: str
    status: str
    history: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class BatchResult:
    """The outcome of :func:`solve_batch`: arrays over the targets.

    Attributes
    ----------
    angles : numpy.ndarray, shape (B, n)
        The best joint angles found for each target, radians.
    error : numpy.ndarray, shape (B,)
        Position error of each target at ``angles``, metres.
    iterations : numpy.ndarray of int, shape (B,)
        Iterations each target took.
    converged : numpy.ndarray of bool, shape (B,)
        True where the error is at most the tolerance.

    See Also
    --------
    solve_batch : the solver that returns it.
    IKResult : the single-target result.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).
    """

    angles: np.ndarray
    error: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray


def _errors(chain, angles, goal, goal_rotation):
    positions, world_axes, rotation = _fk(chain, angles)
    diff = goal - positions[-1]
    if goal_rotation is None:
        return positions, world_axes, diff, 0.0, None
    rotvec = rotation_vector_from_matrix(goal_rotation @ rotation.T)
    return positions, world_axes, diff, float(np.linalg.norm(rotvec)), rotvec


def _limit(chain, angles):
    low, high = chain.limits[:, 0], chain.limits[:, 1]
    free = ~np.isfinite(low) & ~np.isfinite(high)
    wrapped = np.where(free, np.mod(angles + np.pi, 2 * np.pi) - np.pi, angles)
    return np.clip(wrapped, low, high)


_OPTIONS = {
    "tolerance": 1e-6, "orientation_tolerance": 1e-6, "max_iterations": None, "damping": "adaptive",
    "cutoff": 1e-6, "clamp": 0.25, "gamma_max": np.pi / 4, "weight": None, "equality": None,
    "inequality": None, "record": False, "warn": True, "patience": 50,
}


def solve(chain, target_position, angles0=None, method="dls", target_orientation=None, **options):
    r"""Solve inverse kinematics (逆向运动学) for one target.

    Iterates :math:`\theta_{k+1} = \theta_k + \Delta\theta_k` (see the
    module docstring for each method's step) until the position error is at
    most ``tolerance`` (and the orientation error at most
    ``orientation_tolerance``), the iteration cap is reached or the step
    stalls. The best iterate is returned (best effort for unreachable
    targets: no exception, no NaN). Joint angles are clamped to the limits
    after every step; free joints are wrapped to :math:`(-\pi, \pi]`.

    Parameters
    ----------
    chain : Chain
        A serial chain of ``n`` revolute joints (from `serial_chain`).
    target_position : array_like, shape (3,)
        Goal :math:`p_g` of the end effector, metres.
    angles0 : array_like, shape (n,), optional
        Start (default zeros, clamped to the limits).
    method : str, optional
        One of ``METHODS``; default ``"dls"``.
    target_orientation : array_like, shape (4,), optional
        Scalar-first quaternion of the end effector's goal orientation
        (not for ``"ccd"`` and ``"fabrik"``, which solve positions).
    **options
        ``tolerance`` (m, 1e-6), ``orientation_tolerance`` (rad, 1e-6),
        ``max_iterations`` (per method: 200 for the Jacobian inverses and DLS,
        2000 for SDLS, FABRIK and the optimiser, 5000 for CCD, 20000 for the
        transpose), ``damping`` (DLS :math:`\lambda` in metres or
        ``"adaptive"``: :math:`\lambda_k = \lVert e_k\rVert`, which bounds
        every step by 0.5 rad and converges quadratically near the target),
        ``cutoff`` (pseudo-inverse relative cut-off, 1e-6), ``clamp`` (largest
        error per step as a fraction of the chain length, 0.25, Buss's
        :math:`D_{max}`), ``gamma_max`` (SDLS, pi/4), ``weight``
        (:math:`\omega` of the optimiser), ``equality`` ``(A, b)`` for
        limb coordination :math:`A\theta = b_1` and ``inequality`` ``(A, b)``
        for :math:`A\theta \le b_2` (optimiser only), ``record`` (keep the
        history), ``warn`` (emit UnreachableWarning, default True),
        ``patience`` (stop as "stalled" after this many iterations without the
        error improving by ``max(1e-3 * tolerance, 1e-6 * error)``; default 50).

    Returns
    -------
    IKResult
        The best angles found, the errors, iterations, convergence flag and why it stopped.

    Raises
    ------
    ValueError
        If the target is not finite or has the wrong shape, ``angles0`` does
        not have ``n`` entries, ``method`` is unknown, ``jacobian_inverse``
        is asked for a non-square Jacobian, or an orientation is given to
        ``ccd``/``fabrik``.
    TypeError
        If an option is unknown or ``chain`` is not a Chain.

    Warns
    -----
    UnreachableWarning
        If the target is farther from joint 0 than the chain's length.

    See Also
    --------
    solve_batch, jacobian, ccd_sweep, objective
    course/11_ik.ipynb : the IK chapter.

    Examples
    --------
    >>> chain = random_chain(7, rng=1)
    >>> result = solve(chain, [0.3, 0.4, 0.2])
    >>> result.converged, bool(result.error <= 1e-6)
    (True, True)
    """
    chain = _check_chain(chain)
    goal = check_array(target_position, "target_position", shape=(3,))
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"Expected `method` in {METHODS}, got {method!r}")
    unknown = sorted(set(options) - set(_OPTIONS))
    if unknown:
        raise TypeError(f"Unknown option(s) {unknown} for solve; known: {sorted(_OPTIONS)}")
    opts = {**_OPTIONS, **options}
    n = chain.n_joints
    angles = np.zeros(n) if angles0 is None else _check_angles(chain, angles0, "angles0", False)
    angles = _limit(chain, np.array(angles, dtype=float))
    goal_rotation = None
    if target_orientation is not None:
        if method in ("ccd", "fabrik"):
            raise ValueError(f"Method {method!r} solves position targets only; use dls, sdls, "
                             f"pseudo_inverse, transpose, jacobian_inverse or optimisation with "
                             f"`target_orientation`")
        goal_rotation = matrix_from_quat(check_quat(target_orientation, "target_orientation"))
    rows = 3 if goal_rotation is None else 6
    if method == "jacobian_inverse" and n != rows:
        raise ValueError(f"Expected a square Jacobian for method 'jacobian_inverse' ({rows} rows "
                         f"for this target), got a chain of {n} joints; use pseudo_inverse or dls")
    tolerance = check_scalar(opts["tolerance"], "tolerance", low=0.0, low_inclusive=False)
    orientation_tolerance = check_scalar(opts["orientation_tolerance"], "orientation_tolerance",
                                         low=0.0, low_inclusive=False)
    max_iterations = opts["max_iterations"]
    if max_iterations is None:
        max_iterations = _DEFAULT_ITERATIONS[method]
    max_iterations = check_scalar(max_iterations, "max_iterations", low=0, integer=True)
    reach = np.linalg.norm(goal - chain.offsets[0])
    if opts["warn"] and reach > chain.length * (1 + 1e-12):
        warnings.warn(f"Target at {reach:.6g} m from joint 0 is beyond the chain's length "
                      f"{chain.length:.6g} m; returning the best effort", UnreachableWarning,
                      stacklevel=2)
    if method == "optimisation":
        return _solve_optimisation(chain, goal, angles, goal_rotation, opts, tolerance,
                                   orientation_tolerance, max_iterations)

    damping = opts["damping"]
    if not (isinstance(damping, str) and damping == "adaptive"):
        damping = check_scalar(damping, "damping", low=0.0)
    cutoff = check_scalar(opts["cutoff"], "cutoff", low=0.0)
    clamp = check_scalar(opts["clamp"], "clamp", low=0.0, low_inclusive=False) * chain.length
    gamma_max = check_scalar(opts["gamma_max"], "gamma_max", low=0.0, low_inclusive=False)
    scale = chain.length  # metres per radian of orientation error
    history = [angles.copy()] if opts["record"] else None

    best = (np.inf, np.inf, angles.copy())
    patience = check_scalar(opts["patience"], "patience", low=1, integer=True)
    progress = 1e-3 * tolerance  # improvements below this (or 1e-6 of the error) are no progress
    improved = 0
    status = "max_iterations"
    iterations = 0
    positions = world_axes = None
    for iterations in range(max_iterations + 1):
        positions, world_axes, diff, ori_err, rotvec = _errors(chain, angles, goal, goal_rotation)
        pos_err = math.sqrt(diff @ diff)
        score = pos_err + scale * ori_err
        best_score = best[0] + best[1] * scale
        if score < best_score:
            if score < best_score - max(progress, 1e-6 * best_score):
                improved = iterations
            best = (pos_err, ori_err, angles.copy())
        if pos_err <= tolerance and ori_err <= orientation_tolerance:
            status = "converged"
            break
        if iterations == max_iterations:
            break
        if iterations - improved >= patience:
            status = "stalled"
            break
        if method == "ccd":
            new = _ccd_sweep(chain, angles, goal, positions, world_axes)
        elif method == "fabrik":
            new = _fabrik_iteration(chain, angles, goal, positions, world_axes)
        else:
            jac = _jacobian(positions, world_axes)
            if rotvec is None:
                jac, error = jac[:3], diff
            else:
                jac = np.vstack([jac[:3], scale * jac[3:]])
                error = np.concatenate([diff, scale * rotvec])
            size = math.sqrt(error @ error)
            if method != "sdls" and size > clamp:
                error = error * (clamp / size)
            if method == "jacobian_inverse":
                try:
                    delta = np.linalg.solve(jac, error)
                except np.linalg.LinAlgError:
                    status = "singular"
                    break
            elif method == "pseudo_inverse":
                delta = _pinv_step(jac, error, cutoff)
            elif method == "transpose":
                delta = _transpose_step(jac, error)
            elif method == "dls":
                lam = min(size, clamp) if isinstance(damping, str) else damping
                delta = _dls_step(jac, error, lam)
            else:
                delta = _sdls_step(jac, error, gamma_max, [slice(0, 3), slice(3, 6)])
            if not np.all(np.isfinite(delta)):
                status = "singular"
                break
            new = _limit(chain, angles + delta)
        if np.max(np.abs(new - angles)) < 1e-15:
            status = "stalled"
            break
        angles = new
        if history is not None:
            history.append(angles.copy())
    pos_err, ori_err, angles = best
    converged = pos_err <= tolerance and ori_err <= orientation_tolerance
    if converged:
        status = "converged"
    return IKResult(angles, float(pos_err), float(ori_err), int(iterations), bool(converged),
                    method, status, None if history is None else np.array(history))


def _solve_optimisation(chain, goal, angles, goal_rotation, opts, tolerance,
                        orientation_tolerance, max_iterations):
    weight = opts["weight"]
    if weight is None:
        weight = 1.0 if goal_rotation is None else 0.5
    weight = check_scalar(weight, "weight", low=0.0, high=1.0)
    n = chain.n_joints
    constraints = []
    for key, kind in (("equality", "eq"), ("inequality", "ineq")):
        if opts[key] is None:
            continue
        try:
            a, b = opts[key]
        except (TypeError, ValueError):
            raise ValueError(f"Expected `{key}` to be a pair (A, b), got {opts[key]!r}") from None
        a = check_array(a, f"{key}[0]", shape=(None, n))
        b = check_array(b, f"{key}[1]", shape=(a.shape[0],))
        if kind == "eq":
            constraints.append({"type": "eq", "fun": lambda t, a=a, b=b: a @ t - b,
                                "jac": lambda t, a=a: a})
        else:  # SciPy wants fun >= 0: b - A theta >= 0
            constraints.append({"type": "ineq", "fun": lambda t, a=a, b=b: b - a @ t,
                                "jac": lambda t, a=a: -a})
    limits = chain.limits
    bounds = None
    if np.any(np.isfinite(limits)):
        bounds = [(lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None)
                  for lo, hi in limits]
    history = [angles.copy()] if opts["record"] else None

    def callback(xk, *args):
        if history is not None:
            history.append(np.array(xk))

    scale = 1.0 / (chain.length * chain.length)  # G in units of the chain length squared

    def fun(theta):
        value, gradient = _objective(chain, theta, goal, goal_rotation, weight)
        return value * scale, gradient * scale

    if constraints:
        result = scipy.optimize.minimize(
            fun, angles, jac=True, method="SLSQP", bounds=bounds, constraints=constraints,
            callback=callback, options={"maxiter": max_iterations, "ftol": 1e-20})
    else:
        result = scipy.optimize.minimize(
            fun, angles, jac=True, method="L-BFGS-B", bounds=bounds, callback=callback,
            options={"maxiter": max_iterations, "ftol": 0.0, "gtol": 1e-13, "maxcor": 20})
    theta = np.asarray(result.x, dtype=float)
    if not np.all(np.isfinite(theta)):
        theta = angles
    _, _, diff, ori_err, _ = _errors(chain, theta, goal, goal_rotation)
    pos_err = float(np.linalg.norm(diff))
    converged = pos_err <= tolerance and ori_err <= orientation_tolerance
    return IKResult(theta, pos_err, float(ori_err), int(result.nit), bool(converged),
                    "optimisation", "converged" if converged else "max_iterations",
                    None if history is None else np.array(history))


# ----------------------------------------------------------------- batched DLS
def solve_batch(chain, target_positions, angles0=None, damping="adaptive", tolerance=1e-6,
                max_iterations=200, clamp=0.25):
    r"""Damped least squares for many position targets at once (vectorised over targets).

    The same iteration as ``solve(..., method="dls")``, with every target's
    forward kinematics, Jacobian and :math:`3\times 3` damped system computed
    in one batched NumPy call per iteration; converged targets stop moving.

    Parameters
    ----------
    chain : Chain
        A serial chain of ``n`` revolute joints (from `serial_chain`).
    target_positions : array_like, shape (B, 3)
        Goals of the end effector, metres.
    angles0 : array_like, shape (n,) or (B, n), optional
        Start angles in radians, shared or per target (default zeros).
    damping : float or "adaptive", optional
        :math:`\lambda` in metres, or ``"adaptive"``: :math:`\lambda_k = \lVert e_k\rVert` per target.
    tolerance : float, optional
        Metres, default 1e-6.
    max_iterations : int, optional
        Iteration cap, ``>= 0`` (default 200).
    clamp : float, optional
        Largest error per step as a fraction of the chain length.

    Returns
    -------
    BatchResult
        ``angles (B, n)``, ``error (B,)``, ``iterations (B,)``, ``converged (B,)``.

    Raises
    ------
    TypeError
        If ``chain`` is not a `Chain`.
    ValueError
        If ``target_positions`` is not ``(B, 3)``, ``angles0`` not ``(n,)`` or
        ``(B, n)``, ``damping`` negative, ``tolerance`` or ``clamp`` not
        positive, ``max_iterations`` negative, or a value is not finite.

    See Also
    --------
    solve : one target, every method.
    build_example_map : warm starts for many targets.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain = random_chain(7, rng=1)
    >>> result = solve_batch(chain, random_targets(chain, 50, rng=2))
    >>> bool(result.converged.all())
    True
    """
    chain = _check_chain(chain)
    goals = check_array(target_positions, "target_positions", shape=(None, 3))
    batch = goals.shape[0]
    n = chain.n_joints
    if angles0 is None:
        angles = np.zeros((batch, n))
    else:
        angles = np.array(np.broadcast_to(
            check_array(angles0, "angles0", shape=(..., n)), (batch, n)))
    angles = _limit(chain, angles)
    if not (isinstance(damping, str) and damping == "adaptive"):
        damping = check_scalar(damping, "damping", low=0.0)
    tolerance = check_scalar(tolerance, "tolerance", low=0.0, low_inclusive=False)
    max_iterations = check_scalar(max_iterations, "max_iterations", low=0, integer=True)
    clamp = check_scalar(clamp, "clamp", low=0.0, low_inclusive=False) * chain.length
    iterations = np.zeros(batch, dtype=np.int64)
    best_err = np.full(batch, np.inf)
    best = angles.copy()
    active = np.ones(batch, dtype=bool)
    for _ in range(max_iterations + 1):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        positions, world_axes, _ = _fk(chain, angles[idx])
        diff = goals[idx] - positions[:, -1]
        err = np.linalg.norm(diff, axis=1)
        better = err < best_err[idx]
        best_err[idx[better]] = err[better]
        best[idx[better]] = angles[idx[better]]
        done = (err <= tolerance) | (iterations[idx] >= max_iterations)
        active[idx[done]] = False
        keep = ~done
        idx, diff, err = idx[keep], diff[keep], err[keep]
        if idx.size == 0:
            break
        positions, world_axes = positions[keep], world_axes[keep]
        jac = _jacobian(positions, world_axes)[:, :3]  # (b, 3, n)
        factor = np.minimum(1.0, clamp / np.maximum(err, 1e-300))
        error = diff * factor[:, None]
        lam = np.minimum(err, clamp) if isinstance(damping, str) else np.full(idx.size, damping)
        system = jac @ np.swapaxes(jac, 1, 2) + (lam * lam)[:, None, None] * np.eye(3)
        # Exactly singular systems (lambda = 0) get a tiny regularisation.
        system += 1e-300 * np.eye(3)
        delta = np.einsum("bij,bi->bj", jac, np.linalg.solve(system, error[..., None])[..., 0])
        new = _limit(chain, angles[idx] + delta)
        stalled = np.max(np.abs(new - angles[idx]), axis=1) < 1e-15
        angles[idx] = new
        iterations[idx] += 1
        active[idx[stalled]] = False
    return BatchResult(best, best_err, iterations, best_err <= tolerance)


# ------------------------------------------------------------- incremental path
def follow_path(chain, path, angles0=None, dt=1.0, method="pseudo_inverse", gain=1.0,
                damping=0.01):
    r"""Track a target path with the sheet's incremental scheme.

    .. math::

        V_k = \frac{x_{k+1} - x_k}{\Delta t} + \text{gain}\,\frac{x_k - p_e(\theta_k)}{\Delta t},
        \qquad V_k = J(\theta_k)\,\dot\theta_k, \qquad \theta_{k+1} = \theta_k + \Delta t\,\dot\theta_k

    For each interpolated target :math:`x_k` the joint velocity solves
    :math:`V = J(\theta)\dot\theta` with
    :math:`V = (x_{k+1} - x_k)/\Delta t + \text{gain}\,(x_k - p_e(\theta_k))/\Delta t`
    (``gain = 0`` is the open-loop scheme, which drifts; ``gain = 1``
    corrects the drift each step), then
    :math:`\theta_{k+1} = \theta_k + \Delta t\,\dot\theta`.

    Parameters
    ----------
    chain : Chain
        A serial chain of ``n`` revolute joints (from `serial_chain`).
    path : array_like, shape (T, 3)
        Targets along the path; ``path[0]`` should be the start's end effector.
    angles0 : array_like, shape (n,), optional
        Start angles in radians (default zeros).
    dt : float, optional
        Time step, seconds.
    method : {"pseudo_inverse", "dls", "transpose"}, optional
        The velocity solve: `pseudo_inverse_step`, `dls_step` or `transpose_step`.
    gain : float, optional
        Feedback on the tracking error, in [0, 1].
    damping : float, optional
        :math:`\lambda` for ``"dls"``, metres.

    Returns
    -------
    numpy.ndarray, shape (T, n)
        Angles at every path point.

    Raises
    ------
    TypeError
        If ``chain`` is not a `Chain`.
    ValueError
        If ``path`` is not ``(T, 3)`` with ``T >= 1``, ``angles0`` not ``(n,)``,
        ``dt <= 0``, ``gain`` outside [0, 1], ``damping < 0``, ``method``
        unknown, or a value is not finite.

    See Also
    --------
    solve : one target at a time.
    pseudo_inverse_step, dls_step, transpose_step : the velocity solves.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain = random_chain(3, rng=0, planar=True)
    >>> start = chain_forward_kinematics(chain, [0.3, 0.3, 0.3])[0][-1]
    >>> path = np.linspace(start, start - [0.1, 0.1, 0.0], 20)
    >>> angles = follow_path(chain, path, [0.3, 0.3, 0.3], dt=0.05)
    >>> end = chain_forward_kinematics(chain, angles[-1])[0][-1]
    >>> bool(np.linalg.norm(end - path[-1]) < 1e-3)
    True
    """
    chain = _check_chain(chain)
    path = check_array(path, "path", shape=(None, 3))
    if path.shape[0] < 1:
        raise ValueError("Expected `path` to have at least one point, got 0")
    angles = np.zeros(chain.n_joints) if angles0 is None else _check_angles(
        chain, angles0, "angles0", False).astype(float)
    dt = check_scalar(dt, "dt", low=0.0, low_inclusive=False)
    gain = check_scalar(gain, "gain", low=0.0, high=1.0)
    damping = check_scalar(damping, "damping", low=0.0)
    if method not in ("pseudo_inverse", "dls", "transpose"):
        raise ValueError(f"Expected `method` in ('pseudo_inverse', 'dls', 'transpose'), got {method!r}")
    out = np.empty((path.shape[0], chain.n_joints))
    out[0] = angles
    for k in range(path.shape[0] - 1):  # sequential in time
        positions, world_axes, _ = _fk(chain, angles)
        velocity = (path[k + 1] - path[k]) / dt + gain * (path[k] - positions[-1]) / dt
        jac = _jacobian(positions, world_axes)[:3]
        if method == "pseudo_inverse":
            rate = _pinv_step(jac, velocity, 1e-6)
        elif method == "dls":
            rate = _dls_step(jac, velocity, damping / dt)
        else:
            rate = _transpose_step(jac, velocity)
        angles = _limit(chain, angles + dt * rate)
        out[k + 1] = angles
    return out


# --------------------------------------------------------------- example-based
@dataclasses.dataclass(frozen=True, eq=False)
class ExampleMap:
    """Sampled forward kinematics: joint angles ``(k, n)`` and end positions ``(k, 3)``.

    A k-d tree over the positions (``.tree``) is built when the map is made.

    Attributes
    ----------
    angles : numpy.ndarray, shape (k, n)
        Sampled joint angles, radians.
    positions : numpy.ndarray, shape (k, 3)
        End-effector positions of the samples, metres.
    tree : scipy.spatial.cKDTree
        Nearest-neighbour index over ``positions`` (built with the map).

    See Also
    --------
    build_example_map : sample a chain into a map.
    example_warm_start : nearest-neighbour lookup in the map.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).
    """

    angles: np.ndarray
    positions: np.ndarray

    def __post_init__(self):
        angles = check_array(self.angles, "angles", shape=(None, None), copy=True)
        positions = check_array(self.positions, "positions", shape=(angles.shape[0], 3),
                                copy=True)
        if angles.shape[0] == 0:
            raise ValueError("Expected `angles` to hold at least one sample, got 0")
        object.__setattr__(self, "angles", angles)
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "tree", cKDTree(positions))


def build_example_map(chain, n_samples=5000, rng=None):
    """Sample joint angles (uniform within the limits, or in [-pi, pi]) and their end positions.

    An example-based IK (基于样例的方法) learns a map from end-effector
    position to joint angles from examples; here the map is nearest-neighbour
    lookup in the sampled forward kinematics (a k-d tree), used as a warm start
    for an iterative solver.

    Parameters
    ----------
    chain : Chain
        The chain to sample.
    n_samples : int, optional
        Number of sampled poses, ``>= 1``.
    rng : None, int or numpy.random.Generator, optional
        Seed or generator of the samples.

    Returns
    -------
    ExampleMap
        ``angles`` of shape ``(n_samples, n)`` (radians), ``positions`` of
        shape ``(n_samples, 3)`` (metres) and a k-d tree over the positions.

    Raises
    ------
    TypeError
        If ``chain`` is not a `Chain`, ``n_samples`` not an integer or ``rng``
        not a seed or a Generator.
    ValueError
        If ``n_samples < 1`` or ``rng`` is a negative seed.

    See Also
    --------
    example_warm_start : look up a target in the map.
    scipy.spatial.cKDTree : the nearest-neighbour index.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain = random_chain(4, rng=0)
    >>> example_map = build_example_map(chain, 200, rng=1)
    >>> example_map.angles.shape, example_map.positions.shape
    ((200, 4), (200, 3))
    """
    chain = _check_chain(chain)
    n_samples = check_scalar(n_samples, "n_samples", low=1, integer=True)
    rng = _check_rng(rng)
    low = np.where(np.isfinite(chain.limits[:, 0]), chain.limits[:, 0], -np.pi)
    high = np.where(np.isfinite(chain.limits[:, 1]), chain.limits[:, 1], np.pi)
    angles = rng.uniform(low, high, size=(n_samples, chain.n_joints))
    positions = _fk(chain, angles)[0][:, -1]
    return ExampleMap(angles, positions)


def example_warm_start(example_map, target_positions):
    """Angles of the sampled pose whose end effector is nearest each target.

    Parameters
    ----------
    example_map : ExampleMap
        Sampled poses from `build_example_map`.
    target_positions : array_like, shape (..., 3)
        Goals of the end effector, metres.

    Returns
    -------
    numpy.ndarray, shape (..., n)
        Joint angles (radians) of the nearest sampled end position.

    Raises
    ------
    TypeError
        If ``example_map`` is not an `ExampleMap`.
    ValueError
        If ``target_positions`` does not end in 3 or is not finite.

    See Also
    --------
    build_example_map : make the map.
    solve : start it with ``angles0=example_warm_start(...)``.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain = random_chain(4, rng=0)
    >>> example_map = build_example_map(chain, 500, rng=1)
    >>> warm = example_warm_start(example_map, [0.2, 0.1, 0.3])
    >>> bool(np.allclose(chain_forward_kinematics(chain, warm)[0][-1],
    ...                  example_map.positions[example_map.tree.query([0.2, 0.1, 0.3])[1]]))
    True
    """
    if not isinstance(example_map, ExampleMap):
        raise TypeError(f"Expected `example_map` to be an ExampleMap, got "
                        f"{type(example_map).__name__}")
    targets = check_array(target_positions, "target_positions", shape=(..., 3))
    _, index = example_map.tree.query(targets)
    return example_map.angles[index]


def random_targets(chain, count, rng=None, *, reachable=True):
    """Seeded targets: FK of random angles (reachable) or points beyond the reach (unreachable).

    Reachable targets are the end positions of uniform random angles within
    the limits; unreachable ones lie at 1.2 to 2 chain lengths from joint 0 in
    uniformly random directions.

    Parameters
    ----------
    chain : Chain
        The chain whose reach defines the targets.
    count : int
        Number of targets, ``>= 0``.
    rng : None, int or numpy.random.Generator, optional
        Seed or generator.
    reachable : bool, optional (keyword only)
        Reachable targets (default) or targets beyond the reach sphere.

    Returns
    -------
    numpy.ndarray, shape (count, 3)
        Target positions, metres.

    Raises
    ------
    TypeError
        If ``chain`` is not a `Chain`, ``count`` not an integer or ``rng`` not
        a seed or a Generator.
    ValueError
        If ``count < 0`` or ``rng`` is a negative seed.

    See Also
    --------
    random_chain : seeded chains.
    compare_methods : the table built on these targets.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain = random_chain(3, rng=0)
    >>> near = random_targets(chain, 5, rng=1)
    >>> far = random_targets(chain, 5, rng=1, reachable=False)
    >>> near.shape, bool(np.all(np.linalg.norm(far - chain.offsets[0], axis=1) > chain.length))
    ((5, 3), True)
    """
    chain = _check_chain(chain)
    count = check_scalar(count, "count", low=0, integer=True)
    rng = _check_rng(rng)
    if reachable:
        low = np.where(np.isfinite(chain.limits[:, 0]), chain.limits[:, 0], -np.pi)
        high = np.where(np.isfinite(chain.limits[:, 1]), chain.limits[:, 1], np.pi)
        return _fk(chain, rng.uniform(low, high, size=(count, chain.n_joints)))[0][:, -1]
    directions = rng.normal(size=(count, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    radii = rng.uniform(1.2, 2.0, count) * chain.length
    return chain.offsets[0] + directions * radii[:, None]


def compare_methods(joint_counts=(3, 7, 20), reachable=1000, unreachable=200, methods=METHODS,
                    rng=0, success=1e-4, progress=False):
    """Run every method on seeded reachable and unreachable targets of random chains.

    For each chain of ``n`` joints (``random_chain(n, rng=seed + n)``, length 1 m)
    and each method (``jacobian_inverse`` only where the Jacobian is square,
    ``n == 3``), every target is solved from zero angles with the default
    options. A reachable target counts as solved when the position error is at
    most ``success`` times the chain length. Times are CPU seconds per solve.

    Parameters
    ----------
    joint_counts : sequence of int, optional
        Number of joints of each random chain, each ``>= 1``.
    reachable : int, optional
        Reachable targets per chain, ``>= 0``.
    unreachable : int, optional
        Unreachable targets per chain, ``>= 0``.
    methods : sequence of str, optional
        Names from `METHODS`.
    rng : int, optional
        Base seed (an integer ``>= 0``; chain ``n`` uses ``rng + n``).
    success : float, optional
        Success threshold as a fraction of the chain length, ``> 0``.
    progress : bool, optional
        Show a progress bar over the chains and methods.

    Returns
    -------
    list of dict
        One row per (chain, method): ``joints``, ``method``, ``success`` (rate),
        ``iterations`` (median over reachable targets), ``time_ms`` (mean),
        ``error_median`` and ``error_max`` (m, reachable), ``unreachable_gap``
        (median of ``error - (distance - length)`` over unreachable targets,
        m: 0 means fully stretched towards the target), ``nan`` and
        ``exceptions`` (counts over all targets).

    Raises
    ------
    TypeError
        If ``joint_counts`` is not a sequence or a count or seed is not an
        integer.
    ValueError
        If a count or the seed is negative, ``success <= 0`` or a method is not
        in `METHODS`.

    See Also
    --------
    solve : the solver being compared.
    random_chain, random_targets : the seeded problems.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> rows = compare_methods((3,), reachable=3, unreachable=1, methods=("dls",))
    >>> rows[0]["joints"], rows[0]["method"], rows[0]["nan"]
    (3, 'dls', 0)
    """
    import time

    from animlib._progress import progress_iter

    seed = check_scalar(rng, "rng", low=0, integer=True)
    success = check_scalar(success, "success", low=0.0, low_inclusive=False)
    reachable = check_scalar(reachable, "reachable", low=0, integer=True)
    unreachable = check_scalar(unreachable, "unreachable", low=0, integer=True)
    if isinstance(joint_counts, (str, bytes)) or not hasattr(joint_counts, "__iter__"):
        raise TypeError(f"Expected `joint_counts` to be a sequence of joint counts, got "
                        f"{type(joint_counts).__name__}")
    joint_counts = [check_scalar(n, "joint_counts", low=1, integer=True) for n in joint_counts]
    for method in methods:
        if method not in METHODS:
            raise ValueError(f"Expected `methods` among {METHODS}, got {method!r}")
    rows = []
    for n in joint_counts:
        chain = random_chain(n, rng=seed + n)
        near = random_targets(chain, reachable, rng=seed + 1000 + n)
        far = random_targets(chain, unreachable, rng=seed + 2000 + n, reachable=False)
        for method in methods:
            if method == "jacobian_inverse" and n != 3:
                continue
            errors, iterations, times, gaps = [], [], [], []
            nan = exceptions = 0
            for k, target in enumerate(progress_iter(np.vstack([near, far]), progress,
                                                     desc=f"{method} n={n}")):
                start = time.process_time()
                try:
                    result = solve(chain, target, method=method, warn=False)
                except Exception:  # counted, not hidden: the table reports it
                    exceptions += 1
                    continue
                elapsed = time.process_time() - start
                nan += int(not np.all(np.isfinite(result.angles)))
                if k < reachable:
                    errors.append(result.error)
                    iterations.append(result.iterations)
                    times.append(elapsed)
                else:
                    distance = np.linalg.norm(target - chain.offsets[0])
                    gaps.append(result.error - (distance - chain.length))
            errors = np.array(errors)
            rows.append({
                "joints": n, "method": method,
                "success": float(np.mean(errors <= success * chain.length)) if errors.size else 0.0,
                "iterations": float(np.median(iterations)) if iterations else 0.0,
                "time_ms": 1e3 * float(np.mean(times)) if times else 0.0,
                "error_median": float(np.median(errors)) if errors.size else float("nan"),
                "error_max": float(np.max(errors)) if errors.size else float("nan"),
                "unreachable_gap": float(np.median(gaps)) if gaps else float("nan"),
                "nan": nan, "exceptions": exceptions,
            })
    return rows


# ------------------------------------------------ plain-array forms (exercise mirrors)
def chain_positions(axes, offsets, angles):
    """Joint and end-effector positions ``(..., n + 1, 3)`` of the chain ``(axes, offsets)``.

    The plain-array form of `chain_forward_kinematics` (``serial_chain(axes,
    offsets)`` without limits); the exercise's forward kinematics mirrors it.

    Parameters
    ----------
    axes : array_like, shape (n, 3)
        Joint axes in the parent frames (normalised here).
    offsets : array_like, shape (n + 1, 3)
        Base to joint 0, bone offsets, last joint to the end effector, metres.
    angles : array_like, shape (..., n)
        Joint angles, radians.

    Returns
    -------
    numpy.ndarray, shape (..., n + 1, 3)
        Joint positions then the end effector, metres.

    Raises
    ------
    ValueError
        If a shape does not match, an axis is zero or a value is not finite.

    See Also
    --------
    chain_forward_kinematics : the same on a `Chain`.
    serial_chain : the chain built from ``(axes, offsets)``.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain_positions([[0, 0, 1.0]], [[0, 0, 0], [1, 0, 0]], [np.pi / 2]).round(12) + 0.0
    array([[0., 0., 0.],
           [0., 1., 0.]])
    """
    return chain_forward_kinematics(serial_chain(axes, offsets), angles)[0]


def chain_jacobian(axes, offsets, angles):
    """The ``(..., 6, n)`` Jacobian of the chain ``(axes, offsets)`` (plain-array `jacobian`).

    Parameters
    ----------
    axes : array_like, shape (n, 3)
        Joint axes in the parent frames.
    offsets : array_like, shape (n + 1, 3)
        Bone offsets, metres.
    angles : array_like, shape (..., n)
        Joint angles, radians.

    Returns
    -------
    numpy.ndarray, shape (..., 6, n)
        Position rows (metres per radian) then orientation rows.

    Raises
    ------
    ValueError
        If a shape does not match, an axis is zero or a value is not finite.

    See Also
    --------
    jacobian : the same on a `Chain`.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain_jacobian([[0, 0, 1.0]], [[0, 0, 0], [2, 0, 0]], [0.0])[:, 0]
    array([0., 2., 0., 0., 0., 1.])
    """
    return jacobian(serial_chain(axes, offsets), angles)


def chain_ccd_sweep(axes, offsets, angles, target_position):
    """One CCD sweep on the chain ``(axes, offsets)`` (plain-array `ccd_sweep`).

    Parameters
    ----------
    axes : array_like, shape (n, 3)
        Joint axes in the parent frames.
    offsets : array_like, shape (n + 1, 3)
        Bone offsets, metres.
    angles : array_like, shape (n,)
        Joint angles, radians.
    target_position : array_like, shape (3,)
        The goal of the end effector, metres.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The angles after one sweep, radians.

    Raises
    ------
    ValueError
        If a shape does not match, an axis is zero or a value is not finite.

    See Also
    --------
    ccd_sweep : the same on a `Chain`.
    course/11_ik.ipynb : the inverse kinematics chapter (逆向运动学).

    Examples
    --------
    >>> chain_ccd_sweep([[0, 0, 1.0]], [[0, 0, 0], [1, 0, 0]], [0.0], [0.0, 2.0, 0.0]).round(6)
    array([1.570796])
    """
    return ccd_sweep(serial_chain(axes, offsets), angles, target_position)
