"""Sweep heatmap: lateral deviation 1 s after the fault over road friction x brake torque,
one panel per faulty wheel.

    python examples/sweep_heatmap.py [--out sweep_heatmap.png] [--mu 0.3..1.0:0.1] [--torque 50..300:50]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import evdyn  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="sweep_heatmap.png")
    ap.add_argument("--mu", default="0.6..1.0:0.05")
    ap.add_argument("--torque", default="50..300:25")
    ap.add_argument("--wheels", default="RL,RR,FL,FR")
    a = ap.parse_args()
    df = evdyn.sweep("paper/cornering", {"fault": "brake", "wheels": a.wheels, "mu": a.mu, "torque": a.torque})
    faulty = df[df["fault"] == "brake"]
    wheels = list(dict.fromkeys(faulty["wheels"]))
    lim = np.nanmax(np.abs(faulty["lat_dev_1s_m"])) or 1.0
    fig, axes = plt.subplots(1, len(wheels), figsize=(4.2 * len(wheels) + 1.5, 4.2), squeeze=False, layout="constrained")
    for ax, w in zip(axes[0], wheels):
        t = faulty[faulty["wheels"] == w].pivot(index="torque_nm", columns="mu", values="lat_dev_1s_m")
        im = ax.pcolormesh(t.columns, t.index, t.values, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="nearest")
        ax.set(title=f"brake on {w}", xlabel="road friction mu [-]")
    axes[0][0].set_ylabel("brake torque at the wheel [N m]")
    fig.colorbar(im, ax=axes[0].tolist(), label="lat_dev_1s_m [m] (left of the faultless path > 0)")
    failed = int((df["status"] == "failed").sum())
    fig.suptitle(f"Lateral deviation 1 s after a brake fault ({len(faulty)} runs, {failed} failed)")
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out} from {len(df)} rows")


if __name__ == "__main__":
    main()
