"""Sweeps over a Dask cluster (``dask.distributed``): each task one shard of the study, gathered into
one DataFrame equal to the one-process :func:`qov.sweep`.

    from dask.distributed import Client, LocalCluster
    import qov, qov.dask

    with Client(LocalCluster(n_workers=2)) as client:
        df = qov.dask.sweep(client, qov.Model.builtin("quarter-7dof"),
                            vary={"ksp": (15e3, 30e3, 40), "csky": (0, 5e3, 50)},
                            controller="skyhook", shards=8)
"""

from __future__ import annotations

from typing import Mapping, Optional, Sequence, Union

import qov


def _run_shard(model: "qov.Model", vary, shard, kwargs):
    return qov.sweep(model, vary, shard=shard, **kwargs)


def sweep(
    client,
    model: "qov.Model",
    vary: Union[Mapping[str, object], Sequence[str]],
    shards: Optional[int] = None,
    **kwargs,
):
    """Runs :func:`qov.sweep` ``(model, vary, **kwargs)`` as ``shards`` tasks on the cluster of
    ``client`` (a ``dask.distributed.Client``), task k running ``shard=(k, shards)``, and returns their
    rows concatenated in run order: the same DataFrame as the one-process sweep. ``shards`` defaults to
    twice the number of workers. The model travels to the workers pickled (its text and parameter
    values); each worker needs the ``qov`` package installed."""
    import pandas as pd

    if "shard" in kwargs:
        raise TypeError("qov.dask.sweep makes the shards itself: give shards=N, not shard=")
    if shards is None:
        shards = max(1, 2 * len(client.scheduler_info().get("workers", {})))
    futures = [
        client.submit(_run_shard, model, vary, (k, shards), dict(kwargs), pure=False)
        for k in range(1, shards + 1)
    ]
    parts = client.gather(futures)
    attrs = dict(parts[0].attrs)
    df = pd.concat(parts)
    df.attrs = attrs
    return df
