"""The O(eps^2) steady streaming of one sphere oscillating in a viscous fluid (any beta).

A sphere of radius ``a`` oscillating along ``z`` with velocity ``Re(W e^{-i omega t})`` in a
fluid of kinematic viscosity ``nu`` drives, at second order in the amplitude, a steady mean
flow: the Reynolds stress of its Stokes layer (thickness ``sqrt(2 nu/omega)``) acts as a
body force.  The flow depends on the scale number ``beta = omega a^2 / nu`` alone; its
velocities scale as ``|W|^2/(omega a)``.  In units ``a = omega = |W| = 1``:

first order (Stokes 1851; Landau & Lifshitz, *Fluid Mechanics*, Sec. 24), stream function
``psi1 = sin^2(theta) g(r)``,

    g = A/r + B (1 + 1/(lam r)) e^{-lam (r - 1)},   lam = (1 - i) sqrt(beta/2),
    B = -3/(2 lam),   A = 1/2 + 3/(2 lam) + 3/(2 lam^2);

second order, the time-mean Eulerian flow in the laboratory frame, ``psi2 = F(r) sin^2
cos``, from ``L3^2 F = beta r S(r)`` (``L3 = d^2/dr^2 - 6/r^2``; ``S`` the ``sin cos``
part of the curl of ``-<u1 . grad u1>``) with the surface data of the displacement
``u2 = -<X . grad u1>`` at ``r = 1`` (``tools/derive_streaming.py`` derives ``S`` and the
slip with sympy and writes them as numpy code, :mod:`._streaming_source`).

On the axis the mean velocity directed away from the sphere is ``u = 2F(r)/r^2`` on both
sides; far away ``u -> 2 F_inf / r^2`` (a stresslet).  ``F_inf`` changes sign at
``beta = 16.317``: below, the far flow comes in along the axis, above it goes out (Li,
Collis, Brumley, Schneiders & Sader, J. Fluid Mech. 2023; Riley's thin-layer limit
``F_inf -> 45/32`` at large ``beta``).

:func:`solve_single_sphere` solves the mean problem on a stretched radial grid by the double
Green's function of ``L3`` with exact tails (grid-converged to about 1e-6).
:func:`single_sphere_streaming` interpolates the shipped table of ``u`` and of its Faxen
Laplacian by bicubic splines (``tools/streaming_table.py`` regenerates it from this
module), which is what the extension model (:mod:`twosphere_cli.physics.extension`) uses
at run time.

References
----------
.. [1] G. G. Stokes, "On the effect of the internal friction of fluids on the motion of
   pendulums", Trans. Camb. Phil. Soc. 9, 8 (1851).
.. [2] L. D. Landau and E. M. Lifshitz, *Fluid Mechanics*, 2nd ed., Sec. 24.
.. [3] N. Riley, "Steady streaming", Annu. Rev. Fluid Mech. 33, 43 (2001).
.. [4] S. Li, J. F. Collis, D. R. Brumley, L. Schneiders and J. E. Sader, "Oscillating
   sphere in a viscous fluid: the steady streaming far field", J. Fluid Mech. (2023).
.. [5] B. U. Felderhof, "Steady streaming of a sphere oscillating in a viscous fluid",
   arXiv:2307.05483 (2023).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from . import _streaming_source as source
from ..data import streaming_table_arrays

__all__ = [
    "first_order_constants",
    "axial_field",
    "SingleSphereStreaming",
    "solve_single_sphere",
    "far_field",
    "StreamingTable",
    "tabulate",
    "shipped_table",
    "single_sphere_streaming",
    "STOKES_LIMIT_BETA",
    "TABLE_LOG_BETA",
    "TABLE_LOG_R",
]

#: Below this ``beta`` the first-order field is taken as the Stokes field: the closed form
#: in ``lam`` cancels ``1/lam^2`` terms, which costs ``eps/beta`` of relative accuracy.
STOKES_LIMIT_BETA = 1e-8
#: The grid of the shipped table: ``log10 beta`` from -7 to 5, 16 values a decade; ``r``
#: from 1.05 to 400 radii, 120 values equally spaced in ``log r``.  It stops at ``10^-7``:
#: the streaming is the ``O(sqrt(beta))`` departure of the first-order field from Stokes
#: flow, while the closed form of that field loses ``eps/beta`` of its digits, so the
#: solver's ``U`` carries rounding noise that grows like ``beta^-3/2`` (relative second
#: differences over ``log10 beta`` steps of 0.01, measured: 2e-6 at ``10^-6``, 1e-4 at
#: ``10^-7``, 3e-3 at ``10^-8``).
TABLE_LOG_BETA = np.linspace(-7.0, 5.0, 193)
TABLE_LOG_R = np.linspace(np.log10(1.05), np.log10(400.0), 120)


# --------------------------------------------------------------------------- first order
def first_order_constants(beta):
    """``(A, B, lam)`` of the first-order stream function (module docstring).

    ``lam = (1 - i) sqrt(beta/2)`` (``Re lam > 0``: decay into the fluid), with the no-slip
    conditions ``g(1) = 1/2``, ``g'(1) = 1`` of a sphere moving with unit velocity.
    """
    lam = np.sqrt(np.asarray(beta, dtype=float) / 2.0) * (1 - 1j)
    with np.errstate(divide="ignore", invalid="ignore"):
        B = -3 / (2 * lam)
        A = 0.5 + 3 / (2 * lam) + 3 / (2 * lam**2)
    return A, B, lam


def axial_field(beta, r):
    """First-order axial velocity on the axis per unit sphere velocity, and its slope.

    Parameters
    ----------
    beta : array_like
        ``omega a^2 / nu``.
    r : array_like
        Distance from the centre in units of the radius, ``>= 1``.

    Returns
    -------
    phi, slope : numpy.ndarray (complex)
        ``phi = 2 g(r)/r^2`` (``e^{-i omega t}`` convention) and ``d phi/dr``.  For
        ``beta < STOKES_LIMIT_BETA`` the Stokes field ``phi = 3/(2r) - 1/(2r^3)``.
    """
    beta, r = np.broadcast_arrays(np.asarray(beta, dtype=float), np.asarray(r, dtype=float))
    A, B, lam = first_order_constants(np.maximum(beta, STOKES_LIMIT_BETA))
    decay = np.exp(-lam * (r - 1))
    shape = 1 / r**2 + 1 / (lam * r**3)
    phi = 2 * A / r**3 + 2 * B * shape * decay
    slope = (-6 * A / r**4 + 2 * B * decay * (-2 / r**3 - 3 / (lam * r**4))
             - 2 * B * lam * decay * shape)
    stokes = beta < STOKES_LIMIT_BETA
    phi = np.where(stokes, 1.5 / r - 0.5 / r**3, phi)
    slope = np.where(stokes, -1.5 / r**2 + 1.5 / r**4, slope)
    return phi, slope


# --------------------------------------------------------------------------- second order
def _cumulative_trapezoid(y, x):
    out = np.zeros_like(y)
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))
    return out


def _inverse_L3(h, r, tail=None):
    """The decaying particular solution of ``y'' - 6y/r^2 = h`` on the grid (``r[0] = 1``):
    ``y = -(1/5)[r^3 int_r^inf s^-2 h ds + r^-2 int_1^r s^3 h ds]``; ``h = tail/r^2`` beyond
    the grid adds its exact contribution to the first integral.  Returns ``y`` and
    ``int_1^rmax s^3 h ds``."""
    inner = _cumulative_trapezoid(h / r**2, r)
    upper = inner[-1] - inner
    if tail is not None:
        upper = upper + tail / (3 * r[-1] ** 3)
    moment = _cumulative_trapezoid(h * r**3, r)
    return -(r**3 * upper + moment / r**2) / 5.0, moment[-1]


@dataclasses.dataclass(frozen=True)
class SingleSphereStreaming:
    """The mean stream-function profile ``F(r)`` of one sphere at one ``beta``.

    Beyond the grid ``F = F_inf + D/r^2`` exactly (the source has decayed).
    """

    beta: float
    r: np.ndarray
    F: np.ndarray
    F_inf: float
    D: float

    def _second_derivative(self, x):
        first = np.gradient(self.F, self.r)
        return np.interp(x, self.r, np.gradient(first, self.r))

    def axial_velocity(self, x):
        """``u = 2F(x)/x^2``: the mean velocity on the axis away from the sphere, at ``x``
        radii from its centre (units ``|W|^2/(omega a)``)."""
        x = np.asarray(x, dtype=float)
        F = np.where(x > self.r[-1], self.F_inf + self.D / x**2, np.interp(x, self.r, self.F))
        return 2 * F / x**2

    def axial_laplacian(self, x):
        """``(lap u)_r = 2(x^2 F'' - 6F)/x^4`` on the axis (the Faxen correction)."""
        x = np.asarray(x, dtype=float)
        beyond = x > self.r[-1]
        F = np.where(beyond, self.F_inf + self.D / x**2, np.interp(x, self.r, self.F))
        F2 = np.where(beyond, 6 * self.D / x**4, self._second_derivative(x))
        return 2 * (x**2 * F2 - 6 * F) / x**4


def solve_single_sphere(beta: float, samples: int | None = None) -> SingleSphereStreaming:
    """The mean streaming of one sphere at ``beta`` (module docstring), solved numerically.

    Parameters
    ----------
    beta : float
        ``omega a^2 / nu > 0``.
    samples : int, optional
        Radial grid points (default 40 000, 160 000 for ``beta >= 1000``), stretched
        exponentially from the surface to ``60`` decay lengths of the Stokes layer.

    Notes
    -----
    ``F = F_p + c_1 + c_2 / r^2``: the particular solution ``F_p = L3^{-1} L3^{-1} (beta r S)``
    decays like a constant (the stresslet) and the homogeneous part fits ``F(1) = s_r``,
    ``F'(1) = -2 s_t``.  The decaying inverse ``y = L3^{-1} q`` has ``y'(1) = 3 y(1)``
    exactly (differentiate its Green's function form), which gives ``F_p'(1)`` without a
    numerical derivative at the wall: ``F_p(1)`` grows like ``beta^{3/2}`` while ``F`` stays
    of order one, so a one-sided difference there amplified rounding by ``1/h_1`` (1 % at
    ``beta = 10^5``; now 1e-5 against a grid four times finer, and 6e-10 under a relative
    change of ``beta`` by 4e-16).
    """
    beta = float(beta)
    if samples is None:
        samples = 40000 if beta < 1e3 else 160000
    A, B, lam = first_order_constants(beta)
    conj = (np.conj(A), np.conj(B), np.conj(lam))
    s_max = min(60.0 / np.sqrt(beta / 2.0), 5e4)
    u = np.linspace(0.0, 1.0, samples)
    r = 1.0 + s_max * (np.expm1(8 * u) / np.expm1(8.0))
    h = (r * source.reynolds_source(r, A, B, lam, *conj) * beta).real
    H, moment = _inverse_L3(h, r)
    C = -moment / 5.0  # H = C/r^2 beyond the grid
    Fp, J = _inverse_L3(H, r, tail=C)
    F1 = float(np.real(source.slip_radial(A, B, lam, *conj)))
    dF1 = float(np.real(-2 * source.slip_tangential(A, B, lam, *conj)))
    c2 = (3 * Fp[0] - dF1) / 2.0  # F_p'(1) = 3 F_p(1) exactly (Notes)
    c1 = F1 - Fp[0] - c2
    F_inf = -C / 6.0 + c1
    D = c2 - (J - C * r[-1] ** 2 / 2) / 5.0
    return SingleSphereStreaming(beta=beta, r=r, F=Fp + c1 + c2 / r**2, F_inf=float(F_inf),
                                 D=float(D))


def far_field(beta: float) -> float:
    """``F_inf(beta)``: the far-field axial streaming is ``2 F_inf/r^2`` (units of the module)."""
    return solve_single_sphere(beta).F_inf


# --------------------------------------------------------------------------- the table
@dataclasses.dataclass(frozen=True)
class StreamingTable:
    """``u`` and ``(lap u)_r`` on the axis over a ``(log10 beta, log10 r)`` grid, and
    ``F_inf`` over ``log10 beta`` (units ``|W|^2/(omega a)``, ``r`` in radii)."""

    log_beta: np.ndarray
    log_r: np.ndarray
    velocity: np.ndarray
    laplacian: np.ndarray
    far_field: np.ndarray

    def arrays(self) -> dict[str, np.ndarray]:
        """The fields by name (the ``.npz`` layout)."""
        return {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}

    @functools.cached_property
    def splines(self):
        """Interpolating bicubic splines of ``u`` and ``(lap u)_r`` in ``(log10 beta,
        log10 r)`` and a cubic spline of ``F_inf`` in ``log10 beta`` (built once)."""
        from scipy.interpolate import CubicSpline, RectBivariateSpline

        def bicubic(values):
            return RectBivariateSpline(self.log_beta, self.log_r, values, kx=3, ky=3, s=0)

        return (bicubic(self.velocity), bicubic(self.laplacian),
                CubicSpline(self.log_beta, self.far_field))


def tabulate(log_beta=TABLE_LOG_BETA, log_r=TABLE_LOG_R) -> StreamingTable:
    """Solve at every ``beta`` of the grid and sample the axis (``tools/streaming_table.py``;
    about 7 s for the shipped grid)."""
    log_beta, log_r = np.asarray(log_beta, dtype=float), np.asarray(log_r, dtype=float)
    r = 10**log_r
    velocity = np.empty((log_beta.size, log_r.size))
    laplacian = np.empty_like(velocity)
    far = np.empty(log_beta.size)
    for i, exponent in enumerate(log_beta):
        profile = solve_single_sphere(10**exponent)
        velocity[i], laplacian[i] = profile.axial_velocity(r), profile.axial_laplacian(r)
        far[i] = profile.F_inf
    return StreamingTable(log_beta, log_r, velocity, laplacian, far)


@functools.lru_cache(maxsize=1)
def shipped_table() -> StreamingTable:
    """The table shipped as package data (``twosphere_cli/data/single-sphere-streaming.npz``)."""
    return StreamingTable(**streaming_table_arrays())


def single_sphere_streaming(beta, r, table: StreamingTable | None = None):
    """The mean axial velocity ``U`` away from one sphere at ``r`` radii, and ``(lap u)_r``.

    Parameters
    ----------
    beta : array_like
        ``omega a^2/nu >= 0``.
    r : array_like
        Distance from the sphere's centre in radii (``> 1``).
    table : StreamingTable, optional
        Default: :func:`shipped_table`.

    Returns
    -------
    U, L : numpy.ndarray
        In units ``|W|^2/(omega a)`` and ``|W|^2/(omega a^3)``.

    Notes
    -----
    Inside the table (``beta = 10^-7 .. 10^5``, ``r = 1.05 .. 400``) an interpolating
    bicubic spline in ``(log beta, log r)``, smooth in ``beta`` (the bilinear interpolation
    it replaced was kinked at every node of ``beta``, where an optimizer over ``R`` then
    settled); against the solver between the nodes ``U`` is good to about 1e-5, the Faxen
    Laplacian to 1e-4 (1e-3 to 3e-2 at ``r < 1.5`` inside a thin Stokes layer).

    Beyond the table:

    - ``r > 400``: the stresslet far field ``U = 2 F_inf/r^2``, ``L = -12 F_inf/r^4``
      (``F_inf`` a cubic spline in ``log beta``).  Exact once the Stokes layer
      ``sqrt(2/beta)`` has decayed; where it reaches beyond 400 radii (``beta`` below about
      ``10^-3``) it is not: at ``r = 400`` it is 16 % below the solver at ``beta = 10^-4``
      and a factor 3 at ``10^-6``.
    - ``beta > 10^5``: the values at ``10^5`` (the thin-layer limit).
    - ``beta < 10^-7`` (:data:`TABLE_LOG_BETA`): the values at ``10^-7`` scaled by
      ``sqrt(beta/10^-7)``.  At fixed ``r`` the streaming vanishes like ``sqrt(beta)``
      (the solver's ``U`` falls by 3.10, 3.14, 3.16, 3.16 per decade at ``r = 3`` from
      ``10^-3`` to ``10^-7``, ``sqrt(10) = 3.162``): the rule continued from ``10^-6``
      meets the solver at ``10^-7`` to 2e-4 - 2e-3 for ``r = 1.5 .. 6`` (7e-3 at
      ``r = 20``; tested), where a rule linear in ``beta`` was 68 % low.  ``beta = 0``
      gives zero.
    """
    table = table or shipped_table()
    beta, r = np.broadcast_arrays(np.asarray(beta, dtype=float), np.asarray(r, dtype=float))
    velocity, laplacian, far_field = table.splines
    lowest = 10 ** table.log_beta[0]
    log_beta = np.minimum(np.log10(np.maximum(beta, lowest)), table.log_beta[-1])
    log_r = np.clip(np.log10(r), table.log_r[0], table.log_r[-1])
    U = velocity.ev(log_beta, log_r)
    L = laplacian.ev(log_beta, log_r)
    far = r > 10 ** table.log_r[-1]
    if np.any(far):
        F_inf = far_field(log_beta)
        U = np.where(far, 2 * F_inf / r**2, U)
        L = np.where(far, -12 * F_inf / r**4, L)
    scale = np.sqrt(np.clip(beta / lowest, 0.0, 1.0))
    return U * scale, L * scale
