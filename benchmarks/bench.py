"""Speed benchmark: the three spectral methods against time-stepping with solve_ivp.

Run from anywhere in the checkout (this checkout's package is imported, not an installed one):

    python benchmarks/bench.py            # the full run of issue 7 (about a minute)
    python benchmarks/bench.py --quick    # a smaller smoke run (a few seconds)

On one core (BLAS threads are set to 1 before numpy is imported) and in one run it times, per
parameter point:

* ``first-harmonic`` on 10^6 points, ``harmonics`` (N = 8) and ``exact`` on 10^4 points,
  each the best of three repeats of one vectorized ``solve`` call; ``exact`` at its default
  ``rtol = 1e-10`` and at ``rtol = 1e-8``;
* the accuracy of ``exact`` against a reference that is not its own adaptive choice: the
  same integrating-factor solution at 1024 phase samples and 511 modes on 2000 of the
  points, as a relative error where the mean is resolved (``|V| >= 1e-6 |U|``, the
  amplitude of the velocity oscillation) and as an absolute error in units of ``|U|``
  elsewhere (there the mean is a residue of the oscillation and rounding bounds any method
  to about ``1e-16 |U|``);
* the baseline a user would otherwise write: ``solve_ivp`` time-stepping from rest until the
  transient has died (``time_stepping_velocity(..., strategy="transient")``) on 10 points,
  with ``rtol`` tightened per point (from 1e-9, by factors of 10) until its relative error
  against ``exact`` is at most 1e-8; only the final, matched-accuracy run is timed;
* a 10^7-point first-harmonic sweep through :func:`twosphere_cli.chunks.evaluate` (with the
  scaling-form columns and the statuses' notes), in a child process so that its peak
  resident memory is its own, against one bare ``solve()`` on 10^6 points of the same grid
  in that process, in CPU time (per point) as well as wall time.

It prints points/s, the speed-up over the baseline and the relative error against ``exact``
for each method, and the peak memory.
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
              "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS"):
    os.environ[_name] = "1"  # one core; must precede the numpy import

import argparse  # noqa: E402
import json  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

try:  # belt and braces: also limit an already-initialised BLAS
    from threadpoolctl import threadpool_limits  # noqa: E402

    threadpool_limits(1)
except ImportError:
    pass

from twosphere_cli import chunks  # noqa: E402
from twosphere_cli.physics.parameters import Swimmer  # noqa: E402
from twosphere_cli.solvers import FirstHarmonic, solve  # noqa: E402
from twosphere_cli.solvers.result import status_notes  # noqa: E402
from twosphere_cli.solvers.time_stepping import time_stepping_velocity  # noqa: E402
from twosphere_cli.studies.sweeps import velocity_chunk  # noqa: E402

MODEL = "oseen-dipole"
MATCHED = 1e-8  # required relative error of the baseline against exact
GiB = 2**30


def random_groups(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Valid swimmers spread over the parameter space (touching strokes included)."""
    rng = np.random.default_rng(seed)
    xi = rng.uniform(0.2, 4.0, n)
    gap = rng.uniform(0.05, 4.0, n)
    return dict(xi=xi, delta=1 + xi + gap, eps=rng.uniform(0.0, 1.0, n) * gap,
                R=10 ** rng.uniform(-1.5, 1.5, n), sigma_a=rng.uniform(0.0, 3.0, n),
                sigma_b=rng.uniform(0.0, 3.0, n))


def best_of(repeats: int, func):
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - start)
    return min(times), result


def peak_rss_bytes() -> int:
    """Peak resident memory of this process.

    ``VmHWM`` of /proc/self/status where there is one: unlike ``getrusage``'s ``ru_maxrss``
    (which on Linux a child inherits from its parent across fork and exec) it is this
    process's own.
    """
    try:
        for line in pathlib.Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # KiB on Linux


def relative_error(V, reference):
    return np.abs(np.asarray(V) - reference) / np.abs(reference)


# --------------------------------------------------------------------------- memory demo
def memory_demo(points: int) -> dict:
    """A first-harmonic sweep of ``points`` points through chunks.evaluate (child process),
    and one bare vectorized ``solve()`` on 10^6 points of the same grid after it.

    The grid is 100 radius ratios times ``points/100`` scale numbers, given as open-grid
    columns, so the inputs cost nothing; the outputs (``V``, its NaN error estimate, the
    status and the scaling-form columns ``A, B, C, R_x, V_x, half_width``, 72 bytes a
    point) are the only full-size arrays.  The sweep's time includes the notes of the
    statuses (:func:`~twosphere_cli.solvers.result.status_notes`, as a table has them);
    wall and CPU time (the process's own: on a shared machine the steadier) and the page
    faults are reported.  The bare call is timed after the sweep's peak memory is read.
    """
    rows = 100
    xi = np.linspace(0.2, 4.0, rows)[:, None]
    R = np.logspace(-2, 2, points // rows)[None, :]
    columns = dict(xi=xi, delta=1.5 * (1 + xi) + 1.0, eps=0.25 * (1 + xi), R=R)
    calls = []
    before = peak_rss_bytes()
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    start, start_cpu = time.perf_counter(), time.process_time()
    method = FirstHarmonic()
    out = chunks.evaluate(velocity_chunk, columns, progress=calls.append,
                          options=dict(model=MODEL, method=method),
                          point_bytes=method.bytes_per_point(),
                          max_chunk_points=method.max_chunk_points)
    notes = status_notes(out["status"], out["error_estimate"], MODEL)
    seconds, cpu = time.perf_counter() - start, time.process_time() - start_cpu
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults
    assert sum(calls) == out["V"].size == notes.size == points
    assert np.all(np.isfinite(out["V"]))
    peak = peak_rss_bytes()
    del out, notes
    # the bare call: the first 10^6 points of the same grid, the swimmer built beforehand
    bare_rows = max(1, min(rows, 10**6 // (points // rows)))
    swimmer = Swimmer.from_groups(**{name: np.broadcast_to(value, (rows, points // rows))[
        :bare_rows].ravel() for name, value in columns.items()})
    bare_wall = bare_cpu = np.inf
    for _ in range(3):
        wall, cpu_start = time.perf_counter(), time.process_time()
        solve(swimmer, MODEL, method)
        bare_wall = min(bare_wall, time.perf_counter() - wall)
        bare_cpu = min(bare_cpu, time.process_time() - cpu_start)
    return dict(points=points, seconds=seconds, cpu=cpu, page_faults=faults,
                chunks=len(calls), chunk_size=chunks.chunk_size_for(
                    method.bytes_per_point(), method.max_chunk_points),
                peak_rss=peak, rss_before=before, bare_points=swimmer.a.size,
                bare_seconds=bare_wall, bare_cpu=bare_cpu)


def run_memory_demo(points: int) -> dict:
    command = [sys.executable, str(pathlib.Path(__file__).resolve()), "--memory-demo", str(points)]
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


# --------------------------------------------------------------------------- baseline
def baseline(groups: dict[str, np.ndarray], V_exact: np.ndarray, U1c: np.ndarray, count: int):
    """solve_ivp "transient" at matched accuracy on ``count`` points.

    Points whose mean velocity is a tiny residue of the oscillation (``|V| < 1e-3 |U_1c|``)
    are skipped: there time-stepping needs far tighter tolerances for 1e-8 in V (and slows
    down further), so leaving them out favours the baseline.
    """
    usable = np.flatnonzero(np.abs(V_exact) >= 1e-3 * np.abs(U1c))[:count]
    rows = []
    for i in usable:
        swimmer = Swimmer.from_groups(**{k: v[i] for k, v in groups.items()})
        rtol = 1e-9
        while True:
            start = time.perf_counter()
            V = time_stepping_velocity(swimmer, MODEL, strategy="transient", rtol=rtol)
            seconds = time.perf_counter() - start
            error = abs(V - V_exact[i]) / abs(V_exact[i])
            if error <= MATCHED or rtol <= 1e-12:
                break
            rtol /= 10
        rows.append(dict(index=int(i), rtol=rtol, seconds=seconds, error=error))
    return rows


# --------------------------------------------------------------------------- accuracy
def reference_velocity(swimmer: Swimmer, samples: int = 1024):
    """The exact periodic solution at a fixed high resolution (``samples`` phase samples,
    ``samples/2 - 1`` modes): ``V`` and the oscillation amplitude ``max |U|``, per point,
    in units of ``a omega``."""
    from twosphere_cli.physics.models import get_model
    from twosphere_cli.physics.moments import phase_grid
    from twosphere_cli.solvers.periodic import modes_for, periodic_velocity

    model = get_model(MODEL)
    V, amplitude = [], []
    for start in range(0, swimmer.a.size, 64):
        part = swimmer[start:start + 64]
        Z, M, I = (np.ascontiguousarray(c) for c in np.broadcast_arrays(
            *model.coefficients(phase_grid(samples), part.expand())))
        U, _, _ = periodic_velocity(Z, M, I, part.omega, modes_for(samples),
                                    model.mean_impetus(part))
        unit = part.a * part.omega
        V.append(U.mean(-1) / unit)
        amplitude.append(np.max(np.abs(U), axis=-1) / unit)
    return np.concatenate(V), np.concatenate(amplitude)


def exact_accuracy(swimmer: Swimmer, solutions: dict, count: int) -> dict:
    """Errors of ``solutions`` (name -> Solution) against :func:`reference_velocity` on the
    first ``count`` points: resolved means relative, residues absolute in units of |U|."""
    V_ref, amplitude = reference_velocity(swimmer[:count])
    resolved = np.abs(V_ref) >= 1e-6 * amplitude
    out = {"points": count, "resolved": int(resolved.sum())}
    for name, solution in solutions.items():
        error = np.abs(solution.V[:count] - V_ref)
        relative = error[resolved] / np.abs(V_ref[resolved])
        out[name] = dict(median=float(np.median(relative)), max=float(np.max(relative)),
                         residue_max=float(np.max(error[~resolved] / amplitude[~resolved]))
                         if (~resolved).any() else 0.0,
                         bounded=bool(np.all(error <= np.maximum(
                             solution.error_estimate[:count], 0))))
    return out


# --------------------------------------------------------------------------- main
def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller point counts")
    parser.add_argument("--memory-demo", type=int, metavar="POINTS", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.memory_demo:
        print(json.dumps(memory_demo(args.memory_demo)))
        return

    n_fh, n_spectral, n_base, n_sweep, repeats = (
        (10**5, 10**3, 3, 10**6, 2) if args.quick else (10**6, 10**4, 10, 10**7, 3)
    )
    print(f"twosphere benchmark ({'quick' if args.quick else 'full'}): model {MODEL}, one core "
          f"(BLAS threads = 1), numpy {np.__version__}, {platform.processor() or platform.machine()}")
    print(f"timings: best of {repeats} vectorized solve() calls; baseline: one call per point\n")

    fh_groups = random_groups(n_fh, seed=0)
    sp_groups = random_groups(n_spectral, seed=1)
    fh_swimmer = Swimmer.from_groups(**fh_groups)
    sp_swimmer = Swimmer.from_groups(**sp_groups)

    t_fh, _ = best_of(repeats, lambda: solve(fh_swimmer, MODEL, "first-harmonic"))
    t_ex, exact = best_of(repeats, lambda: solve(sp_swimmer, MODEL, "exact"))
    t_ex8, exact8 = best_of(repeats, lambda: solve(sp_swimmer, MODEL, "exact", rtol=1e-8))
    t_hb, harm = best_of(repeats, lambda: solve(sp_swimmer, MODEL, "harmonics", harmonics=8))
    V_exact = exact.V
    accuracy = exact_accuracy(sp_swimmer, {"exact": exact, "exact rtol=1e-8": exact8},
                              min(2000, n_spectral))
    # accuracy of the approximations, on the exact run's points
    fh_on_sp = solve(sp_swimmer, MODEL, "first-harmonic").V
    base = baseline(sp_groups, V_exact, exact.U1c, n_base)
    t_base = sum(r["seconds"] for r in base) / len(base)
    peak_main = peak_rss_bytes()
    demo = run_memory_demo(n_sweep)

    def err(V):
        e = relative_error(V, V_exact)
        return f"{np.median(e):.1e} / {np.max(e):.1e}"

    rows = [
        ("first-harmonic", n_fh, t_fh, err(fh_on_sp)),
        ("harmonics N=8", n_spectral, t_hb, err(harm.V)),
        ("exact", n_spectral, t_ex, "(reference)"),
        ("exact rtol=1e-8", n_spectral, t_ex8, err(exact8.V)),
        ("solve_ivp transient", len(base), t_base * len(base),
         f"{np.median([r['error'] for r in base]):.1e} / {max(r['error'] for r in base):.1e}"),
        ("first-harmonic sweep", demo["points"], demo["seconds"],
         "(chunks.evaluate + notes, wall time)"),
    ]
    header = (f"{'method':<22}{'points':>12}{'seconds':>10}{'points/s':>12}"
              f"{'x baseline':>12}   rel. error vs exact (median / max)")
    print(header)
    print("-" * len(header))
    base_rate = len(base) / (t_base * len(base))
    for name, points, seconds, error in rows:
        rate = points / seconds
        print(f"{name:<22}{points:>12,}{seconds:>10.3f}{rate:>12.3g}{rate / base_rate:>12.3g}"
              f"   {error}")
    print()
    print("baseline per point (rtol tightened until |V/V_exact - 1| <= 1e-8):")
    for r in base:
        g = {k: v[r["index"]] for k, v in sp_groups.items()}
        print(f"  point {r['index']:>5}: xi={g['xi']:.3f} delta={g['delta']:.3f} "
              f"eps={g['eps']:.3f} R={g['R']:.3g}  rtol={r['rtol']:.0e}  "
              f"{r['seconds']:.3f} s  rel. error {r['error']:.1e}")
    matched = all(r["error"] <= MATCHED for r in base)
    print(f"  matched accuracy (all <= 1e-8): {'yes' if matched else 'NO'}")
    print()
    estimate = exact.error_estimate / np.abs(V_exact)
    print(f"exact: error estimate |V(K) - V(K/2)| / |V|, median {np.median(estimate):.1e}, "
          f"max {np.max(estimate):.1e}; {int(np.sum(~exact.converged))} point(s) flagged, "
          f"phase samples up to {2 * (exact.coefficients.shape[-1] - 1)}")
    print(f"exact against a 1024-sample reference on {accuracy['points']} points "
          f"({accuracy['resolved']} with |V| >= 1e-6 |U|):")
    for name in ("exact", "exact rtol=1e-8"):
        a = accuracy[name]
        print(f"  {name:<16} relative error median {a['median']:.1e}, max {a['max']:.1e}; "
              f"residues |dV|/|U| max {a['residue_max']:.1e}; error within its estimate "
              f"everywhere: {'yes' if a['bounded'] else 'NO'}")
    sweep_rate, bare_rate = demo["points"] / demo["cpu"], demo["bare_points"] / demo["bare_cpu"]
    print(f"first-harmonic sweep in CPU time: {sweep_rate:.3g} points/s "
          f"({demo['page_faults']} page faults); one bare solve() on {demo['bare_points']:,} "
          f"points of the same grid: {bare_rate:.3g} points/s; the sweep takes "
          f"{bare_rate / sweep_rate:.2f}x the time a point (wall: "
          f"{(demo['bare_points'] / demo['bare_seconds']) / (demo['points'] / demo['seconds']):.2f}x)")
    print(f"peak memory: benchmark process {peak_main / GiB:.2f} GiB; "
          f"{demo['points']:.0e}-point first-harmonic sweep through chunks.evaluate "
          f"({demo['chunks']} chunks of {demo['chunk_size']}) {demo['peak_rss'] / GiB:.3f} GiB "
          f"peak RSS ({'< 1 GiB' if demo['peak_rss'] < GiB else 'OVER 1 GiB'}; "
          f"{demo['rss_before'] / GiB:.3f} GiB before the sweep)")


if __name__ == "__main__":
    main()
