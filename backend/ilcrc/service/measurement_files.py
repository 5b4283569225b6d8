"""Files of measured trials (`POST /api/runs/{id}/measurements`, `ilcrc import`): CSV, NPZ or MAT, read and checked
against the design's axes before anything is stored (docs/api.md, "Measured runs").

CSV: a header, then one row per sample of every trial, samples in order:

    trial,sample,t[s],y_x0[m],u_x0[V],y_y0[m],u_y0[V],...

`trial` counts from 1, `sample` from 0 to N - 1, `t` is the sample's time in its trial (sample dt, s); then, per
axis of the design and per channel c, `y_<axis><c>[m]` and `u_<axis><c>[V]`, and optionally `r_...[m]` and
`e_...[m]` (given without y, e gives y = r - e). NPZ (`numpy.savez`) and MAT (`scipy.io.savemat`): `dt` (s), `units`
(NPZ: strings "t=s", "y=m", "u=V", ...; MAT: a struct of them), and per axis `<signal>_<axis>` arrays (trials, N,
channels) ((trials, N) for one channel).

Every problem is a `FileError` naming where it is, as the 422's `loc`: a row and column (`["rows", 17, "y_x0[m]"]`),
a column (`["columns", "y_x0"]`), a field of an NPZ or MAT file (`["fields", "y_x"]`), or the trials (`["trials"]`):
N, dt, the axes, channels and units must be the design's, every value finite, at most LIMITS["trials"] trials.
"""

from __future__ import annotations

import csv
import io
import re
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ilcrc.engine import LIMITS, SIGNAL_UNITS
from ilcrc.engine.measured import Trial
from ilcrc.engine.problem import AxisProblem

__all__ = ["FileError", "Measurements", "read_measurements"]

_COLUMN = re.compile(r"^(?P<signal>[ryue])_(?P<axis>[a-z]+)(?P<channel>\d+)(\[(?P<unit>[^\]]*)\])?$")
_DT_TOLERANCE = 1e-6
"""t and dt are the design's when within this fraction of dt (CSV writes decimals)."""


class FileError(ValueError):
    """What is wrong with an upload and where: `loc` (under the request's body) and `msg`."""

    def __init__(self, loc: Sequence[str | int], msg: str) -> None:
        super().__init__(f"{'.'.join(map(str, loc))}: {msg}")
        self.loc, self.msg = list(loc), msg


@dataclass(frozen=True)
class Measurements:
    """The trials read (per trial, per axis, per signal, arrays (N, channels)) and the file's format."""

    format: str
    trials: list[Trial]


def read_measurements(data: bytes, problems: list[AxisProblem]) -> Measurements:
    """The file's trials for the design's axes (`problems`); FileError for anything that does not fit."""
    if data.startswith(b"MATLAB"):
        return Measurements("mat", _arrays(_mat_fields(data), problems))
    if data.startswith(b"PK\x03\x04"):
        return Measurements("npz", _arrays(_npz_fields(data), problems))
    return Measurements("csv", _csv(data, problems))


def _unit_error(signal: str, unit: str | None, loc: Sequence[str | int]) -> None:
    want = SIGNAL_UNITS[signal]
    if unit is None:
        raise FileError(loc, f"no unit: write {signal} in {want}")
    if unit != want:
        raise FileError(loc, f"unit {unit!r}: {signal} must be in {want}")


def _csv(data: bytes, problems: list[AxisProblem]) -> list[Trial]:
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise FileError([], "not CSV (UTF-8 text), NPZ or MAT 5") from None
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise FileError(["rows", 1], "the file is empty: a header and a row per sample are needed")
    header = [name.strip() for name in rows[0]]
    columns = _csv_columns(header, problems)
    n = problems[0].n_samples
    dt = problems[0].plant.dt
    body = rows[1:]
    while body and not any(cell.strip() for cell in body[-1]):
        body.pop()  # blank lines at the end
    values = np.empty((len(body), len(header)))
    for r, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise FileError(["rows", r], f"has {len(row)} fields; the header has {len(header)}")
        for c, cell in enumerate(row):
            try:
                value = float(cell)
            except ValueError:
                raise FileError(["rows", r, header[c]], f"{cell.strip()!r} is not a number") from None
            if not np.isfinite(value):
                raise FileError(["rows", r, header[c]], f"is {cell.strip()}: every value must be finite")
            values[r - 2, c] = value
    count = -(-len(body) // n)
    if count > LIMITS["trials"]:
        raise FileError(["trials"], f"{count} trials: at most {LIMITS['trials']}")
    if count == 0:
        raise FileError(["rows"], "no sample rows after the header")
    _check_index(values[:, 0], values[:, 1], values[:, 2], n, dt, header)
    if len(body) % n:
        raise FileError(["trials", count], f"has {len(body) % n} samples; the design has N = {n}")
    trials: list[Trial] = []
    for k in range(count):
        block = values[k * n : (k + 1) * n]
        trials.append(
            {axis: {signal: block[:, cols] for signal, cols in signals.items()} for axis, signals in columns.items()}
        )
    return trials


def _csv_columns(header: list[str], problems: list[AxisProblem]) -> dict[str, dict[str, list[int]]]:
    """Per axis and signal, the header's columns of its channels in order; FileError for a missing, unknown or
    repeated column or a wrong unit."""
    for i, name in enumerate(("trial", "sample")):
        if len(header) <= i or header[i] != name:
            raise FileError(["columns", name], f"column {i + 1} must be {name!r}")
    time = re.fullmatch(r"t(\[(?P<unit>[^\]]*)\])?", header[2] if len(header) > 2 else "")
    if time is None:
        raise FileError(["columns", "t"], "column 3 must be t[s], the sample's time in its trial")
    _unit_error("t", time["unit"], ["columns", header[2]])
    axes = {p.name: p for p in problems}
    seen: dict[tuple[str, str, int], int] = {}
    for index, name in enumerate(header[3:], start=3):
        match = _COLUMN.match(name)
        if match is None:
            raise FileError(["columns", name], "is not <signal>_<axis><channel>[unit] (signal r, y, u or e)")
        signal, axis, channel = match["signal"], match["axis"], int(match["channel"])
        if axis not in axes:
            raise FileError(["columns", name], f"axis {axis!r} is not the design's: it has {sorted(axes)}")
        width = axes[axis].plant.p if signal == "u" else axes[axis].plant.m
        if channel >= width:
            raise FileError(["columns", name], f"channel {channel}: axis {axis} has {width} channel(s) of {signal}")
        _unit_error(signal, match["unit"], ["columns", name])
        if (signal, axis, channel) in seen:
            raise FileError(["columns", name], "appears twice")
        seen[(signal, axis, channel)] = index
    out: dict[str, dict[str, list[int]]] = {}
    for axis, problem in axes.items():
        out[axis] = {}
        for signal in ("r", "y", "u", "e"):
            width = problem.plant.p if signal == "u" else problem.plant.m
            present = [seen.get((signal, axis, c)) for c in range(width)]
            if all(col is None for col in present):
                continue
            missing = [c for c, col in enumerate(present) if col is None]
            if missing:
                raise FileError(
                    ["columns", f"{signal}_{axis}{missing[0]}"], f"missing: axis {axis} has {width} channels"
                )
            out[axis][signal] = [col for col in present if col is not None]
        for signal, why in (("u", "the inputs u"), ("y", "the outputs y (or e, with r)")):
            if signal not in out[axis] and not (signal == "y" and "e" in out[axis]):
                unit = SIGNAL_UNITS[signal]
                raise FileError(
                    ["columns", f"{signal}_{axis}0"], f"missing: axis {axis} needs {why}, as {signal}_{axis}0[{unit}]"
                )
    return out


def _check_index(trial: np.ndarray, sample: np.ndarray, t: np.ndarray, n: int, dt: float, header: list[str]) -> None:
    """Rows in order: trial k = 1, 2, ... and samples 0 .. N-1 in each, at t = sample dt."""
    rows = np.arange(trial.size)
    want_trial, want_sample = rows // n + 1, rows % n
    for name, got, want in (("trial", trial, want_trial), ("sample", sample, want_sample)):
        bad = np.flatnonzero(got != want)
        if bad.size:
            r = int(bad[0])
            raise FileError(
                ["rows", r + 2, name],
                f"is {got[r]:g}; row {r + 2} is sample {want_sample[r]} of trial "
                f"{want_trial[r]} (N = {n} samples a trial, in order)",
            )
    off = np.abs(t - want_sample * dt) > _DT_TOLERANCE * dt
    if off.any():
        r = int(np.flatnonzero(off)[0])
        raise FileError(
            ["rows", r + 2, header[2]], f"t = {t[r]:g} s is not sample {want_sample[r]} at the design's dt = {dt:g} s"
        )


def _npz_fields(data: bytes) -> dict[str, Any]:
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            fields = {name: npz[name] for name in npz.files}
    except (ValueError, OSError, zipfile.BadZipFile) as exc:
        raise FileError([], f"not a readable NPZ file: {exc}") from None
    units = fields.get("units")
    if units is not None:
        pairs = [str(item).split("=", 1) for item in np.atleast_1d(units)]
        if any(len(pair) != 2 for pair in pairs):
            raise FileError(["fields", "units"], 'must be strings "signal=unit", e.g. "y=m"')
        fields["units"] = {key.strip(): value.strip() for key, value in pairs}
    return fields


def _mat_fields(data: bytes) -> dict[str, Any]:
    from scipy.io import loadmat

    try:
        mat = loadmat(io.BytesIO(data), squeeze_me=False)
    except (ValueError, NotImplementedError, TypeError) as exc:
        raise FileError([], f"not a readable MAT 5 file: {exc}") from None
    fields = {name: value for name, value in mat.items() if not name.startswith("__")}
    units = fields.get("units")
    if units is not None:
        if units.dtype.names is None:
            raise FileError(["fields", "units"], "must be a struct with a unit text per signal")
        fields["units"] = {name: str(np.ravel(units[0, 0][name])[0]) for name in units.dtype.names}
    if "dt" in fields:
        fields["dt"] = np.ravel(fields["dt"])
    return fields


def _arrays(fields: dict[str, Any], problems: list[AxisProblem]) -> list[Trial]:
    """NPZ or MAT fields as trials: dt and units checked, then each axis's arrays (trials, N, channels)."""
    dt = problems[0].plant.dt
    if "dt" not in fields:
        raise FileError(["fields", "dt"], "missing: the sample time in s")
    given_dt = np.ravel(np.asarray(fields["dt"], dtype=float))
    if given_dt.size != 1 or not abs(given_dt[0] - dt) <= _DT_TOLERANCE * dt:
        raise FileError(["fields", "dt"], f"is {given_dt.tolist()}; the design's dt is {dt:g} s")
    units = fields.get("units")
    if not isinstance(units, dict):
        raise FileError(["fields", "units"], 'missing: the unit of each signal ("t=s", "y=m", "u=V", ...)')
    axes = {p.name: p for p in problems}
    per_axis: dict[str, dict[str, np.ndarray]] = {axis: {} for axis in axes}
    for name, value in fields.items():
        if name in ("dt", "units"):
            continue
        match = re.fullmatch(r"([ryue])_([a-z]+)", name)
        if match is None or match[2] not in axes:
            raise FileError(["fields", name], f"is not <signal>_<axis> of the design's axes {sorted(axes)}")
        signal, axis = match[1], match[2]
        _unit_error(signal, units.get(signal), ["fields", "units", signal])
        per_axis[axis][signal] = _trials_array(value, axes[axis], signal, name)
    counts = {array.shape[0] for signals in per_axis.values() for array in signals.values()}
    for axis, signals in per_axis.items():
        for signal, why in (("u", "the inputs"), ("y", "the outputs (or e, with r)")):
            if signal not in signals and not (signal == "y" and "e" in signals):
                raise FileError(["fields", f"{signal}_{axis}"], f"missing: axis {axis} needs {why}")
    if len(counts) != 1:
        raise FileError(["trials"], f"the arrays hold different numbers of trials: {sorted(counts)}")
    (count,) = counts
    if count > LIMITS["trials"]:
        raise FileError(["trials"], f"{count} trials: at most {LIMITS['trials']}")
    if count == 0:
        raise FileError(["trials"], "no trial")
    return [{axis: {s: a[k] for s, a in signals.items()} for axis, signals in per_axis.items()} for k in range(count)]


def _trials_array(value: Any, problem: AxisProblem, signal: str, name: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise FileError(["fields", name], "is not an array of numbers") from None
    width = problem.plant.p if signal == "u" else problem.plant.m
    if array.ndim == 2 and width == 1:
        array = array[:, :, None]
    n = problem.n_samples
    if array.ndim != 3 or array.shape[1:] != (n, width):
        raise FileError(["fields", name], f"has shape {array.shape}: (trials, N = {n}, {width} channel(s)) is needed")
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        k, i, c = bad[0]
        raise FileError(
            ["fields", name], f"trial {k + 1}, sample {i}, channel {c} is {array[k, i, c]}: every value must be finite"
        )
    return array
