"""The relaxation analogy of Sec. IV (Fig. 1): absorption of one and of two relaxation poles.

Equation numbers are those of the printed paper, which its caption of Fig. 1 and its text
use; the LaTeX labels after the duplicated label 4.9 are one lower (docs/errata.md, entry
``eq-numbering``).

References
----------
.. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
   swimmer", arXiv:2206.05272 (2022), Eqs. 4.10-4.13 and Fig. 1.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..solvers import flag_non_finite, status_notes

__all__ = ["absorption", "two_pole_absorption", "relaxation_table"]


def absorption(omega, chi0=1.0, gamma=1.0):
    """``chi''(omega) = chi_0 gamma omega / (gamma^2 + omega^2)`` (Eq. 4.12).

    The imaginary part of ``chi(omega) = chi_0 gamma / (gamma - i omega)`` (Eq. 4.11); the
    same frequency dependence as ``V^(1)(R) = A R/(B + C R^2)`` (Eq. 4.5).
    """
    omega = np.asarray(omega, dtype=float)
    return chi0 * gamma * omega / (gamma**2 + omega**2)


def two_pole_absorption(omega, chi0=1.0, gamma=1.0, chi02=-1.0, gamma2=10.0):
    """``chi''_2(omega)``: Eq. 4.12 plus a second pole ``chi_02 gamma_2/(gamma_2 - i omega)``
    (Eq. 4.13).  With a negative residue it reverses sign at high frequency."""
    return absorption(omega, chi0, gamma) + absorption(omega, chi02, gamma2)


def relaxation_table(omega, chi0=1.0, gamma=1.0, chi02=-1.0, gamma2=10.0) -> pd.DataFrame:
    """Fig. 1 data: ``omega``, ``chi''`` and ``chi''_2``, with a ``status`` like every table
    (``NON_FINITE_OUTPUT`` where a value overflowed, else 0) and its ``note``."""
    omega = np.asarray(omega, dtype=float)
    with np.errstate(all="ignore"):
        single = absorption(omega, chi0, gamma)
        two = two_pole_absorption(omega, chi0, gamma, chi02, gamma2)
    status = flag_non_finite(np.zeros(omega.shape), single, two)
    return pd.DataFrame({"omega": omega, "chi_single": single, "chi_two_poles": two,
                         "status": status, "note": status_notes(status)})
