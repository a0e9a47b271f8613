"""Shared argument helpers of the CLI."""

from __future__ import annotations

import argparse
from pathlib import Path

from lvhinf._files import check_writable
from lvhinf.errors import InputError


def output_dir(path: str, option: str = "--out") -> Path:
    """The output folder, created if needed and checked writable before any
    work is done; an existing file there is an error."""
    if not str(path).strip():
        raise InputError(f"{option}: an empty name; give a folder (e.g. {option} results)")
    out = Path(path)
    try:
        exists, folder = out.exists(), out.is_dir()
    except OSError as exc:
        raise InputError(f"{option} {str(path)[:120]}: {exc.strerror}") from None
    if exists and not folder:
        raise InputError(f"{option} {path}: exists and is not a folder")
    missing = []  # the folders this call creates, deepest first (removed again if the run leaves them empty)
    probe = out
    while not probe.exists() and probe != probe.parent:
        missing.append(probe)
        probe = probe.parent
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot create the folder ({exc.strerror})") from None
    _CREATED.extend(missing)
    check_writable(out, option)
    return out


#: Output folders created by this process's command (see :func:`settle_outputs`).
_CREATED: list[Path] = []


def settle_outputs(failed: bool) -> None:
    """At the end of a command: after a failure or an interruption, remove
    the output folders it created that are still empty (such a run leaves
    nothing that looks like output); either way, forget them."""
    if not failed:
        _CREATED.clear()
    while _CREATED:
        folder = _CREATED.pop(0)
        try:
            folder.rmdir()  # only an empty folder goes
        except OSError:
            _CREATED.clear()  # not empty (or not ours to remove): its parents stay too


def _whole_number(text: str, smallest: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < smallest:
        what = "is negative" if value < 0 else "is too small"
        raise argparse.ArgumentTypeError(f"{value} {what}; expected a whole number >= {smallest}")
    return value


def non_negative_int(text: str) -> int:
    """A whole number >= 0 (a seed, a count that may be zero)."""
    return _whole_number(text, 0)


def positive_int(text: str) -> int:
    """A whole number >= 1 (a number of flights, of workers)."""
    return _whole_number(text, 1)


def gimbal_limit(text: str) -> float:
    """``--gimbal-limit-deg``: a number of degrees in (0, 90)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of degrees") from None
    import math

    if not (math.isfinite(value) and 0.0 < value < 90.0):
        raise argparse.ArgumentTypeError(f"{value:g}: a gimbal limit is a number of degrees in (0, 90), e.g. 8")
    return value


GIMBAL_HELP = ("the TVC's gimbal (servo position) limit, ± deg: δ stops there, and the time on it is a flight figure "
               "(requirement time_at_position_limit_s, 0 by default); default: none (the paper's servo)")


def number_in(low: float, high: float, meaning: str, *, open_interval: bool = False):
    """An argparse type: a finite number in [low, high] ((low, high) with
    ``open_interval``); ``meaning`` completes the refusal, e.g. "the check
    step lies in [0.05, 50] s"."""
    import math

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        inside = low < value < high if open_interval else low <= value <= high
        if not (math.isfinite(value) and inside):
            raise argparse.ArgumentTypeError(f"{value:g}: {meaning}")
        return value

    return parse
