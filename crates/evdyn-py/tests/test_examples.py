"""Each example runs as-is (on a reduced size) and writes a non-empty figure."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize(
    "script, args",
    [
        ("paper_comparison.py", ["--rate", "50"]),
        ("sweep_heatmap.py", ["--mu", "0.7..1.0/3", "--torque", "100..300/3", "--wheels", "RL,RR"]),
        ("dask_sweep.py", ["--workers", "2", "--shards", "2", "--mu", "0.8,1.0", "--speed", "10,13.9"]),
    ],
)
def test_example_writes_its_figure(tmp_path, script, args):
    out = tmp_path / (Path(script).stem + ".png")
    subprocess.run([sys.executable, str(ROOT / "examples" / script), "--out", str(out), *args], check=True, cwd=tmp_path, timeout=300)
    assert out.exists() and out.stat().st_size > 1000
