"""Morphing star-shaped polyhedra through the unit sphere (星形多面体 morphing).

A closed polyhedron is star-shaped with respect to a centre ``c`` when every
ray from ``c`` meets its surface exactly once; for a consistently oriented
closed mesh this holds exactly when ``c`` lies strictly on the inner side of
every face's plane (the kernel is the intersection of those half-spaces).
Then the central projection ``x -> (x - c) / |x - c|`` maps the surface one to
one onto the unit sphere, and two genus-0 meshes get a common topology:

1. project both meshes onto the unit sphere from their kernels' centres;
2. merge the two spherical meshes (the overlay: the arrangement of both
   meshes' edges, as great-circle arcs, with their crossing points, each
   region triangulated) -- the sheet's method, :func:`merge_topologies`;
   or, simpler, take a geodesic sphere as the common mesh
   (:func:`geodesic_correspondence`);
3. map each vertex of the common mesh back onto both surfaces (ray casting
   from the centres, :func:`cast_rays`);
4. interpolate corresponding vertices, linearly or with cubic Hermite curves
   (:func:`interpolate_vertices`).

A point of the merged mesh lies on surface A at ``t = 0`` and on surface B at
``t = 1`` (to round-off), which the tests check. Loops: none over vertices or
faces; the overlay clips all candidate (face of A, face of B) pairs at once.
The chapter notebook is ``course/05_morphing_3d.ipynb``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from animlib._validation import check_array, check_indices, check_scalar

__all__ = [
    "check_closed_mesh",
    "face_plane_distances",
    "is_star_shaped",
    "check_star_shaped",
    "kernel_centre",
    "project_to_sphere",
    "cast_rays",
    "overlay_spherical_meshes",
    "StarCorrespondence",
    "merge_topologies",
    "geodesic_correspondence",
    "interpolate_vertices",
    "euler_characteristic",
]


def _check_mesh(V, F, name_v="V", name_f="F"):
    V = check_array(V, name_v, (None, 3))
    F = check_indices(F, name_f, len(V), (None, 3))
    if len(F) < 4:
        raise ValueError(f"Expected `{name_f}` to hold at least 4 triangles (a closed mesh), got {len(F)}")
    return V, F


def check_closed_mesh(V, F, *, name="F"):
    """Check that a triangle mesh is closed and consistently oriented.

    Every directed edge must occur exactly once and its reverse exactly once
    (each edge is shared by two faces that traverse it in opposite directions).

    Parameters
    ----------
    V : array_like, shape (nv, 3)
        Vertex positions, metres.
    F : array_like of int, shape (nf, 3)
        Triangles, counter-clockwise seen from outside.
    name : str, optional (keyword only)
        Name of ``F`` in error messages.

    Returns
    -------
    None
        The mesh passes; nothing is returned.

    Raises
    ------
    ValueError
        Naming an edge that is a boundary edge, shared by more than two faces
        or traversed twice in the same direction.

    See Also
    --------
    check_star_shaped : closed and star-shaped.
    euler_characteristic : the topology of a closed mesh.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import icosphere
    >>> V, F = icosphere(1)
    >>> check_closed_mesh(V, F)
    >>> check_closed_mesh(V, F[1:])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: Expected `F` to be a closed, consistently oriented mesh: the directed edge ...
    """
    V, F = _check_mesh(V, F, "V", name)
    directed = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    n = len(V)
    key = directed[:, 0] * n + directed[:, 1]
    rkey = directed[:, 1] * n + directed[:, 0]
    uniq, cnt = np.unique(key, return_counts=True)
    pos = np.searchsorted(uniq, rkey)
    pos = np.clip(pos, 0, len(uniq) - 1)
    reverse_count = np.where(uniq[pos] == rkey, cnt[pos], 0)
    own_count = cnt[np.searchsorted(uniq, key)]
    bad = np.flatnonzero((own_count != 1) | (reverse_count != 1))
    if len(bad):
        i, j = directed[bad[0]]
        raise ValueError(
            f"Expected `{name}` to be a closed, consistently oriented mesh: the directed edge "
            f"({i}, {j}) occurs {int(own_count[bad[0]])} time(s) and its reverse ({j}, {i}) "
            f"{int(reverse_count[bad[0]])} time(s) (each should occur once)"
        )


def face_plane_distances(V, F, centre):
    """Signed distance of ``centre`` to the inner side of each face plane, ``(nf,)`` (m).

    .. math::

        s_f = \\hat n_f \\cdot (v_{f,0} - c)

    is positive when ``c`` lies on the inner side of face ``f`` (faces
    counter-clockwise seen from outside). The mesh is star-shaped with respect
    to ``c`` exactly when every ``s_f > 0``.

    Parameters
    ----------
    V : array_like, shape (nv, 3)
        Vertex positions, metres.
    F : array_like of int, shape (nf, 3)
        Triangles, counter-clockwise seen from outside.
    centre : array_like, shape (3,)
        The point tested, metres.

    Returns
    -------
    numpy.ndarray, shape (nf,)
        :math:`s_f` for every face, metres.

    Raises
    ------
    ValueError
        If ``V`` is not a finite ``(nv, 3)`` or ``F`` not ``(nf, 3)`` indices
        into ``V``, ``centre`` is not a finite ``(3,)``, or a face has zero area.

    See Also
    --------
    is_star_shaped : the test built on these distances.
    kernel_centre : the point that maximises the smallest one.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import box_mesh
    >>> V, F = box_mesh()                       # the unit cube about the origin
    >>> face_plane_distances(V, F, [0.0, 0.0, 0.0]).round(12).tolist()[:3]
    [0.5, 0.5, 0.5]
    >>> round(float(face_plane_distances(V, F, [0.4, 0.0, 0.0]).min()), 12)
    0.1
    """
    V, F = _check_mesh(V, F)
    centre = check_array(centre, "centre", (3,))
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    normal = np.cross(b - a, c - a)
    length = np.linalg.norm(normal, axis=1)
    if np.any(length <= 1e-300):
        raise ValueError(f"Expected `F` to have no degenerate (zero-area) faces, got {int(np.sum(length <= 1e-300))}")
    return np.einsum("ij,ij->i", normal, a - centre) / length


def _star_tolerance(V):
    return 1e-9 * float(np.max(np.ptp(V, axis=0)))


def is_star_shaped(V, F, centre):
    """Whether the closed mesh ``(V, F)`` is strictly star-shaped with respect to ``centre``.

    Parameters
    ----------
    V : array_like, shape (nv, 3)
        Vertex positions, metres.
    F : array_like of int, shape (nf, 3)
        Triangles, counter-clockwise seen from outside.
    centre : array_like, shape (3,)
        The candidate kernel point, metres.

    Returns
    -------
    bool
        True if every :math:`s_f` exceeds a tolerance relative to the mesh size.

    Raises
    ------
    ValueError
        If ``V`` is not a finite ``(nv, 3)`` or ``F`` not ``(nf, 3)`` indices
        into ``V``, ``centre`` is not a finite ``(3,)``, or a face has zero area.

    See Also
    --------
    check_star_shaped : raise instead of returning False.
    face_plane_distances : the distances tested.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import icosphere
    >>> V, F = icosphere(1)
    >>> is_star_shaped(V, F, [0, 0, 0]), is_star_shaped(V, F, [0, 0, 2.0])
    (True, False)
    """
    V = check_array(V, "V", (None, 3))
    return bool(np.all(face_plane_distances(V, F, centre) > _star_tolerance(V)))


def check_star_shaped(V, F, centre, *, name="V"):
    """Refuse a mesh that is not closed or not star-shaped with respect to ``centre``.

    Parameters
    ----------
    V : array_like, shape (nv, 3)
        Vertex positions, metres.
    F : array_like of int, shape (nf, 3)
        Triangles, counter-clockwise seen from outside.
    centre : array_like, shape (3,)
        The kernel point, metres.
    name : str, optional (keyword only)
        Name of ``V`` in error messages.

    Returns
    -------
    None
        The mesh passes; nothing is returned.

    Raises
    ------
    ValueError
        If the mesh is not closed (see :func:`check_closed_mesh`), or if
        ``centre`` lies on or outside the plane of some faces; the message gives
        their number and the first indices.

    See Also
    --------
    is_star_shaped : the boolean test.
    check_closed_mesh : the closedness check.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import icosphere
    >>> V, F = icosphere(1)
    >>> check_star_shaped(V, F, [0, 0, 1.5])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: Expected `V` to be star-shaped with respect to the centre [0.  0.  1.5]: it lies outside the planes of 12 of 80 faces ...
    """
    V = check_array(V, name, (None, 3))
    check_closed_mesh(V, F)
    distances = face_plane_distances(V, F, centre)
    bad = np.flatnonzero(distances <= _star_tolerance(V))
    if len(bad):
        raise ValueError(
            f"Expected `{name}` to be star-shaped with respect to the centre "
            f"{np.asarray(centre, dtype=float)}: it lies outside the planes of {len(bad)} of "
            f"{len(F)} faces (first: {bad[:5].tolist()})"
        )


def kernel_centre(V, F):
    """The Chebyshev centre of the mesh's kernel: the point deepest inside every face plane.

    Solves the linear programme :math:`\\max \\rho` s.t.
    :math:`\\hat n_f \\cdot (v_{f,0} - x) \\ge \\rho` (scipy.optimize.linprog).

    Parameters
    ----------
    V : array_like, shape (nv, 3)
        Vertex positions, metres.
    F : array_like of int, shape (nf, 3)
        Triangles, counter-clockwise seen from outside.

    Returns
    -------
    centre : ndarray (3,)
        The Chebyshev centre, metres.
    depth : float
        ``rho`` (m), > 0 for a star-shaped mesh.

    Raises
    ------
    ValueError
        If the kernel is empty (the mesh is not star-shaped from any point).

    See Also
    --------
    face_plane_distances : the constraints of the programme.
    scipy.optimize.linprog : the solver.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import icosphere
    >>> V, F = icosphere(1)
    >>> c, depth = kernel_centre(V + [1.0, 2.0, 3.0], F)
    >>> np.round(c, 9).tolist()
    [1.0, 2.0, 3.0]
    """
    from scipy.optimize import linprog

    V, F = _check_mesh(V, F)
    check_closed_mesh(V, F)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    # n.x + rho <= n.a ; maximise rho
    A = np.concatenate([normal, np.ones((len(F), 1))], axis=1)
    bound = np.einsum("ij,ij->i", normal, a)
    result = linprog([0, 0, 0, -1.0], A_ub=A, b_ub=bound, bounds=[(None, None)] * 3 + [(None, None)],
                     method="highs")
    if result.status != 0 or result.x[3] <= _star_tolerance(V):
        raise ValueError("Expected `V` to be a star-shaped mesh, got a mesh whose kernel is empty")
    return result.x[:3], float(result.x[3])


def project_to_sphere(V, centre):
    """Central projection of the vertices onto the unit sphere about ``centre``.

    .. math::

        u_i = \\frac{v_i - c}{\\lVert v_i - c \\rVert}

    Parameters
    ----------
    V : array_like, shape (nv, 3)
        Vertex positions, metres.
    centre : array_like, shape (3,)
        Projection centre, metres.

    Returns
    -------
    numpy.ndarray, shape (nv, 3)
        Unit vectors :math:`u_i`.

    Raises
    ------
    ValueError
        If a vertex coincides with the centre.

    See Also
    --------
    cast_rays : the way back from the sphere to the mesh.
    overlay_spherical_meshes : overlay two projections.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> project_to_sphere([[2.0, 0, 0], [0, 0, 3.0]], [0, 0, 0]).tolist()
    [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    V = check_array(V, "V", (None, 3))
    centre = check_array(centre, "centre", (3,))
    d = V - centre
    length = np.linalg.norm(d, axis=1, keepdims=True)
    if np.any(length == 0):
        raise ValueError(f"Expected `V` to avoid the centre, got {int(np.sum(length == 0))} vertex(es) at it")
    return d / length


def _det3(a, b, c):
    return np.einsum("...i,...i->...", np.cross(a, b), c)


def cast_rays(V, F, centre, directions, *, check=True):
    """Where rays from ``centre`` along ``directions`` meet a star-shaped mesh.

    For the face ``(A, B, C)`` the ray crosses (relative to ``c``: ``A' = A - c``
    etc.), the barycentric coordinates of the hit point are proportional to
    :math:`(\\det(d, B', C'), \\det(A', d, C'), \\det(A', B', d))`.

    Parameters
    ----------
    V, F : mesh, star-shaped with respect to ``centre``
        Vertices ``(nv, 3)`` in metres and triangles ``(nf, 3)``.
    centre : array_like (3,)
        The rays' origin, metres.
    directions : array_like (n, 3)
        Non-zero directions (need not be unit).
    check : bool
        Check star-shapedness first.

    Returns
    -------
    points : ndarray (n, 3)
        The hit points on the surface.
    faces : ndarray (n,)
        The face hit by each ray.
    barycentric : ndarray (n, 3)
        Barycentric coordinates of the hit points in their faces.

    Raises
    ------
    ValueError
        If ``V`` is not a finite ``(nv, 3)`` or ``F`` not ``(nf, 3)`` indices
        into ``V``, ``centre`` is not a finite ``(3,)``,
        ``directions`` not ``(n, 3)`` or has a zero row, or (with ``check``)
        the mesh is not closed and star-shaped with respect to ``centre``.

    See Also
    --------
    project_to_sphere : the opposite direction.
    merge_topologies : maps merged vertices back with it.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import icosphere
    >>> V, F = icosphere(2)
    >>> p, f, w = cast_rays(2 * V, F, [0, 0, 0], V[:5])
    >>> bool(np.allclose(p, 2 * V[:5]))
    True
    """
    V, F = _check_mesh(V, F)
    centre = check_array(centre, "centre", (3,))
    directions = check_array(directions, "directions", (None, 3))
    if check:
        check_star_shaped(V, F, centre)
    U = project_to_sphere(V, centre)
    d = directions / np.maximum(np.linalg.norm(directions, axis=1, keepdims=True), 1e-300)
    if np.any(np.linalg.norm(directions, axis=1) == 0):
        raise ValueError("Expected `directions` to be non-zero")
    faces = _locate(U, F, d)
    A, B, C = (V[F[faces, k]] - centre for k in range(3))
    w = np.stack([_det3(d, B, C), _det3(A, d, C), _det3(A, B, d)], axis=1)
    w /= w.sum(axis=1, keepdims=True)
    points = centre + w[:, :1] * A + w[:, 1:2] * B + w[:, 2:] * C
    return points, faces, w


def _locate(U, F, d, k=24):
    """Index of the spherical triangle of ``(U, F)`` containing each unit direction ``d``."""
    a, b, c = U[F[:, 0]], U[F[:, 1]], U[F[:, 2]]
    centroid = a + b + c
    centroid /= np.linalg.norm(centroid, axis=1, keepdims=True)
    k = min(k, len(F))
    _, candidates = cKDTree(centroid).query(d, k=k)
    candidates = candidates.reshape(len(d), k)

    def score(cand, dd):  # min of the three edge determinants: >= 0 inside
        return np.minimum(np.minimum(_det3(a[cand], b[cand], dd), _det3(b[cand], c[cand], dd)),
                          _det3(c[cand], a[cand], dd))

    s = score(candidates, d[:, None, :])
    best = np.argmax(s, axis=1)
    faces = candidates[np.arange(len(d)), best]
    missing = np.flatnonzero(s[np.arange(len(d)), best] < -1e-12)
    for start in range(0, len(missing), 64):  # rare: brute force over all faces, in chunks
        rows = missing[start:start + 64]
        all_faces = np.broadcast_to(np.arange(len(F)), (len(rows), len(F)))
        faces[rows] = np.argmax(score(all_faces, d[rows, None, :]), axis=1)
    return faces


def _clip(poly, count, normal):
    """Clip convex spherical polygons ``poly`` (P, M, 3) by the hemispheres ``normal . x >= 0``."""
    P, M, _ = poly.shape
    k = np.arange(M)
    valid = k[None, :] < count[:, None]
    nxt = (k[None, :] + 1) % np.maximum(count[:, None], 1)
    cur = poly
    following = np.take_along_axis(poly, nxt[..., None], axis=1)
    dc = np.einsum("pmi,pi->pm", cur, normal)
    dn = np.einsum("pmi,pi->pm", following, normal)
    inside_c, inside_n = dc >= 0, dn >= 0
    keep_cur = valid & inside_c
    crossing = valid & (inside_c != inside_n)
    with np.errstate(invalid="ignore", divide="ignore"):
        inter = (dn[..., None] * cur - dc[..., None] * following) / (dn - dc)[..., None]
        inter /= np.linalg.norm(inter, axis=-1, keepdims=True)
    candidates = np.stack([cur, np.where(crossing[..., None], inter, 0.0)], axis=2).reshape(P, 2 * M, 3)
    keep = np.stack([keep_cur, crossing], axis=2).reshape(P, 2 * M)
    order = np.argsort(~keep, axis=1, kind="stable")
    new = np.take_along_axis(candidates, order[..., None], axis=1)
    new_count = keep.sum(axis=1)
    width = max(int(new_count.max()) if P else 0, 1)
    return new[:, :width], new_count


def overlay_spherical_meshes(UA, FA, UB, FB, *, tolerance=1e-10):
    """Overlay of two spherical triangulations: their edges' arrangement, re-triangulated.

    Every face of A is clipped by the three great-circle half-spaces of every
    face of B it may overlap (Sutherland-Hodgman on the sphere; an arc of an A
    edge crossing a B edge gives the intersection of the two great circles).
    Each non-empty region ``A_i ∩ B_j`` is a convex spherical polygon whose
    vertices are A vertices, B vertices or edge-edge crossings; it is
    triangulated as a fan. Vertices closer than ``tolerance`` are merged.

    Parameters
    ----------
    UA : array_like, shape (na, 3)
        Unit vectors: mesh A projected onto the sphere.
    FA : array_like of int, shape (ma, 3)
        Its triangles, counter-clockwise seen from outside.
    UB : array_like, shape (nb, 3)
        Unit vectors: mesh B projected onto the sphere.
    FB : array_like of int, shape (mb, 3)
        Its triangles, counter-clockwise seen from outside.
    tolerance : float, optional (keyword only)
        Merge distance on the unit sphere, ``> 0``.

    Returns
    -------
    D : ndarray (n, 3)
        Unit directions of the merged vertices.
    F : ndarray (m, 3)
        Triangles of the merged (common) mesh.
    face_a, face_b : ndarray (n,)
        A face of A and a face of B containing each merged vertex.

    Raises
    ------
    ValueError
        If ``UA`` or ``UB`` is not a finite ``(n, 3)``, ``FA`` or ``FB`` not
        ``(m, 3)`` indices into them, or ``tolerance <= 0``.
    TypeError
        If a face array does not hold integers.

    See Also
    --------
    merge_topologies : the sheet's merged topology built on it.
    project_to_sphere : the spherical meshes.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import icosphere
    >>> UA, FA = icosphere(0)
    >>> UB, FB = icosphere(1)
    >>> quarter_turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    >>> D, F, face_a, face_b = overlay_spherical_meshes(UA, FA, UB @ quarter_turn.T, FB)
    >>> len(D) - 3 * len(F) // 2 + len(F)      # a closed genus-0 mesh: V - E + F = 2
    2
    """
    UA = check_array(UA, "UA", (None, 3))
    FA = check_indices(FA, "FA", len(UA), (None, 3))
    UB = check_array(UB, "UB", (None, 3))
    FB = check_indices(FB, "FB", len(UB), (None, 3))
    tolerance = check_scalar(tolerance, "tolerance", low=0.0, low_inclusive=False)
    ta, tb = UA[FA], UB[FB]  # (m, 3, 3)
    ga = ta.sum(1)
    ga /= np.linalg.norm(ga, axis=1, keepdims=True)
    gb = tb.sum(1)
    gb /= np.linalg.norm(gb, axis=1, keepdims=True)
    ra = np.linalg.norm(ta - ga[:, None], axis=2).max(1)
    rb = np.linalg.norm(tb - gb[:, None], axis=2).max(1)
    pairs = cKDTree(ga).query_ball_tree(cKDTree(gb), r=float(ra.max() + rb.max()) + 1e-12)
    ia = np.repeat(np.arange(len(FA)), [len(p) for p in pairs])
    ib = np.fromiter((j for p in pairs for j in p), dtype=np.int64, count=len(ia))
    near = np.linalg.norm(ga[ia] - gb[ib], axis=1) <= ra[ia] + rb[ib] + 1e-12
    ia, ib = ia[near], ib[near]
    poly = ta[ia].copy()
    count = np.full(len(ia), 3)
    for e in range(3):  # the three edges of each B triangle
        normal = np.cross(tb[ib, e], tb[ib, (e + 1) % 3])
        poly, count = _clip(poly, count, normal)
        alive = count >= 3
        poly, count, ia, ib = poly[alive], count[alive], ia[alive], ib[alive]
    # merge the polygon vertices
    M = poly.shape[1]
    slots = np.arange(M)[None, :] < count[:, None]
    flat = poly[slots]
    owner = np.broadcast_to(np.arange(len(poly))[:, None], slots.shape)[slots]
    tree = cKDTree(flat)
    close = tree.query_pairs(tolerance, output_type="ndarray")
    label = np.arange(len(flat))
    if len(close):
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        graph = coo_matrix((np.ones(len(close)), (close[:, 0], close[:, 1])), shape=(len(flat), len(flat)))
        _, label = connected_components(graph, directed=False)
    unique, first, index = np.unique(label, return_index=True, return_inverse=True)
    D = flat[first]
    face_a = ia[owner[first]]
    face_b = ib[owner[first]]
    ids = np.full(slots.shape, -1)
    ids[slots] = index
    # fan triangulation (v0, vk, vk+1)
    tris = np.stack([np.broadcast_to(ids[:, :1], (len(ids), M - 2)), ids[:, 1:-1], ids[:, 2:]], axis=-1)
    valid = (np.arange(1, M - 1)[None, :] < (count[:, None] - 1))
    tris = tris[valid]
    tris = tris[(tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])]
    # drop vertices no longer used (merged slivers), renumber
    used = np.zeros(len(D), bool)
    used[tris.ravel()] = True
    renumber = np.cumsum(used) - 1
    return D[used], renumber[tris], face_a[used], face_b[used]


@dataclass(frozen=True)
class StarCorrespondence:
    """Two meshes with a common topology: vertex ``i`` of ``faces`` is ``source[i]`` on A, ``target[i]`` on B.

    Attributes
    ----------
    source : numpy.ndarray, shape (n, 3)
        The common vertices on mesh A, metres.
    target : numpy.ndarray, shape (n, 3)
        The same vertices on mesh B, metres.
    faces : numpy.ndarray of int, shape (m, 3)
        Triangles of the common mesh.
    directions : numpy.ndarray, shape (n, 3)
        Unit directions of the vertices on the sphere.

    See Also
    --------
    merge_topologies, geodesic_correspondence : the two constructors.
    interpolate_vertices : morph the corresponding vertices.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).
    """

    source: np.ndarray
    target: np.ndarray
    faces: np.ndarray
    directions: np.ndarray

    def at(self, t, method="linear", tangents=None):
        """Vertices of the in-between at ``t`` (see :func:`interpolate_vertices`)."""
        return interpolate_vertices(self.source, self.target, t, method=method, tangents=tangents)


def _tie_break_rotation(angle=1e-4):
    axis = np.array([1.0, 2.0 ** 0.5, 3.0 ** 0.5])
    axis /= np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


_TIE_BREAK = _tie_break_rotation()


def _centres(VA, FA, VB, FB, centre_a, centre_b):
    if centre_a is None:
        centre_a = kernel_centre(VA, FA)[0]
    if centre_b is None:
        centre_b = kernel_centre(VB, FB)[0]
    check_star_shaped(VA, FA, centre_a, name="VA")
    check_star_shaped(VB, FB, centre_b, name="VB")
    return np.asarray(centre_a, float), np.asarray(centre_b, float)


def _map_back(V, F, centre, D, faces):
    A, B, C = (V[F[faces, k]] - centre for k in range(3))
    w = np.stack([_det3(D, B, C), _det3(A, D, C), _det3(A, B, D)], axis=1)
    w /= w.sum(axis=1, keepdims=True)
    return centre + w[:, :1] * A + w[:, 1:2] * B + w[:, 2:] * C


def merge_topologies(VA, FA, VB, FB, *, centre_a=None, centre_b=None, tolerance=1e-10):
    """The sheet's merged topology of two star-shaped genus-0 meshes.

    Projects both meshes onto the unit sphere from their centres, overlays the
    two spherical meshes (:func:`overlay_spherical_meshes`) and maps each merged
    vertex back onto both surfaces along its ray. B's spherical mesh is turned
    by 1e-4 rad about a fixed axis before the overlay, so that two meshes with
    the same projection (B a moved or scaled copy of A) do not have coincident
    edges; the points on B are still exactly on B (their rays are turned back),
    and the correspondence moves by at most 1e-4 rad.

    Parameters
    ----------
    VA, FA, VB, FB : the two closed meshes, star-shaped with respect to their centres
        Vertices ``(n, 3)`` in metres and triangles ``(m, 3)`` of A and of B.
    centre_a, centre_b : array_like (3,), optional
        Default: the kernels' Chebyshev centres (:func:`kernel_centre`).
    tolerance : float
        Merge distance on the unit sphere, ``> 0``.

    Returns
    -------
    StarCorrespondence
        The common mesh and its vertices on A and on B.

    Raises
    ------
    ValueError
        If a mesh is not closed or not star-shaped with respect to its centre.

    See Also
    --------
    geodesic_correspondence : a quicker, approximate common mesh.
    overlay_spherical_meshes : the overlay step.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import star_blob
    >>> VA, FA = star_blob(1, rng=1)
    >>> VB, FB = star_blob(1, rng=2)
    >>> m = merge_topologies(VA, FA, VB, FB)
    >>> len(m.source) - 3 * len(m.faces) // 2 + len(m.faces)  # V - E + F
    2
    """
    VA, FA = _check_mesh(VA, FA, "VA", "FA")
    VB, FB = _check_mesh(VB, FB, "VB", "FB")
    centre_a, centre_b = _centres(VA, FA, VB, FB, centre_a, centre_b)
    # B's sphere is turned by 1e-4 rad so that meshes with identical projections (a
    # moved or scaled copy) have edges in general position; B's points stay exact
    UB = project_to_sphere(VB, centre_b) @ _TIE_BREAK.T
    D, F, face_a, face_b = overlay_spherical_meshes(
        project_to_sphere(VA, centre_a), FA, UB, FB, tolerance=tolerance)
    return StarCorrespondence(_map_back(VA, FA, centre_a, D, face_a),
                              _map_back(VB, FB, centre_b, D @ _TIE_BREAK, face_b), F, D)


def geodesic_correspondence(VA, FA, VB, FB, subdivisions=3, *, centre_a=None, centre_b=None):
    """The simple common mesh: a geodesic sphere, ray-cast onto both meshes.

    Exact on neither mesh's vertices (features between the sphere's rays are
    cut off), but quick and with a fixed resolution.

    Parameters
    ----------
    VA, FA : array_like, shapes (na, 3) and (ma, 3)
        Mesh A (metres, counter-clockwise triangles).
    VB, FB : array_like, shapes (nb, 3) and (mb, 3)
        Mesh B.
    subdivisions : int, optional
        Level of the geodesic sphere (`icosphere`): ``10 * 4**s + 2`` rays.
    centre_a, centre_b : array_like, shape (3,), optional (keyword only)
        Ray origins, metres (default: `kernel_centre` of each mesh).

    Returns
    -------
    StarCorrespondence
        The geodesic sphere's triangles and its vertices on A and on B.

    Raises
    ------
    ValueError
        If a mesh has bad shapes or indices, or is not closed and star-shaped
        with respect to its centre.

    See Also
    --------
    merge_topologies : the exact merged topology.
    animlib.morphing3d.shapes.icosphere : the common mesh.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import star_blob
    >>> VA, FA = star_blob(2, rng=1)
    >>> m = geodesic_correspondence(VA, FA, 2 * VA, FA, 2)
    >>> bool(np.allclose(m.target, 2 * m.source))
    True
    """
    from animlib.morphing3d.shapes import icosphere

    VA, FA = _check_mesh(VA, FA, "VA", "FA")
    VB, FB = _check_mesh(VB, FB, "VB", "FB")
    centre_a, centre_b = _centres(VA, FA, VB, FB, centre_a, centre_b)
    D, F = icosphere(subdivisions)
    source = cast_rays(VA, FA, centre_a, D, check=False)[0]
    target = cast_rays(VB, FB, centre_b, D, check=False)[0]
    return StarCorrespondence(source, target, F, D)


def interpolate_vertices(source, target, t, *, method="linear", tangents=None):
    """Interpolate corresponding vertices, linearly or by cubic Hermite curves.

    .. math::

        p(t) = (1 - t) p_0 + t p_1, \\qquad
        p(t) = h_{00} p_0 + h_{10} m_0 + h_{01} p_1 + h_{11} m_1,

    with :math:`h_{00} = 2t^3 - 3t^2 + 1`, :math:`h_{10} = t^3 - 2t^2 + t`,
    :math:`h_{01} = -2t^3 + 3t^2`, :math:`h_{11} = t^3 - t^2`. With the default
    zero tangents the Hermite path is the straight line traversed with slow
    in and slow out (smoothstep timing).

    Parameters
    ----------
    source, target : array_like (n, 3)
        Corresponding vertices on A and on B, metres.
    t : float
        In [0, 1].
    method : {"linear", "hermite"}
        Straight lines, or cubic Hermite curves with ``tangents``.
    tangents : tuple of two array_like (n, 3), optional
        ``(m0, m1)``, velocities at ``t = 0`` and ``t = 1`` (m per unit t).

    Returns
    -------
    ndarray (n, 3)
        The in-between vertices :math:`p(t)`, metres.

    Raises
    ------
    ValueError
        If ``source`` is not a finite ``(n, 3)``, ``target`` or a tangent not
        of its shape, ``t`` outside ``[0, 1]``, ``method`` unknown, or
        ``tangents`` given with ``method="linear"``.

    See Also
    --------
    animlib.keyframes.hermite : the same Hermite basis.
    StarCorrespondence : the corresponding vertices.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> interpolate_vertices([[0.0, 0, 0]], [[1.0, 0, 0]], 0.25, method="hermite").tolist()
    [[0.15625, 0.0, 0.0]]
    """
    source = check_array(source, "source", (None, 3))
    target = check_array(target, "target", source.shape)
    t = check_scalar(t, "t", low=0.0, high=1.0)
    if method == "linear":
        if tangents is not None:
            raise ValueError("Expected `tangents` only with method='hermite'")
        return (1.0 - t) * source + t * target
    if method != "hermite":
        raise ValueError(f"Expected `method` to be 'linear' or 'hermite', got {method!r}")
    if tangents is None:
        m0 = m1 = np.zeros_like(source)
    else:
        m0 = check_array(tangents[0], "tangents[0]", source.shape)
        m1 = check_array(tangents[1], "tangents[1]", source.shape)
    h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
    h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
    return h00 * source + h10 * m0 + h01 * target + h11 * m1


def euler_characteristic(V, F):
    """``V - E + F`` of a triangle mesh (2 for a closed genus-0 mesh, 0 for a torus).

    Parameters
    ----------
    V : array_like, shape (nv, 3)
        Vertex positions, metres.
    F : array_like of int, shape (nf, 3)
        Triangles, counter-clockwise seen from outside.

    Returns
    -------
    int
        :math:`\\chi = V - E + F` (V the vertices used by ``F``).

    Raises
    ------
    ValueError
        If ``V`` is not a finite ``(nv, 3)`` or ``F`` not ``(nf, 3)`` indices
        into ``V``.

    See Also
    --------
    check_closed_mesh : closedness.
    course/05_morphing_3d.ipynb : star-shaped correspondence (sheet chapter 5).

    Examples
    --------
    >>> from animlib.morphing3d.shapes import icosphere
    >>> euler_characteristic(*icosphere(2))
    2
    """
    V = check_array(V, "V", (None, 3))
    F = check_indices(F, "F", len(V), (None, 3))
    edges = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
    return int(len(np.unique(F)) - len(edges) + len(F))
