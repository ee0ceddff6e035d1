"""``twosphere reproduce``: run every case file, then report every published number.

The case files (``cases/*.toml`` in the repository, ``twosphere_cli.paper_cases`` once installed)
each name their subcommand; each is run exactly as ``twosphere COMMAND CASE --out DIR``
would run it, so a figure is always regenerated from its case file.  Studies shared by
several figures (e.g. Figs. 8-10) are computed once.
"""

from __future__ import annotations

import pathlib
import time
import tomllib
from importlib import resources

import click

from . import cli
from .cases import CaseError
from .output import staged_output, terminate_as_interrupt
from .report import reproduction_markdown, reproduction_table, summary_line

__all__ = ["case_directory", "case_paths", "reproduce"]


def case_directory():
    """The shipped case files (installed package), else the repository's ``cases/``."""
    try:
        directory = resources.files("twosphere_cli.paper_cases")
        if any(entry.name.endswith(".toml") for entry in directory.iterdir()):
            return directory
    except (ModuleNotFoundError, TypeError):  # a source tree, or an editable install
        pass
    return pathlib.Path(__file__).resolve().parents[1] / "cases"


def case_paths(only: str | None = None) -> list[pathlib.Path]:
    """Case files by name (``fig01`` ... ``fig13``, ``table1``), optionally a subset."""
    directory = case_directory()
    found = {entry.name[:-5]: entry for entry in directory.iterdir() if entry.name.endswith(".toml")}
    if only:
        wanted = [name.strip() for name in only.split(",") if name.strip()]
        unknown = [name for name in wanted if name not in found]
        if unknown:
            raise CaseError(f"--only: unknown case(s) {', '.join(unknown)}; "
                            f"known: {', '.join(sorted(found))}")
        return [pathlib.Path(str(found[name])) for name in wanted if name in found]
    return [pathlib.Path(str(found[name])) for name in sorted(found)]


def reproduce(out_dir, *, only: str | None = None, quiet: bool = False) -> int:
    """Run the cases and write the report; returns the number of unexplained differences."""
    start = time.perf_counter()
    cli.STUDY_CACHE = {}
    try:
        for path in case_paths(only):
            command = tomllib.loads(path.read_text())["command"]
            began = time.perf_counter()
            cli.main.main([command, str(path), "--out", str(out_dir), "--quiet"],
                          prog_name="twosphere", standalone_mode=False)
            if not quiet:
                click.echo(f"{path.stem}: {command} ({time.perf_counter() - began:.1f} s)", err=True)
    finally:
        cli.STUDY_CACHE = None
    report = reproduction_table()  # always: it is cheap, and --check needs it
    with terminate_as_interrupt(), staged_output(out_dir) as out:
        out.write_csv("reproduction.csv", report)
        out.write_text("reproduction.md", reproduction_markdown(report))
    failures = int((report["status"] == "differs").sum())
    if not quiet:
        click.echo(summary_line(report))
        click.echo(f"reproduce: done in {time.perf_counter() - start:.1f} s, outputs in {out_dir}",
                   err=True)
    return failures
