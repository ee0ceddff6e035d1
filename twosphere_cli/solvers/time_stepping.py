"""Reference: time-stepping Eq. 2.5 with ``scipy.integrate.solve_ivp`` (slow, one point a call).

This is what a user without the spectral methods would do.  It is kept as an independent
numerical treatment of the equation of motion to test the other methods against, and as the
baseline of the benchmark; it is not one of the three production methods.

Two ways to reach the periodic solution are offered:

``shooting``
    Eq. 2.5 is linear in ``P = M U``, so one period integrated from ``P(0) = 0`` and the
    homogeneous solution from ``P(0) = 1`` fix the periodic initial value exactly.
``transient``
    Start at rest and integrate period after period until the transient has died: the
    change of the period-mean velocity, extrapolated geometrically, is below ``rtol``.
"""

from __future__ import annotations

import numpy as np

from ..physics.parameters import Swimmer
from ..physics.models import Model, get_model

__all__ = ["time_stepping_velocity"]


def _right_hand_side(swimmer: Swimmer, model: Model):
    omega = float(swimmer.omega)

    def rhs(tau, state):
        # state = (P, C, P_h, C_h): forced and homogeneous P = M U and centre position C.
        x = swimmer.d + swimmer.f * np.sin(tau)
        friction = float(model.friction(x, swimmer))
        mass = float(model.mass(x, swimmer))
        drive = float(model.impetus(tau, swimmer))
        rate = friction / (omega * mass)
        P, _, P_h, _ = state
        return [drive / omega - rate * P, P / (omega * mass), -rate * P_h, P_h / (omega * mass)]

    return rhs


def time_stepping_velocity(swimmer: Swimmer, model="oseen-dipole", *,
                           strategy: str = "shooting", rtol: float = 1e-11,
                           max_periods: int = 2000) -> float:
    """Velocity function ``V`` of one scalar swimmer by time-stepping Eq. 2.5.

    Parameters
    ----------
    swimmer : Swimmer
        A single parameter point (all fields scalar) with non-zero masses.
    model : str or Model
        Any model: only its ``friction``, ``mass`` and ``impetus`` are used (the force of
        non-zero mean of a model that has one included).
    strategy : {"shooting", "transient"}
    rtol : float
        Relative tolerance of the integrator (``atol`` is scaled from it).
    max_periods : int
        Limit for ``strategy="transient"``.

    Returns
    -------
    float
        ``mean(U) / (a omega)``.
    """
    # lazy: scipy.integrate imports scipy.optimize, half a second of every start of the CLI
    from scipy.integrate import solve_ivp

    model = get_model(model)
    if swimmer.a.size != 1:
        raise ValueError("time_stepping_velocity takes one parameter point")
    if not np.all(model.mass(swimmer.d, swimmer) > 0):
        raise ValueError("time-stepping needs a non-zero mass")
    rhs = _right_hand_side(swimmer, model)
    scale = float(swimmer.a * swimmer.omega)
    period = 2 * np.pi
    options = dict(method="DOP853", rtol=rtol, atol=rtol * 1e-6)
    if strategy == "shooting":
        end = solve_ivp(rhs, (0.0, period), [0.0, 0.0, 1.0, 0.0], **options).y[:, -1]
        P_end, C_end, H_end, CH_end = end
        start = P_end / (1 - H_end)  # periodic P(0)
        return (C_end + start * CH_end) * float(swimmer.omega) / period / scale
    if strategy != "transient":
        raise ValueError(f"strategy = {strategy!r} is not known; allowed: shooting, transient")
    state = [0.0, 0.0, 0.0, 0.0]
    previous, change = np.nan, np.nan
    for _ in range(max_periods):
        state = solve_ivp(rhs, (0.0, period), [state[0], 0.0, 0.0, 0.0], **options).y[:, -1]
        mean = state[1] * float(swimmer.omega) / period / scale
        new_change = abs(mean - previous)
        # The transient decays geometrically, by q per period: the remaining error is about
        # change q / (1 - q).
        q = min(new_change / change, 0.999) if change > 0 else 0.999
        if new_change * q / (1 - q) <= rtol * abs(mean) or new_change == 0:
            return mean
        previous, change = mean, new_change
    raise RuntimeError(f"the transient did not die within {max_periods} periods")
