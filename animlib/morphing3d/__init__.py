"""3D morphing (sheet chapter 5, first half): star-shaped polyhedra, volume morphing, implicit surfaces.

* :mod:`animlib.morphing3d.implicit` -- thin-plate interpolation (薄板插值) in 2D and
  variational implicit surfaces (变分隐式曲面) in 3D and 4D (Turk & O'Brien 1999);
* :mod:`animlib.morphing3d.star` -- star-shaped polyhedra (星形多面体) through the
  unit sphere: the merged topology and the geodesic common mesh;
* :mod:`animlib.morphing3d.volume` -- feature-based volume morphing (体变形,
  Lerios, Garfinkle & Levoy 1995) and a compositing ray caster;
* :mod:`animlib.morphing3d.shapes` -- generated shapes (blobs, torus, an animal).

The chapter notebook is ``course/05_morphing_3d.ipynb``.
"""

from animlib.morphing3d.implicit import (
    Implicit4D,
    RBFInterpolant,
    blend_implicit,
    evaluate_grid,
    extract_surface,
    fit_rbf,
    implicit_morph_4d,
    normal_constraints,
    thin_plate_2d,
    thin_plate_values,
    variational_implicit,
)
from animlib.morphing3d.shapes import (
    box_mesh,
    icosphere,
    sdf_box,
    sdf_animal,
    sdf_gradient,
    sdf_sphere,
    sdf_torus,
    sphere_samples,
    star_blob,
    torus_mesh,
    torus_samples,
)
from animlib.morphing3d.star import (
    StarCorrespondence,
    cast_rays,
    check_closed_mesh,
    check_star_shaped,
    euler_characteristic,
    face_plane_distances,
    geodesic_correspondence,
    interpolate_vertices,
    is_star_shaped,
    kernel_centre,
    merge_topologies,
    overlay_spherical_meshes,
    project_to_sphere,
)
from animlib.morphing3d.volume import (
    FEATURE_KINDS,
    Feature,
    Volume,
    density_from_sdf,
    feature_distance,
    feature_transform,
    frame_transform,
    interpolate_feature,
    make_feature,
    morph_volumes,
    render_volume,
    sample_volume,
    voxelize_mesh,
    voxelize_sdf,
    warp_points,
    warp_volume,
)

__all__ = [
    # implicit
    "thin_plate_2d",
    "thin_plate_values",
    "variational_implicit",
    "fit_rbf",
    "RBFInterpolant",
    "normal_constraints",
    "Implicit4D",
    "implicit_morph_4d",
    "blend_implicit",
    "evaluate_grid",
    "extract_surface",
    # star-shaped polyhedra
    "check_closed_mesh",
    "face_plane_distances",
    "is_star_shaped",
    "check_star_shaped",
    "kernel_centre",
    "project_to_sphere",
    "cast_rays",
    "overlay_spherical_meshes",
    "StarCorrespondence",
    "merge_topologies",
    "geodesic_correspondence",
    "interpolate_vertices",
    "euler_characteristic",
    # volume morphing
    "FEATURE_KINDS",
    "Feature",
    "make_feature",
    "interpolate_feature",
    "feature_transform",
    "frame_transform",
    "feature_distance",
    "warp_points",
    "Volume",
    "voxelize_sdf",
    "voxelize_mesh",
    "density_from_sdf",
    "sample_volume",
    "warp_volume",
    "morph_volumes",
    "render_volume",
    # shapes
    "icosphere",
    "star_blob",
    "sphere_samples",
    "torus_samples",
    "torus_mesh",
    "box_mesh",
    "sdf_box",
    "sdf_sphere",
    "sdf_torus",
    "sdf_animal",
    "sdf_gradient",
]
