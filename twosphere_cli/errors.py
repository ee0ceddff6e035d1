"""The exceptions of twosphere, by cause: what the user can fix, and what failed.

The command line maps them to exit codes: a :class:`UserError` is bad input (exit 2: a
value, a key, a flag, a file or a directory the user can correct); anything else that
escapes a command is a computation that failed (exit 1).  Signals end a run with
``128 + signal number`` (130 for Ctrl-C, 143 for SIGTERM).

Both kinds subclass the builtin exception a Python caller expects (``ValueError`` for bad
input, ``RuntimeError`` for a failed computation), so the numeric API stays idiomatic.
"""

from __future__ import annotations

__all__ = ["UserError", "ParameterError", "ComputationError"]


class UserError(ValueError):
    """Input the user can correct: the message names the value, key or flag, and what is
    allowed.  Exit code 2 on the command line."""


class ParameterError(UserError):
    """A physical parameter outside its range (e.g. overlapping spheres, a negative
    density), raised by the numeric core."""


class ComputationError(RuntimeError):
    """A computation that could not be completed (exit code 1)."""
