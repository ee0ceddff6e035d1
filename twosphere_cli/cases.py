"""TOML case files: schema, loading (tomllib), validation, flag overrides, dumping (tomli-w).

A case says what to compute.  Every value may come from the file or from a flag (flags win);
where flags suffice no file is needed.  The resolved case (defaults filled in, package
version recorded) is written beside the outputs so that any result can be re-run exactly.

Schema (every section and key optional; see ``SCHEMA`` and the README)::

    command = "sweep-R"              # the subcommand the case is for (used by reproduce)
    title = "Fig. 5"

    [swimmer]                        # groups ...
    xi = 0.5                         # b/a
    delta = 3.5                      # d/a
    eps = 2.0                        # f/a   (or stroke = "d-a-b" | "d-2a")
    sigma_a = 1.0                    # rho_a/rho
    sigma_b = 1.0                    # rho_b/rho
    # ... or units: a, b, d, f, rho_a, rho_b (with [fluid] eta, rho, omega)

    [fluid]
    R = { start = 0.01, stop = 100, num = 121, spacing = "log" }   # or eta, rho, omega

    [solver]
    model = ["oseen-dipole"]         # oseen | oseen-star | oseen-dipole
    method = ["exact", "first-harmonic"]
    harmonics = 8

    [sweep]                          # sweep-R
    over = "R"                       # or eps, xi, delta, sigma_a, sigma_b: R_x, V_x per value
    curves = ["exact", "first-harmonic", "asymptotic", "hubert"]

    [optimize]                       # optimize-xi: over xi (and R) at each swimmer.delta,
    small_amplitude = false          # with swimmer.stroke (default "d-2a") or swimmer.eps

    [expand]                         # expand: the eps values of the V^(1)(eps) curve
    eps = { start = 0, stop = 1.5, num = 61 }

    [power]                          # power
    R_a = [0.1, 1, 10, 100]
    S_a = [1, 2]
    grid = true

    [relaxation]                     # relaxation (Fig. 1): Eqs. 4.11-4.12
    omega = { start = 0.01, stop = 1000, num = 241, spacing = "log" }
    chi0 = 1.0
    gamma = 1.0
    chi02 = -1.0
    gamma2 = 10.0

    [figure]
    quantity = "R_x"                 # which quantity a one-figure case draws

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
import pathlib
import tomllib
from typing import Any

import numpy as np
import tomli_w

from .errors import UserError
from .physics.models import MODELS
from .solvers import METHODS

__all__ = [
    "CaseError",
    "SCHEMA",
    "CURVES",
    "SWEEP_VARIABLES",
    "load_case",
    "parse_case",
    "merge",
    "resolve_values",
    "parse_flag_value",
    "dump_case",
    "points_in",
    "MAX_POINTS",
]

#: Curves ``sweep-R`` can draw: the three methods and the two small-amplitude laws.
CURVES = ("exact", "first-harmonic", "harmonics", "asymptotic", "hubert")
#: Groups ``sweep --over`` can sweep (R_x, V_x at each value).
SWEEP_VARIABLES = ("R", "eps", "xi", "delta", "sigma_a", "sigma_b", "sigma")
STROKES = ("d-2a", "d-a-b")
FIGURE_FORMATS = ("png", "pdf", "svg")
#: Larger evaluations need ``--force`` (10^7 first-harmonic points take a few seconds).
MAX_POINTS = 20_000_000


class CaseError(UserError):
    """Invalid or inconsistent case input; the message names the key or flag."""


@dataclasses.dataclass(frozen=True)
class Kind:
    """What a key holds: ``number`` (value spec), ``names`` (list of choices), ``choice``,
    ``int``, ``bool`` or ``text``."""

    kind: str
    choices: tuple[str, ...] = ()
    minimum: float | None = None


NUMBER = Kind("number")
SCHEMA: dict[str, Any] = {
    "command": Kind("text"),
    "title": Kind("text"),
    "swimmer": {
        **{key: NUMBER for key in ("xi", "delta", "eps", "sigma_a", "sigma_b",
                                   "a", "b", "d", "f", "rho_a", "rho_b")},
        "stroke": Kind("choice", STROKES),
    },
    "fluid": {key: NUMBER for key in ("R", "eta", "rho", "omega")},
    "solver": {
        "model": Kind("names", tuple(MODELS)),
        "method": Kind("names", tuple(METHODS)),
        "harmonics": Kind("int", minimum=1),
    },
    "sweep": {"over": Kind("choice", SWEEP_VARIABLES), "curves": Kind("names", CURVES)},
    "optimize": {"small_amplitude": Kind("bool")},
    "expand": {"eps": NUMBER},
    "power": {"R_a": NUMBER, "S_a": NUMBER, "grid": Kind("bool"), "table1": Kind("bool")},
    "output": {"dir": Kind("text"), "name": Kind("text"), "figure": Kind("bool"),
               "figure_formats": Kind("names", FIGURE_FORMATS)},
    "relaxation": {key: NUMBER for key in ("omega", "chi0", "gamma", "chi02", "gamma2")},
    "figure": {"quantity": Kind("choice", ("V", "R_x", "V_x", "xi_x", "R_xx", "V_xx",
                                           "D_hat", "L", "V_2xx_per_eps2", "R_2xx")),
               "xscale": Kind("choice", ("linear", "log")),
               "yscale": Kind("choice", ("linear", "log"))},
    "twosphere_version": Kind("text"),
}


# --------------------------------------------------------------------------- values
def _suggest(key: str, valid) -> str:
    close = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.5)
    return f"; did you mean {close[0]!r}?" if close else f"; valid keys: {', '.join(valid)}"


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CaseError(f"{where} = {value!r} is not a number")
    if not math.isfinite(value):
        raise CaseError(f"{where} = {value!r} must be finite")
    return float(value)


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


def spec_size(spec) -> int:
    """How many numbers a validated value spec stands for, without making them."""
    if isinstance(spec, dict):
        return int(spec["num"])
    return len(spec) if isinstance(spec, list) else 1


def points_in(case: dict) -> tuple[int, str]:
    """The size of the outer product of every numeric value in ``case`` (no arrays made),
    and which keys hold more than one value (``"fluid.R (121)"``)."""
    total, keys = 1, []
    for section, kinds in SCHEMA.items():
        if isinstance(kinds, dict):
            for key, value in case.get(section, {}).items():
                if kinds.get(key) is NUMBER:
                    size = spec_size(value)
                    if section == "power" and key == "S_a" and case["power"].get("grid") is False:
                        size = 1  # --pairs: S_a goes along with R_a
                    total *= size
                    if size > 1:
                        keys.append(f"{section}.{key} ({size:,})")
    return total, ", ".join(keys)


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
            return _value(flag, [float(part) for part in text.split(",") if part.strip()])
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
        if isinstance(value, bool) or not isinstance(value, int) or value < (kind.minimum or 0):
            raise CaseError(f"{where} = {value!r} must be a whole number >= {kind.minimum:g}")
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


def parse_case(document: dict, source: str = "case") -> dict:
    """Validate a case document against :data:`SCHEMA` (unknown keys are errors)."""
    case: dict[str, Any] = {}
    for key, value in document.items():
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
                section[inner] = _check(f"{key}.{inner}", kind[inner], item)
            case[key] = section
        else:
            case[key] = _check(key, kind, value)
    return case


def load_case(path) -> dict:
    """Read and validate a TOML case file; syntax errors name the line and column."""
    path = pathlib.Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise CaseError(f"cannot read case file {str(path)!r}: {error.strerror}") from None
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise CaseError(f"{path}: invalid TOML: {error}") from None
    return parse_case(document, str(path))


def merge(base: dict, overrides: dict) -> dict:
    """``base`` with ``overrides`` on top, section by section (overrides win)."""
    merged = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict):
            merged.setdefault(key, {}).update(value)
        else:
            merged[key] = value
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
UNIT_KEYS = ("a", "b", "d", "f", "rho_a", "rho_b")
GROUP_KEYS = ("xi", "delta", "eps", "sigma_a", "sigma_b")


def resolve_values(case: dict, defaults: dict[str, Any]) -> dict[str, np.ndarray]:
    """The swimmer and fluid as dimensionless groups (arrays), with consistency checks.

    Returns the groups ``xi, delta, eps, R, sigma_a, sigma_b`` (each a 0-d or 1-d array, not
    yet combined) converted from units where units were given.  ``eps`` is ``None`` when a
    stroke rule stands in for it.  With units, ``speed`` says how to turn ``V`` into the
    mean speed in those units.
    """
    swimmer = case.get("swimmer", {})
    fluid = case.get("fluid", {})
    units = [k for k in UNIT_KEYS if k in swimmer]
    groups = [k for k in GROUP_KEYS if k in swimmer]
    if "eps" in swimmer and "f" in swimmer:
        raise CaseError("swimmer.eps and swimmer.f are mutually exclusive (give one)")
    if "R" in fluid and any(k in fluid for k in ("eta", "rho", "omega")):
        raise CaseError("fluid.R and fluid.eta/rho/omega are mutually exclusive (give R, or "
                        "eta, rho and omega)")
    if "stroke" in swimmer and ("eps" in swimmer or "f" in swimmer):
        raise CaseError("swimmer.stroke and swimmer.eps/f are mutually exclusive")
    if units and groups:
        raise CaseError(f"give the swimmer as groups or in units, not both: got "
                        f"{', '.join('swimmer.' + k for k in groups + units)}")
    out: dict[str, Any] = {}
    if units:
        missing = [k for k in ("a", "b", "d") if k not in swimmer]
        if missing:
            raise CaseError(f"a swimmer in units needs {', '.join('swimmer.' + k for k in missing)}")
        fluid_missing = [k for k in ("eta", "rho", "omega") if k not in fluid]
        if fluid_missing:
            raise CaseError("a swimmer in units needs the fluid in units too: missing "
                            + ", ".join("fluid." + k for k in fluid_missing))
        a, b, d = (values_of(swimmer[k]) for k in ("a", "b", "d"))
        eta, rho, omega = (values_of(fluid[k]) for k in ("eta", "rho", "omega"))
        rho_a = values_of(swimmer.get("rho_a", 0.0))
        rho_b = values_of(swimmer.get("rho_b", 0.0))
        # each list must map onto one group, so that lists still combine as an outer product
        for name, arr in (("swimmer.a", a), ("fluid.rho", rho)):
            if arr.ndim:
                raise CaseError(f"{name} must be a single number (it enters several groups)")
        if sum(arr.ndim > 0 for arr in (eta, omega)) > 1:
            raise CaseError("fluid.eta and fluid.omega cannot both be lists (both enter R)")
        for name, arr in dict(a=a, b=b, d=d, eta=eta, omega=omega, rho=rho).items():
            if np.any(arr <= 0):
                raise CaseError(f"{name} = {arr.flat[0]:g} is not allowed; {name} must be > 0")
        for name, arr in dict(rho_a=rho_a, rho_b=rho_b).items():
            if np.any(arr < 0):
                raise CaseError(f"{name} must be >= 0")
        if "f" in swimmer:  # checked here, in the user's units, not later as eps
            f = values_of(swimmer["f"])
            if np.any(f < 0):
                raise CaseError(f"f = {f.min():g} is not allowed; f must be >= 0")
            # lists combine as an outer product, so the worst combination is evaluated
            f_max, d_min, b_max = f.max(), d.min(), b.max()
            if f_max > d_min - a - b_max + 1e-12 * d_min:
                raise CaseError(f"the spheres overlap: f = {f_max:g} > d - a - b = "
                                f"{d_min - a - b_max:g} (a = {float(a):g}, b = {b_max:g}, "
                                f"d = {d_min:g}); the stroke amplitude must satisfy "
                                "f <= d - a - b")
        densities_missing = [k for k in ("rho_a", "rho_b") if k not in swimmer]
        if densities_missing:  # no silent massless spheres
            raise CaseError("a swimmer in units needs the sphere densities: missing "
                            + ", ".join("swimmer." + k for k in densities_missing)
                            + " (--rho-a, --rho-b; 0 for massless spheres)")
        out.update(xi=b / a, delta=d / a, R=a**2 * omega * rho / eta,
                   sigma_a=rho_a / rho, sigma_b=rho_b / rho)
        out["eps"] = values_of(swimmer["f"]) / a if "f" in swimmer else None
        # mean speed = V a omega; with omega swept, a omega = R eta / (a rho) follows R
        out["speed"] = (("per_R", float(eta / (a * rho))) if omega.ndim
                        else ("constant", float(a * omega)))
    else:
        for key in ("xi", "delta", "sigma_a", "sigma_b"):
            out[key] = values_of(swimmer[key]) if key in swimmer else (
                None if defaults.get(key) is None else np.asarray(defaults[key], dtype=float))
        out["eps"] = values_of(swimmer["eps"]) if "eps" in swimmer else (
            None if defaults.get("eps") is None or "stroke" in swimmer
            else np.asarray(defaults["eps"], dtype=float))
        if any(k in fluid for k in ("eta", "rho", "omega")):
            missing = [k for k in ("eta", "rho", "omega") if k not in fluid]
            if missing:
                raise CaseError("fluid in units needs " + ", ".join("fluid." + k for k in missing))
            eta, rho, omega = (values_of(fluid[k]) for k in ("eta", "rho", "omega"))
            out["R"] = omega * rho / eta  # a = 1 in the groups
        else:
            out["R"] = values_of(fluid["R"]) if "R" in fluid else (
                None if defaults.get("R") is None else np.asarray(defaults["R"], dtype=float))
    return out

