"""animlib.rotations against SciPy's Rotation, pytransform3d and the laws of rotations.

Quaternions are scalar-first (w, x, y, z) in animlib and compared with SciPy
through ``scalar_first=True``. Every conversion is checked on >= 10,000 random
rotations plus edge cases (identity, 180 degrees, tiny angles, gimbal lock).
"""

import itertools

import numpy as np
import pytest
import pytransform3d.batch_rotations as pb
import pytransform3d.rotations as pr
from scipy.spatial.transform import Rotation

from animlib import rotations as ar
from animlib.testing import assert_array_close, assert_quat_close, assert_rotation_close

from _layout import assert_package_is_union_of_its_parts

N = 10_000
TAIT_BRYAN = [o for o in ar.AXIS_ORDERS if o[0] != o[2]]
PROPER = [o for o in ar.AXIS_ORDERS if o[0] == o[2]]
AXES = np.eye(3)


def _random_quats(rng, n=N):
    """Unit quaternions, uniform over SO(3) (normalised Gaussian samples)."""
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _edge_quats(rng):
    """Identity, 180 deg about each axis and random axes, tiny and near-180 angles."""
    axes = np.vstack([AXES, -AXES, _unit(rng, 20)])
    angles = [0.0, 1e-12, -1e-12, 1e-8, np.pi, np.pi - 1e-12, np.pi - 1e-9, np.pi + 1e-9,
              np.pi / 2, 2 * np.pi - 1e-12]
    pairs = np.array(list(itertools.product(range(len(axes)), range(len(angles)))))
    axis = axes[pairs[:, 0]]
    angle = np.asarray(angles)[pairs[:, 1]]
    q = np.concatenate([np.cos(angle / 2)[:, None], np.sin(angle / 2)[:, None] * axis], axis=1)
    return q


def _scipy(q):
    return Rotation.from_quat(q, scalar_first=True)


def _all_quats(rng):
    return np.vstack([_random_quats(rng), _edge_quats(rng)])


# --------------------------------------------------------------------------
# quaternion <-> matrix
# --------------------------------------------------------------------------

def test_matrix_from_quat_matches_scipy_and_pytransform3d():
    """matrix_from_quat equals SciPy's and pytransform3d's matrices, also for unnormalised q."""
    rng = np.random.default_rng(0)
    q = _all_quats(rng)
    scale = rng.uniform(0.01, 100.0, size=(len(q), 1))
    R = ar.matrix_from_quat(q * scale)
    assert_rotation_close(R, _scipy(q).as_matrix(), atol=1e-14)
    assert_rotation_close(R, pb.matrices_from_quaternions(q), atol=1e-14)


def test_matrix_from_quat_is_the_sheets_matrix_by_hand():
    """A 90 degree turn about z maps x to y (p' = R p, active rotation)."""
    rng = np.random.default_rng(1)
    q = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    R = ar.matrix_from_quat(q)
    assert_array_close(R @ [1.0, 0.0, 0.0], np.array([0.0, 1.0, 0.0]), atol=1e-15)
    # and the double cover: -q gives the same matrix
    q = _random_quats(rng, 100)
    assert_rotation_close(ar.matrix_from_quat(-q), ar.matrix_from_quat(q), atol=1e-15)


def test_quat_from_matrix_matches_scipy_and_pytransform3d():
    """Shepperd's quaternion equals SciPy's and pytransform3d's up to sign, with w >= 0."""
    rng = np.random.default_rng(2)
    q = _all_quats(rng)
    R = _scipy(q).as_matrix()
    q_ours = ar.quat_from_matrix(R)
    assert np.all(q_ours[:, 0] >= 0)
    assert_array_close(np.linalg.norm(q_ours, axis=-1), np.ones(len(q)), atol=1e-15)
    assert_quat_close(q_ours, _scipy(q).as_quat(scalar_first=True), atol=1e-14)
    assert_quat_close(q_ours, pb.quaternions_from_matrices(R), atol=1e-14)
    assert_quat_close(q_ours, q, atol=1e-14)


def test_quat_from_matrix_is_robust_where_the_sheets_trace_formula_fails():
    """Near 180 degrees the trace formula q_w = sqrt(tr M)/2 divides by ~0; Shepperd does not."""
    rng = np.random.default_rng(3)
    axis = _unit(rng, 1000)
    for angle in [np.pi, np.pi - 1e-10]:
        q = np.concatenate([np.full((1000, 1), np.cos(angle / 2)),
                            np.sin(angle / 2) * axis], axis=1)
        R = _scipy(q).as_matrix()
        assert_quat_close(ar.quat_from_matrix(R), q, atol=1e-13)
        # the sheet's formula (4x4 trace = 1 + tr R) loses all accuracy here
        qw = 0.5 * np.sqrt(np.maximum(1.0 + np.trace(R, axis1=1, axis2=2), 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            qx = (R[:, 2, 1] - R[:, 1, 2]) / (4 * qw)
        sheet_error = np.abs(qx - q[:, 1])
        assert np.mean(~(sheet_error < 1e-3)) > 0.5  # wrong (or inf/nan) for most axes


def test_quat_matrix_round_trips():
    """matrix -> quat -> matrix is the identity map, and quat -> matrix -> quat up to sign."""
    rng = np.random.default_rng(4)
    q = _all_quats(rng)
    R = ar.matrix_from_quat(q)
    assert_rotation_close(ar.matrix_from_quat(ar.quat_from_matrix(R)), R, atol=1e-14)
    assert_quat_close(ar.quat_from_matrix(R), q, atol=1e-14)


# --------------------------------------------------------------------------
# rotation matrices
# --------------------------------------------------------------------------

def test_axis_matrices_match_scipy_and_broadcast():
    """rotation_matrix_x/y/z equal SciPy's single-axis rotations and broadcast over angles."""
    rng = np.random.default_rng(5)
    angles = rng.uniform(-2 * np.pi, 2 * np.pi, size=(4, 5))
    for func, axis in [(ar.rotation_matrix_x, "x"), (ar.rotation_matrix_y, "y"),
                       (ar.rotation_matrix_z, "z")]:
        R = func(angles)
        assert R.shape == (4, 5, 3, 3)
        expected = Rotation.from_euler(axis, angles.ravel()[:, None]).as_matrix().reshape(4, 5, 3, 3)
        assert_rotation_close(R, expected, atol=1e-15)
        assert func(0.3).shape == (3, 3)


def test_compose_rotations_applies_left_to_right():
    """compose_rotations(R1, R2, R3) applies R1 first: it equals R3 @ R2 @ R1 and SciPy's r3*r2*r1."""
    rng = np.random.default_rng(6)
    r1, r2, r3 = (Rotation.random(50, rng=rng) for _ in range(3))
    R = ar.compose_rotations(r1.as_matrix(), r2.as_matrix(), r3.as_matrix())
    assert_rotation_close(R, (r3 * r2 * r1).as_matrix(), atol=1e-14)
    v = rng.normal(size=(50, 3))
    step = np.einsum("nij,nj->ni", r1.as_matrix(), v)
    step = np.einsum("nij,nj->ni", r2.as_matrix(), step)
    step = np.einsum("nij,nj->ni", r3.as_matrix(), step)
    assert_array_close(np.einsum("nij,nj->ni", R, v), step, atol=1e-13)
    # broadcasting: a single matrix composed with a batch
    assert ar.compose_rotations(np.eye(3), r1.as_matrix()).shape == (50, 3, 3)


def test_check_rotation_matrix_accepts_rotations_and_rejects_others():
    """Rotations pass (within tolerance); scaled, sheared, reflected matrices raise ValueError."""
    rng = np.random.default_rng(7)
    R = Rotation.random(100, rng=rng).as_matrix()
    assert_array_close(ar.check_rotation_matrix(R), R, atol=0)
    noisy = R + 1e-8 * rng.normal(size=R.shape)
    ar.check_rotation_matrix(noisy)
    with pytest.raises(ValueError, match=r"within tolerance 1e-10"):
        ar.check_rotation_matrix(noisy, tolerance=1e-10)
    with pytest.raises(ValueError, match=r"rotation matrices \(orthonormal, det \+1\).*R\^T R - I"):
        ar.check_rotation_matrix(2.0 * R)
    with pytest.raises(ValueError, match=r"det = -1.*reflection"):
        ar.check_rotation_matrix(-R[0])
    with pytest.raises(ValueError, match=r"Expected `R` to have shape \(\.\.\., 3, 3\), got \(3, 4\)"):
        ar.check_rotation_matrix(np.eye(3, 4))
    bad = R.copy()
    bad[3, 1, 1] = np.nan
    with pytest.raises(ValueError, match=r"Expected `R` to be finite"):
        ar.check_rotation_matrix(bad)


# --------------------------------------------------------------------------
# fixed and Euler angles
# --------------------------------------------------------------------------

def _angles_away_from_lock(rng, order, n=N):
    """Random angle triples with the middle angle in its principal range, away from lock."""
    a = rng.uniform(-np.pi, np.pi, size=(n, 3))
    if order[0] == order[2]:
        a[:, 1] = rng.uniform(0.01, np.pi - 0.01, size=n)
    else:
        a[:, 1] = rng.uniform(-np.pi / 2 + 0.01, np.pi / 2 - 0.01, size=n)
    return a


@pytest.mark.parametrize("order", ar.AXIS_ORDERS)
def test_fixed_angles_match_scipy_extrinsic_and_pytransform3d(order):
    """Fixed angles are SciPy's extrinsic ('xyz') and pytransform3d's extrinsic angles."""
    rng = np.random.default_rng(8)
    angles = _angles_away_from_lock(rng, order)
    R = ar.matrix_from_fixed_angles(angles, order)
    assert_rotation_close(R, Rotation.from_euler(order, angles).as_matrix(), atol=1e-14)
    i, j, k = ("xyz".index(c) for c in order)
    assert_rotation_close(R, pb.active_matrices_from_extrinsic_euler_angles(i, j, k, angles),
                          atol=1e-14)
    back = ar.fixed_angles_from_matrix(R, order)
    assert_array_close(back, angles, atol=1e-12)
    assert_array_close(back, Rotation.from_matrix(R).as_euler(order), atol=1e-12)
    for m in range(0, N, 10):
        assert_array_close(back[m], pr.euler_from_matrix(R[m], i, j, k, True), atol=1e-12)
    # quaternion convenience agrees with the matrix and with SciPy
    assert_quat_close(ar.quat_from_fixed_angles(angles, order), ar.quat_from_matrix(R), atol=1e-14)
    assert_quat_close(ar.quat_from_fixed_angles(angles, order),
                      Rotation.from_euler(order, angles).as_quat(scalar_first=True), atol=1e-14)


@pytest.mark.parametrize("order", ar.AXIS_ORDERS)
def test_euler_angles_match_scipy_intrinsic_and_pytransform3d(order):
    """Euler angles are SciPy's intrinsic ('XYZ') and pytransform3d's intrinsic angles."""
    rng = np.random.default_rng(9)
    angles = _angles_away_from_lock(rng, order)
    R = ar.matrix_from_euler_angles(angles, order)
    assert_rotation_close(R, Rotation.from_euler(order.upper(), angles).as_matrix(), atol=1e-14)
    i, j, k = ("xyz".index(c) for c in order)
    assert_rotation_close(R, pb.active_matrices_from_intrinsic_euler_angles(i, j, k, angles),
                          atol=1e-14)
    back = ar.euler_angles_from_matrix(R, order)
    assert_array_close(back, angles, atol=1e-12)
    assert_array_close(back, Rotation.from_matrix(R).as_euler(order.upper()), atol=1e-12)
    for m in range(0, N, 10):
        assert_array_close(back[m], pr.euler_from_matrix(R[m], i, j, k, False), atol=1e-12)
    assert_quat_close(ar.quat_from_euler_angles(angles, order), ar.quat_from_matrix(R), atol=1e-14)
    assert_quat_close(ar.quat_from_euler_angles(angles, order),
                      Rotation.from_euler(order.upper(), angles).as_quat(scalar_first=True),
                      atol=1e-14)


@pytest.mark.parametrize("order", ar.AXIS_ORDERS)
def test_euler_is_local_axes_and_reversed_fixed(order):
    """Euler 'abc' = R_a R_b R_c (local axes) = fixed order 'cba' with the angles reversed."""
    rng = np.random.default_rng(10)
    angles = rng.uniform(-4, 4, size=(200, 3))
    funcs = {"x": ar.rotation_matrix_x, "y": ar.rotation_matrix_y, "z": ar.rotation_matrix_z}
    R0, R1, R2 = (funcs[c](angles[:, m]) for m, c in enumerate(order))
    euler = ar.matrix_from_euler_angles(angles, order)
    fixed = ar.matrix_from_fixed_angles(angles, order)
    assert_rotation_close(euler, R0 @ R1 @ R2, atol=1e-14)
    assert_rotation_close(fixed, ar.compose_rotations(R0, R1, R2), atol=1e-14)
    assert_rotation_close(euler, ar.matrix_from_fixed_angles(angles[:, ::-1], order[::-1]),
                          atol=1e-14)


@pytest.mark.parametrize("order", ar.AXIS_ORDERS)
def test_angles_from_any_matrix_round_trip_with_principal_ranges(order):
    """Angles from random matrices rebuild the matrix; middle angle in its documented range."""
    rng = np.random.default_rng(11)
    R = ar.matrix_from_quat(_all_quats(rng))
    for to_angles, to_matrix in [(ar.fixed_angles_from_matrix, ar.matrix_from_fixed_angles),
                                 (ar.euler_angles_from_matrix, ar.matrix_from_euler_angles)]:
        angles = to_angles(R, order)
        assert_rotation_close(to_matrix(angles, order), R, atol=2e-14)
        assert np.all((angles[:, [0, 2]] >= -np.pi) & (angles[:, [0, 2]] < np.pi))
        if order[0] == order[2]:
            assert np.all((angles[:, 1] >= 0) & (angles[:, 1] <= np.pi))
        else:
            assert np.all(np.abs(angles[:, 1]) <= np.pi / 2)


@pytest.mark.parametrize("order", ar.AXIS_ORDERS)
@pytest.mark.parametrize("kind", ["fixed", "euler"])
def test_angles_at_and_near_gimbal_lock(order, kind):
    """At lock the third angle is 0 and the first is the locked combination; near lock
    (1e-9 to 1e-13 away) the matrix is still rebuilt to 1e-14."""
    rng = np.random.default_rng(12)
    to_matrix = ar.matrix_from_fixed_angles if kind == "fixed" else ar.matrix_from_euler_angles
    to_angles = ar.fixed_angles_from_matrix if kind == "fixed" else ar.euler_angles_from_matrix
    locks = [0.0, np.pi] if order[0] == order[2] else [np.pi / 2, -np.pi / 2]
    for lock in locks:
        inward = 1.0 if lock in (0.0, -np.pi / 2) else -1.0  # stay in the principal range
        for offset in [0.0, 1e-13 * inward, 1e-12 * inward, 1e-9 * inward]:
            angles = rng.uniform(-np.pi, np.pi, size=(300, 3))
            angles[:, 1] = lock + offset
            R = to_matrix(angles, order)
            back = to_angles(R, order)
            assert_rotation_close(to_matrix(back, order), R, atol=1e-14)
            assert_array_close(back[:, 1], angles[:, 1], atol=1e-15, rtol=0)
            if offset == 0.0:
                assert np.all(back[:, 2] == 0.0)
                combined = ar.locked_combination(angles, order, kind)
                delta = np.angle(np.exp(1j * (back[:, 0] - combined)))
                assert_array_close(delta, np.zeros(300), atol=1e-12)
    # and SciPy's angles (which warn at lock) describe the same matrices away from exact lock
    angles = rng.uniform(-np.pi, np.pi, size=(300, 3))
    angles[:, 1] = locks[0] + (1e-3 if locks[0] != np.pi else -1e-3)
    R = to_matrix(angles, order)
    seq = order if kind == "fixed" else order.upper()
    assert_array_close(to_angles(R, order), Rotation.from_matrix(R).as_euler(seq), atol=1e-10)


def test_sheets_gimbal_lock_matrix_depends_on_r_plus_h():
    """The sheet's E(h, pi/2, r) = R_z(r) R_x(pi/2) R_y(h) (fixed 'yxz') depends only on r + h."""
    rng = np.random.default_rng(13)
    h, r = rng.uniform(-np.pi, np.pi, size=(2, 100))
    angles = np.stack([h, np.full(100, np.pi / 2), r], axis=-1)
    E = ar.matrix_from_fixed_angles(angles, "yxz")
    assert_rotation_close(E, ar.rotation_matrix_z(r) @ ar.rotation_matrix_x(np.pi / 2)
                          @ ar.rotation_matrix_y(h), atol=1e-15)
    c, s, z, o = np.cos(r + h), np.sin(r + h), np.zeros(100), np.ones(100)
    sheet = np.stack([np.stack([c, z, s], -1), np.stack([s, z, -c], -1),
                      np.stack([z, o, z], -1)], axis=-2)
    assert_rotation_close(E, sheet, atol=1e-15)
    combined = ar.locked_combination(angles, "yxz", kind="fixed")
    assert_array_close(np.cos(combined), c, atol=1e-14)
    assert_array_close(np.sin(combined), s, atol=1e-14)
    # the same body rotation written as Euler angles 'zxy' (r, p, h)
    assert_array_close(np.cos(ar.locked_combination(angles[:, ::-1], "zxy", "euler")), c,
                       atol=1e-14)


@pytest.mark.parametrize("order", ar.AXIS_ORDERS)
@pytest.mark.parametrize("kind", ["fixed", "euler"])
def test_locked_matrix_equals_combined_angle_matrix(order, kind):
    """At lock, matrix(a, b*, c) == matrix(locked_combination, b*, 0) for every order and lock value."""
    rng = np.random.default_rng(14)
    to_matrix = ar.matrix_from_fixed_angles if kind == "fixed" else ar.matrix_from_euler_angles
    locks = [0.0, np.pi, -np.pi, 2 * np.pi] if order[0] == order[2] else [np.pi / 2, -np.pi / 2,
                                                                         3 * np.pi / 2]
    for lock in locks:
        angles = rng.uniform(-2 * np.pi, 2 * np.pi, size=(200, 3))
        angles[:, 1] = lock
        combined = ar.locked_combination(angles, order, kind)
        single = np.stack([combined, angles[:, 1], np.zeros(200)], axis=-1)
        assert_rotation_close(to_matrix(angles, order), to_matrix(single, order), atol=1e-14)
        # moving the first or the third angle does the same thing (one degree of freedom lost)
        first = to_matrix(angles + [0.1, 0.0, 0.0], order)
        third_plus = to_matrix(angles + [0.0, 0.0, 0.1], order)
        third_minus = to_matrix(angles + [0.0, 0.0, -0.1], order)
        same = np.minimum(np.abs(first - third_plus).max(axis=(1, 2)),
                          np.abs(first - third_minus).max(axis=(1, 2)))
        assert np.all(same < 1e-14)


@pytest.mark.parametrize("order", ["xyz", "zyx", "zxz", "yxy"])
def test_gimbal_lock_distance_measures_the_lost_degree_of_freedom(order):
    """The distance is |b - nearest lock value|; the Jacobian of R(angles) has rank 2 exactly there."""
    rng = np.random.default_rng(15)
    b = rng.uniform(-7, 7, size=500)
    angles = np.stack([rng.uniform(-3, 3, 500), b, rng.uniform(-3, 3, 500)], axis=-1)
    lock_values = np.arange(-3, 4) * np.pi + (0.0 if order[0] == order[2] else np.pi / 2)
    expected = np.min(np.abs(b[:, None] - lock_values[None, :]), axis=1)
    for kind in ["euler", "fixed"]:
        assert_array_close(ar.gimbal_lock_distance(angles, order, kind), expected, atol=1e-12)
    # the smallest singular value of dR/d(angles) is 0 at lock and grows with the distance
    h = 1e-6
    for distance in [0.0, 1e-3, 0.1, 0.5]:
        middle = lock_values[3] + distance
        base = np.array([0.4, middle, -0.7])
        assert abs(ar.gimbal_lock_distance(base, order) - distance) < 1e-12
        jac = np.stack([(ar.matrix_from_euler_angles(base + h * e, order)
                         - ar.matrix_from_euler_angles(base - h * e, order)).ravel() / (2 * h)
                        for e in np.eye(3)], axis=1)
        smallest = np.linalg.svd(jac, compute_uv=False)[-1]
        # the rotation axes w1, w3 make the angle `distance` with each other (w2 is orthogonal to
        # both) and |dR| = sqrt(2) |w|, so the smallest singular value is 2 sin(distance / 2)
        assert abs(smallest - 2 * np.sin(distance / 2)) < 1e-8


def test_pytransform3d_agrees_on_which_angles_are_near_lock():
    """gimbal_lock_distance < tol exactly where pytransform3d's euler_near_gimbal_lock says so."""
    rng = np.random.default_rng(16)
    for order in ["xyz", "zxz"]:
        i, j, k = ("xyz".index(c) for c in order)
        lock = np.pi / 2 if order[0] != order[2] else 0.0
        b = lock + np.concatenate([rng.uniform(-1e-4, 1e-4, 100), rng.uniform(-1, 1, 100)])
        angles = np.stack([np.zeros(200), b, np.zeros(200)], axis=-1)
        ours = ar.gimbal_lock_distance(angles, order) < 1e-5
        theirs = np.array([pr.euler_near_gimbal_lock(a, i, j, k, tolerance=1e-5) for a in angles])
        assert np.array_equal(ours, theirs)


# --------------------------------------------------------------------------
# axis-angle and rotation vectors
# --------------------------------------------------------------------------

def _same_rotvec(actual, desired, atol):
    """Rotation vectors agree, allowing axis sign flips at exactly pi."""
    err = np.linalg.norm(actual - desired, axis=-1)
    norm = np.linalg.norm(desired, axis=-1)
    flipped = np.linalg.norm(actual + desired, axis=-1)
    ok = (err <= atol) | ((np.abs(norm - np.pi) < 1e-6) & (flipped <= atol))
    assert np.all(ok), f"max error {err[~ok].max() if np.any(~ok) else 0}"


def test_axis_angle_from_matrix_and_quat_match_scipy_and_pytransform3d():
    """Axis and angle in [0, pi] equal SciPy's rotvec and pytransform3d's, near 0 and near pi too."""
    rng = np.random.default_rng(17)
    q = _all_quats(rng)
    R = _scipy(q).as_matrix()
    expected = _scipy(q).as_rotvec()
    for axis, angle in [ar.axis_angle_from_matrix(R), ar.axis_angle_from_quat(3.0 * q)]:
        assert np.all((angle >= 0) & (angle <= np.pi))
        assert_array_close(np.linalg.norm(axis, axis=-1), np.ones(len(q)), atol=1e-14)
        _same_rotvec(axis * angle[:, None], expected, atol=1e-13)
    theirs = pb.axis_angles_from_matrices(R)
    axis, angle = ar.axis_angle_from_matrix(R)
    assert_array_close(angle, theirs[:, 3], atol=1e-7)  # pytransform3d uses arccos(trace)
    theirs = pb.axis_angles_from_quaternions(q)
    axis, angle = ar.axis_angle_from_quat(q)
    assert_array_close(angle, theirs[:, 3], atol=1e-13)
    moving = angle > 1e-6
    _same_rotvec((axis * angle[:, None])[moving], (theirs[:, :3] * theirs[:, 3:])[moving],
                 atol=1e-8)
    _same_rotvec(ar.rotation_vector_from_matrix(R), expected, atol=1e-13)
    _same_rotvec(ar.rotation_vector_from_quat(q), expected, atol=1e-13)
    rotvec = ar.rotation_vector_from_quat(q)
    for m in range(0, len(q), 20):
        _same_rotvec(rotvec[m:m + 1], pr.compact_axis_angle_from_quaternion(q[m])[None],
                     atol=1e-12)


def test_axis_angle_near_zero_and_pi_is_accurate():
    """Angles of 1e-12 and pi - 1e-12 come back with their axis; identity gives the x-axis."""
    rng = np.random.default_rng(18)
    axis = _unit(rng, 500)
    for angle in [1e-12, 1e-8, np.pi - 1e-12, np.pi - 1e-8]:
        R = ar.matrix_from_axis_angle(axis, angle)
        axis_back, angle_back = ar.axis_angle_from_matrix(R)
        assert_array_close(angle_back, np.full(500, angle), rtol=1e-4 if angle < 1e-6 else 0,
                           atol=1e-15 if angle < 1e-6 else 1e-14)
        if angle > 1e-6:  # near zero the axis of R is only determined to ~1e-16 / angle
            assert_array_close(axis_back, axis, atol=1e-7)
        q = ar.quat_from_axis_angle(axis, angle)
        axis_back, angle_back = ar.axis_angle_from_quat(q)
        assert_array_close(axis_back, axis, atol=1e-12)
        assert_array_close(angle_back, np.full(500, angle), rtol=1e-12, atol=1e-15)
    axis, angle = ar.axis_angle_from_matrix(np.eye(3))
    assert_array_close(axis, np.array([1.0, 0.0, 0.0]), atol=0)
    assert angle == 0.0
    axis, angle = ar.axis_angle_from_quat(ar.QUAT_IDENTITY)
    assert_array_close(axis, np.array([1.0, 0.0, 0.0]), atol=0)


def test_matrix_and_quat_from_axis_angle_match_scipy_and_pytransform3d():
    """Rodrigues' matrix equals SciPy's from_rotvec and pytransform3d's; axes may be unnormalised."""
    rng = np.random.default_rng(19)
    axis = rng.normal(size=(N, 3))
    angle = rng.uniform(-7, 7, size=N)
    unit = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    expected = Rotation.from_rotvec(unit * angle[:, None])
    assert_rotation_close(ar.matrix_from_axis_angle(axis, angle), expected.as_matrix(), atol=1e-14)
    assert_rotation_close(ar.matrix_from_axis_angle(axis, angle),
                          pb.matrices_from_compact_axis_angles(unit * angle[:, None]), atol=1e-14)
    assert_quat_close(ar.quat_from_axis_angle(axis, angle),
                      expected.as_quat(scalar_first=True), atol=1e-14)
    assert_rotation_close(ar.matrix_from_rotation_vector(unit * angle[:, None]),
                          expected.as_matrix(), atol=1e-14)
    assert_quat_close(ar.quat_from_rotation_vector(unit * angle[:, None]),
                      expected.as_quat(scalar_first=True), atol=1e-14)
    for m in range(0, N, 20):
        assert_quat_close(ar.quat_from_rotation_vector(unit[m] * angle[m]),
                          pr.quaternion_from_compact_axis_angle(unit[m] * angle[m]), atol=1e-14)
        assert_quat_close(ar.quat_from_axis_angle(axis[m], angle[m]),
                          pr.quaternion_from_axis_angle(np.append(unit[m], angle[m])), atol=1e-14)
    # a negative angle about an axis is the positive angle about the negated axis (the sheet)
    assert_quat_close(ar.quat_from_axis_angle(axis, -angle), ar.quat_from_axis_angle(-axis, angle),
                      atol=1e-15)


def test_rotation_vector_round_trips_including_tiny_angles():
    """rotvec -> quat -> rotvec and rotvec -> matrix -> rotvec are identities for |rotvec| < pi."""
    rng = np.random.default_rng(20)
    rotvec = _unit(rng, N) * rng.uniform(0, np.pi - 1e-6, size=(N, 1))
    rotvec[:10] *= 1e-12
    assert_array_close(ar.rotation_vector_from_quat(ar.quat_from_rotation_vector(rotvec)), rotvec,
                       atol=1e-14, rtol=1e-12)
    assert_array_close(ar.rotation_vector_from_matrix(ar.matrix_from_rotation_vector(rotvec)),
                       rotvec, atol=1e-13, rtol=0)
    assert_array_close(ar.rotation_vector_from_quat(ar.QUAT_IDENTITY), np.zeros(3), atol=0)


# --------------------------------------------------------------------------
# quaternion algebra
# --------------------------------------------------------------------------

def test_quat_multiply_is_the_sheets_product():
    """[s1, v1][s2, v2] = [s1 s2 - v1.v2, s1 v2 + s2 v1 + v1 x v2]; i j = k, j i = -k."""
    rng = np.random.default_rng(21)
    q1, q2 = rng.normal(size=(2, 1000, 4))
    s1, v1, s2, v2 = q1[:, 0], q1[:, 1:], q2[:, 0], q2[:, 1:]
    expected = np.concatenate([(s1 * s2 - np.sum(v1 * v2, axis=1))[:, None],
                               s1[:, None] * v2 + s2[:, None] * v1 + np.cross(v1, v2)], axis=1)
    assert_array_close(ar.quat_multiply(q1, q2), expected, atol=1e-13)
    i, j, k = np.eye(4)[1:]
    assert_array_close(ar.quat_multiply(i, j), k, atol=0)
    assert_array_close(ar.quat_multiply(j, i), -k, atol=0)
    assert_array_close(ar.quat_multiply(i, i), -np.eye(4)[0], atol=0)


def test_quat_multiply_matches_matrix_product_scipy_and_pytransform3d():
    """matrix(q1 q2) = matrix(q1) matrix(q2); equals SciPy's r1*r2 and pytransform3d's product."""
    rng = np.random.default_rng(22)
    q1, q2 = _random_quats(rng), _random_quats(rng)
    prod = ar.quat_multiply(q1, q2)
    assert_rotation_close(ar.matrix_from_quat(prod),
                          ar.matrix_from_quat(q1) @ ar.matrix_from_quat(q2), atol=1e-14)
    assert_quat_close(prod, (_scipy(q1) * _scipy(q2)).as_quat(scalar_first=True), atol=1e-14)
    assert_array_close(prod, pb.batch_concatenate_quaternions(q1, q2), atol=1e-15)


def test_quat_multiply_is_associative_not_commutative():
    """q1 (q2 q3) = (q1 q2) q3, but q1 q2 != q2 q1 in general."""
    rng = np.random.default_rng(23)
    q1, q2, q3 = rng.normal(size=(3, 1000, 4))
    left = ar.quat_multiply(q1, ar.quat_multiply(q2, q3))
    right = ar.quat_multiply(ar.quat_multiply(q1, q2), q3)
    assert_array_close(left, right, atol=1e-12)
    commutator = ar.quat_multiply(q1, q2) - ar.quat_multiply(q2, q1)
    assert np.all(np.linalg.norm(commutator, axis=1) > 1e-6)


def test_conjugate_inverse_normalize():
    """q q^-1 = 1 for any non-zero q; q* = q^-1 for unit q; normalize gives unit norm."""
    rng = np.random.default_rng(24)
    q = rng.normal(size=(1000, 4)) * rng.uniform(1e-3, 1e3, size=(1000, 1))
    identity = np.broadcast_to(ar.QUAT_IDENTITY, q.shape)
    assert_array_close(ar.quat_multiply(q, ar.quat_inverse(q)), identity, atol=1e-12)
    assert_array_close(ar.quat_multiply(ar.quat_inverse(q), q), identity, atol=1e-12)
    unit = ar.quat_normalize(q)
    assert_array_close(np.linalg.norm(unit, axis=1), np.ones(1000), atol=1e-15)
    assert_array_close(ar.quat_conjugate(unit), ar.quat_inverse(unit), atol=1e-15)
    assert_array_close(ar.quat_conjugate(q), pb.batch_q_conj(q), atol=0)
    assert_array_close(ar.quat_normalize(q), q / np.linalg.norm(q, axis=1, keepdims=True),
                       atol=1e-15)
    assert not ar.QUAT_IDENTITY.flags.writeable


def test_quat_rotate_is_q_v_qinv_and_matches_scipy_and_pytransform3d():
    """quat_rotate(q, v) = vector part of q [0, v] q^-1 (scalar part 0) = R v = SciPy's apply."""
    rng = np.random.default_rng(25)
    q = _all_quats(rng)
    v = rng.normal(size=(len(q), 3))
    scaled = q * rng.uniform(0.1, 10, size=(len(q), 1))
    rotated = ar.quat_rotate(scaled, v)
    assert_array_close(rotated, _scipy(q).apply(v), atol=1e-13)
    assert_array_close(rotated, np.einsum("nij,nj->ni", ar.matrix_from_quat(q), v), atol=1e-13)
    pure = np.concatenate([np.zeros((len(q), 1)), v], axis=1)
    sandwich = ar.quat_multiply(ar.quat_multiply(scaled, pure), ar.quat_inverse(scaled))
    assert_array_close(sandwich[:, 0], np.zeros(len(q)), atol=1e-12)
    assert_array_close(rotated, sandwich[:, 1:], atol=1e-12)
    for m in range(0, len(q), 500):
        assert_array_close(rotated[m], pr.q_prod_vector(q[m], v[m]), atol=1e-13)
    # broadcasting: one rotation, many vectors, and lengths are kept
    many = ar.quat_rotate(q[0], v)
    assert_array_close(many, v @ ar.matrix_from_quat(q[0]).T, atol=1e-13)
    assert_array_close(np.linalg.norm(many, axis=1), np.linalg.norm(v, axis=1), atol=1e-13)


def test_quat_exp_log_round_trip_and_match_scipy():
    """exp(log q) = q for any non-zero q; log of unit q = (0, theta/2 axis) = (0, rotvec / 2)."""
    rng = np.random.default_rng(26)
    q = rng.normal(size=(N, 4)) * rng.uniform(0.1, 10, size=(N, 1))
    assert_array_close(ar.quat_exp(ar.quat_log(q)), q, atol=1e-12, rtol=1e-12)
    unit = _all_quats(rng)
    unit = unit * np.where(unit[:, :1] < 0, -1.0, 1.0)  # principal branch: w >= 0
    log = ar.quat_log(unit)
    assert_array_close(log[:, 0], np.zeros(len(unit)), atol=1e-15)
    _same_rotvec(2 * log[:, 1:], _scipy(unit).as_rotvec(), atol=1e-13)
    assert_quat_close(ar.quat_exp(0.5 * _scipy(unit).as_rotvec()), unit, atol=1e-14)
    rotvec = _scipy(unit).as_rotvec()
    for m in range(0, len(unit), 20):  # pytransform3d's exponential map, item by item
        assert_quat_close(ar.quat_exp(0.5 * rotvec[m]),
                          pr.quaternion_from_compact_axis_angle(rotvec[m]), atol=1e-14)
    # pure vectors (..., 3) and pure quaternions (..., 4) give the same exponential
    v = rng.normal(size=(100, 3))
    assert_array_close(ar.quat_exp(v), ar.quat_exp(np.concatenate([np.zeros((100, 1)), v], 1)),
                       atol=1e-15)
    # tiny vectors: exp(v) ~ (1, v)
    tiny = 1e-12 * v
    assert_array_close(ar.quat_exp(tiny), np.concatenate([np.ones((100, 1)), tiny], 1), atol=1e-22,
                       rtol=1e-12)
    assert_array_close(ar.quat_exp(ar.quat_log([-2.0, 0.0, 0.0, 0.0])),
                       np.array([-2.0, 0.0, 0.0, 0.0]), atol=1e-15)


def test_one_quaternion_log_behind_every_rotation_vector():
    """2 quat_log, rotation_vector_from_quat, axis * angle and the matrix version all equal SciPy's as_rotvec."""
    rng = np.random.default_rng(41)
    unit = _all_quats(rng)
    scale = rng.uniform(0.1, 10, size=(len(unit), 1)) * rng.choice([-1.0, 1.0], size=(len(unit), 1))
    q = unit * scale                                   # any norm, either sign of the double cover
    expected = _scipy(unit).as_rotvec()
    canonical = np.where(q[:, :1] < 0, -q, q)
    _same_rotvec(2 * ar.quat_log(canonical)[:, 1:], expected, atol=1e-13)
    _same_rotvec(ar.rotation_vector_from_quat(q), expected, atol=1e-13)
    axis, angle = ar.axis_angle_from_quat(q)
    _same_rotvec(axis * angle[:, None], expected, atol=1e-13)
    _same_rotvec(ar.rotation_vector_from_matrix(ar.matrix_from_quat(unit)), expected, atol=1e-12)
    tiny = 1e-200 * _unit(rng, 50)                     # relative accuracy far below any threshold
    assert_array_close(ar.rotation_vector_from_quat(ar.quat_from_rotation_vector(tiny)), tiny,
                       atol=0, rtol=1e-14)


def test_fast_kernels_match_the_readable_formulas():
    """Above _kernels.BLOCK items the blocked kernels run; they equal the readable formulas run in small chunks."""
    from animlib.rotations import _kernels

    rng = np.random.default_rng(42)
    n = 2 * _kernels.BLOCK + 123
    q0, q1 = _random_quats(rng, n) * 3.0, _random_quats(rng, n)
    q1[:50] = -q0[:50] / 3.0                           # antipodal rows for slerp without shortest path
    q1[50:100] = q0[50:100] * (1 + 1e-9)               # tiny angles
    v, t = rng.normal(size=(n, 3)), rng.uniform(-0.2, 1.2, size=n)
    angles = rng.uniform(-np.pi, np.pi, size=(n, 3))
    R = ar.matrix_from_quat(q1)
    cases = [(ar.quat_multiply, (q0, q1)), (ar.quat_rotate, (q0, v)), (ar.matrix_from_quat, (q0,)),
             (ar.quat_from_matrix, (R,)), (ar.slerp, (q0, q1, t)),
             (lambda a, b, u: ar.slerp(a, b, u, shortest_path=False), (q0, q1, t)),
             (lambda a: ar.matrix_from_fixed_angles(a, "zxz"), (angles,)),
             (lambda a: ar.matrix_from_euler_angles(a, "yxz"), (angles,))]
    assert _kernels.is_large((n,)) and not _kernels.is_large((1000,))
    for function, args in cases:
        whole = function(*args)
        pieces = np.concatenate([function(*(a[s:s + 1000] for a in args)) for s in range(0, n, 1000)])
        assert_array_close(whole, pieces, atol=1e-14, rtol=0)  # rounding only
    errors = _kernels.rotation_errors(R)
    gram = np.swapaxes(R, -1, -2) @ R
    assert_array_close(errors[:, 0], np.max(np.abs(gram - np.eye(3)), axis=(1, 2)), atol=1e-15)
    assert_array_close(errors[:, 1], np.linalg.det(R), atol=1e-15)


# --------------------------------------------------------------------------
# interpolation
# --------------------------------------------------------------------------

def _scipy_slerp(q0, q1, t):
    r0, r1 = _scipy(q0), _scipy(q1)
    return (r0 * Rotation.from_rotvec(t[:, None] * (r0.inv() * r1).as_rotvec())).as_quat(
        scalar_first=True)


def test_slerp_matches_scipy_and_pytransform3d():
    """slerp (shortest path) equals SciPy's geodesic r0 (r0^-1 r1)^t and pytransform3d's slerp."""
    rng = np.random.default_rng(27)
    q0, q1 = _random_quats(rng), _random_quats(rng)
    t = rng.uniform(0, 1, size=N)
    result = ar.slerp(q0, q1 * 2.5, t)
    assert_quat_close(result, _scipy_slerp(q0, q1, t), atol=1e-13)
    grid = np.linspace(0, 1, 11)
    for m in range(0, N, 500):
        theirs = pb.quaternion_slerp_batch(q0[m], q1[m], grid, shortest_path=True)
        assert_array_close(ar.slerp(q0[m], q1[m], grid), theirs, atol=1e-13)


def test_slerp_laws_endpoints_constant_speed_and_shortest_path():
    """Ends at q0 and q1; the angle from q0 grows linearly in t; the short arc is taken."""
    rng = np.random.default_rng(28)
    q0, q1 = _random_quats(rng, 1000), _random_quats(rng, 1000)
    assert_array_close(ar.slerp(q0, q1, 0.0), q0, atol=1e-15)
    dots = np.sum(q0 * q1, axis=1)
    assert_quat_close(ar.slerp(q0, q1, 1.0), q1, atol=1e-14)
    total = ar.rotation_angle(q0, q1)
    for t in [0.1, 0.37, 0.5, 0.9]:
        q = ar.slerp(q0, q1, t)
        assert_array_close(np.linalg.norm(q, axis=1), np.ones(1000), atol=1e-15)
        assert_array_close(ar.rotation_angle(q0, q), t * total, atol=1e-12)
    # without shortest_path the path goes the long way when q0 . q1 < 0 (4D angle = arccos(dot))
    long = ar.slerp(q0, q1, 1.0, shortest_path=False)
    assert_array_close(long, q1, atol=1e-14)
    half = ar.slerp(q0, q1, 0.5, shortest_path=False)
    assert_array_close(np.sum(half * q0, axis=1), np.cos(np.arccos(np.clip(dots, -1, 1)) / 2),
                       atol=1e-12)


def test_slerp_small_angle_fallback_and_antipodal_inputs():
    """Tiny angles (1e-12) give finite unit results near lerp; q1 = -q0 without shortest path too."""
    rng = np.random.default_rng(29)
    q0 = _random_quats(rng, 500)
    delta = ar.quat_from_axis_angle(_unit(rng, 500), 1e-12)
    q1 = ar.quat_multiply(q0, delta)
    t = rng.uniform(0, 1, 500)
    q = ar.slerp(q0, q1, t)
    assert np.all(np.isfinite(q))
    assert_array_close(q, ar.nlerp(q0, q1, t), atol=1e-15)
    assert_array_close(ar.slerp(q0, q0, t), q0, atol=1e-15)
    anti = ar.slerp(q0, -q0, t, shortest_path=False)
    assert np.all(np.isfinite(anti))
    assert_array_close(np.linalg.norm(anti, axis=1), np.ones(500), atol=1e-15)
    assert_array_close(np.sum(anti * q0, axis=1), np.cos(np.pi * t), atol=1e-12)
    assert_array_close(ar.slerp(q0, -q0, t), q0, atol=1e-15)


def test_slerp_broadcasts_t_over_batches():
    """t of shape (5, 1) against pairs (N, 4) gives (5, N, 4), equal to a loop over t."""
    rng = np.random.default_rng(30)
    q0, q1 = _random_quats(rng, 7), _random_quats(rng, 7)
    t = rng.uniform(0, 1, size=(5, 1))
    result = ar.slerp(q0, q1, t)
    assert result.shape == (5, 7, 4)
    for m in range(5):
        assert_array_close(result[m], ar.slerp(q0, q1, np.full(7, t[m, 0])), atol=0)
    assert ar.slerp(q0[0], q1[0], 0.3).shape == (4,)


def test_lerp_and_nlerp_compared_with_slerp():
    """lerp's midpoint has norm cos(theta/2); nlerp stays on slerp's great arc with unit norm."""
    rng = np.random.default_rng(31)
    q0, q1 = _random_quats(rng, 1000), _random_quats(rng, 1000)
    q1 = np.where(np.sum(q0 * q1, axis=1, keepdims=True) < 0, -q1, q1)
    theta = np.arccos(np.clip(np.sum(q0 * q1, axis=1), -1, 1))
    assert_array_close(np.linalg.norm(ar.lerp(q0, q1, 0.5), axis=1), np.cos(theta / 2), atol=1e-12)
    assert_array_close(ar.nlerp(q0, q1, 0.5), ar.slerp(q0, q1, 0.5), atol=1e-14)
    n = ar.nlerp(q0, q1, 0.2)
    assert_array_close(np.linalg.norm(n, axis=1), np.ones(1000), atol=1e-15)
    # nlerp(0.2) lies between q0 and slerp(0.5) on the same arc: in span{q0, q1}
    basis = np.stack([q0, q1], axis=-1)
    coef = np.linalg.lstsq(basis[0], n[0], rcond=None)[0]
    assert_array_close(basis[0] @ coef, n[0], atol=1e-14)
    # but nlerp does not move at constant speed: its angle at t = 0.2 differs from slerp's
    far = theta > 0.5
    assert np.all(np.abs(ar.rotation_angle(q0, n)[far] - 0.2 * 2 * theta[far]) > 1e-4)


def test_rotation_angle_matches_scipy_magnitude():
    """rotation_angle(q0, q1) = |rotvec of r0^-1 r1| in [0, pi], blind to the sign of q1."""
    rng = np.random.default_rng(32)
    q1 = _all_quats(rng)
    q0 = _random_quats(rng, len(q1))
    expected = np.linalg.norm((_scipy(q0).inv() * _scipy(q1)).as_rotvec(), axis=1)
    assert_array_close(ar.rotation_angle(q0, q1), expected, atol=1e-13)
    assert_array_close(ar.rotation_angle(q0, -q1), expected, atol=1e-13)


def test_the_package_is_the_union_of_its_parts():
    """Each public name is defined in exactly one documented submodule, and the package re-exports exactly those."""
    assert_package_is_union_of_its_parts(ar, "chapter 3")


def test_no_public_aliases():
    """Each public name of animlib.rotations is its own function (quat_angle_between is gone)."""
    functions = [getattr(ar, name) for name in ar.__all__ if callable(getattr(ar, name))]
    assert len({id(f) for f in functions}) == len(functions)
    assert all(f.__name__ in ar.__all__ for f in functions)
    assert not hasattr(ar, "quat_angle_between")


# --------------------------------------------------------------------------
# beyond the sheet: spline and mean
# --------------------------------------------------------------------------

def _body_rate(keys, times, t, h=1e-6):
    """Body angular velocity 2 log(q(t)^-1 q(t + h)) / h by a one-sided finite difference."""
    qa = ar.quat_spline(keys, times, t)
    qb = ar.quat_spline(keys, times, t + h)
    return 2 * ar.quat_log(ar.quat_multiply(ar.quat_inverse(qa), qb))[..., 1:] / h


def test_quat_spline_interpolates_keys_and_is_c1():
    """The spline passes through the keys and its angular velocity is continuous at them."""
    rng = np.random.default_rng(33)
    keys = _random_quats(rng, 8)
    times = np.cumsum(rng.uniform(0.3, 2.0, size=8))
    at_keys = ar.quat_spline(keys, times, times)
    assert_quat_close(at_keys, keys, atol=1e-14)
    h = 1e-6
    for i in range(1, 7):
        left = _body_rate(keys, times, times[i] - h, h)
        right = _body_rate(keys, times, times[i], h)
        assert np.linalg.norm(left - right) < 1e-4 * (1 + np.linalg.norm(right))
    dense = ar.quat_spline(keys, times, np.linspace(times[0], times[-1], 1001))
    assert_array_close(np.linalg.norm(dense, axis=1), np.ones(1001), atol=1e-14)
    # continuity of the orientation itself: neighbouring samples are close
    assert np.max(ar.rotation_angle(dense[:-1], dense[1:])) < 0.1


def test_quat_spline_c1_fails_for_plain_slerp_keys():
    """Piecewise slerp (the sheet's method) has a kink at the keys; the spline removes it."""
    rng = np.random.default_rng(34)
    keys = _random_quats(rng, 3)
    keys[1:] *= np.sign(np.sum(keys[1:] * keys[:-1], axis=1))[:, None]
    times = np.array([0.0, 1.0, 2.5])
    h = 1e-6
    left = 2 * ar.quat_log(ar.quat_multiply(ar.quat_inverse(keys[0]), keys[1]))[1:] / 1.0
    right = 2 * ar.quat_log(ar.quat_multiply(ar.quat_inverse(keys[1]), keys[2]))[1:] / 1.5
    assert np.linalg.norm(left - right) > 1e-2
    spline_left = _body_rate(keys, times, 1.0 - h, h)
    spline_right = _body_rate(keys, times, 1.0, h)
    assert np.linalg.norm(spline_left - spline_right) < 1e-4


def test_quat_spline_with_two_keys_is_slerp():
    """With two keyframes squad reduces to slerp over the rescaled time."""
    rng = np.random.default_rng(35)
    keys = _random_quats(rng, 2)
    t = rng.uniform(2.0, 5.0, size=50)
    expected = ar.slerp(keys[0], keys[1], (t - 2.0) / 3.0)
    assert_quat_close(ar.quat_spline(keys, [2.0, 5.0], t), expected, atol=1e-14)


def test_quat_mean_matches_scipy():
    """Markley's mean equals SciPy's Rotation.mean, weighted and unweighted, sign-blind."""
    rng = np.random.default_rng(36)
    q = _random_quats(rng, 200)
    signs = np.where(rng.uniform(size=(200, 1)) < 0.5, -1.0, 1.0)
    weights = rng.uniform(0, 1, size=200)
    for w in [None, weights]:
        expected = _scipy(q).mean(weights=w).as_quat(scalar_first=True)
        assert_quat_close(ar.quat_mean(q * signs, w), expected, atol=1e-12)
    # a batch of sets equals a loop over sets
    sets = _random_quats(rng, 60).reshape(3, 20, 4)
    batch = ar.quat_mean(sets)
    for m in range(3):
        assert_quat_close(batch[m], ar.quat_mean(sets[m]), atol=1e-14)
    # the mean of a rotation and itself is that rotation; of two about one axis, the half angle
    assert_quat_close(ar.quat_mean(np.stack([q[0], -q[0]])), q[0], atol=1e-14)
    pair = ar.quat_from_axis_angle([0.0, 0.0, 1.0], np.array([0.2, 1.0]))
    assert_quat_close(ar.quat_mean(pair), ar.quat_from_axis_angle([0.0, 0.0, 1.0], 0.6), atol=1e-14)


# --------------------------------------------------------------------------
# shapes and bad inputs
# --------------------------------------------------------------------------

def test_every_conversion_broadcasts_and_single_input_gives_single_output():
    """(4,) -> (3, 3), (2, 5, 4) -> (2, 5, 3, 3), and a batch equals a loop over its items."""
    rng = np.random.default_rng(37)
    q = _random_quats(rng, 10).reshape(2, 5, 4)
    R = ar.matrix_from_quat(q)
    assert R.shape == (2, 5, 3, 3)
    assert ar.matrix_from_quat(q[0, 0]).shape == (3, 3)
    angles = rng.uniform(-1, 1, size=(2, 5, 3))
    cases = [
        (ar.quat_from_matrix, (R,), (2, 5, 4)),
        (ar.fixed_angles_from_matrix, (R, "zyz"), (2, 5, 3)),
        (ar.euler_angles_from_matrix, (R, "yzx"), (2, 5, 3)),
        (ar.matrix_from_euler_angles, (angles, "xzx"), (2, 5, 3, 3)),
        (ar.matrix_from_fixed_angles, (angles, "zxy"), (2, 5, 3, 3)),
        (ar.quat_from_euler_angles, (angles, "xyz"), (2, 5, 4)),
        (ar.rotation_vector_from_matrix, (R,), (2, 5, 3)),
        (ar.rotation_vector_from_quat, (q,), (2, 5, 3)),
        (ar.quat_from_rotation_vector, (angles,), (2, 5, 4)),
        (ar.matrix_from_rotation_vector, (angles,), (2, 5, 3, 3)),
        (ar.quat_log, (q,), (2, 5, 4)),
        (ar.quat_exp, (angles,), (2, 5, 4)),
        (ar.gimbal_lock_distance, (angles,), (2, 5)),
        (ar.locked_combination, (angles,), (2, 5)),
    ]
    for func, args, shape in cases:
        batch = func(*args)
        assert batch.shape == shape, func.__name__
        single = func(*(a[1, 3] if isinstance(a, np.ndarray) else a for a in args))
        assert_array_close(single, batch[1, 3], atol=1e-15, err_msg=func.__name__)
    assert ar.quat_multiply(q[:, :1], q[0]).shape == (2, 5, 4)
    assert ar.quat_rotate(q[0, 0], rng.normal(size=(7, 3))).shape == (7, 3)
    assert ar.quat_rotate(q[:, :, None], rng.normal(size=(6, 3))).shape == (2, 5, 6, 3)
    axis, angle = ar.axis_angle_from_matrix(R)
    assert axis.shape == (2, 5, 3) and angle.shape == (2, 5)
    assert ar.matrix_from_axis_angle(rng.normal(size=3), np.linspace(0, 1, 4)).shape == (4, 3, 3)


BAD_INPUTS = [
    (ar.matrix_from_quat, (np.zeros(3),), ValueError, r"Expected `q` to have shape \(\.\.\., 4\), got \(3,\)"),
    (ar.matrix_from_quat, (np.zeros(4),), ValueError, r"`q` to have non-zero norm.*zero quaternion"),
    (ar.matrix_from_quat, ([1.0, np.nan, 0.0, 0.0],), ValueError, r"Expected `q` to be finite"),
    (ar.matrix_from_quat, ([1.0, np.inf, 0.0, 0.0],), ValueError, r"Expected `q` to be finite"),
    (ar.matrix_from_quat, ("wxyz",), TypeError, r"Expected `q` to be a numeric array"),
    (ar.quat_normalize, (np.zeros((2, 4)),), ValueError, r"non-zero norm.*batch index \(0,\)"),
    (ar.quat_multiply, (np.ones(4), np.ones(3)), ValueError, r"Expected `q2` to have shape"),
    (ar.quat_multiply, (np.zeros(4), np.ones(4)), ValueError, r"`q1` to have non-zero norm"),
    (ar.quat_rotate, (np.zeros((3, 4)), np.ones(3)), ValueError, r"`q` to have non-zero norm.*batch index \(0,\)"),
    (ar.matrix_from_quat, (np.ones((5000, 4)) * (np.arange(5000) != 4321)[:, None],), ValueError, r"zero quaternion at batch index \(4321,\)"),
    (ar.quat_rotate, (np.ones(4), np.ones(4)), ValueError, r"Expected `v` to have shape \(\.\.\., 3\)"),
    (ar.quat_rotate, (np.ones(4), [np.nan, 0, 0]), ValueError, r"Expected `v` to be finite"),
    (ar.quat_from_matrix, (2 * np.eye(3),), ValueError, r"Expected `R` to be rotation matrices"),
    (ar.quat_from_matrix, (np.diag([1.0, 1.0, -1.0]),), ValueError, r"det = -1"),
    (ar.quat_from_matrix, (np.eye(4),), ValueError, r"Expected `R` to have shape \(\.\.\., 3, 3\)"),
    (ar.euler_angles_from_matrix, (np.eye(3), "xxz"), ValueError, r"Expected `order` to be one of"),
    (ar.matrix_from_euler_angles, ([0.0, 0.0, 0.0], "XYZ"), ValueError, r"`order`.*got 'XYZ'"),
    (ar.matrix_from_fixed_angles, ([0.0, 0.0, 0.0], 3), TypeError, r"Expected `order` to be a string"),
    (ar.matrix_from_fixed_angles, ([0.0, 0.0],), ValueError, r"Expected `angles` to have shape \(\.\.\., 3\)"),
    (ar.matrix_from_fixed_angles, ([0.0, np.nan, 0.0],), ValueError, r"Expected `angles` to be finite"),
    (ar.fixed_angles_from_matrix, (np.eye(3) * [1, 1, 1.1],), ValueError, r"rotation matrices"),
    (ar.gimbal_lock_distance, ([0.0, 0.0, 0.0], "xyz", "body"), ValueError, r"`kind` to be 'euler' or 'fixed'"),
    (ar.locked_combination, ([0.0, 0.0, 0.0], "xyy"), ValueError, r"Expected `order`"),
    (ar.quat_from_axis_angle, (np.zeros(3), 1.0), ValueError, r"Expected `axis` to be non-zero"),
    (ar.matrix_from_axis_angle, (np.ones(2), 1.0), ValueError, r"Expected `axis` to have shape"),
    (ar.matrix_from_axis_angle, (np.ones(3), np.inf), ValueError, r"Expected `angle` to be finite"),
    (ar.matrix_from_rotation_vector, (np.ones(4),), ValueError, r"Expected `rotvec` to have shape"),
    (ar.axis_angle_from_matrix, (np.zeros((3, 3)),), ValueError, r"rotation matrices"),
    (ar.axis_angle_from_quat, (np.zeros(4),), ValueError, r"zero quaternion"),
    (ar.rotation_vector_from_quat, (np.ones(5),), ValueError, r"`q` to have shape \(\.\.\., 4\)"),
    (ar.quat_exp, (np.ones(2),), ValueError, r"Expected `v` to have shape \(\.\.\., 3\) or \(\.\.\., 4\)"),
    (ar.quat_log, (np.zeros(4),), ValueError, r"zero quaternion"),
    (ar.slerp, (np.ones(4), np.zeros(4), 0.5), ValueError, r"`q1` to have non-zero norm"),
    (ar.slerp, (np.ones(4), np.ones(4), np.nan), ValueError, r"Expected `t` to be finite"),
    (ar.slerp, (np.ones(3), np.ones(4), 0.5), ValueError, r"Expected `q0` to have shape"),
    (ar.nlerp, (np.ones(4), np.ones(4), [np.inf]), ValueError, r"Expected `t` to be finite"),
    (ar.compose_rotations, (), ValueError, r"at least one rotation matrix"),
    (ar.compose_rotations, (np.eye(3), 2 * np.eye(3)), ValueError, r"`matrices\[1\]`"),
    (ar.quat_spline, (np.ones((1, 4)), [0.0], 0.0), ValueError, r"`keyframes` to have shape \(n, 4\) with n >= 2"),
    (ar.quat_spline, (np.ones((3, 4)), [0.0, 1.0], 0.5), ValueError, r"Expected `times` to have shape \(3,\)"),
    (ar.quat_spline, (np.ones((3, 4)), [0.0, 1.0, 1.0], 0.5), ValueError, r"strictly increasing"),
    (ar.quat_spline, (np.ones((3, 4)), [0.0, 1.0, 2.0], 2.5), ValueError, r"`t_query` in \[0, 2\]"),
    (ar.quat_mean, (np.ones(4),), ValueError, r"`quats` to have shape \(\.\.\., n, 4\)"),
    (ar.quat_mean, (np.ones((3, 4)), [1.0, -1.0, 1.0]), ValueError, r"`weights` to be non-negative"),
    (ar.quat_mean, (np.ones((3, 4)), [1.0, 1.0]), ValueError, r"`weights` to have shape \(3,\)"),
    (ar.check_quat, (np.ones((2, 2)),), ValueError, r"`q` to have shape \(\.\.\., 4\), got \(2, 2\)"),
]


@pytest.mark.parametrize("func, args, error, match", BAD_INPUTS,
                         ids=[f"{case[0].__name__}-{n}" for n, case in enumerate(BAD_INPUTS)])
def test_bad_inputs_raise_clear_errors(func, args, error, match):
    """Wrong shapes, non-finite values, zero quaternions, non-rotations raise named errors."""
    with pytest.raises(error, match=match):
        func(*args)
