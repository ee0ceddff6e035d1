"""The chunked evaluation engine: same results in the same order on every path."""

from __future__ import annotations

import numpy as np
import pytest

from twosphere_cli import chunks
from twosphere_cli.studies.sweeps import velocity_chunk
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.solvers import solve


def _columns(n=1000, seed=3):
    rng = np.random.default_rng(seed)
    xi = rng.uniform(0.2, 4, n)
    gap = rng.uniform(0.05, 4, n)
    fraction = rng.uniform(0, 1, n)
    fraction[:10] = 1.0  # touching
    return dict(xi=xi, delta=1 + xi + gap, eps=fraction * gap, R=10 ** rng.uniform(-1.5, 1.5, n),
                sigma_a=rng.uniform(0, 3, n), sigma_b=rng.uniform(0, 3, n))


def _reference(columns, method, harmonics=8):
    options = {"harmonics": harmonics} if method == "harmonics" else {}
    solution = solve(Swimmer.from_groups(**columns), "oseen-dipole", method, **options)
    return solution.V, solution.error_estimate


def indexed_chunk(*, i, scale=1.0):
    """Echoes its points (to check order), with a trailing axis."""
    return {"i": i, "pair": np.stack([i * scale, -i * scale], axis=-1)}


@pytest.mark.parametrize("method,chunk_size", [("first-harmonic", 97), ("exact", 64),
                                               ("harmonics", 50)])
def test_chunked_equals_unchunked(method, chunk_size):
    columns = _columns(400 if method != "first-harmonic" else 2000)
    V, error = _reference(columns, method)
    options = dict(model="oseen-dipole", method=method)
    if method == "harmonics":  # only the harmonics method takes the option
        options["harmonics"] = 8
    out = chunks.evaluate(velocity_chunk, columns, chunk_size=chunk_size, options=options)
    np.testing.assert_array_equal(out["V"], V)
    np.testing.assert_array_equal(out["error_estimate"], error)


def test_order_shape_and_broadcasting_are_preserved():
    i = np.arange(1003.0)
    out = chunks.evaluate(indexed_chunk, {"i": i}, options={"scale": 2.0}, chunk_size=10)
    np.testing.assert_array_equal(out["i"], i)
    assert out["pair"].shape == (1003, 2)
    np.testing.assert_array_equal(out["pair"][:, 1], -2 * i)
    # open grid: columns broadcast to (4, 5), taken in C order without materializing
    xi = np.array([0.5, 1.0, 1.5, 2.0])[:, None]
    R = np.logspace(-1, 1, 5)[None, :]
    grid = chunks.evaluate(velocity_chunk, dict(xi=xi, delta=5.0, eps=1.0, R=R),
                           chunk_size=3)
    assert grid["V"].shape == (4, 5)
    expected = solve(Swimmer.from_groups(xi=xi, delta=5.0, eps=1.0, R=R)).V
    np.testing.assert_array_equal(grid["V"], expected)


def test_progress_is_called_per_chunk_and_sums_to_the_point_count():
    calls = []
    chunks.evaluate(indexed_chunk, {"i": np.arange(1001.0)}, chunk_size=100,
                    progress=calls.append)
    assert calls == [100] * 10 + [1]


def test_jobs_2_is_identical():
    columns = _columns(600)
    options = dict(model="oseen-dipole", method="exact")
    sequential = chunks.evaluate(velocity_chunk, columns, chunk_size=128, options=options)
    calls = []
    parallel = chunks.evaluate(velocity_chunk, columns, chunk_size=128, options=options,
                               jobs=2, progress=calls.append)
    for name in sequential:
        np.testing.assert_array_equal(parallel[name], sequential[name])
    assert sorted(calls) == sorted([128] * 4 + [88])
    fh = chunks.evaluate(velocity_chunk, columns, chunk_size=77, jobs=2)
    np.testing.assert_array_equal(fh["V"], _reference(columns, "first-harmonic")[0])


def test_errors_are_reported():
    with pytest.raises(ValueError, match="broadcast"):
        chunks.evaluate(indexed_chunk, {"i": np.ones(3), "scale": np.ones(4)})
    with pytest.raises(ValueError, match="chunk_size"):
        chunks.evaluate(indexed_chunk, {"i": np.ones(3)}, chunk_size=0)
    with pytest.raises(ValueError, match="jobs"):
        chunks.evaluate(indexed_chunk, {"i": np.ones(3)}, jobs=0)
    with pytest.raises(ValueError, match="overlap"):
        chunks.evaluate(velocity_chunk, dict(xi=1.0, delta=3.0, eps=[0.5, 1.5], R=1.0),
                        jobs=2, chunk_size=1)


def test_empty_columns_give_empty_results():
    out = chunks.evaluate(velocity_chunk, dict(xi=np.ones(0), delta=4.0, eps=1.0, R=1.0))
    assert out["V"].shape == (0,)


def test_missing_dask_gives_a_clear_error(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_distributed(name, *args, **kwargs):
        if name == "distributed" or name.startswith("distributed."):
            raise ImportError("No module named 'distributed'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_distributed)
    with pytest.raises(chunks.DaskNotInstalled, match=r"twosphere\[dask\]"):
        chunks.evaluate(indexed_chunk, {"i": np.ones(3)}, scheduler="local")


def test_dask_local_cluster_is_identical():
    distributed = pytest.importorskip("distributed")
    columns = _columns(500)
    options = dict(model="oseen-dipole", method="exact")
    sequential = chunks.evaluate(velocity_chunk, columns, chunk_size=64, options=options)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        calls = []
        on_dask = chunks.evaluate(velocity_chunk, columns, chunk_size=64,
                                  options=options, scheduler=client, progress=calls.append)
        by_address = chunks.evaluate(indexed_chunk, {"i": np.arange(50.0)}, chunk_size=7,
                                     scheduler=cluster.scheduler_address)
    for name in sequential:
        np.testing.assert_array_equal(on_dask[name], sequential[name])
    assert sum(calls) == 500 and len(calls) == 8
    np.testing.assert_array_equal(by_address["i"], np.arange(50.0))
