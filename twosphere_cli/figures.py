"""Figures drawn from study tables (one function per kind of figure; no physics here).

Each function takes the table a study returned and returns a matplotlib ``Figure``; the
caller saves it beside the CSV of the same table.  Line styles follow the paper's captions
(solid, long dashes, short dashes, dot-dash); curves the paper does not have (e.g. our exact
values next to ``V^(1)``) are drawn dotted and labelled as ours.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # never a window: batch tool

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

__all__ = ["LINESTYLES", "LABELS", "line_figure", "surface_figure", "label_of"]

LINESTYLES = {
    "solid": "-",
    "long-dash": (0, (9, 4)),
    "short-dash": (0, (3, 3)),
    "dot-dash": "-.",
    "dotted": (0, (1, 2)),
}

#: Axis labels in the paper's notation (math text).
LABELS = {
    "R": r"$R = a^2\omega\rho/\eta$",
    "V": r"$V$",
    "eps": r"$\varepsilon = f/a$",
    "xi": r"$\xi = b/a$",
    "delta": r"$\delta = d/a$",
    "sigma_a": r"$\sigma_a = \rho_a/\rho$",
    "sigma_b": r"$\sigma_b = \rho_b/\rho$",
    "R_x": r"$R_x^{(1)}$",
    "V_x": r"$V_x^{(1)}$",
    "xi_x": r"$\xi_x$",
    "R_xx": r"$R_{xx}^{(1)}$",
    "V_xx": r"$V_{xx}^{(1)}$",
    "R_2xx": r"$R_{2xx}$",
    "V_2xx_per_eps2": r"$V_{2xx}/\varepsilon^2$",
    "D_hat": r"$\hat{\mathcal{D}}$",
    "L": r"$L$",
    "R_a": r"$R_a = a^2\omega\rho_a/\eta$",
    "S_a": r"$S_a = \rho/\rho_a$",
    "omega": r"$\omega$",
    "chi2": r"$\chi''(\omega)$",
}


def label_of(key: str) -> str:
    return LABELS.get(key, key)


def line_figure(table: pd.DataFrame, *, x: str, y: str, curves: list[dict], title: str,
                xscale: str = "linear", yscale: str = "linear", hlines=(), ylabel=None,
                xlabel=None) -> plt.Figure:
    """One line per curve; each curve selects rows by column values.

    ``curves`` items: ``{"where": {column: value, ...}, "label": str, "style": name,
    "color": optional}`` where ``style`` is a key of :data:`LINESTYLES`.  ``hlines`` items:
    ``(value, label, style)``.
    """
    figure, axes = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    for curve in curves:
        rows = table
        for column, value in curve["where"].items():
            rows = rows[rows[column] == value]
        rows = rows.sort_values(x)
        if rows.empty:
            continue
        axes.plot(rows[x], rows[y], linestyle=LINESTYLES[curve.get("style", "solid")],
                  color=curve.get("color", "black"), linewidth=1.6, label=curve["label"])
    for value, label, style in hlines:
        axes.axhline(value, linestyle=LINESTYLES[style], color="0.35", linewidth=1.2, label=label)
    if hlines:  # keep reference lines off the frame
        low, high = axes.get_ylim()
        values = [value for value, _, _ in hlines]
        span = max(high, *values) - min(low, *values)
        axes.set_ylim(min(low, min(values) - 0.05 * span), max(high, max(values) + 0.05 * span))
    axes.set_xscale(xscale)
    axes.set_yscale(yscale)
    axes.set_xlabel(xlabel or label_of(x))
    axes.set_ylabel(ylabel or label_of(y))
    axes.set_title(title, fontsize=10)
    axes.grid(True, which="both", alpha=0.25)
    axes.legend(fontsize=8, frameon=False)
    return figure


def surface_figure(table: pd.DataFrame, *, x: str, y: str, z: str, panels: list[dict],
                   title: str, xscale: str = "log", yscale: str = "log") -> plt.Figure:
    """Filled contours of ``z`` over the ``(x, y)`` grid, one panel per selection."""
    figure, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.4),
                                layout="constrained", squeeze=False)
    values = [table for _ in panels]
    for panel, rows in zip(panels, values):
        for column, value in panel["where"].items():
            rows = rows[rows[column] == value]
        panel["rows"] = rows
    low = min(p["rows"][z].min() for p in panels)
    high = max(p["rows"][z].max() for p in panels)
    levels = np.linspace(low, high, 21)
    for axis, panel in zip(axes[0], panels):
        grid = panel["rows"].pivot_table(index=y, columns=x, values=z)
        contour = axis.contourf(grid.columns, grid.index, grid.to_numpy(), levels=levels,
                                cmap="viridis")
        axis.contour(grid.columns, grid.index, grid.to_numpy(), levels=levels[::4],
                     colors="white", linewidths=0.5)
        axis.set_xscale(xscale)
        axis.set_yscale(yscale)
        axis.set_xlabel(label_of(x))
        axis.set_ylabel(label_of(y))
        axis.set_title(panel["label"], fontsize=10)
    figure.colorbar(contour, ax=axes[0].tolist(), label=label_of(z))
    figure.suptitle(title, fontsize=10)
    return figure
