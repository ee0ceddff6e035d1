"""One recipe per command: a resolved :class:`~twosphere_cli.cases.Case` in, a
:class:`RunResult` (a table, figure specifications, extra files) out.

No click, no files, no drawing: :func:`run` is what ``twosphere COMMAND`` computes, callable
from Python (``runs.run(cases.resolve("sweep-R", "cases/fig05.toml"))``); the CLI and
``twosphere reproduce`` write the result with :func:`twosphere_cli.output.write_result`.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Optional

import numpy as np
import pandas as pd

from .cases import FLAG_NAMES, GROUP_KEYS, LAWS, Case, CaseError, figure_quantities
from .data import column_docs
from .studies import asymptotics, navier_stokes, power, relaxation, tables
from .figures import (CURVE_STYLES, METHOD_NAMES, MODEL_NAMES, MODEL_STYLES, NEUTRAL_COLOR,
                      OURS, SWIMMER_COLORS, model_color, Curve, HLine, LineFigure, Panel,
                      SurfaceFigure, label_of)

__all__ = ["RunResult", "Recipe", "RECIPES", "run"]

#: ``evaluate(model=, method=, method_options=, **points) -> dict of arrays``: how a velocity
#: table is evaluated (default: one call per model and method; the CLI passes a chunked,
#: optionally parallel evaluator, :func:`twosphere_cli.chunks.evaluate`).
Evaluator = Callable[..., dict]


@dataclasses.dataclass
class RunResult:
    """What a command produced: ``table`` (written as ``NAME.csv``), the figure specs drawn
    from it, ``files`` (a file suffix such as ``".md"`` to its text), ``stdout`` (if not the
    table) and ``messages`` for stderr (e.g. why no figure was drawn)."""

    table: pd.DataFrame
    figures: list = dataclasses.field(default_factory=list)
    files: dict = dataclasses.field(default_factory=dict)
    stdout: Optional[pd.DataFrame] = None
    messages: list = dataclasses.field(default_factory=list)


@dataclasses.dataclass(frozen=True)
class Recipe:
    """How one command computes: ``table(case, evaluate)`` the computation, ``present(case,
    table)`` its :class:`RunResult` (no physics), ``parallel(case)`` whether the table goes
    through the chunked (``--jobs``/``--scheduler``) evaluator."""

    table: Callable[[Case, Optional[Evaluator]], pd.DataFrame]
    present: Callable[[Case, pd.DataFrame], RunResult]
    parallel: Callable[[Case], bool] = lambda case: False
    #: ``table`` takes ``progress=`` (a long search that says how far it is).
    reports_progress: bool = False


def run(case: Case, *, evaluate: Optional[Evaluator] = None,
        cache: Optional[dict] = None, progress=None) -> RunResult:
    """Compute ``case`` (from :func:`twosphere_cli.cases.resolve`) by its command's recipe.

    ``evaluate`` evaluates velocity tables where :attr:`Recipe.parallel`; ``cache``
    holds tables by :meth:`Case.study_key`, so that a case computing what an earlier one did
    reuses its table (``twosphere reproduce`` passes one for all of its cases);
    ``progress(label, fraction)`` hears how far a long search (optimize-xi) is.
    """
    recipe = RECIPES[case.command]
    check_figure(case)  # before the computation: a bad axis is bad input
    heard = {"progress": progress} if recipe.reports_progress and progress is not None else {}
    if cache is None:
        return recipe.present(case, recipe.table(case, evaluate, **heard))
    key = case.study_key()
    if key not in cache:
        cache[key] = recipe.table(case, evaluate, **heard)
    return recipe.present(case, cache[key].copy())


# ----------------------------------------------------------------------------- helpers
def _no_figure(case: Case, table: pd.DataFrame, why: str) -> RunResult:
    """The table alone, and why no figure is drawn (for stderr, if one was asked for)."""
    said = [f"no figure: {why}; the CSV has the table"] if case.output.figure else []
    return RunResult(table, messages=said)


#: The axis scales of each command's (and mode's) figures, ``(x, y)``, where the case does
#: not set them (``figure.xscale``, ``figure.yscale``); linear otherwise.
FIGURE_SCALES = {("sweep-R", "over-R"): ("log", "linear"), ("power", "grid"): ("log", "log"),
                 ("relaxation", "relaxation"): ("log", "linear"),
                 ("navier-stokes", "comparison"): ("log", "symlog"),
                 ("navier-stokes", "solve"): ("log", "symlog")}


def _scales(case: Case, defaults=None) -> tuple[str, str]:
    x, y = defaults or FIGURE_SCALES.get((case.command, case.mode), ("linear", "linear"))
    return case.figure.xscale or x, case.figure.yscale or y


def _axes(case: Case, markers: bool = True, defaults=None) -> dict:
    """Scales (the case's, else ``defaults``, else the command's), limits and (``markers``)
    the thinning of markers of the case's figures."""
    xscale, yscale = _scales(case, defaults)
    axes = {"xscale": xscale, "yscale": yscale, "xlim": case.figure.xlim,
            "ylim": case.figure.ylim}
    return {**axes, "markevery": case.figure.markevery} if markers else axes


def check_figure(case: Case) -> None:
    """Refuse axis limits its axis cannot show (raises :class:`CaseError`): on a log axis
    (the case's or the command's default) both limits must be > 0."""
    if not case.output.figure:
        return
    for axis, scale in zip("xy", _scales(case)):
        limits = getattr(case.figure, f"{axis}lim")
        if limits is not None and scale == "log" and min(limits) <= 0:
            flag = FLAG_NAMES[("figure", f"{axis}lim")]
            raise CaseError(f"{flag} (figure.{axis}lim) = {limits[0]:g},{limits[1]:g}: the "
                            f"{axis} axis is log here, its limits must be > 0 (or set "
                            f"{FLAG_NAMES[('figure', f'{axis}scale')]} linear or symlog)")


#: Data spanning at least this ratio (all positive) are drawn on a log axis (in units).
DECADES = 100.0


def _unit_axes(case: Case, table: pd.DataFrame, x: str, y: str) -> dict:
    """:func:`_axes`; in units also the dimensional columns' labels, and a log scale where
    the data are positive and span :data:`DECADES` (unless the case sets the scale)."""
    if case.units is None:
        return _axes(case)
    scales = []
    for column in (x, y):
        values = pd.to_numeric(table[column], errors="coerce").to_numpy(dtype=float)
        values = values[np.isfinite(values)]
        spans = values.size > 1 and values.min() > 0 and values.max() >= DECADES * values.min()
        scales.append("log" if spans else "linear")
    return dict(_axes(case, defaults=scales), xlabel=_unit_label(x), ylabel=_unit_label(y))


def _unit_label(column: str):
    """The axis label of a dimensional column (data/columns.toml), else None."""
    return column_docs().get(column, {}).get("label")


def _line(case: Case, table: pd.DataFrame, x: str, y: str, title: str, suffix: str = "",
          **fields) -> LineFigure:
    """A :class:`LineFigure` of ``y`` against ``x``: the case's title (else ``title``) and
    the axes of :func:`_unit_axes`, unless ``fields`` set them."""
    return LineFigure(suffix=suffix, x=x, y=y, title=case.title or title,
                      **{**_unit_axes(case, table, x, y), **fields})


def _in_units(case: Case, column: str) -> str:
    """The column drawn for ``column``: its dimensional one for a swimmer in units."""
    return tables.UNIT_COLUMNS.get(column, column) if case.units is not None else column


def _quantities(case: Case) -> list[tuple[str, str]]:
    """``(file suffix, quantity)`` of each figure: the case's ``figure.quantity``, else the
    mode's (:func:`cases.figure_quantities`)."""
    if case.figure.quantity:
        return [("", case.figure.quantity)]
    drawn, _ = figure_quantities(case.command, case.mode, case.document)
    return [(f"-{quantity}", quantity) for quantity in drawn]


def _against(y: str, x: str) -> str:
    """The default title of a figure of ``y`` against ``x``."""
    return f"{label_of(y)} against {label_of(x)}"


#: The methods of the paper's model curves; the others' curves are ours.
PAPER_METHODS = ("first-harmonic", "small-amplitude")


def _model_curve(model: str, where: dict, label: Optional[str] = None,
                 style: Optional[str] = None) -> Curve:
    """A curve of ``model`` in its colour, with its name and line style unless given."""
    return Curve(where=where, label=MODEL_NAMES.get(model, model) if label is None else label,
                 style=style or MODEL_STYLES.get(model, "solid"), color=model_color(model))


def _model_curves(models, methods, name_model: bool = True) -> list[Curve]:
    """One curve per method and model, the methods not the paper's in open circles; the
    legend names the method where there are several, the model unless ``name_model`` is
    False (else the annotation names them)."""
    return [_model_curve(model, {"model": model, "method": method},
                         _label(model, method, name_model, len(methods) > 1 or not name_model),
                         None if method in PAPER_METHODS else OURS)
            for method in methods for model in models]


def _label(model: str, method: str, name_model: bool = True, name_method: bool = True) -> str:
    """The legend of a model's curve by a method: the names asked for, "(ours)" for a
    method not the paper's."""
    names = [MODEL_NAMES.get(model, model)] if name_model else []
    if name_method:
        names.append(METHOD_NAMES.get(method, method))
    return ", ".join(names) + ("" if method in PAPER_METHODS else " (ours)")


#: The groups in the paper's symbols (annotations).
SYMBOLS = {"xi": r"\xi", "delta": r"\delta", "eps": r"\varepsilon", "R": "R",
           "sigma_a": r"\sigma_a", "sigma_b": r"\sigma_b"}


def _equalities(pairs) -> str:
    """``[(symbol, value)]`` as one math text ``$\\xi = 0.5,\\ \\delta = 3.5$``."""
    return "$" + r",\ ".join(f"{symbol} = {value:g}" for symbol, value in pairs) + "$" if (
        pairs) else ""


def _held(values, keys) -> str:
    """The :func:`_equalities` of the single-valued groups among ``keys`` in ``values`` (a
    case's values or a table's row); ``sigma_a = sigma_b`` once if equal."""
    found = {k: float(values[k]) for k in keys
             if values.get(k) is not None and np.ndim(values[k]) == 0}
    symbols = dict(SYMBOLS)
    if "sigma_b" in found and found.get("sigma_a") == found["sigma_b"]:
        del found["sigma_b"]
        symbols["sigma_a"] = r"\sigma_a = \sigma_b"
    return _equalities([(symbols[k], v) for k, v in found.items()])


def _floats(case: Case, keys) -> dict:
    """The case's values of ``keys`` (each a single number) as floats."""
    return {k: float(case.values[k]) for k in keys}


def _annotation(case: Case, *parts: str) -> str:
    """The legend's heading: the non-empty ``parts``, the case's ``figure.annotation``."""
    first = ", ".join(part for part in parts if part)
    return "\n".join(line for line in (first, case.figure.annotation or "") if line)


def _sole(names, words: dict) -> str:
    """The name (in ``words``) of the only one of ``names``, for an annotation; ``""``."""
    return words.get(names[0], names[0]) if len(names) == 1 else ""


# ----------------------------------------------------------------------------- velocity
def _solver(case: Case) -> dict:
    return dict(models=case.models, methods=case.methods or None, harmonics=case.harmonics)


def velocity_table(case: Case, evaluate=None) -> pd.DataFrame:
    """``V`` at every point of the grid, for each model and method."""
    return tables.in_units(tables.velocity(case.values, **_solver(case),
                                           skip_invalid=case.skip_invalid, evaluate=evaluate),
                           case.units)


# ----------------------------------------------------------------------------- sweep-R
def sweep_table(case: Case, evaluate=None) -> pd.DataFrame:
    """``V(R)`` (over R) or the peak ``R_x, V_x`` at every value of another group."""
    settings = case.settings
    return tables.in_units(tables.sweep(
        case.values, over=settings.get("over", "R"), curves=settings.get("curves"),
        find=settings.get("find") or "peak", **_solver(case), skip_invalid=case.skip_invalid,
        evaluate=evaluate), case.units)


def sweep_result(case: Case, table: pd.DataFrame) -> RunResult:
    if case.mode == "over-R":
        return _v_of_R_result(case, table)
    over = case.settings["over"]
    x = "sigma_a" if over == "sigma" else over
    drawn_x = _in_units(case, x)  # f for eps in units
    fixed = [k for k in ("xi", "delta", "eps", "sigma_a", "sigma_b")
             if k != x and not (over == "sigma" and k == "sigma_b")]
    reversal = case.settings.get("find") == "reversal"
    one_model = reversal and len(case.model_names) == 1  # its name in the annotation
    annotation = _annotation(case, _sole(case.model_names, MODEL_NAMES) if one_model else "",
                             _sole(case.methods, METHOD_NAMES), _held(case.values, fixed))
    figures = []
    for suffix, quantity in _quantities(case):
        curves = _model_curves(case.model_names, case.methods, name_model=not one_model)
        # the V_x curves differ by a few per cent: a lower panel shows their ratios
        reference = curves[0] if quantity in ("V_x", "mean_speed_x") and len(curves) > 1 \
            else None
        figures.append(_line(
            case, table, drawn_x, quantity, _against(quantity, x), suffix, curves=curves,
            annotation=annotation, ratio_to=reference,
            ratio_label=f"ratio to {reference.label}" if reference else ""))
    return RunResult(table, figures)


#: V(R) of at most this many swimmers is drawn (one colour each), the CSV has them all.
MOST_SWIMMERS_DRAWN = 8


def _v_of_R_result(case: Case, table: pd.DataFrame) -> RunResult:
    """Fig. 5's V(R): the methods and laws of ``sweep.curves`` in the caption's line styles;
    several swimmers (lists of groups) each in a colour of their own."""
    swimmers = table.drop_duplicates(list(GROUP_KEYS))[list(GROUP_KEYS)]
    if len(swimmers) > MOST_SWIMMERS_DRAWN:
        return _no_figure(case, table, f"V(R) of {len(swimmers)} swimmers (at most "
                                       f"{MOST_SWIMMERS_DRAWN} are drawn)")
    varying = [k for k in GROUP_KEYS if swimmers[k].nunique() > 1]
    several_models = len(case.model_names) > 1
    curves = []
    for index, (_, swimmer) in enumerate(swimmers.iterrows()):
        where = {k: swimmer[k] for k in varying}
        named = _equalities([(SYMBOLS[k], float(swimmer[k])) for k in varying])
        for curve in case.settings.get("curves") or case.methods:
            style, label = CURVE_STYLES[curve]
            for model in ([None] if curve in LAWS else case.model_names):
                text = ", ".join(part for part in (
                    label, MODEL_NAMES.get(model, model) if model and several_models else "",
                    named) if part)
                # a colour per swimmer, else the model's (a law is of no model)
                color = (SWIMMER_COLORS[index] if varying else
                         NEUTRAL_COLOR if model is None else model_color(model))
                selection = {**where, "method": curve, **({"model": model} if model else {})}
                curves.append(Curve(where=selection, label=text, style=style, color=color))
    held = [k for k in ("xi", "delta", "eps", "sigma_a", "sigma_b") if k not in varying]
    annotation = _annotation(case, _sole(case.model_names, MODEL_NAMES),
                             _held(swimmers.iloc[0], held))
    # in units: the mean speed against the frequency swept (against R where eta is swept)
    x, y = ("R", "V") if case.units is None else (
        "omega" if table["omega"].nunique() > 1 else "R", "mean_speed")
    # V(R) peaks mid-range and fills the top of the axes: the legend goes below them
    return RunResult(table, [_line(case, table, x, y, r"$V(R)$", curves=curves,
                                   annotation=annotation, legend="outside lower center")])


# ----------------------------------------------------------------------------- optimize-xi
def optimize_table(case: Case, evaluate=None, progress=None) -> pd.DataFrame:
    """The optimum ``xi_x`` (and ``R_xx``, ``V_xx``) at each ``delta``."""
    values = case.values
    swimmer = dict(sigma_a=float(values["sigma_a"]), sigma_b=float(values["sigma_b"]),
                   eps=values.get("eps"), stroke=case.document["swimmer"].get("stroke"))
    if values.get("R") is not None:  # in units at a given frequency: R held, xi optimized
        table = tables.optimize_at_R(values["delta"], values["R"], **swimmer, **_solver(case))
    else:
        table = tables.optimize(values["delta"], **swimmer,
                                small_amplitude=case.mode == "small-amplitude",
                                exact_delta=case.settings.get("exact_delta"), progress=progress,
                                **_solver(case))
    return tables.in_units(table, case.units)


#: The stroke rules of ``swimmer.stroke`` in the paper's symbols (annotations).
STROKE_RULES = {"d-2a": "$f = d - 2a$", "d-a-b": "$f = d - a - b$"}


def optimize_result(case: Case, table: pd.DataFrame) -> RunResult:
    # in units against d, or at given frequencies (one d) against the frequency
    at_frequencies = "omega" in table and table["omega"].nunique() > 1
    if at_frequencies and table["delta"].nunique() > 1:
        return _no_figure(case, table, "a grid of d and omega (a range of one of them draws "
                                       "the optimum)")
    x = "omega" if at_frequencies else "delta" if case.units is None else "d"
    if table[x].nunique() < 2:
        return _no_figure(case, table, "one value of delta (a range of delta draws the "
                                       "optimum against it)")
    small = case.mode == "small-amplitude"
    methods = ["small-amplitude"] if small else list(case.methods)
    # the amplitude where one is held, else the stroke rule
    rule = "" if small else (_held(case.values, ("eps",)) or STROKE_RULES.get(
        case.document["swimmer"].get("stroke"), ""))
    annotation = _annotation(case, _sole(methods, METHOD_NAMES), rule,
                             _held(case.values, ("sigma_a", "sigma_b")))
    figures = []
    for suffix, quantity in _quantities(case):
        curves = _model_curves(case.model_names, methods)
        hlines = []
        if small and quantity == "xi_x":
            hlines = [HLine(asymptotics.optimal_asymptotic_ratio(), r"$\xi_{asx} = 0.549$",
                            "short-dash")]
        if quantity == "V_2xx_per_eps2" and "V_asxx_per_eps2" in table:
            # the caption compares with this function; the paper does not draw it
            curves.append(Curve(where={}, y="V_asxx_per_eps2",  # of no model
                                label=r"$V_{asxx}/\varepsilon^2 = 0.05647/\delta^2$ (ours)",
                                style="short-dash", color=NEUTRAL_COLOR))
        figures.append(_line(case, table, x, quantity, _against(quantity, x), suffix,
                             curves=curves, hlines=hlines, annotation=annotation))
    return RunResult(table, figures)


# ----------------------------------------------------------------------------- expand
EXPAND_GROUPS = ("xi", "delta", "R", "sigma_a", "sigma_b")


def expand_table(case: Case, evaluate=None) -> pd.DataFrame:
    """Sec. V: ``V^(1)(eps)``, its expansion and the exact ``V``; ``v2, v4`` on stdout."""
    return tables.in_units(tables.expand(**_floats(case, EXPAND_GROUPS), eps=case.values["eps"],
                                         model=case.models[0]), case.units)


def expand_result(case: Case, table: pd.DataFrame) -> RunResult:
    model = case.model_names[0]
    summary = table.iloc[0]
    stdout = tables.in_units(pd.DataFrame([{**_floats(case, EXPAND_GROUPS), "model": model,
                                            "v2": float(summary.v2),
                                            "v4": float(summary.v4)}]), case.units)
    color = model_color(model)  # every curve is of the one model
    exact = Curve(where={}, label=r"$V^{(1)}$", style="solid", color=color)
    curves = [exact,
              Curve(where={}, y=_in_units(case, "V1_expanded"), style="long-dash", color=color,
                    label=r"coefficients expanded in $\varepsilon$ (Sec. V)"),
              # the caption: indistinguishable from the dashed curve; the paper does not draw it
              Curve(where={}, y=_in_units(case, "V_eps4"), style=OURS, color=color,
                    label=r"$v_2\varepsilon^2 + v_4\varepsilon^4$, Eq. (5.1) (ours)")]
    x, y = _in_units(case, "eps"), _in_units(case, "V1")  # f, mean_speed1 in units
    figure = _line(case, table, x, y, "amplitude expansion (Sec. V)", curves=curves,
                   annotation=_annotation(case, _sole(case.model_names, MODEL_NAMES),
                                          _held(case.values, EXPAND_GROUPS)),
                   ratio_to=exact, ratio_label=r"ratio to $V^{(1)}$",
                   ylabel=r"$V$" if case.units is None else _unit_label(y))
    return RunResult(table, [figure], stdout=stdout)


# ----------------------------------------------------------------------------- power
def power_table(case: Case, evaluate=None) -> pd.DataFrame:
    """Sec. VIII: ``V``, ``D_hat``, ``L`` over ``(R_a, S_a)``, or Table I."""
    if case.mode == "table1":
        return tables.power(table1=True)
    settings = case.settings
    return tables.in_units(tables.power(R_a=settings["R_a"], S_a=settings["S_a"],
                                        grid=settings["grid"],
                                        **_floats(case, ("xi", "delta", "eps")), **_solver(case)),
                           case.units)


#: The surface figures' names of their quantities (titles).
POWER_WORDS = {"D_hat": "dissipation", "V": "velocity", "L": "efficiency"}


def power_result(case: Case, table: pd.DataFrame) -> RunResult:
    if case.mode == "table1":
        return RunResult(table, files={".md": power.table1_markdown(table)})
    if case.units is not None:
        return _power_in_units(case, table)
    if not case.settings["grid"]:
        return _no_figure(case, table, "pairs of (R_a, S_a) (the surface needs --grid)")
    if table["R_a"].nunique() < 2 or table["S_a"].nunique() < 2:
        return _no_figure(case, table, "one value of R_a or S_a (the surface needs a range "
                                       "of each)")
    panels = [Panel(where={"model": model, "method": method},
                    label=_label(model, method, name_model=len(case.model_names) > 1))
              for model in case.model_names for method in case.methods]
    (_, quantity), = _quantities(case)
    title = case.title or f"{POWER_WORDS[quantity]} {label_of(quantity)}$(R_a, S_a)$"
    options = dict(x="R_a", y="S_a", z=quantity, title=title, annotation=_annotation(
        case, _sole(case.model_names, MODEL_NAMES), _held(case.values, ("xi", "delta", "eps")),
        r"$\rho_a = \rho_b$"), **_axes(case, markers=False))
    # labelled contour maps of every panel, and the paper's 3-D surface of the first
    figures = [SurfaceFigure(suffix="", panels=panels, **options),
               SurfaceFigure(suffix="-surface", panels=panels[:1], kind="surface3d", **options)]
    return RunResult(table, figures)


def _power_in_units(case: Case, table: pd.DataFrame) -> RunResult:
    """``power`` in units: the quantity's dimensional column (P, mean_speed, L) against the
    frequency (against R_a where eta is a list), a curve per sphere density ``rho_a``."""
    x = "omega" if table["omega"].nunique() > 1 else "R_a"
    if table[x].nunique() < 2:
        return _no_figure(case, table, "one frequency and viscosity (a range of either "
                                       "draws it)")
    (_, quantity), = _quantities(case)
    y = _in_units(case, quantity)
    curves = _model_curves(case.model_names, case.methods,
                           name_model=len(case.model_names) > 1)
    densities = table["rho_a"].unique()
    held = ("xi", "delta", "eps") + (("sigma_a",) if len(densities) == 1 else ())
    if len(densities) > 1:  # a colour per density, the method's line style
        curves = [dataclasses.replace(
            curve, where={**curve.where, "rho_a": rho_a}, color=SWIMMER_COLORS[
                index % len(SWIMMER_COLORS)], label=", ".join(filter(None, (
                    curve.label, rf"$\rho_a = {rho_a:g}$"))))
            for index, rho_a in enumerate(densities) for curve in curves]
    annotation = _annotation(case, _sole(case.model_names, MODEL_NAMES),
                             _held(case.values, held), r"$\rho_a = \rho_b$")
    return RunResult(table, [_line(case, table, x, y, _against(quantity, x), curves=curves,
                                   annotation=annotation)])


# ----------------------------------------------------------------------------- relaxation
def relaxation_table(case: Case, evaluate=None) -> pd.DataFrame:
    """Fig. 1: ``chi''(omega)`` of one and of two relaxation poles (Eqs. 4.12, 4.13 as
    printed; see docs/errata.md)."""
    settings = dict(case.settings)
    omega = settings.pop("omega")
    return relaxation.relaxation_table(omega, **{k: float(v) for k, v in settings.items()})


#: The relaxation parameters in the paper's symbols (annotations).
RELAXATION_SYMBOLS = {"chi0": r"\chi_0", "gamma": r"\gamma", "chi02": r"\chi_{02}",
                      "gamma2": r"\gamma_2"}


def relaxation_result(case: Case, table: pd.DataFrame) -> RunResult:
    # (″ is U+2033, DOUBLE PRIME: mathtext spaces two primes apart.)  The equation numbers
    # are the printed ones, as everywhere (docs/errata.md, eq-numbering).
    curves = [Curve(where={}, label=r"$\chi″(\omega)$, Eq. (4.12)", style="long-dash"),
              Curve(where={}, y="chi_two_poles", label=r"$\chi_2″(\omega)$, Eq. (4.13)",
                    style="solid")]
    pairs = [(symbol, float(case.settings[key])) for key, symbol in RELAXATION_SYMBOLS.items()]
    return RunResult(table, [_line(
        case, table, "omega", "chi_single", "relaxation analogy (Sec. IV)", curves=curves,
        hlines=[HLine(0.0, None, "solid")], ylabel=label_of("chi2"),
        annotation=_annotation(case, _equalities(pairs)))])


# ----------------------------------------------------------------------------- navier-stokes
def navier_stokes_table(case: Case, evaluate=None) -> pd.DataFrame:
    """The models' small-amplitude ``v2`` beside the shipped Navier-Stokes data
    (:func:`~twosphere_cli.studies.tables.comparison`); with ``--solve`` the finite-element
    ``v2`` of the case's swimmer at each ``R``, with ``--optimum`` the optimum swimmers."""
    if case.mode == "comparison":
        return tables.comparison(case.models, case.settings["R"])
    try:
        if case.mode == "solve":
            table = navier_stokes.navier_stokes_v2_table(
                **_floats(case, ("xi", "delta", "sigma_a", "sigma_b")),
                R=np.atleast_1d(case.settings["R"]))
            # the timings differ from run to run: the table is what the case determines
            return tables.in_units(table.drop(columns="seconds"), case.units)
        return tables.in_units(navier_stokes.optimum_table(
            **_floats(case, ("delta", "sigma_a", "sigma_b")), models=case.model_names),
            case.units)
    except ImportError as error:  # the optional extra is missing: say how to install it
        raise CaseError(f"--{case.mode} needs the optional extra navier-stokes (pip install "
                        f"'twosphere[navier-stokes]'): {error}") from None


def navier_stokes_result(case: Case, table: pd.DataFrame) -> RunResult:
    """One figure per series (``v2(R)`` on a signed axis, the ratios to Navier-Stokes below),
    the summary (errors and reversals) on stdout and as ``NAME.md``; with ``--solve`` the
    table on stdout and ``v2(R)`` for two or more ``R``."""
    if case.mode == "solve":
        return _solved_result(case, table)
    if case.mode == "optimum":
        return RunResult(table)
    summary = navier_stokes.summary_table(table)
    series = table.drop_duplicates("series")
    varying = [k for k in ("xi", "delta", "sigma_a", "sigma_b") if series[k].nunique() > 1]
    figures = []
    for row in series.itertuples():
        data = _model_curve(navier_stokes.NAVIER_STOKES, {
            "series": row.series, "model": navier_stokes.NAVIER_STOKES, "method": "data"})
        curves = [data] + [_model_curve(model, {"series": row.series, "model": model,
                                                "method": "curve"})
                           for model in case.model_names]
        suffix = "".join(f"-{k}{float(getattr(row, k)):g}" for k in varying)
        figures.append(_line(
            case, table, "R", "v2", r"$v_2(R)$ against Navier-Stokes", suffix, curves=curves,
            hlines=[HLine(0.0, None, "solid")], legend="outside lower center",
            annotation=_annotation(case, "small amplitude", _held(
                row._asdict(), ("xi", "delta", "sigma_a", "sigma_b"))),
            ratio_to=data, ratio_label="ratio to Navier-Stokes"))
    text = ("# The models against small-amplitude Navier-Stokes (measured, not published)\n\n"
            + navier_stokes.summary_markdown(summary))
    return RunResult(table, figures, files={".md": text}, stdout=summary)


def _solved_result(case: Case, table: pd.DataFrame) -> RunResult:
    """``navier-stokes --solve``: the table (stdout and CSV), ``v2(R)`` on a signed axis."""
    if table["R"].nunique() < 2:
        return _no_figure(case, table, "one value of R (a list or range of R draws v2 "
                                       "against R)")
    curve = _model_curve(navier_stokes.NAVIER_STOKES, {},
                         label="Navier-Stokes, finite elements (ours)")
    held = _held(table.iloc[0], ("xi", "delta", "sigma_a", "sigma_b"))
    x, y = _in_units(case, "R"), _in_units(case, "v2")  # omega, mean_speed_per_f2 in units
    return RunResult(table, [_line(
        case, table, x, y, r"$v_2(R)$, Navier-Stokes", curves=[curve],
        hlines=[HLine(0.0, None, "solid")],
        annotation=_annotation(case, "small amplitude", held),
        yscale=_scales(case)[1])])  # v2 changes sign: its signed-log axis in units too


# ----------------------------------------------------------------------------- registry
RECIPES: dict[str, Recipe] = {
    "velocity": Recipe(velocity_table, lambda case, table: RunResult(table), lambda case: True),
    "sweep-R": Recipe(sweep_table, sweep_result, lambda case: case.mode == "over-R"),
    "optimize-xi": Recipe(optimize_table, optimize_result, reports_progress=True),
    "expand": Recipe(expand_table, expand_result),
    "power": Recipe(power_table, power_result),
    "relaxation": Recipe(relaxation_table, relaxation_result),
    "navier-stokes": Recipe(navier_stokes_table, navier_stokes_result),
}
