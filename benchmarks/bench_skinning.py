"""Benchmark animlib.skinning: LBS and DQS of 100,000 vertices, 50 bones, 4 influences.

Run ``python benchmarks/bench_skinning.py`` (options: ``--vertices``, ``--bones``,
``--influences``, ``--frames``, ``--repeats``). Everything runs on one thread
(threadpoolctl); each row is the median of ``--repeats`` runs (at least 5),
the rows interleaved within each repetition so that machine noise hits them
alike. Times are per frame, CPU time (``time.process_time``) with the
wall-clock median beside it.

Rows: ``linear_blend_skinning`` (CSR weights, validation of weights and
transforms included, one frame per call, then a batch of ``--frames``
frames per call); the precomputed sparse LBS matrix (`build_lbs_matrix` once,
`skin_with_lbs_matrix` per frame); ``dual_quaternion_skinning``; and libigl's
path, the dense ``igl.lbs_matrix(V, W)`` times the stacked transforms (its
build is timed once too). Targets of issue 10: LBS <= 4 ms a frame, DQS <= 2x
LBS. Not a test: nothing here asserts timings.
"""

from __future__ import annotations

import argparse
import platform

import numpy as np
from _timing import cpu_and_wall


def _setup(n_vertices, n_bones, k, n_frames, rng):
    from scipy.spatial.transform import Rotation

    from animlib import skinning as sk

    vertices = rng.normal(size=(n_vertices, 3))
    weights = sk.limit_influences(rng.uniform(size=(n_vertices, n_bones)) ** 8, k=k)
    transforms = np.tile(np.eye(4), (n_frames, n_bones, 1, 1))
    transforms[..., :3, :3] = Rotation.random(n_frames * n_bones, random_state=rng).as_matrix(
    ).reshape(n_frames, n_bones, 3, 3)
    transforms[..., :3, 3] = rng.normal(size=(n_frames, n_bones, 3))
    return vertices, weights, transforms


def main(argv=None):
    """Print the benchmark table (median ms per frame; ratios to LBS and to libigl)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vertices", type=int, default=100_000)
    parser.add_argument("--bones", type=int, default=50)
    parser.add_argument("--influences", type=int, default=4)
    parser.add_argument("--frames", type=int, default=10, help="frames in the batched rows")
    parser.add_argument("--repeats", type=int, default=7, help="runs per row (>= 5)")
    args = parser.parse_args(argv)
    if args.repeats < 5:
        parser.error("--repeats must be at least 5")
    import igl
    import scipy
    from threadpoolctl import threadpool_limits

    from animlib import skinning as sk

    rng = np.random.default_rng(0)
    V, W, T = _setup(args.vertices, args.bones, args.influences, args.frames, rng)
    frames = args.frames
    with threadpool_limits(limits=1):
        build_ours = np.median([cpu_and_wall(lambda: sk.build_lbs_matrix(V, W))[0]
                                for _ in range(args.repeats)])
        dense = W.toarray()
        build_igl = np.median([cpu_and_wall(lambda: igl.lbs_matrix(V, dense))[0]
                               for _ in range(3)])
        M = sk.build_lbs_matrix(V, W)
        M_igl = igl.lbs_matrix(V, dense)
        stacked = np.ascontiguousarray(T[0, :, :3, :].transpose(0, 2, 1).reshape(-1, 3))
        # the same answer from every path (the benchmark compares like with like)
        reference = M_igl @ stacked
        assert np.allclose(sk.linear_blend_skinning(V, W, T[0]), reference, atol=1e-9)
        assert np.allclose(sk.skin_with_lbs_matrix(M, T[0]), reference, atol=1e-9)
        cases = [
            ("linear_blend_skinning (CSR), 1 frame", lambda: sk.linear_blend_skinning(V, W, T[0]), 1),
            (f"linear_blend_skinning (CSR), {frames} frames",
             lambda: sk.linear_blend_skinning(V, W, T), frames),
            ("skin_with_lbs_matrix (precomputed), 1 frame",
             lambda: sk.skin_with_lbs_matrix(M, T[0]), 1),
            (f"skin_with_lbs_matrix (precomputed), {frames} frames",
             lambda: sk.skin_with_lbs_matrix(M, T), frames),
            ("dual_quaternion_skinning (CSR), 1 frame",
             lambda: sk.dual_quaternion_skinning(V, W, T[0]), 1),
            (f"dual_quaternion_skinning (CSR), {frames} frames",
             lambda: sk.dual_quaternion_skinning(V, W, T), frames),
            ("libigl lbs_matrix (dense) @ T, 1 frame", lambda: M_igl @ stacked, 1),
        ]
        for _, func, _ in cases:
            func()  # warm up
        times = {label: [] for label, _, _ in cases}
        for _ in range(args.repeats):  # interleaved
            for label, func, per in cases:
                cpu, wall = cpu_and_wall(func)
                times[label].append((cpu / per, wall / per))
    medians = {label: np.median(np.array(t), axis=0) for label, t in times.items()}
    lbs = medians["linear_blend_skinning (CSR), 1 frame"][0]
    igl_time = medians["libigl lbs_matrix (dense) @ T, 1 frame"][0]
    print(f"animlib.skinning benchmark: {args.vertices:,} vertices, {args.bones} bones, "
          f"{args.influences} influences (CSR), single thread, median of {args.repeats} runs")
    from importlib.metadata import version

    print(f"numpy {np.__version__}, scipy {scipy.__version__}, libigl {version('libigl')}, "
          f"Python {platform.python_version()}, {platform.machine()}")
    header = (f"{'path':48s} {'ms/frame':>9s} {'wall':>7s} {'/ LBS':>6s} {'/ libigl':>8s}")
    print(header)
    print("-" * len(header))
    for label, (cpu, wall) in medians.items():
        print(f"{label:48s} {cpu * 1e3:9.2f} {wall * 1e3:7.2f} {cpu / lbs:6.2f} "
              f"{cpu / igl_time:8.3f}")
    print(f"set-up (once a binding): build_lbs_matrix {build_ours * 1e3:.1f} ms, "
          f"igl.lbs_matrix {build_igl * 1e3:.1f} ms")
    dqs = medians["dual_quaternion_skinning (CSR), 1 frame"][0]
    print(f"targets: LBS <= 4 ms a frame -> {lbs * 1e3:.2f} ms (precomputed matrix "
          f"{medians['skin_with_lbs_matrix (precomputed), 1 frame'][0] * 1e3:.2f} ms); "
          f"DQS <= 2x LBS -> {dqs / lbs:.2f}x")
    return medians


if __name__ == "__main__":
    main()
