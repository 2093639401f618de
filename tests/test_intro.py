"""animlib.intro: temporal aliasing against a brute-force search, PCA against scikit-learn, tokens as a bijection."""

import numpy as np
import pytest
from sklearn.decomposition import PCA

from animlib import intro
from animlib.testing import assert_array_close


def test_apparent_speed_is_the_smallest_consistent_turn():
    """The apparent per-frame turn is the smallest of all turns that give the same picture."""
    rng = np.random.default_rng(1)
    fps, n = 24.0, 6
    omega = rng.uniform(-400, 400, 300)
    apparent = intro.apparent_angular_velocity(omega, fps, n) / fps
    candidates = omega[:, None] / fps + 2 * np.pi / n * np.arange(-200, 201)[None]
    best = candidates[np.arange(300), np.argmin(np.abs(candidates), axis=1)]
    assert_array_close(np.abs(apparent), np.abs(best), atol=1e-9)
    same_picture = np.cos(n * (apparent - omega / fps))
    assert_array_close(same_picture, np.ones(300), atol=1e-9)


def test_below_nyquist_the_motion_is_seen_correctly():
    """Below pi f / n the apparent velocity is the true one; at 2 pi f / n the wheel stands still."""
    fps, n = 30.0, 5
    omega = np.linspace(-0.99, 0.99, 51) * np.pi * fps / n
    assert_array_close(intro.apparent_angular_velocity(omega, fps, n), omega, atol=1e-9)
    assert abs(float(intro.apparent_angular_velocity(2 * np.pi * fps / n * 3, fps, n))) < 1e-9


def test_sampling_more_frames_samples_the_same_motion():
    """Frames at 12 fps are every other frame at 24 fps."""
    _, a24 = intro.sample_rotation(3.0, 2.0, 24)
    _, a12 = intro.sample_rotation(3.0, 2.0, 12)
    assert_array_close(a12, a24[::2], atol=1e-12)


def test_patch_pca_matches_scikit_learn():
    """Explained variance and reconstruction agree with sklearn's PCA on the same patches."""
    video = intro.toy_video(8, 16, rng=2)
    model = intro.fit_patch_pca(video, patch=4, n_components=5)
    rows = video.reshape(8, 4, 4, 4, 4).transpose(0, 1, 3, 2, 4).reshape(-1, 16)
    reference = PCA(n_components=5, svd_solver="full").fit(rows)
    assert abs(model.explained - reference.explained_variance_ratio_.sum()) < 1e-10
    ours = intro.decode_video(intro.encode_video(video, model), model)
    theirs = reference.inverse_transform(reference.transform(rows))
    theirs = theirs.reshape(8, 4, 4, 4, 4).transpose(0, 1, 3, 2, 4).reshape(8, 16, 16)
    assert_array_close(ours, theirs, atol=1e-10)


def test_tokens_are_a_rearrangement_with_positions():
    """Every latent value lands in exactly one token, and positions index the patch grid."""
    rng = np.random.default_rng(3)
    latent = rng.normal(size=(4, 6, 8, 3))
    tokens, positions = intro.spacetime_tokens(latent, (2, 3, 2))
    assert tokens.shape == (2 * 2 * 4, 2 * 3 * 2 * 3)
    assert_array_close(np.sort(tokens.ravel()), np.sort(latent.ravel()), atol=0)
    for token, (f, r, c) in zip(tokens, positions):
        block = latent[2 * f:2 * f + 2, 3 * r:3 * r + 3, 2 * c:2 * c + 2]
        assert_array_close(token, block.reshape(-1), atol=0)


def test_bad_inputs_name_the_argument():
    """Bad frame rates, shapes and patch sizes name the argument."""
    with pytest.raises(ValueError, match="`fps`"):
        intro.apparent_angular_velocity(1.0, 0.0)
    with pytest.raises(ValueError, match="`n_spokes` >= 1"):
        intro.apparent_angular_velocity(1.0, 24.0, 0)
    with pytest.raises(ValueError, match="divisible by `patch`"):
        intro.fit_patch_pca(np.zeros((2, 6, 6)), patch=4)
    with pytest.raises(ValueError, match="`n_components` <= 16"):
        intro.fit_patch_pca(np.zeros((2, 8, 8)), patch=4, n_components=17)
    with pytest.raises(TypeError, match="`model` to be a PatchPCA"):
        intro.encode_video(np.zeros((2, 8, 8)), None)
    with pytest.raises(ValueError, match="`latent` frames, rows and columns divisible"):
        intro.spacetime_tokens(np.zeros((3, 2, 2, 1)), (2, 1, 1))
    with pytest.raises(TypeError, match="`rng`"):
        intro.toy_video(2, 8, rng=1.5)
    with pytest.raises(ValueError, match="`patch` to be 3 positive integers"):
        intro.spacetime_tokens(np.zeros((2, 2, 2, 1)), (0, 1, 1))
