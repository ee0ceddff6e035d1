"""Converged reference values of the small-amplitude Navier-Stokes solver (issue 22).

    python benchmarks/navier_stokes_reference.py --set derr --json derr.json
    python benchmarks/navier_stokes_reference.py --set geometries --json geometries.json
    python benchmarks/navier_stokes_reference.py --toml twosphere_cli/data/navier-stokes-mesh-reference.toml derr.json geometries.json

For each point it solves ``v2`` on the ``coarse``, ``default`` and ``reference`` levels
(mesh sizes 1.5, 1 and 0.5 times the default's), one core, and records the seconds.  The
``reference`` values are the converged solution the tests compare the default level and its
error estimate with (tests/test_navier_stokes_reference.py regenerates a subset); the three
levels give the measured order of convergence that justifies the estimate's safety factor
(:data:`twosphere_cli.solvers.navier_stokes.SAFETY`).  ``--toml`` writes the package-data
file with its provenance (package version, commit, date, this command).
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_name] = "1"  # one core; must precede the numpy import

import argparse  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import pathlib  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from twosphere_cli.solvers.navier_stokes import MESH_LEVELS  # noqa: E402
from twosphere_cli.solvers.navier_stokes.solver import _Level  # noqa: E402

#: The shipped Derr et al. points with R <= 100 (xi = 0.5, neutrally buoyant).
DERR = [((0.5, 3.0, 1.0, 1.0), [0.1, 0.3, 1, 2, 3, 5, 10, 30, 70, 100]),
        ((0.5, 3.5, 1.0, 1.0), [30, 100])]
#: Swimmers the data do not hold: heavy spheres, other radius ratios and distances.
GEOMETRIES = [((0.5, 3.0, 5.0, 5.0), [3, 30, 100]),
              ((0.5, 4.0, 10.0, 10.0), [3, 30]),
              ((0.3, 3.0, 1.0, 1.0), [30, 100]),
              ((0.8, 3.0, 1.0, 1.0), [30]),
              ((1.5, 4.0, 1.0, 1.0), [3, 30]),
              ((0.5, 2.5, 1.0, 1.0), [30, 100]),
              ((0.5, 5.0, 1.0, 1.0), [30])]
SETS = {"derr": DERR, "geometries": GEOMETRIES}
LEVELS = ("coarse", "default", "reference")


def solve(points, done=()):
    """Every point (``done``: rows already computed, kept and not solved again)."""
    rows = []
    for (xi, delta, sigma_a, sigma_b), Rs in points:
        levels = {name: _Level(xi, delta, MESH_LEVELS[name]) for name in LEVELS}
        for R in sorted(Rs):
            row = {"xi": xi, "delta": delta, "sigma_a": sigma_a, "sigma_b": sigma_b,
                   "R": float(R)}
            kept = [d for d in done if all(d[k] == v for k, v in row.items())]
            if kept:
                rows.append(kept[0])
                continue
            for name, level in levels.items():
                start = time.perf_counter()
                row[name] = level.v2(float(R), sigma_a, sigma_b)
                row[f"seconds_{name}"] = time.perf_counter() - start
            print(json.dumps(row), flush=True)
            rows.append(row)
    return rows


def write_toml(path: pathlib.Path, inputs: list[pathlib.Path]) -> None:
    from twosphere_cli import __version__

    rows = [row for p in inputs for row in json.loads(p.read_text())]
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip() or "unknown"
    spec = MESH_LEVELS["reference"]
    lines = [
        "# Converged reference values of the package's small-amplitude Navier-Stokes solver,",
        "# v2 = V/eps^2 (Felderhof's sign), for the tests of the default mesh and its error estimate.",
        f"# Made by: python benchmarks/navier_stokes_reference.py (--set derr, --set geometries,",
        f"# then --toml), twosphere {__version__}, commit {commit}, "
        f"{datetime.date.today().isoformat()}, one core.",
        f"# Levels: coarse / default / reference = MESH_LEVELS (reference: surface {spec.surface},"
        f" layer {spec.layer}, growth {spec.growth}, far {spec.far:g}).",
        "# tests/test_navier_stokes_reference.py recomputes a subset and compares.",
        "",
    ]
    for row in rows:
        lines.append("[[point]]")
        for key in ("xi", "delta", "sigma_a", "sigma_b", "R", "coarse", "default",
                    "reference"):
            lines.append(f"{key} = {row[key]!r}")
        lines.append(f"seconds_default = {row['seconds_default']:.2f}")
        lines.append("")
    path.write_text("\n".join(lines))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", choices=sorted(SETS))
    parser.add_argument("--json", type=pathlib.Path)
    parser.add_argument("--toml", type=pathlib.Path)
    parser.add_argument("--resume", type=pathlib.Path,
                        help="a log of this script (one JSON row a line): keep its points")
    parser.add_argument("inputs", nargs="*", type=pathlib.Path)
    args = parser.parse_args()
    if args.toml:
        write_toml(args.toml, args.inputs)
        return 0
    done = ([json.loads(line) for line in args.resume.read_text().splitlines() if line]
            if args.resume else [])
    rows = solve(SETS[args.set], done)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
