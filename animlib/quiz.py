r"""Per-student variants of the review quizzes (something nbgrader does not have).

A quiz notebook's locked set-up cell draws its numbers from a generator seeded
by the student's id and the assignment::

    rng = variant("quiz_03", student_id())
    theta = rng.choice([60, 75, 90, 105, 120])     # the student sees their own numbers

and the hidden tests, run by the grader for that student, draw the same numbers
and recompute the expected answers with :mod:`animlib`. Two students get
different numbers, so copying a classmate's answers scores 0 on those questions.
(Two students can still draw the same numbers by chance: the quizzes draw from
ranges wide enough that this happens for a given pair and question with a
probability of about 1 % or less.)

The seed is the SHA-256 digest of ``assignment + "\0" + student`` read as one
integer, so it is the same on every machine, Python and NumPy version that
keeps ``numpy.random.default_rng``'s stream (PCG64).

Which student (:func:`student_id`), first match wins:

1. the environment variable ``ANIMLIB_STUDENT_ID``: the grader sets it, in the
   student's sandbox and in its trusted test process, to the id it is grading;
   ``animlib check --student ID`` sets it for the visible tests;
2. ``JUPYTERHUB_USER``: the notebook server's user on a JupyterHub;
3. for self-study, the id saved by :func:`set_student_id` in a file
   ``.animlib_student_id`` in the current folder (the notebook's) or in the
   home folder;
4. otherwise ``"anonymous"`` (everybody without an id shares one variant).

The grader's sandbox cannot import :mod:`animlib`, so a quiz's set-up cell
imports this module inside ``try`` and falls back to the few lines of
:func:`variant` and the environment part of :func:`student_id`;
``tests/test_quiz.py`` checks that each quiz's fallback draws the same numbers.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import pathlib
import re

import numpy as np

__all__ = [
    "STUDENT_ID_ENV",
    "ID_FILE_NAME",
    "DEFAULT_STUDENT",
    "variant_seed",
    "variant",
    "student_id",
    "set_student_id",
    "assert_answer_close",
    "assert_choice",
    "model_answers",
    "model_answers_markdown",
]

#: The environment variable that names the student being graded (set by the grader).
STUDENT_ID_ENV = "ANIMLIB_STUDENT_ID"
#: The file :func:`set_student_id` writes (in the notebook's folder or the home folder).
ID_FILE_NAME = ".animlib_student_id"
#: The id used when none is found.
DEFAULT_STUDENT = "anonymous"
_ID = re.compile(r"^[A-Za-z0-9_.@-]{1,128}$")


def _check_name(value, name):
    if not isinstance(value, str) or not value:
        raise TypeError(f"Expected `{name}` to be a non-empty string, got {value!r}")
    return value


def _check_student(student):
    student = _check_name(student, "student")
    if not _ID.match(student):
        raise ValueError(
            f"Expected `student` of 1-128 letters, digits and . _ @ -, got {student!r}")
    return student


def variant_seed(assignment, student):
    """The integer seed of ``(assignment, student)``: SHA-256 of ``assignment + "\\0" + student``.

    Parameters
    ----------
    assignment : str
        The assignment's folder name, e.g. ``"quiz_03"``.
    student : str
        The student's id.

    Returns
    -------
    int
        A 256-bit non-negative integer, the same on every machine.

    Raises
    ------
    TypeError
        If ``assignment`` or ``student`` is not a non-empty string.

    See Also
    --------
    variant : the generator seeded with it.
    hashlib.sha256 : the digest.
    docs/review-quizzes.md : how the per-student quizzes are made and graded.

    Examples
    --------
    >>> variant_seed("quiz_03", "alice") == variant_seed("quiz_03", "alice")
    True
    >>> variant_seed("quiz_03", "alice") != variant_seed("quiz_03", "bob")
    True
    """
    assignment = _check_name(assignment, "assignment")
    student = _check_name(student, "student")
    digest = hashlib.sha256(f"{assignment}\0{student}".encode("utf-8")).digest()
    return int.from_bytes(digest, "big")


def variant(assignment, student):
    """A generator seeded by the assignment and the student: the student's own quiz numbers.

    Parameters
    ----------
    assignment : str
        The assignment's folder name, e.g. ``"quiz_03"``.
    student : str
        The student's id (see :func:`student_id`).

    Returns
    -------
    numpy.random.Generator
        Deterministic: the same ``(assignment, student)`` always draws the same numbers.

    Raises
    ------
    TypeError
        If ``assignment`` or ``student`` is not a non-empty string.

    See Also
    --------
    variant_seed : the seed.
    student_id : which student.
    docs/review-quizzes.md : how the per-student quizzes are made and graded.

    Examples
    --------
    >>> a = variant("quiz_03", "alice").integers(0, 10**9)
    >>> b = variant("quiz_03", "alice").integers(0, 10**9)
    >>> bool(a == b)
    True
    """
    return np.random.default_rng(variant_seed(assignment, student))


def _id_files():
    return [pathlib.Path.cwd() / ID_FILE_NAME, pathlib.Path.home() / ID_FILE_NAME]


def student_id(default=DEFAULT_STUDENT):
    """The id of the student whose numbers a quiz shows (see the module docstring for the order).

    Parameters
    ----------
    default : str, optional
        Returned when no id is set anywhere.

    Returns
    -------
    str
        The id, or ``default`` when none is set.

    See Also
    --------
    set_student_id : save an id for self-study.
    variant : the numbers of that student.
    docs/review-quizzes.md : how the per-student quizzes are made and graded.

    Examples
    --------
    >>> import os
    >>> os.environ["ANIMLIB_STUDENT_ID"] = "alice"
    >>> student_id()
    'alice'
    >>> del os.environ["ANIMLIB_STUDENT_ID"]
    """
    for key in (STUDENT_ID_ENV, "JUPYTERHUB_USER"):
        value = os.environ.get(key, "").strip()
        if value:
            return value
    for path in _id_files():
        try:
            value = path.read_text(encoding="utf-8").strip()
        except OSError:
            continue
        if value:
            return value
    return default


def set_student_id(student, where="home"):
    """Save a student id for self-study, so quizzes show that student's numbers.

    Parameters
    ----------
    student : str
        1-128 letters, digits and ``. _ @ -``.
    where : {"home", "here"}, optional
        Write ``~/.animlib_student_id`` (every notebook of this user) or
        ``./.animlib_student_id`` (notebooks in the current folder only).

    Returns
    -------
    pathlib.Path
        The file written. ``ANIMLIB_STUDENT_ID`` and ``JUPYTERHUB_USER``, when
        set, still take precedence.

    Raises
    ------
    ValueError
        If ``student`` has other characters or ``where`` is unknown.

    See Also
    --------
    student_id : read it back.
    docs/review-quizzes.md : how the per-student quizzes are made and graded.

    Examples
    --------
    >>> import os, tempfile
    >>> before = os.getcwd()
    >>> os.chdir(tempfile.mkdtemp())
    >>> set_student_id("me", where="here").read_text(encoding="utf-8").strip()
    'me'
    >>> os.chdir(before)
    """
    student = _check_student(student)
    if where not in ("home", "here"):
        raise ValueError(f"Expected `where` to be 'home' or 'here', got {where!r}")
    path = (pathlib.Path.home() if where == "home" else pathlib.Path.cwd()) / ID_FILE_NAME
    path.write_text(student + "\n", encoding="utf-8")
    return path


def assert_answer_close(answer, expected, *, rtol=1e-3, atol=1e-6, name="answer"):
    """Assert a numeric answer (number or array) matches the expected one, with a readable message.

    Used by the quizzes' tests. ``None`` (an unanswered question) fails.

    Parameters
    ----------
    answer : float or array_like or None
        The student's answer (None: not answered).
    expected : float or array_like
        The right answer.
    rtol, atol : float, optional (keyword only)
        Relative and absolute tolerances, as in ``numpy.isclose``.
    name : str, optional (keyword only)
        The answer's name in messages (e.g. ``"ANSWER_A"``).

    Returns
    -------
    None
        The answer is right.

    Raises
    ------
    AssertionError
        If ``answer`` is None, not numeric, of another shape, non-finite or not
        within the tolerances (the message says which, not the right value).
    ValueError
        If ``expected`` is not finite.
    TypeError
        If ``expected`` is not numeric.

    See Also
    --------
    assert_choice : multiple-choice answers.
    animlib.testing.assert_array_close : the exercises' array check.
    docs/review-quizzes.md : how the per-student quizzes are made and graded.

    Examples
    --------
    >>> assert_answer_close(0.7071, np.sqrt(0.5))
    """
    if answer is None:
        raise AssertionError(f"{name} is not answered yet (still None)")
    try:
        actual = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        raise AssertionError(f"{name} should be a number or a list of numbers, got {type(answer).__name__}")
    from animlib._validation import check_array

    desired = check_array(expected, "expected")
    if actual.shape != desired.shape:
        raise AssertionError(f"{name} should have shape {desired.shape}, got {actual.shape}")
    if not np.all(np.isfinite(actual)):
        raise AssertionError(f"{name} holds NaN or infinity")
    if not np.allclose(actual, desired, rtol=rtol, atol=atol):
        raise AssertionError(f"{name} is not right (relative tolerance {rtol:g})")


def assert_choice(answer, expected, choices, *, name="answer"):
    """Assert a multiple-choice answer: ``answer`` must be one of ``choices`` and equal ``expected``.

    ``expected`` may be a set (several right choices, the answer a set too).

    Parameters
    ----------
    answer : object or set or None
        The student's choice (a set when several choices are right).
    expected : object or set
        The right choice(s).
    choices : collection
        The choices offered.
    name : str, optional (keyword only)
        The answer's name in messages.

    Returns
    -------
    None
        The answer is right.

    Raises
    ------
    AssertionError
        If ``answer`` is None, not among ``choices`` (or, for a set, not a set
        of them) or not the expected choice(s).

    See Also
    --------
    assert_answer_close : numeric answers.
    docs/review-quizzes.md : how the per-student quizzes are made and graded.

    Examples
    --------
    >>> assert_choice("b", "b", ["a", "b", "c"])
    """
    if answer is None:
        raise AssertionError(f"{name} is not answered yet (still None)")
    if isinstance(expected, (set, frozenset)):
        try:
            picked = set(answer)
        except TypeError:
            raise AssertionError(f"{name} should be a set of choices from {sorted(choices)}")
        if not picked <= set(choices):
            raise AssertionError(f"{name} should only hold choices from {sorted(choices)}")
        if picked != set(expected):
            raise AssertionError(f"{name} is not right")
        return
    if answer not in choices:
        raise AssertionError(f"{name} should be one of {list(choices)}, got {answer!r}")
    if answer != expected:
        raise AssertionError(f"{name} is not right")


_MODEL = re.compile(r"^#\s*Model answer:\s*(.*)$", re.MULTILINE)


@contextlib.contextmanager
def _as_student(student):
    before = os.environ.get(STUDENT_ID_ENV)
    os.environ[STUDENT_ID_ENV] = student
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(STUDENT_ID_ENV, None)
        else:
            os.environ[STUDENT_ID_ENV] = before


def _cell_text(cell):
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else str(source)


def model_answers(source_notebook, student):
    """The model answers of one student's quiz, for release after grading.

    Runs the instructor's notebook (``solutions/quiz_NN/quiz_NN.ipynb``: trusted
    code) with ``ANIMLIB_STUDENT_ID = student``: its set-up cell draws that
    student's numbers and its solution cells compute the answers. Each answer is
    paired with the ``# Model answer:`` comment of its hidden test.

    Parameters
    ----------
    source_notebook : path-like
        The quiz's source (instructor) notebook.
    student : str
        The student's id.

    Returns
    -------
    list of dict
        One ``{"question", "variable", "answer", "explanation"}`` per graded question, in order.

    Raises
    ------
    ValueError
        If the notebook has no answer cells of the quiz form (``ANSWER_X = None`` + solution).

    See Also
    --------
    model_answers_markdown : the same as a page.
    docs/review-quizzes.md : how the per-student quizzes are made and graded.
    """
    student = _check_student(student)
    notebook = json.loads(pathlib.Path(source_notebook).read_text(encoding="utf-8"))
    namespace = {"__name__": "model_answers"}
    rows, pending = [], None
    with _as_student(student):
        for cell in notebook.get("cells", []):
            meta = cell.get("metadata", {}).get("nbgrader", {})
            text = _cell_text(cell)
            if cell.get("cell_type") != "code":
                continue
            if meta.get("grade"):
                if pending is not None:
                    found = _MODEL.search(text)
                    pending["explanation"] = found.group(1).strip() if found else ""
                    rows.append(pending)
                    pending = None
                continue
            with contextlib.redirect_stdout(io.StringIO()):  # the set-up cell prints the numbers
                exec(compile(text, f"<{meta.get('grade_id', 'cell')}>", "exec"), namespace)  # noqa: S102 - instructor code
            if meta.get("solution"):
                variable = text.split("=", 1)[0].strip()
                pending = {"question": meta.get("grade_id", ""), "variable": variable,
                           "answer": namespace.get(variable), "explanation": ""}
    if not rows:
        raise ValueError(f"Expected `source_notebook` to be a quiz with ANSWER_ cells, got {source_notebook}")
    for row in rows:
        value = row["answer"]
        if not isinstance(value, str):
            try:
                value = np.asarray(value, dtype=float).round(6).tolist()
            except (TypeError, ValueError):
                value = [str(v) for v in value]
        row["answer"] = value
    return rows


def model_answers_markdown(source_notebook, student):
    r""":func:`model_answers` as a Markdown page to hand to the student after grading.

    Parameters
    ----------
    source_notebook : path-like
        The quiz's source (instructor) notebook.
    student : str
        The student's id.

    Returns
    -------
    str
        A Markdown numbered list, one ``ANSWER_X = value``: explanation per
        question.

    Raises
    ------
    ValueError
        As `model_answers`.

    See Also
    --------
    model_answers : the rows.
    docs/review-quizzes.md : how the per-student quizzes are made and graded.

    Examples
    --------
    >>> import json, pathlib, tempfile
    >>> cells = [{"cell_type": "code", "source": "ANSWER_X = 2 * 21\n",
    ...           "metadata": {"nbgrader": {"grade_id": "answer_x", "solution": True}}},
    ...          {"cell_type": "code", "source": "# Model answer: twice 21.\n",
    ...           "metadata": {"nbgrader": {"grade_id": "test_x", "grade": True}}}]
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "quiz.ipynb"
    >>> _ = path.write_text(json.dumps({"cells": cells}), encoding="utf-8")
    >>> print(model_answers_markdown(path, "alice").splitlines()[-1])
    1. `ANSWER_X = 42.0`: twice 21.
    """
    rows = model_answers(source_notebook, student)
    lines = [f"# Model answers for {student}", "",
             f"Quiz `{pathlib.Path(source_notebook).stem}`, computed from {student}'s own numbers.", ""]
    for number, row in enumerate(rows, 1):
        lines.append(f"{number}. `{row['variable']} = {row['answer']!r}`: {row['explanation']}")
    return "\n".join(lines) + "\n"
