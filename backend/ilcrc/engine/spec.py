"""The run specification (the wire format of `ilcrc run`, the REST API and the dashboard).

Validated with pydantic: unknown fields, wrong types, non-finite numbers, non-positive weights,
a scheme no registered structure takes (rc, models 1, previous) and sizes beyond LIMITS are rejected with a
message that names the field.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializeAsAny,
    ValidationInfo,
    ValidatorFunctionWrapHandler,
    WrapValidator,
    field_validator,
    model_validator,
)

from .baselines import LearningSpec, family_of
from .baselines import registered as registered_families
from .errors import SpecError
from .python_control import is_system, plant_spec_of
from .rig.effects import RigSpec
from .structures import registered, structure_of

__all__ = [
    "AXIS_FIELDS",
    "LIMITS",
    "SPEC_VERSION",
    "AxisSpec",
    "BaselineScheme",
    "DisturbanceSpec",
    "ErrorPath",
    "InternalModelSpec",
    "NoiseSpec",
    "ObserverWeights",
    "PlantSpec",
    "RunSpec",
    "Scheme",
    "TruePlantSpec",
    "Weights",
    "parse_spec",
    "stored_spec",
]

SPEC_VERSION = 1
"""The format of `RunSpec.given` (and `RunSpec.normalised`): stored beside a spec, so that a store tells a spec
this engine wrote from a user's raw one (no version: what every run stored before) or one a newer engine wrote
(`stored_spec`)."""

LIMITS = {
    "trials": 1000,
    "samples": 2000,
    "axes": 3,
    "plant_order": 20,
    "channels": 4,
}
"""Largest accepted sizes: trials per run, samples N per trial, axes, plant states, plant inputs/outputs."""

Finite = Annotated[float, Field(allow_inf_nan=False)]
PositiveWeight = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Weight = PositiveWeight | Annotated[list[PositiveWeight], Field(min_length=1)]
ComplexPair = Annotated[list[Finite], Field(min_length=2, max_length=2)]
"""A complex number as [re, im] (JSON has no complex type)."""


ErrorPath = Literal["current", "previous"]
"""D_w = 1 (current-error feedback) or D_w = 0 (previous-error feedforward) of eq. (24)."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class Scheme(_Model):
    """The three choices of the paper's comparison (docs/design.md, section 1.7); a (mode, models) is valid when a
    structure is registered for it (`structures`), an error_path when that structure takes it."""

    mode: Annotated[str, Field(json_schema_extra=lambda schema: schema.update(enum=_modes()))]
    models: Annotated[int, Field(json_schema_extra=lambda schema: schema.update(enum=_models(None)))]
    error_path: ErrorPath

    @field_validator("mode")
    @classmethod
    def _registered_mode(cls, mode: str) -> str:
        if mode not in _modes():
            raise ValueError(f"Input should be {_either(_modes())}")
        return mode

    @field_validator("models")
    @classmethod
    def _registered_models(cls, models: int, info: ValidationInfo) -> int:
        allowed = _models(info.data.get("mode"))
        if models not in allowed:
            raise ValueError(f"Input should be {_either(allowed)}")
        return models

    @model_validator(mode="after")
    def _possible(self) -> Scheme:
        structure = structure_of(self.mode, self.models)
        if self.error_path not in structure.error_paths:
            raise ValueError(
                f"{self.mode} with models = {self.models} is {structure.title} of Section {structure.section}: "
                f"error_path must be {_either(structure.error_paths)}"
            )
        return self

    @property
    def key(self) -> str:
        return f"{self.mode}-{self.models}-{self.error_path}"


def _modes() -> list[str]:
    return list(dict.fromkeys(s.mode for s in registered()))


def _models(mode: str | None) -> list[int]:
    """The numbers of internal models registered for `mode` (for any mode when None)."""
    return sorted({s.models for s in registered() if mode is None or s.mode == mode})


def _either(values: Sequence[object]) -> str:
    return " or ".join(repr(v) for v in values)


def _families() -> list[str]:
    return [family.name for family in registered_families()]


class BaselineScheme(_Model):
    """A classical family beside the paper's (`baselines`): its mode is the family's (ILC families run with
    reset, the plug-in RC without)."""

    family: Annotated[str, Field(json_schema_extra=lambda schema: schema.update(enum=_families()))]
    mode: Literal["ilc", "rc"] | None = None

    @field_validator("family")
    @classmethod
    def _registered_family(cls, family: str) -> str:
        if family not in _families():
            raise ValueError(f"Input should be {_either(_families())}")
        return family

    @model_validator(mode="after")
    def _mode_of_family(self) -> BaselineScheme:
        mode = family_of(self.family).mode
        if self.mode is None:
            object.__setattr__(self, "mode", mode)
        elif self.mode != mode:
            raise ValueError(f"family {self.family} is mode {mode!r}, not {self.mode!r}")
        return self

    @property
    def key(self) -> str:
        return self.family


def _learning_of(family: str, value: Any) -> LearningSpec:
    """`value` (a dict, or None for the defaults) validated as `family`'s parameters."""
    model = family_of(family).learning
    return model() if value is None else model.model_validate(value)


def _scheme_of_family(value: Any, _handler: ValidatorFunctionWrapHandler) -> Scheme | BaselineScheme:
    """`"family"` picks the scheme's model: the paper's (`"internal-model"`, the default, dropped so that its
    spec reads as before) or a registered baseline family (`baselines`). Each model reports its own errors,
    under "scheme" as before."""
    if isinstance(value, BaselineScheme):
        return value
    if isinstance(value, dict) and "family" in value:
        family = value["family"]
        if family in _families():
            return BaselineScheme.model_validate(value)
        if family != "internal-model":
            raise ValueError(f"family should be 'internal-model' or {_either(_families())}")
        value = {k: v for k, v in value.items() if k != "family"}
    return Scheme.model_validate(value)


AnyScheme = Annotated[Scheme | BaselineScheme, WrapValidator(_scheme_of_family)]


class InternalModelSpec(_Model):
    """The band-limited internal model: the DC term and the first `harmonics` harmonics of the period instead of
    the N-tap delay line (docs/design.md, section 2.1); 2 harmonics + 1 states per channel."""

    harmonics: Annotated[int, Field(ge=0)]


class Weights(_Model):
    """LQR weights of cost (32): Q1 = q1 I (internal model), Q2 = q2 I (plant), R = r I; lists give diagonals."""

    q1: Weight
    q2: Weight
    r: Weight


class ObserverWeights(_Model):
    """Weights of the dual (observer) LQR designs: Qo1, Qo2 on states, Ro on the outputs."""

    qo1: Weight = 1.0
    qo2: Weight = 1.0
    ro: Weight = 1.0


class PlantSpec(_Model):
    """One of: discrete `num`/`den`; continuous `zeros`/`poles`/`gain` (ZOH); state-space `a`,`b`,`c`,`d`.

    From Python, a `control.TransferFunction` or `control.StateSpace` may stand for it, alone when discrete
    or as {"system": sys, "dt": dt}; it is converted to one of these forms on the way in
    (`python_control.plant_spec_of`), so the stored spec is what the user could have typed.
    """

    dt: PositiveWeight
    num: list[Finite] | None = None
    den: list[Finite] | None = None
    zeros: list[Finite | ComplexPair] | None = None
    poles: list[Finite | ComplexPair] | None = None
    gain: Finite | None = None
    a: list[list[Finite]] | None = None
    b: list[list[Finite]] | None = None
    c: list[list[Finite]] | None = None
    d: list[list[Finite]] | None = None

    @model_validator(mode="before")
    @classmethod
    def _from_python_control(cls, data: Any) -> Any:
        system, dt = data, None
        if isinstance(data, dict) and "system" in data:
            extra = sorted(set(data) - {"system", "dt"})
            if extra:
                raise ValueError(f"a plant given as a system takes only system and dt, not {', '.join(extra)}")
            system, dt = data["system"], data.get("dt")
            if not is_system(system):
                raise ValueError(f"system must be a control.TransferFunction or control.StateSpace, got {system!r}")
        if not is_system(system):
            return data
        return plant_spec_of(system, dt)

    @model_validator(mode="after")
    def _one_form(self) -> PlantSpec:
        forms = {
            "tf": ("num", "den"),
            "zpk": ("zeros", "poles", "gain"),
            "ss": ("a", "b", "c", "d"),
        }
        given = [name for name, keys in forms.items() if any(getattr(self, k) is not None for k in keys)]
        if len(given) != 1:
            raise ValueError("give exactly one of num/den, zeros/poles/gain, or a/b/c/d")
        missing = [k for k in forms[given[0]] if getattr(self, k) is None]
        if missing:
            raise ValueError(f"missing {', '.join(missing)}")
        return self

    @property
    def form(self) -> str:
        if self.num is not None:
            return "tf"
        return "zpk" if self.poles is not None else "ss"


class NoiseSpec(_Model):
    """Gaussian measurement noise on y: standard deviation and seed (runs are reproducible)."""

    std: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0
    seed: Annotated[int, Field(ge=0)] = 0


class DisturbanceSpec(_Model):
    """Repeating input disturbance d(i) = amplitude sin(2 pi harmonic i / N + phase) + samples(i)."""

    amplitude: Finite = 0.0
    harmonic: Annotated[int, Field(ge=0)] = 1
    phase: Finite = 0.0
    samples: list[Finite] | None = None


class TruePlantSpec(_Model):
    """The plant that is simulated when it differs from the design model: C, D scaled by gain, poles by
    1 + pole_scale."""

    gain: PositiveWeight = 1.0
    pole_scale: Annotated[float, Field(gt=-1, allow_inf_nan=False)] = 0.0


Reference = list[Finite] | list[list[Finite]]


class AxisSpec(_Model):
    """What one axis may set; every field falls back to the run's, then to the gantry default."""

    plant: PlantSpec | None = None
    reference: Reference | None = None
    weights: Weights | None = None
    observer: ObserverWeights | None = None
    noise: NoiseSpec | None = None
    disturbance: DisturbanceSpec | None = None
    true_plant: TruePlantSpec | None = None
    rig: RigSpec | None = None


AXIS_FIELDS = tuple(AxisSpec.model_fields)


class RunSpec(AxisSpec):
    """A run: a scheme, `trials` trials, and either one axis (short form) or `axes` x, y, z."""

    scheme: AnyScheme
    trials: Annotated[int, Field(ge=1, le=LIMITS["trials"])] = 200
    samples: Annotated[int, Field(ge=10, le=LIMITS["samples"])] | None = None
    axes: dict[Literal["x", "y", "z"], AxisSpec] | None = None
    learning: SerializeAsAny[LearningSpec] | None = None
    internal_model: InternalModelSpec | None = None

    @field_validator("learning", mode="before")
    @classmethod
    def _family_parameters(cls, value: Any, info: ValidationInfo) -> Any:
        scheme = info.data.get("scheme")
        if value is None or scheme is None:
            return value
        if not isinstance(scheme, BaselineScheme):
            raise ValueError("the parameters of a baseline family; this scheme is the internal-model family")
        return _learning_of(scheme.family, value)

    @field_validator("internal_model")
    @classmethod
    def _paper_family(cls, value: InternalModelSpec | None, info: ValidationInfo) -> InternalModelSpec | None:
        if value is not None and isinstance(info.data.get("scheme"), BaselineScheme):
            raise ValueError("only the internal-model family has an internal model")
        return value

    @model_validator(mode="after")
    def _axes_given(self) -> RunSpec:
        if self.axes is not None and not self.axes:
            raise ValueError("axes: give at least one of x, y, z (or leave axes out for the gantry)")
        if isinstance(self.scheme, BaselineScheme):
            given = [f for f in ("weights", "observer") if getattr(self, f) is not None]
            given += [
                f"axes.{n}.{f}" for n, a in (self.axes or {}).items() for f in ("weights", "observer") if getattr(a, f)
            ]
            if given:
                raise ValueError(f"{given[0]}: a baseline family has no LQR weights; its parameters go in learning")
            rigged = ["rig"] * (self.rig is not None) + [f"axes.{n}.rig" for n, a in (self.axes or {}).items() if a.rig]
            if rigged:
                raise ValueError(f"{rigged[0]}: only the internal-model family simulates rig effects")
            if self.learning is None:
                object.__setattr__(self, "learning", _learning_of(self.scheme.family, None))
        return self

    @property
    def baseline(self) -> bool:
        """Whether the scheme is a classical baseline family (`baselines`) rather than the paper's."""
        return isinstance(self.scheme, BaselineScheme)

    def normalised(self) -> dict[str, Any]:
        """The spec as JSON, every default that is not None filled in (format `SPEC_VERSION`): what a result
        records as its spec, and what validates again to this same spec."""
        return self.model_dump(mode="json", exclude_none=True)

    def given(self) -> dict[str, Any]:
        """The spec as validated, in JSON and in its own forms (a python-control plant as num/den or a/b/c/d),
        with the fields that were given and no defaults (format `SPEC_VERSION`): what the service stores, so
        that a clone's overrides merge into what the user set; it validates again to this same spec."""
        return self.model_dump(mode="json", exclude_unset=True)


def parse_spec(spec: RunSpec | dict[str, Any]) -> RunSpec:
    """A validated RunSpec (pydantic ValidationError on bad input)."""
    return spec if isinstance(spec, RunSpec) else RunSpec.model_validate(spec)


def stored_spec(spec: dict[str, Any], version: int | None) -> RunSpec:
    """A stored spec parsed again: a normalised one (`version` = SPEC_VERSION) or a raw one (None) alike;
    SpecError for the format of a newer engine, which this one would misread."""
    if version is not None and version > SPEC_VERSION:
        raise SpecError(
            "spec", f"stored in spec format {version} by a newer engine; this one reads up to {SPEC_VERSION}"
        )
    return parse_spec(spec)
