"""Tables of ``V`` over parameter grids, and of the peak over ``R`` (Secs. IV, VI, VII).

A study returns a :class:`pandas.DataFrame` with one row per (point, model, method): both
the CSV writer and the figure functions consume it; nothing here draws or writes files.
"""

from __future__ import annotations

import itertools
from typing import Callable, Optional

import numpy as np
import pandas as pd

from ..chunks import velocity_chunk
from .optimize import maximize_over_R

__all__ = [
    "GROUPS",
    "combine",
    "velocity_table",
    "peak_table",
    "optimum_table",
    "CONVERGENCE_TOLERANCE",
    "APPROXIMATION_WARNING",
]

GROUPS = ("xi", "delta", "eps", "R", "sigma_a", "sigma_b")
#: Relative error estimate above which a converged-looking number gets a note.
CONVERGENCE_TOLERANCE = 1e-6
#: |V^(1) - V_exact| / |V_exact| above which both rows get a note (the approximation is off).
APPROXIMATION_WARNING = 0.10

Evaluator = Callable[..., dict]


def combine(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Outer product of the 1-d arrays among ``values`` (scalars broadcast), flattened.

    The order is that of ``values``' keys, the last varying fastest.
    """
    arrays = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in values.items()}
    grids = np.meshgrid(*arrays.values(), indexing="ij")
    return {k: g.ravel() for k, g in zip(arrays, grids)}


def velocity_table(points: dict[str, np.ndarray], *, models, methods, harmonics: int = 8,
                   evaluate: Optional[Evaluator] = None) -> pd.DataFrame:
    """``V`` at every point for every model and method (long format).

    Parameters
    ----------
    points : dict
        Flat, equal-length arrays of the six groups (see :func:`combine`).
    models, methods : sequence of str
    harmonics : int
        Order for ``method="harmonics"``.
    evaluate : callable, optional
        ``evaluate(model=, method=, harmonics=, **points) -> dict of arrays`` (``V``,
        ``error_estimate`` and, for first-harmonic, ``A, B, C, R_x, V_x, half_width``); the
        CLI passes a chunked, optionally parallel evaluator.  Default: one direct call of
        :func:`twosphere_cli.chunks.velocity_chunk`, the same unit of work.

    Returns
    -------
    pandas.DataFrame
        Columns ``xi, delta, eps, R, sigma_a, sigma_b, model, method, harmonics, V,
        error_estimate``, the first-harmonic scaling columns, and ``note`` (why a value is
        missing or should not be trusted; empty when fine).
    """
    evaluate = evaluate or velocity_chunk
    frames = []
    for model, method in itertools.product(models, methods):
        values = evaluate(model=model, method=method, harmonics=harmonics, **points)
        frame = pd.DataFrame({**points, "model": model, "method": method,
                              "harmonics": harmonics if method == "harmonics" else
                              (1 if method == "first-harmonic" else 0)})
        for key, array in values.items():
            frame[key] = np.asarray(array)
        frames.append(frame)
    table = pd.concat(frames, ignore_index=True)
    for column in ("A", "B", "C", "R_x", "V_x", "half_width"):
        if column not in table:
            table[column] = np.nan
    table["note"] = _notes(table)
    return table


def _notes(table: pd.DataFrame) -> pd.Series:
    notes = pd.Series([""] * len(table), index=table.index, dtype=object)
    estimate = table["error_estimate"].to_numpy(dtype=float)
    V = table["V"].to_numpy(dtype=float)
    loose = np.isfinite(estimate) & (estimate > CONVERGENCE_TOLERANCE * np.maximum(np.abs(V), 1e-300))
    loose &= estimate > 1e-15
    for i in np.flatnonzero(loose):
        notes.iat[i] = f"not converged: error estimate {estimate[i]:.2g}"
    first = table["method"] == "first-harmonic"
    notes[first & table["R_x"].isna()] = "no maximum over R (C <= 0: massless spheres)"
    # V^(1) against exact where both were computed: the blocks of one model share the
    # point order, so the two methods' rows align by position
    for model in table["model"].unique():
        rows = {m: np.flatnonzero((table["model"] == model) & (table["method"] == m))
                for m in ("first-harmonic", "exact")}
        if not all(len(r) for r in rows.values()):
            continue
        first_V, exact_V = V[rows["first-harmonic"]], V[rows["exact"]]
        with np.errstate(divide="ignore", invalid="ignore"):
            gap = np.abs(first_V - exact_V) / np.abs(exact_V)
        # V at rounding level (zero stroke, the Stokes limit R -> 0) has no meaningful gap
        gap[np.maximum(np.abs(first_V), np.abs(exact_V)) < 1e-14] = 0.0
        for j in np.flatnonzero(gap > APPROXIMATION_WARNING):
            text = f"V^(1) differs from exact by {100 * gap[j]:.0f} %"
            for i in (rows["first-harmonic"][j], rows["exact"][j]):
                notes.iat[i] = f"{notes.iat[i]}; {text}" if notes.iat[i] else text
    return notes


def peak_table(points: dict[str, np.ndarray], *, models, methods, harmonics: int = 8) -> pd.DataFrame:
    """``R_x`` and ``V_x`` (maximum over ``R``) at every point (Figs. 6, 7; Sec. VII).

    ``points`` holds ``xi, delta, eps, sigma_a, sigma_b`` (no ``R``).  For
    ``first-harmonic`` these are Eq. 4.6; otherwise a search over ``R``.
    """
    frames = []
    for model, method in itertools.product(models, methods):
        peak = maximize_over_R(**points, model=model, method=method, harmonics=harmonics)
        frames.append(pd.DataFrame({**points, "model": model, "method": method,
                                    "R_x": peak.R_x, "V_x": peak.V_x}))
    table = pd.concat(frames, ignore_index=True)
    table["note"] = np.where(table["R_x"].isna(), "no maximum over R", "")
    return table


def optimum_table(delta, *, sigma_a, sigma_b, models, methods, stroke="d-2a", eps=None,
                  harmonics: int = 8) -> pd.DataFrame:
    """``xi_x, R_xx, V_xx`` over ``delta`` for each model and method (Figs. 8-12; Sec. VII).

    ``method="exact"`` optimizes the exact ``V`` (coarser searches: 12 + 25 steps in ``xi``,
    25 in ``R``, enough for curves; the first harmonic uses 24 + 50).
    """
    from .optimize import optimize_radius_ratio

    points = combine({"delta": delta, "sigma_a": sigma_a, "sigma_b": sigma_b})
    frames = []
    for model, method in itertools.product(models, methods):
        search = dict(grid=24, iterations=50) if method == "first-harmonic" else dict(
            grid=12, iterations=25)
        best = optimize_radius_ratio(points["delta"], sigma_a=points["sigma_a"],
                                     sigma_b=points["sigma_b"], model=model, method=method,
                                     stroke=stroke, eps=eps, harmonics=harmonics, **search)
        frames.append(pd.DataFrame({**points, "model": model, "method": method,
                                    "stroke": stroke if eps is None else "fixed eps",
                                    "eps": best.eps, "xi_x": best.xi_x, "R_xx": best.R_xx,
                                    "V_xx": best.V_xx}))
    table = pd.concat(frames, ignore_index=True)
    table["note"] = ""
    return table
