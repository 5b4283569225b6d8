"""`ilcrc serve | db | backup | run | design | reproduce | bench | submit | runs | show | sweep | export | import |
rig`.

The argument parser; the verbs are in `commands`, and a verb imports the engine or the service only when it
runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import commands
from .version import __version__

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ilcrc", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"ilcrc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="design and simulate a spec")
    p.add_argument("spec")
    p.add_argument("--out", help="write the result as JSON")
    p.add_argument("--signals", action="store_true", help="include every trial's r, y, u, e in --out")
    p.set_defaults(func=commands.run)
    p = sub.add_parser("design", help="design and analyse a spec (eigenvalues, ||H||, lifted map)")
    p.add_argument("spec")
    p.add_argument("--json", action="store_true", help="print the full analysis as JSON instead of the summary")
    p.add_argument("--out", help="write the full analysis as JSON")
    p.set_defaults(func=commands.design)
    p = sub.add_parser("reproduce", help="run the seven variants of Figures 15-21 and compute the trends")
    p.add_argument("--out", required=True)
    p.add_argument("--trials", type=int, default=200)
    p.add_argument(
        "--baselines", action="store_true", help="also the classical ILC/RC baselines and the band-limited models"
    )
    p.add_argument(
        "--rig", action="store_true", help="instead: the four trends under each rig effect alone and all together"
    )
    p.add_argument(
        "--tuned",
        type=int,
        metavar="EVALS",
        help="with --rig: also re-tune q1, q2 per condition and variant (Optuna TPE, EVALS runs each)",
    )
    p.add_argument("--seed", type=int, default=0, help="with --tuned: the sampler's seed")
    p.add_argument(
        "--conditions", metavar="NAMES", help="with --rig: only these conditions, comma-separated (default: all)"
    )
    p.set_defaults(func=commands.reproduce)
    p = sub.add_parser(
        "bench",
        add_help=False,
        help="engine speed against scipy / python-control baselines "
        "(bench/engine.py of a source checkout; `ilcrc bench --help` for its options)",
    )
    p.set_defaults(func=commands.bench)  # its arguments are bench/engine.py's: see `main`
    _service_verbs(sub)
    _rig_verbs(sub)
    return parser


def _rig_verbs(sub: argparse._SubParsersAction) -> None:
    """From the designs to a rig and back (issue 29): export a controller, bridge it to a rig, simulate a rig, import
    measured trials."""
    p = sub.add_parser("export", help="export a designed controller for a rig: JSON, MAT or C99 (docs/design.md 3.7)")
    p.add_argument("spec", nargs="?", help="a spec file to design (or --run)")
    p.add_argument("--run", type=int, help="a run stored in the service instead (see --url)")
    p.add_argument("--format", choices=["json", "mat", "c"], required=True)
    p.add_argument("--out", required=True, type=Path, help="the directory to write the files into")
    p.add_argument("--url", help=f"with --run: service URL (default: ILCRC_URL, else {commands.DEFAULT_URL})")
    p.set_defaults(func=commands.export)

    p = sub.add_parser("import", help="a file of measured trials (CSV, NPZ, MAT) as a measured run of a design run")
    p.add_argument("file", type=Path)
    p.add_argument("--design", type=int, required=True, help="the design run the trials were measured against")
    p.add_argument("--name")
    p.add_argument("--tag", action="append", default=[], help="a tag (repeatable)")
    p.add_argument("--url", help=f"service URL (default: ILCRC_URL, else {commands.DEFAULT_URL})")
    p.set_defaults(func=commands.import_file)

    rig = sub.add_parser("rig", help="run a designed controller against a rig over UDP, or simulate a rig")
    verbs = rig.add_subparsers(dest="rig_command", required=True)
    p = verbs.add_parser("bridge", help="the run's controller per sample for a rig, its trials into the service")
    p.add_argument("--run", type=int, required=True, help="the design run (its spec's controller)")
    p.add_argument("--listen", required=True, help="HOST:PORT to receive the rig's datagrams on (port 0: any free)")
    p.add_argument("--trials", type=int, help="trials to keep (default: the run's)")
    p.add_argument("--compiled", type=Path, help="a shared library built from `ilcrc export --format c` to step")
    p.add_argument("--on-miss", choices=["hold", "stop"], default="hold", help="lost measurements: hold y, or stop")
    p.add_argument("--idle-timeout", type=float, default=10.0, help="seconds of silence that end the run")
    p.add_argument("--url", help=f"service URL (default: ILCRC_URL, else {commands.DEFAULT_URL})")
    p.set_defaults(func=commands.rig_bridge)
    p = verbs.add_parser("simulate", help="the engine's plant and rig effects as a rig for `ilcrc rig bridge`")
    p.add_argument("--spec", required=True, help="the spec file (the design run's spec)")
    p.add_argument("--connect", required=True, help="HOST:PORT of the bridge")
    p.add_argument("--realtime", action="store_true", help="at the plant's sample rate (default: lockstep)")
    p.add_argument("--deadline-ms", type=float, help="real time: the reply's deadline after the tick (default dt)")
    p.add_argument("--on-late", choices=["hold", "stop"], default="hold", help="a missed deadline: hold u, or stop")
    p.add_argument("--trials", type=int, help="trials to run (default: the spec's)")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds without an answer that end the run")
    p.add_argument("--json", type=Path, help="write the report (round trips, jitter, counts) as JSON")
    p.set_defaults(func=commands.rig_simulate)


def _service_verbs(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="start the API, the dashboard and the 3D view")
    # Each flag overrides its ILCRC_* variable (service/settings.py); unset, the environment or the default holds.
    p.add_argument("--host", help="address to bind (ILCRC_HOST; default 127.0.0.1)")
    p.add_argument("--port", type=int, help="API and dashboard port (ILCRC_PORT; default 8000)")
    p.add_argument("--db", type=Path, help="SQLite file (default: ILCRC_DATABASE_URL, else the user data directory)")
    p.add_argument("--viewer-port", type=int, help="3D view port, 0 for a free one (ILCRC_VIEWER_PORT; default 8080)")
    p.add_argument("--workers", type=int, help="runs at a time (ILCRC_WORKERS; default: the CPUs this process may use)")
    p.add_argument("--print-config", action="store_true", help="print the settings as resolved and exit")
    p.set_defaults(func=commands.serve)

    db_help = "SQLite file (default: ILCRC_DATABASE_URL, else the user data directory)"
    p = sub.add_parser("db", help="the database's schema: current | check | upgrade (`ilcrc serve` upgrades too)")
    p.add_argument(
        "action",
        choices=["current", "check", "upgrade"],
        help="current: print its revision and this version's newest; check: exit 0 if current, 1 if behind, "
        "2 if newer; upgrade: migrate it to this version's newest",
    )
    p.add_argument("--db", type=Path, help=db_help)
    p.set_defaults(func=commands.db)

    p = sub.add_parser("backup", help="copy every store of the service (SQLite) into a new folder, while it runs")
    p.add_argument(
        "dir", help="the new folder (a data folder: `ilcrc serve --db DIR/ilcrc.db` serves it); - for a tar on stdout"
    )
    p.add_argument("--db", type=Path, help=db_help)
    p.set_defaults(func=commands.backup)

    url_help = f"service URL (default: ILCRC_URL, else {commands.DEFAULT_URL})"
    p = sub.add_parser("submit", help="submit a spec to a running service")
    p.add_argument("spec")
    p.add_argument("--wait", action="store_true", help="follow the run to its end and print its summary")
    p.add_argument("--name")
    p.add_argument("--tag", action="append", default=[], help="a tag (repeatable)")
    p.add_argument("--url", help=url_help)
    p.set_defaults(func=commands.submit)

    p = sub.add_parser("runs", help="list the service's runs")
    p.add_argument("--status")
    p.add_argument("--tag")
    p.add_argument("--limit", type=int, default=50)
    p.add_argument("--url", help=url_help)
    p.set_defaults(func=commands.runs)

    p = sub.add_parser("sweep", help="start a sweep (a JSON body of POST /api/sweeps) on a running service")
    p.add_argument("spec", help="the sweep file: spec, grid, sampling, conditions, ... (docs/api.md)")
    p.add_argument("--wait", action="store_true", help="follow it to its end and print every point and the best")
    p.add_argument("--json", help="with --wait: write the finished sweep as JSON to this file")
    p.add_argument("--url", help=url_help)
    p.set_defaults(func=commands.sweep)

    p = sub.add_parser("show", help="print one run as JSON")
    p.add_argument("id", type=int)
    p.add_argument("--url", help=url_help)
    p.set_defaults(func=commands.show)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if args.command == "bench":
        args.argv = rest
    elif rest:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    status: int = args.func(args)
    return status


if __name__ == "__main__":
    sys.exit(main())
