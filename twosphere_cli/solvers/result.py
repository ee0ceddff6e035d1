"""The one result type every solution method returns, and the status of each point."""

from __future__ import annotations

import dataclasses
import enum
import functools
from typing import Any, Optional

import numpy as np

from ..physics.parameters import Swimmer
from ..physics.models import Model, get_model
from ..physics.moments import Moments

__all__ = [
    "Status",
    "UNTRUSTED",
    "trusted",
    "flag_non_finite",
    "status_notes",
    "status_names",
    "parse_status",
    "combine_notes",
    "ScalingForm",
    "Solution",
    "scaling_form",
    "scaling_terms",
    "rounding_floor",
    "rational_peak",
    "ROUNDING_FACTOR",
]

#: Rounding floor of a mean computed from an oscillation of amplitude ``|U|``:
#: ``ROUNDING_FACTOR * eps_machine * |U|`` (:func:`rounding_floor`).  Measured against
#: high-resolution references, the rounding error of the exact mean stays below about
#: ``eps_machine |U|``; the factor leaves a margin.
ROUNDING_FACTOR = 8.0


class Status(enum.IntFlag):
    """What the solver or optimizer that produced a value knows about it (one per point).

    Flags combine (``Status.NOT_CONVERGED | Status.ROUNDING_FLOOR``); ``Status.OK`` is 0.
    :data:`UNTRUSTED` flags mark values not to be trusted; the others are information.
    :func:`status_notes` turns a status array into the text of a table's ``note``.
    """

    OK = 0
    #: The error estimate exceeds the method's tolerance: ``error_estimate > rtol |V|``,
    #: the same definition in ``exact`` and ``harmonics``.  The estimate is never below the
    #: rounding floor of the mean of the oscillation, ``8 eps max|U|``
    #: (:func:`rounding_floor`): a value whose floor exceeds ``rtol |V|`` is flagged too
    #: (``ROUNDING_FLOOR`` says when ``|V|`` itself is below the floor).  The estimate is
    #: the method's own: that of ``harmonics`` includes its larger rounding loss at stiff
    #: rows.
    NOT_CONVERGED = 1
    #: ``|V|`` is below the rounding floor of the oscillation (``~ eps |U|``): its sign and
    #: digits are rounding noise.
    ROUNDING_FLOOR = 2
    #: No inertia: ``omega M`` is below rounding of ``Z``, solved as ``U = I/Z``.
    NO_INERTIA = 4
    #: A dimensionless group of the input is not finite (its ratios overflowed), which is
    #: why the result is not finite (set together with ``NON_FINITE_OUTPUT``).
    NON_FINITE_INPUT = 8
    #: The result is not finite (inf or NaN): double precision overflowed, or the model's
    #: arithmetic is undefined there (0/0, inf - inf, a NaN of the model's own).
    NON_FINITE_OUTPUT = 16
    #: First harmonic: ``C <= 0`` in ``V^(1) = A R/(B + C R^2)``, no maximum over ``R``.
    NO_MAXIMUM = 32
    #: An optimizer's extremum lies on the edge of its search range.
    AT_EDGE = 64
    #: ``V`` vanishes identically over the search (``eps = 0``, symmetric swimmer, ...):
    #: there is no interior extremum.
    NO_EXTREMUM = 128
    #: A reversal search found no change of sign of ``V`` from + to - beyond its positive
    #: peak in its range (e.g. the paper's models, which never reverse).
    NO_REVERSAL = 256
    #: Not computed: the point was skipped (``--skip-invalid``: its spheres overlap).
    SKIPPED = 512
    #: The point lies outside the range the model is validated for
    #: (:meth:`~twosphere_cli.physics.models.Model.valid`; e.g. the extension model
    #: ``oseen-dipole-streaming`` below ``R = 0.1``): the value is the model's, but the model
    #: is not known to describe the swimmer there.
    OUTSIDE_MODEL_RANGE = 1024


#: The flags of values that are not to be trusted (``converged`` is False).
UNTRUSTED = (Status.NOT_CONVERGED | Status.ROUNDING_FLOOR | Status.NON_FINITE_INPUT
             | Status.NON_FINITE_OUTPUT | Status.AT_EDGE | Status.SKIPPED
             | Status.OUTSIDE_MODEL_RANGE)

def trusted(status) -> np.ndarray:
    """True where no :data:`UNTRUSTED` flag is set in ``status`` (array_like of int)."""
    return (np.asarray(status, dtype=np.int64) & int(UNTRUSTED)) == 0


def flag_non_finite(status, *values) -> np.ndarray:
    """``status`` with ``NON_FINITE_OUTPUT`` where one of ``values`` is not finite and no
    flag explains it already (``NO_EXTREMUM``, ``NO_MAXIMUM``, ``NO_REVERSAL``)."""
    status = np.array(status, dtype=np.int64, copy=True)
    explained = int(Status.NO_EXTREMUM | Status.NO_MAXIMUM | Status.NO_REVERSAL
                    | Status.NON_FINITE_OUTPUT)
    bad = np.logical_or.reduce([~np.isfinite(v) for v in values])
    status[bad & ((status & explained) == 0)] |= int(Status.NON_FINITE_OUTPUT)
    return status


#: The text of ``Status.OK`` in a file (a row without flags); the flags of other rows are
#: their names joined by ``|`` (``NOT_CONVERGED|AT_EDGE``).
OK_TEXT = "OK"


def status_names(status) -> np.ndarray:
    """The status as written in a file: the names of the flags set, joined by ``|`` in the
    order of :class:`Status` (``"NOT_CONVERGED|AT_EDGE"``), ``"OK"`` where none is.

    The inverse of :func:`parse_status`.  One text per distinct value (a large table has
    few): returns an object array of the shape of ``status``.
    """
    status = np.asarray(status, dtype=np.int64)
    values, inverse = np.unique(status.ravel(), return_inverse=True)
    texts = np.empty(values.size, dtype=object)
    texts[:] = [_names_of(value) for value in values.tolist()]
    return texts[inverse].reshape(status.shape)


def _names_of(value: int) -> str:
    """``"A|B"`` of one status value; a bit no flag names stays a number (never lost)."""
    names = [flag.name for flag in Status if flag and value & int(flag)]
    unknown = value & ~_ALL_FLAGS
    return "|".join(names + ([str(unknown)] if unknown else [])) or OK_TEXT


def parse_status(texts) -> np.ndarray:
    """The :class:`Status` integers of statuses as read from a file: flag names joined by
    ``|`` (``"NOT_CONVERGED|AT_EDGE"``), ``"OK"`` or empty for none, or integers (files
    written before the names).  ``ValueError`` names an unknown flag."""
    array = np.asarray(texts)
    if array.dtype.kind in "iu":  # integers already
        return array.astype(np.int64)
    array = array.astype(object)
    known: dict = {}  # one parse per distinct text (a large table has few)
    out = np.array([known[text] if text in known else known.setdefault(text, _parse_one(text))
                    for text in array.reshape(-1).tolist()], dtype=np.int64)
    return out.reshape(array.shape)


def _parse_one(text) -> int:
    """The integer of one status as read from a file (:func:`parse_status`)."""
    if isinstance(text, (int, np.integer)) or (isinstance(text, float) and text.is_integer()):
        return int(text)
    if text is None or (isinstance(text, float) and np.isnan(text)):
        return 0
    value = 0
    for name in str(text).split("|"):
        name = name.strip()
        if name.lstrip("-").isdigit():
            value |= int(name)
        elif name in Status.__members__:
            value |= int(Status[name])
        elif name not in ("", OK_TEXT):
            raise ValueError(f"status {text!r}: unknown flag {name!r}; known: "
                             f"{', '.join(Status.__members__)}")
    return value


_ALL_FLAGS = int(np.bitwise_or.reduce([int(flag) for flag in Status]))


_NOTES = {
    Status.NOT_CONVERGED: "not converged: error estimate {error} above the method's tolerance",
    Status.ROUNDING_FLOOR: "|V| below the rounding floor of the oscillation (~ 1e-16 |U|): "
                           "sign and digits are rounding noise",
    Status.NO_INERTIA: "no inertia (omega M below rounding of Z): quasi-static, U = I/Z",
    Status.NON_FINITE_INPUT: "a dimensionless group of the input is not finite (overflow)",
    Status.NON_FINITE_OUTPUT: "not finite: the computation gave inf or NaN for these "
                              "parameters (an overflow of double precision, or a value the "
                              "model leaves undefined)",
    Status.NO_MAXIMUM: "no maximum over R (C <= 0: no inertia)",
    Status.AT_EDGE: "extremum at the edge of the search range",
    Status.NO_EXTREMUM: "no interior extremum: V = 0 identically",
    Status.NO_REVERSAL: "no reversal: V does not change sign from + to - beyond its peak in "
                        "the search range",
    Status.SKIPPED: "skipped: the spheres overlap (eps > delta - 1 - xi)",
    Status.OUTSIDE_MODEL_RANGE: "outside the range {model} is validated for: {validity}",
}


def status_notes(status, error_estimate=None, model=None) -> np.ndarray:
    """The human text of each point's status: the flags' notes joined by ``"; "``.

    Parameters
    ----------
    status : array_like of int
        :class:`Status` values.
    error_estimate : array_like, optional
        Quoted in the ``NOT_CONVERGED`` note.
    model : str, Model or array_like of them, optional
        The model of each point (broadcast against ``status``), named with its validated
        range in the ``OUTSIDE_MODEL_RANGE`` note.

    Returns
    -------
    numpy.ndarray of str (object dtype)
        ``""`` where the status is ``OK``.
    """
    status = np.asarray(status, dtype=np.int64)
    flat = status.ravel()
    errors = (np.broadcast_to(np.asarray(error_estimate, dtype=float), status.shape).ravel()
              if error_estimate is not None else None)
    models = np.full(flat.shape, None, dtype=object)
    if isinstance(model, (str, Model)):
        models[:] = [model]
    elif model is not None:
        models[:] = np.broadcast_to(np.asarray(model, dtype=object), status.shape).ravel()
    out = np.full(flat.shape, "", dtype=object)
    for value in np.unique(flat[flat != 0]):
        rows = np.flatnonzero(flat == value)
        joined = "; ".join(text for flag, text in _NOTES.items() if flag & int(value))
        if "{model}" in joined:
            for name in dict.fromkeys(models[rows]):  # one text per model among these rows
                out[rows[models[rows] == name]] = _with_model(joined, name)
        else:
            out[rows] = joined
        if "{error}" in joined:
            for i in rows:
                out[i] = out[i].replace("{error}", f"{errors[i]:.2g}" if errors is not None
                                        else "large")
    return out.reshape(status.shape)


def _with_model(text: str, model) -> str:
    """``text`` with ``{model}`` and ``{validity}`` filled in from ``model`` (a name or a
    :class:`Model`; ``None``: the generic words); ``{error}`` is left for the caller."""
    if model is None:
        return text.replace("{model}", "the model").replace(": {validity}", "")
    found = get_model(model) if isinstance(model, str) else model
    return text.replace("{model}", found.name).replace("{validity}", found.validity)


def combine_notes(*columns) -> np.ndarray:
    """Elementwise ``"; "``-join of note arrays, skipping empty strings.

    Vectorized: only the rows where some column has a note are visited (a large sweep is
    mostly empty notes), and where a single column has one it is taken as it is.
    """
    columns = [np.asarray(c, dtype=object) for c in columns]
    if not columns:
        return np.array("", dtype=object)
    shape = np.broadcast_shapes(*(c.shape for c in columns))
    flat = [np.broadcast_to(c, shape).ravel() for c in columns]
    present = [(c != "") & np.not_equal(c, None) for c in flat]
    count = np.sum(present, axis=0)
    out = np.full(int(np.prod(shape)), "", dtype=object)
    for column, has in zip(flat, present):
        alone = has & (count == 1)
        out[alone] = column[alone]
    for i in np.flatnonzero(count > 1):
        out[i] = "; ".join(str(c[i]) for c, has in zip(flat, present) if has[i])
    return out.reshape(shape)


def rounding_floor(amplitude) -> np.ndarray:
    """``ROUNDING_FACTOR * eps_machine * amplitude``: the smallest mean that an oscillation
    of this amplitude resolves."""
    return ROUNDING_FACTOR * np.finfo(float).eps * np.asarray(amplitude, dtype=float)


@dataclasses.dataclass(frozen=True)
class ScalingForm:
    """The first-harmonic scaling form ``V^(1) = A R / (B + C R^2)`` (Eqs. 4.5-4.8).

    ``A, B, C`` do not depend on ``R``; ``R_x = sqrt(B/C)`` and ``V_x = A R_x / (2B)``
    (Eq. 4.6) locate the extremum over ``R`` (a maximum of ``|V|``; ``V_x < 0`` for a
    swimmer that swims backward), and ``half_width = 2 sqrt(3) R_x`` is the full width of
    ``V^(1)(R)`` at half maximum (Eq. 4.7).  Where ``C <= 0`` (no inertia) there is no
    maximum and ``R_x``, ``V_x``, ``half_width`` are NaN.

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Eqs. 4.5-4.8.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    #: ``sqrt(C)`` formed without ``C`` (``C`` grows like ``sigma^2`` and overflows from
    #: ``sigma ~ 1e152``, where ``R_x ~ 1/sigma`` and ``V_x`` are still ordinary numbers);
    #: ``None``: ``sqrt(C)``.
    root_C: Optional[np.ndarray] = None

    @property
    def _root_C(self) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return np.sqrt(self.C) if self.root_C is None else np.asarray(self.root_C)

    @functools.cached_property  # V_x and half_width use it too (frozen: no __setattr__)
    def R_x(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            value = np.sqrt(self.B) / self._root_C
            no_maximum = ~(np.asarray(self.C) > 0)
            if np.ndim(value) and np.shape(no_maximum) == np.shape(value):
                value[no_maximum] = np.nan  # a mask, not np.where: a table's column
                return value
            return np.where(no_maximum, np.nan, value)

    @property
    def V_x(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.A * self.R_x / (2 * self.B) + 0.0

    @property
    def half_width(self) -> np.ndarray:
        return 2 * np.sqrt(3) * self.R_x

    def velocity(self, R) -> np.ndarray:
        """``V^(1)(R) = A R / (B + C R^2)`` (Eq. 4.5) at any ``R`` (:func:`rational_peak`)."""
        return rational_peak(self.A, self.B, self.C, R, root_C=self._root_C)


def rational_peak(A, B, C, R, root_C=None) -> np.ndarray:
    """``A R / (B + C R^2)`` without overflow: as ``A / (B/R + C R)`` above ``R = 1`` (``R^2``
    overflows from ``R ~ 1e154``, where the value is still ``~ A/(C R)``, far from zero);
    where ``C`` itself overflowed ``C R^2`` is formed as ``(root_C R)^2`` from ``root_C =
    sqrt(C)`` (given).

    The form of Eqs. 4.5, 6.1 and 6.7.
    """
    A, B, C, R = (np.asarray(v, dtype=float) for v in (A, B, C, R))
    large = R > 1
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        low = A * R / (B + C * R**2)
        high = A / (B / R + C * R)
        # where C R overflows (R ~ 1e308) V = A/(C R) may still be a subnormal, not 0
        beyond = np.isinf(C * R) & np.isfinite(C)
        high = np.where(beyond, (A / R) / (B / R / R + C), high)
        if root_C is not None:
            overflowed = np.isinf(C)
            scaled = np.asarray(root_C, dtype=float) * R
            low = np.where(overflowed, A * R / (B + scaled**2), low)
            high = np.where(overflowed, A / (B / R + scaled * root_C), high)
    return np.where(large, high, low)


def scaling_form(moments: Moments, swimmer: Swimmer) -> ScalingForm:
    """``A, B, C`` of Eq. 4.5 from the dimensional first-harmonic moments.

    The denominator of Eq. 3.5 divided by ``(eta a)^3`` is ``B + C R^2`` with
    ``B = z0 (2 z0^2 - z1s^2)`` (friction only) and ``C R^2`` the mass part; the numerator
    divided by ``(eta a)^3 a omega`` is ``A R``.  ``A`` and ``C`` are undefined (NaN) where
    ``R = 0`` (a fluid of zero density).  Valid for models whose moments scale as Eq. 4.1
    (``Z ~ eta a``, ``M ~ rho a^3``, no mean impetus): the paper's models.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return scaling_terms(moments, swimmer.omega, swimmer.a, swimmer.eta, swimmer.R)


def scaling_terms(moments: Moments, omega, a, eta, R) -> ScalingForm:
    """:func:`scaling_form` from the fields ``omega, a, eta`` (arrays or, where constant,
    scalars: their products then cost nothing) and ``R``; floating-point warnings are the
    caller's (the first-harmonic solver runs with them off)."""
    Z0, Z1s, M0, M1s = moments.Z0, moments.Z1s, moments.M0, moments.M1s
    eta_a = eta * a
    friction_unit = eta_a * eta_a * eta_a  # not ** 3: np.power is a slow general pow
    # M and I_1s grow like R: divide them by R first (no overflow at R ~ 1e300)
    m0, m1s, i1s = M0 / R, M1s / R, moments.I1s / R
    B = Z0 * (2 * (Z0 * Z0) - Z1s * Z1s) / friction_unit
    inertia = 2 * m0 * Z0 - m1s * Z1s
    C = (omega * omega) * m0 * inertia / friction_unit
    root_C = np.sqrt(C)
    # where C overflowed (sigma > ~1e152) sqrt(C) from the square roots of its factors
    overflowed = np.isinf(C)
    if overflowed.any():
        root_C = np.where(overflowed, omega * np.sqrt(np.abs(m0)) * np.sqrt(np.abs(
            inertia)) / np.sqrt(friction_unit), root_C)
    A = -Z1s * (Z0 * i1s + omega * m0 * moments.I1c) / (friction_unit * a * omega)
    A = A + 0.0  # A = -0 at eps = 0
    # sqrt(C) only where C > 0; A and C undefined at R = 0 (no fluid inertia)
    undefined = np.asarray(R == 0)
    no_root = undefined | (C <= 0)
    if np.ndim(root_C) and no_root.any():
        root_C[no_root] = np.nan
        A[undefined] = np.nan
        C[undefined] = np.nan
    elif not np.ndim(root_C):
        root_C, A, C = (np.where(no_root, np.nan, root_C), np.where(undefined, np.nan, A),
                        np.where(undefined, np.nan, C))
    return ScalingForm(A=A, B=B, C=C, root_C=root_C)


@dataclasses.dataclass(frozen=True)
class Solution:
    """Periodic solution of Eq. 2.5 for a parameter array, by one method.

    ``repr`` is one line (model, method, V or its range, how many points are trusted);
    :meth:`to_frame` gives one row per point.

    Attributes
    ----------
    V : numpy.ndarray
        Velocity function ``mean(U_sw) / (a omega)`` (Eq. 1.2).
    model : Model
        The model that produced it (:data:`~twosphere_cli.physics.models.MODELS`).
    method : str
        The method's name (``first-harmonic``, ``harmonics``, ``exact``).
    harmonics : int or None
        The order ``N`` of the ``harmonics`` method (1 for ``first-harmonic``, ``None`` for
        ``exact``).
    coefficients : numpy.ndarray
        One-sided complex Fourier coefficients ``u_k``, ``k = 0..K`` (trailing axis), of the
        swimming velocity in units of ``a omega``:
        ``U_sw(t) / (a omega) = u_0 + 2 Re sum_{k>=1} u_k exp(i k omega t)``.
    error_estimate : numpy.ndarray
        Estimated absolute error of ``V`` as a solution of Eq. 2.5 (the change on lowering
        the resolution, never below the rounding floor; NaN for ``first-harmonic``, which
        is an approximation, not a discretization).
    status : numpy.ndarray of int
        :class:`Status` flags per point, set by the method (see :attr:`notes`).
    swimmer : Swimmer
    options : dict
        The method's options as used (e.g. ``{"harmonics": 8, "rtol": 1e-6}``).
    scaling : ScalingForm or None
        ``A, B, C`` and ``R_x, V_x``, half width, for ``first-harmonic`` of a paper model.
    moments : Moments or None
        The first-harmonic moments used by ``first-harmonic``.
    """

    V: np.ndarray
    model: Model
    method: str
    harmonics: Optional[int]
    coefficients: np.ndarray
    error_estimate: np.ndarray
    status: np.ndarray
    swimmer: Swimmer
    options: dict = dataclasses.field(default_factory=dict)
    scaling: Optional[ScalingForm] = None
    moments: Optional[Moments] = None

    def __repr__(self) -> str:
        V = np.asarray(self.V)
        trusted = int(np.count_nonzero(self.converged))
        if V.size == 1:
            value = f"V={float(V):.8g}"
        else:
            finite = V[np.isfinite(V)]
            span = f"{finite.min():.4g}..{finite.max():.4g}" if finite.size else "no finite V"
            value = f"shape={V.shape}, V={span}"
        order = f"(N={self.harmonics})" if self.method == "harmonics" else ""
        return (f"Solution({self.model.name}, {self.method}{order}, {value}, "
                f"{trusted}/{V.size} trusted)")

    def to_frame(self):
        """One row per point: the groups, ``model``, ``method``, ``V``, ``error_estimate``,
        ``status``, ``note`` and, with a scaling form, ``A, B, C, R_x, V_x, half_width`` (the
        columns of ``twosphere velocity``)."""
        import pandas as pd

        groups = {name: np.broadcast_to(value, np.shape(self.V)).ravel()
                  for name, value in self.swimmer.groups().items()}
        frame = pd.DataFrame({**groups, "model": self.model.name, "method": self.method,
                              "V": np.ravel(self.V),
                              "error_estimate": np.ravel(self.error_estimate),
                              "status": np.ravel(self.status).astype(np.int64)})
        if self.scaling is not None:
            for name in ("A", "B", "C", "R_x", "V_x", "half_width"):
                frame[name] = np.broadcast_to(getattr(self.scaling, name),
                                              np.shape(self.V)).ravel()
        frame["note"] = np.ravel(self.notes)
        return frame

    @property
    def converged(self) -> np.ndarray:
        """True where no :data:`UNTRUSTED` flag is set: the value can be trusted to its
        error estimate."""
        return trusted(self.status)

    @property
    def notes(self) -> np.ndarray:
        """:func:`status_notes` of :attr:`status` (``""`` where fine)."""
        return status_notes(self.status, self.error_estimate, self.model)

    @property
    def U0(self) -> np.ndarray:
        """Mean swimming velocity ``U_0`` in units of ``a omega`` (equals ``V``)."""
        return self.coefficients[..., 0].real

    @property
    def U1c(self) -> np.ndarray:
        """Cosine coefficient of the swimming velocity, units of ``a omega`` (Eq. 3.2)."""
        return 2 * self.coefficients[..., 1].real

    @property
    def U1s(self) -> np.ndarray:
        """Sine coefficient of the swimming velocity, units of ``a omega`` (Eq. 3.2)."""
        return -2 * self.coefficients[..., 1].imag

    def swim_velocity(self, t) -> np.ndarray:
        """Periodic swimming velocity ``U_sw(t)`` in the swimmer's units.

        ``t`` broadcasts against a trailing axis: the result has shape
        ``V.shape + np.shape(t)``.
        """
        t = np.asarray(t, dtype=float)
        swimmer = self.swimmer.expand(t.ndim)
        k = np.arange(self.coefficients.shape[-1])
        phase = np.exp(1j * k * (swimmer.omega * t)[..., None])
        coefficients = self.coefficients.reshape(
            self.coefficients.shape[:-1] + (1,) * t.ndim + self.coefficients.shape[-1:]
        )
        weights = np.where(k == 0, 1.0, 2.0)
        series = np.sum(weights * coefficients * phase, axis=-1).real
        return series * swimmer.a * swimmer.omega

    def summary(self) -> dict[str, Any]:
        """Counts of points by status, for messages."""
        status = np.asarray(self.status).ravel()
        return {"points": status.size, "untrusted": int(np.sum(~self.converged)),
                "flags": {flag.name: int(np.sum(status & int(flag) != 0))
                          for flag in Status if flag and np.any(status & int(flag))}}
