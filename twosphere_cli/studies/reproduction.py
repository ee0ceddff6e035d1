"""Every number the paper states, against ours: the published-values report.

The report also has a section of measured numbers that are *not* the paper's: the rms
errors of each model's small-amplitude ``v2`` against the shipped Navier-Stokes data and
the reversal ``R`` per series (:func:`navier_stokes_summary`).  They are kept apart from
the published values and do not enter the summary line.

Each entry of the package data (:mod:`twosphere_cli.published`) names the computation that
reproduces it (``compute = "peak.V_x"``: the registered computation ``peak`` of
:data:`COMPUTATIONS` and its result ``V_x``).  A value printed with ``k`` digits is
*reproduced* when ours rounds to the same digits; otherwise it *differs*, and where the
paper is known to be inconsistent (an entry of docs/errata.md named by the value's
``errata``) and the difference lies within the deviation that entry documents
(:data:`DOCUMENTED_DEVIATION`) it *differs, see note*.  A documented value that drifts
beyond that (a 10 % error in ``R_xx(3.5)``, say) *differs*, so ``twosphere reproduce
--check`` fails on it.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import pandas as pd

from .. import published
from ..published import PublishedValue, published_values, rounds_to_printed
from .asymptotics import (asymptotic_peak, effective_densities, optimal_asymptotic_ratio,
                                  small_amplitude_peak)
from .expansion import velocity_expansion
from .navier_stokes import comparison_table, summary_markdown, summary_table
from .optimize import maximize_over_R, optimize_radius_ratio
from .power import table1 as table1_study

__all__ = ["NOTES", "DOCUMENTED_DEVIATION", "COMPUTATIONS", "reproduction_table", "reproduction_markdown",
           "summary_line", "rounds_to_printed", "MEASURED_MODELS", "navier_stokes_summary"]

#: The models measured against the Navier-Stokes data: the paper's three and the extension.
MEASURED_MODELS = ("oseen", "oseen-star", "oseen-dipole", "oseen-dipole-streaming")

#: One line for each entry of docs/errata.md, by its id (the document has the evidence and
#: what the code uses; a test checks that both list the same ids).
NOTES = {
    "eq-3.3": "Eq. 3.3, third line, misses a parenthesis: (Z_1s - omega M_1c) U_0.",
    "eq-5.13": "Eq. 5.13: the printed root sum for mu_1 equals minus its printed closed form; "
               "the closed form is right (it matches the quadrature m_1s,1).",
    "eq-6.8": "Eq. 6.8 prints (sigma_a* - 2 xi^3 sigma_b*); (sigma_a* - xi^3 sigma_b*) is "
              "right: only then does it match Eq. 4.3 to order eps^2 and V_2x = 0.002194.",
    "eq-6.16": "Eq. 6.16 prints r_b with (xi^2 - delta^2); (xi - delta^2) reproduces the "
               "paper's own V_2x = 0.002194 eps^2 (Hubert case).",
    "sec7-case3": "Sec. VII, third case: the text says rho_a = rho_b = 0, which gives V = 0 for "
                  "b = a by symmetry; the quoted numbers follow from xi = 1, sigma_a = 1, "
                  "sigma_b = 0, eps = 1.5.",
    "fig8-stroke": "Fig. 8's caption says eps = delta - 1 - xi_x, the text f = d - 2a; the "
                   "quoted values at delta = 3.5 follow f = d - 2a, which we use.",
    "rxx-3.5": "R_xx(3.5) as printed is up to 0.8 % off the precise optimum; in the Oseen* "
               "model R_xx scales exactly as 1/(sigma_a* + xi^3 sigma_b*), so 3.032 and 4.529 "
               "cannot both be right.",
    "xi-star-3.5": "xi_x(3.5) in the Oseen* model is 0.5619 (a fine scan confirms it, for "
                   "sigma = 1 and 0.5 alike); the printed 0.561 is that value truncated, not "
                   "rounded.",
    "table1": "Table I: the L^(1) column is reproduced to all digits; several V^(1) entries "
              "are up to ~0.8 % above Eq. 3.5 (the printed L^(1) follows our V^(1), not the "
              "printed one); the headings mix 10^6 and 10^5.",
    "fig4-approach": "Fig. 4: V_2xx/eps^2 approaches 0.05647/delta^2 only as O(1/delta) (about "
                     "half of it at delta = 3.5, as the paper's own V_2x = 0.002194 against "
                     "V_asx = 0.00444 shows), so the curves 'nearly coincide' only at large "
                     "delta.",
    "fig5-styles": "Fig. 5: the caption draws V^(1) short-dashed and Eq. 6.1 long-dashed, the "
                   "text the other way round; our figure follows the caption.",
    "eq-numbering": "The LaTeX labels 2.10 and 4.9 are used twice, so in the printed paper "
                    "every equation after the second of each is one above its label (Fig. 1's "
                    "Eqs. 4.12, 4.13 are labelled 4.11, 4.12); the caption and the text use the "
                    "printed numbers, and so does twosphere.",
}


#: The largest relative deviation each entry of docs/errata.md documents, for the entries
#: that document one: a value carrying the entry that differs by more is reported
#: ``differs`` (fails ``--check``), not ``differs, see note``.  Sources (docs/errata.md):
#: ``rxx-3.5`` "up to 0.8 % off" (ours -0.27 %, -0.44 %, +0.78 %, -0.02 %); ``table1``
#: "V^(1) entries high by up to 0.8 %" (0.04 % to 0.76 %); ``xi-star-3.5`` 0.56189 printed
#: truncated as 0.561 (0.16 %; truncation to three digits is at most 0.001/0.561 = 0.18 %).
#: Entries not listed document no numeric deviation (a formula, a parameter, a caption):
#: a value that differs with only those is ``differs``.
DOCUMENTED_DEVIATION = {"rxx-3.5": 0.01, "table1": 0.01, "xi-star-3.5": 0.002}


# ----------------------------------------------------------------------------- computations
def _expansion(value: PublishedValue):
    return velocity_expansion(**value.parameters(), model=value.model)


def _asymptotic_optimum(value: PublishedValue) -> dict[str, float]:
    """``xi_asx`` (root of the quartic below Eq. 6.6) and Eqs. 6.5, 6.6 there."""
    params = {"sigma_a": 1.0, "sigma_b": 1.0, **value.parameters()}
    xi = optimal_asymptotic_ratio()
    peak = asymptotic_peak(xi=xi, delta=1.0, eps=1.0, variant=value.model, **params)
    sigma_star, _ = effective_densities(params["sigma_a"], params["sigma_b"], value.model)
    return {"xi_asx": xi, "V_asxx_per_eps2": peak.V_asx, "R_asxx": peak.R_asx,
            "R_asxx_times_sigma_star": peak.R_asx * sigma_star}


def _asymptotic_peak(value: PublishedValue):
    return asymptotic_peak(**value.parameters(), eps=1.0, variant=value.model)


def _small_amplitude_peak(value: PublishedValue):
    return small_amplitude_peak(**value.parameters(), model=value.model)


def _peak(value: PublishedValue):
    return maximize_over_R(**value.parameters(), model=value.model,
                           method=value.method or "first-harmonic")


def _optimum(value: PublishedValue):
    q = value.parameters()
    return optimize_radius_ratio(q["delta"], sigma_a=q["sigma_a"], sigma_b=q["sigma_b"],
                                 eps=q["eps"], model=value.model,
                                 method=value.method or "first-harmonic")


#: Computations that published values name (``compute = "name.result"``): each takes the
#: :class:`~twosphere_cli.published.PublishedValue` and returns an object or a dict holding
#: ``result``.
COMPUTATIONS: dict[str, Callable[[PublishedValue], Any]] = {
    "expansion": _expansion,
    "asymptotic-optimum": _asymptotic_optimum,
    "asymptotic-peak": _asymptotic_peak,
    "small-amplitude-peak": _small_amplitude_peak,
    "peak": _peak,
    "optimum": _optimum,
}


def _result(value: PublishedValue, cache: dict) -> Any:
    name, _, _ = value.compute.partition(".")
    if name not in COMPUTATIONS:
        raise KeyError(f"published value {value.id!r}: no computation {name!r}; known: "
                       f"{', '.join(COMPUTATIONS)}")
    key = (name, value.model, value.method, tuple(sorted(value.parameters().items())))
    if key not in cache:
        cache[key] = COMPUTATIONS[name](value)
    return cache[key]


def _compute(value: PublishedValue, cache: dict | None = None) -> float:
    """Our number for a published value (its ``compute`` key)."""
    result = _result(value, {} if cache is None else cache)
    field = value.compute.partition(".")[2]
    found = result[field] if isinstance(result, dict) else getattr(result, field)
    return float(np.asarray(found))


def _status(reproduced: bool, errata, deviation: float) -> tuple[str, str]:
    """``(status, note)`` of a value: ``reproduced``; ``differs, see note`` where an entry
    of docs/errata.md it carries documents a deviation at least this large
    (:data:`DOCUMENTED_DEVIATION`); else ``differs``, with a note saying by how much it
    exceeds the documented deviation where it carries an entry."""
    note = ", ".join(errata)
    if reproduced:
        return "reproduced", note
    bound = max((DOCUMENTED_DEVIATION.get(key, 0.0) for key in errata), default=0.0)
    if note and abs(deviation) <= bound:
        return "differs, see note", note
    if not note:
        return "differs", ""
    return "differs", (f"{note}: differs by {100 * deviation:+.2f} %, beyond the "
                       f"{100 * bound:g} % documented")


def reproduction_table() -> pd.DataFrame:
    """One row per published value and per Table I entry: published, ours, deviation, status.

    ``note`` lists the docs/errata.md entries that concern a value.
    """
    rows = []
    cache: dict = {}
    for value in published_values():
        ours = _compute(value, cache)
        deviation = ours / value.value - 1
        status, note = _status(rounds_to_printed(ours, value.printed), value.errata, deviation)
        rows.append(dict(id=value.id, where=value.where, quantity=value.quantity,
                         model=value.model or "", published=value.text, ours=ours,
                         deviation=deviation, status=status, note=note))
    data = published.table1()
    ours_table = table1_study()
    for R_a, S_a, V_text, L_text, (_, row) in zip(
            data.column("R_a"), data.column("S_a"), data.column("V1"), data.column("L1"),
            ours_table.iterrows()):
        for quantity, printed, ours in (("V^(1)", V_text, row["V1"]), ("L^(1)", L_text, row["L1"])):
            reproduced = rounds_to_printed(ours, printed)
            deviation = float(ours) / float(printed) - 1
            status, note = _status(reproduced, () if reproduced else data.errata, deviation)
            rows.append(dict(id=f"table1-{quantity[0]}-{R_a}-{S_a}", where=data.where,
                             quantity=f"{quantity} at R_a = {R_a}, S_a = {S_a}",
                             model=data.model, published=str(printed), ours=float(ours),
                             deviation=deviation, status=status, note=note))
    return pd.DataFrame(rows)


def navier_stokes_summary(models=MEASURED_MODELS) -> pd.DataFrame:
    """Measured, not published: per Navier-Stokes series and model, the rms relative error
    of ``v2`` (``R <= 20`` and all ``R``) and the reversal ``R``
    (:func:`twosphere_cli.studies.navier_stokes.summary_table`)."""
    return summary_table(comparison_table(models))


def reproduction_markdown(report: pd.DataFrame, measured: pd.DataFrame | None = None) -> str:
    """The report as Markdown: summary line, the table, the errata it cites, and (given
    ``measured``, a :func:`navier_stokes_summary`) the Navier-Stokes section."""
    lines = ["# Published values against ours", "", summary_line(report), "",
             "A value is *reproduced* when ours rounds to the printed digits; deviation = "
             "ours/published - 1. Notes name entries of the errata (twosphere docs errata; "
             "docs/errata.md in the repository).", "",
             "| id | where | quantity | model | published | ours | deviation | status | note |",
             "|---|---|---|---|---:|---:|---:|---|---|"]
    for row in report.itertuples():
        lines.append(f"| {row.id} | {row.where} | {row.quantity} | {row.model} | {row.published} "
                     f"| {row.ours:.6g} | {100 * row.deviation:+.3f} % | {row.status} | {row.note} |")
    lines += ["", "## Errata", ""]
    for key, text in NOTES.items():
        lines.append(f"- **{key}**: {text}")
    if measured is not None:
        lines += ["", "## Measured, not published: the models against small-amplitude "
                  "Navier-Stokes", "",
                  "Not numbers of the paper (they are not in the count above): the "
                  "small-amplitude v2 = V/eps^2 of each model against the shipped "
                  "Navier-Stokes data (Derr et al.'s public code; twosphere docs navier-stokes). "
                  "rms relative error over the data points (R <= 20: below the reversal, "
                  "where the data are resolved); reversal R where v2 turns negative (the "
                  "data's interpolated linearly in log R; the data file states 87 +- 3 and "
                  "80). oseen-dipole-streaming is our extension, not the paper's; its one "
                  "amplitude is derived, not fitted (benchmarks/navier_stokes_fit.py).", "",
                  summary_markdown(measured).rstrip("\n")]
    return "\n".join(lines) + "\n"


def summary_line(report: pd.DataFrame) -> str:
    """``N published numbers: ... reproduced, ... differ ...``."""
    counts = report["status"].value_counts()
    return (f"{len(report)} published numbers: {counts.get('reproduced', 0)} reproduced, "
            f"{counts.get('differs, see note', 0)} differ with a documented note, "
            f"{counts.get('differs', 0)} differ without one.")
