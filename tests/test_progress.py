"""Issue 23, item 2: progress on anything long, on a terminal only, on stderr.

The command runs in a child process whose stderr is a pseudo-terminal (``os.openpty``): what
it draws there is read as it comes, so a bar seen before the final "wrote ..." line was
drawn while the run went on.  Piped, stdout and stderr carry no progress.
"""

from __future__ import annotations

import os
import select
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from twosphere_cli.output import WRITE_CHUNK_ROWS, staged_output

OPTIMIZE = ["optimize", "--delta", "2.5:10:20", "--method", "exact", "--no-figure"]
BAR = "optimum xi, exact"


def _command(args, out) -> list[str]:
    return [sys.executable, "-m", "twosphere_cli", *map(str, args), "--out", str(out)]


def _on_a_terminal(args, out, timeout: float = 300.0) -> tuple[str, str, int]:
    """Run with stderr on a pseudo-terminal: ``(stderr as drawn, stdout, exit code)``; both
    are read as they come (a full stdout pipe would stall the child)."""
    master, slave = os.openpty()
    process = subprocess.Popen(_command(args, out), stdin=subprocess.DEVNULL,
                               stdout=subprocess.PIPE, stderr=slave, close_fds=True)
    os.close(slave)
    stdout = process.stdout.fileno()
    read = {master: b"", stdout: b""}
    still_open = {master, stdout}
    deadline = time.monotonic() + timeout
    try:
        while still_open and time.monotonic() < deadline:
            ready, _, _ = select.select(sorted(still_open), [], [], 1.0)
            for fd in ready:
                try:
                    data = os.read(fd, 65536)
                except OSError:  # EIO: the child closed its end of the terminal
                    data = b""
                if data:
                    read[fd] += data
                else:
                    still_open.discard(fd)
        process.wait(timeout=max(1.0, deadline - time.monotonic()))
    finally:
        os.close(master)
        if process.poll() is None:
            process.kill()
            process.wait()
        process.stdout.close()
    return read[master].decode("utf-8", "replace"), read[stdout].decode(), process.returncode


def _piped(args, out) -> subprocess.CompletedProcess:
    return subprocess.run(_command(args, out), stdin=subprocess.DEVNULL, capture_output=True,
                          text=True, timeout=300)


def test_optimize_shows_progress_on_a_terminal_before_it_ends(tmp_path):
    """The check of the issue: `optimize --delta 2.5:10:20 --method exact` on a pty."""
    stderr, stdout, code = _on_a_terminal(OPTIMIZE, tmp_path)
    assert code == 0, stderr
    assert BAR in stderr and "%" in stderr
    ends = stderr.index("wrote ")
    shown = [stderr.find(f"{percent:>4}%") for percent in (0, 100)]
    assert 0 <= shown[0] < shown[1] < ends  # drawn from 0 % on, before the run ended
    # steps in between, each a redraw of the bar on its line
    steps = {int(part.split("%")[0].split()[-1]) for part in stderr.split("\r")
             if BAR in part and "%" in part}
    assert len(steps - {0, 100}) >= 3, steps
    assert BAR not in stdout
    assert len(pd.read_csv(tmp_path / "optimize-xi.csv")) == 20


def test_optimize_piped_carries_no_progress(tmp_path):
    result = _piped(OPTIMIZE, tmp_path)
    assert result.returncode == 0, result.stderr
    for stream in (result.stdout, result.stderr):
        assert BAR not in stream and "\r" not in stream and "%" not in stream
    assert result.stderr.splitlines() == [
        f"wrote {tmp_path / 'optimize-xi.csv'}, {tmp_path / 'optimize-xi.case.toml'}"]


def test_reproduce_says_each_case_as_it_starts_on_a_terminal_only(tmp_path):
    # two cheap cases of two commands (table1: 0.1 s; fig08, an optimize, cost seconds)
    args = ["reproduce", "--only", "fig01,table1"]
    stderr, _, code = _on_a_terminal(args, tmp_path / "t")
    assert code == 0, stderr
    lines = [line.strip("\r") for line in stderr.replace("\r\n", "\n").split("\n")]
    start = lines.index("[1/2] fig01: relaxation ...")
    assert lines.index("[2/2] table1: power ...") > start
    assert any(line.startswith("fig01: relaxation (") for line in lines[start:])
    piped = _piped(args, tmp_path / "p")
    assert piped.returncode == 0, piped.stderr
    assert "[1/2]" not in piped.stderr and "\r" not in piped.stderr
    assert any(line.startswith("fig01: relaxation (") for line in piped.stderr.splitlines())


def test_a_large_csv_is_written_in_steps_with_the_same_bytes(tmp_path):
    rows = 2 * WRITE_CHUNK_ROWS + 1
    rng = np.random.default_rng(0)
    table = pd.DataFrame({"R": rng.random(rows), "status": rng.choice([0, 1, 65], rows),
                          "note": ""})
    seen = []
    with staged_output(tmp_path) as out:
        out.write_csv("whole.csv", table)
        out.write_csv("steps.csv", table, lambda label, fraction: seen.append((label, fraction)))
    assert (tmp_path / "whole.csv").read_bytes() == (tmp_path / "steps.csv").read_bytes()
    assert [label for label, _ in seen] == ["writing steps.csv"] * 3
    assert [fraction for _, fraction in seen] == pytest.approx(
        [WRITE_CHUNK_ROWS / rows, 2 * WRITE_CHUNK_ROWS / rows, 1.0])
    written = pd.read_csv(tmp_path / "steps.csv")
    assert set(written["status"]) == {"OK", "NOT_CONVERGED", "NOT_CONVERGED|AT_EDGE"}
