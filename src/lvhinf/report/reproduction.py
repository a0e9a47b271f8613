"""The paper, re-derived: designs, the claims at the design points, flights.

:func:`reproduce` computes everything the reproduction report shows and
returns it as one :class:`Reproduction` (no files); the report writer
(:mod:`lvhinf.report.reproduction_report`) turns it into figures, tables and
Markdown. Every number has its independent check here, before it is reported:

* weights: the recovered Q is handed to the checked Riccati solver, which must
  return the optimiser's X (:func:`~lvhinf.control.weight_recovery.recover_weight`);
* γ: each design is certified by the level-set H∞ norm of its closed loop
  (:func:`~lvhinf.core.hinf.hinf_state_feedback`); the norms of the *printed*
  controllers are level-set norms cross-checked against a frequency sweep
  (:func:`swept_peak`);
* stability: closed-loop eigenvalues, on the design model and on the loop with
  servo and gyro (:func:`~lvhinf.control.loop.frozen_closed_loop`);
* flights: the simulation engine, whose accuracy its own tests establish.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from lvhinf.analysis.margins import FlightMargins, margins_along_flight
from lvhinf.control.design import PitchDesign, design_pitch_autopilot
from lvhinf.control.loop import frozen_closed_loop
from lvhinf.control.paper import (
    PAPER_GAMMA,
    PAPER_K_LTI,
    PAPER_WEIGHTS,
    PAPER_X_LTI,
    PAPER_X_LTV,
    paper_lti_controller,
    paper_ltv_controller,
)
from lvhinf.control.weight_recovery import WeightRecovery, recover_weight, weight_factor
from lvhinf.control.weights import PitchWeights
from lvhinf.core.hinf import closed_loop_state_feedback
from lvhinf.core.norms import NormResult, hinf_norm_peak, sigma_max
from lvhinf.core.riccati import lqr_care
from lvhinf.errors import NumericalError
from lvhinf.sim import SimulationConfig, SimulationResult, simulate
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO
from lvhinf.vehicle.body import tracking_error_plant
from lvhinf.vehicle.disturbances import PaperDisturbance
from lvhinf.vehicle.paper import PAPER_DESIGN_POINTS, paper_coefficients
from lvhinf.vehicle.reference import reference_vehicle
from lvhinf.vehicle.table import CoefficientTable

__all__ = ["Reproduction", "DesignCheck", "FlightCheck", "FlightMargins", "reproduce", "swept_peak", "DESIGN_POINTS",
           "WINDOW_S"]

#: The paper's two designs: key -> (section, flight time, table, printed X, printed K).
DESIGN_POINTS = {
    "ltv": ("§4.1", 100.0, "Table 1", PAPER_X_LTV, None),
    "lti": ("§4.2", 60.0, "Table 2", PAPER_X_LTI, PAPER_K_LTI),
}
#: Early-flight window over which both controllers are compared as well (the
#: LTI design point; the printed LTI gain stops stabilising the vehicle later).
WINDOW_S = (0.0, 60.0)
#: Grid of the frozen-time stability scan along the flight.
FROZEN_STEP_S = 0.5
#: Pitch-angle error that counts as loss of control (a flight is reported
#: "diverged" only when its states blow up, which comes seconds later).
LOSS_OF_CONTROL_DEG = 10.0
#: Grid of the margins along the flight (`lvhinf margins --times` for finer).
MARGIN_STEP_S = 2.0


def swept_peak(A, B, C, D, norm: NormResult, *, n: int = 600) -> float:
    """Largest σ̄ on a log-spaced frequency grid around the poles, as an
    independent check of a level-set norm: it must not exceed the norm's upper
    bound (and the norm's value is attained at its peak frequency)."""
    poles = np.abs(np.linalg.eigvals(A))
    poles = poles[poles > 0]
    lo = 1e-3 * (poles.min() if poles.size else 1.0)
    hi = 1e3 * (poles.max() if poles.size else 1.0)
    grid = np.concatenate([[0.0], np.geomspace(lo, hi, n)])
    swept = max(sigma_max(A, B, C, D, w) for w in grid)
    at_peak = sigma_max(A, B, C, D, norm.peak_frequency) if np.isfinite(norm.peak_frequency) else norm.value
    if swept > norm.upper * (1 + 1e-9) or at_peak < norm.value * (1 - 1e-9):
        raise NumericalError(
            f"H∞ norm check failed: level sets give [{norm.value:.9g}, {norm.upper:.9g}], "
            f"a frequency sweep {swept:.9g}, σ̄ at the peak {at_peak:.9g}"
        )
    return float(swept)


@dataclass(frozen=True)
class DesignCheck:
    """One published design, re-derived and checked at its design point."""

    key: str
    section: str
    time_s: float
    table_name: str
    gamma: float
    coefficients: dict
    weights: PitchWeights  # from the recovery
    recovery: WeightRecovery
    design: PitchDesign  # at the paper's γ with the recovered weight
    optimal: PitchDesign  # optimal γ with the same weight
    paper_K: np.ndarray  # the printed controller's gain at the design point
    paper_K_source: str
    paper_poles: np.ndarray  # of the printed controller on the design plant
    paper_norm: NormResult  # its ‖T_zw‖∞ with the recovered weight
    paper_norm_swept: float
    lqr_units: float  # an LQR design (γ = ∞) with the weight Q + γ⁻² X Bw Bwᵀ X vs the printed X, half-units

    @property
    def paper_stable(self) -> bool:
        return bool(np.max(self.paper_poles.real) < 0.0)


@dataclass(frozen=True)
class FlightCheck:
    """One published controller flown on the reference vehicle."""

    key: str
    description: str
    full: SimulationResult  # the whole flight
    window: SimulationResult  # WINDOW_S only

    def summary(self, which: str = "full") -> dict:
        result = self.full if which == "full" else self.window
        out = result.summary.flight()
        error = np.abs(result.histories["theta_c"][:, 0] - result.histories["theta"][:, 0])
        lost = np.flatnonzero(error > np.radians(LOSS_OF_CONTROL_DEG))
        out["loss_of_control_s"] = float(result.t[lost[0]]) if lost.size else None
        return out


@dataclass(frozen=True)
class Reproduction:
    table: CoefficientTable
    coefficient_agreement: dict  # time -> name -> (paper, ours, relative difference)
    designs: dict  # key -> DesignCheck
    cross_checks: list  # dicts: controller, plant, poles, stable
    frozen_times: np.ndarray
    frozen_max_real: dict  # (controller, loop) -> max Re λ along the flight
    flights: dict  # key -> FlightCheck
    margins: dict  # key -> FlightMargins (servo + gyro in the loop)
    disturbance: PaperDisturbance
    timings_s: dict = field(default_factory=dict)


def _printed_gain(key: str, coefficients) -> tuple[np.ndarray, str]:
    if key == "lti":
        return np.asarray(PAPER_K_LTI, float), "Eq. 15 as printed"
    plant = tracking_error_plant(coefficients)
    return plant.B.T @ PAPER_X_LTV, "Eq. 13: B(100 s)ᵀ X∞ of Eq. 12"


def _check_design(key: str) -> DesignCheck:
    section, t, table_name, X_paper, K_paper = DESIGN_POINTS[key]
    gamma = PAPER_GAMMA[key]
    coefficients = dict(paper_coefficients(t))
    plant = tracking_error_plant(coefficients)
    recovery = recover_weight(plant, gamma, X_paper, K_paper=K_paper)
    weights = PitchWeights(recovery.C, name=f"recovered-{key}",
                           source=f"recovered from {section} ({table_name}, gamma {gamma:g})")
    design = design_pitch_autopilot(coefficients, time_s=t, gamma=gamma, weights=weights)
    optimal = design_pitch_autopilot(coefficients, time_s=t, gamma=None, weights=weights)
    K, source = _printed_gain(key, coefficients)
    C1, D12 = weights.matrices()
    Acl, Bcl, Ccl, Dcl = closed_loop_state_feedback(plant.A, plant.Bw, plant.B, C1, D12, np.zeros((4, 2)), K)
    norm = hinf_norm_peak(Acl, Bcl, Ccl, Dcl)
    swept = swept_peak(Acl, Bcl, Ccl, Dcl, norm) if np.isfinite(norm.value) else float("inf")
    # Can the digits tell γ at all? X also solves the LQR equation of the weight
    # Q + γ⁻² X Bw Bwᵀ X (⪰ 0); the checked LQR solver's answer for it is compared.
    Xr = recovery.X
    Q_lqr = recovery.Q + Xr @ plant.Bw @ plant.Bw.T @ Xr / gamma**2
    C1_lqr = np.vstack([weight_factor(Q_lqr), np.zeros((1, 3))])
    lqr = lqr_care(plant.A, plant.B, C1_lqr, D12)  # checked like every Riccati solution
    lqr_units = float(np.max(np.abs(lqr.X - X_paper)) / recovery.half_unit)
    return DesignCheck(
        key=key, section=section, time_s=t, table_name=table_name, gamma=gamma, coefficients=coefficients,
        weights=weights, recovery=recovery, design=design, optimal=optimal, paper_K=K, paper_K_source=source,
        paper_poles=np.linalg.eigvals(Acl), paper_norm=norm, paper_norm_swept=swept, lqr_units=lqr_units,
    )


def _cross_checks(designs: dict) -> list:
    """Each printed controller on the *other* design point's published plant."""
    out = []
    for key, other in (("lti", "ltv"), ("ltv", "lti")):
        t = DESIGN_POINTS[other][1]
        coefficients = paper_coefficients(t)
        K = designs[key].paper_K if key == "lti" else tracking_error_plant(coefficients).B.T @ PAPER_X_LTV
        poles = np.linalg.eigvals(frozen_closed_loop(coefficients, K))
        out.append({"controller": key, "plant": f"{DESIGN_POINTS[other][2]} (t = {t:g} s)", "time_s": t,
                    "K": K, "poles": poles, "stable": bool(np.max(poles.real) < 0.0)})
    return out


def _frozen_scan(table, controllers) -> tuple[np.ndarray, dict]:
    t0, t1 = table.span
    times = np.arange(t0, t1 + 1e-9, FROZEN_STEP_S)
    out = {}
    for key, controller in controllers.items():
        gains = controller.gains(times)
        for loop, kwargs in (("design model", {}), ("servo + gyro", {"servo": PAPER_SERVO, "gyro": PAPER_GYRO})):
            out[(key, loop)] = np.array([
                np.max(np.linalg.eigvals(frozen_closed_loop(table.at(t), gains[i:i + 1], **kwargs)).real)
                for i, t in enumerate(times)
            ])
    return times, out


def reproduce(*, table: CoefficientTable | None = None) -> Reproduction:
    """Re-derive the paper's designs, check its claims and fly its controllers."""
    timings = {}
    start = time.perf_counter()
    table = reference_vehicle() if table is None else table
    agreement = {
        tp: {k: (v, float(table.at(tp)[k]), float(table.at(tp)[k]) / v - 1.0) for k, v in coeffs.items()}
        for tp, coeffs in PAPER_DESIGN_POINTS.items()
    }
    designs = {key: _check_design(key) for key in ("ltv", "lti")}
    # The recovered weights must be the ones the package ships as PAPER_WEIGHTS
    # (else the documented defaults have drifted from what the recovery finds).
    for key, check in designs.items():
        shipped = check.weights.Q - PAPER_WEIGHTS[key].Q
        if np.max(np.abs(shipped)) > 1e-6 * np.max(np.abs(check.weights.Q)):
            raise NumericalError(f"the shipped PAPER_WEIGHTS[{key!r}] differ from the recovered weight")
    timings["designs"] = time.perf_counter() - start
    cross = _cross_checks(designs)

    controllers = {"lti": paper_lti_controller(), "ltv": paper_ltv_controller(table)}
    start = time.perf_counter()
    frozen_times, frozen = _frozen_scan(table, controllers)
    timings["frozen_scan"] = time.perf_counter() - start
    start = time.perf_counter()
    grid = np.arange(table.span[0], table.span[1] + 1e-9, MARGIN_STEP_S)
    margins = {key: margins_along_flight(table, c, grid, servo=PAPER_SERVO, gyro=PAPER_GYRO)
               for key, c in controllers.items()}
    timings["margins"] = time.perf_counter() - start

    disturbance = PaperDisturbance()
    t0, t1 = table.span
    full = SimulationConfig(t_start_s=t0, t_end_s=min(t1, 150.0))
    window = SimulationConfig(t_start_s=WINDOW_S[0], t_end_s=WINDOW_S[1])
    descriptions = {
        "lti": "the paper's LTI gain (Eq. 15, designed at t = 60 s)",
        "ltv": "the paper's LTV law K(t) = B(t)ᵀ X∞ (Eqs. 12-13, X∞ from t = 100 s)",
    }
    start = time.perf_counter()
    flights = {
        key: FlightCheck(key, descriptions[key],
                         full=simulate(table, c, disturbance=disturbance, config=full),
                         window=simulate(table, c, disturbance=disturbance, config=window))
        for key, c in controllers.items()
    }
    timings["simulations"] = time.perf_counter() - start
    return Reproduction(table=table, coefficient_agreement=agreement, designs=designs, cross_checks=cross,
                        frozen_times=frozen_times, frozen_max_real=frozen, flights=flights,
                        margins=margins, disturbance=disturbance, timings_s=timings)
