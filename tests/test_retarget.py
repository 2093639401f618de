"""Motion retargeting (Gleicher 1998): planted walk, leg scaling, naive reuse, the constrained solve."""

import numpy as np
import pytest

import animlib.retarget as retarget_module
from animlib.retarget import (
    FEET,
    floor_penetration,
    foot_contacts,
    foot_skate,
    make_planted_walk,
    naive_retarget,
    retarget,
    scale_legs,
)
from animlib.skeleton import Skeleton, clip_forward_kinematics, forward_kinematics, rest_pose


@pytest.fixture(scope="module")
def walk():
    """One cycle of the planted walk."""
    return make_planted_walk(cycles=1)


def _skate(clip, contacts):
    _, positions = clip_forward_kinematics(clip)
    return np.mean([foot_skate(positions[:, clip.skeleton.index(f)], c) for f, c in contacts.items()])


def test_planted_walk_keeps_its_feet_still_on_the_floor(walk):
    """While a foot is down it does not move (skate 0) and the toes never go below z = 0."""
    _, positions = clip_forward_kinematics(walk)
    contacts = {f: foot_contacts(walk, f, height=1e-9) for f in ("LeftToe_end", "RightToe_end")}
    assert all(len(c) >= 1 for c in contacts.values())
    assert _skate(walk, contacts) < 1e-12
    feet = [walk.skeleton.index(f) for f in FEET]
    assert floor_penetration(positions[:, feet]) < 1e-9
    hips = positions[:, 0]
    speed = np.diff(hips[:, 0]) / walk.frame_time
    np.testing.assert_allclose(speed, 1.0, atol=1e-9)  # the hips move at the requested speed


def test_scaled_legs_stand_on_the_floor_in_the_rest_pose(walk):
    """Leg bones are scaled by the factor and the rest pose still has its toes at z = 0."""
    for factor in (0.7, 1.3):
        skeleton = scale_legs(walk.skeleton, factor)
        for name in ("LeftLeg", "LeftFoot", "RightToe"):
            j = skeleton.index(name)
            np.testing.assert_allclose(skeleton.offsets[j], factor * walk.skeleton.offsets[j])
        _, positions = forward_kinematics(skeleton.parents, skeleton.offsets, rest_pose(skeleton))
        assert abs(positions[skeleton.index("LeftToe"), 2]) < 1e-12


def test_naive_reuse_skates_and_sinks(walk):
    """With other leg lengths the same angles and root path slide the feet (and sink them, 0.7x)."""
    contacts = {f: foot_contacts(walk, f) for f in ("LeftToe_end", "RightToe_end")}
    short = naive_retarget(walk, scale_legs(walk.skeleton, 0.7))
    tall = naive_retarget(walk, scale_legs(walk.skeleton, 1.3))
    assert _skate(short, contacts) > 5e-3 and _skate(tall, contacts) > 5e-3  # > 0.5 cm per frame
    _, positions = clip_forward_kinematics(short)
    assert floor_penetration(positions[:, [short.skeleton.index(f) for f in FEET]]) > 0.01


def test_constraint_jacobians_equal_finite_differences(walk, monkeypatch):
    """The analytic Jacobians of the plant and floor constraints (through FK) match central differences."""
    captured = {}

    def capture(x, hessian, eq, eq_jac, ineq, ineq_jac, tol, max_iterations):
        captured.update(x=x, eq=eq, eq_jac=eq_jac, ineq=ineq, ineq_jac=ineq_jac, hessian=hessian)
        return x, "captured"

    monkeypatch.setattr(retarget_module, "_sqp", capture)
    retarget(walk, scale_legs(walk.skeleton, 0.7))
    rng = np.random.default_rng(7)
    x = captured["x"] + rng.normal(scale=0.05, size=captured["x"].shape)
    h = 1e-6
    for fun, jac in (("eq", "eq_jac"), ("ineq", "ineq_jac")):
        analytic = captured[jac](x)
        numeric = np.empty_like(analytic)
        for i in range(x.size):
            e = np.zeros_like(x)
            e[i] = h
            numeric[:, i] = (captured[fun](x + e) - captured[fun](x - e)) / (2 * h)
        np.testing.assert_allclose(analytic, numeric, atol=1e-7)


@pytest.mark.slow
@pytest.mark.parametrize("factor", [0.7, 1.3])
def test_retargeting_removes_the_skate_and_the_penetration(walk, factor):
    """After the solve the feet stay planted and above the floor; the change stays smooth and small."""
    contacts = {f: foot_contacts(walk, f) for f in ("LeftToe_end", "RightToe_end")}
    skeleton = scale_legs(walk.skeleton, factor)
    before = _skate(naive_retarget(walk, skeleton), contacts)
    result = retarget(walk, skeleton)
    after = _skate(result.clip, contacts)
    assert after < before / 20
    _, positions = clip_forward_kinematics(result.clip)
    assert floor_penetration(positions[:, [skeleton.index(f) for f in FEET]]) < 1e-3
    assert result.max_violation < 5e-3
    # the displacement is a cubic B-spline in time: projecting it on the basis changes nothing
    d = result.displacement
    basis = retarget_module._bspline_basis(walk.n_frames, max(4, walk.n_frames // 4))
    coefficients, *_ = np.linalg.lstsq(basis, d, rcond=None)
    np.testing.assert_allclose(basis @ coefficients, d, atol=1e-10)
    assert result.plants.shape == (sum(len(c) for c in contacts.values()), 3)


def test_bad_input_is_named(walk):
    """Other joints, a non-positive factor, contacts outside the clip: clear errors."""
    with pytest.raises(ValueError, match="`factor`"):
        scale_legs(walk.skeleton, 0.0)
    with pytest.raises(ValueError, match="`skeleton`"):
        retarget(walk, Skeleton.create(["a", "b"], [-1, 0], [[0, 0, 1.0], [0, 0, 0.5]]))
    with pytest.raises(ValueError, match="`contacts`"):
        retarget(walk, walk.skeleton, contacts={"LeftToe_end": [(0, 10_000)]})
    with pytest.raises(ValueError, match="`stance`"):
        make_planted_walk(stance=0.4)
    with pytest.raises(ValueError, match="`height`"):
        foot_contacts(walk, "LeftToe_end", height=-1.0)
