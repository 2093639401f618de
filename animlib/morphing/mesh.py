r"""Mesh-based image morphing (基于网格的图像变形).

A mesh is an ``(R + 1, C + 1, 2)`` array of control points ``P_ij`` in pixel
coordinates ``(x, y) = (column, row)``: row ``i`` of nodes, column ``j``. It
defines the surface

.. math:: P(u, v) = \sum_i \sum_j P_{ij} B_i(v) B_j(u), \qquad
          u \in [0, C],\ v \in [0, R],

with the degree-1 B-spline (hat) basis ``B_k(s) = max(0, 1 - |s - k|)``: piecewise
bilinear, so each cell is the bilinear (degree-1 Bernstein) patch of its four
corners. The sheet's four steps are :func:`mesh_morph`; step 2's per-pixel solve
of :math:`\sum\sum P_{ij} B_i B_j = \tilde P` for ``(u, v)`` is
:func:`mesh_inverse` (Newton's method from a nearest-sample start, vectorised
over pixels).
The chapter notebook is ``course/04_image_morphing.ipynb``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from animlib._validation import check_array, check_scalar

from ._images import check_image, check_same_size, pixel_grid, sample

__all__ = [
    "regular_mesh",
    "check_mesh",
    "mesh_points",
    "mesh_inverse",
    "mesh_warp",
    "mesh_morph",
]


def regular_mesh(image_shape, rows, cols):
    """A regular ``(rows + 1, cols + 1, 2)`` mesh spanning an image's pixel centres.

    Parameters
    ----------
    image_shape : tuple of int
        ``(H, W, ...)``: image height and width in pixels, both ``>= 2``.
    rows, cols : int
        Number of cells down and across, ``>= 1``.

    Returns
    -------
    numpy.ndarray, shape (rows + 1, cols + 1, 2)
        Vertex positions ``(x, y)`` in pixels, from ``(0, 0)`` to
        ``(W - 1, H - 1)``, ``y`` down.

    Raises
    ------
    TypeError
        If ``image_shape`` is not a tuple or a size is not an integer.
    ValueError
        If ``H < 2``, ``W < 2``, ``rows < 1`` or ``cols < 1``.

    See Also
    --------
    check_mesh : the mesh check.
    mesh_warp : warp an image by a mesh pair.
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> regular_mesh((5, 9), 1, 2)[..., 0]
    array([[0., 4., 8.],
           [0., 4., 8.]])
    """
    if not isinstance(image_shape, (tuple, list, np.ndarray)) or len(image_shape) < 2:
        raise TypeError(f"Expected `image_shape` to be a tuple (H, W, ...), got {image_shape!r}")
    height = check_scalar(image_shape[0], "image_shape[0]", low=2, integer=True)
    width = check_scalar(image_shape[1], "image_shape[1]", low=2, integer=True)
    rows = check_scalar(rows, "rows", low=1, integer=True)
    cols = check_scalar(cols, "cols", low=1, integer=True)
    y, x = np.meshgrid(np.linspace(0, height - 1, rows + 1), np.linspace(0, width - 1, cols + 1), indexing="ij")
    return np.stack([x, y], axis=-1)


def check_mesh(mesh, name):
    """Check an ``(R + 1, C + 1, 2)`` mesh whose cells do not fold over; return it as floats.

    A bilinear cell is one-to-one when the Jacobian determinant
    ``det[dP/du, dP/dv]`` is positive at its four corners (image orientation,
    ``y`` down, like :func:`regular_mesh`).

    Parameters
    ----------
    mesh : array_like, shape (R + 1, C + 1, 2)
        Vertex positions ``(x, y)`` in pixels.
    name : str
        Argument name used in error messages.

    Returns
    -------
    numpy.ndarray, shape (R + 1, C + 1, 2)
        ``mesh`` as a float array.

    Raises
    ------
    ValueError
        On a bad shape, a non-finite value or a folded or degenerate cell.

    See Also
    --------
    regular_mesh : a valid mesh to start from.
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> check_mesh(regular_mesh((5, 9), 2, 2), "mesh").shape
    (3, 3, 2)
    """
    mesh = check_array(mesh, name, (None, None, 2))
    if mesh.shape[0] < 2 or mesh.shape[1] < 2:
        raise ValueError(f"Expected `{name}` to have shape (R + 1, C + 1, 2) with R, C >= 1, got {mesh.shape}")
    du = np.diff(mesh, axis=1)  # (R+1, C, 2) edges along u
    dv = np.diff(mesh, axis=0)  # (R, C+1, 2) edges along v
    dets = [eu[..., 0] * ev[..., 1] - eu[..., 1] * ev[..., 0]
            for eu in (du[:-1], du[1:]) for ev in (dv[:, :-1], dv[:, 1:])]  # the four corners
    det = np.min(dets, axis=0)
    bad = np.argwhere(det <= 0)
    if bad.size:
        raise ValueError(f"Expected `{name}` to have no folded or degenerate cells, got {len(bad)}, "
                         f"the first at cell (row, col) = {tuple(int(i) for i in bad[0])}")
    return mesh


def _cell(mesh, u, v):
    rows, cols = mesh.shape[0] - 1, mesh.shape[1] - 1
    j = np.clip(np.floor(u).astype(np.int64), 0, cols - 1)
    i = np.clip(np.floor(v).astype(np.int64), 0, rows - 1)
    return i, j, u - j, v - i


def _forward(mesh, u, v):
    i, j, fu, fv = _cell(mesh, u, v)
    p00, p01, p10, p11 = mesh[i, j], mesh[i, j + 1], mesh[i + 1, j], mesh[i + 1, j + 1]
    fu, fv = fu[..., None], fv[..., None]
    point = (1 - fu) * (1 - fv) * p00 + fu * (1 - fv) * p01 + (1 - fu) * fv * p10 + fu * fv * p11
    d_u = (1 - fv) * (p01 - p00) + fv * (p11 - p10)
    d_v = (1 - fu) * (p10 - p00) + fu * (p11 - p01)
    return point, d_u, d_v


def mesh_points(mesh, uv):
    r"""Evaluate the mesh surface :math:`P(u, v) = \sum\sum P_{ij} B_i(v) B_j(u)`.

    Parameters
    ----------
    mesh : array_like, shape (R + 1, C + 1, 2)
        Mesh vertex positions ``(x, y)`` in pixels, no folded cells (see `check_mesh`).
    uv : array_like, shape (..., 2)
        Parameters ``(u, v)`` with ``u`` in ``[0, C]`` (columns), ``v`` in ``[0, R]`` (rows).

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        Points :math:`P(u, v)` in pixels.

    Raises
    ------
    ValueError
        On bad shapes, a folded mesh or parameters outside the mesh's domain.

    See Also
    --------
    mesh_inverse : the inverse map.
    regular_mesh : the identity mesh.
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> mesh = regular_mesh((11, 21), 2, 2)
    >>> mesh_points(mesh, [[1.5, 0.5]])
    array([[15. ,  2.5]])
    """
    mesh = check_mesh(mesh, "mesh")
    uv = check_array(uv, "uv", (..., 2))
    rows, cols = mesh.shape[0] - 1, mesh.shape[1] - 1
    if np.any(uv[..., 0] < 0) or np.any(uv[..., 0] > cols) or np.any(uv[..., 1] < 0) or np.any(uv[..., 1] > rows):
        raise ValueError(f"Expected `uv` in [0, {cols}] x [0, {rows}], got values outside")
    return _forward(mesh, uv[..., 0], uv[..., 1])[0]


def mesh_inverse(mesh, points, *, tol=1e-9, max_iter=20, samples_per_cell=6):
    r"""Solve :math:`\sum_i\sum_j P_{ij} B_i(v) B_j(u) = \tilde P` for ``(u, v)``, for every point.

    Start from the parameters of the nearest of ``samples_per_cell^2`` forward
    samples per cell (``scipy.spatial.cKDTree``), then Newton's method on the
    piecewise bilinear map, clamped to the domain, vectorised over points.

    Parameters
    ----------
    mesh : array_like, shape (R + 1, C + 1, 2)
        Mesh vertex positions ``(x, y)`` in pixels, no folded cells (see `check_mesh`).
    points : array_like, shape (N, 2)
        ``(x, y)`` pixel coordinates ``P~``.
    tol : float, optional
        Residual (pixels) below which a point counts as solved.
    max_iter : int, optional
        Newton iterations at most, ``>= 1``.
    samples_per_cell : int, optional
        Forward samples per cell side for the starting guesses, ``>= 1``.

    Returns
    -------
    uv : numpy.ndarray, shape (N, 2)
        The parameters (clamped to the domain for points outside the mesh).
    inside : numpy.ndarray of bool, shape (N,)
        True where the residual is below ``tol`` (the point lies on the mesh).

    Raises
    ------
    ValueError
        On bad shapes or a folded mesh.

    See Also
    --------
    mesh_points, mesh_warp
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> mesh = regular_mesh((11, 21), 2, 2)
    >>> mesh[1, 1] += [2.0, 1.0]
    >>> uv, inside = mesh_inverse(mesh, [[12.0, 6.0]])
    >>> bool(inside[0]), np.allclose(mesh_points(mesh, uv), [[12.0, 6.0]])
    (True, True)
    """
    mesh = check_mesh(mesh, "mesh")
    points = check_array(points, "points", (None, 2))
    tol = check_scalar(tol, "tol", low=0.0, low_inclusive=False)
    max_iter = check_scalar(max_iter, "max_iter", low=1, integer=True)
    samples_per_cell = check_scalar(samples_per_cell, "samples_per_cell", low=1, integer=True)
    return _inverse(mesh, points, tol, max_iter, samples_per_cell)


def _inverse(mesh, points, tol=1e-9, max_iter=20, samples_per_cell=6):
    rows, cols = mesh.shape[0] - 1, mesh.shape[1] - 1
    su = np.linspace(0, cols, cols * samples_per_cell + 1)
    sv = np.linspace(0, rows, rows * samples_per_cell + 1)
    grid_u, grid_v = np.meshgrid(su, sv)
    samples = _forward(mesh, grid_u.ravel(), grid_v.ravel())[0]
    _, nearest = cKDTree(samples).query(points)
    u, v = grid_u.ravel()[nearest], grid_v.ravel()[nearest]
    for _ in range(max_iter):
        point, d_u, d_v = _forward(mesh, u, v)
        r = point - points
        det = d_u[:, 0] * d_v[:, 1] - d_u[:, 1] * d_v[:, 0]
        step_u = (d_v[:, 1] * r[:, 0] - d_v[:, 0] * r[:, 1]) / det
        step_v = (-d_u[:, 1] * r[:, 0] + d_u[:, 0] * r[:, 1]) / det
        u = np.clip(u - step_u, 0.0, cols)
        v = np.clip(v - step_v, 0.0, rows)
    residual = np.linalg.norm(_forward(mesh, u, v)[0] - points, axis=1)
    return np.stack([u, v], axis=1), residual < tol


def mesh_warp(image, mesh_from, mesh_to, *, cval=0.0):
    r"""Warp an image by the map the meshes define: content at ``mesh_from`` moves to ``mesh_to``.

    The sheet's step 2: for each output pixel :math:`\tilde P`, solve
    :math:`\sum\sum P^{to}_{ij} B_i(v) B_j(u) = \tilde P` for :math:`(\tilde u, \tilde v)`
    (:func:`mesh_inverse`), and give it the colour of the input at
    :math:`P^{from}(\tilde u, \tilde v)`, bilinearly interpolated. Pixels outside
    ``mesh_to`` get ``cval``.

    Parameters
    ----------
    image : array_like, shape (H, W) or (H, W, C)
        The image to warp.
    mesh_from, mesh_to : array_like, shape (R + 1, C + 1, 2)
        Meshes with the same node count, ``(x, y)`` pixel coordinates.
    cval : float, optional
        Colour of output pixels that no cell covers.

    Returns
    -------
    numpy.ndarray, shape of ``image``, float
        The warped image (bilinear sampling).

    Raises
    ------
    ValueError
        On a malformed image, meshes of different shapes or a folded mesh.

    See Also
    --------
    mesh_morph
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> image = np.arange(20.0).reshape(4, 5)
    >>> mesh = regular_mesh(image.shape, 2, 2)
    >>> np.allclose(mesh_warp(image, mesh, mesh), image)
    True
    """
    image = check_image(image, "image")
    mesh_from = check_mesh(mesh_from, "mesh_from")
    mesh_to = check_mesh(mesh_to, "mesh_to")
    if mesh_from.shape != mesh_to.shape:
        raise ValueError(f"Expected `mesh_to` to have the shape of `mesh_from` {mesh_from.shape}, got {mesh_to.shape}")
    cval = check_scalar(cval, "cval")
    grid = pixel_grid(image.shape)
    uv, inside = _inverse(mesh_to, grid, tol=1e-6)
    source = _forward(mesh_from, uv[:, 0], uv[:, 1])[0]
    out = sample(image, source.reshape(image.shape[:2] + (2,)))
    out[~inside.reshape(image.shape[:2])] = cval
    return out


def mesh_morph(image_s, image_d, mesh_s, mesh_d, t):
    r"""One in-between frame of a mesh-based morph, the sheet's four steps.

    1. :math:`M = (1-t) M_s + t M_d`;
    2. warp :math:`I_s` by :math:`M_s \to M` into :math:`I_0` (:func:`mesh_warp`);
    3. warp :math:`I_d` by :math:`M_d \to M` into :math:`I_1`;
    4. blend :math:`(1-t) I_0 + t I_1`.

    Parameters
    ----------
    image_s, image_d : array_like, same shape (H, W) or (H, W, C)
        Source and destination images, same size.
    mesh_s, mesh_d : array_like, shape (R + 1, C + 1, 2)
        Corresponding meshes on the two images, pixels.
    t : float
        In ``[0, 1]``.

    Returns
    -------
    numpy.ndarray, shape of the images, float
        Both images warped to the interpolated mesh and cross-dissolved.

    Raises
    ------
    ValueError
        If the images differ in size, the meshes in shape, a mesh (or the
        interpolated one) folds, or ``t`` lies outside ``[0, 1]``.

    See Also
    --------
    mesh_warp, animlib.morphing.beier_neely_morph
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> zero, one = np.zeros((4, 5)), np.ones((4, 5))
    >>> mesh = regular_mesh(zero.shape, 1, 1)
    >>> float(mesh_morph(zero, one, mesh, mesh, 0.75).mean())
    0.75
    """
    image_s = check_image(image_s, "image_s")
    image_d = check_image(image_d, "image_d")
    check_same_size(image_s, image_d, "image_s", "image_d")
    mesh_s = check_mesh(mesh_s, "mesh_s")
    mesh_d = check_mesh(mesh_d, "mesh_d")
    if mesh_s.shape != mesh_d.shape:
        raise ValueError(f"Expected `mesh_d` to have the shape of `mesh_s` {mesh_s.shape}, got {mesh_d.shape}")
    t = check_scalar(t, "t", low=0.0, high=1.0)
    mesh_t = (1.0 - t) * mesh_s + t * mesh_d
    warped_s = mesh_warp(image_s, mesh_s, mesh_t)
    warped_d = mesh_warp(image_d, mesh_d, mesh_t)
    return (1.0 - t) * warped_s + t * warped_d
