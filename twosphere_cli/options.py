"""The options of the ``twosphere`` commands, derived from the command specs.

A command takes the flag of every case key its modes read (:data:`twosphere_cli.cases.FLAGS`:
the flag, its ``--help`` heading and text; the schema gives its type), and the options of no
key: ``--format``, ``--quiet``, and ``--force``, ``--jobs``, ``--scheduler`` where the spec
says.  :func:`flags_of` turns the parsed command line into a case document.
"""

from __future__ import annotations

import click

from . import cases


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


class Limits(click.ParamType):
    """An axis range ``LOW,HIGH`` (checked further as the case key ``figure.xlim``)."""

    name = "LOW,HIGH"

    def convert(self, value, param, ctx):
        if isinstance(value, (list, tuple)):
            return list(value)
        try:
            low, high = map(float, str(value).split(","))
        except ValueError:  # not numbers, or not two of them
            self.fail(f"{value!r} is not two numbers LOW,HIGH (e.g. 0,0.05)", param, ctx)
        return [low, high]


LIMITS = Limits()


class LiveChoice(click.Choice):
    """A choice among the names a registry holds when the command line is read (a model
    from another installed package included), never a list frozen at import."""

    def __init__(self, names):
        self._names = names
        super().__init__((), case_sensitive=True)

    @property
    def choices(self):
        return tuple(self._names())

    @choices.setter
    def choices(self, value):  # click sets them in __init__; they are the registry's
        pass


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
    params = {opt: param for param in command.get_params(ctx) if isinstance(param, click.Option)
              for opt in param.opts + param.secondary_opts}
    seen: dict = {}
    tokens = iter(args)
    for token in tokens:
        if token == "--":
            break
        opt = token.split("=", 1)[0] if token.startswith("--") else token
        param = params.get(opt)
        if param is None:
            continue
        if not param.multiple and param.expose_value:
            if param.name in seen:
                given = "" if seen[param.name] == opt else f" ({seen[param.name]}, then {opt})"
                raise BadInput(f"{'/'.join(param.opts + param.secondary_opts)} is given twice"
                               f"{given}; give it once")
            seen[param.name] = opt
        if not param.is_flag and "=" not in token:
            next(tokens, None)  # its value, even one that looks like a flag (--name --xi)


def option(*decls, group, key=None, to_case=None, **kwargs):
    return click.option(*decls, cls=Option, group=group, key=key, to_case=to_case, **kwargs)


def _formats(text):
    formats = [f.strip() for f in text.split(",") if f.strip()]
    wrong = [f for f in formats if f not in cases.FIGURE_FORMATS] or ([] if formats else [text])
    if wrong:
        raise click.BadParameter(f"{wrong[0]!r} is not one of {', '.join(cases.FIGURE_FORMATS)}"
                                 if formats else f"{text!r} names no format; give one or more "
                                 f"of {', '.join(cases.FIGURE_FORMATS)}",
                                 param_hint="'--fig-format'")
    return formats


def key_option(spec: cases.CommandSpec, section: str, key: str):
    """The click option of one case key, typed by its kind in the schema (hidden in
    ``--help`` where every mode refuses it, :attr:`cases.CommandSpec.refused`)."""
    flag, group, text = cases.FLAGS[(section, key)]
    kind = cases.SCHEMA[section][key]
    if (section, key) == ("solver", "model"):  # its default depends on the command
        default = next(iter(spec.modes.values())).defaults({})["solver"]["model"]
        text = f"{text[:-1]}; default {', '.join(default)})"
    elif (section, key) == ("output", "dir"):
        draws = ("output", "figure") in spec.uses()
        text += " (default outputs/)" if draws else " (default: print only)"
    settings = dict(group=group, key=(section, key), help=text,
                    hidden=(section, key) in spec.hidden())
    if key == "figure_formats":
        settings["to_case"] = _formats
    elif kind.kind == "names":
        settings.update(multiple=True, to_case=lambda names: list(names) or None, type=(
            LiveChoice(kind.choices) if callable(kind.choices) else click.Choice(kind.choices)))
    elif kind.kind == "bool":
        settings["default"] = None
    elif kind.kind == "number":
        settings.update(type=VALUE, metavar="VALUE")
    elif kind.kind == "limits":
        settings.update(type=LIMITS, metavar="LOW,HIGH")
    elif kind.kind == "int":
        settings["type"] = click.IntRange(kind.minimum, kind.maximum)
    elif kind.kind == "choice":
        settings["type"] = click.Choice(kind.choices)
    else:
        settings.update(metavar="NAME|PATH" if key == "style" else None,
                        type=click.Path() if key == "dir" else None)
    return option(flag, f"opt_{section}_{key}", **settings)


def command_options(spec: cases.CommandSpec) -> list:
    """Every option of a command: its keys' flags (in the order of :data:`cases.FLAGS`),
    what goes to stdout, and the parallel and ``--force`` options where the spec says."""
    uses = spec.uses() | spec.refused
    options = [click.argument("case", required=False, type=click.Path(dir_okay=False))]
    options += [key_option(spec, *key) for key in cases.FLAGS if key in uses]
    options += [
        option("--format", "fmt", type=click.Choice(["table", "csv", "json", "ndjson"]),
               default="table", show_default=True, group="Output",
               help="what goes to stdout (json: always an array; ndjson: one object a line)"),
        option("--quiet", "-q", is_flag=True, group="Output",
               help="no messages on stderr (results still go to stdout)")]
    if spec.parallel:
        options += [
            option("--jobs", type=click.IntRange(min=1), default=1, show_default=True,
                   group="Parallel", help="local worker processes for chunked evaluation"),
            option("--scheduler", group="Parallel",
                   help="Dask scheduler address, or 'local' (needs the [dask] extra)")]
    if spec.force:
        options.append(option("--force", is_flag=True, group="Other",
                              help=f"allow more than {cases.MAX_POINTS:,} points"))
    return options


def apply(options):
    """Decorate a command with click decorators, the first outermost."""
    def decorate(function):
        for decorator in reversed(options):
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
