"""The exceptions of twosphere, by cause: what the user can fix, and what failed.

The CLI exits 2 on a :class:`UserError` (bad input), 1 on anything else that escapes a
command, ``128 + signal number`` on a signal.  Each subclasses the builtin a Python caller
expects (``ValueError``, ``RuntimeError``).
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
