"""Tune q1 and q2 (r = 1) of each of the seven variants on the gantry with the service's Optuna tunings,
and compare with the documented default weights scored the same way in the same service.

The rule is `scripts/choose_weights.py`'s (docs/weights.md): each point runs on the nominal plant and in
lab conditions (`LAB_CONDITIONS`); it is admissible when the nominal run learns (ILC: MSE at trial 200
below 1e-3 x trial 1; RC: below trial 1) and the lab run does not diverge (below trial 1); its score is
the lab MSE at trial 200. The tuning searches q1 in [0.01, 10000] (`--q1 LO HI`: another range) and q2 in
[0.001, 1] (`--q2 LO HI`), both log-uniform: a space whose interior holds every documented default (the grid's
q1 = 0.1 and 1000 and q2 = 0.01 are its edges, where a continuous search can approach a default but not reach it),
for `--evaluations` evaluations minimising log10 of the lab MSE
(`scored_on: 1`), with the admissibility as constraints (the built-in stable and not-diverged ones, and
for ILC `trials_to_target` <= 200 at target 1e-3). Its tuned weights are the admissible evaluation with
the lowest lab MSE.

    .venv/bin/python scripts/tune_weights.py                    # all seven, on a local service it starts
    .venv/bin/python scripts/tune_weights.py --url http://127.0.0.1:8000 ilc-2-previous
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bench/ from a checkout

from bench.load import local_service
from ilcrc.engine import VARIANTS, default_weights
from ilcrc.engine.defaults import LAB_CONDITIONS, Variant

Q1 = (0.01, 10000.0)
Q2 = (0.001, 1.0)
CONDITIONS = [{}, LAB_CONDITIONS]
HEADERS = {"X-Requested-With": "ilcrc"}


def admissible_score(mode: str, nominal: dict[str, Any], lab: dict[str, Any]) -> float | None:
    """choose_weights.py's score of a point from its two runs' metrics: the lab final MSE, or None if
    the point is not admissible (or a run did not finish)."""
    if nominal["final_mse"] is None or lab["final_mse"] is None:
        return None
    needed = 1e-3 if mode == "ilc" else 1.0
    learns = nominal["final_mse"] / nominal["first_mse"] < needed
    holds = lab["final_mse"] / lab["first_mse"] < 1.0
    return float(lab["final_mse"]) if learns and holds else None


def tuning_body(
    scheme: dict[str, Any],
    *,
    evaluations: int,
    seed: int,
    q1: tuple[float, float] = Q1,
    q2: tuple[float, float] = Q2,
) -> dict[str, Any]:
    """The POST /api/tunings body for one variant."""
    budget = {"trials_to_target": 200} if scheme["mode"] == "ilc" else {}
    return {
        "spec": {"scheme": scheme},
        "space": {"weights.q1": {"log": list(q1)}, "weights.q2": {"log": list(q2)}},
        "conditions": CONDITIONS,
        "objective": "final_mse",
        "scored_on": 1,
        "budget": budget,
        "evaluations": evaluations,
        "seed": seed,
        "name": f"tune {scheme['mode']}-{scheme['models']}-{scheme['error_path']}",
        "tags": ["tune-weights"],
    }


def _wait(client: httpx.Client, path: str, done: set[str]) -> dict[str, Any]:
    while True:
        view = client.get(path).json()
        if view["status"] in done:
            return view
        time.sleep(2.0)


def _default_score(client: httpx.Client, variant: Variant) -> tuple[dict[str, Any], float | None]:
    """The documented default weights' score, from a nominal and a lab run through the same service."""
    scheme, weights = variant.scheme.model_dump(), default_weights(variant.scheme).model_dump()
    metrics = []
    for condition in CONDITIONS:
        run = client.post("/runs", json={"spec": {"scheme": scheme, "weights": weights, **condition}}).json()
        view = _wait(client, f"/runs/{run['id']}", {"done", "failed", "cancelled"})
        mse = client.get(f"/runs/{run['id']}/metrics").json()["mse"] if view["status"] == "done" else [None]
        metrics.append({"final_mse": mse[-1], "first_mse": mse[0]})
    return weights, admissible_score(scheme["mode"], *metrics)


def _row(cells: list[str]) -> str:
    return f"| {' | '.join(cells)} |"


@contextlib.contextmanager
def _service(url: str | None, workers: int) -> Iterator[str]:
    if url is not None:
        yield url
        return
    with local_service(workers=workers, ready_timeout_s=600.0) as started:  # a loaded machine starts slowly
        yield started.url


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("variants", nargs="*", help="variant keys (default: all seven)")
    parser.add_argument("--url", help="a running service (default: start one on a temporary database)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--evaluations", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--q1", type=float, nargs=2, default=Q1, metavar=("LO", "HI"), help="q1's log range")
    parser.add_argument("--q2", type=float, nargs=2, default=Q2, metavar=("LO", "HI"), help="q2's log range")
    args = parser.parse_args()
    chosen = [v for v in VARIANTS if not args.variants or v.scheme.key in args.variants]
    with _service(args.url, args.workers) as url, httpx.Client(base_url=f"{url}/api", timeout=60, headers=HEADERS) as c:
        started = time.monotonic()
        tunings = {}
        for variant in chosen:
            response = c.post(
                "/tunings",
                json=tuning_body(
                    variant.scheme.model_dump(),
                    evaluations=args.evaluations,
                    seed=args.seed,
                    q1=tuple(args.q1),
                    q2=tuple(args.q2),
                ),
            )
            response.raise_for_status()
            tunings[variant.scheme.key] = response.json()["id"]
        defaults = {v.scheme.key: _default_score(c, v) for v in chosen}
        columns = ["variant", "default q1, q2", "default lab MSE", "tuned q1, q2", "tuned lab MSE"]
        columns += ["tuned / default", "tuned <= default", "best at evaluation", "evaluations"]
        print(_row(columns))
        print(_row(["---"] * len(columns)))
        for variant in chosen:
            key, mode = variant.scheme.key, variant.scheme.mode
            view = _wait(c, f"/tunings/{tunings[key]}", {"done", "cancelled"})
            scored = [
                (score, e) for e in view["evaluations"] if (score := admissible_score(mode, *e["runs"])) is not None
            ]
            weights, default = defaults[key]
            fmt = lambda x: "not admissible" if x is None else f"{x:.3e}"  # noqa: E731
            if scored:
                score, best = min(scored, key=lambda s: s[0])
                q1, q2 = best["params"]["weights.q1"], best["params"]["weights.q2"]
                tuned, at = f"{q1:.4g}, {q2:.4g}", str(best["number"] + 1)
                ratio = "" if default is None else f"{score / default:.4f}"
                as_good = "yes" if default is None or score <= default else "no"
            else:
                score, tuned, at, ratio, as_good = None, "none admissible", "-", "", "no"
            used = view["progress"]["done"]
            print(
                _row(
                    [
                        key,
                        f"{weights['q1']:g}, {weights['q2']:g}",
                        fmt(default),
                        tuned,
                        fmt(score),
                        ratio,
                        as_good,
                        at,
                        str(used),
                    ]
                )
            )
        print(f"{len(chosen)} tunings of {args.evaluations} evaluations in {time.monotonic() - started:.0f} s")


if __name__ == "__main__":
    main()
