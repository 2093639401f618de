"""Deformation (变形): Barr's operators, FFD, EFFD, cage coordinates, Laplacian editing.

The sheet's deformation chapter as a library:

* :mod:`~animlib.deformation.barr` -- tapering, twisting and bending (Barr 1984)
  with analytic Jacobians and the normal transformation :math:`n' = \\det(J) J^{-T} n`;
* :mod:`~animlib.deformation.ffd` -- free-form deformation (Sederberg & Parry 1986);
* :mod:`~animlib.deformation.effd` -- extended FFD (Coquillart 1990): cylindrical
  lattices of merged Bezier blocks, Newton inversion with a convergence report;
* :mod:`~animlib.deformation.cages` -- mean value coordinates in 2D and 3D, harmonic
  and 2D Green coordinates;
* :mod:`~animlib.deformation.laplacian` -- Laplacians, delta coordinates, Laplacian
  editing with a prefactorised solver, as-rigid-as-possible deformation;
* :mod:`~animlib.deformation.compare` -- the sheet's comparison of the methods,
  measured on one mesh;
* :mod:`~animlib.deformation.meshes` -- the meshes the chapter deforms (bars,
  cylinders, subdivided spheres, a simple animal), generated, never downloaded.

Units are SI and z is up.  See ``course/13_deformation.ipynb``.
"""

from .barr import (
    bend,
    bend_angle,
    bend_jacobian,
    taper,
    taper_jacobian,
    transform_normals,
    twist,
    twist_jacobian,
)
from .cages import (
    cage_deform,
    check_polygon,
    green_coordinates,
    green_deform,
    harmonic_coordinates,
    mean_value_coordinates,
)
from .compare import bend_bar, compare_methods, comparison_mesh
from .effd import (
    EFFDLattice,
    EFFDParameters,
    block_control_points,
    continuity_error,
    cylindrical_lattice,
    effd,
    effd_parameters,
    enforce_continuity,
    merge_blocks,
)
from .ffd import (
    bernstein,
    bernstein_derivative,
    bezier_volume,
    bezier_volume_jacobian,
    ffd,
    ffd_jacobian,
    ffd_parameters,
    lattice_control_points,
)
from .laplacian import (
    ARAPEditor,
    LaplacianEditor,
    arap,
    arap_energy,
    cotangent_weights,
    delta_coordinates,
    laplacian_edit,
    laplacian_matrix,
)
from .meshes import (
    animal_mesh,
    bar_mesh,
    check_mesh,
    cylinder_mesh,
    grid_points,
    icosphere,
    mesh_volume,
)

__all__ = [
    "taper",
    "taper_jacobian",
    "twist",
    "twist_jacobian",
    "bend",
    "bend_angle",
    "bend_jacobian",
    "transform_normals",
    "bernstein",
    "bernstein_derivative",
    "lattice_control_points",
    "ffd_parameters",
    "ffd",
    "ffd_jacobian",
    "bezier_volume",
    "bezier_volume_jacobian",
    "check_polygon",
    "mean_value_coordinates",
    "harmonic_coordinates",
    "green_coordinates",
    "green_deform",
    "cage_deform",
    "cotangent_weights",
    "laplacian_matrix",
    "delta_coordinates",
    "LaplacianEditor",
    "laplacian_edit",
    "ARAPEditor",
    "arap",
    "arap_energy",
    "EFFDLattice",
    "EFFDParameters",
    "merge_blocks",
    "cylindrical_lattice",
    "block_control_points",
    "continuity_error",
    "enforce_continuity",
    "effd_parameters",
    "effd",
    "comparison_mesh",
    "bend_bar",
    "compare_methods",
    "icosphere",
    "cylinder_mesh",
    "bar_mesh",
    "animal_mesh",
    "grid_points",
    "mesh_volume",
    "check_mesh",
]
