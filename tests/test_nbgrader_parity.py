"""`animlib grade` against `nbgrader autograde` on nbgrader's own test notebooks (issue 17).

The fixtures ship inside the installed nbgrader package (nbgrader/tests/apps/files/); the
scenarios are those of nbgrader's tests/apps/test_nbgrader_autograde.py that are about
grades. One course is prepared with nbgrader itself (``generate_assignment``), copied, and
graded once by ``nbgrader autograde`` and once by ``animlib grade``; the two gradebooks and
autograded/ folders are compared cell by cell. Differences that are documented refusals
(docs/grading.md, "Differences from nbgrader autograde") are listed in REFUSALS.
"""

import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

import nbgrader

pytestmark = pytest.mark.slow

FILES = pathlib.Path(nbgrader.__file__).parent / "tests" / "apps" / "files"
BIN = pathlib.Path(sys.executable).parent
DUE = "2015-02-02 14:58:23.948203 America/Los_Angeles"
ON_TIME = "2015-02-01 14:58:23.948203 America/Los_Angeles"
LATE = "2015-02-03 14:58:23.948203 America/Los_Angeles"

#: assignment -> (source fixture, {student: (submission fixture or None for the release,
#: extra files)}); ps1 also carries nbgrader's overwrite-files and late-penalty scenarios.
SCENARIOS = {
    "ps1": ("submitted-unchanged.ipynb", {
        "foo": ("submitted-unchanged.ipynb", {"timestamp.txt": ON_TIME,
                                              "data.csv": "some,other,data\n",
                                              "helper.py": "print('this is different!')\n"}),
        "bar": ("submitted-changed.ipynb", {"timestamp.txt": LATE}),
        "baz": ("submitted-changed.ipynb", {"timestamp.txt": "not a timestamp at all"}),
    }),
    "hidden": ("test-hidden-tests.ipynb", {
        "foo": (None, {}),
        "bar": ("test-hidden-tests.ipynb", {}),
    }),
    "autotest": ("autotest-simple.ipynb", {
        "foo": ("autotest-simple-unchanged.ipynb", {}),
        "bar": ("autotest-simple-changed.ipynb", {}),
    }),
    "autohidden": ("autotest-hidden.ipynb", {
        "foo": ("autotest-hidden-unchanged.ipynb", {}),
        "bar": ("autotest-hidden-changed-right.ipynb", {}),
        "qux": ("autotest-hidden-changed-wrong.ipynb", {}),
    }),
    "hashed": ("autotest-hashed.ipynb", {
        "foo": ("autotest-hashed-unchanged.ipynb", {}),
        "bar": ("autotest-hashed-changed.ipynb", {}),
    }),
}

CONFIG = """c = get_config()
c.CourseDirectory.db_url = 'sqlite:///gradebook.db'
c.LateSubmissionPlugin.penalty_method = 'zero'
c.Autograde.exclude_overwriting = {'ps1': ['helper.py']}
c.ClearSolutions.code_stub = dict(python='# YOUR CODE HERE')
c.Execute.timeout = 20
"""

#: Documented refusals: (assignment, student, what) -> why (see docs/grading.md).
REFUSALS = {}


def _nbgrader(course, *args, check=True):
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ['PATH']}")
    proc = subprocess.run([str(BIN / "nbgrader"), *args], cwd=course, capture_output=True,
                          text=True, env=env, timeout=600)
    if check and proc.returncode != 0:
        raise AssertionError(f"nbgrader {' '.join(args)} failed:\n{proc.stderr[-3000:]}")
    return proc


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """The same course graded by nbgrader autograde (``nb``) and animlib grade (``al``)."""
    from nbgrader.api import Gradebook

    base = tmp_path_factory.mktemp("parity")
    nb_course = base / "nbgrader"
    nb_course.mkdir()
    (nb_course / "nbgrader_config.py").write_text(CONFIG)
    shutil.copy(FILES / "autotests.yml", nb_course / "autotests.yml")
    os.environ["PATH"] = f"{BIN}{os.pathsep}{os.environ['PATH']}"
    with Gradebook(f"sqlite:///{nb_course / 'gradebook.db'}") as gb:
        for assignment in SCENARIOS:
            gb.update_or_create_assignment(assignment, duedate=DUE)
    for assignment, (source, students) in SCENARIOS.items():
        folder = nb_course / "source" / assignment
        folder.mkdir(parents=True)
        shutil.copy(FILES / source, folder / "p1.ipynb")
        if assignment == "ps1":
            (folder / "data.csv").write_text("some,data\n")
            (folder / "helper.py").write_text("print('hello!')\n")
            (folder / "sub").mkdir()
            (folder / "sub" / "data.txt").write_text("from the source\n")
        _nbgrader(nb_course, "generate_assignment", assignment, "--force")
        for student, (fixture, extra) in students.items():
            target = nb_course / "submitted" / student / assignment
            target.mkdir(parents=True)
            origin = (FILES / fixture) if fixture else (nb_course / "release" / assignment
                                                        / "p1.ipynb")
            shutil.copy(origin, target / "p1.ipynb")
            for name, text in extra.items():
                (target / name).write_text(text)
    al_course = base / "animlib"
    shutil.copytree(nb_course, al_course, symlinks=True)
    from animlib.grader.runner import grade_assignment

    summaries = {}
    for assignment in SCENARIOS:
        _nbgrader(nb_course, "autograde", assignment, check=False)
        summaries[assignment] = grade_assignment(al_course, assignment, progress=False)
    return nb_course, al_course, summaries


def _state(course):
    """Per (assignment, student): grades, comments, late penalty (None: no submission)."""
    from nbgrader.api import Gradebook, MissingEntry

    out = {}
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        for assignment, (_source, students) in SCENARIOS.items():
            for student in students:
                try:
                    notebook = gb.find_submission_notebook("p1", assignment, student)
                except MissingEntry:
                    out[assignment, student] = None
                    continue
                out[assignment, student] = {
                    "grades": {g.name: (g.auto_score, g.needs_manual_grade)
                               for g in notebook.grades},
                    "comments": {c.name: c.auto_comment for c in notebook.comments},
                    "late_penalty": notebook.late_submission_penalty or 0.0,
                    "score": notebook.score,
                }
    return out


def _autograded_files(course):
    out = {}
    for path in sorted((course / "autograded").rglob("*")):
        if path.is_file() and path.suffix != ".ipynb" and path.name != ".animlib-result.json":
            out[path.relative_to(course).as_posix()] = path.read_bytes()
    return out


def test_every_scenario_gets_the_same_grades_as_nbgrader(graded):
    """Per cell: the same auto scores and needs-manual flags; per notebook the same score."""
    nb_course, al_course, _ = graded
    theirs, ours = _state(nb_course), _state(al_course)
    rows = []
    for key in theirs:
        same = theirs[key] is None and ours[key] is None or (
            theirs[key] is not None and ours[key] is not None
            and theirs[key]["grades"] == ours[key]["grades"])
        rows.append((key, theirs[key] and theirs[key]["score"], ours[key] and ours[key]["score"],
                     same))
    print("\n".join(f"{a}/{s}: nbgrader {t} animlib {o} same {m}" for (a, s), t, o, m in rows))
    different = [key for key, _t, _o, same in rows if not same and key not in REFUSALS]
    assert not different, [(k, theirs[k], ours[k]) for k in different]


def test_comments_and_late_penalties_match(graded):
    """'No response.' on unanswered cells and LateSubmissionPlugin penalties as nbgrader's."""
    nb_course, al_course, summaries = graded
    theirs, ours = _state(nb_course), _state(al_course)
    for key in theirs:
        if theirs[key] is None:
            continue
        assert ours[key]["comments"] == theirs[key]["comments"], key
        assert ours[key]["late_penalty"] == theirs[key]["late_penalty"], key
    assert theirs["ps1", "bar"]["late_penalty"] > 0  # the scenario is real


def test_invalid_timestamp_is_refused_like_nbgrader(graded):
    """baz's unparsable timestamp.txt: no grades in either gradebook."""
    nb_course, al_course, summaries = graded
    assert _state(nb_course)["ps1", "baz"] is None and _state(al_course)["ps1", "baz"] is None
    assert "invalid timestamp" in summaries["ps1"]["failed"]["baz"]


def test_autograded_files_match(graded):
    """The same non-notebook files in autograded/: the student's, the source's copies over
    them except Autograde.exclude_overwriting, sub-folders, timestamp.txt."""
    nb_course, al_course, _ = graded
    assert _autograded_files(al_course) == _autograded_files(nb_course)
