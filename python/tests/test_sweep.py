"""Sweeps: equal to `qov sweep`'s CSV, shards and chunks that add up to the whole, and a Dask cluster."""

import numpy as np
import pandas as pd
import pytest

import qov
from conftest import read_csv_exact, require

MODEL = "quarter-7dof"
VARY = {"ksp": (15e3, 30e3, 3), "csky": (1e3, 3e3, 2)}
SETTINGS = dict(metrics=["zsp.rms", "zsp.peak", "suspension_deflection.peak"], controller="skyhook", duration=1.0, dt=1e-3)


def test_sweep_equals_qov_sweep_csv(cli, tmp_path):
    df = qov.sweep(qov.Model.builtin(MODEL), VARY, **SETTINGS)
    out = tmp_path / "sweep.csv"
    cli("sweep", MODEL, "--vary", "ksp=15000:30000:3", "--vary", "csky=1000:3000:2", "--controller", "skyhook",
        "--metric", ",".join(SETTINGS["metrics"]), "--duration", "1", "--dt", "0.001", "--out", out)
    ref = read_csv_exact(out, "run")
    assert list(df.columns) == list(ref.columns)
    np.testing.assert_array_equal(df.index.to_numpy(), ref.index.to_numpy())
    np.testing.assert_array_equal(df.to_numpy(), ref.to_numpy())
    # The header comments are the CLI's too.
    header = "".join(line for line in out.read_text().splitlines(keepends=True) if line.startswith("#"))
    assert df.attrs["header"].startswith(header.split("\n", 1)[0])
    assert df.attrs["varied"] == ["ksp", "csky"]
    assert df["ksp"].tolist() == [15e3, 15e3, 22.5e3, 22.5e3, 30e3, 30e3]


def test_shards_concatenated_are_the_whole_sweep_and_match_the_cli_shards(cli, tmp_path):
    model = qov.Model.builtin(MODEL)
    whole = qov.sweep(model, VARY, **SETTINGS)
    parts = [qov.sweep(model, VARY, shard=(k, 4), **SETTINGS) for k in range(1, 5)]
    assert [len(p) for p in parts] == [len(qov.shard_runs(6, (k, 4))) for k in range(1, 5)] == [1, 2, 1, 2]
    pd.testing.assert_frame_equal(pd.concat(parts), whole, check_exact=True)
    out = tmp_path / "s3.csv"
    cli("sweep", MODEL, "--vary", "ksp=15000:30000:3", "--vary", "csky=1000:3000:2", "--controller", "skyhook",
        "--metric", ",".join(SETTINGS["metrics"]), "--duration", "1", "--dt", "0.001", "--shard", "3/4", "--out", out)
    np.testing.assert_array_equal(parts[2].to_numpy(), read_csv_exact(out, "run").to_numpy())


def test_sweep_chunks_stream_the_whole_sweep():
    model = qov.Model.builtin(MODEL)
    whole = qov.sweep(model, VARY, **SETTINGS)
    chunks = list(qov.sweep_chunks(model, VARY, chunk_size=4, **SETTINGS))
    assert [len(c) for c in chunks] == [4, 2]
    pd.testing.assert_frame_equal(pd.concat(chunks), whole, check_exact=True)


def test_sweep_refuses_a_bad_range_and_an_unknown_metric():
    model = qov.Model.builtin(MODEL)
    with pytest.raises(qov.Error, match="nope"):
        qov.sweep(model, {"nope": (1, 2, 3)}, duration=0.6, dt=1e-3)
    with pytest.raises(qov.Error, match="zsp.rsm"):
        qov.sweep(model, VARY, metrics=["zsp.rsm"], duration=0.6, dt=1e-3)
    with pytest.raises(qov.Error):
        qov.sweep(model, VARY, shard=(5, 4), duration=0.6, dt=1e-3)


def test_dask_local_cluster_sweep_equals_the_one_process_sweep():
    distributed = require("distributed")
    import qov.dask

    model = qov.Model.builtin(MODEL)
    vary = {"ksp": (15e3, 30e3, 40), "csky": (0.0, 5e3, 50)}  # 2 000 runs
    settings = dict(metrics=["zsp.rms", "zsp.peak"], road="bump:start=0.05", controller="skyhook", duration=0.3, dt=2e-3)
    whole = qov.sweep(model, vary, **settings)
    assert len(whole) == 2000 and (whole["zsp.rms"] > 0).all()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            gathered = qov.dask.sweep(client, model, vary, shards=4, **settings)
    pd.testing.assert_frame_equal(gathered, whole, check_exact=True)
    assert gathered.attrs == whole.attrs
