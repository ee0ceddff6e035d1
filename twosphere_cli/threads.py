"""One BLAS thread for the numeric kernels: their many small products and solves made a
multi-threaded BLAS spin (``optimize --delta 2.5:10:4 --method exact``: 25.8 s against
2.1 s).  Parallelism comes from ``--jobs`` and Dask, one process per core.
"""

from __future__ import annotations

import sys

from threadpoolctl import ThreadpoolController

__all__ = ["single_blas_thread"]

_CONTROLLER: dict = {}


def single_blas_thread():
    """A context limiting BLAS to one thread (re-entrant; ~60 us).  The controller is
    cached (inspecting the loaded libraries costs ~0.2 ms) until modules are imported."""
    if _CONTROLLER.get("modules") != len(sys.modules):  # a new BLAS may have been loaded
        _CONTROLLER.update(modules=len(sys.modules), controller=ThreadpoolController())
    return _CONTROLLER["controller"].limit(limits=1, user_api="blas")
