r"""Extended free-form deformation (EFFD, 扩展的自由变形), Coquillart (1990).

EFFD lattices need not be parallelepipeds.  Here a lattice is a chain of
Bezier volume *blocks* (each an FFD-type lattice of degree 3 along its first
direction) merged along that direction, optionally closed into a ring: the
cylindrical lattice of :func:`cylindrical_lattice` is such a ring of sector
blocks (3DS Max's "FFD(Cyl)").  Merged blocks share their boundary control
points, so the deformation is continuous (C0) across a seam; it is C1 only if
the three control points across each seam stay collinear and evenly spaced --
the continuity the sheet warns about when interior control points move
(:func:`continuity_error`, :func:`enforce_continuity`).

The price of the freedom is the one the sheet names: the world -> lattice map
is no longer linear, so each point's lattice coordinates :math:`(s, t, u)`
come from solving :math:`X_0(s, t, u) = x` numerically.  :func:`effd_parameters`
does it by damped Newton (Gauss-Newton with a Levenberg-Marquardt safeguard)
in every block, starting from the nearest of a grid of samples, and returns a
convergence report.  Points outside the lattice are reported
(``inside == False``) and left where they are by :func:`effd` (or refused).

See ``course/13_deformation.ipynb``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from animlib._validation import check_array, check_scalar
from animlib.errors import ConvergenceWarning

from .ffd import bezier_volume, bezier_volume_jacobian

__all__ = [
    "EFFDLattice",
    "EFFDParameters",
    "merge_blocks",
    "cylindrical_lattice",
    "block_control_points",
    "continuity_error",
    "enforce_continuity",
    "effd_parameters",
    "effd",
]

_INSIDE_TOL = 1e-9


@dataclass(frozen=True)
class EFFDLattice:
    """A lattice of merged degree-3 Bezier blocks (rest shape).

    Attributes
    ----------
    control_points : numpy.ndarray, shape (A, R, K, 3)
        The rest control points; along the first axis, block ``b`` uses
        columns ``3b, 3b+1, 3b+2, 3b+3`` (modulo ``A`` for a closed ring).
    n_blocks : int
        Number of merged degree-3 blocks.
    periodic : bool
        A closed ring (``A == 3 * n_blocks``) or an open chain
        (``A == 3 * n_blocks + 1``).

    See Also
    --------
    merge_blocks, cylindrical_lattice : build one.
    effd : deform with one.
    course/13_deformation.ipynb : the deformation chapter (EFFD).
    """

    control_points: np.ndarray
    n_blocks: int
    periodic: bool

    def block_columns(self, b):
        """Indices of block ``b``'s four columns along the first axis."""
        cols = 3 * b + np.arange(4)
        return cols % len(self.control_points) if self.periodic else cols

    @property
    def seams(self):
        """Columns shared by two blocks (where continuity matters)."""
        if self.periodic:
            return 3 * np.arange(self.n_blocks)
        return 3 * np.arange(1, self.n_blocks)


def _check_lattice(lattice):
    if not isinstance(lattice, EFFDLattice):
        raise TypeError(f"Expected `lattice` to be an EFFDLattice, got {type(lattice).__name__}")
    check_array(lattice.control_points, "lattice.control_points", shape=(None, None, None, 3))
    return lattice


def block_control_points(lattice, control_points, b):
    """The control net of block ``b``, shape (4, R, K, 3).

    Parameters
    ----------
    lattice : EFFDLattice
        The rest lattice.
    control_points : array_like, shape like ``lattice.control_points``
        Control points (rest or moved), metres.
    b : int
        Block index, ``0 <= b < lattice.n_blocks``.

    Returns
    -------
    numpy.ndarray, shape (4, R, K, 3)
        The control net of block ``b`` (the seam columns shared with its
        neighbours included).

    Raises
    ------
    TypeError
        If ``lattice`` is not an `EFFDLattice`.
    ValueError
        If ``control_points`` does not have the lattice's shape or is not finite,
        or ``b`` is out of range.

    See Also
    --------
    EFFDLattice.block_columns : the column indices.
    animlib.deformation.ffd.bezier_volume : evaluate a block.
    course/13_deformation.ipynb : the deformation chapter (EFFD).

    Examples
    --------
    >>> lattice = cylindrical_lattice(1.0, 2.0)
    >>> block_control_points(lattice, lattice.control_points, 3).shape
    (4, 2, 2, 3)
    """
    lattice = _check_lattice(lattice)
    control_points = check_array(control_points, "control_points",
                                 shape=lattice.control_points.shape)
    b = check_scalar(b, "b", low=0, high=lattice.n_blocks - 1, integer=True)
    return control_points[lattice.block_columns(b)]


def merge_blocks(blocks, *, periodic=False, tol=1e-9):
    r"""Merge Bezier blocks of degree 3 along their first direction into one EFFD lattice.

    Parameters
    ----------
    blocks : sequence of array_like, each shape (4, R, K, 3)
        Consecutive blocks; the last column of block ``b`` must equal the first
        of block ``b + 1`` (and, with ``periodic``, the last block's last column
        the first block's first).
    periodic : bool, optional
        Close the chain into a ring (the last block joins the first).
    tol : float, optional
        Largest accepted mismatch of a shared face (m).

    Returns
    -------
    EFFDLattice
        The merged rest lattice.

    Raises
    ------
    ValueError
        If a block has the wrong shape, two neighbouring blocks do not share
        their face (the merged lattice would tear) or ``tol`` is negative or
        not finite.
    TypeError
        If ``blocks`` is not a sequence of arrays.

    See Also
    --------
    cylindrical_lattice : a ready-made ring of blocks.
    animlib.deformation.ffd.bezier_volume : one block's map.
    course/13_deformation.ipynb : the deformation chapter (EFFD).

    Examples
    --------
    >>> from animlib.deformation import lattice_control_points
    >>> a = lattice_control_points([0, 0, 0], np.eye(3), (4, 2, 2))
    >>> b = lattice_control_points([1, 0, 0], np.eye(3), (4, 2, 2))
    >>> merge_blocks([a, b]).control_points.shape
    (7, 2, 2, 3)
    """
    if isinstance(blocks, np.ndarray) and blocks.ndim == 5:
        blocks = list(blocks)
    if not isinstance(blocks, (list, tuple)):
        raise TypeError(f"Expected `blocks` to be a list of (4, R, K, 3) control nets, got "
                        f"{type(blocks).__name__}")
    blocks = [check_array(block, f"blocks[{i}]", shape=(4, None, None, 3))
              for i, block in enumerate(blocks)]
    tol = check_scalar(tol, "tol", low=0.0)
    if not blocks:
        raise ValueError("Expected `blocks` to hold at least one block, got none")
    shape = blocks[0].shape
    for i, block in enumerate(blocks):
        if block.shape != shape:
            raise ValueError(f"Expected `blocks` to have one shape, got {shape} and {block.shape} "
                             f"(block {i})")
    pairs = list(zip(range(len(blocks) - 1), range(1, len(blocks))))
    if periodic:
        pairs.append((len(blocks) - 1, 0))
    for a, b in pairs:
        gap = np.abs(blocks[a][-1] - blocks[b][0]).max()
        if gap > tol:
            raise ValueError(f"Expected `blocks` {a} and {b} to share their face, got a gap of "
                             f"{gap:.3g} m (the merged lattice would tear)")
    columns = [block[:3] for block in blocks]
    if not periodic:
        columns.append(blocks[-1][3:])
    return EFFDLattice(np.concatenate(columns), len(blocks), bool(periodic))


def cylindrical_lattice(radius, height, *, n_sectors=4, inner_radius=0.0, height_degree=1,
                        radial_degree=1, center=(0.0, 0.0, 0.0)):
    r"""A cylindrical EFFD lattice about the z axis: a ring of ``n_sectors`` merged blocks.

    Each block is a sector of angle :math:`\phi = 2\pi / n`: cubic Bezier arcs
    around (end points on the circle, inner control points at
    :math:`\tfrac43\tan(\phi/4)` times the radius along the tangents; the arc
    is within 3e-4 of a circle for 4 sectors), degree ``radial_degree`` from
    ``inner_radius`` to ``radius``, degree ``height_degree`` along z.  The
    rest lattice is C1 around the ring.  With ``inner_radius = 0`` the blocks
    meet on the axis, where the lattice map is singular (handled by the
    damped Newton).

    Parameters
    ----------
    radius, height : float
        (m), > 0.
    n_sectors : int, optional
        Blocks around (>= 3).
    inner_radius : float, optional
        (m), ``0 <= inner_radius < radius``.
    height_degree, radial_degree : int, optional
        >= 1.
    center : array_like, shape (3,), optional
        Centre of the cylinder.

    Returns
    -------
    EFFDLattice
        ``control_points`` of shape ``(3 * n_sectors, radial_degree + 1, height_degree + 1, 3)``.

    Raises
    ------
    ValueError
        If ``radius`` or ``height`` is not positive, ``n_sectors < 3``,
        ``inner_radius`` outside ``[0, radius)``, a degree below 1 or ``center``
        not a finite ``(3,)``.
    TypeError
        If a count or degree is not an integer.

    See Also
    --------
    merge_blocks : the general merge.
    effd : deform with the lattice.
    course/13_deformation.ipynb : the deformation chapter (EFFD).

    Examples
    --------
    >>> lattice = cylindrical_lattice(1.0, 2.0)
    >>> lattice.control_points.shape, lattice.n_blocks, lattice.periodic
    ((12, 2, 2, 3), 4, True)
    """
    radius = check_scalar(radius, "radius", low=0.0, low_inclusive=False)
    height = check_scalar(height, "height", low=0.0, low_inclusive=False)
    n = check_scalar(n_sectors, "n_sectors", low=3, integer=True)
    inner = check_scalar(inner_radius, "inner_radius", low=0.0, high=radius, high_inclusive=False)
    hd = check_scalar(height_degree, "height_degree", low=1, integer=True)
    rd = check_scalar(radial_degree, "radial_degree", low=1, integer=True)
    center = check_array(center, "center", shape=(3,))
    phi = 2.0 * np.pi / n
    k = 4.0 / 3.0 * np.tan(phi / 4.0)
    start = phi * np.arange(n)
    ring = []
    for a in start:
        p0 = np.array([np.cos(a), np.sin(a)])
        p3 = np.array([np.cos(a + phi), np.sin(a + phi)])
        t0 = np.array([-np.sin(a), np.cos(a)])
        t3 = np.array([-np.sin(a + phi), np.cos(a + phi)])
        ring.extend([p0, p0 + k * t0, p3 - k * t3])
    ring = np.array(ring)                                           # (3n, 2), unit radius
    rho = np.linspace(inner, radius, rd + 1)
    z = np.linspace(-height / 2, height / 2, hd + 1)
    P = np.empty((3 * n, rd + 1, hd + 1, 3))
    P[..., 0] = ring[:, None, None, 0] * rho[None, :, None]
    P[..., 1] = ring[:, None, None, 1] * rho[None, :, None]
    P[..., 2] = z[None, None, :]
    return EFFDLattice(P + center, n, True)


def continuity_error(lattice, control_points=None):
    r"""C1 defect at each seam: :math:`\max |(P_{3b+1} - P_{3b}) - (P_{3b} - P_{3b-1})|` (m).

    .. math::

        \delta_b = \max \bigl|(P_{3b+1} - P_{3b}) - (P_{3b} - P_{3b-1})\bigr|

    Zero when the blocks join with continuous first derivatives (the shared
    control points midway between their neighbours).  Shape (n_seams,).

    Parameters
    ----------
    lattice : EFFDLattice
        The rest lattice.
    control_points : array_like, shape like ``lattice.control_points``, optional
        Moved control points (default: the rest ones).

    Returns
    -------
    numpy.ndarray, shape (n_seams,)
        The largest C1 defect at each seam, metres.

    Raises
    ------
    TypeError
        If ``lattice`` is not an `EFFDLattice`.
    ValueError
        If ``control_points`` does not have the lattice's shape or is not finite.

    See Also
    --------
    enforce_continuity : remove the defect.
    course/13_deformation.ipynb : the deformation chapter (EFFD).

    Examples
    --------
    >>> lattice = cylindrical_lattice(1.0, 2.0)
    >>> float(continuity_error(lattice).max()) < 1e-12
    True
    """
    lattice = _check_lattice(lattice)
    P = lattice.control_points if control_points is None else check_array(
        control_points, "control_points", shape=lattice.control_points.shape)
    A = len(P)
    seams = lattice.seams
    before, after = (seams - 1) % A, (seams + 1) % A
    defect = P[after] - 2.0 * P[seams] + P[before]
    return np.linalg.norm(defect, axis=-1).reshape(len(seams), -1).max(axis=1)


def enforce_continuity(lattice, control_points):
    r"""Restore C1 across the seams: each shared control point moves midway between its neighbours.

    Returns a new array, shape as ``control_points``.

    Parameters
    ----------
    lattice : EFFDLattice
        The rest lattice.
    control_points : array_like, shape like ``lattice.control_points``
        Moved control points, metres.

    Returns
    -------
    numpy.ndarray, shape like ``control_points``
        A copy with every shared seam point midway between its neighbours.

    Raises
    ------
    TypeError
        If ``lattice`` is not an `EFFDLattice`.
    ValueError
        If ``control_points`` does not have the lattice's shape or is not finite.

    See Also
    --------
    continuity_error : measure the defect.
    course/13_deformation.ipynb : the deformation chapter (EFFD).

    Examples
    --------
    >>> lattice = cylindrical_lattice(1.0, 2.0)
    >>> P = lattice.control_points.copy()
    >>> P[1] += 0.3                         # an inner control point next to seam 0
    >>> bool(continuity_error(lattice, P).max() > 0.1), bool(continuity_error(lattice, enforce_continuity(lattice, P)).max() < 1e-12)
    (True, True)
    """
    lattice = _check_lattice(lattice)
    P = check_array(control_points, "control_points", shape=lattice.control_points.shape, copy=True)
    A = len(P)
    seams = lattice.seams
    P[seams] = 0.5 * (P[(seams - 1) % A] + P[(seams + 1) % A])
    return P


@dataclass(frozen=True)
class EFFDParameters:
    """World -> lattice inversion result and its convergence report.

    Attributes
    ----------
    block : numpy.ndarray of int, shape (N,)
        The block holding each point (-1 outside the lattice).
    stu : numpy.ndarray, shape (N, 3)
        Lattice coordinates within that block (for outside points: those of
        the block whose solution came closest).
    inside : numpy.ndarray of bool, shape (N,)
        True where the point lies in a block (``(s, t, u)`` in the unit cube).
    converged : numpy.ndarray of bool, shape (N,)
        Newton met the tolerance (for the chosen block).
    iterations : numpy.ndarray of int, shape (N,)
        Newton iterations spent on the chosen block.
    residual : numpy.ndarray, shape (N,)
        :math:`|X_0(s, t, u) - x|` (m).

    See Also
    --------
    effd_parameters : compute them.
    effd : reuse them with ``params=``.
    course/13_deformation.ipynb : the deformation chapter (EFFD).
    """

    block: np.ndarray
    stu: np.ndarray
    inside: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray

    def summary(self):
        """A dict: points, inside, converged (of inside), max iterations and residual."""
        inside = self.inside
        return {
            "points": int(len(self.inside)),
            "inside": int(inside.sum()),
            "converged": int(self.converged[inside].sum()),
            "max_iterations": int(self.iterations.max()) if len(self.iterations) else 0,
            "max_residual": float(self.residual[inside].max()) if inside.any() else 0.0,
        }


def _newton(points, net, stu, tol, max_iter):
    """Damped Gauss-Newton for X(stu) = points in one block; returns stu, its, residual, ok."""
    n = len(points)
    iterations = np.zeros(n, np.int64)
    active = np.ones(n, bool)
    scale = max(np.ptp(net.reshape(-1, 3), axis=0).max(), 1e-300)
    mu = 1e-10 * scale ** 2
    residual = np.linalg.norm(bezier_volume(stu, net) - points, axis=1)
    for _ in range(max_iter):
        idx = np.flatnonzero(active & (residual > tol * scale))
        if len(idx) == 0:
            break
        x = stu[idx]
        r = bezier_volume(x, net) - points[idx]
        J = bezier_volume_jacobian(x, net)
        JT = np.swapaxes(J, 1, 2)
        H = JT @ J + mu * np.eye(3)
        step = np.linalg.solve(H, -(JT @ r[..., None]))[..., 0]
        # backtrack: accept the full step unless the residual grows
        new = np.clip(x + step, -1.0, 2.0)
        new_r = np.linalg.norm(bezier_volume(new, net) - points[idx], axis=1)
        old_r = np.linalg.norm(r, axis=1)
        worse = new_r > old_r
        if np.any(worse):
            half = np.clip(x[worse] + 0.5 * step[worse], -1.0, 2.0)
            new[worse] = half
            new_r[worse] = np.linalg.norm(bezier_volume(half, net) - points[idx][worse], axis=1)
        stu[idx] = new
        residual[idx] = new_r
        iterations[idx] += 1
        stalled = np.abs(new_r - old_r) <= 1e-15 * scale
        active[idx[stalled & (new_r > tol * scale)]] = False
    return stu, iterations, residual, residual <= tol * scale


def effd_parameters(points, lattice, *, tol=1e-10, max_iter=30, samples=6):
    r"""Invert the rest lattice: each point's block and :math:`(s, t, u)`, with a convergence report.

    Solves :math:`X_0^{(b)}(s, t, u) = x` in every block :math:`b` by damped
    Newton, started at the nearest of ``samples**3`` parameter samples of the
    block; a point is inside block :math:`b` if the solution converged with
    :math:`(s, t, u) \in [0, 1]^3`.  A rest lattice that folds over itself
    (not invertible) gives some points several preimages; the first block
    (in order) that contains the point wins.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        World points to embed, metres.
    lattice : EFFDLattice
        The rest lattice.
    tol : float, optional
        Residual tolerance relative to the lattice size.
    max_iter : int, optional
        Newton iterations per block (>= 1).
    samples : int, optional
        Starting-guess samples per direction (>= 2).

    Returns
    -------
    EFFDParameters
        Block, :math:`(s, t, u)`, inside and convergence flags, iterations and residuals.

    Raises
    ------
    TypeError
        If ``lattice`` is not an `EFFDLattice`.
    ValueError
        If ``points`` is not a finite ``(N, 3)``, ``tol <= 0``,
        ``max_iter < 1`` or ``samples < 2``.

    Warns
    -----
    ConvergenceWarning
        If a point inside the lattice did not converge (its best estimate is kept).

    See Also
    --------
    effd : uses these parameters.
    animlib.errors.ConvergenceWarning : the warning emitted.
    course/13_deformation.ipynb : the deformation chapter (EFFD).

    Examples
    --------
    >>> lattice = cylindrical_lattice(1.0, 2.0)
    >>> params = effd_parameters([[0.5, 0.2, 0.1], [3.0, 0.0, 0.0]], lattice)
    >>> params.inside.tolist(), params.summary()["converged"]
    ([True, False], 1)
    """
    from scipy.spatial import cKDTree

    lattice = _check_lattice(lattice)
    points = check_array(points, "points", shape=(None, 3))
    tol = check_scalar(tol, "tol", low=0.0, low_inclusive=False)
    max_iter = check_scalar(max_iter, "max_iter", low=1, integer=True)
    samples = check_scalar(samples, "samples", low=2, integer=True)
    n = len(points)
    grid = np.linspace(0.0, 1.0, samples)
    starts = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), -1).reshape(-1, 3)
    best = dict(block=-np.ones(n, np.int64), stu=np.zeros((n, 3)), inside=np.zeros(n, bool),
                converged=np.zeros(n, bool), iterations=np.zeros(n, np.int64),
                residual=np.full(n, np.inf), outside_by=np.full(n, np.inf))
    trees = []
    for b in range(lattice.n_blocks):
        net = block_control_points(lattice, lattice.control_points, b)
        trees.append((net, cKDTree(bezier_volume(starts, net))))
    # the nearest start first; points still outside retry from the next nearest starts
    # (near a singular axis many starts coincide and the nearest can lead astray)
    for attempt in range(3):
        todo = np.flatnonzero(~best["inside"])
        if len(todo) == 0:
            break
        for b, (net, tree) in enumerate(trees):
            _, nearest = tree.query(points[todo], k=attempt + 1)
            nearest = nearest if attempt == 0 else nearest[:, attempt]
            stu, its, res, ok = _newton(points[todo], net, starts[nearest].copy(), tol, max_iter)
            outside_by = np.max(np.maximum(np.maximum(-stu, stu - 1.0), 0.0), axis=1)
            inside = ok & (outside_by <= _INSIDE_TOL)
            was_inside = best["inside"][todo]
            better = (inside & ~was_inside) | (~was_inside & ~inside & (
                outside_by + res < best["outside_by"][todo] + best["residual"][todo]))
            rows = todo[better]
            best["block"][rows] = b
            for key, value in (("stu", stu), ("inside", inside), ("converged", ok),
                               ("residual", res), ("outside_by", outside_by)):
                best[key][rows] = value[better]
            best["iterations"][todo] = np.maximum(best["iterations"][todo], its)
    block = np.where(best["inside"], best["block"], -1)
    lost = ~best["inside"] & ~best["converged"] & (best["outside_by"] <= _INSIDE_TOL)
    if np.any(lost):
        warnings.warn(f"EFFD inversion did not converge for {int(lost.sum())} point(s) within "
                      f"{max_iter} Newton iterations (largest residual "
                      f"{best['residual'][lost].max():.3g} m); they are treated as outside",
                      ConvergenceWarning, stacklevel=2)
    return EFFDParameters(block, best["stu"], best["inside"], best["converged"],
                          best["iterations"], best["residual"])


def effd(points, lattice, control_points, *, params=None, outside="keep"):
    r"""Deform points with an EFFD lattice whose control points moved.

    .. math:: x' = X^{(b)}(s, t, u) \text{ with the moved control points}, \qquad
              X_0^{(b)}(s, t, u) = x .

    Parameters
    ----------
    points : array_like, shape (N, 3)
        World points, metres.
    lattice : EFFDLattice
        The rest lattice.
    control_points : array_like, shape like ``lattice.control_points``
        The moved control points (shared seam points move both blocks).
    params : EFFDParameters, optional
        A previous :func:`effd_parameters` result for these points (the
        expensive part; reuse it while only the control points change).
    outside : {"keep", "raise"}, optional
        Points outside the lattice stay where they are (continuous if the
        lattice's outer control points did not move), or raise ``ValueError``.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        The deformed points :math:`x'`, metres.

    Raises
    ------
    TypeError
        If ``lattice`` is not an `EFFDLattice`.
    ValueError
        If ``points`` is not a finite ``(N, 3)``, ``control_points`` does not
        have the lattice's shape, ``outside`` is unknown, ``params`` does not
        belong to these points, or (``outside="raise"``) a point lies outside
        the lattice.

    See Also
    --------
    effd_parameters : the expensive inversion.
    animlib.deformation.ffd.ffd : the single-block FFD.
    course/13_deformation.ipynb : the deformation chapter (EFFD).

    Examples
    --------
    >>> lattice = cylindrical_lattice(1.0, 2.0)
    >>> p = np.array([[0.3, 0.4, 0.5]])
    >>> bool(np.allclose(effd(p, lattice, lattice.control_points), p))
    True
    """
    points = check_array(points, "points", shape=(None, 3))
    lattice = _check_lattice(lattice)
    control_points = check_array(control_points, "control_points",
                                 shape=lattice.control_points.shape)
    if outside not in ("keep", "raise"):
        raise ValueError(f"Expected `outside` to be 'keep' or 'raise', got {outside!r}")
    if params is None:
        params = effd_parameters(points, lattice)
    elif not isinstance(params, EFFDParameters) or len(params.block) != len(points):
        raise ValueError("Expected `params` to be the EFFDParameters of these `points`")
    if outside == "raise" and not np.all(params.inside):
        raise ValueError(f"Expected `points` inside the lattice, got {int((~params.inside).sum())} "
                         f"outside (first: index {int(np.argmax(~params.inside))})")
    out = points.copy()
    for b in range(lattice.n_blocks):
        mine = params.block == b
        if np.any(mine):
            out[mine] = bezier_volume(params.stu[mine], block_control_points(lattice, control_points, b))
    return out
