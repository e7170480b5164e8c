"""evdyn: fault studies of a four-wheel-drive electric vehicle, from Python.

Units are SI with degrees only where a name says so (``yaw_rate_deg_s``). Column and metric
names are the same contract as the CLI's (docs/model.md §10.1, 10.3).
"""

from __future__ import annotations

import copy
import contextlib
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
    "find_boundary",
    "iso3888_gates",
    "metric_names",
    "read_run",
    "read_sweep",
    "population",
    "procedure",
    "read_population",
    "report",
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
        if not isinstance(data, dict):
            raise ScenarioError(f"a scenario is a dict of sections, not {type(data).__name__}", "")
        self._data = json.loads(_evdyn.normalize(_to_json(data)))

    @classmethod
    def from_yaml(cls, path: Union[str, os.PathLike]) -> "Scenario":
        """Loads a scenario file (YAML)."""
        path = os.fspath(path)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise ScenarioError(f"{path}: cannot read: {e}", "") from e
        except UnicodeDecodeError as e:
            raise ScenarioError(f"{path}: not a UTF-8 text file (byte {e.start}: {e.reason})", "") from e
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
        """A field by dotted path, e.g. ``"maneuver.speed_m_s"``; :class:`ScenarioError` naming
        the path if there is no such field."""
        node: Any = self._data
        for part in _text("path", path).split("."):
            if isinstance(node, list) and part.isdigit() and int(part) < len(node):
                node = node[int(part)]
            elif isinstance(node, dict) and part in node:
                node = node[part]
            else:
                raise ScenarioError(f"{path}: no such field", path)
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
        self._data = json.loads(_evdyn.normalize(_to_json(data, path)))
        return self

    def __repr__(self) -> str:
        fault = self._data.get("fault")
        f = "none" if not fault else f"{fault['kind']} on {fault['wheels']}"
        return f"Scenario({self._data.get('name')!r}, fault={f})"


ScenarioLike = Union[Scenario, str, os.PathLike, Dict[str, Any]]


def _to_json(data: Any, field: str = "") -> str:
    try:
        return json.dumps(data, allow_nan=True)
    except (TypeError, ValueError) as e:
        raise ScenarioError(f"{field or 'scenario'}: {e}", field) from e


def _text(name: str, v: Any) -> str:
    """``v`` if it is a str, else :class:`ScenarioError` naming the argument."""
    if not isinstance(v, str):
        raise ScenarioError(f"{name}: expected a string, got {type(v).__name__} {v!r}", name)
    return v


def _count(name: str, v: Any, lo: int, hi: int = 2**64 - 1) -> int:
    """An integer argument in [lo, hi] (bool refused), else :class:`ScenarioError` naming it."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise ScenarioError(f"{name}: expected an integer, got {type(v).__name__} {v!r}", name)
    if not lo <= int(v) <= hi:
        raise ScenarioError(f"{name}: {int(v)} is outside [{lo}, {hi}]", name)
    return int(v)


def _shard(v: Any) -> Optional[Tuple[int, int]]:
    """``(i, n)`` or the CLI's ``"i/n"``, with 0 <= i < n."""
    if v is None:
        return None
    if isinstance(v, str):
        parts = v.split("/")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise ScenarioError(f"shard: {v!r} is not i/n (e.g. \"0/4\" or (0, 4))", "shard")
        v = (int(parts[0]), int(parts[1]))
    if not isinstance(v, (tuple, list)) or len(v) != 2:
        raise ScenarioError(f"shard: expected (i, n) or \"i/n\", got {v!r}", "shard")
    n = _count("shard", v[1], 1)
    i = _count("shard", v[0], 0)
    if i >= n:
        raise ScenarioError(f"shard: index {i} is not below the count {n} (0 <= i < n)", "shard")
    return (i, n)


def _as_scenario(s: ScenarioLike) -> Scenario:
    if isinstance(s, Scenario):
        return s
    if isinstance(s, dict):
        return Scenario.from_dict(s)
    if not isinstance(s, (str, os.PathLike)):
        raise ScenarioError(
            f"scenario: expected a Scenario, dict, path or bundled name, got {type(s).__name__}", "scenario"
        )
    path = os.fspath(s)
    if os.path.exists(path) or path.endswith(".yaml"):
        return Scenario.from_yaml(path)
    return Scenario.bundled(path)


def run(scenario: ScenarioLike) -> Dict[str, Any]:
    """Runs a scenario and its faultless twin; returns ``{"metrics", "extras", "init", "steps"}``.

    Metric names and units are docs/model.md §10.3's (``yaw_rate_1s_deg_s``, ``lat_dev_1s_m``, ...).
    Raises :class:`SimulationError` for a failed run.
    """
    sc = _as_scenario(scenario)
    out, _, _ = _evdyn.simulate(json.dumps(sc._data))
    return json.loads(out)


def simulate(scenario: ScenarioLike, rate_hz: float = 100.0, *, as_numpy: bool = False):
    """Time series of a run at ``rate_hz`` (must divide 1000).

    Returns a pandas DataFrame indexed by ``t_s``, the model time [s] (the fault onset is
    usually 0, the run starts at ``time.start_s``), with the run output (metrics, init,
    steps) in ``df.attrs["run"]``; with ``as_numpy=True`` a dict of numpy arrays (no copy)
    plus ``"run"``. The columns, every name ending in its unit (SI, degrees where named;
    axes ISO 8855: x forward, y left, yaw and steering positive to the left):

    - ``yaw_rate_deg_s`` yaw rate [deg/s]; ``ay_m_s2``, ``ax_m_s2`` lateral and longitudinal
      acceleration of the centre of gravity [m/s^2]; ``beta_deg`` side-slip angle [deg];
    - ``X_m``, ``Y_m`` position on the road [m], ``psi_deg`` heading [deg]; ``v_m_s`` speed [m/s];
    - ``delta_deg`` road-wheel and ``delta_H_deg`` steering-wheel angle [deg];
      ``roll_deg`` (right side down) and ``pitch_deg`` (nose down) [deg];
    - per wheel ``<w>`` in FL, FR, RL, RR: ``alpha_<w>_deg`` relaxed slip angle [deg]
      (positive gives a leftward force), ``kappa_<w>`` longitudinal slip [-],
      ``Fz_<w>_N`` load, ``Fx_<w>_N``, ``Fy_<w>_N`` tire forces in the wheel frame [N],
      ``omega_<w>_rad_s`` wheel spin [rad/s], ``Tm_<w>_Nm`` applied motor torque [N m].

    Raises :class:`ScenarioError` for bad input, :class:`SimulationError` for a failed run.
    """
    sc = _as_scenario(scenario)
    if isinstance(rate_hz, bool) or not isinstance(rate_hz, (int, float, np.integer, np.floating)):
        raise ScenarioError(f"rate_hz: expected a number, got {type(rate_hz).__name__} {rate_hz!r}", "rate_hz")
    out, cols, arrays = _evdyn.simulate(json.dumps(sc._data), rate_hz=float(rate_hz))
    result = json.loads(out)
    if as_numpy:
        d: Dict[str, Any] = dict(zip(cols, arrays))
        d["run"] = result
        return d
    import pandas as pd

    df = pd.DataFrame(dict(zip(cols, arrays))).set_index("t_s")
    df.attrs["run"] = result
    return df


def procedure(scenario: ScenarioLike, out_dir: Union[str, os.PathLike, None] = None) -> Dict[str, Any]:
    """Carries out a standard procedure of several runs (``maneuver.kind``: ``fmvss126``,
    ``step_steer`` or ``iso4138``; docs/model.md §15) and returns its result as a dict: the
    JSON ``evdyn run SCEN --json`` prints, keyed by the kind (``result["fmvss126"]`` holds
    ``fmvss126_A_deg``, ``runs`` and ``fmvss126_pass``), with the §15.6 metric names.

    ``result["table"]`` adds a pandas DataFrame: FMVSS 126's per-K runs indexed by ``K``
    (``A_K_deg``, ``swd_yaw_peak_deg_s``, ``swd_yrr_1s_pct``, ``swd_yrr_175s_pct``,
    ``swd_lat_disp_m``, ``swd_pass``), ISO 4138's steady states (``v_m_s``, ``ay_m_s2``,
    ``steer_deg``, ...); the step steer has none.

    With ``out_dir`` the runs are also written there as ``evdyn run SCEN --out DIR`` writes
    them: one MCAP file per run (``sis.mcap``, ``swd_K1.5.mcap`` .., ``step.mcap``,
    ``iso4138.mcap``; read them with :func:`read_run`, their metrics in ``attrs["metrics"]``)
    and ``procedure.json``. Raises :class:`ScenarioError` for a scenario without
    ``maneuver.kind``, :class:`SimulationError` for a failed run, ``OSError`` for a bad
    ``out_dir``.
    """
    sc = _as_scenario(scenario)
    out = _evdyn.procedure(json.dumps(sc._data), out_dir=None if out_dir is None else os.fspath(out_dir))
    result = json.loads(out)
    import pandas as pd

    if "fmvss126" in result:
        result["table"] = pd.DataFrame(result["fmvss126"]["runs"]).set_index("K")
    elif "iso4138" in result:
        result["table"] = pd.DataFrame(result["iso4138"]["points"])
    return result


def iso3888_gates(course: Any = "iso3888_2", body_width_m: float = 1.475) -> list:
    """The gates A, B, C of an ISO 3888 double lane change (docs/model.md §13.2) as
    ``(x_start, x_end, y_left, y_right)`` [m], computed by the core.

    ``course`` a name (``"iso3888_2"``, ``"iso3888_1"``): course coordinates, gate A entered
    at x = 0, for ``body_width_m``. ``course`` a scenario on an ISO path (``driver.path``):
    that course in the run frame (X = x + X_A0, X_A0 = v_ref (t_lc - t0) - L_A) for the
    scenario's ``vehicle.body_width_m`` (``body_width_m`` is then not used).
    """
    if isinstance(course, (Scenario, dict)):
        name, b, x_a0 = _evdyn.iso3888_course_of(json.dumps(_as_scenario(course)._data))
    else:
        name, b, x_a0 = _text("course", course), float(body_width_m), 0.0
    return [tuple(g) for g in _evdyn.iso3888_gates(name, b, x_a0)]


def bundled_scenarios() -> list:
    """Names of the bundled scenarios."""
    return list(_evdyn.bundled_names())


def metric_names() -> list:
    """The metric names of docs/model.md §10.3 in contract order."""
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


_BOOLS = {"true": True, "false": False, True: True, False: False, "": None, None: None}


def _typed(df):
    """One set of dtypes for every summary frame, by the column types of the Rust readers
    (``_evdyn.column_types``): text columns str, numbers float64 (NaN for an empty cell),
    flags (``unstable``, ``controllable``, ``*_pass``) True/False/None."""
    import pandas as pd

    for c, t in zip(df.columns, _evdyn.column_types([str(c) for c in df.columns])):
        if t == "text":
            df[c] = df[c].astype(object)
        elif t == "bool":
            df[c] = df[c].map(_BOOLS).astype(object)
        elif df[c].dtype != np.float64:
            df[c] = pd.to_numeric(df[c].replace("", np.nan), errors="coerce").astype(np.float64)
    return df


def _read_summary(path: str):
    import pandas as pd

    with open(path, encoding="utf-8") as f:
        names = f.readline().rstrip("\r\n").split(",")
    types = _evdyn.column_types(names)
    text = {n: str for n, t in zip(names, types) if t != "number"}
    empty = {n: [""] for n, t in zip(names, types) if t == "number"}
    df = pd.read_csv(path, dtype=text, keep_default_na=False, na_values=empty, **_exact_floats())
    return _typed(df)


def _frame(names, columns):
    import pandas as pd

    return _typed(pd.DataFrame({n: c for n, c in zip(names, columns)}, columns=list(names)))


def _study_args(axes, jobs, shard, zip, resume, **texts):
    """The arguments ``sweep`` and ``find_boundary`` share, checked: (axis texts, jobs,
    shard, zip as lists)."""
    if axes is not None and not isinstance(axes, dict):
        raise ScenarioError(
            f"axes: expected a dict of axis name to values (e.g. {{\"mu\": \"0.3..1.0\"}}), got {type(axes).__name__} {axes!r}",
            "axes",
        )
    ax = {_text("axes", k): _axis_text(v) for k, v in (axes or {}).items()}
    jobs = None if jobs is None else _count("jobs", jobs, 1, 4096)
    shard = _shard(shard)
    for name, v in texts.items():
        _text(name, v)
    if not isinstance(resume, bool):
        raise ScenarioError(f"resume: expected True or False, got {resume!r}", "resume")
    if zip is not None and (
        not isinstance(zip, (list, tuple)) or not all(isinstance(z, (list, tuple)) and all(isinstance(a, str) for a in z) for z in zip)
    ):
        raise ScenarioError(f"zip: expected a list of lists of axis names (e.g. [[\"mu\", \"speed\"]]), got {zip!r}", "zip")
    return ax, jobs, shard, [list(z) for z in (zip or [])]


@contextlib.contextmanager
def _out_dir(out_dir, prefix):
    """Yields (the output directory, whether it is the caller's): ``out_dir``, or a
    temporary directory removed afterwards."""
    import tempfile

    if out_dir is not None and not isinstance(out_dir, (str, os.PathLike)):
        raise ScenarioError(f"out_dir: expected a path, got {type(out_dir).__name__}", "out_dir")
    if out_dir is not None:
        yield os.fspath(out_dir), True
        return
    with tempfile.TemporaryDirectory(prefix=prefix) as tmp:
        yield os.path.join(tmp, "out"), False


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
    population: Optional[int] = None,
    integrator: str = "auto",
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

    ``population=N`` (the CLI's ``--population N``) runs every fault case with N drivers drawn
    from the documented reaction-time, preview and lag distributions (docs/populations.md); the
    per-case shares, Clopper-Pearson intervals and classes are in ``df.attrs["population"]``
    (see ``evdyn.population``).

    ``integrator="auto"`` (the default, as the CLI's) integrates a scenario that asks for RK4
    at 1 ms with RK45 at rtol 1e-9, atol 1e-10 (docs/model.md §11.2, 11.5: metrics within 1e-6
    of RK4, a row about 2x cheaper), falling back to RK4 for a run where RK45 would need more
    work than RK4; ``"scenario"`` runs the scenario's own integrator block.

    ``df.attrs["report"]`` holds the counts of this call: ``total`` rows, ``resumed`` (done by
    an earlier call, with ``resume=True``), ``finished``, and among those finished now
    ``failed`` and ``infeasible``; ``failed_before`` and ``infeasible_before`` count the
    resumed rows.
    """
    sc = _as_scenario(scenario)
    _text("integrator", integrator)
    ax, jobs, shard, zip = _study_args(axes, jobs, shard, zip, resume, record=record, format=format, encoding=encoding)
    samples = None if samples is None else _count("samples", samples, 1)
    population = None if population is None else _count("population", population, 1)
    seed = _count("seed", seed, 0)
    _text("summary_format", summary_format)
    with _out_dir(out_dir, "evdyn-sweep-") as (out, keep):
        report, names, columns = _evdyn.sweep(
            json.dumps(sc._data), ax, out_dir=out, zip=zip, samples=samples,
            seed=seed, shard=shard, jobs=jobs, record=record,
            format=format, encoding=encoding, summary_format=summary_format, resume=resume,
            population=population, integrator=integrator,
        )
        report = json.loads(report)
        if report["interrupted"]:
            raise KeyboardInterrupt("sweep interrupted")
        df = _frame(names, columns)
        df.attrs["report"] = report
        if population is not None:
            df.attrs["population"] = read_population(out)
        if keep:
            df.attrs["out_dir"] = out
        return df


def find_boundary(
    scenario: ScenarioLike,
    find: str,
    until: str,
    axes: Optional[Dict[str, Any]] = None,
    *,
    tol: Optional[float] = None,
    check: bool = False,
    jobs: Optional[int] = None,
    record: str = "summary",
    shard: Optional[Tuple[int, int]] = None,
    out_dir: Union[str, os.PathLike, None] = None,
    format: str = "mcap",
    encoding: str = "cdr",
    resume: bool = False,
    zip: Optional[list] = None,
    integrator: str = "auto",
):
    """Boundary search (``evdyn sweep --find FIND --until UNTIL``, docs/boundary.md): for every
    combination of ``axes``, bisects the axis of ``find`` (``"mu=0.2..1.0"``,
    ``"driver.reaction_s=0.2..2.0"``) for the value where the predicate ``until`` (e.g.
    ``"not unstable"``, ``"abs(lat_dev_max_m) < 1.0125"``, ``"controllable"``) stops holding,
    to ``tol`` (default: 1/1000 of the range). Returns the boundary table as a DataFrame (the
    columns of boundary.csv: the other axes, ``axis``, ``boundary``, ``bracket_lo``,
    ``bracket_hi``, ``holds_below``, ``runs``, ``status``); ``df.attrs["report"]`` holds the
    run counts. Every run is an ordinary summary row in ``out_dir`` (read it with
    ``read_sweep``). Bad predicates raise ScenarioError before anything runs. ``integrator``
    is that of :func:`sweep`.
    """
    import pandas as pd

    sc = _as_scenario(scenario)
    ax, jobs, shard, zip = _study_args(axes, jobs, shard, zip, resume, record=record, format=format, encoding=encoding)
    _text("find", find)
    _text("until", until)
    _text("integrator", integrator)
    if tol is not None and (isinstance(tol, bool) or not isinstance(tol, (int, float))):
        raise ScenarioError(f"tol: expected a number, got {tol!r}", "tol")
    if not isinstance(check, bool):
        raise ScenarioError(f"check: expected True or False, got {check!r}", "check")
    with _out_dir(out_dir, "evdyn-find-") as (out, keep):
        report = json.loads(
            _evdyn.find_boundary(
                json.dumps(sc._data), ax, find=find, until=until, out_dir=out,
                tol=None if tol is None else float(tol), check=check,
                zip=zip, shard=shard, jobs=jobs, record=record,
                format=format, encoding=encoding, resume=resume, integrator=integrator,
            )
        )
        if report["interrupted"]:
            raise KeyboardInterrupt("boundary search interrupted")
        df = pd.DataFrame(report.pop("boundaries"))
        df.attrs["report"] = report
        if keep:
            df.attrs["out_dir"] = out
        return df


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


def population(
    scenario: ScenarioLike,
    axes: Optional[Dict[str, Any]] = None,
    *,
    drivers: int,
    seed: int = 0,
    **kwargs,
):
    """Runs a driver population (``evdyn.sweep(..., population=drivers)``) and returns one row
    per fault case: its key columns (``fault``, ``wheels``, ``torque_nm``, the other axes), the
    counts ``drivers`` (runs with a verdict; failed runs count as not controllable),
    ``controllable``, ``failed``, ``infeasible``, the ``share``, its 95 % Clopper-Pearson
    interval ``ci95_lower``/``ci95_upper`` and the ISO 26262 ``class`` it supports (C1: lower
    bound >= 0.99, C2: >= 0.90, else C3; docs/populations.md). The summary of every run is in
    ``attrs["summary"]``. Other keyword arguments are ``sweep``'s."""
    df = sweep(scenario, axes, population=drivers, seed=seed, **kwargs)
    pop = df.attrs.pop("population")
    pop.attrs["summary"] = df
    return pop


def read_population(path: Union[str, os.PathLike]):
    """Loads ``population.csv`` of a population sweep directory (or the file itself) as a
    DataFrame (see ``evdyn.population``)."""
    import pandas as pd

    path = os.fspath(path)
    if os.path.isdir(path):
        path = os.path.join(path, "population.csv")
    counts = ("drivers", "controllable", "failed", "infeasible")
    shares = ("share", "ci95_lower", "ci95_upper")
    with open(path, encoding="utf-8") as f:
        names = f.readline().rstrip("\r\n").split(",")
    keys = [n for n in names if n not in counts + shares + ("class",)]
    # the fault-case key columns typed as the summary types them (text: fault, wheels,
    # mitigation, driver.path; numbers with empty cells as NaN: torque_nm, detect_s, ...)
    types = dict(zip(keys, _evdyn.column_types(keys)))
    text = {n: str for n, t in types.items() if t == "text"}
    text["class"] = str
    empty = {n: [""] for n, t in types.items() if t != "text"}
    empty.update({c: [""] for c in shares})
    df = pd.read_csv(path, dtype=text, keep_default_na=False, na_values=empty, **_exact_floats())
    for c in counts:
        df[c] = df[c].astype("int64")
    df.attrs["population_file"] = path
    return df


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


def report(
    path: Union[str, os.PathLike],
    *,
    out: Union[str, os.PathLike, None] = None,
    metric: str = "lat_dev_max_m",
    x: Optional[str] = None,
    y: Optional[str] = None,
    worst: int = 5,
) -> str:
    """Writes the self-contained HTML report of a sweep directory (``evdyn report``: the
    same code) to ``out`` (default ``<path>/report.html``) and returns its path. Raises
    :class:`ScenarioError` for a directory without a sweep or an unknown metric or axis."""
    return _evdyn.report(
        os.fspath(path),
        out=None if out is None else os.fspath(out),
        metric=metric,
        x=x,
        y=y,
        worst=worst,
    )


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
    DataFrame indexed by ``t_s`` [s] with the CSV column names (``yaw_rate_deg_s``, ``ay_m_s2``,
    ``X_m``, ``Fz_FL_N``, ...; the same in every format); for MCAP files the resolved
    scenario (``attrs["scenario"]``, a dict), the metrics and the status come along."""
    import pandas as pd

    path = os.fspath(path)
    if path.endswith(".csv"):
        df = pd.read_csv(path, **_exact_floats()).set_index("t_s")
        return df
    cols, arrays, scenario_yaml, metrics, status, error = _evdyn.read_run_mcap(path)
    df = pd.DataFrame(dict(zip(cols, arrays))).set_index("t_s")
    df.attrs["scenario"] = json.loads(_evdyn.normalize(scenario_yaml)) if scenario_yaml else None
    flags = ("unstable", "swd_pass")
    df.attrs["metrics"] = {k: (bool(v) if k in flags else (None if v != v else v)) for k, v in metrics}
    df.attrs["status"] = status
    df.attrs["error"] = error
    return df
