"""The space of a study: dotted-path fields of the run spec, the values each takes, and the points drawn
from it, on a grid or at random (seeded), or by a TPE sampler (`tpe`).

A field's values are a list (any JSON values the spec accepts there) or a range
`{"log": [lo, hi], "points": n}` (n values evenly spaced in log10, lo and hi included, `numpy.geomspace`)
or `{"linear": [lo, hi], "points": n}` (`numpy.linspace`). A grid is every combination (itertools'
product, the first field varying slowest); random sampling draws `count` points, each field on its own:
a list value uniformly, a log range log-uniformly in [lo, hi], a linear range uniformly, from
`numpy.random.default_rng(seed)`. A tuning's space (`TuningSpace`) lists scalars only, and a range there
may leave out `points` (the whole interval). A point is `{path: value}`; `apply` writes it into a spec.

Every error is a `StudyError` whose `loc` names the request field it is about (`("grid", "weights.q1")`,
`("space", "weights.q1")`, `("conditions", 1, "noise", "std")`, `("max_points",)`), so the service answers
422 with that field: the functions that check a space take the name of the request's field that holds it.
"""

from __future__ import annotations

import copy
import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    JsonValue,
    StrictBool,
    StrictFloat,
    StrictInt,
    StrictStr,
    TypeAdapter,
    ValidationError,
    model_validator,
)

from ilcrc.engine import EngineError, check_spec, default_weights
from ilcrc.engine.spec import Scheme

from ..validation import merged

__all__ = [
    "MAX_FIELDS",
    "MAX_LISTED",
    "MAX_RUNS",
    "SPACE",
    "Loc",
    "Range",
    "Sampling",
    "Space",
    "StudyError",
    "TuningRange",
    "TuningSpace",
    "TuningValues",
    "Values",
    "apply",
    "apply_condition",
    "check_space",
    "field_values",
    "points",
]

MAX_RUNS = 1000
"""The most runs one study may ask for: its points times its conditions (`max_points` is at most this)."""
MAX_FIELDS = 8
"""The most fields one space may sweep."""
MAX_LISTED = 200
"""The most values a space may list over all its fields (a range counts its two ends): each is checked by
the engine at submission (`check_space`, a few milliseconds apiece)."""
_DIGITS = 12
"""Range values are rounded to this many significant digits, so that a log range over decades gives
0.1, 1, 10 and not 9.999999999999998."""

Loc = tuple[str | int, ...]
Sampling = Literal["grid", "random"]
Path = Annotated[str, Field(pattern=r"^[a-z_][a-z0-9_]*(\.[a-z0-9_]+)*$", max_length=200)]
_Finite = Annotated[float, Field(allow_inf_nan=False)]
_Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class StudyError(ValueError):
    """A study request's space, point, condition or budget that cannot be; `loc` is the request field,
    `message` why."""

    def __init__(self, loc: Loc, message: str) -> None:
        super().__init__(f"{'.'.join(map(str, loc))}: {message}")
        self.loc = loc
        self.message = message


class Range(BaseModel):
    """`{"log": [lo, hi], "points": n}` or `{"linear": [lo, hi], "points": n}`."""

    model_config = ConfigDict(extra="forbid")

    log: tuple[_Positive, _Positive] | None = None
    linear: tuple[_Finite, _Finite] | None = None
    points: Annotated[int, Field(ge=1, le=MAX_RUNS)]

    @model_validator(mode="after")
    def _one_scale(self) -> Range:
        if (self.log is None) == (self.linear is None):
            raise ValueError('give exactly one of "log" and "linear"')
        return self

    def values(self) -> list[float]:
        """The `points` grid values from lo to hi."""
        if self.log is not None:
            grid = np.geomspace(*self.log, self.points)
        else:
            assert self.linear is not None  # the validator guarantees one of them
            grid = np.linspace(*self.linear, self.points)
        return [_rounded(v) for v in grid]

    def draw(self, rng: np.random.Generator) -> float:
        """One value: log-uniform in [lo, hi] for a log range, uniform for a linear one."""
        if self.log is not None:
            lo, hi = self.log
            return _rounded(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        assert self.linear is not None
        return _rounded(rng.uniform(*self.linear))

    def ends(self) -> list[float]:
        lo, hi = self.log if self.log is not None else self.linear  # type: ignore[misc]
        return [lo, hi]


Values = Annotated[list[JsonValue], Field(min_length=1, max_length=MAX_RUNS)] | Range
Space = Annotated[dict[Path, Values], Field(min_length=1, max_length=MAX_FIELDS)]


class TuningRange(Range):
    """A sweep's range; without `points` the whole interval, log-uniform or uniform."""

    points: Annotated[int, Field(ge=1, le=MAX_RUNS)] | None = None  # type: ignore[assignment]

    @model_validator(mode="after")
    def _ordered(self) -> TuningRange:
        lo, hi = self.ends()
        if lo > hi:
            raise ValueError(f"give [lo, hi] with lo <= hi, not [{lo:g}, {hi:g}]")
        return self


Choice = StrictBool | StrictInt | StrictFloat | StrictStr | None
"""A value of a listed field of a tuning (Optuna's categorical choices are scalars)."""
TuningValues = Annotated[list[Choice], Field(min_length=1, max_length=MAX_RUNS)] | TuningRange
TuningSpace = Annotated[dict[Path, TuningValues], Field(min_length=1, max_length=MAX_FIELDS)]
SPACE: TypeAdapter[dict[str, TuningValues]] = TypeAdapter(TuningSpace)


def _rounded(value: float) -> float:
    return float(f"{float(value):.{_DIGITS}g}")


def field_values(values: Values) -> list[Any]:
    """The values a grid takes for one field."""
    return values.values() if isinstance(values, Range) else list(values)


def points(
    space: Mapping[str, Values],
    *,
    sampling: Sampling,
    seed: int,
    max_points: int,
    conditions: int = 1,
    field: str,
) -> list[dict[str, Any]]:
    """The study's points (grid: every combination; random: `max_points // conditions` draws), each
    `{path: value}`; StudyError naming `field` (the space's) if points x conditions would exceed `max_points`."""
    if sampling == "random":
        count = max_points // conditions
        if count < 1:
            raise StudyError(("max_points",), f"{max_points} runs cannot hold one point under {conditions} conditions")
        rng = np.random.default_rng(seed)
        return [{path: _draw(values, rng) for path, values in space.items()} for _ in range(count)]
    grids = {path: field_values(values) for path, values in space.items()}
    total = math.prod(len(v) for v in grids.values()) * conditions
    if total > max_points:
        sizes = " x ".join(str(len(v)) for v in grids.values())
        raise StudyError(
            (field,), f"{sizes} values x {conditions} condition(s) = {total} runs, more than max_points = {max_points}"
        )
    return [dict(zip(grids, combo, strict=True)) for combo in itertools.product(*grids.values())]


def _draw(values: Values, rng: np.random.Generator) -> Any:
    if isinstance(values, Range):
        return values.draw(rng)
    return values[int(rng.integers(len(values)))]


def apply(spec: Mapping[str, Any], point: Mapping[str, Any], *, field: str = "space") -> dict[str, Any]:
    """A copy of `spec` with each `path: value` of `point` written in (missing objects created; a
    missing `weights` object starts from the run's weights, else the variant's defaults, since the
    engine needs q1, q2 and r together). StudyError naming `field.path` if a path crosses a non-object."""
    out = copy.deepcopy(dict(spec))
    for path, value in point.items():
        parts = path.split(".")
        node = out
        for depth, key in enumerate(parts[:-1]):
            child = node.get(key)
            if child is None:
                child = node[key] = _default_object(out, parts[: depth + 1])
            if not isinstance(child, dict):
                raise StudyError((field, path), f"{'.'.join(parts[: depth + 1])} is not an object in the spec")
            node = child
        node[parts[-1]] = copy.deepcopy(value)
    return out


def _default_object(spec: dict[str, Any], parts: Sequence[str]) -> dict[str, Any]:
    if parts[-1] != "weights":
        return {}
    if len(parts) > 1 and isinstance(spec.get("weights"), dict):
        return copy.deepcopy(spec["weights"])
    try:
        scheme = Scheme.model_validate(spec.get("scheme"))
        return default_weights(scheme).model_dump()
    except (ValidationError, EngineError):
        return {}  # the spec's own check names the scheme


def check_space(
    spec: Mapping[str, Any],
    space: Mapping[str, Values | TuningValues],
    conditions: Sequence[Mapping[str, Any]],
    *,
    field: str,
) -> None:
    """Check every value of every field, and every condition, against the engine's `check_spec`: each
    field's list values and range ends in turn, the other fields at their first value (so the cost is
    the sum of the fields' values, not their product, at most `MAX_LISTED`); StudyError naming the field
    (`spec.*` for the base spec, `<field>.<path>` for the request's `field` holding the space,
    `conditions.<i>.*`, `<field>` for too many values)."""
    listed = sum(len(_candidates(values)) for values in space.values())
    if listed > MAX_LISTED:
        raise StudyError((field,), f"{listed} values listed, more than {MAX_LISTED}: give long series as ranges")
    _check(dict(spec), ("spec",), {})
    first = {path: _candidates(values)[0] for path, values in space.items()}
    for path, values in space.items():
        for value in _candidates(values):
            point = {**first, path: value}
            owners = {p: (field, p) for p in point}
            _check(apply(spec, point, field=field), (field, path), owners, value=point, swept=True)
    for i, condition in enumerate(conditions):
        _check(apply_condition(apply(spec, first, field=field), condition), ("conditions", i), {})


def apply_condition(spec: Mapping[str, Any], condition: Mapping[str, Any]) -> dict[str, Any]:
    """`spec` with a condition (a partial spec) merged in, objects recursively; the condition wins."""
    return merged(dict(spec), dict(condition))


def _candidates(values: Values | TuningValues) -> list[Any]:
    return values.ends() if isinstance(values, Range) else list(values)


def _check(
    spec: dict[str, Any],
    where: Loc,
    owners: Mapping[str, Loc],
    *,
    value: Mapping[str, Any] | None = None,
    swept: bool = False,
) -> None:
    """check_spec(spec); a failure is blamed on the swept field it lies under (`owners`, its value from
    `value` quoted), else on `where` (`swept`: a swept value broke another field, so still `where` itself)."""
    try:
        check_spec(spec)
    except EngineError as exc:
        loc = tuple(p for p in exc.field.split(".") if p)
        raise _blame(where, owners, loc, exc.message, value, swept=swept) from None
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        raise _blame(where, owners, tuple(err["loc"]), err["msg"], value, swept=swept) from None


def _blame(
    where: Loc, owners: Mapping[str, Loc], loc: Loc, message: str, value: Mapping[str, Any] | None, *, swept: bool
) -> StudyError:
    text = ".".join(map(str, loc))
    for path, owner in owners.items():
        if text == path or text.startswith(path + "."):  # below it: a branch of a union (a list or a number)
            return StudyError(owner, f"{message} (value {(value or {}).get(path)!r})")
    if swept:  # the swept value broke another field (a consistency check): still this field's
        return StudyError(where, f"{text}: {message}" if text else message)
    return StudyError((*where, *loc), message)
