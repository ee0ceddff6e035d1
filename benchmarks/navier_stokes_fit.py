"""Fit the one amplitude of the extension model to the shipped Navier-Stokes data, with
leave-one-series-out, and print the errors and reversals.

    python benchmarks/navier_stokes_fit.py [--retarded-pair]

The extension model ``oseen-dipole-streaming`` (twosphere_cli/physics/extension.py) has no
fitted constant: every term is derived.  The one overall factor a fit could adjust is the
amplitude ``kappa_S`` of its steady-streaming force (``streaming``, 1 = derived).  This
script fits ``kappa_S`` **only to the shipped data** (twosphere_cli/data/
navier-stokes-small-amplitude.toml: xi = 0.5, neutrally buoyant, delta = 3 and 3.5), on
each series alone and on both, and scores each fit on the series it was not fitted on
(leave-one-series-out).  It prints, per series: the rms relative error of ``v2`` for
``R <= 20`` and for all ``R``, and the reversal ``R`` of the model against the data's.

Weights of the least-squares fit: 5 % of ``|v2|`` (at least 1e-4), 20 % for the mesh
``m = 64`` values at ``R >= 150`` (the data file: under-resolved by up to 20 % there).

Everything it prints comes from the shipped data and the committed code; it takes a few
seconds.
"""

from __future__ import annotations

import dataclasses
import pathlib
import sys

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from twosphere_cli.physics.extension import OSEEN_DIPOLE_STREAMING  # noqa: E402
from twosphere_cli.studies.navier_stokes import (comparison_table, navier_stokes_series,  # noqa: E402
                                                 small_amplitude_v2, summary_table)

BOUNDS = (0.0, 5.0)


#: ``--retarded-pair``: score the extension with its mechanical pair coupling retarded
#: (term 5, ``StreamingModel.retarded_pair``) instead of the default.
BASE = {"model": OSEEN_DIPOLE_STREAMING}


def model_with(kappa: float):
    """The extension with the streaming amplitude ``kappa`` (1: as derived)."""
    return dataclasses.replace(BASE["model"], name=f"kappa_S = {kappa:.3f}",
                               streaming=float(kappa))


def weights(series) -> np.ndarray:
    relative = np.where((series.R >= 150) & (series.mesh <= 64), 0.20, 0.05)
    return np.maximum(relative * np.abs(series.v2), 1e-4)


def fit(series_list) -> float:
    """``kappa_S`` minimizing the weighted squared misfit of ``v2`` on ``series_list``."""
    def residuals(x):
        model = model_with(x[0])
        return np.concatenate([(small_amplitude_v2(model, R=s.R, **s.groups()) - s.v2)
                               / weights(s) for s in series_list])

    return float(least_squares(residuals, [1.0], bounds=BOUNDS).x[0])


def scores(kappa: float):
    """Per series: rms (R <= 20), rms (all), reversal model / data, by delta."""
    summary = summary_table(comparison_table([model_with(kappa)]))
    return {row.delta: row for row in summary.itertuples()}


def line(label: str, row) -> str:
    reversal = f"{row.R_rev:6.1f}" if np.isfinite(row.R_rev) else "  none"
    error = f"{100 * row.R_rev_error:+5.1f} %" if np.isfinite(row.R_rev) else "    -"
    return (f"  {label:<34s} rms(R <= 20) {row.rms_low_R:.3f} ({row.points_low_R:2d} points)  "
            f"rms(all) {row.rms_all:.3f} ({row.points_all:2d})  reversal {reversal} vs "
            f"Navier-Stokes {row.R_rev_ns:5.1f} ({error})")


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if "--retarded-pair" in args:
        BASE["model"] = dataclasses.replace(OSEEN_DIPOLE_STREAMING, retarded_pair=True)
        print("(mechanical pair coupling: retarded, term 5 on)")
    series = navier_stokes_series()
    by_delta = {s.delta: s for s in series}
    print("Extension model oseen-dipole-streaming against the shipped small-amplitude "
          "Navier-Stokes data")
    print("(xi = 0.5, sigma_a = sigma_b = 1; delta = "
          + ", ".join(f"{s.delta:g} ({s.R.size} points)" for s in series) + ")\n")
    derived = scores(1.0)
    print("kappa_S = 1 (derived, nothing fitted):")
    for delta, row in derived.items():
        print(line(f"delta = {delta:g}", row))
    print("\nFitted kappa_S (least squares on v2; weights in the docstring):")
    fitted = {}
    for delta, train in by_delta.items():
        kappa = fitted[delta] = fit([train])
        print(f"  {f'fitted on delta = {delta:g} alone:':<34s} kappa_S = {kappa:.4f}")
    kappa_both = fit(series)
    print(f"  {'fitted on both series:':<34s} kappa_S = {kappa_both:.4f}")
    print("\nLeave one series out (fit on one delta, score on the other):")
    for train, kappa in fitted.items():
        for delta, row in scores(kappa).items():
            if delta != train:
                print(line(f"fit delta = {train:g} -> predict {delta:g}", row))
    print("\nFitted on both series:")
    for delta, row in scores(kappa_both).items():
        print(line(f"delta = {delta:g}", row))
    print("\nReversal R per series: the data's interpolated linearly in log R between the two "
          "points around the change of sign (the data file states 87 +- 3 and 80).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
