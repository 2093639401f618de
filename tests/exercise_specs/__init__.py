"""Declarative specs of the graded exercises, checked by ``tests/test_exercises.py``.

Each chapter adds one module ``tests/exercise_specs/<assignment>.py`` (the name of
its folder in ``solutions/``) that defines ``SPEC = ExerciseSpec(...)``:

* ``mirrors``: every public function of the solution notebook and the ``animlib``
  function it mirrors, with ``input_makers`` that draw seeded random arguments, so
  the solution and the library cannot drift apart;
* ``variants``: realistic buggy submissions, each a patch of the solution's answer
  cells and the points expected for the graded cells it should lose.

The helpers below read the nbgrader source notebook; they know the notebook
format (cell metadata and markers), never how grading runs (that is
``tests/_grading.py``). See ``docs/authoring-exercises.md``.
"""

from __future__ import annotations

import ast
import contextlib
import dataclasses
import importlib
import io
import json
import pathlib
import re
import textwrap
import warnings
from typing import Callable, Mapping, Sequence, Union

__all__ = [
    "ExerciseSpec",
    "Variant",
    "replace",
    "replace_solution",
    "load_specs",
    "read_notebook",
    "cell_id",
    "graded_points",
    "answer_cells",
    "stated_total",
    "split_regions",
    "secret_lines",
    "solution_namespace",
    "defined_functions",
    "apply_patch",
    "SOLUTION_MARKERS",
    "HIDDEN_MARKERS",
    "FORBIDDEN_IMPORT",
    "CONCEPT_ANSWER",
    "QUIZ_ANSWER",
    "visible_failures",
    "forbidden_imports",
]

REPO = pathlib.Path(__file__).resolve().parents[2]
SOLUTION_MARKERS = ("### BEGIN SOLUTION", "### END SOLUTION")
HIDDEN_MARKERS = ("### BEGIN HIDDEN TESTS", "### END HIDDEN TESTS")
_TOTAL = re.compile(r"Total:\s*\**\s*([0-9]+(?:\.[0-9]+)?)\s*points", re.IGNORECASE)

#: Reason of a variant that imports a module the exercise forbids: the student's own kernel
#: runs it and its visible tests pass, the grader refuses the import and says so (also in
#: ``animlib check``). The pipeline test checks that the variant does import one.
FORBIDDEN_IMPORT = "imports a module the exercise forbids: refused by the grader, which names it"

#: Reason of a variant that gives wrong answers to concept questions: a visible test can
#: only check an answer's form (a choice from the list), or it would give the answer away.
CONCEPT_ANSWER = "a concept question: the visible test checks only the form of the answer"

#: Reason of every variant of a review quiz: each answer is a number drawn for the student
#: (or a choice), so a visible test can check only its form.
QUIZ_ANSWER = "a quiz: the visible tests check only the form of each student's own answer"

#: A patch value: the answer cell's whole new source, or a function of its solution source.
Patch = Union[str, Callable[[str], str]]


@dataclasses.dataclass(frozen=True)
class Variant:
    """A realistic wrong submission and the points it must earn.

    Attributes
    ----------
    name : str
        Student id used for grading (letters, digits, ``_``, ``-``).
    description : str
        The mistake, in one sentence.
    patch : mapping of str to str or callable
        ``{answer-cell grade_id: new source}``, or a callable taking the solution
        cell's source and returning the new one (see :func:`replace`,
        :func:`replace_solution`). Every other cell is the solution's.
    expected : mapping of str to float
        ``{graded-cell grade_id: points}`` for the cells that should *not* earn
        full points; every graded cell not listed must earn its full points.
    visible_miss : str, optional
        Why no visible test catches this mistake although it scores 0 in some
        cell (:data:`FORBIDDEN_IMPORT`, :data:`CONCEPT_ANSWER` or a sentence).
        Empty (the default) means a student who runs the visible tests sees at
        least one of them fail; ``tests/test_exercises.py`` checks either way.
    """

    name: str
    description: str
    patch: Mapping[str, Patch]
    expected: Mapping[str, float]
    visible_miss: str = ""


@dataclasses.dataclass(frozen=True)
class ExerciseSpec:
    """What the pipeline tests need to know about one exercise notebook.

    Attributes
    ----------
    assignment : str
        Folder of ``solutions/`` and ``exercises/``, e.g. ``"03_rotations"``.
    notebook : str
        The notebook's file name in that folder, e.g. ``"rotations.ipynb"``.
    mirrors : mapping of str to str
        ``{solution function name: "animlib.module.function"}``; every public
        function the answer cells define must be listed.
    input_makers : mapping of str to callable
        ``{solution function name: make(rng) -> tuple of positional arguments}``.
    variants : sequence of Variant
        At least three realistic wrong submissions.
    compare : mapping of str to callable, optional
        ``{solution function name: check(actual, expected)}`` raising
        ``AssertionError``; the default is ``animlib.testing.assert_array_close``
        with ``rtol=1e-9, atol=1e-12``.
    trials : int, optional
        Random draws per mirrored function (seeds ``0 .. trials - 1``).
    visible_miss : str, optional
        The :attr:`Variant.visible_miss` of every variant that gives none (a
        quiz's visible tests check only the form of every answer).
    """

    assignment: str
    notebook: str
    mirrors: Mapping[str, str]
    input_makers: Mapping[str, Callable]
    variants: Sequence[Variant]
    compare: Mapping[str, Callable] = dataclasses.field(default_factory=dict)
    trials: int = 3
    visible_miss: str = ""

    @property
    def source_path(self):
        """The instructor notebook ``solutions/<assignment>/<notebook>``."""
        return REPO / "solutions" / self.assignment / self.notebook

    @property
    def release_path(self):
        """The student notebook ``exercises/<assignment>/<notebook>``."""
        return REPO / "exercises" / self.assignment / self.notebook


def replace(old, new):
    """Patch maker: replace the one occurrence of ``old`` in the solution cell by ``new``."""

    def patch(source):
        count = source.count(old)
        if count != 1:
            raise ValueError(f"Expected the patched text to occur once in the cell, found it {count} times: {old!r}")
        return source.replace(old, new)

    return patch


def replace_solution(body):
    """Patch maker: replace the ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` block by ``body``.

    ``body`` is dedented and indented like the markers, so a student's buggy
    function body can be written at column 0. The result has no markers, like a
    real submission.
    """

    def patch(source):
        lines = source.split("\n")
        starts = [i for i, line in enumerate(lines) if line.strip() == SOLUTION_MARKERS[0]]
        ends = [i for i, line in enumerate(lines) if line.strip() == SOLUTION_MARKERS[1]]
        if len(starts) != 1 or len(ends) != 1 or ends[0] < starts[0]:
            raise ValueError("Expected exactly one solution block in the cell")
        indent = lines[starts[0]][: len(lines[starts[0]]) - len(lines[starts[0]].lstrip())]
        new = textwrap.indent(textwrap.dedent(body).strip("\n"), indent).split("\n")
        return "\n".join(lines[: starts[0]] + new + lines[ends[0] + 1 :])

    return patch


def load_specs():
    """Import every spec module of this package and return their ``SPEC``, sorted by assignment."""
    specs = []
    for path in sorted(pathlib.Path(__file__).parent.glob("*.py")):
        if path.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{path.stem}")
        spec = getattr(module, "SPEC", None)
        if not isinstance(spec, ExerciseSpec):
            raise TypeError(f"Expected {path.name} to define SPEC = ExerciseSpec(...), got {type(spec).__name__}")
        if spec.assignment != path.stem:
            raise ValueError(f"Expected {path.name} to describe assignment {path.stem!r}, got {spec.assignment!r}")
        specs.append(spec)
    return specs


def read_notebook(path):
    """The notebook at ``path`` as a JSON ``dict`` with every cell source joined into one string."""
    notebook = json.loads(pathlib.Path(path).read_text(encoding="utf-8"))
    for cell in notebook["cells"]:
        if isinstance(cell.get("source"), list):
            cell["source"] = "".join(cell["source"])
    return notebook


def _nbgrader(cell):
    return cell.get("metadata", {}).get("nbgrader", {})


def cell_id(cell):
    """The nbgrader grade_id of a cell, or ``None``."""
    return _nbgrader(cell).get("grade_id")


def graded_points(notebook):
    """``{grade_id: points}`` of the graded cells (nbgrader "autograder tests"), in notebook order."""
    return {cell_id(c): float(_nbgrader(c).get("points", 0)) for c in notebook["cells"] if _nbgrader(c).get("grade")}


def answer_cells(notebook):
    """``{grade_id: source}`` of the answer cells (nbgrader "autograded answer": solution, not graded)."""
    return {
        cell_id(c): c["source"]
        for c in notebook["cells"]
        if _nbgrader(c).get("solution") and not _nbgrader(c).get("grade") and c["cell_type"] == "code"
    }


def stated_total(notebook):
    """The total the first Markdown cell states as ``Total: N points``."""
    for cell in notebook["cells"]:
        if cell["cell_type"] == "markdown":
            match = _TOTAL.search(cell["source"])
            if not match:
                raise ValueError("Expected the first Markdown cell to state 'Total: N points'")
            return float(match.group(1))
    raise ValueError("Expected a Markdown cell stating 'Total: N points'")


def split_regions(source, markers):
    """Split a cell's lines into (outside, inside) the ``markers`` blocks; marker lines are dropped."""
    outside, inside, depth = [], [], 0
    for line in source.split("\n"):
        if line.strip() == markers[0]:
            depth += 1
        elif line.strip() == markers[1]:
            depth -= 1
        elif depth:
            inside.append(line)
        else:
            outside.append(line)
    return outside, inside


def secret_lines(notebook, min_length=12):
    """Code lines that only the instructor may see: solutions and hidden tests.

    Lines inside solution or hidden-test blocks, stripped, at least ``min_length``
    characters long, not comments, and not also present outside every block (a
    line the student sees anyway, e.g. ``rng = np.random.default_rng(0)``, is
    no secret).
    """
    public, secret = set(), set()
    for cell in notebook["cells"]:
        if cell["cell_type"] != "code":
            public.update(line.strip() for line in cell["source"].split("\n"))
            continue
        outside, inside = split_regions(cell["source"], SOLUTION_MARKERS)
        outside, hidden = split_regions("\n".join(outside), HIDDEN_MARKERS)
        public.update(line.strip() for line in outside)
        secret.update(line.strip() for line in inside + hidden)
    return {
        line for line in secret - public if len(line) >= min_length and not line.startswith("#")
    }


def solution_namespace(notebook):
    """Execute the notebook's set-up and answer cells (not its tests); return the namespace."""
    namespace = {"__name__": "solution_notebook"}
    for cell in notebook["cells"]:
        meta = _nbgrader(cell)
        if cell["cell_type"] != "code" or meta.get("grade"):
            continue
        exec(compile(cell["source"], f"<{cell_id(cell) or 'cell'}>", "exec"), namespace)
    return namespace


def defined_functions(source):
    """Names of the public top-level functions a cell defines."""
    tree = ast.parse(source)
    return [n.name for n in tree.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")]


def apply_patch(notebook, patch):
    """Return a copy of ``notebook`` with its answer cells patched (see :class:`Variant`)."""
    notebook = json.loads(json.dumps(notebook))
    answers = answer_cells(notebook)
    unknown = set(patch) - set(answers)
    if unknown:
        raise ValueError(f"Expected patches of answer cells {sorted(answers)}, got {sorted(unknown)}")
    for cell in notebook["cells"]:
        grade_id = cell_id(cell)
        if grade_id in patch and grade_id in answers:
            new = patch[grade_id]
            cell["source"] = new(cell["source"]) if callable(new) else new
    return notebook


def forbidden_imports(notebook):
    """Top-level module names that the answer cells import and the notebook forbids.

    ``animlib`` is always forbidden (the grader adds it), plus the notebook's
    ``metadata.animlib.forbidden_modules``.
    """
    meta = notebook.get("metadata", {}).get("animlib", {})
    forbidden = {"animlib", *(m.partition(".")[0] for m in meta.get("forbidden_modules", []))}
    found = set()
    for source in answer_cells(notebook).values():
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Import):
                found.update(alias.name.partition(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                found.add(node.module.partition(".")[0])
    return found & forbidden


def visible_failures(notebook):
    """Run a notebook as a student checking their work does; return the graded cells that fail.

    Every code cell runs in order in one fresh namespace, each graded cell
    without its hidden tests (what the release shows). The result is
    ``{grade_id: "ExceptionType: message"}`` of the graded cells that raised;
    output is discarded and Matplotlib figures closed.
    """
    namespace = {"__name__": "__main__"}
    failures = {}
    try:
        for cell in notebook["cells"]:
            if cell["cell_type"] != "code":
                continue
            source = cell["source"]
            if _nbgrader(cell).get("grade"):
                source = "\n".join(split_regions(source, HIDDEN_MARKERS)[0])
            try:
                with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
                    warnings.simplefilter("ignore")
                    exec(compile(source, f"<{cell_id(cell) or 'cell'}>", "exec"), namespace)
            except Exception as error:  # a failing cell is the result, not a test error
                if _nbgrader(cell).get("grade"):
                    failures[cell_id(cell)] = f"{type(error).__name__}: {error}"[:300]
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")
    return failures
