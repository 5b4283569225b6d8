"""Rig effects beside the model (issue 18): what an effect is and their registry (`effect`), their spec and the
built-in records (`spec`), the random signals (`signals`), the linear chain in series with the plant
(`chain`), the per-sample nonlinear elements and their formulas (`kernel`, compiled), the checks that need the
resolved axis (`checks`), the simulator that steps them (`simulate`) and a stored trial's signals again
(`replay`)."""

from .effects import EFFECTS, NONLINEAR, RigSpec

__all__ = ["EFFECTS", "NONLINEAR", "RigSpec"]
