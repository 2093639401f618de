r"""What animation is (chapter 1): frames, frame rates, temporal aliasing and a toy of video tokens.

The review sheet's chapter 1 defines animation as still frames (帧) shown at
a number of frames per second so that persistence of vision (视觉残留) makes
them look like motion. Two computations make that concrete:

* sampling one motion at different frame rates (:func:`sample_rotation`) and
  the temporal aliasing it causes, the wagon-wheel effect
  (:func:`apparent_angular_velocity`): a wheel with ``n`` spokes looks the
  same after a turn of ``2 pi / n``, so the eye (and the camera) can only see
  the true per-frame turn modulo that angle;
* a toy of what the sheet says about Sora (时空词元, space-time tokens): a
  generated video (:func:`toy_video`) is compressed to a low-dimensional
  latent grid by PCA of small pixel patches (:func:`fit_patch_pca`,
  :func:`encode_video`, :func:`decode_video`) and the latent grid is cut
  into space-time patches, each tagged with its frame index and its row and
  column (:func:`spacetime_tokens`). Scope: this shows what the tokens *are*;
  it generates nothing. Sora itself learns the compression with a video
  autoencoder and generates tokens with a diffusion transformer; neither is
  reproduced here.

The chapter notebook is ``course/01_introduction.ipynb``.
"""

from __future__ import annotations

import numpy as np

from animlib._validation import check_array, check_rng, check_scalar, check_time_step

__all__ = [
    "sample_rotation",
    "apparent_angular_velocity",
    "toy_video",
    "PatchPCA",
    "fit_patch_pca",
    "encode_video",
    "decode_video",
    "spacetime_tokens",
]


def sample_rotation(angular_velocity, duration, fps, phase=0.0):
    """Frame times and wheel angles of a wheel turning at constant speed, shot at ``fps``.

    Parameters
    ----------
    angular_velocity : float
        True angular velocity (rad/s).
    duration : float
        Seconds (> 0).
    fps : float
        Frames per second (> 0).
    phase : float, optional
        Angle at ``t = 0`` (rad).

    Returns
    -------
    times : numpy.ndarray, shape (n,)
        Frame times (s), ``n = floor(duration * fps) + 1``.
    angles : numpy.ndarray, shape (n,)
        Wheel angle at each frame (rad, not wrapped).

    Raises
    ------
    ValueError
        If ``duration`` or ``fps`` is not positive or a value is not finite.
    TypeError
        If an argument is not a real number.

    See Also
    --------
    apparent_angular_velocity : what a viewer sees of these frames.
    course/01_introduction.ipynb : frame rates, aliasing and video latents (sheet chapter 1).

    Examples
    --------
    >>> t, a = sample_rotation(np.pi, 1.0, 2)
    >>> a.tolist()
    [0.0, 1.5707963267948966, 3.141592653589793]
    """
    omega = check_scalar(angular_velocity, "angular_velocity")
    duration = check_time_step(duration, "duration")
    fps = check_time_step(fps, "fps")
    phase = check_scalar(phase, "phase")
    n = int(np.floor(duration * fps + 1e-9)) + 1
    times = np.arange(n) / fps
    return times, phase + omega * times


def apparent_angular_velocity(angular_velocity, fps, n_spokes=1):
    r"""The angular velocity a viewer sees when a wheel of ``n`` identical spokes is filmed at ``fps``.

    Between frames the wheel turns :math:`\Delta = \omega / f`. Its picture
    repeats every :math:`2\pi/n`, so the smallest turn consistent with two
    frames is :math:`\Delta` wrapped into :math:`(-\pi/n, \pi/n]`:

    .. math:: \omega_{apparent} = f \cdot \mathrm{wrap}_{2\pi/n}(\omega / f).

    When :math:`|\omega| < \pi f / n` (the Nyquist limit of the spokes) the
    motion is seen correctly; above it the wheel seems to slow down, stop
    (:math:`\omega = 2\pi f k / n`) or turn backwards: the wagon-wheel effect.

    Parameters
    ----------
    angular_velocity : array_like, shape (...)
        True angular velocities (rad/s).
    fps : float
        Frame rate (> 0).
    n_spokes : int, optional
        Number of identical spokes (>= 1).

    Returns
    -------
    numpy.ndarray, shape (...)
        Apparent angular velocities (rad/s), in ``(-pi f / n, pi f / n]``.

    Raises
    ------
    ValueError
        If ``angular_velocity`` is not finite, ``fps <= 0`` or ``n_spokes < 1``.
    TypeError
        If ``n_spokes`` is not an integer or an input is not numeric.

    See Also
    --------
    sample_rotation : the frames of a turning wheel.
    course/01_introduction.ipynb : frame rates, aliasing and video latents (sheet chapter 1).

    Examples
    --------
    >>> fps, n = 24.0, 8
    >>> float(apparent_angular_velocity(2 * np.pi * fps / n, fps, n))  # one spoke gap per frame: stands still
    0.0
    """
    omega = check_array(angular_velocity, "angular_velocity")
    fps = check_time_step(fps, "fps")
    n = check_scalar(n_spokes, "n_spokes", low=1, integer=True)
    period = 2.0 * np.pi / n
    step = omega / fps
    wrapped = step - period * np.ceil(step / period - 0.5)   # into (-period/2, period/2]
    wrapped = np.where(np.isclose(np.abs(wrapped), period / 2) & (wrapped < 0), -wrapped, wrapped)
    return wrapped * fps


def toy_video(n_frames=16, size=32, n_blobs=3, rng=None):
    """A small generated grey-scale video: Gaussian blobs moving on straight lines (values in [0, 1]).

    Parameters
    ----------
    n_frames : int, optional
        Frames (>= 1).
    size : int, optional
        Height and width in pixels (>= 4).
    n_blobs : int, optional
        Number of blobs (>= 1).
    rng : int or numpy.random.Generator, optional
        Seed of the blobs' starts, velocities and sizes.

    Returns
    -------
    numpy.ndarray, shape (n_frames, size, size)
        Grey values in ``[0, 1]``, frame-major.

    Raises
    ------
    ValueError
        If ``n_frames < 1``, ``size < 4``, ``n_blobs < 1`` or ``rng`` is a
        negative seed.
    TypeError
        If a count is not an integer or ``rng`` is not a seed or a Generator.

    See Also
    --------
    fit_patch_pca : compress the video.
    course/01_introduction.ipynb : frame rates, aliasing and video latents (sheet chapter 1).

    Examples
    --------
    >>> toy_video(4, 8, rng=0).shape
    (4, 8, 8)
    """
    n_frames = check_scalar(n_frames, "n_frames", low=1, integer=True)
    size = check_scalar(size, "size", low=4, integer=True)
    n_blobs = check_scalar(n_blobs, "n_blobs", low=1, integer=True)
    rng = check_rng(rng)
    start = rng.uniform(0.2, 0.8, size=(n_blobs, 2)) * size
    velocity = rng.uniform(-0.6, 0.6, size=(n_blobs, 2)) * size / max(n_frames, 1)
    sigma = rng.uniform(0.06, 0.12, size=n_blobs) * size
    t = np.arange(n_frames)[:, None, None]
    centres = start[None] + t * velocity[None]                        # (T, blobs, 2)
    rows, cols = np.mgrid[0:size, 0:size]
    d2 = ((rows[None, None] - centres[..., 0, None, None]) ** 2
          + (cols[None, None] - centres[..., 1, None, None]) ** 2)   # (T, blobs, H, W)
    video = np.exp(-d2 / (2 * sigma[None, :, None, None] ** 2)).sum(axis=1)
    return np.clip(video, 0.0, 1.0)


class PatchPCA:
    """A PCA compression of ``p x p`` pixel patches (built by :func:`fit_patch_pca`).

    Attributes
    ----------
    patch : int
        Patch side in pixels.
    mean : numpy.ndarray, shape (p * p,)
        Mean patch (flattened row-major).
    components : numpy.ndarray, shape (c, p * p)
        Orthonormal principal directions.
    explained : float
        Fraction of the patches' variance the ``c`` components keep.

    See Also
    --------
    fit_patch_pca : fit one.
    encode_video, decode_video : use one.
    course/01_introduction.ipynb : frame rates, aliasing and video latents (sheet chapter 1).
    """

    def __init__(self, patch, mean, components, explained):
        self.patch = patch
        self.mean = mean
        self.components = components
        self.explained = explained

    def __repr__(self):
        return (f"PatchPCA(patch={self.patch}, components={self.components.shape[0]}, "
                f"explained={self.explained:.3f})")


def _check_video(video, patch):
    video = check_array(video, "video", (None, None, None))
    _, height, width = video.shape
    if height % patch or width % patch:
        raise ValueError(
            f"Expected `video` height and width divisible by `patch` = {patch}, got {video.shape}")
    return video


def _patches(video, patch):
    t, h, w = video.shape
    blocks = video.reshape(t, h // patch, patch, w // patch, patch).transpose(0, 1, 3, 2, 4)
    return blocks.reshape(t, h // patch, w // patch, patch * patch)


def fit_patch_pca(video, patch=4, n_components=4):
    """Fit a PCA (by SVD) to all ``patch x patch`` pixel blocks of a video.

    Parameters
    ----------
    video : array_like, shape (T, H, W)
        H and W divisible by ``patch``.
    patch : int, optional
        Block side (>= 1).
    n_components : int, optional
        Latent channels ``c``, ``1 <= c <= patch ** 2``.

    Returns
    -------
    PatchPCA
        The mean patch, the ``c`` principal directions and the fraction of variance they keep.

    Raises
    ------
    ValueError
        If ``video`` is not ``(T, H, W)`` with ``H`` and ``W`` divisible by
        ``patch``, a value is not finite, ``patch < 1`` or ``n_components``
        outside ``[1, patch ** 2]``.
    TypeError
        If ``patch`` or ``n_components`` is not an integer.

    See Also
    --------
    encode_video, decode_video : the two directions.
    sklearn.decomposition.PCA : the same analysis.
    course/01_introduction.ipynb : frame rates, aliasing and video latents (sheet chapter 1).

    Examples
    --------
    >>> model = fit_patch_pca(toy_video(4, 8, rng=0), patch=4, n_components=16)
    >>> round(model.explained, 9)
    1.0
    """
    patch = check_scalar(patch, "patch", low=1, integer=True)
    video = _check_video(video, patch)
    c = check_scalar(n_components, "n_components", low=1, high=patch * patch, integer=True)
    rows = _patches(video, patch).reshape(-1, patch * patch)
    mean = rows.mean(axis=0)
    _, singular, vt = np.linalg.svd(rows - mean, full_matrices=False)
    energy = singular ** 2
    explained = float(energy[:c].sum() / energy.sum()) if energy.sum() > 0 else 1.0
    return PatchPCA(patch, mean, vt[:c], explained)


def _check_model(model):
    if not isinstance(model, PatchPCA):
        raise TypeError(f"Expected `model` to be a PatchPCA (from fit_patch_pca), got {type(model).__name__}")
    return model


def encode_video(video, model):
    """Encode a video into the latent grid ``(T, H/p, W/p, c)`` of a :class:`PatchPCA`.

    Parameters
    ----------
    video : array_like, shape (T, H, W)
        Grey-scale frames, ``H`` and ``W`` divisible by ``model.patch``.
    model : PatchPCA
        The patch compression.

    Returns
    -------
    numpy.ndarray, shape (T, H / p, W / p, c)
        The latent grid: ``c`` PCA coefficients per ``p x p`` patch.

    Raises
    ------
    TypeError
        If ``model`` is not a `PatchPCA`.
    ValueError
        If ``video`` is not ``(T, H, W)`` with sides divisible by ``p`` or is not
        finite.

    See Also
    --------
    decode_video : the inverse (up to the PCA error).
    spacetime_tokens : tokens of the latent grid.
    course/01_introduction.ipynb : frame rates, aliasing and video latents (sheet chapter 1).

    Examples
    --------
    >>> video = toy_video(4, 8, rng=0)
    >>> encode_video(video, fit_patch_pca(video, 4, 3)).shape
    (4, 2, 2, 3)
    """
    model = _check_model(model)
    video = _check_video(video, model.patch)
    return (_patches(video, model.patch) - model.mean) @ model.components.T


def decode_video(latent, model):
    """Decode a latent grid ``(T, h, w, c)`` back to pixels ``(T, h p, w p)`` (the PCA reconstruction).

    Parameters
    ----------
    latent : array_like, shape (T, h, w, c)
        A latent grid from `encode_video`.
    model : PatchPCA
        The patch compression.

    Returns
    -------
    numpy.ndarray, shape (T, h p, w p)
        The reconstructed frames.

    Raises
    ------
    TypeError
        If ``model`` is not a `PatchPCA`.
    ValueError
        If ``latent`` does not have ``c`` channels or is not finite.

    See Also
    --------
    encode_video : the forward direction.
    course/01_introduction.ipynb : frame rates, aliasing and video latents (sheet chapter 1).

    Examples
    --------
    >>> video = toy_video(4, 8, rng=0)
    >>> model = fit_patch_pca(video, 4, 16)
    >>> bool(np.allclose(decode_video(encode_video(video, model), model), video))
    True
    """
    model = _check_model(model)
    c = model.components.shape[0]
    latent = check_array(latent, "latent", (None, None, None, c))
    t, h, w, _ = latent.shape
    p = model.patch
    blocks = (latent @ model.components + model.mean).reshape(t, h, w, p, p)
    return blocks.transpose(0, 1, 3, 2, 4).reshape(t, h * p, w * p)


def spacetime_tokens(latent, patch=(2, 2, 2)):
    """Cut a latent grid into space-time patches: the tokens and their (frame, row, column) positions.

    Parameters
    ----------
    latent : array_like, shape (T, h, w, c)
        Latent grid; ``T, h, w`` divisible by the patch sizes.
    patch : tuple of 3 int, optional
        ``(pt, ph, pw)``: frames, rows and columns per token.

    Returns
    -------
    tokens : numpy.ndarray, shape (N, pt * ph * pw * c)
        One flattened space-time patch per row, ``N = (T/pt)(h/ph)(w/pw)``,
        in frame-major order.
    positions : numpy.ndarray, shape (N, 3)
        Integer ``(frame, row, column)`` index of each token's patch: the
        "time and space" a space-time token records.

    Raises
    ------
    ValueError
        If ``latent`` is not 4-D or finite, ``patch`` is not 3 positive
        integers, or a side is not divisible by its patch size.

    See Also
    --------
    encode_video : the latent grid.
    course/01_introduction.ipynb : frame rates, aliasing and video latents (sheet chapter 1).

    Examples
    --------
    >>> tokens, positions = spacetime_tokens(np.zeros((4, 2, 2, 3)), (2, 1, 1))
    >>> tokens.shape, positions[:2].tolist()
    ((8, 6), [[0, 0, 0], [0, 0, 1]])
    """
    latent = check_array(latent, "latent", (None, None, None, None))
    sizes = check_array(patch, "patch", (3,), dtype=None)
    if not np.issubdtype(sizes.dtype, np.integer) or np.any(sizes < 1):
        raise ValueError(f"Expected `patch` to be 3 positive integers, got {patch!r}")
    pt, ph, pw = (int(s) for s in sizes)
    t, h, w, c = latent.shape
    if t % pt or h % ph or w % pw:
        raise ValueError(
            f"Expected `latent` frames, rows and columns divisible by `patch` {tuple(sizes.tolist())}, "
            f"got {latent.shape[:3]}")
    grid = latent.reshape(t // pt, pt, h // ph, ph, w // pw, pw, c).transpose(0, 2, 4, 1, 3, 5, 6)
    tokens = grid.reshape(-1, pt * ph * pw * c)
    positions = np.stack(np.meshgrid(np.arange(t // pt), np.arange(h // ph), np.arange(w // pw),
                                     indexing="ij"), axis=-1).reshape(-1, 3)
    return tokens, positions
