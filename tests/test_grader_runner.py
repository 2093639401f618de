"""`animlib grade` / `animlib check` end to end: gradebook, feedback, resume, parallel, Dask."""

import json
import os
import pathlib
import subprocess
import sys

import pytest

from animlib.cli import main
from animlib.grader.runner import JOURNAL, grade_assignment
from grader_fixtures import build

REPO = pathlib.Path(__file__).resolve().parents[1]


def _submissions(n, rng_seed=0):
    import random

    rng = random.Random(rng_seed)
    subs = {}
    for i in range(n):
        kind = rng.choice(["solved", "release", "half"])
        nb = build.solved_notebook() if kind != "release" else build.release_notebook()
        if kind == "half":
            nb.cells[4].source = "def rotate_z(points, angle):\n    return points"
        subs[f"student{i:02d}"] = nb
    return subs


def _expected(nb):
    return {"solved": 6.0, "release": 0.0}.get("solved" if "BEGIN" not in json.dumps(nb) else "x")


def _gradebook_scores(course):
    os.environ["PATH"] = os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"]
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        return {s.student.id: s.score for s in gb.assignment_submissions(build.ASSIGNMENT)}


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    root = tmp_path_factory.mktemp("course")
    subs = _submissions(5)
    subs["broken"] = b"\x00not json"
    build.write_course(root, subs)
    summary = grade_assignment(root, build.ASSIGNMENT, progress=False)
    return root, summary


def test_grades_land_in_nbgraders_gradebook(course):
    """Scores in gradebook.db (read back with nbgrader's API) equal the engine's."""
    root, summary = course
    assert not summary["failed"] and len(summary["graded"]) == 6
    assert _gradebook_scores(root) == pytest.approx(summary["scores"])
    assert summary["scores"]["broken"] == 0.0


def test_feedback_and_autograded_never_contain_hidden_tests(course):
    """No file under feedback/ or autograded/ contains hidden test code or its markers."""
    root, _ = course
    files = [p for p in (root / "feedback").rglob("*") if p.is_file()]
    files += [p for p in (root / "autograded").rglob("*.ipynb")]
    assert len(files) >= 18
    for path in files:
        text = path.read_text(errors="replace")
        assert "HIDDEN-SECRET" not in text and "BEGIN HIDDEN" not in text, path
        assert "default_rng(7)" not in text, path
    feedback = json.loads((root / "feedback" / "student00" / build.ASSIGNMENT /
                           f"{build.NOTEBOOK}.json").read_text())
    assert {t["grade_id"] for t in feedback["tests"]} == {"test_normalize", "test_rotate_z",
                                                          "test_dot_answer"}


@pytest.mark.slow
def test_nbgrader_generate_feedback_from_our_autograded_has_no_hidden_tests(tmp_path):
    """Even nbgrader's own feedback (rendered from our autograded/) shows no hidden tests."""
    root = build.write_course(tmp_path, {"student00": build.solved_notebook()})
    grade_assignment(root, build.ASSIGNMENT, progress=False)
    env = dict(os.environ, PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    out = subprocess.run([sys.executable, "-m", "nbgrader", "generate_feedback", build.ASSIGNMENT,
                          "--student", "student00", "--force"],
                         cwd=root, env=env, capture_output=True, text=True, timeout=120)
    page = root / "feedback" / "student00" / build.ASSIGNMENT / f"{build.NOTEBOOK}.html"
    assert out.returncode == 0, out.stderr[-2000:]
    text = page.read_text()
    assert "HIDDEN-SECRET" not in text and "BEGIN HIDDEN" not in text


def test_resume_skips_finished_and_regrades_changed(course):
    """A rerun grades nothing new; a changed or lost-journal submission is regraded."""
    root, first = course
    again = grade_assignment(root, build.ASSIGNMENT, progress=False)
    assert again["graded"] == [] and sorted(again["skipped"]) == sorted(first["graded"])
    (root / "autograded" / "student01" / build.ASSIGNMENT / JOURNAL).unlink()
    target = root / "submitted" / "student02" / build.ASSIGNMENT / f"{build.NOTEBOOK}.ipynb"
    target.write_text(json.dumps(build.release_notebook()))
    third = grade_assignment(root, build.ASSIGNMENT, progress=False)
    assert sorted(third["graded"]) == ["student01", "student02"]
    assert third["scores"]["student02"] == 0.0
    assert _gradebook_scores(root) == pytest.approx(third["scores"])


def test_interrupted_run_loses_no_grade(tmp_path):
    """A run stopped after some submissions keeps their grades; the rerun grades only the rest."""
    build.write_course(tmp_path, _submissions(4, 3))
    done = grade_assignment(tmp_path, build.ASSIGNMENT, students=["student00", "student01"],
                            progress=False)
    assert sorted(done["graded"]) == ["student00", "student01"]
    rest = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False)
    assert sorted(rest["graded"]) == ["student02", "student03"]
    assert sorted(rest["skipped"]) == ["student00", "student01"]
    assert len(_gradebook_scores(tmp_path)) == 4


@pytest.mark.slow
def test_parallel_equals_serial(tmp_path):
    """Two worker processes give exactly the serial results (scores and per-test messages)."""
    subs = _submissions(6, 5)
    serial_root, parallel_root = tmp_path / "serial", tmp_path / "parallel"
    build.write_course(serial_root, subs)
    build.write_course(parallel_root, subs)
    serial = grade_assignment(serial_root, build.ASSIGNMENT, progress=False)
    parallel = grade_assignment(parallel_root, build.ASSIGNMENT, workers=2, progress=False)
    assert serial["scores"] == parallel["scores"]
    for student in subs:
        a = json.loads((serial_root / "autograded" / student / build.ASSIGNMENT / JOURNAL).read_text())
        b = json.loads((parallel_root / "autograded" / student / build.ASSIGNMENT / JOURNAL).read_text())
        strip = lambda r: [(t["grade_id"], t["points"], t["message"]) for t in r["results"]["vecops"]["tests"]]  # noqa: E731
        assert strip(a) == strip(b)


@pytest.mark.slow
def test_dask_local_cluster_grades_twenty_submissions(tmp_path):
    """A Dask LocalCluster of 2 worker processes grades 22 submissions like the serial run."""
    from distributed import Client, LocalCluster

    subs = _submissions(22, 9)
    build.write_course(tmp_path / "dask", subs)
    build.write_course(tmp_path / "serial", subs)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        result = grade_assignment(tmp_path / "dask", build.ASSIGNMENT, scheduler=client,
                                  progress=False)
        address_run = grade_assignment(tmp_path / "dask", build.ASSIGNMENT,
                                       scheduler=cluster.scheduler_address, progress=False)
    serial = grade_assignment(tmp_path / "serial", build.ASSIGNMENT, progress=False)
    assert len(result["graded"]) == 22 and not result["failed"]
    assert result["scores"] == serial["scores"]
    assert address_run["graded"] == [] and len(address_run["skipped"]) == 22
    assert _gradebook_scores(tmp_path / "dask") == pytest.approx(serial["scores"])


def test_cli_grade_and_check(tmp_path, capsys):
    """`animlib grade` prints scores; `animlib check` shows visible tests only, no hidden count."""
    build.write_course(tmp_path, {"ada": build.solved_notebook(), "bob": build.release_notebook()})
    assert main(["grade", build.ASSIGNMENT, "--course", str(tmp_path), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "ada" in out and "6" in out and "graded 2" in out
    mine = tmp_path / "work" / build.ASSIGNMENT / f"{build.NOTEBOOK}.ipynb"
    mine.parent.mkdir(parents=True)
    nb = build.solved_notebook()
    nb.cells[2].source = ("def normalize(v):\n    v = np.asarray(v, float)\n"
                          "    return v / np.linalg.norm(v, axis=-1, keepdims=True)")
    mine.write_text(json.dumps(nb))
    code = main(["check", str(mine), "--source", str(build.SOURCE_PATH)])
    out = capsys.readouterr().out
    assert code == 0 and "visible tests passing: 3 / 3" in out
    assert "hidden" in out and "passing: 2 / 2" not in out and "HIDDEN-SECRET" not in out


def test_cli_check_reports_hidden_count_only_when_allowed(tmp_path, capsys):
    """With `check_reports_hidden` in the source metadata, check prints the hidden count."""
    src = build.source_notebook()
    src.metadata["animlib"] = {"check_reports_hidden": True}
    source_path = tmp_path / "source.ipynb"
    source_path.write_text(json.dumps(src))
    nb = build.solved_notebook()
    nb.cells[2].source = ("def normalize(v):\n    v = np.asarray(v, float)\n"
                          "    return v / np.linalg.norm(v, axis=-1, keepdims=True)")
    mine = tmp_path / "mine.ipynb"
    mine.write_text(json.dumps(nb))
    main(["check", str(mine), "--source", str(source_path)])
    out = capsys.readouterr().out
    assert "hidden tests passing: 1 / 2" in out and "HIDDEN-SECRET" not in out


def test_python_dash_m_animlib_runs():
    """`python -m animlib --help` works (the console script's module)."""
    out = subprocess.run([sys.executable, "-m", "animlib", "--help"], capture_output=True,
                         text=True, cwd=REPO, timeout=60)
    assert out.returncode == 0 and "grade" in out.stdout and "check" in out.stdout


def test_the_trusted_limit_of_a_task_is_restored_after_the_last_one():
    """The Dask-side memory limit lowers RLIMIT_AS while tasks run (nested as
    concurrent tasks would) and restores the previous soft limit after the last."""
    import resource

    from animlib.grader.runner import _TrustedMemoryLimit

    before = resource.getrlimit(resource.RLIMIT_AS)
    inner = 32 * 1024**3
    if before[0] != resource.RLIM_INFINITY:
        inner = min(inner, before[0])
    with _TrustedMemoryLimit(64 * 1024**3):
        assert 0 < resource.getrlimit(resource.RLIMIT_AS)[0] <= 64 * 1024**3
        with _TrustedMemoryLimit(32 * 1024**3):
            assert resource.getrlimit(resource.RLIMIT_AS)[0] == inner
        assert resource.getrlimit(resource.RLIMIT_AS)[0] == inner
    assert resource.getrlimit(resource.RLIMIT_AS) == before
    with _TrustedMemoryLimit(None):
        assert resource.getrlimit(resource.RLIMIT_AS) == before


def test_grade_reports_where_the_time_went(tmp_path):
    """The summary's timings: one result per task from the one worker, results in order
    within the run's wall time, CPU figures non-negative, the writer's within the
    coordinator's."""
    build.write_course(tmp_path, {f"s{i}": build.solved_notebook() for i in range(3)})
    summary = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False)
    timings = summary["timings"]
    assert timings["tasks"] == 3 and timings["workers"] == 1
    assert 0 <= timings["first_result"] <= timings["last_result"] <= timings["wall"]
    assert min(timings[k] for k in ("coordinator_cpu", "writer_cpu", "record_cpu",
                                    "worker_cpu")) >= 0
    assert timings["writer_cpu"] <= timings["coordinator_cpu"] + 0.05


_IRIS = ["http://example.com/\u00e4", "not an iri at all", "urn:isbn:0451450523"]
_DEFERRED_IMPORTS = f"IRIS = {_IRIS!r}\n" + r'''
import importlib.metadata, json, sys
from animlib.grader.runner import _import_nbgrader
_import_nbgrader()
deferred = {"server": "jupyter_server" in sys.modules, "rfc3987": "rfc3987_syntax" in sys.modules,
            "setuptools": "setuptools" in sys.modules}
import nbgrader
import jsonschema
checker = jsonschema.FormatChecker()
iris = IRIS
ours = [checker.conforms(iri, "iri") for iri in iris]
# nbgrader.utils's unpacking (zip_collect) still unpacks, through the deferred setuptools
import os, tempfile, zipfile
import nbgrader.utils
folder = tempfile.mkdtemp()
with zipfile.ZipFile(os.path.join(folder, "a.zip"), "w") as archive:
    archive.writestr("inside/note.txt", "unpacked")
nbgrader.utils.unpack_archive(os.path.join(folder, "a.zip"), os.path.join(folder, "out"))
unpacked = open(os.path.join(folder, "out", "inside", "note.txt")).read()
from setuptools.archive_util import UnrecognizedFormat  # any other name: the real module
print(json.dumps({"deferred": deferred, "ours": ours, "unpacked": unpacked,
                  "real": UnrecognizedFormat.__module__ == "setuptools.archive_util"
                          and not getattr(sys.modules["setuptools.archive_util"], "__animlib_stand_in__", False),
                  "version": nbgrader.__version__ == importlib.metadata.version("nbgrader"),
                  "extensions": callable(nbgrader._jupyter_server_extension_points)}))
'''


def test_deferred_imports_of_the_writer_cannot_be_told_apart():
    """nbgrader imported without its server extensions, jsonschema's IRI module and setuptools
    deferred: all still work when asked."""
    import json
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", _DEFERRED_IMPORTS], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    plain = subprocess.run([sys.executable, "-c", "import json, jsonschema; c = jsonschema.FormatChecker(); "
                            f"print(json.dumps([c.conforms(i, 'iri') for i in {_IRIS!r}]))"],
                           capture_output=True, text=True, timeout=120)
    assert plain.returncode == 0, plain.stderr[-2000:]
    assert out["deferred"] == {"server": False, "rfc3987": False, "setuptools": False}  # the saving is real
    assert out["unpacked"] == "unpacked" and out["real"]  # setuptools' archive functions still work
    assert out["ours"] == json.loads(plain.stdout) and out["ours"][0] and not out["ours"][1]  # still checks
    assert out["version"] and out["extensions"]  # the package's own __init__ ran on first use
