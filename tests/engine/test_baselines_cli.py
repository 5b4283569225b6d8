"""`ilcrc reproduce --baselines` and `ilcrc design` of a baseline: what they write and print; the catalog's
families (what the dashboard builds its family selector from)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from ilcrc.engine import analyse, catalog
from ilcrc.engine.baselines import registered
from ilcrc.engine.baselines.reproduce import HARMONICS
from ilcrc.engine.defaults import VARIANTS

pytestmark = pytest.mark.slow  # left out of --quick: the CLI in a subprocess, whole sets

FAMILIES = [family.name for family in registered()]


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ilcrc.cli", *args], capture_output=True, text=True, timeout=600)


def test_reproduce_baselines_adds_the_families_and_the_band_limited_models(tmp_path: Path) -> None:
    proc = _cli("reproduce", "--baselines", "--trials", "12", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "trends.json").read_text())
    for condition in ("nominal", "lab"):
        rows = summary["baselines"][condition]
        assert list(rows) == list(FAMILIES)
        for row in rows.values():
            assert set(row["mse_at"]) == {"1", "10", "12"} and row["mean_effort"] > 0
            assert {"spectral_radius", "norm", "converges", "monotonic"} <= set(row["condition"])
        band = summary["band_limited"][condition]
        assert len(band) == len(VARIANTS) * (1 + len(HARMONICS))
        assert {r["states_per_channel"] for r in band.values()} == {200, *(2 * h + 1 for h in HARMONICS)}
    text = (tmp_path / "trends.md").read_text()
    assert "# Classical baselines" in text and "# Band-limited internal models" in text
    assert all(f"| {family} |" in text for family in FAMILIES)
    assert (tmp_path / "overlay.png").stat().st_size > 0


def test_design_of_a_baseline_prints_its_condition(tmp_path: Path) -> None:
    spec = {"scheme": {"family": "gradient"}, "axes": {"x": {}}}
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    proc = _cli("design", str(path))
    assert proc.returncode == 0, proc.stderr
    condition = analyse(spec)["axes"]["x"]["condition"]
    assert f"I - GL         ρ = {condition['spectral_radius']:.6f}, ‖·‖₂ = {condition['norm']:.4f}" in proc.stdout
    assert "converges, monotonically" in proc.stdout


def test_the_catalog_offers_each_family_with_its_defaults() -> None:
    families = {f["family"]: f for f in catalog()["families"]}
    assert list(families) == list(FAMILIES)
    for family in registered():
        parameters = families[family.name]["parameters"]
        assert {k: v["default"] for k, v in parameters.items()} == family.learning().model_dump()
        assert all(v["description"] for v in parameters.values())
    assert families["plug-in-rc"]["mode"] == "rc" and families["p-type"]["mode"] == "ilc"
