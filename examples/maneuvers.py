"""The standard maneuvers of docs/model.md §15 in one figure: §15.1 (straight at 100 km/h with
the driver, brake on RL: lateral position without and with mitigation, against the lane),
§15.3 (ISO 3888-2 with the driver: the faulty path and its twin), §15.5 (ISO 7401 step steer:
yaw rate) and §15.4 (FMVSS 126: the yaw-rate ratios over K against the limits).

    python examples/maneuvers.py [--out maneuvers.png]
"""

import argparse
import json
import os
import subprocess
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import evdyn  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EVDYN = os.environ.get("EVDYN_BIN", str(ROOT / "target" / "release" / "evdyn"))


def procedure(name: str) -> dict:
    """A multi-run procedure (maneuver.kind) through the CLI's JSON output."""
    out = subprocess.run([EVDYN, "run", name, "--json"], check=True, capture_output=True, text=True, cwd=ROOT)
    return json.loads(out.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="maneuvers.png")
    a = ap.parse_args()
    fig, ax = plt.subplots(2, 2, figsize=(11, 8), layout="constrained")

    # §15.1 with the strategies of §14
    p = ax[0][0]
    w = 0.5 * (3.5 - 1.475)
    for strategy in ["none", "mirror", "yaw"]:
        sc = evdyn.Scenario.bundled("driver/straight_100")
        if strategy != "none":
            sc = sc.set("mitigation", {"strategy": strategy, "detect_s": 0.1})
        df = evdyn.simulate(sc, rate_hz=100)
        p.plot(df.index, df["Y_m"], label=f"mitigation {strategy}")
    p.axhspan(-w, w, color="0.9", label=f"lane (|d| <= {w:.4g} m)")
    p.axhline(0.0, color="k", lw=0.8, ls="--", label="twin")
    p.set(title="15.1 straight 100 km/h, brake RL, driver t_r = 1 s", xlabel="t [s]", ylabel="Y [m]")
    p.legend(fontsize=8)

    # §15.3: the faulty run and its twin on the ISO 3888-2 course
    p = ax[0][1]
    sc = evdyn.Scenario.bundled("driver/iso3888_2")
    faulty = evdyn.simulate(sc, rate_hz=100)
    twin = evdyn.simulate(sc.set("fault", None), rate_hz=100)
    p.plot(twin["X_m"], twin["Y_m"], "k--", label="twin (faultless)")
    p.plot(faulty["X_m"], faulty["Y_m"], label="brake RL at the lane change")
    p.set(title="15.3 ISO 3888-2, 60 km/h, driver", xlabel="X [m]", ylabel="Y [m]")
    p.legend(fontsize=8)

    # §15.5: step steer to the a_y = 4 m/s^2 angle
    p = ax[1][0]
    step = procedure("maneuvers/step_steer")["step_steer"]
    sc = (
        evdyn.Scenario.bundled("maneuvers/step_steer")
        .set("maneuver.kind", None)
        .set("maneuver.steer", {"kind": "step", "angle_deg": step["step_delta_s_deg"], "start_s": 0.0, "ramp_s": 0.1})
    )
    df = evdyn.simulate(sc, rate_hz=1000)
    p.plot(df.index, df["yaw_rate_deg_s"], label="yaw rate")
    p.axhline(step["step_r_ss_deg_s"], color="k", lw=0.8, ls="--", label=f"r_ss {step['step_r_ss_deg_s']:.4g} deg/s")
    p.axvline(0.05 + step["step_response_time_s"], color="C3", lw=0.8,
              label=f"response time {step['step_response_time_s']:.4g} s")
    p.set(title=f"15.5 ISO 7401 step steer, 80 km/h, delta_H {step['step_delta_s_deg']:.4g} deg",
          xlabel="t [s]", ylabel="r [deg/s]", xlim=(-0.2, 2.0))
    p.legend(fontsize=8)

    # §15.4: FMVSS 126 sine with dwell series
    p = ax[1][1]
    swd = procedure("maneuvers/fmvss126")["fmvss126"]
    ks = [r["K"] for r in swd["runs"]]
    p.plot(ks, [r["swd_yrr_1s_pct"] for r in swd["runs"]], "o-", label="yaw-rate ratio at t_COS + 1 s")
    p.plot(ks, [r["swd_yrr_175s_pct"] for r in swd["runs"]], "s-", label="yaw-rate ratio at t_COS + 1.75 s")
    p.axhline(35, color="C0", lw=0.8, ls="--", label="limit 35 %")
    p.axhline(20, color="C1", lw=0.8, ls="--", label="limit 20 %")
    verdict = "passes" if swd["fmvss126_pass"] else "fails (no ESC)"
    p.set(title=f"15.4 FMVSS 126, A = {swd['fmvss126_A_deg']:.4g} deg: {verdict}", xlabel="K = A_K / A [-]",
          ylabel="yaw-rate ratio [%]")
    p.legend(fontsize=8)
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
