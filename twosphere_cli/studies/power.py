"""Power and efficiency of the two-sphere swimmer (Sec. VIII, Eqs. 8.1-8.4, Table I, Fig. 13).

The distance ``x(t) = x_2 - x_1 = d + f sin(omega t)`` is prescribed, so the two sphere
velocities follow from the swimming velocity ``U_sw = dC/dt`` alone,

    U_1,2(t) = U_sw(t) -+ (omega f / 2) cos(omega t),

and the rate of dissipation is the quadratic form of the Oseen friction matrix (Eq. 2.1)

    D(t) = U . zeta(x(t)) . U,     U = (U_1, U_2)                      (Eq. 8.1)

with power ``P = mean(D)`` (Eq. 8.2), dimensionless ``D_hat = P / (8 pi eta omega^2 a^3)``
(Eq. 8.4) and efficiency ``L = V / D_hat`` (Eq. 8.3).

Every function takes a :class:`~twosphere_cli.solvers.Solution` of any method, so the
first-harmonic ``D_hat^(1)`` (the paper's) and the exact ``D_hat`` (which the paper does not
tabulate) come from the same code.  All are vectorized over the solution's parameter arrays.

The mean ``D_hat`` is computed by two independent routes (``route=``):

``"quadrature"``
    the trapezoidal rule over one period of ``D(t)`` sampled from the model's
    :meth:`~twosphere_cli.physics.models.Model.friction_matrix` (any model);
``"fourier"``
    the exact time average of the product of Fourier series: ``U_1,2`` from the solution's
    coefficients and the coefficients of the Oseen ``zeta(x(t))`` in closed form (partial
    fractions in ``x`` and the geometric series of ``1/(A + f sin tau)``), no sampling at
    all; for the paper's models, whose friction is Eq. 2.1.

Table I's points and printed values are read from the package data
(:func:`twosphere_cli.published.table1`); :func:`table1` puts ours beside them.

References
----------
.. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
   swimmer", arXiv:2206.05272 (2022), Sec. VIII, Table I and Fig. 13.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
import pandas as pd

from .. import published
from ..errors import ParameterError, UserError
from ..physics.parameters import Swimmer, table1_groups
from ..physics import models
from ..physics.moments import phase_grid
from ..solvers import Solution, Status, combine_notes, solve, status_notes
from .optimize import method_for

__all__ = [
    "table1_points",
    "table1_parameters",
    "sphere_velocities",
    "dissipation_rate",
    "mean_dissipation",
    "power",
    "efficiency",
    "time_series",
    "power_table",
    "table1",
    "table1_markdown",
    "dissipation_surface",
    "ROUTES",
]

def table1_parameters() -> dict:
    """Table I's fixed parameters ``xi, delta, eps`` and its ``model`` (package data)."""
    data = published.table1()
    return {**data.parameters(), "model": data.model}


def table1_points() -> np.ndarray:
    """The 12 ``(R_a, S_a)`` points of Table I in the paper's order, shape ``(12, 2)``."""
    data = published.table1()
    return np.column_stack([data.floats("R_a"), data.floats("S_a")])


ROUTES = ("quadrature", "fourier")

#: Parameter points per chunk of the Fourier route (bounds its ``(2K+1)^2`` work array).
_CHUNK = 32


# --------------------------------------------------------------------------- helpers
def _dissipation_unit(swimmer: Swimmer):
    """``8 pi eta omega^2 a^3`` of Eq. 8.4."""
    return 8 * np.pi * swimmer.eta * swimmer.omega**2 * swimmer.a**3


def _quadratic_form(zeta, U1, U2):
    """``U . zeta . U`` for the symmetric 2x2 ``zeta`` (trailing two axes)."""
    return zeta[..., 0, 0] * U1**2 + 2 * zeta[..., 0, 1] * U1 * U2 + zeta[..., 1, 1] * U2**2


def _velocities_on_phase(swimmer: Swimmer, tau, U_sw):
    """``U_1, U_2`` given ``U_sw`` at phases ``tau`` (trailing axes already broadcast)."""
    # U2 - U1 = dx/dt = omega f cos(omega t): the prescribed stroke.
    half_rate = 0.5 * models.distance_rate(tau / swimmer.omega, swimmer)
    return U_sw - half_rate, U_sw + half_rate


def _dissipation_on_phase(model, swimmer: Swimmer, tau, U_sw):
    U1, U2 = _velocities_on_phase(swimmer, tau, U_sw)
    zeta = model.friction_matrix(models.distance(tau / swimmer.omega, swimmer), swimmer)
    return _quadratic_form(zeta, U1, U2)


# --------------------------------------------------------------------------- Eq. 8.1
def sphere_velocities(solution: Solution, t):
    """Velocities ``U_1(t), U_2(t)`` of the two spheres (Sec. VIII), dimensional.

    Parameters
    ----------
    solution : Solution
        Any method; ``U_sw(t)`` is its Fourier series (for ``first-harmonic`` this is the
        paper's ``U_sw^(1) = U_0 + U_1c cos + U_1s sin``).
    t : array_like
        Times, broadcast on trailing axes.

    Returns
    -------
    U1, U2 : numpy.ndarray
        ``U_sw(t) -+ (omega f / 2) cos(omega t)``, shape ``V.shape + np.shape(t)``.
    """
    t = np.asarray(t, dtype=float)
    swimmer = solution.swimmer.expand(t.ndim)
    U_sw = solution.swim_velocity(t)
    return _velocities_on_phase(swimmer, swimmer.omega * t, U_sw)


def dissipation_rate(solution: Solution, t):
    """Rate of dissipation ``D(t) = U . zeta . U`` (Eq. 8.1), dimensional.

    ``U = (U_1, U_2)`` of :func:`sphere_velocities` and ``zeta(x(t))`` the model's full
    friction matrix (Eq. 2.1 in the paper's models; never truncated to harmonics, whatever
    the method).

    Parameters
    ----------
    solution : Solution
    t : array_like
        Times, broadcast on trailing axes.

    Returns
    -------
    numpy.ndarray
        Shape ``V.shape + np.shape(t)``, in units of ``eta a^3 omega^2``.
    """
    t = np.asarray(t, dtype=float)
    swimmer = solution.swimmer.expand(t.ndim)
    return _dissipation_on_phase(solution.model, swimmer, swimmer.omega * t,
                                 solution.swim_velocity(t))


# --------------------------------------------------------------------------- Eqs. 8.2-8.4
def mean_dissipation(solution: Solution, *, route: str = "quadrature",
                     samples: Optional[int] = None):
    """Dimensionless mean rate of dissipation ``D_hat`` (Eq. 8.4).

    ``mean(D) = 8 pi eta omega^2 a^3 D_hat`` with ``D`` of Eq. 8.1 averaged over one period.

    Parameters
    ----------
    solution : Solution
    route : {"quadrature", "fourier"}
        ``quadrature``: trapezoidal rule for ``D(t)`` on ``samples`` uniform phases (exact
        to rounding for these analytic periodic functions once ``samples`` well exceeds
        twice the solution's harmonics ``K``).  ``fourier``: the time average of the
        Fourier series, with the Oseen ``zeta``'s coefficients in closed form; independent
        of the sampling (the paper's models only).
    samples : int, optional
        Quadrature points (default ``max(512, 4 K + 256)``); must exceed ``2 K``.

    Returns
    -------
    numpy.ndarray
        ``D_hat``, shape ``solution.V.shape``.  Zero exactly at ``f = 0``.

    Notes
    -----
    For ``first-harmonic`` this is the paper's ``D_hat^(1)``: the first-harmonic velocity
    ``U_sw^(1)(t) = U_0 + U_1c cos + U_1s sin`` with the **full** ``zeta(x(t))``.  With
    that choice Table I's ``L^(1) = V^(1) / D_hat^(1)`` is reproduced to all printed
    digits at all 12 points; truncating ``zeta`` to harmonics 0 and 1 (as ``Z`` and ``M``
    are truncated in Eq. 3.3) gives ``L^(1)`` 9 % to 11 % lower and matches none
    (docs/errata.md, entry ``table1``).
    """
    if route not in ROUTES:
        raise ParameterError(f"route = {route!r} is not known; allowed: {', '.join(ROUTES)}")
    if route == "fourier" and not solution.model.paper_model:
        raise UserError(f"route 'fourier' needs the Oseen friction of the paper's models; "
                        f"model {solution.model.name!r} may have another: use 'quadrature'")
    coefficients = solution.coefficients
    K = coefficients.shape[-1] - 1
    swimmer = solution.swimmer
    if route == "fourier":
        total = _fourier_mean_dissipation(swimmer, coefficients)
    else:
        n = max(512, 4 * K + 256) if samples is None else int(samples)
        if n <= 2 * K:
            raise ParameterError(f"samples = {n} is not allowed; need samples > 2 K = {2 * K}")
        tau = phase_grid(n)
        # U_sw on the grid by an inverse FFT of its (zero-padded) one-sided series.
        padded = np.zeros(coefficients.shape[:-1] + (n // 2 + 1,), dtype=complex)
        padded[..., :K + 1] = coefficients
        U_sw = np.fft.irfft(padded * n, n=n, axis=-1)
        U_sw = U_sw * (swimmer.a * swimmer.omega)[..., None]
        total = np.mean(_dissipation_on_phase(solution.model, swimmer.expand(), tau, U_sw),
                        axis=-1)
    return total / _dissipation_unit(swimmer)


def _inverse_distance_coefficients(A, f, harmonics: int):
    """Two-sided Fourier coefficients of ``1/(A + f sin tau)``, ``n = -N..N``, ``A > f >= 0``.

    ``1/(A + f sin tau) = (1/q) sum_n c_n e^{in tau}`` with ``c_n = (i r)^n`` for
    ``n >= 0`` and ``c_-n = conj(c_n)``, ``q = sqrt(A^2 - f^2)``, ``r = f / (A + q) < 1``
    (the generating function of the Poisson kernel).
    """
    q = np.sqrt(A**2 - f**2)
    r = f / (A + q)
    n = np.arange(-harmonics, harmonics + 1)
    positive = (1j * r[..., None]) ** np.abs(n)
    return np.where(n >= 0, positive, positive.conj()) / q[..., None]


def _friction_matrix_coefficients(swimmer: Swimmer, harmonics: int):
    """Fourier coefficients ``n = -N..N`` of ``zeta_11, zeta_22, zeta_12`` of Eq. 2.1.

    With ``c = 3 sqrt(ab)/2``, ``4x^2 - 9ab = 4 (x - c)(x + c)`` and by partial fractions

        x^2 / (4x^2 - 9ab) = 1/4 + (9ab/32c) [1/(x - c) - 1/(x + c)],
        x   / (4x^2 - 9ab) = (1/8) [1/(x - c) + 1/(x + c)],

    with ``x = d + f sin tau``; ``d - c > f`` for non-overlapping spheres
    (``f <= d - a - b <= d - 2 sqrt(ab)``).
    """
    a, b, d, f, eta = swimmer.a, swimmer.b, swimmer.d, swimmer.f, swimmer.eta
    c = 1.5 * np.sqrt(a * b)
    minus = _inverse_distance_coefficients(d - c, f, harmonics)
    plus = _inverse_distance_coefficients(d + c, f, harmonics)
    n = np.arange(-harmonics, harmonics + 1)
    quadratic = (9 * a * b / (32 * c))[..., None] * (minus - plus) + np.where(n == 0, 0.25, 0.0)
    linear = (minus + plus) / 8
    prefactor = 12 * np.pi * eta[..., None]
    zeta11 = prefactor * 2 * a[..., None] * quadratic
    zeta22 = prefactor * 2 * b[..., None] * quadratic
    zeta12 = -prefactor * 3 * (a * b)[..., None] * linear
    return zeta11, zeta22, zeta12


def _fourier_mean_dissipation(swimmer: Swimmer, coefficients):
    """``mean(D)`` from Fourier series: ``sum_{k,m} U_i,k zeta_ij,-(k+m) U_j,m``."""
    shape = coefficients.shape[:-1]
    K = coefficients.shape[-1] - 1
    flat_swimmer = swimmer.ravel()
    flat = coefficients.reshape(-1, K + 1)
    out = np.empty(flat.shape[0])
    k = np.arange(-K, K + 1)
    # zeta index -(k + m) runs over -2K..2K; offset into the two-sided array.
    index = -(k[:, None] + k[None, :]) + 2 * K
    for start in range(0, flat.shape[0], _CHUNK):
        part = flat_swimmer[start:start + _CHUNK]
        u = flat[start:start + _CHUNK] * (part.a * part.omega)[:, None]
        two_sided = np.concatenate([u[:, :0:-1].conj(), u], axis=-1)  # k = -K..K
        # -+ (omega f / 2) cos tau has coefficients -+ omega f / 4 at k = +-1.
        stroke = np.where(np.abs(k) == 1, 0.25, 0.0) * (part.omega * part.f)[:, None]
        U1, U2 = two_sided - stroke, two_sided + stroke
        z11, z22, z12 = (z[:, index] for z in _friction_matrix_coefficients(part, 2 * K))
        total = (np.einsum("pk,pkm,pm->p", U1, z11, U1)
                 + np.einsum("pk,pkm,pm->p", U2, z22, U2)
                 + 2 * np.einsum("pk,pkm,pm->p", U1, z12, U2))
        out[start:start + _CHUNK] = total.real
    return out.reshape(shape)


def power(solution: Solution, **options):
    """Power ``P = mean(D)`` of Eq. 8.2, dimensional (``8 pi eta omega^2 a^3 D_hat``).

    ``options`` go to :func:`mean_dissipation`.
    """
    return _dissipation_unit(solution.swimmer) * mean_dissipation(solution, **options)


def efficiency(solution: Solution, **options):
    """Efficiency ``L = V / D_hat`` (Eq. 8.3, equivalently ``8 pi eta omega a^2 U / P``).

    ``options`` go to :func:`mean_dissipation`.

    Notes
    -----
    At ``f = 0`` both ``V`` and ``D_hat`` vanish and ``L`` is returned as NaN (0/0); the
    limit ``f -> 0`` is finite because both are of order ``f^2``.
    """
    return _efficiency(solution.V, mean_dissipation(solution, **options))


def _efficiency(V, D_hat):
    """``L = V / D_hat``, NaN where ``D_hat = 0`` (no stroke: 0/0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(D_hat > 0, V / np.where(D_hat > 0, D_hat, 1.0), np.nan)


# --------------------------------------------------------------------------- time series
def time_series(solution: Solution, samples: int = 200) -> pd.DataFrame:
    """Positions, velocities and dissipation over one period, for plotting (Sec. VIII).

    Parameters
    ----------
    solution : Solution
        For one parameter point (``solution.V.size == 1``).
    samples : int
        Number of times, ``t = 0 .. 2 pi / omega`` with both ends included.

    Returns
    -------
    pandas.DataFrame
        Columns ``t, omega_t, x1, x2, U_sw, U1, U2, D`` (dimensional).  The centre
        ``C(t) = int_0^t U_sw`` (so ``C(0) = 0``; it includes the drift ``V a omega t``) is
        integrated term by term from the Fourier series; ``x1 = C - x/2``, ``x2 = C + x/2``
        with ``x`` of Eq. 1.1.
    """
    if np.size(solution.V) != 1:
        raise ParameterError(f"time_series needs one parameter point; the solution has shape "
                             f"{np.shape(solution.V)}")
    swimmer = solution.swimmer.ravel()[0]
    coefficients = solution.coefficients.reshape(-1)
    omega, a = float(swimmer.omega), float(swimmer.a)
    tau = np.linspace(0.0, 2 * np.pi, int(samples))
    t = tau / omega
    k = np.arange(1, coefficients.size)
    # int_0^tau e^{ik s} ds = (e^{ik tau} - 1) / (ik): spectral, exact for the series.
    oscillating = 2 * np.sum(
        (coefficients[1:] * (np.exp(1j * k * tau[:, None]) - 1) / (1j * k)).real, axis=-1)
    C = a * (coefficients[0].real * tau + oscillating)
    x = models.distance(t, swimmer)
    U_sw = solution.swim_velocity(t).reshape(-1)
    U1, U2 = _velocities_on_phase(swimmer, tau, U_sw)
    zeta = solution.model.friction_matrix(x, swimmer)
    return pd.DataFrame(dict(
        t=t, omega_t=tau, x1=C - x / 2, x2=C + x / 2, U_sw=U_sw, U1=U1, U2=U2,
        D=_quadratic_form(zeta, U1, U2),
    ))


# --------------------------------------------------------------------------- Table I, Fig. 13
def power_table(*, R_a, S_a, xi, delta, eps, model="oseen-dipole",
                methods: Sequence = ("first-harmonic", "exact"),
                harmonics: int = 8) -> pd.DataFrame:
    """``V``, ``D_hat`` and ``L`` at points ``(R_a, S_a)`` with ``rho_a = rho_b``, per method.

    Parameters
    ----------
    R_a, S_a : array_like
        ``R_a = a^2 omega rho_a / eta`` and ``S_a = rho / rho_a`` (Sec. VIII), broadcast
        together: each pair is one point (use :func:`dissipation_surface` for a grid).
    xi, delta, eps : float or array_like
        ``b/a``, ``d/a``, ``f/a`` (broadcast with ``R_a``, ``S_a``); Table I's are
        :func:`table1_parameters`.
    model : str or Model
    methods : sequence of str or Method
        Any of ``first-harmonic``, ``harmonics`` (order ``harmonics`` when given by name),
        ``exact``, or method objects.
    harmonics : int

    Returns
    -------
    pandas.DataFrame
        Long format, one row per (point, method), points varying fastest within a
        method: ``R_a, S_a, R, sigma_a, sigma_b, model, method, V, D_hat, L, status,
        note``, with ``R = R_a S_a`` and ``sigma_a = sigma_b = 1/S_a``; ``L`` is NaN (and
        noted) where ``D_hat = 0`` (no stroke).
    """
    R_a, S_a, xi, delta, eps = (np.ravel(v) for v in np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (R_a, S_a, xi, delta, eps))))
    R, sigma = table1_groups(R_a, S_a)
    swimmer = Swimmer.from_groups(xi=xi, delta=delta, eps=eps, R=R, sigma_a=sigma,
                                  sigma_b=sigma)
    frames = []
    for method in methods:
        solution = solve(swimmer, model, method_for(method, harmonics))
        with np.errstate(all="ignore"):
            D_hat = mean_dissipation(solution)
        L = _efficiency(solution.V, D_hat)
        status = np.array(solution.status, copy=True)
        status[~np.isfinite(D_hat) & np.isfinite(solution.V)] |= int(Status.NON_FINITE_OUTPUT)
        still = np.where(D_hat == 0, "no stroke (D_hat = 0): L = V/D_hat is undefined", "")
        frames.append(pd.DataFrame(dict(
            R_a=R_a, S_a=S_a, R=R, sigma_a=sigma, sigma_b=sigma, model=solution.model.name,
            method=solution.method, V=solution.V, D_hat=D_hat, L=L, status=status,
            note=combine_notes(status_notes(status, solution.error_estimate, solution.model),
                               still),
        )))
    return pd.concat(frames, ignore_index=True)


def table1() -> pd.DataFrame:
    """Table I: ours beside the paper's ``V^(1)``, ``L^(1)`` at its 12 points, with notes.

    Oseen-Dipole model, ``xi = 0.5, delta = 3.5, eps = 2, rho_a = rho_b`` (Sec. VIII); the
    points, parameters and printed values are the package data
    (:func:`twosphere_cli.published.table1`).

    Returns
    -------
    pandas.DataFrame
        One row per point in the paper's order: ``R_a, S_a, V1, L1, D_hat1, V_exact,
        L_exact, D_hat_exact``, the printed ``V1_published, L1_published``, the relative
        deviations ``V1_deviation = V1 / V1_published - 1`` (ours over printed, as everywhere in
        twosphere; likewise ``L1_deviation``),
        ``status`` (of the two solutions) and ``note`` (the solvers' notes, and where a
        printed value does not round from ours the errata entry that explains it).

    Notes
    -----
    The ``L^(1)`` entries are reproduced to all printed digits; several ``V^(1)`` entries
    lie up to ~0.8 % above ours (all published ``V^(1)`` are high, yet the ``L^(1)`` beside
    them agree with our ``V^(1)``).  The printed column headings mix ``10^6`` and ``10^5``;
    the values are consistent with ``V(0.1,1) = 569e-6``, ``V(1,1) = 516e-5``,
    ``V(100,1) = 553e-6``, ``L(100,1) = 70e-5`` (docs/errata.md, entry ``table1``).

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Table I.
    """
    data = published.table1()
    R_a, S_a = np.asarray(data.floats("R_a")), np.asarray(data.floats("S_a"))
    long = power_table(R_a=R_a, S_a=S_a, model=data.model,
                       methods=("first-harmonic", "exact"), **data.parameters())
    first = long[long.method == "first-harmonic"].reset_index(drop=True)
    exact = long[long.method == "exact"].reset_index(drop=True)
    df = pd.DataFrame(dict(
        R_a=R_a, S_a=S_a, V1=first.V, L1=first.L, D_hat1=first.D_hat,
        V_exact=exact.V, L_exact=exact.L, D_hat_exact=exact.D_hat,
    ))
    df["V1_published"] = data.floats("V1")
    df["L1_published"] = data.floats("L1")
    df["V1_deviation"] = df.V1 / df.V1_published - 1
    df["L1_deviation"] = df.L1 / df.L1_published - 1
    df["status"] = first.status.to_numpy() | exact.status.to_numpy()
    differs = [
        ", ".join(name for name, ours, printed in (("V^(1)", v, pv), ("L^(1)", l, pl))
                  if not published.rounds_to_printed(ours, printed))
        for v, l, pv, pl in zip(df.V1, df.L1, data.column("V1"), data.column("L1"))]
    errata = ", ".join(data.errata)
    printed_notes = [f"printed {names} not reproduced: see twosphere docs errata, {errata}" if names
                     else "" for names in differs]
    df["note"] = combine_notes(first.note.to_numpy(), exact.note.to_numpy(), printed_notes)
    return df


def table1_markdown(df: pd.DataFrame, digits: int = 4) -> str:
    """A Markdown table of :func:`table1`'s DataFrame (no ``tabulate`` needed).

    Values are printed to ``digits`` significant digits, ``*_deviation`` columns as
    percentages, ``R_a`` and ``S_a`` as given, ``status`` as an integer.
    """
    def cell(column, value):
        if isinstance(value, str):
            return value
        if column in ("R_a", "S_a"):
            return f"{value:g}"
        if column == "status":
            return f"{int(value)}"
        if column.endswith("_deviation"):
            return f"{100 * value:+.2f} %"
        return f"{value:#.{digits}g}"

    columns = list(df.columns)
    lines = ["Deviations are ours/published - 1.", "",
             "| " + " | ".join(columns) + " |",
             "|" + "|".join("---:" for _ in columns) + "|"]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(cell(c, v) for c, v in zip(columns, row)) + " |")
    return "\n".join(lines) + "\n"


def dissipation_surface(R_a, S_a, *, xi, delta, eps, model="oseen-dipole",
                        methods: Sequence = ("first-harmonic", "exact"),
                        harmonics: int = 8) -> pd.DataFrame:
    """Fig. 13: ``D_hat(R_a, S_a)`` on the outer-product grid, with ``V`` and ``L``.

    Parameters
    ----------
    R_a, S_a : array_like
        1-D grids (log-spaced is natural: ``R_a`` spans decades).
    xi, delta, eps, model, methods, harmonics
        As in :func:`power_table`; the paper's Fig. 13 is ``first-harmonic`` at Table I's
        parameters (:func:`table1_parameters`).

    Returns
    -------
    pandas.DataFrame
        Long format: ``R_a, S_a, method, D_hat, V, L, status, note``; within a method
        ``S_a`` varies fastest.
    """
    grid_R_a, grid_S_a = np.meshgrid(np.ravel(R_a), np.ravel(S_a), indexing="ij")
    long = power_table(R_a=grid_R_a, S_a=grid_S_a, xi=xi, delta=delta, eps=eps, model=model,
                       methods=methods, harmonics=harmonics)
    return long[["R_a", "S_a", "method", "D_hat", "V", "L", "status", "note"]]
