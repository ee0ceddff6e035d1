"""Dimensional input: ``V`` depends only on the groups of Eq. 4.4, whatever the units, and
the speed is ``V a omega`` in the user's units (tested against a change of units and against
time-stepping Eq. 2.5 in the user's units, not against the formulas of the groups)."""

from __future__ import annotations

import pytest

import twosphere_cli as ts
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.solvers.time_stepping import time_stepping_velocity

#: A swimmer in SI units (millimetre spheres in water at 2 Hz).
SI = dict(a=2e-3, b=1e-3, d=7e-3, f=3e-3, eta=1e-3, rho=1e3, rho_a=1.1e3, rho_b=0.9e3,
          omega=12.0)


def in_units(length, mass, time):
    """``SI`` expressed in units of ``length`` metres, ``mass`` kilograms, ``time`` seconds."""
    scale = dict(a=1 / length, b=1 / length, d=1 / length, f=1 / length,
                 eta=length * time / mass, rho=length**3 / mass, rho_a=length**3 / mass,
                 rho_b=length**3 / mass, omega=time)
    return {k: v * scale[k] for k, v in SI.items()}


@pytest.mark.parametrize("method", list(ts.METHODS))
def test_speed_is_the_same_physical_speed_in_any_units(method):
    """SI against CGS and against (micrometre, microgram, millisecond): the speed converts
    as a speed, so ``V`` is a function of the groups alone."""
    speeds = {}
    for name, (length, mass, time) in {"SI": (1, 1, 1), "CGS": (1e-2, 1e-3, 1),
                                       "micro": (1e-6, 1e-9, 1e-3)}.items():
        speed = ts.mean_swimming_speed(**in_units(length, mass, time), method=method)
        speeds[name] = speed * length / time  # back to metres per second
    assert speeds["CGS"] == pytest.approx(speeds["SI"], rel=1e-11)
    assert speeds["micro"] == pytest.approx(speeds["SI"], rel=1e-11)
    assert speeds["SI"] != 0


def test_speed_in_user_units_is_the_time_stepped_mean_velocity():
    """Eq. 2.5 integrated in SI units (scipy's DOP853, shooting for the periodic solution)
    gives the mean velocity in m/s; the API's speed for the same input equals it."""
    swimmer = Swimmer.from_units(**SI)
    # the mean is 1/900 of the oscillation here: the integrator needs rtol 1e-13 for 1e-9
    stepped = time_stepping_velocity(swimmer, "oseen-dipole", rtol=1e-13)
    stepped *= SI["a"] * SI["omega"]
    speed = ts.mean_swimming_speed(**SI, method="exact")
    assert speed == pytest.approx(stepped, rel=1e-8)
    # and the groups the API reports give the same V from unit-free input
    groups = {k: float(v) for k, v in swimmer.groups().items()}
    assert ts.velocity(**groups, method="exact") == pytest.approx(
        stepped / (SI["a"] * SI["omega"]), rel=1e-8)
