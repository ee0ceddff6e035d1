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
import http.server
import os
import pathlib
import re
import signal
import subprocess
import textwrap
import sys
import threading
import time
import tomllib

import numpy as np
import pandas as pd
import pytest

from tests.conftest import default_signals, default_signals_in_child, invoke
from twosphere_cli import chunks, cli, output, signals
from twosphere_cli.solvers import ExactPeriodic, FirstHarmonic, HarmonicBalance, resolve_method
from twosphere_cli.studies.sweeps import velocity_chunk

ROOT = pathlib.Path(__file__).resolve().parents[1]
SWIMMER = ["--xi", "0.5", "--delta", "3.5", "--eps", "2"]
linux_only = pytest.mark.skipif(not pathlib.Path("/proc/self/stat").exists(),
                                reason="reads processes from /proc")


def exact_sweep(points: int) -> list[str]:
    return ["sweep-R", *SWIMMER, "--R", f"0.01:100:{points}:log", "--method", "exact",
            "--out", "out", "--name", "run"]


def snapshot(directory: pathlib.Path) -> dict[str, bytes]:
    """Every file under ``directory`` (hidden ones too) with its bytes."""
    return {str(p.relative_to(directory)): p.read_bytes()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def hidden(directory: pathlib.Path) -> list[str]:
    """Temporary files, backups, lock files: anything hidden the runs left behind."""
    return sorted(p.name for p in directory.iterdir() if p.name.startswith("."))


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
    # stdout is not read: a full pipe (a long table) would block the run
    return subprocess.Popen([sys.executable, *command, *map(str, args)], cwd=cwd,
                            env=environment, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_signals_in_child)


def _stat(pid: int):
    """``(state, ppid, start time)`` of a process, or ``None`` if it is gone."""
    try:
        text = pathlib.Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = text.rsplit(")", 1)[1].split()
    return fields[0], int(fields[1]), int(fields[19])


def children(pid: int) -> dict[int, int]:
    """Living (not zombie) children of ``pid``: pid -> start time."""
    found = {}
    for entry in pathlib.Path("/proc").iterdir():
        if entry.name.isdigit():
            stat = _stat(int(entry.name))
            if stat and stat[1] == pid and stat[0] != "Z":
                found[int(entry.name)] = stat[2]
    return found


def alive(pid: int, started: int) -> bool:
    """The process that started at ``started`` still runs (a zombie is dead)."""
    stat = _stat(pid)
    return stat is not None and stat[2] == started and stat[0] != "Z"


@pytest.fixture
def earlier(tmp_path, monkeypatch):
    """``out/`` with the outputs of an earlier good run named ``run``."""
    monkeypatch.chdir(tmp_path)
    result = invoke("sweep-R", *SWIMMER, "--R", "0.5:2:3", "--out", "out", "--name", "run", "-q")
    assert result.exit_code == 0, result.output
    return tmp_path / "out"


# ----------------------------------------------------------------------------- workers


@linux_only
@pytest.mark.slow
def test_jobs_are_capped_at_the_usable_cores(tmp_path):
    cores = len(os.sched_getaffinity(0))
    process = start(tmp_path, [*exact_sweep(8192), "--jobs", "64"])  # 8 chunks
    seen: set[int] = set()
    while process.poll() is None:
        seen.update(children(process.pid))
        time.sleep(0.01)
    stderr = finish(process, 60)
    assert process.returncode == 0, stderr
    note = re.search(r"--jobs 64: running (\d+) worker process\(es\) \((.*)\)", stderr)
    assert note, stderr
    workers = int(note.group(1))
    assert workers == min(cores, 8)
    assert ("usable core" if cores < 8 else "8 chunk") in note.group(2)
    # with one core the chunks run in this process; otherwise exactly the planned workers
    assert len(seen) == (workers if workers > 1 else 0) <= cores


@linux_only
@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_no_worker_outlives_its_parent(tmp_path, signum):
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one usable core: --jobs 2 runs in one process")
    process = start(tmp_path, [*exact_sweep(61440), "--jobs", "2"])
    deadline = time.monotonic() + 60
    workers: dict[int, int] = {}
    while len(workers) < 2 and time.monotonic() < deadline and process.poll() is None:
        workers = children(process.pid)
        time.sleep(0.01)
    assert len(workers) == 2, "the workers did not start"
    time.sleep(0.3)  # the workers are computing
    process.send_signal(signum)
    process.wait(timeout=30)  # not communicate(): orphans would hold its pipes open
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(alive(*w) for w in workers.items()):
        time.sleep(0.05)
    survivors = [pid for pid, started in workers.items() if alive(pid, started)]
    for pid in survivors:  # leave no orphan behind, even when failing
        os.kill(pid, signal.SIGKILL)
    _, stderr = process.communicate(timeout=30)
    assert survivors == [], f"workers {survivors} outlived their parent by 5 s"
    if signum == signal.SIGTERM:
        assert process.returncode == 143, stderr
        assert "interrupted by SIGTERM; earlier outputs are unchanged" in stderr
        assert "Traceback" not in stderr
    else:
        assert process.returncode == -signal.SIGKILL
    assert not (tmp_path / "out").exists()  # nothing was staged yet


def fail_or_sleep(i):
    """Chunk 0 fails at once; the others would compute for 30 s."""
    if i[0] == 0:
        raise ZeroDivisionError("chunk 0 failed")
    time.sleep(30)
    return {"i": i}


@linux_only
def test_a_stopped_pool_leaves_no_thread_or_worker_behind():
    """An error in one chunk stops the pool at once: its workers are ended (not left to
    finish their chunks) and its manager thread is joined before evaluate returns (CI saw
    "OSError: Bad file descriptor" when that thread outlived the stop)."""
    before = set(threading.enumerate())
    began = time.monotonic()
    with pytest.raises(ZeroDivisionError, match="chunk 0 failed"):
        chunks.evaluate(fail_or_sleep, {"i": np.arange(6.0)}, chunk_size=1, jobs=2)
    assert time.monotonic() - began < 20
    assert set(threading.enumerate()) <= before
    assert children(os.getpid()) == {}


def first_or_sleep(i):
    """Chunk 0 is done at once; the others would compute for 30 s."""
    if i[0] != 0:
        time.sleep(30)
    return {"i": i}


@linux_only
def test_a_signal_stops_the_pool_at_once_then_takes_effect():
    """A signal while the pool runs is held (a handler raising inside the pool's own code,
    a submit or a wait holding the futures' locks, could leave a lock held and the stop
    hanging on it): the loop sees it, the workers are ended without finishing their chunks,
    and the signal takes effect once the pool is shut down."""
    def signal_after_the_first_chunk(points):
        os.kill(os.getpid(), signal.SIGTERM)

    before = set(threading.enumerate())
    began = time.monotonic()
    with default_signals(), pytest.raises(signals.Interrupted) as caught:
        with signals.interruptible():
            chunks.evaluate(first_or_sleep, {"i": np.arange(6.0)}, chunk_size=1, jobs=2,
                            progress=signal_after_the_first_chunk)
    assert caught.value.exit_code == 143
    assert time.monotonic() - began < 20
    assert set(threading.enumerate()) <= before
    assert children(os.getpid()) == {}


def test_plan_workers_caps_and_says_why(monkeypatch):
    monkeypatch.setattr(chunks, "usable_cores", lambda: 4)
    gib = 2**30
    assert chunks.plan_workers(3, 10, 0, budget=64 * gib) == (3, None)
    workers, note = chunks.plan_workers(64, 10, 0, budget=64 * gib)
    assert workers == 4 and note == "--jobs 64: running 4 worker process(es) (4 usable core(s))"
    workers, note = chunks.plan_workers(64, 3, 0, budget=64 * gib)
    assert workers == 3 and "the work is 3 chunk(s)" in note
    # two 1 GiB chunks (and the workers' own memory) fit in a 3 GiB budget, not three
    workers, note = chunks.plan_workers(64, 10, gib, budget=3 * gib)
    assert workers == 2 and "each needs about 1.34 GB of the 3.22 GB this run may use" in note


def test_evaluate_notifies_and_gives_the_same_result(monkeypatch):
    monkeypatch.setattr(chunks, "usable_cores", lambda: 1)
    notes = []
    columns = {"xi": 0.5, "delta": 3.5, "eps": 2.0, "R": np.logspace(-1, 1, 300)}
    out = chunks.evaluate(velocity_chunk, columns, chunk_size=64, jobs=8,
                          notify=notes.append)
    assert notes == ["--jobs 8: running 1 worker process(es) (1 usable core(s))"]
    np.testing.assert_array_equal(out["V"], velocity_chunk(**columns)["V"])
    with pytest.warns(chunks.ResourceNote, match="--jobs 8: running 1"):
        chunks.evaluate(velocity_chunk, columns, chunk_size=64, jobs=8)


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
    assert "interrupted by SIGHUP; earlier outputs are unchanged" in stderr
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
    assert "interrupted by SIGTERM; the outputs were written: out/run.csv" in result.output
    case = tomllib.loads((earlier / "run.case.toml").read_text())
    table = pd.read_csv(earlier / "run.csv")
    assert case["swimmer"]["eps"] == 1.5 and set(table["eps"]) == {1.5}  # all new
    assert hidden(earlier) == []


def test_interruptible_leaves_ignored_and_foreign_handlers_alone():
    def mine(signum, frame):
        pass

    # SIGINT as in an interactive run, whatever this process inherited (the test sets it)
    with default_signals():
        signal.signal(signal.SIGHUP, signal.SIG_IGN)  # default_signals puts them back
        signal.signal(signal.SIGTERM, mine)
        with signals.interruptible():
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN  # nohup stays nohup
            assert signal.getsignal(signal.SIGTERM) is mine
            assert signal.getsignal(signal.SIGINT) not in (signal.default_int_handler,
                                                           signal.SIG_DFL)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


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


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EACCES])
def test_a_file_that_cannot_be_written_is_a_user_error(earlier, monkeypatch, code):
    """Disk full, or a directory that refuses a new file though access() allowed it (root
    on a read-only mount, /sys): exit 2 naming the file, earlier outputs unchanged, no
    temporary file left."""
    before = snapshot(earlier)

    def full(self, path, *args, **kwargs):
        raise OSError(code, os.strerror(code), str(path))

    monkeypatch.setattr(pd.DataFrame, "to_csv", full)
    result = invoke("sweep-R", *SWIMMER[:4], "--eps", "1.5", "--R", "0.5:2:3", "--out", "out",
                    "--name", "run")
    assert result.exit_code == 2, result.output
    line = error_line(result)
    assert "out/run.csv" in line and os.strerror(code) in line and "unchanged" in line
    assert snapshot(earlier) == before
    assert hidden(earlier) == []


def test_a_run_removes_the_files_its_name_had_from_an_earlier_run(tmp_path, monkeypatch):
    """A figure drawn by the earlier run of a name and not by this one goes (its CSV would
    lie beside it); files of other names, and files no run wrote, stay."""
    monkeypatch.chdir(tmp_path)
    grid = ["power", "--R-a", "0.1,1", "--S-a", "1,2", "--out", "p", "-q"]
    assert invoke(*grid).exit_code == 0
    assert invoke(*grid, "--name", "other").exit_code == 0
    (tmp_path / "p" / "power-notes.txt").write_text("mine")
    assert {"power.png", "power-surface.png"} <= set(os.listdir(tmp_path / "p"))
    one = invoke("power", "--R-a", "1", "--S-a", "1", "--out", "p")
    assert one.exit_code == 0 and "no figure" in one.stderr
    assert sorted(os.listdir(tmp_path / "p")) == [
        "other-surface.png", "other.case.toml", "other.csv", "other.png", "power-notes.txt",
        "power.case.toml", "power.csv"]
    assert len(pd.read_csv(tmp_path / "p" / "power.csv")) == 2  # both methods at one point
    # --no-figure likewise; a run that fails removes nothing
    assert invoke(*grid).exit_code == 0
    monkeypatch.setattr(pd.DataFrame, "to_csv", lambda *a, **k: (_ for _ in ()).throw(
        OSError(errno.ENOSPC, "No space left on device")))
    assert invoke(*grid[:-1], "--no-figure").exit_code == 2
    assert "power.png" in os.listdir(tmp_path / "p")
    monkeypatch.undo()
    monkeypatch.chdir(tmp_path)
    assert invoke(*grid, "--no-figure").exit_code == 0
    assert "power.png" not in os.listdir(tmp_path / "p")
    assert hidden(tmp_path / "p") == []


def test_an_earlier_runs_list_never_takes_another_runs_file(tmp_path, monkeypatch):
    """A copied case file lists another name's files, and a name's figure may since have
    been written by a run of another name (``x-surface``): neither is removed."""
    monkeypatch.chdir(tmp_path)
    assert invoke("relaxation", "--out", "c", "--name", "fig01", "-q").exit_code == 0
    (tmp_path / "c" / "mine.case.toml").write_bytes(
        (tmp_path / "c" / "fig01.case.toml").read_bytes())
    assert invoke("relaxation", "c/mine.case.toml", "--name", "mine", "--no-figure",
                  "--out", "c", "-q").exit_code == 0
    assert {"fig01.png", "fig01.csv", "fig01.case.toml"} <= set(os.listdir(tmp_path / "c"))
    assert invoke("power", "--R-a", "0.1,1", "--S-a", "1,2", "--out", "p", "--name", "x",
                  "-q").exit_code == 0
    assert invoke("relaxation", "--out", "p", "--name", "x-surface", "-q").exit_code == 0
    assert invoke("power", "--R-a", "1", "--S-a", "1", "--out", "p", "--name", "x",
                  "-q").exit_code == 0
    assert sorted(os.listdir(tmp_path / "p")) == [
        "x-surface.case.toml", "x-surface.csv", "x-surface.png", "x.case.toml", "x.csv"]


def test_the_same_run_writes_the_same_case_file(tmp_path, monkeypatch):
    """The file list holds names, not inodes or times: committed outputs stay byte-identical
    when regenerated."""
    monkeypatch.chdir(tmp_path)
    for out in ("a", "b"):
        assert invoke("power", "--R-a", "0.1,1", "--S-a", "1,2", "--out", out, "--name", "x",
                      "-q").exit_code == 0
    first = (tmp_path / "a" / "x.case.toml").read_text()
    assert first.startswith(output.MANIFEST_PREFIX) and '"x.png"' in first
    assert first.replace('"a"', '"b"') == (tmp_path / "b" / "x.case.toml").read_text()


@linux_only
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_signal_whose_exception_python_swallowed_still_stops_the_run(tmp_path):
    """Python ignores an exception raised in a weakref callback (or a destructor, or an
    import's lock callback: seen once as a SIGHUP run that exited 0). The signal is kept:
    nothing is committed after it, and the run ends with its exit code."""
    import weakref

    class Thing:
        pass

    def deliver(_):  # what the signal handler does when the signal lands in the callback
        signal.getsignal(signal.SIGHUP)(signal.SIGHUP, None)

    directory = tmp_path / "out"
    # SIGHUP arrives ignored under nohup, and interruptible() leaves an ignored signal alone
    with default_signals(), pytest.raises(signals.Interrupted) as caught:
        with signals.interruptible(), output.staged_output(directory) as out:
            out.write_text("run.csv", "x\n")
            thing = Thing()
            reference = weakref.ref(thing, deliver)
            del thing  # the callback's Interrupted is ignored by Python (and not printed)
            assert reference() is None
    assert caught.value.exit_code == 129
    assert not directory.exists()  # the run made it, and leaves nothing: not even it


def test_a_swallowed_signal_prints_no_traceback():
    """Outside pytest (which hooks unraisable exceptions itself): the swallowed Interrupted
    is not printed as 'Exception ignored ... Traceback'; the run still ends with its code."""
    code = textwrap.dedent("""
        import signal, sys, weakref
        from twosphere_cli import signals
        class Thing:
            pass
        def deliver(_):
            signal.getsignal(signal.SIGHUP)(signal.SIGHUP, None)
        try:
            with signals.interruptible():
                thing = Thing()
                reference = weakref.ref(thing, deliver)
                del thing
        except signals.Interrupted as error:
            sys.exit(error.exit_code)
        """)
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               cwd=ROOT, preexec_fn=default_signals_in_child, timeout=60)
    assert completed.returncode == 129, completed.stderr
    assert "Traceback" not in completed.stderr and "Exception ignored" not in completed.stderr


def test_a_commit_that_fails_half_way_puts_the_earlier_files_back(earlier, monkeypatch):
    before = snapshot(earlier)
    real = os.replace

    def replace(source, target, *args, **kwargs):
        # the last of the three new files, not a backup put back
        if pathlib.Path(target).name == "run.case.toml" and not str(source).endswith(".old.tmp"):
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
        with pytest.raises(output.OutputBusy, match="another run is writing into"):
            staged.commit()
        assert 0.2 <= time.monotonic() - began < 5
    assert list(tmp_path.iterdir()) == []  # nothing written, no lock file


# ----------------------------------------------------------------------------- dask


@pytest.mark.slow
def test_a_scheduler_that_is_not_dask_fails_fast_with_one_line(tmp_path):
    pytest.importorskip("distributed")

    class Quiet(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    address = f"tcp://127.0.0.1:{server.server_address[1]}"
    try:
        began = time.monotonic()
        # Dask's connect timeout shortened through its config (the next test checks the
        # default, 10 s): the run must still end at that timeout, not minutes later
        process = start(tmp_path, ["velocity", *SWIMMER, "--R", "1", "--scheduler", address],
                        env={"DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "2s"})
        stderr = finish(process, 60)
        elapsed = time.monotonic() - began
    finally:
        server.shutdown()
        server.server_close()
    assert process.returncode == 1, stderr
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and address in lines[0] and "Traceback" not in stderr, stderr
    assert "within 2 s" in lines[0], lines[0]
    assert elapsed < 30, f"took {elapsed:.1f} s"


def test_the_scheduler_wait_is_ten_seconds_or_dasks_shorter_timeout():
    dask = pytest.importorskip("dask")
    pytest.importorskip("distributed")
    with dask.config.set({"distributed.comm.timeouts.connect": "30s"}):  # Dask's default
        assert chunks._connect_timeout() == chunks.CONNECT_TIMEOUT == 10.0
    with dask.config.set({"distributed.comm.timeouts.connect": "2500ms"}):
        assert chunks._connect_timeout() == 2.5


@pytest.mark.parametrize("address,needle", [
    ("http://127.0.0.1:8786", "unknown scheme 'http://'"),
    ("tcp://host:99999", "port '99999'"),
    ("tcp://", "is not a Dask scheduler address"),
])
def test_a_malformed_scheduler_address_is_a_user_error(tmp_path, monkeypatch, address, needle):
    pytest.importorskip("distributed")
    monkeypatch.chdir(tmp_path)
    result = invoke("velocity", *SWIMMER, "--R", "1", "--scheduler", address)
    assert result.exit_code == 2, result.output
    line = error_line(result)
    assert "--scheduler" in line and needle in line


def test_a_scheduler_that_is_down_is_said_at_once(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    import socket

    with socket.socket() as probe:  # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    monkeypatch.chdir(tmp_path)
    began = time.monotonic()
    result = invoke("velocity", *SWIMMER, "--R", "1", "--scheduler", f"127.0.0.1:{port}")
    assert result.exit_code == 1, result.output
    line = error_line(result)
    assert f"tcp://127.0.0.1:{port}" in line and "refused" in line
    assert time.monotonic() - began < 5


def test_a_dask_scheduler_over_tcp_passes_the_probe():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp://", dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://")
        out = chunks.evaluate(velocity_chunk, {"xi": 0.5, "delta": 3.5, "eps": 2.0,
                                                      "R": np.logspace(-1, 1, 50)},
                              chunk_size=16, scheduler=address)
    np.testing.assert_array_equal(out["V"], velocity_chunk(
        xi=0.5, delta=3.5, eps=2.0, R=np.logspace(-1, 1, 50))["V"])


# ----------------------------------------------------------------------------- memory


def test_a_point_that_cannot_fit_is_refused_naming_the_flag(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(chunks, "memory_budget", lambda: 5 * 10**6)  # a small machine
    result = invoke("velocity", *SWIMMER, "--R", "1", "--method", "harmonics",
                    "--harmonics", "200")
    assert result.exit_code == 2, result.output
    line = error_line(result)
    assert "--harmonics 200 needs about 10.4 MB" in line and "(5 MB" in line
    fits = int(re.search(r"use --harmonics (\d+) or less", line).group(1))
    assert HarmonicBalance(harmonics=fits).bytes_per_point() <= 5 * 10**6 < \
        HarmonicBalance(harmonics=fits + 1).bytes_per_point()
    assert not (tmp_path / "outputs").exists()
    largest = HarmonicBalance(harmonics=256)
    with pytest.raises(chunks.MemoryLimitError, match="--harmonics 256 needs about 16.9 MB"):
        chunks.evaluate(velocity_chunk, {"xi": 0.5, "delta": 3.5, "eps": 2.0, "R": 1.0},
                        options={"method": largest}, point_bytes=largest.bytes_per_point(),
                        memory=10**7, what="--method harmonics with --harmonics 256")
    with pytest.raises(chunks.MemoryLimitError, match="chunks of 65,536 points.*smaller chunks"):
        chunks.check_memory(256, points=65536, budget=2**20)
    assert chunks.check_memory(256, points=1024, budget=2**20) == 2**18


def chunk_size(method) -> int:
    return chunks.chunk_size_for(method.bytes_per_point(), method.max_chunk_points)


def test_chunks_are_bounded_by_memory_not_by_points():
    for order in (1, 8, 50, 200, 256):
        method = HarmonicBalance(harmonics=order)
        assert chunk_size(method) == 1 or \
            chunk_size(method) * method.bytes_per_point() <= chunks.CHUNK_BYTES
    assert chunk_size(HarmonicBalance(harmonics=8)) == 2048  # as before: same chunks
    assert chunk_size(HarmonicBalance(harmonics=256)) == 2  # 16.9 MB a point
    assert chunk_size(FirstHarmonic()) == 65536
    assert chunk_size(ExactPeriodic()) == 1024


MEASURE = """
import resource, sys, numpy as np
from threadpoolctl import threadpool_limits
from twosphere_cli.studies.sweeps import velocity_chunk
threadpool_limits(limits=1, user_api="blas")  # quick on a busy machine
method, order, points = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
small = dict(xi=0.5, delta=3.5, eps=2.0, R=np.ones(1))
# only the harmonics method takes an order
def options(order):
    return {"harmonics": order} if method == "harmonics" else {}
velocity_chunk(**small, method=method, **options(2))  # imports and caches
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
# touching spheres (eps = delta - 1 - xi): the exact method refines them the most
velocity_chunk(xi=0.5, delta=3.5, eps=2.0, R=np.logspace(-2, 2, points), method=method,
               **options(order))
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - before)
"""


@pytest.mark.skipif(sys.platform != "linux", reason="ru_maxrss in KiB (Linux)")
@pytest.mark.parametrize("method,order", [("harmonics", 250), ("harmonics", 8),
                                          ("exact", 8), ("first-harmonic", 8)])
def test_bytes_per_point_bounds_the_measured_peak(method, order):
    """The estimate is an upper bound of a chunk's peak memory: adapt the method's
    ``bytes_per_point`` when a solver changes its arrays."""
    solver = resolve_method(method, **({"harmonics": order} if method == "harmonics" else {}))
    points = chunk_size(solver)
    peak = int(subprocess.run([sys.executable, "-c", MEASURE, method, str(order), str(points)],
                              capture_output=True, text=True, check=True,
                              env={**os.environ, "PYTHONPATH": str(ROOT)}).stdout)
    estimate = points * solver.bytes_per_point()
    assert peak <= estimate + 16 * 2**20, (peak, estimate)


def test_chunks_follow_method_options_as_the_cli_passes_them(monkeypatch):
    """The CLI's evaluator sizes chunks and checks memory by the method with its options
    (velocity_table passes them as method_options), not by the method's defaults."""
    seen = []
    original = chunks.check_memory

    def spy(point_bytes, points=1, budget=None, what=""):
        seen.append((point_bytes, points))
        return original(point_bytes, points, budget, what)

    monkeypatch.setattr(chunks, "check_memory", spy)
    points = {"xi": 0.5, "delta": 3.5, "eps": 2.0, "R": np.logspace(-1, 1, 6)}
    evaluate = cli.evaluator({"jobs": 1, "quiet": True})
    nested = evaluate(model="oseen-dipole", method="harmonics",
                      method_options={"harmonics": 200}, **points)
    method = HarmonicBalance(harmonics=200)
    assert seen[-1] == (method.bytes_per_point(), chunk_size(method)) and chunk_size(method) == 4
    direct = velocity_chunk(**points, method="harmonics", harmonics=200)
    np.testing.assert_array_equal(nested["V"], direct["V"])


def test_a_file_system_that_cannot_lock_is_one_error_not_a_loop(tmp_path, monkeypatch):
    import errno
    import fcntl

    from twosphere_cli import output

    calls = []

    def no_locks(handle, operation):
        calls.append(operation)
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(fcntl, "flock", no_locks)
    with pytest.raises(output.OutputError, match="cannot lock the output directory"):
        with output._directory_lock(tmp_path):
            pass
    assert len(calls) == 2  # the directory, then the lock file, once
