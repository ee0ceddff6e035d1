"""Issue 21: a model from another installed package, declared only by an entry point of the
group ``twosphere.models``, works everywhere a built-in model does.

The package lives in a temporary directory on ``PYTHONPATH`` with a ``*.dist-info`` whose
``entry_points.txt`` declares two models: an instance, and a callable returning one.  The
model is a :class:`~twosphere_cli.physics.models.Model` subclass with its own friction and
mass matrices: the Oseen friction written as the inverse of the point-force mobility
matrix, and the effective masses of Eq. 2.4 on the diagonal, which is the Oseen* model by
another route; so its numbers must equal ``oseen-star``'s, an independent check that the
plugin's matrices, not a built-in's, were used (a made-up variant shows they differ).
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import textwrap

import pytest

from tests.conftest import invoke

ROOT = pathlib.Path(__file__).resolve().parents[1]
POINT = ["--xi", "0.5", "--delta", "3.5", "--eps", "2"]

PLUGIN = '''
import dataclasses
import numpy as np
from twosphere_cli import Model


@dataclasses.dataclass(frozen=True)
class MobilityModel(Model):
    """Oseen friction as the inverse of the mobility [[1/6 pi eta a, 1/4 pi eta x], ...],
    sphere masses m* = 4 pi a^3 (rho_a + c rho)/3 on the diagonal (c = 1/2: Oseen*)."""

    added_mass: float = 0.5

    def friction_matrix(self, x, swimmer):
        eta, a, b = swimmer.eta, swimmer.a, swimmer.b
        self_a, self_b, mutual = 1 / (6 * np.pi * eta * a), 1 / (6 * np.pi * eta * b), \\
            1 / (4 * np.pi * eta * x)
        det = self_a * self_b - mutual * mutual
        return np.stack([np.stack([self_b / det, -mutual / det], -1),
                         np.stack([-mutual / det, self_a / det], -1)], -2)

    def sphere_masses(self, swimmer):
        volume = 4 * np.pi / 3
        return (volume * swimmer.a**3 * (swimmer.rho_a + self.added_mass * swimmer.rho),
                volume * swimmer.b**3 * (swimmer.rho_b + self.added_mass * swimmer.rho))

    def mass_matrix(self, x, swimmer):
        m1, m2 = self.sphere_masses(swimmer)
        zero = 0 * x
        return np.stack([np.stack([m1 + zero, zero], -1), np.stack([zero, m2 + zero], -1)], -2)


MODEL = MobilityModel("mobility-star", "Oseen* by the mobility route (a plugin)")


def heavier():
    return MobilityModel("mobility-heavy", "a made-up variant (a plugin)", added_mass=1.0)
'''

ENTRY_POINTS = '''[twosphere.models]
mobility-star = mobility_plugin:MODEL
mobility-heavy = mobility_plugin:heavier
broken = mobility_plugin:no_such_name
'''


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory):
    where = tmp_path_factory.mktemp("site")
    (where / "mobility_plugin.py").write_text(PLUGIN)
    info = where / "mobility_plugin-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: mobility-plugin\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    return where


def run(plugin_path, cwd, *args, code=None):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(plugin_path)])}
    env.pop("TWOSPHERE_DEBUG", None)
    command = ["-c", textwrap.dedent(code)] if code else ["-m", "twosphere_cli", *args]
    completed = subprocess.run([sys.executable, *command], cwd=cwd, env=env,
                               capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    return completed


def rows(completed):
    return json.loads(completed.stdout)


def test_the_command_line_takes_a_plugin_model(plugin_path, tmp_path):
    plugin = rows(run(plugin_path, tmp_path, "velocity", *POINT, "--R", "0.5,3", "--model",
                      "mobility-star", "--method", "exact", "--format", "json"))
    # the built-in needs no plugin on the path: the same command in this process
    builtin = invoke("velocity", *POINT, "--R", "0.5,3", "--model", "oseen-star", "--method",
                     "exact", "--format", "json", "--out", tmp_path / "builtin")
    assert builtin.exit_code == 0, builtin.output
    builtin = rows(builtin)
    assert [r["model"] for r in plugin] == ["mobility-star"] * 2
    assert [r["V"] for r in plugin] == pytest.approx([r["V"] for r in builtin], rel=1e-9)
    assert all(r["status"] == "OK" for r in plugin)
    heavy = rows(run(plugin_path, tmp_path, "velocity", *POINT, "--R", "3", "--model",
                     "mobility-heavy", "--method", "exact", "--format", "json"))
    assert abs(heavy[0]["V"] / plugin[1]["V"] - 1) > 1e-3  # its own masses were used
    help_text = run(plugin_path, tmp_path, "velocity", "--help").stdout  # despite 'broken'
    assert "mobility-star" in help_text and "mobility-heavy" in help_text
    assert "broken" not in help_text


def test_a_broken_plugin_is_said_only_to_whoever_names_it(plugin_path, tmp_path):
    code = '''
        import twosphere_cli as ts
        try:
            ts.sweep(xi=0.5, delta=3.5, eps=2, R=1, model="broken")
        except ValueError as error:
            print(error)
    '''
    said = run(plugin_path, tmp_path, code=code).stdout
    assert "entry point 'broken'" in said and "no_such_name" in said


def test_a_parallel_sweep_and_a_case_file_take_a_plugin_model(plugin_path, tmp_path):
    completed = run(plugin_path, tmp_path, "sweep-R", *POINT, "--R", "0.1:10:4000:log",
                    "--model", "mobility-star", "--method", "first-harmonic", "--jobs", "2",
                    "--out", "o", "--name", "p", "--format", "csv")
    assert (tmp_path / "o" / "p.png").exists()
    case = (tmp_path / "o" / "p.case.toml").read_text()
    assert 'model = [\n    "mobility-star",\n]' in case or 'model = ["mobility-star"]' in case
    again = run(plugin_path, tmp_path, "sweep-R", "o/p.case.toml", "--out", "o2", "-q",
                "--format", "csv", "--jobs", "2")
    assert again.stdout == completed.stdout  # the written case reproduces the run


def test_the_python_api_takes_a_plugin_model_by_name_and_as_an_object(plugin_path, tmp_path):
    code = """
        import json, twosphere_cli as ts
        from mobility_plugin import MODEL, MobilityModel
        by_name = ts.sweep(xi=0.5, delta=3.5, eps=2, R=[0.5, 3], model="mobility-star",
                           method="exact")
        other = MobilityModel("not-registered", "an object no registry knows")
        by_object = ts.sweep(xi=0.5, delta=3.5, eps=2, R=[0.5, 3], model=other,
                             method=["first-harmonic", "exact"])
        builtin = ts.sweep(xi=0.5, delta=3.5, eps=2, R=[0.5, 3], model="oseen-star",
                           method=["first-harmonic", "exact"])
        # a method object too, with its own options (one style: names or objects)
        strict = ts.sweep(xi=0.5, delta=3.5, eps=2, R=[0.5, 3], model=MODEL,
                          method=ts.ExactPeriodic(rtol=1e-12))
        assert list(strict["method"]) == ["exact"] * 2
        assert all(abs(strict["V"] - builtin["V"][2:].to_numpy()) <= 1e-10 * abs(strict["V"]))
        print(json.dumps({"name": list(by_name["V"]), "names": list(by_object["model"]),
                          "object": list(by_object["V"]), "builtin": list(builtin["V"]),
                          "known": "mobility-star" in ts.MODELS}))
    """
    out = json.loads(run(plugin_path, tmp_path, code=code).stdout)
    assert out["names"] == ["not-registered"] * 4
    assert out["object"] == pytest.approx(out["builtin"], rel=1e-9)
    assert out["name"] == pytest.approx(out["builtin"][2:], rel=1e-9)
    assert out["known"]
