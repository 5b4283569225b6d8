"""The design-and-simulate engine: numerics (numpy, scipy, python-control, numba), no web, no database. It writes
files only where asked: the remembered Riccati solutions in a directory (`solutions`, ILCRC_SOLUTIONS), and the
paper's figures as PNG with their trends as JSON and Markdown (`reproduce`).

Public API (the service, the CLI and scripted users rely on these names):
    run(spec) -> RunResult          design and simulate a run
    design_axes(spec)               the per-axis problems and designs
    analyse(spec)                   eigenvalues, slowest modes, ||H||_inf, lifted trial map
    RunSpec, Scheme, LIMITS         the validated spec and its limits
    prepare(spec) -> RunProblem     the spec parsed, resolved and checked once: what run and design_axes take
    SPEC_VERSION, stored_spec       the format of a normalised spec (`RunSpec.normalised`), and its reading
    VARIANTS                        the seven variants of the paper with their default weights
    solutions                       the remembered Riccati solutions (`forget()`, the ILCRC_SOLUTIONS store)
    error_spectrum(e, dt)           the error's spectrum, repeating and non-repeating parts
    Stepper(design)                 a designed controller per sample (`step(e) -> u`); `form()` its SteppedForm
    SIGNAL_UNITS                    the units of t, r, y, e, u
    measured_result(spec, trials)   measured trials (r, y, u, e per axis) as a RunResult of the spec; axis_problems

A spec's plant may be a python-control system (`python_control`), and `controller_ss(design)` and
`closed_loop_ss(design)` give a design back as python-control systems; a RunResult prints as one line and draws
itself (`plot()`, `plot_trial(k)`), and `ilcrc.compare(results)` draws several on one axis.

Inside, in layers (pyproject.toml's import-linter contracts; no import cycle, scripts/import_cycles.py): the
numerics (`riccati` the DARE methods and `dlqr`, `plants`, `internal_model`, `delay_lines`, `simulate`, ...)
and the leaf `scheme`; `controller` (what every design ends in); `structures` (the registry of controller
structures, Sections 3.1-4.2: design, H(z), per-sample loop), `baselines` (the registry of classical
families) and `rig` (the registry of rig effects, issue 18); the spec (`spec`, `defaults`); `design` and
`problem` (a spec resolved and checked once); `run`; and what uses runs (`analysis`, `catalog`, `preview`,
`stepper`, `reproduce`).
"""

from .analysis import analyse
from .catalog import catalog
from .defaults import VARIANTS, Variant, default_observer, default_weights, variant_of
from .errors import Cancelled, DesignError, EngineError, SimulationError, SpecError
from .measured import MeasurementError, axis_problems, measured_result
from .problem import RunProblem
from .python_control import closed_loop_ss, controller_ss
from .result import SIGNAL_UNITS, AxisResult, RunResult
from .riccati import solutions
from .run import check_spec, design_axes, prepare, run
from .spec import LIMITS, SPEC_VERSION, RunSpec, Scheme, parse_spec, stored_spec
from .spectrum import error_spectrum
from .stepped_form import RingForm, SteppedForm
from .stepper import Stepper

__all__ = [
    "LIMITS",
    "SIGNAL_UNITS",
    "SPEC_VERSION",
    "VARIANTS",
    "AxisResult",
    "Cancelled",
    "DesignError",
    "EngineError",
    "MeasurementError",
    "RingForm",
    "RunProblem",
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
    "closed_loop_ss",
    "controller_ss",
    "default_observer",
    "default_weights",
    "design_axes",
    "error_spectrum",
    "measured_result",
    "parse_spec",
    "prepare",
    "run",
    "solutions",
    "stored_spec",
    "variant_of",
]
