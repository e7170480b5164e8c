from typing import Any, Dict

def sweep(client: Any, scenario: Any, axes: Dict[str, Any] | None = None, *, shards: int | None = None, **options: Any) -> Any:
    """The sweep as `shards` dask tasks; one summary DataFrame equal to the local sweep's."""
