"""What `evdyn sweep` writes, read back with the PyPI `mcap` reader and `mcap-ros2-support`."""

import csv
import os
import subprocess
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

ROOT = Path(__file__).resolve().parents[3]
EVDYN = os.environ.get("EVDYN_BIN", str(ROOT / "target" / "release" / "evdyn"))


def sweep(out, *extra):
    subprocess.run(
        [EVDYN, "sweep", "--fault", "brake", "--wheels", "RL,RR", "--mu", "0.6,1.0", "--out", str(out), *extra],
        check=True, capture_output=True, cwd=ROOT,
    )
    with open(out / "summary.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_default_cdr_mcap_decodes_with_mcap_ros2(tmp_path):
    rows = sweep(tmp_path / "s")
    assert [r["fault"] for r in rows] == ["none", "brake", "brake"] * 2
    rl = next(r for r in rows if r["wheels"] == "RL" and r["mu"] == "1.0")
    path = tmp_path / "s" / "runs" / f"{rl['run_id']}.mcap"
    counts, state_at_1s, metrics = {}, None, None
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, msg in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/vehicle/state" and abs(msg.t_s - 1.0) < 1e-9:
                state_at_1s = msg
            if channel.topic == "/metrics":
                metrics = msg
    # paper/cornering records every 1 ms step (record.rate_hz: 1000): no flag overrides it
    assert counts["/vehicle/state"] == 4001 and counts["/wheel/FL"] == 4001 and counts["/fault/events"] == 1
    # the file's sample at t_e and its final metrics agree with the summary row
    assert state_at_1s.yaw_rate_deg_s == float(rl["yaw_rate_1s_deg_s"])
    assert metrics.dyaw_rate_1s_deg_s == float(rl["dyaw_rate_1s_deg_s"])
    assert metrics.status == "ok"
    with open(path, "rb") as f:
        reader = make_reader(f)
        meta = list(reader.iter_metadata())
        assert meta[0].name == "evdyn.scenario" and "fault:" in meta[0].metadata["scenario_yaml"]


def test_json_encoding_is_plain_json(tmp_path):
    import json

    rows = sweep(tmp_path / "j", "--encoding", "json")
    path = tmp_path / "j" / "runs" / f"{rows[1]['run_id']}.mcap"
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(topics=["/metrics"]):
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            m = json.loads(message.data)
            assert m["dyaw_rate_1s_deg_s"] == float(rows[1]["dyaw_rate_1s_deg_s"])


def _messages(path, decode=True):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()] if decode else [])
        if decode:
            return [(c.topic, s.name, m) for s, c, _, m in reader.iter_decoded_messages()]
        return [(c.topic, s, m) for s, c, m in reader.iter_messages()]


def test_pose_for_foxglove_3d_and_the_layout_names_real_fields(tmp_path):
    import json
    import math

    rows = sweep(tmp_path / "p", "--rate", "100")
    rl = next(r for r in rows if r["wheels"] == "RL" and r["mu"] == "1.0")
    twin = next(r for r in rows if r["fault"] == "none" and r["mu"] == "1.0")
    msgs = _messages(tmp_path / "p" / "runs" / f"{rl['run_id']}.mcap")
    tfs = [m for t, _, m in msgs if t == "/tf"]
    states = [m for t, _, m in msgs if t == "/vehicle/state"]
    assert len(tfs) == len(states) == 401
    assert {n for t, n, _ in msgs if t == "/tf"} == {"foxglove_msgs/msg/FrameTransform"}
    last, s = tfs[-1], states[-1]
    assert (last.parent_frame_id, last.child_frame_id) == ("world", "vehicle")
    assert (last.translation.x, last.translation.y) == (s.x_m, s.y_m)
    psi = math.degrees(2 * math.atan2(last.rotation.z, last.rotation.w))
    assert abs((psi - s.psi_deg + 180) % 360 - 180) < 1e-9
    (path,) = [m for t, _, m in msgs if t == "/path/vehicle"]
    assert len(path.poses) == 401 and path.frame_id == "world"
    assert path.poses[-1].position.x == s.x_m
    twin_msgs = _messages(tmp_path / "p" / "runs" / f"{twin['run_id']}.mcap")
    assert any(t == "/path/twin" for t, _, _ in twin_msgs)
    assert {m.child_frame_id for t, _, m in twin_msgs if t == "/tf"} == {"twin"}
    # every plotted message path of the shipped layout is a field of a written message
    layout = json.loads((ROOT / "foxglove" / "run_layout.json").read_text())
    fields = {}
    for t, _, m in msgs:
        fields.setdefault(t, {a for a in dir(m) if not a.startswith("_")})
    plotted = [p["value"] for c in layout["configById"].values() for p in c.get("paths", [])]
    assert len(plotted) >= 4
    for p in plotted:
        topic, field = p.rsplit(".", 1)
        assert field in fields[topic], p
    shown = [t for c in layout["configById"].values() for t in c.get("topics", {})]
    assert {"/tf", "/path/vehicle", "/path/twin"} <= set(shown)


def test_json_schema_declares_what_the_messages_hold(tmp_path):
    """A JSON-encoded file's messages match their schemas: `null` only where the schema
    allows it (an empty `lat_dev_2s_m`, `lane_exit_s`)."""
    import json

    rows = sweep(tmp_path / "j", "--encoding", "json", "--rate", "10")
    kinds = {"number": (int, float), "integer": int, "string": str, "boolean": bool, "null": type(None), "object": dict, "array": list}

    def check(schema, value, where):
        types = schema.get("type")
        types = types if isinstance(types, list) else [types]
        assert any(isinstance(value, kinds[t]) and not (t == "number" and isinstance(value, bool)) for t in types), (where, value, types)
        if isinstance(value, dict):
            for k, v in value.items():
                assert k in schema["properties"], (where, k)
                check(schema["properties"][k], v, f"{where}.{k}")
        if isinstance(value, list):
            for i, v in enumerate(value):
                check(schema["items"], v, f"{where}[{i}]")

    seen_null = False
    for r in rows:
        for topic, schema, message in _messages(tmp_path / "j" / "runs" / f"{r['run_id']}.mcap", decode=False):
            value = json.loads(message.data)
            check(json.loads(schema.data), value, topic)
            seen_null |= topic == "/metrics" and value["lane_exit_s"] is None
    assert seen_null  # a twin never leaves its own lane: its lane_exit_s is empty
    names = {s.name for _, s, _ in _messages(tmp_path / "j" / "runs" / f"{rows[1]['run_id']}.mcap", decode=False)}
    assert {"foxglove.FrameTransform", "foxglove.PosesInFrame"} <= names


def test_run_files_describe_their_own_row(tmp_path):
    rows = sweep(tmp_path / "d")
    descs = {}
    for r in rows:
        with open(tmp_path / "d" / "runs" / f"{r['run_id']}.mcap", "rb") as f:
            meta = list(make_reader(f).iter_metadata())
        yaml = meta[0].metadata["scenario_yaml"]
        line = next(l for l in yaml.splitlines() if l.startswith("description:"))
        descs[(r["fault"], r["wheels"], r["mu"])] = line
    assert "brake fault on RL" in descs[("brake", "RL", "0.6")] and "mu 0.6" in descs[("brake", "RL", "0.6")]
    assert "brake fault on RR" in descs[("brake", "RR", "1.0")]
    assert "faultless twin" in descs[("none", "", "1.0")]
    assert len(set(descs.values())) == len(rows)
