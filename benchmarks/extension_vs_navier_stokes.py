"""The extension model and the paper's models against the finite-element Navier-Stokes
solver, on swimmers the shipped data do not cover; and the ablations of the extension.

    python benchmarks/extension_vs_navier_stokes.py [--navier-stokes-csv FILE] [--mesh coarse]

Solves the small-amplitude Navier-Stokes ``v2(R)`` (twosphere_cli/solvers/navier_stokes/) on a grid
of swimmers -- other radius ratios ``xi``, distances ``delta`` and densities (heavy, light,
unequal) -- at ``R = 0.3 .. 100``, refines each Navier-Stokes reversal by one more solve at
the interpolated root, and prints, as markdown (docs/navier-stokes.md, Sec. 7):

1. per swimmer and model: the rms relative error of ``v2`` over the points where
   ``|v2_NS|`` exceeds 10 % of its largest value on the grid (near the reversal a relative
   error means nothing), the range of the ratio ``v2_model / v2_NS`` over those points
   where both are positive, and the reversal ``R`` of the model (``reversal_over_R`` of
   its exact small-amplitude ``v2``) against the solver's;
2. the same rms, pooled over all swimmers, for variants of the extension: the mechanical
   pair coupling steady (default) or retarded (``retarded_pair``), and each piece of the
   term-3 closure switched off (``closure_relative``, ``closure_frame``, ``closure_shift``,
   ``closure_quasi_static``, ``closure_faxen``), with the reversal at ``xi = 0.5,
   delta = 3``.

Meshes are shared by swimmers of equal geometry (the densities enter only the first-order
sphere motions).  ``--mesh coarse`` (default) is one level; its difference from the default
level is the solver's error estimate (docs/navier-stokes.md, Sec. 7: 0.04-0.3 % at
``R = 1-30``, up to ~3 % of ``|v2|`` near the reversal, where ``v2`` is small), far below
the models' errors measured here.  A few seconds a point on an idle core; the whole grid
~5-10 min (much longer on a loaded machine; ``--geometries`` splits it over processes).
``--navier-stokes-csv FILE ...`` reads the solver's values from the files if they all exist
(concatenated) and writes them to the first otherwise (nothing is cached in the package).
The table of docs/navier-stokes.md, Sec. 7 came from three processes,
``--geometries 0``, ``1 2`` and ``3 4 5``, each with its own file, then one run reading all
three.
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import sys
import time

import numpy as np
import pandas as pd

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from twosphere_cli.solvers.navier_stokes import MESH_LEVELS, pair_mesh  # noqa: E402
from twosphere_cli.solvers.navier_stokes.small_amplitude import (first_order_response,  # noqa: E402
                                                         mean_velocity)
from twosphere_cli.solvers.navier_stokes.stokes import discretize  # noqa: E402
from twosphere_cli.physics.extension import OSEEN_DIPOLE_STREAMING  # noqa: E402
from twosphere_cli.studies.navier_stokes import small_amplitude_v2  # noqa: E402
from twosphere_cli.studies.optimize import reversal_over_R  # noqa: E402

#: (xi, delta, ((sigma_a, sigma_b), ...)): geometries, each with its densities.
GRID = (
    (0.5, 3.0, ((1.0, 1.0), (5.0, 5.0), (0.5, 0.5), (1.0, 4.0))),
    (0.3, 3.0, ((1.0, 1.0),)),
    (0.7, 3.0, ((1.0, 1.0),)),
    (0.5, 2.5, ((1.0, 1.0),)),
    (0.5, 4.0, ((1.0, 1.0), (10.0, 10.0))),
    (0.5, 6.0, ((1.0, 1.0),)),
)
R_GRID = (0.3, 1.0, 3.0, 10.0, 30.0, 60.0, 100.0)
#: Points with |v2_NS| below this fraction of the series' largest are left out of the rms.
SIGNIFICANT = 0.10
PAPER_MODELS = ("oseen", "oseen-star", "oseen-dipole")


def extension_variants():
    """The extension and its variants: (label, model)."""
    base = OSEEN_DIPOLE_STREAMING
    variants = [("oseen-dipole-streaming (default)", base),
                ("retarded pair coupling (term 5 on)",
                 dataclasses.replace(base, retarded_pair=True))]
    for field, label in (("closure_relative", "relative velocity (W_rel -> W)"),
                         ("closure_frame", "frame term"), ("closure_shift", "shift term"),
                         ("closure_quasi_static", "quasi-static subtraction"),
                         ("closure_faxen", "Faxen Laplacian")):
        variants.append((f"without {label}", dataclasses.replace(base, **{field: False})))
    variants.append(("streaming off (kappa_S = 0)", dataclasses.replace(base, streaming=0.0)))
    return variants


def _solve_geometry(xi, delta, densities, R_values, spec):
    """Rows (xi, delta, sigma_a, sigma_b, R, v2, seconds): one mesh per R, every density."""
    rows = []
    for R in R_values:
        start = time.perf_counter()
        disc = discretize(pair_mesh(xi, delta, R, spec))
        hat = disc.solve(0.0, [[1.0, 1.0]])
        for sigma_a, sigma_b in densities:
            v2 = mean_velocity(disc, first_order_response(disc, R, sigma_a, sigma_b), hat)
            rows.append(dict(xi=xi, delta=delta, sigma_a=sigma_a, sigma_b=sigma_b, R=R,
                             v2=float(v2), seconds=time.perf_counter() - start))
    return rows


def _refine_reversals(table, spec):
    """One more solve per reversing swimmer at the log-linear root between its grid points."""
    rows = []
    for (xi, delta, sigma_a, sigma_b), series in table.groupby(
            ["xi", "delta", "sigma_a", "sigma_b"]):
        R_rev = _crossing(series.R.to_numpy(), series.v2.to_numpy())
        if np.isfinite(R_rev):
            rows += _solve_geometry(xi, delta, ((sigma_a, sigma_b),), (R_rev,), spec)
    return rows


def navier_stokes_grid(spec, paths=(), geometries=None) -> pd.DataFrame:
    """The solver's ``v2`` on :data:`GRID` (the entries ``geometries``, default all) x
    :data:`R_GRID`: read from ``paths`` if they all exist (concatenated), else computed and
    written to the first."""
    if paths and all(path.exists() for path in paths):
        return pd.concat([pd.read_csv(path) for path in paths], ignore_index=True)
    rows = []
    chosen = range(len(GRID)) if geometries is None else geometries
    for xi, delta, densities in (GRID[i] for i in chosen):
        rows += _solve_geometry(xi, delta, densities, R_GRID, spec)
        print(f"  Navier-Stokes xi = {xi:g}, delta = {delta:g}: "
              f"{sum(r['seconds'] for r in rows[-len(R_GRID) * len(densities):]):.0f} s",
              file=sys.stderr)
    table = pd.DataFrame(rows)
    table = pd.concat([table, pd.DataFrame(_refine_reversals(table, spec))],
                      ignore_index=True).sort_values(["xi", "delta", "sigma_a", "sigma_b", "R"])
    if paths:
        table.to_csv(paths[0], index=False)
    return table


def _crossing(R, v2) -> float:
    """The first + to - change of sign of ``v2(R)``, linear in ``log R`` (NaN if none)."""
    where = np.flatnonzero((v2[:-1] > 0) & (v2[1:] < 0))
    if not where.size:
        return float("nan")
    i = where[0]
    x0, x1 = np.log(R[i]), np.log(R[i + 1])
    return float(np.exp(x0 - v2[i] * (x1 - x0) / (v2[i + 1] - v2[i])))


def _scores(model, series, groups):
    """rms relative error, ratio range where both > 0, reversal R of ``model``."""
    R, truth = series.R.to_numpy(), series.v2.to_numpy()
    v2 = small_amplitude_v2(model, R=R, **groups)
    significant = np.abs(truth) >= SIGNIFICANT * np.abs(truth).max()
    rms = float(np.sqrt(np.mean(((v2 - truth) / truth)[significant] ** 2)))
    positive = (v2 > 0) & (truth > 0) & significant
    ratio = v2[positive] / truth[positive]
    found = reversal_over_R(**groups, eps=0.0, model=model,
                            velocity=lambda R, **g: small_amplitude_v2(model, R=R, **g))
    return rms, (ratio.min(), ratio.max()) if ratio.size else (np.nan, np.nan), \
        float(found.R_rev), (v2 - truth)[significant] / truth[significant]


def _label(groups) -> str:
    return (f"xi = {groups['xi']:g}, delta = {groups['delta']:g}, "
            f"sigma = {groups['sigma_a']:g}/{groups['sigma_b']:g}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--navier-stokes-csv", type=pathlib.Path, nargs="*", default=(),
                        help="read the solver's values from these files (concatenated) if "
                        "they exist, else write them to the first")
    parser.add_argument("--geometries", type=int, nargs="*", default=None,
                        help="indices into GRID to solve (to split the work over cores)")
    parser.add_argument("--mesh", default="coarse", choices=sorted(MESH_LEVELS))
    args = parser.parse_args(argv)
    start = time.perf_counter()
    table = navier_stokes_grid(MESH_LEVELS[args.mesh], tuple(args.navier_stokes_csv),
                               args.geometries)
    print(f"Navier-Stokes grid: {len(table)} points, mesh {args.mesh!r}, "
          f"{table.seconds.sum():.0f} s of solver time\n")
    variants = extension_variants()
    print("| swimmer | model | rms rel. error of v2 | v2 / v2_NS (both > 0) | "
          "reversal R | Navier-Stokes |")
    print("|---|---|---:|---:|---:|---:|")
    pooled = {label: [] for label, _ in variants}
    reversal_base = {}
    for keys, series in table.groupby(["xi", "delta", "sigma_a", "sigma_b"]):
        groups = dict(zip(("xi", "delta", "sigma_a", "sigma_b"), map(float, keys)))
        R_ns = _crossing(series.R.to_numpy(), series.v2.to_numpy())
        ns_text = f"{R_ns:.1f}" if np.isfinite(R_ns) else "none <= 100"
        for name, model in [(m, m) for m in PAPER_MODELS] + variants[:2]:
            label = name
            rms, (low, high), R_rev, _ = _scores(model, series, groups)
            rev = (f"{R_rev:.1f}" + (f" ({100 * (R_rev / R_ns - 1):+.0f} %)"
                                      if np.isfinite(R_ns) else "")
                   if np.isfinite(R_rev) else "none")
            print(f"| {_label(groups)} | {label} | {rms:.3f} | {low:.2f}-{high:.2f} | "
                  f"{rev} | {ns_text} |")
        for label, model in variants:
            rms, _, R_rev, errors = _scores(model, series, groups)
            pooled[label].append(errors)
            if groups == dict(xi=0.5, delta=3.0, sigma_a=1.0, sigma_b=1.0):
                reversal_base[label] = (R_rev, R_ns)
    print("\nAblations (rms relative error of v2 pooled over every swimmer and significant "
          "point; worst swimmer's rms; reversal at xi = 0.5, delta = 3, sigma = 1):\n")
    print("| variant | pooled rms | worst swimmer rms | reversal R (NS) |")
    print("|---|---:|---:|---:|")
    for label, _ in variants:
        errors = pooled[label]
        every = np.concatenate(errors)
        worst = max(float(np.sqrt(np.mean(e**2))) for e in errors)
        R_rev, R_ns = reversal_base.get(label, (np.nan, np.nan))
        rev = f"{R_rev:.1f}" if np.isfinite(R_rev) else "none"
        print(f"| {label} | {np.sqrt(np.mean(every**2)):.3f} | {worst:.3f} | "
              f"{rev} ({R_ns:.1f}) |")
    print(f"\n(total {time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
