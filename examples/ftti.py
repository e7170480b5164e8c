"""Fault-tolerant time interval (FTTI): the longest detection latency t_d for which the driver
(reaction time 1.0 s) keeps the car in its lane after a brake fault at 100 km/h (docs/model.md
§14, §15.1), per faulty wheel and mitigation strategy, over road friction. One boundary search
per point (docs/boundary.md), the same as

    evdyn sweep driver/straight_100 --fault brake --wheels FL,FR,RL,RR --mitigation mirror,yaw \\
        --mu 0.2..1.0:0.05 --find detect-s=0..0.5 --until controllable --find-tol 0.001

    python examples/ftti.py [--out ftti.png] [--mu 0.2..1.0:0.05] [--wheels FL,FR,RL,RR]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import evdyn  # noqa: E402

LATENCY_MAX_S = 0.5


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="ftti.png")
    ap.add_argument("--mu", default="0.2..1.0:0.05")
    ap.add_argument("--wheels", default="FL,FR,RL,RR")
    ap.add_argument("--strategies", default="mirror,yaw")
    a = ap.parse_args()
    b = evdyn.find_boundary(
        "driver/straight_100",
        f"detect-s=0..{LATENCY_MAX_S}",
        "controllable",
        axes={"fault": "brake", "wheels": a.wheels, "mitigation": a.strategies, "mu": a.mu},
        tol=0.001,
    )
    wheels = list(dict.fromkeys(b["wheels"]))
    strategies = list(dict.fromkeys(b["mitigation"]))
    fig, axes = plt.subplots(1, len(strategies), figsize=(5.2 * len(strategies), 4.2), squeeze=False, sharey=True, layout="constrained")
    for ax, st in zip(axes[0], strategies):
        for w in wheels:
            r = b[(b["wheels"] == w) & (b["mitigation"] == st)].sort_values("mu")
            # holds everywhere: the car stays in its lane at every latency up to 0.5 s; fails
            # everywhere: not even instant detection keeps it there (plotted at 0)
            ftti = np.where(r["status"] == "holds_everywhere", LATENCY_MAX_S, r["boundary"].astype(float))
            ftti = np.where(r["status"] == "fails_everywhere", 0.0, ftti)
            ax.plot(r["mu"], 1e3 * ftti, marker="o", label=f"brake on {w}")
        ax.set(title=f"mitigation {st}", xlabel="road friction mu [-]", ylim=(-10, 1e3 * LATENCY_MAX_S + 20))
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("FTTI: longest detection latency [ms]\n(500: holds up to 0.5 s; RL = RR, FL = FR)")
    axes[0][-1].legend(loc="lower right")
    runs = int(b["runs"].sum())
    fig.suptitle(f"Fault-tolerant time interval, driver t_r = 1.0 s, 100 km/h ({len(b)} boundaries, {runs} runs)")
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}: {len(b)} boundaries from {runs} runs")
    print(b[["wheels", "mitigation", "mu", "status", "boundary", "runs"]].to_string(index=False))


if __name__ == "__main__":
    main()
