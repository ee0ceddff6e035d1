"""The numbers the paper prints, read from ``twosphere_cli/data/published-values.toml``.

Its schema (``schema = 2``): ``[[value]]`` entries with the fields of
:class:`PublishedValue` (``value`` as printed, ``compute`` a computation of
``studies.reproduction``, ``errata`` ids of docs/errata.md), and ``[table1]`` with those of
:class:`PublishedTable`.

Numbers are read as ``decimal.Decimal``, so ``3.270`` keeps its last zero and ``569e-6`` its
three digits: a value is reproduced when ours rounds to the printed digits
(:func:`rounds_to_printed`).  The numeric layers may import this module; it imports only
:mod:`twosphere_cli.data`.

References
----------
.. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
   swimmer", arXiv:2206.05272 (2022).
"""

from __future__ import annotations

import dataclasses
import decimal
from typing import Optional

from .data import toml_document

__all__ = ["PublishedValue", "PublishedTable", "published_values", "published_value",
           "table1", "rounds_to_printed", "DATA_FILE"]

#: The data file inside the package ``twosphere_cli.data``.
DATA_FILE = "published-values.toml"


class _Parameters:
    params: dict

    def parameters(self) -> dict[str, float]:
        """``params`` (the swimmer's groups) as floats."""
        return {key: float(value) for key, value in self.params.items()}


@dataclasses.dataclass(frozen=True)
class PublishedValue(_Parameters):
    """One number the paper states, as printed, and the computation that reproduces it."""

    id: str
    where: str
    quantity: str
    model: Optional[str]
    params: dict
    compute: str
    method: Optional[str]
    printed: decimal.Decimal
    errata: tuple[str, ...] = ()

    @property
    def value(self) -> float:
        return float(self.printed)

    @property
    def text(self) -> str:
        """The printed digits (``"3.270"``, ``"0.000569"``)."""
        return str(self.printed)


@dataclasses.dataclass(frozen=True)
class PublishedTable(_Parameters):
    """Table I: its fixed parameters and its rows ``(R_a, S_a, V1, L1)`` as printed (the
    headings' scale factors folded in)."""

    where: str
    model: str
    params: dict
    columns: tuple[str, ...]
    rows: tuple[tuple, ...]
    errata: tuple[str, ...] = ()

    def column(self, name: str) -> list:
        """One column, as printed (``Decimal`` or ``int``)."""
        index = self.columns.index(name)
        return [row[index] for row in self.rows]

    def floats(self, name: str) -> list[float]:
        """One column as floats."""
        return [float(v) for v in self.column(name)]


def _document() -> dict:
    document = toml_document(DATA_FILE, parse_float=decimal.Decimal)
    if document.get("schema") != 2:
        raise RuntimeError(f"{DATA_FILE}: schema = {document.get('schema')!r}, expected 2")
    return document


def published_values() -> tuple[PublishedValue, ...]:
    """Every ``[[value]]`` entry, in the file's order."""
    return tuple(
        PublishedValue(id=entry["id"], where=entry["where"], quantity=entry["quantity"],
                       model=entry.get("model"), params=dict(entry.get("params", {})),
                       compute=entry["compute"], method=entry.get("method"),
                       printed=decimal.Decimal(entry["value"]),
                       errata=tuple(entry.get("errata", ())))
        for entry in _document()["value"]
    )


def published_value(key: str) -> PublishedValue:
    """The entry with id ``key`` (``KeyError`` if there is none)."""
    for entry in published_values():
        if entry.id == key:
            return entry
    raise KeyError(f"no published value with id {key!r}")


def table1() -> PublishedTable:
    """Table I as printed."""
    block = _document()["table1"]
    return PublishedTable(where=block["where"], model=block["model"],
                          params=dict(block["params"]), columns=tuple(block["columns"]),
                          rows=tuple(tuple(row) for row in block["rows"]),
                          errata=tuple(block.get("errata", ())))


def rounds_to_printed(value: float, printed) -> bool:
    """True when ``value`` rounded at the last digit of ``printed`` (a ``Decimal`` as read,
    or its text: ``"0.570"``, ``"70e-5"``) equals it."""
    literal = decimal.Decimal(printed)
    quantum = decimal.Decimal(1).scaleb(literal.as_tuple().exponent)
    ours = decimal.Decimal(repr(float(value))).quantize(quantum, rounding=decimal.ROUND_HALF_EVEN)
    return ours == literal
