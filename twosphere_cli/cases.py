"""TOML case files: the schema, loading, and resolution into one typed :class:`Case`.

A case says what to compute.  Every value may come from a case file or from a flag (flags
win), on top of the command's defaults; :func:`resolve` merges the three levels in one place,
validates every value, refuses every key or flag that the command (or its mode) does not
use, and returns a :class:`Case` whose ``document`` is exactly what runs (defaults filled in,
package version recorded).  That document is written beside the outputs as
``NAME.case.toml``, so re-running it reproduces the result.

Schema (every section and key optional; which keys a command uses is in :data:`USES`)::

    command = "sweep-R"              # the subcommand the case is for
    title = "Fig. 5"

    [swimmer]                        # groups ...
    xi = 0.5                         # b/a
    delta = 3.5                      # d/a
    eps = 2.0                        # f/a   (optimize-xi: or stroke = "d-2a" | "d-a-b")
    sigma_a = 1.0                    # rho_a/rho
    sigma_b = 1.0                    # rho_b/rho
    # ... or units: a, b, d, f, rho_a, rho_b (with [fluid] eta, rho, omega)

    [fluid]
    R = { start = 0.01, stop = 100, num = 121, spacing = "log" }   # or eta, rho, omega

    [solver]
    model = ["oseen-dipole"]         # oseen | oseen-star | oseen-dipole
    method = ["exact", "first-harmonic"]
    harmonics = 8                    # only with method "harmonics"

    [sweep]                          # sweep-R
    over = "R"                       # or eps, xi, delta, sigma_a, sigma_b, sigma: R_x, V_x
    curves = ["exact", "first-harmonic", "asymptotic", "hubert"]   # V(R) curves (over R)
    find = "peak"                    # with over != R: the peak R_x, V_x, or "reversal": R_rev

    [optimize]                       # optimize-xi: over xi and R at each swimmer.delta,
    small_amplitude = false          # with swimmer.stroke (default "d-2a") or swimmer.eps
    exact_delta = { start = 2.25, stop = 10, num = 40 }   # the exact (and harmonics) optimum
                                     # at these delta instead (it costs ~1000 solves a point)

    [power]                          # power
    R_a = [0.1, 1, 10, 100]
    S_a = [1, 2]
    grid = true                      # outer product (true) or pairs in order (false)
    table1 = false                   # the paper's Table I (fixes everything else)

    [relaxation]                     # relaxation (Fig. 1): Eqs. (4.12), (4.13) as printed
    omega = { start = 0.01, stop = 1000, num = 241, spacing = "log" }
    chi0 = 1.0
    gamma = 1.0
    chi02 = -1.0
    gamma2 = 10.0

    [navier_stokes]                  # navier-stokes: the models beside the shipped data
    R = { start = 0.05, stop = 1000, num = 121, spacing = "log" }   # the model curves

    [figure]
    quantity = "R_x"                 # which quantity a one-figure case draws
    xscale = "log"
    yscale = "linear"                # linear | log | symlog (signed, log-like)
    style = "paper"                  # paper (default) | talk | a path to a .mplstyle file
    annotation = '$a = 8$, $b = 5$'   # a line of (math) text under the fixed parameters

    [output]
    dir = "outputs"
    name = "fig05"
    figure = true
    figure_formats = ["png"]

A numeric value is a number, a list of numbers, or a range ``{start, stop, num,
spacing = "linear" | "log"}``; on the command line ``2``, ``0.5,1,2`` or
``0.01:100:121:log``.  Several array values combine as an outer product.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import os
import pathlib
import stat
import tomllib
from typing import Any, Optional

import numpy as np
import tomli_w

from . import published
from .errors import UserError
from .params import distinct_digits, overlapping
from .physics.models import MODELS
from .solvers import METHODS
from .solvers.harmonic_balance import MAX_ORDER

__all__ = [
    "CaseError",
    "Case",
    "Output",
    "FigureOptions",
    "SCHEMA",
    "USES",
    "COMMANDS",
    "ALIASES",
    "CURVES",
    "SWEEP_VARIABLES",
    "FLAG_NAMES",
    "resolve",
    "command_of",
    "check_style",
    "locate_style",
    "load_case",
    "parse_case",
    "parse_flag_value",
    "values_of",
    "dump_case",
    "MAX_POINTS",
    "MAX_CASE_BYTES",
]

#: Curves ``sweep-R`` can draw: the three methods and the two small-amplitude laws.
CURVES = ("exact", "first-harmonic", "harmonics", "asymptotic", "hubert")
LAWS = ("asymptotic", "hubert")
#: Groups ``sweep --over`` can sweep (R_x, V_x at each value).
SWEEP_VARIABLES = ("R", "eps", "xi", "delta", "sigma_a", "sigma_b", "sigma")
STROKES = ("d-2a", "d-a-b")
FIGURE_FORMATS = ("png", "pdf", "svg")
#: Larger evaluations need ``--force`` (10^7 first-harmonic points take a few seconds).
MAX_POINTS = 20_000_000
#: The largest magnitude of a relaxation parameter (see the check of that command).
RELAXATION_MAX = 1e100
#: The longest file or directory name most file systems take, in bytes.
NAME_MAX = 255
#: A case file is a few hundred bytes; anything beyond this is not one.
MAX_CASE_BYTES = 1 << 20
#: Harmonic balance of order N solves a (2N+1)-square system per point (the solver's limit).
MAX_HARMONICS = MAX_ORDER

#: The subcommands a case can be for, and their aliases.
COMMANDS = ("velocity", "sweep-R", "optimize-xi", "expand", "power", "relaxation",
            "navier-stokes")
ALIASES = {"sweep": "sweep-R", "optimize": "optimize-xi"}


class CaseError(UserError):
    """Invalid or inconsistent case input; the message names the key or flag."""


# --------------------------------------------------------------------------- schema
@dataclasses.dataclass(frozen=True)
class Kind:
    """What a key holds: ``number`` (value spec), ``names`` (list of choices), ``choice``,
    ``int``, ``bool`` or ``text``."""

    kind: str
    choices: tuple[str, ...] = ()
    minimum: float | None = None
    maximum: float | None = None


NUMBER = Kind("number")
GROUP_KEYS = ("xi", "delta", "eps", "sigma_a", "sigma_b")
UNIT_KEYS = ("a", "b", "d", "f", "rho_a", "rho_b")
FLUID_UNIT_KEYS = ("eta", "rho", "omega")
QUANTITIES = ("V", "R_x", "V_x", "xi_x", "R_xx", "V_xx", "D_hat", "L", "V_2xx_per_eps2",
              "R_2xx", "R_rev")
#: What ``sweep --over`` finds at each value: the peak over R (R_x, V_x) or the reversal.
FINDS = ("peak", "reversal")

SCHEMA: dict[str, Any] = {
    "command": Kind("choice", COMMANDS + tuple(ALIASES)),
    "title": Kind("text"),
    "swimmer": {
        **{key: NUMBER for key in GROUP_KEYS + UNIT_KEYS},
        "stroke": Kind("choice", STROKES),
        "skip_invalid": Kind("bool"),
    },
    "fluid": {key: NUMBER for key in ("R",) + FLUID_UNIT_KEYS},
    "solver": {
        "model": Kind("names", tuple(MODELS)),
        "method": Kind("names", tuple(METHODS)),
        "harmonics": Kind("int", minimum=1, maximum=MAX_HARMONICS),
    },
    "sweep": {"over": Kind("choice", SWEEP_VARIABLES), "curves": Kind("names", CURVES),
              "find": Kind("choice", FINDS)},
    "optimize": {"small_amplitude": Kind("bool"), "exact_delta": NUMBER},
    "power": {"R_a": NUMBER, "S_a": NUMBER, "grid": Kind("bool"), "table1": Kind("bool")},
    "relaxation": {key: NUMBER for key in ("omega", "chi0", "gamma", "chi02", "gamma2")},
    "navier_stokes": {"R": NUMBER},
    "figure": {"quantity": Kind("choice", QUANTITIES),
               "xscale": Kind("choice", ("linear", "log")),
               "yscale": Kind("choice", ("linear", "log", "symlog")),
               "style": Kind("text"), "annotation": Kind("text")},
    "output": {"dir": Kind("text"), "name": Kind("text"), "figure": Kind("bool"),
               "figure_formats": Kind("names", FIGURE_FORMATS)},
    "twosphere_version": Kind("text"),
}

#: The flag that sets each case key (for messages that name what the user typed).
FLAG_NAMES = {
    **{("swimmer", key): "--" + key.replace("_", "-") for key in GROUP_KEYS + UNIT_KEYS},
    ("swimmer", "stroke"): "--stroke", ("swimmer", "skip_invalid"): "--skip-invalid/--no-skip-invalid",
    **{("fluid", key): "--" + key for key in ("R",) + FLUID_UNIT_KEYS},
    ("solver", "model"): "--model", ("solver", "method"): "--method",
    ("solver", "harmonics"): "--harmonics",
    ("sweep", "over"): "--over", ("sweep", "curves"): "--curve", ("sweep", "find"): "--find",
    ("navier_stokes", "R"): "--R",
    ("optimize", "small_amplitude"): "--small-amplitude/--no-small-amplitude",
    ("optimize", "exact_delta"): "--exact-delta", ("figure", "style"): "--style",
    ("power", "R_a"): "--R-a", ("power", "S_a"): "--S-a", ("power", "grid"): "--grid/--pairs",
    ("power", "table1"): "--table1/--no-table1",
    ("output", "dir"): "--out", ("output", "name"): "--name",
    ("output", "figure"): "--figure/--no-figure", ("output", "figure_formats"): "--fig-format",
}


def _keys(section: str, *keys: str) -> set[tuple[str, str]]:
    return {(section, key) for key in keys}


_SWIMMER_ALL = (_keys("swimmer", *GROUP_KEYS, *UNIT_KEYS, "skip_invalid")
                | _keys("fluid", "R", *FLUID_UNIT_KEYS))
_SOLVER = _keys("solver", "model", "method", "harmonics")
_FILES = _keys("output", "dir", "name")
_DRAWN = _FILES | _keys("output", "figure", "figure_formats") | _keys(
    "figure", "xscale", "yscale", "style", "annotation")

#: (command, mode) -> the case keys it uses; every other key given is refused.
USES: dict[tuple[str, str], set[tuple[str, str]]] = {
    ("velocity", "grid"): _SWIMMER_ALL | _SOLVER | _FILES,
    ("sweep-R", "over-R"): _SWIMMER_ALL | _SOLVER | _DRAWN | _keys("sweep", "over", "curves"),
    ("sweep-R", "over-group"): (_keys("swimmer", *GROUP_KEYS, "skip_invalid") | _SOLVER
                                | _DRAWN | _keys("sweep", "over", "find")
                                | _keys("figure", "quantity")),
    ("optimize-xi", "large-amplitude"): (_keys("swimmer", "delta", "sigma_a", "sigma_b", "eps",
                                               "stroke") | _SOLVER | _DRAWN
                                         | _keys("optimize", "small_amplitude",
                                                 "exact_delta")
                                         | _keys("figure", "quantity")),
    ("optimize-xi", "small-amplitude"): (_keys("swimmer", "delta", "sigma_a", "sigma_b")
                                         | _keys("solver", "model") | _DRAWN
                                         | _keys("optimize", "small_amplitude")
                                         | _keys("figure", "quantity")),
    ("expand", "expansion"): (_keys("swimmer", *GROUP_KEYS, *UNIT_KEYS)
                              | _keys("fluid", "R", *FLUID_UNIT_KEYS) | _keys("solver", "model")
                              | _DRAWN),
    ("power", "grid"): (_keys("swimmer", "xi", "delta", "eps") | _SOLVER | _DRAWN
                        | _keys("power", "R_a", "S_a", "grid", "table1")
                        | _keys("figure", "quantity")),
    ("power", "table1"): _FILES | _keys("power", "table1"),
    ("relaxation", "relaxation"): (_keys("relaxation", "omega", "chi0", "gamma", "chi02",
                                         "gamma2") | _DRAWN),
    ("navier-stokes", "comparison"): (_keys("solver", "model") | _DRAWN
                                      | _keys("navier_stokes", "R")),
}

def figure_quantities(command: str, mode: str, find: Optional[str] = None):
    """``(drawn, also)``: the quantities a mode draws by default (one figure each) and the
    others ``figure.quantity`` may choose instead; ``((), ())`` where it draws one figure
    of its own."""
    if (command, mode) == ("sweep-R", "over-group"):  # what the sweep finds
        return (("R_rev",), ()) if find == "reversal" else (("R_x", "V_x"), ())
    return {
        ("optimize-xi", "large-amplitude"): (("xi_x", "R_xx", "V_xx"), ()),
        ("optimize-xi", "small-amplitude"): (("xi_x", "V_2xx_per_eps2"), ("R_2xx",)),
        ("power", "grid"): (("D_hat",), ("V", "L")),
    }.get((command, mode), ((), ()))


def _table1_fixes() -> str:
    """What Table I fixes (from the package's published values)."""
    table = published.table1()
    fixed = ", ".join(f"{key} = {value:g}" for key, value in table.parameters().items())
    return (f"Table I fixes {fixed}, the {table.model} model, both methods and its "
            f"{len(table.rows)} (R_a, S_a) points")

#: Why a key does not apply, by (command, mode) and section or key; the fallback names the
#: command and mode.
_REASONS = {
    ("velocity", "grid"): {"figure": "velocity draws no figure",
                           ("output", "figure"): "velocity draws no figure",
                           ("output", "figure_formats"): "velocity draws no figure"},
    ("sweep-R", "over-group"): {"fluid": "the peak R_x is searched over R",
                                "units": "sweep --over takes the swimmer as groups "
                                         "(xi, delta, eps, sigma_a, sigma_b)",
                                ("sweep", "curves"): "curves are V(R) curves (sweep over R)"},
    ("sweep-R", "over-R"): {("figure", "quantity"): "sweep over R draws V(R)",
                           ("sweep", "find"): "find is what a sweep --over another group "
                                              "finds over R at each value (peak or reversal)"},
    ("optimize-xi", "large-amplitude"): {
        ("swimmer", "xi"): "optimize-xi chooses xi itself",
        "fluid": "optimize-xi chooses R itself",
        "units": "optimize-xi takes the swimmer as groups (delta, sigma_a, sigma_b, eps)"},
    ("optimize-xi", "small-amplitude"): {
        ("swimmer", "xi"): "optimize-xi chooses xi itself",
        ("swimmer", "eps"): "the small-amplitude optimum is per eps^2 (Eq. 6.10)",
        ("swimmer", "stroke"): "the small-amplitude optimum is per eps^2 (Eq. 6.10)",
        "fluid": "optimize-xi chooses R itself",
        "units": "optimize-xi takes the swimmer as groups (delta, sigma_a, sigma_b)",
        ("solver", "method"): "the small-amplitude theory (Sec. VI) is its own method",
        ("solver", "harmonics"): "the small-amplitude theory (Sec. VI) is its own method",
        ("optimize", "exact_delta"): "the small-amplitude theory (Sec. VI) is its own method"},
    ("expand", "expansion"): {
        ("solver", "method"): "expand compares V^(1), its Sec. V expansion and the exact V",
        ("solver", "harmonics"): "expand compares V^(1), its Sec. V expansion and the exact V",
        ("swimmer", "stroke"): "expand sweeps eps"},
    ("power", "grid"): {
        ("swimmer", "sigma_a"): "rho_a = rho_b here: give S_a = rho/rho_a (--S-a)",
        ("swimmer", "sigma_b"): "rho_a = rho_b here: give S_a = rho/rho_a (--S-a)",
        "fluid": "R = R_a S_a: give R_a (--R-a) and S_a (--S-a)",
        "units": "power takes the swimmer as groups (xi, delta, eps)"},
    ("navier-stokes", "comparison"): {
        "swimmer": "the swimmers are those of the shipped Navier-Stokes data",
        "fluid": "the R values are those of the shipped Navier-Stokes data; --R sets the "
                 "model curves",
        ("solver", "method"): "the comparison is of the small-amplitude v2 = V/eps^2 (the "
                              "exact O(eps^2) limit of each model)",
        ("solver", "harmonics"): "the comparison is of the small-amplitude v2 = V/eps^2"},
    ("power", "table1"): {"*": "Table I",
                          ("output", "figure"): "Table I is a table (no figure)",
                          ("output", "figure_formats"): "Table I is a table (no figure)",
                          "figure": "Table I is a table (no figure)"},
}

_MODE_PHRASES = {
    ("sweep-R", "over-group"): "with {over_flag} {over}",
    ("sweep-R", "over-R"): "to sweep-R over R",
    ("optimize-xi", "small-amplitude"): "with {small_flag}",
    ("power", "table1"): "with {table1_flag}",
}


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
    """``figure.quantity`` (``None``: the command's default figures), the axis scales
    (``None``: the command's default), the style (a shipped style's name or a style file:
    :func:`twosphere_cli.figures.style_path`) and a line of annotation (math text)."""

    quantity: Optional[str] = None
    xscale: Optional[str] = None
    yscale: Optional[str] = None
    style: Optional[str] = None
    annotation: Optional[str] = None


@dataclasses.dataclass(frozen=True)
class Case:
    """One resolved case: what a command computes, exactly, and where it writes.

    Attributes
    ----------
    command, mode : str
        The canonical subcommand and its mode (a key of :data:`USES`).
    document : dict
        The resolved case document (defaults filled in, version recorded): written beside
        the outputs as ``NAME.case.toml``; re-running it reproduces the run.
    source : str
        The case file's path, or ``"flags"``.
    values : dict
        The swimmer's dimensionless groups ``xi, delta, eps, sigma_a, sigma_b, R`` as 0-d or
        1-d float arrays (not yet combined), converted from units where units were given;
        ``None`` where the mode does not use a group (or a stroke rule stands in for eps).
    speed : tuple or None
        With units: ``("constant", a omega)`` or ``("per_R", eta/(a rho))``, the factor that
        turns ``V`` into the mean speed in the user's units.
    models, methods : tuple of str
    harmonics : int or None
        The order of the ``harmonics`` method (``None`` when it is not used).
    settings : dict
        The command's own section (``sweep``, ``optimize``, ``power``, ``relaxation``,
        ``navier_stokes``) with value specs turned into arrays.
    output : Output
    figure : FigureOptions
    title : str or None
    """

    command: str
    mode: str
    document: dict
    source: str
    values: dict
    speed: Optional[tuple]
    models: tuple
    methods: tuple
    harmonics: Optional[int]
    settings: dict
    output: Output
    figure: FigureOptions
    title: Optional[str] = None

    @property
    def skip_invalid(self) -> bool:
        """Points whose spheres overlap stay as rows with empty results and a note."""
        return bool(self.document.get("swimmer", {}).get("skip_invalid", False))

    def study_key(self) -> str:
        """What the computation depends on (the document without output, figure, title):
        equal keys give equal tables."""
        return dump_case({k: v for k, v in self.document.items()
                          if k not in ("output", "figure", "title")})

    def restyled(self, style: str) -> "Case":
        """The same case drawn in another figure style (a shipped style's name or a style
        file, relative to the working directory; checked): ``twosphere reproduce --style``.
        A case that draws no figure is returned as it is."""
        style = locate_style(style)
        check_style(style)
        if not self.output.figure:
            return self
        document = copy.deepcopy(self.document)
        document.setdefault("figure", {})["style"] = style
        return dataclasses.replace(self, document=document,
                                   figure=dataclasses.replace(self.figure, style=style))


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
    if isinstance(spec, dict):
        return int(spec["num"])
    return len(spec) if isinstance(spec, list) else 1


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
def _check(where: str, kind: Kind, value: Any):
    if kind.kind == "number":
        return _value(where, value)
    if kind.kind == "text":
        if not isinstance(value, str):
            raise CaseError(f"{where} = {value!r} must be a string")
        return value
    if kind.kind == "bool":
        if not isinstance(value, bool):
            raise CaseError(f"{where} = {value!r} must be true or false")
        return value
    if kind.kind == "int":
        if (isinstance(value, bool) or not isinstance(value, int) or value < kind.minimum
                or (kind.maximum is not None and value > kind.maximum)):
            allowed = (f"from {kind.minimum:g} to {kind.maximum:g}" if kind.maximum is not None
                       else f">= {kind.minimum:g}")
            raise CaseError(f"{where} = {value!r} must be a whole number {allowed}")
        return value
    if kind.kind == "choice":
        if value not in kind.choices:
            raise CaseError(f"{where} = {value!r} is not allowed; allowed: {', '.join(kind.choices)}")
        return value
    # names: a string or a list of strings from the choices
    names = [value] if isinstance(value, str) else value
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise CaseError(f"{where} = {value!r} must be a name or a list of names "
                        f"({', '.join(kind.choices)})")
    for name in names:
        if name not in kind.choices:
            raise CaseError(f"{where} = {name!r} is not known; allowed: {', '.join(kind.choices)}")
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
    a regular file is read (a FIFO or a device would block or never end)."""
    path = pathlib.Path(path)
    try:
        # O_NONBLOCK: opening a FIFO does not wait for a writer; it is refused below
        handle = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        try:
            if not stat.S_ISREG(os.fstat(handle).st_mode):
                raise CaseError(f"case file {str(path)!r} is not a regular file (a FIFO, "
                                "device or directory); give a TOML case file")
            with os.fdopen(os.dup(handle), "rb") as reader:
                data = reader.read(MAX_CASE_BYTES + 1)
        finally:
            os.close(handle)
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
#: over defaults, flag over file) replaces the lower level's alternatives to it, e.g.
#: ``--eps`` replaces a file's ``stroke``, ``--eta --rho --omega`` replace a default ``R``
#: range, and ``--delta`` replaces a file's ``optimize.exact_delta`` (which would otherwise
#: keep its own delta values for the exact optimum).
ALTERNATIVES = [
    (("swimmer", ("eps",)), ("swimmer", ("f", "stroke"))),
    (("swimmer", ("f",)), ("swimmer", ("eps", "stroke"))),
    (("swimmer", ("stroke",)), ("swimmer", ("eps", "f"))),
    (("swimmer", GROUP_KEYS), ("swimmer", UNIT_KEYS)),
    (("swimmer", UNIT_KEYS), ("swimmer", GROUP_KEYS)),
    (("fluid", ("R",)), ("fluid", FLUID_UNIT_KEYS)),
    (("fluid", FLUID_UNIT_KEYS), ("fluid", ("R",))),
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


def _check_units_replaced(lower: dict, higher: dict, name: "_Names") -> None:
    """A swimmer in units replaced by groups leaves its fluid units without their length
    (``R = a^2 omega rho / eta`` needs ``a``): refuse, unless ``R`` is given too."""
    swimmer, fluid = lower.get("swimmer", {}), lower.get("fluid", {})
    given = [k for k in GROUP_KEYS if k in higher.get("swimmer", {})]
    if (given and any(k in swimmer for k in UNIT_KEYS) and "R" not in higher.get("fluid", {})
            and any(k in fluid for k in FLUID_UNIT_KEYS)):
        units = ", ".join(f"swimmer.{k}" for k in UNIT_KEYS if k in swimmer)
        raise CaseError(f"{name('swimmer', given[0])} gives the swimmer as groups, but the case "
                        f"file gives it in units ({units}, with the fluid in units): override "
                        "it in units (--a, --b, --d, --f, --rho-a, --rho-b) or give the groups "
                        "and --R")


def canonical_command(name: str) -> str:
    return ALIASES.get(name, name)


def _mode(command: str, document: dict) -> str:
    if command == "velocity":
        return "grid"
    if command == "sweep-R":
        return "over-R" if document.get("sweep", {}).get("over", "R") == "R" else "over-group"
    if command == "optimize-xi":
        small = document.get("optimize", {}).get("small_amplitude", False)
        return "small-amplitude" if small else "large-amplitude"
    if command == "expand":
        return "expansion"
    if command == "power":
        return "table1" if document.get("power", {}).get("table1", False) else "grid"
    if command == "relaxation":
        return "relaxation"
    if command == "navier-stokes":
        return "comparison"
    raise CaseError(f"unknown command {command!r}; known: {', '.join(COMMANDS)}")


def _defaults(command: str, mode: str, user: dict) -> dict:
    """The command's defaults in this mode (only keys the mode uses)."""
    solver = {"model": ["oseen-dipole"], "method": ["first-harmonic"]}
    groups = {"sigma_a": 1.0, "sigma_b": 1.0}
    if command == "velocity":
        return {"swimmer": groups, "solver": solver}
    if command == "sweep-R" and mode == "over-R":
        return {"swimmer": groups, "solver": solver, "sweep": {"over": "R"},
                "fluid": {"R": {"start": 0.01, "stop": 100.0, "num": 121, "spacing": "log"}}}
    if command == "sweep-R":  # over one group; --over sigma sets sigma_b = sigma_a itself
        if user.get("sweep", {}).get("over") == "sigma":
            groups = {"sigma_a": 1.0}
        return {"swimmer": groups, "solver": solver}
    if command == "optimize-xi" and mode == "large-amplitude":
        return {"swimmer": {**groups, "stroke": "d-2a"}, "solver": solver,
                "optimize": {"small_amplitude": False}}
    if command == "optimize-xi":
        return {"swimmer": groups, "solver": {"model": ["oseen-dipole"]},
                "optimize": {"small_amplitude": True}}
    if command == "expand":
        return {"swimmer": groups, "solver": {"model": ["oseen-dipole"]}}
    if command == "power" and mode == "grid":  # by default Table I's swimmer (Sec. VIII)
        return {"swimmer": published.table1().parameters(),
                "solver": {"model": ["oseen-dipole"], "method": ["first-harmonic", "exact"]},
                "power": {"R_a": {"start": 0.05, "stop": 100.0, "num": 25, "spacing": "log"},
                          "S_a": {"start": 0.5, "stop": 2.0, "num": 13, "spacing": "log"},
                          "grid": True}}
    if command == "power":
        return {"power": {"table1": True}}
    if command == "navier-stokes":
        from .report import MEASURED_MODELS

        return {"solver": {"model": list(MEASURED_MODELS)},
                "navier_stokes": {"R": {"start": 0.05, "stop": 1000.0, "num": 121,
                                        "spacing": "log"}}}
    return {"relaxation": {"omega": {"start": 0.01, "stop": 1000.0, "num": 241,
                                     "spacing": "log"},
                           "chi0": 1.0, "gamma": 1.0, "chi02": -1.0, "gamma2": 10.0}}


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
        if (section, key) in self.from_flags:
            flag = self.labels.get((section, key), f"{section}.{key}")
            if "/" in flag:  # a --x/--no-x pair: the one given
                positive, negative = flag.split("/")
                return positive if self.flags[section][key] else negative
            return flag
        where = f"{self.path}: " if self.path else ""
        return f"{where}{section}.{key}"


def _keys_of(document: dict) -> set[tuple[str, str]]:
    return {(section, key) for section, value in document.items() if isinstance(value, dict)
            for key in value}


def _check_applies(command: str, mode: str, document: dict, given: set, name: _Names) -> None:
    """Refuse every given key the command and mode do not use, saying why."""
    uses = USES[(command, mode)]
    reasons = _REASONS.get((command, mode), {})
    phrase = _MODE_PHRASES.get((command, mode), "to {command}").format(
        command=command, over=document.get("sweep", {}).get("over", ""),
        over_flag=name.label("sweep", "over"), table1_flag=name.label("power", "table1"),
        small_flag=name.label("optimize", "small_amplitude"))
    for section, key in sorted(given):
        if (section, key) in uses:
            continue
        unit = (section == "swimmer" and key in UNIT_KEYS) or (
            section == "fluid" and key in FLUID_UNIT_KEYS)
        reason = (reasons.get((section, key)) or (reasons.get("units") if unit else None)
                  or reasons.get(section) or reasons.get("*"))
        if reason == "Table I":
            reason = _table1_fixes()
        if reason is None:
            used = sorted({s for s, _ in uses})
            reason = f"{command} uses only the sections {', '.join(used)}"
        raise CaseError(f"{name(section, key)} does not apply {phrase}: {reason}")


def _check_groups(values: dict, name: _Names, overlap_allowed: bool = False,
                  grid: bool = False) -> None:
    """Ranges and the no-overlap rule of the groups, worst combination of the lists
    (``overlap_allowed``: the points that overlap are skipped, see ``--skip-invalid``;
    ``grid``: the command could skip them, say so)."""
    positive = {"xi": "> 0", "delta": "> 0"}
    for key, array in values.items():
        if array is None or key in ("speed",):
            continue
        section = "fluid" if key == "R" else "swimmer"
        low = float(np.min(array)) if np.size(array) else 0.0
        if key in positive and low <= 0:
            raise CaseError(f"{key} = {low:g} is not allowed; {name(section, key)} must be > 0")
        if key not in positive and low < 0:
            raise CaseError(f"{key} = {low:g} is not allowed; {name(section, key)} must be >= 0")
    R = values.get("R")
    for key in ("sigma_a", "sigma_b"):  # the solvers work with rho_a = R sigma_a
        if R is not None and values.get(key) is not None:
            with np.errstate(all="ignore"):
                product = float(np.max(R)) * float(np.max(values[key]))
            if not np.isfinite(product):
                raise CaseError(f"R {key} overflows double precision ({name('fluid', 'R')}, "
                                f"{name('swimmer', key)}); give smaller values")
    eps = values.get("eps")
    if overlap_allowed:
        return
    if eps is not None and values.get("xi") is not None and values.get("delta") is not None:
        # lists combine as an outer product: the worst combination is evaluated
        worst_eps, delta, xi = (float(np.max(eps)), float(np.min(values["delta"])),
                                float(np.max(values["xi"])))
        gap = delta - 1 - xi
        if overlapping(worst_eps, delta, 1.0, xi):
            e, g = distinct_digits(worst_eps, gap)
            several = grid and any(np.ndim(values[k]) for k in ("xi", "delta", "eps"))
            raise CaseError(f"the spheres overlap: eps = {e} > delta - 1 - xi = {g} "
                            f"({name('swimmer', 'eps')}); the stroke amplitude must satisfy "
                            "eps <= delta - 1 - xi"
                            + ("; --skip-invalid skips such points of a grid" if several else ""))


#: The units each group is made of (for messages).
_UNITS_OF_GROUP = {"xi": ("b", "a"), "delta": ("d", "a"), "eps": ("f", "a"),
                   "R": ("a", "omega", "rho", "eta"), "sigma_a": ("rho_a", "rho"),
                   "sigma_b": ("rho_b", "rho")}


def _groups_from_units(document: dict, name: _Names) -> dict:
    """The groups of a swimmer given in units (with the fluid in units)."""
    swimmer, fluid = document.get("swimmer", {}), document.get("fluid", {})
    missing = [k for k in ("a", "b", "d") if k not in swimmer]
    if missing:
        raise CaseError(f"a swimmer in units needs {', '.join('swimmer.' + k for k in missing)}"
                        f" ({', '.join('--' + k for k in missing)})")
    fluid_missing = [k for k in FLUID_UNIT_KEYS if k not in fluid]
    if fluid_missing:
        raise CaseError("a swimmer in units needs the fluid in units too: missing "
                        + ", ".join("fluid." + k for k in fluid_missing))
    densities_missing = [k for k in ("rho_a", "rho_b") if k not in swimmer]
    a, b, d = (values_of(swimmer[k]) for k in ("a", "b", "d"))
    eta, rho, omega = (values_of(fluid[k]) for k in FLUID_UNIT_KEYS)
    # each list must map onto one group, so that lists still combine as an outer product
    for section, key, array in (("swimmer", "a", a), ("fluid", "rho", rho)):
        if array.ndim:
            raise CaseError(f"{name(section, key)} must be a single number (it enters several "
                            "groups)")
    if eta.ndim and omega.ndim:
        raise CaseError(f"{name('fluid', 'eta')} and {name('fluid', 'omega')} cannot both be "
                        "lists (both enter R)")
    for section, key, array in (("swimmer", "a", a), ("swimmer", "b", b), ("swimmer", "d", d),
                                ("fluid", "eta", eta), ("fluid", "omega", omega),
                                ("fluid", "rho", rho)):
        if np.any(array <= 0):
            raise CaseError(f"{key} = {float(np.min(array)):g} is not allowed; "
                            f"{name(section, key)} must be > 0")
    for key in ("rho_a", "rho_b", "f"):
        if key in swimmer and np.any(values_of(swimmer[key]) < 0):
            raise CaseError(f"{key} = {float(np.min(values_of(swimmer[key]))):g} is not "
                            f"allowed; {name('swimmer', key)} must be >= 0")
    if "f" in swimmer and not swimmer.get("skip_invalid"):  # in the user's units, not as eps
        f = values_of(swimmer["f"])
        f_max, d_min, b_max = float(f.max()), float(d.min()), float(b.max())
        gap = d_min - float(a) - b_max
        if overlapping(f_max, d_min, float(a), b_max):
            shown_f, shown_gap = distinct_digits(f_max, gap)
            raise CaseError(f"the spheres overlap: f = {shown_f} > d - a - b = {shown_gap} "
                            f"(a = {float(a):g}, b = {b_max:g}, d = {d_min:g}); the stroke "
                            "amplitude must satisfy f <= d - a - b")
    if densities_missing:  # no silent massless spheres
        raise CaseError("a swimmer in units needs the sphere densities: missing "
                        + ", ".join("swimmer." + k for k in densities_missing)
                        + " (--rho-a, --rho-b; 0 for massless spheres)")
    rho_a, rho_b = values_of(swimmer["rho_a"]), values_of(swimmer["rho_b"])
    with np.errstate(all="ignore"):  # an overflow is reported below, naming the flags
        out = dict(xi=b / a, delta=d / a, R=a**2 * omega * rho / eta, sigma_a=rho_a / rho,
                   sigma_b=rho_b / rho,
                   eps=values_of(swimmer["f"]) / a if "f" in swimmer else None)
    for group, keys in _UNITS_OF_GROUP.items():
        if out[group] is not None and not np.all(np.isfinite(out[group])):
            flags = ", ".join(name("fluid" if k in FLUID_UNIT_KEYS else "swimmer", k)
                              for k in keys)
            raise CaseError(f"{group} overflows double precision ({flags}): the units are too "
                            "far apart; rescale them")
    # mean speed = V a omega; with omega swept, a omega = R eta / (a rho) follows R
    speed = (("per_R", float(eta / (a * rho))) if omega.ndim else ("constant", float(a * omega)))
    return {**out, "speed": speed}


def _groups_of(document: dict, name: _Names) -> dict:
    """The dimensionless groups the document gives (arrays, or None where absent)."""
    swimmer, fluid = document.get("swimmer", {}), document.get("fluid", {})
    units = [k for k in UNIT_KEYS if k in swimmer]
    groups = [k for k in GROUP_KEYS if k in swimmer]
    for section, key, other in (("swimmer", "eps", "f"), ("swimmer", "stroke", "eps"),
                                ("swimmer", "stroke", "f")):
        if key in document.get(section, {}) and other in document.get(section, {}):
            raise CaseError(f"{name(section, key)} and {name(section, other)} are mutually "
                            f"exclusive (swimmer.{key} and swimmer.{other}: give one)")
    if "R" in fluid and any(k in fluid for k in FLUID_UNIT_KEYS):
        given = next(k for k in FLUID_UNIT_KEYS if k in fluid)
        raise CaseError(f"{name('fluid', 'R')} and {name('fluid', given)} are mutually "
                        "exclusive (fluid.R, or fluid.eta, rho and omega)")
    if units and groups:
        raise CaseError(f"give the swimmer as groups or in units, not both: got "
                        f"{', '.join('swimmer.' + k for k in groups + units)}")
    if units:
        return _groups_from_units(document, name)
    out: dict[str, Any] = {key: values_of(swimmer[key]) if key in swimmer else None
                           for key in GROUP_KEYS}
    if any(k in fluid for k in FLUID_UNIT_KEYS):
        missing = [k for k in FLUID_UNIT_KEYS if k not in fluid]
        if missing:
            raise CaseError("fluid in units needs " + ", ".join("fluid." + k for k in missing))
        eta, rho, omega = (values_of(fluid[k]) for k in FLUID_UNIT_KEYS)
        for key, array in (("eta", eta), ("rho", rho), ("omega", omega)):
            if np.any(array <= 0) if key != "rho" else np.any(array < 0):
                allowed = ">= 0" if key == "rho" else "> 0"
                raise CaseError(f"{key} = {float(np.min(array)):g} is not allowed; "
                                f"{name('fluid', key)} must be {allowed}")
        if sum(np.ndim(v) > 0 for v in (eta, rho, omega)) > 1:
            raise CaseError("at most one of fluid.eta, rho and omega can be a list (all three "
                            "enter R)")
        out["R"] = omega * rho / eta  # a = 1 in the groups
    else:
        out["R"] = values_of(fluid["R"]) if "R" in fluid else None
    out["speed"] = None
    return out


#: The unit key that stands for a group when the swimmer is given in units.
_UNIT_OF = {"xi": "b", "delta": "d", "eps": "f"}


def _require(values: dict, keys) -> None:
    for key in keys:
        if values.get(key) is None:
            if values.get("speed") is not None and key in _UNIT_OF:  # a swimmer in units
                key = _UNIT_OF[key]
            section = "fluid" if key == "R" else "swimmer"
            flag = FLAG_NAMES[(section, key)]
            raise CaseError(f"missing {key}: give {flag} or {section}.{key} in the case file")


def _single(values: dict, keys, name: _Names, why: str) -> None:
    for key in keys:
        if values.get(key) is not None and np.ndim(values[key]):
            section = "fluid" if key == "R" else "swimmer"
            raise CaseError(f"{name(section, key)} must be a single number ({np.size(values[key])}"
                            f" given): {why}")


def _check_points(document: dict, force: bool, name: "_Names") -> None:
    """Refuse more than :data:`MAX_POINTS` evaluations before any array is made: the outer
    product of every value list, times the models and methods (and the laws of a V(R)
    sweep); ``optimize.exact_delta`` stands in for ``swimmer.delta`` of the costly methods,
    and the S_a of ``--pairs`` go along with R_a."""
    sizes = {}
    for section, kinds in SCHEMA.items():
        if isinstance(kinds, dict):
            for key, value in document.get(section, {}).items():
                if kinds.get(key) is NUMBER:
                    sizes[(section, key)] = _spec_size(value)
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
    """``output.name`` and ``output.dir`` before anything is made (the file-name rule is
    :func:`twosphere_cli.output.check_file_name`, which the writer applies too)."""
    from .output import OutputError, check_file_name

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
    """A style file as an absolute path, so that the written case finds it from anywhere:
    relative to the case file that names it, or to the working directory for ``--style``.
    A shipped style's name, or a path that is no file, is returned as it is (and
    :func:`check_style` says what is wrong)."""
    from .figures import style_names

    if style in style_names():
        return style
    located = pathlib.Path(style).expanduser()
    if not located.is_absolute() and case_path is not None:
        located = pathlib.Path(case_path).parent / located
    return str(located.resolve()) if located.is_file() else style


def check_style(style: str, label: str = "--style") -> None:
    """A shipped style's name or a readable style file (checked before anything is
    computed); ``label`` names the flag or key in the message."""
    from .figures import style_draw_problem, style_path

    try:
        style_path(style)
    except ValueError as error:
        raise CaseError(f"{label}: {error}") from None
    problem = style_draw_problem(style)
    if problem:
        raise CaseError(f"{label}: style {style!r}: {problem}")


def _math_error(text: str):
    """Why matplotlib's math text cannot typeset ``text`` (``None`` if it can): an unpaired
    ``$`` or a bad expression between two.  Checked before anything is computed, and in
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


def _settings(command: str, document: dict) -> dict:
    section = {"sweep-R": "sweep", "optimize-xi": "optimize", "power": "power",
               "relaxation": "relaxation", "navier-stokes": "navier_stokes"}.get(command)
    settings = dict(document.get(section, {})) if section else {}
    for key, value in settings.items():
        if SCHEMA[section].get(key) is NUMBER:
            settings[key] = values_of(value)
    return settings


def resolve(command: str, path=None, flags: Optional[dict] = None, *, force: bool = False,
            version: str = "", labels: Optional[dict] = None) -> Case:
    """Resolve a case file and flags into one :class:`Case` for ``command``.

    Parameters
    ----------
    command : str
        A subcommand or alias (``sweep``, ``optimize``).
    path : path-like, optional
        The TOML case file.
    flags : dict, optional
        Values from the command line, shaped like a case document (``{"swimmer": {"xi":
        0.5}}``), numeric values already parsed by :func:`parse_flag_value`.
    force : bool
        Allow more than :data:`MAX_POINTS` points.
    version : str
        Recorded as ``twosphere_version``.
    labels : dict, optional
        How messages name the values of ``flags``: ``(section, key) -> name``; default the
        command-line flags (:data:`FLAG_NAMES`); the Python API passes its argument names.

    Raises
    ------
    CaseError
        For anything the user can correct, naming the key or flag: unknown or misspelled
        keys, wrong types, values out of range, overlapping spheres, mutually exclusive
        alternatives, missing values, a key or flag the command or its mode does not use
        (with the reason), too many points.
    """
    command = canonical_command(command)
    if command not in COMMANDS:
        raise CaseError(f"unknown command {command!r}; known: {', '.join(COMMANDS)}")
    source = str(path) if path is not None else "flags"
    from_file = load_case(path) if path is not None else {}
    if "command" in from_file and canonical_command(from_file["command"]) != command:
        raise CaseError(f"{path}: command = {from_file['command']!r} but this is "
                        f"'twosphere {command}'")
    from_flags = parse_case(flags or {}, "flags", labels)
    name = _Names(source if path is not None else None, from_flags, labels)
    _check_units_replaced(from_file, from_flags, name)
    user = merge(_without_alternatives(from_file, from_flags), from_flags)
    mode = _mode(command, user)
    given = _keys_of(user)
    document = merge(_without_alternatives(_defaults(command, mode, user), user), user)
    _check_applies(command, mode, document, given, name)
    document["command"] = command
    stem = pathlib.Path(path).stem if path is not None else command
    output = document.setdefault("output", {})
    draws = ("output", "figure") in USES[(command, mode)]
    if command != "velocity":
        output.setdefault("dir", "outputs")
    if output.get("dir") is not None:  # velocity without --out writes nothing: no name
        output.setdefault("name", stem)
    if draws:
        from .figures import DEFAULT_STYLE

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
    if command == "velocity" and output.get("dir") is None and ("output", "name") in given:
        raise CaseError(f"{name('output', 'name')} needs --out: velocity prints only, unless "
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
    if "harmonics" in methods:
        solver.setdefault("harmonics", 8)
    elif "harmonics" in solver:
        raise CaseError(f"{name('solver', 'harmonics')} applies only with "
                        f"{name.label('solver', 'method')} harmonics "
                        f"(methods: {', '.join(methods) or 'none'})")
    from .chunks import check_memory  # here: chunks imports multiprocessing, costly at start

    for method in methods:  # one point must fit in memory (chunks are sized to fit)
        check_memory(method, {"harmonics": solver["harmonics"]} if method == "harmonics" else {})
    _check_points(document, force, name)
    values = _groups_of(document, name) if ("swimmer", "xi") in USES[(command, mode)] or (
        "swimmer", "delta") in USES[(command, mode)] else {}
    settings = _settings(command, document)
    _check_mode(command, mode, document, values, settings, name, given)
    figure = document.get("figure", {})
    return Case(
        command=command,
        mode=mode,
        document=document,
        source=source,
        values={k: v for k, v in values.items() if k != "speed"},
        speed=values.get("speed"),
        models=tuple(solver.get("model", ())),
        methods=methods,
        harmonics=solver.get("harmonics"),
        settings=settings,
        output=Output(dir=output.get("dir"), name=output.get("name", stem),
                      figure=output.get("figure", False),
                      figure_formats=tuple(output.get("figure_formats", ()))),
        figure=FigureOptions(quantity=figure.get("quantity"), xscale=figure.get("xscale"),
                             yscale=figure.get("yscale"), style=figure.get("style"),
                             annotation=figure.get("annotation")),
        title=document.get("title"),
    )


def _check_mode(command, mode, document, values, settings, name, given) -> None:
    """The checks that depend on the command and its mode (values already range-checked)."""
    models, methods = document.get("solver", {}).get("model", []), document.get(
        "solver", {}).get("method", [])
    quantity = document.get("figure", {}).get("quantity")
    drawn, also = figure_quantities(command, mode, document.get("sweep", {}).get("find"))
    if quantity is not None and drawn:
        allowed = drawn + also
        if quantity not in allowed:
            raise CaseError(f"{name('figure', 'quantity')} = {quantity!r} is not drawn here; "
                            f"allowed: {', '.join(allowed)}")
    skip = document.get("swimmer", {}).get("skip_invalid", False)
    if command == "velocity":
        _require(values, ("xi", "delta", "eps", "R"))
        _check_groups(values, name, skip, grid=True)
    elif command == "sweep-R" and mode == "over-R":
        _require(values, ("xi", "delta", "eps", "R"))
        _check_groups(values, name, skip, grid=True)
        if np.ndim(values["R"]) == 0:
            raise CaseError(f"sweep-R needs a range or list of R ({name('fluid', 'R')}, e.g. "
                            "--R 0.01:100:121:log)")
        curves = document.get("sweep", {}).get("curves")
        if curves is not None:
            missing = [c for c in curves if c not in LAWS and c not in methods]
            if missing:
                raise CaseError(f"{name('sweep', 'curves')} = {', '.join(missing)} needs "
                                f"{name('solver', 'method')} to include {', '.join(missing)}")
    elif command == "sweep-R":
        over = document["sweep"]["over"]
        _require(values, ("xi", "delta", "eps"))
        _check_groups(values, name, skip, grid=True)
        key = "sigma_a" if over == "sigma" else over
        if over == "sigma" and ("swimmer", "sigma_b") in given:
            raise CaseError(f"{name('swimmer', 'sigma_b')} does not apply with --over sigma: "
                            "sigma_b = sigma_a there")
        if np.ndim(values[key]) == 0:
            raise CaseError(f"sweep --over {over} needs a range or list of {key} "
                            f"({name('swimmer', key)})")
    elif command == "optimize-xi":
        _require(values, ("delta",))
        _check_groups({k: v for k, v in values.items() if k in ("delta", "sigma_a", "sigma_b",
                                                                   "eps")}, name)
        _single(values, ("sigma_a", "sigma_b"), name,
                "optimize-xi draws xi_x(delta) for one pair of densities")
        delta_low = float(np.min(values["delta"]))
        if "exact_delta" in settings:
            costly = [m for m in methods if m != "first-harmonic"]
            if not costly:
                raise CaseError(f"{name('optimize', 'exact_delta')} applies only with --method "
                                "exact or harmonics (it samples their optimum apart from the "
                                "first harmonic's)")
            if "first-harmonic" not in methods:  # then --delta would be used by no method
                raise CaseError(f"{name('optimize', 'exact_delta')} applies only beside "
                                "--method first-harmonic (it samples the costly optima apart "
                                "from the first harmonic's); without it give those delta "
                                "values with --delta (swimmer.delta)")
            delta_low = min(delta_low, float(np.min(settings["exact_delta"])))
        eps = values.get("eps")
        stroke = document.get("swimmer", {}).get("stroke")
        if mode == "large-amplitude":
            if eps is not None:
                worst = float(np.max(eps))
                if delta_low - 1 - worst <= 1e-3:
                    raise CaseError(f"no radius ratio avoids overlap at delta = {delta_low:g}, "
                                    f"eps = {worst:g}: need delta - 1 - eps > 0.001 "
                                    f"({name('swimmer', 'delta')})")
            elif stroke == "d-2a" and delta_low <= 2:
                raise CaseError(f"delta = {delta_low:g} is not allowed with stroke = 'd-2a' "
                                f"(eps = delta - 2 must be > 0): {name('swimmer', 'delta')} "
                                "must be > 2")
            elif stroke == "d-a-b" and delta_low <= 1.001:
                raise CaseError(f"delta = {delta_low:g} leaves no room for a second sphere: "
                                f"{name('swimmer', 'delta')} must be > 1.001")
        elif delta_low <= 1:
            raise CaseError(f"delta = {delta_low:g} is not allowed: {name('swimmer', 'delta')} "
                            "must be > 1")
    elif command == "expand":
        _require(values, ("xi", "delta", "R"))
        _single(values, ("xi", "delta", "R", "sigma_a", "sigma_b"), name,
                "expand expands V^(1)(eps) of one swimmer")
        if values.get("eps") is None:  # default: up to nine tenths of contact
            gap = float(values["delta"] - 1 - values["xi"])
            if gap <= 0:
                raise CaseError(f"the spheres overlap at rest: delta = "
                                f"{float(values['delta']):g} <= 1 + xi = "
                                f"{1 + float(values['xi']):g}")
            spec = {"start": 0.0, "stop": 0.9 * gap, "num": 61, "spacing": "linear"}
            document["swimmer"]["eps"] = spec
            values["eps"] = values_of(spec)
        elif np.ndim(values["eps"]) == 0:
            raise CaseError(f"expand needs a range or list of eps ({name('swimmer', 'eps')}): "
                            "it draws V^(1)(eps)")
        _check_groups(values, name)
        if len(models) > 1:
            raise CaseError(f"{name('solver', 'model')} names {len(models)} models; expand "
                            "expands one model at a time")
    elif command == "power" and mode == "grid":
        _single(values, ("xi", "delta", "eps"), name, "the power study is over (R_a, S_a)")
        _check_groups(values, name)
        R_a, S_a = settings["R_a"], settings["S_a"]
        for key, array in (("R_a", R_a), ("S_a", S_a)):
            if np.any(array <= 0) if key == "S_a" else np.any(array < 0):
                allowed = "> 0" if key == "S_a" else ">= 0"
                raise CaseError(f"{key} = {float(np.min(array)):g} is not allowed; "
                                f"{name('power', key)} must be {allowed}")
        if not settings["grid"] and np.size(R_a) != np.size(S_a):
            raise CaseError(f"--pairs needs as many R_a as S_a values (got {np.size(R_a)} and "
                            f"{np.size(S_a)})")
    elif command == "relaxation":
        for key, value in settings.items():
            if key != "omega" and np.ndim(value):
                raise CaseError(f"relaxation.{key} must be a single number")
            # Eqs. 4.12-4.13 square gamma and omega and multiply three values: keep each
            # within 1e100 so that no product overflows double precision
            largest = float(np.max(np.abs(value)))
            if largest > RELAXATION_MAX:
                raise CaseError(f"relaxation.{key} = {largest:g} is too large; its magnitude "
                                f"must be at most {RELAXATION_MAX:g} (Eqs. 4.12-4.13 square "
                                "it, which overflows double precision)")
    elif command == "navier-stokes":
        R = settings["R"]
        if np.any(R <= 0):
            raise CaseError(f"R = {float(np.min(R)):g} is not allowed; "
                            f"{name('navier_stokes', 'R')} must be > 0 (a log axis)")
