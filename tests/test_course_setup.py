"""What students and instructors meet first: their work is never lost, their copy holds no
solutions, the course's commands say what to do, and figures show Chinese terms."""

import json
import os
import pathlib
import shutil
import subprocess
import sys
import warnings

import nbformat
import pytest

from animlib.release import MANIFEST, EditedReleaseError, release, student_copy

REPO = pathlib.Path(__file__).resolve().parents[1]
ASSIGNMENT = "03_rotations"
NOTEBOOK = "rotations.ipynb"
MARKERS = ("BEGIN SOLUTION", "END SOLUTION", "BEGIN HIDDEN TESTS", "END HIDDEN TESTS")


def _scratch_course(tmp_path):
    root = tmp_path / "course"
    (root / "solutions").mkdir(parents=True)
    shutil.copy2(REPO / "nbgrader_config.py", root / "nbgrader_config.py")
    shutil.copytree(REPO / "solutions" / ASSIGNMENT, root / "solutions" / ASSIGNMENT)
    return root


def _edit_source(root, text):
    path = root / "solutions" / ASSIGNMENT / NOTEBOOK
    notebook = nbformat.read(path, as_version=4)
    notebook.cells[0].source += "\n\n" + text
    nbformat.write(notebook, path)


@pytest.mark.slow
def test_release_never_overwrites_a_students_edit(tmp_path):
    """Regenerating keeps an edited exercise; a changed release refuses instead of overwriting."""
    root = _scratch_course(tmp_path)
    released = root / "exercises" / ASSIGNMENT / NOTEBOOK
    release([ASSIGNMENT], root=root)
    assert released.read_bytes() == (REPO / "exercises" / ASSIGNMENT / NOTEBOOK).read_bytes()
    extra = released.parent / "my_notes.py"
    extra.write_text("# a student's own file\n")
    notebook = nbformat.read(released, as_version=4)
    notebook.cells[-1].source += "\n# my answer"
    nbformat.write(notebook, released)
    edited = released.read_bytes()

    release([ASSIGNMENT], root=root)  # nothing changed in solutions/: the edit stays
    assert released.read_bytes() == edited

    _edit_source(root, "A sentence the instructor added.")
    with pytest.raises(EditedReleaseError, match="not overwriting edited exercise files"):
        release([ASSIGNMENT], root=root)
    assert released.read_bytes() == edited, "a refused release must write nothing"
    assert extra.read_text() == "# a student's own file\n"

    release([ASSIGNMENT], root=root, force=True)  # the instructor's explicit choice
    assert "A sentence the instructor added." in released.read_text()
    assert extra.is_file(), "files outside the release are never removed"


@pytest.mark.slow
def test_release_updates_an_untouched_exercise(tmp_path):
    """An exercise nobody edited follows the source; the manifest records what was written."""
    root = _scratch_course(tmp_path)
    release([ASSIGNMENT], root=root)
    _edit_source(root, "Second edition.")
    release([ASSIGNMENT], root=root)
    released = root / "exercises" / ASSIGNMENT / NOTEBOOK
    assert "Second edition." in released.read_text()
    manifest = json.loads((root / "exercises" / MANIFEST).read_text())
    import hashlib

    assert manifest[f"{ASSIGNMENT}/{NOTEBOOK}"] == hashlib.sha256(released.read_bytes()).hexdigest()


def test_committed_manifest_matches_the_release():
    """exercises/.release-manifest.json holds the checksum of every committed release file."""
    import hashlib

    manifest = json.loads((REPO / "exercises" / MANIFEST).read_text())
    files = sorted(
        p.relative_to(REPO / "exercises").as_posix()
        for p in (REPO / "exercises").rglob("*")
        if p.is_file() and p.name != MANIFEST and ".ipynb_checkpoints" not in p.parts
    )
    assert sorted(manifest) == files
    for rel in files:
        assert manifest[rel] == hashlib.sha256((REPO / "exercises" / rel).read_bytes()).hexdigest(), rel


def test_make_course_never_regenerates_the_release():
    """`make course` serves the committed release and runs no command that writes exercises/."""
    done = subprocess.run(["make", "-n", "course"], cwd=REPO, capture_output=True, text=True,
                          env={**os.environ, "MAKEFLAGS": ""})
    assert done.returncode == 0, done.stderr
    assert "animlib.release" not in done.stdout
    assert "generate_assignment" not in done.stdout
    assert "token=" in done.stdout, "make course prints the one usable (tokenised) link"


def test_student_copy_holds_no_solution_or_hidden_test(tmp_path):
    """The student copy has the course and the release but no solutions, specs or hidden tests."""
    dest = student_copy(tmp_path / "student")
    assert (dest / "course" / "index.ipynb").is_file()
    assert (dest / "exercises" / ASSIGNMENT / NOTEBOOK).is_file()
    assert (dest / "Makefile").is_file() and (dest / "animlib" / "__init__.py").is_file()
    for forbidden in ("solutions", "tests", "nbgrader_config.py", "submitted", "gradebook.db"):
        assert not (dest / forbidden).exists(), forbidden
    for notebook in dest.rglob("*.ipynb"):
        text = notebook.read_text(encoding="utf-8")
        assert not any(m in text for m in MARKERS), f"{notebook}: a solution or hidden-test marker"
        # every notebook of the copy is a lecture or a released exercise, byte for byte
        # (tests/test_exercises.py checks that the release leaks no solution line)
        rel = notebook.relative_to(dest)
        assert rel.parts[0] in {"course", "exercises"}, rel
        assert notebook.read_bytes() == (REPO / rel).read_bytes(), rel


def test_student_copy_refuses_a_folder_in_use(tmp_path):
    """The copy is written only into a new or empty folder outside the course."""
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "work.ipynb").write_text("{}")
    with pytest.raises(ValueError, match="`dest`.*not empty"):
        student_copy(tmp_path / "used")
    with pytest.raises(ValueError, match="`dest` outside the course"):
        student_copy(REPO / "exercises" / "copy")


def test_release_command_reports_edits_in_one_line_per_file(tmp_path):
    """The command line exits 2 with the edited files listed and what to do."""
    root = _scratch_course(tmp_path)
    release([ASSIGNMENT], root=root)
    released = root / "exercises" / ASSIGNMENT / NOTEBOOK
    released.write_text(released.read_text() + " ")
    _edit_source(root, "Changed.")
    done = subprocess.run([sys.executable, "-m", "animlib.release", ASSIGNMENT, "--root", str(root)],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert str(released) in done.stderr and "--force" in done.stderr
    assert "Traceback" not in done.stderr


def test_chinese_terms_render_with_a_cjk_font(tmp_path):
    """With the course's matplotlibrc, a figure with Chinese text has no missing glyph."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with matplotlib.rc_context(fname=str(REPO / "animlib" / "data" / "matplotlibrc")):
        fig, ax = plt.subplots()
        ax.set_title("逆向运动学 (inverse kinematics)")
        ax.set_xlabel("时间 t (s)")
        with warnings.catch_warnings():
            warnings.filterwarnings("error", message=".*missing from font")
            fig.savefig(tmp_path / "cjk.png")
        plt.close(fig)


def test_set_up_installs_the_cjk_font_and_points_matplotlib_to_it():
    """tools/system-deps.sh installs fonts-noto-cjk and the Makefile exports MATPLOTLIBRC."""
    assert "fonts-noto-cjk" in (REPO / "tools" / "system-deps.sh").read_text()
    assert "MATPLOTLIBRC" in (REPO / "Makefile").read_text()
