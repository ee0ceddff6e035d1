r"""An extension of the Oseen-Dipole model that reverses: ``oseen-dipole-streaming``.

The paper closes with its own open problem: the Oseen-Dipole model "fails to describe the
interesting reversal of swimming direction at high frequency" that Navier-Stokes
computations show (Dombrowski and Klotsa; Derr et al. 2022), and "can be adapted with more
realistic hydrodynamic interactions".  This model keeps the paper's equation of motion
(Eq. 2.5) and its Oseen friction and dipolar masses, and adds what a sphere oscillating at
frequency ``omega`` in a viscous fluid has besides (:class:`StreamingModel`).  No constant
is fitted: every term is derived, and the one overall amplitude that could be fitted to the
shipped Navier-Stokes data, ``streaming``, comes out as 1.00-1.08 when it is
(``benchmarks/navier_stokes_fit.py``; docs/navier-stokes.md).

References
----------
.. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
   swimmer", arXiv:2206.05272 (2022), Eqs. 2.1-2.16 and Sec. IX.
.. [2] G. G. Stokes, Trans. Camb. Phil. Soc. 9, 8 (1851); L. D. Landau and E. M. Lifshitz,
   *Fluid Mechanics*, Sec. 24 (the unsteady drag of an oscillating sphere).
.. [3] N. Riley, "Steady streaming", Annu. Rev. Fluid Mech. 33, 43 (2001); S. Li, J. F.
   Collis, D. R. Brumley, L. Schneiders and J. E. Sader, J. Fluid Mech. (2023): the far
   streaming of one sphere changes sign at ``beta = 16.317``.
.. [4] B. U. Felderhof, "Swimming of a two-sphere swimmer with retarded friction and added
   mass", Phys. Fluids 36, 051905 (2024), arXiv:2402.14091.
.. [5] N. Derr, T. Dombrowski, C. H. Rycroft and D. Klotsa, "Reciprocal swimming at
   intermediate Reynolds number", J. Fluid Mech. 952, A8 (2022).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..params import Swimmer
from .models import (OSEEN_DIPOLE, Model, _symmetric, complex_step_derivative,
                     oseen_friction_matrix, register_model)
from .streaming import axial_field, single_sphere_streaming

__all__ = ["StreamingModel", "OSEEN_DIPOLE_STREAMING", "unsteady_stokeslet",
           "EXTENSION_VALID_FROM_R", "STREAMING_REYNOLDS_MAX"]

#: Below this ``R`` (and above zero) the extension is not validated: measured against
#: small-amplitude Navier-Stokes it is 1.3-1.7 times too high at ``R = 0.003-0.03``
#: (docs/navier-stokes.md); :meth:`StreamingModel.valid` flags those points.
EXTENSION_VALID_FROM_R = 0.1

#: Beyond this streaming Reynolds number ``Re_s = eps^2 R`` (``eps = f/a``; the steady
#: streaming velocity ``~ eps^2 a omega`` times ``a/nu``) a finite-amplitude value is not
#: the model's O(eps^2) physics any more: the streaming of term 3 is the O(eps^2) Stokes
#: flow driven by the Reynolds stress, valid for ``Re_s << 1`` (Riley 2001, Sec. 3; above
#: ``Re_s ~ 1`` the mean flow's own inertia reshapes it, and the O(eps^2) impetus at the
#: mean distance is an assumption, docs/navier-stokes.md, Sec. 4).  :meth:`StreamingModel.
#: valid` flags ``eps^2 R > STREAMING_REYNOLDS_MAX`` ``OUTSIDE_MODEL_RANGE``.
STREAMING_REYNOLDS_MAX = 1.0

#: Below this ``|lam d|`` the unsteady Stokeslet is summed as a series (its closed form
#: cancels ``|lam d|^2`` there).
_SERIES_BELOW = 1e-2


def unsteady_stokeslet(lam_d):
    """``4 pi eta d G_par``: the longitudinal unsteady Stokeslet at distance ``d``, in units
    of its steady value ``1/(4 pi eta d)``.

    ``G_par(d) = [1 - (1 + z) e^{-z}] / (2 pi eta z^2 d)`` with ``z = lam d``,
    ``lam = (1 - i)/delta_s``; ``-> 1 - 2z/3 + z^2/4 - ...`` as ``z -> 0`` (the steady
    Oseen tensor and the ``O(lam)`` uniform background of an oscillating point force).
    """
    z = np.asarray(lam_d, dtype=complex)
    small = np.abs(z) < _SERIES_BELOW
    safe = np.where(small, 1.0, z)
    closed = 2 * (1 - (1 + safe) * np.exp(-safe)) / safe**2
    series = 1 + z * (-2 / 3 + z * (1 / 4 + z * (-1 / 15 + z * (1 / 72))))
    return np.where(small, series, closed)


@dataclasses.dataclass(frozen=True)
class StreamingModel(Model):
    r"""Oseen-Dipole plus the unsteady drag of each sphere and their steady streaming.

    The equation of motion is the paper's Eq. 2.5, ``d/dt(M U) + Z U = I``, with
    ``x(t) = d + f sin(omega t)``, sphere 1 of radius ``a`` behind sphere 2 of radius ``b``,
    ``u = (1, 1)``, the Stokes-layer thickness ``delta_s = sqrt(2 eta/(rho omega))`` (so
    ``a_i/delta_s = sqrt(R_i/2)``, ``R_i = a_i^2 omega rho/eta``) and four additions to the
    Oseen-Dipole coefficients, each switched by one field:

    1. ``retarded`` -- the in-phase part of the unsteady Stokes drag of each sphere at the
       stroke frequency, ``-6 pi eta a_i (1 + a_i/delta_s) U_i`` (Stokes 1851; Landau &
       Lifshitz Sec. 24), added on the diagonal of the Oseen friction matrix (Eq. 2.1):

           zeta(x) = zeta_Oseen(x) + diag(6 pi eta a^2/delta_s, 6 pi eta b^2/delta_s),
           Z = u . zeta . u.

       (In the Oseen *mobility* instead, its inverse turns singular once
       ``1/(zeta_a zeta_b) < (4 pi eta x)^-2``.)

    2. ``basset`` -- the out-of-phase part of the same drag as a mass, the Basset mass
       ``m_B,i = 6 pi eta a_i^2/(omega delta_s) = 3 sqrt(2) pi rho a_i^3/sqrt(R_i)``, on the
       diagonal of the dipole mass matrix (Eq. 2.2) and in the sphere masses
       ``m_i* + m_B,i`` (Eq. 2.4), so ``M = M_dipole + m_B,a + m_B,b`` (Eq. 2.9).

    3. ``streaming`` (the amplitude ``kappa_S``; 1 is the derived value) -- the
       steady-streaming force of each sphere's Stokes layer on the other sphere, a constant
       impetus of order ``f^2``.  The O(eps^2) mean flow of one oscillating sphere
       (:mod:`~twosphere_cli.physics.streaming`, exact at any ``beta_i = R_i``) carries the
       other sphere, held in it by the Oseen friction with a Faxen correction:

           F_s = kappa_S f^2 omega u . zeta_St(d) . v,     v = (-u_b, +u_a),

       ``u_i`` the mean axial velocity directed away from sphere ``i`` at the other sphere
       ``j`` (per ``f^2 omega``), from the first-order sphere velocities of this model
       (``W_1 = w - 1/2``, ``W_2 = w + 1/2`` per ``f omega``,
       ``w = [(zeta_11 - zeta_22) + i omega (m_11 - m_22)] / (2 (Z + i omega M))`` at
       ``x = d``, written in the ``e^{-i omega t}`` convention of the streaming):

           u_i = |W_rel,i|^2/a_i [U(beta_i, d/a_i) + (a_j/a_i)^2/6 L(beta_i, d/a_i)]
                 - Im(z_i conj(c))/(2 a_i) - Im(c_St) z_St,i/(2 a_i)
                 + Im(z_i conj(c_3))/(2 a_i) + Im(c_3,St) z_St,i/(2 a_i),

       with ``U, L`` the single-sphere streaming on the axis and its Laplacian
       (:func:`~twosphere_cli.physics.streaming.single_sphere_streaming`), ``z_i`` the
       slope of the single-sphere first-order axial field at ``d/a_i``
       (:func:`~twosphere_cli.physics.streaming.axial_field`) and ``z_St`` its Stokes
       value ``-3/(2r^2) + 3/(2r^4)``.  Sphere ``i`` oscillates relative to the
       first-order flow of the other, the unsteady Stokeslet of the other's friction force
       ``F_j = (zeta_St(d) . W)_j``: ``U_inf,i = F_j G_par(d)``, ``W_rel,i = W_i -
       U_inf,i``, ``c = U_inf,i conj(W_rel,i)`` (the frame change ``-<X_inf . grad u_1>``;
       with it the ``O(lam)`` uniform backgrounds of the force-free pair cancel, as the
       scallop theorem asks; not completely: a residue of order ``sqrt(R)`` is left at
       small ``R``, ``v2 ~ R^0.52`` from ``R = 10^-7`` to ``10^-6`` at ``xi = 0.5,
       delta = 3``, where the Oseen-Dipole model and Navier-Stokes have ``v2 ~ R``),
       and ``c_3 = W_j conj(W_rel,i)`` (the Faxen drag acts at the other sphere's
       instantaneous position, ``<X_j . grad u_1>``).  The ``St`` quantities repeat them
       with the steady Oseen ambient ``G_par -> 1/(4 pi eta d)`` and ``z -> z_St``: that
       quasi-static part is the Oseen-Dipole mechanics' own interaction and is removed, so
       that without fluid inertia the model is the Oseen-Dipole model exactly.

    4. ``stokes_mean_drag`` -- the steady mean motion is resisted by the Stokes drag
       ``Z_St(d)`` (Eq. 2.10), while the oscillation feels the retarded ``Z(d)``: with the
       O(f^2) mechanical mean force ``F_m = -<Z_1 U_1> = f^2 Z'(d) omega Im(w)/2`` the mean
       impetus is

           I_0 = (Z(d)/Z_St(d)) (F_s + F_m) - F_m,

       so that ``mean(U) = (F_s + F_m)/Z_St(d)`` to order ``f^2``.  Without it,
       ``I_0 = F_s`` with the retarded ``zeta(d)`` in ``F_s``.

    The impetus is ``I = d/dt[(x'/2)(m_11 - m_22)] + (x'/2)(zeta_11 - zeta_22) + I_0``
    (Eqs. 2.11-2.14 with these matrices, plus the constant ``I_0``), so every method and
    study of the package applies; the first-harmonic method takes its moments by
    quadrature (there are no closed forms), and the exact and harmonic-balance methods
    carry the non-zero mean of ``I``.  The dissipation of Sec. VIII is ``U . zeta . U``
    with this ``zeta``; the streaming flow's own dissipation is not in it.

    Parameters
    ----------
    name, description : str
    retarded, basset : bool
        Terms 1 and 2.
    streaming : float
        ``kappa_S``, the amplitude of term 3 (1: derived; 0: off).
    stokes_mean_drag : bool
        Term 4.

    Notes
    -----
    Everything off (``retarded=False, basset=False, streaming=0, stokes_mean_drag=False``)
    is the Oseen-Dipole model to rounding (tested).  Validity, measured against
    small-amplitude Navier-Stokes (docs/navier-stokes.md): ``v2`` within about 20 % rms for
    ``0.1 <= R <= 20`` and the reversal within a few per cent at ``xi = 0.5``; not validated
    below ``R = 0.1`` (1.3-1.7 times too high at ``R = 0.003-0.03``, where the ``O(sqrt R)``
    parts of the streaming do not cancel completely; :meth:`valid` flags ``0 < R < 0.1``
    ``OUTSIDE_MODEL_RANGE``), nor at finite amplitude (the streaming is the O(f^2) one at
    the mean distance, with first-order amplitudes; and terms 1 and 2, the drag at
    ``omega``, act on every harmonic of ``U`` and on its mean, which term 4 corrects only at
    O(f^2): the "exact" values of this model inherit that, docs/navier-stokes.md,
    limitation 6).  The streaming table spans
    ``beta = 10^-7 .. 10^5`` (beyond: the thin-layer values at ``10^5`` above,
    ``sqrt(beta)`` scaling below, as the solver shows).  Below ``R ~ 10^-7`` the model's
    ``v2`` is not even the model's to a few per cent: the cancelling terms need the
    ``O(sqrt beta)`` part of the first-order slope, which
    :func:`~twosphere_cli.physics.streaming.axial_field` drops below ``beta = 10^-8``
    (the Stokes field there): ``v2`` at ``R = 10^-9`` is 14 times what the ``sqrt(R)``
    trend from ``10^-8`` gives.

    References
    ----------
    .. [1] B. U. Felderhof, arXiv:2206.05272 (2022), Eqs. 2.1-2.16.
    .. [2] L. D. Landau and E. M. Lifshitz, *Fluid Mechanics*, Sec. 24.
    .. [3] S. Li et al., J. Fluid Mech. (2023); N. Riley, Annu. Rev. Fluid Mech. 33 (2001).
    .. [4] B. U. Felderhof, Phys. Fluids 36, 051905 (2024).
    .. [5] N. Derr, T. Dombrowski, C. H. Rycroft and D. Klotsa, J. Fluid Mech. 952, A8 (2022).
    """

    retarded: bool = True
    basset: bool = True
    streaming: float = 1.0
    stokes_mean_drag: bool = True
    retarded_pair: bool = False
    closure_relative: bool = True
    closure_frame: bool = True
    closure_shift: bool = True
    closure_quasi_static: bool = True
    closure_faxen: bool = True

    # ------------------------------------------------------------------ validity
    @property
    def _any_term(self) -> bool:
        return bool(self.retarded or self.basset or self.streaming != 0.0
                    or self.stokes_mean_drag or self.retarded_pair)

    def valid(self, swimmer: Swimmer) -> np.ndarray:
        """False where ``0 < R < EXTENSION_VALID_FROM_R`` (0.1): the range the model was
        validated in against Navier-Stokes starts there (class Notes); and where the
        streaming Reynolds number ``eps^2 R`` exceeds :data:`STREAMING_REYNOLDS_MAX` (1):
        the streaming term is O(eps^2) by construction.  ``R = 0`` is valid: without fluid
        inertia every term vanishes and the model is the Oseen-Dipole model exactly; so is
        the model with every term off."""
        R = np.broadcast_to(swimmer.R, swimmer.shape)
        streaming_reynolds = np.broadcast_to(swimmer.eps**2 * swimmer.R, swimmer.shape)
        outside = (((R > 0) & (R < EXTENSION_VALID_FROM_R))
                   | (streaming_reynolds > STREAMING_REYNOLDS_MAX))
        return ~outside | (not self._any_term)

    @property
    def validity(self) -> str:
        return (f"R >= {EXTENSION_VALID_FROM_R:g} (or R = 0), against small-amplitude "
                "Navier-Stokes (docs/navier-stokes.md, limitation 1), and streaming "
                f"Reynolds number eps^2 R <= {STREAMING_REYNOLDS_MAX:g} (its streaming is "
                "O(eps^2) by construction; limitation 5)")

    # ------------------------------------------------------------------ the additions
    @staticmethod
    def layer_ratios(swimmer: Swimmer):
        """``(a/delta_s, b/delta_s) = (sqrt(R_a/2), sqrt(R_b/2))``, ``delta_s = sqrt(2 eta/
        (rho omega))`` the Stokes-layer thickness (zero without fluid density)."""
        root = np.sqrt(swimmer.rho * swimmer.omega / (2 * swimmer.eta))
        return swimmer.a * root, swimmer.b * root

    def excess_friction(self, swimmer: Swimmer):
        """``6 pi eta a_i^2/delta_s`` of each sphere (term 1), or zeros."""
        ratio_a, ratio_b = self.layer_ratios(swimmer)
        on = 6 * np.pi * swimmer.eta * float(self.retarded)
        return on * swimmer.a * ratio_a, on * swimmer.b * ratio_b

    def basset_masses(self, swimmer: Swimmer):
        """``m_B,i = 6 pi eta a_i^2/(omega delta_s)`` of each sphere (term 2), or zeros."""
        ratio_a, ratio_b = self.layer_ratios(swimmer)
        on = 6 * np.pi * swimmer.eta * float(self.basset) / swimmer.omega
        return on * swimmer.a * ratio_a, on * swimmer.b * ratio_b

    def pair_impedances(self, x, swimmer: Swimmer):
        """``(K_-, K_+)``: the Oseen-level pair impedance with the retarded coupling (term 5).

        The point-force mobility of the pair, ``U_i = F_i/(6 pi eta a_i) + G_par(x) F_j``,
        with the longitudinal unsteady Stokeslet ``G_par(x) = g(lam x)/(4 pi eta x)``
        (:func:`unsteady_stokeslet`; Kim & Karrila, *Microhydrodynamics*, Sec. 6.2;
        Pozrikidis, *Introduction to Theoretical and Computational Fluid Dynamics*,
        Sec. 6.14) in place of the steady Oseen ``1/(4 pi eta x)`` of Eq. 2.1, inverted:

            K = [[1/zeta_b, -G], [-G, 1/zeta_a]] / (1/(zeta_a zeta_b) - G^2),

        ``zeta_i = 6 pi eta a_i``.  ``K_-`` is the amplitude of ``e^{-i omega t}``
        (``lam = (1 - i)/delta_s``), ``K_+`` of ``e^{+i omega t}`` (``lam`` conjugated):
        ``(K_- + K_+)/2`` and ``i (K_- - K_+)/(2 omega)`` are the friction and the mass of
        the coupling (real: ``K_+ = conj(K_-)`` for real ``x``; their imaginary parts cancel
        only to rounding, so a complex step cannot differentiate them: :meth:`_pair_slope`).
        At ``omega rho/eta -> 0`` both are Eq. 2.1's Oseen friction matrix.
        """
        eta = swimmer.eta
        inverse_delta = self.layer_ratios(swimmer)[0] / swimmer.a
        self_a, self_b = 6 * np.pi * eta * swimmer.a, 6 * np.pi * eta * swimmer.b

        def impedance(lam):
            coupling = unsteady_stokeslet(lam * x) / (4 * np.pi * eta * x)
            det = 1 / (self_a * self_b) - coupling**2
            return _symmetric(1 / (self_b * det), 1 / (self_a * det), -coupling / det)

        return impedance((1 - 1j) * inverse_delta), impedance((1 + 1j) * inverse_delta)

    def pair_correction(self, x, swimmer: Swimmer):
        """``(dzeta, dm)``: what term 5 (``retarded_pair``) adds to the friction and mass
        matrices, ``Re K - zeta_Oseen`` and ``-Im K_-/omega`` (:meth:`pair_impedances`),
        or ``None`` when it is off."""
        if not self.retarded_pair:
            return None
        minus, plus = self.pair_impedances(x, swimmer)
        friction = 0.5 * (minus + plus) - oseen_friction_matrix(x, swimmer)
        mass = 0.5j * (minus - plus) / np.asarray(swimmer.omega)[..., None, None]
        return friction.real, mass.real

    def _pair_sum(self, x, swimmer: Swimmer, which: int, sign: float):
        """``dzeta_11 + sign dzeta_22 + (1 + sign) dzeta_12`` (``which = 0``) or the same
        of ``dm`` (1): term 5's part of ``Z``, ``M`` or of their differences; 0 if off."""
        correction = None if which is None else self.pair_correction(x, swimmer)
        if correction is None:
            return 0.0
        m = correction[which]
        return m[..., 0, 0] + sign * m[..., 1, 1] + (1 + sign) * m[..., 0, 1]

    def _pair_slope(self, x, swimmer: Swimmer, which: int, sign: float):
        """``d/dx`` of :meth:`_pair_sum` by the fourth-order central difference with step
        ``1e-3 x`` (truncation ~1e-12, rounding ~1e-13 relative; see
        :meth:`pair_impedances` for why not a complex step); 0 if term 5 is off."""
        if not self.retarded_pair:
            return 0.0
        x = np.asarray(x, dtype=float)
        h = 1e-3 * x
        value = lambda k: self._pair_sum(x + k * h, swimmer, which, sign)  # noqa: E731
        return (8 * (value(1) - value(-1)) - (value(2) - value(-2))) / (12 * h)

    # ------------------------------------------------------------------ the matrices
    def friction_matrix(self, x, swimmer: Swimmer):
        """``zeta_Oseen(x) + diag(6 pi eta a^2/delta_s, 6 pi eta b^2/delta_s)`` (term 1),
        plus term 5's ``dzeta`` (:meth:`pair_correction`)."""
        extra_a, extra_b = self.excess_friction(swimmer)
        zero = 0 * x
        zeta = oseen_friction_matrix(x, swimmer) + _symmetric(extra_a + zero, extra_b + zero,
                                                              zero)
        correction = self.pair_correction(x, swimmer)
        return zeta if correction is None else zeta + correction[0]

    def mass_matrix(self, x, swimmer: Swimmer):
        """The dipole mass matrix (Eq. 2.2) plus ``diag(m_B,a, m_B,b)`` (term 2), plus
        term 5's ``dm``."""
        extra_a, extra_b = self.basset_masses(swimmer)
        zero = 0 * x
        m = OSEEN_DIPOLE.mass_matrix(x, swimmer) + _symmetric(extra_a + zero,
                                                              extra_b + zero, zero)
        correction = self.pair_correction(x, swimmer)
        return m if correction is None else m + correction[1]

    def sphere_masses(self, swimmer: Swimmer):
        """``m_i* + m_B,i`` (Eq. 2.4 plus the Basset mass)."""
        m1, m2 = OSEEN_DIPOLE.sphere_masses(swimmer)
        extra_a, extra_b = self.basset_masses(swimmer)
        return m1 + extra_a, m2 + extra_b

    # ------------------------------------------------------------------ scalar closed forms
    def _added(self, name: str, x, swimmer: Swimmer, extras, sign: float, which: int):
        """The Oseen-Dipole's ``name(x)`` plus ``extra_a + sign extra_b`` of ``extras``,
        plus term 5's part (:meth:`_pair_sum` of matrix ``which``)."""
        extra_a, extra_b = extras(swimmer)
        return (getattr(OSEEN_DIPOLE, name)(x, swimmer) + extra_a + sign * extra_b
                + self._pair_sum(x, swimmer, which, sign))

    def friction(self, x, swimmer: Swimmer):
        """``Z = Z_Oseen(x) + 6 pi eta (a^2 + b^2)/delta_s`` (Eq. 2.10 plus term 1; plus
        term 5)."""
        return self._added("friction", x, swimmer, self.excess_friction, 1.0, 0)

    def friction_difference(self, x, swimmer: Swimmer):
        return self._added("friction_difference", x, swimmer, self.excess_friction, -1.0, 0)

    def mass(self, x, swimmer: Swimmer):
        """``M = M_dipole(x) + m_B,a + m_B,b`` (Eq. 2.9 plus term 2; plus term 5)."""
        return self._added("mass", x, swimmer, self.basset_masses, 1.0, 1)

    def mass_difference(self, x, swimmer: Swimmer):
        return self._added("mass_difference", x, swimmer, self.basset_masses, -1.0, 1)

    def mass_difference_slope(self, x, swimmer: Swimmer):
        """The dipole's (the Basset masses do not depend on ``x``), plus term 5's by a
        complex step."""
        return (OSEEN_DIPOLE.mass_difference_slope(x, swimmer)
                + self._pair_slope(x, swimmer, 1, -1.0))

    def friction_slope(self, x, swimmer: Swimmer):
        """``dZ/dx``: the Oseen-Dipole's by a complex step, term 5's by
        :meth:`_pair_slope`."""
        return (complex_step_derivative(lambda z: self._added("friction", z, swimmer,
                                                               self.excess_friction, 1.0,
                                                               None), x)
                + self._pair_slope(x, swimmer, 0, 1.0))

    # ------------------------------------------------------------------ first order
    def first_order_velocities(self, swimmer: Swimmer, response=None):
        """``(W_1, W_2) = (w - 1/2, w + 1/2)``: the sphere velocities of the linear
        (``f -> 0``) motion per ``f omega``, as complex amplitudes of ``e^{+i omega t}``
        (``x' = f omega cos``), with ``w`` the swimming velocity of
        :meth:`~twosphere_cli.physics.models.Model.first_order_response` (or ``response``)
        for these matrices.
        """
        w = self.first_order_response(swimmer) if response is None else response
        return w - 0.5, w + 0.5

    def streaming_velocities(self, swimmer: Swimmer, response=None):
        """``(v_1, v_2) = (-u_b, +u_a)``: the steady-streaming velocity at each sphere due
        to the other, per ``f^2 omega`` (term 3 of the class docstring, without
        ``kappa_S``); ``response``: :meth:`first_order_response` if the caller has it."""
        a, b, d, eta = swimmer.a, swimmer.b, swimmer.d, swimmer.eta
        first, second = self.first_order_velocities(swimmer, response)
        W1, W2 = np.conj(first), np.conj(second)  # to e^{-i omega t}, as the streaming
        beta_scale = swimmer.omega * swimmer.rho / eta
        ratio_a, _ = self.layer_ratios(swimmer)
        lam_d = (1 - 1j) * ratio_a * d / a  # lam d, lam = (1 - i)/delta_s
        zeta = oseen_friction_matrix(d, swimmer)  # the Oseen-Dipole interaction (steady)
        if self.retarded_pair:  # the pair's own friction forces, e^{-i omega t}
            zeta = self.pair_impedances(d, swimmer)[0]
        F1 = zeta[..., 0, 0] * W1 + zeta[..., 0, 1] * W2
        F2 = zeta[..., 1, 0] * W1 + zeta[..., 1, 1] * W2
        steady = 1 / (4 * np.pi * eta * d)
        retarded = steady * unsteady_stokeslet(lam_d)
        velocity = []
        # (the sphere carried; its own W; the other's W and force; their radii)
        for W_i, W_j, F_j, a_i, a_j in ((W2, W1, F1, b, a), (W1, W2, F2, a, b)):
            r = d / a_i
            U, L = single_sphere_streaming(beta_scale * a_i**2, r)
            _, z = axial_field(beta_scale * a_i**2, r)
            z_st = -1.5 / r**2 + 1.5 / r**4
            ambient, ambient_st = F_j * retarded, F_j * steady
            relative = W_i - ambient if self.closure_relative else W_i
            relative_st = W_i - ambient_st if self.closure_relative else W_i
            frame = ambient * np.conj(relative)  # -<X_inf . grad u_1>
            frame_st = ambient_st * np.conj(relative_st)
            shift = W_j * np.conj(relative)  # <X_j . grad u_1> at the moving sphere
            shift_st = W_j * np.conj(relative_st)
            faxen = (a_j / a_i) ** 2 / 6 * L if self.closure_faxen else 0.0
            quasi_static = float(self.closure_quasi_static)
            u = np.abs(relative) ** 2 * (U + faxen)
            if self.closure_frame:
                u = u - 0.5 * (np.imag(z * np.conj(frame))
                               + quasi_static * np.imag(frame_st) * z_st)
            if self.closure_shift:
                u = u + 0.5 * (np.imag(z * np.conj(shift))
                               + quasi_static * np.imag(shift_st) * z_st)
            velocity.append(u / a_i)
        u_b, u_a = velocity
        return -u_b, u_a

    def _stokes(self) -> "StreamingModel":
        return dataclasses.replace(self, retarded=False, basset=False, retarded_pair=False)

    def mean_impetus(self, swimmer: Swimmer):
        """The constant impetus ``I_0`` (terms 3 and 4): ``F_s``, or with the Stokes mean
        drag ``(Z/Z_St)(F_s + F_m) - F_m``.  Zero at ``f = 0`` and without fluid inertia."""
        f2, omega, d = swimmer.f**2, swimmer.omega, swimmer.d
        w = self.first_order_response(swimmer)
        if self.streaming != 0.0:
            v1, v2 = self.streaming_velocities(swimmer, w)
            zeta = (self._stokes() if self.stokes_mean_drag else self).friction_matrix(
                d, swimmer)
            pair = ((zeta[..., 0, 0] + zeta[..., 1, 0]) * v1
                    + (zeta[..., 0, 1] + zeta[..., 1, 1]) * v2)
            streaming = self.streaming * omega * pair
        else:
            streaming = 0.0 * d
        if not self.stokes_mean_drag:
            return f2 * streaming
        mechanical = self.mechanical_mean_force(swimmer, w)  # F_m
        ratio = self.friction(d, swimmer) / OSEEN_DIPOLE.friction(d, swimmer)
        return ratio * (f2 * streaming + mechanical) - mechanical

    def streaming_force(self, phase, swimmer: Swimmer):
        """``I_0``, constant over the stroke (broadcast against ``phase``)."""
        return self.mean_impetus(swimmer) + 0 * np.asarray(phase, dtype=float)

    def coefficients(self, phase, swimmer: Swimmer, mean_impetus=None):
        """``Z``, ``M``, ``I``: the Oseen-Dipole's fused pass plus the additions (equal to
        the generic route from the matrices to rounding; tested).  ``mean_impetus``: the
        constant ``I_0`` of these swimmers if the caller has it (:meth:`mean_impetus`, the
        costly part: the solvers compute it once per solve), else it is computed here."""
        friction, mass, drive = OSEEN_DIPOLE.coefficients(phase, swimmer)
        extra_a, extra_b = self.excess_friction(swimmer)
        basset_a, basset_b = self.basset_masses(swimmer)
        sin, cos = np.sin(phase), np.cos(phase)
        rate = swimmer.f * swimmer.omega * cos
        acceleration = -swimmer.f * swimmer.omega**2 * sin
        drive = (drive + 0.5 * rate * (extra_a - extra_b)
                 + 0.5 * acceleration * (basset_a - basset_b)
                 + (self.mean_impetus(swimmer) if mean_impetus is None else mean_impetus))
        friction, mass = friction + extra_a + extra_b, mass + basset_a + basset_b
        if self.retarded_pair:  # term 5, as Model.impetus has it (Eqs. 2.11-2.14)
            x = swimmer.d + swimmer.f * sin
            pair_slope = self._pair_slope(x, swimmer, 1, -1.0)
            friction = friction + self._pair_sum(x, swimmer, 0, 1.0)
            mass = mass + self._pair_sum(x, swimmer, 1, 1.0)
            drive = drive + 0.5 * (rate * self._pair_sum(x, swimmer, 0, -1.0)
                                   + acceleration * self._pair_sum(x, swimmer, 1, -1.0)
                                   + rate * rate * pair_slope)
        return np.broadcast_arrays(friction, mass, drive)


#: The extension model with every term on and nothing fitted.
OSEEN_DIPOLE_STREAMING = StreamingModel(
    "oseen-dipole-streaming",
    "Oseen-Dipole plus the unsteady-Stokes friction and Basset mass of each sphere and the "
    "steady-streaming force between them (not the paper's; docs/navier-stokes.md)")

register_model(OSEEN_DIPOLE_STREAMING)
