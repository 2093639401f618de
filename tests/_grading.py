"""Grade exercise notebooks the way the course does, and return points per graded cell.

The tests of the exercise pipeline (``tests/test_exercises.py``) only ever look at
the *outcome* of grading: a mapping ``{grade_id: points earned}`` for every graded
(autograder-test) cell of a notebook. This module is the only place that knows how
the grading runs, so the execution engine can be replaced (issue 3: the hardened
grader ``animlib.grader``) by changing the bodies below, not the tests.

The engine is the hardened grader of issue 3, :mod:`animlib.grader` (the same
engine as ``animlib grade``): each submission's code runs in a fresh, isolated
sandbox process (bubblewrap namespaces, user ``nobody``, resource limits, an
audit hook), while the source notebook's tests, hidden ones included, run in
this trusted process with the student's functions replaced by proxies that
exchange plain data only. One sandbox (one NumPy import) serves every
submission of a call; each submission still starts from a clean fork. The
per-submission results (tests, messages, notes) are written to
``<workdir>/results.json`` for debugging.

Keys are the grade_ids of the graded cells (nbgrader's "autograder tests" cells,
which hold the points); the answer cells students fill in carry no points of their
own. A submission that the grader cannot grade at all raises ``GradingError``.
"""

from __future__ import annotations

import json
import pathlib
import re

__all__ = ["GradingError", "score_notebook", "score_notebooks"]

REPO = pathlib.Path(__file__).resolve().parents[1]
_STUDENT_ID = re.compile(r"^[A-Za-z0-9_-]+$")


class GradingError(RuntimeError):
    """The grader failed for a whole submission (not a failing test: that scores 0)."""


def _source_notebooks(assignment, root):
    folder = root / "solutions" / assignment
    notebooks = sorted(p.stem for p in folder.glob("*.ipynb"))
    if not notebooks:
        raise ValueError(f"Expected `assignment` to name a folder of {root / 'solutions'} with notebooks, got {assignment!r}")
    return notebooks


def _pick_notebook(assignment, path, notebook, names):
    if notebook is None:
        notebook = pathlib.Path(path).stem if pathlib.Path(path).stem in names else None
        if notebook is None and len(names) == 1:
            notebook = names[0]
    if notebook not in names:
        raise ValueError(f"Expected `notebook` to be one of {names} for {assignment!r}, got {notebook!r}")
    return notebook


def score_notebooks(assignment, submissions, *, workdir, notebook=None, root=None):
    """Autograde several submissions of one notebook in a single grading run.

    Parameters
    ----------
    assignment : str
        The assignment (a folder of ``solutions/``), e.g. ``"03_rotations"``.
    submissions : mapping of str to path-like
        ``{student_id: notebook_path}``; student ids are letters, digits, ``_`` and ``-``.
    workdir : path-like
        An empty scratch folder (e.g. pytest's ``tmp_path``); the course copy goes there.
    notebook : str, optional
        The notebook's name in the assignment, without ``.ipynb``. By default the
        submission file's stem when it matches, else the assignment's only notebook.
    root : path-like, optional
        The course whose ``solutions/`` and ``nbgrader_config.py`` are used (the repository).

    Returns
    -------
    dict of str to dict of str to float
        ``{student_id: {grade_id: points earned}}``, one entry per graded cell.

    Raises
    ------
    ValueError
        For an unknown assignment or notebook, or a bad student id.
    GradingError
        If the grader fails or leaves a submission ungraded.
    """
    root = pathlib.Path(root) if root is not None else REPO
    names = _source_notebooks(assignment, root)
    submissions = {str(k): pathlib.Path(v) for k, v in submissions.items()}
    if not submissions:
        return {}
    for student in submissions:
        if not _STUDENT_ID.match(student):
            raise ValueError(f"Expected student ids of letters, digits, '_' and '-', got {student!r}")
    targets = {s: _pick_notebook(assignment, p, notebook, names) for s, p in submissions.items()}
    return _grade(root, assignment, submissions, targets, pathlib.Path(workdir))


def _grade(root, assignment, submissions, targets, workdir):
    from animlib.grader.engine import grade_notebook
    from animlib.grader.notebook import load_source
    from animlib.grader.sandbox import Sandbox, SandboxConfig

    sources = {}
    for name in set(targets.values()):
        sources[name] = load_source(root / "solutions" / assignment / f"{name}.ipynb", name=name)
    forbidden = tuple(dict.fromkeys(m for src in sources.values() for m in src.forbidden_modules))
    scores, results = {}, {}
    with Sandbox(SandboxConfig(forbidden_modules=forbidden)) as sandbox:
        for student, path in submissions.items():
            source = sources[targets[student]]
            try:
                raw = path.read_bytes()
            except OSError as error:
                raise GradingError(f"cannot read the submission of {student}: {error}") from None
            try:
                result = grade_notebook(source, raw, sandbox=sandbox, notebook_name=targets[student],
                                        student_id=student)
            except Exception as error:  # noqa: BLE001 - an infrastructure failure
                raise GradingError(f"the grader failed for {student}: {error}") from error
            results[student] = result
            scores[student] = {t["grade_id"]: float(t["points"]) for t in result["tests"]}
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "results.json").write_text(json.dumps(results, indent=1), encoding="utf-8")
    return scores


def score_notebook(assignment, notebook_path, *, workdir, notebook=None, root=None):
    """Autograde one submission; return ``{grade_id: points earned}`` for every graded cell.

    See :func:`score_notebooks` (this is one student, ``"student"``).
    """
    return score_notebooks(assignment, {"student": notebook_path}, workdir=workdir, notebook=notebook, root=root)["student"]
