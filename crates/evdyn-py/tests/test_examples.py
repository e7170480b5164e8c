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
        ("ftti.py", ["--mu", "0.3,0.4", "--wheels", "RL"]),
        ("maneuvers.py", []),
    ],
)
def test_example_writes_its_figure(tmp_path, script, args):
    out = tmp_path / (Path(script).stem + ".png")
    subprocess.run([sys.executable, str(ROOT / "examples" / script), "--out", str(out), *args], check=True, cwd=tmp_path, timeout=300)
    assert out.exists() and out.stat().st_size > 1000


def _top_modules(path):
    import ast

    mods = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            mods |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            mods.add(node.module.split(".")[0])
    return mods


def test_install_extras_bring_what_the_examples_and_dask_import():
    """`pip install "evdyn[examples]"` brings every third-party module an example imports, and
    `evdyn[dask]` what `evdyn.dask` needs."""
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    meta = tomllib.loads((ROOT / "crates" / "evdyn-py" / "pyproject.toml").read_text())["project"]
    extras = meta["optional-dependencies"]
    dist = {"distributed": "dask", "matplotlib": "matplotlib", "pandas": "pandas", "numpy": "numpy", "dask": "dask"}

    def names(reqs):
        import re

        return {re.split(r"[\[<>=~ ]", r, maxsplit=1)[0] for r in reqs}

    stdlib = set(sys.stdlib_module_names) | {"evdyn"}
    for script in sorted((ROOT / "examples").glob("*.py")):
        needed = {dist.get(m, m) for m in _top_modules(script) - stdlib}
        have = names(extras["examples"]) | names(meta["dependencies"])
        assert needed <= have, (script.name, needed - have)
    dask_py = ROOT / "crates" / "evdyn-py" / "python" / "evdyn" / "dask.py"
    needed = {dist.get(m, m) for m in _top_modules(dask_py) - stdlib}
    assert needed <= names(extras["dask"]) | names(meta["dependencies"]), needed
