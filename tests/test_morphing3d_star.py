"""animlib.morphing3d.star and shapes: star-shapedness, ray casting, merged topology, interpolation.

Points are checked against libigl's point-to-mesh distance (an independent
implementation); the merged mesh by the laws of an overlay: it is closed, of
genus 0, contains both meshes' vertices, and mapped onto either mesh it is a
refinement of that mesh (same volume, same area).
"""

import igl
import numpy as np
import pytest

from animlib import morphing3d as m3
from animlib.testing import assert_array_close


def _distance_to_mesh(points, V, F):
    d2 = igl.point_mesh_squared_distance(np.ascontiguousarray(points), V, F)[0]
    return np.sqrt(np.max(d2))


def _volume(V, F):
    return np.einsum("ij,ij->i", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])).sum() / 6


def _area(V, F):
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()


@pytest.fixture(scope="module")
def blobs():
    VA, FA = m3.star_blob(2, rng=11)
    VB, FB = m3.star_blob(3, rng=12, centre=(0.3, -0.2, 0.1), amplitude=0.3)
    return VA, FA, VB, FB


@pytest.fixture(scope="module")
def merged(blobs):
    return m3.merge_topologies(*blobs)


def test_icosphere_and_torus_topology():
    """Geodesic spheres are closed with V - E + F = 2; the torus mesh has 0."""
    for s in range(4):
        V, F = m3.icosphere(s)
        m3.check_closed_mesh(V, F)
        assert (len(V), len(F), m3.euler_characteristic(V, F)) == (10 * 4**s + 2, 20 * 4**s, 2)
        assert_array_close(np.linalg.norm(V, axis=1), np.ones(len(V)))
    V, F = m3.torus_mesh(12, 8)
    m3.check_closed_mesh(V, F)
    assert m3.euler_characteristic(V, F) == 0


def test_blobs_are_star_shaped_and_torus_is_not(blobs):
    """A radial blob is star-shaped from its centre; a torus has an empty kernel."""
    VA, FA, VB, FB = blobs
    assert m3.is_star_shaped(VB, FB, [0.3, -0.2, 0.1])
    centre, depth = m3.kernel_centre(VA, FA)
    assert depth > 0 and m3.is_star_shaped(VA, FA, centre)
    assert np.all(m3.face_plane_distances(VA, FA, centre) >= depth - 1e-9)
    with pytest.raises(ValueError, match="kernel is empty"):
        m3.kernel_centre(*m3.torus_mesh(12, 8))


def test_animal_is_refused():
    """The four-legged animal (marching cubes of its SDF) is not star-shaped from its centroid."""
    V, F = m3.extract_surface(m3.sdf_animal, [-1.4, -0.7, -1.0], [1.4, 0.7, 1.0], 40)
    with pytest.raises(ValueError, match=r"star-shaped with respect to the centre .* outside the planes of \d+ of"):
        m3.check_star_shaped(V, F, V.mean(axis=0))


def test_not_closed_is_refused(blobs):
    """A mesh with a hole, or a flipped face, is refused by name."""
    VA, FA, _, _ = blobs
    with pytest.raises(ValueError, match="`F` to be a closed, consistently oriented mesh"):
        m3.check_star_shaped(VA, FA[1:], np.zeros(3))
    flipped = FA.copy()
    flipped[0] = flipped[0, ::-1]
    with pytest.raises(ValueError, match="directed edge"):
        m3.check_closed_mesh(VA, flipped)


def test_project_to_sphere_is_central_projection():
    """Unit length, and the projection is along the ray from the centre."""
    rng = np.random.default_rng(0)
    V = rng.normal(size=(100, 3))
    c = np.array([0.1, 0.2, -0.3])
    U = m3.project_to_sphere(V, c)
    assert_array_close(np.linalg.norm(U, axis=1), np.ones(100))
    assert_array_close(np.cross(U, V - c), np.zeros((100, 3)), atol=1e-12)
    with pytest.raises(ValueError, match="avoid the centre"):
        m3.project_to_sphere(np.vstack([V, c]), c)


def test_cast_rays_hits_the_surface_along_the_ray(blobs):
    """Hit points lie on the mesh (libigl distance), on the ray, with barycentric weights in [0, 1]."""
    rng = np.random.default_rng(1)
    _, _, VB, FB = blobs
    c = np.array([0.3, -0.2, 0.1])
    d = rng.normal(size=(500, 3))
    p, faces, w = m3.cast_rays(VB, FB, c, d)
    assert _distance_to_mesh(p, VB, FB) < 1e-12
    assert_array_close(np.cross(p - c, d), np.zeros((500, 3)), atol=1e-12)
    assert np.all(np.einsum("ij,ij->i", p - c, d) > 0)
    assert np.all(w >= -1e-12) and np.all(w <= 1 + 1e-12)
    assert_array_close(np.einsum("ij,ijk->ik", w, VB[FB[faces]]), p, atol=1e-12)


def test_merged_vertices_lie_on_both_surfaces(blobs, merged):
    """Every merged vertex is on A at t = 0 and on B at t = 1, to round-off."""
    VA, FA, VB, FB = blobs
    assert _distance_to_mesh(merged.at(0.0), VA, FA) < 1e-12
    assert _distance_to_mesh(merged.at(1.0), VB, FB) < 1e-12


def test_merged_topology_is_a_closed_sphere(merged):
    """The common mesh is closed, consistently oriented and of genus 0 (V - E + F = 2), on both shapes."""
    m3.check_closed_mesh(merged.source, merged.faces)
    assert m3.euler_characteristic(merged.source, merged.faces) == 2
    for V in (merged.source, merged.target, merged.directions):
        assert _volume(V, merged.faces) > 0


def test_merged_mesh_refines_both_meshes(blobs, merged):
    """Mapped onto A (or B) the merged mesh has A's (B's) volume and area, and contains its vertices."""
    VA, FA, VB, FB = blobs
    for V, F, X in ((VA, FA, merged.source), (VB, FB, merged.target)):
        assert_array_close(_volume(X, merged.faces), _volume(V, F), rtol=1e-10)
        assert_array_close(_area(X, merged.faces), _area(V, F), rtol=1e-10)
        from scipy.spatial import cKDTree

        assert cKDTree(X).query(V)[0].max() < 1e-12
    assert len(merged.source) > len(VA) + len(VB)  # plus the edge crossings


def test_geodesic_correspondence_lies_on_both(blobs):
    """The simple common mesh: icosphere rays cast onto both meshes."""
    VA, FA, VB, FB = blobs
    m = m3.geodesic_correspondence(VA, FA, VB, FB, 3)
    assert m.faces.shape == (1280, 3)
    assert _distance_to_mesh(m.source, VA, FA) < 1e-12
    assert _distance_to_mesh(m.target, VB, FB) < 1e-12
    assert m3.euler_characteristic(m.source, m.faces) == 2


def test_merge_refuses_non_star_meshes(blobs):
    """merge_topologies refuses a mesh that is not star-shaped from the given centre."""
    VA, FA, VB, FB = blobs
    with pytest.raises(ValueError, match="`VB` to be star-shaped"):
        m3.merge_topologies(VA, FA, VB, FB, centre_b=[5.0, 0, 0])


def test_interpolation_endpoints_and_hermite_tangents():
    """Both methods hit the endpoints; Hermite's derivative at 0 and 1 equals the given tangents."""
    rng = np.random.default_rng(2)
    p0, p1, m0, m1 = rng.normal(size=(4, 20, 3))
    for method, tangents in (("linear", None), ("hermite", None), ("hermite", (m0, m1))):
        assert_array_close(m3.interpolate_vertices(p0, p1, 0.0, method=method, tangents=tangents), p0)
        assert_array_close(m3.interpolate_vertices(p0, p1, 1.0, method=method, tangents=tangents), p1)
    h = 1e-6
    d0 = (m3.interpolate_vertices(p0, p1, h, method="hermite", tangents=(m0, m1)) - p0) / h
    d1 = (p1 - m3.interpolate_vertices(p0, p1, 1 - h, method="hermite", tangents=(m0, m1))) / h
    assert_array_close(d0, m0, atol=1e-4)  # one-sided difference: error O(h)
    assert_array_close(d1, m1, atol=1e-4)
    assert_array_close(m3.interpolate_vertices(p0, p1, 0.5), (p0 + p1) / 2)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: m3.interpolate_vertices(np.zeros((2, 3)), np.zeros((3, 3)), 0.5), r"`target` to have shape \(2, 3\)"),
        (lambda: m3.interpolate_vertices(np.zeros((2, 3)), np.zeros((2, 3)), 2.0), r"`t` <= 1"),
        (lambda: m3.interpolate_vertices(np.zeros((2, 3)), np.zeros((2, 3)), 0.5, method="cubic"), r"`method`"),
        (lambda: m3.check_closed_mesh(np.zeros((3, 3)), [[0, 1, 5]] * 4), r"`F`"),
        (lambda: m3.cast_rays(*m3.icosphere(1), [0, 0, 0], [[0, 0, 0.0]]), r"`directions` to be non-zero"),
        (lambda: m3.icosphere(-1), r"`subdivisions` >= 0"),
        (lambda: m3.star_blob(1, amplitude=0.9), r"`amplitude` <= 0.6"),
        (lambda: m3.torus_samples(8, 8, 1.0, 2.0), r"`minor` < 1.0"),
        (lambda: m3.sdf_box(np.zeros(3), half_extents=(0.5, -0.5, 0.5)), r"`half_extents` > 0"),
        (lambda: m3.star_blob(1, rng=-1), r"`rng` to be a non-negative integer seed"),
    ],
)
def test_bad_input(call, match):
    """Wrong input raises ValueError naming the argument."""
    with pytest.raises(ValueError, match=match):
        call()


def test_merge_of_a_moved_and_scaled_copy():
    """Identical spherical projections (a copy moved and scaled) still give a closed genus-0 overlay on both surfaces."""
    VA, FA = m3.star_blob(2, rng=3)
    VB = 1.5 * VA + [1.0, 0.5, 0.0]
    m = m3.merge_topologies(VA, FA, VB, FA, centre_a=np.zeros(3), centre_b=[1.0, 0.5, 0.0])
    m3.check_closed_mesh(m.source, m.faces)
    assert m3.euler_characteristic(m.source, m.faces) == 2
    assert _distance_to_mesh(m.source, VA, FA) < 1e-12
    assert _distance_to_mesh(m.target, VB, FA) < 1e-12
    # the correspondence is the copy's, to the tie-break's 1e-4 rad
    assert_array_close(m.target, 1.5 * m.source + [1.0, 0.5, 0.0], atol=1e-3)


def test_box_mesh_is_closed_and_matches_its_sdf():
    """box_mesh is closed, outward, genus 0, and its vertices are on sdf_box's zero set."""
    V, F = m3.box_mesh([0.3, 0.4, 0.5], [0.1, 0, 0])
    m3.check_closed_mesh(V, F)
    assert m3.euler_characteristic(V, F) == 2 and _volume(V, F) > 0
    assert_array_close(_volume(V, F), 0.6 * 0.8 * 1.0)
    assert_array_close(m3.sdf_box(V, [0.3, 0.4, 0.5], [0.1, 0, 0]), np.zeros(8), atol=1e-15)
