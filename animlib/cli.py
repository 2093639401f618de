"""The ``animlib`` command line: ``animlib grade``, ``animlib check`` and ``animlib report``.

``animlib grade ASSIGNMENT`` replaces ``nbgrader autograde`` for instructors;
``animlib check NOTEBOOK`` lets a learner run the same hardened engine on
their own notebook. See ``docs/grading.md``.

Exit codes (the same for every command):

==== =========================================================================
0    success (grade: every submission graded; check: every visible test passes)
1    grade: some submissions failed or were refused; check: a visible test fails
2    a usage or input error: no such assignment or notebook, no submissions, no
     ``nbgrader_config.py``, a file that is not an exercise notebook, no trusted tests
3    refused: bubblewrap cannot isolate student code (see
     ``--allow-unisolated-student-code``)
130  interrupted (Ctrl-C); every grade received so far is kept
141  the output was closed early (``animlib check ... | head``)
==== =========================================================================
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import os
import pathlib
import sys

__all__ = ["main", "CliError", "EXIT_OK", "EXIT_FAILED", "EXIT_USAGE", "EXIT_REFUSED"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_REFUSED = 0, 1, 2, 3
EXIT_INTERRUPTED, EXIT_PIPE = 130, 141


class CliError(Exception):
    """A one-line error for the user; ``code`` is the exit code.

    Attributes
    ----------
    code : int
        The exit code `main` returns (``EXIT_USAGE`` by default).

    See Also
    --------
    main : prints the message and returns ``code``.
    docs/grading.md : grading with the ``animlib`` command.
    """

    def __init__(self, message, code=EXIT_USAGE):
        super().__init__(message)
        self.code = code


def _add_limits(parser):
    parser.add_argument("--test-timeout", type=float, default=None,
                        help="wall-clock seconds per test cell (default: nbgrader's "
                             "Execute.timeout, else 60)")
    parser.add_argument("--cell-timeout", type=float, default=None,
                        help="wall-clock seconds per student cell (default: Execute.timeout, "
                             "else 30)")
    parser.add_argument("--submission-budget", type=float, default=600.0,
                        help="wall-clock seconds for one whole notebook, replays included "
                             "(default 600)")
    parser.add_argument("--memory", type=float, default=2.0,
                        help="address-space limit of the student process in GiB (default 2)")
    parser.add_argument("--cpu", type=int, default=120,
                        help="CPU seconds of one submission's process (default 120)")
    parser.add_argument("--isolation", choices=["auto", "bwrap", "fallback"], default="auto",
                        help="bubblewrap namespaces, or the weaker fallback (default auto)")


def _limits(args, execute_timeout=None):
    from animlib.grader.engine import GradingLimits
    from animlib.grader.sandbox import SandboxConfig

    config = SandboxConfig(cpu_seconds=args.cpu, memory_bytes=int(args.memory * 1024**3),
                           isolation=args.isolation)
    cell = args.cell_timeout or execute_timeout or 30.0
    test = args.test_timeout or execute_timeout or 60.0
    limits = GradingLimits(cell_timeout=cell, test_timeout=test,
                           submission_seconds=args.submission_budget)
    return config, limits


def _cmd_grade(args):
    from animlib.grader.runner import (CourseError, discover, grade_assignment,
                                       list_assignments, load_course_config)
    from animlib.grader.sandbox import IsolationError

    course = pathlib.Path(args.course)
    if not course.is_dir():
        raise CliError(f"the course folder {course} does not exist (pass --course DIR)")
    try:
        course_config = load_course_config(course)
    except CourseError as exc:
        raise CliError(str(exc)) from None
    known = list_assignments(course, course_config)
    if args.assignment not in known:
        raise CliError(f"no assignment {args.assignment!r} in "
                       f"{course / course_config.source_directory} (assignments: "
                       f"{', '.join(known) or 'none'}; run from the course root or pass "
                       "--course DIR)")
    config, limits = _limits(args, course_config.execute_timeout)
    if not discover(course, args.assignment, args.student or None, config, limits,
                    course_config):
        where = course / course_config.submitted_directory
        raise CliError(f"no submissions of {args.assignment!r} in {where}/<student>/"
                       f"{args.assignment}/" + (" for the students given" if args.student
                                                 else ""))
    # (SQLAlchemy's warnings are silenced by the grader's writer thread, which imports
    # it while the workers start: importing it here would delay them by ~0.15 s.)
    try:
        summary = grade_assignment(course, args.assignment, workers=args.workers,
                                   scheduler=args.scheduler, students=args.student or None,
                                   resume=not args.force, config=config, limits=limits,
                                   progress=not args.no_progress,
                                   allow_weak_isolation=args.allow_unisolated_student_code)
    except CourseError as exc:
        raise CliError(str(exc)) from None
    except IsolationError as exc:
        raise CliError(str(exc), EXIT_REFUSED) from None
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        for student in sorted(summary["scores"]):
            tag = " (unchanged, kept)" if student in summary["skipped"] else ""
            late = summary.get("late_penalties", {}).get(student)
            tag += f" (late penalty {late:g})" if late else ""
            print(f"{student:30s} {summary['scores'][student]:g}{tag}")
        for student, error in summary["failed"].items():
            last = error.strip().splitlines()[-1] if error.strip() else "unknown error"
            print(f"{student:30s} FAILED (will be retried): {last}")
        for student, why in summary.get("refused", {}).items():
            print(f"{student:30s} REFUSED: {why}")
        print(f"graded {len(summary['graded'])}, kept {len(summary['skipped'])}, "
              f"failed {len(summary['failed'])}, refused {len(summary.get('refused', {}))}")
    return EXIT_FAILED if summary["failed"] or summary.get("refused") else EXIT_OK


# ----------------------------------------------------------------- check
def _read_notebook(path):
    """The checked file as a notebook dict, or a CliError saying what it is."""
    if not path.exists():
        raise CliError(f"{path} does not exist")
    if path.is_dir():
        raise CliError(f"{path} is a folder: give the exercise notebook (.ipynb) inside it")
    raw = path.read_bytes()
    if not raw.strip():
        raise CliError(f"{path} is empty: give the exercise notebook you worked in")
    if path.suffix != ".ipynb":
        raise CliError(f"{path} is not a notebook (.ipynb): `animlib check` runs an exercise "
                       "notebook's tests, e.g. exercises/03_rotations/rotations.ipynb")
    try:
        nb = json.loads(raw.decode("utf-8", "replace"))
    except ValueError as exc:
        raise CliError(f"{path} is not valid notebook JSON ({exc.msg}, line {exc.lineno}); "
                       "restore it from a checkpoint (File > Revert) or the release") from None
    if not isinstance(nb, dict) or not isinstance(nb.get("cells"), list):
        raise CliError(f"{path} is not a Jupyter notebook (no cell list)")
    return raw, nb


def _grade_ids(nb):
    ids = set()
    for cell in nb.get("cells", []):
        meta = cell.get("metadata", {}) if isinstance(cell, dict) else {}
        nbg = meta.get("nbgrader") if isinstance(meta, dict) else None
        if isinstance(nbg, dict) and nbg.get("grade_id"):
            ids.add(str(nbg["grade_id"]))
    return ids


def _course_root(explicit):
    """The course given by --course, else the nearest folder (from the current one up)
    holding nbgrader_config.py. Never a folder found from the checked notebook's path."""
    if explicit:
        root = pathlib.Path(explicit).resolve()
        return root if (root / "nbgrader_config.py").is_file() else None
    for folder in [pathlib.Path.cwd().resolve(), *pathlib.Path.cwd().resolve().parents]:
        if (folder / "nbgrader_config.py").is_file():
            return folder
    return None


def _best_match(folder, ids, stem):
    """The notebook under ``folder/*/`` sharing most grade ids with the checked one."""
    best, best_key = None, None
    for candidate in sorted(folder.glob("*/*.ipynb")):
        if candidate.is_symlink():
            continue
        try:
            theirs = _grade_ids(json.loads(candidate.read_text(encoding="utf-8")))
        except (OSError, ValueError):
            continue
        overlap = len(ids & theirs)
        if not overlap:
            continue
        key = (overlap, candidate.stem == stem)
        if best_key is None or key > best_key:
            best, best_key = candidate, key
    return best


def _verified_by_gradebook(course, source_path, assignment):
    """Compare the source's test cells with the gradebook's stored copies (nbgrader keeps
    every grade cell's source, hidden tests included, from generate_assignment).
    True / False, or None when there is no gradebook entry to compare with."""
    db = course / "gradebook.db"
    if not db.is_file():
        return None
    try:
        import sqlite3

        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
        try:
            rows = con.execute(
                "SELECT c.name, c.source FROM source_cell c JOIN notebook n ON c.notebook_id = "
                "n.id JOIN assignment a ON n.assignment_id = a.id WHERE a.name = ? AND n.name = ?",
                (assignment, source_path.stem)).fetchall()
        finally:
            con.close()
    except Exception:  # noqa: BLE001 - an unreadable or foreign gradebook
        return None
    if not rows:
        return None
    stored = {name: hashlib.sha256((text or "").encode()).hexdigest() for name, text in rows}
    nb = json.loads(source_path.read_text(encoding="utf-8"))
    for cell in nb.get("cells", []):
        nbg = cell.get("metadata", {}).get("nbgrader", {})
        gid = nbg.get("grade_id")
        if nbg.get("grade") and not nbg.get("solution") and gid in stored:
            text = cell.get("source", "")
            text = "".join(text) if isinstance(text, list) else text
            if "AUTOTEST" in text:
                continue  # stored expanded by generate_assignment
            if hashlib.sha256(text.encode()).hexdigest() != stored[gid]:
                return False
    return True


def _find_tests(notebook, nb, args):
    """Where the tests come from: ``(path, kind, message)``, kind "source" (hidden tests
    available), "release" (visible tests only) or "given" (--source)."""
    from animlib.grader.runner import CourseError, load_course_config

    ids = _grade_ids(nb)
    if args.source:
        path = pathlib.Path(args.source).resolve()
        if path == notebook.resolve():
            raise CliError("--source must not be the checked notebook itself")
        if "submitted" in path.parts:
            raise CliError("--source must not be a notebook under submitted/")
        return path, "given", f"the tests of {args.source} (given with --source)"
    course = _course_root(args.course)
    if course is None:
        raise CliError("no course found: run from the course folder (with nbgrader_config.py) "
                       "or pass --course DIR; the checked notebook's own test cells are never "
                       "trusted")
    try:
        config = load_course_config(course)
    except CourseError as exc:
        raise CliError(str(exc)) from None
    inside = notebook.resolve()
    for kind, folder in (("source", config.source_directory),
                         ("release", config.release_directory)):
        base = course / folder
        match = _best_match(base, ids, notebook.stem) if base.is_dir() else None
        if match is None or match.resolve() == inside:
            continue
        if kind == "source":
            verdict = _verified_by_gradebook(course, match, match.parent.name)
            if verdict is False:
                print(f"warning: {match} differs from the tests in gradebook.db; its tests "
                      "are not trusted", file=sys.stderr)
                continue
            how = "verified against gradebook.db" if verdict else "from nbgrader_config.py"
            return match, kind, f"the instructor's source {match.relative_to(course)} ({how})"
        return match, kind, (f"the release {match.relative_to(course)}: visible tests only, "
                             "hidden tests were not run")
    raise CliError(f"no exercise of this course shares nbgrader cells with {notebook} (looked "
                   f"in {course / config.source_directory} and "
                   f"{course / config.release_directory}): is it an exercise notebook?")


def _cmd_check(args):
    from animlib.grader.engine import SetupError, grade_notebook
    from animlib.grader.notebook import load_source
    from animlib.grader.sandbox import IsolationWarning, Sandbox, bwrap_available

    notebook = pathlib.Path(args.notebook)
    raw, nb = _read_notebook(notebook)
    cells = [c for c in nb["cells"] if isinstance(c, dict)]
    if not _grade_ids(nb):
        raise CliError(f"{notebook} has no nbgrader cells: it is not an exercise (lecture "
                       "notebooks have nothing to check)")
    if any("### BEGIN SOLUTION" in "".join(c.get("source", "")) for c in cells):
        raise CliError(f"{notebook} is an instructor source notebook (it holds the solutions): "
                       "check your copy of the exercise instead")
    source_path, kind, where = _find_tests(notebook, nb, args)
    source = load_source(source_path, name=notebook.stem)
    allow_hidden = source.allow_hidden_count and kind in ("source", "given")
    hidden_total = sum(1 for t in source.tests if t.has_hidden)
    if not allow_hidden:
        # Never run (or count) hidden tests for a learner unless allowed.
        for test in source.tests:
            test.segments = [(h, c) for h, c in test.segments if not h]
    if kind == "release" or not hidden_total:
        hidden_total = 0
    config, limits = _limits(args)
    if config.isolation != "bwrap" and not bwrap_available():
        print("WARNING: bubblewrap is not available: your code runs with the audit hook and "
              "resource limits only (the weaker fallback). Fine for checking your own "
              "notebook; instructors must not grade this way.", file=sys.stderr)
    import warnings

    total = len(source.tests)
    done = [0]

    def progress(stage, entry):
        if args.quiet:
            return
        if stage == "cells":
            print(f"running your cells of {notebook.name} ...", file=sys.stderr, flush=True)
        else:
            done[0] += 1
            print(f"  test {done[0]}/{total}: {entry.grade_id} ({entry.seconds:.1f} s)",
                  file=sys.stderr, flush=True)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IsolationWarning)
        sandbox = Sandbox(dataclasses.replace(config,
                                              forbidden_modules=source.forbidden_modules)).start()
    try:
        result = grade_notebook(source, raw, sandbox=sandbox, limits=limits,
                                notebook_name=notebook.stem, student_id=args.student,
                                progress=progress)
    except SetupError as exc:
        raise CliError(f"the exercise's own set-up failed (not your code): {exc}") from None
    finally:
        sandbox.close()
    print(f"Checking {notebook} against {where} (isolation: {result['isolation']})")
    visible_ok = 0
    for test in result["tests"]:
        visible_pass = test["passed"] or test["failed_part"] == "hidden"
        visible_ok += visible_pass
        mark = "PASS" if visible_pass else "FAIL"
        print(f"  [{mark}] {test['grade_id']} (worth {test['max_points']:g} points at grading)")
        if not visible_pass:
            for line in test["message"].splitlines()[:25]:
                print(f"         {line}")
    print(f"visible tests passing: {visible_ok} / {len(result['tests'])}")
    print("Passing the visible tests earns no points by itself: at grading, hidden tests "
          "decide the points.")
    if allow_hidden and hidden_total:
        passed = sum(1 for t in result["tests"] if t["hidden"] and t["passed"])
        print(f"test cells with hidden tests passing: {passed} / {hidden_total}")
    elif hidden_total:
        print(f"{hidden_total} test cell(s) also have hidden tests, run only at grading time")
    if kind == "release":
        print("Hidden tests were not run (no trusted instructor source here).")
    for note in result["notes"]:
        print(f"note: {note}")
    return EXIT_OK if visible_ok == len(result["tests"]) else EXIT_FAILED


def _cmd_report(args):
    from animlib.grader.report import build_report
    from animlib.grader.runner import (CourseError, _silence_sqlalchemy, list_assignments,
                                       load_course_config)

    course = pathlib.Path(args.course)
    try:
        config = load_course_config(course)
    except CourseError as exc:
        raise CliError(str(exc)) from None
    known = list_assignments(course, config)
    if args.assignment not in known:
        raise CliError(f"no assignment {args.assignment!r} (assignments: "
                       f"{', '.join(known) or 'none'})")
    _silence_sqlalchemy()
    try:
        html_path, csv_path = build_report(course, args.assignment, args.out)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    print(f"wrote {html_path} and {csv_path}")
    return EXIT_OK


def _cmd_similarity(args):
    from animlib.grader.runner import CourseError, list_assignments, load_course_config
    from animlib.grader.similarity import find_similar

    course = pathlib.Path(args.course)
    try:
        config = load_course_config(course)
    except CourseError as exc:
        raise CliError(str(exc)) from None
    known = list_assignments(course, config)
    if args.assignment not in known:
        raise CliError(f"no assignment {args.assignment!r} (assignments: "
                       f"{', '.join(known) or 'none'})")
    out = pathlib.Path(args.out) if args.out else None
    pairs = find_similar(course, args.assignment, out_file=out, top=args.top)
    for pair in pairs:
        print(f"{max(pair['similarity_a'], pair['similarity_b']):6.1%}  {pair['a']}  ~  "
              f"{pair['b']}")
    where = out or course / "reports" / f"similarity-{args.assignment}.html"
    print(f"{len(pairs)} pairs; matching regions in {where}")
    return EXIT_OK


def _parser():
    parser = argparse.ArgumentParser(prog="animlib", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    grade = sub.add_parser("grade", help="autograde submitted/<student>/ASSIGNMENT (instructors)")
    grade.add_argument("assignment")
    grade.add_argument("--course", default=".", help="course root (default: current folder)")
    grade.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    grade.add_argument("--scheduler", default=None, help="Dask scheduler address")
    grade.add_argument("--student", action="append", help="grade only this student (repeatable)")
    mode = grade.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true", default=True,
                      help="skip submissions already graded from the same files (default)")
    mode.add_argument("--force", action="store_true", help="regrade everything")
    grade.add_argument("--no-progress", action="store_true", help="no progress bar")
    grade.add_argument("--json", action="store_true", help="print the summary as JSON")
    grade.add_argument("--allow-unisolated-student-code", action="store_true",
                       help="grade without bubblewrap: student code then runs with the audit "
                            "hook and rlimits only and can read what the grading user can")
    _add_limits(grade)
    grade.set_defaults(func=_cmd_grade)

    check = sub.add_parser("check", help="run the visible tests on your own notebook (learners)")
    check.add_argument("notebook")
    check.add_argument("--course", default=None,
                       help="course root whose tests are trusted (default: the nearest folder "
                            "with nbgrader_config.py from the current folder up)")
    check.add_argument("--source", default=None,
                       help="an explicit notebook with the tests (you trust it)")
    check.add_argument("--student", default=None,
                       help="student id for per-student variants (default: $ANIMLIB_STUDENT_ID)")
    check.add_argument("--quiet", action="store_true", help="no progress lines")
    _add_limits(check)
    check.set_defaults(func=_cmd_check)
    report = sub.add_parser("report", help="one HTML page and a CSV about a graded assignment")
    report.add_argument("assignment")
    report.add_argument("--course", default=".", help="course root (default: current folder)")
    report.add_argument("--out", default=None, help="output folder (default: COURSE/reports)")
    report.set_defaults(func=_cmd_report)

    similar = sub.add_parser("similarity", help="suspiciously similar submissions (solution "
                                                "cells only, also against animlib's source)")
    similar.add_argument("assignment")
    similar.add_argument("--course", default=".", help="course root (default: current folder)")
    similar.add_argument("--out", default=None, help="HTML report path")
    similar.add_argument("--top", type=int, default=20, help="pairs shown (default 20)")
    similar.set_defaults(func=_cmd_similarity)
    return parser


def main(argv=None):
    """Entry point of the ``animlib`` console script; returns the exit code.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``): a
        command (``grade``, ``check``, ``report``, ``similarity``) and its
        options.

    Returns
    -------
    int
        The exit code: ``EXIT_OK`` (0), ``EXIT_FAILED`` (1), ``EXIT_USAGE`` (2),
        ``EXIT_REFUSED`` (3), 130 when interrupted, 141 on a closed pipe.

    See Also
    --------
    CliError : the errors a command reports.
    animlib.release.main : the release command.
    docs/grading.md : grading with the ``animlib`` command.
    """
    args = _parser().parse_args(argv)
    try:
        return args.func(args)
    except CliError as exc:
        print(f"animlib {args.command}: error: {exc}", file=sys.stderr)
        return exc.code
    except KeyboardInterrupt:
        print(f"animlib {args.command}: interrupted; grades received so far are kept",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader went away (`animlib check ... | head`): stop quietly.
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except OSError:
            pass
        return EXIT_PIPE


if __name__ == "__main__":
    sys.exit(main())
