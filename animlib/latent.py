r"""Latent-space morphing with a small style-based generator (NumPy only), trained on scikit-learn's digits.

The sheet's last two questions are about StyleGAN: interpolating two latent codes
of a generator with a smooth latent space gives a natural morph, and the styles
fed to coarse, middle and fine synthesis layers control features of different
granularity. This module builds the smallest model that shows both ideas and
trains on a CPU in seconds:

* an **encoder** ``x (64) -> z (8)`` (so real digits get latent codes);
* a **mapping network** ``z (8) -> w (16)`` (two dense layers, as StyleGAN's);
* a **synthesis network** from a learned constant ``2x2x32`` map, upsampled to
  ``4x4x32`` and ``8x8x16`` (fixed bilinear upsampling, then a learned channel
  mix and a leaky ReLU), each layer modulated per channel by its own **style**
  ``y = a * s_l(w) + b_l(w)`` (AdaIN-like scale and bias, affine in ``w``), and a
  sigmoid output. Layer 1 (2x2) is the *coarse* style, layer 2 (4x4) *middle*,
  layer 3 (8x8) *fine*.

Honest scope: this is a style-based *decoder* trained as an autoencoder (mean
squared reconstruction error), not a GAN; the data are 8x8 digits, not faces.
Latent morphs stay near the data and style mixing is real (each layer's style
can come from a different code), but at 8x8 "coarse" and "fine" mean the 2x2
layout against the stroke detail of the pixels, not pose against skin colour.

Images are ``(..., 64)`` vectors (8x8 row-major) in ``[0, 1]`` (digits / 16).
The shipped weights are ``animlib/data/latent_digits.npz``; regenerate them with
``python -m animlib.latent`` (:func:`train`, about 30 s). The chapter notebook
is ``course/04_image_morphing.ipynb``.
"""

from __future__ import annotations

import collections.abc
import functools
import importlib.resources
import time

import numpy as np

from animlib._progress import progress_range
from animlib._validation import check_array, check_rng, check_scalar

__all__ = [
    "LATENT_DIM",
    "STYLE_DIM",
    "LAYERS",
    "WEIGHTS_FILE",
    "load_digits01",
    "init_params",
    "encode",
    "mapping",
    "synthesize",
    "decode",
    "loss_and_grads",
    "train",
    "save_params",
    "load_params",
    "interpolate_latent",
    "style_mix",
]

LATENT_DIM = 8
STYLE_DIM = 16
#: synthesis layers: (name, pixels per side, channels)
LAYERS = (("coarse", 2, 32), ("middle", 4, 32), ("fine", 8, 16))
WEIGHTS_FILE = "latent_digits.npz"
_HIDDEN = 128
_SLOPE = 0.2


def load_digits01():
    """scikit-learn's bundled digits (no download) as ``(1797, 64)`` floats in [0, 1] and labels ``(1797,)``.

    Returns
    -------
    images : numpy.ndarray, shape (1797, 64)
        8x8 digit images flattened row-major, grey values in ``[0, 1]``.
    labels : numpy.ndarray of int, shape (1797,)
        The digit 0-9 of each image.

    See Also
    --------
    sklearn.datasets.load_digits : the source.
    train : trains on these images.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> images, labels = load_digits01()
    >>> images.shape, float(images.max()), int(labels[0])
    ((1797, 64), 1.0, 0)
    """
    from sklearn.datasets import load_digits

    digits = load_digits()
    return digits.data / 16.0, digits.target


def _upsample_matrix(size_in, size_out):
    """Bilinear upsampling of a ``size_in^2`` map to ``size_out^2`` as a (size_out^2, size_in^2) matrix."""
    coords = (np.arange(size_out) + 0.5) * size_in / size_out - 0.5
    lo = np.clip(np.floor(coords).astype(int), 0, size_in - 1)
    hi = np.clip(lo + 1, 0, size_in - 1)
    frac = np.clip(coords - lo, 0.0, 1.0)
    one = np.zeros((size_out, size_in))
    one[np.arange(size_out), lo] += 1 - frac
    one[np.arange(size_out), hi] += frac
    return np.kron(one, one)


_UP = {2: _upsample_matrix(2, 4), 3: _upsample_matrix(4, 8)}


def _check_rng(rng):
    """``rng=None`` (fresh entropy), a non-negative int seed or a Generator, as a Generator."""
    return check_rng(rng)


def init_params(rng=None):
    """Random initial parameters (a dict of arrays) of encoder, mapping and synthesis networks.

    Parameters
    ----------
    rng : None, int or numpy.random.Generator, optional
        Seed or generator of the random weights.

    Returns
    -------
    dict of numpy.ndarray
        Weight matrices ``(n_in, n_out)`` scaled by ``1 / sqrt(n_in)`` and zero
        biases of the encoder, mapping and synthesis networks.

    Raises
    ------
    TypeError
        If ``rng`` is not a seed or a Generator.
    ValueError
        If ``rng`` is a negative seed.

    See Also
    --------
    train : trains from these parameters.
    load_params : the shipped trained ones.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> params = init_params()
    >>> params["const"].shape, params["style1_ws"].shape
    ((4, 32), (16, 32))
    """
    rng = _check_rng(rng)

    def dense(n_in, n_out, gain=1.0):
        return rng.normal(0.0, gain / np.sqrt(n_in), size=(n_in, n_out))

    (_, p1, c1), (_, _, c2), (_, _, c3) = LAYERS
    params = {
        "enc_w1": dense(64, _HIDDEN), "enc_b1": np.zeros(_HIDDEN),
        "enc_w2": dense(_HIDDEN, LATENT_DIM), "enc_b2": np.zeros(LATENT_DIM),
        "map_w1": dense(LATENT_DIM, 32, np.sqrt(2)), "map_b1": np.zeros(32),
        "map_w2": dense(32, STYLE_DIM), "map_b2": np.zeros(STYLE_DIM),
        "const": rng.normal(0.0, 1.0, size=(p1 * p1, c1)),
        "syn_w2": dense(c1, c2, np.sqrt(2)), "syn_b2": np.zeros(c2),
        "syn_w3": dense(c2, c3, np.sqrt(2)), "syn_b3": np.zeros(c3),
        "out_w": dense(c3, 1), "out_b": np.zeros(1),
    }
    for index, (_, _, channels) in enumerate(LAYERS, start=1):
        params[f"style{index}_ws"] = dense(STYLE_DIM, channels, 0.1)
        params[f"style{index}_bs"] = np.ones(channels)
        params[f"style{index}_wb"] = dense(STYLE_DIM, channels, 0.1)
        params[f"style{index}_bb"] = np.zeros(channels)
    return params



@functools.lru_cache(maxsize=1)
def _param_shapes():
    """The shape of every network parameter: the keys and shapes of `init_params`."""
    return {key: value.shape for key, value in init_params(0).items()}


def _check_params(params, name="params"):
    """Check a parameter dict: a mapping holding every array of `init_params` with its shape."""
    if not isinstance(params, collections.abc.Mapping):
        raise TypeError(f"Expected `{name}` to be a dict of arrays (from init_params, train or "
                        f"load_params), got {type(params).__name__}")
    missing = sorted(set(_param_shapes()) - set(params))
    if missing:
        raise ValueError(f"Expected `{name}` to hold every network array, missing {missing}")
    for key, shape in _param_shapes().items():
        if np.shape(params[key]) != shape:
            raise ValueError(f"Expected `{name}[{key!r}]` to have shape {shape}, "
                             f"got {np.shape(params[key])}")
    return params


def _lrelu(x):
    return np.where(x > 0, x, _SLOPE * x)


def encode(params, images):
    """Latent codes ``z (..., 8)`` of images ``(..., 64)`` in [0, 1].

    Parameters
    ----------
    params : dict of numpy.ndarray
        Network parameters, from `init_params`, `train` or `load_params`.
    images : array_like, shape (..., 64)
        8x8 images flattened row-major, grey values in ``[0, 1]``.

    Returns
    -------
    numpy.ndarray, shape (..., 8)
        Latent codes ``z = E(x)``.

    Raises
    ------
    ValueError
        If ``images`` does not end in 64 or is not finite, or if ``params`` lacks a
        network array or one has the wrong shape.
    TypeError
        If ``params`` is not a dict of arrays.

    See Also
    --------
    decode : the inverse direction.
    interpolate_latent : morph between two encoded images.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> params = load_params()
    >>> encode(params, load_digits01()[0][:3]).shape
    (3, 8)
    """
    params = _check_params(params)
    images = check_array(images, "images", (..., 64))
    hidden = np.tanh(images @ params["enc_w1"] + params["enc_b1"])
    return hidden @ params["enc_w2"] + params["enc_b2"]


def mapping(params, z):
    """The mapping network ``z (..., 8) -> w (..., 16)``.

    Parameters
    ----------
    params : dict of numpy.ndarray
        Network parameters, from `init_params`, `train` or `load_params`.
    z : array_like, shape (..., 8)
        Latent codes.

    Returns
    -------
    numpy.ndarray, shape (..., 16)
        Style vectors ``w = M(z)`` (a two-layer ReLU network).

    Raises
    ------
    ValueError
        If ``z`` does not end in 8 or is not finite, or if ``params`` lacks a
        network array or one has the wrong shape.
    TypeError
        If ``params`` is not a dict of arrays.

    See Also
    --------
    synthesize : images from the styles.
    decode : mapping then synthesis.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> params = load_params()
    >>> mapping(params, np.zeros((2, LATENT_DIM))).shape
    (2, 16)
    """
    params = _check_params(params)
    z = check_array(z, "z", (..., LATENT_DIM))
    return np.maximum(z @ params["map_w1"] + params["map_b1"], 0.0) @ params["map_w2"] + params["map_b2"]


def _styles(params, w, index):
    return w @ params[f"style{index}_ws"] + params[f"style{index}_bs"], w @ params[f"style{index}_wb"] + params[f"style{index}_bb"]


def synthesize(params, styles):
    """Images ``(B, 64)`` from per-layer style inputs ``w``: a ``(B, 16)`` array for all layers,
    or a sequence of three ``(B, 16)`` arrays, one for the coarse, middle and fine layer.

    Parameters
    ----------
    params : dict of numpy.ndarray
        Network parameters, from `init_params`, `train` or `load_params`.
    styles : array_like, shape (B, 16), or sequence of 3 such arrays
        One style for every layer, or one for each of the coarse, middle and
        fine layers.

    Returns
    -------
    numpy.ndarray, shape (B, 64)
        Images with grey values in ``(0, 1)`` (a sigmoid output).

    Raises
    ------
    ValueError
        If a style array is not ``(B, 16)`` or finite, a sequence does not
        hold 3 arrays, or ``params`` lacks a network array or one has the wrong shape.
    TypeError
        If ``params`` is not a dict of arrays.

    See Also
    --------
    mapping : styles from latent codes.
    style_mix : different styles per layer.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> params = load_params()
    >>> w = mapping(params, params["z_mean"][None])
    >>> bool(np.allclose(synthesize(params, w), synthesize(params, [w, w, w])))
    True
    """
    return _synthesize(_check_params(params), styles)[0]


def _synthesize(params, styles):
    if isinstance(styles, np.ndarray) or not isinstance(styles, (list, tuple)):
        styles = check_array(styles, "styles", (None, STYLE_DIM))
        styles = [styles] * 3
    else:
        styles = [check_array(w, f"styles[{k}]", (None, STYLE_DIM)) for k, w in enumerate(styles)]
        if len(styles) != 3:
            raise ValueError(f"Expected `styles` to hold 3 style arrays (coarse, middle, fine), got {len(styles)}")
    cache = {"w": styles}
    scale1, shift1 = _styles(params, styles[0], 1)
    base = params["const"][None]
    y1 = base * scale1[:, None, :] + shift1[:, None, :]
    u2 = np.einsum("pq,bqc->bpc", _UP[2], y1)
    v2 = u2 @ params["syn_w2"] + params["syn_b2"]
    a2 = _lrelu(v2)
    scale2, shift2 = _styles(params, styles[1], 2)
    y2 = a2 * scale2[:, None, :] + shift2[:, None, :]
    u3 = np.einsum("pq,bqc->bpc", _UP[3], y2)
    v3 = u3 @ params["syn_w3"] + params["syn_b3"]
    a3 = _lrelu(v3)
    scale3, shift3 = _styles(params, styles[2], 3)
    y3 = a3 * scale3[:, None, :] + shift3[:, None, :]
    logits = (y3 @ params["out_w"])[..., 0] + params["out_b"][0]
    out = 1.0 / (1.0 + np.exp(-logits))
    cache.update(y1=y1, u2=u2, v2=v2, a2=a2, y2=y2, u3=u3, v3=v3, a3=a3, y3=y3, out=out,
                 scales=(scale1, scale2, scale3))
    return out, cache


def decode(params, z):
    """Images ``(B, 64)`` from latent codes ``z (B, 8)`` (mapping, then synthesis).

    Parameters
    ----------
    params : dict of numpy.ndarray
        Network parameters, from `init_params`, `train` or `load_params`.
    z : array_like, shape (B, 8)
        Latent codes.

    Returns
    -------
    numpy.ndarray, shape (B, 64)
        Images ``G(M(z))``, grey values in ``(0, 1)``.

    Raises
    ------
    ValueError
        If ``z`` is not ``(B, 8)`` or is not finite, or if ``params`` lacks a
        network array or one has the wrong shape.
    TypeError
        If ``params`` is not a dict of arrays.

    See Also
    --------
    encode : the inverse direction.
    mapping, synthesize : the two stages.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> params = load_params()
    >>> z = encode(params, load_digits01()[0][:2])
    >>> bool(np.allclose(decode(params, z), synthesize(params, mapping(params, z))))
    True
    """
    z = check_array(z, "z", (None, LATENT_DIM))
    return synthesize(params, mapping(params, z))


def loss_and_grads(params, images, *, noise=None, penalty=0.0):
    r"""Reconstruction loss of the autoencoder and its gradients (a dict like ``params``).

    .. math:: \ell = \frac1B \sum_b \lVert G(M(E(x_b) + \epsilon_b)) - x_b \rVert^2
              + \beta \frac1B \sum_b \lVert E(x_b) \rVert^2

    with optional latent noise :math:`\epsilon` (``noise``, shape ``(B, 8)``) and
    penalty :math:`\beta` (``penalty``): a fixed-variance VAE in all but name,
    which keeps the latent space smooth and compact for interpolation.
    The gradients are written out by hand (backpropagation through the layers
    above); ``tests/test_latent.py`` checks them against finite differences.

    Parameters
    ----------
    params : dict of numpy.ndarray
        Network parameters, from `init_params`, `train` or `load_params`.
    images : array_like, shape (B, 64)
        A batch of images in ``[0, 1]``.
    noise : array_like, shape (B, 8), optional (keyword only)
        Latent noise :math:`\epsilon` added to the codes (default none).
    penalty : float, optional (keyword only)
        :math:`\beta \ge 0`, weight of the code-size penalty.

    Returns
    -------
    loss : float
        The loss :math:`\ell` (mean squared grey-value error plus penalty).
    grads : dict of numpy.ndarray
        :math:`\partial\ell/\partial p` for every key ``p`` of ``params``, same shapes.

    Raises
    ------
    ValueError
        If ``images`` is not ``(B, 64)``, ``noise`` not ``(B, 8)``,
        ``penalty < 0`` or a value is not finite, or if ``params`` lacks a network
        array or one has the wrong shape.
    TypeError
        If ``params`` is not a dict of arrays.

    See Also
    --------
    train : Adam on this loss.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> loss, grads = loss_and_grads(init_params(), load_digits01()[0][:8], penalty=0.05)
    >>> loss > 0, grads["enc_w1"].shape
    (True, (64, 128))
    """
    params = _check_params(params)
    images = check_array(images, "images", (None, 64))
    penalty = check_scalar(penalty, "penalty", low=0.0)
    batch = images.shape[0]
    h_enc = np.tanh(images @ params["enc_w1"] + params["enc_b1"])
    z_clean = h_enc @ params["enc_w2"] + params["enc_b2"]
    z = z_clean if noise is None else z_clean + check_array(noise, "noise", (batch, LATENT_DIM))
    pre_map = z @ params["map_w1"] + params["map_b1"]
    h_map = np.maximum(pre_map, 0.0)
    w = h_map @ params["map_w2"] + params["map_b2"]
    out, c = _synthesize(params, w)
    diff = out - images
    loss = float(np.mean(np.sum(diff**2, axis=1)) + penalty * np.mean(np.sum(z_clean**2, axis=1)))
    g = {}
    d_logits = (2.0 / batch) * diff * out * (1 - out)  # (B, 64)
    g["out_b"] = np.array([d_logits.sum()])
    g["out_w"] = np.einsum("bp,bpc->c", d_logits, c["y3"])[:, None]
    d_y3 = d_logits[..., None] * params["out_w"][:, 0]
    d_w = np.zeros_like(w)
    # layer 3 style
    scale3, scale2, scale1 = c["scales"][2], c["scales"][1], c["scales"][0]
    d_scale3 = np.einsum("bpc,bpc->bc", d_y3, c["a3"])
    d_shift3 = d_y3.sum(axis=1)
    g["style3_ws"], g["style3_bs"] = w.T @ d_scale3, d_scale3.sum(0)
    g["style3_wb"], g["style3_bb"] = w.T @ d_shift3, d_shift3.sum(0)
    d_w += d_scale3 @ params["style3_ws"].T + d_shift3 @ params["style3_wb"].T
    d_a3 = d_y3 * scale3[:, None, :]
    d_v3 = d_a3 * np.where(c["v3"] > 0, 1.0, _SLOPE)
    g["syn_b3"] = d_v3.sum(axis=(0, 1))
    g["syn_w3"] = np.einsum("bpi,bpo->io", c["u3"], d_v3)
    d_u3 = d_v3 @ params["syn_w3"].T
    d_y2 = np.einsum("pq,bpc->bqc", _UP[3], d_u3)
    d_scale2 = np.einsum("bpc,bpc->bc", d_y2, c["a2"])
    d_shift2 = d_y2.sum(axis=1)
    g["style2_ws"], g["style2_bs"] = w.T @ d_scale2, d_scale2.sum(0)
    g["style2_wb"], g["style2_bb"] = w.T @ d_shift2, d_shift2.sum(0)
    d_w += d_scale2 @ params["style2_ws"].T + d_shift2 @ params["style2_wb"].T
    d_a2 = d_y2 * scale2[:, None, :]
    d_v2 = d_a2 * np.where(c["v2"] > 0, 1.0, _SLOPE)
    g["syn_b2"] = d_v2.sum(axis=(0, 1))
    g["syn_w2"] = np.einsum("bpi,bpo->io", c["u2"], d_v2)
    d_u2 = d_v2 @ params["syn_w2"].T
    d_y1 = np.einsum("pq,bpc->bqc", _UP[2], d_u2)
    d_scale1 = np.einsum("bpc,pc->bc", d_y1, params["const"])
    d_shift1 = d_y1.sum(axis=1)
    g["style1_ws"], g["style1_bs"] = w.T @ d_scale1, d_scale1.sum(0)
    g["style1_wb"], g["style1_bb"] = w.T @ d_shift1, d_shift1.sum(0)
    d_w += d_scale1 @ params["style1_ws"].T + d_shift1 @ params["style1_wb"].T
    g["const"] = np.einsum("bpc,bc->pc", d_y1, scale1)
    # mapping and encoder
    g["map_b2"] = d_w.sum(0)
    g["map_w2"] = h_map.T @ d_w
    d_pre_map = (d_w @ params["map_w2"].T) * (pre_map > 0)
    g["map_b1"] = d_pre_map.sum(0)
    g["map_w1"] = z.T @ d_pre_map
    d_z = d_pre_map @ params["map_w1"].T + (2.0 * penalty / batch) * z_clean
    g["enc_b2"] = d_z.sum(0)
    g["enc_w2"] = h_enc.T @ d_z
    d_h = (d_z @ params["enc_w2"].T) * (1 - h_enc**2)
    g["enc_b1"] = d_h.sum(0)
    g["enc_w1"] = images.T @ d_h
    return loss, g


def train(epochs=150, batch_size=64, learning_rate=3e-3, rng=0, progress=False, images=None, *,
          latent_noise=0.3, latent_penalty=0.05):
    r"""Train the model with Adam on the digits (about 40 s on one core); return ``(params, losses)``.

    ``latent_noise`` (standard deviation) and ``latent_penalty`` regularise the
    latent space (see :func:`loss_and_grads`).

    The latent statistics ``z_mean``, ``z_cov`` of the encoded training set are
    stored with the parameters, so :func:`load_params` users can sample
    ``z ~ N(z_mean, z_cov)`` (a Gaussian fitted to the codes) to generate digits.

    Parameters
    ----------
    epochs : int, optional
        Passes over the data, ``>= 1``.
    batch_size : int, optional
        Images per Adam step, ``>= 1``.
    learning_rate : float, optional
        Adam's step size, ``> 0``.
    rng : None, int or numpy.random.Generator, optional
        Seed of the initial weights, the shuffling and the latent noise.
    progress : bool, optional
        Show a progress bar over the epochs.
    images : array_like, shape (N, 64), optional
        Training images in ``[0, 1]`` (default: `load_digits01`).
    latent_noise : float, optional (keyword only)
        Standard deviation of the latent noise, ``>= 0``.
    latent_penalty : float, optional (keyword only)
        Weight :math:`\beta \ge 0` of the code-size penalty.

    Returns
    -------
    params : dict of numpy.ndarray
        Trained parameters, with ``z_mean (8,)`` and ``z_cov (8, 8)``.
    losses : numpy.ndarray, shape (epochs,)
        Mean loss of each epoch.

    Raises
    ------
    ValueError
        If a count is not positive, ``learning_rate <= 0``, a regulariser is
        negative, ``images`` is not ``(N, 64)`` finite or ``rng`` is a negative
        seed.
    TypeError
        If a count is not an integer or ``rng`` not a seed or a Generator.

    See Also
    --------
    loss_and_grads : the loss minimised.
    save_params, load_params : store the result.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> params, losses = train(epochs=1)
    >>> losses.shape, params["z_cov"].shape
    ((1,), (8, 8))
    """
    epochs = check_scalar(epochs, "epochs", low=1, integer=True)
    latent_noise = check_scalar(latent_noise, "latent_noise", low=0.0)
    latent_penalty = check_scalar(latent_penalty, "latent_penalty", low=0.0)
    batch_size = check_scalar(batch_size, "batch_size", low=1, integer=True)
    learning_rate = check_scalar(learning_rate, "learning_rate", low=0.0, low_inclusive=False)
    rng = _check_rng(rng)
    data = load_digits01()[0] if images is None else check_array(images, "images", (None, 64))
    params = init_params(rng)
    m = {k: np.zeros_like(v) for k, v in params.items()}
    v = {k: np.zeros_like(v) for k, v in params.items()}
    beta1, beta2, eps, step = 0.9, 0.999, 1e-8, 0
    losses = []
    for epoch in progress_range(epochs, progress, desc="training"):  # Adam is sequential
        order = rng.permutation(data.shape[0])
        total = 0.0
        lr = learning_rate * (0.5 * (1 + np.cos(np.pi * epoch / epochs)) * 0.9 + 0.1)  # cosine decay
        for first in range(0, data.shape[0], batch_size):
            batch = data[order[first : first + batch_size]]
            noise = latent_noise * rng.normal(size=(batch.shape[0], LATENT_DIM)) if latent_noise else None
            loss, grads = loss_and_grads(params, batch, noise=noise, penalty=latent_penalty)
            total += loss * batch.shape[0]
            step += 1
            for key, grad in grads.items():
                m[key] = beta1 * m[key] + (1 - beta1) * grad
                v[key] = beta2 * v[key] + (1 - beta2) * grad**2
                params[key] -= lr * (m[key] / (1 - beta1**step)) / (np.sqrt(v[key] / (1 - beta2**step)) + eps)
        losses.append(total / data.shape[0])
    codes = encode(params, data)
    params["z_mean"] = codes.mean(axis=0)
    params["z_cov"] = np.cov(codes.T)
    return params, np.array(losses)


def save_params(params, path):
    """Write parameters to an ``.npz`` file (float32).

    Parameters
    ----------
    params : dict of numpy.ndarray
        Network parameters, from `init_params`, `train` or `load_params`.
    path : str or os.PathLike
        The ``.npz`` file to write.

    Returns
    -------
    None
        The file at ``path`` is written.

    Raises
    ------
    ValueError
        If ``params`` lacks a network array or one has the wrong shape.
    TypeError
        If ``params`` is not a dict of arrays.

    See Also
    --------
    load_params : the inverse.
    numpy.savez_compressed : the file format.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "weights.npz"
    >>> save_params(init_params(), path)
    >>> sorted(load_params(path)) == sorted(init_params())
    True
    """
    params = _check_params(params)
    np.savez_compressed(path, **{k: np.asarray(v, dtype=np.float32) for k, v in params.items()})


def load_params(path=None):
    """The shipped weights (``animlib/data/latent_digits.npz``) or those in ``path``, as float64 arrays.

    Parameters
    ----------
    path : str or os.PathLike, optional
        An ``.npz`` file written by `save_params` (default: the shipped weights).

    Returns
    -------
    dict of numpy.ndarray
        The parameters as float64 arrays.

    See Also
    --------
    save_params : the inverse.
    train : how the shipped weights were made.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> params = load_params()
    >>> decode(params, params["z_mean"][None]).shape
    (1, 64)
    """
    if path is None:
        with importlib.resources.files("animlib").joinpath("data", WEIGHTS_FILE).open("rb") as handle:
            archive = np.load(handle)
            return {k: archive[k].astype(float) for k in archive.files}
    archive = np.load(path)
    return {k: archive[k].astype(float) for k in archive.files}


def interpolate_latent(params, image_0, image_1, t):
    r"""Latent morph of two images: :math:`x_t = G((1-t)\,E(x_0) + t\,E(x_1))`.

    Parameters
    ----------
    params : dict
        Network parameters (from `load_params` or `train`).
    image_0, image_1 : array_like, shape (64,)
        The two 8x8 images (flattened, grey values in ``[0, 1]``).
    t : array_like, shape (T,)
        Blend parameters, 0 gives ``image_0``'s reconstruction.

    Returns
    -------
    numpy.ndarray, shape (T, 64)
        The in-between images.

    Raises
    ------
    ValueError
        If an image is not ``(64,)``, ``t`` is not ``(T,)``, a value is not
        finite, or ``params`` lacks a network array or one has the wrong shape.
    TypeError
        If ``params`` is not a dict of arrays.

    See Also
    --------
    animlib.morphing : image morphing with warps and cross-dissolves.
    encode, decode : the two maps.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> params = load_params()
    >>> images, _ = load_digits01()
    >>> path = interpolate_latent(params, images[0], images[1], np.linspace(0, 1, 5))
    >>> path.shape, bool(np.allclose(path[0], decode(params, encode(params, images[:1]))[0]))
    ((5, 64), True)
    """
    image_0 = check_array(image_0, "image_0", (64,))
    image_1 = check_array(image_1, "image_1", (64,))
    t = check_array(t, "t", (None,))
    z0, z1 = encode(params, image_0), encode(params, image_1)
    return decode(params, (1 - t[:, None]) * z0 + t[:, None] * z1)


def style_mix(params, z_source, z_other, layers):
    """Images with the styles of ``z_other`` in the named ``layers`` and of ``z_source`` elsewhere.

    Parameters
    ----------
    params : dict
        Network parameters (from `load_params` or `train`).
    z_source, z_other : array_like, shape (B, 8)
        Latent codes of the base images and of the style donors.
    layers : iterable of str
        Any of ``"coarse"``, ``"middle"``, ``"fine"``.

    Returns
    -------
    numpy.ndarray, shape (B, 64)
        The mixed images, grey values in ``(0, 1)``.

    Raises
    ------
    ValueError
        On an unknown layer name.

    See Also
    --------
    synthesize : per-layer styles.
    mapping : styles from codes.
    course/04_image_morphing.ipynb : morphing in a learned latent space.

    Examples
    --------
    >>> params = load_params()
    >>> z = encode(params, load_digits01()[0][:2])
    >>> bool(np.allclose(style_mix(params, z[:1], z[1:], ["coarse", "middle", "fine"]), decode(params, z[1:])))
    True
    """
    names = [name for name, _, _ in LAYERS]
    layers = set(layers)
    if not layers <= set(names):
        raise ValueError(f"Expected `layers` from {names}, got {sorted(layers - set(names))}")
    w_source = mapping(params, check_array(z_source, "z_source", (None, LATENT_DIM)))
    w_other = mapping(params, check_array(z_other, "z_other", (None, LATENT_DIM)))
    return synthesize(params, [w_other if name in layers else w_source for name in names])


def _main():
    import pathlib

    start = time.process_time()
    params, losses = train(progress=True)
    path = pathlib.Path(__file__).resolve().parent / "data" / WEIGHTS_FILE
    path.parent.mkdir(exist_ok=True)
    save_params(params, path)
    print(f"trained in {time.process_time() - start:.1f} s CPU; final loss {losses[-1]:.3f} "
          f"(per image, sum over 64 pixels); wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    _main()
