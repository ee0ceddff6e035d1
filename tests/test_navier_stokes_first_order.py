"""Issue 22, item 5: the extension model's mechanical first-order response against the exact
one of the Navier-Stokes solver.

The solver's O(eps) problem (:func:`first_order_response`) gives the sphere velocities of
the free pair with the prescribed stroke ``U_2 - U_1 = 1`` (amplitudes of ``e^{-it}``); a
model's are ``conj(w -+ 1/2)`` (amplitudes of ``e^{+i omega t}``,
:meth:`~twosphere_cli.physics.models.Model.first_order_response`).  Term 5 of the extension
(``retarded_pair``: the pair coupling by the unsteady Stokeslet, as the streaming's ambient
flow has it) is measured closer to Navier-Stokes than the steady Oseen coupling at 23 of
30 points (docs/navier-stokes.md, Sec. 7): everywhere at ``delta >= 4`` and for
``R = 3-30``; at ``R = 0.3`` and ``R = 100`` with ``delta = 3`` it is slightly worse.  The
test holds the claim at four points of the part where it was measured to hold.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from twosphere_cli.physics.extension import OSEEN_DIPOLE_STREAMING
from twosphere_cli.physics.models import get_model
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.solvers.navier_stokes import MESH_LEVELS
from twosphere_cli.solvers.navier_stokes.mesh import pair_mesh
from twosphere_cli.solvers.navier_stokes.small_amplitude import first_order_response
from twosphere_cli.solvers.navier_stokes.stokes import discretize

RETARDED_PAIR = dataclasses.replace(OSEEN_DIPOLE_STREAMING, retarded_pair=True)


def navier_stokes_U1(xi, delta, sigma_a, sigma_b, R):
    """Sphere 1's first-order velocity (per ``eps a omega``, ``e^{-it}``), coarse mesh
    (its difference from the default mesh: below 1e-4 relative, measured)."""
    disc = discretize(pair_mesh(xi, delta, R, MESH_LEVELS["coarse"]))
    return first_order_response(disc, R, sigma_a, sigma_b).U[0]


def model_U1(model, xi, delta, sigma_a, sigma_b, R):
    swimmer = Swimmer.from_groups(xi=xi, delta=delta, eps=0.1, R=R, sigma_a=sigma_a,
                                  sigma_b=sigma_b)
    return np.conj(complex(np.asarray(get_model(model).first_order_response(swimmer))) - 0.5)


@pytest.mark.parametrize("xi, delta, sigma_a, sigma_b, R", [
    (0.5, 3.0, 1.0, 1.0, 10.0), (0.5, 6.0, 1.0, 1.0, 3.0), (0.3, 3.0, 1.0, 1.0, 10.0),
    (0.5, 3.0, 5.0, 5.0, 3.0)])
def test_retarded_pair_coupling_is_closer_to_the_navier_stokes_first_order(xi, delta,
                                                                           sigma_a, sigma_b,
                                                                           R):
    """Measured relative errors of U_1 (steady coupling / retarded): 0.065 / 0.049,
    0.069 / 0.008, 0.161 / 0.065, 0.078 / 0.074; the paper's Oseen-Dipole (no retarded
    friction at all) 0.29, 0.19, 0.44, 0.24."""
    exact = navier_stokes_U1(xi, delta, sigma_a, sigma_b, R)
    paper, steady, retarded = (
        abs(model_U1(model, xi, delta, sigma_a, sigma_b, R) - exact) / abs(exact)
        for model in ("oseen-dipole", OSEEN_DIPOLE_STREAMING, RETARDED_PAIR))
    assert retarded < steady < paper
    assert retarded < 0.08
