"""Classical ILC and RC baselines beside the paper's internal-model family, on the same plant, reference and
metrics (docs/design.md, section 7), and the registry of their families. One module per concept:

    family       what a family is (`Family`: mode, title, parameter model, builder) and the registry
    families     the six built-in records
    learning     the families' parameter models (`"learning": {...}`)
    lifted_ilc   the lifted plant G of (4)-(5) on the samples the input reaches, and the trials u_{k+1} = Q(u_k + L e_k)
    laws         the learning matrices L of the ILC families, their builder and convergence condition
    qfilter      the zero-phase low-pass Q-filter
    feedback     the documented stabilising feedback controller (the plug-in RC's inner loop)
    plug_in_rc   Hara's plug-in repetitive controller
    checks       the checks that need no numerics beyond the plant
    run          `run_baseline`, which `engine.run.run` calls for a baseline family

Adding a family is a module with its `Family` record and one `register(record)` line; `engine.spec` validates
`"scheme": {"family": ...}` against the registry, and the catalog (`/api/schemes`) lists what it holds.
"""

from .families import BUILT_IN
from .family import Family, LiftedLaw, LoopLaw, family_of, register, registered, unregister
from .learning import LearningSpec

__all__ = ["Family", "LearningSpec", "LiftedLaw", "LoopLaw", "family_of", "register", "registered", "unregister"]

for _family in BUILT_IN:
    register(_family)
