from typing import Any, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class EvdynError(Exception): ...
class SimulationError(EvdynError): ...

def normalize(text: str, *, path: Optional[str] = None) -> str:
    """Validates YAML/JSON scenario text; returns normalised JSON. Raises ScenarioError."""

def bundled(name: str) -> str:
    """A bundled scenario as normalised JSON."""

def bundled_names() -> List[str]: ...
def metric_names() -> List[str]: ...
def simulate(
    text: str, *, rate_hz: Optional[float] = None
) -> Tuple[str, List[str], List[npt.NDArray[np.float64]]]:
    """Runs a scenario: (run output JSON, column names, one array per column)."""
def sweep(
    scenario_json: str,
    axes: dict[str, str],
    *,
    out_dir: str,
    zip: List[List[str]] = ...,
    samples: Optional[int] = None,
    seed: int = 0,
    shard: Optional[Tuple[int, int]] = None,
    jobs: Optional[int] = None,
    record: str = "summary",
    format: str = "mcap",
    encoding: str = "cdr",
    summary_format: str = "csv",
    resume: bool = False,
    population: Optional[int] = None,
    integrator: str = "auto",
) -> Tuple[str, List[str], List[Any]]: ...
def find_boundary(
    scenario_json: str,
    axes: dict[str, str],
    *,
    find: str,
    until: str,
    out_dir: str,
    tol: Optional[float] = None,
    check: bool = False,
    zip: List[List[str]] = ...,
    shard: Optional[Tuple[int, int]] = None,
    jobs: Optional[int] = None,
    record: str = "summary",
    format: str = "mcap",
    encoding: str = "cdr",
    resume: bool = False,
    integrator: str = "auto",
) -> str: ...
def axes() -> List[Tuple[str, List[str], str, str, str]]: ...
def read_run_mcap(path: str) -> Tuple[List[str], List[npt.NDArray[np.float64]], str, List[Tuple[str, float]], str, str]: ...
def manifest_json(dir: str) -> str: ...
def report(
    dir: str,
    *,
    out: str | None = None,
    metric: str = "lat_dev_max_m",
    x: str | None = None,
    y: str | None = None,
    worst: int = 5,
) -> str: ...

def compare(base: str, new: str, *, tol: List[str] = ..., format: str = ...) -> str: ...
def procedure(text: str, *, out_dir: Optional[str] = None) -> str:
    """Runs a standard procedure (maneuver.kind); its result as JSON (`evdyn run --json`)."""
def iso3888_gates(course: str, body_width_m: float, x_a0_m: float) -> List[Tuple[float, float, float, float]]:
    """Gates A, B, C as (x_start, x_end, y_left, y_right) [m], x shifted by x_a0_m."""
def iso3888_course_of(text: str) -> Tuple[str, float, float]:
    """A scenario's ISO course: (name, body width [m], X_A0 [m])."""
