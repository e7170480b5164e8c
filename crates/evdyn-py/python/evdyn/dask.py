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
    import tempfile

    from distributed import get_worker

    population = None
    with tempfile.TemporaryDirectory(prefix="evdyn-shard-") as tmp:
        out = os.path.join(tmp, "out")
        df = evdyn.sweep(evdyn.Scenario.from_dict(scenario), axes, shard=(index, count), out_dir=out, **options)
        df.attrs.pop("out_dir", None)
        if options.get("population") is not None:
            # the shard's population.csv as written (its counts are added on the client)
            df.attrs.pop("population", None)
            with open(os.path.join(out, "population.csv"), encoding="utf-8") as f:
                population = f.read()
    try:
        where = get_worker().address
    except ValueError:
        where = f"pid-{os.getpid()}"
    return index, where, df, population


def sweep(client, scenario, axes: Optional[Dict[str, Any]] = None, *, shards: Optional[int] = None, **options):
    """Runs ``evdyn.sweep(scenario, axes, **options)`` as ``shards`` tasks on ``client``'s
    cluster and returns one summary DataFrame equal to the local sweep's.

    ``shards`` defaults to twice the number of workers. ``df.attrs["workers"]`` maps each
    shard to the worker address that ran it. Options are those of :func:`evdyn.sweep` except
    ``out_dir`` and ``shard`` (each shard writes to a temporary directory on its worker). With
    ``population=N`` the per-case table is in ``df.attrs["population"]``, equal to the local
    sweep's (each case's counts added over the shards, its interval and class recomputed).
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
    df.attrs = {}
    df.attrs["workers"] = {p[0]: p[1] for p in parts}
    if options.get("population") is not None:
        df.attrs["population"] = _merge_population([p[3] for p in parts])
    return df


def _merge_population(texts):
    """The shards' population.csv texts joined as `evdyn merge` joins them (a fault case's
    counts added over the shards), read as :func:`evdyn.read_population`."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="evdyn-population-") as tmp:
        paths = []
        for i, text in enumerate(texts):
            path = os.path.join(tmp, f"shard{i}.csv")
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
            paths.append(path)
        out = os.path.join(tmp, "population.csv")
        evdyn._evdyn.merge_population(paths, out)
        pop = evdyn.read_population(out)
        pop.attrs.pop("population_file", None)
        return pop
