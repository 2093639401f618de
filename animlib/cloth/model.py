"""Mass-spring cloth models: grids, triangle meshes, springs, lumped masses.

The cloth is a set of particles ``i`` with rest positions, lumped masses
:math:`m_i` and springs ``(i, j)`` with rest length :math:`L_{ij}`, stiffness
:math:`k_{ij}` and damping :math:`c_{ij}`.  The sheet (布料的弹簧-质点模型)
names three kinds of spring:

* structural springs (结构弹簧) join the left/right/up/down neighbours,
* shear springs (剪切弹簧) join the diagonal neighbours,
* bend springs (弯曲弹簧) join the neighbours two apart.

Pinned particles have ``inv_mass == 0`` (the course convention).  Units are SI
(m, s, kg) and the world is z-up: ``GRAVITY = (0, 0, -9.81)``.

Everything expensive (the sparsity pattern of the implicit system, the
spring-to-particle incidence matrix, the colouring used by Provot's
constraint, the critical time steps) is computed once by :func:`make_params`
(and so by :func:`build_grid_cloth`, :func:`build_mesh_cloth` and
:func:`build_choi_ko_cloth`), never inside a time step.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .._validation import check_array, check_indices, check_scalar
from ..simulation import GRAVITY
from .topology import precompute

__all__ = [
    "GRAVITY",
    "STRUCTURAL",
    "SHEAR",
    "BEND",
    "SPRING_KINDS",
    "State",
    "Params",
    "Plane",
    "Sphere",
    "grid_springs",
    "mesh_springs",
    "grid_faces",
    "grid_positions",
    "lumped_masses",
    "make_params",
    "build_grid_cloth",
    "build_mesh_cloth",
    "build_choi_ko_cloth",
    "pin",
    "rest_state",
]

STRUCTURAL, SHEAR, BEND = 0, 1, 2
SPRING_KINDS = ("structural", "shear", "bend")
LINEAR_SOLVERS = ("deflated", "two_level", "block_jacobi", "direct")
"""The implicit step's solvers of ``Params.linear_solver`` (the first is the default)."""


@dataclass(frozen=True, eq=False)
class State:
    """The cloth's state.

    Attributes
    ----------
    positions : ndarray, shape (n, 3)
        Particle positions :math:`\\mathbf{x}_i` in m.
    velocities : ndarray, shape (n, 3)
        Particle velocities :math:`\\mathbf{v}_i` in m/s.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.
    """

    positions: np.ndarray
    velocities: np.ndarray


@dataclass(frozen=True, eq=False)
class Plane:
    """A ground plane ``normal . (x - point) >= 0`` the cloth must stay above.

    ``offset`` is a thickness (m) kept between cloth and plane; ``friction`` is
    the Coulomb coefficient applied to the tangential velocity at contact.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.
    """

    point: np.ndarray = field(default_factory=lambda: np.zeros(3))
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    friction: float = 0.3
    offset: float = 0.0


@dataclass(frozen=True, eq=False)
class Sphere:
    """A solid sphere the cloth must stay outside of (centre in m, radius in m).

    See Also
    --------
    Plane : the other collider.
    course/10_cloth.ipynb : the chapter notebook.
    """

    center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    radius: float = 1.0
    friction: float = 0.3
    offset: float = 0.0


@dataclass(frozen=True, eq=False)
class Params:
    """Parameters of a mass-spring cloth (build it with :func:`make_params`).

    Attributes
    ----------
    springs : ndarray of int, shape (s, 2)
        Particle pairs ``(i, j)``.
    rest_lengths : ndarray, shape (s,)
        :math:`L_{ij}` in m, all positive.
    stiffness : ndarray, shape (s,)
        :math:`k_{ij}` in N/m.
    damping : ndarray, shape (s,)
        :math:`c_{ij}` in N s/m, along the spring.
    kinds : ndarray of int, shape (s,)
        ``STRUCTURAL`` (0), ``SHEAR`` (1) or ``BEND`` (2).
    mass : ndarray, shape (n,)
        Lumped masses :math:`m_i` in kg, all positive (also for pinned points,
        whose mass enters only the preconditioner).
    inv_mass : ndarray, shape (n,)
        :math:`1/m_i`, ``0`` for pinned particles.
    faces : ndarray of int, shape (m, 3)
        Triangles for drawing and for the lumped masses (may be empty).
    gravity : ndarray, shape (3,)
        Acceleration of gravity in m/s^2.
    drag : float
        Air drag :math:`d` in 1/s: the force :math:`-d\\,m_i(\\mathbf{v}_i - \\mathbf{w})`.
    wind : ndarray, shape (3,)
        Wind velocity :math:`\\mathbf{w}` in m/s (acts through the drag).
    buckling : ndarray of bool, shape (s,)
        Springs that follow Choi & Ko's buckling model under compression.
    bending_stiffness : ndarray, shape (s,)
        :math:`k_b` in N m^2 of the buckling springs.
    colliders : tuple of Plane / Sphere
        Obstacles, resolved after each step.
    tau_c : float
        Provot's largest allowed elongation rate (0.1 = 10 %).
    provot_iterations : int
        Largest number of sweeps of Provot's inverse-dynamics constraint per
        step (500); the sweeps stop once every spring is within the limit and
        warn with :class:`animlib.errors.ConvergenceWarning` if they cannot.
    method : str
        Integrator used by :func:`animlib.cloth.step`: ``"explicit"``,
        ``"symplectic"``, ``"provot"`` or ``"implicit"``.
    cg_tol, cg_max_iter : float, int
        Relative tolerance and iteration cap of the implicit step's PCG
        (see :func:`animlib.cloth.block_jacobi_pcg` for the test); a step
        that reaches the cap warns with
        :class:`animlib.errors.ConvergenceWarning`.  On the 64x64 benchmark cloth
        (k = 1000 N/m, h = 1/30 s) ``cg_tol = 1e-3`` takes about 18
        deflated iterations (17-35 over the first 30 steps of the falling
        cloth) and leaves a relative error of about 0.4 % in
        :math:`\\Delta\\mathbf{v}` against a direct solve (additive two-level:
        about 26 iterations, 0.8 %; block Jacobi alone: 280-290 iterations,
        1.2 %).
    linear_solver : str
        How the implicit step solves its linear system: ``"deflated"`` (the
        default: block-Jacobi preconditioned conjugate gradients deflated by
        the translations of aggregates of particles,
        :func:`animlib.cloth.deflated_pcg`), ``"two_level"`` (the same coarse
        space as an additive correction to block Jacobi), ``"block_jacobi"``
        (block Jacobi alone) or ``"direct"`` (sparse LU, exact up to
        round-off, slower on large cloths).
    coarse_spacing : float
        Aggregate size of the ``"deflated"`` and ``"two_level"`` solvers, in
        structural rest lengths (see :func:`animlib.cloth.coarse_space`).
    max_speed : float
        A step whose speeds exceed this (m/s) is reported as a blow-up.
    grid_shape : tuple of int or None
        ``(rows, cols)`` of a grid cloth.

    rest_positions : ndarray, shape (n, 3)
        The rest state (for the stability limits and the coarse space).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Notes
    -----
    ``Params`` holds physics only, as read-only arrays. Derived data lives apart:
    the springs' :class:`~animlib.cloth.topology.Topology` (incidence matrix,
    sparsity pattern, colouring) from :func:`animlib.cloth.precompute`, and the
    largest frequency from :func:`animlib.cloth.largest_frequency`, both
    memoised, so ``dataclasses.replace(params, stiffness=...)`` is always
    consistent.
    """

    springs: np.ndarray
    rest_lengths: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    kinds: np.ndarray
    mass: np.ndarray
    inv_mass: np.ndarray
    faces: np.ndarray
    gravity: np.ndarray
    drag: float
    buckling: np.ndarray
    bending_stiffness: np.ndarray
    colliders: tuple = ()
    wind: np.ndarray = field(default_factory=lambda: np.zeros(3))
    tau_c: float = 0.1
    provot_iterations: int = 500
    method: str = "implicit"
    cg_tol: float = 1e-3
    cg_max_iter: int = 1000
    linear_solver: str = "deflated"
    coarse_spacing: float = 4.0
    max_speed: float = 1e3
    grid_shape: tuple | None = None
    rest_positions: np.ndarray | None = None

    def __post_init__(self):
        _check_params_fields(self)
        # Plain data with no hidden state: the arrays are read-only copies, so a
        # derived object built from them (topology, largest frequency) cannot go stale.
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray) and value.flags.writeable:
                value = value.copy()
                value.flags.writeable = False
                object.__setattr__(self, f.name, value)

    def __repr__(self):
        counts = np.bincount(self.kinds, minlength=3).tolist()
        return (f"Params(n_particles={self.n_particles}, springs={self.springs.shape[0]} "
                f"(structural, shear, bend = {counts}), pinned={int(self.pinned.sum())}, "
                f"buckling={int(self.buckling.sum())}, method={self.method!r}, colliders={len(self.colliders)})")

    @property
    def n_particles(self) -> int:
        """Number of particles ``n``."""
        return int(self.mass.shape[0])

    @property
    def pinned(self) -> np.ndarray:
        """Boolean mask of the pinned particles (``inv_mass == 0``)."""
        return self.inv_mass == 0.0


def _check_non_negative(array, name, strict=False):
    bad = array <= 0 if strict else array < 0
    if np.any(bad):
        op = ">" if strict else ">="
        raise ValueError(f"Expected `{name}` {op} 0, got minimum {float(np.min(array))}")
    return array


def _check_params_fields(params):
    """Check every float field of a :class:`Params` (also one made by ``dataclasses.replace``).

    O(n + s): run once when a Params is built, never inside a step.
    """
    springs = np.shape(params.springs)
    s = springs[0] if springs else 0
    n = np.shape(params.mass)[0] if np.ndim(params.mass) else 0
    _check_non_negative(check_array(params.rest_lengths, "rest_lengths", (s,)), "rest_lengths", True)
    _check_non_negative(check_array(params.stiffness, "stiffness", (s,)), "stiffness")
    _check_non_negative(check_array(params.damping, "damping", (s,)), "damping")
    _check_non_negative(check_array(params.bending_stiffness, "bending_stiffness", (s,)),
                        "bending_stiffness")
    _check_non_negative(check_array(params.mass, "mass", (None,)), "mass", True)
    _check_non_negative(check_array(params.inv_mass, "inv_mass", (n,)), "inv_mass")
    check_array(params.gravity, "gravity", (3,))
    check_array(params.wind, "wind", (3,))
    check_scalar(params.drag, "drag", low=0.0)
    for name in ("tau_c", "cg_tol", "coarse_spacing", "max_speed"):
        check_scalar(getattr(params, name), name, low=0.0, low_inclusive=False)
    if params.rest_positions is None:
        raise TypeError("Expected `rest_positions` to be an (n, 3) array, got None")
    check_array(params.rest_positions, "rest_positions", (n, 3))


def _check_state(state, params=None, name="state"):
    """Check a cloth :class:`State` (and its size against ``params``); O(n)."""
    if not isinstance(state, State):
        raise TypeError(f"Expected `{name}` to be a cloth State, got {type(state).__name__}")
    if params is not None and not isinstance(params, Params):
        raise TypeError(f"Expected `params` to be a cloth Params, got {type(params).__name__}")
    n = None if params is None else params.n_particles
    check_array(state.positions, f"{name}.positions", (n, 3))
    check_array(state.velocities, f"{name}.velocities", (n, 3))
    return state


# ----------------------------------------------------------------------------
# Grids
# ----------------------------------------------------------------------------

def _check_grid_shape(shape, name="shape"):
    if not (isinstance(shape, (tuple, list)) and len(shape) == 2):
        raise ValueError(f"Expected `{name}` to be (rows, cols), got {shape!r}")
    rows = check_scalar(shape[0], f"{name}[0]", low=2, integer=True)
    cols = check_scalar(shape[1], f"{name}[1]", low=2, integer=True)
    return rows, cols


def grid_positions(shape, size=(1.0, 1.0), orientation="horizontal", origin=(0.0, 0.0, 0.0)):
    """Rest positions of a ``rows x cols`` grid cloth.

    Particle ``(r, c)`` has index ``r * cols + c``.  ``"horizontal"`` lays the
    cloth in the plane ``z = origin_z`` (x along columns, y along rows);
    ``"vertical"`` hangs it in the xz plane with row 0 on top (a flag or a
    curtain).

    Parameters
    ----------
    shape : (int, int)
        ``(rows, cols)``, each at least 2.
    size : (float, float)
        ``(width, height)`` in m, along columns and rows.
    orientation : {"horizontal", "vertical"}
    origin : (3,) array_like
        Position of particle ``(0, 0)``.

    Returns
    -------
    ndarray, shape (rows * cols, 3)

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
    >>> grid_positions((2, 3), size=(2.0, 1.0))[-1].tolist()
    [2.0, 1.0, 0.0]
    """
    rows, cols = _check_grid_shape(shape)
    if isinstance(size, (str, bytes)) or np.ndim(size) != 1 or len(size) != 2:
        raise TypeError(f"Expected `size` to be (width, height) in m, got {size!r}")
    width = check_scalar(size[0], "size[0]", low=0.0, low_inclusive=False)
    height = check_scalar(size[1], "size[1]", low=0.0, low_inclusive=False)
    origin = check_array(origin, "origin", (3,))
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    u = (c.ravel() / (cols - 1)) * width
    w = (r.ravel() / (rows - 1)) * height
    positions = np.zeros((rows * cols, 3))
    if orientation == "horizontal":
        positions[:, 0], positions[:, 1] = u, w
    elif orientation == "vertical":
        positions[:, 0], positions[:, 2] = u, -w
    else:
        raise ValueError(f"Expected `orientation` in ('horizontal', 'vertical'), got {orientation!r}")
    return positions + origin


def grid_faces(shape):
    """Two triangles per grid cell, counter-clockwise seen from +z (horizontal).

    Parameters
    ----------
    shape : (int, int)
        ``(rows, cols)``.

    Returns
    -------
    ndarray of int, shape (2 (rows - 1)(cols - 1), 3)

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> grid_faces((2, 2)).tolist()
    [[0, 1, 3], [0, 3, 2]]
    """
    rows, cols = _check_grid_shape(shape)
    idx = np.arange(rows * cols).reshape(rows, cols)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    return np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)]).astype(np.int64)


def grid_springs(shape, scheme="provot"):
    """Springs of a grid cloth and their kinds.

    ``scheme="provot"`` gives the sheet's three kinds: structural
    ``(i, j)-(i±1, j), (i, j±1)``, shear ``(i±1, j±1)`` and bend
    ``(i±2, j), (i, j±2)``.  ``scheme="choi_ko"`` gives Choi & Ko's two
    connection types: type 1 (sequential, 顺序连接) ``(i±1, j), (i, j±1),
    (i±1, j±1)`` and type 2 (interlaced, 隔行连接) ``(i±2, j), (i, j±2),
    (i±2, j±2)``; type-1 springs are returned with kinds STRUCTURAL/SHEAR and
    type-2 springs with kind BEND.

    Returns
    -------
    springs : ndarray of int, shape (s, 2)
    kinds : ndarray of int, shape (s,)

    Parameters
    ----------
    shape : (int, int)
        ``(rows, cols)``, each at least 2.
    scheme : {"provot", "choi_ko"}

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> springs, kinds = grid_springs((3, 3))
    >>> np.bincount(kinds).tolist()   # 12 structural, 8 shear, 6 bend
    [12, 8, 6]
    """
    rows, cols = _check_grid_shape(shape)
    if scheme not in ("provot", "choi_ko"):
        raise ValueError(f"Expected `scheme` in ('provot', 'choi_ko'), got {scheme!r}")
    idx = np.arange(rows * cols).reshape(rows, cols)

    def pairs(dr, dc):
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        if r1 <= r0 or c1 <= c0:
            return np.zeros((0, 2), dtype=np.int64)
        a = idx[r0:r1, c0:c1].ravel()
        b = idx[r0 + dr:r1 + dr, c0 + dc:c1 + dc].ravel()
        return np.stack([a, b], 1)

    groups = [
        (STRUCTURAL, [(0, 1), (1, 0)]),
        (SHEAR, [(1, 1), (1, -1)]),
        (BEND, [(0, 2), (2, 0)] + ([(2, 2), (2, -2)] if scheme == "choi_ko" else [])),
    ]
    springs, kinds = [], []
    for kind, offsets in groups:
        for dr, dc in offsets:
            p = pairs(dr, dc)
            springs.append(p)
            kinds.append(np.full(len(p), kind, dtype=np.int64))
    return np.concatenate(springs).astype(np.int64), np.concatenate(kinds)


# ----------------------------------------------------------------------------
# Triangle meshes
# ----------------------------------------------------------------------------

def _check_mesh(positions, faces):
    positions = check_array(positions, "positions", (None, 3))
    faces = check_indices(faces, "faces", positions.shape[0], shape=(None, 3))
    if faces.shape[0] == 0:
        raise ValueError("Expected `faces` to hold at least one triangle, got 0")
    e1 = positions[faces[:, 1]] - positions[faces[:, 0]]
    e2 = positions[faces[:, 2]] - positions[faces[:, 0]]
    double_area = np.linalg.norm(np.cross(e1, e2), axis=1)
    scale = np.maximum(np.einsum("ij,ij->i", e1, e1), np.einsum("ij,ij->i", e2, e2))
    bad = np.flatnonzero(double_area <= 1e-12 * np.maximum(scale, 1e-300))
    if bad.size:
        raise ValueError(
            f"Expected `faces` to be non-degenerate triangles, got {bad.size} zero-area "
            f"triangle(s), first at face index {bad[:5].tolist()}"
        )
    return positions, faces


def lumped_masses(positions, faces, density=0.1):
    """Lumped particle masses: a third of each adjacent triangle's mass.

    .. math:: m_i = \\frac{\\rho}{3} \\sum_{t \\ni i} A_t

    Parameters
    ----------
    positions : (n, 3) array_like
        Rest positions in m.
    faces : (m, 3) array_like of int
        Triangles.
    density : float
        Areal density :math:`\\rho` in kg/m^2 (0.1 to 0.3 for real fabrics).

    Returns
    -------
    ndarray, shape (n,)

    Raises
    ------
    ValueError
        For degenerate triangles, out-of-range indices, non-positive density or
        a vertex in no triangle (it would get zero mass).

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0]])
    >>> lumped_masses(V, [[0, 1, 2]], density=3.0).tolist()
    [0.5, 0.5, 0.5]
    """
    positions, faces = _check_mesh(positions, faces)
    density = check_scalar(density, "density", low=0.0, low_inclusive=False)
    e1 = positions[faces[:, 1]] - positions[faces[:, 0]]
    e2 = positions[faces[:, 2]] - positions[faces[:, 0]]
    area = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)
    mass = np.bincount(faces.ravel(), weights=np.repeat(area * density / 3.0, 3),
                       minlength=positions.shape[0])
    lonely = np.flatnonzero(mass <= 0)
    if lonely.size:
        raise ValueError(
            f"Expected every vertex of `positions` to lie in a face, got {lonely.size} "
            f"isolated vertex(es), first {lonely[:5].tolist()}"
        )
    return mass


def mesh_springs(positions, faces, rel_tol=1e-9):
    """Structural, shear and bend springs of a general triangle mesh.

    * Every edge is a spring.  An edge that is the strictly longest edge of each
      triangle it belongs to is a *shear* spring (the diagonal of a
      triangulated quad); the other edges are *structural*.
    * Across each interior edge ``(a, b)`` shared by triangles ``(a, b, c)``
      and ``(b, a, d)`` a hinge spring ``(c, d)`` is added: a *shear* spring
      when ``(a, b)`` is a shear edge (it is then the quad's other diagonal),
      otherwise a *bend* spring, which resists folding about ``(a, b)``.

    On a triangulated grid this gives exactly the grid's structural and shear
    springs; on an equilateral mesh every edge is structural.

    Returns
    -------
    springs : ndarray of int, shape (s, 2)
    kinds : ndarray of int, shape (s,)

    Parameters
    ----------
    positions : (n, 3) array_like
        Rest positions (m).
    faces : (m, 3) array_like of int
        Triangles.
    rel_tol : float
        Relative margin for "strictly longest".

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    >>> springs, kinds = mesh_springs(V, [[0, 1, 3], [0, 3, 2]])
    >>> np.bincount(kinds, minlength=3).tolist()   # 4 sides, 2 diagonals
    [4, 2, 0]
    """
    positions, faces = _check_mesh(positions, faces)
    m = faces.shape[0]
    # half-edges (a, b) with opposite vertex c, for each face corner
    a = faces[:, [0, 1, 2]].ravel()
    b = faces[:, [1, 2, 0]].ravel()
    c = faces[:, [2, 0, 1]].ravel()
    lengths = np.linalg.norm(positions[b] - positions[a], axis=1)
    per_face = lengths.reshape(m, 3)
    longest = per_face.max(axis=1, keepdims=True)
    second = np.sort(per_face, axis=1)[:, 1:2]
    strict_longest = ((per_face >= longest) & (longest > second * (1 + rel_tol))).ravel()

    lo, hi = np.minimum(a, b), np.maximum(a, b)
    n = positions.shape[0]
    key = lo * n + hi
    uniq, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    # an edge is shear when it is the strict longest edge in every face using it
    not_longest = np.bincount(inverse, weights=(~strict_longest).astype(float), minlength=uniq.size)
    edge_shear = not_longest == 0
    edges = np.stack([uniq // n, uniq % n], 1)
    edge_kind = np.where(edge_shear, SHEAR, STRUCTURAL)

    # hinge springs for edges with exactly two faces
    order = np.argsort(inverse, kind="stable")
    inv_sorted = inverse[order]
    starts = np.searchsorted(inv_sorted, np.arange(uniq.size))
    interior = np.flatnonzero(counts == 2)
    first = order[starts[interior]]
    second_half = order[starts[interior] + 1]
    hinge = np.stack([c[first], c[second_half]], 1)
    ok = hinge[:, 0] != hinge[:, 1]
    hinge, interior = hinge[ok], interior[ok]
    hinge_kind = np.where(edge_shear[interior], SHEAR, BEND)
    springs = np.concatenate([edges, np.sort(hinge, axis=1)]).astype(np.int64)
    kinds = np.concatenate([edge_kind, hinge_kind]).astype(np.int64)
    # a hinge may coincide with an existing edge (e.g. on a tetrahedron): drop duplicates
    _, keep = np.unique(springs[:, 0] * n + springs[:, 1], return_index=True)
    keep = np.sort(keep)
    return springs[keep], kinds[keep]


# ----------------------------------------------------------------------------
# Parameters and precomputation
# ----------------------------------------------------------------------------

def _per_kind(value, name, kinds, low=0.0, low_inclusive=True):
    """A scalar, a 3-sequence (structural, shear, bend) or a (s,) array."""
    array = check_array(value, name, None)
    if array.ndim == 0:
        out = np.full(kinds.shape, float(array))
    elif array.shape == (3,) and kinds.shape != (3,):
        out = array[kinds]
    elif array.shape == kinds.shape:
        out = array.astype(float)
    else:
        raise ValueError(
            f"Expected `{name}` to be a scalar, (structural, shear, bend) or shape {kinds.shape}, "
            f"got shape {array.shape}"
        )
    if np.any(out < low) or (not low_inclusive and np.any(out == low)):
        op = ">=" if low_inclusive else ">"
        raise ValueError(f"Expected `{name}` {op} {low}, got minimum {out.min()}")
    return out


def make_params(rest_positions, springs, *, mass, stiffness=1000.0, damping=0.0, kinds=None,
                faces=None, pinned=None, gravity=GRAVITY, drag=0.0, wind=(0.0, 0.0, 0.0), buckling=None,
                bending_stiffness=0.0, colliders=(), tau_c=0.1, provot_iterations=500,
                method="implicit", cg_tol=1e-3, cg_max_iter=1000, max_speed=1e3,
                grid_shape=None, linear_solver="deflated", coarse_spacing=4.0):
    """Validate a mass-spring model and precompute everything a step needs.

    Parameters
    ----------
    rest_positions : (n, 3) array_like
        Positions at which every spring has its rest length (m).
    springs : (s, 2) array_like of int
        Particle pairs.
    mass : float or (n,) array_like
        Particle masses in kg, all positive and finite.
    stiffness, damping : float, (structural, shear, bend) or (s,) array_like
        :math:`k_{ij}` (N/m, > 0) and :math:`c_{ij}` (N s/m, >= 0).
    kinds : (s,) array_like of int, optional
        Spring kinds (default all STRUCTURAL).
    faces : (m, 3) array_like of int, optional
        Triangles, used for drawing.
    pinned : array_like of int or bool mask, optional
        Pinned particles: they get ``inv_mass == 0``.
    gravity : (3,) array_like
        m/s^2.
    drag : float
        Air drag in 1/s.
    wind : (3,) array_like
        Wind velocity in m/s.
    buckling : (s,) array_like of bool, optional
        Springs with Choi & Ko's buckling response to compression.
    bending_stiffness : float or (s,) array_like
        :math:`k_b` (N m^2) of the buckling springs.
    colliders : tuple of Plane / Sphere
    tau_c, provot_iterations, method, cg_tol, cg_max_iter, max_speed, grid_shape, linear_solver,
    coarse_spacing
        See :class:`Params`.

    Returns
    -------
    Params

    Raises
    ------
    ValueError
        Non-finite positions, springs indexing past the particles, zero-length
        springs, non-positive masses or stiffnesses, an unknown method.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> p = make_params([[0., 0, 0], [0, 0, -1]], [[0, 1]], mass=1.0, pinned=[0])
    >>> p.inv_mass.tolist()
    [0.0, 1.0]
    """
    rest_positions = check_array(rest_positions, "rest_positions", (None, 3))
    n = rest_positions.shape[0]
    springs = check_indices(springs, "springs", n, shape=(None, 2))
    if springs.shape[0] == 0:
        raise ValueError("Expected `springs` to hold at least one spring, got 0")
    self_loops = np.flatnonzero(springs[:, 0] == springs[:, 1])
    if self_loops.size:
        raise ValueError(f"Expected `springs` to join two different particles, got i == j at {self_loops[:5].tolist()}")
    rest_lengths = np.linalg.norm(rest_positions[springs[:, 1]] - rest_positions[springs[:, 0]], axis=1)
    scale = max(float(np.ptp(rest_positions, axis=0).max()), 1e-300)
    short = np.flatnonzero(rest_lengths <= 1e-12 * scale)
    if short.size:
        raise ValueError(
            f"Expected `springs` to have positive rest length, got {short.size} zero-length "
            f"spring(s), first at index {short[:5].tolist()}"
        )
    kinds = np.zeros(springs.shape[0], dtype=np.int64) if kinds is None else check_indices(kinds, "kinds", 3, shape=(springs.shape[0],))
    mass_array = check_array(mass, "mass", None)
    mass_array = np.broadcast_to(mass_array, (n,)).astype(float) if mass_array.ndim == 0 else mass_array
    if mass_array.shape != (n,):
        raise ValueError(f"Expected `mass` to be a scalar or have shape ({n},), got {mass_array.shape}")
    if np.any(mass_array <= 0):
        bad = np.flatnonzero(mass_array <= 0)
        raise ValueError(f"Expected `mass` > 0 for every particle, got {bad.size} non-positive, first at {bad[:5].tolist()}")
    stiffness = _per_kind(stiffness, "stiffness", kinds, low=0.0, low_inclusive=False)
    damping = _per_kind(damping, "damping", kinds)
    bending_stiffness = _per_kind(bending_stiffness, "bending_stiffness", kinds)
    inv_mass = 1.0 / mass_array
    if pinned is not None:
        pinned = np.asarray(pinned)
        if pinned.dtype == bool:
            if pinned.shape != (n,):
                raise ValueError(f"Expected boolean `pinned` to have shape ({n},), got {pinned.shape}")
            pinned = np.flatnonzero(pinned)
        pinned = check_indices(pinned, "pinned", n, shape=(None,))
        inv_mass[pinned] = 0.0
    faces = np.zeros((0, 3), dtype=np.int64) if faces is None else check_indices(faces, "faces", n, shape=(None, 3))
    gravity = check_array(gravity, "gravity", (3,), copy=True)
    drag = check_scalar(drag, "drag", low=0.0)
    wind = check_array(wind, "wind", (3,), copy=True)
    buckling = np.zeros(springs.shape[0], bool) if buckling is None else np.asarray(buckling, bool)
    if buckling.shape != (springs.shape[0],):
        raise ValueError(f"Expected `buckling` to have shape ({springs.shape[0]},), got {buckling.shape}")
    if np.any(buckling & (bending_stiffness <= 0)):
        raise ValueError("Expected `bending_stiffness` > 0 on every buckling spring, got 0")
    tau_c = check_scalar(tau_c, "tau_c", low=0.0, low_inclusive=False)
    provot_iterations = check_scalar(provot_iterations, "provot_iterations", low=1, integer=True)
    if method not in ("explicit", "symplectic", "provot", "implicit"):
        raise ValueError(f"Expected `method` in ('explicit', 'symplectic', 'provot', 'implicit'), got {method!r}")
    cg_tol = check_scalar(cg_tol, "cg_tol", low=0.0, low_inclusive=False)
    cg_max_iter = check_scalar(cg_max_iter, "cg_max_iter", low=1, integer=True)
    if linear_solver not in LINEAR_SOLVERS:
        raise ValueError(f"Expected `linear_solver` in {LINEAR_SOLVERS}, got {linear_solver!r}")
    coarse_spacing = check_scalar(coarse_spacing, "coarse_spacing", low=0.0, low_inclusive=False)
    max_speed = check_scalar(max_speed, "max_speed", low=0.0, low_inclusive=False)
    if grid_shape is not None:
        grid_shape = _check_grid_shape(grid_shape, "grid_shape")
        if grid_shape[0] * grid_shape[1] != n:
            raise ValueError(f"Expected `grid_shape` rows * cols == {n} particles, got {grid_shape}")
    for collider in colliders:
        if not isinstance(collider, (Plane, Sphere)):
            raise TypeError(f"Expected `colliders` to hold Plane or Sphere objects, got {type(collider).__name__}")

    params = Params(
        springs=springs, rest_lengths=rest_lengths, stiffness=stiffness, damping=damping,
        kinds=kinds, mass=mass_array, inv_mass=inv_mass, faces=faces, gravity=gravity,
        drag=drag, buckling=buckling, bending_stiffness=bending_stiffness,
        colliders=tuple(colliders), wind=wind, tau_c=tau_c, provot_iterations=provot_iterations,
        method=method, cg_tol=cg_tol, cg_max_iter=cg_max_iter, max_speed=max_speed,
        grid_shape=grid_shape, linear_solver=linear_solver, coarse_spacing=coarse_spacing,
        rest_positions=rest_positions,
    )
    precompute(params)  # the set-up cost is paid here, never inside a step
    return params


def build_grid_cloth(shape=(16, 16), size=(1.0, 1.0), *, orientation="horizontal",
                     origin=(0.0, 0.0, 0.0), density=0.2, stiffness=(1000.0, 1000.0, 100.0),
                     damping=(1.0, 1.0, 0.1), pinned=None, scheme="provot", **kwargs):
    """A rectangular grid cloth with structural, shear and bend springs.

    Masses are lumped from the grid's triangles (:func:`lumped_masses`), so the
    total mass is ``density * width * height``.

    Parameters
    ----------
    shape : (int, int)
        ``(rows, cols)``.
    size : (float, float)
        ``(width, height)`` in m.
    orientation, origin
        See :func:`grid_positions`.
    density : float
        kg/m^2.
    stiffness, damping
        Per kind ``(structural, shear, bend)`` or scalars, N/m and N s/m.
    pinned : array_like of int, bool mask or str, optional
        Indices, or one of ``"top_corners"``, ``"top_edge"``, ``"left_edge"``
        (rows/columns refer to the grid; "top" is row 0).
    scheme : {"provot", "choi_ko"}
        Spring layout, see :func:`grid_springs`.
    **kwargs
        Passed to :func:`make_params` (gravity, drag, colliders, method, ...).

    Returns
    -------
    state : State
        At rest in the flat configuration.
    params : Params

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> state, params = build_grid_cloth((4, 4), density=1.0)
    >>> round(float(params.mass.sum()), 12), params.springs.shape
    (1.0, (58, 2))
    """
    rows, cols = _check_grid_shape(shape)
    positions = grid_positions((rows, cols), size, orientation, origin)
    faces = grid_faces((rows, cols))
    springs, kinds = grid_springs((rows, cols), scheme)
    mass = lumped_masses(positions, faces, density)
    pinned = _named_pins(pinned, rows, cols)
    params = make_params(positions, springs, mass=mass, stiffness=stiffness, damping=damping,
                         kinds=kinds, faces=faces, pinned=pinned, grid_shape=(rows, cols), **kwargs)
    return rest_state(positions), params


def _named_pins(pinned, rows, cols):
    if isinstance(pinned, str):
        idx = np.arange(rows * cols).reshape(rows, cols)
        table = {
            "top_corners": [idx[0, 0], idx[0, -1]],
            "top_edge": idx[0, :],
            "left_edge": idx[:, 0],
            "corners": [idx[0, 0], idx[0, -1], idx[-1, 0], idx[-1, -1]],
        }
        if pinned not in table:
            raise ValueError(f"Expected `pinned` in {tuple(table)} or indices, got {pinned!r}")
        return np.asarray(table[pinned], dtype=np.int64)
    return pinned


def build_mesh_cloth(positions, faces, *, density=0.2, stiffness=(1000.0, 1000.0, 100.0),
                     damping=(1.0, 1.0, 0.1), pinned=None, **kwargs):
    """A cloth from a general triangle mesh (springs from :func:`mesh_springs`).

    Raises
    ------
    ValueError
        Degenerate (zero-area) triangles, faces indexing past the vertices,
        non-finite positions.

    Parameters
    ----------
    positions : (n, 3) array_like
        Rest positions (m).
    faces : (m, 3) array_like of int
    density : float
        kg/m^2.
    stiffness, damping, pinned, **kwargs
        As for :func:`build_grid_cloth`.

    Returns
    -------
    state : State
    params : Params

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    >>> state, params = build_mesh_cloth(V, [[0, 1, 3], [0, 3, 2]], density=2.0)
    >>> float(params.mass.sum())
    2.0
    """
    positions, faces = _check_mesh(positions, faces)
    springs, kinds = mesh_springs(positions, faces)
    mass = lumped_masses(positions, faces, density)
    params = make_params(positions, springs, mass=mass, stiffness=stiffness, damping=damping,
                         kinds=kinds, faces=faces, pinned=pinned, **kwargs)
    return rest_state(positions), params


def build_choi_ko_cloth(shape=(16, 16), size=(1.0, 1.0), *, stiffness=(1000.0, 1000.0, 1000.0),
                        bending_stiffness=1e-3, damping=(1.0, 1.0, 0.1), **kwargs):
    """Choi & Ko's (2002) cloth: type-1 and type-2 connections with buckling.

    Type-1 (sequential) springs resist stretch and shear as linear springs;
    type-2 (interlaced) springs resist stretch linearly and, under
    compression, follow the buckling model of
    :func:`animlib.cloth.buckling_force` (no compression resistance: the
    connection buckles at once).  Integrate with ``method="implicit"``.

    Parameters
    ----------
    shape, size
        As for :func:`build_grid_cloth`.
    stiffness : float or (structural, shear, bend)
        Linear stiffness of type-1 (structural, shear) and, in tension, type-2 (bend) springs, N/m.
    bending_stiffness : float
        :math:`k_b` of the type-2 connections, N m^2.
    damping, **kwargs
        As for :func:`build_grid_cloth`.

    Returns
    -------
    state : State
    params : Params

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
    >>> state, params = build_choi_ko_cloth((5, 5))
    >>> int(params.buckling.sum()), int((~params.buckling).sum())   # type 2, type 1
    (48, 72)
    """
    state, params = build_grid_cloth(shape, size, stiffness=stiffness, damping=damping,
                                     scheme="choi_ko", **kwargs)
    buckling = params.kinds == BEND
    kb = np.where(buckling, check_scalar(bending_stiffness, "bending_stiffness", low=0.0,
                                         low_inclusive=False), 0.0)
    params = dataclasses.replace(params, buckling=buckling, bending_stiffness=kb)
    return state, params


def pin(params, indices):
    """A copy of ``params`` with more particles pinned (``inv_mass = 0``).

    Parameters
    ----------
    params : Params
    indices : array_like of int
        Particles to pin.

    Returns
    -------
    Params
        A new Params with ``inv_mass = 0`` at ``indices`` (the other fields shared).

    Raises
    ------
    ValueError
        If an argument has the wrong shape, a non-finite value or a value
        out of range; the message names the argument.

    See Also
    --------
    course/10_cloth.ipynb : the chapter notebook.

    Examples
    --------
    >>> _, p = build_grid_cloth((3, 3))
    >>> int(pin(p, [0, 2]).pinned.sum())
    2
    """
    indices = check_indices(indices, "indices", params.n_particles, shape=(None,))
    inv_mass = params.inv_mass.copy()
    inv_mass[indices] = 0.0
    return dataclasses.replace(params, inv_mass=inv_mass)


def rest_state(positions, velocities=None):
    """A :class:`State` at ``positions`` with zero (or given) velocities.

    Parameters
    ----------
    positions : (n, 3) array_like
    velocities : (n, 3) array_like, optional

    Returns
    -------
    State
        Copies of the inputs.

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
    >>> rest_state([[0., 0, 0]]).velocities.tolist()
    [[0.0, 0.0, 0.0]]
    """
    positions = check_array(positions, "positions", (None, 3), copy=True)
    if velocities is None:
        velocities = np.zeros_like(positions)
    else:
        velocities = check_array(velocities, "velocities", positions.shape, copy=True)
    return State(positions, velocities)
