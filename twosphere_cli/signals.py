"""Signals: SIGINT, SIGTERM and SIGHUP turned into one clean stop of a run.

A leaf module (standard library only), so that the command line can guard a whole command,
from parsing to the last line on stdout, without importing the numeric layers.  Inside
:func:`interruptible` the three signals raise :class:`Interrupted`, a ``KeyboardInterrupt``
that carries the signal (exit code ``128 + signum``) and the files the run had committed by
then, so its message says what is true of the outputs.  :func:`signals_held` defers them
while a commit renames files.

A signal whose disposition the process inherited as ignored (``nohup``, a background job of
a non-interactive shell, which starts with SIGINT ignored) stays ignored: that is what the
parent asked for.  The other two signals still stop the run cleanly.
"""

from __future__ import annotations

import pathlib
import signal
import threading
from contextlib import contextmanager
from typing import Iterator, Optional

__all__ = ["SIGNALS", "Interrupted", "interruptible", "signals_held", "active_guard"]

#: The signals a run turns into :class:`Interrupted`: Ctrl-C, ``kill``, a closed terminal.
SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                if hasattr(signal, name))


class Interrupted(KeyboardInterrupt):
    """A run stopped by a signal.

    ``signum`` is the signal and ``exit_code`` is ``128 + signum`` (130 for SIGINT, 143 for
    SIGTERM, 129 for SIGHUP); ``written`` lists the files this run had already committed
    (none unless the signal came after its outputs were complete); ``outcome`` says what
    that means for the outputs (a caller may set another), ``message`` is the whole line.
    """

    def __init__(self, signum: int, written=()) -> None:
        self.signum = int(signum)
        self.written = tuple(written)
        self.outcome = (f"the outputs were written: {', '.join(str(p) for p in self.written)}"
                        if self.written else "earlier outputs are unchanged")
        super().__init__(self.message)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum

    @property
    def message(self) -> str:
        try:
            name = signal.Signals(self.signum).name
        except ValueError:
            name = f"signal {self.signum}"
        return f"interrupted by {name}; {self.outcome}"


class _Guard:
    """The state of the active :func:`interruptible` context."""

    def __init__(self) -> None:
        self.written: list[pathlib.Path] = []
        #: The signal that arrived, kept in case its exception was swallowed: Python ignores
        #: an exception raised in a weakref callback or a destructor (e.g. while importing).
        self.signum: Optional[int] = None

    def raise_pending(self) -> None:
        """Raise the :class:`Interrupted` of a signal whose exception was swallowed."""
        if self.signum is not None:
            raise Interrupted(self.signum, self.written)


_GUARD: Optional[_Guard] = None
_HOLDING = False


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _is_default(handler) -> bool:
    return handler in (signal.SIG_DFL, signal.default_int_handler)


@contextmanager
def interruptible() -> Iterator[Optional[_Guard]]:
    """Run a command so that SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted`.

    Wrap a whole run in it: staged files are then removed, local worker pools stopped
    (:func:`twosphere_cli.chunks.evaluate`) and the command ends with ``exc.exit_code``
    and ``exc.message``.  A signal whose handler is not the default (ignored under
    ``nohup``, or set by the caller) is left alone.  Re-entrant (an inner context is a
    no-op); outside the main thread it does nothing.
    """
    global _GUARD
    if _GUARD is not None or not _in_main_thread():
        yield _GUARD
        return
    guard = _Guard()

    def handler(signum, frame):
        guard.signum = signum
        raise Interrupted(signum, guard.written)

    previous = {}
    for signum in SIGNALS:
        if _is_default(signal.getsignal(signum)):
            previous[signum] = signal.signal(signum, handler)
    _GUARD = guard
    try:
        yield guard
        guard.raise_pending()  # a signal that arrived must end the run, even if swallowed
    finally:
        _GUARD = None
        for signum, old in previous.items():
            signal.signal(signum, old)


@contextmanager
def signals_held() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP until the block has run, then deliver them.

    Each arriving signal is only noted; at the end the previous handlers are back and the
    noted signals are raised again, so they take effect exactly as they would have (an
    :class:`Interrupted`, or the default action) once the block is complete.  Re-entrant;
    outside the main thread it holds nothing.
    """
    global _HOLDING
    if _HOLDING or not _in_main_thread():
        yield
        return
    pending: list[int] = []

    def note(signum, frame):
        pending.append(signum)

    previous = {}
    for signum in SIGNALS:
        old = signal.getsignal(signum)
        if old not in (signal.SIG_IGN, None):
            previous[signum] = signal.signal(signum, note)
    _HOLDING = True
    try:
        yield
    finally:
        _HOLDING = False
        for signum, old in previous.items():
            signal.signal(signum, old)
        for signum in dict.fromkeys(pending):
            signal.raise_signal(signum)



def active_guard() -> Optional[_Guard]:
    """The guard of the active :func:`interruptible` context (``None`` outside one)."""
    return _GUARD
