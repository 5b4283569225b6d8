"""The parameters of the classical baseline families (docs/design.md, section 7): `"learning": {...}` beside
`"scheme": {"family": NAME}`, one model per family, each field with its meaning (what the dashboard shows).
Pure pydantic, no numerics. The families themselves (mode, title, builder) are records in `families`.

    p-type, phase-lead, gradient, norm-optimal, inverse   lifted ILC, u_{k+1} = Q (u_k + L e_k)
    plug-in-rc                                           Hara's plug-in RC on a stabilising feedback loop
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["Gradient", "Inverse", "LearningSpec", "NormOptimal", "PType", "PhaseLead", "PlugInRc"]

Gain = Annotated[float, Field(gt=0, allow_inf_nan=False, description="learning gain")]
Step = Annotated[float, Field(gt=0, allow_inf_nan=False, description="learning gain (a step along L)")]
Lead = Annotated[int, Field(ge=0, le=100, description="phase lead, samples (beyond the relative degree for ILC)")]
CutOff = Annotated[
    Annotated[float, Field(gt=0, allow_inf_nan=False)] | None,
    Field(description="cut-off of the zero-phase Q-filter, Hz (empty: no Q-filter)"),
]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class LearningSpec(_Model):
    """Parameters of a baseline family (one subclass per family)."""


class PType(LearningSpec):
    """u_{k+1}(i) = u_k(i) + gamma e_k(i + d), d the plant's relative degree; q_cutoff_hz: the zero-phase Q-filter."""

    gamma: Gain = 30.0
    q_cutoff_hz: CutOff = None


class PhaseLead(PType):
    """As p-type with the error read `lead` samples further ahead: u_{k+1}(i) = u_k(i) + gamma e_k(i + d + lead)."""

    lead: Lead = 3
    q_cutoff_hz: CutOff = 10.0


class Gradient(LearningSpec):
    """L = beta G^T (steepest descent of ||e||^2; monotone when beta < 2 / ||G||^2)."""

    beta: Step = 200.0


class NormOptimal(LearningSpec):
    """L = (q G^T G + r I)^-1 q G^T: the minimiser of q ||e_{k+1}||^2 + r ||u_{k+1} - u_k||^2."""

    q: Annotated[float, Field(gt=0, allow_inf_nan=False, description="weight on the next trial's error")] = 1.0
    r: Annotated[float, Field(gt=0, allow_inf_nan=False, description="weight on the change of input")] = 1e-6


class Inverse(LearningSpec):
    """L = beta (G^T G + regularisation I)^-1 G^T: the inverse of G (regularisation 0) or its Tikhonov form."""

    beta: Step = 0.5
    regularisation: Annotated[
        float,
        Field(ge=0, allow_inf_nan=False, description="Tikhonov delta of the inverse (0: the exact inverse of G_r)"),
    ] = 0.0


class PlugInRc(LearningSpec):
    """w = z^-N Q(z) (w + gamma z^lead e) added to the error of the stabilising feedback controller."""

    gamma: Gain = 0.5
    lead: Lead = 3
    q_cutoff_hz: CutOff = 20.0
