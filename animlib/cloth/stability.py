"""Step limits of explicit cloth integration (Provot 1995 and the sheet's erratum).

For one mass :math:`M` on a spring of stiffness :math:`K` (other end fixed),
:math:`\\omega = \\sqrt{K/M}` and

* symplectic (semi-implicit) Euler, which is what the sheet calls "explicit
  Euler" (:math:`\\mathbf{x}^{t+h} = \\mathbf{x}^t + h\\mathbf{v}^{t+h}`), is
  stable exactly for :math:`h < 2/\\omega = 2\\sqrt{M/K}`;
* plain explicit Euler (:math:`\\mathbf{x}^{t+h} = \\mathbf{x}^t + h\\mathbf{v}^t`)
  multiplies the energy by :math:`1 + (\\omega h)^2` every step: unstable for
  every :math:`h` unless damped;
* Provot's rule of thumb :math:`H \\approx \\pi\\sqrt{M/K}` is half the natural
  period; it lies *above* the exact bound.

A cloth's limit is set by its largest frequency :math:`\\omega_{max}`, the
square root of the largest eigenvalue of :math:`M^{-1}K` with
:math:`K = -\\partial\\mathbf{f}/\\partial\\mathbf{x}` at rest, which exceeds
:math:`\\sqrt{K/M}` of a single spring because every particle has several.
"""

from __future__ import annotations

import weakref

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._validation import check_array, check_scalar
from .forces import force_jacobian_blocks
from .topology import precompute

__all__ = [
    "largest_frequency",
    "critical_time_step",
    "provot_critical_step",
    "single_spring_critical_step",
    "find_largest_stable_step",
]


_OMEGA = weakref.WeakKeyDictionary()


def largest_frequency(params, positions=None):
    """Largest angular frequency :math:`\\omega_{max} = \\sqrt{\\lambda_{max}(M^{-1}K)}` (rad/s).

    Computed with Lanczos (``scipy.sparse.linalg.eigsh``) on
    :math:`M^{-1/2} K M^{-1/2}`, :math:`K = -\\partial\\mathbf{f}/\\partial\\mathbf{x}`
    the springs' stiffness matrix at ``positions`` (:func:`animlib.cloth.make_params`
    passes the rest positions), restricted to the free particles.

    Parameters
    ----------
    params : Params
    positions : (n, 3) array_like, optional
        Where to linearise; ``None`` (the default) means the rest positions,
        and that value is memoised per ``params`` object (``Params`` is
        immutable, so the memo cannot go stale).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    critical_time_step : the step limit built from it.
    course/10_cloth.ipynb : the stability slider.

    Examples
    --------
    >>> from animlib.cloth import make_params
    >>> V = [[0., 0, 0], [0, 0, -1]]
    >>> p = make_params(V, [[0, 1]], mass=[1.0, 1.0], stiffness=2.0)
    >>> round(largest_frequency(p, V), 9)   # two free masses: omega^2 = k (1/m1 + 1/m2)
    2.0
    """
    if positions is None:
        omega = _OMEGA.get(params)
        if omega is None:
            omega = _OMEGA[params] = largest_frequency(params, params.rest_positions)
        return omega
    n = params.n_particles
    x = check_array(positions, "positions", (n, 3))
    dfdx, _ = force_jacobian_blocks(x, params, definite=True)
    pattern = precompute(params).pattern
    blocks = (pattern.scatter @ dfdx.reshape(-1, 9)).reshape(-1, 3, 3)  # = K
    K = sp.bsr_matrix((blocks, pattern.indices, pattern.indptr), shape=(3 * n, 3 * n))
    scale = sp.diags(np.repeat(1.0 / np.sqrt(params.mass), 3))
    free = np.repeat(params.inv_mass > 0, 3)
    if not free.any():
        return 0.0
    H = (scale @ K @ scale).tocsr()[free][:, free]
    n = int(free.sum()) // 3
    if 3 * n <= 600:
        lam = float(np.linalg.eigvalsh(H.toarray())[-1])
    else:
        try:
            lam = float(spla.eigsh(H, k=1, which="LA", tol=1e-4, return_eigenvectors=False,
                                   maxiter=5000, v0=np.ones(3 * n))[0])
        except spla.ArpackNoConvergence:  # Gershgorin: a safe upper bound
            lam = float(np.max(np.asarray(abs(H).sum(axis=1)).ravel()))
    return float(np.sqrt(max(lam, 0.0)))


def _mode_limit(method, omega, gamma):
    """Largest stable step for the mode x'' = -omega^2 x - gamma x' (Jury's conditions)."""
    if method in ("symplectic", "provot"):
        # z^2 - (2 - h gamma - h^2 omega^2) z + (1 - h gamma) = 0
        return (-gamma + np.sqrt(gamma ** 2 + 4 * omega ** 2)) / omega ** 2
    # explicit: z^2 - (2 - h gamma) z + (1 - h gamma + h^2 omega^2) = 0
    if gamma <= 2 * omega:
        return gamma / omega ** 2
    return (gamma - np.sqrt(gamma ** 2 - 4 * omega ** 2)) / omega ** 2


_METHODS = {"explicit": "explicit", "symplectic": "symplectic", "provot": "provot", "implicit": "implicit",
            "explicit_step": "explicit", "symplectic_step": "symplectic", "provot_step": "provot",
            "implicit_step": "implicit"}


def critical_time_step(method, params):
    r"""The largest stable step of the linearised cloth (s), from its stiffest mode.

    The same argument order as :func:`animlib.integrators.critical_time_step`
    (method first, then the system). For the mode
    :math:`\ddot x = -\omega^2 x - \gamma\dot x` with
    :math:`\omega = \omega_{max}` (:func:`largest_frequency`) and
    :math:`\gamma = d + \beta\omega^2` (drag plus the springs' damping
    ratio :math:`\beta = c/k`), Jury's conditions give

    .. math::

        h_c^{\text{symplectic}} = \frac{-\gamma + \sqrt{\gamma^2 + 4\omega^2}}{\omega^2},
        \qquad
        h_c^{\text{explicit}} = \frac{\gamma}{\omega^2}\ (\gamma \le 2\omega).

    Parameters
    ----------
    method : str or callable
        ``"explicit"``, ``"symplectic"``, ``"provot"`` or ``"implicit"``, or
        the step function itself (:func:`animlib.cloth.explicit_step`, ...).
    params : Params

    Returns
    -------
    float
        In s; ``inf`` for the implicit step (and a cloth without free particles).

    Raises
    ------
    ValueError
        For an unknown ``method``.

    See Also
    --------
    largest_frequency : :math:`\omega_{max}`.
    animlib.integrators.critical_time_step : the same limit on one oscillator.
    course/10_cloth.ipynb : stability of the explicit steps.

    Examples
    --------
    >>> from animlib.cloth import make_params
    >>> p = make_params([[0., 0, 0], [0, 0, -1]], [[0, 1]], mass=1.0, stiffness=4.0, pinned=[0])
    >>> round(critical_time_step("symplectic", p), 6)   # 2 sqrt(M/K) for a single spring
    1.0
    >>> critical_time_step("explicit", p)
    0.0
    """
    name = getattr(method, "__name__", method) if callable(method) else method
    if not isinstance(name, str) or name not in _METHODS:
        raise ValueError(f"Expected `method` in ('explicit', 'symplectic', 'provot', 'implicit') "
                         f"or one of their step functions, got {method!r}")
    method = _METHODS[name]
    if method == "implicit":
        return float("inf")
    omega = largest_frequency(params)
    if not np.isfinite(omega) or omega <= 0:
        return float("inf")
    ratio = params.damping / params.stiffness
    limits = [_mode_limit(method, omega, params.drag + float(beta) * omega ** 2)
              for beta in (ratio.min(), ratio.max())]
    return float(min(limits))


def provot_critical_step(mass, stiffness):
    """Provot's rule of thumb :math:`H \\approx \\pi\\sqrt{M/K}` (s).

    Parameters
    ----------
    mass, stiffness : float
        :math:`M` (kg) and :math:`K` (N/m).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> round(provot_critical_step(1.0, 1.0), 6)
    3.141593
    """
    m = check_scalar(mass, "mass", low=0.0, low_inclusive=False)
    k = check_scalar(stiffness, "stiffness", low=0.0, low_inclusive=False)
    return float(np.pi * np.sqrt(m / k))


def single_spring_critical_step(mass, stiffness):
    """Exact step limit :math:`2\\sqrt{M/K}` of symplectic Euler on one undamped spring (s).

    Parameters
    ----------
    mass, stiffness : float
        :math:`M` (kg) and :math:`K` (N/m).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.
    TypeError
        If an argument has the wrong type (e.g. not numeric).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> single_spring_critical_step(1.0, 4.0)
    1.0
    """
    m = check_scalar(mass, "mass", low=0.0, low_inclusive=False)
    k = check_scalar(stiffness, "stiffness", low=0.0, low_inclusive=False)
    return float(2.0 * np.sqrt(m / k))


def find_largest_stable_step(is_stable, low, high, rtol=1e-3, max_iter=60):
    """Bisection for the largest step ``h`` with ``is_stable(h)`` true.

    Assumes stability is monotone: stable below a threshold, unstable above.

    Parameters
    ----------
    is_stable : callable
        ``is_stable(h) -> bool``, e.g. "the energy stays bounded over N steps".
    low, high : float
        A stable and an unstable step (checked).
    rtol : float
        Relative width of the final bracket.

    Returns
    -------
    float
        The bracket's lower (stable) end.

    Raises
    ------
    ValueError
        If ``low`` is unstable or ``high`` is stable.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> round(find_largest_stable_step(lambda h: h < 0.7, 0.1, 1.0, rtol=1e-6), 5)
    0.7
    """
    low = check_scalar(low, "low", low=0.0, low_inclusive=False)
    high = check_scalar(high, "high", low=low, low_inclusive=False)
    rtol = check_scalar(rtol, "rtol", low=0.0, low_inclusive=False)
    max_iter = check_scalar(max_iter, "max_iter", low=0, integer=True)
    if not is_stable(low):
        raise ValueError(f"Expected `low` to be a stable step, got unstable at {low}")
    if is_stable(high):
        raise ValueError(f"Expected `high` to be an unstable step, got stable at {high}")
    for _ in range(max_iter):
        if high - low <= rtol * low:
            break
        mid = 0.5 * (low + high)
        if is_stable(mid):
            low = mid
        else:
            high = mid
    return float(low)
