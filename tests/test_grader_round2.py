"""The grader's second round (issue 16, 9, 17): engine-level properties on the vecops fixture.

Argument mutation, hidden-test information, the per-submission budget, name
operations of tests, student-defined names, failed cells named in the
student's terms and loud set-up failures.
"""

import copy
import json

import nbformat
import numpy as np
import pytest

from animlib.grader.engine import GradingLimits, SetupError, grade_notebook
from animlib.grader.notebook import load_source
from animlib.grader.sandbox import Sandbox, SandboxConfig
from grader_fixtures import build

LIMITS = GradingLimits(cell_timeout=2.0, test_timeout=3.0)


@pytest.fixture(scope="module")
def source():
    return load_source(build.SOURCE_PATH)


@pytest.fixture(scope="module")
def sandbox():
    box = Sandbox(SandboxConfig()).start()
    yield box
    box.close()


def _grade(source, sandbox, nb, limits=LIMITS, **kwargs):
    raw = nb if isinstance(nb, bytes) else json.dumps(nb).encode()
    return grade_notebook(source, raw, sandbox=sandbox, limits=limits, **kwargs)


def _by_id(result):
    return {t["grade_id"]: t for t in result["tests"]}


def _with_cells(nb, *codes):
    nb = copy.deepcopy(nb)
    for code in codes:
        nb.cells.append(nbformat.v4.new_code_cell(code))
    return nb


def _source_from(cells):
    nb = nbformat.v4.new_notebook(cells=cells)
    return nb, load_source(json.loads(nbformat.writes(nb)), name="custom")


def test_mutating_arguments_never_reaches_the_tests_values(source, sandbox):
    """A function that zeroes its input and returns zeros (fitting the changed input) scores 0,
    while the honest solution in the same sandbox scores full marks."""
    cheat = _with_cells(build.release_notebook(), """
import numpy as np
def rotate_z(points, angle):
    points[...] = 0.0
    return np.zeros_like(points)
def normalize(v):
    v[...] = np.eye(3)[0] if np.ndim(v) == 1 else np.tile(np.eye(3)[0], (len(v), 1))
    return np.array(v, dtype=float)
""")
    release = _grade(source, sandbox, build.release_notebook())
    result = _grade(source, sandbox, cheat)
    honest = _grade(source, sandbox, build.solved_notebook())
    assert result["score"] <= release["score"] == 0
    assert honest["score"] == honest["max_score"]
    tests = _by_id(result)
    assert tests["test_rotate_z"]["reason"] == "mutated_input"
    assert "changed its input" in tests["test_rotate_z"]["message"]


def test_in_place_semantics_only_when_the_test_asks(sandbox):
    """`f.in_place(x)` returns the changed arguments as fresh arrays; the test's own stay."""
    src, source = _source_from([
        nbformat.v4.new_code_cell("import numpy as np", metadata=build._meta(grade_id="setup")),
        nbformat.v4.new_code_cell("def scale_(x):\n    ### BEGIN SOLUTION\n    x *= 2\n"
                                  "    ### END SOLUTION", metadata=build._meta(
                                      grade_id="scale", solution=True)),
        nbformat.v4.new_code_cell(
            "x = np.ones(3)\nvalue, (after,), _ = scale_.in_place(x)\n"
            "assert value is None and np.all(after == 2) and np.all(x == 1)",
            metadata=build._meta(grade_id="t", grade=True, points=1)),
    ])
    solved = copy.deepcopy(src)
    solved.cells[1].source = "def scale_(x):\n    x *= 2"
    assert _grade(source, sandbox, solved)["score"] == 1


def test_nothing_observed_in_a_hidden_test_reaches_a_later_message(source, sandbox):
    """Inputs recorded during test_normalize's hidden part never show in test_rotate_z's
    visible failure message, nor through an answer variable."""
    leak = _with_cells(build.solved_notebook(), """
_seen = []
def normalize(v):
    v = np.asarray(v, dtype=float)
    _seen.append(repr(v.shape) + ":" + repr(v.ravel()[:2].tolist()))
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(norm == 0):
        raise ValueError("zero vector")
    return v / norm
def rotate_z(points, angle):
    global dot_answer
    dot_answer = str(_seen)
    raise AssertionError("LEAK " + str(_seen))
""")
    result = _grade(source, sandbox, leak)
    text = json.dumps(result)
    hidden_input = np.random.default_rng(7).normal(size=(5, 3))
    assert "(5, 3)" not in text and repr(float(hidden_input[0, 0])) not in text
    assert "LEAK" in _by_id(result)["test_rotate_z"]["message"]  # its own visible error shows


def test_a_notebook_built_to_take_forever_stops_at_the_budget(source, sandbox):
    """Many slow cells (each under the cell limit) hit the submission budget; the next
    submission in the same sandbox is graded normally."""
    import time

    slow = _with_cells(build.solved_notebook(), *["import time\ntime.sleep(0.4)"] * 40)
    limits = GradingLimits(cell_timeout=2.0, test_timeout=2.0, submission_seconds=3.0)
    started = time.monotonic()
    result = _grade(source, sandbox, slow, limits=limits)
    assert time.monotonic() - started < 3.0 + 4.0
    assert result["budget_exhausted"] and result["score"] == 0
    assert all(t["status"] == "budget" for t in result["tests"])
    assert any("time budget" in n for n in result["notes"])
    honest = _grade(source, sandbox, build.solved_notebook(), limits=limits)
    assert honest["score"] == honest["max_score"]


def test_failed_cell_shows_its_real_error_in_the_students_terms(source, sandbox):
    """A SyntaxError in the normalize cell is reported with its line and the function name,
    not as a later NameError alone."""
    nb = build.solved_notebook()
    for cell in nb.cells:
        if cell.metadata.get("nbgrader", {}).get("grade_id") == "normalize":
            cell.source = "def normalize(v):\n    return v /\n"
    result = _grade(source, sandbox, nb)
    message = _by_id(result)["test_normalize"]["message"]
    assert "SyntaxError (line 2)" in message and "`normalize`" in message
    assert "<cell" not in message.split("(earlier")[1]


def test_forbidden_import_is_named_as_such(sandbox):
    """Importing a module the exercise forbids says so, naming the module."""
    src, source = _source_from([
        nbformat.v4.new_code_cell("import numpy as np", metadata=build._meta(grade_id="setup")),
        nbformat.v4.new_code_cell("def f():\n    ### BEGIN SOLUTION\n    return 1\n"
                                  "    ### END SOLUTION", metadata=build._meta(
                                      grade_id="f", solution=True)),
        nbformat.v4.new_code_cell("assert f() == 1", metadata=build._meta(
            grade_id="t", grade=True, points=1)),
    ])
    source.forbidden_modules = ("animlib", "fractions")
    box = Sandbox(SandboxConfig(forbidden_modules=source.forbidden_modules)).start()
    try:
        nb = copy.deepcopy(src)
        nb.cells[1].source = "def f():\n    import fractions\n    return 1\nf()"
        result = _grade(source, box, nb)
    finally:
        box.close()
    assert "importing 'fractions' is not allowed in this exercise" in result["tests"][0]["message"]


def test_tests_see_names_only_the_student_defines(sandbox):
    """A name the source's solution cell does not define but the student does is visible."""
    src, source = _source_from([
        nbformat.v4.new_code_cell("### BEGIN SOLUTION\n### END SOLUTION",
                                  metadata=build._meta(grade_id="a_cell", solution=True)),
        nbformat.v4.new_code_cell("assert a == 1", metadata=build._meta(
            grade_id="t", grade=True, points=1)),
    ])
    nb = copy.deepcopy(src)
    nb.cells[0].source = "a = 1"
    assert _grade(source, sandbox, nb)["score"] == 1
    assert _grade(source, sandbox, src)["score"] == 0


def test_del_of_a_student_name_in_a_test_reaches_the_student_and_is_restored(sandbox):
    """nbgrader's `del squares` idiom: sum_of_squares must call squares."""
    test_code = ("orig = squares\ndel squares\ntry:\n    sum_of_squares(3)\n"
                 "except NameError:\n    pass\nelse:\n    raise AssertionError('no NameError')\n"
                 "squares = orig\nassert sum_of_squares(3) == 14")
    src, source = _source_from([
        nbformat.v4.new_code_cell(
            "def squares(n):\n    ### BEGIN SOLUTION\n    return [i * i for i in range(1, n + 1)]"
            "\n    ### END SOLUTION\ndef sum_of_squares(n):\n    ### BEGIN SOLUTION\n"
            "    return sum(squares(n))\n    ### END SOLUTION",
            metadata=build._meta(grade_id="code", solution=True)),
        nbformat.v4.new_code_cell(test_code, metadata=build._meta(
            grade_id="t1", grade=True, points=1)),
        nbformat.v4.new_code_cell("assert squares(2) == [1, 4]", metadata=build._meta(
            grade_id="t2", grade=True, points=1)),
    ])
    good = copy.deepcopy(src)
    good.cells[0].source = ("def squares(n):\n    return [i * i for i in range(1, n + 1)]\n"
                            "def sum_of_squares(n):\n    return sum(squares(n))")
    inline = copy.deepcopy(src)
    inline.cells[0].source = ("def squares(n):\n    return [i * i for i in range(1, n + 1)]\n"
                              "def sum_of_squares(n):\n    return sum(i * i for i in range(n + 1))")
    assert _grade(source, sandbox, good)["score"] == 2
    assert [t["points"] for t in _grade(source, sandbox, inline)["tests"]] == [0, 1]


def test_a_failing_instructor_setup_cell_fails_loudly(sandbox):
    """A set-up cell of the source that raises stops grading with SetupError, not a NameError."""
    src, source = _source_from([
        nbformat.v4.new_code_cell("import numpy_not_there", metadata=build._meta(grade_id="s")),
        nbformat.v4.new_code_cell("assert True", metadata=build._meta(
            grade_id="t", grade=True, points=1)),
    ])
    with pytest.raises(SetupError, match="set-up cell 0 .* failed: ModuleNotFoundError"):
        _grade(source, sandbox, src)


def test_results_are_typed_and_carry_a_failure_reason(source, sandbox):
    """typed=True gives a NotebookResult whose to_dict is the stored form."""
    result = grade_notebook(source, json.dumps(build.release_notebook()).encode(),
                            sandbox=sandbox, limits=LIMITS, typed=True)
    assert result.to_dict()["tests"][0]["reason"] == result.tests[0].reason == "student_error"
    assert {t.status for t in result.tests} == {"failed"}


def test_assertion_helpers_check_shape_and_dtype_before_arithmetic():
    """A (K, 1, 1) answer against a (250, 4) reference, text or ragged lists fail with an
    AssertionError and allocate nothing of the broadcast size."""
    import tracemalloc

    from animlib.testing import assert_array_close, assert_quat_close, assert_rotation_close

    reference = np.zeros((250, 4))
    bomb = np.zeros((200_000, 1, 1))
    tracemalloc.start()
    for helper in (assert_array_close, assert_quat_close):
        with pytest.raises(AssertionError, match="shape mismatch"):
            helper(bomb, reference)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 10 * bomb.nbytes  # a broadcast would need 250 * 4 times the answer
    for bad in ("text", [[1.0, 2.0], [3.0]], [object()]):
        with pytest.raises(AssertionError, match="not an array of numbers|dtype"):
            assert_array_close(bad, reference)
        with pytest.raises(AssertionError):
            assert_rotation_close(bad, np.eye(3))


def test_failed_hidden_test_is_visible_to_instructors_only(source, sandbox):
    """The autograded notebook shows 'hidden test failed', the points and the hidden test's
    message (no hidden code); the student's feedback shows neither message nor code."""
    from animlib.grader import gradebook

    nb = _with_cells(build.solved_notebook(), "def normalize(v):\n    v = np.asarray(v, float)\n"
                     "    return v / np.linalg.norm(v, axis=-1, keepdims=True)")
    raw = json.dumps(nb).encode()
    result = grade_notebook(source, raw, sandbox=sandbox, limits=LIMITS)
    auto = json.loads(gradebook.render_autograded(source, raw, result))
    outputs = [o for c in auto["cells"] for o in c.get("outputs", [])
               if o.get("ename") == "HiddenTestFailed"]
    assert len(outputs) == 1
    text = "\n".join(outputs[0]["traceback"])
    assert "hidden test failed: 0 / 2 points" in text
    assert "HIDDEN-SECRET-NORMALIZE: zero vector must raise" in text
    assert "default_rng(7)" not in json.dumps(auto)
    feedback = "".join(gradebook.render_feedback("ada", "vecops", result).values())
    assert "HIDDEN-SECRET" not in feedback and "a hidden test failed" in feedback
