"""Sec. VI: small-amplitude theory against the solvers and the published values.

References are independent numerics: the full first-harmonic and exact solvers extrapolated
to eps -> 0, golden-section maxima, and the large-distance limit of the general V_2.
Published values are reproduced when they round to the printed digits.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.extension_model import RETARDED
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.published import published_value, rounds_to_printed
from twosphere_cli.solvers import Status, solve
from twosphere_cli.studies import asymptotics as asy
from twosphere_cli.studies.optimize import maximize

#: The Hubert et al. swimmer of Sec. VII (ids sec7-hubert-*).
HUBERT = published_value("sec7-hubert-R-2x-od").parameters()


def reproduces(value, key: str) -> bool:
    """``value`` rounds to the published value ``key`` (all its printed digits)."""
    return rounds_to_printed(value, published_value(key).printed)


# --------------------------------------------------------------------------- Eqs. 6.1-6.6
def test_xi_asx_is_quartic_root_and_maximizer():
    xi = asy.optimal_asymptotic_ratio()
    assert reproduces(xi, "sec6-xi-asx")
    assert abs(xi**4 - 3 * xi**3 + 2 * xi**2 - 4 * xi + 2) < 1e-12
    # The root maximizes V_asx (Eq. 6.6) for sigma_a = sigma_b, whatever the density.
    for sigma in (0.0, 1.0, 8.0):
        best, _ = asy.asymptotic_optimum(sigma, sigma)
        assert float(best) == pytest.approx(xi, abs=1e-7)


def test_published_asymptotic_optimum():
    xi = asy.optimal_asymptotic_ratio()
    for sigma in (0.5, 1.0, 3.0):  # independent of the (equal) densities
        peak = asy.asymptotic_peak(xi=xi, delta=7.0, eps=0.1, sigma_a=sigma, sigma_b=sigma)
        assert reproduces(peak.V_asx * 7.0**2 / 0.1**2, "sec6-V-asxx")
        assert reproduces(peak.R_asx * (sigma + 0.5), "sec6-R-asxx-coeff")
    neutral = asy.asymptotic_peak(xi=xi, delta=7.0)  # sigma* = 3/2
    assert reproduces(neutral.R_asx, "sec6-R-asxx-neutral")


def test_published_hubert_asymptotic_peak():
    peak = asy.asymptotic_peak(**HUBERT)
    assert reproduces(peak.R_asx, "sec7-hubert-R-asx")
    assert reproduces(peak.V_asx, "sec7-hubert-V-asx")  # per eps^2


@pytest.mark.parametrize("variant", ["oseen-star", "hubert"])
def test_asymptotic_peak_is_the_maximum_over_R(variant):
    groups = dict(xi=np.array([0.3, 0.625, 0.8]), delta=5.0, eps=0.5,
                  sigma_a=np.array([1.0, 8.0, 2.0]), sigma_b=np.array([1.0, 8.0, 0.2]))
    peak = asy.asymptotic_peak(variant=variant, **groups)
    log_R, V = maximize(lambda lr: asy.asymptotic_velocity(R=np.exp(lr), variant=variant,
                                                           **groups), -8.0, 8.0, xtol=1e-12)
    np.testing.assert_allclose(np.exp(log_R), peak.R_asx, rtol=1e-6)
    np.testing.assert_allclose(V, peak.V_asx, rtol=1e-12)


@pytest.mark.parametrize("variant", ["oseen-star", "hubert"])
def test_low_and_high_frequency_limits(variant):
    groups = dict(xi=0.625, delta=3.5, eps=0.3, sigma_a=2.0, sigma_b=0.5, variant=variant)
    for R, limit in ((1e-6, asy.asymptotic_low_frequency), (1e6, asy.asymptotic_high_frequency)):
        assert asy.asymptotic_velocity(R=R, **groups) == pytest.approx(limit(R=R, **groups),
                                                                       rel=1e-9)
    # And they are not the same function: at R = R_asx each is twice V_as.
    R_x = asy.asymptotic_peak(**groups).R_asx
    for limit in (asy.asymptotic_low_frequency, asy.asymptotic_high_frequency):
        assert limit(R=R_x, **groups) == pytest.approx(2 * asy.asymptotic_velocity(R=R_x, **groups))


@pytest.mark.parametrize("model, variant", [("oseen-star", "oseen-star"),
                                            ("oseen-dipole", "oseen-star"),
                                            ("oseen", "hubert")])
def test_V_as_is_the_large_distance_limit(model, variant):
    """Eq. 6.1 is the large-delta limit of the first-harmonic V at small eps (both models,
    Sec. VI); the Hubert variant (bare densities) is that of the bare-mass Oseen model.
    The relative difference is O(1/delta)."""
    groups = dict(xi=0.4, eps=0.05, R=np.array([0.3, 3.0, 30.0]), sigma_a=1.5, sigma_b=0.7)
    errors = []
    for delta in (300.0, 3000.0):
        V1 = solve(Swimmer.from_groups(delta=delta, **groups), model).V
        V_as = asy.asymptotic_velocity(delta=delta, variant=variant, **groups)
        errors.append(np.max(np.abs(V1 / V_as - 1)))
    assert errors[1] < 3 / 3000.0
    assert 5 < errors[0] / errors[1] < 20  # first order in 1/delta


# --------------------------------------------------------------------------- Eqs. 6.7-6.16
@pytest.mark.parametrize("model", ["oseen-dipole", "oseen-star", "oseen"])
@pytest.mark.parametrize("groups", [dict(HUBERT, R=published_value("sec7-hubert-R-2x-od").value),
                                    dict(xi=0.5, delta=3.5, sigma_a=1.0, sigma_b=1.0, R=2.0),
                                    dict(xi=1.5, delta=3.0, sigma_a=0.2, sigma_b=3.0, R=7.0)])
def test_V2_is_the_small_eps_limit_of_V1_and_exact(model, groups):
    """Sec. VI: V_2 is the eps -> 0 limit of V^(1), and the first harmonic is exact there."""
    eps = np.array([0.04, 0.02])
    V2 = asy.small_amplitude_velocity(eps=1.0, model=model, **groups)
    swimmer = Swimmer.from_groups(eps=eps, **groups)
    for method in ("first-harmonic", "exact"):
        ratio = solve(swimmer, model, method).V / eps**2
        assert (4 * ratio[1] - ratio[0]) / 3 == pytest.approx(float(V2), rel=1e-7), method


def test_published_hubert_small_amplitude_peak():
    """Sec. VII: R_2x = 0.5245 / 0.5236, V_2x = 0.002194 / 0.002186 eps^2."""
    for model, suffix in (("oseen-dipole", "od"), ("oseen-star", "os")):
        for route in ("general", "closed-form"):
            peak = asy.small_amplitude_peak(model=model, route=route, **HUBERT)
            assert reproduces(peak.R_2x, f"sec7-hubert-R-2x-{suffix}"), (model, route)
            assert reproduces(peak.V_2x, f"sec7-hubert-V-2x-{suffix}"), (model, route)


@pytest.mark.parametrize("model", ["oseen-dipole", "oseen-star"])
def test_small_amplitude_peak_is_the_limit_of_the_solver_peak(model):
    """R_2x, V_2x (Eq. 6.10) against R_x^(1), V_x^(1)/eps^2 of the solver as eps -> 0."""
    eps = np.array([0.02, 0.01])
    swimmer = Swimmer.from_groups(eps=eps, R=1.0, **HUBERT)
    scaling = solve(swimmer, model).scaling
    peak = asy.small_amplitude_peak(model=model, **HUBERT)
    R_x, V_x = scaling.R_x, scaling.V_x / eps**2
    assert (4 * R_x[1] - R_x[0]) / 3 == pytest.approx(float(peak.R_2x), rel=1e-7)
    assert (4 * V_x[1] - V_x[0]) / 3 == pytest.approx(float(peak.V_2x), rel=1e-7)


@pytest.mark.parametrize("model", ["oseen-dipole", "oseen-star", "oseen"])
def test_closed_forms_equal_general_route(model):
    """Corrected Eqs. 6.13-6.16 equal the corrected Eq. 6.8 to rounding, everywhere."""
    rng = np.random.default_rng(4)
    xi = rng.uniform(0.05, 2.0, 200)
    delta = 1 + xi + rng.uniform(0.05, 10.0, 200)
    sigma_a, sigma_b = rng.uniform(0, 5, 200), rng.uniform(0, 5, 200)
    groups = dict(xi=xi, delta=delta, sigma_a=sigma_a, sigma_b=sigma_b, model=model)
    general = asy.small_amplitude_peak(route="general", **groups)
    closed = asy.small_amplitude_peak(route="closed-form", **groups)
    scale = np.abs(general.A2) + np.abs(closed.A2) + 1e-300
    assert np.max(np.abs(closed.A2 - general.A2) / scale) < 1e-12


def test_printed_forms_disagree():
    """The misprints of Eq. 6.8 and Eq. 6.16 (docs/errata.md eq-6.8, eq-6.16) are real."""
    for model in ("oseen-dipole", "oseen-star"):
        printed = asy.small_amplitude_peak(model=model, route="printed-general", **HUBERT)
        correct = asy.small_amplitude_peak(model=model, route="general", **HUBERT)
        assert abs(printed.V_2x / correct.V_2x - 1) > 0.5
    printed = asy.small_amplitude_peak(model="oseen-dipole", route="printed-closed-form",
                                       **HUBERT)
    assert not reproduces(printed.V_2x, "sec7-hubert-V-2x-od")  # 0.002149: 2 % low
    # Eq. 6.13 (Oseen*) is printed correctly: its "printed" route is the corrected one.
    star = [asy.small_amplitude_peak(model="oseen-star", route=r, **HUBERT).A2
            for r in ("printed-closed-form", "closed-form")]
    assert star[0] == pytest.approx(star[1], rel=1e-14)


# --------------------------------------------------------------------------- Figs. 3, 4
@pytest.mark.parametrize("model", ["oseen-dipole", "oseen-star"])
def test_small_amplitude_optimum(model):
    delta = np.array([2.5, 3.5, 6.0, 20.0])
    best = asy.optimize_small_amplitude(delta, model=model)
    # Against a dense scan of V_2x over xi (independent of the golden-section search).
    xi = np.linspace(1e-3, 1.0, 20001)[:, None]
    values = asy.small_amplitude_peak(xi=xi, delta=delta, model=model).V_2x
    np.testing.assert_allclose(best.xi_x, xi[np.argmax(values, axis=0), 0], atol=1e-4)
    # The search refines the scan's best point: never below it, and close to it.
    assert np.all(best.V_2xx >= values.max(axis=0) * (1 - 1e-14))
    np.testing.assert_allclose(best.V_2xx, values.max(axis=0), rtol=1e-7)
    check = asy.small_amplitude_peak(xi=best.xi_x, delta=delta, model=model)
    np.testing.assert_allclose(best.R_2xx, check.R_2x)


@pytest.mark.parametrize("model", ["oseen-dipole", "oseen-star"])
def test_small_amplitude_optimum_approaches_asymptotics(model):
    """Figs. 3, 4: xi_x -> 0.549 and V_2xx delta^2/eps^2 -> 0.05647 at large delta."""
    delta = np.array([1e2, 1e3, 1e5])
    best = asy.optimize_small_amplitude(delta, model=model)
    assert reproduces(best.xi_x[-1], "sec6-xi-asx")
    assert reproduces(best.V_2xx[-1] * delta[-1] ** 2, "sec6-V-asxx")
    _, limit = asy.asymptotic_optimum()  # V_asxx delta^2/eps^2 of Eq. 6.6 at xi_asx
    gap = np.abs(best.V_2xx * delta**2 / limit - 1)
    assert np.all(np.diff(gap) < 0) and np.all(best.status == 0)


def test_optimum_table():
    delta = np.array([3.0, 5.0, 10.0])
    table = asy.small_amplitude_optimum_table(delta)
    assert list(table.columns) == ["delta", "model", "xi_x", "R_2xx", "V_2xx_per_eps2",
                                   "xi_asx", "V_asxx_per_eps2", "status", "note"]
    assert len(table) == 6 and set(table.model) == {"oseen-dipole", "oseen-star"}
    assert all(reproduces(v, "sec6-V-asxx") for v in table.V_asxx_per_eps2 * table.delta**2)
    assert all(reproduces(v, "sec6-xi-asx") for v in table.xi_asx)
    assert (table.status == 0).all() and (table.note == "").all()
    od = table[table.model == "oseen-dipole"]
    expected = asy.optimize_small_amplitude(delta, model="oseen-dipole")
    np.testing.assert_allclose(od.xi_x, expected.xi_x)


def test_closed_forms_are_refused_for_a_model_that_is_not_the_papers():
    for function in (asy.small_amplitude_peak, asy.small_amplitude_velocity):
        with pytest.raises(ValueError, match="retarded-test"):
            function(model=RETARDED, **({"eps": 0.1, "R": 1.0} if function is
                                        asy.small_amplitude_velocity else {}), **HUBERT)


def test_small_amplitude_optimum_at_huge_delta_is_noted():
    """delta = 1e290 overflows the closed forms: NaN with a status, not a silent NaN."""
    best = asy.optimize_small_amplitude(np.array([5.0, 1e290]))
    assert best.status[0] == 0 and best.status[1] & Status.NON_FINITE_OUTPUT
