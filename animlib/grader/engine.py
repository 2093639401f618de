"""The grading engine: student code in the sandbox, tests in this process.

:func:`grade_notebook` runs a submission's code cells in a fresh sandbox
session, then executes the *source* notebook's test cells here, in the
trusted process, with every student name replaced by a proxy: calling
``slerp(q0, q1, t)`` in a test sends the plain-data arguments into the
sandbox and returns the decoded plain-data result. Student code never runs in
this process and nothing but plain data comes back (see :mod:`.protocol`).

Every test has its own wall-clock budget and the whole submission one more
(:attr:`GradingLimits.submission_seconds`, which replays count against); a
hang, a crash or a dead process fails the running test with a clear message
and the sandbox is restarted (the cells are replayed, skipping any cell that
hung or crashed) for the tests that remain. A dead or silent process never
counts as a pass. After a hidden test has called into the student's process,
that process is replaced by a fresh one before the next test, so nothing it
observed during the hidden test can reach a later visible message.
"""

from __future__ import annotations

import ast
import builtins
import contextlib
import dataclasses
import enum
import functools
import linecache
import os
import pathlib
import re
import secrets
import threading
import time
import traceback

import numpy as np

from . import protocol
from .notebook import MAX_CELLS, MAX_NOTEBOOK_BYTES, load_source, read_submission
from .sandbox import Sandbox, SandboxConfig, SandboxError, SandboxTimeout, describe_status

__all__ = [
    "ArgumentMutated",
    "FailureReason",
    "GradingLimits",
    "NBGRADER_VARIABLES",
    "NotebookResult",
    "STUDENT_ID_VARIABLE",
    "SandboxAbort",
    "SetupError",
    "StudentError",
    "TestResult",
    "grade_notebook",
    "student_environment",
    "trusted_folder",
]

#: Longest student traceback kept for a cell (characters).
MAX_CELL_ERROR_CHARS = 3000
#: Most names a student function's summary may report to groundrule checks.
MAX_REPORTED_NAMES = 20000

_REBUILDABLE = {e.__name__: e for e in (
    ValueError, TypeError, IndexError, KeyError, ZeroDivisionError, ArithmeticError,
    FloatingPointError, OverflowError, NotImplementedError, RuntimeError, AttributeError,
    LookupError, NameError, RecursionError, MemoryError, UnboundLocalError, AssertionError,
    ImportError, ModuleNotFoundError, SyntaxError)}
_REBUILDABLE["LinAlgError"] = np.linalg.LinAlgError


@dataclasses.dataclass(frozen=True)
class GradingLimits:
    """Wall-clock budgets (seconds) and restart policy of one notebook.

    Attributes
    ----------
    cell_timeout : float
        One student cell (first run and every replay).
    test_timeout : float
        One test cell (a cell's ``"animlib": {"timeout": ...}`` overrides it).
    start_timeout : float
        Starting one student process.
    max_restarts : int
        Sandbox restarts after crashes before the remaining tests give up.
    submission_seconds : float
        Total wall-clock budget of one submission notebook: every cell run,
        replay and test counts against it. Tests still to run when it is used
        up score 0 with status ``"budget"`` and a note says so.
    max_notebook_bytes : int
        A larger submitted notebook scores 0 with a note (default 20 MiB).
    max_cells : int
        A notebook with more cells scores 0 with a note (default 2000).
    """

    cell_timeout: float = 30.0
    test_timeout: float = 60.0
    start_timeout: float = 30.0
    max_restarts: int = 20
    submission_seconds: float = 600.0
    max_notebook_bytes: int = MAX_NOTEBOOK_BYTES
    max_cells: int = MAX_CELLS


class FailureReason(str, enum.Enum):
    """Why a test scored 0 (``TestResult.reason``); plain strings in results."""

    NONE = "none"
    ASSERTION = "assertion"            # the test's own check failed
    STUDENT_ERROR = "student_error"    # the student's code raised
    MUTATED_INPUT = "mutated_input"    # a student function changed its arguments in place
    NOT_PLAIN_DATA = "not_plain_data"  # an answer that cannot cross the boundary
    TIMEOUT = "timeout"                # the test's wall-clock budget
    CRASHED = "crashed"                # the student process died
    BUDGET = "budget"                  # the submission's total budget was used up
    UNREADABLE = "unreadable"          # the notebook could not be read or run
    SANDBOX = "sandbox"                # the sandbox could not be (re)started
    TEST_ERROR = "test_error"          # any other failure of the test code


@dataclasses.dataclass
class TestResult:
    """The outcome of one autograded test cell."""

    grade_id: str
    max_points: float
    points: float = 0.0
    passed: bool = False
    hidden: bool = False
    status: str = "failed"   # passed | failed | timeout | crashed | error | budget
    message: str = ""
    failed_part: str | None = "visible"   # None, "visible" or "hidden"
    reason: str = FailureReason.NONE.value
    seconds: float = 0.0
    #: For instructors only (autograded notebook, formgrader; never feedback):
    #: a failed hidden test's own message, without its code.
    instructor_message: str = ""

    def to_dict(self):
        return dataclasses.asdict(self)


@dataclasses.dataclass
class NotebookResult:
    """The outcome of one submitted notebook (``to_dict`` is what is stored)."""

    notebook: str
    max_score: float
    isolation: str
    tests: list = dataclasses.field(default_factory=list)      # [TestResult]
    cells: list = dataclasses.field(default_factory=list)      # [dict]
    manual: list = dataclasses.field(default_factory=list)     # [dict]
    notes: list = dataclasses.field(default_factory=list)      # [str]
    score: float = 0.0
    seconds: float = 0.0
    budget_exhausted: bool = False
    #: False when the notebook was not submitted (or could not be opened: a link,
    #: too large): as nbgrader, every cell then scores 0 and needs no manual grade.
    submitted: bool = True

    def to_dict(self):
        data = dataclasses.asdict(self)
        data["tests"] = [t.to_dict() if isinstance(t, TestResult) else dict(t)
                         for t in self.tests]
        return data


class StudentError(Exception):
    """Base for exceptions rebuilt from the student's process (type name only)."""


class ArgumentMutated(AssertionError, StudentError):
    """A student function changed an array it was given."""

    def __init__(self, message, failure=FailureReason.MUTATED_INPUT):
        super().__init__(message)
        self.student_traceback = ""
        self.student_type = "ArgumentMutated"
        self.student_builtin = None
        self.failure = failure


class SetupError(RuntimeError):
    """An instructor set-up cell of the source notebook failed (trusted side)."""


class SandboxAbort(BaseException):
    """The sandbox died or timed out during a test (not an ``Exception``: a
    test's ``except Exception`` cannot swallow it). ``reason`` is a
    :class:`FailureReason`."""

    def __init__(self, message, reason=FailureReason.CRASHED):
        super().__init__(message)
        self.reason = reason


class _BudgetExhausted(SandboxError):
    """The submission's total wall-clock budget is used up."""


def _rebuild_error(error):
    name = error.get("builtin") or ""
    base = _REBUILDABLE.get(name)
    message = f"{error.get('type', 'Error')}: {error.get('message', '')}"
    if base is None:
        exc = StudentError(message)
    else:
        klass = type(f"Student{name}", (base, StudentError), {})
        exc = klass(error.get("message", ""))
    exc.student_traceback = str(error.get("traceback", ""))
    exc.student_type = str(error.get("type", ""))
    exc.student_builtin = name if base is not None else None
    return exc


_CODE_TEMPLATE = (lambda: None).__code__


def _fake_globals(owners):
    """Stand-ins for a student function's globals: empty modules and objects
    that carry only the name of the module they came from."""
    import types

    fake = {}
    if type(owners) is not dict:
        return fake
    for name, info in list(owners.items())[:MAX_REPORTED_NAMES]:
        if type(name) is not str or type(info) is not list or len(info) != 2:
            continue
        kind, module = info
        if kind == "module" and type(module) is str:
            fake[name] = types.ModuleType(module)
        elif kind == "object":
            owner = module if type(module) is str else "__main__"
            fake[name] = type("StudentGlobal", (), {"__module__": owner})()
    return fake


class _Proxy:
    """Stands for a student function in the trusted namespace.

    Calling it marshals plain data into the sandbox. For groundrule checks such
    as :func:`animlib.testing.assert_does_not_use` it also offers ``__code__``
    (a never-run code object holding only the names the student's code uses),
    ``__globals__`` (empty stand-ins naming each global's module) and
    ``__module__`` / ``__qualname__``, all rebuilt from plain data.
    """

    def __init__(self, run, name, meta=None):
        meta = meta if type(meta) is dict else {}
        self._run = run
        self._name = name
        names = meta.get("names")
        names = [n for n in names if type(n) is str][:MAX_REPORTED_NAMES] if type(names) is list else []
        self._code = _CODE_TEMPLATE.replace(co_names=tuple(names))
        self._globals = _fake_globals(meta.get("globals"))
        module, qualname = meta.get("module"), meta.get("qualname")
        self.__module__ = module if type(module) is str else "__main__"
        self.__qualname__ = qualname if type(qualname) is str else name
        self.__name__ = name

    def __call__(self, *args, **kwargs):
        return self._run.call(self._name, args, kwargs)

    def in_place(self, *args, **kwargs):
        """Call a function whose contract is to change its arguments in place:
        returns ``(value, args_after, kwargs_after)`` (the test's own arrays
        never change)."""
        return self._run.call(self._name, args, kwargs, in_place=True)

    def __repr__(self):
        return f"<student function {self._name}>"

    @property
    def __code__(self):
        return self._code

    @property
    def __globals__(self):
        return self._globals


class _Run:
    """One submission notebook's grading run (trusted side state)."""

    def __init__(self, sandbox, files, cells, limits, env=None):
        self.sandbox = sandbox
        self.env = dict(env or {})
        self.files = files
        self.cells = cells
        self.limits = limits
        self.session = None
        self.skip = set()
        self.cell_results = {}
        self.restarts = 0
        self.deadline = None
        self.abort = None
        self.abort_reason = None
        self.busy = False
        self.meta = {}
        self.meta_session = None
        self.budget_end = time.monotonic() + float(limits.submission_seconds)
        self.hidden_active = False
        self.hidden_calls = 0
        self.changed_names = False
        self.current = None  # the student function being called

    def budget_left(self):
        return self.budget_end - time.monotonic()

    # -- sandbox life cycle -------------------------------------------------
    def start(self, first=False, restart=True):
        if self.session is not None:
            self.session.close()
            self.session = None
            if restart:
                self.restarts += 1
        self.hidden_calls = 0
        self.changed_names = False
        if self.restarts > self.limits.max_restarts:
            raise SandboxError("the sandbox was restarted too often")
        while True:
            if self.budget_left() <= 0:
                raise _BudgetExhausted("the submission's grading time budget was used up")
            try:
                self.session = self.sandbox.session(
                    self.files, timeout=min(self.limits.start_timeout, self.budget_left()),
                    env=self.env)
                break
            except SandboxError:
                self.restarts += 1
                if self.restarts > self.limits.max_restarts:
                    raise
        for cell in self.cells:
            if cell.index in self.skip:
                continue
            left = self.budget_left()
            if left <= 0:
                raise _BudgetExhausted("the submission's grading time budget was used up")
            try:
                reply = self.session.request({"op": "exec", "cell": cell.index, "code": cell.code},
                                             min(self.limits.cell_timeout, left))
            except SandboxError as exc:
                if self.budget_left() <= 0:
                    raise _BudgetExhausted("the submission's grading time budget was used "
                                           "up") from None
                self.skip.add(cell.index)
                self.cell_results[cell.index] = {
                    "index": cell.index, "label": cell.label, "defines": list(cell.defines),
                    "ok": False, "skipped": True,
                    "error": f"{exc} ({describe_status(exc.status)}); later runs skip this cell",
                    "summary": "hung or crashed the student process "
                               f"({describe_status(exc.status)})"}
                return self.start()
            if first or cell.index not in self.cell_results:
                error = reply.get("error") or {}
                text = None if reply["ok"] else str(error.get("traceback") or
                                                     error.get("message", ""))
                self.cell_results[cell.index] = {
                    "index": cell.index, "label": cell.label, "defines": list(cell.defines),
                    "ok": bool(reply["ok"]), "skipped": False,
                    "error": None if text is None else text[-MAX_CELL_ERROR_CHARS:],
                    "summary": None if reply["ok"] else _error_summary(error)}

    def ensure(self):
        if self.session is None or not self.session.alive:
            self.start()

    def close(self):
        if self.session is not None:
            self.session.close()
            self.session = None

    # -- requests made by the tests -----------------------------------------
    def _left(self):
        left = min(self.deadline, self.budget_end) - time.monotonic()
        if left <= 0:
            if self.budget_left() <= 0:
                self._abort("the submission's grading time budget was used up",
                            FailureReason.BUDGET)
            self._abort("timed out", FailureReason.TIMEOUT)
        return left

    def _abort(self, message, reason=FailureReason.CRASHED):
        self.abort = message
        self.abort_reason = reason
        if self.session is not None:
            self.session.kill()
        raise SandboxAbort(message, reason)

    def _request(self, message, refs=None, callbacks=None):
        if self.abort:
            raise SandboxAbort(self.abort, self.abort_reason)
        if self.session is None or not self.session.alive:
            self._abort("the student process is not running")
        if self.busy:
            raise RuntimeError("a callable passed to a student function cannot call student "
                               "functions itself")
        if self.hidden_active:
            self.hidden_calls += 1
        self.busy = True
        try:
            return self.session.request(message, self._left(), refs, callbacks)
        except SandboxTimeout as exc:
            if self.budget_left() <= 0:
                self._abort("the submission's grading time budget was used up",
                            FailureReason.BUDGET)
            self._abort(f"timed out: {describe_status(exc.status)}", FailureReason.TIMEOUT)
        except SandboxError as exc:
            self._abort(f"the student process died: {describe_status(exc.status)}")
        finally:
            self.busy = False

    def describe(self, names):
        """Kinds of the student's names, their answers' values and (once per
        session) what groundrule checks need about their functions."""
        session = self.session
        want_meta = self.meta_session is not session
        reply = self._request({"op": "describe", "names": list(names), "meta": want_meta})
        if not reply["ok"] or type(reply.get("kinds")) is not dict:
            return {}, {}, {}
        values = reply.get("values") if type(reply.get("values")) is dict else {}
        if want_meta:
            meta = reply.get("meta")
            self.meta = meta if type(meta) is dict else {}
            self.meta_session = session
        return reply["kinds"], self.meta, values

    def get(self, name):
        reply = self._request({"op": "get", "name": name})
        if not reply["ok"]:
            raise _rebuild_error(reply.get("error", {}))
        return reply.get("value")

    def name_op(self, op, name, value=None, ref=None):
        """Forward a test's ``del name`` / ``name = ...`` to the student's namespace."""
        self.changed_names = True
        message = {"op": "name", "action": op, "name": name}
        if ref is not None:
            message["ref"] = ref
        elif op == "assign":
            message["value"] = value
        reply = self._request(message)
        return bool(reply.get("ok"))

    def restore_names(self):
        if self.changed_names and self.session is not None and self.session.alive:
            try:
                self._request({"op": "name", "action": "restore", "name": ""})
            except SandboxAbort:
                pass
        self.changed_names = False

    def call(self, name, args, kwargs, in_place=False):
        """Call the student's function ``name`` with plain data.

        The test's own values never change: arguments cross as bytes, and the
        sandbox only reports which array arguments the function changed in
        place. Such a change fails the call (graded functions must not modify
        their inputs) unless ``in_place`` is true: then ``(value, args_after,
        kwargs_after)`` is returned, with fresh arrays for the changed arguments.
        """
        callbacks = {}

        def refs(obj):
            # Student functions go by name; any other callable the test passes
            # (a lambda, a reference function) stays here and is called back.
            if isinstance(obj, _Proxy) and obj._run is self:
                return ("student", obj._name)
            token = secrets.token_hex(8)
            callbacks[token] = obj
            return ("callback", token)

        try:
            protocol.encode([list(args), kwargs], refs)
        except protocol.UnencodableError as exc:
            raise TypeError(f"the test passed a value that cannot cross into the sandbox: {exc}")
        callbacks.clear()
        self.current = name
        reply = self._request({"op": "call", "name": name, "args": list(args), "kwargs": kwargs,
                               "in_place": bool(in_place)}, refs, callbacks)
        if not reply["ok"]:
            raise _rebuild_error(reply.get("error", {}))
        changed = reply.get("changed")
        changed = changed if type(changed) is dict else {}
        if in_place:
            after_args, after_kwargs = list(args), dict(kwargs)
            for key, value in changed.items():
                if type(value) is not np.ndarray:
                    continue
                if key.isdigit() and int(key) < len(after_args):
                    after_args[int(key)] = value
                elif key in after_kwargs:
                    after_kwargs[key] = value
            return reply.get("value"), after_args, after_kwargs
        if changed:
            where = ", ".join(f"argument {int(k) + 1}" if k.isdigit() else f"`{k}`"
                              for k in sorted(changed))
            raise ArgumentMutated(
                f"{name} changed its input ({where}) in place; graded functions must not modify "
                "the arrays they are given (work on a copy, e.g. `np.array(x, dtype=float)`)")
        return reply.get("value")


class _TestNamespace(dict):
    """The locals mapping of a test's top-level code: writes through to the
    globals dict and forwards ``del name`` / ``name = ...`` on a student name
    to the student's namespace (restored after the test), as a shared kernel
    would have it (nbgrader's ``del squares`` idiom)."""

    def __init__(self, namespace, run, student_names):
        super().__init__()
        self.ns = namespace
        self.run = run
        self.student = set(student_names)

    def __getitem__(self, key):
        return self.ns[key]

    def __contains__(self, key):
        return key in self.ns

    def get(self, key, default=None):
        return self.ns.get(key, default)

    def __setitem__(self, key, value):
        self.ns[key] = value
        if key in self.student:
            if isinstance(value, _Proxy) and value._run is self.run:
                self.run.name_op("assign", key, ref=value._name)
            else:
                try:
                    protocol.encode(value)
                except protocol.UnencodableError:
                    return  # a trusted-only value (a mock): the student's code keeps its own
                self.run.name_op("assign", key, value=value)

    def __delitem__(self, key):
        del self.ns[key]
        if key in self.student:
            self.run.name_op("delete", key)

    def keys(self):
        return self.ns.keys()

    def items(self):
        return self.ns.items()

    def values(self):
        return self.ns.values()

    def __iter__(self):
        return iter(self.ns)

    def __len__(self):
        return len(self.ns)


def _error_summary(error):
    """One line for a failed student cell: the real error, with its line."""
    kind = str(error.get("type") or "Error")
    message = str(error.get("message") or "").strip().splitlines()
    first = re.sub(r"\s*\(<cell \d+>, line \d+\)", "", message[0] if message else "")
    if "grader sandbox: importing" in first:
        module = first.split("importing", 1)[1].split("is not allowed")[0].strip()
        return f"importing {module} is not allowed in this exercise"
    line = error.get("lineno")
    where = f" (line {line})" if type(line) is int else ""
    return (f"{kind}{where}: {first}" if first else f"{kind}{where}")[:500]


def _format_trusted_error(exc, hidden):
    """A message for a failed test that never shows hidden test code."""
    if isinstance(exc, ArgumentMutated):
        return ("a hidden test failed: " if hidden else "") + str(exc)
    if isinstance(exc, StudentError):
        if hidden:
            kind = exc.student_builtin or "an exception"
            return f"a hidden test failed: your code raised {kind}"
        text = getattr(exc, "student_traceback", "") or str(exc)
        return f"your code raised an error:\n{text}"
    if hidden:
        return "a hidden test failed" + (": " + type(exc).__name__
                                         if isinstance(exc, (TypeError, NameError)) else "")
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if f.filename.startswith("<test")]
    lines = "".join(traceback.format_list(frames))
    message = "".join(traceback.format_exception_only(type(exc), exc)).strip()
    return f"{message}\n{lines}".strip()


def _reason(exc):
    if isinstance(exc, ArgumentMutated):
        return FailureReason.MUTATED_INPUT
    if isinstance(exc, StudentError):
        if "UnencodableError" in getattr(exc, "student_type", ""):
            return FailureReason.NOT_PLAIN_DATA
        return FailureReason.STUDENT_ERROR
    if isinstance(exc, AssertionError):
        return FailureReason.ASSERTION
    return FailureReason.TEST_ERROR


def _setup_namespace(source):
    """Run the source's set-up cells here; a failing one fails loudly (SetupError)."""
    namespace = {"__name__": "__main__"}
    for number, code in enumerate(source.setup_cells):
        try:
            exec(_compiled(code, f"<source setup {number}>"), namespace)  # noqa: S102
        except Exception as exc:  # noqa: BLE001 - re-raised for the instructor
            raise SetupError(f"set-up cell {number} of the source notebook {source.name!r} "
                             f"failed: {type(exc).__name__}: {exc}") from exc
    return namespace


# The instructor's code (set-up and test cells) is the same for every submission of an
# assignment: compile and analyse it once per worker process, not once per submission
# (about a tenth of the trusted side's CPU otherwise). Student code is never cached here.
_INSTRUCTOR_CODE_CACHE = 4096


@functools.lru_cache(maxsize=_INSTRUCTOR_CODE_CACHE)
def _compiled(code, filename):
    """``compile(code, filename, "exec")``, memoised (code objects are immutable)."""
    return compile(code, filename, "exec")


@functools.lru_cache(maxsize=_INSTRUCTOR_CODE_CACHE)
def _compiled_last(code, filename):
    """A test's last part compiled as (statements, final expression or ``None``)."""
    tree = ast.parse(code, filename)
    if not tree.body or not isinstance(tree.body[-1], ast.Expr):
        return compile(code, filename, "exec"), None
    body = ast.Module(body=tree.body[:-1], type_ignores=[])
    return (compile(body, filename, "exec"),
            compile(ast.Expression(tree.body[-1].value), filename, "eval"))


def _exec_last(code, filename, namespace, scope):
    """Run a test's last part; return the value of a final expression (nbgrader reads a
    number there as partial credit), or ``None``."""
    statements, expression = _compiled_last(code, filename)
    exec(statements, namespace, scope)  # noqa: S102
    if expression is None:
        return None
    return eval(expression, namespace, scope)  # noqa: S307


def _partial_grade(value, max_points):
    """nbgrader's ``get_partial_grade`` on the repr a kernel would show (``None``: full)."""
    if value is None:
        return None
    try:
        grade = float(repr(value))
    except (ValueError, TypeError):
        return None
    if grade != grade or grade < 0:  # NaN or negative: nbgrader gives full credit
        return None
    return min(grade, max_points)


def _test_loaded_names(test):
    """Every name a test's code mentions (a new set: callers may change it)."""
    names = set()
    for _hidden, code in test.segments:
        names |= _names_in(code)
    return names


@functools.lru_cache(maxsize=_INSTRUCTOR_CODE_CACHE)
def _names_in(code):
    """The names in ``code`` (empty if it does not parse), memoised."""
    try:
        tree = ast.parse(code)
    except SyntaxError:
        return frozenset()
    return frozenset(n.id for n in ast.walk(tree) if isinstance(n, ast.Name))


STUDENT_ID_VARIABLE = "ANIMLIB_STUDENT_ID"


@contextlib.contextmanager
def student_environment(student_id):
    """Set ``ANIMLIB_STUDENT_ID`` in this (trusted) process for the duration.

    The same variable is set in the student's sandbox process, so that
    per-student variants (``animlib.quiz``) draw the same parameters on both
    sides. ``None`` leaves the environment as it is.
    """
    if student_id is None:
        yield
        return
    before = os.environ.get(STUDENT_ID_VARIABLE)
    os.environ[STUDENT_ID_VARIABLE] = student_id
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(STUDENT_ID_VARIABLE, None)
        else:
            os.environ[STUDENT_ID_VARIABLE] = before


#: nbgrader tells a notebook what it is doing through these (its kernels inherit them):
#: ``NBGRADER_EXECUTION`` is "autograde" while grading submissions, "validate" (with
#: ``NBGRADER_VALIDATING=1``) while validating; set alike on both sides here.
NBGRADER_VARIABLES = {"autograde": {"NBGRADER_EXECUTION": "autograde"},
                      "validate": {"NBGRADER_EXECUTION": "validate", "NBGRADER_VALIDATING": "1"}}


@contextlib.contextmanager
def _environment(values):
    """Set ``values`` in this process's environment for the duration."""
    before = {name: os.environ.get(name) for name in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for name, value in before.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


@contextlib.contextmanager
def trusted_folder(files):
    """Run the source's set-up and test cells in a private folder holding ``files``.

    As in nbgrader, whose kernel runs in the autograded folder, a test cell that opens
    a relative path (``open("data.txt")``) reads the assignment's data file: the
    submission's files with the source's copies over them. The folder is this
    process's working directory for the duration (then removed); relative entries
    of ``sys.path`` (``""``) are left out meanwhile, so nothing in it can be
    imported into the trusted process. ``None`` changes nothing. The working folder
    and the environment belong to the process: one grading at a time holds them
    (a Dask worker with several threads grades one submission's tests at a time).
    """
    with _PROCESS_STATE_LOCK:
        if files is None:
            yield None
        else:
            with _working_folder(files) as folder:
                yield folder


_PROCESS_STATE_LOCK = threading.RLock()


@contextlib.contextmanager
def _working_folder(files):
    import shutil
    import sys
    import tempfile

    folder = pathlib.Path(tempfile.mkdtemp(prefix="animlib-tests-"))
    for name, content in files.items():
        parts = [p for p in pathlib.PurePosixPath(str(name)).parts if p not in ("", ".")]
        if not parts or parts[0] == "/" or ".." in parts or not isinstance(content, bytes):
            continue  # only plain relative names, as in the sandbox's scratch folder
        target = folder.joinpath(*parts)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(content)
    before, path = os.getcwd(), sys.path
    # A new list, not an edit in place: an import running in another thread (the
    # gradebook writer's) keeps iterating the list it started with.
    sys.path = [p for p in path if p and os.path.isabs(p)]
    os.chdir(folder)
    try:
        yield folder
    finally:
        os.chdir(before)
        sys.path = path
        shutil.rmtree(folder, ignore_errors=True)


def _clean_student_id(student_id):
    if student_id is None:
        return os.environ.get(STUDENT_ID_VARIABLE)
    text = str(student_id)
    return text if text and "\0" not in text else None


def grade_notebook(source, raw, *, sandbox=None, extra_files=None, limits=None,
                   notebook_name=None, student_id=None, typed=False, progress=None):
    """Grade one submitted notebook.

    Parameters
    ----------
    source : SourceNotebook or path
        The trusted source notebook: tests, points, set-up cells.
    raw : bytes or None
        The submitted notebook's bytes (``None`` when missing).
    sandbox : Sandbox, optional
        A started sandbox (one per worker); a temporary one otherwise.
    extra_files : dict of str to bytes, optional
        Other files of the same student's submission folder (with the source's
        copies over them). When given, the source's set-up and test cells run
        with a private folder holding these files and the notebook as the
        working directory, as nbgrader's kernel runs in the autograded folder
        (:func:`trusted_folder`); when ``None`` the working directory is kept.
        With ``extra_files`` (grading) both sides see ``NBGRADER_EXECUTION=autograde``,
        without (a learner's check) ``NBGRADER_EXECUTION=validate`` and
        ``NBGRADER_VALIDATING=1``, as under nbgrader (:data:`NBGRADER_VARIABLES`).
    limits : GradingLimits, optional
    student_id : str, optional
        The student being graded: ``ANIMLIB_STUDENT_ID`` in the sandbox and,
        while set-up and test cells run, in this process. By default the
        variable's current value (if any) is passed on.
    typed : bool
        Return the :class:`NotebookResult` itself instead of its ``to_dict()``.
    progress : callable, optional
        Called as ``progress(stage, detail)``: ``("cells", None)`` before the
        student's cells run, ``("test", TestResult)`` after each test.

    Returns
    -------
    dict or NotebookResult
        Plain data: ``score``, ``max_score``, per-test ``tests`` (grade_id,
        points, max_points, passed, status, reason, message, hidden), ``cells``
        (with each failed cell's real error) and ``notes``.

    Raises
    ------
    SetupError
        If an instructor set-up cell of the source fails (every student would
        get a confusing NameError otherwise), or the source names a kernel that
        is not Python (nbgrader cannot start it either).
    """
    if not hasattr(source, "tests"):
        source = load_source(source)
    if source.kernel:
        raise SetupError(f"the source notebook {source.name!r} names the kernel "
                         f"{source.kernel}: animlib grades Python notebooks only")
    limits = limits or GradingLimits()
    own = sandbox is None
    if own:
        sandbox = Sandbox(SandboxConfig(forbidden_modules=source.forbidden_modules)).start()
    started = time.monotonic()
    submission = read_submission(raw, source, max_bytes=limits.max_notebook_bytes,
                                 max_cells=limits.max_cells)
    files = dict(extra_files or {})
    if raw is not None:
        files[(notebook_name or source.name) + ".ipynb"] = raw
    result = NotebookResult(notebook=source.name, max_score=source.max_score,
                            isolation=sandbox.mode or "unknown", notes=list(submission.notes),
                            submitted=raw is not None)
    student_id = _clean_student_id(student_id)
    env = {STUDENT_ID_VARIABLE: student_id} if student_id is not None else {}
    nbgrader_env = NBGRADER_VARIABLES["autograde" if extra_files is not None else "validate"]
    env.update(nbgrader_env)
    run = _Run(sandbox, files, submission.cells, limits, env)
    broken = None
    try:
        with trusted_folder(files if extra_files is not None else None), \
                student_environment(student_id), _environment(nbgrader_env):
            namespace = _setup_namespace(source)
            if progress is not None:
                progress("cells", None)
            if submission.readable:
                try:
                    run.start(first=True, restart=False)
                except _BudgetExhausted:
                    broken = (FailureReason.BUDGET, "the submission's grading time budget "
                              f"({limits.submission_seconds:g} s) was used up before the tests")
                except SandboxError as exc:
                    broken = (FailureReason.SANDBOX,
                              f"the sandbox could not run this notebook: {exc}")
            else:
                broken = (FailureReason.UNREADABLE, "the notebook could not be read")
            for test in source.tests:
                entry = _run_test(run, source, test, namespace, limits, broken)
                result.tests.append(entry)
                if progress is not None:
                    progress("test", entry)
                if entry.reason == FailureReason.BUDGET.value and broken is None:
                    broken = (FailureReason.BUDGET, "the submission's grading time budget "
                              f"({limits.submission_seconds:g} s) was used up")
    finally:
        run.close()
        if own:
            sandbox.close()
    result.cells = [run.cell_results[k] for k in sorted(run.cell_results)]
    _explain_failed_cells(result, source)
    if run.skip:
        labels = [run.cell_results[k]["label"] for k in sorted(run.skip) if k in run.cell_results]
        result.notes.append(f"cells {', '.join(labels)} hung or crashed the sandbox and were "
                            "skipped")
    if any(t.reason == FailureReason.BUDGET.value for t in result.tests):
        result.budget_exhausted = True
        result.notes.append(f"grading stopped at the submission's time budget "
                            f"({limits.submission_seconds:g} s, replays included); the tests "
                            "left scored 0")
    result.manual = [{"grade_id": gid, "max_points": pts} for gid, pts in source.manual_cells]
    result.score = float(sum(t.points for t in result.tests))
    result.seconds = round(time.monotonic() - started, 3)
    return result if typed else result.to_dict()


def _explain_failed_cells(result, source):
    """Name the student's own failed cells in the messages of the tests that use them."""
    failed = [c for c in result.cells if not c["ok"] and c.get("summary")]
    if not failed:
        return
    lines = {c["index"]: f"the cell {c['label']} failed: {c['summary']}" for c in failed}
    result.notes.extend(dict.fromkeys(lines[c["index"]] for c in failed[:10]))
    uses = {t.grade_id: _test_loaded_names(t) for t in source.tests}
    for test in result.tests:
        if test.passed or test.reason == FailureReason.BUDGET.value:
            continue
        used = uses.get(test.grade_id, set())
        relevant = [lines[c["index"]] for c in failed
                    if not c.get("defines") or set(c["defines"]) & used]
        if relevant:
            text = "\n".join(dict.fromkeys(relevant[:5]))
            test.message = f"{test.message}\n(earlier, {text})".strip()


def _run_test(run, source, test, namespace, limits, broken):
    entry = TestResult(grade_id=test.grade_id, max_points=test.points, hidden=test.has_hidden)
    started = time.monotonic()
    if broken:
        reason, message = broken
        entry.status = "budget" if reason == FailureReason.BUDGET else "error"
        entry.reason, entry.message = reason.value, message
        return entry
    try:
        if run.hidden_calls:
            # The student's process saw a hidden test's inputs: start a fresh one
            # (from the state after the student's cells) so nothing it recorded
            # can reach this test's visible messages.
            run.start(restart=False)
        run.ensure()
    except _BudgetExhausted:
        entry.status, entry.reason = "budget", FailureReason.BUDGET.value
        entry.message = "not run: the submission's grading time budget was used up"
        return entry
    except SandboxError as exc:
        entry.status, entry.reason = "error", FailureReason.SANDBOX.value
        entry.message = f"the sandbox could not be restarted: {exc}"
        return entry
    run.abort = None
    run.abort_reason = None
    run.current = None
    run.deadline = time.monotonic() + float(test.timeout or limits.test_timeout)
    seen_hidden = False
    error = None
    partial = None
    try:
        wanted = list(dict.fromkeys(list(source.names) + sorted(
            n for n in _test_loaded_names(test)
            if n not in namespace and not hasattr(builtins, n))))
        kinds, meta, values = run.describe(wanted)
        present = []
        for name in wanted:
            kind = kinds.get(name)
            if name in source.names:
                namespace.pop(name, None)
            if kind == "callable":
                namespace[name] = _Proxy(run, name, meta.get(name))
                present.append(name)  # `del f` / `f = ...` in the test reach the student
            elif kind == "value" and name in values:
                namespace[name] = values[name]  # a copy: the test's own to change
            # missing, or not plain data: the test sees a NameError
        scope = _TestNamespace(namespace, run, present)
        for number, (hidden, code) in enumerate(test.segments):
            seen_hidden = seen_hidden or hidden
            run.hidden_active = hidden
            if hidden:
                filename = f"<hidden test {test.grade_id}>"  # never in linecache
            else:
                filename = f"<test {test.grade_id} part {number}>"
                linecache.cache[filename] = (len(code), None, code.splitlines(True), filename)
            if number == len(test.segments) - 1:
                partial = _exec_last(code, filename, namespace, scope)
            else:
                exec(_compiled(code, filename), namespace, scope)  # noqa: S102
    except SandboxAbort as exc:
        error = exc
    except Exception as exc:  # noqa: BLE001 - any failure of the test code fails the test
        error = exc
    finally:
        run.hidden_active = False
        for name in [n for n, v in namespace.items() if isinstance(v, _Proxy)]:
            del namespace[name]  # proxies of this session must not outlive the test
    if run.abort and not isinstance(error, SandboxAbort):
        error = SandboxAbort(run.abort, run.abort_reason)  # swallowed by the test code
    if error is None or not isinstance(error, SandboxAbort):
        run.restore_names()
    # After a hidden part ran, nothing student-controlled is shown for this test.
    entry.failed_part = None if error is None else ("hidden" if seen_hidden else "visible")
    entry.seconds = round(time.monotonic() - started, 3)
    if error is None:
        entry.points, entry.passed, entry.status, entry.message = (
            float(test.points), True, "passed", "passed")
        entry.reason = FailureReason.NONE.value
        grade = _partial_grade(partial, float(test.points))
        if grade is not None and grade < float(test.points):
            entry.points, entry.passed, entry.status = grade, False, "partial"
            entry.message = f"partial credit: {grade:g} / {float(test.points):g} points"
            entry.reason = FailureReason.ASSERTION.value
    elif isinstance(error, SandboxAbort):
        reason = error.reason if isinstance(error.reason, FailureReason) else FailureReason.CRASHED
        entry.status = {FailureReason.TIMEOUT: "timeout",
                        FailureReason.BUDGET: "budget"}.get(reason, "crashed")
        entry.reason = reason.value
        where = "a hidden test" if seen_hidden else "the test"
        if reason == FailureReason.TIMEOUT:
            limit = float(test.timeout or limits.test_timeout)
            who = f"`{run.current}`" if run.current else "the student's code"
            detail = (f"{who} did not finish within the test's time limit of {limit:g} s "
                      "(wall clock; it was stopped)")
        else:
            detail = str(error)
        entry.message = f"{where} failed: {detail}; scored 0"
    else:
        entry.reason = _reason(error).value
        entry.message = _format_trusted_error(error, seen_hidden)
        if seen_hidden:
            text = "".join(traceback.format_exception_only(type(error), error)).strip()
            entry.instructor_message = text[-MAX_CELL_ERROR_CHARS:]
    return entry
