"""Three ways to solve Eq. 2.5, behind one interface (SPEC section 3).

``solve(swimmer, model, method)`` maps a method name to its implementation, the way
``scipy.integrate.solve_ivp`` maps method strings to solvers; every method returns a
:class:`Solution`.
"""

from __future__ import annotations

from ..params import Swimmer, check_model
from .first_harmonic import solve_first_harmonic
from .harmonic_balance import solve_harmonics
from .periodic import solve_exact
from .result import ScalingForm, Solution

__all__ = ["METHODS", "solve", "check_method", "Solution", "ScalingForm"]

#: Method name -> implementation; all take ``(swimmer, model, **options)``.
METHODS = {
    "first-harmonic": solve_first_harmonic,
    "harmonics": solve_harmonics,
    "exact": solve_exact,
}


def check_method(method: str) -> str:
    """Return ``method`` if it names one of :data:`METHODS`, else raise ``ValueError``."""
    if method not in METHODS:
        raise ValueError(f"method = {method!r} is not known; allowed: {', '.join(METHODS)}")
    return method


def solve(swimmer: Swimmer, model: str = "oseen-dipole", method: str = "first-harmonic", *,
          harmonics: int = 8, **options) -> Solution:
    """Solve Eq. 2.5 for every parameter point of ``swimmer``.

    Parameters
    ----------
    swimmer : Swimmer
        Parameter arrays (any broadcast shape).
    model : {"oseen", "oseen-star", "oseen-dipole"}
    method : {"first-harmonic", "harmonics", "exact"}
        ``first-harmonic``: the paper's ``V^(1)`` (Eq. 3.5); ``harmonics``: harmonic balance
        of order ``harmonics``; ``exact``: the periodic solution (integrating factor).
    harmonics : int
        Order ``N`` for ``method="harmonics"`` (ignored otherwise).
    **options
        Passed to the method (e.g. ``moments="quadrature"`` for ``first-harmonic``,
        ``samples``/``modes`` for ``exact``).

    Returns
    -------
    Solution
    """
    check_model(model)
    solver = METHODS[check_method(method)]
    if method == "harmonics":
        options["harmonics"] = harmonics
    return solver(swimmer, model, **options)
