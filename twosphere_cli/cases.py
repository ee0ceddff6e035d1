"""TOML case files: the schema, loading, and resolution into one typed :class:`Case`.

:func:`resolve` merges the command's defaults, a case file and flags (flags win), validates
every value, refuses every key the command's mode does not use (saying why), and returns a
:class:`Case` whose ``document`` is exactly what runs, written as ``NAME.case.toml``.  The
schema, annotated: docs/case-files.md.
"""

from __future__ import annotations

import bisect
import copy
import dataclasses
import difflib
import math
import os
import pathlib
import re
import stat
import tomllib
from typing import Any, Callable, Optional

import numpy as np
import tomli_w

from . import data, published
from .data import navier_stokes_document
from .errors import ParameterError, UserError
from .figures import DEFAULT_STYLE, style_draw_problem, style_names, style_path
from .output import NAME_MAX, OutputError, check_file_name
from .studies import checks
from .studies.optimize import STROKES
from .studies.reproduction import MEASURED_MODELS
from .studies.tables import (AT_R_ONE, COMPARISON_R_WHY, CURVE_R_RANGE, EXPAND_ONE,
                             EXPAND_ONE_MODEL, FINDS, LAWS, POWER_ONE, POWER_R_A_RANGE,
                             POWER_S_A_RANGE, SWEPT, UNIT_COLUMNS, Units, expansion_eps_range)
from .physics.parameters import GROUPS, Swimmer, distinct_digits, scale_number
from .physics.models import Model, model_names, plugin_problem
from . import chunks
from .solvers import METHODS, Method, resolve_method
from .solvers.harmonic_balance import MAX_ORDER

__all__ = [
    "CaseError", "Case", "Output", "FigureOptions", "SCHEMA", "COMMANDS", "CommandSpec",
    "FLAGS", "ALIASES", "CURVES", "FLAG_NAMES", "resolve", "command_of",
    "check_style", "locate_style", "load_case", "parse_case", "parse_flag_value", "values_of",
    "dump_case", "MAX_POINTS", "MAX_CASE_BYTES",
]

#: Curves ``sweep-R`` can draw: the three methods and the two small-amplitude laws.
CURVES = ("exact", "first-harmonic", "harmonics", *LAWS)
FIGURE_FORMATS = ("png", "pdf", "svg")
#: Larger evaluations need ``--force`` (10^7 first-harmonic points take a few seconds).
MAX_POINTS = 20_000_000
#: The largest magnitude of a relaxation parameter (see the check of that command).
RELAXATION_MAX = 1e100
#: A case file is a few hundred bytes; anything beyond this is not one.
MAX_CASE_BYTES = 1 << 20

class CaseError(UserError):
    """Invalid or inconsistent case input; the message names the key or flag."""


# --------------------------------------------------------------------------- schema
@dataclasses.dataclass(frozen=True)
class Kind:
    """What a key holds (a ``number`` is a value spec, ``names`` a name or list of names)."""

    kind: str
    choices: Any = ()  # a tuple, or a function giving the names registered now
    objects: bool = False  # names: from Python also the objects named (a Model)
    explain: Any = None  # names: why an unknown name is not there (a broken plugin)
    minimum: float | None = None
    maximum: float | None = None


NUMBER = Kind("number")
GROUP_KEYS = tuple(g for g in GROUPS if g != "R")  # the swimmer's; R is the fluid's
UNIT_KEYS = ("a", "b", "d", "f", "rho_a", "rho_b")
FLUID_UNIT_KEYS = ("eta", "rho", "omega")
QUANTITIES = ("V", "R_x", "V_x", "xi_x", "R_xx", "V_xx", "D_hat", "L", "V_2xx_per_eps2",
              "R_2xx", "R_rev", "mean_speed", "omega_x", "mean_speed_x", "omega_xx",
              "mean_speed_xx", "omega_2xx", "omega_rev")
#: The scales of a figure's axes (``symlog``: signed, log-like on either side of zero).
AXIS_SCALES = ("linear", "log", "symlog")

SCHEMA: dict[str, Any] = {
    "command": Kind("choice", lambda: (*COMMANDS, *ALIASES)),
    "title": Kind("text"),
    "swimmer": {
        **{key: NUMBER for key in GROUP_KEYS + UNIT_KEYS},
        "stroke": Kind("choice", STROKES),
        "skip_invalid": Kind("bool"),
    },
    "fluid": {key: NUMBER for key in ("R",) + FLUID_UNIT_KEYS},
    "solver": {
        "model": Kind("names", model_names, objects=True, explain=plugin_problem),
        "method": Kind("names", lambda: tuple(METHODS), objects=True),
        "harmonics": Kind("int", minimum=1, maximum=MAX_ORDER),  # the solver's limit
    },
    "sweep": {"over": Kind("choice", SWEPT), "curves": Kind("names", CURVES),
              "find": Kind("choice", FINDS)},
    "optimize": {"small_amplitude": Kind("bool"), "exact_delta": NUMBER},
    "power": {"R_a": NUMBER, "S_a": NUMBER, "grid": Kind("bool"), "table1": Kind("bool")},
    "relaxation": {key: NUMBER for key in ("omega", "chi0", "gamma", "chi02", "gamma2")},
    "navier_stokes": {"R": NUMBER, "solve": Kind("bool"), "optimum": Kind("bool")},
    "figure": {"quantity": Kind("choice", QUANTITIES),
               "xscale": Kind("choice", AXIS_SCALES), "yscale": Kind("choice", AXIS_SCALES),
               "xlim": Kind("limits"), "ylim": Kind("limits"),
               "markevery": Kind("int", minimum=1),
               "style": Kind("text"), "annotation": Kind("text")},
    "output": {"dir": Kind("text"), "name": Kind("text"), "figure": Kind("bool"),
               "figure_formats": Kind("names", FIGURE_FORMATS)},
    "twosphere_version": Kind("text"),
}

#: ``(section, key) -> (flag, --help group, help)`` from data/commands.toml (``--x/--no-x``:
#: a switch); a command takes the flags of the keys its modes read (:class:`CommandSpec`).
_TEXTS = data.toml_document("commands.toml")
FLAGS: dict[tuple[str, str], tuple[str, str, str]] = {
    tuple(key.split(".")): (flag, group, text)
    for group, flags in _TEXTS["flags"].items() for key, (flag, text) in flags.items()}
#: The flag that sets each case key (for messages that name what the user typed).
FLAG_NAMES = {key: flag for key, (flag, _, _) in FLAGS.items()}


# --------------------------------------------------------------------------- the case
@dataclasses.dataclass(frozen=True)
class Output:
    """Where a run's files go: ``dir`` (``None``: print only), base ``name``, figures."""

    dir: Optional[str]
    name: str
    figure: bool = True
    figure_formats: tuple[str, ...] = ("png",)


@dataclasses.dataclass(frozen=True)
class FigureOptions:
    """The ``[figure]`` keys (``None``: the command's default; ``style``: a shipped style's
    name or a style file, :func:`twosphere_cli.figures.style_path`; limits ``(low, high)``)."""

    quantity: Optional[str] = None
    xscale: Optional[str] = None
    yscale: Optional[str] = None
    xlim: Optional[tuple[float, float]] = None
    ylim: Optional[tuple[float, float]] = None
    markevery: Optional[int] = None
    style: Optional[str] = None
    annotation: Optional[str] = None


class _Solver:
    """The ``[solver]`` lists of a resolved ``document`` (names, or objects from Python)."""

    document: dict

    @property
    def models(self) -> tuple:
        return tuple(self.document.get("solver", {}).get("model", ()))

    @property
    def methods(self) -> tuple:
        return tuple(self.document.get("solver", {}).get("method", ()))


@dataclasses.dataclass(frozen=True)
class Case(_Solver):
    """One resolved case: ``document`` is written as ``NAME.case.toml``; ``values`` the
    groups (:data:`GROUPS`) as arrays, from units where given (``None`` where unused);
    ``units`` a swimmer in units (else ``None``); ``settings`` the command's own section,
    value specs as arrays."""

    command: str
    mode: str
    document: dict
    values: dict
    units: Optional[Units]
    settings: dict
    output: Output

    @property
    def harmonics(self) -> Optional[int]:
        """The order of the ``harmonics`` method, if used."""
        return self.document.get("solver", {}).get("harmonics")

    @property
    def title(self) -> Optional[str]:
        return self.document.get("title")

    @property
    def figure(self) -> FigureOptions:
        figure = self.document.get("figure", {})
        limits = {key: tuple(figure[key]) for key in ("xlim", "ylim") if key in figure}
        return FigureOptions(**{**figure, **limits})

    @property
    def model_names(self) -> tuple[str, ...]:
        """The models' names (``models`` may hold :class:`Model` objects from Python)."""
        return tuple(getattr(model, "name", model) for model in self.models)

    @property
    def skip_invalid(self) -> bool:
        """Points whose spheres overlap stay as rows with empty results and a note."""
        return bool(self.document.get("swimmer", {}).get("skip_invalid", False))

    def text(self) -> str:
        """The resolved case as TOML: what is written as ``NAME.case.toml``."""
        return dump_case(self.document)

    def study_key(self) -> str:
        """What the computation depends on (the document without output, figure, title):
        equal keys give equal tables."""
        return dump_case({k: v for k, v in self.document.items()
                          if k not in ("output", "figure", "title")})

    def restyled(self, style: str) -> "Case":
        """The case drawn in another (checked) style, ``reproduce --style``; one that draws
        no figure is returned as it is."""
        style = locate_style(style)
        check_style(style)
        if not self.output.figure:
            return self
        document = copy.deepcopy(self.document)
        document.setdefault("figure", {})["style"] = style
        return dataclasses.replace(self, document=document)


# --------------------------------------------------------------------------- values
def _suggest(key: str, valid) -> str:
    close = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.5)
    return f"; did you mean {close[0]!r}?" if close else f"; valid keys: {', '.join(valid)}"


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CaseError(f"{where} = {value!r} is not a number")
    try:
        number = float(value)
    except OverflowError:  # a TOML integer beyond double precision
        raise CaseError(f"{where} = {value} must be finite") from None
    if not math.isfinite(number):
        raise CaseError(f"{where} = {value!r} must be finite")
    return number


def _range(where: str, spec: dict) -> dict:
    allowed = ("start", "stop", "num", "spacing")
    for key in spec:
        if key not in allowed:
            raise CaseError(f"unknown key {where}.{key}{_suggest(key, allowed)}")
    missing = [key for key in ("start", "stop", "num") if key not in spec]
    if missing:
        raise CaseError(f"{where} range needs {', '.join(missing)} (a range is "
                        "{start, stop, num, spacing})")
    start, stop = _number(f"{where}.start", spec["start"]), _number(f"{where}.stop", spec["stop"])
    num = spec["num"]
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise CaseError(f"{where}.num = {num!r} must be a whole number >= 1")
    spacing = spec.get("spacing", "linear")
    if spacing not in ("linear", "log"):
        raise CaseError(f"{where}.spacing = {spacing!r} is not allowed; allowed: linear, log")
    if num > 1 and not start < stop:
        raise CaseError(f"{where} range is empty or reversed: start = {start:g} must be < "
                        f"stop = {stop:g}")
    if spacing == "log" and start <= 0:
        raise CaseError(f"{where} log range needs start > 0 (got {start:g})")
    return {"start": start, "stop": stop, "num": num, "spacing": spacing}


def _value(where: str, value: Any):
    """Validate a numeric value spec: number, non-empty list of numbers, or a range table."""
    if isinstance(value, dict):
        return _range(where, value)
    if isinstance(value, list):
        if not value:
            raise CaseError(f"{where} is an empty list")
        return [_number(f"{where}[{i}]", item) for i, item in enumerate(value)]
    return _number(where, value)


def values_of(spec) -> np.ndarray:
    """The numbers a validated value spec stands for (1-d array, or 0-d for a number)."""
    if isinstance(spec, dict):
        if spec["spacing"] == "log":
            return np.geomspace(spec["start"], spec["stop"], spec["num"])
        return np.linspace(spec["start"], spec["stop"], spec["num"])
    return np.asarray(spec, dtype=float)


def _spec_size(spec) -> int:
    """How many numbers a validated value spec stands for, without making them."""
    return int(spec["num"]) if isinstance(spec, dict) else np.size(spec)


def parse_flag_value(flag: str, text: str):
    """A command-line value: ``2``, ``0.5,1,2`` or ``start:stop:num[:linear|log]``."""
    text = text.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) not in (3, 4):
                raise ValueError
            spec = {"start": float(parts[0]), "stop": float(parts[1]), "num": int(parts[2])}
            if len(parts) == 4:
                spec["spacing"] = parts[3]
            return _range(flag, spec)
        if "," in text:
            return _value(flag, [float(part) for part in text.split(",")])  # '1,,2': an error
        return _value(flag, float(text))
    except ValueError as error:
        if isinstance(error, CaseError):
            raise
        raise CaseError(f"{flag} {text!r} is not a number, a list a,b,c, or a range "
                        "start:stop:num[:log]") from None


# --------------------------------------------------------------------------- documents
#: The kinds a type check alone validates, with what their values must be.
_TYPED = {"text": (str, "a string"), "bool": (bool, "true or false")}


def _check(where: str, kind: Kind, value: Any):
    # the choices are looked up now: a registry may have grown
    choices = kind.choices() if callable(kind.choices) else kind.choices
    if kind.kind == "number":
        return _value(where, value)
    if kind.kind in _TYPED:
        expected, what = _TYPED[kind.kind]
        if not isinstance(value, expected):
            raise CaseError(f"{where} = {value!r} must be {what}")
        return value
    if kind.kind == "int":
        if (isinstance(value, bool) or not isinstance(value, int) or value < kind.minimum
                or (kind.maximum is not None and value > kind.maximum)):
            allowed = (f"from {kind.minimum:g} to {kind.maximum:g}" if kind.maximum is not None
                       else f">= {kind.minimum:g}")
            raise CaseError(f"{where} = {value!r} must be a whole number {allowed}")
        return value
    if kind.kind == "limits":  # an axis range: [low, high]
        if not (isinstance(value, list) and len(value) == 2):
            raise CaseError(f"{where} = {value!r} must be two numbers LOW,HIGH (a list of "
                            "two in a case file)")
        low, high = (_number(f"{where}[{i}]", item) for i, item in enumerate(value))
        if not low < high:
            raise CaseError(f"{where} = {low:g},{high:g} is empty or reversed: LOW must be "
                            "< HIGH")
        return [low, high]
    if kind.kind == "choice":
        if value not in choices:
            raise CaseError(f"{where} = {value!r} is not allowed; allowed: {', '.join(choices)}")
        return value
    # names: a string or a list of strings from the choices, or from Python their objects
    names = [value] if isinstance(value, (str, Model, Method)) else value
    if not isinstance(names, list) or not names or not all(
            isinstance(n, str) or (isinstance(n, (Model, Method)) and kind.objects)
            for n in names):
        raise CaseError(f"{where} = {value!r} must be a name or a list of names "
                        f"({', '.join(choices)})")
    for name in names:
        if isinstance(name, str) and name not in choices:
            why = kind.explain(name) if kind.explain else None
            raise CaseError(f"{where} = {name!r}: {why}" if why else
                            f"{where} = {name!r} is not known; allowed: {', '.join(choices)}")
    return list(dict.fromkeys(names))


#: Sections of earlier versions, and where their values are now.
_MOVED = {"expand": "the eps values of 'twosphere expand' are swimmer.eps"}


def parse_case(document: dict, source: str = "case", labels: Optional[dict] = None) -> dict:
    """Validate a case document against :data:`SCHEMA` (unknown keys are errors);
    ``labels`` names keys in messages (``{("swimmer", "xi"): "--xi"}``)."""
    case: dict[str, Any] = {}
    for key, value in document.items():
        if key in _MOVED:
            raise CaseError(f"{source}: unknown key {key!r}: {_MOVED[key]}")
        if key not in SCHEMA:
            raise CaseError(f"{source}: unknown key {key!r}{_suggest(key, SCHEMA)}")
        kind = SCHEMA[key]
        if isinstance(kind, dict):
            if not isinstance(value, dict):
                raise CaseError(f"{source}: [{key}] must be a table")
            section = {}
            for inner, item in value.items():
                if inner not in kind:
                    raise CaseError(f"{source}: unknown key {key}.{inner}{_suggest(inner, kind)}")
                section[inner] = _check((labels or {}).get((key, inner), f"{key}.{inner}"),
                                        kind[inner], item)
            case[key] = section
        else:
            case[key] = _check(key, kind, value)
    return case


def command_of(path) -> str:
    """The command a case file names (``command = "sweep-R"``), canonical."""
    document = load_case(path)
    if "command" not in document:
        raise CaseError(f"{path}: the case file names no command (command = \"...\"); run it "
                        f"with the subcommand it is for, e.g. 'twosphere sweep-R {path}'")
    return canonical_command(document["command"])


def load_case(path) -> dict:
    """Read and validate a TOML case file; syntax errors name the line and column.  Only
    a regular file is opened (a FIFO or a device would block or never end)."""
    path = pathlib.Path(path)
    try:
        # O_NONBLOCK: opening a FIFO does not wait for a writer (no race with a check first)
        with open(os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)), "rb") as reader:
            if not stat.S_ISREG(os.fstat(reader.fileno()).st_mode):
                raise CaseError(f"case file {str(path)!r} is not a regular file (a FIFO, "
                                "device or directory); give a TOML case file")
            data = reader.read(MAX_CASE_BYTES + 1)
    except OSError as error:
        raise CaseError(f"cannot read case file {str(path)!r}: {error.strerror}") from None
    if len(data) > MAX_CASE_BYTES:
        raise CaseError(f"case file {str(path)!r} is larger than {MAX_CASE_BYTES >> 20} MiB; "
                        "a case file is a short TOML text")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise CaseError(f"case file {str(path)!r} is not UTF-8 text (a TOML case file is "
                        "expected)") from None
    if "\x00" in text:
        raise CaseError(f"case file {str(path)!r} contains NUL bytes (a TOML case file is "
                        "expected)")
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise CaseError(f"{path}: invalid TOML: {error}") from None
    except RecursionError:
        raise CaseError(f"{path}: invalid TOML: arrays or tables nested too deeply") from None
    return parse_case(document, str(path))


def merge(base: dict, overrides: dict) -> dict:
    """``base`` with ``overrides`` on top, section by section (overrides win)."""
    merged = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict):
            merged.setdefault(key, {}).update(copy.deepcopy(value))
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def _to_toml(value):
    if isinstance(value, dict):
        return {k: _to_toml(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_toml(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def dump_case(case: dict) -> str:
    """The case as TOML text (tomli-w)."""
    return tomli_w.dumps(_to_toml(case))


# --------------------------------------------------------------------------- resolution
#: ((section, keys), (section, their alternatives)): a value given on a higher level (file
#: over defaults, flag over file) replaces the lower level's alternatives to it (``--eps`` a
#: file's ``stroke``, ``--delta`` its ``optimize.exact_delta``, ``--eta --rho --omega`` a
#: default ``R`` range and the units' ``R_a, S_a``).  Within a set each replaces the others.
_EXCLUSIVE = [("swimmer", (("eps",), ("f",), ("stroke",))),
              ("swimmer", (GROUP_KEYS, UNIT_KEYS)), ("fluid", (("R",), FLUID_UNIT_KEYS))]
ALTERNATIVES = [((section, keys), (section, sum((o for o in sets if o != keys), ())))
                for section, sets in _EXCLUSIVE for keys in sets] + [
    (("fluid", FLUID_UNIT_KEYS), ("power", ("R_a", "S_a"))),
    (("fluid", FLUID_UNIT_KEYS), ("navier_stokes", ("R",))),
    (("swimmer", ("delta",)), ("optimize", ("exact_delta",))),
]


def _without_alternatives(lower: dict, higher: dict) -> dict:
    """``lower`` without the keys that ``higher`` replaces by giving an alternative."""
    lower = copy.deepcopy(lower)
    for (section, keys), (other, alternatives) in ALTERNATIVES:
        given = higher.get(section, {})
        if isinstance(given, dict) and any(k in given for k in keys):
            replaced = lower.get(other)
            for key in alternatives:
                if key not in higher.get(other, {}) and isinstance(replaced, dict):
                    replaced.pop(key, None)
    return lower


def _check_units_replaced(lower: dict, higher: dict, name: "_Names", command: str) -> None:
    """Refuse groups over a swimmer in units that leave its fluid units without their
    length (``R = a^2 omega rho / eta`` needs ``a``), unless ``R`` is given too."""
    swimmer, fluid = lower.get("swimmer", {}), lower.get("fluid", {})
    given = [k for k in GROUP_KEYS if k in higher.get("swimmer", {})]
    if (given and any(k in swimmer for k in UNIT_KEYS) and "R" not in higher.get("fluid", {})
            and any(k in fluid for k in FLUID_UNIT_KEYS)):
        units = ", ".join(f"swimmer.{k}" for k in UNIT_KEYS if k in swimmer)
        raise CaseError(f"{name('swimmer', given[0])} gives the swimmer as groups, but the case "
                        f"file gives it in units ({units}, with the fluid in units): override "
                        f"it in units ({name.label('swimmer', _UNIT_OF[given[0]])}: "
                        f"{given[0]} = {'/'.join(_UNITS_OF_GROUP[given[0]])})"
                        + (" or give the groups and --R" if ("fluid", "R") in
                           COMMANDS[command].uses() else ""))


class _Names:
    """How to name a key in a message: the flag the user typed, or the file's key."""

    def __init__(self, path: Optional[str], flags: dict, labels: Optional[dict] = None):
        self.path, self.flags = path, flags
        self.labels = FLAG_NAMES if labels is None else labels
        self.from_flags = _keys_of(flags)

    def label(self, section: str, key: str) -> str:
        """The flag (or argument) of a key, given or not (its positive form)."""
        return self.labels.get((section, key), f"{section}.{key}").split("/")[0]

    def __call__(self, section: str, key: str) -> str:
        if (section, key) not in self.from_flags:
            return f"{self.path}: {section}.{key}" if self.path else f"{section}.{key}"
        flag = self.labels.get((section, key), f"{section}.{key}")
        positive, _, negative = flag.partition("/")  # a --x/--no-x pair: the one given
        return negative if negative and not self.flags[section][key] else positive


#: Where the shared checks' arguments (:mod:`twosphere_cli.studies.checks`) that are no
#: group are in a case.
_ARGUMENT_KEYS = {"method": ("solver", "method"), "model": ("solver", "model"),
                  "harmonics": ("solver", "harmonics"), "curves": ("sweep", "curves"),
                  "exact_delta": ("optimize", "exact_delta"), "R_a": ("power", "R_a"),
                  "S_a": ("power", "S_a"), "skip_invalid": ("swimmer", "skip_invalid")}


class _TypedNames:
    """The shared checks' :class:`~twosphere_cli.studies.checks.Names`: each argument by
    what the user typed, a group by its key (its unit for a swimmer in units, ``values``),
    the others by :data:`_ARGUMENT_KEYS` (``keys``: where they differ, ``R`` of
    navier-stokes)."""

    def __init__(self, name: _Names, values: dict, keys: Optional[dict] = None):
        self.name, self.values = name, values
        self.keys = {**_ARGUMENT_KEYS, **(keys or {})}

    def _key(self, argument: str) -> tuple[str, str]:
        return self.keys.get(argument) or _key_of(self.values, argument)

    def __call__(self, argument: str) -> str:
        return self.name(*self._key(argument))

    def label(self, argument: str) -> str:
        return self.name.label(*self._key(argument))


def _keys_of(document: dict) -> set[tuple[str, str]]:
    return {(section, key) for section, value in document.items() if isinstance(value, dict)
            for key in value}


def _check_applies(command: str, mode: str, document: dict, given: set, name: _Names) -> None:
    """Refuse every given key the command and mode do not use, saying why."""
    spec = COMMANDS[command].modes[mode]
    uses, reasons = spec.uses, spec.reasons
    # "[section.key]" in a phrase is the flag (or key) of that switch, "{over}" its value
    phrase = re.sub(r"\[(\w+)\.(\w+)\]", lambda m: name.label(*m.groups()), spec.phrase)
    phrase = phrase.format(command=command, over=document.get("sweep", {}).get("over", ""))
    for section, key in sorted(given):
        if (section, key) in uses:
            continue
        unit = (section == "swimmer" and key in UNIT_KEYS) or (
            section == "fluid" and key in FLUID_UNIT_KEYS)
        reason = (reasons.get((section, key)) or (reasons.get("units") if unit else None)
                  or reasons.get(section) or reasons.get("*"))
        if callable(reason):
            reason = reason()
        if reason is None:
            used = sorted({s for s, _ in uses})
            reason = f"{command} uses only the sections {', '.join(used)}"
        raise CaseError(f"{name(section, key)} does not apply {phrase}: {reason}")


#: The units each group is made of (for messages).
_UNITS_OF_GROUP = {"xi": ("b", "a"), "delta": ("d", "a"), "eps": ("f", "a"),
                   "R": ("a", "omega", "rho", "eta"), "sigma_a": ("rho_a", "rho"),
                   "sigma_b": ("rho_b", "rho")}


def _groups_from_units(document: dict, name: _Names, uses: frozenset) -> dict:
    """The groups of a swimmer and fluid in units, validated by :class:`Swimmer`.  A mode
    that searches ``R`` (``uses`` no ``fluid.R``) may leave ``omega`` out (``R`` is ``None``),
    one that chooses ``xi`` takes no ``b``; ``sweep --over sigma`` sets ``rho_b = rho_a``."""
    swimmer, fluid = document.get("swimmer", {}), document.get("fluid", {})
    frequency, chosen = "omega" in fluid, ("swimmer", "xi") not in uses
    # what the mode finds itself stands in the checks as a value that cannot fail them
    if ("fluid", "R") not in uses and not frequency:
        fluid = {**fluid, "omega": 1.0}
    if chosen:
        swimmer = {**swimmer, "b": 1e-9 * float(np.min(values_of(swimmer.get("a", 1.0))))}
    if "rho_a" in swimmer and (document.get("sweep", {}).get("over") == "sigma"
                               or ("swimmer", "rho_b") not in uses):
        swimmer = {**swimmer, "rho_b": swimmer["rho_a"]}
    missing = [k for k in ("a", "b", "d") if k not in swimmer]
    if missing:
        raise CaseError(f"a swimmer in units needs {', '.join('swimmer.' + k for k in missing)}"
                        f" ({', '.join('--' + k for k in missing)})")
    fluid_missing = [k for k in FLUID_UNIT_KEYS if k not in fluid]
    if fluid_missing:
        raise CaseError("a swimmer in units needs the fluid in units too: missing "
                        + ", ".join("fluid." + k for k in fluid_missing))
    units = {k: values_of(swimmer[k]) for k in UNIT_KEYS if k in swimmer}
    units.update({k: values_of(fluid[k]) for k in FLUID_UNIT_KEYS})
    # each list must map onto one group, so that lists still combine as an outer product
    for section, key in (("swimmer", "a"), ("fluid", "rho")):
        if units[key].ndim:
            raise CaseError(f"{name(section, key)} must be a single number (it enters several "
                            "groups)")
    if units["eta"].ndim and units["omega"].ndim:
        raise CaseError(f"{name('fluid', 'eta')} and {name('fluid', 'omega')} cannot both be "
                        "lists (both enter R)")
    densities_missing = [k for k in ("rho_a", "rho_b") if k not in swimmer]
    # two points bound every combination of the lists: each value at its least, and the
    # closest approach (f largest, d least, b largest); 0 for what is not given
    least = {k: float(np.min(v)) for k, v in units.items()}
    closest = {**least, "b": float(np.max(units["b"])), "f": float(np.max(units.get("f", 0)))}
    try:
        Swimmer.from_units(**{k: [least.get(k, 0.0), closest.get(k, 0.0)]
                              for k in (*UNIT_KEYS, *FLUID_UNIT_KEYS)})
    except ParameterError as error:  # overlapping points of --skip-invalid are rows with a note
        if "overlap" not in str(error):
            raise checks.renamed(error, _TypedNames(name, {})) from None
        if "f" in units and not swimmer.get("skip_invalid"):  # said in the user's units
            a, b, d = closest["a"], closest["b"], closest["d"]
            shown_f, shown_gap = distinct_digits(closest["f"], d - a - b)
            raise CaseError(f"the spheres overlap: f = {shown_f} > d - a - b = {shown_gap} "
                            f"(a = {a:g}, b = {b:g}, d = {d:g}); the stroke amplitude must "
                            "satisfy f <= d - a - b") from None
    if densities_missing:  # no silent massless spheres
        raise CaseError("a swimmer in units needs the sphere densities: missing "
                        + ", ".join("swimmer." + k for k in densities_missing)
                        + " (--rho-a, --rho-b; 0 for massless spheres)")
    a, rho, eta, omega = (units[k] for k in ("a", "rho", "eta", "omega"))
    inertialess = float(rho) == 0  # no fluid inertia: R = 0, the spheres' own inertia stays
    if inertialess and (eta.ndim or omega.ndim):
        raise CaseError(f"with {name('fluid', 'rho')} = 0 (no fluid inertia, R = 0) "
                        f"{name('fluid', 'eta')} and {name('fluid', 'omega')} must be single "
                        "numbers (both set the spheres' inertia, which R no longer carries)")
    with np.errstate(all="ignore"):  # an overflow is reported below, naming the flags
        out = dict(xi=units["b"] / a, delta=units["d"] / a, R=scale_number(a, omega, rho, eta),
                   sigma_a=units["rho_a"] / rho, sigma_b=units["rho_b"] / rho,
                   eps=units["f"] / a if "f" in units else None)
        if inertialess:  # sigma = rho_a/rho is infinite; the inertia is R_a, R_b
            out.update(R_a=scale_number(a, omega, units["rho_a"], eta),
                       R_b=scale_number(a, omega, units["rho_b"], eta))
    for group, keys in _UNITS_OF_GROUP.items():
        if inertialess and group in ("sigma_a", "sigma_b"):
            continue
        if out[group] is not None and not np.all(np.isfinite(out[group])):
            flags = ", ".join(name("fluid" if k in FLUID_UNIT_KEYS else "swimmer", k)
                              for k in keys)
            raise CaseError(f"{group} overflows double precision ({flags}): the units are too "
                            "far apart; rescale them")
    if not frequency:
        out["R"] = None
    if chosen:
        out["xi"] = None
    return {**out, "units": Units(a=float(a), rho=float(rho), eta=eta,
                                  omega=omega if frequency else None)}


def _groups_of(document: dict, name: _Names, uses: frozenset) -> dict:
    """The dimensionless groups the document gives (arrays, or None where absent)."""
    swimmer, fluid = document.get("swimmer", {}), document.get("fluid", {})
    units = [k for k in UNIT_KEYS if k in swimmer]
    groups = [k for k in GROUP_KEYS if k in swimmer]
    for section, key, other in (("swimmer", "eps", "f"), ("swimmer", "stroke", "eps"),
                                ("swimmer", "stroke", "f")):
        if key in document.get(section, {}) and other in document.get(section, {}):
            raise CaseError(f"{name(section, key)} and {name(section, other)} are mutually "
                            f"exclusive (swimmer.{key} and swimmer.{other}: give one)")
    fluid_units = [k for k in FLUID_UNIT_KEYS if k in fluid]
    if "R" in fluid and fluid_units:
        raise CaseError(f"{name('fluid', 'R')} and {name('fluid', fluid_units[0])} are mutually "
                        "exclusive (fluid.R, or fluid.eta, rho and omega)")
    if units and groups:  # the pair that gives one quantity twice, if there is one
        group, unit = next(((g, u) for g, u in _UNIT_OF.items() if g in groups and u in units),
                           (groups[0], units[0]))
        both = (f"both give {group} = {'/'.join(_UNITS_OF_GROUP[group])}"
                if _UNIT_OF.get(group) == unit else "are a group and a unit")
        raise CaseError(f"{name('swimmer', group)} and {name('swimmer', unit)} {both}: give "
                        "the swimmer as groups (--xi --delta --eps --sigma-a --sigma-b) or in "
                        "units (--a --b --d --f --rho-a --rho-b), not both")
    if units and "R" in fluid:
        raise CaseError(f"{name('fluid', 'R')} and {name('swimmer', units[0])}: a swimmer in "
                        "units takes the fluid in units (--eta --rho --omega), not the group R")
    if units:
        return _groups_from_units(document, name, uses)
    out: dict[str, Any] = {key: values_of(swimmer[key]) if key in swimmer else None
                           for key in GROUP_KEYS}
    if fluid_units and ("fluid", "R") not in uses:
        raise CaseError(f"{name('fluid', fluid_units[0])} applies here only with the swimmer in "
                        "units (--a --b --d --f --rho-a --rho-b), not as groups")
    if fluid_units:
        missing = [k for k in FLUID_UNIT_KEYS if k not in fluid]
        if missing:
            raise CaseError("fluid in units needs " + ", ".join("fluid." + k for k in missing))
        eta, rho, omega = (values_of(fluid[k]) for k in FLUID_UNIT_KEYS)
        for key, array in zip(FLUID_UNIT_KEYS, (eta, rho, omega)):
            checks.refuse_below(key, array, ">= 0" if key == "rho" else "> 0",
                                name=_TypedNames(name, {}))
        if sum(np.ndim(v) > 0 for v in (eta, rho, omega)) > 1:
            raise CaseError("at most one of fluid.eta, rho and omega can be a list (all three "
                            "enter R)")
        out["R"] = scale_number(1.0, omega, rho, eta)  # a = 1 in the groups
    else:
        out["R"] = values_of(fluid["R"]) if "R" in fluid else None
    out["units"] = None
    return out


#: The unit key that stands for a group when the swimmer is given in units.
_UNIT_OF = {group: UNIT_COLUMNS[group] for group in ("xi", "delta", "eps", "sigma_a", "sigma_b",
                                                   "R")}


def _key_of(values: dict, group: str) -> tuple[str, str]:
    """``(section, key)`` that gives ``group``: its unit for a swimmer in units."""
    key = _UNIT_OF.get(group, group) if values.get("units") is not None else group
    return ("fluid" if key in ("R", *FLUID_UNIT_KEYS) else "swimmer"), key


def _require(values: dict, keys) -> None:
    for key in keys:
        if values.get(key) is None:
            section, key = _key_of(values, key)
            flag = FLAG_NAMES[(section, key)]
            raise CaseError(f"missing {key}: give {flag} or {section}.{key} in the case file")


def solver_method(method, harmonics: Optional[int] = None) -> Method:
    """The method object a case's ``solver.method`` entry stands for (a name, or from
    Python an object), with the case's ``solver.harmonics`` where a named method takes it."""
    if isinstance(method, Method):
        return method
    takes = harmonics is not None and "harmonics" in METHODS[method].option_names()
    return resolve_method(method, **({"harmonics": harmonics} if takes else {}))


def check_point_memory(method: Method, name: "_Names") -> None:
    """Refuse a method whose one point needs more than the memory budget, naming the
    option that sets it (:attr:`Method.memory_option`) and its largest value that fits."""
    budget = chunks.memory_budget()
    option = method.memory_option
    label = (name("solver", option) if (("solver", option) in name.from_flags
                                        or option == "harmonics") else option)
    label = label if label.startswith("--") else f"{label} ="
    what = f"--method {method.name}" + (f" with {label} {getattr(method, option)}"
                                        if option else "")
    try:
        chunks.check_memory(method.bytes_per_point(), 1, budget, what)
    except chunks.MemoryLimitError as error:
        if not option:
            raise
        # the largest value below the given one that fits (the memory grows with it)
        low = bisect.bisect_right(range(1, int(getattr(method, option))), budget, key=lambda
                                  value: dataclasses.replace(method, **{option: value})
                                  .bytes_per_point())
        advice = f"use {label} {low} or less" if low else f"lower {label}"
        raise chunks.MemoryLimitError(f"{error}; {advice}") from None


def _check_points(document: dict, force: bool, name: "_Names") -> None:
    """Refuse more than :data:`MAX_POINTS` evaluations before any array is made: the outer
    product of the value lists times the models, methods and laws (``exact_delta`` stands
    in for ``delta`` of the costly methods; ``--pairs`` pair S_a with R_a)."""
    sizes = {(section, key): _spec_size(value) for section, kinds in SCHEMA.items()
             if isinstance(kinds, dict) for key, value in document.get(section, {}).items()
             if kinds.get(key) is NUMBER}
    if document.get("power", {}).get("grid") is False:
        sizes.pop(("power", "S_a"), None)
    exact_delta = sizes.pop(("optimize", "exact_delta"), None)
    solver = document.get("solver", {})
    models = len(solver.get("model", [None]))
    methods = solver.get("method", [None])
    laws = sum(c in LAWS for c in document.get("sweep", {}).get("curves", ()))
    grid = math.prod(sizes.values())
    total = grid * (models * len(methods) + laws)
    if exact_delta is not None:  # the exact and harmonics optima at their own delta values
        costly = sum(m != "first-harmonic" for m in methods)
        total += grid // sizes.get(("swimmer", "delta"), 1) * exact_delta * models * costly
        total -= grid * models * costly
        sizes[("optimize", "exact_delta")] = exact_delta
    if total > MAX_POINTS and not force:
        lists = [f"{name(*key)} ({size:,})" for key, size in sizes.items() if size > 1]
        where = f" from {', '.join(lists)}" if lists else ""
        raise CaseError(f"{total:,} evaluations{where} are more than {MAX_POINTS:,}; narrow "
                        "the ranges or pass --force")


def _check_name(output: dict, name: _Names) -> None:
    """``output.name`` (:func:`twosphere_cli.output.check_file_name`) and ``output.dir``."""
    try:
        check_file_name(output["name"])
    except OutputError as error:
        raise CaseError(f"{name('output', 'name')}: {error}") from None
    directory = output.get("dir")
    if directory is not None and "\x00" in directory:
        raise CaseError(f"{name('output', 'dir')} contains a NUL character")
    for part in pathlib.Path(directory or ".").parts:
        if len(part.encode("utf-8", "surrogateescape")) > NAME_MAX:
            raise CaseError(f"{name('output', 'dir')}: a directory name of "
                            f"{len(part.encode('utf-8', 'surrogateescape'))} bytes is longer "
                            f"than the file system allows ({NAME_MAX} bytes)")


def locate_style(style: str, case_path=None) -> str:
    """A style file as an absolute path (relative to the case file naming it, else to the
    working directory), so the written case finds it; anything else is returned as it is."""
    if style in style_names():
        return style
    located = pathlib.Path(style).expanduser()
    if not located.is_absolute() and case_path is not None:
        located = pathlib.Path(case_path).parent / located
    return str(located.resolve()) if located.is_file() else style


def check_style(style: str, label: str = "--style") -> None:
    """Refuse what is no shipped style's name or readable style file (``label``: the flag)."""
    try:
        style_path(style)
    except ValueError as error:
        raise CaseError(f"{label}: {error}") from None
    problem = style_draw_problem(style)
    if problem:
        raise CaseError(f"{label}: style {style!r}: {problem}")


def _math_error(text: str):
    """Why matplotlib's math text cannot typeset ``text`` (``None`` if it can), checked in
    every style (the paper style hides titles, the talk style draws them)."""
    if "$" not in text:
        return None
    if (text.count("$") - text.count(r"\$")) % 2 == 1:
        return "has an unpaired '$' (math text is written between two $)"
    from matplotlib.mathtext import MathTextParser

    try:
        MathTextParser("path").parse(text)
    except ValueError as error:
        where = " ".join(line.strip() for line in str(error).splitlines() if line.strip())
        return f"is not valid math text ({where})"
    return None


def _settings(section: Optional[str], document: dict) -> dict:
    """The command's own section, value specs as arrays."""
    return {key: values_of(value) if SCHEMA[section].get(key) is NUMBER else value
            for key, value in document.get(section, {}).items()} if section else {}


def resolve(command: str, path=None, flags: Optional[dict] = None, *, force: bool = False,
            version: str = "", labels: Optional[dict] = None) -> Case:
    """Resolve a case file and flags into one :class:`Case` for ``command`` (or an alias).

    ``flags`` is shaped like a case document (``{"swimmer": {"xi": 0.5}}``); ``labels`` name
    its keys in messages (default :data:`FLAG_NAMES`; the Python API passes its argument
    names); ``force`` allows more than :data:`MAX_POINTS` points; ``version`` is recorded.
    Anything the user can correct raises :class:`CaseError` naming the key or flag.
    """
    command = canonical_command(command)
    if command not in COMMANDS:
        raise CaseError(f"unknown command {command!r}; known: {', '.join(COMMANDS)}")
    source = str(path) if path is not None else "flags"
    from_file = load_case(path) if path is not None else {}
    if "command" in from_file and canonical_command(from_file["command"]) != command:
        raise CaseError(f"{path}: command = {from_file['command']!r} but this is "
                        f"'twosphere {command}'")
    from_flags = parse_case(flags or {}, "flags", FLAG_NAMES if labels is None else labels)
    name = _Names(source if path is not None else None, from_flags, labels)
    _check_units_replaced(from_file, from_flags, name, command)
    user = merge(_without_alternatives(from_file, from_flags), from_flags)
    spec = COMMANDS[command]
    mode = spec.mode_of(user)
    declared, given = spec.modes[mode], _keys_of(user)
    document = merge(_without_alternatives(declared.defaults(user), user), user)
    _check_applies(command, mode, document, given, name)
    document["command"] = command
    stem = (pathlib.Path(path).stem if path is not None
            else declared.name(document) if declared.name else command)
    output = document.setdefault("output", {})
    draws = ("output", "figure") in declared.uses
    prints_only = ("output", "figure") not in spec.uses()  # velocity
    if not prints_only:
        output.setdefault("dir", "outputs")
    if output.get("dir") is not None:  # velocity without --out writes nothing: no name
        output.setdefault("name", stem)
    if draws:
        output.setdefault("figure", True)
        if output["figure"]:
            output.setdefault("figure_formats", ["png"])
            document.setdefault("figure", {}).setdefault("style", DEFAULT_STYLE)
            document["figure"]["style"] = locate_style(
                document["figure"]["style"],
                None if ("figure", "style") in name.from_flags else path)
            check_style(document["figure"]["style"], name("figure", "style"))
        else:  # what only a figure uses is refused, as a command's unused keys are
            off_by_flag = ("output", "figure") in name.from_flags
            refused = name.from_flags if off_by_flag else given
            for section, key in sorted(refused):
                if section == "figure" or (section, key) == ("output", "figure_formats"):
                    raise CaseError(f"{name(section, key)} does not apply with "
                                    f"{'--no-figure' if off_by_flag else 'output.figure = false'}"
                                    ": no figure is drawn")
            # --no-figure over a case file that draws: its figure settings go with it
            document.pop("figure", None)
            output.pop("figure_formats", None)
    if prints_only and output.get("dir") is None and ("output", "name") in given:
        raise CaseError(f"{name('output', 'name')} needs --out: {command} prints only, unless "
                        "--out (output.dir) says where to write")
    if "name" in output:
        _check_name(output, name)
    for section, key in ((None, "title"), ("figure", "annotation")):
        text = document.get(section, {}).get(key) if section else document.get(key)
        problem = _math_error(text) if text is not None else None
        if problem:
            where = name(section, key) if section else f"{source}: {key}"
            raise CaseError(f"{where} = {text!r} {problem}")
    document["twosphere_version"] = version or document.get("twosphere_version", "")
    solver = document.get("solver", {})
    if ("sweep", "curves") in given and ("solver", "method") not in given:
        # the curves name the methods to compute (--curve exact --curve asymptotic)
        solver["method"] = [c for c in document["sweep"]["curves"] if c in METHODS] or [
            "first-harmonic"]
    methods = tuple(solver.get("method", ()))
    checks.harmonics_applies(solver.get("harmonics"), methods, _TypedNames(name, {}))
    if "harmonics" in methods:
        solver.setdefault("harmonics", 8)
    for method in methods:  # one point must fit in memory (chunks are sized to fit)
        check_point_memory(solver_method(method, solver.get("harmonics")), name)
    _check_points(document, force, name)
    swimmer = {("swimmer", "xi"), ("swimmer", "delta")} & declared.uses
    values = _groups_of(document, name, declared.uses) if swimmer else {}
    settings = _settings(spec.section, document)
    if "R_a" in values and not declared.inertialess:
        takers = [c for c, other in COMMANDS.items()
                  if any(m.inertialess for m in other.modes.values())]
        raise CaseError(f"{name('fluid', 'rho')} = 0 (no fluid inertia) is taken by "
                        f"{', '.join(takers)} only; {command} works with "
                        "R = a^2 omega rho/eta > 0")
    _check_mode(declared, _Checking(document, values, settings, name, given))
    return Case(command=command, mode=mode, document=document,
                values={k: v for k, v in values.items() if k != "units"},
                units=values.get("units"), settings=settings,
                output=Output(dir=output.get("dir"), name=output.get("name", stem),
                              figure=output.get("figure", False),
                              figure_formats=tuple(output.get("figure_formats", ()))))


def _check_mode(mode: "Mode", c: "_Checking") -> None:
    """The checks its spec declares: the figure's quantity, the groups needed and single,
    their ranges and no-overlap rule, then the mode's own ``check``."""
    quantity = c.document.get("figure", {}).get("quantity")
    drawn, also = mode.drawn(c.document), mode.also
    if quantity is not None and drawn and quantity not in drawn + also:
        raise CaseError(f"{c.name('figure', 'quantity')} = {quantity!r} is not drawn here; "
                        f"allowed: {', '.join(drawn + also)}")
    _require(c.values, mode.needs)
    if mode.single:
        checks.single(c.values, mode.single, c.arguments())
    if c.values:
        skip = mode.grid and c.document.get("swimmer", {}).get("skip_invalid", False)
        checks.groups(c.values, c.arguments(), skip, grid=mode.grid)
    if mode.check:
        mode.check(c)


# --------------------------------------------------------------------------- the commands
def _keys(section: str, *keys: str) -> frozenset:
    return frozenset((section, key) for key in keys)


def _with_units(keys: frozenset, frequency: bool = False) -> frozenset:
    """``keys`` with, for a swimmer in units, their units (:data:`_UNIT_OF`), ``a``, ``eta``,
    ``rho`` (and ``omega`` with ``frequency``: a mode that otherwise searches ``R``)."""
    units = {("fluid" if _UNIT_OF[k] == "omega" else "swimmer", _UNIT_OF[k])
             for _, k in keys if k in _UNIT_OF}
    return keys | units | _keys("swimmer", "a") | _keys(
        "fluid", "eta", "rho", *(("omega",) if frequency else ()))


_SWIMMER_ALL = (_keys("swimmer", *GROUP_KEYS, *UNIT_KEYS, "skip_invalid")
                | _keys("fluid", "R", *FLUID_UNIT_KEYS))
_SOLVER = _keys("solver", "model", "method", "harmonics")
_FILES = _keys("output", "dir", "name")
_DRAWN = _FILES | _keys("output", "figure", "figure_formats") | _keys(
    "figure", "xscale", "yscale", "xlim", "ylim", "style", "annotation")
#: What figures of curves drawn as markers read (not surfaces, not Fig. 1's lines).
_MARKERS = _DRAWN | _keys("figure", "markevery")
_QUANTITY = _keys("figure", "quantity")
_MODEL = _keys("solver", "model")
_OSEEN = {"model": ["oseen-dipole"]}
_SOLVER_DEFAULTS = {**_OSEEN, "method": ["first-harmonic"]}
_DENSITIES = {"sigma_a": 1.0, "sigma_b": 1.0}
_GROUPS_DEFAULTS = {"swimmer": _DENSITIES, "solver": _SOLVER_DEFAULTS}  # copied by merge


def _log_range(start, stop, num):
    return {"start": start, "stop": stop, "num": num, "spacing": "log"}


def _on(section: str, key: str):
    """A mode's ``when``: the switch ``section.key`` is on (``--solve``, ``--table1``)."""
    return lambda document: bool(document.get(section, {}).get(key))


def _table1_fixes() -> str:
    """What Table I fixes (from the package's published values)."""
    table = published.table1()
    fixed = ", ".join(f"{key} = {value:g}" for key, value in table.parameters().items())
    return (f"Table I fixes {fixed}, the {table.model} model, both methods and its "
            f"{len(table.rows)} (R_a, S_a) points")


@dataclasses.dataclass(frozen=True)
class Mode:
    """One way a command runs.

    ``uses``: the case keys it reads; any other key given is refused with a reason from
    data/commands.toml (by key, ``"units"``, section or ``"*"``; ``reasons`` here: functions
    giving one), ``phrase`` naming the mode.  ``defaults``: a document, or a function of the
    user's.  ``when(user)``: the mode runs (else the command's mode without ``when``).
    ``needs``: the groups required; ``single``: ``(why, *groups)`` that must be one number;
    ``grid``: ``--skip-invalid`` may skip points; ``check(c)``: its own checks;
    ``inertialess``: takes ``rho = 0``.  ``drawn(doc)``: the quantities drawn by default,
    ``also`` the others ``figure.quantity`` may choose; ``name(doc)``: the files' base name
    without a case file (default the command's).
    """

    uses: frozenset
    defaults: Callable[[dict], dict]  # or a dict: the same whatever the user gives
    reasons: dict = dataclasses.field(default_factory=dict)
    phrase: str = "to {command}"
    when: Optional[Callable[[dict], bool]] = None
    needs: tuple = ()
    single: tuple = ()
    grid: bool = False
    check: Optional[Callable[["_Checking"], None]] = None
    inertialess: bool = False
    drawn: Callable[[dict], tuple] = lambda document: ()
    also: tuple = ()
    name: Optional[Callable[[dict], str]] = None

    def __post_init__(self) -> None:  # a dict: the function giving it
        if isinstance(self.defaults, dict):
            object.__setattr__(self, "defaults", lambda user, fixed=self.defaults: fixed)


@dataclasses.dataclass(frozen=True)
class CommandSpec:
    """A command, declared once: its modes, its own settings' section, whether it takes
    ``--jobs``/``--scheduler`` (``parallel``) and ``--force``.  Its flags are those of the keys
    its modes read and of ``refused``: keys users type that no mode reads (hidden in
    ``--help``, refused with the reason); its recipe is ``twosphere_cli.runs.RECIPES[name]``."""

    name: str
    modes: dict
    section: Optional[str] = None
    aliases: tuple = ()
    parallel: bool = False
    force: bool = True
    refused: frozenset = frozenset()

    @property
    def help(self) -> str:
        """Its ``--help`` text (data/commands.toml)."""
        return _TEXTS["help"][self.name]

    def mode_of(self, document: dict) -> str:
        fallback = next(name for name, mode in self.modes.items() if mode.when is None)
        return next((name for name, mode in self.modes.items()
                     if mode.when is not None and mode.when(document)), fallback)

    def __post_init__(self) -> None:  # the modes' reasons given as data (data/commands.toml)
        texts = _TEXTS["reasons"].get(self.name, {})
        for name, mode in self.modes.items():
            reasons = {tuple(key.split(".")) if "." in key else key: text
                       for keys, text in texts.get(name, {}).items() for key in keys.split()}
            self.modes[name] = dataclasses.replace(mode, reasons={**reasons, **mode.reasons})

    def uses(self) -> frozenset:
        """Every key some mode reads: the command's flags (and those of :attr:`refused`)."""
        return frozenset().union(*(mode.uses for mode in self.modes.values()))

    def hidden(self) -> frozenset:
        """The keys of ``refused`` that no mode reads: flags kept out of ``--help``."""
        return self.refused - self.uses()


@dataclasses.dataclass
class _Checking(_Solver):
    """What a mode's checks look at."""

    document: dict
    values: dict
    settings: dict
    name: "_Names"
    given: set

    def arguments(self, **keys) -> _TypedNames:
        """The shared checks' names of this case's keys (``keys``: where they differ)."""
        return _TypedNames(self.name, self.values, keys)


def _check_sweep_R(c: _Checking) -> None:
    if np.ndim(c.values["R"]) == 0:
        raise CaseError(f"sweep-R needs a range or list of R ({c.name('fluid', 'R')}, e.g. "
                        "--R 0.01:100:121:log)")
    checks.curves_computed(c.document.get("sweep", {}).get("curves"), c.methods, LAWS,
                           c.arguments())


def _check_sweep_over(c: _Checking) -> None:
    over, name = c.document["sweep"]["over"], c.name
    key = "sigma_a" if over == "sigma" else over
    for density in ("sigma_b", "rho_b"):
        if over == "sigma" and ("swimmer", density) in c.given:
            raise CaseError(f"{name('swimmer', density)} does not apply with "
                            f"{name.label('sweep', 'over')} sigma: sigma_b = sigma_a there")
    if np.ndim(c.values[key]) == 0:
        section, unit = _key_of(c.values, key)
        raise CaseError(f"sweep --over {over} needs a range or list of {unit} "
                        f"({name(section, unit)})")
    units = c.values.get("units")
    if units is not None and np.ndim(units.eta):
        raise CaseError(f"{name('fluid', 'eta')} must be a single number: the peak is searched "
                        "over the frequency at one viscosity")


def _check_optimize(c: _Checking) -> None:
    name = c.name
    units = c.values.get("units")
    if units is not None and units.omega is None and np.ndim(units.eta):
        raise CaseError(f"{name('fluid', 'eta')} must be a single number without "
                        f"{name.label('fluid', 'omega')}: the best frequency is searched at "
                        "one viscosity")
    if c.values.get("R") is not None:  # at a given frequency: the optimum over xi alone
        if "exact_delta" in c.settings:
            raise CaseError(f"{name('optimize', 'exact_delta')} does not apply with "
                            f"{name('fluid', 'omega')}: the optimum at a given frequency takes "
                            f"the delta values of {name.label('swimmer', 'd')} for every method")
        checks.single(c.values, AT_R_ONE, c.arguments())
    checks.optimum(c.values["delta"], methods=c.methods, eps=c.values.get("eps"),
                   stroke=c.document.get("swimmer", {}).get("stroke"),
                   small_amplitude=c.document["optimize"].get("small_amplitude", False),
                   exact_delta=c.settings.get("exact_delta"), name=c.arguments())


def _check_expand(c: _Checking) -> None:
    values, name = c.values, c.name
    if values.get("eps") is None:  # default: up to nine tenths of contact
        checks.apart_at_rest(values["xi"], values["delta"], c.arguments())
        start, stop, num = expansion_eps_range(values["xi"], values["delta"])
        # written as given (f = eps a for a swimmer in units): NAME.case.toml runs again
        length = 1.0 if values.get("units") is None else values["units"].a
        spec = {"start": start * length, "stop": stop * length, "num": num, "spacing": "linear"}
        c.document["swimmer"][_key_of(values, "eps")[1]] = spec
        values["eps"] = values_of(spec) / length
    elif np.ndim(values["eps"]) == 0:
        raise CaseError(f"expand needs a range or list of eps "
                        f"({name(*_key_of(values, 'eps'))}): it draws V^(1)(eps)")
    checks.one_model(c.models, EXPAND_ONE_MODEL, c.arguments())


def _check_power(c: _Checking) -> None:
    if c.values.get("units") is not None:  # R_a = a^2 omega rho_a/eta, S_a = rho/rho_a
        _require(c.values, ("R",))
        _given_with_units(c, ("power", "R_a"), ("power", "S_a"))
        if ("power", "grid") in c.given and not c.settings["grid"]:
            raise CaseError(f"{c.name('power', 'grid')} does not apply with the swimmer in "
                            "units: every (omega or eta, rho_a) given is computed (--grid)")
        # every (omega or eta, rho_a): R_a depends on both, so the points are pairs
        R, sigma_a = np.meshgrid(np.atleast_1d(c.values["R"]),
                                 np.atleast_1d(c.values["sigma_a"]))
        c.settings.update(R_a=(R * sigma_a).ravel(), S_a=(1 / sigma_a).ravel(), grid=False)
    checks.power_grid(c.settings["R_a"], c.settings["S_a"], c.settings["grid"],
                      c.arguments())


def _check_relaxation(c: _Checking) -> None:
    for key, value in c.settings.items():
        if key != "omega" and np.ndim(value):
            raise CaseError(f"relaxation.{key} must be a single number")
        # Eqs. 4.12-4.13 square gamma and omega and multiply three values: keep each within
        # 1e100 so that no product overflows double precision
        largest = float(np.max(np.abs(value)))
        if largest > RELAXATION_MAX:
            raise CaseError(f"relaxation.{key} = {largest:g} is too large; its magnitude must "
                            f"be at most {RELAXATION_MAX:g} (Eqs. 4.12-4.13 square it, which "
                            "overflows double precision)")


def _given_with_units(c: _Checking, *keys) -> None:
    """Refuse the groups' own settings ``keys`` beside a swimmer in units."""
    for section, key in keys:
        if (section, key) in c.given:
            raise CaseError(f"{c.name(section, key)} does not apply with the swimmer in units: "
                            f"{key} follows from the units (--a --rho-a --eta --rho --omega)")


def _check_massive(c: _Checking) -> None:
    for key in ("sigma_a", "sigma_b"):
        checks.refuse_below(key, c.values[key], "> 0", " (the solver takes spheres with mass)",
                            c.arguments())


def _check_navier_stokes_optimum(c: _Checking) -> None:
    units, name = c.values.get("units"), c.name
    if units is not None and np.ndim(units.eta):
        raise CaseError(f"{name('fluid', 'eta')} must be a single number: the optimum "
                        "searches the frequency at one viscosity")
    _check_massive(c)
    if float(c.values["delta"]) <= 1.2:
        raise CaseError(f"delta = {float(c.values['delta']):g} is not allowed; "
                        f"{name(*_key_of(c.values, 'delta'))} must exceed 1.2 (the search "
                        "spans xi = 0.1 .. min(0.95, delta - 1.05))")


def _check_navier_stokes(c: _Checking) -> None:
    if c.values.get("units") is not None:  # R of the units (scale_number)
        _require(c.values, ("R",))
        _given_with_units(c, ("navier_stokes", "R"))
        c.settings["R"] = np.atleast_1d(c.values["R"])
    checks.refuse_below("R", c.settings["R"], "> 0", COMPARISON_R_WHY,
                        c.arguments(R=("navier_stokes", "R")))
    if not c.values:  # the comparison with the shipped data
        return
    _check_massive(c)
    checks.apart_at_rest(c.values["xi"], c.values["delta"], c.arguments())


def _solver_swimmer() -> dict:
    """The first shipped Navier-Stokes series' swimmer, so that its data check the solver."""
    series = navier_stokes_document()["series"][0]
    return {key: float(series[key]) for key in ("xi", "delta", "sigma_a", "sigma_b")}


_ONE_PAIR = ("optimize-xi draws xi_x(delta) for one pair of densities", "sigma_a", "sigma_b")


def _dimensional(document: dict, quantities: tuple) -> tuple:
    """The quantities drawn, dimensional (``R_x -> omega_x``) for a swimmer in units."""
    if "a" not in document.get("swimmer", {}):
        return quantities
    return tuple(q if q == "xi_x" else UNIT_COLUMNS.get(q, q) for q in quantities)


def _groups_swimmer(user: dict) -> dict:
    """The default densities; ``--over sigma`` sets sigma_b = sigma_a itself."""
    over_sigma = user.get("sweep", {}).get("over") == "sigma"
    return {**_GROUPS_DEFAULTS, "swimmer": {"sigma_a": 1.0} if over_sigma else _DENSITIES}


COMMANDS: dict[str, CommandSpec] = {spec.name: spec for spec in (
    CommandSpec("velocity", parallel=True, modes={"grid": Mode(
        _SWIMMER_ALL | _SOLVER | _FILES, _GROUPS_DEFAULTS, grid=True,
        needs=("xi", "delta", "eps", "R"), inertialess=True)}),
    CommandSpec("sweep-R", aliases=("sweep",), section="sweep", parallel=True, modes={
        "over-R": Mode(
            _SWIMMER_ALL | _SOLVER | _MARKERS | _keys("sweep", "over", "curves"),
            {**_GROUPS_DEFAULTS, "sweep": {"over": "R"},
             "fluid": {"R": _log_range(0.01, 100.0, 121)}},
            phrase="to sweep-R over R", grid=True, needs=("xi", "delta", "eps", "R"),
            check=_check_sweep_R),
        "over-group": Mode(
            _with_units(_keys("swimmer", *GROUP_KEYS, "skip_invalid")) | _SOLVER | _MARKERS
            | _keys("sweep", "over", "find") | _QUANTITY,
            _groups_swimmer, phrase="with [sweep.over] {over}", grid=True,
            needs=("xi", "delta", "eps"), check=_check_sweep_over,
            name=lambda d: f"sweep-{d['sweep']['over']}",
            when=lambda d: d.get("sweep", {}).get("over", "R") != "R",
            drawn=lambda d: _dimensional(d, ("R_rev",) if d.get("sweep", {}).get(
                "find") == "reversal" else ("R_x", "V_x")))}),
    CommandSpec(
        "optimize-xi", aliases=("optimize",), section="optimize",
        refused=_keys("swimmer", "xi", "b"), modes={  # typed by users: refused with the reason
            "large-amplitude": Mode(
                _with_units(_keys("swimmer", "delta", "sigma_a", "sigma_b", "eps", "stroke"),
                            frequency=True) | _SOLVER | _MARKERS | _QUANTITY
                | _keys("optimize", "small_amplitude", "exact_delta"),
                {"swimmer": {**_DENSITIES, "stroke": "d-2a"}, "solver": _SOLVER_DEFAULTS,
                 "optimize": {"small_amplitude": False}},
                drawn=lambda d: ("xi_x", "mean_speed") if "omega" in d.get("fluid", {}) else
                _dimensional(d, ("xi_x", "R_xx", "V_xx")), needs=("delta",), single=_ONE_PAIR,
                check=_check_optimize),
            "small-amplitude": Mode(
                _with_units(_keys("swimmer", "delta", "sigma_a", "sigma_b")) | _MODEL | _MARKERS
                | _keys("optimize", "small_amplitude") | _QUANTITY,
                {"swimmer": _DENSITIES, "solver": _OSEEN, "optimize": {"small_amplitude": True}},
                phrase="with [optimize.small_amplitude]",
                drawn=lambda d: ("xi_x", "V_2xx_per_eps2"), also=("R_2xx", "omega_2xx"),
                when=_on("optimize", "small_amplitude"), needs=("delta",), single=_ONE_PAIR,
                check=_check_optimize)}),
    CommandSpec("expand", force=False, modes={"expansion": Mode(
        _keys("swimmer", *GROUP_KEYS, *UNIT_KEYS) | _keys("fluid", "R", *FLUID_UNIT_KEYS)
        | _MODEL | _MARKERS, {"swimmer": _DENSITIES, "solver": _OSEEN},
        needs=("xi", "delta", "R"), check=_check_expand, single=EXPAND_ONE)}),
    CommandSpec("power", section="power", refused=_keys("swimmer", "rho_b"), modes={
        "grid": Mode(  # by default Table I's swimmer (Sec. VIII)
            _with_units(_keys("swimmer", "xi", "delta", "eps"), frequency=True)
            | _keys("swimmer", "rho_a") | _SOLVER | _DRAWN | _QUANTITY
            | _keys("power", "R_a", "S_a", "grid", "table1"),
            lambda user: {"swimmer": published.table1().parameters(),  # read when used
                          "solver": {**_OSEEN, "method": ["first-harmonic", "exact"]},
                          "power": {"R_a": _log_range(*POWER_R_A_RANGE),
                                    "S_a": _log_range(*POWER_S_A_RANGE), "grid": True}},
            drawn=lambda d: _dimensional(d, ("D_hat",)), also=("V", "L"), check=_check_power,
            single=POWER_ONE),
        "table1": Mode(
            _FILES | _keys("power", "table1"), {"power": {"table1": True}},
            phrase="with [power.table1]", when=_on("power", "table1"),
            reasons={"*": _table1_fixes})}),
    CommandSpec("relaxation", section="relaxation", force=False, modes={"relaxation": Mode(
        _keys("relaxation", "omega", "chi0", "gamma", "chi02", "gamma2") | _DRAWN,
        {"relaxation": {"omega": _log_range(0.01, 1000.0, 241), "chi0": 1.0, "gamma": 1.0,
                        "chi02": -1.0, "gamma2": 10.0}},
        check=_check_relaxation)}),
    CommandSpec(
        "navier-stokes", section="navier_stokes", force=False,
        # typed by users who expect them (--eps 1, --method exact): refused with the reason
        refused=(_keys("swimmer", "eps", "stroke", *UNIT_KEYS) | _keys("fluid", *FLUID_UNIT_KEYS)
                 | _keys("solver", "method", "harmonics")),
        modes={
            "comparison": Mode(
                _MODEL | _MARKERS | _keys("navier_stokes", "R", "solve"),
                {"solver": {"model": list(MEASURED_MODELS)},
                 "navier_stokes": {"R": _log_range(*CURVE_R_RANGE)}},
                check=_check_navier_stokes),
            "solve": Mode(
                _with_units(_keys("swimmer", "xi", "delta", "sigma_a", "sigma_b"), frequency=True)
                | _MARKERS | _keys("navier_stokes", "R", "solve"),
                lambda user: {"swimmer": _solver_swimmer(),  # read when used
                              "navier_stokes": {"R": [1.0, 10.0, 100.0], "solve": True}},
                phrase="with [navier_stokes.solve]", when=_on("navier_stokes", "solve"),
                single=("the solver computes v2(R) of one swimmer a run", "xi", "delta",
                        "sigma_a", "sigma_b"), check=_check_navier_stokes),
            "optimum": Mode(
                _with_units(_keys("swimmer", "delta", "sigma_a", "sigma_b"))
                | _MODEL | _keys("navier_stokes", "optimum") | _FILES,
                lambda user: {"swimmer": {k: v for k, v in _solver_swimmer().items()
                                          if k != "xi"},
                              "solver": {"model": list(MEASURED_MODELS)},
                              "navier_stokes": {"optimum": True}},
                phrase="with [navier_stokes.optimum]", when=_on("navier_stokes", "optimum"),
                single=("the optimum is of one delta and pair of densities a run", "delta",
                        "sigma_a", "sigma_b"), check=_check_navier_stokes_optimum)}),
)}
#: Aliases of the commands.
ALIASES = {alias: spec.name for spec in COMMANDS.values() for alias in spec.aliases}


def canonical_command(name: str) -> str:
    return ALIASES.get(name, name)


def figure_quantities(command: str, mode: str, document: dict):
    """``(drawn, also)``: what a mode draws by default (a figure each) and what else
    ``figure.quantity`` may choose; ``((), ())`` where it draws one figure of its own."""
    spec = COMMANDS[command].modes[mode]
    return spec.drawn(document), spec.also
