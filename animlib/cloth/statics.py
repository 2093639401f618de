"""Static equilibrium of a pinned cloth: the forces balance at every free particle."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._validation import check_array, check_scalar
from .forces import cloth_forces, force_jacobian_blocks, total_energy
from .model import State
from .topology import precompute

__all__ = ["solve_static_equilibrium"]


def _potential(x, params):
    return total_energy(State(x, np.zeros_like(x)), params)["total"]


def solve_static_equilibrium(positions, params, *, tol=1e-9, max_iter=200):
    """Positions where the spring forces balance gravity at every free particle.

    Minimises the potential energy :math:`E(\\mathbf{x})` (elastic +
    gravitational) over the free particles with a Levenberg-damped Newton
    method,

    .. math::

        (K(\\mathbf{x}) + \\mu M)\\,\\Delta\\mathbf{x} = \\mathbf{f}(\\mathbf{x}),
        \\qquad K = -\\frac{\\partial\\mathbf{f}}{\\partial\\mathbf{x}},

    accepting a step only when the energy decreases (then :math:`\\mu`
    shrinks, otherwise it grows), until :math:`\\max_i|\\mathbf{f}_i| \\le`
    ``tol`` times the largest weight :math:`\\max_i m_i|\\mathbf{g}|`.  Damping
    and drag vanish at rest and play no role.

    Parameters
    ----------
    positions : (n, 3) array_like
        Starting guess (pinned particles stay where they are).
    params : Params
    tol : float
        Relative force tolerance.
    max_iter : int

    Returns
    -------
    positions : ndarray, shape (n, 3)
    residual : float
        :math:`\\max_i |\\mathbf{f}_i|` over free particles (N).

    Raises
    ------
    RuntimeError
        If it does not converge within ``max_iter`` iterations.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> from animlib.cloth import make_params
    >>> p = make_params([[0., 0, 0], [0, 0, -1]], [[0, 1]], mass=1.0, stiffness=100.0, pinned=[0])
    >>> x, r = solve_static_equilibrium([[0., 0, 0], [0, 0, -1]], p)
    >>> round(float(x[1, 2]), 6)   # stretched by m g / k
    -1.0981
    """
    x = check_array(positions, "positions", (params.n_particles, 3), copy=True)
    tol = check_scalar(tol, "tol", low=0.0, low_inclusive=False)
    max_iter = check_scalar(max_iter, "max_iter", low=1, integer=True)
    n = params.n_particles
    free_p = params.inv_mass > 0
    free = np.repeat(free_p, 3)
    zero_v = np.zeros_like(x)
    scale = max(float(np.max(params.mass) * np.linalg.norm(params.gravity)),
                float(np.max(params.stiffness * params.rest_lengths)) * 1e-6, 1e-300)
    mass_free = sp.diags(np.repeat(params.mass, 3)[free]).tocsr()
    mu = 1e-3 * float(np.max(params.stiffness) / np.max(params.mass))
    energy = _potential(x, params)
    for _ in range(max_iter):
        force = cloth_forces(x, zero_v, params)
        residual = float(np.max(np.linalg.norm(force[free_p], axis=1))) if free_p.any() else 0.0
        if residual <= tol * scale:
            return x, residual
        dfdx, _ = force_jacobian_blocks(x, params, definite=False)
        pattern = precompute(params).pattern
        blocks = (pattern.scatter @ dfdx.reshape(-1, 9)).reshape(-1, 3, 3)
        K = sp.bsr_matrix((blocks, pattern.indices, pattern.indptr), shape=(3 * n, 3 * n)).tocsr()
        K_free = K[free][:, free]
        rhs = force.ravel()[free]
        for _attempt in range(30):
            A = (K_free + mu * mass_free).tocsc()
            try:
                dx = spla.spsolve(A, rhs)
            except RuntimeError:
                dx = np.full_like(rhs, np.nan)
            trial = x.copy()
            trial.reshape(-1)[free] += dx
            trial_energy = _potential(trial, params) if np.all(np.isfinite(dx)) else np.inf
            if trial_energy <= energy + 1e-14 * abs(energy):
                x, energy = trial, trial_energy
                mu = max(mu * 0.2, 1e-12)
                break
            mu *= 10.0
        else:
            break
    force = cloth_forces(x, zero_v, params)
    residual = float(np.max(np.linalg.norm(force[free_p], axis=1)))
    if residual <= tol * scale:
        return x, residual
    raise RuntimeError(f"solve_static_equilibrium did not converge: residual {residual:.3g} N "
                       f"after {max_iter} iterations")
