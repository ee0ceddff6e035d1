"""Sec. II: the scalar coefficients of Eq. 2.5 follow from the matrices (Eqs. 2.1-2.15)."""

from __future__ import annotations

import numpy as np
import pytest

from twosphere_cli.params import MODELS
from twosphere_cli.physics import models
from twosphere_cli.physics.moments import fourier_coefficients, phase_grid

SAMPLES = 256


def spectral_derivative(values):
    """d/dtau of periodic samples on the phase grid (trailing axis)."""
    c = np.fft.rfft(values, axis=-1)
    k = np.arange(c.shape[-1])
    return np.fft.irfft(1j * k * c, n=values.shape[-1], axis=-1)


def time_grid(swimmer):
    expanded = swimmer.expand()
    return phase_grid(SAMPLES) / expanded.omega, expanded


def test_friction_coefficient_is_u_zeta_u(spread):
    t, sw = time_grid(spread)
    x = models.distance(t, sw)
    zeta = models.friction_matrix(x, sw)
    np.testing.assert_allclose(zeta.sum(axis=(-1, -2)), models.friction_coefficient(x, sw), rtol=1e-13)


@pytest.mark.parametrize("model", MODELS)
def test_total_mass_is_u_m_u(spread, model):
    t, sw = time_grid(spread)
    x = models.distance(t, sw)
    m = models.mass_matrix(x, sw, model)
    np.testing.assert_allclose(m.sum(axis=(-1, -2)), models.total_mass(x, sw, model), rtol=1e-12)


def test_dipole_mass_matrix_tends_to_effective_masses(spread):
    far = models.mass_matrix(1e6 * spread.d, spread, "oseen-dipole")
    m1, m2 = models.sphere_masses(spread, "oseen-star")
    np.testing.assert_allclose(far[..., 0, 0], m1, rtol=1e-12)
    np.testing.assert_allclose(far[..., 1, 1], m2, rtol=1e-12)
    np.testing.assert_allclose(far[..., 0, 1], 0, atol=1e-12 * np.max(m1))


@pytest.mark.parametrize("model", MODELS)
def test_impetus_from_matrices(spread, model):
    """I = -d/dt(u.m.d') - u.zeta.d' (Eq. 2.7), built from the matrices and differentiated
    spectrally, equals the analytic dG_m/dt + I_f of Eqs. 2.11-2.13."""
    t, sw = time_grid(spread)
    x = models.distance(t, sw)
    rate = models.distance_rate(t, sw)
    d_dot = np.stack([-rate / 2, rate / 2], axis=-1)
    m_d = np.einsum("...ij,...j->...i", models.mass_matrix(x, sw, model), d_dot).sum(-1)
    zeta_d = np.einsum("...ij,...j->...i", models.friction_matrix(x, sw), d_dot).sum(-1)
    from_matrices = -sw.omega * spectral_derivative(m_d) - zeta_d
    analytic = models.impetus(t, sw, model)
    scale = np.max(np.abs(analytic), axis=-1, keepdims=True)
    np.testing.assert_allclose(from_matrices / scale, analytic / scale, atol=1e-11)
    np.testing.assert_allclose(models.mass_impetus_potential(t, sw, model), -m_d, rtol=1e-11,
                               atol=1e-12 * np.max(np.abs(m_d)))


def test_friction_impetus_is_derivative_of_G_f(spread):
    """Eq. 2.14: I_f = dG_f/dt with G_f of Eq. 2.15."""
    t, sw = time_grid(spread)
    derivative = sw.omega * spectral_derivative(models.friction_impetus_potential(t, sw))
    direct = models.friction_impetus(t, sw)
    scale = np.max(np.abs(direct), axis=-1, keepdims=True)
    np.testing.assert_allclose(derivative / scale, direct / scale, atol=1e-10)


@pytest.mark.parametrize("model", MODELS)
def test_impetus_has_zero_mean(spread, model):
    t, sw = time_grid(spread)
    drive = models.impetus(t, sw, model)
    mean = fourier_coefficients(drive)[..., 0].real
    assert np.all(np.abs(mean) <= 1e-13 * np.max(np.abs(drive), axis=-1))
