"""Package data, and cached loaders for the data the numeric layers need.

Each TOML file states its provenance in its header: the paper's printed numbers
(``published-values.toml``, read by :mod:`twosphere_cli.published`), the small-amplitude
Navier-Stokes data and their re-runs on finer meshes, our solver's cache and converged
references, every column a command writes (``columns.toml``), the command line's texts
(``commands.toml``) and the figures' words and colours (``figures.toml``).
``single-sphere-streaming.npz`` tabulates the steady streaming of one sphere
(:mod:`twosphere_cli.physics.streaming`).  Each file is read once per process; arrays are
read-only, never pickles (``allow_pickle=False``).
"""

from __future__ import annotations

import functools
import io
import pathlib
import tomllib
from importlib import resources

import numpy as np

__all__ = ["NAVIER_STOKES_FILE", "STREAMING_TABLE_FILE", "SOLVER_CACHE_FILE",
           "MESH_REFERENCE_FILE", "COLUMNS_FILE", "DERR_REFINED_FILE", "toml_document",
           "navier_stokes_document", "derr_refined_document", "solver_cache_document",
           "mesh_reference_document", "streaming_table_arrays", "column_docs", "shipped_docs"]

NAVIER_STOKES_FILE = "navier-stokes-small-amplitude.toml"
DERR_REFINED_FILE = "navier-stokes-derr-refined.toml"
SOLVER_CACHE_FILE = "navier-stokes-solver-cache.toml"
MESH_REFERENCE_FILE = "navier-stokes-mesh-reference.toml"
STREAMING_TABLE_FILE = "single-sphere-streaming.npz"
COLUMNS_FILE = "columns.toml"


def _bytes(name: str) -> bytes:
    return resources.files(__name__).joinpath(name).read_bytes()


@functools.lru_cache(maxsize=None)
def toml_document(name: str, parse_float=float) -> dict:
    """The data file ``name`` as parsed TOML (``parse_float=decimal.Decimal`` keeps the
    printed digits)."""
    return tomllib.loads(_bytes(name).decode("utf-8"), parse_float=parse_float)


#: The Navier-Stokes data (``{"series": [...]}``), re-run on finer meshes (``{"refinement":
#: [...]}``), and our solver's converged reference values (``{"point": [...]}``).
navier_stokes_document = functools.partial(toml_document, NAVIER_STOKES_FILE)
derr_refined_document = functools.partial(toml_document, DERR_REFINED_FILE)
mesh_reference_document = functools.partial(toml_document, MESH_REFERENCE_FILE)


def solver_cache_document() -> dict:
    """Our solver's cache (``{"provenance", "solve", "optimum"}``; empty while
    ``benchmarks/navier_stokes_cache.py`` has not written the file)."""
    empty = {"provenance": {}, "solve": [], "optimum": []}
    try:
        return {**empty, **toml_document(SOLVER_CACHE_FILE)}
    except FileNotFoundError:
        return empty


def column_docs() -> dict[str, dict]:
    """Every column the commands write: ``{name: {"unit", "meaning", "commands"}}``."""
    return toml_document(COLUMNS_FILE)["column"]


@functools.lru_cache(maxsize=1)
def streaming_table_arrays() -> dict[str, np.ndarray]:
    """The arrays of the single-sphere streaming table, by name (read-only)."""
    with np.load(io.BytesIO(_bytes(STREAMING_TABLE_FILE)), allow_pickle=False) as data:
        arrays = {name: np.array(data[name]) for name in data.files}
    for array in arrays.values():
        array.setflags(write=False)
    return arrays


def shipped_docs() -> dict:
    """The documents notes and messages point to, by name (``errata``, ``navier-stokes``,
    ``case-files``): the installed package's (``twosphere_cli.docs``), else the
    repository's ``docs/``."""
    try:
        directory = resources.files("twosphere_cli.docs")
        found = {entry.name[:-3]: entry for entry in directory.iterdir()
                 if entry.name.endswith(".md")}
    except (ModuleNotFoundError, TypeError):  # a source tree, or an editable install
        found = {}
    if not found:
        directory = pathlib.Path(__file__).resolve().parents[2] / "docs"
        found = {p.stem: p for p in directory.glob("*.md")}
    return dict(sorted(found.items()))
