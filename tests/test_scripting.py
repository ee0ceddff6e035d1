"""Issue 13: shell scripts, CI and notebooks.

stdout that pipes (JSON always an array, NDJSON, every row of a table on a pipe, ``-q``
silencing only stderr), shipped cases by name, help that lists what a command takes, the
DataFrame API, matplotlib's backend left alone, ``--skip-invalid``.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

import twosphere_cli as ts
from twosphere_cli.cli import main
from twosphere_cli.output import format_rows
from twosphere_cli.solvers import Status

ROOT = pathlib.Path(__file__).resolve().parents[1]
POINT = ["--xi", "0.5", "--delta", "3.5", "--eps", "2"]


def shell(command: str, cwd) -> subprocess.CompletedProcess:
    """A shell pipeline with this checkout's twosphere (``python -m twosphere_cli``)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    command = command.replace("twosphere ", f"{sys.executable} -m twosphere_cli ")
    return subprocess.run(["bash", "-o", "pipefail", "-c", command], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_json_is_an_array_through_a_pipe(tmp_path):
    one = shell(f"twosphere velocity {' '.join(POINT)} --R 3 --format json -q "
                f"| {sys.executable} -m json.tool", tmp_path)
    assert one.returncode == 0, one.stderr
    rows = json.loads(one.stdout)
    assert isinstance(rows, list) and len(rows) == 1 and rows[0]["R"] == 3
    four = shell(f"twosphere velocity {' '.join(POINT)} --R 0.5:5:4 --format json -q "
                 f"| {sys.executable} -m json.tool", tmp_path)
    assert four.returncode == 0 and len(json.loads(four.stdout)) == 4
    assert one.stderr == "" and four.stderr == ""


def test_ndjson_is_one_object_a_line(tmp_path):
    result = shell(f"twosphere velocity {' '.join(POINT)} --R 0.5:5:3 --method exact "
                   "--format ndjson -q", tmp_path)
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 3
    assert [json.loads(line)["R"] for line in lines] == [0.5, 2.75, 5.0]


def test_a_piped_table_has_every_row(tmp_path):
    result = shell(f"twosphere sweep-R {' '.join(POINT)} --R 0.01:100:200:log --no-figure "
                   "--out o -q | cat", tmp_path)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 1 + 200 and "more rows" not in result.stdout


def test_a_table_is_cut_only_on_a_terminal():
    table = pd.DataFrame({"R": np.arange(100.0), "V": np.ones(100)})
    assert len(format_rows(table, "table").splitlines()) == 101
    shown = format_rows(table, "table", terminal=True).splitlines()
    assert len(shown) == 1 + 40 + 1 and "60 more rows" in shown[-1] and "csv" in shown[-1]


def test_quiet_keeps_stdout(tmp_path):
    result = shell("twosphere optimize --delta 3.5 --format json -q", tmp_path)
    assert result.stderr == "" and json.loads(result.stdout)[0]["xi_x"] > 0


def test_shipped_case_by_name_from_an_empty_directory(tmp_path):
    listing = shell("twosphere cases", tmp_path)
    names = [line.split()[0] for line in listing.stdout.splitlines()]
    assert names == sorted([f"fig{n:02d}" for n in range(1, 14)] + [
        "table1", "navier-stokes", "navier-stokes-optimum", "navier-stokes-solve",
        "extension-fig05", "extension-reversal"], key=lambda name: name + ".toml")  # file order
    assert "sweep-R" in listing.stdout and "Fig. 5" in listing.stdout
    shown = shell("twosphere cases show fig05", tmp_path)
    assert shown.stdout.startswith("# Fig. 5") and 'command = "sweep-R"' in shown.stdout
    run = shell("twosphere sweep-R fig05 --R 0.1:10:5:log -q --format csv", tmp_path)
    assert run.returncode == 0, run.stderr
    assert len(run.stdout.strip().splitlines()) == 1 + 5 * 4  # 2 methods + 2 laws
    assert sorted(p.name for p in (tmp_path / "outputs").iterdir()) == [
        "fig05.case.toml", "fig05.csv", "fig05.png"]
    wrong = shell("twosphere velocity fig05", tmp_path)
    assert wrong.returncode == 2 and "command = 'sweep-R'" in wrong.stderr
    missing = shell("twosphere cases show fig99", tmp_path)
    assert missing.returncode == 2 and "fig05" in missing.stderr


# ----------------------------------------------------------------------------- help
def help_text(*args) -> str:
    result = CliRunner().invoke(main, [*args, "--help"])
    assert result.exit_code == 0
    return result.output


def test_main_help_does_not_cut_descriptions():
    text = help_text()
    commands = text.split("Commands:")[1]
    for name in ("expand", "power", "relaxation", "cases"):
        assert name in commands
    # click cuts at the first ". ": "The amplitude expansion of Sec." must not appear
    assert "of Sec.\n" not in commands and "(Sec.\n" not in commands
    assert "Sec. VIII" in commands


@pytest.mark.parametrize("command,absent,present", [
    ("power", ["--stroke", "--R ", "--sigma-a", "--jobs", "--over"], ["--table1", "--R-a"]),
    ("velocity", ["--fig-format", "--no-figure", "--stroke", "--over"], ["--jobs", "--R "]),
    # in units it takes a, d, f, the densities and the fluid, not b (it chooses xi = b/a)
    ("optimize", ["--xi", "--R ", "--b ", "--jobs"], ["--stroke", "--small-amplitude", "--a ",
                                                     "--omega"]),
    ("expand", ["--method", "--harmonics", "--jobs"], ["--model", "--eps"]),
    ("relaxation", ["--xi", "--model"], ["--out", "--fig-format"]),
])
def test_each_command_lists_only_what_it_takes(command, absent, present):
    text = help_text(command)
    for flag in absent:
        assert flag not in text, flag
    for flag in present:
        assert flag in text, flag
    assert "Example" in text


def test_options_are_grouped():
    text = help_text("sweep-R")
    headings = [line.rstrip(":") for line in text.splitlines() if line.endswith(":")
                and not line.startswith(" ")]
    assert headings[:1] == ["Usage"] or "Swimmer (groups)" in headings
    for heading in ("Swimmer (groups)", "Swimmer in units (any consistent system)", "Solver",
                    "Output", "Parallel"):
        assert heading in headings, headings


# ----------------------------------------------------------------------------- the API
def test_dataframe_api():
    table = ts.sweep(xi=0.5, delta=3.5, eps=2, R=np.geomspace(0.1, 10, 5),
                     method=["first-harmonic", "exact"])
    assert isinstance(table, pd.DataFrame) and len(table) == 10 and "V" in table
    # the same columns as the CSV of the command
    csv = CliRunner().invoke(main, ["velocity", *POINT, "--R", "0.1:10:5:log", "--method",
                                    "first-harmonic", "--method", "exact", "--format", "csv"])
    assert list(table.columns) == csv.output.splitlines()[0].split(",")
    best = ts.optimize(delta=[3.5, 4])
    assert len(best) == 2 and "xi_x" in best
    # published sec7-opt-od-rho1-xi: xi_x(3.5) = 0.570
    assert round(float(best["xi_x"].iloc[0]), 3) == 0.570
    assert len(ts.expand(xi=0.5, delta=3.5, R=2, eps=[0.0, 1.0, 2.0])) == 3
    assert len(ts.power(R_a=[0.1, 1.0], S_a=[1.0, 2.0])) == 2 * 2 * 2
    peaks = ts.sweep(over="eps", xi=0.625, delta=3.5, eps=[0.5, 1.0], sigma_a=8, sigma_b=8)
    assert {"R_x", "V_x"} <= set(peaks) and len(peaks) == 2


def test_dataframe_api_keeps_a_pandas_index():
    eps = pd.Series([0.5, 1.0, 1.5], index=pd.Index(["low", "mid", "high"], name="stroke"))
    table = ts.sweep(xi=0.5, delta=3.5, eps=eps, R=1.0, method=["exact", "first-harmonic"])
    assert table.index.name == "stroke"
    assert list(table.index) == ["low", "mid", "high"] * 2
    assert (table.loc["mid", "eps"] == 1.0).all()


def test_dataframe_api_refuses_what_the_cli_refuses():
    with pytest.raises(ValueError, match="overlap"):
        ts.sweep(xi=0.5, delta=3.5, eps=2.5, R=1.0)
    with pytest.raises(ValueError, match="xi = '0.5'"):  # ValueError, as the README says
        ts.sweep(xi="0.5", delta=3.5, eps=1, R=1)
    with pytest.raises(ValueError, match="xi does not apply with table1: "):  # no flags
        ts.power(table1=True, xi=0.7)


def test_importing_leaves_the_matplotlib_backend_alone():
    code = ("import matplotlib; matplotlib.use('svg'); import twosphere_cli, "
            "twosphere_cli.figures, twosphere_cli.runs, twosphere_cli.api; "
            "print(matplotlib.get_backend())")
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert completed.stdout.strip() == "svg", completed.stderr


# ----------------------------------------------------------------------------- --skip-invalid
def test_skip_invalid_keeps_the_row_and_says_why(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = ["velocity", "--xi", "0.3:0.8:6", "--delta", "3.5", "--eps", "2", "--R", "1"]
    refused = CliRunner().invoke(main, args)
    assert refused.exit_code == 2 and "--skip-invalid" in refused.output
    result = CliRunner().invoke(main, [*args, "--skip-invalid", "--method", "exact",
                                       "--method", "first-harmonic", "--format", "json",
                                       "--out", "o"])
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)
    assert len(rows) == 12
    for row in rows:
        overlapping = row["eps"] > row["delta"] - 1 - row["xi"]
        assert (row["V"] is None) == overlapping
        assert ("overlap" in row["note"]) == overlapping
    # order kept: each method's block runs over xi in order
    assert [row["xi"] for row in rows[:6]] == pytest.approx([0.3, 0.4, 0.5, 0.6, 0.7, 0.8])
    table = pd.read_csv(tmp_path / "o" / "velocity.csv")
    assert table["V"].isna().sum() == 6
    assert "skip_invalid = true" in (tmp_path / "o" / "velocity.case.toml").read_text()
    # the same in a peak sweep
    peaks = CliRunner().invoke(main, ["sweep", "--over", "xi", "--xi", "0.5,1,2", "--delta", 4,
                                      "--eps", "1.5", "--skip-invalid", "--format", "json",
                                      "--no-figure", "--out", "o"])
    first, symmetric, overlapping = json.loads(peaks.stdout)
    assert first["R_x"] > 0 and first["note"] == ""
    assert "V = 0 identically" in symmetric["note"]  # xi = 1, equal densities: no peak
    assert overlapping["R_x"] is None and "overlap" in overlapping["note"]


def test_skip_invalid_with_the_small_amplitude_laws(tmp_path, monkeypatch):
    """The shipped fig05 case draws Eq. 6.1 and the Hubert law beside the methods: their
    rows are skipped alike, and keep a status (0 where computed) like every other row."""
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["sweep-R", "fig05", "--R", "0.1:10:3", "--delta",
                                       "1.2,3.5", "--skip-invalid", "--no-figure",
                                       "--format", "json", "--out", "o"])
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)
    assert len(rows) == 4 * 2 * 3  # exact, first-harmonic, asymptotic, hubert x delta x R
    for row in rows:
        assert (row["status"] == "SKIPPED") == (row["delta"] == 1.2)
        assert (row["V"] is None) == (row["delta"] == 1.2)
    laws = [row for row in rows if row["method"] in ("asymptotic", "hubert")
            and row["delta"] == 3.5]
    assert all(row["model"] is None for row in laws)  # a law of the swimmer, of no model
    assert len(laws) == 6 and all(row["status"] == "OK" and row["V"] > 0 for row in laws)


def test_solution_has_a_short_repr_and_a_frame():
    point = ts.solution(xi=0.5, delta=3.5, eps=2, R=3.117)
    assert repr(point) == "Solution(oseen-dipole, first-harmonic, V=0.0088451727, 1/1 trusted)"
    grid = ts.solution(xi=0.5, delta=3.5, eps=[1.0, 2.0], R=np.geomspace(0.1, 10, 3)[:, None],
                       method="exact")
    text = repr(grid)
    assert text.startswith("Solution(oseen-dipole, exact, shape=(3, 2), V=") and "\n" not in text
    frame = grid.to_frame()
    assert len(frame) == 6 and list(frame["eps"]) == [1.0, 2.0] * 3
    # the same numbers and columns as the CLI's velocity table for the same grid
    table = ts.sweep(xi=0.5, delta=3.5, eps=[1.0, 2.0], R=list(np.geomspace(0.1, 10, 3)),
                     method="exact")
    table = table.sort_values(["R", "eps"]).reset_index(drop=True)
    np.testing.assert_allclose(frame.sort_values(["R", "eps"])["V"], table["V"], rtol=1e-12)
    assert set(frame.columns) <= set(table.columns) | {"harmonics"}


def test_a_skipped_point_in_the_middle_of_each_block_keeps_its_place(tmp_path, monkeypatch):
    """eps = 3 overlaps (delta - 1 - xi = 2) between two points that do not: in each block
    (model x method) it stays second, and every other row holds its own point's value."""
    monkeypatch.chdir(tmp_path)
    solver = ["--method", "exact", "--method", "first-harmonic", "--model", "oseen-dipole",
              "--model", "oseen-star", "--format", "json"]
    swimmer = ["--xi", "0.5", "--delta", "3.5", "--R", "1.5"]
    rows = json.loads(CliRunner().invoke(main, ["velocity", *swimmer, "--eps", "1,3,1.5",
                                                "--skip-invalid", *solver]).stdout)
    valid = json.loads(CliRunner().invoke(main, ["velocity", *swimmer, "--eps", "1,1.5",
                                                 *solver]).stdout)
    assert [row["eps"] for row in rows] == [1, 3, 1.5] * 4
    skipped = rows[1::3]
    assert all(row["status"] == "SKIPPED" and row["V"] is None for row in skipped)
    kept = [row for row in rows if row["eps"] != 3]
    assert [(r["model"], r["method"], r["eps"]) for r in kept] == [
        (r["model"], r["method"], r["eps"]) for r in valid]
    assert [r["V"] for r in kept] == pytest.approx([r["V"] for r in valid], rel=1e-12)
    assert {(r["model"], r["method"]) for r in skipped} == {
        (r["model"], r["method"]) for r in valid}
    assert [(r["model"], r["method"]) for r in skipped] == [
        (r["model"], r["method"]) for r in valid[::2]]
