"""Fourier moments of friction, mass and impetus over one stroke period (Secs. III and IV).

For the first-harmonic approximation the time-dependent coefficients of Eq. 2.5 enter only
through their mean and first-harmonic moments,

    Z(t) = Z_0 + Z_1s sin(omega t) + ...,     M(t) = M_0 + M_1s sin(omega t) + ...,
    I(t) = I_1c cos(omega t) + I_1s sin(omega t) + ...

(``Z_1c = M_1c = 0`` for every model whose ``Z`` and ``M`` are functions of
``x(t) = d + f sin(omega t)``; ``I_0 = 0`` in the paper's models, Eq. 3.4, but a model may
add a force of non-zero mean).  They are computed two independent ways:

* the paper's closed forms, Eqs. 3.6-3.19 (partial fractions over the sixth roots of
  unity ``w_j``, Eqs. 3.11-3.12), in :func:`closed_form_moments`, for the paper's models;
* quadrature over one period of the model's ``Z(t)``, ``M(t)`` and ``I(t)``
  (:meth:`~twosphere_cli.physics.models.Model.coefficients`; the trapezoidal rule / FFT
  is exact to rounding for these analytic periodic functions), in
  :func:`quadrature_moments`, for every model.

The closed forms are rewritten where the printed form cancels catastrophically at small
amplitude ``f`` (the rewritings are algebraically identical; see each Notes section).  At
``f = 0`` every first-harmonic moment is zero, its limit.

References
----------
.. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
   swimmer", arXiv:2206.05272 (2022), Secs. III and IV.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import UserError
from ..params import Swimmer
from .models import Model, OseenModel, get_model

__all__ = [
    "Moments",
    "paper_model",
    "ScaledMoments",
    "mean_friction",
    "friction_sine_moment",
    "impetus_cosine_moment",
    "dipole_impetus_moment",
    "impetus_sine_moment",
    "interaction_mass",
    "mean_mass",
    "mass_sine_moment",
    "closed_form_moments",
    "oseen_closed_form_moments",
    "quadrature_moments",
    "scaled_moments",
    "phase_grid",
    "fourier_coefficients",
    "sample_coefficients",
]

#: Sixth roots of unity ``w_j = exp(2 j pi i / 6)``, ``j = 1..6`` (Eq. 3.11).
ROOTS = np.exp(2j * np.pi * np.arange(1, 7) / 6)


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


@dataclasses.dataclass(frozen=True)
class ScaledMoments:
    """The dimensionless moments of Eqs. 4.1-4.2, functions of ``xi, delta, eps`` only.

    ``Z_0 = eta a z0``, ``Z_1s = eta a z1s``, ``M_0int = rho a^3 m0i``, ``M_1s = rho a^3 m1s``
    (dipole interaction), ``I_1cf = eta omega a^2 j1cf`` and the interaction part of
    ``I_1sm = -f (m1* - m2*) omega^2 / 2 + R eta omega a^2 j1sm``.
    """

    z0: np.ndarray
    z1s: np.ndarray
    m0i: np.ndarray
    m1s: np.ndarray
    j1cf: np.ndarray
    j1sm: np.ndarray


# --------------------------------------------------------------------------- helpers
def paper_model(model, what: str = "the closed forms of Secs. III-VI") -> OseenModel:
    """The :class:`~twosphere_cli.physics.models.OseenModel` named by ``model``, or a
    :class:`~twosphere_cli.errors.UserError` (a ``ValueError``) naming the model if it is
    not one of the paper's models (``what`` says what needs it)."""
    resolved = get_model(model)
    if not resolved.paper_model:
        raise UserError(f"model {resolved.name!r} is not one of the paper's models "
                        f"(oseen, oseen-star, oseen-dipole): {what} do not apply to it")
    return resolved


def _excess_inverse_sqrt(u):
    """``1/sqrt(1 - u) - 1`` without cancellation at small ``u`` (real or complex)."""
    root = np.sqrt(1 - u)
    return u / (root * (1 + root))


def _safe_amplitude(swimmer: Swimmer):
    """``(f, moving)``: ``f`` with zeros replaced by a harmless value, and ``f > 0``."""
    moving = swimmer.f > 0
    gap = swimmer.d - swimmer.a - swimmer.b
    return np.where(moving, swimmer.f, 0.5 * gap), moving


def _friction_roots(swimmer: Swimmer, f):
    """``X_pm = 2d +- 3 sqrt(ab)`` and ``q_pm = sqrt(X_pm^2 - 4 f^2)`` (Eq. 3.7)."""
    s = np.sqrt(swimmer.a * swimmer.b)
    x_plus, x_minus = 2 * swimmer.d + 3 * s, 2 * swimmer.d - 3 * s
    return x_plus, x_minus, np.sqrt(x_plus**2 - 4 * f**2), np.sqrt(x_minus**2 - 4 * f**2)


# --------------------------------------------------------------------------- friction
def mean_friction(swimmer: Swimmer):
    """Mean friction coefficient ``Z_0`` (Eq. 3.6).

    ``Z_0 = 3 pi eta [2(a + b) - 3 alpha beta (alpha + beta)^2 / q_+ +
    3 alpha beta (alpha - beta)^2 / q_-]`` with ``alpha = sqrt(a)``, ``beta = sqrt(b)`` and
    ``q_pm`` of Eq. 3.7.
    """
    alpha, beta = np.sqrt(swimmer.a), np.sqrt(swimmer.b)
    _, _, q_plus, q_minus = _friction_roots(swimmer, swimmer.f)
    s = alpha * beta
    return 3 * np.pi * swimmer.eta * (
        2 * (swimmer.a + swimmer.b)
        - 3 * s * (alpha + beta) ** 2 / q_plus
        + 3 * s * (alpha - beta) ** 2 / q_minus
    )


def friction_sine_moment(swimmer: Swimmer):
    """First sine moment ``Z_1s`` of the friction coefficient (Eq. 3.8).

    Notes
    -----
    Eq. 3.8's bracket ``(alpha+beta)^2 X_+/q_+ - (alpha-beta)^2 X_-/q_- - 4 alpha beta``
    (``X_pm = 2d +- 3 alpha beta``) is ``O(f^2)`` but cancels to rounding at small ``f``.
    Since ``(alpha+beta)^2 - (alpha-beta)^2 = 4 alpha beta`` it equals
    ``(alpha+beta)^2 h(4f^2/X_+^2) - (alpha-beta)^2 h(4f^2/X_-^2)`` with
    ``h(u) = 1/sqrt(1-u) - 1``, which is evaluated without cancellation.
    """
    f, moving = _safe_amplitude(swimmer)
    alpha, beta = np.sqrt(swimmer.a), np.sqrt(swimmer.b)
    x_plus, x_minus, _, _ = _friction_roots(swimmer, f)
    bracket = (alpha + beta) ** 2 * _excess_inverse_sqrt(4 * f**2 / x_plus**2) - (
        alpha - beta
    ) ** 2 * _excess_inverse_sqrt(4 * f**2 / x_minus**2)
    return np.where(moving, 9 * np.pi * swimmer.eta * alpha * beta * (bracket / f), 0.0)


# --------------------------------------------------------------------------- impetus
def impetus_cosine_moment(swimmer: Swimmer):
    """Cosine moment ``I_1c = I_1cf`` of the impetus (Eq. 3.10); ``I_1cm = 0``.

    Notes
    -----
    Eq. 3.10, ``3 pi eta omega (a-b) / (4f) [4f^2 - 18ab + 3 sqrt(ab)(q_+ - q_-)]``, cancels at
    small ``f``.  With ``q - X = -4f^2/(q + X)`` it is evaluated as the identical
    ``3 pi eta omega f (a-b) [1 - 3 sqrt(ab) (1/(q_+ + X_+) - 1/(q_- + X_-))]``.
    """
    s = np.sqrt(swimmer.a * swimmer.b)
    x_plus, x_minus, q_plus, q_minus = _friction_roots(swimmer, swimmer.f)
    bracket = 1 - 3 * s * (1 / (q_plus + x_plus) - 1 / (q_minus + x_minus))
    return 3 * np.pi * swimmer.eta * swimmer.omega * swimmer.f * (swimmer.a - swimmer.b) * bracket


def _dipole_sums(swimmer: Swimmer):
    """The three root sums of the dipole moments, Eqs. 3.14, 3.17 and 3.19.

    Returns ``(sum_j w_j Q_j, sum_j c_j w_j / W_j, sum_j c_j w_j h_j)`` with
    ``x_j = d + w_j alpha beta``, ``W_j = sqrt(x_j^2 - f^2)``, ``Q_j = f/(x_j + W_j)``,
    ``c_j = (alpha^3 + (-1)^j beta^3)^2`` and ``h_j = x_j/W_j - 1 = f Q_j / W_j``.

    Notes
    -----
    The roots come in conjugate pairs (``w_5 = conj w_1``, ``w_4 = conj w_2``) with equal
    ``c_j``, and ``w_3 = -1``, ``w_6 = 1`` are real, so each real sum is
    ``2 Re(term_1 + term_2) + term_3 + term_6``: half the complex work of the six terms.
    The forms ``Q = f/(x + W)`` and ``h = f Q / W`` are the printed ``[x - W]/f`` and
    ``x/W - 1`` without their cancellation at small ``f``.
    """
    s = np.sqrt(swimmer.a * swimmer.b)
    d, f = swimmer.d, swimmer.f
    c_odd = (swimmer.a**1.5 - swimmer.b**1.5) ** 2
    c_even = (swimmer.a**1.5 + swimmer.b**1.5) ** 2
    sums = [0.0, 0.0, 0.0]
    # (w_j, c_j, weight): j = 1, 2 complex (counted twice), j = 3, 6 real.
    for root, c, weight in ((ROOTS[0], c_odd, 2.0), (ROOTS[1], c_even, 2.0)):
        x = d + root * s
        W = np.sqrt(x * x - f * f)
        Q = f / (x + W)
        sums[0] = sums[0] + weight * (root * Q).real
        sums[1] = sums[1] + weight * (c * root / W).real
        sums[2] = sums[2] + weight * (c * root * f * Q / W).real
    for root, c in ((-1.0, c_odd), (1.0, c_even)):
        x = d + root * s
        W = np.sqrt(x * x - f * f)
        Q = f / (x + W)
        sums[0] = sums[0] + root * Q
        sums[1] = sums[1] + c * root / W
        sums[2] = sums[2] + c * root * f * Q / W
    return tuple(sums)


def dipole_impetus_moment(swimmer: Swimmer):
    """Dipole-interaction part ``J_1sm`` of the sine moment of the impetus (Eqs. 3.14, 3.15).

    ``J_1sm = pi/3 rho omega^2 alpha beta (alpha^6 - beta^6) sum_j w_j Q(f, d + w_j alpha beta)``
    with ``Q(f, x) = [x - sqrt(x^2 - f^2)]/f``.

    Notes
    -----
    ``Q`` is evaluated as the identical ``f / (x + sqrt(x^2 - f^2))`` (no cancellation at
    small ``f``).  The principal branch of the complex square root is the right one: for
    non-overlapping spheres ``Re x > 0`` and ``x^2 - f^2`` never reaches the negative real
    axis, so ``sqrt(x^2 - f^2) -> x`` continuously as ``f -> 0``.
    """
    return _dipole_impetus(swimmer, _dipole_sums(swimmer)[0])


def _dipole_impetus(swimmer: Swimmer, root_sum):
    s = np.sqrt(swimmer.a * swimmer.b)
    return np.pi / 3 * swimmer.rho * swimmer.omega**2 * s * (swimmer.a**3 - swimmer.b**3) * root_sum


def impetus_sine_moment(swimmer: Swimmer, model="oseen-dipole"):
    """Sine moment ``I_1s = I_1sm`` of the impetus (Eq. 3.13); ``I_1sf = 0``.

    ``I_1sm = -1/2 M_d omega^2 f + J_1sm`` with ``M_d = m1 - m2`` of the model's sphere masses;
    ``J_1sm`` (dipole interaction, :func:`dipole_impetus_moment`) only with the dipole.
    """
    model = paper_model(model)
    m1, m2 = model.sphere_masses(swimmer)
    base = -0.5 * (m1 - m2) * swimmer.omega**2 * swimmer.f
    if model.dipole:
        return base + dipole_impetus_moment(swimmer)
    return base


# --------------------------------------------------------------------------- mass
def interaction_mass(swimmer: Swimmer):
    """Mean interaction mass ``M_0int`` of the dipole model (Eqs. 3.17, 3.18).

    ``M_0int = -pi/3 rho alpha beta sum_j (alpha^3 + (-1)^j beta^3)^2 w_j / W_j`` with
    ``W_j = [d^2 - f^2 + 2 w_j d alpha beta + w_j^2 alpha^2 beta^2]^(1/2)``.

    Notes
    -----
    ``W_j = sqrt((d + w_j alpha beta)^2 - f^2)`` on the principal branch (``Re W_j > 0``), the
    continuation from ``f = 0`` where ``W_j = d + w_j alpha beta``.
    """
    return _interaction_mass(swimmer, _dipole_sums(swimmer)[1])


def _interaction_mass(swimmer: Swimmer, root_sum):
    return -np.pi / 3 * swimmer.rho * np.sqrt(swimmer.a * swimmer.b) * root_sum


def mean_mass(swimmer: Swimmer, model="oseen-dipole"):
    """Mean total mass ``M_0`` (Eq. 3.16): ``m1 + m2``, plus ``M_0int`` with the dipole."""
    model = paper_model(model)
    m1, m2 = model.sphere_masses(swimmer)
    if model.dipole:
        return m1 + m2 + interaction_mass(swimmer)
    return m1 + m2


def mass_sine_moment(swimmer: Swimmer, model="oseen-dipole"):
    """Sine moment ``M_1s`` of the total mass (Eq. 3.19); zero without the dipole.

    ``M_1s = 2 pi/(3f) rho alpha beta sum_j (alpha^3 + (-1)^j beta^3)^2 w_j (d + w_j alpha
    beta) / W_j``.

    Notes
    -----
    ``sum_j (alpha^3 + (-1)^j beta^3)^2 w_j = 0``, so Eq. 3.19's sum is ``O(f^2)`` and cancels
    at small ``f``; it is evaluated as the identical
    ``sum_j (alpha^3 + (-1)^j beta^3)^2 w_j h_j`` with ``h_j = x_j/W_j - 1 =
    f Q_j / W_j`` (see :func:`_dipole_sums`).
    """
    if not paper_model(model).dipole:
        return np.zeros(swimmer.shape)
    return _mass_sine(swimmer, _dipole_sums(swimmer)[2])


def _mass_sine(swimmer: Swimmer, root_sum):
    f, moving = _safe_amplitude(swimmer)
    scale = 2 * np.pi / 3 * swimmer.rho * np.sqrt(swimmer.a * swimmer.b)
    return np.where(moving, scale * (root_sum / f), 0.0)


# --------------------------------------------------------------------------- collections
def closed_form_moments(swimmer: Swimmer, model="oseen-dipole") -> Moments:
    """All first-harmonic moments from the model's closed forms (Eqs. 3.6-3.19).

    Parameters
    ----------
    swimmer : Swimmer
    model : str or Model
        A model with closed-form moments (:meth:`Model.closed_form_moments`; the paper's
        three models have them).

    Raises
    ------
    UserError
        (a ``ValueError``) naming the model if it has no closed forms; use
        :func:`quadrature_moments`.
    """
    resolved = get_model(model)
    moments = resolved.closed_form_moments(swimmer)
    if moments is None:
        raise UserError(f"model {resolved.name!r} has no closed-form moments; use "
                        "moments='quadrature' (exact to rounding)")
    return moments


def oseen_closed_form_moments(swimmer: Swimmer, model: OseenModel) -> Moments:
    """The paper's closed forms (Eqs. 3.6-3.19) for an :class:`OseenModel`.

    The same formulas as the single-moment functions above (:func:`mean_friction`,
    :func:`friction_sine_moment`, ...), fused so that the square roots are shared and the
    dipole root sums run in real arithmetic (see :func:`_fused_moments`); they agree with the
    single-moment functions to rounding (tested).  Evaluated in cache-sized blocks of
    :data:`BLOCK` points.
    """
    shape = swimmer.shape
    flat = swimmer.flat()
    size = flat.a.size

    def block(part):
        m1, m2 = model.sphere_masses(part)
        fields = [np.broadcast_to(getattr(part, name), part.a.shape)
                  for name in _MOMENT_FIELDS]
        return _fused_moments(*fields, m1=m1, m2=m2, dipole=model.dipole)

    if size <= BLOCK:
        return Moments(*(v.reshape(shape) for v in block(flat)))
    out = [np.empty(size) for _ in range(6)]
    for start in range(0, size, BLOCK):
        part = slice(start, start + BLOCK)
        for target, value in zip(out, block(flat[part])):
            target[part] = value
    return Moments(*(v.reshape(shape) for v in out))


#: Points per block of :func:`closed_form_moments`: the block's temporaries stay in cache.
BLOCK = 4096

_MOMENT_FIELDS = ("a", "b", "d", "f", "eta", "rho", "omega")

# Real and imaginary parts of the complex sixth roots w_1 = e^{i pi/3}, w_2 = e^{2i pi/3}.
_W1 = (0.5, np.sqrt(3) / 2)
_W2 = (-0.5, np.sqrt(3) / 2)


def _fused_moments(a, b, d, f, eta, rho, omega, *, m1, m2, dipole):
    """``Z0, Z1s, M0, M1s, I1c, I1s`` of flat parameter arrays with sphere masses ``m1, m2``
    (see :func:`oseen_closed_form_moments`).

    Notes
    -----
    Friction (Eqs. 3.6-3.10), with ``X_pm = 2d +- 3s``, ``s = sqrt(ab)``,
    ``q_pm = sqrt(X_pm^2 - 4f^2)``, ``e_pm = 1/(X_pm + q_pm)``, ``(alpha +- beta)^2 = a + b +- 2s``:

        Z_0  = 3 pi eta [2(a+b) - 3s ((a+b+2s)/q_+ - (a+b-2s)/q_-)]
        Z_1s = 36 pi eta s f [(a+b+2s) e_+/q_+ - (a+b-2s) e_-/q_-]
        I_1c = 3 pi eta omega f (a-b) [1 - 3s (e_+ - e_-)]

    ``Z_1s`` is :func:`friction_sine_moment`'s form with ``h(4f^2/X^2) = 1/sqrt(1-u) - 1 =
    4f^2 e/q``, which needs no division by ``f`` (``Z_1s = 0`` exactly at ``f = 0``).

    Dipole sums (:func:`_dipole_sums`): for the complex roots ``x = x_r + i x_i``,
    ``x^2 - f^2 = p + i q`` with ``p > 0`` for non-overlapping spheres, so the principal root
    is ``W = W_r + i W_i``, ``W_r = sqrt((|x^2 - f^2| + p)/2)``, ``W_i = q/(2 W_r)``, without
    cancellation; ``1/(x + W) = (u - iv)/(u^2 + v^2)`` with ``u + iv = x + W``.  The mass sine
    sum is divided by ``f`` analytically (``M_1s = 0`` exactly at ``f = 0``).
    """
    s = np.sqrt(a * b)
    ab = a + b
    f2 = f * f
    four_f2 = 4 * f2
    x_plus = 2 * d + 3 * s
    x_minus = 2 * d - 3 * s
    q_plus = np.sqrt(x_plus * x_plus - four_f2)
    q_minus = np.sqrt(x_minus * x_minus - four_f2)
    e_plus = 1 / (x_plus + q_plus)
    e_minus = 1 / (x_minus + q_minus)
    c_plus = (ab + 2 * s) / q_plus
    c_minus = (ab - 2 * s) / q_minus
    pi_eta = np.pi * eta
    Z0 = 3 * pi_eta * (2 * ab - 3 * s * (c_plus - c_minus))
    Z1s = 36 * pi_eta * s * f * (c_plus * e_plus - c_minus * e_minus)
    I1c = 3 * pi_eta * omega * f * (a - b) * (1 - 3 * s * (e_plus - e_minus))
    a3, b3 = a * a * a, b * b * b
    M0 = m1 + m2
    I1s = -0.5 * (m1 - m2) * omega * omega * f
    if not dipole:
        return Z0, Z1s, M0, np.zeros_like(M0), I1c, I1s
    a15, b15 = a * np.sqrt(a), b * np.sqrt(b)
    c_odd = (a15 - b15) ** 2
    c_even = (a15 + b15) ** 2
    # Real roots w_3 = -1 (c_odd) and w_6 = 1 (c_even): x = d -+ s.
    x = d - s
    W = np.sqrt((x - f) * (x + f))
    r = 1 / (x + W)
    iW = 1 / W
    impetus_sum = f * (-r)
    mass_sum = -c_odd * iW
    sine_sum = -c_odd * f * r * iW
    x = d + s
    W = np.sqrt((x - f) * (x + f))
    r = 1 / (x + W)
    iW = 1 / W
    impetus_sum += f * r
    mass_sum += c_even * iW
    sine_sum += c_even * f * r * iW
    # Complex roots w_1 (c_odd) and w_2 (c_even), each with its conjugate (weight 2).
    for (wr, wi), c in ((_W1, c_odd), (_W2, c_even)):
        xr = d + wr * s
        xi = wi * s
        p = xr * xr - xi * xi - f2
        q = 2 * xr * xi
        modulus = np.sqrt(p * p + q * q)  # |W|^2
        Wr = np.sqrt(0.5 * (modulus + p))
        Wi = 0.5 * q / Wr
        u = xr + Wr
        v = xi + Wi
        inv_D = 1 / (u * u + v * v)
        inv_mod = 1 / modulus
        impetus_sum += 2 * f * (wr * u + wi * v) * inv_D
        mass_sum += 2 * c * (wr * Wr + wi * Wi) * inv_mod
        sine_sum += 2 * c * f * (wr * (u * Wr - v * Wi) + wi * (u * Wi + v * Wr)) * (inv_D * inv_mod)
    rho_s = np.pi / 3 * rho * s
    M0 = M0 - rho_s * mass_sum
    M1s = 2 * rho_s * sine_sum
    I1s = I1s + rho_s * omega * omega * (a3 - b3) * impetus_sum
    return Z0, Z1s, M0, M1s, I1c, I1s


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
    """``Z(t)``, ``M(t)`` and ``I(t)`` of Eq. 2.5 on :func:`phase_grid` (trailing axis).

    The phase grid's sines and cosines are computed once and shared by all parameter points
    and by the three functions (:meth:`Model.coefficients`).  ``mean_impetus``: the model's
    :meth:`Model.mean_impetus` of ``swimmer`` if the caller has it (not computed again).
    """
    options = {} if mean_impetus is None else {
        "mean_impetus": np.asarray(mean_impetus)[..., None]}
    return get_model(model).coefficients(phase_grid(samples), swimmer.expand(), **options)


def mean_of_impetus(model: Model, swimmer: Swimmer, drive, exact=None) -> np.ndarray:
    """The period mean of the impetus: the model's exact value
    (:meth:`Model.mean_impetus`, or ``exact`` if the caller has it) where it has one, else
    the mean of the samples ``drive`` (trailing axis; the trapezoidal rule, exact to
    rounding)."""
    if exact is None:
        exact = model.mean_impetus(swimmer)
    return np.mean(drive, axis=-1) if exact is None else np.broadcast_to(exact, swimmer.shape)


def quadrature_moments(swimmer: Swimmer, model="oseen-dipole", samples: int = 256) -> Moments:
    """All first-harmonic moments by quadrature of ``Z(t)``, ``M(t)``, ``I(t)`` over a period.

    Independent of the closed forms: it samples the model's coefficient functions
    (:meth:`Model.coefficients`; Eqs. 2.9, 2.10 and 2.11-2.14 in the paper's models)
    directly.  ``samples`` points of the trapezoidal rule converge exponentially; 256
    reach rounding even for touching spheres.  Works for every model, including a mean
    impetus ``I0 != 0``.
    """
    model = get_model(model)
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


def scaled_moments(xi, delta, eps) -> ScaledMoments:
    """Dimensionless moments ``z0, z1s, m0i, m1s, j1cf, j1sm`` (Eqs. 4.1, 4.2).

    They depend on the length ratios only; with ``a = eta = omega = rho = 1`` the closed forms
    give them directly.
    """
    unit = Swimmer.from_groups(xi=xi, delta=delta, eps=eps, R=1.0, sigma_a=0.0, sigma_b=0.0)
    return ScaledMoments(
        z0=mean_friction(unit),
        z1s=friction_sine_moment(unit),
        m0i=interaction_mass(unit),
        m1s=mass_sine_moment(unit, "oseen-dipole"),
        j1cf=impetus_cosine_moment(unit),
        j1sm=dipole_impetus_moment(unit),
    )
