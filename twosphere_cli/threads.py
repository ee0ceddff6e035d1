"""One BLAS thread for the numeric kernels.

The solvers make many small matrix products and solves (a few dozen harmonics, blocks of a
few points); a multi-threaded BLAS (OpenBLAS) spawns and spins its threads on each short
call.  On a busy machine that made ``twosphere optimize --delta 2.5:10:4 --method exact``
take 25.8 s against 2.1 s with one thread.  :func:`single_blas_thread` limits BLAS to one
thread for the duration of a computation (``threadpoolctl``); parallelism comes from
``--jobs`` and Dask, one process per core.
"""

from __future__ import annotations

import contextlib
import sys

__all__ = ["single_blas_thread"]

_CONTROLLER = {}


def _controller():
    """A cached ``ThreadpoolController`` (inspecting the loaded libraries costs ~0.2 ms),
    made anew when modules were imported since (a new BLAS may have been loaded)."""
    from threadpoolctl import ThreadpoolController

    loaded = len(sys.modules)
    if _CONTROLLER.get("modules") != loaded:
        _CONTROLLER.update(modules=loaded, controller=ThreadpoolController())
    return _CONTROLLER["controller"]


@contextlib.contextmanager
def single_blas_thread():
    """Limit BLAS to one thread inside the block (re-entrant; ~60 us)."""
    with _controller().limit(limits=1, user_api="blas"):
        yield
