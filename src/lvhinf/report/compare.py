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

import csv
import time
from dataclasses import dataclass, field

import numpy as np

from lvhinf.analysis.margins import FlightMargins, margins_along_flight
from lvhinf.control.design import DEFAULT_WEIGHTS
from lvhinf.control.loop import LinearController
from lvhinf.control.output_feedback_design import pitch_generalized_plant, pitch_output_feedback
from lvhinf.control.paper import paper_lti_controller, paper_ltv_controller
from lvhinf.control.rde_design import rde_design
from lvhinf.control.schedule import scheduled_design
from lvhinf.core.hinf import closed_loop_state_feedback
from lvhinf.core.norms import hinf_norm_peak
from lvhinf.core.output_feedback import closed_loop_output_feedback
from lvhinf.report._common import save
from lvhinf.sim import SimulationConfig, simulate
from lvhinf.sim.dynamic import simulate_dynamic
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO
from lvhinf.vehicle.body import tracking_error_plant
from lvhinf.vehicle.disturbances import PaperDisturbance, WindDisturbance
from lvhinf.vehicle.reference import nominal_normal_wind, reference_vehicle

__all__ = ["Comparison", "compare_controllers", "comparison_rows", "tracking_figure", "gamma_figure", "write_gamma_csv",
           "LABELS", "SCENARIOS", "METRICS"]

LABELS = {
    "paper_lti": "paper LTI (Eq. 15)",
    "paper_ltv": "paper LTV (Eqs. 12-13)",
    "scheduled": "scheduled H∞ (2-s grid)",
    "rde": "RDE time-varying H∞",
    "output_feedback": "H∞ output feedback (60 s)",
}
SCENARIOS = {"paper": "paper-style w1/w2", "wind": "jet-stream wind + 1-cos gust"}
METRICS = (
    ("rms_rate_error_deg_s", "RMS e [deg/s]"),
    ("peak_rate_error_deg_s", "peak e [deg/s]"),
    ("peak_pitch_error_deg", "peak pitch error [deg]"),
    ("peak_delta_deg", "peak δ [deg]"),
    ("peak_delta_rate_deg_s", "peak δ̇ [deg/s]"),
    ("time_at_rate_limit_s", "on rate limit [s]"),
    ("loss_of_control_s", "pitch error > 10° at [s]"),
    ("diverged_at_s", "diverged at [s]"),
)


@dataclass(frozen=True)
class Comparison:
    flights: dict  # (controller, scenario) -> summary dict (+ "t", "e", "int_e" histories)
    margins: dict  # controller -> FlightMargins
    frozen_times: np.ndarray
    frozen_norm: dict  # controller -> ‖T_zw(t)‖∞ (inf where the frozen loop is unstable)
    design_gamma: dict  # controller -> the γ it was designed at (None for the paper's)
    gamma_curve: object = None  # GammaCurve of the schedule's designs: γ*(t)
    notes: dict = field(default_factory=dict)
    timings_s: dict = field(default_factory=dict)


def _frozen_norms(table, controller, times, of=None):
    """‖T_zw(t)‖∞ on the design model; ``of``: the output-feedback design whose
    generalised plant (with its noise levels) the controller was made for."""
    C1, D12 = DEFAULT_WEIGHTS.matrices()
    out = []
    for t in times:
        p = tracking_error_plant(table.at(t))
        if isinstance(controller, LinearController):
            plant = pitch_generalized_plant(table.at(t), noise_e=of.noise_e, noise_vz=of.noise_vz)
            cl = closed_loop_output_feedback(*plant, controller.Ak, controller.Bk[:, 1:], controller.Ck,
                                             controller.Dk[:, 1:])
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
            f = flights[(key, scenario)]
            lost = np.flatnonzero(np.abs(np.asarray(f["int_e"])) > np.radians(10.0))
            f["loss_of_control_s"] = float(np.asarray(f["t"])[lost[0]]) if lost.size else None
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
    frozen = {key: _frozen_norms(table, c, frozen_times, of) for key, c in controllers.items()}
    timings["frozen_norms"] = time.perf_counter() - start
    notes = {
        "scheduled": f"interpolation checked every 0.5 s: frozen loop stable {schedule.all_stable}, "
                     f"norm at most {schedule.worst_ratio:.3f} x the neighbouring designs' gamma",
        "rde": f"RDE bounded on the flight down to gamma {rde.gamma_lower:.4g}; designed at {rde.gamma:.4g}; "
               "X(tf) = 0, so the gains fade at the end of the horizon",
        "output_feedback": f"designed at t = 60 s (gamma* in [{of.result.gamma_lower:.4g}, {of.result.gamma_opt:.4g}]), "
                           f"sensor noise {of.noise_e:g} rad/s on e and {of.noise_vz:g} m/s on vz",
    }
    return Comparison(flights=flights, margins=margins, frozen_times=frozen_times, frozen_norm=frozen,
                      design_gamma=design_gamma, gamma_curve=schedule.curve, notes=notes, timings_s=timings)


def comparison_rows(c) -> list[dict]:
    """One row per (controller, scenario): flight figures, worst margins, γ."""
    rows = []
    for key in LABELS:
        fm = c.margins[key]
        pm = fm.series("rigid_pm_deg")[fm.stable]
        worst_pm = float(np.nanmin(pm)) if np.isfinite(pm).any() else None
        max_norm = float(np.max(c.frozen_norm[key]))
        for scenario in SCENARIOS:
            f = c.flights[(key, scenario)]
            rows.append({"controller": key, "scenario": scenario, **{m: f[m] for m, _ in METRICS},
                         "worst_rigid_pm_deg": worst_pm,
                         "frozen_unstable_s": [list(iv) for iv in fm.violations.get("stable", [])],
                         "margin_violations": {fm.requirements.describe(k): [list(iv) for iv in v]
                                               for k, v in fm.violations.items()},
                         "max_frozen_hinf_norm": max_norm, "design_gamma": c.design_gamma[key]})
    return rows


def tracking_figure(c, path):
    import matplotlib.pyplot as plt


    fig, axes = plt.subplots(2, 2, figsize=(13, 7.5), sharex=True, constrained_layout=True)
    for col, scenario in enumerate(SCENARIOS):
        for k, key in enumerate(LABELS):
            f = c.flights[(key, scenario)]
            t, e, ie = np.asarray(f["t"]), np.degrees(f["e"]), np.degrees(f["int_e"])
            lost = np.flatnonzero(np.abs(ie) > 10.0)  # loss of control: pitch error beyond 10 deg
            keep = t < t[lost[0]] if lost.size else np.ones_like(t, bool)
            axes[0, col].plot(t[keep], e[keep], color=f"C{k}", lw=1.0, label=LABELS[key])
            axes[1, col].plot(t[keep], ie[keep], color=f"C{k}", lw=1.0, label=LABELS[key])
            if lost.size:  # mark the loss of control in this scenario's panels
                y = float(np.sign(ie[lost[0]]) * 10.0)
                axes[1, col].plot(t[lost[0]], y, "x", color=f"C{k}", ms=9, mew=2)
                axes[1, col].annotate(f"lost {t[lost[0]]:.0f} s", (t[lost[0]], y), textcoords="offset points",
                                      xytext=(4, -12 if y > 0 else 6), fontsize=7, color=f"C{k}")
        axes[0, col].set_title(SCENARIOS[scenario], fontsize=10)
        axes[0, col].set_ylim(-2.0, 2.0)
        axes[1, col].set_ylim(-12.0, 12.0)
        axes[1, col].set_xlabel("flight time [s]")
    axes[0, 0].set_ylabel(r"pitch-rate error $e$ [deg/s]")
    axes[1, 0].set_ylabel(r"pitch error $\theta_c - \theta$ [deg]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle("Five pitch autopilots on the reference vehicle (a flight is drawn until its pitch error passes "
                 "10°, marked x)", fontsize=10)
    return save(fig, path)


def gamma_figure(c, path):
    """γ*(t) of the frozen-time plants, and the frozen-time ‖T_zw‖∞ of each controller."""
    import matplotlib.pyplot as plt


    g = c.gamma_curve
    fig, ax = plt.subplots(figsize=(10, 4.5), constrained_layout=True)
    ax.fill_between(g.times, g.gamma_lower, g.gamma_opt, color="0.6", alpha=0.6)
    ax.plot(g.times, g.gamma_opt, color="black", lw=1.6, label=r"optimal $\gamma^*(t)$ (state feedback)")
    for k, key in enumerate(LABELS):
        norm = np.where(np.isfinite(c.frozen_norm[key]), c.frozen_norm[key], np.nan)
        ax.plot(c.frozen_times, norm, "o-", color=f"C{k}", ms=3, lw=0.9, label=f"{LABELS[key]}: frozen ‖T_zw‖∞")
    ax.set_yscale("log")
    ax.set_xlabel("flight time [s]")
    ax.set_ylabel(r"$\gamma$, ‖T_zw‖∞ [-]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle("Optimal γ along the flight and each controller's frozen-time ‖T_zw‖∞\n(design model, no servo "
                 "or gyro; gaps: frozen loop unstable)", fontsize=10)
    return save(fig, path)


def write_gamma_csv(c, path):
    g = c.gamma_curve
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time [s]", "gamma_lower [-]", "gamma_opt [-]", "gamma_design [-]", "K_int_e", "K_e", "K_vz"])
        for i, t in enumerate(g.times):
            writer.writerow([f"{t:g}", repr(float(g.gamma_lower[i])), repr(float(g.gamma_opt[i])),
                             repr(float(g.gamma[i]))] + [repr(float(v)) for v in g.K[i]])
    return path
