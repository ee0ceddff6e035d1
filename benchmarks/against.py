"""Side-by-side speed of this checkout and another (e.g. the version before issue 24).

    python benchmarks/against.py --against /tmp/base          # about 3 minutes
    python benchmarks/against.py --against /tmp/base --quick  # smaller, about 40 s
    python benchmarks/against.py --against /tmp/base --only reproduce --rounds 3

Each measurement runs in a fresh child process per checkout (``PYTHONPATH`` set to the
checkout's root, so each imports its own package), pinned to one core (``--cpu``, default
the last) with BLAS threads = 1.  The two checkouts alternate, round after round, and each
row reports the best of ``--rounds`` rounds, as wall time and as CPU time of the process
(on a shared machine the CPU time is the steadier of the two: waiting for the core is not
counted, though a neighbour still slows the caches).  Rows:

* ``first-harmonic``, ``exact rtol=1e-8``, ``harmonics N=8``: one vectorized ``solve()``
  on 10^6 / 10^4 / 10^4 random valid swimmers (model ``oseen-dipole``), in points/s; each
  returns the per-point status;
* ``fig08 exact optima`` and ``fig11 exact optima``: the ``optimum_table`` calls of
  ``cases/fig08.toml`` and ``cases/fig11.toml`` for the exact method (150 and 60 ``delta``
  x the two models, the cases that dominate ``twosphere reproduce``), and
  ``fig08 first-harmonic optima`` (241 ``delta`` x 2), in milliseconds per optimum.

* ``reproduce``: the whole command ``python -m twosphere_cli reproduce --out DIR -q`` (start-up
  and imports included), in seconds; CPU time is the child's user + system time.

The optima of the two checkouts are compared too: the largest relative difference of
``xi_x``, ``R_xx``, ``V_xx`` and whether the statuses are equal; for ``reproduce`` the
largest relative difference of any number in any CSV both wrote (relative to the column's
largest magnitude), the text and integer (status) columns that differ, and which PNG files
differ in bytes.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: (name, points or optima, unit) per measurement
MEASUREMENTS = {
    "first-harmonic": "points/s",
    "exact rtol=1e-8": "points/s",
    "harmonics N=8": "points/s",
    "fig08 exact optima": "ms/optimum",
    "fig11 exact optima": "ms/optimum",
    "fig08 first-harmonic optima": "ms/optimum",
    "reproduce": "s",
}


def _child(name: str, quick: bool, repeats: int) -> dict:
    """One measurement in this process (the package is the one on ``PYTHONPATH``)."""
    import numpy as np

    from twosphere_cli import Swimmer  # both versions export it
    from twosphere_cli.solvers import resolve_method, solve

    def timed(func):
        best_wall = best_cpu = np.inf
        result = None
        for _ in range(repeats):
            wall, cpu = time.perf_counter(), time.process_time()
            result = func()
            best_wall = min(best_wall, time.perf_counter() - wall)
            best_cpu = min(best_cpu, time.process_time() - cpu)
        return best_wall, best_cpu, result

    def swimmers(n, seed=0):
        rng = np.random.default_rng(seed)
        xi = rng.uniform(0.2, 4.0, n)
        gap = rng.uniform(0.05, 4.0, n)
        return Swimmer.from_groups(xi=xi, delta=1 + xi + gap, eps=rng.uniform(0, 1, n) * gap,
                                   R=10 ** rng.uniform(-1.5, 1.5, n),
                                   sigma_a=rng.uniform(0, 3, n), sigma_b=rng.uniform(0, 3, n))

    if name in ("first-harmonic", "exact rtol=1e-8", "harmonics N=8"):
        count = {"first-harmonic": 10**6}.get(name, 10**4) // (10 if quick else 1)
        method = {"first-harmonic": resolve_method("first-harmonic"),
                  "exact rtol=1e-8": resolve_method("exact", rtol=1e-8),
                  "harmonics N=8": resolve_method("harmonics", harmonics=8)}[name]
        swimmer = swimmers(count)
        solve(swimmer, "oseen-dipole", method)  # warm up (imports, caches)
        wall, cpu, result = timed(lambda: solve(swimmer, "oseen-dipole", method))
        assert result.status.shape == (count,)
        return dict(wall=count / wall, cpu=count / cpu)

    from twosphere_cli.studies.sweeps import optimum_table

    num, sigma, method = {"fig08 exact optima": (150, 1.0, "exact"),
                          "fig11 exact optima": (60, 0.5, "exact"),
                          "fig08 first-harmonic optima": (241, 1.0, "first-harmonic")}[name]
    if quick:
        num //= 5
    delta = np.logspace(np.log10(2.25), 1.0, num)  # the cases' exact_delta / swimmer.delta
    models = ["oseen-dipole", "oseen-star"]
    wall, cpu, table = timed(lambda: optimum_table(delta, sigma_a=sigma, sigma_b=sigma,
                                                   models=models, methods=[method],
                                                   stroke="d-2a"))
    optima = num * len(models)
    return dict(wall=1e3 * wall / optima, cpu=1e3 * cpu / optima,
                table={k: table[k].tolist() for k in ("xi_x", "R_xx", "V_xx", "status")})


def _run(checkout: pathlib.Path, name: str, quick: bool, repeats: int, cpu: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(checkout))
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = "1"  # one core; must precede the child's numpy import
    if name == "reproduce":
        return _reproduce(checkout, env, cpu)
    command = [sys.executable, __file__, "--child", name, "--repeats", str(repeats)]
    if quick:
        command.append("--quick")
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=True,
                          preexec_fn=lambda: os.sched_setaffinity(0, {cpu}))
    return json.loads(done.stdout.strip().splitlines()[-1])


def _reproduce(checkout: pathlib.Path, env: dict, cpu: int) -> dict:
    """``twosphere reproduce`` of ``checkout`` in a child on core ``cpu``: wall and CPU
    seconds, and the directory it wrote (kept for the comparison)."""
    import resource
    import tempfile

    out = pathlib.Path(tempfile.mkdtemp(prefix=f"against-{checkout.name}-"))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter()
    subprocess.run([sys.executable, "-m", "twosphere_cli", "reproduce", "--out", str(out), "-q"],
                   env=env, cwd=out, check=True, capture_output=True,
                   preexec_fn=lambda: os.sched_setaffinity(0, {cpu}))
    wall = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_seconds = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return dict(wall=wall, cpu=cpu_seconds, table=str(out))


def _output_differences(ours: str, theirs: str) -> str:
    """What differs between two reproduce output directories: the largest relative
    difference of a number in a CSV both wrote (to its column's largest magnitude), text
    columns that differ, and the PNGs whose bytes differ."""
    import numpy as np
    import pandas as pd

    ours, theirs = pathlib.Path(ours), pathlib.Path(theirs)
    worst, where, text, pngs = 0.0, "", [], []
    for path in sorted(ours.glob("*.csv")):
        other = theirs / path.name
        if not other.exists():
            continue
        new, old = pd.read_csv(path), pd.read_csv(other)
        for column in new.columns.intersection(old.columns):
            a, b = new[column], old[column]
            if len(a) != len(b):
                text.append(f"{path.name}:{column} (rows)")
            elif pd.api.types.is_integer_dtype(a) or pd.api.types.is_integer_dtype(b):
                if not a.equals(b):  # status flags: exactly
                    text.append(f"{path.name}:{column}")
            elif pd.api.types.is_numeric_dtype(a) and pd.api.types.is_numeric_dtype(b):
                x, y = a.to_numpy(float), b.to_numpy(float)
                scale = np.nanmax(np.abs(y), initial=0.0) or 1.0
                both = np.isfinite(x) & np.isfinite(y)
                found = float(np.max(np.abs(x - y)[both], initial=0.0)) / scale
                if found > worst:
                    worst, where = found, f"{path.name}:{column}"
            elif not a.astype(str).equals(b.astype(str)):
                text.append(f"{path.name}:{column}")
    for path in sorted(ours.glob("*.png")):
        other = theirs / path.name
        if other.exists() and other.read_bytes() != path.read_bytes():
            pngs.append(path.name)
    return (f"largest difference {worst:.1e} of the column's scale ({where or 'none'}); text "
            f"columns differing: {', '.join(text) or 'none'}; PNGs differing in bytes: "
            f"{len(pngs)} of {len(list(ours.glob('*.png')))}")


def _differences(ours: dict, theirs: dict) -> str:
    import numpy as np

    worst = {k: float(np.max(np.abs(np.asarray(ours[k]) / np.asarray(theirs[k]) - 1)))
             for k in ("xi_x", "R_xx", "V_xx")}
    same = ours["status"] == theirs["status"]
    return (", ".join(f"{k} {v:.1e}" for k, v in worst.items())
            + f", statuses {'equal' if same else 'DIFFER'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--against", type=pathlib.Path, required="--child" not in sys.argv,
                        help="root of the other checkout (e.g. a git worktree of 1715a27)")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds (best of)")
    parser.add_argument("--repeats", type=int, default=3, help="timed calls per round")
    parser.add_argument("--cpu", type=int, default=max(os.sched_getaffinity(0)))
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--only", action="append", choices=list(MEASUREMENTS))
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(_child(args.child, args.quick, args.repeats)))
        return
    other = args.against.resolve()
    names = args.only or list(MEASUREMENTS)
    print(f"this checkout {ROOT} against {other}; one core (cpu {args.cpu}), BLAS threads 1; "
          f"best of {args.rounds} alternating rounds x {args.repeats} calls"
          f"{' (quick: smaller sizes)' if args.quick else ''}; load average "
          f"{os.getloadavg()[0]:.2f} (1 min) at the start\n")
    header = (f"{'measurement':<30}{'unit':>11}{'this (wall)':>13}{'other (wall)':>14}"
              f"{'this (cpu)':>12}{'other (cpu)':>13}{'speed-up (cpu)':>16}")
    print(header)
    print("-" * len(header))
    for name in names:
        best = {"this": {}, "other": {}}
        tables = {}
        repeats = 1 if "exact optima" in name or name == "reproduce" else args.repeats
        for _ in range(args.rounds):
            for label, checkout in (("this", ROOT), ("other", other)):
                found = _run(checkout, name, args.quick, repeats, args.cpu)
                if name == "reproduce" and tables.get(label):  # the last round's outputs kept
                    shutil.rmtree(tables[label])
                tables[label] = found.get("table")
                for kind in ("wall", "cpu"):
                    better = max if MEASUREMENTS[name] == "points/s" else min
                    best[label][kind] = better(best[label].get(kind, found[kind]), found[kind])
        unit = MEASUREMENTS[name]
        speedup = (best["this"]["cpu"] / best["other"]["cpu"] if unit == "points/s"
                   else best["other"]["cpu"] / best["this"]["cpu"])
        print(f"{name:<30}{unit:>11}{best['this']['wall']:>13.3g}{best['other']['wall']:>14.3g}"
              f"{best['this']['cpu']:>12.3g}{best['other']['cpu']:>13.3g}{speedup:>15.2f}x",
              flush=True)
        if name == "reproduce":
            print(f"{'':<4}outputs this vs other: "
                  f"{_output_differences(tables['this'], tables['other'])}")
            for directory in tables.values():
                shutil.rmtree(directory)
        elif tables["this"] is not None:
            print(f"{'':<4}optima this vs other: {_differences(tables['this'], tables['other'])}")
    print(f"\nload average {os.getloadavg()[0]:.2f} (1 min) at the end")


if __name__ == "__main__":
    main()
