"""animlib.blendshapes: the blend-shape sum, its delta form and face IK.

Face IK is checked by recovery of known weights, by the KKT optimality
conditions (an independent certificate of the constrained minimum), against
SciPy's lsq_linear on the delta form where the bounds allow it and against
trust-constr, and by continuity of the regularised solution.
"""

import numpy as np
import pytest
from scipy.optimize import Bounds, LinearConstraint, lsq_linear, minimize

from animlib import blendshapes as bs
from animlib.testing import assert_array_close

MODEL = bs.face_model(32)
CONTROLS = np.array(list(MODEL.landmarks.values()))
F = len(MODEL.names)


def _random_shapes(rng, n_shapes=6, n_vertices=40):
    base = rng.normal(size=(n_vertices, 3))
    return base + 0.1 * rng.normal(size=(n_shapes, n_vertices, 3))


def _kkt_conditions(shapes, controls, targets, weights, low, high, regularisation=0.0):
    """Largest violation of the KKT conditions of the bounded, sum-to-one problem."""
    A = shapes[:, controls, :].reshape(len(shapes), -1).T
    R = np.eye(len(shapes))
    R[0, 0] = 0.0
    g = 2 * A.T @ (A @ weights - targets.ravel()) + 2 * regularisation * R @ weights
    at_low = weights <= low + 1e-9
    at_high = weights >= high - 1e-9
    free = ~(at_low | at_high)

    def violation(mu):  # stationarity on free weights, sign of the bound multipliers
        r = g + mu
        return max(np.max(np.abs(r[free]), initial=0.0), np.max(-r[at_low], initial=0.0),
                   np.max(r[at_high], initial=0.0))

    best = min(violation(mu) for mu in -g)   # the piecewise-linear minimum is at a kink
    return best / max(1.0, np.abs(g).max())


def test_face_model_has_neutral_and_twelve_independent_expressions():
    """face_model: neutral first, 12 named expressions, linearly independent deltas."""
    assert MODEL.names == ("neutral",) + bs.EXPRESSIONS and len(bs.EXPRESSIONS) == 12
    V = MODEL.shapes.shape[1]
    assert MODEL.shapes.shape == (13, V, 3) and MODEL.faces.max() == V - 1
    deltas = (MODEL.shapes[1:] - MODEL.shapes[0]).reshape(12, -1)
    assert np.linalg.matrix_rank(deltas, tol=1e-6) == 12
    moved = np.abs(MODEL.shapes[1:] - MODEL.shapes[0]).max(axis=(1, 2))
    assert np.all((moved > 0.003) & (moved < 0.03))     # millimetres to centimetres
    # the controls see every expression
    assert np.linalg.matrix_rank(deltas.reshape(12, V, 3)[:, CONTROLS].reshape(12, -1)) == 12


def test_blend_shapes_equals_the_delta_form():
    """sum C_f S_f with sum C = 1 equals S_0 + sum_{f>=1} C_f (S_f - S_0), for a batch."""
    rng = np.random.default_rng(0)
    S = _random_shapes(rng)
    C = rng.dirichlet(np.ones(6), size=(3, 2))
    blended = bs.blend_shapes(S, C)
    assert blended.shape == (3, 2, 40, 3)
    assert_array_close(blended, bs.blend_shape_deltas(S, C[..., 1:]), atol=1e-13)
    loop = np.array([[sum(C[i, j, f] * S[f] for f in range(6)) for j in range(2)]
                     for i in range(3)])
    assert_array_close(blended, loop, atol=1e-13)


def test_face_ik_recovers_known_weights_exactly():
    """A face made of known weights (inside the bounds) gives back exactly those weights."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        C = np.zeros(F)
        support = rng.choice(F, 4, replace=False)
        C[support] = rng.dirichlet(np.ones(4))
        face = bs.blend_shapes(MODEL.shapes, C)
        for bounds in ((0.0, 1.0), None):
            W = bs.face_ik(MODEL.shapes, CONTROLS, face[CONTROLS], bounds=bounds)
            assert_array_close(W, C, atol=1e-10)


def test_face_ik_unbounded_is_the_kkt_system_and_the_delta_least_squares():
    """Without bounds, face_ik equals the KKT solve and the delta-form least squares."""
    rng = np.random.default_rng(2)
    S = _random_shapes(rng, 6, 30)
    controls = np.array([1, 5, 9])
    targets = rng.normal(size=(3, 3))
    W = bs.face_ik(S, controls, targets, bounds=None)
    A = S[:, controls].reshape(6, -1).T
    K = np.block([[2 * A.T @ A, np.ones((6, 1))], [np.ones((1, 6)), np.zeros((1, 1))]])
    kkt = np.linalg.solve(K, np.append(2 * A.T @ targets.ravel(), 1.0))[:6]
    assert_array_close(W, kkt, atol=1e-10)
    D = A[:, 1:] - A[:, :1]
    c = np.linalg.lstsq(D, targets.ravel() - A[:, 0], rcond=None)[0]
    assert_array_close(W[1:], c, atol=1e-10)
    assert abs(W.sum() - 1.0) < 1e-12


def test_face_ik_meets_the_constraints_when_feasible():
    """Targets made of feasible weights but with fewer controls than shapes are met exactly."""
    rng = np.random.default_rng(3)
    for _ in range(10):
        C = rng.dirichlet(np.ones(F))
        face = bs.blend_shapes(MODEL.shapes, C)
        controls = CONTROLS[rng.choice(len(CONTROLS), 3, replace=False)]    # 9 < 12 unknowns
        W = bs.face_ik(MODEL.shapes, controls, face[controls])
        assert np.all(W >= 0) and np.all(W <= 1) and abs(W.sum() - 1) < 1e-12
        reached = bs.blend_shapes(MODEL.shapes, W)[controls]
        assert np.abs(reached - face[controls]).max() < 1e-7


def test_face_ik_bounded_is_optimal_and_respects_bounds():
    """Infeasible targets: weights in the bounds, sum 1, KKT conditions hold, trust-constr agrees."""
    rng = np.random.default_rng(4)
    for trial in range(8):
        targets = MODEL.shapes[0, CONTROLS] + rng.normal(scale=0.02, size=(len(CONTROLS), 3))
        low, high = (0.0, 1.0) if trial % 2 == 0 else (-0.2, 0.6)
        lam = [0.0, 1e-5][trial % 4 // 2]
        W = bs.face_ik(MODEL.shapes, CONTROLS, targets, bounds=(low, high), regularisation=lam)
        assert np.all(W >= low - 1e-12) and np.all(W <= high + 1e-12)
        assert abs(W.sum() - 1.0) < 1e-12
        assert _kkt_conditions(MODEL.shapes, CONTROLS, targets, W, low, high, lam) < 1e-7
        ours = bs.face_ik_objective(MODEL.shapes, CONTROLS, targets, W, lam)
        theirs = minimize(lambda x: bs.face_ik_objective(MODEL.shapes, CONTROLS, targets, x, lam),
                          np.full(F, 1 / F), method="trust-constr",
                          bounds=Bounds(np.full(F, low), np.full(F, high)),
                          constraints=[LinearConstraint(np.ones((1, F)), 1, 1)],
                          options={"gtol": 1e-12, "xtol": 1e-14, "maxiter": 3000})
        assert ours <= theirs.fun + 1e-10


def test_face_ik_matches_lsq_linear_when_the_neutral_weight_is_free():
    """With the neutral weight unbounded, face_ik equals lsq_linear on the delta form."""
    rng = np.random.default_rng(5)
    targets = MODEL.shapes[0, CONTROLS] + rng.normal(scale=0.01, size=(len(CONTROLS), 3))
    low = np.r_[-np.inf, np.zeros(F - 1)]
    high = np.r_[np.inf, np.full(F - 1, 0.5)]
    W = bs.face_ik(MODEL.shapes, CONTROLS, targets, bounds=(low, high))
    A = MODEL.shapes[:, CONTROLS].reshape(F, -1).T
    reference = lsq_linear(A[:, 1:] - A[:, :1], targets.ravel() - A[:, 0], bounds=(0.0, 0.5),
                           tol=1e-14, method="bvls")
    assert_array_close(W[1:], reference.x, atol=1e-8)
    assert abs(W.sum() - 1.0) < 1e-12


def test_regularised_face_ik_is_continuous_as_a_control_point_moves():
    """With λ > 0 the weights move by O(step) as a target slides: halving the step halves the jump."""
    controls = CONTROLS[:3]
    start = MODEL.shapes[0, controls]
    jumps = []
    for n_steps in (50, 500):
        offsets = np.linspace(0.0, 0.03, n_steps + 1)
        path = []
        for dz in offsets:
            targets = start.copy()
            targets[0, 2] += dz
            targets[1, 0] -= 0.5 * dz
            path.append(bs.face_ik(MODEL.shapes, controls, targets, regularisation=1e-6))
        path = np.array(path)
        jumps.append(np.abs(np.diff(path, axis=0)).max() / (offsets[1] - offsets[0]))
    # the largest slope (per metre) does not grow when the step shrinks 10x: no jumps
    assert jumps[1] < 1.5 * jumps[0]
    assert np.isfinite(jumps).all()


def test_unregularised_underdetermined_face_ik_has_the_least_delta_norm():
    """λ = 0 with one control: the least sum c² solution, the limit of λ -> 0+."""
    rng = np.random.default_rng(6)
    S = _random_shapes(rng, 8, 20)
    target = S[0, 3] + 0.1 * rng.normal(size=(1, 3))
    W0 = bs.face_ik(S, [3], target, bounds=None)
    W1 = bs.face_ik(S, [3], target, bounds=None, regularisation=1e-9)
    assert_array_close(W1, W0, atol=1e-5)
    assert abs(W0.sum() - 1.0) < 1e-12
    assert_array_close(bs.blend_shapes(S, W0)[3], target[0], atol=1e-12)   # met exactly
    D = (S[1:, 3] - S[0, 3]).T                                                # (3, 7)
    assert_array_close(W0[1:], np.linalg.pinv(D) @ (target[0] - S[0, 3]), atol=1e-12)


def test_face_ik_rejects_bad_input():
    """NaN control points, mismatched shapes, bad indices, bounds and λ raise ValueError."""
    S = MODEL.shapes
    targets = S[0, CONTROLS[:3]]
    with pytest.raises(ValueError, match=r"`targets` to be finite"):
        bs.face_ik(S, CONTROLS[:3], np.where(np.eye(3, dtype=bool), np.nan, targets))
    with pytest.raises(ValueError, match=r"`targets` to have shape \(3, 3\)"):
        bs.face_ik(S, CONTROLS[:3], targets[:2])
    with pytest.raises(ValueError, match=r"`shapes` to have shape \(n, n, 3\)"):
        bs.face_ik(S[..., :2], CONTROLS[:3], targets)
    with pytest.raises(ValueError, match=r"`control_indices` to index"):
        bs.face_ik(S, [0, 1, S.shape[1]], targets)
    with pytest.raises(ValueError, match=r"at least one vertex"):
        bs.face_ik(S, np.zeros(0, dtype=int), np.zeros((0, 3)))
    with pytest.raises(ValueError, match=r"`regularisation` >= 0"):
        bs.face_ik(S, CONTROLS[:3], targets, regularisation=-1.0)
    with pytest.raises(ValueError, match=r"low <= high"):
        bs.face_ik(S, CONTROLS[:3], targets, bounds=(1.0, 0.0))
    with pytest.raises(ValueError, match=r"admit weights summing to 1"):
        bs.face_ik(S, CONTROLS[:3], targets, bounds=(0.0, 0.05))
    with pytest.raises(ValueError, match=r"`bounds` to be None or a pair"):
        bs.face_ik(S, CONTROLS[:3], targets, bounds=0.5)
    with pytest.raises(ValueError, match=r"`weights` to sum to 1"):
        bs.blend_shapes(S, np.zeros(F))
    with pytest.raises(ValueError, match=r"`weights` to have shape \(\.\.\., 13\)"):
        bs.blend_shapes(S, np.ones(3) / 3)
    with pytest.raises(ValueError, match=r"`delta_weights` to have shape \(\.\.\., 12\)"):
        bs.blend_shape_deltas(S, np.ones(13))
    with pytest.raises(ValueError, match=r"`resolution` >= 8"):
        bs.face_model(4)


def test_face_ik_widget_solves_for_its_sliders():
    """The face-IK widget's weights are face_ik of its sliders' targets, and follow the sliders."""
    from animlib.viz import faces as vf

    model = bs.face_model(16)
    widget = vf.FaceIKWidget(model, ("mouth_left", "chin", "brow_right"))
    assert widget.image.value[:8] == b"\x89PNG\r\n\x1a\n"
    widget.sliders[("chin", "z")].value = -10.0
    targets = model.shapes[0, widget.controls].copy()
    targets[1, 2] -= 0.010
    assert_array_close(widget.targets, targets, atol=1e-15)
    expected = bs.face_ik(model.shapes, widget.controls, targets,
                          regularisation=widget.regularisation.value)
    assert_array_close(widget.weights, expected, atol=1e-12)
    assert widget.weights[1] > 0.3   # the chin goes down: the jaw opens
