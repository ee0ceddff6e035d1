"""The first-harmonic approximation ``V^(1)`` (Sec. III, Eqs. 3.3-3.5 and 4.3)."""

from __future__ import annotations

import numpy as np

from ..params import Swimmer
from ..physics.moments import BLOCK, Moments, closed_form_moments, quadrature_moments
from .result import ScalingForm, Solution, flat_view, scaling_form

__all__ = ["solve_first_harmonic", "first_harmonic_coefficients"]

MOMENT_NAMES = ("Z0", "Z1s", "M0", "M1s", "I1c", "I1s")


def first_harmonic_coefficients(moments, omega):
    """Solve the three linear equations of Eq. 3.3 for ``U_0, U_1c, U_1s``.

    Parameters
    ----------
    moments : Moments
        ``Z_0, Z_1s, M_0, M_1s, I_1c, I_1s`` (with ``Z_1c = M_1c = I_0 = 0``, Eq. 3.4).
    omega : array_like
        Angular frequency.

    Returns
    -------
    U0, U1c, U1s : numpy.ndarray
        In the units of the moments' ``I/Z``.  ``U0`` is Eq. 3.5.

    Notes
    -----
    Eq. 3.3 as printed lacks a parenthesis in its third line; it reads
    ``(Z_1s - omega M_1c) U_0 - omega M_0 U_1c + Z_0 U_1s = I_1s`` (SPEC section 5.7).  The
    system is solved by Cramer's rule, so ``Z_1s = 0`` (zero amplitude) needs no special
    case.
    """
    Z0, Z1s, M0, M1s, I1c, I1s = (
        moments.Z0, moments.Z1s, moments.M0, moments.M1s, moments.I1c, moments.I1s,
    )
    wM0, wM1s = omega * M0, omega * M1s
    determinant = 2 * Z0**3 - Z0 * Z1s**2 + 2 * wM0**2 * Z0 - wM0 * wM1s * Z1s
    U0 = -Z1s * (Z0 * I1s + wM0 * I1c) / determinant
    U1c = (2 * Z0 * (Z0 * I1c - wM0 * I1s) + Z1s * (wM1s * I1s - Z1s * I1c)) / determinant
    U1s = 2 * Z0 * (Z0 * I1s + wM0 * I1c) / determinant
    return U0, U1c, U1s


def solve_first_harmonic(swimmer: Swimmer, model: str, *, moments: str = "closed-form",
                         samples: int = 256) -> Solution:
    """Mean swimming velocity in first-harmonic approximation (Eqs. 3.5, 4.3).

    ``U``, ``Z``, ``M`` and ``I`` are truncated to harmonics 0 and 1 (SPEC section 3.1).

    Parameters
    ----------
    swimmer : Swimmer
    model : str
    moments : {"closed-form", "quadrature"}
        The paper's closed forms (Eqs. 3.6-3.19, fast) or quadrature over a period.
    samples : int
        Quadrature points when ``moments="quadrature"``.

    Returns
    -------
    Solution
        With ``scaling`` (``A, B, C``, ``R_x``, ``V_x``, half width; Eqs. 4.5-4.7) and the
        moments.
    """
    if moments == "closed-form":
        moment_function = closed_form_moments
    elif moments == "quadrature":
        def moment_function(part, model):
            return quadrature_moments(part, model, samples)
    else:
        raise ValueError(f"moments = {moments!r} is not known; allowed: closed-form, quadrature")
    shape = swimmer.shape
    flat = flat_view(swimmer)
    size = flat.a.size
    # Blocks of cache size: no full-size temporaries (each would be a fresh allocation,
    # page-faulted anew), outputs written in place.
    names = ("V", "c1", "A", "B", "C") + MOMENT_NAMES
    out = {name: np.empty(size, dtype=complex if name == "c1" else float) for name in names}
    block = BLOCK if moments == "closed-form" else max(1, BLOCK * 16 // max(samples, 16))
    for start in range(0, size, block):
        part = flat[start:start + block]
        values = moment_function(part, model)
        U0, U1c, U1s = first_harmonic_coefficients(values, part.omega)
        scaling = scaling_form(values, part)
        unit = part.a * part.omega
        where = slice(start, start + block)
        out["V"][where] = U0 / unit
        c1 = out["c1"][where]
        c1.real = U1c / 2 / unit
        c1.imag = -U1s / 2 / unit
        for name in ("A", "B", "C"):
            out[name][where] = getattr(scaling, name)
        for name in MOMENT_NAMES:
            out[name][where] = getattr(values, name)
    full = {name: value.reshape(shape) for name, value in out.items()}
    coefficients = np.stack([full["V"] + 0j, full["c1"]], axis=-1)
    return Solution(
        V=full["V"],
        model=model,
        method="first-harmonic",
        harmonics=1,
        coefficients=coefficients,
        error_estimate=np.full(shape, np.nan),
        swimmer=swimmer,
        scaling=ScalingForm(A=full["A"], B=full["B"], C=full["C"]),
        moments=Moments(**{name: full[name] for name in MOMENT_NAMES}),
    )
