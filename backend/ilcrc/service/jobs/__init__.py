"""Running specs outside the event loop: the executor interface, the local process pool, the worker,
and the pool of design analyses."""

from .analysis_pool import AnalysisPool
from .executor import Executor, JobCancelled, JobDone, JobEvent, JobFailed, JobProgress, JobStarted, Priority
from .pool import ProcessPool

__all__ = [
    "AnalysisPool",
    "Executor",
    "JobCancelled",
    "JobDone",
    "JobEvent",
    "JobFailed",
    "JobProgress",
    "JobStarted",
    "Priority",
    "ProcessPool",
]
