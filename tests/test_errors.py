"""Issue 8: bad input, broken runs and numerical trust.

* every bad input exits 2 with one line naming the key or value, no traceback, and leaves
  the output directory byte-for-byte as it was;
* an interrupted run (SIGTERM, Ctrl-C) loses nothing and leaves no temporary file; no run
  writes outside its output directory;
* random TOML documents and flags never end in an uncaught exception;
* extreme parameters give finite, converged numbers or a note; never a silent NaN;
* ``V^(1)`` more than 10 % off the exact value is said on stderr and in the CSV/JSON.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np
import pandas as pd
import pytest
import tomli_w
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import default_signals_in_child, wait_for_guard
from twosphere_cli import cases
from twosphere_cli.cli import main

#: The value flags of the swimmer and the fluid.
SWIMMER_FLAGS = [(flag,) for (section, key), flag in cases.FLAG_NAMES.items()
                 if section in ("swimmer", "fluid") and key != "stroke"]

ROOT = pathlib.Path(__file__).resolve().parents[1]
GOOD = ["--xi", "0.5", "--delta", "3.5", "--eps", "2", "--R", "1"]


def snapshot(directory: pathlib.Path) -> dict[str, bytes]:
    """Every file under ``directory`` (hidden ones too) with its bytes."""
    return {str(p.relative_to(directory)): p.read_bytes()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def invoke(args, cwd=None):
    return CliRunner().invoke(main, [str(a) for a in args])


def assert_user_error(result, *needles):
    assert result.exit_code == 2, (result.output, result.exception)
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    errors = [line for line in result.output.splitlines() if line.startswith("Error")]
    assert len(errors) == 1, result.output  # one clear line
    for needle in needles:
        assert needle in errors[0], (needle, errors[0])
    return errors[0]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """A directory with earlier outputs in ``out/`` (a good run named ``run``)."""
    monkeypatch.chdir(tmp_path)
    result = invoke(["sweep-R", *GOOD[:6], "--R", "0.5:2:3", "--out", "out", "--name", "run",
                     "-q"])
    assert result.exit_code == 0, result.output
    return tmp_path


# ----------------------------------------------------------------------------- 1. bad input

BASE = '[swimmer]\nxi = 0.5\ndelta = 3.5\neps = 2.0\n[fluid]\nR = 1.0\n'

#: (id, case file text or None, flags, substrings of the error line)
BAD_INPUTS = [
    # TOML syntax: line and column
    ("toml-syntax", '[swimmer]\nxi = 0.5\ndelta = = 3\n', [], ["line 3", "column"]),
    ("toml-unclosed", '[swimmer\nxi = 0.5\n', [], ["line 1", "column"]),
    # unknown or misspelled keys, with the nearest valid key
    ("misspelled-key", BASE + 'etta = 1\n', [], ["fluid.etta", "'eta'"]),
    ("misspelled-section", '[swimer]\nxi = 0.5\n', [], ["'swimer'", "'swimmer'"]),
    ("misspelled-top", 'comand = "velocity"\n', [], ["'comand'", "'command'"]),
    ("misspelled-range-key", BASE.replace("R = 1.0", "R = {start = 1, stop = 2, nmu = 3}"),
     [], ["fluid.R.nmu", "'num'"]),
    ("unknown-flag", None, [*GOOD, "--xii", "1"], ["--xii", "--xi"]),
    # wrong types
    ("string-number", BASE.replace("xi = 0.5", 'xi = "half"'), [], ["swimmer.xi", "'half'"]),
    ("bool-number", BASE.replace("xi = 0.5", "xi = true"), [], ["swimmer.xi"]),
    ("list-of-strings", BASE.replace("xi = 0.5", 'xi = ["a"]'), [], ["swimmer.xi[0]"]),
    ("section-not-table", 'swimmer = 3\n', [], ["[swimmer]"]),
    ("harmonics-float", BASE + '[solver]\nharmonics = 2.5\n', [], ["solver.harmonics"]),
    ("figure-not-bool", BASE + '[output]\nfigure = "yes"\n', [], ["output.figure"]),
    ("flag-not-number", None, [*GOOD[:-2], "--R", "fast"], ["--R", "'fast'"]),
    ("flag-bad-range", None, [*GOOD[:-2], "--R", "1:2"], ["--R", "'1:2'"]),
    ("flag-bad-spacing", None, [*GOOD[:-2], "--R", "1:2:3:cubic"], ["--R", "cubic"]),
    # missing required values
    ("missing-R", None, GOOD[:-2], ["missing R", "--R"]),
    ("missing-xi", None, GOOD[2:], ["missing xi", "--xi"]),
    ("missing-delta-optimize", None, ["optimize"], ["missing delta", "--delta"]),
    ("range-missing-num", BASE.replace("R = 1.0", "R = {start = 1, stop = 2}"), [],
     ["fluid.R", "num"]),
    ("units-missing", None, ["--a", 1, "--b", 0.5, "--f", 1, "--eta", 1, "--rho", 1,
                             "--omega", 1], ["swimmer.d"]),
    ("units-fluid-missing", None, ["--a", 1, "--b", 0.5, "--d", 3.5, "--f", 1, "--eta", 1],
     ["fluid.rho", "fluid.omega"]),
    # mutually exclusive
    ("R-and-eta", None, [*GOOD, "--eta", 1], ["fluid.R", "eta"]),
    ("R-and-eta-file", BASE + 'eta = 1.0\n', [], ["fluid.R", "eta"]),
    ("eps-and-f", None, [*GOOD, "--f", 1], ["swimmer.eps", "swimmer.f"]),
    ("eps-and-f-file", BASE + '[swimmer]\n' if False else BASE.replace("eps = 2.0", "eps = 2.0\nf = 1.0"),
     [], ["swimmer.eps", "swimmer.f"]),
    ("stroke-and-eps", None, ["optimize", "--delta", 3.5, "--eps", 1, "--stroke", "d-2a"],
     ["--stroke", "--eps", "mutually exclusive"]),
    ("groups-and-units", None, [*GOOD[:-2], "--a", 1, "--b", 0.5, "--d", 3.5, "--eta", 1,
                                "--rho", 1, "--omega", 1], ["--xi and --b both give xi",
                                                            "as groups", "in units", "not both"]),
    ("group-and-unit", None, ["--xi", 0.5, "--eps", 1, "--a", 1, "--d", 3.5, "--eta", 1,
                              "--rho", 1, "--omega", 1], ["--xi and --a are a group and a unit",
                                                          "not both"]),
    # NaN and inf
    ("toml-nan", BASE.replace("xi = 0.5", "xi = nan"), [], ["swimmer.xi", "nan", "finite"]),
    ("toml-inf", BASE.replace("R = 1.0", "R = inf"), [], ["fluid.R", "inf", "finite"]),
    ("toml-minus-inf-in-list", BASE.replace("R = 1.0", "R = [1.0, -inf]"), [],
     ["fluid.R[1]", "finite"]),
    ("toml-nan-in-range", BASE.replace("R = 1.0", "R = {start = 1, stop = nan, num = 3}"),
     [], ["fluid.R.stop", "finite"]),
    ("flag-nan", None, [*GOOD[:-2], "--R", "nan"], ["--R", "nan"]),
    ("flag-inf", None, [*GOOD[:-2], "--R", "inf"], ["--R", "inf"]),
    ("flag-overflow", None, [*GOOD[:-2], "--R", "1e400"], ["--R", "finite"]),
    ("flag-inf-in-list", None, [*GOOD[:-2], "--R", "1,inf"], ["--R", "finite"]),
    # non-positive a, b, d, eta, omega; negative densities and groups
    *[(f"non-positive-{key}", None,
       [x for k, v in {"a": 1, "b": 0.5, "d": 3.5, "f": 1, "eta": 1, "rho": 1, "omega": 1,
                       key: value}.items() for x in (f"--{k}", v)], [f"{key} = {value}", "> 0"])
      for key in ("a", "b", "d", "eta", "omega") for value in ("0", "-1")],
    ("negative-rho-a", None, ["--a", 1, "--b", 0.5, "--d", 3.5, "--f", 1, "--eta", 1,
                              "--rho", 1, "--omega", 1, "--rho-a", -1], ["rho_a", ">= 0"]),
    ("negative-rho-b", None, ["--a", 1, "--b", 0.5, "--d", 3.5, "--f", 1, "--eta", 1,
                              "--rho", 1, "--omega", 1, "--rho-b", -2], ["rho_b", ">= 0"]),
    ("negative-rho", None, ["--a", 1, "--b", 0.5, "--d", 3.5, "--f", 1, "--eta", 1,
                            "--rho", -1, "--omega", 1], ["rho", ">= 0"]),  # 0: no inertia
    ("units-without-densities", None, ["--a", 1, "--b", 0.5, "--d", 3.5, "--f", 1, "--eta", 1,
                                       "--rho", 1, "--omega", 1, "--rho-a", 1],
     ["swimmer.rho_b", "--rho-b"]),
    ("negative-f", None, ["--a", 1, "--b", 0.5, "--d", 3.5, "--f", -1, "--eta", 1,
                          "--rho", 1, "--omega", 1], ["f = -1", ">= 0"]),
    ("negative-sigma", None, [*GOOD, "--sigma-a", -1], ["sigma_a = -1", ">= 0"]),
    ("negative-xi", None, [*GOOD[2:], "--xi", -0.5], ["xi = -0.5", "> 0"]),
    ("negative-R", None, [*GOOD[:-2], "--R", -1], ["R = -1", ">= 0"]),
    # overlapping spheres, with the numbers
    ("overlap-groups", None, [*GOOD[:4], "--eps", 2.5, "--R", 1],
     ["overlap", "eps = 2.5", "delta - 1 - xi = 2"]),
    ("overlap-units", None, ["--a", 2, "--b", 1, "--d", 5, "--f", 2.5, "--eta", 1,
                             "--rho", 1, "--omega", 1], ["overlap", "f = 2.5", "d - a - b = 2"]),
    ("overlap-units-lists", None, ["--a", 2, "--b", "1,1.5", "--d", "5,6", "--f", 1.75,
                                   "--eta", 1, "--rho", 1, "--omega", 1],
     ["overlap", "f = 1.75", "d - a - b = 1.5"]),
    ("overlap-in-a-list", None, [*GOOD[:4], "--eps", "1,2,3", "--R", 1], ["overlap", "eps = 3"]),
    # empty or reversed ranges
    ("reversed-range", None, [*GOOD[:-2], "--R", "10:1:5"], ["--R", "reversed", "10"]),
    ("equal-range", None, [*GOOD[:-2], "--R", "1:1:5"], ["--R", "reversed"]),
    ("zero-points", None, [*GOOD[:-2], "--R", "1:10:0"], ["--R.num", "0"]),
    ("empty-list-file", BASE.replace("R = 1.0", "R = []"), [], ["fluid.R", "empty"]),
    ("reversed-range-file", BASE.replace("R = 1.0", "R = {start = 5, stop = 1, num = 3}"), [],
     ["fluid.R", "reversed"]),
    ("log-from-zero", None, [*GOOD[:-2], "--R", "0:10:5:log"], ["--R", "start > 0"]),
    ("empty-flag", None, [*GOOD[:-2], "--R", ""], ["--R"]),
    # too many points without --force (never made: this must not exhaust the memory)
    ("1e9-points", None, [*GOOD[:-2], "--R", "0.01:100:1000000000:log"],
     ["1,000,000,000", "--R", "--force"]),
    ("1e9-points-file", BASE.replace("R = 1.0", "R = {start = 1, stop = 2, num = 1000000000}"),
     [], ["fluid.R", "--force"]),
    ("outer-product-too-big", None, [*GOOD[:4], "--eps", "0.1:1:10000", "--R", "0.1:1:10000"],
     ["100,000,000", "--eps", "--R"]),
    # unknown model or method names, with the valid ones
    ("unknown-model-flag", None, [*GOOD, "--model", "stokes"], ["'stokes'", "oseen-dipole"]),
    ("unknown-method-flag", None, [*GOOD, "--method", "euler"], ["'euler'", "exact"]),
    ("unknown-model-file", BASE + '[solver]\nmodel = "osen"\n', [],
     ["solver.model", "'osen'", "oseen-star"]),
    ("unknown-method-file", BASE + '[solver]\nmethod = ["exact", "rk4"]\n', [],
     ["solver.method", "'rk4'", "first-harmonic"]),
    ("unknown-figure-format", None, ["sweep-R", *GOOD, "--fig-format", "png,bmp"],
     ["'bmp'", "svg"]),
    ("harmonics-zero", None, [*GOOD, "--harmonics", 0], ["--harmonics"]),
    # output names must stay inside the output directory
    ("name-escapes", None, [*GOOD, "--name", "../escape"], ["../escape", "plain file name"]),
    ("name-absolute", None, [*GOOD, "--name", "/tmp/escape"], ["plain file name"]),
    ("name-in-file", BASE + '[output]\nname = "sub/x"\n', [], ["sub/x", "plain file name"]),
    # a case file that cannot be read
    ("case-is-missing", None, ["missing.toml"], ["missing.toml"]),
]


@pytest.mark.parametrize("command", ["velocity"])
@pytest.mark.parametrize("case_text,flags,needles",
                         [row[1:] for row in BAD_INPUTS], ids=[row[0] for row in BAD_INPUTS])
def test_bad_input(workdir, command, case_text, flags, needles):
    args = []
    if case_text is not None:
        (workdir / "bad.toml").write_text(case_text)
        args.append("bad.toml")
    if flags and flags[0] in ("optimize", "sweep-R"):
        command, flags = flags[0], flags[1:]
    before = snapshot(workdir / "out")
    outside = sorted(p.name for p in workdir.iterdir())
    named = "--name" in flags or "name =" in (case_text or "")
    result = invoke([command, *args, *flags, "--out", "out", *([] if named else ["--name", "run"])])
    assert_user_error(result, *needles)
    assert snapshot(workdir / "out") == before
    assert sorted(p.name for p in workdir.iterdir()) == outside
    assert not (workdir.parent / "escape.csv").exists()


@pytest.mark.parametrize("command", ["velocity", "optimize", "power", "expand"])
def test_bad_input_every_command(workdir, command):
    """The same checks are shared by every subcommand (one decorator, one resolver)."""
    before = snapshot(workdir / "out")
    conflict = ((["--delta", "3.5", "--eps", "1", "--stroke", "d-2a"], "--stroke")
                if command == "optimize" else
                (["--delta", "3.5", "--eps", "1", "--R-a", "1", "--table1"], "--table1")
                if command == "power" else
                (["--delta", "3.5", "--eps", "1", "--f", "1"], "--f"))
    value = "--delta" if command == "optimize" else "--xi"
    for flags, needle in (([value, "nan"], value), (["--model", "x"], "'x'"),
                          (["--name", "../e"], "plain file name"), conflict):
        assert_user_error(invoke([command, *flags, "--out", "out"]), needle)
    assert snapshot(workdir / "out") == before


def test_output_path_is_a_file(workdir):
    (workdir / "file").write_text("keep")
    before = snapshot(workdir)
    assert_user_error(invoke(["velocity", *GOOD, "--out", "file"]), "'file'", "is a file")
    assert_user_error(invoke(["velocity", *GOOD, "--out", "file/sub"]), "file/sub")
    assert_user_error(invoke(["sweep-R", *GOOD[:6], "--out", "file"]), "'file'")
    assert snapshot(workdir) == before


def test_output_directory_not_writable(workdir):
    locked = workdir / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as root: a read-only directory is still writable")
        assert_user_error(invoke(["velocity", *GOOD, "--out", "locked"]), "locked",
                          "not writable")
        assert list(locked.iterdir()) == []
    finally:
        locked.chmod(0o700)


def test_case_file_not_readable(workdir):
    (workdir / "dir.toml").mkdir()
    assert_user_error(invoke(["velocity", "dir.toml"]), "dir.toml")


# ----------------------------------------------------------------------------- exit 1 and 130


def test_failed_computation_exits_1_without_traceback(workdir, monkeypatch):
    from twosphere_cli.studies import sweeps

    def broken(*args, **kwargs):
        raise FloatingPointError("the solver blew up")

    monkeypatch.setattr(sweeps, "velocity_table", broken)
    monkeypatch.delenv("TWOSPHERE_DEBUG", raising=False)
    before = snapshot(workdir / "out")
    result = invoke(["sweep-R", *GOOD[:6], "--R", "0.5:2:3", "--out", "out", "--name", "run"])
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert "computation failed" in result.output and "the solver blew up" in result.output
    assert snapshot(workdir / "out") == before


def test_silent_nan_is_refused(workdir, monkeypatch):
    from twosphere_cli.studies import sweeps

    original = sweeps.velocity_table

    def with_nan(*args, **kwargs):
        table = original(*args, **kwargs)
        table.loc[1, "V"] = np.nan
        return table

    monkeypatch.setattr(sweeps, "velocity_table", with_nan)
    before = snapshot(workdir / "out")
    result = invoke(["sweep-R", *GOOD[:6], "--R", "0.5:2:3", "--out", "out", "--name", "run"])
    assert result.exit_code == 1 and "NaN" in result.output
    assert snapshot(workdir / "out") == before


def test_interrupt_exits_130_and_keeps_outputs(workdir, monkeypatch):
    from twosphere_cli import output

    original = output.StagedOutput.write_text

    def interrupted(self, name, text):  # Ctrl-C after the CSV and figure were staged
        raise KeyboardInterrupt

    monkeypatch.setattr(output.StagedOutput, "write_text", interrupted)
    before = snapshot(workdir / "out")
    result = invoke(["sweep-R", *GOOD[:6], "--R", "0.5:4:3", "--out", "out", "--name", "run"])
    assert result.exit_code == 130 and "interrupted" in result.output
    assert snapshot(workdir / "out") == before
    monkeypatch.setattr(output.StagedOutput, "write_text", original)


# ----------------------------------------------------------------------------- 2. nothing lost

LONG_SWEEP = ["sweep-R", "--xi", "0.5", "--delta", "3.5", "--eps", "2",
              "--R", "0.01:100:300000:log", "--method", "exact", "--out", "out", "--name", "run"]
#: A sweep that reaches its writing at once (the pauses of SLOW_WRITES hold it there).
SHORT_SWEEP = [*LONG_SWEEP[:8], "0.01:100:2000:log", *LONG_SWEEP[9:]]


#: Run the CLI with every staged file's write followed by a pause, so that a signal sent
#: once a temporary file exists arrives during the writing on a loaded machine too.
SLOW_WRITES = """
import sys, time
from twosphere_cli import output
original = output.StagedOutput.write
def write(self, name, writer):
    return original(self, name, lambda path: (writer(path), time.sleep(0.5)))
output.StagedOutput.write = write
from twosphere_cli.cli import main
sys.argv[0] = "twosphere"
main()
"""


def _start(workdir, args, slow_writes=False):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("TWOSPHERE_DEBUG", None)
    launch = ["-c", SLOW_WRITES] if slow_writes else ["-m", "twosphere_cli"]
    return subprocess.Popen([sys.executable, *launch, *args], cwd=workdir,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_signals_in_child)


def _temporaries(directory):
    return [p.name for p in directory.iterdir() if p.name.startswith(".") and
            p.name.endswith(".tmp")]


def _wait_for_staging(process, directory, timeout=60.0):
    """Wait until the run has begun to stage its files (a ``.*.tmp`` exists)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and process.poll() is None:
        if _temporaries(directory):
            return True
        time.sleep(0.002)
    return False


@pytest.mark.slow
def test_sigterm_while_writing_loses_nothing(workdir):
    before = snapshot(workdir / "out")
    process = _start(workdir, SHORT_SWEEP, slow_writes=True)
    staged = _wait_for_staging(process, workdir / "out")
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=60)
    assert staged, "the run ended before it staged its outputs"
    assert process.returncode == 128 + signal.SIGTERM, stderr  # 143, as errors.py says
    assert "interrupted" in stderr and "Traceback" not in stderr
    assert snapshot(workdir / "out") == before
    assert _temporaries(workdir / "out") == []


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_while_computing_loses_nothing(workdir, signum):
    before = snapshot(workdir / "out")
    process = _start(workdir, LONG_SWEEP)
    guarded = wait_for_guard(process)
    time.sleep(0.3)  # the exact solutions under way (about 3 s in all)
    assert guarded and process.poll() is None, "the sweep ended too soon to be interrupted"
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode in (128 + signum, -signum), stderr
    assert "Traceback" not in stderr
    if signum == signal.SIGINT:
        assert process.returncode == 130 and "interrupted" in stderr
    assert snapshot(workdir / "out") == before
    assert _temporaries(workdir / "out") == []


def test_run_never_writes_outside_its_directory(workdir):
    outside_before = sorted(p.name for p in workdir.parent.iterdir())
    assert_user_error(invoke(["velocity", *GOOD, "--out", "new", "--name", "../escape"]),
                      "../escape")
    assert not (workdir / "new").exists()  # refused before anything was created
    assert sorted(p.name for p in workdir.parent.iterdir()) == outside_before
    # a good run writes its files, and nothing but them, into --out
    before = sorted(p.name for p in workdir.iterdir())
    assert invoke(["sweep-R", *GOOD[:6], "--R", "0.5:2:3", "--out", "out2", "--name", "x",
                   "-q"]).exit_code == 0
    assert sorted(p.name for p in workdir.iterdir()) == sorted(before + ["out2"])
    assert sorted(p.name for p in (workdir / "out2").iterdir()) == ["x.case.toml", "x.csv",
                                                                     "x.png"]


# ----------------------------------------------------------------------------- 3. properties


def _leaf_value():
    number = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                       st.floats(-3, 5), st.integers(-3, 10), st.sampled_from([0.5, 1.0, 2.0, 3.5]))
    ranges = st.fixed_dictionaries(
        {"start": st.floats(-1, 5), "stop": st.floats(-1, 20), "num": st.integers(-1, 3)},
        optional={"spacing": st.sampled_from(["linear", "log", "cubic"]),
                  "junk": st.integers()})
    return st.one_of(number, st.text(max_size=6), st.booleans(),
                     st.lists(number, max_size=3), ranges,
                     st.sampled_from(["oseen", "exact", "first-harmonic", "d-2a", "png", "R"]),
                     st.lists(st.sampled_from(["oseen", "oseen-star", "exact", "harmonics",
                                               "asymptotic", "pdf", "bogus"]), max_size=2))


def _document():
    sections = {name: kind for name, kind in cases.SCHEMA.items() if isinstance(kind, dict)}
    section_keys = {name: st.sampled_from([*kind, "junk", "xii"]) for name, kind in
                    sections.items() if name != "output"}
    # never let a random document choose the output directory: it is the test's --out
    section_keys["output"] = st.sampled_from(["name", "figure", "figure_formats", "junk"])
    section = st.sampled_from([*section_keys, "swimer"]).flatmap(
        lambda name: st.tuples(st.just(name), st.dictionaries(
            section_keys.get(name, st.sampled_from(["xi", "x"])), _leaf_value(), max_size=4)))
    top = st.dictionaries(st.sampled_from(["command", "title", "junk", "twosphere_version"]),
                          st.one_of(st.sampled_from(["velocity", "sweep", "power"]),
                                    _leaf_value()), max_size=2)
    junk = st.tuples(top, st.lists(section, max_size=4)).map(
        lambda parts: {**parts[0], **dict(parts[1])})
    # a valid case with a few entries replaced, added or dropped: mostly runs that succeed
    valid = {"swimmer": {"xi": 0.5, "delta": 3.5, "eps": 1.0},
             "fluid": {"R": {"start": 0.5, "stop": 2.0, "num": 2}}}

    def mutate(changes):
        document = {k: dict(v) for k, v in valid.items()}
        for (name, entries), drop in changes:
            target = document.setdefault(name, {})
            if drop and target:
                target.pop(sorted(target)[0])
            target.update(entries)
        return document

    changes = st.lists(st.tuples(section, st.sampled_from([False, False, False, True])),
                       max_size=2)
    return st.one_of(changes.map(mutate), st.just([]).map(mutate), junk)


def _flags():
    good = st.sampled_from(["0.5", "1", "2", "1,2", "0.1:1:3", "0.1:1:3:log"])
    bad = st.one_of(st.sampled_from(["3.5", "nan", "inf", "-1", "0", "x", "1:0:2", "",
                                     "1e400", "1,,2", "1:2:3:4:5"]), st.floats(-2, 5).map(repr))
    flag = st.sampled_from([f for f, *_ in SWIMMER_FLAGS])
    # a valid swimmer first (often), then random flags on top
    groups = ["--xi", "0.5", "--delta", "3.5", "--eps", "1", "--R", "0.5,2"]
    start = st.sampled_from([groups, [], groups,
                             ["--a", "1", "--b", "0.5", "--d", "3.5", "--f", "1", "--eta", "1",
                              "--rho", "1", "--rho-a", "1", "--rho-b", "1", "--omega", "1,2"]])
    pairs = st.tuples(start, st.lists(st.tuples(flag, st.one_of(good, good, bad)),
                                      max_size=3)).map(lambda p: list(zip(p[0][::2], p[0][1::2])) + p[1])
    extras = st.lists(st.sampled_from([["--method", "exact"], ["--method", "harmonics"],
                                       ["--harmonics", "3"], ["--model", "oseen"],
                                       ["--stroke", "d-a-b"], ["--format", "json"],
                                       ["--format", "csv"], ["--name", "../x"],
                                       ["--fig-format", "svg"], ["--over", "eps"]]), max_size=3)
    return st.tuples(pairs, extras).map(
        lambda parts: [x for pair in parts[0] for x in pair] + [x for e in parts[1] for x in e])


@settings(max_examples=80, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(command=st.sampled_from(["velocity", "sweep-R", "sweep", "optimize", "power"]),
       document=st.one_of(_document(), st.none()), flags=_flags())
def test_random_documents_and_flags_never_crash(command, document, flags):
    # only the flags this command takes, so that most examples reach the resolver (a flag
    # a command does not have is click's own usage error)
    taken = {opt for param in main.get_command(None, command).params for opt in param.opts
             + getattr(param, "secondary_opts", [])}
    pairs = [flags[i:i + 2] if i + 1 < len(flags) and not flags[i + 1].startswith("--")
             else flags[i:i + 1] for i in range(len(flags)) if flags[i].startswith("--")]
    flags = [x for pair in pairs if pair[0] in taken for x in pair]
    figure = ["--no-figure"] if "--no-figure" in taken else []
    with tempfile.TemporaryDirectory() as directory:
        args = [command]
        if document is not None:
            path = pathlib.Path(directory) / "case.toml"
            path.write_text(tomli_w.dumps(document))
            args.append(str(path))
        out = pathlib.Path(directory) / "out"
        result = CliRunner().invoke(main, [*args, *flags, *figure, "--out", str(out)])
        assert result.exit_code in (0, 1, 2), result.output
        assert result.exception is None or isinstance(result.exception, SystemExit), (
            result.exception, result.output)
        assert "Traceback" not in result.output
        # exit 1 is a computation that failed, never an internal error of the resolver
        for internal in ("KeyError", "TypeError", "AttributeError", "IndexError", "NameError"):
            assert internal not in result.output, result.output
        if result.exit_code == 0:
            csv = next(out.glob("*.csv"), None) if out.exists() else None
            if csv is not None:  # no silent NaN, no temporaries
                table = pd.read_csv(csv, keep_default_na=False, na_values=[""])
                assert not _temporaries(out)
                if "V" in table and "note" in table:
                    bad = table["V"].isna() & (table["note"].astype(str) == "")
                    assert not bad.any()
        else:  # a failed run leaves nothing behind
            assert not out.exists() or not [p for p in out.iterdir()
                                            if not p.name.startswith("x")]


# ----------------------------------------------------------------------------- 4. extremes


def _solve(method, **groups):
    from twosphere_cli.physics.parameters import Swimmer
    from twosphere_cli.solvers import solve

    options = {"harmonics": 20} if method == "harmonics" else {}  # only harmonics takes it
    return solve(Swimmer.from_groups(**groups), "oseen-dipole", method, **options)


EXTREME_GRID = [dict(xi=xi, delta=1 + xi + gap, eps=fraction * gap, R=R)
                for xi in (0.05, 0.5, 2.0, 20.0) for gap in (0.5, 3.0)
                for fraction in (0.5, 1.0)  # 1.0: touching at closest approach
                for R in (1e-4, 1e-2, 1.0, 1e2, 1e4)
                # xi >= 5 with R >= 1e2: harmonic balance loses V to rounding (xfail below)
                if not (xi > 5 and R > 10)]


def test_extreme_parameters_exact_matches_high_order_harmonics():
    """Exact and harmonic balance of order 20 agree (or the row carries a note)."""
    bad = []
    for point in EXTREME_GRID:
        exact, harmonics = _solve("exact", **point), _solve("harmonics", **point)
        V_e, V_h = float(exact.V), float(harmonics.V)
        assert math.isfinite(V_e) and math.isfinite(V_h), point
        # V is a small mean of an O(eps) oscillating velocity: harmonic balance keeps it to
        # ~1e-15..1e-14 a omega absolute at R = 1e4, so allow 1e-13 beside 1e-6 relative
        if abs(V_e - V_h) > 1e-6 * abs(V_e) + 1e-13:
            bad.append((point, V_e, V_h))
    assert not bad, bad


def test_extreme_parameters_through_the_cli(tmp_path, monkeypatch):
    """R from 1e-4 to 1e4, eps up to contact, xi from 0.05 to 20: finite or noted."""
    monkeypatch.chdir(tmp_path)
    for xi, eps in ((0.05, "0.1,1.45"), (1.0, "0.5,1.5"), (20.0, "0.1,1.5")):
        delta = 1 + xi + 1.5  # eps = 1.5 is touching at closest approach
        result = invoke(["sweep-R", "--xi", xi, "--delta", delta, "--eps", eps,
                         "--R", "1e-4:1e4:9:log", "--method", "exact", "--method",
                         "first-harmonic", "--method", "harmonics", "--harmonics", 16,
                         "--out", "o", "--name", f"x{xi}", "--no-figure"])
        assert result.exit_code == 0, result.output
        table = pd.read_csv(tmp_path / "o" / f"x{xi}.csv", keep_default_na=False,
                            na_values=[""])
        table["note"] = table["note"].astype(object).fillna("")
        noted = table["note"] != ""
        assert (table["V"].notna() | noted).all()
        assert np.isfinite(table["V"][~noted]).all()
        for note in set(table["note"][noted]):  # every note is said on stderr too
            assert note in result.stderr
        if xi == 1.0:  # equal spheres and densities: V = 0 by symmetry
            assert np.allclose(table["V"], 0.0, atol=1e-15)


def test_harmonics_at_large_xi_and_R_is_converged_or_noted(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = invoke(["velocity", "--xi", 20, "--delta", 22.5, "--eps", 0.5, "--R", "1e2,1e4",
                     "--method", "exact", "--method", "harmonics", "--harmonics", 24,
                     "--format", "json"])
    rows = json.loads(result.stdout)
    exact = {r["R"]: r["V"] for r in rows if r["method"] == "exact"}
    """Harmonic balance loses V to rounding where |V| << eps (xi >= 5, R >= 1e2: up to
    28 % off exact at xi = 20, R = 1e4); its error estimate has a rounding floor so that
    such a row is noted, and an un-noted row is right."""
    for row in rows:
        if row["method"] == "harmonics" and not row["note"]:
            assert row["V"] == pytest.approx(exact[row["R"]], rel=1e-4, abs=0)
        if row["method"] == "harmonics":
            error = abs(row["V"] - exact[row["R"]])
            assert error <= row["error_estimate"], (row["R"], error, row["error_estimate"])


def test_contact_and_zero_amplitude_are_finite():
    for method in ("first-harmonic", "exact", "harmonics"):
        touching = _solve(method, xi=0.5, delta=3.5, eps=2.0, R=3.117)
        assert math.isfinite(float(touching.V)) and float(touching.V) > 0
        still = _solve(method, xi=0.5, delta=3.5, eps=0.0, R=3.117)
        assert float(still.V) == 0.0


# ----------------------------------------------------------------------------- 5. V^(1) against exact


def test_first_harmonic_far_from_exact_is_a_column_not_a_warning(tmp_path, monkeypatch):
    """Issue 23: V^(1) 12 % from exact at eps = 2 is the physics, not a fault: the
    first-harmonic row carries V1_vs_exact = V^(1)/V - 1; no note, no warning on stderr."""
    monkeypatch.chdir(tmp_path)
    point = ["--xi", 0.5, "--delta", 3.5, "--eps", 2, "--R", 0.1,
             "--method", "first-harmonic", "--method", "exact"]
    result = invoke(["velocity", *point, "--format", "json", "--out", "o"])
    assert result.exit_code == 0, result.output
    first, exact = json.loads(result.stdout)
    assert (first["method"], exact["method"]) == ("first-harmonic", "exact")
    assert first["V1_vs_exact"] == pytest.approx(first["V"] / exact["V"] - 1, rel=1e-12)
    assert first["V1_vs_exact"] > 0.10 and exact["V1_vs_exact"] is None
    assert first["note"] == exact["note"] == ""
    assert "warning" not in result.stderr
    table = pd.read_csv(tmp_path / "o" / "velocity.csv")
    assert table["V1_vs_exact"].notna().sum() == 1 and table["note"].isna().all()
