"""Benchmark: a 64x64 mass-spring cloth (4,096 particles, structural + shear + bend springs).

Targets of the course issue (single thread, medians): an implicit (Baraff &
Witkin) step in at most 20 ms and an explicit step in at most 2 ms.

The cloth is 1 m x 1 m, 0.2 kg/m^2 (0.2 kg in all, 49 mg a particle),
pinned at its two top corners, measured after it has fallen from horizontal
for 10 steps of 1/30 s (a state with bending and stretching everywhere).  Two
materials, both reported:

* stiff (the typical cloth, and the issue's case), k = 1000 / 1000 / 100 N/m
  (structural / shear / bend), damping 1 / 1 / 0.1 N s/m:
  :math:`h^2 k / m \\approx 2.3\\cdot 10^4` at h = 1/30; the largest spring
  strain of the falling cloth is about 8 % (printed below), inside Provot's
  10 %;
* soft, k = 100 / 100 / 10 N/m, damping 0.1 / 0.1 / 0.01 N s/m: ten times
  softer, about 34 % strain, too stretchy for woven cloth; shown for how the
  solvers depend on the stiffness, not as a target.

Every implicit row solves to a stated tolerance (Baraff & Witkin's test in the
block-Jacobi norm, :func:`animlib.cloth.block_jacobi_pcg`) with no iteration
cap unless the row says "cap"; the "dv error" column is
:math:`\\lVert\\Delta v - \\Delta v_{LU}\\rVert / \\lVert\\Delta v_{LU}\\rVert`
against SuperLU on the same system, measured in the same run.  "before" rows
run the previous solver path (the paper's filtered PCG with block Jacobi on
the full BSR system, :func:`animlib.cloth.filtered_pcg`; it shares the new,
faster assembly), "after" rows the eliminated free-DOF CSR system of
:func:`animlib.cloth.implicit_step` with block Jacobi alone, with the additive
two-level preconditioner (block Jacobi + coarse correction on 4 x 4 particle
aggregates, rebuilt every step) and with deflation by the same coarse space
(:func:`animlib.cloth.deflated_pcg`, the default).  The four are timed in turn,
run after run; the target is checked on the default.  The row of 30 consecutive default steps also counts, on the
same steps, the iterations of a warm start from the previous step's dv
(Baraff & Witkin's suggestion), which the step does not use because it needs
more iterations than a start from 0.  If PyAMG is installed, a smoothed-aggregation AMG
preconditioner (rebuilt on the current matrix) is measured too, as an
alternative that was tried.

Run: ``.venv/bin/python benchmarks/bench_cloth.py``
"""

from __future__ import annotations

import dataclasses
import os
import time

import numpy as np
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from animlib import cloth
from animlib.cloth.implicit import implicit_solve as raw_implicit_step
from _timing import cpu_and_wall

SHAPE = (64, 64)
RUNS = 9
MATERIALS = {
    "stiff": dict(stiffness=(1000.0, 1000.0, 100.0), damping=(1.0, 1.0, 0.1)),
    "soft": dict(stiffness=(100.0, 100.0, 10.0), damping=(0.1, 0.1, 0.01)),
}


class Ms(float):
    """A wall-clock median in ms that also carries the median CPU time of the process."""

    def __new__(cls, wall, cpu):
        value = super().__new__(cls, wall)
        value.cpu = cpu
        return value


def _median_ms(fun, runs=RUNS, repeat=1):
    """Median wall-clock (and CPU) time of ``fun`` in ms over ``runs`` runs of ``repeat`` calls."""
    fun()  # warm up
    walls, cpus = [], []
    for _ in range(runs):
        start, start_cpu = time.perf_counter(), time.process_time()
        for _ in range(repeat):
            fun()
        walls.append((time.perf_counter() - start) / repeat)
        cpus.append((time.process_time() - start_cpu) / repeat)
    return Ms(1e3 * float(np.median(walls)), 1e3 * float(np.median(cpus)))


def _paired_median_ms(*functions, runs=RUNS):
    """Medians of several functions timed in turn, run after run (fair under a changing machine load)."""
    for fun in functions:
        fun()
    samples = [([], []) for _ in functions]
    for _ in range(runs):
        for (walls, cpus), fun in zip(samples, functions):
            cpu, wall = cpu_and_wall(fun)
            walls.append(wall)
            cpus.append(cpu)
    return tuple(Ms(1e3 * float(np.median(w)), 1e3 * float(np.median(c))) for w, c in samples)


def _setup(material="stiff"):
    state, params = cloth.build_grid_cloth(SHAPE, size=(1.0, 1.0), density=0.2, pinned="top_corners",
                                           **MATERIALS[material])
    exact = dataclasses.replace(params, linear_solver="direct")  # the measured state does not depend on the solver
    falling = cloth.simulate(cloth.implicit_step, state, exact, 1 / 30, 10).final
    return falling, params


def _before_step(state, params, dt, tol, max_iter=5000):
    """The previous solver path: filtered PCG on the full block-sparse system."""
    A, b = cloth.assemble_system(state, params, dt)
    free = np.repeat(params.inv_mass > 0, 3)
    dv, iterations = cloth.filtered_pcg(A, b, free, tol=tol, max_iter=max_iter,
                                        block_diagonal=A.data[cloth.precompute(params).pattern.diagonal])
    return state.velocities + dv.reshape(-1, 3), iterations


def _amg_rows(state, params, h, dv_direct, tol):
    try:
        import pyamg
    except ImportError:
        return [("  AMG-PCG (pyamg): not installed", Ms(float("nan"), float("nan")), "")]
    Af, bf, _, free_particles = cloth.free_system(state, params, h)
    Ab = Af.tobsr(blocksize=(3, 3))
    translations = np.kron(np.ones((free_particles.size, 1)), np.eye(3))

    def setup():
        return pyamg.smoothed_aggregation_solver(Ab, B=translations)

    setup_ms = _median_ms(setup, runs=3)
    preconditioner = setup().aspreconditioner(cycle="V")
    count = []

    def solve():
        count.clear()
        return spla.cg(Ab, bf, rtol=tol, M=preconditioner, maxiter=5000, callback=lambda _: count.append(1))[0]

    solve_ms = _median_ms(solve, runs=3)
    error = np.linalg.norm(solve() - dv_direct[free_particles].ravel()) / np.linalg.norm(dv_direct)
    return [("  AMG set-up (pyamg SA, 3 translation modes)", setup_ms, "per matrix"),
            (f"  AMG-PCG solve, scipy cg rtol {tol:g} (2-norm)", solve_ms,
             f"{len(count)} it, dv error {error:.1e}"),
            ("  AMG alternative: set-up + solve (sum, not run)", Ms(setup_ms + solve_ms, setup_ms.cpu + solve_ms.cpu),
             "+ assembly")]


def _default_iterations(state, params, h, x0=None):
    """PCG iterations of the default (deflated) solve of the free system, from ``x0`` (0 by default), and dv_f."""
    A, b, blocks, _ = cloth.free_system(state, params, h)
    space = cloth.coarse_space(params, params.coarse_spacing)
    x, iterations = cloth.deflated_pcg(A, b, blocks, space.prolongation, tol=params.cg_tol,
                                       max_iter=params.cg_max_iter, x0=x0)
    return iterations, x


def _sequence_row(state, params, h, n_steps=30):
    """Median time and iteration range of consecutive default implicit steps of the falling cloth.

    Also counts, on the same steps, the iterations of a warm start from the
    previous step's dv (Baraff & Witkin's suggestion; not used by the step).
    """
    walls, cpus, iterations, cold, warm = [], [], [], [], []
    previous = None
    for _ in range(n_steps):
        iterations.append(raw_implicit_step(state, params, h)[2])
        count, dv = _default_iterations(state, params, h)
        if previous is not None:
            cold.append(count)
            warm.append(_default_iterations(state, params, h, x0=previous)[0])
        previous = dv
        start, start_cpu = time.perf_counter(), time.process_time()
        state = cloth.implicit_step(state, params, h)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - start_cpu)
    return (f"  after: {n_steps} consecutive default steps, median per step",
            Ms(1e3 * float(np.median(walls)), 1e3 * float(np.median(cpus))),
            f"{min(iterations)}-{max(iterations)} it (median {int(np.median(iterations))}); "
            f"warm start from the previous dv: median {np.median(warm):.0f} it vs {np.median(cold):.0f} from 0")


def _implicit_rows(material):
    state, params = _setup(material)
    rows = []
    strain = float(cloth.strains(state.positions, params).max())
    for h, label in ((1 / 30, "1/30"), (0.01, "0.01")):
        direct = dataclasses.replace(params, linear_solver="direct")
        direct_ms = _median_ms(lambda: raw_implicit_step(state, direct, h), runs=3)
        dv_direct = raw_implicit_step(state, direct, h)[1] - state.velocities
        scale = np.linalg.norm(dv_direct)

        def error(v_new):
            return np.linalg.norm(v_new - state.velocities - dv_direct) / scale

        rows.append((f"[{material}, h = {label}] direct: SuperLU step", direct_ms, "exact (reference)"))
        for tol in (1e-2, 1e-3, 1e-4):
            v_before, it_before = _before_step(state, params, h, tol)
            jacobi = dataclasses.replace(params, cg_tol=tol, cg_max_iter=5000, linear_solver="block_jacobi")
            two_level = dataclasses.replace(params, cg_tol=tol, cg_max_iter=5000, linear_solver="two_level")
            deflated = dataclasses.replace(params, cg_tol=tol, cg_max_iter=5000, linear_solver="deflated")
            _, v_jacobi, it_jacobi = raw_implicit_step(state, jacobi, h)
            _, v_two, it_two = raw_implicit_step(state, two_level, h)
            _, v_deflated, it_deflated = raw_implicit_step(state, deflated, h)
            before_ms, jacobi_ms, two_ms, deflated_ms = _paired_median_ms(
                lambda: _before_step(state, params, h, tol), lambda: cloth.implicit_step(state, jacobi, h),
                lambda: cloth.implicit_step(state, two_level, h), lambda: cloth.implicit_step(state, deflated, h),
                runs=5)
            rows.append((f"  before: filtered PCG, full BSR, cg_tol {tol:g}", before_ms,
                         f"{it_before} it, dv error {error(v_before):.1e}"))
            rows.append((f"  after: free-DOF block-Jacobi PCG, cg_tol {tol:g}", jacobi_ms,
                         f"{it_jacobi} it, dv error {error(v_jacobi):.1e}"))
            rows.append((f"  after: free-DOF two-level PCG, cg_tol {tol:g}", two_ms,
                         f"{it_two} it, dv error {error(v_two):.1e}"))
            rows.append((f"  after: free-DOF deflated PCG, cg_tol {tol:g}", deflated_ms,
                         f"{it_deflated} it, dv error {error(v_deflated):.1e}"))
        _, v_default, it_default = raw_implicit_step(state, params, h)
        rows.append((f"  after: implicit_step defaults ({params.linear_solver}, cg_tol {params.cg_tol:g}, "
                      f"cap {params.cg_max_iter})",
                     _median_ms(lambda: cloth.implicit_step(state, params, h), runs=5),
                     f"{it_default} it{' = cap, NOT converged' if it_default >= params.cg_max_iter else ''}, "
                     f"dv error {error(v_default):.1e}"))
        v_capped, _ = _before_step(state, params, h, 1e-3, max_iter=100)
        rows.append(("  before: old defaults (cg_tol 0.001, cap 100), full BSR",
                     _median_ms(lambda: _before_step(state, params, h, 1e-3, max_iter=100), runs=5),
                     f"100 it = cap, NOT converged, dv error {error(v_capped):.1e}"))
        if h == 1 / 30:
            Af, bf, blocks, _ = cloth.free_system(state, params, h)
            A, b = cloth.assemble_system(state, params, h)
            free = np.repeat(params.inv_mass > 0, 3)
            asm_before, asm_after = _paired_median_ms(lambda: cloth.assemble_system(state, params, h),
                                                      lambda: cloth.free_system(state, params, h))
            rows.append(("  part: assembly, full BSR A and b (before)", asm_before, f"{A.nnz:,} entries"))
            rows.append(("  part: assembly, free-DOF CSR A_ff and b_f (after)", asm_after, f"{Af.nnz:,} entries"))
            iteration_before, iteration_after = _paired_median_ms(
                lambda: cloth.filtered_pcg(A, b, free, tol=1e-30, max_iter=50,
                                           block_diagonal=A.data[cloth.precompute(params).pattern.diagonal]),
                lambda: cloth.block_jacobi_pcg(Af, bf, blocks, tol=1e-30, max_iter=50))
            rows.append(("  part: one PCG iteration, before", Ms(iteration_before / 50, iteration_before.cpu / 50), ""))
            rows.append(("  part: one PCG iteration, after", Ms(iteration_after / 50, iteration_after.cpu / 50), ""))
            rows += _amg_rows(state, params, h, dv_direct, params.cg_tol)
            rows.append(_sequence_row(state, params, h))
    return strain, rows


def main():
    with threadpool_limits(1):
        start = time.perf_counter()
        state, params = _setup("stiff")
        setup_s = time.perf_counter() - start
        n_springs = params.springs.shape[0]
        h_crit = cloth.critical_time_step("symplectic", params)
        rows = []
        explicit_ms = _median_ms(lambda: cloth.explicit_step(state, params, 0.5 * h_crit, warn=False), repeat=20)
        symplectic_ms = _median_ms(lambda: cloth.symplectic_step(state, params, 0.5 * h_crit, warn=False), repeat=20)
        forces_ms = _median_ms(lambda: cloth.cloth_forces(state.positions, state.velocities, params), repeat=20)
        rows += [("explicit Euler step", explicit_ms, ""),
                 ("symplectic Euler step", symplectic_ms, ""),
                 ("  forces alone", forces_ms, "")]
        strains = {}
        for material in MATERIALS:
            strains[material], material_rows = _implicit_rows(material)
            rows += material_rows

    print(f"cloth {SHAPE[0]}x{SHAPE[1]} = {params.n_particles} particles, {n_springs} springs "
          f"(structural + shear + bend), 1 m x 1 m, 0.2 kg/m^2, set-up {setup_s:.2f} s, "
          f"explicit critical step {h_crit:.2e} s (stiff)")
    print("largest spring strain in the measured state: "
          + ", ".join(f"{name} {100 * value:.1f} %" for name, value in strains.items()))
    print("medians of wall-clock time and of the process's CPU time (the latter is less disturbed by other load)")
    print(f"{'what':62s} {'wall ms':>9s} {'cpu ms':>9s}  notes")
    for name, ms, note in rows:
        print(f"{name:62s} {ms:9.2f} {ms.cpu:9.2f}  {note}")
    solver = params.linear_solver  # the default: _setup keeps the defaults
    label = {"deflated": "deflated PCG", "two_level": "two-level PCG", "block_jacobi": "block-Jacobi PCG"}[solver]
    after = next(ms for name, ms, _ in rows if name.startswith(f"  after: free-DOF {label}, cg_tol 0.001"))
    before = next(ms for name, ms, _ in rows if name.startswith("  before: filtered PCG, full BSR, cg_tol 0.001"))
    print(f"\nratios (same run, stiff, h = 1/30, cg_tol 1e-3): before / after = {before / after:.2f} wall, "
          f"{before.cpu / after.cpu:.2f} cpu; "
          f"after / symplectic step = {after / symplectic_ms:.1f}; explicit needs "
          f"{np.ceil((1 / 30) / h_crit):.0f} steps per 1/30 s frame = "
          f"{np.ceil((1 / 30) / h_crit) * symplectic_ms:.0f} ms")
    print(f"targets: implicit <= 20 ms (stiff, h = 1/30, cg_tol 1e-3, default {solver!r}): "
          f"{'met' if after <= 20 else 'NOT met'} "
          f"({after:.1f} ms wall, {after.cpu:.1f} ms cpu); explicit <= 2 ms: "
          f"{'met' if symplectic_ms <= 2 else 'NOT met'} ({symplectic_ms:.2f} ms wall, {symplectic_ms.cpu:.2f} ms cpu)")
    load = os.getloadavg()
    print(f"machine load average (1, 5, 15 min) at the end: {load[0]:.1f}, {load[1]:.1f}, {load[2]:.1f} on "
          f"{os.cpu_count()} cores (shared machines: compare same-run ratios, not absolutes)")


if __name__ == "__main__":
    main()
