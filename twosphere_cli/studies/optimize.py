"""Optimization of the scale number ``R`` and the radius ratio ``xi`` (Secs. IV and VII).

All searches are vectorized: they run one golden-section search per parameter point, all
points advancing together, so a whole curve ``xi_x(delta)`` costs a few dozen array
evaluations rather than a Python loop over points.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np

from ..params import Swimmer
from ..solvers import check_method, solve

__all__ = [
    "maximize",
    "RMaximum",
    "maximize_over_R",
    "stroke_amplitude",
    "radius_ratio_bounds",
    "RadiusRatioOptimum",
    "optimize_radius_ratio",
    "STROKES",
]

_INVERSE_GOLDEN = (np.sqrt(5.0) - 1) / 2

#: Stroke rules of Sec. VII: ``f = d - 2a`` (Figs. 8-12) and ``f = d - a - b`` (contact).
STROKES = ("d-2a", "d-a-b")


def maximize(func: Callable[[np.ndarray], np.ndarray], lo, hi, *, grid: int = 0,
             iterations: int = 60):
    """Maximize ``func`` on ``[lo, hi]`` elementwise, by vectorized golden-section search.

    Parameters
    ----------
    func : callable
        Maps an array of abscissae (the broadcast shape of ``lo, hi``) to values.
    lo, hi : array_like
        Brackets, one per point.
    grid : int
        If positive, first evaluate ``func`` on ``grid`` equally spaced abscissae and
        narrow each bracket to the neighbours of the best one (guards against a second,
        lower local maximum).
    iterations : int
        Golden-section steps; the bracket shrinks by ``0.618`` per step.

    Returns
    -------
    x, value : numpy.ndarray
        The maximizer and the maximum.
    """
    lo, hi = np.broadcast_arrays(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))
    if grid:
        fractions = np.linspace(0.0, 1.0, grid)
        abscissae = lo[..., None] + (hi - lo)[..., None] * fractions
        values = np.stack([func(abscissae[..., i]) for i in range(grid)], axis=-1)
        best = np.nanargmax(np.where(np.isnan(values), -np.inf, values), axis=-1)
        step = (hi - lo) / (grid - 1)
        centre = np.take_along_axis(abscissae, best[..., None], axis=-1)[..., 0]
        lo, hi = np.maximum(lo, centre - step), np.minimum(hi, centre + step)
    a, b = lo.copy(), hi.copy()
    c = b - _INVERSE_GOLDEN * (b - a)
    d = a + _INVERSE_GOLDEN * (b - a)
    fc, fd = func(c), func(d)
    for _ in range(iterations):
        left = fc > fd  # the maximum lies in [a, d]
        a, b = np.where(left, a, c), np.where(left, d, b)
        x = np.where(left, b - _INVERSE_GOLDEN * (b - a), a + _INVERSE_GOLDEN * (b - a))
        fx = func(x)
        c, d, fc, fd = (np.where(left, x, d), np.where(left, c, x),
                        np.where(left, fx, fd), np.where(left, fc, fx))
    x = np.where(fc > fd, c, d)
    return x, np.maximum(fc, fd)


@dataclasses.dataclass(frozen=True)
class RMaximum:
    """Maximum of ``V`` over the scale number: ``R_x`` and ``V_x`` (Eq. 4.6)."""

    R_x: np.ndarray
    V_x: np.ndarray


def maximize_over_R(*, xi, delta, eps, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
                    method="first-harmonic", harmonics=8, iterations=60,
                    bracket=20.0) -> RMaximum:
    """``R_x`` and ``V_x = max_R V`` for each parameter point (Eq. 4.6, Sec. VII).

    For ``first-harmonic`` this is the closed form ``R_x = sqrt(B/C)``,
    ``V_x = A R_x/(2B)``.  For ``harmonics`` and ``exact`` it is a golden-section search
    in ``log R`` inside ``[R_x^(1)/bracket, bracket R_x^(1)]``.
    """
    check_method(method)
    base = dict(xi=xi, delta=delta, eps=eps, sigma_a=sigma_a, sigma_b=sigma_b)
    first = solve(Swimmer.from_groups(R=1.0, **base), model, "first-harmonic").scaling
    if method == "first-harmonic":
        return RMaximum(R_x=first.R_x, V_x=first.V_x)
    shape = np.shape(first.R_x)

    def exact_velocity(log_R):
        swimmer = Swimmer.from_groups(R=np.exp(log_R), **base)
        return solve(swimmer, model, method, harmonics=harmonics).V.reshape(shape)

    guess = np.log(first.R_x)
    log_R, V = maximize(exact_velocity, guess - np.log(bracket), guess + np.log(bracket),
                        iterations=iterations)
    return RMaximum(R_x=np.exp(log_R), V_x=V)


def stroke_amplitude(delta, xi, stroke="d-2a", eps=None):
    """Stroke amplitude ``eps`` for a stroke rule of Sec. VII.

    ``"d-2a"``: ``eps = delta - 2`` (the paper's ``f = d - 2a``, Figs. 8-12; SPEC 5.4);
    ``"d-a-b"``: ``eps = delta - 1 - xi`` (touching at closest approach).  A given ``eps``
    overrides the rule.
    """
    if eps is not None:
        return np.broadcast_to(np.asarray(eps, dtype=float), np.broadcast(delta, xi).shape)
    if stroke == "d-2a":
        return np.asarray(delta, dtype=float) - 2.0 + 0 * np.asarray(xi)
    if stroke == "d-a-b":
        return np.asarray(delta, dtype=float) - 1.0 - np.asarray(xi)
    raise ValueError(f"stroke = {stroke!r} is not known; allowed: {', '.join(STROKES)}")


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
        raise ValueError(f"no radius ratio avoids overlap: need delta - 1 - eps > {smallest}")
    return np.full_like(upper, smallest), upper


@dataclasses.dataclass(frozen=True)
class RadiusRatioOptimum:
    """Optimum over the radius ratio and scale number at given ``delta`` (Sec. VII).

    ``xi_x`` maximizes ``V_x(xi)``; ``R_xx`` and ``V_xx`` are ``R_x`` and ``V_x`` there, and
    ``eps`` the stroke amplitude used.
    """

    xi_x: np.ndarray
    R_xx: np.ndarray
    V_xx: np.ndarray
    eps: np.ndarray


def optimize_radius_ratio(delta, *, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
                          method="first-harmonic", stroke="d-2a", eps=None, harmonics=8,
                          grid=24, iterations=50) -> RadiusRatioOptimum:
    """The radius ratio ``xi_x(delta)`` maximizing ``V_x``, with ``R_xx``, ``V_xx`` (Sec. VII).

    Parameters
    ----------
    delta : array_like
        ``d/a``.
    sigma_a, sigma_b : array_like
        Density ratios.
    model, method : str
        ``method="exact"`` optimizes the exact ``V`` (a search over ``R`` at each ``xi``).
    stroke : {"d-2a", "d-a-b"}
        Stroke rule when ``eps`` is not given (:func:`stroke_amplitude`).
    eps : array_like, optional
        Fixed amplitude.
    grid, iterations : int
        Coarse scan points and golden-section steps over ``xi`` (and over ``log R`` for
        the searches of ``harmonics`` and ``exact``, which start from ``R_x^(1)`` within a
        factor 3: the exact optimum lies within a few per cent of it).
    """
    delta = np.asarray(delta, dtype=float)
    lo, hi = radius_ratio_bounds(delta, stroke, eps)

    def peak(xi):
        amplitude = stroke_amplitude(delta, xi, stroke, eps)
        return maximize_over_R(xi=xi, delta=delta, eps=amplitude, sigma_a=sigma_a,
                               sigma_b=sigma_b, model=model, method=method,
                               harmonics=harmonics, iterations=iterations, bracket=3.0)

    xi_x, _ = maximize(lambda xi: peak(xi).V_x, lo, hi, grid=grid, iterations=iterations)
    best = peak(xi_x)
    return RadiusRatioOptimum(xi_x=xi_x, R_xx=best.R_x, V_xx=best.V_x,
                              eps=stroke_amplitude(delta, xi_x, stroke, eps))
