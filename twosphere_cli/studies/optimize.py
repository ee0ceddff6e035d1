"""Optimization of the scale number ``R`` and the radius ratio ``xi`` (Secs. IV and VII).

All searches are vectorized: they run one search per parameter point, all points advancing
together, so a whole curve ``xi_x(delta)`` costs a few dozen array evaluations rather than a
Python loop over points; the optima of several models advance in one search too
(:func:`optimize_radius_ratios`: one :func:`solve` per model and step).  A scan of the
range guards against a second, lower maximum; scipy's elementwise solvers
(:mod:`scipy.optimize.elementwise`: ``bracket_minimum``, ``find_minimum``, ``find_root``,
scipy >= 1.15) do the rest, handed the values the scan already has.  The optimum of a
numerical method (``exact``, ``harmonics``) of the paper's models, and its peak over ``R``,
start from the first-harmonic one and end by Newton's method on central differences
(:func:`newton_maximum`: about 21 solves an optimum, where the nested searches take about
70 from the same start and 1000 with the full scans); the searches take the points it
gives up.

The peak over ``R`` is the extremum of the speed ``|V|`` (as ``R_x = sqrt(B/C)`` is for
``V^(1)``), so a swimmer that swims backward (``V < 0``: ``xi > 1``, heavy small spheres)
has its peak found too, with ``V_x < 0``.  Every optimum carries a
:class:`~twosphere_cli.solvers.Status`: ``AT_EDGE`` where the extremum lies on the edge of
the search range, ``NO_EXTREMUM`` where ``V`` vanishes identically (``eps = 0``, equal
spheres of equal density, no inertia), and the solver's flags at the optimum.

References
----------
.. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
   swimmer", arXiv:2206.05272 (2022), Eqs. 4.6 and Sec. VII.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Optional

import numpy as np

from ..errors import ParameterError
from ..physics.parameters import Swimmer
from ..physics.models import get_model
from ..solvers import ScalingForm, Status, flag_non_finite, resolve_method, solve

__all__ = [
    "maximize",
    "Extremum",
    "search_extremum",
    "NewtonMaximum",
    "newton_maximum",
    "RMaximum",
    "maximize_over_R",
    "Reversal",
    "search_reversal",
    "RReversal",
    "reversal_over_R",
    "REVERSAL_R_RANGE",
    "stroke_amplitude",
    "radius_ratio_bounds",
    "RadiusRatioOptimum",
    "optimize_radius_ratio",
    "optimize_radius_ratios",
    "STROKES",
    "method_for",
]

#: Stroke rules of Sec. VII: ``f = d - 2a`` (Figs. 8-12) and ``f = d - a - b`` (contact).
STROKES = ("d-2a", "d-a-b")

#: ``log R`` is searched within these bounds at most (``R`` from 1e-12 to 1e12).
LOG_R_BOUNDS = (np.log(1e-12), np.log(1e12))

#: Absolute tolerance of a search's abscissa by default (``log R``: relative in ``R``; the
#: radius ratio ``xi``).  A flat maximum is located only to about ``sqrt(e)`` of the
#: relative error ``e`` of its values anyway (1.5e-8 for closed forms, 1e-5 for ``exact``
#: at its rtol), so a smaller tolerance would buy nothing.
XTOL = 1e-9
#: The factor by which scipy's bracket search grows (or closes in on a limit) per step.
_BRACKET_FACTOR = 8.0
#: Iterations of the bracket search: from a scan step to the limit at ``_BRACKET_FACTOR``
#: per step takes about 20.
_BRACKET_ITERATIONS = 60


def method_for(method, harmonics: Optional[int] = None):
    """A method object from a name or an object; ``harmonics`` configures the harmonics
    method when it is given by name (and is ignored for the others, as the study tables'
    ``harmonics`` parameter is)."""
    if isinstance(method, str) and method == "harmonics" and harmonics is not None:
        return resolve_method(method, harmonics=harmonics)
    return resolve_method(method)


def _distinct_rounds(index):
    """Positions of ``index`` in rounds within which no value repeats: the first occurrence
    of each value, then the second, ... (in the order given)."""
    index = np.asarray(index)
    order = np.argsort(index, kind="stable")
    sorted_index = index[order]
    starts = np.r_[0, np.flatnonzero(np.diff(sorted_index)) + 1]
    occurrence = np.empty(index.size, dtype=np.int64)
    occurrence[order] = np.arange(index.size) - np.repeat(starts, np.diff(np.r_[starts,
                                                                                index.size]))
    return [np.flatnonzero(occurrence == k) for k in range(int(occurrence.max(initial=-1)) + 1)]


def maximize(func: Callable[[np.ndarray], np.ndarray], lo, hi, *, grid: int = 9,
             xtol: float = XTOL):
    """Maximize ``func`` on ``[lo, hi]`` elementwise (:func:`search_extremum` without the
    point index: ``func(x)`` maps an array of the broadcast shape of ``lo, hi`` and of
    ``func``'s own output, found from one evaluation at the midpoint, to values).

    Returns
    -------
    x, value : numpy.ndarray
        The maximizer and the maximum.
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    shape = np.broadcast_shapes(lo.shape, hi.shape, np.shape(func(0.5 * (lo + hi))))
    lo, hi = np.broadcast_to(lo, shape), np.broadcast_to(hi, shape)

    def magnitude(x, index):
        # func takes one abscissa per point: one call per repetition of a point in index
        # (a vectorized scan passes each point once per node)
        out = np.empty(len(index))
        for rows in _distinct_rounds(index):
            full = np.full(lo.size, np.nan)
            full[index[rows]] = x[rows]
            out[rows] = np.asarray(func(full.reshape(shape)), dtype=float).reshape(-1)[
                index[rows]]
        return out

    found = search_extremum(magnitude, lo, hi, grid=grid, xtol=xtol, signed=True)
    return found.x.reshape(shape), found.magnitude.reshape(shape)


def _scan_grid(lo, hi, grid: int):
    """``grid`` equally spaced abscissae over each ``[lo, hi]`` (trailing axis)."""
    return lo[..., None] + (hi - lo)[..., None] * np.linspace(0.0, 1.0, grid)


def _scan_values(func, abscissae):
    """``func(x, index)`` at every node of the scan (``abscissae``: points x nodes), in one
    vectorized call: the value of a point depends on that point alone (each solver's
    contract), so one call of ``points x nodes`` gives what ``nodes`` calls would, bit for
    bit, at a fraction of the calls."""
    count, nodes = abscissae.shape
    values = np.asarray(func(abscissae.ravel(), np.repeat(np.arange(count), nodes)),
                        dtype=float)
    if values.shape != (count * nodes,):  # a constant
        values = np.broadcast_to(values, (count * nodes,)).copy()
    return values.reshape(count, nodes)


def _best(values):
    """Index of the largest value on the trailing axis; a non-finite value counts as none."""
    return np.argmax(np.where(np.isfinite(values), values, -np.inf), axis=-1)


def _refine_maximum(func, abscissae, values, best, limits, xtol):
    """Refine the scan's best points to the maximum of ``func(x, row)`` by scipy:
    :func:`scipy.optimize.elementwise.bracket_minimum` from a best point at an end of its
    scan (growing toward ``limits``, or closing in on a limit), then
    :func:`scipy.optimize.elementwise.find_minimum` (Chandrupatla) to ``xtol`` absolute.

    ``func`` takes the abscissae and the row indices of the scan (1-D) and returns values
    to maximize; NaN counts as a value below every one of the scan.  Returns ``x``, the
    maximum and ``at_limit``: the maximum is a limit itself (the bracket search reached
    it, scipy's status -1, or ``x`` is within ``2 xtol`` of it).
    """
    # lazy: scipy.optimize is half a second of every start of the CLI, most of which
    # search nothing
    from scipy.optimize.elementwise import bracket_minimum, find_minimum

    rows, grid = abscissae.shape
    index = np.arange(rows)
    step = abscissae[:, 1] - abscissae[:, 0]
    x_best, f_best = abscissae[index, best], values[index, best]
    floor = np.nanmin(np.where(np.isfinite(values), values, np.nan), axis=-1)

    def sanitized(found, row):
        return -np.where(np.isfinite(found), found, floor[row] - np.abs(floor[row]) - 1.0)

    def minus(x, row):
        return sanitized(func(x, row), row)

    x, peak = x_best.copy(), f_best.copy()
    at_limit = np.zeros(rows, dtype=bool)
    left, right = best == 0, best == grid - 1
    interior = ~left & ~right
    bracket = [np.empty(rows) for _ in range(3)]
    f_bracket = [np.empty(rows) for _ in range(3)]  # minus at the bracket, known already
    if interior.any():
        i = index[interior]
        for k in range(3):
            bracket[k][i] = abscissae[i, best[i] + k - 1]
            f_bracket[k][i] = sanitized(values[i, best[i] + k - 1], i)
    edge = index[~interior]
    if edge.size:
        lower, upper = limits[0][edge], limits[1][edge]
        sign = np.where(left[edge], 1.0, -1.0)  # from the end into the scan
        end, inner = x_best[edge], x_best[edge] + sign * step[edge]
        # inside the limits strictly, so that the search can close in on one
        outer = np.where((end > lower) & (end < upper), end, end + sign * step[edge] / 4)
        middle = end + sign * step[edge] / 2
        low, high = np.where(sign > 0, outer, inner), np.where(sign > 0, inner, outer)
        found = bracket_minimum(minus, middle, xl0=low, xr0=high, xmin=lower, xmax=upper,
                                factor=_BRACKET_FACTOR, args=(edge,),
                                maxiter=_BRACKET_ITERATIONS)
        valid = found.status == 0
        for k in range(3):
            bracket[k][edge] = found.bracket[k]
            f_bracket[k][edge] = found.f_bracket[k]
        seen = -np.stack(found.f_bracket)
        closest = np.argmax(seen, axis=0)  # the best point the search saw
        x[edge] = np.stack(found.bracket)[closest, np.arange(edge.size)]
        peak[edge] = seen[closest, np.arange(edge.size)]
        at_limit[edge] = ~valid
        interior[edge[valid]] = True
    refine = index[interior]
    if refine.size:
        start = tuple(b[refine] for b in bracket)
        result = find_minimum(_known_start(minus, start, tuple(f[refine] for f in f_bracket)),
                              start, args=(refine,), tolerances=dict(xatol=xtol, xrtol=0.0))
        # an invalid bracket (a plateau of equal values) keeps the scan's point
        good = result.status != -1
        x[refine[good]], peak[refine[good]] = result.x[good], -result.f_x[good]
    # a maximum within the tolerance of a limit is on it (closing in on a limit, the bracket
    # search may stop on a "bracket" of rounding noise next to it)
    near_lower, near_upper = (np.abs(x - limit) <= 2 * xtol for limit in limits)
    at_limit |= near_lower | near_upper
    x = np.where(at_limit, np.where(np.abs(x - limits[0]) <= np.abs(x - limits[1]),
                                    limits[0], limits[1]), x)
    return x, peak, at_limit


def _known_start(func, abscissae, values):
    """``func`` that answers its first calls at the bracket ``abscissae`` (in order, as
    :func:`scipy.optimize.elementwise.find_minimum` makes them) from ``values`` known
    already (the scan's or the bracket search's): three evaluations fewer per search, the
    most costly part of a nested search.  Any other call is evaluated."""
    pending = list(zip(abscissae, values))

    def answered(x, *args):
        if pending:
            known_x, known_value = pending.pop(0)
            if np.shape(x) == known_x.shape and np.array_equal(x, known_x):
                return known_value.copy()
        return func(x, *args)

    return answered


@dataclasses.dataclass(frozen=True)
class Extremum:
    """Result of :func:`search_extremum`: the abscissa of the largest ``|f|``, its value
    ``|f|`` there, and a :class:`~twosphere_cli.solvers.Status` per point."""

    x: np.ndarray
    magnitude: np.ndarray
    status: np.ndarray


def search_extremum(magnitude: Callable[[np.ndarray, np.ndarray], np.ndarray], lo, hi, *,
                    grid: int = 9, xtol: float = XTOL, limits=None,
                    signed: bool = False) -> Extremum:
    """Maximize a non-negative ``magnitude(x, index)`` (e.g. ``|V|``) over ``x``, per point.

    A scan of ``grid`` abscissae over ``[lo, hi]`` finds the best one (and guards against a
    second, lower maximum); where it is an end of the scan, scipy's bracket search
    (:func:`scipy.optimize.elementwise.bracket_minimum`) carries on toward ``limits``; then
    :func:`scipy.optimize.elementwise.find_minimum` refines to ``xtol``.

    Parameters
    ----------
    magnitude : callable
        ``magnitude(x, index) -> values`` for the flat point indices ``index`` (1-D) at
        abscissae ``x`` (same length); NaN counts as no value.  Values at or below rounding
        should be passed as 0 (then a point whose every value is 0 has no extremum).
    lo, hi : array_like
        The scan ranges (broadcast together).
    grid : int
    xtol : float
        Absolute tolerance of ``x``.
    limits : (array_like, array_like), optional
        How far beyond the scan the extremum is followed (default: not beyond it).
    signed : bool
        ``magnitude`` may be negative (a plain maximum; no ``NO_EXTREMUM`` test).

    Returns
    -------
    Extremum
        ``x`` and ``magnitude`` (NaN and 0 where there is none), ``status``: ``AT_EDGE``
        where the extremum is a limit (the bracket search reached it), ``NO_EXTREMUM`` where
        every value was 0, ``NON_FINITE_OUTPUT`` where none was finite.
    """
    lo, hi = (np.ravel(v).astype(float) for v in np.broadcast_arrays(
        np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)))
    shape = np.broadcast(np.asarray(lo), np.asarray(hi)).shape
    count = lo.size
    if limits is None:
        lower, upper = lo, hi
    else:
        lower, upper = (np.broadcast_to(np.asarray(v, dtype=float), (count,))
                        for v in limits)
    everyone = np.arange(count)
    abscissae = _scan_grid(lo, hi, grid)
    values = _scan_values(magnitude, abscissae)
    finite = np.isfinite(values)
    largest = np.max(np.where(finite, values, -np.inf), axis=-1)
    none_finite = ~finite.any(axis=-1)
    flat_zero = ~none_finite & (largest <= 0) & (not signed)
    status = np.zeros(count, dtype=np.int64)
    status[none_finite] |= int(Status.NON_FINITE_OUTPUT)
    status[flat_zero] = int(Status.NO_EXTREMUM)
    solvable = np.flatnonzero(~none_finite & ~flat_zero)
    x = np.full(count, np.nan)
    peak = np.where(flat_zero, 0.0, np.nan)
    if solvable.size:
        def refine(points, rows):
            return magnitude(points, solvable[rows])

        x[solvable], peak[solvable], at_limit = _refine_maximum(
            refine, abscissae[solvable], values[solvable], _best(values[solvable]),
            (lower[solvable], upper[solvable]), xtol)
        status[solvable[at_limit]] |= int(Status.AT_EDGE)
    return Extremum(x=x.reshape(shape), magnitude=peak.reshape(shape),
                    status=status.reshape(shape))


#: :func:`newton_maximum`: the first stencil's step (about the distance of the exact
#: optimum from the first-harmonic one, < 1 % on the paper's optimizations), the smallest
#: step (where the central differences' truncation, ~ step^2, and the solver's rounding,
#: ~ rtol/step, are both ~1e-7 at rtol 1e-10), the largest Newton step trusted, the
#: iterations at most; a point is done when its step is within ``NEWTON_SETTLED xtol``, or
#: ``NEWTON_FLOOR`` (below it a step is the differences' rounding: the maximum is then
#: located to their truncation error, 3e-8 to 1e-7 relative in ``R_x`` at the smallest step,
#: where a search to ``xtol = 1e-9`` of the same values gets 1e-8).
NEWTON_FIRST_STEP = 3e-3
NEWTON_SMALLEST_STEP = 1e-3
NEWTON_TRUST = 0.05
NEWTON_ITERATIONS = 6
NEWTON_SETTLED = 0.1
NEWTON_FLOOR = 1e-8

#: Stencils of :func:`newton_maximum` in steps per coordinate: the centre, the neighbours of
#: the central differences, and in 2-D one corner for the mixed derivative.
_STENCILS = {1: np.array([(0,), (1,), (-1,)], dtype=float),
             2: np.array([(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1)], dtype=float)}


@dataclasses.dataclass(frozen=True)
class NewtonMaximum:
    """Result of :func:`newton_maximum`: per point, the last centre ``x`` (the maximum where
    ``converged``), the payload ``V`` and ``status`` solved there."""

    x: np.ndarray
    V: np.ndarray
    status: np.ndarray
    converged: np.ndarray


def newton_maximum(value, centre, *, xtol: float, bounds=None, step=None) -> NewtonMaximum:
    """Maximize ``f`` from ``centre`` (points x 1 or 2 coordinates) by Newton's method on
    central differences, all points together.

    Each iteration evaluates a stencil per point (:data:`_STENCILS`): the gradient and the
    Hessian's diagonal by central differences, in 2-D the mixed derivative from one corner;
    the step ``-H^-1 g`` follows, and the stencil shrinks with it (to
    :data:`NEWTON_SMALLEST_STEP`).  A point is done when its step is within ``max(
    NEWTON_SETTLED xtol, NEWTON_FLOOR)`` in every coordinate: its maximum is the centre, a
    point evaluated (its payload is the solver's there).  A point is given up (``converged``
    False) where a value is not finite or carries a status, a stencil point leaves
    ``bounds`` (open; ``(lower, upper)`` broadcast to ``centre``'s shape, ``None``: none;
    such points are not evaluated), the Hessian is not that of a maximum, the step exceeds
    :data:`NEWTON_TRUST`, or after :data:`NEWTON_ITERATIONS`.  From within ~1 % quadratic
    convergence takes 3-4 iterations.

    ``value(points, rows) -> (f, V, status)`` for ``points`` (m x n) of the points ``rows``
    (m); ``step()`` is called after each iteration.
    """
    centre = np.array(centre, dtype=float)
    count, dimension = centre.shape
    stencil = _STENCILS[dimension]
    settled = max(NEWTON_SETTLED * xtol, NEWTON_FLOOR)
    lower, upper = (np.broadcast_to(np.asarray(b, dtype=float), centre.shape)
                    for b in ((-np.inf, np.inf) if bounds is None else bounds))
    out = NewtonMaximum(x=centre, V=np.full(count, np.nan),
                        status=np.zeros(count, dtype=np.int64),
                        converged=np.zeros(count, dtype=bool))
    steps = np.full((count, dimension), NEWTON_FIRST_STEP)
    active = np.arange(count)
    for _ in range(NEWTON_ITERATIONS):
        if not active.size:
            break
        h = steps[active]
        points = centre[active, None, :] + stencil[None, :, :] * h[:, None, :]
        rows = np.repeat(active, len(stencil))
        points = points.reshape(-1, dimension)
        inside = ((points > lower[rows]) & (points < upper[rows])).all(axis=1)
        f, V = np.full(rows.size, np.nan), np.full(rows.size, np.nan)
        status = np.zeros(rows.size, dtype=np.int64)
        if inside.any():
            f[inside], V[inside], status[inside] = value(points[inside], rows[inside])
        if step is not None:
            step()
        f = f.reshape(-1, len(stencil))
        trusted = np.isfinite(f).all(axis=1) & (status.reshape(f.shape) == 0).all(axis=1)
        ups, downs = f[:, 1:2 * dimension:2], f[:, 2:2 * dimension + 1:2]
        gradient = (ups - downs) / (2 * h)
        diagonal = (ups - 2 * f[:, :1] + downs) / h ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            if dimension == 1:
                maximum = diagonal[:, 0] < 0
                move = -gradient / diagonal
            else:
                mixed = (f[:, 5] - f[:, 1] - f[:, 3] + f[:, 0]) / (h[:, 0] * h[:, 1])
                determinant = diagonal[:, 0] * diagonal[:, 1] - mixed ** 2
                maximum = (diagonal[:, 0] < 0) & (determinant > 0)
                move = -np.column_stack([
                    diagonal[:, 1] * gradient[:, 0] - mixed * gradient[:, 1],
                    diagonal[:, 0] * gradient[:, 1] - mixed * gradient[:, 0],
                ]) / determinant[:, None]
        length = np.abs(move)
        ok = (trusted & maximum & np.isfinite(move).all(axis=1)
              & (length.max(axis=1) <= NEWTON_TRUST))
        done = ok & (length <= settled).all(axis=1)
        finished, first = active[done], len(stencil) * np.flatnonzero(done)
        out.V[finished], out.status[finished] = V[first], status[first]
        out.converged[finished] = True
        going = ok & ~done
        moving = active[going]
        centre[moving] += move[going]
        steps[moving] = np.clip(2 * length[going], NEWTON_SMALLEST_STEP, steps[moving])
        active = moving
    return out


@dataclasses.dataclass(frozen=True)
class RMaximum:
    """Extremum of ``V`` over the scale number: ``R_x`` and ``V_x = V(R_x)`` (Eq. 4.6).

    ``V_x`` is signed (negative for a backward swimmer); ``status`` says whether the
    extremum is interior, on the edge of the search range or absent (and the solver's flags
    at ``R_x``).
    """

    R_x: np.ndarray
    V_x: np.ndarray
    status: np.ndarray


def _closed_form_peak(scaling) -> RMaximum:
    """``R_x = sqrt(B/C)``, ``V_x = A R_x/(2B)`` (Eq. 4.6), with their statuses."""
    A = np.asarray(scaling.A)
    status = np.zeros(A.shape, dtype=np.int64)
    R_x, V_x = np.asarray(scaling.R_x, dtype=float), np.asarray(scaling.V_x, dtype=float)
    vanishing = A == 0
    no_maximum = (np.asarray(scaling.C) <= 0) & ~vanishing
    status[no_maximum] |= int(Status.NO_MAXIMUM)
    status[vanishing] |= int(Status.NO_EXTREMUM)
    R_x = np.where(vanishing, np.nan, R_x)
    V_x = np.where(vanishing, 0.0, V_x)
    return RMaximum(R_x=R_x, V_x=V_x + 0.0, status=flag_non_finite(status, R_x, V_x))


class _Solvers:
    """A (model, method) pair per parameter point, so that one vectorized search serves
    several models and methods at once: :meth:`solve` calls :func:`solve` once per pair
    among the points asked for (the searches' cost is then that of the points, not of a
    Python loop over pairs).

    Parameters
    ----------
    groups : dict
        Flat, equal-length arrays ``xi, delta, eps, sigma_a, sigma_b`` (no ``R``).
    pairs : sequence of (Model, Method)
    which : numpy.ndarray of int
        Per point, its pair (index into ``pairs``).
    """

    def __init__(self, groups, pairs, which):
        self.groups = groups
        self.pairs = tuple(pairs)
        self.which = np.asarray(which)
        self.size = self.which.size

    @property
    def paper(self) -> bool:
        """Every model is one of the paper's (the scaling form of Eq. 4.5 exists)."""
        return all(model.paper_model for model, _ in self.pairs)

    def _blocks(self, index):
        """``(pair, positions)``: the positions within ``index`` of each pair's points."""
        if len(self.pairs) == 1:
            yield self.pairs[0], slice(None)
            return
        kinds = self.which[index]
        for k, pair in enumerate(self.pairs):
            rows = np.flatnonzero(kinds == k)
            if rows.size:
                yield pair, rows

    def solve(self, R, index, *, first_harmonic=False):
        """``V``, ``status``, ``error_estimate`` of the points ``index`` at ``R`` (or their
        :class:`~twosphere_cli.solvers.ScalingForm` with ``first_harmonic``, paper models
        only)."""
        index = np.asarray(index)
        R = np.broadcast_to(np.asarray(R, dtype=float), index.shape)
        count = index.size
        out = (dict(A=np.empty(count), B=np.empty(count), C=np.empty(count),
                    root_C=np.empty(count)) if first_harmonic else
               dict(V=np.empty(count), status=np.empty(count, dtype=np.int64),
                    error_estimate=np.empty(count)))
        for (model, method), rows in self._blocks(index):
            points = index[rows]
            swimmer = Swimmer.from_groups(R=R[rows], **{k: v[points]
                                                        for k, v in self.groups.items()})
            if first_harmonic:
                found = solve(swimmer, model, "first-harmonic").scaling
                for name in out:
                    out[name][rows] = getattr(found, name)
            else:
                found = solve(swimmer, model, method)
                for name in out:
                    out[name][rows] = getattr(found, name)
        if first_harmonic:
            return ScalingForm(**out)
        return out["V"] + 0.0, out["status"], out["error_estimate"]

    def subset(self, rows):
        """The same pairs for the points ``rows`` only."""
        return _Solvers({k: v[rows] for k, v in self.groups.items()}, self.pairs,
                        self.which[rows])


class _BestSeen:
    """Per point, the abscissa of the largest value a search evaluated, and what came with
    it (``payload``): the value at the optimum a search returns is then taken, not solved
    for again (the searches of scipy end on a point they evaluated, unless it is moved to
    a limit)."""

    def __init__(self, count: int):
        self.x = np.full(count, np.nan)
        self.value = np.full(count, -np.inf)
        self.payload: dict[str, np.ndarray] = {}

    def record(self, x, rows, value, **payload):
        """Keep ``x`` and ``payload`` of ``rows`` where ``value`` is the largest so far
        (NaN never is).  A row given more than once (a vectorized scan: once per node)
        counts with its largest value, the first of equal ones, as if given one at a time."""
        rows, value = np.asarray(rows), np.asarray(value, dtype=float)
        x = np.broadcast_to(x, rows.shape)
        payload = {k: np.broadcast_to(np.asarray(v), rows.shape) for k, v in payload.items()}
        if np.unique(rows).size < rows.size:
            key = np.where(np.isnan(value), -np.inf, value)
            position = np.arange(rows.size)
            order = np.lexsort((-position, key, rows))  # per row: largest, then first, last
            last = order[np.r_[rows[order][1:] != rows[order][:-1], True]]
            rows, value, x = rows[last], value[last], x[last]
            payload = {k: v[last] for k, v in payload.items()}
        better = value > self.value[rows]
        chosen = rows[better]
        self.x[chosen] = x[better]
        self.value[chosen] = value[better]
        for name, values in payload.items():
            if name not in self.payload:
                self.payload[name] = np.zeros(self.x.size, dtype=values.dtype)
            self.payload[name][chosen] = values[better]

    def lookup(self, x, rows):
        """Positions (within ``rows``) where ``x`` is the recorded abscissa, and the others."""
        seen = self.x[rows] == x
        return np.flatnonzero(seen), np.flatnonzero(~seen)


def _flat_groups(**groups):
    """The groups broadcast together and flattened, and their shape."""
    shape = np.broadcast(*(np.asarray(v, dtype=float) for v in groups.values())).shape
    return {k: np.broadcast_to(np.asarray(v, dtype=float), shape).ravel()
            for k, v in groups.items()}, shape


def maximize_over_R(*, xi, delta, eps, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
                    method="first-harmonic", harmonics=None, xtol=XTOL, bracket=20.0,
                    grid=9, R_bounds=(1e-12, 1e12)) -> RMaximum:
    """``R_x`` and ``V_x``, the extremum of the speed ``|V|`` over ``R`` (Eq. 4.6, Sec. VII).

    For ``first-harmonic`` of a paper model this is the closed form ``R_x = sqrt(B/C)``,
    ``V_x = A R_x/(2B)``.  For a numerical method of a paper model, Newton's method in
    ``log R`` from ``R_0 = R_x^(1)`` (:func:`newton_maximum`; it locates ``R_x`` to its
    differences' error, about 1e-7 relative, whatever smaller ``xtol`` is asked: the
    exact solver's rounding limits any search there too).  Otherwise, and for the points
    Newton gives up, a search in ``log R`` (:func:`search_extremum`): a scan of ``grid``
    points over ``[R_0/bracket, bracket R_0]`` (``R_0 = 1`` without the closed form),
    followed by scipy's bracket search up to ``R_bounds`` where the best point is an end
    of the scan, then refined to ``xtol`` in ``log R`` (relative in ``R``) by scipy's
    ``find_minimum``.

    The extremum is taken over the branch of ``V(R)`` that has the sign of ``V`` at
    ``R_0/bracket``, the low end of the first scan: for the paper's models, whose ``V``
    never changes sign over ``R``, the extremum of ``|V|`` over all ``R``; for a model
    that reverses (``oseen-dipole-streaming``) its peak before the reversal, the ``R_x``
    a user means.  Beyond the reversal the backward ``|V|`` of that model grows to the end
    of any range (to the thin-layer limit of its streaming table) and has no peak;
    :func:`reversal_over_R` gives where the branch ends.

    Parameters
    ----------
    xi, delta, eps, sigma_a, sigma_b : array_like
        The swimmer (broadcast together).
    model : str or Model
    method : str or Method
    harmonics : int, optional
        Order of the ``harmonics`` method given by name.
    xtol, bracket, grid
        The search (above); without ``R_bounds`` the Newton steps stay within the scan's
        range too.
    R_bounds : (float, float) or None
        How far the search may follow the peak beyond its scan; ``None``: not beyond it.

    Returns
    -------
    RMaximum
        ``V_x`` signed; ``R_x`` NaN and ``V_x = 0`` where ``V`` vanishes identically
        (``NO_EXTREMUM``); ``AT_EDGE`` where the extremum is at an end of ``R_bounds``.
    """
    model = get_model(model)
    solver = method_for(method, harmonics)
    # validates the groups (a user's error is reported here, not inside the search)
    unit = Swimmer.from_groups(R=1.0, xi=xi, delta=delta, eps=eps, sigma_a=sigma_a,
                               sigma_b=sigma_b)
    flat, shape = _flat_groups(xi=xi, delta=delta, eps=eps, sigma_a=sigma_a,
                               sigma_b=sigma_b)
    solvers = _Solvers(flat, [(model, solver)], np.zeros(unit.a.size, dtype=int))
    found = _maximize_over_R(solvers, np.arange(unit.a.size), xtol=xtol, bracket=bracket,
                             grid=grid, R_bounds=R_bounds)
    return RMaximum(R_x=found.R_x.reshape(shape), V_x=found.V_x.reshape(shape),
                    status=found.status.reshape(shape))


def _maximize_over_R(solvers: _Solvers, index, *, xtol=XTOL, bracket=20.0, grid=9,
                     R_bounds=(1e-12, 1e12)) -> RMaximum:
    """:func:`maximize_over_R` of the points ``index`` of ``solvers`` (flat results).

    The closed form where every pair is the first harmonic of a paper model; where every
    model is a paper model, :func:`newton_maximum` in ``log R`` from ``R_x^(1)``, and the
    search (with ``R_0 = R_x^(1)``) for the points it gives up; the search from ``R_0 = 1``
    and on the branch of ``V`` at the scan's low end where none is.
    """
    index = np.asarray(index)
    count = index.size
    first = solvers.solve(1.0, index, first_harmonic=True) if solvers.paper else None
    if first is not None and all(m.name == "first-harmonic" for _, m in solvers.pairs):
        return _closed_form_peak(first)
    if first is not None:
        guess = np.log(np.where(np.isfinite(first.R_x), first.R_x, 1.0))
    else:
        guess = np.zeros(count)
    width = np.log(bracket)
    # The branch searched: the sign of V at the low end of the scan, for a model that may
    # reverse (0: any sign; the paper's models never reverse, and V at a rounding floor
    # has no sign)
    branch = np.zeros(count)
    if first is None:
        V, status, _ = solvers.solve(np.exp(guess - width), index)
        branch = np.where(status & int(Status.ROUNDING_FLOOR), 0.0, np.sign(V))

    R_x, V_x = np.full(count, np.nan), np.full(count, np.nan)
    status = np.zeros(count, dtype=np.int64)
    todo = np.arange(count)
    if first is not None:  # Newton from R_x^(1); the search takes the points it gives up
        started = np.flatnonzero(np.isfinite(first.R_x) & (np.asarray(first.C) > 0))
        sign = np.sign(np.asarray(first.A)[started])
        # as the search: within R_bounds, or within its scan without them
        bounds = ((guess[started, None] - width, guess[started, None] + width)
                  if R_bounds is None else tuple(np.log(R_bounds)))

        def signed_speed(points, rows):
            V, status, _ = solvers.solve(np.exp(points[:, 0]), index[started[rows]])
            return sign[rows] * V, V, status

        newton = newton_maximum(signed_speed, guess[started, None], xtol=xtol, bounds=bounds)
        done = started[newton.converged]
        R_x[done] = np.exp(newton.x[newton.converged, 0])
        V_x[done], status[done] = newton.V[newton.converged], newton.status[newton.converged]
        todo = np.setdiff1d(todo, done)
    if todo.size:
        R_x[todo], V_x[todo], status[todo] = _searched_peak(
            solvers, index[todo], guess[todo], branch[todo], xtol=xtol, width=width,
            grid=grid, R_bounds=R_bounds)
    return RMaximum(R_x=R_x, V_x=V_x, status=status)


def _searched_peak(solvers, index, guess, branch, *, xtol, width, grid, R_bounds):
    """The peak over ``R`` of :func:`_maximize_over_R` by :func:`search_extremum` over
    ``log R`` within ``guess +- width`` (followed to ``R_bounds``), on the ``branch`` of
    ``V`` (its sign; 0 any): flat ``R_x, V_x, status``."""
    best = _BestSeen(index.size)

    def speed(log_R, rows):
        V, status, _ = solvers.solve(np.exp(log_R), index[rows])
        on_branch = (branch[rows] == 0) | (np.sign(V) == branch[rows])
        magnitude = np.where((status & int(Status.ROUNDING_FLOOR)) | ~on_branch, 0.0,
                             np.abs(V))
        best.record(log_R, rows, magnitude, V=V, status=status)
        return magnitude

    limits = None if R_bounds is None else tuple(np.log(R_bounds))
    found = search_extremum(speed, guess - width, guess + width, grid=grid, xtol=xtol,
                            limits=limits)
    R_x = np.exp(found.x.ravel())
    status = found.status.ravel().copy()
    V_x = np.where(status & int(Status.NO_EXTREMUM), 0.0, np.nan)
    solvable = np.flatnonzero(np.isfinite(R_x))
    if solvable.size:  # V at R_x, signed, with the solver's own status there
        seen, fresh = best.lookup(found.x.ravel()[solvable], solvable)
        V_x[solvable[seen]] = best.payload["V"][solvable[seen]]
        at_peak = np.zeros(solvable.size, dtype=np.int64)
        at_peak[seen] = best.payload["status"][solvable[seen]]
        if fresh.size:
            V_x[solvable[fresh]], at_peak[fresh], _ = solvers.solve(R_x[solvable[fresh]],
                                                                    index[solvable[fresh]])
        status[solvable] |= at_peak & ~int(Status.NO_INERTIA)
    return R_x, V_x, flag_non_finite(status, R_x, V_x)


#: The range of ``R`` a reversal is searched in (:func:`reversal_over_R`).
REVERSAL_R_RANGE = (0.1, 1e4)


@dataclasses.dataclass(frozen=True)
class Reversal:
    """Result of :func:`search_reversal`: the root ``x``, the abscissa and value of the
    positive peak before it (refined by scipy's ``find_minimum``), and a
    :class:`~twosphere_cli.solvers.Status` per point."""

    x: np.ndarray
    peak_x: np.ndarray
    peak: np.ndarray
    status: np.ndarray


def search_reversal(value: Callable[[np.ndarray, np.ndarray], np.ndarray], lo, hi, *,
                    grid: int = 41, xtol: float = 1e-10, peak_xtol: float = XTOL) -> Reversal:
    """The first change of sign from + to - of ``value(x, index)`` beyond its positive peak.

    A scan of ``grid`` abscissae over ``[lo, hi]`` finds the largest (positive) value and
    the first negative one after it; the root between that one and the last finite value
    before it is refined by :func:`scipy.optimize.elementwise.find_root` (Chandrupatla's
    method) to ``xtol``, the peak by :func:`_refine_maximum` within the scan range.  A
    point whose root search meets a non-finite value is given up (``x`` NaN,
    ``NON_FINITE_OUTPUT``), never taken for a root.

    Parameters
    ----------
    value : callable
        ``value(x, index) -> values`` for the flat point indices ``index`` (1-D) at
        abscissae ``x`` (same length); NaN counts as no value.
    lo, hi : array_like
        The ranges (broadcast together).
    grid : int
    xtol, peak_xtol : float
        Absolute tolerances of the root and of the peak (in ``x``).

    Returns
    -------
    Reversal
        ``x`` NaN with ``NO_REVERSAL`` where no value is positive or none after the peak
        is negative (a reversal further out, or none); ``NON_FINITE_OUTPUT`` where no value
        was finite, or where the root search met a non-finite value.
    """
    from scipy.optimize.elementwise import find_root  # lazy, as in _refine_maximum

    lo, hi = (np.ravel(v).astype(float) for v in np.broadcast_arrays(
        np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)))
    shape = np.broadcast(np.asarray(lo), np.asarray(hi)).shape
    count = lo.size
    everyone = np.arange(count)
    abscissae = _scan_grid(lo, hi, grid)
    values = _scan_values(value, abscissae)
    finite = np.isfinite(values)
    top = _best(values)
    index = np.arange(grid)
    after = (index > top[:, None]) & finite & (values < 0)
    peak_value = np.where(finite, values, -np.inf)[everyone, top]
    found = after.any(axis=-1) & (peak_value > 0)
    status = np.zeros(count, dtype=np.int64)
    status[~finite.any(axis=-1)] |= int(Status.NON_FINITE_OUTPUT)
    status[~found & finite.any(axis=-1)] |= int(Status.NO_REVERSAL)
    first = np.argmax(after, axis=-1)
    # the left end: the last finite value before the first negative (the peak at worst)
    before_first = finite & (index >= top[:, None]) & (index < first[:, None])
    last = grid - 1 - np.argmax(before_first[:, ::-1], axis=-1)
    rows = np.flatnonzero(found)
    x = np.full(count, np.nan)
    if rows.size:
        root = find_root(lambda points, k: value(points, rows[k]),
                         (abscissae[rows, last[rows]], abscissae[rows, first[rows]]),
                         args=(np.arange(rows.size),), tolerances=dict(xatol=xtol, xrtol=0.0))
        x[rows] = np.where(root.status == -3, np.nan, root.x)  # -3: met a non-finite value
    # the peak itself, refined (a node of the scan is not the peak: 13.34 for 11.82)
    peak_x = abscissae[everyone, top]
    peak = values[everyone, top]
    positive = np.flatnonzero(np.isfinite(peak) & (peak > 0))
    if positive.size:
        peak_x[positive], peak[positive], _ = _refine_maximum(
            lambda points, k: value(points, positive[k]), abscissae[positive],
            values[positive], top[positive], (lo[positive], hi[positive]), peak_xtol)
    return Reversal(x=x.reshape(shape), peak_x=peak_x.reshape(shape), peak=peak.reshape(shape),
                    status=flag_non_finite(status, x).reshape(shape))


@dataclasses.dataclass(frozen=True)
class RReversal:
    """Where ``V(R)`` reverses beyond its positive peak: ``R_rev`` (``V(R_rev) = 0``), and
    the peak ``R_peak``, ``V_peak`` before it (searched, not a node of the scan), with a
    status per point."""

    R_rev: np.ndarray
    R_peak: np.ndarray
    V_peak: np.ndarray
    status: np.ndarray


def reversal_over_R(*, xi, delta, eps, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
                    method="first-harmonic", harmonics=None, R_range=REVERSAL_R_RANGE,
                    grid=41, velocity=None) -> RReversal:
    """``R_rev``: the first ``R`` beyond the positive peak of ``V(R)`` where ``V = 0`` and
    turns negative (the swimmer reverses its direction), per point.

    A scan of ``grid`` values of ``log R`` over ``R_range`` and scipy's root search
    (:func:`search_reversal`).

    Parameters
    ----------
    xi, delta, eps, sigma_a, sigma_b, model, method, harmonics
        As :func:`maximize_over_R`.
    R_range : (float, float)
    velocity : callable, optional
        ``velocity(R, **groups) -> V`` instead of ``solve`` (e.g. a small-amplitude
        ``v2``; ``eps`` is then ignored).

    Returns
    -------
    RReversal
        ``R_rev`` NaN and ``NO_REVERSAL`` where there is none in the range (the paper's
        models never reverse).  ``status`` also carries the solver's flags at ``R_rev``
        (not given ``velocity``), except ``NO_INERTIA`` and those that ``V = 0`` sets there
        by construction: ``ROUNDING_FLOOR``, and ``NOT_CONVERGED``, which is set instead
        where the error estimate exceeds ``rtol |V_peak|``.
    """
    model = get_model(model)
    solver = method_for(method, harmonics)
    base = dict(xi=xi, delta=delta, eps=eps, sigma_a=sigma_a, sigma_b=sigma_b)
    shape = np.broadcast(*(np.asarray(v, dtype=float) for v in base.values())).shape
    flat = {k: np.broadcast_to(np.asarray(v, dtype=float), shape).ravel()
            for k, v in base.items()}

    def value(log_R, index):
        groups = {k: v[index] for k, v in flat.items()}
        if velocity is not None:
            groups.pop("eps")
            return velocity(np.exp(log_R), **groups)
        return solve(Swimmer.from_groups(R=np.exp(log_R), **groups), model, solver).V

    size = int(np.prod(shape))
    low, high = (np.full(size, np.log(v)) for v in R_range)
    found = search_reversal(value, low, high, grid=grid)
    R_rev, status = np.exp(found.x), found.status.copy()
    solvable = np.flatnonzero(np.isfinite(R_rev))
    if velocity is None and solvable.size:  # the solver's own status at R_rev
        at_root = solve(Swimmer.from_groups(R=R_rev[solvable],
                                            **{k: v[solvable] for k, v in flat.items()}),
                        model, solver)
        # V = 0 there by construction: below any rounding floor and than rtol |V|; the
        # error is judged against the scale of V instead, its positive peak (the error of
        # log R_rev is about error / |dV/dlog R|, of the order of error / V_peak)
        status[solvable] |= at_root.status & ~int(Status.NO_INERTIA | Status.ROUNDING_FLOOR
                                                  | Status.NOT_CONVERGED)
        rtol = getattr(solver, "rtol", None)
        if rtol is not None:
            loose = at_root.error_estimate > rtol * np.abs(found.peak[solvable])
            status[solvable[loose]] |= int(Status.NOT_CONVERGED)
    return RReversal(R_rev=R_rev.reshape(shape), R_peak=np.exp(found.peak_x).reshape(shape),
                     V_peak=found.peak.reshape(shape), status=status.reshape(shape))


def stroke_amplitude(delta, xi, stroke="d-2a", eps=None):
    """Stroke amplitude ``eps`` for a stroke rule of Sec. VII.

    ``"d-2a"``: ``eps = delta - 2`` (the paper's ``f = d - 2a``, Figs. 8-12; the caption of
    Fig. 8 says otherwise, docs/errata.md entry ``fig8-stroke``); ``"d-a-b"``:
    ``eps = delta - 1 - xi`` (touching at closest approach).  A given ``eps`` overrides the
    rule.
    """
    if eps is not None:
        return np.broadcast_to(np.asarray(eps, dtype=float), np.broadcast(delta, xi).shape)
    if stroke == "d-2a":
        return np.asarray(delta, dtype=float) - 2.0 + 0 * np.asarray(xi)
    if stroke == "d-a-b":
        return np.asarray(delta, dtype=float) - 1.0 - np.asarray(xi)
    raise ParameterError(f"stroke = {stroke!r} is not known; allowed: {', '.join(STROKES)}")


def radius_ratio_bounds(delta, stroke="d-2a", eps=None, smallest=1e-3):
    """Range of ``xi`` without overlap for the stroke rule: ``xi <= delta - 1 - eps``."""
    delta = np.asarray(delta, dtype=float)
    if eps is not None:
        upper = delta - 1.0 - np.asarray(eps, dtype=float)
    elif stroke == "d-2a":
        upper = np.ones_like(delta)  # eps = delta - 2 touches at xi = 1
    else:
        upper = delta - 1.0 - 1e-9 * delta
    stroke_amplitude(delta, upper, stroke, eps)  # validates the rule's name
    if np.any(upper <= smallest):
        raise ParameterError(f"no radius ratio avoids overlap: need delta - 1 - eps > {smallest}")
    return np.full_like(upper, smallest), upper


@dataclasses.dataclass(frozen=True)
class RadiusRatioOptimum:
    """Optimum over the radius ratio and scale number at given ``delta`` (Sec. VII).

    ``xi_x`` maximizes the speed ``|V_x(xi)|``; ``R_xx`` and ``V_xx`` (signed) are ``R_x``
    and ``V_x`` there, ``eps`` the stroke amplitude used, and ``status`` the optimizer's
    (``AT_EDGE`` where ``xi_x`` is an end of the allowed range, ``NO_EXTREMUM`` where ``V``
    vanishes for every ``xi``) and the peak search's flags at ``xi_x``.
    """

    xi_x: np.ndarray
    R_xx: np.ndarray
    V_xx: np.ndarray
    eps: np.ndarray
    status: np.ndarray


def optimize_radius_ratio(delta, *, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
                          method="first-harmonic", stroke="d-2a", eps=None, harmonics=None,
                          grid=24, xtol=XTOL, inner_grid=5, inner_xtol=None,
                          warm_start=True) -> RadiusRatioOptimum:
    """The radius ratio ``xi_x(delta)`` maximizing ``|V_x|``, with ``R_xx``, ``V_xx`` (Sec. VII).

    Parameters
    ----------
    delta : array_like
        ``d/a``.
    sigma_a, sigma_b : array_like
        Density ratios.
    model : str or Model
    method : str or Method
        ``"exact"`` optimizes the exact ``V`` (a search over ``R`` at each ``xi``).
    stroke : {"d-2a", "d-a-b"}
        Stroke rule when ``eps`` is not given (:func:`stroke_amplitude`).
    eps : array_like, optional
        Fixed amplitude.
    harmonics : int, optional
        Order of the ``harmonics`` method given by name.
    grid, xtol : int, float
        Scan points over ``xi`` and the tolerance of ``xi_x`` (:func:`search_extremum`).
    inner_grid, inner_xtol : int, float
        The same for the searches over ``log R`` of the numerical methods, which start from
        ``R_x^(1)`` within a factor 3 (the exact optimum lies within a few per cent of it)
        and follow the peak beyond where needed; ``inner_xtol`` defaults to ``xtol``.
    warm_start : bool
        For a numerical method of a paper model, search near the first-harmonic optimum
        (:func:`optimize_radius_ratios`); ``False``: the full scans above.

    Notes
    -----
    The paper's values at ``delta = 3.5`` follow the stroke ``f = d - 2a`` of its text, not
    the caption of Fig. 8 (docs/errata.md, entry ``fig8-stroke``); its ``R_xx(3.5)`` differ
    from the precise optimum by up to 0.8 % (entry ``rxx-3.5``) and its Oseen* ``xi_x(3.5)``
    is the optimum 0.5619 truncated (entry ``xi-star-3.5``).

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Sec. VII and Figs. 8-12.
    """
    return optimize_radius_ratios(delta, sigma_a=sigma_a, sigma_b=sigma_b, models=[model],
                                  method=method, stroke=stroke, eps=eps, harmonics=harmonics,
                                  grid=grid, xtol=xtol, inner_grid=inner_grid,
                                  inner_xtol=inner_xtol, warm_start=warm_start)[0]


#: Warm start of a numerical method's optimum (:func:`optimize_radius_ratios`): the first
#: scan spans ``xi_x^(1) (1 -+ w)`` and ``R_x^(1)(xi) / b .. b R_x^(1)(xi)``.  The exact
#: optimum of the paper's models lies within 0.5 % of ``xi_x^(1)`` and 2 % of ``R_x^(1)``
#: (Figs. 8-12, delta from 2.25 to 10); a peak outside the scan is followed beyond it by
#: scipy's bracket search, as from any scan.
WARM_XI_WIDTH = 0.03
WARM_R_BRACKET = 1.1


#: Steps (evaluations of every point's peak over ``R``, all points together) a search over
#: ``xi`` takes: the scan, the bracket search and scipy's ``find_minimum``, as measured on
#: the paper's optimizations (delta 2.5-10, 1-60 values, three models: 16-18 steps from a
#: full scan to ``xtol = 1e-9``, 6-7 from the warm start's 3-point scan to 1e-6); and the
#: Newton iterations of a warm start (3-4): what :class:`_Steps` expects before it has seen
#: a search end.
EXPECTED_STEPS = {"full": 17, "warm": 7, "newton": 4}


class _Steps:
    """``progress(label, fraction)`` after each step of a search: the fraction of the
    expected steps done (held below 1 while the search goes on beyond them; 1 at
    :meth:`done`).  ``progress`` ``None``: nothing."""

    def __init__(self, progress, label: str, expected: int):
        self.progress, self.label, self.count, self.expected = progress, label, 0, expected

    def step(self) -> None:
        self.count += 1
        if self.progress is not None:
            self.progress(self.label, self.count / max(self.expected, self.count + 1))

    def done(self) -> None:
        if self.progress is not None:
            self.progress(self.label, 1.0)


def optimize_radius_ratios(delta, *, sigma_a=1.0, sigma_b=1.0, models=("oseen-dipole",),
                           method="first-harmonic", stroke="d-2a", eps=None, harmonics=None,
                           grid=24, xtol=XTOL, inner_grid=5, inner_xtol=None,
                           warm_start=True, progress=None) -> list[RadiusRatioOptimum]:
    """:func:`optimize_radius_ratio` for several models in one vectorized search: every
    ``delta`` of every model advances together (one :func:`solve` per model and step).

    With ``warm_start`` a numerical method (``exact``, ``harmonics``) of the paper's models
    first finds the first-harmonic optimum ``xi_x^(1), R_xx^(1)`` (closed form in ``R``,
    cheap), then goes to the numerical one by Newton's method in ``(xi, log R)``
    (:func:`newton_maximum`: about 21 solves an optimum).  The points Newton gives up are
    searched from the same start by scans of only 3 radius ratios
    ``xi_x^(1) (1 -+ WARM_XI_WIDTH)`` (followed beyond by the bracket search up to the
    allowed range, as in :func:`search_extremum`) and, at each ``xi``, 3 scale numbers
    around ``R_x^(1)(xi)`` within ``WARM_R_BRACKET``, refined by scipy's
    ``find_minimum`` (about 70 solves an optimum).  Points whose first-harmonic optimum is
    not an interior maximum (any status) get the full scans (``grid x inner_grid``).
    The warm start assumes that the numerical optimum is the continuation of the
    first-harmonic one (no second, higher maximum far from it): for the paper's models the
    two differ by < 1 %.

    ``progress(label, fraction)``, if given, is called after each step of the search over
    ``xi`` (every point's peak over ``R`` once, all points together: one vectorized search
    has no per-point progress) with the estimated fraction done (:class:`_Steps`); the
    first-harmonic warm start, a few per cent of the cost, is not counted.

    Returns
    -------
    list of RadiusRatioOptimum
        One per model, in the order of ``models``.
    """
    delta = np.asarray(delta, dtype=float)
    lo, hi = radius_ratio_bounds(delta, stroke, eps)
    solver = method_for(method, harmonics)
    models = [get_model(m) for m in models]
    shape = np.shape(lo)
    flat_delta = np.broadcast_to(delta, np.broadcast(delta, lo).shape).ravel()
    size = flat_delta.size
    sigmas = {k: np.broadcast_to(np.asarray(v, dtype=float), flat_delta.shape).ravel()
              for k, v in (("sigma_a", sigma_a), ("sigma_b", sigma_b))}
    flat_eps = None if eps is None else np.broadcast_to(np.asarray(eps, dtype=float),
                                                        flat_delta.shape).ravel()
    # every model's points one after the other: point j of model k is k * size + j
    tiled = {"delta": np.tile(flat_delta, len(models)),
             **{k: np.tile(v, len(models)) for k, v in sigmas.items()}}
    tiled_eps = None if flat_eps is None else np.tile(flat_eps, len(models))
    which = np.repeat(np.arange(len(models)), size)
    bounds = (np.tile(lo.ravel(), len(models)), np.tile(hi.ravel(), len(models)))
    inner = dict(xtol=xtol if inner_xtol is None else inner_xtol, bracket=3.0, grid=inner_grid)

    def solvers_for(method_object):
        def at(xi, index):
            amplitude = stroke_amplitude(tiled["delta"][index], xi, stroke,
                                         None if tiled_eps is None else tiled_eps[index])
            groups = dict(xi=xi, delta=tiled["delta"][index], eps=amplitude,
                          sigma_a=tiled["sigma_a"][index], sigma_b=tiled["sigma_b"][index])
            return _Solvers(groups, [(m, method_object) for m in models], which[index])
        return at

    everyone = np.arange(which.size)
    steps = _Steps(progress, f"optimum xi, {solver.name}", EXPECTED_STEPS["full"])
    if solver.name == "first-harmonic" or not warm_start or \
            not all(m.paper_model for m in models):
        found = _optimize_xi(solvers_for(solver), everyone, bounds, bounds, grid=grid,
                             xtol=xtol, inner=inner, step=steps.step)
    else:
        start = _optimize_xi(solvers_for(method_for("first-harmonic")), everyone, bounds,
                             bounds, grid=24, xtol=XTOL, inner=inner)
        warm = np.isfinite(start["xi_x"]) & (start["status"] == 0)
        # the Newton search, and the full one of the points without a warm start after it
        steps.expected = EXPECTED_STEPS["newton"] * bool(warm.any()) + EXPECTED_STEPS[
            "full"] * bool((~warm).any())
        found = {k: np.empty_like(v) for k, v in start.items()}
        # the joint Newton search first; the points it gives up go to the nested searches
        newton = _newton_optimum(solvers_for(solver), everyone[warm], start, bounds,
                                 xtol=xtol, step=steps.step)
        done = np.zeros(warm.shape, dtype=bool)
        done[everyone[warm][newton["converged"]]] = True
        for k in found:
            found[k][everyone[warm]] = newton[k]
        warm &= ~done
        steps.expected += EXPECTED_STEPS["warm"] * bool(warm.any())
        for rows, scan, search in (
                (everyone[warm], "warm", dict(grid=3, xtol=xtol, inner=dict(
                    inner, grid=3, bracket=WARM_R_BRACKET))),
                (everyone[~warm & ~done], "full", dict(grid=grid, xtol=xtol, inner=inner))):
            if not rows.size:
                continue
            limits = tuple(b[rows] for b in bounds)
            if scan == "warm":
                centre = start["xi_x"][rows]
                scan_range = (np.maximum(centre * (1 - WARM_XI_WIDTH), limits[0]),
                              np.minimum(centre * (1 + WARM_XI_WIDTH), limits[1]))
            else:
                scan_range = limits
            part = _optimize_xi(solvers_for(solver), rows, scan_range, limits, **search,
                                step=steps.step)
            for k in found:
                found[k][rows] = part[k]
    steps.done()
    amplitude = stroke_amplitude(tiled["delta"], np.where(np.isfinite(found["xi_x"]),
                                                          found["xi_x"], np.nan), stroke,
                                 tiled_eps)
    amplitude = np.broadcast_to(amplitude, which.shape)
    return [RadiusRatioOptimum(**{k: v[which == k_model].reshape(shape)
                                  for k, v in dict(found, eps=amplitude).items()})
            for k_model in range(len(models))]


def _newton_optimum(solvers_at, index, start, limits, *, xtol, step=None) -> dict:
    """The optimum ``(xi_x, R_xx)`` of ``|V|`` for the points ``index`` by
    :func:`newton_maximum` in ``(xi, log R)`` from the first-harmonic optimum ``start``,
    within the ``limits`` of ``xi``.  Returns flat ``xi_x, R_xx, V_xx, status`` and
    ``converged`` (a dict): the points not converged are left to the nested search."""
    index = np.asarray(index)
    sign = np.sign(start["V_xx"][index])

    def speed(points, rows):
        solvers = solvers_at(points[:, 0], index[rows])
        V, status, _ = solvers.solve(np.exp(points[:, 1]), np.arange(rows.size))
        return sign[rows] * V, V, status

    centre = np.column_stack([start["xi_x"][index], np.log(start["R_xx"][index])])
    bounds = (np.column_stack([limits[0][index], np.full(index.size, -np.inf)]),
              np.column_stack([limits[1][index], np.full(index.size, np.inf)]))
    found = newton_maximum(speed, centre, xtol=xtol, bounds=bounds, step=step)
    return dict(xi_x=found.x[:, 0], R_xx=np.exp(found.x[:, 1]), V_xx=found.V,
                status=found.status, converged=found.converged)


def _optimize_xi(solvers_at, index, scan_range, limits, *, grid, xtol, inner,
                 step=None) -> dict:
    """The search of :func:`optimize_radius_ratios` over ``xi`` for the points ``index``
    (scan over ``scan_range``, followed up to ``limits``); ``solvers_at(xi, index)`` gives
    the :class:`_Solvers` of those points at those radius ratios; ``step()`` is called after
    each step.  Returns flat ``xi_x, R_xx, V_xx, status`` (a dict)."""
    index = np.asarray(index)

    def peak(xi, rows):
        solvers = solvers_at(xi, index[rows])
        return _maximize_over_R(solvers, np.arange(len(rows)), **inner)

    best = _BestSeen(index.size)

    def speed(xi, rows):
        found = peak(xi, rows)
        magnitude = np.where(found.status & int(Status.NO_EXTREMUM), 0.0, np.abs(found.V_x))
        best.record(xi, rows, magnitude, R_x=found.R_x, V_x=found.V_x, status=found.status)
        if step is not None:
            step()
        return magnitude

    found = search_extremum(speed, scan_range[0], scan_range[1], grid=grid, xtol=xtol,
                            limits=limits)
    xi_x = found.x.ravel()
    status = found.status.ravel().copy()
    R_xx, V_xx = np.full(xi_x.shape, np.nan), np.where(status & int(Status.NO_EXTREMUM), 0.0,
                                                        np.nan)
    solvable = np.flatnonzero(np.isfinite(xi_x))
    if solvable.size:
        # the peak over R at xi_x: the search's own where it ended on a point it evaluated
        seen, fresh = best.lookup(xi_x[solvable], solvable)
        for name, target in (("R_x", R_xx), ("V_x", V_xx)):
            target[solvable[seen]] = best.payload[name][solvable[seen]]
        status[solvable[seen]] |= best.payload["status"][solvable[seen]]
        if fresh.size:
            again = peak(xi_x[solvable[fresh]], solvable[fresh])
            R_xx[solvable[fresh]], V_xx[solvable[fresh]] = again.R_x, again.V_x
            status[solvable[fresh]] |= again.status
    status = flag_non_finite(status, xi_x, R_xx, V_xx)
    return dict(xi_x=xi_x, R_xx=R_xx, V_xx=V_xx, status=status)
