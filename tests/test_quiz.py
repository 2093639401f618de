"""Per-student quiz variants: deterministic seeds, the id lookup order, the sandbox fallback, and grading two students."""

import builtins
import hashlib
import json
import pathlib

import numpy as np
import pytest

from _grading import score_notebooks
from animlib import quiz
from exercise_specs import apply_patch, graded_points, read_notebook
from exercise_specs._quiz import answers_of, copied_patch

REPO = pathlib.Path(__file__).resolve().parents[1]
QUIZZES = sorted(p.name for p in (REPO / "solutions").glob("quiz_*"))


def test_seed_is_sha256_of_assignment_and_student():
    """The seed is the SHA-256 digest of 'assignment NUL student' read as one big-endian integer."""
    digest = hashlib.sha256(b"quiz_03\x00alice").digest()
    assert quiz.variant_seed("quiz_03", "alice") == int.from_bytes(digest, "big")
    a = quiz.variant("quiz_03", "alice").random(5)
    assert np.array_equal(a, np.random.default_rng(int.from_bytes(digest, "big")).random(5))


def test_variants_differ_between_students_and_assignments():
    """Different students, or the same student in another quiz, draw different numbers."""
    draws = {(a, s): quiz.variant(a, s).random() for a in ("quiz_02", "quiz_03") for s in ("alice", "bob")}
    assert len(set(draws.values())) == 4


def test_student_id_order(monkeypatch, tmp_path):
    """ANIMLIB_STUDENT_ID beats JUPYTERHUB_USER, which beats the saved file, which beats the default."""
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    (tmp_path / "home").mkdir()
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("ANIMLIB_STUDENT_ID", raising=False)
    monkeypatch.delenv("JUPYTERHUB_USER", raising=False)
    assert quiz.student_id() == quiz.DEFAULT_STUDENT
    path = quiz.set_student_id("self-study_1")
    assert path == tmp_path / "home" / quiz.ID_FILE_NAME
    assert quiz.student_id() == "self-study_1"
    quiz.set_student_id("here-one", where="here")
    assert quiz.student_id() == "here-one"          # the notebook's folder first
    monkeypatch.setenv("JUPYTERHUB_USER", "hubuser")
    assert quiz.student_id() == "hubuser"
    monkeypatch.setenv("ANIMLIB_STUDENT_ID", "graded")
    assert quiz.student_id() == "graded"


def test_bad_ids_and_answers_are_named():
    """Bad ids and the answer checks' failures say what is wrong."""
    with pytest.raises(ValueError, match="`student` of 1-128 letters"):
        quiz.set_student_id("no spaces please")
    with pytest.raises(ValueError, match="`where` to be 'home' or 'here'"):
        quiz.set_student_id("ok", where="there")
    with pytest.raises(TypeError, match="`assignment` to be a non-empty string"):
        quiz.variant("", "alice")
    with pytest.raises(TypeError, match="`student` to be a non-empty string"):
        quiz.variant("quiz_03", None)
    with pytest.raises(AssertionError, match="not answered yet"):
        quiz.assert_answer_close(None, 1.0)
    with pytest.raises(AssertionError, match="shape"):
        quiz.assert_answer_close([1.0, 2.0], 1.0)
    with pytest.raises(AssertionError, match="not right"):
        quiz.assert_answer_close(1.1, 1.0)
    with pytest.raises(AssertionError, match="one of"):
        quiz.assert_choice("z", "a", ["a", "b"])


def _setup_source(name):
    notebook = read_notebook(REPO / "solutions" / name / f"{name}.ipynb")
    return next(c["source"] for c in notebook["cells"] if c["metadata"]["nbgrader"]["grade_id"] == "setup")


@pytest.mark.parametrize("name", QUIZZES)
def test_setup_fallback_draws_the_same_numbers(name, monkeypatch):
    """A quiz's set-up cell gives the same numbers with animlib (notebook, trusted tests) and without (sandbox)."""
    source = _setup_source(name)
    assert f'variant("{name}", STUDENT)' in source
    real_import = builtins.__import__

    def no_animlib(module, *args, **kwargs):
        if module == "animlib" or module.startswith("animlib."):
            raise ImportError("blocked as in the grader's sandbox")
        return real_import(module, *args, **kwargs)

    for student in ("alice", "bob", "x-9"):
        monkeypatch.setenv("ANIMLIB_STUDENT_ID", student)
        with_animlib = {}
        exec(compile(source, "<setup>", "exec"), with_animlib)
        monkeypatch.setattr(builtins, "__import__", no_animlib)
        without = {}
        exec(compile(source, "<setup>", "exec"), without)
        monkeypatch.setattr(builtins, "__import__", real_import)
        assert "animlib" not in str(without["variant"].__module__)
        for other in ("quiz_x", name):  # the fallback is the same rule for any assignment
            assert without["variant"](other, student).random() == quiz.variant(other, student).random()
        params = [k for k in with_animlib if k.isupper() and k != "STUDENT"]
        assert params and all(with_animlib[k] == without[k] for k in params), student
        assert with_animlib["STUDENT"] == without["STUDENT"] == student


def test_students_get_different_numbers_in_every_quiz():
    """alice and bob get different expected answers in every quiz (so copying can be caught)."""
    for name in QUIZZES:
        path = REPO / "solutions" / name / f"{name}.ipynb"
        alice, bob = answers_of(path, "alice"), answers_of(path, "bob")
        assert any(alice[k] != bob[k] for k in alice), name


@pytest.mark.slow
def test_grading_two_students_and_a_copy(tmp_path):
    """Graded as themselves, alice's and bob's own answers score full; bob handing in alice's answers scores 0 on the variant questions."""
    name = "quiz_08"
    path = REPO / "solutions" / name / f"{name}.ipynb"
    source = read_notebook(path)
    full = graded_points(source)
    notebooks = {}
    for owner in ("alice", "bob"):
        own = tmp_path / f"{owner}.ipynb"
        own.write_text(json.dumps(apply_patch(source, copied_patch(path, owner))), encoding="utf-8")
        notebooks[owner] = own
    scores = score_notebooks(name, notebooks, workdir=tmp_path / "grade")
    assert scores["alice"] == full
    assert scores["bob"] == full
    copied = score_notebooks(name, {"bob": notebooks["alice"]}, workdir=tmp_path / "grade-copy")["bob"]
    assert copied == {**full, "test_apex": 0.0, "test_half_angle": 0.0}


@pytest.mark.parametrize("name", QUIZZES)
def test_model_answers_are_the_students_own(name):
    """The model answers released to a student are that student's expected answers, each with its explanation."""
    path = REPO / "solutions" / name / f"{name}.ipynb"
    rows = quiz.model_answers(path, "alice")
    expected = answers_of(path, "alice")
    assert [row["variable"] for row in rows] == list(expected)
    for row in rows:
        assert row["explanation"], row
        want = expected[row["variable"]]
        if isinstance(want, str) or (isinstance(want, list) and any(isinstance(v, str) for v in want)):
            assert row["answer"] == want
        else:
            assert np.allclose(np.asarray(row["answer"], dtype=float), np.asarray(want, dtype=float), atol=1e-6)
    page = quiz.model_answers_markdown(path, "bob")
    assert page.startswith("# Model answers for bob") and page.count("ANSWER_") == len(rows)


def test_model_answers_reject_a_non_quiz(tmp_path):
    """A notebook without quiz answer cells is refused by name."""
    path = tmp_path / "empty.ipynb"
    path.write_text(json.dumps({"cells": [], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}), encoding="utf-8")
    with pytest.raises(ValueError, match="`source_notebook` to be a quiz"):
        quiz.model_answers(path, "alice")
