"""Studies as DataFrames: each function returns the table its command writes as CSV
(:mod:`twosphere_cli.studies.tables`).  Groups are numbers, lists, 1-d arrays or pandas
Series (several combine as an outer product; a Series or Index passed for one group labels
the rows by its index); models and methods are names or objects, one or a list::

    import twosphere_cli as ts

    ts.sweep(xi=0.5, delta=3.5, eps=2, R=[0.1, 1, 10], method=["first-harmonic", "exact"])
    ts.sweep(over="eps", xi=0.625, delta=3.5, eps=[0.5, 1], sigma_a=8, sigma_b=8)  # R_x, V_x
    ts.optimize(delta=[3.5, 4])                            # xi_x, R_xx, V_xx
    ts.power(R_a=[0.1, 1, 10], S_a=[1, 2])

Bad input raises a ``ValueError`` (:class:`twosphere_cli.errors.UserError`) naming the
argument.  A swimmer in units: :func:`twosphere_cli.mean_swimming_speed`, or a case file
(:func:`run_case`).
"""

from __future__ import annotations

import numbers
from typing import Optional

import numpy as np
import pandas as pd

from . import cases, reproduce, runs
from .errors import UserError
from .physics.parameters import as_float_array
from .studies.reproduction import MEASURED_MODELS
from .studies import tables

__all__ = ["sweep", "optimize", "expand", "power", "navier_stokes", "run_case"]


def _groups(**values) -> dict:
    """Numbers or 1-d arrays of numbers as float arrays (``None``: left out)."""
    groups = {}
    for name, value in values.items():
        if value is None:
            continue
        array = as_float_array(name, value)
        if array.ndim > 1:
            raise UserError(f"{name} has shape {array.shape}: give numbers or 1-d arrays "
                            "(several combine as an outer product)")
        groups[name] = array
    return groups


def _indexed(table: pd.DataFrame, values: dict) -> pd.DataFrame:
    """Label the rows by the index of a pandas Series/Index argument (one of them)."""
    labelled = [(name, value) for name, value in values.items()
                if isinstance(value, (pd.Series, pd.Index)) and name in table]
    if len(labelled) != 1:
        return table
    name, series = labelled[0]
    index = series.index if isinstance(series, pd.Series) else series
    positions = pd.Index(np.asarray(series, dtype=float))
    if not positions.is_unique:
        return table
    where = positions.get_indexer(table[name].to_numpy(dtype=float))
    if (where < 0).any():
        return table
    table = table.copy()
    table.index = index[where]
    return table


def sweep(*, xi, delta, eps, R=None, sigma_a=1.0, sigma_b=None, model="oseen-dipole",
          method=None, harmonics: Optional[int] = None, over: Optional[str] = "R", curves=None,
          find: Optional[str] = None, skip_invalid: bool = False) -> pd.DataFrame:
    """``V`` over a grid of swimmers (the ``velocity`` / ``sweep-R`` table).

    ``xi, delta, eps, R, sigma_a, sigma_b``: the groups of Eq. 4.4; ``method`` default
    first-harmonic (or the methods among ``curves``: methods and the laws ``"asymptotic"``,
    ``"hubert"``, Eq. 6.1); ``harmonics``: the order of ``method="harmonics"`` (default 8).
    ``over="R"`` gives ``V`` at every point; another group (``"eps"``, ``"xi"``,
    ``"delta"``, ``"sigma_a"``, ``"sigma_b"``, ``"sigma"``; no ``R``) the peak ``R_x, V_x``
    over ``R`` at each of its values (Figs. 6, 7), or with ``find="reversal"`` the reversal
    ``R_rev``.  ``skip_invalid``: points whose spheres overlap stay as rows with a note.
    """
    over = over or "R"
    if (R is None) == (over == "R"):
        raise UserError("R is missing: a sweep over R needs it" if R is None else
                        f"R does not apply with over = {over!r}: the peak is searched over R")
    if over == "R" and find is not None:
        raise UserError("find does not apply with over = 'R': it is what a sweep over another "
                        "group finds over R at each value (peak or reversal)")
    if over == "sigma" and sigma_b is not None:
        raise UserError("sigma_b does not apply with over = 'sigma': sigma_b = sigma_a there")
    values = dict(xi=xi, delta=delta, eps=eps, R=R, sigma_a=sigma_a,
                  sigma_b=1.0 if sigma_b is None else sigma_b)
    solver = dict(models=model, methods=method, harmonics=harmonics, skip_invalid=skip_invalid)
    if over == "R" and not curves:  # the velocity table (sweep-R's V(R) orders R last)
        table = tables.velocity(_groups(**values), **{**solver, "methods": method or [
            "first-harmonic"]})
    else:
        table = tables.sweep(_groups(**values), over=over, curves=curves,
                             find=find or "peak", **solver)
    return _indexed(table, values)


def optimize(*, delta, sigma_a=1.0, sigma_b=1.0, eps=None, stroke: Optional[str] = None,
             model="oseen-dipole", method=None, harmonics: Optional[int] = None,
             small_amplitude: bool = False, exact_delta=None) -> pd.DataFrame:
    """The optimum radius ratio ``xi_x`` with ``R_xx``, ``V_xx`` at each ``delta`` (Sec. VII;
    ``small_amplitude=True``: Sec. VI, Figs. 3, 4), as ``twosphere optimize-xi``.

    The stroke is ``eps`` or the rule ``stroke`` (``"d-2a"``, default, or ``"d-a-b"``);
    ``method`` default first-harmonic; ``exact_delta``: the delta values of the exact and
    harmonics optima beside the first harmonic's at ``delta``.
    """
    groups = _groups(delta=delta, sigma_a=sigma_a, sigma_b=sigma_b, eps=eps,
                     exact_delta=exact_delta)
    table = tables.optimize(groups.pop("delta"), **groups, stroke=stroke, models=model,
                            methods=method, harmonics=harmonics,
                            small_amplitude=small_amplitude)
    return _indexed(table, {"delta": delta})


def expand(*, xi, delta, R, sigma_a=1.0, sigma_b=1.0, eps=None,
           model="oseen-dipole") -> pd.DataFrame:
    """The amplitude expansion of Sec. V against ``eps`` (default 61 values up to nine tenths
    of contact), as ``twosphere expand``."""
    values = dict(xi=xi, delta=delta, R=R, sigma_a=sigma_a, sigma_b=sigma_b, eps=eps)
    return _indexed(tables.expand(**_groups(**values), model=model), values)


def power(*, R_a=None, S_a=None, grid: Optional[bool] = None, xi=None, delta=None, eps=None,
          model="oseen-dipole", method=None, harmonics: Optional[int] = None,
          table1: bool = False) -> pd.DataFrame:
    """Dissipation, power and efficiency over ``(R_a, S_a)`` (Sec. VIII), as ``twosphere
    power`` (defaults: Table I's swimmer, a grid of ``R_a`` and ``S_a``, first-harmonic and
    exact); ``table1=True`` gives Table I.
    """
    values = dict(R_a=R_a, S_a=S_a, xi=xi, delta=delta, eps=eps)
    table = tables.power(**{k: v for k, v in values.items() if v is None}, **_groups(**values),
                         grid=grid, models=model, methods=method, harmonics=harmonics,
                         table1=table1)
    return _indexed(table, values)


def navier_stokes(model=None, R=None) -> pd.DataFrame:
    """The models' small-amplitude ``v2`` beside the shipped Navier-Stokes data, as
    ``twosphere navier-stokes``: per series the data, each model's ``v2`` there, the
    reversals and (at ``R``, default 0.05 to 1000) dense curves.

    ``model``: a name or object, or a list (default: the paper's three and
    oseen-dipole-streaming).
    """
    return tables.comparison(MEASURED_MODELS if model is None else model,
                             _groups(R=R).get("R"))


def _case_value(value):
    """A keyword argument of :func:`run_case` as a case-document value."""
    if isinstance(value, (str, bool, np.bool_)):
        return bool(value) if isinstance(value, np.bool_) else value
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, (list, tuple, np.ndarray, pd.Series, pd.Index)):
        return [_case_value(item) for item in value]
    return [value]  # an object: a Model or a Method


def run_case(path, **values) -> pd.DataFrame:
    """The table of a case file (a path, or a shipped case's name such as ``"fig05"``),
    with ``values`` (case keys as keyword arguments, ``R=[1, 3]``) overriding the file's.
    Bad input is refused as the command line refuses it, naming the keys."""
    path = reproduce.find_case(path)
    document: dict = {}
    labels = {}
    for name, value in values.items():
        section = next((section for section, keys in cases.SCHEMA.items()
                        if isinstance(keys, dict) and name in keys), None)
        if section is None:
            raise TypeError(f"unexpected argument {name!r} (not a key of a case file)")
        document.setdefault(section, {})[name] = _case_value(value)
        labels[section, name] = name
    case = cases.resolve(cases.command_of(path), path, document, labels=labels)
    return _indexed(runs.run(case).table, values)
