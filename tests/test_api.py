"""The public Python API: broadcasting, scalars, units, validation."""

from __future__ import annotations

import numpy as np
import pytest

import twosphere_cli as ts
from twosphere_cli.physics.parameters import Swimmer, table1_groups
from twosphere_cli.solvers import parse_status


def test_scalar_in_float_out():
    V = ts.velocity(xi=0.5, delta=3.5, eps=2, R=3.117)
    assert isinstance(V, float)


@pytest.mark.parametrize("method", list(ts.METHODS))
def test_broadcasting(method):
    R = np.array([[0.5], [2.0]])
    eps = np.array([0.5, 1.0, 1.5])
    V = ts.velocity(xi=0.5, delta=3.5, eps=eps, R=R, method=method)
    assert V.shape == (2, 3)
    for i in range(2):
        for j in range(3):
            assert V[i, j] == pytest.approx(
                ts.velocity(xi=0.5, delta=3.5, eps=eps[j], R=R[i, 0], method=method), rel=1e-12)


# test_units_round_trip restated R = a^2 omega rho/eta; tests/test_units.py checks the
# units against a change of units and time stepping instead.


def test_table1_groups():
    R, sigma = table1_groups([0.1, 50], [1, 2])
    np.testing.assert_allclose(R, [0.1, 100])
    np.testing.assert_allclose(sigma, [1, 0.5])


BAD = [
    (dict(xi=0.5, delta=3.5, eps=2.5, R=1), "overlap"),
    (dict(xi=-0.5, delta=3.5, eps=1, R=1), "xi"),
    (dict(xi=0.5, delta=0, eps=1, R=1), "delta"),
    (dict(xi=0.5, delta=3.5, eps=-1, R=1), "eps"),
    (dict(xi=0.5, delta=3.5, eps=1, R=-1), "R"),
    (dict(xi=0.5, delta=3.5, eps=1, R=1, sigma_a=-1), "sigma_a"),
    (dict(xi=0.5, delta=3.5, eps=1, R=np.nan), "R must be finite"),
    (dict(xi=0.5, delta=3.5, eps=1, R=np.inf), "R must be finite"),
    (dict(xi="half", delta=3.5, eps=1, R=1), "xi = 'half' is not a number"),
    (dict(xi="0.5", delta=3.5, eps=1, R=1), "xi = '0.5' is not a number"),
    (dict(xi=0.5, delta=3.5, eps=True, R=1), "eps = True is not a number"),
    (dict(xi=0.5, delta=3.5, eps=1, R=[1, "2"]), "R = .* is not a number"),
    (dict(xi=0.5, delta=3.5, eps=1, R=1j), "R = 1j is not a number"),
    (dict(xi=0.5, delta=3.5, eps=1, R=1, method="exact", harmonics=3), "takes no option 'harmonics'"),
    (dict(xi=0.5, delta=3.5, eps=1, R=1, model="stokes"), "allowed: oseen, oseen-star, oseen-dipole"),
    (dict(xi=0.5, delta=3.5, eps=1, R=1, method="magic"), "allowed: first-harmonic, harmonics, exact"),
    (dict(xi=0.5, delta=3.5, eps=1, R=1, method="harmonics", harmonics=0), "harmonics"),
]


@pytest.mark.parametrize("kwargs, message", BAD)
def test_invalid_input_names_the_parameter(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ts.velocity(**kwargs)
    with pytest.raises(ts.ParameterError):  # the CLI maps it to exit 2
        ts.velocity(**kwargs)


def test_models_and_methods_are_objects_too():
    from twosphere_cli.physics.models import OSEEN_STAR

    by_name = ts.velocity(xi=0.5, delta=3.5, eps=2, R=3.117, model="oseen-star",
                          method="harmonics", harmonics=12)
    by_object = ts.velocity(xi=0.5, delta=3.5, eps=2, R=3.117, model=OSEEN_STAR,
                            method=ts.HarmonicBalance(harmonics=12))
    assert by_name == by_object


def test_untrusted_values_warn_and_say_why():
    """A value below the rounding floor (R = 1e-16) or not converged (N = 2) warns; a
    trusted one does not.  The solution carries status, converged and notes per point."""
    import warnings

    with pytest.warns(ts.TrustWarning, match="1 of 2 point"):
        ts.velocity(xi=0.5, delta=3.5, eps=2, R=[1e-16, 3.117], model="oseen", method="exact")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ts.velocity(xi=0.5, delta=3.5, eps=2, R=3.117, method="exact")
    result = ts.solution(xi=0.5, delta=3.5, eps=2, R=[1e-16, 3.117], model="oseen",
                         method="exact")
    assert list(result.converged) == [False, True]
    assert "rounding floor" in result.notes[0] and result.notes[1] == ""
    assert result.status[0] & ts.Status.ROUNDING_FLOOR
    with pytest.warns(ts.TrustWarning, match="not converged"):
        ts.velocity(xi=0.5, delta=3.5, eps=2, R=3.117, method="harmonics", harmonics=2)


@pytest.mark.parametrize("name, value", [("a", 0), ("b", -1), ("d", 0), ("eta", 0), ("omega", 0),
                                         ("rho", -1), ("rho_a", -1), ("rho_b", -1), ("f", -1)])
def test_invalid_units(name, value):
    values = dict(a=1, b=0.5, d=3.5, f=1, eta=1, rho=1, rho_a=1, rho_b=1, omega=1)
    values[name] = value
    with pytest.raises(ValueError, match=rf"^{name} = "):
        ts.mean_swimming_speed(**values)


def test_overlap_message_gives_numbers():
    with pytest.raises(ValueError, match=r"f = 3 > d - a - b = 2"):
        Swimmer.from_units(a=1, b=0.5, d=3.5, f=3, eta=1, rho=1, rho_a=1, rho_b=1, omega=1)


def test_touching_is_allowed_and_finite():
    for method in ts.METHODS:
        # at contact harmonic balance needs more than the default N = 8 to reach 1e-6
        options = {"harmonics": 20} if method == "harmonics" else {}
        result = ts.solution(xi=0.5, delta=3.5, eps=3.5 - 1 - 0.5, R=3.0, method=method,
                             **options)
        assert np.isfinite(result.V) and result.V > 0 and result.converged


def test_version_is_exposed():
    assert ts.__version__ and ts.__version__ != "0+unknown"


def test_the_examples_in_the_docstrings_run():
    import doctest

    failures, tried = doctest.testmod(ts, verbose=False)
    assert tried and failures == 0


# ----------------------------------------------------------------------------- one route
def _same_table(csv_path, frame):
    """The CSV the command wrote and the API's DataFrame: the same columns in the same order,
    numbers to the CSV's 12 digits, statuses and notes identical."""
    import pandas as pd

    written = pd.read_csv(csv_path)
    text = pd.read_csv(csv_path, dtype=str, keep_default_na=False)
    assert list(written.columns) == list(frame.columns)
    assert len(written) == len(frame)
    for column in frame.columns:
        ours = frame[column].reset_index(drop=True)
        if column in ("model", "method", "note", "stroke"):
            assert list(text[column]) == list(ours.fillna("").astype(str)), column  # NaN: empty
        elif column == "status":  # names in the file, the integers in Python
            assert list(parse_status(text[column].to_numpy(object))) == list(ours), column
        else:
            np.testing.assert_allclose(written[column].to_numpy(dtype=float),
                                       ours.to_numpy(dtype=float), rtol=1e-11, atol=0,
                                       equal_nan=True, err_msg=column)


def test_ts_sweep_and_the_command_line_build_one_table(tmp_path, monkeypatch):
    """ts.sweep calls the study-level table the velocity and sweep-R recipes call (the CLI
    through its chunked evaluator): numbers, columns, status and notes are the same, here
    with notes of every kind (an overlap skipped, V^(1) far from exact, the extension
    outside its validated range)."""
    from tests.conftest import invoke

    monkeypatch.chdir(tmp_path)
    result = invoke("velocity", "--xi", 0.5, "--delta", 3.5, "--eps", "0.5,2,2.6",
                    "--R", "0.05,1,30", "--method", "first-harmonic", "--method", "exact",
                    "--model", "oseen-dipole-streaming", "--skip-invalid", "--out", "v", "-q")
    assert result.exit_code == 0, result.output
    frame = ts.sweep(xi=0.5, delta=3.5, eps=[0.5, 2, 2.6], R=[0.05, 1, 30],
                     method=["first-harmonic", "exact"], skip_invalid=True,
                     model="oseen-dipole-streaming")
    notes = " ".join(frame["note"])
    for needle in ("skipped", "validated for"):
        assert needle in notes, needle
    assert (frame["V1_vs_exact"].abs() > 0.1).any()  # V^(1) far from exact: a column
    _same_table(tmp_path / "v" / "velocity.csv", frame)

    result = invoke("sweep-R", "--over", "eps", "--xi", 0.625, "--delta", 3.5,
                    "--eps", "0.5,1", "--sigma-a", 8, "--sigma-b", 8, "--model", "oseen",
                    "--model", "oseen-dipole", "--out", "p", "--no-figure", "-q")
    assert result.exit_code == 0, result.output
    peaks = ts.sweep(over="eps", xi=0.625, delta=3.5, eps=[0.5, 1], sigma_a=8, sigma_b=8,
                     model=["oseen", "oseen-dipole"])
    _same_table(tmp_path / "p" / "sweep-eps.csv", peaks)

    result = invoke("sweep-R", "--xi", 0.5, "--delta", "3.5,4", "--eps", 2, "--R", "0.5:5:3",
                    "--curve", "exact", "--curve", "asymptotic", "--curve", "hubert",
                    "--out", "r", "--no-figure", "-q")
    assert result.exit_code == 0, result.output
    curves = ts.sweep(xi=0.5, delta=[3.5, 4], eps=2, R=np.linspace(0.5, 5, 3),
                      curves=["exact", "asymptotic", "hubert"])
    assert list(curves["R"][:3]) == [0.5, 2.75, 5.0]  # V(R): R varies fastest
    _same_table(tmp_path / "r" / "sweep-R.csv", curves)


def test_api_errors_name_the_argument_without_flags():
    """Validation comes from the numeric core and the study tables: ValueErrors naming the
    argument, never a command-line flag."""
    cases = [
        (lambda: ts.sweep(xi=0.5, delta=3.5, eps=2), "R is missing"),
        (lambda: ts.sweep(over="eps", xi=0.5, delta=3.5, eps=[1, 2], R=1), "R does not apply"),
        (lambda: ts.sweep(xi=[[0.5]], delta=3.5, eps=1, R=1), "xi has shape"),
        (lambda: ts.sweep(xi=-0.5, delta=3.5, eps=1, R=1), "xi = -0.5 is not allowed"),
        (lambda: ts.sweep(xi=0.5, delta=3.5, eps=1, over="omega"), "over = 'omega'"),
        (lambda: ts.sweep(xi=0.5, delta=3.5, eps=1, R=1, model="stokes"), "stokes"),
        (lambda: ts.sweep(xi=0.5, delta=3.5, eps=1, R=1, method="exact", harmonics=3),
         "harmonics = 3 applies only with method harmonics"),
        (lambda: ts.sweep(xi=0.5, delta=3.5, eps=3, R=[1, 2], skip_invalid=True),
         "every point of the grid has overlapping spheres"),
        (lambda: ts.optimize(delta=2), "delta must be > 2"),
        (lambda: ts.optimize(delta=3, small_amplitude=True, method="exact"),
         "method does not apply with small_amplitude"),
        (lambda: ts.expand(xi=0.5, delta=3.5, R=[1, 2]), "R must be a single number"),
        (lambda: ts.power(table1=True, xi=0.7), "xi does not apply with table1: "),
        (lambda: ts.power(R_a=[1, 2], S_a=[1], grid=False), "as many R_a as S_a"),
        (lambda: ts.navier_stokes(R=[0, 1]), "R must be > 0"),
    ]
    for call, message in cases:
        with pytest.raises(ValueError, match=message) as caught:
            call()
        assert "--" not in str(caught.value) and "\n" not in str(caught.value), message
