"""Where ``twosphere reproduce`` spends its time, case by case and phase by phase.

    python benchmarks/reproduce_cases.py                       # this checkout, one job
    python benchmarks/reproduce_cases.py --against /tmp/base --rounds 3     # per case
    python benchmarks/reproduce_cases.py --against /tmp/base --command --rounds 3 --keep /tmp/k
    python benchmarks/reproduce_cases.py --optima               # the solver's cost per optimum

(``/tmp/base``: a checkout of another version, e.g. ``git worktree add /tmp/base 1715a27``.)
``--command`` times the whole command ``python -m twosphere_cli reproduce --out DIR -q``
(start-up included; CPU = the child's user + system time); ``--keep`` keeps the last round's
outputs (``KEEP/this``, ``KEEP/other``) to compare.  Every child first drops an editable
install's import finder (:data:`_BOOT`), so that the checkout on ``PYTHONPATH`` and its own
``cases/`` are what runs.

Each measurement runs ``twosphere_cli.reproduce.reproduce`` (one job, as the command does:
Agg, numpy's warnings silenced) in a fresh child process per checkout (``PYTHONPATH`` = that
checkout, so each imports its own package), pinned to one core with BLAS threads = 1; with
``--against`` the two checkouts alternate round after round and each number is the best of
``--rounds``.  The phases are timed by wrapping public functions that both versions have
(nothing of the package is changed):

* ``compute``: :func:`twosphere_cli.runs.run` (the study, the case's solves and optima);
* ``figure``: :func:`twosphere_cli.figures.draw` (building the artists);
* ``layout``: matplotlib's ``LayoutEngine.execute`` (constrained layout), wherever it runs;
* ``save``: ``StagedOutput.write_figure`` (the draw, the rasterizing, the encoding) less
  the layout inside it;
* ``other``: the rest of the case (CSV and text files, the case file, the commit).

Outside the cases: ``start`` (the child's imports of the command line, as
``python -m twosphere_cli`` does them), ``resolve`` (reading and checking every case, its
style's trial figure) and ``report`` (the published-values report).  Wall seconds and the
process's CPU seconds (on a shared machine the CPU time is the steadier).

``--optima`` times the two studies that dominate the computation, through the public
:func:`twosphere_cli.studies.optimize.optimize_radius_ratios` (both models in one search),
as solves per optimum and milliseconds per optimum: Fig. 8's exact optima (150 ``delta`` x
2 models, ``sigma = 1``), Fig. 11's (60 x 2, ``sigma = 0.5``) and Fig. 8's first-harmonic
(241 x 2).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time
from typing import Optional

PHASES = ("compute", "figure", "layout", "save", "other")


class _Clock:
    """Wall and CPU seconds of a phase, added up; nested phases are subtracted by the
    caller (``layout`` inside ``save``)."""

    def __init__(self):
        self.totals: dict = {}

    def wrap(self, owner, name: str, phase: str):
        original = getattr(owner, name)
        clock = self

        def timed(*args, **kwargs):
            wall, cpu = time.perf_counter(), time.process_time()
            try:
                return original(*args, **kwargs)
            finally:
                spent = clock.totals.setdefault(phase, [0.0, 0.0])
                spent[0] += time.perf_counter() - wall
                spent[1] += time.process_time() - cpu

        setattr(owner, name, timed)

    def take(self) -> dict:
        taken, self.totals = self.totals, {}
        return taken


def _child_reproduce(out: str) -> dict:
    """One ``reproduce`` in this process, timed by phase and case."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    import warnings

    import matplotlib

    matplotlib.use("Agg")
    import numpy as np
    from matplotlib import layout_engine

    import twosphere_cli.cli  # noqa: F401  (the imports of `python -m twosphere_cli`)
    from twosphere_cli import figures, output, reproduce, runs

    started = (time.perf_counter() - wall0, time.process_time() - cpu0)
    clock = _Clock()
    cases: dict = {}
    marks: dict = {"resolve": None}
    run = runs.run

    def case_begins(case, *args, **kwargs):  # reproduce runs, then writes, each case
        if marks["resolve"] is None:
            marks["resolve"] = (time.perf_counter() - wall0, time.process_time() - cpu0)
        clock.take()
        marks["case"] = (time.perf_counter(), time.process_time())
        return run(case, *args, **kwargs)

    runs.run = case_begins
    clock.wrap(runs, "run", "compute")
    clock.wrap(figures, "draw", "figure")
    clock.wrap(output.StagedOutput, "write_figure", "save")
    for engine in (layout_engine.ConstrainedLayoutEngine, layout_engine.TightLayoutEngine):
        clock.wrap(engine, "execute", "layout")
    write_result = reproduce.write_result

    def case_ends(case, result, **options):
        written = write_result(case, result, **options)
        phases = clock.take()
        total = [time.perf_counter() - marks["case"][0], time.process_time() - marks["case"][1]]
        if "layout" in phases and "save" in phases:  # layout runs inside savefig
            phases["save"] = [s - l for s, l in zip(phases["save"], phases["layout"])]
        inside = [sum(v[k] for v in phases.values()) for k in (0, 1)]
        phases["other"] = [t - i for t, i in zip(total, inside)]
        phases["total"] = total
        cases[case.output.name] = phases
        return written

    reproduce.write_result = case_ends
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        before_cases = (time.perf_counter(), time.process_time())
        reproduce.reproduce(out)
    end = (time.perf_counter() - wall0, time.process_time() - cpu0)
    in_cases = [sum(c["total"][k] for c in cases.values()) for k in (0, 1)]
    resolved = marks["resolve"] or end
    return dict(
        cases=cases,
        start=list(started),
        resolve=[resolved[k] - started[k] for k in (0, 1)],
        report=[end[k] - resolved[k] - in_cases[k] for k in (0, 1)],
        total=list(end),
        before=[before_cases[0] - wall0, before_cases[1] - cpu0])


def _child_optima() -> dict:
    """Points solved, solver calls and milliseconds per optimum of the ``optimum_table``
    calls of Figs. 8 and 11 (what the cases run; both models, the method alone)."""
    import numpy as np

    from twosphere_cli.studies import optimize
    from twosphere_cli.studies.sweeps import optimum_table

    counted: dict = {}
    solve = optimize.solve

    def counting(swimmer, model, method, *args, **kwargs):  # the searches' entry to solvers
        name = getattr(method, "name", method)
        calls, points = counted.get(name, (0, 0))
        counted[name] = (calls + 1, points + int(np.size(swimmer.R)))
        return solve(swimmer, model, method, *args, **kwargs)

    rows = {}
    for name, (num, sigma, method) in {
            "fig08 exact": (150, 1.0, "exact"),
            "fig11 exact": (60, 0.5, "exact"),
            "fig08 first-harmonic": (241, 1.0, "first-harmonic")}.items():
        delta = np.logspace(np.log10(2.25), 1.0, num)  # the cases' exact_delta / delta
        search = dict(sigma_a=sigma, sigma_b=sigma, models=["oseen-dipole", "oseen-star"],
                      methods=[method], stroke="d-2a")
        optimum_table(delta[:2], **search)  # warm up (imports, caches)
        best = [np.inf, np.inf]
        for _ in range(3):
            wall, cpu = time.perf_counter(), time.process_time()
            optimum_table(delta, **search)
            best = [min(best[0], time.perf_counter() - wall),
                    min(best[1], time.process_time() - cpu)]
        optimize.solve = counting
        try:
            optimum_table(delta, **search)
        finally:
            optimize.solve = solve
        optima = 2 * num
        rows[name] = dict(optima=optima, wall_ms=1e3 * best[0] / optima,
                          cpu_ms=1e3 * best[1] / optima,
                          solved={k: (c, p / optima) for k, (c, p) in counted.items()})
        counted.clear()
    return rows


#: Run first in every child: the checkout on ``PYTHONPATH`` is the package imported, not an
#: editable install's (whose finder would also map ``twosphere_cli.paper_cases`` to its own
#: ``cases/``, so that another checkout would read this one's case files).
_BOOT = ("import sys; sys.meta_path[:] = [f for f in sys.meta_path if not "
         "getattr(f, '__module__', '').startswith('__editable__')]; ")


def _command(out: str) -> list[str]:
    """The whole command, ``python -m twosphere_cli reproduce --out OUT -q``, after
    :data:`_BOOT`."""
    return [sys.executable, "-c", _BOOT + "import runpy; sys.argv = ['twosphere', 'reproduce', "
            f"'--out', {out!r}, '-q']; runpy.run_module('twosphere_cli', run_name='__main__')"]


def _spawn(checkout: pathlib.Path, what: str, cpu: int, keep: Optional[str] = None) -> dict:
    """One measurement in a child on core ``cpu`` (``what``: ``reproduce``, its phases;
    ``command``, the whole command's wall and CPU seconds; ``optima``); ``keep``: the
    output directory to write (else a temporary one)."""
    import resource

    env = dict(os.environ, PYTHONPATH=str(checkout))
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = "1"  # one core; before the child's numpy import
    with tempfile.TemporaryDirectory(prefix="reproduce-cases-") as scratch:
        out = keep or scratch
        if what == "command":
            command = _command(out)
        else:
            command = [sys.executable, "-c", _BOOT + "import runpy; sys.argv = "
                       f"[{__file__!r}, '--child', {what!r}, '--out', {out!r}]; "
                       f"runpy.run_path({__file__!r}, run_name='__main__')"]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        wall = time.perf_counter()
        done = subprocess.run(command, env=env, cwd=scratch, capture_output=True, text=True,
                              preexec_fn=lambda: os.sched_setaffinity(0, {cpu}))
        wall = time.perf_counter() - wall
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode:
        raise SystemExit(f"{checkout}: {what} failed:\n{done.stderr}")
    if what == "command":
        return dict(total=[wall, (after.ru_utime - before.ru_utime)
                           + (after.ru_stime - before.ru_stime)])
    return json.loads(done.stdout.strip().splitlines()[-1])


def _best(runs: list) -> dict:
    """Elementwise minimum of nested ``[wall, cpu]`` pairs over runs."""
    first = runs[0]
    if isinstance(first, dict):
        return {k: _best([r[k] for r in runs if k in r]) for k in first}
    if isinstance(first, list):
        return [min(r[i] for r in runs) for i in range(len(first))]
    return first


def _table(results: dict, column: int) -> str:
    """Per-case phases of each checkout (``column`` 0: wall, 1: CPU seconds)."""
    names = list(results)
    cases = list(dict.fromkeys(c for r in results.values() for c in r["cases"]))
    head = f"{'case':24}" + "".join(
        f"{n[:12] + ' ' + p:>20}" for n in names for p in ("total",))
    lines = [head]
    phases_head = f"{'':24}" + "".join(f"{p:>9}" for p in (*PHASES, "total"))
    out = []
    for name in names:
        out.append(f"--- {name} ({'wall' if column == 0 else 'CPU'} s)")
        out.append(phases_head)
        result = results[name]
        for case in cases:
            phases = result["cases"].get(case)
            if phases is None:
                continue
            out.append(f"{case:24}" + "".join(
                f"{phases.get(p, [0.0, 0.0])[column]:9.2f}" for p in (*PHASES, "total")))
        sums = [sum(c.get(p, [0.0, 0.0])[column] for c in result["cases"].values())
                for p in (*PHASES, "total")]
        out.append(f"{'all cases':24}" + "".join(f"{s:9.2f}" for s in sums))
        out.append(f"start {result['start'][column]:.2f}, resolve "
                   f"{result['resolve'][column]:.2f}, report {result['report'][column]:.2f}, "
                   f"whole {result['total'][column]:.2f}")
    del lines
    return "\n".join(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--against", type=pathlib.Path, help="root of another checkout")
    parser.add_argument("--rounds", type=int, default=1, help="alternating rounds (best of)")
    parser.add_argument("--cpu", type=int, default=max(os.sched_getaffinity(0)))
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--command", action="store_true",
                      help="the whole command only (python -m twosphere_cli reproduce)")
    mode.add_argument("--optima", action="store_true", help="cost per optimum instead")
    parser.add_argument("--keep", type=pathlib.Path,
                        help="write the outputs of the last round into KEEP/this, KEEP/other")
    parser.add_argument("--json", type=pathlib.Path, help="also write the results here")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        result = _child_optima() if args.child == "optima" else _child_reproduce(args.out)
        print(json.dumps(result))
        return
    root = pathlib.Path(__file__).resolve().parents[1]
    checkouts = {"this": root}
    if args.against:
        checkouts["other"] = args.against.resolve()
    what = "optima" if args.optima else "command" if args.command else "reproduce"
    load = os.getloadavg()[0]
    runs: dict = {name: [] for name in checkouts}
    for round_ in range(args.rounds):
        for name, checkout in checkouts.items():
            keep = None
            if args.keep and round_ == args.rounds - 1 and what != "optima":
                keep = str((args.keep / name).resolve())
                shutil.rmtree(keep, ignore_errors=True)
            runs[name].append(_spawn(checkout, what, args.cpu, keep))
    results = {name: _best(r) for name, r in runs.items()}
    print(f"{', '.join(f'{n} = {c}' for n, c in checkouts.items())}; one core (cpu "
          f"{args.cpu}), BLAS threads 1; best of {args.rounds} alternating round(s); load "
          f"average {load:.2f} (1 min) at the start, {os.getloadavg()[0]:.2f} at the end")
    if args.optima:
        for name, rows in results.items():
            for row, value in rows.items():
                print(f"{name:6} {row:22} {value['optima']:5d} optima  "
                      f"{value['wall_ms']:8.2f} ms/optimum wall  "
                      f"{value['cpu_ms']:8.2f} ms/optimum CPU; points solved an optimum "
                      + ", ".join(f"{m} {p:.1f} ({c} calls)"
                                  for m, (c, p) in value["solved"].items()))
    else:
        if what == "reproduce":
            print(_table(results, 0))
            print(_table(results, 1))
        for k, label in ((0, "wall"), (1, "CPU")):
            ours = results["this"]["total"][k]
            line = f"whole run, {label}: this {ours:.2f} s"
            rounds = {n: ", ".join(f"{r['total'][k]:.2f}" for r in runs[n]) for n in runs}
            if "other" in results:
                theirs = results["other"]["total"][k]
                line += f", other {theirs:.2f} s, {theirs / ours:.2f}x"
            print(f"{line}  (rounds: {' / '.join(rounds.values())})")
    if args.json:
        args.json.write_text(json.dumps(runs, indent=1))


if __name__ == "__main__":
    main()
