"""The rules of the studies' input, each written once: the study tables
(:mod:`~twosphere_cli.studies.tables`, what ``ts.*`` call) and the case resolver
(:func:`twosphere_cli.cases.resolve`, before anything is computed) call the same check.

A check raises :class:`~twosphere_cli.errors.UserError` (a swimmer outside its range:
:class:`~twosphere_cli.errors.ParameterError`, as the numeric core does), one line naming
the key and what is allowed.  The keys are the API's argument names (``delta``,
``exact_delta``, ``method``); ``name`` says how the caller names them (:class:`Names`):
the API by those names (:data:`ARGUMENTS`), the resolver by the flag or case-file key the
user typed (``--delta``, ``case.toml: swimmer.delta``, ``--d`` for a swimmer in units).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from ..errors import ParameterError, UserError
from ..physics.parameters import GROUPS, Swimmer, distinct_digits, overlapping

__all__ = ["Names", "ARGUMENTS", "renamed", "groups", "apart_at_rest", "refuse_below",
           "single", "harmonics_applies", "curves_computed", "optimum", "one_model",
           "power_grid"]


class Names(Protocol):
    """How a check names a key: ``name(key)`` as the caller gave it, ``name.label(key)`` a
    key it may not have given (``--method``, in advice)."""

    def __call__(self, key: str) -> str: ...

    def label(self, key: str) -> str: ...


class _Arguments:
    """The API's naming: every key by its argument name."""

    def __call__(self, key: str) -> str:
        return key

    def label(self, key: str) -> str:
        return key


#: The Python API's naming (:mod:`twosphere_cli.api`): keys by their argument names.
ARGUMENTS: Names = _Arguments()


def _named(methods) -> list[str]:
    """The methods' names (names, or from Python method objects)."""
    return [getattr(method, "name", method) for method in methods]


def renamed(error: ParameterError, name: Names) -> ParameterError:
    """The swimmer's refusal (``a = 0 is not allowed; a must be > 0``) naming the key as
    ``name`` does."""
    text = str(error)
    key = text.split(" ", 1)[0]
    return ParameterError(text.replace(f"; {key} must", f"; {name(key)} must", 1))


def groups(values: dict, name: Names = ARGUMENTS, skip_invalid: bool = False,
           grid: bool = False) -> None:
    """The groups' ranges (:class:`~twosphere_cli.physics.parameters.Swimmer`), ``R
    sigma`` within double precision, and the no-overlap rule at the worst combination of
    the lists (they combine as an outer product; ``None``: not given).  With
    ``skip_invalid`` overlapping points are skipped, but some point must be free of
    overlap; ``grid``: the refusal says that ``skip_invalid`` would serve."""
    least = {k: float(np.min(v)) for k, v in values.items() if k in GROUPS and v is not None}
    try:  # the ranges, in their one place (overflow and overlap are looked at below)
        with np.errstate(over="ignore"):
            Swimmer.from_groups(**{**dict.fromkeys(GROUPS, 1.0), **least})
    except ParameterError as error:
        if "is not allowed" in str(error):
            raise renamed(error, name) from None
    R = values.get("R")
    for key in ("sigma_a", "sigma_b"):  # the solvers work with rho_a = R sigma_a
        if R is not None and values.get(key) is not None and "R_a" not in values:
            product = float(np.max(R)) * float(np.max(values[key]))  # inf on overflow
            if not math.isfinite(product):
                raise ParameterError(f"R {key} overflows double precision ({name('R')}, "
                                     f"{name(key)}); give smaller values")
    eps, xi, delta = (values.get(key) for key in ("eps", "xi", "delta"))
    if eps is None or xi is None or delta is None:
        return
    if skip_invalid:  # the best combination overlaps: so does every other
        if overlapping(float(np.min(eps)), float(np.max(delta)), 1.0, float(np.min(xi))):
            raise ParameterError("every point of the grid has overlapping spheres (eps > "
                                 f"delta - 1 - xi); {name('skip_invalid')} leaves nothing "
                                 "to compute")
        return
    worst_eps, least_delta, largest_xi = (float(np.max(eps)), float(np.min(delta)),
                                          float(np.max(xi)))
    if overlapping(worst_eps, least_delta, 1.0, largest_xi):
        e, g = distinct_digits(worst_eps, least_delta - 1 - largest_xi)
        several = grid and any(np.ndim(v) for v in (xi, delta, eps))
        advice = f"; {name.label('skip_invalid')} skips such points of a grid" if several else ""
        raise ParameterError(f"the spheres overlap: eps = {e} > delta - 1 - xi = {g} "
                             f"({name('eps')}); the stroke amplitude must satisfy eps <= "
                             f"delta - 1 - xi{advice}")


def apart_at_rest(xi, delta, name: Names = ARGUMENTS) -> None:
    """The spheres of one swimmer (numbers ``xi``, ``delta``) apart at rest."""
    if float(delta) <= 1 + float(xi):
        raise ParameterError(f"the spheres overlap at rest: delta = {float(delta):g} <= 1 + "
                             f"xi = {1 + float(xi):g} ({name('delta')}, {name('xi')}); a "
                             "swimmer needs delta > 1 + xi")


def refuse_below(key: str, values, allowed: str = ">= 0", why: str = "",
                 name: Names = ARGUMENTS) -> None:
    """Refuse values of ``key`` outside ``allowed`` (``">= 0"`` or ``"> 0"``), naming the
    least; ``why``: the reason, appended (`` (a log axis)``)."""
    if np.any(values <= 0) if allowed == "> 0" else np.any(values < 0):
        raise UserError(f"{key} = {float(np.min(values)):g} is not allowed; {name(key)} must "
                        f"be {allowed}{why}")


def single(values: dict, rule: tuple, name: Names = ARGUMENTS) -> None:
    """Refuse a list where ``rule = (why, *keys)`` takes one number (``None``: not given)."""
    why, *keys = rule
    for key in keys:
        if values.get(key) is not None and np.ndim(values[key]):
            raise UserError(f"{name(key)} must be a single number ({np.size(values[key])} "
                            f"given): {why}")


def harmonics_applies(harmonics, methods, name: Names = ARGUMENTS) -> None:
    """``harmonics`` (the order) only beside the ``harmonics`` method by name; a method
    object carries its own options."""
    if harmonics is None or "harmonics" in _named(methods):
        return
    objects = any(not isinstance(method, str) for method in methods)
    raise UserError(f"{name('harmonics')} = {harmonics!r} applies only with "
                    f"{name.label('method')} harmonics (methods: "
                    f"{', '.join(_named(methods)) or 'none'})"
                    + ("; a method object carries its own options" if objects else ""))


def curves_computed(curves, methods, laws, name: Names = ARGUMENTS) -> None:
    """Every curve of a V(R) sweep that is none of its ``laws`` is among the methods."""
    missing = [c for c in curves or () if c not in laws and c not in _named(methods)]
    if missing:
        raise UserError(f"{name('curves')} = {', '.join(missing)} needs {name('method')} to "
                        f"include {', '.join(missing)}")


#: The least ``delta`` of each stroke rule (Sec. VII): ``d-2a`` needs ``eps = delta - 2 >
#: 0``, ``d-a-b`` room for a second sphere; with ``eps`` fixed, ``delta - 1 - eps`` above
#: this margin (both: the least radius ratio of
#: :func:`~twosphere_cli.studies.optimize.radius_ratio_bounds`, 1e-3).
_STROKE_BOUNDS = {"d-2a": 2.0, "d-a-b": 1.001}
_EPS_MARGIN = 1e-3


def optimum(delta, *, methods, eps=None, stroke=None, small_amplitude: bool = False,
            exact_delta=None, name: Names = ARGUMENTS) -> None:
    """The optimum radius ratio's input (Secs. VI, VII): the stroke ``eps`` or the rule
    ``stroke`` (default ``"d-2a"``), ``exact_delta`` only beside the first harmonic and a
    costly method, and a radius ratio without overlap at every ``delta`` (and
    ``exact_delta``) for the stroke (the small-amplitude theory needs ``delta > 1``)."""
    if eps is not None and stroke is not None:
        raise UserError(f"{name('eps')} and {name('stroke')} are mutually exclusive: give one")
    named = _named(methods)
    method = name.label("method")
    key, low = "delta", float(np.min(delta))
    if exact_delta is not None:
        if all(m == "first-harmonic" for m in named):
            raise UserError(f"{name('exact_delta')} applies only with {method} exact or "
                            "harmonics (it samples their optimum apart from the first "
                            "harmonic's)")
        if "first-harmonic" not in named:  # then delta would be used by no method
            raise UserError(f"{name('exact_delta')} applies only beside {method} "
                            "first-harmonic (it samples the costly optima apart from the "
                            "first harmonic's); without it give those delta values as "
                            f"{name.label('delta')}")
        if float(np.min(exact_delta)) < low:
            key, low = "exact_delta", float(np.min(exact_delta))
    if small_amplitude:
        if low <= 1:
            raise UserError(f"{key} = {low:g} is not allowed: {name(key)} must be > 1")
    elif eps is not None:
        worst = float(np.max(eps))
        if low - 1 - worst <= _EPS_MARGIN:
            raise UserError(f"no radius ratio avoids overlap at {key} = {low:g}, eps = "
                            f"{worst:g}: need {key} - 1 - eps > {_EPS_MARGIN:g} ({name(key)})")
    elif (stroke or "d-2a") == "d-2a" and low <= _STROKE_BOUNDS["d-2a"]:
        raise UserError(f"{key} = {low:g} is not allowed with stroke = 'd-2a' (eps = "
                        f"{key} - 2 must be > 0): {name(key)} must be > "
                        f"{_STROKE_BOUNDS['d-2a']:g}")
    elif stroke == "d-a-b" and low <= _STROKE_BOUNDS["d-a-b"]:
        raise UserError(f"{key} = {low:g} leaves no room for a second sphere: {name(key)} "
                        f"must be > {_STROKE_BOUNDS['d-a-b']:g}")


def one_model(models, why: str, name: Names = ARGUMENTS) -> None:
    """Refuse more than one model where the study takes one (``why``: what it does)."""
    if len(models) > 1:
        raise UserError(f"{name('model')} names {len(models)} models; {why}")


def power_grid(R_a, S_a, grid, name: Names = ARGUMENTS) -> None:
    """The power study's points (Sec. VIII): ``R_a >= 0``, ``S_a > 0``; pairs (``grid``
    false; ``None``: the default grid) need as many of each."""
    refuse_below("R_a", R_a, ">= 0", name=name)
    refuse_below("S_a", S_a, "> 0", name=name)
    if grid is not None and not grid and np.size(R_a) != np.size(S_a):
        raise UserError(f"pairs of ({name('R_a')}, {name('S_a')}) need as many R_a as S_a "
                        f"values (got {np.size(R_a)} and {np.size(S_a)})")
