r"""Image morphing (图像变形, sheet chapter 4): warps, cross-dissolve, meshes, line pairs, views.

The sheet's principle: with ``C_0`` taking source points to their
corresponding target points (and ``C_1`` the other way), the warping functions

.. math::

    W_0(P_0, t) = (1 - t) P_0 + t\,C_0(P_0), \qquad
    W_1(P_1, t) = (1 - t)\,C_1(P_1) + t P_1

move both images to the in-between geometry, and a colour interpolation (a
cross-dissolve of the aligned images) gives the frame. A cross-dissolve alone
(:func:`cross_dissolve`) is the baseline: it fades, it does not move.

* :func:`warp_points` -- the sheet's :math:`W_0` / :math:`W_1` on points;
* :mod:`animlib.morphing.mesh` -- mesh-based morphing (:func:`mesh_morph`);
* :mod:`animlib.morphing.field` -- line-pair field morphing, Beier & Neely 1992
  (:func:`beier_neely_map`, :func:`beier_neely_warp`, :func:`beier_neely_morph`);
* :mod:`animlib.morphing.view` -- view morphing (视域变形), Seitz & Dyer 1996.

Images are ``(H, W)`` or ``(H, W, C)`` arrays; points are ``(x, y) = (column,
row)`` pixel coordinates with ``y`` pointing down; results are float arrays.
Sampling is bilinear (``scipy.ndimage.map_coordinates``, ``order=1``).
The chapter notebook is ``course/04_image_morphing.ipynb``.
"""

from __future__ import annotations

import importlib

import numpy as np

from animlib._validation import check_array, check_scalar

from ._images import check_image, check_same_size
from .field import (
    beier_neely_map,
    beier_neely_morph,
    beier_neely_warp,
    line_coordinates,
    line_pair_map,
    perpendicular,
)
from .mesh import check_mesh, mesh_inverse, mesh_morph, mesh_points, mesh_warp, regular_mesh

__all__ = [
    "cross_dissolve",
    "warp_points",
    "perpendicular",
    "line_coordinates",
    "line_pair_map",
    "beier_neely_map",
    "beier_neely_warp",
    "beier_neely_morph",
    "regular_mesh",
    "check_mesh",
    "mesh_points",
    "mesh_inverse",
    "mesh_warp",
    "mesh_morph",
    "view",
]


def __getattr__(name):
    if name == "view":
        module = importlib.import_module(f"{__name__}.view")
        globals()[name] = module
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def cross_dissolve(image_0, image_1, t):
    r"""Cross-dissolve (颜色插值): :math:`I_t = (1 - t) I_0 + t I_1`, the no-warp baseline.

    .. math::

        I_t = (1 - t)\, I_0 + t\, I_1

    Parameters
    ----------
    image_0, image_1 : array_like, same shape (H, W) or (H, W, C)
        The two images, grey or colour, same size.
    t : float or array_like, shape (T,)
        In ``[0, 1]``; an array gives ``(T, H, W[, C])``.

    Returns
    -------
    numpy.ndarray, float
        :math:`I_t`: the shape of the images, or ``(T, *shape)`` for an array ``t``.

    Raises
    ------
    ValueError
        If the images differ in size or ``t`` lies outside ``[0, 1]``.

    See Also
    --------
    course/04_image_morphing.ipynb : cross-dissolve ghosts against a morph.

    Examples
    --------
    >>> cross_dissolve(np.zeros((2, 2)), np.ones((2, 2)), 0.25)
    array([[0.25, 0.25],
           [0.25, 0.25]])
    """
    image_0 = check_image(image_0, "image_0")
    image_1 = check_image(image_1, "image_1")
    check_same_size(image_0, image_1)
    t = check_array(t, "t")
    if t.ndim > 1 or np.any(t < 0) or np.any(t > 1):
        raise ValueError(f"Expected `t` to be a scalar or (T,) array in [0, 1], got shape {t.shape}, "
                         f"range [{t.min():g}, {t.max():g}]")
    tt = t.reshape(t.shape + (1,) * image_0.ndim)
    return (1.0 - tt) * image_0 + tt * image_1


def warp_points(points, corresponding, t, *, source=0):
    r"""The sheet's warping functions on points: :math:`W_0` (``source=0``) or :math:`W_1` (``source=1``).

    .. math:: W_0(P_0, t) = (1-t) P_0 + t\,C_0(P_0), \qquad W_1(P_1, t) = (1-t)\,C_1(P_1) + t P_1

    Parameters
    ----------
    points : array_like, shape (N, 2)
        ``P_0`` (points of the source image) or ``P_1`` (of the target image).
    corresponding : array_like, shape (N, 2)
        ``C_0(P_0)`` or ``C_1(P_1)``: the corresponding points in the other image.
    t : float
        In ``[0, 1]``.
    source : {0, 1}, optional
        Which image ``points`` belong to.

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        Positions in the in-between frame; ``W_0(P_0, t) == W_1(C_0(P_0), t)``.

    Raises
    ------
    ValueError
        On bad shapes, ``t`` outside ``[0, 1]`` or ``source`` not 0 or 1.

    See Also
    --------
    animlib.morphing.field.beier_neely_map : a warp of the whole plane.
    animlib.morphing.mesh.mesh_warp : the mesh warp.
    course/04_image_morphing.ipynb : the image morphing chapter.

    Examples
    --------
    >>> warp_points([[0.0, 0.0]], [[4.0, 2.0]], 0.25)
    array([[1. , 0.5]])
    >>> warp_points([[4.0, 2.0]], [[0.0, 0.0]], 0.25, source=1)
    array([[1. , 0.5]])
    """
    points = check_array(points, "points", (None, 2))
    corresponding = check_array(corresponding, "corresponding", (points.shape[0], 2))
    t = check_scalar(t, "t", low=0.0, high=1.0)
    if source not in (0, 1):
        raise ValueError(f"Expected `source` to be 0 or 1, got {source!r}")
    if source == 0:
        return (1.0 - t) * points + t * corresponding
    return (1.0 - t) * corresponding + t * points
