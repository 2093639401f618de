"""Turbulence: a smooth, divergence-free random acceleration field that stirs particles (chapter 5).

A sum of random Fourier modes (:func:`make_turbulence`, :class:`TurbulenceField`)
evaluated at the particles' positions and time (:func:`turbulence`); gravity
and drag towards the wind are added in
:func:`animlib.particles.particle_acceleration`. SI units (m, s); z up. The
chapter notebook is ``course/05_particles.ipynb``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from animlib._validation import check_array, check_rng, check_scalar

from .emitters import sample_cone

__all__ = [
    "TurbulenceField",
    "make_turbulence",
    "turbulence",
]


@dataclass(frozen=True)
class TurbulenceField:
    r"""A smooth, seeded, divergence-free random acceleration field (turbulence).

    .. math::

        \mathbf a(\mathbf x, t) = A\sqrt{2/K}\sum_{k=1}^{K} \mathbf d_k
            \sin(\mathbf k_k\cdot\mathbf x + \omega_k t + \varphi_k),
        \qquad \mathbf d_k \perp \mathbf k_k,\ \|\mathbf d_k\| = 1,

    a sum of :math:`K` random Fourier modes (random-flow generation); each mode
    is divergence-free because :math:`\mathbf d_k \perp \mathbf k_k`, so the
    field swirls without sources or sinks, like smoke. Built by
    :func:`make_turbulence`, evaluated by :func:`turbulence`.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.
    """

    wavevectors: np.ndarray  # (K, 3), 1/m
    directions: np.ndarray  # (K, 3), unit, perpendicular to the wavevectors
    phases: np.ndarray  # (K,)
    frequencies: np.ndarray  # (K,), rad/s
    amplitude: float  # m/s^2 (RMS of each component ≈ amplitude / sqrt(3))

    def __post_init__(self):
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("wavevectors", check_array(self.wavevectors, "wavevectors", (None, 3)))
        k = self.wavevectors.shape[0]
        put("directions", check_array(self.directions, "directions", (k, 3)))
        put("phases", check_array(self.phases, "phases", (k,)))
        put("frequencies", check_array(self.frequencies, "frequencies", (k,)))
        put("amplitude", check_scalar(self.amplitude, "amplitude", low=0.0))


def make_turbulence(amplitude, length_scale, n_modes=8, frequency=1.0, rng=None):
    r"""Build a :class:`TurbulenceField`.

    Parameters
    ----------
    amplitude : float
        :math:`A \ge 0` (m/s²); the field's RMS magnitude.
    length_scale : float
        Typical eddy size :math:`\ell > 0` (m): :math:`\|\mathbf k_k\| \approx 2\pi/\ell`.
    n_modes : int, optional
        :math:`K \ge 1`.
    frequency : float, optional
        Typical temporal angular frequency (rad/s); 0 gives a frozen field.
    rng : None, int or numpy.random.Generator

    Returns
    -------
    TurbulenceField

    Raises
    ------
    ValueError
        Negative amplitude or frequency, non-positive length scale or ``n_modes``.

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> f = make_turbulence(1.0, 0.5, rng=0)
    >>> bool(np.allclose(np.einsum('ij,ij->i', f.wavevectors, f.directions), 0.0))
    True
    """
    amplitude = check_scalar(amplitude, "amplitude", low=0.0)
    length_scale = check_scalar(length_scale, "length_scale", low=0.0, low_inclusive=False)
    n_modes = check_scalar(n_modes, "n_modes", low=1, integer=True)
    frequency = check_scalar(frequency, "frequency", low=0.0)
    rng = check_rng(rng)
    k_dir = sample_cone(n_modes, [0.0, 0.0, 1.0], np.pi, rng)
    k_mag = (2 * np.pi / length_scale) * rng.uniform(0.5, 1.5, size=n_modes)
    wavevectors = k_dir * k_mag[:, None]
    helper = rng.normal(size=(n_modes, 3))
    directions = np.cross(k_dir, helper)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return TurbulenceField(
        wavevectors=wavevectors,
        directions=directions,
        phases=rng.uniform(0.0, 2 * np.pi, size=n_modes),
        frequencies=frequency * rng.uniform(0.5, 1.5, size=n_modes),
        amplitude=amplitude,
    )


def turbulence(field_, positions, time=0.0):
    r"""Evaluate a :class:`TurbulenceField` at ``positions`` (m/s²).

    Parameters
    ----------
    field_ : TurbulenceField
    positions : array_like, shape (n, 3)
    time : float, optional

    Returns
    -------
    numpy.ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/05_particles.ipynb : the chapter notebook.

    Examples
    --------
    >>> f = make_turbulence(2.0, 1.0, n_modes=64, rng=0)
    >>> a = turbulence(f, np.random.default_rng(1).uniform(-5, 5, (4000, 3)))
    >>> bool(abs(np.sqrt(np.mean(np.sum(a**2, axis=1))) - 2.0) < 0.2)
    True
    """
    positions = check_array(positions, "positions", (None, 3))
    k = field_.wavevectors.shape[0]
    arg = positions @ field_.wavevectors.T + (field_.frequencies * time + field_.phases)
    return (field_.amplitude * np.sqrt(2.0 / k)) * (np.sin(arg) @ field_.directions)
