"""Assertion helpers shared by ``tests/``, visible exercise tests and hidden tests.

Each helper raises ``AssertionError`` with a readable message. They are plain
functions over arrays so that the hardened grader can call them in its trusted
process on data that crossed the process boundary.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_scalar

__all__ = [
    "assert_array_close",
    "assert_does_not_use",
    "assert_quat_close",
    "assert_rotation_close",
]


def _numeric(value, what, err_msg):
    """``value`` as a numeric array, checked before any arithmetic (an AssertionError
    for text, objects or ragged lists: never a broadcast, never a huge temporary)."""
    try:
        array = np.asarray(value)
    except (ValueError, TypeError) as exc:
        raise AssertionError(f"{what} is not an array of numbers ({exc}). {err_msg}") from None
    if array.dtype.kind not in "biufc":
        raise AssertionError(f"{what} has dtype {array.dtype}, expected numbers. {err_msg}")
    return array


def assert_array_close(actual, desired, *, rtol=1e-7, atol=1e-9, err_msg=""):
    """Assert two arrays have the same shape and agree elementwise.

    Unlike ``numpy.testing.assert_allclose`` this never broadcasts: a result of
    the wrong shape or a non-numeric dtype fails before any arithmetic, even
    when it would broadcast against the expected one.

    Parameters
    ----------
    actual : array_like
        The computed result.
    desired : array_like
        The expected value (same shape).
    rtol, atol : float, optional (keyword only)
        Relative and absolute tolerances: ``|a - d| <= atol + rtol |d|``.
    err_msg : str, optional (keyword only)
        Appended to the failure message.

    Returns
    -------
    None
        The arrays agree.

    Raises
    ------
    AssertionError
        Naming the shapes, the dtype or the largest difference.
    ValueError
        If a tolerance is negative or not finite (the test's own mistake).
    TypeError
        If a tolerance is not a real number.

    See Also
    --------
    assert_quat_close, assert_rotation_close : rotations.
    numpy.testing.assert_allclose : the broadcasting original.
    docs/authoring-exercises.md : how exercises use these checks.

    Examples
    --------
    >>> assert_array_close(np.zeros((2, 3)), np.zeros((2, 3)))
    >>> assert_array_close(np.zeros((4, 1, 1)), np.zeros((2, 3)))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    AssertionError: shape mismatch: got (4, 1, 1), expected (2, 3)...
    """
    rtol = check_scalar(rtol, "rtol", low=0.0)
    atol = check_scalar(atol, "atol", low=0.0)
    desired = _numeric(desired, "the expected value", err_msg)
    actual = _numeric(actual, "the result", err_msg)
    if actual.shape != desired.shape:
        raise AssertionError(f"shape mismatch: got {actual.shape}, expected {desired.shape}. {err_msg}")
    np.testing.assert_allclose(actual, desired, rtol=rtol, atol=atol, err_msg=err_msg)


def assert_does_not_use(func, forbidden=("scipy.spatial.transform", "animlib.rotations")):
    """Assert a function neither imports nor references the ``forbidden`` modules.

    An exercise groundrule check, not a sandbox. It fails when ``func`` itself comes
    from a forbidden module, when its code (or the code of functions it defines)
    imports one, names all parts of one (``scipy.spatial.transform.Rotation``), or
    uses a global bound to a forbidden module or to an object defined there; plain
    functions it calls from its own module are checked the same way.

    Parameters
    ----------
    func : callable
        The function to inspect (typically a student's solution).
    forbidden : sequence of str, optional
        Dotted module names; their submodules are forbidden too.

    Returns
    -------
    None
        ``func`` uses none of the ``forbidden`` modules.

    Raises
    ------
    AssertionError
        Naming the function and the forbidden module it uses.

    See Also
    --------
    assert_array_close : the value check of an exercise.
    docs/authoring-exercises.md : how exercises use these checks.

    Examples
    --------
    >>> import numpy as np
    >>> def norm(v):
    ...     return np.sqrt(np.sum(np.square(v)))
    >>> assert_does_not_use(norm, forbidden=("scipy.linalg",))
    >>> from scipy import linalg
    >>> def norm2(v):
    ...     return linalg.norm(v)
    >>> assert_does_not_use(norm2, forbidden=("scipy.linalg",))
    Traceback (most recent call last):
    ...
    AssertionError: norm2 uses scipy.linalg (through `linalg`), which the groundrules forbid
    """
    import types

    def banned(module_name):
        for name in forbidden:
            if isinstance(module_name, str) and (module_name == name or module_name.startswith(name + ".")):
                return name
        return None

    def names_of(code):
        names = set(code.co_names)
        for const in code.co_consts:
            if isinstance(const, types.CodeType):
                names |= names_of(const)
        return names

    label = getattr(func, "__qualname__", repr(func))
    hit = banned(getattr(func, "__module__", None))
    if hit:
        raise AssertionError(f"{label} comes from {hit}, which the groundrules forbid")
    seen = set()
    todo = [func]
    while todo:
        current = todo.pop()
        code = getattr(current, "__code__", None)
        if code is None or id(code) in seen:
            continue
        seen.add(id(code))
        names = names_of(code)
        scope = getattr(current, "__globals__", {})
        for name in forbidden:
            if name in names or set(name.split(".")) <= names:
                raise AssertionError(f"{label} uses {name}, which the groundrules forbid")
        for name in sorted(names):
            value = scope.get(name)
            if value is None:
                continue
            owner = value.__name__ if isinstance(value, types.ModuleType) else getattr(value, "__module__", None)
            hit = banned(owner)
            if hit:
                raise AssertionError(f"{label} uses {hit} (through `{name}`), which the groundrules forbid")
            if isinstance(value, types.FunctionType) and value.__globals__ is scope:
                todo.append(value)


def assert_quat_close(actual, desired, *, atol=1e-9, err_msg=""):
    """Assert quaternions ``(..., 4)`` describe the same rotations, up to the sign ``q ~ -q``.

    Shapes must match exactly; each quaternion is compared with ``desired`` and
    with ``-desired`` and the closer one must agree within ``atol``.

    Parameters
    ----------
    actual : array_like, shape (..., 4)
        Computed quaternions ``(w, x, y, z)``.
    desired : array_like, shape (..., 4)
        Expected quaternions (same shape).
    atol : float, optional (keyword only)
        Largest accepted component difference (after choosing the sign).
    err_msg : str, optional (keyword only)
        Appended to the failure message.

    Returns
    -------
    None
        The rotations agree.

    Raises
    ------
    AssertionError
        If an input is not numeric, the shapes differ or do not end in 4, or a
        quaternion differs from both ``desired`` and ``-desired`` by more than
        ``atol`` (naming the batch index).
    ValueError
        If ``atol`` is negative or not finite (the test's own mistake).
    TypeError
        If ``atol`` is not a real number.

    See Also
    --------
    assert_rotation_close : the same for matrices.
    animlib.rotations.quat_angle_between : the angle between two rotations.
    docs/authoring-exercises.md : how exercises use these checks.

    Examples
    --------
    >>> assert_quat_close([[1.0, 0.0, 0.0, 0.0]], [[-1.0, 0.0, 0.0, 0.0]])   # q ~ -q passes
    >>> assert_quat_close([1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0])
    Traceback (most recent call last):
    ...
    AssertionError: quaternions differ (up to sign) by 1 > atol=1e-09 at batch index (): got [1. 0. 0. 0.], expected +-[0. 1. 0. 0.]. 
    """
    atol = check_scalar(atol, "atol", low=0.0)
    actual = _numeric(actual, "the result", err_msg)
    desired = _numeric(desired, "the expected value", err_msg)
    if actual.shape != desired.shape or actual.shape[-1:] != (4,):
        raise AssertionError(
            f"shape mismatch: got {actual.shape}, expected {desired.shape} (..., 4). {err_msg}")
    actual = actual.astype(np.result_type(actual.dtype, np.float64))
    desired = desired.astype(np.result_type(desired.dtype, np.float64))
    err = np.minimum(np.max(np.abs(actual - desired), axis=-1),
                     np.max(np.abs(actual + desired), axis=-1))
    if not np.all(err <= atol):
        worst = np.unravel_index(np.nanargmax(np.where(np.isnan(err), np.inf, err)), err.shape)
        raise AssertionError(
            f"quaternions differ (up to sign) by {float(err[worst]):.3g} > atol={atol:g} at "
            f"batch index {worst}: got {actual[worst]}, expected +-{desired[worst]}. {err_msg}")


def assert_rotation_close(actual, desired, *, atol=1e-9, err_msg=""):
    """Assert rotation matrices ``(..., 3, 3)`` agree elementwise within ``atol`` (same shape).

    Parameters
    ----------
    actual : array_like, shape (..., 3, 3)
        Computed rotation matrices.
    desired : array_like, shape (..., 3, 3)
        Expected matrices (same shape).
    atol : float, optional (keyword only)
        Largest accepted entry difference.
    err_msg : str, optional (keyword only)
        Appended to the failure message.

    Returns
    -------
    None
        The matrices agree.

    Raises
    ------
    AssertionError
        If an input is not numeric, the shapes differ or do not end in
        ``(3, 3)``, or an entry differs by more than ``atol`` (naming the batch
        index).
    ValueError
        If ``atol`` is negative or not finite (the test's own mistake).
    TypeError
        If ``atol`` is not a real number.

    See Also
    --------
    assert_quat_close : the same for quaternions.
    assert_array_close : plain arrays.
    docs/authoring-exercises.md : how exercises use these checks.

    Examples
    --------
    >>> import numpy as np
    >>> assert_rotation_close(np.eye(3), np.eye(3) + 1e-12)
    >>> assert_rotation_close(np.eye(3), np.eye(3)[::-1])
    Traceback (most recent call last):
    ...
    AssertionError: rotation matrices differ by 1 > atol=1e-09 at batch index (). 
    """
    atol = check_scalar(atol, "atol", low=0.0)
    actual = _numeric(actual, "the result", err_msg)
    desired = _numeric(desired, "the expected value", err_msg)
    if actual.shape != desired.shape or actual.shape[-2:] != (3, 3):
        raise AssertionError(
            f"shape mismatch: got {actual.shape}, expected {desired.shape} (..., 3, 3). {err_msg}")
    actual = actual.astype(np.result_type(actual.dtype, np.float64))
    desired = desired.astype(np.result_type(desired.dtype, np.float64))
    err = np.max(np.abs(actual - desired), axis=(-2, -1))
    if not np.all(err <= atol):
        worst = np.unravel_index(np.nanargmax(np.where(np.isnan(err), np.inf, err)), err.shape)
        raise AssertionError(
            f"rotation matrices differ by {float(err[worst]):.3g} > atol={atol:g} at batch "
            f"index {worst}. {err_msg}")
