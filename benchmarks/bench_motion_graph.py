"""Benchmark Kovar's frame-distance matrix: animlib.motion_graph.distance_matrix.

Run ``python benchmarks/bench_motion_graph.py`` (options: ``--frames``, ``--window``,
``--repeats``). Target (issue): the distance matrix of 2,000 x 2,000 frames with a
window of 10 frames in <= 10 s on one thread. The peer is the same closed form applied
pair by pair (``align_frames`` in a loop, as a direct transcription of the paper
would do), timed on a block of pairs in the same run and scaled to the full matrix.
One thread (threadpoolctl); medians of ``--repeats`` runs; CPU and wall time.
Not a test: nothing here asserts timings.
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import cpu_and_wall


def main(argv=None):
    from threadpoolctl import threadpool_limits

    from animlib.motion_graph import align_frames, distance_matrix, make_turning_walk
    from animlib.skeleton import clip_forward_kinematics

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=2000, help="windows per motion")
    parser.add_argument("--window", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--loop-pairs", type=int, default=40, help="pairs per side for the loop peer")
    args = parser.parse_args(argv)

    n_total = args.frames + args.window - 1
    clip = make_turning_walk(0.3, cycles=int(np.ceil(n_total / 30)) + 1)
    _, positions = clip_forward_kinematics(clip)
    positions = positions[:n_total]
    rng = np.random.default_rng(0)
    other = positions[rng.permutation(n_total)]  # a second, shuffled motion: no structure to exploit
    w = args.window
    m = args.loop_pairs

    def vectorised():
        distance_matrix(positions, other, w)

    def loop():
        for i in range(m):
            for j in range(m):
                align_frames(positions[i:i + w], other[j:j + w])

    rows = {"vectorised": [], "loop": []}
    with threadpool_limits(1):
        for _ in range(max(args.repeats, 5)):
            rows["vectorised"].append(cpu_and_wall(vectorised))
            rows["loop"].append(cpu_and_wall(loop))
    scale = (args.frames / m) ** 2
    vec_cpu, vec_wall = np.median(rows["vectorised"], axis=0)
    loop_cpu, loop_wall = np.median(rows["loop"], axis=0) * scale
    print(f"Kovar frame distance, {args.frames} x {args.frames} windows of {w} frames, "
          f"{positions.shape[1]} joints, one thread, median of {max(args.repeats, 5)}")
    print(f"{'method':<34}{'CPU s':>10}{'wall s':>10}")
    print(f"{'animlib.distance_matrix':<34}{vec_cpu:>10.3f}{vec_wall:>10.3f}   target <= 10 s")
    print(f"{'align_frames per pair (scaled)':<34}{loop_cpu:>10.1f}{loop_wall:>10.1f}   "
          f"({m} x {m} pairs timed, x{scale:.0f})")
    print(f"speed-up of the vectorised matrix over the pair loop: {loop_cpu / vec_cpu:.0f}x (CPU)")


if __name__ == "__main__":
    main()
