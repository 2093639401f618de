"""The grading engine: student code in the sandbox, tests in this process.

:func:`grade_notebook` runs a submission's code cells in a fresh sandbox
session, then executes the *source* notebook's test cells here, in the
trusted process, with every student name replaced by a proxy: calling
``slerp(q0, q1, t)`` in a test sends the plain-data arguments into the
sandbox and returns the decoded plain-data result. Student code never runs in
this process and nothing but plain data comes back (see :mod:`.protocol`).

Every test has its own wall-clock budget; a hang, a crash or a dead process
fails the running test with a clear message and the sandbox is restarted
(the cells are replayed, skipping any cell that hung or crashed) for the
tests that remain. A dead or silent process never counts as a pass.
"""

from __future__ import annotations

import contextlib
import dataclasses
import linecache
import os
import secrets
import time
import traceback

import numpy as np

from . import protocol
from .notebook import load_source, read_submission
from .sandbox import Sandbox, SandboxConfig, SandboxError, describe_status

__all__ = [
    "GradingLimits",
    "StudentError",
    "SandboxAbort",
    "grade_notebook",
]

_REBUILDABLE = {e.__name__: e for e in (
    ValueError, TypeError, IndexError, KeyError, ZeroDivisionError, ArithmeticError,
    FloatingPointError, OverflowError, NotImplementedError, RuntimeError, AttributeError,
    LookupError, NameError, RecursionError, MemoryError, UnboundLocalError, AssertionError)}
_REBUILDABLE["LinAlgError"] = np.linalg.LinAlgError


@dataclasses.dataclass(frozen=True)
class GradingLimits:
    """Wall-clock budgets (seconds) and restart policy of one notebook."""

    cell_timeout: float = 30.0
    test_timeout: float = 60.0
    start_timeout: float = 30.0
    max_restarts: int = 20


class StudentError(Exception):
    """Base for exceptions rebuilt from the student's process (type name only)."""


class SandboxAbort(BaseException):
    """The sandbox died or timed out during a test (not an ``Exception``: a
    test's ``except Exception`` cannot swallow it)."""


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
    for name, info in list(owners.items())[:20000]:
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
        names = [n for n in names if type(n) is str][:20000] if type(names) is list else []
        self._code = _CODE_TEMPLATE.replace(co_names=tuple(names))
        self._globals = _fake_globals(meta.get("globals"))
        module, qualname = meta.get("module"), meta.get("qualname")
        self.__module__ = module if type(module) is str else "__main__"
        self.__qualname__ = qualname if type(qualname) is str else name
        self.__name__ = name

    def __call__(self, *args, **kwargs):
        return self._run.call(self._name, args, kwargs)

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
        self.busy = False
        self.meta = {}
        self.meta_session = None

    # -- sandbox life cycle -------------------------------------------------
    def start(self, first=False):
        if self.session is not None:
            self.session.close()
            self.session = None
            self.restarts += 1
        if self.restarts > self.limits.max_restarts:
            raise SandboxError("the sandbox was restarted too often")
        while True:
            try:
                self.session = self.sandbox.session(self.files, timeout=self.limits.start_timeout,
                                                   env=self.env)
                break
            except SandboxError:
                self.restarts += 1
                if self.restarts > self.limits.max_restarts:
                    raise
        for cell in self.cells:
            if cell.index in self.skip:
                continue
            try:
                reply = self.session.request({"op": "exec", "cell": cell.index, "code": cell.code},
                                             self.limits.cell_timeout)
            except SandboxError as exc:
                self.skip.add(cell.index)
                self.cell_results[cell.index] = {
                    "index": cell.index, "ok": False, "skipped": True,
                    "error": f"{exc} ({describe_status(exc.status)}); later runs skip this cell"}
                return self.start()
            if first or cell.index not in self.cell_results:
                error = reply.get("error") or {}
                self.cell_results[cell.index] = {
                    "index": cell.index, "ok": bool(reply["ok"]), "skipped": False,
                    "error": None if reply["ok"] else str(error.get("traceback") or
                                                           error.get("message", ""))[-3000:]}

    def ensure(self):
        if self.session is None or not self.session.alive:
            self.start()

    def close(self):
        if self.session is not None:
            self.session.close()
            self.session = None

    # -- requests made by the tests -----------------------------------------
    def _left(self):
        left = self.deadline - time.monotonic()
        if left <= 0:
            self._abort("timed out")
        return left

    def _abort(self, message, status=None):
        self.abort = message
        if self.session is not None:
            self.session.kill()
        raise SandboxAbort(message)

    def _request(self, message, refs=None, callbacks=None):
        if self.abort:
            raise SandboxAbort(self.abort)
        if self.session is None or not self.session.alive:
            self._abort("the student process is not running")
        if self.busy:
            raise RuntimeError("a callable passed to a student function cannot call student "
                               "functions itself")
        self.busy = True
        try:
            return self.session.request(message, self._left(), refs, callbacks)
        except SandboxError as exc:
            kind = "timed out" if "no answer" in str(exc) else "the student process died"
            self._abort(f"{kind}: {describe_status(exc.status)}")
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

    def call(self, name, args, kwargs):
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
        reply = self._request({"op": "call", "name": name, "args": list(args), "kwargs": kwargs},
                              refs, callbacks)
        if not reply["ok"]:
            raise _rebuild_error(reply.get("error", {}))
        after = reply.get("after")
        if type(after) is list and len(after) == len(args):
            for original, changed in zip(args, after):
                # Reflect in-place changes of array arguments (so tests can
                # check that a function does not mutate its input).
                if (type(original) is np.ndarray and type(changed) is np.ndarray
                        and changed.shape == original.shape and original.flags.writeable):
                    try:
                        np.copyto(original, changed, casting="same_kind")
                    except TypeError:
                        pass
        return reply.get("value")


def _format_trusted_error(exc, hidden):
    """A message for a failed test that never shows hidden test code."""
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


def _setup_namespace(source):
    namespace = {"__name__": "__main__"}
    for code in source.setup_cells:
        try:
            exec(compile(code, "<source setup>", "exec"), namespace)  # noqa: S102 - trusted
        except Exception:  # noqa: BLE001 - a failing set-up cell is the instructor's problem
            pass
    return namespace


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


def _clean_student_id(student_id):
    if student_id is None:
        return os.environ.get(STUDENT_ID_VARIABLE)
    text = str(student_id)
    return text if text and "\0" not in text else None


def grade_notebook(source, raw, *, sandbox=None, extra_files=None, limits=None,
                   notebook_name=None, student_id=None):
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
        Other files of the same student's submission folder.
    limits : GradingLimits, optional
    student_id : str, optional
        The student being graded: ``ANIMLIB_STUDENT_ID`` in the sandbox and,
        while set-up and test cells run, in this process. By default the
        variable's current value (if any) is passed on.

    Returns
    -------
    dict
        Plain data: ``score``, ``max_score``, per-test ``tests`` (grade_id,
        points, max_points, passed, status, message, hidden), ``cells`` and
        ``notes``.
    """
    if not hasattr(source, "tests"):
        source = load_source(source)
    limits = limits or GradingLimits()
    own = sandbox is None
    if own:
        sandbox = Sandbox(SandboxConfig(forbidden_modules=source.forbidden_modules)).start()
    started = time.monotonic()
    submission = read_submission(raw, source)
    files = dict(extra_files or {})
    if raw is not None:
        files[(notebook_name or source.name) + ".ipynb"] = raw
    result = {"notebook": source.name, "max_score": source.max_score, "notes": list(submission.notes),
              "tests": [], "cells": [], "manual": [], "isolation": sandbox.mode or "unknown"}
    student_id = _clean_student_id(student_id)
    env = {STUDENT_ID_VARIABLE: student_id} if student_id is not None else {}
    run = _Run(sandbox, files, submission.cells, limits, env)
    broken = None
    try:
        if submission.readable:
            try:
                run.start(first=True)
            except SandboxError as exc:
                broken = f"the sandbox could not run this notebook: {exc}"
        else:
            broken = "the notebook could not be read"
        with student_environment(student_id):
            namespace = _setup_namespace(source)
            for test in source.tests:
                result["tests"].append(_run_test(run, source, test, namespace, limits, broken))
    finally:
        run.close()
        if own:
            sandbox.close()
    result["cells"] = [run.cell_results[k] for k in sorted(run.cell_results)]
    if run.skip:
        result["notes"].append(f"cells {sorted(run.skip)} hung or crashed the sandbox and were "
                               "skipped")
    result["manual"] = [{"grade_id": gid, "max_points": pts} for gid, pts in source.manual_cells]
    result["score"] = float(sum(t["points"] for t in result["tests"]))
    result["seconds"] = round(time.monotonic() - started, 3)
    return result


def _run_test(run, source, test, namespace, limits, broken):
    entry = {"grade_id": test.grade_id, "max_points": test.points, "points": 0.0,
             "passed": False, "hidden": test.has_hidden, "status": "failed", "message": "",
             "failed_part": "visible"}
    if broken:
        entry.update(status="error", message=broken)
        return entry
    try:
        run.ensure()
    except SandboxError as exc:
        entry.update(status="error", message=f"the sandbox could not be restarted: {exc}")
        return entry
    run.abort = None
    run.deadline = time.monotonic() + float(test.timeout or limits.test_timeout)
    failed_hidden = False
    error = None
    try:
        kinds, meta, values = run.describe(source.names)
        for name in source.names:
            kind = kinds.get(name)
            namespace.pop(name, None)
            if kind == "callable":
                namespace[name] = _Proxy(run, name, meta.get(name))
            elif kind == "value" and name in values:
                namespace[name] = values[name]
            # missing, or not plain data: the test sees a NameError
        for number, (hidden, code) in enumerate(test.segments):
            failed_hidden = hidden
            if hidden:
                filename = f"<hidden test {test.grade_id}>"  # never in linecache
            else:
                filename = f"<test {test.grade_id} part {number}>"
                linecache.cache[filename] = (len(code), None, code.splitlines(True), filename)
            exec(compile(code, filename, "exec"), namespace)  # noqa: S102
    except SandboxAbort as exc:
        error = exc
    except Exception as exc:  # noqa: BLE001 - any failure of the test code fails the test
        error = exc
    if run.abort and not isinstance(error, SandboxAbort):
        error = SandboxAbort(run.abort)  # swallowed by the test code: still a failure
    entry["failed_part"] = None if error is None else ("hidden" if failed_hidden else "visible")
    if error is None:
        entry.update(points=float(test.points), passed=True, status="passed", message="passed")
    elif isinstance(error, SandboxAbort):
        status = "timeout" if "timed out" in str(error) else "crashed"
        where = "a hidden test" if failed_hidden else "the test"
        entry.update(status=status, message=f"{where} failed: {error}; scored 0")
    else:
        entry.update(message=_format_trusted_error(error, failed_hidden))
    return entry
