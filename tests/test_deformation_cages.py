"""Cage coordinates: MVC against igl.mvc, and partition of unity, linear precision, interpolation."""

import igl
import numpy as np
import pytest
from matplotlib.path import Path

from animlib import deformation as dm
from animlib.testing import assert_array_close


def _star_polygon(rng, n=9):
    """A random star-shaped, non-convex counter-clockwise polygon."""
    angle = np.sort(rng.uniform(0, 2 * np.pi, n))
    radius = rng.uniform(0.5, 1.2, n)
    return np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)


def _inside(rng, cage, n=400):
    x = rng.uniform(-1.2, 1.2, size=(n, 2))
    return x[Path(cage).contains_points(x)]


def test_mvc_2d_matches_igl_mvc():
    """2D mean value coordinates equal libigl's mvc inside a non-convex polygon."""
    rng = np.random.default_rng(0)
    cage = _star_polygon(rng)
    x = _inside(rng, cage)
    assert_array_close(dm.mean_value_coordinates(x, cage), igl.mvc(x, cage), atol=1e-12)


@pytest.mark.parametrize("reverse", [False, True])
def test_mvc_2d_partition_of_unity_and_linear_precision(reverse):
    """Sum to one and reproduce x, inside and outside, in either orientation."""
    rng = np.random.default_rng(1)
    cage = _star_polygon(rng)[:: -1 if reverse else 1]
    x = rng.uniform(-2.0, 2.0, size=(500, 2))
    W = dm.mean_value_coordinates(x, cage)
    assert_array_close(W.sum(axis=1), np.ones(len(x)), atol=1e-10)
    assert_array_close(W @ cage, x, atol=1e-10)


def test_mvc_2d_interpolates_on_the_cage():
    """At a cage vertex the coordinates are one-hot; on an edge, linear along it."""
    rng = np.random.default_rng(2)
    cage = _star_polygon(rng)
    W = dm.mean_value_coordinates(cage, cage)
    assert_array_close(W, np.eye(len(cage)), atol=1e-12)
    mid = 0.3 * cage[2] + 0.7 * cage[3]
    w = dm.mean_value_coordinates(mid[None], cage)[0]
    assert np.isclose(w[2], 0.3) and np.isclose(w[3], 0.7) and np.isclose(w.sum(), 1.0)


def test_cage_deform_is_affine_for_an_affine_cage_edit():
    """An affinely moved cage moves every point by the same affine map (2D and 3D)."""
    rng = np.random.default_rng(3)
    cage = _star_polygon(rng)
    x = _inside(rng, cage)
    M, t = rng.normal(size=(2, 2)), rng.normal(size=2)
    W = dm.mean_value_coordinates(x, cage)
    assert_array_close(dm.cage_deform(W, cage @ M.T + t), x @ M.T + t, atol=1e-10)
    V, F = dm.icosphere(1)
    y = rng.uniform(-0.5, 0.5, size=(300, 3))
    M3, t3 = rng.normal(size=(3, 3)), rng.normal(size=3)
    W3 = dm.mean_value_coordinates(y, V, F)
    assert_array_close(dm.cage_deform(W3, V @ M3.T + t3), y @ M3.T + t3, atol=1e-10)


def test_mvc_3d_laws_on_a_closed_cage():
    """3D MVC: partition of unity, linear precision inside and outside, positive inside a convex cage."""
    rng = np.random.default_rng(4)
    V, F = dm.icosphere(2)
    V = V * [1.0, 0.7, 1.3]
    inside = rng.uniform(-0.55, 0.55, size=(500, 3))
    outside = rng.normal(size=(100, 3))
    outside *= (2.0 / np.linalg.norm(outside, axis=1))[:, None]
    for x in (inside, outside):
        W = dm.mean_value_coordinates(x, V, F)
        assert_array_close(W.sum(axis=1), np.ones(len(x)), atol=1e-10)
        assert_array_close(W @ V, x, atol=1e-10)
    assert dm.mean_value_coordinates(inside, V, F).min() > 0


def test_mvc_3d_interpolates_on_the_cage_and_near_it():
    """On cage vertices and faces, and a hair's breadth inside, the coordinates interpolate."""
    rng = np.random.default_rng(5)
    V, F = dm.cylinder_mesh(0.5, 1.0, 10, 3)
    W = dm.mean_value_coordinates(V, V, F)
    assert_array_close(W, np.eye(len(V)), atol=1e-12)
    bary = rng.dirichlet(np.ones(3), size=20)
    on = np.einsum("fk,fkd->fd", bary, V[F[:20]])
    W = dm.mean_value_coordinates(on, V, F)
    expected = np.zeros_like(W)
    np.put_along_axis(expected, F[:20], bary, axis=1)
    assert_array_close(W, expected, atol=1e-9)
    near = on * (1.0 - 1e-7)
    assert_array_close(dm.mean_value_coordinates(near, V, F) @ V, near, atol=1e-6)


def test_harmonic_coordinates_laws():
    """Harmonic coordinates: exact partition of unity, non-negative, linear precision to O(h)."""
    rng = np.random.default_rng(6)
    cage = _star_polygon(rng)
    x = _inside(rng, cage)
    errors = []
    for resolution in (32, 128):
        H = dm.harmonic_coordinates(x, cage, resolution)
        assert_array_close(H.sum(axis=1), np.ones(len(x)), atol=1e-12)
        assert H.min() >= -1e-12
        errors.append(np.abs(H @ cage - x).max())
    assert errors[1] < 0.02 and errors[1] < 0.5 * errors[0]        # converges with the grid


def test_harmonic_coordinates_are_local_where_mvc_are_not():
    """In a C-shaped cage, the far arm's vertices barely move a point in the other arm (MVC: more)."""
    cage = np.array([[0, 0], [3, 0], [3, 1], [1, 1], [1, 2], [3, 2], [3, 3], [0, 3]], float)
    x = np.array([[2.5, 0.5]])                       # in the lower arm
    far = [5, 6]                                     # the upper arm's outer corners
    H = dm.harmonic_coordinates(x, cage, 96)
    W = dm.mean_value_coordinates(x, cage)
    assert np.abs(H[0, far]).sum() < np.abs(W[0, far]).sum()


def test_green_coordinates_reproduce_points_and_similarities():
    """Green coordinates: x = sum phi v + sum psi n, sum phi = 1, similarities reproduced exactly."""
    rng = np.random.default_rng(7)
    for cage in (_star_polygon(rng), _star_polygon(rng)[::-1]):
        x = _inside(rng, cage)
        phi, psi = dm.green_coordinates(x, cage)
        assert_array_close(phi.sum(axis=1), np.ones(len(x)), atol=1e-10)
        assert_array_close(dm.green_deform(phi, psi, cage, cage), x, atol=1e-10)
        a, b = rng.normal(size=2)
        M, t = np.array([[a, -b], [b, a]]), rng.normal(size=2)
        assert_array_close(dm.green_deform(phi, psi, cage, cage @ M.T + t), x @ M.T + t, atol=1e-10)


def test_green_coordinates_are_conformal_for_a_general_cage_edit():
    """A non-affine cage edit: Green's map keeps small right angles (conformal), MVC's does not."""
    rng = np.random.default_rng(8)
    cage = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    new = cage + [[0, 0], [0.8, -0.3], [0.2, 0.6], [0, 0]]
    centre = np.array([[1.2, 0.5]])
    h = 1e-4
    stencil = centre + [[0, 0], [h, 0], [0, h]]
    phi, psi = dm.green_coordinates(stencil, cage)
    g = dm.green_deform(phi, psi, cage, new)
    m = dm.cage_deform(dm.mean_value_coordinates(stencil, cage), new)

    def cos_angle(p):
        u, v = p[1] - p[0], p[2] - p[0]
        return abs(u @ v) / (np.linalg.norm(u) * np.linalg.norm(v))

    assert cos_angle(g) < 1e-3
    assert cos_angle(m) > 10 * cos_angle(g)


def test_cage_bad_input():
    """Degenerate and self-intersecting cages, bad meshes and wrong shapes are refused by name."""
    x = np.zeros((2, 2))
    with pytest.raises(ValueError, match="`cage_vertices` to be a simple polygon"):
        dm.mean_value_coordinates(x, [[0, 0], [2, 2], [2, 0], [0, 1]])
    with pytest.raises(ValueError, match="`cage_vertices` to have at least 3"):
        dm.mean_value_coordinates(x, [[0, 0], [1, 1]])
    with pytest.raises(ValueError, match="`cage_vertices` to enclose a non-zero area"):
        dm.harmonic_coordinates(x, [[0, 0], [1, 1], [2, 2]])
    with pytest.raises(ValueError, match="`cage_vertices` to have distinct consecutive"):
        dm.green_coordinates(x, [[0, 0], [1, 0], [1, 0], [0, 1]])
    with pytest.raises(ValueError, match="`points`"):
        dm.mean_value_coordinates(np.zeros((2, 3)), [[0, 0], [1, 0], [0, 1]])
    V, F = dm.icosphere(0)
    bad = F.copy()
    bad[0] = [0, 0, 1]
    with pytest.raises(ValueError, match="`cage_faces`"):
        dm.mean_value_coordinates(np.zeros((2, 3)), V, bad)
    flipped = F.copy()
    flipped[0] = flipped[0, ::-1]
    with pytest.raises(ValueError, match="`cage_faces` to be consistently oriented"):
        dm.mean_value_coordinates(np.zeros((2, 3)), V, flipped)
    with pytest.raises(ValueError, match="`cage_faces` to be a closed cage"):
        dm.mean_value_coordinates(np.zeros((2, 3)), V, F[1:])
    with pytest.raises(ValueError, match="`new_cage_vertices`"):
        dm.cage_deform(np.zeros((2, 12)), V[:5])
    with pytest.raises(ValueError, match="`resolution`"):
        dm.harmonic_coordinates(x, [[0, 0], [1, 0], [0, 1]], 2)
