"""The typed sweep pipeline from Python: parameter and zipped axes, frames built from the
rows (equal to the CLI's files, CSV or Parquet), infeasible rows, typed failures."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import evdyn

ROOT = Path(__file__).resolve().parents[3]
EVDYN = os.environ.get("EVDYN_BIN", str(ROOT / "target" / "release" / "evdyn"))


def cli(out, *args):
    subprocess.run([EVDYN, "sweep", *args, "--out", str(out)], check=True, capture_output=True, cwd=ROOT)


def test_parameter_and_zipped_axes_equal_the_cli(tmp_path):
    axes = {"fault": "brake", "wheels": "RL,RR", "mu": [0.5, 0.8], "speed": [11, 13.9], "vehicle.mass_kg": "1100,1300"}
    py = evdyn.sweep("paper/cornering", axes, zip=[["mu", "speed"]])
    cli(tmp_path / "c", "--fault", "brake", "--wheels", "RL,RR", "--mu", "0.5,0.8", "--speed", "11,13.9",
        "--vary", "vehicle.mass_kg=1100,1300", "--zip", "mu,speed", "--record", "summary")
    pd.testing.assert_frame_equal(py, evdyn.read_sweep(tmp_path / "c"), check_exact=True)
    assert len(py) == 2 * 2 * 3 and "vehicle.mass_kg" in py.columns
    assert sorted(set(zip(py["mu"], py["speed_m_s"]))) == [(0.5, 11.0), (0.8, 13.9)]
    with pytest.raises(evdyn.ScenarioError, match="vehicle.mass_kg"):
        evdyn.sweep("paper/cornering", {"vehicle.mass_kg": [-1.0]})
    names = [a["name"] for a in evdyn.axes()]
    assert names[:3] == ["fault", "wheels", "torque"] and "mu" in names
    assert "vehicle.mass_kg" in evdyn.sweep.__doc__ and "steer-deg" in evdyn.sweep.__doc__


def test_infeasible_points_are_rows_not_errors():
    df = evdyn.sweep("paper/cornering", {"fault": "brake", "wheels": "RL", "mu": [0.9, 1.0], "speed": 24})
    assert set(df["status"]) == {"infeasible"}
    assert df["error"].str.startswith("no steady state").all()
    assert df["yaw_rate_1s_deg_s"].isna().all()
    assert df.attrs["report"]["infeasible"] == len(df) and df.attrs["report"]["failed"] == 0


def test_parquet_summary_reads_like_the_csv(tmp_path):
    cli(tmp_path / "b", "--fault", "brake,open", "--wheels", "RL", "--mu", "0.2,0.6,1.0", "--speed", "13.9,24",
        "--record", "summary", "--summary", "both")
    csv = evdyn._read_summary(str(tmp_path / "b" / "summary.csv"))
    pq = evdyn.read_sweep(tmp_path / "b")
    assert pq.attrs["summary_file"].endswith("summary.parquet")
    pd.testing.assert_frame_equal(pq, csv, check_exact=True)
    raw = pd.read_parquet(tmp_path / "b" / "summary.parquet")
    assert raw["mu"].dtype == np.float64 and pd.api.types.is_string_dtype(raw["run_id"])
    assert raw["yaw_rate_1s_deg_s"].isna().sum() == (raw["status"] != "ok").sum()
    import pyarrow.parquet as papq

    schema = papq.read_schema(tmp_path / "b" / "summary.parquet")
    assert str(schema.field("unstable").type) == "bool" and schema.field("unstable").nullable
    assert str(schema.field("torque_nm").type) == "double"
    cli(tmp_path / "p", "--fault", "brake", "--wheels", "RL", "--mu", "0.6,1.0", "--record", "summary", "--summary", "parquet")
    assert not (tmp_path / "p" / "summary.csv").exists()
    only = evdyn.read_sweep(tmp_path / "p")
    assert len(only) == 4 and list(only.columns[:3]) == ["run_id", "status", "error"]
    import dask.dataframe as dd

    assert len(dd.read_parquet(str(tmp_path / "p" / "summary.parquet")).compute()) == 4


def test_simulation_error_carries_time_and_state():
    # tolerances no step can meet: a step-size underflow at the first step, as data
    sc = (evdyn.Scenario.bundled("paper/brake_rl").set("integrator.method", "rk45")
          .set("integrator.rtol", 1e-17).set("integrator.atol", 1e-300))
    with pytest.raises(evdyn.SimulationError, match="too small") as e:
        evdyn.run(sc)
    assert e.value.t_s == -1.0 and e.value.state is None
    with pytest.raises(evdyn.SimulationError, match="no steady state") as e:
        evdyn.run(evdyn.Scenario.bundled("paper/cornering").set("road.mu", 0.1).set("maneuver.speed_m_s", 30.0))
    assert e.value.t_s is None


def test_mitigation_axes_equal_the_cli(tmp_path):
    """docs/model.md §14: the strategy and latency axes, the counterpart and the reduction."""
    axes = {"fault": "brake", "wheels": "RL", "mitigation": ["none", "mirror", "yaw"], "detect-s": [0.05, 0.2]}
    py = evdyn.sweep("driver/straight_100", axes)
    cli(tmp_path / "m", "driver/straight_100", "--fault", "brake", "--wheels", "RL", "--mitigation",
        "none,mirror,yaw", "--detect-s", "0.05,0.2", "--record", "summary")
    pd.testing.assert_frame_equal(py, evdyn.read_sweep(tmp_path / "m"), check_exact=True)
    faulty = py[py["fault"] == "brake"]
    assert list(faulty["mitigation"]) == ["none", "mirror", "mirror", "yaw", "yaw"]
    none = faulty[faulty["mitigation"] == "none"].iloc[0]
    acting = faulty[faulty["mitigation"] != "none"]
    assert np.isnan(none["detect_s"]) and np.isnan(none["lat_dev_reduction_pct"])
    assert (acting["unmitigated_lat_dev_max_m"] == none["lat_dev_max_m"]).all()
    expect = 100 * (1 - acting["lat_dev_max_m"].abs() / abs(none["lat_dev_max_m"]))
    np.testing.assert_allclose(acting["lat_dev_reduction_pct"], expect, rtol=1e-12)
    assert (acting["lat_dev_reduction_pct"] > 40).all()


def test_path_axis_equals_the_cli(tmp_path):
    """The driver's path as an axis (``--path``, a choice parameter over ``driver.path``): the
    names in a text column, rows equal to the CLI's."""
    axes = {"fault": "brake", "wheels": "RL", "path": ["straight", "iso3888_2"]}
    py = evdyn.sweep("driver/straight_100", axes)
    cli(tmp_path / "p", "driver/straight_100", "--fault", "brake", "--wheels", "RL", "--path",
        "straight,iso3888_2", "--record", "summary")
    pd.testing.assert_frame_equal(py, evdyn.read_sweep(tmp_path / "p"), check_exact=True)
    assert list(py["driver.path"]) == ["straight", "straight", "iso3888_2", "iso3888_2"]
    assert py["driver.path"].dtype == object
    assert set(py["controllable"]) <= {True, False, None}
    with pytest.raises(evdyn.ScenarioError, match="not one of straight, circle"):
        evdyn.sweep("driver/straight_100", {"fault": "brake", "wheels": "RL", "path": "oval"})
