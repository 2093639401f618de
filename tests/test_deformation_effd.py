"""EFFD (Coquillart 1990): cylindrical and merged lattices, Newton inversion, continuity across seams."""

import numpy as np
import pytest

from animlib import deformation as dm
from animlib.errors import ConvergenceWarning
from animlib.testing import assert_array_close


def _cylinder_points(rng, n=1500, radius=0.98, height=1.96):
    r = np.sqrt(rng.uniform(0, 1, n)) * radius
    a = rng.uniform(0, 2 * np.pi, n)
    return np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-height / 2, height / 2, n)], 1)


def test_inversion_round_trip_and_report():
    """The rest lattice evaluated at the recovered (s, t, u) gives back every point; all converge."""
    rng = np.random.default_rng(0)
    lattice = dm.cylindrical_lattice(1.0, 2.0, inner_radius=0.0)
    p = _cylinder_points(rng)
    params = dm.effd_parameters(p, lattice)
    assert params.inside.all() and params.converged.all()
    for b in range(lattice.n_blocks):
        mine = params.block == b
        net = dm.block_control_points(lattice, lattice.control_points, b)
        assert_array_close(dm.bezier_volume(params.stu[mine], net), p[mine], atol=1e-8)
    assert params.summary()["inside"] == len(p)


def test_undisplaced_lattice_is_identity_and_affine_lattice_is_affine():
    """Unmoved control points leave points in place; an affine move gives the affine map."""
    rng = np.random.default_rng(1)
    lattice = dm.cylindrical_lattice(1.0, 2.0, n_sectors=5, inner_radius=0.2, height_degree=3)
    p = _cylinder_points(rng, 800)
    p = p[np.hypot(p[:, 0], p[:, 1]) > 0.21]
    params = dm.effd_parameters(p, lattice)
    assert_array_close(dm.effd(p, lattice, lattice.control_points, params=params), p, atol=1e-8)
    M, c = rng.normal(size=(3, 3)), rng.normal(size=3)
    moved = lattice.control_points @ M.T + c
    assert_array_close(dm.effd(p, lattice, moved, params=params), p @ M.T + c, atol=1e-7)


def test_merged_box_blocks_agree_with_ffd_per_block():
    """Two cubic FFD boxes merged side by side: each point deforms as the FFD of its own box."""
    rng = np.random.default_rng(2)
    a = dm.lattice_control_points([0, 0, 0], np.eye(3), (4, 3, 3))
    b = dm.lattice_control_points([1, 0, 0], np.eye(3), (4, 3, 3))
    lattice = dm.merge_blocks([a, b])
    moved = lattice.control_points + 0.1 * rng.normal(size=lattice.control_points.shape)
    p = rng.uniform([0.01, 0.01, 0.01], [1.99, 0.99, 0.99], size=(500, 3))
    out = dm.effd(p, lattice, moved)
    left = p[:, 0] < 1.0
    ref_left = dm.ffd(p[left], [0, 0, 0], np.eye(3), moved[:4])
    ref_right = dm.ffd(p[~left], [1, 0, 0], np.eye(3), moved[3:])
    assert_array_close(out[left], ref_left, atol=1e-8)
    assert_array_close(out[~left], ref_right, atol=1e-8)


def test_shared_seam_keeps_c0_and_breaks_c1_until_enforced():
    """Moving a control point next to a seam keeps the map continuous but kinks it; enforcing C1 fixes the kink."""
    a = dm.lattice_control_points([0, 0, 0], np.eye(3), (4, 2, 2))
    b = dm.lattice_control_points([1, 0, 0], np.eye(3), (4, 2, 2))
    lattice = dm.merge_blocks([a, b])
    moved = lattice.control_points.copy()
    moved[2, :, :, 2] += 0.3                            # inner point of block 0, beside the seam
    eps = 1e-6
    probe = np.array([[1 - 2 * eps, .5, .5], [1 - eps, .5, .5], [1 + eps, .5, .5], [1 + 2 * eps, .5, .5]])

    def slopes(P):
        out = dm.effd(probe, lattice, P)
        return (out[1] - out[0]) / eps, (out[3] - out[2]) / eps, np.linalg.norm(out[2] - out[1])

    left, right, jump = slopes(moved)
    assert jump < 1e-5                                    # C0 across the seam
    assert np.abs(left - right).max() > 0.5               # but a kink: C1 lost
    assert dm.continuity_error(lattice, moved).max() > 0.1
    fixed = dm.enforce_continuity(lattice, moved)
    left, right, _ = slopes(fixed)
    assert np.abs(left - right).max() < 1e-4
    assert dm.continuity_error(lattice, fixed).max() < 1e-12


def test_cylindrical_lattice_rings_are_nearly_circular_and_c1():
    """The rest ring is C1 at every seam and within 3e-4 of the circle (4 sectors)."""
    lattice = dm.cylindrical_lattice(1.0, 2.0)
    assert dm.continuity_error(lattice).max() < 1e-12
    s = np.linspace(0, 1, 101)
    stu = np.stack([s, np.ones_like(s), np.zeros_like(s)], 1)
    for b in range(lattice.n_blocks):
        ring = dm.bezier_volume(stu, dm.block_control_points(lattice, lattice.control_points, b))
        assert np.abs(np.hypot(ring[:, 0], ring[:, 1]) - 1.0).max() < 3e-4


def test_outside_points_are_reported_and_kept_or_refused():
    """Points outside the lattice: inside == False, left in place by default, refused with outside='raise'."""
    lattice = dm.cylindrical_lattice(1.0, 2.0)
    p = np.array([[0.2, 0.1, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 1.5]])
    params = dm.effd_parameters(p, lattice)
    assert params.inside.tolist() == [True, False, False]
    assert params.block[1] == -1
    moved = lattice.control_points * 1.5
    out = dm.effd(p, lattice, moved, params=params)
    assert_array_close(out[1:], p[1:], atol=0)
    with pytest.raises(ValueError, match="`points` inside the lattice"):
        dm.effd(p, lattice, moved, params=params, outside="raise")


def test_inversion_warns_when_newton_runs_out():
    """With one Newton iteration allowed, inside points that did not converge raise a ConvergenceWarning."""
    rng = np.random.default_rng(3)
    lattice = dm.cylindrical_lattice(1.0, 2.0)
    with pytest.warns(ConvergenceWarning, match="did not converge"):
        dm.effd_parameters(_cylinder_points(rng, 200), lattice, max_iter=1, samples=2)


def test_effd_bad_input():
    """Tearing blocks, a wrong lattice type, wrong shapes and bad options are refused by name."""
    a = dm.lattice_control_points([0, 0, 0], np.eye(3), (4, 2, 2))
    b = dm.lattice_control_points([1.5, 0, 0], np.eye(3), (4, 2, 2))
    with pytest.raises(ValueError, match="`blocks` 0 and 1 to share their face"):
        dm.merge_blocks([a, b])
    with pytest.raises(ValueError, match="`blocks\\[0\\]`"):
        dm.merge_blocks([a[:3]])
    with pytest.raises(ValueError, match="`tol` to be finite"):
        dm.merge_blocks([a], tol=np.nan)
    lattice = dm.cylindrical_lattice(1.0, 2.0)
    with pytest.raises(TypeError, match="`lattice`"):
        dm.effd_parameters(np.zeros((2, 3)), a)
    with pytest.raises(ValueError, match="`control_points`"):
        dm.effd(np.zeros((2, 3)), lattice, a)
    with pytest.raises(ValueError, match="`inner_radius`"):
        dm.cylindrical_lattice(1.0, 2.0, inner_radius=1.0)
    with pytest.raises(ValueError, match="`outside`"):
        dm.effd(np.zeros((2, 3)), lattice, lattice.control_points, outside="clip")
    with pytest.raises(ValueError, match="`params`"):
        dm.effd(np.zeros((2, 3)), lattice, lattice.control_points,
                params=dm.effd_parameters(np.zeros((3, 3)), lattice))
