"""Benchmark of the small-amplitude Navier-Stokes solver against the shipped Derr et al. data.

Run from anywhere in the checkout (this checkout's package is imported):

    python benchmarks/navier_stokes_solver.py            # every point R <= 100 (a few min)
    python benchmarks/navier_stokes_solver.py --quick    # three points of delta = 3
    python benchmarks/navier_stokes_solver.py --fine     # also the fine mesh (slower)
    python benchmarks/navier_stokes_solver.py --json out.json

On one core (BLAS threads set to 1 before numpy is imported) it solves every point of the
shipped series (xi = 0.5, neutrally buoyant, delta = 3 and 3.5) with R <= 100 on the
default mesh (and the coarse level of its error estimate), one call per series so the
meshes are shared as in use, and prints per point: the shipped v2, ours, the relative
difference, the error estimate (grid-convergence index of two levels), the status, and the seconds of the point (both
levels, mesh generation and assembly included).  ``--fine`` adds the fine mesh and asks
whether the default's error estimate bounds its distance to it.  At the end: the reversal
R of both, the checks of issue 22 (every point with |v2| above 10 % of the series' largest
within 2 %; reversal within 3 %) and the mean seconds per point.  The code that made the
data (nderr/reciprocal_swimming, PETSc + MPI) takes 30-60 s a point by the issue.
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
              "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS"):
    os.environ[_name] = "1"  # one core; must precede the numpy import

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from twosphere_cli.solvers.navier_stokes import solve_small_amplitude  # noqa: E402
from twosphere_cli.studies.navier_stokes import data_reversal, navier_stokes_series  # noqa: E402

R_MAX = 100.0        # the issue's check stops here (the data are under-resolved beyond)
POINT_TOLERANCE = 0.02
REVERSAL_TOLERANCE = 0.03


def run(quick: bool, fine: bool):
    rows, summaries = [], []
    for series in navier_stokes_series():
        keep = series.R <= R_MAX
        if quick:
            if series.delta != 3.0:
                continue
            keep &= np.isin(series.R, [10.0, 70.0, 100.0])
        R, reference = series.R[keep], series.v2[keep]
        cpu = time.process_time()
        solution = solve_small_amplitude(series.xi, series.delta, series.sigma_a,
                                         series.sigma_b, R)
        # CPU seconds of this one-threaded process: the one-core cost even when other
        # processes share the machine (its wall time then grows, not this)
        cpu_per_point = (time.process_time() - cpu) / R.size
        finer = (solve_small_amplitude(series.xi, series.delta, series.sigma_a,
                                       series.sigma_b, R, mesh="fine") if fine else None)
        large = np.abs(reference) > 0.1 * np.abs(series.v2[series.R <= R_MAX]).max()
        for i in range(R.size):
            rows.append({
                "delta": series.delta, "R": float(R[i]), "v2_derr": float(reference[i]),
                "v2": float(solution.v2[i]), "rel_diff": float(solution.v2[i] / reference[i]
                                                               - 1),
                "error_estimate": float(solution.error_estimate[i]),
                "estimate_bounds_diff": bool(abs(solution.v2[i] - reference[i])
                                             <= solution.error_estimate[i]),
                "checked": bool(large[i]), "status": int(solution.status[i]),
                "seconds": float(solution.seconds[i]), "cpu_seconds_mean": cpu_per_point,
                **({"v2_fine": float(finer.v2[i]),
                    "estimate_bounds_fine": bool(abs(solution.v2[i] - finer.v2[i])
                                                 <= solution.error_estimate[i])}
                   if fine else {})})
        ours = dataclasses.replace(series, R=R, v2=solution.v2, mesh=series.mesh[keep])
        reversal, reversal_derr = data_reversal(ours), data_reversal(series)
        summaries.append({"delta": series.delta, "R_rev": reversal, "R_rev_derr": reversal_derr,
                          "R_rev_diff": reversal / reversal_derr - 1})
    return rows, summaries


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--fine", action="store_true")
    parser.add_argument("--json", type=pathlib.Path)
    args = parser.parse_args()
    rows, summaries = run(args.quick, args.fine)
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()},"
          " one core")
    header = (f"{'delta':>5} {'R':>6} {'v2 Derr':>12} {'v2 ours':>12} {'rel diff':>9} "
              f"{'estimate':>9} {'est>=diff':>9} {'checked':>7} {'status':>6} {'s/point':>7}")
    if args.fine:
        header += f" {'v2 fine':>12} {'est>=fine':>9}"
    print(header)
    for row in rows:
        line = (f"{row['delta']:5g} {row['R']:6g} {row['v2_derr']:12.5e} {row['v2']:12.5e} "
                f"{100 * row['rel_diff']:+8.2f}% {row['error_estimate']:9.2e} "
                f"{str(row['estimate_bounds_diff']):>9} {str(row['checked']):>7} "
                f"{row['status']:6d} {row['seconds']:7.1f}")
        if args.fine:
            line += f" {row['v2_fine']:12.5e} {str(row['estimate_bounds_fine']):>9}"
        print(line)
    print()
    for s in summaries:
        print(f"delta = {s['delta']:g}: reversal R = {s['R_rev']:.2f} (Derr {s['R_rev_derr']:.2f},"
              f" {100 * s['R_rev_diff']:+.2f} %)")
    checked = [r for r in rows if r["checked"]]
    worst = max(checked, key=lambda r: abs(r["rel_diff"]))
    failing = [r for r in checked if abs(r["rel_diff"]) > POINT_TOLERANCE]
    print(f"points with |v2| > 10 % of the series' largest: {len(checked)}, worst "
          f"{100 * worst['rel_diff']:+.2f} % (delta = {worst['delta']:g}, R = {worst['R']:g});"
          f" beyond {100 * POINT_TOLERANCE:g} %: "
          + (", ".join(f"delta = {r['delta']:g} R = {r['R']:g}" for r in failing) or "none"))
    print("reversal within 3 %: "
          + str(all(abs(s["R_rev_diff"]) <= REVERSAL_TOLERANCE for s in summaries)))
    print(f"error estimate >= |v2 - Derr|: {sum(r['estimate_bounds_diff'] for r in rows)} of "
          f"{len(rows)} points")
    if args.fine:
        print(f"error estimate >= |v2 - v2_fine|: "
              f"{sum(r['estimate_bounds_fine'] for r in rows)} of {len(rows)} points")
    cpu = np.array([r["cpu_seconds_mean"] for r in rows])
    print(f"CPU seconds per point (the series' mean, one thread): "
          + ", ".join(f"{c:.1f}" for c in np.unique(cpu)))
    seconds = np.array([r["seconds"] for r in rows])
    print(f"seconds per point (default + coarse level, one core): mean {seconds.mean():.1f}, "
          f"max {seconds.max():.1f} (Derr et al.'s code: 30-60 s a point; target <= 10 s)")
    print(f"machine load (1-min average) at the end: {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores")
    if args.json:
        args.json.write_text(json.dumps({"points": rows, "reversals": summaries}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
