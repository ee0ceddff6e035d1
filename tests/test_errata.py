"""docs/errata.md is the one list of the paper's misprints: every id cited anywhere is in it."""

from __future__ import annotations

import re
import subprocess

from tests.conftest import REPO
from twosphere_cli.published import published_values, table1
from twosphere_cli.studies.reproduction import NOTES

ERRATA = (REPO / "docs" / "errata.md").read_text()


def documented_ids() -> list[str]:
    return re.findall(r"^## (\S+)$", ERRATA, flags=re.MULTILINE)


def test_the_report_and_the_document_list_the_same_entries():
    assert documented_ids() == list(NOTES)
    for key in NOTES:  # the summary table links every entry
        assert f"[`{key}`](#" in ERRATA, key


def test_every_cited_entry_exists():
    cited = {key for value in published_values() for key in value.errata} | set(table1().errata)
    sources = [path.read_text() for path in (REPO / "twosphere_cli").rglob("*.py")]
    sources += [(REPO / "README.md").read_text()]
    sources += [path.read_text() for path in (REPO / "cases").glob("*.toml")]
    for text in sources:  # "entry ``eq-6.8``", "entries ``a`` and ``b``", "errata ``a``",
        # "docs/errata.md, fig8-stroke", "# errata eq-6.8"
        for pair in re.findall(r"(?:entr(?:y|ies)|errata)\s+``([^`]+)``(?:\s+and\s+``([^`]+)``)?", text):
            cited |= {key for key in pair if key}
        cited |= set(re.findall(r"errata(?:\.md)?,? ((?:[a-z0-9]+-)+[a-z0-9.]*[a-z0-9])", text))
    assert cited and cited <= set(NOTES), cited - set(NOTES)


def test_no_reference_to_a_document_users_do_not_get():
    """The code, the README and the docs cite docs/errata.md, not the project's SPEC."""
    found = subprocess.run(["git", "grep", "-n", "-e", "SPEC", "-e", "../shared", "--",
                            "twosphere_cli", "README.md", "docs"], cwd=REPO,
                           capture_output=True, text=True)
    if found.returncode > 1:  # not a git checkout (e.g. an sdist): search the files
        texts = [p.read_text() for p in (REPO / "twosphere_cli").rglob("*.py")]
        assert not any("SPEC" in t for t in texts)
        return
    assert found.stdout == ""
