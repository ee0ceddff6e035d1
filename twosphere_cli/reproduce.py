"""``twosphere reproduce``: run every shipped case, then report every published number.

The report (``reproduction.md``) ends with the measured, unpublished comparison of the
models with the shipped Navier-Stokes data (:func:`twosphere_cli.studies.reproduction.navier_stokes_summary`).

The case files (``cases/*.toml`` in the repository, ``twosphere_cli.paper_cases`` once
installed) each name their subcommand; each is resolved, run and written exactly as
``twosphere COMMAND CASE --out DIR`` would (:func:`twosphere_cli.cases.resolve`,
:func:`twosphere_cli.runs.run`, :func:`twosphere_cli.output.write_result`), so a figure is
always regenerated from its case file.  Studies shared by several figures (e.g. Figs. 8-10)
are computed once, through a cache local to one call of :func:`reproduce`.

An interrupt (Ctrl-C, SIGTERM) stops the whole run: the cases already written stay, the
report is not written.

``jobs > 1`` runs the cases in worker processes (:class:`concurrent.futures.
ProcessPoolExecutor`, public API only), the cases of one study (same
:meth:`~twosphere_cli.cases.Case.study_key`) together in one worker, each written by its
worker exactly as one job writes it (the same bytes: each case's result depends only on its
case file).  Every case is still written all or nothing; the report is written last, by
this process, once every case is.  An interrupt stops the workers with SIGTERM: a case
being written is then discarded (its stage removed, earlier outputs unchanged), and this
process returns only once every worker has ended.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import pathlib
import signal
import time
import warnings
from importlib import resources
from typing import Callable, Optional, Sequence

from . import __version__, cases, chunks, runs
from .cases import CaseError
from .errors import ComputationError
from .output import staged_output, write_result
from .studies.reproduction import (navier_stokes_summary, reproduction_markdown, reproduction_table,
                     summary_line)

__all__ = ["case_directory", "shipped_cases", "find_case", "case_paths", "reproduce",
           "Reproduction"]


def case_directory():
    """The shipped case files (installed package), else the repository's ``cases/``."""
    try:
        directory = resources.files("twosphere_cli.paper_cases")
        if any(entry.name.endswith(".toml") for entry in directory.iterdir()):
            return directory
    except (ModuleNotFoundError, TypeError):  # a source tree, or an editable install
        pass
    return pathlib.Path(__file__).resolve().parents[1] / "cases"


def shipped_cases() -> dict[str, pathlib.Path]:
    """Every shipped case file by name: ``fig01`` ... ``fig13``, ``table1``, and the
    Navier-Stokes and extension cases (``navier-stokes``, ``extension-fig05``, ...)."""
    directory = case_directory()
    return {entry.name[:-5]: pathlib.Path(str(entry)) for entry in sorted(
        directory.iterdir(), key=lambda e: e.name) if entry.name.endswith(".toml")}


def find_case(argument):
    """A case argument as a path: an existing file, else a shipped case of that name (``fig05``),
    else the argument as given (its reading then says what is wrong)."""
    try:
        if argument is None or pathlib.Path(argument).exists():
            return argument
    except (OSError, ValueError):  # a name too long for the file system: reading says so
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


class Reproduction:
    """The outcome of :func:`reproduce`: the report table and its summary."""

    def __init__(self, report):
        self.report = report

    @property
    def failures(self) -> int:
        """Published values that differ without a documented note."""
        return int((self.report["status"] == "differs").sum())

    @property
    def summary(self) -> str:
        return summary_line(self.report)


def reproduce(out_dir, *, only: Optional[str] = None,
              log: Optional[Callable[[str], None]] = None,
              style: Optional[str] = None, jobs: int = 1,
              progress: Optional[Callable[[str, float], None]] = None,
              announce: Optional[Callable[[str], None]] = None,
              figure_formats: Optional[Sequence[str]] = None) -> Reproduction:
    """Run the shipped cases into ``out_dir`` and write the published-values report.

    Parameters
    ----------
    out_dir : path-like
    only : str, optional
        Comma-separated case names.
    log : callable, optional
        Called with one line per finished case.
    style : str, optional
        The figure style of every case that draws, instead of its ``figure.style``.
    jobs : int
        Worker processes for the cases (1: all in this process); capped by
        :func:`twosphere_cli.chunks.plan_workers` at the usable cores and the studies.
    progress : callable, optional
        ``progress(label, fraction)`` of a case's long searches and writes (in this
        process only).
    announce : callable, optional
        Called with ``"[3/21] fig05: sweep-R ..."`` as each case starts (with ``jobs > 1``:
        ``"[3/21] cases done"`` as each study ends in its worker).
    figure_formats : sequence of str, optional
        The formats of every figure (``png``, ``pdf``, ``svg``), instead of each case's
        ``output.figure_formats``; the case files written record them.
    """
    start = time.perf_counter()
    paths = case_paths(only)
    if style is not None:  # refused before anything is computed; a file found from anywhere
        style = cases.locate_style(style)
        cases.check_style(style)
    studies: dict[str, list] = {}  # every case resolved (checked) before any is computed
    for path in paths:
        command = cases.command_of(path)
        given = {"output": {"dir": str(out_dir)}}
        case = cases.resolve(command, path, given, version=__version__)
        if figure_formats and case.output.figure:  # a case without figures takes no formats
            given["output"]["figure_formats"] = list(figure_formats)
            case = cases.resolve(command, path, given, version=__version__)
        if style is not None and case.output.figure:
            case = case.restyled(style)
        studies.setdefault(case.study_key(), []).append((path.stem, command, case))
    groups = list(studies.values())
    workers, note = chunks.plan_workers(jobs, len(groups)) if jobs > 1 else (1, None)
    if note and log:
        log(note)
    total, done, started = len(paths), [0], [0]

    def finished(lines):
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
        _run_in_workers(groups, workers, finished)
    else:
        for group in groups:
            finished(run_cases(group, starting=starting, progress=progress))
    report = reproduction_table()
    measured = navier_stokes_summary()
    with staged_output(out_dir) as out:
        out.write_csv("reproduction.csv", report)
        out.write_text("reproduction.md", reproduction_markdown(report, measured))
    if log:
        log(f"reproduce: done in {time.perf_counter() - start:.1f} s, outputs in {out_dir}")
    return Reproduction(report)


def run_cases(group, starting=None, progress=None) -> list[str]:
    """Run and write ``[(name, command, case), ...]`` in order, sharing one study cache;
    returns one log line per case.  ``starting(name, command)`` before each case;
    ``progress`` goes to :func:`runs.run` and :func:`write_result`."""
    cache: dict = {}
    lines = []
    for name, command, case in group:
        if starting is not None:
            starting(name, command)
        began = time.perf_counter()
        write_result(case, runs.run(case, cache=cache, progress=progress), progress=progress)
        lines.append(f"{name}: {command} ({time.perf_counter() - began:.1f} s)")
    return lines


def _run_in_workers(groups, workers: int, finished: Callable[[list[str]], None]) -> None:
    """:func:`run_cases` of each group on ``workers`` processes, the lines of each group
    passed to ``finished`` as it ends.  Any error or signal here stops the workers.

    Spawned workers (a fresh interpreter: a forked one would inherit this process's signal
    handlers and its active :func:`~twosphere_cli.signals.interruptible` guard, under which
    a worker's own writes would not stop cleanly).  Each reports its process id from its
    initializer, so that they can be stopped by SIGTERM, which a worker turns into a clean
    stop while it writes (the executor's ``shutdown`` waits for running work)."""
    context = multiprocessing.get_context("spawn")
    started = context.SimpleQueue()
    pool = concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=_worker_init,
        initargs=(os.getpid(), started))
    try:
        pending = {pool.submit(_worker_run, group) for group in groups}
        while pending:
            done, pending = concurrent.futures.wait(
                pending, return_when=concurrent.futures.FIRST_COMPLETED)
            for future in done:
                finished(future.result())
    except concurrent.futures.process.BrokenProcessPool:
        chunks.stop_workers(pool, started, signal.SIGTERM)
        raise ComputationError("a worker process of reproduce --jobs ended abruptly (killed, "
                               "e.g. by the out-of-memory killer); the cases it had written "
                               "are kept; try fewer --jobs") from None
    except BaseException:
        chunks.stop_workers(pool, started, signal.SIGTERM)
        raise
    pool.shutdown(wait=True)


def _worker_init(parent: int, started) -> None:
    """In each worker: the chunked evaluation's worker set-up (its process id said, Ctrl-C
    left to the parent, SIGTERM and SIGHUP at their default action, one BLAS thread, death
    with the parent: :func:`twosphere_cli.chunks.worker_init`), and no window for figures.
    :func:`write_result` turns a SIGTERM into a clean stop while it writes; elsewhere
    nothing is staged and the default action ends the worker."""
    import matplotlib  # lazy: only workers select the backend here (the CLI does it else)

    chunks.worker_init(parent, started)
    matplotlib.use("Agg")


def _worker_run(group) -> list[str]:
    """:func:`run_cases` in a worker, numpy's warnings silenced as in the parent's run."""
    import numpy as np  # lazy: the numeric layers are imported by the worker's first case

    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            return run_cases(group)
    except KeyboardInterrupt as stop:  # SIGTERM while writing: the case was discarded; the
        os._exit(getattr(stop, "exit_code", 1))  # worker ends, it takes no further work
