"""The API's wire format (pydantic): request bodies and public views of a run, a sweep and a tuning."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Generic, Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field, GetJsonSchemaHandler, StringConstraints
from pydantic.json_schema import JsonSchemaValue
from pydantic_core import CoreSchema

from ilcrc.engine import LIMITS, RunSpec

from .studies.scores import TARGET, Metric, Objective
from .studies.space import MAX_RUNS, Sampling, Space, TuningSpace

__all__ = [
    "DesignRequest",
    "FamilyView",
    "MeasuredCreate",
    "MeasuredFinish",
    "MeasuredTrial",
    "Origin",
    "Page",
    "Progress",
    "RunClone",
    "RunCreate",
    "RunFacets",
    "RunPublic",
    "RunSet",
    "RunUpdate",
    "RunsPublic",
    "SchemeView",
    "SortKey",
    "StudyPublic",
    "Summary",
    "SweepCreate",
    "SweepPoint",
    "SweepPublic",
    "SweepRunScore",
    "SweepsPublic",
    "TuningCreate",
    "TuningEvaluationView",
    "TuningPublic",
    "TuningRunScore",
    "TuningsPublic",
]

Name = Annotated[str, StringConstraints(max_length=200)]
Tag = Annotated[str, StringConstraints(min_length=1, max_length=100, strip_whitespace=True)]
Tags = Annotated[list[Tag], Field(max_length=50)]
Notes = Annotated[str, StringConstraints(max_length=20_000)]
SortKey = Literal[
    "id", "-id", "created_at", "-created_at", "name", "-name", "status", "-status", "scheme", "-scheme",
    "condition", "-condition", "final_mse", "-final_mse", "min_mse", "-min_mse", "mean_effort", "-mean_effort",
]  # fmt: skip
Origin = Literal["single", "sweep", "tuning", "study"]


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _AsRunSpec:
    """Documents a field with the engine's `RunSpec` schema, whatever the field's own type."""

    def __get_pydantic_json_schema__(self, _schema: CoreSchema, handler: GetJsonSchemaHandler) -> JsonSchemaValue:
        return handler(RunSpec.__pydantic_core_schema__)


SpecBody = Annotated[dict[str, Any], _AsRunSpec()]
"""A spec as the client sent it, documented by the engine's own schema (so `{}`, which lacks the `scheme`, does
not fit it) and parsed once by the engine in the route (`validation.prepared`, which also makes the consistency
checks a schema cannot say, such as a reference N samples long)."""


class RunCreate(_Body):
    """POST /api/runs: the spec (validated by the engine) and optional labels."""

    spec: SpecBody
    name: Name | None = None
    tags: Tags = []
    notes: Notes = ""


class RunUpdate(_Body):
    """PATCH /api/runs/{id}: only the given fields change."""

    name: Name | None = None
    tags: Tags | None = None
    notes: Notes | None = None


class RunClone(_Body):
    """POST /api/runs/{id}/clone: a partial spec merged into the old one, and optional labels."""

    name: Name | None = None
    tags: Tags | None = None
    overrides: dict[str, Any] = {}


class MeasuredCreate(_Body):
    """POST /api/runs/{id}/measured: a measured run streamed by a bridge, `trials` expected."""

    trials: Annotated[int, Field(ge=1, le=LIMITS["trials"])]
    name: Name | None = None
    tags: Tags = []
    notes: Notes = ""
    source: Annotated[dict[str, Any], Field(max_length=20)] = {}
    """What streams it (the bridge's version, address, rules): stored with the run's measurement."""


class MeasuredTrial(_Body):
    """PUT /api/runs/{id}/measured/trials/{k}: per axis `y` and `u` (and optionally `r`, `e`), each the base64 of
    its little-endian float64 values, N rows of its channels (C order); the bridge's counts for the trial."""

    axes: Annotated[dict[str, dict[str, Annotated[str, StringConstraints(max_length=2_000_000)]]], Field(max_length=8)]
    rig_trial: Annotated[int, Field(ge=0)] | None = None
    lost: Annotated[int, Field(ge=0)] = 0
    held: Annotated[int, Field(ge=0)] = 0
    repeated: Annotated[int, Field(ge=0)] = 0


class MeasuredFinish(_Body):
    """POST /api/runs/{id}/measured/finish."""

    ended: Annotated[str, StringConstraints(min_length=1, max_length=500)]


class DesignRequest(_Body):
    """POST /api/designs."""

    spec: dict[str, Any]


class Progress(BaseModel):
    trial: int
    trials: int


class Summary(BaseModel):
    first_mse: float
    final_mse: float
    min_mse: float
    mean_effort: float
    saturated_fraction: float | None = None
    """With rig saturation: the largest fraction of a trial at which the drive clipped (over 0.5: most of it)."""


class SchemeView(BaseModel):
    mode: str
    models: int
    error_path: str


class FamilyView(BaseModel):
    """The scheme of a run of a classical baseline family (engine.baselines)."""

    family: str
    mode: str


class RunPublic(BaseModel):
    """A run as the API shows it (docs/api.md)."""

    id: int
    name: str
    tags: list[str]
    notes: str
    status: Literal["queued", "running", "done", "failed", "cancelled"]
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None
    scheme: SchemeView | FamilyView
    condition: str
    spec: dict[str, Any]
    engine_version: str
    error: str | None
    progress: Progress
    summary: Summary | None
    kind: Literal["simulated", "measured"] = "simulated"
    """Where the trials come from: the engine's simulation, or a rig (docs/api.md, "Measured runs")."""
    design_run_id: int | None = None
    """A measured run's design run (null for a simulated run, or once that run is deleted)."""
    measurement: dict[str, Any] | None = None
    """A measured run's source, rules, per-trial counts (lost, held, repeated) and why it ended."""


Item = TypeVar("Item", bound=BaseModel)


class Page(BaseModel, Generic[Item]):
    """A page of a list, newest first, and how many there are in all."""

    data: list[Item]
    count: int


class RunsPublic(Page[RunPublic]):
    pass  # the API's own name for the page


class RunSet(BaseModel):
    """Runs that belong together (GET /api/runs/newest: the newest of each scheme), in id order."""

    data: list[RunPublic]


class TagCount(BaseModel):
    tag: str
    count: int


class ConditionCount(BaseModel):
    condition: str
    count: int


class RunFacets(BaseModel):
    """GET /api/runs/facets: every run counted, and every tag and condition with the runs that carry it."""

    total: int
    tags: list[TagCount]
    conditions: list[ConditionCount]


Condition = dict[str, Any]


class SweepCreate(_Body):
    """POST /api/sweeps: a base spec, the space of swept fields, how to sample it, and what to score."""

    spec: dict[str, Any]
    grid: Space
    sampling: Sampling = "grid"
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    max_points: Annotated[int, Field(ge=1, le=MAX_RUNS)] = 500
    conditions: Annotated[list[Condition], Field(max_length=10)] = []
    target: Annotated[float, Field(gt=0, lt=1)] = TARGET
    objective: Objective = "final_mse"
    budget: dict[Metric, Annotated[float, Field(allow_inf_nan=False)]] = {}
    name: Name | None = None
    tags: Tags = []


class SweepRunScore(BaseModel):
    """One run of a point: its condition (index into `conditions`), status and metrics."""

    condition: int
    run_id: int | None
    status: str
    first_mse: float | None
    final_mse: float | None
    trials_to_target: int | None
    mean_effort: float | None
    slowest_mode: float | None
    error: str | None


class SweepPoint(BaseModel):
    """A point: its params, and its score, the worst case over its runs (`runs`, one per condition)."""

    index: int
    params: dict[str, Any]
    run_id: int | None
    status: str
    first_mse: float | None
    final_mse: float | None
    trials_to_target: int | None
    mean_effort: float | None
    slowest_mode: float | None
    stable: bool | None
    diverged: bool | None
    error: str | None
    runs: list[SweepRunScore]


class StudyPublic(BaseModel):
    """What a sweep and a tuning show alike: who, when, the fields studied, the request and the progress."""

    id: int
    name: str
    tags: list[str]
    status: Literal["running", "done", "cancelled"]
    created_at: datetime
    finished_at: datetime | None
    fields: list[str]
    request: dict[str, Any]
    progress: dict[str, int]


class SweepPublic(StudyPublic):
    """A sweep as the API shows it (docs/api.md); `points` and `best` only from GET /api/sweeps/{id}."""

    points: list[SweepPoint] | None = None
    best: SweepPoint | None = None


class SweepsPublic(Page[SweepPublic]):
    pass  # the API's own name for the page


MAX_EVALUATIONS = 200
"""The most evaluations one tuning may ask for (and evaluations x conditions at most `MAX_RUNS` runs)."""
_Weight = Annotated[float, Field(allow_inf_nan=False)]


class TuningCreate(_Body):
    """POST /api/tunings: a base spec, the space to search, what to minimise and under which constraints
    (`studies.objective`), how many evaluations, and the sampler's seed."""

    spec: dict[str, Any]
    space: TuningSpace
    objective: Objective | Annotated[dict[Metric, _Weight], Field(min_length=1)] = "final_mse"
    scored_on: Annotated[int, Field(ge=0)] | None = None
    budget: dict[Metric, _Weight] = {}
    conditions: Annotated[list[Condition], Field(max_length=10)] = []
    target: Annotated[float, Field(gt=0, lt=1)] = TARGET
    evaluations: Annotated[int, Field(ge=1, le=MAX_EVALUATIONS)] = 40
    startup: Annotated[int, Field(ge=1, le=MAX_EVALUATIONS)] = 10
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    name: Name | None = None
    tags: Tags = []


class TuningRunScore(SweepRunScore):
    """One run of an evaluation (its condition, status and metrics, and its first trial's MSE)."""

    first_mse: float | None


class TuningEvaluationView(BaseModel):
    """An evaluation: its params, runs (one per condition), worst-case metrics, and what Optuna was told
    (`state` complete | fail, None while open; `value`, `feasible`, `error`)."""

    number: int
    params: dict[str, Any]
    run_ids: list[int | None]
    status: str
    state: str | None
    value: float | None
    feasible: bool | None
    error: str | None
    final_mse: float | None
    trials_to_target: int | None
    mean_effort: float | None
    slowest_mode: float | None
    stable: bool | None
    diverged: bool | None
    runs: list[TuningRunScore]


class TuningPublic(StudyPublic):
    """A tuning as the API shows it (docs/api.md); `evaluations`, `best` and `best_so_far` only from
    GET /api/tunings/{id}."""

    parallel: int
    study: str
    evaluations: list[TuningEvaluationView] | None = None
    best: TuningEvaluationView | None = None
    best_so_far: list[float | None] | None = None


class TuningsPublic(Page[TuningPublic]):
    pass  # the API's own name for the page
