"""The coordinator: discover submissions, grade them in parallel, record.

Work is cut into one task per submission. A task gets only bytes and plain
data (the source notebooks, that student's files) and returns plain results,
so it runs the same serially, in a :mod:`multiprocessing` pool
(``--workers N``) or on a Dask distributed cluster (``--scheduler ADDRESS``).
Each worker process keeps one sandbox fork server (NumPy imported once).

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
import os
import pathlib
import queue
import sys
import threading
import time
import traceback

from . import gradebook as gbmod
from .engine import GradingLimits, grade_notebook
from .notebook import load_source
from .sandbox import Sandbox, SandboxConfig

__all__ = [
    "ENGINE_VERSION",
    "Task",
    "discover",
    "grade_task",
    "grade_assignment",
]

ENGINE_VERSION = "animlib-grader-1"
JOURNAL = ".animlib-result.json"
MAX_EXTRA_BYTES = 8 * 1024 * 1024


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


def _source_files(course, assignment):
    folder = pathlib.Path(course) / "solutions" / assignment
    files = {p.stem: p.read_bytes() for p in sorted(folder.glob("*.ipynb"))}
    if not files:
        raise FileNotFoundError(f"no source notebooks in {folder}")
    return files


def _match_notebooks(folder, expected):
    """Map expected notebook names to files, tolerating a wrong file name."""
    found = {p.stem: p for p in sorted(folder.glob("*.ipynb"))} if folder.is_dir() else {}
    out, notes = {}, {}
    unmatched = [stem for stem in found if stem not in expected]
    for name in expected:
        if name in found:
            out[name] = found[name].read_bytes()
        elif len(expected) == 1 and len(unmatched) == 1:
            out[name] = found[unmatched[0]].read_bytes()
            notes[name] = [f"expected {name}.ipynb, graded {unmatched[0]}.ipynb instead "
                           "(wrong file name)"]
            unmatched = []
        else:
            out[name] = None
            notes[name] = [f"{name}.ipynb was not submitted"]
    return out, notes, {found[u].name for u in unmatched}


def discover(course, assignment, students=None, config=None, limits=None):
    """Build one :class:`Task` per student folder in ``submitted/``."""
    course = pathlib.Path(course)
    sources = _source_files(course, assignment)
    root = course / "submitted"
    names = sorted(p.name for p in root.iterdir() if (p / assignment).is_dir()) if root.is_dir() else []
    if students:
        names = [n for n in names if n in set(students)]
    tasks = []
    for student in names:
        folder = root / student / assignment
        notebooks, notes, ignored = _match_notebooks(folder, list(sources))
        extra, size = {}, 0
        for path in sorted(folder.iterdir()):
            if (path.is_file() and path.suffix != ".ipynb" and path.name != "timestamp.txt"
                    and not path.is_symlink()):
                size += path.stat().st_size
                if size <= MAX_EXTRA_BYTES:
                    extra[path.name] = path.read_bytes()
        for name in ignored:
            notes.setdefault(next(iter(sources)), []).append(f"extra notebook {name} ignored")
        stamp = folder / "timestamp.txt"
        timestamp = stamp.read_text(errors="replace")[:100] if stamp.is_file() else None
        tasks.append(Task(student=student, assignment=assignment, sources=sources,
                          notebooks=notebooks, extra_files=extra, notes=notes, timestamp=timestamp,
                          fingerprint=_fingerprint(sources, notebooks, extra),
                          config=dataclasses.asdict(config or SandboxConfig()),
                          limits=dataclasses.asdict(limits or GradingLimits())))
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


def grade_task(task):
    """Grade one submission (runs on a worker); returns plain results."""
    started = time.monotonic()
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
            results[name] = result
            # Render the files here, in the worker; the coordinator only writes them.
            files[f"autograded/{name}.ipynb"] = gbmod.render_autograded(
                source, task.notebooks.get(name), result)
            for fname, text in gbmod.render_feedback(task.student, task.assignment,
                                                     result).items():
                files[f"feedback/{fname}"] = text
        return {"student": task.student, "ok": True, "results": results, "files": files,
                "fingerprint": task.fingerprint, "seconds": time.monotonic() - started,
                "worker": os.getpid()}
    except Exception as exc:  # noqa: BLE001 - an infrastructure failure, not the student's
        return {"student": task.student, "ok": False, "fingerprint": task.fingerprint,
                "error": "".join(traceback.format_exception(exc))[-4000:],
                "seconds": time.monotonic() - started}


def _pool_init():
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


# ------------------------------------------------------------ coordinator
def _journal_path(course, student, assignment):
    return pathlib.Path(course) / "autograded" / student / assignment / JOURNAL


def _load_journal(path):
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _write_outputs(course, task, outcome):
    """The autograded notebooks and feedback, then (synced, last) the journal."""
    course = pathlib.Path(course)
    for relative, text in outcome["files"].items():
        kind, _, fname = relative.partition("/")
        if kind not in ("autograded", "feedback") or "/" in fname or fname.startswith("."):
            continue
        gbmod.atomic_write(course / kind / task.student / task.assignment / fname, text,
                           sync=False)
    journal = {"engine": ENGINE_VERSION, "fingerprint": task.fingerprint,
               "student": task.student, "assignment": task.assignment,
               "results": outcome["results"]}
    gbmod.atomic_write(_journal_path(course, task.student, task.assignment),
                       json.dumps(journal, indent=1))


class _Writer(threading.Thread):
    """The coordinator's only writer of the gradebook, autograded/, feedback/ and journals.

    Runs in a thread so that importing nbgrader and opening the gradebook
    (seconds) overlap the workers' grading. It takes what has arrived in its
    queue (up to ``batch`` items), records all of it in one transaction, and
    only after the commit writes those submissions' files and journals.
    ``close()`` records everything queued so far, so an interrupted run keeps
    every grade it received. nbgrader's session is thread-local: every
    gradebook call happens in this thread.
    """

    def __init__(self, course, assignment, db_url, sources, batch=32):
        super().__init__(name="animlib-gradebook-writer", daemon=True)
        self.course, self.assignment, self.db_url = course, assignment, db_url
        self.sources, self.batch = sources, batch
        self.queue = queue.Queue()
        self.error = None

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

    def run(self):
        try:
            # While this thread imports nbgrader (CPU-bound, seconds), a grading
            # thread waiting on its sandbox's socket would wait up to the switch
            # interval (5 ms) for the GIL after every reply: shorten it meanwhile.
            interval = sys.getswitchinterval()
            sys.setswitchinterval(min(interval, 2e-4))
            try:
                gbmod.ensure_assignment(self.db_url, self.assignment, self.sources)
                from nbgrader.api import Gradebook
            finally:
                sys.setswitchinterval(interval)

            with Gradebook(self.db_url) as book:
                done = False
                while not done:
                    items = [self.queue.get()]
                    while len(items) < self.batch:
                        try:
                            items.append(self.queue.get_nowait())
                        except queue.Empty:
                            break
                    done = None in items
                    items = [item for item in items if item is not None]
                    if not items:
                        continue
                    gbmod.record_batch(book, self.assignment, [
                        (task.student, outcome["results"] if outcome else results,
                         task.timestamp)
                        for task, outcome, results in items])
                    for task, outcome, _ in items:  # committed: now files, journal last
                        if outcome is not None:
                            _write_outputs(self.course, task, outcome)
        except BaseException as exc:  # noqa: BLE001 - handed to the coordinator
            self.error = exc


def _outputs_present(course, task, results):
    """The autograded notebooks and feedback of a journaled submission exist."""
    base = pathlib.Path(course)
    for name in results:
        for path in (base / "autograded" / task.student / task.assignment / f"{name}.ipynb",
                     base / "feedback" / task.student / task.assignment / f"{name}.json"):
            try:
                if path.stat().st_size == 0:
                    return False
            except OSError:
                return False
    return True


def _iter_serial(tasks):
    for task in tasks:
        yield task, grade_task(task)


def _iter_pool(tasks, workers):
    """Start the pool and hand it every task now; return the results' iterator."""
    import multiprocessing

    # fork: a worker starts in milliseconds and imports nothing again; it never
    # touches the coordinator's gradebook connection (forked before it exists,
    # and before the writer thread starts).
    ctx = multiprocessing.get_context("fork")
    pool = ctx.Pool(workers, initializer=_pool_init)
    try:
        by_student = {t.student: t for t in tasks}
        results = pool.imap_unordered(grade_task, tasks, chunksize=1)
    except BaseException:
        pool.terminate()
        raise

    def stream():
        try:
            for outcome in results:
                yield by_student[outcome["student"]], outcome
            pool.close()
            pool.join()
        finally:
            pool.terminate()

    return stream()


def _iter_dask(tasks, scheduler):
    from distributed import Client, as_completed

    client = scheduler if hasattr(scheduler, "submit") else Client(scheduler)
    try:
        futures = {client.submit(grade_task, t, key=f"animlib-grade-{t.student}-{t.fingerprint[:12]}",
                                 pure=False): t for t in tasks}
        for future in as_completed(futures):
            task = futures[future]
            try:
                outcome = future.result()
            except Exception as exc:  # noqa: BLE001 - a worker died
                outcome = {"student": task.student, "ok": False, "fingerprint": task.fingerprint,
                           "error": f"{type(exc).__name__}: {exc}"}
            yield task, outcome
    finally:
        if client is not scheduler:
            client.close()


def _alembic_on_path():
    """nbgrader's gradebook runs ``alembic`` from PATH: put the venv's bin first."""
    import shutil

    if shutil.which("alembic") is None:
        bindir = os.path.dirname(sys.executable)
        os.environ["PATH"] = bindir + os.pathsep + os.environ.get("PATH", "")


def grade_assignment(course, assignment, *, workers=1, scheduler=None, students=None,
                     resume=True, db_url=None, config=None, limits=None, progress=True,
                     stream=None):
    """Grade every submission of ``assignment`` under the course folder.

    Parameters
    ----------
    course : path
        The course root (holds ``solutions/``, ``submitted/``, ``gradebook.db``).
    workers : int
        Worker processes on this machine (1: grade in this process).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (or client); overrides ``workers``.
    students : list of str, optional
        Grade only these students.
    resume : bool
        Skip submissions whose journal matches (``False``: regrade all).

    Returns
    -------
    dict
        ``graded``, ``skipped``, ``failed`` (student -> error) and ``scores``.
    """
    course = pathlib.Path(course).resolve()
    _alembic_on_path()
    db_url = db_url or f"sqlite:///{course / 'gradebook.db'}"
    tasks = discover(course, assignment, students, config, limits)
    sources = {name: json.loads(data.decode("utf-8"))
               for name, data in _source_files(course, assignment).items()}
    summary = {"graded": [], "skipped": [], "failed": {}, "scores": {}}
    todo, finished = [], []
    for task in tasks:
        journal = _load_journal(_journal_path(course, task.student, assignment)) if resume else None
        if (journal and journal.get("fingerprint") == task.fingerprint and journal.get("results")
                and _outputs_present(course, task, journal["results"])):
            finished.append((task, journal["results"]))
        else:
            todo.append(task)
    # Workers first (forked before any thread or gradebook exists), then the
    # writer thread, which imports nbgrader while the workers grade.
    if scheduler is not None:
        stream_iter = _iter_dask(todo, scheduler)
    elif workers > 1 and len(todo) > 1:
        stream_iter = _iter_pool(todo, min(workers, len(todo)))
    else:
        stream_iter = _iter_serial(todo)
    writer = _Writer(course, assignment, db_url, sources)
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
    return summary


def _grade_loop(assignment, todo, stream_iter, writer, summary, progress, stream):
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(todo), desc=f"grading {assignment}", unit="sub",
                   file=stream or sys.stderr, dynamic_ncols=True)
    try:
        for task, outcome in stream_iter:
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
