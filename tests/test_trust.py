"""Numerical trust at the table level: extreme inputs give finite cells or cells with a note.

Each study table is built from inputs that overflow, underflow, vanish or sit on the edge
of a search, and checked with the CSV writer's own guard (every non-finite cell has a note
on its row) and for the status the solver or optimizer should have set.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from twosphere_cli import chunks
from twosphere_cli.studies.sweeps import velocity_chunk
from twosphere_cli.output import _refuse_silent_nan
from twosphere_cli.solvers import Status, combine_notes
from twosphere_cli.studies import asymptotics, expansion, power, sweeps

FIG5 = dict(xi=0.5, delta=3.5, eps=2.0, sigma_a=1.0, sigma_b=1.0)


def velocity(**groups):
    methods = groups.pop("methods", ("first-harmonic", "exact"))
    model = groups.pop("model", "oseen-dipole")
    harmonics = groups.pop("harmonics", 8)
    points = sweeps.combine({**FIG5, **groups})
    return sweeps.velocity_table(points, models=[model], methods=methods, harmonics=harmonics)


def peak(**groups):
    methods = groups.pop("methods", ("first-harmonic", "exact"))
    points = sweeps.combine({k: v for k, v in {**FIG5, **groups}.items() if k != "R"})
    return sweeps.peak_table(points, models=["oseen-dipole"], methods=methods)


#: (name, table builder, the status flag some row must carry)
CASES = [
    ("massless oseen: R_x was inf", lambda: velocity(sigma_a=0.0, sigma_b=0.0, R=3.0,
                                                     model="oseen"), Status.NO_MAXIMUM),
    ("delta 1e300 overflows", lambda: velocity(delta=1e300, R=3.0), Status.NON_FINITE_OUTPUT),
    ("R = 1e-16, bare masses", lambda: velocity(R=1e-16, model="oseen", methods=("exact",)),
     Status.ROUNDING_FLOOR),
    ("R = 0", lambda: velocity(R=0.0), Status.NO_MAXIMUM),
    ("R = 1e300", lambda: velocity(R=1e300), Status.ROUNDING_FLOOR),
    ("harmonics N = 1", lambda: velocity(R=3.117, methods=("harmonics",), harmonics=1),
     Status.NOT_CONVERGED),  # its estimate 2|V_2 - V_1| is 9 % of V at touching
    ("xi = 20, R = 1e4", lambda: velocity(xi=20.0, delta=22.5, eps=0.5, R=1e4,
                                          methods=("harmonics", "exact")),
     Status.NOT_CONVERGED),  # harmonic balance: its rounding loss at stiff rows
    ("peak, eps = 0", lambda: peak(eps=0.0), Status.NO_EXTREMUM),
    ("peak, symmetric swimmer", lambda: peak(xi=1.0, eps=1.0), Status.NO_EXTREMUM),
    ("peak, backward swimmers", lambda: peak(xi=[1.2, 2.0], delta=5.0, eps=1.0), Status.OK),
    ("peak, delta 1e300", lambda: peak(delta=1e300), Status.NON_FINITE_OUTPUT),
    ("optimum, delta 1e290", lambda: sweeps.optimum_table(
        [3.5, 1e290], sigma_a=1.0, sigma_b=1.0, models=["oseen-dipole"],
        methods=["first-harmonic"]), Status.NON_FINITE_OUTPUT),
    ("optimum at xi = 1, exact", lambda: sweeps.optimum_table(
        3.5, sigma_a=3.0, sigma_b=0.0, models=["oseen-dipole"], methods=["exact"]),
     Status.AT_EDGE),
    ("optimum, no stroke", lambda: sweeps.optimum_table(
        3.5, sigma_a=1.0, sigma_b=1.0, models=["oseen-dipole"], methods=["first-harmonic"],
        eps=0.0), Status.NO_EXTREMUM),
    ("expansion, R = 1e300", lambda: expansion.expansion_table(
        xi=0.5, delta=3.5, R=1e300, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
        eps=[0.0, 0.5, 1.0]), Status.ROUNDING_FLOOR),
    ("small amplitude, delta 1e290", lambda: asymptotics.small_amplitude_optimum_table(
        [3.5, 1e290]), Status.NON_FINITE_OUTPUT),
    ("power, no stroke", lambda: power.power_table(R_a=1.0, S_a=1.0, xi=0.5, delta=3.5,
                                                   eps=0.0), Status.OK),
]


@pytest.mark.parametrize("name, build, flag", CASES, ids=[c[0] for c in CASES])
def test_every_cell_is_finite_or_noted(name, build, flag):
    table = build()
    _refuse_silent_nan(name, table)  # the writer's guard: raises on a silent NaN or inf
    assert "status" in table and "note" in table
    statuses = table["status"].to_numpy()
    assert np.all((statuses == 0) == (table["note"] == "") | _comparison_noted(table))
    if flag:
        assert np.any(statuses & int(flag)), (name, statuses)
    numeric = table.select_dtypes("number")
    not_finite = ~np.isfinite(numeric.to_numpy(dtype=float))
    applies = _applies(table, numeric)
    assert np.all(table["note"].to_numpy()[np.any(not_finite & applies, axis=1)] != "")


def _comparison_noted(table):
    """Notes a study adds beside the solvers': the cross-method comparison, and an
    efficiency that 0/0 leaves undefined."""
    return (table["note"].str.contains("V1_vs_exact empty", regex=False)
            | table["note"].str.contains("L = V/D_hat is undefined", regex=False))


def _applies(table, numeric):
    """Cells of a column that some row of another method fills (a method-specific column
    is empty on the other methods' rows by design)."""
    if "method" not in table:
        return np.ones(numeric.shape, dtype=bool)
    applies = np.ones(numeric.shape, dtype=bool)
    for j, column in enumerate(numeric.columns):
        for method in table["method"].unique():
            rows = (table["method"] == method).to_numpy()
            if numeric[column][rows].isna().all():
                applies[rows, j] = False
    return applies


def test_the_issue_examples():
    """The examples of the issue, at the table level."""
    massless = velocity(sigma_a=0.0, sigma_b=0.0, R=3.0, model="oseen")
    assert not np.isinf(massless[["R_x", "V_x"]].to_numpy()).any()
    overflow = velocity(delta=1e300, R=3.0, methods=("exact",))
    assert "V" in overflow and "not finite" in overflow.note[0]
    tiny = velocity(R=1e-16, model="oseen", methods=("exact",))
    assert "rounding floor" in tiny.note[0] and tiny.error_estimate[0] > abs(tiny.V[0])
    one = velocity(R=3.117, methods=("harmonics",), harmonics=1)
    assert one.harmonics[0] == 1 and np.isfinite(one.error_estimate[0])
    assert one.error_estimate[0] > 1e-6 * abs(one.V[0])  # N = 1 is far from converged
    assert one.status[0] & Status.NOT_CONVERGED
    backward = peak(xi=[1.2, 2.0], delta=5.0, eps=1.0)
    first = backward[backward.method == "first-harmonic"]
    exact = backward[backward.method == "exact"]
    np.testing.assert_allclose(exact.R_x.to_numpy(), first.R_x.to_numpy(), rtol=0.02)
    assert np.all(exact.V_x < 0) and np.all(exact.status == 0)


def test_velocity_chunk_returns_the_status():
    out = chunks.evaluate(velocity_chunk, dict(xi=0.5, delta=3.5, eps=2.0,
                                                      R=[1e-16, 3.117]),
                          options=dict(model="oseen", method="exact"), chunk_size=1)
    assert out["status"].dtype == np.int64
    assert out["status"][0] & Status.ROUNDING_FLOOR and out["status"][1] == 0
    with pytest.raises(ValueError, match="harmonics"):
        velocity_chunk(model="oseen", method="exact", harmonics=8, xi=0.5, delta=3.5,
                              eps=2.0, R=1.0)


def test_non_finite_groups_of_dimensional_input_are_flagged():
    """Finite dimensional input whose ratios overflow (d/a = 1e400)."""
    out = velocity_chunk(a=1e-200, b=5e-201, d=1e200, f=1e199, eta=1.0, rho=1.0,
                                rho_a=1.0, rho_b=1.0, omega=1.0, method="exact")
    assert out["status"][()] & Status.NON_FINITE_INPUT


# ----------------------------------------------------------------------------- the guard
def test_guard_refuses_inf_and_a_nan_in_a_one_row_table():
    with pytest.raises(RuntimeError, match="infinite"):
        _refuse_silent_nan("t", pd.DataFrame({"R_x": [np.inf], "note": [""]}))
    with pytest.raises(RuntimeError, match="NaN"):
        _refuse_silent_nan("t", pd.DataFrame({"V": [np.nan], "method": ["exact"], "note": [""]}))
    with pytest.raises(RuntimeError, match="NaN"):
        _refuse_silent_nan("t", pd.DataFrame({"V_eps4": [np.nan, 1.0], "note": ["", ""]}))
    _refuse_silent_nan("t", pd.DataFrame({"V": [np.nan], "note": ["not finite: ..."]}))


def test_guard_lets_method_specific_columns_be_empty():
    table = pd.DataFrame({"method": ["first-harmonic", "exact"], "V": [1.0, 1.0],
                          "A": [2.0, np.nan], "error_estimate": [np.nan, 1e-16],
                          "note": ["", ""]})
    _refuse_silent_nan("t", table)
    table.loc[1, "V"] = np.nan  # V applies to every method
    with pytest.raises(RuntimeError, match="NaN value"):
        _refuse_silent_nan("t", table)
    peaks = pd.DataFrame({"method": ["first-harmonic", "exact"], "R_x": [3.1, np.nan],
                          "note": ["", ""]})  # a peak table: every method has an R_x
    with pytest.raises(RuntimeError, match="NaN value"):
        _refuse_silent_nan("t", peaks)


def test_combine_notes_joins_the_non_empty_notes_of_each_row():
    """The vectorized join against the plain rule, row by row, on broadcast columns."""
    rng = np.random.default_rng(3)
    words = np.array(["", "", "", "a", "b; c"], dtype=object)
    first = words[rng.integers(0, words.size, (50, 4))]
    second = words[rng.integers(0, words.size, (50, 4))]
    third = words[rng.integers(0, words.size, 4)]  # broadcast along the rows
    got = combine_notes(first, second, third)
    assert got.shape == (50, 4)
    for i, j in np.ndindex(got.shape):
        parts = [c for c in (first[i, j], second[i, j], third[j]) if c]
        assert got[i, j] == "; ".join(parts)
    assert combine_notes("only", np.array(["", "x"], dtype=object)).tolist() == ["only",
                                                                                "only; x"]
