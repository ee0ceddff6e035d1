"""``twosphere reproduce``: run every shipped case, then report every published number.

Each case is run and written as ``twosphere COMMAND CASE --out DIR`` would; a study shared
by several figures (Figs. 8-10) is computed once.  The report is written last: an
interrupt keeps the cases written, and no report.  ``jobs > 1`` runs the studies on
spawned workers, each writing its cases; a stop ends them by SIGTERM, which a worker turns
into a clean stop (a case being written is discarded).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pathlib
import signal
import time
import warnings
from importlib import resources
from typing import Any, Callable, NamedTuple, Optional, Sequence

import numpy as np

from . import __version__, cases, chunks, runs
from .cases import CaseError
from .output import staged_output, write_result
from .signals import interruptible
from .studies.reproduction import (navier_stokes_summary, reproduction_markdown,
                                   reproduction_table, summary_line)

__all__ = ["shipped_cases", "find_case", "case_paths", "reproduce", "Reproduction",
           "batch_run"]


@contextlib.contextmanager
def batch_run():
    """Around a run: figures without a window, signals a clean stop, numpy's warnings
    silenced (the notes say what is wrong)."""
    import matplotlib  # here, not at import: start-up time

    matplotlib.use("Agg")
    with interruptible(), warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def shipped_cases() -> dict[str, pathlib.Path]:
    """Every shipped case file by name (``fig01``, ``table1``, ...): the installed
    package's, else the repository's ``cases/``."""
    try:
        directory = resources.files("twosphere_cli.paper_cases")
        if not any(entry.name.endswith(".toml") for entry in directory.iterdir()):
            raise TypeError
    except (ModuleNotFoundError, TypeError):  # a source tree, or an editable install
        directory = pathlib.Path(__file__).resolve().parents[1] / "cases"
    return {entry.name[:-5]: pathlib.Path(str(entry)) for entry in sorted(
        directory.iterdir(), key=lambda e: e.name) if entry.name.endswith(".toml")}


def find_case(argument):
    """A case argument as a path: an existing file, else a shipped case of that name
    (``fig05``), else the argument as given (its reading then says what is wrong)."""
    if argument is None or os.path.exists(argument):  # False for a name the system refuses
        return argument
    return shipped_cases().get(str(argument), argument)


def case_paths(only: Optional[str] = None) -> list[pathlib.Path]:
    """Case files by name, optionally a comma-separated subset (``"fig05,table1"``)."""
    found = shipped_cases()
    if only is None:
        return list(found.values())
    wanted = list(dict.fromkeys(name.strip() for name in only.split(",")))  # each case once
    if "" in wanted:
        raise CaseError(f"--only {only!r}: an empty case name; give comma-separated names, "
                        f"e.g. fig05,table1 (known: {', '.join(found)})")
    unknown = [name for name in wanted if name not in found]
    if unknown:
        raise CaseError(f"--only: unknown case(s) {', '.join(unknown)}; "
                        f"known: {', '.join(found)}")
    return [found[name] for name in wanted]


class Reproduction(NamedTuple):
    """The report table, its summary line and how many published values differ without a
    documented note."""

    report: Any
    summary: str
    failures: int


def reproduce(out_dir, *, only: Optional[str] = None,
              log: Optional[Callable[[str], None]] = None,
              style: Optional[str] = None, jobs: int = 1,
              progress: Optional[Callable[[str, float], None]] = None,
              announce: Optional[Callable[[str], None]] = None,
              figure_formats: Optional[Sequence[str]] = None) -> Reproduction:
    """Run the shipped cases (``only``: comma-separated names) into ``out_dir``, then write
    the published-values report.

    ``log`` gets one line per finished case; ``style`` and ``figure_formats`` replace every
    drawing case's own; ``jobs`` worker processes, capped by
    :func:`~twosphere_cli.chunks.plan_workers`; ``progress(label, fraction)`` of the long
    steps (in this process only); ``announce`` gets ``"[3/21] fig05: sweep-R ..."`` as each
    case starts (with ``jobs > 1``: ``"[3/21] cases done"`` as each study ends).
    """
    start = time.perf_counter()
    paths = case_paths(only)
    studies: dict[str, list] = {}  # every case resolved (checked) before any is computed
    for path in paths:
        command = cases.command_of(path)
        given = {"output": {"dir": str(out_dir)}}
        case = cases.resolve(command, path, given, version=__version__)
        if figure_formats and case.output.figure:  # a case without figures takes no formats
            given["output"]["figure_formats"] = list(figure_formats)
            case = cases.resolve(command, path, given, version=__version__)
        if style is not None:  # the style located and checked (each time: the same file)
            case = case.restyled(style)
        studies.setdefault(case.study_key(), []).append((path.stem, command, case))
    groups = list(studies.values())
    workers, note = chunks.plan_workers(jobs, len(groups)) if jobs > 1 else (1, None)
    if note and log:
        log(note)
    total, done, started = len(paths), [0], [0]

    def finished(_, lines):
        for line in lines if log else ():
            log(line)
        done[0] += len(lines)
        if announce and workers > 1:
            announce(f"[{done[0]}/{total}] cases done")

    def starting(name, command):
        started[0] += 1
        if announce:
            announce(f"[{started[0]}/{total}] {name}: {command} ...")

    if workers > 1:
        # spawned: a forked worker would inherit this process's signal guard
        chunks.run_in_processes(
            lambda i: (_worker_run, groups[i]), finished, len(groups), workers,
            context=multiprocessing.get_context("spawn"),
            stop_signal=signal.SIGTERM,
            broken="a worker process of reproduce --jobs ended abruptly (killed, e.g. by the "
            "out-of-memory killer); the cases it had written are kept; try fewer --jobs")
    else:
        for group in groups:
            finished(None, run_cases(group, starting=starting, progress=progress))
    report = reproduction_table()
    with staged_output(out_dir) as out:
        out.write_csv("reproduction.csv", report)
        out.write_text("reproduction.md", reproduction_markdown(report, navier_stokes_summary()))
    if log:
        log(f"reproduce: done in {time.perf_counter() - start:.1f} s, outputs in {out_dir}")
    return Reproduction(report, summary_line(report), int((report["status"] == "differs").sum()))


def run_cases(group, starting=None, progress=None) -> list[str]:
    """Run and write ``[(name, command, case), ...]``, sharing one study cache; returns one
    log line per case.  ``starting(name, command)`` before each case."""
    cache: dict = {}
    lines = []
    for name, command, case in group:
        if starting is not None:
            starting(name, command)
        began = time.perf_counter()
        write_result(case, runs.run(case, cache=cache, progress=progress), progress=progress)
        lines.append(f"{name}: {command} ({time.perf_counter() - began:.1f} s)")
    return lines


def _worker_run(group) -> list[str]:
    """:func:`run_cases` in a worker, as the parent runs it (:func:`batch_run`)."""
    try:
        with batch_run():
            return run_cases(group)
    except KeyboardInterrupt as stop:  # SIGTERM (a case being written is discarded): the
        os._exit(getattr(stop, "exit_code", 1))  # worker ends, it takes no further work
