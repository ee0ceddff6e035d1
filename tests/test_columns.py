"""Issue 23, item 3: every column a command writes is documented (data/columns.toml), with
its unit and meaning, for the command that writes it; and nothing documented is stale.

Each command runs in each of its modes on a few points, from the command line; the CSV
headers it writes are the columns it writes.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pandas as pd
import pytest

from tests.conftest import SOLVE_AT_R_1, invoke
from twosphere_cli.data import column_docs
from twosphere_cli.solvers import Status, parse_status, status_names

UNITS = ["--a", 1e-4, "--b", 5e-5, "--d", 3.5e-4, "--f", 1e-4, "--eta", 1e-3, "--rho-a", 1050,
         "--rho-b", 1050]
NS_UNITS = ["--a", 0.5, "--b", 0.35, "--d", 1.5, "--rho-a", 2, "--rho-b", 2, "--rho", 2,
            "--eta", 0.125]
#: (command as documented, arguments): every mode of every command, and the swimmer in units.
RUNS = [
    ("velocity", ["velocity", "--xi", 0.5, "--delta", 3.5, "--eps", 1, "--R", "1,2",
                  "--method", "first-harmonic", "--method", "exact", "--method", "harmonics"]),
    ("velocity", ["velocity", *UNITS, "--rho", 1000, "--omega", 628.3]),
    ("velocity", ["velocity", *UNITS, "--rho", 0, "--omega", 628.3]),
    ("sweep-R", ["sweep-R", "--xi", 0.5, "--delta", 3.5, "--eps", 1, "--R", "0.1:10:4:log",
                 "--method", "exact", "--method", "first-harmonic", "--curve", "asymptotic",
                 "--curve", "hubert", "--curve", "exact", "--curve", "first-harmonic"]),
    ("sweep-R", ["sweep-R", *UNITS, "--rho", 1000, "--omega", "10:1000:3:log"]),
    ("sweep-R", ["sweep", "--over", "eps", "--xi", 0.5, "--delta", 3.5, "--eps", "0.5,1"]),
    ("sweep-R", ["sweep", "--over", "eps", "--xi", 0.5, "--delta", 3.5, "--eps", "1,2",
                 "--find", "reversal", "--model", "oseen-dipole-streaming"]),
    ("sweep-R", ["sweep", "--over", "eps", "--a", 1e-4, "--b", 5e-5, "--d", 3.5e-4, "--f",
                 "1e-4,2e-4", "--eta", 1e-3, "--rho", 1000, "--rho-a", 1050, "--rho-b", 1050]),
    ("sweep-R", ["sweep", "--over", "eps", *UNITS[:6], "--f", "1e-4,2e-4", *UNITS[8:],
                 "--rho", 1000, "--find", "reversal", "--model", "oseen-dipole-streaming"]),
    ("optimize-xi", ["optimize", "--delta", "3.5,4"]),
    ("optimize-xi", ["optimize", *UNITS[:2], *UNITS[4:], "--rho", 1000, "--omega", "100,1000"]),
    ("optimize-xi", ["optimize", *UNITS[:2], "--d", "3.5e-4,4e-4", *UNITS[8:], "--rho", 1000]),
    ("optimize-xi", ["optimize", *UNITS[:2], *UNITS[4:6], *UNITS[8:], "--rho", 1000,
                     "--small-amplitude"]),
    ("optimize-xi", ["optimize", "--delta", 3.5, "--eps", 1, "--method", "exact"]),
    ("optimize-xi", ["optimize", "--delta", "3.5,4", "--small-amplitude"]),
    ("expand", ["expand", "--xi", 0.5, "--delta", 3.5, "--R", 2, "--eps", "0:1:3"]),
    ("expand", ["expand", *UNITS[:6], "--f", "0:1e-4:3", *UNITS[8:], "--rho", 1000,
                "--omega", 628.3]),
    ("power", ["power", "--R-a", "1,10", "--S-a", 1]),
    ("power", ["power", *UNITS[:12], "--rho", 1000, "--omega", "100,1000",
               "--method", "first-harmonic"]),
    ("power", ["power", "--table1"]),
    ("relaxation", ["relaxation"]),
    ("navier-stokes", ["navier-stokes"]),
    ("navier-stokes", list(SOLVE_AT_R_1)),  # run once, in conftest (a solve)
    ("navier-stokes", ["navier-stokes", "navier-stokes-optimum"]),  # the shipped case: cached
    # in units whose groups are the cache's (xi = 0.7, delta = 3, R = 4 omega = 0.3 .. 100)
    ("navier-stokes", ["navier-stokes", "--solve", *NS_UNITS, "--omega",
                       "0.075,0.25,0.75,2.5,7.5,15,25"]),
    ("navier-stokes", ["navier-stokes", "--optimum", *NS_UNITS[:2], *NS_UNITS[4:]]),
    ("reproduce", ["reproduce", "--only", "fig01"]),
]


@pytest.fixture(scope="module")
def outputs(tmp_path_factory, solved_at_R_1) -> dict[str, list[pd.DataFrame]]:
    """The tables written, by command (every CSV of every run)."""
    tables: dict[str, list[pd.DataFrame]] = {}
    for index, (command, args) in enumerate(RUNS):
        if tuple(args) == SOLVE_AT_R_1:
            out = solved_at_R_1[1]
        else:
            out = tmp_path_factory.mktemp(f"run{index}")
            result = invoke(*args, "--out", out)
            assert result.exit_code == 0, (args, result.output)
        # reproduce's own table is the report; its cases' tables are their commands'
        pattern = "reproduction.csv" if command == "reproduce" else "*.csv"
        for csv in pathlib.Path(out).glob(pattern):
            tables.setdefault(command, []).append(pd.read_csv(csv, keep_default_na=False))
    return tables


@pytest.fixture(scope="module")
def written(outputs) -> dict[str, set[str]]:
    """Columns written, by command."""
    return {command: {c for table in tables for c in table.columns}
            for command, tables in outputs.items()}


def test_status_holds_flag_names(outputs):
    """Issue 23: the status column of every CSV holds names (OK, NOT_CONVERGED|AT_EDGE),
    never the integer; read back, they are the solver's flags."""
    seen = set()
    for command, tables in outputs.items():
        for table in tables:
            if "status" not in table or command == "reproduce":
                continue
            texts = table["status"].astype(str)
            assert not texts.str.fullmatch(r"-?\d+").any(), (command, sorted(set(texts)))
            flags = {flag for text in texts if text for flag in text.split("|")}
            assert flags <= {"OK"} | set(Status.__members__), (command, flags)
            parse_status(texts.to_numpy(object))  # every name known
            seen |= set(texts)
    # the runs above include flagged rows: an untrusted one, and a combination
    assert "OK" in seen and any("|" in text or text not in ("OK", "") for text in seen)


def test_status_names_round_trip():
    every = np.arange(2 * int(max(Status)))
    names = status_names(every)
    assert names[0] == "OK" and names[int(Status.NOT_CONVERGED | Status.AT_EDGE)] == \
        "NOT_CONVERGED|AT_EDGE"
    np.testing.assert_array_equal(parse_status(names), every)
    np.testing.assert_array_equal(parse_status(["", "OK", 36, "SKIPPED"]), [0, 0, 36, 512])
    with pytest.raises(ValueError, match="unknown flag 'SKIPED'"):
        parse_status(["SKIPED"])


def test_every_written_column_is_documented_for_its_command(written):
    docs = column_docs()
    missing = sorted((command, column) for command, names in written.items()
                     for column in names
                     if column not in docs or command not in docs[column]["commands"])
    assert missing == [], f"undocumented in twosphere_cli/data/columns.toml: {missing}"


def test_every_documented_column_is_written(written):
    """A documented column that no run writes is stale (or a run is missing above)."""
    stale = sorted((command, column) for column, doc in column_docs().items()
                   for command in doc["commands"] if column not in written.get(command, ()))
    assert stale == []


def test_every_column_has_a_unit_and_a_meaning():
    for column, doc in column_docs().items():
        assert isinstance(doc["unit"], str), column
        assert len(doc["meaning"]) > 5, column
        assert doc["commands"], column


def test_empty_scaling_columns_say_why(tmp_path):
    """A paper model beside the extension: the extension's first-harmonic rows have no
    scaling form; the CSV is written and those empty cells carry a note."""
    result = invoke("velocity", "--xi", 0.5, "--delta", 3.5, "--eps", 1, "--R", 1,
                    "--model", "oseen-dipole", "--model", "oseen-dipole-streaming",
                    "--out", tmp_path)
    assert result.exit_code == 0, result.output
    table = pd.read_csv(tmp_path / "velocity.csv", keep_default_na=False)
    paper, extension = table[table.model == "oseen-dipole"], table[table.model != "oseen-dipole"]
    assert (paper.A != "").all() and (paper.note == "").all()
    assert (extension.A == "").all()
    assert extension.note.str.contains("no scaling form A, B, C").all()


def test_twosphere_columns_lists_a_commands_columns_with_unit_and_meaning(written):
    result = invoke("columns", "sweep")  # an alias names its command
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0] == "sweep-R:"
    listed = {line.strip().split(":")[0].split(" [")[0] for line in lines[1:]}
    assert written["sweep-R"] <= listed
    assert "  half_width [1]: the full width in R of V^(1)(R) at half its maximum" in result.output


def test_twosphere_columns_refuses_an_unknown_command():
    from tests.conftest import refused

    refused(invoke("columns", "sweeps"), "'sweeps'", "known: expand")
