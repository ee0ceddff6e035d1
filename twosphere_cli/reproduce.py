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
"""

from __future__ import annotations

import pathlib
import time
from importlib import resources
from typing import Callable, Optional

from . import __version__, cases, runs
from .cases import CaseError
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
              style: Optional[str] = None) -> Reproduction:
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
    """
    start = time.perf_counter()
    paths = case_paths(only)
    if style is not None:  # refused before anything is computed; a file found from anywhere
        style = cases.locate_style(style)
        cases.check_style(style)
    cache: dict = {}
    for path in paths:
        began = time.perf_counter()
        command = cases.command_of(path)
        case = cases.resolve(command, path, {"output": {"dir": str(out_dir)}},
                             version=__version__)
        if style is not None and case.output.figure:
            case = case.restyled(style)
        write_result(case, runs.run(case, cache=cache))
        if log:
            log(f"{path.stem}: {command} ({time.perf_counter() - began:.1f} s)")
    report = reproduction_table()
    measured = navier_stokes_summary()
    with staged_output(out_dir) as out:
        out.write_csv("reproduction.csv", report)
        out.write_text("reproduction.md", reproduction_markdown(report, measured))
    if log:
        log(f"reproduce: done in {time.perf_counter() - start:.1f} s, outputs in {out_dir}")
    return Reproduction(report)
