"""Helpers of the review quizzes' specs: the answers one student would hand in, as literal values.

A quiz draws each student's numbers from their id (``animlib.quiz.variant``). To show that
copying does not pay, a spec grades, under another id, a notebook whose answer cells hold
the literal answers computed for ``student`` (what a classmate would copy).
"""

from __future__ import annotations

import contextlib
import os

import numpy as np

from . import answer_cells, read_notebook, solution_namespace

__all__ = ["answers_of", "copied_patch"]


@contextlib.contextmanager
def _as_student(student):
    before = os.environ.get("ANIMLIB_STUDENT_ID")
    os.environ["ANIMLIB_STUDENT_ID"] = student
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("ANIMLIB_STUDENT_ID", None)
        else:
            os.environ["ANIMLIB_STUDENT_ID"] = before


def _plain(value):
    if isinstance(value, str):
        return value
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):  # a list of choices
        return [str(item) for item in value]
    return array.tolist() if array.ndim else float(array)


def answers_of(source_path, student):
    """``{variable: value}`` of every ``ANSWER_*`` the solution computes for ``student``."""
    notebook = read_notebook(source_path)
    with _as_student(student):
        namespace = solution_namespace(notebook)
    return {name: _plain(value) for name, value in namespace.items() if name.startswith("ANSWER_")}


def copied_patch(source_path, student):
    """A patch of every answer cell to ``ANSWER_X = <the literal answer of student>``."""
    answers = answers_of(source_path, student)
    patch = {}
    for grade_id, source in answer_cells(read_notebook(source_path)).items():
        name = source.split("=", 1)[0].strip()
        patch[grade_id] = f"{name} = {answers[name]!r}\n"
    return patch
