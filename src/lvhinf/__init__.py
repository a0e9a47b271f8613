"""lvhinf: robust H∞ autopilot design, analysis and simulation for launch vehicles.

The notebook workflow (DESIGN.md, "Public contract") in top-level names::

    import lvhinf
    vehicle = lvhinf.reference_vehicle()
    design = lvhinf.design_pitch_autopilot(vehicle, time_s=60.0, gamma=20.0)
    flight = lvhinf.simulate(vehicle, design)
    margins = lvhinf.margins_at(vehicle, design, time_s=60.0)
    design.controller.to_statespace(60.0)   # python-control, the [control] extra

``import lvhinf`` itself loads nothing heavy (the errors and the version):
every name above, and the numerical core's (NumPy, SciPy; the workflow's
layers need numba and the atmosphere too), is imported on first access of
the name (PEP 562 module ``__getattr__``). The command line relies on it: it
is ready to answer Ctrl-C before any heavy import starts.
"""

from __future__ import annotations

import importlib as _importlib

from lvhinf.errors import (
    AssumptionError,
    InfeasibleError,
    InputError,
    LvhinfError,
    NumericalError,
)

__version__ = "0.1.0"

#: Top-level name -> the module that defines it, imported on first access.
_LAZY = {
    "reference_vehicle": "lvhinf.vehicle",
    "read_table": "lvhinf.vehicle.io",
    "read_greensite": "lvhinf.vehicle.io",
    "design_pitch_autopilot": "lvhinf.control.design",
    "PitchDesign": "lvhinf.control.design",
    "Controller": "lvhinf.control.controllers",
    "simulate": "lvhinf.sim.closed_loop",
    "SimulationConfig": "lvhinf.sim.closed_loop",
    "margins_at": "lvhinf.analysis.margins",
    "margins_along_flight": "lvhinf.analysis.margins",
    "write_controller": "lvhinf.control.controller_file",
    "read_controller": "lvhinf.control.controller_file",
    "tune": "lvhinf.studies.tuning",
    "NonlinearVehicle": "lvhinf.vehicle.nonlinear",
    "PlaneWind": "lvhinf.vehicle.nonlinear",
    "simulate_6dof": "lvhinf.sim.six_dof",
    "CrossWind": "lvhinf.sim.six_dof",
    "design_channel": "lvhinf.control.channels",
    "scheduled_roll_design": "lvhinf.control.channels",
    "channel_margins_at": "lvhinf.analysis.channel_margins",
    "hinf_state_feedback": "lvhinf.core.hinf",
    "StateFeedbackResult": "lvhinf.core.hinf",
    "hinf_output_feedback": "lvhinf.core.output_feedback",
    "OutputFeedbackResult": "lvhinf.core.output_feedback",
    "hinf_norm": "lvhinf.core.norms",
    "hinf_norm_peak": "lvhinf.core.norms",
    "h2_norm": "lvhinf.core.norms",
    "NormResult": "lvhinf.core.norms",
}

__all__ = [
    # the notebook workflow (imported on first use)
    "reference_vehicle",
    "read_table",
    "read_greensite",
    "design_pitch_autopilot",
    "PitchDesign",
    "Controller",
    "simulate",
    "SimulationConfig",
    "margins_at",
    "margins_along_flight",
    "write_controller",
    "read_controller",
    "tune",
    "NonlinearVehicle",
    "PlaneWind",
    "simulate_6dof",
    "CrossWind",
    "design_channel",
    "scheduled_roll_design",
    "channel_margins_at",
    # the numerical core
    "hinf_state_feedback",
    "StateFeedbackResult",
    "hinf_output_feedback",
    "OutputFeedbackResult",
    "hinf_norm",
    "hinf_norm_peak",
    "h2_norm",
    "NormResult",
    "LvhinfError",
    "InputError",
    "AssumptionError",
    "InfeasibleError",
    "NumericalError",
    "__version__",
]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'lvhinf' has no attribute {name!r}")
    value = getattr(_importlib.import_module(module), name)
    globals()[name] = value  # later accesses skip this hook
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
