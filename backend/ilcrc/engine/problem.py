"""Resolution of a RunSpec into numeric per-axis problems (plant, reference, weights, signals), checked once.

`resolve` runs every check that needs no design (lengths, shapes, limits, channel counts, weight list lengths,
rig effects) and keeps what they found, the weights' diagonals among it, so that `run` designs and simulates a
`RunProblem` without checking again. A RunProblem pickles small (vectors, no N x N matrix): the service
resolves a spec at its edge and hands the problem to a worker.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .baselines.checks import check_inputs as check_baseline
from .baselines.learning import LearningSpec
from .defaults import default_observer, default_weights
from .design import Diagonals, check_inputs
from .errors import DesignError, SpecError
from .plants import GANTRY_CYCLE_S, Plant, gantry_axis
from .references import AXES, pick_and_place
from .rig.checks import check_rig
from .rig.effects import RigSpec
from .spec import (
    AXIS_FIELDS,
    LIMITS,
    AxisSpec,
    BaselineScheme,
    ObserverWeights,
    PlantSpec,
    RunSpec,
    Scheme,
    TruePlantSpec,
    Weights,
)

__all__ = ["AxisProblem", "RunProblem", "plant_key", "resolve", "white_noise"]


@dataclass(frozen=True)
class AxisProblem:
    """Everything one axis needs: design plant, simulated (true) plant, r (N, m), d (N, p), weights (None for a
    baseline family, which has none) and their checked diagonals (`design.check_inputs`), the band-limited
    internal model's harmonics (None: the N-tap model)."""

    name: str
    scheme: Scheme | BaselineScheme
    plant: Plant
    true_plant: Plant
    reference: np.ndarray
    disturbance: np.ndarray
    weights: Weights | None
    observer: ObserverWeights | None
    noise_std: float
    noise_seed: int
    harmonics: int | None = None
    rig: RigSpec | None = None
    diagonals: Diagonals | None = None

    @property
    def n_samples(self) -> int:
        return self.reference.shape[0]

    def design_inputs(self) -> tuple[Scheme, Weights, ObserverWeights]:
        """The scheme and weights of the paper's LQR design; SpecError for a baseline family."""
        if isinstance(self.scheme, BaselineScheme) or self.weights is None or self.observer is None:
            raise SpecError("scheme", f"{self.scheme.key} is a baseline family: it has no LQR design")
        return self.scheme, self.weights, self.observer


@dataclass(frozen=True)
class RunProblem:
    """A validated spec and its per-axis problems, checked once (`resolve`)."""

    spec: RunSpec
    axes: list[AxisProblem]


def resolve(spec: RunSpec) -> RunProblem:
    """The per-axis problems of a validated spec; raises SpecError naming the field on inconsistency, and
    DesignError for what no design could accept (channel counts, weight list lengths)."""
    axes: dict[str, AxisSpec]
    if spec.axes is None:
        single = spec.plant is not None or spec.reference is not None
        names = ["x"] if single else list(AXES)
        axes = {name: AxisSpec() for name in names}
        where = {name: "" for name in names}
    else:
        axes = dict(spec.axes.items())
        where = {name: f"axes.{name}." for name in axes}
    problems = []
    for name, axis in axes.items():
        problem = _resolve_axis(spec, name, _merged(spec, axis), where[name])
        problems.append(replace(problem, diagonals=_check_design_inputs(problem, axis, where[name], spec.learning)))
        if problems[-1].rig is not None:
            rig_where = where[name] if axis.rig is not None else ""
            check_rig(problems[-1].rig, problems[-1].true_plant, problems[-1].reference, rig_where)
    lengths = {p.n_samples for p in problems}
    if len(lengths) > 1:
        raise SpecError("reference", f"all axes must have the same number of samples N, got {sorted(lengths)}")
    return RunProblem(spec, problems)


def _check_design_inputs(
    problem: AxisProblem, own: AxisSpec, where: str, learning: LearningSpec | None
) -> Diagonals | None:
    """`design.check_inputs` and the diagonals it returns (for a baseline `baselines.check_inputs`, and None), its
    field named where the user set it (the axis's own, or the run's)."""
    try:
        if isinstance(problem.scheme, BaselineScheme):
            assert learning is not None  # RunSpec fills in the family's defaults
            check_baseline(problem.scheme.family, problem.plant, problem.n_samples, learning)
            return None
        scheme, weights, observer = problem.design_inputs()
        return check_inputs(scheme, problem.plant, problem.n_samples, weights, observer, harmonics=problem.harmonics)
    except DesignError as exc:
        group = exc.field.split(".")[0]
        raise DesignError((where if getattr(own, group, None) is not None else "") + exc.field, exc.message) from None


def _perturbed(plant: Plant, true_plant: TruePlantSpec, field: str) -> Plant:
    """The simulated plant, the design model with `true_plant`'s gain and pole scale; SpecError at `field` when
    they take its matrices past floating point (a gain of 1e101 on a pole scale of 1e308 is each finite)."""
    try:
        return plant.perturbed(gain=true_plant.gain, pole_scale=true_plant.pole_scale)
    except ValueError as exc:
        raise SpecError(field, f"the gain and pole scale leave no finite plant: {exc}") from None


def _merged(spec: RunSpec, axis: AxisSpec) -> AxisSpec:
    """The axis's own fields, falling back to the run's."""
    values = {f: getattr(axis, f) if getattr(axis, f) is not None else getattr(spec, f) for f in AXIS_FIELDS}
    return AxisSpec.model_construct(**values)


def _resolve_axis(spec: RunSpec, name: str, axis: AxisSpec, where: str) -> AxisProblem:
    plant = _plant(axis.plant, where + "plant")
    reference = _reference(axis.reference, name, plant, spec.samples, where + "reference")
    n_samples = reference.shape[0]
    true_plant = plant if axis.true_plant is None else _perturbed(plant, axis.true_plant, where + "true_plant")
    noise = axis.noise
    weights, observer = None, None
    if isinstance(spec.scheme, Scheme):
        weights = axis.weights or default_weights(spec.scheme)
        observer = axis.observer or default_observer(spec.scheme)
    return AxisProblem(
        name=name,
        scheme=spec.scheme,
        plant=plant,
        true_plant=true_plant,
        reference=reference,
        disturbance=_disturbance(axis, plant.p, n_samples, where + "disturbance"),
        weights=weights,
        observer=observer,
        noise_std=noise.std if noise else 0.0,
        noise_seed=(noise.seed if noise else 0),
        harmonics=spec.internal_model.harmonics if spec.internal_model else None,
        rig=axis.rig if axis.rig is not None and axis.rig.effects else None,
    )


def _plant(spec: PlantSpec | None, field: str) -> Plant:
    if spec is None:
        return gantry_axis()
    try:
        if spec.num is not None and spec.den is not None:  # the one form given, complete (PlantSpec checks)
            plant = Plant.from_tf(spec.num, spec.den, spec.dt)
        elif spec.zeros is not None and spec.poles is not None and spec.gain is not None:
            plant = Plant.from_zpk_continuous(
                [_complex(z) for z in spec.zeros], [_complex(p) for p in spec.poles], spec.gain, spec.dt
            )
        else:
            a, b, c, d = (np.array(getattr(spec, k), dtype=float, ndmin=2) for k in "abcd")
            plant = Plant(a, b, c, d, dt=spec.dt)
    except ValueError as exc:
        raise SpecError(field, str(exc)) from None
    if plant.n > LIMITS["plant_order"]:
        raise SpecError(field, f"plant order {plant.n} exceeds the limit {LIMITS['plant_order']}")
    if max(plant.m, plant.p) > LIMITS["channels"]:
        raise SpecError(field, f"plant has {plant.m} outputs, {plant.p} inputs; limit {LIMITS['channels']}")
    if plant.p < plant.m:
        raise SpecError(field, f"needs at least as many inputs as outputs (p >= m), got p = {plant.p}, m = {plant.m}")
    return plant


def _complex(value: float | list[float]) -> complex:
    return complex(*value) if isinstance(value, list) else complex(value)


def _reference(ref: list | None, name: str, plant: Plant, samples: int | None, field: str) -> np.ndarray:
    if ref is None:
        n_samples = samples or round(GANTRY_CYCLE_S / plant.dt)
        if not 10 <= n_samples <= LIMITS["samples"]:
            raise SpecError(
                field, f"the 2 s cycle at dt = {plant.dt} gives N = {n_samples}, outside 10..{LIMITS['samples']}"
            )
        axes = [AXES[(AXES.index(name) + j) % 3] for j in range(plant.m)]
        return np.column_stack([pick_and_place(a, n_samples) for a in axes])
    try:
        arr = np.array(ref, dtype=float)
    except ValueError:
        raise SpecError(field, "rows of a multi-channel reference must all have m entries") from None
    arr = arr.reshape(-1, 1) if arr.ndim == 1 else arr
    if arr.shape[1] != plant.m:
        raise SpecError(field, f"has {arr.shape[1]} channels per sample but the plant has m = {plant.m} outputs")
    if samples is not None and arr.shape[0] != samples:
        raise SpecError(field, f"is {arr.shape[0]} samples long but samples = {samples} (N)")
    if not 10 <= arr.shape[0] <= LIMITS["samples"]:
        raise SpecError(field, f"length N = {arr.shape[0]} outside 10..{LIMITS['samples']}")
    return arr


def _disturbance(axis: AxisSpec, p: int, n_samples: int, field: str) -> np.ndarray:
    spec = axis.disturbance
    if spec is None:
        return np.zeros((n_samples, p))
    i = np.arange(n_samples)
    d = spec.amplitude * np.sin(2.0 * np.pi * spec.harmonic * i / n_samples + spec.phase)
    if spec.samples is not None:
        if len(spec.samples) != n_samples:
            raise SpecError(field + ".samples", f"is {len(spec.samples)} samples long, expected N = {n_samples}")
        d = d + np.asarray(spec.samples)
    return np.repeat(d[:, None], p, axis=1)


def white_noise(problem: AxisProblem, trials: int) -> np.ndarray:
    """Measurement noise (trials, N, m), reproducible from the seed and the axis name."""
    axis_index = "xyz".index(problem.name)
    rng = np.random.default_rng([problem.noise_seed, axis_index])
    return problem.noise_std * rng.standard_normal((trials, problem.n_samples, problem.plant.m))


def plant_key(plant: Plant) -> bytes:
    """The plant's matrices and sample time as bytes: axes with equal keys share a design or a trial map."""
    parts = [plant.a, plant.b, plant.c, plant.d, np.array([plant.dt])]
    return b"".join(np.ascontiguousarray(x).tobytes() + str(x.shape).encode() for x in parts)
