"""Tests for animlib.metaballs: field functions, iso-surfaces against analytic spheres,
two marching-cubes libraries against each other, 2D contours and the fusion sequence."""

import numpy as np
import pytest
from scipy.optimize import brentq

from animlib import metaballs as mb
from animlib.testing import assert_array_close


def analytic_radius(kind, threshold, radius, blobbiness=2.0):
    """Iso radius of one ball, written out independently of the library."""
    if kind == "blinn":
        return radius * np.sqrt(1 - np.log(threshold) / blobbiness)
    if kind == "murakami":
        return radius * np.sqrt(1 - np.sqrt(threshold))
    if kind == "nishimura":
        f = lambda s: (1 - 3 * s * s) if s <= 1 / 3 else 1.5 * (1 - s) ** 2  # noqa: E731
    else:
        f = lambda s: 1 - 4 / 9 * s**6 + 17 / 9 * s**4 - 22 / 9 * s**2  # noqa: E731
    return radius * brentq(lambda s: f(s) - threshold, 0.0, 1.0, xtol=1e-15)


@pytest.mark.parametrize("kind", mb.FIELD_KINDS)
def test_single_ball_surface_has_the_analytic_radius_and_volume(kind):
    """One metaball's marching-cubes surface is a sphere of the analytic radius and volume."""
    rng = np.random.default_rng(0)
    center = rng.normal(size=(1, 3))
    radius, threshold = rng.uniform(0.8, 1.5), rng.uniform(0.3, 0.6)
    r = analytic_radius(kind, threshold, radius)
    assert mb.iso_radius(threshold, radius, kind) == pytest.approx(r, rel=1e-9)
    V, F = mb.isosurface(center, radius, threshold, kind, resolution=48)
    _, _, spacing = mb.sample_grid(center, radius, threshold, kind, resolution=48)
    h = spacing.max()
    distances = np.linalg.norm(V - center, axis=1)
    # linear interpolation along grid edges: error O(h^2 / r)
    assert np.max(np.abs(distances - r)) < 0.5 * h * h / r + 1e-3 * h
    volume = mb.mesh_volume(V, F)
    assert volume > 0  # outward orientation
    assert volume == pytest.approx(4 / 3 * np.pi * r**3, rel=3 * (h / r) ** 2)


def test_volume_error_shrinks_quadratically_with_the_grid():
    """Halving the grid spacing divides the volume error by about four."""
    rng = np.random.default_rng(1)
    radius, threshold = 1.0, rng.uniform(0.4, 0.6)
    r = analytic_radius("wyvill", threshold, radius)
    errors = []
    for res in (24, 48):
        V, F = mb.isosurface([[0.0, 0, 0]], radius, threshold, "wyvill", resolution=res)
        errors.append(abs(mb.mesh_volume(V, F) - 4 / 3 * np.pi * r**3))
    assert 2.5 < errors[0] / errors[1] < 6.5


def test_skimage_and_libigl_marching_cubes_agree():
    """scikit-image's and libigl's marching cubes give the same volume and surfaces on F = T."""
    rng = np.random.default_rng(2)
    centers = rng.normal(size=(4, 3)) * 0.6
    radii = rng.uniform(0.8, 1.2, 4)
    V1, F1 = mb.isosurface(centers, radii, 0.5, "wyvill", resolution=40)
    V2, F2 = mb.isosurface(centers, radii, 0.5, "wyvill", resolution=40, method="igl")
    v1, v2 = mb.mesh_volume(V1, F1), mb.mesh_volume(V2, F2)
    assert v1 > 0 and v2 > 0
    assert v1 == pytest.approx(v2, rel=1e-3)
    for V in (V1, V2):
        values = mb.field(V, centers, radii, "wyvill")
        assert np.max(np.abs(values - 0.5)) < 0.05


@pytest.mark.parametrize("kind", ["wyvill", "murakami", "nishimura"])
def test_compact_field_functions_are_smooth_and_vanish_at_the_radius(kind):
    """f(0) = 1, f(1) = 0, f'(1) = 0 and f is C1 (checked by finite differences)."""
    rng = np.random.default_rng(3)
    s = np.sort(rng.uniform(0, 1.3, 2000))
    f = mb.field_function(s, kind)
    assert mb.field_function(0.0, kind) == pytest.approx(1.0)
    assert mb.field_function(1.0, kind) == pytest.approx(0.0, abs=1e-15)
    assert np.all(f[s >= 1] == 0) and np.all(f >= -1e-15)
    assert np.all(np.diff(f) <= 1e-15)  # non-increasing
    eps = 1e-6
    slope = lambda x: (mb.field_function(x + eps, kind) - mb.field_function(x - eps, kind)) / (2 * eps)  # noqa: E731
    assert abs(slope(1.0)) < 1e-5
    knots = np.linspace(0.05, 0.95, 19)
    left = (mb.field_function(knots, kind) - mb.field_function(knots - eps, kind)) / eps
    right = (mb.field_function(knots + eps, kind) - mb.field_function(knots, kind)) / eps
    assert_array_close(left, right, atol=1e-4)


def test_wyvill_half_value_and_blinn_unit_radius():
    """Wyvill's soft object is 1/2 at s = 1/2; Blinn's blob is exp(B) at 0 and 1 at s = 1."""
    assert float(mb.field_function(0.5, "wyvill")) == pytest.approx(0.5, abs=1e-15)
    rng = np.random.default_rng(4)
    b = rng.uniform(0.5, 4)
    assert float(mb.field_function(1.0, "blinn", b)) == pytest.approx(1.0)
    assert float(mb.field_function(0.0, "blinn", b)) == pytest.approx(np.exp(b))


def test_field_is_the_sum_of_the_balls():
    """The field of several balls equals the sum of the fields of each ball alone."""
    rng = np.random.default_rng(5)
    centers, radii = rng.normal(size=(5, 3)), rng.uniform(0.5, 2, 5)
    strengths = rng.uniform(-0.5, 2, 5)
    points = rng.normal(size=(100, 3)) * 2
    total = mb.field(points, centers, radii, "murakami", strengths)
    alone = sum(strengths[i] * mb.field_function(np.linalg.norm(points - centers[i], axis=1) / radii[i],
                                                 "murakami") for i in range(5))
    assert_array_close(total, alone, rtol=1e-12, atol=1e-14)


def test_2d_contour_of_one_ball_is_a_circle():
    """Marching squares on one 2D ball gives one closed curve of area pi r^2."""
    rng = np.random.default_rng(6)
    center = rng.normal(size=(1, 2))
    curves = mb.isocontours(center, 1.0, 0.5, "wyvill", resolution=128)
    assert len(curves) == 1
    c = curves[0]
    assert_array_close(c[0], c[-1])
    x, y = c[:, 0], c[:, 1]
    area = 0.5 * abs(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1]))
    assert area == pytest.approx(np.pi * 0.25, rel=1e-3)
    assert_array_close(np.linalg.norm(c - center, axis=1), np.full(len(c), 0.5), atol=1e-3)


@pytest.mark.parametrize("kind", mb.FIELD_KINDS)
def test_fusion_stages_come_in_the_sheets_order(kind):
    """As two balls approach the stages never go backwards and end as one ball."""
    distances = np.linspace(4.0, 0.0, 81)
    stages = mb.fusion_sequence(distances, kind=kind)
    order = [mb.FUSION_STAGES.index(s) for s in stages]
    assert order == sorted(order)
    assert stages[-1] == "one ball"
    if kind != "blinn":  # compact kernels pass through all five
        assert list(dict.fromkeys(stages)) == list(mb.FUSION_STAGES)


def test_fusion_connectivity_agrees_with_marching_squares():
    """fusion_shape's connected flag matches the number of contours of the 2D cut."""
    rng = np.random.default_rng(7)
    for d in rng.uniform(0.2, 2.0, 12):
        shape = mb.fusion_shape(d, kind="wyvill")
        if abs(d - 1.334) < 0.02:  # too close to the pinch-off distance for a grid
            continue
        curves = mb.isocontours([[-d / 2, 0], [d / 2, 0]], 1.0, 0.5, "wyvill", resolution=200)
        assert (len(curves) == 1) == shape.connected, d
        if shape.connected:  # the waist of the 2D cut is the 3D midplane radius
            c = curves[0]
            near = c[np.abs(c[:, 0]) < 0.01]
            assert np.max(np.abs(near[:, 1])) == pytest.approx(shape.waist_radius, abs=5e-3)


def test_metaball_bad_input():
    """Unknown kinds, bad radii, empty surfaces and bad distances raise naming the argument."""
    rng = np.random.default_rng(8)
    centers = rng.normal(size=(2, 3))
    with pytest.raises(ValueError, match="`kind`"):
        mb.field(centers, centers, 1.0, "gaussian")
    with pytest.raises(ValueError, match="`radii` > 0"):
        mb.field(centers, centers, [1.0, -1.0])
    with pytest.raises(ValueError, match="surface is empty"):
        mb.isosurface(centers, 1.0, 5.0, "wyvill")
    with pytest.raises(ValueError, match="`distance`"):
        mb.fusion_shape(-1.0)
    with pytest.raises(ValueError, match="`points` to have shape"):
        mb.field(np.zeros((4, 2)), centers, 1.0)
    with pytest.raises(ValueError, match="`method`"):
        mb.isosurface(centers, 1.0, 0.5, method="vtk")


def test_per_ball_arguments_must_match_the_balls():
    """radii and strengths are scalars or one value per ball."""
    rng = np.random.default_rng(9)
    centers = rng.normal(size=(3, 3))
    with pytest.raises(ValueError, match=r"`radii` to be a scalar or have shape \(3,\)"):
        mb.field(centers, centers, [1.0, 2.0])
    with pytest.raises(ValueError, match=r"`strengths` to be a scalar or have shape \(3,\)"):
        mb.field(centers, centers, 1.0, strengths=np.ones((3, 1)))


def test_mesh_volume_checks_faces():
    """mesh_volume refuses NaN or out-of-range face indices naming `faces`."""
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    with pytest.raises((TypeError, ValueError), match="`faces`"):
        mb.mesh_volume(V, np.where(F == 3, np.nan, F))
    with pytest.raises(ValueError, match="`faces`"):
        mb.mesh_volume(V, F + 1)
