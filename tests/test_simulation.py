"""The one simulation contract (animlib.simulation) and the one vocabulary (animlib.errors)."""

import ast
import dataclasses
import pathlib
import warnings

import numpy as np
import pytest

import animlib
from animlib import cloth, errors, integrators, particles, rvo, simulation

ROOT = pathlib.Path(animlib.__file__).parent


@dataclasses.dataclass(frozen=True)
class _Walker:
    position: np.ndarray


def _walk(state, params, dt, rng=None):
    step = params * dt if rng is None else params * dt * rng.uniform(0.5, 1.5)
    return _Walker(state.position + step)


def test_record_every_keeps_the_first_and_every_kth_state_and_the_final_one():
    """record_every=3 over 10 steps keeps states 0, 3, 6, 9 and the final state 10; times are k dt."""
    run = simulation.simulate(_walk, _Walker(np.zeros(2)), 1.0, 0.5, 10, record_every=3)
    assert run.times.tolist() == [0.0, 1.5, 3.0, 4.5]
    np.testing.assert_allclose(run.stack("position")[:, 0], run.times)
    np.testing.assert_allclose(run.final.position, [5.0, 5.0])
    assert run.n_steps == 10 and len(run) == 4 and run.observed is None


def test_observe_sees_every_step_and_until_stops_early():
    """observe runs on the start and after every step; until stops after the first step where it holds."""
    run = simulation.simulate(_walk, _Walker(np.zeros(1)), 1.0, 1.0, 100, observe=lambda s: s.position[0],
                              until=lambda s: s.position[0] >= 7.0)
    assert run.n_steps == 7
    assert run.observed.tolist() == [float(k) for k in range(8)]


def test_an_int_seed_gives_one_generator_for_the_whole_run():
    """rng=seed reproduces the run, and it equals stepping by hand with one Generator."""
    one = simulation.simulate(_walk, _Walker(np.zeros(1)), 1.0, 0.1, 20, rng=7).final.position
    gen, state = np.random.default_rng(7), _Walker(np.zeros(1))
    for _ in range(20):
        state = _walk(state, 1.0, 0.1, gen)
    np.testing.assert_array_equal(one, state.position)
    assert not np.array_equal(one, simulation.simulate(_walk, _Walker(np.zeros(1)), 1.0, 0.1, 20, rng=8).final.position)


def test_divergence_is_located_and_stability_warns_once():
    """A DivergenceError from a step gets its step and time; a StabilityWarning shows once per run."""
    def bad(state, params, dt):
        warnings.warn("too big", errors.StabilityWarning)
        if state.position[0] >= 2:
            raise errors.DivergenceError("`position` became non-finite", quantity="position")
        return _walk(state, params, dt)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(errors.DivergenceError, match=r"step 3 of 9 \(t = 1\.5 s\)") as info:
            simulation.simulate(bad, _Walker(np.zeros(1)), 2.0, 0.5, 9)
    assert info.value.step == 3 and info.value.quantity == "position"
    assert sum(issubclass(w.category, errors.StabilityWarning) for w in caught) == 1


def test_bad_arguments_are_named():
    """Non-callable steps, bad dt, n_steps and record_every raise errors naming the argument."""
    state = _Walker(np.zeros(1))
    with pytest.raises(TypeError, match="`step`"):
        simulation.simulate(None, state, 1.0, 0.1, 3)
    with pytest.raises(TypeError, match="`observe`"):
        simulation.simulate(_walk, state, 1.0, 0.1, 3, observe=3)
    with pytest.raises(ValueError, match="`dt`"):
        simulation.simulate(_walk, state, 1.0, 0.0, 3)
    with pytest.raises(ValueError, match="`n_steps`"):
        simulation.simulate(_walk, state, 1.0, 0.1, -1)
    with pytest.raises(ValueError, match="`record_every`"):
        simulation.simulate(_walk, state, 1.0, 0.1, 3, record_every=0)
    with pytest.raises(ValueError, match="`name`"):
        simulation.simulate(_walk, state, 1.0, 0.1, 3).stack("velocity")


def test_every_chapter_simulate_returns_a_trajectory_in_the_same_argument_order():
    """particles, rvo and cloth take (step, state, params, dt, n_steps) and return a Trajectory."""
    p_run = particles.simulate(particles.step, particles.ParticleState.empty(),
                               particles.ParticleParams(emitters=(particles.Emitter(mean_count=3),)), 0.1, 4, rng=0)
    state = rvo.make_state([[0.0, 0.0], [10.0, 0.5]], [[10.0, 0.0], [0.0, 0.5]], radii=1.0)
    r_run = rvo.simulate(rvo.orca_step, state, rvo.Params(), rvo.CIRCLE_TIME_STEP, 4)
    c_state, c_params = cloth.build_grid_cloth((3, 3), pinned="top_corners")
    c_run = cloth.simulate(cloth.implicit_step, c_state, c_params, 0.01, 4, record_every=2)
    for run in (p_run, r_run, c_run):
        assert isinstance(run, simulation.Trajectory) and run.n_steps == 4
    assert r_run.observed.shape == (5,) and r_run.stack("positions").shape == (5, 2, 2)
    assert c_run.stack("positions").shape == (3, 9, 3)


def test_one_gravity_read_only_and_copied_on_input():
    """GRAVITY is one read-only array shared by the chapters; parameters copy it."""
    assert particles.GRAVITY is simulation.GRAVITY and cloth.GRAVITY is simulation.GRAVITY
    assert not simulation.GRAVITY.flags.writeable
    with pytest.raises(ValueError):
        simulation.GRAVITY[2] = 0.0
    g = np.array([0.0, 0.0, -1.0])
    p = particles.ParticleParams(gravity=g)
    g[2] = 5.0
    assert p.gravity[2] == -1.0
    _, c = cloth.build_grid_cloth((3, 3), gravity=g)
    assert c.gravity is not g and c.gravity[2] == 5.0 and not c.gravity.flags.writeable


def test_cloth_params_hold_no_stale_derived_data():
    """dataclasses.replace(params, stiffness=4k) halves the critical step (omega ~ sqrt k): nothing stale."""
    _, params = cloth.build_grid_cloth((5, 5), pinned="top_corners", damping=0.0)
    stiffer = dataclasses.replace(params, stiffness=4.0 * params.stiffness)
    ratio = cloth.critical_time_step("symplectic", params) / cloth.critical_time_step("symplectic", stiffer)
    assert abs(ratio - 2.0) < 1e-6
    assert cloth.precompute(stiffer) is cloth.precompute(params)  # same springs: the topology is shared
    assert not any(f.name in ("incidence", "pattern", "omega_max", "colors") for f in dataclasses.fields(cloth.Params))
    with pytest.raises(ValueError):
        params.stiffness[0] = 1.0


def test_critical_time_step_takes_the_method_first_everywhere():
    """integrators and cloth agree on a single undamped spring: h_c = 2 sqrt(M/K) = 2 / omega."""
    m, k = 0.5, 8.0
    p = cloth.make_params([[0.0, 0, 0], [0, 0, -1]], [[0, 1]], mass=m, stiffness=k, pinned=[0])
    expected = integrators.critical_time_step("symplectic_euler", np.sqrt(k / m))
    assert np.isclose(cloth.critical_time_step("symplectic", p), expected)
    assert np.isclose(cloth.critical_time_step(cloth.symplectic_step, p), expected)
    with pytest.raises(ValueError, match="`method`"):
        cloth.critical_time_step(p, "symplectic")


def _classes_defined(path):
    tree = ast.parse(path.read_text())
    return [node.name for node in ast.walk(tree) if isinstance(node, ast.ClassDef)
            and not node.name.startswith("_")  # private control flow that never escapes
            and any(getattr(b, "id", getattr(b, "attr", "")).endswith(("Warning", "Error", "Exception"))
                    for b in node.bases)]


# The tools (grader, release, cli) are not chapters; they keep their own error types.
_TOOLS = ("grader", "release.py", "cli.py", "testing.py")


def _library_files():
    return [p for p in sorted(ROOT.rglob("*.py")) if not any(t in p.parts for t in _TOOLS)]


def test_warnings_and_errors_are_defined_only_in_animlib_errors():
    """No chapter module defines its own public warning or exception class (one vocabulary)."""
    offenders = {}
    for path in _library_files():
        if path.name == "errors.py":
            continue
        found = _classes_defined(path)
        if found:
            offenders[str(path.relative_to(ROOT))] = found
    assert not offenders, offenders


def test_no_chapter_imports_tqdm_directly():
    """Every progress bar goes through animlib._progress."""
    def imports_tqdm(path):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "tqdm" for a in node.names):
                return True
            if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "tqdm":
                return True
        return False

    users = [str(p.relative_to(ROOT)) for p in _library_files() if p.name != "_progress.py" and imports_tqdm(p)]
    assert not users, users
