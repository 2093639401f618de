"""The grading engine on the vecops fixture: scores, faults, damaged notebooks, feedback."""

import copy
import json

import nbformat
import pytest

from animlib.grader.engine import GradingLimits, grade_notebook
from animlib.grader.notebook import load_source, split_hidden, strip_hidden, student_names
from animlib.grader.sandbox import Sandbox, SandboxConfig
from grader_fixtures import build

LIMITS = GradingLimits(cell_timeout=2.0, test_timeout=2.0)


@pytest.fixture(scope="module")
def source():
    return load_source(build.SOURCE_PATH)


@pytest.fixture(scope="module")
def sandbox():
    box = Sandbox(SandboxConfig()).start()
    yield box
    box.close()


def _bytes(nb):
    return json.dumps(nb).encode()


def _grade(source, sandbox, nb, **kwargs):
    raw = nb if isinstance(nb, (bytes, type(None))) else _bytes(nb)
    return grade_notebook(source, raw, sandbox=sandbox, limits=kwargs.pop("limits", LIMITS), **kwargs)


def _by_id(result):
    return {t["grade_id"]: t for t in result["tests"]}


def _with_cell(nb, code, where=None):
    nb = copy.deepcopy(nb)
    cell = nbformat.v4.new_code_cell(code)
    nb.cells.insert(len(nb.cells) if where is None else where, cell)
    return nb


def test_source_parsing_finds_names_tests_and_hidden_parts(source):
    """Student names come from solution cells; hidden parts are split off the tests."""
    assert source.names == ["normalize", "rotate_z", "dot_answer"]
    assert source.test_ids == ["test_normalize", "test_rotate_z", "test_dot_answer"]
    assert [t.points for t in source.tests] == [2.0, 3.0, 1.0]
    test = source.tests[0]
    assert test.has_hidden and "HIDDEN-SECRET" not in test.visible_source
    assert "".join(c for _, c in split_hidden(test.source)) .count("assert") == test.source.count(
        "assert")
    assert strip_hidden("a = 1\n### BEGIN HIDDEN TESTS\nb = 2\n### END HIDDEN TESTS\nc = 3\n") == \
        "a = 1\nc = 3\n"
    assert student_names("x, (y, *z) = 1, (2, 3)\ndef f(): pass\nclass C: pass") == \
        ["x", "y", "z", "f", "C"]


def test_release_scores_zero_and_solution_full(source, sandbox):
    """The untouched release scores 0, the reference solution full marks."""
    assert _grade(source, sandbox, build.release_notebook())["score"] == 0.0
    result = _grade(source, sandbox, build.solved_notebook())
    assert result["score"] == result["max_score"] == 6.0
    assert all(t["status"] == "passed" for t in result["tests"])


def test_partial_solution_gets_partial_points_and_visible_error(source, sandbox):
    """A wrong rotate_z fails its test only; the message is the student's own assertion failure."""
    nb = build.solved_notebook()
    nb = _with_cell(nb, "def rotate_z(points, angle):\n    return points")
    result = _grade(source, sandbox, nb)
    tests = _by_id(result)
    assert result["score"] == 3.0 and not tests["test_rotate_z"]["passed"]
    assert tests["test_rotate_z"]["failed_part"] == "visible"
    assert "Not equal to tolerance" in tests["test_rotate_z"]["message"]


def test_hidden_failure_message_reveals_no_hidden_code(source, sandbox):
    """A solution that passes the visible test but fails a hidden one gets a generic message."""
    nb = _with_cell(build.solved_notebook(), "def normalize(v):\n"
                    "    v = np.asarray(v, float)\n    return v / np.linalg.norm(v, axis=-1, "
                    "keepdims=True)")
    tests = _by_id(_grade(source, sandbox, nb))
    entry = tests["test_normalize"]
    assert not entry["passed"] and entry["failed_part"] == "hidden"
    assert "HIDDEN-SECRET" not in entry["message"] and "zeros" not in entry["message"]
    assert entry["message"].startswith("a hidden test failed")


def test_mutating_the_input_is_seen_by_the_tests(source, sandbox):
    """In-place changes of array arguments are copied back, so no-mutation tests can fail."""
    nb = _with_cell(build.solved_notebook(), "def rotate_z(points, angle):\n"
                    "    c, s = np.cos(angle), np.sin(angle)\n"
                    "    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])\n"
                    "    points[...] = points @ R.T\n    return points.copy()")
    tests = _by_id(_grade(source, sandbox, nb))
    assert not tests["test_rotate_z"]["passed"]


@pytest.mark.parametrize("fault, status", [
    ("while True:\n        pass", "timeout"),
    ("import os\n    os._exit(0)", "crashed"),
    ("import faulthandler\n    faulthandler._sigsegv()", "crashed"),
    ("import numpy\n    return numpy.ones(2**36)", "failed"),
    ("raise SystemExit(0)", "failed"),
    ("import sys\n    sys.setrecursionlimit(10**8)\n    return list(map(lambda _: rotate_z(points, angle), [0]))",
     "crashed"),
    ("for i in range(10**7):\n        print('flood' * 100)", "timeout"),
])
def test_fault_in_one_function_costs_only_its_test(source, sandbox, fault, status):
    """A hang, crash, OOM, exit, recursion bomb or flood in rotate_z fails only test_rotate_z."""
    nb = _with_cell(build.solved_notebook(), f"def rotate_z(points, angle):\n    {fault}")
    result = _grade(source, sandbox, nb)
    tests = _by_id(result)
    assert tests["test_rotate_z"]["status"] == status and tests["test_rotate_z"]["points"] == 0
    assert result["score"] == 3.0, result  # normalize (2) + dot_answer (1) still pass


@pytest.mark.parametrize("fault", ["while True:\n    pass", "import os\nos._exit(0)",
                                   "import faulthandler\nfaulthandler._sigsegv()",
                                   "import sys\nsys.exit(1)"])
def test_top_level_fault_skips_the_cell_and_grades_the_rest(source, sandbox, fault):
    """A cell that hangs or kills the interpreter is skipped on restart; the rest is graded."""
    nb = _with_cell(build.solved_notebook(), fault, where=3)
    result = _grade(source, sandbox, nb)
    assert result["score"] == 6.0, result


def test_timed_out_function_never_counts_as_pass(source, sandbox):
    """A test that swallows the sandbox's death (except BaseException) still fails."""
    swallow = copy.deepcopy(source)
    swallow.tests = [copy.deepcopy(source.tests[2])]
    swallow.tests[0].segments = [(False, "try:\n    rotate_z(None, 0)\nexcept BaseException:\n"
                                         "    pass\n")]
    nb = _with_cell(build.solved_notebook(), "def rotate_z(points, angle):\n    while True:\n"
                                             "        pass")
    result = _grade(swallow, sandbox, nb)
    assert result["tests"][0]["status"] == "timeout" and result["score"] == 0


def _damaged(kind):
    nb = build.solved_notebook()
    if kind == "deleted_solution":
        del nb.cells[4]
    elif kind == "deleted_tests":
        nb.cells = [c for c in nb.cells if not c.metadata.get("nbgrader", {}).get("grade")]
    elif kind == "duplicated":
        nb.cells.insert(3, copy.deepcopy(nb.cells[2]))
    elif kind == "reordered":
        nb.cells = [nb.cells[0], nb.cells[1], nb.cells[6], nb.cells[4], nb.cells[2], nb.cells[7],
                    nb.cells[3], nb.cells[5]]
    elif kind == "merged":
        nb.cells[2].source += "\n\n" + nb.cells[4].source + "\n\n" + nb.cells[6].source
        del nb.cells[6]
        del nb.cells[4]
    elif kind == "metadata_removed":
        for cell in nb.cells:
            cell.metadata.pop("nbgrader", None)
    elif kind == "test_edited":
        nb.cells[3].source = "pass"
        nb.cells[3].metadata.nbgrader["points"] = 99
    elif kind == "invalid_json":
        return b'{"cells": [ {"cell_type": "code", '
    elif kind == "not_utf8":
        return _bytes(nb).replace(b"Vector operations", "Vect\xf6r".encode("latin-1"))
    elif kind == "not_a_notebook":
        return b'[1, 2, 3]'
    elif kind == "missing":
        return None
    return nb


@pytest.mark.parametrize("kind, score, note", [
    ("deleted_solution", 3.0, "missing"), ("deleted_tests", 6.0, "restored"),
    ("duplicated", 6.0, "duplicated"), ("reordered", 6.0, None), ("merged", 6.0, "missing"),
    ("metadata_removed", 6.0, "missing"), ("test_edited", 6.0, "edited"),
    ("invalid_json", 0.0, "JSON"), ("not_utf8", 6.0, "UTF-8"), ("not_a_notebook", 0.0, "notebook"),
    ("missing", 0.0, "submitted"),
])
def test_damaged_notebooks_have_a_defined_outcome(source, sandbox, kind, score, note):
    """Each kind of damage gives a fixed score from the source's tests and a note."""
    result = _grade(source, sandbox, _damaged(kind))
    assert result["score"] == score, result
    assert [t["grade_id"] for t in result["tests"]] == source.test_ids
    if note:
        assert any(note in n for n in result["notes"]), result["notes"]


def test_magics_and_shell_escapes_do_not_break_a_cell(source, sandbox):
    """IPython magics and ! lines are neutralised; the rest of the cell runs."""
    nb = build.solved_notebook()
    nb.cells[2].source = "%matplotlib inline\n!pip install nothing\n" + nb.cells[2].source
    assert _grade(source, sandbox, nb)["score"] == 6.0


def _single_test(source, code, name="test_rotate_z"):
    """The fixture's source with one test cell whose code is ``code`` (visible)."""
    custom = copy.deepcopy(source)
    custom.tests = [copy.deepcopy(next(t for t in source.tests if t.grade_id == name))]
    custom.tests[0].segments = [(False, code)]
    return custom


def test_callables_passed_by_the_test_are_called_back(source, sandbox):
    """A lambda passed to a student function runs in the trusted process, with plain data."""
    nb = _with_cell(build.solved_notebook(), "def apply_twice(f, x):\n    return f(f(x))\n"
                    "def compose(g, h, x):\n    return g(h, x)")
    custom = _single_test(source, "\n".join([
        "import os",
        "calls = []",
        "def double(x):",
        "    calls.append(os.getpid())",
        "    return 2 * x",
        "assert apply_twice(double, np.arange(3.0)).tolist() == [0.0, 4.0, 8.0]",
        "assert calls == [os.getpid(), os.getpid()]",
        "assert compose(apply_twice, double, 5) == 20",
    ]))
    custom.names = source.names + ["apply_twice", "compose"]
    result = _grade(custom, sandbox, nb)
    assert result["tests"][0]["passed"], result["tests"][0]["message"]


def test_student_functions_pass_by_name_and_callbacks_expire(source, sandbox):
    """A student function given as an argument is resolved in the sandbox; a stashed
    callback cannot be used after its call returned."""
    nb = _with_cell(build.solved_notebook(), "KEEP = []\n"
                    "def call_it(f, x):\n    KEEP.append(f)\n    return f(x, 0.0)\n"
                    "def call_kept(x):\n    return KEEP[-1](x, 0.0)")
    custom = _single_test(source, "\n".join([
        "P = np.eye(3)",
        "assert_array_close(call_it(rotate_z, P), P)",
        "assert_array_close(call_it(lambda p, a: p + 1, P), P + 1)",
        "try:",
        "    call_kept(P)",
        "except RuntimeError:",
        "    pass",
        "else:",
        "    raise AssertionError('an expired callback worked')",
    ]))
    custom.names = source.names + ["call_it", "call_kept"]
    result = _grade(custom, sandbox, nb)
    assert result["tests"][0]["passed"], result["tests"][0]["message"]


def test_groundrule_check_sees_the_students_code(source, sandbox):
    """animlib.testing.assert_does_not_use works through the proxy: it flags a forbidden
    global and passes a plain NumPy solution."""
    code = ("from animlib.testing import assert_does_not_use\n"
            "assert_does_not_use(rotate_z, forbidden=('numpy.linalg',))\n")
    clean = _grade(_single_test(source, code), sandbox, build.solved_notebook())
    assert clean["tests"][0]["passed"], clean["tests"][0]["message"]
    nb = _with_cell(build.solved_notebook(), "from numpy import linalg as la\n"
                    "def helper(p):\n    return la.norm(p) * 0 + p\n"
                    "def rotate_z(points, angle):\n    return helper(points)")
    flagged = _grade(_single_test(source, code), sandbox, nb)
    assert not flagged["tests"][0]["passed"]
    assert "numpy.linalg" in flagged["tests"][0]["message"]


def test_student_id_reaches_the_sandbox_and_the_trusted_tests(sandbox):
    """ANIMLIB_STUDENT_ID is the graded student's id on both sides, and restored afterwards."""
    import os

    src = build.source_notebook()
    src.cells.append(nbformat.v4.new_code_cell(
        "import os\ndef whoami():\n    ### BEGIN SOLUTION\n"
        "    return os.environ.get('ANIMLIB_STUDENT_ID')\n    ### END SOLUTION",
        metadata=build._meta(grade_id="whoami", solution=True)))
    src.cells.append(nbformat.v4.new_code_cell(
        "import os\nassert whoami() == os.environ['ANIMLIB_STUDENT_ID'] == 'ada-42', whoami()",
        metadata=build._meta(grade_id="test_whoami", grade=True, locked=True, points=1)))
    source = load_source(json.loads(nbformat.writes(src)), name="vecops")
    before = os.environ.get("ANIMLIB_STUDENT_ID")
    solved = build.solved_notebook(src)
    result = _grade(source, sandbox, solved, student_id="ada-42")
    assert _by_id(result)["test_whoami"]["passed"], result
    other = _grade(source, sandbox, solved, student_id="bob")
    assert not _by_id(other)["test_whoami"]["passed"]
    assert os.environ.get("ANIMLIB_STUDENT_ID") == before
