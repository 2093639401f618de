"""The `animlib` command line: one-line errors with documented exit codes, trusted tests only."""

import json
import os
import pathlib
import subprocess
import sys

import nbformat
import pytest

from animlib.cli import EXIT_FAILED, EXIT_OK, EXIT_PIPE, EXIT_USAGE, main
from grader_fixtures import build

REPO = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture
def course(tmp_path, monkeypatch):
    """A vecops course with its release in exercises/, the current folder at its root."""
    build.write_course(tmp_path, {})
    release = tmp_path / "exercises" / build.ASSIGNMENT
    release.mkdir(parents=True)
    nbformat.write(build.release_notebook(), release / f"{build.NOTEBOOK}.ipynb")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    return err[-1] if err else ""


def test_grade_unknown_assignment_lists_the_known_ones(course, capsys):
    """`animlib grade 99_nope`: exit 2, one line naming the assignments and --course."""
    assert main(["grade", "99_nope", "--no-progress"]) == EXIT_USAGE
    line = _error(capsys)
    assert "no assignment '99_nope'" in line and "assignments: vecops" in line
    assert "--course" in line


def test_grade_without_submissions_is_an_error(course, capsys):
    """No submitted/<student>/ASSIGNMENT: exit 2, not 'graded 0'."""
    assert main(["grade", build.ASSIGNMENT, "--no-progress"]) == EXIT_USAGE
    assert "no submissions" in _error(capsys)


def test_grade_without_nbgrader_config(tmp_path, capsys):
    """A folder that is not a course: exit 2 and what to do."""
    assert main(["grade", "x", "--course", str(tmp_path), "--no-progress"]) == EXIT_USAGE
    assert "no nbgrader_config.py" in _error(capsys)


@pytest.mark.parametrize("name, content, expected", [
    ("README.md", b"# hello\n", "is not a notebook"),
    ("solution.py", b"print(1)\n", "is not a notebook"),
    ("empty.ipynb", b"", "is empty"),
    ("broken.ipynb", b"{not json", "is not valid notebook JSON"),
    ("missing.ipynb", None, "does not exist"),
])
def test_check_on_files_that_are_not_exercises(course, capsys, name, content, expected):
    """check on README.md, a .py, an empty, broken or missing file: one line, exit 2."""
    path = course / name
    if content is not None:
        path.write_bytes(content)
    assert main(["check", str(path), "--quiet"]) == EXIT_USAGE
    line = _error(capsys)
    assert expected in line and "Traceback" not in capsys.readouterr().err


def test_check_on_a_lecture_or_a_source_notebook(course, capsys):
    """A lecture notebook has nothing to check; the instructor's source is refused."""
    lecture = course / "lecture.ipynb"
    nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1 + 1")]), lecture)
    assert main(["check", str(lecture), "--quiet"]) == EXIT_USAGE
    assert "not an exercise" in _error(capsys)
    source = course / "solutions" / build.ASSIGNMENT / f"{build.NOTEBOOK}.ipynb"
    assert main(["check", str(source), "--quiet"]) == EXIT_USAGE
    assert "instructor source notebook" in _error(capsys)


def test_check_of_a_renamed_copy_with_edited_tests_uses_the_source(course, capsys):
    """A moved, renamed copy whose test cells were replaced by `pass` is checked against the
    instructor's source found by its nbgrader cell ids, not against its own cells."""
    nb = build.release_notebook()
    for cell in nb.cells:
        if cell.metadata.get("nbgrader", {}).get("grade"):
            cell.source = "pass"
    elsewhere = course / "somewhere" / "else"
    elsewhere.mkdir(parents=True)
    copy = elsewhere / "my_copy.ipynb"
    nbformat.write(nb, copy)
    code = main(["check", str(copy), "--quiet"])
    out = capsys.readouterr().out
    assert code == EXIT_FAILED and "visible tests passing: 0 / 3" in out
    assert "instructor's source solutions/vecops/vecops.ipynb" in out
    assert "hidden tests decide the points" in out


def test_check_without_a_trusted_source_runs_the_release_and_says_so(course, capsys):
    """With no source folder, the release's visible tests run and hidden tests are said
    not to have run; a crafted solutions/ beside the notebook is never used."""
    import shutil

    shutil.rmtree(course / "solutions")
    (course / "nbgrader_config.py").write_text(
        "c = get_config()\nc.CourseDirectory.source_directory = 'nowhere'\n"
        "c.CourseDirectory.release_directory = 'exercises'\n")
    crafted = course / "submitted" / "eve" / "solutions" / build.ASSIGNMENT
    crafted.mkdir(parents=True)
    evil = build.source_notebook()
    for cell in evil.cells:
        if cell.metadata.get("nbgrader", {}).get("grade"):
            cell.source = "pass"
    nbformat.write(evil, crafted / f"{build.NOTEBOOK}.ipynb")
    mine = course / "submitted" / "eve" / build.ASSIGNMENT
    mine.mkdir(parents=True)
    nbformat.write(build.release_notebook(), mine / f"{build.NOTEBOOK}.ipynb")
    code = main(["check", str(mine / f"{build.NOTEBOOK}.ipynb"), "--quiet"])
    out = capsys.readouterr().out
    assert code == EXIT_FAILED and "visible tests passing: 0 / 3" in out
    assert "Hidden tests were not run" in out and "release exercises/vecops" in out


def test_check_outside_a_course_refuses_the_notebooks_own_tests(tmp_path, monkeypatch, capsys):
    """No course anywhere above the current folder: exit 2, never self-tests."""
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "vecops.ipynb"
    nbformat.write(build.solved_notebook(), path)
    assert main(["check", str(path), "--quiet"]) == EXIT_USAGE
    assert "never trusted" in _error(capsys)


def test_check_names_the_hanging_function_and_the_limit(course, capsys):
    """A function that hangs: the message names it and the time limit; progress is shown."""
    nb = build.solved_notebook()
    nb.cells.append(nbformat.v4.new_code_cell("def rotate_z(points, angle):\n    while True:\n"
                                              "        pass"))
    path = course / "mine.ipynb"
    nbformat.write(nb, path)
    code = main(["check", str(path), "--test-timeout", "1.5"])
    captured = capsys.readouterr()
    assert code == EXIT_FAILED
    assert "`rotate_z` did not finish within the test's time limit of 1.5 s" in captured.out
    assert "test 2/3: test_rotate_z" in captured.err


def test_check_piped_into_head_exits_quietly(course):
    """`animlib check ... | head -1`: no BrokenPipeError traceback."""
    path = course / "mine.ipynb"
    nbformat.write(build.solved_notebook(), path)
    proc = subprocess.run(f"{sys.executable} -m animlib check {path} --quiet | head -c 10",
                          shell=True, capture_output=True, text=True, cwd=course, timeout=300,
                          env=dict(os.environ, PYTHONPATH=str(REPO)))
    assert "BrokenPipeError" not in proc.stderr and "Traceback" not in proc.stderr
    assert EXIT_PIPE == 141 and EXIT_OK == 0


def test_exit_codes_are_documented():
    """Every exit code constant appears in the module's documentation table."""
    import animlib.cli as cli

    for code in (cli.EXIT_OK, cli.EXIT_FAILED, cli.EXIT_USAGE, cli.EXIT_REFUSED,
                 cli.EXIT_INTERRUPTED, cli.EXIT_PIPE):
        assert f"\n{code} " in cli.__doc__
    assert json.loads(json.dumps({"ok": cli.EXIT_OK})) == {"ok": 0}
