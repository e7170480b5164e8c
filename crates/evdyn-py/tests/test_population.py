"""evdyn.population and sweep(population=N) against the CLI's population.csv and the summary."""

import os
import subprocess
from pathlib import Path

import pandas as pd
import pytest

import evdyn

ROOT = Path(__file__).resolve().parents[3]
EVDYN = os.environ.get("EVDYN_BIN", str(ROOT / "target" / "release" / "evdyn"))
AXES = {"fault": "brake", "wheels": ["RL", "RR"], "torque": [20, 255]}


def test_population_equals_the_cli_and_recounts_the_summary(tmp_path):
    subprocess.run(
        [EVDYN, "sweep", "driver/straight_100", "--fault", "brake", "--wheels", "RL,RR", "--torque", "20,255",
         "--population", "16", "--seed", "4", "--record", "summary", "--out", str(tmp_path / "cli")],
        check=True, capture_output=True, cwd=ROOT,
    )
    cli = evdyn.read_population(tmp_path / "cli")
    pop = evdyn.population("driver/straight_100", AXES, drivers=16, seed=4, jobs=2)
    pd.testing.assert_frame_equal(pop, cli, check_exact=True, check_like=False)
    assert list(pop.columns[:3]) == ["fault", "wheels", "torque_nm"]
    assert len(pop) == 4 and (pop["drivers"] == 16).all()
    # k recounted from the summary's faulty rows
    s = pop.attrs["summary"]
    faulty = s[s["fault"] != "none"]
    k = faulty.groupby(["wheels", "torque_nm"])["controllable"].sum()
    for _, r in pop.iterrows():
        assert r["controllable"] == k[(r["wheels"], r["torque_nm"])]
        assert r["ci95_lower"] <= r["share"] <= r["ci95_upper"]
    # a 20 N m brake is controllable for every driver: k = n, upper bound 1, lower (0.025)^(1/16)
    mild = pop[pop["torque_nm"] == 20.0]
    assert (mild["share"] == 1.0).all() and (mild["ci95_upper"] == 1.0).all()
    assert mild["ci95_lower"].sub(0.025 ** (1 / 16)).abs().max() < 1e-12
    assert set(pop["class"]) <= {"C1", "C2", "C3"}
    # each driver's reaction time is in the summary, on the 1 ms grid
    assert faulty["reaction_s"].between(0.5, 2.0).all()
    assert ((faulty["reaction_s"] * 1000).round() - faulty["reaction_s"] * 1000).abs().max() < 1e-9


def test_population_refuses_a_sample_and_sampled_axes():
    with pytest.raises(evdyn.ScenarioError):
        evdyn.sweep("driver/straight_100", {"wheels": "RL"}, population=4, samples=4)
    with pytest.raises(evdyn.ScenarioError, match="drawn by --population"):
        evdyn.population("driver/straight_100", {"wheels": "RL", "reaction-s": "1.0,1.5"}, drivers=4)
