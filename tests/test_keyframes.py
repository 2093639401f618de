"""animlib.keyframes against SciPy's interpolators and integrators and the laws of keyframing.

Splines are compared with ``scipy.interpolate.CubicHermiteSpline`` (same tangents,
independent evaluation), Bézier curves with the Bernstein sum, arc lengths with
``scipy.integrate.quad``, volumes with ``scipy.spatial.ConvexHull``.
"""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import CubicHermiteSpline
from scipy.spatial import ConvexHull
from scipy.special import comb

from animlib import keyframes as kf
from animlib.rotations import quat_from_axis_angle, quat_spline
from animlib.testing import assert_array_close, assert_quat_close


def _keys(rng, k=7, shape=(3,)):
    times = np.cumsum(rng.uniform(0.2, 1.5, size=k))
    values = rng.normal(size=(k,) + shape)
    return times, values


def _finite_difference_jump(spline, t, h=1e-6):
    """One-sided derivatives just left and right of ``t``."""
    left = (spline(t - h) - spline(t - 2 * h)) / h
    right = (spline(t + 2 * h) - spline(t + h)) / h
    return left, right


def test_catmull_rom_passes_through_keys():
    """A Catmull-Rom spline takes every key value at its key time."""
    rng = np.random.default_rng(1)
    times, values = _keys(rng, shape=(2, 3))
    spline = kf.catmull_rom(times, values)
    assert_array_close(spline(times), values, atol=1e-12)


def test_kochanek_bartels_passes_through_keys_for_any_tcb():
    """TCB splines interpolate the keys whatever the per-key tension, continuity and bias."""
    rng = np.random.default_rng(2)
    times, values = _keys(rng)
    k = len(times)
    spline = kf.kochanek_bartels(times, values, rng.uniform(-1, 1, k), rng.uniform(-1, 1, k),
                                 rng.uniform(-1, 1, k))
    assert_array_close(spline(times), values, atol=1e-12)


def test_tcb_zero_equals_catmull_rom():
    """Kochanek-Bartels with T = C = B = 0 is exactly Catmull-Rom (non-uniform keys)."""
    rng = np.random.default_rng(3)
    times, values = _keys(rng, k=9)
    t = np.linspace(times[0], times[-1], 501)
    assert_array_close(kf.kochanek_bartels(times, values, 0.0, 0.0, 0.0)(t), kf.catmull_rom(times, values)(t),
                       atol=1e-13)


def test_catmull_rom_matches_scipy_hermite_with_centred_tangents():
    """Catmull-Rom equals SciPy's cubic Hermite spline given the centred-difference tangents."""
    rng = np.random.default_rng(4)
    times, values = _keys(rng, k=8, shape=(2,))
    tangents = np.empty_like(values)
    tangents[1:-1] = (values[2:] - values[:-2]) / (times[2:] - times[:-2])[:, None]
    tangents[0] = (values[1] - values[0]) / (times[1] - times[0])
    tangents[-1] = (values[-1] - values[-2]) / (times[-1] - times[-2])
    reference = CubicHermiteSpline(times, values, tangents, axis=0)
    t = np.sort(rng.uniform(times[0], times[-1], 400))
    assert_array_close(kf.catmull_rom(times, values)(t), reference(t), atol=1e-12)
    assert_array_close(kf.catmull_rom(times, values).derivative(t), reference.derivative()(t), atol=1e-10)


def test_uniform_tcb_matches_the_classic_formula():
    """For unit-spaced keys the tangents are the textbook Kochanek-Bartels ones."""
    rng = np.random.default_rng(5)
    values = rng.normal(size=(6, 2))
    tension, continuity, bias = 0.3, -0.4, 0.6
    spline = kf.kochanek_bartels(np.arange(6.0), values, tension, continuity, bias)
    back, ahead = values[1:-1] - values[:-2], values[2:] - values[1:-1]
    a = (1 - tension) * (1 + bias)
    b = (1 - tension) * (1 - bias)
    source = a * (1 + continuity) / 2 * back + b * (1 - continuity) / 2 * ahead
    dest = a * (1 - continuity) / 2 * back + b * (1 + continuity) / 2 * ahead
    assert_array_close(spline.out_tangents[1:-1], source, atol=1e-13)
    assert_array_close(spline.in_tangents[1:-1], dest, atol=1e-13)


def test_c1_continuity_at_interior_keys():
    """With continuity 0 the velocity is continuous at every key (finite differences)."""
    rng = np.random.default_rng(6)
    times, values = _keys(rng, k=6)
    for spline in (kf.catmull_rom(times, values), kf.kochanek_bartels(times, values, 0.5, 0.0, -0.3)):
        for t in times[1:-1]:
            left, right = _finite_difference_jump(spline, t)
            assert_array_close(left, right, atol=1e-4)


def test_nonzero_continuity_makes_a_corner():
    """Continuity != 0 makes the in and out velocities at a key differ (C1 is not promised)."""
    rng = np.random.default_rng(7)
    times, values = _keys(rng, k=5)
    spline = kf.kochanek_bartels(times, values, continuity=0.8)
    left, right = _finite_difference_jump(spline, times[2])
    assert np.max(np.abs(left - right)) > 1e-2


def test_keys_on_a_line_give_the_line():
    """Catmull-Rom reproduces a linear motion exactly, even with uneven key times."""
    rng = np.random.default_rng(8)
    times = np.cumsum(rng.uniform(0.1, 2.0, 6))
    velocity, start = rng.normal(size=3), rng.normal(size=3)
    values = start + times[:, None] * velocity
    t = np.linspace(times[0], times[-1], 300)
    assert_array_close(kf.catmull_rom(times, values)(t), start + t[:, None] * velocity, atol=1e-12)


def test_spline_output_shape_contract():
    """t of shape (...) and values (K, a, b) give (..., a, b); a scalar t gives (a, b)."""
    rng = np.random.default_rng(9)
    times, values = _keys(rng, k=4, shape=(2, 5))
    spline = kf.catmull_rom(times, values)
    t = rng.uniform(times[0], times[-1], size=(3, 4))
    assert spline(t).shape == (3, 4, 2, 5)
    assert spline(times[1]).shape == (2, 5)
    flat = np.stack([spline(x) for x in t.ravel()]).reshape(3, 4, 2, 5)
    assert_array_close(spline(t), flat, atol=1e-14)


def test_hermite_segment_matches_scipy():
    """One Hermite segment equals SciPy's cubic Hermite spline on [0, 1]."""
    rng = np.random.default_rng(10)
    p0, p1, m0, m1 = rng.normal(size=(4, 3))
    u = rng.uniform(0, 1, 100)
    reference = CubicHermiteSpline([0.0, 1.0], np.stack([p0, p1]), np.stack([m0, m1]), axis=0)
    assert_array_close(kf.hermite(p0, p1, m0, m1, u), reference(u), atol=1e-13)


def test_bezier_equals_bernstein_sum():
    """De Casteljau's evaluation equals the Bernstein-polynomial sum."""
    rng = np.random.default_rng(11)
    points = rng.normal(size=(6, 2))
    u = rng.uniform(0, 1, 200)
    n = len(points) - 1
    bern = np.stack([comb(n, i) * u ** i * (1 - u) ** (n - i) for i in range(n + 1)], axis=-1)
    assert_array_close(kf.bezier(points, u), bern @ points, atol=1e-12)
    assert_array_close(kf.bezier(points, [0.0, 1.0]), points[[0, -1]], atol=1e-15)


def test_easings_map_unit_interval_monotonically():
    """Every easing starts at 0, ends at 1 and never moves backwards."""
    u = np.linspace(0, 1, 1001)
    for name in kf.EASINGS:
        e = kf.ease(name, u)
        assert e[0] == 0.0 and abs(e[-1] - 1.0) < 1e-15, name
        assert np.all(np.diff(e) >= -1e-15), name


def test_slow_in_slow_out_has_zero_end_speed():
    """Slow-in/slow-out easings have zero slope at both ends; linear has slope 1 (finite differences)."""
    h = 1e-6
    for name in ("in_out", "smoothstep", "sine"):
        assert kf.ease(name, h) / h < 1e-3, name
        assert (1 - kf.ease(name, 1 - h)) / h < 1e-3, name
    assert abs(kf.ease("linear", h) / h - 1) < 1e-9
    assert kf.ease("in", h) / h < 1e-3 and (1 - kf.ease("in", 1 - h)) / h > 1.9


def test_spacing_chart_of_ease_in_crowds_the_start():
    """Ease-in spacing has small steps first and large steps last; linear spacing is even."""
    steps = np.diff(kf.spacing("in", 9))
    assert np.all(np.diff(steps) > 0)
    assert_array_close(np.diff(kf.spacing("linear", 9)), np.full(8, 1 / 8), atol=1e-15)


def test_arc_length_speed_is_constant():
    """After reparametrisation equal parameter steps cover equal lengths (to 1e-4 relative, quad)."""
    rng = np.random.default_rng(12)
    times, values = _keys(rng, k=6, shape=(3,))
    spline = kf.catmull_rom(times, values)
    g = kf.arc_length_reparametrize(spline, times[0], times[-1], n_samples=4097)
    points = g(np.linspace(0, 1, 101))
    # each step's length, integrated independently: quad of the speed |c'(t)|
    params = g.param(np.linspace(0, 1, 101))
    speed = lambda t: np.linalg.norm(spline.derivative(t))
    lengths = np.array([quad(speed, a, b, points=times[(times > a) & (times < b)], limit=100)[0]
                        for a, b in zip(params[:-1], params[1:])])
    assert np.max(np.abs(lengths / (g.length / 100) - 1)) < 1e-4
    assert_array_close(points[[0, -1]], values[[0, -1]], atol=1e-12)


def test_arc_length_matches_quad():
    """The total length equals the integral of the speed |c'(t)| (scipy.integrate.quad)."""
    rng = np.random.default_rng(13)
    times, values = _keys(rng, k=5, shape=(2,))
    spline = kf.catmull_rom(times, values)
    exact = sum(quad(lambda t: np.linalg.norm(spline.derivative(t)), a, b, limit=200)[0]
                for a, b in zip(times[:-1], times[1:]))
    g = kf.arc_length_reparametrize(spline, times[0], times[-1], n_samples=8193)
    assert abs(g.length - exact) / exact < 1e-6


def test_squash_stretch_keeps_volume_exactly():
    """det S = 1 to rounding, S is symmetric, stretches d by s and the plane across by 1/sqrt(s)."""
    rng = np.random.default_rng(14)
    d = rng.normal(size=(500, 3))
    s = np.exp(rng.uniform(-2, 2, 500))
    S = kf.squash_stretch(d, s)
    assert_array_close(np.linalg.det(S), np.ones(500), atol=1e-12)
    assert_array_close(S, np.swapaxes(S, -1, -2), atol=1e-15)
    unit = d / np.linalg.norm(d, axis=-1, keepdims=True)
    assert_array_close(np.einsum("nij,nj->ni", S, unit), s[:, None] * unit, atol=1e-12)
    across = np.cross(unit, rng.normal(size=(500, 3)))
    assert_array_close(np.einsum("nij,nj->ni", S, across), across / np.sqrt(s)[:, None], atol=1e-12)


def test_squashed_ball_has_the_same_convex_hull_volume():
    """A sphere point cloud deformed by S keeps its hull volume (ConvexHull)."""
    rng = np.random.default_rng(15)
    sphere = rng.normal(size=(4000, 3))
    sphere /= np.linalg.norm(sphere, axis=-1, keepdims=True)
    before = ConvexHull(sphere).volume
    for stretch in (0.3, 1.7, 3.0):
        S = kf.squash_stretch(rng.normal(size=3), stretch)
        assert abs(ConvexHull(sphere @ S.T).volume / before - 1) < 1e-10


def test_ball_deformation_keeps_volume_along_a_bounce():
    """Every squash/stretch matrix of a bouncing ball has determinant 1."""
    t = np.linspace(0, 3, 400)
    z, vz = kf.bouncing_ball(t, 2.0, 0.7, radius=0.2)
    velocity = np.stack([np.full_like(vz, 0.5), np.zeros_like(vz), vz], axis=-1)
    S = kf.ball_deformation(z - 0.05, velocity, radius=0.2)
    assert_array_close(np.linalg.det(S), np.ones(400), atol=1e-12)
    assert np.any(np.diagonal(S, axis1=1, axis2=2)[:, 2] < 1)  # some frames squash


def test_bouncing_ball_apex_heights_follow_restitution_squared():
    """Each bounce rises to e^(2k) of the drop height; velocity is dz/dt."""
    e, h, g = 0.6, 1.5, 9.81
    t0 = np.sqrt(2 * h / g)
    apexes = t0 + 2 * t0 * e * (1 - e ** np.arange(3)) / (1 - e) + e ** np.arange(1, 4) * t0
    z, v = kf.bouncing_ball(apexes, h, e, g)
    assert_array_close(z, h * e ** (2 * np.arange(1, 4)), rtol=1e-9)
    assert_array_close(v, np.zeros(3), atol=1e-9)
    t = np.linspace(0.01, 2.0, 997)
    zt, vt = kf.bouncing_ball(t, h, e, g)
    dz = (kf.bouncing_ball(t + 1e-7, h, e, g)[0] - kf.bouncing_ball(t - 1e-7, h, e, g)[0]) / 2e-7
    smooth = np.abs(dz - vt) < 1e-3
    assert smooth.mean() > 0.98  # all but the few samples that straddle a contact
    assert np.all(zt >= 0)


def test_follow_through_tip_lags_then_settles():
    """A chain dragged by a root that stops keeps moving, then settles at the root plus offsets."""
    dt = 1 / 240
    steps = 1200
    t = np.arange(steps) * dt
    root = np.stack([np.minimum(t, 1.0), np.zeros(steps)], axis=-1)
    offset = np.array([0.0, -0.2])
    chain = kf.follow_through(root, dt, n_nodes=4, stiffness=300.0, damping=10.0, offset=offset)
    assert chain.shape == (steps, 4, 2)
    assert_array_close(chain[:, 0], root, atol=0)
    stop = int(1.0 / dt)
    assert chain[stop, -1, 0] < chain[stop, 0, 0] - 1e-3           # lags while dragged
    assert np.max(chain[stop:, -1, 0]) > 1.0 + 1e-3                 # overshoots after the stop
    assert_array_close(chain[-1], root[-1] + offset * np.arange(4)[:, None], atol=1e-3)


def test_rotation_keys_is_squad():
    """Rotation keyframes go through squad (quat_spline) and hit every key."""
    rng = np.random.default_rng(16)
    times = np.cumsum(rng.uniform(0.5, 1.0, 5))
    keys = quat_from_axis_angle(rng.normal(size=(5, 3)), rng.uniform(0, 3, 5))
    f = kf.rotation_keys(times, keys)
    assert_quat_close(f(times), keys, atol=1e-12)
    t = np.linspace(times[0], times[-1], 50)
    assert_array_close(f(t), quat_spline(keys, times, t), atol=0)


def test_sample_frames_timing():
    """The same motion over 1 s has fps + 1 frames; the last frame is the end of the path."""
    for fps in (6, 12, 24):
        times, frames = kf.sample_frames(lambda u: np.stack([u, u ** 2], -1), 1.0, fps)
        assert frames.shape == (fps + 1, 2)
        assert_array_close(frames[-1], np.array([1.0, 1.0]), atol=1e-12)


@pytest.mark.parametrize("make", [kf.catmull_rom, kf.kochanek_bartels])
def test_bad_keys_are_rejected(make):
    """Non-increasing times, NaN values, too few keys and mismatched shapes name the argument."""
    with pytest.raises(ValueError, match="`times` to be strictly increasing"):
        make([0.0, 1.0, 1.0], np.zeros((3, 2)))
    with pytest.raises(ValueError, match="`times` to be strictly increasing"):
        make([0.0, 2.0, 1.0], np.zeros((3, 2)))
    with pytest.raises(ValueError, match="`values` to be finite"):
        make([0.0, 1.0, 2.0], [[0.0], [np.nan], [1.0]])
    with pytest.raises(ValueError, match="`times` to be finite"):
        make([0.0, np.nan, 2.0], np.zeros((3, 2)))
    with pytest.raises(ValueError, match="at least 2 keys"):
        make([0.0], np.zeros((1, 2)))
    with pytest.raises(ValueError, match=r"`values` to have shape \(3, \.\.\.\)"):
        make([0.0, 1.0, 2.0], np.zeros((4, 2)))
    with pytest.raises(TypeError, match="`values` to be a numeric array"):
        make([0.0, 1.0], ["a", "b"])


def test_tcb_out_of_range_is_rejected():
    """Tension, continuity and bias outside [-1, 1], or of the wrong length, are named."""
    times, values = [0.0, 1.0, 2.0], np.zeros((3, 2))
    for name in ("tension", "continuity", "bias"):
        with pytest.raises(ValueError, match=rf"`{name}` in \[-1, 1\]"):
            kf.kochanek_bartels(times, values, **{name: 1.5})
        with pytest.raises(ValueError, match=rf"`{name}` to be a scalar or have shape \(3,\)"):
            kf.kochanek_bartels(times, values, **{name: [0.0, 0.1]})
        with pytest.raises(ValueError, match=f"`{name}` to be finite"):
            kf.kochanek_bartels(times, values, **{name: np.nan})


def test_query_outside_the_keys_is_rejected():
    """Evaluating a spline outside [t_0, t_K] raises instead of extrapolating."""
    spline = kf.catmull_rom([0.0, 1.0], [[0.0], [1.0]])
    with pytest.raises(ValueError, match=r"`t` in \[0, 1\]"):
        spline([0.5, 1.5])
    with pytest.raises(ValueError, match="`t` to be finite"):
        spline(np.nan)


def test_bad_inputs_of_the_other_functions():
    """Every other public function names its bad argument."""
    with pytest.raises(ValueError, match="`name` to be one of"):
        kf.ease("bounce", 0.5)
    with pytest.raises(ValueError, match=r"`u` in \[0, 1\]"):
        kf.ease_in_out(1.2)
    with pytest.raises(ValueError, match="`power` >= 1"):
        kf.ease_in(0.5, 0.5)
    with pytest.raises(ValueError, match="`n_frames` >= 2"):
        kf.spacing("linear", 1)
    with pytest.raises(ValueError, match="`stretch` > 0"):
        kf.squash_stretch([0.0, 0.0, 1.0], -1.0)
    with pytest.raises(ValueError, match="`direction` to be non-zero"):
        kf.squash_stretch([0.0, 0.0, 0.0], 2.0)
    with pytest.raises(ValueError, match=r"`direction` to have shape \(\.\.\., 3\)"):
        kf.squash_stretch([0.0, 1.0], 2.0)
    with pytest.raises(ValueError, match=r"`control_points` to have shape \(n \+ 1, \.\.\.\)"):
        kf.bezier([[0.0, 1.0]], 0.5)
    with pytest.raises(ValueError, match=r"`p1` to have shape \(2,\)"):
        kf.hermite([0.0, 0.0], [1.0], [0.0, 0.0], [0.0, 0.0], 0.5)
    with pytest.raises(ValueError, match="`t_end` > `t_start`"):
        kf.arc_length_reparametrize(lambda t: np.stack([t, t], -1), 1.0, 0.0)
    with pytest.raises(TypeError, match="`curve` to be callable"):
        kf.arc_length_table([1, 2], 0.0, 1.0)
    with pytest.raises(ValueError, match="positive length"):
        kf.arc_length_reparametrize(lambda t: np.zeros((len(t), 2)), 0.0, 1.0)
    with pytest.raises(ValueError, match=r"`restitution` < 1"):
        kf.bouncing_ball([0.0], 1.0, restitution=1.0)
    with pytest.raises(ValueError, match="`dt` \\* sqrt"):
        kf.follow_through(np.zeros((3, 2)), 0.1, stiffness=400.0)
    with pytest.raises(ValueError, match=r"`offset` to have shape \(2,\)"):
        kf.follow_through(np.zeros((3, 2)), 0.01, offset=[0.0])
    with pytest.raises(ValueError, match=r"`velocities` to have shape \(2, 3\)"):
        kf.ball_deformation([1.0, 1.0], np.zeros((3, 3)), 1.0)
    with pytest.raises(ValueError, match=r"`quats` to have shape \(n, 4\)"):
        kf.rotation_keys([0.0, 1.0], np.zeros((2, 3)))
    with pytest.raises(ValueError, match="`easing` to be one of"):
        kf.sample_frames(lambda u: u, 1.0, 4.0, easing="bounce")
    with pytest.raises(TypeError, match="`curve` to be callable"):
        kf.sample_frames([0.0, 1.0], 1.0, 4.0)


def test_interpolate_is_the_spline_evaluated_and_linear_is_np_interp():
    """interpolate() equals catmull_rom(...)(t); its linear method equals np.interp per component."""
    rng = np.random.default_rng(17)
    times, values = _keys(rng, k=6, shape=(2,))
    t = np.sort(rng.uniform(times[0], times[-1], 50))
    assert_array_close(kf.interpolate(times, values, t), kf.catmull_rom(times, values)(t), atol=0)
    linear = np.stack([np.interp(t, times, values[:, j]) for j in range(2)], axis=-1)
    assert_array_close(kf.interpolate(times, values, t, method="linear"), linear, atol=1e-12)
    with pytest.raises(ValueError, match="`method` to be 'catmull_rom' or 'linear'"):
        kf.interpolate(times, values, t, method="cubic")


def test_circle_of_confusion_laws():
    """Zero at the focus; at the hyperfocal distance objects at infinity blur by exactly c0; wider apertures blur more."""
    f, n, c0 = 0.05, 4.0, 30e-6
    hyperfocal = f * f / (n * c0) + f
    assert kf.circle_of_confusion(hyperfocal, hyperfocal, f, n) == 0.0
    assert abs(kf.circle_of_confusion(1e15, hyperfocal, f, n) / c0 - 1) < 1e-9
    # and everything from H/2 to infinity is sharp to c0 (the hyperfocal rule)
    d = np.geomspace(hyperfocal / 2 * 1.0001, 1e9, 200)
    assert np.all(kf.circle_of_confusion(d, hyperfocal, f, n) <= c0 * (1 + 1e-9))
    assert np.all(kf.circle_of_confusion(d, 3.0, f, 1.4) >= kf.circle_of_confusion(d, 3.0, f, 8.0))
    with pytest.raises(ValueError, match="`focus_distance` > 0.05"):
        kf.circle_of_confusion(1.0, 0.01)
    with pytest.raises(ValueError, match="`distance` > 0"):
        kf.circle_of_confusion([0.0, 1.0], 2.0)
