"""Chunked evaluation of parameter sweeps: bounded memory, a progress hook, local processes
or Dask.

:func:`evaluate` splits flat parameter columns into chunks, calls a picklable module-level
function on each chunk and puts the results back together in the original order::

    from twosphere_cli import chunks
    out = chunks.evaluate(
        chunks.velocity_chunk,
        {"xi": xi, "delta": 4.0, "eps": 1.5, "R": np.logspace(-2, 2, 10**7)},
        options={"model": "oseen-dipole", "method": "first-harmonic"},
    )
    out["V"]                     # shape (10**7,)

The work of one chunk depends only on that chunk's values, so every way of running the chunks
gives bit-identical results: sequentially (``jobs=1``), in a
:class:`concurrent.futures.ProcessPoolExecutor` (``jobs > 1``) or on a Dask cluster
(``scheduler=...``, the optional extra ``pip install 'twosphere[dask]'``).  Dask does all the
scheduling there; this module only submits the chunks and gathers them in order.

This is the numeric layer: no click, no printing.  A progress bar is driven through the
``progress`` callback.
"""

from __future__ import annotations

import concurrent.futures
import math
from collections.abc import Callable, Mapping
from typing import Any, Optional

import numpy as np

from .errors import UserError

__all__ = [
    "evaluate",
    "velocity_chunk",
    "default_chunk_size",
    "chunk_bounds",
    "DaskNotInstalled",
    "GROUP_NAMES",
    "UNIT_NAMES",
]

#: Columns :func:`velocity_chunk` accepts as dimensionless groups (Eq. 4.4).
GROUP_NAMES = ("xi", "delta", "eps", "R", "sigma_a", "sigma_b")
#: Columns :func:`velocity_chunk` accepts as dimensional parameters (Sec. I).
UNIT_NAMES = ("a", "b", "d", "f", "eta", "rho", "rho_a", "rho_b", "omega")


class DaskNotInstalled(UserError, ImportError):
    """A Dask scheduler was asked for but the optional extra is not installed."""


# --------------------------------------------------------------------------- chunk sizes
def default_chunk_size(method: str = "first-harmonic", harmonics: int = 8) -> int:
    """Points per chunk for a solution method, chosen so a chunk's working memory stays
    at a few tens of MiB and a chunk takes some 10-100 ms on one core.

    ``first-harmonic`` is elementwise (a few hundred bytes a point): 65536 points.
    ``exact`` keeps ``samples = 128`` values of ``U`` and 65 Fourier coefficients a point
    (about 4 KiB): 1024 points.  ``harmonics`` solves a ``(2N+1)``-square complex system a
    point: ``2**20 / (2N+1)**2`` points, at least 64 (512 for ``N = 8`` rounds to 2**9).
    """
    if method == "first-harmonic":
        return 65536
    if method == "exact":
        return 1024
    if method == "harmonics":
        size = 2**20 // (2 * int(harmonics) + 1) ** 2
        return max(64, 2 ** int(math.log2(max(size, 1))))
    raise ValueError(f"method = {method!r} is not known; allowed: first-harmonic, harmonics, exact")


def chunk_bounds(size: int, chunk_size: int) -> list[tuple[int, int]]:
    """``[(start, stop), ...]`` covering ``range(size)`` in chunks of ``chunk_size``."""
    if chunk_size < 1:
        raise ValueError(f"chunk_size = {chunk_size} is not allowed; it must be >= 1")
    return [(start, min(start + chunk_size, size)) for start in range(0, size, chunk_size)]


# --------------------------------------------------------------------------- columns
def _prepare_columns(columns: Mapping[str, Any]) -> tuple[dict[str, np.ndarray], tuple[int, ...]]:
    if not columns:
        raise ValueError("no parameter columns given")
    arrays = {name: np.asarray(value) for name, value in columns.items()}
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{n}{a.shape}" for n, a in arrays.items())
        raise ValueError(f"parameter columns do not broadcast: {shapes}") from None
    return arrays, shape


def _take(array: np.ndarray, shape: tuple[int, ...], start: int, stop: int) -> np.ndarray:
    """Flat points ``start:stop`` of ``array`` broadcast to ``shape``, without materializing
    the broadcast (a view for full contiguous columns and for scalars, else a chunk copy)."""
    if array.shape == shape and array.flags.c_contiguous:
        return array.reshape(-1)[start:stop]
    if array.size == 1:
        return np.broadcast_to(array.reshape(()), (stop - start,))
    return np.broadcast_to(array, shape).flat[start:stop]


def _chunk_columns(arrays, shape, start, stop) -> dict[str, np.ndarray]:
    return {name: _take(array, shape, start, stop) for name, array in arrays.items()}


# --------------------------------------------------------------------------- evaluate
def evaluate(
    func: Callable[..., Mapping[str, Any]],
    columns: Mapping[str, Any],
    *,
    options: Optional[Mapping[str, Any]] = None,
    chunk_size: Optional[int] = None,
    jobs: int = 1,
    scheduler: Any = None,
    progress: Optional[Callable[[int], Any]] = None,
) -> dict[str, np.ndarray]:
    """Evaluate ``func`` over parameter points in chunks and reassemble the results.

    Parameters
    ----------
    func : callable
        A picklable (module-level) function ``func(**chunk_columns, **options)`` returning a
        mapping ``name -> array`` whose arrays have the chunk's point count as their first
        axis (further axes allowed), e.g. :func:`velocity_chunk`.
    columns : mapping of str to array_like
        Parameter columns that broadcast to one shape ``S`` (a full 1-D column, a scalar, or
        open-grid axes such as ``x[:, None]`` and ``y[None, :]``).  Points are taken in C
        order of ``S``; broadcast columns are never materialized beyond one chunk.
    options : mapping, optional
        Fixed keyword arguments for every call (``model``, ``method``, ...).
    chunk_size : int, optional
        Points per chunk; default :func:`default_chunk_size` of ``options["method"]``
        (first-harmonic when absent).  Results do not depend on the way chunks are run,
        only on this size (and for the elementwise ``first-harmonic`` not even on it).
    jobs : int
        ``1``: run the chunks one after the other in this process.  ``> 1``: that many
        local worker processes (:class:`concurrent.futures.ProcessPoolExecutor`).  With
        ``scheduler="local"``: the number of Dask workers.
    scheduler : None, "local", str, or distributed.Client
        ``None``: local evaluation as set by ``jobs``.  ``"local"``: a Dask
        ``LocalCluster`` started (and closed) for this call.  Any other string: the address
        of a running Dask scheduler (``"tcp://host:8786"``).  A ``distributed.Client`` (or
        a cluster object) is used as it is and left open.  Needs the ``dask`` extra.
    progress : callable, optional
        Called as ``progress(n)`` each time a chunk of ``n`` points has finished (so the
        calls sum to the point count; chunks may finish out of order with ``jobs > 1`` or
        Dask).  Suits ``click.progressbar(...).update`` and ``tqdm.update``.

    Returns
    -------
    dict of str to numpy.ndarray
        Each output of ``func`` with shape ``S + trailing``, in the order of the points.

    Raises
    ------
    DaskNotInstalled
        If a Dask scheduler is requested without the ``dask`` extra.
    ValueError
        On columns that do not broadcast or a bad ``chunk_size``/``jobs``; errors raised by
        ``func`` on a chunk propagate unchanged.
    """
    options = dict(options or {})
    arrays, shape = _prepare_columns(columns)
    size = math.prod(shape)
    if chunk_size is None:
        method = options.get("method", "first-harmonic")
        chunk_size = default_chunk_size(method, options.get("harmonics", 8))
    chunk_size = int(chunk_size)
    jobs = int(jobs)
    if jobs < 1:
        raise ValueError(f"jobs = {jobs} is not allowed; it must be >= 1")
    bounds = chunk_bounds(size, chunk_size)
    assembler = _Assembler(size, shape)
    if size == 0:
        # One empty call fixes the outputs' dtypes and trailing shapes.
        empty = {name: np.broadcast_to(a, shape).reshape(-1) for name, a in arrays.items()}
        assembler.put(0, 0, func(**empty, **options))
        return assembler.result()

    def chunk(i):
        start, stop = bounds[i]
        return _chunk_columns(arrays, shape, start, stop)

    def finished(i, result):
        start, stop = bounds[i]
        assembler.put(start, stop, result)
        if progress is not None:
            progress(stop - start)

    if scheduler is not None:
        _run_dask(func, options, chunk, finished, len(bounds), scheduler, jobs)
    elif jobs == 1 or len(bounds) == 1:
        for i in range(len(bounds)):
            finished(i, func(**chunk(i), **options))
    else:
        _run_processes(func, options, chunk, finished, len(bounds), jobs)
    return assembler.result()


class _Assembler:
    """Output arrays allocated from the first chunk's result, filled by point range."""

    def __init__(self, size: int, shape: tuple[int, ...]):
        self.size, self.shape = size, shape
        self.out: Optional[dict[str, np.ndarray]] = None

    def put(self, start: int, stop: int, result: Mapping[str, Any]) -> None:
        values = {name: np.asarray(value) for name, value in result.items()}
        for name, value in values.items():
            if value.ndim == 0 or value.shape[0] != stop - start:
                raise ValueError(
                    f"chunk function output {name!r} has shape {value.shape}; its first axis "
                    f"must be the chunk's {stop - start} points"
                )
        if self.out is None:
            self.out = {name: np.empty((self.size,) + v.shape[1:], dtype=v.dtype)
                        for name, v in values.items()}
        for name, value in values.items():
            self.out[name][start:stop] = value

    def result(self) -> dict[str, np.ndarray]:
        assert self.out is not None
        return {name: v.reshape(self.shape + v.shape[1:]) for name, v in self.out.items()}


def _window(jobs: int) -> int:
    # Chunks in flight: enough to keep every worker busy, few enough that the inputs of
    # chunks not yet started (copies for broadcast columns) stay bounded.
    return 2 * jobs + 2


def _run_processes(func, options, chunk, finished, count, jobs) -> None:
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs) as pool:
        pending: dict[concurrent.futures.Future, int] = {}
        next_index = 0
        try:
            while next_index < count or pending:
                while next_index < count and len(pending) < _window(jobs):
                    pending[pool.submit(_call, func, chunk(next_index), options)] = next_index
                    next_index += 1
                done, _ = concurrent.futures.wait(
                    pending, return_when=concurrent.futures.FIRST_COMPLETED
                )
                for future in done:
                    finished(pending.pop(future), future.result())
        except BaseException:
            for future in pending:
                future.cancel()
            raise


def _call(func, columns, options):
    return func(**columns, **options)


# --------------------------------------------------------------------------- dask
def _import_distributed():
    try:
        import distributed
    except ImportError as error:
        raise DaskNotInstalled(
            "the Dask scheduler needs the optional extra 'dask': "
            "pip install 'twosphere[dask]' (or pip install 'dask[distributed]')"
        ) from error
    return distributed


def _dask_client(scheduler, jobs):
    """``(client, owned)``: a client for ``scheduler`` and whether this call must close it."""
    distributed = _import_distributed()
    if isinstance(scheduler, distributed.Client):
        return scheduler, []
    if isinstance(scheduler, str):
        if scheduler == "local":
            cluster = distributed.LocalCluster(
                n_workers=jobs if jobs > 1 else None, threads_per_worker=1,
                dashboard_address=None,
            )
            client = distributed.Client(cluster)
            return client, [client, cluster]
        client = distributed.Client(scheduler)
        return client, [client]
    client = distributed.Client(scheduler)  # a cluster object
    return client, [client]


def _run_dask(func, options, chunk, finished, count, scheduler, jobs) -> None:
    distributed = _import_distributed()
    client, owned = _dask_client(scheduler, jobs)
    try:
        window = _window(max(1, sum(client.nthreads().values()), jobs))
        index = {}
        submitted = 0

        def submit(i):
            future = client.submit(_call, func, chunk(i), options, pure=False)
            index[future.key] = i
            return future

        first = [submit(i) for i in range(min(window, count))]
        submitted = len(first)
        completed = distributed.as_completed(first, with_results=True)
        for future, result in completed:
            finished(index.pop(future.key), result)
            future.release()
            if submitted < count:
                completed.add(submit(submitted))
                submitted += 1
    finally:
        for thing in owned:
            thing.close()


# --------------------------------------------------------------------------- velocity
def velocity_chunk(*, model="oseen-dipole", method="first-harmonic", harmonics=None,
                   method_options=None, **parameters) -> dict[str, np.ndarray]:
    """Velocity function ``V``, its error estimate and status for one chunk of points.

    A ready-made ``func`` for :func:`evaluate`.  ``parameters`` are either dimensionless
    groups (:data:`GROUP_NAMES`: ``xi, delta, eps, R`` and optionally ``sigma_a, sigma_b``,
    default 1) or dimensional values (all of :data:`UNIT_NAMES`).  ``model`` is a name or a
    :class:`~twosphere_cli.physics.models.Model`; ``method`` a name or a method object;
    ``method_options`` the method's options (e.g. ``{"rtol": 1e-12}``) and ``harmonics``
    shorthand for ``method_options={"harmonics": N}`` (only the ``harmonics`` method takes
    it: for another method it is a ``ValueError``, as every option a method does not take).

    Returns
    -------
    dict
        ``V`` (Eq. 1.2), ``error_estimate`` (NaN for ``first-harmonic``) and ``status`` (the
        :class:`~twosphere_cli.solvers.Status` flags, int64), one value per point; for
        ``first-harmonic`` of a paper model also the scaling form ``A, B, C, R_x, V_x,
        half_width`` (Eqs. 4.5-4.7).
    """
    from .params import Swimmer
    from .solvers import solve

    names = set(parameters)
    if names <= set(GROUP_NAMES) and {"xi", "delta", "eps", "R"} <= names:
        swimmer = Swimmer.from_groups(**parameters)
    elif names == set(UNIT_NAMES):
        swimmer = Swimmer.from_units(**parameters)
    else:
        raise ValueError(
            f"parameters {sorted(names)} are neither the groups {', '.join(GROUP_NAMES)} "
            f"(sigma_a, sigma_b optional) nor the units {', '.join(UNIT_NAMES)}"
        )
    options = dict(method_options or {})
    if harmonics is not None:
        options["harmonics"] = harmonics
    solution = solve(swimmer, model, method, **options)
    out = {"V": solution.V, "error_estimate": solution.error_estimate,
           "status": solution.status}
    if solution.scaling is not None:
        s = solution.scaling
        out.update(A=s.A, B=s.B, C=s.C, R_x=s.R_x, V_x=s.V_x, half_width=s.half_width)
    return out
