"""Every number the paper states, against ours: the published-values report.

Each entry of ``published-values.toml`` (shipped in ``twosphere_cli/data``) is recomputed
here from the numeric core by a function named after its ``id``.  A value printed with ``k``
digits is *reproduced* when ours rounds to the same digits; otherwise it *differs*, and
where the paper is known to be inconsistent (SPEC section 5, or a finding of ours listed in
:data:`NOTES`) it *differs, see note*.
"""

from __future__ import annotations

import decimal
import re
import tomllib
from importlib import resources

import numpy as np
import pandas as pd

__all__ = ["NOTES", "published_values", "reproduction_table", "reproduction_markdown",
           "rounds_to_printed"]

#: The misprints and inconsistencies of the paper, one sentence each (SPEC section 5, and
#: ``ours-*``: found by this project).
NOTES = {
    "SPEC 5.1": "Eq. 6.8 prints (sigma_a* - 2 xi^3 sigma_b*); (sigma_a* - xi^3 sigma_b*) is "
                "right: only then does it match Eq. 4.3 to order eps^2 and V_2x = 0.002194.",
    "SPEC 5.2": "Eq. 6.16 prints r_b with (xi^2 - delta^2); (xi - delta^2) reproduces the "
                "paper's own V_2x = 0.002194 eps^2 (Hubert case).",
    "SPEC 5.3": "Sec. VII, third case: the text says rho_a = rho_b = 0, which gives V = 0 for "
                "b = a by symmetry; the quoted numbers follow from xi = 1, sigma_a = 1, "
                "sigma_b = 0, eps = 1.5.",
    "SPEC 5.4": "Fig. 8's caption says eps = delta - 1 - xi_x, the text f = d - 2a; the quoted "
                "values at delta = 3.5 follow f = d - 2a, which we use.",
    "SPEC 5.5": "R_xx(3.5) as printed is up to 0.8 % off the precise optimum; in the Oseen* "
                "model R_xx scales exactly as 1/(sigma_a* + xi^3 sigma_b*), so 3.032 and 4.529 "
                "cannot both be right.",
    "SPEC 5.6": "Table I: the L^(1) column is reproduced to all digits; several V^(1) entries "
                "are up to ~0.8 % above Eq. 3.5 (the printed L^(1) follows our V^(1), not the "
                "printed one); the headings mix 10^6 and 10^5.",
    "SPEC 5.7": "Eq. 3.3, third line, misses a parenthesis: (Z_1s - omega M_1c) U_0.",
    "ours-5.13": "Eq. 5.13: the printed root sum for mu_1 equals minus its printed closed form; "
                 "the closed form is right (it matches the quadrature m_1s,1).",
    "ours-fig4": "Fig. 4: V_2xx/eps^2 approaches 0.05647/delta^2 only as O(1/delta) (it is about "
                 "half of it at delta = 3.5, as the paper's own V_2x = 0.002194 against "
                 "V_asx = 0.00444 shows), so the curves 'nearly coincide' only at large delta.",
    "ours-xi-star": "xi_x(3.5) in the Oseen* model is 0.5619 (a fine scan confirms it, for "
                    "sigma = 1 and 0.5 alike); the printed 0.561 is that value truncated, not "
                    "rounded.",
}

#: Extra notes of ours for published ids (SPEC's own notes are in the TOML).
EXTRA_NOTES = {
    "sec7-opt-os-rho1-xi": "ours-xi-star",
    "sec7-opt-os-rho05-xi": "ours-xi-star",
}


def _data_text() -> str:
    return resources.files("twosphere_cli.data").joinpath("published-values.toml").read_text()


def published_values() -> tuple[list[dict], dict]:
    """The ``[[value]]`` entries (each with its printed literal) and the ``[table1]`` block."""
    text = _data_text()
    document = tomllib.loads(text)
    literals = re.findall(r"^value\s*=\s*([-+0-9.eE]+)\s*$", text, flags=re.MULTILINE)
    entries = document["value"]
    if len(literals) != len(entries):
        raise RuntimeError("could not match the printed literals of published-values.toml")
    for entry, literal in zip(entries, literals):
        entry["printed"] = literal
    rows = re.search(r"rows\s*=\s*\[(.*)\]", text, flags=re.DOTALL).group(1)
    table_literals = re.findall(r"\[([^\[\]]+)\]", rows)
    table = document["table1"]
    table["printed_rows"] = [[item.strip() for item in row.split(",")] for row in table_literals]
    return entries, table


def rounds_to_printed(value: float, printed: str) -> bool:
    """True when ``value`` rounded at the printed literal's last digit equals it."""
    literal = decimal.Decimal(printed)
    quantum = decimal.Decimal(1).scaleb(literal.as_tuple().exponent)
    ours = decimal.Decimal(repr(float(value))).quantize(quantum, rounding=decimal.ROUND_HALF_EVEN)
    return ours == literal


# ----------------------------------------------------------------------------- ours
def _expansion_v2(p):
    from .studies.expansion import velocity_expansion

    return velocity_expansion(**p["params"], model=p["model"]).v2


def _xi_asx(p):
    from .studies.asymptotics import optimal_asymptotic_ratio

    return optimal_asymptotic_ratio()


def _asymptotic_peak(p, sigma=1.0):
    from .studies.asymptotics import asymptotic_peak, optimal_asymptotic_ratio

    return asymptotic_peak(xi=optimal_asymptotic_ratio(), delta=1.0, eps=1.0, sigma_a=sigma,
                           sigma_b=sigma)


def _V_asxx(p):
    return _asymptotic_peak(p).V_asx


def _R_asxx_coefficient(p):
    # R_asxx sigma_a*: evaluate at sigma_a = sigma_b = 1 (sigma* = 3/2) and scale back
    return _asymptotic_peak(p).R_asx * 1.5


def _R_asxx_neutral(p):
    return _asymptotic_peak(p).R_asx


def _hubert(p):
    from .studies.asymptotics import asymptotic_peak

    return asymptotic_peak(**p["params"], eps=1.0)


def _small_amplitude(p):
    from .studies.asymptotics import small_amplitude_peak

    return small_amplitude_peak(**p["params"], model=p["model"])


def _peak(p, method="first-harmonic"):
    from .studies.optimize import maximize_over_R

    return maximize_over_R(**p["params"], model=p["model"], method=method)


def _optimum(p):
    from .studies.optimize import optimize_radius_ratio

    q = p["params"]
    return optimize_radius_ratio(q["delta"], sigma_a=q["sigma_a"], sigma_b=q["sigma_b"],
                                 model=p["model"], stroke="d-2a")


def _compute(entry: dict) -> float:
    key = entry["id"]
    if key == "sec5-v2-fig2":
        return _expansion_v2(entry)
    if key == "sec6-xi-asx":
        return _xi_asx(entry)
    if key == "sec6-V-asxx":
        return _V_asxx(entry)
    if key == "sec6-R-asxx-coeff":
        return _R_asxx_coefficient(entry)
    if key == "sec6-R-asxx-neutral":
        return _R_asxx_neutral(entry)
    if key == "sec7-hubert-R-asx":
        return _hubert(entry).R_asx
    if key == "sec7-hubert-V-asx":
        return _hubert(entry).V_asx
    if key.startswith("sec7-hubert-R-2x"):
        return _small_amplitude(entry).R_2x
    if key.startswith("sec7-hubert-V-2x"):
        return _small_amplitude(entry).V_2x
    if re.fullmatch(r"sec7-(case\d|f15)-Vx1", key):
        return _peak(entry).V_x
    if re.fullmatch(r"sec7-(case\d|f15)-Rx1", key):
        return _peak(entry).R_x
    if re.fullmatch(r"sec7-case\d-Vx-exact", key):
        return _peak(entry, method="exact").V_x
    if key.startswith("sec7-opt-"):
        best = _optimum(entry)
        return {"xi": best.xi_x, "R": best.R_xx, "V": best.V_xx}[key.rsplit("-", 1)[1]]
    raise KeyError(f"no computation for published value {key!r}")


def _status(reproduced: bool, note: str) -> str:
    if reproduced:
        return "reproduced"
    return "differs, see note" if note else "differs"


def _note_key(text: str) -> str:
    match = re.search(r"SPEC (5\.\d)", text or "")
    return f"SPEC {match.group(1)}" if match else ""


def reproduction_table() -> pd.DataFrame:
    """One row per published value and per Table I entry: published, ours, deviation, status."""
    entries, table = published_values()
    rows = []
    for entry in entries:
        ours = float(np.asarray(_compute(entry)))
        note = EXTRA_NOTES.get(entry["id"]) or _note_key(entry.get("note", ""))
        reproduced = rounds_to_printed(ours, entry["printed"])
        rows.append(dict(id=entry["id"], where=entry["where"], quantity=entry["quantity"],
                         model=entry.get("model", ""), published=entry["printed"], ours=ours,
                         deviation=ours / float(entry["printed"]) - 1, status=_status(reproduced, note),
                         note=note))
    from .studies.power import table1 as table1_study

    ours_table = table1_study([[float(x) for x in row] for row in table["printed_rows"]])
    table_note = _note_key(table.get("note", ""))
    for (R_a, S_a, V_text, L_text), (_, row) in zip(table["printed_rows"], ours_table.iterrows()):
        for quantity, text, ours in (("V^(1)", V_text, row["V1"]), ("L^(1)", L_text, row["L1"])):
            reproduced = rounds_to_printed(ours, text)
            rows.append(dict(id=f"table1-{quantity[0]}-{R_a}-{S_a}", where="Table I",
                             quantity=f"{quantity} at R_a = {R_a}, S_a = {S_a}",
                             model=table["model"], published=text, ours=float(ours),
                             deviation=float(ours) / float(text) - 1,
                             status=_status(reproduced, table_note if quantity == "V^(1)" else ""),
                             note=table_note if not reproduced and quantity == "V^(1)" else ""))
    return pd.DataFrame(rows)


def reproduction_markdown(report: pd.DataFrame) -> str:
    """The report as Markdown: summary line, the table, and the notes."""
    lines = ["# Published values against ours", "", summary_line(report), "",
             "A value is *reproduced* when ours rounds to the printed digits.", "",
             "| id | where | quantity | model | published | ours | deviation | status | note |",
             "|---|---|---|---|---:|---:|---:|---|---|"]
    for row in report.itertuples():
        lines.append(f"| {row.id} | {row.where} | {row.quantity} | {row.model} | {row.published} "
                     f"| {row.ours:.6g} | {100 * row.deviation:+.3f} % | {row.status} | {row.note} |")
    lines += ["", "## Notes", ""]
    for key, text in NOTES.items():
        lines.append(f"- **{key}**: {text}")
    return "\n".join(lines) + "\n"


def summary_line(report: pd.DataFrame) -> str:
    """``N published numbers: ... reproduced, ... differ ...``."""
    counts = report["status"].value_counts()
    return (f"{len(report)} published numbers: {counts.get('reproduced', 0)} reproduced, "
            f"{counts.get('differs, see note', 0)} differ with a documented note, "
            f"{counts.get('differs', 0)} differ without one.")
