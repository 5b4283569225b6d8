"""The API's wire format (pydantic): request bodies and public views of a run."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StringConstraints

__all__ = [
    "DesignRequest",
    "FamilyView",
    "Progress",
    "RunClone",
    "RunCreate",
    "RunPublic",
    "RunUpdate",
    "RunsPublic",
    "SchemeView",
    "SortKey",
    "Summary",
]

Name = Annotated[str, StringConstraints(max_length=200)]
Tag = Annotated[str, StringConstraints(min_length=1, max_length=100, strip_whitespace=True)]
Tags = Annotated[list[Tag], Field(max_length=50)]
Notes = Annotated[str, StringConstraints(max_length=20_000)]
SortKey = Literal["created_at", "-created_at", "name", "-name", "final_mse", "-final_mse", "status", "-status"]


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RunCreate(_Body):
    """POST /api/runs: the spec (validated by the engine) and optional labels."""

    spec: dict[str, Any]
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
    spec: dict[str, Any]
    engine_version: str
    error: str | None
    progress: Progress
    summary: Summary | None


class RunsPublic(BaseModel):
    data: list[RunPublic]
    count: int
