"""The method objects' common base, their registry and ``solve``.

Like :func:`scipy.integrate.solve_ivp`, a method is named by a string or given as an object
carrying its own options; each method class states its options and their defaults once, as
dataclass fields, and refuses an option it does not take.
"""

from __future__ import annotations

import contextlib
import dataclasses
from typing import Any, ClassVar

import numpy as np

from ..errors import ParameterError
from ..physics.parameters import Swimmer
from ..physics.models import Model, get_model
from ..threads import single_blas_thread
from .result import Solution, Status

__all__ = ["Method", "METHODS", "register_method", "resolve_method", "solve", "finish"]


@dataclasses.dataclass(frozen=True)
class Method:
    """A way to solve Eq. 2.5; subclasses are frozen dataclasses whose fields are the options.

    Construct one directly (``HarmonicBalance(harmonics=12)``) or by name through
    :func:`resolve_method`; call :func:`solve` (or :meth:`solve` on a resolved model).
    """

    name: ClassVar[str] = ""
    #: Whether the method's kernels are BLAS calls (many small ones: run on one thread).
    blas: ClassVar[bool] = False
    #: Points a chunk holds at most, so that one takes some 10-100 ms on one core (progress,
    #: Ctrl-C); the chunked evaluation sizes chunks by this and :meth:`bytes_per_point`.
    max_chunk_points: ClassVar[int] = 1024
    #: The option that sets the memory of a point, if one does (named in a refusal).
    memory_option: ClassVar[str] = ""

    def bytes_per_point(self) -> int:
        """Peak working memory of one parameter point, in bytes (an upper bound: the
        chunked evaluation keeps a chunk within its budget by it).  A new method should
        measure its own; this default allows 64 KiB."""
        return 64 * 2**10

    @classmethod
    def option_names(cls) -> tuple[str, ...]:
        """The options this method takes (its dataclass fields)."""
        return tuple(field.name for field in dataclasses.fields(cls))

    def options(self) -> dict[str, Any]:
        """The options of this instance, by name."""
        return {name: getattr(self, name) for name in self.option_names()}

    def solve(self, swimmer: Swimmer, model: Model) -> Solution:  # pragma: no cover
        raise NotImplementedError

    @classmethod
    def check_options(cls, options: dict) -> None:
        """Refuse an option this method does not take, naming it and listing the options."""
        unknown = [name for name in options if name not in cls.option_names()]
        if unknown:
            taken = ", ".join(cls.option_names()) or "none"
            raise ParameterError(f"method {cls.name!r} takes no option {unknown[0]!r}; "
                                 f"its options: {taken}")


#: Method name -> class, in the order first-harmonic, harmonics, exact.
METHODS: dict[str, type[Method]] = {}


def register_method(cls: type[Method]) -> type[Method]:
    """Class decorator: add a method class to :data:`METHODS` under its ``name``."""
    METHODS[cls.name] = cls
    return cls


def resolve_method(method="first-harmonic", **options) -> Method:
    """A :class:`Method` instance from a name or an instance, with ``options`` applied.

    Raises
    ------
    ParameterError
        (a ``ValueError``) for an unknown name, an option the method does not take (the
        message names it and lists the method's options) or an invalid option value.
    """
    if isinstance(method, Method):
        type(method).check_options(options)
        return dataclasses.replace(method, **options) if options else method
    if isinstance(method, str) and method in METHODS:
        cls = METHODS[method]
        cls.check_options(options)
        return cls(**options)
    raise ParameterError(f"method = {method!r} is not known; allowed: {', '.join(METHODS)}")


def _valid_groups(swimmer: Swimmer) -> np.ndarray:
    """True where every dimensionless group of the swimmer is finite."""
    with np.errstate(all="ignore"):
        groups = (swimmer.xi, swimmer.delta, swimmer.eps, swimmer.R)
        return np.logical_and.reduce([np.isfinite(g) for g in groups])


def finish(solution: Solution) -> Solution:
    """The statuses every method shares: non-finite output, and where it is, whether the
    input's dimensional groups were already non-finite; ``OUTSIDE_MODEL_RANGE`` where the
    model is not validated (:meth:`~twosphere_cli.physics.models.Model.valid`); ``-0.0``
    becomes ``0.0``."""
    status = np.array(solution.status, dtype=np.int64, copy=True)
    outside = ~np.broadcast_to(solution.model.valid(solution.swimmer), status.shape)
    status[outside] |= int(Status.OUTSIDE_MODEL_RANGE)
    V = np.asarray(solution.V, dtype=float) + 0.0
    bad = ~np.isfinite(V)
    if np.any(bad):  # an overflow: say whether the input's groups were finite already
        status[bad] |= int(Status.NON_FINITE_OUTPUT)
        status[bad & ~_valid_groups(solution.swimmer)] |= int(Status.NON_FINITE_INPUT)
    return dataclasses.replace(solution, V=V, status=status)


def solve(swimmer: Swimmer, model="oseen-dipole", method="first-harmonic",
          **options) -> Solution:
    """Solve Eq. 2.5 for every parameter point of ``swimmer``.

    Parameters
    ----------
    swimmer : Swimmer
        Parameter arrays (any broadcast shape).
    model : str or Model
        A registered name (:data:`~twosphere_cli.physics.models.MODELS`) or a
        :class:`~twosphere_cli.physics.models.Model`.
    method : str or Method
        ``"first-harmonic"`` (:class:`FirstHarmonic`, the paper's ``V^(1)``, Eq. 3.5),
        ``"harmonics"`` (:class:`HarmonicBalance`), ``"exact"`` (:class:`ExactPeriodic`), or
        an instance of one of them.
    **options
        Options of that method (e.g. ``harmonics=12`` for ``"harmonics"``, ``rtol=1e-12``
        for ``"exact"``); an option the method does not take is a ``ValueError``.

    Returns
    -------
    Solution
        With a per-point :class:`Status` (``solution.status``, ``solution.converged``,
        ``solution.notes``) set by the method.

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Eqs. 2.5, 3.3-3.5.
    """
    resolved = resolve_method(method, **options)
    model = get_model(model)
    if not isinstance(swimmer, Swimmer):
        raise TypeError(f"solve needs a Swimmer, got {type(swimmer).__name__}")
    # overflow is reported per point in the status; many small BLAS calls run best on one
    # thread (twosphere_cli/threads.py)
    blas = single_blas_thread() if resolved.blas else contextlib.nullcontext()
    with np.errstate(all="ignore"), blas:
        solution = resolved.solve(swimmer, model)
    return finish(solution)
