"""`python -m ilcrc.viewer`: run one scheme with the engine and show it in 3D, without the service."""

from __future__ import annotations

import argparse
import time

from ilcrc.engine import run

from . import ResultSource, page_url, start_viewer


def main() -> None:
    """Parse the options, run the engine, serve the view until interrupted."""
    parser = argparse.ArgumentParser(prog="python -m ilcrc.viewer", description=__doc__)
    parser.add_argument("--mode", choices=("ilc", "rc"), default="ilc")
    parser.add_argument("--models", type=int, choices=(1, 2), default=2)
    parser.add_argument("--error-path", choices=("current", "previous"), default="current")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=8080)
    args = parser.parse_args()
    scheme = {"mode": args.mode, "models": args.models, "error_path": args.error_path}
    result = run({"scheme": scheme, "trials": args.trials})
    name = f"{args.mode}-{args.models}-{args.error_path}"
    handle = start_viewer(ResultSource({1: (name, result)}), host=args.host, port=args.port)
    print(f"3D view of {name}: {page_url(args.host, handle.port, 1, args.trials)}", flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        handle.stop()


if __name__ == "__main__":
    main()
