"""Side-by-side timing of evdyn against the CommonRoad vehicle models (PyPI
`commonroad-vehicle-models`), multi-body model, on a 4 s constant-steer maneuver at
13.9 m/s, integrated as that package's own examples and tests do (scipy `odeint` over a
time grid). Run on demand, not in the test suite:

    .venv/bin/pip install commonroad-vehicle-models scipy
    .venv/bin/python benches/peer/commonroad_compare.py

Both sides are timed in this one run, best of several repeats, interleaved, so the machine's
drift hits them alike. evdyn is timed through its Python API (the scenario's trim, a 4 s RK4
run at 1 ms, metrics and a 100 Hz time series as a DataFrame), i.e. what a Python user pays,
and per row of a summary-only sweep through the CLI (issue 8's 402-row brake-RL torque sweep,
`--jobs 1`, the sweep's own wall time) with the default integrator (`auto`: RK45 at rtol 1e-9,
atol 1e-10 with an RK4 fallback) and with the scenario's RK4 at 1 ms (`--integrator scenario`). The CLI is `target/release/evdyn` unless EVDYN_BIN says:

    cargo build --release -p evdyn-cli && .venv/bin/python benches/peer/commonroad_compare.py [--sweep-only]
"""

import os
import re
import subprocess
import tempfile
import time

import numpy as np


def best_of(n, fn):
    best = float("inf")
    out = None
    for _ in range(n):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def commonroad_mb(t_final=4.0, v0=13.9, delta0=np.deg2rad(3.9), dt_out=0.01):
    from scipy.integrate import odeint
    from vehiclemodels.init_mb import init_mb
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
    from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb

    p = parameters_vehicle2()
    x0 = init_mb([0.0, 0.0, delta0, v0, 0.0, 0.0, 0.0], p)
    t = np.arange(0.0, t_final + dt_out / 2, dt_out)
    u = [0.0, 0.0]  # steering velocity, acceleration: constant steer, no throttle

    def f(x, _t, u, p):
        return vehicle_dynamics_mb(x, u, p)

    def go():
        return odeint(f, x0, t, args=(u, p))

    return go, len(x0)


SWEEP = ["sweep", "--fault", "brake", "--wheels", "RL", "--torque", "50..300:0.625", "--record", "summary", "--jobs", "1"]


def sweep_row_s(integrator):
    """Wall time per row of the issue-8 torque sweep (best of 3), from the sweep's own line."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    exe = os.environ.get("EVDYN_BIN", os.path.join(root, "target", "release", "evdyn"))
    best = float("inf")
    for _ in range(3):
        with tempfile.TemporaryDirectory() as d:
            args = [exe] + SWEEP + ["--out", os.path.join(d, "x")]
            if integrator:
                args += ["--integrator", integrator]
            p = subprocess.run(args, capture_output=True, text=True, check=True)
            m = re.search(r"^(\d+) rows .* in ([0-9.]+) s", p.stdout + p.stderr, re.M)
            best = min(best, float(m.group(2)) / int(m.group(1)))
    return best


def sweep_rows():
    cr, _ = commonroad_mb()
    for i in range(3):
        t_cr, _ = best_of(3, cr)
        t_auto = sweep_row_s(None)
        t_rk4 = sweep_row_s("scenario")
        print(f"round {i + 1}: CommonRoad MB {t_cr * 1e3:6.1f} ms per run | sweep row, default (auto) "
              f"{t_auto * 1e3:.3f} ms ({t_cr / t_auto:.0f}x) | --integrator scenario (RK4) {t_rk4 * 1e3:.3f} ms "
              f"({t_cr / t_rk4:.0f}x)")


def main():
    import evdyn

    cr, n_states = commonroad_mb()
    t_cr, x = best_of(3, cr)
    sc = evdyn.Scenario.bundled("paper/cornering")  # 74 deg steering wheel = 3.9 deg road wheel, 13.9 m/s, 4 s
    t_sim, df = best_of(20, lambda: evdyn.simulate(sc, rate_hz=100))
    t_run, _ = best_of(20, lambda: evdyn.run(sc))
    print(f"CommonRoad MB ({n_states} states, odeint, 100 Hz output): {t_cr * 1e3:8.1f} ms per 4 s run "
          f"(final yaw rate {np.rad2deg(x[-1][5]):.2f} deg/s)")
    print(f"evdyn simulate (trim + RK4 1 ms + metrics + DataFrame):  {t_sim * 1e3:8.2f} ms "
          f"(yaw rate {df['yaw_rate_deg_s'].iloc[-1]:.2f} deg/s)")
    print(f"evdyn run (trim + RK4 1 ms + metrics):                  {t_run * 1e3:8.2f} ms")
    print(f"speed ratio CommonRoad / evdyn: {t_cr / t_sim:.0f}x (simulate), {t_cr / t_run:.0f}x (run)")


if __name__ == "__main__":
    import sys

    if "--sweep-only" not in sys.argv:
        main()
    sweep_rows()
