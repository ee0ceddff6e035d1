"""Signals: SIGINT, SIGTERM and SIGHUP turned into one clean stop of a run.

Inside :func:`interruptible` they raise :class:`Interrupted` (exit code ``128 + signum``);
:func:`signals_held` defers them while a commit renames files or a process pool runs.  A
signal inherited as ignored (``nohup``) stays ignored.
"""

from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager
from typing import Iterator, Optional

__all__ = ["SIGNALS", "Interrupted", "interruptible", "signals_held", "raise_pending",
           "committed"]

#: The signals a run turns into :class:`Interrupted`: Ctrl-C, ``kill``, a closed terminal.
SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                if hasattr(signal, name))


class Interrupted(KeyboardInterrupt):
    """A run stopped by signal ``signum`` after committing the files ``written``;
    ``outcome`` says what that means for the outputs (a caller may set another)."""

    def __init__(self, signum: int, written=()) -> None:
        self.signum, self.written = int(signum), tuple(written)
        self.outcome = (f"the outputs were written: {', '.join(map(str, self.written))}"
                        if self.written else "earlier outputs are unchanged")
        self.exit_code = 128 + self.signum
        super().__init__(self.message)

    @property
    def message(self) -> str:
        return f"interrupted by {signal.Signals(self.signum).name}; {self.outcome}"


#: The active :func:`interruptible`: the signal that arrived (kept, as Python ignores an
#: exception raised in a weakref callback or a destructor) and the files committed.
_ACTIVE: Optional[dict] = None
_HELD: Optional[list[int]] = None  # the signals noted by the active signals_held()


@contextmanager
def interruptible() -> Iterator[None]:
    """Run a command so that SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted`; a
    signal whose handler is not the default is left alone.  Re-entrant; outside the main
    thread a no-op."""
    global _ACTIVE
    if _ACTIVE is not None or threading.current_thread() is not threading.main_thread():
        yield
        return
    state = _ACTIVE = {"signum": None, "written": []}

    def handler(signum, frame):
        state["signum"] = signum
        raise Interrupted(signum, state["written"])

    previous = {signum: signal.signal(signum, handler) for signum in SIGNALS
                if signal.getsignal(signum) in (signal.SIG_DFL, signal.default_int_handler)}
    hook = sys.unraisablehook

    def quiet(unraisable):  # swallowed (a weakref callback): kept above, raised again later
        if not isinstance(unraisable.exc_value, Interrupted):
            hook(unraisable)

    sys.unraisablehook = quiet
    try:
        yield
        raise_pending()  # a signal that arrived must end the run, even if swallowed
    except Exception:  # ... or wrapped (a RuntimeError of a class's __set_name__): it wins
        raise_pending()
        raise
    finally:
        _ACTIVE = None
        sys.unraisablehook = hook
        for signum, old in previous.items():
            signal.signal(signum, old)


def raise_pending() -> None:
    """Raise the :class:`Interrupted` of a signal that arrived in the active
    :func:`interruptible` (its exception may have been swallowed)."""
    if _ACTIVE is not None and _ACTIVE["signum"] is not None:
        raise Interrupted(_ACTIVE["signum"], _ACTIVE["written"])


def committed(paths) -> None:
    """The run has committed ``paths``: an :class:`Interrupted` from now on says so."""
    if _ACTIVE is not None:
        _ACTIVE["written"].extend(paths)


@contextmanager
def signals_held() -> Iterator[list[int]]:
    """Hold SIGINT, SIGTERM and SIGHUP until the block has run, then raise them again
    under the previous handlers.  Yields the signals that arrived (a loop may poll them).
    Re-entrant; outside the main thread it holds nothing."""
    global _HELD
    if _HELD is not None or threading.current_thread() is not threading.main_thread():
        yield [] if _HELD is None else _HELD
        return
    pending: list[int] = []
    previous = {signum: signal.signal(signum, lambda signum, frame: pending.append(signum))
                for signum in SIGNALS if signal.getsignal(signum) not in (signal.SIG_IGN, None)}
    _HELD = pending
    try:
        yield pending
    finally:
        _HELD = None
        for signum, old in previous.items():
            signal.signal(signum, old)
        for signum in dict.fromkeys(pending):
            signal.raise_signal(signum)
