"""The paper's closed-form moments (Eqs. 3.6-3.19), one function per moment, in complex
arithmetic as printed (rewritten only where the printed form cancels at small amplitude).

An independent reference for the fused real-arithmetic kernel the package uses
(``twosphere_cli.physics.moments._fused_moments``): the two share no code.  Moved here from
the package, which called them only from tests (issue 21).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from twosphere_cli.physics.parameters import Swimmer

#: Sixth roots of unity ``w_j = exp(2 j pi i / 6)``, ``j = 1..6`` (Eq. 3.11).
ROOTS = np.exp(2j * np.pi * np.arange(1, 7) / 6)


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


def impetus_sine_moment(swimmer: Swimmer, masses, dipole=True):
    """Sine moment ``I_1s = I_1sm`` of the impetus (Eq. 3.13); ``I_1sf = 0``.

    ``I_1sm = -1/2 M_d omega^2 f + J_1sm`` with ``M_d = m1 - m2`` of the sphere masses
    ``masses = (m1, m2)``; ``J_1sm`` (dipole interaction, :func:`dipole_impetus_moment`)
    only with the dipole.
    """
    m1, m2 = masses
    base = -0.5 * (m1 - m2) * swimmer.omega**2 * swimmer.f
    if dipole:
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


def mean_mass(swimmer: Swimmer, masses, dipole=True):
    """Mean total mass ``M_0`` (Eq. 3.16): ``m1 + m2``, plus ``M_0int`` with the dipole."""
    m1, m2 = masses
    if dipole:
        return m1 + m2 + interaction_mass(swimmer)
    return m1 + m2


def mass_sine_moment(swimmer: Swimmer, dipole=True):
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
    if not dipole:
        return np.zeros(swimmer.shape)
    return _mass_sine(swimmer, _dipole_sums(swimmer)[2])


def _mass_sine(swimmer: Swimmer, root_sum):
    f, moving = _safe_amplitude(swimmer)
    scale = 2 * np.pi / 3 * swimmer.rho * np.sqrt(swimmer.a * swimmer.b)
    return np.where(moving, scale * (root_sum / f), 0.0)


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
        m1s=mass_sine_moment(unit),
        j1cf=impetus_cosine_moment(unit),
        j1sm=dipole_impetus_moment(unit),
    )
