"""Benchmark animlib.deformation against the issue's targets and libigl where it has the operation.

Run ``python benchmarks/bench_deformation.py`` (options: ``--repeats``,
``--mvc-points``, ``--quick``). Everything runs on one thread (threadpoolctl);
each row is the median of ``--repeats`` runs (at least 5), animlib and its peer
interleaved in the same process. Times are CPU-time medians (wall-clock
medians beside them: the machines are shared).

Rows and peers:

* Laplacian editing, one drag of the handles on a 65,000-vertex closed
  cylinder after factorisation (CHOLMOD from cholespy, and SciPy's SuperLU),
  against libigl's ``min_quad_with_fixed`` on the same quadratic (which
  factorises inside every call: it has no separate solve in its Python API);
* one ARAP local-global iteration on a 10,000-vertex cylinder against
  ``igl.arap_solve`` with ``max_iter = 1``;
* FFD of 1,000,000 points with a 4x4x4 lattice (no peer);
* 3D mean value coordinates of 50,000 points in a 502-vertex cage, and one
  cage deformation after that (the matrix product), no peer (libigl's ``mvc``
  is for polygons);
* 2D mean value coordinates, 100,000 points in a 64-gon, against ``igl.mvc``;
* EFFD against FFD on the same 20,000 points: the world -> lattice inversion
  (Newton) against FFD's linear parametrisation -- the sheet's "slower" con.

Not a test: nothing here asserts timings.
"""

from __future__ import annotations

import argparse
import platform
import warnings

import numpy as np
from _timing import cpu_and_wall


def _median(func, repeats):
    func()
    runs = np.array([cpu_and_wall(func) for _ in range(repeats)])
    return np.median(runs, axis=0)


def _pair(ours, theirs, repeats):
    ours()
    if theirs is not None:
        theirs()
    a, b = [], []
    for _ in range(repeats):
        a.append(cpu_and_wall(ours))
        if theirs is not None:
            b.append(cpu_and_wall(theirs))
    return np.median(a, axis=0), (np.median(b, axis=0) if b else None)


def main(argv=None):
    """Print the benchmark table (median ms, targets, ratios to the peers)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per row (>= 5)")
    parser.add_argument("--mvc-points", type=int, default=50_000, help="points for 3D MVC")
    parser.add_argument("--quick", action="store_true", help="smaller meshes (a smoke run)")
    args = parser.parse_args(argv)
    if args.repeats < 5:
        parser.error("--repeats must be at least 5")
    import igl
    import scipy
    import scipy.sparse as sp
    from threadpoolctl import threadpool_limits

    from animlib import deformation as dm

    rng = np.random.default_rng(0)
    rows = []
    R = args.repeats
    with threadpool_limits(limits=1), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # -- Laplacian editing on 65k vertices ------------------------------------------
        n_around, n_along = (64, 62) if args.quick else (256, 252)
        V, F = dm.cylinder_mesh(0.3, 3.0, n_around, n_along)
        top = np.flatnonzero(V[:, 2] > 1.49)
        bottom = np.flatnonzero(V[:, 2] < -1.49)
        target = V[top] + [0.4, 0.0, -0.1]
        editors = {}
        for solver in ("cholmod", "superlu"):
            cpu, wall = cpu_and_wall(lambda s=solver: editors.__setitem__(
                s, dm.LaplacianEditor(V, F, top, bottom, solver=s)))
            editors[solver + "_factor"] = cpu
        L = dm.laplacian_matrix(V, F)
        Delta = sp.diags(-1.0 / L.diagonal()) @ L
        A = (Delta.T @ Delta).tocsc()
        B = -(Delta.T @ (Delta @ V))
        known = np.concatenate([top, bottom]).astype(np.int64)
        Y = np.vstack([target, V[bottom]])
        Aeq, Beq = sp.csc_matrix((0, len(V))), np.zeros((0, 3))
        igl_call = lambda: igl.min_quad_with_fixed(A, B, known, Y, Aeq, Beq, True)  # noqa: E731
        for solver in ("cholmod", "superlu"):
            ours, theirs = _pair(lambda s=solver: editors[s].solve(target),
                                 igl_call if solver == "cholmod" else None, R)
            if solver == "cholmod":
                igl_time = theirs
            rows.append((f"Laplacian drag, {len(V):,} verts ({solver})", ours, 15.0,
                         igl_time, "igl.min_quad_with_fixed",
                         f"factorised once in {editors[solver + '_factor']:.1f} s CPU"))
        # -- ARAP iteration ---------------------------------------------------------------
        Va, Fa = dm.cylinder_mesh(0.3, 3.0, 100, 99)
        ta = np.flatnonzero(Va[:, 2] > 1.49)
        ba = np.flatnonzero(Va[:, 2] < -1.49)
        goal = Va[ta] + [0.5, 0.0, -0.2]
        editor = dm.ARAPEditor(Va, Fa, ta, ba)
        data = igl.ARAPData()
        data.energy = igl.ARAP_ENERGY_TYPE_SPOKES
        data.max_iter = 1
        igl.arap_precomputation(Va, Fa, 3, np.concatenate([ta, ba]).astype(np.int32), data)
        U0 = Va.copy()
        U0[ta] = goal
        bc = np.vstack([goal, Va[ba]])
        ours, theirs = _pair(lambda: editor.solve(goal, iterations=1),
                             lambda: igl.arap_solve(bc, data, U0), R)
        rows.append((f"ARAP iteration, {len(Va):,} verts", ours, None, theirs, "igl.arap_solve", ""))
        # -- FFD ------------------------------------------------------------------------------
        n_ffd = 100_000 if args.quick else 1_000_000
        P = dm.lattice_control_points([0, 0, 0], np.eye(3), (4, 4, 4))
        P = P + 0.1 * rng.normal(size=P.shape)
        pts = rng.uniform(size=(n_ffd, 3))
        ours = _median(lambda: dm.ffd(pts, [0, 0, 0], np.eye(3), P), R)
        rows.append((f"FFD 4x4x4, {n_ffd:,} points", ours, 50.0, None, "-", ""))
        # -- 3D MVC -------------------------------------------------------------------------
        n_mvc = 5_000 if args.quick else args.mvc_points
        Vc, Fc = dm.cylinder_mesh(1.0, 2.0, 25, 19)
        inside = rng.uniform(-0.6, 0.6, size=(n_mvc, 3))
        holder = {}
        ours = _median(lambda: holder.__setitem__("W", dm.mean_value_coordinates(inside, Vc, Fc)), R)
        rows.append((f"3D MVC precompute, {n_mvc:,} x {len(Vc)}", ours, 2000.0, None, "-", ""))
        W = holder["W"]
        moved = Vc + 0.1 * rng.normal(size=Vc.shape)
        ours = _median(lambda: dm.cage_deform(W, moved), R)
        rows.append(("3D MVC deformation (W @ V')", ours, 20.0, None, "-", ""))
        # -- 2D MVC vs igl.mvc ------------------------------------------------------------------
        angle = np.linspace(0, 2 * np.pi, 64, endpoint=False)
        poly = np.stack([np.cos(angle), np.sin(angle)], 1) * (1 + 0.2 * np.cos(5 * angle))[:, None]
        q = rng.uniform(-0.6, 0.6, size=(20_000 if args.quick else 100_000, 2))
        ours, theirs = _pair(lambda: dm.mean_value_coordinates(q, poly), lambda: igl.mvc(q, poly), R)
        rows.append((f"2D MVC, {len(q):,} points x 64", ours, None, theirs, "igl.mvc", ""))
        # -- EFFD vs FFD -------------------------------------------------------------------------
        lattice = dm.cylindrical_lattice(1.0, 2.0)
        r = np.sqrt(rng.uniform(0, 1, 20_000)) * 0.98
        a = rng.uniform(0, 2 * np.pi, 20_000)
        cyl = np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-0.98, 0.98, 20_000)], 1)
        box = dm.lattice_control_points([-1, -1, -1], 2 * np.eye(3), (4, 4, 4))
        ours, theirs = _pair(lambda: dm.effd_parameters(cyl, lattice),
                             lambda: dm.ffd_parameters(cyl, [-1, -1, -1], 2 * np.eye(3)), R)
        rows.append(("EFFD inversion (Newton), 20,000 pts", ours, None, theirs,
                     "FFD parametrisation", "the sheet's con: numerical inversion"))
        params = dm.effd_parameters(cyl, lattice)
        ours, theirs = _pair(lambda: dm.effd(cyl, lattice, lattice.control_points, params=params),
                             lambda: dm.ffd(cyl, [-1, -1, -1], 2 * np.eye(3), box), R)
        rows.append(("EFFD evaluation, 20,000 pts", ours, None, theirs, "FFD evaluation", ""))
    print(f"animlib.deformation benchmark: single thread, median of {R} runs")
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, libigl (igl) 2.6, Python "
          f"{platform.python_version()}, {platform.machine()}")
    header = (f"{'operation':42s} {'ms':>9s} {'wall ms':>9s} {'target':>7s} {'peer ms':>9s} "
              f"{'ratio':>7s}  peer / note")
    print(header)
    print("-" * len(header))
    for label, ours, target, peer, peer_name, note in rows:
        target_text = f"{target:.0f}" if target else "-"
        peer_text = f"{peer[0] * 1e3:9.1f}" if peer is not None else f"{'-':>9s}"
        ratio = f"{ours[0] / peer[0]:7.3f}" if peer is not None else f"{'-':>7s}"
        print(f"{label:42s} {ours[0] * 1e3:9.1f} {ours[1] * 1e3:9.1f} {target_text:>7s} "
              f"{peer_text} {ratio}  {peer_name} {note}")
    print("ms = median CPU time, wall ms = median wall-clock time; target = the issue's bound (ms); "
          "ratio = animlib / peer (CPU), < 1 means animlib is faster")
    return rows


if __name__ == "__main__":
    main()
