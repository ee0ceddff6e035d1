"""Issue 11: one case resolver and one runner under a thin CLI.

* every sweep shape has the rows it should (lists and ranges combine as outer products, and
  ``--over sigma`` ties sigma_b to sigma_a instead of multiplying);
* every flag or key that the command or its mode does not use is refused, naming it and
  saying why; the resolved case written beside the outputs is what ran;
* the runner works without click, and ``twosphere reproduce`` without the CLI module;
* exit codes by cause: 2 for what the user can fix, 1 for a failed computation, 130 for an
  interrupt (and ``reproduce`` then writes no report).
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
import tomli_w

from tests.conftest import invoke, refused
from twosphere_cli import cases, runs

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def rows(*args) -> list[dict]:
    result = invoke(*args, "--format", "json", "-q")
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


# ----------------------------------------------------------------------------- row counts
SWIMMER = ["--xi", 0.5, "--delta", 3.5]


@pytest.mark.parametrize("args,count,distinct", [
    # velocity: the outer product of every list, times models and methods
    (["velocity", "--xi", "0.4,0.5", "--delta", 3.5, "--eps", "0.5:1.5:3", "--R", "1,3",
      "--model", "oseen", "--model", "oseen-dipole", "--method", "first-harmonic",
      "--method", "exact"], 2 * 3 * 2 * 2 * 2, ("xi", "eps", "R", "model", "method")),
    (["velocity", *SWIMMER, "--eps", 1, "--R", 1, "--sigma-a", "0.5,1", "--sigma-b", "1,2,3"],
     6, ("sigma_a", "sigma_b")),
    # sweep over R: R times the other lists, per method; the laws once per point
    (["sweep-R", *SWIMMER, "--eps", "1,2", "--R", "0.1:10:5:log", "--method", "exact",
      "--method", "first-harmonic", "--curve", "exact", "--curve", "first-harmonic",
      "--curve", "asymptotic", "--curve", "hubert", "--no-figure"], 5 * 2 * 4,
     ("eps", "R", "method")),
    # sweep over a group: one row per value (and per other list), model and method
    (["sweep", "--over", "eps", *SWIMMER, "--eps", "0.25:1.75:4", "--model", "oseen-dipole",
      "--model", "oseen-star", "--no-figure"], 4 * 2, ("eps", "model")),
    (["sweep", "--over", "xi", "--xi", "0.3,0.5,0.7", "--delta", 3.5, "--eps", 1,
      "--method", "first-harmonic", "--method", "exact", "--no-figure"], 3 * 2, ("xi", "method")),
    (["sweep", "--over", "delta", "--xi", 0.5, "--delta", "3:5:3", "--eps", "0.5,1",
      "--no-figure"], 3 * 2, ("delta", "eps")),
    (["sweep", "--over", "sigma", *SWIMMER, "--eps", 1, "--sigma-a", "0.5,1,2",
      "--no-figure"], 3, ("sigma_a",)),
    (["sweep", "--over", "sigma_a", *SWIMMER, "--eps", 1, "--sigma-a", "0.5,1,2",
      "--sigma-b", "1,2", "--no-figure"], 3 * 2, ("sigma_a", "sigma_b")),
    # optimize: one row per delta, model and method
    (["optimize", "--delta", "3:4.5:4", "--model", "oseen-dipole", "--model", "oseen-star",
      "--no-figure"], 4 * 2, ("delta", "model")),
    (["optimize", "--delta", "3,4,5", "--small-amplitude", "--no-figure"], 3, ("delta",)),
    # power: the (R_a, S_a) grid or pairs, per method
    (["power", "--R-a", "0.1,1,10", "--S-a", "1,2", "--no-figure"], 3 * 2 * 2,
     ("R_a", "S_a", "method")),
    (["power", "--R-a", "0.1,1,10", "--S-a", "1,1,2", "--pairs", "--method", "exact"], 3,
     ("R_a",)),
    # expand: one row per eps
    (["expand", *SWIMMER, "--R", 2, "--eps", "0:1.5:7", "--no-figure"], 7, ("eps",)),
], ids=["velocity", "velocity-sigma", "sweep-R", "over-eps", "over-xi", "over-delta",
        "over-sigma", "over-sigma_a", "optimize", "optimize-small", "power-grid", "power-pairs",
        "expand"])
def test_rows_of_every_sweep_shape(args, count, distinct):
    printed = rows(*args, "--out", "o")
    (written,) = pathlib.Path("o").glob("*.csv")  # one table, named by what ran
    table = pd.read_csv(written)
    assert len(table) == count
    if args[0] != "expand":  # expand prints v2, v4; its table is the CSV
        assert len(printed) == count
    # no point twice: the varying columns identify each row
    assert not table.duplicated(list(distinct)).any()


def test_over_sigma_ties_the_densities():
    table = pd.DataFrame(rows("sweep", "--over", "sigma", *SWIMMER, "--eps", 1,
                              "--sigma-a", "0.5,1,2", "--no-figure", "--out", "o"))
    assert list(table["sigma_a"]) == [0.5, 1, 2] and list(table["sigma_b"]) == [0.5, 1, 2]
    written = cases.load_case("o/sweep-sigma.case.toml")
    assert "sigma_b" not in written["swimmer"]  # what ran: sigma_b follows sigma_a


# ----------------------------------------------------------------------------- refused
TABLE1 = "Table I fixes xi = 0.5"

#: (id, command line, substrings of the one error line)
REFUSED_FLAGS = [
    ("table1-xi", ["power", "--table1", "--xi", 0.7], ["--xi does not apply with --table1",
                                                       TABLE1]),
    ("table1-model", ["power", "--table1", "--model", "oseen-star"], ["--model", TABLE1]),
    ("table1-R_a", ["power", "--table1", "--R-a", 5], ["--R-a", TABLE1]),
    ("table1-method", ["power", "--table1", "--method", "exact"], ["--method", TABLE1]),
    ("table1-fig-format", ["power", "--table1", "--fig-format", "pdf"], ["--fig-format",
                                                                         "no figure"]),
    ("power-R", ["power", "--R", 3], ["--R"]),
    ("power-sigma", ["power", "--sigma-a", 2], ["--sigma-a"]),
    ("expand-two-models", ["expand", *SWIMMER, "--R", 2, "--model", "oseen",
                           "--model", "oseen-star"], ["--model", "one model"]),
    ("expand-method", ["expand", *SWIMMER, "--R", 2, "--method", "exact"], ["--method"]),
    ("expand-list-xi", ["expand", "--xi", "0.5,0.6", "--delta", 3.5, "--R", 2],
     ["--xi must be a single number", "one swimmer"]),
    ("expand-one-eps", ["expand", *SWIMMER, "--R", 2, "--eps", 1], ["--eps", "range or list"]),
    ("over-sigma-sigma-b", ["sweep", "--over", "sigma", *SWIMMER, "--eps", 1,
                            "--sigma-a", "1,2", "--sigma-b", 2], ["--sigma-b", "sigma_b = sigma_a"]),
    ("over-eps-R", ["sweep", "--over", "eps", *SWIMMER, "--eps", "1,2", "--R", 1],
     ["--R does not apply with --over eps", "searched"]),
    ("over-eps-units", ["sweep", "--over", "eps", *SWIMMER, "--eps", "1,2", "--eta", 1],
     ["--eta", "groups"]),
    ("over-eps-curve", ["sweep", "--over", "eps", *SWIMMER, "--eps", "1,2", "--curve", "exact"],
     ["--curve", "V(R)"]),
    ("over-eps-jobs", ["sweep", "--over", "eps", *SWIMMER, "--eps", "1,2", "--jobs", 2],
     ["--jobs does not apply"]),
    ("optimize-jobs", ["optimize", "--delta", 3.5, "--jobs", 2], ["--jobs"]),
    ("optimize-xi", ["optimize", "--delta", 3.5, "--xi", 0.5], ["--xi"]),
    ("small-eps", ["optimize", "--delta", 3.5, "--small-amplitude", "--eps", 1],
     ["--eps does not apply with --small-amplitude", "per eps^2"]),
    ("small-method", ["optimize", "--delta", 3.5, "--small-amplitude", "--method", "exact"],
     ["--method", "its own method"]),
    ("small-sigma-list", ["optimize", "--delta", 3.5, "--sigma-a", "1,2"],
     ["--sigma-a must be a single number"]),
    ("harmonics-without-method", ["velocity", *SWIMMER, "--eps", 1, "--R", 1,
                                  "--harmonics", 12], ["--harmonics", "--method harmonics"]),
    ("curve-without-method", ["sweep-R", *SWIMMER, "--eps", 1, "--method", "first-harmonic",
                              "--curve", "exact"], ["--curve", "--method", "exact"]),
    ("velocity-fig-format", ["velocity", *SWIMMER, "--eps", 1, "--R", 1, "--fig-format",
                             "pdf"], ["--fig-format"]),
    ("sweep-one-R", ["sweep-R", *SWIMMER, "--eps", 1, "--R", 1], ["--R", "range or list"]),
    ("optimize-d-2a-delta", ["optimize", "--delta", 1.8], ["delta = 1.8", "d-2a", "> 2"]),
    ("no-figure-style", ["sweep-R", *SWIMMER, "--eps", 1, "--R", "1,2", "--no-figure",
                         "--style", "talk"], ["--style does not apply with --no-figure"]),
    ("no-figure-fig-format", ["power", "--R-a", "1,2", "--S-a", "1,2", "--no-figure",
                              "--fig-format", "pdf"], ["--fig-format", "--no-figure"]),
    ("exact-delta-alone", ["optimize", "--delta", 3.5, "--method", "exact", "--exact-delta",
                           4], ["--exact-delta", "beside --method first-harmonic", "--delta"]),
    ("empty-list-item", ["velocity", *SWIMMER, "--eps", 1, "--R", "1,,2"], ["--R", "1,,2"]),
]


@pytest.mark.parametrize("args,needles", [r[1:] for r in REFUSED_FLAGS],
                         ids=[r[0] for r in REFUSED_FLAGS])
def test_refused_flag(in_tmp, args, needles):
    refused(invoke(*args, "--out", "o"), *needles)
    assert not (in_tmp / "o").exists()


#: (id, command, case document, substrings of the error line)
REFUSED_KEYS = [
    ("velocity-expand-section", "velocity",
     {"swimmer": {"xi": 0.5, "delta": 3.5, "eps": 1.0}, "fluid": {"R": 1.0},
      "expand": {"eps": [0.5, 1.0]}}, ["'expand'", "swimmer.eps"]),
    ("velocity-figure-quantity", "velocity",
     {"swimmer": {"xi": 0.5, "delta": 3.5, "eps": 1.0}, "fluid": {"R": 1.0},
      "figure": {"quantity": "R_x"}}, ["figure.quantity", "no figure"]),
    ("sweep-R-figure-quantity", "sweep-R",
     {"swimmer": {"xi": 0.5, "delta": 3.5, "eps": 1.0}, "figure": {"quantity": "R_x"}},
     ["figure.quantity", "V(R)"]),
    ("expand-figure-quantity", "expand",
     {"swimmer": {"xi": 0.5, "delta": 3.5}, "fluid": {"R": 2.0}, "figure": {"quantity": "V"}},
     ["figure.quantity"]),
    ("relaxation-figure-quantity", "relaxation", {"figure": {"quantity": "V"}},
     ["figure.quantity"]),
    ("table1-figure-quantity", "power", {"power": {"table1": True}, "figure": {"quantity": "L"}},
     ["figure.quantity", "no figure"]),
    ("table1-swimmer", "power", {"power": {"table1": True}, "swimmer": {"xi": 0.7}},
     ["swimmer.xi", TABLE1]),
    ("power-fluid-R", "power", {"fluid": {"R": 3.0}}, ["fluid.R", "R_a S_a"]),
    ("expand-solver-method", "expand",
     {"swimmer": {"xi": 0.5, "delta": 3.5}, "fluid": {"R": 2.0}, "solver": {"method": "exact"}},
     ["solver.method", "exact V"]),
    ("optimize-xi-key", "optimize-xi", {"swimmer": {"delta": 3.5, "xi": 0.5}},
     ["swimmer.xi", "chooses xi"]),
    ("optimize-fluid", "optimize-xi", {"swimmer": {"delta": 3.5}, "fluid": {"R": 3.0}},
     ["fluid.R", "chooses R"]),
    ("relaxation-swimmer", "relaxation", {"swimmer": {"xi": 0.5}}, ["swimmer.xi"]),
    ("power-quantity-choice", "power", {"figure": {"quantity": "R_x"}},
     ["figure.quantity", "D_hat, V, L"]),
    ("harmonics-key", "velocity",
     {"swimmer": {"xi": 0.5, "delta": 3.5, "eps": 1.0}, "fluid": {"R": 1.0},
      "solver": {"method": "exact", "harmonics": 4}}, ["solver.harmonics", "harmonics"]),
]


@pytest.mark.parametrize("command,document,needles", [r[1:] for r in REFUSED_KEYS],
                         ids=[r[0] for r in REFUSED_KEYS])
def test_refused_key(in_tmp, command, document, needles):
    (in_tmp / "case.toml").write_text(tomli_w.dumps(document))
    message = refused(invoke(command, "case.toml", "--out", "o"), *needles)
    assert "case.toml" in message  # a key of the file is named with the file
    assert not (in_tmp / "o").exists()


# ----------------------------------------------------------------------------- bad input
def test_input_that_used_to_fail_as_a_computation(in_tmp):
    """Bad input that ended as exit 1 (a traceback-free 'computation failed') is exit 2."""
    base = ["velocity", *SWIMMER, "--eps", 1, "--R", 1]
    refused(invoke(*base, "--method", "harmonics", "--harmonics", 5000), "--harmonics")
    refused(invoke(*base, "--name", "x" * 300, "--out", "o"), "--name", "at most 200")
    refused(invoke(*base, "--name", "a\x00b", "--out", "o"), "--name", "control character")
    (in_tmp / "deep.toml").write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    refused(invoke("velocity", "deep.toml"), "deep.toml", "nested too deeply")
    (in_tmp / "binary.toml").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    refused(invoke("velocity", "binary.toml"), "binary.toml", "not UTF-8")
    (in_tmp / "nul.toml").write_bytes(b"[swimmer]\nxi = 0.5\x00\n")
    refused(invoke("velocity", "nul.toml"), "nul.toml", "NUL")
    (in_tmp / "big.toml").write_text("# " + "x" * (cases.MAX_CASE_BYTES + 10) + "\n")
    refused(invoke("velocity", "big.toml"), "big.toml", "larger than")


def test_overlap_message_has_the_digits_that_differ():
    message = refused(invoke("velocity", "--a", 1, "--b", 1, "--d", 6, "--f", 4.0000001,
                             "--eta", 1, "--rho", 1, "--rho-a", 1, "--rho-b", 1, "--omega", 1),
                      "overlap")
    assert "f = 4.0000001 > d - a - b = 4" in message


def test_numerical_failure_is_exit_1_not_bad_input(in_tmp, monkeypatch):
    from twosphere_cli.studies import sweeps

    def singular(*args, **kwargs):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(sweeps, "velocity_table", singular)
    monkeypatch.delenv("TWOSPHERE_DEBUG", raising=False)
    result = invoke("velocity", *SWIMMER, "--eps", 1, "--R", 1)
    assert result.exit_code == 1, result.output
    assert "computation failed: LinAlgError: Singular matrix" in result.output

    def value_error(*args, **kwargs):  # a ValueError deep in numpy is not the user's fault
        raise ValueError("array must not contain infs or NaNs")

    monkeypatch.setattr(sweeps, "velocity_table", value_error)
    assert invoke("velocity", *SWIMMER, "--eps", 1, "--R", 1).exit_code == 1


def test_no_numpy_warnings_on_stderr():
    """Overflow in extreme points is said in the notes, not as raw RuntimeWarning lines."""
    result = invoke("velocity", "--xi", 0.5, "--delta", "3.5,1e200", "--eps", 1, "--R", 1,
                    "--method", "exact")
    assert "RuntimeWarning" not in result.output


# ----------------------------------------------------------------------------- the runner
RUNNABLE = [
    ("velocity", {"swimmer": {"xi": 0.5, "delta": 3.5, "eps": [1.0, 2.0]},
                  "fluid": {"R": 3.117}, "solver": {"method": ["first-harmonic", "exact"]}}),
    ("sweep-R", {"swimmer": {"xi": 0.5, "delta": 3.5, "eps": 2.0},
                 "fluid": {"R": {"start": 0.1, "stop": 10.0, "num": 4, "spacing": "log"}},
                 "sweep": {"curves": ["exact", "asymptotic"]}}),
    ("sweep-R", {"swimmer": {"xi": 0.5, "delta": 3.5, "eps": [0.5, 1.0]},
                 "sweep": {"over": "eps"}}),
    ("optimize-xi", {"swimmer": {"delta": [3.0, 3.5]}}),
    ("optimize-xi", {"swimmer": {"delta": [3.0, 3.5]}, "optimize": {"small_amplitude": True}}),
    ("expand", {"swimmer": {"xi": 0.5, "delta": 3.5, "eps": [0.0, 1.0, 2.0]},
                "fluid": {"R": 2.0}}),
    ("power", {"power": {"R_a": [0.1, 1.0], "S_a": [1.0, 2.0]}}),
    ("power", {"power": {"table1": True}}),
    ("relaxation", {}),
]


@pytest.mark.parametrize("command,flags", RUNNABLE,
                         ids=[f"{c}-{i}" for i, (c, _) in enumerate(RUNNABLE)])
def test_runner_without_click(command, flags, tmp_path):
    """resolve -> run is the whole computation; the written document resolves to itself."""
    case = cases.resolve(command, None, flags, version="test")
    result = runs.run(case)
    assert isinstance(result.table, pd.DataFrame) and len(result.table) > 0
    assert "note" in result.table
    for spec in result.figures:  # every figure draws from columns of the table
        columns = {getattr(spec, axis, None) for axis in ("x", "y", "z")} - {None}
        columns |= {c.y for c in getattr(spec, "curves", []) if c.y}
        assert columns <= set(result.table.columns), (columns, list(result.table.columns))
    path = tmp_path / "again.toml"
    path.write_text(cases.dump_case(case.document))
    again = cases.resolve(command, path, version="test")
    assert again.document == case.document
    pd.testing.assert_frame_equal(runs.run(again).table, result.table)


def test_runner_cache_reuses_a_study():
    calls = []
    from twosphere_cli.studies import sweeps

    original = sweeps.optimum_table

    def counted(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)

    cache: dict = {}
    try:
        sweeps.optimum_table = counted
        for quantity in ("xi_x", "R_xx", "V_xx"):  # Figs. 8-10: one study, three figures
            case = cases.resolve("optimize-xi", None, {"swimmer": {"delta": [3.0, 3.5]},
                                                       "figure": {"quantity": quantity}})
            result = runs.run(case, cache=cache)
            assert [spec.y for spec in result.figures] == [quantity]
    finally:
        sweeps.optimum_table = original
    assert len(calls) == 1


# ----------------------------------------------------------------------------- reproduce
def test_reproduce_does_not_import_the_cli():
    code = "import sys, twosphere_cli.reproduce; print('twosphere_cli.cli' in sys.modules)"
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert completed.stdout.strip() == "False", completed.stderr


def test_cli_is_thin():
    lines = (ROOT / "twosphere_cli" / "cli.py").read_text().count("\n")
    assert lines <= 400, lines


def test_interrupted_reproduce_exits_130_and_writes_no_report(in_tmp, monkeypatch):
    original = runs.run
    done = []

    def interrupted(case, **kwargs):
        if len(done) == 2:  # Ctrl-C while the third case computes
            raise KeyboardInterrupt
        done.append(case.output.name)
        return original(case, **kwargs)

    monkeypatch.setattr(runs, "run", interrupted)
    result = invoke("reproduce", "--only", "fig01,fig03,fig05,table1", "--out", "o", "--check")
    assert result.exit_code == 130, result.output
    assert "interrupted" in result.output and "no report" in result.output
    written = sorted(p.name for p in (in_tmp / "o").iterdir())
    assert written == ["fig01.case.toml", "fig01.csv", "fig01.png",
                       "fig03.case.toml", "fig03.csv", "fig03.png"]
    assert not (in_tmp / "o" / "reproduction.md").exists()


def test_v_of_R_of_several_swimmers_is_drawn_one_colour_each(in_tmp):
    result = invoke("sweep-R", *SWIMMER, "--eps", "1,2", "--R", "0.1:10:5:log",
                    "--method", "exact", "--out", "o")
    assert result.exit_code == 0, result.output
    assert (in_tmp / "o" / "sweep-R.png").exists()
    case = cases.resolve("sweep-R", None, {"swimmer": {"xi": 0.5, "delta": 3.5,
                                                       "eps": [1.0, 2.0]},
                                           "fluid": {"R": [0.1, 1.0]},
                                           "solver": {"method": ["exact"]}})
    spec, = runs.run(case).figures
    assert [c.where["eps"] for c in spec.curves] == [1.0, 2.0]
    assert len({c.color for c in spec.curves}) == 2 and "varepsilon = 2" in spec.curves[1].label
    many = invoke("sweep-R", *SWIMMER, "--eps", "0.1:1.9:9", "--R", "0.1:10:3:log",
                  "--out", "p")
    assert many.exit_code == 0 and not (in_tmp / "p" / "sweep-R.png").exists()
    assert "no figure: V(R) of 9 swimmers (at most 8 are drawn)" in many.stderr
    single = invoke("optimize", "--delta", 3.5, "--out", "q")
    assert "no figure: one value of delta" in single.stderr
    pairs = invoke("power", "--R-a", "0.1,1", "--S-a", "1,2", "--pairs", "--out", "q")
    assert "no figure: pairs of (R_a, S_a)" in pairs.stderr
    quiet = invoke("optimize", "--delta", 3.5, "--out", "q", "--no-figure")
    assert "no figure" not in quiet.stderr
    assert (in_tmp / "p" / "sweep-R.csv").exists()
