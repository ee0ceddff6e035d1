"""BLAS threads on a busy machine: twosphere's default against one BLAS thread.

Starts ``--busy`` processes that spin on the CPU (other users of the machine), then times
the command below (default: ``twosphere optimize --delta 2.5:10:10 --method exact``) as a
user runs it, and again with ``OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1``, alternating,
``--repeat`` times each.  twosphere limits BLAS to one thread in its kernels
(``twosphere_cli/threads.py``), so the two should take about as long; without that limit
OpenBLAS spun its threads on every small product and the default was 8-12x slower.

    python benchmarks/threads.py [--busy 2] [--repeat 3] [-- twosphere ARGS...]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import statistics
import subprocess
import sys
import tempfile
import time

DEFAULT = ["optimize", "--delta", "2.5:10:10", "--method", "exact", "--no-figure", "-q",
           "--format", "csv"]


def spin(stop):
    while not stop.is_set():
        sum(i * i for i in range(10_000))


def timed(args, env) -> float:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "twosphere_cli", *args, "--out", out],
                       check=True, env=env, stdout=subprocess.DEVNULL)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", type=int, default=2, help="spinning processes (default 2)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("command", nargs="*", help="twosphere arguments")
    options = parser.parse_args()
    args = options.command or DEFAULT
    single = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    default = {k: v for k, v in os.environ.items()
               if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    stop = multiprocessing.Event()
    spinners = [multiprocessing.Process(target=spin, args=(stop,)) for _ in range(options.busy)]
    for process in spinners:
        process.start()
    try:
        times = {"default": [], "one thread": []}
        for _ in range(options.repeat):
            times["default"].append(timed(args, default))
            times["one thread"].append(timed(args, single))
    finally:
        stop.set()
        for process in spinners:
            process.join()
    print(f"twosphere {' '.join(args)}  ({options.busy} busy processes, {os.cpu_count()} cores)")
    for label, values in times.items():
        print(f"  {label:<11} median {statistics.median(values):6.2f} s   "
              f"({', '.join(f'{v:.2f}' for v in values)})")
    ratio = statistics.median(times["default"]) / statistics.median(times["one thread"])
    print(f"  default / one thread = {ratio:.2f}")


if __name__ == "__main__":
    main()
