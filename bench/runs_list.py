"""A lab's year of runs: the runs list at 10 000 runs on SQLite and PostgreSQL, in process and in Chromium.

    .venv/bin/python bench/runs_list.py                       # 10 000 runs, SQLite and PostgreSQL, then Chromium
    .venv/bin/python bench/runs_list.py --runs 2000 --databases sqlite --no-browser

The store is filled through the service's own store functions (`repository.add_run`, sweeps and tunings
linked as the feeder links them): paper and classical sets, sweeps of a few hundred runs, tunings, single runs
with notes and lab conditions, over a year, most of them done. Then:

- in process (`TestClient(create_app(...))`, no worker processes): `GET /api/runs` for the filtered pages the
  dashboard asks for (a tag, a search, a scheme, a condition, a study's runs, sorted by final MSE, a deep page),
  each `--requests` times; printed: p50 and p99 in ms, and p99 against `GET /api/health` in the same run (the
  app's own floor: middleware and routing). Target: p99 <= 50 ms.
- in Chromium (`--browser`, on the SQLite store, a real `ilcrc serve`): the runs view's first paint (navigation
  start to the first page of rows drawn, and the browser's first contentful paint) and a tick (the click to
  the next frame with the row ticked), medians. Targets: first paint <= 1 s, a tick <= 50 ms.

Timings on a shared machine are noisy: the load average is printed beside them.
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime, timedelta
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # tests.support: the throwaway PostgreSQL server, the live service, Chromium

from fastapi.testclient import TestClient  # noqa: E402
from sqlalchemy.orm import Session  # noqa: E402

from ilcrc import __version__  # noqa: E402
from ilcrc.engine import VARIANTS, catalog  # noqa: E402
from ilcrc.service import repository as repo  # noqa: E402
from ilcrc.service.app import create_app  # noqa: E402
from ilcrc.service.db import make_engine, upgrade_to_head  # noqa: E402
from ilcrc.service.models import RunStatus, Sampler  # noqa: E402
from ilcrc.service.settings import Settings  # noqa: E402
from tests.support.scripted_executor import ScriptedExecutor  # noqa: E402

HEADERS = {"X-Requested-With": "ilcrc"}
LAB = {"true_plant": {"gain": 1.3}, "noise": {"std": 1e-5, "seed": 1}}
RIG = {"rig": {"friction": {}, "saturation": {"limit": 8.0}}}
SPAN = timedelta(days=365)


def _status(rng: random.Random) -> str:
    draw = rng.random()
    return RunStatus.failed if draw < 0.03 else RunStatus.cancelled if draw < 0.05 else RunStatus.done


def fill(url: str, runs: int, seed: int = 0) -> dict[str, int]:
    """`runs` runs in the store at `url` (migrated to head first); how many runs of each kind it made."""
    engine = make_engine(url)
    upgrade_to_head(engine, Settings().migrations_dir)
    rng = random.Random(seed)
    families = [f["family"] for f in catalog()["families"]]
    start = datetime.now(UTC) - SPAN
    made = {"paper": 0, "classical": 0, "sweep": 0, "tuning": 0, "single": 0}
    with Session(engine) as session:
        n = 0

        def add(spec: dict, scheme: dict, name: str, tags: list[str], notes: str = "") -> repo.Run:
            nonlocal n
            run = repo.add_run(
                session,
                spec=spec,
                scheme=scheme,
                trials=spec.get("trials", 200),
                engine_version=__version__,
                name=name,
                tags=tags,
                notes=notes,
            )
            run.created_at = start + SPAN * (n / runs)
            run.status = _status(rng)
            if run.status == RunStatus.done:
                final = 10 ** rng.uniform(-12, -6)
                run.first_mse, run.final_mse, run.min_mse = 1e-3, final, final * rng.uniform(0.5, 1)
                run.mean_effort, run.slowest_mode = rng.uniform(1, 5), rng.uniform(0.99, 1)
                run.trials_done = run.trials
            run.finished_at = run.created_at
            n += 1
            return run

        while n < runs:
            before = n
            kind = rng.choices(["paper", "classical", "sweep", "tuning", "single"], [2, 1, 3, 1, 4])[0]
            if kind == "paper":
                for v in VARIANTS:
                    scheme = v.scheme.model_dump()
                    add({"scheme": scheme}, scheme, f"fig{v.figure} {v.scheme.key}", ["paper"], f"Fig. {v.figure}")
            elif kind == "classical":
                for family in families:
                    spec = {"scheme": {"family": family}}
                    add(spec, {"family": family, "mode": "rc" if "rc" in family else "ilc"}, family, ["classical"])
            elif kind in ("sweep", "tuning"):
                v = rng.choice(VARIANTS)
                scheme = v.scheme.model_dump()
                size = rng.randint(40, 400) if kind == "sweep" else rng.randint(10, 60)
                study = repo.create_study(
                    session,
                    kind=kind,
                    sampler=Sampler.grid if kind == "sweep" else Sampler.tpe,
                    name=f"{kind} {v.scheme.key}",
                    request={"spec": {"scheme": scheme}},
                    total=size,
                    points=[],
                )
                study.status, study.created_at = "done", start + SPAN * (n / runs)
                lab = rng.random() < 0.5
                for i in range(min(size, runs - n)):
                    q1 = 10 ** rng.uniform(-1, 3)
                    spec = {
                        "scheme": scheme,
                        "weights": {"q1": q1, "q2": 0.01, "r": 1.0},
                        **(LAB if lab and i % 2 else {}),
                    }
                    run = add(spec, scheme, f"{kind} q1={q1:.3g}", [kind, f"{kind}-{study.number}"])
                    repo.add_point(session, study_id=study.id, number=i, params={"weights.q1": q1})
                    repo.link_study_run(session, study=study, point=i, condition=0, run=run)
            else:
                v = rng.choice(VARIANTS)
                scheme = v.scheme.model_dump()
                extra = rng.choice([{}, {}, LAB, RIG])
                add(
                    {"scheme": scheme, **extra},
                    scheme,
                    f"try {v.scheme.key} {n}",
                    rng.choice([[], ["mine"], ["lab"]]),
                    rng.choice(["", "slow at 17 Hz", "baseline for the lab", "after the belt change"]),
                )
            made[kind] += n - before
            if n % 2000 < 20:
                session.commit()
        session.commit()
    if engine.dialect.name == "postgresql":  # what autovacuum does within a minute of a bulk change like this one:
        # the planner's statistics, which a year's store has and a store filled a moment ago lacks
        with engine.connect().execution_options(isolation_level="AUTOCOMMIT") as connection:
            connection.exec_driver_sql("VACUUM ANALYZE")
    engine.dispose()
    return made


QUERIES = [
    ("the first page", {}),
    ("tag sweep-3", {"tag": "sweep-3"}),
    ("search fig15", {"q": "fig15"}),
    ("search 'slow 17'", {"q": "slow 17"}),
    ("scheme rc-2-current", {"mode": "rc", "models": 2, "error_path": "current"}),
    ("family plug-in-rc", {"family": "plug-in-rc"}),
    ("condition 'gain 1.3, noise 10 µm'", {"condition": "gain 1.3, noise 10 µm"}),
    ("single runs, done", {"origin": "single", "status": "done"}),
    ("done, by final MSE", {"status": "done", "sort": "final_mse"}),
    ("page 40 (offset 4000)", {"offset": 4000}),
    ("ids of a bookmark (30)", {"ids": ",".join(str(i) for i in range(2, 9000, 300))}),
]


def _percentile(values: list[float], p: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(p / 100 * (len(ordered) - 1)))]


def _timed(call: Callable[[], object], requests: int) -> list[float]:
    call()  # the first request fills the caches (statements, pages of the file)
    out = []
    for _ in range(requests):
        t0 = time.perf_counter()
        call()
        out.append(1e3 * (time.perf_counter() - t0))
    return out


def in_process(url: str, requests: int) -> None:
    settings = Settings(database_url=url, viewer_port=None, workers=1, allowed_hosts=["testserver"])
    with TestClient(
        create_app(settings, executor=ScriptedExecutor()), base_url="http://testserver", headers=HEADERS
    ) as c:
        health = _timed(lambda: c.get("/api/health").raise_for_status(), requests)
        floor = _percentile(health, 99)
        print(f"  {'GET /api/health (the floor)':40s} p50 {statistics.median(health):6.1f} ms  p99 {floor:6.1f} ms")
        worst = 0.0
        for label, params in QUERIES:
            params = {"limit": 100, **params}
            count = c.get("/api/runs", params=params).json()["count"]
            times = _timed(lambda params=params: c.get("/api/runs", params=params).raise_for_status(), requests)
            p99 = _percentile(times, 99)
            worst = max(worst, p99)
            print(
                f"  {label:40s} p50 {statistics.median(times):6.1f} ms  p99 {p99:6.1f} ms  "
                f"({p99 / floor:4.1f}x health; {count} match)"
            )
        for path in ("/api/runs/facets", "/api/runs/newest?tag=paper", "/api/runs/newest?tag=classical"):
            times = _timed(lambda path=path: c.get(path).raise_for_status(), requests)
            print(f"  GET {path:36s} p50 {statistics.median(times):6.1f} ms  p99 {_percentile(times, 99):6.1f} ms")
        print(f"  worst filtered page p99: {worst:.1f} ms (target 50 ms): {'met' if worst <= 50 else 'NOT met'}")


def in_chromium(db: Path, ticks: int) -> None:
    from playwright.sync_api import sync_playwright

    from tests.support.live_server import live_service
    from tests.viewer.browser import ARGS, CHROMIUM

    tmp = tempfile.TemporaryDirectory()
    with tmp, live_service(Path(tmp.name), db_path=db, workers=1) as svc, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 1440, "height": 900})
        paints, contentful = [], []
        for _ in range(5):
            page.goto(f"{svc.url}/?view=runs")
            page.wait_for_function("() => window.ilcrcRuns?.firstRowsAt > 0")
            t = page.evaluate("""() => ({rows: window.ilcrcRuns.firstRowsAt,
                fcp: performance.getEntriesByName('first-contentful-paint')[0]?.startTime})""")
            paints.append(t["rows"])
            contentful.append(t["fcp"])
        first = statistics.median(paints)
        print(
            f"  first paint of the runs view: median {first:.0f} ms (runs {min(paints):.0f}-{max(paints):.0f}); "
            f"first contentful paint {statistics.median(contentful):.0f} ms "
            f"(target 1000 ms: {'met' if first <= 1000 else 'NOT met'})"
        )
        boxes = page.locator("#runs-table tbody td.sel input")
        times = [
            boxes.nth(i).evaluate("""box => new Promise(done => {
                const t0 = performance.now(); box.click();
                requestAnimationFrame(() => setTimeout(() => done(performance.now() - t0)));
            })""")
            for i in range(ticks)
        ]
        tick = statistics.median(times)
        print(
            f"  a tick (click to the next frame): median {tick:.1f} ms, p95 {_percentile(times, 95):.1f} ms over "
            f"{ticks} ticks (target 50 ms: {'met' if tick <= 50 else 'NOT met'})"
        )
        browser.close()


@contextmanager
def database(kind: str, folder: Path) -> Iterator[str]:
    if kind == "sqlite":
        yield f"sqlite:///{folder / 'runs.db'}"
        return
    from tests.support.postgres import postgres_server

    with postgres_server() as pg:
        yield pg.new_database()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--requests", type=int, default=200, help="requests per query")
    parser.add_argument("--databases", default="sqlite,postgresql")
    parser.add_argument("--no-browser", action="store_true", help="skip the Chromium figures")
    parser.add_argument("--ticks", type=int, default=30)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for kind in args.databases.split(","):
            with database(kind, folder) as url:
                t0 = time.perf_counter()
                made = fill(url, args.runs)
                took = time.perf_counter() - t0
                print(f"{kind}: {args.runs} runs made through the store in {took:.0f} s, by kind {made}")
                in_process(url, args.requests)
        if not args.no_browser:
            db = folder / "runs.db"
            if not db.exists():
                fill(f"sqlite:///{db}", args.runs)
            print(f"Chromium, {args.runs} runs (SQLite):")
            in_chromium(db, args.ticks)
    print(f"load average (1 min) at the end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
