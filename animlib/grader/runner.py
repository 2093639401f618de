"""The coordinator: discover submissions, grade them in parallel, record.

Work is cut into one task per submission. A task gets only bytes and plain
data (the source notebooks, that student's files) and returns plain results,
so it runs the same in the coordinator's worker processes (``--workers N``,
one by default: the coordinator itself never runs a test) or on a Dask
distributed cluster (``--scheduler ADDRESS``; there a few tasks travel in one
Dask task, :func:`dask_batches`). Each worker process keeps one
sandbox fork server (NumPy imported once) and runs under the trusted side's
memory limit.

Only the coordinator writes: gradebook first, then the autograded notebook and
feedback, then the journal ``autograded/<student>/<assignment>/.animlib-result.json``
(atomically, last). A rerun skips every submission whose journal matches the
current files (``--resume``, the default) and re-records its grades, so an
interrupted run loses nothing and regrades nothing that was finished.

Start-up overlaps grading: the workers (and their sandboxes) start first, and
one writer thread of the coordinator imports nbgrader, opens the gradebook
(one session for the run) and records results in batches, one transaction
each, while the workers grade. A submission's journal is written only after
the transaction holding its grades has been committed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import numbers
import os
import pathlib
import queue
import re
import sys
import threading
import time
import traceback

from . import gradebook as gbmod
from .engine import GradingLimits, grade_notebook
from .notebook import load_source
from .sandbox import Sandbox, SandboxConfig

__all__ = [
    "CourseConfig",
    "CourseError",
    "ENGINE_VERSION",
    "list_assignments",
    "load_course_config",
    "refuse_name",
    "Task",
    "discover",
    "grade_task",
    "grade_batch_limited",
    "grade_assignment",
]

ENGINE_VERSION = "animlib-grader-1"
JOURNAL = ".animlib-result.json"
#: Most bytes of a submission's other files (data, images, helper modules).
MAX_EXTRA_BYTES = 8 * 1024 * 1024
#: Longest student id or file name accepted (bytes of UTF-8).
MAX_NAME_BYTES = 200
#: Deepest sub-folder of a submission that is read.
MAX_SUBMISSION_DEPTH = 4
#: Longest timestamp.txt read.
MAX_TIMESTAMP_BYTES = 200


@dataclasses.dataclass
class Task:
    """One student's submission, as plain data (picklable, no paths needed)."""

    student: str
    assignment: str
    sources: dict          # notebook name -> source notebook bytes
    notebooks: dict        # notebook name -> submitted bytes or None
    extra_files: dict      # other files of the submission folder
    notes: dict            # notebook name -> [notes about file names]
    timestamp: str | None
    fingerprint: str
    config: dict           # SandboxConfig fields
    limits: dict           # GradingLimits fields


def _fingerprint(sources, notebooks, extra):
    digest = hashlib.sha256(ENGINE_VERSION.encode())
    for group in (sources, notebooks, extra):
        for key in sorted(group):
            digest.update(key.encode("utf-8", "surrogateescape"))
            digest.update(group[key] if group[key] is not None else b"\0missing")
    return digest.hexdigest()


class CourseError(Exception):
    """The course folder, its configuration or the assignment is not usable
    (a one-line message for the instructor; ``animlib grade`` exits 2)."""


@dataclasses.dataclass(frozen=True)
class CourseConfig:
    """What ``animlib grade`` reads from the course's ``nbgrader_config.py``
    (nbgrader's defaults where a setting is absent)."""

    root: str
    source_directory: str = "source"
    submitted_directory: str = "submitted"
    autograded_directory: str = "autograded"
    feedback_directory: str = "feedback"
    release_directory: str = "release"
    ignore: tuple = (".ipynb_checkpoints", "*.pyc", "__pycache__", "feedback")
    exclude_overwriting: dict = dataclasses.field(default_factory=dict)
    execute_timeout: float | None = None
    config: object = None  # the traitlets Config (for nbgrader's own plugins)


def _config_value(section, key, default):
    try:
        if key in section:
            return section[key]
    except TypeError:
        pass
    return default


def load_course_config(course):
    """Read ``nbgrader_config.py`` of the course (with traitlets, as nbgrader does).

    Raises
    ------
    CourseError
        If the folder has no ``nbgrader_config.py`` or it cannot be read.
    """
    course = pathlib.Path(course)
    path = course / "nbgrader_config.py"
    if not path.is_file():
        raise CourseError(f"{course} has no nbgrader_config.py: run from the course root or "
                          "pass --course DIR")
    from traitlets.config.loader import PyFileConfigLoader

    try:
        config = PyFileConfigLoader(path.name, path=str(course)).load_config()
    except Exception as exc:  # noqa: BLE001 - the instructor's file
        raise CourseError(f"{path} cannot be read: {type(exc).__name__}: {exc}") from None
    cd = config.CourseDirectory
    timeout = _config_value(config.Execute, "timeout", None)
    exclude = _config_value(config.Autograde, "exclude_overwriting", {})
    return CourseConfig(
        root=str(course),
        source_directory=str(_config_value(cd, "source_directory", "source")),
        submitted_directory=str(_config_value(cd, "submitted_directory", "submitted")),
        autograded_directory=str(_config_value(cd, "autograded_directory", "autograded")),
        feedback_directory=str(_config_value(cd, "feedback_directory", "feedback")),
        release_directory=str(_config_value(cd, "release_directory", "release")),
        ignore=tuple(_config_value(cd, "ignore", CourseConfig.ignore)),
        exclude_overwriting=dict(exclude) if isinstance(exclude, dict) else {},
        execute_timeout=float(timeout) if isinstance(timeout, (int, float)) and timeout > 0
        else None,
        config=config)


def list_assignments(course, config=None):
    """Assignments of the course: folders of the source directory with notebooks."""
    config = config or load_course_config(course)
    folder = pathlib.Path(course) / config.source_directory
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if p.is_dir() and any(p.glob("*.ipynb")))


def _source_files(course, assignment, config=None):
    try:
        config = config or load_course_config(course)
        source_directory = config.source_directory
    except CourseError:
        source_directory = "solutions"
    folder = pathlib.Path(course) / source_directory / assignment
    files = {p.stem: p.read_bytes() for p in sorted(folder.glob("*.ipynb"))}
    if not files:
        known = list_assignments(course, config) if config else []
        raise CourseError(f"no assignment {assignment!r} in {folder.parent} (assignments: "
                          f"{', '.join(known) or 'none'})")
    return files


_AUTOTEST = re.compile(r"^\s*###\s*(HASHED\s+)?AUTOTEST\b", re.M)


def _expand_autotests(db_path, assignment, sources):
    """Test cells with nbgrader's ``### AUTOTEST`` / ``### HASHED AUTOTEST`` directives
    are taken as ``nbgrader generate_assignment`` expanded them (nbgrader's own
    InstantiateTests with the course's autotests.yml): from the cell sources it
    stored in the gradebook.

    Raises
    ------
    CourseError
        If a directive has no expanded copy in the gradebook.
    """
    out = {}
    for name, data in sources.items():
        nb = json.loads(data.decode("utf-8"))
        wanted = []
        for cell in nb.get("cells", []):
            text = cell.get("source", "")
            text = "".join(text) if isinstance(text, list) else str(text)
            meta = cell.get("metadata", {}).get("nbgrader", {})
            if meta.get("grade") and not meta.get("solution") and _AUTOTEST.search(text):
                wanted.append(cell)
        if not wanted:
            out[name] = data
            continue
        stored = {}
        try:
            import sqlite3

            con = sqlite3.connect(f"file:{db_path}?mode=ro", uri=True)
            try:
                stored = dict(con.execute(
                    "SELECT c.name, c.source FROM source_cell c JOIN notebook n ON "
                    "c.notebook_id = n.id JOIN assignment a ON n.assignment_id = a.id "
                    "WHERE a.name = ? AND n.name = ?", (assignment, name)).fetchall())
            finally:
                con.close()
        except Exception:  # noqa: BLE001 - no gradebook yet
            stored = {}
        for cell in wanted:
            gid = cell["metadata"]["nbgrader"]["grade_id"]
            text = stored.get(gid)
            if text is None or _AUTOTEST.search(text):
                raise CourseError(f"{name}.ipynb has ### AUTOTEST directives (cell {gid!r}): run "
                                  f"`nbgrader generate_assignment {assignment}` first, which "
                                  "expands them into gradebook.db")
            cell["source"] = text
        out[name] = json.dumps(nb).encode("utf-8")
    return out


def _source_data_files(course, assignment, config):
    """The source folder's other files (nbgrader copies them over the student's,
    except those listed in Autograde.exclude_overwriting)."""
    import fnmatch

    folder = pathlib.Path(course) / config.source_directory / assignment
    exclude = set(config.exclude_overwriting.get(assignment, []))
    out = {}
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        parts = rel.split("/")
        if (path.is_symlink() or not path.is_file() or path.suffix == ".ipynb" or rel in exclude
                or any(fnmatch.fnmatch(part, pat) for part in parts for pat in config.ignore)):
            continue
        out[rel] = path.read_bytes()
    return out


def refuse_name(name):
    """Why a student id or file name cannot be stored, or ``None`` when it can."""
    try:
        encoded = name.encode("utf-8")
    except UnicodeEncodeError:
        return "the name is not valid UTF-8"
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        return "the name contains control characters (newlines, tabs, ...)"
    if len(encoded) > MAX_NAME_BYTES:
        return f"the name is longer than {MAX_NAME_BYTES} bytes"
    if name in (".", "..") or name.startswith("."):
        return "the name starts with a dot"
    return None


def _shown(name):
    return repr(name)[1:-1][:120]


def _scan(dir_fd, prefix, depth, limits, out, notes, budget):
    """Read a submission folder through descriptors, never following a link."""
    import stat

    try:
        entries = sorted(os.listdir(dir_fd))
    except OSError as exc:
        notes.append(f"{prefix or '.'}: cannot be listed ({exc.strerror})")
        return
    for name in entries:
        rel = f"{prefix}{name}"
        why = refuse_name(name)
        if why:
            notes.append(f"file {_shown(rel)} ignored: {why}")
            continue
        try:
            info = os.stat(name, dir_fd=dir_fd, follow_symlinks=False)
        except OSError:
            continue
        if stat.S_ISLNK(info.st_mode):
            out["links"].append(rel)
            continue
        if stat.S_ISDIR(info.st_mode):
            if name in (".ipynb_checkpoints", "__pycache__"):
                continue
            if depth >= MAX_SUBMISSION_DEPTH:
                notes.append(f"folder {_shown(rel)} ignored: nested deeper than "
                             f"{MAX_SUBMISSION_DEPTH} levels")
                continue
            try:
                fd = os.open(name, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW, dir_fd=dir_fd)
            except OSError:
                out["links"].append(rel)
                continue
            try:
                _scan(fd, rel + "/", depth + 1, limits, out, notes, budget)
            finally:
                os.close(fd)
            continue
        if not stat.S_ISREG(info.st_mode):
            out["odd"].append(rel)
            continue
        try:
            fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK, dir_fd=dir_fd)
        except OSError:
            out["links"].append(rel)
            continue
        with os.fdopen(fd, "rb") as handle:
            size = os.fstat(handle.fileno()).st_size
            if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
                out["odd"].append(rel)
                continue
            if rel.endswith(".ipynb") and "/" not in rel:
                if size > limits.max_notebook_bytes:
                    out["oversized"][rel] = size
                    continue
                out["notebooks"][rel[:-6]] = handle.read(limits.max_notebook_bytes + 1)
            elif rel == "timestamp.txt":
                out["timestamp"] = handle.read(MAX_TIMESTAMP_BYTES).decode("utf-8", "replace")
            else:
                if budget[0] + size > MAX_EXTRA_BYTES:
                    notes.append(f"file {_shown(rel)} ignored: the submission's other files "
                                 f"exceed {MAX_EXTRA_BYTES} bytes")
                    continue
                budget[0] += size
                out["files"][rel] = handle.read(size)


def _open_folder(parent_fd, name):
    """``(fd, None)`` or ``(None, why)`` for a folder that must not be a link."""
    import errno

    try:
        return os.open(name, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW, dir_fd=parent_fd), None
    except OSError as exc:
        if exc.errno in (errno.ELOOP, errno.ENOTDIR):
            return None, "link"
        return None, exc.strerror or "cannot be opened"


def _read_submission_folder(root_fd, student, assignment, expected, limits):
    """Everything of one student's submission, read without following links."""
    out = {"notebooks": {}, "files": {}, "links": [], "odd": [], "oversized": {},
           "timestamp": None}
    notes = []
    import stat

    try:
        mode = os.stat(student, dir_fd=root_fd, follow_symlinks=False).st_mode
    except OSError:
        return "missing", out, []
    if not stat.S_ISLNK(mode) and not stat.S_ISDIR(mode):
        return "missing", out, []  # a stray file in submitted/: not a student
    sfd, why = _open_folder(root_fd, student)
    if sfd is None:
        return None, out, [f"submitted/{_shown(student)} is a symbolic link or not a folder "
                           f"({why}); links are never followed: scored 0"]
    try:
        afd, why = _open_folder(sfd, assignment)
        if afd is None:
            if why == "link":
                return None, out, [f"submitted/{_shown(student)}/{assignment} is a symbolic "
                                   "link; links are never followed: scored 0"]
            return "missing", out, []
        try:
            _scan(afd, "", 0, limits, out, notes, [0])
        finally:
            os.close(afd)
        if not out["notebooks"] and not any(str(name).endswith(".ipynb") for name in
                                            [*out["links"], *out["oversized"], *out["odd"]]):
            return "missing", out, []  # as nbgrader: a folder without a notebook is none
    finally:
        os.close(sfd)
    return "ok", out, notes


def _match_notebooks(found, expected, out):
    """Map expected notebook names to submitted ones; other names are listed as ignored.

    As nbgrader, a notebook is the assignment's only under its own name: a renamed
    copy (``p1 (1).ipynb``) is not graded in its place (see :func:`discover`).
    """
    notebooks, notes = {}, {}
    unmatched = [stem for stem in found if stem not in expected]
    for name in expected:
        if name in found:
            notebooks[name] = found[name]
        elif f"{name}.ipynb" in out["links"]:
            notebooks[name] = None
            notes[name] = [f"{name}.ipynb is a symbolic link; links are never followed: "
                           "scored 0"]
        elif f"{name}.ipynb" in out["oversized"]:
            notebooks[name] = None
            notes[name] = [f"{name}.ipynb is {out['oversized'][name + '.ipynb']} bytes, above "
                           f"the limit; not graded (scored 0)"]
        else:
            notebooks[name] = None
            notes[name] = [f"{name}.ipynb was not submitted"]
    return notebooks, notes, [f"{u}.ipynb" for u in unmatched]


def discover(course, assignment, students=None, config=None, limits=None, course_config=None,
             refused=None, sources=None):
    """Build one :class:`Task` per student folder in ``submitted/``.

    Nothing in ``submitted/`` is followed if it is a symbolic link (every level
    is opened with ``O_NOFOLLOW`` relative to its parent's descriptor): a linked
    student folder, assignment folder or notebook scores 0 with a note. Names
    that cannot be stored (not UTF-8, control characters, too long) are
    refused for that student only: ``refused`` (a dict) receives the reasons.
    """
    course = pathlib.Path(course)
    try:
        course_config = course_config or load_course_config(course)
    except CourseError:
        course_config = CourseConfig(root=str(course), source_directory="solutions")
    limits = limits or GradingLimits()
    sources = sources or _source_files(course, assignment, course_config)
    data_files = _source_data_files(course, assignment, course_config)
    refused = refused if refused is not None else {}
    root = course / course_config.submitted_directory
    try:
        root_fd = os.open(root, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
    except OSError:
        return []
    tasks = []
    try:
        names = sorted(os.listdir(root_fd))
        if students:
            names = [n for n in names if n in set(students)]
        for student in names:
            why = refuse_name(student)
            if why:
                refused[_shown(student)] = f"not graded: {why}; rename the folder"
                continue
            state, out, notes = _read_submission_folder(root_fd, student, assignment,
                                                        list(sources), limits)
            if state == "missing":
                continue
            if state is None:
                notebooks = {name: None for name in sources}
                per_nb = {name: list(notes) for name in sources}
                extra, timestamp = {}, None
            else:
                notebooks, per_nb, ignored = _match_notebooks(out["notebooks"], list(sources), out)
                if ignored and not any(f"{name}.ipynb" in out["links"] or f"{name}.ipynb" in out["oversized"]
                                       for name in sources) and all(nb is None for nb in notebooks.values()):
                    # as nbgrader ("No notebooks found"): only notebooks under other names
                    expected = ", ".join(f"{name}.ipynb" for name in sources)
                    refused[_shown(student)] = (
                        f"not graded: none of the assignment's notebooks ({expected}) was submitted, only "
                        f"{', '.join(_shown(n) for n in ignored)}; rename it to the expected name and grade again")
                    continue
                first = next(iter(sources))
                per_nb.setdefault(first, [])
                per_nb[first] += notes
                per_nb[first] += [f"extra notebook {_shown(n)} ignored" for n in ignored]
                per_nb[first] += [f"{_shown(n)} is a symbolic link; links are never followed "
                                  "(ignored)" for n in out["links"]
                                  if not (n.endswith(".ipynb") and n[:-6] in sources)]
                per_nb[first] += [f"{_shown(n)} is not a regular file (ignored)"
                                  for n in out["odd"]]
                extra = dict(out["files"])
                for rel, content in data_files.items():
                    extra[rel] = content  # the source's copy wins, as nbgrader's overwrite
                timestamp = out["timestamp"]
            tasks.append(Task(student=student, assignment=assignment, sources=sources,
                              notebooks=notebooks, extra_files=extra, notes=per_nb,
                              timestamp=timestamp,
                              fingerprint=_fingerprint(sources, notebooks, extra),
                              config=dataclasses.asdict(config or SandboxConfig()),
                              limits=dataclasses.asdict(limits)))
    finally:
        os.close(root_fd)
    return tasks


# ------------------------------------------------------------ worker side
_SANDBOXES = {}


def _worker_sandbox(config):
    key = (os.getpid(), json.dumps(config, sort_keys=True, default=list))
    sandbox = _SANDBOXES.get(key)  # keyed by pid: a forked worker never reuses its parent's
    if sandbox is None:
        cfg = dict(config)
        for field in ("preload", "forbidden_modules"):
            cfg[field] = tuple(cfg[field])
        sandbox = _SANDBOXES[key] = Sandbox(SandboxConfig(**cfg)).start()
        import multiprocessing.util

        # Pool and Dask workers end without running __del__: close explicitly.
        multiprocessing.util.Finalize(sandbox, sandbox.close, exitpriority=10)
    return sandbox


def _responses(source, raw):
    """nbgrader checksums of the student's solution cells (``None`` if absent),
    so the coordinator can tell an unanswered cell (nbgrader's "No response.")."""
    out = {}
    try:
        student = json.loads(raw.decode("utf-8", "replace")) if raw is not None else None
    except ValueError:
        student = None
    cells = {}
    if isinstance(student, dict) and isinstance(student.get("cells"), list):
        for cell in student["cells"]:
            if not isinstance(cell, dict) or not isinstance(cell.get("metadata"), dict):
                continue
            meta = cell["metadata"].get("nbgrader")
            if isinstance(meta, dict) and meta.get("grade_id") is not None:
                cells.setdefault(str(meta["grade_id"]), cell)
    for cell in source.notebook.get("cells", []):
        meta = cell.get("metadata", {}).get("nbgrader", {})
        if not meta.get("solution") or not meta.get("grade_id"):
            continue
        mine = cells.get(str(meta["grade_id"]))
        text = None
        if mine is not None and mine.get("cell_type") == cell.get("cell_type"):
            text = mine.get("source", "")
            text = "".join(text) if isinstance(text, list) else str(text)
        out[str(meta["grade_id"])] = None if text is None else gbmod.nbgrader_checksum(
            text, cell.get("cell_type"), meta)
    return out


def grade_task(task):
    """Grade one submission (runs on a worker); returns plain results."""
    started = time.monotonic()
    cpu = time.thread_time()
    try:
        results, files = {}, {}
        for name, source_bytes in task.sources.items():
            source = load_source(json.loads(source_bytes.decode("utf-8")), name=name)
            config = dict(task.config)
            config["forbidden_modules"] = list(dict.fromkeys(
                list(config["forbidden_modules"]) + list(source.forbidden_modules)))
            sandbox = _worker_sandbox(config)
            result = grade_notebook(source, task.notebooks.get(name), sandbox=sandbox,
                                    extra_files=task.extra_files,
                                    limits=GradingLimits(**task.limits), notebook_name=name,
                                    student_id=task.student)
            result["notes"] = task.notes.get(name, []) + result["notes"]
            result["responses"] = _responses(source, task.notebooks.get(name))
            results[name] = result
            # Render the files here, in the worker; the coordinator only writes them.
            # As nbgrader: no autograded notebook for a notebook not submitted.
            if task.notebooks.get(name) is not None:
                files[f"autograded/{name}.ipynb"] = gbmod.render_autograded(
                    source, task.notebooks.get(name), result)
            for fname, text in gbmod.render_feedback(task.student, task.assignment,
                                                     result).items():
                files[f"feedback/{fname}"] = text
        return {"student": task.student, "ok": True, "results": results, "files": files,
                "fingerprint": task.fingerprint, "seconds": time.monotonic() - started,
                "cpu": time.thread_time() - cpu, "worker": os.getpid()}
    except Exception as exc:  # noqa: BLE001 - an infrastructure failure, not the student's
        return {"student": task.student, "ok": False, "fingerprint": task.fingerprint,
                "error": "".join(traceback.format_exception(exc))[-4000:],
                "seconds": time.monotonic() - started}


def _lower_address_space(limit):
    """Lower this process's soft RLIMIT_AS to ``limit`` bytes (never above the hard
    limit nor above the current soft one); return the previous soft limit."""
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = int(limit)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    if soft != resource.RLIM_INFINITY:
        limit = min(limit, soft)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    return soft


_LIMIT_LOCK = threading.Lock()
_LIMIT_STATE = {"holders": 0, "previous": None}


class _TrustedMemoryLimit:
    """The trusted side's address-space limit while a task runs in a process that
    is not ours (a Dask worker): set on entry, the previous soft limit restored
    when the last concurrent task leaves (RLIMIT_AS is per process, and a Dask
    worker may run several tasks in threads)."""

    def __init__(self, limit):
        self.limit = limit

    def __enter__(self):
        if self.limit:
            with _LIMIT_LOCK:
                previous = _lower_address_space(self.limit)
                if _LIMIT_STATE["holders"] == 0:
                    _LIMIT_STATE["previous"] = previous
                _LIMIT_STATE["holders"] += 1
        return self

    def __exit__(self, *exc):
        if self.limit:
            import resource

            with _LIMIT_LOCK:
                _LIMIT_STATE["holders"] -= 1
                if _LIMIT_STATE["holders"] == 0:
                    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
                    resource.setrlimit(resource.RLIMIT_AS, (_LIMIT_STATE["previous"], hard))
        return False


def grade_batch_limited(tasks, trusted_memory_bytes=None):
    """:func:`grade_task` on each of ``tasks`` in turn, under the trusted side's
    memory limit (a Dask task: one list of outcomes, in the order of ``tasks``):
    the worker's address space is limited to ``trusted_memory_bytes`` while it grades."""
    with _TrustedMemoryLimit(trusted_memory_bytes):
        return [grade_task(task) for task in tasks]


def _pool_init(trusted_memory_bytes=None):
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if trusted_memory_bytes:
        # The trusted side's own limit: a test that a reply makes broadcast into a
        # huge array raises MemoryError here instead of taking the machine down.
        _lower_address_space(trusted_memory_bytes)


# ------------------------------------------------------------ coordinator
def _journal_path(course, student, assignment, config=None):
    folder = config.autograded_directory if config else "autograded"
    return pathlib.Path(course) / folder / student / assignment / JOURNAL


def _load_journal(path):
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _write_outputs(course, task, outcome, config=None):
    """The autograded notebooks and feedback, the submission's files, then
    (synced, last) the journal."""
    course = pathlib.Path(course)
    folders = {"autograded": config.autograded_directory if config else "autograded",
               "feedback": config.feedback_directory if config else "feedback"}
    for relative, text in outcome["files"].items():
        kind, _, fname = relative.partition("/")
        if kind not in folders or "/" in fname or fname.startswith("."):
            continue
        gbmod.atomic_write(course / folders[kind] / task.student / task.assignment / fname, text,
                           sync=False)
    # As nbgrader autograde: the submission's other files (and the source's
    # copies of the data files) and timestamp.txt next to the autograded notebook.
    base = course / folders["autograded"] / task.student / task.assignment
    for rel, content in (task.extra_files or {}).items():
        parts = pathlib.PurePosixPath(rel).parts
        if not parts or parts[0] in ("/", "..") or ".." in parts or rel.endswith(".ipynb"):
            continue
        gbmod.atomic_write(base.joinpath(*parts), content, sync=False)
    if task.timestamp is not None:
        gbmod.atomic_write(base / "timestamp.txt", task.timestamp, sync=False)
    journal = {"engine": ENGINE_VERSION, "fingerprint": task.fingerprint,
               "student": task.student, "assignment": task.assignment,
               "results": outcome["results"]}
    gbmod.atomic_write(_journal_path(course, task.student, task.assignment, config),
                       json.dumps(journal, indent=1))


class _LatePlugin:
    """nbgrader's ``AssignLatePenalties`` (its ``plugin_inst`` decides a late
    notebook's penalty), made on first use: most runs have no late submission.

    An ``AssignLatePenalties.plugin_class`` names a module of the course folder
    (``late_plugin.Blarg``), which nbgrader finds because it puts its working
    directory, the course root, on ``sys.path``; so does this, while the plugin is
    made (the course root is the instructor's, as its ``nbgrader_config.py``).
    """

    def __init__(self, config, course=None):
        self.config = config
        self.course = course
        self._plugin = None

    @property
    def plugin_inst(self):
        if self._plugin is None:
            from nbgrader.preprocessors import AssignLatePenalties

            root = str(pathlib.Path(self.course).resolve()) if self.course is not None else None
            if root is not None:
                sys.path.insert(0, root)
            try:
                pre = (AssignLatePenalties(config=self.config) if self.config is not None
                       else AssignLatePenalties())
                pre.init_plugin()
            finally:
                if root is not None:
                    sys.path.remove(root)
            self._plugin = pre.plugin_inst
        return self._plugin


class _Writer(threading.Thread):
    """The coordinator's only writer of the gradebook, autograded/, feedback/ and journals.

    Runs in a thread so that importing nbgrader and opening the gradebook
    (seconds) overlap the workers' grading. It takes what arrives in its queue
    within ``linger`` seconds of the first item (up to ``batch`` items; a commit
    costs as much as recording several submissions), records all of it in one
    transaction, and
    only after the commit writes those submissions' files and journals. Batches
    hold at most 16 submissions: whatever is still queued when the last result
    arrives is recorded after it, on one core, while every worker is idle (with
    64, a class of 100 on two workers ended with half a second of that; with 16,
    0.08 s, for the same recording CPU). If a
    batch fails, each of its submissions is recorded in a transaction of its
    own, so one student's failure never discards another's grades (the failed
    ones land in ``failed``). ``close()`` records everything queued so far.
    nbgrader's session is thread-local: every gradebook call happens here.
    """

    def __init__(self, course, assignment, db_url, sources, batch=16, config=None, linger=2.0):
        super().__init__(name="animlib-gradebook-writer", daemon=True)
        self.course, self.assignment, self.db_url = course, assignment, db_url
        self.sources, self.batch, self.linger = sources, batch, linger
        self.config = config
        self.queue = queue.Queue()
        self.error = None
        self.failed = {}
        self.penalties = {}
        self.timings = {"batches": 0, "record_cpu": 0.0, "record_seconds": 0.0}

    def put(self, task, outcome=None, results=None):
        """Queue a graded ``outcome`` (recorded and written) or a journaled
        submission's ``results`` (recorded only)."""
        if self.error is not None:
            raise RuntimeError("the gradebook writer failed") from self.error
        self.queue.put((task, outcome, results))

    def close(self, check=True):
        """Record and write everything queued, then stop; re-raise a writer error."""
        self.queue.put(None)
        self.join()
        if check and self.error is not None:
            raise RuntimeError("the gradebook writer failed") from self.error

    def _late_plugin(self):
        return _LatePlugin(self.config.config if self.config is not None else None, self.course)

    def _record(self, book, items, late):
        penalties = gbmod.record_batch(book, self.assignment, [
            (task.student, outcome["results"] if outcome else results, task.timestamp)
            for task, outcome, results in items], late=late)
        self.penalties.update(penalties or {})

    def run(self):
        interval = None
        try:
            # While this thread imports nbgrader and records (CPU-bound), the main
            # thread, woken by a worker's result, would wait up to the switch
            # interval (5 ms) for the GIL before handing that worker its next task.
            interval = sys.getswitchinterval()
            sys.setswitchinterval(min(interval, 5e-4))
            _import_nbgrader()
            _silence_sqlalchemy()  # here: importing SQLAlchemy delays no worker
            gbmod.ensure_assignment(self.db_url, self.assignment, self.sources)
            from nbgrader.api import Gradebook

            late = self._late_plugin()

            self.timings["startup_cpu"] = time.thread_time()
            self.timings["ready"] = time.monotonic()
            with Gradebook(self.db_url) as book:
                done = False
                while not done:
                    items = [self.queue.get()]
                    # Linger: a commit (and its fsync) and reloading nbgrader's
                    # objects after it cost as much as recording several
                    # submissions, so wait a little for more before committing.
                    deadline = time.monotonic() + self.linger
                    while len(items) < self.batch and items[-1] is not None:
                        try:
                            items.append(self.queue.get(
                                timeout=max(0.0, deadline - time.monotonic())))
                        except queue.Empty:
                            break
                    done = None in items
                    items = [item for item in items if item is not None]
                    if not items:
                        continue
                    started, wall = time.thread_time(), time.monotonic()
                    try:
                        self._record(book, items, late)
                        recorded = items
                    except Exception:  # noqa: BLE001 - retry one student at a time
                        recorded = []
                        for item in items:
                            try:
                                self._record(book, [item], late)
                                recorded.append(item)
                            except Exception as exc:  # noqa: BLE001 - that student only
                                self.failed[item[0].student] = (
                                    f"the grades could not be recorded: {type(exc).__name__}: "
                                    f"{str(exc).splitlines()[0][:300] if str(exc) else ''}")
                    for task, outcome, _ in recorded:  # committed: now files, journal last
                        if outcome is not None:
                            try:
                                _write_outputs(self.course, task, outcome, self.config)
                            except OSError as exc:
                                self.failed[task.student] = (
                                    f"the autograded files could not be written: {exc}")
                    self.timings["batches"] += 1
                    self.timings["record_cpu"] += time.thread_time() - started
                    self.timings["record_seconds"] += time.monotonic() - wall
        except BaseException as exc:  # noqa: BLE001 - handed to the coordinator
            self.error = exc
        finally:
            self.timings["cpu"] = time.thread_time()
            if interval is not None:
                sys.setswitchinterval(interval)


def _outputs_present(course, task, results, config=None):
    """The autograded notebooks and feedback of a journaled submission exist."""
    base = pathlib.Path(course)
    auto = config.autograded_directory if config else "autograded"
    feed = config.feedback_directory if config else "feedback"
    for name in results:
        paths = [base / feed / task.student / task.assignment / f"{name}.json"]
        if task.notebooks.get(name) is not None:  # none for a notebook not submitted
            paths.append(base / auto / task.student / task.assignment / f"{name}.ipynb")
        for path in paths:
            try:
                if path.stat().st_size == 0:
                    return False
            except OSError:
                return False
    return True


def _worker_main(conn, trusted_memory_bytes):
    """A pool worker: grade the tasks it is sent, in order, until it receives ``None``.

    A reader thread takes tasks off the pipe as they come (the coordinator sends
    the next one ahead, so the worker never waits for it between submissions,
    and neither side can block the other with a large message)."""
    _pool_init(trusted_memory_bytes)
    inbox = queue.Queue()

    def reader():
        while True:
            try:
                task = conn.recv()
            except (EOFError, OSError):
                task = None
            inbox.put(task)
            if task is None:
                return

    threading.Thread(target=reader, name="animlib-worker-inbox", daemon=True).start()
    while True:
        task = inbox.get()
        if task is None:
            return
        conn.send(grade_task(task))


class _Pool:
    """Worker processes that survive each other's deaths.

    ``multiprocessing.Pool`` waits forever for a task whose worker was killed
    (OOM killer, SIGKILL). Here each worker has its own pipe; the coordinator
    waits on the pipes and the processes' sentinels together, so a dead
    worker's submission is reported failed with the reason, a new worker takes
    its place, and the batch finishes. A worker that holds one task longer than
    ``task_seconds`` is killed the same way.
    """

    def __init__(self, workers, trusted_memory_bytes=None, task_seconds=None):
        import multiprocessing

        # fork: a worker starts in milliseconds and imports nothing again; it
        # never touches the coordinator's gradebook (forked before it exists and
        # before the writer thread starts). Replacements are spawned (a thread
        # runs by then, and forking it could copy a held lock).
        self._fork = multiprocessing.get_context("fork")
        self._spawn = multiprocessing.get_context("spawn")
        self.memory = trusted_memory_bytes
        self.task_seconds = task_seconds
        self.depth = 2  # tasks in flight per worker: the one graded and the next
        self.workers = [self._start(self._fork) for _ in range(workers)]

    def _start(self, ctx):
        parent, child = ctx.Pipe()
        proc = ctx.Process(target=_worker_main, args=(child, self.memory), daemon=True)
        proc.start()
        child.close()
        return {"proc": proc, "conn": parent, "tasks": [], "since": None}

    def run(self, tasks):
        from multiprocessing.connection import wait

        todo = list(tasks)[::-1]
        busy = 0
        try:
            while todo or busy:
                # Every worker one task in hand first; then, while there are more
                # tasks than workers, the next one queued (never at the tail, where
                # it could wait behind a slow submission while others idle).
                for level in range(1, self.depth + 1):
                    for index in range(len(self.workers)):
                        worker = self.workers[index]
                        if not todo or len(worker["tasks"]) >= level or (
                                level > 1 and len(todo) <= len(self.workers)):
                            continue
                        task = todo.pop()
                        try:
                            worker["conn"].send(task)
                        except (OSError, ValueError):  # died idle: replace it, send later
                            todo.append(task)
                            if not worker["tasks"]:
                                worker["proc"].join(5)
                                worker["conn"].close()
                                self.workers[index] = self._start(self._spawn)
                            continue
                        if not worker["tasks"]:
                            worker["since"] = time.monotonic()
                        worker["tasks"].append(task)
                        busy += 1
                handles = {}
                for worker in self.workers:
                    if worker["tasks"]:
                        handles[worker["conn"]] = worker
                        handles[worker["proc"].sentinel] = worker
                ready = wait(list(handles), timeout=1.0)
                for index, worker in enumerate(list(self.workers)):
                    if not worker["tasks"]:
                        continue
                    outcome = None
                    if worker["conn"] in ready:
                        try:
                            outcome = worker["conn"].recv()
                        except (EOFError, OSError):
                            outcome = None
                    overdue = (self.task_seconds is not None
                               and time.monotonic() - worker["since"] > self.task_seconds)
                    if outcome is None and (worker["proc"].sentinel in ready or overdue
                                            or not worker["proc"].is_alive()):
                        if overdue and worker["proc"].is_alive():
                            worker["proc"].kill()
                        worker["proc"].join(5)
                        task, queued = worker["tasks"][0], worker["tasks"][1:]
                        busy -= 1 + len(queued)
                        todo.extend(reversed(queued))  # not started: graded by another
                        worker["conn"].close()
                        self.workers[index] = self._start(self._spawn)
                        yield task, {"student": task.student, "ok": False,
                                     "fingerprint": task.fingerprint,
                                     "error": _death_message(worker["proc"], overdue,
                                                             self.task_seconds)}
                        continue
                    if outcome is not None:
                        task = worker["tasks"].pop(0)
                        worker["since"] = time.monotonic()  # the next one has started
                        busy -= 1
                        yield task, outcome
        finally:
            self.close()

    def close(self):
        for worker in self.workers:
            try:
                worker["conn"].send(None)
            except (OSError, ValueError):
                pass
        for worker in self.workers:
            worker["proc"].join(10)
            if worker["proc"].is_alive():
                worker["proc"].kill()
                worker["proc"].join()
        self.workers = []


def _death_message(proc, overdue, limit):
    import signal

    if overdue:
        return (f"the grading worker spent more than {limit:g} s on this submission and was "
                "stopped; the rest of the batch went on")
    code = proc.exitcode
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = str(-code)
        hint = " (the OOM killer or a memory limit?)" if name == "SIGKILL" else ""
        return (f"the grading worker (pid {proc.pid}) was killed by {name}{hint} while grading "
                "this submission; the rest of the batch went on")
    return (f"the grading worker (pid {proc.pid}) ended with exit code {code} while grading "
            "this submission")


def _iter_pool(tasks, workers, trusted_memory_bytes=None, task_seconds=None):
    """Start the workers now; return the results' iterator."""
    pool = _Pool(workers, trusted_memory_bytes, task_seconds)
    return pool.run(tasks)


def _dask_failure(exc, alone=False):
    """The instructor's note for a Dask task that raised instead of returning."""
    if type(exc).__name__ == "KilledWorker":
        return ("not graded: the Dask worker process grading this submission died (killed: "
                "the OOM killer or a memory limit?), also when it was graded again alone "
                "after the batch (and on the scheduler's own retries, "
                "distributed.scheduler.allowed-failures); the rest of the batch went on and "
                f"the next run retries it ({type(exc).__name__}: {str(exc)[:300]})")
    return (f"not graded: the Dask task failed ({type(exc).__name__}: {str(exc)[:300]}); the "
            "rest of the batch went on and the next run retries it")


DASK_BATCH_MAX = 8
"""Most submissions in one Dask task (see :func:`dask_batches`)."""
DASK_BATCH_SPREAD = 4
"""A Dask batch holds at most 1 / (this x the cluster's threads) of what is left."""
DASK_NO_WORKER_SECONDS = 300.0
"""A run whose Dask cluster has had no worker this long fails what is left."""
_DASK_POLL_SECONDS = 5.0


def dask_batches(n, slots, most=DASK_BATCH_MAX, spread=DASK_BATCH_SPREAD):
    """Sizes of the Dask tasks for ``n`` submissions on ``slots`` worker threads.

    Guided self-scheduling: each batch takes ``ceil(left / (spread * slots))``
    of the submissions left, at least one and at most ``most``. A Dask task
    costs about 7 ms of CPU (client, scheduler and worker: about as much as
    grading a short submission takes on the trusted side), so the first
    batches are large; the last ones hold one submission each, so that no
    worker waits long at the end for another's batch.

    Parameters
    ----------
    n : int
        Submissions, >= 0.
    slots : int
        Threads of the cluster's workers (one submission each at a time), >= 1.
    most, spread : int
        :data:`DASK_BATCH_MAX` and :data:`DASK_BATCH_SPREAD` by default, >= 1.

    Returns
    -------
    list of int
        Positive sizes, in order, summing to ``n``.

    Raises
    ------
    ValueError
        If an argument is not an integer in its range; the message names it.

    Examples
    --------
    >>> dask_batches(20, 2)
    [3, 3, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1]
    """
    for name, value, low in (("n", n, 0), ("slots", slots, 1), ("most", most, 1),
                             ("spread", spread, 1)):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
            raise ValueError(f"Expected `{name}` to be an integer >= {low}, got {value!r}")
    sizes, left = [], int(n)
    while left > 0:
        size = min(most, max(1, -(-left // (spread * slots))))
        sizes.append(size)
        left -= size
    return sizes


def _iter_dask(tasks, scheduler, trusted_memory_bytes=None, no_worker_seconds=None):
    """The submissions in Dask tasks of :func:`dask_batches` sizes.

    When a worker dies, the scheduler fails every task it held (``KilledWorker``,
    once they have been on ``allowed-failures + 1`` dying workers), including a
    task merely queued there next to the one that killed it. So every
    submission of a task failed that way is graded again after the batch,
    alone (one at a time, nothing else on the cluster from this run): only a
    submission that kills its worker by itself is reported failed, with a
    note; the others are graded. A cluster with no worker for
    ``no_worker_seconds`` (:data:`DASK_NO_WORKER_SECONDS` by default) fails
    what is left of the run, with a note, instead of waiting for ever. The
    first item yielded is ``None``, once every task has been submitted.
    """
    from distributed import Client, wait

    no_worker_seconds = DASK_NO_WORKER_SECONDS if no_worker_seconds is None else no_worker_seconds
    client = scheduler if hasattr(scheduler, "submit") else Client(scheduler)
    try:
        def submit(batch, attempt):
            digest = hashlib.sha256()
            for t in batch:
                digest.update(t.student.encode("utf-8", "surrogateescape") + b"\0")
                digest.update(t.fingerprint.encode("ascii") + b"\0")
            key = f"animlib-grade-{len(batch)}-{digest.hexdigest()[:16]}"
            key += f"-alone{attempt}" if attempt else ""
            return client.submit(grade_batch_limited, batch, trusted_memory_bytes, key=key,
                                 pure=False)

        def failed(batch, note):
            return [(t, {"student": t.student, "ok": False, "fingerprint": t.fingerprint,
                         "error": note}) for t in batch]

        gone = []  # the note, once the cluster has had no worker for too long

        def run(pending, alone):
            """Yield (task, outcome) as the futures in ``pending`` finish; return
            the tasks of futures whose workers died (``KilledWorker``)."""
            killed, idle_since = [], None
            while pending:
                try:
                    done, _ = wait(list(pending), timeout=_DASK_POLL_SECONDS,
                                   return_when="FIRST_COMPLETED")
                except TimeoutError:  # distributed.wait raises when nothing finished
                    done = ()
                if not done:
                    if client.nthreads():
                        idle_since = None
                    elif idle_since is None:
                        idle_since = time.monotonic()
                    elif time.monotonic() - idle_since > no_worker_seconds:
                        gone.append("not graded: the Dask cluster had no worker for "
                                    f"{no_worker_seconds:g} s, so the run stopped waiting for it; "
                                    "the next run retries it")
                        for future in list(pending):
                            batch = pending.pop(future)
                            future.release()
                            yield from failed(batch, gone[0])
                    continue
                for future in done:
                    batch = pending.pop(future)
                    try:
                        outcomes = future.result()
                    except Exception as exc:  # noqa: BLE001 - a worker died or the task failed
                        if type(exc).__name__ == "KilledWorker" and not alone:
                            killed.extend(batch)
                        else:
                            yield from failed(batch, _dask_failure(exc, alone))
                        continue
                    finally:
                        future.release()
                    yield from zip(batch, outcomes)
            return killed

        slots = sum(client.nthreads().values()) or 1
        pending, at = {}, 0
        for size in dask_batches(len(tasks), slots):
            batch = list(tasks[at:at + size])
            at += size
            pending[submit(batch, 0)] = batch
        yield None  # submitted: the caller primes this before its writer thread starts
        again = yield from run(pending, False)
        for attempt, task in enumerate(again, start=1):
            if gone:  # no worker to regrade it on either: no second wait
                yield from failed([task], gone[0])
                continue
            yield from run({submit([task], attempt): [task]}, True)
    finally:
        if client is not scheduler:
            client.close()


def _stand_in(name, functions):
    """Put a stand-in for the module ``name`` in ``sys.modules``; return it (or ``None``).

    Each of ``functions`` imports the real module on its first call and calls the real
    function; any other attribute (``from name import other``) imports the real module
    at once (PEP 562), so a caller that needs more than ``functions`` cannot tell. The
    caller removes the stand-in from ``sys.modules`` afterwards (later importers get the
    real module; the stand-in's functions stay usable). ``None`` when the module is
    imported already or not installed (only its top-level package is looked up, which
    imports nothing).
    """
    import importlib
    import importlib.util
    import types

    top = name.partition(".")[0]
    if name in sys.modules or top in sys.modules:
        return None
    try:
        if importlib.util.find_spec(top) is None:
            return None
    except (ImportError, ValueError):
        return None
    stub = types.ModuleType(name)
    stub.__animlib_stand_in__ = True
    lock = threading.Lock()

    def real():
        with lock:
            if sys.modules.get(name) is stub:
                del sys.modules[name]
            return importlib.import_module(name)

    def deferred(function):
        def call(*args, **kwargs):
            target = getattr(real(), function)
            setattr(stub, function, target)
            return target(*args, **kwargs)
        call.__name__ = call.__qualname__ = function
        return call

    def other(attribute):
        if attribute.startswith("__"):  # the import system's probes (__path__, ...)
            raise AttributeError(attribute)
        return getattr(real(), attribute)

    for function in functions:
        setattr(stub, function, deferred(function))
    stub.__getattr__ = other
    sys.modules[name] = stub
    return stub


def _lazy_rfc3987_syntax():
    """Defer ``rfc3987_syntax`` until it is used; return the stand-in (or ``None``).

    nbgrader imports nbformat, which imports jsonschema, which imports
    ``rfc3987_syntax`` for its ``iri`` format check; that module builds a Lark
    grammar at import, about a second of CPU at every start of the coordinator,
    for a check neither nbformat nor nbgrader makes.
    """
    if "jsonschema" in sys.modules:
        return None
    return _stand_in("rfc3987_syntax", ["is_valid_syntax"])


def _lazy_archive_util():
    """Defer ``setuptools.archive_util`` (and with it setuptools and pkg_resources,
    about 0.12 s of CPU at every start of the coordinator): ``nbgrader.utils`` imports
    its unpacking functions, which only ``nbgrader zip_collect`` calls."""
    if "nbgrader.utils" in sys.modules:
        return None
    return _stand_in("setuptools.archive_util", ["unpack_archive", "unpack_tarfile",
                                                 "unpack_zipfile"])


def _nbgrader_package_on_demand():
    """Put the ``nbgrader`` package in ``sys.modules`` without running its
    ``__init__`` yet (which loads its Jupyter server extensions: jupyter_server,
    tornado's web stack, every app; a third of nbgrader's import time, none of it
    needed to record grades). Its submodules import as usual; the first access
    to any other attribute of the package runs the real ``__init__`` (PEP 562),
    so nothing that expects it can tell."""
    import importlib.util

    if "nbgrader" in sys.modules:
        return
    spec = importlib.util.find_spec("nbgrader")
    if spec is None or spec.loader is None or not hasattr(spec.loader, "get_code"):
        return
    import pkgutil

    module = importlib.util.module_from_spec(spec)
    lock = threading.Lock()
    submodules = {info.name for info in pkgutil.iter_modules(spec.submodule_search_locations)}

    def complete(name):
        if name in submodules and f"nbgrader.{name}" not in sys.modules:
            # `from . import utils`: the import system asks the package first
            raise AttributeError(name)
        with lock:
            if module.__dict__.get("__getattr__") is complete:
                del module.__dict__["__getattr__"]
                exec(spec.loader.get_code("nbgrader"), module.__dict__)  # noqa: S102
        try:
            return module.__dict__[name]
        except KeyError:
            raise AttributeError(f"module 'nbgrader' has no attribute {name!r}") from None

    module.__getattr__ = complete
    sys.modules["nbgrader"] = module


def _import_nbgrader():
    """Import nbgrader's gradebook API (about a second of CPU: done by the writer
    thread while the workers grade)."""
    stubs = [stub for stub in (_lazy_rfc3987_syntax(), _lazy_archive_util()) if stub is not None]
    try:
        _nbgrader_package_on_demand()
        import nbgrader.api  # noqa: F401
    finally:
        for stub in stubs:
            if sys.modules.get(stub.__name__) is stub:
                del sys.modules[stub.__name__]  # later importers get the real module


def _alembic_on_path():
    """nbgrader's gradebook runs ``alembic`` from PATH: put the venv's bin first."""
    import shutil

    if shutil.which("alembic") is None:
        bindir = os.path.dirname(sys.executable)
        os.environ["PATH"] = bindir + os.pathsep + os.environ.get("PATH", "")


def _silence_sqlalchemy():
    """nbgrader's gradebook triggers SQLAlchemy SAWarnings on every run: not ours to fix."""
    import warnings

    try:
        from sqlalchemy.exc import SAWarning
    except ImportError:
        return
    warnings.filterwarnings("ignore", category=SAWarning)


#: Default memory limit of a trusted worker process (bytes of address space).
TRUSTED_MEMORY_BYTES = 8 * 1024**3


def grade_assignment(course, assignment, *, workers=1, scheduler=None, students=None,
                     resume=True, db_url=None, config=None, limits=None, progress=True,
                     stream=None, allow_weak_isolation=False,
                     trusted_memory_bytes=TRUSTED_MEMORY_BYTES):
    """Grade every submission of ``assignment`` under the course folder.

    Parameters
    ----------
    course : path
        The course root (holds ``nbgrader_config.py``, the source folder,
        ``submitted/``, ``gradebook.db``).
    workers : int
        Worker processes on this machine (at least one: the coordinator never
        runs a test itself).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (or client); overrides ``workers``.
    students : list of str, optional
        Grade only these students.
    resume : bool
        Skip submissions whose journal matches (``False``: regrade all).
    limits : GradingLimits, optional
        By default nbgrader's ``Execute.timeout`` (if set) is the cell and test limit.
    allow_weak_isolation : bool
        Grade even where bubblewrap cannot isolate the student's code (the
        fallback: audit hook and rlimits only). Refused otherwise.
    trusted_memory_bytes : int or None
        Address-space limit (bytes) of the trusted side in every mode: each pool
        worker process (``workers >= 1``), and a Dask worker process while it
        grades (its previous limit restored afterwards). ``None``: no limit.

    Returns
    -------
    dict
        ``graded``, ``skipped``, ``failed`` (student -> error), ``refused``
        (name -> why), ``scores`` and ``late_penalties``.

    Raises
    ------
    CourseError
        For a course without ``nbgrader_config.py`` or an unknown assignment.
    IsolationError
        Without bubblewrap, unless ``allow_weak_isolation``.
    """
    from .sandbox import IsolationError, bwrap_available

    t0, cpu0 = time.monotonic(), time.process_time()
    course = pathlib.Path(course).resolve()
    course_config = load_course_config(course)
    config = config or SandboxConfig()
    if config.isolation != "bwrap" and not bwrap_available():
        if not allow_weak_isolation:
            raise IsolationError(
                "bubblewrap (bwrap) cannot isolate student code on this machine: install it "
                "(tools/system-deps.sh) or, accepting that student code then runs with the "
                "audit hook and rlimits only, pass --allow-unisolated-student-code")
        config = dataclasses.replace(config, isolation="fallback")
    if limits is None:
        timeout = course_config.execute_timeout
        limits = GradingLimits(cell_timeout=timeout, test_timeout=timeout) if timeout else \
            GradingLimits()
    _alembic_on_path()
    db_url = db_url or f"sqlite:///{course / 'gradebook.db'}"
    refused = {}
    sources_raw = _source_files(course, assignment, course_config)
    if db_url.startswith("sqlite:///"):
        sources_raw = _expand_autotests(db_url[len("sqlite:///"):], assignment, sources_raw)
    tasks = discover(course, assignment, students, config, limits, course_config, refused,
                     sources_raw)
    sources = {name: json.loads(data.decode("utf-8")) for name, data in sources_raw.items()}
    summary = {"graded": [], "skipped": [], "failed": {}, "refused": refused, "scores": {},
               "late_penalties": {}}
    todo, finished = [], []
    for task in tasks:
        bad = gbmod.invalid_timestamp(task.timestamp)
        if bad:
            summary["failed"][task.student] = bad
            continue
        journal = (_load_journal(_journal_path(course, task.student, assignment, course_config))
                   if resume else None)
        if (journal and journal.get("fingerprint") == task.fingerprint and journal.get("results")
                and _outputs_present(course, task, journal["results"], course_config)):
            finished.append((task, journal["results"]))
        else:
            todo.append(task)
    # Workers first (forked before any thread or gradebook exists), then the
    # writer thread, which imports nbgrader while the workers grade.
    task_seconds = (limits.submission_seconds * max(1, len(sources)) + 120.0)
    started = time.monotonic()
    if scheduler is not None:
        # Import distributed, connect and submit everything now, before the writer
        # thread's imports compete with it for this process's GIL.
        stream_iter = _iter_dask(todo, scheduler, trusted_memory_bytes)
        next(stream_iter)
    elif todo:
        # Even one worker is a process of its own: the trusted side runs under its
        # memory limit, never competes for this process's GIL with the gradebook
        # writer, and its death fails one submission, not the run.
        stream_iter = _iter_pool(todo, max(1, min(workers, len(todo))), trusted_memory_bytes,
                                 task_seconds)
    else:
        stream_iter = iter(())
    writer = _Writer(course, assignment, db_url, sources, config=course_config)
    writer.start()
    try:
        for task, results in finished:
            # Finished before: make sure its grades are in the gradebook.
            writer.queue.put((task, None, results))
            summary["skipped"].append(task.student)
            summary["scores"][task.student] = sum(r["score"] for r in results.values())
        _grade_loop(assignment, todo, stream_iter, writer, summary, progress, stream)
    except BaseException:
        writer.close(check=False)  # keep every grade received, report the first error
        raise
    writer.close()
    for student, error in writer.failed.items():
        summary["failed"][student] = error
        if student in summary["graded"]:
            summary["graded"].remove(student)
        summary["scores"].pop(student, None)
    summary["late_penalties"] = {k: v for k, v in writer.penalties.items() if v}
    summary["timings"] = _timings(summary.get("timings", {}).get("tasks", []), writer, t0, cpu0,
                                  started)
    return summary


def _timings(tasks, writer, t0, cpu0, started):
    """Where the run's time went (seconds; ``cpu`` is CPU time): the coordinator's
    own CPU, its writer thread's (part of it), the workers' (trusted side, student
    processes not counted) and the wall time to the first and the last result."""
    wall = time.monotonic() - t0
    worker_cpu = sum(t["cpu"] or 0.0 for t in tasks)
    own = time.process_time() - cpu0
    arrivals = sorted(t["arrived"] - t0 for t in tasks)
    # Between its first and its last task a worker waits for the coordinator
    # (``dispatch_gaps``); after its last one it waits for the others (``tail``).
    per_worker = {}
    for t in tasks:
        if t["worker"] is not None and t["seconds"] is not None:
            per_worker.setdefault(t["worker"], []).append((t["arrived"] - t0, t["seconds"]))
    gaps, ends = 0.0, []
    for runs in per_worker.values():
        start = min(arrived - seconds for arrived, seconds in runs)
        end = max(arrived for arrived, _ in runs)
        gaps += max(0.0, end - start - sum(seconds for _, seconds in runs))
        ends.append(end)
    return {"wall": wall, "start_workers": started - t0,
            "dispatch_gaps": gaps,
            "tail": sum(max(ends) - end for end in ends),
            "first_result": arrivals[0] if arrivals else None,
            "last_result": arrivals[-1] if arrivals else None,
            "coordinator_cpu": own, "writer_cpu": writer.timings.get("cpu", 0.0),
            "writer_startup_cpu": writer.timings.get("startup_cpu", 0.0),
            "writer_ready": writer.timings.get("ready", t0) - t0,
            "record_cpu": writer.timings["record_cpu"],
            "record_seconds": writer.timings["record_seconds"],
            "batches": writer.timings["batches"],
            "worker_cpu": worker_cpu,
            "task_seconds": sum(t["seconds"] or 0.0 for t in tasks),
            "workers": len({t["worker"] for t in tasks if t["worker"] is not None}),
            "tasks": len(tasks)}


def _grade_loop(assignment, todo, stream_iter, writer, summary, progress, stream):
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(todo), desc=f"grading {assignment}", unit="sub",
                   file=stream or sys.stderr, dynamic_ncols=True)
    try:
        for task, outcome in stream_iter:
            timings = summary.setdefault("timings", {}).setdefault("tasks", [])
            timings.append({"arrived": time.monotonic(), "seconds": outcome.get("seconds"),
                            "cpu": outcome.get("cpu"), "worker": outcome.get("worker")})
            if outcome.get("ok"):
                writer.put(task, outcome)
                summary["graded"].append(task.student)
                summary["scores"][task.student] = sum(r["score"]
                                                      for r in outcome["results"].values())
            else:
                summary["failed"][task.student] = outcome.get("error", "unknown error")
            if bar is not None:
                bar.update(1)
                bar.set_postfix(done=len(summary["graded"]), failed=len(summary["failed"]))
    finally:
        if bar is not None:
            bar.close()
