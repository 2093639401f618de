"""Reading nbgrader notebooks: the trusted source and damaged submissions.

Tests always come from the *source* notebook (``solutions/``). A submission
only contributes code to run in the sandbox; whatever it did to its own test
cells or grade metadata is ignored (and noted for the instructor).
"""

from __future__ import annotations

import ast
import dataclasses
import json
import re

__all__ = [
    "TestCell",
    "SourceNotebook",
    "StudentCell",
    "Submission",
    "load_source",
    "read_submission",
    "split_hidden",
    "strip_hidden",
    "student_names",
]

#: Default caps on a submitted notebook (configurable in GradingLimits).
MAX_NOTEBOOK_BYTES = 20 * 1024 * 1024
MAX_CELLS = 2000

BEGIN_HIDDEN = "### BEGIN HIDDEN TESTS"
END_HIDDEN = "### END HIDDEN TESTS"
_SOLUTION_MARK = re.compile(r"^\s*###\s*(BEGIN|END) SOLUTION\s*$", re.M)


@dataclasses.dataclass
class TestCell:
    """An autograded test cell of the source notebook."""

    grade_id: str
    points: float
    source: str
    segments: list  # [(hidden: bool, code: str)]
    timeout: float | None = None

    @property
    def has_hidden(self):
        return any(hidden for hidden, _ in self.segments)

    @property
    def visible_source(self):
        return strip_hidden(self.source)


@dataclasses.dataclass
class SourceNotebook:
    """What the grader needs from a source (instructor) notebook."""

    name: str
    notebook: dict
    setup_cells: list      # trusted code cells (no student names, no tests)
    solution_ids: list     # grade_ids of solution cells
    names: list            # names the student defines (functions and answers)
    tests: list            # [TestCell]
    manual_cells: list     # [(grade_id, points)] graded by hand
    allow_hidden_count: bool = False
    forbidden_modules: tuple = ("animlib",)
    kernel: str | None = None  # a non-Python kernel the source names (None: Python)

    @property
    def test_ids(self):
        return [t.grade_id for t in self.tests]

    @property
    def max_score(self):
        return sum(t.points for t in self.tests) + sum(p for _, p in self.manual_cells)


@dataclasses.dataclass
class StudentCell:
    index: int
    code: str
    grade_id: str | None
    label: str = ""   # how the student knows the cell: its function or its heading
    defines: tuple = ()  # top-level names it defines


@dataclasses.dataclass
class Submission:
    """A submission's runnable code and what was wrong with the file."""

    cells: list            # [StudentCell] to run in the sandbox, in order
    notes: list            # messages for the instructor (and the student)
    notebook: dict | None  # the parsed notebook, None when unreadable
    readable: bool


def _source_text(cell):
    source = cell.get("source", "")
    if isinstance(source, list):
        source = "".join(str(s) for s in source)
    return str(source)


def _nbgrader(cell):
    meta = cell.get("metadata") if isinstance(cell.get("metadata"), dict) else {}
    nbg = meta.get("nbgrader")
    return nbg if isinstance(nbg, dict) else {}


def split_hidden(source):
    """Split a test cell into ``[(hidden, code), ...]`` at the hidden-test markers."""
    segments, current, hidden = [], [], False
    for line in source.splitlines(True):
        mark = line.strip()
        if mark == BEGIN_HIDDEN and not hidden:
            segments.append((False, "".join(current)))
            current, hidden = [], True
        elif mark == END_HIDDEN and hidden:
            segments.append((True, "".join(current)))
            current, hidden = [], False
        else:
            current.append(line)
    segments.append((hidden, "".join(current)))
    return [(h, c) for h, c in segments if c.strip()]


def strip_hidden(source):
    """The test cell as the student sees it (hidden tests removed)."""
    return "".join(code for hidden, code in split_hidden(source) if not hidden)


def student_names(code):
    """Top-level names a solution cell defines (functions, classes, assignments)."""
    try:
        tree = ast.parse(_SOLUTION_MARK.sub("", code))
    except SyntaxError:
        return []
    names = []

    def targets(node):
        if isinstance(node, ast.Name):
            yield node.id
        elif isinstance(node, (ast.Tuple, ast.List)):
            for elt in node.elts:
                yield from targets(elt)
        elif isinstance(node, ast.Starred):
            yield from targets(node.value)

    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.append(node.name)
        elif isinstance(node, ast.Assign):
            for target in node.targets:
                names.extend(targets(target))
        elif isinstance(node, (ast.AnnAssign, ast.AugAssign)):
            names.extend(targets(node.target))
    return list(dict.fromkeys(n for n in names if not n.startswith("__")))


def _loaded_names(code):
    try:
        tree = ast.parse(code)
    except SyntaxError:
        return set()
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}


def load_source(path_or_dict, name=None):
    """Parse a source notebook (trusted: ``solutions/`` or the release)."""
    if isinstance(path_or_dict, dict):
        nb = path_or_dict
    else:
        with open(path_or_dict, encoding="utf-8") as handle:
            nb = json.load(handle)
        name = name or str(path_or_dict).rsplit("/", 1)[-1].rsplit(".ipynb", 1)[0]
    cells = [c for c in nb.get("cells", []) if isinstance(c, dict)]
    names, solution_ids, tests, manual = [], [], [], []
    for cell in cells:
        nbg = _nbgrader(cell)
        code = _source_text(cell)
        if cell.get("cell_type") != "code":
            if nbg.get("grade") and nbg.get("grade_id"):
                manual.append((nbg["grade_id"], float(nbg.get("points", 0))))
            continue
        if nbg.get("solution"):
            solution_ids.append(nbg.get("grade_id"))
            names.extend(student_names(code))
            if nbg.get("grade"):
                manual.append((nbg["grade_id"], float(nbg.get("points", 0))))
        elif nbg.get("grade"):
            anim = cell.get("metadata", {}).get("animlib", {})
            tests.append(TestCell(grade_id=str(nbg["grade_id"]), points=float(nbg.get("points", 0)),
                                  source=code, segments=split_hidden(code),
                                  timeout=anim.get("timeout") if isinstance(anim, dict) else None))
    names = list(dict.fromkeys(names))
    setup = []
    for cell in cells:
        nbg = _nbgrader(cell)
        if cell.get("cell_type") != "code" or nbg.get("solution") or nbg.get("grade"):
            continue
        code = _source_text(cell)
        if _loaded_names(code) & set(names):
            continue  # uses the student's work: runs only in the sandbox
        setup.append(code)
    meta = nb.get("metadata", {}).get("animlib", {})
    meta = meta if isinstance(meta, dict) else {}
    forbidden = tuple(dict.fromkeys(["animlib", *meta.get("forbidden_modules", [])]))
    return SourceNotebook(name=name or "notebook", notebook=nb, setup_cells=setup,
                          solution_ids=solution_ids, names=names, tests=tests, manual_cells=manual,
                          allow_hidden_count=bool(meta.get("check_reports_hidden", False)),
                          forbidden_modules=forbidden, kernel=_foreign_kernel(nb))


def _foreign_kernel(nb):
    """The kernel the source's metadata names if it is not a Python kernel, else None.

    As nbgrader, which runs every submission with the source's kernelspec, the source
    decides (a submission's kernelspec is never read); without one it is Python.
    """
    spec = nb.get("metadata", {}).get("kernelspec")
    if not isinstance(spec, dict):
        return None
    language = spec.get("language")
    name = spec.get("name")
    if isinstance(language, str) and language:
        return None if language.lower() == "python" else f"{name} (language {language})"
    if isinstance(name, str) and name and not name.lower().startswith("python"):
        return str(name)
    return None


def _decode_bytes(raw, notes):
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        notes.append(f"the file is not valid UTF-8 ({exc.reason} at byte {exc.start}); "
                     "undecodable bytes were replaced")
        return raw.decode("utf-8", errors="replace")


def _neutralise_forbidden_imports(code, forbidden, notes, index):
    """Turn top-level ``import animlib...`` statements into ``pass``.

    The student's process cannot import :mod:`animlib` during grading; a
    release's set-up cell that imports test helpers from it must not stop the
    rest of that cell (``import numpy as np``) from running.
    """
    try:
        tree = ast.parse(code)
    except SyntaxError:
        return code
    lines = code.splitlines(True)
    changed = False
    for node in tree.body:
        mods = []
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            mods = [node.module]
        if mods and all(m.partition(".")[0] in forbidden for m in mods):
            start, end = node.lineno - 1, node.end_lineno
            indent = re.match(r"\s*", lines[start]).group(0)
            lines[start] = indent + "pass  # import removed by the grader\n"
            for i in range(start + 1, end):
                lines[i] = "\n"
            changed = True
            if node.col_offset == 0 and not any(m.partition(".")[0] == "animlib" for m in mods):
                notes.append(f"in the cell {index}, `import {', '.join(mods)}` (line "
                             f"{node.lineno}) was removed because importing "
                             f"{mods[0].partition('.')[0]} is not allowed in this exercise")
    return "".join(lines) if changed else code


def _transform_magics(code):
    if "%" not in code and "!" not in code:
        return code
    try:
        from IPython.core.inputtransformer2 import TransformerManager
    except ImportError:
        return code
    try:
        return TransformerManager().transform_cell(code)
    except Exception:  # noqa: BLE001 - leave it to the sandbox's SyntaxError
        return code


def cell_defines(code):
    """Top-level names a cell defines (functions, classes, assignments); a regex
    fallback when the cell does not parse."""
    names = student_names(code)
    if not names:
        names = re.findall(r"^(?:def|class)\s+([A-Za-z_]\w*)|^([A-Za-z_]\w*)\s*=[^=]", code,
                           flags=re.M)
        names = [a or b for a, b in names] if names and isinstance(names[0], tuple) else names
    return list(dict.fromkeys(names))


def _cell_label(code, heading, index):
    """The cell in the student's terms: the functions it defines, the answers it sets,
    or its heading."""
    try:
        tree = ast.parse(code)
        names = [n.name for n in tree.body
                 if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
    except SyntaxError:
        names = re.findall(r"^def\s+([A-Za-z_]\w*)", code, flags=re.M)
    if names:
        return "defining " + ", ".join(f"`{n}`" for n in names[:3])
    assigned = cell_defines(code)
    if assigned:
        where = f" under \"{heading}\"" if heading else ""
        return "setting " + ", ".join(f"`{n}`" for n in assigned[:3]) + where
    if heading:
        return f"under \"{heading}\""
    return f"number {index + 1}"


def _heading(text):
    for line in text.splitlines():
        match = re.match(r"^\s{0,3}#{1,6}\s+(.*\S)", line)
        if match:
            return match.group(1)[:80]
    return None


def read_submission(raw, source, *, max_bytes=MAX_NOTEBOOK_BYTES, max_cells=MAX_CELLS):
    """Parse a submitted notebook's bytes, however damaged.

    Parameters
    ----------
    raw : bytes or None
        The file's content (``None``: no notebook was submitted).
    source : SourceNotebook

    Returns
    -------
    Submission
        Never raises: an unreadable file gives no cells and a note.
    """
    notes = []
    if raw is None:
        return Submission([], ["no notebook was submitted"], None, False)
    if len(raw) > max_bytes:
        return Submission([], [f"the notebook is {len(raw)} bytes, above the limit of {max_bytes}"
                               " bytes; it was not graded (scored 0)"], None, False)
    text = _decode_bytes(raw, notes)
    try:
        nb = json.loads(text)
    except (ValueError, RecursionError) as exc:
        return Submission([], notes + [f"the notebook is not valid JSON ({exc}); nothing could "
                                       "be graded"], None, False)
    if not isinstance(nb, dict) or not isinstance(nb.get("cells"), list):
        return Submission([], notes + ["the file is not a Jupyter notebook (no cell list)"],
                          None, False)
    if len(nb["cells"]) > max_cells:
        return Submission([], notes + [f"the notebook has {len(nb['cells'])} cells, above the "
                                       f"limit of {max_cells}; it was not graded (scored 0)"],
                          None, False)
    test_ids = set(source.test_ids)
    test_texts = {re.sub(r"\s+", "", t.visible_source) for t in source.tests}
    test_texts.discard("")
    seen_ids = {}
    cells = []
    source_meta = {}
    for cell in source.notebook.get("cells", []):
        meta = _nbgrader(cell) if isinstance(cell, dict) else {}
        if meta.get("grade_id"):
            source_meta[str(meta["grade_id"])] = meta
    heading = None
    for index, cell in enumerate(nb["cells"]):
        if isinstance(cell, dict) and cell.get("cell_type") == "markdown":
            heading = _heading(_source_text(cell)) or heading
        if not isinstance(cell, dict) or cell.get("cell_type") != "code":
            continue
        code = _source_text(cell)
        nbg = _nbgrader(cell)
        gid = nbg.get("grade_id")
        gid = str(gid) if gid is not None else None
        if gid:
            seen_ids[gid] = seen_ids.get(gid, 0) + 1
        squashed = re.sub(r"\s+", "", code)
        is_test = (gid in test_ids) or BEGIN_HIDDEN in code or (squashed in test_texts)
        src_meta = source_meta.get(gid)
        if src_meta is not None:
            changed = [k for k in ("grade", "solution", "points", "locked")
                       if k in src_meta and nbg.get(k) != src_meta.get(k)]
            if changed:
                notes.append(f"cell {gid!r}: nbgrader metadata changed ({', '.join(changed)}); "
                             "the source's metadata and points were used")
        if is_test:
            if gid in test_ids:
                expected = next(t for t in source.tests if t.grade_id == gid)
                if squashed not in (re.sub(r"\s+", "", expected.visible_source),
                                    re.sub(r"\s+", "", expected.source)):
                    notes.append(f"test cell {gid!r} was edited; the source's tests were used")
            continue
        if gid in test_ids:
            continue
        label = _cell_label(code, heading, index)
        code = _transform_magics(code)
        code = _neutralise_forbidden_imports(code, set(source.forbidden_modules), notes, label)
        cells.append(StudentCell(index=index, code=code, grade_id=gid, label=label,
                                 defines=tuple(cell_defines(code))))
    for gid, count in seen_ids.items():
        if count > 1:
            notes.append(f"grade_id {gid!r} appears in {count} cells (duplicated cells)")
    missing = [g for g in source.solution_ids if g and g not in seen_ids]
    if missing:
        notes.append("solution cells missing or without their metadata: "
                     + ", ".join(map(repr, missing)) + " (all code cells were run instead)")
    missing_tests = [g for g in source.test_ids if g not in seen_ids]
    if missing_tests:
        notes.append("test cells missing from the notebook: " + ", ".join(map(repr, missing_tests))
                     + " (restored from the source)")
    return Submission(cells, notes, nb, True)
