"""The ``twosphere`` command line: parse, validate, call a study, write.

Every command reads an optional TOML case file and flags (flags win), resolves them into a
full case, runs one study, and writes CSV + figures + the resolved case into ``--out``
(all or nothing).  Exit codes: 0 success, 2 bad input (one line naming the key or flag),
1 a computation that failed.
"""

from __future__ import annotations

import contextlib
import functools
import os
import pathlib
import sys
from typing import Any, Callable

import click
import numpy as np
import pandas as pd

from . import __version__
from . import cases as case_files
from .cases import CaseError
from .chunks import DaskNotInstalled
from .output import (OutputError, check_file_name, format_rows, staged_output,
                     terminate_as_interrupt)
from .params import MODELS
from .solvers import METHODS

# ----------------------------------------------------------------------------- errors


class UserError(click.ClickException):
    """Bad input: exit code 2, one line."""

    exit_code = 2


class ComputationError(click.ClickException):
    """A computation that failed: exit code 1."""

    exit_code = 1


class TwosphereGroup(click.Group):
    """Adds the aliases ``sweep`` and ``optimize`` and maps exceptions to exit codes."""

    aliases = {"sweep": "sweep-R", "optimize": "optimize-xi"}

    def get_command(self, ctx, name):
        return super().get_command(ctx, self.aliases.get(name, name))

    def resolve_command(self, ctx, args):
        name, command, rest = super().resolve_command(ctx, args)
        return (command.name if command else name), command, rest

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except (click.ClickException, click.exceptions.Exit, click.Abort):
            raise
        except KeyboardInterrupt as error:  # output.Interrupted: its signal and outcome
            outcome = getattr(error, "outcome", "earlier outputs are unchanged")
            click.echo(f"twosphere: interrupted; {outcome}", err=True)
            ctx.exit(128 + int(getattr(error, "signum", 2)))
        except (CaseError, OutputError, ValueError, DaskNotInstalled) as error:
            raise UserError(str(error)) from None
        except Exception as error:  # a computation failed: one line, no traceback
            if os.environ.get("TWOSPHERE_DEBUG"):
                raise
            raise ComputationError(f"computation failed: {type(error).__name__}: {error} "
                                   "(set TWOSPHERE_DEBUG=1 for a traceback)") from None


# ----------------------------------------------------------------------------- options


class ValueSpec(click.ParamType):
    """A number, a list ``a,b,c`` or a range ``start:stop:num[:log]``."""

    name = "VALUE"

    def convert(self, value, param, ctx):
        if isinstance(value, (dict, list, float)):
            return value
        try:
            return case_files.parse_flag_value(param.opts[0] if param else "value", value)
        except CaseError as error:
            self.fail(str(error), param, ctx)


VALUE = ValueSpec()

#: (flag, section, key, help) for every value a case file can hold; defined once.
SWIMMER_FLAGS = [
    ("--xi", "swimmer", "xi", "radius ratio b/a"),
    ("--delta", "swimmer", "delta", "distance ratio d/a"),
    ("--eps", "swimmer", "eps", "amplitude ratio f/a"),
    ("--sigma-a", "swimmer", "sigma_a", "density ratio rho_a/rho (default 1)"),
    ("--sigma-b", "swimmer", "sigma_b", "density ratio rho_b/rho (default 1)"),
    ("--a", "swimmer", "a", "radius a (units)"),
    ("--b", "swimmer", "b", "radius b (units)"),
    ("--d", "swimmer", "d", "mean distance d (units)"),
    ("--f", "swimmer", "f", "stroke amplitude f (units)"),
    ("--rho-a", "swimmer", "rho_a", "density of sphere a (units)"),
    ("--rho-b", "swimmer", "rho_b", "density of sphere b (units)"),
    ("--R", "fluid", "R", "scale number a^2 omega rho/eta"),
    ("--eta", "fluid", "eta", "fluid viscosity (units)"),
    ("--rho", "fluid", "rho", "fluid density (units)"),
    ("--omega", "fluid", "omega", "angular frequency (units)"),
]


def _apply(command: Callable, decorators: list) -> Callable:
    for decorator in reversed(decorators):
        command = decorator(command)
    return command


def output_options(command: Callable) -> Callable:
    """Where results go and what stdout shows."""
    return _apply(command, [
        click.option("--out", "out_dir", type=click.Path(file_okay=True),
                     help="output directory (default outputs/)"),
        click.option("--name", help="base name of the output files"),
        click.option("--fig-format", "fig_formats", help="figure formats, e.g. png,pdf,svg"),
        click.option("--no-figure", is_flag=True, help="write no figure"),
        click.option("--format", "fmt", type=click.Choice(["table", "csv", "json"]),
                     default="table", show_default=True, help="what goes to stdout"),
        click.option("--quiet", "-q", is_flag=True, help="print nothing but errors"),
    ])


def shared_options(command: Callable) -> Callable:
    """The options every physics subcommand shares: case file, swimmer, fluid, solver,
    output and evaluation."""
    return _apply(command, [
        click.argument("case", required=False, type=click.Path(dir_okay=False)),
        *[click.option(flag, "opt_" + key, type=VALUE, metavar="VALUE", help=text)
          for flag, _, key, text in SWIMMER_FLAGS],
        click.option("--stroke", type=click.Choice(case_files.STROKES),
                     help="stroke rule instead of --eps: f = d-2a or f = d-a-b"),
        click.option("--model", "models", multiple=True, type=click.Choice(MODELS),
                     help="model (repeatable; default oseen-dipole)"),
        click.option("--method", "methods", multiple=True, type=click.Choice(list(METHODS)),
                     help="solution method (repeatable)"),
        click.option("--harmonics", type=click.IntRange(min=1),
                     help="order N of --method harmonics (default 8)"),
        output_options,
        click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True,
                     help="local worker processes for chunked evaluation"),
        click.option("--scheduler", help="Dask scheduler address, or 'local' (needs the "
                     "[dask] extra)"),
        click.option("--force", is_flag=True, help=f"allow more than {case_files.MAX_POINTS:,} points"),
    ])


def _flag_overrides(options: dict) -> dict:
    overrides: dict[str, dict] = {}
    for flag, section, key, _ in SWIMMER_FLAGS:
        value = options.get("opt_" + key)
        if value is not None:
            overrides.setdefault(section, {})[key] = value
    if options.get("stroke"):
        overrides.setdefault("swimmer", {})["stroke"] = options["stroke"]
    if options.get("models"):
        overrides.setdefault("solver", {})["model"] = list(options["models"])
    if options.get("methods"):
        overrides.setdefault("solver", {})["method"] = list(options["methods"])
    if options.get("harmonics"):
        overrides.setdefault("solver", {})["harmonics"] = options["harmonics"]
    output = {}
    if options.get("out_dir"):
        output["dir"] = options["out_dir"]
    if options.get("name"):
        output["name"] = options["name"]
    if options.get("no_figure"):
        output["figure"] = False
    if options.get("fig_formats"):
        formats = [f.strip() for f in options["fig_formats"].split(",") if f.strip()]
        for fmt in formats:
            if fmt not in case_files.FIGURE_FORMATS:
                raise click.BadParameter(f"{fmt!r} is not one of {', '.join(case_files.FIGURE_FORMATS)}",
                                         param_hint="'--fig-format'")
        output["figure_formats"] = formats
    if output:
        overrides["output"] = output
    return overrides


#: (section, keys, their alternatives): a value given on a higher level (file over
#: defaults, flag over file) replaces the lower level's alternatives to it, e.g. ``--eps``
#: replaces a file's ``stroke`` and ``--eta --rho --omega`` replace a default ``R`` range.
ALTERNATIVES = [
    ("swimmer", ("eps",), ("f", "stroke")),
    ("swimmer", ("f",), ("eps", "stroke")),
    ("swimmer", ("stroke",), ("eps", "f")),
    ("swimmer", case_files.GROUP_KEYS, case_files.UNIT_KEYS),
    ("swimmer", case_files.UNIT_KEYS, case_files.GROUP_KEYS),
    ("fluid", ("R",), ("eta", "rho", "omega")),
    ("fluid", ("eta", "rho", "omega"), ("R",)),
]


def _without_alternatives(lower: dict, higher: dict) -> dict:
    """``lower`` without the keys that ``higher`` replaces by giving an alternative."""
    lower = case_files.merge({}, lower)
    for section, keys, alternatives in ALTERNATIVES:
        given = higher.get(section, {})
        if isinstance(given, dict) and any(k in given for k in keys):
            for key in alternatives:
                if key not in given and isinstance(lower.get(section), dict):
                    lower[section].pop(key, None)
    return lower


# ----------------------------------------------------------------------------- the run

#: Study tables by computation, while ``twosphere reproduce`` runs (None: no caching).
STUDY_CACHE: dict | None = None


class Run:
    """One command's resolved case, its outputs and its messages."""

    def __init__(self, command: str, options: dict, defaults: dict, extra: dict | None = None):
        self.command = command
        self.options = options
        path = options.get("case")
        base = case_files.load_case(path) if path else {}
        if path and base.get("command") and case_files_command(base["command"]) != command:
            raise CaseError(f"{path}: command = {base['command']!r} but this is "
                            f"'twosphere {command}'")
        flags = _flag_overrides(options)
        case = case_files.merge(_without_alternatives(defaults, base), base)
        case = case_files.merge(_without_alternatives(case, flags), flags)
        case = case_files.merge(case, extra or {})
        case["command"] = command
        _fill_defaults(case)
        default_name = pathlib.Path(path).stem if path else command
        case.setdefault("output", {}).setdefault("name", default_name)
        case["output"].setdefault("dir", "outputs")
        case["output"].setdefault("figure", True)
        case["output"].setdefault("figure_formats", ["png"])
        case["twosphere_version"] = __version__
        self.case = case_files.parse_case(case, path or "flags")
        try:  # before the output directory is made
            check_file_name(self.case["output"]["name"])
        except OutputError:
            raise CaseError(f"output.name = {self.case['output']['name']!r} (--name) must be a "
                            "plain file name; give the directory with --out") from None
        # before any array is made: a range of 10^9 points must not exhaust the memory
        self.check_size(*case_files.points_in(self.case))
        self.solver = self.case["solver"]  # defaults filled in by _fill_defaults
        self.models = self.solver["model"]
        self.methods = self.solver["method"]
        self.harmonics = self.solver["harmonics"]
        from .chunks import check_memory  # one point must fit in memory (names --harmonics)
        for method in self.methods:
            check_memory(method, {"harmonics": self.harmonics})

    # -- values
    def groups(self, required=("xi", "delta", "eps", "R")) -> dict[str, Any]:
        values = case_files.resolve_values(self.case, {"sigma_a": 1.0, "sigma_b": 1.0})
        for key in required:
            if values.get(key) is None:
                flag = "--" + key.replace("_", "-")
                section = "fluid" if key == "R" else "swimmer"
                raise CaseError(f"missing {key}: give {flag} or {section}.{key} in the case "
                                "file")
        return values

    def check_size(self, points: int, keys: str = "") -> None:
        if points > case_files.MAX_POINTS and not self.options.get("force"):
            raise CaseError(f"{points:,} points{' from ' + keys if keys else ''} is more than "
                            f"{case_files.MAX_POINTS:,}; narrow the ranges or pass --force")

    def evaluator(self):
        """Velocity-table evaluation in chunks (bounded memory, a progress bar on a
        terminal), over ``--jobs`` local processes or a Dask ``--scheduler``."""
        from . import chunks

        jobs, scheduler = self.options.get("jobs", 1), self.options.get("scheduler")
        show = not self.options.get("quiet") and sys.stderr.isatty()
        notes: set[str] = set()

        def notify(note: str) -> None:  # e.g. --jobs capped at the cores; each note once
            if note not in notes and not self.options.get("quiet"):
                notes.add(note)
                click.echo(f"twosphere: {note}", err=True)

        def evaluate(*, model, method, harmonics, **points):
            size = int(np.size(next(iter(points.values()))))
            options = {"model": model, "method": method, "harmonics": harmonics}
            chunk_size = chunks.default_chunk_size(method, harmonics)
            bar = (click.progressbar(length=size, label=f"{model} {method}", file=sys.stderr)
                   if show and size > chunk_size else contextlib.nullcontext())
            with bar:
                return chunks.evaluate(chunks.velocity_chunk, points, options=options,
                                       chunk_size=chunk_size, jobs=jobs, scheduler=scheduler,
                                       progress=getattr(bar, "update", None), notify=notify)

        return evaluate

    def compute(self, study: Callable[[], pd.DataFrame]) -> pd.DataFrame:
        """Run ``study``, or reuse its table when :data:`STUDY_CACHE` is on and an identical
        computation (same case but for output, figure and title) already ran."""
        if STUDY_CACHE is None:
            return study()
        key = case_files.dump_case({k: v for k, v in self.case.items()
                                    if k not in ("output", "figure", "title")})
        if key not in STUDY_CACHE:
            STUDY_CACHE[key] = study()
        return STUDY_CACHE[key].copy()

    def quantities(self, defaults: list[str]) -> list[tuple[str, str]]:
        """``(file suffix, quantity)`` of the figures: the case's ``figure.quantity`` alone
        (no suffix), or one figure per default quantity."""
        chosen = self.case.get("figure", {}).get("quantity")
        if chosen:
            return [("", chosen)]
        return [(f"-{quantity}", quantity) for quantity in defaults]

    def scales(self, x: str = "linear", y: str = "linear") -> dict:
        """Axis scales: the case's ``figure.xscale``/``yscale`` over the command's default."""
        spec = self.case.get("figure", {})
        return {"xscale": spec.get("xscale", x), "yscale": spec.get("yscale", y)}

    # -- output
    @property
    def output(self) -> dict:
        return self.case["output"]

    def write(self, table: pd.DataFrame, figures: list[tuple[str, Any]] = (),
              extra_files: dict[str, str] | None = None, stdout_table=None) -> list[pathlib.Path]:
        name = self.output["name"]
        try:
            with terminate_as_interrupt(), staged_output(self.output["dir"]) as out:
                out.write_csv(f"{name}.csv", table)
                for suffix, figure in figures if self.output.get("figure", True) else ():
                    if figure is None:  # nothing to draw (e.g. V(R) of several swimmers)
                        continue
                    for fmt in self.output.get("figure_formats", ["png"]):
                        out.write_figure(f"{name}{suffix}.{fmt}", figure)
                for filename, text in (extra_files or {}).items():
                    out.write_text(filename, text)
                out.write_text(f"{name}.case.toml", case_files.dump_case(self.case))
                paths = out.paths
        finally:  # pyplot keeps every figure open until closed
            import matplotlib.pyplot as plt

            for _, figure in figures:
                if figure is not None:
                    plt.close(figure)
        self.echo(stdout_table if stdout_table is not None else table)
        if not self.options.get("quiet"):
            click.echo(f"wrote {', '.join(str(p) for p in paths)}", err=True)
        self.warn(table)
        return paths

    def echo(self, table: pd.DataFrame) -> None:
        if not self.options.get("quiet"):
            click.echo(format_rows(table, self.options.get("fmt", "table")))

    def warn(self, table: pd.DataFrame) -> None:
        if "note" in table and not self.options.get("quiet"):
            notes = table["note"][table["note"].astype(str) != ""]
            for note, count in notes.value_counts().items():
                click.echo(f"warning: {count} row(s): {note}", err=True)


def _fill_defaults(case: dict) -> None:
    """Write the defaults into the case, so that the resolved case re-runs exactly."""
    solver = case.setdefault("solver", {})
    solver.setdefault("model", ["oseen-dipole"])
    solver.setdefault("method", ["first-harmonic"])
    solver.setdefault("harmonics", 8)
    swimmer = case.setdefault("swimmer", {})
    if not any(key in swimmer for key in case_files.UNIT_KEYS):
        swimmer.setdefault("sigma_a", 1.0)
        swimmer.setdefault("sigma_b", 1.0)
    if case["command"] == "optimize-xi" and "eps" not in swimmer:
        swimmer.setdefault("stroke", "d-2a")


def case_files_command(name: str) -> str:
    return TwosphereGroup.aliases.get(name, name)


def command_body(function: Callable) -> Callable:
    """Pass the click options as one dict."""
    @functools.wraps(function)
    def wrapper(**options):
        return function(options)

    return wrapper


# ----------------------------------------------------------------------------- commands


@click.group(cls=TwosphereGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="twosphere")
def main() -> None:
    """Mean swimming velocity of a two-sphere swimmer (Felderhof, arXiv 2206.05272).

    Every command takes an optional TOML case file and flags (flags override the file).
    Values are numbers, lists (0.5,1,2) or ranges (0.01:100:121:log).

    \b
    Examples:
      twosphere velocity --xi 0.5 --delta 3.5 --eps 2 --R 3.117 --format json
      twosphere sweep-R --xi 0.5 --delta 3.5 --eps 2 --method exact --method first-harmonic
      twosphere optimize --delta 3.5 --format json
      twosphere reproduce --check
    """


@main.command("velocity")
@shared_options
@command_body
def velocity_command(options):
    """V at one point or a small grid, for each model and method.

    For first-harmonic also A, B, C (V = A R/(B + C R^2)), R_x, V_x and the half width.
    Prints only, unless --out is given (then CSV and the resolved case are written).

    \b
    Example:
      twosphere velocity --xi 0.5 --delta 3.5 --eps 2 --R 3.117 \\
          --model oseen-dipole --method first-harmonic --method exact --format json
    """
    from .studies.sweeps import combine, velocity_table

    run = Run("velocity", options, {})
    values = run.groups()
    speed = values.pop("speed", None)
    points = combine({k: values[k] for k in ("xi", "delta", "eps", "R", "sigma_a", "sigma_b")})
    run.check_size(points["xi"].size * len(run.models) * len(run.methods))
    table = velocity_table(points, models=run.models, methods=run.methods,
                           harmonics=run.harmonics, evaluate=run.evaluator())
    if speed is not None:
        kind, factor = speed
        table["mean_speed"] = table["V"] * (factor * table["R"] if kind == "per_R" else factor)
    table = _drop_empty(table, keep=("note",))
    if options.get("out_dir"):
        run.write(table)
    else:
        run.echo(table)
        run.warn(table)


def _drop_empty(table: pd.DataFrame, keep=()) -> pd.DataFrame:
    """Drop columns that apply to no row (e.g. A, B, C without first-harmonic)."""
    empty = [c for c in table.columns if c not in keep and table[c].isna().all()]
    return table.drop(columns=empty)


CURVE_STYLES = {  # Fig. 5 caption
    "exact": ("solid", "exact"),
    "harmonics": ("dotted", "harmonics N"),
    "first-harmonic": ("short-dash", r"$V^{(1)}$"),
    "asymptotic": ("long-dash", "Eq. 6.1"),
    "hubert": ("dot-dash", "Eq. 6.1, bare densities (Hubert et al.)"),
}
MODEL_COLORS = {"oseen-dipole": "black", "oseen-star": "tab:blue", "oseen": "tab:red"}
MODEL_STYLES = {"oseen-dipole": "solid", "oseen-star": "long-dash", "oseen": "dot-dash"}
MODEL_NAMES = {"oseen-dipole": "Oseen-Dipole", "oseen-star": "Oseen*", "oseen": "Oseen"}


@main.command("sweep-R")
@shared_options
@click.option("--over", type=click.Choice(case_files.SWEEP_VARIABLES),
              help="sweep this group instead of R: R_x, V_x at each value (Figs. 6-7)")
@click.option("--curve", "curves", multiple=True, type=click.Choice(case_files.CURVES),
              help="curves of V(R) to draw (repeatable; default: the --method values)")
@command_body
def sweep_command(options):
    """V over a range of R (Fig. 5), or R_x, V_x over another group (Figs. 6-7).

    Curves: exact, first-harmonic, harmonics, asymptotic (Eq. 6.1) and hubert (Eq. 6.1 with
    bare densities).  Alias: sweep.

    \b
    Examples:
      twosphere sweep-R --xi 0.5 --delta 3.5 --eps 2 --R 0.01:100:121:log \\
          --curve exact --curve first-harmonic --curve asymptotic --curve hubert
      twosphere sweep --over eps --xi 0.625 --delta 3.5 --eps 0.05:1.875:50 \\
          --sigma-a 8 --sigma-b 8 --model oseen-dipole --model oseen-star
    """
    extra: dict = {}
    if options.get("over"):
        extra.setdefault("sweep", {})["over"] = options["over"]
    if options.get("curves"):
        extra.setdefault("sweep", {})["curves"] = list(options["curves"])
    run = Run("sweep-R", options, {"fluid": {"R": {"start": 0.01, "stop": 100.0, "num": 121,
                                                   "spacing": "log"}}}, extra)
    over = run.case.get("sweep", {}).get("over", "R")
    if over == "R":
        return _sweep_R(run)
    return _sweep_group(run, over)


def _sweep_R(run: Run):
    from .studies.sweeps import combine, velocity_table

    values = run.groups()
    values.pop("speed", None)
    if np.ndim(values["R"]) == 0:
        raise CaseError("sweep-R needs a range or list of R (e.g. --R 0.01:100:121:log)")
    curves = run.case.get("sweep", {}).get("curves") or run.methods
    points = combine({k: values[k] for k in ("xi", "delta", "eps", "sigma_a", "sigma_b", "R")})
    methods = [c for c in curves if c in METHODS]
    run.check_size(points["R"].size * len(run.models) * max(1, len(methods)))
    tables = []
    if methods:
        tables.append(velocity_table(points, models=run.models, methods=methods,
                                     harmonics=run.harmonics, evaluate=run.evaluator()))
    for law in (c for c in curves if c in ("asymptotic", "hubert")):
        from .studies.asymptotics import asymptotic_velocity

        V = asymptotic_velocity(**points, variant="oseen-star" if law == "asymptotic" else "hubert")
        tables.append(pd.DataFrame({**points, "model": "asymptotic", "method": law, "V": V,
                                    "note": ""}))
    table = _drop_empty(pd.concat(tables, ignore_index=True), keep=("note",))
    figure = _v_of_R_figure(run, table, curves)
    run.write(table, [("", figure)])


def _title(run: Run, fallback: str) -> str:
    return run.case.get("title") or fallback


def _v_of_R_figure(run, table, curves):
    from .figures import line_figure

    single = table.drop_duplicates(["xi", "delta", "eps", "sigma_a", "sigma_b"])
    if len(single) != 1:
        return None
    p = single.iloc[0]
    lines = []
    for curve in curves:
        style, label = CURVE_STYLES[curve]
        if curve in ("asymptotic", "hubert"):
            lines.append({"where": {"method": curve}, "label": label, "style": style})
            continue
        for model in run.models:
            lines.append({"where": {"method": curve, "model": model},
                          "label": f"{label}, {model}" if len(run.models) > 1 else label,
                          "style": style, "color": MODEL_COLORS[model]})
    title = _title(run, "V(R)") + (f"\n$\\xi={p.xi:g}$, $\\delta={p.delta:g}$, "
                                   f"$\\varepsilon={p.eps:g}$, $\\sigma_a={p.sigma_a:g}$, "
                                   f"$\\sigma_b={p.sigma_b:g}$")
    return line_figure(table, x="R", y="V", curves=lines, title=title, **run.scales(x="log"))


def _sweep_group(run: Run, over: str):
    from .figures import line_figure
    from .studies.sweeps import combine, peak_table

    values = run.groups(required=("xi", "delta", "eps"))
    values.pop("speed", None)
    if over == "sigma":
        values["sigma_b"] = values["sigma_a"]
        over_key = "sigma_a"
    else:
        over_key = over
    if np.ndim(values[over_key]) == 0:
        raise CaseError(f"sweep --over {over} needs a range or list of {over_key}")
    points = combine({k: values[k] for k in ("xi", "delta", "eps", "sigma_a", "sigma_b")})
    if over == "sigma":
        points = {k: v for k, v in points.items()}
        points["sigma_b"] = points["sigma_a"]
    run.check_size(points["xi"].size * len(run.models) * len(run.methods))
    table = run.compute(lambda: peak_table(points, models=run.models, methods=run.methods,
                                           harmonics=run.harmonics))
    figures = []
    for suffix, quantity in run.quantities(["R_x", "V_x"]):
        lines = [_model_line(m, meth, len(run.methods) > 1)
                 for meth in run.methods for m in run.models]
        figures.append((suffix, line_figure(table, x=over_key, y=quantity, curves=lines,
                                            title=_title(run, f"{quantity} over {over}"),
                                            **run.scales())))
    run.write(table, figures)


@main.command("optimize-xi")
@shared_options
@click.option("--small-amplitude", is_flag=True,
              help="optimize the small-amplitude V_2 (Eq. 6.10; Figs. 3-4) instead")
@command_body
def optimize_command(options):
    """The radius ratio xi_x and scale number R_xx that maximize V at given delta.

    Defaults: oseen-dipole, sigma_a = sigma_b = 1, stroke f = d - 2a, first harmonic;
    --method exact optimizes the exact V.  A range of delta gives a curve (Figs. 8-12).
    Alias: optimize.

    \b
    Examples:
      twosphere optimize --delta 3.5 --format json
      twosphere optimize --delta 2.5:10:40 --model oseen-dipole --model oseen-star
      twosphere optimize --delta 2:20:40 --small-amplitude
    """
    from .figures import line_figure
    from .studies.sweeps import optimum_table

    extra = {"optimize": {"small_amplitude": True}} if options.get("small_amplitude") else {}
    run = Run("optimize-xi", options, {}, extra)
    values = case_files.resolve_values(run.case, {"sigma_a": 1.0, "sigma_b": 1.0})
    if values.get("delta") is None:
        raise CaseError("missing delta: give --delta or swimmer.delta in the case file")
    for key in ("xi", "R"):
        if key in run.case.get("swimmer", {}) or key in run.case.get("fluid", {}):
            raise CaseError(f"optimize-xi chooses {key} itself; remove {key} from the input")
    delta = np.atleast_1d(values["delta"])
    run.check_size(delta.size * len(run.models))
    small = run.case.get("optimize", {}).get("small_amplitude", False)
    sigma = {k: float(np.atleast_1d(values[k])[0]) if np.size(values[k]) == 1 else values[k]
             for k in ("sigma_a", "sigma_b")}
    hlines = {}
    if small:
        from .studies.asymptotics import optimal_asymptotic_ratio, small_amplitude_optimum_table

        for key, value in sigma.items():
            if np.ndim(value):
                raise CaseError(f"optimize-xi --small-amplitude takes a single {key}")
        table = run.compute(lambda: small_amplitude_optimum_table(delta, **sigma, models=run.models)
                            .assign(method="small-amplitude", note=""))
        default_quantities = ["xi_x", "V_2xx_per_eps2"]
        hlines = {"xi_x": [(optimal_asymptotic_ratio(), r"$\xi_{asx} = 0.549$", "short-dash")]}
        methods = ["small-amplitude"]
    else:
        stroke = run.case.get("swimmer", {}).get("stroke", "d-2a")
        eps = values.get("eps")
        table = run.compute(lambda: optimum_table(
            delta, **sigma, models=run.models, methods=run.methods, stroke=stroke, eps=eps,
            harmonics=run.harmonics))
        default_quantities = ["xi_x", "R_xx", "V_xx"]
        methods = run.methods
    figures = []
    if delta.size > 1:
        for suffix, quantity in run.quantities(default_quantities):
            lines = [_model_line(model, method, len(methods) > 1)
                     for method in methods for model in run.models]
            figure = line_figure(table, x="delta", y=quantity, curves=lines,
                                 hlines=hlines.get(quantity, ()), **run.scales(),
                                 title=_title(run, f"{quantity}(delta)") + _sigma_title(sigma))
            if quantity == "V_2xx_per_eps2" and "V_asxx_per_eps2" in table:
                asymptote = table.drop_duplicates("delta").sort_values("delta")
                figure.axes[0].plot(asymptote["delta"], asymptote["V_asxx_per_eps2"],
                                    linestyle=(0, (3, 3)), color="0.35",
                                    label=r"$0.05647/\delta^2$ (below Eq. 6.6)")
                figure.axes[0].legend(fontsize=8, frameon=False)
            figures.append((suffix, figure))
    run.write(table, figures)


def _sigma_title(sigma: dict) -> str:
    if all(np.ndim(v) == 0 for v in sigma.values()):
        return f"\n$\\sigma_a = {float(sigma['sigma_a']):g}$, $\\sigma_b = {float(sigma['sigma_b']):g}$"
    return ""


def _model_line(model: str, method: str, several_methods: bool) -> dict:
    """Paper's styles for the models' first-harmonic (or small-amplitude) curves; other
    methods (ours, not in the paper) dotted."""
    ours = method not in ("first-harmonic", "small-amplitude")
    label = MODEL_NAMES.get(model, model)
    if several_methods or ours:
        label += f", {method}" + (" (ours)" if ours else "")
    return {"where": {"model": model, "method": method}, "label": label,
            "style": "dotted" if ours else MODEL_STYLES[model], "color": MODEL_COLORS[model]}


@main.command("expand")
@shared_options
@command_body
def expand_command(options):
    """The amplitude expansion of Sec. V: coefficients, v_2, v_4, and V^(1)(eps) beside it.

    \b
    Example:
      twosphere expand --xi 0.5 --delta 3.5 --R 2 --eps 0:1.5:61
    """
    from .figures import line_figure
    from .studies.expansion import expansion_table, velocity_expansion

    run = Run("expand", options, {"expand": {}})
    values = run.groups(required=("xi", "delta", "R"))
    values.pop("speed", None)
    eps = values.get("eps")
    if eps is None or np.ndim(eps) == 0:
        eps = np.linspace(0.0, 0.9 * (float(values["delta"]) - 1 - float(values["xi"])), 61)
    for key in ("xi", "delta", "R", "sigma_a", "sigma_b"):
        if np.ndim(values[key]):
            raise CaseError(f"expand takes a single {key}")
    model = run.models[0]
    scalars = {k: float(values[k]) for k in ("xi", "delta", "R", "sigma_a", "sigma_b")}
    table = expansion_table(**scalars, model=model, eps=np.asarray(eps))
    table["note"] = ""
    summary = velocity_expansion(**scalars, model=model)
    lines = [{"where": {}, "label": r"$V^{(1)}$", "style": "solid"}]
    figure = line_figure(table, x="eps", y="V1", curves=lines, **run.scales(),
                         title=_title(run, "amplitude expansion"), ylabel=r"$V$")
    axis = figure.axes[0]
    axis.plot(table["eps"], table["V1_expanded"], linestyle=(0, (9, 4)), color="black",
              label="coefficients expanded to $\\varepsilon^4$ (Sec. V)")
    axis.plot(table["eps"], table["V_eps4"], linestyle=(0, (1, 2)), color="tab:blue",
              label=r"$v_2\varepsilon^2 + v_4\varepsilon^4$")
    axis.legend(fontsize=8, frameon=False)
    summary_table = pd.DataFrame([{**scalars, "model": model, "v2": float(summary.v2),
                                   "v4": float(summary.v4)}])
    run.write(table, [("", figure)], stdout_table=summary_table)


@main.command("power")
@shared_options
@click.option("--R-a", "R_a", type=VALUE, metavar="VALUE", help="R_a = a^2 omega rho_a/eta")
@click.option("--S-a", "S_a", type=VALUE, metavar="VALUE", help="S_a = rho/rho_a")
@click.option("--grid/--pairs", default=None, help="outer product of R_a and S_a (default) "
              "or pairs in order")
@click.option("--table1", "table1", is_flag=True, help="the 12 points of Table I, with the "
              "paper's values beside ours")
@command_body
def power_command(options):
    """Dissipation, power and efficiency (Sec. VIII) over (R_a, S_a), rho_a = rho_b.

    \b
    Examples:
      twosphere power --table1
      twosphere power --R-a 0.05:100:40:log --S-a 0.5:2:20:log --method first-harmonic --method exact
    """
    from .studies import power as power_study

    extra: dict = {}
    for key in ("R_a", "S_a"):
        if options.get(key) is not None:
            extra.setdefault("power", {})[key] = options[key]
    if options.get("grid") is not None:
        extra.setdefault("power", {})["grid"] = options["grid"]
    if options.get("table1"):
        extra.setdefault("power", {})["table1"] = True
    defaults = {"solver": {"method": ["first-harmonic", "exact"]}}
    if not options.get("case"):
        defaults["swimmer"] = {"xi": 0.5, "delta": 3.5, "eps": 2.0}
    run = Run("power", options, defaults, extra)
    values = run.groups(required=("xi", "delta", "eps"))
    for key in ("xi", "delta", "eps"):
        if np.ndim(values[key]):
            raise CaseError(f"power takes a single {key}")
    swimmer = {k: float(values[k]) for k in ("xi", "delta", "eps")}
    methods = run.solver["method"]
    settings = run.case.get("power", {})
    if settings.get("table1"):
        from .report import published_values

        table = power_study.table1(published_values()[1]["rows"])
        table["note"] = ""
        run.write(table, [], {f"{run.output['name']}.md": power_study.table1_markdown(table)})
        return
    R_a = case_files.values_of(settings.get("R_a", {"start": 0.05, "stop": 100.0, "num": 25,
                                                     "spacing": "log"}))
    S_a = case_files.values_of(settings.get("S_a", {"start": 0.5, "stop": 2.0, "num": 13,
                                                     "spacing": "log"}))
    grid = settings.get("grid", True)
    if grid:
        R_a, S_a = (g.ravel() for g in np.meshgrid(np.atleast_1d(R_a), np.atleast_1d(S_a)))
    elif np.size(R_a) != np.size(S_a):
        raise CaseError("--pairs needs as many R_a as S_a values")
    run.check_size(np.size(R_a) * len(methods))
    table = power_study.power_table(R_a=np.atleast_1d(R_a), S_a=np.atleast_1d(S_a), **swimmer,
                                    model=run.models[0], methods=tuple(methods),
                                    harmonics=run.harmonics)
    table["note"] = ""
    figures = []
    if grid and np.unique(R_a).size > 1 and np.unique(S_a).size > 1:
        from .figures import surface_figure

        panels = [{"where": {"method": m}, "label": f"{m}"} for m in methods]
        figures.append(("", surface_figure(table, x="R_a", y="S_a", z="D_hat", panels=panels,
                                           title=_title(run, "dissipation D_hat(R_a, S_a)"))))
    run.write(table, figures)


@main.command("relaxation")
@click.argument("case", required=False, type=click.Path(dir_okay=False))
@output_options
@command_body
def relaxation_command(options):
    """chi''(omega) of one and of two relaxation poles (Sec. IV, Eqs. 4.11-4.12; Fig. 1).

    The single pole has the frequency dependence of V^(1)(R); a second pole of negative
    residue reverses the sign at high frequency, like the swimming reversal of Dombrowski
    and Klotsa.

    \b
    Example:
      twosphere relaxation cases/fig01.toml --out outputs
    """
    from .figures import line_figure
    from .studies.relaxation import relaxation_table

    run = Run("relaxation", options, {"relaxation": {
        "omega": {"start": 0.01, "stop": 1000.0, "num": 241, "spacing": "log"},
        "chi0": 1.0, "gamma": 1.0, "chi02": -1.0, "gamma2": 10.0}})
    settings = {k: case_files.values_of(v) for k, v in run.case["relaxation"].items()}
    for key, value in settings.items():
        if key != "omega" and np.ndim(value):
            raise CaseError(f"relaxation.{key} must be a single number")
    table = relaxation_table(settings.pop("omega"), **{k: float(v) for k, v in settings.items()})
    lines = [{"where": {}, "label": r"$\chi''(\omega)$, Eq. 4.11", "style": "long-dash"}]
    figure = line_figure(table, x="omega", y="chi_single", curves=lines, **run.scales(x="log"),
                         title=_title(run, "relaxation"), ylabel=r"$\chi''$")
    figure.axes[0].plot(table["omega"], table["chi_two_poles"], color="black",
                        label=r"$\chi''_2(\omega)$, Eq. 4.12")
    figure.axes[0].axhline(0, color="0.6", linewidth=0.8)
    figure.axes[0].legend(fontsize=8, frameon=False)
    run.write(table, [("", figure)])


@main.command("reproduce")
@click.option("--out", "out_dir", default="outputs", show_default=True, type=click.Path(),
              help="output directory")
@click.option("--only", help="comma-separated case names, e.g. fig05,table1")
@click.option("--check", is_flag=True, help="exit 1 if a published value differs beyond its "
              "printed digits without a documented note (a CI gate)")
@click.option("--quiet", "-q", is_flag=True, help="print nothing but errors")
def reproduce_command(out_dir, only, check, quiet):
    """Every figure (1-13), Table I and the published-values report, from the case files.

    Writes figNN.png + figNN.csv, table1.csv + table1.md, reproduction.md + .csv (every
    number the paper states against ours) into --out.

    \b
    Examples:
      twosphere reproduce
      twosphere reproduce --only fig05,table1 --out /tmp/check
      twosphere reproduce --check
    """
    from .reproduce import reproduce

    failures = reproduce(out_dir, only=only, quiet=quiet)
    if check and failures:
        raise ComputationError(f"{failures} published value(s) differ without a documented "
                               "note (see reproduction.md)")


if __name__ == "__main__":
    main()
