"""Tests for animlib.particles: collision laws, emitter sampling distributions, count
statistics, forces, ageing, and bad input."""

import dataclasses

import numpy as np
import pytest
from scipy import integrate, stats

from animlib import particles as P
from animlib.testing import assert_array_close

from _layout import assert_package_is_union_of_its_parts


def random_unit(rng, n=None):
    """Random unit vector(s)."""
    g = rng.normal(size=(3,) if n is None else (n, 3))
    return g / np.linalg.norm(g, axis=-1, keepdims=True)


# ----------------------------------------------------------------------- plane collisions
@pytest.mark.parametrize("e", [0.0, 0.3, 0.8, 1.0])
def test_plane_bounce_scales_normal_kinetic_energy_by_e_squared(e):
    """After a bounce the normal kinetic energy is e^2 times the incoming one (mu = 0)."""
    rng = np.random.default_rng(0)
    normal, point = random_unit(rng), rng.normal(size=3)
    n = 500
    positions = point - rng.uniform(0.01, 1, (n, 1)) * normal + rng.normal(size=(n, 3)) * 0.0
    tangent = rng.normal(size=(n, 3))
    tangent -= (tangent @ normal)[:, None] * normal
    vn_in = -rng.uniform(0.1, 5, n)
    velocities = tangent + vn_in[:, None] * normal
    _, v, hit = P.collide_plane(positions, velocities, point, normal, restitution=e)
    assert hit.all()
    vn_out = v @ normal
    mass = rng.uniform(0.5, 2, n)
    assert_array_close(0.5 * mass * vn_out**2, e**2 * 0.5 * mass * vn_in**2, rtol=1e-10, atol=1e-12)
    assert np.all(vn_out >= -1e-12)
    assert_array_close(v - vn_out[:, None] * normal, tangent, rtol=1e-10, atol=1e-12)


def test_plane_contact_point_is_on_the_segment_and_the_plane():
    """With previous positions the particle is moved back to where its path crossed the plane."""
    rng = np.random.default_rng(1)
    normal, point = random_unit(rng), rng.normal(size=3)
    n = 200
    before = point + rng.uniform(0.01, 1, (n, 1)) * normal + rng.normal(size=(n, 3))
    before += np.maximum(0, 0.05 - (before - point) @ normal)[:, None] * normal
    after = point - rng.uniform(0.01, 1, (n, 1)) * normal + rng.normal(size=(n, 3))
    after -= np.maximum(0, 0.05 + (after - point) @ normal)[:, None] * normal
    velocities = (after - before) / 0.1
    p, _, hit = P.collide_plane(after, velocities, point, normal, 0.5, 0.0, previous_positions=before)
    assert hit.all()
    assert np.max(np.abs((p - point) @ normal)) < 1e-12
    # on the segment: p - before is parallel to after - before, with fraction in [0, 1]
    seg = after - before
    fraction = np.einsum("ij,ij->i", p - before, seg) / np.einsum("ij,ij->i", seg, seg)
    assert np.all((fraction >= 0) & (fraction <= 1))
    assert_array_close(before + fraction[:, None] * seg, p, rtol=1e-10, atol=1e-12)


def test_no_particle_ends_behind_a_plane_during_a_simulation():
    """A fountain raining on a tilted floor and a wall never leaves a particle behind a plane."""
    rng = np.random.default_rng(2)
    planes = (P.Plane([0, 0, 0], [0.1, 0.05, 1.0]), P.Plane([0.6, 0, 0], [-1, 0, 0]))
    params = P.ParticleParams(
        emitters=(P.Emitter(shape="disc", center=[0, 0, 0.3], radius=0.1, mean_count=300,
                            count_variance=50, speed_mean=4, speed_variance=2, spread=0.6,
                            lifetime_mean=3.0),),
        planes=planes, restitution=0.7, friction=0.3, drag=0.05, wind=[1.0, 0, 0])
    state = P.ParticleState.empty()
    for _ in range(60):
        state = P.step(state, params, 1 / 30, rng)
        for plane in planes:
            d = (state.position - plane.point) @ plane.normal
            assert d.min() >= -1e-12
    assert state.n > 5000


def test_coulomb_friction_on_the_tangential_part():
    """Friction removes mu (1 + e) |v_n| of tangential speed, and stops sliding when that is more."""
    rng = np.random.default_rng(3)
    n, e, mu = 100, 0.5, 0.2
    vt = rng.uniform(2, 3, n)
    vn = -rng.uniform(0.1, 1, n)
    velocities = np.stack([vt, np.zeros(n), vn], axis=1)
    positions = np.stack([np.zeros(n), np.zeros(n), -0.01 * np.ones(n)], axis=1)
    _, v, _ = P.collide_plane(positions, velocities, [0, 0, 0], [0, 0, 1], e, mu)
    assert_array_close(v[:, 0], vt - mu * (1 + e) * np.abs(vn), rtol=1e-12)
    assert_array_close(v[:, 2], -e * vn, rtol=1e-12)
    _, v, _ = P.collide_plane(positions, velocities, [0, 0, 0], [0, 0, 1], e, 100.0)
    assert_array_close(v[:, :2], np.zeros((n, 2)), atol=1e-15)


def test_plane_collision_batch_equals_loop_and_leaves_inputs_alone():
    """Colliding a batch equals colliding each particle alone; inputs are not modified."""
    rng = np.random.default_rng(4)
    positions, velocities = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    prev = positions + rng.normal(size=(50, 3)) * 0.3
    copies = positions.copy(), velocities.copy(), prev.copy()
    normal, point = random_unit(rng), rng.normal(size=3) * 0.1
    p, v, hit = P.collide_plane(positions, velocities, point, normal, 0.6, 0.4, prev)
    for i in range(50):
        pi, vi, hi = P.collide_plane(positions[i:i + 1], velocities[i:i + 1], point, normal, 0.6, 0.4,
                                     prev[i:i + 1])
        assert_array_close(p[i:i + 1], pi, rtol=1e-12, atol=1e-14)
        assert_array_close(v[i:i + 1], vi, rtol=1e-12, atol=1e-14)
        assert hit[i] == hi[0]
    for a, b in zip((positions, velocities, prev), copies):
        assert np.array_equal(a, b)
    # particles that did not collide are untouched
    assert_array_close(p[~hit], positions[~hit])


# ----------------------------------------------------------------------- sphere collisions
def test_sphere_bounce_keeps_particles_outside_and_scales_normal_energy():
    """Particles inside a sphere are put on its surface with normal KE scaled by e^2."""
    rng = np.random.default_rng(5)
    center, radius, e = rng.normal(size=3), 1.5, 0.6
    n = 300
    directions = random_unit(rng, n)
    positions = center + directions * rng.uniform(0.5, 0.99, (n, 1)) * radius
    velocities = -directions * rng.uniform(0.5, 2, (n, 1)) + 0.3 * rng.normal(size=(n, 3))
    p, v, hit = P.collide_sphere(positions, velocities, center, radius, e)
    assert hit.all()
    assert_array_close(np.linalg.norm(p - center, axis=1), np.full(n, radius), rtol=1e-12)
    normals = (p - center) / radius
    vn_in = np.einsum("ij,ij->i", velocities, normals)
    vn_out = np.einsum("ij,ij->i", v, normals)
    approaching = vn_in < 0
    assert_array_close(vn_out[approaching] ** 2, e**2 * vn_in[approaching] ** 2, rtol=1e-10)
    assert_array_close(vn_out[~approaching], vn_in[~approaching], rtol=1e-12)


def test_sphere_contact_point_from_previous_position():
    """With a previous position outside, the contact is the segment's first sphere crossing."""
    rng = np.random.default_rng(6)
    n, radius = 100, 1.0
    start = random_unit(rng, n) * 2.0
    end = random_unit(rng, n) * 0.3
    p, _, hit = P.collide_sphere(end, end - start, [0, 0, 0], radius, 1.0, 0.0, start)
    assert hit.all()
    assert_array_close(np.linalg.norm(p, axis=1), np.ones(n), rtol=1e-12)
    seg = end - start
    t = np.einsum("ij,ij->i", p - start, seg) / np.einsum("ij,ij->i", seg, seg)
    assert_array_close(start + t[:, None] * seg, p, rtol=1e-9, atol=1e-12)
    # the first crossing: every point of the segment before it is outside
    for frac in (0.25, 0.5, 0.75, 0.99):
        inner = start + (frac * t)[:, None] * seg
        assert np.all(np.linalg.norm(inner, axis=1) >= radius - 1e-12)


# ----------------------------------------------------------------------- counts
def exact_count_moments(mean, variance):
    """Mean, variance and 4th central moment of floor(mean + var R + U), derived by quadrature."""
    ks = np.arange(int(np.floor(mean - variance)) - 1, int(np.ceil(mean + variance)) + 2)
    pmf = np.array([
        integrate.quad(lambda x: max(0.0, 1 - abs(x - k)), mean - variance, mean + variance,
                       points=[k - 1, k, k + 1], limit=200)[0] / (2 * variance)
        for k in ks
    ])
    mu = np.sum(ks * pmf)
    var = np.sum((ks - mu) ** 2 * pmf)
    mu4 = np.sum((ks - mu) ** 4 * pmf)
    return pmf.sum(), mu, var, mu4


@pytest.mark.parametrize("mean,variance", [(7.3, 4.6), (40.0, 10.0), (3.2, 1.7)])
def test_generated_counts_have_the_requested_mean_and_variance(mean, variance):
    """Counts mean + Rand() var have mean `mean` and variance var^2/3 plus the rounding's share."""
    rng = np.random.default_rng(7)
    n = 20000
    counts = np.array([P.particle_count(mean, variance, rng) for _ in range(n)])
    total, mu, var, mu4 = exact_count_moments(mean, variance)
    assert total == pytest.approx(1.0, abs=1e-9)
    assert mu == pytest.approx(mean, abs=1e-9)  # stochastic rounding keeps the mean
    rounding = integrate.quad(lambda x: (x % 1) * (1 - x % 1), mean - variance, mean + variance,
                              limit=200)[0] / (2 * variance)
    assert var == pytest.approx(variance**2 / 3 + rounding, rel=1e-6)
    # sampling distribution: 4.5 standard errors (a failure chance of about 1e-5 each)
    assert abs(counts.mean() - mean) < 4.5 * np.sqrt(var / n)
    assert abs(counts.var(ddof=1) - var) < 4.5 * np.sqrt((mu4 - var**2 * (n - 3) / (n - 1)) / n)


def test_per_screen_area_count_scales_with_area():
    """The per-screen-area variant multiplies the mean by the area."""
    rng = np.random.default_rng(8)
    n, area, mean, variance = 5000, 3.5, 4.0, 2.0
    counts = np.array([P.particle_count(mean, variance, rng, screen_area=area) for _ in range(n)])
    sigma = np.sqrt((variance * area) ** 2 / 3 + 0.25)
    assert abs(counts.mean() - mean * area) < 4.5 * sigma / np.sqrt(n)


def test_negative_variance_raises_everywhere():
    """A negative emitter-rate variance raises before anything is simulated."""
    with pytest.raises(ValueError, match="`variance` >= 0"):
        P.particle_count(10.0, -1.0, rng=0)
    with pytest.raises(ValueError, match="`count_variance` >= 0"):
        P.Emitter(mean_count=10, count_variance=-2)
    with pytest.raises(ValueError, match="`variance` >= 0"):
        P.reeves_random(1.0, -0.1, rng=0)
    with pytest.raises(ValueError, match="`speed_variance` >= 0"):
        P.Emitter(speed_variance=-1)


# ----------------------------------------------------------------------- emitter shapes
def test_disc_samples_are_uniform_in_area_and_in_the_plane():
    """Disc samples lie in the disc's plane, with r^2 / R^2 uniform on [0, 1] (KS test)."""
    rng = np.random.default_rng(9)
    center, normal, radius = rng.normal(size=3), random_unit(rng), 0.7
    p = P.sample_disc(4000, center, normal, radius, rng)
    assert np.max(np.abs((p - center) @ normal)) < 1e-12
    r2 = np.sum((p - center) ** 2, axis=1) / radius**2
    assert stats.kstest(r2, "uniform").pvalue > 1e-3


def test_sphere_samples_are_uniform_on_the_surface():
    """By Archimedes, z on a uniformly sampled sphere is uniform on [-R, R] (KS test)."""
    rng = np.random.default_rng(10)
    p, normals = P.sample_sphere(4000, [1, 2, 3], 2.0, rng)
    assert_array_close(p, np.array([1, 2, 3]) + 2.0 * normals)
    assert stats.kstest((p[:, 2] - 3 + 2) / 4, "uniform").pvalue > 1e-3
    assert stats.kstest((p[:, 0] - 1 + 2) / 4, "uniform").pvalue > 1e-3


def test_mesh_surface_sampling_is_area_weighted():
    """A square cut into unequal triangles is sampled uniformly (x and y uniform, KS test)."""
    rng = np.random.default_rng(11)
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.15, 0.8, 0]], float)
    F = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    p, normals = P.sample_mesh_surface(6000, V, F, rng)
    assert stats.kstest(p[:, 0], "uniform").pvalue > 1e-3
    assert stats.kstest(p[:, 1], "uniform").pvalue > 1e-3
    assert_array_close(normals, np.tile([0.0, 0.0, 1.0], (6000, 1)))
    # the number of samples in each triangle follows its area fraction (chi-square test)
    areas = np.array([0.4, 0.425, 0.1, 0.075])
    counts = []
    for a, b, c in V[F][:, :, :2]:
        m = np.stack([b - a, c - a], axis=1)
        lam = np.linalg.solve(m, (p[:, :2] - a).T).T
        counts.append(np.sum((lam >= 0).all(axis=1) & (lam.sum(axis=1) <= 1)))
    assert sum(counts) == 6000
    assert stats.chisquare(counts, 6000 * areas).pvalue > 1e-3


def test_cone_directions_are_uniform_on_the_cap():
    """Cone directions have cos(theta) uniform on [cos alpha, 1] around the axis."""
    rng = np.random.default_rng(12)
    axis, alpha = random_unit(rng), 0.8
    d = P.sample_cone(4000, axis, alpha, rng)
    assert_array_close(np.linalg.norm(d, axis=1), np.ones(4000))
    c = d @ axis
    assert stats.kstest((c - np.cos(alpha)) / (1 - np.cos(alpha)), "uniform").pvalue > 1e-3


def test_emit_assigns_attributes_within_reeves_ranges():
    """Every emitted attribute lies in mean +- variance and velocities point along the cone."""
    rng = np.random.default_rng(13)
    e = P.Emitter(shape="sphere", center=[0, 0, 1], radius=0.5, direction=None, spread=0.0,
                  speed_mean=3, speed_variance=1, size_mean=0.1, size_variance=0.05,
                  lifetime_mean=2, lifetime_variance=0.5, colour_mean=[1, 0.5, 0],
                  colour_variance=0.1, transparency_mean=0.2, transparency_variance=0.1, mass=0.3)
    s = P.emit(e, 1000, rng).validate()
    speed = np.linalg.norm(s.velocity, axis=1)
    assert speed.min() >= 2 - 1e-12 and speed.max() <= 4 + 1e-12
    outward = (s.position - [0, 0, 1]) / 0.5
    assert_array_close(s.velocity / speed[:, None], outward, rtol=1e-9, atol=1e-12)
    assert np.all(np.abs(s.lifetime - 2) <= 0.5) and np.all(np.abs(s.size - 0.1) <= 0.05)
    assert np.all(np.abs(s.colour - [1, 0.5, 0]) <= 0.1 + 1e-12)
    assert np.all(s.age == 0) and np.all(s.mass == 0.3)


# ----------------------------------------------------------------------- motion, ageing, forces
def test_projectile_matches_the_closed_form_of_symplectic_euler():
    """Under gravity alone n steps give x0 + n h v0 + h^2 g n(n+1)/2 exactly."""
    rng = np.random.default_rng(14)
    s = P.emit(P.Emitter(direction=None, speed_mean=5, lifetime_mean=100), 50, rng)
    params = P.ParticleParams()
    h, n = 0.02, 40
    state = s
    for _ in range(n):
        state = P.step(state, params, h)
    expected = s.position + n * h * s.velocity + h * h * P.GRAVITY * n * (n + 1) / 2
    assert_array_close(state.position, expected, rtol=1e-12, atol=1e-12)
    assert state.time == pytest.approx(n * h)


def test_particles_die_at_their_lifetime_and_ages_advance():
    """Each step removes the particles with age >= lifetime before moving, then adds h to the ages."""
    rng = np.random.default_rng(15)
    s = P.emit(P.Emitter(lifetime_mean=1.0, lifetime_variance=0.5), 400, rng)
    lifetimes = s.lifetime.copy()
    h = 0.1
    params = P.ParticleParams(gravity=[0, 0, 0])
    age = 0.0
    for _ in range(20):
        expected = int(np.sum(age < lifetimes))
        s = P.step(s, params, h)
        assert s.n == expected
        age += h
        assert_array_close(s.age, np.full(s.n, age), rtol=1e-12)
        assert np.all(s.age - h < s.lifetime)
    assert s.n == 0


def test_drag_reaches_the_terminal_velocity():
    """With drag k the velocity tends to wind + m g / k."""
    rng = np.random.default_rng(16)
    s = P.emit(P.Emitter(direction=None, speed_mean=10, lifetime_mean=1e3, mass=0.5), 20, rng)
    params = P.ParticleParams(drag=2.0, wind=[1.0, -2.0, 0.5])
    for _ in range(400):
        s = P.step(s, params, 0.01)
    terminal = np.array([1.0, -2.0, 0.5]) + 0.5 * P.GRAVITY / 2.0
    assert_array_close(s.velocity, np.tile(terminal, (20, 1)), rtol=1e-6, atol=1e-6)


def test_turbulence_is_seeded_smooth_and_divergence_free():
    """The turbulence field repeats with its seed, has zero divergence and the requested RMS."""
    rng = np.random.default_rng(17)
    f1 = P.make_turbulence(1.5, 0.4, n_modes=32, frequency=2.0, rng=5)
    f2 = P.make_turbulence(1.5, 0.4, n_modes=32, frequency=2.0, rng=5)
    x = rng.uniform(-2, 2, (300, 3))
    assert_array_close(P.turbulence(f1, x, 0.3), P.turbulence(f2, x, 0.3))
    eps = 1e-5
    div = sum((P.turbulence(f1, x + eps * np.eye(3)[i], 0.3)[:, i]
               - P.turbulence(f1, x - eps * np.eye(3)[i], 0.3)[:, i]) / (2 * eps) for i in range(3))
    scale = 1.5 * 2 * np.pi / 0.4
    assert np.max(np.abs(div)) < 1e-6 * scale
    big = rng.uniform(-20, 20, (20000, 3))
    rms = np.sqrt(np.mean(np.sum(P.turbulence(f1, big, 0.0) ** 2, axis=1)))
    assert rms == pytest.approx(1.5, rel=0.1)


def test_step_keeps_the_input_state_unchanged():
    """step returns a new state and never writes into the old one."""
    rng = np.random.default_rng(18)
    s = P.emit(P.Emitter(direction=None, speed_mean=3), 100, rng)
    s = dataclasses.replace(s, position=s.position - [0, 0, 0.05])
    before = {f.name: np.copy(getattr(s, f.name)) for f in dataclasses.fields(s)}
    params = P.ParticleParams(planes=(P.Plane(),), spheres=(P.Sphere([0, 0, 0.5], 0.2),),
                              colour_rate=[-0.1, 0, 0], size_rate=0.1, transparency_rate=0.5)
    P.step(s, params, 0.05, rng)
    for name, value in before.items():
        assert np.array_equal(getattr(s, name), value), name


# ----------------------------------------------------------------------- bad input
def test_bad_input_raises_clear_errors():
    """Bad dt, masses, states, meshes and collision parameters raise errors naming the argument."""
    rng = np.random.default_rng(19)
    s = P.emit(P.Emitter(), 5, rng)
    params = P.ParticleParams()
    for dt in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="`dt`"):
            P.step(s, params, dt)
    with pytest.raises(ValueError, match="`mass`"):
        P.Emitter(mass=0.0)
    with pytest.raises(ValueError, match="`state.mass` > 0"):
        P.step(dataclasses.replace(s, mass=np.zeros(5)), params, 0.1)
    bad = s.position.copy()
    bad[2, 1] = np.inf
    with pytest.raises(ValueError, match="`state.position` to be finite"):
        P.step(dataclasses.replace(s, position=bad), params, 0.1)
    V = np.eye(3)
    with pytest.raises(ValueError, match="`faces` to index 3 items"):
        P.Emitter(shape="mesh", vertices=V, faces=[[0, 1, 3]])
    with pytest.raises(ValueError, match="`faces` to have non-zero area"):
        P.sample_mesh_surface(10, np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]]), [[0, 1, 2]], rng)
    with pytest.raises(ValueError, match="`restitution` <= 1"):
        P.collide_plane(s.position, s.velocity, [0, 0, 0], [0, 0, 1], restitution=1.5)
    with pytest.raises(ValueError, match="`normal` to be a non-zero vector"):
        P.Plane([0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="`shape`"):
        P.Emitter(shape="cube")
    with pytest.raises(ValueError, match="`screen_area`"):
        P.ParticleParams(emitters=(P.Emitter(per_area=True),))


def test_detection_and_response_building_blocks():
    """detect_plane_collision is the sheet's sign test; collision_response is collide_plane's velocity law."""
    rng = np.random.default_rng(20)
    positions, velocities = rng.normal(size=(300, 3)), rng.normal(size=(300, 3))
    normal, point = rng.normal(size=3) * 3, rng.normal(size=3) * 0.2
    hit = P.detect_plane_collision(positions, point, normal)
    assert np.array_equal(hit, np.einsum("ij,j->i", positions - point, normal) < 0)
    _, v, hit2 = P.collide_plane(positions, velocities, point, normal, 0.4, 0.3)
    assert np.array_equal(hit, hit2)
    unit = normal / np.linalg.norm(normal)
    assert_array_close(v[hit], P.collision_response(velocities[hit], normal, 0.4, 0.3), rtol=1e-12)
    per_row = np.tile(unit, (hit.sum(), 1)) * rng.uniform(0.5, 2, (hit.sum(), 1))
    assert_array_close(P.collision_response(velocities[hit], per_row, 0.4, 0.3), v[hit], rtol=1e-12)
    leaving = velocities @ unit >= 0
    assert_array_close(P.collision_response(velocities[leaving], unit, 0.4, 0.3), velocities[leaving])
    with pytest.raises(ValueError, match="`normals` to be non-zero"):
        P.collision_response(velocities[:2], np.zeros((2, 3)))
    with pytest.raises(ValueError, match="`friction` >= 0"):
        P.collision_response(velocities, unit, 0.5, -0.1)


def test_bounce_off_plane_is_collide_plane_without_the_mask():
    """bounce_off_plane returns collide_plane's positions and velocities."""
    rng = np.random.default_rng(21)
    positions, velocities, prev = rng.normal(size=(3, 80, 3))
    a = P.collide_plane(positions, velocities, [0, 0, 0.1], [0.2, 0, 1], 0.3, 0.1, prev)
    b = P.bounce_off_plane(positions, velocities, [0, 0, 0.1], [0.2, 0, 1], 0.3, 0.1, prev)
    assert_array_close(b[0], a[0])
    assert_array_close(b[1], a[1])


def test_collide_plane_leaves_nobody_behind_a_tilted_plane_by_the_detection_test():
    """After collide_plane, detect_plane_collision finds no particle behind random tilted planes (one formula)."""
    rng = np.random.default_rng(77)
    behind = 0
    for _ in range(100):
        normal, point = rng.normal(size=3), 3.0 * rng.normal(size=3)
        positions = 5.0 * rng.normal(size=(500, 3))
        velocities = rng.normal(size=(500, 3))
        for previous in (None, positions + rng.normal(size=(500, 3))):
            moved, _, hit = P.collide_plane(positions, velocities, point, normal, 0.5, 0.2,
                                            previous_positions=previous)
            assert hit.any()
            behind += int(P.detect_plane_collision(moved, point, normal).sum())
    assert behind == 0


def test_state_functions_name_the_broken_field():
    """concatenate_states / select / remove_dead refuse a NaN field naming `first.x`, `state.x`."""
    a = P.emit(P.Emitter(), 3, rng=0)
    bad = dataclasses.replace(a, age=np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match=r"`second\.age`"):
        P.concatenate_states(a, bad)
    with pytest.raises(ValueError, match=r"`first\.age`"):
        P.concatenate_states(bad, a)
    with pytest.raises(ValueError, match=r"`state\.age`"):
        P.select(bad, [True, True, False])
    with pytest.raises(ValueError, match=r"`state\.age`"):
        P.remove_dead(bad)
    with pytest.raises(TypeError, match="`state`"):
        P.remove_dead(None)


def test_seeds_sizes_turbulence_and_acceleration_are_checked():
    """A float seed, a NaN size, a NaN turbulence mode or mass is refused by name."""
    with pytest.raises(TypeError, match="`rng`"):
        P.sample_sphere(3, [0.0, 0.0, 0.0], 1.0, rng=0.5)
    with pytest.raises(ValueError, match="`size`"):
        P.reeves_random(1.0, 0.5, size=np.nan, rng=0)
    with pytest.raises(TypeError, match="`size`"):
        P.reeves_random(1.0, 0.5, size=2.5, rng=0)
    field_ = P.make_turbulence(1.0, 0.5, rng=0)
    with pytest.raises(ValueError, match="`phases`"):
        dataclasses.replace(field_, phases=np.full(field_.phases.shape, np.nan))
    with pytest.raises(ValueError, match="`mass`"):
        P.particle_acceleration(np.zeros((1, 3)), np.zeros((1, 3)), [np.nan], P.ParticleParams())
    with pytest.raises(ValueError, match="`velocities`"):
        P.particle_acceleration(np.zeros((2, 3)), np.zeros((1, 3)), [1.0, 1.0], P.ParticleParams())


def test_reeves_random_size_forms_agree():
    """size given as an int, a tuple or a NumPy integer draws the same numbers."""
    a = P.reeves_random(0.0, 1.0, size=4, rng=3)
    assert_array_close(P.reeves_random(0.0, 1.0, size=(4,), rng=3), a, atol=0)
    assert_array_close(P.reeves_random(0.0, 1.0, size=np.int64(4), rng=3), a, atol=0)


# ----------------------------------------------------------------------- package layout
def test_the_package_is_the_union_of_its_parts():
    """Each public name is defined in exactly one documented submodule, and the package re-exports exactly those."""
    from animlib import simulation

    assert_package_is_union_of_its_parts(P, "chapter 5", reexported={"GRAVITY"})
    assert P.GRAVITY is simulation.GRAVITY               # the one GRAVITY, re-exported
