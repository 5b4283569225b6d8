"""What `ilcrc design` and `ilcrc run` print: a summary a reader can take in, the full JSON on request."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from ilcrc.engine import analyse

pytestmark = pytest.mark.slow  # left out of --quick: the CLI in a subprocess

ILC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "previous"}, "samples": 40}


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ilcrc.cli", *args], capture_output=True, text=True, timeout=120)


@pytest.fixture
def spec_file(tmp_path: Path) -> Path:
    path = tmp_path / "spec.json"
    path.write_text(json.dumps({**ILC, "trials": 60, "axes": {"x": {}, "y": {"weights": {"q1": 5, "q2": 1, "r": 1}}}}))
    return path


def test_design_prints_a_summary_per_design(spec_file: Path) -> None:
    proc = _cli("design", str(spec_file))
    assert proc.returncode == 0, proc.stderr
    report = analyse(json.loads(spec_file.read_text()))["axes"]
    text = proc.stdout
    assert "axis x: ilc models=2 previous, N = 40" in text and "axis y:" in text
    assert "[" not in text  # no eigenvalue pairs
    x = report["x"]
    assert f"plant 7, controller {x['states']['controller']}, closed loop {x['states']['closed_loop']}" in text
    assert f"‖H‖∞           {x['h']['hinf']:.4f}" in text
    assert f"ρ = {x['lifted']['error_spectral_radius']:.6f} on the errors" in text
    assert f"‖·‖₂ = {x['lifted']['error_map_norm']:.4f}" in text
    slowest = x["slowest_modes"][0]
    row = re.search(r"decay \(trials\)\n\s+(\S+)\s+(\S+)\s+(\S+)", text)
    assert row is not None
    assert float(row[1]) == pytest.approx(slowest["abs"], abs=1e-6)
    assert float(row[2]) == pytest.approx(slowest["frequency_hz"], abs=0.01)
    assert float(row[3]) == pytest.approx(slowest["decay_samples"] / 40, rel=1e-3)


def test_design_json_and_out_give_the_full_analysis(spec_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "analysis.json"
    proc = _cli("design", str(spec_file), "--json", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    printed, written = json.loads(proc.stdout), json.loads(out.read_text())
    assert printed == written and set(printed["axes"]) == {"x", "y"}
    assert "eigenvalues" in printed["axes"]["x"]


def test_design_json_is_strict_json_when_a_mode_never_decays(tmp_path: Path) -> None:
    # Section 3.2's estimator keeps the internal model's mode at z = 1 (decay_samples inf in Python): JSON's null
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"scheme": {"mode": "ilc", "models": 1, "error_path": "previous"}, "axes": {"x": {}}}))
    proc = _cli("design", str(spec), "--json")
    assert proc.returncode == 0, proc.stderr
    printed = json.loads(proc.stdout, parse_constant=lambda name: pytest.fail(f"{name} in the JSON"))
    modes = printed["axes"]["x"]["slowest_modes"]
    assert [mode["decay_samples"] is None for mode in modes] == [mode["abs"] >= 1 for mode in modes]


def test_run_prints_mse_at_trials_1_10_50_and_the_last(spec_file: Path) -> None:
    proc = _cli("run", str(spec_file))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert "60 trials, MSE" in lines[0]
    assert lines[1].split() == ["trial", "MSE", "axis", "x", "axis", "y"]
    assert [line.split()[0] for line in lines[2:6]] == ["1", "10", "50", "60"]
