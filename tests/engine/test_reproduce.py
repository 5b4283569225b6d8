"""`ilcrc reproduce`: the figures, the overlay and the computed trends."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ilcrc.engine.reproduce import reproduce


@pytest.mark.slow
def test_reproduce_writes_figures_and_computes_the_trends(tmp_path: Path) -> None:
    summary = reproduce(tmp_path, trials=30)
    for fig in range(15, 22):
        assert (tmp_path / f"fig{fig}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "overlay.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "trends.json").read_text()) == json.loads(json.dumps(summary))
    text = (tmp_path / "trends.md").read_text()
    for condition in ("nominal", "lab"):
        rows = summary["variants"][condition]
        assert len(rows) == 7 and all(len(r["mse"]) == 30 for r in rows.values())
        trends = {t["id"]: t for t in summary["trends"][condition]}
        assert set(trends) == {"i", "ii", "iii", "iv"}
        # every verdict follows from its own numbers: a pair inside its resolution reads "no difference"
        for e in trends["i"]["evidence"]:
            assert e["a_value"] == rows[e["a"]]["final_mse"]
            assert e["verdict"] == "no difference" or e["holds"] == (e["a_value"] < e["b_value"])
        for e in trends["iv"]["evidence"]:
            assert e["a_value"] == rows[e["a"]]["mean_seen_effort"] <= rows[e["a"]]["mean_effort"]
            resolved = abs(e["a_value"] - e["b_value"]) > trends["iv"]["resolution"] * rows[e["a"]]["effort_floor"]
            assert e["verdict"] == ("no difference" if not resolved else "holds" if e["holds"] else "does not hold")
            assert e["holds"] == (resolved and e["a_value"] > e["b_value"])
        for t in trends.values():
            if t["id"] != "ii":
                majority = [
                    v
                    for v in ("holds", "does not hold", "no difference")
                    if sum(e["verdict"] == v for e in t["evidence"]) > len(t["evidence"]) / 2
                ]
                assert t["verdict"] == (majority[0] if majority else "mixed")
            heading = "does NOT hold" if t["verdict"] == "does not hold" else t["verdict"]
            assert f"({t['id']}) {t['statement']}: {heading}" in text
        assert all(r["rate_2_10"]["rate"] < 1 for r in rows.values())
