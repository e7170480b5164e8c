"""evdyn.sweep, read_sweep, read_run and evdyn.dask.sweep against the CLI."""

import _thread
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

import evdyn

ROOT = Path(__file__).resolve().parents[3]
EVDYN = os.environ.get("EVDYN_BIN", str(ROOT / "target" / "release" / "evdyn"))
AXES = {"fault": "brake,ripple", "wheels": ["RL", "RR", "RL+RR"], "mu": [0.6, 1.0], "speed": "10,13.9"}
CLI_AXES = ["--fault", "brake,ripple", "--wheels", "RL,RR,RL+RR", "--mu", "0.6,1.0", "--speed", "10,13.9"]


def cli_sweep(out, *extra):
    subprocess.run([EVDYN, "sweep", *CLI_AXES, "--out", str(out), *extra], check=True, capture_output=True, cwd=ROOT)


def test_sweep_equals_the_cli_summary(tmp_path):
    cli_sweep(tmp_path / "cli", "--record", "summary")
    cli = evdyn.read_sweep(tmp_path / "cli")
    py = evdyn.sweep("paper/cornering", AXES)
    pd.testing.assert_frame_equal(py, cli, check_exact=True)
    assert cli.attrs["manifest"]["sweep"]["axes"]["mu"] == "0.6,1.0"
    assert list(py.columns[:10]) == ["run_id", "status", "error", "fault", "wheels", "torque_nm", "mu", "speed_m_s", "steer_deg", "fault_time_s"]
    assert set(evdyn.metric_names()) <= set(py.columns)
    assert (py["fault"] == "none").sum() == 4 and len(py) == 28


def test_sweep_is_deterministic_across_jobs():
    a = evdyn.sweep("paper/cornering", AXES, jobs=1)
    b = evdyn.sweep("paper/cornering", AXES, jobs=2)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_integrator_auto_equals_the_cli_and_unknown_choices_are_refused(tmp_path):
    cli_sweep(tmp_path / "cli", "--record", "summary", "--integrator", "auto")
    cli = evdyn.read_sweep(tmp_path / "cli")
    auto = evdyn.sweep("paper/cornering", AXES, integrator="auto")
    pd.testing.assert_frame_equal(auto, cli, check_exact=True)
    pd.testing.assert_frame_equal(auto, evdyn.sweep("paper/cornering", AXES), check_exact=True)
    rk4 = evdyn.sweep("paper/cornering", AXES, integrator="scenario")
    # against RK4's dt -> 0 limit (RK4 at 1 ms is itself 1.5e-6 off on an a_y peak here)
    fine = evdyn.Scenario.bundled("paper/cornering")
    fine.set("integrator.dt", 0.00025)
    fine = evdyn.sweep(fine, AXES, integrator="scenario")
    for col in ["yaw_rate_1s_deg_s", "ay_peak_m_s2", "lat_dev_max_m"]:
        diff = (auto[col] - fine[col]).abs() / fine[col].abs().clip(lower=1.0)
        assert diff.max() <= 1e-6, col
    assert (auto["yaw_rate_1s_deg_s"] != rk4["yaw_rate_1s_deg_s"]).any()
    with pytest.raises(evdyn.ScenarioError, match="auto, scenario") as e:
        evdyn.sweep("paper/cornering", {"mu": "0.5,1.0"}, integrator="euler")
    assert e.value.field == "integrator"


def test_bad_axes_raise_scenario_error_naming_the_axis():
    with pytest.raises(evdyn.ScenarioError, match="unknown wheel") as e:
        evdyn.sweep("paper/cornering", {"fault": "brake", "wheels": "RL,XX"})
    assert e.value.field == "axes.wheels"
    with pytest.raises(evdyn.ScenarioError, match=r"\(0, 1.5\]"):
        evdyn.sweep("paper/cornering", {"fault": "brake", "wheels": "RL", "mu": "0..1"})
    with pytest.raises(evdyn.ScenarioError, match="unknown axis"):
        evdyn.sweep("paper/cornering", {"colour": "red"})
    with pytest.raises(ValueError):
        evdyn.sweep("paper/cornering", {"fault": "brake", "wheels": "RL"}, record="everything")


def test_read_run_round_trips_mcap_and_csv(tmp_path):
    cli_sweep(tmp_path / "m", "--rate", "100")
    cli_sweep(tmp_path / "c", "--format", "csv", "--rate", "100")
    summary = evdyn.read_sweep(tmp_path / "m")
    rid = summary.loc[(summary["wheels"] == "RL") & (summary["fault"] == "brake"), "run_id"].iloc[0]
    m = evdyn.read_run(tmp_path / "m" / "runs" / f"{rid}.mcap")
    c = evdyn.read_run(tmp_path / "c" / "runs" / f"{rid}.csv")
    assert len(m) == 401 and list(m.columns) == list(c.columns)
    pd.testing.assert_frame_equal(m, c, check_exact=True, check_like=False)
    row = summary.set_index("run_id").loc[rid]
    assert m.attrs["metrics"]["dyaw_rate_1s_deg_s"] == row["dyaw_rate_1s_deg_s"]
    assert m.attrs["scenario"]["fault"]["kind"] == "brake" and m.attrs["status"] == "ok"
    assert m.loc[1.0, "yaw_rate_deg_s"] == row["yaw_rate_1s_deg_s"]


def test_gil_released_and_ctrl_c_stops_a_sweep_promptly():
    # about 2,000 rows: seconds of work on any machine, interrupted after 0.4 s
    big = {"fault": "brake,open,stuck", "wheels": "RL,RR,FL,FR", "mu": "0.7..1.0/4", "speed": "10..14/40"}
    ticks = []
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.001)

    # a shell that starts a job in the background (no job control) hands it SIGINT ignored,
    # and interrupt_main does nothing for an ignored signal: install Python's handler
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    t = threading.Thread(target=spin)
    t.start()
    timer = threading.Timer(0.4, _thread.interrupt_main)
    timer.start()
    start = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            evdyn.sweep("paper/cornering", big, jobs=1)
    finally:
        stop.set()
        t.join()
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    elapsed = time.monotonic() - start
    assert elapsed < 3.0, f"took {elapsed:.2f} s to stop"
    assert len(ticks) > 50, "the Python thread ran while Rust worked"


def test_dask_sweep_on_a_local_cluster_equals_the_local_sweep():
    distributed = pytest.importorskip("distributed")
    import evdyn.dask

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            df = evdyn.dask.sweep(client, "paper/cornering", AXES, shards=4)
    local = evdyn.sweep("paper/cornering", AXES)
    workers = df.attrs.pop("workers")
    pd.testing.assert_frame_equal(df, local, check_exact=True)
    assert len(set(workers.values())) == 2, f"both workers ran shards: {workers}"


def test_dask_population_equals_the_local_population():
    """A driver population on a cluster: the fault cases' counts are added over the shards."""
    distributed = pytest.importorskip("distributed")
    import evdyn.dask

    axes = {"fault": "brake", "wheels": ["RL", "RR"]}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            df = evdyn.dask.sweep(client, "driver/straight_100", axes, shards=3, population=12, seed=3)
    local = evdyn.sweep("driver/straight_100", axes, population=12, seed=3)
    pd.testing.assert_frame_equal(df.attrs["population"], local.attrs["population"], check_exact=True)
    assert (df.attrs["population"]["drivers"] == 12).all()
    df.attrs = {}
    local.attrs = {}
    pd.testing.assert_frame_equal(df, local, check_exact=True)
