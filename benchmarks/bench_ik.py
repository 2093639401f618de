"""Benchmark animlib.ik against ikpy, the batched solver, CCD's "5-10 iterations" and every method.

Run ``python benchmarks/bench_ik.py`` (options: ``--targets``, ``--ikpy-targets``,
``--repeats``, ``--batch``, ``--table-reachable``, ``--table-unreachable``, ``--save``).
Everything runs on one thread (threadpoolctl) in one process.

1. Single solves on a 7-DOF chain (``random_chain(7, rng=7)``, 1 m): animlib's DLS
   (default options: 1e-6 m) against ikpy 4.2's ``inverse_kinematics`` on the same
   seeded reachable targets, interleaved within each of ``--repeats`` (>= 5)
   repetitions; the table gives the median over repetitions of the mean CPU time per
   solve, the fraction of targets reached to 1e-6 m and the ratio ikpy / animlib
   (target: animlib <= 1 ms a solve and >= 10x faster than ikpy).
2. The batched DLS (``solve_batch``) on ``--batch`` targets at once.
3. CCD's sweeps: the sheet says "5-10 iterations give a good result"; the error after
   5 and 10 sweeps is measured on the 7-joint chain.
4. The comparison table of every method on 3-, 7- and 20-joint chains
   (``animlib.ik.compare_methods``), over ``--table-reachable`` reachable and
   ``--table-unreachable`` unreachable seeded targets (the issue's full table is
   1000 + 200; a smaller run is quicker), and the behaviour near a singularity
   (a planar chain started almost straight, targets near full stretch: the largest joint step
   of the pseudo-inverse and of DLS). ``--save PATH`` writes the table as JSON
   (the lecture notebook reads ``animlib/data/ik_comparison.json``).

Not a test: nothing here asserts timings.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
import warnings

import numpy as np
from _timing import cpu_and_wall


def _ikpy_chain(chain):
    """The same chain in ikpy: origin link, one URDF link per joint, a fixed end link."""
    from ikpy.chain import Chain
    from ikpy.link import OriginLink, URDFLink

    links = [OriginLink()]
    for i in range(chain.n_joints):
        links.append(URDFLink(name=f"joint{i}", origin_translation=np.array(chain.offsets[i]),
                              origin_orientation=np.zeros(3), rotation=np.array(chain.axes[i])))
    links.append(URDFLink(name="end", origin_translation=np.array(chain.offsets[-1]),
                          origin_orientation=np.zeros(3), joint_type="fixed"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Chain(links, active_links_mask=[False] + [True] * chain.n_joints + [False],
                     jax_precompile=False)


def _single(args):
    from animlib import ik

    chain = ik.random_chain(7, rng=7)
    targets = ik.random_targets(chain, args.targets, rng=1)
    ikpy_targets = targets[:args.ikpy_targets]
    other = _ikpy_chain(chain)
    results = {}

    def ours():
        results["ours"] = [ik.solve(chain, t) for t in targets]

    def theirs():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            results["ikpy"] = [other.inverse_kinematics(t) for t in ikpy_targets]

    ours()
    theirs()  # warm up
    t_ours, t_ikpy = [], []
    for _ in range(args.repeats):  # interleaved
        t_ours.append(cpu_and_wall(ours))
        t_ikpy.append(cpu_and_wall(theirs))
    per_ours = np.median(np.array(t_ours), axis=0) / len(targets)
    per_ikpy = np.median(np.array(t_ikpy), axis=0) / len(ikpy_targets)
    ok_ours = np.mean([r.error <= 1e-6 for r in results["ours"]])
    ends = [other.forward_kinematics(s)[:3, 3] for s in results["ikpy"]]
    ok_ikpy = np.mean([np.linalg.norm(e - t) <= 1e-6 for e, t in zip(ends, ikpy_targets)])
    iterations = np.mean([r.iterations for r in results["ours"]])
    return per_ours, per_ikpy, ok_ours, ok_ikpy, iterations


def _batch(args):
    from animlib import ik

    chain = ik.random_chain(7, rng=7)
    targets = ik.random_targets(chain, args.batch, rng=2)
    out = {}

    def run():
        out["r"] = ik.solve_batch(chain, targets)

    run()
    times = np.median(np.array([cpu_and_wall(run) for _ in range(args.repeats)]), axis=0)
    return times, out["r"]


def _ccd_sweeps(count):
    from animlib import ik

    chain = ik.random_chain(7, rng=7)
    rows = []
    targets = ik.random_targets(chain, count, rng=3)
    errors = {5: [], 10: [], "default": []}
    for target in targets:
        for sweeps in (5, 10):
            r = ik.solve(chain, target, method="ccd", max_iterations=sweeps, tolerance=1e-12)
            errors[sweeps].append(r.error)
        errors["default"].append(ik.solve(chain, target, method="ccd").iterations)
    for sweeps in (5, 10):
        e = np.array(errors[sweeps])
        rows.append((sweeps, np.median(e), np.mean(e <= 1e-2 * chain.length),
                     np.mean(e <= 1e-4 * chain.length)))
    return rows, np.median(errors["default"])


def _singularity():
    from animlib import ik

    chain = ik.serial_chain(np.tile([0.0, 0.0, 1.0], (7, 1)),
                            np.vstack([np.zeros(3), np.tile([1 / 7, 0.0, 0.0], (7, 1))]))
    rows = []
    for method in ("pseudo_inverse", "dls", "sdls", "transpose"):
        steps, errors = [], []
        for angle in np.linspace(0.05, 1.0, 8):
            target = 0.999 * np.array([np.cos(angle), np.sin(angle), 0.0])
            r = ik.solve(chain, target, angles0=np.full(7, 1e-3), method=method, record=True,
                         clamp=10.0)
            history = r.history
            steps.append(np.max(np.abs(np.diff(history, axis=0))) if len(history) > 1 else 0.0)
            errors.append(r.error)
        rows.append((method, np.max(steps), np.median(errors), np.max(errors)))
    return rows


def main(argv=None):
    """Print the tables (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=200, help="targets for animlib's DLS")
    parser.add_argument("--ikpy-targets", type=int, default=50, help="first targets for ikpy")
    parser.add_argument("--repeats", type=int, default=5, help="runs per row (>= 5)")
    parser.add_argument("--batch", type=int, default=1000, help="targets of the batched solver")
    parser.add_argument("--table-reachable", type=int, default=1000)
    parser.add_argument("--table-unreachable", type=int, default=200)
    parser.add_argument("--save", default=None, help="write the comparison table as JSON")
    args = parser.parse_args(argv)
    if args.repeats < 5:
        parser.error("--repeats must be at least 5")
    args.ikpy_targets = min(args.ikpy_targets, args.targets)
    import ikpy
    import scipy
    from threadpoolctl import threadpool_limits

    from animlib import ik

    with threadpool_limits(limits=1):
        per_ours, per_ikpy, ok_ours, ok_ikpy, iterations = _single(args)
        batch_times, batch = _batch(args)
        ccd_rows, ccd_default = _ccd_sweeps(100)
        singular = _singularity()
        start = time.perf_counter()
        table = ik.compare_methods(reachable=args.table_reachable,
                                   unreachable=args.table_unreachable)
        table_seconds = time.perf_counter() - start

    print(f"animlib.ik benchmark: single thread, median of {args.repeats} runs; numpy "
          f"{np.__version__}, scipy {scipy.__version__}, ikpy {ikpy.__version__}, Python "
          f"{platform.python_version()}, {platform.machine()}")
    print("\n1. 7-DOF chain, one target at a time (CPU time per solve; wall in brackets)")
    header = f"{'solver':28s} {'targets':>7s} {'ms/solve':>9s} {'wall ms':>8s} {'<= 1e-6 m':>9s}"
    print(header)
    print("-" * len(header))
    print(f"{'animlib DLS (default)':28s} {args.targets:7d} {1e3 * per_ours[0]:9.3f} "
          f"{1e3 * per_ours[1]:8.3f} {ok_ours:9.1%}   ({iterations:.1f} iterations)")
    print(f"{'ikpy inverse_kinematics':28s} {args.ikpy_targets:7d} {1e3 * per_ikpy[0]:9.3f} "
          f"{1e3 * per_ikpy[1]:8.3f} {ok_ikpy:9.1%}")
    print(f"ratio ikpy / animlib: {per_ikpy[0] / per_ours[0]:.1f}x CPU, "
          f"{per_ikpy[1] / per_ours[1]:.1f}x wall (target >= 10x; animlib target <= 1 ms)")

    print(f"\n2. Batched DLS over {args.batch} targets at once: {1e3 * batch_times[0]:.1f} ms CPU "
          f"({1e3 * batch_times[1]:.1f} ms wall), {1e6 * batch_times[0] / args.batch:.1f} us "
          f"per target; {batch.converged.mean():.1%} reached 1e-6 m, "
          f"max {batch.iterations.max()} iterations")

    print("\n3. CCD sweeps on the 7-joint chain (100 reachable targets, chain length 1 m)")
    print(f"{'sweeps':>6s} {'median error m':>15s} {'<= 1e-2 L':>10s} {'<= 1e-4 L':>10s}")
    for sweeps, median, coarse, fine in ccd_rows:
        print(f"{sweeps:6d} {median:15.2e} {coarse:10.1%} {fine:10.1%}")
    print(f"median sweeps to 1e-6 m with the defaults: {ccd_default:.0f}")

    print("\n4a. Near a singularity: planar 7-joint chain started almost straight (1e-3 rad a "
          "joint), targets at 0.999 L, no error clamp")
    print(f"{'method':16s} {'largest joint step rad':>22s} {'median error m':>15s} "
          f"{'max error m':>12s}")
    for method, step, median, worst in singular:
        print(f"{method:16s} {step:22.3g} {median:15.2e} {worst:12.2e}")

    print(f"\n4b. Every method, {args.table_reachable} reachable + {args.table_unreachable} "
          f"unreachable seeded targets per chain (success: error <= 1e-4 of the chain length; "
          f"{table_seconds:.0f} s)")
    header = (f"{'joints':>6s} {'method':17s} {'success':>8s} {'iter':>6s} {'ms/solve':>9s} "
              f"{'median err':>10s} {'max err':>9s} {'unreach gap':>11s} {'NaN':>4s} {'exc':>4s}")
    print(header)
    print("-" * len(header))
    for row in table:
        print(f"{row['joints']:6d} {row['method']:17s} {row['success']:8.1%} "
              f"{row['iterations']:6.0f} {row['time_ms']:9.2f} {row['error_median']:10.1e} "
              f"{row['error_max']:9.1e} {row['unreachable_gap']:11.2e} {row['nan']:4d} "
              f"{row['exceptions']:4d}")
    if args.save:
        with open(args.save, "w", encoding="utf-8") as handle:
            json.dump({"reachable": args.table_reachable, "unreachable": args.table_unreachable,
                       "rows": table,
                       "ccd_sweeps": [{"sweeps": s, "median_error": m, "within_1e-2": a,
                                       "within_1e-4": b} for s, m, a, b in ccd_rows],
                       "singularity": [{"method": m, "largest_step": s, "median_error": e,
                                        "max_error": w} for m, s, e, w in singular]},
                      handle, indent=1)
            handle.write("\n")


if __name__ == "__main__":
    main()
