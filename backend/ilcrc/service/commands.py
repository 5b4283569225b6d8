"""The service's CLI verbs: `ilcrc serve`, and `submit`, `runs`, `show` over `ilcrc.client`."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

__all__ = ["register"]

DEFAULT_URL = "http://127.0.0.1:8000"


def register(subparsers: Any) -> None:
    """Add `serve`, `submit`, `runs` and `show` to the `ilcrc` parser's sub-commands."""
    p = subparsers.add_parser("serve", help="start the API, the dashboard and the 3D view")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8000)
    p.add_argument("--db", type=Path, help="SQLite file (default: ILCRC_DATABASE_URL, else the user data directory)")
    p.add_argument("--viewer-port", type=int, default=8080)
    p.add_argument("--workers", type=int, default=None, help="runs at a time (default: the number of cores)")
    p.set_defaults(func=_serve)

    url_help = f"service URL (default: ILCRC_URL, else {DEFAULT_URL})"
    p = subparsers.add_parser("submit", help="submit a spec to a running service")
    p.add_argument("spec")
    p.add_argument("--wait", action="store_true", help="follow the run to its end and print its summary")
    p.add_argument("--name")
    p.add_argument("--tag", action="append", default=[], help="a tag (repeatable)")
    p.add_argument("--url", help=url_help)
    p.set_defaults(func=_submit)

    p = subparsers.add_parser("runs", help="list the service's runs")
    p.add_argument("--status")
    p.add_argument("--tag")
    p.add_argument("--limit", type=int, default=50)
    p.add_argument("--url", help=url_help)
    p.set_defaults(func=_runs)

    p = subparsers.add_parser("show", help="print one run as JSON")
    p.add_argument("id", type=int)
    p.add_argument("--url", help=url_help)
    p.set_defaults(func=_show)


def _serve(args: argparse.Namespace) -> int:
    from pydantic import ValidationError

    from .serve import serve
    from .settings import Settings

    values: dict[str, Any] = {"host": args.host, "port": args.port, "viewer_port": args.viewer_port}
    if args.workers is not None:
        values["workers"] = args.workers
    try:
        settings = Settings.for_sqlite_file(args.db, **values) if args.db else Settings(**values)
    except ValidationError as exc:
        problems = "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in exc.errors())
        raise SystemExit(f"ilcrc serve: {problems}") from None
    serve(settings)
    return 0


def _client(args: argparse.Namespace) -> Any:
    from ..client import Client

    return Client(args.url or os.environ.get("ILCRC_URL") or DEFAULT_URL)


def _call(args: argparse.Namespace, action: Any) -> int:
    """Run `action(client)`; an API error becomes a message on stderr and exit status 1."""
    from ..client import ApiError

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
    return (f"{run['id']:>5}  {run['status']:<9}  {scheme['mode']}-{scheme['models']}-{scheme['error_path']:<8}  "
            f"{mse}  {run['name']}")  # fmt: skip


def _submit(args: argparse.Namespace) -> int:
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


def _runs(args: argparse.Namespace) -> int:
    def action(api: Any) -> None:
        page = api.runs(status=args.status, tag=args.tag, limit=args.limit)
        for run in page["data"]:
            print(_line(run))
        print(f"{len(page['data'])} of {page['count']} runs")

    return _call(args, action)


def _show(args: argparse.Namespace) -> int:
    return _call(args, lambda api: print(json.dumps(api.run(args.id), indent=1)))
