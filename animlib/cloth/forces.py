"""Spring forces, their analytic Jacobians, Choi & Ko's buckling force, energy.

For a spring between particles ``i`` and ``j`` let
:math:`\\mathbf{d} = \\mathbf{x}_j - \\mathbf{x}_i`, :math:`\\ell = |\\mathbf{d}|`,
:math:`\\mathbf{u} = \\mathbf{d}/\\ell`.  Every force here is central,

.. math::

    \\mathbf{f}_i = \\phi(\\ell)\\,\\mathbf{u} + c\\,((\\mathbf{v}_j - \\mathbf{v}_i)\\cdot\\mathbf{u})\\,\\mathbf{u},
    \\qquad \\mathbf{f}_j = -\\mathbf{f}_i ,

with :math:`\\phi = k(\\ell - L)` for a linear (Hooke) spring and
:math:`\\phi = -f_b(\\ell)` for a compressed buckling spring.  The Jacobian
blocks are

.. math::

    \\frac{\\partial \\mathbf{f}_i}{\\partial \\mathbf{x}_j}
      = \\phi'(\\ell)\\,\\mathbf{u}\\mathbf{u}^T + \\frac{\\phi}{\\ell}(I - \\mathbf{u}\\mathbf{u}^T),
    \\qquad
    \\frac{\\partial \\mathbf{f}_i}{\\partial \\mathbf{v}_j} = c\\,\\mathbf{u}\\mathbf{u}^T ,

and :math:`\\partial\\mathbf{f}_i/\\partial\\mathbf{x}_i = -\\partial\\mathbf{f}_i/\\partial\\mathbf{x}_j`,
:math:`\\partial\\mathbf{f}_j/\\partial\\mathbf{x}_i = \\partial\\mathbf{f}_i/\\partial\\mathbf{x}_j`.
Like Baraff & Witkin (1998) we omit the damping force's dependence on
:math:`\\mathbf{x}` (it vanishes when the ends move together).
"""

from __future__ import annotations

import numpy as np

from .._validation import check_array
from .model import _check_non_negative, _check_state
from .topology import precompute

__all__ = [
    "spring_force",
    "spring_jacobians",
    "buckling_force",
    "buckling_energy",
    "cloth_forces",
    "force_jacobian_blocks",
    "total_energy",
    "strains",
]

_EYE = np.eye(3)


def _geometry(positions, params):
    """d = x_j - x_i and its length for every spring (one sparse product)."""
    d = precompute(params).difference @ positions
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    return d, length


def spring_force(xi, xj, vi, vj, stiffness, rest_length, damping=0.0):
    """Force of a damped linear spring on its first end ``i`` (batched).

    .. math::

        \\mathbf{f}_i = k(\\ell - L)\\,\\mathbf{u} + c\\,((\\mathbf{v}_j - \\mathbf{v}_i)\\cdot\\mathbf{u})\\,\\mathbf{u},
        \\quad \\mathbf{u} = \\frac{\\mathbf{x}_j - \\mathbf{x}_i}{\\ell}

    The force on ``j`` is ``-f_i``.

    Parameters
    ----------
    xi, xj, vi, vj : (..., 3) array_like
        Positions (m) and velocities (m/s) of the two ends.
    stiffness, rest_length, damping : float or (...,) array_like
        :math:`k` (N/m), :math:`L` (m), :math:`c` (N s/m).

    Returns
    -------
    ndarray, shape (..., 3)
        :math:`\\mathbf{f}_i` in N.

    Raises
    ------
    ValueError
        Non-finite input, or coincident ends (the direction is undefined).

    See Also
    --------
    spring_jacobians, course/10_cloth.ipynb

    Examples
    --------
    >>> spring_force([0., 0, 0], [2., 0, 0], [0., 0, 0], [0., 0, 0], 10.0, 1.0).tolist()
    [10.0, 0.0, 0.0]
    """
    xi = check_array(xi, "xi", (..., 3))
    xj = check_array(xj, "xj", (..., 3))
    vi = check_array(vi, "vi", (..., 3))
    vj = check_array(vj, "vj", (..., 3))
    k = check_array(stiffness, "stiffness")
    L = check_array(rest_length, "rest_length")
    c = check_array(damping, "damping")
    d = xj - xi
    length = np.linalg.norm(d, axis=-1)
    if np.any(length == 0):
        raise ValueError("Expected `xi` and `xj` to differ, got coincident spring ends")
    u = d / length[..., None]
    rel = np.einsum("...i,...i->...", vj - vi, u)
    return ((k * (length - L) + c * rel)[..., None]) * u


def spring_jacobians(xi, xj, vi, vj, stiffness, rest_length, damping=0.0):
    """Analytic Jacobian blocks of :func:`spring_force`.

    .. math::

        \\frac{\\partial \\mathbf{f}_i}{\\partial \\mathbf{x}_j}
          = k\\,\\mathbf{u}\\mathbf{u}^T + k\\Big(1 - \\frac{L}{\\ell}\\Big)(I - \\mathbf{u}\\mathbf{u}^T),
        \\qquad
        \\frac{\\partial \\mathbf{f}_i}{\\partial \\mathbf{v}_j} = c\\,\\mathbf{u}\\mathbf{u}^T

    (the damping force's x-derivative is omitted, exact when
    :math:`\\mathbf{v}_i = \\mathbf{v}_j`).  The other blocks follow by sign:
    :math:`\\partial\\mathbf{f}_i/\\partial\\mathbf{x}_i = -\\partial\\mathbf{f}_i/\\partial\\mathbf{x}_j`.

    Returns
    -------
    dfi_dxj, dfi_dvj : ndarray, shape (..., 3, 3)

    Parameters
    ----------
    xi, xj, vi, vj, stiffness, rest_length, damping
        As for :func:`spring_force`.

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
    >>> J, D = spring_jacobians([0., 0, 0], [2., 0, 0], [0., 0, 0], [0., 0, 0], 10.0, 1.0, 3.0)
    >>> np.diag(J).tolist(), np.diag(D).tolist()
    ([10.0, 5.0, 5.0], [3.0, 0.0, 0.0])
    """
    xi = check_array(xi, "xi", (..., 3))
    xj = check_array(xj, "xj", (..., 3))
    check_array(vi, "vi", (..., 3))  # the Jacobians do not depend on the velocities
    check_array(vj, "vj", (..., 3))
    k = check_array(stiffness, "stiffness")
    L = check_array(rest_length, "rest_length")
    c = check_array(damping, "damping")
    d = xj - xi
    length = np.linalg.norm(d, axis=-1)
    if np.any(length == 0):
        raise ValueError("Expected `xi` and `xj` to differ, got coincident spring ends")
    u = d / length[..., None]
    uu = u[..., :, None] * u[..., None, :]
    along = np.asarray(k)[..., None, None]
    across = (k * (1.0 - L / length))[..., None, None]
    dfdx = along * uu + across * (_EYE - uu)
    dfdv = np.asarray(c)[..., None, None] * uu
    return dfdx, dfdv


# ----------------------------------------------------------------------------
# Choi & Ko's buckling model
# ----------------------------------------------------------------------------

def _half_angle(ratio):
    """Solve sin(a)/a = ratio for a in [0, pi] (vectorised Newton, bracketed)."""
    ratio = np.clip(ratio, 0.0, 1.0)
    a = np.sqrt(np.maximum(6.0 * (1.0 - ratio), 0.0))  # small-angle start
    a = np.minimum(a, np.pi)
    lo = np.zeros_like(a)
    hi = np.full_like(a, np.pi)
    for _ in range(60):
        s = np.sinc(a / np.pi)  # sin(a)/a
        g = s - ratio
        lo = np.where(g > 0, a, lo)
        hi = np.where(g <= 0, a, hi)
        a_safe = np.where(a > 1e-8, a, 1.0)
        ds = np.where(a > 1e-8, (a_safe * np.cos(a_safe) - np.sin(a_safe)) / a_safe ** 2, -a / 3.0)
        step = np.where(ds != 0, g / np.where(ds != 0, ds, 1.0), 0.0)
        new = a - step
        bad = (new <= lo) | (new >= hi) | ~np.isfinite(new)
        a_next = np.where(bad, 0.5 * (lo + hi), new)
        if np.all(np.abs(a_next - a) <= 1e-15 * np.maximum(1.0, a)):
            a = a_next
            break
        a = a_next
    return a


def _g_and_dg(a):
    """g(a) = 4a^3 / (sin a - a cos a) and g'(a), with series near a = 0."""
    small = a < 0.05
    a2 = a * a
    dn_series = 1 / 3 - a2 / 30 + a2 * a2 / 840 - a2 ** 3 / 45360  # (sin a - a cos a) / a^3
    safe = np.where(small, 1.0, a)
    dn_exact = (np.sin(safe) - safe * np.cos(safe)) / safe ** 3
    dn = np.where(small, dn_series, dn_exact)
    g = 4.0 / dn
    num_series = a2 * a * (4 / 15 - a2 * 4 / 210 + a2 * a2 / 1890)  # 12 a dn - 4 sin a
    num_exact = 12 * safe * dn_exact - 4 * np.sin(safe)
    num = np.where(small, num_series, num_exact)
    dg = num / (np.where(small, 1.0, a2) * dn ** 2)
    dg = np.where(small, num_series / dn ** 2 / np.where(a2 > 0, a2, 1.0), dg)
    dg = np.where(a == 0, 0.0, dg)
    return g, dg


def _check_buckling(length, rest_length, bending_stiffness):
    length = _check_non_negative(check_array(length, "length"), "length")
    rest_length = _check_non_negative(check_array(rest_length, "rest_length"), "rest_length", True)
    kb = _check_non_negative(check_array(bending_stiffness, "bending_stiffness"), "bending_stiffness")
    return length, rest_length, kb


def _positions(positions, params, name="positions"):
    return check_array(positions, name, (params.n_particles, 3))


def buckling_force(length, rest_length, bending_stiffness):
    """Choi & Ko's buckling force of a compressed interlaced connection.

    A compressed connection of rest length :math:`L` is assumed to buckle at
    once into a circular arc of length :math:`L` and curvature
    :math:`\\kappa` whose chord is the current length :math:`\\ell`, with
    bending energy :math:`E = \\tfrac12 k_b L \\kappa^2`:

    .. math::

        \\ell = \\frac{2}{\\kappa}\\sin\\frac{\\kappa L}{2}, \\qquad
        f_b = -\\frac{dE}{d\\ell} = \\frac{k_b}{L^2}\\,\\frac{4a^3}{\\sin a - a\\cos a},
        \\quad a = \\frac{\\kappa L}{2} .

    :math:`f_b` rises from :math:`12 k_b/L^2` at the onset (:math:`\\ell \\to L`)
    to :math:`4\\pi^2 k_b/L^2` when the ends meet; it pushes the ends apart.
    Choi & Ko fit a polynomial to the same curve; here the arc relation is
    solved exactly (bracketed Newton for :math:`a`).

    Parameters
    ----------
    length : array_like
        Current chord :math:`\\ell` (m), ``0 <= length <= rest_length``.
    rest_length : array_like
        :math:`L` (m), positive.
    bending_stiffness : array_like
        :math:`k_b` in N m^2.

    Returns
    -------
    force : ndarray
        :math:`f_b` (N, positive = repulsive).
    dforce : ndarray
        :math:`df_b/d\\ell` (N/m, negative: the force grows as the chord shrinks).

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> f, df = buckling_force(0.999999, 1.0, 1.0)
    >>> round(float(f), 3)
    12.0
    """
    length, rest_length, kb = _check_buckling(length, rest_length, bending_stiffness)
    ratio = length / rest_length
    a = _half_angle(ratio)
    g, dg = _g_and_dg(a)
    # d ell / d a = L * d(sin a / a)/da = L (a cos a - sin a)/a^2 = -L a dn
    small = a < 0.05
    a2 = a * a
    dn = np.where(small, 1 / 3 - a2 / 30 + a2 * a2 / 840,
                  (np.sin(np.where(small, 1.0, a)) - a * np.cos(a)) / np.where(small, 1.0, a) ** 3)
    dl_da = -rest_length * a * dn
    scale = kb / rest_length ** 2
    force = scale * g
    # dg/dl = (dg/da) / (dl/da); at a = 0 the limit is dg/da ~ 12 a / 5, dl/da ~ -L a / 3
    with np.errstate(divide="ignore", invalid="ignore"):
        dforce = np.where(a > 1e-6, scale * dg / dl_da, scale * (-36.0 / 5.0) / rest_length)
    return force, dforce


def buckling_energy(length, rest_length, bending_stiffness):
    """Bending energy :math:`E = \\tfrac12 k_b L\\kappa^2 = 2 k_b a^2 / L` of a buckled connection.

    Parameters
    ----------
    length, rest_length, bending_stiffness : array_like
        As for :func:`buckling_force`.

    Returns
    -------
    ndarray
        Energy in J.

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> float(buckling_energy(1.0, 1.0, 5.0))
    0.0
    """
    length, rest_length, kb = _check_buckling(length, rest_length, bending_stiffness)
    a = _half_angle(length / rest_length)
    return 2.0 * kb * a * a / rest_length


# ----------------------------------------------------------------------------
# Whole-cloth forces
# ----------------------------------------------------------------------------

def _spring_magnitudes(params, length):
    """phi(ell) and phi'(ell) for every spring (linear or buckling)."""
    k, L = params.stiffness, params.rest_lengths
    phi = k * (length - L)
    dphi = k.copy()
    compressed = params.buckling & (length < L)
    if np.any(compressed):
        fb, dfb = buckling_force(length[compressed], L[compressed], params.bending_stiffness[compressed])
        phi[compressed] = -fb
        dphi[compressed] = -dfb
    return phi, dphi


def cloth_forces(positions, velocities, params):
    """Total force on every particle: springs, spring damping, gravity, drag.

    .. math::

        \\mathbf{f}_i = \\sum_{j} \\big[\\phi_{ij}\\mathbf{u}_{ij}
            + c_{ij}((\\mathbf{v}_j-\\mathbf{v}_i)\\cdot\\mathbf{u}_{ij})\\mathbf{u}_{ij}\\big]
            + m_i\\mathbf{g} - d\\,m_i(\\mathbf{v}_i - \\mathbf{w})

    Pinned particles receive forces too (their acceleration is
    ``inv_mass * f = 0``).

    Parameters
    ----------
    positions, velocities : (n, 3) ndarray
    params : Params

    Returns
    -------
    ndarray, shape (n, 3)
        Forces in N.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> from animlib.cloth import make_params
    >>> p = make_params([[0., 0, 0], [0, 0, -1]], [[0, 1]], mass=1.0, gravity=[0, 0, 0])
    >>> cloth_forces(np.array([[0., 0, 0], [0, 0, -1.5]]), np.zeros((2, 3)), p)[:, 2].tolist()
    [-500.0, 500.0]
    """
    return _cloth_forces(_positions(positions, params), _positions(velocities, params, "velocities"),
                         params)


def _cloth_forces(positions, velocities, params):
    """:func:`cloth_forces` without validation (the steps validate their state once)."""
    d, length = _geometry(positions, params)
    u = d / length[:, None]
    phi, _ = _spring_magnitudes(params, length)
    return _assemble_forces(u, phi, velocities, params)


def _assemble_forces(u, phi, velocities, params):
    dv = precompute(params).difference @ velocities
    magnitude = phi + params.damping * np.einsum("ij,ij->i", dv, u)
    force = precompute(params).incidence @ (magnitude[:, None] * u)
    force += params.mass[:, None] * (params.gravity - params.drag * (velocities - params.wind))
    return force


def force_jacobian_blocks(positions, params, definite=False):
    """Per-spring Jacobian blocks :math:`\\partial\\mathbf{f}_i/\\partial\\mathbf{x}_j`
    and :math:`\\partial\\mathbf{f}_i/\\partial\\mathbf{v}_j` (vectorised with einsum).

    With ``definite=True`` the negative coefficients (the transverse term of a
    compressed spring, :math:`\\phi/\\ell < 0`) are clamped to zero so that
    :math:`-\\partial\\mathbf{f}/\\partial\\mathbf{x}` is positive semi-definite and
    conjugate gradients apply (Choi & Ko 2002, §4; Baraff & Witkin 1998 keep
    the system symmetric for the same reason).

    Parameters
    ----------
    positions : (n, 3) ndarray
    params : Params
    definite : bool

    Returns
    -------
    dfdx, dfdv : ndarray, shape (s, 3, 3)

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> from animlib.cloth import make_params
    >>> p = make_params([[0., 0, 0], [1, 0, 0]], [[0, 1]], mass=1.0, stiffness=10.0)
    >>> J, _ = force_jacobian_blocks(np.array([[0., 0, 0], [0.5, 0, 0]]), p)
    >>> np.diag(J[0]).tolist()   # compressed: negative transverse stiffness k (1 - L/l)
    [10.0, -10.0, -10.0]
    >>> np.diag(force_jacobian_blocks(np.array([[0., 0, 0], [0.5, 0, 0]]), p, definite=True)[0][0]).tolist()
    [10.0, 0.0, 0.0]
    """
    positions = _positions(positions, params)
    d, length = _geometry(positions, params)
    u = d / length[:, None]
    phi, dphi = _spring_magnitudes(params, length)
    return _jacobian_blocks(u, length, phi, dphi, params, definite)


def _jacobian_blocks(u, length, phi, dphi, params, definite):
    across = phi / length
    if definite:
        across = np.maximum(across, 0.0)
        dphi = np.maximum(dphi, 0.0)
    uu = u[:, :, None] * u[:, None, :]
    dfdx = (dphi - across)[:, None, None] * uu + across[:, None, None] * _EYE
    dfdv = params.damping[:, None, None] * uu
    return dfdx, dfdv


def strains(positions, params):
    """Elongation rate :math:`(\\ell - L)/L` of every spring (Provot's measure).

    Parameters
    ----------
    positions : (n, 3) ndarray
    params : Params

    Returns
    -------
    ndarray, shape (s,)

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> from animlib.cloth import make_params
    >>> p = make_params([[0., 0, 0], [1, 0, 0]], [[0, 1]], mass=1.0)
    >>> strains(np.array([[0., 0, 0], [1.2, 0, 0]]), p).round(12).tolist()
    [0.2]
    """
    positions = _positions(positions, params)
    _, length = _geometry(positions, params)
    return length / params.rest_lengths - 1.0


def total_energy(state, params):
    """Kinetic, spring (elastic + buckling) and gravitational energy (J).

    .. math::

        E = \\sum_i \\tfrac12 m_i|\\mathbf{v}_i|^2 + \\sum_{ij}\\tfrac12 k_{ij}(\\ell_{ij}-L_{ij})^2
            - \\sum_i m_i\\,\\mathbf{g}\\cdot\\mathbf{x}_i

    (a compressed buckling spring contributes :func:`buckling_energy`
    instead).  Pinned particles carry no kinetic energy.

    Returns
    -------
    dict
        ``{"kinetic", "elastic", "gravity", "total"}``.

    Parameters
    ----------
    state : State
    params : Params

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value out of
        range; the message names the argument.
    TypeError
        If an argument is not numeric.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> from animlib.cloth import make_params, rest_state
    >>> p = make_params([[0., 0, 0], [1, 0, 0]], [[0, 1]], mass=2.0, gravity=[0, 0, 0])
    >>> total_energy(rest_state([[0., 0, 0], [1, 0, 0]], [[0., 0, 0], [1, 0, 0]]), p)["total"]
    1.0
    """
    _check_state(state, params)
    x, v = np.asarray(state.positions, float), np.asarray(state.velocities, float)
    free = params.inv_mass > 0
    kinetic = 0.5 * float(np.sum(params.mass[free] * np.einsum("ij,ij->i", v[free], v[free])))
    _, length = _geometry(x, params)
    stretch = length - params.rest_lengths
    elastic_each = 0.5 * params.stiffness * stretch ** 2
    compressed = params.buckling & (stretch < 0)
    if np.any(compressed):
        elastic_each[compressed] = buckling_energy(length[compressed], params.rest_lengths[compressed],
                                                   params.bending_stiffness[compressed])
    elastic = float(elastic_each.sum())
    gravity = -float(np.sum(params.mass * (x @ params.gravity)))
    return {"kinetic": kinetic, "elastic": elastic, "gravity": gravity,
            "total": kinetic + elastic + gravity}
