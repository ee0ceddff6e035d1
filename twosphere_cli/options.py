"""The options of the ``twosphere`` commands, defined once and applied by group.

Each option knows the ``--help`` heading it is listed under (swimmer, units, solver,
output, parallel) and, where it sets a case value, the case key (``key=(section, key)``), so
:func:`flags_of` turns the parsed command line into a case document for
:func:`twosphere_cli.cases.resolve`.  A command takes only the groups it uses.
"""

from __future__ import annotations

import click

from . import cases
from .physics.models import MODELS
from .solvers import METHODS


class BadInput(click.ClickException):
    """Bad input: exit code 2, one line."""

    exit_code = 2


class ValueSpec(click.ParamType):
    """A number, a list ``a,b,c`` or a range ``start:stop:num[:log]``."""

    name = "VALUE"

    def convert(self, value, param, ctx):
        if isinstance(value, (dict, list)):
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = repr(float(value))  # from Python (CliRunner, defaults): validate the same
        try:
            return cases.parse_flag_value(param.opts[0] if param else "value", value)
        except cases.CaseError as error:
            self.fail(str(error), param, ctx)


VALUE = ValueSpec()


class Option(click.Option):
    """An option shown under a ``group`` heading in ``--help``; ``key=(section, key)``
    makes it a case value (``to_case`` turns the parsed value into the document's)."""

    def __init__(self, *args, group="Options", key=None, to_case=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.group, self.key, self.to_case = group, key, to_case or (lambda v: v)


class Command(click.Command):
    """Options listed by group in ``--help`` (in the order of first appearance, ``Other``
    last); the short help in ``twosphere --help`` is the docstring's first line, whole."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        if self.help and not self.short_help:
            self.short_help = self.help.strip().splitlines()[0].rstrip(".")

    def parse_args(self, ctx, args):
        refuse_repeated(self, ctx, args)
        return super().parse_args(ctx, args)

    def format_options(self, ctx, formatter):
        groups: dict[str, list] = {}
        for param in self.get_params(ctx):
            record = param.get_help_record(ctx) if isinstance(param, click.Option) else None
            if record:
                groups.setdefault(getattr(param, "group", "Other"), []).append(record)
        groups["Other"] = groups.pop("Other", [])
        for title, records in groups.items():
            with formatter.section(title):
                formatter.write_dl(records)


def refuse_repeated(command: click.Command, ctx: click.Context, args) -> None:
    """A flag that takes one value, given twice (``--xi 0.5 --xi 0.6``, ``--figure
    --no-figure``), is refused: click would silently keep the last."""
    single = {}
    for param in command.get_params(ctx):
        if isinstance(param, click.Option) and not param.multiple and param.expose_value:
            for opt in param.opts + param.secondary_opts:
                single[opt] = param
    takes_value = {opt for opt, param in single.items() if not param.is_flag}
    seen: dict = {}
    args = list(args)
    index = 0
    while index < len(args):
        token = args[index]
        if token == "--":
            break
        opt = token.split("=", 1)[0] if token.startswith("--") else token
        param = single.get(opt)
        if param is not None:
            if param.name in seen:
                given = "" if seen[param.name] == opt else f" ({seen[param.name]}, then {opt})"
                raise BadInput(f"{'/'.join(param.opts + param.secondary_opts)} is given twice "
                               f"{given}; give it once")
            seen[param.name] = opt
            if opt in takes_value and "=" not in token:
                index += 1  # its value, even one that looks like a flag (--name --xi)
        elif token.startswith("--") and "=" not in token:
            other = next((p for p in command.get_params(ctx)
                          if isinstance(p, click.Option) and token in p.opts), None)
            if other is not None and not other.is_flag:
                index += 1
        index += 1


def option(*decls, group, key=None, to_case=None, **kwargs):
    return click.option(*decls, cls=Option, group=group, key=key, to_case=to_case, **kwargs)


def value_option(flag, section, key, text, group):
    return option(flag, "opt_" + key, type=VALUE, metavar="VALUE", help=text, group=group,
                  key=(section, key))


def names(values):
    return list(values) if values else None


def _formats(text):
    formats = [f.strip() for f in text.split(",") if f.strip()]
    if not formats:
        raise click.BadParameter(f"{text!r} names no format; give one or more of "
                                 f"{', '.join(cases.FIGURE_FORMATS)}", param_hint="'--fig-format'")
    for fmt in formats:
        if fmt not in cases.FIGURE_FORMATS:
            raise click.BadParameter(f"{fmt!r} is not one of {', '.join(cases.FIGURE_FORMATS)}",
                                     param_hint="'--fig-format'")
    return formats


GROUPS = {  # flag, key, help
    "xi": ("--xi", "radius ratio b/a"), "delta": ("--delta", "distance ratio d/a"),
    "eps": ("--eps", "amplitude ratio f/a"),
    "sigma_a": ("--sigma-a", "density ratio rho_a/rho (default 1)"),
    "sigma_b": ("--sigma-b", "density ratio rho_b/rho (default 1)"),
}
UNITS = {"a": "radius a", "b": "radius b", "d": "mean distance d", "f": "stroke amplitude f",
         "rho_a": "density of sphere a", "rho_b": "density of sphere b"}
FLUID = {"eta": "fluid viscosity (with the swimmer as groups: a = 1, R = omega rho/eta)",
         "rho": "fluid density", "omega": "angular frequency"}


def swimmer_options(*keys):
    """The swimmer as dimensionless groups (all of them, or ``keys``)."""
    return [value_option(GROUPS[k][0], "swimmer", k, GROUPS[k][1], "Swimmer (groups)")
            for k in (keys or GROUPS)]


SKIP_INVALID = [option("--skip-invalid/--no-skip-invalid", default=None,
                       group="Swimmer (groups)", key=("swimmer", "skip_invalid"),
                       help="keep going past points whose spheres overlap (their row stays, "
                       "V empty, note says why)")]


FLUID_R = [value_option("--R", "fluid", "R", "scale number a^2 omega rho/eta",
                        "Swimmer (groups)")]
IN_UNITS = "Swimmer in units (any consistent system)"
UNIT_OPTIONS = (
    [value_option("--" + k.replace("_", "-"), "swimmer", k, text, IN_UNITS)
     for k, text in UNITS.items()]
    + [value_option("--" + k, "fluid", k, text, IN_UNITS) for k, text in FLUID.items()])


def solver_options(method=True, default_model="oseen-dipole"):
    choices = [option("--model", "models", multiple=True, type=click.Choice(list(MODELS)),
                      help=f"model (repeatable; default {default_model})", group="Solver",
                      key=("solver", "model"), to_case=names)]
    if method:
        choices += [option("--method", "methods", multiple=True, type=click.Choice(list(METHODS)),
                           help="solution method (repeatable; default first-harmonic)",
                           group="Solver", key=("solver", "method"), to_case=names),
                    option("--harmonics", type=click.IntRange(1, cases.MAX_HARMONICS),
                           help="order N of --method harmonics (default 8)", group="Solver",
                           key=("solver", "harmonics"))]
    return choices


STYLE = option("--style", metavar="NAME|PATH", group="Output", key=("figure", "style"),
               help="figure style: paper (default; one journal column, no title), talk, or "
               "a matplotlib .mplstyle file")


def output_options(figure=True):
    """Where the files go and what stdout shows (``figure``: the command draws)."""
    files = [option("--out", "out_dir", type=click.Path(), group="Output",
                    help="output directory" + (" (default outputs/)" if figure else
                                               " (default: print only)"),
                    key=("output", "dir")),
             option("--name", group="Output", help="base name of the output files",
                    key=("output", "name"))]
    if figure:
        files += [option("--fig-format", "fig_formats", group="Output",
                         help="figure formats, e.g. png,pdf,svg", key=("output", "figure_formats"),
                         to_case=_formats),
                  option("--figure/--no-figure", default=None, group="Output",
                         help="write the figures (default) or not", key=("output", "figure")),
                  STYLE]
    return files + [
        option("--format", "fmt", type=click.Choice(["table", "csv", "json", "ndjson"]),
               default="table", show_default=True, group="Output",
               help="what goes to stdout (json: always an array; ndjson: one object a line)"),
        option("--quiet", "-q", is_flag=True, group="Output",
               help="no messages on stderr (results still go to stdout)"),
    ]


PARALLEL_OPTIONS = [
    option("--jobs", type=click.IntRange(min=1), default=1, show_default=True, group="Parallel",
           help="local worker processes for chunked evaluation"),
    option("--scheduler", group="Parallel",
           help="Dask scheduler address, or 'local' (needs the [dask] extra)"),
]
FORCE = [option("--force", is_flag=True, group="Other",
                help=f"allow more than {cases.MAX_POINTS:,} points")]
CASE = [click.argument("case", required=False, type=click.Path(dir_okay=False))]


# The options of single commands.
SWEEP_OPTIONS = [
    option("--over", type=click.Choice(cases.SWEEP_VARIABLES), group="Sweep",
           key=("sweep", "over"), help="sweep this group instead of R: R_x, V_x at each value "
           "(Figs. 6-7)"),
    option("--curve", "curves", multiple=True, type=click.Choice(cases.CURVES), group="Sweep",
           key=("sweep", "curves"), to_case=names,
           help="V(R) curves to draw (repeatable; default: the --method values)"),
    option("--find", type=click.Choice(cases.FINDS), group="Sweep", key=("sweep", "find"),
           help="with --over: the peak R_x, V_x over R (default) or the reversal R_rev, "
           "where V(R) turns negative beyond its peak"),
]
OPTIMIZE_OPTIONS = [
    option("--stroke", type=click.Choice(cases.STROKES), group="Swimmer (groups)",
           key=("swimmer", "stroke"), help="stroke rule instead of --eps: f = d-2a (default) "
           "or f = d-a-b"),
    option("--small-amplitude/--no-small-amplitude", default=None, group="Solver",
           key=("optimize", "small_amplitude"),
           help="optimize the small-amplitude V_2 (Eq. 6.10; Figs. 3-4) instead"),
    value_option("--exact-delta", "optimize", "exact_delta", "delta values of the exact and "
                 "harmonics optima, if not --delta (they cost ~1000 solves a point)", "Solver"),
]
POWER_OPTIONS = [
    value_option("--R-a", "power", "R_a", "R_a = a^2 omega rho_a/eta", "Power"),
    value_option("--S-a", "power", "S_a", "S_a = rho/rho_a", "Power"),
    option("--grid/--pairs", default=None, group="Power", key=("power", "grid"),
           help="outer product of R_a and S_a (default) or pairs in order"),
    option("--table1/--no-table1", default=None, group="Power", key=("power", "table1"),
           help="the 12 points of Table I, with the paper's values beside ours"),
]
NAVIER_STOKES_OPTIONS = [
    value_option("--R", "navier_stokes", "R", "R of the model curves (default "
                 "0.05:1000:121:log)", "Navier-Stokes"),
]


def apply(*groups):
    """Decorate a command with option groups (lists of click decorators)."""
    decorators = [d for group in groups for d in group]

    def decorate(function):
        for decorator in reversed(decorators):
            function = decorator(function)
        return function

    return decorate


def flags_of(ctx: click.Context) -> dict:
    """The case values given as flags, shaped like a case document."""
    document: dict = {}
    for param in ctx.command.params:
        key = getattr(param, "key", None)
        if key is None or ctx.get_parameter_source(param.name).name == "DEFAULT":
            continue
        value = param.to_case(ctx.params[param.name])
        if value is not None:
            document.setdefault(key[0], {})[key[1]] = value
    return document
