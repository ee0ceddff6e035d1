"""The first-harmonic approximation ``V^(1)`` (Sec. III, Eqs. 3.3-3.5 and 4.3)."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np

from ..errors import ParameterError
from ..physics.parameters import Swimmer
from ..physics.models import Model
from ..physics.moments import (BLOCK, Moments, closed_form_moments, constant_or_array,
                                quadrature_moments)
from .base import Method, register_method
from .result import ScalingForm, Solution, Status, scaling_form, scaling_terms

__all__ = ["FirstHarmonic", "first_harmonic_coefficients", "MOMENT_ROUTES"]

MOMENT_NAMES = ("Z0", "Z1s", "M0", "M1s", "I1c", "I1s", "I0")
_EPS = np.finfo(float).eps
_NO_INERTIA, _NO_MAXIMUM, _NON_FINITE = (int(Status.NO_INERTIA), int(Status.NO_MAXIMUM),
                                         int(Status.NON_FINITE_OUTPUT))
#: How :class:`FirstHarmonic` obtains the moments.
MOMENT_ROUTES = ("auto", "closed-form", "quadrature")


def first_harmonic_coefficients(moments, omega):
    """Solve the three linear equations of Eq. 3.3 for ``U_0, U_1c, U_1s``.

    Parameters
    ----------
    moments : Moments
        ``Z_0, Z_1s, M_0, M_1s, I_1c, I_1s`` and the mean impetus ``I_0``
        (with ``Z_1c = M_1c = 0``, Eq. 3.4; ``I_0 = 0`` in the paper's models).
    omega : array_like
        Angular frequency.

    Returns
    -------
    U0, U1c, U1s : numpy.ndarray
        In the units of the moments' ``I/Z``.  ``U0`` is Eq. 3.5 (plus the ``I_0`` term).

    Notes
    -----
    The numerators and the determinant are evaluated divided by
    ``max(|Z_0|, |omega M_0|)^2`` (homogeneity), so that ``R`` up to ~1e300 neither
    overflows nor underflows.  Eq. 3.3 as printed lacks a parenthesis in its third line; it reads
    ``(Z_1s - omega M_1c) U_0 - omega M_0 U_1c + Z_0 U_1s = I_1s`` (docs/errata.md, entry
    ``eq-3.3``).  The system is solved by Cramer's rule, so ``Z_1s = 0`` (zero amplitude)
    needs no special case.  The first row keeps ``2 I_0`` (a model with a force of non-zero
    mean), which adds ``2 I_0 (Z_0^2 + omega^2 M_0^2)`` to the numerator of ``U_0``.

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Eqs. 3.3-3.5.
    """
    Z0, Z1s, M0, M1s, I1c, I1s = (
        moments.Z0, moments.Z1s, moments.M0, moments.M1s, moments.I1c, moments.I1s,
    )
    I0 = moments.I0
    wM0, wM1s = omega * M0, omega * M1s
    # Numerators and determinant are quadratic and cubic in (Z, omega M): both are divided
    # by s^2, s = max(|Z_0|, |omega M_0|), with the ratios z = Z/s, m = omega M/s and
    # i = I/s formed first, so that nothing overflows or underflows for R up to ~1e300.
    s = np.maximum(np.abs(Z0), np.abs(wM0))
    inverse = 1 / s
    if np.ndim(inverse):
        inverse[s == 0] = 1.0
    elif s == 0:
        inverse = 1.0
    z, zs, m, ms, i1c, i1s = (v * inverse for v in (Z0, Z1s, wM0, wM1s, I1c, I1s))
    zz_mm = z * z + m * m
    inverse_determinant = 1 / (Z0 * (2 * zz_mm - zs * zs) - (m * ms) * Z1s)
    in_phase = z * i1s + m * i1c
    quadrature = z * i1c - m * i1s
    two_Z0 = 2 * Z0
    if np.ndim(I0) == 0 and I0 == 0:  # the paper's models (Eq. 3.4): no I_0 terms
        U0 = (-Z1s * in_phase) * inverse_determinant
        U1c = (two_Z0 * quadrature + Z1s * (ms * i1s - zs * i1c)) * inverse_determinant
        U1s = (two_Z0 * in_phase) * inverse_determinant
        return U0, U1c, U1s
    two_I0 = 2 * I0
    U0 = (-Z1s * in_phase + two_I0 * zz_mm) * inverse_determinant
    U1c = (two_Z0 * quadrature + Z1s * (ms * i1s - zs * i1c)
           + two_I0 * (zs * m - z * ms)) * inverse_determinant
    U1s = (two_Z0 * in_phase - two_I0 * (z * zs + m * ms)) * inverse_determinant
    return U0, U1c, U1s


#: Densities below the smallest normal double are scaled up by this power of two (exact)
#: to compute the ``R``-independent ``A, B, C``: a subnormal density carries few digits,
#: and the masses formed from it fewer (``A`` was 116.437 at ``R = 1e-320`` for 116.409).
_LIFT = 2.0**600


def _subnormal_density(swimmer: Swimmer):
    """Where a density of the (flat) swimmer is subnormal; ``None`` where none is (found
    from the smallest density, then the smallest positive one: cheaper tests than the full
    mask)."""
    tiny = np.finfo(float).tiny
    densities = (swimmer.rho, swimmer.rho_a, swimmer.rho_b)
    if all(x.min(initial=np.inf) >= tiny or np.min(x, where=x > 0, initial=np.inf) >= tiny
           for x in densities):
        return None
    return np.logical_or.reduce([(x > 0) & (x < tiny) for x in densities])


def _lifted(swimmer: Swimmer) -> Swimmer:
    """The swimmer with its three densities times :data:`_LIFT`: the same ``xi, delta,
    eps, sigma_a, sigma_b`` exactly (a power of two), ``R`` normal."""
    return Swimmer(a=swimmer.a, b=swimmer.b, d=swimmer.d, f=swimmer.f, eta=swimmer.eta,
                   rho=swimmer.rho * _LIFT, rho_a=swimmer.rho_a * _LIFT,
                   rho_b=swimmer.rho_b * _LIFT, omega=swimmer.omega)


def _at_unit_R(swimmer: Swimmer) -> Swimmer:
    """The swimmer's groups ``xi, delta, eps, sigma_a, sigma_b`` at ``R = 1`` in units
    ``a = omega = eta = rho = 1`` (the ``R``-independent ``A, B, C`` of Eq. 4.5 from it)."""
    return Swimmer(a=1.0, b=swimmer.xi, d=swimmer.delta, f=swimmer.eps, eta=1.0, rho=1.0,
                   rho_a=swimmer.sigma_a, rho_b=swimmer.sigma_b, omega=1.0)


#: Phase samples per block of the quadrature route (points x samples; its temporaries are
#: ``samples`` times larger a point than the closed forms').
QUADRATURE_BLOCK = 4096 * 16


@register_method
@dataclasses.dataclass(frozen=True)
class FirstHarmonic(Method):
    """The paper's first-harmonic approximation ``V^(1)`` (Eqs. 3.3-3.5, 4.3).

    ``U``, ``Z``, ``M`` and ``I`` are truncated to harmonics 0 and 1.

    Parameters
    ----------
    moments : {"auto", "closed-form", "quadrature"}
        Where the moments come from: the model's closed forms (Eqs. 3.6-3.19 for the paper's
        models; fast), quadrature over a period (any model; exact to rounding), or ``auto``:
        closed forms where the model has them, else quadrature.
    samples : int
        Quadrature points (``moments="quadrature"`` or a model without closed forms),
        ``>= 8``.

    Notes
    -----
    The solution carries the scaling form ``V^(1) = A R/(B + C R^2)`` (``A, B, C``, ``R_x``,
    ``V_x``, half width; Eqs. 4.5-4.7) for the paper's models, whose moments scale as
    Eq. 4.1; a model whose coefficients depend on the frequency otherwise has none.
    Statuses: ``NO_INERTIA`` where ``omega M_0`` is below rounding of ``Z_0``, ``NO_MAXIMUM``
    where ``C <= 0``.  The error estimate is NaN: ``V^(1)`` is an approximation, not a
    discretization of Eq. 2.5.

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Secs. III and IV.
    """

    name: ClassVar[str] = "first-harmonic"
    max_chunk_points: ClassVar[int] = 65536
    moments: str = "auto"
    samples: int = 256

    def bytes_per_point(self) -> int:
        """Elementwise, about 180 B a point (measured): 256."""
        return 256

    def __post_init__(self) -> None:
        if self.moments not in MOMENT_ROUTES:
            raise ParameterError(f"moments = {self.moments!r} is not known; allowed: "
                                 f"{', '.join(MOMENT_ROUTES)}")
        if isinstance(self.samples, bool) or not isinstance(self.samples, (int, np.integer)) \
                or self.samples < 8:
            raise ParameterError(f"samples = {self.samples!r} is not allowed; it must be an "
                                 "integer >= 8")

    def route(self, model: Model) -> str:
        """``closed-form`` or ``quadrature``: what this method uses for ``model``."""
        if self.moments == "auto":
            return "closed-form" if model.has_closed_form_moments else "quadrature"
        return self.moments

    def solve(self, swimmer: Swimmer, model: Model) -> Solution:
        route = self.route(model)
        if route == "closed-form":
            def moment_function(part):
                return closed_form_moments(part, model)
        else:
            def moment_function(part):
                return quadrature_moments(part, model, self.samples)
        shape = swimmer.shape
        flat = swimmer.flat()
        size = flat.a.size
        scaled = model.paper_model
        # Blocks of BLOCK points: no full-size temporaries (each would be a fresh allocation,
        # page-faulted anew), outputs written in place.
        names = ("V", "A", "B", "C", "root_C") + MOMENT_NAMES
        out = {name: np.empty(size) for name in names}
        # the harmonics 0 and 1 of U, written block by block (no full-size stack at the end)
        coefficients = np.empty((size, 2), dtype=complex)
        status = np.zeros(size, dtype=np.int64)
        block = BLOCK if route == "closed-form" else max(1, QUADRATURE_BLOCK // max(self.samples, 16))
        for start in range(0, size, block):
            part = flat[start:start + block]
            values = moment_function(part)
            # a field constant over the block (a = eta = omega = 1 of Swimmer.from_groups)
            # enters as a scalar: the operations on it alone cost nothing
            omega, a, eta = (constant_or_array(x) for x in (part.omega, part.a, part.eta))
            U0, U1c, U1s = first_harmonic_coefficients(values, omega)
            unit = a * omega
            where = slice(start, start + block)
            V = out["V"][where]
            np.divide(U0, unit, out=V)
            V += 0.0  # no -0 in a table (eps = 0)
            c1 = coefficients[where, 1]
            np.divide(U1c, 2 * unit, out=c1.real)
            np.divide(U1s, -2 * unit, out=c1.imag)
            code = status[where]
            # no inertia: omega M_0 below rounding of Z_0 (quasi-static)
            code[np.abs(omega * values.M0) <= _EPS * np.abs(values.Z0)] |= _NO_INERTIA
            if scaled:
                R = part.R if np.ndim(a) + np.ndim(eta) + np.ndim(omega) else part.rho * (
                    a * a * omega / eta)
                scaling = scaling_terms(values, omega, a, eta, R)
                finite = np.isfinite(scaling.A) & np.isfinite(scaling.B) & np.isfinite(scaling.C)
                subnormal = _subnormal_density(part)
                if subnormal is not None:  # A, B, C and V from densities that carry their digits
                    lifted = _lifted(part[subnormal])
                    exact = scaling_form(moment_function(lifted), lifted)
                    for name in ("A", "B", "C", "root_C"):
                        getattr(scaling, name)[subnormal] = getattr(exact, name)
                    V[subnormal] = exact.velocity(part.R[subnormal])
                    finite = (np.isfinite(scaling.A) & np.isfinite(scaling.B)
                              & np.isfinite(scaling.C))
                # A, B, C do not depend on R: where the given units put them out of range
                # (R = 1e308 from a tiny eta: (eta a)^3 underflows) they come from the same
                # groups at R = 1, and V from them (Eq. 4.5 holds for the paper's models)
                if not finite.all():
                    lost = ~finite & (part.rho > 0) & np.isfinite(R)
                    if lost.any():
                        groups = _at_unit_R(part[lost])
                        exact = scaling_form(moment_function(groups), groups)
                        for name in ("A", "B", "C", "root_C"):
                            getattr(scaling, name)[lost] = getattr(exact, name)
                        V[lost] = exact.velocity(part.R[lost]) + 0.0
                        finite = (np.isfinite(scaling.A) & np.isfinite(scaling.B)
                                  & np.isfinite(scaling.C))
                for name in ("A", "B", "C", "root_C"):
                    out[name][where] = getattr(scaling, name)
                # no maximum over R where C <= 0; A and C are NaN at R = 0 (no fluid inertia)
                no_maximum = (scaling.C <= 0) | (part.rho == 0)
                code[no_maximum] |= _NO_MAXIMUM
                code[~(finite | no_maximum)] |= _NON_FINITE
            for name in MOMENT_NAMES:
                out[name][where] = getattr(values, name)  # I0 may be a scalar 0
        full = {name: value.reshape(shape) for name, value in out.items()}
        coefficients[:, 0] = out["V"]  # after the lift below rounding: the final V
        coefficients = coefficients.reshape(shape + (2,))
        moments = Moments(**{name: full[name] for name in MOMENT_NAMES})
        scaling = ScalingForm(A=full["A"], B=full["B"], C=full["C"],
                              root_C=full["root_C"]) if scaled else None
        status = status.reshape(shape)
        return Solution(
            V=full["V"],
            model=model,
            method=self.name,
            harmonics=1,
            coefficients=coefficients,
            error_estimate=np.full(shape, np.nan),
            status=status,
            swimmer=swimmer,
            options={**self.options(), "moments": route},
            scaling=scaling,
            moments=moments,
        )

