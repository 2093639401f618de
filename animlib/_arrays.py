"""Array helpers shared by the chapters (private): unit vectors and scatter sums.

One copy of each small kernel that several chapters need, so that the boids,
steering, social-force and cloth modules do not each carry their own.
"""

from __future__ import annotations

import numpy as np

__all__ = ["unit_vectors", "scatter_sum"]


def unit_vectors(vectors):
    """Rows of ``vectors`` scaled to length 1, and their lengths; zero rows stay zero.

    Parameters
    ----------
    vectors : numpy.ndarray, shape (..., d)

    Returns
    -------
    units : numpy.ndarray, shape (..., d)
    lengths : numpy.ndarray, shape (...)

    Examples
    --------
    >>> units, lengths = unit_vectors(np.array([[3.0, 4.0], [0.0, 0.0]]))
    >>> units.tolist(), lengths.tolist()
    ([[0.6, 0.8], [0.0, 0.0]], [5.0, 0.0])
    """
    vectors = np.asarray(vectors, dtype=float)
    length = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return np.divide(vectors, length, out=np.zeros_like(vectors), where=length > 0.0), length[..., 0]


def scatter_sum(index, values, n):
    """Sum the rows of ``values`` ``(m, d)`` into ``n`` bins given by ``index`` ``(m,)``.

    Returns
    -------
    numpy.ndarray, shape (n, d)
        ``out[i] = values[index == i].sum(axis=0)``.

    Examples
    --------
    >>> scatter_sum(np.array([0, 2, 0]), np.array([[1.0, 1.0], [2.0, 0.0], [3.0, 0.0]]), 3).tolist()
    [[4.0, 1.0], [0.0, 0.0], [2.0, 0.0]]
    """
    values = np.asarray(values, dtype=float)
    out = np.empty((n, values.shape[1]))
    for c in range(values.shape[1]):  # a loop over the 2 or 3 components, not the items
        out[:, c] = np.bincount(index, weights=values[:, c], minlength=n)
    return out
