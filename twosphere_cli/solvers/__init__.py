"""Three ways to solve Eq. 2.5, behind one interface.

``solve(swimmer, model, method, **options)`` takes a method name or a method object, the way
:func:`scipy.integrate.solve_ivp` takes a method string or an ``OdeSolver`` class; every
method returns a :class:`Solution` with a per-point :class:`Status`.

=================== =================== ==========================================
name                class               options (defaults)
=================== =================== ==========================================
``first-harmonic``  :class:`FirstHarmonic`  ``moments="auto"``, ``samples=256``
``harmonics``       :class:`HarmonicBalance` ``harmonics=8``, ``rtol=1e-6``,
                                        ``estimate_error=True``
``exact``           :class:`ExactPeriodic`  ``rtol=1e-10``, ``max_samples=512``
=================== =================== ==========================================
"""

from __future__ import annotations

from .base import METHODS, Method, register_method, resolve_method, solve
from .first_harmonic import FirstHarmonic
from .harmonic_balance import HarmonicBalance
from .periodic import ExactPeriodic
from .result import (UNTRUSTED, ScalingForm, Solution, Status, combine_notes, flag_non_finite,
                     parse_status, rounding_floor, status_names, status_notes, trusted)

__all__ = [
    "METHODS",
    "Method",
    "FirstHarmonic",
    "HarmonicBalance",
    "ExactPeriodic",
    "register_method",
    "resolve_method",
    "solve",
    "Solution",
    "ScalingForm",
    "Status",
    "UNTRUSTED",
    "trusted",
    "flag_non_finite",
    "status_notes",
    "status_names",
    "parse_status",
    "combine_notes",
    "rounding_floor",
]
