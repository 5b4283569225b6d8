"""The API's routers, one module per resource."""

from . import designs, meta, run_data, run_events, runs

__all__ = ["designs", "meta", "run_data", "run_events", "runs"]
