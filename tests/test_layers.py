"""Issue 21: one-way layers, enforced.  The contract (tests/import_graph.py): no module
imports a higher layer, no import cycle, and no function-local import of a project module
unless it says why (start-up time).  The check must fail on a deliberately added upward
import, and does."""

from __future__ import annotations

import importlib
import pathlib
import shutil
import subprocess
import sys

import pytest

from tests import import_graph

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "twosphere_cli"


def test_no_module_imports_a_higher_layer():
    assert import_graph.upward_imports(import_graph.imports(PACKAGE)) == []


def test_there_is_no_import_cycle():
    found = import_graph.imports(PACKAGE)
    assert import_graph.cycles(found) == []


def test_no_function_local_import_hides_a_dependency():
    found = import_graph.imports(PACKAGE)
    assert import_graph.unmarked_local_imports(found) == []


def test_every_module_imports_top_down_and_bottom_up():
    """Each module in a fresh interpreter, topmost first, then bottom first: an import that
    works only after another has run shows."""
    names = sorted({import_graph.module_name(PACKAGE, p) for p in PACKAGE.rglob("*.py")
                    if p.name != "__main__.py"}, key=import_graph.layer_of)
    code = "import importlib, sys\nfor name in sys.argv[1:]:\n    importlib.import_module(name)\n"
    for order in (names[::-1], names):
        completed = subprocess.run([sys.executable, "-c", code, *order], capture_output=True,
                                   text=True, cwd=PACKAGE.parent, timeout=120)
        assert completed.returncode == 0, completed.stderr[-2000:]


@pytest.mark.parametrize("where,line", [
    ("physics/parameters.py", "from ..cli import main\n"),
    ("physics/models.py", "from ..cases import resolve\n"),
    ("output.py", "from .cases import dump_case\n"),
])
def test_the_contract_fails_on_an_upward_import(tmp_path, where, line):
    copy = tmp_path / "twosphere_cli"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    target = copy / where
    target.write_text(target.read_text(encoding="utf-8") + "\n" + line, encoding="utf-8")
    violations = import_graph.upward_imports(import_graph.imports(copy))
    assert any(where.replace("/", ".").removesuffix(".py") in v for v in violations), violations


def test_the_contract_fails_on_a_hidden_cycle(tmp_path):
    copy = tmp_path / "twosphere_cli"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    target = copy / "signals.py"
    target.write_text(target.read_text(encoding="utf-8")
                      + "\n\ndef _late():\n    from .errors import UserError\n", encoding="utf-8")
    errors = copy / "errors.py"
    errors.write_text(errors.read_text(encoding="utf-8") + "\nfrom .signals import SIGNALS\n",
                      encoding="utf-8")
    found = import_graph.imports(copy)
    assert ["twosphere_cli.errors", "twosphere_cli.signals"] in import_graph.cycles(found)
    assert any("signals" in v for v in import_graph.unmarked_local_imports(found))
