"""evdyn: fault studies of a four-wheel-drive electric vehicle, from Python.

Units are SI with degrees only where a name says so (``yaw_rate_deg_s``). Column and metric
names are the same contract as the CLI's (MODEL.md 10.1, 10.3).
"""

from __future__ import annotations

import copy
import json
import os
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np


from evdyn import _evdyn
from evdyn._errors import EvdynError, ScenarioError, SimulationError

__version__ = _evdyn.__version__
__all__ = [
    "EvdynError",
    "Scenario",
    "ScenarioError",
    "axes",
    "SimulationError",
    "bundled_scenarios",
    "compare",
    "metric_names",
    "read_run",
    "read_sweep",
    "run",
    "simulate",
    "sweep",
]


class Scenario:
    """A validated scenario (vehicle, road, maneuver, fault, time, integrator).

    Read fields with ``sc["vehicle"]["mass_kg"]`` or ``sc.get("vehicle.mass_kg")``; change them
    with ``sc.set("vehicle.mass_kg", 1500.0)``, which validates and raises
    :class:`ScenarioError` naming the field.
    """

    def __init__(self, data: Dict[str, Any]) -> None:
        self._data = json.loads(_evdyn.normalize(json.dumps(data)))

    @classmethod
    def from_yaml(cls, path: Union[str, os.PathLike]) -> "Scenario":
        """Loads a scenario file (YAML)."""
        path = os.fspath(path)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise ScenarioError(f"{path}: cannot read: {e}", "") from e
        sc = cls.__new__(cls)
        sc._data = json.loads(_evdyn.normalize(text, path=path))
        return sc

    @classmethod
    def from_dict(cls, data: Dict[str, Any]) -> "Scenario":
        """Builds a scenario from a dict with the file's keys (missing keys take defaults)."""
        return cls(data)

    @classmethod
    def bundled(cls, name: str) -> "Scenario":
        """A scenario shipped with evdyn, e.g. ``"paper/cornering"`` (see :func:`bundled_scenarios`)."""
        sc = cls.__new__(cls)
        sc._data = json.loads(_evdyn.bundled(name))
        return sc

    def to_dict(self) -> Dict[str, Any]:
        """A deep copy of the scenario as a dict."""
        return copy.deepcopy(self._data)

    def __getitem__(self, key: str) -> Any:
        return copy.deepcopy(self._data[key])

    def get(self, path: str) -> Any:
        """A field by dotted path, e.g. ``"maneuver.speed_m_s"``."""
        node: Any = self._data
        for part in path.split("."):
            node = node[part]
        return copy.deepcopy(node)

    def set(self, path: str, value: Any) -> "Scenario":
        """Sets a field by dotted path and validates; returns self for chaining."""
        data = copy.deepcopy(self._data)
        node = data
        parts = path.split(".")
        for part in parts[:-1]:
            if node.get(part) is None:
                node[part] = {}
            node = node[part]
        node[parts[-1]] = value
        self._data = json.loads(_evdyn.normalize(json.dumps(data)))
        return self

    def __repr__(self) -> str:
        fault = self._data.get("fault")
        f = "none" if not fault else f"{fault['kind']} on {fault['wheels']}"
        return f"Scenario({self._data.get('name')!r}, fault={f})"


ScenarioLike = Union[Scenario, str, os.PathLike, Dict[str, Any]]


def _as_scenario(s: ScenarioLike) -> Scenario:
    if isinstance(s, Scenario):
        return s
    if isinstance(s, dict):
        return Scenario.from_dict(s)
    path = os.fspath(s)
    if os.path.exists(path) or path.endswith(".yaml"):
        return Scenario.from_yaml(path)
    return Scenario.bundled(path)


def run(scenario: ScenarioLike) -> Dict[str, Any]:
    """Runs a scenario and its faultless twin; returns ``{"metrics", "extras", "init", "steps"}``.

    Metric names and units are MODEL.md 10.3's (``yaw_rate_1s_deg_s``, ``lat_dev_1s_m``, ...).
    Raises :class:`SimulationError` for a failed run.
    """
    sc = _as_scenario(scenario)
    out, _, _ = _evdyn.simulate(json.dumps(sc._data))
    return json.loads(out)


def simulate(scenario: ScenarioLike, rate_hz: float = 100.0, *, as_numpy: bool = False):
    """Time series of a run at ``rate_hz`` (must divide 1000).

    Returns a pandas DataFrame indexed by ``t`` [s] with unit-named columns, its run output in
    ``df.attrs["run"]``; with ``as_numpy=True`` a dict of numpy arrays (no copy) plus ``"run"``.
    """
    sc = _as_scenario(scenario)
    out, cols, arrays = _evdyn.simulate(json.dumps(sc._data), rate_hz=float(rate_hz))
    result = json.loads(out)
    if as_numpy:
        d: Dict[str, Any] = dict(zip(cols, arrays))
        d["run"] = result
        return d
    import pandas as pd

    df = pd.DataFrame(dict(zip(cols, arrays))).set_index("t")
    df.attrs["run"] = result
    return df


def bundled_scenarios() -> list:
    """Names of the bundled scenarios."""
    return list(_evdyn.bundled_names())


def metric_names() -> list:
    """The metric names of MODEL.md 10.3 in contract order."""
    return list(_evdyn.metric_names())




def _axis_text(v: Any) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple)):
        return ",".join(_axis_text(x) for x in v)
    if isinstance(v, bool):
        raise ScenarioError(f"axis value {v!r} is not a number, range string or list", "axes")
    if isinstance(v, (int, float, np.integer, np.floating)):
        return repr(float(v)) if isinstance(v, (float, np.floating)) else str(int(v))
    raise ScenarioError(f"axis value {v!r} is not a number, range string or list", "axes")


def _exact_floats() -> Dict[str, Any]:
    """pandas < 3 parses floats approximately unless asked; pandas 3 is exact by default."""
    import pandas as pd

    return {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}


_TEXT_COLUMNS = {"run_id": str, "status": str, "error": str, "fault": str, "wheels": str}


def _typed(df):
    """One set of dtypes for every summary frame: text columns str, numbers float64 (NaN for
    an empty cell), ``unstable`` True/False/None."""
    import pandas as pd

    for c in df.columns:
        if c in _TEXT_COLUMNS:
            df[c] = df[c].astype(object)
        elif c == "unstable":
            df[c] = df[c].map({"true": True, "false": False, True: True, False: False, "": None, None: None})
        elif df[c].dtype != np.float64:
            df[c] = pd.to_numeric(df[c].replace("", np.nan), errors="coerce").astype(np.float64)
    return df


def _read_summary(path: str):
    import pandas as pd

    df = pd.read_csv(path, dtype=_TEXT_COLUMNS, keep_default_na=False, na_values={"torque_nm": [""]}, **_exact_floats())
    return _typed(df)


def _frame(names, columns):
    import pandas as pd

    return _typed(pd.DataFrame({n: c for n, c in zip(names, columns)}, columns=list(names)))


def sweep(
    scenario: ScenarioLike,
    axes: Optional[Dict[str, Any]] = None,
    *,
    jobs: Optional[int] = None,
    record: str = "summary",
    samples: Optional[int] = None,
    seed: int = 0,
    shard: Optional[Tuple[int, int]] = None,
    out_dir: Union[str, os.PathLike, None] = None,
    format: str = "mcap",
    encoding: str = "cdr",
    resume: bool = False,
    zip: Optional[list] = None,
    summary_format: str = "csv",
):
    """Runs a sweep (the CLI's engine and grammar) and returns its summary as a DataFrame.

    ``axes`` maps axis names to the CLI's strings (``"0.3..1.0"``, ``"RL,RR"``) or to Python
    numbers and lists. The names are those of the axis table (see ``evdyn.axes()``):

    {axes}

    and any numeric scenario field by its dotted path (``"vehicle.mass_kg": [1300, 1500]``),
    as ``Scenario.get/set`` name them. ``zip`` lists sets of axes of equal length that vary
    together (``zip=[["mu", "speed"]]``). Rows, metric names and values equal the CLI's for
    the same points, at any ``jobs``; the frame is built from the rows themselves. Rows
    without a steady state have status ``infeasible``, failed runs ``failed``. Without
    ``out_dir`` the files go to a temporary directory that is removed afterwards (use
    ``record="summary"``). The GIL is released while Rust works; Ctrl-C raises
    KeyboardInterrupt promptly.
    """
    import tempfile

    sc = _as_scenario(scenario)
    ax = {k: _axis_text(v) for k, v in (axes or {}).items()}
    tmp = None
    if out_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="evdyn-sweep-")
        out = os.path.join(tmp.name, "out")
    else:
        out = os.fspath(out_dir)
    try:
        report, names, columns = _evdyn.sweep(
            json.dumps(sc._data), ax, out_dir=out, zip=[list(z) for z in (zip or [])], samples=samples,
            seed=seed, shard=tuple(shard) if shard else None, jobs=jobs, record=record,
            format=format, encoding=encoding, summary_format=summary_format, resume=resume,
        )
        report = json.loads(report)
        if report["interrupted"]:
            raise KeyboardInterrupt("sweep interrupted")
        df = _frame(names, columns)
        df.attrs["report"] = report
        if tmp is None:
            df.attrs["out_dir"] = out
        return df
    finally:
        if tmp is not None:
            tmp.cleanup()


def axes() -> list:
    """The built-in sweep axes: dicts with ``name``, ``aliases``, ``unit``, ``help`` and
    ``level`` (``group``: shared by a faulty run and its twin; ``fault``: varies the faulty
    runs of a group)."""
    return [dict(zip(("name", "aliases", "unit", "help", "level"), a)) for a in _evdyn.axes()]


sweep.__doc__ = sweep.__doc__.replace(
    "{axes}",
    "\n    ".join(
        f"- ``{a[0]}``" + (f" (also {', '.join(a[1])})" if a[1] else "") + f": {a[3]}" + (f" [{a[2]}]" if a[2] else "")
        for a in _evdyn.axes()
    ),
)


def read_sweep(path: Union[str, os.PathLike]):
    """Loads a sweep directory the CLI wrote: its summary as a DataFrame (from
    ``summary.parquet`` when there is one, else ``summary.csv``; the same frame either way),
    the manifest (definition, version, command line) in ``df.attrs["manifest"]``."""
    path = os.fspath(path)
    pq = os.path.join(path, "summary.parquet")
    if os.path.exists(pq):
        import pandas as pd

        df = _typed(pd.read_parquet(pq))
        df.attrs["summary_file"] = pq
    else:
        df = _read_summary(os.path.join(path, "summary.csv"))
        df.attrs["summary_file"] = os.path.join(path, "summary.csv")
    df.attrs["manifest"] = json.loads(_evdyn.manifest_json(path))
    df.attrs["out_dir"] = path
    return df


def _tol_text(metric: str, v: Any) -> str:
    if isinstance(v, str):
        return f"{metric}={v}"
    if isinstance(v, (tuple, list)):
        if len(v) != 2:
            raise ScenarioError(f"tol[{metric!r}]: expected (abs, rel_percent), got {v!r}", "tol")
        return f"{metric}={float(v[0])!r},{float(v[1])!r}%"
    return f"{metric}={float(v)!r}"


def compare(
    base: Union[str, os.PathLike],
    new: Union[str, os.PathLike],
    tol: Optional[Dict[str, Any]] = None,
    *,
    format: str = "dict",
):
    """Compares two sweeps (output directories, ``summary.csv`` or ``summary.parquet``) row by
    row, matched by run id; the same code as ``evdyn compare``.

    ``tol`` maps a metric name (or ``"*"`` for every metric) to its tolerance: a number
    (absolute, in the metric's unit), a pair ``(abs, rel_percent)`` or the CLI's text
    ``"ABS,REL%"`` (``"inf"`` ignores the metric). A change is within tolerance when ``|new - base| <= abs + rel * |base|``;
    the default is 1e-12 absolute plus 1e-9 relative. Returns a dict (``passed``, ``matched``,
    ``metrics`` with each metric's largest absolute and relative change and the rows over
    tolerance, ``status_changes``, ``only_base``, ``only_new``; infinite changes are ``None``),
    or the ``text``, ``markdown``, ``json`` or ``junit`` form as a string. Raises
    ``ScenarioError`` for sweeps of other axes or a bad tolerance, ``OSError`` for a missing or
    unreadable summary."""
    texts = [_tol_text(k, v) for k, v in (tol or {}).items()]
    fmt = "json" if format == "dict" else format
    out = _evdyn.compare(os.fspath(base), os.fspath(new), tol=texts, format=fmt)
    return json.loads(out) if format == "dict" else out


def read_run(path: Union[str, os.PathLike]):
    """Loads one run's time series (``.mcap`` or ``.csv`` as the CLI wrote it) into a
    DataFrame indexed by ``t`` [s] with the CSV column names; for MCAP files the resolved
    scenario (``attrs["scenario"]``, a dict), the metrics and the status come along."""
    import pandas as pd

    path = os.fspath(path)
    if path.endswith(".csv"):
        df = pd.read_csv(path, **_exact_floats()).set_index("t")
        return df
    cols, arrays, scenario_yaml, metrics, status, error = _evdyn.read_run_mcap(path)
    df = pd.DataFrame(dict(zip(cols, arrays))).set_index("t")
    df.attrs["scenario"] = json.loads(_evdyn.normalize(scenario_yaml)) if scenario_yaml else None
    df.attrs["metrics"] = {k: (bool(v) if k == "unstable" else (None if v != v else v)) for k, v in metrics}
    df.attrs["status"] = status
    df.attrs["error"] = error
    return df
