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
