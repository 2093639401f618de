"""Fast batch kernels of the rotations chapter (private: read the formulas elsewhere).

The readable formulas live in the chapter's modules (:mod:`.quaternions`,
:mod:`.matrices`, :mod:`.euler`, :mod:`.axis_angle`, :mod:`.interpolation`):
each public function there evaluates its formula on whole arrays, as a
student writes it. This module holds the same formulas once more, written
component by component into a preallocated output and applied to large
batches in cache-sized blocks (:func:`blocked`), about three times faster
than whole-array temporaries for 10^5-10^6 items. A public function switches
to a kernel here only when its batch is larger than :data:`BLOCK` items
(:func:`is_large`), so both forms run in the tests, which check that they agree
(``tests/test_rotations.py``, ``test_fast_kernels_match_the_readable_formulas``).

Kernels see validated, broadcast-compatible float arrays. A kernel that meets a
zero quaternion raises :class:`_ZeroNorm`, which the caller turns into the
``ValueError`` of :func:`animlib.rotations.check_quat`.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "BLOCK",
    "AXIS_INDEX",
    "blocked",
    "is_large",
    "parity",
    "require_nonzero",
    "rotation_errors",
    "matrix_from_fixed",
    "qmul",
    "qrotate",
    "matrix_from_quat",
    "quat_from_matrix",
    "slerp",
]


# Large batches are processed in blocks of this many items so that the
# temporaries of the component-wise arithmetic stay in the CPU cache (a loop
# over blocks, not over items; about 3x faster than whole-array temporaries).
BLOCK = 4096


def blocked(kernel, arrays, cores, out_core, **kwargs):
    """Apply ``kernel(*arrays, out=out, **kwargs)`` blockwise over broadcast batch dims.

    ``cores[m]`` is the number of trailing core dimensions of ``arrays[m]``;
    the output has shape ``batch + out_core``.
    """
    leads = [a.shape[:a.ndim - c] for a, c in zip(arrays, cores)]
    batch = np.broadcast_shapes(*leads)
    n = int(np.prod(batch, dtype=np.int64))
    if n <= BLOCK:
        out = np.empty(batch + out_core)
        if batch == ():  # kernels work on arrays: give single items a batch axis
            kernel(*(a[None] for a in arrays), out=out[None], **kwargs)
        elif n:
            kernel(*arrays, out=out, **kwargs)
        return out
    flat = []
    for a, c, lead in zip(arrays, cores, leads):
        core = a.shape[a.ndim - c:]
        if lead == batch:
            flat.append(a.reshape((n,) + core))
        elif int(np.prod(lead, dtype=np.int64)) == 1:
            flat.append(a.reshape((1,) + core))
        else:
            flat.append(np.broadcast_to(a, batch + core).reshape((n,) + core))
    out = np.empty((n,) + out_core)
    for start in range(0, n, BLOCK):
        stop = start + BLOCK
        kernel(*(f[start:stop] if f.shape[0] == n else f for f in flat),
               out=out[start:stop], **kwargs)
    return out.reshape(batch + out_core)


def is_large(*batch_shapes):
    """Whether the broadcast batch of ``batch_shapes`` has more than :data:`BLOCK` items."""
    return int(np.prod(np.broadcast_shapes(*batch_shapes), dtype=np.int64)) > BLOCK


class _ZeroNorm(Exception):
    """Raised by a kernel that met a zero quaternion (turned into a ValueError)."""


def require_nonzero(n2):
    if not np.all(n2 > 0):
        raise _ZeroNorm


AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


def parity(i, j, k):
    """+1 if (i, j, k) is a cyclic permutation of (0, 1, 2), else -1."""
    return 1 if (j - i) % 3 == 1 else -1


def rotation_errors(R):
    """``(..., 2)``: max entry of ``|R^T R - I|`` and ``det R`` (see ``check_rotation_matrix``)."""
    return blocked(_rotation_errors_block, [R], [2], (2,))


def _rotation_errors_block(R, out):
    """out[..., 0] = max |R^T R - I| (entrywise), out[..., 1] = det R."""
    m00, m01, m02 = R[..., 0, 0], R[..., 0, 1], R[..., 0, 2]
    m10, m11, m12 = R[..., 1, 0], R[..., 1, 1], R[..., 1, 2]
    m20, m21, m22 = R[..., 2, 0], R[..., 2, 1], R[..., 2, 2]
    err = np.abs(m00 * m00 + m10 * m10 + m20 * m20 - 1.0)
    np.maximum(err, np.abs(m01 * m01 + m11 * m11 + m21 * m21 - 1.0), out=err)
    np.maximum(err, np.abs(m02 * m02 + m12 * m12 + m22 * m22 - 1.0), out=err)
    np.maximum(err, np.abs(m00 * m01 + m10 * m11 + m20 * m21), out=err)
    np.maximum(err, np.abs(m00 * m02 + m10 * m12 + m20 * m22), out=err)
    np.maximum(err, np.abs(m01 * m02 + m11 * m12 + m21 * m22), out=err)
    out[..., 0] = err
    out[..., 1] = (m00 * (m11 * m22 - m12 * m21) - m01 * (m10 * m22 - m12 * m20)
                   + m02 * (m10 * m21 - m11 * m20))


def matrix_from_fixed(angles, order):
    """R = R_{o2}(c) R_{o1}(b) R_{o0}(a) with (a, b, c) = angles (fixed / extrinsic)."""
    return blocked(_matrix_from_fixed_block, [angles], [1], (3, 3), order=order)


def _matrix_from_fixed_block(angles, out, order):
    i, j, k = (AXIS_INDEX[ch] for ch in order)
    proper = i == k
    if proper:
        k = 3 - i - j
    e = parity(i, j, k)
    ca, cb, cc = np.cos(angles[..., 0]), np.cos(angles[..., 1]), np.cos(angles[..., 2])
    sa, sb, sc = np.sin(angles[..., 0]), np.sin(angles[..., 1]), np.sin(angles[..., 2])
    if e < 0:
        sa, sb, sc = -sa, -sb, -sc
    if not proper:
        # reference order xyz: R = Rz(c) Ry(b) Rx(a)
        out[..., i, i] = cb * cc
        out[..., i, j] = sa * sb * cc - ca * sc
        out[..., i, k] = ca * sb * cc + sa * sc
        out[..., j, i] = cb * sc
        out[..., j, j] = sa * sb * sc + ca * cc
        out[..., j, k] = ca * sb * sc - sa * cc
        out[..., k, i] = -sb
        out[..., k, j] = sa * cb
        out[..., k, k] = ca * cb
    else:
        # reference order xyx: R = Rx(c) Ry(b) Rx(a)
        out[..., i, i] = cb
        out[..., i, j] = sb * sa
        out[..., i, k] = sb * ca
        out[..., j, i] = sc * sb
        out[..., j, j] = cc * ca - sc * cb * sa
        out[..., j, k] = -cc * sa - sc * cb * ca
        out[..., k, i] = -cc * sb
        out[..., k, j] = sc * ca + cc * cb * sa
        out[..., k, k] = cc * cb * ca - sc * sa


def qmul(p, q):
    """Hamilton product ``p q`` of quaternions ``(..., 4)``."""
    return blocked(_qmul_block, [p, q], [1, 1], (4,))


def _qmul_block(p, q, out):
    pw, px, py, pz = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qw, qx, qy, qz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out[..., 0] = pw * qw - px * qx - py * qy - pz * qz
    out[..., 1] = pw * qx + qw * px + py * qz - pz * qy
    out[..., 2] = pw * qy + qw * py + pz * qx - px * qz
    out[..., 3] = pw * qz + qw * pz + px * qy - py * qx


def qrotate(q, v):
    """``q v q^-1`` for quaternions ``(..., 4)`` and vectors ``(..., 3)``."""
    return blocked(_qrotate_block, [q, v], [1, 1], (3,))


def _qrotate_block(q, v, out):
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    n2 = w * w + x * x + y * y + z * z
    require_nonzero(n2)
    s = 2.0 / n2
    # t = 2 (u x v) / |q|^2 ; v' = v + w t + u x t
    tx = s * (y * vz - z * vy)
    ty = s * (z * vx - x * vz)
    tz = s * (x * vy - y * vx)
    out[..., 0] = vx + w * tx + (y * tz - z * ty)
    out[..., 1] = vy + w * ty + (z * tx - x * tz)
    out[..., 2] = vz + w * tz + (x * ty - y * tx)


def matrix_from_quat(q):
    """Rotation matrices ``(..., 3, 3)`` of non-zero quaternions."""
    return blocked(_matrix_from_quat_block, [q], [1], (3, 3))


def _matrix_from_quat_block(q, out):
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    n2 = w * w + x * x + y * y + z * z
    require_nonzero(n2)
    s = 2.0 / n2
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    np.subtract(1.0, yy + zz, out=out[..., 0, 0])
    np.subtract(xy, wz, out=out[..., 0, 1])
    np.add(xz, wy, out=out[..., 0, 2])
    np.add(xy, wz, out=out[..., 1, 0])
    np.subtract(1.0, xx + zz, out=out[..., 1, 1])
    np.subtract(yz, wx, out=out[..., 1, 2])
    np.subtract(xz, wy, out=out[..., 2, 0])
    np.add(yz, wx, out=out[..., 2, 1])
    np.subtract(1.0, xx + yy, out=out[..., 2, 2])


def quat_from_matrix(R):
    """Shepperd's quaternions ``(..., 4)``, ``w >= 0``, of rotation matrices."""
    return blocked(_quat_from_matrix_block, [R], [2], (4,))


def _quat_from_matrix_block(R, out):
    """Shepperd: the rows of K = 4 q q^T; take the one with the largest diagonal."""
    m00, m01, m02 = R[..., 0, 0], R[..., 0, 1], R[..., 0, 2]
    m10, m11, m12 = R[..., 1, 0], R[..., 1, 1], R[..., 1, 2]
    m20, m21, m22 = R[..., 2, 0], R[..., 2, 1], R[..., 2, 2]
    t0 = 1.0 + m00 + m11 + m22      # 4 w^2
    t1 = 1.0 + m00 - m11 - m22      # 4 x^2
    t2 = 1.0 - m00 + m11 - m22      # 4 y^2
    t3 = 1.0 - m00 - m11 + m22      # 4 z^2
    d0, d1, d2 = m21 - m12, m02 - m20, m10 - m01   # 4 w (x, y, z)
    s0, s1, s2 = m01 + m10, m02 + m20, m12 + m21   # 4 xy, 4 xz, 4 yz
    best = np.where(t0 >= t1, 0, 1)
    top = np.maximum(t0, t1)
    best = np.where(t2 > top, 2, best)
    np.maximum(top, t2, out=top)
    best = np.where(t3 > top, 3, best)
    comp = (np.choose(best, (t0, d0, d1, d2)), np.choose(best, (d0, t1, s0, s1)),
            np.choose(best, (d1, s0, t2, s2)), np.choose(best, (d2, s1, s2, t3)))
    # normalise, with w >= 0 (canonical sign)
    scale = 1.0 / np.sqrt(comp[0] ** 2 + comp[1] ** 2 + comp[2] ** 2 + comp[3] ** 2)
    scale = np.where(comp[0] < 0, -scale, scale)
    for m in range(4):
        np.multiply(comp[m], scale, out=out[..., m])


def slerp(q0, q1, t, shortest_path, normalize, small_angle):
    """Slerp; below the half-angle ``small_angle`` normalised lerp (see ``animlib.rotations.slerp``)."""
    return blocked(_slerp_block, [q0, q1, t], [1, 1, 0], (4,), shortest_path=shortest_path,
                   normalize=normalize, small_angle=small_angle)


def _slerp_block(q0, q1, t, out, shortest_path, normalize, small_angle):
    w0, x0, y0, z0 = q0[..., 0], q0[..., 1], q0[..., 2], q0[..., 3]
    w1, x1, y1, z1 = q1[..., 0], q1[..., 1], q1[..., 2], q1[..., 3]
    dot = w0 * w1 + x0 * x1 + y0 * y1 + z0 * z1
    if normalize:
        n0 = w0 * w0 + x0 * x0 + y0 * y0 + z0 * z0
        n1 = w1 * w1 + x1 * x1 + y1 * y1 + z1 * z1
        dot = dot / np.sqrt(n0 * n1)
    if shortest_path:
        sign = np.where(dot < 0, -1.0, 1.0)
        dot = dot * sign
    else:
        sign = None
    dot = np.clip(dot, -1.0, 1.0)
    # The coefficient ratios sin(u theta)/sin(theta) hardly depend on rounding
    # errors of theta, so sqrt(1 - dot^2) is accurate enough here.
    sin2 = np.maximum(1.0 - dot * dot, 0.0)
    theta = np.arctan2(np.sqrt(sin2), dot)
    sin_theta = np.sin(theta)
    small = theta < small_angle
    antipodal = (theta > np.pi - small_angle)
    safe = np.where(small | antipodal, 1.0, sin_theta)
    c0 = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) / safe)
    c1 = np.where(small, t, np.sin(t * theta) / safe)
    if sign is not None:
        c1 = c1 * sign
    if normalize:
        c0 = c0 / np.sqrt(n0)
        c1 = c1 / np.sqrt(n1)
    if np.any(antipodal):
        # q1 = -q0 without shortest path: turn through a perpendicular quaternion
        # p = (-x0, w0, -z0, y0), q(t) = cos(pi t) q0 + sin(pi t) p
        ang = np.pi * t
        c0 = np.where(antipodal, np.cos(ang), c0)
        cp = np.where(antipodal, np.sin(ang), 0.0)
        c1 = np.where(antipodal, 0.0, c1)
        if normalize:
            c0 = np.where(antipodal, c0 / np.sqrt(n0), c0)
            cp = cp / np.sqrt(n0)
        out[..., 0] = c0 * w0 + c1 * w1 - cp * x0
        out[..., 1] = c0 * x0 + c1 * x1 + cp * w0
        out[..., 2] = c0 * y0 + c1 * y1 - cp * z0
        out[..., 3] = c0 * z0 + c1 * z1 + cp * y0
    else:
        out[..., 0] = c0 * w0 + c1 * w1
        out[..., 1] = c0 * x0 + c1 * x1
        out[..., 2] = c0 * y0 + c1 * y1
        out[..., 3] = c0 * z0 + c1 * z1
    # renormalise (removes rounding drift and the small-angle lerp's shrinkage)
    n = np.sqrt(out[..., 0] ** 2 + out[..., 1] ** 2 + out[..., 2] ** 2 + out[..., 3] ** 2)
    out /= n[..., None]
