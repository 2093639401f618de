"""Regenerate the student release ``exercises/`` from the instructor notebooks ``solutions/``.

``python -m animlib.release [ASSIGNMENT ...] [--db] [--force]`` (``make exercises``) runs
``nbgrader generate_assignment`` for each assignment (every folder of ``solutions/`` by
default) in a scratch copy of the course (whose ``nbgrader_config.py`` makes
``exercises/`` nbgrader's release folder), normalises every released notebook so that
regeneration is reproducible byte for byte, and merges the result into ``exercises/``
without ever losing a student's work:

* a released file is replaced only when it is exactly what the previous release wrote
  (its checksum is in ``exercises/.release-manifest.json``); a file someone edited is
  kept when the release did not change, and otherwise nothing is written and the
  command fails with the list of edited files (``--force`` overwrites: instructors only);
* files that are not part of the release (a student's own files, checkpoints) are
  never touched.

Normalisation:

* no outputs and no execution counts;
* cell metadata keeps only ``nbgrader``, ``animlib``, ``tags``, ``editable``
  and ``deletable``; notebook metadata keeps only a standard Python 3
  ``kernelspec``, ``language_info.name`` and the course's ``animlib`` settings;
* every cell has an id (missing ids become ``cell-<index>``);
* written by ``nbformat.writes`` (sources as lists of lines, sorted keys,
  one-space indent) plus a final newline.

``python -m animlib.release --student-copy DEST`` (``make student-copy DEST=...``)
writes a copy of the course for students: no ``solutions/``, no hidden tests.

``tests/test_exercises.py`` regenerates the release into a scratch copy of the
course and fails on any difference from the committed ``exercises/``. See
``docs/authoring-exercises.md``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import pathlib
import shutil
import subprocess
import sys

__all__ = [
    "KERNELSPEC",
    "list_assignments",
    "normalize_notebook",
    "normalize_file",
    "nbgrader_env",
    "release",
    "EditedReleaseError",
    "MANIFEST",
    "STUDENT_COPY_INCLUDE",
    "student_copy",
    "main",
]

REPO = pathlib.Path(__file__).resolve().parents[1]

#: The kernelspec every released notebook carries (whatever the author's Jupyter wrote).
KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}

_CELL_METADATA_KEPT = ("nbgrader", "animlib", "tags", "editable", "deletable")


def list_assignments(root=None):
    """Return the sorted names of the assignments in ``<root>/solutions/``.

    An assignment is a folder of ``solutions/`` that holds at least one notebook.

    Parameters
    ----------
    root : path-like, optional
        Course root (the repository root by default).

    Returns
    -------
    list of str
        Folder names of ``solutions/`` (empty when there is none).

    See Also
    --------
    release : release them.
    docs/authoring-exercises.md : the exercise pipeline (solutions/ to exercises/).

    Examples
    --------
    >>> "03_rotations" in list_assignments()
    True
    """
    root = pathlib.Path(root) if root is not None else REPO
    source = root / "solutions"
    if not source.is_dir():
        return []
    return sorted(p.name for p in source.iterdir() if p.is_dir() and any(p.glob("*.ipynb")))


def normalize_notebook(notebook):
    """Return a copy of a notebook (a JSON ``dict``) without volatile metadata.

    Parameters
    ----------
    notebook : dict
        The notebook as parsed JSON (nbformat 4).

    Returns
    -------
    dict
        Outputs and execution counts cleared, metadata reduced to what the
        course needs (see the module docstring).

    See Also
    --------
    normalize_file : the same for a file, in place.
    docs/authoring-exercises.md : the exercise pipeline (solutions/ to exercises/).

    Examples
    --------
    >>> nb = {"cells": [{"cell_type": "code", "source": "1", "outputs": [{"x": 1}],
    ...                  "execution_count": 3, "metadata": {"scrolled": True}}],
    ...       "metadata": {"widgets": {}}, "nbformat": 4, "nbformat_minor": 5}
    >>> out = normalize_notebook(nb)
    >>> out["cells"][0]["outputs"], out["cells"][0]["execution_count"], out["cells"][0]["id"]
    ([], None, 'cell-0')
    """
    notebook = json.loads(json.dumps(notebook))  # deep copy
    cells = []
    for index, cell in enumerate(notebook.get("cells", [])):
        metadata = {k: cell.get("metadata", {})[k] for k in _CELL_METADATA_KEPT if k in cell.get("metadata", {})}
        source = cell.get("source", "")
        if isinstance(source, list):
            source = "".join(source)
        out = {
            "cell_type": cell["cell_type"],
            "id": cell.get("id") or f"cell-{index}",
            "metadata": metadata,
            "source": source,
        }
        if cell["cell_type"] == "code":
            out["execution_count"] = None
            out["outputs"] = []
        if "attachments" in cell:
            out["attachments"] = cell["attachments"]
        cells.append(out)
    language = notebook.get("metadata", {}).get("language_info", {}).get("name", "python")
    metadata = {"kernelspec": dict(KERNELSPEC), "language_info": {"name": language}}
    if "animlib" in notebook.get("metadata", {}):  # the course's own settings (read by animlib.grader)
        metadata["animlib"] = notebook["metadata"]["animlib"]
    return {
        "cells": cells,
        "metadata": metadata,
        "nbformat": 4,
        "nbformat_minor": max(5, int(notebook.get("nbformat_minor", 5))),
    }


def _dumps(notebook):
    # nbformat's own layout: sources split into lines, sorted keys, one-space indent.
    import nbformat

    return nbformat.writes(nbformat.from_dict(notebook), version=4) + "\n"


def normalize_file(path):
    """Normalise the notebook at ``path`` in place (see :func:`normalize_notebook`).

    Parameters
    ----------
    path : path-like
        A notebook file (nbformat 4 JSON, UTF-8).

    Returns
    -------
    bool
        Whether the file changed.

    See Also
    --------
    normalize_notebook : the normalisation.
    docs/authoring-exercises.md : the exercise pipeline (solutions/ to exercises/).

    Examples
    --------
    >>> import tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "demo.ipynb"
    >>> cell = {"cell_type": "code", "source": "1 + 1", "outputs": [{"output_type": "stream"}],
    ...         "execution_count": 7, "metadata": {}}
    >>> _ = path.write_text(json.dumps({"cells": [cell], "metadata": {}, "nbformat": 4,
    ...                                 "nbformat_minor": 5}), encoding="utf-8")
    >>> normalize_file(path), normalize_file(path)     # changed the first time only
    (True, False)
    """
    path = pathlib.Path(path)
    text = path.read_text(encoding="utf-8")
    new = _dumps(normalize_notebook(json.loads(text)))
    if new != text:
        path.write_text(new, encoding="utf-8")
        return True
    return False


def nbgrader_env():
    """Environment for nbgrader commands: this interpreter's ``bin`` first on ``PATH``.

    nbgrader runs ``alembic`` from ``PATH`` when it creates a gradebook.

    Returns
    -------
    dict of str
        A copy of ``os.environ`` with ``PATH`` starting at ``sys.executable``'s
        folder.

    See Also
    --------
    release : runs nbgrader with it.
    docs/authoring-exercises.md : the exercise pipeline (solutions/ to exercises/).

    Examples
    --------
    >>> env = nbgrader_env()
    >>> env["PATH"].split(os.pathsep)[0] == str(pathlib.Path(sys.executable).parent)
    True
    """
    env = dict(os.environ)
    bindir = str(pathlib.Path(sys.executable).parent)
    env["PATH"] = bindir + os.pathsep + env.get("PATH", "")
    env.setdefault("MPLBACKEND", "Agg")
    env.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    return env


def _run_nbgrader(args, root):
    cmd = [sys.executable, "-m", "nbgrader", *args]
    done = subprocess.run(cmd, cwd=root, env=nbgrader_env(), capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(
            f"`nbgrader {' '.join(args)}` failed in {root} (exit {done.returncode}):\n{done.stdout}\n{done.stderr}"
        )
    return done


#: Where the release records what it wrote (relative path -> sha256), to tell an
#: untouched released file from one a student edited.
MANIFEST = ".release-manifest.json"


class EditedReleaseError(RuntimeError):
    """Regenerating the release would overwrite files that someone edited.

    Attributes
    ----------
    paths : list of pathlib.Path
        The released files that were edited and would be overwritten.

    See Also
    --------
    release : raises it; ``force=True`` overwrites.
    docs/authoring-exercises.md : the exercise pipeline (solutions/ to exercises/).
    """

    def __init__(self, paths):
        self.paths = list(paths)
        listing = "\n".join(f"  {p}" for p in self.paths)
        super().__init__(
            "not overwriting edited exercise files (a student's work?):\n"
            f"{listing}\n"
            "The release of these files changed since they were edited; nothing was written. Work on a copy of the exercise "
            "(e.g. `make student-copy DEST=~/my-course`), move your file away, or, as the "
            "instructor, run `python -m animlib.release --force` (`make exercises FORCE=1`)."
        )


def _sha256(path):
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def _read_manifest(exercises):
    try:
        return json.loads((exercises / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def _write_manifest(exercises, manifest):
    text = json.dumps(dict(sorted(manifest.items())), indent=1) + "\n"
    path = exercises / MANIFEST
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def release(assignments=None, root=None, *, database=False, force=False):
    """Regenerate ``<root>/exercises/<assignment>/`` from ``<root>/solutions/<assignment>/``.

    The release is generated in a scratch copy of the course and then merged into
    ``exercises/`` without ever losing a student's work: a released file is
    replaced only when it is exactly what the previous release wrote (its
    checksum is in ``exercises/.release-manifest.json``) or when ``force`` is
    given; files that are not part of the release (a student's extra files,
    checkpoints) are never touched.

    Parameters
    ----------
    assignments : iterable of str, optional
        Assignment names (folders of ``solutions/``); all of them by default.
    root : path-like, optional
        Course root holding ``nbgrader_config.py`` and ``solutions/`` (the
        repository root by default). Tests pass a scratch copy.
    database : bool, optional
        Also record the assignment in the course's ``gradebook.db`` (needed before
        ``nbgrader autograde``). Off by default: the release does not depend on it,
        and skipping it saves nbgrader's ``alembic`` start-up.
    force : bool, optional
        Overwrite released files even when they were edited (the instructor's
        choice; never the default).

    Returns
    -------
    list of pathlib.Path
        The released notebooks, sorted.

    Raises
    ------
    ValueError
        If ``root`` holds no ``nbgrader_config.py`` or an assignment has no
        folder in ``solutions/``.
    EditedReleaseError
        If a released file was edited since the last release and would change
        (nothing is written then).
    RuntimeError
        If nbgrader fails (its output is in the message).

    See Also
    --------
    student_copy : a student's copy of the released course.
    list_assignments : the assignments it can release.
    docs/authoring-exercises.md : the exercise pipeline (solutions/ to exercises/).
    """
    import tempfile

    root = pathlib.Path(root).resolve() if root is not None else REPO
    names = list(assignments) if assignments is not None else list_assignments(root)
    if not (root / "nbgrader_config.py").is_file():
        raise ValueError(f"Expected `root` to hold nbgrader_config.py, got {root}")
    for name in names:
        if not (root / "solutions" / name).is_dir():
            raise ValueError(f"Expected `assignments` to name folders of {root / 'solutions'}, got {name!r}")
    if not names:
        return []
    exercises = root / "exercises"
    with tempfile.TemporaryDirectory(prefix="animlib-release-") as scratch:
        scratch = pathlib.Path(scratch)
        shutil.copy2(root / "nbgrader_config.py", scratch / "nbgrader_config.py")
        for name in names:
            shutil.copytree(root / "solutions" / name, scratch / "solutions" / name,
                            ignore=shutil.ignore_patterns(".ipynb_checkpoints", "__pycache__"))
        # With `database`, nbgrader records the assignment and its grade cells in the
        # course's own gradebook while it writes the release into the scratch copy.
        flags = ["--force", *(["--CourseDirectory.db_url=sqlite:///" + str(root / "gradebook.db")]
                              if database else ["--no-db"])]
        if assignments is None:  # every assignment in one nbgrader run (its assignment ids are globs)
            _run_nbgrader(["generate_assignment", "*", *flags], scratch)
        else:
            for name in names:
                _run_nbgrader(["generate_assignment", name, *flags], scratch)
        fresh = {}
        for name in names:
            target = scratch / "exercises" / name
            if not target.is_dir():  # a config that releases elsewhere: take nbgrader's output
                shutil.copytree(scratch / "release" / name, target)
            for path in sorted(target.rglob("*")):
                if not path.is_file() or ".ipynb_checkpoints" in path.parts:
                    continue
                if path.suffix == ".ipynb":
                    normalize_file(path)
                fresh[path.relative_to(scratch / "exercises").as_posix()] = path.read_bytes()
        manifest = _read_manifest(exercises)
        keep, conflicts = set(), []
        for rel, content in fresh.items():
            current = exercises / rel
            if force or not current.exists() or current.read_bytes() == content:
                continue
            if manifest.get(rel) == _sha256(current):
                continue  # untouched since the last release: update it
            if manifest.get(rel) == hashlib.sha256(content).hexdigest():
                keep.add(rel)  # edited, and the release did not change: nothing to do
            else:
                conflicts.append(current)  # edited, and the release changed
        if conflicts:
            raise EditedReleaseError(conflicts)
        released = []
        for rel, content in fresh.items():
            current = exercises / rel
            if current.suffix == ".ipynb":
                released.append(current)
            if rel in keep:
                continue
            current.parent.mkdir(parents=True, exist_ok=True)
            if not current.exists() or current.read_bytes() != content:
                current.write_bytes(content)
            manifest[rel] = hashlib.sha256(content).hexdigest()
        _write_manifest(exercises, manifest)
    return sorted(released)


#: What a student's copy of the course holds (paths relative to the course root).
STUDENT_COPY_INCLUDE = ("README.md", "LICENSE", "Makefile", "pyproject.toml", "environment.yml",
                        "tools", "animlib", "course", "exercises", "docs")
_STUDENT_COPY_IGNORE = shutil.ignore_patterns(
    "__pycache__", "*.pyc", "*.egg-info", ".ipynb_checkpoints", "solutions", "submitted",
    "autograded", "feedback", "gradebook.db*", ".grader")


def student_copy(dest, root=None):
    """Write a student's copy of the course to ``dest``: no solutions, no hidden tests.

    The copy holds the library, the lecture notebooks, the released exercises
    (``exercises/``, which never contain a solution or a hidden test: a test
    checks it), the docs and the set-up files, so that ``make course`` works in
    it. It leaves out ``solutions/`` (the instructor notebooks with solutions
    and hidden tests), ``tests/`` (whose exercise specs hold the solutions'
    buggy variants), ``nbgrader_config.py`` and every grading folder.
    ``animlib check`` there runs the visible tests only and says so.

    Parameters
    ----------
    dest : path-like
        A folder that does not exist yet (or is empty).
    root : path-like, optional
        Course root (the repository by default).

    Returns
    -------
    pathlib.Path
        ``dest``.

    Raises
    ------
    ValueError
        If ``dest`` exists and is not an empty folder, or lies inside ``root``.

    See Also
    --------
    release : the exercises it copies.
    docs/authoring-exercises.md : the exercise pipeline (solutions/ to exercises/).
    """
    root = pathlib.Path(root).resolve() if root is not None else REPO
    dest = pathlib.Path(dest).expanduser().resolve()
    if dest.exists() and (not dest.is_dir() or any(dest.iterdir())):
        raise ValueError(f"Expected `dest` to be a new or empty folder, got {dest} (not empty)")
    if dest == root or root in dest.parents:
        raise ValueError(f"Expected `dest` outside the course at {root}, got {dest}")
    dest.mkdir(parents=True, exist_ok=True)
    for name in STUDENT_COPY_INCLUDE:
        source = root / name
        if source.is_dir():
            shutil.copytree(source, dest / name, ignore=_STUDENT_COPY_IGNORE, symlinks=False)
        elif source.is_file():
            shutil.copy2(source, dest / name)
    return dest


def main(argv=None):
    """Command line: ``python -m animlib.release [ASSIGNMENT ...]``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``):
        assignment names, ``--root``, ``--db``, ``--student-copy DEST``,
        ``--force``.

    Returns
    -------
    int
        The exit code: 0 on success, 2 on a bad assignment, root or destination
        or an edited release.

    See Also
    --------
    release, student_copy : what the command runs.
    docs/authoring-exercises.md : the exercise pipeline (solutions/ to exercises/).
    """
    parser = argparse.ArgumentParser(
        prog="python -m animlib.release",
        description="Regenerate exercises/ (the student release) from solutions/ with nbgrader.",
    )
    parser.add_argument("assignments", nargs="*", help="assignment folders of solutions/ (default: all)")
    parser.add_argument("--root", default=None, help="course root (default: the repository)")
    parser.add_argument("--db", action="store_true", help="also record the assignments in gradebook.db")
    parser.add_argument("--student-copy", metavar="DEST", default=None,
                        help="write a student's copy of the course (no solutions, no hidden tests) to DEST")
    parser.add_argument("--force", action="store_true",
                        help="overwrite released files even if they were edited (instructors only)")
    args = parser.parse_args(argv)
    if args.student_copy is not None:
        try:
            dest = student_copy(args.student_copy, root=args.root)
        except ValueError as exc:
            print(f"animlib.release: {exc}", file=sys.stderr)
            return 2
        print(f"student copy written to {dest}: cd there and run `make course`")
        return 0
    try:
        paths = release(args.assignments or None, root=args.root, database=args.db, force=args.force)
    except (ValueError, EditedReleaseError) as exc:
        print(f"animlib.release: {exc}", file=sys.stderr)
        return 2
    for path in paths:
        print(f"released {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
