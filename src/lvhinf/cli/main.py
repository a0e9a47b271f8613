"""``lvhinf`` console script: one sub-command per module in this package."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence

from lvhinf import __version__
from lvhinf.cli import bench, compare, design, margins, reproduce, simulate, vehicle
from lvhinf.errors import InfeasibleError, InputError, LvhinfError

# Exit codes: 2 is argparse's own for a bad command line; input errors share it.
EXIT_ERROR = 1
EXIT_INPUT = 2
EXIT_INFEASIBLE = 3

_COMMANDS = {
    "reproduce": reproduce,
    "design": design,
    "simulate": simulate,
    "margins": margins,
    "compare": compare,
    "vehicle": vehicle,
    "bench": bench,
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


def _json_safe(value):
    """Strict JSON: NaN and ±inf become null (a margin that does not exist, an unstable loop's norm)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        payload, text = _COMMANDS[args.command].run(args)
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
        print(json.dumps(_json_safe(payload), allow_nan=False) if args.json else text)
        sys.stdout.flush()
    except BrokenPipeError:
        # The reader (e.g. `| head`) closed the pipe: not an error of ours.
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keep interpreter shutdown quiet
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
