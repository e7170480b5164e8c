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
            if channel.topic == "/vehicle/state" and abs(msg.t - 1.0) < 1e-9:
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
