"""Property tests (hypothesis): symmetries and limits every method must obey."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import twosphere_cli as ts
from tests.conftest import groups

METHODS = st.sampled_from(["first-harmonic", "harmonics", "exact"])
MODELS = st.sampled_from(list(ts.MODELS))
PAPER_MODELS = st.sampled_from([name for name, m in ts.MODELS.items() if m.paper_model])


def options(method):
    return {"harmonics": 8} if method == "harmonics" else {}


def exchanged(g):
    """The same swimmer with the spheres' labels exchanged (b becomes the unit length)."""
    xi = g["xi"]
    return dict(xi=1 / xi, delta=g["delta"] / xi, eps=g["eps"] / xi, R=g["R"] * xi**2,
                sigma_a=g["sigma_b"], sigma_b=g["sigma_a"])


@settings(max_examples=60, deadline=None)
@given(groups(), MODELS, METHODS)
def test_exchanging_spheres_reverses_swimming(g, model, method):
    """Exchanging the spheres reverses the swimming: V(b, a, rho_b, rho_a) b = -V(a, b, rho_a, rho_b) a."""
    V = ts.solution(**g, model=model, method=method, **options(method)).V
    V_swapped = ts.solution(**exchanged(g), model=model, method=method, **options(method)).V
    scale = abs(ts.solution(**g, model=model, method=method, **options(method)).U1c) + abs(V)
    assert abs(V_swapped * g["xi"] + V) <= 1e-9 * scale + 1e-15


@settings(max_examples=40, deadline=None)
@given(groups(), MODELS, METHODS)
def test_velocity_vanishes_like_eps_squared(g, model, method):
    """V = v2 eps^2 + v4 eps^4 + ...: V/eps^2 has a finite limit, approached like eps^2
    (successive differences of V/eps^2 at eps, eps/2, eps/4 shrink by a factor 4).

    The factor 4 holds once v4 eps^2 dominates v6 eps^4; where v4 happens to be small the
    largest strokes are not yet in that regime, so the check uses the smallest strokes whose
    differences are still above the rounding floor."""
    eps = 0.04 / 2.0 ** np.arange(5) * (g["delta"] - 1 - g["xi"])
    V = ts.solution(**{**g, "eps": eps}, model=model, method=method, **options(method)).V
    ratio = V / eps**2
    assert np.all(np.isfinite(ratio))
    differences = ratio[:-1] - ratio[1:]
    above_floor = np.flatnonzero(np.abs(differences[1:]) > 1e-7 * abs(ratio[-1]) + 1e-13)
    if above_floor.size:
        i = above_floor[-1]  # the smallest strokes still above rounding
        coarse, fine = differences[i], differences[i + 1]
        # Where the limit v2 itself vanishes (e.g. Z_1s = O(eps^3) at d = 3a/2 for b < a,
        # the smallest example hypothesis tries), V/eps^2 -> 0 and the differences shrink
        # faster than 4; require only that they shrink at least like eps^2.
        amplitude = abs(ts.solution(**{**g, "eps": eps[i + 2]}, model=model,
                                    method=method, **options(method)).U1c) / eps[i + 2]
        degenerate = abs(ratio[i + 2]) < 1e-6 * amplitude
        assert 3.0 < coarse / fine and (degenerate or coarse / fine < 5.0), (coarse, fine)


@settings(max_examples=60, deadline=None)
@given(groups(), PAPER_MODELS, st.lists(st.floats(1e-3, 1e3), min_size=1, max_size=5))
def test_first_harmonic_scaling_form(g, model, R_values):
    """Eq. 4.5: with A, B, C computed at one R, A R/(B + C R^2) gives V^(1) at any R."""
    scaling = ts.solution(**g, model=model).scaling
    R = np.array(R_values)
    direct = ts.solution(**{**g, "R": R}, model=model).V
    np.testing.assert_allclose(scaling.velocity(R), direct, rtol=1e-10, atol=1e-16)
    # and Eq. 4.8 in terms of R_x, V_x (a maximum exists when C > 0: massive spheres)
    if not scaling.C > 0:
        return
    eq_4_8 = 2 * scaling.R_x * scaling.V_x * R / (scaling.R_x**2 + R**2)
    np.testing.assert_allclose(eq_4_8, direct, rtol=1e-10, atol=1e-16)


@settings(max_examples=40, deadline=None)
@given(groups(), MODELS, METHODS)
def test_results_are_finite_and_trusted(g, model, method):
    """Ordinary swimmers: finite, and no untrusted flag except where the exact mean is a
    residue of the oscillation below its rounding floor, or harmonic balance of order 8 is
    short of its 1e-6 (touching spheres), which the flags then say, and the extension
    model's R < 0.1 and streaming Reynolds number eps^2 R > 1, which it is not validated
    for."""
    result = ts.solution(**g, model=model, method=method)
    assert np.isfinite(result.V)
    assert np.all(np.isfinite(result.coefficients))
    outside = model == "oseen-dipole-streaming" and (0 < g["R"] < 0.1
                                                     or g["eps"] ** 2 * g["R"] > 1)
    assert bool(result.status & ts.Status.OUTSIDE_MODEL_RANGE) == outside
    allowed = ts.Status.ROUNDING_FLOOR | ts.Status.NOT_CONVERGED | ts.Status.OUTSIDE_MODEL_RANGE
    assert result.status & ~int(allowed) & int(ts.UNTRUSTED) == 0
    if result.status & ts.Status.NOT_CONVERGED:
        # harmonic balance short of its rtol, or an exact value resolved to its rounding
        # floor only, above rtol |V| (light spheres: V far below the oscillation)
        assert method == "harmonics" or (
            result.error_estimate <= 8 * np.finfo(float).eps * 2 * np.sum(
                np.abs(result.coefficients)) * (1 + 1e-12)
            and result.error_estimate > 1e-10 * abs(result.V))
    if result.status & ts.Status.ROUNDING_FLOOR:
        assert abs(result.V) < 1e-14 * (abs(result.U1c) + abs(result.U1s))
