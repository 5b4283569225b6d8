"""The spec of the classical baseline families (docs/design.md, section 7): `"scheme": {"family": NAME}` and the
family's parameters in `"learning"`. Pure pydantic, no numerics, so that `engine.spec` can import it.

    p-type, phase-lead, gradient, norm-optimal, inverse   lifted ILC, u_{k+1} = Q (u_k + L e_k)
    plug-in-rc                                           Hara's plug-in RC on a stabilising feedback loop
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = [
    "FAMILIES",
    "LEARNING",
    "BaselineScheme",
    "Family",
    "Gradient",
    "Inverse",
    "LearningSpec",
    "NormOptimal",
    "PType",
    "PhaseLead",
    "PlugInRc",
    "learning_of",
]

Family = Literal["p-type", "phase-lead", "gradient", "norm-optimal", "inverse", "plug-in-rc"]
FAMILIES: tuple[str, ...] = Family.__args__  # type: ignore[attr-defined]
"""The baseline families, in the order the dashboard and `ilcrc reproduce --baselines` show them."""

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
CutOff = Annotated[float, Field(gt=0, allow_inf_nan=False)] | None


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class BaselineScheme(_Model):
    """A classical family beside the paper's: ILC families run with reset (mode "ilc"), plug-in-rc without."""

    family: Family
    mode: Literal["ilc", "rc"] | None = None

    @model_validator(mode="after")
    def _mode_of_family(self) -> BaselineScheme:
        mode = "rc" if self.family == "plug-in-rc" else "ilc"
        if self.mode is None:
            object.__setattr__(self, "mode", mode)
        elif self.mode != mode:
            raise ValueError(f"family {self.family} is mode {mode!r}, not {self.mode!r}")
        return self

    @property
    def key(self) -> str:
        return self.family


class LearningSpec(_Model):
    """Parameters of a baseline family (one subclass per family)."""


class PType(LearningSpec):
    """u_{k+1}(i) = u_k(i) + gamma e_k(i + d), d the plant's relative degree; q_cutoff_hz: the zero-phase Q-filter."""

    gamma: Positive = 30.0
    q_cutoff_hz: CutOff = None


class PhaseLead(PType):
    """As p-type with the error read `lead` samples further ahead: u_{k+1}(i) = u_k(i) + gamma e_k(i + d + lead)."""

    lead: Annotated[int, Field(ge=0, le=100)] = 3
    q_cutoff_hz: CutOff = 10.0


class Gradient(LearningSpec):
    """L = beta G^T (steepest descent of ||e||^2; monotone when beta < 2 / ||G||^2)."""

    beta: Positive = 200.0


class NormOptimal(LearningSpec):
    """L = (q G^T G + r I)^-1 q G^T: the minimiser of q ||e_{k+1}||^2 + r ||u_{k+1} - u_k||^2."""

    q: Positive = 1.0
    r: Positive = 1e-6


class Inverse(LearningSpec):
    """L = beta (G^T G + regularisation I)^-1 G^T: the inverse of G (regularisation 0) or its Tikhonov form."""

    beta: Positive = 0.5
    regularisation: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0


class PlugInRc(LearningSpec):
    """w = z^-N Q(z) (w + gamma z^lead e) added to the error of the stabilising feedback controller."""

    gamma: Positive = 0.5
    lead: Annotated[int, Field(ge=0, le=100)] = 3
    q_cutoff_hz: CutOff = 20.0


LEARNING: dict[str, type[LearningSpec]] = {
    "p-type": PType,
    "phase-lead": PhaseLead,
    "gradient": Gradient,
    "norm-optimal": NormOptimal,
    "inverse": Inverse,
    "plug-in-rc": PlugInRc,
}
"""The parameter model of each family."""


def learning_of(family: str, value: Any) -> LearningSpec:
    """`value` (a dict, or None for the defaults) validated as `family`'s parameters."""
    model = LEARNING[family]
    return model() if value is None else model.model_validate(value)
