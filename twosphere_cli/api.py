"""Studies as DataFrames, for notebooks and scripts: the commands without the command line.

Each function takes the case values as keyword arguments (numbers, lists, numpy arrays or
pandas Series; several arrays combine as an outer product), resolves them exactly as the
command line does (:func:`twosphere_cli.cases.resolve`: the same validation, the same
refusals) and returns the table that the command writes as CSV::

    import numpy as np
    import twosphere_cli as ts

    ts.sweep(xi=0.5, delta=3.5, eps=2, R=np.geomspace(0.1, 10, 5),
             method=["first-harmonic", "exact"])          # 10 rows: V, error_estimate, note
    ts.sweep(over="eps", xi=0.625, delta=3.5, eps=np.linspace(0.1, 1.8, 5),
             sigma_a=8, sigma_b=8)                         # R_x, V_x per eps
    ts.optimize(delta=[3.5, 4])                            # xi_x, R_xx, V_xx
    ts.expand(xi=0.5, delta=3.5, R=2, eps=np.linspace(0, 1.5, 7))
    ts.power(R_a=[0.1, 1, 10], S_a=[1, 2])
    ts.sweep(over="eps", xi=0.5, delta=3.5, eps=[0.5, 1, 2], find="reversal",
             model="oseen-dipole-streaming", method="exact")   # R_rev per eps
    ts.navier_stokes(model=["oseen-dipole", "oseen-dipole-streaming"])   # v2 beside the data

A pandas Series (or Index) passed for one group keeps its index: the rows of the result are
labelled by it (repeated for each model and method).  Bad input raises
:class:`twosphere_cli.errors.UserError` (a ``ValueError``) with the same one-line message
as the command line.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
import pandas as pd

from . import cases, reproduce, runs

__all__ = ["sweep", "optimize", "expand", "power", "navier_stokes", "run_case"]

#: Argument -> (section, key) of the case document.
_KEYS = {
    **{key: ("swimmer", key) for key in cases.GROUP_KEYS + cases.UNIT_KEYS},
    "stroke": ("swimmer", "stroke"), "skip_invalid": ("swimmer", "skip_invalid"),
    **{key: ("fluid", key) for key in ("R",) + cases.FLUID_UNIT_KEYS},
    "model": ("solver", "model"), "method": ("solver", "method"),
    "harmonics": ("solver", "harmonics"),
    "over": ("sweep", "over"), "curves": ("sweep", "curves"), "find": ("sweep", "find"),
    "small_amplitude": ("optimize", "small_amplitude"),
    "exact_delta": ("optimize", "exact_delta"),
    "R_a": ("power", "R_a"), "S_a": ("power", "S_a"), "grid": ("power", "grid"),
    "table1": ("power", "table1"),
}
#: Messages name a value by its argument, not by a flag of the command line.
_LABELS = {key: name for name, key in _KEYS.items()}
#: Groups whose column in the result holds the input values unchanged (for the index).
_INDEXABLE = ("xi", "delta", "eps", "R", "sigma_a", "sigma_b", "R_a", "S_a")


def _case_value(name: str, value: Any):
    """A keyword argument as a case-document value."""
    if isinstance(value, (bool, np.bool_)):
        if name not in ("skip_invalid", "small_amplitude", "grid", "table1"):
            raise cases.CaseError(f"{name} = {value!r}: a number or an array is expected")
        return bool(value)
    if isinstance(value, str):
        if name in ("model", "method", "curves", "over", "stroke", "find"):
            return value
        raise cases.CaseError(f"{name} = {value!r}: a number or an array is expected, not a "
                              "string")
    if name in ("model", "method", "curves"):  # one object (a Model, a Method) or several
        return list(value) if isinstance(value, (list, tuple)) else [value]
    if name == "harmonics":
        return int(value) if float(value) == int(value) else value
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise cases.CaseError(f"{name} = {value!r}: a number or an array of numbers is "
                              "expected")
    if array.ndim > 1:
        raise cases.CaseError(f"{name} has shape {array.shape}: give 1-d arrays (several combine "
                         "as an outer product)")
    return [float(v) for v in array] if array.ndim else float(array)


def _document(values: dict) -> dict:
    document: dict = {}
    for name, value in values.items():
        if value is None:
            continue
        if name not in _KEYS:
            raise TypeError(f"unexpected argument {name!r}; allowed: {', '.join(_KEYS)}")
        section, key = _KEYS[name]
        document.setdefault(section, {})[key] = _case_value(name, value)
    return document


def _indexed(table: pd.DataFrame, values: dict) -> pd.DataFrame:
    """Label the rows by the index of a pandas Series/Index argument (one of them)."""
    labelled = [(name, value) for name, value in values.items()
                if isinstance(value, (pd.Series, pd.Index)) and name in _INDEXABLE
                and name in table]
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


def _table(command: str, values: dict) -> pd.DataFrame:
    case = cases.resolve(command, None, _document(values), labels=_LABELS)
    return _indexed(runs.run(case).table, values)


def sweep(*, over: Optional[str] = None, curves=None, **values) -> pd.DataFrame:
    """``V`` over a grid of swimmers (the ``velocity`` / ``sweep-R`` table).

    Parameters
    ----------
    over : str, optional
        ``None`` (default): ``V`` at every point of the grid, as ``twosphere velocity``.
        ``"R"`` with ``curves``: ``V(R)`` with the small-amplitude laws as ``twosphere
        sweep-R``.  A group (``"eps"``, ``"xi"``, ``"delta"``, ``"sigma_a"``, ``"sigma_b"``,
        ``"sigma"``): the peak ``R_x, V_x`` at each of its values (Figs. 6, 7), or with
        ``find="reversal"`` the reversal ``R_rev`` where ``V(R)`` turns negative.
    curves : sequence of str, optional
        With ``over="R"``: methods and ``"asymptotic"``, ``"hubert"`` (Eq. 6.1).
    **values
        ``xi, delta, eps, R, sigma_a, sigma_b`` (or units ``a, b, d, f, rho_a, rho_b, eta,
        rho, omega``), ``model``, ``method``, ``harmonics``, ``skip_invalid``.

    Returns
    -------
    pandas.DataFrame
        The columns of the command's CSV, with ``note`` saying why a value is missing or
        should not be trusted.
    """
    if over in (None, "R") and curves is None:
        return _table("velocity", values)
    return _table("sweep-R", {**values, "over": over, "curves": curves})


def optimize(**values) -> pd.DataFrame:
    """The optimum radius ratio ``xi_x`` with ``R_xx``, ``V_xx`` at each ``delta`` (Sec. VII;
    ``small_amplitude=True``: Sec. VI, Figs. 3, 4), as ``twosphere optimize-xi``.

    Arguments: ``delta``, ``sigma_a``, ``sigma_b``, ``eps`` or ``stroke``, ``model``,
    ``method``, ``harmonics``, ``small_amplitude``, ``exact_delta`` (the exact and harmonics
    optima at other delta values).
    """
    return _table("optimize-xi", values)


def expand(**values) -> pd.DataFrame:
    """The amplitude expansion of Sec. V against ``eps``, as ``twosphere expand``.

    Arguments: ``xi``, ``delta``, ``R`` (or ``eta, rho, omega``), ``sigma_a``, ``sigma_b``,
    ``eps``, ``model``.
    """
    return _table("expand", values)


def power(**values) -> pd.DataFrame:
    """Dissipation, power and efficiency over ``(R_a, S_a)`` (Sec. VIII), as ``twosphere
    power``; ``table1=True`` gives Table I.

    Arguments: ``R_a``, ``S_a``, ``grid``, ``xi``, ``delta``, ``eps``, ``model``, ``method``,
    ``harmonics``, ``table1``.
    """
    return _table("power", values)


def navier_stokes(model=None, R=None) -> pd.DataFrame:
    """The models' small-amplitude ``v2`` beside the shipped Navier-Stokes data, as
    ``twosphere navier-stokes``: per series the data, each model's ``v2`` there, the
    reversals and (at ``R``, default 0.05 to 1000) dense curves.

    ``model``: a name or a list (default: the paper's three and oseen-dipole-streaming).
    """
    document: dict = {}
    if model is not None:
        document["solver"] = {"model": _case_value("model", [model] if isinstance(
            model, str) else model)}
    if R is not None:
        document["navier_stokes"] = {"R": _case_value("R", R)}
    return runs.run(cases.resolve("navier-stokes", None, document, labels=_LABELS)).table


def run_case(path, **values) -> pd.DataFrame:
    """The table of a case file (a path, or a shipped case's name such as ``"fig05"``),
    with ``values`` overriding the file's."""
    path = reproduce.find_case(path)
    case = cases.resolve(cases.command_of(path), path, _document(values), labels=_LABELS)
    return _indexed(runs.run(case).table, values)
