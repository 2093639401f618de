"""Validation helpers shared by every chapter (private).

Every public function of :mod:`animlib` validates its inputs at the boundary
with these helpers, so that a wrong input raises a ``ValueError`` (or
``TypeError``) whose message names the argument, what was expected and what
was given, e.g. ``Expected `q` to have shape (..., 4), got (3,)``.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = [
    "check_array",
    "check_scalar",
    "check_time_step",
    "check_indices",
    "check_points",
    "check_direction",
    "check_rng",
]


def _format_shape(shape):
    parts = []
    for dim in shape:
        if dim is Ellipsis:
            parts.append("...")
        elif dim is None:
            parts.append("n")
        else:
            parts.append(str(dim))
    if len(parts) == 1:
        return "(" + parts[0] + ",)"
    return "(" + ", ".join(parts) + ")"


def _shape_matches(actual, expected):
    if Ellipsis in expected:
        i = expected.index(Ellipsis)
        head, tail = expected[:i], expected[i + 1 :]
        if len(actual) < len(head) + len(tail):
            return False
        actual_head = actual[: len(head)]
        actual_tail = actual[len(actual) - len(tail) :] if tail else ()
        return _shape_matches(actual_head, head) and _shape_matches(actual_tail, tail)
    if len(actual) != len(expected):
        return False
    return all(e is None or a == e for a, e in zip(actual, expected))


def check_array(value, name, shape=None, *, dtype=float, finite=True, copy=False):
    """Convert ``value`` to an array and check its shape and values.

    Parameters
    ----------
    value : array_like
        The input.
    name : str
        The argument's name, used in error messages.
    shape : tuple, optional
        Expected shape: integers for fixed sizes, ``None`` for any size and
        ``Ellipsis`` for any number of leading (batch) dimensions, e.g.
        ``(..., 4)`` or ``(None, 3)``.
    dtype : numpy dtype, optional
        Target dtype (``float`` by default; ``None`` keeps the input's).
    finite : bool, optional
        Reject NaN and infinite values.
    copy : bool, optional
        Always return a copy.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    TypeError
        If ``value`` cannot be converted to a numeric array.
    ValueError
        If the shape does not match or a value is not finite.
    """
    try:
        array = np.array(value, dtype=dtype, copy=True) if copy else np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"Expected `{name}` to be a numeric array, got {type(value).__name__}"
        ) from exc
    if array.dtype == object:
        raise TypeError(f"Expected `{name}` to be a numeric array, got an object array")
    if shape is not None and not _shape_matches(array.shape, tuple(shape)):
        raise ValueError(
            f"Expected `{name}` to have shape {_format_shape(tuple(shape))}, got {array.shape}"
        )
    if finite and np.issubdtype(array.dtype, np.number) and not np.all(np.isfinite(array)):
        bad = int(np.size(array) - np.count_nonzero(np.isfinite(array)))
        raise ValueError(f"Expected `{name}` to be finite, got {bad} non-finite value(s)")
    return array


def check_scalar(value, name, *, low=None, high=None, low_inclusive=True, high_inclusive=True,
                 integer=False):
    """Check a finite real (or integer) scalar, optionally within bounds.

    Returns the value as ``float`` (or ``int`` with ``integer=True``).

    Raises
    ------
    TypeError
        If ``value`` is not a real number (or not an integer).
    ValueError
        If ``value`` is not finite or lies outside the bounds.
    """
    kind = numbers.Integral if integer else numbers.Real
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, kind):
        expected = "an integer" if integer else "a real number"
        raise TypeError(f"Expected `{name}` to be {expected}, got {type(value).__name__}")
    value = int(value) if integer else float(value)
    if not np.isfinite(value):
        raise ValueError(f"Expected `{name}` to be finite, got {value}")
    if low is not None and (value < low or (value == low and not low_inclusive)):
        op = ">=" if low_inclusive else ">"
        raise ValueError(f"Expected `{name}` {op} {low}, got {value}")
    if high is not None and (value > high or (value == high and not high_inclusive)):
        op = "<=" if high_inclusive else "<"
        raise ValueError(f"Expected `{name}` {op} {high}, got {value}")
    return value


def check_time_step(dt, name="dt"):
    """Check that a time step is a positive finite number and return it."""
    return check_scalar(dt, name, low=0.0, low_inclusive=False)


def check_indices(indices, name, n_items, shape=None):
    """Check an integer index array (faces, edges, springs) against ``n_items``.

    Raises
    ------
    ValueError
        If an index is negative or not below ``n_items``.
    """
    array = check_array(indices, name, shape, dtype=None, finite=False)
    if array.size and not np.issubdtype(array.dtype, np.integer):
        if not np.all(np.equal(np.mod(array, 1), 0)):
            raise TypeError(f"Expected `{name}` to hold integer indices, got dtype {array.dtype}")
        array = array.astype(np.int64)
    array = array.astype(np.int64, copy=False)
    if array.size and (array.min() < 0 or array.max() >= n_items):
        raise ValueError(
            f"Expected `{name}` to index {n_items} items (0..{n_items - 1}), "
            f"got indices in [{array.min()}, {array.max()}]"
        )
    return array


def check_points(value, name):
    """Check a point (or vector) set of shape ``(n, 2)`` or ``(n, 3)``.

    Raises
    ------
    ValueError
        If the shape is not ``(n, 2)`` or ``(n, 3)`` or a value is not finite.
    """
    array = check_array(value, name, (None, None))
    if array.shape[1] not in (2, 3):
        raise ValueError(f"Expected `{name}` to have shape (n, 2) or (n, 3), got {array.shape}")
    return array


def check_direction(value, name, dim=3):
    """Check a non-zero vector of shape ``(dim,)`` and return it scaled to unit length.

    Raises
    ------
    ValueError
        If the shape is wrong, a value is not finite or the vector is (close to) zero.
    """
    vector = check_array(value, name, (dim,))
    norm = np.linalg.norm(vector)
    if norm < 1e-12:
        raise ValueError(f"Expected `{name}` to be a non-zero vector, got {vector.tolist()}")
    return vector / norm


def check_rng(rng, name="rng"):
    """Turn ``rng`` (None, an integer seed, a SeedSequence or a Generator) into a Generator.

    The course's convention for anything random: ``rng=None`` as the default and
    ``rng = check_rng(rng)`` first, so that a wrong seed (a float, NaN, a string)
    raises an error naming the argument instead of NumPy's message about entropy.

    Raises
    ------
    TypeError
        If ``rng`` is none of the accepted kinds (a bool or a float seed included).
    ValueError
        If an integer seed is negative.

    Examples
    --------
    >>> check_rng(3).integers(10) == check_rng(3).integers(10)
    np.True_
    """
    if rng is None or isinstance(rng, (np.random.Generator, np.random.SeedSequence)):
        return np.random.default_rng(rng)
    if isinstance(rng, np.random.BitGenerator):
        return np.random.Generator(rng)
    if isinstance(rng, numbers.Integral) and not isinstance(rng, bool):
        if rng < 0:
            raise ValueError(f"Expected `{name}` to be a non-negative integer seed, got {rng}")
        return np.random.default_rng(int(rng))
    raise TypeError(
        f"Expected `{name}` to be None, a non-negative integer seed or a numpy.random.Generator, "
        f"got {type(rng).__name__}")
