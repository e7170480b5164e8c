"""evdyn.find_boundary: the boundary search of `evdyn sweep --find` (docs/boundary.md)."""

import pandas as pd
import pytest

import evdyn


def test_find_boundary_brackets_the_crossing(tmp_path):
    # faultless cornering, a predicate on the mu column: N = 8 cells of 0.1, crossing between
    # 0.4 and 0.5, found in 1 + ceil(log2(9)) = 5 runs at most
    df = evdyn.find_boundary("paper/cornering", "mu=0.2..1.0", "mu < 0.45", tol=0.1, out_dir=tmp_path / "f")
    assert list(df["status"]) == ["found"]
    assert df["boundary"][0] == 0.4 and (df["bracket_lo"][0], df["bracket_hi"][0]) == (0.4, 0.5)
    assert bool(df["holds_below"][0]) and df["runs"][0] <= 5
    summary = evdyn.read_sweep(tmp_path / "f")
    assert len(summary) == df["runs"][0]
    assert df.attrs["report"]["new_rows"] == len(summary)


def test_find_boundary_is_the_cli_search_per_combination():
    a = evdyn.find_boundary("paper/brake_rl", "mu=0.2..1.0", "not unstable", {"wheels": "RL,RR"}, tol=0.05, jobs=1)
    b = evdyn.find_boundary("paper/brake_rl", "mu=0.2..1.0", "not unstable", {"wheels": ["RL", "RR"]}, tol=0.05, jobs=2)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert list(a["wheels"]) == ["RL", "RR"] and set(a["status"]) <= {"found", "holds_everywhere", "fails_everywhere"}


def test_bad_predicates_raise_before_any_run(tmp_path):
    with pytest.raises(evdyn.ScenarioError, match="lat_dev_max"):
        evdyn.find_boundary("paper/brake_rl", "mu=0.2..1.0", "lat_dev_max < 1", out_dir=tmp_path / "x")
    with pytest.raises(evdyn.ScenarioError, match="unstable"):
        evdyn.find_boundary("paper/brake_rl", "mu=0.2..1.0", "unstable >= 1", out_dir=tmp_path / "x")
    assert not (tmp_path / "x").exists()
