"""What ``--controller ARG`` means for every command that flies a law: a
built-in law by name (:mod:`lvhinf.control.laws`) or a controller file."""

from __future__ import annotations

from lvhinf.control.controllers import Controller
from lvhinf.control.laws import CONTROLLER_HELP, LAWS, Law, built_in_law
from lvhinf.errors import InputError

__all__ = ["Law", "LAWS", "built_in_law", "controller_from", "controller_file_for", "CONTROLLER_HELP",
           "file_label"]


def controller_from(arg: str, table, *, measured: tuple[str, ...] | None = None,
                    loop: str = "this vehicle's loop") -> tuple[Controller, float | None, str, str]:
    """What ``--controller ARG`` means: a built-in law by name, or a
    controller file. Returns (controller, γ, certificate, label); the label
    names output files (the law's name, or :func:`file_label`). ``measured``
    and ``loop``: see :func:`controller_file_for`."""
    if isinstance(arg, str) and arg in LAWS:
        controller, gamma, certificate = built_in_law(arg, table)
        return controller, gamma, certificate, arg
    f, label, note = controller_file_for(arg, table, measured=measured, loop=loop)
    certificate = f.certificate or "as read from the file (no certificate recorded)"
    if note:
        certificate = (f"{f.certificate}; " if f.certificate else "") + note
    return f.controller, f.gamma, certificate, label


def controller_file_for(arg: str, table, *, measured: tuple[str, ...] | None = None,
                        loop: str = "this vehicle's loop", span=None):
    """The controller file ``--controller ARG`` names, for flights on
    ``table``: (ControllerFile, label, note). Its controller must measure what
    the loop measures (``measured``, called ``loop`` in errors; default: the
    table's own pitch loop, body or drift form) and its schedule must overlap
    the flight; the note says when it covers only part of it (the end values
    are held) and when the file was made for another vehicle or a shorter
    span than the flight's (``span``, default the table's)."""
    from pathlib import Path

    from lvhinf.control.controller_file import looks_like_file, made_for_mismatch, read_controller
    from lvhinf.vehicle.equations import FORMS
    from lvhinf.vehicle.table import DriftTable

    if not isinstance(arg, str) or not arg.strip():
        raise InputError(f"--controller: give a built-in law ({', '.join(LAWS)}) or a controller file; got {arg!r:.40}")
    if not looks_like_file(arg) and not Path(arg).exists():
        raise InputError(f"unknown controller {arg!r:.60}; the built-in laws are {', '.join(LAWS)}, or give a "
                         "controller file (.json, as lvhinf tune writes)")
    f = read_controller(arg)
    if measured is None:
        measured = FORMS["drift" if isinstance(table, DriftTable) else "body"].all_measurements
    unknown = [m for m in f.controller.measurements if m not in measured]
    if unknown:
        raise InputError(f"controller file {arg}: it measures {', '.join(unknown)}, which {loop} does "
                         f"not have (it measures {', '.join(measured)})")
    note = ""
    times = f.controller.times
    if times is not None:
        lo, hi = table.span
        if times[-1] < lo or times[0] > hi:
            raise InputError(f"controller file {arg}: its schedule ({times[0]:g}-{times[-1]:g} s) does not overlap "
                             f"the flight ({lo:g}-{hi:g} s); flight times count from lift-off")
        if times[0] > lo + 1e-9 or times[-1] < hi - 1e-9:
            note = f"NOTE: its schedule covers {times[0]:g}-{times[-1]:g} s only; outside, the end values are held"
    mismatch = made_for_mismatch(f.made_for, table, table.span if span is None else span, f"controller file {arg}")
    if mismatch:
        note = f"{note}; {mismatch}" if note else mismatch
    return f, file_label(f.controller, arg), note


def file_label(controller: Controller, path) -> str:
    """What a controller file is called in output names and tables: its
    controller's name when that is a plain word and no built-in law's name,
    else the file's stem."""
    import re
    from pathlib import Path

    name = controller.name or ""
    plain = re.fullmatch(r"[A-Za-z0-9_.-]{1,60}", name) and name not in LAWS and name not in ("controller", "static")
    return name if plain else Path(path).stem
