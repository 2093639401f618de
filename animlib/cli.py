"""The ``animlib`` command line: ``animlib grade`` and ``animlib check``.

``animlib grade ASSIGNMENT`` replaces ``nbgrader autograde`` for instructors;
``animlib check NOTEBOOK`` lets a learner run the same hardened engine on
their own notebook. See ``docs/grading.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys

__all__ = ["main"]


def _add_limits(parser):
    parser.add_argument("--test-timeout", type=float, default=60.0,
                        help="wall-clock seconds per test cell (default 60)")
    parser.add_argument("--cell-timeout", type=float, default=30.0,
                        help="wall-clock seconds per student cell (default 30)")
    parser.add_argument("--memory", type=float, default=2.0,
                        help="address-space limit of the student process in GiB (default 2)")
    parser.add_argument("--cpu", type=int, default=120,
                        help="CPU seconds of one submission's process (default 120)")
    parser.add_argument("--isolation", choices=["auto", "bwrap", "fallback"], default="auto",
                        help="bubblewrap namespaces, or the weaker fallback (default auto)")


def _limits(args):
    from animlib.grader.engine import GradingLimits
    from animlib.grader.sandbox import SandboxConfig

    config = SandboxConfig(cpu_seconds=args.cpu, memory_bytes=int(args.memory * 1024**3),
                           isolation=args.isolation)
    limits = GradingLimits(cell_timeout=args.cell_timeout, test_timeout=args.test_timeout)
    return config, limits


def _cmd_grade(args):
    from animlib.grader.runner import grade_assignment

    config, limits = _limits(args)
    summary = grade_assignment(args.course, args.assignment, workers=args.workers,
                               scheduler=args.scheduler, students=args.student or None,
                               resume=not args.force, config=config, limits=limits,
                               progress=not args.no_progress)
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        for student in sorted(summary["scores"]):
            tag = " (unchanged, kept)" if student in summary["skipped"] else ""
            print(f"{student:30s} {summary['scores'][student]:g}{tag}")
        for student, error in summary["failed"].items():
            print(f"{student:30s} FAILED (will be retried): {error.splitlines()[-1]}")
        print(f"graded {len(summary['graded'])}, kept {len(summary['skipped'])}, "
              f"failed {len(summary['failed'])}")
    return 1 if summary["failed"] else 0


def _find_source(notebook, explicit):
    if explicit:
        return pathlib.Path(explicit), "given"
    notebook = notebook.resolve()
    assignment, name = notebook.parent.name, notebook.name
    for folder in notebook.parents:
        for kind in ("solutions", "exercises"):
            candidate = folder / kind / assignment / name
            if candidate.is_file() and candidate != notebook:
                return candidate, kind
    return notebook, "self"


def _cmd_check(args):
    from animlib.grader.engine import grade_notebook
    from animlib.grader.notebook import load_source
    from animlib.grader.sandbox import Sandbox

    notebook = pathlib.Path(args.notebook)
    raw = notebook.read_bytes()
    source_path, kind = _find_source(notebook, args.source)
    source = load_source(source_path, name=notebook.stem)
    allow_hidden = source.allow_hidden_count
    hidden_total = sum(1 for t in source.tests if t.has_hidden)
    if not allow_hidden:
        # Never run (or count) hidden tests for a learner unless allowed.
        for test in source.tests:
            test.segments = [(h, c) for h, c in test.segments if not h]
    config, limits = _limits(args)
    sandbox = Sandbox(dataclasses.replace(config,
                                          forbidden_modules=source.forbidden_modules)).start()
    try:
        result = grade_notebook(source, raw, sandbox=sandbox, limits=limits,
                                notebook_name=notebook.stem, student_id=args.student)
    finally:
        sandbox.close()
    print(f"Checking {notebook} against {source_path if kind != 'self' else 'its own tests'}"
          f" (isolation: {result['isolation']})")
    visible_ok = 0
    for test in result["tests"]:
        visible_pass = test["passed"] or test["failed_part"] == "hidden"
        visible_ok += visible_pass
        mark = "PASS" if visible_pass else "FAIL"
        print(f"  [{mark}] {test['grade_id']} ({test['max_points']:g} points)")
        if not visible_pass:
            for line in test["message"].splitlines()[:25]:
                print(f"         {line}")
    print(f"visible tests passing: {visible_ok} / {len(result['tests'])}")
    if allow_hidden and hidden_total:
        passed = sum(1 for t in result["tests"] if t["hidden"] and t["passed"])
        print(f"test cells with hidden tests passing: {passed} / {hidden_total}")
    elif hidden_total:
        print(f"{hidden_total} test cell(s) also have hidden tests, run only at grading time")
    for note in result["notes"]:
        print(f"note: {note}")
    return 0 if visible_ok == len(result["tests"]) else 1


def main(argv=None):
    """Entry point of the ``animlib`` console script."""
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
    _add_limits(grade)
    grade.set_defaults(func=_cmd_grade)

    check = sub.add_parser("check", help="run the visible tests on your own notebook (learners)")
    check.add_argument("notebook")
    check.add_argument("--source", default=None,
                       help="notebook with the tests (default: exercises/ or solutions/ copy)")
    check.add_argument("--student", default=None,
                       help="student id for per-student variants (default: $ANIMLIB_STUDENT_ID)")
    _add_limits(check)
    check.set_defaults(func=_cmd_check)

    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
