"""The paper's comparison: yaw rate, lateral acceleration and path over time for the
faultless cornering and a brake fault on RL and on RR, in one figure.

    python examples/paper_comparison.py [--out paper_comparison.png] [--rate 100]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import evdyn  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="paper_comparison.png")
    ap.add_argument("--rate", type=float, default=100.0, help="samples per second (divides 1000)")
    a = ap.parse_args()
    cases = [("faultless", "paper/cornering", "k"), ("brake RL", "paper/brake_rl", "tab:red"), ("brake RR", "paper/brake_rr", "tab:blue")]
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    for label, name, color in cases:
        df = evdyn.simulate(name, rate_hz=a.rate)
        ax[0].plot(df.index, df["yaw_rate_deg_s"], color=color, label=label)
        ax[1].plot(df.index, df["ay_m_s2"], color=color, label=label)
        ax[2].plot(df["X_m"], df["Y_m"], color=color, label=label)
    ax[0].set(xlabel="t [s]", ylabel="yaw rate [deg/s]", title="Yaw rate")
    ax[1].set(xlabel="t [s]", ylabel="a_y [m/s^2]", title="Lateral acceleration")
    ax[2].set(xlabel="X [m]", ylabel="Y [m]", title="CG path", aspect="equal")
    for x in ax[:2]:
        x.axvline(0.0, color="0.6", lw=0.8, ls="--")
    for x in ax:
        x.grid(alpha=0.3)
        x.legend()
    fig.suptitle("Brake fault (255 N m at the wheel) at t = 0 s during steady cornering, 13.9 m/s, 74 deg")
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
