"""The cost of the layers above the solver (issue 24): tables and chunks against bare calls.

    python benchmarks/sweep_overhead.py               # 1e6 and 1e7 points, best of 5
    python benchmarks/sweep_overhead.py --quick       # 1e5 and 1e6 points, best of 3

On one core (BLAS threads set to 1 before numpy is imported; ``--cpu N`` pins the process)
it times, in alternating rounds and as the best of ``--rounds``:

* ``ts.sweep`` of ``n`` first-harmonic points (a 1000 x 1000 grid of ``eps`` and ``R``)
  against ``ts.velocity`` on the same points: the DataFrame with its ``status``, ``note``
  and scaling-form columns ``A, B, C, R_x, V_x, half_width`` against the bare array of
  ``V`` (which checks the statuses for its warning too);
* ``chunks.evaluate`` with ``studies.sweeps.velocity_chunk`` over ``10 n`` points (100
  radius ratios x ``n/10`` scale numbers as open-grid columns, as ``benchmarks/bench.py``)
  against one bare vectorized ``solve()`` on ``n`` points of the same grid (the swimmer
  built beforehand, as bench.py's ``first-harmonic`` row), as points per second.

The load (``os.getloadavg``) is printed before and after: on a shared machine the rounds
vary, so the best of several is the number to compare.

Before issue 24's third round this script and ``bench.py`` disagreed (chunked at 1.26x the
bare call here, 2.2-2.7x there): here the bare ``solve()`` on 10^6 points ran first in the
same process, and freeing its 8 MB arrays raised glibc's mmap and trim thresholds, so that
the chunks that followed reused the heap; ``bench.py``'s sweep ran alone in a fresh child,
where every chunk's arrays were page-faulted anew (400 000 faults, 2.3 s of system time in
3.3 s of user time).  :func:`twosphere_cli.chunks.keep_freed_memory` now raises the
thresholds at the start of every evaluation, so both measure the same thing.
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
              "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS"):
    os.environ[_name] = "1"  # one core; must precede the numpy import

import argparse  # noqa: E402
import pathlib  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

import twosphere_cli as ts  # noqa: E402
from twosphere_cli import chunks  # noqa: E402
from twosphere_cli.physics.parameters import Swimmer  # noqa: E402
from twosphere_cli.solvers import FirstHarmonic, solve  # noqa: E402
from twosphere_cli.studies.sweeps import velocity_chunk  # noqa: E402

MODEL = "oseen-dipole"


def grid_columns(points: int) -> dict[str, np.ndarray]:
    """100 radius ratios x ``points/100`` scale numbers, as open-grid columns."""
    xi = np.linspace(0.2, 4.0, 100)[:, None]
    return dict(xi=xi, delta=1.5 * (1 + xi) + 1.0, eps=0.25 * (1 + xi),
                R=np.logspace(-2, 2, points // 100)[None, :])


def load() -> str:
    return "load average " + ", ".join(f"{value:.2f}" for value in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="10x fewer points")
    parser.add_argument("--rounds", type=int, help="rounds; the best is reported")
    parser.add_argument("--cpu", type=int, help="pin the process to this CPU")
    args = parser.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    n = 100_000 if args.quick else 1_000_000
    rounds = args.rounds or (3 if args.quick else 5)
    side = int(round(n ** 0.5))
    eps, R = np.linspace(0.05, 1.9, side), np.geomspace(0.1, 10.0, side)
    method = FirstHarmonic()
    big = grid_columns(10 * n)
    swimmer = Swimmer.from_groups(**{k: np.broadcast_to(v, (100, n // 100)).ravel()
                                     for k, v in grid_columns(n).items()})

    cases = {
        "ts.velocity": lambda: ts.velocity(xi=0.5, delta=3.5, eps=eps[:, None],
                                           R=R[None, :], model=MODEL),
        "ts.sweep": lambda: ts.sweep(xi=0.5, delta=3.5, eps=eps, R=R, model=MODEL),
        "solve()": lambda: solve(swimmer, MODEL, method),
        "chunks.evaluate": lambda: chunks.evaluate(
            velocity_chunk, big, options=dict(model=MODEL, method=method),
            point_bytes=method.bytes_per_point(), max_chunk_points=method.max_chunk_points),
    }
    sizes = {"ts.velocity": side**2, "ts.sweep": side**2, "solve()": n,
             "chunks.evaluate": 10 * n}
    print(f"{load()}; {rounds} rounds, one core (BLAS threads 1"
          f"{f', CPU {args.cpu}' if args.cpu is not None else ''})")
    best = {name: np.inf for name in cases}
    for _ in range(rounds):
        for name, call in cases.items():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ts.TrustWarning)
                start = time.perf_counter()
                call()
                best[name] = min(best[name], time.perf_counter() - start)
    print(f"{'':18}{'points':>12}{'best s':>10}{'points/s':>12}")
    for name, seconds in best.items():
        print(f"{name:18}{sizes[name]:12,}{seconds:10.3f}{sizes[name] / seconds:12.3g}")
    print(f"ts.sweep / ts.velocity: {best['ts.sweep'] / best['ts.velocity']:.2f}x the time")
    rate = (sizes["solve()"] / best["solve()"]) / (sizes["chunks.evaluate"]
                                                  / best["chunks.evaluate"])
    print(f"chunks.evaluate / solve(): {rate:.2f}x the time per point")
    print(load())


if __name__ == "__main__":
    main()
