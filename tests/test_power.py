"""Sec. VIII: dissipation, power and efficiency; Table I and Fig. 13 (issue 5)."""

from __future__ import annotations

import re
import tomllib
from importlib import resources

import numpy as np
import pytest
from hypothesis import given, settings

from twosphere_cli.params import Swimmer
from twosphere_cli.physics import models
from twosphere_cli.solvers import solve
from twosphere_cli.studies import power as pw

from .conftest import groups, swimmer_spread

PUBLISHED_TEXT = resources.files("twosphere_cli.data").joinpath("published-values.toml").read_text()
TABLE1_ROWS = tomllib.loads(PUBLISHED_TEXT)["table1"]["rows"]

#: Fig. 13 grid: log-spaced, covering Table I (R_a 0.05..100, S_a 0.5..2).
FIG13_R_A = np.geomspace(0.05, 100, 12)
FIG13_S_A = np.geomspace(0.5, 2, 5)


def printed_rows():
    """Table I rows as printed: ``(mantissa, exponent)`` of each ``V`` and ``L``.

    The TOML keeps the paper's digits (``752e-6``, ``70e-5``); the tolerance of a value is
    half a unit of its last printed digit, so the literal text, not the float, is needed.
    """
    block = PUBLISHED_TEXT[PUBLISHED_TEXT.index("[table1]"):]
    block = block[block.index("rows"):]
    rows = re.findall(r"\[([^\[\]]+)\]", block[:block.index("\n]")])
    out = []
    for row in rows:
        fields = [field.strip() for field in row.split(",")]
        printed = [re.fullmatch(r"(\d+)e-(\d+)", v).groups() for v in fields[2:]]
        out.append([(int(m), -int(e)) for m, e in printed])
    return out


def table1_swimmer():
    R_a, S_a = pw.TABLE1_POINTS.T
    R, sigma = R_a * S_a, 1 / S_a
    return Swimmer.from_groups(xi=0.5, delta=3.5, eps=2.0, R=R, sigma_a=sigma, sigma_b=sigma)


@pytest.fixture(scope="module")
def table():
    return pw.table1(TABLE1_ROWS)


@pytest.fixture(scope="module")
def surface():
    return pw.dissipation_surface(FIG13_R_A, FIG13_S_A)


# --------------------------------------------------------------------------- Table I
def test_printed_rows_parse_all_twelve():
    rows = printed_rows()
    assert len(rows) == 12
    for (mantissa, exponent), value in zip((r[0] for r in rows), (r[2] for r in TABLE1_ROWS)):
        assert mantissa * 10.0**exponent == pytest.approx(value)


def test_table1_points_in_paper_order(table):
    assert np.allclose(np.asarray(TABLE1_ROWS)[:, :2], table[["R_a", "S_a"]].to_numpy())


def test_table1_L1_reproduced_to_all_printed_digits(table):
    for (_, (mantissa, exponent)), ours in zip(printed_rows(), table.L1):
        assert round(ours / 10.0**exponent) == mantissa, (ours, mantissa, exponent)


def test_table1_V1_within_spec_deviation(table):
    # SPEC 5.6: the printed V^(1) are all high, by up to ~0.8 %; our V^(1) is Eq. 3.5.
    assert np.all(table.V1_deviation > 0)
    assert np.all(table.V1_deviation < 0.008)
    # ... and the printed L^(1) are consistent with *our* V^(1) (rounding only).
    assert np.all(np.abs(table.L1_deviation) < 0.008)


def test_truncated_zeta_does_not_reproduce_table1():
    # D_hat^(1) uses the full zeta(x(t)): truncating zeta to harmonics 0 and 1 (a plausible
    # reading of "first harmonics approximation") misses every printed L^(1).
    solution = solve(table1_swimmer(), "oseen-dipole", "first-harmonic")
    tau = np.linspace(0, 2 * np.pi, 256, endpoint=False)
    swimmer = solution.swimmer.expand()
    zeta = models.friction_matrix(models.distance(tau, swimmer), swimmer)
    c = np.fft.rfft(zeta, axis=-3) / tau.size
    truncated = c[..., :1, :, :].real + 2 * (c[..., 1:2, :, :] * np.exp(1j * tau)[:, None, None]).real
    U1, U2 = pw.sphere_velocities(solution, tau)
    D = (truncated[..., 0, 0] * U1**2 + 2 * truncated[..., 0, 1] * U1 * U2
         + truncated[..., 1, 1] * U2**2)
    L = solution.V / (D.mean(-1) / (8 * np.pi))
    misses = [round(ours / 10.0**e) != m for (_, (m, e)), ours in zip(printed_rows(), L)]
    assert all(misses)


def test_table1_columns_and_exact_values(table):
    assert list(table.columns[:8]) == ["R_a", "S_a", "V1", "L1", "D_hat1", "V_exact",
                                       "L_exact", "D_hat_exact"]
    assert np.allclose(table.L1, table.V1 / table.D_hat1, rtol=1e-14)
    assert np.allclose(table.L_exact, table.V_exact / table.D_hat_exact, rtol=1e-14)
    # Sec. VIII: "V^(1) differs from the exact V by about ten percent" at this amplitude.
    assert np.all(np.abs(table.V1 / table.V_exact - 1) < 0.13)
    assert np.all(np.abs(table.D_hat1 / table.D_hat_exact - 1) < 0.01)


def test_table1_markdown(table):
    text = pw.table1_markdown(table)
    lines = text.strip().splitlines()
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
        solution = solve(swimmer, "oseen-dipole", method, harmonics=6)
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
    df = pw.power_table(R_a=[0.5, 5.0], S_a=[1.0, 2.0],
                        methods=("first-harmonic", "harmonics", "exact"), harmonics=8)
    assert list(df.columns) == ["R_a", "S_a", "R", "sigma_a", "sigma_b", "model", "method",
                                "V", "D_hat", "L"]
    assert len(df) == 6
    assert list(df.method) == ["first-harmonic"] * 2 + ["harmonics"] * 2 + ["exact"] * 2
    assert np.allclose(df.R, df.R_a * df.S_a)
    assert np.allclose(df.sigma_a, 1 / df.S_a) and np.allclose(df.sigma_b, df.sigma_a)
    assert np.allclose(df.L, df.V / df.D_hat)
    with pytest.raises(ValueError, match="method"):
        pw.power_table(R_a=1, S_a=1, methods=("second-harmonic",))


def test_fig13_surface_grid(surface):
    assert list(surface.columns) == ["R_a", "S_a", "method", "D_hat", "V", "L"]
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
    first = stats.loc["first-harmonic"]
    assert 0.75 < first.D_min < first.D_max < 0.80
