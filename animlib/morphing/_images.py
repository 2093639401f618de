"""Image helpers shared by the morphing modules (private): validation, grids, sampling."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from animlib._validation import check_array


def check_image(image, name):
    """A ``(H, W)`` or ``(H, W, C)`` numeric image as a float array (values kept as given)."""
    image = check_array(image, name)
    if image.ndim not in (2, 3) or image.shape[0] < 2 or image.shape[1] < 2:
        raise ValueError(
            f"Expected `{name}` to have shape (H, W) or (H, W, C) with H, W >= 2, got {image.shape}"
        )
    return image


def check_same_size(image_0, image_1, name_0="image_0", name_1="image_1"):
    if image_0.shape != image_1.shape:
        raise ValueError(
            f"Expected `{name_1}` to have the same shape as `{name_0}` {image_0.shape}, "
            f"got {image_1.shape}; resize one of them first"
        )


def pixel_grid(shape):
    """Pixel centres ``(H * W, 2)`` as ``(x, y) = (column, row)``, row-major."""
    rows, cols = np.mgrid[0 : shape[0], 0 : shape[1]]
    return np.stack([cols.ravel(), rows.ravel()], axis=1).astype(float)


def sample(image, points, *, mode="nearest", cval=0.0):
    """Bilinear samples of ``image`` at ``points (..., 2)`` given as ``(x, y)``; shape ``(..., [C])``."""
    points = np.asarray(points)
    coords = np.stack([points[..., 1].ravel(), points[..., 0].ravel()])
    if image.ndim == 2:
        out = ndimage.map_coordinates(image, coords, order=1, mode=mode, cval=cval, prefilter=False)
        return out.reshape(points.shape[:-1])
    channels = [ndimage.map_coordinates(image[..., c], coords, order=1, mode=mode, cval=cval, prefilter=False)
                for c in range(image.shape[2])]  # a loop over colour channels, not pixels
    return np.stack(channels, axis=-1).reshape(points.shape[:-1] + (image.shape[2],))
