"""The exercise pipeline: release without drift or leaks, grading outcomes, solutions mirror animlib.

Parametrised over every spec in ``tests/exercise_specs/`` (one per assignment of
``solutions/``). The grading tests look only at outcomes, points per graded cell,
from ``tests/_grading.py``; all submissions of one assignment (solution, untouched
release, buggy variants) are graded in one run, cached per test worker, and kept
on one pytest-xdist worker by ``xdist_group``. See ``docs/authoring-exercises.md``.
"""

import importlib
import json
import pathlib
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import pytest

from _grading import score_notebook, score_notebooks
from animlib.release import REPO, list_assignments, nbgrader_env, normalize_file, normalize_notebook, release
from animlib.testing import assert_array_close
from exercise_specs import (
    CONCEPT_ANSWER,
    FORBIDDEN_IMPORT,
    HIDDEN_MARKERS,
    QUIZ_ANSWER,
    SOLUTION_MARKERS,
    answer_cells,
    apply_patch,
    cell_id,
    defined_functions,
    forbidden_imports,
    graded_points,
    load_specs,
    read_notebook,
    secret_lines,
    solution_namespace,
    split_regions,
    stated_total,
    visible_failures,
)

SPECS = load_specs()
SPEC_IDS = [spec.assignment for spec in SPECS]


def _grading_param(spec, *extra):
    """A parameter that keeps all grading of one assignment on one xdist worker."""
    return pytest.param(
        spec,
        *extra,
        id="-".join([spec.assignment, *(getattr(e, "name", str(e)) for e in extra)]),
        marks=[pytest.mark.slow, pytest.mark.xdist_group(f"grading-{spec.assignment}")],
    )


GRADING_SPECS = [_grading_param(spec) for spec in SPECS]
GRADING_VARIANTS = [_grading_param(spec, variant) for spec in SPECS for variant in spec.variants]
_GRADED = {}


@pytest.fixture
def graded(tmp_path_factory):
    """``graded(spec)`` -> ``{student: {grade_id: points}}`` for solution, release and variants (one run)."""

    def run(spec):
        if spec.assignment not in _GRADED:
            workdir = tmp_path_factory.mktemp(f"grade-{spec.assignment}")
            source = read_notebook(spec.source_path)
            submissions = {"solution": spec.source_path, "release": spec.release_path}
            for variant in spec.variants:
                path = workdir / f"{variant.name}.ipynb"
                path.write_text(json.dumps(apply_patch(source, variant.patch)), encoding="utf-8")
                submissions[variant.name] = path
            try:
                _GRADED[spec.assignment] = score_notebooks(
                    spec.assignment, submissions, workdir=workdir, notebook=spec.notebook.removesuffix(".ipynb")
                )
            except Exception as error:  # grade once: later tests report the same failure fast
                _GRADED[spec.assignment] = error
        result = _GRADED[spec.assignment]
        if isinstance(result, Exception):
            pytest.fail(f"grading {spec.assignment} failed: {result}")
        return result

    return run


def test_every_assignment_has_a_spec():
    """Each folder of solutions/ has a spec module, and each spec a solution notebook."""
    assert sorted(SPEC_IDS) == list_assignments()
    for spec in SPECS:
        assert spec.source_path.is_file(), f"missing {spec.source_path}"
        assert len(spec.variants) >= 3, f"{spec.assignment}: at least three buggy variants"
        names = [variant.name for variant in spec.variants]
        assert len(set(names)) == len(names), f"{spec.assignment}: variant names repeat"
        assert not {"solution", "release"} & set(names), "'solution' and 'release' are taken"


_REGENERATED = {}


def _selected_specs(request, test_name):
    """The specs whose ``test_name`` items this session runs (all of them unless ``-k`` deselects)."""
    chosen = {
        item.callspec.params["spec"].assignment
        for item in request.session.items
        if getattr(item, "originalname", None) == test_name and "spec" in getattr(item, "callspec", None).params
    }
    return [spec for spec in SPECS if spec.assignment in chosen] or SPECS


@pytest.fixture
def regenerated(tmp_path_factory, request):
    """The folder ``exercises/`` as regenerating the selected assignments in a scratch course gives it (one nbgrader run)."""
    if "root" not in _REGENERATED:
        root = tmp_path_factory.mktemp("release")
        shutil.copy2(REPO / "nbgrader_config.py", root / "nbgrader_config.py")
        for spec in _selected_specs(request, "test_release_matches_regeneration"):
            shutil.copytree(REPO / "solutions" / spec.assignment, root / "solutions" / spec.assignment)
        release(root=root)
        _REGENERATED["root"] = root
    return _REGENERATED["root"] / "exercises"


@pytest.mark.parametrize(
    "spec",
    [pytest.param(s, id=s.assignment, marks=[pytest.mark.slow, pytest.mark.xdist_group("release")]) for s in SPECS],
)
def test_release_matches_regeneration(spec, regenerated):
    """exercises/<assignment>/ is byte for byte what regenerating it from solutions/ gives."""
    fresh = regenerated / spec.assignment
    committed = REPO / "exercises" / spec.assignment
    fresh_files = sorted(p.relative_to(fresh) for p in fresh.rglob("*") if p.is_file())
    committed_files = sorted(p.relative_to(committed) for p in committed.rglob("*") if p.is_file())
    assert committed_files == fresh_files, "exercises/ lists other files than regeneration: run `make exercises`"
    for name in fresh_files:
        assert (committed / name).read_bytes() == (fresh / name).read_bytes(), (
            f"exercises/{spec.assignment}/{name} drifted from solutions/: run `make exercises`"
        )


@pytest.mark.parametrize("spec", SPECS, ids=SPEC_IDS)
def test_normalisation_removes_volatile_metadata(spec, tmp_path):
    """Outputs, execution counts and editor metadata added to a release notebook normalise away."""
    committed = spec.release_path.read_text(encoding="utf-8")
    notebook = json.loads(committed)
    notebook["metadata"]["widgets"] = {"state": {}}
    notebook["metadata"]["language_info"]["version"] = "3.11.2"
    for number, cell in enumerate(notebook["cells"]):
        cell["metadata"]["ExecuteTime"] = {"end_time": "2026-01-01"}
        if cell["cell_type"] == "code":
            cell["execution_count"] = number
            cell["outputs"] = [{"output_type": "stream", "name": "stdout", "text": "noise"}]
    path = tmp_path / spec.notebook
    path.write_text(json.dumps(notebook), encoding="utf-8")
    assert normalize_file(path) is True
    assert path.read_text(encoding="utf-8") == committed
    assert normalize_file(path) is False
    assert normalize_notebook(normalize_notebook(notebook)) == normalize_notebook(notebook)


def test_grading_rejects_unknown_assignment_and_notebook(tmp_path):
    """The grading entry points name what was wrong instead of grading nothing."""
    with pytest.raises(ValueError, match="assignment"):
        score_notebook("99_missing", tmp_path / "x.ipynb", workdir=tmp_path)
    spec = SPECS[0]
    with pytest.raises(ValueError, match="notebook"):
        score_notebook(spec.assignment, spec.source_path, workdir=tmp_path, notebook="no_such_notebook")
    with pytest.raises(ValueError, match="student ids"):
        score_notebooks(spec.assignment, {"bad id!": spec.source_path}, workdir=tmp_path)


@pytest.mark.parametrize("spec", SPECS, ids=SPEC_IDS)
def test_release_leaks_no_solution_or_hidden_test(spec):
    """No release notebook holds a solution or hidden-test marker, nor any line of their code."""
    assert spec.release_path.is_file(), f"missing {spec.release_path}: run `make exercises`"
    secrets = secret_lines(read_notebook(spec.source_path))
    assert secrets, "the source notebook should have solution and hidden-test code"
    for path in sorted((REPO / "exercises" / spec.assignment).rglob("*.ipynb")):
        text = "\n".join(cell["source"] for cell in read_notebook(path)["cells"])
        for marker in SOLUTION_MARKERS + HIDDEN_MARKERS:
            assert marker.lstrip("# ") not in text, f"{path.name} contains {marker!r}"
        released = {line.strip() for line in text.split("\n")}
        leaked = sorted(secrets & released)
        assert not leaked, f"{path.name} leaks instructor code: {leaked[:3]}"


@pytest.mark.parametrize("spec", SPECS, ids=SPEC_IDS)
def test_cells_and_points_are_consistent(spec):
    """Grade ids are unique, every graded cell has points, visible and hidden tests, and they add up to the stated total."""
    notebook = read_notebook(spec.source_path)
    ids = [cell_id(c) for c in notebook["cells"] if cell_id(c) is not None]
    assert len(ids) == len(set(ids)), f"duplicate grade_ids: {sorted({i for i in ids if ids.count(i) > 1})}"
    assert all(cell_id(c) for c in notebook["cells"]), "every cell carries nbgrader metadata with a grade_id"
    points = graded_points(notebook)
    assert points and all(p > 0 for p in points.values()), f"graded cells without points: {points}"
    assert sum(points.values()) == stated_total(notebook)
    for cell in notebook["cells"]:
        meta = cell["metadata"]["nbgrader"]
        if meta.get("grade"):
            assert cell["cell_type"] == "code" and meta["locked"] and not meta["solution"], cell_id(cell)
            visible, hidden = split_regions(cell["source"], HIDDEN_MARKERS)
            assert any("assert" in line for line in visible), f"{cell_id(cell)}: no visible test"
            assert any("assert" in line for line in hidden), f"{cell_id(cell)}: no hidden test"
    for grade_id, source in answer_cells(notebook).items():
        assert SOLUTION_MARKERS[0] in source and SOLUTION_MARKERS[1] in source, f"{grade_id}: no solution block"


@pytest.mark.parametrize("spec", SPECS, ids=SPEC_IDS)
def test_solution_mirrors_animlib(spec):
    """Every solution function agrees with the animlib function it mirrors on seeded random inputs."""
    notebook = read_notebook(spec.source_path)
    defined = {name for source in answer_cells(notebook).values() for name in defined_functions(source)}
    assert defined == set(spec.mirrors), "every solution function is mirrored, and only those"
    namespace = solution_namespace(notebook)
    for name, target in spec.mirrors.items():
        module_name, _, attribute = target.rpartition(".")
        reference = getattr(importlib.import_module(module_name), attribute)
        compare = spec.compare.get(name, lambda a, b: assert_array_close(a, b, rtol=1e-9, atol=1e-12))
        for seed in range(spec.trials):
            rng = np.random.default_rng(seed)
            args = spec.input_makers[name](rng)
            compare(np.asarray(namespace[name](*args)), np.asarray(reference(*args)))


@pytest.mark.parametrize("spec", GRADING_SPECS)
def test_solution_scores_full_points(spec, graded):
    """The solution notebook, graded as a submission, earns every point of every graded cell."""
    points = graded_points(read_notebook(spec.source_path))
    assert graded(spec)["solution"] == points


@pytest.mark.parametrize("spec", GRADING_SPECS)
def test_untouched_release_scores_zero(spec, graded):
    """The release as handed out is graded without crashing and earns 0 in every graded cell."""
    points = graded_points(read_notebook(spec.source_path))
    assert graded(spec)["release"] == {grade_id: 0.0 for grade_id in points}


@pytest.mark.parametrize(("spec", "variant"), GRADING_VARIANTS)
def test_buggy_variant_scores_expected_points(spec, variant, graded):
    """A realistic buggy submission earns exactly the expected points in every graded cell."""
    points = graded_points(read_notebook(spec.source_path))
    assert set(variant.expected) <= set(points), f"unknown graded cells {set(variant.expected) - set(points)}"
    expected = {grade_id: float(variant.expected.get(grade_id, full)) for grade_id, full in points.items()}
    assert graded(spec)[variant.name] == expected, variant.description


# variants that lose every point of some cell (the others need not fail a visible test)
VISIBLE_VARIANTS = [
    pytest.param(spec, variant, id=f"{spec.assignment}-{variant.name}")
    for spec in SPECS for variant in spec.variants if 0 in (float(p) for p in variant.expected.values())
]


@pytest.mark.parametrize("spec", SPECS, ids=SPEC_IDS)
def test_solution_passes_every_visible_test(spec):
    """The solution, run as a student runs the release's visible tests, fails none of them."""
    assert visible_failures(read_notebook(spec.source_path)) == {}


@pytest.mark.parametrize(("spec", "variant"), VISIBLE_VARIANTS)
def test_variant_that_scores_zero_fails_a_visible_test(spec, variant):
    """A variant that loses a whole cell fails a visible test the student can see, or its spec says why not."""
    zero = sorted(grade_id for grade_id, points in variant.expected.items() if points == 0)
    source = read_notebook(spec.source_path)
    patched = apply_patch(source, variant.patch)
    failed = visible_failures(patched)
    reason = variant.visible_miss or spec.visible_miss
    if reason == FORBIDDEN_IMPORT:
        assert forbidden_imports(patched), f"{variant.name} is said to import a forbidden module and does not"
    elif reason in (CONCEPT_ANSWER, QUIZ_ANSWER):
        concept = set(answer_cells(source)) & set(variant.patch)
        assert concept and all(grade_id.startswith("answer") for grade_id in concept), (
            f"{variant.name} is said to answer concept questions wrongly but patches {sorted(variant.patch)}"
        )
    if not reason:
        assert failed, (
            f"{variant.name} ({variant.description}) scores 0 in {zero} but passes every visible test: "
            "add a visible test that catches it, or give the spec's reason in visible_miss"
        )
    else:
        assert not failed, f"{variant.name} gives a reason in visible_miss but fails visibly: {failed}; drop the reason"


# --------------------------------------------------------------------------- nbgrader itself
# Instructors grade real submissions with nbgrader at the repository root, so the notebooks
# must grade the same there as with tests/_grading.py's engine. One child process runs
# nbgrader (through its Python API) over the solution and the release of every assignment.
_NBGRADER_RUNNER = r"""
import json, os, shutil, sys
from traitlets.config.loader import PyFileConfigLoader
from nbgrader.apps import NbGraderAPI
from nbgrader.api import Gradebook

jobs, template = json.loads(sys.argv[1]), sys.argv[2]
if not os.path.isfile(template):  # creating a gradebook runs `alembic heads`: do it once
    partial = f"{template}.{os.getpid()}.tmp"
    Gradebook("sqlite:///" + partial).close()
    os.replace(partial, template)
shutil.copyfile(template, "gradebook.db")
api = NbGraderAPI(config=PyFileConfigLoader("nbgrader_config.py", path=".").load_config())
scores, logs = {}, {}
for assignment, notebook in jobs.items():
    for step in (api.generate_assignment(assignment, force=True, create=True), api.autograde(assignment, "*", force=True, create=True)):
        logs.setdefault(assignment, []).append((step.get("log") or "")[-3000:] + (step.get("error") or ""))
    with Gradebook(api.coursedir.db_url) as gradebook:
        for student in ("solution", "release"):
            try:
                graded = gradebook.find_submission_notebook(notebook, assignment, student)
                scores.setdefault(assignment, {})[student] = {g.name: g.score for g in graded.grades}
            except Exception as error:
                scores.setdefault(assignment, {})[student] = repr(error)
json.dump({"scores": scores, "logs": logs}, open("nbgrader_scores.json", "w"))
"""
_NBGRADER = {}


@pytest.fixture
def nbgrader_graded(tmp_path_factory, request):
    """``{assignment: {"solution"|"release": {grade_id: points}}}`` from nbgrader autograde (one run)."""
    if "scores" not in _NBGRADER:
        course = tmp_path_factory.mktemp("nbgrader")
        shutil.copy2(REPO / "nbgrader_config.py", course / "nbgrader_config.py")
        jobs = {}
        for spec in _selected_specs(request, "test_nbgrader_autograde_agrees"):
            shutil.copytree(REPO / "solutions" / spec.assignment, course / "solutions" / spec.assignment)
            stem = spec.notebook.removesuffix(".ipynb")
            for student, path in (("solution", spec.source_path), ("release", spec.release_path)):
                folder = course / "submitted" / student / spec.assignment
                folder.mkdir(parents=True)
                shutil.copy2(path, folder / spec.notebook)
            jobs[spec.assignment] = stem
        template = pathlib.Path(tempfile.gettempdir()) / "animlib-empty-gradebook-nbgrader.db"
        done = subprocess.run(
            [sys.executable, "-c", _NBGRADER_RUNNER, json.dumps(jobs), str(template)],
            cwd=course, env=nbgrader_env(), capture_output=True, text=True,
        )
        output = course / "nbgrader_scores.json"
        assert done.returncode == 0 and output.is_file(), f"nbgrader failed:\n{done.stdout}\n{done.stderr[-4000:]}"
        _NBGRADER["scores"] = json.loads(output.read_text())
    return _NBGRADER["scores"]


@pytest.mark.parametrize(
    "spec",
    [pytest.param(s, id=s.assignment, marks=[pytest.mark.slow, pytest.mark.xdist_group("nbgrader")]) for s in SPECS],
)
def test_nbgrader_autograde_agrees(spec, nbgrader_graded):
    """nbgrader's own autograde gives the solution full points and the untouched release 0 in every graded cell."""
    points = graded_points(read_notebook(spec.source_path))
    result = nbgrader_graded["scores"][spec.assignment]
    log = "\n".join(nbgrader_graded["logs"][spec.assignment])[-3000:]
    assert result["solution"] == points, log
    assert result["release"] == {grade_id: 0.0 for grade_id in points}, log
