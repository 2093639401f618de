"""Rotations: the five representations of the review sheet (chapter 3).

The chapter in parts, each module holding the readable formulas of one part:

* :mod:`~animlib.rotations.matrices` -- rotation matrices (旋转矩阵): the
  check, ``R_x, R_y, R_z`` and composition;
* :mod:`~animlib.rotations.euler` -- fixed angles (定角), Euler angles (欧拉角)
  and gimbal lock (万向节死锁);
* :mod:`~animlib.rotations.quaternions` -- quaternions (四元数): product,
  conjugate, inverse, rotating vectors, the matrix ``M^q`` and back
  (Shepperd), the angle between rotations;
* :mod:`~animlib.rotations.axis_angle` -- axis-angle (轴线角), rotation vectors,
  the quaternion exp and the chapter's one quaternion log;
* :mod:`~animlib.rotations.interpolation` -- lerp, nlerp, slerp, the squad
  spline and the mean rotation;
* :mod:`~animlib.rotations._kernels` (private) -- the same formulas component
  by component, applied in cache-sized blocks to batches of more than 4096
  items (no Python loop over items). A student never needs to read it.

Conventions (the same in every function of this package):

* quaternions are scalar-first ``(w, x, y, z)`` with the Hamilton product;
  ``q`` and ``-q`` are the same rotation (the double cover);
* rotations are active, frames right-handed, vectors are columns,
  ``p' = R p``; a point set ``P`` of shape ``(n, 3)`` rotates as ``P @ R.T``;
* angles are in radians;
* batch dimensions lead, components trail: quaternions ``(..., 4)``,
  matrices ``(..., 3, 3)``, vectors and angle triples ``(..., 3)``. Every
  function broadcasts over the leading dimensions, and a single ``(4,)``
  input gives a single ``(3, 3)`` output;
* ``order="xyz"`` lists the axes *in the order the rotations are applied*,
  and ``angles[..., i]`` is the angle of the i-th applied rotation. Fixed
  angles turn about the global (world) axes, Euler angles about the body's
  local axes. Euler order ``"xyz"`` equals fixed order ``"zyx"`` with the
  angles reversed (the sheet's "reverse ordering").

Where the review sheet is wrong or numerically unsafe, the functions say so:
`quat_from_matrix` (the trace-only formula fails near 180 degrees; Shepperd's
method is used), `slerp` (``q1 . q2 = theta`` should read ``cos(theta)``; the
shorter arc and a small-angle fallback are added). Import from the package
(``from animlib.rotations import slerp``); the submodules are its layout, not
a second API. The chapter notebook is ``course/03_rotations.ipynb``.
"""

from .axis_angle import (
    axis_angle_from_matrix,
    axis_angle_from_quat,
    matrix_from_axis_angle,
    matrix_from_rotation_vector,
    quat_exp,
    quat_from_axis_angle,
    quat_from_rotation_vector,
    quat_log,
    rotation_vector_from_matrix,
    rotation_vector_from_quat,
)
from .euler import (
    AXIS_ORDERS,
    euler_angles_from_matrix,
    fixed_angles_from_matrix,
    gimbal_lock_distance,
    locked_combination,
    matrix_from_euler_angles,
    matrix_from_fixed_angles,
    quat_from_euler_angles,
    quat_from_fixed_angles,
)
from .interpolation import lerp, nlerp, quat_mean, quat_spline, slerp
from .matrices import (
    check_rotation_matrix,
    compose_rotations,
    rotation_matrix_x,
    rotation_matrix_y,
    rotation_matrix_z,
)
from .quaternions import (
    QUAT_IDENTITY,
    check_quat,
    matrix_from_quat,
    quat_conjugate,
    quat_from_matrix,
    quat_inverse,
    quat_multiply,
    quat_normalize,
    quat_rotate,
    rotation_angle,
)

__all__ = [
    "QUAT_IDENTITY",
    "AXIS_ORDERS",
    "check_rotation_matrix",
    "check_quat",
    "rotation_matrix_x",
    "rotation_matrix_y",
    "rotation_matrix_z",
    "compose_rotations",
    "matrix_from_fixed_angles",
    "fixed_angles_from_matrix",
    "matrix_from_euler_angles",
    "euler_angles_from_matrix",
    "quat_from_fixed_angles",
    "quat_from_euler_angles",
    "matrix_from_axis_angle",
    "matrix_from_rotation_vector",
    "axis_angle_from_matrix",
    "rotation_vector_from_matrix",
    "quat_from_axis_angle",
    "axis_angle_from_quat",
    "quat_from_rotation_vector",
    "rotation_vector_from_quat",
    "quat_multiply",
    "quat_conjugate",
    "quat_inverse",
    "quat_normalize",
    "quat_rotate",
    "matrix_from_quat",
    "quat_from_matrix",
    "quat_exp",
    "quat_log",
    "lerp",
    "nlerp",
    "slerp",
    "rotation_angle",
    "gimbal_lock_distance",
    "locked_combination",
    "quat_spline",
    "quat_mean",
]
