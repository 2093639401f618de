"""Benchmark animlib.keyframes against SciPy's interpolators.

Run ``python benchmarks/bench_keyframes.py`` (options: ``--keys``, ``--queries``,
``--repeats``). One thread (threadpoolctl); each row is the median CPU time of
``--repeats`` runs (at least 5), animlib and SciPy interleaved within each
repetition in the same process; ``ratio`` is animlib / SciPy in CPU time and
``wall`` the same ratio in wall-clock time (below 1: animlib is faster).

Rows: building and evaluating a Catmull-Rom or TCB spline (SciPy:
``CubicHermiteSpline`` built from the same tangents, which SciPy does not compute
itself), evaluating a built spline (animlib evaluates through SciPy's ``PPoly``
after validating the query times), a de Casteljau Bézier against
``scipy.interpolate.BPoly`` and arc-length reparametrisation against SciPy's
``quad`` of the speed, and squash-and-stretch matrices (no peer). Every animlib
call includes its input validation.
Not a test: nothing here asserts timings.
"""

from __future__ import annotations

import argparse
import platform

import numpy as np
from _timing import cpu_and_wall


def _cases(keys, queries, rng):
    from scipy.integrate import quad
    from scipy.interpolate import BPoly, CubicHermiteSpline

    from animlib import keyframes as kf

    times = np.cumsum(rng.uniform(0.1, 1.0, keys))
    values = rng.normal(size=(keys, 3))
    t = np.sort(rng.uniform(times[0], times[-1], queries))
    spline = kf.catmull_rom(times, values)
    tangents = spline.out_tangents
    reference = CubicHermiteSpline(times, values, tangents, axis=0)
    control = rng.normal(size=(8, 3))
    u = rng.uniform(0, 1, queries)
    bpoly = BPoly(control[:, None, :], [0.0, 1.0])
    small = kf.catmull_rom(times[:12], values[:12])
    g_n = 4097

    def scipy_length():
        speed = lambda x: np.linalg.norm(small.derivative(x))
        return sum(quad(speed, a, b)[0] for a, b in zip(times[:11], times[1:12]))

    return [
        ("catmull_rom build + evaluate", lambda: kf.catmull_rom(times, values)(t),
         lambda: CubicHermiteSpline(times, values, tangents, axis=0)(t)),
        ("spline evaluate only", lambda: spline(t), lambda: reference(t)),
        ("kochanek_bartels build (T, C, B) + evaluate", lambda: kf.kochanek_bartels(times, values, 0.3, 0.2, -0.1)(t),
         lambda: CubicHermiteSpline(times, values, tangents, axis=0)(t)),
        ("bezier degree 7", lambda: kf.bezier(control, u), lambda: bpoly(u)),
        (f"arc length, 12 keys ({g_n} samples vs quad)",
         lambda: kf.arc_length_reparametrize(small, times[0], times[11], n_samples=g_n).length, scipy_length),
        ("squash_stretch", lambda: kf.squash_stretch(rng.normal(size=(queries, 3)), np.full(queries, 1.5)),
         None),
    ]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keys", type=int, default=200)
    parser.add_argument("--queries", type=int, default=200_000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    repeats = max(5, args.repeats)
    from threadpoolctl import threadpool_limits

    rng = np.random.default_rng(0)
    with threadpool_limits(1):
        cases = _cases(args.keys, args.queries, rng)
        print(f"animlib.keyframes vs SciPy, {args.keys} keys, {args.queries} queries, "
              f"median of {repeats}, one thread ({platform.python_implementation()} {platform.python_version()})")
        print(f"{'case':45s} {'animlib ms':>11s} {'SciPy ms':>9s} {'ratio':>6s} {'wall':>6s}")
        for label, ours, theirs in cases:
            ours_cpu, ours_wall, theirs_cpu, theirs_wall = [], [], [], []
            for _ in range(repeats):
                c, w = cpu_and_wall(ours)
                ours_cpu.append(c)
                ours_wall.append(w)
                if theirs is not None:
                    c, w = cpu_and_wall(theirs)
                    theirs_cpu.append(c)
                    theirs_wall.append(w)
            a = np.median(ours_cpu) * 1e3
            if theirs is None:
                print(f"{label:45s} {a:11.2f} {'-':>9s} {'-':>6s} {'-':>6s}")
                continue
            b = np.median(theirs_cpu) * 1e3
            wall = np.median(ours_wall) / np.median(theirs_wall)
            print(f"{label:45s} {a:11.2f} {b:9.2f} {a / b:6.2f} {wall:6.2f}")


if __name__ == "__main__":
    main()
