"""The public Python API: broadcasting, scalars, units, validation."""

from __future__ import annotations

import numpy as np
import pytest

import twosphere_cli as ts
from twosphere_cli.physics.parameters import Swimmer, table1_groups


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
