import os
from typing import Any, Dict, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

class EvdynError(Exception): ...
class SimulationError(EvdynError): ...

class ScenarioError(EvdynError, ValueError):
    field: str
    def __init__(self, message: str, field: str = "") -> None: ...

class Scenario:
    def __init__(self, data: Dict[str, Any]) -> None: ...
    @classmethod
    def from_yaml(cls, path: Union[str, os.PathLike[str]]) -> "Scenario": ...
    @classmethod
    def from_dict(cls, data: Dict[str, Any]) -> "Scenario": ...
    @classmethod
    def bundled(cls, name: str) -> "Scenario": ...
    def to_dict(self) -> Dict[str, Any]: ...
    def __getitem__(self, key: str) -> Any: ...
    def get(self, path: str) -> Any: ...
    def set(self, path: str, value: Any) -> "Scenario": ...

ScenarioLike = Union[Scenario, str, os.PathLike[str], Dict[str, Any]]

def run(scenario: ScenarioLike) -> Dict[str, Any]:
    """Runs a scenario and its faultless twin: metrics (docs/model.md §10.3), extras, init, steps."""

def simulate(scenario: ScenarioLike, rate_hz: float = 100.0, *, as_numpy: bool = False) -> Any:
    """Time series at rate_hz [Hz]: a pandas DataFrame indexed by t [s], or a dict of numpy arrays."""

def procedure(scenario: ScenarioLike, out_dir: Union[str, os.PathLike[str], None] = None) -> Dict[str, Any]:
    """A standard procedure (maneuver.kind, docs/model.md §15): the `evdyn run --json` result as a
    dict; result["table"] is a pandas DataFrame of FMVSS 126's per-K runs (indexed by K) or of
    ISO 4138's steady states. With out_dir its runs are written there as MCAP files plus
    procedure.json."""

def iso3888_gates(
    course: Union[str, Scenario, Dict[str, Any]] = "iso3888_2", body_width_m: float = 1.475
) -> list[tuple[float, float, float, float]]:
    """ISO 3888 gates A, B, C as (x_start, x_end, y_left, y_right) [m] (docs/model.md §13.2): for
    a course name in course coordinates (gate A entered at x = 0); for a scenario on an ISO path
    that course in its run frame (X = x + X_A0, its body width)."""

def bundled_scenarios() -> list[str]: ...
def metric_names() -> list[str]: ...

def sweep(
    scenario: ScenarioLike,
    axes: Dict[str, Any] | None = None,
    *,
    jobs: int | None = None,
    record: str = "summary",
    samples: int | None = None,
    seed: int = 0,
    shard: tuple[int, int] | None = None,
    out_dir: str | os.PathLike[str] | None = None,
    format: str = "mcap",
    encoding: str = "cdr",
    resume: bool = False,
    zip: list[list[str]] | None = None,
    summary_format: str = "csv",
    population: int | None = None,
    integrator: str = "auto",
) -> Any:
    """Runs a sweep (CLI grammar, rows and determinism); returns the summary DataFrame."""

def find_boundary(
    scenario: ScenarioLike,
    find: str,
    until: str,
    axes: Dict[str, Any] | None = None,
    *,
    tol: float | None = None,
    check: bool = False,
    jobs: int | None = None,
    record: str = "summary",
    shard: tuple[int, int] | None = None,
    out_dir: str | os.PathLike[str] | None = None,
    format: str = "mcap",
    encoding: str = "cdr",
    resume: bool = False,
    zip: list[list[str]] | None = None,
    integrator: str = "auto",
) -> Any:
    """Boundary search (docs/boundary.md); returns the boundary table as a DataFrame."""

def population(
    scenario: ScenarioLike,
    axes: Dict[str, Any] | None = None,
    *,
    drivers: int,
    seed: int = 0,
    **kwargs: Any,
) -> Any:
    """Runs a driver population; returns the controllable share per fault case."""

def read_population(path: str | os.PathLike[str]) -> Any:
    """Loads population.csv of a population sweep as a DataFrame."""

def axes() -> list[dict[str, Any]]:
    """The built-in sweep axes (name, aliases, unit, help, level)."""

def read_sweep(path: str | os.PathLike[str]) -> Any:
    """A sweep directory's summary DataFrame, manifest in attrs["manifest"]."""

def report(
    path: str | os.PathLike[str],
    *,
    out: str | os.PathLike[str] | None = None,
    metric: str = "lat_dev_max_m",
    x: str | None = None,
    y: str | None = None,
    worst: int = 5,
) -> str:
    """Writes the sweep's HTML report (evdyn report); returns its path."""

def read_run(path: str | os.PathLike[str]) -> Any:
    """One run's time series (.mcap or .csv) as a DataFrame indexed by t [s]."""

def compare(
    base: str | os.PathLike[str],
    new: str | os.PathLike[str],
    tol: Dict[str, Any] | None = None,
    *,
    format: str = "dict",
) -> Any:
    """Compares two sweeps by run id (as `evdyn compare`): a dict, or the text/markdown/json/junit form."""
