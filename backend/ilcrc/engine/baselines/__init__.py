"""Classical ILC and RC baselines beside the paper's internal-model family, on the same plant, reference and
metrics (docs/design.md, section 7). One module per concept:

    learning     the families' spec models (`"scheme": {"family": ...}`, `"learning": {...}`)
    lifted_ilc   the lifted plant G of (4)-(5) on the samples the input reaches, and the trials u_{k+1} = Q(u_k + L e_k)
    laws         the learning matrices L of the ILC families and their convergence condition
    qfilter      the zero-phase low-pass Q-filter
    feedback     the documented stabilising feedback controller (the plug-in RC's inner loop)
    plug_in_rc   Hara's plug-in repetitive controller
    checks       the checks that need no numerics beyond the plant
    run          `run_baseline`, which `engine.run.run` calls for a baseline family

Only `learning` is imported here, so that `engine.spec` stays light.
"""

from .learning import FAMILIES, LEARNING, BaselineScheme, LearningSpec

__all__ = ["FAMILIES", "LEARNING", "BaselineScheme", "LearningSpec"]
