"""The models of the two-sphere swimmer: one object each, registered by name (Sec. II).

A model supplies the coefficients of the equation of motion (Eq. 2.5)

    d/dt (M U) + Z U = I

as functions of the centre-to-centre distance ``x`` and of the swimmer (whose fields carry
the viscosity, densities and frequency, so coefficients may depend on them, not only on
``x``): the friction matrix ``zeta(x)`` and ``Z = u . zeta . u``, the mass matrix ``m(x)``
and ``M = u . m . u``, the sphere masses, and the impetus ``I(t)``.  Every method (first
harmonic, harmonic balance, exact) and every study works with any :class:`Model`.

The paper's three models (:data:`MODELS`) are instances of :class:`OseenModel`: all share
the Oseen friction matrix (Eq. 2.1) and the friction impetus (Eq. 2.14) and differ in the
masses,

``oseen``
    bare sphere masses ``m1 = 4/3 pi a^3 rho_a``, ``m2 = 4/3 pi b^3 rho_b``, no interaction;
``oseen-star``
    effective masses ``m1*``, ``m2*`` of Eq. 2.4 (bare plus the single-sphere added mass
    ``rho/2`` per unit volume);
``oseen-dipole``
    effective masses plus the dipolar interaction of Eqs. 2.2, 2.9 and 2.13.

:data:`MODELS` also holds ``oseen-dipole-streaming``, an extension that is not the paper's
(:mod:`twosphere_cli.physics.extension`: the unsteady drag of each sphere and the steady
streaming between them, which reverse the swimming direction at high frequency as
Navier-Stokes computations do).

A new model is one new object: subclass :class:`Model`, implement
:meth:`Model.friction_matrix` and :meth:`Model.mass_matrix` (everything the methods and
studies use follows from them, see each method; :meth:`Model.sphere_masses` is optional,
see there), and register it with :func:`register_model`.  Everything is vectorized: the swimmer's parameter arrays broadcast
against ``x`` and the stroke phase (use :meth:`Swimmer.expand` for a trailing time axis).

References
----------
.. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
   swimmer", arXiv:2206.05272 (2022), Secs. II and VI.
"""

from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np

from ..errors import ParameterError, UserError
from .parameters import Swimmer
from .moments import Moments, oseen_closed_form_moments
from ..plugins import MODEL_GROUP, PluginError, entry_point_objects

__all__ = [
    "Model",
    "OseenModel",
    "MODELS",
    "model_names",
    "plugin_problem",
    "OSEEN",
    "OSEEN_STAR",
    "OSEEN_DIPOLE",
    "get_model",
    "register_model",
    "paper_model",
    "distance",
    "distance_rate",
    "oseen_friction_matrix",
    "friction_impetus_potential",
    "complex_step_derivative",
]

#: Step of the complex-step derivative of :meth:`Model.mass_difference_slope`, relative
#: to ``x`` (far below rounding, so the derivative is exact to rounding).
_COMPLEX_STEP = 1e-20


def complex_step_derivative(function, x):
    """``d function/dx`` at real ``x`` by a complex step, ``Im function(x + ih)/h``.

    ``h = 1e-20 |x|`` (floored at ``1e-320`` at ``x = 0``): far below rounding, and with no
    difference of nearby values, so the derivative is exact to rounding for a ``function``
    analytic in ``x`` that accepts complex ``x`` (plain numpy arithmetic does).
    """
    x = np.asarray(x, dtype=float)
    step = _COMPLEX_STEP * np.maximum(np.abs(x), 1e-300)
    return function(x + 1j * step).imag / step


# --------------------------------------------------------------------------- stroke
def distance(t, swimmer: Swimmer):
    """Centre-to-centre distance ``x(t) = d + f sin(omega t)`` (Eq. 1.1)."""
    return swimmer.d + swimmer.f * np.sin(swimmer.omega * t)


def distance_rate(t, swimmer: Swimmer):
    """``dx/dt = f omega cos(omega t)``."""
    return swimmer.f * swimmer.omega * np.cos(swimmer.omega * t)


def _symmetric(diag_1, diag_2, off):
    """The symmetric 2x2 matrices ``[[diag_1, off], [off, diag_2]]`` on trailing axes."""
    diag_1, diag_2, off = np.broadcast_arrays(diag_1, diag_2, off)
    return np.stack([np.stack([diag_1, off], -1), np.stack([off, diag_2], -1)], -2)


def oseen_friction_matrix(x, swimmer: Swimmer):
    """Oseen friction matrix ``zeta(x)`` (Eq. 2.1), shape ``broadcast + (2, 2)``.

    ``zeta = 12 pi eta x / (4x^2 - 9ab) [[2ax, -3ab], [-3ab, 2bx]]``.
    """
    a, b = swimmer.a, swimmer.b
    prefactor = 12 * np.pi * swimmer.eta * x / (4 * x * x - 9 * a * b)
    return _symmetric(prefactor * 2 * a * x, prefactor * 2 * b * x, -prefactor * 3 * a * b)


def friction_impetus_potential(t, swimmer: Swimmer):
    """``G_f(t)`` of the Oseen friction, with ``I_f = dG_f/dt`` (Eqs. 2.15, 2.16).

    ``G_f = 3 pi eta (a - b) [x + 3/4 sqrt(ab) log((3 sqrt(ab) + 2d)(3 sqrt(ab) - 2x) /
    ((3 sqrt(ab) - 2d)(3 sqrt(ab) + 2x)))]``.  Both factors ``3 sqrt(ab) - 2x`` and
    ``3 sqrt(ab) - 2d`` are negative for non-overlapping spheres, so their ratio is taken
    first.
    """
    a, b, d = swimmer.a, swimmer.b, swimmer.d
    x = distance(t, swimmer)
    s = 3 * np.sqrt(a * b)
    ratio = (s + 2 * d) / (s + 2 * x) * ((2 * x - s) / (2 * d - s))
    return 3 * np.pi * swimmer.eta * (a - b) * (x + 0.75 * np.sqrt(a * b) * np.log(ratio))


# --------------------------------------------------------------------------- the interface
@dataclasses.dataclass(frozen=True)
class Model:
    """What a model supplies to every method and study (Eqs. 2.1-2.14).

    Subclasses implement :meth:`friction_matrix` and :meth:`mass_matrix` (and may
    implement :meth:`sphere_masses`); the scalar coefficients :meth:`friction`, :meth:`mass` and
    :meth:`impetus` follow from them by Eqs. 2.6, 2.7 and may be overridden by closed forms
    (faster).  A model may add a force on the swimmer (:meth:`streaming_force`, e.g. a
    steady-streaming force of non-zero mean) and closed-form first-harmonic moments
    (:meth:`closed_form_moments`; without them the first-harmonic method takes the moments
    by quadrature, exact to rounding for analytic periodic coefficients) and the range it
    is validated for (:meth:`valid`; the solvers flag the points outside).

    Coefficients may depend on any field of the swimmer (viscosity, densities, frequency:
    e.g. an unsteady-Stokes friction ``6 pi eta a (1 + sqrt(R/2))``), not only on ``x``.

    Parameters
    ----------
    name : str
        The registry name (used in files, tables and on the command line).
    description : str
        One line for help texts.

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Sec. II.
    """

    name: str
    description: str = ""

    # ------------------------------------------------------------------ to implement
    def friction_matrix(self, x, swimmer: Swimmer):
        """Friction matrix ``zeta(x)`` of the two spheres, shape ``broadcast + (2, 2)``
        (Eq. 2.1 in the paper's models); also used for the dissipation (Eq. 8.1)."""
        raise NotImplementedError(f"model {self.name!r} does not define friction_matrix")

    def mass_matrix(self, x, swimmer: Swimmer):
        """Mass matrix ``m(x)``, shape ``broadcast + (2, 2)`` (Eq. 2.2 in the dipole model).

        The default :meth:`mass_difference_slope` differentiates it by a complex step, so it
        must be analytic in ``x`` and accept complex ``x`` (plain numpy arithmetic does), or
        the subclass overrides :meth:`mass_difference_slope` or :meth:`impetus`.
        """
        raise NotImplementedError(f"model {self.name!r} does not define mass_matrix")

    def sphere_masses(self, swimmer: Swimmer):
        """``(m1, m2)``: the masses of the two spheres far apart (Eqs. 2.3, 2.4).

        Optional: only the paper's closed forms use it (the first-harmonic moments of
        Sec. III, the expansion of Sec. V), and those belong to the paper's models; every
        method and study of any other model works from the matrices alone.  A model may
        define it as a description of its masses (``oseen-dipole-streaming``: ``m_i*`` plus
        the Basset mass), which tests can compare.
        """
        raise NotImplementedError(f"model {self.name!r} does not define sphere_masses")

    # ------------------------------------------------------------------ derived
    def friction(self, x, swimmer: Swimmer):
        """Total friction coefficient ``Z = u . zeta . u`` (Eqs. 2.6, 2.10)."""
        return np.sum(self.friction_matrix(x, swimmer), axis=(-2, -1))

    def mass(self, x, swimmer: Swimmer):
        """Total mass ``M = u . m . u`` (Eqs. 2.6, 2.9)."""
        return np.sum(self.mass_matrix(x, swimmer), axis=(-2, -1))

    def mass_difference(self, x, swimmer: Swimmer):
        """``m_11(x) - m_22(x)``, the factor of ``f omega cos / 2`` in ``G_m`` (Eq. 2.13)."""
        m = self.mass_matrix(x, swimmer)
        return m[..., 0, 0] - m[..., 1, 1]

    def mass_difference_slope(self, x, swimmer: Swimmer):
        """``d(m_11 - m_22)/dx``, by a complex step (exact to rounding for analytic ``m``)."""
        return complex_step_derivative(lambda z: self.mass_difference(z, swimmer), x)

    def friction_slope(self, x, swimmer: Swimmer):
        """``dZ/dx``, by a complex step of :meth:`friction` (analytic in ``x``)."""
        return complex_step_derivative(lambda z: self.friction(z, swimmer), x)

    # ------------------------------------------------------------------ first order in f
    def first_order_response(self, swimmer: Swimmer):
        """``w``: the linear (``f -> 0``) swimming velocity per ``f omega``, as the complex
        amplitude of ``e^{+i omega t}`` (``x' = f omega cos(omega t)``):
        ``U_1(t) = Re(f omega w e^{i omega t})`` with

            (Z + i omega M) w = [(zeta_11 - zeta_22) + i omega (m_11 - m_22)]/2   at x = d,

        the linear part of Eq. 2.5 with the impetus of Eqs. 2.11-2.14.  The sphere
        velocities are ``w -+ 1/2`` (per ``f omega``).
        """
        d, omega = swimmer.d, swimmer.omega
        return 0.5 * (self.friction_difference(d, swimmer)
                      + 1j * omega * self.mass_difference(d, swimmer)) / (
            self.friction(d, swimmer) + 1j * omega * self.mass(d, swimmer))

    def mechanical_mean_force(self, swimmer: Swimmer, response=None):
        """``F_m = -<Z_1 U_1> = f^2 omega Z'(d) Im(w)/2``: the O(f^2) mean drag of the
        oscillation, ``Z_1 = Z'(d) f sin(omega t)`` against ``U_1``
        (:meth:`first_order_response`, or ``response`` if the caller has it).  With the
        mean impetus ``I_0`` the mean of Eq. 2.5 at order ``f^2`` is
        ``Z(d) mean(U) = I_0 + F_m``.
        """
        w = self.first_order_response(swimmer) if response is None else response
        return 0.5 * swimmer.f**2 * swimmer.omega * self.friction_slope(swimmer.d, swimmer) \
            * np.imag(w)

    def friction_difference(self, x, swimmer: Swimmer):
        """``zeta_11(x) - zeta_22(x)``, so that ``I_f = (dx/dt / 2)(zeta_11 - zeta_22)``."""
        zeta = self.friction_matrix(x, swimmer)
        return zeta[..., 0, 0] - zeta[..., 1, 1]

    def valid(self, swimmer: Swimmer) -> np.ndarray:
        """True where the swimmer lies in the range the model is validated for; the solvers
        flag every other point ``OUTSIDE_MODEL_RANGE`` (an untrusted status) with the note
        :attr:`validity`.  The paper's models: everywhere (they are the paper's physics,
        whatever its accuracy).

        Parameters
        ----------
        swimmer : Swimmer

        Returns
        -------
        numpy.ndarray of bool
            Of the swimmer's shape.
        """
        return np.ones(swimmer.shape, dtype=bool)

    @property
    def validity(self) -> str:
        """The range of :meth:`valid` in words (the note of ``OUTSIDE_MODEL_RANGE``)."""
        return "everywhere"

    def streaming_force(self, phase, swimmer: Swimmer):
        """An extra force on the swimmer, added to the impetus; zero in the paper's models.

        Its mean over a period may be non-zero (e.g. a steady-streaming force); all three
        methods take it into account.  ``phase`` is ``omega t``.
        """
        return 0.0

    def mean_impetus(self, swimmer: Swimmer) -> Optional[np.ndarray]:
        """The exact period mean of :meth:`impetus`, if the model knows it; else ``None``
        (the solvers then take the mean of the samples).

        In the paper's models it is zero: ``I = d(G_m + G_f)/dt`` (Eqs. 2.12, 2.15).
        """
        return None

    def impetus(self, phase, swimmer: Swimmer):
        """Impetus ``I(t)`` of Eq. 2.5 at stroke phase ``phase = omega t``.

        ``I = -d/dt(u . m . d') - u . zeta . d' + F_s`` (Eq. 2.7) with
        ``d' = (-dx/dt, dx/dt)/2`` (Eq. 2.8), i.e.
        ``I = d/dt[(dx/dt / 2)(m_11 - m_22)] + (dx/dt / 2)(zeta_11 - zeta_22) + F_s``
        with the streaming force ``F_s`` of :meth:`streaming_force`.
        """
        sin, cos = np.sin(phase), np.cos(phase)
        x = swimmer.d + swimmer.f * sin
        rate = swimmer.f * swimmer.omega * cos
        acceleration = -swimmer.f * swimmer.omega**2 * sin
        mass_part = 0.5 * (acceleration * self.mass_difference(x, swimmer)
                           + rate * rate * self.mass_difference_slope(x, swimmer))
        friction_part = 0.5 * rate * self.friction_difference(x, swimmer)
        return mass_part + friction_part + self.streaming_force(phase, swimmer)

    def coefficients(self, phase, swimmer: Swimmer, mean_impetus=None):
        """``Z``, ``M`` and ``I`` at stroke phases ``phase`` (broadcast against the swimmer).

        The solvers sample these on a phase grid; override for a fused, faster evaluation.

        Parameters
        ----------
        phase : array_like
            ``omega t``.
        swimmer : Swimmer
        mean_impetus : array_like, optional
            :meth:`mean_impetus` of these swimmers (broadcast against ``phase``), when the
            caller has it already: a model whose impetus contains that constant uses it
            instead of computing it again.  The solvers pass it only for a model whose
            :meth:`mean_impetus` is not ``None``, so an override of this method must take
            it when it overrides :meth:`mean_impetus` too.  Unused here (the generic route
            takes the constant from :meth:`streaming_force`).
        """
        x = swimmer.d + swimmer.f * np.sin(phase)
        friction, mass, drive = (self.friction(x, swimmer), self.mass(x, swimmer),
                                 self.impetus(phase, swimmer))
        return np.broadcast_arrays(friction, mass, drive)

    # ------------------------------------------------------------------ optional closed forms
    @property
    def paper_model(self) -> bool:
        """True when the paper's closed forms hold for this model: the moments of
        Secs. III-IV (``V^(1) = A R/(B + C R^2)``, Eq. 4.5), the expansion of Sec. V and
        the small-amplitude theory of Sec. VI."""
        return False

    @property
    def has_closed_form_moments(self) -> bool:
        """Whether :meth:`closed_form_moments` gives the moments (else quadrature is used)."""
        return False

    def closed_form_moments(self, swimmer: Swimmer):
        """First-harmonic moments in closed form, or ``None`` if the model has none (then
        :func:`~twosphere_cli.physics.moments.quadrature_moments` is used)."""
        return None


# --------------------------------------------------------------------------- the paper's models
@dataclasses.dataclass(frozen=True)
class OseenModel(Model):
    """The paper's models: Oseen friction (Eq. 2.1) with bare or effective masses, with or
    without the dipolar interaction (Eqs. 2.2-2.4, 2.9, 2.13).

    Parameters
    ----------
    name, description : str
    added_mass : float
        Single-sphere added-mass coefficient: ``m1 = 4/3 pi a^3 (rho_a + added_mass rho)``.
        ``0.5`` gives the effective masses ``m1* = 2 pi/3 a^3 (2 rho_a + rho)`` of Eq. 2.4,
        ``0`` the bare masses.
    dipole : bool
        Include the dipolar interaction of potential flow (Eq. 2.2); it implies
        ``added_mass = 0.5`` (Eq. 2.3).

    Notes
    -----
    The scalar coefficients (:meth:`friction`, :meth:`mass`, their differences and slope)
    and :meth:`coefficients` are all read off one pass, :meth:`_closed_forms`, that shares
    the powers of ``x``; it equals the route from the matrices to rounding (tested against
    Eqs. 2.6-2.8 evaluated from the matrices with a spectral time derivative).

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Eqs. 2.1-2.16.
    """

    added_mass: float = 0.5
    dipole: bool = False

    def __post_init__(self) -> None:
        if self.dipole and self.added_mass != 0.5:
            raise ParameterError("the dipole mass matrix (Eq. 2.2) contains the added mass "
                                 "rho/2 of each sphere: dipole=True needs added_mass=0.5")

    @property
    def paper_model(self) -> bool:
        return type(self) is OseenModel

    # ------------------------------------------------------------------ matrices
    def friction_matrix(self, x, swimmer: Swimmer):
        """Oseen friction matrix ``zeta(x)`` (Eq. 2.1)."""
        return oseen_friction_matrix(x, swimmer)

    def sphere_masses(self, swimmer: Swimmer):
        """``m1 = 4 pi/3 a^3 (rho_a + c rho)``, ``m2 = 4 pi/3 b^3 (rho_b + c rho)`` with
        ``c = added_mass`` (Eq. 2.4 for ``c = 1/2``)."""
        c = self.added_mass
        unit = 4 * np.pi / 3
        a, b = swimmer.a, swimmer.b
        return (unit * (a * a * a) * (swimmer.rho_a + c * swimmer.rho),
                unit * (b * b * b) * (swimmer.rho_b + c * swimmer.rho))

    def mass_matrix(self, x, swimmer: Swimmer):
        """Mass matrix ``m(x)``: Eq. 2.2 with the dipole, else ``diag(m1, m2)``.

        ``m = 2 pi / (3x^6 - 3a^3b^3) [[a^3 (x^6 (rho + 2 rho_a) + 2 a^3 b^3 (rho - rho_a)),
        -3 a^3 b^3 x^3 rho], [..., b^3 (...)]]`` tends to ``diag(m1*, m2*)`` (Eq. 2.3).
        """
        if not self.dipole:
            m1, m2 = self.sphere_masses(swimmer)
            zero = 0 * x
            return _symmetric(m1 + zero, m2 + zero, zero)
        a3, b3, rho = swimmer.a**3, swimmer.b**3, swimmer.rho
        x3 = x * x * x
        x6 = x3 * x3
        prefactor = 2 * np.pi / (3 * x6 - 3 * a3 * b3)
        m11 = prefactor * a3 * (x6 * (rho + 2 * swimmer.rho_a) + 2 * a3 * b3 * (rho - swimmer.rho_a))
        m22 = prefactor * b3 * (x6 * (rho + 2 * swimmer.rho_b) + 2 * a3 * b3 * (rho - swimmer.rho_b))
        return _symmetric(m11, m22, -prefactor * 3 * a3 * b3 * x3 * rho)

    # ------------------------------------------------------------------ closed forms
    def _closed_forms(self, x, swimmer: Swimmer):
        """``Z``, ``zeta_11 - zeta_22``, ``M``, ``m_11 - m_22`` and ``d(m_11 - m_22)/dx`` at
        ``x`` in one pass (the only implementation of Eqs. 2.9, 2.10, 2.13, 2.14):

        ``Z = 24 pi eta x ((a + b) x - 3ab) / (4x^2 - 9ab)`` (Eq. 2.10),
        ``zeta_11 - zeta_22 = 24 pi eta (a - b) x^2 / (4x^2 - 9ab)`` (gives Eq. 2.14), and
        with the dipole ``t = x^6 - a^3 b^3``, ``s = 2 pi rho a^3 b^3``:
        ``M = m1* + m2* - s (2x^3 - a^3 - b^3)/t`` (Eq. 2.9),
        ``m_11 - m_22 = m1* - m2* + s (a^3 - b^3)/t`` and its slope
        ``-6 s (a^3 - b^3) x^5 / t^2`` (Eq. 2.13); without it the masses are constant.
        """
        a, b = swimmer.a, swimmer.b
        x2 = x * x
        ab = a * b
        scale = 24 * np.pi * swimmer.eta / (4 * x2 - 9 * ab)
        friction = scale * x * ((a + b) * x - 3 * ab)
        friction_difference = scale * (a - b) * x2
        m1, m2 = self.sphere_masses(swimmer)
        if not self.dipole:
            zero = 0 * x
            return friction, friction_difference, m1 + m2 + zero, m1 - m2 + zero, zero
        a3, b3 = a**3, b**3
        x3 = x2 * x
        t = x3 * x3 - a3 * b3
        dipole = 2 * np.pi * swimmer.rho * a3 * b3
        mass = m1 + m2 - dipole * (2 * x3 - a3 - b3) / t
        mass_difference = m1 - m2 + dipole * (a3 - b3) / t
        slope = -6 * dipole * (a3 - b3) * (x3 * x2) / (t * t)
        return friction, friction_difference, mass, mass_difference, slope

    def friction(self, x, swimmer: Swimmer):
        """``Z(x)`` (Eq. 2.10, :meth:`_closed_forms`)."""
        return self._closed_forms(x, swimmer)[0]

    def friction_difference(self, x, swimmer: Swimmer):
        """``zeta_11 - zeta_22`` (gives Eq. 2.14, :meth:`_closed_forms`)."""
        return self._closed_forms(x, swimmer)[1]

    def mass(self, x, swimmer: Swimmer):
        """``M(x)`` (Eq. 2.9 with the dipole, else the constant ``m1 + m2``)."""
        return self._closed_forms(x, swimmer)[2]

    def mass_difference(self, x, swimmer: Swimmer):
        """``m_11 - m_22`` (:meth:`_closed_forms`)."""
        return self._closed_forms(x, swimmer)[3]

    def mass_difference_slope(self, x, swimmer: Swimmer):
        """``d(m_11 - m_22)/dx`` (:meth:`_closed_forms`; 0 without the dipole)."""
        return self._closed_forms(x, swimmer)[4]

    def mean_impetus(self, swimmer: Swimmer):
        """Zero: ``I = d(G_m + G_f)/dt`` is a total derivative (Eqs. 2.12, 2.15)."""
        return np.zeros(swimmer.shape)

    def impetus(self, phase, swimmer: Swimmer):
        """``I = dG_m/dt + I_f`` (Eqs. 2.11-2.14), ``G_m`` differentiated analytically:
        ``G_m = 1/2 f omega cos(omega t) (m_11 - m_22)`` (Eq. 2.13) and
        ``I_f = 12 pi eta omega (a - b) f cos(omega t) x^2/(4x^2 - 9ab)`` (Eq. 2.14)."""
        return self.coefficients(phase, swimmer)[2]

    def coefficients(self, phase, swimmer: Swimmer, mean_impetus=None):
        """``Z``, ``M``, ``I`` from one pass of :meth:`_closed_forms` (Eqs. 2.9-2.14); the
        mean impetus is zero and ``mean_impetus`` is not used."""
        sin, cos = np.sin(phase), np.cos(phase)
        f, omega = swimmer.f, swimmer.omega
        x = swimmer.d + f * sin
        friction, friction_difference, mass, mass_difference, slope = self._closed_forms(
            x, swimmer)
        rate = f * omega * cos
        acceleration = -f * omega * omega * sin
        drive = 0.5 * (rate * friction_difference + acceleration * mass_difference
                       + rate * rate * slope)
        return np.broadcast_arrays(friction, mass, drive)

    @property
    def has_closed_form_moments(self) -> bool:
        return self.paper_model

    def closed_form_moments(self, swimmer: Swimmer) -> Optional[Moments]:
        """The closed forms of Eqs. 3.6-3.19 with this model's sphere masses
        (:func:`~twosphere_cli.physics.moments.oseen_closed_form_moments`); ``None`` for a
        subclass, whose physics may differ."""
        if not self.paper_model:
            return None
        return oseen_closed_form_moments(swimmer, self.sphere_masses(swimmer), self.dipole)


#: The paper's models.
OSEEN = OseenModel("oseen", "bare sphere masses, no interaction (Sec. VII)",
                   added_mass=0.0, dipole=False)
OSEEN_STAR = OseenModel("oseen-star", "effective masses m* of Eq. 2.4, no interaction "
                        "(Sec. VI)", added_mass=0.5, dipole=False)
OSEEN_DIPOLE = OseenModel("oseen-dipole", "effective masses and the dipolar interaction "
                          "(Eqs. 2.2, 2.9, 2.13)", added_mass=0.5, dipole=True)

#: Registered models by name, in the order oseen, oseen-star, oseen-dipole, then
#: oseen-dipole-streaming (:mod:`.extension`, which registers itself when the package
#: ``twosphere_cli.physics`` is imported) and any registered later.  ``list(MODELS)``
#: gives the names.
MODELS: dict[str, Model] = {m.name: m for m in (OSEEN, OSEEN_STAR, OSEEN_DIPOLE)}


def register_model(model: Model) -> Model:
    """Add ``model`` to :data:`MODELS` under ``model.name`` (which must be new)."""
    if not isinstance(model, Model):
        raise TypeError(f"register_model needs a Model instance, got {type(model).__name__}")
    if model.name in MODELS and MODELS[model.name] is not model:
        raise ValueError(f"a model named {model.name!r} is already registered")
    MODELS[model.name] = model
    return model


def get_model(model) -> Model:
    """The :class:`Model` for a registered name, or ``model`` itself if it is one.  Looked
    up when used: a name registered later, or declared by another installed package
    (entry-point group ``twosphere.models``, :func:`model_names`), is found.

    Raises
    ------
    ParameterError
        (a ``ValueError``) for an unknown name or anything that is neither.
    """
    if isinstance(model, Model):
        return model
    if isinstance(model, str) and model not in MODELS:
        model_names()  # perhaps another package's
    if isinstance(model, str) and model in MODELS:
        return MODELS[model]
    if isinstance(model, str) and model in _BROKEN:  # another package's, giving no model
        raise _BROKEN[model]
    raise ParameterError(f"model = {model!r} is not known; allowed: {', '.join(MODELS)}")


def paper_model(model, what: str = "the closed forms of Secs. III-VI") -> OseenModel:
    """The :class:`OseenModel` named by ``model`` (or given), or a
    :class:`~twosphere_cli.errors.UserError` (a ``ValueError``) naming the model if it is
    not one of the paper's models (``what`` says what needs it)."""
    resolved = get_model(model)
    if not resolved.paper_model:
        raise UserError(f"model {resolved.name!r} is not one of the paper's models "
                        f"(oseen, oseen-star, oseen-dipole): {what} do not apply to it")
    return resolved


def model_names() -> list[str]:
    """Every model name: the registered ones and those of the entry-point group
    ``twosphere.models`` (each entry a :class:`Model` or a callable returning one),
    registered on the first call.  An entry that fails is kept aside and raised only for
    whoever names it (a broken plugin does not break the listing or ``--help``)."""
    for entry, loaded in entry_point_objects(MODEL_GROUP):
        if entry in _LOADED:
            continue
        _LOADED.add(entry)
        try:
            if isinstance(loaded, Exception):
                raise loaded
            model = loaded if isinstance(loaded, Model) else loaded()
            if not isinstance(model, Model):
                raise PluginError(f"entry point {entry!r} of {MODEL_GROUP!r} gives "
                                  f"{type(model).__name__}, not a Model (or a callable "
                                  "returning one)")
        except Exception as error:  # whatever the other package raises
            _BROKEN[entry] = error if isinstance(error, PluginError) else PluginError(
                f"entry point {entry!r} of {MODEL_GROUP!r} failed: {type(error).__name__}: "
                f"{error}")
            continue
        MODELS.setdefault(model.name, model)
    return list(MODELS)


def plugin_problem(name: str) -> Optional[str]:
    """Why the entry point ``name`` of ``twosphere.models`` gives no model (``None`` if it
    does, or there is none)."""
    model_names()
    return str(_BROKEN[name]) if name in _BROKEN else None


_LOADED: set = set()  # the entry points read (a callable is called once)
_BROKEN: dict = {}  # entry name -> why it gives no model

