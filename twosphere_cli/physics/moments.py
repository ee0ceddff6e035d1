"""Fourier moments of friction, mass and impetus over one stroke period (Secs. III and IV).

For the first-harmonic approximation the time-dependent coefficients of Eq. 2.5 enter only
through their mean and first-harmonic moments,

    Z(t) = Z_0 + Z_1s sin(omega t) + ...,     M(t) = M_0 + M_1s sin(omega t) + ...,
    I(t) = I_1c cos(omega t) + I_1s sin(omega t) + ...

(``Z_1c = M_1c = 0`` for every model whose ``Z`` and ``M`` are functions of
``x(t) = d + f sin(omega t)``; ``I_0 = 0`` in the paper's models, Eq. 3.4, but a model may
add a force of non-zero mean).  They are computed two independent ways:

* the paper's closed forms, Eqs. 3.6-3.19 (partial fractions over the sixth roots of
  unity ``w_j``, Eqs. 3.11-3.12), in :func:`oseen_closed_form_moments`, from the sphere
  masses (the paper's models differ only in them and in the dipole);
* quadrature over one period of a model's ``Z(t)``, ``M(t)`` and ``I(t)``
  (:meth:`~twosphere_cli.physics.models.Model.coefficients`; the trapezoidal rule / FFT
  is exact to rounding for these analytic periodic functions), in
  :func:`quadrature_moments`, for every model.

The closed forms are rewritten where the printed form cancels catastrophically at small
amplitude ``f`` (the rewritings are algebraically identical; see :func:`_fused_moments`).
At ``f = 0`` every first-harmonic moment is zero, its limit.  This module knows no model
registry: the functions that need a model take the :class:`Model` object (``models``
imports this module, not the other way round).

References
----------
.. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
   swimmer", arXiv:2206.05272 (2022), Secs. III and IV.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import UserError
from .parameters import Swimmer

__all__ = [
    "Moments",
    "closed_form_moments",
    "oseen_closed_form_moments",
    "quadrature_moments",
    "phase_grid",
    "fourier_coefficients",
    "sample_coefficients",
    "mean_of_impetus",
    "constant_or_array",
]

@dataclasses.dataclass(frozen=True)
class Moments:
    """Mean and first-harmonic moments of ``Z``, ``M`` and ``I`` (dimensional).

    In the paper's models ``I1c`` is the friction part ``I_1cf`` and ``I1s`` the mass part
    ``I_1sm`` (the other two parts vanish, Sec. III), and the mean impetus ``I0`` is zero
    (Eq. 3.4); another model may have ``I0 != 0`` (a force of non-zero mean).
    """

    Z0: np.ndarray
    Z1s: np.ndarray
    M0: np.ndarray
    M1s: np.ndarray
    I1c: np.ndarray
    I1s: np.ndarray
    I0: np.ndarray = 0.0


# --------------------------------------------------------------------------- collections
def closed_form_moments(swimmer: Swimmer, model) -> Moments:
    """All first-harmonic moments from the model's closed forms (Eqs. 3.6-3.19).

    Parameters
    ----------
    swimmer : Swimmer
    model : Model
        A model object with closed-form moments (:meth:`Model.closed_form_moments`; the
        paper's three models have them; resolve a name with
        :func:`~twosphere_cli.physics.models.get_model`).

    Raises
    ------
    UserError
        (a ``ValueError``) naming the model if it has no closed forms; use
        :func:`quadrature_moments`.
    """
    moments = model.closed_form_moments(swimmer)
    if moments is None:
        raise UserError(f"model {model.name!r} has no closed-form moments; use "
                        "moments='quadrature' (exact to rounding)")
    return moments


def oseen_closed_form_moments(swimmer: Swimmer, masses, dipole: bool) -> Moments:
    """The paper's closed forms (Eqs. 3.6-3.19) for sphere masses ``masses = (m1, m2)``
    (Eqs. 2.3, 2.4), with or without the dipolar interaction (Eqs. 3.14-3.19).

    Fused so that the square roots are shared and the dipole root sums run in real
    arithmetic (:func:`_fused_moments`); tested against quadrature and against the
    one-function-per-moment complex forms of ``tests/moment_reference.py``.  Evaluated in
    blocks of :data:`BLOCK` points.
    """
    shape = swimmer.shape
    flat = swimmer.flat()
    size = flat.a.size
    m1, m2 = (np.broadcast_to(m, shape).reshape(-1) for m in masses)

    def block(part, where):
        count = part.a.size
        # a field constant over the block (a broadcast scalar: a = eta = omega = 1 of
        # Swimmer.from_groups) enters as a scalar, so that the operations on it alone (a^3,
        # sqrt(a), pi eta) cost nothing; the same values, the same arithmetic
        fields = [constant_or_array(np.broadcast_to(getattr(part, name), (count,)))
                  for name in _MOMENT_FIELDS]
        values = _fused_moments(*fields, m1=constant_or_array(m1[where]),
                                m2=constant_or_array(m2[where]), dipole=dipole)
        return tuple(v if np.shape(v) == (count,) else np.full(count, v) for v in values)

    if size <= BLOCK:
        return Moments(*(v.reshape(shape) for v in block(flat, slice(None))))
    out = [np.empty(size) for _ in range(6)]
    for start in range(0, size, BLOCK):
        part = slice(start, start + BLOCK)
        for target, value in zip(out, block(flat[part], part)):
            target[part] = value
    return Moments(*(v.reshape(shape) for v in out))


def constant_or_array(values: np.ndarray):
    """``values`` (1-D), or its one value where it is a broadcast scalar (stride 0)."""
    if values.size and values.strides == (0,):
        return values[0]
    return values


#: Points per block of :func:`closed_form_moments` and of the first-harmonic solver: long
#: numpy calls (each of its ~130 operations costs a call's overhead; blocks of 4096 ran at
#: 0.8x the points/s of 16384), yet the arrays of one operation (128 KiB each) within the
#: 512 KiB L2 cache: 16384 ran the first-harmonic solve at 1.03-1.07x the points/s of 32768
#: and 8192 at 0.97x (issue 24, alternating in one process, one core).
BLOCK = 16384

_MOMENT_FIELDS = ("a", "b", "d", "f", "eta", "rho", "omega")

_SQRT3 = np.sqrt(3)


def _fused_moments(a, b, d, f, eta, rho, omega, *, m1, m2, dipole):
    """``Z0, Z1s, M0, M1s, I1c, I1s`` of flat parameter arrays with sphere masses ``m1, m2``
    (see :func:`oseen_closed_form_moments`): Eqs. 3.6-3.19.

    Notes
    -----
    Friction (Eqs. 3.6-3.10), with ``X_pm = 2d +- 3s``, ``s = sqrt(ab)``,
    ``q_pm = sqrt(X_pm^2 - 4f^2)``, ``e_pm = 1/(X_pm + q_pm)``, ``(alpha +- beta)^2 = a + b +- 2s``:

        Z_0  = 3 pi eta [2(a+b) - 3s ((a+b+2s)/q_+ - (a+b-2s)/q_-)]
        Z_1s = 36 pi eta s f [(a+b+2s) e_+/q_+ - (a+b-2s) e_-/q_-]
        I_1c = 3 pi eta omega f (a-b) [1 - 3s (e_+ - e_-)]

    Eq. 3.8's bracket ``(alpha+beta)^2 X_+/q_+ - (alpha-beta)^2 X_-/q_- - 4 alpha beta`` is
    ``O(f^2)`` and cancels at small ``f``; with ``(alpha+beta)^2 - (alpha-beta)^2 = 4 alpha
    beta`` it is ``sum +- (alpha +- beta)^2 h(4f^2/X_pm^2)``, ``h(u) = 1/sqrt(1-u) - 1 =
    4f^2 e/q``, which needs no division by ``f`` (``Z_1s = 0`` exactly at ``f = 0``).
    Eq. 3.10 is rewritten with ``q - X = -4f^2/(q + X)`` likewise.

    Dipole sums (Eqs. 3.14, 3.17, 3.19 over the sixth roots of unity ``w_j``, in conjugate
    pairs with ``w_3 = -1``, ``w_6 = 1`` real; ``Q = [x - W]/f`` as ``f/(x + W)`` and
    ``x/W - 1`` as ``f Q/W``, without their cancellation): for the complex roots
    ``x = x_r + i x_i``,
    ``x^2 - f^2 = p + i q`` with ``p > 0`` for non-overlapping spheres, so the principal root
    is ``W = W_r + i W_i``, ``W_r = sqrt((|x^2 - f^2| + p)/2)``, ``W_i = q/(2 W_r)``, without
    cancellation; ``1/(x + W) = (u - iv)/(u^2 + v^2)`` with ``u + iv = x + W``.  The mass sine
    sum is divided by ``f`` analytically (``M_1s = 0`` exactly at ``f = 0``).
    """
    root_a, root_b = np.sqrt(a), np.sqrt(b)  # sqrt(a) a scalar in the units a = 1
    s = root_a * root_b
    ab = a + b
    f2 = f * f
    four_f2 = 4 * f2
    two_d = 2 * d
    three_s = 3 * s
    x_plus = two_d + three_s
    x_minus = two_d - three_s
    q_plus = np.sqrt(x_plus * x_plus - four_f2)
    q_minus = np.sqrt(x_minus * x_minus - four_f2)
    e_plus = 1 / (x_plus + q_plus)
    e_minus = 1 / (x_minus + q_minus)
    two_s = 2 * s
    c_plus = (ab + two_s) / q_plus
    c_minus = (ab - two_s) / q_minus
    pi_eta = np.pi * eta
    Z0 = 3 * pi_eta * (2 * ab - three_s * (c_plus - c_minus))
    Z1s = (36 * pi_eta) * (s * f) * (c_plus * e_plus - c_minus * e_minus)
    I1c = (3 * pi_eta * omega) * (f * (a - b)) * (1 - three_s * (e_plus - e_minus))
    M0 = m1 + m2
    omega2 = omega * omega
    I1s = (-0.5 * omega2) * ((m1 - m2) * f)
    if not dipole:
        return Z0, Z1s, M0, np.zeros_like(M0), I1c, I1s
    a15, b15 = a * root_a, b * root_b
    c_odd = (a15 - b15) ** 2
    c_even = (a15 + b15) ** 2
    # Real roots w_3 = -1 (c_odd) and w_6 = 1 (c_even): x = d -+ s, W = sqrt(x^2 - f^2);
    # the terms Re(w/(x + W)), Re(w/W), Re(w/((x + W) W)) of each sum.
    r3, iW3 = _real_root_terms(d - s, f)
    r6, iW6 = _real_root_terms(d + s, f)
    # Complex roots w_1 = (1 + i sqrt3)/2 (c_odd) and w_2 = (-1 + i sqrt3)/2 (c_even), each
    # with its conjugate (weight 2, folded into 2 w = +-1 + i sqrt3): x = d +- s/2 + i x_i,
    # x_i = sqrt3 s/2 shared.  With 1/(x + W) = R - iI and 1/W = G - iH the three terms
    # are +-R + sqrt3 I,  +-G + sqrt3 H,  +-(RG - IH) + sqrt3 (RH + IG).
    half_s = 0.5 * s
    xi = _SQRT3 * half_s
    xi2_f2 = xi * xi + f2
    R1, I1, G1, H1 = _complex_root_terms(d + half_s, xi, xi2_f2)
    R2, I2, G2, H2 = _complex_root_terms(d - half_s, xi, xi2_f2)
    # the sums without their common factors f (impetus and sine sums) and rho_s
    impetus_sum = (r6 - r3) + (R1 - R2) + _SQRT3 * (I1 + I2)
    odd_mass = (G1 - iW3) + _SQRT3 * H1
    even_mass = (iW6 - G2) + _SQRT3 * H2
    odd_sine = (R1 * G1 - I1 * H1) - r3 * iW3 + _SQRT3 * (R1 * H1 + I1 * G1)
    even_sine = r6 * iW6 - (R2 * G2 - I2 * H2) + _SQRT3 * (R2 * H2 + I2 * G2)
    rho_s = (np.pi / 3) * rho * s
    M0 = M0 - rho_s * (c_odd * odd_mass + c_even * even_mass)
    M1s = (2 * rho_s) * f * (c_odd * odd_sine + c_even * even_sine)
    I1s = I1s + (rho_s * omega2) * (a * a * a - b * b * b) * (f * impetus_sum)
    return Z0, Z1s, M0, M1s, I1c, I1s


def _real_root_terms(x, f):
    """``1/(x + W)`` and ``1/W``, ``W = sqrt(x^2 - f^2)``, for a real root of the dipole sums
    (``x > f`` for non-overlapping spheres)."""
    W = np.sqrt((x - f) * (x + f))
    return 1 / (x + W), 1 / W


def _complex_root_terms(xr, xi, xi2_f2):
    """``R, I, G, H`` with ``1/(x + W) = R - iI`` and ``1/W = G - iH`` for the complex root
    ``x = xr + i xi`` of the dipole sums, ``W = sqrt(x^2 - f^2)`` the principal root
    (``xi2_f2 = xi^2 + f^2``; see :func:`_fused_moments`)."""
    p = xr * xr - xi2_f2  # Re(x^2 - f^2) > 0 for non-overlapping spheres
    half_q = xr * xi  # Im(x^2 - f^2) / 2
    modulus = np.sqrt(p * p + 4 * (half_q * half_q))  # |W|^2
    Wr = np.sqrt(0.5 * (modulus + p))
    Wi = half_q / Wr
    u = xr + Wr
    v = xi + Wi
    D = u * u + v * v
    return u / D, v / D, Wr / modulus, Wi / modulus


def phase_grid(samples: int) -> np.ndarray:
    """Uniform phases ``omega t = 2 pi j / samples``, ``j = 0..samples-1``."""
    return 2 * np.pi * np.arange(samples) / samples


def fourier_coefficients(values, axis: int = -1):
    """One-sided complex Fourier coefficients ``c_k`` of periodic samples.

    For samples of ``g`` on :func:`phase_grid`, ``g(tau) = sum_k c_k exp(i k tau)`` with
    ``c_-k = conj(c_k)``; returns ``c_0 .. c_{n//2}`` (trapezoidal rule, i.e. an FFT).
    """
    values = np.asarray(values)
    return np.fft.rfft(values, axis=axis) / values.shape[axis]


def sample_coefficients(swimmer: Swimmer, model, samples: int, mean_impetus=None):
    """``Z(t)``, ``M(t)`` and ``I(t)`` of Eq. 2.5 on :func:`phase_grid` (trailing axis) of
    a :class:`Model` object.

    The phase grid's sines and cosines are computed once and shared by all parameter points
    and by the three functions (:meth:`Model.coefficients`).  ``mean_impetus``: the model's
    :meth:`Model.mean_impetus` of ``swimmer`` if the caller has it (not computed again).
    """
    options = {} if mean_impetus is None else {
        "mean_impetus": np.asarray(mean_impetus)[..., None]}
    return model.coefficients(phase_grid(samples), swimmer.expand(), **options)


def mean_of_impetus(model, swimmer: Swimmer, drive, exact=None) -> np.ndarray:
    """The period mean of the impetus: the model's exact value
    (:meth:`Model.mean_impetus`, or ``exact`` if the caller has it) where it has one, else
    the mean of the samples ``drive`` (trailing axis; the trapezoidal rule, exact to
    rounding)."""
    if exact is None:
        exact = model.mean_impetus(swimmer)
    return np.mean(drive, axis=-1) if exact is None else np.broadcast_to(exact, swimmer.shape)


def quadrature_moments(swimmer: Swimmer, model, samples: int = 256) -> Moments:
    """All first-harmonic moments by quadrature of ``Z(t)``, ``M(t)``, ``I(t)`` over a period.

    Independent of the closed forms: it samples the model's coefficient functions
    (:meth:`Model.coefficients`; Eqs. 2.9, 2.10 and 2.11-2.14 in the paper's models)
    directly.  ``samples`` points of the trapezoidal rule converge exponentially; 256
    reach rounding even for touching spheres.  Works for every model, including a mean
    impetus ``I0 != 0``.  ``model``: a :class:`Model` object.
    """
    exact_mean = model.mean_impetus(swimmer)
    friction, mass, drive = sample_coefficients(swimmer, model, samples, exact_mean)
    cz, cm, ci = (fourier_coefficients(v) for v in (friction, mass, drive))
    return Moments(
        Z0=cz[..., 0].real,
        Z1s=-2 * cz[..., 1].imag,
        M0=cm[..., 0].real,
        M1s=-2 * cm[..., 1].imag,
        I1c=2 * ci[..., 1].real,
        I1s=-2 * ci[..., 1].imag,
        I0=mean_of_impetus(model, swimmer, drive, exact_mean),
    )
