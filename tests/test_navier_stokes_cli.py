"""Issue 22, item 2: ``twosphere navier-stokes --solve``, the finite-element solver on the
command line.

One solver point in all (``--solve --R 1``, the default swimmer, about 2-4 s on an idle
core): its v2 against the shipped Derr et al. value, in the CSV and in ``--format json``.
The refusals and ``--help`` cost no solve; the figure of several ``R`` is checked with the
solver replaced by a table of the same shape (that test is of the drawing, not the physics).
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from tests.conftest import invoke, refused
from twosphere_cli import cases, runs
from twosphere_cli.data import navier_stokes_document


def shipped_series(delta: float) -> dict:
    """The shipped Derr et al. series of ``delta`` (xi = 0.5, neutrally buoyant)."""
    return next(s for s in navier_stokes_document()["series"] if s["delta"] == delta)


def test_solve_at_R_1_matches_the_shipped_data_in_csv_and_json(solved_at_R_1):
    """``navier-stokes --solve --R 1 --format json`` (conftest's run, which test_columns
    reads too)."""
    result, out = solved_at_R_1
    series = shipped_series(3.0)
    shipped = series["v2"][series["R"].index(1)]
    # the default swimmer is the shipped series' (that is what makes it a check)
    written = cases.load_case(out / "navier-stokes.case.toml")
    assert written["swimmer"] == {k: series[k] for k in ("xi", "delta", "sigma_a", "sigma_b")}
    assert written["navier_stokes"] == {"R": 1.0, "solve": True}
    csv = pd.read_csv(out / "navier-stokes.csv", keep_default_na=False)
    assert list(csv["R"]) == [1.0]
    assert {"R", "v2", "v2_error", "status", "note"} <= set(csv.columns)
    assert csv["v2"][0] == pytest.approx(shipped, rel=0.01)
    assert csv["status"][0] == "OK" and csv["note"][0] == ""
    # the error estimate (two mesh levels) is small and positive, not a placeholder
    assert 0 < csv["v2_error"][0] < 0.01 * abs(csv["v2"][0])
    row, = json.loads(result.stdout)
    assert row["R"] == 1.0 and row["v2"] == pytest.approx(shipped, rel=0.01)
    assert row["v2"] == pytest.approx(csv["v2"][0], rel=1e-9)
    # one R: the CSV and the case, no figure, and stderr says why
    assert sorted(p.name for p in out.iterdir()) == ["navier-stokes.case.toml",
                                                     "navier-stokes.csv"]
    assert "no figure: one value of R" in result.stderr


@pytest.mark.parametrize("args, needles", [
    (["--eps", 1, "--solve"], ["--eps does not apply with --solve",
                               "the solver is the eps -> 0 limit: v2 = V/eps^2"]),
    (["--solve", "--stroke", "d-2a"], ["--stroke", "eps -> 0 limit"]),
    (["--solve", "--method", "exact"], ["--method does not apply with --solve",
                                        "Navier-Stokes equations"]),
    (["--solve", "--harmonics", 4], ["--harmonics does not apply with --solve"]),
    (["--solve", "--model", "oseen-dipole"], ["--model does not apply with --solve",
                                              "no model"]),
    # the swimmer in units (issue 23): whole, and the fluid in units only with it
    (["--solve", "--a", 1], ["a swimmer in units needs", "--b", "--d"]),
    (["--solve", "--eta", 1], ["--eta", "only with the swimmer in units"]),
    # a key of the solve mode without --solve: the comparison's swimmers are the data's
    (["--xi", 0.7], ["--xi does not apply to navier-stokes", "shipped Navier-Stokes data",
                     "--solve"]),
    (["--no-solve", "--delta", 4], ["--delta does not apply", "--solve"]),
    (["--eps", 1], ["--eps does not apply to navier-stokes"]),
    (["--solve", "--xi", "0.5,0.6"], ["--xi must be a single number", "one swimmer"]),
    (["--solve", "--xi", 1, "--delta", 2], ["the spheres overlap at rest", "delta > 1 + xi"]),
    (["--solve", "--sigma-b", 0], ["--sigma-b must be > 0"]),
    (["--solve", "--R", "0,1"], ["--R must be > 0"]),
])
def test_solve_refusals(tmp_path, args, needles):
    refused(invoke("navier-stokes", *args, "--out", tmp_path / "o"), *needles)
    assert not (tmp_path / "o").exists()


def test_solve_case_file_refuses_the_fluid_section(tmp_path):
    case = tmp_path / "case.toml"
    case.write_text('command = "navier-stokes"\n[navier_stokes]\nsolve = true\n'
                    '[fluid]\nR = [1, 10]\n')
    refused(invoke("navier-stokes", case, "--out", tmp_path / "o"),
            "fluid.R does not apply with --solve", "navier_stokes.R (--R)")


def test_help_shows_solve_with_an_example_and_hides_the_refused_flags():
    result = invoke("navier-stokes", "--help")
    assert result.exit_code == 0
    assert "--solve" in result.stdout
    example = [line for line in result.stdout.splitlines()
               if line.strip().startswith("twosphere navier-stokes --solve")]
    assert example, result.stdout
    # refused in every mode: accepted on the command line (to say why), not offered
    for flag in ("--eps", "--method", "--harmonics"):
        assert flag not in result.stdout
    assert "--omega" in result.stdout  # --solve and --optimum take the swimmer in units


def test_solve_draws_v2_of_R_for_several_R(tmp_path, monkeypatch):
    """The figure and the all-or-nothing files of a run with two R, the solver replaced by
    a table of its shape (the numbers are the shipped series', the test is of the drawing)."""
    series = shipped_series(3.0)
    R = np.array([1.0, 100.0])
    v2 = np.array([series["v2"][series["R"].index(r)] for r in R])

    def table(xi, delta, R, sigma_a, sigma_b):
        return pd.DataFrame({"xi": xi, "delta": delta, "sigma_a": sigma_a, "sigma_b": sigma_b,
                             "R": R, "v2": v2, "v2_coarse": v2, "v2_error": 0.0, "status": 0,
                             "note": "", "seconds": 1.0})

    monkeypatch.setattr(runs.navier_stokes, "navier_stokes_v2_table", table)
    result = invoke("navier-stokes", "--solve", "--R", "1,100", "--out", tmp_path,
                    "--format", "csv", "-q")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "navier-stokes.case.toml", "navier-stokes.csv", "navier-stokes.png"]
    assert (tmp_path / "navier-stokes.png").stat().st_size > 0
    written = pd.read_csv(tmp_path / "navier-stokes.csv")
    assert "seconds" not in written  # the table is what the case determines
    assert list(written["R"]) == [1.0, 100.0]


def test_solve_without_the_extra_says_how_to_install(tmp_path, monkeypatch):
    def missing(*args, **kwargs):
        raise ModuleNotFoundError("No module named 'skfem'")

    monkeypatch.setattr(runs.navier_stokes, "navier_stokes_v2_table", missing)
    refused(invoke("navier-stokes", "--solve", "--out", tmp_path / "o"),
            "twosphere[navier-stokes]", "skfem")
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------- --optimum
@pytest.mark.parametrize("args, needles", [
    (["--optimum", "--xi", 0.5], ["--xi does not apply with --optimum", "chooses xi"]),
    (["--optimum", "--R", 10], ["--R does not apply with --optimum", "chooses R"]),
    (["--optimum", "--eps", 1], ["--eps does not apply with --optimum", "eps -> 0 limit"]),
    (["--optimum", "--method", "exact"], ["--method does not apply with --optimum"]),
    (["--optimum", "--delta", "3,4"], ["--delta must be a single number"]),
    (["--optimum", "--delta", 1.1], ["--delta must exceed 1.2"]),
    (["--optimum", "--sigma-a", 0], ["--sigma-a must be > 0"]),
    (["--optimum", "--no-figure"], ["does not apply with --optimum", "a table"]),
])
def test_optimum_refusals(tmp_path, args, needles):
    refused(invoke("navier-stokes", *args, "--out", tmp_path / "o"), *needles)
    assert not (tmp_path / "o").exists()


def test_optimum_from_the_cache_beside_each_model(tmp_path):
    """The shipped optimum case's inputs (delta = 3, neutrally buoyant) are cached: the
    run takes the solver's values from the package cache, with its provenance, and the
    models' own optima afresh (they agree with optimize --small-amplitude: the study's
    tests)."""
    result = invoke("navier-stokes", "--optimum", "--delta", 3, "--out", tmp_path,
                    "--format", "json", "-q")
    assert result.exit_code == 0, result.output
    rows = {row["model"]: row for row in json.loads(result.stdout)}
    assert list(rows) == ["navier-stokes", "oseen", "oseen-star", "oseen-dipole",
                          "oseen-dipole-streaming"]
    assert all(row["source"].startswith("cache: twosphere") for row in rows.values())
    best = rows["navier-stokes"]
    assert 0.3 < best["xi_x"] < 0.9 and 1 < best["R_2xx"] < 30
    assert all(row["v2_ns"] <= best["v2_ns"] + best["v2_ns_error"] for row in rows.values())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["navier-stokes.case.toml",
                                                          "navier-stokes.csv"]


def test_help_shows_the_optimum_example():
    result = invoke("navier-stokes", "--help")
    assert "twosphere navier-stokes --optimum --delta 3" in result.stdout
