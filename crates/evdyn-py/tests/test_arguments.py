"""Every bad argument is a ScenarioError (also a ValueError) naming the argument, raised
before any run: never OverflowError, TypeError, AttributeError or UnicodeDecodeError."""

import pytest

import evdyn

AXES = {"fault": "brake", "wheels": "RL", "mu": "1.0"}


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"jobs": -1}, "jobs"),
        ({"jobs": 0}, "jobs"),
        ({"jobs": 2.5}, "jobs"),
        ({"samples": -3}, "samples"),
        ({"samples": 0}, "samples"),
        ({"seed": -1}, "seed"),
        ({"seed": 2**64}, "seed"),
        ({"seed": "1"}, "seed"),
        ({"shard": (0, 0)}, "shard"),
        ({"shard": (4, 4)}, "shard"),
        ({"shard": (-1, 4)}, "shard"),
        ({"shard": "4/4"}, "shard"),
        ({"shard": "a/b"}, "shard"),
        ({"shard": 3}, "shard"),
        ({"record": 1}, "record"),
        ({"record": "some"}, "record"),
        ({"format": None}, "format"),
        ({"resume": "yes"}, "resume"),
        ({"zip": "mu,speed"}, "zip"),
        ({"out_dir": 5}, "out_dir"),
    ],
)
def test_bad_sweep_option_is_a_scenario_error(kwargs, field, tmp_path):
    with pytest.raises(evdyn.ScenarioError) as e:
        evdyn.sweep("paper/cornering", AXES, **kwargs)
    assert e.value.field == field and field in str(e.value)
    assert isinstance(e.value, ValueError)


def test_axes_must_be_a_mapping():
    with pytest.raises(evdyn.ScenarioError, match="axes: expected a dict") as e:
        evdyn.sweep("paper/cornering", ["mu"])
    assert e.value.field == "axes"
    with pytest.raises(evdyn.ScenarioError, match="axes"):
        evdyn.sweep("paper/cornering", {1: "0.3..1.0"})


def test_shard_accepts_the_cli_text(tmp_path):
    a = evdyn.sweep("paper/cornering", {"fault": "brake", "wheels": "RL,RR", "mu": "0.5,1.0"}, shard="1/2", jobs=1)
    b = evdyn.sweep("paper/cornering", {"fault": "brake", "wheels": "RL,RR", "mu": "0.5,1.0"}, shard=(1, 2), jobs=1)
    assert list(a["run_id"]) == list(b["run_id"]) and len(a) == 3


def test_binary_yaml_is_a_scenario_error(tmp_path):
    p = tmp_path / "bin.yaml"
    p.write_bytes(b"\xff\xfe\x00\x81name: x\n")
    with pytest.raises(evdyn.ScenarioError, match="UTF-8"):
        evdyn.Scenario.from_yaml(p)
    with pytest.raises(evdyn.ScenarioError, match="UTF-8"):
        evdyn.run(str(p))


def test_other_bad_arguments():
    with pytest.raises(evdyn.ScenarioError, match="scenario"):
        evdyn.run(42)
    with pytest.raises(evdyn.ScenarioError, match="rate_hz"):
        evdyn.simulate("paper/cornering", rate_hz="100")
    with pytest.raises(evdyn.ScenarioError, match="not a dict|dict of sections"):
        evdyn.Scenario([1, 2])
    sc = evdyn.Scenario.bundled("paper/cornering")
    with pytest.raises(evdyn.ScenarioError, match="vehicle.no_such: no such field") as e:
        sc.get("vehicle.no_such")
    assert e.value.field == "vehicle.no_such"
    assert sc.get("road.mu") == 1.0
    with pytest.raises(evdyn.ScenarioError, match="vehicle.mass_kg"):
        sc.set("vehicle.mass_kg", object())


def test_simulate_docstring_names_the_columns():
    doc = evdyn.simulate.__doc__
    df = evdyn.simulate("paper/cornering", rate_hz=10)
    names = [df.index.name] + list(df.columns)
    for n in names:
        generic = n
        for w in ("FL", "FR", "RL", "RR"):
            generic = generic.replace(f"_{w}", "_<w>")
        assert f"``{generic}``" in doc, n
