"""Sec. VIII: dissipation, power and efficiency; Table I and Fig. 13 (issue 5)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from tests.extension_model import RETARDED
from twosphere_cli import published
from twosphere_cli.physics.parameters import Swimmer, speed_from_velocity_function
from twosphere_cli.physics.models import OSEEN_DIPOLE
from twosphere_cli.solvers import solve
from twosphere_cli.studies import power as pw

from .conftest import groups, swimmer_spread

#: Table I as printed (package data, parsed by tomllib with Decimal: no regex).
TABLE1 = published.table1()

#: Fig. 13 grid: log-spaced, covering Table I (R_a 0.05..100, S_a 0.5..2).
FIG13_R_A = np.geomspace(0.05, 100, 12)
FIG13_S_A = np.geomspace(0.5, 2, 5)


def table1_swimmer():
    R_a, S_a = pw.table1_points().T
    R, sigma = R_a * S_a, 1 / S_a
    return Swimmer.from_groups(**TABLE1.parameters(), R=R, sigma_a=sigma, sigma_b=sigma)


@pytest.fixture(scope="module")
def table():
    return pw.table1()


@pytest.fixture(scope="module")
def surface():
    return pw.dissipation_surface(FIG13_R_A, FIG13_S_A, **TABLE1.parameters())


# --------------------------------------------------------------------------- Table I
def test_table1_data_keeps_the_printed_digits():
    assert len(TABLE1.rows) == 12 and TABLE1.columns == ("R_a", "S_a", "V1", "L1")
    assert [str(v) for v in TABLE1.column("L1")[3:4]] == ["0.00070"]  # "70" under 10^5 L
    assert TABLE1.parameters() == {"xi": 0.5, "delta": 3.5, "eps": 2.0}


def test_table1_points_in_paper_order(table):
    assert np.allclose(np.column_stack([TABLE1.floats("R_a"), TABLE1.floats("S_a")]),
                       table[["R_a", "S_a"]].to_numpy())


def test_table1_L1_reproduced_to_all_printed_digits(table):
    for ours, printed in zip(table.L1, TABLE1.column("L1")):
        assert published.rounds_to_printed(ours, printed), (ours, printed)


def test_table1_V1_within_the_documented_deviation(table):
    # docs/errata.md table1: the printed V^(1) are all high, by up to ~0.8 %; ours is Eq. 3.5.
    # deviation = ours/published - 1 (one convention in every table)
    assert np.all(table.V1_deviation < 0)
    assert np.all(table.V1_deviation > -0.008)
    # ... and the printed L^(1) are consistent with *our* V^(1) (rounding only).
    assert np.all(np.abs(table.L1_deviation) < 0.008)
    # every printed V^(1) that does not round from ours is noted, with its errata entry
    for ours, printed, note in zip(table.V1, TABLE1.column("V1"), table.note):
        assert published.rounds_to_printed(ours, printed) == ("table1" not in note)


def test_truncated_zeta_does_not_reproduce_table1():
    # D_hat^(1) uses the full zeta(x(t)): truncating zeta to harmonics 0 and 1 (a plausible
    # reading of "first harmonics approximation") misses every printed L^(1).
    solution = solve(table1_swimmer(), "oseen-dipole", "first-harmonic")
    tau = np.linspace(0, 2 * np.pi, 256, endpoint=False)
    swimmer = solution.swimmer.expand()
    zeta = OSEEN_DIPOLE.friction_matrix(swimmer.d + swimmer.f * np.sin(tau), swimmer)
    c = np.fft.rfft(zeta, axis=-3) / tau.size
    truncated = c[..., :1, :, :].real + 2 * (c[..., 1:2, :, :] * np.exp(1j * tau)[:, None, None]).real
    U1, U2 = pw.sphere_velocities(solution, tau)
    D = (truncated[..., 0, 0] * U1**2 + 2 * truncated[..., 0, 1] * U1 * U2
         + truncated[..., 1, 1] * U2**2)
    L = solution.V / (D.mean(-1) / (8 * np.pi))
    misses = [not published.rounds_to_printed(ours, printed)
              for ours, printed in zip(L, TABLE1.column("L1"))]
    assert all(misses)


def test_table1_columns_and_exact_values(table):
    assert list(table.columns) == ["R_a", "S_a", "V1", "L1", "D_hat1", "V_exact", "L_exact",
                                   "D_hat_exact", "V1_published", "L1_published",
                                   "V1_deviation", "L1_deviation", "status", "note"]
    # L by the dimensional Eq. 8.3, L = 8 pi eta omega a^2 mean(U_sw)/P, with the power
    # P = mean(D) integrated by Simpson's rule from the time-resolved D(t) (Eq. 8.1):
    # independent of D_hat's normalization (Eq. 8.4) and of mean_dissipation's quadrature.
    from scipy.integrate import simpson

    swimmer = table1_swimmer()
    for column, method in (("L1", "first-harmonic"), ("L_exact", "exact")):
        solution = solve(swimmer, "oseen-dipole", method)
        t = np.linspace(0.0, 2 * np.pi, 4001)
        D = np.stack([pw.dissipation_rate(_point(solution, i), t) for i in range(12)])
        P = simpson(D, x=t, axis=-1) / (2 * np.pi)
        speed = speed_from_velocity_function(solution.V, swimmer)
        L = 8 * np.pi * swimmer.eta * swimmer.omega * swimmer.a**2 * speed / P
        np.testing.assert_allclose(table[column], L, rtol=1e-9)
    # Sec. VIII: "V^(1) differs from the exact V by about ten percent" at this amplitude.
    assert np.all(np.abs(table.V1 / table.V_exact - 1) < 0.13)
    assert np.all(np.abs(table.D_hat1 / table.D_hat_exact - 1) < 0.01)


def test_table1_markdown(table):
    text = pw.table1_markdown(table)
    header, table_text = text.split("\n\n", 1)
    assert header == "Deviations are ours/published - 1."
    lines = table_text.strip().splitlines()
    assert len(lines) == 2 + 12
    assert lines[0].startswith("| R_a | S_a | V1 | L1 |")
    assert all(line.count("|") == len(table.columns) + 1 for line in lines)
    assert "%" in lines[2]  # deviation columns as percentages


# --------------------------------------------------------------------------- two routes
@pytest.mark.parametrize("method", ["first-harmonic", "harmonics", "exact"])
def test_quadrature_equals_fourier_route(method):
    # Quadrature of D(t) built from friction_matrix vs. the exact average of Fourier
    # series with zeta's coefficients in closed form; dimensional swimmers, a != 1,
    # touching and tiny strokes included.
    for swimmer in (swimmer_spread(seed=3), table1_swimmer()):
        solution = solve(swimmer, "oseen-dipole", method,
                         **({"harmonics": 6} if method == "harmonics" else {}))
        quadrature = pw.mean_dissipation(solution, route="quadrature")
        fourier = pw.mean_dissipation(solution, route="fourier")
        assert np.allclose(quadrature, fourier, rtol=1e-10, atol=0)


def test_quadrature_converged_and_samples_checked():
    solution = solve(table1_swimmer(), "oseen-dipole", "exact")
    K = solution.coefficients.shape[-1] - 1
    assert np.allclose(pw.mean_dissipation(solution, samples=2 * K + 40),
                       pw.mean_dissipation(solution, samples=2048), rtol=1e-12)
    with pytest.raises(ValueError, match="samples"):
        pw.mean_dissipation(solution, samples=2 * K)
    with pytest.raises(ValueError, match="route"):
        pw.mean_dissipation(solution, route="simpson")


def test_dissipation_rate_matches_mean_dissipation():
    # The public D(t) on a closed (non-FFT) time grid, integrated by scipy's composite
    # Simpson rule, against the power from D_hat.
    from scipy.integrate import simpson

    swimmer = swimmer_spread(seed=5, n=6)
    solution = solve(swimmer, "oseen-star", "exact")
    periods = 2 * np.pi / swimmer.omega
    s = np.linspace(0, 1, 2001)
    D = np.stack([pw.dissipation_rate(_point(solution, i), s * periods[i]) for i in range(6)])
    mean = simpson(D, x=s, axis=-1)
    assert np.allclose(mean, pw.power(solution), rtol=1e-9)


def _point(solution, i):
    """The ``i``-th parameter point of a 1-D solution, as its own Solution."""
    import dataclasses

    return dataclasses.replace(solution, V=solution.V[i], swimmer=solution.swimmer[i],
                               coefficients=solution.coefficients[i])


# --------------------------------------------------------------------------- physics
@settings(max_examples=40, deadline=None)
@given(groups())
def test_dissipation_positive(g):
    swimmer = Swimmer.from_groups(**g)
    for method in ("first-harmonic", "exact"):
        D_hat = pw.mean_dissipation(solve(swimmer, "oseen-dipole", method))
        if g["eps"] > 1e-100:
            assert D_hat > 0
        elif g["eps"] == 0:
            assert D_hat == 0
        else:  # D_hat ~ eps^2 underflows for subnormal eps
            assert D_hat >= 0


def test_dissipation_rate_pointwise_nonnegative():
    # zeta is positive definite, so D(t) >= 0 at every instant, not only on average.
    solution = solve(swimmer_spread(seed=7), "oseen-dipole", "exact")
    t = np.linspace(0, 2 * np.pi, 97) / solution.swimmer.omega[:, None]
    D = np.stack([pw.dissipation_rate(_point(solution, i), t[i])
                  for i in range(t.shape[0])])
    assert np.all(D >= 0)


def test_exact_approaches_first_harmonic_as_eps_to_zero():
    eps = np.array([0.3, 0.1, 0.03, 0.01])
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.5, eps=eps, R=3.0)
    exact = pw.mean_dissipation(solve(swimmer, "oseen-dipole", "exact"))
    first = pw.mean_dissipation(solve(swimmer, "oseen-dipole", "first-harmonic"))
    gap = np.abs(exact / first - 1)
    assert np.all(np.diff(gap) < 0)
    assert gap[-1] < 1e-6
    # the relative difference is O(eps^2)
    assert np.allclose(gap / eps**2, gap[-1] / eps[-1] ** 2, rtol=0.2)


def test_harmonics_converge_to_exact():
    swimmer = table1_swimmer()
    exact = pw.mean_dissipation(solve(swimmer, "oseen-dipole", "exact"))
    gaps = [np.max(np.abs(pw.mean_dissipation(solve(swimmer, "oseen-dipole", "harmonics",
                                                      harmonics=N)) / exact - 1))
            for N in (2, 6, 12)]
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-7


def test_dimensionless_D_hat_independent_of_units():
    # The same groups in natural units and in dimensional units with a, eta, omega != 1.
    g = dict(xi=0.7, delta=3.2, eps=1.1, R=2.5, sigma_a=0.8, sigma_b=1.7)
    natural = solve(Swimmer.from_groups(**g), "oseen-dipole", "exact")
    a, eta, omega = 2.3, 0.4, 3.1
    rho = g["R"] * eta / (a**2 * omega)
    units = Swimmer.from_units(a=a, b=g["xi"] * a, d=g["delta"] * a, f=g["eps"] * a, eta=eta,
                               rho=rho, rho_a=g["sigma_a"] * rho, rho_b=g["sigma_b"] * rho,
                               omega=omega)
    dimensional = solve(units, "oseen-dipole", "exact")
    assert pw.mean_dissipation(dimensional) == pytest.approx(pw.mean_dissipation(natural),
                                                             rel=1e-12)
    assert pw.power(dimensional) == pytest.approx(
        8 * np.pi * eta * omega**2 * a**3 * pw.mean_dissipation(natural), rel=1e-12)
    assert pw.efficiency(dimensional) == pytest.approx(pw.efficiency(natural), rel=1e-12)


def test_zero_stroke():
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.5, eps=[0.0, 1.0], R=1.0)
    solution = solve(swimmer, "oseen-dipole", "exact")
    assert pw.mean_dissipation(solution)[0] == 0
    L = pw.efficiency(solution)
    assert np.isnan(L[0]) and L[1] > 0


def test_vectorized_over_parameter_arrays():
    R = np.geomspace(0.1, 30, 12).reshape(3, 4)
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.5, eps=2.0, R=R, sigma_a=[[0.5], [1], [2]])
    for method in ("first-harmonic", "exact"):
        solution = solve(swimmer, "oseen-dipole", method)
        D_hat = pw.mean_dissipation(solution, route="fourier")
        assert D_hat.shape == (3, 4)
        single = pw.mean_dissipation(solve(swimmer[1, 2], "oseen-dipole", method))
        assert D_hat[1, 2] == pytest.approx(float(single), rel=1e-12)
        U1, U2 = pw.sphere_velocities(solution, np.linspace(0, 1, 5))
        assert U1.shape == U2.shape == (3, 4, 5)


# --------------------------------------------------------------------------- time series
def test_time_series():
    swimmer = Swimmer.from_units(a=1.5, b=0.9, d=5.0, f=2.0, eta=0.7, rho=1.2, rho_a=2.0,
                                 rho_b=0.5, omega=2.5)
    solution = solve(swimmer, "oseen-dipole", "exact")
    ts = pw.time_series(solution, samples=401)
    assert list(ts.columns) == ["t", "omega_t", "x1", "x2", "U_sw", "U1", "U2", "D"]
    assert len(ts) == 401
    assert ts.t.iloc[-1] == pytest.approx(2 * np.pi / 2.5)
    # C(0) = 0 and the prescribed distance
    assert (ts.x1 + ts.x2).iloc[0] == pytest.approx(0, abs=1e-14)
    assert np.allclose(ts.x2 - ts.x1, 5.0 + 2.0 * np.sin(ts.omega_t))
    # dC/dt = U_sw and dx_i/dt = U_i by finite differences (independent of the spectral
    # integration)
    for position, velocity in (("x1", "U1"), ("x2", "U2")):
        derivative = np.gradient(ts[position].to_numpy(), ts.t.to_numpy(), edge_order=2)
        assert np.allclose(derivative, ts[velocity], atol=2e-3 * np.abs(ts[velocity]).max())
    # drift over one period equals V a omega T
    drift = (ts.x1 + ts.x2).iloc[-1] / 2
    assert drift == pytest.approx(float(solution.V) * 1.5 * 2 * np.pi)
    # the mean of D over the samples (endpoint excluded) is the power
    assert ts.D.iloc[:-1].mean() == pytest.approx(float(pw.power(solution)), rel=1e-10)
    with pytest.raises(ValueError, match="one parameter point"):
        pw.time_series(solve(table1_swimmer(), "oseen-dipole", "first-harmonic"))


# --------------------------------------------------------------------------- tables, Fig. 13
def test_power_table_long_format():
    R_a, S_a = pw.table1_points()[[5, 10]].T  # Table I's (0.5, 1) and (5, 2)
    df = pw.power_table(R_a=R_a, S_a=S_a, methods=("first-harmonic", "harmonics", "exact"),
                        harmonics=8, **TABLE1.parameters())
    assert list(df.columns) == ["R_a", "S_a", "R", "sigma_a", "sigma_b", "model", "method",
                                "V", "D_hat", "L", "status", "note"]
    assert len(df) == 6
    assert list(df.method) == ["first-harmonic"] * 2 + ["harmonics"] * 2 + ["exact"] * 2
    assert np.allclose(df.R, df.R_a * df.S_a)
    assert np.allclose(df.sigma_a, 1 / df.S_a) and np.allclose(df.sigma_b, df.sigma_a)
    # the first-harmonic L at these two points is Table I's printed L^(1)
    for ours, printed in zip(df.L[:2], np.array(TABLE1.column("L1"), dtype=object)[[5, 10]]):
        assert published.rounds_to_printed(ours, printed)
    with pytest.raises(ValueError, match="method"):
        pw.power_table(R_a=1, S_a=1, methods=("second-harmonic",), **TABLE1.parameters())


def test_power_table_notes_what_is_undefined():
    """No stroke: D_hat = 0 and L = 0/0, which the note says."""
    df = pw.power_table(R_a=1.0, S_a=1.0, xi=0.5, delta=3.5, eps=0.0, methods=("exact",))
    assert np.isnan(df.L[0]) and "L = V/D_hat is undefined" in df.note[0]


def test_power_of_a_model_that_is_not_the_papers():
    """The quadrature route uses the model's own friction matrix; the Fourier route (Oseen
    closed forms) refuses it by name."""
    swimmer = table1_swimmer()
    solution = solve(swimmer, RETARDED, "exact")
    D_hat = pw.mean_dissipation(solution)
    assert np.all(D_hat > pw.mean_dissipation(solve(swimmer, "oseen-dipole", "exact")))
    with pytest.raises(ValueError, match="retarded-test"):
        pw.mean_dissipation(solution, route="fourier")


def test_fig13_surface_grid(surface):
    assert list(surface.columns) == ["R_a", "S_a", "method", "D_hat", "V", "L", "status", "note"]
    assert len(surface) == 2 * FIG13_R_A.size * FIG13_S_A.size
    first = surface[surface.method == "first-harmonic"]
    assert np.allclose(np.sort(first.R_a.unique()), FIG13_R_A)
    assert np.allclose(np.sort(first.S_a.unique()), FIG13_S_A)


def test_fig13_D_hat_nearly_constant(surface):
    # Sec. VIII: "D_hat is nearly constant in the R_a S_a-plane" while V and L vary by
    # more than a decade over the same grid.
    stats = surface.groupby("method").agg(D_min=("D_hat", "min"), D_max=("D_hat", "max"),
                                          V_min=("V", "min"), V_max=("V", "max"))
    print("\n" + stats.to_string())
    assert np.all(stats.D_max / stats.D_min < 1.07)
    assert np.all(stats.V_max / stats.V_min > 10)
    # ... and close to the dissipation of the inertia-free stroke, U_sw = I_f/Z (Stokes
    # limit), computed here by quadrature from the friction matrix alone
    params = TABLE1.parameters()
    a, d, f = 1.0, params["delta"], params["eps"]
    tau = np.linspace(0, 2 * np.pi, 4096, endpoint=False)
    swimmer = Swimmer.from_groups(**params, R=1.0, sigma_a=0.0, sigma_b=0.0)
    zeta = OSEEN_DIPOLE.friction_matrix(d + f * np.sin(tau), swimmer)
    rate = f * np.cos(tau)
    U_sw = (zeta[:, 0, 0] - zeta[:, 1, 1]) * rate / 2 / zeta.sum(axis=(-1, -2))  # I_f/Z
    U1, U2 = U_sw - rate / 2, U_sw + rate / 2
    stokes = np.mean(zeta[:, 0, 0] * U1**2 + 2 * zeta[:, 0, 1] * U1 * U2
                     + zeta[:, 1, 1] * U2**2) / (8 * np.pi * a**3)
    assert np.all(stats.D_min > stokes * (1 - 1e-3)) and np.all(stats.D_max < 1.07 * stokes)
