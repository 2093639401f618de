"""`animlib grade` against `nbgrader autograde` on nbgrader's own test notebooks (issue 17).

The fixtures ship inside the installed nbgrader package (nbgrader/tests/apps/files/); the
scenarios are those of nbgrader's tests/apps/test_nbgrader_autograde.py that are about
grades, plus an assignment shaped like nbgrader's documented example course ``ps1``
(tests/grader_fixtures/example_course.py). One course is prepared with nbgrader itself
(``generate_assignment``), copied, and graded once by ``nbgrader autograde`` and once by
``animlib grade``; the two gradebooks and autograded/ folders are compared cell by cell.
Differences that are documented (docs/grading.md, "Differences from nbgrader autograde")
are listed in DIFFERENCES, and each is checked to be exactly what it says.
"""

import json
import os
import pathlib
import shutil
import subprocess
import sys

import nbformat
import pytest

import nbgrader
from grader_fixtures import example_course

pytestmark = pytest.mark.slow

FILES = pathlib.Path(nbgrader.__file__).parent / "tests" / "apps" / "files"
BIN = pathlib.Path(sys.executable).parent
DUE = "2015-02-02 14:58:23.948203 America/Los_Angeles"
ON_TIME = "2015-02-01 14:58:23.948203 America/Los_Angeles"
LATE = "2015-02-03 14:58:23.948203 America/Los_Angeles"
PYTHON = {"name": "python3", "display_name": "Python 3", "language": "python"}
BLAH = {"name": "blah", "display_name": "kernel", "language": "blah"}
BLARG = {"name": "blarg", "display_name": "kernel", "language": "blarg"}


def _release(notebook, answers=None):
    """A student notebook made from the release nbgrader generated (answers by grade id)."""
    def make(release):
        nb = json.loads((release / f"{notebook}.ipynb").read_text())
        return example_course.submission(nb, answers or {})
    return make


def _kernel(origin, kernelspec):
    """A copy of a notebook (a path or a builder) whose metadata names another kernel."""
    def make(release):
        nb = origin(release) if callable(origin) else json.loads(origin.read_text())
        nb["metadata"].pop("kernelspec", None)
        if kernelspec is not None:
            nb["metadata"]["kernelspec"] = dict(kernelspec)
        return nb
    return make


def _with_loop(origin, before_grade_id, fix=None):
    """``origin`` with a ``while True: pass`` cell before the cell ``before_grade_id``
    and, optionally, the cells named in ``fix`` replaced."""
    def make(release):
        nb = json.loads(origin.read_text())
        nb = example_course.submission(nb, fix or {})
        at = next(i for i, c in enumerate(nb["cells"])
                  if c["metadata"].get("nbgrader", {}).get("grade_id") == before_grade_id)
        nb["cells"].insert(at, nbformat.v4.new_code_cell("while True:\n    pass"))
        return nb
    return make


def _tiny(kernelspec):
    """One solution cell and one 1-point test, with the given kernelspec (None: none)."""
    meta = {"schema_version": 3, "locked": False, "solution": False, "grade": False}
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("def one():\n    ### BEGIN SOLUTION\n    return 1\n"
                                  "    ### END SOLUTION", metadata={"nbgrader": dict(
                                      meta, grade_id="one", solution=True)}),
        nbformat.v4.new_code_cell("assert one() == 1", metadata={"nbgrader": dict(
            meta, grade_id="test_one", grade=True, locked=True, points=1)}),
    ])
    if kernelspec is not None:
        nb.metadata["kernelspec"] = dict(kernelspec)
    return nb


EXAMPLE = example_course.SOURCE_FOLDER
CORRECT, PARTLY = example_course.CORRECT, example_course.PARTLY_WRONG
JOURNAL = "autograded/{}/{}/.animlib-result.json"
FAST_FOO = {"squares": "import time\ndef foo():\n    return True\n"}

#: assignment -> {"source": {file: path, text or NotebookNode}, "students": {student:
#: {file: path, text or builder(release folder)}}.
#: ps1 also carries nbgrader's overwrite-files and late-penalty scenarios.
SCENARIOS = {
    "ps1": {"source": {"p1.ipynb": FILES / "submitted-unchanged.ipynb",
                       "data.csv": "some,data\n", "helper.py": "print('hello!')\n",
                       "sub/data.txt": "from the source\n"},
            "students": {
                "foo": {"p1.ipynb": FILES / "submitted-unchanged.ipynb",
                        "timestamp.txt": ON_TIME, "data.csv": "some,other,data\n",
                        "helper.py": "print('this is different!')\n"},
                "bar": {"p1.ipynb": FILES / "submitted-changed.ipynb", "timestamp.txt": LATE},
                "baz": {"p1.ipynb": FILES / "submitted-changed.ipynb",
                        "timestamp.txt": "not a timestamp at all"},
                # test_showtraceback_exploit: hiding tracebacks gains nothing
                "spam": {"p1.ipynb": FILES / "submitted-cheat-attempt.ipynb"},
                "eggs": {"p1.ipynb": FILES / "submitted-cheat-attempt-alternative.ipynb"}}},
    "hidden": {"source": {"p1.ipynb": FILES / "test-hidden-tests.ipynb"},
               "students": {"foo": {"p1.ipynb": _release("p1")},
                            "bar": {"p1.ipynb": FILES / "test-hidden-tests.ipynb"}}},
    "autotest": {"source": {"p1.ipynb": FILES / "autotest-simple.ipynb"},
                 "students": {"foo": {"p1.ipynb": FILES / "autotest-simple-unchanged.ipynb"},
                              "bar": {"p1.ipynb": FILES / "autotest-simple-changed.ipynb"}}},
    "autohidden": {"source": {"p1.ipynb": FILES / "autotest-hidden.ipynb"},
                   "students": {
                       "foo": {"p1.ipynb": FILES / "autotest-hidden-unchanged.ipynb"},
                       "bar": {"p1.ipynb": FILES / "autotest-hidden-changed-right.ipynb"},
                       "qux": {"p1.ipynb": FILES / "autotest-hidden-changed-wrong.ipynb"}}},
    "automulti": {"source": {"p1.ipynb": FILES / "autotest-multi.ipynb"},
                  "students": {"foo": {"p1.ipynb": FILES / "autotest-multi-unchanged.ipynb"},
                               "bar": {"p1.ipynb": FILES / "autotest-multi-changed.ipynb"}}},
    # test_grade_with_validating_envvar: NBGRADER_EXECUTION is set while grading.
    "envvar": {"source": {"p1.ipynb": FILES / "validating-environment-variable.ipynb"},
               "students": {"foo": {"p1.ipynb": FILES /
                                    "validating-environment-variable.ipynb"}}},
    "hashed": {"source": {"p1.ipynb": FILES / "autotest-hashed.ipynb"},
               "students": {"foo": {"p1.ipynb": FILES / "autotest-hashed-unchanged.ipynb"},
                            "bar": {"p1.ipynb": FILES / "autotest-hashed-changed.ipynb"}}},
    # nbgrader's documented example course, our own notebooks of the same structure:
    # correct, untouched, partly wrong, late; a missing notebook and an extra one.
    "example": {"source": {"problem1.ipynb": EXAMPLE / "problem1.ipynb",
                           "problem2.ipynb": EXAMPLE / "problem2.ipynb",
                           example_course.IMAGE: EXAMPLE / example_course.IMAGE},
                "students": {
                    "ada": {"problem1.ipynb": _release("problem1", CORRECT),
                            "problem2.ipynb": _release("problem2", CORRECT),
                            "timestamp.txt": ON_TIME},
                    "ben": {"problem1.ipynb": _release("problem1"),
                            "problem2.ipynb": _release("problem2")},
                    "cy": {"problem1.ipynb": _release("problem1", PARTLY),
                           "problem2.ipynb": _release("problem2", PARTLY),
                           "timestamp.txt": ON_TIME},
                    "dee": {"problem1.ipynb": _release("problem1", CORRECT),
                            "problem2.ipynb": _release("problem2", CORRECT),
                            "timestamp.txt": LATE},
                    "eve": {"problem1.ipynb": _release("problem1", CORRECT),
                            "problem1 copy.ipynb": _release("problem1", PARTLY)}}},
    # test_autograde_timeout (Execute.timeout = 4 s: foo() sleeps 5 s) and
    # test_infinite_loop: a hanging cell of the student's, or a whole notebook that hangs.
    "timeouts": {"source": {"p1.ipynb": FILES / "timeout.ipynb"},
                 "students": {
                     "foo": {"p1.ipynb": FILES / "timeout.ipynb"},
                     "bar": {"p1.ipynb": _with_loop(FILES / "timeout.ipynb", "correct_squares",
                                                    FAST_FOO)},
                     "baz": {"p1.ipynb": _with_loop(FILES / "timeout.ipynb", "squares", FAST_FOO)},
                     "qux": {"p1.ipynb": FILES / "infinite-loop.ipynb"}}},
    # a test opening a data file shipped with the assignment (open_relative_file.ipynb,
    # data.txt) and test_side_effects (a notebook that writes a file while graded).
    "files": {"source": {"p1.ipynb": FILES / "open_relative_file.ipynb",
                         "p2.ipynb": FILES / "side-effects.ipynb",
                         "data.txt": FILES / "data.txt"},
              "students": {
                  "foo": {"p1.ipynb": FILES / "open_relative_file.ipynb",
                          "p2.ipynb": FILES / "side-effects.ipynb"},
                  "bar": {"p1.ipynb": FILES / "open_relative_file.ipynb",
                          "data.txt": "only one line\n"}}},
    # test_handle_failure: bar's p2 is nbgrader's test.ipynb (a source notebook, with
    # grade cells the assignment does not have) next to an empty p1.
    "failure": {"source": {"p1.ipynb": nbformat.v4.new_notebook(),
                           "p2.ipynb": nbformat.v4.new_notebook()},
                "students": {"foo": {"p1.ipynb": nbformat.v4.new_notebook(),
                                     "p2.ipynb": nbformat.v4.new_notebook()},
                             "bar": {"p1.ipynb": nbformat.v4.new_notebook(),
                                     "p2.ipynb": FILES / "test.ipynb"}}},
    # test_incorrect_submitted_kernelspec: the source's kernelspec wins.
    # test_missing_files (an empty submission folder: nothing graded) and
    # test_grade_empty_timestamp (an empty timestamp.txt is ignored) ride along.
    "kernels": {"source": {"p1.ipynb": _tiny(PYTHON)},
                "students": {"foo": {"p1.ipynb": _kernel(_release("p1", {"one": "def one():\n"
                                                                          "    return 1\n"}),
                                                         BLAH), "timestamp.txt": ""},
                             "empty": {},
                             "bar": {"p1.ipynb": _kernel(_release("p1"), None)},
                             # a single notebook under another name
                             "qux": {"p1 (1).ipynb": _release("p1", {"one": "def one():\n"
                                                                          "    return 1\n"})}}},
    # test_missing_source_kernelspec: the source names none; bar's names an unknown one.
    "nokernel": {"source": {"p1.ipynb": _tiny(None)},
                 "students": {"foo": {"p1.ipynb": _kernel(_release("p1"), PYTHON)},
                              "bar": {"p1.ipynb": _kernel(_release("p1"), BLARG)}}},
    # test_incorrect_source_kernelspec: the source names a kernel that does not exist.
    "badkernel": {"source": {"p1.ipynb": _tiny(BLAH)},
                  "students": {"foo": {"p1.ipynb": _kernel(_release("p1"), PYTHON)}}},
}

CONFIG = """c = get_config()
c.CourseDirectory.db_url = 'sqlite:///gradebook.db'
c.LateSubmissionPlugin.penalty_method = 'zero'
c.Autograde.exclude_overwriting = {'ps1': ['helper.py']}
c.ClearSolutions.code_stub = dict(python='# YOUR CODE HERE', blah='# YOUR CODE HERE')
c.Execute.timeout = 4
"""

#: Documented differences (docs/grading.md, "Differences from nbgrader autograde"):
#: (assignment, student) -> {what: why}; ``what`` is "grades" or a file in autograded/.
DIFFERENCES = {
    ("files", "foo"): {"autograded/foo/files/side-effect.txt":
                       "files the notebook writes while graded are not kept"},
    ("timeouts", "qux"): {"grades": "a test cell deleted from the submission is still "
                                    "graded from the source"},
    ("failure", "bar"): {"grades": "damaged nbgrader metadata in a submission never stops "
                                   "its grading",
                         "autograded/bar/failure/p1.ipynb": "(the same)",
                         "autograded/bar/failure/p2.ipynb": "(the same)"},
    ("nokernel", "bar"): {"grades": "the submission's kernelspec never decides how it is "
                                    "graded",
                          "autograded/bar/nokernel/p1.ipynb": "(the same)"},
}


def _nbgrader(course, *args, check=True):
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ['PATH']}")
    proc = subprocess.run([str(BIN / "nbgrader"), *args], cwd=course, capture_output=True,
                          text=True, env=env, timeout=600)
    if check and proc.returncode != 0:
        raise AssertionError(f"nbgrader {' '.join(args)} failed:\n{proc.stderr[-3000:]}")
    return proc


def _put(path, content, release):
    path.parent.mkdir(parents=True, exist_ok=True)
    if callable(content):
        content = content(release)
    if isinstance(content, pathlib.Path):
        shutil.copy(content, path)
    elif isinstance(content, dict):
        path.write_text(json.dumps(content, indent=1))
    else:
        path.write_text(content)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """The same course graded by nbgrader autograde (``nb``) and animlib grade (``al``).

    nbgrader's start-up costs seconds per command, so each runs once for every
    assignment (``"*"``)."""
    from nbgrader.api import Gradebook

    from animlib.grader.runner import grade_assignment

    base = tmp_path_factory.mktemp("parity")
    nb_course = base / "nbgrader"
    nb_course.mkdir()
    (nb_course / "nbgrader_config.py").write_text(CONFIG)
    shutil.copy(FILES / "autotests.yml", nb_course / "autotests.yml")
    os.environ["PATH"] = f"{BIN}{os.pathsep}{os.environ['PATH']}"
    with Gradebook(f"sqlite:///{nb_course / 'gradebook.db'}") as gb:
        for assignment in SCENARIOS:
            gb.update_or_create_assignment(assignment, duedate=DUE)
    for assignment, scenario in SCENARIOS.items():
        for name, content in scenario["source"].items():
            _put(nb_course / "source" / assignment / name, content, None)
    _nbgrader(nb_course, "generate_assignment", "*", "--force")
    for assignment, scenario in SCENARIOS.items():
        release = nb_course / "release" / assignment
        for student, files in scenario["students"].items():
            (nb_course / "submitted" / student / assignment).mkdir(parents=True, exist_ok=True)
            for name, content in files.items():
                _put(nb_course / "submitted" / student / assignment / name, content, release)
    al_course = base / "animlib"
    shutil.copytree(nb_course, al_course, symlinks=True)
    log = _nbgrader(nb_course, "autograde", "*", check=False)
    summaries = {assignment: grade_assignment(al_course, assignment, progress=False)
                 for assignment in SCENARIOS}
    return nb_course, al_course, summaries, log


def _state(course):
    """Per (assignment, student, notebook): grades, comments, late penalty; None for a
    student nbgrader or animlib could not grade (no autograded/ folder, no auto scores)."""
    from nbgrader.api import Gradebook, MissingEntry

    out = {}
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        for assignment, scenario in SCENARIOS.items():
            names = [n[:-6] for n in scenario["source"] if n.endswith(".ipynb")]
            for student in scenario["students"]:
                graded = (course / "autograded" / student / assignment).is_dir()
                for name in names:
                    key = assignment, student, name
                    try:
                        notebook = gb.find_submission_notebook(name, assignment, student)
                    except MissingEntry:
                        out[key] = None
                        continue
                    grades = {g.name: (g.auto_score, g.needs_manual_grade)
                              for g in notebook.grades}
                    if not graded and all(score is None for score, _ in grades.values()):
                        out[key] = None  # nbgrader's record of a failed autograde
                        continue
                    out[key] = {
                        "grades": grades,
                        "comments": {c.name: c.auto_comment for c in notebook.comments},
                        "late_penalty": notebook.late_submission_penalty or 0.0,
                        "score": notebook.score,
                    }
    return out


def _autograded_files(course):
    """autograded/ as relative path -> bytes (notebooks: None; they differ in outputs)."""
    out = {}
    for path in sorted((course / "autograded").rglob("*")):
        if path.is_file() and path.name != ".animlib-result.json":
            out[path.relative_to(course).as_posix()] = (None if path.suffix == ".ipynb"
                                                        else path.read_bytes())
    return out


def _refused(assignment, student, what):
    return what in DIFFERENCES.get((assignment, student), {})


def test_every_scenario_gets_the_same_grades_as_nbgrader(graded):
    """Per cell: the same auto scores and needs-manual flags; per notebook the same score."""
    nb_course, al_course, _, _ = graded
    theirs, ours = _state(nb_course), _state(al_course)
    rows = []
    for key in theirs:
        same = theirs[key] == ours[key] or (
            theirs[key] is not None and ours[key] is not None
            and theirs[key]["grades"] == ours[key]["grades"])
        rows.append((key, theirs[key] and theirs[key]["score"], ours[key] and ours[key]["score"],
                     same))
    print("\n".join(f"{a}/{s}/{n}: nbgrader {t} animlib {o} same {m}"
                    for (a, s, n), t, o, m in rows))
    different = [key for key, _t, _o, same in rows if not same
                 and not _refused(key[0], key[1], "grades")]
    assert not different, [(k, theirs[k], ours[k]) for k in different]
    assert len(rows) >= 30  # every scenario was compared


def test_comments_and_late_penalties_match(graded):
    """'No response.' on unanswered cells and LateSubmissionPlugin penalties as nbgrader's."""
    nb_course, al_course, _, _ = graded
    theirs, ours = _state(nb_course), _state(al_course)
    for key in theirs:
        if theirs[key] is None or _refused(key[0], key[1], "grades"):
            continue
        assert ours[key]["comments"] == theirs[key]["comments"], key
        assert ours[key]["late_penalty"] == theirs[key]["late_penalty"], key
    for key in [("ps1", "bar", "p1"), ("example", "dee", "problem1")]:
        assert theirs[key]["late_penalty"] > 0, key  # the scenarios are real
    assert "No response." in theirs["example", "ben", "problem1"]["comments"].values()


def test_invalid_timestamp_is_refused_like_nbgrader(graded):
    """baz's unparsable timestamp.txt: no grades in either gradebook."""
    nb_course, al_course, summaries, _ = graded
    assert _state(nb_course)["ps1", "baz", "p1"] is None
    assert _state(al_course)["ps1", "baz", "p1"] is None
    assert "invalid timestamp" in summaries["ps1"]["failed"]["baz"]


def test_autograded_files_match(graded):
    """The same files in autograded/: notebooks, student files, source overwrites, timestamps."""
    # The same files in autograded/: notebooks (none for a missing or an extra notebook,
    # none for a student who could not be graded), the student's files, the source's
    # copies over them except Autograde.exclude_overwriting, sub-folders, timestamp.txt.
    nb_course, al_course, _, _ = graded
    theirs, ours = _autograded_files(nb_course), _autograded_files(al_course)
    for path in set(theirs) | set(ours):
        _, student, assignment = path.split("/")[:3]
        if theirs.get(path, "absent") != ours.get(path, "absent"):
            assert _refused(assignment, student, path), path


def test_example_course_scenarios_are_what_they_claim(graded):
    """Example course: correct, untouched, partly wrong and late submissions, in both."""
    # The example course in both gradebooks: correct (every test passes, the answers
    # wait for a grader), untouched ("No response.", nothing to grade), partly wrong (no
    # ValueError, sum without squares: the del-squares test fails) and late (penalty
    # 'zero' takes the whole score).
    manual = {"sum_of_squares_equation", "sum_of_squares_application"}
    for course in graded[:2]:
        state = _state(course)
        ada = state["example", "ada", "problem1"]["grades"]
        assert all(ada[g] == (None, True) for g in manual)
        assert {g: v for g, v in ada.items() if g not in manual} == {
            "correct_squares": (1.0, False), "squares_invalid_input": (1.0, False),
            "correct_sum_of_squares": (0.5, False), "sum_of_squares_uses_squares": (0.5, False)}
        ben = state["example", "ben", "problem1"]
        assert all(v == (0.0, False) for v in ben["grades"].values())
        assert {ben["comments"][g] for g in manual} == {"No response."}
        cy = state["example", "cy", "problem1"]["grades"]
        assert (cy["squares_invalid_input"], cy["sum_of_squares_uses_squares"]) == (
            (0.0, False), (0.0, False))
        assert cy["correct_squares"] == (1.0, False) and cy["correct_sum_of_squares"][0] == 0.5
        assert state["example", "dee", "problem1"]["late_penalty"] == 3.0
        assert state["example", "ada", "problem2"]["grades"]["motion_kind"] == (None, True)


def test_missing_and_extra_notebooks_like_nbgrader(graded):
    """A notebook not submitted scores 0 with no hand grading; an extra notebook is ignored."""
    # eve: problem2 not submitted scores 0 with nothing to grade by hand; the extra
    # 'problem1 copy.ipynb' is ignored (not graded, not in autograded/).
    for course in graded[:2]:
        state = _state(course)
        assert state["example", "eve", "problem2"]["score"] == 0
        assert not any(manual for _s, manual in
                       state["example", "eve", "problem2"]["grades"].values())
        assert state["example", "eve", "problem1"]["score"] == 3  # all four tests pass
        folder = course / "autograded" / "eve" / "example"
        assert sorted(p.name for p in folder.glob("*.ipynb")) == ["problem1.ipynb"]


def test_nbgrader_own_expectations_hold_for_both(graded):
    """The scores nbgrader's own tests expect hold for both graders."""
    # The scores nbgrader's own tests expect (showtraceback exploit, complex autotests,
    # NBGRADER_EXECUTION, an empty submission folder, an empty timestamp.txt).
    for course in graded[:2]:
        state = _state(course)
        assert [state["ps1", s, "p1"]["score"] for s in ("foo", "bar", "spam", "eggs")] == [
            1, 2, 1, 1]
        assert [state["automulti", s, "p1"]["score"] for s in ("foo", "bar")] == [0, 3]
        assert state["envvar", "foo", "p1"]["score"] == 0
        assert state["kernels", "empty", "p1"] is None
        assert not (course / "autograded" / "empty").exists()
        assert (course / "autograded" / "foo" / "kernels" / "timestamp.txt").read_text() == ""
        assert state["kernels", "foo", "p1"]["late_penalty"] == 0


def test_hanging_cells_time_out_like_nbgrader(graded):
    """Execute.timeout: a slow test scores 0; a hanging cell is stopped and later tests run."""
    # Execute.timeout = 4: a test of a function sleeping 5 s scores 0; a student's
    # `while True` cell is stopped and the tests after it still run; both agree.
    for course in graded[:2]:
        state = _state(course)
        scores = {s: state["timeouts", s, "p1"]["score"] for s in ("foo", "bar", "baz", "qux")}
        assert scores == {"foo": 0, "bar": 1, "baz": 1, "qux": 0}
    nb_course, al_course, _, _ = graded
    cells = json.loads((nb_course / "autograded/bar/timeouts/p1.ipynb").read_text())["cells"]
    assert [o.get("ename") for o in cells[1]["outputs"]] == ["KeyboardInterrupt",
                                                              "CellTimeoutError"]
    journal = json.loads((al_course / JOURNAL.format("bar", "timeouts")).read_text())
    assert [c["skipped"] for c in journal["results"]["p1"]["cells"]] == [False, True]


def test_test_cells_open_the_assignments_data_files(graded):
    """A test opening data.txt reads the source's copy, even over the student's."""
    # A test cell opening data.txt (shipped in the source folder) reads the source's
    # copy, even where the student submitted their own.
    for course in graded[:2]:
        state = _state(course)
        assert state["files", "foo", "p1"]["score"] == 10
        assert state["files", "bar", "p1"]["score"] == 10


def test_refusal_side_effect_files_are_not_kept(graded):
    """Refusal: files the notebook writes reach nbgrader's autograded/, not animlib's."""
    # test_side_effects: nbgrader keeps side-effect.txt in autograded/; animlib does not
    # (documented refusal). Neither writes into submitted/.
    nb_course, al_course, _, _ = graded
    path = "autograded/foo/files/side-effect.txt"
    assert (nb_course / path).read_text() == "a side effect"
    assert not (al_course / path).exists()
    for course in (nb_course, al_course):
        assert not (course / "submitted" / "foo" / "files" / "side-effect.txt").exists()
    journal = json.loads((al_course / JOURNAL.format("foo", "files")).read_text())
    assert [c["ok"] for c in journal["results"]["p2"]["cells"]] == [True]  # it did write


def test_kernelspecs(graded):
    """The source's kernelspec decides; an unknown source kernel is graded by neither."""
    # The source's kernelspec decides: a submission naming another kernel is graded
    # (both); a source naming an unknown kernel is graded by neither; a submission
    # naming an unknown kernel when the source names none fails in nbgrader and is
    # graded as Python by animlib (documented refusal).
    nb_course, al_course, summaries, log = graded
    theirs, ours = _state(nb_course), _state(al_course)
    for state in (theirs, ours):
        assert state["kernels", "foo", "p1"]["score"] == 1
        assert state["kernels", "bar", "p1"]["score"] == 0
        assert state["nokernel", "foo", "p1"]["score"] == 0
        assert state["badkernel", "foo", "p1"] is None
    assert "foo" in summaries["badkernel"]["failed"]
    assert "blah" in summaries["badkernel"]["failed"]["foo"]
    assert not (al_course / "autograded" / "foo" / "badkernel").exists()
    assert theirs["nokernel", "bar", "p1"] is None and log.returncode != 0
    assert ours["nokernel", "bar", "p1"]["grades"] == {"test_one": (0.0, False)}
    assert (al_course / "autograded" / "bar" / "nokernel" / "p1.ipynb").is_file()


def test_a_renamed_single_notebook_is_not_graded_like_nbgrader(graded):
    """A submission holding only a renamed copy of the notebook is not graded, in both; animlib says why."""
    # qux submitted 'p1 (1).ipynb' only: nbgrader fails the student ("No notebooks found");
    # animlib refuses that student with the expected and the found names.
    nb_course, al_course, summaries, _ = graded
    assert _state(nb_course)["kernels", "qux", "p1"] is None
    assert _state(al_course)["kernels", "qux", "p1"] is None
    assert not (al_course / "autograded" / "qux" / "kernels").exists()
    reason = summaries["kernels"]["refused"]["qux"]
    assert "p1.ipynb" in reason and "p1 (1).ipynb" in reason and "rename" in reason


def test_difference_damaged_metadata_is_still_graded(graded):
    """Difference: invalid nbgrader metadata fails the student in nbgrader, not in animlib."""
    # test_handle_failure: bar's p2 has nbgrader metadata that does not validate (a cell
    # without grade_id); nbgrader fails bar, animlib grades both notebooks from the
    # source.
    nb_course, al_course, _, _ = graded
    theirs, ours = _state(nb_course), _state(al_course)
    assert theirs["failure", "bar", "p1"] is None and theirs["failure", "bar", "p2"] is None
    assert not (nb_course / "autograded" / "bar" / "failure").exists()
    assert ours["failure", "bar", "p2"]["grades"] == {} and ours["failure", "bar", "p2"][
        "score"] == 0
    assert (al_course / "autograded" / "bar" / "failure" / "p2.ipynb").is_file()
    assert theirs["failure", "foo", "p1"] == ours["failure", "foo", "p1"] is not None


def test_refusal_deleted_test_cells_are_still_graded(graded):
    """Refusal: a deleted test cell waits for a hand grade in nbgrader, scores 0 in animlib."""
    # qux submitted a notebook without the assignment's cells (nbgrader's infinite-
    # loop.ipynb): nbgrader leaves the missing test cell to manual grading, animlib runs
    # the source's test on what was submitted (0 points, nothing to grade by hand).
    nb_course, al_course, _, _ = graded
    assert _state(nb_course)["timeouts", "qux", "p1"]["grades"] == {
        "correct_squares": (None, True)}
    assert _state(al_course)["timeouts", "qux", "p1"]["grades"] == {
        "correct_squares": (0.0, False)}


def test_trusted_folder_is_the_working_directory_and_imports_nothing():
    """Tests' working folder holds the files, imports nothing from them, and is undone after."""
    # Test cells' working folder holds the files (plain relative names only), nothing in
    # it can be imported, and cwd, sys.path and the folder are restored and removed.
    from animlib.grader.engine import trusted_folder

    before, path = os.getcwd(), list(sys.path)
    files = {"data.txt": b"one\n", "sub/deep.txt": b"two\n", "../escape.txt": b"no",
             "/abs.txt": b"no", "parity_planted_module.py": b"raise SystemExit('ran')\n"}
    with trusted_folder(files) as folder:
        assert pathlib.Path.cwd() == folder.resolve()
        assert open("data.txt").read() == "one\n"
        assert pathlib.Path("sub", "deep.txt").read_text() == "two\n"
        assert sorted(p.name for p in folder.iterdir()) == [
            "data.txt", "parity_planted_module.py", "sub"]
        assert not (folder.parent / "escape.txt").exists()
        with pytest.raises(ModuleNotFoundError):
            __import__("parity_planted_module")
    assert os.getcwd() == before and sys.path == path and not folder.exists()
    with trusted_folder(None) as nothing:
        assert nothing is None and os.getcwd() == before


@pytest.mark.parametrize("kernelspec, foreign", [
    (PYTHON, False), ({"name": "python", "language": "Python"}, False), (None, False),
    ({"name": "python3"}, False), (BLAH, True), ({"name": "ir", "language": "R"}, True),
    ({"name": "julia-1.10"}, True)])
def test_a_source_naming_another_kernel_is_refused(kernelspec, foreign):
    """A source naming a non-Python kernel raises SetupError; Python or none is graded."""
    # The source's kernelspec decides: not Python -> SetupError before any student code
    # runs (nbgrader cannot start the kernel either); Python or none -> graded.
    from animlib.grader.engine import SetupError, grade_notebook
    from animlib.grader.notebook import load_source

    source = load_source(json.loads(json.dumps(_tiny(kernelspec))), name="p1")
    assert bool(source.kernel) is foreign
    if foreign:
        with pytest.raises(SetupError, match="animlib grades Python notebooks only"):
            grade_notebook(source, None)


@pytest.mark.parametrize("grading, expected", [(True, "autograde"), (False, "validate")])
def test_nbgrader_execution_variable_on_both_sides(grading, expected):
    """NBGRADER_EXECUTION is 'autograde' when grading, 'validate' in a check, on both sides."""
    # NBGRADER_EXECUTION is 'autograde' while grading (extra_files given) and 'validate'
    # in a learner's check, in the student's process and the test's; restored after.
    from animlib.grader.engine import grade_notebook
    from animlib.grader.notebook import load_source
    from animlib.grader.sandbox import Sandbox, SandboxConfig

    meta = {"schema_version": 3, "locked": False, "solution": False, "grade": False}
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("import os\nseen = os.environ.get('NBGRADER_EXECUTION')",
                                  metadata={"nbgrader": dict(meta, grade_id="seen",
                                                             solution=True)}),
        nbformat.v4.new_code_cell(
            f"import os\nassert seen == os.environ['NBGRADER_EXECUTION'] == {expected!r}\n"
            f"assert (os.environ.get('NBGRADER_VALIDATING') == '1') is {not grading}",
            metadata={"nbgrader": dict(meta, grade_id="test_seen", grade=True, locked=True,
                                       points=1)})])
    source = load_source(json.loads(json.dumps(nb)), name="p1")
    before = {k: os.environ.get(k) for k in ("NBGRADER_EXECUTION", "NBGRADER_VALIDATING")}
    box = Sandbox(SandboxConfig()).start()
    try:
        result = grade_notebook(source, json.dumps(nb).encode(), sandbox=box,
                                extra_files={} if grading else None)
    finally:
        box.close()
    assert result["score"] == 1, result["tests"]
    assert {k: os.environ.get(k) for k in before} == before


def test_trusted_folder_is_held_by_one_grading_at_a_time():
    """A second thread's trusted_folder waits until the first has restored the process."""
    import threading

    from animlib.grader.engine import trusted_folder

    seen, inside, release = [], threading.Event(), threading.Event()

    def first():
        with trusted_folder({"a.txt": b"first"}):
            inside.set()
            release.wait(10)
            seen.append(open("a.txt").read())

    def second():
        inside.wait(10)
        with trusted_folder({"a.txt": b"second"}):
            seen.append(open("a.txt").read())

    threads = [threading.Thread(target=first), threading.Thread(target=second)]
    for thread in threads:
        thread.start()
    inside.wait(10)
    threads[1].join(0.3)
    assert threads[1].is_alive() and seen == []  # blocked while the first holds it
    release.set()
    for thread in threads:
        thread.join(10)
    assert seen == ["first", "second"]


def test_stored_example_course_is_what_its_builder_writes(tmp_path):
    """tests/grader_fixtures/example_ps1 equals example_course.write_source's output."""
    def cells(path):
        nb = nbformat.read(path, as_version=4)
        return [(c.cell_type, c.source, c.metadata) for c in nb.cells], nb.metadata

    fresh = example_course.write_source(tmp_path)
    for name in (*(f"{n}.ipynb" for n in example_course.NOTEBOOKS),):
        assert cells(fresh / name) == cells(EXAMPLE / name), name
    assert (fresh / example_course.IMAGE).read_bytes() == (EXAMPLE / example_course.IMAGE
                                                            ).read_bytes()
    assert (EXAMPLE / example_course.IMAGE).read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


# --------------------------------------------------------------------------- late penalties
# nbgrader's test_late_submission_penalty_none (the default method) and
# test_late_submission_penalty_plugin (an instructor's plugin class) need a course
# configuration each, so each is its own small course graded by both.
LATE_PLUGIN = '''from nbgrader.plugins import BasePlugin


class HalfPoint(BasePlugin):
    """Half a point off a late notebook, never more than it scored."""

    def late_submission_penalty(self, student_id, score, total_seconds_late):
        return min(score, 0.5)
'''
LATE_CONFIGS = {
    "none": "",  # LateSubmissionPlugin's default penalty_method 'none'
    "plugin": "c.AssignLatePenalties.plugin_class = 'late_plugin.HalfPoint'\n",
}
LATE_STUDENTS = {"early": (ON_TIME, {"one": "def one():\n    return 1\n"}),
                 "late": (LATE, {"one": "def one():\n    return 1\n"}),
                 "latewrong": (LATE, {})}


@pytest.fixture(scope="module", params=sorted(LATE_CONFIGS))
def late_graded(request, tmp_path_factory):
    """(method, {(grader, student): (score, late_submission_penalty)}) for one late-penalty course."""
    from nbgrader.api import Gradebook

    from animlib.grader.runner import grade_assignment

    base = tmp_path_factory.mktemp(f"late-{request.param}")
    nb_course = base / "nbgrader"
    nb_course.mkdir()
    (nb_course / "nbgrader_config.py").write_text(
        "c = get_config()\nc.CourseDirectory.db_url = 'sqlite:///gradebook.db'\n" + LATE_CONFIGS[request.param])
    (nb_course / "late_plugin.py").write_text(LATE_PLUGIN)
    with Gradebook(f"sqlite:///{nb_course / 'gradebook.db'}") as gb:
        gb.update_or_create_assignment("late", duedate=DUE)
    _put(nb_course / "source" / "late" / "p1.ipynb", _tiny(PYTHON), None)
    _nbgrader(nb_course, "generate_assignment", "late", "--force")
    for student, (stamp, answers) in LATE_STUDENTS.items():
        folder = nb_course / "submitted" / student / "late"
        _put(folder / "p1.ipynb", _release("p1", answers), nb_course / "release" / "late")
        (folder / "timestamp.txt").write_text(stamp)
    al_course = base / "animlib"
    shutil.copytree(nb_course, al_course, symlinks=True)
    _nbgrader(nb_course, "autograde", "late")
    summary = grade_assignment(al_course, "late", progress=False)
    assert not summary["failed"] and not summary["refused"], summary
    out = {}
    for grader, course in (("nbgrader", nb_course), ("animlib", al_course)):
        with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
            for student in LATE_STUDENTS:
                notebook = gb.find_submission_notebook("p1", "late", student)
                out[grader, student] = (notebook.score, notebook.late_submission_penalty)
    return request.param, out


def test_late_penalty_method_and_plugin_like_nbgrader(late_graded):
    """The default 'none' method and an instructor's plugin class give nbgrader's scores and penalties."""
    method, out = late_graded
    for student in LATE_STUDENTS:
        assert out["animlib", student] == out["nbgrader", student], (method, student)
    # the scenarios are what they claim: on time never pays; 'none' never penalises;
    # the plugin takes half a point off the late correct notebook and nothing off a 0
    assert out["nbgrader", "early"] == (1.0, None)
    if method == "none":
        assert out["nbgrader", "late"] == (1.0, None)
    else:
        assert out["nbgrader", "late"] == (1.0, 0.5)
        assert out["nbgrader", "latewrong"][0] == 0.0 and out["nbgrader", "latewrong"][1] in (0.0, None)
