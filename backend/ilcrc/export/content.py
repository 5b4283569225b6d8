"""What a controller export holds, whatever its format: per axis the sample time, N, the channels, units, the
scheme and weights, the reference and the designed controller in its stepped form (`engine.SteppedForm`), with
the engine version and the spec's hash; and the text that says how to step it (docs/design.md, section 3.7).

`fields(export, array)` is that content as one tree of names, shared by the JSON and MAT writers (`array` turns
each numpy array into the format's own: lists for JSON, arrays for MAT), so the two hold the same fields.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ilcrc.engine import SIGNAL_UNITS, RunSpec, SpecError, SteppedForm, Stepper, design_axes, parse_spec
from ilcrc.version import __version__

__all__ = ["FORMAT", "HOW_TO_STEP", "AxisController", "ControllerExport", "controller_export", "fields", "spec_hash"]

FORMAT = "ilcrc-controller/1"
"""The name and version of the export's layout (JSON and MAT `format`, C `ILCRC_FORMAT`)."""

HOW_TO_STEP = """\
How to step this controller (ilcrc; docs/design.md, section 3.7). One controller per axis, from the measured
outputs y (m values) to the plant inputs u (p values), once per sample i of a trial of N samples:

  e = r(i) - y                                   r(i): the axis's reference at sample i (N rows of m)
  eta_k = read_k * vec(w_k)                      ring k: c_k channels of N taps, w_k(ch, j); tap 0 is the output;
                                                 vec puts channel ch's tap j at ch*N + j; read_k has h_k rows
  o_k = w_k(:, 0)                                the ring's outputs (C_w of eq. (24))
  v = mix * [eta_1..eta_K; x; e; o_1..o_K]       mix_columns names each block's range
  u = v(u)                                       apply u now; then, with the other row blocks of v (mix_rows):
  w_k(ch, j) <- w_k(ch, j+1) for j < N-1,  w_k(ch, N-1) <- w_k(ch, 0) + v(tail_k)(ch)     (A_w w + B_w t, (24))
  vec(w_k) <- vec(w_k) + inject_k * v(inject_k)  after the shift (inject_k: c_k*N rows, g_k columns)
  x <- v(x_next)

Block ranges are [start, stop) from 0 (MATLAB: start+1 .. stop). Before the first trial every state is zero.
Between ILC trials (resets_between_trials true): x(reset) <- 0, the estimator's copy of the plant (docs/design.md
3.5); the rings carry over. RC is never reset: its trials are the periods of one run. With a ring buffer of N rows
and one head index shared by all rings the shift costs nothing: logical tap j is row (head + j) mod N, the tail
update adds to row head, then head <- (head + 1) mod N. A band-limited internal model has no ring: x is the whole
controller. Units: t in s, r, y and e in m, u in V (the drive's command).
"""


@dataclass(frozen=True, kw_only=True)
class AxisController:
    """One axis: its sample time, resolved weights, reference (N, m) and stepped controller."""

    name: str
    dt: float
    weights: dict[str, Any]
    observer: dict[str, Any]
    harmonics: int | None
    reference: np.ndarray
    form: SteppedForm


@dataclass(frozen=True, kw_only=True)
class ControllerExport:
    """Every axis of one spec's design, with where it came from (`run_id` None for a spec file)."""

    engine_version: str
    spec_hash: str
    run_id: int | None
    spec: dict[str, Any]
    axes: tuple[AxisController, ...]


def spec_hash(spec: RunSpec | dict[str, Any]) -> str:
    """sha256 of the validated spec, normalised, as canonical JSON (sorted keys, no spaces): equal specs, equal
    hashes, whichever form (given or normalised) they were stored in."""
    normal = parse_spec(spec).normalised()
    text = json.dumps(normal, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def controller_export(spec: RunSpec | dict[str, Any], *, run_id: int | None = None) -> ControllerExport:
    """Design `spec` and hold each axis's controller in its stepped form; the engine's errors as they come (a
    classical baseline family has no LQR design to export: SpecError on `scheme`)."""
    parsed = parse_spec(spec)
    if parsed.baseline:
        raise SpecError(
            "scheme", f"{parsed.scheme.key} is a classical baseline family: only the paper's schemes are exported"
        )
    axes = []
    for problem, des in design_axes(parsed):
        _, weights, observer = problem.design_inputs()
        axes.append(
            AxisController(
                name=problem.name,
                dt=problem.plant.dt,
                weights=weights.model_dump(),
                observer=observer.model_dump(),
                harmonics=problem.harmonics,
                reference=problem.reference,
                form=Stepper(des).form(),
            )
        )
    return ControllerExport(
        engine_version=__version__,
        spec_hash=spec_hash(spec),
        run_id=run_id,
        spec=parsed.normalised(),
        axes=tuple(axes),
    )


def fields(export: ControllerExport, array: Callable[[np.ndarray], Any]) -> dict[str, Any]:
    """The export as one tree: top-level facts, then one entry per axis name (`array` maps every numpy array)."""
    tree: dict[str, Any] = {
        "format": FORMAT,
        "engine_version": export.engine_version,
        "spec_hash": export.spec_hash,
        "run_id": export.run_id,
        "scheme": export.spec["scheme"],
        "spec_json": json.dumps(export.spec, sort_keys=True),
        "units": dict(SIGNAL_UNITS),
        "axis_names": [axis.name for axis in export.axes],
        "how_to_step": HOW_TO_STEP,
    }
    for axis in export.axes:
        form = axis.form
        tree[axis.name] = {
            "dt": axis.dt,
            "n_samples": form.n_samples,
            "outputs": form.outputs,
            "inputs": form.inputs,
            "weights": axis.weights,
            "observer": axis.observer,
            "harmonics": axis.harmonics,
            "reference": array(axis.reference),
            "rings": [
                {"name": r.name, "channels": r.channels, "read": array(r.read), "inject": array(r.inject)}
                for r in form.rings
            ],
            "states": form.states,
            "mix": array(form.mix),
            "mix_rows": {name: list(span) for name, span in form.row_blocks().items()},
            "mix_columns": {name: list(span) for name, span in form.column_blocks().items()},
            "reset": array(form.reset),
            "resets_between_trials": form.resets_between_trials,
        }
    return tree
