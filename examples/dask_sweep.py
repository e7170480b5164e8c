"""A sweep on a Dask cluster: here a LocalCluster of worker processes; point ``--scheduler``
at a real cluster's scheduler to spread a study over machines.

    python examples/dask_sweep.py [--workers 2] [--shards 4] [--scheduler tcp://host:8786] [--out dask_sweep.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import evdyn  # noqa: E402
import evdyn.dask  # noqa: E402


def main() -> None:
    from distributed import Client, LocalCluster

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--shards", type=int, default=4)
    ap.add_argument("--scheduler", default=None)
    ap.add_argument("--mu", default="0.5..1.0:0.05")
    ap.add_argument("--speed", default="8..16:2")
    ap.add_argument("--out", default="dask_sweep.png")
    a = ap.parse_args()
    axes = {"fault": "brake", "wheels": "RL,RR", "mu": a.mu, "speed": a.speed}
    if a.scheduler:
        client = Client(a.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        df = evdyn.dask.sweep(client, "paper/cornering", axes, shards=a.shards)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    print(f"{len(df)} rows from shards run on {sorted(set(df.attrs['workers'].values()))}")
    fig, ax = plt.subplots(figsize=(6, 4))
    for w, color in (("RL", "tab:red"), ("RR", "tab:blue")):
        for v, g in df[(df["fault"] == "brake") & (df["wheels"] == w)].groupby("speed_m_s"):
            ax.plot(g["mu"], g["dyaw_rate_1s_deg_s"], color=color, alpha=0.3 + 0.7 * v / df["speed_m_s"].max(), label=f"{w} {v:g} m/s")
    ax.set(xlabel="road friction mu [-]", ylabel="yaw-rate deviation at fault + 1 s [deg/s]", title="Brake fault, Dask sweep")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
