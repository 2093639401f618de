"""Motion retargeting (Gleicher 1998): planted walk, leg scaling, naive reuse, the constrained solve."""

import numpy as np
import pytest
from scipy import optimize
from scipy.spatial.transform import Rotation

import animlib.retarget as retarget_module
from animlib.errors import ConvergenceWarning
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


def _problem(walk, factor, n_controls=5):
    """The constraint set of a retargeting solve, small enough for finite differences."""
    skeleton = scale_legs(walk.skeleton, factor)
    return retarget_module._RetargetProblem(walk, skeleton, None, retarget_module.LEG_JOINTS, FEET, n_controls)


def test_constraint_jacobians_equal_finite_differences(walk):
    """The analytic Jacobians of the plant and floor constraints (through FK) match central differences."""
    problem = _problem(walk, 0.7)
    rng = np.random.default_rng(7)
    x = problem.initial_guess() + rng.normal(scale=0.05, size=problem.n_vars)
    c, a_eq, g, g_jac = problem.evaluate(x)
    h = 1e-6
    numeric_eq, numeric_in = np.empty_like(a_eq), np.empty_like(g_jac)
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        c_plus, _, g_plus, _ = problem.evaluate(x + e, jacobians=False)
        c_minus, _, g_minus, _ = problem.evaluate(x - e, jacobians=False)
        numeric_eq[:, i] = (c_plus - c_minus) / (2 * h)
        numeric_in[:, i] = (g_plus - g_minus) / (2 * h)
    np.testing.assert_allclose(a_eq, numeric_eq, atol=1e-7)
    np.testing.assert_allclose(g_jac, numeric_in, atol=1e-7)
    assert np.abs(a_eq).max() > 0.1 and np.abs(g_jac).max() > 0.1   # not a comparison of zeros


def test_constraint_curvature_equals_finite_differences_of_the_jacobian(walk):
    """The Hessian of the weighted constraints, sum nu_i grad^2 c_i, matches differences of the Jacobians."""
    problem = _problem(walk, 1.3)
    rng = np.random.default_rng(8)
    x = problem.initial_guess() + rng.normal(scale=0.05, size=problem.n_vars)
    c, _, g, _ = problem.evaluate(x)
    nu_eq, nu_in = rng.normal(size=c.shape), rng.normal(size=g.shape)
    analytic = problem.lagrangian_hessian(x, nu_eq, nu_in)
    h = 1e-6
    numeric = np.empty_like(analytic)
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        _, a_plus, _, g_plus = problem.evaluate(x + e)
        _, a_minus, _, g_minus = problem.evaluate(x - e)
        numeric[:, i] = ((a_plus - a_minus).T @ nu_eq + (g_plus - g_minus).T @ nu_in) / (2 * h)
    np.testing.assert_allclose(analytic, numeric, atol=1e-7)
    np.testing.assert_allclose(analytic, analytic.T, atol=1e-12)
    assert np.abs(analytic).max() > 0.1


def test_qp_subproblem_matches_scipy(walk):
    """The active-set QP (KKT + NNLS dual) gives SciPy's SLSQP optimum of a random convex QP."""
    rng = np.random.default_rng(9)
    n, k, m = 8, 2, 6
    factor = rng.normal(size=(n, n))
    hessian = factor @ factor.T + n * np.eye(n)
    gradient, a_eq, c = rng.normal(size=n), rng.normal(size=(k, n)), rng.normal(size=k)
    g_jac, g = rng.normal(size=(m, n)), rng.normal(size=m) - 1.0   # some rows bind
    step, nu, mu = retarget_module._QP(hessian, a_eq, g_jac).solve(gradient, c, g)
    reference = optimize.minimize(
        lambda p: gradient @ p + 0.5 * p @ hessian @ p, np.zeros(n), jac=lambda p: gradient + hessian @ p,
        method="SLSQP", constraints=[{"type": "eq", "fun": lambda p: c + a_eq @ p, "jac": lambda p: a_eq},
                                     {"type": "ineq", "fun": lambda p: g + g_jac @ p, "jac": lambda p: g_jac}],
        options={"ftol": 1e-12, "maxiter": 500})
    assert reference.success
    np.testing.assert_allclose(step, reference.x, atol=1e-6)
    assert np.all(mu >= 0) and np.any(mu > 0)
    np.testing.assert_allclose(gradient + hessian @ step + a_eq.T @ nu - g_jac.T @ mu, 0.0, atol=1e-8)


def test_schur_complement_qp_equals_the_full_kkt_solve(walk):
    """The projection's Schur-complement solve gives the same step and multipliers as the full KKT matrix."""
    problem = _problem(walk, 0.7, n_controls=9)
    rng = np.random.default_rng(10)
    x = problem.initial_guess() + rng.normal(scale=0.05, size=problem.n_vars)
    c, a_eq, g, g_jac = problem.evaluate(x)
    shift = 1e-9
    full = retarget_module._QP(problem.hessian + shift * np.eye(problem.n_vars), a_eq, g_jac)
    schur = problem.metric_qp(a_eq, g_jac, shift)
    for gradient in (np.zeros(problem.n_vars), problem.hessian @ x):
        for a, b in zip(full.solve(gradient, c, g), schur.solve(gradient, c, g)):
            np.testing.assert_allclose(a, b, atol=1e-5 * max(1.0, np.abs(a).max()))


@pytest.fixture(scope="module")
def solved(walk):
    """retarget() of the walk to 0.7x and 1.3x legs."""
    return {factor: retarget(walk, scale_legs(walk.skeleton, factor)) for factor in (0.7, 1.3)}


@pytest.mark.slow
@pytest.mark.parametrize("factor", [0.7, 1.3])
def test_retargeting_meets_every_constraint_to_a_tenth_of_a_millimetre(walk, solved, factor):
    """Plants (every planted frame, all three coordinates) and floor met to 1e-4 m, measured afresh by FK."""
    result = solved[factor]
    assert result.success and result.max_violation <= 1e-4
    _, positions = clip_forward_kinematics(result.clip)
    contacts = {f: foot_contacts(walk, f) for f in ("LeftToe_end", "RightToe_end")}
    plants = iter(result.plants)
    for foot, intervals in contacts.items():
        j = result.clip.skeleton.index(foot)
        for first, last in intervals:
            np.testing.assert_allclose(positions[first:last + 1, j], np.tile(next(plants), (last - first + 1, 1)),
                                       atol=1e-4, rtol=0)
    feet = [result.clip.skeleton.index(f) for f in FEET]
    assert floor_penetration(positions[:, feet]) <= 1e-4


@pytest.mark.slow
@pytest.mark.parametrize("factor", [0.7, 1.3])
def test_retargeting_is_a_stationary_point_of_the_integral_of_d_squared(walk, solved, factor):
    """KKT: the gradient of sum |d|^2 dt lies in the span of the active constraints' gradients."""
    result = solved[factor]
    problem = _problem(walk, factor, n_controls=retarget_module._default_controls(walk.n_frames))
    controls, *_ = np.linalg.lstsq(problem.basis, result.displacement, rcond=None)
    x = np.concatenate([controls.T.ravel(), result.plants[:, :2].ravel()])
    np.testing.assert_allclose(problem.objective(x), result.objective, rtol=1e-9)
    _, a_eq, g, g_jac = problem.evaluate(x)
    rows = np.concatenate([a_eq, g_jac[g < 1e-5]])     # the plants and the floor rows at the floor
    gradient = problem.hessian @ x
    multipliers, *_ = np.linalg.lstsq(rows.T, -gradient, rcond=None)
    assert np.linalg.norm(gradient + rows.T @ multipliers) <= 1e-3 * np.linalg.norm(gradient)


@pytest.mark.slow
@pytest.mark.parametrize("factor", [0.7, 1.3])
def test_retargeting_removes_the_skate_and_stays_close(walk, solved, factor):
    """The skate drops a hundredfold; d(t) is a cubic B-spline; joints turn by less than 15 degrees."""
    contacts = {f: foot_contacts(walk, f) for f in ("LeftToe_end", "RightToe_end")}
    skeleton = scale_legs(walk.skeleton, factor)
    result = solved[factor]
    assert _skate(result.clip, contacts) < _skate(naive_retarget(walk, skeleton), contacts) / 100
    d = result.displacement
    basis = retarget_module._bspline_basis(walk.n_frames, retarget_module._default_controls(walk.n_frames))
    coefficients, *_ = np.linalg.lstsq(basis, d, rcond=None)
    np.testing.assert_allclose(basis @ coefficients, d, atol=1e-10)
    turn = Rotation.from_quat(walk.local_rotations.reshape(-1, 4), scalar_first=True).inv() * \
        Rotation.from_quat(result.clip.local_rotations.reshape(-1, 4), scalar_first=True)
    assert np.degrees(turn.magnitude().max()) < 15.0
    assert result.plants.shape == (sum(len(c) for c in contacts.values()), 3)


def test_floor_only_retargeting_lifts_the_short_character_out_of_the_floor(walk):
    """No plants, floor rows only: the 0.7x feet end at or above z = 0 and the 1.3x motion is left alone."""
    short = retarget(walk, scale_legs(walk.skeleton, 0.7), contacts={})
    _, positions = clip_forward_kinematics(short.clip)
    assert short.success and floor_penetration(positions[:, [short.clip.skeleton.index(f) for f in FEET]]) <= 1e-9
    assert short.plants.shape == (0, 3) and short.objective > 0
    tall = retarget(walk, scale_legs(walk.skeleton, 1.3), contacts={})    # already above the floor
    assert tall.success and tall.objective == 0.0


def test_unreachable_constraints_warn_with_the_residual(walk):
    """With only the root free, two planted feet of a 0.7x character cannot both stay put: ConvergenceWarning."""
    with pytest.warns(ConvergenceWarning, match=r"constraints met only to .* m > tol"):
        result = retarget(walk, scale_legs(walk.skeleton, 0.7), joints=(), max_iterations=5)
    assert not result.success and result.max_violation > 1e-4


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
    with pytest.raises(ValueError, match="`tol`"):
        retarget(walk, walk.skeleton, tol=0.0)
    with pytest.raises(ValueError, match="`n_controls`"):
        retarget(walk, walk.skeleton, n_controls=3)
    with pytest.raises(ValueError, match="`max_iterations`"):
        retarget(walk, walk.skeleton, max_iterations=0)
    with pytest.raises(ValueError, match="Unknown joint 'Tail'"):
        retarget(walk, walk.skeleton, joints=("Tail",))
