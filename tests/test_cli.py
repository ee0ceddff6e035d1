"""Issue 3: the ``twosphere`` command line, through ``CliRunner`` and one real subprocess.

Every subcommand and alias, the JSON contracts, flag-over-file precedence, re-running the
written ``*.case.toml``, help texts, figure formats and ``--quiet``.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import sys
import tomllib

import pandas as pd
import pytest
from click.testing import CliRunner

from twosphere_cli.cli import main
from twosphere_cli.published import published_value, rounds_to_printed

ROOT = pathlib.Path(__file__).resolve().parents[1]
POINT = ["--xi", "0.5", "--delta", "3.5", "--eps", "2", "--R", "3.117"]
COMMON_KEYS = {"V", "xi", "delta", "eps", "R", "sigma_a", "sigma_b", "model", "method"}


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    """Every test runs in its own directory (the default output dir is ./outputs)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def run(*args, code=0):
    result = CliRunner().invoke(main, [str(a) for a in args])
    assert result.exit_code == code, (result.output, result.exception)
    assert "Traceback" not in result.output
    return result


def run_json(*args):
    """The rows of ``--format json``: always an array."""
    rows = json.loads(run(*args, "--format", "json").stdout)
    assert isinstance(rows, list)
    return rows


def run_row(*args):
    """The one row of ``--format json`` (an array of one)."""
    rows = run_json(*args)
    assert len(rows) == 1, rows
    return rows[0]


# ----------------------------------------------------------------------------- velocity


def test_velocity_first_harmonic_json_contract():
    row = run_row("velocity", *POINT, "--model", "oseen-dipole", "--method", "first-harmonic")
    assert COMMON_KEYS | {"A", "B", "C", "R_x", "V_x"} <= set(row)
    assert (row["model"], row["method"]) == ("oseen-dipole", "first-harmonic")
    # the paper's first case (Sec. VII): R_x^(1) = 3.117, V_x^(1) = 0.00885 as printed
    for key, column in (("sec7-case1-Rx1", "R_x"), ("sec7-case1-Vx1", "V_x")):
        assert rounds_to_printed(row[column], published_value(key).printed), (key, row[column])
    # R_x, V_x are the peak of the printed V(R): found on a fine grid, not by Eq. 4.6
    rows = run_json("velocity", *POINT[:6], "--R", "3.0:3.25:251")
    peak = max(rows, key=lambda r: r["V"])
    assert peak["R"] == pytest.approx(row["R_x"], abs=1e-3)
    assert peak["V"] == pytest.approx(row["V_x"], rel=1e-8)
    assert row["V"] == pytest.approx(row["V_x"], rel=1e-6)  # R = 3.117 is at the peak


def test_velocity_exact_and_harmonics_json():
    exact = run_row("velocity", *POINT, "--method", "exact")
    assert COMMON_KEYS <= set(exact) and exact["method"] == "exact"
    # R = 3.117 is on the flat top of the exact V(R): its peak, 0.00859 as printed
    assert rounds_to_printed(exact["V"], published_value("sec7-case1-Vx-exact").printed)
    harmonics = run_row("velocity", *POINT, "--method", "harmonics", "--harmonics", 12)
    assert COMMON_KEYS <= set(harmonics) and harmonics["harmonics"] == 12
    assert harmonics["V"] == pytest.approx(exact["V"], rel=1e-7)
    one = run_row("velocity", *POINT, "--method", "harmonics", "--harmonics", 1)
    first = run_row("velocity", *POINT, "--method", "first-harmonic")
    # N = 1 is not V^(1): it keeps the second harmonics of Z and M (1.7 % apart here)
    assert abs(one["V"] / first["V"] - 1) > 1e-2 and abs(one["V"] / exact["V"] - 1) > 1e-2


def test_velocity_repeated_model_and_method_give_a_list():
    rows = run_json("velocity", *POINT, "--model", "oseen-dipole", "--model", "oseen-star",
                    "--method", "first-harmonic", "--method", "exact")
    assert isinstance(rows, list) and len(rows) == 4
    assert {(r["model"], r["method"]) for r in rows} == {
        (m, k) for m in ("oseen-dipole", "oseen-star") for k in ("first-harmonic", "exact")}
    assert all(COMMON_KEYS <= set(r) for r in rows)


def test_velocity_in_units_reports_mean_speed():
    units = dict(a=8, b=5, d=28, f=10, eta=1 / 6, rho=1, rho_a=8, rho_b=8, omega=0.5)
    args = [x for k, v in units.items() for x in (f"--{k.replace('_', '-')}", v)]
    row = run_row("velocity", *args, "--method", "exact")
    import twosphere_cli as ts

    assert row["xi"] == pytest.approx(5 / 8) and row["delta"] == pytest.approx(3.5)
    assert row["eps"] == pytest.approx(10 / 8) and row["sigma_a"] == pytest.approx(8)
    # similarity, not the formula: lengths doubled and eta four times (a^2/eta kept) is the
    # same swimmer in other units; its speed doubles (it scales with a omega)
    scaled = {**units, **{k: 2 * units[k] for k in ("a", "b", "d", "f")}, "eta": 4 * units["eta"]}
    twin = run_row("velocity", *[x for k, v in scaled.items()
                                 for x in (f"--{k.replace('_', '-')}", v)], "--method", "exact")
    assert twin["R"] == pytest.approx(row["R"], rel=1e-14)
    assert twin["V"] == pytest.approx(row["V"], rel=1e-12)
    assert twin["mean_speed"] == pytest.approx(2 * row["mean_speed"], rel=1e-12)
    assert row["mean_speed"] == pytest.approx(ts.mean_swimming_speed(**units, method="exact"),
                                              rel=1e-10)


def test_velocity_formats_table_and_csv():
    table = run("velocity", *POINT).stdout
    assert "first-harmonic" in table and "0.00884517" in table
    csv = run("velocity", *POINT, "--format", "csv").stdout
    assert csv.splitlines()[0].startswith("xi,delta,eps,R")
    assert len(csv.strip().splitlines()) == 2


def test_velocity_with_out_writes_csv_and_case(in_tmp):
    run("velocity", *POINT, "--out", "res", "--name", "pt", "-q")
    assert sorted(p.name for p in (in_tmp / "res").iterdir()) == ["pt.case.toml", "pt.csv"]


# ----------------------------------------------------------------------------- sweep-R


@pytest.mark.parametrize("name", ["sweep-R", "sweep"])
def test_sweep_R_and_alias(in_tmp, name):
    run(name, "--xi", 0.5, "--delta", 3.5, "--eps", 2, "--R", "0.1:10:7:log",
        "--method", "exact", "--method", "first-harmonic", "--out", "o", "-q")
    out = in_tmp / "o"
    assert sorted(p.name for p in out.iterdir()) == ["sweep-R.case.toml", "sweep-R.csv",
                                                      "sweep-R.png"]
    table = pd.read_csv(out / "sweep-R.csv")
    assert len(table) == 14 and set(table["method"]) == {"exact", "first-harmonic"}
    case = tomllib.loads((out / "sweep-R.case.toml").read_text())
    assert case["command"] == "sweep-R" and "twosphere_version" in case
    assert case["fluid"]["R"] == {"start": 0.1, "stop": 10.0, "num": 7, "spacing": "log"}


def test_sweep_R_default_range(in_tmp):
    run("sweep", "--xi", 0.5, "--delta", 3.5, "--eps", 2, "--no-figure", "--out", "o", "-q")
    assert len(pd.read_csv(in_tmp / "o" / "sweep-R.csv")) == 121


def test_sweep_over_eps(in_tmp):
    run("sweep", "--over", "eps", "--xi", 0.625, "--delta", 3.5, "--eps", "0.25:1.875:4",
        "--sigma-a", 8, "--sigma-b", 8, "--model", "oseen-dipole", "--model", "oseen-star",
        "--out", "o", "-q")
    out = in_tmp / "o"
    # named by what ran, a sweep over eps (the case file records command = "sweep-R")
    assert sorted(p.name for p in out.iterdir()) == [
        "sweep-eps-R_x.png", "sweep-eps-V_x.png", "sweep-eps.case.toml", "sweep-eps.csv"]
    table = pd.read_csv(out / "sweep-eps.csv")
    assert len(table) == 8 and {"R_x", "V_x", "eps"} <= set(table)
    assert table["R_x"].notna().all() and (table["V_x"] > 0).all()


def test_sweep_curves_asymptotic_and_hubert(in_tmp):
    run("sweep-R", "--xi", 0.5, "--delta", 3.5, "--eps", 2, "--R", "0.1:10:5:log",
        "--curve", "exact", "--curve", "first-harmonic", "--curve", "asymptotic",
        "--curve", "hubert", "--out", "o", "-q")
    table = pd.read_csv(in_tmp / "o" / "sweep-R.csv")
    assert set(table["method"]) == {"exact", "first-harmonic", "asymptotic", "hubert"}
    assert table["V"].notna().all()


# ----------------------------------------------------------------------------- optimize


@pytest.mark.parametrize("name", ["optimize-xi", "optimize"])
def test_optimize_single_delta_json(name):
    row = run_row(name, "--delta", 3.5, "--out", "o")
    assert row["xi_x"] == pytest.approx(0.570, abs=1e-3)
    assert row["V_xx"] == pytest.approx(0.00533, abs=5e-6)
    assert row["R_xx"] == pytest.approx(3.05, abs=0.02)  # paper: 3.054 (SPEC 5.5)


def test_optimize_delta_range_writes_figures(in_tmp):
    run("optimize", "--delta", "3:4:3", "--out", "o", "-q")
    names = {p.name for p in (in_tmp / "o").iterdir()}
    assert {"optimize-xi.csv", "optimize-xi.case.toml", "optimize-xi-xi_x.png",
            "optimize-xi-R_xx.png", "optimize-xi-V_xx.png"} <= names
    assert len(pd.read_csv(in_tmp / "o" / "optimize-xi.csv")) == 3


def test_optimize_small_amplitude(in_tmp):
    run("optimize", "--delta", "3:6:4", "--small-amplitude", "--out", "o", "-q")
    table = pd.read_csv(in_tmp / "o" / "optimize-xi.csv")
    assert len(table) == 4 and table["xi_x"].notna().all()


# ----------------------------------------------------------------------------- expand, power


def test_expand(in_tmp):
    result = run("expand", "--xi", 0.5, "--delta", 3.5, "--R", 2, "--eps", "0:1.5:7",
                 "--out", "o", "--format", "json")
    summary = json.loads(result.stdout)
    assert len(summary) == 1 and {"v2", "v4"} <= set(summary[0])
    assert (in_tmp / "o" / "expand.png").exists()
    assert len(pd.read_csv(in_tmp / "o" / "expand.csv")) == 7


def test_power_table1_writes_markdown(in_tmp):
    run("power", "--table1", "--out", "o", "-q")
    out = in_tmp / "o"
    markdown = (out / "power.md").read_text()
    assert markdown.startswith("Deviations are ours/published - 1.\n\n|")
    assert markdown.count("\n") >= 14
    table = pd.read_csv(out / "power.csv")
    assert len(table) == 12 and {"V1", "L1"} <= set(table)


def test_power_grid_writes_png(in_tmp):
    run("power", "--R-a", "0.1:10:3:log", "--S-a", "0.5:2:3", "--out", "o", "-q")
    out = in_tmp / "o"
    assert (out / "power.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = pd.read_csv(out / "power.csv")
    assert len(table) == 9 * 2 and table["D_hat"].notna().all()  # two methods by default


def test_power_pairs(in_tmp):
    run("power", "--R-a", "0.1,1,10", "--S-a", "1,1,2", "--pairs", "--method", "exact",
        "--out", "o", "-q")
    table = pd.read_csv(in_tmp / "o" / "power.csv")
    assert list(table["R_a"]) == [0.1, 1, 10] and list(table["S_a"]) == [1, 1, 2]


# ----------------------------------------------------------------------------- chunks


def test_jobs_give_the_same_csv(in_tmp):
    # 3000 exact points are three chunks of 1024: the parallel path really runs
    args = ["sweep-R", "--xi", 0.5, "--delta", 3.5, "--eps", 2, "--R", "0.1:10:3000:log",
            "--method", "exact", "--no-figure", "-q"]
    run(*args, "--out", "one")
    run(*args, "--out", "two", "--jobs", 2)
    assert (in_tmp / "one" / "sweep-R.csv").read_bytes() == \
        (in_tmp / "two" / "sweep-R.csv").read_bytes()


# ----------------------------------------------------------------------------- case files


def test_flag_overrides_file(in_tmp):
    (in_tmp / "c.toml").write_text(
        'command = "velocity"\n[swimmer]\nxi = 0.5\ndelta = 3.5\neps = 1.0\n'
        '[fluid]\nR = 1.0\n[solver]\nmethod = "exact"\n')
    from_file = run_row("velocity", "c.toml")
    assert (from_file["eps"], from_file["R"], from_file["method"]) == (1.0, 1.0, "exact")
    row = run_row("velocity", "c.toml", "--eps", 2, "--R", 3.117, "--method",
                  "first-harmonic", "--out", "o")
    assert (row["eps"], row["R"], row["method"]) == (2.0, 3.117, "first-harmonic")
    assert row["V"] == pytest.approx(0.0088452, abs=5e-8)
    written = tomllib.loads((in_tmp / "o" / "c.case.toml").read_text())
    assert written["swimmer"]["eps"] == 2.0 and written["fluid"]["R"] == 3.117
    assert written["solver"]["method"] == ["first-harmonic"]
    assert written["output"]["name"] == "c"


def test_flag_replaces_the_files_alternative(in_tmp):
    """A flag may give the alternative to a file value (units for R, eps for a stroke)."""
    (in_tmp / "c.toml").write_text('[swimmer]\nxi = 0.5\ndelta = 3.5\neps = 2.0\n'
                                   '[fluid]\nR = 1.0\n')
    row = run_row("velocity", "c.toml", "--eta", 1, "--rho", 3.117, "--omega", 1)
    assert row["R"] == pytest.approx(3.117)
    run("optimize", "--delta", 3.5, "--out", "o", "-q")
    row = run_row("optimize", "o/optimize-xi.case.toml", "--eps", 1)  # file has a stroke
    assert row["eps"] == 1.0 and row["stroke"] == "fixed eps"
    # a sweep in units over omega replaces the default R range
    run("sweep-R", "--a", 1, "--b", 0.5, "--d", 3.5, "--f", 2, "--eta", 1, "--rho", 1,
        "--rho-a", 1, "--rho-b", 1, "--omega", "0.1:10:5", "--out", "u", "-q")
    assert len(pd.read_csv(in_tmp / "u" / "sweep-R.csv")) == 5


@pytest.mark.parametrize("args", [
    ["sweep-R", "--xi", 0.5, "--delta", 3.5, "--eps", 2, "--R", "0.1:10:6:log",
     "--method", "exact", "--method", "first-harmonic", "--method", "harmonics"],
    ["velocity", "--a", 8, "--b", 5, "--d", 28, "--f", 10, "--eta", 0.2, "--rho", 1,
     "--rho-a", 8, "--rho-b", 4, "--omega", "0.5,1"],
    ["optimize", "--delta", "3,4"],
    ["sweep", "--over", "sigma", "--xi", 0.5, "--delta", 3.5, "--eps", 1.5,
     "--sigma-a", "0.5,1,2"],
    ["power", "--R-a", "0.1,10", "--S-a", "1,2"],
], ids=["sweep-R", "velocity-units", "optimize", "sweep-over-sigma", "power"])
def test_rerun_of_written_case_reproduces_csv(in_tmp, args):
    run(*args, "--out", "first", "--name", "case", "-q")
    first = in_tmp / "first"
    case_file = first / "case.case.toml"
    case = tomllib.loads(case_file.read_text())
    assert case["twosphere_version"] and case["solver"]["model"] == ["oseen-dipole"]
    run(args[0], case_file, "--out", "second", "-q")
    second = in_tmp / "second"
    assert (first / "case.csv").read_bytes() == (second / "case.csv").read_bytes()
    # the second resolved case is the first one, but for the output directory
    again = tomllib.loads((second / "case.case.toml").read_text())
    case["output"]["dir"] = again["output"]["dir"]
    assert again == case


def test_case_file_for_another_command_is_refused(in_tmp):
    (in_tmp / "c.toml").write_text('command = "power"\n')
    result = run("velocity", "c.toml", code=2)
    assert "command = 'power'" in result.output


def test_case_file_command_alias(in_tmp):
    (in_tmp / "c.toml").write_text('command = "sweep"\n[swimmer]\nxi = 0.5\ndelta = 3.5\n'
                                   'eps = 2.0\n[fluid]\nR = [0.5, 1.0]\n[output]\n'
                                   'dir = "fromfile"\nfigure = false\n')
    run("sweep-R", "c.toml", "-q")
    assert sorted(p.name for p in (in_tmp / "fromfile").iterdir()) == ["c.case.toml", "c.csv"]


# ----------------------------------------------------------------------------- output options


def test_fig_format_pdf_svg(in_tmp):
    run("sweep-R", "--xi", 0.5, "--delta", 3.5, "--eps", 2, "--R", "0.1:10:5:log",
        "--fig-format", "pdf,svg", "--out", "o", "-q")
    out = in_tmp / "o"
    assert (out / "sweep-R.pdf").read_bytes().startswith(b"%PDF")
    assert b"<svg" in (out / "sweep-R.svg").read_bytes()[:2000]
    assert not (out / "sweep-R.png").exists()


def test_reproduce_fig_format_writes_every_figure_in_each_format(in_tmp):
    run("reproduce", "--only", "fig01,fig13,table1", "--fig-format", "pdf,svg", "--out", "o",
        "-q")
    out = in_tmp / "o"
    for name in ("fig01", "fig13", "fig13-surface"):
        assert (out / f"{name}.pdf").read_bytes().startswith(b"%PDF")
        assert "<text" in (out / f"{name}.svg").read_text()  # svg.fonttype: none
    assert not list(out.glob("*.png"))
    assert "figure_formats" in (out / "fig01.case.toml").read_text()  # the case file says so
    assert (out / "table1.md").exists()  # a case without figures takes no formats


def test_no_figure(in_tmp):
    run("sweep-R", "--xi", 0.5, "--delta", 3.5, "--eps", 2, "--R", "0.1:10:5:log",
        "--no-figure", "--out", "o", "-q")
    assert not list((in_tmp / "o").glob("*.png"))


@pytest.mark.parametrize("args", [
    ["velocity", *POINT],
    ["velocity", *POINT, "--out", "o"],
    ["sweep-R", "--xi", 0.5, "--delta", 3.5, "--eps", 2, "--R", "0.1:1:3", "--out", "o"],
    ["optimize", "--delta", 3.5, "--out", "o", "--format", "json"],
    ["power", "--table1", "--out", "o"],
])
def test_quiet_silences_stderr_not_the_results(args):
    """-q silences the messages on stderr, never the results on stdout."""
    result = run(*args, "--quiet")
    assert result.stderr == ""
    assert result.stdout.strip() and result.stdout == run(*args).stdout


def test_outputs_are_ordinary_files(in_tmp):
    run("velocity", *POINT, "--out", "o", "-q")
    mask = os.umask(0)
    os.umask(mask)
    for path in (in_tmp / "o").iterdir():
        assert path.stat().st_mode & 0o777 == 0o666 & ~mask


def test_figures_are_closed():
    import matplotlib.pyplot as plt

    run("sweep-R", "--xi", 0.5, "--delta", 3.5, "--eps", 2, "--R", "0.1:1:3", "--out", "o",
        "-q")
    run("sweep-R", "--xi", 0.5, "--delta", 3.5, "--eps", "1,2", "--R", "0.1:1:3",
        "--out", "o2", "-q")  # several swimmers: no V(R) figure, but a CSV
    assert plt.get_fignums() == []


# ----------------------------------------------------------------------------- help


COMMANDS = ["velocity", "sweep-R", "sweep", "optimize-xi", "optimize", "expand", "power"]


@pytest.mark.parametrize("command", COMMANDS)
def test_help_has_an_example(command):
    result = run(command, "--help")
    assert "Example" in result.stdout and "twosphere" in result.stdout


def test_main_help_and_version():
    assert "Example" in run("--help").stdout
    assert "twosphere" in run("--version").stdout


# ----------------------------------------------------------------------------- console script


def test_console_script_in_a_subprocess(tmp_path):
    script = shutil.which("twosphere") or str(pathlib.Path(sys.executable).with_name("twosphere"))
    if not os.path.exists(script):
        pytest.skip("the twosphere console script is not installed")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    completed = subprocess.run(
        [script, "velocity", *POINT, "--method", "first-harmonic", "--format", "json"],
        capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert completed.returncode == 0, completed.stderr
    row, = json.loads(completed.stdout)
    assert row["V"] == pytest.approx(0.0088452, abs=5e-8)
    bad = subprocess.run([script, "velocity", "--xi", "half"], capture_output=True, text=True,
                         cwd=tmp_path, env=env, timeout=120)
    assert bad.returncode == 2 and "--xi" in bad.stderr and "Traceback" not in bad.stderr
    # the subprocess used this worktree's package
    where = subprocess.run([sys.executable, "-c", "import twosphere_cli; print(twosphere_cli.__file__)"],
                           capture_output=True, text=True, cwd=tmp_path, env=env, timeout=60)
    assert where.stdout.strip().startswith(str(ROOT))


def test_help_lists_each_command_with_its_aliases():
    """The names the README teaches (sweep, optimize) are the names --help shows."""
    result = CliRunner().invoke(main, ["--help"])
    assert result.exit_code == 0
    assert "sweep-R, sweep " in result.output and "optimize-xi, optimize " in result.output
    assert "columns                The columns the commands write: name, unit and meaning" \
        in result.output
