"""Writing results: CSV/JSON/table text, and all-or-nothing file output.

Every file of a run is first written to a hidden temporary file in the output directory;
only when the whole run has succeeded are they moved into place (``os.replace``, atomic on
one file system).  A failed or interrupted run (exception, Ctrl-C, SIGTERM) removes its
temporary files and leaves earlier outputs exactly as they were.  Names may not leave the
output directory.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import signal
import tempfile
from contextlib import contextmanager
from typing import Callable, Iterator

import numpy as np
import pandas as pd

from .errors import UserError

__all__ = [
    "OutputError",
    "StagedOutput",
    "staged_output",
    "check_output_dir",
    "check_file_name",
    "format_rows",
    "records",
    "terminate_as_interrupt",
]


class OutputError(UserError, OSError):
    """The output directory or a file in it cannot be written (a user error)."""


def check_output_dir(path) -> pathlib.Path:
    """The output directory, created if missing; an error if it is a file or not writable."""
    directory = pathlib.Path(path)
    if directory.exists() and not directory.is_dir():
        raise OutputError(f"output path {str(directory)!r} is a file, not a directory")
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"cannot create output directory {str(directory)!r}: "
                          f"{error.strerror}") from None
    if not os.access(directory, os.W_OK | os.X_OK):
        raise OutputError(f"output directory {str(directory)!r} is not writable")
    return directory


def check_file_name(name: str) -> str:
    """``name`` if it is a plain file name (it cannot leave the output directory)."""
    if not name or os.sep in name or (os.altsep and os.altsep in name) or name in (".", ".."):
        raise OutputError(f"output name {name!r} must be a plain file name")
    return name


class StagedOutput:
    """Files staged in an output directory, committed together at the end of a run."""

    def __init__(self, directory) -> None:
        self.directory = check_output_dir(directory)
        self._staged: list[tuple[pathlib.Path, pathlib.Path]] = []

    def path(self, name: str) -> pathlib.Path:
        """The final path of ``name``, which must stay inside the output directory."""
        return self.directory / check_file_name(name)

    def write(self, name: str, writer: Callable[[pathlib.Path], None]) -> pathlib.Path:
        """Stage ``name``: ``writer(temporary_path)`` writes the content."""
        final = self.path(name)
        handle, temporary = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp",
                                             dir=self.directory)
        os.close(handle)
        temporary = pathlib.Path(temporary)
        self._staged.append((temporary, final))
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; outputs are ordinary files
        writer(temporary)
        return final

    def write_text(self, name: str, text: str) -> pathlib.Path:
        return self.write(name, lambda p: p.write_text(text, encoding="utf-8"))

    def write_csv(self, name: str, table: pd.DataFrame) -> pathlib.Path:
        _refuse_silent_nan(name, table)
        return self.write(name, lambda p: table.to_csv(p, index=False, float_format="%.12g"))

    def write_figure(self, name: str, figure) -> pathlib.Path:
        fmt = name.rsplit(".", 1)[-1]
        return self.write(name, lambda p: figure.savefig(p, format=fmt))  # dpi: the style's

    @property
    def paths(self) -> list[pathlib.Path]:
        """The final paths of the files staged so far."""
        return [final for _, final in self._staged]

    def commit(self) -> list[pathlib.Path]:
        """Move every staged file into place; returns the final paths."""
        finals = []
        for temporary, final in self._staged:
            os.replace(temporary, final)
            finals.append(final)
        self._staged.clear()
        return finals

    def discard(self) -> None:
        for temporary, _ in self._staged:
            try:
                temporary.unlink()
            except FileNotFoundError:
                pass
        self._staged.clear()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def staged_output(directory) -> Iterator[StagedOutput]:
    """``with staged_output(dir) as out: out.write_csv(...)``: all files or none."""
    staged = StagedOutput(directory)
    try:
        yield staged
    except BaseException:
        staged.discard()
        raise
    staged.commit()


#: Result columns that may be NaN only on a row whose ``note`` says why.
RESULT_COLUMNS = ("V", "R_x", "V_x", "xi_x", "R_xx", "V_xx", "D_hat", "L", "V_2xx_per_eps2")


def _refuse_silent_nan(name: str, table: pd.DataFrame) -> None:
    """No non-finite number is written silently: it must come with a ``note`` on its row.

    Every numeric column is checked.  An infinity always needs a note.  A NaN needs one
    too, unless its column does not apply to the row's method: the column is NaN for every
    row of that method and finite for some row of another method (e.g. ``A, B, C`` of an
    exact row beside first-harmonic rows, or ``error_estimate`` of a first-harmonic row
    beside exact rows).  The results every method produces (:data:`RESULT_COLUMNS`) never
    pass that way, except ``R_x, V_x`` where they belong to the first-harmonic scaling form
    (a table with its ``A, B, C``).  A table without a ``method`` column is one group, so
    there no NaN passes without a note (a one-row table included).
    """
    notes = (table["note"].fillna("").astype(str) if "note" in table
             else pd.Series("", index=table.index))
    silent_rows = notes == ""
    groups = (list(table.groupby("method", dropna=False).groups.values()) if "method" in table
              else [table.index])
    produced_by_all = set(RESULT_COLUMNS) - ({"R_x", "V_x"} if "A" in table else set())
    for column in table.columns:
        if column == "note" or not pd.api.types.is_numeric_dtype(table[column]) \
                or pd.api.types.is_bool_dtype(table[column]):
            continue
        values = table[column].astype(float)
        infinite = np.isinf(values) & silent_rows
        if infinite.any():
            raise RuntimeError(f"{name}: {int(infinite.sum())} infinite value(s) of {column} "
                               "without a note; refusing to write them")
        missing = values.isna()
        finite = np.isfinite(values)
        for rows in groups:
            if (column not in produced_by_all and missing.loc[rows].all()
                    and finite.drop(rows).any()):
                continue  # the column does not apply to this method
            silent = missing.loc[rows] & silent_rows.loc[rows]
            if silent.any():
                raise RuntimeError(f"{name}: {int(silent.sum())} NaN value(s) of {column} "
                                   "without a note; refusing to write them")


@contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Turn SIGTERM into ``KeyboardInterrupt`` while a run is under way, so that staged
    files are removed as on Ctrl-C."""
    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not in the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


# --------------------------------------------------------------------------- stdout
def _clean(value):
    if isinstance(value, (np.floating, float)):
        value = float(value)
        return None if math.isnan(value) else value
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def records(table: pd.DataFrame) -> list[dict]:
    """Rows as plain dicts (NaN as None) for JSON."""
    return [{k: _clean(v) for k, v in row.items()} for row in table.to_dict(orient="records")]


def format_rows(table: pd.DataFrame, fmt: str, *, terminal: bool = False,
                max_rows: int = 40) -> str:
    """``table`` for stdout as ``table`` (aligned text), ``csv``, ``json`` or ``ndjson``.

    JSON is always an array of row objects (one row or many: scripts can rely on it);
    NDJSON is one object a line.  NaN is ``null``.  The aligned table is cut at
    ``max_rows`` rows only on a terminal (``terminal=True``), saying how to get all rows; a
    pipe or a file gets every row.
    """
    if fmt == "json":
        return json.dumps(records(table), indent=2, allow_nan=False)
    if fmt == "ndjson":
        return "\n".join(json.dumps(row, allow_nan=False) for row in records(table))
    if fmt == "csv":
        return table.to_csv(index=False, float_format="%.12g").rstrip("\n")
    if fmt != "table":
        raise ValueError(f"format = {fmt!r} is not known; allowed: table, csv, json, ndjson")
    cut = terminal and len(table) > max_rows
    shown = table.head(max_rows) if cut else table
    text = shown.to_string(index=False, float_format=lambda v: f"{v:.6g}")
    if cut:
        text += (f"\n... ({len(table) - max_rows} more rows; pipe the output, or use --format "
                 "csv or --out, for all rows)")
    return text


def note_counts(table: pd.DataFrame) -> dict[str, int]:
    """How many rows carry each non-empty ``note`` (for warnings on stderr)."""
    if "note" not in table:
        return {}
    notes = table["note"][table["note"].astype(str) != ""]
    return {str(note): int(count) for note, count in notes.value_counts().items()}


# --------------------------------------------------------------------------- a run's files
def write_result(case, result) -> list[pathlib.Path]:
    """Write a run: ``NAME.csv``, its figures, extra files and ``NAME.case.toml``, all or none.

    ``case`` is a resolved :class:`~twosphere_cli.cases.Case` (its ``output`` says where and
    in which formats; its ``document`` is written as the case file), ``result`` a
    :class:`~twosphere_cli.runs.RunResult`.  Figures are drawn from ``result.table`` and
    saved in the case's style (``case.figure.style``).  Returns the paths written.
    """
    from . import figures
    from .cases import dump_case

    output = case.output
    with terminate_as_interrupt(), staged_output(output.dir) as out:
        out.write_csv(f"{output.name}.csv", result.table)
        for spec in result.figures if output.figure else ():
            with figures.styled(case.figure.style):
                figure = figures.draw(spec, result.table)
                try:
                    for fmt in output.figure_formats:
                        out.write_figure(f"{output.name}{spec.suffix}.{fmt}", figure)
                finally:  # pyplot keeps every figure open until closed
                    figures.close(figure)
        for suffix, text in result.files.items():
            out.write_text(f"{output.name}{suffix}", text)
        out.write_text(f"{output.name}.case.toml", dump_case(case.document))
        paths = out.paths
    return paths
