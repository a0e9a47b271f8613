"""The paper, re-derived: designs, the claims at the design points, flights,
and the verdicts on the paper's claims.

:func:`reproduce` computes everything the reproduction report shows and
returns it as one :class:`Reproduction` (no files); the report
(:mod:`lvhinf.report.reproduction_report`) renders it. Every conclusion the
report states is a field here, computed from the numbers (the verdicts), so a
different outcome gives a different sentence. Every number has its
independent check here, before it is reported:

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

import enum
import time
from dataclasses import dataclass, field

import numpy as np

from lvhinf.analysis.margins import FlightMargins, intervals, margins_along_flight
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
from lvhinf.control.weight_recovery import WeightRecovery, assess_weight, recover_weight, weight_factor
from lvhinf.control.weights import PitchWeights
from lvhinf.core.hinf import closed_loop_state_feedback
from lvhinf.core.norms import NormResult, hinf_norm_peak, sigma_max, sigma_max_many
from lvhinf.core.riccati import lqr_care
from lvhinf.errors import NumericalError
from lvhinf.studies.common import Flight, WorstMargin, fly
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO
from lvhinf.vehicle.body import STATE_NAMES, tracking_error_plant
from lvhinf.vehicle.disturbances import PaperDisturbance
from lvhinf.vehicle.paper import PAPER_DESIGN_POINTS, paper_coefficients
from lvhinf.vehicle.reference import reference_vehicle
from lvhinf.vehicle.table import CoefficientTable

__all__ = ["Reproduction", "DesignCheck", "CrossCheck", "FrozenScan", "FlightCheck", "WorstMargins",
           "WeightComparison", "CoefficientAgreement", "TrackingComparison", "PaperConclusion", "Reason",
           "reproduce", "swept_peak", "DESIGN_POINTS", "WINDOW_S", "FROZEN_LOOPS"]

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
#: The two loops of the frozen-time scan: the design model (A - BK), and the
#: loop with the servo's linear part and the rate gyro.
FROZEN_LOOPS = ("design model", "servo + gyro")
#: Grid of the margins along the flight (`lvhinf margins --times` for finer).
MARGIN_STEP_S = 2.0
#: The worst margins the report tabulates (FlightMargins series names).
WORST_MARGIN_NAMES = ("rigid_pm_deg", "gm_increase_db", "gm_reduction_db", "delay_margin_s", "disk_alpha")

# Thresholds of the verdicts (each verdict's docstring says how it is used).
#: The reference vehicle "reproduces" Tables 1-2 when every coefficient agrees to this (relative).
COEFFICIENT_RTOL = 1e-9
#: Eigenvalues of a weight below this fraction of its largest count as zero (numerical rank).
WEIGHT_RANK_RTOL = 1e-7
#: A weight entry is "determined" by the printed digits when its spread is below this fraction of it.
DETERMINED_RTOL = 0.1
#: γ "binds" when the printed controller's ‖T_zw‖∞ uses more than this fraction of it.
GAMMA_BINDS_FRACTION = 0.5
#: Half-units within which a value rounds to the printed digit.
ROUNDING_UNITS = 1.0
#: A shipped weight is a recovered one when its worst deviation from the printed digits is the
#: recovery's optimum to this many half-units (the optimisers' tolerance, and SB02MD against the
#: toolkit's Riccati solver, are ~1e-4 half-units).
OPTIMUM_UNITS = 1e-3


def swept_peak(A, B, C, D, norm: NormResult, *, n: int = 600) -> float:
    """Largest σ̄ on a log-spaced frequency grid around the poles, as an
    independent check of a level-set norm: it must not exceed the norm's upper
    bound (and the norm's value is attained at its peak frequency)."""
    poles = np.abs(np.linalg.eigvals(A))
    poles = poles[poles > 0]
    lo = 1e-3 * (poles.min() if poles.size else 1.0)
    hi = 1e3 * (poles.max() if poles.size else 1.0)
    grid = np.concatenate([[0.0], np.geomspace(lo, hi, n)])
    values = sigma_max_many(A, B, C, D, grid)
    if not np.all(np.isfinite(values)):
        raise NumericalError(f"H∞ norm check failed: the frequency sweep gives a non-finite σ̄ at "
                             f"ω = {grid[~np.isfinite(values)][0]:.6g} rad/s")
    swept = float(np.max(values))
    at_peak = sigma_max(A, B, C, D, norm.peak_frequency) if np.isfinite(norm.peak_frequency) else norm.value
    if swept > norm.upper * (1 + 1e-9) or at_peak < norm.value * (1 - 1e-9):
        raise NumericalError(
            f"H∞ norm check failed: level sets give [{norm.value:.9g}, {norm.upper:.9g}], "
            f"a frequency sweep {swept:.9g}, σ̄ at the peak {at_peak:.9g}"
        )
    return float(swept)


@dataclass(frozen=True)
class CoefficientAgreement:
    """One coefficient of the paper's Tables 1-2 against the reference vehicle."""

    time_s: float
    name: str
    paper: float
    ours: float
    relative: float  # ours / paper - 1


@dataclass(frozen=True, eq=False)
class DesignCheck:
    """One published design, re-derived and checked at its design point, with
    the verdicts on it (fields after ``lqr_units``)."""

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
    # -- verdicts -----------------------------------------------------------
    printed_X_exact: bool  # the printed X∞ implies a weight ⪰ 0 (else it is exact for no weight)
    K_within_rounding: bool | None  # the redesign's gain rounds to the printed K (None: no K printed)
    weight_eigenvalues: np.ndarray  # of the recovered Q, ascending
    weight_rank: int  # numerical rank of Q at WEIGHT_RANK_RTOL
    weight_unweighted_state: str | None  # the state its (near) null direction is, when rank-deficient
    diagonal_within_rounding: bool  # the best diagonal weight reproduces the printed digits too
    relative_spread: np.ndarray  # Q_spread / |Q|: how loosely the printed digits determine each entry
    gamma_ratio: float  # the paper's γ / the optimal γ*
    gamma_binds: bool  # printed ‖T_zw‖∞ > GAMMA_BINDS_FRACTION γ (else γ is far from active)
    lqr_reproduces: bool  # the LQR design (γ = ∞) rounds to the printed X∞ too: the digits cannot tell γ
    peak_at_low_frequency: bool  # the norm peaks below every closed-loop pole but the slowest
    optimal_gain_ratio: float  # largest |K| entry of the γ* design / that of the printed controller
    gain_relative_difference: np.ndarray  # |K_redesign - K_printed| / |K_printed|, entry by entry

    @property
    def paper_stable(self) -> bool:
        return bool(np.max(self.paper_poles.real) < 0.0)

    @property
    def least_determined_gain(self) -> int:
        """Index of the gain entry the printed digits determine least (largest relative difference)."""
        return int(np.argmax(self.gain_relative_difference))


@dataclass(frozen=True)
class WeightComparison:
    """The two recovered weights against each other and against what the
    printed digits determine."""

    entry: str  # the Q entry that separates the two designs most, e.g. "Q11"
    lti: float
    ltv: float
    separation: float  # |Q_lti - Q_ltv| / (spread_lti + spread_ltv) at that entry
    differ: bool  # separation > 1: the paper re-weighted between the designs
    block_relative_spread: float  # largest relative spread of the (∫e, e) entries, both designs
    vz_relative_spread: float  # smallest relative spread of the entries involving vz, both designs
    vz_determined: bool  # some vz entry is determined (spread < DETERMINED_RTOL of it)


@dataclass(frozen=True, eq=False)
class CrossCheck:
    """A printed controller on the *other* design point's published plant."""

    controller: str
    plant: str
    time_s: float
    K: np.ndarray
    poles: np.ndarray
    stable: bool


@dataclass(frozen=True, eq=False)
class FrozenScan:
    """Largest real part of the frozen-time closed-loop eigenvalues along the flight."""

    controller: str
    times: np.ndarray
    design_model: np.ndarray  # A - BK, 1/s
    servo_gyro: np.ndarray  # with the servo's linear part and the rate gyro, 1/s
    unstable_s: tuple  # (start, end) intervals where the design-model loop is unstable
    first_unstable_s: float | None
    largest_max_real: float  # over the flight, design model, 1/s
    slow_drift: bool  # unstable somewhere, but the fastest growth's time constant exceeds the flight

    def loop(self, name: str) -> np.ndarray:
        """The scan of one of :data:`FROZEN_LOOPS`."""
        return {"design model": self.design_model, "servo + gyro": self.servo_gyro}[name]

    @property
    def time_constant_s(self) -> float:
        """1 / the largest growth rate (inf when stable throughout)."""
        return 1.0 / self.largest_max_real if self.largest_max_real > 0 else float("inf")


@dataclass(frozen=True, eq=False)
class FlightCheck:
    """One published controller flown on the reference vehicle."""

    key: str
    description: str
    full: Flight  # the whole flight
    window: Flight  # WINDOW_S only


@dataclass(frozen=True)
class WorstMargins:
    """The worst margins of one controller along the flight (servo + gyro)."""

    rigid_pm_deg: WorstMargin
    gm_increase_db: WorstMargin
    gm_reduction_db: WorstMargin
    delay_margin_s: WorstMargin
    disk_alpha: WorstMargin

    @classmethod
    def of(cls, margins: FlightMargins) -> WorstMargins:
        return cls(**{name: WorstMargin.of(margins, name) for name in WORST_MARGIN_NAMES})


@dataclass(frozen=True)
class TrackingComparison:
    """Which controller tracks better over a window, by the RMS pitch-rate error."""

    window_s: tuple[float, float]
    better: str  # controller key
    worse: str
    better_rms_deg_s: float
    worse_rms_deg_s: float

    @property
    def relative_improvement(self) -> float:
        """1 - better / worse (0.07: 7 % lower RMS)."""
        return 1.0 - self.better_rms_deg_s / self.worse_rms_deg_s


class Reason(enum.Enum):
    """Why the paper's conclusion holds or not."""

    LTI_LOST_TRACKS_BETTER_BEFORE = "the LTI flight is lost, but over the early window the LTI gain tracks better"
    LTI_LOST_TRACKS_WORSE_BEFORE = "the LTI flight is lost, and the LTV law tracks better over the early window too"
    LTV_LOST = "the LTV flight is lost"
    LTV_TRACKS_BETTER = "both flights are kept; the LTV law has the lower RMS pitch-rate error"
    LTI_TRACKS_BETTER = "both flights are kept; the LTI gain has the lower RMS pitch-rate error"


@dataclass(frozen=True)
class PaperConclusion:
    """The paper's conclusion ("LTV tracks well, LTI errors are noticeable"), tested on the flights."""

    holds: bool
    reason: Reason
    lti_lost_s: float | None  # loss of control of the LTI flight (None: kept)
    ltv_lost_s: float | None
    lti_rms_deg_s: float | None  # whole flight (None: it diverged)
    ltv_rms_deg_s: float | None
    window: TrackingComparison  # over WINDOW_S
    window_lti_stable: bool  # the LTI frozen loop is stable over the whole window
    lti_design_time_s: float
    lti_unstable_from_s: float | None  # first time the LTI frozen loop (design model) is unstable


@dataclass(frozen=True, eq=False)
class Reproduction:
    """Everything ``lvhinf reproduce`` reports, verdicts included."""

    table: CoefficientTable
    coefficients: tuple  # CoefficientAgreement, per design point and coefficient
    coefficients_max_relative: float
    coefficients_reproduced: bool  # every coefficient within COEFFICIENT_RTOL
    designs: dict  # key -> DesignCheck
    weights: WeightComparison
    cross_checks: tuple  # CrossCheck, the LTI gain first
    frozen: dict  # key -> FrozenScan
    flights: dict  # key -> FlightCheck
    margins: dict  # key -> FlightMargins (servo + gyro in the loop)
    worst_margins: dict  # key -> WorstMargins
    conclusion: PaperConclusion
    disturbance: PaperDisturbance
    timings_s: dict = field(default_factory=dict)

    def cross_check(self, controller: str) -> CrossCheck:
        return next(c for c in self.cross_checks if c.controller == controller)


def _printed_gain(key: str, coefficients) -> tuple[np.ndarray, str]:
    if key == "lti":
        return np.asarray(PAPER_K_LTI, float), "Eq. 15 as printed"
    plant = tracking_error_plant(coefficients)
    return plant.B.T @ PAPER_X_LTV, "Eq. 13: B(100 s)ᵀ X∞ of Eq. 12"


def _relative(difference, reference) -> np.ndarray:
    """|difference| / |reference|, entry by entry (inf where the reference is 0)."""
    difference, reference = np.abs(np.asarray(difference, float)), np.abs(np.asarray(reference, float))
    out = np.full(reference.shape, np.inf)
    np.divide(difference, reference, out=out, where=reference > 0)
    return out


def _check_design(key: str) -> DesignCheck:
    section, t, table_name, X_paper, K_paper = DESIGN_POINTS[key]
    gamma = PAPER_GAMMA[key]
    coefficients = dict(paper_coefficients(t))
    plant = tracking_error_plant(coefficients)
    # The weight recovery is a minimax whose optimum is a value, not always a
    # point: several weights reach it (Eq. 14's does), and which one an
    # optimiser returns depends on its version. The package ships one of them
    # as PAPER_WEIGHTS; it is certified here to reach the recovery's optimum
    # (to 1e-3 half-units) and it is the weight every number below is of.
    recovered = recover_weight(plant, gamma, X_paper, K_paper=K_paper)
    recovery = assess_weight(plant, gamma, PAPER_WEIGHTS[key].Q, X_paper, K_paper=K_paper)
    if not (recovery.within_rounding and abs(recovery.max_units - recovered.max_units) <= OPTIMUM_UNITS):
        raise NumericalError(
            f"the shipped PAPER_WEIGHTS[{key!r}] is not a recovered weight: its design is within "
            f"{recovery.max_units:.6f} half-units of the printed digits, the recovery's optimum "
            f"{recovered.max_units:.6f}")
    weights = PitchWeights(PAPER_WEIGHTS[key].C, name=f"recovered-{key}",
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

    # Verdicts, from the numbers above.
    poles = np.linalg.eigvals(Acl)
    lam, V = np.linalg.eigh(0.5 * (recovery.Q + recovery.Q.T))
    rank = int(np.sum(lam > WEIGHT_RANK_RTOL * lam[-1]))
    unweighted = STATE_NAMES[int(np.argmax(np.abs(V[:, 0])))] if rank < lam.size else None
    speeds = np.sort(np.abs(poles.real))
    return DesignCheck(
        key=key, section=section, time_s=t, table_name=table_name, gamma=gamma, coefficients=coefficients,
        weights=weights, recovery=recovery, design=design, optimal=optimal, paper_K=K, paper_K_source=source,
        paper_poles=poles, paper_norm=norm, paper_norm_swept=swept, lqr_units=lqr_units,
        printed_X_exact=bool(recovery.printed_min_eig >= 0.0),
        K_within_rounding=None if recovery.K_units is None else bool(np.max(recovery.K_units) <= ROUNDING_UNITS),
        weight_eigenvalues=lam, weight_rank=rank, weight_unweighted_state=unweighted,
        diagonal_within_rounding=bool(recovery.diagonal.max_units <= ROUNDING_UNITS),
        relative_spread=_relative(recovery.Q_spread, recovery.Q),
        gamma_ratio=float(gamma / optimal.result.gamma_opt),
        gamma_binds=bool(norm.value > GAMMA_BINDS_FRACTION * gamma),
        lqr_reproduces=bool(lqr_units <= ROUNDING_UNITS),
        peak_at_low_frequency=bool(norm.peak_frequency < speeds[1]) if speeds.size > 1 else False,
        optimal_gain_ratio=float(np.max(np.abs(optimal.result.K)) / np.max(np.abs(K))),
        gain_relative_difference=_relative(design.result.K[0] - K[0], K[0]),
    )


def _weight_comparison(lti: DesignCheck, ltv: DesignCheck) -> WeightComparison:
    a, b = lti.recovery, ltv.recovery
    separation = np.abs(a.Q - b.Q) / (np.abs(a.Q_spread) + np.abs(b.Q_spread))
    upper = np.triu(np.ones_like(separation, bool))
    i, j = np.unravel_index(int(np.argmax(np.where(upper, separation, -np.inf))), separation.shape)
    vz = STATE_NAMES.index("vz")
    block = [(r, c) for r in range(3) for c in range(r, 3) if vz not in (r, c)]
    with_vz = [(r, c) for r in range(3) for c in range(r, 3) if vz in (r, c)]
    spreads = (lti.relative_spread, ltv.relative_spread)
    vz_min = float(min(s[r, c] for s in spreads for r, c in with_vz))
    return WeightComparison(
        entry=f"Q{i + 1}{j + 1}", lti=float(a.Q[i, j]), ltv=float(b.Q[i, j]), separation=float(separation[i, j]),
        differ=bool(separation[i, j] > 1.0),
        block_relative_spread=float(max(s[r, c] for s in spreads for r, c in block)),
        vz_relative_spread=vz_min, vz_determined=bool(vz_min < DETERMINED_RTOL),
    )


def _cross_checks(designs: dict) -> tuple[CrossCheck, ...]:
    """Each printed controller on the *other* design point's published plant."""
    out = []
    for key, other in (("lti", "ltv"), ("ltv", "lti")):
        t = DESIGN_POINTS[other][1]
        coefficients = paper_coefficients(t)
        K = designs[key].paper_K if key == "lti" else tracking_error_plant(coefficients).B.T @ PAPER_X_LTV
        poles = np.linalg.eigvals(frozen_closed_loop(coefficients, K))
        out.append(CrossCheck(controller=key, plant=f"{DESIGN_POINTS[other][2]} (t = {t:g} s)", time_s=t, K=K,
                              poles=poles, stable=bool(np.max(poles.real) < 0.0)))
    return tuple(out)


def _frozen_scan(table, key, controller) -> FrozenScan:
    t0, t1 = table.span
    times = np.arange(t0, t1 + 1e-9, FROZEN_STEP_S)
    gains = controller.gains(times)
    scans = {}
    for loop, kwargs in zip(FROZEN_LOOPS, ({}, {"servo": PAPER_SERVO, "gyro": PAPER_GYRO}), strict=True):
        scans[loop] = np.array([
            np.max(np.linalg.eigvals(frozen_closed_loop(table.at(t), gains[i:i + 1], **kwargs)).real)
            for i, t in enumerate(times)
        ])
    design = scans["design model"]
    unstable = intervals(times, design > 0)
    largest = float(np.max(design))
    return FrozenScan(controller=key, times=times, design_model=design, servo_gyro=scans["servo + gyro"],
                      unstable_s=tuple(unstable), first_unstable_s=unstable[0][0] if unstable else None,
                      largest_max_real=largest,
                      slow_drift=bool(largest > 0 and 1.0 / largest > times[-1] - times[0]))


def _conclusion(flights: dict, frozen: dict, designs: dict) -> PaperConclusion:
    full = {k: f.full.figures for k, f in flights.items()}
    window = {k: f.window.figures for k, f in flights.items()}
    better, worse = sorted(("lti", "ltv"), key=lambda k: window[k].rms_rate_error_deg_s)
    tracking = TrackingComparison(window_s=WINDOW_S, better=better, worse=worse,
                                  better_rms_deg_s=window[better].rms_rate_error_deg_s,
                                  worse_rms_deg_s=window[worse].rms_rate_error_deg_s)
    lti_lost, ltv_lost = full["lti"].loss_of_control_s, full["ltv"].loss_of_control_s
    lti_unstable = frozen["lti"].first_unstable_s
    if ltv_lost is not None:
        holds, reason = False, Reason.LTV_LOST
    elif lti_lost is not None:
        holds = True
        reason = Reason.LTI_LOST_TRACKS_BETTER_BEFORE if better == "lti" else Reason.LTI_LOST_TRACKS_WORSE_BEFORE
    elif full["ltv"].rms_rate_error_deg_s < full["lti"].rms_rate_error_deg_s:
        holds, reason = True, Reason.LTV_TRACKS_BETTER
    else:
        holds, reason = False, Reason.LTI_TRACKS_BETTER
    return PaperConclusion(
        holds=holds, reason=reason, lti_lost_s=lti_lost, ltv_lost_s=ltv_lost,
        lti_rms_deg_s=full["lti"].rms_rate_error_deg_s, ltv_rms_deg_s=full["ltv"].rms_rate_error_deg_s,
        window=tracking, window_lti_stable=lti_unstable is None or lti_unstable > WINDOW_S[1],
        lti_design_time_s=designs["lti"].time_s, lti_unstable_from_s=lti_unstable,
    )


def reproduce(*, table: CoefficientTable | None = None) -> Reproduction:
    """Re-derive the paper's designs, check its claims and fly its controllers."""
    timings = {}
    start = time.perf_counter()
    table = reference_vehicle() if table is None else table
    agreement = tuple(
        CoefficientAgreement(time_s=tp, name=k, paper=v, ours=float(table.at(tp)[k]),
                             relative=float(table.at(tp)[k]) / v - 1.0)
        for tp, coeffs in PAPER_DESIGN_POINTS.items() for k, v in coeffs.items()
    )
    worst_coefficient = max(abs(c.relative) for c in agreement)
    designs = {key: _check_design(key) for key in ("ltv", "lti")}
    timings["designs"] = time.perf_counter() - start
    cross = _cross_checks(designs)

    controllers = {"lti": paper_lti_controller(), "ltv": paper_ltv_controller(table)}
    start = time.perf_counter()
    frozen = {key: _frozen_scan(table, key, c) for key, c in controllers.items()}
    timings["frozen_scan"] = time.perf_counter() - start
    start = time.perf_counter()
    grid = np.arange(table.span[0], table.span[1] + 1e-9, MARGIN_STEP_S)
    margins = {key: margins_along_flight(table, c, grid, servo=PAPER_SERVO, gyro=PAPER_GYRO)
               for key, c in controllers.items()}
    timings["margins"] = time.perf_counter() - start

    disturbance = PaperDisturbance()
    t0, t1 = table.span
    full_span = (t0, min(t1, 150.0))
    descriptions = {
        "lti": "the paper's LTI gain (Eq. 15, designed at t = 60 s)",
        "ltv": "the paper's LTV law K(t) = B(t)ᵀ X∞ (Eqs. 12-13, X∞ from t = 100 s)",
    }
    start = time.perf_counter()
    flights = {
        key: FlightCheck(key, descriptions[key], full=fly(table, c, disturbance, full_span),
                         window=fly(table, c, disturbance, WINDOW_S))
        for key, c in controllers.items()
    }
    timings["simulations"] = time.perf_counter() - start
    return Reproduction(
        table=table, coefficients=agreement, coefficients_max_relative=worst_coefficient,
        coefficients_reproduced=worst_coefficient <= COEFFICIENT_RTOL, designs=designs,
        weights=_weight_comparison(designs["lti"], designs["ltv"]), cross_checks=cross, frozen=frozen,
        flights=flights, margins=margins, worst_margins={k: WorstMargins.of(fm) for k, fm in margins.items()},
        conclusion=_conclusion(flights, frozen, designs), disturbance=disturbance, timings_s=timings,
    )
