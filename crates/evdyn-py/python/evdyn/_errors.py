"""Exception classes. ``EvdynError`` and ``SimulationError`` come from the Rust module;
``ScenarioError`` is also a ``ValueError`` and carries the offending ``field``."""

from evdyn._evdyn import EvdynError, SimulationError


class ScenarioError(EvdynError, ValueError):
    """Invalid scenario input. ``str(err)`` is ``file:line:col: field: reason``."""

    def __init__(self, message: str, field: str = "") -> None:
        super().__init__(message)
        self.field = field


__all__ = ["EvdynError", "ScenarioError", "SimulationError"]
