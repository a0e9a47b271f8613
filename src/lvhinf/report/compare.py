"""The paper's two laws beside the designs a robust-control engineer would
compare them with, on the same flights.

Controllers: the paper's LTI gain (Eq. 15) and LTV law (Eqs. 12-13); the
gain-scheduled H∞ state feedback (optimal designs every 2 s, linear in
between, checked in between); the RDE-based time-varying H∞ state feedback
over the flight; and an LTI H∞ output-feedback controller designed at 60 s
that sees only the gyro-measured rate error and a noisy vz. Scenarios: the
paper-style disturbances, and a jet-stream wind with a 1-cos gust. For each:
tracking errors, peak δ and δ̇, time on the rate limit, margins along the
flight (servo + gyro) and the frozen-time ‖T_zw‖∞ along the flight.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from lvhinf.analysis.margins import FlightMargins, margins_along_flight
from lvhinf.control.design import DEFAULT_WEIGHTS
from lvhinf.control.loop import LinearController
from lvhinf.control.output_feedback_design import pitch_output_feedback
from lvhinf.control.paper import paper_lti_controller, paper_ltv_controller
from lvhinf.control.rde_design import rde_design
from lvhinf.control.schedule import scheduled_design
from lvhinf.core.hinf import closed_loop_state_feedback
from lvhinf.core.norms import hinf_norm_peak
from lvhinf.core.output_feedback import closed_loop_output_feedback
from lvhinf.sim import SimulationConfig, simulate
from lvhinf.sim.dynamic import simulate_dynamic
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO
from lvhinf.vehicle.body import tracking_error_plant
from lvhinf.vehicle.disturbances import PaperDisturbance, WindDisturbance
from lvhinf.vehicle.reference import nominal_normal_wind, reference_vehicle

__all__ = ["Comparison", "compare_controllers", "LABELS", "SCENARIOS"]

LABELS = {
    "paper_lti": "paper LTI (Eq. 15)",
    "paper_ltv": "paper LTV (Eqs. 12-13)",
    "scheduled": "scheduled H∞ (2-s grid)",
    "rde": "RDE time-varying H∞",
    "output_feedback": "H∞ output feedback (60 s)",
}
SCENARIOS = {"paper": "paper-style w1/w2", "wind": "jet-stream wind + 1-cos gust"}


@dataclass(frozen=True)
class Comparison:
    flights: dict  # (controller, scenario) -> summary dict (+ "t", "e", "int_e" histories)
    margins: dict  # controller -> FlightMargins
    frozen_times: np.ndarray
    frozen_norm: dict  # controller -> ‖T_zw(t)‖∞ (inf where the frozen loop is unstable)
    design_gamma: dict  # controller -> the γ it was designed at (None for the paper's)
    notes: dict = field(default_factory=dict)
    timings_s: dict = field(default_factory=dict)


def _frozen_norms(table, key, controller, times):
    C1, D12 = DEFAULT_WEIGHTS.matrices()
    out = []
    for t in times:
        p = tracking_error_plant(table.at(t))
        if isinstance(controller, LinearController):
            B1 = np.hstack([p.Bw, np.zeros((3, 2))])
            C2 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
            D21 = np.array([[0.0, 0.0, 1e-3, 0.0], [0.0, 0.0, 0.0, 0.1]])
            cl = closed_loop_output_feedback(p.A, B1, p.B, C1, C2, np.zeros((4, 4)), D12, D21,
                                             controller.Ak, controller.Bk[:, 1:], controller.Ck, controller.Dk[:, 1:])
        else:
            K = controller.gains(np.array([t]))[0:1]
            cl = closed_loop_state_feedback(p.A, p.Bw, p.B, C1, D12, np.zeros((4, 2)), K)
        out.append(hinf_norm_peak(*cl).upper)
    return np.array(out)


def _kernel_flight(table, controller, disturbance):
    result = simulate(table, controller, disturbance=disturbance, config=SimulationConfig(t_end_s=table.span[1]))
    s = result.summary.flight()
    h = result.histories
    s.update(t=result.t, e=h["e"][:, 0], int_e=h["int_e"][:, 0])
    return s


def compare_controllers(table=None, *, margin_step_s: float = 2.0, quick: bool = False) -> Comparison:
    """Design, fly and analyse the five controllers (``quick``: coarser grids)."""
    table = reference_vehicle() if table is None else table
    timings = {}
    start = time.perf_counter()
    schedule = scheduled_design(table, np.arange(table.span[0], table.span[1] + 1e-9, 2.0))
    rde = rde_design(table, dt_s=1.0 if quick else 0.5)
    of = pitch_output_feedback(table.at(60.0), time_s=60.0)
    timings["designs"] = time.perf_counter() - start
    controllers = {
        "paper_lti": paper_lti_controller(),
        "paper_ltv": paper_ltv_controller(table),
        "scheduled": schedule.controller,
        "rde": rde.controller,
        "output_feedback": of.controller,
    }
    design_gamma = {"paper_lti": 20.0, "paper_ltv": 7.8, "scheduled": None, "rde": rde.gamma,
                    "output_feedback": of.result.gamma}
    disturbances = {"paper": PaperDisturbance(),
                    "wind": WindDisturbance(table, nominal_normal_wind(t_end_s=table.span[1]))}
    start = time.perf_counter()
    flights = {}
    for key, c in controllers.items():
        for scenario, w in disturbances.items():
            if isinstance(c, LinearController):
                d = simulate_dynamic(table, c, disturbance=w, t_span=table.span)
                flights[(key, scenario)] = {**d["summary"], "t": d["t"], "e": d["e"], "int_e": d["int_e"]}
            else:
                flights[(key, scenario)] = _kernel_flight(table, c, w)
    timings["flights"] = time.perf_counter() - start
    start = time.perf_counter()
    step = 10.0 if quick else margin_step_s
    grid = np.arange(table.span[0], table.span[1] + 1e-9, step)
    margins: dict[str, FlightMargins] = {
        key: margins_along_flight(table, c, grid, servo=PAPER_SERVO, gyro=PAPER_GYRO) for key, c in controllers.items()
    }
    timings["margins"] = time.perf_counter() - start
    start = time.perf_counter()
    frozen_times = np.arange(table.span[0], table.span[1] + 1e-9, 10.0 if quick else 5.0)
    frozen = {key: _frozen_norms(table, key, c, frozen_times) for key, c in controllers.items()}
    timings["frozen_norms"] = time.perf_counter() - start
    notes = {
        "scheduled": f"interpolation checked every 0.5 s: frozen loop stable {schedule.all_stable}, "
                     f"norm at most {schedule.worst_ratio:.3f} x the neighbouring designs' gamma",
        "rde": f"RDE bounded on the flight down to gamma {rde.gamma_lower:.4g}; designed at {rde.gamma:.4g}; "
               "X(tf) = 0, so the gains fade at the end of the horizon",
        "output_feedback": f"designed at t = 60 s (gamma* in [{of.result.gamma_lower:.4g}, {of.result.gamma_opt:.4g}]), "
                           "sensor noise 1e-3 rad/s on e and 0.1 m/s on vz",
    }
    return Comparison(flights=flights, margins=margins, frozen_times=frozen_times, frozen_norm=frozen,
                      design_gamma=design_gamma, notes=notes, timings_s=timings)
