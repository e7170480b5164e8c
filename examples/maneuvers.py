"""The standard maneuvers of docs/model.md §15 in one figure: §15.1 (straight at 100 km/h with
the driver, brake on RL: lateral position without and with mitigation, against the lane),
§15.2 (steady cornering with the driver: the faulty path and its twin on the trim's circle),
§15.3 (ISO 3888-2 with the driver: the faulty path, its body-corner tracks and its twin
between the course's cone lines), §15.5 (ISO 7401 step steer: yaw rate), §15.4 (FMVSS 126:
the yaw-rate ratios over K against the limits) and ISO 4138 (steering-wheel angle over a_y
with the regression line of the understeer gradient).

    python examples/maneuvers.py [--out maneuvers.png]
"""

import argparse

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import evdyn  # noqa: E402


def corner_tracks(sc: evdyn.Scenario, df):
    """The road-frame tracks (X, Y) of the four body corners (docs/model.md §15.0): (l_F + o_F,
    +-b/2) and (-l_R - o_R, +-b/2) in the body frame, turned by psi about the CG."""
    v = sc.get("vehicle")
    l_f, l_r = v["cg_to_front_m"], v["wheelbase_m"] - v["cg_to_front_m"]
    psi = np.radians(df["psi_deg"].to_numpy())
    c, s = np.cos(psi), np.sin(psi)
    x, y = df["X_m"].to_numpy(), df["Y_m"].to_numpy()
    for bx in (l_f + v["front_overhang_m"], -l_r - v["rear_overhang_m"]):
        for by in (0.5 * v["body_width_m"], -0.5 * v["body_width_m"]):
            yield x + bx * c - by * s, y + bx * s + by * c


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="maneuvers.png")
    a = ap.parse_args()
    fig, ax = plt.subplots(2, 3, figsize=(16, 9), layout="constrained")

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

    # §15.2: the faulty run and its twin on the trim's circle
    p = ax[0][1]
    sc = evdyn.Scenario.bundled("driver/circle")
    faulty = evdyn.simulate(sc, rate_hz=100)
    twin = evdyn.simulate(sc.set("fault", None), rate_hz=100)
    m = faulty.attrs["run"]["metrics"]
    p.plot(twin["X_m"], twin["Y_m"], "k--", label="twin (faultless)")
    p.plot(faulty["X_m"], faulty["Y_m"], label=f"brake RL at t = 0 (lat_dev_max {m['lat_dev_max_m']:.3g} m)")
    p.plot(faulty["X_m"].iloc[0], faulty["Y_m"].iloc[0], "ko", ms=4, label="t0")
    p.set(title="15.2 steady cornering 13.9 m/s, 74 deg, driver", xlabel="X [m]", ylabel="Y [m]", aspect="equal")
    p.legend(fontsize=8, loc="upper left")

    # §15.3: the faulty run and its twin on the ISO 3888-2 course, with its gates (§13.2)
    p = ax[0][2]
    sc = evdyn.Scenario.bundled("driver/iso3888_2")
    faulty = evdyn.simulate(sc, rate_hz=100)
    twin = evdyn.simulate(sc.set("fault", None), rate_hz=100)
    for i, (xc, yc) in enumerate(corner_tracks(sc, faulty)):
        p.plot(xc, yc, color="C1", lw=0.6, alpha=0.6, label="body corners (faulty)" if i == 0 else None)
    p.plot(twin["X_m"], twin["Y_m"], "k--", label="twin (faultless)")
    p.plot(faulty["X_m"], faulty["Y_m"], color="C0", label="brake RL at the lane change")
    for name, (x0, x1, yl, yr) in zip("ABC", evdyn.iso3888_gates(sc)):
        for y in (yl, yr):
            p.plot([x0, x1], [y, y], color="C3", lw=1.5, marker="^", ms=5,
                   label="cone lines (gates A, B, C)" if name == "A" and y == yl else None)
        p.annotate(name, (0.5 * (x0 + x1), yl + 0.15), ha="center", fontsize=9)
    mf = faulty.attrs["run"]["metrics"]["driver"]
    verdict = "passed" if mf["gates_passed"] else "missed"
    p.set(title=f"15.3 ISO 3888-2, 60 km/h, driver: faulty run's gates {verdict}", xlabel="X [m]", ylabel="Y [m]",
          xlim=(15, 90), ylim=(-1.5, 7.0))
    p.legend(fontsize=8, loc="upper left", ncol=2)

    # §15.5: step steer to the a_y = 4 m/s^2 angle
    p = ax[1][0]
    step = evdyn.procedure("maneuvers/step_steer")["step_steer"]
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
    swd = evdyn.procedure("maneuvers/fmvss126")["fmvss126"]
    ks = [r["K"] for r in swd["runs"]]
    p.plot(ks, [r["swd_yrr_1s_pct"] for r in swd["runs"]], "o-", label="yaw-rate ratio at t_COS + 1 s")
    p.plot(ks, [r["swd_yrr_175s_pct"] for r in swd["runs"]], "s-", label="yaw-rate ratio at t_COS + 1.75 s")
    p.axhline(35, color="C0", lw=0.8, ls="--", label="limit 35 %")
    p.axhline(20, color="C1", lw=0.8, ls="--", label="limit 20 %")
    verdict = "passes" if swd["fmvss126_pass"] else "fails (no ESC)"
    p.set(title=f"15.4 FMVSS 126, A = {swd['fmvss126_A_deg']:.4g} deg: {verdict}", xlabel="K = A_K / A [-]",
          ylabel="yaw-rate ratio [%]")
    p.legend(fontsize=8)

    # ISO 4138: steering-wheel angle over a_y on the 100 m circle, with the regression line
    p = ax[1][2]
    iso = evdyn.procedure("maneuvers/iso4138")
    o, pts = iso["iso4138"], iso["table"]
    fit = pts[(pts["ay_m_s2"] >= 1.0) & (pts["ay_m_s2"] <= 4.0)]
    slope = o["iso4138_steer_gradient_deg_m_s2"]
    intercept = fit["steer_deg"].mean() - slope * fit["ay_m_s2"].mean()
    p.plot(pts["ay_m_s2"], pts["steer_deg"], "o", ms=4, label="steady states (trims)")
    ay = np.array([1.0, 4.0])
    p.plot(ay, intercept + slope * ay, "k-", lw=1.2,
           label=f"fit 1-4 m/s^2: K_us {o['iso4138_understeer_gradient_s2_m']:.3g} s^2/m")
    p.set(title=f"ISO 4138 constant radius R = {o['radius_m']:g} m", xlabel="a_y [m/s^2]",
          ylabel="delta_H [deg]")
    p.legend(fontsize=8)
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
