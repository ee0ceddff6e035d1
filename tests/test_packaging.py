"""Packaging: the shipped data and the console script."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest
from click.testing import CliRunner

import twosphere_cli
from tests.conftest import SHARED
from twosphere_cli.cli import main


def test_published_values_copy_is_current():
    """The package data (schema 2: each value also names its computation and errata) holds
    every value of the shared copy of the paper's numbers, with the same id, place,
    quantity, parameters and printed digits, and Table I's rows as printed."""
    import decimal
    import tomllib
    from importlib import resources

    shipped = tomllib.loads(resources.files("twosphere_cli.data").joinpath(
        "published-values.toml").read_text(), parse_float=decimal.Decimal)
    source = SHARED / "paper" / "published-values.toml"
    if not source.exists():
        pytest.skip("shared/paper is not beside this checkout")
    original = tomllib.loads(source.read_text(), parse_float=decimal.Decimal)
    ours = {entry["id"]: entry for entry in shipped["value"]}
    assert [entry["id"] for entry in original["value"]] == list(ours)
    for entry in original["value"]:
        copy = ours[entry["id"]]
        for key in ("where", "quantity", "model", "value"):
            if key in entry:
                assert copy[key] == entry[key] and str(copy[key]) == str(entry[key]), (entry["id"], key)
        assert entry.get("params", {}).items() <= copy.get("params", {}).items(), entry["id"]
    for key in ("model", "params", "rows"):
        assert shipped["table1"][key] == original["table1"][key], key
    assert [[str(v) for v in row] for row in shipped["table1"]["rows"]] == [
        [str(v) for v in row] for row in original["table1"]["rows"]]


def test_cli_version_and_help():
    runner = CliRunner()
    result = runner.invoke(main, ["--version"])
    assert result.exit_code == 0 and twosphere_cli.__version__ in result.output
    result = runner.invoke(main, ["--help"])
    assert result.exit_code == 0 and "Example" in result.output


def test_console_script_runs():
    exe = shutil.which("twosphere")
    command = [exe] if exe else [sys.executable, "-m", "twosphere_cli"]
    completed = subprocess.run(command + ["--version"], capture_output=True, text=True, timeout=60)
    assert completed.returncode == 0, completed.stderr
    assert twosphere_cli.__version__ in completed.stdout


def test_the_documents_notes_point_to_ship_with_the_package():
    """Issue 23: a note's "see twosphere docs errata" works from an installed package: the
    documents are package data (twosphere_cli.docs) and `twosphere docs NAME` prints them;
    every such pointer in the code and the case files names one of them."""
    import pathlib
    import re
    import tomllib

    repo = pathlib.Path(__file__).resolve().parents[1]
    project = tomllib.loads((repo / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert project["package-dir"]["twosphere_cli.docs"] == "docs"
    assert "twosphere_cli.docs" in project["packages"]
    assert project["package-data"]["twosphere_cli.docs"] == ["*.md"]
    runner = CliRunner()
    listed = runner.invoke(main, ["docs"])
    assert listed.exit_code == 0
    names = {line.split()[0] for line in listed.output.splitlines()}
    assert names == {p.stem for p in (repo / "docs").glob("*.md")}
    for name in names:
        shown = runner.invoke(main, ["docs", name])
        assert shown.output == (repo / "docs" / f"{name}.md").read_text(encoding="utf-8")
    assert runner.invoke(main, ["docs", "docs/errata.md"]).output.startswith("# Errata")
    unknown = runner.invoke(main, ["docs", "erata"])
    assert unknown.exit_code == 2 and "known: case-files, errata, navier-stokes" in unknown.output
    sources = [*repo.joinpath("twosphere_cli").rglob("*.py"), *repo.joinpath("cases").glob("*.toml")]
    pointers = {m for path in sources
                for m in re.findall(r"twosphere docs ([a-z-]+)", path.read_text(encoding="utf-8"))}
    assert pointers and pointers <= names, pointers - names


def test_a_shipped_case_says_how_to_run_it_from_any_directory():
    """`cases show fig05` says "Run alone: twosphere sweep-R fig05": a name that works from
    any directory (the shipped case), not a path from the repository's root."""
    import re

    from twosphere_cli import cases, reproduce

    for name, path in reproduce.shipped_cases().items():
        text = path.read_text(encoding="utf-8")
        for command, case in re.findall(r"^# Run alone: twosphere (\S+) (\S+)", text, re.M):
            assert case == name and cases.canonical_command(command) == cases.command_of(path)
        assert "cases/" not in "".join(line for line in text.splitlines()
                                       if line.startswith("# Run alone"))
