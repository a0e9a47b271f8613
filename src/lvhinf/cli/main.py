"""``lvhinf`` console script: one sub-command per module in this package."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import os
import re
import signal
import sys
import threading
import warnings
from collections.abc import Sequence

from lvhinf import __version__
from lvhinf.errors import InfeasibleError, InputError, LvhinfError

# Exit codes: 2 is argparse's own for a bad command line; input errors share it.
EXIT_ERROR = 1
EXIT_INPUT = 2
EXIT_INFEASIBLE = 3
EXIT_INTERRUPTED = 130  # Ctrl-C, as a shell reports it

#: The sub-commands, each a module of this package (imported by main, where
#: Ctrl-C is already answered: this module itself imports nothing heavy).
_COMMAND_NAMES = ("reproduce", "design", "simulate", "margins", "compare", "vehicle", "bench", "campaign", "tune")


def _commands() -> dict:
    return {name: importlib.import_module(f"lvhinf.cli.{name}") for name in _COMMAND_NAMES}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lvhinf",
        description="Robust H∞ autopilot design, analysis and simulation for launch vehicles.",
    )
    parser.add_argument("--version", action="version", version=f"lvhinf {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in _commands().values():
        module.add_parser(sub)
    return parser


#: A negative number as an option's value (argparse takes "-1e-9", "-inf" or
#: "-10:0:1" for an option name and says "expected one argument").
_NEGATIVE = re.compile(r"^-(inf|nan|(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)([:,].*)?$", re.IGNORECASE)


def _joined_negative_values(argv: Sequence[str]) -> list[str]:
    """``--opt -1e-9`` as ``--opt=-1e-9`` (no lvhinf option looks like a number)."""
    out: list[str] = []
    for token in argv:
        if out and _NEGATIVE.match(token) and out[-1].startswith("--") and "=" not in out[-1]:
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def _error(args, exc: BaseException, message: str, code: int) -> int:
    if getattr(args, "json", False):
        error = {"error": {"type": type(exc).__name__, "message": message}}
        if isinstance(exc, InfeasibleError):
            error["error"]["bracket"] = list(exc.bracket)
        print(json.dumps(error))
    print(f"lvhinf {args.command}: error: {message}", file=sys.stderr)
    return code


def main(argv: Sequence[str] | None = None) -> int:
    from lvhinf.cli._paths import settle_outputs

    with _swallowed_interrupts_raised_again():
        code = _main(argv)
    settle_outputs(failed=code != 0)  # a failed or interrupted run leaves no empty output folder behind
    return code


def console() -> None:
    """The ``lvhinf`` console script and ``python -m lvhinf``: :func:`main`,
    then exit with its code. Once the command has ended, a late Ctrl-C (a
    second press, or one whose handler runs only now) changes nothing: it
    would replace the exit code 130 by death from the signal."""
    try:
        code = main()
    except KeyboardInterrupt:  # between the command's end and here: it has said how it ended, or it is now
        code = EXIT_INTERRUPTED
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(code)


@contextlib.contextmanager
def _swallowed_interrupts_raised_again():
    """A Ctrl-C that lands inside a ctypes callback (numba's compiler calls
    back into Python while it compiles) is printed as "Exception ignored" and
    lost, and the command ran on. Such an interrupt is raised again, 10 ms
    later, in the program's own code (SIGALRM), and not printed."""
    if not (hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()):
        yield
        return
    previous_hook = sys.unraisablehook

    def hook(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            signal.setitimer(signal.ITIMER_REAL, 0.01)
            return
        previous_hook(unraisable)

    def alarm(signum, frame):
        raise KeyboardInterrupt

    previous_alarm = signal.signal(signal.SIGALRM, alarm)
    sys.unraisablehook = hook
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        sys.unraisablehook = previous_hook
        signal.signal(signal.SIGALRM, previous_alarm)


def _main(argv: Sequence[str] | None = None) -> int:
    try:
        parser = build_parser()  # imports the commands' modules (and what they import)
        args = parser.parse_args(_joined_negative_values(sys.argv[1:] if argv is None else list(argv)))
    except KeyboardInterrupt:
        print("lvhinf: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (ArithmeticError, ValueError, TypeError) as exc:  # an argument's conversion that is not argparse's own
        print(f"lvhinf: error: an argument cannot be read ({type(exc).__name__}: {exc})", file=sys.stderr)
        return EXIT_INPUT
    try:
        import numpy as np

        with warnings.catch_warnings():
            # NumPy's overflow/invalid notes are the numerics' business: what
            # they mean reaches the user as a result or one named error.
            warnings.simplefilter("ignore", RuntimeWarning)
            with np.errstate(all="ignore"):
                payload, text = importlib.import_module(f"lvhinf.cli.{args.command}").run(args)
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
        return _error(args, exc, str(exc), code)
    except OSError as exc:  # a path the system refuses (too long, a folder where a file goes, ...)
        where = f"{exc.filename}: " if exc.filename else ""
        return _error(args, exc, f"{where}{exc.strerror or exc}", EXIT_INPUT)
    except MemoryError as exc:
        return _error(args, exc, "not enough memory for this request (a grid, a batch or a file far larger than "
                      "intended?); ask for less", EXIT_INPUT)
    except RecursionError as exc:
        return _error(args, exc, "an input is nested too deeply to read", EXIT_INPUT)
    except Exception as exc:  # a bug of ours: one line, the traceback on request
        if os.environ.get("LVHINF_TRACEBACK"):
            raise
        return _error(args, exc, f"internal error ({type(exc).__name__}: {exc}); please report it with the command "
                      "line (LVHINF_TRACEBACK=1 shows the traceback)", EXIT_ERROR)
    try:
        from lvhinf._files import json_safe

        print(json.dumps(json_safe(payload), allow_nan=False) if args.json else text)
        sys.stdout.flush()
    except BrokenPipeError:
        # The reader (e.g. `| head`) closed the pipe: not an error of ours.
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keep interpreter shutdown quiet
    return 0


if __name__ == "__main__":  # pragma: no cover
    console()
