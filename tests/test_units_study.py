"""Issue 23, item 1: a study in units from an empty directory.

Each check runs ``twosphere`` in an empty working directory (CliRunner) with the swimmer in
units (``--a --b --d --f --rho-a --rho-b --eta --rho --omega``), then checks the dimensional
columns against an independent route: :func:`twosphere_cli.mean_swimming_speed` (the
swimmer built by ``Swimmer.from_units`` and solved directly, its speed ``V a omega``) at the
row's own lengths and frequency, and for an optimum the speed a per cent either side of it.
"""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest

import twosphere_cli as ts
from tests.conftest import invoke, refused
from twosphere_cli import cases, runs

#: The issue's swimmer: a = 100 um, b = 50 um, d = 350 um, f = 100 um in water-like fluid.
SWIMMER = dict(a=1e-4, b=5e-5, d=3.5e-4, f=1e-4, rho_a=1050.0, rho_b=1050.0)
FLUID = dict(eta=1e-3, rho=1000.0)


def flags(**values) -> list:
    return [x for key, value in values.items() for x in (f"--{key.replace('_', '-')}", value)]


def speed(**values) -> float:
    """The independent route: the swimmer in units solved directly (first harmonic)."""
    return float(ts.mean_swimming_speed(**{**SWIMMER, **FLUID, **values}))


@pytest.fixture
def empty(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_frequency_sweep_in_units_writes_omega_and_mean_speed_and_draws_them(empty):
    result = invoke("sweep", *flags(**SWIMMER, **FLUID), "--omega", "10:100000:9:log")
    assert result.exit_code == 0, result.output
    table = pd.read_csv(empty / "outputs" / "sweep-R.csv")
    assert {"omega", "mean_speed", "b", "d", "f", "omega_x", "mean_speed_x"} <= set(table)
    # the frequencies are the ones given, each beside its R
    np.testing.assert_allclose(table["omega"], np.geomspace(10, 1e5, 9), rtol=1e-12)
    for row in table.itertuples():
        assert row.mean_speed == pytest.approx(speed(omega=row.omega), rel=1e-10)
    # omega_x is the frequency of the peak of V = mean_speed/(a omega), the distance a
    # stroke cycle carries: it is shorter a per cent either side (the speed itself grows on)
    peak = table.iloc[0]
    assert peak.mean_speed_x == pytest.approx(speed(omega=peak.omega_x), rel=1e-10)
    for factor in (0.99, 1.01):
        omega = factor * peak.omega_x
        assert speed(omega=omega) / omega < peak.mean_speed_x / peak.omega_x
    assert speed(omega=1.01 * peak.omega_x) > peak.mean_speed_x
    assert (empty / "outputs" / "sweep-R.png").stat().st_size > 0
    # the figure is the mean speed against the frequency, log axes (both span decades)
    case = cases.resolve("sweep-R", flags={"swimmer": SWIMMER, "fluid": {
        **FLUID, "omega": {"start": 10.0, "stop": 1e5, "num": 9, "spacing": "log"}}})
    (figure,) = runs.run(case).figures
    assert (figure.x, figure.y, figure.xscale, figure.yscale) == ("omega", "mean_speed", "log",
                                                                  "log")
    assert "frequency" in figure.xlabel and "speed" in figure.ylabel


def test_optimize_in_units_at_a_frequency_gives_the_best_b_and_its_mean_speed(empty):
    held = {k: v for k, v in SWIMMER.items() if k != "b"}
    result = invoke("optimize", *flags(**held, **FLUID), "--omega", 628.3, "--out", "study")
    assert result.exit_code == 0, result.output
    (row,) = pd.read_csv(empty / "study" / "optimize-xi.csv").itertuples()
    assert row.omega == pytest.approx(628.3, rel=1e-14) and row.d == pytest.approx(3.5e-4)
    assert row.b_x == pytest.approx(row.xi_x * SWIMMER["a"], rel=1e-12)
    assert row.mean_speed == pytest.approx(speed(b=row.b_x, omega=628.3), rel=1e-10)
    # the best b at this frequency: a per cent either side, and a grid of b, swim slower
    for factor in (0.99, 1.01):
        assert speed(b=factor * row.b_x, omega=628.3) < row.mean_speed
    upper = SWIMMER["d"] - SWIMMER["a"] - SWIMMER["f"]
    grid = [speed(b=b, omega=628.3) for b in np.linspace(0.02 * upper, upper, 60)]
    assert max(np.abs(grid)) <= abs(row.mean_speed) * (1 + 1e-9)


def test_optimize_in_units_without_a_frequency_gives_the_best_frequency(empty):
    held = {k: v for k, v in SWIMMER.items() if k not in ("b", "f")}  # stroke f = d - 2a
    result = invoke("optimize", *flags(**held, **FLUID), "--format", "csv", "--out", "o")
    assert result.exit_code == 0, result.output
    (row,) = pd.read_csv(empty / "o" / "optimize-xi.csv").itertuples()
    f = SWIMMER["d"] - 2 * SWIMMER["a"]
    assert row.f == pytest.approx(f, rel=1e-12)
    best = dict(b=row.b_x, f=f, omega=row.omega_xx)
    assert row.mean_speed_xx == pytest.approx(speed(**best), rel=1e-10)
    # the optimum of the distance per cycle, mean_speed/omega, over b and omega
    for key in ("b", "omega"):
        for factor in (0.99, 1.01):
            near = {**best, key: factor * best[key]}
            assert speed(**near) / near["omega"] < row.mean_speed_xx / row.omega_xx


def test_sweep_over_eps_in_units_gives_the_peak_frequency_at_each_f(empty):
    held = {k: v for k, v in SWIMMER.items() if k != "f"}
    result = invoke("sweep", "--over", "eps", *flags(**held, **FLUID), "--f", "2e-5:2e-4:4")
    assert result.exit_code == 0, result.output
    out = empty / "outputs"
    table = pd.read_csv(out / "sweep-eps.csv")
    np.testing.assert_allclose(table["f"], np.linspace(2e-5, 2e-4, 4), rtol=1e-12)
    for row in table.itertuples():
        assert row.mean_speed_x == pytest.approx(speed(f=row.f, omega=row.omega_x), rel=1e-10)
        for factor in (0.99, 1.01):  # the peak of the distance per cycle
            omega = factor * row.omega_x
            assert speed(f=row.f, omega=omega) / omega < row.mean_speed_x / row.omega_x
    assert {p.name for p in out.glob("*.png")} == {"sweep-eps-omega_x.png",
                                                  "sweep-eps-mean_speed_x.png"}


def test_groups_and_units_of_one_quantity_are_refused_naming_both(empty):
    refused(invoke("velocity", *flags(**SWIMMER, **FLUID), "--omega", 1, "--xi", 0.5),
            "--xi", "--b", "both give xi")
    refused(invoke("velocity", *flags(**SWIMMER), "--R", 1), "--R", "--a")
    refused(invoke("sweep", "--over", "eps", *flags(**SWIMMER, **FLUID), "--omega", 1),
            "--omega", "over the frequency")
    refused(invoke("optimize", *flags(**SWIMMER, **FLUID)), "--b", "chooses b")
    refused(invoke("optimize", "--delta", 3.5, *flags(**FLUID)), "--eta", "units")
    assert not list(empty.iterdir())  # nothing written


def test_a_list_of_viscosities_gives_each_row_its_own_peak_frequency(empty):
    """With eta a list (omega given), a row's R_x is a frequency at that row's viscosity."""
    viscosities = (1e-3, 2e-3, 8e-3)
    result = invoke("velocity", *flags(**SWIMMER, rho=FLUID["rho"]),
                    "--eta", ",".join(map(str, viscosities)), "--omega", 628.3,
                    "--format", "csv")
    assert result.exit_code == 0, result.output
    table = pd.read_csv(io.StringIO(result.stdout))
    assert len(table) == len(viscosities) and (table["omega"] == 628.3).all()
    for row, eta in zip(table.itertuples(), viscosities):
        assert row.mean_speed == pytest.approx(speed(eta=eta, omega=628.3), rel=1e-10)
        assert row.mean_speed_x == pytest.approx(speed(eta=eta, omega=row.omega_x), rel=1e-10)
