"""Sec. III: the paper's closed-form moments against quadrature over a period."""

from __future__ import annotations

import numpy as np
import pytest

from tests import moment_reference as reference
from tests.conftest import PAPER_MODELS, swimmer_spread
from tests.extension_model import RETARDED
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.physics import moments
from twosphere_cli.physics.models import get_model

FIELDS = ("Z0", "Z1s", "M0", "M1s", "I1c", "I1s")


@pytest.mark.parametrize("model", PAPER_MODELS)
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_closed_forms_match_quadrature(model, seed):
    swimmer = swimmer_spread(seed, n=60)
    model = get_model(model)
    closed = moments.closed_form_moments(swimmer, model)
    numeric = moments.quadrature_moments(swimmer, model, samples=512)
    # Scale each moment by its natural size so that vanishing moments (tiny strokes,
    # xi = 1) are compared on the scale of the physics, not relative to zero.
    scales = dict(
        Z0=numeric.Z0, Z1s=numeric.Z0, M0=numeric.M0, M1s=numeric.M0 + 1e-300,
        I1c=numeric.Z0 * swimmer.omega * swimmer.f + 1e-300,
        I1s=(numeric.M0 + 1e-300) * swimmer.omega**2 * swimmer.f + 1e-300,
    )
    for field in FIELDS:
        error = np.abs(getattr(closed, field) - getattr(numeric, field)) / np.abs(scales[field])
        assert np.max(error) < 1e-10, (field, np.max(error))


def test_closed_forms_relative_accuracy_away_from_zero():
    """Moments that do not vanish agree to ~1e-10 *relative* (a != 1, touching included)."""
    swimmer = swimmer_spread(7, n=60)
    model = get_model("oseen-dipole")
    closed = moments.closed_form_moments(swimmer, model)
    numeric = moments.quadrature_moments(swimmer, model, samples=512)
    for field in FIELDS:
        c, q = getattr(closed, field), getattr(numeric, field)
        big = np.abs(q) > 1e-6 * np.abs(numeric.Z0)
        np.testing.assert_allclose(c[big], q[big], rtol=1e-10, err_msg=field)


def test_zero_amplitude_moments_vanish():
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.5, eps=0.0, R=2.0)
    values = moments.closed_form_moments(swimmer, get_model("oseen-dipole"))
    for field in ("Z1s", "M1s", "I1c", "I1s"):
        assert getattr(values, field) == 0.0


def test_small_amplitude_limits_are_stable():
    """The rewritten closed forms keep full precision where Eq. 3.8 etc. cancel: the ratio
    moment/eps tends to a constant as eps -> 0 (the package's fused kernel and the
    reference's single-moment forms alike)."""
    eps = np.array([1e-2, 1e-4, 1e-6, 1e-8])
    unit = Swimmer.from_groups(xi=0.5, delta=3.5, eps=eps, R=1.0, sigma_a=0.0, sigma_b=0.0)
    fused = moments.oseen_closed_form_moments(unit, (0.0, 0.0), dipole=True)
    single = reference.scaled_moments(0.5, 3.5, eps)
    for values, fields in ((single, ("z1s", "m1s", "j1cf", "j1sm")),
                           (fused, ("Z1s", "M1s", "I1c", "I1s"))):
        for field in fields:
            ratio = getattr(values, field) / eps
            np.testing.assert_allclose(ratio[1:], ratio[-1], rtol=1e-7, err_msg=field)


def test_scaled_moments_definitions(spread):
    """Eq. 4.1: Z_0 = eta a z_0, M_0int = rho a^3 m_0i, I_1cf = eta omega a^2 j_1cf, ...
    (the reference's single-moment functions, dimensional against dimensionless)."""
    scaled = reference.scaled_moments(spread.xi, spread.delta, spread.eps)
    a, eta, rho, omega = spread.a, spread.eta, spread.rho, spread.omega
    np.testing.assert_allclose(reference.mean_friction(spread), eta * a * scaled.z0, rtol=1e-13)
    np.testing.assert_allclose(reference.friction_sine_moment(spread), eta * a * scaled.z1s,
                               rtol=1e-12)
    np.testing.assert_allclose(reference.interaction_mass(spread), rho * a**3 * scaled.m0i,
                               rtol=1e-12)
    np.testing.assert_allclose(reference.mass_sine_moment(spread), rho * a**3 * scaled.m1s,
                               rtol=1e-12)
    np.testing.assert_allclose(reference.impetus_cosine_moment(spread),
                               eta * omega * a**2 * scaled.j1cf, rtol=1e-12)
    R = spread.R
    np.testing.assert_allclose(reference.dipole_impetus_moment(spread),
                               R * eta * omega * a**2 * scaled.j1sm, rtol=1e-12)


def test_closed_forms_are_the_paper_models_only(spread):
    """A model that is not the paper's has no closed-form moments (it would need its own);
    the paper's closed forms refuse it by name (Sec. VI's laws likewise)."""
    from twosphere_cli.physics.models import paper_model

    with pytest.raises(ValueError, match="retarded-test"):
        moments.closed_form_moments(spread, RETARDED)
    with pytest.raises(ValueError, match="retarded-test"):
        paper_model(RETARDED)
    quadrature = moments.quadrature_moments(spread, RETARDED)
    assert np.all(np.isfinite(quadrature.I0)) and np.any(quadrature.I0 != 0)


def test_quadrature_mean_impetus_of_the_paper_models_is_exactly_zero(spread):
    """The paper's models know their mean impetus (zero, Eq. 3.4), the quadrature takes it."""
    for model in PAPER_MODELS:
        assert np.all(moments.quadrature_moments(spread, get_model(model)).I0 == 0)
