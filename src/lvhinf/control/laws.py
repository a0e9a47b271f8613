"""The built-in pitch autopilots by name (``"lti"``, ``"ltv"``, ...): what
``simulate(vehicle, "ltv")`` and every command's ``--controller NAME`` mean.

Each entry designs (or takes from the paper) its controller for a vehicle
table and returns it with its γ and certificate, so that what is flown and
how it was certified can be said.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lvhinf.control.controllers import Controller
from lvhinf.errors import InputError

__all__ = ["Law", "LAWS", "built_in_law", "CONTROLLER_HELP"]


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
