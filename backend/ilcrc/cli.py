"""`ilcrc serve | run | design | reproduce | bench | submit | runs | show`."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from . import __version__, bench
from .service.commands import register

__all__ = ["main"]


def _load_spec(path: str) -> dict[str, Any]:
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise SystemExit(f"ilcrc: no such spec file: {path}") from None
    except json.JSONDecodeError as exc:
        raise SystemExit(f"ilcrc: {path} is not valid JSON: {exc}") from None


def format_validation_error(exc: ValidationError) -> str:
    """One line per problem: the dotted field path and pydantic's reason."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(x) for x in err["loc"]) or "spec"
        lines.append(f"  {loc}: {err['msg']}")
    return "invalid spec:\n" + "\n".join(lines)


def _cmd_run(args: argparse.Namespace) -> int:
    from .engine import run

    result = run(_load_spec(args.spec))
    s = result.summary()
    print(
        f"{result.spec['scheme']['mode']} models={result.spec['scheme']['models']} "
        f"{result.spec['scheme']['error_path']}: {result.trials} trials, "
        f"MSE {s['first_mse']:.3e} -> {s['final_mse']:.3e} (min {s['min_mse']:.3e}), "
        f"mean effort {s['mean_effort']:.3e}, design {result.timings['design_s']:.2f} s, "
        f"simulation {result.timings['simulate_s']:.2f} s"
    )
    if args.out:
        Path(args.out).write_text(json.dumps(result.to_json(signals=args.signals)))
        print(f"wrote {args.out}")
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    from .engine import analyse

    report = analyse(_load_spec(args.spec))
    text = json.dumps(report, indent=1)
    if args.out:
        Path(args.out).write_text(text)
        print(f"wrote {args.out}")
    else:
        print(text)
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .engine.reproduce import reproduce

    reproduce(Path(args.out), trials=args.trials, log=print)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ilcrc", description=__doc__)
    parser.add_argument("--version", action="version", version=f"ilcrc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="design and simulate a spec")
    p.add_argument("spec")
    p.add_argument("--out", help="write the result as JSON")
    p.add_argument("--signals", action="store_true", help="include every trial's r, y, u, e in --out")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("design", help="design and analyse a spec (eigenvalues, ||H||, lifted map)")
    p.add_argument("spec")
    p.add_argument("--out")
    p.set_defaults(func=_cmd_design)
    p = sub.add_parser("reproduce", help="run the seven variants of Figures 15-21 and compute the trends")
    p.add_argument("--out", required=True)
    p.add_argument("--trials", type=int, default=200)
    p.set_defaults(func=_cmd_reproduce)
    p = sub.add_parser("bench", help="engine speed against scipy / python-control baselines")
    bench.add_arguments(p)
    p.set_defaults(func=bench.run_from_args)
    register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from .engine import EngineError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValidationError as exc:
        print(f"ilcrc: {format_validation_error(exc)}", file=sys.stderr)
    except EngineError as exc:
        print(f"ilcrc: {exc}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
