"""evdyn.compare: the CLI's comparison of two sweeps, from Python."""

import json
import xml.etree.ElementTree as ET

import pytest

import evdyn

AXES = {"fault": "brake,ripple", "wheels": ["RL", "RR"], "mu": [0.6, 1.0]}


def ripple_base(min_torque_nm):
    # the ripple's minimum motor torque is no swept axis: the run ids stay the same
    return evdyn.Scenario.bundled("paper/cornering").set(
        "fault", {"kind": "ripple", "wheels": ["RL"], "min_torque_nm": min_torque_nm}
    )


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    d = tmp_path_factory.mktemp("compare")
    evdyn.sweep(ripple_base(-2.0), AXES, out_dir=d / "base")
    evdyn.sweep(ripple_base(-12.0), AXES, out_dir=d / "torque")
    evdyn.sweep(ripple_base(-2.0), {**{k: v for k, v in AXES.items() if k != "mu"}, "speed": "10,13.9"}, out_dir=d / "speed")
    return d


def test_a_sweep_against_itself_passes(sweeps):
    c = evdyn.compare(sweeps / "base", sweeps / "base")
    assert c["passed"] and c["matched"] == 10
    assert [m["name"] for m in c["metrics"]] == evdyn.metric_names()
    assert all(m["max_abs"]["change"] == 0 for m in c["metrics"])


def test_a_changed_torque_flags_the_ripple_rows(sweeps):
    c = evdyn.compare(sweeps / "base", sweeps / "torque")
    assert not c["passed"] and c["matched"] == 10
    flagged = {e["run_id"] for m in c["metrics"] for e in m["exceeded"]}
    assert len(flagged) == 4 and all(r.startswith("ripple-") for r in flagged)
    loose = evdyn.compare(sweeps / "base", sweeps / "torque", tol={"*": (1e6, 100.0), "lane_exit_s": "inf"})
    assert loose["passed"]
    one = evdyn.compare(sweeps / "base", sweeps / "torque", tol={"lat_dev_max_m": 1e6})
    lat = next(m for m in one["metrics"] if m["name"] == "lat_dev_max_m")
    assert lat["tolerance"] == {"abs": 1e6, "rel": 0.0} and lat["exceeded"] == []
    root = ET.fromstring(evdyn.compare(sweeps / "base", sweeps / "torque", format="junit"))
    assert len(root.findall(".//testcase")) == len(evdyn.metric_names()) + 2
    assert root.findall(".//testcase[@name='lat_dev_max_m']/failure")
    assert json.loads(evdyn.compare(sweeps / "base", sweeps / "torque", format="json"))["passed"] is False
    assert evdyn.compare(sweeps / "base", sweeps / "torque", format="markdown").startswith("### evdyn compare: FAIL")


def test_other_axes_and_bad_input_raise(sweeps):
    with pytest.raises(evdyn.ScenarioError, match="vary other axes"):
        evdyn.compare(sweeps / "base", sweeps / "speed")
    with pytest.raises(evdyn.ScenarioError, match="unknown metric"):
        evdyn.compare(sweeps / "base", sweeps / "base", tol={"nope": 1})
    with pytest.raises(OSError, match="no such file"):
        evdyn.compare(sweeps / "base", sweeps / "missing")
