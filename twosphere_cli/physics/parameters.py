"""The swimmer's parameters, their dimensionless groups, and the validity rules.

A :class:`Swimmer` holds the dimensional parameters of Sec. I of the paper (radii ``a, b``,
mean distance ``d``, stroke amplitude ``f``, fluid viscosity ``eta`` and density ``rho``,
sphere densities ``rho_a, rho_b`` and angular frequency ``omega``) as numpy arrays broadcast
to one shape, so that every function of the numeric core evaluates a whole parameter grid at
once.

A swimmer given by its dimensionless groups (Eq. 4.4)

    xi = b/a,  delta = d/a,  eps = f/a,  sigma_a = rho_a/rho,  sigma_b = rho_b/rho,
    R = a^2 omega rho / eta

is represented in the natural units ``a = omega = eta = 1``, in which ``rho = R`` and
``rho_a = R sigma_a``.  The velocity function ``V = mean(U)/(a omega)`` (Eq. 1.2) does not
depend on that choice.
"""

from __future__ import annotations

import dataclasses
import numbers
from typing import Any

import numpy as np

from ..errors import ParameterError

__all__ = [
    "GROUPS",
    "Swimmer",
    "as_float_array",
    "overlapping",
    "scale_number",
    "distinct_digits",
    "speed_from_velocity_function",
    "table1_groups",
]

#: The dimensionless groups of Eq. 4.4 (the arguments of :meth:`Swimmer.from_groups`).
GROUPS = ("xi", "delta", "eps", "R", "sigma_a", "sigma_b")

# Touching at closest approach (f = d - a - b) is allowed; a relative slack of a few ulps
# lets ``eps = delta - 1 - xi`` computed in floating point count as touching.
_CONTACT_SLACK = 1e-12


def as_float_array(name: str, value: Any) -> np.ndarray:
    """``value`` as a float array, refusing what is not a finite real number.

    Strings (even ``"0.5"``), booleans, complex numbers and objects that are not real
    numbers raise :class:`~twosphere_cli.errors.ParameterError` (a ``ValueError``) naming
    the parameter; so do NaN and infinity.
    """
    raw = np.asarray(value)
    kind = raw.dtype.kind
    if kind == "O":
        flat = raw.ravel()
        if not all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))
                   for v in flat):
            raise ParameterError(f"{name} = {value!r} is not a number")
    elif kind not in "iuf":
        what = {"b": "a boolean", "U": "a string", "S": "a string", "c": "complex"}.get(
            kind, f"of type {raw.dtype}")
        raise ParameterError(f"{name} = {value!r} is not a number ({what})")
    array = raw.astype(float)
    if not np.all(np.isfinite(array)):
        raise ParameterError(
            f"{name} must be finite (got {_first_bad(array, ~np.isfinite(array))})")
    return array


def _first_bad(array: np.ndarray, bad: np.ndarray) -> str:
    values = np.broadcast_to(array, bad.shape)[bad]
    return f"{values.flat[0]:g}" if values.size else "?"


def overlapping(f, d, a, b):
    """Where the spheres overlap at closest approach, ``f > d - a - b`` (elementwise).

    Touching (``f = d - a - b``) is allowed, to a relative slack of a few ulps of ``d``, so
    that ``eps = delta - 1 - xi`` computed in floating point counts as touching.  In the
    groups: ``overlapping(eps, delta, 1, xi)``.
    """
    return np.asarray(f) > np.asarray(d) - a - b + _CONTACT_SLACK * np.asarray(d)


def scale_number(a, omega, rho, eta):
    """The scale number ``R = a^2 omega rho / eta`` (Sec. I), elementwise."""
    return np.asarray(a) ** 2 * omega * rho / eta


def distinct_digits(x: float, y: float) -> tuple[str, str]:
    """``x`` and ``y`` printed with the fewest significant digits (at least 6) that tell
    them apart, so that an overlap is never reported as ``f = 4 > d - a - b = 4``."""
    for digits in range(6, 18):
        left, right = f"{x:.{digits}g}", f"{y:.{digits}g}"
        if left != right:
            return left, right
    return left, right


def _require(name: str, array: np.ndarray, ok: np.ndarray, allowed: str) -> None:
    if not np.all(ok):
        raise ParameterError(
            f"{name} = {_first_bad(array, ~ok)} is not allowed; {name} must be {allowed}")


@dataclasses.dataclass(frozen=True)
class Swimmer:
    """A two-sphere swimmer with prescribed stroke ``x(t) = d + f sin(omega t)`` (Eq. 1.1).

    Parameters
    ----------
    a, b : array_like
        Sphere radii, ``> 0``.
    d : array_like
        Mean centre-to-centre distance, ``> 0``.
    f : array_like
        Stroke amplitude, ``0 <= f <= d - a - b`` (the spheres never overlap; touching at
        closest approach is allowed).
    eta : array_like
        Fluid shear viscosity, ``> 0``.
    rho, rho_a, rho_b : array_like
        Mass densities of the fluid and of the two spheres, ``>= 0``.
    omega : array_like
        Angular frequency of the stroke, ``> 0``.

    Raises
    ------
    ParameterError
        (a ``ValueError``) if any value is not a finite real number or is outside its
        allowed range; the message names the parameter and the range.

    Notes
    -----
    All fields are stored as float arrays broadcast to a common shape (``shape``).  Use
    :meth:`from_groups` for the dimensionless groups of Eq. 4.4 and :meth:`from_units` for
    dimensional input.
    """

    a: np.ndarray
    b: np.ndarray
    d: np.ndarray
    f: np.ndarray
    eta: np.ndarray
    rho: np.ndarray
    rho_a: np.ndarray
    rho_b: np.ndarray
    omega: np.ndarray

    def __post_init__(self) -> None:
        names = [field.name for field in dataclasses.fields(self)]
        arrays = [as_float_array(name, getattr(self, name)) for name in names]
        try:
            arrays = np.broadcast_arrays(*arrays)
        except ValueError:
            shapes = ", ".join(f"{n}{np.shape(x)}" for n, x in zip(names, arrays))
            raise ParameterError(f"parameter shapes do not broadcast: {shapes}") from None
        for name, array in zip(names, arrays):
            object.__setattr__(self, name, array)
        for name in ("a", "b", "d", "eta", "omega"):
            _require(name, getattr(self, name), getattr(self, name) > 0, "> 0")
        for name in ("rho", "rho_a", "rho_b", "f"):
            _require(name, getattr(self, name), getattr(self, name) >= 0, ">= 0")
        gap = self.d - self.a - self.b
        overlap = overlapping(self.f, self.d, self.a, self.b)
        if np.any(overlap):
            i = np.flatnonzero(overlap.ravel())[0]
            f, g = self.f.ravel()[i], gap.ravel()[i]
            xi, delta, eps = (x.ravel()[i] / self.a.ravel()[i] for x in (self.b, self.d, self.f))
            f_text, g_text = distinct_digits(f, g)
            eps_text, limit_text = distinct_digits(eps, delta - 1 - xi)
            raise ParameterError(
                f"the spheres overlap: f = {f_text} > d - a - b = {g_text} "
                f"(eps = {eps_text} > delta - 1 - xi = {limit_text}); "
                "the stroke amplitude must satisfy f <= d - a - b"
            )

    # ----------------------------------------------------------------- constructors
    @classmethod
    def from_groups(cls, *, xi, delta, eps, R, sigma_a=1.0, sigma_b=1.0) -> "Swimmer":
        """Swimmer from the dimensionless groups of Eq. 4.4, in units ``a = omega = eta = 1``.

        Parameters
        ----------
        xi : array_like
            Radius ratio ``b/a``, ``> 0``.
        delta : array_like
            Distance ratio ``d/a``; ``delta >= 1 + xi + eps``.
        eps : array_like
            Amplitude ratio ``f/a``, ``>= 0``.
        R : array_like
            Scale number ``a^2 omega rho / eta``, ``>= 0``.
        sigma_a, sigma_b : array_like
            Density ratios ``rho_a/rho`` and ``rho_b/rho``, ``>= 0``.
        """
        groups = {
            name: as_float_array(name, value)
            for name, value in dict(
                xi=xi, delta=delta, eps=eps, R=R, sigma_a=sigma_a, sigma_b=sigma_b
            ).items()
        }
        for name in ("xi", "delta"):
            _require(name, groups[name], groups[name] > 0, "> 0")
        for name in ("eps", "R", "sigma_a", "sigma_b"):
            _require(name, groups[name], groups[name] >= 0, ">= 0")
        R = groups["R"]
        return cls(
            a=1.0,
            b=groups["xi"],
            d=groups["delta"],
            f=groups["eps"],
            eta=1.0,
            rho=R,
            rho_a=R * groups["sigma_a"],
            rho_b=R * groups["sigma_b"],
            omega=1.0,
        )

    @classmethod
    def from_units(cls, *, a, b, d, f, eta, rho, rho_a, rho_b, omega) -> "Swimmer":
        """Swimmer from dimensional values in any consistent system of units."""
        return cls(a=a, b=b, d=d, f=f, eta=eta, rho=rho, rho_a=rho_a, rho_b=rho_b, omega=omega)

    # ----------------------------------------------------------------- groups
    @property
    def shape(self) -> tuple[int, ...]:
        return self.a.shape

    @property
    def xi(self) -> np.ndarray:
        return self.b / self.a

    @property
    def delta(self) -> np.ndarray:
        return self.d / self.a

    @property
    def eps(self) -> np.ndarray:
        return self.f / self.a

    @property
    def R(self) -> np.ndarray:
        """Scale number ``a^2 omega rho / eta`` (Sec. I)."""
        return scale_number(self.a, self.omega, self.rho, self.eta)

    @property
    def sigma_a(self) -> np.ndarray:
        """``rho_a / rho`` (Eq. 4.4); infinite for a fluid of zero density."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.rho > 0, self.rho_a / self.rho, np.inf)

    @property
    def sigma_b(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.rho > 0, self.rho_b / self.rho, np.inf)

    def groups(self) -> dict[str, np.ndarray]:
        """The dimensionless groups ``xi, delta, eps, R, sigma_a, sigma_b``."""
        return dict(
            xi=self.xi, delta=self.delta, eps=self.eps, R=self.R,
            sigma_a=self.sigma_a, sigma_b=self.sigma_b,
        )

    # ----------------------------------------------------------------- array helpers
    def expand(self, axes: int = 1) -> "Swimmer":
        """The same swimmer with ``axes`` trailing length-1 axes, to broadcast against time."""
        index = (...,) + (None,) * axes
        return _unchecked(self, {name: getattr(self, name)[index] for name in _FIELDS})

    def __getitem__(self, index) -> "Swimmer":
        return _unchecked(self, {name: getattr(self, name)[index] for name in _FIELDS})

    def ravel(self) -> "Swimmer":
        return _unchecked(self, {name: getattr(self, name).ravel() for name in _FIELDS})

    def flat(self) -> "Swimmer":
        """The swimmer with 1-D fields, as views where possible (unlike :meth:`ravel`,
        broadcast fields of a 1-D swimmer are not copied)."""
        return _unchecked(self, {name: getattr(self, name).reshape(-1) for name in _FIELDS})


_FIELDS = tuple(field.name for field in dataclasses.fields(Swimmer))


def _unchecked(template: Swimmer, values: dict[str, np.ndarray]) -> Swimmer:
    """A Swimmer built from already validated arrays (no re-validation: views only)."""
    new = object.__new__(Swimmer)
    for name, value in values.items():
        object.__setattr__(new, name, value)
    return new


def speed_from_velocity_function(V, swimmer: Swimmer) -> np.ndarray:
    """Mean swimming speed ``V a omega`` in the swimmer's units (Eq. 1.2)."""
    return np.asarray(V) * swimmer.a * swimmer.omega


def table1_groups(R_a, S_a):
    """Convert Table I's ``(R_a, S_a)`` to ``(R, sigma)`` with ``rho_a = rho_b``.

    ``R_a = a^2 omega rho_a / eta`` and ``S_a = rho / rho_a`` (Sec. VIII), so ``R = R_a S_a``
    and ``sigma_a = sigma_b = 1/S_a``.
    """
    R_a = np.asarray(R_a, dtype=float)
    S_a = np.asarray(S_a, dtype=float)
    return R_a * S_a, 1.0 / S_a
