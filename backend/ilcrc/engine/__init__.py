"""The design-and-simulate engine: pure numerics (numpy, scipy, python-control), no web, no database.

Public API (the service, the CLI and scripted users rely on these names):
    run(spec) -> RunResult          design and simulate a run
    design_axes(spec)               the per-axis problems and designs
    analyse(spec)                   eigenvalues, slowest modes, ||H||_inf, lifted trial map
    RunSpec, Scheme, LIMITS         the validated spec and its limits
    VARIANTS                        the seven variants of the paper with their default weights
    solutions                       the remembered Riccati solutions (`forget()`, the ILCRC_SOLUTIONS store)
    error_spectrum(e, dt)           the error's spectrum, repeating and non-repeating parts
    Stepper(design)                 a designed controller per sample (`step(e) -> u`); `form()` its SteppedForm
    SIGNAL_UNITS                    the units of t, r, y, e, u
    measured_result(spec, trials)   measured trials (r, y, u, e per axis) as a RunResult of the spec; axis_problems

A spec's plant may be a python-control system (`python_control`); a design gives `controller_ss()` and
`closed_loop_ss()`; a RunResult prints as one line and draws itself (`plot()`, `plot_trial(k)`,
`presentation`), and `ilcrc.compare(results)` draws several on one axis.

Inside: `structures` (the registry of controller structures, Sections 3.1-4.2: design, H(z), per-sample
loop), `riccati` (the DARE methods and `dlqr`), `design`, `analysis`, `stepper`, the simulation
(`delay_lines`, `simulate`; `rig` for the rig effects, issue 18) and the spec (`spec`, `problem`, `defaults`).
"""

from .analysis import analyse
from .catalog import catalog
from .defaults import VARIANTS, Variant, default_observer, default_weights, variant_of
from .errors import Cancelled, DesignError, EngineError, SimulationError, SpecError
from .measured import MeasurementError, axis_problems, measured_result
from .result import SIGNAL_UNITS, AxisResult, RunResult
from .riccati import solutions
from .run import check_spec, design_axes, parse_spec, run
from .spec import LIMITS, RunSpec, Scheme
from .spectrum import error_spectrum
from .stepped_form import RingForm, SteppedForm
from .stepper import Stepper

__all__ = [
    "LIMITS",
    "SIGNAL_UNITS",
    "VARIANTS",
    "AxisResult",
    "Cancelled",
    "DesignError",
    "EngineError",
    "MeasurementError",
    "RingForm",
    "RunResult",
    "RunSpec",
    "Scheme",
    "SimulationError",
    "SpecError",
    "SteppedForm",
    "Stepper",
    "Variant",
    "analyse",
    "axis_problems",
    "catalog",
    "check_spec",
    "default_observer",
    "default_weights",
    "design_axes",
    "error_spectrum",
    "measured_result",
    "parse_spec",
    "run",
    "solutions",
    "variant_of",
]
