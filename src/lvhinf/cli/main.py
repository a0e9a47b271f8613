"""``lvhinf`` console script: one sub-command per module in this package."""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence

from lvhinf import __version__
from lvhinf._files import json_safe
from lvhinf.cli import bench, campaign, compare, design, margins, reproduce, simulate, vehicle
from lvhinf.errors import InfeasibleError, InputError, LvhinfError

# Exit codes: 2 is argparse's own for a bad command line; input errors share it.
EXIT_ERROR = 1
EXIT_INPUT = 2
EXIT_INFEASIBLE = 3
EXIT_INTERRUPTED = 130  # Ctrl-C, as a shell reports it

_COMMANDS = {
    "reproduce": reproduce,
    "design": design,
    "simulate": simulate,
    "margins": margins,
    "compare": compare,
    "vehicle": vehicle,
    "bench": bench,
    "campaign": campaign,
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lvhinf",
        description="Robust H∞ autopilot design, analysis and simulation for launch vehicles.",
    )
    parser.add_argument("--version", action="version", version=f"lvhinf {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in _COMMANDS.values():
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        payload, text = _COMMANDS[args.command].run(args)
    except KeyboardInterrupt:
        print(f"lvhinf {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit as exc:  # a command that said how it was interrupted
        if exc.code == EXIT_INTERRUPTED:
            return EXIT_INTERRUPTED
        raise
    except LvhinfError as exc:
        code = EXIT_INFEASIBLE if isinstance(exc, InfeasibleError) else (
            EXIT_INPUT if isinstance(exc, (InputError, ValueError)) else EXIT_ERROR
        )
        if getattr(args, "json", False):
            error = {"error": {"type": type(exc).__name__, "message": str(exc)}}
            if isinstance(exc, InfeasibleError):
                error["error"]["bracket"] = list(exc.bracket)
            print(json.dumps(error))
        print(f"lvhinf {args.command}: error: {exc}", file=sys.stderr)
        return code
    try:
        print(json.dumps(json_safe(payload), allow_nan=False) if args.json else text)
        sys.stdout.flush()
    except BrokenPipeError:
        # The reader (e.g. `| head`) closed the pipe: not an error of ours.
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keep interpreter shutdown quiet
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
