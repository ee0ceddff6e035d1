"""Figure specifications, and their drawing from a run's table (no physics here).

A recipe (:mod:`twosphere_cli.runs`) describes each figure as a :class:`LineFigure` or
:class:`SurfaceFigure`: which columns of the run's table to plot, which rows make each curve,
and the paper's line style of each.  :func:`draw` turns a spec and the table into a
matplotlib ``Figure``; the table is written beside it as CSV, so every figure can be
re-plotted from its data.

Importing this module neither imports pyplot nor selects a backend (the command line selects
Agg); drawing imports pyplot on first use.  Line styles follow the paper's captions (solid,
long dashes, short dashes, dot-dash); curves the paper does not have (e.g. our exact values
next to ``V^(1)``) are drawn dotted and labelled as ours.
"""

from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np
import pandas as pd

__all__ = ["LINESTYLES", "LABELS", "Curve", "HLine", "Panel", "LineFigure", "SurfaceFigure",
           "draw", "close", "label_of", "MODEL_NAMES", "MODEL_COLORS", "MODEL_STYLES",
           "CURVE_STYLES"]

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

#: The paper's names, colours and line styles of the models (Figs. 3, 4, 6-12) ...
MODEL_NAMES = {"oseen-dipole": "Oseen-Dipole", "oseen-star": "Oseen*", "oseen": "Oseen"}
MODEL_COLORS = {"oseen-dipole": "black", "oseen-star": "tab:blue", "oseen": "tab:red"}
MODEL_STYLES = {"oseen-dipole": "solid", "oseen-star": "long-dash", "oseen": "dot-dash"}
#: ... and of the V(R) curves of Fig. 5: (style, label).
CURVE_STYLES = {
    "exact": ("solid", "exact"),
    "harmonics": ("dotted", "harmonics N"),
    "first-harmonic": ("short-dash", r"$V^{(1)}$"),
    "asymptotic": ("long-dash", "Eq. 6.1"),
    "hubert": ("dot-dash", "Eq. 6.1, bare densities (Hubert et al.)"),
}


def label_of(key: str) -> str:
    return LABELS.get(key, key)


@dataclasses.dataclass(frozen=True)
class Curve:
    """One line: the rows of the table whose columns equal ``where``, column ``y`` (default:
    the figure's ``y``) against the figure's ``x``."""

    where: dict
    label: Optional[str]
    style: str = "solid"
    color: str = "black"
    y: Optional[str] = None


@dataclasses.dataclass(frozen=True)
class HLine:
    """A horizontal reference line (``label=None``: not in the legend)."""

    value: float
    label: Optional[str]
    style: str = "short-dash"


@dataclasses.dataclass(frozen=True)
class Panel:
    """One panel of a surface figure: the rows whose columns equal ``where``."""

    where: dict
    label: str


@dataclasses.dataclass(frozen=True)
class LineFigure:
    """Curves of ``y`` against ``x``; written as ``NAME{suffix}.{format}``."""

    suffix: str
    x: str
    y: str
    curves: list
    title: str = ""
    hlines: list = dataclasses.field(default_factory=list)
    xscale: str = "linear"
    yscale: str = "linear"
    xlabel: Optional[str] = None
    ylabel: Optional[str] = None


@dataclasses.dataclass(frozen=True)
class SurfaceFigure:
    """Filled contours of ``z`` over the ``(x, y)`` grid, one panel per selection."""

    suffix: str
    x: str
    y: str
    z: str
    panels: list
    title: str = ""
    xscale: str = "log"
    yscale: str = "log"


def _select(table: pd.DataFrame, where: dict) -> pd.DataFrame:
    rows = table
    for column, value in where.items():
        rows = rows[rows[column] == value]
    return rows


def draw(spec, table: pd.DataFrame):
    """The matplotlib ``Figure`` of ``spec`` drawn from ``table``."""
    if isinstance(spec, SurfaceFigure):
        return _surface(spec, table)
    return _lines(spec, table)


def close(figure) -> None:
    """Release a drawn figure (pyplot keeps every figure open until closed)."""
    import matplotlib.pyplot as plt

    plt.close(figure)


def _lines(spec: LineFigure, table: pd.DataFrame):
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    for curve in spec.curves:
        rows = _select(table, curve.where).sort_values(spec.x)
        y = curve.y or spec.y
        if rows.empty or y not in rows:
            continue
        rows = rows.drop_duplicates(spec.x) if curve.y else rows
        axes.plot(rows[spec.x], rows[y], linestyle=LINESTYLES[curve.style], color=curve.color,
                  linewidth=1.6, label=curve.label)
    for line in spec.hlines:
        axes.axhline(line.value, linestyle=LINESTYLES[line.style], color="0.35" if line.label
                     else "0.6", linewidth=1.2 if line.label else 0.8, label=line.label)
    if spec.hlines:  # keep reference lines off the frame
        low, high = axes.get_ylim()
        values = [line.value for line in spec.hlines]
        span = max(high, *values) - min(low, *values)
        axes.set_ylim(min(low, min(values) - 0.05 * span), max(high, max(values) + 0.05 * span))
    axes.set_xscale(spec.xscale)
    axes.set_yscale(spec.yscale)
    axes.set_xlabel(spec.xlabel or label_of(spec.x))
    axes.set_ylabel(spec.ylabel or label_of(spec.y))
    axes.set_title(spec.title, fontsize=10)
    axes.grid(True, which="both", alpha=0.25)
    if axes.get_legend_handles_labels()[0]:
        axes.legend(fontsize=8, frameon=False)
    return figure


def _surface(spec: SurfaceFigure, table: pd.DataFrame):
    import matplotlib.pyplot as plt

    panels = [(panel, _select(table, panel.where)) for panel in spec.panels]
    panels = [(panel, rows) for panel, rows in panels if not rows.empty]
    figure, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.4),
                                layout="constrained", squeeze=False)
    low = min(rows[spec.z].min() for _, rows in panels)
    high = max(rows[spec.z].max() for _, rows in panels)
    levels = np.linspace(low, high, 21)
    for axis, (panel, rows) in zip(axes[0], panels):
        grid = rows.pivot_table(index=spec.y, columns=spec.x, values=spec.z)
        contour = axis.contourf(grid.columns, grid.index, grid.to_numpy(), levels=levels,
                                cmap="viridis")
        axis.contour(grid.columns, grid.index, grid.to_numpy(), levels=levels[::4],
                     colors="white", linewidths=0.5)
        axis.set_xscale(spec.xscale)
        axis.set_yscale(spec.yscale)
        axis.set_xlabel(label_of(spec.x))
        axis.set_ylabel(label_of(spec.y))
        axis.set_title(panel.label, fontsize=10)
    figure.colorbar(contour, ax=axes[0].tolist(), label=label_of(spec.z))
    figure.suptitle(spec.title, fontsize=10)
    return figure
