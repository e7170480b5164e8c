"""evdyn.report: the CLI's report code from Python."""

import os
import subprocess
from pathlib import Path

import pytest

import evdyn

ROOT = Path(__file__).resolve().parents[3]
EVDYN = os.environ.get("EVDYN_BIN", str(ROOT / "target" / "release" / "evdyn"))


def test_report_writes_the_page_the_cli_writes(tmp_path):
    out = tmp_path / "res"
    args = ["--fault", "brake", "--wheels", "RL,RR", "--mu", "0.6,1.0", "--speed", "10,13.9", "--record", "all", "--rate", "50"]
    subprocess.run([EVDYN, "sweep", *args, "--out", str(out)], check=True, capture_output=True, cwd=ROOT)
    path = evdyn.report(out, out=tmp_path / "py.html", worst=2)
    assert path == str(tmp_path / "py.html")
    subprocess.run([EVDYN, "report", str(out), "--worst", "2", "--out", str(tmp_path / "cli.html")], check=True, capture_output=True)
    page = Path(path).read_text()
    assert page == (tmp_path / "cli.html").read_text()
    assert page.count('<figure class="heatmap"') == 2 and page.count('<figure class="timeseries"') == 2
    assert evdyn.report(out) == str(out / "report.html")


def test_bad_input_raises_scenario_error(tmp_path):
    with pytest.raises(evdyn.ScenarioError, match="no manifest.yaml"):
        evdyn.report(tmp_path)
    out = tmp_path / "res"
    subprocess.run([EVDYN, "sweep", "--fault", "brake", "--wheels", "RL", "--mu", "0.6,1.0", "--out", str(out)], check=True, capture_output=True, cwd=ROOT)
    with pytest.raises(evdyn.ScenarioError, match="is not a metric"):
        evdyn.report(out, metric="nope")
    with pytest.raises(ValueError, match="is not an axis"):
        evdyn.report(out, x="height")
