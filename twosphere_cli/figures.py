"""Figure specifications and styles, and the drawing of a spec from a run's table (no physics).

A recipe (:mod:`twosphere_cli.runs`) describes each figure as a :class:`LineFigure` or
:class:`SurfaceFigure` (the table's columns to plot, each curve's rows and line style);
:func:`draw` draws it from the table, which is written beside it as CSV.  Styles are
matplotlib style sheets (the shipped ``paper`` and ``talk``, or any ``.mplstyle`` file):
draw and save inside :func:`styled`.  Importing this module imports no matplotlib
(start-up time) and selects no backend.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import os
import pathlib
import re
import zlib
from typing import Optional

import numpy as np
import pandas as pd

from . import data
from .solvers import parse_status, trusted as trusted_status

__all__ = ["LINESTYLES", "LABELS", "Curve", "HLine", "Panel", "LineFigure", "SurfaceFigure",
           "draw", "close", "save", "styled", "style_names", "style_path", "style_file_problem",
           "DEFAULT_STYLE", "label_of", "MODEL_NAMES", "MODEL_COLORS", "MODEL_STYLES",
           "model_color", "NEUTRAL_COLOR", "SWIMMER_COLORS", "signed_log_thresholds",
           "signed_log_functions", "METHOD_NAMES", "CURVE_STYLES", "OURS", "symlog_threshold",
           "UNTRUSTED_LABEL"]

#: Line styles by name: keyword arguments of ``Axes.plot`` (dash lengths in units of the
#: line width, so they scale with the style's ``lines.linewidth``).
LINESTYLES = {
    "solid": {"linestyle": "-"},
    "long-dash": {"linestyle": (0, (7, 3))},
    "short-dash": {"linestyle": (0, (2.5, 2))},
    "dot-dash": {"linestyle": (0, (5, 2, 1, 2))},
    "dotted": {"linestyle": (0, (1, 1.6))},
    # open circles at every computed point (curves of ours; LineFigure.markevery thins them
    # and joins every point by a thin line instead)
    "circles": {"linestyle": "none", "marker": "o", "markerfacecolor": "none"},
    # filled squares at every point (data: the Navier-Stokes values)
    "points": {"linestyle": "none", "marker": "s"},
}
#: The style of the curves the paper does not have (labelled "(ours)").
OURS = "circles"

#: The figures' words and colours (data/figures.toml): axis labels in the paper's notation
#: (math text), each model's (name, colour, line style), the methods in the paper's words.
_WORDS = data.toml_document("figures.toml")
LABELS = _WORDS["labels"]
MODEL_NAMES = {model: name for model, (name, _, _) in _WORDS["models"].items()}
MODEL_COLORS = {model: color for model, (_, color, _) in _WORDS["models"].items()}
MODEL_STYLES = {model: style for model, (_, _, style) in _WORDS["models"].items()}
METHOD_NAMES = _WORDS["methods"]
OTHER_MODEL_COLORS = tuple(_WORDS["colors"]["other_models"])
NEUTRAL_COLOR = _WORDS["colors"]["neutral"]
SWIMMER_COLORS = tuple(_WORDS["colors"]["swimmers"])


def model_color(name: str) -> str:
    """The colour of a model in every figure: its own, or one chosen by its name."""
    if name in MODEL_COLORS:
        return MODEL_COLORS[name]
    return OTHER_MODEL_COLORS[zlib.crc32(str(name).encode()) % len(OTHER_MODEL_COLORS)]


#: The V(R) curves of Fig. 5: (style, label).
CURVE_STYLES = {
    "exact": ("solid", "exact"),
    "harmonics": (OURS, "harmonic balance (ours)"),
    "first-harmonic": ("short-dash", r"$V^{(1)}$, first harmonics"),
    "asymptotic": ("long-dash", "Eq. (6.1)"),
    "hubert": ("dot-dash", "Oseen-model analogue (Ref. 4)"),
}

#: The shipped style sheets, and the one used when none is chosen.
STYLE_DIRECTORY = pathlib.Path(__file__).with_name("styles")
DEFAULT_STYLE = "paper"


def label_of(key: str) -> str:
    return LABELS.get(key, key)


def _rc():
    """matplotlib's current settings (imported on first use: start-up time)."""
    import matplotlib

    return matplotlib.rcParams


# --------------------------------------------------------------------------- styles
def style_names() -> list[str]:
    """The shipped styles (``paper``, ``talk``)."""
    return sorted(path.stem for path in STYLE_DIRECTORY.glob("*.mplstyle"))


def style_path(style: Optional[str] = None) -> pathlib.Path:
    """The sheet of a shipped style's name, or ``style`` as a path to a readable, clean
    style file; ``ValueError`` for anything else."""
    style = style or DEFAULT_STYLE
    if style in style_names():
        return STYLE_DIRECTORY / f"{style}.mplstyle"
    path = pathlib.Path(style)
    if not (path.is_file() and os.access(path, os.R_OK)):
        raise ValueError(f"{style!r} is neither a shipped style ({', '.join(style_names())}) "
                         "nor a readable style file (.mplstyle)")
    problem = style_file_problem(path)
    if problem:
        raise ValueError(f"style file {style!r}: {problem}")
    return path


def style_file_problem(path) -> Optional[str]:
    """The first thing matplotlib would complain about in a style file, in one line (``None``
    if none): matplotlib only logs a bad line and draws on in a style nobody asked for."""
    import logging.handlers
    import warnings

    import matplotlib

    logger = logging.getLogger("matplotlib")
    heard = logging.handlers.BufferingHandler(capacity=math.inf)  # keeps every record
    heard.setLevel(logging.WARNING)
    level, propagate = logger.level, logger.propagate
    logger.addHandler(heard)
    logger.propagate = False  # not on stderr
    logger.setLevel(logging.WARNING)  # heard even where a script quieted matplotlib
    raised = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            matplotlib.rc_params_from_file(str(path), use_default_template=False)
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raised.append(str(error))
    finally:
        logger.removeHandler(heard)
        logger.propagate = propagate
        logger.setLevel(level)
    said = [record.getMessage() for record in heard.buffer] + raised + [
        str(warning.message) for warning in caught]
    if not said:
        return None
    return _without_content(said[0]) + (f" (and {len(said) - 1} more)" if len(said) > 1 else "")


def _without_content(message: str) -> str:
    """matplotlib's complaint without the file's lines (``/etc/shadow`` must not be echoed)."""
    import difflib

    text = message.strip()
    found = re.search(r"line (\d+)", text)
    where = f"line {found.group(1)}" if found else "a line"
    if text.startswith("Missing colon"):
        return f"Missing colon at {where} (a setting is 'key: value')"
    if text.startswith("Duplicate key"):
        return f"Duplicate key at {where}"
    if text.startswith("Bad key"):
        key = text.split()[2]
        close = difflib.get_close_matches(key, list(_rc()), n=1)
        # a dotted name is a key of a style file gone wrong; anything else is not echoed
        shown = f" {key}" if re.fullmatch(r"[a-z0-9_]+(\.[a-z0-9_]+)+", key) else ""
        return f"Bad key{shown} at {where}, not a matplotlib setting" + (
            f" (did you mean {close[0]!r}?)" if close else "")
    if text.startswith("Bad value"):
        key = re.search(r"\(['\"]\s*([^:'\"]+?)\s*:", text)
        reason = text.rsplit("): ", 1)[-1].splitlines()[0]
        known = key and key.group(1) in _rc()
        return f"Bad value at {where}" + (f" ({reason})" if known else "")
    return text.splitlines()[0]


#: The largest figure side written, in pixels (matplotlib's Agg refuses 2^16 and more; a
#: figure this size already takes 1.6 GB to draw).
MAX_FIGURE_PIXELS = 20000


def style_draw_problem(style: Optional[str] = None) -> Optional[str]:
    """Why matplotlib cannot draw and save a figure in ``style`` (``None`` if it can): a size
    or resolution out of range, or a trial figure failing (``text.usetex`` without LaTeX)."""
    import hashlib  # lazy: start-up time

    path = style_path(style)
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as error:  # removed or made unreadable since style_path looked
        return f"cannot be read ({error.strerror or error})"
    return _draw_problem(str(path), digest)


# keyed by the file's SHA-256 too (an edited file is checked again): every case of
# reproduce checks its style, and the trial costs about 0.3 s
@functools.lru_cache(maxsize=64)
def _draw_problem(path: str, digest: str) -> Optional[str]:
    import io

    import matplotlib.figure
    import matplotlib.style

    with matplotlib.style.context(["default", path]):
        rc = _rc()
        width, height = rc["figure.figsize"]
        dpi = rc["figure.dpi"]
        saved = dpi if rc["savefig.dpi"] == "figure" else rc["savefig.dpi"]
        if not (dpi > 0 and saved > 0):
            return f"figure.dpi and savefig.dpi must be > 0 (got {dpi:g}, {saved:g})"
        if not (width > 0 and height > 0):
            return f"figure.figsize must be > 0 (got {width:g}, {height:g})"
        side = max(width, height) * max(dpi, saved)
        if side > MAX_FIGURE_PIXELS:
            return (f"a figure of {width:g} x {height:g} in at {max(dpi, saved):g} dpi is "
                    f"{side:.3g} pixels a side, more than {MAX_FIGURE_PIXELS}")
        try:  # the few things only drawing finds; at 10 dpi, so the trial costs little
            figure = matplotlib.figure.Figure()
            axes = figure.add_subplot()
            axes.plot([1, 2], [1, 2], label="$x$")
            axes.set_title("title")
            axes.legend()
            figure.savefig(io.BytesIO(), format="png", dpi=10)
        except Exception as error:  # whatever matplotlib raises, in one line
            reason = (str(error).strip().splitlines() or [""])[0]
            return f"matplotlib cannot draw in it ({type(error).__name__}: {reason})"
    return None


#: Under every style (which may set them otherwise): SVG text as text, not paths.
BASE_STYLE = {"svg.fonttype": "none"}


@contextlib.contextmanager
def styled(style: Optional[str] = None):
    """Draw and save inside this: matplotlib's defaults, :data:`BASE_STYLE`, ``style``."""
    import matplotlib.style

    with matplotlib.style.context(["default", BASE_STYLE, str(style_path(style))]):
        yield


# --------------------------------------------------------------------------- specs
@dataclasses.dataclass(frozen=True)
class Curve:
    """The rows of the table whose columns equal ``where``: column ``y`` (default: the
    figure's) against the figure's ``x``."""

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
    """Curves of ``y`` against ``x``, written as ``NAME{suffix}.{format}``.

    ``annotation`` (what is held fixed) heads the legend at ``legend`` (a matplotlib ``loc``;
    ``"outside ..."``: outside the axes); ``ratio_to`` adds a lower panel of every curve over
    that one (headed by ``ratio_label``); ``markevery`` thins a curve of markers to every n-th
    point; ``xlim``, ``ylim``: ``(low, high)``, ``None``: fitted.
    """

    suffix: str
    x: str
    y: str
    curves: list
    title: str = ""
    hlines: list = dataclasses.field(default_factory=list)
    xscale: str = "linear"
    yscale: str = "linear"
    xlim: Optional[tuple] = None
    ylim: Optional[tuple] = None
    markevery: Optional[int] = None
    xlabel: Optional[str] = None
    ylabel: Optional[str] = None
    annotation: str = ""
    legend: str = "best"
    ratio_to: Optional[Curve] = None
    ratio_label: str = ""


@dataclasses.dataclass(frozen=True)
class SurfaceFigure:
    """``z`` over the ``(x, y)`` grid of each panel: labelled filled contours
    (``kind="contour"``) or a 3-D surface (``kind="surface3d"``)."""

    suffix: str
    x: str
    y: str
    z: str
    panels: list
    title: str = ""
    xscale: str = "log"
    yscale: str = "log"
    xlim: Optional[tuple] = None
    ylim: Optional[tuple] = None
    annotation: str = ""
    kind: str = "contour"


def _select(table: pd.DataFrame, where: dict) -> pd.DataFrame:
    rows = table
    for column, value in where.items():
        rows = rows[rows[column] == value]
    return rows


def _curve_data(table: pd.DataFrame, curve: Curve, x: str, y: str) -> Optional[pd.DataFrame]:
    """The curve's rows sorted by ``x`` as columns ``x``, ``"y"`` and ``"trusted"`` (no
    :data:`~twosphere_cli.solvers.UNTRUSTED` flag); ``None`` if none."""
    rows = _select(table, curve.where).sort_values(x)
    y = curve.y or y
    if rows.empty or y not in rows:
        return None
    rows = rows.drop_duplicates(x) if curve.y else rows
    trusted = np.ones(len(rows), dtype=bool)
    if "status" in rows:  # the integers of a computed table, or the names of a CSV read back
        trusted = trusted_status(parse_status(rows["status"].to_numpy(object)))
    return pd.DataFrame({x: rows[x].to_numpy(), "y": rows[y].to_numpy(dtype=float),
                         "trusted": trusted})


def draw(spec, table: pd.DataFrame):
    """The matplotlib ``Figure`` of ``spec`` drawn from ``table`` (inside :func:`styled`)."""
    if not isinstance(spec, SurfaceFigure):
        return _lines(spec, table)
    grids = []  # (panel, x, y, Z) of each panel with rows, Z[i, j] at y[i], x[j]
    for panel in spec.panels:
        rows = _select(table, panel.where)
        if not rows.empty:
            grid = rows.pivot_table(index=spec.y, columns=spec.x, values=spec.z)
            grids.append((panel, grid.columns.to_numpy(), grid.index.to_numpy(),
                          grid.to_numpy()))
    return (_surface3d if spec.kind == "surface3d" else _contours)(spec, grids)


def close(figure) -> None:
    """Release a drawn figure (pyplot keeps every figure open until closed)."""
    import matplotlib.pyplot as plt

    plt.close(figure)


# --------------------------------------------------------------------------- saving
#: What :func:`save` passes to ``savefig`` per format: no creation date in a PDF or SVG (the
#: same figure is the same file: ``reproduce --jobs`` writes what one job writes); PNG at
#: zlib level 3 (a third faster to encode than the default 6, files about 6 % larger).
SAVE_OPTIONS = {"png": {"pil_kwargs": {"compress_level": 3}},
                "pdf": {"metadata": {"CreationDate": None}},
                "svg": {"metadata": {"Date": None}}}
#: With neither rcParam set, ``set_layout_engine(None)`` leaves a figure without an engine
#: (``"none"`` would leave a placeholder that still makes ``savefig`` draw twice).
_NO_LAYOUT_ENGINE = {"figure.autolayout": False, "figure.constrained_layout.use": False}


def save(figure, path, fmt: str) -> None:
    """Write a drawn ``figure`` as ``fmt`` (``png``, ``pdf``, ``svg``), inside :func:`styled`.
    The layout engine runs once, at ``savefig.dpi``, and is then detached: matplotlib would
    lay the figure out again before every ``savefig``."""
    import matplotlib

    # a figure without a layout engine stays without one: savefig restores "none" as None,
    # which would mean the style's engine
    with matplotlib.rc_context(_NO_LAYOUT_ENGINE):
        engine = figure.get_layout_engine()
        if engine is not None:
            _plain_tick_labels(figure)
            dpi, shown = _rc()["savefig.dpi"], figure.dpi
            figure.dpi = shown if dpi == "figure" else dpi
            try:
                engine.execute(figure)
            finally:
                figure.dpi = shown
            figure.set_layout_engine(None)
        figure.savefig(path, format=fmt, **SAVE_OPTIONS.get(fmt, {}))


def _plain_tick_labels(figure) -> None:
    """Linear axes' default tick labels as plain text: matplotlib writes ``$\\mathdefault{0.5}$``,
    the same glyphs, whose math-text layout is about half the cost of laying out a figure."""
    from matplotlib.ticker import ScalarFormatter

    class PlainScalarFormatter(ScalarFormatter):
        def __call__(self, x, pos=None):
            label = super().__call__(x, pos)
            head, tail = "$\\mathdefault{", "}$"
            if label.startswith(head) and label.endswith(tail) and "$" not in label[1:-1]:
                return label[len(head):-len(tail)]
            return label

    for axes in figure.axes:
        for axis in (axes.xaxis, axes.yaxis):
            if type(axis.get_major_formatter()) is ScalarFormatter:
                axis.set_major_formatter(PlainScalarFormatter())


# --------------------------------------------------------------------------- axes
def _titles_shown() -> bool:
    """Whether the style shows titles (not with ``axes.titlecolor: none``: a caption does)."""
    from matplotlib.colors import to_rgba

    color = _rc()["axes.titlecolor"]
    return color == "auto" or to_rgba(color)[3] > 0


def _wide() -> bool:
    """Panels side by side (a slide or a screen) rather than stacked (a paper column)."""
    return _rc()["figure.figsize"][0] >= 5.0


def _small_font():
    return _rc()["legend.fontsize"]


def _flat(columns) -> np.ndarray:
    """The values of several columns (arrays of any shape) as one float array."""
    return np.concatenate([np.ravel(np.asarray(c, dtype=float)) for c in columns]
                          or [np.zeros(0)])


def log_ticks(low: float, high: float):
    """Round ticks of a log axis over ``[low, high]`` and their labels (``None``: keep
    matplotlib's): 1, 2, 5 per decade on a short axis, decades on a long one; plain numbers
    from 0.001 to 10^4, powers of ten beyond."""
    if not (0 < low < high) or not math.isfinite(high):
        return None
    decades = math.log10(high / low)
    subs = (1.0, 2.0, 5.0) if decades < 2.5 else (1.0,)
    values = [m * 10.0**e for e in range(math.floor(math.log10(low)) - 1,
                                         math.ceil(math.log10(high)) + 1) for m in subs]
    values = [v for v in values if low * (1 - 1e-9) <= v <= high * (1 + 1e-9)]
    if len(values) < 2:
        return None
    plain = all(1e-3 <= v < 1e4 for v in values)

    def label(value):
        if plain:
            return f"{value:g}"
        exponent = math.floor(math.log10(value) + 1e-9)
        mantissa = value / 10.0**exponent
        head = "" if abs(mantissa - 1) < 1e-9 else f"{mantissa:g}\\times"
        return f"${head}10^{{{exponent}}}$"

    return values, [label(v) for v in values]


def symlog_threshold(columns) -> float:
    """The linear range of a symlog axis: a power of ten at most 1 % of the largest ``|y|``
    and below all but 2 % of the non-zero ``|y|``, so curves bend only where they cross 0."""
    values = np.abs(_flat(columns))
    values = values[np.isfinite(values) & (values > 0)]
    if not values.size:
        return 1.0
    threshold = min(0.01 * values.max(), np.quantile(values, 0.02))
    return 10.0 ** math.floor(math.log10(threshold))


#: The linear band of a signed-log axis around zero, in decades of its log parts: a thin
#: band (matplotlib's symlog gives it two decades), so the decades hold the curves.
SIGNED_LOG_BAND = 0.3


def signed_log_thresholds(columns) -> tuple[float, float]:
    """``(positive, negative)``: each side's :func:`symlog_threshold` of its own values (a side
    with none takes the other's), so that neither side spends decades on values it lacks."""
    values = _flat(columns)
    values = values[np.isfinite(values)]
    above, below = values[values > 0], -values[values < 0]
    positive = symlog_threshold([above]) if above.size else None
    negative = symlog_threshold([below]) if below.size else None
    if positive is None and negative is None:
        return 1.0, 1.0
    return positive or negative, negative or positive


def signed_log_functions(positive: float, negative: float, band: float = SIGNED_LOG_BAND):
    """``(forward, inverse)`` of a signed-log axis: ``+-log10(|y|/threshold)`` beyond each
    side's threshold, linear in a band ``band`` decades wide between (continuous, increasing)."""
    half = band / 2

    def forward(y):
        y = np.asarray(y, dtype=float)
        threshold = np.where(y >= 0, positive, negative)
        with np.errstate(divide="ignore", invalid="ignore"):
            logged = np.sign(y) * (half + np.log10(np.abs(y) / threshold))
        return np.where(np.abs(y) >= threshold, logged, half * y / threshold)

    def inverse(t):
        t = np.asarray(t, dtype=float)
        threshold = np.where(t >= 0, positive, negative)
        with np.errstate(over="ignore", invalid="ignore"):
            logged = np.sign(t) * threshold * 10.0 ** (np.abs(t) - half)
        return np.where(np.abs(t) >= half, logged, t / half * threshold)

    return forward, inverse


def _signed_log_ticks(positive: float, negative: float, values: np.ndarray):
    """Major ticks ``0, +-10^k`` up to the extent of ``values`` (every second decade on a long
    side), their label function, and minor ticks; with values on both sides the thresholds
    are minor ticks (a label there would overlap the ``0``)."""
    above, below = max(values.max(initial=0.0), 0.0), max(-values.min(initial=0.0), 0.0)
    major, minor = [0.0], []
    for sign, low, largest in ((1, positive, above), (-1, negative, below)):
        if largest <= 0:
            continue
        first = round(math.log10(low))
        last = max(first, math.ceil(math.log10(max(largest, low))))
        step = 2 if last - first > 6 else 1
        for exponent in range(first, last + 1):
            crowded = exponent == first and above > 0 and below > 0
            if (exponent - first) % step == 0 and not crowded:
                major.append(sign * 10.0**exponent)
            minor += [sign * m * 10.0**exponent for m in range(1 if crowded else 2, 10)]

    def label(value, position=None):
        if value == 0:
            return "$0$"
        exponent = round(math.log10(abs(value)))
        return f"${'-' if value < 0 else ''}10^{{{exponent}}}$"

    return sorted(major), label, sorted(minor)


def _set_scale(axes, which: str, scale: str, values, limits=None, margin=0.0) -> None:
    """Set the ``x`` or ``y`` scale: ``linear``, ``log`` or ``symlog`` (a signed log fitted to
    ``values``; without ``limits``, their range with ``margin`` beyond each end on the axis as
    drawn, where matplotlib would pad the values)."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter

    setter = getattr(axes, f"set_{which}scale")
    if scale != "symlog":
        setter(scale)
        return
    positive, negative = signed_log_thresholds(values)
    forward, inverse = signed_log_functions(positive, negative)
    setter("function", functions=(forward, inverse))
    finite = _flat([*values, limits or ()])
    finite = finite[np.isfinite(finite)]
    if limits is None and finite.size:
        low, high = forward(np.array([finite.min(), finite.max()]))
        pad = margin * (high - low)
        getattr(axes, f"set_{which}lim")(*inverse(np.array([low - pad, high + pad])))
    major, label, minor = _signed_log_ticks(positive, negative, finite)
    axis = getattr(axes, f"{which}axis")
    axis.set_major_locator(FixedLocator(major))
    axis.set_major_formatter(FuncFormatter(label))
    axis.set_minor_locator(FixedLocator(minor))
    axis.set_minor_formatter(NullFormatter())


def _set_limits(axes, spec) -> None:
    """The limits the spec asks for (``None``: as fitted)."""
    if spec.xlim is not None:
        axes.set_xlim(*spec.xlim)
    if spec.ylim is not None:
        axes.set_ylim(*spec.ylim)


def _round_log_axes(panels) -> None:
    """Round ticks and plain labels on the panels' log axes (no labelled minor ticks)."""
    from matplotlib.ticker import NullFormatter

    for axes in panels:
        for axis in (axes.xaxis, axes.yaxis):
            ticks = log_ticks(*sorted(axis.get_view_interval())) if (
                axis.get_scale() == "log") else None
            if ticks is not None:
                axis.set_ticks(*ticks)
                axis.set_minor_formatter(NullFormatter())


# --------------------------------------------------------------------------- curves
#: How points that a solver or optimizer flags as not to be trusted are drawn: faint, lines
#: dotted, markers crossed (the CSV's ``status`` and ``note`` say why), with one legend entry.
UNTRUSTED_LABEL = "not trusted (note in the CSV)"
_UNTRUSTED_STYLE = {"alpha": 0.45}


def _plot_curve(axes, x, y, trusted, curve: Curve, markevery: Optional[int] = None) -> str:
    """Draw every point of a curve, the untrusted ones apart; a curve of markers thinned by
    ``markevery`` keeps a thin line through every point.  Returns how untrusted points were
    drawn (``"line"``, ``"markers"``, ``""``: none)."""
    x, y, trusted = np.asarray(x), np.asarray(y, dtype=float), np.asarray(trusted, dtype=bool)
    markers = LINESTYLES[curve.style].get("linestyle") == "none"
    thin = {}
    if markers and markevery and markevery > 1:
        thin = {"markevery": markevery, "linestyle": "-",
                "linewidth": 0.5 * _rc()["lines.linewidth"]}
    if not markers:  # a point with no neighbour on its line is no line: a dot shows it
        shown = trusted & np.isfinite(y)
        alone = shown & ~np.r_[False, shown[:-1]] & ~np.r_[shown[1:], False]
        if alone.any():
            axes.plot(x[alone], y[alone], color=curve.color, label=None, linestyle="none",
                      marker=".")
    axes.plot(x, np.where(trusted, y, np.nan), color=curve.color, label=curve.label,
              **{**LINESTYLES[curve.style], **thin})
    if trusted.all():
        return ""
    if markers:  # no line to break: the others crossed
        axes.plot(x, np.where(trusted, np.nan, y), color=curve.color, label=None,
                  **{"linestyle": "none", **thin, **_UNTRUSTED_STYLE, "marker": "x"})
        return "markers"
    # the untrusted stretches, joined to their trusted neighbours so the line is unbroken
    near = ~trusted | np.r_[~trusted[1:], False] | np.r_[False, ~trusted[:-1]]
    axes.plot(x, np.where(near, y, np.nan), color=curve.color, label=None,
              **{**_UNTRUSTED_STYLE, "linestyle": LINESTYLES["dotted"]["linestyle"]})
    return "line"


def _lines(spec: LineFigure, table: pd.DataFrame):
    import matplotlib.pyplot as plt

    width, height = _rc()["figure.figsize"]
    lower = None
    if spec.ratio_to is not None:
        height *= 1.4
        figure, (axes, lower) = plt.subplots(
            2, 1, sharex=True, figsize=(width, height), layout="constrained",
            gridspec_kw={"height_ratios": (3, 1.3)})
    else:
        figure, axes = plt.subplots(figsize=(width, height), layout="constrained")
    drawn = []
    untrusted = set()
    for curve in spec.curves:
        data = _curve_data(table, curve, spec.x, spec.y)
        if data is not None:
            untrusted.add(_plot_curve(axes, data[spec.x], data["y"], data["trusted"], curve,
                                      spec.markevery))
            drawn.append((curve, data))
    untrusted.discard("")
    if untrusted:  # one legend entry for every faint stretch (and crossed marker)
        axes.plot([], [], color="0.3", label=UNTRUSTED_LABEL, **_UNTRUSTED_STYLE,
                  linestyle=LINESTYLES["dotted"]["linestyle"] if "line" in untrusted else "none",
                  marker="x" if "markers" in untrusted else "none")
    for line in spec.hlines:
        axes.axhline(line.value, color="0.35" if line.label else "0.6",
                     linewidth=_rc()["lines.linewidth"] * (0.8 if line.label else 0.5),
                     label=line.label, **LINESTYLES[line.style])
    if spec.hlines:  # keep reference lines off the frame
        low, high = axes.get_ylim()
        values = [line.value for line in spec.hlines]
        span = max(high, *values) - min(low, *values)
        axes.set_ylim(min(low, min(values) - 0.05 * span), max(high, max(values) + 0.05 * span))
    _set_scale(axes, "x", spec.xscale, [d[spec.x] for _, d in drawn], spec.xlim,
               _rc()["axes.xmargin"])
    _set_scale(axes, "y", spec.yscale, [d["y"] for _, d in drawn]
               + [[line.value for line in spec.hlines]], spec.ylim, _rc()["axes.ymargin"])
    _set_limits(axes, spec)
    for text in _points_not_drawn(spec, drawn):  # said in the legend, never silently left out
        axes.plot([], [], linestyle="none", label=text)
    axes.set_ylabel(spec.ylabel or label_of(spec.y))
    if lower is not None:
        _ratios(lower, spec, table, drawn)
    (lower if lower is not None else axes).set_xlabel(spec.xlabel or label_of(spec.x))
    if spec.title and _titles_shown():
        axes.set_title(spec.title)
    if axes.get_legend_handles_labels()[0] or spec.annotation:
        if spec.legend.startswith("outside"):
            _outside_legend(figure, axes, spec, width, height)
        else:
            axes.legend(loc=spec.legend, title=spec.annotation or None, alignment="left")
    _round_log_axes(figure.axes)
    return figure


def _points_not_drawn(spec: LineFigure, drawn) -> list[str]:
    """Legend lines for the rows a curve cannot show: not finite, or <= 0 on a log axis."""
    missing = off_log = 0
    for _, data in drawn:
        x = data[spec.x].to_numpy(dtype=float)
        y = data["y"].to_numpy(dtype=float)
        missing += int(np.sum(~np.isfinite(y)))
        shown = np.isfinite(x) & np.isfinite(y)
        off_log += int(np.sum(shown & (((x <= 0) & (spec.xscale == "log"))
                                       | ((y <= 0) & (spec.yscale == "log")))))
    counted = ((missing, "not computed (note in the CSV)"),
               (off_log, "$\\leq 0$, not on the log axis (in the CSV)"))
    return [f"{count} point{'s' if count > 1 else ''} {what}" for count, what in counted if count]


def _outside_legend(figure, axes, spec: LineFigure, width: float, height: float) -> None:
    """The legend outside the axes, which keep their size: to their right on a wide figure
    (it stays landscape), else below in two columns if they fit, else one."""
    handles, labels = axes.get_legend_handles_labels()
    renderer = figure.canvas.get_renderer()
    wide = _wide()
    for columns in (1,) if wide else (2, 1):
        legend = figure.legend(handles, labels, loc="outside right upper" if wide else spec.legend,
                               ncols=columns, title=spec.annotation or None,
                               alignment="left" if wide else "center")
        box = legend.get_window_extent(renderer)
        if columns == 1 or box.width <= 0.98 * figure.bbox.width:
            break
        legend.remove()
    if wide:
        figure.set_size_inches(width + box.width / figure.dpi + 0.05, height)
    else:
        figure.set_size_inches(width, height + box.height / figure.dpi + 0.05)


def _ratios(lower, spec: LineFigure, table: pd.DataFrame, drawn) -> None:
    """The lower panel: each drawn curve over the reference curve, at equal ``x``."""
    reference = _curve_data(table, spec.ratio_to, spec.x, spec.y)
    if reference is None:
        return
    for curve, data in drawn:
        joined = data.merge(reference, on=spec.x, suffixes=("", "_reference"))
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = joined["y"] / joined["y_reference"]
        keep = np.isfinite(ratio).to_numpy()
        trusted = (joined["trusted"] & joined["trusted_reference"]).to_numpy()
        _plot_curve(lower, joined[spec.x][keep], ratio[keep], trusted[keep], curve,
                    spec.markevery)
    lower.set_ylabel("ratio")
    lower.margins(y=0.15)
    if spec.ratio_label:  # a legend of no lines: placed where no curve is
        lower.legend(handles=[], title=spec.ratio_label, loc="best")


# --------------------------------------------------------------------------- surfaces
def _header(figure, spec):
    """The title (where shown) and annotation above a surface figure's panels, or ``None``."""
    title = spec.title if spec.title and _titles_shown() else ""
    text = "\n".join(line for line in (title, spec.annotation) if line)
    if text:
        return figure.suptitle(text, fontsize=None if title else _small_font())
    return None


def _levels(low: float, high: float) -> np.ndarray:
    """Round contour levels covering ``[low, high]`` (0.750, 0.755, ..., not 0.75001)."""
    from matplotlib.ticker import MaxNLocator

    levels = MaxNLocator(nbins=9, steps=[1, 2, 2.5, 5, 10]).tick_values(low, high)
    inside = levels[(levels >= low) & (levels <= high)]
    below, above = levels[levels < low], levels[levels > high]
    return np.concatenate([below[-1:], inside, above[:1]])


def _decimals(levels: np.ndarray) -> str:
    """A format with as many decimals as the level spacing needs (0.750, 0.755, ...)."""
    step = float(np.min(np.diff(levels))) if len(levels) > 1 else 1.0
    digits = next((d for d in range(12) if abs(step * 10**d - round(step * 10**d)) < 1e-6),
                  12)
    return f"%.{digits}f"


def _label_points(axis, lines, labelled) -> list:
    """Where to label each contour line: nearest mid-height (alternately a little above and
    below), well inside the frame."""
    to_axes = axis.transData + axis.transAxes.inverted()
    points = []
    for level, path in zip(lines.levels, lines.get_paths()):
        if not np.isclose(labelled, level).any() or len(path.vertices) == 0:
            continue
        height = 0.42 if len(points) % 2 else 0.58
        inside = to_axes.transform(path.vertices)
        best = np.argmin(np.abs(inside[:, 1] - height) + 10 * (
            (inside[:, 0] < 0.05) | (inside[:, 0] > 0.95)))
        points.append(tuple(path.vertices[best]))
    return points


def _contours(spec: SurfaceFigure, grids):
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FormatStrFormatter

    count = max(len(grids), 1)
    width, height = _rc()["figure.figsize"]
    rows, columns = (1, count) if _wide() else (count, 1)
    size = (width * (1 + 0.75 * (count - 1)), height) if _wide() else (
        width, height * (0.2 + 0.8 * count))
    figure, axes = plt.subplots(rows, columns, figsize=size, layout="constrained",
                                squeeze=False, sharex=True, sharey=True)
    panels = axes.ravel()
    levels = _levels(min(np.nanmin(z) for *_, z in grids), max(np.nanmax(z) for *_, z in grids))
    filled = None
    for axis, (panel, x, y, z) in zip(panels, grids):
        _set_scale(axis, "x", spec.xscale, [x], spec.xlim)
        _set_scale(axis, "y", spec.yscale, [y], spec.ylim)
        filled = axis.contourf(x, y, z, levels=levels, cmap="viridis")
        lines = axis.contour(x, y, z, levels=levels, colors="black",
                             linewidths=0.45 * _rc()["lines.linewidth"])
        labelled = levels[1::2]
        labels = axis.clabel(lines, labelled, inline=True, fmt=_decimals(levels),
                             fontsize=_small_font(), manual=_label_points(axis, lines, labelled))
        for text in labels:
            text.set_bbox({"facecolor": "white", "alpha": 0.7, "edgecolor": "none", "pad": 0.3})
        # the panel's label on a white box (readable over contours)
        axis.text(0.03, 0.96, panel.label, transform=axis.transAxes, ha="left", va="top",
                  fontsize=_small_font(), bbox={"facecolor": "white", "alpha": 0.8,
                                                "edgecolor": "none", "pad": 1.5})
    for axis in panels:
        _set_limits(axis, spec)
    for axis in axes[-1, :]:
        axis.set_xlabel(label_of(spec.x))
    for axis in axes[:, 0]:
        axis.set_ylabel(label_of(spec.y))
    if filled is not None:
        colorbar = figure.colorbar(filled, ax=panels.tolist(), ticks=levels)
        # upright, as the symbol of a 3-D axis: mathtext draws an accent (the hat of
        # D_hat) in the wrong place on rotated text
        colorbar.set_label(label_of(spec.z), rotation=0, va="center", ha="left")
        colorbar.ax.yaxis.set_major_formatter(FormatStrFormatter(_decimals(levels)))
        colorbar.ax.minorticks_off()
    _header(figure, spec)
    _round_log_axes(panels)
    return figure


def _surface_axis(axis, values: np.ndarray, scale: str, limits=None):
    """A 3-D axis's coordinates (it has no scales): log10 on a log axis, the signed log on a
    symlog one, with round ticks labelled by the values; and ``limits`` in them."""
    if scale == "log":
        ticks = log_ticks(float(values.min()), float(values.max()))
        if ticks is not None:
            axis.set_ticks(np.log10(ticks[0]), ticks[1])
        return np.log10(values), None if limits is None else np.log10(limits)
    if scale == "symlog":
        positive, negative = signed_log_thresholds([values])
        forward, _ = signed_log_functions(positive, negative)
        major, label, _ = _signed_log_ticks(positive, negative, values)
        shown = [v for v in major if values.min() <= v <= values.max()]
        axis.set_ticks(forward(np.array(shown)), [label(v) for v in shown])
        return forward(values), None if limits is None else forward(np.asarray(limits))
    return values, limits


def _surface3d(spec: SurfaceFigure, grids):
    import matplotlib.pyplot as plt
    from matplotlib.font_manager import FontProperties
    from matplotlib.ticker import MaxNLocator

    count = max(len(grids), 1)
    width = _rc()["figure.figsize"][0]
    wide = _wide()
    side = 0.85 * width if wide else width  # a square panel: 3-D axes need the room
    # placed by _fit_3d: constrained layout leaves a 3-D axes' labels off its box
    figure = plt.figure(figsize=(side * count, side) if wide else (side, side * count),
                        layout="none")
    placed = []
    for index, (panel, x, y, z) in enumerate(grids):
        axis = figure.add_subplot(1 if wide else count, count if wide else 1, index + 1,
                                  projection="3d")
        X, xlim = _surface_axis(axis.xaxis, x, spec.xscale, spec.xlim)
        Y, ylim = _surface_axis(axis.yaxis, y, spec.yscale, spec.ylim)
        X, Y = np.meshgrid(X, Y)
        stride = max(1, round(max(z.shape) / 24))  # a mesh of about 24 lines a side
        axis.plot_surface(X, Y, z, cmap="viridis", rcount=z.shape[0], ccount=z.shape[1],
                          linewidth=0, antialiased=True)
        axis.plot_wireframe(X, Y, z, rstride=stride, cstride=stride, color="black",
                            linewidth=0.2 * _rc()["lines.linewidth"], alpha=0.5)
        if xlim is not None:
            axis.set_xlim(*xlim)
        if ylim is not None:
            axis.set_ylim(*ylim)
        axis.view_init(elev=28, azim=-135)
        axis.minorticks_off()
        pad = 0.6 * FontProperties(size=_rc()["axes.labelsize"]).get_size()
        axis.set_xlabel(label_of(spec.x), labelpad=pad)
        axis.set_ylabel(label_of(spec.y), labelpad=pad)
        axis.zaxis.set_rotate_label(False)  # an upright symbol
        axis.set_zlabel(label_of(spec.z), rotation=0, labelpad=2.2 * pad)
        axis.zaxis.set_major_locator(MaxNLocator(5))
        axis.tick_params(axis="z", pad=pad)  # the numbers clear of the axis line
        placed.append((axis, panel.label))
    _fit_3d(figure, placed, wide, _header(figure, spec))
    return figure


def _fit_3d(figure, placed, wide: bool, header=None, margin: float = 0.012) -> None:
    """Place each 3-D axes so that what it draws fills its share of the figure below the
    header, its label at the top left.  Its drawn extent is known only once drawn and its
    text does not scale with it: three rounds converge."""
    if not placed:
        return
    renderer = figure.canvas.get_renderer()
    to_figure = figure.transFigure.inverted()
    top = 1.0 - margin
    if header is not None:  # below the header
        top = header.get_window_extent(renderer).transformed(to_figure).y0 - margin
    count = len(placed)
    for index, (axis, label) in enumerate(placed):
        if wide:
            cell = (index / count, 0.0, (index + 1) / count, top)
        else:
            cell = (0.0, top * (count - 1 - index) / count, 1.0, top * (count - index) / count)
        text = figure.text(cell[0] + margin, cell[3] - margin, label, ha="left", va="top",
                           fontsize=_small_font())
        room = text.get_window_extent(renderer).transformed(to_figure).height + margin
        x0, y0, x1, y1 = cell[0] + margin, cell[1] + margin, cell[2] - margin, cell[3] - room
        for _ in range(3):
            drawn = axis.get_tightbbox(renderer).transformed(to_figure)
            box = axis.get_position()
            scale = min((x1 - x0) / drawn.width, (y1 - y0) / drawn.height)
            left = x0 + ((x1 - x0) - drawn.width * scale) / 2 - (drawn.x0 - box.x0) * scale
            bottom = y0 + ((y1 - y0) - drawn.height * scale) / 2 - (drawn.y0 - box.y0) * scale
            axis.set_position([left, bottom, box.width * scale, box.height * scale])
        drawn = axis.get_tightbbox(renderer).transformed(to_figure)
        text.set_x(max(drawn.x0, margin))  # the label over the top left of what it draws
