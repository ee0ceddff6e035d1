"""Tables of ``V`` over parameter grids, and of the peak over ``R`` (Secs. IV, VI, VII).

A study returns a :class:`pandas.DataFrame` with one row per (point, model, method): both
the CSV writer and the figure functions consume it; nothing here draws or writes files.
Each table has a ``status`` column (the :class:`~twosphere_cli.solvers.Status` flags the
solver or optimizer set) and a ``note`` column built only from those statuses, plus the
cross-method comparison ``V1_vs_exact`` (a column, not a note) in :func:`velocity_table`.
"""

from __future__ import annotations

import itertools
from typing import Callable, Optional

import numpy as np
import pandas as pd

from ..physics.parameters import GROUPS, Swimmer
from ..physics.models import get_model
from ..solvers import Status, combine_notes, flag_non_finite, solve, status_notes
from .asymptotics import asymptotic_velocity
from .optimize import maximize_over_R, method_for, optimize_radius_ratios, reversal_over_R

__all__ = [
    "GROUPS",
    "velocity_chunk",
    "combine",
    "open_grid",
    "velocity_table",
    "frame",
    "peak_table",
    "reversal_table",
    "optimum_table",
    "model_label",
]

Evaluator = Callable[..., dict]


def combine(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Outer product of the 1-d arrays among ``values`` (scalars broadcast), flattened.

    The order is that of ``values``' keys, the last varying fastest.
    """
    arrays = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in values.items()}
    grids = np.meshgrid(*arrays.values(), indexing="ij")
    return {k: g.ravel() for k, g in zip(arrays, grids)}


def open_grid(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The outer product of :func:`combine` as open-grid axes (``np.ix_``): each array along
    an axis of its own, nothing materialized; the points in the same order."""
    arrays = [np.atleast_1d(np.asarray(v, dtype=float)) for v in values.values()]
    return dict(zip(values, np.ix_(*arrays))) if arrays else {}


def _flat(points: dict) -> dict[str, np.ndarray]:
    """``points`` (arrays and scalars that broadcast together) as flat equal-length arrays."""
    shape = np.broadcast_shapes(*(np.shape(v) for v in points.values()))
    return {k: np.broadcast_to(np.asarray(v, dtype=float), shape).ravel()
            for k, v in points.items()}


def model_label(model) -> str:
    """The name of a model given by name or object (for the ``model`` column)."""
    return get_model(model).name


def _harmonics_column(method):
    """The ``harmonics`` column: ``N`` for harmonic balance, 1 for the first harmonic, empty
    (``None``: NaN in the table) for a method that has no order (exact)."""
    return {"harmonics": getattr(method, "harmonics", None),
            "first-harmonic": 1}.get(method.name)


#: Columns :func:`velocity_chunk` accepts as dimensional parameters (Sec. I).
UNIT_NAMES = ("a", "b", "d", "f", "eta", "rho", "rho_a", "rho_b", "omega")


def velocity_chunk(*, model="oseen-dipole", method="first-harmonic", harmonics=None,
                   method_options=None, **parameters) -> dict[str, np.ndarray]:
    """Velocity function ``V``, its error estimate and status for one chunk of points.

    A ready-made ``func`` for :func:`evaluate`.  ``parameters`` are either dimensionless
    groups (:data:`GROUPS`: ``xi, delta, eps, R`` and optionally ``sigma_a, sigma_b``,
    default 1; without fluid inertia, ``R = 0``, the spheres' ``R_a = a^2 omega rho_a/eta``
    and ``R_b`` as well, which then stand for ``R sigma_a``, ``R sigma_b``) or dimensional
    values (all of :data:`UNIT_NAMES`).  ``model`` is a name or a
    :class:`~twosphere_cli.physics.models.Model`; ``method`` a name or a method object;
    ``method_options`` the method's options (e.g. ``{"rtol": 1e-12}``) and ``harmonics``
    shorthand for ``method_options={"harmonics": N}`` (only the ``harmonics`` method takes
    it: for another method it is a ``ValueError``, as every option a method does not take).

    Returns
    -------
    dict
        ``V`` (Eq. 1.2), ``error_estimate`` (NaN for ``first-harmonic``) and ``status`` (the
        :class:`~twosphere_cli.solvers.Status` flags, int64), one value per point; for
        ``first-harmonic`` of a paper model also the scaling form ``A, B, C, R_x, V_x,
        half_width`` (Eqs. 4.5-4.7).
    """
    names = set(parameters)
    if {"R_a", "R_b"} <= names:  # no fluid inertia (R = 0): the spheres' as R_a, R_b
        p = parameters
        swimmer = Swimmer(a=1.0, b=p["xi"], d=p["delta"], f=p["eps"], eta=1.0, rho=p["R"],
                          rho_a=p["R_a"], rho_b=p["R_b"], omega=1.0)
    elif names <= set(GROUPS) and {"xi", "delta", "eps", "R"} <= names:
        swimmer = Swimmer.from_groups(**parameters)
    elif names == set(UNIT_NAMES):
        swimmer = Swimmer.from_units(**parameters)
    else:
        raise ValueError(
            f"parameters {sorted(names)} are neither the groups {', '.join(GROUPS)} "
            f"(sigma_a, sigma_b optional) nor the units {', '.join(UNIT_NAMES)}"
        )
    options = dict(method_options or {})
    if harmonics is not None:
        options["harmonics"] = harmonics
    solution = solve(swimmer, model, method, **options)
    out = {"V": solution.V, "error_estimate": solution.error_estimate,
           "status": solution.status}
    if solution.scaling is not None:
        s = solution.scaling
        out.update(A=s.A, B=s.B, C=s.C, R_x=s.R_x, V_x=s.V_x, half_width=s.half_width)
    return out


def velocity_table(points: dict[str, np.ndarray], *, models, methods, harmonics: int = 8,
                   evaluate: Optional[Evaluator] = None, valid: Optional[np.ndarray] = None,
                   laws=()) -> pd.DataFrame:
    """``V`` at every point for every model and method (long format).

    Parameters
    ----------
    points : dict
        The six groups: flat, equal-length arrays (:func:`combine`) or arrays that
        broadcast (an open grid, :func:`open_grid`; points in C order).
    models : sequence of str or Model
    methods : sequence of str or Method
        Names or method objects (their options apply).
    harmonics : int
        Order of the ``harmonics`` method where it is given by name.
    evaluate : callable, optional
        ``evaluate(model=, method=, method_options=, **points) -> dict of arrays`` (``V``,
        ``error_estimate``, ``status`` and, for first-harmonic, ``A, B, C, R_x, V_x,
        half_width``); the CLI passes a chunked, optionally parallel evaluator.  Default:
        one direct call of :func:`velocity_chunk`, the same unit of work.
    valid : boolean array, optional
        Where to compute; the other points stay as rows with status ``SKIPPED``.
    laws : sequence of str
        Small-amplitude laws of Eq. 6.1 (:data:`LAWS`) appended as rows of model
        ``asymptotic`` (a closed form: no error estimate, a status like every row).

    Returns
    -------
    pandas.DataFrame
        Columns ``xi, delta, eps, R, sigma_a, sigma_b, model, method, harmonics, V``,
        ``error_estimate`` (where a method other than first-harmonic is present), ``status``,
        the first-harmonic scaling columns (where first-harmonic is present),
        ``V1_vs_exact`` on the first-harmonic rows where exact is computed too, and ``note``
        (why a value is missing or should not be trusted; empty when fine).
    """
    flat = _flat(points)
    if valid is not None or evaluate is not None:  # an evaluator sizes its work by columns
        points = flat if valid is None else {k: v[valid] for k, v in flat.items()}
    computed, points = points, flat  # the direct call takes an open grid as it is
    evaluate = evaluate or velocity_chunk
    blocks = []
    for model, method in itertools.product(models, methods):
        solver = method_for(method, harmonics)
        registered = get_model(model)
        values = {k: np.reshape(v, -1) for k, v in evaluate(
            model=registered.name if isinstance(model, str) else registered,
            method=solver.name, method_options=solver.options(), **computed).items()}
        if solver.name == "first-harmonic":
            values.pop("error_estimate", None)  # an approximation: no error to estimate
        blocks.append((registered, {"model": registered.name, "method": solver.name,
                                    "harmonics": _harmonics_column(solver), **values}))
    extra = _approximation_gaps(blocks, len(points["xi"]), valid)
    extra += _no_scaling_notes(blocks, len(points["xi"]), valid)
    for law in laws:
        V = np.reshape(asymptotic_velocity(**computed, variant="oseen-star" if law ==
                                           "asymptotic" else "hubert"), -1)
        # a law of the swimmer, not of a hydrodynamic model: no model on its rows
        blocks.append((None, {"model": None, "method": law, "V": V,
                              "status": flag_non_finite(np.zeros(np.shape(V)), V)}))
    return frame(points, blocks, valid, extra)


def _no_scaling_notes(blocks, size: int, valid) -> list:
    """Why ``A, B, C, R_x, V_x, half_width`` are empty on the first-harmonic rows of a model
    that has no scaling form, beside a model that has one: ``(rows, texts)``."""
    if not any("A" in b for _, b in blocks):
        return []
    where = np.arange(size) if valid is None else np.flatnonzero(valid)
    text = ("no scaling form A, B, C (Eqs. 4.5-4.8 hold for the paper's three models, "
            "not for {})")
    return [(index * size + where, np.full(where.size, text.format(b["model"]), dtype=object))
            for index, (_, b) in enumerate(blocks)
            if b["method"] == "first-harmonic" and "A" not in b]


def _approximation_gaps(blocks, size: int, valid) -> list:
    """``V1_vs_exact = V^(1)/V - 1`` (the first-harmonic approximation, Eq. 3.5, against the
    exact periodic solution of Eq. 2.5 at the same point) as a column of each first-harmonic
    block whose model has an exact block too, and ``(rows, texts)`` for :func:`frame`: a
    note where it is empty on a computed point (the exact ``V`` is rounding noise or not
    finite) whose row has no note of its own (no flag).  A column, not a note: a large gap
    is the physics (Sec. IV: ``V^(1)`` is the small-amplitude limit), not a fault of the run.
    """
    found = {(b["model"], b["method"]): (i, b) for i, (_, b) in enumerate(blocks)}
    where = np.arange(size) if valid is None else np.flatnonzero(valid)
    extra = []
    for model in dict.fromkeys(b["model"] for _, b in blocks):
        first, exact = found.get((model, "first-harmonic")), found.get((model, "exact"))
        if first is None or exact is None:
            continue
        V, V1 = (np.asarray(b[1]["V"], dtype=float) for b in (exact, first))
        with np.errstate(divide="ignore", invalid="ignore"):
            gap = np.where((V == 0) & (V1 == 0), 0.0, V1 / V - 1)  # eps = 0: both vanish
        noise = (np.asarray(exact[1]["status"]) & int(Status.ROUNDING_FLOOR)) != 0
        gap = np.where(noise | ~np.isfinite(gap), np.nan, gap)
        first[1]["V1_vs_exact"] = gap
        empty = np.flatnonzero(np.isnan(gap) & (np.asarray(first[1]["status"]) == 0))
        if empty.size:
            extra.append((first[0] * size + where[empty], np.full(
                empty.size, "V1_vs_exact empty: the exact V here is rounding noise or not "
                "finite", dtype=object)))
    return extra


def frame(points: dict[str, np.ndarray], blocks, valid: Optional[np.ndarray] = None,
          extra=()) -> pd.DataFrame:
    """The long table of ``blocks`` over ``points``: one row per point and block, the
    points varying fastest, and the ``note`` of each row's status.

    ``blocks`` are ``(model, columns)``: the model (a name, an object or ``None``) names
    itself in the notes; ``columns`` maps a column name to a value for every row (a
    scalar, e.g. ``model``, ``method``) or to an array over the computed points (those
    where ``valid``, default all), one of them ``status``.  Columns missing from a block are
    NaN there; skipped points keep the scalars, status ``SKIPPED`` and NaN elsewhere.
    ``extra`` holds ``(rows, texts)`` joined to the notes of those rows.  Built from numpy
    arrays in one :class:`pandas.DataFrame` call.
    """
    size = len(next(iter(points.values())))
    count = len(blocks)
    where = slice(None) if valid is None else valid
    data = {k: np.tile(v, count) if count > 1 else v for k, v in points.items()}
    for key in dict.fromkeys(k for _, columns in blocks for k in columns):
        values = [columns.get(key) for _, columns in blocks]
        if any(isinstance(v, str) for v in values):  # a label: one category a block
            labels = list(dict.fromkeys(v for v in values if isinstance(v, str)))
            codes = [labels.index(v) if isinstance(v, str) else -1 for v in values]
            data[key] = _text(np.repeat(np.array(codes, np.int32), size), labels)
            continue
        status = key == "status"
        # NaN where a block lacks the column or a skipped point has no value
        holes = any(v is None for v in values) or (
            valid is not None and any(np.ndim(v) for v in values))
        dtype = np.result_type(*(np.asarray(v).dtype for v in values if v is not None),
                               *((np.float64,) if holes and not status else ()))
        if count == 1 and not holes and np.ndim(values[0]):
            data[key] = np.asarray(values[0], dtype)  # one block: its array as it is
            continue
        column = np.full(size * count, int(Status.SKIPPED) if status else np.nan, dtype) \
            if holes else np.empty(size * count, dtype)
        for index, value in enumerate(values):
            block = column[index * size:(index + 1) * size]
            if value is not None:
                block[slice(None) if np.ndim(value) == 0 else where] = value
        data[key] = column
    data["note"] = _notes(data["status"], data.get("error_estimate"), blocks, size, extra)
    return pd.DataFrame(data, copy=False)


def _notes(status, error_estimate, blocks, size: int, extra) -> pd.Series:
    """The notes of the statuses (:func:`~twosphere_cli.solvers.status_notes`): one text per
    distinct status and model, one per row only where it quotes the row's error estimate or
    ``extra`` adds to it."""
    texts: dict[str, int] = {"": 0}
    codes = np.zeros(status.size, dtype=np.int32)
    for index, (model, _) in enumerate(blocks):
        rows = slice(index * size, (index + 1) * size)
        block = status[rows]
        if not block.size:
            continue
        present = np.flatnonzero(np.bincount(block, minlength=1))
        lookup = np.zeros(present[-1] + 1, dtype=np.int32)
        lookup[present] = [texts.setdefault(t, len(texts))
                           for t in status_notes(present, model=model)]
        codes[rows] = lookup[block]
        quoted = np.flatnonzero(block & int(Status.NOT_CONVERGED))
        if quoted.size and error_estimate is not None:  # the estimate is quoted row by row
            quoted_texts = status_notes(block[quoted], error_estimate[rows][quoted], model)
            codes[rows][quoted] = [texts.setdefault(t, len(texts)) for t in quoted_texts]
    for rows, added in extra:
        joined = combine_notes(np.array(list(texts), dtype=object)[codes[rows]], added)
        codes[rows] = [texts.setdefault(t, len(texts)) for t in joined]
    return _text(codes, list(texts))


def _text(codes: np.ndarray, texts: list) -> pd.Series:
    """A text column from codes into distinct texts: built as a categorical (a million rows
    share a few texts), returned as plain text (new texts can be assigned)."""
    return pd.Series(pd.Categorical.from_codes(codes, texts), copy=False).astype(str)


def peak_table(points: dict[str, np.ndarray], *, models, methods, harmonics: int = 8,
               valid: Optional[np.ndarray] = None) -> pd.DataFrame:
    """``R_x`` and ``V_x`` (the extremum of ``|V|`` over ``R``) at every point (Figs. 6, 7).

    ``points`` holds ``xi, delta, eps, sigma_a, sigma_b`` (no ``R``).  For
    ``first-harmonic`` these are Eq. 4.6; otherwise a search over ``R``
    (:func:`~twosphere_cli.studies.optimize.maximize_over_R`).  ``V_x`` is signed
    (negative for a backward swimmer).  ``harmonics``: order of the harmonics method given
    by name; ``valid`` as in :func:`velocity_table`.  Columns: the points, ``model, method,
    R_x, V_x, status, note``.
    """
    def peak(points, model, solver):
        found = maximize_over_R(**points, model=model, method=solver)
        return {"R_x": found.R_x, "V_x": found.V_x, "status": found.status}

    return _searched(points, models, methods, harmonics, peak, valid)


def reversal_table(points: dict[str, np.ndarray], *, models, methods, harmonics: int = 8,
                   valid: Optional[np.ndarray] = None) -> pd.DataFrame:
    """``R_rev``, where ``V(R)`` reverses beyond its positive peak, at every point.

    ``points`` holds ``xi, delta, eps, sigma_a, sigma_b`` (no ``R``); the search is
    :func:`~twosphere_cli.studies.optimize.reversal_over_R` (``R`` from 0.1 to 1e4).
    Columns: the points, ``model, method, R_rev, R_peak, V_peak`` (the positive peak of the
    scan before the reversal), ``status, note`` (``NO_REVERSAL`` where there is none).
    """
    def reversal(points, model, solver):
        found = reversal_over_R(**points, model=model, method=solver)
        return {"R_rev": found.R_rev, "R_peak": found.R_peak, "V_peak": found.V_peak,
                "status": found.status}

    return _searched(points, models, methods, harmonics, reversal, valid)


def _searched(points, models, methods, harmonics, search, valid) -> pd.DataFrame:
    """One block of rows per model and method: the points and ``search(points, model,
    method)`` (a dict of columns with ``status``) over the valid points."""
    points = _flat(points)
    computed = points if valid is None else {k: v[valid] for k, v in points.items()}
    blocks = []
    for model, method in itertools.product(models, methods):
        solver = method_for(method, harmonics)
        blocks.append((model, {"model": model_label(model), "method": solver.name,
                               **search(computed, model, solver)}))
    return frame(points, blocks, valid)


def optimum_table(delta, *, sigma_a, sigma_b, models, methods, stroke="d-2a", eps=None,
                  harmonics: int = 8, progress=None) -> pd.DataFrame:
    """``xi_x, R_xx, V_xx`` over ``delta`` for each model and method (Figs. 8-12; Sec. VII).

    ``xi_x`` maximizes the speed ``|V_x(xi)|``.  ``method="exact"`` optimizes the exact
    ``V`` (coarser searches: xi_x to 1e-6, enough for curves, warm-started from the first
    harmonic's optimum; the first harmonic scans 24 in ``xi`` to 1e-9 and takes the closed
    form in ``R``).  All models of a method are searched together, in one vectorized search
    (:func:`~twosphere_cli.studies.optimize.optimize_radius_ratios`).  Columns
    ``delta, sigma_a, sigma_b, model, method, stroke, eps, xi_x, R_xx, V_xx, status, note``;
    ``progress(label, fraction)``: each search's progress (``optimize_radius_ratios``).
    """
    points = combine({"delta": delta, "sigma_a": sigma_a, "sigma_b": sigma_b})
    found = {}
    for method in methods:
        solver = method_for(method, harmonics)
        # exact: a coarser scan, xi_x to 1e-6 (its values are good to 1e-10, which place a
        # flat maximum to ~1e-5 anyway)
        search = dict(grid=24) if solver.name == "first-harmonic" else dict(grid=12, xtol=1e-6)
        optima = optimize_radius_ratios(points["delta"], sigma_a=points["sigma_a"],
                                        sigma_b=points["sigma_b"], models=models,
                                        method=solver, stroke=stroke, eps=eps, **search,
                                        progress=progress)
        for model, best in zip(models, optima):
            found[model_label(model), solver.name] = (model, {
                "model": model_label(model), "method": solver.name,
                "stroke": stroke if eps is None else "fixed eps", "eps": best.eps,
                "xi_x": best.xi_x, "R_xx": best.R_xx, "V_xx": best.V_xx,
                "status": best.status})
    # the order of _searched: model by model, each with its methods
    order = [(model_label(m), method_for(k, harmonics).name)
             for m, k in itertools.product(models, methods)]
    return frame(points, [found[key] for key in order])
