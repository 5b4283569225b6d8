"""The verbs of the `ilcrc` command line (`cli` parses the arguments and calls one of these).

Engine verbs: `run`, `design`, `reproduce`, `bench`; service verbs: `serve`, `db`, `backup`, and `submit`,
`runs`, `show` over `ilcrc.client`; `export` either way (a spec file here, `--run` from the service). Each verb
imports what it uses when it runs, so that `ilcrc runs` and every `--help` start without the engine (numpy,
scipy, python-control) or the service (FastAPI, SQLAlchemy).
"""

from __future__ import annotations

import argparse
import functools
import importlib.util
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = [
    "DEFAULT_URL",
    "backup",
    "bench",
    "db",
    "design",
    "export",
    "import_file",
    "reproduce",
    "rig_bridge",
    "rig_simulate",
    "run",
    "runs",
    "serve",
    "show",
    "submit",
]

DEFAULT_URL = "http://127.0.0.1:8000"
BENCH = Path(__file__).resolve().parents[2] / "bench" / "engine.py"
"""The engine benchmark of a source checkout (it is not part of the installed package)."""


def _engine_verb(verb: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """`verb`, with a spec's ValidationError or an EngineError printed on stderr as exit status 2."""

    def checked(args: argparse.Namespace) -> int:
        from pydantic import ValidationError

        from .engine import EngineError

        try:
            return verb(args)
        except ValidationError as exc:
            print(f"ilcrc: {format_validation_error(exc)}", file=sys.stderr)
        except EngineError as exc:
            print(f"ilcrc: {exc}", file=sys.stderr)
        return 2

    checked.__doc__ = verb.__doc__
    return checked


def format_validation_error(exc: Any) -> str:
    """One line per problem of a pydantic ValidationError: the dotted field path and pydantic's reason."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(x) for x in err["loc"]) or "spec"
        lines.append(f"  {loc}: {err['msg']}")
    return "invalid spec:\n" + "\n".join(lines)


def _load_spec(path: str) -> dict[str, Any]:
    try:
        spec: dict[str, Any] = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise SystemExit(f"ilcrc: no such spec file: {path}") from None
    except json.JSONDecodeError as exc:
        raise SystemExit(f"ilcrc: {path} is not valid JSON: {exc}") from None
    return spec


@_engine_verb
def run(args: argparse.Namespace) -> int:
    """Design and simulate a spec; print its summary and MSE at trials 1, 10, 50 and the last, write the
    result with --out."""
    from .engine import run as run_spec
    from .engine.presentation import mse_table
    from .engine.result import saturation_note

    result = run_spec(_load_spec(args.spec))
    s = result.summary()
    print(
        f"{result.spec['scheme']['mode']} models={result.spec['scheme']['models']} "
        f"{result.spec['scheme']['error_path']}: {result.trials} trials, "
        f"MSE {s['first_mse']:.3e} -> {s['final_mse']:.3e} (min {s['min_mse']:.3e}), "
        f"mean effort {s['mean_effort']:.3e}, design {result.timings['design_s']:.2f} s, "
        f"simulation {result.timings['simulate_s']:.2f} s"
    )
    if note := saturation_note(result):
        print(f"warning: {note}")
    print(mse_table(result))
    if args.out:
        Path(args.out).write_text(json.dumps(result.to_json(signals=args.signals)))
        print(f"wrote {args.out}")
    return 0


@_engine_verb
def design(args: argparse.Namespace) -> int:
    """Design and analyse a spec; print a summary per design (--json: the full report), write the report
    as JSON with --out: a float that is not finite as null, as the API answers it (JSON has no infinity)."""
    from pydantic_core import to_json

    from .engine import analyse
    from .engine.presentation import analysis_text

    report = analyse(_load_spec(args.spec))
    text = to_json(report, indent=1, inf_nan_mode="null").decode()
    if args.json:
        print(text)
    else:
        print(analysis_text(report))
    if args.out:
        Path(args.out).write_text(text)
        print(f"wrote {args.out}", file=sys.stderr if args.json else sys.stdout)
    return 0


@_engine_verb
def reproduce(args: argparse.Namespace) -> int:
    """The seven variants of Figures 15-21 and their trends (with --baselines the classical families and the
    band-limited models beside them), into --out; with --rig, their trends under each rig effect instead."""
    from .engine import EngineError
    from .engine.reproduce import reproduce as reproduce_figures
    from .engine.reproduce import reproduce_rig

    if not args.rig and (args.tuned is not None or args.conditions is not None):
        raise EngineError("--tuned" if args.tuned is not None else "--conditions", "needs --rig")
    if args.tuned is not None and args.tuned < 1:
        raise EngineError("--tuned", f"{args.tuned} evaluations: give at least 1")
    if args.rig:
        tune = None
        if args.tuned is not None:
            from .service.studies.in_process import tune_weights

            tune = functools.partial(tune_weights, evaluations=args.tuned, seed=args.seed)
        conditions = None if args.conditions is None else [c.strip() for c in args.conditions.split(",")]
        reproduce_rig(Path(args.out), trials=args.trials, log=print, conditions=conditions, tune=tune)
    else:
        reproduce_figures(Path(args.out), trials=args.trials, log=print, baselines=args.baselines)
    return 0


def bench(args: argparse.Namespace) -> int:
    """bench/engine.py of the source checkout, with the arguments that follow `ilcrc bench`."""
    if not BENCH.is_file():
        raise SystemExit(f"ilcrc bench: the benchmark is part of the source checkout, not of the package ({BENCH})")
    spec = importlib.util.spec_from_file_location("ilcrc_bench_engine", BENCH)
    if spec is None or spec.loader is None:
        raise SystemExit(f"ilcrc bench: cannot load {BENCH}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    status: int = module.main(args.argv, prog="ilcrc bench")
    return status


def _settings(args: argparse.Namespace, verb: str, **flags: Any) -> Any:
    """The service's settings: the environment, `--db`, then the flags that were given; a bad value ends
    the verb with one line (exit status 1)."""
    from pydantic import ValidationError

    from .service.settings import Settings

    values: dict[str, Any] = {name: value for name, value in flags.items() if value is not None}
    try:
        return Settings.for_sqlite_file(args.db, **values) if args.db else Settings(**values)
    except ValidationError as exc:
        problems = "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in exc.errors())
        raise SystemExit(f"ilcrc {verb}: {problems}") from None


def serve(args: argparse.Namespace) -> int:
    from .service.serve import serve

    flags = {"host": args.host, "port": args.port, "viewer_port": args.viewer_port, "workers": args.workers}
    settings = _settings(args, "serve", **flags)
    if args.print_config:
        print(json.dumps(settings.shown(), indent=1))
        return 0
    serve(settings)
    return 0


def db(args: argparse.Namespace) -> int:
    """`ilcrc db current | check | upgrade`: the database's schema revision against this version's newest
    (check: exit status 0 current, 1 behind or empty, 2 newer than this version), or the upgrade to it
    (each step logged; 2 if the database is newer, or cannot be opened)."""
    from sqlalchemy.exc import SQLAlchemyError

    from .service import logs, schema
    from .service.db import make_engine, sqlite_path
    from .service.store_errors import reason_of

    settings = _settings(args, "db")
    logs.configure(level=settings.log_level, fmt=settings.log_format)
    path = sqlite_path(settings.database_url)
    if args.action != "upgrade" and path is not None and not path.is_file():
        print(f"ilcrc db: there is no database at {path}", file=sys.stderr)
        return 1
    engine = make_engine(settings.database_url, busy_timeout_ms=settings.busy_timeout_ms)
    try:
        if args.action == "upgrade":
            before = schema.upgrade(engine, settings.migrations_dir)
            print(f"was: {before.line()}\nnow: {schema.state(engine, settings.migrations_dir).line()}")
            return 0
        now = schema.state(engine, settings.migrations_dir)
        print(now.line())
        if args.action == "check":
            return {"current": 0, "newer": 2}.get(now.standing, 1)
        return 0
    except schema.NewerSchema as exc:
        print(f"ilcrc db: {exc}", file=sys.stderr)
        return 2
    except SQLAlchemyError as exc:
        print(f"ilcrc db: cannot use the database: {reason_of(exc)}", file=sys.stderr)
        return 2
    finally:
        engine.dispose()


def backup(args: argparse.Namespace) -> int:
    """`ilcrc backup DIR`: every store the service writes, copied consistently into the new folder DIR, or
    with `-` as a tar stream on standard output (`service/backup.py`); exit status 2 with the reason if it
    cannot. What was copied is listed on standard error when the tar goes to standard output."""
    from .service.backup import BackupError, backup_tar
    from .service.backup import backup as take

    settings = _settings(args, "backup")
    to_stdout = args.dir == "-"
    try:
        manifest = backup_tar(settings, sys.stdout.buffer) if to_stdout else take(settings, Path(args.dir))
    except BackupError as exc:
        print(f"ilcrc backup: {exc}", file=sys.stderr)
        return 2
    for store in manifest["stores"]:
        where = store["name"] if to_stdout else f"{args.dir}/{store['name']}"
        print(f"{where}: {store['what']} (from {store['from']})", file=sys.stderr if to_stdout else sys.stdout)
    return 0


def _client(args: argparse.Namespace) -> Any:
    from .client import Client

    return Client(args.url or os.environ.get("ILCRC_URL") or DEFAULT_URL)


def _call(args: argparse.Namespace, action: Any) -> int:
    """Run `action(client)`; an API error becomes a message on stderr and exit status 1."""
    from .client import ApiError

    try:
        with _client(args) as api:
            action(api)
    except ApiError as exc:
        detail = exc.detail if isinstance(exc.detail, str) else json.dumps(exc.detail, indent=1)
        print(f"ilcrc: HTTP {exc.status}: {detail}", file=sys.stderr)
        return 1
    return 0


def _line(run: dict[str, Any]) -> str:
    s = run["summary"]
    scheme = run["scheme"]
    mse = f"final MSE {s['final_mse']:.3e}" if s else f"{run['progress']['trial']}/{run['progress']['trials']}"
    key = f"{scheme['mode']}-{scheme['models']}-{scheme['error_path']:<8}"
    return f"{run['id']:>5}  {run['status']:<9}  {key}  {mse}  {run['name']}"


def submit(args: argparse.Namespace) -> int:
    spec = json.loads(Path(args.spec).read_text())

    def action(api: Any) -> None:
        run = api.submit(spec, name=args.name, tags=args.tag)
        print(f"submitted run {run['id']} ({run['status']})", flush=True)
        if args.wait:
            run = api.wait(run["id"])
            print(_line(run))
            if run["error"]:
                print(f"error: {run['error']}")

    return _call(args, action)


def runs(args: argparse.Namespace) -> int:
    def action(api: Any) -> None:
        page = api.runs(status=args.status, tag=args.tag, limit=args.limit)
        for run in page["data"]:
            print(_line(run))
        print(f"{len(page['data'])} of {page['count']} runs")

    return _call(args, action)


def show(args: argparse.Namespace) -> int:
    return _call(args, lambda api: print(json.dumps(api.run(args.id), indent=1)))


def sweep(args: argparse.Namespace) -> int:
    """Start the sweep in `args.spec`; with --wait, a line per point and the best point at the end (exit
    status 1 if the sweep was cancelled)."""
    body = _json_file(args.spec)
    finished: dict[str, Any] = {}

    def action(api: Any) -> None:
        started = api.submit_sweep(body)
        total = started["progress"]["total"]
        print(f"submitted sweep {started['id']}: {total} points, {started['progress']['runs']} runs", flush=True)
        if not args.wait:
            return
        done = api.wait_sweep(started["id"], on_progress=lambda n, of: print(f"{n}/{of} points", flush=True))
        for point in done["points"]:
            print(_point_line(point))
        best = done["best"]
        print(f"best: {_point_line(best)}" if best else "best: no point is done, stable and within the budget")
        print(f"sweep {done['id']} {done['status']}")
        if args.json:
            Path(args.json).write_text(json.dumps(done, indent=1))
        finished.update(done)

    status = _call(args, action)
    return 1 if status == 0 and finished.get("status") == "cancelled" else status


def export(args: argparse.Namespace) -> int:
    """Write the designed controller of a spec file (designed here) or of a stored run (`--run`, the service's
    export) into --out as JSON, MAT or C99 (a header and a source)."""
    if (args.spec is None) == (args.run is None):
        raise SystemExit("ilcrc export: give a spec file or --run ID (one of them)")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.run is None:
        return _export_spec(args)
    files: dict[str, bytes] = {}

    def action(api: Any) -> None:
        data = api.controller(args.run, args.format)
        if args.format == "c":
            import io
            import zipfile

            with zipfile.ZipFile(io.BytesIO(data)) as archive:
                files.update({name: archive.read(name) for name in archive.namelist()})
        else:
            files[f"controller.{args.format}"] = data

    status = _call(args, action)
    _write_files(args.out, files)
    return status


@_engine_verb
def _export_spec(args: argparse.Namespace) -> int:
    from .export import controller_export, export_files

    _write_files(args.out, export_files(controller_export(_load_spec(args.spec)), args.format))
    return 0


def _write_files(out: Path, files: dict[str, bytes]) -> None:
    for name, data in files.items():
        (out / name).write_bytes(data)
        print(f"wrote {out / name}")


def import_file(args: argparse.Namespace) -> int:
    """Upload a file of measured trials as a measured run of --design; print it, or every refusal with its place."""
    try:
        data = args.file.read_bytes()
    except OSError as exc:
        raise SystemExit(f"ilcrc import: {exc}") from None

    def action(api: Any) -> None:
        run = api.import_measurements(args.design, data, name=args.name, tags=args.tag)
        print(
            f"measured run {run['id']} of run {args.design}: {run['progress']['trials']} trial(s), "
            f"final MSE {run['summary']['final_mse']:.3e}"
        )

    return _call(args, action)


def rig_bridge(args: argparse.Namespace) -> int:
    """Run the design run's controller against a rig on --listen; its finished trials into a measured run."""
    import socket

    from .client import ApiError
    from .export import spec_hash
    from .rig_link import address
    from .rig_link.bridge import Bridge
    from .rig_link.controllers import compiled_controllers, python_controllers
    from .rig_link.recorder import Recorder

    try:
        host, port = address(args.listen)
        with _client(args) as api:
            design = api.run(args.run)
            if design.get("kind") == "measured":
                raise ValueError(f"run {args.run} is measured: bridge its design run {design['design_run_id']}")
            controllers = python_controllers(design["spec"])
            if args.compiled is not None:
                problems = [problem for problem, _ in controllers]
                controllers = compiled_controllers(args.compiled, problems, spec_hash(design["spec"]))
            trials = args.trials or design["progress"]["trials"]
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind((host, port))
            source = {
                "tool": "ilcrc rig bridge",
                "listen": f"{host}:{sock.getsockname()[1]}",
                "on_miss": args.on_miss,
                "controller": "compiled" if args.compiled else "python",
            }
            recorder = Recorder(api, design_run_id=args.run, trials=trials, source=source)
            print(f"listening on {host}:{sock.getsockname()[1]} for run {args.run}'s controller", flush=True)
            bridge = Bridge(
                controllers,
                sock,
                recorder,
                ilc=design["scheme"]["mode"] == "ilc",
                trials=trials,
                on_miss=args.on_miss,
                idle_timeout=args.idle_timeout,
            )
            report = bridge.serve()
    except ApiError as exc:
        print(f"ilcrc: HTTP {exc.status}: {exc.detail}", file=sys.stderr)
        return 1
    except (ValueError, OSError) as exc:
        print(f"ilcrc rig bridge: {exc}", file=sys.stderr)
        return 2
    print(f"measured run {recorder.run_id}: {report.text()}", flush=True)
    if recorder.failure:
        print(f"ilcrc rig bridge: {recorder.failure}", file=sys.stderr)
        return 1
    return 0


@_engine_verb
def rig_simulate(args: argparse.Namespace) -> int:
    """The spec's plant and rig effects as a rig for the bridge at --connect; print (and --json) the report."""
    import socket

    from .rig_link import address
    from .rig_link.simulator import BridgeGone, RigSimulator

    try:
        peer = address(args.connect)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        deadline = None if args.deadline_ms is None else args.deadline_ms / 1000
        rig = RigSimulator(
            _load_spec(args.spec),
            sock,
            peer,
            realtime=args.realtime,
            deadline_s=deadline,
            on_late=args.on_late,
            trials=args.trials,
            timeout_s=args.timeout,
        )
        try:
            report = rig.run()
            status = 0
        except BridgeGone as exc:
            report, status = rig.report, 1
            report.ended = str(exc)
    except (ValueError, OSError) as exc:
        print(f"ilcrc rig simulate: {exc}", file=sys.stderr)
        return 2
    print(report.text(), flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps(report.summary(), indent=1))
    return status


def _json_file(path: str) -> Any:
    """The JSON in `path`; a message and exit status 2 if it is missing or not JSON."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise SystemExit(f"ilcrc: {path}: {exc}") from None


def _point_line(point: dict[str, Any]) -> str:
    params = " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in point["params"].items())
    if point["status"] != "done":
        return f"{point['index']:>4}  {point['status']:<9}  {params}  {point['error'] or ''}".rstrip()
    reached = point["trials_to_target"]
    return (
        f"{point['index']:>4}  {point['status']:<9}  {params}  final MSE {point['final_mse']:.3e}  "
        f"effort {point['mean_effort']:.3g}  target at trial {reached if reached else '-'}  "
        f"slowest mode {point['slowest_mode']:.6f}{'' if point['stable'] else ' (unstable)'}"
        f"{'  diverged' if point['diverged'] else ''}  run {point['run_id']}"
    )
