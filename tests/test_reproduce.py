"""Issue 6: every figure and Table I from the case files, and the published-values report."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from tests.conftest import REPO
from twosphere_cli.cli import main
from twosphere_cli.published import published_values, rounds_to_printed, table1
from twosphere_cli.studies.reproduction import NOTES
from twosphere_cli.solvers import ExactPeriodic, HarmonicBalance, parse_status

COMMITTED = REPO / "outputs"
CASES = sorted(p.stem for p in (REPO / "cases").glob("*.toml"))


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    result = CliRunner().invoke(main, ["reproduce", "--out", str(out), "--check", "--quiet"])
    assert result.exit_code == 0, result.output
    return out


#: The cases beside the paper's (issue 16: the Navier-Stokes anchor and the extension model).
EXTENSION_CASES = ["extension-fig05", "extension-reversal", "navier-stokes",
                   "navier-stokes-optimum", "navier-stokes-solve"]
#: Cases that write a table and no figure.
TABLE_CASES = ("table1", "navier-stokes-optimum")


def test_every_figure_and_table1_has_a_case():
    paper = [f"fig{n:02d}" for n in range(1, 14)] + ["table1"]
    assert CASES == sorted(paper + EXTENSION_CASES)


def test_reproduce_writes_every_figure_with_its_data(reproduced):
    for name in CASES:
        assert (reproduced / f"{name}.csv").stat().st_size > 0
        assert (reproduced / f"{name}.case.toml").exists()
        if name not in TABLE_CASES:  # navier-stokes draws one figure per series
            figures = [reproduced / f"{name}.png"] if name != "navier-stokes" else [
                reproduced / f"{name}-delta{delta}.png" for delta in ("3", "3.5")]
            assert all(figure.stat().st_size > 10_000 for figure in figures), name
    assert (reproduced / "table1.md").read_text().count("\n|") >= 13


def test_report_lists_every_published_value(reproduced):
    report = pd.read_csv(reproduced / "reproduction.csv", keep_default_na=False)
    entries, rows = published_values(), table1().rows
    assert len(entries) == 34
    assert len(report) == 34 + 2 * len(rows) == 58
    assert set(report["status"]) <= {"reproduced", "differs, see note"}
    differs = report["status"] == "differs, see note"
    assert (report["note"][differs] != "").all()
    # every note names entries of the errata, which the report lists
    for note in set(report["note"]) - {""}:
        assert all(key in NOTES for key in note.split(", ")), note
    # Table I: the L^(1) column to all printed digits (docs/errata.md table1)
    L_rows = report[report["id"].str.startswith("table1-L")]
    assert len(L_rows) == 12 and (L_rows["status"] == "reproduced").all()
    text = (reproduced / "reproduction.md").read_text()
    for key in NOTES:
        assert f"**{key}**" in text


#: What each method promises of one value, relative (the tolerance of a column computed
#: directly): ``exact`` and ``harmonics`` their ``rtol``; the closed forms (first harmonic,
#: small-amplitude and asymptotic formulas, the relaxation analogy) double-precision rounding
#: with some cancellation, 100 eps.
VALUE_RTOL = {"exact": ExactPeriodic.rtol, "harmonics": HarmonicBalance.rtol,
              "closed": 100 * np.finfo(float).eps}
#: Optima located by a search: a maximum is flat, so values good to ``e`` relative place it
#: only to ``sqrt(2 e / kappa)`` (``kappa = |f''| x^2 / f``, the relative curvature, about 1
#: for ``V(R)`` in ``log R``); allowing ``kappa`` down to 0.02 gives ``10 sqrt(e)``.  (The
#: searches' own tolerance, ``xtol`` 1e-9 absolute in ``log R`` and ``xi``, 1e-6 in ``xi``
#: for ``exact``'s optimum curves, is below it.)
LOCATIONS = {"xi_x", "R_x", "R_xx", "R_2xx", "xi_asx", "R_peak"}
#: The value at a maximum: its own error ``e`` plus the second-order error of the location,
#: ``kappa/2 (10 sqrt(e))^2 / kappa``-ish = 50 e, so ``100 e`` in all.
AT_OPTIMUM = {"V_x", "V_xx", "V_2xx_per_eps2", "V_asxx_per_eps2", "V_peak"}
#: A root (``R_rev``) is first order: the root search's ``xtol = 1e-10`` in ``log R`` plus
#: the value error ``e`` over a slope of order one in ``log R`` (of the order of ``V_peak``).
ROOTS = {"R_rev"}
ROOT_XTOL = 1e-10


def committed_tolerance(name: str, frame: pd.DataFrame, column: str) -> np.ndarray:
    """Per row, the relative tolerance of ``column`` of the committed ``name`` (above)."""
    if "method" in frame:
        methods = frame["method"].fillna("").map(lambda m: m if m in VALUE_RTOL else "closed")
    else:  # table1, fig02: the exact columns say so in their names
        methods = pd.Series(["exact" if "exact" in column else "closed"] * len(frame))
    value = methods.map(VALUE_RTOL).to_numpy(float)
    if name == "reproduction.csv" and column in ("ours", "deviation"):
        # the published values include optima of the exact V (their rows name no method)
        return np.full(len(frame), 10 * np.sqrt(VALUE_RTOL["exact"]))
    if column == "R" and "method" in frame:  # navier-stokes.csv: R_rev on "reversal" rows
        return np.where(frame["method"] == "reversal", ROOT_XTOL + 10 * value, value)
    if column in LOCATIONS:
        return 10 * np.sqrt(value)
    if column in AT_OPTIMUM:
        return 100 * value
    if column in ROOTS:
        return ROOT_XTOL + 10 * value
    return value


def test_committed_outputs_are_current(reproduced):
    """outputs/ holds the committed result of twosphere reproduce: the CSVs regenerate within
    what each method promises (:func:`committed_tolerance`), so they never go stale and pass
    on any CPU (measured on an AMD EPYC against the committed numbers: optima ``xi_x`` to
    3.4e-8, ``R_xx`` 6.7e-9, exact ``R_x`` 1.3e-7, exact ``V_x`` 2.8e-12, exact values
    4e-12; every other column to 1e-12).  Text and integer columns (status, note) match
    exactly; an error estimate only has to stay within the tolerance of its value."""
    # only what reproduce writes: other runs into outputs/ (twosphere optimize --delta 3.5
    # at the repository root) leave files there that are none of this test's business
    written = sorted(reproduced.glob("*.csv"))
    assert len(written) == len(CASES) + 1  # every case, and reproduction.csv
    for path in written:
        assert (COMMITTED / path.name).exists(), f"{path.name} is not committed"
        old, new = pd.read_csv(COMMITTED / path.name), pd.read_csv(path)
        assert list(old.columns) == list(new.columns), path.name
        for column in old.columns:
            where = f"{path.name}:{column}"
            if column == "status" and path.name != "reproduction.csv":
                # the flags, written as names (integers in files from before the names)
                assert np.array_equal(parse_status(old[column].to_numpy(object)),
                                      parse_status(new[column].to_numpy(object))), where
            elif pd.api.types.is_integer_dtype(old[column]):
                assert old[column].equals(new[column]), where
            elif pd.api.types.is_numeric_dtype(old[column]):
                measured, committed = new[column].to_numpy(float), old[column].to_numpy(float)
                assert np.array_equal(np.isnan(measured), np.isnan(committed)), where
                if column == "error_estimate":
                    bound = old["V"].abs().to_numpy() * committed_tolerance(path.name, old, "V")
                    assert np.all(np.isnan(committed)
                                  | (np.abs(measured - committed) <= bound)), where
                    continue
                rtol = committed_tolerance(path.name, old, column)
                # near a zero of the column (a reversal, eps = 0) its scale is what counts
                scale = np.nanmax(np.abs(committed), initial=0.0)
                # both are printed to 12 significant digits (%.12g): a change far below
                # rtol can still move the last digit by one (at most 1e-11 relative)
                printed = 1e-11 * np.abs(committed)
                ok = np.isnan(committed) | (np.abs(measured - committed)
                                            <= rtol * np.abs(committed) + 1e-3 * rtol * scale
                                            + printed)
                assert ok.all(), (where, measured[~ok], committed[~ok], rtol[~ok])
            else:
                assert old[column].fillna("").equals(new[column].fillna("")), where


def test_rounding_rule():
    assert rounds_to_printed(0.57011, "0.570")
    assert not rounds_to_printed(0.5619, "0.561")
    assert rounds_to_printed(752.05e-6, "752e-6")
    assert rounds_to_printed(3.2704, "3.270") and not rounds_to_printed(3.2696, "3.271")
    assert not rounds_to_printed(566.88e-6, "569e-6")
    assert rounds_to_printed(69.58e-5, "70e-5")


@pytest.mark.parametrize("entry, factor", [
    ("sec7-case1-Rx1", 1.01),  # no errata entry
    ("sec7-opt-od-rho1-R", 1.10),  # errata rxx-3.5 documents up to 0.8 %: 10 % is beyond
])
def test_check_fails_on_an_unexplained_difference(tmp_path, monkeypatch, entry, factor):
    """--check is a gate: a published value that differs without a note, or by more than
    the deviation its note documents, exits 1."""
    from twosphere_cli.studies import reproduction as report

    original = report._compute
    monkeypatch.setattr(report, "_compute", lambda value, cache=None: original(value, cache) * (
        factor if value.id == entry else 1))
    result = CliRunner().invoke(main, ["reproduce", "--only", "fig01", "--out", str(tmp_path),
                                       "--check", "--quiet"])
    assert result.exit_code == 1
    assert "differ without a documented note" in result.output
    row = pd.read_csv(tmp_path / "reproduction.csv").set_index("id").loc[entry]
    assert row["status"] == "differs"
    if entry == "sec7-opt-od-rho1-R":
        assert "beyond the 1 % documented" in row["note"]


def test_a_documented_difference_within_its_bound_passes(monkeypatch):
    """R_xx(3.5) moved within the 0.8 % that errata rxx-3.5 documents (ours -0.27 %; scaled
    to -0.07 %, still not the printed digits) stays 'differs, see note'."""
    from twosphere_cli.studies import reproduction as report

    original = report._compute
    monkeypatch.setattr(report, "_compute", lambda value, cache=None: original(value, cache) * (
        1.002 if value.id == "sec7-opt-od-rho1-R" else 1))
    row = report.reproduction_table().set_index("id").loc["sec7-opt-od-rho1-R"]
    assert row["status"] == "differs, see note" and abs(row["deviation"]) < 0.01
    assert row["note"] == "fig8-stroke, rxx-3.5"
    assert set(report.DOCUMENTED_DEVIATION) <= set(NOTES)


def test_only_rejects_unknown_case(tmp_path):
    result = CliRunner().invoke(main, ["reproduce", "--only", "fig99", "--out", str(tmp_path)])
    assert result.exit_code == 2 and "fig99" in result.output


@pytest.mark.parametrize("only", ["", " ", "fig01,,table1", "fig01,"])
def test_only_with_an_empty_name_is_refused_not_everything(tmp_path, only):
    result = CliRunner().invoke(main, ["reproduce", "--only", only, "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "empty case name" in result.output
    assert not (tmp_path / "o").exists()


def test_only_runs_each_case_once():
    from twosphere_cli.reproduce import case_paths

    assert [p.stem for p in case_paths("fig01,table1,fig01")] == ["fig01", "table1"]


def test_installed_package_reproduces_from_any_directory(tmp_path):
    """The case files ship inside the package: the console script run elsewhere finds them."""
    beside = pathlib.Path(sys.executable).with_name("twosphere")
    exe = str(beside) if beside.exists() else shutil.which("twosphere")
    if exe is None:
        pytest.skip("console script not installed")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    completed = subprocess.run([exe, "reproduce", "--only", "fig01,table1", "--out", "out", "-q"],
                               cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert completed.returncode == 0, completed.stderr
    assert (tmp_path / "out" / "fig01.png").exists() and (tmp_path / "out" / "table1.md").exists()


#: Cheap cases for --jobs: three studies, one drawing no figure.
JOB_CASES = "fig01,fig07,table1"


def test_jobs_write_the_same_bytes_as_one_job(tmp_path, monkeypatch):
    """reproduce --jobs 2 (cases on worker processes, each writing its own) and one job
    write the same files, byte for byte (relative --out: the case files record it)."""
    written = {}
    for jobs in (1, 2):
        (tmp_path / str(jobs)).mkdir()
        monkeypatch.chdir(tmp_path / str(jobs))
        result = CliRunner().invoke(main, ["reproduce", "--only", JOB_CASES, "--out", "out",
                                           "--jobs", str(jobs)])
        assert result.exit_code == 0, result.output
        out = tmp_path / str(jobs) / "out"
        written[jobs] = {p.name: p.read_bytes() for p in sorted(out.iterdir())}
        for name in JOB_CASES.split(","):  # every case said it finished
            assert f"{name}: " in result.output
    assert sorted(written[1]) == sorted(written[2])
    assert "fig01.png" in written[2] and "reproduction.md" in written[2]
    assert not [n for n in written[2] if n.startswith(".")]  # no stage left behind
    for name, content in written[1].items():
        assert written[2][name] == content, name


def test_jobs_keep_one_study_in_one_worker():
    """Cases of one study (Figs. 8-10 share the optimum curves) go to one worker, so the
    study is computed once, as in one job."""
    from twosphere_cli import cases
    from twosphere_cli.reproduce import case_paths

    keys = [cases.resolve(cases.command_of(p), p).study_key()
            for p in case_paths("fig08,fig09,fig10")]
    assert len(set(keys)) == 1


@pytest.mark.slow
def test_jobs_interrupted_stop_the_workers_and_keep_whole_cases(tmp_path):
    """SIGINT to reproduce --jobs 2: exit 130, no report, every case written is whole (its
    manifest's files all there), no stage left, and no worker outlives the run."""
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one usable core: --jobs 2 runs in one process")
    import json
    import signal
    import time

    from tests.conftest import default_signals_in_child

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    process = subprocess.Popen(
        [sys.executable, "-m", "twosphere_cli", "reproduce", "--jobs", "2", "--out", "out"],
        cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        preexec_fn=default_signals_in_child)
    out = tmp_path / "out"
    deadline = time.monotonic() + 120
    while process.poll() is None and time.monotonic() < deadline and not (
            out.is_dir() and any(p.suffix == ".toml" for p in out.iterdir())):
        time.sleep(0.05)  # until a worker has written its first case
    children = pathlib.Path(f"/proc/{process.pid}/task/{process.pid}/children")
    workers = [int(pid) for pid in children.read_text().split()] if children.exists() else []
    process.send_signal(signal.SIGINT)
    stderr = process.communicate(timeout=120)[1]
    assert process.returncode == 130, stderr
    assert "no report was written" in stderr and "Traceback" not in stderr
    assert not (out / "reproduction.md").exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".twosphere-")]
    for case_file in out.glob("*.case.toml"):
        listed = json.loads(case_file.read_text().splitlines()[0].split(": ", 1)[1])
        assert all((out / name).exists() for name in listed), case_file.name
    assert workers  # the workers (and multiprocessing's resource tracker) had started

    def alive(pid):
        try:
            return "zombie" not in pathlib.Path(f"/proc/{pid}/status").read_text()
        except OSError:
            return False

    deadline = time.monotonic() + 10  # the resource tracker ends once it sees its pipe close
    while any(map(alive, workers)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [pid for pid in workers if alive(pid)]
