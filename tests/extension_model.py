"""A model that is not the paper's, to test that every method and study works on any model.

It has what the extension model of a later issue needs: coefficients that depend on the
frequency (an unsteady-Stokes-like friction ``6 pi eta a c sqrt(R/2)`` added to each
sphere's own friction, and a Basset-like mass ``~ rho a^3 sqrt(2/R)``), and a force of
non-zero mean on the swimmer (a steady-streaming-like force).  It is defined only through
the generic :class:`~twosphere_cli.physics.models.Model` interface (matrices, sphere
masses, streaming force), so the defaults of the base class are exercised too.  Its physics
is made up for testing; only its structure matters.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from twosphere_cli.physics.models import OSEEN_DIPOLE, Model, oseen_friction_matrix


@dataclasses.dataclass(frozen=True)
class RetardedTestModel(Model):
    """Oseen-Dipole plus frequency-dependent friction and mass and a steady force.

    ``stokes_layer``, ``basset`` and ``streaming`` scale the three additions; all zero gives
    the Oseen-Dipole model (through the generic route, not its fused closed forms).
    """

    stokes_layer: float = 0.3
    basset: float = 0.2
    streaming: float = 0.05

    def _extra_friction(self, swimmer):
        R_a = swimmer.a**2 * swimmer.omega * swimmer.rho / swimmer.eta
        R_b = swimmer.b**2 * swimmer.omega * swimmer.rho / swimmer.eta
        return (6 * np.pi * swimmer.eta * swimmer.a * self.stokes_layer * np.sqrt(R_a / 2),
                6 * np.pi * swimmer.eta * swimmer.b * self.stokes_layer * np.sqrt(R_b / 2))

    def _extra_mass(self, swimmer):
        with np.errstate(divide="ignore", invalid="ignore"):
            R = swimmer.a**2 * swimmer.omega * swimmer.rho / swimmer.eta
            root = np.where(R > 0, np.sqrt(2 / np.where(R > 0, R, 1.0)), 0.0)
        return (self.basset * swimmer.rho * swimmer.a**3 * root,
                self.basset * swimmer.rho * swimmer.b**3 * root)

    def friction_matrix(self, x, swimmer):
        zeta = oseen_friction_matrix(x, swimmer)
        extra_a, extra_b = self._extra_friction(swimmer)
        zeta = zeta.astype(np.result_type(zeta, float), copy=True)
        zeta[..., 0, 0] = zeta[..., 0, 0] + extra_a
        zeta[..., 1, 1] = zeta[..., 1, 1] + extra_b
        return zeta

    def mass_matrix(self, x, swimmer):
        m = OSEEN_DIPOLE.mass_matrix(x, swimmer)
        extra_a, extra_b = self._extra_mass(swimmer)
        m = m.astype(np.result_type(m, float), copy=True)
        m[..., 0, 0] = m[..., 0, 0] + extra_a
        m[..., 1, 1] = m[..., 1, 1] + extra_b
        return m

    def sphere_masses(self, swimmer):
        m1, m2 = OSEEN_DIPOLE.sphere_masses(swimmer)
        extra_a, extra_b = self._extra_mass(swimmer)
        return m1 + extra_a, m2 + extra_b

    def streaming_force(self, phase, swimmer):
        # mean streaming * rho (f omega)^2 a^2 (a - b)/(a + b) / 2, and a second harmonic
        return (self.streaming * swimmer.rho * (swimmer.f * swimmer.omega) ** 2 * swimmer.a**2
                * (swimmer.a - swimmer.b) / (swimmer.a + swimmer.b) * np.cos(phase) ** 2)


#: The test model, and the same with its additions switched off.
RETARDED = RetardedTestModel("retarded-test", "test model: retarded friction, steady force")
SWITCHED_OFF = RetardedTestModel("retarded-off", "test model with its additions off",
                                 stokes_layer=0.0, basset=0.0, streaming=0.0)
