"""Models from other installed packages: the entry-point group ``twosphere.models``.

A package adds a model by an entry point of this group whose object is a
:class:`~twosphere_cli.physics.models.Model` or a callable returning one::

    [project.entry-points."twosphere.models"]
    my-model = "my_package.models:MY_MODEL"

The group is read when a name not registered is first looked up, never at import: a broken
plugin only matters to whoever names it.
"""

from __future__ import annotations

import functools
from importlib import metadata

from .errors import UserError

__all__ = ["MODEL_GROUP", "PluginError", "entry_point_objects"]

MODEL_GROUP = "twosphere.models"


class PluginError(UserError):
    """An entry point that cannot be loaded or does not give what its group expects."""


@functools.lru_cache(maxsize=None)
def entry_point_objects(group: str) -> tuple[tuple[str, object], ...]:
    """``(entry name, loaded object)`` of every entry point of ``group``, loaded once; an
    entry that cannot be loaded gives its :class:`PluginError` instead (raised by whoever
    asks for that name)."""
    found = []
    for entry in sorted(metadata.entry_points(group=group), key=lambda e: e.name):
        try:
            found.append((entry.name, entry.load()))
        except Exception as error:  # whatever the other package raises, in one line
            found.append((entry.name, PluginError(
                f"entry point {entry.name!r} of {group!r} ({entry.value}) cannot be loaded: "
                f"{type(error).__name__}: {error}")))
    return tuple(found)
