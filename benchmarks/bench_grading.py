"""Submissions graded per minute: ``animlib grade`` (1 and 2 workers) vs ``nbgrader autograde``.

Both graders get the same course: the rotations exercise (``solutions/03_rotations``)
with N submissions (a third solved, a third the untouched release, a third half
solved), an nbgrader gradebook that already holds the assignment (made once by
``nbgrader generate_assignment``), and no previous results. Each run starts from a
fresh copy and is timed end to end as the instructor runs it: the command-line
tool in a subprocess, including its start-up, gradebook writes and feedback.
Every process is pinned to one BLAS thread.

Usage::

    python benchmarks/bench_grading.py [--submissions 30] [--runs 5] [--nbgrader-runs 5] [--dask]

Prints the median wall time of each grader, its start-up (the same command with one
submission to grade, an upper bound), submissions per minute end to end and in steady state (start-up
excluded), and the ratios measured in the same run: animlib (1 worker) / nbgrader,
and 2 workers / 1 worker. animlib imports nbgrader and opens the gradebook while it
grades, so its start-up is partly hidden in the timed runs and its "steady state"
figures are upper bounds; the end-to-end ratios are the ones to quote.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import pathlib
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
ASSIGNMENT = "03_rotations"
NOTEBOOK = "rotations"


def _env():
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    for key in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[key] = "1"
    env.setdefault("MPLBACKEND", "Agg")
    env["PYTHONWARNINGS"] = "ignore"
    return env


def _submissions(n):
    """Solved, release and half-solved variants of the rotations exercise."""
    source = json.loads((REPO / "solutions" / ASSIGNMENT / f"{NOTEBOOK}.ipynb").read_text())
    release = json.loads((REPO / "exercises" / ASSIGNMENT / f"{NOTEBOOK}.ipynb").read_text())
    solutions = {}
    for cell in source["cells"]:
        meta = cell.get("metadata", {}).get("nbgrader", {})
        if meta.get("solution"):
            text = "".join(cell["source"])
            solutions[meta["grade_id"]] = re.sub(r"^\s*### (BEGIN|END) SOLUTION\s*\n", "", text + "\n",
                                                 flags=re.M)

    def solved(keep_stub=()):
        nb = copy.deepcopy(release)
        for cell in nb["cells"]:
            gid = cell.get("metadata", {}).get("nbgrader", {}).get("grade_id")
            if gid in solutions and gid not in keep_stub:
                cell["source"] = solutions[gid]
        return nb

    half = [g for g in solutions][::2]
    kinds = [solved(), release, solved(half)]
    return {f"student{i:03d}": kinds[i % 3] for i in range(n)}


def _make_course(root, n):
    root.mkdir(parents=True)
    shutil.copy2(REPO / "nbgrader_config.py", root / "nbgrader_config.py")
    shutil.copytree(REPO / "solutions" / ASSIGNMENT, root / "solutions" / ASSIGNMENT)
    for student, nb in _submissions(n).items():
        folder = root / "submitted" / student / ASSIGNMENT
        folder.mkdir(parents=True)
        (folder / f"{NOTEBOOK}.ipynb").write_text(json.dumps(nb, indent=1))
    out = subprocess.run([sys.executable, "-m", "nbgrader", "generate_assignment", ASSIGNMENT,
                          "--force", "--create"], cwd=root, env=_env(), capture_output=True,
                         text=True)
    if out.returncode != 0:
        raise RuntimeError(f"nbgrader generate_assignment failed:\n{out.stderr[-3000:]}")
    shutil.copyfile(root / "gradebook.db", root / "gradebook.template.db")


def _reset(root):
    for name in ("autograded", "feedback"):
        shutil.rmtree(root / name, ignore_errors=True)
    shutil.copyfile(root / "gradebook.template.db", root / "gradebook.db")


def _time(cmd, root, check=True):
    _reset(root)
    start = time.perf_counter()
    out = subprocess.run(cmd, cwd=root, env=_env(), capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if check and out.returncode != 0:
        raise RuntimeError(f"{cmd} failed:\n{out.stdout[-2000:]}\n{out.stderr[-3000:]}")
    return elapsed


def _scores(root):
    sys.path.insert(0, str(REPO))
    os.environ["PATH"] = _env()["PATH"]
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        return {s.student.id: s.score for s in gb.assignment_submissions(ASSIGNMENT)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--submissions", type=int, default=30)
    parser.add_argument("--runs", type=int, default=5, help="runs of each animlib setting")
    parser.add_argument("--nbgrader-runs", type=int, default=5)
    parser.add_argument("--dask", action="store_true",
                        help="also time a two-worker Dask LocalCluster (--scheduler)")
    args = parser.parse_args(argv)

    work = pathlib.Path(tempfile.mkdtemp(prefix="bench-grading-"))
    try:
        root = work / "course"
        _make_course(root, args.submissions)
        commands = {
            "nbgrader autograde": ([sys.executable, "-m", "nbgrader", "autograde", ASSIGNMENT,
                                    "--force"], args.nbgrader_runs),
            "animlib grade --workers 1": ([sys.executable, "-m", "animlib", "grade", ASSIGNMENT,
                                           "--force", "--no-progress", "--workers", "1"], args.runs),
            "animlib grade --workers 2": ([sys.executable, "-m", "animlib", "grade", ASSIGNMENT,
                                           "--force", "--no-progress", "--workers", "2"], args.runs),
        }
        cluster = None
        if args.dask:
            from distributed import LocalCluster

            # Two single-threaded worker processes, started once (as a class's cluster).
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            commands["animlib grade --scheduler (Dask, 2)"] = (
                [sys.executable, "-m", "animlib", "grade", ASSIGNMENT, "--force", "--no-progress",
                 "--scheduler", cluster.scheduler_address], args.runs)
        times, idle, scores = {}, {}, {}
        # Interleave the graders run by run so that machine noise hits them alike.
        # Each run also times the same command with one submission to grade
        # (`--student student000`; `animlib grade` refuses an empty selection): its
        # start-up (imports, gradebook) plus one submission, paid once.
        for run in range(max(n for _, n in commands.values())):
            for name, (cmd, n) in commands.items():
                if run < n:
                    times.setdefault(name, []).append(_time(cmd, root))
                    if run == 0:
                        scores[name] = _scores(root)
                    idle.setdefault(name, []).append(
                        _time(cmd + ["--student", "student000"], root, check=False))
        medians = {name: statistics.median(values) for name, values in times.items()}
        startup = {name: statistics.median(values) for name, values in idle.items()}
        per_min = {name: 60.0 * args.submissions / medians[name] for name in medians}
        steady = {name: 60.0 * args.submissions / max(medians[name] - startup[name], 1e-9)
                  for name in medians}
        print(f"{args.submissions} submissions of {ASSIGNMENT}; medians of "
              f"{args.runs} (animlib) / {args.nbgrader_runs} (nbgrader) runs; 1 BLAS thread")
        print(f"{'grader':28s} {'median s':>9s} {'min s':>7s} {'start-up s':>10s} "
              f"{'subs/min':>9s} {'steady subs/min':>16s}")
        for name in medians:
            print(f"{name:28s} {medians[name]:9.2f} {min(times[name]):7.2f} {startup[name]:10.2f} "
                  f"{per_min[name]:9.1f} {steady[name]:16.1f}")
        one, two, nb = "animlib grade --workers 1", "animlib grade --workers 2", "nbgrader autograde"
        print("ratios          end to end   steady state (start-up excluded)")
        print(f"animlib 1 worker / nbgrader   {per_min[one] / per_min[nb]:6.2f}x   "
              f"{steady[one] / steady[nb]:6.2f}x   (target >= 5)")
        print(f"animlib 2 workers / 1 worker  {per_min[two] / per_min[one]:6.2f}x   "
              f"{steady[two] / steady[one]:6.2f}x   (target >= 1.7)")
        print("(animlib's start-up overlaps its grading: steady state is an upper bound, "
              "end to end is the figure to quote)")
        if cluster is not None:
            dask = "animlib grade --scheduler (Dask, 2)"
            print(f"animlib Dask (2) / 1 worker    {per_min[dask] / per_min[one]:6.2f}x   "
                  f"{steady[dask] / steady[one]:6.2f}x   (target >= 1.5)")
            cluster.close()
        same = len({json.dumps(v, sort_keys=True) for v in scores.values()}) == 1
        print(f"scores identical across the graders: {same}")
        if not same:
            print(json.dumps(scores, indent=1, sort_keys=True))
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
