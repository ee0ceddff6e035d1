"""Write the package cache of Navier-Stokes solver results for the shipped cases (issue 22).

    python benchmarks/navier_stokes_cache.py                      # solve both cases afresh
    python benchmarks/navier_stokes_cache.py --optimum-search opt.json   # reuse a search

``twosphere reproduce`` runs ``cases/navier-stokes-solve.toml`` (v2(R) of one swimmer) and
``cases/navier-stokes-optimum.toml`` (the Navier-Stokes optimum beside each model's); the
solver's values of exactly those inputs are read from
``twosphere_cli/data/navier-stokes-solver-cache.toml``, which this script writes with its
provenance (package version, commit, date, mesh, this command).  One core.
``--optimum-search`` takes the ``xi, R, evaluations`` of a finished Nelder-Mead search
(a JSON list of rows of :func:`~twosphere_cli.studies.navier_stokes.optimum_table`, the
``navier-stokes`` row) instead of searching again (the search is deterministic; it is
about 35 solves); the optimum and every model's point are solved again here.
tests/test_navier_stokes_cache.py re-solves a subset and compares within the estimate.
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
import tomllib  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from twosphere_cli import __version__  # noqa: E402
from twosphere_cli.solvers import parse_status  # noqa: E402  (the search JSON writes names)
from twosphere_cli.solvers.navier_stokes import solve_small_amplitude  # noqa: E402
from twosphere_cli.studies.navier_stokes import (NavierStokesOptimum,  # noqa: E402
                                                 navier_stokes_v2_table, optimum_table)

OUT = ROOT / "twosphere_cli" / "data" / "navier-stokes-solver-cache.toml"
SWIMMER = ("xi", "delta", "sigma_a", "sigma_b")


def _toml(value) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(float(value)) if isinstance(value, float) else repr(value)


def _case(name):
    return tomllib.loads((ROOT / "cases" / f"{name}.toml").read_text())


def solve_entry():
    case = _case("navier-stokes-solve")
    swimmer = {k: float(case["swimmer"][k]) for k in SWIMMER}
    R = [float(r) for r in case["navier_stokes"]["R"]]
    table = navier_stokes_v2_table(**swimmer, R=R, cache=False)
    return {"command": "twosphere navier-stokes cases/navier-stokes-solve.toml", **swimmer,
            "R": R, "v2": table["v2"].tolist(), "v2_coarse": table["v2_coarse"].tolist()}


def optimum_entry(search_json):
    case = _case("navier-stokes-optimum")
    groups = {k: float(case["swimmer"][k]) for k in ("delta", "sigma_a", "sigma_b")}
    models = case["solver"]["model"]
    found = None
    if search_json is not None:
        row = next(r for r in json.loads(pathlib.Path(search_json).read_text())
                   if r["model"] == "navier-stokes")
        at = solve_small_amplitude(row["xi_x"], groups["delta"], groups["sigma_a"],
                                   groups["sigma_b"], [row["R_2xx"]])
        found = NavierStokesOptimum(**groups, xi=row["xi_x"], R=row["R_2xx"],
                                    v2=float(at.v2[0]), v2_coarse=float(at.v2_coarse[0]),
                                    error_estimate=float(at.error_estimate[0]),
                                    status=int(parse_status([row["status"]])[0]),
                                    evaluations=int(row["solves"]) - 2,
                                    note=str(row["note"] or ""))
    table = optimum_table(**groups, models=models, ns_optimum=found, cache=False)
    ns = table[table["model"] == "navier-stokes"].iloc[0]
    entry = {"command": "twosphere navier-stokes cases/navier-stokes-optimum.toml", **groups,
             "xi": float(ns["xi_x"]), "R": float(ns["R_2xx"]), "v2": float(ns["v2_ns"]),
             "v2_coarse": float(ns["v2_ns_coarse"]), "status": int(ns["status"]),
             "evaluations": int(ns["solves"]) - 2, "note": str(ns["note"] or "")}
    entry["models"] = [{"model": str(r.model), "xi_x": float(r.xi_x), "R_2xx": float(r.R_2xx),
                        "v2": float(r.v2_ns), "v2_coarse": float(r.v2_ns_coarse)}
                       for r in table[table["model"] != "navier-stokes"].itertuples()]
    return entry


def write(solve, optimum, command):
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip() or "unknown"
    lines = ["# Results of the package's small-amplitude Navier-Stokes solver for the shipped",
             "# cases, used by them when their inputs match exactly (docs/navier-stokes.md).",
             f"# Written by: {command}", "",
             "[provenance]",
             f"package = {_toml(__version__)}", f"commit = {_toml(commit)}",
             f"date = {_toml(datetime.date.today().isoformat())}", 'mesh = "default"',
             f"command = {_toml(command)}", ""]
    lines += ["[[solve]]"] + [f"{k} = {_toml(v)}" for k, v in solve.items()] + [""]
    models = optimum.pop("models")
    lines += ["[[optimum]]"] + [f"{k} = {_toml(v)}" for k, v in optimum.items()] + [""]
    for model in models:
        lines += ["[[optimum.models]]"] + [f"{k} = {_toml(v)}" for k, v in model.items()]
        lines.append("")
    OUT.write_text("\n".join(lines))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--optimum-search", type=pathlib.Path)
    args = parser.parse_args()
    command = "python benchmarks/navier_stokes_cache.py" + (
        " --optimum-search FILE" if args.optimum_search else "")
    write(solve_entry(), optimum_entry(args.optimum_search), command)
    print(OUT.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
