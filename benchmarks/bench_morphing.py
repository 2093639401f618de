"""Benchmark animlib.morphing and animlib.blending against scikit-image and SciPy peers.

Run ``python benchmarks/bench_morphing.py`` (options: ``--repeats``, ``--vertices``).
Everything runs on one thread (threadpoolctl); each row is the median of
``--repeats`` runs (at least 5), ours and the peer interleaved in the same
process. Times are CPU-time medians (``time.process_time``; on one thread the
work done, far less disturbed by other processes than wall time); ``wall`` is
the median wall-clock time.

Rows and their targets (issue 12):

* one Beier-Neely morph frame (both warps + the dissolve) of skimage's
  512x512 RGB astronaut with 10 line pairs: <= 100 ms. The peer is
  ``skimage.transform.warp`` with a ``PiecewiseAffineTransform`` fitted to
  the same line end points plus the image corners (a different, piecewise
  affine warp of the same features), twice per frame, plus the dissolve;
* intrinsic shape blending of a 10,000-vertex polygon (one ``t``): <= 5 ms.
  There is no library peer; ``linear_blend`` and scipy's SLSQP on the same
  objective for a 100-vertex polygon are printed for scale.

Not a test: nothing here asserts timings.
"""

from __future__ import annotations

import argparse
import platform

import numpy as np
from _timing import cpu_and_wall


def _morph_cases(rng):
    from skimage import data, transform

    from animlib import morphing as mo

    image_0 = data.astronaut() / 255.0
    image_1 = transform.resize(data.coffee(), (512, 512, 3), order=1)  # float in [0, 1]
    p = rng.uniform(60, 450, size=(10, 2))
    angle = rng.uniform(0, 2 * np.pi, 10)
    q = p + 40 * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    lines_0 = np.stack([p, q], axis=1)
    lines_1 = lines_0 + rng.normal(0, 12, size=lines_0.shape)
    t = 0.5
    corners = np.array([[0, 0], [511, 0], [0, 511], [511, 511]], float)

    def skimage_frame():
        lines_t = (1 - t) * lines_0 + t * lines_1
        out = []
        for image, lines in ((image_0, lines_0), (image_1, lines_1)):
            # warp wants the map from output to input coordinates
            tform = transform.PiecewiseAffineTransform.from_estimate(
                np.vstack([lines_t.reshape(-1, 2), corners]), np.vstack([lines.reshape(-1, 2), corners]))
            out.append(transform.warp(image, tform, order=1, mode="edge"))
        return (1 - t) * out[0] + t * out[1]

    return [
        ("Beier-Neely frame 512^2 RGB, 10 pairs (float32)", 100.0,
         lambda: mo.beier_neely_morph(image_0, image_1, lines_0, lines_1, t, dtype=np.float32),
         "skimage PiecewiseAffine x2", skimage_frame),
        ("Beier-Neely frame 512^2 RGB, 10 pairs (float64)", 100.0,
         lambda: mo.beier_neely_morph(image_0, image_1, lines_0, lines_1, t),
         "skimage PiecewiseAffine x2", skimage_frame),
    ]


def _blend_cases(rng, n):
    from scipy.optimize import minimize

    from animlib import blending as bl

    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    a = np.stack([np.cos(angle), np.sin(angle)], axis=1) * (1 + 0.1 * np.sin(7 * angle))[:, None]
    b = np.stack([1.5 * np.cos(angle + 0.3), np.sin(angle + 0.3)], axis=1) * (1 + 0.05 * rng.random(n))[:, None]
    small_a, small_b = bl.resample_polygon(a, 100), bl.resample_polygon(b, 100)

    def slsqp_100():
        tw = bl.edge_tweaks(small_a, small_b, 0.4)
        c, s, base, w = np.cos(tw.alphas), np.sin(tw.alphas), tw.base_lengths, tw.length_scales**2
        return minimize(lambda x: np.sum(x**2 / w), np.zeros(100), jac=lambda x: 2 * x / w, method="SLSQP",
                        constraints=[{"type": "eq", "fun": lambda x: [np.sum((base + x) * c), np.sum((base + x) * s)],
                                      "jac": lambda x: np.stack([c, s])}])

    return [
        (f"intrinsic_blend, {n:,} vertices", 5.0, lambda: bl.intrinsic_blend(a, b, 0.4),
         f"linear_blend {n:,}", lambda: bl.linear_blend(a, b, 0.4)),
        ("intrinsic_blend, 100 vertices", None, lambda: bl.intrinsic_blend(small_a, small_b, 0.4),
         "SLSQP same problem, 100", slsqp_100),
    ]


def main(argv=None):
    """Print the benchmark table (CPU-time medians in ms, the target and the peer's time)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per row (>= 5)")
    parser.add_argument("--vertices", type=int, default=10_000, help="polygon size for intrinsic blending")
    args = parser.parse_args(argv)
    if args.repeats < 5:
        parser.error("--repeats must be at least 5")
    import scipy
    import skimage
    from threadpoolctl import threadpool_limits

    rng = np.random.default_rng(0)
    rows = []
    with threadpool_limits(limits=1):
        for label, target, ours, peer_label, peer in _morph_cases(rng) + _blend_cases(rng, args.vertices):
            times_ours, times_peer = [], []
            ours()
            peer()
            for _ in range(args.repeats):  # interleaved
                times_ours.append(cpu_and_wall(ours))
                times_peer.append(cpu_and_wall(peer))
            med_ours = np.median(np.array(times_ours), axis=0)
            med_peer = np.median(np.array(times_peer), axis=0)
            rows.append((label, target, med_ours, peer_label, med_peer))
    print(f"animlib.morphing / animlib.blending benchmark: single thread, median of {args.repeats} runs")
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, scikit-image {skimage.__version__}, "
          f"Python {platform.python_version()}, {platform.machine()}")
    header = (f"{'operation':50s} {'ms':>7s} {'wall':>7s} {'target':>7s} {'ok':>3s}   "
              f"{'peer':28s} {'peer ms':>8s} {'ratio':>6s}")
    print(header)
    print("-" * len(header))
    for label, target, ours, peer_label, peer in rows:
        ok = "" if target is None else ("yes" if ours[0] * 1e3 <= target else "NO")
        target_text = "" if target is None else f"{target:.0f}"
        print(f"{label:50s} {ours[0] * 1e3:7.1f} {ours[1] * 1e3:7.1f} {target_text:>7s} {ok:>3s}   "
              f"{peer_label:28s} {peer[0] * 1e3:8.1f} {ours[0] / peer[0]:6.2f}")
    print("ms = median CPU time per call; wall = median wall-clock time; ratio = animlib / peer (CPU)")
    return rows


if __name__ == "__main__":
    main()
