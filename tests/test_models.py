"""Sec. II: the Model table, and the scalar coefficients of Eq. 2.5 from the matrices."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import twosphere_cli as ts
from tests.conftest import PAPER_MODELS
from tests.extension_model import RETARDED, SWITCHED_OFF
from twosphere_cli.physics import models
from twosphere_cli.physics.models import MODELS, OSEEN_DIPOLE, OSEEN_STAR, Model, get_model
from twosphere_cli.physics.moments import fourier_coefficients, phase_grid

SAMPLES = 256
ALL_MODELS = [*MODELS.values(), RETARDED]


def spectral_derivative(values):
    """d/dtau of periodic samples on the phase grid (trailing axis)."""
    c = np.fft.rfft(values, axis=-1)
    k = np.arange(c.shape[-1])
    return np.fft.irfft(1j * k * c, n=values.shape[-1], axis=-1)


def phase_and_swimmer(swimmer):
    return phase_grid(SAMPLES), swimmer.expand()


# ----------------------------------------------------------------------------- the table
def test_registry_is_ordered_and_shared_with_the_api():
    assert list(MODELS) == ["oseen", "oseen-star", "oseen-dipole", "oseen-dipole-streaming"]
    assert PAPER_MODELS == ["oseen", "oseen-star", "oseen-dipole"]
    assert "oseen" in ts.MODELS and ts.MODELS is MODELS
    assert all(get_model(name) is model for name, model in MODELS.items())
    assert get_model(OSEEN_STAR) is OSEEN_STAR
    with pytest.raises(ValueError, match="allowed: oseen, oseen-star, oseen-dipole, "
                                         "oseen-dipole-streaming"):
        get_model("stokes")


def test_added_mass_is_defined_once_per_model(spread):
    """Bare masses for oseen; bare plus rho/2 per unit volume (Eq. 2.4) for the others."""
    volume_a = 4 * np.pi / 3 * spread.a**3
    volume_b = 4 * np.pi / 3 * spread.b**3
    for model, added in (("oseen", 0.0), ("oseen-star", 0.5), ("oseen-dipole", 0.5)):
        m1, m2 = get_model(model).sphere_masses(spread)
        np.testing.assert_allclose(m1, volume_a * (spread.rho_a + added * spread.rho), rtol=1e-14)
        np.testing.assert_allclose(m2, volume_b * (spread.rho_b + added * spread.rho), rtol=1e-14)


def test_register_a_new_model_and_use_it_by_name(monkeypatch):
    monkeypatch.setattr(models, "MODELS", dict(MODELS))
    models.register_model(RETARDED)
    assert models.get_model("retarded-test") is RETARDED
    with pytest.raises(ValueError, match="already registered"):
        models.register_model(dataclasses.replace(RETARDED, description="another"))
    with pytest.raises(TypeError):
        models.register_model("retarded-test")


def test_dipole_needs_the_added_mass():
    with pytest.raises(ValueError, match="added_mass"):
        models.OseenModel("bad", added_mass=0.0, dipole=True)


# ----------------------------------------------------------------------------- Eqs. 2.6-2.16
@pytest.mark.parametrize("matrix, scalar", [("friction_matrix", "friction"),
                                            ("mass_matrix", "mass")])
@pytest.mark.parametrize("model", ALL_MODELS, ids=lambda m: m.name)
def test_scalar_coefficients_are_u_matrix_u(spread, model, matrix, scalar):
    """Z = u . zeta . u and M = u . m . u (Eq. 2.6), u = (1, 1)."""
    tau, sw = phase_and_swimmer(spread)
    x = sw.d + sw.f * np.sin(tau)
    summed = getattr(model, matrix)(x, sw).sum(axis=(-1, -2))
    np.testing.assert_allclose(summed, getattr(model, scalar)(x, sw), rtol=1e-12)


def test_dipole_mass_matrix_tends_to_effective_masses(spread):
    far = OSEEN_DIPOLE.mass_matrix(1e6 * spread.d, spread)
    m1, m2 = OSEEN_STAR.sphere_masses(spread)
    np.testing.assert_allclose(far[..., 0, 0], m1, rtol=1e-12)
    np.testing.assert_allclose(far[..., 1, 1], m2, rtol=1e-12)
    np.testing.assert_allclose(far[..., 0, 1], 0, atol=1e-12 * np.max(m1))


@pytest.mark.parametrize("model", ALL_MODELS, ids=lambda m: m.name)
def test_impetus_from_matrices(spread, model):
    """I = -d/dt(u.m.d') - u.zeta.d' + F_s (Eq. 2.7), built from the matrices and
    differentiated spectrally, equals the model's impetus (analytic in the paper's models,
    the generic complex-step route in the test model)."""
    tau, sw = phase_and_swimmer(spread)
    x = sw.d + sw.f * np.sin(tau)
    rate = sw.f * sw.omega * np.cos(tau)
    d_dot = np.stack([-rate / 2, rate / 2], axis=-1)
    m_d = np.einsum("...ij,...j->...i", model.mass_matrix(x, sw), d_dot).sum(-1)
    zeta_d = np.einsum("...ij,...j->...i", model.friction_matrix(x, sw), d_dot).sum(-1)
    from_matrices = -sw.omega * spectral_derivative(m_d) - zeta_d + model.streaming_force(tau, sw)
    analytic = model.impetus(tau, sw)
    scale = np.max(np.abs(analytic), axis=-1, keepdims=True)
    np.testing.assert_allclose(from_matrices / scale, analytic / scale, atol=1e-11)


def test_friction_impetus_is_derivative_of_G_f(spread):
    """Eq. 2.15: I_f = dG_f/dt with G_f of Eq. 2.16 (the massless Oseen impetus is I_f)."""
    t = phase_grid(SAMPLES) / spread.expand().omega
    sw = spread.expand()
    derivative = sw.omega * spectral_derivative(models.friction_impetus_potential(t, sw))
    massless = dataclasses.replace(sw, rho=0 * sw.rho, rho_a=0 * sw.rho_a, rho_b=0 * sw.rho_b)
    direct = models.OSEEN.impetus(sw.omega * t, massless)
    scale = np.max(np.abs(direct), axis=-1, keepdims=True)
    np.testing.assert_allclose(derivative / scale, direct / scale, atol=1e-10)


@pytest.mark.parametrize("model", PAPER_MODELS)
def test_impetus_has_zero_mean(spread, model):
    """Eqs. 2.12, 2.15: I is a total derivative, so its mean vanishes (model.mean_impetus)."""
    model = get_model(model)
    tau, sw = phase_and_swimmer(spread)
    drive = model.impetus(tau, sw)
    mean = fourier_coefficients(drive)[..., 0].real
    assert np.all(np.abs(mean) <= 1e-13 * np.max(np.abs(drive), axis=-1))
    assert np.all(model.mean_impetus(spread) == 0)


def test_test_model_has_a_steady_force(spread):
    tau, sw = phase_and_swimmer(spread)
    mean = RETARDED.impetus(tau, sw).mean(-1)
    expected = RETARDED.streaming_force(tau, sw).mean(-1)
    np.testing.assert_allclose(mean, expected, rtol=1e-9)
    assert np.any(np.abs(mean) > 0) and RETARDED.mean_impetus(spread) is None


@pytest.mark.parametrize("model", PAPER_MODELS)
def test_fused_coefficients_equal_the_generic_route(spread, model):
    """OseenModel's fused Z, M, I equal the base Model's route from the matrices (sums of
    entries, complex-step slope of the mass difference): the defaults a new model gets."""
    model = get_model(model)
    tau, sw = phase_and_swimmer(spread)
    fused = model.coefficients(tau, sw)
    generic = Model.coefficients(model, tau, sw)
    for got, want in zip(fused, generic):
        scale = np.max(np.abs(want), axis=-1, keepdims=True) + 1e-300
        np.testing.assert_allclose(got / scale, want / scale, atol=1e-13)
    assert model.paper_model and not RETARDED.paper_model


def test_switched_off_test_model_is_oseen_dipole(spread):
    tau, sw = phase_and_swimmer(spread)
    for got, want in zip(SWITCHED_OFF.coefficients(tau, sw), OSEEN_DIPOLE.coefficients(tau, sw)):
        scale = np.max(np.abs(want), axis=-1, keepdims=True) + 1e-300
        np.testing.assert_allclose(got / scale, want / scale, atol=1e-13)
