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

Resources are bounded: a chunk's size follows from the memory one point needs
(:func:`bytes_per_point`, per method and options) so that a chunk works in about
:data:`CHUNK_BYTES`; a point that alone needs more than the memory budget (half the memory
available) is refused with :class:`MemoryLimitError`; local workers are capped at the usable
cores, the number of chunks and the memory budget (:func:`plan_workers`, said through
``notify``), die with their parent, and are stopped at once when the evaluation ends by an
error or a signal.  A Dask address is checked and probed with a timeout first
(:class:`SchedulerAddressError`, :class:`SchedulerUnavailable`).

This is the numeric layer: no click, no printing.  A progress bar is driven through the
``progress`` callback, notes for the user go through ``notify``.
"""

from __future__ import annotations

import concurrent.futures
import math
import multiprocessing
import os
import pathlib
import re
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Mapping
from typing import Any, Optional

import numpy as np

from .errors import ComputationError, UserError
from .signals import interruptible

__all__ = [
    "evaluate",
    "velocity_chunk",
    "default_chunk_size",
    "chunk_bounds",
    "bytes_per_point",
    "available_memory",
    "memory_budget",
    "check_memory",
    "usable_cores",
    "plan_workers",
    "check_scheduler_address",
    "probe_scheduler",
    "DaskNotInstalled",
    "MemoryLimitError",
    "SchedulerAddressError",
    "SchedulerUnavailable",
    "ResourceNote",
    "GROUP_NAMES",
    "UNIT_NAMES",
]

#: Columns :func:`velocity_chunk` accepts as dimensionless groups (Eq. 4.4).
GROUP_NAMES = ("xi", "delta", "eps", "R", "sigma_a", "sigma_b")
#: Columns :func:`velocity_chunk` accepts as dimensional parameters (Sec. I).
UNIT_NAMES = ("a", "b", "d", "f", "eta", "rho", "rho_a", "rho_b", "omega")


class DaskNotInstalled(UserError, ImportError):
    """A Dask scheduler was asked for but the optional extra is not installed."""


class MemoryLimitError(UserError):
    """One parameter point (or the chunk asked for) needs more memory than the budget; the
    message names the option (flag) that sets it and the largest value that fits (exit 2)."""


class SchedulerAddressError(UserError):
    """A Dask scheduler address that is malformed (exit 2)."""


class SchedulerUnavailable(ComputationError):
    """No Dask scheduler answers at a well-formed address: down, unreachable, or not Dask
    (exit 1)."""


# --------------------------------------------------------------------------- memory
#: Working memory a chunk aims at.  A constant, not a share of the free memory, so that the
#: chunks (and so the results) are the same on every machine.
CHUNK_BYTES = 64 * 2**20
#: Points per chunk at most, so that a chunk takes some 10-100 ms (progress, Ctrl-C).
MAX_CHUNK_POINTS = {"first-harmonic": 65536, "exact": 1024, "harmonics": 65536}
#: Share of the available memory one evaluation may use (all its workers together).
MEMORY_FRACTION = 0.5
#: What a worker process needs besides its chunk (interpreter, numpy, scipy, work arrays).
WORKER_BYTES = 256 * 2**20
#: The option that sets the memory of a point, per method, and how to name it to the user.
MEMORY_OPTIONS = {"harmonics": ("harmonics", "--harmonics {}"),
                  "exact": ("max_samples", "max_samples = {}")}
#: Defaults of the options :func:`bytes_per_point` reads (as in the solvers).
_DEFAULTS = {"harmonics": 8, "max_samples": 512}


def bytes_per_point(method: str = "first-harmonic",
                    options: Optional[Mapping[str, Any]] = None) -> int:
    """Peak working memory of one parameter point of ``method`` with ``options``, in bytes.

    Measured (peak RSS per point of :func:`velocity_chunk`, Python 3.11, numpy 2) and
    rounded up; adapt it here when a solver's options or arrays change:

    * ``first-harmonic``: elementwise, about 180 B a point: 256.
    * ``exact``: at most ``max_samples`` values of ``Z, M, I, U`` and their transforms (the
      method refines each point up to it): ``64 max_samples``, 32 KiB at the default 512
      (measured 7.5 KiB a point for 1024 random swimmers, touching ones among them).
    * ``harmonics``: the ``(2N+1)``-square complex system, its gathered parts, the scaled
      copy and LAPACK's copy (measured 3.1-3.5 times one matrix): ``64 (2N+1)^2`` plus
      ``48 samples`` for the ``samples = max(128, 8N)`` coefficient samples.
      ``N = 8``: 24 KiB; ``N = 2000``: 1.0 GB.
    """
    options = {**_DEFAULTS, **(options or {})}
    if method == "first-harmonic":
        return 256
    if method == "exact":
        return 64 * int(options["max_samples"])
    if method == "harmonics":
        order = int(options["harmonics"])
        samples = 2 ** math.ceil(math.log2(max(128, 8 * order)))
        return 64 * (2 * order + 1) ** 2 + 48 * samples
    raise ValueError(f"method = {method!r} is not known; allowed: first-harmonic, harmonics, exact")


def default_chunk_size(method: str = "first-harmonic", harmonics: int = 8, **options) -> int:
    """Points per chunk for a method: a power of two with a working memory of at most
    :data:`CHUNK_BYTES` (one point if a point needs more), and at most
    :data:`MAX_CHUNK_POINTS` so that a chunk takes some 10-100 ms on one core.

    ``first-harmonic``: 65536 points.  ``exact``: 1024.  ``harmonics``: 2048 for
    ``N = 8``, 64 for ``N = 50``, 4 for ``N = 200``, one point from ``N = 361``.
    """
    per_point = bytes_per_point(method, {"harmonics": harmonics, **options})
    size = min(MAX_CHUNK_POINTS[method], max(1, CHUNK_BYTES // per_point))
    return 2 ** int(math.log2(size))


def available_memory() -> Optional[int]:
    """Bytes of memory available to this process: the kernel's ``MemAvailable``, lowered
    to the limit of the process's memory cgroup (v2 or v1) if that is smaller.  ``None``
    where neither can be read."""
    found = []
    try:
        with open("/proc/meminfo", encoding="ascii") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    found.append(int(line.split()[1]) * 1024)
    except (OSError, ValueError, IndexError):
        pass
    found += _cgroup_limits()
    if not found and hasattr(os, "sysconf"):
        try:
            found.append(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (ValueError, OSError):
            pass
    return min(found) if found else None


def _cgroup_limits() -> list[int]:
    limits = []
    try:
        lines = pathlib.Path("/proc/self/cgroup").read_text().splitlines()
    except OSError:
        return limits
    root = pathlib.Path("/sys/fs/cgroup")
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, controllers, path = parts
        if controllers == "":  # v2
            base, name = root, "memory.max"
        elif "memory" in controllers.split(","):  # v1
            base, name = root / "memory", "memory.limit_in_bytes"
        else:
            continue
        # the cgroup as seen from here (a container sees its own at the root)
        for directory in (base / path.lstrip("/"), base):
            try:
                value = (directory / name).read_text().strip()
            except OSError:
                continue
            if value.isdigit() and int(value) < 2**60:  # "max" or 2^63: no limit
                limits.append(int(value))
            break
    return limits


def memory_budget() -> int:
    """Bytes one evaluation may use: :data:`MEMORY_FRACTION` of :func:`available_memory`
    (4 GiB where that is unknown)."""
    available = available_memory()
    return int(MEMORY_FRACTION * available) if available else 4 * 2**30


def _size(count: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if count >= scale:
            return f"{count / scale:.3g} {unit}"
    return f"{count:.0f} B"


def check_memory(method: str = "first-harmonic", options: Optional[Mapping[str, Any]] = None,
                 *, points: int = 1, budget: Optional[int] = None) -> int:
    """The bytes ``points`` points of ``method`` need (:func:`bytes_per_point`).

    Raises :class:`MemoryLimitError` if they need more than ``budget`` (default
    :func:`memory_budget`): for one point the message names the option of
    :data:`MEMORY_OPTIONS` (``--harmonics``) and its largest value that fits.
    """
    options = dict(options or {})
    share = ", half the available memory" if budget is None else ""
    budget = memory_budget() if budget is None else int(budget)
    per_point = bytes_per_point(method, options)
    need = per_point * int(points)
    if need <= budget:
        return need
    limit = f"more than this run may use ({_size(budget)}{share})"
    if per_point <= budget:  # the chunk is too big, not a point
        raise MemoryLimitError(f"chunks of {points:,} points of --method {method} need about "
                               f"{_size(need)} of memory, {limit}; use smaller chunks")
    what = f"--method {method}"
    advice = "it cannot run here"
    if method in MEMORY_OPTIONS:
        key, label = MEMORY_OPTIONS[method]
        value = int(options.get(key, _DEFAULTS[key]))
        what += " with " + label.format(value)
        fits = _largest_fitting(method, options, key, value, budget)
        advice = f"use {label.format(fits)} or less" if fits else f"lower {label.format('')}"
    raise MemoryLimitError(f"{what} needs about {_size(per_point)} of memory for one point, "
                           f"{limit}; {advice}")


def _largest_fitting(method, options, key, value, budget) -> int:
    low, high = 0, value  # bytes_per_point grows with the option
    while high - low > 1:
        middle = (low + high) // 2
        if bytes_per_point(method, {**options, key: middle}) <= budget:
            low = middle
        else:
            high = middle
    return low


# --------------------------------------------------------------------------- workers
def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity; ``os.cpu_count()`` elsewhere)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def plan_workers(jobs: int, chunks: int, chunk_bytes: int = 0,
                 budget: Optional[int] = None) -> tuple[int, Optional[str]]:
    """``(workers, note)``: ``jobs`` capped at the usable cores, the number of chunks and
    the workers whose chunks fit in the memory budget together; ``note`` says why when
    fewer than ``jobs`` run (else ``None``)."""
    jobs, chunks = int(jobs), max(1, int(chunks))
    budget = memory_budget() if budget is None else int(budget)
    limits = [(usable_cores(), "{} usable core(s)"), (chunks, "the work is {} chunk(s)"),
              (max(1, budget // (int(chunk_bytes) + WORKER_BYTES)),
               f"each needs about {_size(chunk_bytes + WORKER_BYTES)} of the "
               f"{_size(budget)} this run may use")]
    workers = min([jobs] + [limit for limit, _ in limits])
    if workers >= jobs:
        return jobs, None
    why = "; ".join(text.format(limit) for limit, text in limits if limit == workers)
    return workers, f"--jobs {jobs}: running {workers} worker process(es) ({why})"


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
    notify: Optional[Callable[[str], Any]] = None,
    memory: Optional[int] = None,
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
        Fixed keyword arguments for every call (``model``, ``method``, ...).  ``method``
        (first-harmonic when absent) and its options also set the memory of a point
        (:func:`bytes_per_point`).
    chunk_size : int, optional
        Points per chunk; default :func:`default_chunk_size` of ``options["method"]``.
        Results do not depend on the way chunks are run, only on this size (and for the
        elementwise ``first-harmonic`` not even on it).
    jobs : int
        ``1``: run the chunks one after the other in this process.  ``> 1``: up to that many
        local worker processes (:class:`concurrent.futures.ProcessPoolExecutor`), capped by
        :func:`plan_workers` at the usable cores, the chunks and the memory budget.  With
        ``scheduler="local"``: the number of Dask workers, capped the same way.
    scheduler : None, "local", str, or distributed.Client
        ``None``: local evaluation as set by ``jobs``.  ``"local"``: a Dask
        ``LocalCluster`` started (and closed) for this call.  Any other string: the address
        of a running Dask scheduler (``"tcp://host:8786"``), checked and probed first with
        a timeout of :data:`CONNECT_TIMEOUT` seconds.  A ``distributed.Client`` (or a
        cluster object) is used as it is and left open.  Needs the ``dask`` extra.
    progress : callable, optional
        Called as ``progress(n)`` each time a chunk of ``n`` points has finished (so the
        calls sum to the point count; chunks may finish out of order with ``jobs > 1`` or
        Dask).  Suits ``click.progressbar(...).update`` and ``tqdm.update``.
    notify : callable, optional
        Called with a one-line note for the user when fewer workers run than ``jobs`` asks
        for; default: a :class:`ResourceNote` warning.
    memory : int, optional
        Bytes this evaluation may use in all; default :func:`memory_budget` (half the
        available memory).  Not applied to a remote scheduler.

    Returns
    -------
    dict of str to numpy.ndarray
        Each output of ``func`` with shape ``S + trailing``, in the order of the points.

    Raises
    ------
    DaskNotInstalled
        If a Dask scheduler is requested without the ``dask`` extra.
    MemoryLimitError
        If one point (or one chunk of the given ``chunk_size``) needs more than ``memory``.
    SchedulerAddressError, SchedulerUnavailable
        A malformed scheduler address; no Dask scheduler answering at it.
    ValueError
        On columns that do not broadcast or a bad ``chunk_size``/``jobs``; errors raised by
        ``func`` on a chunk propagate unchanged.
    signals.Interrupted
        On SIGINT, SIGTERM or SIGHUP while local workers run (they are stopped first).
    """
    options = dict(options or {})
    arrays, shape = _prepare_columns(columns)
    size = math.prod(shape)
    method = options.get("method", "first-harmonic")
    # the memory of a point follows the method's options, given flat or as method_options
    # (as velocity_chunk takes them)
    sizing = {k: v for k, v in {**options, **(options.get("method_options") or {})}.items()
              if k in _DEFAULTS and v is not None}
    if chunk_size is None:
        chunk_size = default_chunk_size(method, **sizing)
    chunk_size = int(chunk_size)
    jobs = int(jobs)
    if jobs < 1:
        raise ValueError(f"jobs = {jobs} is not allowed; it must be >= 1")
    bounds = chunk_bounds(size, chunk_size)
    local = scheduler is None or (isinstance(scheduler, str) and scheduler.strip() == "local")
    if local and size:
        # refused here if one point (naming the option) or one chunk cannot fit
        budget = memory_budget() if memory is None else memory  # /proc and cgroups read once
        chunk_bytes = check_memory(method, sizing, points=min(chunk_size, size), budget=budget)
        if jobs > 1:
            jobs, note = plan_workers(jobs, len(bounds), chunk_bytes, budget)
            if note:
                (notify or _warn)(note)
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


class ResourceNote(UserWarning):
    """Fewer workers run than asked for (the default ``notify`` of :func:`evaluate`)."""


def _warn(note: str) -> None:
    warnings.warn(note, ResourceNote, stacklevel=3)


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


# --------------------------------------------------------------------------- processes
def _run_processes(func, options, chunk, finished, count, jobs) -> None:
    """The chunks on ``jobs`` worker processes; any error or signal (SIGINT, SIGTERM,
    SIGHUP: :class:`~twosphere_cli.signals.Interrupted`) stops the workers at once."""

    context = multiprocessing.get_context()
    # A forkserver's workers are its children, not ours: check the parent only otherwise.
    parent = os.getpid() if context.get_start_method() != "forkserver" else None
    with interruptible():
        pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=jobs, mp_context=context, initializer=_worker_init,
            initargs=(parent,))
        pending: dict[concurrent.futures.Future, int] = {}
        try:
            next_index = 0
            while next_index < count or pending:
                while next_index < count and len(pending) < _window(jobs):
                    pending[pool.submit(_call, func, chunk(next_index), options)] = next_index
                    next_index += 1
                done, _ = concurrent.futures.wait(
                    pending, return_when=concurrent.futures.FIRST_COMPLETED
                )
                for future in done:
                    finished(pending.pop(future), future.result())
        except concurrent.futures.process.BrokenProcessPool:
            _stop_pool(pool, pending)
            raise ComputationError(
                "a worker process ended abruptly (killed, e.g. by the out-of-memory killer); "
                "try fewer --jobs") from None
        except BaseException:
            _stop_pool(pool, pending)
            raise
        pool.shutdown(wait=True)


def _stop_pool(pool, pending) -> None:
    """Cancel what has not started, end the workers now (not after their chunks) and wait
    for the pool's manager thread.

    ``shutdown(wait=False)`` forgets the manager thread, so a later ``shutdown(wait=True)``
    no longer joins it.  Left running, it closes its wake-up pipe while the interpreter's
    exit hook writes to it, and the run ends with "OSError: Bad file descriptor" on stderr.
    """
    for future in pending:
        future.cancel()
    manager = getattr(pool, "_executor_manager_thread", None)
    terminate = getattr(pool, "terminate_workers", None)  # Python 3.14
    if terminate is not None:
        terminate()
    else:
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            if process.is_alive():
                process.terminate()
        for process in processes:
            process.join(timeout=5)
            if process.is_alive():
                process.kill()
                process.join(timeout=5)
    if manager is not None and manager is not threading.current_thread():
        manager.join(timeout=10)
    pool.shutdown(wait=True)


def _worker_init(parent: Optional[int]) -> None:
    """In each worker: leave Ctrl-C to the parent (it stops the pool), take the default
    action on SIGTERM/SIGHUP, die with the parent (the kernel kills the worker when the
    parent dies, by ``prctl(PR_SET_PDEATHSIG)`` on Linux, else a watch thread), and use one
    BLAS thread (the workers are one process per core already)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)
    expected = parent if parent is not None else os.getppid()
    if not _kill_with_parent():
        threading.Thread(target=_watch_parent, args=(expected,), daemon=True,
                         name="twosphere-parent-watch").start()
    if os.getppid() != expected:  # the parent died before the death signal was set
        os._exit(1)


def _kill_with_parent() -> bool:
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        return libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent: int) -> None:
    import time

    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(1)


def _call(func, columns, options):
    return func(**columns, **options)


# --------------------------------------------------------------------------- dask
#: Seconds to connect to a Dask scheduler and hear it answer as one.
CONNECT_TIMEOUT = 10.0
#: Address schemes of Dask's comms that take ``host:port``.
_HOST_PORT_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
_ALLOWED = ("tcp://HOST:PORT (port 8786 if left out), tls://, ws://, wss://, ucx://, or "
            "'local'")


def _import_distributed():
    try:
        import distributed
    except ImportError as error:
        raise DaskNotInstalled(
            "the Dask scheduler needs the optional extra 'dask': "
            "pip install 'twosphere[dask]' (or pip install 'dask[distributed]')"
        ) from error
    return distributed


def check_scheduler_address(address: str) -> str:
    """``address`` with its scheme (``tcp://`` if none): :class:`SchedulerAddressError`
    unless it is ``SCHEME://HOST[:PORT]`` with a known scheme and a port in 1-65535."""
    text = address.strip()
    scheme, sep, location = text.partition("://")
    if not sep:
        scheme, location = "tcp", text
    where = f"--scheduler {address!r}"
    if scheme == "inproc":
        return text
    if scheme not in _HOST_PORT_SCHEMES:
        raise SchedulerAddressError(f"{where}: unknown scheme {scheme + '://'!r}; allowed: "
                                    f"{_ALLOWED}")
    match = re.fullmatch(r"(\[[0-9A-Fa-f:.]+\]|[^\s/:\[\]]+)(?::([^/]*))?/?", location)
    if not match:
        raise SchedulerAddressError(f"{where} is not a Dask scheduler address; allowed: "
                                    f"{_ALLOWED}")
    port = match.group(2)
    if port is not None and not (port.isdigit() and 1 <= int(port) <= 65535):
        raise SchedulerAddressError(f"{where}: port {port!r} is not a number in 1-65535")
    location = location.rstrip("/")
    if port is None and scheme != "ucx":
        location += ":8786"  # Dask's default port
    return f"{scheme}://{location}"


def probe_scheduler(address: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """:class:`SchedulerUnavailable` unless a Dask scheduler answers at ``address``.

    First a plain TCP connection (a refused connection or an unknown host is reported at
    once), then Dask's handshake and an ``identity`` request, each bounded by ``timeout``
    seconds.  ``distributed.Client`` bounds only the connect: a server that accepts but does
    not speak Dask (an HTTP server, a proxy) makes it wait for minutes, or misread a reply
    as a frame length and try to allocate exabytes.  The probe runs in its own thread and
    event loop, so it also works where the caller has a running loop (Jupyter).
    """
    import asyncio
    import socket

    scheme, _, location = address.partition("://")
    if scheme in ("tcp", "tls", "ws", "wss"):
        match = re.fullmatch(r"\[?(.*?)\]?(?::(\d+))?", location)
        host, port = match.group(1), int(match.group(2) or 8786)
        try:
            socket.create_connection((host, port), timeout=timeout).close()
        except socket.gaierror as error:
            raise SchedulerUnavailable(f"cannot reach the Dask scheduler at {address}: host "
                                       f"{host!r} not found ({error.strerror})") from None
        except TimeoutError:
            raise SchedulerUnavailable(f"no answer from {address} within {timeout:g} s (the "
                                       "scheduler is down or unreachable)") from None
        except OSError as error:
            raise SchedulerUnavailable(f"cannot reach the Dask scheduler at {address}: "
                                       f"{error.strerror or error}") from None

    import distributed.comm
    from distributed.security import Security

    security = Security().get_connection_args("client")  # TLS settings from Dask's config

    async def identify():
        comm = await distributed.comm.connect(address, timeout=timeout, **security)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    outcome: dict[str, Any] = {}

    def run():
        try:
            outcome["reply"] = asyncio.run(asyncio.wait_for(identify(), timeout))
        except BaseException as error:  # judged below, in the caller's thread
            outcome["error"] = error

    thread = threading.Thread(target=run, daemon=True, name="twosphere-dask-probe")
    thread.start()
    thread.join(timeout + 5)
    error, reply = outcome.get("error"), outcome.get("reply")
    if thread.is_alive() or isinstance(error, TimeoutError):  # ours or Dask's connect's
        raise SchedulerUnavailable(f"no Dask scheduler answered at {address} within "
                                   f"{timeout:g} s (down, unreachable, or not Dask)")
    if isinstance(error, OSError):
        raise SchedulerUnavailable(f"cannot reach the Dask scheduler at {address}: "
                                   f"{error.strerror or str(error).splitlines()[0]}")
    if error is not None or not (isinstance(reply, dict) and reply.get("type") == "Scheduler"):
        raise SchedulerUnavailable(f"{address} answers, but not as a Dask scheduler")


def _dask_client(scheduler, jobs, timeout: float = CONNECT_TIMEOUT):
    """``(client, owned)``: a client for ``scheduler`` and whether this call must close it."""
    distributed = _import_distributed()
    if isinstance(scheduler, distributed.Client):
        return scheduler, []
    if isinstance(scheduler, str):
        if scheduler.strip() == "local":
            cluster = distributed.LocalCluster(
                n_workers=jobs if jobs > 1 else None, threads_per_worker=1,
                dashboard_address=None,
            )
            client = distributed.Client(cluster)
            return client, [client, cluster]
        address = check_scheduler_address(scheduler)
        probe_scheduler(address, timeout)
        try:
            client = distributed.Client(address, timeout=timeout)
        except (OSError, TimeoutError) as error:  # it went away after the probe
            raise SchedulerUnavailable(f"cannot use the Dask scheduler at {address}: "
                                       f"{str(error).splitlines()[0]}") from None
        return client, [client]
    client = distributed.Client(scheduler)  # a cluster object
    return client, [client]


def _run_dask(func, options, chunk, finished, count, scheduler, jobs) -> None:
    distributed = _import_distributed()
    with interruptible():
        client, owned = _dask_client(scheduler, jobs)
        try:
            window = _window(max(1, sum(client.nthreads().values()), jobs))
            index = {}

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
