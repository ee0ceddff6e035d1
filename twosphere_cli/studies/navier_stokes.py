"""The models beside small-amplitude Navier-Stokes: ``v2 = V/eps^2`` against the shipped data.

The package data ``navier-stokes-small-amplitude.toml`` holds ``v2(R)`` of the full
Navier-Stokes equations for ``xi = 0.5``, neutrally buoyant spheres, at ``delta = 3`` (16
values of ``R``, 0.1-500) and ``delta = 3.5`` (8 values), computed with the public code of
Derr, Dombrowski, Rycroft and Klotsa (J. Fluid Mech. 952, A8, 2022; docs/navier-stokes.md
states the provenance and accuracy).  This module compares every model's small-amplitude
``v2`` with it (:func:`comparison_table`) and measures the errors and the reversal of the
swimming direction (:func:`summary_table`).  These are measurements of ours, not numbers
of the paper.

``v2`` of a model is the exact ``O(eps^2)`` limit of its Eq. 2.5 (:func:`small_amplitude_v2`),
computed through the :class:`~twosphere_cli.physics.models.Model` interface for any model;
for the paper's models it equals Eq. 6.7 (tested).

References
----------
.. [1] N. Derr, T. Dombrowski, C. H. Rycroft and D. Klotsa, "Reciprocal swimming at
   intermediate Reynolds number", J. Fluid Mech. 952, A8 (2022), arXiv:2202.03669.
.. [2] B. U. Felderhof, arXiv:2206.05272 (2022), Eqs. 2.5 and 6.7.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from ..data import derr_refined_document, navier_stokes_document, solver_cache_document
from ..solvers.navier_stokes import MESH_LEVELS, MeshSpec, solve_small_amplitude
from ..solvers.navier_stokes.solver import error_estimate as grid_error_estimate
from ..solvers.navier_stokes.solver import solution_from_levels
from ..solvers.navier_stokes.small_amplitude import point_v2
from ..physics.parameters import Swimmer
from ..physics.extension import EXTENSION_VALID_FROM_R
from ..physics.models import get_model
from ..physics.moments import mean_of_impetus, phase_grid
from ..solvers import Status, combine_notes, status_notes
from .asymptotics import optimize_small_amplitude
from .optimize import REVERSAL_R_RANGE, reversal_over_R

__all__ = [
    "NavierStokesSeries",
    "navier_stokes_series",
    "MeshRefinement",
    "data_mesh_refinement",
    "small_amplitude_v2",
    "data_reversal",
    "model_reversal",
    "comparison_table",
    "summary_table",
    "summary_markdown",
    "LOW_R",
    "UNDER_RESOLVED_R",
    "EXTENSION_VALID_FROM_R",
    "NAVIER_STOKES",
    "navier_stokes_v2_table",
    "NavierStokesOptimum",
    "navier_stokes_optimum",
    "model_small_amplitude_optimum",
    "optimum_table",
    "PAPER_MODELS",
    "default_xi_bounds",
]

def default_xi_bounds(delta):
    """The default ``xi`` range of the optimum searches, ``(0.1, min(0.95, delta - 1.05))``:
    the paper's ``0 < xi < 1`` (a swimmer with ``xi > 1`` is the mirror image of one with
    ``1/xi``, its forward peak the other's backward branch, which beyond the reversal grows
    without a peak), spheres not touching."""
    return (0.1, min(0.95, float(delta) - 1.05))


#: The paper's models, whose small-amplitude optimum is Sec. VI's (Figs. 3-4).
PAPER_MODELS = ("oseen", "oseen-star", "oseen-dipole")

#: The range of ``R`` of the headline error (``R <= 20``: below the reversal, where the
#: Navier-Stokes values are resolved).
LOW_R = 20.0
#: From here on the shipped Navier-Stokes values are under-resolved (the data file's note).
UNDER_RESOLVED_R = 150.0
#: The ``model`` column of the Navier-Stokes rows.
NAVIER_STOKES = "navier-stokes"


@dataclasses.dataclass(frozen=True)
class NavierStokesSeries:
    """One series of the Navier-Stokes data: a swimmer and ``v2`` at its values of ``R``
    (``mesh``: the code's mesh parameter ``m`` of each value)."""

    label: str
    xi: float
    delta: float
    sigma_a: float
    sigma_b: float
    R: np.ndarray
    v2: np.ndarray
    mesh: np.ndarray

    def groups(self) -> dict[str, float]:
        return {"xi": self.xi, "delta": self.delta, "sigma_a": self.sigma_a,
                "sigma_b": self.sigma_b}


def navier_stokes_series() -> tuple[NavierStokesSeries, ...]:
    """The shipped series, in the file's order."""
    return tuple(
        NavierStokesSeries(label=s["label"], xi=float(s["xi"]), delta=float(s["delta"]),
                           sigma_a=float(s["sigma_a"]), sigma_b=float(s["sigma_b"]),
                           R=np.array(s["R"], dtype=float), v2=np.array(s["v2"], dtype=float),
                           mesh=np.array(s["mesh"], dtype=int))
        for s in navier_stokes_document()["series"])


@dataclasses.dataclass(frozen=True)
class MeshRefinement:
    """A point of the data re-run by the same code on finer meshes
    (``navier-stokes-derr-refined.toml``): ``v2`` at each ``mesh`` (increasing, from the
    shipped value's; the last the finest)."""

    xi: float
    delta: float
    sigma_a: float
    sigma_b: float
    R: float
    mesh: np.ndarray
    v2: np.ndarray

    @property
    def shipped_mesh(self) -> int:
        return int(self.mesh[0])

    @property
    def finest(self) -> float:
        return float(self.v2[-1])


def data_mesh_refinement() -> tuple[MeshRefinement, ...]:
    """The refined points of the data, in the file's order (docs/navier-stokes.md, Sec. 7:
    the data's differences from our solver at ``R >= 30`` are their own mesh error)."""
    return tuple(
        MeshRefinement(xi=float(r["xi"]), delta=float(r["delta"]), sigma_a=float(r["sigma_a"]),
                       sigma_b=float(r["sigma_b"]), R=float(r["R"]),
                       mesh=np.array(r["mesh"], dtype=int), v2=np.array(r["v2"], dtype=float))
        for r in derr_refined_document()["refinement"])


def small_amplitude_v2(model, *, xi, delta, R, sigma_a=1.0, sigma_b=1.0):
    """``v2 = lim_{eps -> 0} V/eps^2`` of any model: the exact ``O(eps^2)`` mean velocity.

    At first order in ``f`` the velocity is ``U_1 = Re(f omega w e^{i omega t})`` with

        (Z + i omega M) w = [(zeta_11 - zeta_22) + i omega (m_11 - m_22)]/2     at x = d

    (the linear part of Eq. 2.5 with the impetus of Eqs. 2.11-2.14); the mean of Eq. 2.5 at
    order ``f^2`` is ``Z(d) mean(U) = I_0 - <Z_1 U_1>`` with ``Z_1 = Z'(d) f sin(omega t)``,
    ``-<Z_1 U_1> = f^2 omega Z'(d) Im(w)/2``, and ``I_0`` the mean impetus (zero in the
    paper's models, :meth:`~twosphere_cli.physics.models.Model.mean_impetus`; it must be
    ``O(f^2)``).  So ``v2 = a [I_0/f^2 + omega Z'(d) Im(w)/2] / (Z(d) omega)``.

    Parameters
    ----------
    model : str or Model
    xi, delta, R, sigma_a, sigma_b : array_like
        The groups (broadcast together); ``eps`` plays no part.

    Notes
    -----
    ``w`` and ``F_m = -<Z_1 U_1>`` are the model's
    (:meth:`~twosphere_cli.physics.models.Model.first_order_response`,
    :meth:`~twosphere_cli.physics.models.Model.mechanical_mean_force`; ``Z'(d)`` by a
    complex step).  The mean impetus and ``F_m`` are evaluated at
    ``eps = (delta - 1 - xi)/2`` and divided by ``f^2``.
    """
    model = get_model(model)
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                   for v in (xi, delta, R, sigma_a, sigma_b)))
    xi, delta, R, sigma_a, sigma_b = arrays
    swimmer = Swimmer.from_groups(xi=xi, delta=delta, eps=0.5 * (delta - 1 - xi), R=R,
                                  sigma_a=sigma_a, sigma_b=sigma_b)
    exact_mean = model.mean_impetus(swimmer)
    drive = model.impetus(phase_grid(64), swimmer.expand()) if exact_mean is None else None
    mean_force = (mean_of_impetus(model, swimmer, drive, exact_mean)
                  + model.mechanical_mean_force(swimmer))
    return swimmer.a * mean_force / (swimmer.f**2 * model.friction(swimmer.d, swimmer)
                                     * swimmer.omega)


def data_reversal(series: NavierStokesSeries) -> float:
    """The first ``R`` where the Navier-Stokes ``v2`` changes sign from + to -, linear in
    ``log R`` between the two points around it (NaN if it does not)."""
    sign = np.sign(series.v2)
    where = np.flatnonzero((sign[:-1] > 0) & (sign[1:] < 0))
    if not where.size:
        return float("nan")
    i = where[0]
    x0, x1 = np.log(series.R[i]), np.log(series.R[i + 1])
    y0, y1 = series.v2[i], series.v2[i + 1]
    return float(np.exp(x0 - y0 * (x1 - x0) / (y1 - y0)))


def model_reversal(model, series: NavierStokesSeries):
    """``R_rev`` of the model's small-amplitude ``v2(R)`` for the series' swimmer, with its
    status (:func:`~twosphere_cli.studies.optimize.reversal_over_R`)."""
    found = reversal_over_R(**series.groups(), eps=0.0, model=model,
                            velocity=lambda R, **groups: small_amplitude_v2(model, R=R,
                                                                            **groups))
    return float(found.R_rev), int(found.status)


def _data_notes(series: NavierStokesSeries) -> np.ndarray:
    """Where the data file says the values are not resolved (``R >= 150``)."""
    notes = np.full(series.R.size, "", dtype=object)
    notes[series.R >= UNDER_RESOLVED_R] = (
        f"Navier-Stokes under-resolved at R >= {UNDER_RESOLVED_R:g} (the data file: the mesh "
        "m = 64 values up to 20 % off, the R = 500, m = 128 value about 5 %)")
    return notes


def _model_flags(model, R: np.ndarray, groups: dict):
    """``(status, notes)`` of a model's ``v2`` at ``R``: ``OUTSIDE_MODEL_RANGE`` where the
    model is not validated (:meth:`~twosphere_cli.physics.models.Model.valid`)."""
    model = get_model(model)
    R = np.asarray(R, dtype=float)
    swimmer = Swimmer.from_groups(**{**groups, "R": R, "eps": 0.0})
    outside = ~np.broadcast_to(model.valid(swimmer), R.shape)
    status = np.where(outside, int(Status.OUTSIDE_MODEL_RANGE), 0).astype(np.int64)
    notes = np.full(R.shape, "", dtype=object)
    notes[outside] = (f"{model.name} not validated below R = {EXTENSION_VALID_FROM_R:g} "
                      "(1.3-1.7 times too high at R = 0.003-0.03 against further "
                      "Navier-Stokes runs)"
                      if model.name == "oseen-dipole-streaming" else
                      status_notes(int(Status.OUTSIDE_MODEL_RANGE), model=model).item())
    return status, notes


def comparison_table(models, curve_R=None) -> pd.DataFrame:
    """Every series: the Navier-Stokes points, each model's ``v2`` there, the reversals and
    dense model curves.

    Parameters
    ----------
    models : sequence of str or Model
    curve_R : array_like, optional
        ``R`` of the dense model curves (the data's ``R`` are added to them); none if
        omitted.

    Returns
    -------
    pandas.DataFrame
        One row per series, model, ``method`` and ``R``, where ``method`` says what the
        row holds: ``"data"`` -- ``v2`` at the Navier-Stokes ``R`` (``model =
        "navier-stokes"`` for the data itself; every model's small-amplitude ``v2``
        beside it); ``"reversal"`` -- the reversal ``R`` (``v2 = 0``; for the data
        interpolated by :func:`data_reversal`, for a model :func:`model_reversal`; NaN with
        a note where there is none); ``"curve"`` -- the dense curves.  Columns ``series,
        xi, delta, sigma_a, sigma_b, model, method, R, v2, v2_ns, ratio`` (``v2/v2_ns``),
        ``rel_error`` (``ratio - 1``), ``mesh`` (the data's mesh parameter), ``status``
        (:class:`~twosphere_cli.solvers.Status`: ``OUTSIDE_MODEL_RANGE`` where the model is
        not validated, ``NO_REVERSAL``) and ``note``.
    """
    frames = []
    for series in navier_stokes_series():
        fixed = {"series": series.label, **series.groups()}
        notes = _data_notes(series)
        frames += [pd.DataFrame({**fixed, "method": "data", "model": NAVIER_STOKES,
                                 "R": series.R, "v2": series.v2, "v2_ns": series.v2,
                                 "mesh": series.mesh, "status": 0, "note": notes}),
                   _reversal_row(fixed, NAVIER_STOKES, data_reversal(series), 0)]
        for model in models:
            name = get_model(model).name
            status, model_notes = _model_flags(model, series.R, series.groups())
            frames += [pd.DataFrame({**fixed, "method": "data", "model": name, "R": series.R,
                                     "v2": small_amplitude_v2(model, R=series.R,
                                                              **series.groups()),
                                     "v2_ns": series.v2, "mesh": series.mesh,
                                     "status": status,
                                     "note": combine_notes(notes, model_notes)}),
                       _reversal_row(fixed, name, *model_reversal(model, series))]
            if curve_R is not None:
                dense = np.union1d(np.asarray(curve_R, dtype=float).ravel(), series.R)
                status, model_notes = _model_flags(model, dense, series.groups())
                frames.append(pd.DataFrame({
                    **fixed, "method": "curve", "model": name, "R": dense,
                    "v2": small_amplitude_v2(model, R=dense, **series.groups()),
                    "status": status, "note": model_notes}))
    table = pd.concat(frames, ignore_index=True)
    table["ratio"] = table["v2"] / table["v2_ns"]
    table["rel_error"] = table["ratio"] - 1
    table["mesh"] = table["mesh"].astype("Int64")
    table["status"] = table["status"].astype(np.int64)
    columns = ["series", "xi", "delta", "sigma_a", "sigma_b", "model", "method", "R", "v2",
               "v2_ns", "ratio", "rel_error", "mesh", "status", "note"]
    return table[columns]


def _reversal_row(fixed: dict, name: str, R_rev: float, status: int) -> pd.DataFrame:
    found = np.isfinite(R_rev)
    low, high = REVERSAL_R_RANGE
    note = "" if found else (status_notes(np.array([status | int(Status.NO_REVERSAL)]))[0]
                             + f" ({low:g} <= R <= {high:.0e})".replace("e+0", "e"))
    return pd.DataFrame({**fixed, "method": ["reversal"], "model": [name], "R": [R_rev],
                         "v2": [0.0 if found else np.nan],
                         "status": [status | (0 if found else int(Status.NO_REVERSAL))],
                         "note": [note]})


def _rms(values) -> float:
    values = np.asarray(values, dtype=float)
    return float(np.sqrt(np.mean(values**2))) if values.size else float("nan")


def summary_table(table: pd.DataFrame) -> pd.DataFrame:
    """Per series and model, from a :func:`comparison_table`: the rms relative error of
    ``v2`` for ``R <= 20`` and for all ``R``, and the reversal ``R`` against the data's.

    Columns ``series, xi, delta, model, rms_low_R`` (``R <= LOW_R``), ``points_low_R``,
    ``rms_all``, ``points_all``, ``R_rev`` (the model's, NaN if it does not reverse),
    ``R_rev_ns`` (interpolated from the data), ``R_rev_error`` (``R_rev/R_rev_ns - 1``),
    ``note``.
    """
    rows = []
    for label, block in table.groupby("series", sort=False):
        data = block[(block["method"] == "data") & (block["model"] != NAVIER_STOKES)]
        reversals = block[block["method"] == "reversal"].set_index("model")
        reversal_ns = float(reversals.loc[NAVIER_STOKES, "R"])
        for name, rows_of_model in data.groupby("model", sort=False):
            low = rows_of_model["R"] <= LOW_R
            reversal = float(reversals.loc[name, "R"])
            rows.append({"series": label, "xi": rows_of_model["xi"].iloc[0],
                         "delta": rows_of_model["delta"].iloc[0], "model": name,
                         "rms_low_R": _rms(rows_of_model["rel_error"][low]),
                         "points_low_R": int(low.sum()),
                         "rms_all": _rms(rows_of_model["rel_error"]),
                         "points_all": len(rows_of_model), "R_rev": reversal,
                         "R_rev_ns": reversal_ns, "R_rev_error": reversal / reversal_ns - 1,
                         "note": reversals.loc[name, "note"]})
    return pd.DataFrame(rows)


def summary_markdown(summary: pd.DataFrame) -> str:
    """The summary as a Markdown table (the report's Navier-Stokes section)."""
    lines = ["| series | model | rms rel. error, R <= 20 | rms rel. error, all R | "
             "reversal R, model | reversal R, Navier-Stokes | reversal error |",
             "|---|---|---:|---:|---:|---:|---:|"]
    for row in summary.itertuples():
        reverses = np.isfinite(row.R_rev)
        lines.append(
            f"| {row.series} | {row.model} | {row.rms_low_R:.3f} ({row.points_low_R} points) | "
            f"{row.rms_all:.3f} ({row.points_all}) | "
            f"{f'{row.R_rev:.1f}' if reverses else 'none'} | {row.R_rev_ns:.1f} | "
            f"{f'{100 * row.R_rev_error:+.1f} %' if reverses else '-'} |")
    return "\n".join(lines) + "\n"


def _same(a, b) -> bool:
    """Inputs match a cache entry exactly (floats as written to and read from TOML)."""
    a, b = np.atleast_1d(np.asarray(a, dtype=float)), np.atleast_1d(np.asarray(b, dtype=float))
    return a.shape == b.shape and bool(np.all(a == b))


def cache_source() -> str:
    """``"cache: twosphere VERSION, commit C, DATE, mesh M"``: where cached values come from."""
    p = solver_cache_document()["provenance"]
    return (f"cache: twosphere {p.get('package', '?')}, commit {p.get('commit', '?')}, "
            f"{p.get('date', '?')}, mesh {p.get('mesh', '?')}")


def cached_solution(xi, delta, R, sigma_a=1.0, sigma_b=1.0):
    """The solver's default-mesh solution of exactly these inputs from the package cache
    (``data/navier-stokes-solver-cache.toml``), or ``None`` where it holds none."""
    for entry in solver_cache_document()["solve"]:
        if all(_same(entry[k], v) for k, v in (("xi", xi), ("delta", delta), ("R", R),
                                                 ("sigma_a", sigma_a), ("sigma_b", sigma_b))):
            return solution_from_levels(xi, delta, sigma_a, sigma_b, entry["R"],
                                        entry["v2"], entry["v2_coarse"])
    return None


def navier_stokes_v2_table(xi, delta, R, sigma_a=1.0, sigma_b=1.0, *,
                           mesh="default", cache=True) -> pd.DataFrame:
    """Small-amplitude Navier-Stokes ``v2(R)`` of any swimmer from the finite-element solver.

    A table around :func:`twosphere_cli.solvers.navier_stokes.solve_small_amplitude` (needs the
    optional extra ``navier-stokes``).

    Parameters
    ----------
    xi, delta, sigma_a, sigma_b : float
        The swimmer.
    R : array_like
        The values of ``R``.
    mesh : {"default", "fine", "coarse", "reference"} or MeshSpec
    cache : bool
        Use the package cache of solver results where it holds exactly these inputs (on
        the default mesh; :func:`cached_solution`).

    Returns
    -------
    pandas.DataFrame
        One row per ``R``: ``xi, delta, sigma_a, sigma_b, R, v2`` (Felderhof's sign, as the
        shipped data), ``v2_coarse``, ``v2_error`` (the grid-convergence estimate),
        ``status`` (:class:`~twosphere_cli.solvers.Status`), ``note``, ``source``
        (``"solver"`` or the cache's provenance, :func:`cache_source`), ``seconds`` (NaN
        when cached).
    """

    solution, source = None, "solver"
    if cache and mesh == "default":
        solution = cached_solution(xi, delta, R, sigma_a, sigma_b)
        source = cache_source() if solution is not None else source
    if solution is None:
        solution = solve_small_amplitude(xi, delta, sigma_a, sigma_b, R, mesh=mesh)
    return pd.DataFrame({"xi": solution.xi, "delta": solution.delta,
                         "sigma_a": solution.sigma_a, "sigma_b": solution.sigma_b,
                         "R": solution.R, "v2": solution.v2, "v2_coarse": solution.v2_coarse,
                         "v2_error": solution.error_estimate, "status": solution.status,
                         "note": solution.notes, "source": source,
                         "seconds": solution.seconds})


@dataclasses.dataclass(frozen=True)
class NavierStokesOptimum:
    """The forward optimum of the small-amplitude Navier-Stokes ``v2`` over ``xi`` and ``R``.

    ``xi, R, v2`` at the optimum (``v2``, ``v2_coarse`` and ``error_estimate`` re-solved
    there on the default mesh), ``status`` (:class:`~twosphere_cli.solvers.Status`: the solver's flags
    there, ``AT_EDGE`` where the optimum lies on an edge of the search box,
    ``NOT_CONVERGED`` where the optimizer did not meet its tolerance), ``evaluations``
    (solver calls of the search) and ``note``.
    """

    delta: float
    sigma_a: float
    sigma_b: float
    xi: float
    R: float
    v2: float
    v2_coarse: float
    error_estimate: float
    status: int
    evaluations: int
    note: str


def navier_stokes_optimum(delta, sigma_a=1.0, sigma_b=1.0, *, xi_bounds=None,
                          R_bounds=(0.3, 100.0), start=(0.5, 5.0), search_mesh="coarse",
                          xatol=0.01, maxiter=80, max_solves=60) -> NavierStokesOptimum:
    """The radius ratio and ``R`` that maximize the small-amplitude Navier-Stokes ``v2``.

    The small-amplitude analogue of the paper's Sec. VII optimum (Figs. 8-12: ``xi_x`` and
    ``R_xx`` at given ``delta``), with the finite-element solver
    (:func:`twosphere_cli.solvers.navier_stokes.solve_small_amplitude`) in place of a model: the
    forward (positive) peak of ``v2`` over ``xi`` and ``log R``, by Nelder-Mead
    (``scipy.optimize.minimize``) inside the box.  Beyond the reversal ``-v2`` grows with
    ``R`` without a peak (as for the extension model), so only the forward peak is sought.

    Parameters
    ----------
    delta, sigma_a, sigma_b : float
        The fixed geometry and densities.
    xi_bounds : (float, float), optional
        Default :func:`default_xi_bounds`: ``(0.1, min(0.95, delta - 1.05))``.
    R_bounds : (float, float)
        The range of ``R``.
    start : (float, float)
        ``(xi, R)`` to start from.
    search_mesh : str or MeshSpec
        The mesh of the search (one level, no error estimate); the optimum is then
        solved again on the default mesh with its estimate.
    xatol : float
        Tolerance of the simplex in ``xi`` and ``log10 R``.
    maxiter : int
    max_solves : int
        At most this many solver calls in the search (scipy's ``maxfev``); the optimum
        costs at most ``max_solves + 1`` solves on the search mesh (one for the scale)
        plus one point (two levels) on the default mesh.

    Notes
    -----
    Each evaluation meshes and solves anew (a few seconds on the coarse mesh), and the
    mesh changes with ``xi``, which makes ``v2`` a slightly noisy function (about 1e-4
    relative); the simplex stops when its vertices agree to ``xatol`` and their ``v2`` to
    1e-3 relative.  Measured at ``delta = 3``, neutrally buoyant, coarse search: after 32
    evaluations (3-30 s each on a loaded machine) the last ten lay within
    ``xi = 0.580-0.589``, ``R = 5.5-6.4``, ``v2 = 0.00512-0.00513`` (the shipped series'
    peak at ``xi = 0.5``: 0.00488 at ``R = 5``).
    """
    from scipy.optimize import minimize


    delta, sigma_a, sigma_b = float(delta), float(sigma_a), float(sigma_b)
    if xi_bounds is None:
        xi_bounds = default_xi_bounds(delta)
    spec = search_mesh if isinstance(search_mesh, MeshSpec) else MESH_LEVELS[search_mesh]
    box = [tuple(map(float, xi_bounds)), tuple(np.log10(np.asarray(R_bounds, dtype=float)))]
    calls = 0
    x0 = np.array([start[0], np.log10(start[1])], dtype=float)
    scale = abs(point_v2(float(x0[0]), delta, sigma_a, sigma_b, 10.0 ** x0[1], spec)) or 1.0

    def objective(x):
        # -v2 in units of |v2| at the start: fatol is then relative, above the mesh noise
        nonlocal calls
        calls += 1
        return -point_v2(float(x[0]), delta, sigma_a, sigma_b, 10.0 ** float(x[1]),
                         spec) / scale

    found = minimize(objective, x0, method="Nelder-Mead", bounds=box,
                     options={"xatol": xatol, "fatol": 1e-3, "maxiter": maxiter,
                              "maxfev": max_solves,
                              "initial_simplex": [x0, x0 + [0.15, 0.0], x0 + [0.0, 0.3]]})
    xi, R = float(found.x[0]), float(10.0 ** found.x[1])
    solution = solve_small_amplitude(xi, delta, sigma_a, sigma_b, [R])
    status = int(solution.status[0])
    edge = any(abs(v - lo) < 2 * xatol or abs(hi - v) < 2 * xatol
               for v, (lo, hi) in zip(found.x, box))
    if edge:
        status |= int(Status.AT_EDGE)
    if not found.success:
        status |= int(Status.NOT_CONVERGED)
    notes = [str(solution.notes[0])] if solution.notes[0] else []
    if edge:
        notes.append("optimum at the edge of the search box")
    if not found.success:
        notes.append(f"optimizer: {found.message}")
    return NavierStokesOptimum(delta=delta, sigma_a=sigma_a, sigma_b=sigma_b, xi=xi, R=R,
                               v2=float(solution.v2[0]),
                               v2_coarse=float(solution.v2_coarse[0]),
                               error_estimate=float(solution.error_estimate[0]),
                               status=status, evaluations=calls, note="; ".join(notes))


def _cached_optimum(delta, sigma_a, sigma_b):
    for entry in solver_cache_document()["optimum"]:
        if all(_same(entry[k], v) for k, v in (("delta", delta), ("sigma_a", sigma_a),
                                                 ("sigma_b", sigma_b))):
            return entry
    return None


def model_small_amplitude_optimum(model, delta, sigma_a=1.0, sigma_b=1.0, *,
                                  xi_bounds=None, R_bounds=(0.03, 300.0)) -> dict:
    """A model's own small-amplitude optimum: ``xi_x``, ``R_2xx`` and ``V_2xx/eps^2``.

    The paper's models (:data:`PAPER_MODELS`): Sec. VI's optimum
    (:func:`~twosphere_cli.studies.asymptotics.optimize_small_amplitude`, Eq. 6.10; the
    ``optimize --small-amplitude`` values, on ``0 < xi < min(1, delta - 1)``).  Any other
    model (the extension): the maximum of its exact small-amplitude ``v2``
    (:func:`small_amplitude_v2`) over ``xi`` and ``log10 R`` in the box, by bounded
    L-BFGS-B (``scipy.optimize.minimize``) from the best point of a 9 x 9 scan; ``status``
    ``AT_EDGE`` where it ends on the box's edge.

    Returns
    -------
    dict
        ``xi_x, R_2xx, V_2xx_per_eps2, status``.
    """
    from scipy.optimize import minimize

    name = get_model(model).name
    delta, sigma_a, sigma_b = float(delta), float(sigma_a), float(sigma_b)
    if name in PAPER_MODELS:
        best = optimize_small_amplitude(delta, sigma_a=sigma_a, sigma_b=sigma_b, model=name)
        return {"xi_x": float(best.xi_x), "R_2xx": float(best.R_2xx),
                "V_2xx_per_eps2": float(best.V_2xx), "status": int(best.status)}
    if xi_bounds is None:
        xi_bounds = default_xi_bounds(delta)
    box = np.array([xi_bounds, np.log10(np.asarray(R_bounds, dtype=float))], dtype=float)

    def v2(x):
        return small_amplitude_v2(name, xi=x[0], delta=delta, R=10.0 ** x[1],
                                  sigma_a=sigma_a, sigma_b=sigma_b)

    grid = np.meshgrid(np.linspace(*box[0], 9), np.linspace(*box[1], 9), indexing="ij")
    scan = v2(grid)
    start = np.unravel_index(np.nanargmax(scan), scan.shape)
    found = minimize(lambda x: -float(v2(x)), [grid[0][start], grid[1][start]],
                     method="L-BFGS-B", bounds=box)
    edge = np.any(np.isclose(found.x, box[:, 0], atol=1e-6)
                  | np.isclose(found.x, box[:, 1], atol=1e-6))
    status = (int(Status.AT_EDGE) if edge else 0) | (0 if found.success
                                                      else int(Status.NOT_CONVERGED))
    return {"xi_x": float(found.x[0]), "R_2xx": float(10.0 ** found.x[1]),
            "V_2xx_per_eps2": float(-found.fun), "status": status}


def optimum_table(delta, sigma_a=1.0, sigma_b=1.0, *,
                  models=PAPER_MODELS + ("oseen-dipole-streaming",), ns_optimum=None,
                  cache=True, **search) -> pd.DataFrame:
    """The Navier-Stokes small-amplitude optimum beside each model's (issue 22).

    Parameters
    ----------
    delta, sigma_a, sigma_b : float
        The fixed geometry and densities.
    models : sequence of str
    ns_optimum : NavierStokesOptimum, optional
        The Navier-Stokes optimum if already found (:func:`navier_stokes_optimum`, which
        is called with ``search`` otherwise).
    cache : bool
        Use the package cache (``data/navier-stokes-solver-cache.toml``) where it holds
        this ``delta, sigma_a, sigma_b`` (and no ``search`` options are given): the
        optimum, and the solver's ``v2`` at each model's optimum where that optimum is the
        cached one to 1e-9.

    Returns
    -------
    pandas.DataFrame
        One row for ``navier-stokes`` and one per model: ``delta, sigma_a, sigma_b, model,
        xi_x, R_2xx, V_2xx_per_eps2`` (the row's own optimum: the solver's or the model's),
        ``v2_ns`` (the Navier-Stokes ``v2`` at that ``xi_x, R_2xx``, default mesh),
        ``v2_ns_coarse`` (the same on the estimate's coarser level), ``v2_ns_error`` (its
        estimate), ``v2_ns_ratio`` (``v2_ns`` over the Navier-Stokes
        optimum's: what following the model's optimum costs), ``status``, ``note``,
        ``solves`` (solver calls of the row), ``source`` (``"solver"`` or the cache's
        provenance).  Each model row costs one solver point (two
        mesh levels); the Navier-Stokes row the search's solves (at most ``max_solves``,
        :func:`navier_stokes_optimum`), one for its scale and the optimum's two levels.
    """
    delta, sigma_a, sigma_b = float(delta), float(sigma_a), float(sigma_b)
    entry = _cached_optimum(delta, sigma_a, sigma_b) if cache and not search else None
    source = cache_source() if entry is not None else "solver"
    if ns_optimum is not None:
        best = ns_optimum
    elif entry is not None:
        best = NavierStokesOptimum(
            **{k: entry[k] for k in ("delta", "sigma_a", "sigma_b", "xi", "R", "v2",
                                     "v2_coarse", "status", "evaluations", "note")},
            error_estimate=float(grid_error_estimate(entry["v2"], entry["v2_coarse"])))
    else:
        best = navier_stokes_optimum(delta, sigma_a, sigma_b, **search)
    rows = [{"model": NAVIER_STOKES, "xi_x": best.xi, "R_2xx": best.R,
             "V_2xx_per_eps2": best.v2, "v2_ns": best.v2, "v2_ns_coarse": best.v2_coarse,
             "v2_ns_error": best.error_estimate, "status": best.status, "note": best.note,
             "solves": best.evaluations + 3, "source": source}]
    cached_at = {m["model"]: m for m in (entry or {}).get("models", [])}
    for model in models:
        own = model_small_amplitude_optimum(model, delta, sigma_a, sigma_b)
        hit = cached_at.get(get_model(model).name)
        if hit is not None and np.allclose([hit["xi_x"], hit["R_2xx"]],
                                           [own["xi_x"], own["R_2xx"]], rtol=1e-9, atol=0):
            # the model's optimum as cached (to the optimizer's tolerance): its solve too
            at = solution_from_levels(hit["xi_x"], delta, sigma_a, sigma_b, hit["R_2xx"],
                                      hit["v2"], hit["v2_coarse"])
            row_source = source
        else:
            at = solve_small_amplitude(own["xi_x"], delta, sigma_a, sigma_b, [own["R_2xx"]])
            row_source = "solver"
        status = own["status"] | int(at.status[0])
        note = str(np.asarray(combine_notes(status_notes(own["status"]), at.notes[0])).ravel()[0])
        rows.append({"model": get_model(model).name, **own, "v2_ns": float(at.v2[0]),
                     "v2_ns_coarse": float(at.v2_coarse[0]),
                     "v2_ns_error": float(at.error_estimate[0]), "status": status,
                     "note": note, "solves": 2, "source": row_source})
    table = pd.DataFrame(rows)
    table.insert(0, "sigma_b", sigma_b)
    table.insert(0, "sigma_a", sigma_a)
    table.insert(0, "delta", delta)
    table.insert(table.columns.get_loc("v2_ns_error") + 1, "v2_ns_ratio",
                 table["v2_ns"] / best.v2)
    return table
