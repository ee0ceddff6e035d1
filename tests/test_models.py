"""Sec. II: the Model table, and the scalar coefficients of Eq. 2.5 from the matrices."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import twosphere_cli as ts
from tests.conftest import PAPER_MODELS, coefficients_from_matrices, spectral_derivative
from tests.extension_model import RETARDED, SWITCHED_OFF
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.physics import models
from twosphere_cli.physics.models import MODELS, OSEEN_DIPOLE, OSEEN_STAR, Model, get_model
from twosphere_cli.physics.moments import fourier_coefficients, phase_grid

SAMPLES = 256
ALL_MODELS = [*MODELS.values(), RETARDED]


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


def _potential_flow_added_mass(radius, rho):
    """Twice the kinetic energy of the fluid around a sphere moving at unit speed, by
    quadrature: the dipole potential ``phi = -a^3 cos(theta)/(2 r^2)`` has
    ``u_r = a^3 cos/r^3``, ``u_theta = a^3 sin/(2 r^3)``; ``m_add = rho int |u|^2 dV``."""
    from scipy.integrate import dblquad

    def density(theta, r):
        u_r = radius**3 * np.cos(theta) / r**3
        u_theta = radius**3 * np.sin(theta) / (2 * r**3)
        return (u_r**2 + u_theta**2) * 2 * np.pi * r**2 * np.sin(theta)

    energy, _ = dblquad(density, radius, np.inf, 0.0, np.pi, epsabs=0, epsrel=1e-12)
    return rho * energy


def test_sphere_masses_are_the_bare_mass_plus_the_potential_flow_added_mass():
    """Eqs. 2.3, 2.4 from their physics: the bare mass is the density integrated over the
    ball, the added mass of Oseen* and Oseen-Dipole that of the potential flow around the
    sphere (the kinetic energy of the dipole flow, by quadrature), none for Oseen; and the
    dipole mass matrix tends to the same far apart."""
    from scipy.integrate import quad

    swimmer = Swimmer.from_units(a=0.7, b=1.9, d=4.0, f=0.5, eta=1.3, rho=1.7, rho_a=2.3,
                                 rho_b=0.4, omega=2.0)
    ball = [quad(lambda r: 4 * np.pi * r**2, 0, radius, epsrel=1e-13)[0]
            for radius in (0.7, 1.9)]
    bare = np.array([ball[0] * 2.3, ball[1] * 0.4])
    added = np.array([_potential_flow_added_mass(radius, 1.7) for radius in (0.7, 1.9)])
    for model, with_added in (("oseen", False), ("oseen-star", True), ("oseen-dipole", True)):
        masses = np.array(get_model(model).sphere_masses(swimmer), dtype=float).ravel()
        np.testing.assert_allclose(masses, bare + (added if with_added else 0), rtol=1e-10)
    far = OSEEN_DIPOLE.mass_matrix(1e6 * swimmer.d, swimmer)
    np.testing.assert_allclose([far[..., 0, 0], far[..., 1, 1]], bare + added, rtol=1e-10)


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
    from_matrices = coefficients_from_matrices(model, tau, sw)[2]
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
def test_fused_coefficients_equal_the_route_from_the_matrices(spread, model):
    """OseenModel's fused Z, M, I (closed forms sharing the powers of x) equal Eqs. 2.6-2.8
    evaluated from its matrices, the time derivative of the impetus taken spectrally
    (:func:`tests.conftest.coefficients_from_matrices`, which uses no closed form; the
    old test compared the fused impetus with itself), and so does the base Model's route
    a new model inherits."""
    model = get_model(model)
    tau, sw = phase_and_swimmer(spread)
    fused = model.coefficients(tau, sw)
    reference = coefficients_from_matrices(model, tau, sw)
    generic = Model.coefficients(model, tau, sw)
    for got, base, want, tolerance in zip(fused, generic, reference, (1e-13, 1e-13, 1e-11)):
        scale = np.max(np.abs(want), axis=-1, keepdims=True) + 1e-300
        np.testing.assert_allclose(got / scale, want / scale, atol=tolerance)
        np.testing.assert_allclose(base / scale, want / scale, atol=tolerance)
    assert model.paper_model and not RETARDED.paper_model


def test_switched_off_test_model_is_oseen_dipole(spread):
    tau, sw = phase_and_swimmer(spread)
    for got, want in zip(SWITCHED_OFF.coefficients(tau, sw), OSEEN_DIPOLE.coefficients(tau, sw)):
        scale = np.max(np.abs(want), axis=-1, keepdims=True) + 1e-300
        np.testing.assert_allclose(got / scale, want / scale, atol=1e-13)


def test_physics_imports_run_one_way():
    """moments <- models <- extension: no module of physics imports one above it (the
    extension used to be imported at the bottom of models, moments imported models back)."""
    import ast
    import pathlib

    order = ["moments", "models", "extension"]
    root = pathlib.Path(models.__file__).parent
    for position, name in enumerate(order):
        tree = ast.parse((root / f"{name}.py").read_text())
        imported = {node.module.rsplit(".", 1)[-1] for node in ast.walk(tree)
                    if isinstance(node, ast.ImportFrom) and node.module and node.level == 1}
        imported |= {alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                     and node.level == 1 and node.module is None for alias in node.names}
        assert not imported & set(order[position + 1:]), (name, imported)
