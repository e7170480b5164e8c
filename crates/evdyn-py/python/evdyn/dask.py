"""Sweeps beyond one machine on a ``dask.distributed`` cluster.

The study is split into ``shards`` disjoint slices (the CLI's ``--shard i/n``); each slice
runs as one task on a worker (in Rust, all the worker's cores, GIL released), and the
summaries are gathered in shard order, which is plan order: the result equals the local
``evdyn.sweep`` row for row.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Optional

import evdyn


def _run_shard(scenario: Dict[str, Any], axes: Dict[str, Any], index: int, count: int, options: Dict[str, Any]):
    from distributed import get_worker

    df = evdyn.sweep(evdyn.Scenario.from_dict(scenario), axes, shard=(index, count), **options)
    try:
        where = get_worker().address
    except ValueError:
        where = f"pid-{os.getpid()}"
    return index, where, df


def sweep(client, scenario, axes: Optional[Dict[str, Any]] = None, *, shards: Optional[int] = None, **options):
    """Runs ``evdyn.sweep(scenario, axes, **options)`` as ``shards`` tasks on ``client``'s
    cluster and returns one summary DataFrame equal to the local sweep's.

    ``shards`` defaults to twice the number of workers. ``df.attrs["workers"]`` maps each
    shard to the worker address that ran it. Options are those of :func:`evdyn.sweep` except
    ``out_dir`` and ``shard`` (each shard writes to a temporary directory on its worker).
    """
    import pandas as pd

    if "out_dir" in options or "shard" in options:
        raise evdyn.ScenarioError("evdyn.dask.sweep shards the study itself; do not pass out_dir or shard", "options")
    sc = evdyn._as_scenario(scenario)
    n = shards or max(1, 2 * len(client.scheduler_info().get("workers", {})))
    futures = [
        client.submit(_run_shard, sc.to_dict(), dict(axes or {}), i, n, options, pure=False, key=f"evdyn-shard-{i}-of-{n}-{id(sc)}")
        for i in range(n)
    ]
    parts = sorted(client.gather(futures), key=lambda p: p[0])
    frames = [p[2] for p in parts if len(p[2])]
    df = pd.concat(frames, ignore_index=True) if frames else parts[0][2]
    df.attrs["workers"] = {p[0]: p[1] for p in parts}
    return df
