"""The paper's two laws beside the designs a robust-control engineer would
compare them with, on the same flights, and the verdicts of the comparison.

Controllers: the paper's LTI gain (Eq. 15) and LTV law (Eqs. 12-13); the
gain-scheduled H∞ state feedback (optimal designs every 2 s, linear in
between, checked in between); the RDE-based time-varying H∞ state feedback
over the flight; and an LTI H∞ output-feedback controller designed at 60 s
that sees only the gyro-measured rate error and a noisy vz. Scenarios: the
paper-style disturbances, and a jet-stream wind with a 1-cos gust. For each:
tracking errors, peak δ and δ̇, time on the rate limit, margins along the
flight (servo + gyro) and the frozen-time ‖T_zw‖∞ along the flight.
:func:`compare_controllers` returns one :class:`Comparison`; the report
(:mod:`lvhinf.report.compare`) renders it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from lvhinf.analysis.margins import FlightMargins, MarginRequirements, margins_along_flight
from lvhinf.control.design import DEFAULT_WEIGHTS
from lvhinf.control.output_feedback_design import PitchOutputFeedback, pitch_generalized_plant, pitch_output_feedback
from lvhinf.control.paper import PAPER_GAMMA, paper_lti_controller, paper_ltv_controller
from lvhinf.control.rde_design import rde_design
from lvhinf.control.schedule import GammaCurve, scheduled_design
from lvhinf.core.hinf import closed_loop_state_feedback
from lvhinf.core.norms import hinf_norm_peak
from lvhinf.core.output_feedback import closed_loop_output_feedback
from lvhinf.errors import InputError
from lvhinf.studies.common import Flight, WorstMargin, fly
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO
from lvhinf.vehicle.body import tracking_error_plant
from lvhinf.vehicle.disturbances import PaperDisturbance, WindDisturbance
from lvhinf.vehicle.reference import nominal_normal_wind, reference_vehicle

__all__ = ["Comparison", "ControllerOutcome", "ComparisonVerdict", "ScheduleFacts", "RdeFacts",
           "OutputFeedbackFacts", "compare_controllers", "comparison_verdict", "CONTROLLERS", "SCENARIOS",
           "FIXED_GAIN"]

#: The five controllers, in the order of every table.
CONTROLLERS = ("paper_lti", "paper_ltv", "scheduled", "rde", "output_feedback")
#: The designs with one fixed (LTI) law for the whole flight; the others vary with time.
FIXED_GAIN = ("paper_lti", "output_feedback")
#: The two disturbance scenarios.
SCENARIOS = ("paper", "wind")


@dataclass(frozen=True, eq=False)
class ControllerOutcome:
    """One controller of the comparison: its flights, margins, norms and verdicts."""

    key: str
    time_varying: bool  # False: one LTI law for the whole flight
    design_gamma: float | None  # the γ it was designed at (None: the schedule, one γ* per design time)
    flights: dict  # scenario -> Flight
    margins: FlightMargins  # along the flight, servo + gyro
    worst_rigid_pm: WorstMargin  # the one definition: smallest rigid PM where the frozen loop is stable
    frozen_norm: np.ndarray  # ‖T_zw(t)‖∞ on the design model (inf where the frozen loop is unstable)
    max_frozen_norm: float
    lost_in: tuple  # scenarios whose flight loses control
    peak_delta_rate_deg_s: float | None  # over both scenarios (None: every flight diverged)

    @property
    def kept(self) -> bool:
        """Every scenario's flight kept the vehicle."""
        return not self.lost_in


@dataclass(frozen=True)
class ScheduleFacts:
    """The optimal-γ schedule's design and its check between the design times."""

    curve: GammaCurve  # γ*(t) of the frozen-time plants at the design times
    check_step_s: float  # the interpolated schedule is checked on this grid
    all_stable: bool  # the frozen loop of the interpolated gain is stable at every check time
    worst_ratio: float  # largest norm / γ of the neighbouring designs


@dataclass(frozen=True)
class RdeFacts:
    """The RDE-based time-varying design."""

    gamma: float  # the RDE is bounded at this level (the design level)
    gamma_lower: float | None  # the RDE escapes here (None when γ was given)


@dataclass(frozen=True)
class OutputFeedbackFacts:
    """The LTI H∞ output-feedback design."""

    time_s: float
    gamma: float  # the design's certified γ
    gamma_lower: float
    gamma_opt: float
    noise_e: float  # rad/s, on the rate error
    noise_vz: float  # m/s


@dataclass(frozen=True)
class ComparisonVerdict:
    """What the comparison shows, computed from the outcomes."""

    fixed_lost: tuple  # fixed-gain designs that lose the vehicle in some scenario
    fixed_kept: tuple
    varying_lost: tuple  # time-varying laws that lose the vehicle in some scenario
    varying_kept: tuple
    schedule_worst_pm: WorstMargin
    pm_requirement_deg: float | None
    schedule_meets_pm: bool  # its worst rigid PM meets the requirement
    schedule_peak_rate_deg_s: float
    rate_limit_deg_s: float
    schedule_rate_fraction: float  # its peak δ̇ / the servo rate limit
    best_pm_kept: str | None  # the kept law with the largest worst rigid PM
    best_pm_kept_deg: float | None

    @property
    def optimal_gamma_not_best(self) -> bool:
        """The optimal-γ schedule is not the best autopilot: it misses the PM
        requirement, or another law that keeps the vehicle has a larger worst PM."""
        return (not self.schedule_meets_pm) or (self.best_pm_kept not in (None, "scheduled"))


@dataclass(frozen=True, eq=False)
class Comparison:
    """The five controllers on the same flights."""

    controllers: dict  # key -> ControllerOutcome, in CONTROLLERS order
    scenarios: tuple
    frozen_times: np.ndarray
    schedule: ScheduleFacts
    rde: RdeFacts
    output_feedback: OutputFeedbackFacts
    verdict: ComparisonVerdict
    requirements: MarginRequirements
    timings_s: dict = field(default_factory=dict)

    @property
    def gamma_curve(self) -> GammaCurve:
        return self.schedule.curve

    def flight(self, controller: str, scenario: str) -> Flight:
        return self.controllers[controller].flights[scenario]


def _frozen_norms(table, controller, times, of: PitchOutputFeedback) -> np.ndarray:
    """‖T_zw(t)‖∞ on the design model; ``of``: the output-feedback design whose
    generalised plant (with its noise levels) the dynamic controller was made for."""
    C1, D12 = DEFAULT_WEIGHTS.matrices()
    out = []
    for t in times:
        p = tracking_error_plant(table.at(t))
        # A dynamic controller closes the loop of the generalised plant it was
        # designed on (its measurements are that plant's y = [e_m, vz]); a
        # gain law, the state-feedback loop.
        if not controller.is_static and tuple(controller.measurements) != tuple(of.controller.measurements):
            out.append(np.nan)  # a dynamic law on other measurements has no generalised plant here
            continue
        if not controller.is_static:
            plant = pitch_generalized_plant(table.at(t), noise_e=of.noise_e, noise_vz=of.noise_vz)
            c = controller.at(t)
            cl = closed_loop_output_feedback(*plant, c.Ak[0], c.Bk[0], c.Ck[0], c.Dk[0])
        else:
            K = controller.gains(np.array([t]))[0:1]
            cl = closed_loop_state_feedback(p.A, p.Bw, p.B, C1, D12, np.zeros((4, 2)), K)
        out.append(hinf_norm_peak(*cl).upper)
    return np.array(out)


def comparison_verdict(outcomes: dict, requirements: MarginRequirements, rate_limit_deg_s: float) -> ComparisonVerdict:
    """The verdicts of the comparison from its per-controller outcomes."""
    fixed = [k for k in outcomes if not outcomes[k].time_varying]
    varying = [k for k in outcomes if outcomes[k].time_varying]
    sched = outcomes["scheduled"]
    pm = sched.worst_rigid_pm.value
    need = requirements.rigid_pm_deg
    kept = [k for k, o in outcomes.items() if o.kept and o.worst_rigid_pm.value is not None]
    best = max(kept, key=lambda k: outcomes[k].worst_rigid_pm.value, default=None)
    return ComparisonVerdict(
        fixed_lost=tuple(k for k in fixed if not outcomes[k].kept),
        fixed_kept=tuple(k for k in fixed if outcomes[k].kept),
        varying_lost=tuple(k for k in varying if not outcomes[k].kept),
        varying_kept=tuple(k for k in varying if outcomes[k].kept),
        schedule_worst_pm=sched.worst_rigid_pm, pm_requirement_deg=need,
        schedule_meets_pm=bool(need is None or (pm is not None and pm >= need)),
        schedule_peak_rate_deg_s=sched.peak_delta_rate_deg_s, rate_limit_deg_s=rate_limit_deg_s,
        schedule_rate_fraction=(sched.peak_delta_rate_deg_s / rate_limit_deg_s
                                if sched.peak_delta_rate_deg_s is not None else None),
        best_pm_kept=best, best_pm_kept_deg=None if best is None else outcomes[best].worst_rigid_pm.value,
    )


def compare_controllers(table=None, *, margin_step_s: float = 2.0, quick: bool = False,
                        extra: dict | None = None) -> Comparison:
    """Design, fly and analyse the five controllers (``quick``: coarser grids);
    ``extra``: more controllers by label ({label: (controller, γ or None)},
    e.g. controller files), flown and analysed beside them."""
    table = reference_vehicle() if table is None else table
    extra = dict(extra or {})
    clash = sorted(set(extra) & set(CONTROLLERS))
    if clash:
        raise InputError(f"an extra controller may not be labelled like a built-in one: {', '.join(clash)}")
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
        **{key: c for key, (c, _) in extra.items()},
    }
    design_gamma = {"paper_lti": PAPER_GAMMA["lti"], "paper_ltv": PAPER_GAMMA["ltv"], "scheduled": None,
                    "rde": rde.gamma, "output_feedback": of.result.gamma, **{k: g for k, (_, g) in extra.items()}}
    fixed_gain = FIXED_GAIN + tuple(k for k, (c, _) in extra.items() if c.times is None and c.dk_of_t is None)
    disturbances = {"paper": PaperDisturbance(),
                    "wind": WindDisturbance(table, nominal_normal_wind(t_end_s=table.span[1]))}
    start = time.perf_counter()
    flights = {key: {scenario: fly(table, c, w, table.span) for scenario, w in disturbances.items()}
               for key, c in controllers.items()}
    timings["flights"] = time.perf_counter() - start
    start = time.perf_counter()
    requirements = MarginRequirements()
    step = 10.0 if quick else margin_step_s
    grid = np.arange(table.span[0], table.span[1] + 1e-9, step)
    margins = {key: margins_along_flight(table, c, grid, servo=PAPER_SERVO, gyro=PAPER_GYRO,
                                         requirements=requirements)
               for key, c in controllers.items()}
    timings["margins"] = time.perf_counter() - start
    start = time.perf_counter()
    frozen_times = np.arange(table.span[0], table.span[1] + 1e-9, 10.0 if quick else 5.0)
    frozen = {key: _frozen_norms(table, c, frozen_times, of) for key, c in controllers.items()}
    timings["frozen_norms"] = time.perf_counter() - start
    outcomes = {
        key: ControllerOutcome(
            key=key, time_varying=key not in fixed_gain, design_gamma=design_gamma[key], flights=flights[key],
            margins=margins[key], worst_rigid_pm=WorstMargin.of(margins[key], "rigid_pm_deg"),
            frozen_norm=frozen[key], max_frozen_norm=float(np.nanmax(frozen[key])) if np.any(~np.isnan(frozen[key])) else math.nan,
            lost_in=tuple(s for s, f in flights[key].items() if f.figures.lost),
            peak_delta_rate_deg_s=max((f.figures.peak_delta_rate_deg_s for f in flights[key].values()
                                       if f.figures.peak_delta_rate_deg_s is not None), default=None),
        )
        for key in CONTROLLERS + tuple(extra)
    }
    check_times = schedule.check_times
    return Comparison(
        controllers=outcomes, scenarios=tuple(disturbances), frozen_times=frozen_times,
        schedule=ScheduleFacts(curve=schedule.curve,
                               check_step_s=float(check_times[1] - check_times[0]) if check_times.size > 1 else 0.0,
                               all_stable=schedule.all_stable, worst_ratio=schedule.worst_ratio),
        rde=RdeFacts(gamma=rde.gamma, gamma_lower=rde.gamma_lower),
        output_feedback=OutputFeedbackFacts(time_s=of.time_s, gamma=of.result.gamma,
                                            gamma_lower=of.result.gamma_lower, gamma_opt=of.result.gamma_opt,
                                            noise_e=of.noise_e, noise_vz=of.noise_vz),
        verdict=comparison_verdict(outcomes, requirements, math.degrees(PAPER_SERVO.rate_limit)),
        requirements=requirements, timings_s=timings,
    )
