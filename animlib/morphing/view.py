r"""View morphing (视域变形, Seitz & Dyer 1996) with known cameras, and a small textured 3D scene.

A pinhole camera is ``Camera(K, R, C)``: intrinsics ``K`` (3x3), the world-to-camera
rotation ``R`` (rows are the camera's x (right), y (down) and z (viewing) axes in
world coordinates) and the centre ``C`` (3,). Its projection matrix is the sheet's

.. math:: \Pi = [\,H \mid -H C\,], \qquad H = K R,

and a world point ``X`` lands at pixel ``(x, y)`` with ``(x, y, 1) ~ H (X - C)``
(``x`` the column, ``y`` the row). The world's up axis is ``z``.

The sheet's three steps for the in-between camera :math:`\Pi_t = [H_t \mid -H_t C_t]`:

1. **prewarp** (前置变形): apply :math:`H_0^{-1}` to ``I_0`` and :math:`H_1^{-1}` to ``I_1``.
   Here both are followed by one common rectified camera
   :math:`H_r = K_r R_r` whose x axis is the baseline ``C_1 - C_0``, so the prewarps
   are the homographies :math:`H_r H_0^{-1}` and :math:`H_r H_1^{-1}`, and the
   prewarped images are seen by parallel cameras (平行摄像机) that differ only by
   a translation along their image rows;
2. **morph**: for parallel cameras, linear interpolation of corresponding points
   (and colours) is exactly the image of the camera at :math:`C_t = (1-t)C_0 + tC_1`;
3. **postwarp** (后置变形): apply :math:`H_t H_r^{-1}` to reach the orientation and
   intrinsics of :math:`\Pi_t`.

:func:`view_morph_points` does this for corresponding points (exact);
:func:`view_morph` for images, with a Beier-Neely line-pair morph in the prewarped
images. :func:`render_scene` renders a floor, a wall and a box with procedural
textures by ray casting, so tests have images with known geometry.
The chapter notebook is ``course/04_image_morphing.ipynb``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from animlib import rotations as rot
from animlib._validation import check_array, check_scalar

from ._images import check_image, check_same_size, sample
from .field import beier_neely_morph, check_lines

__all__ = [
    "Camera",
    "look_at",
    "intrinsics",
    "projection_matrix",
    "project",
    "interpolate_camera",
    "apply_homography",
    "warp_homography",
    "rectified_camera",
    "view_morph_points",
    "view_morph",
    "render_scene",
    "scene_edges",
]


class Camera(NamedTuple):
    """A pinhole camera: intrinsics ``K`` (3, 3), world-to-camera rotation ``R`` (3, 3), centre ``C`` (3,).

    Attributes
    ----------
    K : numpy.ndarray, shape (3, 3)
        Intrinsics (focal lengths and principal point in pixels).
    R : numpy.ndarray, shape (3, 3)
        World-to-camera rotation; rows are the camera's x (right), y (down) and
        z (viewing) axes.
    C : numpy.ndarray, shape (3,)
        Camera centre, metres (z-up world).

    See Also
    --------
    look_at, intrinsics : build ``R`` and ``K``.
    projection_matrix, project : use a camera.
    course/04_image_morphing.ipynb : view morphing (视域变形).
    """

    K: np.ndarray
    R: np.ndarray
    C: np.ndarray


def _check_camera(camera, name):
    if not isinstance(camera, tuple) or len(camera) != 3:
        raise TypeError(f"Expected `{name}` to be a Camera(K, R, C), got {type(camera).__name__}")
    K = check_array(camera[0], f"{name}.K", (3, 3))
    R = rot.check_rotation_matrix(camera[1], name=f"{name}.R")
    C = check_array(camera[2], f"{name}.C", (3,))
    if not (K[2, 2] == 1 and K[2, 0] == 0 and K[2, 1] == 0 and K[0, 0] > 0 and K[1, 1] > 0):
        raise ValueError(f"Expected `{name}.K` to be upper triangular with K[2, 2] = 1 and positive focal lengths")
    return Camera(K, R, C)


def _check_shape(shape, name="shape"):
    if not isinstance(shape, (tuple, list, np.ndarray)) or len(shape) != 2:
        raise TypeError(f"Expected `{name}` to be a tuple (H, W), got {shape!r}")
    return (check_scalar(shape[0], f"{name}[0]", low=2, integer=True),
            check_scalar(shape[1], f"{name}[1]", low=2, integer=True))


def look_at(centre, target, up=(0.0, 0.0, 1.0)):
    """The world-to-camera rotation of a camera at ``centre`` looking at ``target``, ``up`` up in the image.

    Rows: the camera's x (right), y (down in the image) and z (viewing direction) axes.

    Parameters
    ----------
    centre : array_like, shape (3,)
        Camera centre, metres.
    target : array_like, shape (3,)
        The point looked at, metres.
    up : array_like, shape (3,), optional
        World direction that appears up in the image (default +z).

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        World-to-camera rotation ``R``.

    Raises
    ------
    ValueError
        If ``target == centre`` or the viewing direction is parallel to ``up``.

    See Also
    --------
    Camera : where ``R`` goes.
    intrinsics : the matching ``K``.
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> look_at([0, -5, 0], [0, 0, 0])
    array([[ 1.,  0.,  0.],
           [ 0.,  0., -1.],
           [ 0.,  1.,  0.]])
    """
    centre = check_array(centre, "centre", (3,))
    target = check_array(target, "target", (3,))
    up = check_array(up, "up", (3,))
    forward = target - centre
    if np.linalg.norm(forward) < 1e-12:
        raise ValueError("Expected `target` to differ from `centre`")
    forward = forward / np.linalg.norm(forward)
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-9:
        raise ValueError("Expected the viewing direction not to be parallel to `up`")
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return np.stack([right, down, forward]) + 0.0


def intrinsics(focal, width, height):
    """``K`` with equal focal lengths (pixels) and the principal point at the image centre.

    .. math::

        K = \\begin{pmatrix} f & 0 & (W - 1)/2 \\\\ 0 & f & (H - 1)/2 \\\\ 0 & 0 & 1 \\end{pmatrix}

    Parameters
    ----------
    focal : float
        Focal length in pixels, ``> 0``.
    width, height : int
        Image size in pixels, ``>= 1``.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        ``[[f, 0, (W - 1)/2], [0, f, (H - 1)/2], [0, 0, 1]]``.

    Raises
    ------
    ValueError
        If ``focal <= 0`` or a size is below 1.
    TypeError
        If a size is not an integer.

    See Also
    --------
    look_at : the matching ``R``.
    Camera : the camera type.
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> intrinsics(100.0, 64, 48)
    array([[100. ,   0. ,  31.5],
           [  0. , 100. ,  23.5],
           [  0. ,   0. ,   1. ]])
    """
    focal = check_scalar(focal, "focal", low=0.0, low_inclusive=False)
    width = check_scalar(width, "width", low=1, integer=True)
    height = check_scalar(height, "height", low=1, integer=True)
    return np.array([[focal, 0.0, (width - 1) / 2], [0.0, focal, (height - 1) / 2], [0.0, 0.0, 1.0]])


def projection_matrix(camera):
    r"""The sheet's :math:`\Pi = [H \mid -HC]` with :math:`H = KR`, shape (3, 4).

    .. math::

        \Pi = [\,H \mid -H C\,], \qquad H = K R

    Parameters
    ----------
    camera : Camera
        The pinhole camera ``(K, R, C)``: intrinsics in pixels, world-to-camera
        rotation, centre in metres.

    Returns
    -------
    numpy.ndarray, shape (3, 4)
        :math:`\Pi`: homogeneous world points to homogeneous pixels.

    Raises
    ------
    TypeError
        If ``camera`` is not a `Camera`.
    ValueError
        If its ``K`` is not an upper-triangular ``(3, 3)`` with ``K[2, 2] = 1``
        and positive focal lengths, ``R`` not a rotation matrix or ``C`` not a
        finite ``(3,)``.

    See Also
    --------
    project : project points with it.
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> cam = Camera(np.eye(3), np.eye(3), np.array([0.0, 0.0, -2.0]))
    >>> projection_matrix(cam)[:, 3]
    array([0., 0., 2.])
    """
    K, R, C = _check_camera(camera, "camera")
    H = K @ R
    return np.concatenate([H, -(H @ C)[:, None]], axis=1)


def project(points, camera):
    """Pixels ``(N, 2)`` (x = column, y = row) and depths ``(N,)`` of world points ``(N, 3)``.

    .. math::

        \\lambda \\begin{pmatrix} x \\\\ y \\\\ 1 \\end{pmatrix} = K R\\,(X - C), \\qquad
        \\text{depth} = \\lambda = [R (X - C)]_z

    Parameters
    ----------
    points : array_like, shape (N, 3)
        World points, metres.
    camera : Camera
        The pinhole camera ``(K, R, C)``: intrinsics in pixels, world-to-camera
        rotation, centre in metres.

    Returns
    -------
    pixels : numpy.ndarray, shape (N, 2)
        ``(x, y)``: column and row, pixels.
    depths : numpy.ndarray, shape (N,)
        Depth along the viewing axis, metres (negative behind the camera).

    Raises
    ------
    TypeError
        If ``camera`` is not a `Camera`.
    ValueError
        If its ``K`` is not an upper-triangular ``(3, 3)`` with ``K[2, 2] = 1``
        and positive focal lengths, ``R`` not a rotation matrix or ``C`` not a
        finite ``(3,)``, or if ``points`` is not a finite ``(N, 3)``.

    See Also
    --------
    projection_matrix : the same as a matrix.
    render_scene : images of the test scene.
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> cam = Camera(intrinsics(100.0, 64, 48), look_at([0, -5, 0], [0, 0, 0]), np.array([0.0, -5.0, 0.0]))
    >>> pixels, depth = project([[0.0, 0.0, 0.0]], cam)
    >>> pixels, depth
    (array([[31.5, 23.5]]), array([5.]))
    """
    K, R, C = _check_camera(camera, "camera")
    points = check_array(points, "points", (None, 3))
    cam = (points - C) @ R.T
    pixels = cam @ K.T
    return pixels[:, :2] / pixels[:, 2:3], cam[:, 2]


def interpolate_camera(camera_0, camera_1, t):
    """The in-between camera: centres and intrinsics linearly, orientations by slerp (animlib.rotations).

    Parameters
    ----------
    camera_0, camera_1 : Camera
        The cameras at ``t = 0`` and ``t = 1``.
    t : float
        In ``[0, 1]``.

    Returns
    -------
    Camera
        ``K_t = (1-t) K_0 + t K_1``, ``R_t`` the slerp of the orientations,
        ``C_t = (1-t) C_0 + t C_1``.

    Raises
    ------
    TypeError
        If a camera is not a `Camera`.
    ValueError
        If its ``K`` is not an upper-triangular ``(3, 3)`` with ``K[2, 2] = 1``
        and positive focal lengths, ``R`` not a rotation matrix or ``C`` not a
        finite ``(3,)``, or if ``t`` is outside ``[0, 1]``.

    See Also
    --------
    animlib.rotations.slerp : the orientation interpolation.
    view_morph : images seen by the in-between camera.
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> c0 = Camera(np.eye(3), np.eye(3), np.zeros(3))
    >>> c1 = Camera(np.eye(3), np.eye(3), np.array([2.0, 0.0, 0.0]))
    >>> interpolate_camera(c0, c1, 0.25).C
    array([0.5, 0. , 0. ])
    """
    K0, R0, C0 = _check_camera(camera_0, "camera_0")
    K1, R1, C1 = _check_camera(camera_1, "camera_1")
    t = check_scalar(t, "t", low=0.0, high=1.0)
    q = rot.slerp(rot.quat_from_matrix(R0), rot.quat_from_matrix(R1), t)
    return Camera((1 - t) * K0 + t * K1, rot.matrix_from_quat(q), (1 - t) * C0 + t * C1)


def apply_homography(H, points):
    """Map ``(N, 2)`` pixels by a 3x3 homography (with the division by the third coordinate).

    .. math::

        \\lambda \\begin{pmatrix} x' \\\\ y' \\\\ 1 \\end{pmatrix} = H \\begin{pmatrix} x \\\\ y \\\\ 1 \\end{pmatrix}

    Parameters
    ----------
    H : array_like, shape (3, 3)
        The homography.
    points : array_like, shape (N, 2)
        Pixels ``(x, y)``.

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        Mapped pixels (non-finite where the third coordinate is 0).

    Raises
    ------
    ValueError
        If ``H`` is not ``(3, 3)``, ``points`` not ``(N, 2)`` or a value is not
        finite.

    See Also
    --------
    warp_homography : warp a whole image.
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> apply_homography(np.diag([2.0, 2.0, 1.0]), [[1.0, 3.0]])
    array([[2., 6.]])
    """
    H = check_array(H, "H", (3, 3))
    points = check_array(points, "points", (None, 2))
    mapped = points @ H[:, :2].T + H[:, 2]
    return mapped[:, :2] / mapped[:, 2:3]


def warp_homography(image, H, shape=None, *, cval=0.0):
    """Warp an image by the homography ``H`` (input pixel ``x`` goes to ``H x``), bilinear.

    Output pixels whose source lies outside the input get ``cval``.

    Parameters
    ----------
    image : array_like, shape (H, W) or (H, W, C)
        The input image.
    H : array_like, shape (3, 3)
        The homography from input pixels to output pixels.
    shape : tuple of int, optional
        ``(H, W)`` of the output (default: the input's).
    cval : float, optional (keyword only)
        Colour of uncovered output pixels.

    Returns
    -------
    numpy.ndarray, shape (H_out, W_out) or (H_out, W_out, C)
        The warped image, float.

    Raises
    ------
    ValueError
        If ``image`` is not a finite 2D or 3D image, ``H`` not ``(3, 3)`` or a
        size of ``shape`` below 2.
    TypeError
        If ``shape`` is not a tuple.

    See Also
    --------
    apply_homography : map points.
    skimage.transform.warp : scikit-image's warp (takes the inverse map).
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> image = np.arange(12.0).reshape(3, 4)
    >>> shift = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # one pixel to the right
    >>> warp_homography(image, shift, cval=-1.0)[0]
    array([-1.,  0.,  1.,  2.])
    """
    image = check_image(image, "image")
    H = check_array(H, "H", (3, 3))
    cval = check_scalar(cval, "cval")
    shape = image.shape[:2] if shape is None else _check_shape(shape)
    return _warp_homography(image, H, shape, cval)


def _warp_homography(image, H, shape, cval):
    rows, cols = np.mgrid[0 : shape[0], 0 : shape[1]]
    grid = np.stack([cols.ravel(), rows.ravel()], axis=1).astype(float)
    source = apply_homography(np.linalg.inv(H), grid).reshape(shape + (2,))
    return sample(image, source, mode="constant", cval=cval)


def rectified_camera(camera_0, camera_1, zoom=0.7):
    """The common rectified orientation and intrinsics ``(K_r, R_r)`` of the prewarp.

    ``R_r``'s x axis is the baseline ``C_1 - C_0``; its z axis is the mean viewing
    direction made orthogonal to the baseline; ``K_r`` is the mean intrinsics with
    the focal lengths scaled by ``zoom`` (< 1 zooms out, so that the prewarped
    images keep the content that the rotation would push off the frame).

    Parameters
    ----------
    camera_0, camera_1 : Camera
        The two input cameras (distinct centres).
    zoom : float, optional
        Focal-length factor of ``K_r``, ``> 0``.

    Returns
    -------
    K_r : numpy.ndarray, shape (3, 3)
        Rectified intrinsics.
    R_r : numpy.ndarray, shape (3, 3)
        Rectified world-to-camera rotation.

    Raises
    ------
    ValueError
        If the centres coincide (no baseline: view morphing needs a camera translation)
        or the mean viewing direction is parallel to the baseline.

    See Also
    --------
    view_morph_points, view_morph : the prewarp uses it.
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> K = intrinsics(100.0, 64, 48)
    >>> c0 = Camera(K, look_at([0, -5, 1], [0, 0, 1]), np.array([0.0, -5, 1]))
    >>> c1 = Camera(K, look_at([2, -5, 1], [0, 0, 1]), np.array([2.0, -5, 1]))
    >>> K_r, R_r = rectified_camera(c0, c1)
    >>> R_r[0], float(K_r[0, 0])  # x axis along the baseline; focal zoomed out by 0.7
    (array([1., 0., 0.]), 70.0)
    """
    K0, R0, C0 = _check_camera(camera_0, "camera_0")
    K1, R1, C1 = _check_camera(camera_1, "camera_1")
    baseline = C1 - C0
    if np.linalg.norm(baseline) < 1e-12:
        raise ValueError("Expected `camera_1.C` to differ from `camera_0.C` (a non-zero baseline)")
    x = baseline / np.linalg.norm(baseline)
    z = R0[2] + R1[2]
    z = z - (z @ x) * x
    if np.linalg.norm(z) < 1e-9:
        raise ValueError("Expected the cameras' mean viewing direction not to be parallel to the baseline")
    z /= np.linalg.norm(z)
    y = np.cross(z, x)
    K_r = 0.5 * (K0 + K1)
    K_r[:2, :2] *= check_scalar(zoom, "zoom", low=0.0, low_inclusive=False)
    return K_r, np.stack([x, y, z])


def _homographies(camera_0, camera_1, camera_t):
    K_r, R_r = rectified_camera(camera_0, camera_1)
    H_r = K_r @ R_r
    pre_0 = H_r @ np.linalg.inv(camera_0.K @ camera_0.R)
    pre_1 = H_r @ np.linalg.inv(camera_1.K @ camera_1.R)
    post = camera_t.K @ camera_t.R @ np.linalg.inv(H_r)
    return pre_0, pre_1, post


def view_morph_points(points_0, points_1, camera_0, camera_1, t, camera_t=None):
    r"""View morphing of corresponding points: prewarp, linear morph, postwarp.

    .. math::

        x'_k = H_r H_k^{-1} x_k, \qquad x'_t = (1 - t) x'_0 + t x'_1, \qquad
        x_t = H_t H_r^{-1} x'_t

    For corresponding images of the same world points this is exactly their
    projection by :math:`\Pi_t` with :math:`C_t = (1-t)C_0 + tC_1` (any ``K_t``, ``R_t``).

    Parameters
    ----------
    points_0, points_1 : array_like, shape (N, 2)
        Corresponding pixels in the two images.
    camera_0, camera_1 : Camera
        The two pinhole cameras (distinct centres).
    t : float
        In ``[0, 1]``.
    camera_t : Camera, optional
        The in-between camera; its centre is replaced by ``(1-t)C_0 + tC_1``.
        Default: :func:`interpolate_camera`.

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        The points in the in-between image, pixels.

    Raises
    ------
    ValueError
        On bad shapes, a zero baseline or ``t`` outside ``[0, 1]``.

    See Also
    --------
    view_morph
    course/04_image_morphing.ipynb : view morphing.

    Examples
    --------
    >>> K = intrinsics(200.0, 100, 100)
    >>> c0 = Camera(K, look_at([-1, -5, 1], [0, 0, 0.5]), np.array([-1.0, -5, 1]))
    >>> c1 = Camera(K, look_at([1, -5, 1], [0, 0, 0.5]), np.array([1.0, -5, 1]))
    >>> X = np.array([[0.3, 0.2, 0.4]])
    >>> mid = view_morph_points(project(X, c0)[0], project(X, c1)[0], c0, c1, 0.5)
    >>> bool(np.allclose(mid, project(X, interpolate_camera(c0, c1, 0.5))[0]))
    True
    """
    camera_0 = _check_camera(camera_0, "camera_0")
    camera_1 = _check_camera(camera_1, "camera_1")
    points_0 = check_array(points_0, "points_0", (None, 2))
    points_1 = check_array(points_1, "points_1", (points_0.shape[0], 2))
    t = check_scalar(t, "t", low=0.0, high=1.0)
    camera_t = interpolate_camera(camera_0, camera_1, t) if camera_t is None else _check_camera(camera_t, "camera_t")
    pre_0, pre_1, post = _homographies(camera_0, camera_1, camera_t)
    rectified = (1 - t) * apply_homography(pre_0, points_0) + t * apply_homography(pre_1, points_1)
    return apply_homography(post, rectified)


def view_morph(image_0, image_1, lines_0, lines_1, camera_0, camera_1, t, camera_t=None, *,
               a=1.0, b=2.0, p=0.5, cval=0.0):
    """View morphing of images: prewarp both, Beier-Neely morph the prewarped images, postwarp.

    The feature lines are prewarped with the images; the morph between the
    prewarped images is :func:`animlib.morphing.beier_neely_morph` (the paper
    used user-given features the same way).

    Parameters
    ----------
    image_0, image_1 : array_like, same shape (H, W) or (H, W, C)
        The two images, grey or colour, same size.
    lines_0, lines_1 : array_like, shape (K, 2, 2)
        Corresponding feature lines in the two images, ``(x, y)`` pixels.
    camera_0, camera_1 : Camera
        The two pinhole cameras (distinct centres).
    t : float
        In ``[0, 1]``.
    camera_t : Camera, optional
        As in :func:`view_morph_points`.
    a, b, p : float, optional
        Beier-Neely weights.
    cval : float, optional
        Colour of pixels that no input covers.

    Returns
    -------
    numpy.ndarray, shape of the images, float
        The image seen by the in-between camera.

    Raises
    ------
    ValueError
        On images of different sizes, bad lines or cameras, or ``t`` outside ``[0, 1]``.

    See Also
    --------
    view_morph_points : the exact morph of points.
    animlib.morphing.beier_neely_morph : the morph of the prewarped images.
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> K = intrinsics(40.0, 32, 24)
    >>> c0 = Camera(K, look_at([-1, -5, 1], [0, 0, 0.5]), np.array([-1.0, -5, 1]))
    >>> c1 = Camera(K, look_at([1, -5, 1], [0, 0, 0.5]), np.array([1.0, -5, 1]))
    >>> image_0, image_1 = render_scene(c0, (24, 32))[0], render_scene(c1, (24, 32))[0]
    >>> box = scene_edges()[:4]  # the box's vertical edges
    >>> lines_0 = np.stack([project(box[:, k], c0)[0] for k in range(2)], axis=1)
    >>> lines_1 = np.stack([project(box[:, k], c1)[0] for k in range(2)], axis=1)
    >>> view_morph(image_0, image_1, lines_0, lines_1, c0, c1, 0.5).shape
    (24, 32, 3)
    """
    image_0 = check_image(image_0, "image_0")
    image_1 = check_image(image_1, "image_1")
    check_same_size(image_0, image_1)
    lines_0 = check_lines(lines_0, "lines_0")
    lines_1 = check_lines(lines_1, "lines_1", count=lines_0.shape[0])
    camera_0 = _check_camera(camera_0, "camera_0")
    camera_1 = _check_camera(camera_1, "camera_1")
    t = check_scalar(t, "t", low=0.0, high=1.0)
    cval = check_scalar(cval, "cval")
    camera_t = interpolate_camera(camera_0, camera_1, t) if camera_t is None else _check_camera(camera_t, "camera_t")
    pre_0, pre_1, post = _homographies(camera_0, camera_1, camera_t)
    shape = image_0.shape[:2]
    warped_0 = _warp_homography(image_0, pre_0, shape, cval)
    warped_1 = _warp_homography(image_1, pre_1, shape, cval)
    rect_lines_0 = apply_homography(pre_0, lines_0.reshape(-1, 2)).reshape(lines_0.shape)
    rect_lines_1 = apply_homography(pre_1, lines_1.reshape(-1, 2)).reshape(lines_1.shape)
    morphed = beier_neely_morph(warped_0, warped_1, rect_lines_0, rect_lines_1, t, a, b, p)
    return _warp_homography(morphed, post, shape, cval)


# --------------------------------------------------------------------------
# a small textured scene, rendered by ray casting
# --------------------------------------------------------------------------

# axis-aligned boxes (lo, hi) and base colours: a floor slab, a back wall, a box
_BOXES = (
    (np.array([-3.0, -3.0, -0.1]), np.array([3.0, 3.0, 0.0]), np.array([0.85, 0.8, 0.7])),
    (np.array([-3.0, 2.0, 0.0]), np.array([3.0, 2.1, 2.5]), np.array([0.5, 0.65, 0.85])),
    (np.array([-0.6, -0.4, 0.0]), np.array([0.4, 0.6, 1.0]), np.array([0.9, 0.45, 0.3])),
)
_CHECKER = 0.5  # m, texture period


def _texture(points, normal_axis, base):
    """A checkerboard in the two coordinates of the face plane, tinted by ``base``."""
    u_axis, v_axis = [axis for axis in range(3) if axis != normal_axis]
    parity = (np.floor(points[:, u_axis] / _CHECKER) + np.floor(points[:, v_axis] / _CHECKER)) % 2
    shade = 0.55 + 0.45 * parity
    return shade[:, None] * base


def render_scene(camera, shape, *, background=0.0):
    """Render the course's test scene (floor, back wall, box; checker textures) by ray casting.

    Each pixel's ray is intersected with the axis-aligned boxes by the slab
    method (vectorised over pixels), and the nearest hit is coloured by a
    procedural checkerboard of 0.5 m squares.

    Parameters
    ----------
    camera : Camera
        The pinhole camera ``(K, R, C)``.
    shape : tuple of int
        ``(H, W)`` of the image.
    background : float, optional
        Colour where no surface is hit.

    Returns
    -------
    image : numpy.ndarray, shape (H, W, 3)
        RGB in ``[0, 1]``.
    depth : numpy.ndarray, shape (H, W)
        Distance along the viewing axis (``inf`` for background).

    Raises
    ------
    TypeError
        If ``camera`` is not a `Camera`.
    ValueError
        If its ``K`` is not an upper-triangular ``(3, 3)`` with ``K[2, 2] = 1``
        and positive focal lengths, ``R`` not a rotation matrix or ``C`` not a
        finite ``(3,)``, or if ``shape`` is not ``(H, W)`` with sides ``>= 2``.

    See Also
    --------
    scene_edges : the scene's 3D lines.
    project : where scene points land.
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> K = intrinsics(40.0, 32, 24)
    >>> camera = Camera(K, look_at([0, -5, 1], [0, 0, 0.5]), np.array([0.0, -5, 1]))
    >>> image, depth = render_scene(camera, (24, 32))
    >>> image.shape, bool(np.isfinite(depth).all())
    ((24, 32, 3), True)
    """
    K, R, C = _check_camera(camera, "camera")
    height, width = _check_shape(shape)
    rows, cols = np.mgrid[0:height, 0:width]
    pixels = np.stack([cols.ravel(), rows.ravel(), np.ones(rows.size)], axis=1).astype(float)
    directions = pixels @ np.linalg.inv(K).T @ R  # world directions with unit camera-z component
    best = np.full(rows.size, np.inf)
    colour = np.full((rows.size, 3), float(background))
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse = 1.0 / directions
        for lo, hi, base in _BOXES:  # three boxes, each vectorised over all pixels
            t_lo = (lo - C) * inverse
            t_hi = (hi - C) * inverse
            t_near = np.minimum(t_lo, t_hi)
            t_far = np.maximum(t_lo, t_hi)
            enter = np.nanmax(t_near, axis=1)
            leave = np.nanmin(t_far, axis=1)
            hit = (enter <= leave) & (enter > 1e-9) & (enter < best)
            axis = np.nanargmax(t_near, axis=1)
            points = C + enter[:, None] * directions
            best = np.where(hit, enter, best)
            for normal_axis in range(3):  # texture per face orientation
                mask = hit & (axis == normal_axis)
                colour[mask] = _texture(points[mask], normal_axis, base)
    return colour.reshape(height, width, 3), best.reshape(height, width)


def scene_edges():
    """Straight 3D lines of the scene (segments, shape (M, 2, 3)): box edges, checker lines on wall and floor.

    Returns
    -------
    numpy.ndarray, shape (M, 2, 3)
        Segment end points in world metres, z-up.

    See Also
    --------
    render_scene : the rendered scene.
    project : the edges in an image.
    course/04_image_morphing.ipynb : view morphing (视域变形).

    Examples
    --------
    >>> scene_edges().shape
    (22, 2, 3)
    """
    lo, hi = _BOXES[2][0], _BOXES[2][1]
    corners_bottom = np.array([[lo[0], lo[1], lo[2]], [hi[0], lo[1], lo[2]], [hi[0], hi[1], lo[2]], [lo[0], hi[1], lo[2]]])
    corners_top = corners_bottom + [0.0, 0.0, hi[2] - lo[2]]
    vertical = np.stack([corners_bottom, corners_top], axis=1)
    top = np.stack([corners_top, np.roll(corners_top, -1, axis=0)], axis=1)
    wall = [[[-2.5, 2.0, z], [2.5, 2.0, z]] for z in (0.0, 1.0, 2.0)]
    wall += [[[x, 2.0, 0.0], [x, 2.0, 2.0]] for x in (-2.0, -1.0, 1.0, 2.0)]
    floor = [[[x, -2.5, 0.0], [x, 1.5, 0.0]] for x in (-2.0, -1.0, 1.0, 2.0)]
    floor += [[[-2.5, y, 0.0], [2.5, y, 0.0]] for y in (-2.0, -1.0, 1.0)]
    return np.concatenate([vertical, top, np.array(wall), np.array(floor)], axis=0)
