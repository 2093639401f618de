"""Benchmark animlib.morphing3d: implicit-surface fit and grid evaluation, volume morph, voxelisation.

Run ``python benchmarks/bench_morphing3d.py`` (options: ``--repeats``,
``--constraints``, ``--grid``). Everything runs on one thread (threadpoolctl);
each row is the median of ``--repeats`` runs (at least 5), CPU time
(``time.process_time``) and wall time, with the peer measured in the same run:

* fit: a variational implicit surface with ``--constraints`` constraints
  (half on a sphere-like blob, half normal constraints), against
  ``scipy.interpolate.RBFInterpolator(kernel="cubic")`` on the same
  constraints (the same linear system);
* evaluate: that function on a ``--grid``^3 grid, dense (chunked matrix
  products) and narrow band (exact near the zero set, what marching cubes
  needs); the peer is RBFInterpolator on 1/16 of the grid, scaled by 16;
* volume morph: two ``--grid``^3 volumes, one in-between with one box
  feature pair, against two ``scipy.ndimage.affine_transform`` resamplings
  (the same affine map) and the same blend;
* the sheet's pros and cons of volume morphing, measured: voxelisation time
  of a mesh (libigl signed distance per voxel) and the surface error of a
  volume in-between against the mesh method (merged topology) for the same
  morph.

Not a test: nothing here asserts timings.
"""

from __future__ import annotations

import argparse
import platform

import numpy as np
from _timing import cpu_and_wall


def _median(func, repeats):
    func()  # warm up
    runs = np.array([cpu_and_wall(func) for _ in range(repeats)])
    return np.median(runs, axis=0)


def _row(label, ours, peer, target, note=""):
    ratio = ours[0] / peer[0] if peer is not None else float("nan")
    peer_text = f"{peer[0] * 1e3:10.0f}" if peer is not None else f"{'-':>10s}"
    target_text = f"<= {target:.1f} s" if target else ""
    print(f"{label:44s} {ours[0] * 1e3:10.0f} {ours[1] * 1e3:9.0f} {peer_text} {ratio:6.2f} "
          f"{target_text:>10s} {note}")


def main(argv=None):
    """Print the benchmark table (median CPU and wall ms; ratio animlib / peer in CPU time)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per row (>= 5)")
    parser.add_argument("--constraints", type=int, default=2000, help="constraints of the fit")
    parser.add_argument("--grid", type=int, default=128, help="grid nodes per axis")
    args = parser.parse_args(argv)
    if args.repeats < 5:
        parser.error("--repeats must be at least 5")
    import scipy
    from scipy.interpolate import RBFInterpolator
    from scipy.ndimage import affine_transform
    from threadpoolctl import threadpool_limits

    from animlib import morphing3d as m3
    from animlib.morphing3d.volume import _affine

    n, k = args.grid, args.constraints // 2
    box = ([-1.5] * 3, [1.5] * 3)
    print(f"animlib.morphing3d benchmark: {2 * k} constraints, {n}^3 grid, single thread, "
          f"median of {args.repeats} runs")
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}")
    header = (f"{'operation':44s} {'CPU ms':>10s} {'wall ms':>9s} {'peer ms':>10s} {'ratio':>6s} "
              f"{'target':>10s}")
    print(header)
    print("-" * len(header))
    with threadpool_limits(limits=1):
        points, normals = m3.sphere_samples(k, 1.0)
        points = points * (1 + 0.2 * np.sin(3 * points[:, :1]) * np.cos(2 * points[:, 1:2]))
        offset = 0.01 * float(np.linalg.norm(np.ptp(points, axis=0)))
        extra, extra_values = m3.normal_constraints(points, normals, offset)
        all_points = np.concatenate([points, extra])
        all_values = np.concatenate([np.zeros(k), extra_values])
        fit = _median(lambda: m3.variational_implicit(points, np.zeros(k), normals), args.repeats)
        peer_fit = _median(lambda: RBFInterpolator(all_points, all_values, kernel="cubic", degree=1),
                           args.repeats)
        _row(f"variational_implicit fit ({2 * k} constraints)", fit, peer_fit, 2.0)
        f = m3.variational_implicit(points, np.zeros(k), normals)
        peer = RBFInterpolator(all_points, all_values, kernel="cubic", degree=1)
        kept = {}

        def dense_grid():
            kept["dense"] = m3.evaluate_grid(f, *box, n, narrow_band=False)[0]

        dense = _median(dense_grid, max(5, args.repeats // 2))
        g = np.linspace(-1.5, 1.5, n)
        sub = np.stack(np.meshgrid(g[::4], g[::4], g, indexing="ij"), -1).reshape(-1, 3)  # 1/16 of the grid
        peer_eval = _median(lambda: peer(sub), 5) * 16
        _row(f"evaluate on {n}^3, dense (chunked)", dense, peer_eval, 2.0, "(peer: 1/16 of the grid, x16)")
        band = _median(lambda: m3.evaluate_grid(f, *box, n), args.repeats)
        exact = m3.evaluate_grid(f, *box, n)[1].mean()
        _row(f"evaluate on {n}^3, narrow band", band, peer_eval, 2.0,
             f"({100 * exact:.1f} % of nodes exact)")
        values = m3.evaluate_grid(f, *box, n)[0]
        mc = _median(lambda: m3.extract_surface(values, *box, n), args.repeats)
        _row(f"marching cubes of the {n}^3 grid (skimage)", mc, None, None)
        same = [np.array_equal(a, b) for a, b in zip(m3.extract_surface(values, *box, n),
                                                     m3.extract_surface(kept["dense"], *box, n))]
        print(f"{'':44s} (narrow band vs dense: same signs {np.array_equal(np.sign(values), np.sign(kept['dense']))}, "
              f"same marching-cubes vertices and faces {all(same)})")

        # volume morph: one box pair, a sphere into a torus
        S = m3.voxelize_sdf(m3.sdf_sphere, *box, n)
        T = m3.voxelize_sdf(m3.sdf_torus, *box, n)
        fs = [m3.make_feature("box", [0, 0, 0], scales=[2.0, 2.0, 2.0])]
        ft = [m3.make_feature("box", [0.1, 0, 0], np.array([[0.0, 1, 0], [-1, 0, 0], [0, 0, 1]]),
                              scales=[2.8, 2.8, 0.8])]
        morph = _median(lambda: m3.morph_volumes(S, T, fs, ft, 0.5), args.repeats)
        now = m3.interpolate_feature(fs[0], ft[0], 0.5)

        def peer_morph():
            out = []
            for vol, fixed in ((S, fs[0]), (T, ft[0])):
                A, b = _affine(now, fixed)  # world -> world; in index space: x_i = (x - lower) / h
                h, lower = vol.spacing, vol.lower
                Ai = A * (1 / h)[:, None] * h[None, :]
                bi = (A @ lower + b - lower) / h
                out.append(affine_transform(vol.density, Ai, bi, order=1, mode="constant"))
            return 0.5 * out[0] + 0.5 * out[1]

        peer_m = _median(peer_morph, args.repeats)
        _row(f"volume morph, two {n}^3 volumes, one in-between", morph, peer_m, 1.0,
             "(peer: 2 x ndimage.affine_transform)")
        check = np.abs(m3.morph_volumes(S, T, fs, ft, 0.5).density - peer_morph()).max()
        print(f"{'':44s} (max |animlib - peer| density = {check:.1e})")

        # the sheet's cons: voxelisation time and aliasing
        VA, FA = m3.star_blob(4, rng=0)
        for res in (32, 64):
            vox = _median(lambda: m3.voxelize_mesh(VA, FA, *box, res), 5)
            _row(f"voxelise a {len(FA)}-face mesh at {res}^3 (libigl)", vox, None, None,
                 f"({vox[0] / res**3 * 1e6:.1f} us per voxel)")
    print("ms = median CPU time per call; wall = wall-clock ms; ratio = animlib / peer (CPU); "
          "target: the issue's bound on the CPU time")
    print()
    print("Aliasing (走样): a box of half-size 0.4 m moved by 1.2 m, in-between at t = 0.5 (exact: the box at")
    print("the origin). Error = max distance of the in-between's vertices to the exact box and of the box's")
    print("8 corners to the in-between's surface (m): the volume method rounds the sharp edges and corners.")
    import igl

    shift = np.array([0.6, 0.0, 0.0])
    half = np.full(3, 0.4)
    corners = m3.box_mesh(half)[0]

    def errors(V, F):
        to_box = np.abs(m3.sdf_box(V, half)).max()
        to_mesh = np.sqrt(igl.point_mesh_squared_distance(corners, V, np.ascontiguousarray(F))[0].max())
        return to_box, to_mesh

    for res in (32, 64, 128):
        S = m3.voxelize_sdf(lambda x: m3.sdf_box(x, half, -shift), *box, res)
        T = m3.voxelize_sdf(lambda x: m3.sdf_box(x, half, shift), *box, res)
        M = m3.morph_volumes(S, T, [m3.make_feature("point", -shift)], [m3.make_feature("point", shift)], 0.5)
        V, F = m3.extract_surface(M.density, *box, res, level=0.5, inside_above=True)
        h = 3.0 / (res - 1)
        e = errors(V, F)
        print(f"  volume morph {res:4d}^3 (voxel {h * 1e3:5.1f} mm): vertices {e[0] * 1e3:7.2f} mm, "
              f"corners {e[1] * 1e3:7.2f} mm")
    VA, FA = m3.box_mesh(half, -shift)
    VB, FB = m3.box_mesh(half, shift)
    m = m3.merge_topologies(VA, FA, VB, FB, centre_a=-shift, centre_b=shift)
    e = errors(m.at(0.5), m.faces)
    print(f"  mesh morph (merged topology, {len(m.source)} vertices):      vertices {e[0] * 1e3:7.4f} mm, "
          f"corners {e[1] * 1e3:7.4f} mm")


if __name__ == "__main__":
    main()
