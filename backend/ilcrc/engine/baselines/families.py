"""The built-in classical families (docs/design.md, section 7), one record each, in the order the dashboard and
`ilcrc reproduce --baselines` show them; `baselines/__init__.py` registers them."""

from __future__ import annotations

from . import laws, plug_in_rc
from .family import Family
from .learning import Gradient, Inverse, NormOptimal, PhaseLead, PlugInRc, PType

__all__ = ["BUILT_IN"]

BUILT_IN: tuple[Family, ...] = (
    Family("p-type", "ilc", "P-type ILC, u += gamma e(i + d)", PType, laws.lifted_law(laws.p_type)),
    Family(
        "phase-lead", "ilc", "phase-lead ILC with a zero-phase Q-filter", PhaseLead, laws.lifted_law(laws.phase_lead)
    ),
    Family("gradient", "ilc", "gradient ILC, L = beta G^T", Gradient, laws.lifted_law(laws.gradient)),
    Family("norm-optimal", "ilc", "norm-optimal ILC", NormOptimal, laws.lifted_law(laws.norm_optimal)),
    Family("inverse", "ilc", "inverse-model ILC", Inverse, laws.lifted_law(laws.inverse)),
    Family(
        "plug-in-rc", "rc", "plug-in RC on the stabilising feedback loop", PlugInRc, plug_in_rc.law, plug_in_rc.check
    ),
)
