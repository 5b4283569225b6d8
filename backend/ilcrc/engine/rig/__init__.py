"""Rig effects beside the model (issue 18): their spec (`spec`), the random signals (`signals`), the linear
chain in series with the plant (`chain`), the per-sample nonlinear elements (`kernel`, compiled), the checks that
need the resolved axis (`checks`) and the simulator that steps them (`simulate`)."""

from .spec import EFFECTS, NONLINEAR, RigSpec

__all__ = ["EFFECTS", "NONLINEAR", "RigSpec"]
