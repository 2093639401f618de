"""animlib.latent: hand-written gradients against finite differences, the shipped weights, latent vs pixel paths."""

import numpy as np
import pytest
from scipy.spatial import cKDTree
from skimage import transform
from sklearn.linear_model import LogisticRegression
from threadpoolctl import threadpool_limits

from animlib import latent as lt
from animlib.testing import assert_array_close


@pytest.fixture(scope="module")
def shipped():
    """The shipped weights, the digits and an independent classifier."""
    params = lt.load_params()
    digits, labels = lt.load_digits01()
    with threadpool_limits(1):  # one thread: on a shared machine BLAS threads make this fit 50x slower
        classifier = LogisticRegression(max_iter=2000).fit(digits, labels)
    return params, digits, labels, classifier


def test_gradients_match_finite_differences():
    """Every parameter's hand-written gradient equals a central finite difference (with noise and penalty)."""
    rng = np.random.default_rng(51)
    params = lt.init_params(rng)
    images = lt.load_digits01()[0][:6]
    noise = 0.3 * rng.normal(size=(6, lt.LATENT_DIM))
    _, grads = lt.loss_and_grads(params, images, noise=noise, penalty=0.05)
    assert set(grads) == set(params)
    for key in params:
        for _ in range(3):
            index = tuple(int(rng.integers(0, n)) for n in params[key].shape)
            old = params[key][index]
            params[key][index] = old + 1e-6
            plus = lt.loss_and_grads(params, images, noise=noise, penalty=0.05)[0]
            params[key][index] = old - 1e-6
            minus = lt.loss_and_grads(params, images, noise=noise, penalty=0.05)[0]
            params[key][index] = old
            numeric = (plus - minus) / 2e-6
            assert abs(numeric - grads[key][index]) <= 1e-5 * max(1.0, abs(numeric)), key


def test_upsampling_is_bilinear_like_skimage():
    """The fixed 2->4 and 4->8 upsampling matrices equal skimage's bilinear resize with edge clamping."""
    rng = np.random.default_rng(52)
    for size_in, size_out in ((2, 4), (4, 8)):
        image = rng.random((size_in, size_in))
        ours = (lt._upsample_matrix(size_in, size_out) @ image.ravel()).reshape(size_out, size_out)
        reference = transform.resize(image, (size_out, size_out), order=1, mode="edge", anti_aliasing=False)
        assert_array_close(ours, reference, atol=1e-12)


def test_training_reduces_the_loss():
    """A few epochs of Adam lower the reconstruction loss (the training code runs)."""
    images = lt.load_digits01()[0][:256]
    _, losses = lt.train(epochs=4, images=images, rng=3)
    assert losses[-1] < 0.8 * losses[0]


def test_shipped_weights_are_small_and_reconstruct(shipped):
    """The weights file is < 5 MB; the classifier reads >= 85 % of reconstructions as their own label."""
    import importlib.resources

    size = importlib.resources.files("animlib").joinpath("data", lt.WEIGHTS_FILE).stat().st_size
    assert size < 5 * 2**20
    params, digits, labels, classifier = shipped
    reconstructed = lt.decode(params, lt.encode(params, digits))
    assert reconstructed.shape == digits.shape and np.all((reconstructed >= 0) & (reconstructed <= 1))
    assert np.mean(classifier.predict(reconstructed) == labels) >= 0.85


def test_latent_path_stays_nearer_the_data_than_a_cross_dissolve(shipped):
    """Mid-path, latent interpolation is nearer a real digit and more confidently classified than a dissolve."""
    params, digits, labels, classifier = shipped
    rng = np.random.default_rng(53)
    tree = cKDTree(digits)
    near_latent, near_pixel, conf_latent, conf_pixel = [], [], [], []
    for _ in range(80):
        i, j = rng.choice(len(digits), 2, replace=False)
        if labels[i] == labels[j]:
            continue
        latent_mid = lt.interpolate_latent(params, digits[i], digits[j], [0.5])
        pixel_mid = 0.5 * (digits[i] + digits[j])[None]
        near_latent.append(tree.query(latent_mid)[0][0])
        near_pixel.append(tree.query(pixel_mid)[0][0])
        conf_latent.append(classifier.predict_proba(latent_mid).max())
        conf_pixel.append(classifier.predict_proba(pixel_mid).max())
    assert np.mean(near_latent) < np.mean(near_pixel)
    assert np.mean(conf_latent) > np.mean(conf_pixel)


def test_style_mixing_laws(shipped):
    """Mixing nothing is the plain decode, mixing every layer is the other code's decode; fine keeps the class."""
    params, digits, labels, classifier = shipped
    z = lt.encode(params, digits[:200])
    other = np.random.default_rng(54).permutation(200)
    assert_array_close(lt.style_mix(params, z, z[other], []), lt.decode(params, z))
    assert_array_close(lt.style_mix(params, z, z[other], ["coarse", "middle", "fine"]), lt.decode(params, z[other]))
    fine = classifier.predict(lt.style_mix(params, z, z[other], ["fine"]))
    coarse_middle = classifier.predict(lt.style_mix(params, z, z[other], ["coarse", "middle"]))
    assert np.mean(fine == labels[:200]) > np.mean(fine == labels[:200][other])
    assert np.mean(coarse_middle == labels[:200][other]) > np.mean(coarse_middle == labels[:200])


def test_bad_input_raises(shipped):
    """Unknown layers, wrong shapes, incomplete params and negative seeds raise errors naming the argument."""
    params = shipped[0]
    with pytest.raises(ValueError, match="`layers` from"):
        lt.style_mix(params, np.zeros((1, 8)), np.zeros((1, 8)), ["finest"])
    with pytest.raises(ValueError, match=r"`images` to have shape \(\.\.\., 64\)"):
        lt.encode(params, np.zeros((2, 63)))
    with pytest.raises(ValueError, match="`styles` to hold 3 style arrays"):
        lt.synthesize(params, [np.zeros((1, 16))] * 2)
    with pytest.raises(ValueError, match=r"`z` to have shape \(n, 8\)"):
        lt.decode(params, np.zeros(8))
    with pytest.raises(ValueError, match=r"`params` to hold every network array, missing \['enc_b1'"):
        lt.encode({k: v for k, v in params.items() if k != "enc_b1"}, np.zeros((2, 64)))
    with pytest.raises(ValueError, match=r"`params\['map_w1'\]` to have shape \(8, "):
        lt.mapping({**params, "map_w1": np.zeros((3, 3))}, np.zeros((1, 8)))
    with pytest.raises(TypeError, match="`params` to be a dict of arrays"):
        lt.decode([1, 2], np.zeros((1, 8)))
    with pytest.raises(ValueError, match="`rng` to be a non-negative integer seed"):
        lt.init_params(-1)
