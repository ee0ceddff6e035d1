"""The fused, blockwise fast paths agree with the plain single-formula implementations."""

from __future__ import annotations

import numpy as np
import pytest

from tests import moment_reference as reference
from tests.conftest import swimmer_spread
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.physics import moments
from twosphere_cli.physics.models import get_model
from twosphere_cli.solvers import solve


def _groups_spread(n=600, seed=11):
    rng = np.random.default_rng(seed)
    xi = rng.uniform(0.1, 5, n)
    gap = 10 ** rng.uniform(-3, 1, n)
    fraction = rng.uniform(0, 1, n)
    fraction[:60] = 1.0  # touching
    fraction[60:80] = 1e-4  # tiny stroke
    fraction[80:90] = 0.0
    return Swimmer.from_groups(
        xi=xi, delta=1 + xi + gap, eps=fraction * gap, R=10 ** rng.uniform(-3, 3, n),
        sigma_a=rng.uniform(0, 3, n), sigma_b=rng.uniform(0, 3, n),
    )


@pytest.mark.parametrize("model", ["oseen", "oseen-star", "oseen-dipole"])
@pytest.mark.parametrize("make", [_groups_spread, lambda: swimmer_spread(4, 200)])
def test_fused_moments_equal_single_moment_functions(model, make):
    """The package's fused real-arithmetic kernel against the one-function-per-moment
    complex forms of tests/moment_reference.py (no shared code)."""
    swimmer = make()
    model = get_model(model)
    fused = moments.closed_form_moments(swimmer, model)
    masses = model.sphere_masses(swimmer)
    single = dict(
        Z0=reference.mean_friction(swimmer),
        Z1s=reference.friction_sine_moment(swimmer),
        M0=reference.mean_mass(swimmer, masses, model.dipole),
        M1s=reference.mass_sine_moment(swimmer, model.dipole),
        I1c=reference.impetus_cosine_moment(swimmer),
        I1s=reference.impetus_sine_moment(swimmer, masses, model.dipole),
    )
    # Z1s passes through zero (at d = 3b/2 in units a = 1), so compare against the size of
    # its two cancelling terms, 9 pi eta sqrt(ab) (a + b) f / (2d)^2 -> use Z0 f / d as scale.
    f_over_d = swimmer.f / swimmer.d
    scales = dict(Z0=abs(single["Z0"]), Z1s=abs(single["Z0"]) * f_over_d,
                  M0=abs(single["M0"]), M1s=abs(single["M0"]) * f_over_d + 1e-300,
                  I1c=abs(single["I1c"]) + 1e-300, I1s=abs(single["I1s"]) + 1e-300)
    for name, value in single.items():
        got = getattr(fused, name)
        assert got.shape == value.shape
        np.testing.assert_array_less(np.abs(got - value), 1e-12 * scales[name] + 1e-300,
                                     err_msg=name)


def test_fused_moments_are_exactly_zero_at_zero_amplitude():
    swimmer = Swimmer.from_groups(xi=[0.5, 2.0], delta=4.0, eps=0.0, R=2.0)
    values = moments.closed_form_moments(swimmer, get_model("oseen-dipole"))
    for name in ("Z1s", "M1s", "I1c", "I1s"):
        assert np.all(getattr(values, name) == 0.0), name


def test_first_harmonic_blocks_do_not_change_results(monkeypatch):
    """Blockwise evaluation is elementwise: any block size gives identical results."""
    swimmer = _groups_spread(n=1000)
    grid = Swimmer.from_groups(xi=np.linspace(0.3, 2, 7)[:, None], delta=4.0,
                               eps=np.linspace(0, 1.0, 5)[None, :], R=3.0)
    from twosphere_cli.solvers import first_harmonic

    reference = [solve(s, "oseen-dipole", "first-harmonic") for s in (swimmer, grid)]
    monkeypatch.setattr(first_harmonic, "BLOCK", 37)
    monkeypatch.setattr(moments, "BLOCK", 11)
    for s, ref in zip((swimmer, grid), reference):
        got = solve(s, "oseen-dipole", "first-harmonic")
        assert got.V.shape == s.shape and got.coefficients.shape == s.shape + (2,)
        np.testing.assert_array_equal(got.V, ref.V)
        np.testing.assert_array_equal(got.coefficients, ref.coefficients)
        np.testing.assert_array_equal(got.scaling.A, ref.scaling.A)
        np.testing.assert_array_equal(got.moments.M1s, ref.moments.M1s)
