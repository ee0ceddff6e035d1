"""Issue 22: the solver's default mesh and its error estimate against a converged reference.

``twosphere_cli/data/navier-stokes-mesh-reference.toml`` holds, per point, ``v2`` on the
``coarse``, ``default`` and ``reference`` levels (mesh sizes 1.5, 1 and 0.5 times the
default's; the reference costs 10-30 times a default point, so it is cached with its
provenance, made by ``benchmarks/navier_stokes_reference.py``).  The points are the shipped
Derr et al. swimmer (xi = 0.5, delta = 3 and 3.5, R = 0.1-100) and swimmers the data do not
hold: heavy spheres (sigma = 5, 10), xi = 0.3, 0.8, 1.5, delta = 2.5, 4, 5.  Here: the
default level is within 2 % of the reference wherever |v2| is above 10 % of the swimmer's
largest, and the reported estimate (:func:`error_estimate`, the grid-convergence index)
bounds the default's distance to the reference at every point; a subset is re-solved.
"""

from __future__ import annotations

import numpy as np
import pytest

from twosphere_cli.data import mesh_reference_document
from twosphere_cli.solvers.navier_stokes import (MESH_LEVELS, error_estimate,
                                                 solve_small_amplitude)
from twosphere_cli.solvers.navier_stokes.small_amplitude import point_v2

POINTS = mesh_reference_document()["point"]
SWIMMER = ("xi", "delta", "sigma_a", "sigma_b")


def _swimmer(point):
    return tuple(point[k] for k in SWIMMER)


def test_the_reference_covers_new_geometries():
    swimmers = {_swimmer(p) for p in POINTS}
    assert {(0.5, 3.0, 1.0, 1.0), (0.5, 3.5, 1.0, 1.0)} < swimmers
    assert any(p[2] >= 5 for p in swimmers)                       # heavy spheres
    assert {0.3, 0.8, 1.5} <= {p[0] for p in swimmers}             # other radius ratios
    assert {2.5, 4.0, 5.0} <= {p[1] for p in swimmers}             # other distances
    assert max(p["R"] for p in POINTS) == 100.0


def test_default_mesh_within_two_percent_of_the_reference():
    largest = {}
    for p in POINTS:
        largest[_swimmer(p)] = max(largest.get(_swimmer(p), 0.0), abs(p["reference"]))
    checked = 0
    for p in POINTS:
        if abs(p["reference"]) > 0.1 * largest[_swimmer(p)]:
            checked += 1
            assert abs(p["default"] / p["reference"] - 1) < 0.02, p
    assert checked >= 0.8 * len(POINTS)


def test_error_estimate_bounds_the_distance_to_the_reference():
    """At every point, and not by a wide margin everywhere (an estimate that is 100 times
    the error would bound it too): its median overestimate is measured about 3."""
    estimate = np.array([error_estimate(p["default"], p["coarse"]) for p in POINTS])
    actual = np.array([abs(p["default"] - p["reference"]) for p in POINTS])
    assert np.all(actual <= estimate), [(POINTS[i], estimate[i], actual[i])
                                        for i in np.flatnonzero(actual > estimate)]
    assert np.median(estimate / np.maximum(actual, 1e-300)) < 30


@pytest.mark.parametrize("index", [0, -1])
def test_cached_default_and_coarse_levels_regenerate(index):
    """Re-solve two cached points (the first and the last) on the default and coarse
    levels: the same values within the estimate (gmsh and the sparse LU may differ in
    their last digits across versions)."""
    p = POINTS[index]
    s = solve_small_amplitude(*_swimmer(p), R=[p["R"]])
    bound = error_estimate(p["default"], p["coarse"])
    assert abs(s.v2[0] - p["default"]) <= bound
    assert abs(s.v2_coarse[0] - p["coarse"]) <= bound


@pytest.mark.slow
def test_one_cached_reference_value_regenerates():
    """One reference-level solve (the costly level), at a heavy-sphere point: within a
    tenth of the default's estimate of the cached value."""
    p = next(p for p in POINTS if p["sigma_a"] == 5.0 and p["R"] == 30.0)
    value = point_v2(*_swimmer(p), p["R"], MESH_LEVELS["reference"])
    assert abs(value - p["reference"]) <= 0.1 * error_estimate(p["default"], p["coarse"])
