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
    from importlib import resources

    shipped = resources.files("twosphere_cli.data").joinpath("published-values.toml").read_text()
    source = SHARED / "paper" / "published-values.toml"
    if not source.exists():
        pytest.skip("shared/paper is not beside this checkout")
    assert shipped == source.read_text()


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
