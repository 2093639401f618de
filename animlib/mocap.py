r"""Motion capture clean-up (运动捕获): marker jitter and dropouts, gap filling, zero-phase filtering.

An optical capture system triangulates every marker in every frame, and two defects
dominate its raw output:

* **jitter** (抖动): a few millimetres of triangulation noise in every frame, close to
  white noise;
* **dropouts** (丢失): runs of frames where a marker is hidden from too many cameras and
  has no position at all (stored here as NaN).

The usual clean-up fills each gap by interpolation over time (linear, or a cubic
spline through the frames that were seen) and then removes the jitter with a
zero-phase low-pass filter: a Butterworth filter of order :math:`n` and cut-off
:math:`f_c` run forwards and backwards (``scipy.signal.sosfiltfilt``), whose gain is

.. math::

    |H(f)|^2 = \frac{1}{1 + (f / f_c)^{2n}} \quad\text{(analogue prototype, squared by
    the two passes)},

so slow body motion (a few Hz) passes and the white noise above :math:`f_c` is
removed, with no time lag. Filtering knows nothing about contacts: a foot that rests on
the floor comes out sliding and dipping, the foot skate that retargeting
(:mod:`animlib.retarget`) removes.

Positions are arrays of shape ``(F, ..., 3)``: frames first, then any markers, then
x, y, z in metres (z up). The chapter notebook is ``course/12_motion.ipynb``.
"""

from __future__ import annotations

import numpy as np
from scipy import interpolate, signal

from animlib._validation import check_array, check_rng, check_scalar

__all__ = ["add_capture_noise", "fill_gaps", "lowpass_filter", "clean_markers"]


def _check_positions(positions, name="positions", finite=True):
    p = check_array(positions, name, finite=False)
    if p.ndim < 2 or p.shape[-1] != 3:
        raise ValueError(f"Expected `{name}` to have shape (F, ..., 3), got {p.shape}")
    if finite and not np.all(np.isfinite(p)):
        raise ValueError(f"Expected `{name}` to be finite (fill the gaps first: fill_gaps), got NaN or inf")
    if not finite and np.any(np.isinf(p)):
        raise ValueError(f"Expected `{name}` to hold finite values or NaN (a gap), got inf")
    return p


def add_capture_noise(positions, *, jitter=0.005, n_gaps=3, gap_frames=(8, 20), margin=10, rng=None):
    r"""Positions as a capture system would record them: white jitter and dropouts (NaN gaps).

    Every coordinate gets independent Gaussian noise of standard deviation ``jitter``;
    then ``n_gaps`` runs of frames (distinct starts in ``[margin, F - margin - high)``,
    lengths drawn from ``[low, high)`` of ``gap_frames``) lose their positions (all
    markers and coordinates of those frames become NaN, as when a marker set is
    occluded).

    Parameters
    ----------
    positions : array_like, shape (F, ..., 3)
        The true marker positions, m.
    jitter : float
        Noise standard deviation, m (>= 0).
    n_gaps : int
        Number of dropouts (>= 0).
    gap_frames : (int, int)
        ``(low, high)``: a gap lasts ``low <= length < high`` frames (1 <= low < high).
    margin : int
        Frames at either end kept free of gaps (>= 1), so that every gap can be
        filled by interpolation.
    rng : None, int or numpy.random.Generator
        Random source (``np.random.default_rng(rng)``).

    Returns
    -------
    numpy.ndarray, shape (F, ..., 3)
        A new array; the input is not changed.

    Raises
    ------
    ValueError
        If ``positions`` has the wrong shape or is not finite, an argument is out of
        range, or the clip is too short for ``n_gaps`` gaps inside the margins.

    See Also
    --------
    fill_gaps, lowpass_filter, course/12_motion.ipynb

    Examples
    --------
    >>> true = np.zeros((100, 3))
    >>> noisy = add_capture_noise(true, jitter=0.01, n_gaps=2, rng=0)
    >>> int(np.isnan(noisy[:, 0]).sum()) >= 16
    True
    """
    p = _check_positions(positions)
    jitter = check_scalar(jitter, "jitter", low=0.0)
    n_gaps = check_scalar(n_gaps, "n_gaps", low=0, integer=True)
    margin = check_scalar(margin, "margin", low=1, integer=True)
    if len(gap_frames) != 2:
        raise ValueError(f"Expected `gap_frames` to be (low, high), got {gap_frames!r}")
    low = check_scalar(gap_frames[0], "gap_frames", low=1, integer=True)
    high = check_scalar(gap_frames[1], "gap_frames", low=low + 1, integer=True)
    rng = check_rng(rng)
    n_frames = len(p)
    candidates = np.arange(margin, n_frames - margin - high)
    if len(candidates) < n_gaps:
        raise ValueError(f"Expected `positions` with enough frames for {n_gaps} gaps of up to {high - 1} frames "
                         f"inside margins of {margin}, got {n_frames} frames")
    captured = p + rng.normal(scale=jitter, size=p.shape)
    for start in rng.choice(candidates, n_gaps, replace=False):  # a few gaps, drawn in turn
        captured[start:start + rng.integers(low, high)] = np.nan
    return captured


def fill_gaps(positions, times=None, *, method="linear"):
    r"""Fill dropouts (NaN frames) by interpolation over time, per marker and coordinate.

    ``"linear"`` joins the last frame before a gap to the first after it by a straight
    line (``numpy.interp``: exact for positions linear in time); ``"cubic"`` passes a
    cubic spline through all the frames that were seen (``scipy.interpolate.CubicSpline``,
    not-a-knot ends: exact for positions cubic in time). Frames before the first or
    after the last seen one hold that value (``"linear"``) or extrapolate the end
    polynomial (``"cubic"``).

    Parameters
    ----------
    positions : array_like, shape (F, ..., 3)
        Marker positions with NaN where a marker was not seen, m.
    times : array_like, shape (F,), optional
        Strictly increasing sample times, s (default: frame numbers).
    method : {"linear", "cubic"}

    Returns
    -------
    numpy.ndarray, shape (F, ..., 3)
        Finite positions; the frames that were seen are unchanged.

    Raises
    ------
    ValueError
        If the shapes disagree, ``times`` is not increasing, a marker coordinate has
        fewer than 2 seen frames (4 for ``"cubic"``), or ``method`` is unknown.

    See Also
    --------
    add_capture_noise, lowpass_filter, course/12_motion.ipynb

    Examples
    --------
    >>> p = np.array([[0.0, 0, 0], [np.nan, np.nan, np.nan], [2.0, 0, 4.0]])
    >>> fill_gaps(p)[1].tolist()
    [1.0, 0.0, 2.0]
    """
    p = _check_positions(positions, finite=False)
    if method not in ("linear", "cubic"):
        raise ValueError(f"Expected `method` to be 'linear' or 'cubic', got {method!r}")
    n_frames = len(p)
    t = (np.arange(n_frames, dtype=float) if times is None
         else check_array(times, "times", shape=(n_frames,)))
    if np.any(np.diff(t) <= 0):
        raise ValueError("Expected `times` to be strictly increasing, got a non-increasing step")
    flat = p.reshape(n_frames, -1)
    seen = np.isfinite(flat)
    needed = 2 if method == "linear" else 4
    counts = seen.sum(axis=0)
    if np.any(counts < needed):
        raise ValueError(f"Expected every marker coordinate of `positions` to be seen in >= {needed} frames "
                         f"for method={method!r}, got {int(counts.min())}")
    filled = flat.copy()
    # Columns are filled one by one: each has its own seen frames (a loop over markers x 3, not over frames).
    for column in np.flatnonzero(~seen.all(axis=0)):
        ok = seen[:, column]
        if method == "linear":
            filled[~ok, column] = np.interp(t[~ok], t[ok], flat[ok, column])
        else:
            filled[~ok, column] = interpolate.CubicSpline(t[ok], flat[ok, column])(t[~ok])
    return filled.reshape(p.shape)


def lowpass_filter(positions, cutoff, frame_time, *, order=4):
    r"""Zero-phase Butterworth low-pass filter over time (the jitter remover).

    The filter of order ``order`` and cut-off ``cutoff`` (Hz) is run forwards and
    backwards (``scipy.signal.sosfiltfilt``, second-order sections): no time lag, gain
    :math:`|H(f)|^2` (1 at 0 Hz, 1/2 at ``cutoff`` for the squared Butterworth).

    Parameters
    ----------
    positions : array_like, shape (F, ..., 3)
        Finite marker positions, m (fill gaps first with :func:`fill_gaps`).
    cutoff : float
        Cut-off frequency, Hz, ``0 < cutoff < 1 / (2 frame_time)`` (the Nyquist frequency).
    frame_time : float
        Seconds per frame (> 0).
    order : int
        Filter order (>= 1).

    Returns
    -------
    numpy.ndarray, shape (F, ..., 3)

    Raises
    ------
    ValueError
        If ``positions`` has the wrong shape, is not finite or is too short for the
        filter's padding, or ``cutoff`` is not below the Nyquist frequency.

    See Also
    --------
    fill_gaps, clean_markers, course/12_motion.ipynb

    Examples
    --------
    >>> still = np.ones((50, 3))                       # a constant passes unchanged
    >>> bool(np.allclose(lowpass_filter(still, 6.0, 1 / 120), 1.0))
    True
    """
    p = _check_positions(positions)
    frame_time = check_scalar(frame_time, "frame_time", low=0.0, low_inclusive=False)
    nyquist = 0.5 / frame_time
    cutoff = check_scalar(cutoff, "cutoff", low=0.0, high=nyquist, low_inclusive=False, high_inclusive=False)
    order = check_scalar(order, "order", low=1, integer=True)
    sections = signal.butter(order, cutoff, fs=1.0 / frame_time, output="sos")
    padding = 3 * (2 * len(sections) + 1)          # sosfiltfilt's default pad length
    if len(p) <= padding:
        raise ValueError(f"Expected `positions` with more than {padding} frames for an order-{order} filter, "
                         f"got {len(p)}")
    return signal.sosfiltfilt(sections, p, axis=0)


def clean_markers(positions, frame_time, *, cutoff=6.0, order=4, method="linear"):
    """The usual capture clean-up: :func:`fill_gaps`, then :func:`lowpass_filter`.

    Parameters
    ----------
    positions : array_like, shape (F, ..., 3)
        Captured marker positions, NaN in the dropouts, m.
    frame_time : float
        Seconds per frame (> 0).
    cutoff : float
        Cut-off frequency, Hz (human motion has little energy above a few Hz).
    order : int
        Butterworth order.
    method : {"linear", "cubic"}
        Gap interpolation.

    Returns
    -------
    numpy.ndarray, shape (F, ..., 3)

    Raises
    ------
    ValueError
        As :func:`fill_gaps` and :func:`lowpass_filter`.

    See Also
    --------
    add_capture_noise, course/12_motion.ipynb

    Examples
    --------
    >>> t = np.arange(240) / 120
    >>> true = np.stack([t, 0 * t, 0.1 * np.sin(2 * np.pi * t)], axis=1)
    >>> captured = add_capture_noise(true, jitter=0.005, rng=1)
    >>> cleaned = clean_markers(captured, 1 / 120)
    >>> bool(np.sqrt(np.mean((cleaned - true) ** 2)) < 0.005)
    True
    """
    frame_time = check_scalar(frame_time, "frame_time", low=0.0, low_inclusive=False)
    p = _check_positions(positions, finite=False)
    times = np.arange(len(p)) * frame_time
    return lowpass_filter(fill_gaps(p, times, method=method), cutoff, frame_time, order=order)
