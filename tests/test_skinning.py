"""animlib.skinning against libigl, pytransform3d and the laws of skinning.

LBS is checked against libigl's ``lbs_matrix`` and the sheet's sum over bones
written per vertex; DQS against a per-vertex blend of pytransform3d's dual
quaternions; both against the candy-wrapper law (radius |cos(θ/2)| under LBS, 1
under DQS); automatic weights for partition of unity, non-negativity and their
handle conditions.
"""

import igl
import numpy as np
import pytest
import pytransform3d.rotations as pr
import pytransform3d.transformations as pt
import scipy.sparse as sp
from scipy.spatial.transform import Rotation

from animlib import skinning as sk
from animlib.testing import assert_array_close


def _rigid(rng, n):
    """n random rigid 4x4 transforms."""
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix()
    T[:, :3, 3] = rng.normal(size=(n, 3))
    return T


def _weights(rng, n_vertices, n_bones, k=4):
    """Dense random weights with k influences a vertex, rows summing to 1."""
    W = np.zeros((n_vertices, n_bones))
    for v in range(n_vertices):  # test data only
        bones = rng.choice(n_bones, k, replace=False)
        W[v, bones] = rng.uniform(0.05, 1.0, k)
    return W / W.sum(axis=1, keepdims=True)


def _twist(theta, centre=(0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0)):
    """A rotation by theta about the line through centre along axis, as 4x4."""
    R = Rotation.from_rotvec(np.asarray(axis) * theta).as_matrix()
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(centre) - R @ centre
    return T


# --------------------------------------------------------------------------
# linear blend skinning
# --------------------------------------------------------------------------

def test_lbs_matches_libigl_lbs_matrix_dense_and_sparse():
    """LBS with dense and CSR weights equals igl.lbs_matrix(V, W) @ stacked transforms."""
    rng = np.random.default_rng(0)
    V = rng.normal(size=(500, 3))
    W = _weights(rng, 500, 12)
    T = _rigid(rng, 12)
    T[:, :3, :3] *= rng.uniform(0.5, 2.0, size=(12, 1, 1))  # LBS takes any affine bone matrix
    stacked = T[:, :3, :].transpose(0, 2, 1).reshape(-1, 3)
    expected = igl.lbs_matrix(V, W) @ stacked
    assert_array_close(sk.linear_blend_skinning(V, W, T), expected, atol=1e-12)
    assert_array_close(sk.linear_blend_skinning(V, sp.csr_matrix(W), T), expected, atol=1e-12)
    assert_array_close(sk.linear_blend_skinning(V, sp.coo_matrix(W), T), expected, atol=1e-12)


def test_lbs_is_the_sheets_sum_over_bones():
    """u = sum_i w_i B_i M_i^-1 P, written per vertex and per bone, for a batch of frames."""
    rng = np.random.default_rng(1)
    V = rng.normal(size=(40, 3))
    W = _weights(rng, 40, 5, k=3)
    T = np.stack([_rigid(rng, 5) for _ in range(3)])  # (3 frames, 5 bones)
    out = sk.linear_blend_skinning(V, W, T)
    assert out.shape == (3, 40, 3)
    for n in range(3):
        for v in range(40):
            P = np.append(V[v], 1.0)
            u = sum(W[v, i] * (T[n, i] @ P) for i in range(5))
            assert_array_close(out[n, v], u[:3], atol=1e-12)


def test_lbs_matrix_path_equals_libigl_and_direct_lbs():
    """build_lbs_matrix equals igl.lbs_matrix; skin_with_lbs_matrix equals linear_blend_skinning."""
    rng = np.random.default_rng(2)
    V = rng.normal(size=(300, 3))
    W = sk.limit_influences(rng.uniform(size=(300, 8)), k=4)
    M = sk.build_lbs_matrix(V, W)
    assert_array_close(M.toarray(), igl.lbs_matrix(V, W.toarray()), atol=1e-14)
    T = np.stack([_rigid(rng, 8) for _ in range(4)]).reshape(2, 2, 8, 4, 4)
    assert_array_close(sk.skin_with_lbs_matrix(M, T), sk.linear_blend_skinning(V, W, T),
                       atol=1e-12)
    assert_array_close(sk.skin_with_lbs_matrix(igl.lbs_matrix(V, W.toarray()), T[0, 0]),
                       sk.linear_blend_skinning(V, W, T[0, 0]), atol=1e-12)


def test_rigid_binding_moves_the_skin_rigidly():
    """When every bone has the same transform, LBS and DQS apply exactly that transform."""
    rng = np.random.default_rng(3)
    V = rng.normal(size=(200, 3))
    W = _weights(rng, 200, 6)
    T = np.repeat(_rigid(rng, 1), 6, axis=0)
    expected = V @ T[0, :3, :3].T + T[0, :3, 3]
    assert_array_close(sk.linear_blend_skinning(V, W, T), expected, atol=1e-12)
    assert_array_close(sk.dual_quaternion_skinning(V, W, T), expected, atol=1e-12)


def test_identity_transforms_give_the_rest_pose():
    """The rest pose (B_i = M_i, so B_i M_i^-1 = I) reproduces the rest vertices."""
    rng = np.random.default_rng(4)
    V = rng.normal(size=(50, 3))
    W = _weights(rng, 50, 4, k=2)
    T = np.tile(np.eye(4), (4, 1, 1))
    assert_array_close(sk.linear_blend_skinning(V, W, T), V, atol=1e-15)
    assert_array_close(sk.dual_quaternion_skinning(V, W, T), V, atol=1e-15)


def test_lbs_normals_are_the_inverse_transpose_of_the_blended_matrix():
    """Skinned normals equal normalise(A^-T n) with A the blended 3x3, for affine bones."""
    rng = np.random.default_rng(5)
    V = rng.normal(size=(100, 3))
    N = rng.normal(size=(100, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    W = _weights(rng, 100, 4, k=2)
    T = _rigid(rng, 4)
    T[:, :3, :3] *= rng.uniform(0.5, 2.0, size=(4, 1, 1))
    _, normals = sk.linear_blend_skinning(V, W, T, rest_normals=N)
    A = np.einsum("vb,bij->vij", W, T[:, :3, :3])
    expected = np.einsum("vji,vj->vi", np.linalg.inv(A), N)
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    assert_array_close(normals, expected, atol=1e-10)


def test_normals_stay_perpendicular_to_skinned_tangents_under_rigid_bones():
    """A single bone's rigid motion rotates normals like the surface (LBS and DQS)."""
    rng = np.random.default_rng(6)
    V = rng.normal(size=(30, 3))
    N = rng.normal(size=(30, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    T = _rigid(rng, 1)
    W = np.ones((30, 1))
    for skin in (sk.linear_blend_skinning, sk.dual_quaternion_skinning):
        _, normals = skin(V, W, T, rest_normals=N)
        assert_array_close(normals, N @ T[0, :3, :3].T, atol=1e-12)


def test_limit_influences_keeps_the_k_largest_renormalised():
    """limit_influences keeps k non-zeros per row, the largest, and the rows sum to 1."""
    rng = np.random.default_rng(7)
    raw = rng.uniform(size=(200, 10))
    W = sk.limit_influences(raw, k=4)
    assert sp.isspmatrix_csr(W) and W.shape == (200, 10)
    assert np.all(np.diff(W.indptr) == 4)
    assert_array_close(np.asarray(W.sum(axis=1)).ravel(), np.ones(200), atol=1e-14)
    dense = W.toarray()
    fourth = np.sort(raw, axis=1)[:, -4]
    assert np.all((dense > 0) == (raw >= fourth[:, None]))
    kept = np.where(dense > 0, raw, 0.0)
    assert_array_close(dense, kept / kept.sum(axis=1, keepdims=True), atol=1e-14)


# --------------------------------------------------------------------------
# dual quaternions
# --------------------------------------------------------------------------

def test_dual_quat_round_trip_and_pytransform3d():
    """dual_quat_from_transform equals pytransform3d's (up to sign) and inverts exactly."""
    rng = np.random.default_rng(8)
    T = _rigid(rng, 200)
    dq = sk.dual_quat_from_transform(T)
    theirs = np.array([pt.dual_quaternion_from_transform(t) for t in T])
    sign = np.sign(np.sum(dq[:, :4] * theirs[:, :4], axis=1))[:, None]
    assert_array_close(dq, sign * theirs, atol=1e-12)
    assert_array_close(sk.transform_from_dual_quat(dq), T, atol=1e-12)
    assert_array_close(sk.transform_from_dual_quat(-dq), T, atol=1e-12)  # double cover


def test_dqs_equals_a_per_vertex_blend_of_pytransform3d_dual_quaternions():
    """DQS equals Kavan's algorithm written per vertex with pytransform3d's dual quaternions."""
    rng = np.random.default_rng(9)
    V = rng.normal(size=(60, 3))
    W = _weights(rng, 60, 6, k=3)
    T = _rigid(rng, 6)
    out = sk.dual_quaternion_skinning(V, sp.csr_matrix(W), T)
    assert_array_close(sk.dual_quaternion_skinning(V, W, T), out, atol=1e-12)
    dqs = [pt.dual_quaternion_from_transform(t) for t in T]
    for v in range(60):
        pivot = dqs[int(np.argmax(W[v]))]
        blend = np.zeros(8)
        for i in np.flatnonzero(W[v]):
            sign = 1.0 if np.dot(dqs[i][:4], pivot[:4]) >= 0 else -1.0
            blend += W[v, i] * sign * dqs[i]
        real, dual = blend[:4] / np.linalg.norm(blend[:4]), blend[4:] / np.linalg.norm(blend[:4])
        translation = 2 * pr.concatenate_quaternions(dual, pr.q_conj(real))[1:]
        expected = pr.matrix_from_quaternion(real) @ V[v] + translation
        assert_array_close(out[v], expected, atol=1e-12)


def test_dqs_blends_along_the_short_arc():
    """Antipodality: +170° and -170° about z blend to 180° (the short arc), not to 0°."""
    T = np.stack([_twist(np.radians(170.0)), _twist(np.radians(-170.0))])
    P = np.array([[1.0, 0.0, 0.3], [0.0, 2.0, -1.0]])
    for W in (np.full((2, 2), 0.5), sp.csr_matrix(np.full((2, 2), 0.5))):
        out = sk.dual_quaternion_skinning(P, W, T)
        assert_array_close(out, P * [-1.0, -1.0, 1.0], atol=1e-12)
    # unequal weights: the normalised blend of (cos 85°, sin 85° z) and the flipped
    # -(cos 85°, -sin 85° z), a rotation between 170° and 180° on the short arc
    W = np.array([[0.75, 0.25]])
    out = sk.dual_quaternion_skinning(P[:1], W, T)
    angle = np.arctan2(out[0, 1], out[0, 0]) % (2 * np.pi)
    c, s = np.cos(np.radians(85.0)), np.sin(np.radians(85.0))
    assert_array_close(angle, 2 * np.arctan2(s, 0.5 * c), atol=1e-12)
    assert np.radians(170.0) < angle < np.pi


def test_dqs_batch_equals_loop_over_frames():
    """DQS (and LBS) over (2, 3) frames equal the per-frame calls."""
    rng = np.random.default_rng(11)
    V = rng.normal(size=(80, 3))
    W = sk.limit_influences(rng.uniform(size=(80, 7)), k=4)
    T = np.stack([_rigid(rng, 7) for _ in range(6)]).reshape(2, 3, 7, 4, 4)
    for skin in (sk.dual_quaternion_skinning, sk.linear_blend_skinning):
        out = skin(V, W, T)
        assert out.shape == (2, 3, 80, 3)
        for a in range(2):
            for b in range(3):
                assert_array_close(out[a, b], skin(V, W, T[a, b]), atol=1e-12)


def test_varying_influence_counts_and_block_boundaries():
    """1 to 4 influences a vertex, 20,000 vertices (several blocks): CSR equals dense, LBS equals libigl."""
    rng = np.random.default_rng(16)
    n = 20_000
    V = rng.normal(size=(n, 3))
    raw = rng.uniform(size=(n, 6)) * (rng.uniform(size=(n, 6)) < 0.5)
    raw[np.arange(n), rng.integers(0, 6, n)] += 1.0              # no empty row
    W = sp.csr_matrix(raw / raw.sum(axis=1, keepdims=True))
    assert len(set(np.diff(W.indptr))) > 2
    T = _rigid(rng, 6)
    stacked = T[:, :3, :].transpose(0, 2, 1).reshape(-1, 3)
    assert_array_close(sk.linear_blend_skinning(V, W, T), igl.lbs_matrix(V, W.toarray()) @ stacked,
                       atol=1e-12)
    assert_array_close(sk.dual_quaternion_skinning(V, W, T),
                       sk.dual_quaternion_skinning(V, W.toarray(), T), atol=1e-12)


# --------------------------------------------------------------------------
# the candy wrapper
# --------------------------------------------------------------------------

@pytest.mark.parametrize("theta", [0.0, 0.3, np.pi / 2, 2.0, np.pi - 1e-9, np.pi, 4.0, 5.9])
def test_candy_wrapper_law_exact(theta):
    """Weights 0.5/0.5, twist θ about the bone axis: radius |cos(θ/2)| under LBS, 1 under DQS."""
    rng = np.random.default_rng(12)
    centre = np.array([1.0, -0.5, 2.0])                 # the bone axis: x through centre
    phi = rng.uniform(0, 2 * np.pi, 64)
    along = rng.uniform(-1, 1, 64)
    ring = centre + np.stack([along, np.cos(phi), np.sin(phi)], axis=1)
    W = np.full((64, 2), 0.5)
    T = np.stack([np.eye(4), _twist(theta, centre, axis=(1.0, 0.0, 0.0))])
    for skin, method in ((sk.linear_blend_skinning, "lbs"), (sk.dual_quaternion_skinning, "dqs")):
        out = skin(ring, W, T)
        radius = np.linalg.norm((out - centre)[:, 1:], axis=1)
        expected = np.full(64, abs(np.cos(theta / 2)) if method == "lbs" else 1.0)
        assert_array_close(radius, expected, atol=1e-12)
        assert_array_close(sk.candy_wrapper_radius(np.full(64, theta), method), expected,
                           atol=1e-15)
        assert_array_close(out[:, 0], ring[:, 0], atol=1e-12)  # nothing moves along the axis


def test_candy_wrapper_dqs_is_the_half_twist():
    """Under DQS the 0.5/0.5 vertices turn by exactly θ/2 (the screw interpolation)."""
    rng = np.random.default_rng(13)
    ring = np.column_stack([rng.uniform(-1, 1, 20), rng.normal(size=(20, 2))])
    theta = 2.5
    T = np.stack([np.eye(4), _twist(theta, axis=(1.0, 0.0, 0.0))])
    out = sk.dual_quaternion_skinning(ring, np.full((20, 2), 0.5), T)
    assert_array_close(out, ring @ _twist(theta / 2, axis=(1.0, 0.0, 0.0))[:3, :3].T, atol=1e-12)


# --------------------------------------------------------------------------
# bone transforms
# --------------------------------------------------------------------------

def test_skinning_transforms_are_b_times_m_inverse():
    """skinning_transforms equals B @ inv(M) of the matrices built from the frames."""
    rng = np.random.default_rng(14)
    q, p = Rotation.random(8, random_state=rng).as_quat(scalar_first=True), rng.normal(size=(8, 3))
    q0, p0 = Rotation.random(4, random_state=rng).as_quat(scalar_first=True), rng.normal(size=(4, 3))
    T = sk.skinning_transforms(q.reshape(2, 4, 4), p.reshape(2, 4, 3), q0, p0)
    B = sk.rigid_transforms(q, p).reshape(2, 4, 4, 4)
    M = sk.rigid_transforms(q0, p0)
    assert_array_close(T, B @ np.linalg.inv(M), atol=1e-12)
    # a vertex bound to a bone keeps its coordinates in the bone's frame
    P = rng.normal(size=3)
    local = np.linalg.solve(M[1], np.append(P, 1.0))
    assert_array_close(T[0, 1] @ np.append(P, 1.0), B[0, 1] @ local, atol=1e-12)


def test_two_bone_arm_bends_with_the_elbow():
    """A tube bound to two bones by heat weights follows a 90° elbow bend under DQS and LBS."""
    V, F = sk.tube_mesh(length=2.0, radius=0.2, n_around=12, n_along=21)
    heads, tails = np.array([[0.0, 0, 0], [1.0, 0, 0]]), np.array([[1.0, 0, 0], [2.0, 0, 0]])
    W = sk.heat_weights(V, F, heads, tails)
    elbow = Rotation.from_rotvec([0, 0, np.pi / 2]).as_quat(scalar_first=True)
    q = np.array([[1.0, 0, 0, 0], elbow])
    T = sk.skinning_transforms(q, heads, np.tile([1.0, 0, 0, 0], (2, 1)), heads)
    tip = np.isclose(V[:, 0], 2.0)
    root = np.isclose(V[:, 0], 0.0)
    for skin in (sk.dual_quaternion_skinning, sk.linear_blend_skinning):
        out = skin(V, W, T)
        assert_array_close(out[tip].mean(axis=0), np.array([1.0, 1.0, 0.0]), atol=0.02)
        assert np.abs(out[root] - V[root]).max() < 0.01


# --------------------------------------------------------------------------
# automatic weights
# --------------------------------------------------------------------------

def _arm():
    V, F = sk.tube_mesh(length=3.0, radius=0.25, n_around=12, n_along=31)
    heads = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    tails = np.array([[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]])
    return V, F, heads, tails


def test_bone_handles_on_a_three_bone_arm():
    """Handles: nearest bone, away from the joints; the joint rings are free."""
    V, F, heads, tails = _arm()
    handles = sk.bone_handles(V, heads, tails, margin=0.25)
    x = V[:, 0]
    assert np.all(handles[x < 0.7] == 0) and np.all(handles[(x > 1.3) & (x < 1.7)] == 1)
    assert np.all(handles[x > 2.3] == 2)
    assert np.all(handles[(np.abs(x - 1.0) < 0.2) | (np.abs(x - 2.0) < 0.2)] == -1)


@pytest.mark.parametrize("method", ["bbw", "heat", "heat_handles"])
def test_automatic_weights_partition_nonnegative_and_handles(method):
    """Automatic weights: rows sum to 1, 0 <= w <= 1, weight 1 on each bone's own handle."""
    V, F, heads, tails = _arm()
    handles = sk.bone_handles(V, heads, tails)
    if method == "bbw":
        W = sk.bounded_biharmonic_weights(V, F, handles)
    elif method == "heat":
        W = sk.heat_weights(V, F, heads, tails)
    else:
        W = sk.heat_weights(V, F, heads, tails, handles=handles)
    assert W.shape == (len(V), 3)
    assert_array_close(W.sum(axis=1), np.ones(len(V)), atol=1e-10)
    assert W.min() >= -1e-12 and W.max() <= 1 + 1e-12
    if method == "heat":
        # without held handles the weight is not exactly 1: heat leaks across the joints,
        # but each handle vertex's largest weight is its own bone's, and mostly so
        held = np.flatnonzero(handles >= 0)
        assert np.all(np.argmax(W[held], axis=1) == handles[held])
        assert np.all(W[held, handles[held]] > 0.8)
    else:
        held = np.flatnonzero(handles >= 0)
        assert_array_close(W[held, handles[held]], np.ones(held.size), atol=1e-12)
    # the weights fall off smoothly across the elbow: the middle of the joint is shared
    ring = np.isclose(V[:, 0], 1.0)
    assert np.all(np.abs(W[ring, 0] - W[ring, 1]) < 0.2)


def test_heat_weights_solve_the_pinocchio_equation():
    """Heat weights satisfy -Δw + Hw = Hp with the cotangent Laplacian of libigl."""
    V, F, heads, tails = _arm()
    W = sk.heat_weights(V, F, heads, tails, heat=1.0)
    L = igl.cotmatrix(V, F)
    M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)
    d = np.stack([np.linalg.norm(V - np.column_stack([np.clip(V[:, 0], h[0], t[0]),
                                                      np.zeros(len(V)), np.zeros(len(V))]),
                                 axis=1) for h, t in zip(heads, tails)], axis=1)
    nearest = d.min(axis=1)
    free = nearest > 0
    p = (d <= nearest[:, None] * (1 + 1e-12)).astype(float)
    p /= p.sum(axis=1, keepdims=True)
    H = np.where(free, 1.0 / np.where(free, nearest, 1.0) ** 2, 0.0)
    residual = -(sp.diags(1 / M.diagonal()) @ L @ W) + H[:, None] * (W - p)
    assert np.abs(residual[free]).max() < 1e-8 * np.abs(H[free]).max()
    assert_array_close(W[~free], p[~free], atol=1e-15)


# --------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------

def test_negative_weights_are_rejected_naming_the_vertices():
    """Negative weights raise ValueError naming the vertex indices (dense and sparse)."""
    W = np.full((6, 2), 0.5)
    W[[1, 4]] = [1.5, -0.5]
    T = np.tile(np.eye(4), (2, 1, 1))
    for weights in (W, sp.csr_matrix(W)):
        for skin in (sk.linear_blend_skinning, sk.dual_quaternion_skinning):
            with pytest.raises(ValueError, match=r"`weights` to be non-negative.*\[1, 4\]"):
                skin(np.zeros((6, 3)), weights, T)


def test_rows_not_summing_to_one_are_rejected_naming_the_vertices():
    """Rows that do not sum to 1 raise ValueError naming the vertex indices."""
    W = np.full((5, 2), 0.5)
    W[3] = [0.2, 0.2]
    T = np.tile(np.eye(4), (2, 1, 1))
    for weights in (W, sp.csr_matrix(W)):
        with pytest.raises(ValueError, match=r"sum to 1.*0\.4.*vertex indices \[3\]"):
            sk.linear_blend_skinning(np.zeros((5, 3)), weights, T)
    with pytest.raises(ValueError, match=r"sum to 1.*vertex indices \[3\]"):
        sk.build_lbs_matrix(np.zeros((5, 3)), W)


def test_mismatched_shapes_are_rejected():
    """Wrong shapes of vertices, weights, transforms and normals name the argument."""
    T = np.tile(np.eye(4), (3, 1, 1))
    W = np.full((4, 3), 1 / 3)
    V = np.zeros((4, 3))
    with pytest.raises(ValueError, match=r"`rest_vertices` to have shape \(n, 3\)"):
        sk.linear_blend_skinning(np.zeros((4, 2)), W, T)
    with pytest.raises(ValueError, match=r"`weights` to have shape \(4, B\)"):
        sk.linear_blend_skinning(V, np.full((5, 3), 1 / 3), T)
    with pytest.raises(ValueError, match=r"`weights` to have shape \(V, 2\)"):
        sk.dual_quaternion_skinning(V, W, T[:2])
    with pytest.raises(ValueError, match=r"`weights` to have shape \(4, 3\)"):
        sk.linear_blend_skinning(V, np.full(4, 1.0), T)
    with pytest.raises(ValueError, match=r"`bone_transforms` to have shape \(\.\.\., n, 4, 4\)"):
        sk.linear_blend_skinning(V, W, np.zeros((3, 3, 4)))
    with pytest.raises(ValueError, match=r"last row"):
        sk.linear_blend_skinning(V, W, np.zeros((3, 4, 4)))
    with pytest.raises(ValueError, match=r"`rest_normals` to have shape \(4, 3\)"):
        sk.linear_blend_skinning(V, W, T, rest_normals=np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"`bone_transforms` to be finite"):
        sk.linear_blend_skinning(V, W, np.full((3, 4, 4), np.nan))
    with pytest.raises(ValueError, match=r"`weights` to be finite"):
        sk.linear_blend_skinning(V, sp.csr_matrix(np.full((4, 3), np.nan)), T)


def test_dqs_rejects_non_rigid_transforms():
    """DQS needs rigid bone transforms: a scaled bone raises ValueError."""
    T = np.tile(np.eye(4), (2, 1, 1))
    T[1, :3, :3] *= 2.0
    with pytest.raises(ValueError, match=r"`transforms` to be rigid"):
        sk.dual_quaternion_skinning(np.zeros((3, 3)), np.full((3, 2), 0.5), T)


def test_weight_solvers_reject_bad_input():
    """Zero-length bones, missing handles, bad faces and bad options raise ValueError."""
    V, F, heads, tails = _arm()
    with pytest.raises(ValueError, match=r"zero-length bones \[1\]"):
        sk.heat_weights(V, F, heads, np.array([[1.0, 0, 0], [1.0, 0, 0], [3.0, 0, 0]]))
    with pytest.raises(ValueError, match=r"`handles` to give every bone.*\[1\]"):
        sk.bounded_biharmonic_weights(V, F, np.where(np.arange(len(V)) % 2, 0, 2))
    with pytest.raises(ValueError, match=r"`faces` to index"):
        sk.bounded_biharmonic_weights(V, F + len(V), sk.bone_handles(V, heads, tails))
    with pytest.raises(ValueError, match=r"`handles` to have shape"):
        sk.heat_weights(V, F, heads, tails, handles=np.zeros(3, dtype=int))
    with pytest.raises(ValueError, match=r"`heat` > 0"):
        sk.heat_weights(V, F, heads, tails, heat=0.0)
    with pytest.raises(ValueError, match=r"`margin` <= 0.5|`margin` < 0.5"):
        sk.bone_handles(V, heads, tails, margin=0.7)
    with pytest.raises(ValueError, match=r"`k` >= 1"):
        sk.limit_influences(np.ones((3, 3)), k=0)
    with pytest.raises(ValueError, match=r"negative weights at vertex indices \[2\]"):
        sk.limit_influences(np.array([[1.0, 0], [0, 1], [-1, 2]]))
    with pytest.raises(ValueError, match=r"`method` to be 'lbs' or 'dqs'"):
        sk.candy_wrapper_radius(1.0, "slerp")


# --------------------------------------------------------------------------
# pictures and the widget (smoke: they draw what the library computes)
# --------------------------------------------------------------------------

def test_candy_wrapper_widget_redraws_on_the_slider():
    """The twist widget renders a PNG and re-renders when the slider moves."""
    from animlib.viz import skinning as vs

    V, F = sk.tube_mesh(length=2.0, radius=1.0, n_around=8, n_along=9)
    s = np.clip((V[:, 0] - 0.6) / 0.8, 0.0, 1.0)
    W = np.column_stack([1 - s, s])
    widget = vs.CandyWrapperWidget(V, F, W, twist=0.5)
    first = widget.image.value
    assert first[:8] == b"\x89PNG\r\n\x1a\n"
    widget.slider.value = 180.0
    assert widget.image.value != first
    T = vs.twist_transforms(np.pi)
    assert_array_close(T, np.stack([np.eye(4), _twist(np.pi, (1.0, 0, 0), (1.0, 0, 0))]),
                       atol=1e-12)


def test_bone_transform_builders_name_their_arguments():
    """skinning_transforms, rigid_transforms and check_weights reject bad input by name."""
    q, p = np.tile([1.0, 0, 0, 0], (2, 1)), np.zeros((2, 3))
    for i, name in enumerate(("world_rotations", "world_positions", "rest_rotations",
                              "rest_positions")):
        args = [q, p, q, p]
        args[i] = np.full_like(args[i], np.nan)
        with pytest.raises(ValueError, match=f"`{name}` to be finite"):
            sk.skinning_transforms(*args)
    with pytest.raises(ValueError, match=r"`world_rotations` to hold non-zero quaternions"):
        sk.skinning_transforms(np.zeros((2, 4)), p, q, p)
    with pytest.raises(ValueError, match=r"`rest_rotations` and `rest_positions` to have shapes"):
        sk.skinning_transforms(q, p, q[None], p[None])
    with pytest.raises(TypeError, match=r"`rotations` to be a numeric array"):
        sk.rigid_transforms("abc", [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"`n_vertices` >= 0"):
        sk.check_weights(np.ones((2, 1)), n_vertices=-1)
    V, F, heads, tails = _arm()
    with pytest.raises(TypeError, match=r"`handles` to hold bone indices"):
        sk.bounded_biharmonic_weights(V, F, np.full(len(V), 0.5))
