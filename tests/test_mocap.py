"""Motion capture clean-up: capture noise, gap filling and zero-phase filtering."""

import numpy as np
import pytest
from scipy import signal

from animlib.mocap import add_capture_noise, clean_markers, fill_gaps, lowpass_filter
from animlib.retarget import make_planted_walk
from animlib.skeleton import clip_forward_kinematics


@pytest.fixture(scope="module")
def capture():
    """Markers of a 120 Hz walk (every joint a marker), frame time."""
    walk = make_planted_walk(cycles=2, fps=120)
    return clip_forward_kinematics(walk)[1], walk.frame_time


def _rms(error):
    return float(np.sqrt(np.mean(np.sum(error**2, axis=-1))))


def test_capture_noise_has_the_requested_jitter_and_gaps(capture):
    """Jitter has the requested spread; gaps are whole frames of the requested lengths; the input is kept."""
    positions, _ = capture
    original = positions.copy()
    noisy = add_capture_noise(positions, jitter=0.004, n_gaps=3, gap_frames=(8, 20), rng=1)
    np.testing.assert_array_equal(positions, original)
    gone = np.isnan(noisy).any(axis=(1, 2))
    assert np.array_equal(gone, np.isnan(noisy).all(axis=(1, 2)))       # a dropout loses the whole frame
    edges = np.flatnonzero(np.diff(np.concatenate([[0], gone.astype(int), [0]])))
    lengths = edges[1::2] - edges[::2]
    assert 1 <= len(lengths) <= 3 and np.all(lengths >= 8) and lengths.sum() <= 3 * 19
    assert not gone[:10].any() and not gone[-10:].any()
    residual = (noisy - positions)[~gone]
    assert abs(residual.std() - 0.004) < 0.0002                         # ~30 000 samples: 0.5 % spread
    np.testing.assert_array_equal(add_capture_noise(positions, rng=5), add_capture_noise(positions, rng=5))


def test_linear_gap_filling_is_exact_for_a_linear_signal():
    """A marker moving at constant velocity is restored exactly by linear filling, uneven times too."""
    rng = np.random.default_rng(2)
    times = np.cumsum(rng.uniform(0.005, 0.02, size=80))
    velocity, start = rng.normal(size=(2, 3)), rng.normal(size=3)
    true = start + times[:, None, None] * velocity[None]                # (F, 2 markers, 3)
    gappy = true.copy()
    gappy[10:25, 0] = np.nan
    gappy[40:47] = np.nan
    np.testing.assert_allclose(fill_gaps(gappy, times), true, atol=1e-12)


def test_cubic_gap_filling_is_exact_for_a_cubic_signal():
    """A cubic-in-time trajectory is restored exactly by the cubic spline (not-a-knot), but not by lines."""
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 2.0, 60)
    coefficients = rng.normal(size=(4, 3))
    true = sum(coefficients[k] * t[:, None] ** k for k in range(4))
    gappy = true.copy()
    gappy[15:30] = np.nan
    np.testing.assert_allclose(fill_gaps(gappy, t, method="cubic"), true, atol=1e-10)
    assert np.abs(fill_gaps(gappy, t) - true).max() > 1e-3


def test_filling_keeps_the_seen_frames(capture):
    """Frames that were seen are returned unchanged by both methods."""
    positions, _ = capture
    noisy = add_capture_noise(positions, rng=4)
    seen = np.isfinite(noisy)
    for method in ("linear", "cubic"):
        filled = fill_gaps(noisy, method=method)
        assert np.all(np.isfinite(filled))
        np.testing.assert_array_equal(filled[seen], noisy[seen])


def test_filtering_removes_most_of_the_jitter(capture):
    """Filtered noisy markers are much closer to the clean clip than the noisy ones (gaps included)."""
    positions, frame_time = capture
    noisy = add_capture_noise(positions, jitter=0.005, n_gaps=0, rng=5)
    cleaned = lowpass_filter(noisy, 6.0, frame_time)
    assert _rms(cleaned - positions) < 0.4 * _rms(noisy - positions)
    captured = add_capture_noise(positions, jitter=0.005, n_gaps=3, rng=6)
    seen = np.isfinite(captured[:, 0, 0])
    cleaned = clean_markers(captured, frame_time)
    assert _rms((cleaned - positions)[seen]) < 0.5 * _rms((captured - positions)[seen])


def test_filter_gain_is_the_squared_butterworth_response():
    """A sine passes with the forward-backward gain |H(f)|^2 (SciPy's frequency response), a constant with 1."""
    frame_time, cutoff = 1 / 120, 6.0
    t = np.arange(2400) * frame_time
    sections = signal.butter(4, cutoff, fs=1 / frame_time, output="sos")
    for frequency in (2.0, 6.0, 9.0):
        wave = np.sin(2 * np.pi * frequency * t)
        markers = np.stack([wave, np.zeros_like(t), np.full_like(t, 0.3)], axis=1)
        filtered = lowpass_filter(markers, cutoff, frame_time)
        _, response = signal.sosfreqz(sections, worN=[frequency], fs=1 / frame_time)
        middle = slice(600, 1800)                                     # away from the edge transients
        gain = np.abs(filtered[middle, 0]).max() / np.abs(wave[middle]).max()
        np.testing.assert_allclose(gain, np.abs(response[0]) ** 2, rtol=2e-3)
        np.testing.assert_allclose(filtered[:, 2], 0.3, atol=1e-12)
    np.testing.assert_allclose(gain, 0.1, atol=0.1)                     # 9 Hz is mostly gone


def test_batch_equals_a_loop_over_markers(capture):
    """Filtering and filling several markers at once equal doing them one at a time."""
    positions, frame_time = capture
    noisy = add_capture_noise(positions[:, :4], rng=7)
    together = clean_markers(noisy, frame_time)
    for m in range(4):
        np.testing.assert_allclose(together[:, m], clean_markers(noisy[:, m], frame_time), atol=1e-12)


def test_bad_input_is_named():
    """Wrong shapes, gaps that do not fit, NaN into the filter, cut-offs above Nyquist: clear errors."""
    good = np.zeros((100, 3))
    with pytest.raises(ValueError, match=r"`positions` to have shape \(F, ..., 3\)"):
        fill_gaps(np.zeros((10, 2)))
    with pytest.raises(ValueError, match="`jitter`"):
        add_capture_noise(good, jitter=-1.0)
    with pytest.raises(ValueError, match="`gap_frames`"):
        add_capture_noise(good, gap_frames=(8, 8))
    with pytest.raises(ValueError, match="enough frames for 5 gaps"):
        add_capture_noise(np.zeros((30, 3)), n_gaps=5)
    gappy = good.copy()
    gappy[:99, 0] = np.nan
    with pytest.raises(ValueError, match=">= 2 frames"):
        fill_gaps(gappy)
    with pytest.raises(ValueError, match="`method`"):
        fill_gaps(good, method="quadratic")
    with pytest.raises(ValueError, match="`times` to be strictly increasing"):
        fill_gaps(good, np.zeros(100))
    with pytest.raises(ValueError, match="fill the gaps first"):
        lowpass_filter(gappy, 6.0, 1 / 120)
    with pytest.raises(ValueError, match="`cutoff`"):
        lowpass_filter(good, 60.0, 1 / 120)                            # the Nyquist frequency itself
    with pytest.raises(ValueError, match="`frame_time`"):
        lowpass_filter(good, 6.0, 0.0)
    with pytest.raises(ValueError, match="more than 15 frames"):
        lowpass_filter(np.zeros((15, 3)), 6.0, 1 / 120)
    with pytest.raises(ValueError, match="got inf"):
        fill_gaps(np.full((5, 3), np.inf))
