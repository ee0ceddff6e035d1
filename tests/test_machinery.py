"""Issue 20, items 7-11: what the machinery reports, its exit codes, and its outputs.

* a signal after the commit says the outputs were written, with the signal's exit code;
* stdout formats degrade cell by cell (``null`` / empty for a non-finite number);
* input the user can correct is exit 2 in one line (style sheets matplotlib cannot draw,
  names too long for the file system, a FIFO as case file, overflowing parameters); a
  directory held by another run is exit 1 (the run could not complete);
* a repeated flag, ``--jobs`` beside a remote scheduler, a 201-byte ``--name`` are refused
  before anything is computed; API messages speak of arguments, not flags;
* the column set follows the request, never the data; ``-0`` is ``0``; whole numbers stay
  whole; the case file's list names every file of its run.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

import twosphere_cli as ts
from tests.conftest import default_signals, default_signals_in_child, invoke, wait_for_guard
from twosphere_cli import output, reproduce
from twosphere_cli.output import format_rows

ROOT = pathlib.Path(__file__).resolve().parents[1]
SWIMMER = ["--xi", "0.5", "--delta", "3.5", "--eps", "2"]
SIGNALS = [signal.SIGINT, signal.SIGTERM, signal.SIGHUP]


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def one_line(result, code=2) -> str:
    assert result.exit_code == code, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert "Traceback" not in result.output and len(lines) == 1, result.output
    return lines[0]


# ----------------------------------------------------------------------------- 7. signals


@pytest.mark.parametrize("signum", SIGNALS, ids=[s.name for s in SIGNALS])
def test_a_signal_after_the_commit_says_the_outputs_were_written(monkeypatch, in_tmp, signum):
    real = output.format_rows

    def format_then_signal(*args, **kwargs):  # the files are committed by now
        os.kill(os.getpid(), signum)
        return real(*args, **kwargs)

    monkeypatch.setattr(output, "format_rows", format_then_signal)
    with default_signals():
        result = invoke("sweep-R", *SWIMMER, "--R", "0.5:2:3", "--out", "out", "--name", "run")
    assert result.exit_code == 128 + signum, result.output
    assert (f"interrupted by {signum.name}; the outputs were written: out/run.csv"
            in result.output)
    assert "earlier outputs are unchanged" not in result.output
    assert sorted(p.name for p in (in_tmp / "out").iterdir()) == [
        "run.case.toml", "run.csv", "run.png"]


def test_reproduce_check_interrupted_after_the_report_says_so(monkeypatch, in_tmp):
    real = reproduce.reproduce

    def one_case_then_sigint(out_dir, **kwargs):
        outcome = real(out_dir, **{**kwargs, "only": "fig01"})
        os.kill(os.getpid(), signal.SIGINT)  # after "done", the report written
        return outcome

    monkeypatch.setattr(reproduce, "reproduce", one_case_then_sigint)
    with default_signals():
        result = invoke("reproduce", "--check", "--out", "rep")
    assert result.exit_code == 130, result.output
    assert "interrupted by SIGINT; every output and the report were written into rep" in (
        result.output)
    assert (in_tmp / "rep" / "reproduction.md").exists()


@pytest.mark.slow
def test_an_inherited_ignored_sigint_stays_ignored_and_sigterm_still_stops(in_tmp):
    """A background job of a non-interactive shell starts with SIGINT ignored: the run keeps
    it so (the parent asked for it) and still stops cleanly on SIGTERM."""
    def ignore_sigint():
        default_signals_in_child()
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("TWOSPHERE_DEBUG", None)
    process = subprocess.Popen(
        [sys.executable, "-m", "twosphere_cli", "sweep-R", *SWIMMER, "--R",
         "0.01:100:30000:log", "--method", "exact", "--out", "out", "--name", "run"],
        cwd=in_tmp, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        preexec_fn=ignore_sigint)
    wait_for_guard(process)
    process.send_signal(signal.SIGINT)
    time.sleep(0.5)
    assert process.poll() is None, "an ignored SIGINT stopped the run"
    process.send_signal(signal.SIGTERM)
    stderr = process.communicate(timeout=60)[1]
    assert process.returncode == 143, stderr
    assert "interrupted by SIGTERM; earlier outputs are unchanged" in stderr
    assert not (in_tmp / "out").exists() or list((in_tmp / "out").iterdir()) == []


# ----------------------------------------------------------------------------- 8. stdout


TABLE = pd.DataFrame({"R": [1.0, 1e308], "C": [2.5, np.inf], "V": [-0.0, np.nan],
                      "harmonics": [3.0, np.nan], "status": [0, 32],
                      "note": ["", "double precision overflowed"]})


def test_json_and_ndjson_degrade_cell_by_cell():
    rows = json.loads(format_rows(TABLE, "json"))
    assert rows[1] == {"R": 1e308, "C": None, "V": None, "harmonics": None, "status": "NO_MAXIMUM",
                       "note": "double precision overflowed"}
    assert rows[0]["C"] == 2.5 and rows[0]["harmonics"] == 3 and isinstance(
        rows[0]["harmonics"], int)
    assert str(rows[0]["V"]) == "0.0"  # not -0.0
    lines = [json.loads(line) for line in format_rows(TABLE, "ndjson").splitlines()]
    assert lines == rows


def test_the_table_and_csv_show_every_row():
    text = format_rows(TABLE, "table")
    assert len(text.splitlines()) == 3 and "-0" not in text.split()
    csv = format_rows(TABLE, "csv").splitlines()
    assert csv[1].split(",")[:4] == ["1", "2.5", "0", "3"]  # -0 is 0, 3 not 3.0


def test_a_non_finite_cell_does_not_fail_the_run_after_the_commit(monkeypatch, in_tmp):
    from twosphere_cli import runs

    real = runs.run

    def with_an_overflow(case, **kwargs):
        result = real(case, **kwargs)
        result.table.loc[1, "C"] = np.inf
        result.table.loc[1, "note"] = "double precision overflowed"
        return result

    monkeypatch.setattr(runs, "run", with_an_overflow)
    for fmt in ("json", "ndjson", "table", "csv"):
        result = invoke("velocity", *SWIMMER, "--R", "1,2,3", "--format", fmt, "--out", "o", "-q")
        assert result.exit_code == 0, result.output
        assert result.stdout.count("oseen-dipole") == 3
    assert len(pd.read_csv(in_tmp / "o" / "velocity.csv")) == 3


# ----------------------------------------------------------------------------- 9. exit codes


STYLES = {
    "savefig.dpi": "savefig.dpi: 100000",
    "figsize": "figure.figsize: 1000, 1000",
    "usetex": "text.usetex: True",
    "prop_cycle": "axes.prop_cycle: cycler('color', [])",
    "figure.dpi": "figure.dpi: 0",
    "pad_inches": "savefig.bbox: tight\nsavefig.pad_inches: -100",
}


@pytest.mark.parametrize("setting", STYLES.values(), ids=STYLES.keys())
def test_a_style_matplotlib_cannot_draw_is_bad_input_before_any_file(in_tmp, setting):
    if "usetex" in setting and shutil.which("latex"):
        pytest.skip("LaTeX is installed: text.usetex draws")
    (in_tmp / "bad.mplstyle").write_text(setting + "\n")
    line = one_line(invoke("sweep-R", *SWIMMER, "--R", "0.5:2:3", "--style", "bad.mplstyle",
                           "--out", "new/out"))
    assert "--style" in line and "bad.mplstyle" in line
    assert not (in_tmp / "new").exists()


def test_a_style_path_that_is_no_style_never_echoes_its_content(in_tmp):
    (in_tmp / "secret").write_text("admin:hunter2-token:19000:0:::\nPASSWORD=swordfish\n")
    (in_tmp / "case.toml").write_text('[figure]\nstyle = "secret"\n')
    line = one_line(invoke("sweep-R", "case.toml", *SWIMMER, "--R", "0.5:2:3", "--out", "o"))
    assert "figure.style" in line and "at line 2" in line
    assert "hunter2" not in line and "swordfish" not in line and "admin" not in line


def test_a_failed_draw_leaves_no_directory_it_made(monkeypatch, in_tmp):
    from twosphere_cli import figures

    def broken(spec, table):
        raise RuntimeError("drawing failed")

    monkeypatch.setattr(figures, "draw", broken)
    result = invoke("sweep-R", *SWIMMER, "--R", "0.5:2:3", "--out", "a/b/c")
    assert result.exit_code == 1, result.output
    assert not (in_tmp / "a").exists()


def test_path_components_too_long_are_bad_input(in_tmp):
    long = "x" * 300
    assert "300 bytes" in one_line(invoke("sweep-R", *SWIMMER, "--R", "0.5:2:3", "--out",
                                          f"o/{long}"))
    assert "too long" in one_line(invoke("velocity", f"{long}.toml", *SWIMMER, "--R", "1"))
    assert not (in_tmp / "o").exists()


def test_a_relaxation_parameter_that_overflows_is_bad_input(in_tmp):
    (in_tmp / "r.toml").write_text("[relaxation]\ngamma2 = 1e308\n")
    assert "relaxation.gamma2" in one_line(invoke("relaxation", "r.toml", "--out", "o"))


def test_a_fifo_as_case_file_is_refused_at_once(in_tmp):
    os.mkfifo(in_tmp / "pipe.toml")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    completed = subprocess.run([sys.executable, "-m", "twosphere_cli", "velocity", "pipe.toml"],
                               cwd=in_tmp, env=env, capture_output=True, text=True, timeout=60)
    assert completed.returncode == 2, completed.stderr
    assert "not a regular file" in completed.stderr


def test_a_directory_held_by_another_run_is_not_bad_input(monkeypatch, in_tmp):
    monkeypatch.setattr(output, "LOCK_TIMEOUT", 0.2)
    (in_tmp / "out").mkdir()
    with output._directory_lock(in_tmp / "out"):  # another run is committing
        line = one_line(invoke("sweep-R", *SWIMMER, "--R", "0.5:2:3", "--out", "out"), code=1)
    assert "another run is writing into" in line and "try again later" in line
    assert list((in_tmp / "out").iterdir()) == []


# ----------------------------------------------------------------------------- 10. refusals


def test_a_name_fits_with_the_longest_suffix_or_is_refused_up_front(monkeypatch, in_tmp):
    name = "n" * output.MAX_NAME_BYTES
    args = ["optimize", "--delta", "2:20:5", "--small-amplitude", "--fig-format",
            "png,svg", "--out", "o", "-q"]
    result = invoke(*args, "--name", name)
    assert result.exit_code == 0, result.output
    written = sorted(p.name for p in (in_tmp / "o").iterdir())
    assert f"{name}-V_2xx_per_eps2.svg" in written and len(written) == 6

    from twosphere_cli import runs

    def never(*args, **kwargs):
        raise AssertionError("computed before the name was refused")

    monkeypatch.setattr(runs, "run", never)
    assert "201 bytes" in one_line(invoke(*args, "--name", name + "x"))


@pytest.mark.parametrize("args", [["--xi", "0.6"], ["--xi=0.6"]], ids=["space", "equals"])
def test_a_repeated_flag_is_refused(args):
    line = one_line(invoke("velocity", *SWIMMER, "--R", "1", *args))
    assert "--xi is given twice" in line


def test_a_repeated_switch_is_refused_and_a_value_like_a_flag_is_a_value(in_tmp):
    line = one_line(invoke("sweep-R", *SWIMMER, "--R", "1:2:3", "--figure", "--no-figure"))
    assert "--figure/--no-figure is given twice" in line
    result = invoke("velocity", *SWIMMER, "--R", "1", "--out", "o", "--name", "--xi", "-q")
    assert result.exit_code == 0, result.output  # the name "--xi", not a second --xi


def test_jobs_beside_a_remote_scheduler_is_refused():
    line = one_line(invoke("velocity", *SWIMMER, "--R", "1", "--jobs", "2", "--scheduler",
                           "tcp://localhost:1"))
    assert "--jobs 2 does not apply with --scheduler" in line


def test_api_errors_name_arguments_and_are_value_errors():
    with pytest.raises(ValueError) as caught:
        ts.optimize(delta=2)
    assert "--" not in str(caught.value) and "delta must be > 2" in str(caught.value)
    for bad in ({"xi": "0.5"}, {"xi": True}):
        with pytest.raises(ValueError, match="xi"):
            ts.sweep(**bad, delta=3.5, eps=2, R=1)
    with pytest.raises(ValueError) as caught:
        ts.sweep(xi=0.5, delta=3.5, eps=2, R=1, method="exact", harmonics=3)
    assert "--" not in str(caught.value) and "harmonics" in str(caught.value)


# ----------------------------------------------------------------------------- 11. columns


def test_the_column_set_follows_the_request_not_the_data():
    columns = {tuple(pd.DataFrame(json.loads(invoke(
        "velocity", *SWIMMER, "--R", R, "--method", "exact", "--method", "first-harmonic",
        "--format", "json").stdout)).columns) for R in ("0", "1", "1e-320", "0,1")}
    assert len(columns) == 1, columns


def test_whole_numbers_are_whole_in_every_json():
    for methods in (["harmonics"], ["harmonics", "first-harmonic"]):
        args = [x for m in methods for x in ("--method", m)]
        rows = json.loads(invoke("velocity", *SWIMMER, "--R", "1", *args, "--harmonics", "3",
                                 "--format", "json").stdout)
        assert [type(r["harmonics"]) for r in rows] == [int] * len(rows)


def test_the_case_file_lists_every_file_of_its_run(in_tmp):
    assert invoke("sweep-R", *SWIMMER, "--R", "0.5:2:3", "--out", "o", "-q").exit_code == 0
    first = (in_tmp / "o" / "sweep-R.case.toml").read_text().splitlines()[0]
    listed = json.loads(first[len(output.MANIFEST_PREFIX):])
    assert sorted(listed) == sorted(p.name for p in (in_tmp / "o").iterdir())


UNITS = {"a": 1, "b": 0.5, "d": 3.5, "f": 2, "eta": 1, "rho_a": 1, "rho_b": 1, "omega": 1}


def test_rho_0_is_no_fluid_inertia_and_is_computed():
    """rho = 0: R = 0, the spheres keep their inertia (R_a = a^2 omega rho_a/eta).  The
    value is the limit rho -> 0 (an independent route: continuity), and what the API gives."""
    def exact(rho):
        args = [x for k, v in {**UNITS, "rho": rho}.items()
                for x in (f"--{k.replace('_', '-')}", v)]
        rows = json.loads(invoke("velocity", *args, "--method", "exact", "--format",
                                 "json").stdout)
        return rows[0]

    row = exact(0)
    assert row["R"] == 0 and row["R_a"] == 1 and row["sigma_a"] is None
    assert "no fluid inertia" in row["note"] and row["status"] == "OK"
    assert row["V"] == pytest.approx(exact(1e-9)["V"], rel=1e-7)
    assert row["mean_speed"] == pytest.approx(
        ts.mean_swimming_speed(**UNITS, rho=0, method="exact"), rel=1e-12)
    assert row["V"] > 0  # the spheres' inertia alone makes it swim


def test_rho_0_is_refused_where_it_cannot_be_computed():
    def flags(**changed):
        return [x for k, v in {**UNITS, "rho": 0, **changed}.items()
                for x in (f"--{k.replace('_', '-')}", v)]

    assert "must be single numbers" in one_line(invoke("velocity", *flags(omega="1,2")))
    assert "taken by velocity only" in one_line(invoke("expand", *flags(f="0:1:3")))
