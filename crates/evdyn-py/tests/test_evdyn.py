"""The Python wheel against the CLI and its own contract."""

import json
import os
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import evdyn

ROOT = Path(__file__).resolve().parents[3]
EVDYN = os.environ.get("EVDYN_BIN", str(ROOT / "target" / "release" / "evdyn"))


def cli_json(*args):
    out = subprocess.run([EVDYN, "run", *args, "--json"], check=True, capture_output=True, text=True, cwd=ROOT)
    return json.loads(out.stdout)


def test_run_equals_the_cli_for_the_paper_cases():
    for name in ["paper/cornering", "paper/brake_rl", "paper/ripple_rr"]:
        py = evdyn.run(name)
        cli = cli_json(f"scenarios/{name}.yaml")
        assert py["metrics"] == cli["metrics"], name
        assert py["extras"] == cli["extras"], name


def test_metric_names_are_the_contract():
    names = evdyn.metric_names()
    assert names[0] == "yaw_rate_1s_deg_s" and "lat_dev_1s_m" in names and len(names) == 21
    assert set(evdyn.run("paper/brake_rr")["metrics"]) == set(names)


def test_simulate_dataframe_and_numpy():
    df = evdyn.simulate(evdyn.Scenario.bundled("paper/brake_rl"), rate_hz=100)
    assert df.index.name == "t_s" and len(df) == 401
    assert {"yaw_rate_deg_s", "ay_m_s2", "beta_deg", "X_m", "v_m_s", "alpha_RL_deg", "Fz_RL_N", "omega_RL_rad_s", "Tm_RL_Nm"} <= set(df.columns)
    assert df["Tm_RL_Nm"].loc[1.0] == pytest.approx(-255.0 / 7.0)
    assert df.attrs["run"]["metrics"]["dyaw_rate_1s_deg_s"] > 1.0
    d = evdyn.simulate("paper/cornering", rate_hz=10, as_numpy=True)
    assert isinstance(d["yaw_rate_deg_s"], np.ndarray) and d["yaw_rate_deg_s"].dtype == np.float64
    assert d["yaw_rate_deg_s"][10] == pytest.approx(21.333397, rel=1e-6)


def test_scenario_fields_read_change_and_validate():
    sc = evdyn.Scenario.bundled("paper/cornering")
    assert sc.get("maneuver.speed_m_s") == 13.9
    sc.set("road.mu", 0.8)
    assert sc["road"]["mu"] == 0.8
    with pytest.raises(evdyn.ScenarioError) as e:
        sc.set("vehicle.mass_kg", -5.0)
    assert e.value.field == "vehicle.mass_kg" and "vehicle.mass_kg" in str(e.value)
    assert isinstance(e.value, ValueError) and isinstance(e.value, evdyn.EvdynError)
    assert sc.get("vehicle.mass_kg") == 1450.0  # unchanged after the failed set
    with pytest.raises(evdyn.ScenarioError, match="unknown wheel"):
        evdyn.Scenario.from_dict({"fault": {"kind": "brake", "wheels": ["XX"]}})


def test_bad_file_names_file_line_and_field(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("name: bad\nvehicle:\n  mass_kg: -1\n")
    with pytest.raises(evdyn.ScenarioError) as e:
        evdyn.Scenario.from_yaml(p)
    assert f"{p}:3:3: vehicle.mass_kg" in str(e.value)


def test_failed_run_raises_simulation_error():
    sc = evdyn.Scenario.from_dict({
        "maneuver": {"speed_m_s": 30.0, "steer": {"kind": "constant", "angle_deg": 200.0}},
        "road": {"mu": 0.1},
        "initial": {"method": "preroll", "duration_s": 20.0},
    })
    with pytest.raises(evdyn.SimulationError, match="no steady state"):
        evdyn.run(sc)


def test_the_gil_is_released_while_rust_runs():
    ticks = []
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ticks.append(1)

    t = threading.Thread(target=spin)
    t.start()
    try:
        for _ in range(5):
            evdyn.run("lane_change")
    finally:
        stop.set()
        t.join()
    assert len(ticks) > 100
