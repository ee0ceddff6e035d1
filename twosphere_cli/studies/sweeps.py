"""Tables of ``V`` over parameter grids, and of the peak over ``R`` (Secs. IV, VI, VII).

A study returns a :class:`pandas.DataFrame` with one row per (point, model, method): both
the CSV writer and the figure functions consume it; nothing here draws or writes files.
Each table has a ``status`` column (the :class:`~twosphere_cli.solvers.Status` flags the
solver or optimizer set) and a ``note`` column built only from those statuses, plus the
cross-method comparison "V^(1) differs from exact by N %" in :func:`velocity_table`.
"""

from __future__ import annotations

import itertools
from typing import Callable, Optional

import numpy as np
import pandas as pd

from ..physics.parameters import GROUPS, Swimmer
from ..physics.models import get_model
from ..solvers import Status, combine_notes, solve, status_notes
from .optimize import maximize_over_R, method_for, optimize_radius_ratios, reversal_over_R

__all__ = [
    "GROUPS",
    "velocity_chunk",
    "combine",
    "velocity_table",
    "peak_table",
    "reversal_table",
    "optimum_table",
    "APPROXIMATION_WARNING",
    "model_label",
]

#: |V^(1) - V_exact| / |V_exact| above which both rows get a note (the approximation is off).
APPROXIMATION_WARNING = 0.10

Evaluator = Callable[..., dict]


def combine(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Outer product of the 1-d arrays among ``values`` (scalars broadcast), flattened.

    The order is that of ``values``' keys, the last varying fastest.
    """
    arrays = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in values.items()}
    grids = np.meshgrid(*arrays.values(), indexing="ij")
    return {k: g.ravel() for k, g in zip(arrays, grids)}


def model_label(model) -> str:
    """The name of a model given by name or object (for the ``model`` column)."""
    return get_model(model).name


def _harmonics_column(method) -> int:
    """The ``harmonics`` column: ``N`` for harmonic balance, 1 for the first harmonic, 0 for
    exact."""
    return {"harmonics": getattr(method, "harmonics", 0), "first-harmonic": 1}.get(method.name, 0)


#: Columns :func:`velocity_chunk` accepts as dimensional parameters (Sec. I).
UNIT_NAMES = ("a", "b", "d", "f", "eta", "rho", "rho_a", "rho_b", "omega")


def velocity_chunk(*, model="oseen-dipole", method="first-harmonic", harmonics=None,
                   method_options=None, **parameters) -> dict[str, np.ndarray]:
    """Velocity function ``V``, its error estimate and status for one chunk of points.

    A ready-made ``func`` for :func:`evaluate`.  ``parameters`` are either dimensionless
    groups (:data:`GROUPS`: ``xi, delta, eps, R`` and optionally ``sigma_a, sigma_b``,
    default 1; without fluid inertia, ``R = 0``, the spheres' ``R_a = a^2 omega rho_a/eta``
    and ``R_b`` as well, which then stand for ``R sigma_a``, ``R sigma_b``) or dimensional values (all of :data:`UNIT_NAMES`).  ``model`` is a name or a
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
                   evaluate: Optional[Evaluator] = None) -> pd.DataFrame:
    """``V`` at every point for every model and method (long format).

    Parameters
    ----------
    points : dict
        Flat, equal-length arrays of the six groups (see :func:`combine`).
    models : sequence of str or Model
    methods : sequence of str or Method
        Names or method objects (their options apply).
    harmonics : int
        Order of the ``harmonics`` method where it is given by name.
    evaluate : callable, optional
        ``evaluate(model=, method=, method_options=, **points) -> dict of arrays`` (``V``,
        ``error_estimate``, ``status`` and, for first-harmonic, ``A, B, C, R_x, V_x,
        half_width``); the CLI passes a chunked, optionally parallel evaluator.  Default:
        one direct call of :func:`velocity_chunk`, the same unit of
        work.

    Returns
    -------
    pandas.DataFrame
        Columns ``xi, delta, eps, R, sigma_a, sigma_b, model, method, harmonics, V``,
        ``error_estimate`` (where a method other than first-harmonic is present), ``status``,
        the first-harmonic scaling columns (where first-harmonic is present), and ``note``
        (why a value is missing or should not be trusted; empty when fine).
    """
    evaluate = evaluate or velocity_chunk
    frames = []
    for model, method in itertools.product(models, methods):
        solver = method_for(method, harmonics)
        registered = get_model(model)
        values = evaluate(model=registered.name if isinstance(model, str) else registered,
                          method=solver.name, method_options=solver.options(), **points)
        frame = pd.DataFrame({**points, "model": registered.name, "method": solver.name,
                              "harmonics": _harmonics_column(solver)})
        for key, array in values.items():
            if key == "error_estimate" and solver.name == "first-harmonic":
                continue  # V^(1) is an approximation: no discretization error to estimate
            frame[key] = np.asarray(array)
        frames.append(frame)
    table = pd.concat(frames, ignore_index=True)
    table["status"] = table["status"].astype(np.int64)
    estimate = table["error_estimate"] if "error_estimate" in table else None
    notes = status_notes(table["status"].to_numpy(),
                         None if estimate is None else estimate.to_numpy(dtype=float),
                         table["model"].to_numpy())
    table["note"] = combine_notes(notes, _approximation_notes(table))
    return table


def _approximation_notes(table: pd.DataFrame) -> np.ndarray:
    """"V^(1) differs from exact by N %" on both rows where both were computed."""
    notes = np.full(len(table), "", dtype=object)
    V = table["V"].to_numpy(dtype=float)
    status = table["status"].to_numpy()
    # the blocks of one model share the point order, so the two methods' rows align by
    # position
    for model in table["model"].unique():
        rows = {m: np.flatnonzero((table["model"] == model) & (table["method"] == m))
                for m in ("first-harmonic", "exact")}
        if not all(len(r) for r in rows.values()):
            continue
        first_V, exact_V = V[rows["first-harmonic"]], V[rows["exact"]]
        with np.errstate(divide="ignore", invalid="ignore"):
            gap = np.abs(first_V - exact_V) / np.abs(exact_V)
        # no meaningful gap where the exact V is rounding noise (the solver says so)
        gap[(status[rows["exact"]] & int(Status.ROUNDING_FLOOR)) != 0] = 0.0
        for j in np.flatnonzero(gap > APPROXIMATION_WARNING):
            for i in (rows["first-harmonic"][j], rows["exact"][j]):
                notes[i] = f"V^(1) differs from exact by {100 * gap[j]:.0f} %"
    return notes


def peak_table(points: dict[str, np.ndarray], *, models, methods,
               harmonics: int = 8) -> pd.DataFrame:
    """``R_x`` and ``V_x`` (the extremum of ``|V|`` over ``R``) at every point (Figs. 6, 7).

    ``points`` holds ``xi, delta, eps, sigma_a, sigma_b`` (no ``R``).  For
    ``first-harmonic`` these are Eq. 4.6; otherwise a search over ``R``
    (:func:`~twosphere_cli.studies.optimize.maximize_over_R`).  ``V_x`` is signed
    (negative for a backward swimmer).  ``harmonics``: order of the harmonics method given
    by name.  Columns: the points, ``model, method, R_x, V_x, status, note``.
    """
    def peak(model, solver):
        found = maximize_over_R(**points, model=model, method=solver)
        return {"R_x": found.R_x, "V_x": found.V_x, "status": found.status}

    return _searched(points, models, methods, harmonics, peak)


def reversal_table(points: dict[str, np.ndarray], *, models, methods,
                   harmonics: int = 8) -> pd.DataFrame:
    """``R_rev``, where ``V(R)`` reverses beyond its positive peak, at every point.

    ``points`` holds ``xi, delta, eps, sigma_a, sigma_b`` (no ``R``); the search is
    :func:`~twosphere_cli.studies.optimize.reversal_over_R` (``R`` from 0.1 to 1e4).
    Columns: the points, ``model, method, R_rev, R_peak, V_peak`` (the positive peak of the
    scan before the reversal), ``status, note`` (``NO_REVERSAL`` where there is none).
    """
    def reversal(model, solver):
        found = reversal_over_R(**points, model=model, method=solver)
        return {"R_rev": found.R_rev, "R_peak": found.R_peak, "V_peak": found.V_peak,
                "status": found.status}

    return _searched(points, models, methods, harmonics, reversal)


def _searched(points, models, methods, harmonics, search) -> pd.DataFrame:
    """One block of rows per model and method: the points and ``search(model, method)``
    (a dict of columns with ``status``), and the notes of the statuses."""
    frames = []
    for model, method in itertools.product(models, methods):
        solver = method_for(method, harmonics)
        frames.append(pd.DataFrame({**points, "model": model_label(model),
                                    "method": solver.name, **search(model, solver)}))
    return _with_notes(pd.concat(frames, ignore_index=True))


def _with_notes(table: pd.DataFrame) -> pd.DataFrame:
    table["status"] = table["status"].astype(np.int64)
    table["note"] = status_notes(table["status"].to_numpy(), model=table["model"].to_numpy())
    return table


def optimum_table(delta, *, sigma_a, sigma_b, models, methods, stroke="d-2a", eps=None,
                  harmonics: int = 8) -> pd.DataFrame:
    """``xi_x, R_xx, V_xx`` over ``delta`` for each model and method (Figs. 8-12; Sec. VII).

    ``xi_x`` maximizes the speed ``|V_x(xi)|``.  ``method="exact"`` optimizes the exact
    ``V`` (coarser searches: xi_x to 1e-6, enough for curves, warm-started from the first
    harmonic's optimum; the first harmonic scans 24 in ``xi`` to 1e-9 and takes the closed
    form in ``R``).  All models of a method are searched together, in one vectorized search
    (:func:`~twosphere_cli.studies.optimize.optimize_radius_ratios`).  Columns
    ``delta, sigma_a, sigma_b, model, method, stroke, eps, xi_x, R_xx, V_xx, status, note``.
    """
    points = combine({"delta": delta, "sigma_a": sigma_a, "sigma_b": sigma_b})
    frames = {}
    for method in methods:
        solver = method_for(method, harmonics)
        # exact: a coarser scan, xi_x to 1e-6 (its values are good to 1e-10, which place a
        # flat maximum to ~1e-5 anyway)
        search = dict(grid=24) if solver.name == "first-harmonic" else dict(grid=12, xtol=1e-6)
        found = optimize_radius_ratios(points["delta"], sigma_a=points["sigma_a"],
                                       sigma_b=points["sigma_b"], models=models,
                                       method=solver, stroke=stroke, eps=eps, **search)
        for model, best in zip(models, found):
            frames[model_label(model), solver.name] = pd.DataFrame({
                **points, "model": model_label(model), "method": solver.name,
                "stroke": stroke if eps is None else "fixed eps", "eps": best.eps,
                "xi_x": best.xi_x, "R_xx": best.R_xx, "V_xx": best.V_xx,
                "status": best.status})
    # the order of _searched: model by model, each with its methods
    order = [(model_label(m), method_for(k, harmonics).name)
             for m, k in itertools.product(models, methods)]
    return _with_notes(pd.concat([frames[key] for key in order], ignore_index=True))
