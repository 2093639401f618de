r"""Cage-based deformation (笼形变形 / 基于 Cage 的变形): cage coordinates in 2D and 3D.

A cage (笼子) is a coarse control mesh that encloses a detailed model.  The
sheet's four steps: (1) build the cage; (2) compute each model point's cage
coordinates :math:`w_i(x)` once; (3) edit the cage; (4) propagate the edit,

.. math:: x' = \sum_i w_i(x)\, v_i' \qquad (\text{one matrix product } W V').

Coordinates here:

* :func:`mean_value_coordinates` -- mean value coordinates (均值坐标), 2D
  polygons (Floater 2003; the signed form of Hormann & Floater 2006, valid for
  non-convex cages and points outside) and 3D triangle cages (Ju, Schaefer &
  Warren 2005);
* :func:`harmonic_coordinates` -- harmonic coordinates (Joshi et al. 2007) of
  a 2D cage, from a Laplace solve on a grid (non-negative, interior-local);
* :func:`green_coordinates` / :func:`green_deform` -- 2D Green coordinates
  (Lipman, Levin & Cohen-Or 2008), which also use the cage's edge normals and
  so preserve shape (the map is conformal in 2D);
* :func:`cage_deform` -- step (4).

All of them reproduce the points themselves for the undeformed cage and have
linear precision: an affinely moved cage moves the model by the same affine
map.  See ``course/13_deformation.ipynb``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from animlib._validation import check_array, check_scalar

from .meshes import check_mesh

__all__ = [
    "check_polygon",
    "mean_value_coordinates",
    "harmonic_coordinates",
    "green_coordinates",
    "green_deform",
    "cage_deform",
]

_EPS = 1e-12
_CHUNK_PAIRS = 16_384          # (point, cage element) pairs per block: small arrays stay in cache


def _segments_intersect(a, b, c, d):
    """Proper intersection of segments ab and cd (arrays of shape (..., 2))."""
    def orient(p, q, r):
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                       - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))
    return (orient(a, b, c) * orient(a, b, d) < 0) & (orient(c, d, a) * orient(c, d, b) < 0)


def check_polygon(cage_vertices, name="cage_vertices"):
    r"""Check a closed 2D polygon (vertices in order) and return it as a float (C, 2) array.

    Parameters
    ----------
    cage_vertices : array_like, shape (C, 2)
        Vertices of a closed polygon, in order (either orientation), metres.
    name : str, optional
        Argument name used in error messages.

    Returns
    -------
    numpy.ndarray, shape (C, 2)
        The polygon as floats.

    Raises
    ------
    ValueError
        Fewer than 3 vertices, repeated consecutive vertices, zero area, or
        two non-adjacent edges that cross (a self-intersecting cage).

    See Also
    --------
    mean_value_coordinates, harmonic_coordinates, green_coordinates : the cages it checks.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> check_polygon([[0, 0], [1, 0], [0, 1]]).shape
    (3, 2)
    >>> check_polygon([[0, 0], [2, 2], [2, 0], [0, 1]])
    Traceback (most recent call last):
        ...
    ValueError: Expected `cage_vertices` to be a simple polygon, got edges 0 and 2 crossing (a self-intersecting cage)
    """
    cage = check_array(cage_vertices, name, shape=(None, 2))
    n = len(cage)
    if n < 3:
        raise ValueError(f"Expected `{name}` to have at least 3 vertices, got {n}")
    nxt = np.roll(cage, -1, axis=0)
    length = np.linalg.norm(nxt - cage, axis=1)
    scale = max(np.ptp(cage, axis=0).max(), np.finfo(float).tiny)
    if np.any(length <= 1e-12 * scale):
        i = int(np.argmax(length <= 1e-12 * scale))
        raise ValueError(f"Expected `{name}` to have distinct consecutive vertices, got vertex {i} "
                         f"repeated (a degenerate cage)")
    area = 0.5 * np.sum(cage[:, 0] * nxt[:, 1] - nxt[:, 0] * cage[:, 1])
    if abs(area) <= 1e-12 * scale ** 2:
        raise ValueError(f"Expected `{name}` to enclose a non-zero area, got {area:.3g} (a "
                         "degenerate cage)")
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    cross = _segments_intersect(cage[i], nxt[i], cage[j], nxt[j])
    if np.any(cross):
        k = int(np.argmax(cross))
        raise ValueError(f"Expected `{name}` to be a simple polygon, got edges {int(i[k])} and "
                         f"{int(j[k])} crossing (a self-intersecting cage)")
    return cage


def _mvc_2d(points, cage):
    """Signed mean value coordinates of a closed polygon (Hormann & Floater 2006)."""
    n, C = len(points), len(cage)
    out = np.empty((n, C))
    step = max(1, _CHUNK_PAIRS // C)
    scale = np.ptp(cage, axis=0).max()
    for start in range(0, n, step):
        x = points[start:start + step]
        s = cage[None, :, :] - x[:, None, :]                    # (m, C, 2)
        r = np.linalg.norm(s, axis=2)
        s1 = np.roll(s, -1, axis=1)
        r1 = np.roll(r, -1, axis=1)
        area2 = s[..., 0] * s1[..., 1] - s[..., 1] * s1[..., 0]  # 2 A_i
        dot = np.sum(s * s1, axis=2)
        denom = r * r1 + dot
        on_edge = (np.abs(area2) <= _EPS * scale * (r + r1)) & (dot <= 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(on_edge, 0.0, area2 / np.where(on_edge, 1.0, denom))   # tan(alpha_i / 2)
            w = (np.roll(t, 1, axis=1) + t) / r
        w[~np.isfinite(w)] = 0.0
        total = w.sum(axis=1, keepdims=True)
        with np.errstate(divide="ignore", invalid="ignore"):
            block = w / total
        # points on a vertex or an edge: the boundary's own linear interpolation
        special = np.any(on_edge, axis=1) | np.any(r <= _EPS * scale, axis=1)
        if np.any(special):
            rows = np.flatnonzero(special)
            block[rows] = 0.0
            for row in rows:                                     # boundary points only
                vertex = np.flatnonzero(r[row] <= _EPS * scale)
                if len(vertex):
                    block[row, vertex[0]] = 1.0
                    continue
                e = int(np.flatnonzero(on_edge[row])[0])
                u = r[row, e] / (r[row, e] + r1[row, e])
                block[row, e] = 1.0 - u
                block[row, (e + 1) % C] = u
        out[start:start + step] = block
    return out


def _mvc_3d_robust(points, cage, faces):
    """Mean value coordinates of a closed triangle cage (Ju, Schaefer & Warren 2005), the
    paper's pseudocode with explicit unit vectors; used for points close to the cage."""
    n, C = len(points), len(cage)
    nf = len(faces)
    out = np.empty((n, C))
    rows = np.repeat(np.arange(3 * nf).reshape(nf, 3), 1, axis=0).ravel()
    gather = sp.csr_matrix((np.ones(3 * nf), (rows, faces.ravel())), shape=(3 * nf, C))
    scatter = gather.T.tocsr()
    scale = np.ptp(cage, axis=0).max()
    step = max(1, _CHUNK_PAIRS // nf)
    f0, f1, f2 = faces.T
    for start in range(0, n, step):
        x = points[start:start + step]
        m = len(x)
        diff = cage[None, :, :] - x[:, None, :]                 # (m, C, 3)
        d = np.linalg.norm(diff, axis=2)
        on_vertex = d <= _EPS * scale
        u = diff / np.where(on_vertex, 1.0, d)[..., None]
        u0, u1, u2 = u[:, f0], u[:, f1], u[:, f2]               # (m, F, 3)
        d0, d1, d2 = d[:, f0], d[:, f1], d[:, f2]
        l0 = np.linalg.norm(u1 - u2, axis=2)
        l1 = np.linalg.norm(u2 - u0, axis=2)
        l2 = np.linalg.norm(u0 - u1, axis=2)
        th0 = 2.0 * np.arcsin(np.minimum(l0 / 2.0, 1.0))
        th1 = 2.0 * np.arcsin(np.minimum(l1 / 2.0, 1.0))
        th2 = 2.0 * np.arcsin(np.minimum(l2 / 2.0, 1.0))
        h = 0.5 * (th0 + th1 + th2)
        sin0, sin1, sin2 = np.sin(th0), np.sin(th1), np.sin(th2)
        on_face = np.pi - h < 1e-9
        sinh = np.sin(h)
        with np.errstate(divide="ignore", invalid="ignore"):
            c0 = 2.0 * sinh * np.sin(h - th0) / (sin1 * sin2) - 1.0
            c1 = 2.0 * sinh * np.sin(h - th1) / (sin2 * sin0) - 1.0
            c2 = 2.0 * sinh * np.sin(h - th2) / (sin0 * sin1) - 1.0
            sign = np.sign(np.einsum("mfi,mfi->mf", u0, np.cross(u1, u2)))
            s0 = sign * np.sqrt(np.maximum(1.0 - c0 * c0, 0.0))
            s1 = sign * np.sqrt(np.maximum(1.0 - c1 * c1, 0.0))
            s2 = sign * np.sqrt(np.maximum(1.0 - c2 * c2, 0.0))
            w0 = (th0 - c1 * th2 - c2 * th1) / (d0 * sin1 * s2)
            w1 = (th1 - c2 * th0 - c0 * th2) / (d1 * sin2 * s0)
            w2 = (th2 - c0 * th1 - c1 * th0) / (d2 * sin0 * s1)
        skip = (np.abs(s0) <= 1e-9) | (np.abs(s1) <= 1e-9) | (np.abs(s2) <= 1e-9) | on_face
        w = np.stack([w0, w1, w2], axis=2)
        w[skip] = 0.0
        w[~np.isfinite(w)] = 0.0
        block = np.asarray((scatter @ w.reshape(m, 3 * nf).T).T)
        with np.errstate(divide="ignore", invalid="ignore"):
            block /= block.sum(axis=1, keepdims=True)
        # points on the cage: barycentric coordinates of their triangle (or the vertex itself)
        special = np.any(on_face, axis=1) | np.any(on_vertex, axis=1)
        for row in np.flatnonzero(special):                     # boundary points only
            block[row] = 0.0
            vertex = np.flatnonzero(on_vertex[row])
            if len(vertex):
                block[row, vertex[0]] = 1.0
                continue
            f = int(np.flatnonzero(on_face[row])[0])
            bary = np.array([sin0[row, f] * d1[row, f] * d2[row, f],
                             sin1[row, f] * d2[row, f] * d0[row, f],
                             sin2[row, f] * d0[row, f] * d1[row, f]])
            block[row, faces[f]] = bary / bary.sum()
        out[start:start + m] = block
    return out


def _mvc_3d(points, cage, faces):
    """Mean value coordinates of a closed triangle cage, vectorised over (point, triangle) pairs.

    Distances and the cosines between the unit vectors of each cage edge come
    from matrix products (|x - p|^2 = |x|^2 - 2 x.p + |p|^2), every angle is
    computed once per cage edge, and sin/cos of the angles from the chord
    length; points within 1e-4 of the cage's size from it are recomputed with
    the paper's explicit form (:func:`_mvc_3d_robust`).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return _mvc_3d_fast(points, cage, faces)


def _mvc_3d_fast(points, cage, faces):
    n, C = len(points), len(cage)
    nf = len(faces)
    e_all = np.sort(np.stack([faces[:, [1, 2, 0]], faces[:, [2, 0, 1]]], axis=2).reshape(-1, 2), axis=1)
    edges, opp = np.unique(e_all, axis=0, return_inverse=True)
    opp = opp.reshape(nf, 3)
    ea, eb = edges.T
    pa_pb = np.sum(cage[ea] * cage[eb], axis=1)
    psum = (cage[ea] + cage[eb]).T.copy()
    p2 = np.sum(cage * cage, axis=1)
    p0, p1, p2v = cage[faces[:, 0]], cage[faces[:, 1]], cage[faces[:, 2]]
    normal = np.cross(p1 - p0, p2v - p0)
    offset = np.sum(normal * p0, axis=1)
    normalT = normal.T.copy()
    cageT = cage.T.copy()
    scatter = sp.csr_matrix((np.ones(3 * nf), (faces.T.ravel(), np.arange(3 * nf))), shape=(C, 3 * nf))
    out = np.empty((n, C))
    step = max(1, _CHUNK_PAIRS // nf)
    scale = np.ptp(cage, axis=0).max()
    for start in range(0, n, step):
        x = points[start:start + step]
        m = len(x)
        x2 = np.sum(x * x, axis=1)[:, None]
        d = np.sqrt(np.maximum(x2 - 2.0 * (x @ cageT) + p2, 0.0))          # (m, C)
        with np.errstate(divide="ignore", invalid="ignore"):
            dot = (pa_pb - x @ psum + x2) / (d[:, ea] * d[:, eb])            # u_a . u_b, (m, E)
        l2 = np.maximum(2.0 - 2.0 * dot, 0.0)
        l = np.sqrt(l2)
        theta = 2.0 * np.arcsin(np.minimum(0.5 * l, 1.0))
        sine = l * np.sqrt(np.maximum(1.0 - 0.25 * l2, 0.0))
        cose = 1.0 - 0.5 * l2
        th = [np.take(theta, opp[:, k], axis=1) for k in range(3)]
        sn = [np.take(sine, opp[:, k], axis=1) for k in range(3)]
        cs = [np.take(cose, opp[:, k], axis=1) for k in range(3)]
        h = 0.5 * (th[0] + th[1] + th[2])
        sh, ch = np.sin(h), np.cos(h)
        sign = np.sign(offset - x @ normalT)
        two_sh = 2.0 * sh
        c, s = [], []
        for k in range(3):
            ck = two_sh * (sh * cs[k] - ch * sn[k]) / (sn[(k + 1) % 3] * sn[(k + 2) % 3]) - 1.0
            c.append(ck)
            s.append(sign * np.sqrt(np.maximum(1.0 - ck * ck, 0.0)))
        skip = (np.abs(s[0]) <= 1e-9) | (np.abs(s[1]) <= 1e-9) | (np.abs(s[2]) <= 1e-9) | (np.pi - h < 1e-9)
        w = np.empty((3, m, nf))
        for k in range(3):
            k1, k2 = (k + 1) % 3, (k + 2) % 3
            num = th[k] - c[k1] * th[k2] - c[k2] * th[k1]
            w[k] = num / (np.take(d, faces[:, k], axis=1) * sn[k1] * s[k2])
        w[:, skip] = 0.0
        block = (scatter @ w.transpose(0, 2, 1).reshape(3 * nf, m)).T
        with np.errstate(divide="ignore", invalid="ignore"):
            out[start:start + m] = block / block.sum(axis=1, keepdims=True)
        near = (d.min(axis=1) <= 1e-4 * scale) | np.any(np.pi - h < 1e-6, axis=1)
        near |= ~np.all(np.isfinite(out[start:start + m]), axis=1)
        if np.any(near):
            rows = start + np.flatnonzero(near)
            out[rows] = _mvc_3d_robust(points[rows], cage, faces)
    return out


def mean_value_coordinates(points, cage_vertices, cage_faces=None):
    r"""Mean value coordinates of points with respect to a cage, shape (N, C).

    2D (``cage_faces=None``), Floater (2003) in the signed form of Hormann &
    Floater (2006), with :math:`s_i = v_i - x`, :math:`r_i = |s_i|` and the
    signed angle :math:`\alpha_i` at :math:`x` between :math:`s_i, s_{i+1}`:

    .. math::

        w_i = \frac{\tan(\alpha_{i-1}/2) + \tan(\alpha_i/2)}{r_i}, \qquad
        \tan\frac{\alpha_i}2 = \frac{\det(s_i, s_{i+1})}{r_i r_{i+1} + s_i\cdot s_{i+1}},
        \qquad \lambda_i = \frac{w_i}{\sum_j w_j}.

    3D (a closed triangle cage), Ju, Schaefer & Warren (2005): per triangle,
    with unit vectors :math:`u_k`, angles :math:`\theta_k = 2\arcsin(|u_{k+1}-u_{k-1}|/2)`,
    :math:`h = \sum\theta_k/2`, :math:`c_k = 2\sin h\sin(h-\theta_k)/(\sin\theta_{k+1}\sin\theta_{k-1}) - 1`,
    :math:`s_k = \operatorname{sign}\det(u_1,u_2,u_3)\sqrt{1-c_k^2}`:

    .. math:: w_k \mathrel{+}= \frac{\theta_k - c_{k+1}\theta_{k-1} - c_{k-1}\theta_{k+1}}
              {d_k \sin\theta_{k+1}\, s_{k-1}} .

    Points on the cage get the boundary's own (linear / barycentric)
    interpolation.  Both are exact for linear functions: partition of unity
    :math:`\sum_i \lambda_i = 1` and :math:`\sum_i \lambda_i v_i = x`; they are
    defined outside the cage too (then some are negative).

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        Points to express, metres (2D with a polygon cage, 3D with a triangle cage).
    cage_vertices : array_like, shape (C, 2) or (C, 3)
        2D: a closed simple polygon, vertices in order (either orientation).
        3D: the cage's vertices.
    cage_faces : array_like of int, shape (F, 3), optional
        3D: the cage's triangles, consistently oriented, closed.

    Returns
    -------
    numpy.ndarray, shape (N, C)
        Coordinates :math:`\lambda_i(x)`: each row sums to 1 and reproduces its point.

    Raises
    ------
    ValueError
        Wrong shapes, a degenerate or self-intersecting polygon, degenerate or
        non-manifold cage triangles.

    See Also
    --------
    cage_deform, harmonic_coordinates, green_coordinates
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> mean_value_coordinates([[0.5, 0.5]], square)
    array([[0.25, 0.25, 0.25, 0.25]])
    """
    if cage_faces is None:
        cage = check_polygon(cage_vertices)
        points = check_array(points, "points", shape=(None, 2))
        return _mvc_2d(points, cage)
    cage, faces = check_mesh(cage_vertices, cage_faces, vertices_name="cage_vertices",
                             faces_name="cage_faces")
    _check_closed_oriented(faces)
    points = check_array(points, "points", shape=(None, 3))
    return _mvc_3d(points, cage, faces)


def _check_closed_oriented(faces, name="cage_faces"):
    """A 3D cage must be closed (every edge in two triangles) and consistently oriented."""
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    _, counts = np.unique(directed, axis=0, return_counts=True)
    if np.any(counts > 1):
        raise ValueError(f"Expected `{name}` to be consistently oriented, got {int((counts > 1).sum())} "
                         "edge(s) traversed twice in the same direction (flipped triangles)")
    undirected = np.sort(directed, axis=1)
    _, counts = np.unique(undirected, axis=0, return_counts=True)
    if np.any(counts != 2):
        raise ValueError(f"Expected `{name}` to be a closed cage, got {int((counts == 1).sum())} "
                         "boundary edge(s) (a hole in the cage)")


def cage_deform(coordinates, new_cage_vertices):
    r"""Step (4): propagate a cage edit, :math:`x' = W\,V'`, shape (N, d).

    .. math::

        x'_p = \sum_i W_{p i}\, v'_i, \qquad x' = W V'

    Parameters
    ----------
    coordinates : array_like, shape (N, C)
        Cage coordinates :math:`W` of the points (mean value or harmonic).
    new_cage_vertices : array_like, shape (C, d)
        The edited cage :math:`V'`, metres.

    Returns
    -------
    numpy.ndarray, shape (N, d)
        The deformed points, metres.

    Raises
    ------
    ValueError
        If ``coordinates`` is not 2-D, ``new_cage_vertices`` does not have ``C``
        rows, or a value is not finite.

    See Also
    --------
    mean_value_coordinates, harmonic_coordinates : the coordinates.
    green_deform : the Green-coordinates deformation.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> cage_deform(np.array([[0.5, 0.5]]), [[0.0, 0.0], [2.0, 4.0]])
    array([[1., 2.]])
    """
    coordinates = check_array(coordinates, "coordinates", shape=(None, None))
    new = check_array(new_cage_vertices, "new_cage_vertices", shape=(coordinates.shape[1], None))
    return coordinates @ new


def _inside_polygon(points, cage):
    """Even-odd rule: is each point inside the closed polygon? Shape (N,), vectorised over edges."""
    a, b = cage, np.roll(cage, -1, axis=0)
    px, py = points[:, 0:1], points[:, 1:2]
    straddle = (a[None, :, 1] > py) != (b[None, :, 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[None, :, 0] + (py - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (
            b[None, :, 1] - a[None, :, 1])
    return (np.count_nonzero(straddle & (px < x_cross), axis=1) % 2) == 1


def _closest_on_polygon(nodes, cage):
    """Hat-function values (n, C) of each node's closest boundary point, and the distance (n,)."""
    C = len(cage)
    a, b = cage, np.roll(cage, -1, axis=0)
    ab = b - a
    t = np.einsum("nce,ce->nc", nodes[:, None, :] - a[None], ab) / np.sum(ab * ab, axis=1)
    t = np.clip(t, 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    dist = np.linalg.norm(nodes[:, None, :] - closest, axis=2)
    edge = np.argmin(dist, axis=1)
    tt = t[np.arange(len(nodes)), edge]
    values = np.zeros((len(nodes), C))
    values[np.arange(len(nodes)), edge] = 1.0 - tt
    values[np.arange(len(nodes)), (edge + 1) % C] += tt
    return values, dist[np.arange(len(nodes)), edge]


def harmonic_coordinates(points, cage_vertices, resolution=128):
    r"""Harmonic coordinates of a 2D cage (Joshi et al. 2007), shape (N, C).

    .. math::

        \nabla^2 h_i = 0 \ \text{inside the cage}, \qquad h_i = \text{hat}_i \ \text{on the cage}, \qquad \sum_i h_i = 1

    Each :math:`h_i` solves Laplace's equation :math:`\nabla^2 h_i = 0` inside
    the cage with boundary values the piecewise-linear hat function of vertex
    :math:`i` along the cage.  Discretised on a ``resolution`` x ``resolution``
    grid over the cage's bounding box (five-point Laplacian, one sparse LU for
    all C right-hand sides; grid nodes outside the cage take the hat values at
    their closest boundary point) and interpolated bilinearly.

    Unlike mean value coordinates they are non-negative and local (a cage
    vertex does not pull points it cannot "see" through the cage).  Partition
    of unity is exact; linear precision and interpolation hold up to the grid
    spacing (O(h)).  Points outside the cage get the boundary value of their
    closest boundary point.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Points to express, metres.
    cage_vertices : array_like, shape (C, 2)
        A closed simple polygon.
    resolution : int, optional
        Grid cells along the longer side of the bounding box (>= 8).

    Returns
    -------
    numpy.ndarray, shape (N, C)
        Coordinates :math:`h_i(x) \ge 0`, each row summing to 1.

    Raises
    ------
    ValueError
        If ``points`` is not a finite ``(N, 2)``, the cage fails `check_polygon`
        or ``resolution < 8``.
    TypeError
        If ``resolution`` is not an integer.

    See Also
    --------
    mean_value_coordinates : closed-form, but not local.
    cage_deform : deform with the coordinates.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> np.round(harmonic_coordinates([[0.5, 0.5]], square, 64), 3)
    array([[0.25, 0.25, 0.25, 0.25]])
    """
    from scipy.interpolate import RegularGridInterpolator
    from scipy.sparse.linalg import splu

    cage = check_polygon(cage_vertices)
    points = check_array(points, "points", shape=(None, 2))
    resolution = check_scalar(resolution, "resolution", low=8, integer=True)
    lower, upper = cage.min(axis=0), cage.max(axis=0)
    h = np.max(upper - lower) / resolution
    lower, upper = lower - 2 * h, upper + 2 * h
    nx, ny = (np.ceil((upper - lower) / h).astype(int) + 1)
    xs, ys = lower[0] + h * np.arange(nx), lower[1] + h * np.arange(ny)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    nodes = np.stack([X.ravel(), Y.ravel()], axis=1)
    values, distance = _closest_on_polygon(nodes, cage)
    # nodes on the cage (within rounding) are boundary nodes with their exact hat values
    inside = _inside_polygon(nodes, cage) & (distance > 1e-9 * h)
    values[inside] = 0.0
    index = -np.ones(len(nodes), np.int64)
    interior = np.flatnonzero(inside)
    index[interior] = np.arange(len(interior))
    gi, gj = interior // ny, interior % ny
    rows, cols, data = [np.arange(len(interior))], [np.arange(len(interior))], [np.full(len(interior), 4.0)]
    rhs = np.zeros((len(interior), len(cage)))
    for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        neighbour = (gi + di) * ny + (gj + dj)
        inner = inside[neighbour]
        rows.append(np.flatnonzero(inner))
        cols.append(index[neighbour[inner]])
        data.append(-np.ones(int(inner.sum())))
        np.add.at(rhs, np.flatnonzero(~inner), values[neighbour[~inner]])
    A = sp.csc_matrix((np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(len(interior), len(interior)))
    if len(interior):
        values[interior] = splu(A).solve(rhs)
    grid = values.reshape(nx, ny, len(cage))
    query = np.clip(points, [xs[0], ys[0]], [xs[-1], ys[-1]])
    result = RegularGridInterpolator((xs, ys), grid)(query)
    far = ~_inside_polygon(points, cage) & np.any(points != query, axis=1)
    if np.any(far):
        result[far] = _closest_on_polygon(points[far], cage)[0]
    return result


def green_coordinates(points, cage_vertices):
    r"""2D Green coordinates (Lipman, Levin & Cohen-Or 2008): ``(phi (N, C), psi (N, C))``.

    A point inside the cage is reproduced from the cage's vertices *and* its
    edges' outward unit normals :math:`n_j`:

    .. math:: x = \sum_i \phi_i(x)\, v_i + \sum_j \psi_j(x)\, n_j ,

    and deformed by :func:`green_deform`, which scales each normal by the
    edge's stretch :math:`s_j = |e_j'|/|e_j|`.  ``psi[:, j]`` belongs to the
    edge from vertex ``j`` to ``j + 1``.  The closed forms are those of the
    paper's 2D algorithm; the result is independent of the polygon's
    orientation.  Valid strictly inside the cage.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Points strictly inside the cage, metres.
    cage_vertices : array_like, shape (C, 2)
        A closed simple polygon.

    Returns
    -------
    phi : numpy.ndarray, shape (N, C)
        Vertex coordinates :math:`\phi_i`.
    psi : numpy.ndarray, shape (N, C)
        Edge-normal coordinates :math:`\psi_j` (metres).

    Raises
    ------
    ValueError
        If ``points`` is not a finite ``(N, 2)`` or the cage fails
        `check_polygon`.

    See Also
    --------
    green_deform : deform with them.
    mean_value_coordinates : the vertex-only coordinates.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> phi, psi = green_coordinates([[0.3, 0.6]], square)
    >>> np.round(green_deform(phi, psi, square, 2.0 * square), 12)
    array([[0.6, 1.2]])
    """
    cage = check_polygon(cage_vertices)
    points = check_array(points, "points", shape=(None, 2))
    ccw = _signed_area(cage) > 0
    order = np.arange(len(cage)) if ccw else np.arange(len(cage))[::-1]
    v = cage[order]
    a = np.roll(v, -1, axis=0) - v                                # edges v_j -> v_j+1
    length = np.linalg.norm(a, axis=1)
    normal = np.stack([a[:, 1], -a[:, 0]], axis=1) / length[:, None]   # outward for CCW
    b = v[None, :, :] - points[:, None, :]                        # (N, C, 2)
    Q = np.sum(a * a, axis=1)[None, :]
    S = np.sum(b * b, axis=2)
    R = 2.0 * np.einsum("ce,nce->nc", a, b)
    BA = np.einsum("nce,ce->nc", b, length[:, None] * normal)
    SRT = np.sqrt(np.maximum(4.0 * S * Q - R * R, 0.0))
    L0 = np.log(S)
    L1 = np.log(S + Q + R)
    A0 = np.arctan(R / SRT) / SRT
    A1 = np.arctan((2.0 * Q + R) / SRT) / SRT
    A10, L10 = A1 - A0, L1 - L0
    psi = -length[None, :] / (4.0 * np.pi) * ((4.0 * S - R * R / Q) * A10 + R / (2.0 * Q) * L10
                                             + L1 - 2.0)
    # the paper's vertex terms, with the sign that gives sum(phi) = 1 for our b = v - x
    phi = np.zeros_like(psi)
    phi += np.roll(BA / (2.0 * np.pi) * (L10 / (2.0 * Q) - A10 * R / Q), 1, axis=1)    # j2 = j + 1
    phi -= BA / (2.0 * np.pi) * (L10 / (2.0 * Q) - A10 * (2.0 + R / Q))                 # j1 = j
    if not ccw:                                                   # back to the caller's order
        inverse = np.argsort(order)
        phi = phi[:, inverse]
        # edge j (order) runs v[order[j]] -> v[order[j+1]]: the caller's edge order[j+1] reversed
        psi = psi[:, np.argsort(np.roll(order, -1))]
    return phi, psi


def _signed_area(cage):
    nxt = np.roll(cage, -1, axis=0)
    return 0.5 * np.sum(cage[:, 0] * nxt[:, 1] - nxt[:, 0] * cage[:, 1])


def green_deform(phi, psi, cage_vertices, new_cage_vertices):
    r"""Deform with 2D Green coordinates: :math:`x' = \sum_i \phi_i v_i' + \sum_j \psi_j s_j n_j'`.

    .. math::

        x' = \sum_i \phi_i(x)\, v_i' + \sum_j \psi_j(x)\, s_j\, n_j', \qquad s_j = \frac{\lVert e_j'\rVert}{\lVert e_j\rVert}

    Parameters
    ----------
    phi, psi : array_like, shape (N, C)
        From :func:`green_coordinates` (for ``cage_vertices``).
    cage_vertices : array_like, shape (C, 2)
        The rest cage (for the stretch :math:`s_j`).
    new_cage_vertices : array_like, shape (C, 2)
        The edited cage, same order.

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        The deformed points :math:`x'`, metres.

    Raises
    ------
    ValueError
        If a cage fails `check_polygon` (the new cage only its shape), ``phi`` is
        not ``(N, C)``, ``psi`` not of its shape, or a value is not finite.

    See Also
    --------
    green_coordinates : the coordinates.
    cage_deform : the vertex-only deformation.
    course/13_deformation.ipynb : the deformation chapter.

    Examples
    --------
    >>> cage = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    >>> phi, psi = green_coordinates([[0.5, 1.0]], cage)
    >>> green_deform(phi, psi, cage, 2.0 * cage)       # a uniform scaling is reproduced
    array([[1., 2.]])
    """
    cage = check_polygon(cage_vertices)
    new = check_array(new_cage_vertices, "new_cage_vertices", shape=cage.shape)
    phi = check_array(phi, "phi", shape=(None, len(cage)))
    psi = check_array(psi, "psi", shape=phi.shape)
    sign = 1.0 if _signed_area(cage) > 0 else -1.0
    a0 = np.roll(cage, -1, axis=0) - cage
    a1 = np.roll(new, -1, axis=0) - new
    length0 = np.linalg.norm(a0, axis=1)
    # s_j n_j' = |a'|/|a| * rot(a')/|a'| = rot(a') / |a|  (outward for the rest orientation)
    scaled_normal = sign * np.stack([a1[:, 1], -a1[:, 0]], axis=1) / length0[:, None]
    return phi @ new + psi @ scaled_normal
