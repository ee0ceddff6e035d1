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


# ------------------------------------------------------------------ expand, power, navier-stokes
def groups_of(a, b=None, d=None, f=None, rho_a=None, rho_b=None, eta=None, rho=None,
              omega=None) -> dict:
    """The groups by hand (Sec. I): the route the commands in groups are given."""
    out = dict(xi=b / a if b else None, delta=d / a if d else None, eps=f / a if f else None,
               sigma_a=rho_a / rho if rho_a else None, sigma_b=rho_b / rho if rho_b else None)
    if omega is not None:
        out["R"] = a**2 * np.asarray(omega) * rho / eta
    return out


def csv(path) -> pd.DataFrame:
    """A CSV as written (12 significant digits: compared to 1e-10)."""
    return pd.read_csv(path, keep_default_na=False)


def listed(values) -> str:
    return ",".join(repr(float(v)) for v in np.atleast_1d(values))


def test_expand_in_units_is_expand_in_groups_with_each_velocity_a_mean_speed(empty):
    f = np.array([1e-7, 2e-5, 5e-5, 1e-4])
    omega = 628.3
    units = invoke("expand", *flags(**{k: v for k, v in SWIMMER.items() if k != "f"}, **FLUID),
                   "--f", listed(f), "--omega", omega, "--out", "u")
    g = groups_of(**SWIMMER, **FLUID, omega=omega)
    groups = invoke("expand", "--xi", g["xi"], "--delta", g["delta"], "--R", g["R"],
                    "--sigma-a", g["sigma_a"], "--sigma-b", g["sigma_b"],
                    "--eps", listed(f / SWIMMER["a"]), "--out", "g")
    assert units.exit_code == 0 and groups.exit_code == 0, (units.output, groups.output)
    u, gr = csv(empty / "u" / "expand.csv"), csv(empty / "g" / "expand.csv")
    for column in ("eps", "V1", "V1_expanded", "V_eps2", "V_eps4", "V_exact", "v2", "v4"):
        np.testing.assert_allclose(u[column], gr[column], rtol=1e-9, atol=0, err_msg=column)
    np.testing.assert_allclose(u["f"], f, rtol=1e-10)
    a = SWIMMER["a"]
    for V, speed_column in (("V1", "mean_speed1"), ("V1_expanded", "mean_speed1_expanded"),
                            ("V_eps2", "mean_speed_eps2"), ("V_eps4", "mean_speed_eps4"),
                            ("V_exact", "mean_speed_exact")):
        np.testing.assert_allclose(u[speed_column], u[V] * a * omega, rtol=1e-10)
    # independently: the swimmer in units solved directly (first harmonic, then exact)
    for row in u.itertuples():
        assert row.mean_speed1 == pytest.approx(speed(f=row.f, omega=omega), rel=1e-10)
        if row.f < 1e-6:  # the exact V of eps = 1e-3 is below the exact solver's tolerance
            continue
        assert row.mean_speed_exact == pytest.approx(
            ts.mean_swimming_speed(**{**SWIMMER, **FLUID, "f": row.f, "omega": omega},
                                   method="exact"), rel=1e-6)
    # mean_speed_per_f2 = v2 omega/a is the speed of a small stroke over f^2 (eps = 1e-3)
    small = u.iloc[0]
    assert small.mean_speed_per_f2 == pytest.approx(speed(f=1e-7, omega=omega) / 1e-14,
                                                    rel=1e-6)
    assert (empty / "u" / "expand.png").stat().st_size > 0
    case = cases.resolve("expand", flags={"swimmer": {**SWIMMER, "f": list(f)},
                                          "fluid": {**FLUID, "omega": omega}})
    (figure,) = runs.run(case).figures
    assert (figure.x, figure.y) == ("f", "mean_speed1")
    assert {c.y for c in figure.curves} >= {"mean_speed1_expanded", "mean_speed_eps4"}


def test_power_in_units_is_power_in_groups_with_mean_speed_and_power(empty):
    from twosphere_cli.physics.parameters import Swimmer
    from twosphere_cli.solvers import solve
    from twosphere_cli.studies import power

    held = {k: v for k, v in SWIMMER.items() if k != "rho_b"}  # rho_b = rho_a (Sec. VIII)
    omega = np.array([100.0, 628.3, 5000.0])
    units = invoke("power", *flags(**held, **FLUID), "--omega", listed(omega), "--out", "u")
    g = groups_of(**SWIMMER, **FLUID, omega=omega)
    R_a = SWIMMER["a"] ** 2 * omega * SWIMMER["rho_a"] / FLUID["eta"]
    S_a = FLUID["rho"] / SWIMMER["rho_a"]
    groups = invoke("power", "--xi", g["xi"], "--delta", g["delta"], "--eps", g["eps"],
                    "--R-a", listed(R_a), "--S-a", S_a, "--out", "g")
    assert units.exit_code == 0 and groups.exit_code == 0, (units.output, groups.output)
    u, gr = csv(empty / "u" / "power.csv"), csv(empty / "g" / "power.csv")
    assert len(u) == 2 * omega.size  # first harmonic and exact
    for column in ("R_a", "S_a", "R", "sigma_a", "V", "D_hat", "L"):
        np.testing.assert_allclose(u[column], gr[column], rtol=1e-9, atol=0, err_msg=column)
    np.testing.assert_allclose(u[["rho_a", "rho_b"]], SWIMMER["rho_a"], rtol=1e-10)
    a, eta = SWIMMER["a"], FLUID["eta"]
    np.testing.assert_allclose(u["omega"], np.tile(omega, 2), rtol=1e-10)  # each method
    for row in u.itertuples():
        np.testing.assert_allclose(row.P, 8 * np.pi * eta * row.omega**2 * a**3 * row.D_hat,
                                   rtol=1e-10)
        if row.method == "first-harmonic":
            assert row.mean_speed == pytest.approx(speed(omega=row.omega), rel=1e-10)
    # P independently: the dissipation rate D(t) = U.zeta.U of the swimmer in units,
    # averaged over one period by the trapezoidal rule (Eqs. 8.1, 8.2)
    first = u[u["method"] == "first-harmonic"].iloc[1]
    swimmer = Swimmer.from_units(**SWIMMER, **FLUID, omega=first.omega)
    solution = solve(swimmer, "oseen-dipole", "first-harmonic")
    t = np.linspace(0.0, 2 * np.pi / first.omega, 401)
    rate = np.ravel(power.dissipation_rate(solution, t))
    assert first.P == pytest.approx(np.trapezoid(rate, t) / t[-1], rel=1e-6)
    case = cases.resolve("power", flags={"swimmer": held, "fluid": {**FLUID,
                                                                     "omega": list(omega)}})
    (figure,) = runs.run(case).figures
    # omega spans a factor 50 (linear), P = omega^2 ... a factor 2500 (log)
    assert (figure.x, figure.y, figure.xscale, figure.yscale) == ("omega", "P", "linear", "log")


def test_power_in_units_over_frequency_and_sphere_density_is_each_pair_in_groups(empty):
    """A range of omega and a list of rho_a: every (omega, rho_a), the pair (R_a, S_a) of
    each computed as in groups (R_a = a^2 omega rho_a/eta, S_a = rho/rho_a), a curve per
    density in the figure."""
    held = {k: v for k, v in SWIMMER.items() if k not in ("rho_a", "rho_b")}
    omega, rho_a = np.array([100.0, 1000.0]), np.array([900.0, 1100.0])
    units = invoke("power", *flags(**held, **FLUID), "--omega", listed(omega),
                   "--rho-a", listed(rho_a), "--method", "first-harmonic", "--out", "u")
    assert units.exit_code == 0, units.output
    u = csv(empty / "u" / "power.csv")
    R_a = (SWIMMER["a"] ** 2 * omega[None, :] * rho_a[:, None] / FLUID["eta"]).ravel()
    S_a = np.repeat(FLUID["rho"] / rho_a, omega.size)
    np.testing.assert_allclose(u["R_a"], R_a, rtol=1e-10)
    np.testing.assert_allclose(u["S_a"], S_a, rtol=1e-10)
    np.testing.assert_allclose(u["rho_a"], np.repeat(rho_a, omega.size), rtol=1e-10)
    g = groups_of(**SWIMMER, **FLUID, omega=omega)
    groups = invoke("power", "--xi", g["xi"], "--delta", g["delta"], "--eps", g["eps"],
                    "--R-a", listed(R_a), "--S-a", listed(S_a), "--pairs",
                    "--method", "first-harmonic", "--out", "g")
    assert groups.exit_code == 0, groups.output
    gr = csv(empty / "g" / "power.csv")
    for column in ("V", "D_hat", "L"):
        np.testing.assert_allclose(u[column], gr[column], rtol=1e-9, err_msg=column)
    case = cases.resolve("power", flags={"swimmer": {**held, "rho_a": list(rho_a)}, "fluid": {
        **FLUID, "omega": list(omega)}, "solver": {"method": ["first-harmonic"]}})
    (figure,) = runs.run(case).figures
    assert sorted(curve.where["rho_a"] for curve in figure.curves) == pytest.approx(rho_a)


#: A swimmer in units whose groups are exactly those of the package's Navier-Stokes cache
#: (xi = 0.7, delta = 3, neutrally buoyant; R = 4 omega, powers of two): computed once.
NS_SWIMMER = dict(a=0.5, b=0.35, d=1.5, rho_a=2.0, rho_b=2.0)
NS_FLUID = dict(eta=0.125, rho=2.0)


def test_navier_stokes_solve_in_units_is_the_solve_in_groups_with_speed_per_f2(empty):
    omega = np.array([0.075, 0.25, 0.75, 2.5, 7.5, 15.0, 25.0])
    units = invoke("navier-stokes", "--solve", *flags(**NS_SWIMMER, **NS_FLUID),
                   "--omega", listed(omega), "--out", "u")
    g = groups_of(**NS_SWIMMER, **NS_FLUID, omega=omega)
    groups = invoke("navier-stokes", "--solve", "--xi", g["xi"], "--delta", g["delta"],
                    "--sigma-a", g["sigma_a"], "--sigma-b", g["sigma_b"],
                    "--R", listed(g["R"]), "--out", "g")
    assert units.exit_code == 0 and groups.exit_code == 0, (units.output, groups.output)
    u, gr = csv(empty / "u" / "navier-stokes.csv"), csv(empty / "g" / "navier-stokes.csv")
    for column in ("xi", "delta", "R", "v2", "v2_error"):
        np.testing.assert_allclose(u[column], gr[column], rtol=1e-10, err_msg=column)
    np.testing.assert_allclose(u["omega"], omega, rtol=1e-10)
    np.testing.assert_allclose(u["b"], NS_SWIMMER["b"], rtol=1e-10)
    # V = eps^2 v2, speed = V a omega = f^2 (v2 omega / a)
    np.testing.assert_allclose(u["mean_speed_per_f2"], gr["v2"] * omega / NS_SWIMMER["a"],
                               rtol=1e-10)
    (figure,) = runs.run(cases.resolve("navier-stokes", flags={
        "swimmer": NS_SWIMMER, "fluid": {**NS_FLUID, "omega": list(omega)},
        "navier_stokes": {"solve": True}})).figures
    # v2 changes sign (reversal near omega = 15): a signed-log axis, as in groups
    assert (figure.x, figure.y, figure.yscale) == ("omega", "mean_speed_per_f2", "symlog")


def test_navier_stokes_optimum_in_units_gives_b_x_and_the_optimal_frequency(empty):
    held = {k: v for k, v in NS_SWIMMER.items() if k != "b"}
    units = invoke("navier-stokes", "--optimum", *flags(**held, **NS_FLUID), "--out", "u")
    groups = invoke("navier-stokes", "--optimum", "--delta", 3, "--out", "g")
    assert units.exit_code == 0 and groups.exit_code == 0, (units.output, groups.output)
    u, gr = csv(empty / "u" / "navier-stokes.csv"), csv(empty / "g" / "navier-stokes.csv")
    for column in ("xi_x", "R_2xx", "V_2xx_per_eps2", "v2_ns"):
        np.testing.assert_allclose(u[column], gr[column], rtol=1e-10, err_msg=column)
    a, eta, rho = NS_SWIMMER["a"], NS_FLUID["eta"], NS_FLUID["rho"]
    np.testing.assert_allclose(u["b_x"], gr["xi_x"] * a, rtol=1e-10)
    np.testing.assert_allclose(u["omega_2xx"], gr["R_2xx"] * eta / (a**2 * rho), rtol=1e-10)


def test_the_commands_own_group_settings_are_refused_in_units(empty):
    held = {k: v for k, v in SWIMMER.items() if k != "rho_b"}
    refused(invoke("power", *flags(**SWIMMER, **FLUID), "--omega", 1), "--rho-b", "rho_a")
    refused(invoke("power", *flags(**held, **FLUID), "--omega", 1, "--R-a", 2), "--R-a",
            "units")
    refused(invoke("power", *flags(**held, **FLUID)), "missing omega", "--omega")
    refused(invoke("navier-stokes", "--solve", *flags(**NS_SWIMMER, **NS_FLUID), "--omega", 1,
                   "--R", 4), "--R", "units")
    refused(invoke("navier-stokes", "--solve", *flags(**NS_SWIMMER, **NS_FLUID), "--f", 0.1),
            "--f", "v2 = V/eps^2")
    assert not list(empty.iterdir())


def test_a_units_file_overridden_by_a_group_names_the_group_s_unit(empty):
    held = {k: v for k, v in SWIMMER.items() if k != "b"}
    lines = ['command = "optimize"', "[swimmer]", *(f"{k} = {v!r}" for k, v in held.items()),
             "[fluid]", *(f"{k} = {v!r}" for k, v in {**FLUID, "omega": 628.3}.items())]
    (empty / "my.toml").write_text("\n".join(lines) + "\n")
    message = refused(invoke("optimize", "my.toml", "--delta", 3.5), "--delta", "--d",
                      "delta = d/a")
    assert "--R" not in message  # optimize takes no R: the advice is the unit
    (empty / "v.toml").write_text("\n".join(lines).replace("optimize", "velocity")
                                  .replace("[fluid]", "b = 5e-05\n[fluid]") + "\n")
    refused(invoke("velocity", "v.toml", "--sigma-a", 2), "--rho-a", "or give the groups and --R")


def test_expand_in_units_writes_its_default_amplitudes_as_f_and_runs_again(empty):
    held = {k: v for k, v in SWIMMER.items() if k != "f"}
    first = invoke("expand", *flags(**held, **FLUID), "--omega", 628.3, "--out", "one")
    assert first.exit_code == 0, first.output
    again = invoke("expand", empty / "one" / "expand.case.toml", "--out", "two")
    assert again.exit_code == 0, again.output
    one, two = csv(empty / "one" / "expand.csv"), csv(empty / "two" / "expand.csv")
    pd.testing.assert_frame_equal(one, two)
    # nine tenths of contact: f up to 0.9 (d - a - b)
    gap = SWIMMER["d"] - SWIMMER["a"] - SWIMMER["b"]
    assert one["f"].iloc[-1] == pytest.approx(0.9 * gap, rel=1e-10) and len(one) == 61


def test_power_in_units_refuses_pairs_and_reruns_its_own_case_file(empty):
    """--pairs has no meaning in units (every (omega, rho_a) is computed) and is refused; the
    case file a run in units writes runs again to the same table."""
    held = {k: v for k, v in SWIMMER.items() if k not in ("rho_a", "rho_b")}
    args = ["power", *flags(**held, **FLUID), "--omega", "100,1000", "--rho-a", "900,1100",
            "--method", "first-harmonic", "--no-figure"]
    refused(invoke(*args, "--pairs"), "--pairs")
    assert invoke(*args, "--out", "one", "-q").exit_code == 0
    again = invoke("power", str(empty / "one" / "power.case.toml"), "--out", "two", "-q")
    assert again.exit_code == 0, again.output
    assert (empty / "one" / "power.csv").read_bytes() == (empty / "two" / "power.csv").read_bytes()
