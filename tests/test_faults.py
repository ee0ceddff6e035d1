"""Issue 14: processes, signals and files under faults.

* ``--jobs`` is capped at the usable cores (and the chunks, and the memory budget), and says
  so on stderr;
* no worker outlives its parent, whether the parent is stopped (SIGTERM) or killed (SIGKILL);
* SIGHUP is a stop like SIGTERM: exit 129, staged files removed, earlier outputs untouched;
* a commit is all or nothing: a directory in the way, a failure half-way or a signal during
  it never leaves a mix of new and old files or a temporary file;
* two runs into one directory leave the files of one of them, not a mix;
* a scheduler address that is not Dask fails within seconds with one line;
* memory is bounded by bytes per point, and what cannot fit is refused naming the flag.

The process tests read ``/proc`` (Linux); they run the package as ``python -m twosphere_cli``
from this worktree.
"""

from __future__ import annotations

import errno
import os
import pathlib
import signal
import subprocess
import sys
import time
import tomllib

import pandas as pd
import pytest
from click.testing import CliRunner

from twosphere_cli import output
from twosphere_cli.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]
SWIMMER = ["--xi", "0.5", "--delta", "3.5", "--eps", "2"]
linux_only = pytest.mark.skipif(not pathlib.Path("/proc/self/stat").exists(),
                                reason="reads processes from /proc")


def snapshot(directory: pathlib.Path) -> dict[str, bytes]:
    """Every file under ``directory`` (hidden ones too) with its bytes."""
    return {str(p.relative_to(directory)): p.read_bytes()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def hidden(directory: pathlib.Path) -> list[str]:
    """Temporary files, backups, lock files: anything hidden the runs left behind."""
    return sorted(p.name for p in directory.iterdir() if p.name.startswith("."))


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def error_line(result) -> str:
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert "Traceback" not in result.output
    assert len(lines) == 1, result.output  # one clear line
    return lines[0]


def finish(process: subprocess.Popen, timeout: float) -> str:
    """The stderr of ``process`` once it has ended; killed (and failed) after ``timeout``."""
    try:
        return process.communicate(timeout=timeout)[1]
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        pytest.fail(f"still running after {timeout:g} s: {' '.join(process.args)}")


def start(cwd, args, *, env=None, code=None) -> subprocess.Popen:
    """``python -m twosphere_cli ARGS`` (or ``python -c CODE ARGS``) from this worktree."""
    environment = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    environment.pop("TWOSPHERE_DEBUG", None)
    command = ["-c", code] if code else ["-m", "twosphere_cli"]
    return subprocess.Popen([sys.executable, *command, *map(str, args)], cwd=cwd,
                            env=environment, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


@pytest.fixture
def earlier(tmp_path, monkeypatch):
    """``out/`` with the outputs of an earlier good run named ``run``."""
    monkeypatch.chdir(tmp_path)
    result = invoke("sweep-R", *SWIMMER, "--R", "0.5:2:3", "--out", "out", "--name", "run", "-q")
    assert result.exit_code == 0, result.output
    return tmp_path / "out"


# ----------------------------------------------------------------------------- signals


@linux_only
@pytest.mark.slow
def test_sighup_while_writing_loses_nothing(earlier):
    before = snapshot(earlier)
    # first-harmonic is quick to compute and its 200,000-row CSV takes a while to write
    process = start(earlier.parent, ["sweep-R", *SWIMMER, "--R", "0.01:100:200000:log",
                                     "--out", "out", "--name", "run"])
    deadline = time.monotonic() + 60
    while not hidden(earlier) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.002)
    staged = hidden(earlier)
    process.send_signal(signal.SIGHUP)
    stderr = finish(process, 60)
    assert staged, "the run ended before it staged its outputs"
    assert process.returncode == 129, stderr
    assert "interrupted; earlier outputs are unchanged" in stderr
    assert "Traceback" not in stderr
    assert snapshot(earlier) == before
    assert hidden(earlier) == []


def test_signal_during_the_commit_waits_for_it(earlier, monkeypatch):
    """SIGTERM between two renames: the commit completes, then the run stops (143) and says
    that it wrote its files."""
    real = os.replace
    sent = []

    def replace(source, target, *args, **kwargs):
        if not sent:
            sent.append(target)
            os.kill(os.getpid(), signal.SIGTERM)  # arrives before the first rename
        return real(source, target, *args, **kwargs)

    monkeypatch.setattr(os, "replace", replace)
    result = invoke("sweep-R", *SWIMMER[:4], "--eps", "1.5", "--R", "0.5:2:3", "--out", "out",
                    "--name", "run")
    monkeypatch.setattr(os, "replace", real)
    assert sent and result.exit_code == 143, result.output
    assert "interrupted; the outputs were written: out/run.csv" in result.output
    case = tomllib.loads((earlier / "run.case.toml").read_text())
    table = pd.read_csv(earlier / "run.csv")
    assert case["swimmer"]["eps"] == 1.5 and set(table["eps"]) == {1.5}  # all new
    assert hidden(earlier) == []


def test_interruptible_leaves_ignored_and_foreign_handlers_alone():
    def mine(signum, frame):
        pass

    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN), signal.signal(signal.SIGTERM, mine)
    try:
        with output.interruptible():
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN  # nohup stays nohup
            assert signal.getsignal(signal.SIGTERM) is mine
            assert signal.getsignal(signal.SIGINT) not in (signal.default_int_handler,
                                                           signal.SIG_DFL)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGHUP, previous[0])
        signal.signal(signal.SIGTERM, previous[1])


# ----------------------------------------------------------------------------- commit


def test_an_output_blocked_by_a_directory_changes_nothing(earlier):
    (earlier / "run.case.toml").unlink()
    (earlier / "run.case.toml").mkdir()
    before = snapshot(earlier)
    result = invoke("sweep-R", *SWIMMER[:4], "--eps", "1.5", "--R", "0.5:2:3", "--out", "out",
                    "--name", "run")
    assert result.exit_code == 2, result.output
    line = error_line(result)
    assert "out/run.case.toml" in line and "directory" in line and "--name" in line
    assert "nothing was written" in line
    assert snapshot(earlier) == before
    assert hidden(earlier) == []


def test_a_commit_that_fails_half_way_puts_the_earlier_files_back(earlier, monkeypatch):
    before = snapshot(earlier)
    real = os.replace

    def replace(source, target, *args, **kwargs):
        name = pathlib.Path(source).name  # the last of the three new files, not a backup
        if name.startswith(".run.case.toml.") and not name.endswith(".old.tmp"):
            raise OSError(errno.EIO, "Input/output error")
        return real(source, target, *args, **kwargs)

    monkeypatch.setattr(os, "replace", replace)
    result = invoke("sweep-R", *SWIMMER[:4], "--eps", "1.5", "--R", "0.5:2:3", "--out", "out",
                    "--name", "run")
    monkeypatch.setattr(os, "replace", real)
    assert result.exit_code == 2, result.output
    line = error_line(result)
    assert "Input/output error" in line and "earlier outputs are unchanged" in line
    assert snapshot(earlier) == before  # the new CSV and figure were taken back
    assert hidden(earlier) == []


#: Runs the CLI with ``os.replace`` slowed down for targets ending in given suffixes, so that
#: two runs' commits overlap for seconds.
SLOW_COMMIT = """
import os, sys, time
real = os.replace
delays = dict(item.split("=") for item in os.environ["SLOW_REPLACE"].split(","))
def replace(source, target, *args, **kwargs):
    for suffix, seconds in delays.items():
        if str(target).endswith(suffix):
            time.sleep(float(seconds))
    return real(source, target, *args, **kwargs)
os.replace = replace
from twosphere_cli.cli import main
main(sys.argv[1:], prog_name="twosphere")
"""


@pytest.mark.slow
def test_two_runs_into_one_directory_do_not_mix_their_files(earlier):
    """Without a lock, B's CSV, then A's CSV and case, then B's case would land: a mix."""
    args = ["sweep-R", *SWIMMER[:4], "--R", "0.5:2:3", "--out", "out", "--name", "run", "-q"]
    a = start(earlier.parent, [*args, "--eps", "1.5"], code=SLOW_COMMIT,
              env={"SLOW_REPLACE": ".csv=1.5"})
    b = start(earlier.parent, [*args, "--eps", "1.0"], code=SLOW_COMMIT,
              env={"SLOW_REPLACE": ".case.toml=3"})
    for process in (a, b):
        stderr = finish(process, 120)
        assert process.returncode == 0, stderr
    case = tomllib.loads((earlier / "run.case.toml").read_text())
    table = pd.read_csv(earlier / "run.csv")
    assert set(table["eps"]) == {case["swimmer"]["eps"]}
    assert hidden(earlier) == []


def test_a_commit_waits_for_the_lock_then_refuses(tmp_path, monkeypatch):
    monkeypatch.setattr(output, "LOCK_TIMEOUT", 0.2)
    with output._directory_lock(tmp_path):  # another run is committing
        staged = output.StagedOutput(tmp_path)
        staged.write_text("a.txt", "new")
        began = time.monotonic()
        with pytest.raises(output.OutputError, match="another run is writing into"):
            staged.commit()
        assert 0.2 <= time.monotonic() - began < 5
    assert list(tmp_path.iterdir()) == []  # nothing written, no lock file
