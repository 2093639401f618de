"""Submissions graded per minute: ``animlib grade`` (1 and 2 workers, Dask) vs ``nbgrader autograde``.

A class as an instructor grades it: N submissions in total, of two assignments
(``solutions/03_rotations`` and ``solutions/02_principles`` by default; N/2 students, a
third solved, a third the untouched release, a third half solved), an nbgrader
gradebook that already holds the assignments (made once by ``nbgrader
generate_assignment``), no previous results, and one command-line invocation per
assignment (start-up paid once per assignment, amortised over its class). Each run
starts from a fresh gradebook and is timed end to end in subprocesses: start-up,
gradebook writes and feedback included. Every process is pinned to one BLAS thread.

``nbgrader autograde`` is slow (a kernel per notebook), so it is timed in the same
run on a sample (``--nbgrader-sample``, at most 10 students per assignment, selected
with its ``--student`` glob) and once with one student per assignment; its start-up
and per-submission time come from the two, and its time for the whole class is
extrapolated (the output says so).

Usage::

    python benchmarks/bench_grading.py [--submissions 200] [--runs 5] [--nbgrader-runs 3]
        [--nbgrader-sample 20] [--assignments 03_rotations 02_principles] [--no-dask]

Prints, per grader, the median wall time for the class, its CPU time (the processes
and everything they waited for; the Dask cluster's workers and the sandboxes are not
counted), the start-up (the same commands with one submission each, median of the
first two runs) and submissions per minute;
then where the coordinator's time went (from ``animlib grade --json``: its CPU, its
gradebook writer's, the workers' test-side CPU, the times of the first and last
result), and the ratios measured in the same run beside their targets: animlib
(1 worker) / nbgrader (>= 5), 2 workers / 1 worker (>= 1.7), Dask with two worker
processes / 1 worker (>= 1.5). On a machine shared with other work the two-worker
ratios are depressed: measure them on an otherwise idle machine with >= 2 cores.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import pathlib
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
ASSIGNMENTS = ("03_rotations", "02_principles")


def _notebook(assignment):
    """The assignment's (single) notebook name."""
    names = sorted(p.stem for p in (REPO / "solutions" / assignment).glob("*.ipynb"))
    if len(names) != 1:
        raise SystemExit(f"{assignment}: expected one notebook, found {names}")
    return names[0]


def _env():
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    for key in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[key] = "1"
    env.setdefault("MPLBACKEND", "Agg")
    env["PYTHONWARNINGS"] = "ignore"
    return env


def _submissions(assignment, n):
    """Solved, release and half-solved variants of an exercise, for n students."""
    notebook = _notebook(assignment)
    source = json.loads((REPO / "solutions" / assignment / f"{notebook}.ipynb").read_text())
    release = json.loads((REPO / "exercises" / assignment / f"{notebook}.ipynb").read_text())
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


def _make_course(root, assignments, per_assignment):
    """A course with ``per_assignment`` students, each submitting every assignment."""
    root.mkdir(parents=True)
    shutil.copy2(REPO / "nbgrader_config.py", root / "nbgrader_config.py")
    for assignment in assignments:
        notebook = _notebook(assignment)
        shutil.copytree(REPO / "solutions" / assignment, root / "solutions" / assignment)
        for student, nb in _submissions(assignment, per_assignment).items():
            folder = root / "submitted" / student / assignment
            folder.mkdir(parents=True)
            (folder / f"{notebook}.ipynb").write_text(json.dumps(nb, indent=1))
        out = subprocess.run([sys.executable, "-m", "nbgrader", "generate_assignment", assignment,
                              "--force", "--create"], cwd=root, env=_env(), capture_output=True,
                             text=True)
        if out.returncode != 0:
            raise RuntimeError(f"nbgrader generate_assignment failed:\n{out.stderr[-3000:]}")
    shutil.copyfile(root / "gradebook.db", root / "gradebook.template.db")


def _reset(root):
    for name in ("autograded", "feedback"):
        shutil.rmtree(root / name, ignore_errors=True)
    shutil.copyfile(root / "gradebook.template.db", root / "gradebook.db")


def _children_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run(commands, root, check=True):
    """Run the commands one after the other (one per assignment) from a fresh
    gradebook; wall seconds, CPU seconds of the processes (and of every process
    they waited for), and the coordinator's timings (``animlib grade --json``)."""
    _reset(root)
    cpu = _children_cpu()
    start = time.perf_counter()
    timings = []
    for cmd in commands:
        out = subprocess.run(cmd, cwd=root, env=_env(), capture_output=True, text=True)
        if check and out.returncode != 0:
            raise RuntimeError(f"{cmd} failed:\n{out.stdout[-2000:]}\n{out.stderr[-3000:]}")
        if "--json" in cmd and out.returncode in (0, 1):
            timings.append(json.loads(out.stdout).get("timings", {}))
    return time.perf_counter() - start, _children_cpu() - cpu, timings


def _scores(root, assignments):
    sys.path.insert(0, str(REPO))
    os.environ["PATH"] = _env()["PATH"]
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        return {(a, s.student.id): s.score for a in assignments
                for s in gb.assignment_submissions(a)}


def _sample_glob(k):
    """A glob matching student000 .. student{k-1} (k <= 10, nbgrader's --student)."""
    return "student000" if k == 1 else f"student00[0-{k - 1}]"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--submissions", type=int, default=200,
                        help="submissions in total, split evenly over the assignments")
    parser.add_argument("--assignments", nargs="+", default=list(ASSIGNMENTS))
    parser.add_argument("--runs", type=int, default=5, help="runs of each animlib setting")
    parser.add_argument("--nbgrader-runs", type=int, default=3)
    parser.add_argument("--nbgrader-sample", type=int, default=20,
                        help="submissions nbgrader autograde is timed on (at most 10 per "
                             "assignment; its per-submission rate is extrapolated)")
    parser.add_argument("--no-dask", action="store_true",
                        help="skip the two-worker Dask LocalCluster (--scheduler)")
    args = parser.parse_args(argv)
    assignments = args.assignments
    per = args.submissions // len(assignments)
    total = per * len(assignments)
    k = max(1, min(10, per, args.nbgrader_sample // len(assignments)))

    def animlib(*extra):
        return [[sys.executable, "-m", "animlib", "grade", a, "--force", "--no-progress",
                 "--json", *extra] for a in assignments]

    def nbgrader(pattern):
        return [[sys.executable, "-m", "nbgrader", "autograde", a, "--force",
                 f"--student={pattern}"] for a in assignments]

    work = pathlib.Path(tempfile.mkdtemp(prefix="bench-grading-"))
    cluster = None
    try:
        root = work / "course"
        _make_course(root, assignments, per)
        one, two, dask = "animlib 1 worker", "animlib 2 workers", "animlib Dask (2 workers)"
        settings = {one: animlib("--workers", "1"), two: animlib("--workers", "2")}
        if not args.no_dask:
            from distributed import LocalCluster

            # Two single-threaded worker processes, started once (as a class's cluster).
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            settings[dask] = animlib("--scheduler", cluster.scheduler_address)
        times, cpus, timings, startup, scores = {}, {}, {}, {}, {}
        nb_sample, nb_one = [], []
        # Interleave the settings run by run so that machine noise hits them alike.
        for run in range(max(args.runs, args.nbgrader_runs)):
            if run < args.nbgrader_runs:
                nb_sample.append(_run(nbgrader(_sample_glob(k)), root)[0])
                if run == 0:
                    scores["nbgrader autograde"] = _scores(root, assignments)
                nb_one.append(_run(nbgrader("student000"), root)[0])
            if run >= args.runs:
                continue
            for name, commands in settings.items():
                wall, cpu, timing = _run(commands, root)
                times.setdefault(name, []).append(wall)
                cpus.setdefault(name, []).append(cpu)
                timings.setdefault(name, []).append(timing)
                if run == 0:
                    scores[name] = _scores(root, assignments)
                if run < 2:  # start-up: the same commands with one submission each
                    startup.setdefault(name, []).append(
                        _run([c + ["--student", "student000"] for c in commands], root,
                             check=False)[0])
        med = {name: statistics.median(v) for name, v in times.items()}
        per_min = {name: 60.0 * total / med[name] for name in med}
        nb_s, nb_1 = statistics.median(nb_sample), statistics.median(nb_one)
        nb_start = nb_1 - (nb_s - nb_1) / max(k - 1, 1) if k > 1 else nb_1  # per assignment set
        nb_per_sub = (nb_s - nb_1) / max(len(assignments) * (k - 1), 1) if k > 1 else \
            nb_s / len(assignments)
        nb_total = nb_start + total * nb_per_sub  # nbgrader on the whole class, extrapolated
        nb_per_min = 60.0 * total / nb_total

        print(f"{total} submissions ({per} students x {', '.join(assignments)}), one `animlib "
              f"grade` per assignment, medians of {args.runs} runs; nbgrader autograde timed on "
              f"{k * len(assignments)} of them ({k} per assignment, median of "
              f"{args.nbgrader_runs} runs) and extrapolated; 1 BLAS thread; {os.cpu_count()} CPUs")
        print(f"{'grader':26s} {'median s':>9s} {'min s':>7s} {'CPU s':>7s} {'start-up s':>10s} "
              f"{'subs/min':>9s}")
        for name in med:
            print(f"{name:26s} {med[name]:9.2f} {min(times[name]):7.2f} "
                  f"{statistics.median(cpus[name]):7.1f} {statistics.median(startup[name]):10.2f} "
                  f"{per_min[name]:9.1f}")
        print(f"{'nbgrader autograde':26s} {nb_total:9.2f} {'':7s} {'':7s} {nb_start:10.2f} "
              f"{nb_per_min:9.1f}   (extrapolated: {nb_per_sub:.2f} s per submission, "
              f"sample of {k * len(assignments)} took {nb_s:.1f} s)")
        print("where the coordinator's time went (medians over runs, summed over the "
              "assignments' invocations; CPU seconds):")
        print(f"{'grader':26s} {'coord CPU':>9s} {'writer':>7s} {'w start':>7s} {'record':>7s} "
              f"{'trusted':>8s} {'1st res':>8s} {'last res':>8s} {'wall':>6s} {'busy':>5s}")
        for name in med:
            def m(key):
                return statistics.median(sum(t.get(key) or 0.0 for t in run)
                                         for run in timings[name])
            busy = statistics.median(
                sum(t.get("task_seconds") or 0.0 for t in run)
                / max(sum((t.get("workers") or 0) * (t.get("wall") or 0.0) for t in run), 1e-9)
                for run in timings[name])
            print(f"{name:26s} {m('coordinator_cpu'):9.2f} {m('writer_cpu'):7.2f} "
                  f"{m('writer_startup_cpu'):7.2f} {m('record_cpu'):7.2f} {m('worker_cpu'):8.2f} "
                  f"{m('first_result'):8.2f} {m('last_result'):8.2f} {m('wall'):6.2f} "
                  f"{busy:5.0%}")
        print("(coord CPU: the coordinator process; writer: its gradebook thread, w start: "
              "of which importing nbgrader and opening the gradebook, record: recording and "
              "writing files; trusted: the workers' test-side CPU, student processes "
              "excluded; busy: the workers' time spent grading / (workers x wall))")
        print("ratios (end to end, start-up included)")
        print(f"animlib 1 worker / nbgrader      {per_min[one] / nb_per_min:6.2f}x   "
              "(target >= 5 per worker)")
        print(f"animlib 2 workers / 1 worker     {per_min[two] / per_min[one]:6.2f}x   "
              "(target >= 1.7)")
        if dask in per_min:
            print(f"animlib Dask (2) / 1 worker      {per_min[dask] / per_min[one]:6.2f}x   "
                  "(target >= 1.5)")
        reference = scores[one]
        same = all(v == {key: reference[key] for key in v} for v in scores.values())
        print(f"scores identical across the graders (nbgrader: on its sample): {same}")
        if not same:
            print(json.dumps({name: {f"{a}/{s}": v for (a, s), v in sorted(sc.items())}
                              for name, sc in scores.items()}, indent=1))
    finally:
        if cluster is not None:
            cluster.close()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
