"""The extension model oseen-dipole-streaming (twosphere_cli/physics/extension.py): its
reduction to the Oseen-Dipole model, its terms against their definitions, and every method
and study on it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import twosphere_cli as ts
from tests.conftest import coefficients_from_matrices, swimmer_spread
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.physics import extension
from twosphere_cli.physics.extension import (OSEEN_DIPOLE_STREAMING,
                                             STREAMING_REYNOLDS_MAX, StreamingModel,
                                             unsteady_stokeslet)
from twosphere_cli.physics.models import MODELS, OSEEN_DIPOLE, get_model
from twosphere_cli.physics.moments import phase_grid
from twosphere_cli.physics.streaming import solve_single_sphere
from twosphere_cli.solvers import Status, solve
from twosphere_cli.studies.navier_stokes import small_amplitude_v2
from twosphere_cli.studies.optimize import (maximize_over_R, optimize_radius_ratio,
                                            reversal_over_R)
from twosphere_cli.studies.sweeps import reversal_table

MODEL = OSEEN_DIPOLE_STREAMING
#: Every addition switched off.
OFF = dataclasses.replace(MODEL, name="extension-off", retarded=False, basset=False,
                          streaming=0.0, stokes_mean_drag=False)
TAU = phase_grid(128)
#: The mechanical pair coupling retarded (term 5), every other term as derived.
PAIR = dataclasses.replace(MODEL, name="extension-retarded-pair", retarded_pair=True)
#: The closure switches of term 3.
CLOSURE = ("closure_relative", "closure_frame", "closure_shift", "closure_quasi_static",
           "closure_faxen")


def relative(got, want):
    got, want = np.broadcast_arrays(np.asarray(got), np.asarray(want))
    return float(np.max(np.abs(got - want)) / np.max(np.abs(want)))


@pytest.fixture(scope="module")
def spread():
    return swimmer_spread(4, n=60)


def test_registered_under_its_name_without_closed_forms(spread):
    """Not a paper model: the first harmonic takes its moments by quadrature (no closed
    forms exist), and asking for closed forms is refused."""
    assert get_model("oseen-dipole-streaming") is MODEL and MODELS["oseen-dipole-streaming"]
    assert not MODEL.paper_model and not MODEL.has_closed_form_moments
    assert "streaming" in MODEL.description
    first = solve(spread, MODEL, "first-harmonic")
    assert first.options["moments"] == "quadrature" and first.scaling is None
    with pytest.raises(ValueError):
        solve(spread, MODEL, "first-harmonic", moments="closed-form")


# ----------------------------------------------------------------------------- reduction
def test_everything_off_is_the_oseen_dipole_model_to_rounding(spread):
    sw = spread.expand()
    x = sw.d + sw.f * np.sin(TAU)
    for name in ("friction_matrix", "mass_matrix"):
        assert relative(getattr(OFF, name)(x, sw), getattr(OSEEN_DIPOLE, name)(x, sw)) < 1e-15
    for got, want in zip(OFF.sphere_masses(spread), OSEEN_DIPOLE.sphere_masses(spread)):
        assert relative(got, want) == 0
    for got, want in zip(OFF.coefficients(TAU, sw), OSEEN_DIPOLE.coefficients(TAU, sw)):
        assert relative(got, want) < 1e-15
    assert np.all(OFF.mean_impetus(spread) == 0)
    for method in ("first-harmonic", "harmonics", "exact"):
        assert relative(solve(spread, OFF, method).V, solve(spread, "oseen-dipole", method).V
                        ) < 1e-11, method


def test_closure_switches_default_on_and_each_one_matters():
    """The term-3 closure pieces are on by default; each one off moves v2 (the ablations of
    docs/navier-stokes.md), and none touches the mechanics (Z, M at streaming = 0)."""
    R = np.array([1.0, 10.0, 80.0])
    assert all(getattr(MODEL, field) for field in CLOSURE) and not MODEL.retarded_pair
    v2 = small_amplitude_v2(MODEL, xi=0.5, delta=3.0, R=R)
    for field in CLOSURE:
        ablated = dataclasses.replace(MODEL, **{field: False})
        changed = small_amplitude_v2(ablated, xi=0.5, delta=3.0, R=R)
        assert np.max(np.abs(changed / v2 - 1)) > 1e-3, field
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.0, eps=0.5, R=R)
    assert relative(dataclasses.replace(MODEL, closure_faxen=False).friction(swimmer.d, swimmer),
                    MODEL.friction(swimmer.d, swimmer)) == 0


def test_retarded_pair_coupling_is_the_inverse_of_the_unsteady_mobility(spread):
    """Term 5: the friction and mass matrices are Re and -Im/omega of the inverse of the
    point-force mobility [[1/zeta_a, G], [G, 1/zeta_b]] with the unsteady Stokeslet
    G = g(lam x)/(4 pi eta x) (numpy's complex inverse here, not the closed form); without
    fluid inertia it is the Oseen friction (Eq. 2.1); everything off still reduces (the
    reduction test above, with retarded_pair False by default)."""
    sw = spread.expand()
    x = sw.d + sw.f * np.sin(TAU)
    lam = (1 - 1j) * np.sqrt(sw.rho * sw.omega / (2 * sw.eta))
    coupling = unsteady_stokeslet(lam * x) / (4 * np.pi * sw.eta * x)
    mobility = np.stack([np.stack([1 / (6 * np.pi * sw.eta * sw.a) + 0 * x, coupling], -1),
                         np.stack([coupling, 1 / (6 * np.pi * sw.eta * sw.b) + 0 * x], -1)], -2)
    impedance = np.linalg.inv(mobility)  # e^{-i omega t}: K = zeta - i omega m
    base = dataclasses.replace(PAIR, retarded=False, basset=False)
    from twosphere_cli.physics.models import oseen_friction_matrix
    friction = base.friction_matrix(x, sw)
    scale = np.max(np.abs(friction), axis=(-2, -1), keepdims=True)
    assert np.max(np.abs(friction - impedance.real) / scale) < 1e-10
    dipole = OSEEN_DIPOLE.mass_matrix(x, sw)
    mass = base.mass_matrix(x, sw) - dipole
    assert np.max(np.abs(mass + impedance.imag / sw.omega[..., None, None])
                  / np.max(np.abs(impedance.imag / sw.omega[..., None, None]),
                           axis=(-2, -1), keepdims=True)) < 1e-10
    still = Swimmer.from_units(a=1.3, b=0.6, d=3.7, f=1.1, eta=0.8, rho=0.0, rho_a=2.0,
                               rho_b=1.5, omega=2.0)
    assert relative(base.friction_matrix(still.d, still),
                    oseen_friction_matrix(still.d, still)) < 1e-15
    for got, want in zip(PAIR.coefficients(TAU, sw), coefficients_from_matrices(PAIR, TAU, sw)):
        assert relative(got, want) < 1e-9
    # the slopes (finite differences of fourth order) against a plain central difference
    h = 1e-5 * sw.d
    for slope, value in ((PAIR.friction_slope, PAIR.friction),
                         (PAIR.mass_difference_slope, PAIR.mass_difference)):
        want = (value(sw.d + h, sw) - value(sw.d - h, sw)) / (2 * h)
        assert relative(slope(sw.d, sw), want) < 1e-6


def test_stokes_mean_drag_alone_changes_nothing(spread):
    """Term 4 only re-weights the streaming and the retarded friction: alone it is zero."""
    alone = dataclasses.replace(OFF, stokes_mean_drag=True)
    scale = np.max(np.abs(MODEL.coefficients(TAU, spread.expand())[2]))
    assert np.max(np.abs(alone.mean_impetus(spread))) < 1e-15 * scale


def test_without_fluid_inertia_it_is_the_oseen_dipole_model():
    """rho = 0: no Stokes layer, no streaming; every term vanishes exactly."""
    massless_fluid = Swimmer.from_units(a=1.3, b=0.6, d=3.7, f=1.1, eta=0.8, rho=0.0,
                                        rho_a=np.array([0.5, 2.0]), rho_b=1.5, omega=2.0)
    for got, want in zip(MODEL.coefficients(TAU, massless_fluid.expand()),
                         OSEEN_DIPOLE.coefficients(TAU, massless_fluid.expand())):
        assert relative(got, want) < 1e-15
    assert np.all(MODEL.mean_impetus(massless_fluid) == 0)


# ----------------------------------------------------------------------------- the terms
def test_unsteady_stokes_drag_and_basset_mass(spread):
    """The in-phase and out-of-phase parts of the complex unsteady Stokes drag (Landau &
    Lifshitz Sec. 24), F = -6 pi eta a (1 + alpha + alpha^2/9) U for U ~ e^{-i omega t},
    alpha = a sqrt(-i omega/nu): its real part is the friction, -Im/omega the mass.  The
    model's sphere friction far from the other sphere (the Oseen matrix tends to
    6 pi eta a_i) and its sphere mass (bare mass plus added and Basset masses) are those."""
    nu = spread.eta / spread.rho
    far = 1e9 * spread.d  # the other sphere far away: the Oseen interaction gone
    zeta = MODEL.friction_matrix(far, spread)
    bare = (4 * np.pi / 3 * spread.a**3 * spread.rho_a, 4 * np.pi / 3 * spread.b**3 * spread.rho_b)
    for i, radius in enumerate((spread.a, spread.b)):
        alpha = radius * np.sqrt(-1j * spread.omega / nu)
        drag = 6 * np.pi * spread.eta * radius * (1 + alpha + alpha**2 / 9)
        np.testing.assert_allclose(zeta[..., i, i], drag.real, rtol=1e-12)
        np.testing.assert_allclose(MODEL.sphere_masses(spread)[i] - bare[i],
                                   -drag.imag / spread.omega, rtol=1e-12)
        np.testing.assert_allclose(MODEL.mass_matrix(far, spread)[..., i, i],
                                   bare[i] - drag.imag / spread.omega, rtol=1e-12)
    np.testing.assert_allclose(zeta[..., 0, 1], 0, atol=1e-8 * np.max(zeta[..., 0, 0]))


def test_fused_coefficients_equal_the_route_from_the_matrices(spread):
    """Z, M, I in one pass equal Eqs. 2.6-2.8 from the model's matrices with the impetus
    differentiated spectrally and the steady force added
    (:func:`tests.conftest.coefficients_from_matrices`, no closed form shared), with the
    mean impetus computed inside or handed in."""
    sw = spread.expand()
    given = MODEL.coefficients(TAU, sw, mean_impetus=MODEL.mean_impetus(spread)[:, None])
    for got, handed, want, tolerance in zip(MODEL.coefficients(TAU, sw), given,
                                            coefficients_from_matrices(MODEL, TAU, sw),
                                            (1e-13, 1e-13, 1e-11)):
        assert relative(got, want) < tolerance and np.array_equal(got, handed)


@pytest.mark.parametrize("method", ["first-harmonic", "harmonics", "exact"])
def test_each_solve_computes_the_mean_impetus_once(method, monkeypatch):
    """The streaming impetus is the costly part of the model: one evaluation per solve of
    one chunk (it was computed again inside every coefficients call, at every refinement
    level of exact)."""
    calls = []
    original = StreamingModel.mean_impetus

    def counted(self, swimmer):
        calls.append(swimmer.shape)
        return original(self, swimmer)

    monkeypatch.setattr(StreamingModel, "mean_impetus", counted)
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.5, eps=np.array([0.5, 2.0]),
                                  R=np.array([[0.3], [30.0]]))
    solve(swimmer, MODEL, method)
    assert len(calls) == 1, calls


@pytest.mark.parametrize("method", ["harmonics", "exact"])
def test_mean_drag_balances_the_mean_impetus(spread, method):
    """The period mean of Eq. 2.5: d/dt(M U) averages to zero, so mean(Z U) = I_0 for the
    periodic solution (Z U from the solution's U(t) and the model's Z(x(t)), not from the
    impetus); with a mean impetus of zero it would be zero, as in the paper's models."""
    solution = solve(spread, MODEL, method, **({"harmonics": 24} if method == "harmonics"
                                               else {}))
    samples = 512
    tau = phase_grid(samples)
    sw = spread.expand()
    # U(tau) = a omega [u_0 + 2 Re sum_k u_k e^{ik tau}] (the coefficients' definition)
    U = np.fft.irfft(solution.coefficients * samples, n=samples, axis=-1) * (
        spread.a * spread.omega)[:, None]
    drag = np.mean(MODEL.friction(sw.d + sw.f * np.sin(tau), sw) * U, axis=-1)
    scale = np.max(np.abs(MODEL.friction(sw.d, sw)[..., 0][:, None] * U), axis=-1)
    I_0 = MODEL.mean_impetus(spread)
    assert np.max(np.abs(I_0) / scale) > 1e-4  # a mean impetus that matters
    assert np.all(np.abs(drag - I_0) <= 1e-12 * scale)  # measured: 1e-16


def test_first_order_velocities_are_the_linear_motion():
    """W_1, W_2 = w -+ 1/2 with w the first harmonic of the exact U per f omega, at small f."""
    swimmer = Swimmer.from_groups(xi=np.array([0.5, 0.8]), delta=np.array([3.0, 4.0]),
                                  eps=1e-4, R=np.array([2.0, 60.0]), sigma_b=2.0)
    first, second = MODEL.first_order_velocities(swimmer)
    np.testing.assert_allclose(second - first, 1.0, rtol=1e-15)
    solution = solve(swimmer, MODEL, "harmonics", harmonics=6)
    # U = 2 Re(c_1 e^{i omega t}) a omega and W_1 + 1/2 = w = U_1/(f omega)
    w = 2 * solution.coefficients[..., 1] / swimmer.eps
    np.testing.assert_allclose(first + 0.5, w, rtol=1e-4)


def test_unsteady_stokeslet_series_meets_its_closed_form():
    z = np.array([0.0099, 0.0101, 0.5, 3.0]) * (1 - 1j) / np.sqrt(2)
    closed = 2 * (1 - (1 + z) * np.exp(-z)) / z**2  # at |z| ~ 0.01 still good to ~1e-12
    np.testing.assert_allclose(unsteady_stokeslet(z), closed, rtol=1e-11)
    assert unsteady_stokeslet(0.0) == 1.0
    # O(lam) uniform background of an oscillating point force: 1 - 2 lam d/3
    assert unsteady_stokeslet(1e-4) == pytest.approx(1 - 2e-4 / 3 + 1e-8 / 4, rel=1e-14)


def test_swapping_the_spheres_reverses_the_streaming():
    """v = (-u_b, +u_a): the pair mirrored (a <-> b) has the velocities mirrored and negated."""
    swimmer = Swimmer.from_units(a=1.0, b=0.5, d=3.0, f=0.5, eta=1.0, rho=30.0, rho_a=30.0,
                                 rho_b=30.0, omega=1.0)
    mirrored = Swimmer.from_units(a=0.5, b=1.0, d=3.0, f=0.5, eta=1.0, rho=30.0, rho_a=30.0,
                                  rho_b=30.0, omega=1.0)
    v1, v2 = MODEL.streaming_velocities(swimmer)
    w1, w2 = MODEL.streaming_velocities(mirrored)
    np.testing.assert_allclose([w1, w2], [-v2, -v1], rtol=1e-12)


def _solver_streaming(beta, r, table=None):
    """single_sphere_streaming from the solver itself, point by point (no table)."""
    beta, r = np.broadcast_arrays(np.asarray(beta, dtype=float), np.asarray(r, dtype=float))
    U, L = np.zeros(beta.shape), np.zeros(beta.shape)
    for index in np.ndindex(beta.shape):
        if beta[index] > 0:
            profile = solve_single_sphere(float(beta[index]))
            U[index] = profile.axial_velocity(r[index])
            L[index] = profile.axial_laplacian(r[index])
    return U, L


def test_small_R_keeps_its_sign_and_is_flagged(monkeypatch):
    """Below R = 0.1 the model is not validated: the solvers flag it OUTSIDE_MODEL_RANGE
    (untrusted; the note names the range).  Its v2 there is the model's with the solver's
    own streaming (the table once ended at beta = 1e-4 and was linear in beta below, which
    turned v2 negative at R = 1e-4, -263 times the Oseen-Dipole's)."""
    R = np.array([1e-6, 1e-4, 1e-3, 0.05])
    groups = dict(xi=0.5, delta=3.0, R=R)
    v2 = small_amplitude_v2(MODEL, **groups)
    with monkeypatch.context() as patch:
        patch.setattr(extension, "single_sphere_streaming", _solver_streaming)
        reference = small_amplitude_v2(MODEL, **groups)
    np.testing.assert_allclose(v2, reference, rtol=1e-3)
    assert np.all(v2 > 0)
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.0, eps=0.5, R=np.array([0.05, 0.1, 1.0, 0.0]))
    for method in ("first-harmonic", "harmonics", "exact"):
        result = solve(swimmer, MODEL, method)
        outside = (result.status & Status.OUTSIDE_MODEL_RANGE) != 0
        assert outside.tolist() == [True, False, False, False], method
        assert not result.converged[0] and "R >= 0.1" in result.notes[0]
    assert not np.any(solve(swimmer, OFF, "exact").status & Status.OUTSIDE_MODEL_RANGE)
    with pytest.warns(ts.TrustWarning, match="oseen-dipole-streaming is validated for"):
        ts.velocity(xi=0.5, delta=3.0, eps=0.5, R=0.05, model=MODEL.name)


# ----------------------------------------------------------------------------- methods
def test_finite_amplitude_beyond_the_streaming_reynolds_number_is_flagged():
    """The streaming is O(eps^2): beyond eps^2 R = STREAMING_REYNOLDS_MAX (1) every solver
    flags the point OUTSIDE_MODEL_RANGE with a note naming the bound; within it, not."""
    assert STREAMING_REYNOLDS_MAX == 1.0
    R = np.array([1.0, 3.9, 4.1, 40.0])  # eps^2 R = 0.25, 0.975, 1.025, 10 at eps = 0.5
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.0, eps=0.5, R=R)
    for method in ("first-harmonic", "exact"):
        result = solve(swimmer, MODEL, method)
        outside = (result.status & Status.OUTSIDE_MODEL_RANGE) != 0
        assert outside.tolist() == [False, False, True, True], method
        assert "eps^2 R <= 1" in result.notes[2] and result.notes[1] == ""
    assert not np.any(solve(swimmer, OFF, "exact").status & Status.OUTSIDE_MODEL_RANGE)
    assert not np.any(solve(swimmer, "oseen-dipole", "exact").status)


@pytest.mark.parametrize("method, options", [("first-harmonic", {}),
                                             ("harmonics", {"harmonics": 8}), ("exact", {})])
def test_every_method_has_the_small_amplitude_limit(method, options):
    """At eps = 1e-3 every method gives eps^2 v2 of the O(eps^2) formula (derived
    independently from the linear motion and the mean of Eq. 2.5)."""
    R = np.array([0.1, 1.0, 10.0, 80.0, 300.0])
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.0, eps=1e-3, R=R, sigma_a=1.0, sigma_b=2.0)
    v2 = small_amplitude_v2(MODEL, xi=0.5, delta=3.0, R=R, sigma_a=1.0, sigma_b=2.0)
    V = solve(swimmer, MODEL, method, **options).V
    np.testing.assert_allclose(V / 1e-6, v2, rtol=1e-5)


def test_harmonics_and_exact_agree_at_finite_amplitude():
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.5, eps=np.array([1.0, 2.0]),
                                  R=np.array([[0.1], [3.0], [77.0], [300.0]]))
    exact = solve(swimmer, MODEL, "exact")
    assert not np.any(exact.status & Status.NOT_CONVERGED)
    # trusted only where the streaming Reynolds number eps^2 R is within its bound
    assert exact.converged.tolist() == (swimmer.eps**2 * swimmer.R <= 1).tolist()
    harmonics = solve(swimmer, MODEL, "harmonics", harmonics=24)
    np.testing.assert_allclose(harmonics.V, exact.V, rtol=1e-8, atol=1e-14)


def test_it_reverses_and_the_streaming_is_why():
    """The reversal is the streaming's: without it (kappa_S = 0) the model does not reverse."""
    groups = dict(xi=0.5, delta=np.array([3.0, 3.5]), eps=0.0)
    def v2_of(model):
        return lambda R, **g: small_amplitude_v2(model, R=R, **g)
    found = reversal_over_R(**groups, model=MODEL, velocity=v2_of(MODEL))
    assert np.all((found.R_rev > 60) & (found.R_rev < 100)) and np.all(found.status == 0)
    quiet = dataclasses.replace(MODEL, streaming=0.0)
    none = reversal_over_R(**groups, model=quiet, velocity=v2_of(quiet))
    assert np.all(np.isnan(none.R_rev)) and np.all(none.status & Status.NO_REVERSAL)


def test_reversal_carries_the_solvers_status_at_R_rev():
    """The solve at R_rev is the one R_rev rests on: an exact solution held to 32 phase
    samples at touching (eps = 2) is not converged there, and harmonic balance of order 2
    not at either amplitude; V = 0 at R_rev by construction sets no flag of its own.  At
    R_rev ~ 78 both amplitudes are beyond the streaming Reynolds number eps^2 R = 1:
    OUTSIDE_MODEL_RANGE on every one."""
    groups = dict(xi=0.5, delta=3.5, eps=np.array([0.5, 2.0]), model=MODEL)
    outside = int(Status.OUTSIDE_MODEL_RANGE)
    coarse = reversal_over_R(**groups, method=ts.ExactPeriodic(max_samples=32))
    assert coarse.status.tolist() == [outside, outside | int(Status.NOT_CONVERGED)]
    low = reversal_over_R(**groups, method=ts.HarmonicBalance(harmonics=2))
    assert np.all(low.status == outside | int(Status.NOT_CONVERGED))
    fine = reversal_over_R(**groups, method="exact")
    assert np.all(fine.status == outside)
    np.testing.assert_allclose(coarse.R_rev, fine.R_rev, rtol=1e-5)


# ----------------------------------------------------------------------------- studies
def test_every_study_works_on_it():
    """Sweeps, the peak and the reversal over R, the optimization over xi and the power
    study run on the extension; the paper's closed forms refuse it by name."""
    name = "oseen-dipole-streaming"
    table = ts.sweep(xi=0.5, delta=3.5, eps=2.0, R=[1.0, 80.0, 300.0], model=name,
                     method=["first-harmonic", "exact"])
    assert np.all(np.isfinite(table["V"])) and (table["V"].iloc[[2, 5]] < 0).all()
    peaks = ts.sweep(over="eps", xi=0.5, delta=3.5, eps=[1.0, 2.0], model=name,
                     method="exact")
    # the forward peak before the reversal (the backward |V| grows to the end of any range:
    # 0.079 at R = 1e3 for eps = 2, against the peak's 0.0116), interior, flagged only as
    # beyond the streaming Reynolds number (eps^2 R_x ~ 12-48 > 1); a dense scan of V(R)
    # has the same maximum
    outside = int(Status.OUTSIDE_MODEL_RANGE)
    assert (peaks["V_x"] > 0).all() and (peaks["status"] == outside).all()
    assert peaks["R_x"].between(10.0, 14.0).all()
    R = np.geomspace(3.0, 40.0, 300)
    with pytest.warns(ts.TrustWarning, match=r"eps\^2 R <= 1"):
        scan = ts.velocity(xi=0.5, delta=3.5, eps=np.array([[1.0], [2.0]]), R=R,
                           model=name, method="exact")
        far = ts.velocity(xi=0.5, delta=3.5, eps=2.0, R=1e3, model=name, method="exact")
    np.testing.assert_allclose(peaks["V_x"], scan.max(axis=-1), rtol=1e-5)
    assert np.all(-far > peaks["V_x"].iloc[1])
    wide = maximize_over_R(xi=0.5, delta=3.5, eps=2.0, model=name, method="exact",
                           bracket=1e4)  # the scan reaches far into the backward branch
    assert float(wide.V_x) == pytest.approx(peaks["V_x"].iloc[1], rel=1e-6)
    assert wide.status == outside
    reversals = reversal_table({"xi": 0.5, "delta": 3.5, "eps": np.array([0.5, 2.0]),
                                "sigma_a": 1.0, "sigma_b": 1.0}, models=[name],
                               methods=["exact"])
    assert reversals["R_rev"].between(70, 90).all()
    assert reversals["note"].str.contains("eps^2 R <= 1", regex=False).all()
    best = optimize_radius_ratio(np.array([3.5]), sigma_a=1.0, sigma_b=1.0, model=MODEL,
                                 method="first-harmonic", grid=6, xtol=1e-4)
    assert np.all(np.isfinite(best.xi_x)) and np.all(np.isfinite(best.V_xx))
    power = ts.power(R_a=[1.0, 10.0], S_a=[1.0], xi=0.5, delta=3.5, eps=2.0, model=name,
                     method=["first-harmonic", "exact"])
    assert np.all(power["D_hat"] > 0) and np.all(np.isfinite(power["L"]))
    with pytest.raises(ValueError, match=name):
        ts.expand(xi=0.5, delta=3.5, R=1.0, model=name)
    with pytest.raises(ValueError, match=name):
        ts.optimize(delta=3.5, small_amplitude=True, model=name)


def test_is_a_frozen_model_with_options():
    assert isinstance(MODEL, StreamingModel) and MODEL.streaming == 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        MODEL.streaming = 2.0  # type: ignore[misc]
