r"""Skinning: skeleton binding and vertex blending (骨骼绑定, 顶点混合, 蒙皮).

The review sheet's character chapter (lines 792-840) binds a skin to a skeleton
in a neutral *rest pose* (静止姿势) and moves every vertex with a weighted blend
of the bones' transforms, linear blend skinning (线性混合蒙皮):

.. math:: \mathbf u(t) = \sum_{i=0}^{n-1} \omega_i\, \mathbf B_i(t)\, \mathbf M_i^{-1}\, \mathbf P,
          \qquad \sum_i \omega_i = 1,\ \omega_i \ge 0

where :math:`\mathbf M_i` maps bone ``i``'s local frame to the world in the rest
pose and :math:`\mathbf B_i(t)` in the posed frame. Every function here takes the
products ``bone_transforms = B_i(t) M_i^{-1}`` as ``(..., B, 4, 4)`` homogeneous
matrices (build them with `skinning_transforms`), and weights ``(V, B)`` as a
dense array or a SciPy sparse matrix (CSR with at most ``k`` influences a vertex,
see `limit_influences`).

Contents: `linear_blend_skinning` (with normals), the precomputed LBS matrix of
libigl's layout (`build_lbs_matrix`, `skin_with_lbs_matrix`) for the per-frame
fast path, dual-quaternion skinning (Kavan et al. 2007,
`dual_quaternion_skinning`), which does not collapse under a twist (the candy
wrapper, `candy_wrapper_radius`), and automatic weights: bounded biharmonic
weights through libigl (`bounded_biharmonic_weights`, Jacobson et al. 2011) and
heat diffusion (`heat_weights`, Baran & Popović 2007), with `bone_handles` to
pick each bone's handle vertices and `tube_mesh` for a procedural limb.

Conventions: scalar-first unit quaternions ``(w, x, y, z)``, active rotations,
column vectors (``p' = R p + t``), metres, batch dimensions first. A dual
quaternion is stored as ``(..., 8)``: the real part ``(w, x, y, z)`` then the
dual part. The chapter notebook is ``course/12_skinning.ipynb``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from animlib._validation import check_array, check_indices, check_scalar
from animlib.rotations import check_rotation_matrix, matrix_from_quat, quat_from_matrix

__all__ = [
    "WEIGHT_SUM_TOLERANCE",
    "check_weights",
    "limit_influences",
    "rigid_transforms",
    "skinning_transforms",
    "linear_blend_skinning",
    "build_lbs_matrix",
    "skin_with_lbs_matrix",
    "dual_quat_from_transform",
    "transform_from_dual_quat",
    "dual_quaternion_skinning",
    "candy_wrapper_radius",
    "tube_mesh",
    "bone_handles",
    "bounded_biharmonic_weights",
    "heat_weights",
]

#: How far a vertex's weights may sum from 1 before `check_weights` rejects them.
WEIGHT_SUM_TOLERANCE = 1e-6
# Weights below -this are negative (a rounding error of a normalisation is not).
_NEGATIVE_TOLERANCE = 1e-12
_MAX_LISTED = 10


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------

def _listed(indices):
    indices = np.asarray(indices)
    text = ", ".join(str(int(i)) for i in indices[:_MAX_LISTED])
    more = f" and {indices.size - _MAX_LISTED} more" if indices.size > _MAX_LISTED else ""
    return f"[{text}]{more}"


def check_weights(weights, n_vertices=None, n_bones=None, *, name="weights"):
    """Check skinning weights ``(V, B)``: non-negative rows that sum to 1.

    Parameters
    ----------
    weights : array_like or scipy.sparse matrix, shape (V, B)
        Dense weights, or a sparse matrix (converted to CSR).
    n_vertices, n_bones : int, optional
        Expected ``V`` and ``B``.
    name : str, optional
        The argument's name in error messages.

    Returns
    -------
    numpy.ndarray or scipy.sparse.csr_matrix
        Float64 weights (a dense array or a CSR matrix, as given).

    Raises
    ------
    ValueError
        If the shape is wrong, a weight is not finite or negative, or a row
        does not sum to 1 within `WEIGHT_SUM_TOLERANCE`; the message names the
        offending vertex indices.

    See Also
    --------
    limit_influences
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> check_weights([[0.5, 0.5], [1.0, 0.0]]).shape
    (2, 2)
    >>> check_weights([[0.5, 0.4], [1.0, 0.0]])
    Traceback (most recent call last):
    ...
    ValueError: Expected `weights` rows to sum to 1 (within 1e-06), got sums [0.9] at vertex indices [0]
    """
    if n_vertices is not None:
        n_vertices = check_scalar(n_vertices, "n_vertices", low=0, integer=True)
    if n_bones is not None:
        n_bones = check_scalar(n_bones, "n_bones", low=0, integer=True)
    return _check_weights(weights, n_vertices, n_bones, name=name)


def _check_weights(weights, n_vertices=None, n_bones=None, *, name="weights"):
    if sp.issparse(weights):
        if weights.ndim != 2:
            raise ValueError(f"Expected `{name}` to have shape (V, B), got {weights.shape}")
        csr = weights if (sp.isspmatrix_csr(weights) and weights.dtype == np.float64) else \
            sp.csr_matrix(weights, dtype=float)
        if not csr.has_canonical_format:
            csr = csr.copy()          # never sort or merge the caller's arrays in place
            csr.sum_duplicates()
        shape = csr.shape
        data = csr.data
        if not np.all(np.isfinite(data)):
            bad = int(data.size - np.count_nonzero(np.isfinite(data)))
            raise ValueError(f"Expected `{name}` to be finite, got {bad} non-finite value(s)")
        negative = np.zeros(0, dtype=int)
        if data.size and data.min() < -_NEGATIVE_TOLERANCE:
            rows_of = np.repeat(np.arange(shape[0]), np.diff(csr.indptr))
            negative = np.unique(rows_of[data < -_NEGATIVE_TOLERANCE])
        counts = np.diff(csr.indptr)
        k = int(counts[0]) if counts.size else 0
        if k and k <= 16 and data.size == k * shape[0] and np.all(counts == k):
            sums = data[0::k].copy()              # k influences a vertex: k strided adds
            for j in range(1, k):
                sums += data[j::k]
        else:
            sums = np.zeros(shape[0])
            nonempty = counts > 0
            if data.size:
                sums[nonempty] = np.add.reduceat(data, csr.indptr[:-1][nonempty])
        result = csr
    else:
        result = check_array(weights, name, shape=(None, None))
        shape = result.shape
        negative = np.flatnonzero(np.any(result < -_NEGATIVE_TOLERANCE, axis=1))
        sums = result.sum(axis=1)
    if n_vertices is not None and shape[0] != n_vertices:
        raise ValueError(f"Expected `{name}` to have shape ({n_vertices}, B) (one row per vertex), "
                         f"got {shape}")
    if n_bones is not None and shape[1] != n_bones:
        raise ValueError(f"Expected `{name}` to have shape (V, {n_bones}) (one column per bone), "
                         f"got {shape}")
    if negative.size:
        raise ValueError(f"Expected `{name}` to be non-negative, got negative weights at vertex "
                         f"indices {_listed(negative)}")
    off = np.flatnonzero(np.abs(sums - 1.0) > WEIGHT_SUM_TOLERANCE)
    if off.size:
        shown = ", ".join(f"{s:.6g}" for s in sums[off[:_MAX_LISTED]])
        raise ValueError(f"Expected `{name}` rows to sum to 1 (within {WEIGHT_SUM_TOLERANCE:g}), "
                         f"got sums [{shown}] at vertex indices {_listed(off)}")
    return result


def _check_transforms(bone_transforms, n_bones, name="bone_transforms"):
    transforms = check_array(bone_transforms, name, shape=(..., n_bones, 4, 4))
    bottom = transforms[..., 3, :]
    if not np.allclose(bottom, [0.0, 0.0, 0.0, 1.0], atol=1e-9):
        raise ValueError(f"Expected `{name}` to be homogeneous 4x4 matrices with last row "
                         f"(0, 0, 0, 1), got {bottom.reshape(-1, 4)[0]}")
    return transforms


def _check_vertices_weights(rest_vertices, weights, bone_transforms):
    vertices = check_array(rest_vertices, "rest_vertices", shape=(None, 3))
    transforms = _check_transforms(bone_transforms, None)
    n_bones = transforms.shape[-3]
    if not (sp.issparse(weights) or np.ndim(weights) == 2):
        raise ValueError(f"Expected `weights` to have shape ({len(vertices)}, {n_bones}), "
                         f"got {np.shape(weights)}")
    weights = _check_weights(weights, len(vertices), n_bones)
    return vertices, weights, transforms


def limit_influences(weights, k=4):
    """Keep the ``k`` largest weights of each vertex, renormalised, as a CSR matrix.

    Real-time skinning stores at most ``k`` influences a vertex (usually 4).

    Parameters
    ----------
    weights : array_like or scipy.sparse matrix, shape (V, B)
        Non-negative weights; each row must have a positive sum.
    k : int, optional
        Influences kept per vertex (``1 <= k``).

    Returns
    -------
    scipy.sparse.csr_matrix, shape (V, B)
        At most ``k`` non-zeros a row, each row summing to 1.

    Raises
    ------
    ValueError
        If ``weights`` is not 2-D, holds negative or non-finite values, or a
        row sums to 0.

    See Also
    --------
    check_weights
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> limit_influences([[0.1, 0.2, 0.7]], k=2).toarray().round(4)
    array([[0.    , 0.2222, 0.7778]])
    """
    k = check_scalar(k, "k", low=1, integer=True)
    dense = weights.toarray() if sp.issparse(weights) else weights
    dense = check_array(dense, "weights", shape=(None, None))
    negative = np.flatnonzero(np.any(dense < 0, axis=1))
    if negative.size:
        raise ValueError(f"Expected `weights` to be non-negative, got negative weights at vertex "
                         f"indices {_listed(negative)}")
    n_vertices, n_bones = dense.shape
    k = min(k, n_bones)
    top = np.argpartition(-dense, k - 1, axis=1)[:, :k] if k < n_bones else \
        np.broadcast_to(np.arange(n_bones), (n_vertices, n_bones))
    top = np.sort(top, axis=1)
    kept = np.take_along_axis(dense, top, axis=1)
    sums = kept.sum(axis=1)
    empty = np.flatnonzero(sums <= 0)
    if empty.size:
        raise ValueError(f"Expected every row of `weights` to have a positive sum, got zero rows "
                         f"at vertex indices {_listed(empty)}")
    kept = kept / sums[:, None]
    matrix = sp.csr_matrix((kept.ravel(), top.ravel(), np.arange(0, n_vertices * k + 1, k)),
                           shape=(n_vertices, n_bones))
    matrix.eliminate_zeros()
    return matrix


# --------------------------------------------------------------------------
# bone transforms
# --------------------------------------------------------------------------

def _rotation_matrices(q, name):
    q = check_array(q, name, shape=(..., 4))
    if np.any(np.einsum("...i,...i->...", q, q) == 0):
        raise ValueError(f"Expected `{name}` to hold non-zero quaternions, got a zero one")
    return matrix_from_quat(q)


def _homogeneous(R, t):
    shape = np.broadcast_shapes(R.shape[:-2], t.shape[:-1])
    out = np.zeros(shape + (4, 4))
    out[..., :3, :3] = R
    out[..., :3, 3] = t
    out[..., 3, 3] = 1.0
    return out


def rigid_transforms(rotations, translations):
    r"""Homogeneous matrices ``[[R(q), t], [0, 1]]`` from quaternions and translations.

    .. math:: \mathbf T = \begin{pmatrix} R(q) & t \\ 0 & 1 \end{pmatrix}

    Parameters
    ----------
    rotations : array_like, shape (..., 4)
        Quaternions ``(w, x, y, z)`` (normalised here).
    translations : array_like, shape (..., 3)
        Translations in metres; batch dimensions broadcast.

    Returns
    -------
    numpy.ndarray, shape (..., 4, 4)
        Homogeneous rigid transforms ``[[R, t], [0, 1]]``, translation in metres.

    Raises
    ------
    ValueError
        If ``rotations`` does not end in 4 (or is zero), ``translations`` does
        not end in 3, a value is not finite or the batch shapes do not broadcast.
    TypeError
        If an input is not numeric.

    See Also
    --------
    skinning_transforms
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> rigid_transforms([1.0, 0.0, 0.0, 0.0], [1.0, 2.0, 3.0])[:3, 3]
    array([1., 2., 3.])
    """
    R = _rotation_matrices(rotations, "rotations")
    t = check_array(translations, "translations", shape=(..., 3))
    try:
        return _homogeneous(R, t)
    except ValueError as exc:
        raise ValueError(f"Expected `rotations` and `translations` to broadcast, got batch shapes "
                         f"{R.shape[:-2]} and {t.shape[:-1]}") from exc


def skinning_transforms(world_rotations, world_positions, rest_rotations, rest_positions):
    r"""The skinning matrices :math:`\mathbf B_i(t)\, \mathbf M_i^{-1}` of the sheet.

    :math:`\mathbf M_i = [R_i^0, p_i^0]` is bone ``i``'s frame in the rest pose
    (绑定姿势), :math:`\mathbf B_i(t) = [R_i(t), p_i(t)]` in the current pose:

    .. math:: \mathbf B_i \mathbf M_i^{-1} = \begin{pmatrix} R_i R_i^{0\top} &
              p_i - R_i R_i^{0\top} p_i^0 \\ 0 & 1 \end{pmatrix}

    The world rotations and positions are what forward kinematics returns
    (``animlib.skeleton.forward_kinematics``).

    Parameters
    ----------
    world_rotations : array_like, shape (..., B, 4)
        Posed world rotations, quaternions ``(w, x, y, z)``.
    world_positions : array_like, shape (..., B, 3)
        Posed world positions of the bones' origins (metres).
    rest_rotations : array_like, shape (B, 4)
        Rest-pose world rotations.
    rest_positions : array_like, shape (B, 3)
        Rest-pose world positions.

    Returns
    -------
    numpy.ndarray, shape (..., B, 4, 4)
        The skinning matrix :math:`\mathbf B_i \mathbf M_i^{-1}` of every bone.

    Raises
    ------
    ValueError
        If a shape is wrong, the rest arrays do not both have ``B`` rows, the
        posed arrays do not have ``B`` bones, a quaternion is zero or a value is
        not finite.
    TypeError
        If an input is not numeric.

    See Also
    --------
    rigid_transforms, linear_blend_skinning
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> T = skinning_transforms([[1.0, 0, 0, 0]], [[0.0, 0, 2]], [[1.0, 0, 0, 0]], [[0.0, 0, 1]])
    >>> T[0, :3, 3]  # the bone moved up by 1 m
    array([0., 0., 1.])
    """
    posed = _homogeneous(_rotation_matrices(world_rotations, "world_rotations"),
                         check_array(world_positions, "world_positions", shape=(..., 3)))
    rest = _homogeneous(_rotation_matrices(rest_rotations, "rest_rotations"),
                        check_array(rest_positions, "rest_positions", shape=(..., 3)))
    if rest.ndim != 3:
        raise ValueError(f"Expected `rest_rotations` and `rest_positions` to have shapes (B, 4) "
                         f"and (B, 3), got a batch of shape {rest.shape[:-2]}")
    if posed.shape[-3] != rest.shape[0]:
        raise ValueError(f"Expected `world_rotations` to have {rest.shape[0]} bones like the rest "
                         f"pose, got {posed.shape[-3]}")
    rest_inverse = np.zeros_like(rest)
    rotation_t = np.swapaxes(rest[:, :3, :3], -1, -2)
    rest_inverse[:, :3, :3] = rotation_t
    rest_inverse[:, :3, 3] = -np.einsum("bij,bj->bi", rotation_t, rest[:, :3, 3])
    rest_inverse[:, 3, 3] = 1.0
    return posed @ rest_inverse


# --------------------------------------------------------------------------
# linear blend skinning
# --------------------------------------------------------------------------

# Vertices per block: a block's temporaries stay in the L2 cache (about 2x faster on
# 100,000 vertices than whole-array passes, more on a busy machine).
_BLOCK = 8192


def _row_blocks(weights, data=None):
    """(start, stop, rows of `weights` start:stop) in blocks of _BLOCK vertices.

    ``data`` replaces the CSR values (the sign-fixed weights of DQS).
    """
    n_vertices = weights.shape[0]
    sparse = sp.issparse(weights)
    for start in range(0, n_vertices, _BLOCK):  # blocks of vertices, each vectorised
        stop = min(start + _BLOCK, n_vertices)
        if sparse:
            i0, i1 = weights.indptr[start], weights.indptr[stop]
            values = weights.data if data is None else data
            block = sp.csr_matrix((values[i0:i1], weights.indices[i0:i1],
                                   weights.indptr[start:stop + 1] - i0),
                                  shape=(stop - start, weights.shape[1]))
        else:
            block = weights[start:stop]
        yield start, stop, block


def _skin_normals(blended, normals):
    """Normals through the blended 3x3 matrices: ``sign(det A) cof(A) n``, normalised."""
    a0, a1, a2 = blended[..., :, 0], blended[..., :, 1], blended[..., :, 2]
    c0, c1, c2 = np.cross(a1, a2), np.cross(a2, a0), np.cross(a0, a1)
    out = normals[..., 0:1] * c0 + normals[..., 1:2] * c1 + normals[..., 2:3] * c2
    det = np.einsum("...i,...i->...", a0, c0)
    out *= np.where(det < 0, -1.0, 1.0)[..., None]
    length = np.linalg.norm(out, axis=-1, keepdims=True)
    return np.divide(out, length, out=np.zeros_like(out), where=length > 0)


def linear_blend_skinning(rest_vertices, weights, bone_transforms, rest_normals=None):
    r"""Linear blend skinning (vertex blending, 顶点混合), exactly as the sheet.

    .. math:: \mathbf u(t) = \sum_{i=0}^{n-1} \omega_i\, \mathbf B_i(t)\, \mathbf M_i^{-1}\,
              \mathbf P, \qquad \sum_i \omega_i = 1,\ \omega_i \ge 0

    evaluated as one blended matrix per vertex, :math:`\mathbf A = \sum_i
    \omega_i \mathbf B_i \mathbf M_i^{-1}` (a sparse-times-dense product over
    the bones), then :math:`\mathbf u = \mathbf A \mathbf P`. Normals move with
    the inverse transpose of the blended 3x3 part, :math:`\mathbf n' \propto
    \mathbf A_{3\times3}^{-\top}\mathbf n`, renormalised (where ``A`` is singular,
    as at the candy wrapper's collapse, the normal is undefined and returned as
    zero).

    Parameters
    ----------
    rest_vertices : array_like, shape (V, 3)
        Vertices ``P`` in the rest pose (metres).
    weights : array_like or scipy.sparse matrix, shape (V, B)
        Non-negative weights, each row summing to 1; a CSR matrix with at most
        ``k`` influences a vertex is the fast layout.
    bone_transforms : array_like, shape (..., B, 4, 4)
        ``B_i(t) M_i^{-1}`` per bone (see `skinning_transforms`); leading
        dimensions are frames.
    rest_normals : array_like, shape (V, 3), optional
        Unit normals in the rest pose; when given, the skinned normals are
        returned too.

    Returns
    -------
    vertices : numpy.ndarray, shape (..., V, 3)
        Skinned positions :math:`\sum_i \omega_{vi} T_i P_v`, metres.
    normals : numpy.ndarray, shape (..., V, 3)
        Only when ``rest_normals`` is given.

    Raises
    ------
    ValueError
        If a shape does not match, a value is not finite, a transform's last
        row is not ``(0, 0, 0, 1)``, or weights are negative or a row does not
        sum to 1 (the message names the vertex indices).

    See Also
    --------
    dual_quaternion_skinning, build_lbs_matrix, skinning_transforms
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    Two bones, the second moved up by 1 m; a vertex weighted half and half
    moves by 0.5 m:

    >>> T = np.stack([np.eye(4), np.eye(4)])
    >>> T[1, 2, 3] = 1.0
    >>> linear_blend_skinning([[1.0, 0.0, 0.0]], [[0.5, 0.5]], T)
    array([[1. , 0. , 0.5]])
    """
    vertices, weights, transforms = _check_vertices_weights(rest_vertices, weights,
                                                            bone_transforms)
    batch = transforms.shape[:-3]
    n_bones = transforms.shape[-3]
    n_vertices = len(vertices)
    per_bone = transforms[..., :3, :].reshape(-1, n_bones, 12)
    n_frames = per_bone.shape[0]
    stacked = np.ascontiguousarray(np.moveaxis(per_bone, 0, 1).reshape(n_bones, n_frames * 12))
    homogeneous = np.empty((n_vertices, 4))
    homogeneous[:, :3] = vertices
    homogeneous[:, 3] = 1.0
    if rest_normals is not None:
        normals = check_array(rest_normals, "rest_normals", shape=(n_vertices, 3))
        skinned = np.empty((n_frames, n_vertices, 3))
    out = np.empty((n_frames, n_vertices, 3))
    for start, stop, block in _row_blocks(weights):
        # the blended matrices A = sum_i w_i B_i M_i^-1 of this block: (v, N, 3, 4)
        blended = np.asarray(block @ stacked).reshape(stop - start, n_frames, 3, 4)
        out[:, start:stop] = np.einsum("vnij,vj->nvi", blended, homogeneous[start:stop])
        if rest_normals is not None:
            skinned[:, start:stop] = _skin_normals(np.moveaxis(blended[..., :3], 1, 0),
                                                   normals[start:stop])
    out = out.reshape(batch + (n_vertices, 3))
    if rest_normals is None:
        return out
    return out, skinned.reshape(out.shape)


def build_lbs_matrix(rest_vertices, weights):
    r"""The sparse LBS matrix ``M`` with ``u = M T``, libigl's ``lbs_matrix`` layout.

    .. math::

        u_v = \sum_i \omega_{vi}\, [\mathbf T_i]_{3\times 4} \begin{pmatrix} P_v \\ 1 \end{pmatrix},
        \qquad u = M T

    Row ``v`` holds :math:`\omega_{vi}\,(P_x, P_y, P_z, 1)` in columns
    ``4 i .. 4 i + 3``; ``T`` stacks the transposed top 3x4 blocks of the
    bones' matrices, ``(4 B, 3)``. Built once per binding (the expensive
    set-up), it turns each frame into one sparse product (`skin_with_lbs_matrix`).
    It equals ``igl.lbs_matrix(V, W)`` but keeps only the non-zeros.

    Parameters
    ----------
    rest_vertices : array_like, shape (V, 3)
        Rest-pose vertex positions :math:`P`, metres.
    weights : array_like or scipy.sparse matrix, shape (V, B)
        Checked with `check_weights`.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (V, 4 B)
        ``M`` with ``M @ T`` the skinned positions, one row per vertex.

    Raises
    ------
    ValueError
        If ``rest_vertices`` is not ``(V, 3)``, ``weights`` does not have ``V``
        rows, or the weights fail `check_weights` (negative, rows not summing
        to 1, not finite).
    TypeError
        If an input is not numeric.

    See Also
    --------
    skin_with_lbs_matrix, linear_blend_skinning
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> build_lbs_matrix([[1.0, 2.0, 3.0]], [[0.25, 0.75]]).toarray()
    array([[0.25, 0.5 , 0.75, 0.25, 0.75, 1.5 , 2.25, 0.75]])
    """
    vertices = check_array(rest_vertices, "rest_vertices", shape=(None, 3))
    if not (sp.issparse(weights) or np.ndim(weights) == 2):
        raise ValueError(f"Expected `weights` to have shape ({len(vertices)}, B), "
                         f"got {np.shape(weights)}")
    weights = _check_weights(weights, len(vertices))
    csr = sp.csr_matrix(weights)
    csr.eliminate_zeros()
    n_bones = csr.shape[1]
    counts = np.diff(csr.indptr)
    rows = np.repeat(np.arange(len(vertices)), counts)
    homogeneous = np.hstack([vertices, np.ones((len(vertices), 1))])
    values = (csr.data[:, None] * homogeneous[rows]).ravel()
    columns = (4 * csr.indices[:, None] + np.arange(4)).ravel()
    return sp.csr_matrix((values, columns, 4 * csr.indptr), shape=(len(vertices), 4 * n_bones))


def skin_with_lbs_matrix(lbs_matrix, bone_transforms):
    """Linear blend skinning of a precomputed `build_lbs_matrix`: ``u = M T``, per frame.

    .. math::

        u = M T, \\qquad
        u_v = \\sum_i \\omega_{vi}\\, [\\mathbf B_i \\mathbf M_i^{-1}]_{3\\times 4} \\begin{pmatrix} P_v \\\\ 1 \\end{pmatrix}

    Parameters
    ----------
    lbs_matrix : scipy.sparse matrix or array_like, shape (V, 4 B)
        From `build_lbs_matrix` (or ``igl.lbs_matrix``, dense).
    bone_transforms : array_like, shape (..., B, 4, 4)
        ``B_i(t) M_i^{-1}``.

    Returns
    -------
    numpy.ndarray, shape (..., V, 3)
        Skinned positions, metres (equal to `linear_blend_skinning`).

    Raises
    ------
    ValueError
        If ``bone_transforms`` does not have ``B = lbs_matrix.shape[1] / 4`` bones.

    See Also
    --------
    build_lbs_matrix, linear_blend_skinning
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> M = build_lbs_matrix([[1.0, 0.0, 0.0]], [[1.0]])
    >>> T = np.eye(4)[None].copy(); T[0, 0, 3] = 2.0
    >>> skin_with_lbs_matrix(M, T)
    array([[3., 0., 0.]])
    """
    if not sp.issparse(lbs_matrix):
        lbs_matrix = check_array(lbs_matrix, "lbs_matrix", shape=(None, None))
    if lbs_matrix.shape[1] % 4:
        raise ValueError(f"Expected `lbs_matrix` to have 4 B columns, got {lbs_matrix.shape}")
    n_bones = lbs_matrix.shape[1] // 4
    transforms = _check_transforms(bone_transforms, n_bones)
    batch = transforms.shape[:-3]
    # (N, B, 3, 4) -> rows 4 b + j, columns (n, i): T[n, b, i, j]
    top = transforms[..., :3, :].reshape(-1, n_bones, 3, 4)
    stacked = np.ascontiguousarray(top.transpose(1, 3, 0, 2).reshape(4 * n_bones, -1))
    out = np.asarray(lbs_matrix @ stacked).reshape(lbs_matrix.shape[0], -1, 3)
    return np.moveaxis(out, 1, 0).reshape(batch + (lbs_matrix.shape[0], 3))


# --------------------------------------------------------------------------
# dual quaternions
# --------------------------------------------------------------------------

def _qmul(p, q):
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw], axis=-1)


def dual_quat_from_transform(transforms):
    r"""Unit dual quaternions ``(..., 8)`` of rigid transforms ``(..., 4, 4)``.

    .. math:: \hat q = q_0 + \varepsilon\, q_\varepsilon, \qquad
              q_\varepsilon = \tfrac12\, [0, t]\, q_0

    with :math:`q_0` the rotation's quaternion (`quat_from_matrix`, ``w >= 0``)
    and ``t`` the translation.

    Parameters
    ----------
    transforms : array_like, shape (..., 4, 4)
        Rigid transforms (rotation part checked with `check_rotation_matrix`).

    Returns
    -------
    numpy.ndarray, shape (..., 8)
        Real part ``(w, x, y, z)`` then dual part.

    Raises
    ------
    ValueError
        If a transform is not rigid (scale or shear cannot be a dual quaternion).

    See Also
    --------
    transform_from_dual_quat, dual_quaternion_skinning
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> T = np.eye(4); T[:3, 3] = [2.0, 0.0, 0.0]
    >>> dual_quat_from_transform(T)
    array([1., 0., 0., 0., 0., 1., 0., 0.])
    """
    transforms = check_array(transforms, "transforms", shape=(..., 4, 4))
    try:
        rotation = check_rotation_matrix(transforms[..., :3, :3], name="transforms")
    except ValueError as exc:
        raise ValueError(f"Expected `transforms` to be rigid (a rotation and a translation); "
                         f"{exc}") from exc
    real = quat_from_matrix(rotation)
    pure = np.concatenate([np.zeros(real.shape[:-1] + (1,)), transforms[..., :3, 3]], axis=-1)
    return np.concatenate([real, 0.5 * _qmul(pure, real)], axis=-1)


def _dq_apply(blended, points):
    """Kavan et al. 2007, algorithm 1: divide by |real| and move the points.

    ``blended`` (..., 8) and ``points`` (..., 3) broadcast; component arithmetic
    on contiguous rows (np.cross on (..., 3) is several times slower). Returns
    the moved points (..., 3) and the unit real parts (..., 4).
    """
    c = np.array(np.moveaxis(blended, -1, 0), order="C")          # (8, ...)
    px, py, pz = np.moveaxis(points, -1, 0)
    c *= 1.0 / np.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3])
    a0, x, y, z, ae, ex, ey, ez = c
    tx = 2.0 * (y * pz - z * py)                  # t = 2 d0 x p; R p = p + a0 t + d0 x t
    ty = 2.0 * (z * px - x * pz)
    tz = 2.0 * (x * py - y * px)
    out = np.empty(np.broadcast_shapes(a0.shape, px.shape) + (3,))
    out[..., 0] = px + a0 * tx + (y * tz - z * ty) + 2.0 * (a0 * ex - ae * x + (y * ez - z * ey))
    out[..., 1] = py + a0 * ty + (z * tx - x * tz) + 2.0 * (a0 * ey - ae * y + (z * ex - x * ez))
    out[..., 2] = pz + a0 * tz + (x * ty - y * tx) + 2.0 * (a0 * ez - ae * z + (x * ey - y * ex))
    return out, np.moveaxis(c[:4], 0, -1)


def transform_from_dual_quat(dual_quats):
    r"""Homogeneous rigid transforms ``(..., 4, 4)`` of dual quaternions ``(..., 8)``.

    .. math::

        \mathbf T = \begin{pmatrix} R(a_0, d_0) & t \\ 0 & 1 \end{pmatrix}, \qquad
        t = 2\,(a_0 d_\varepsilon - a_\varepsilon d_0 + d_0 \times d_\varepsilon)

    Non-unit dual quaternions are normalised as in Kavan et al. (2007):
    divided by the norm of the real part; the translation is
    :math:`t = 2(a_0 d_\varepsilon - a_\varepsilon d_0 + d_0 \times d_\varepsilon)`.

    Parameters
    ----------
    dual_quats : array_like, shape (..., 8)
        Real part ``(w, x, y, z)`` (non-zero) then dual part.

    Returns
    -------
    numpy.ndarray, shape (..., 4, 4)
        Homogeneous rigid transforms (translation in metres).

    Raises
    ------
    ValueError
        If ``dual_quats`` does not end in 8, is not finite or has a zero real
        part.
    TypeError
        If ``dual_quats`` is not numeric.

    See Also
    --------
    dual_quat_from_transform
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> transform_from_dual_quat([1.0, 0, 0, 0, 0, 1.0, 0, 0])[:3, 3]
    array([2., 0., 0.])
    """
    dual_quats = check_array(dual_quats, "dual_quats", shape=(..., 8))
    length = np.linalg.norm(dual_quats[..., :4], axis=-1)
    if np.any(length == 0):
        raise ValueError("Expected `dual_quats` to have non-zero real parts, got a zero one")
    translation, real = _dq_apply(dual_quats, np.zeros(dual_quats.shape[:-1] + (3,)))
    return rigid_transforms(real, translation)


def _pivots(weights):
    """Each vertex's most influential bone (Kavan's pivot for the antipodality fix)."""
    if not sp.issparse(weights):
        return np.argmax(weights, axis=1), None
    n_vertices = weights.shape[0]
    counts = np.diff(weights.indptr)
    if weights.nnz and np.all(counts == counts[0]):   # k influences a vertex: a (V, k) block
        k = int(counts[0])
        data = weights.data.reshape(n_vertices, k)
        indices = weights.indices.reshape(n_vertices, k)
        pivot, largest = indices[:, 0], data[:, 0]
        for j in range(1, k):  # k columns (a handful), not vertices: faster than argmax
            larger = data[:, j] > largest
            pivot = np.where(larger, indices[:, j], pivot)
            largest = np.where(larger, data[:, j], largest)
        return pivot, np.repeat(np.arange(n_vertices), k)
    rows = np.repeat(np.arange(n_vertices), counts)
    largest = np.maximum.reduceat(weights.data, weights.indptr[:-1])  # rows are non-empty
    where = np.flatnonzero(weights.data == largest[rows])
    pivot = np.zeros(n_vertices, dtype=np.int64)
    pivot[rows[where]] = weights.indices[where]  # ties: any of the largest is correct
    return pivot, rows


def dual_quaternion_skinning(rest_vertices, weights, bone_transforms, rest_normals=None):
    r"""Dual-quaternion skinning (Kavan, Collins, Žára & O'Sullivan 2007).

    The sheet's vertex blending with dual quaternions in place of matrices:

    .. math:: \hat b = \sum_i \omega_i\, s_i\, \hat q_i, \qquad
              \hat c = \hat b / \lVert b_0 \rVert, \qquad
              \mathbf u = R(c_0)\, \mathbf P + 2\,(a_0 d_\varepsilon - a_\varepsilon d_0
              + d_0 \times d_\varepsilon)

    with :math:`\hat q_i` the dual quaternion of ``B_i M_i^{-1}``, :math:`c_0 =
    (a_0, d_0)` and :math:`c_\varepsilon = (a_\varepsilon, d_\varepsilon)`. The
    signs :math:`s_i = \operatorname{sign}(q_{i,0} \cdot q_{p,0})` put every
    influence on the hemisphere of the vertex's most influential bone ``p``
    (the double cover ``q ~ -q``; without it a blend across ±180° collapses).
    The blend of rigid motions stays rigid, so a twist does not shrink the
    skin (no candy wrapper, see `candy_wrapper_radius`). Normals rotate with
    :math:`c_0`.

    Parameters
    ----------
    rest_vertices : array_like, shape (V, 3)
        Rest-pose vertices (metres).
    weights : array_like or scipy.sparse matrix, shape (V, B)
        Non-negative weights, each row summing to 1.
    bone_transforms : array_like, shape (..., B, 4, 4)
        Rigid ``B_i(t) M_i^{-1}`` (rotation and translation only).
    rest_normals : array_like, shape (V, 3), optional
        Rest-pose normals; when given, the skinned normals are returned too.

    Returns
    -------
    vertices : numpy.ndarray, shape (..., V, 3)
        Skinned positions (blended, normalised dual quaternions applied), metres.
    normals : numpy.ndarray, shape (..., V, 3)
        Only when ``rest_normals`` is given.

    Raises
    ------
    ValueError
        As `linear_blend_skinning`, and if a transform is not rigid.

    See Also
    --------
    linear_blend_skinning, dual_quat_from_transform
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    The candy wrapper: half-and-half weights, the second bone twisted by 180°
    about z; LBS collapses the vertex onto the axis, DQS keeps its radius:

    >>> T = np.stack([np.eye(4), np.diag([-1.0, -1.0, 1.0, 1.0])])
    >>> np.round(dual_quaternion_skinning([[1.0, 0.0, 0.0]], [[0.5, 0.5]], T), 12) + 0.0
    array([[0., 1., 0.]])
    >>> np.round(linear_blend_skinning([[1.0, 0.0, 0.0]], [[0.5, 0.5]], T), 12) + 0.0
    array([[0., 0., 0.]])
    """
    vertices, weights, transforms = _check_vertices_weights(rest_vertices, weights,
                                                            bone_transforms)
    batch = transforms.shape[:-3]
    n_bones = transforms.shape[-3]
    n_vertices = len(vertices)
    dq = dual_quat_from_transform(transforms).reshape(-1, n_bones, 8)
    n_frames = dq.shape[0]
    pivot, rows = _pivots(weights)
    # sign of q_b . q_pivot for every (frame, pivot bone, bone) pair
    signs = np.where(np.einsum("nai,nbi->nab", dq[..., :4], dq[..., :4]) < 0, -1.0, 1.0)
    if sp.issparse(weights):
        flat = pivot[rows] * n_bones + weights.indices                 # (nnz,)
        data = weights.data * signs.reshape(n_frames, -1)[:, flat]     # (N, nnz)
    if rest_normals is not None:
        normals = check_array(rest_normals, "rest_normals", shape=(n_vertices, 3))
        rotated = np.empty((n_frames, n_vertices, 3))
    out = np.empty((n_frames, n_vertices, 3))
    for frame in range(n_frames):  # frames, then blocks of vertices (each vectorised)
        blocks = _row_blocks(weights, data[frame] if sp.issparse(weights) else None)
        for start, stop, block in blocks:
            if sp.issparse(weights):
                blended = block @ dq[frame]                                        # (v, 8)
            else:
                blended = (block * signs[frame][pivot[start:stop]]) @ dq[frame]
            out[frame, start:stop], real = _dq_apply(blended, vertices[start:stop])
            if rest_normals is not None:
                real8 = np.concatenate([real, np.zeros_like(real)], axis=-1)
                rotated[frame, start:stop] = _dq_apply(real8, normals[start:stop])[0]
    out = out.reshape(batch + (n_vertices, 3))
    if rest_normals is None:
        return out
    return out, rotated.reshape(out.shape)


def candy_wrapper_radius(twist, method="lbs"):
    r"""The skin radius at a joint weighted 0.5/0.5 under a twist ``θ`` (the candy wrapper).

    Two bones along one axis, the second twisted by ``θ`` about it; a skin
    vertex at radius 1 with weights 0.5/0.5 moves to

    .. math:: \text{LBS: } \tfrac12(\mathbf P + R_\theta \mathbf P), \quad
              \lvert\cdot\rvert = \lvert\cos(\theta/2)\rvert; \qquad
              \text{DQS: } R_{\theta/2}\mathbf P, \quad \lvert\cdot\rvert = 1.

    This is the closed form the tests check the two skinning functions against.

    Parameters
    ----------
    twist : array_like, shape (...)
        Twist angles ``θ`` in radians.
    method : {"lbs", "dqs"}
        Linear blend skinning or dual quaternion skinning.

    Returns
    -------
    numpy.ndarray, shape (...)
        Radii, the shape of ``twist``.

    Raises
    ------
    ValueError
        If ``twist`` is not finite or ``method`` is not ``"lbs"`` or ``"dqs"``.
    TypeError
        If ``twist`` is not numeric.

    See Also
    --------
    linear_blend_skinning, dual_quaternion_skinning
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> candy_wrapper_radius([0.0, np.pi / 2, np.pi]).round(6) + 0.0
    array([1.      , 0.707107, 0.      ])
    """
    twist = check_array(twist, "twist")
    if method == "lbs":
        return np.abs(np.cos(0.5 * twist))
    if method == "dqs":
        return np.ones_like(twist)
    raise ValueError(f"Expected `method` to be 'lbs' or 'dqs', got {method!r}")


# --------------------------------------------------------------------------
# a procedural limb and automatic weights
# --------------------------------------------------------------------------

def tube_mesh(length=2.0, radius=0.25, n_around=24, n_along=40, axis="x"):
    """A closed tube (a limb) along ``axis`` from 0 to ``length``, with flat caps.

    Parameters
    ----------
    length, radius : float, optional
        Metres.
    n_around, n_along : int, optional
        Vertices around a ring (>= 3) and rings along the tube (>= 2).
    axis : {"x", "y", "z"}, optional
        The tube's axis.

    Returns
    -------
    vertices : numpy.ndarray, shape (n_around * n_along + 2, 3)
        Rings first (ring ``j`` at ``length * j / (n_along - 1)``), then the
        two cap centres.
    faces : numpy.ndarray, shape (2 * n_around * n_along, 3)
        Triangles, counter-clockwise seen from outside (outward normals).

    Raises
    ------
    ValueError
        If ``length`` or ``radius`` is not positive, ``n_around < 3``,
        ``n_along < 2`` or ``axis`` is not ``"x"``, ``"y"`` or ``"z"``.
    TypeError
        If a count is not an integer.

    See Also
    --------
    bone_handles, bounded_biharmonic_weights
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> V, F = tube_mesh(n_around=8, n_along=5)
    >>> V.shape, F.shape
    ((42, 3), (80, 3))
    """
    length = check_scalar(length, "length", low=0.0, low_inclusive=False)
    radius = check_scalar(radius, "radius", low=0.0, low_inclusive=False)
    n_around = check_scalar(n_around, "n_around", low=3, integer=True)
    n_along = check_scalar(n_along, "n_along", low=2, integer=True)
    if axis not in ("x", "y", "z"):
        raise ValueError(f"Expected `axis` to be 'x', 'y' or 'z', got {axis!r}")
    phi = 2.0 * np.pi * np.arange(n_around) / n_around
    s = np.linspace(0.0, length, n_along)
    ring = np.stack([np.zeros_like(phi), radius * np.cos(phi), radius * np.sin(phi)], axis=-1)
    rings = np.repeat(ring[None], n_along, axis=0)
    rings[..., 0] = s[:, None]
    vertices = np.vstack([rings.reshape(-1, 3), [[0.0, 0.0, 0.0], [length, 0.0, 0.0]]])
    j, i = np.meshgrid(np.arange(n_along - 1), np.arange(n_around), indexing="ij")
    a = j * n_around + i
    b = j * n_around + (i + 1) % n_around
    c = a + n_around
    d = b + n_around
    side = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3),
                           np.stack([a, d, c], -1).reshape(-1, 3)])
    start, end = n_along * n_around, n_along * n_around + 1
    i = np.arange(n_around)
    last = (n_along - 1) * n_around
    caps = np.concatenate([
        np.stack([np.full(n_around, start), (i + 1) % n_around, i], -1),
        np.stack([np.full(n_around, end), last + i, last + (i + 1) % n_around], -1)])
    faces = np.concatenate([side, caps]).astype(np.int64)
    permutation = {"x": [0, 1, 2], "y": [2, 0, 1], "z": [1, 2, 0]}[axis]
    return vertices[:, permutation], faces


def _segment_distances(points, heads, tails):
    """Distances (P, B) from points to segments and the parameters s (unclamped)."""
    direction = tails - heads
    length2 = np.einsum("bi,bi->b", direction, direction)
    s = np.einsum("pbi,bi->pb", points[:, None, :] - heads[None], direction) / length2
    closest = heads[None] + np.clip(s, 0.0, 1.0)[..., None] * direction[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=-1), s


def _check_bones(bone_heads, bone_tails):
    heads = check_array(bone_heads, "bone_heads", shape=(None, 3))
    tails = check_array(bone_tails, "bone_tails", shape=(len(heads), 3))
    zero = np.flatnonzero(np.linalg.norm(tails - heads, axis=-1) == 0)
    if zero.size:
        raise ValueError(f"Expected bones of non-zero length, got zero-length bones "
                         f"{_listed(zero)} (`bone_heads` == `bone_tails`)")
    return heads, tails


def bone_handles(vertices, bone_heads, bone_tails, margin=0.25):
    """Each bone's handle: the vertices nearest to it, away from the joints.

    A vertex belongs to bone ``i``'s handle when bone ``i`` is its nearest bone
    and its projection onto the bone lies at least ``margin`` (a fraction of
    the bone's length) from every end that is shared with another bone (a
    joint); free ends (the root, the tips) keep everything beyond them. The
    joint regions in between are left to the weight solver.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Mesh vertex positions, metres.
    bone_heads, bone_tails : array_like, shape (B, 3)
        Bone segments (metres), non-zero length.
    margin : float, optional
        In ``[0, 0.5)``.

    Returns
    -------
    numpy.ndarray, shape (V,)
        The handle's bone per vertex, ``-1`` for free vertices.

    Raises
    ------
    ValueError
        If a shape is wrong, a bone has zero length, or a bone gets no handle
        vertex.

    See Also
    --------
    bounded_biharmonic_weights, heat_weights
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> V = np.array([[0.1, 0, 0], [0.5, 0, 0], [0.9, 0, 0], [1.5, 0, 0]])
    >>> bone_handles(V, [[0.0, 0, 0], [1.0, 0, 0]], [[1.0, 0, 0], [2.0, 0, 0]])
    array([ 0,  0, -1,  1])
    """
    points = check_array(vertices, "vertices", shape=(None, 3))
    heads, tails = _check_bones(bone_heads, bone_tails)
    margin = check_scalar(margin, "margin", low=0.0, high=0.5, high_inclusive=False)
    distance, s = _segment_distances(points, heads, tails)
    nearest = np.argmin(distance, axis=1)
    ends = np.vstack([heads, tails])
    shared = np.linalg.norm(ends[:, None] - ends[None], axis=-1) < 1e-9
    np.fill_diagonal(shared, False)
    shared = shared.any(axis=1)
    n_bones = len(heads)
    low = np.where(shared[:n_bones], margin, -np.inf)
    high = np.where(shared[n_bones:], 1.0 - margin, np.inf)
    s_nearest = s[np.arange(len(points)), nearest]
    inside = (s_nearest >= low[nearest]) & (s_nearest <= high[nearest])
    handles = np.where(inside, nearest, -1)
    empty = np.setdiff1d(np.arange(n_bones), handles)
    if empty.size:
        raise ValueError(f"Expected every bone to get handle vertices, got none for bones "
                         f"{_listed(empty)} (lower `margin` or refine the mesh)")
    return handles


def _check_mesh(vertices, faces):
    V = check_array(vertices, "vertices", shape=(None, 3))
    F = check_indices(faces, "faces", len(V), shape=(None, 3))
    return np.ascontiguousarray(V), np.ascontiguousarray(F)


def _check_handles(handles, n_vertices):
    handles = check_array(handles, "handles", shape=(n_vertices,), dtype=None, finite=False)
    if not np.issubdtype(handles.dtype, np.number) or np.issubdtype(handles.dtype, np.complexfloating):
        raise TypeError(f"Expected `handles` to hold bone indices (integers, -1 for free), "
                        f"got dtype {handles.dtype}")
    if not np.all(np.isfinite(handles)) or not np.all(np.mod(handles, 1) == 0):
        raise TypeError("Expected `handles` to hold bone indices (integers, -1 for free), "
                        "got non-integer values")
    handles = handles.astype(np.int64)
    if handles.size and handles.min() < -1:
        raise ValueError(f"Expected `handles` >= -1 (-1 for free vertices), got {handles.min()}")
    bones = np.unique(handles[handles >= 0])
    n_bones = int(handles.max()) + 1 if handles.size else 0
    missing = np.setdiff1d(np.arange(n_bones), bones)
    if n_bones == 0 or missing.size:
        raise ValueError(f"Expected `handles` to give every bone 0..B-1 at least one vertex "
                         f"(-1 for free vertices), got none for bones "
                         f"{_listed(missing) if n_bones else '(no handle at all)'}")
    return handles, n_bones


def bounded_biharmonic_weights(vertices, faces, handles, max_iterations=100):
    r"""Bounded biharmonic weights (Jacobson, Baran, Popović & Sorkine 2011) by libigl.

    .. math:: \min_{w_1..w_B} \sum_i \tfrac12 \int \lVert \Delta w_i \rVert^2 \quad
              \text{s.t. } w_i = \delta_{ij} \text{ on handle } j,\ 0 \le w_i \le 1

    solved by ``igl.bbw`` (an active-set QP on the cotangent bi-Laplacian),
    then normalised so that each row sums to 1 (libigl's
    ``normalize_row_sums``). Handle vertices keep weight 1 for their own bone.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Mesh vertex positions, metres.
    faces : array_like, shape (F, 3)
        Triangles (or the domain's elements).
    handles : array_like of int, shape (V,)
        The bone each vertex is fixed to, ``-1`` for free vertices (see
        `bone_handles`); bones are ``0 .. B-1``.
    max_iterations : int, optional
        Active-set iterations of ``igl.bbw``.

    Returns
    -------
    numpy.ndarray, shape (V, B)
        Weights in ``[0, 1]``, rows summing to 1.

    Raises
    ------
    ValueError
        If a shape or an index is wrong or a bone has no handle vertex.

    See Also
    --------
    heat_weights, bone_handles
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> V, F = tube_mesh(n_around=8, n_along=12)
    >>> handles = bone_handles(V, [[0.0, 0, 0], [1.0, 0, 0]], [[1.0, 0, 0], [2.0, 0, 0]])
    >>> W = bounded_biharmonic_weights(V, F, handles)
    >>> bool(np.allclose(W.sum(axis=1), 1.0) and W.min() >= 0)
    True
    """
    import igl

    V, F = _check_mesh(vertices, faces)
    handles, n_bones = _check_handles(handles, len(V))
    max_iterations = check_scalar(max_iterations, "max_iterations", low=1, integer=True)
    b = np.flatnonzero(handles >= 0).astype(np.int64)
    bc = np.eye(n_bones)[handles[b]]
    W = igl.bbw(V, F, b, bc, partition_unity=False, max_iter=max_iterations)
    W = np.clip(W, 0.0, 1.0)
    W /= W.sum(axis=1, keepdims=True)
    return W


def heat_weights(vertices, faces, bone_heads, bone_tails, handles=None, heat=1.0):
    r"""Heat-diffusion weights (Baran & Popović 2007, "Pinocchio").

    Each bone's weight is the equilibrium of heat diffusing over the surface
    from the bone, which heats every vertex it is nearest to:

    .. math:: -\Delta \mathbf w_i + \mathbf H \mathbf w_i = \mathbf H \mathbf p_i,
              \qquad H_{jj} = c / d(j)^2

    with :math:`\Delta = M^{-1} L` the cotangent Laplacian (``igl.cotmatrix``,
    Voronoi ``igl.massmatrix``), :math:`d(j)` the distance from vertex ``j`` to
    its nearest bone, :math:`p_i^j = 1` if bone ``i`` is nearest (ties split) and
    ``c = heat``. Solved as :math:`(-L + M H)\, \mathbf w = M H \mathbf p`, one
    sparse factorisation for all bones. Because :math:`\sum_i \mathbf p_i = 1`
    and :math:`L \mathbf 1 = 0`, the weights sum to 1 at every vertex (partition
    of unity); they are non-negative where the system is an M-matrix
    (non-obtuse triangles). Pinocchio's visibility test (a bone that a vertex
    cannot see does not heat it) is left out: it matters for characters whose
    limbs touch. Optional ``handles`` hold their vertices at weight 1 for their
    bone (a Dirichlet condition), so that the weights meet the same handle
    conditions as `bounded_biharmonic_weights`. A vertex on a bone (``d = 0``)
    takes the limit ``w = p``.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Mesh vertex positions, metres.
    faces : array_like, shape (F, 3)
        Triangles (a closed or open manifold mesh).
    bone_heads, bone_tails : array_like, shape (B, 3)
        Bone segments (metres).
    handles : array_like of int, shape (V,), optional
        Bone per vertex held fixed (``-1`` free); see `bone_handles`.
    heat : float, optional
        The constant ``c`` (Pinocchio uses 1).

    Returns
    -------
    numpy.ndarray, shape (V, B)
        Rows summing to 1.

    Raises
    ------
    ValueError
        If a shape or index is wrong or a bone has zero length.

    See Also
    --------
    bounded_biharmonic_weights, bone_handles
    course/12_skinning.ipynb : the skinning chapter.

    Examples
    --------
    >>> V, F = tube_mesh(n_around=8, n_along=12)
    >>> W = heat_weights(V, F, [[0.0, 0, 0], [1.0, 0, 0]], [[1.0, 0, 0], [2.0, 0, 0]])
    >>> bool(np.allclose(W.sum(axis=1), 1.0))
    True
    """
    import igl
    import scipy.sparse.linalg as spla

    V, F = _check_mesh(vertices, faces)
    heads, tails = _check_bones(bone_heads, bone_tails)
    heat = check_scalar(heat, "heat", low=0.0, low_inclusive=False)
    n_bones = len(heads)
    distance, _ = _segment_distances(V, heads, tails)
    nearest = distance.min(axis=1)
    p = (distance <= nearest[:, None] * (1 + 1e-12)).astype(float)
    p /= p.sum(axis=1, keepdims=True)
    if handles is None:
        fixed = np.zeros(len(V), dtype=bool)
    else:
        handles, n_handled = _check_handles(handles, len(V))
        if n_handled != n_bones:
            raise ValueError(f"Expected `handles` to name bones 0..{n_bones - 1}, got bones "
                             f"0..{n_handled - 1}")
        fixed = handles >= 0
    W = np.zeros((len(V), n_bones))
    on_bone = (nearest == 0) & ~fixed
    W[on_bone] = p[on_bone]          # the limit H -> infinity: w = p
    if fixed.any():
        W[fixed] = np.eye(n_bones)[handles[fixed]]
    fixed |= on_bone
    L = igl.cotmatrix(V, F)
    M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)
    h = np.zeros(len(V))
    h[~fixed] = heat / nearest[~fixed] ** 2
    A = (-L + M @ sp.diags(h)).tocsc()
    rhs = (M @ sp.diags(h)) @ p
    free = np.flatnonzero(~fixed)
    A_free = A[free][:, free].tocsc()
    rhs_free = rhs[free] - A[free][:, np.flatnonzero(fixed)] @ W[fixed]
    solve = spla.factorized(A_free)
    W[free] = np.column_stack([solve(rhs_free[:, i]) for i in range(n_bones)])
    return W
