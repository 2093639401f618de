"""The one progress-bar helper of :mod:`animlib` (private).

Long loops (time stepping, batched solves, grading) show a ``tqdm.auto`` bar
when the caller passes ``progress=True``. Bars are closed when the loop ends
and not left behind (``leave=False``), so notebook outputs stay clean.
"""

from __future__ import annotations

__all__ = ["progress_range", "progress_iter"]


def progress_iter(iterable, progress=False, *, total=None, desc=None, unit="it"):
    """Wrap ``iterable`` in a transient tqdm bar when ``progress`` is true.

    Parameters
    ----------
    iterable : iterable
    progress : bool or dict
        ``False``: no bar. ``True``: a bar. A dict: a bar with these extra
        keyword arguments for ``tqdm`` (e.g. ``{"leave": True}``).
    total : int, optional
    desc, unit : str, optional

    Examples
    --------
    >>> list(progress_iter(range(3)))
    [0, 1, 2]
    """
    if not progress:
        return iterable
    from tqdm.auto import tqdm

    options = {"total": total, "desc": desc, "unit": unit, "leave": False}
    if isinstance(progress, dict):
        options.update(progress)
    return tqdm(iterable, **options)


def progress_range(n, progress=False, *, desc=None, unit="step"):
    """``range(n)`` with an optional transient tqdm bar (see :func:`progress_iter`).

    Examples
    --------
    >>> sum(progress_range(4))
    6
    """
    return progress_iter(range(n), progress, total=n, desc=desc, unit=unit)
