"""Writing results: CSV/JSON/table text, and all-or-nothing file output.

A run's files are staged in a hidden directory inside the output directory and renamed into
place together (:meth:`StagedOutput.commit`); a failed run leaves the directory as it was.
The first line of a case file lists its run's files, so that the next run of the name
removes those it no longer writes.
"""

from __future__ import annotations

import errno
import json
import math
import os
import pathlib
import secrets
import shutil
import time
from contextlib import contextmanager, nullcontext
from typing import Callable, Iterator, Optional

import numpy as np
import pandas as pd

from . import figures
from .errors import ComputationError, UserError
from .solvers import status_names
from .signals import committed, interruptible, raise_pending, signals_held

__all__ = ["OutputError", "OutputBusy", "StagedOutput", "staged_output", "check_file_name",
           "write_result", "format_rows", "records", "tidy", "note_counts"]


class OutputError(UserError, OSError):
    """The output directory or a file in it cannot be written (a user error)."""


class OutputBusy(ComputationError):
    """Another run has held the output directory for more than :data:`LOCK_TIMEOUT`."""


def check_output_dir(path) -> pathlib.Path:
    """The output directory, created if missing; an error if it is a file or not writable."""
    directory = pathlib.Path(path)
    if directory.exists() and not directory.is_dir():
        raise OutputError(f"output path {str(directory)!r} is a file, not a directory")
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as error:  # a name too long, a loop of links, ...: the user's to fix
        raise OutputError(f"cannot create output directory {str(directory)!r}: "
                          f"{error.strerror}") from None
    if not os.access(directory, os.W_OK | os.X_OK):
        raise OutputError(f"output directory {str(directory)!r} is not writable")
    return directory


#: The longest file name most file systems take, in bytes.
NAME_MAX = 255
#: Room kept for the longest suffix a run adds to its name (``-V_2xx_per_eps2.png``, a
#: Navier-Stokes series' ``-delta3.5.png``), so a name is refused before the computation.
MAX_SUFFIX_BYTES = 55
MAX_NAME_BYTES = NAME_MAX - MAX_SUFFIX_BYTES


def check_file_name(name: str, limit: int = MAX_NAME_BYTES) -> str:
    """``name`` if it is a plain file name of at most ``limit`` bytes."""
    if any(ord(c) < 32 for c in name):
        raise OutputError(f"output name {name!r} contains a control character (NUL, newline, "
                          "...); give a plain file name")
    if not name or os.sep in name or (os.altsep and os.altsep in name) or name in (".", ".."):
        raise OutputError(f"output name {name!r} must be a plain file name; give the directory "
                          "with --out")
    size = len(name.encode("utf-8", "surrogateescape"))
    if size > limit:
        what = "output name" if limit == MAX_NAME_BYTES else "file name"
        raise OutputError(f"{what} of {size} bytes is too long; it may have at most {limit} "
                          "bytes" + (f" (the files add up to {MAX_SUFFIX_BYTES} to it)"
                                     if limit == MAX_NAME_BYTES else ""))
    return name


#: The first line of a case file (a TOML comment: the case file runs as it is).
MANIFEST_PREFIX = "# files of this run: "
UNCHANGED = "nothing was written, earlier outputs are unchanged"


class StagedOutput:
    """Files staged in a hidden directory inside the output directory, moved into place
    together at the end of a run (:meth:`commit`), or removed with it (:meth:`discard`)."""

    def __init__(self, directory) -> None:
        directory = pathlib.Path(directory)
        # the directories this run makes, removed again (deepest first) if it writes nothing
        self._made = [path for path in (directory, *directory.parents)
                      if not os.path.lexists(path)]
        self.directory = check_output_dir(directory)
        self._stage: Optional[pathlib.Path] = None
        self._finals: list[pathlib.Path] = []
        self._earlier: Optional[tuple[str, str]] = None

    def replaces_run(self, name: str, case_file: str) -> None:
        """The commit removes the files of the earlier run of ``name`` (:meth:`_stale`)."""
        self._earlier = (name, case_file)

    def write(self, name: str, writer: Callable[[pathlib.Path], None]) -> pathlib.Path:
        """Stage ``name`` (a plain file name): ``writer(staged_path)`` writes the content."""
        final = self.directory / check_file_name(name, NAME_MAX)
        try:
            if self._stage is None:
                with signals_held():  # the stage is never made without being recorded
                    stage = self.directory / f".twosphere-{secrets.token_hex(8)}.tmp"
                    stage.mkdir()  # ordinary modes (mkdtemp's are 0700)
                    self._stage = stage
            self._finals.append(final)
            writer(self._stage / final.name)
        except OSError as error:  # permission, disk full, ...: the user's to fix, not ours
            raise OutputError(f"cannot write {str(final)!r}: {error.strerror or error} "
                              f"({UNCHANGED})") from None
        return final

    def write_text(self, name: str, text: str) -> pathlib.Path:
        return self.write(name, lambda p: p.write_text(text, encoding="utf-8"))

    def write_csv(self, name: str, table: pd.DataFrame,
                  progress: Optional[Callable[[str, float], None]] = None) -> pathlib.Path:
        """Stage ``NAME.csv`` in chunks of :data:`WRITE_CHUNK_ROWS` rows, calling
        ``progress(label, fraction)`` after each if there are several."""
        _refuse_silent_nan(name, table)
        shown = tidy(table)

        def chunked(path: pathlib.Path) -> None:
            with open(path, "w", encoding="utf-8", newline="") as handle:
                for start in range(0, max(len(shown), 1), WRITE_CHUNK_ROWS):
                    shown.iloc[start:start + WRITE_CHUNK_ROWS].to_csv(
                        handle, index=False, header=start == 0, float_format=FLOAT_FORMAT)
                    if progress is not None and len(shown) > WRITE_CHUNK_ROWS:
                        progress(f"writing {name}", min(start + WRITE_CHUNK_ROWS, len(shown))
                                 / len(shown))

        return self.write(name, chunked)

    def write_figure(self, name: str, figure) -> pathlib.Path:
        fmt = name.rsplit(".", 1)[-1]
        return self.write(name, lambda p: figures.save(figure, p, fmt))  # in the style

    @property
    def paths(self) -> list[pathlib.Path]:
        """The final paths of the files staged so far."""
        return list(self._finals)

    def commit(self) -> list[pathlib.Path]:
        """Move every staged file into place, all or none; returns the final paths."""
        finals, done = list(self._finals), False
        try:
            raise_pending()  # nothing is committed after a signal (swallowed or not)
            with _directory_lock(self.directory), signals_held():
                for final in finals:
                    if final.is_dir() and not final.is_symlink():
                        raise OutputError(f"cannot write {str(final)!r}: a directory of that "
                                          "name is in the way; remove it or choose another "
                                          f"--name ({UNCHANGED})")
                if finals:
                    self._swap(finals + self._stale(finals), len(finals))
                committed(finals)  # before a held signal is delivered
                done = True
        finally:
            self.discard(keep_directory=done and bool(finals))
        return finals

    def _stale(self, finals: list[pathlib.Path]) -> list[pathlib.Path]:
        """The files ``NAME.*``, ``NAME-*`` the earlier run of this name listed that this run
        does not write and no other case file lists (a run named ``NAME-surface``)."""
        if self._earlier is None:
            return []
        name, case_file = self._earlier
        others = {file for other in self.directory.glob("*.case.toml")
                  if other.name != case_file for file in _listed(other)}
        paths = [self.directory / file for file in _listed(self.directory / case_file)
                 if file.startswith((f"{name}.", f"{name}-")) and file not in others]
        return [p for p in paths if p not in finals and p.is_file() and not p.is_symlink()]

    def _swap(self, files: list[pathlib.Path], new: int) -> None:
        """Put the first ``new`` files in place and remove the others, each earlier file
        moved aside into the stage first (and back if a rename fails)."""
        aside, placed = [], []
        try:
            for index, final in enumerate(files):
                if os.path.lexists(final):
                    aside.append((final, self._stage / f"{index}.old.tmp"))
                    os.replace(final, aside[-1][1])
                if index < new:
                    os.replace(self._stage / final.name, final)
                    placed.append(final)
        except OSError as error:
            for final in placed:  # the directory as it was: no new file, every earlier one
                os.unlink(final)
            for final, kept in aside:
                os.replace(kept, final)
            raise OutputError(f"cannot write {str(error.filename or final)!r}: "
                              f"{error.strerror or error} ({UNCHANGED})") from None

    def discard(self, keep_directory: bool = False) -> None:
        """Remove the stage and, unless ``keep_directory``, the empty directories it made."""
        with signals_held():  # a second Ctrl-C does not leave half the stage behind
            if self._stage is not None:
                shutil.rmtree(self._stage, ignore_errors=True)
                self._stage = None
            self._finals.clear()
            for made in ([] if keep_directory else self._made):  # deepest first
                try:
                    made.rmdir()
                except OSError:  # not empty: another run's, or in use
                    break


def _listed(case_file: pathlib.Path) -> list[str]:
    """The plain file names the first line of ``case_file`` lists."""
    try:
        with open(case_file, encoding="utf-8") as handle:
            first = handle.readline(1 << 20)
        names = json.loads(first[len(MANIFEST_PREFIX):]) if first.startswith(
            MANIFEST_PREFIX) else []
    except (OSError, UnicodeDecodeError, ValueError):
        return []
    names = list(names) if isinstance(names, dict) else names  # the earlier {name: SHA-256}
    return [name for name in names if isinstance(name, str) and name == os.path.basename(name)
            and name not in ("", ".", "..")] if isinstance(names, list) else []


#: Rows of a CSV written at a time when a table is large (a progress step each).
WRITE_CHUNK_ROWS = 100_000
#: The numbers of every CSV: 12 significant digits.
FLOAT_FORMAT = "%.12g"
#: How long a commit waits for another run's commit into the same directory.
LOCK_TIMEOUT = 60.0


@contextmanager
def _directory_lock(directory: pathlib.Path) -> Iterator[None]:
    """An exclusive ``flock`` on the directory, or on a hidden ``.twosphere.lock`` in it
    where the file system cannot lock a directory (NFS)."""
    try:
        import fcntl  # lazy: POSIX only
    except ImportError:  # no lock
        yield
        return
    deadline, lock_file = time.monotonic() + LOCK_TIMEOUT, False
    handle = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        while True:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    raise OutputBusy(f"another run is writing into {str(directory)!r} and has "
                                     f"held it for more than {LOCK_TIMEOUT:g} s; {UNCHANGED}: "
                                     "try again later") from None
                time.sleep(0.02)
            except OSError as error:
                if lock_file or error.errno not in (errno.EBADF, errno.ENOLCK,
                                                    errno.EOPNOTSUPP, errno.EINVAL):
                    raise OutputError(f"cannot lock the output directory {str(directory)!r} "
                                      f"against another run: {error.strerror}") from None
                os.close(handle)
                lock_file, handle = True, os.open(directory / ".twosphere.lock",
                                                  os.O_RDWR | os.O_CREAT, 0o666)
        yield
    finally:
        os.close(handle)  # releases the lock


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


def write_result(case, result, progress=None) -> list[pathlib.Path]:
    """Write a run (a resolved case and its :class:`~twosphere_cli.runs.RunResult`):
    ``NAME.csv``, its figures, extra files and ``NAME.case.toml``, all or none."""
    output = case.output
    case_file = f"{output.name}.case.toml"
    with interruptible(), staged_output(output.dir) as out:
        out.replaces_run(output.name, case_file)
        out.write_csv(f"{output.name}.csv", result.table, progress)
        drawn = result.figures if output.figure else ()
        with figures.styled(case.figure.style) if drawn else nullcontext():
            for spec in drawn:  # the style (a file: read and checked) entered once
                figure = figures.draw(spec, result.table)
                try:
                    for fmt in output.figure_formats:
                        out.write_figure(f"{output.name}{spec.suffix}.{fmt}", figure)
                finally:  # pyplot keeps every figure open until closed
                    figures.close(figure)
        for suffix, text in result.files.items():
            out.write_text(f"{output.name}{suffix}", text)
        listing = [path.name for path in out.paths] + [case_file]
        out.write_text(case_file, MANIFEST_PREFIX + json.dumps(listing) + "\n" + case.text())
        return out.paths


# --------------------------------------------------------------------------- tables
#: Result columns that may be NaN only on a row whose ``note`` says why.
RESULT_COLUMNS = ("V", "R_x", "V_x", "xi_x", "R_xx", "V_xx", "D_hat", "L", "V_2xx_per_eps2")


def _refuse_silent_nan(name: str, table: pd.DataFrame) -> None:
    """No non-finite number is written without a ``note`` on its row.

    A NaN passes without one only where its column does not apply to the row's method (NaN
    on every row of it, finite on another's: ``A, B, C`` of an exact row), never in
    :data:`RESULT_COLUMNS` (except ``R_x, V_x`` beside ``A, B, C``).
    """
    empty = pd.Series("", index=table.index)
    silent_rows = table.get("note", empty).fillna("").astype(str) == ""
    produced_by_all = set(RESULT_COLUMNS) - ({"R_x", "V_x"} if "A" in table else set())
    # harmonics labels the method (its order N), empty for one without an order (exact)
    numeric = [column for column in table.columns if column not in ("note", "harmonics")
               and pd.api.types.is_numeric_dtype(table[column])
               and not pd.api.types.is_bool_dtype(table[column])]
    values = table[numeric].astype(float)
    missing = values.isna()
    # a column that does not apply to a method: NaN on all its rows, finite on another's
    optional = pd.Series([column not in produced_by_all for column in numeric], index=numeric,
                         dtype=bool) & np.isfinite(values).any()
    not_applying = missing.groupby(table.get("method", empty), dropna=False).transform("all")
    silent = {"infinite": (np.isinf(values) & silent_rows.to_numpy()[:, None]).sum(),
              "NaN": (missing & ~(not_applying & optional)
                      & silent_rows.to_numpy()[:, None]).sum()}
    for column in numeric:
        for what, counts in silent.items():
            if counts[column]:
                raise RuntimeError(f"{name}: {int(counts[column])} {what} value(s) of "
                                   f"{column} without a note; refusing to write them")

def records(table: pd.DataFrame) -> list[dict]:
    """Rows as plain dicts for JSON, non-finite numbers as ``None``."""
    def clean(value):
        value = value.item() if isinstance(value, np.generic) else value
        finite = not isinstance(value, float) or math.isfinite(value)
        return None if value is pd.NA or not finite else value

    return [{k: clean(v) for k, v in row.items()} for row in tidy(table).to_dict("records")]


#: Columns of whole numbers, NaN where they do not apply (``harmonics`` of a first-harmonic
#: row): written as integers, never ``12.0`` in one output and ``12`` in another.
INTEGER_COLUMNS = ("harmonics", "mesh")


def tidy(table: pd.DataFrame) -> pd.DataFrame:
    """The table as every writer shows it: ``status`` as flag names, whole-number columns
    as integers, ``-0.0`` as ``0``."""
    table = table.copy()
    for column in table.columns:
        values = table[column]
        if column == "status" and pd.api.types.is_numeric_dtype(values) \
                and not pd.api.types.is_bool_dtype(values):
            known = values.notna().to_numpy()
            names = np.full(len(values), "", dtype=object)
            names[known] = status_names(values[known].to_numpy(np.int64))
            table[column] = names
        elif column in INTEGER_COLUMNS and pd.api.types.is_float_dtype(values):
            finite = values.dropna()
            if np.all(np.isfinite(finite)) and np.all(finite == np.round(finite)):
                table[column] = values.astype("Int64")
        elif pd.api.types.is_float_dtype(values):
            table[column] = values + 0.0  # -0.0 + 0.0 is 0.0
    return table


def format_rows(table: pd.DataFrame, fmt: str, *, terminal: bool = False,
                max_rows: int = 40) -> str:
    """``table`` for stdout as ``table`` (aligned text, cut at ``max_rows`` rows on a
    terminal), ``csv``, ``json`` or ``ndjson``."""
    if fmt == "json":
        return json.dumps(records(table), indent=2, allow_nan=False)
    if fmt == "ndjson":
        return "\n".join(json.dumps(row, allow_nan=False) for row in records(table))
    if fmt == "csv":
        return tidy(table).to_csv(index=False, float_format=FLOAT_FORMAT).rstrip("\n")
    if fmt != "table":
        raise ValueError(f"format = {fmt!r} is not known; allowed: table, csv, json, ndjson")
    cut = terminal and len(table) > max_rows
    shown = tidy(table.head(max_rows) if cut else table)
    for column in shown.columns[shown.dtypes == "Int64"]:  # to_string shows <NA> there
        shown[column] = shown[column].astype(object).where(shown[column].notna(), "")
    text = shown.to_string(
        index=False, na_rep="", float_format=lambda v: f"{v:.6g}" if math.isfinite(v) else "")
    return text + (f"\n... ({len(table) - max_rows} more rows; pipe the output, or use "
                   "--format csv or --out, for all rows)" if cut else "")


def note_counts(table: pd.DataFrame) -> dict[str, int]:
    """How many rows carry each non-empty ``note`` (for warnings on stderr)."""
    if "note" not in table:
        return {}
    notes = table["note"][table["note"].astype(str) != ""]
    return {str(note): int(count) for note, count in notes.value_counts().items()}
