"""animlib.ik: chain forward kinematics against SciPy transforms, Jacobians against finite
differences, each solver's convergence, the steps against their defining least-squares
problems, singularities, unreachable targets, limits, constraints and bad input."""

import contextlib
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animlib import ik
from animlib.errors import UnreachableWarning
from animlib.testing import assert_array_close

ITERATIVE = [m for m in ik.METHODS if m != "jacobian_inverse"]


def _fk_reference(chain, angles):
    """End position and rotation as a product of 4x4 transforms Trans(o_i) Rot(a_i, theta_i)."""
    transform = np.eye(4)
    for i in range(chain.n_joints):
        step = np.eye(4)
        step[:3, 3] = chain.offsets[i]
        transform = transform @ step
        rot = np.eye(4)
        rot[:3, :3] = Rotation.from_rotvec(chain.axes[i] * angles[i]).as_matrix()
        transform = transform @ rot
    step = np.eye(4)
    step[:3, 3] = chain.offsets[-1]
    transform = transform @ step
    return transform[:3, 3], transform[:3, :3]


def _end(chain, angles):
    return ik.chain_forward_kinematics(chain, angles)[0][..., -1, :]


@contextlib.contextmanager
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnreachableWarning)
        yield


def test_chain_fk_matches_product_of_transforms():
    """End position and rotation equal the product of SciPy-built homogeneous transforms."""
    rng = np.random.default_rng(0)
    for n in (1, 3, 7, 20):
        chain = ik.random_chain(n, rng=rng)
        angles = rng.uniform(-np.pi, np.pi, n)
        positions, axes, rotation = ik.chain_forward_kinematics(chain, angles)
        p_ref, r_ref = _fk_reference(chain, angles)
        assert_array_close(positions[-1], p_ref, atol=1e-12)
        assert_array_close(rotation, r_ref, atol=1e-12)
        assert_array_close(positions[0], chain.offsets[0], atol=0)


def test_chain_fk_batch_equals_loop():
    """FK over a (4, 5, n) batch equals FK of each pose."""
    rng = np.random.default_rng(1)
    chain = ik.random_chain(6, rng=rng)
    angles = rng.uniform(-3, 3, (4, 5, 6))
    positions, axes, rotation = ik.chain_forward_kinematics(chain, angles)
    assert positions.shape == (4, 5, 7, 3) and axes.shape == (4, 5, 6, 3)
    for idx in np.ndindex(4, 5):
        p1, a1, r1 = ik.chain_forward_kinematics(chain, angles[idx])
        assert_array_close(positions[idx], p1, atol=1e-13)
        assert_array_close(axes[idx], a1, atol=1e-13)
        assert_array_close(rotation[idx], r1, atol=1e-13)


def test_jacobian_matches_central_differences():
    """Position rows: dp_e/dtheta; orientation rows: the angular velocity, by central FD."""
    rng = np.random.default_rng(2)
    h = 1e-6
    for n in (1, 4, 9):
        chain = ik.random_chain(n, rng=rng)
        angles = rng.uniform(-3, 3, n)
        jac = ik.jacobian(chain, angles)
        assert jac.shape == (6, n)
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            p_plus, r_plus = _fk_reference(chain, angles + e)
            p_minus, r_minus = _fk_reference(chain, angles - e)
            assert_array_close(jac[:3, j], (p_plus - p_minus) / (2 * h), atol=1e-8)
            omega = Rotation.from_matrix(r_plus @ r_minus.T).as_rotvec() / (2 * h)
            assert_array_close(jac[3:, j], omega, atol=1e-8)


def test_end_velocity_is_jacobian_times_joint_velocity():
    """V = J(theta) theta_dot: FD of the end along a random joint velocity."""
    rng = np.random.default_rng(3)
    chain = ik.random_chain(7, rng=rng)
    angles, rate = rng.uniform(-3, 3, 7), rng.normal(size=7)
    h = 1e-6
    velocity = (_end(chain, angles + h * rate) - _end(chain, angles - h * rate)) / (2 * h)
    assert_array_close(ik.jacobian(chain, angles)[:3] @ rate, velocity, atol=1e-8)
    batch = ik.jacobian(chain, np.stack([angles, angles + 1]))
    assert_array_close(batch[1], ik.jacobian(chain, angles + 1), atol=1e-14)


@pytest.mark.parametrize("method", ITERATIVE)
def test_every_method_reaches_reachable_targets(method):
    """On a 7-joint chain, each method reaches seeded reachable targets to 1e-6 m by default."""
    chain = ik.random_chain(7, rng=7)
    count = 3 if method == "transpose" else 8
    for target in ik.random_targets(chain, count, rng=11):
        result = ik.solve(chain, target, method=method)
        actual = np.linalg.norm(_end(chain, result.angles) - target)
        assert result.converged and actual <= 1e-6, (method, result.error, result.status)
        assert abs(actual - result.error) < 1e-12
        assert result.iterations >= 1 and result.method == method


def test_jacobian_inverse_square_cases():
    """3 joints for a position, 6 joints for a pose: the square inverse-Jacobian converges."""
    chain = ik.random_chain(3, rng=4, planar=False)
    solved = 0
    for target in ik.random_targets(chain, 6, rng=5):
        result = ik.solve(chain, target, angles0=np.full(3, 0.3), method="jacobian_inverse")
        assert np.all(np.isfinite(result.angles))
        solved += result.converged
    assert solved >= 4
    chain6 = ik.random_chain(6, rng=6)
    goal_angles = np.random.default_rng(6).uniform(-0.5, 0.5, 6)
    positions, _, rotation = ik.chain_forward_kinematics(chain6, goal_angles)
    q = Rotation.from_matrix(rotation).as_quat(scalar_first=True)
    result = ik.solve(chain6, positions[-1], method="jacobian_inverse", target_orientation=q)
    assert result.converged and result.orientation_error <= 1e-6


@pytest.mark.parametrize("method", ["dls", "sdls", "pseudo_inverse", "optimisation"])
def test_orientation_targets(method):
    """A pose (position + orientation) from FK of random angles is reached by a 7-joint chain."""
    rng = np.random.default_rng(8)
    chain = ik.random_chain(7, rng=8)
    for _ in range(3):
        goal = rng.uniform(-0.6, 0.6, 7)
        positions, _, rotation = ik.chain_forward_kinematics(chain, goal)
        q = Rotation.from_matrix(rotation).as_quat(scalar_first=True)
        result = ik.solve(chain, positions[-1], method=method, target_orientation=q)
        _, _, r_end = ik.chain_forward_kinematics(chain, result.angles)
        angle = Rotation.from_matrix(rotation @ r_end.T).magnitude()
        assert result.converged and angle <= 1e-6 and result.error <= 1e-6


@pytest.mark.parametrize("method", ITERATIVE)
def test_unreachable_targets_best_effort_no_nan(method):
    """Beyond the reach: a warning, no exception, no NaN, and the stretched chain's distance."""
    chain = ik.serial_chain(np.tile([0.0, 0.0, 1.0], (4, 1)),
                            [[0, 0, 0], [0.4, 0, 0], [0.3, 0, 0], [0.2, 0, 0], [0.1, 0, 0]])
    target = np.array([0.9, 1.2, 0.0])  # 1.5 m away, reach 1.0 m
    with pytest.warns(UnreachableWarning, match="beyond the chain's length"):
        result = ik.solve(chain, target, angles0=[0.3, -0.2, 0.1, 0.2], method=method,
                          max_iterations=3000)
    assert np.all(np.isfinite(result.angles)) and not result.converged
    assert result.error >= 0.5 - 1e-12
    # The pseudo-inverse oscillates near the stretched (singular) pose: a looser bound.
    assert result.error - 0.5 < (1e-2 if method == "pseudo_inverse" else 1e-3), (method, result.error)


def test_pseudo_inverse_blows_up_near_singularities_dls_stays_bounded():
    """Approaching the stretched singularity, |J+ e| grows like 1/sigma; DLS stays <= |e|/(2 lambda)."""
    chain = ik.serial_chain(np.tile([0.0, 0.0, 1.0], (2, 1)), [[0, 0, 0], [1, 0, 0], [1, 0, 0]])
    pinv_norms, dls_norms = [], []
    for bend in (1e-1, 1e-3, 1e-5):
        jac = ik.jacobian(chain, [0.0, bend])[:3]
        error = np.array([0.01, 0.0, 0.0])  # along the chain: the singular direction
        pinv_norms.append(np.linalg.norm(ik.pseudo_inverse_step(jac, error, cutoff=1e-12)))
        dls_norms.append(np.linalg.norm(ik.dls_step(jac, error, 0.05)))
    assert pinv_norms[-1] > 1e3 * pinv_norms[0]
    assert max(dls_norms) <= 0.01 / (2 * 0.05) + 1e-12


def test_steps_solve_their_least_squares_problems():
    """DLS = lstsq of [J; lambda I] x = [e; 0]; J+ e = numpy pinv; transpose alpha is optimal."""
    rng = np.random.default_rng(9)
    for m, n in ((3, 7), (6, 7), (3, 2)):
        jac, error = rng.normal(size=(m, n)), rng.normal(size=m)
        lam = 0.3
        augmented = np.vstack([jac, lam * np.eye(n)])
        expected = np.linalg.lstsq(augmented, np.concatenate([error, np.zeros(n)]), rcond=None)[0]
        assert_array_close(ik.dls_step(jac, error, lam), expected, atol=1e-12)
        assert_array_close(ik.pseudo_inverse_step(jac, error, cutoff=1e-12),
                           np.linalg.pinv(jac) @ error, atol=1e-10)
        step = ik.transpose_step(jac, error)
        g = jac @ (jac.T @ error)
        alphas = np.linspace(0, 2, 2001) * (error @ g) / (g @ g)
        residuals = [np.linalg.norm(a * g - error) for a in alphas]
        assert np.linalg.norm(jac @ step - error) <= min(residuals) + 1e-12


def test_jacobian_inverse_step_inverts_and_rejects_singular():
    """J (J^-1 e) = e; a singular or non-square J raises a ValueError."""
    rng = np.random.default_rng(10)
    jac, error = rng.normal(size=(4, 4)), rng.normal(size=4)
    assert_array_close(jac @ ik.jacobian_inverse_step(jac, error), error, atol=1e-12)
    with pytest.raises(ValueError, match="non-singular `jacobian`"):
        ik.jacobian_inverse_step(np.zeros((3, 3)), np.ones(3))
    with pytest.raises(ValueError, match=r"square `jacobian`.*got shape \(3, 4\)"):
        ik.jacobian_inverse_step(np.ones((3, 4)), np.ones(3))


def test_sdls_step_is_clamped_and_matches_pinv_for_small_errors():
    """SDLS never moves a joint by more than gamma_max and equals J+ e when no clamp acts."""
    rng = np.random.default_rng(11)
    jac = rng.normal(size=(3, 5))
    small = 1e-4 * rng.normal(size=3)
    assert_array_close(ik.sdls_step(jac, small), np.linalg.pinv(jac) @ small, atol=1e-12)
    big = 100.0 * rng.normal(size=3)
    assert np.max(np.abs(ik.sdls_step(jac, big, gamma_max=0.3))) <= 0.3 + 1e-12


def test_ccd_sweep_never_increases_the_error():
    """Each CCD joint turn minimises the distance in its plane: the error is non-increasing."""
    rng = np.random.default_rng(12)
    for _ in range(5):
        chain = ik.random_chain(6, rng=rng)
        target = ik.random_targets(chain, 1, rng=rng)[0]
        angles = rng.uniform(-3, 3, 6)
        errors = [np.linalg.norm(_end(chain, angles) - target)]
        for _ in range(10):
            angles = ik.ccd_sweep(chain, angles, target)
            errors.append(np.linalg.norm(_end(chain, angles) - target))
        assert np.all(np.diff(errors) <= 1e-12)


def test_ccd_single_joint_points_at_the_goal():
    """One sweep on one joint turns the bone to point at the goal (the sheet's rule)."""
    rng = np.random.default_rng(13)
    for _ in range(10):
        chain = ik.serial_chain([[0, 0, 1.0]], [[0, 0, 0], [rng.uniform(0.5, 2), 0, 0]])
        goal = np.array([*rng.normal(size=2), 0.0])
        angle = ik.ccd_sweep(chain, [0.0], goal)[0]
        assert abs(np.arctan2(np.sin(angle - np.arctan2(goal[1], goal[0])),
                              np.cos(angle - np.arctan2(goal[1], goal[0])))) < 1e-12


def test_fabrik_points_keep_lengths_and_reach_or_stretch():
    """FABRIK keeps segment lengths, reaches reachable goals, stretches straight otherwise."""
    rng = np.random.default_rng(14)
    points = np.cumsum(np.vstack([np.zeros(3), rng.normal(size=(5, 3))]), axis=0)
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    goal = points[0] + 0.5 * lengths.sum() * np.array([0.0, 0.6, 0.8])
    out = ik.fabrik_points(points, goal, iterations=200)
    assert_array_close(np.linalg.norm(np.diff(out, axis=0), axis=1), lengths, atol=1e-9)
    assert np.linalg.norm(out[-1] - goal) < 1e-6 and np.allclose(out[0], points[0])
    far = points[0] + 3 * lengths.sum() * np.array([1.0, 0.0, 0.0])
    out = ik.fabrik_points(points, far, iterations=50)
    directions = np.diff(out, axis=0) / lengths[:, None]
    assert_array_close(directions, np.tile([1.0, 0.0, 0.0], (5, 1)), atol=1e-6)


def test_objective_gradient_matches_finite_differences():
    """The analytic gradient of the sheet's G(theta) equals central differences."""
    rng = np.random.default_rng(15)
    chain = ik.random_chain(5, rng=rng)
    angles = rng.uniform(-2, 2, 5)
    q = Rotation.random(random_state=1).as_quat(scalar_first=True)
    target = rng.normal(size=3)
    for orientation, weight in ((None, None), (q, 0.3)):
        value, gradient = ik.objective(chain, angles, target, orientation, weight)
        h = 1e-6
        fd = np.array([(ik.objective(chain, angles + h * e, target, orientation, weight)[0]
                        - ik.objective(chain, angles - h * e, target, orientation, weight)[0])
                       / (2 * h) for e in np.eye(5)])
        assert_array_close(gradient, fd, atol=1e-7)
    value, _ = ik.objective(chain, angles, _end(chain, angles))
    assert value == 0.0


def test_optimisation_respects_coordination_and_limit_constraints():
    """a^T theta = b1 (limb coordination) and a^T theta <= b2 hold at the optimum."""
    chain = ik.random_chain(6, rng=16)
    target = ik.random_targets(chain, 1, rng=17)[0]
    a_eq = np.array([[1.0, -1.0, 0, 0, 0, 0]])  # joints 0 and 1 move together
    a_in = np.array([[0, 0, 1.0, 0, 0, 0]])
    result = ik.solve(chain, target, method="optimisation",
                      equality=(a_eq, [0.0]), inequality=(a_in, [0.2]))
    assert abs(result.angles[0] - result.angles[1]) < 1e-8
    assert result.angles[2] <= 0.2 + 1e-8
    assert np.isfinite(result.error)


@pytest.mark.parametrize("method", ITERATIVE)
def test_joint_limits_are_respected(method):
    """With limits, every solver's angles stay within them."""
    limits = np.tile([-0.5, 0.7], (7, 1))
    base = ik.random_chain(7, rng=18)
    chain = ik.serial_chain(base.axes, base.offsets, limits)
    for target in ik.random_targets(base, 2, rng=19):
        with _quiet():
            result = ik.solve(chain, target, method=method, max_iterations=300)
        assert np.all(result.angles >= -0.5 - 1e-12) and np.all(result.angles <= 0.7 + 1e-12)
    reachable = ik.random_targets(chain, 3, rng=20)  # drawn within the limits
    for target in reachable:
        result = ik.solve(chain, target, method=method)
        assert np.all(np.isfinite(result.angles))


@pytest.mark.parametrize("method", ITERATIVE)
def test_ball_joint_with_zero_length_bones(method):
    """A shoulder as 3 axes with zero offsets between them (zero-length bones) is solved."""
    axes = [[0, 0, 1.0], [0, 1.0, 0], [1.0, 0, 0], [0, 1.0, 0]]
    offsets = [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0.3, 0, 0], [0.25, 0, 0]]
    chain = ik.serial_chain(axes, offsets)
    for target in ik.random_targets(chain, 3, rng=21):
        result = ik.solve(chain, target, angles0=[0.1, 0.2, 0.3, 0.4], method=method)
        assert result.converged, (method, result.error)


def test_solve_batch_equals_loop_of_dls():
    """The batched DLS reaches the same targets as one DLS solve each (same start)."""
    chain = ik.random_chain(7, rng=22)
    targets = ik.random_targets(chain, 40, rng=23)
    batch = ik.solve_batch(chain, targets)
    assert batch.angles.shape == (40, 7) and batch.converged.all()
    assert_array_close(_end(chain, batch.angles), targets, atol=1e-6)
    for k in range(0, 40, 8):
        single = ik.solve(chain, targets[k])
        assert single.iterations == batch.iterations[k]
        assert_array_close(single.angles, batch.angles[k], atol=1e-9)
    with _quiet():
        far = ik.solve_batch(chain, ik.random_targets(chain, 5, rng=24, reachable=False))
    assert np.all(np.isfinite(far.angles)) and not far.converged.any()


def test_follow_path_closed_loop_tracks_open_loop_drifts():
    """theta_{k+1} = theta_k + dt theta_dot along an interpolated path: feedback removes drift."""
    chain = ik.random_chain(3, rng=25, planar=True)
    start = np.array([0.4, 0.5, 0.3])
    p0 = _end(chain, start)
    path = p0 + np.linspace(0, 1, 30)[:, None] * np.array([-0.3, -0.1, 0.0])
    closed = ik.follow_path(chain, path, start, dt=1 / 30, gain=1.0)
    opened = ik.follow_path(chain, path, start, dt=1 / 30, gain=0.0)
    err_closed = np.linalg.norm(_end(chain, closed) - path, axis=1).max()
    err_open = np.linalg.norm(_end(chain, opened) - path, axis=1).max()
    assert err_closed < 1e-3 and err_open > 2 * err_closed


def test_example_warm_start_is_the_nearest_sample():
    """The warm start is the sampled pose nearest the target (brute force) and helps DLS."""
    chain = ik.random_chain(7, rng=26)
    example_map = ik.build_example_map(chain, 2000, rng=27)
    targets = ik.random_targets(chain, 20, rng=28)
    warm = ik.example_warm_start(example_map, targets)
    nearest = np.argmin(np.linalg.norm(example_map.positions[None] - targets[:, None], axis=2), 1)
    assert_array_close(warm, example_map.angles[nearest], atol=0)
    assert_array_close(example_map.positions, _end(chain, example_map.angles), atol=1e-12)
    cold = [ik.solve(chain, t).iterations for t in targets]
    hot = [ik.solve(chain, t, angles0=w).iterations for t, w in zip(targets, warm)]
    assert np.mean(hot) < np.mean(cold)


def test_random_targets_reachable_and_unreachable():
    """Reachable targets lie within the reach, unreachable ones beyond 1.2 chain lengths."""
    chain = ik.random_chain(5, rng=29)
    near = ik.random_targets(chain, 100, rng=30)
    far = ik.random_targets(chain, 100, rng=30, reachable=False)
    assert np.all(np.linalg.norm(near - chain.offsets[0], axis=1) <= chain.length + 1e-12)
    assert np.all(np.linalg.norm(far - chain.offsets[0], axis=1) >= 1.2 * chain.length - 1e-12)


# ------------------------------------------------------------------------ bad input
def test_serial_chain_rejects_bad_input():
    """Shapes, NaN, zero axes, only zero-length bones and inverted limits name the argument."""
    axes, offsets = np.tile([0, 0, 1.0], (2, 1)), np.ones((3, 3))
    with pytest.raises(ValueError, match=r"`axes` to have shape \(n, 3\), got \(2, 2\)"):
        ik.serial_chain(np.ones((2, 2)), offsets)
    with pytest.raises(ValueError, match=r"`offsets` to have shape \(3, 3\), got \(2, 3\)"):
        ik.serial_chain(axes, offsets[:2])
    with pytest.raises(ValueError, match=r"`axes` to be non-zero, got a zero axis at joint 1"):
        ik.serial_chain([[0, 0, 1.0], [0, 0, 0]], offsets)
    with pytest.raises(ValueError, match=r"only zero-length bones"):
        ik.serial_chain(axes, [[1.0, 0, 0], [0, 0, 0], [0, 0, 0]])
    with pytest.raises(ValueError, match=r"`limits` with low <= high, got \[1.0, -1.0\] at joint 0"):
        ik.serial_chain(axes, offsets, [[1.0, -1.0], [0, 1]])
    with pytest.raises(ValueError, match=r"`offsets` to be finite"):
        ik.serial_chain(axes, np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match=r"`limits` without NaN"):
        ik.serial_chain(axes, offsets, [[np.nan, 1.0], [0, 1]])
    with pytest.raises(ValueError, match=r"at least one joint"):
        ik.serial_chain(np.zeros((0, 3)), np.ones((1, 3)))


def test_solve_rejects_bad_input():
    """NaN/inf targets, shapes, unknown methods/options, orientation for CCD, non-square inverse."""
    chain = ik.random_chain(4, rng=31)
    with pytest.raises(ValueError, match=r"`target_position` to be finite"):
        ik.solve(chain, [np.nan, 0, 0])
    with pytest.raises(ValueError, match=r"`target_position` to be finite"):
        ik.solve(chain, [np.inf, 0, 0], method="ccd")
    with pytest.raises(ValueError, match=r"`target_position` to have shape \(3,\), got \(2,\)"):
        ik.solve(chain, [0.0, 1.0])
    with pytest.raises(ValueError, match=r"`angles0` to have shape \(4,\), got \(3,\)"):
        ik.solve(chain, [0.1, 0, 0], angles0=np.zeros(3))
    with pytest.raises(ValueError, match=r"`method` in \("):
        ik.solve(chain, [0.1, 0, 0], method="newton")
    with pytest.raises(TypeError, match=r"Unknown option\(s\) \['lamda'\]"):
        ik.solve(chain, [0.1, 0, 0], lamda=0.1)
    with pytest.raises(ValueError, match=r"'ccd' solves position targets only"):
        ik.solve(chain, [0.1, 0, 0], method="ccd", target_orientation=[1.0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"square Jacobian for method 'jacobian_inverse'"):
        ik.solve(chain, [0.1, 0, 0], method="jacobian_inverse")
    with pytest.raises(ValueError, match=r"`target_orientation` to have non-zero norm"):
        ik.solve(chain, [0.1, 0, 0], target_orientation=[0.0, 0, 0, 0])
    with pytest.raises(TypeError, match=r"`chain` to be a Chain"):
        ik.solve("arm", [0.1, 0, 0])
    with pytest.raises(ValueError, match=r"`damping` >= 0.0"):
        ik.solve(chain, [0.1, 0, 0], damping=-1.0)
    with pytest.raises(ValueError, match=r"`equality` to be a pair"):
        ik.solve(chain, [0.1, 0, 0], method="optimisation", equality=np.ones(4))
    with pytest.raises(ValueError, match=r"`equality\[0\]` to have shape \(n, 4\)"):
        ik.solve(chain, [0.1, 0, 0], method="optimisation", equality=(np.ones((1, 3)), [0.0]))


def test_other_functions_reject_bad_input():
    """jacobian, steps, batch, FABRIK points, paths and warm starts validate shapes."""
    chain = ik.random_chain(4, rng=32)
    with pytest.raises(ValueError, match=r"`angles` to have shape \(\.\.\., 4\), got \(3,\)"):
        ik.jacobian(chain, np.zeros(3))
    with pytest.raises(ValueError, match=r"`angles` to be finite"):
        ik.chain_forward_kinematics(chain, [0, 0, np.nan, 0])
    with pytest.raises(ValueError, match=r"`error` to have shape \(3,\), got \(2,\)"):
        ik.dls_step(np.ones((3, 4)), np.ones(2), 0.1)
    with pytest.raises(ValueError, match=r"`target_positions` to have shape \(n, 3\)"):
        ik.solve_batch(chain, np.ones((5, 2)))
    with pytest.raises(ValueError, match=r"`target_positions` to be finite"):
        ik.solve_batch(chain, np.full((5, 3), np.inf))
    with pytest.raises(ValueError, match=r"at least 2 points"):
        ik.fabrik_points(np.ones((1, 3)), np.ones(3))
    with pytest.raises(ValueError, match=r"`path` to have shape \(n, 3\)"):
        ik.follow_path(chain, np.ones((4, 2)))
    with pytest.raises(TypeError, match=r"`example_map` to be an ExampleMap"):
        ik.example_warm_start(None, np.ones(3))
    with pytest.raises(ValueError, match=r"`target_position` to be finite"):
        ik.ccd_sweep(chain, np.zeros(4), [np.nan, 0, 0])
    with pytest.raises(ValueError, match="`rng` to be a non-negative integer seed"):
        ik.random_chain(3, rng=-1)
    with pytest.raises(TypeError, match="`rng` to be None"):
        ik.random_targets(chain, 3, rng=0.5)


def test_shipped_comparison_table_is_complete_and_finite():
    """The benchmark's saved table (read by the notebook) has every chain and method, no NaN, no exception."""
    import importlib.resources
    import json

    saved = json.loads((importlib.resources.files("animlib") / "data" / "ik_comparison.json").read_text())
    rows = {(row["joints"], row["method"]): row for row in saved["rows"]}
    for n in (3, 7, 20):
        for method in ik.METHODS:
            if method == "jacobian_inverse" and n != 3:
                continue
            row = rows[(n, method)]
            assert row["nan"] == 0 and row["exceptions"] == 0
            assert 0.0 <= row["success"] <= 1.0 and np.isfinite(row["error_max"])
    assert saved["reachable"] >= 100 and saved["unreachable"] >= 20
