"""Chunked evaluation: bounded memory, a progress hook, local processes or Dask.

:func:`evaluate` calls a picklable function on chunks of parameter columns; a chunk's work
depends only on its values, so this process, local workers and Dask give bit-identical
results.  The caller says what a point costs: this module knows no models or methods.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
import pathlib
import re
import signal
import socket
import threading
import time
import warnings
from collections.abc import Callable, Mapping
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Optional

import numpy as np
import psutil
import threadpoolctl

from .errors import ComputationError, UserError
from .signals import SIGNALS, signals_held

__all__ = ["evaluate", "run_in_processes", "worker_init", "keep_freed_memory",
           "chunk_size_for", "memory_budget", "check_memory", "usable_cores", "plan_workers",
           "check_scheduler_address", "DaskNotInstalled", "MemoryLimitError",
           "SchedulerAddressError", "SchedulerUnavailable", "ResourceNote"]


class DaskNotInstalled(UserError, ImportError):
    """A Dask scheduler was asked for but the optional extra is not installed."""


class MemoryLimitError(UserError):
    """A point (or the chunk asked for) needs more memory than the budget (exit 2)."""


class SchedulerAddressError(UserError):
    """A malformed Dask scheduler address (exit 2)."""


class SchedulerUnavailable(ComputationError):
    """No Dask scheduler answers at an address: down, unreachable, or not Dask (exit 1)."""


class ResourceNote(UserWarning):
    """Fewer workers run than asked for (the default ``notify`` of :func:`evaluate`)."""


# --------------------------------------------------------------------------- memory
#: Working memory a chunk aims at: a constant, not a share of the free memory, so that the
#: chunks (and so the results) are the same on every machine.
CHUNK_BYTES = 64 * 2**20
#: Share of the available memory one evaluation may use (all its workers together).
MEMORY_FRACTION = 0.5
#: What a worker process needs besides its chunk (interpreter, numpy, scipy, work arrays).
WORKER_BYTES = 256 * 2**20
#: The memory cgroup limits (v2, v1) a container sees as its own; psutil sees the host's.
CGROUP_LIMITS = ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes")


def chunk_size_for(point_bytes: int, max_chunk_points: int = 65536) -> int:
    """Points per chunk: a power of two, at most ``max_chunk_points``, working in at most
    :data:`CHUNK_BYTES` (one point if a point needs more)."""
    size = min(int(max_chunk_points), max(1, CHUNK_BYTES // max(1, int(point_bytes))))
    return 2 ** int(math.log2(size))


def memory_budget() -> int:
    """Bytes one evaluation may use: :data:`MEMORY_FRACTION` of the available memory
    (psutil), lowered to the container's memory cgroup limit."""
    found = [psutil.virtual_memory().available]
    for path in CGROUP_LIMITS:
        try:
            value = pathlib.Path(path).read_text(encoding="ascii").strip()
        except OSError:  # not Linux, or no such cgroup
            continue
        found += [int(value)] if value.isdigit() and int(value) < 2**60 else []  # or "max"
    return int(MEMORY_FRACTION * min(found))


def size_text(count: float) -> str:
    """A byte count for people: ``10.4 MB``."""
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if count >= scale:
            return f"{count / scale:.3g} {unit}"
    return f"{count:.0f} B"


def check_memory(point_bytes: int, points: int = 1, budget: Optional[int] = None,
                 what: str = "one point") -> int:
    """The bytes ``points`` points need; :class:`MemoryLimitError` if more than ``budget``
    (default :func:`memory_budget`), naming ``what`` sets a point's memory."""
    share = ", half the available memory" if budget is None else ""
    budget = memory_budget() if budget is None else int(budget)
    need = int(point_bytes) * int(points)
    if need <= budget:
        return need
    limit = f"more than this run may use ({size_text(budget)}{share})"
    if point_bytes <= budget:  # the chunk is too big, not a point
        raise MemoryLimitError(f"chunks of {points:,} points need about {size_text(need)} of "
                               f"memory, {limit}; use smaller chunks")
    raise MemoryLimitError(f"{what} needs about {size_text(point_bytes)} of memory for one "
                           f"point, {limit}")


#: Size of the block :func:`keep_freed_memory` allocates and frees (at most glibc's 32 MiB
#: ceiling of its dynamic mmap threshold, less its header).
KEEP_FREED_BYTES = 16 * 2**20


def keep_freed_memory() -> None:
    """Let the allocator keep the memory a chunk frees for the next chunk.

    glibc maps a fresh block above its mmap threshold, so every chunk's arrays page-fault
    anew (a 1e7-point first-harmonic sweep: 2.3 s of system time for 3.3 s of its own);
    freeing one large mapped block raises the threshold, without touching a page."""
    np.empty(KEEP_FREED_BYTES, dtype=np.uint8)


# --------------------------------------------------------------------------- workers
def usable_cores() -> int:
    """Cores this process may use: its CPU affinity and cgroup quota (``loky.cpu_count``)."""
    import loky  # lazy: 0.2 s of start-up that only --jobs needs

    return max(1, loky.cpu_count())


def plan_workers(jobs: int, chunks: int, chunk_bytes: int = 0,
                 budget: Optional[int] = None) -> tuple[int, Optional[str]]:
    """``(workers, note)``: ``jobs`` capped at the usable cores, the chunks and the workers
    that fit in the memory budget; ``note`` says why fewer than ``jobs`` run, or is None."""
    jobs, chunks = int(jobs), max(1, int(chunks))
    budget = memory_budget() if budget is None else int(budget)
    limits = [(usable_cores(), "{} usable core(s)"), (chunks, "the work is {} chunk(s)"),
              (max(1, budget // (int(chunk_bytes) + WORKER_BYTES)),
               f"each needs about {size_text(chunk_bytes + WORKER_BYTES)} of the "
               f"{size_text(budget)} this run may use")]
    workers = min([jobs] + [limit for limit, _ in limits])
    if workers >= jobs:
        return jobs, None
    why = "; ".join(text.format(limit) for limit, text in limits if limit == workers)
    return workers, f"--jobs {jobs}: running {workers} worker process(es) ({why})"


def _take(array: np.ndarray, shape: tuple[int, ...], start: int, stop: int) -> np.ndarray:
    """Flat points ``start:stop`` of ``array`` broadcast to ``shape``, without materializing
    the broadcast."""
    if array.shape == shape and array.flags.c_contiguous:
        return array.reshape(-1)[start:stop]
    if array.size == 1:
        return np.broadcast_to(array.reshape(()), (stop - start,))
    # by whole rows of the leading axis (strided copies; .flat on a broadcast is slow): the
    # rows the chunk spans, or within one or two rows each part of its row
    full, inner = np.broadcast_to(array, shape), math.prod(shape[1:])
    first, last = start // inner, -(-stop // inner)
    if last - first > 2:
        return full[first:last].reshape(-1)[start - first * inner:stop - first * inner]
    parts = [_take(full[row], shape[1:], max(start - row * inner, 0),
                   min(stop - row * inner, inner)) for row in range(first, last)]
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


# --------------------------------------------------------------------------- evaluate
def evaluate(func: Callable[..., Mapping[str, Any]], columns: Mapping[str, Any], *,
             options: Optional[Mapping[str, Any]] = None, point_bytes: int = 256,
             max_chunk_points: int = 65536, chunk_size: Optional[int] = None, jobs: int = 1,
             scheduler: Any = None, progress: Optional[Callable[[int], Any]] = None,
             notify: Optional[Callable[[str], Any]] = None, memory: Optional[int] = None,
             what: str = "one point") -> dict[str, np.ndarray]:
    """``func(**chunk_columns, **options)`` over the points of ``columns`` in chunks:
    ``{name: array of shape S + trailing}``, ``S`` the columns' broadcast shape.

    ``func`` is picklable and returns arrays with the chunk's points on the first axis.
    ``point_bytes`` and ``max_chunk_points`` set the chunk size (:func:`chunk_size_for`)
    unless ``chunk_size`` is given; ``memory`` is what the evaluation may use, ``what``
    names a point's cost in a refusal.  ``jobs > 1``: local worker processes, capped by
    :func:`plan_workers` and said through ``notify`` (default: a :class:`ResourceNote`).
    ``scheduler``: ``"local"`` (a Dask ``LocalCluster`` for this call), an address, or a
    ``distributed.Client`` (or cluster).  ``progress(n)`` after each chunk of ``n`` points.
    """
    arrays = {name: np.asarray(value) for name, value in columns.items()}
    if not arrays:
        raise ValueError("no parameter columns given")
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{n}{a.shape}" for n, a in arrays.items())
        raise ValueError(f"parameter columns do not broadcast: {shapes}") from None
    size, options = math.prod(shape), dict(options or {})
    chunk_size = chunk_size_for(point_bytes, max_chunk_points) if chunk_size is None else int(
        chunk_size)
    if chunk_size < 1:
        raise ValueError(f"chunk_size = {chunk_size} is not allowed; it must be >= 1")
    if int(jobs) < 1:
        raise ValueError(f"jobs = {jobs} is not allowed; it must be >= 1")
    # no points: one empty call fixes the outputs' dtypes and trailing shapes
    bounds = [(start, min(start + chunk_size, size))
              for start in range(0, size, chunk_size)] or [(0, 0)]
    local = scheduler is None or (isinstance(scheduler, str) and scheduler.strip() == "local")
    if local and size:  # a point (or chunk) that cannot fit is refused here
        budget = memory_budget() if memory is None else memory  # memory read once
        chunk_bytes = check_memory(point_bytes, min(chunk_size, size), budget, what)
        if jobs > 1:
            jobs, note = plan_workers(jobs, len(bounds), chunk_bytes, budget)
            if note and notify:
                notify(note)
            elif note:
                warnings.warn(note, ResourceNote, stacklevel=2)
    out: dict[str, np.ndarray] = {}

    def task(i):  # made when submitted: broadcast columns are copied one chunk at a time
        chunk = {name: _take(a, shape, *bounds[i]) for name, a in arrays.items()}
        return _call, func, chunk, options

    def finished(i, result):
        start, stop = bounds[i]
        for name, value in result.items():
            value = np.asarray(value)
            if value.ndim == 0 or value.shape[0] != stop - start:
                raise ValueError(f"chunk function output {name!r} has shape {value.shape}; "
                                 f"its first axis must be the chunk's {stop - start} points")
            if name not in out:  # allocated from the first chunk's result
                out[name] = np.empty((size,) + value.shape[1:], dtype=value.dtype)
            out[name][start:stop] = value
        if progress is not None and stop > start:
            progress(stop - start)

    if scheduler is not None and size:
        _run_dask(task, finished, len(bounds), scheduler, jobs)
    elif jobs == 1 or len(bounds) == 1:
        keep_freed_memory()
        for i in range(len(bounds)):
            call, *args = task(i)
            finished(i, call(*args))
    else:
        run_in_processes(task, finished, len(bounds), jobs)
    return {name: value.reshape(shape + value.shape[1:]) for name, value in out.items()}


def _call(func, columns, options):
    return func(**columns, **options)


def _feed(executor, task, finished, count, workers, stopped) -> None:
    """Submit ``task(i)`` (a function and its arguments) for every ``i``, at most ``2 workers
    + 2`` in flight, ``finished(i, result)`` as each ends, until all are or ``stopped``."""
    running, submitted = {}, 0
    while (submitted < count or running) and not stopped:
        while submitted < count and len(running) < 2 * workers + 2:
            running[executor.submit(*task(submitted))] = submitted
            submitted += 1
        for future in wait(running, 0.1, FIRST_COMPLETED).done:
            finished(running.pop(future), future.result())


# --------------------------------------------------------------------------- processes
def run_in_processes(task, finished, count: int, workers: int, *, context=None,
                     stop_signal: int = signal.SIGKILL,
                     broken: str = "a worker process ended abruptly (killed, e.g. by the "
                     "out-of-memory killer); try fewer --jobs") -> None:
    """:func:`_feed` on ``workers`` processes; an error or a signal ends them at once.

    The signals are held and polled: a handler's exception inside the pool's code could
    leave a lock held and the stop hanging on it.  A stop sends each worker (its id said
    by :func:`worker_init`) ``stop_signal``, as ``shutdown`` alone would wait for its work;
    :class:`ComputationError` ``broken`` if a worker died."""
    context = context or multiprocessing.get_context()
    # a forkserver's workers are its children, not ours: they check their parent only
    parent = None if context.get_start_method() == "forkserver" else os.getpid()
    started = context.SimpleQueue()
    with signals_held() as stopped:
        pool = ProcessPoolExecutor(workers, context, worker_init, (parent, started))
        ended = False
        try:
            _feed(pool, task, finished, count, workers, stopped)
            ended = not stopped
        except BrokenProcessPool:
            raise ComputationError(broken) from None
        finally:
            while not ended and not started.empty():  # an error or a signal: end them now
                with contextlib.suppress(OSError):  # already gone
                    os.kill(started.get(), stop_signal)
            pool.shutdown(wait=True, cancel_futures=True)


def worker_init(parent: Optional[int], started) -> None:
    """In each worker: say its process id, leave Ctrl-C to the parent (it stops the pool),
    take the default action on SIGTERM/SIGHUP, use one BLAS thread, die with the parent."""
    started.put(os.getpid())
    keep_freed_memory()
    threadpoolctl.threadpool_limits(limits=1, user_api="blas")
    for signum in SIGNALS:  # not the parent's handlers (forked)
        signal.signal(signum, signal.SIG_IGN if signum == signal.SIGINT else signal.SIG_DFL)
    parent = os.getppid() if parent is None else parent
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _watch_parent(parent: int) -> None:
    """End this worker when its parent has died (a killed parent cannot end its workers)."""
    while os.getppid() == parent:
        time.sleep(0.2)
    os._exit(1)


# --------------------------------------------------------------------------- dask
#: Seconds to connect to a Dask scheduler and hear it answer as one.
CONNECT_TIMEOUT = 10.0
_ALLOWED = ("tcp://HOST:PORT (port 8786 if left out), tls://, ws://, wss://, ucx://, or "
            "'local'")


def check_scheduler_address(address: str) -> str:
    """``address`` as ``SCHEME://HOST[:PORT]`` (``tcp://`` if no scheme), else
    :class:`SchedulerAddressError`."""
    text = address.strip()
    scheme, sep, location = text.partition("://")
    scheme, location = (scheme, location) if sep else ("tcp", text)
    where = f"--scheduler {address!r}"
    if scheme == "inproc":
        return text
    if scheme not in ("tcp", "tls", "ws", "wss", "ucx"):
        raise SchedulerAddressError(f"{where}: unknown scheme {scheme + '://'!r}; allowed: "
                                    f"{_ALLOWED}")
    match = re.fullmatch(r"(\[[0-9A-Fa-f:.]+\]|[^\s/:\[\]]+)(?::([^/]*))?/?", location)
    if not match:
        raise SchedulerAddressError(f"{where} is not a Dask scheduler address; allowed: "
                                    f"{_ALLOWED}")
    port = match.group(2)
    if port is not None and not (port.isdigit() and 1 <= int(port) <= 65535):
        raise SchedulerAddressError(f"{where}: port {port!r} is not a number in 1-65535")
    default = ":8786" if port is None and scheme != "ucx" else ""  # Dask's default port
    return f"{scheme}://{location.rstrip('/')}{default}"


def _connect_timeout() -> float:
    """Seconds to wait for a scheduler: :data:`CONNECT_TIMEOUT`, or Dask's own connect
    timeout where that is shorter (its config ``distributed.comm.timeouts.connect``, e.g.
    ``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=2s``; Dask's default, 30 s, is not)."""
    import dask.config
    from dask.utils import parse_timedelta

    configured = dask.config.get("distributed.comm.timeouts.connect", None)
    if configured is None:
        return CONNECT_TIMEOUT
    return min(CONNECT_TIMEOUT, parse_timedelta(configured, default="seconds"))


def _connect(distributed, address: str, timeout: "float | None" = None):
    """``distributed.Client(address)``, given up on after ``timeout`` (default
    :func:`_connect_timeout`): the client retries a refused connection until its timeout
    (so a plain TCP connection is tried first), and its timeout does not bound its wait for
    a server that does not speak Dask (minutes)."""
    if timeout is None:
        timeout = _connect_timeout()
    scheme, _, location = address.partition("://")
    host, port = re.fullmatch(r"\[?(.*?)\]?(?::(\d+))?", location).groups()
    try:
        if scheme in ("tcp", "tls", "ws", "wss"):
            socket.create_connection((host, int(port or 8786)), timeout=timeout).close()
    except OSError as error:  # refused, an unknown host, no answer
        raise SchedulerUnavailable(f"cannot reach the Dask scheduler at {address}: "
                                   f"{error.strerror or 'no answer'}") from None
    outcome: dict[str, Any] = {}

    def connect():
        try:
            outcome["client"] = distributed.Client(address, timeout=timeout)
        except Exception as error:  # judged below, in the caller's thread
            outcome["error"] = str(error).splitlines()[0] if str(error) else repr(error)

    thread = threading.Thread(target=connect, daemon=True, name="twosphere-dask-connect")
    thread.start()
    thread.join(timeout)
    if "client" not in outcome:
        raise SchedulerUnavailable(f"no Dask scheduler answered at {address} within "
                                   f"{timeout:g} s ({outcome.get('error', 'not Dask?')})")
    return outcome["client"]


def _run_dask(task, finished, count, scheduler, jobs) -> None:
    """The chunks on a Dask cluster; a signal (held, polled) or an error closes what this
    call opened."""
    try:
        import distributed  # lazy: the optional extra, only for --scheduler
    except ImportError as error:
        raise DaskNotInstalled("the Dask scheduler needs the optional extra 'dask': pip "
                               "install 'twosphere[dask]' (or pip install 'dask[distributed]')"
                               ) from error
    with signals_held() as stopped, contextlib.ExitStack() as owned:
        if isinstance(scheduler, str) and scheduler.strip() == "local":
            scheduler = distributed.LocalCluster(n_workers=jobs if jobs > 1 else None,
                                                 threads_per_worker=1, dashboard_address=None)
            owned.callback(scheduler.close)
        if isinstance(scheduler, distributed.Client):
            client = scheduler
        else:  # an address, or a cluster object
            client = (_connect(distributed, check_scheduler_address(scheduler))
                      if isinstance(scheduler, str) else distributed.Client(scheduler))
            owned.callback(client.close)  # before the cluster's
        _feed(client.get_executor(pure=False), task, finished, count,
              max(1, sum(client.nthreads().values()), jobs), stopped)
