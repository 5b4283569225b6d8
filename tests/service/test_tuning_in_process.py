"""A tuning in this process (`studies.in_process`, `ilcrc reproduce --rig --tuned`): seeded like a service
tuning, its best is the feasible evaluation of lowest objective, which a fresh engine run of its weights
gives again; the CLI tables the tuned trends beside the default ones and refuses options it cannot use."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ilcrc.engine import run as engine_run
from ilcrc.engine.defaults import VARIANTS
from ilcrc.service.studies.in_process import WEIGHTS, tune
from ilcrc.service.studies.space import apply

pytestmark = pytest.mark.slow  # left out of --quick: tunings of real runs, in process

SPEC = {
    "scheme": {"mode": "rc", "models": 1, "error_path": "current"},
    "trials": 15,
    "axes": {"x": {}},
    "rig": {"friction": {}},
}


def test_an_in_process_tuning_is_seeded_and_its_best_is_its_lowest_feasible_run() -> None:
    first = tune(SPEC, WEIGHTS, evaluations=6, seed=3, startup=3)
    again = tune(SPEC, WEIGHTS, evaluations=6, seed=3, startup=3)
    other = tune(SPEC, WEIGHTS, evaluations=6, seed=4, startup=3)
    assert [e["params"] for e in first.evaluations] == [e["params"] for e in again.evaluations]
    assert [e["params"] for e in first.evaluations] != [e["params"] for e in other.evaluations]
    for e in first.evaluations:
        assert 1e-2 <= e["params"]["weights.q1"] <= 1e4 and 1e-3 <= e["params"]["weights.q2"] <= 10.0
    feasible = [e["value"] for e in first.evaluations if e["feasible"]]
    assert feasible and first.value == min(feasible)
    assert first.params is not None and first.result is not None
    direct = engine_run(apply(SPEC, first.params))
    assert first.value == math.log10(direct.mse[-1])  # the objective: log10 of the final MSE
    np.testing.assert_array_equal(first.result.mse, direct.mse)


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ilcrc.cli", *args], capture_output=True, text=True, timeout=600)


def test_reproduce_rig_tuned_tables_the_tuned_trends_beside_the_default(tmp_path: Path) -> None:
    proc = _cli("reproduce", "--rig", "--tuned", "2", "--trials", "10", "--conditions", "delay", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "trends.json").read_text())
    assert list(summary["conditions"]) == ["delay"] and list(summary["variants"]) == ["delay"]
    tuned = summary["tuned"]["variants"]["delay"]
    defaults = {v.scheme.key: v.weights.model_dump() for v in VARIANTS}
    assert set(tuned) == set(defaults)
    for key, row in tuned.items():
        assert row["weights"] != defaults[key] and row["weights"]["r"] == 1.0  # q1, q2 tuned, r kept
        assert summary["variants"]["delay"][key]["weights"] == defaults[key]
    assert {t["id"] for t in summary["tuned"]["trends"]["delay"]} == {"i", "ii", "iii", "iv"}
    text = (tmp_path / "trends.md").read_text()
    assert "| delay | " in text and "| delay, tuned | " in text and "#### delay, weights re-tuned" in text


def test_reproduce_refuses_tuned_without_rig_and_an_unknown_condition(tmp_path: Path) -> None:
    proc = _cli("reproduce", "--tuned", "3", "--out", str(tmp_path))
    assert proc.returncode == 2 and "--tuned: needs --rig" in proc.stderr
    proc = _cli("reproduce", "--rig", "--conditions", "friction,wind", "--out", str(tmp_path))
    assert proc.returncode == 2 and "conditions: unknown ['wind']" in proc.stderr
    proc = _cli("reproduce", "--rig", "--tuned", "0", "--out", str(tmp_path))
    assert proc.returncode == 2 and "--tuned: 0 evaluations" in proc.stderr
