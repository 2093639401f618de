r"""Blend shapes and face IK (混合形状, 表情动画), the end of the sheet's character chapter.

A face is a weighted sum of ``F`` scanned expressions in dense correspondence
(the sheet's lines 880-898):

.. math:: S_i = \sum_{f=1}^{F} C_f\, S_{i,f}, \quad i = 1..n, \qquad \sum_f C_f = 1

or, with the neutral face :math:`S_0` first and deltas :math:`D_f = S_f - S_0`,
:math:`S = S_0 + \sum_{f \ge 1} c_f D_f` (the delta form: the constraint is
built in, the weights of the other shapes are free). Face IK inverts it: an
animator drags ``L`` control points :math:`P_l` and the weights follow, by least
squares under the sum-to-one constraint (a KKT system), with bounds
``lo <= C_f <= hi`` and Tikhonov regularisation toward the neutral face
(`face_ik`).

`face_model` builds the course's procedural face (a mesh of a few thousand
vertices) with a dozen expression shapes by code; nothing is downloaded.

Conventions: shapes ``(F, V, 3)`` in metres with ``shapes[0]`` the neutral
face; the up axis is z, the face looks along -y (toward a viewer at -y), x is
the face's left-right axis (+x is the character's left). The chapter notebook
is ``course/12_faces.ipynb``.
"""

from __future__ import annotations

from typing import NamedTuple

import warnings

import numpy as np

from animlib._validation import check_array, check_indices, check_scalar
from animlib.errors import ConvergenceWarning

__all__ = [
    "EXPRESSIONS",
    "FaceModel",
    "face_model",
    "blend_shapes",
    "blend_shape_deltas",
    "face_ik",
    "face_ik_unbounded",
    "face_ik_objective",
]

#: The expression shapes of `face_model`, after the neutral face (index 0).
EXPRESSIONS = ("jaw_open", "smile_left", "smile_right", "frown", "brow_raise_left",
               "brow_raise_right", "brow_furrow", "blink_left", "blink_right", "cheek_puff",
               "pucker", "sneer")

_SUM_TOLERANCE = 1e-9


class FaceModel(NamedTuple):
    """A blend-shape face: names ``(F,)``, shapes ``(F, V, 3)``, triangles and landmarks.

    ``names[0] == "neutral"`` and ``shapes[0]`` is the neutral face;
    ``landmarks`` maps a feature name (``"mouth_left"``, ``"chin"``, ...) to a
    vertex index, for choosing control points.

    Attributes
    ----------
    names : tuple of str, length F
        ``"neutral"`` then the expression names.
    shapes : numpy.ndarray, shape (F, V, 3)
        Vertex positions of every shape, metres.
    faces : numpy.ndarray of int, shape (T, 3)
        Triangles shared by all shapes.
    landmarks : dict of str to int
        Feature name to vertex index.

    See Also
    --------
    face_model : the course's face.
    blend_shapes : blend its shapes.
    course/12_faces.ipynb : the faces chapter.
    """

    names: tuple
    shapes: np.ndarray
    faces: np.ndarray
    landmarks: dict


def _bump(x, z, cx, cz, sx, sz):
    return np.exp(-0.5 * (((x - cx) / sx) ** 2 + ((z - cz) / sz) ** 2))


def _smoothstep(t):
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def face_model(resolution=48):
    """The course's procedural face and its twelve expression shapes.

    The neutral face is an elliptic disc 16 cm wide and 22 cm tall, bulged into
    a half-ellipsoid toward -y, with a nose, brow ridges, eye sockets and lips
    made of Gaussian bumps. Each expression (`EXPRESSIONS`) moves the neutral
    vertices by a smooth displacement field: ``jaw_open`` (the chin and lower
    lip drop and swing back about a hinge), ``smile_*`` (a mouth corner up and
    out), ``frown``, ``brow_raise_*``, ``brow_furrow``, ``blink_*`` (the upper
    lid down over the eye), ``cheek_puff``, ``pucker`` and ``sneer``. The
    displacements are a few millimetres to 2 cm, independent of each other
    (linearly independent as vectors), so that face IK with enough control
    points has a unique answer.

    Parameters
    ----------
    resolution : int, optional
        Grid vertices along each side of the disc (>= 8).

    Returns
    -------
    FaceModel
        ``names`` ``("neutral", *EXPRESSIONS)``, ``shapes`` ``(13, V, 3)``,
        ``faces`` ``(T, 3)`` and ``landmarks``.

    Raises
    ------
    ValueError
        If ``resolution < 8``.
    TypeError
        If ``resolution`` is not an integer.

    See Also
    --------
    face_ik, blend_shapes
    course/12_faces.ipynb : the faces chapter.

    Examples
    --------
    >>> model = face_model(24)
    >>> model.shapes.shape
    (13, 576, 3)
    >>> model.names[1]
    'jaw_open'
    """
    resolution = check_scalar(resolution, "resolution", low=8, integer=True)
    u, v = np.meshgrid(np.linspace(-1, 1, resolution), np.linspace(-1, 1, resolution))
    # the square onto the disc (Shirley-Chiu-like smooth map)
    du = u * np.sqrt(1.0 - 0.5 * v ** 2)
    dv = v * np.sqrt(1.0 - 0.5 * u ** 2)
    x, z = 0.08 * du.ravel(), 0.11 * dv.ravel()
    r2 = np.clip(du.ravel() ** 2 + dv.ravel() ** 2, 0.0, 1.0)
    y = -0.07 * np.sqrt(1.0 - 0.85 * r2)
    # features of the neutral face
    y -= 0.022 * _bump(x, z, 0.0, 0.0, 0.011, 0.03)                       # nose
    y -= 0.008 * _bump(x, z, 0.0, -0.035, 0.004, 0.01)                    # philtrum
    y -= 0.006 * (_bump(x, z, 0.0, -0.048, 0.02, 0.005)
                  + _bump(x, z, 0.0, -0.058, 0.018, 0.006))               # lips
    for side in (-1.0, 1.0):
        y += 0.010 * _bump(x, z, side * 0.032, 0.028, 0.014, 0.009)        # eye sockets
        y -= 0.006 * _bump(x, z, side * 0.032, 0.052, 0.018, 0.006)        # brow ridges
    neutral = np.stack([x, y, z], axis=-1)

    deltas = np.zeros((len(EXPRESSIONS), len(x), 3))
    below = _smoothstep((-0.052 - z) / 0.03)                              # under the mouth
    jaw = EXPRESSIONS.index("jaw_open")
    deltas[jaw, :, 2] = -0.02 * below
    deltas[jaw, :, 1] = 0.008 * below
    mouth_x, mouth_z = 0.024, -0.052
    for name, side in (("smile_left", 1.0), ("smile_right", -1.0)):
        corner = _bump(x, z, side * mouth_x, mouth_z, 0.012, 0.01)
        deltas[EXPRESSIONS.index(name), :, 0] = side * 0.004 * corner
        deltas[EXPRESSIONS.index(name), :, 2] = 0.008 * corner
        deltas[EXPRESSIONS.index(name), :, 1] = 0.003 * corner
    frown = EXPRESSIONS.index("frown")
    deltas[frown, :, 2] = -0.006 * (_bump(x, z, mouth_x, mouth_z, 0.01, 0.01)
                                    + _bump(x, z, -mouth_x, mouth_z, 0.01, 0.01))
    for name, side in (("brow_raise_left", 1.0), ("brow_raise_right", -1.0)):
        deltas[EXPRESSIONS.index(name), :, 2] = 0.008 * _bump(x, z, side * 0.032, 0.055,
                                                              0.02, 0.012)
    furrow = EXPRESSIONS.index("brow_furrow")
    for side in (-1.0, 1.0):
        inner = _bump(x, z, side * 0.016, 0.05, 0.01, 0.01)
        deltas[furrow, :, 2] -= 0.005 * inner
        deltas[furrow, :, 0] -= side * 0.003 * inner
    for name, side in (("blink_left", 1.0), ("blink_right", -1.0)):
        lid = _bump(x, z, side * 0.032, 0.034, 0.012, 0.006)
        deltas[EXPRESSIONS.index(name), :, 2] = -0.01 * lid
        deltas[EXPRESSIONS.index(name), :, 1] = -0.002 * lid
    puff = EXPRESSIONS.index("cheek_puff")
    for side in (-1.0, 1.0):
        deltas[puff, :, 1] -= 0.012 * _bump(x, z, side * 0.045, -0.025, 0.018, 0.02)
    pucker = EXPRESSIONS.index("pucker")
    lips = _bump(x, z, 0.0, mouth_z, 0.02, 0.012)
    deltas[pucker, :, 1] = -0.01 * lips
    deltas[pucker, :, 0] = -0.25 * x * lips
    sneer = EXPRESSIONS.index("sneer")
    for side in (-1.0, 1.0):
        deltas[sneer, :, 2] += 0.005 * _bump(x, z, side * 0.012, -0.01, 0.008, 0.01)
    shapes = np.concatenate([neutral[None], neutral[None] + deltas])

    i, j = np.meshgrid(np.arange(resolution - 1), np.arange(resolution - 1), indexing="ij")
    a = (i * resolution + j).ravel()
    b, c, d = a + 1, a + resolution, a + resolution + 1
    faces = np.concatenate([np.stack([a, c, b], -1), np.stack([b, c, d], -1)]).astype(np.int64)

    def nearest(px, pz):
        return int(np.argmin((x - px) ** 2 + (z - pz) ** 2))

    landmarks = {
        "mouth_left": nearest(mouth_x, mouth_z), "mouth_right": nearest(-mouth_x, mouth_z),
        "lower_lip": nearest(0.0, -0.062), "chin": nearest(0.0, -0.085),
        "brow_left": nearest(0.032, 0.056), "brow_right": nearest(-0.032, 0.056),
        "brow_inner_left": nearest(0.016, 0.05), "brow_inner_right": nearest(-0.016, 0.05),
        "lid_left": nearest(0.032, 0.034), "lid_right": nearest(-0.032, 0.034),
        "cheek_left": nearest(0.045, -0.025), "cheek_right": nearest(-0.045, -0.025),
        "nose_left": nearest(0.012, -0.01), "nose_right": nearest(-0.012, -0.01),
    }
    return FaceModel(("neutral",) + EXPRESSIONS, shapes, faces, landmarks)


def _check_shapes(shapes):
    shapes = check_array(shapes, "shapes", shape=(None, None, 3))
    if shapes.shape[0] < 1 or shapes.shape[1] < 1:
        raise ValueError(f"Expected `shapes` to have shape (F, V, 3) with F, V >= 1, "
                         f"got {shapes.shape}")
    return shapes


def blend_shapes(shapes, weights):
    r"""The blended face :math:`S = \sum_f C_f S_f` with :math:`\sum_f C_f = 1`.

    .. math::

        S = \sum_{f=0}^{F-1} C_f S_f, \qquad \sum_f C_f = 1

    Parameters
    ----------
    shapes : array_like, shape (F, V, 3)
        The shapes in dense correspondence (metres).
    weights : array_like, shape (..., F)
        Blend weights ``C``, each set summing to 1 (within 1e-9); batch
        dimensions lead.

    Returns
    -------
    numpy.ndarray, shape (..., V, 3)
        The blended face :math:`S`, metres.

    Raises
    ------
    ValueError
        If a shape does not match, a value is not finite or the weights do not
        sum to 1 (the delta form, `blend_shape_deltas`, has no such constraint).

    See Also
    --------
    blend_shape_deltas, face_ik
    course/12_faces.ipynb : the faces chapter.

    Examples
    --------
    >>> S = np.array([[[0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]]])
    >>> blend_shapes(S, [0.25, 0.75])
    array([[0.75, 0.  , 0.  ]])
    """
    shapes = _check_shapes(shapes)
    weights = check_array(weights, "weights", shape=(..., shapes.shape[0]))
    sums = weights.sum(axis=-1)
    bad = np.abs(sums - 1.0) > _SUM_TOLERANCE
    if np.any(bad):
        raise ValueError(f"Expected `weights` to sum to 1 (the sheet's sum C_f = 1), got sums "
                         f"{np.atleast_1d(sums[bad])[:5]}; use blend_shape_deltas for free "
                         f"delta weights")
    return np.tensordot(weights, shapes, axes=(-1, 0))


def blend_shape_deltas(shapes, delta_weights):
    r"""The delta form :math:`S = S_0 + \sum_{f \ge 1} c_f (S_f - S_0)`.

    .. math::

        S = S_0 + \sum_{f \ge 1} c_f\, (S_f - S_0)

    Equal to `blend_shapes` with :math:`C = (1 - \sum c, c_1, \dots)`; here the
    weights ``c`` are free (any real numbers).

    Parameters
    ----------
    shapes : array_like, shape (F, V, 3)
        ``shapes[0]`` is the neutral face :math:`S_0`.
    delta_weights : array_like, shape (..., F - 1)
        Weights ``c`` of the other shapes.

    Returns
    -------
    numpy.ndarray, shape (..., V, 3)
        The blended face :math:`S`, metres.

    Raises
    ------
    ValueError
        If ``shapes`` is not ``(F, V, 3)`` with ``F, V >= 1``,
        ``delta_weights`` does not end in ``F - 1`` or a value is not finite.
    TypeError
        If an input is not numeric.

    See Also
    --------
    blend_shapes
    course/12_faces.ipynb : the faces chapter.

    Examples
    --------
    >>> S = np.array([[[0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]], [[0.0, 2.0, 0.0]]])
    >>> blend_shape_deltas(S, [0.5, 0.5])
    array([[0.5, 1. , 0. ]])
    """
    shapes = _check_shapes(shapes)
    c = check_array(delta_weights, "delta_weights", shape=(..., shapes.shape[0] - 1))
    return shapes[0] + np.tensordot(c, shapes[1:] - shapes[0], axes=(-1, 0))


def face_ik_objective(shapes, control_indices, targets, weights, regularisation=0.0):
    r"""The face-IK objective :math:`\sum_l \lVert \sum_f C_f S_{l,f} - P_l \rVert^2
    + \lambda \sum_{f \ge 1} C_f^2` of `face_ik` (m²).

    .. math::

        E(C) = \sum_l \Bigl\lVert \sum_f C_f S_{l,f} - P_l \Bigr\rVert^2 + \lambda \sum_{f \ge 1} C_f^2

    Parameters
    ----------
    shapes : array_like, shape (F, V, 3)
        Blend shapes in metres, ``shapes[0]`` the neutral face.
    control_indices : array_like of int, shape (L,)
        The controlled vertices.
    targets : array_like, shape (L, 3)
        Their target positions :math:`\mathbf P_l` (metres).
    weights : array_like, shape (..., F)
        Blend weights :math:`C` (including the neutral's).
    regularisation : float, optional
        ``λ >= 0`` in m² (as in `face_ik`).

    Returns
    -------
    numpy.ndarray, shape (...)
        The objective, square metres.

    Raises
    ------
    ValueError
        As `face_ik` for ``shapes``, ``control_indices`` and ``targets``; if
        ``weights`` does not end in ``F``, ``regularisation < 0`` or a value is
        not finite.

    See Also
    --------
    face_ik
    course/12_faces.ipynb : the faces chapter.

    Examples
    --------
    >>> S = np.array([[[0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]]])
    >>> float(face_ik_objective(S, [0], [[1.0, 0.0, 0.0]], [0.5, 0.5]))
    0.25
    """
    A, b, _ = _ik_system(shapes, control_indices, targets)
    weights = check_array(weights, "weights", shape=(..., A.shape[1]))
    regularisation = check_scalar(regularisation, "regularisation", low=0.0)
    residual = weights @ A.T - b
    return np.sum(residual ** 2, axis=-1) + regularisation * np.sum(weights[..., 1:] ** 2, axis=-1)


def _ik_system(shapes, control_indices, targets):
    shapes = _check_shapes(shapes)
    idx = check_indices(control_indices, "control_indices", shapes.shape[1], shape=(None,))
    if idx.size == 0:
        raise ValueError("Expected `control_indices` to hold at least one vertex, got none")
    targets = check_array(targets, "targets", shape=(len(idx), 3))
    A = shapes[:, idx, :].reshape(shapes.shape[0], -1).T        # (3L, F)
    return A, targets.ravel(), shapes.shape[0]


def _bounds_arrays(bounds, n):
    if bounds is None:
        return None
    if not isinstance(bounds, (tuple, list)) or len(bounds) != 2:
        raise ValueError(f"Expected `bounds` to be None or a pair (low, high), got {bounds!r}")
    low = np.broadcast_to(check_array(bounds[0], "bounds[0]", finite=False), (n,)).astype(float)
    high = np.broadcast_to(check_array(bounds[1], "bounds[1]", finite=False), (n,)).astype(float)
    if np.any(np.isnan(low)) or np.any(np.isnan(high)):
        raise ValueError("Expected `bounds` to hold numbers, got NaN")
    if np.any(low > high):
        raise ValueError(f"Expected `bounds` low <= high, got low {low} and high {high}")
    if low.sum() > 1.0 + 1e-12 or high.sum() < 1.0 - 1e-12:
        raise ValueError(f"Expected `bounds` to admit weights summing to 1, got sum(low) = "
                         f"{low.sum():g} and sum(high) = {high.sum():g}")
    return low, high


def _kkt(G, h, free, fixed_values):
    """Minimise 1/2 x'Gx - h'x with sum(x) = 1 and x[~free] = fixed_values, by the KKT system."""
    n = len(h)
    x = np.zeros(n)
    x[~free] = fixed_values
    k = int(free.sum())
    if k == 0:
        return x
    K = np.zeros((k + 1, k + 1))
    K[:k, :k] = G[np.ix_(free, free)]
    K[:k, k] = K[k, :k] = 1.0
    rhs = np.append(h[free] - G[np.ix_(free, ~free)] @ x[~free], 1.0 - x[~free].sum())
    solution = np.linalg.lstsq(K, rhs, rcond=None)[0]
    x[free] = solution[:k]
    return x


def face_ik(shapes, control_indices, targets, bounds=(0.0, 1.0), regularisation=0.0):
    r"""Face IK: blend weights that put ``L`` control vertices at ``L`` targets.

    The sheet's least-squares problem, with bounds and Tikhonov regularisation
    toward the neutral face ``shapes[0]``:

    .. math:: \min_C \sum_{l=1}^{L} \Bigl\lVert \sum_{f=1}^{F} C_f S_{l,f} - \mathbf P_l
              \Bigr\rVert^2 + \lambda \sum_{f \ge 1} C_f^2
              \quad\text{s.t.}\quad \sum_f C_f = 1,\quad lo \le C_f \le hi

    Without bounds this is the KKT system (``A`` stacks the control vertices of
    each shape as a column, ``R = diag(0, 1, ..., 1)``):

    .. math:: \begin{pmatrix} 2(A^\top A + \lambda R) & \mathbf 1 \\ \mathbf 1^\top & 0
              \end{pmatrix} \begin{pmatrix} C \\ \mu \end{pmatrix} =
              \begin{pmatrix} 2 A^\top \mathbf P \\ 1 \end{pmatrix}

    With bounds it is a small convex QP, solved exactly by a primal active-set
    method (Nocedal & Wright 2006, algorithm 16.3): the KKT system above on
    the free weights, the others held at their bounds. When the
    problem is under-determined (fewer independent coordinates ``3L`` than
    ``F - 1``) and ``λ = 0``, the answer is not unique; the one returned is the
    least :math:`\sum_{f\ge1} C_f^2`, the limit ``λ → 0⁺`` (exactly without
    bounds, through a tie-breaking ``λ`` of 1e-12 relative with them).
    When the targets cannot be met, the result is the best fit in the least
    squares sense (no exception). The weights always sum to 1 and lie within
    the bounds.

    Parameters
    ----------
    shapes : array_like, shape (F, V, 3)
        Blend shapes in metres, ``shapes[0]`` the neutral face.
    control_indices : array_like of int, shape (L,)
        The controlled vertices.
    targets : array_like, shape (L, 3)
        Their target positions :math:`\mathbf P_l` (metres).
    bounds : (low, high) or None, optional
        Bounds of every weight (scalars or ``(F,)`` arrays); ``None`` for none.
        The sheet's convex blend uses ``(0, 1)``.
    regularisation : float, optional
        ``λ >= 0`` in m²: larger values keep the face nearer the neutral one
        and make the weights a continuous function of the targets.

    Returns
    -------
    numpy.ndarray, shape (F,)
        Weights ``C`` summing to 1.

    Raises
    ------
    ValueError
        If a shape does not match, an index is out of range, a target is not
        finite (NaN control points), ``regularisation < 0``, or the bounds are
        inverted or admit no weights summing to 1.

    See Also
    --------
    blend_shapes, face_ik_objective, face_model
    course/12_faces.ipynb : the faces chapter.

    Examples
    --------
    Recover the weights of a face made from known weights:

    >>> model = face_model(24)
    >>> C = np.zeros(13); C[[0, 1, 2]] = [0.5, 0.3, 0.2]
    >>> face = blend_shapes(model.shapes, C)
    >>> controls = list(model.landmarks.values())
    >>> np.round(face_ik(model.shapes, controls, face[controls]), 9)[:4] + 0.0
    array([0.5, 0.3, 0.2, 0. ])
    """
    A, b, n = _ik_system(shapes, control_indices, targets)
    regularisation = check_scalar(regularisation, "regularisation", low=0.0)
    limits = _bounds_arrays(bounds, n)
    scale = max(float(np.abs(A).max()), 1e-300)
    A, b, lam = A / scale, b / scale, regularisation / scale ** 2   # metres -> O(1)
    R = np.eye(n)
    R[0, 0] = 0.0
    G = 2.0 * (A.T @ A + lam * R)
    h = 2.0 * A.T @ b
    D = A[:, 1:] - A[:, :1]                                         # the delta form
    unique = lam > 0 or np.linalg.matrix_rank(D) == n - 1
    if unique:
        C = _kkt(G, h, np.ones(n, dtype=bool), np.zeros(0))
    else:
        c = np.linalg.lstsq(D, b - A[:, 0], rcond=None)[0]          # least sum c^2
        C = np.concatenate([[1.0 - c.sum()], c])
    if limits is None:
        return C
    low, high = limits
    inside = np.all(C >= low - 1e-12) and np.all(C <= high + 1e-12)
    if inside:
        return np.clip(C, low, high)
    return _active_set(G + (0.0 if unique else 1e-12 * max(np.trace(G), 1e-300)) * R, h,
                       low, high, C)


def _feasible_start(guess, low, high):
    """The point clip(guess + tau, low, high) summing to 1 (bisection on tau)."""
    lo, hi = -1.0 - np.abs(guess).max(), 1.0 + np.abs(guess).max()
    while np.clip(guess + lo, low, high).sum() > 1.0:
        lo *= 2.0
    while np.clip(guess + hi, low, high).sum() < 1.0:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if np.clip(guess + mid, low, high).sum() < 1.0:
            lo = mid
        else:
            hi = mid
    x = np.clip(guess + 0.5 * (lo + hi), low, high)
    free = (x > low) & (x < high)
    if free.any():
        x[free] += (1.0 - x.sum()) / free.sum()
    return x


def _active_set(G, h, low, high, guess):
    """Primal active-set method for min 1/2 x'Gx - h'x, sum x = 1, low <= x <= high.

    Nocedal & Wright (2006), algorithm 16.3, from a feasible start near
    ``guess``; each step solves the KKT system on the free weights exactly,
    so the answer is exact up to rounding. Sequential by nature (a loop over
    active-set changes, at most a few dozen for a face rig).
    """
    n = len(h)
    x = _feasible_start(guess, low, high)
    fixed = (x <= low) | (x >= high)
    for _ in range(20 * n + 50):
        target = _kkt(G, h, ~fixed, x[fixed])
        step = target - x
        if np.max(np.abs(step)) <= 1e-15 * max(1.0, np.max(np.abs(x))):
            g = G @ x - h
            at_low = fixed & (x <= low)
            at_high = fixed & ~at_low
            if (~fixed).any():
                mu = -np.mean(g[~fixed])
            else:
                lower = np.max(-g[at_low], initial=-np.inf)
                upper = np.min(-g[at_high], initial=np.inf)
                mu = 0.5 * (lower + upper) if np.isfinite(lower + upper) else \
                    (lower if np.isfinite(lower) else upper)
            violation = np.where(at_low, -(g + mu), np.where(at_high, g + mu, 0.0))
            worst = int(np.argmax(violation))
            if violation[worst] <= 1e-12 * max(1.0, np.abs(g).max()):
                return x
            fixed[worst] = False
            continue
        # the longest step along `step` that stays within the bounds
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(step < 0, (low - x) / step, np.where(step > 0, (high - x) / step,
                                                                   np.inf))
        ratio[fixed] = np.inf
        blocking = int(np.argmin(ratio))
        alpha = min(1.0, ratio[blocking])
        x = x + alpha * step
        if alpha < 1.0:
            x[blocking] = low[blocking] if step[blocking] < 0 else high[blocking]
            fixed[blocking] = True
        x[~fixed] += (1.0 - x.sum()) / max(int((~fixed).sum()), 1)
    warnings.warn(f"face_ik's active-set solver stopped after {20 * n + 50} iterations; "
                  f"the weights are its best effort", ConvergenceWarning, stacklevel=3)
    return x


def face_ik_unbounded(shapes, control_indices, targets, regularisation=0.0):
    r"""Face IK without bounds: the KKT system of the sheet's least squares, exactly.

    The same as ``face_ik(shapes, control_indices, targets, bounds=None,
    regularisation=regularisation)``:

    .. math:: \begin{pmatrix} 2(A^\top A + \lambda R) & \mathbf 1 \\ \mathbf 1^\top & 0
              \end{pmatrix} \begin{pmatrix} C \\ \mu \end{pmatrix} =
              \begin{pmatrix} 2 A^\top \mathbf P \\ 1 \end{pmatrix},
              \qquad R = \operatorname{diag}(0, 1, \dots, 1)

    Parameters
    ----------
    shapes : array_like, shape (F, V, 3)
        Blend shapes in metres, ``shapes[0]`` the neutral face.
    control_indices : array_like of int, shape (L,)
        The controlled vertices.
    targets : array_like, shape (L, 3)
        Their target positions :math:`\mathbf P_l` (metres).
    regularisation : float, optional
        ``λ >= 0`` in m² (as in `face_ik`).

    Returns
    -------
    numpy.ndarray, shape (F,)
        Weights summing to 1 (any sign).

    See Also
    --------
    face_ik
    course/12_faces.ipynb : the faces chapter.

    Examples
    --------
    >>> S = np.array([[[0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]]])
    >>> face_ik_unbounded(S, [0], [[0.25, 1.0, 0.0]])
    array([0.75, 0.25])
    """
    return face_ik(shapes, control_indices, targets, bounds=None, regularisation=regularisation)
