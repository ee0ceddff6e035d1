"""One table per command: what ``twosphere COMMAND`` writes as CSV and ``ts.*`` returns.

The command line (:mod:`twosphere_cli.runs`, from a resolved case) and the Python API
(:mod:`twosphere_cli.api`) both call these functions, so the numbers, columns, statuses and
notes are the same by either route.  Numbers or 1-d arrays in (several arrays combine as an
outer product, :func:`~twosphere_cli.studies.sweeps.combine`), models and methods by name or
as objects, a :class:`pandas.DataFrame` out.  A value the numerics cannot take raises a
``ValueError`` naming it (the swimmer's groups are checked by
:class:`~twosphere_cli.physics.parameters.Swimmer`).  No files, no figures.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Optional

import numpy as np
import pandas as pd

from ..errors import UserError
from ..physics.parameters import Swimmer, overlapping, scale_number
from ..solvers import flag_non_finite, solve
from . import asymptotics, checks, expansion, navier_stokes, optimize as searches
from . import power as power_study, sweeps

__all__ = ["velocity", "sweep", "optimize", "optimize_at_R", "expand", "power", "comparison",
           "Units", "in_units", "UNIT_COLUMNS", "LAWS", "SWEPT", "FINDS"]

#: The small-amplitude laws a V(R) sweep draws beside the methods (Eq. 6.1).
LAWS = ("asymptotic", "hubert")
#: What a sweep runs over: ``R`` (V(R)), or a group whose peak over R is searched at each of
#: its values (``sigma``: ``sigma_a = sigma_b``).
SWEPT = ("R", "eps", "xi", "delta", "sigma_a", "sigma_b", "sigma")
#: What a sweep over another group finds at each value: the peak over R, or the reversal.
FINDS = ("peak", "reversal")
#: The groups of a V(R) sweep in column order (``R`` last, varying fastest).
V_OF_R = ("xi", "delta", "eps", "sigma_a", "sigma_b", "R")
#: The note of every row of a swimmer without fluid inertia (``R_a``, ``R_b`` given).
INERTIALESS = ("no fluid inertia (rho = 0): R = 0, sigma_a and sigma_b infinite, R_a and R_b "
               "the spheres' inertia")
#: The groups each study takes as one number, and why (:func:`~.checks.single`).
EXPAND_ONE = ("expand expands V^(1)(eps) of one swimmer", "xi", "delta", "R", "sigma_a",
              "sigma_b")
POWER_ONE = ("the power study is over (R_a, S_a)", "xi", "delta", "eps")
AT_R_ONE = ("the optimum at a fixed R takes one stroke amplitude", "eps")
#: Why expand takes one model (:func:`~.checks.one_model`).
EXPAND_ONE_MODEL = "expand expands one model at a time"


def _valid(points: dict, skip_invalid: bool) -> Optional[np.ndarray]:
    """Where the spheres do not overlap, if ``skip_invalid`` and some do (``None``: all;
    :func:`~.checks.groups` has refused a grid without such a point)."""
    if not skip_invalid:
        return None  # checks.groups has refused an overlap, naming it
    shape = np.broadcast_shapes(*(np.shape(v) for v in points.values()))  # open grids too
    valid = np.broadcast_to(~overlapping(points["eps"], points["delta"], 1.0, points["xi"]),
                            shape).ravel()
    return None if valid.all() else valid


def _one(values, name: str) -> list:
    """A name or object, or a sequence of them, as a list."""
    listed = list(values) if isinstance(values, (list, tuple)) else [values]
    if not listed:
        raise UserError(f"{name} is empty: give one or more")
    return listed


def _methods(methods, harmonics) -> list:
    """The methods as a list; ``harmonics`` only beside the ``harmonics`` method by name."""
    methods = _one(methods, "method")
    checks.harmonics_applies(harmonics, methods)
    return methods


@dataclasses.dataclass(frozen=True)
class Units:
    """A swimmer given in units (any consistent system): the radius ``a`` and fluid density
    ``rho`` (numbers), the viscosity ``eta`` and frequency ``omega`` (a number, or the 1-d
    array the groups' ``R`` was made of; at most one of them); ``omega`` is ``None`` where
    the run searches the frequency itself (a peak or optimum over ``R``)."""

    a: float
    rho: float
    eta: np.ndarray
    omega: Optional[np.ndarray] = None

    def frequency(self, R):
        """The frequency of scale number ``R`` at the given viscosity (a number): ``R`` is
        linear in ``omega``, so ``R`` over :func:`scale_number` at unit frequency (Sec. I)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.asarray(R, dtype=float) / scale_number(self.a, 1.0, self.rho, self.eta)


#: The dimensional column beside each group column of a swimmer given in units: lengths in
#: units of ``a``, densities of ``rho``, frequencies through :meth:`Units.frequency`, speeds
#: and powers at their frequency (:data:`_SPEED_OF`, :func:`in_units`).
UNIT_COLUMNS = {"xi": "b", "delta": "d", "eps": "f", "xi_x": "b_x", "sigma_a": "rho_a",
                "sigma_b": "rho_b", "R": "omega", "R_x": "omega_x", "R_xx": "omega_xx",
                "R_2xx": "omega_2xx", "R_rev": "omega_rev", "R_peak": "omega_peak",
                "V": "mean_speed", "V_x": "mean_speed_x", "V_xx": "mean_speed_xx",
                "V_peak": "mean_speed_peak", "V1": "mean_speed1",
                "V1_expanded": "mean_speed1_expanded", "V_eps2": "mean_speed_eps2",
                "V_eps4": "mean_speed_eps4", "V_exact": "mean_speed_exact",
                "v2": "mean_speed_per_f2", "D_hat": "P"}
#: Each speed column: the frequency column it is at and the power of ``a`` it is in units
#: of times that frequency (``V a omega``; ``v2 = V/eps^2`` gives ``v2 omega/a = speed/f^2``).
_SPEED_OF = {"V": ("omega", 1), "V_x": ("omega_x", 1), "V_xx": ("omega_xx", 1),
             "V_peak": ("omega_peak", 1), "v2": ("omega", -1),
             **dict.fromkeys(("V1", "V1_expanded", "V_eps2", "V_eps4", "V_exact"), ("omega", 1))}


def in_units(table: pd.DataFrame, units: Optional[Units]) -> pd.DataFrame:
    """The table with the dimensional column beside each group column it has
    (:data:`UNIT_COLUMNS`), for a swimmer given in ``units`` (``None``: as it is).

    Lengths are ``a`` times their ratios, densities ``rho`` times theirs; a row's ``omega``
    is the given frequency, or where the frequency was swept the one of the row's ``R``;
    every other ``R`` column (an optimum, a reversal) becomes the frequency that gives it at
    the row's viscosity (:meth:`Units.frequency`); a speed ``V`` becomes the mean speed
    ``V a omega`` at its own frequency (Eq. 1.2; the row's frequency where the table has no
    ``R``), the small-amplitude ``v2`` the mean speed per squared amplitude ``v2 omega/a``,
    the dissipation ``D_hat`` the power ``P = 8 pi eta omega^2 a^3 D_hat`` (Eq. 8.4).
    Without fluid inertia (``rho = 0``, ``R = 0``) no ``R`` is a frequency: only the given
    ``omega``, ``mean_speed`` are added.
    """
    if units is None:
        return table
    table = table.copy()
    inertial = units.rho > 0
    if units.omega is not None and np.ndim(units.omega) == 0:  # the given frequency
        rows = pd.Series(float(units.omega), index=table.index)
    elif units.omega is not None and "R" in table:  # swept: the frequency of the row's R
        rows = pd.Series(units.frequency(table["R"]), index=table.index)
    else:  # searched: only the optima have a frequency
        rows = None
    columns = {}
    for group, column in UNIT_COLUMNS.items():
        if group not in table:
            continue
        values = table[group]
        if column in ("b", "d", "f", "b_x"):
            columns[column] = values * units.a
        elif column in ("rho_a", "rho_b"):
            if inertial:
                columns[column] = values * units.rho
        elif column == "omega":
            if rows is not None:
                columns[column] = rows
        elif column.startswith("omega"):
            if inertial:
                columns[column] = _frequency(units, values, table.get("R"), rows)
    frequencies = {"omega": rows, **columns}
    for speed, (frequency, power) in _SPEED_OF.items():
        if speed in table and frequencies.get(frequency) is not None:
            columns[UNIT_COLUMNS[speed]] = table[speed] * units.a**power * frequencies[frequency]
    if "D_hat" in table and rows is not None:  # eta of the row: R is linear in 1/eta
        eta = (units.eta if np.ndim(units.eta) == 0
               else scale_number(units.a, rows, units.rho, 1.0) / table["R"])
        columns["P"] = 8 * np.pi * eta * rows**2 * units.a**3 * table["D_hat"]
    for group, column in UNIT_COLUMNS.items():  # each beside its group
        if column in columns:
            table.insert(table.columns.get_loc(group) + 1, column, columns[column])
    return table


def _frequency(units: Units, R, row_R, rows):
    """The frequency of the scale numbers ``R`` at each row's viscosity: the given one, or
    where ``eta`` is a list (the frequency then given) the one that gives the row's
    ``row_R`` at the row's frequency ``rows`` (``R`` is linear in ``omega``)."""
    if np.ndim(units.eta) == 0:
        return units.frequency(R)
    with np.errstate(divide="ignore", invalid="ignore"):
        return R * rows / row_R


def velocity(groups: dict, *, models=("oseen-dipole",), methods=("first-harmonic",),
             harmonics: Optional[int] = None, skip_invalid: bool = False, laws=(),
             evaluate=None,
             order=sweeps.GROUPS) -> pd.DataFrame:
    """``V`` at every point of the grid, for each model and method (``twosphere velocity``).

    Parameters
    ----------
    groups : dict
        ``xi, delta, eps, R, sigma_a, sigma_b`` (Eq. 4.4), numbers or 1-d arrays; without
        fluid inertia also the spheres' ``R_a, R_b`` (with ``R = 0``).
    models, methods : sequence of names or objects
    harmonics : int, optional
        The order of the ``harmonics`` method where it is given by name (default 8).
    skip_invalid : bool
        Points whose spheres overlap stay as rows with status ``SKIPPED`` (else refused).
    laws : sequence of str
        :data:`LAWS` to add as rows (a V(R) sweep).
    evaluate : callable, optional
        The chunked evaluator (:func:`~twosphere_cli.studies.sweeps.velocity_table`).
    order : sequence of str
        The groups in column order, the last varying fastest.
    """
    inertialess = "R_a" in groups
    keys = tuple(order) + (("R_a", "R_b") if inertialess else ())
    swimmers = {key: groups[key] for key in keys}
    checks.groups(swimmers, skip_invalid=skip_invalid, grid=True)
    points = sweeps.open_grid(swimmers)
    table = sweeps.velocity_table(points, models=_one(models, "model"),
                                  methods=_methods(methods, harmonics),
                                  harmonics=harmonics or 8, evaluate=evaluate,
                                  valid=_valid(points, skip_invalid), laws=laws)
    if inertialess:
        table["note"] = (table["note"] + "; " + INERTIALESS).str.removeprefix("; ")
    return table


def sweep(groups: dict, *, over: str = "R", curves=None, find: str = "peak",
          models=("oseen-dipole",), methods=None, harmonics: Optional[int] = None,
          skip_invalid: bool = False, evaluate=None) -> pd.DataFrame:
    """``V(R)`` with the laws among ``curves`` (``over="R"``, Fig. 5), or at every value of
    another group the peak ``R_x, V_x`` over ``R`` (Figs. 6, 7) or with ``find="reversal"``
    the reversal ``R_rev`` (``twosphere sweep-R``).

    ``methods`` default: the methods among ``curves``, else first-harmonic.  ``over="sigma"``
    sets ``sigma_b = sigma_a``.  The other arguments are those of :func:`velocity`.
    """
    if over not in SWEPT:
        raise UserError(f"over = {over!r} is not known; allowed: {', '.join(SWEPT)}")
    curves = list(curves or ())
    if methods is None:
        methods = [c for c in curves if c not in LAWS] or ["first-harmonic"]
    if over == "R":
        laws = [c for c in curves if c in LAWS]
        checks.curves_computed(curves, _one(methods, "method"), LAWS)
        return velocity(groups, models=models, methods=methods, harmonics=harmonics,
                        skip_invalid=skip_invalid, laws=laws, evaluate=evaluate,
                        order=V_OF_R)  # V(R) curves: R varies fastest
    if curves:
        raise UserError(f"curves do not apply with over = {over!r}: they are V(R) curves")
    if find not in FINDS:
        raise UserError(f"find = {find!r} is not known; allowed: {', '.join(FINDS)}")
    keys = ("xi", "delta", "eps", "sigma_a") + (() if over == "sigma" else ("sigma_b",))
    swimmers = {key: groups[key] for key in keys}
    checks.groups(swimmers, skip_invalid=skip_invalid, grid=True)
    points = sweeps.combine(swimmers)
    if over == "sigma":  # one density for both spheres
        points["sigma_b"] = points["sigma_a"]
    search = sweeps.reversal_table if find == "reversal" else sweeps.peak_table
    return search(points, models=_one(models, "model"), methods=_methods(methods, harmonics),
                  harmonics=harmonics or 8, valid=_valid(points, skip_invalid))


def optimize(delta, *, sigma_a=1.0, sigma_b=1.0, eps=None, stroke: Optional[str] = None,
             models=("oseen-dipole",), methods=None, harmonics: Optional[int] = None,
             small_amplitude: bool = False, exact_delta=None, progress=None) -> pd.DataFrame:
    """The optimum radius ratio ``xi_x`` with ``R_xx``, ``V_xx`` at each ``delta`` (Sec. VII;
    ``small_amplitude``: Sec. VI, Figs. 3, 4), as ``twosphere optimize-xi``.

    The stroke is ``eps`` (fixed) or the rule ``stroke`` (``"d-2a"``, the default, or
    ``"d-a-b"``); ``exact_delta``: the delta values of the methods other than the first
    harmonic (their searches cost ~1000 solves a point), which keeps ``delta``;
    ``progress(label, fraction)``: each search's progress
    (:func:`~twosphere_cli.studies.optimize.optimize_radius_ratios`).
    """
    delta = np.atleast_1d(np.asarray(delta, dtype=float))
    models = _one(models, "model")
    if small_amplitude:  # its own method (Sec. VI): the optimum per eps^2
        for name, value in dict(eps=eps, stroke=stroke, method=methods, harmonics=harmonics,
                                exact_delta=exact_delta).items():
            if value is not None:
                raise UserError(f"{name} does not apply with small_amplitude: the "
                                "small-amplitude theory (Sec. VI) is its own method, per eps^2")
        checks.optimum(delta, methods=(), small_amplitude=True)
        return asymptotics.small_amplitude_optimum_table(
            delta, sigma_a=sigma_a, sigma_b=sigma_b, models=models).assign(
            method="small-amplitude")
    methods = _methods(["first-harmonic"] if methods is None else methods, harmonics)
    checks.optimum(delta, methods=methods, eps=eps, stroke=stroke, exact_delta=exact_delta)
    stroke = stroke or "d-2a"
    grids = [(delta, methods)]
    if exact_delta is not None:  # the costly methods at their own delta values
        costly = [m for m in methods if getattr(m, "name", m) != "first-harmonic"]
        grids = [(delta, [m for m in methods if m not in costly]),
                 (np.atleast_1d(np.asarray(exact_delta, dtype=float)), costly)]
    return pd.concat([sweeps.optimum_table(values, sigma_a=sigma_a, sigma_b=sigma_b,
                                           models=models, methods=group, stroke=stroke,
                                           eps=eps, harmonics=harmonics or 8,
                                           progress=progress)
                      for values, group in grids], ignore_index=True)


def optimize_at_R(delta, R, *, sigma_a=1.0, sigma_b=1.0, eps=None,
                  stroke: Optional[str] = None, models=("oseen-dipole",), methods=None,
                  harmonics: Optional[int] = None) -> pd.DataFrame:
    """The radius ratio ``xi_x`` that maximizes the speed ``|V|`` at a fixed scale number
    ``R`` (a fixed fluid and frequency), with ``V`` there, at every ``(delta, R)`` (outer
    product): Sec. VII's optimum over ``xi`` alone, ``R`` held (``optimize`` in units with
    a frequency).

    The stroke is ``eps`` (a number) or the rule ``stroke`` (default ``"d-2a"``); ``xi``
    ranges over the radius ratios without overlap
    (:func:`~twosphere_cli.studies.optimize.radius_ratio_bounds`), scanned and refined by
    :func:`~twosphere_cli.studies.optimize.search_extremum` (first harmonic: 24 points, xi_x
    to 1e-9; a numerical method: 12 points, xi_x to 1e-6).  Columns ``delta, sigma_a,
    sigma_b, R, model, method, stroke, eps, xi_x, V, status, note`` (``AT_EDGE`` where
    ``xi_x`` is an end of the range).
    """
    checks.single({"eps": eps}, AT_R_ONE)
    methods = _methods(["first-harmonic"] if methods is None else methods, harmonics)
    checks.optimum(delta, methods=methods, eps=eps, stroke=stroke)
    stroke = stroke or "d-2a"
    points = sweeps.combine({"delta": delta, "sigma_a": sigma_a, "sigma_b": sigma_b, "R": R})
    low, high = searches.radius_ratio_bounds(points["delta"], stroke, eps)
    blocks = []
    for model, method in itertools.product(_one(models, "model"), methods):
        solver = searches.method_for(method, harmonics or 8)

        def at(xi, index, model=model, solver=solver):
            swimmer = Swimmer.from_groups(
                xi=xi, delta=points["delta"][index], R=points["R"][index],
                eps=searches.stroke_amplitude(points["delta"][index], xi, stroke, eps),
                sigma_a=points["sigma_a"][index], sigma_b=points["sigma_b"][index])
            return solve(swimmer, model, solver)

        search = dict(grid=24) if solver.name == "first-harmonic" else dict(grid=12, xtol=1e-6)
        found = searches.search_extremum(lambda xi, index: np.abs(at(xi, index).V), low, high,
                                         limits=(low, high), **search)
        xi_x, status = found.x, found.status.copy()
        V = np.full(xi_x.shape, np.nan)
        solvable = np.flatnonzero(np.isfinite(xi_x))
        if solvable.size:  # V (signed) and the solver's flags at the optimum
            there = at(xi_x[solvable], solvable)
            V[solvable], status[solvable] = there.V, status[solvable] | there.status
        amplitude = searches.stroke_amplitude(points["delta"], xi_x, stroke, eps)
        blocks.append((model, {"model": sweeps.model_label(model), "method": solver.name,
                               "stroke": stroke if eps is None else "fixed eps",
                               "eps": amplitude, "xi_x": xi_x, "V": V,
                               "status": flag_non_finite(status, xi_x, V)}))
    return sweeps.frame(points, blocks)


def expansion_eps_range(xi, delta) -> tuple[float, float, int]:
    """The default ``eps`` of ``expand``: 61 values from 0 to nine tenths of contact,
    ``(start, stop, num)`` of a linear range."""
    return 0.0, 0.9 * (float(delta) - 1 - float(xi)), 61


def expand(*, xi, delta, R, sigma_a=1.0, sigma_b=1.0, eps=None,
           model="oseen-dipole") -> pd.DataFrame:
    """Sec. V for one swimmer: ``V^(1)(eps)``, its expansion and the exact ``V``
    (:func:`~twosphere_cli.studies.expansion.expansion_table`) with the coefficients ``v2,
    v4`` of Eq. 5.1 on every row, as ``twosphere expand``; ``eps`` default: 61 values up to
    nine tenths of contact."""
    scalars = dict(xi=xi, delta=delta, R=R, sigma_a=sigma_a, sigma_b=sigma_b)
    checks.single(scalars, EXPAND_ONE)
    models = _one(model, "model")
    checks.one_model(models, EXPAND_ONE_MODEL)
    if eps is None:
        checks.apart_at_rest(xi, delta)
        eps = np.linspace(*expansion_eps_range(xi, delta))
    table = expansion.expansion_table(**scalars, model=models[0], eps=eps)
    summary = expansion.velocity_expansion(**scalars, model=models[0])
    return table.assign(v2=float(summary.v2), v4=float(summary.v4))


#: The default grid of the power study (Sec. VIII; Figs. 13, 14), as ``(start, stop, num)``
#: of log ranges (the case files' defaults too).
POWER_R_A_RANGE, POWER_S_A_RANGE = (0.05, 100.0, 25), (0.5, 2.0, 13)
POWER_R_A, POWER_S_A = np.geomspace(*POWER_R_A_RANGE), np.geomspace(*POWER_S_A_RANGE)


def power(*, R_a=None, S_a=None, grid: Optional[bool] = None, xi=None, delta=None, eps=None,
          models=("oseen-dipole",), methods=None, harmonics: Optional[int] = None,
          table1: bool = False) -> pd.DataFrame:
    """Sec. VIII: ``V``, ``D_hat``, ``L`` over ``(R_a, S_a)`` (their outer product with
    ``grid``, the default, else pairs) with ``rho_a = rho_b``, per model and method
    (default first-harmonic and exact), as ``twosphere power``.  Defaults: Table I's
    swimmer, :data:`POWER_R_A` and :data:`POWER_S_A`.  ``table1``: Table I itself
    (:func:`~twosphere_cli.studies.power.table1`), which fixes everything else.
    """
    given = dict(R_a=R_a, S_a=S_a, grid=grid, xi=xi, delta=delta, eps=eps, method=methods,
                 harmonics=harmonics)
    if table1:
        for name, value in given.items():
            if value is not None:
                raise UserError(f"{name} does not apply with table1: Table I fixes its swimmer, "
                                "R_a, S_a and methods")
        return power_study.table1()
    table = power_study.table1_parameters()  # by default Table I's swimmer
    swimmer = {k: table[k] if v is None else v for k, v in dict(xi=xi, delta=delta,
                                                                eps=eps).items()}
    checks.single(swimmer, POWER_ONE)
    R_a = POWER_R_A if R_a is None else np.atleast_1d(np.asarray(R_a, dtype=float))
    S_a = POWER_S_A if S_a is None else np.atleast_1d(np.asarray(S_a, dtype=float))
    checks.power_grid(R_a, S_a, grid)
    if grid is None or grid:
        R_a, S_a = (g.ravel() for g in np.meshgrid(R_a, S_a))
    methods = _methods(("first-harmonic", "exact") if methods is None else methods, harmonics)
    return pd.concat([power_study.power_table(
        R_a=R_a, S_a=S_a, **{k: float(v) for k, v in swimmer.items()}, model=model,
        methods=methods, harmonics=harmonics or 8) for model in _one(models, "model")],
        ignore_index=True)


#: The ``R`` of the dense model curves beside the Navier-Stokes data (a log range).
CURVE_R_RANGE = (0.05, 1000.0, 121)
CURVE_R = np.geomspace(*CURVE_R_RANGE)
#: Why the comparison's ``R`` must be > 0 (:func:`~.checks.refuse_below`).
COMPARISON_R_WHY = " (a log axis)"


def comparison(models, R=None) -> pd.DataFrame:
    """The models' small-amplitude ``v2`` beside the shipped Navier-Stokes data
    (:func:`~twosphere_cli.studies.navier_stokes.comparison_table`), as ``twosphere
    navier-stokes``; ``R``: the dense curves' (> 0; default :data:`CURVE_R`)."""
    R = CURVE_R if R is None else np.atleast_1d(np.asarray(R, dtype=float))
    checks.refuse_below("R", R, "> 0", COMPARISON_R_WHY)
    return navier_stokes.comparison_table(_one(models, "model"), R)
