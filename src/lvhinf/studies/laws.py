"""The built-in pitch autopilots by name: what ``--controller NAME`` means
for every command that flies a law (``lvhinf simulate``, and the campaigns).

Each entry designs (or takes from the paper) its controller for a vehicle
table and returns the design object with its controller, γ and certificate,
so the command can print what it flies and how it was certified.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lvhinf.control.controllers import Controller
from lvhinf.errors import InputError

__all__ = ["Law", "LAWS", "built_in_law", "controller_from", "controller_file_for", "CONTROLLER_HELP",
           "file_label"]


@dataclass(frozen=True)
class Law:
    """A built-in law: its description and what it is for a table."""

    name: str
    description: str
    make: Callable[[object], tuple[Controller, float | None, str]]  # table -> (controller, gamma, certificate)


def _lti(table):
    from lvhinf.control.paper import PAPER_GAMMA, paper_lti_controller

    return paper_lti_controller(), PAPER_GAMMA["lti"], "the paper's printed gain (Eq. 15), designed at gamma 20"


def _ltv(table):
    from lvhinf.control.paper import PAPER_GAMMA, paper_ltv_controller

    return paper_ltv_controller(table), PAPER_GAMMA["ltv"], "the paper's printed X (Eq. 12), designed at gamma 7.8"


def _scheduled(table):
    from lvhinf.control.schedule import scheduled_design

    s = scheduled_design(table, np.arange(table.span[0], table.span[1] + 1e-9, 2.0))
    return s.controller, s.gamma, str(s.certificate)


def _rde(table):
    from lvhinf.control.rde_design import rde_design

    d = rde_design(table)
    return d.controller, d.gamma, str(d.certificate)


def _output_feedback(table):
    from lvhinf.control.output_feedback_design import pitch_output_feedback

    d = pitch_output_feedback(table, time_s=60.0)
    return d.controller, d.gamma, str(d.certificate)


LAWS = {law.name: law for law in (
    Law("lti", "the paper's LTI gain (Eq. 15, designed at t = 60 s)", _lti),
    Law("ltv", "the paper's LTV law K(t) = B(t)ᵀ X (Eqs. 12-13, X from t = 100 s)", _ltv),
    Law("scheduled", "optimal-γ H∞ state feedback every 2 s, linear in between (about 10 s to design)", _scheduled),
    Law("rde", "finite-horizon (RDE) time-varying H∞ state feedback over the flight (about 10 s to design)", _rde),
    Law("output_feedback", "H∞ output feedback designed at t = 60 s on the gyro rate error and vz", _output_feedback),
)}


def built_in_law(name: str, table) -> tuple[Controller, float | None, str]:
    """(controller, its γ, how it is certified) of the built-in law ``name`` for ``table``."""
    if name not in LAWS:
        raise InputError(f"unknown controller {name!r}; the built-in laws are {', '.join(LAWS)}, or give a "
                         "controller file (.json, as lvhinf tune writes)")
    return LAWS[name].make(table)


#: The help text of every ``--controller`` option.
CONTROLLER_HELP = ("a built-in law (" + "; ".join(f"{k}: {v.description}" for k, v in LAWS.items())
                   + ") or a controller file (.json, as lvhinf tune writes)")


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
                        loop: str = "this vehicle's loop"):
    """The controller file ``--controller ARG`` names, for flights on
    ``table``: (ControllerFile, label, note). Its controller must measure what
    the loop measures (``measured``, called ``loop`` in errors; default: the
    table's own pitch loop, body or drift form) and its schedule must overlap
    the flight; the note says when it covers only part of it (the end values
    are held)."""
    from pathlib import Path

    from lvhinf.control.controller_file import looks_like_file, read_controller
    from lvhinf.vehicle.equations import FORMS
    from lvhinf.vehicle.table import DriftTable

    if not isinstance(arg, str) or not arg.strip():
        raise InputError(f"--controller: give a built-in law ({', '.join(LAWS)}) or a controller file; got {arg!r:.40}")
    if not looks_like_file(arg) and not Path(arg).exists():
        raise InputError(f"unknown controller {arg!r:.60}; the built-in laws are {', '.join(LAWS)}, or give a "
                         "controller file (.json, as lvhinf tune writes)")
    f = read_controller(arg)
    if measured is None:
        measured = FORMS["drift" if isinstance(table, DriftTable) else "body"].measurements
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
