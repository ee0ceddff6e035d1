"""Issue 22, items 4 and 6: the Navier-Stokes optimum beside each model's, and the package
cache of solver results that ``twosphere reproduce`` uses.

``twosphere_cli/data/navier-stokes-solver-cache.toml`` (written by
``benchmarks/navier_stokes_cache.py``, with its provenance) holds the solver's values for
the shipped cases ``navier-stokes-solve`` and ``navier-stokes-optimum``.  Here a subset is
re-solved and compared within the solver's estimate; the cached optimum is checked to be a
local maximum (perturbed ``xi`` and ``R`` lower by more than the estimates) and to agree
with a coarse grid search; the models' columns agree with ``optimize --small-amplitude``.
"""

from __future__ import annotations

import numpy as np
import pytest

from twosphere_cli.data import solver_cache_document
from twosphere_cli.solvers.navier_stokes import error_estimate, solve_small_amplitude
from twosphere_cli.studies.asymptotics import small_amplitude_optimum_table
from twosphere_cli.studies.navier_stokes import (PAPER_MODELS, cached_solution,
                                                 model_small_amplitude_optimum,
                                                 navier_stokes_v2_table, optimum_table,
                                                 small_amplitude_v2)

CACHE = solver_cache_document()
SOLVE, = CACHE["solve"]
OPTIMUM, = CACHE["optimum"]


def test_provenance_is_recorded():
    provenance = CACHE["provenance"]
    assert {"package", "commit", "date", "mesh", "command"} <= set(provenance)
    assert provenance["mesh"] == "default"
    assert SOLVE["command"].startswith("twosphere navier-stokes cases/navier-stokes-solve")


def test_cache_is_used_only_for_exactly_its_inputs():
    swimmer = {k: SOLVE[k] for k in ("xi", "delta", "sigma_a", "sigma_b")}
    table = navier_stokes_v2_table(**swimmer, R=SOLVE["R"])
    assert table["source"].str.startswith("cache: twosphere").all()
    np.testing.assert_array_equal(table["v2"], SOLVE["v2"])
    assert cached_solution(**{**swimmer, "xi": swimmer["xi"] + 1e-9}, R=SOLVE["R"]) is None
    assert cached_solution(**swimmer, R=SOLVE["R"][:-1]) is None


def test_cached_solve_values_regenerate():
    """Two of the cached R re-solved (the lowest and R = 100): within the estimate."""
    swimmer = [SOLVE[k] for k in ("xi", "delta", "sigma_a", "sigma_b")]
    pick = [0, SOLVE["R"].index(100.0)]
    fresh = solve_small_amplitude(*swimmer, R=[SOLVE["R"][i] for i in pick])
    for j, i in enumerate(pick):
        bound = error_estimate(SOLVE["v2"][i], SOLVE["v2_coarse"][i])
        assert abs(fresh.v2[j] - SOLVE["v2"][i]) <= bound


@pytest.fixture(scope="module")
def around_the_optimum():
    """The default-level v2 at the cached optimum and at xi -+ 0.08, R / 1.7, R * 1.7."""
    xi, R, delta = OPTIMUM["xi"], OPTIMUM["R"], OPTIMUM["delta"]
    densities = (OPTIMUM["sigma_a"], OPTIMUM["sigma_b"])
    over_R = solve_small_amplitude(xi, delta, *densities, R=[R / 1.7, R, R * 1.7])
    over_xi = [solve_small_amplitude(x, delta, *densities, R=[R]) for x in (xi - 0.08,
                                                                            xi + 0.08)]
    return over_R, over_xi


def test_cached_optimum_regenerates(around_the_optimum):
    over_R, _ = around_the_optimum
    bound = error_estimate(OPTIMUM["v2"], OPTIMUM["v2_coarse"])
    assert abs(over_R.v2[1] - OPTIMUM["v2"]) <= bound


def test_optimum_is_a_local_maximum(around_the_optimum):
    """v2 at the optimum exceeds v2 at each perturbed point by more than both estimates."""
    over_R, over_xi = around_the_optimum
    best, best_error = over_R.v2[1], over_R.error_estimate[1]
    others = [(over_R.v2[i], over_R.error_estimate[i]) for i in (0, 2)] + [
        (s.v2[0], s.error_estimate[0]) for s in over_xi]
    for value, error in others:
        assert best - value > best_error + error, (best, value)


def test_optimum_agrees_with_a_coarse_grid_search():
    """A 4 x 4 grid on the coarse level (the level of the Nelder-Mead search): its best
    point is a neighbour of the optimum and not above it."""
    xi_grid, R_grid = np.array([0.4, 0.5, 0.6, 0.7]), np.array([2.5, 5.0, 10.0, 20.0])
    delta, densities = OPTIMUM["delta"], (OPTIMUM["sigma_a"], OPTIMUM["sigma_b"])
    values = np.array([solve_small_amplitude(x, delta, *densities, R=R_grid,
                                             mesh="coarse").v2 for x in xi_grid])
    i, j = np.unravel_index(np.argmax(values), values.shape)
    assert abs(xi_grid[i] - OPTIMUM["xi"]) <= 0.1
    assert abs(np.log(R_grid[j] / OPTIMUM["R"])) <= np.log(2.0)
    assert values.max() <= OPTIMUM["v2"] + 3 * error_estimate(OPTIMUM["v2"],
                                                              OPTIMUM["v2_coarse"])


def test_models_columns_are_the_optimize_small_amplitude_results():
    table = optimum_table(OPTIMUM["delta"], OPTIMUM["sigma_a"], OPTIMUM["sigma_b"])
    assert table["source"].str.startswith("cache: twosphere").all()
    paper = small_amplitude_optimum_table(OPTIMUM["delta"], sigma_a=OPTIMUM["sigma_a"],
                                          sigma_b=OPTIMUM["sigma_b"], models=PAPER_MODELS)
    ours = table.set_index("model")
    for row in paper.itertuples():
        for column in ("xi_x", "R_2xx", "V_2xx_per_eps2"):
            assert ours.loc[row.model, column] == pytest.approx(getattr(row, column),
                                                                rel=1e-12)
    # every model's own V_2xx is its small-amplitude v2 at its optimum
    for model in table["model"][1:]:
        r = ours.loc[model]
        assert small_amplitude_v2(model, xi=r.xi_x, delta=r.delta, R=r.R_2xx,
                                  sigma_a=r.sigma_a, sigma_b=r.sigma_b) == pytest.approx(
            r.V_2xx_per_eps2, rel=1e-9)


def test_the_extension_optimum_is_an_interior_maximum():
    found = model_small_amplitude_optimum("oseen-dipole-streaming", 3.0)
    assert found["status"] == 0
    best = found["V_2xx_per_eps2"]
    for dxi, factor in ((0.03, 1.0), (-0.03, 1.0), (0.0, 1.2), (0.0, 1 / 1.2)):
        assert small_amplitude_v2("oseen-dipole-streaming", xi=found["xi_x"] + dxi,
                                  delta=3.0, R=found["R_2xx"] * factor) < best
