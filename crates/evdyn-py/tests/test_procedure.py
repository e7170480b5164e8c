"""`evdyn.procedure` (docs/model.md §15.4, 15.5, ISO 4138) against the CLI's `evdyn run --json`
and `--out`, and `evdyn.iso3888_gates` against the §13.2 table."""

import json
import os
import subprocess
from pathlib import Path

import pytest

import evdyn

ROOT = Path(__file__).resolve().parents[3]
EVDYN = os.environ.get("EVDYN_BIN", str(ROOT / "target" / "release" / "evdyn"))

PROCEDURES = ["maneuvers/fmvss126", "maneuvers/step_steer", "maneuvers/iso4138"]


def cli(*args):
    return subprocess.run([EVDYN, "run", *args], check=True, capture_output=True, text=True, cwd=ROOT).stdout


@pytest.mark.parametrize("name", PROCEDURES)
def test_procedure_equals_the_cli_json(name):
    py = evdyn.procedure(name)
    table = py.pop("table", None)
    assert py == json.loads(cli(name, "--json"))
    kind = name.split("/")[1]
    assert set(py) == {kind}
    assert (table is None) == (kind == "step_steer")


def test_fmvss126_table_is_the_per_k_runs():
    r = evdyn.procedure(evdyn.Scenario.bundled("maneuvers/fmvss126"))
    runs, t = r["fmvss126"]["runs"], r["table"]
    assert list(t.index) == [x["K"] for x in runs] == [1.5 + 0.5 * i for i in range(11)]
    assert t.index.name == "K"
    for c in ["A_K_deg", "swd_yaw_peak_deg_s", "swd_yrr_1s_pct", "swd_yrr_175s_pct", "swd_lat_disp_m", "swd_pass"]:
        assert list(t[c]) == [x[c] for x in runs], c
    # §15.7: passes K = 1.5 to 4.0, fails from 4.5 on
    assert list(t.index[~t["swd_pass"].astype(bool)]) == [4.5 + 0.5 * i for i in range(5)]
    assert r["fmvss126"]["fmvss126_pass"] is False


def test_iso4138_table_is_the_steady_states():
    r = evdyn.procedure("maneuvers/iso4138")
    pts, t = r["iso4138"]["points"], r["table"]
    assert len(t) == len(pts) and list(t["ay_m_s2"]) == [p["ay_m_s2"] for p in pts]
    assert list(t["steer_deg"]) == [p["steer_deg"] for p in pts]


def test_procedure_out_dir_equals_the_cli_out(tmp_path):
    """The runs the CLI's `--out` writes, byte for byte, with each file's metrics read back
    under the normative names."""
    py_dir, cli_dir = tmp_path / "py", tmp_path / "cli"
    r = evdyn.procedure("maneuvers/fmvss126", out_dir=py_dir)
    cli("maneuvers/fmvss126", "--out", str(cli_dir))
    names = sorted(os.listdir(py_dir))
    assert names == sorted(os.listdir(cli_dir))
    assert names == sorted(["procedure.json", "sis.mcap"] + [f"swd_K{x['K']!r}.mcap" for x in r["fmvss126"]["runs"]])
    for n in names:
        assert (py_dir / n).read_bytes() == (cli_dir / n).read_bytes(), n
    r.pop("table")
    assert json.loads((py_dir / "procedure.json").read_text()) == r

    sis = evdyn.read_run(py_dir / "sis.mcap")
    assert sis.attrs["metrics"]["fmvss126_A_deg"] == r["fmvss126"]["fmvss126_A_deg"]
    assert sis.attrs["status"] == "ok" and sis.attrs["scenario"]["maneuver"]["kind"] == "fmvss126"
    for run in r["fmvss126"]["runs"]:
        df = evdyn.read_run(py_dir / f"swd_K{run['K']!r}.mcap")
        m = df.attrs["metrics"]
        assert m["K"] == run["K"] and m["A_K_deg"] == run["A_K_deg"]
        for c in ["swd_yaw_peak_deg_s", "swd_yrr_1s_pct", "swd_yrr_175s_pct", "swd_lat_disp_m", "swd_pass"]:
            assert m[c] == run[c], (run["K"], c)
        assert df.index[0] == -1.0 and df.index[-1] == pytest.approx(4.0) and len(df) == 501


def test_procedure_refuses_bad_input(tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("mine\n")
    with pytest.raises(OSError, match="not a directory"):
        evdyn.procedure("maneuvers/step_steer", out_dir=taken)
    assert taken.read_text() == "mine\n"
    with pytest.raises(evdyn.ScenarioError, match="maneuver.kind"):
        evdyn.procedure("paper/brake_rl")


def test_iso3888_gates_are_the_13_2_table():
    """§13.2 for b = 1.475 m: ISO 3888-2 w_A 1.8725, w_B 2.475, y_B 3.17375, w_C 3, y_C 0.56375;
    lengths 12, gap 13.5, 11, gap 12.5, 12. ISO 3888-1: w_B 2.02, y_B 4.51, w_C 2.1675,
    y_C 0.1475; lengths 15, gap 30, 25, gap 25, 30."""
    want2 = [
        (0.0, 12.0, 1.8725 / 2, -1.8725 / 2),
        (25.5, 36.5, 3.17375 + 2.475 / 2, 3.17375 - 2.475 / 2),
        (49.0, 61.0, 0.56375 + 1.5, 0.56375 - 1.5),
    ]
    want1 = [
        (0.0, 15.0, 1.8725 / 2, -1.8725 / 2),
        (45.0, 70.0, 4.51 + 2.02 / 2, 4.51 - 2.02 / 2),
        (95.0, 125.0, 0.1475 + 2.1675 / 2, 0.1475 - 2.1675 / 2),
    ]
    for course, want in [("iso3888_2", want2), ("iso3888_1", want1)]:
        got = evdyn.iso3888_gates(course, 1.475)
        assert len(got) == 3
        for g, w in zip(got, want):
            assert g == pytest.approx(w, abs=1e-12), course
    assert evdyn.iso3888_gates() == evdyn.iso3888_gates("iso3888_2", 1.475)
    # the gates scale with the body width: w_A = 1.1 b + 0.25
    a = evdyn.iso3888_gates("iso3888_2", 2.0)[0]
    assert a[2] - a[3] == pytest.approx(2.45)
    with pytest.raises(evdyn.ScenarioError, match="course"):
        evdyn.iso3888_gates("iso3888_3", 1.475)
    with pytest.raises(evdyn.ScenarioError, match="body_width_m"):
        evdyn.iso3888_gates("iso3888_2", -1.0)


def test_iso3888_gates_of_a_scenario_are_in_its_run_frame():
    """X = x + X_A0 with X_A0 = v_ref (t_lc - t0) - L_A = 60/3.6 * 2 - 12 m for the bundled
    ISO 3888-2 run; the driven path threads the gates."""
    sc = evdyn.Scenario.bundled("driver/iso3888_2")
    x_a0 = 60 / 3.6 * 2.0 - 12.0
    got = evdyn.iso3888_gates(sc)
    for g, c in zip(got, evdyn.iso3888_gates("iso3888_2", 1.475)):
        assert g == pytest.approx((c[0] + x_a0, c[1] + x_a0, c[2], c[3]), abs=1e-12)
    twin = evdyn.simulate(sc.set("fault", None), rate_hz=100)
    for x0, x1, yl, yr in got:
        inside = twin[(twin["X_m"] >= x0) & (twin["X_m"] <= x1)]
        assert len(inside) > 0 and inside["Y_m"].between(yr, yl).all()
    with pytest.raises(evdyn.ScenarioError, match="driver.path"):
        evdyn.iso3888_gates(evdyn.Scenario.bundled("driver/straight_100"))


def test_procedure_files_decode_with_mcap_ros2(tmp_path):
    """The `/metrics` of a procedure's run file is plain ros2msg + CDR (lower-case fields), and
    the metadata record `evdyn.metrics` keeps the normative names in message order."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    r = evdyn.procedure("maneuvers/step_steer", out_dir=tmp_path)["step_steer"]
    with open(tmp_path / "step.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        msgs = [(c.topic, m) for _, c, _, m in reader.iter_decoded_messages()]
    metrics = [m for t, m in msgs if t == "/metrics"]
    assert len(metrics) == 1
    m = metrics[0]
    assert m.step_delta_s_deg == r["step_delta_s_deg"] and m.step_overshoot_pct == r["step_overshoot_pct"]
    assert m.status == "ok"
    assert sum(t == "/vehicle/state" for t, _ in msgs) == 601
    with open(tmp_path / "step.mcap", "rb") as f:
        meta = {x.name: x.metadata for x in make_reader(f).iter_metadata()}
    assert meta["evdyn.metrics"]["numbers"].split(",")[0] == "step_delta_s_deg"
    with open(tmp_path / "sis.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        sis = [m for _, c, _, m in reader.iter_decoded_messages() if c.topic == "/metrics"][0]
    assert sis.step_delta_s_deg == r["step_delta_s_deg"]
    with open(tmp_path / "sis.mcap", "rb") as f:
        meta = {x.name: x.metadata for x in make_reader(f).iter_metadata()}
    assert meta["evdyn.metrics"]["numbers"] == "fmvss126_A_deg,step_delta_s_deg"
