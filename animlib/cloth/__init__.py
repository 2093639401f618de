"""Cloth simulation: mass-spring models, Provot, Baraff–Witkin, Choi–Ko, Weil.

The sheet's cloth chapter (布料动画) as a library:

* :mod:`~animlib.cloth.model` -- grids and triangle meshes with structural,
  shear and bend springs, lumped masses, pinned particles (``inv_mass == 0``),
  the :class:`State` / :class:`Params` dataclasses and their builders;
* :mod:`~animlib.cloth.forces` -- spring and buckling forces, their analytic
  Jacobians, energy;
* :mod:`~animlib.cloth.integrate` -- explicit, symplectic, Provot and
  implicit (Baraff & Witkin) steps, ``step(state, params, dt) -> State``;
* :mod:`~animlib.cloth.topology` -- derived data (incidence, sparsity
  pattern, colouring), built by :func:`precompute` and kept out of ``Params``;
* :mod:`~animlib.cloth.implicit` -- the sparse system and the filtered PCG;
* :mod:`~animlib.cloth.stability` -- step limits and their bisection;
* :mod:`~animlib.cloth.collisions` -- ground plane and sphere;
* :mod:`~animlib.cloth.weil` -- catenaries and Weil's draping.

Units are SI and z is up.  Errors and warnings come from :mod:`animlib.errors`
(``DivergenceError``, ``StabilityWarning``, ``ConvergenceWarning``); runs go
through :func:`simulate`, the library's one simulate contract.  See
``course/10_cloth.ipynb``.
"""

from .collisions import resolve_collisions
from .compare import compare_methods
from .forces import (
    buckling_energy,
    buckling_force,
    cloth_forces,
    force_jacobian_blocks,
    spring_force,
    spring_jacobians,
    strains,
    total_energy,
)
from .implicit import (
    BlockSum,
    CoarseSpace,
    assemble_system,
    block_jacobi_pcg,
    coarse_space,
    deflated_pcg,
    filtered_pcg,
    free_system,
)
from .integrate import (
    STEPS,
    enforce_max_elongation,
    explicit_step,
    implicit_step,
    mass_spring_step,
    provot_step,
    simulate,
    step,
    symplectic_step,
)
from .model import (
    BEND,
    GRAVITY,
    SHEAR,
    LINEAR_SOLVERS,
    SPRING_KINDS,
    STRUCTURAL,
    Params,
    Plane,
    Sphere,
    State,
    build_choi_ko_cloth,
    build_grid_cloth,
    build_mesh_cloth,
    grid_faces,
    grid_positions,
    grid_springs,
    lumped_masses,
    make_params,
    mesh_springs,
    pin,
    rest_state,
)
from .stability import (
    critical_time_step,
    find_largest_stable_step,
    largest_frequency,
    provot_critical_step,
    single_spring_critical_step,
)
from .statics import solve_static_equilibrium
from .topology import SparsityPattern, Topology, build_pattern, build_topology, precompute
from .weil import catenary_parameter, catenary_points, catenary_sag, weil_drape

__all__ = [
    # model
    "GRAVITY", "STRUCTURAL", "SHEAR", "BEND", "SPRING_KINDS", "LINEAR_SOLVERS",
    "State", "Params", "Plane", "Sphere",
    "grid_positions", "grid_faces", "grid_springs", "mesh_springs", "lumped_masses",
    "make_params", "build_grid_cloth", "build_mesh_cloth", "build_choi_ko_cloth",
    "pin", "rest_state",
    # forces
    "spring_force", "spring_jacobians", "buckling_force", "buckling_energy",
    "cloth_forces", "force_jacobian_blocks", "strains", "total_energy",
    # integration
    "explicit_step", "symplectic_step", "provot_step", "implicit_step", "step", "STEPS", "simulate", "mass_spring_step",
    "enforce_max_elongation",
    # derived data (topology) and the implicit system
    "Topology", "build_topology", "precompute", "SparsityPattern", "build_pattern", "assemble_system", "filtered_pcg",
    "free_system", "block_jacobi_pcg", "deflated_pcg", "BlockSum", "CoarseSpace", "coarse_space",
    # stability
    "largest_frequency", "critical_time_step", "provot_critical_step",
    "single_spring_critical_step", "find_largest_stable_step",
    # statics, collisions, Weil
    "solve_static_equilibrium", "resolve_collisions",
    "catenary_parameter", "catenary_sag", "catenary_points", "weil_drape",
    # the sheet's comparison table, measured
    "compare_methods",
]
