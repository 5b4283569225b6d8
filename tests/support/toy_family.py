"""A toy classical family, added as any family is: this one module (its parameters, its law, its record) and
one `register(TOY)` line where it is used (tests/engine/test_families.py, tests/service/test_api_families.py).

Its law is L = gamma I on the learnable block of G, no Q-filter: the p-type family's without its cut-off, so
that its runs have an oracle. Its name is longer than the 16 characters `runs.family` held before migration 0008.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from ilcrc.engine.baselines import Family, LearningSpec
from ilcrc.engine.baselines.laws import lifted_law
from ilcrc.engine.baselines.lifted_ilc import LiftedPlant

__all__ = ["TOY", "ToyLearning"]


class ToyLearning(LearningSpec):
    """u_{k+1}(i) = u_k(i) + gamma e_k(i + d)."""

    gamma: Annotated[float, Field(gt=0, allow_inf_nan=False, description="the toy's learning gain")] = 20.0


def _matrix(params: ToyLearning, lifted: LiftedPlant) -> np.ndarray:
    return params.gamma * np.eye(lifted.g_r.shape[0])


TOY = Family("toy-proportional-ilc", "ilc", "a toy proportional ILC", ToyLearning, lifted_law(_matrix))
