"""The command specs (issue 21): each mode is chosen by its own switch, its refusals name the
flags the user typed, and the swimmer's ranges come from physics/parameters.py (the one
place) while the message still names the flag or the case file's key."""

from __future__ import annotations

import re

import pytest

from tests.conftest import invoke, refused
from twosphere_cli import cases, data

GOOD = ["--xi", "0.5", "--delta", "3.5", "--eps", "2", "--R", "1"]
UNITS = {"a": 1, "b": 0.5, "d": 3.5, "f": 1, "eta": 1, "rho": 1, "omega": 1, "rho_a": 1,
         "rho_b": 1}


def units(**changes):
    return [x for k, v in {**UNITS, **changes}.items() for x in (f"--{k.replace('_', '-')}", v)]


@pytest.mark.parametrize("name,spec", cases.COMMANDS.items())
def test_each_command_has_one_default_mode_and_it_runs_without_switches(name, spec):
    defaults = [mode for mode, declared in spec.modes.items() if declared.when is None]
    assert len(defaults) == 1, name
    assert spec.mode_of({}) == defaults[0]


@pytest.mark.parametrize("name,spec", cases.COMMANDS.items())
def test_a_phrase_names_switches_that_are_flags_of_the_command(name, spec):
    for mode in spec.modes.values():
        for section, key in re.findall(r"\[(\w+)\.(\w+)\]", mode.phrase):
            assert (section, key) in cases.FLAGS and (section, key) in spec.uses(), (name, key)


@pytest.mark.parametrize("args,needle", [
    (["velocity", *GOOD[2:], "--xi", 0], "xi = 0 is not allowed; --xi must be > 0"),
    (["velocity", *GOOD[:-2], "--R", -2], "R = -2 is not allowed; --R must be >= 0"),
    (["velocity", *units(a=0)], "a = 0 is not allowed; --a must be > 0"),
    (["velocity", *units(omega="1,-1")], "omega = -1 is not allowed; --omega must be > 0"),
    (["velocity", *units(rho_b=-2)], "rho_b = -2 is not allowed; --rho-b must be >= 0"),
])
def test_the_swimmers_ranges_name_the_flag(args, needle):
    refused(invoke(*args), needle)


def test_the_swimmers_ranges_name_the_case_files_key(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text("[swimmer]\nxi = 0.5\ndelta = -3.5\neps = 0.5\n[fluid]\nR = 1.0\n")
    refused(invoke("velocity", path), f"delta = -3.5 is not allowed; {path}: swimmer.delta "
                                      "must be > 0")


def test_skip_invalid_lets_overlapping_points_in_units_through():
    """--skip-invalid keeps a grid whose larger f overlaps: that row is empty with a note."""
    result = invoke("velocity", *units(f="1,3"), "--skip-invalid", "--format", "csv")
    assert result.exit_code == 0, result.output
    rows = result.output.strip().splitlines()  # the CSV, then the warning (stderr)
    # the groups, each with its unit beside it (xi, b, delta, d, eps, f)
    assert rows[1].startswith("0.5,0.5,3.5,3.5,1,1,") and "overlap" not in rows[1]
    assert rows[2].startswith("0.5,0.5,3.5,3.5,3,3,") and "overlap" in rows[2]


def test_every_reason_in_the_data_names_a_mode_and_a_key_it_refuses():
    """data/commands.toml's ``[reasons.COMMAND.MODE]``: each names a command and one of its
    modes, and case keys (a section, ``section.key``, ``units`` or ``*``) that the mode does
    not read.  A misspelt name would be dropped without a word, and the refusal fall back
    to a generic reason."""
    texts = data.toml_document("commands.toml")
    seen = 0
    for command, modes in texts["reasons"].items():
        spec = cases.COMMANDS[command]
        for mode_name, reasons in modes.items():
            mode = spec.modes[mode_name]
            for keys in reasons:
                for key in keys.split():
                    seen += 1
                    if "." in key:
                        section, name = key.split(".")
                        assert name in cases.SCHEMA[section], (command, mode_name, key)
                        assert (section, name) not in mode.uses, (command, mode_name, key)
                    else:
                        assert key in cases.SCHEMA or key in ("units", "*"), key
    assert seen > 30
