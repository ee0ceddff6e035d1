"""Issue 16: the shipped Navier-Stokes data, the models' small-amplitude v2 beside it, the
reversal search, and the navier-stokes command, cases and report section."""

from __future__ import annotations

import tomllib

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

import twosphere_cli as ts
from tests.conftest import PAPER_MODELS, SHARED
from tests.extension_model import RETARDED
from twosphere_cli.cli import main
from twosphere_cli.data import NAVIER_STOKES_FILE
from twosphere_cli.figures import symlog_threshold
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.solvers import Status, solve
from twosphere_cli.studies.asymptotics import small_amplitude_velocity
from twosphere_cli.studies.navier_stokes import (NAVIER_STOKES, comparison_table,
                                                 data_mesh_refinement, data_reversal,
                                                 navier_stokes_series, small_amplitude_v2,
                                                 summary_table)

PACKAGE_DATA = ts.__file__.rsplit("/", 1)[0] + "/data/" + NAVIER_STOKES_FILE
EXTENSION = "oseen-dipole-streaming"


# ----------------------------------------------------------------------------- the data
def test_shipped_data_carry_their_provenance():
    text = open(PACKAGE_DATA, encoding="utf-8").read()
    for words in ("nderr/reciprocal_swimming", "3f8bb0b", "J. Fluid Mech. 952, A8",
                  "under-resolved", "R = 87 +- 3 at delta = 3"):
        assert words in text
    shared = SHARED / "data" / NAVIER_STOKES_FILE
    if shared.exists():  # the copy is the file as delivered
        assert shared.read_bytes() == open(PACKAGE_DATA, "rb").read()


def test_refined_points_start_from_the_shipped_values():
    """navier-stokes-derr-refined.toml: each point's first mesh is the shipped one, its
    first value the shipped value there, and its meshes increase."""
    shipped = {(s.delta, R): (v2, mesh) for s in navier_stokes_series()
               for R, v2, mesh in zip(s.R, s.v2, s.mesh)}
    refined = data_mesh_refinement()
    assert len(refined) == 10
    for point in refined:
        v2, mesh = shipped[(point.delta, point.R)]
        assert point.shipped_mesh == mesh
        assert abs(point.v2[0] - v2) <= 5e-9  # the code prints v2 to 1e-8
        assert np.all(np.diff(point.mesh) > 0)


def test_series_as_read():
    first, second = navier_stokes_series()
    assert (first.delta, first.R.size, second.delta, second.R.size) == (3.0, 16, 3.5, 8)
    assert first.xi == second.xi == 0.5 and first.sigma_a == first.sigma_b == 1.0
    assert first.R[0] == 0.1 and first.v2[0] == 0.0007211 and first.mesh[-1] == 128


def test_data_reversal_is_the_stated_one():
    """Linear in log R between the points around the change of sign; the file states
    R = 87 +- 3 (delta = 3) and 80 (delta = 3.5)."""
    first, second = navier_stokes_series()
    assert data_reversal(first) == pytest.approx(87, abs=3)
    assert data_reversal(second) == pytest.approx(80, abs=1)


# ----------------------------------------------------------------------------- v2 of a model
@pytest.mark.parametrize("model", PAPER_MODELS)
def test_small_amplitude_v2_of_the_papers_models_is_eq_6_7(model):
    """The O(eps^2) limit taken through the Model interface equals the paper's closed form
    (Eqs. 6.7, 6.8 corrected: docs/errata.md)."""
    groups = dict(xi=np.array([[0.3], [0.5], [1.7]]), delta=3.5, sigma_a=1.5, sigma_b=0.5)
    R = np.geomspace(1e-3, 1e3, 9)
    np.testing.assert_allclose(small_amplitude_v2(model, R=R, **groups),
                               small_amplitude_velocity(R=R, eps=1.0, model=model, **groups),
                               rtol=1e-11)


def test_small_amplitude_v2_of_a_model_with_a_sampled_mean_force():
    """A model that does not know its mean impetus (the test model): the mean of the
    sampled impetus; against the exact solution at eps = 1e-3."""
    R = np.array([0.3, 3.0, 30.0])
    exact = solve(Swimmer.from_groups(xi=0.6, delta=3.2, eps=1e-3, R=R), RETARDED, "exact").V
    np.testing.assert_allclose(small_amplitude_v2(RETARDED, xi=0.6, delta=3.2, R=R),
                               exact / 1e-6, rtol=1e-5)


# ----------------------------------------------------------------------------- the tables
@pytest.fixture(scope="module")
def table():
    return comparison_table(["oseen-dipole", EXTENSION], np.geomspace(0.05, 1000, 25))


def test_comparison_table(table):
    data = table[table["method"] == "data"]
    assert set(data["model"]) == {NAVIER_STOKES, "oseen-dipole", EXTENSION}
    assert len(data) == 3 * (16 + 8)
    # each model value beside the data point at its own R: the Oseen-Dipole ratio is
    # Eq. 6.7 (the paper's closed form, not the table's route) over the file's value
    with open(PACKAGE_DATA, "rb") as handle:
        shipped = tomllib.load(handle)["series"]
    for series in shipped:
        rows = data[(data["model"] == "oseen-dipole") & (data["delta"] == series["delta"])]
        R = np.array(series["R"], dtype=float)
        np.testing.assert_array_equal(rows["R"], R)
        closed = small_amplitude_velocity(R=R, eps=1.0, xi=series["xi"], delta=series["delta"],
                                          sigma_a=series["sigma_a"], sigma_b=series["sigma_b"],
                                          model="oseen-dipole")
        np.testing.assert_allclose(rows["ratio"], closed / np.array(series["v2"]), rtol=1e-10)
    resolved = data["R"] < 150
    assert (data["note"][resolved & (data["model"] != EXTENSION)] == "").all()
    assert data["note"][~resolved].str.contains("under-resolved").all()
    curve = table[(table["method"] == "curve") & (table["model"] == EXTENSION)]
    low = curve["R"] < 0.1
    assert low.any() and curve["note"][low].str.contains("not validated").all()
    assert (curve["note"][~low] == "").all()
    # the status says it too (the figure draws untrusted points faint), from the model's
    # own range: OUTSIDE_MODEL_RANGE below R = 0.1 for the extension, never for the paper's
    assert (curve["status"][low] == int(Status.OUTSIDE_MODEL_RANGE)).all()
    assert (curve["status"][~low] == 0).all()
    paper = table[table["model"] == "oseen-dipole"]
    assert (paper["status"][paper["method"] != "reversal"] == 0).all()
    reversal = table[table["method"] == "reversal"].set_index(["delta", "model"])
    assert np.isnan(reversal.loc[(3.0, "oseen-dipole"), "R"])
    assert "no reversal" in reversal.loc[(3.0, "oseen-dipole"), "note"]
    assert reversal.loc[(3.0, "oseen-dipole"), "status"] & int(Status.NO_REVERSAL)
    assert reversal.loc[(3.5, EXTENSION), "status"] == 0
    assert reversal.loc[(3.5, EXTENSION), "v2"] == 0


def test_summary_measures_what_the_issue_asks(table):
    """The extension meets the issue's target on the shipped data (rms <= 35 % for
    R <= 20, reversal within 20 %); the Oseen-Dipole model is 2-8 times low and never
    reverses (the issue's table)."""
    summary = summary_table(table).set_index(["delta", "model"])
    for delta in (3.0, 3.5):
        extension, paper = summary.loc[(delta, EXTENSION)], summary.loc[(delta, "oseen-dipole")]
        assert extension.rms_low_R < 0.25 < 0.4 < paper.rms_low_R
        assert abs(extension.R_rev_error) < 0.1
        assert np.isnan(paper.R_rev) and "no reversal" in paper.note
    assert summary.loc[(3.0, EXTENSION), "points_low_R"] == 8


# ----------------------------------------------------------------------------- command line
def test_navier_stokes_command_writes_figures_csv_and_summary(tmp_path):
    result = CliRunner().invoke(main, ["navier-stokes", "--model", "oseen-dipole", "--model",
                                       EXTENSION, "--R", "0.1:100:9:log", "--out",
                                       str(tmp_path), "--format", "csv"])
    assert result.exit_code == 0, result.output
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["navier-stokes-delta3.5.png", "navier-stokes-delta3.png",
                     "navier-stokes.case.toml", "navier-stokes.csv", "navier-stokes.md"]
    written = pd.read_csv(tmp_path / "navier-stokes.csv")
    assert set(written["method"]) == {"data", "reversal", "curve"}
    assert "reversal R, model" in (tmp_path / "navier-stokes.md").read_text()
    assert "rms_low_R" in result.output.splitlines()[0]  # stdout: the summary


@pytest.mark.parametrize("section, reason", [
    ('[swimmer]\nxi = 0.5\n', "shipped Navier-Stokes data"),
    ('[solver]\nmethod = "exact"\n', "small-amplitude v2"),
    ('[navier_stokes]\nR = [0, 1]\n', "must be > 0"),
])
def test_navier_stokes_case_refuses(section, reason, tmp_path):
    case = tmp_path / "case.toml"
    case.write_text(f'command = "navier-stokes"\n{section}')
    result = CliRunner().invoke(main, ["navier-stokes", str(case)])
    assert result.exit_code == 2 and reason in result.output, result.output
    assert CliRunner().invoke(main, ["navier-stokes", "--method", "exact"]).exit_code == 2


def test_sweep_find_reversal_and_its_refusals(tmp_path):
    runner = CliRunner()
    found = runner.invoke(main, ["sweep", "--over", "eps", "--xi", "0.5", "--delta", "3.5",
                                 "--eps", "0.01,1", "--model", "oseen-dipole", "--model",
                                 EXTENSION, "--method", "exact", "--find", "reversal",
                                 "--format", "csv", "-q", "--no-figure", "--out",
                                 str(tmp_path)])
    assert found.exit_code == 0, found.output
    rows = pd.read_csv(tmp_path / "sweep-eps.csv", keep_default_na=False)
    assert list(rows["R_rev"][:2]) == ["", ""] and rows["note"][0].startswith("no reversal")
    assert rows["R_rev"][2:].astype(float).between(77, 79).all()
    over_R = runner.invoke(main, ["sweep-R", "--xi", "0.5", "--delta", "3.5", "--eps", "1",
                                  "--find", "reversal"])
    assert over_R.exit_code == 2 and "--find does not apply" in over_R.output
    quantity = tmp_path / "q.toml"
    quantity.write_text('command = "sweep-R"\n[swimmer]\nxi = 0.5\ndelta = 3.5\neps = [1, 2]\n'
                        '[sweep]\nover = "eps"\n[figure]\nquantity = "R_rev"\n')
    refused = runner.invoke(main, ["sweep", str(quantity)])
    assert refused.exit_code == 2 and "allowed: R_x, V_x" in refused.output


def test_reproduce_only_navier_stokes_and_the_report_section(tmp_path):
    result = CliRunner().invoke(main, ["reproduce", "--only", "navier-stokes", "--out",
                                       str(tmp_path), "--check", "--quiet"])
    assert result.exit_code == 0, result.output
    assert result.output.startswith("58 published numbers")  # the count is the paper's
    for name in ("navier-stokes.csv", "navier-stokes-delta3.png", "navier-stokes-delta3.5.png"):
        assert (tmp_path / name).stat().st_size > 0
    report = (tmp_path / "reproduction.md").read_text()
    published, measured = report.split("## Measured, not published")
    assert EXTENSION not in published and "oseen-dipole-streaming | 0.205" in measured
    assert len(pd.read_csv(tmp_path / "reproduction.csv")) == 58


def test_api_navier_stokes_table():
    frame = ts.navier_stokes(model=EXTENSION, R=[1.0, 10.0])
    assert set(frame["model"]) == {NAVIER_STOKES, EXTENSION}


# ----------------------------------------------------------------------------- figures
def test_symlog_threshold():
    assert symlog_threshold([np.array([3e-3, -1.5e-2]), np.array([np.nan])]) == 1e-4
    assert symlog_threshold([np.array([0.0])]) == 1.0 and symlog_threshold([]) == 1.0
    # a curve that stays positive down to 3e-5 keeps out of the linear range (no kink) ...
    curve = np.geomspace(3e-5, 1e-2, 100)
    assert symlog_threshold([curve]) == 1e-5 < curve.min()
    # ... and one crossing zero passes through it only near the crossing
    crossing = np.concatenate([curve, [1e-9], -curve])
    assert symlog_threshold([crossing]) == 1e-5
