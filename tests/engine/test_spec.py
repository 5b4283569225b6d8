"""Bad specs get a clear message naming the field: from Python (ValidationError / SpecError) and
from the CLI (a message on stderr and exit code 2, never a traceback)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from pydantic import ValidationError

from ilcrc.engine import LIMITS, SpecError, parse_spec, run

GOOD = {"scheme": {"mode": "ilc", "models": 2, "error_path": "previous"}}


def _locs(exc: ValidationError) -> list[str]:
    return [".".join(str(p) for p in e["loc"]) for e in exc.errors()]


@pytest.mark.parametrize(
    "spec, field, reason",
    [
        ({**GOOD, "colour": "red"}, "colour", "Extra inputs are not permitted"),
        ({**GOOD, "trials": "200"}, "trials", "valid integer"),
        ({"scheme": {"mode": "rc", "models": 1, "error_path": "previous"}}, "scheme", "must be 'current'"),
        ({**GOOD, "weights": {"q1": -1.0, "q2": 1.0, "r": 1.0}}, "weights.q1", "greater than 0"),
        ({**GOOD, "weights": {"q1": 1.0, "q2": math.nan, "r": 1.0}}, "weights.q2", "finite number"),
        ({**GOOD, "trials": 0}, "trials", "greater than or equal to 1"),
        ({**GOOD, "trials": LIMITS["trials"] + 1}, "trials", f"less than or equal to {LIMITS['trials']}"),
        ({**GOOD, "scheme": {"mode": "ilc", "models": 3, "error_path": "current"}}, "scheme.models", "1 or 2"),
        ({**GOOD, "noise": {"std": -1e-3}}, "noise.std", "greater than or equal to 0"),
        ({**GOOD, "plant": {"num": [1.0], "dt": 0.01}}, "plant", "missing den"),
        ({**GOOD, "plant": {"num": [1.0], "den": [1.0, -0.5], "a": [[1.0]], "dt": 0.01}}, "plant", "exactly one"),
        ({"trials": 10}, "scheme", "Field required"),
    ],
)
def test_validation_names_the_field(spec: dict, field: str, reason: str) -> None:
    with pytest.raises(ValidationError) as info:
        parse_spec(spec)
    locs = _locs(info.value)
    assert any(loc == field or loc.startswith(field + ".") for loc in locs), locs
    assert reason in str(info.value)


@pytest.mark.parametrize(
    "extra, field, reason",
    [
        ({"samples": 200, "reference": [0.0] * 150}, "reference", "150 samples long but samples = 200"),
        ({"reference": [0.0] * 5}, "reference", "outside 10.."),
        ({"reference": [[0.0, 0.0]] * 20}, "reference", "2 channels per sample but the plant has m = 1"),
        ({"disturbance": {"samples": [0.1] * 7}}, "disturbance.samples", "expected N = 200"),
        ({"axes": {"x": {"reference": [0.0] * 100}, "y": {}}}, "reference", "same number of samples"),
        ({"plant": {"num": [1.0, 2.0, 3.0], "den": [1.0, 0.5], "dt": 0.01}}, "plant", "improper"),
        ({"plant": {"num": [1.0], "den": [1.0, -0.5], "dt": 1e-4}}, "reference", "gives N = 20000"),
    ],
)
def test_inconsistent_specs_raise_spec_error(extra: dict, field: str, reason: str) -> None:
    with pytest.raises(SpecError) as info:
        run({**GOOD, "trials": 2, **extra})
    assert info.value.field == field
    assert reason in info.value.message


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ilcrc.cli", *args], capture_output=True, text=True, timeout=120)


def test_cli_run_writes_the_result(tmp_path: Path) -> None:
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({**GOOD, "trials": 5, "axes": {"x": {}, "y": {}}}))
    out = tmp_path / "result.json"
    proc = _cli("run", str(spec), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "5 trials" in proc.stdout
    result = json.loads(out.read_text())
    assert len(result["mse"]) == 5 and set(result["axes"]) == {"x", "y"}
    assert len(result["axes"]["x"]["mse_channels"]) == 5


@pytest.mark.slow
def test_cli_bad_spec_is_a_message_and_exit_2(tmp_path: Path) -> None:
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({**GOOD, "weights": {"q1": -1, "q2": 1, "r": 1}}))
    proc = _cli("run", str(spec))
    assert proc.returncode == 2
    assert "weights.q1" in proc.stderr and "Traceback" not in proc.stderr
    proc = _cli("run", str(tmp_path / "missing.json"))
    assert proc.returncode != 0 and "no such spec file" in proc.stderr
