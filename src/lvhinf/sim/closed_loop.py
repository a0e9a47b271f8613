"""Closed-loop flight of the pitch autopilot through the atmospheric phase.

Loop (per flight; N flights are integrated together, vectorised over N):

    plant      Eq. 11, time-varying:  x̂ = [∫e, e, vz],  u = δ
    servo      δ̇ = sat((δc - δ)/τ) with rate (and position) limits — nonlinear
    gyro       q_m'' = ωn² (q - q_m) - 2ζωn q_m',  q = qc - e   (or ideal: q_m = q)
    controller integrates the measured error e_m = qc - q_m; δc = -K(t) [∫e_m, e_m, vz]

State (7 per flight): [∫e, e, vz, δ, q_m, q_m', ∫e_m].

Numerics: classical fixed-step RK4. The gyro's poles (|λ| = 80π ≈ 251 rad/s,
ζ = 0.25) set the step: RK4 is stable for |λ dt| ≲ 2.8 and its error per step
scales as (λ dt)⁵; dt = 2 ms gives |λ dt| = 0.5, which keeps the summary
figures within 1e-6 (relative) of an adaptive DOP853 reference at rtol 1e-10
when the rate limit is inactive (tests/sim). The servo's saturation makes the
right-hand side only Lipschitz where the limit engages; RK4 then loses order
locally, and the tests state the agreement with a tight adaptive reference in
that case too. Every time-varying quantity (coefficients, command, gains) is
evaluated once on the RK4 stage grid (t, t + dt/2, t + dt) before the loop,
so the loop itself is a few dozen vector operations per stage.

Memory: states and running summaries are O(N); histories are kept, decimated
to ``record_dt_s``, only for the first ``record_flights`` flights.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from lvhinf.control.controllers import Controller
from lvhinf.errors import InputError
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO, RateGyro, Servo
from lvhinf.vehicle.pitch_program import DEFAULT_PROGRAM, PitchProgram
from lvhinf.vehicle.table import PITCH, CoefficientTable

__all__ = ["SimulationConfig", "SimulationResult", "FlightSummary", "simulate", "HISTORY_NAMES"]

COEFFS = tuple(PITCH)  # Zv, Zq, Ztheta, Zdelta, Mv, Mq, Mdelta
HISTORY_NAMES = (
    "theta", "theta_c", "q", "q_c", "q_measured", "e", "int_e", "vz", "alpha",
    "delta_c", "delta", "delta_dot", "w1", "w2",
)


@dataclass(frozen=True)
class SimulationConfig:
    """Time grid and loop options."""

    t_start_s: float = 0.0
    t_end_s: float = 150.0
    dt_s: float = 0.002
    record_dt_s: float = 0.05
    gyro: bool = True  # False: the controller sees the true pitch rate
    servo: Servo = PAPER_SERVO
    rate_gyro: RateGyro = PAPER_GYRO
    record_flights: int | None = None  # None: all flights if N <= 16, else none

    def __post_init__(self) -> None:
        if not (self.dt_s > 0 and math.isfinite(self.dt_s)):
            raise InputError(f"dt_s must be a positive number; got {self.dt_s!r}")
        if not self.t_end_s > self.t_start_s:
            raise InputError(f"t_end_s ({self.t_end_s}) must be after t_start_s ({self.t_start_s})")
        if self.gyro and self.rate_gyro.natural_frequency_rad_s * self.dt_s > 1.5:
            raise InputError(
                f"dt_s = {self.dt_s} s is too long for the gyro (ωn dt = "
                f"{self.rate_gyro.natural_frequency_rad_s * self.dt_s:.2f} > 1.5): RK4 would be "
                "inaccurate or unstable; use dt_s <= 0.004 or gyro=False"
            )
        if self.record_dt_s < self.dt_s:
            raise InputError("record_dt_s must be at least dt_s")


@dataclass(frozen=True)
class FlightSummary:
    """Per-flight figures (arrays of length N; angles in degrees at this edge)."""

    rms_rate_error_deg_s: np.ndarray
    peak_rate_error_deg_s: np.ndarray
    peak_pitch_error_deg: np.ndarray
    peak_delta_deg: np.ndarray
    peak_delta_rate_deg_s: np.ndarray
    time_at_rate_limit_s: np.ndarray
    diverged_at_s: np.ndarray  # NaN: the flight stayed bounded

    def flight(self, i: int = 0) -> dict:
        """Flight i's figures; ``diverged_at_s`` is None when it stayed bounded."""
        out = {k: float(v[i]) for k, v in asdict(self).items()}
        if math.isnan(out["diverged_at_s"]):
            out["diverged_at_s"] = None
        return out


@dataclass(frozen=True)
class SimulationResult:
    """Histories (decimated, recorded flights) and the summary of every flight."""

    t: np.ndarray
    histories: dict = field(default_factory=dict)  # name -> (len(t), n_recorded)
    summary: FlightSummary | None = None
    n_flights: int = 1
    config: SimulationConfig | None = None

    def write_csv(self, path, flight: int = 0) -> Path:
        """One recorded flight's histories as CSV (SI units, rad)."""
        if not self.histories:
            raise InputError("no histories were recorded (record_flights = 0)")
        path = Path(path)
        names = list(self.histories)
        units = {"theta": "rad", "theta_c": "rad", "q": "rad/s", "q_c": "rad/s", "q_measured": "rad/s",
                 "e": "rad/s", "int_e": "rad", "vz": "m/s", "alpha": "rad", "delta_c": "rad", "delta": "rad",
                 "delta_dot": "rad/s", "w1": "m/s^2", "w2": "rad/s^2"}
        with path.open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["time [s]"] + [f"{n} [{units[n]}]" for n in names])
            for k, t in enumerate(self.t):
                writer.writerow([f"{t:.6f}"] + [repr(float(self.histories[n][k, flight])) for n in names])
        return path

    def write_npz(self, path) -> Path:
        path = Path(path)
        np.savez_compressed(path, t=self.t, **self.histories, **{f"summary_{k}": v for k, v in asdict(self.summary).items()})
        return path

    def summary_json(self, flight: int | None = 0) -> dict:
        if flight is None:
            return {k: v.tolist() for k, v in asdict(self.summary).items()}
        return self.summary.flight(flight)

    def write_json(self, path, flight: int | None = 0) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.summary_json(flight), indent=1))
        return path


def _flight_count(*candidates: int | None) -> int:
    sizes = {c for c in candidates if c is not None and c != 1}
    if len(sizes) > 1:
        raise InputError(f"the batch sizes disagree: {sorted(sizes)} (dispersion, gains, disturbance, n_flights)")
    return sizes.pop() if sizes else 1


#: A state beyond this (rad, rad/s, m/s) means the loop diverged.
DIVERGENCE_LIMIT = 1e6

#: Largest per-flight disturbance array accepted (bytes); beyond it use one
#: common profile with ``disturbance_scale`` per flight.
MAX_DISTURBANCE_BYTES = 2 * 1024**3


def simulate(
    table: CoefficientTable,
    controller: Controller,
    *,
    program: PitchProgram = DEFAULT_PROGRAM,
    disturbance: Callable[[np.ndarray], np.ndarray] | None = None,
    disturbance_scale: np.ndarray | None = None,
    dispersion: np.ndarray | None = None,
    n_flights: int | None = None,
    config: SimulationConfig = SimulationConfig(),
    progress: bool = False,
    chunk_size: int = 1024,
) -> SimulationResult:
    """Fly the closed loop; N flights at once when any input is batched.

    Parameters
    ----------
    table : CoefficientTable
        The vehicle (its grid must cover the simulated interval).
    controller : Controller
        Gains for the law δc = -K(t) x̂m (one schedule, or one gain per flight).
    disturbance : callable, optional
        ``w(t)`` for an array of times (T,) -> (T, 2) (all flights) or
        (T, N, 2) (per flight): w1 on the vz row, w2 on the error row of Eq. 11.
    disturbance_scale : (N, 2) array_like, optional
        Per-flight factors on w1 and w2 (a dispersed common profile).
    dispersion : (N, 7) array_like, optional
        Per-flight factors on Zv, Zq, Ztheta, Zdelta, Mv, Mq, Mdelta.
    n_flights : int, optional
        Batch size when nothing else sets it.
    progress : bool
        A progress bar (tqdm, on stderr) over chunks of ``chunk_size`` flights.
    chunk_size : int
        Flights per compiled call; bounds the working memory of per-flight inputs.

    Returns
    -------
    SimulationResult
        Summaries of all N flights; histories of the recorded ones.
    """
    from lvhinf.sim import _kernel

    cfg = config
    n_steps = int(round((cfg.t_end_s - cfg.t_start_s) / cfg.dt_s))
    dt = (cfg.t_end_s - cfg.t_start_s) / n_steps
    tg = cfg.t_start_s + 0.5 * dt * np.arange(2 * n_steps + 1)
    tg[-1] = cfg.t_end_s  # no round-off past the table's last time
    coeff = np.ascontiguousarray(np.stack([table.values(name, tg) for name in COEFFS]))  # (7, T)

    def batch(value, name, cols):
        if value is None:
            return None
        value = np.asarray(value, float)
        if value.ndim != 2 or value.shape[1] != cols or not np.all(np.isfinite(value)):
            raise InputError(f"{name} must be a finite (N, {cols}) array; got shape {value.shape}")
        return value

    dispersion = batch(dispersion, "dispersion", 7)
    disturbance_scale = batch(disturbance_scale, "disturbance_scale", 2)
    if disturbance is None:
        dist = np.zeros((tg.size, 1, 2))
    else:
        dist = np.asarray(disturbance(tg), float)
        if dist.shape == (tg.size, 2):
            dist = dist[:, None, :]
        elif not (dist.ndim == 3 and dist.shape[0] == tg.size and dist.shape[2] == 2):
            raise InputError(
                f"the disturbance must return (T, 2) or (T, N, 2) for T = {tg.size} times; got {dist.shape}"
            )
        if not np.all(np.isfinite(dist)):
            raise InputError("the disturbance returned non-finite values")
        if dist.nbytes > MAX_DISTURBANCE_BYTES:
            raise InputError(
                f"a per-flight disturbance of {dist.nbytes / 1e9:.1f} GB is too large; "
                "give one common profile and disturbance_scale per flight"
            )
    gains = np.ascontiguousarray(controller.gains(tg), dtype=float)
    N = _flight_count(
        None if dispersion is None else dispersion.shape[0],
        gains.shape[0] if controller.per_flight else None,
        dist.shape[1] if dist.shape[1] > 1 else None,
        None if disturbance_scale is None else disturbance_scale.shape[0],
        n_flights,
    )
    factors = np.ones((7, N)) if dispersion is None else np.ascontiguousarray(np.broadcast_to(dispersion, (N, 7)).T)
    scale = np.ones((N, 2)) if disturbance_scale is None else np.ascontiguousarray(np.broadcast_to(disturbance_scale, (N, 2)))
    q = np.ascontiguousarray(np.stack([program.rate(tg), program.rate_derivative(tg), program.angle_change(tg)]))
    theta_c = program.attitude(tg)
    record = (N if N <= 16 else 0) if cfg.record_flights is None else min(cfg.record_flights, N)
    every = max(1, int(round(cfg.record_dt_s / dt)))
    n_rec = n_steps // every + 1
    hist = np.zeros((max(record, 1), n_rec, len(HISTORY_NAMES)))
    summary = np.zeros((N, 7))
    summary[:, 6] = np.nan
    servo, gyro = cfg.servo, cfg.rate_gyro
    # One compiled signature: every array a writable C-contiguous float64 copy
    # (read-only or strided views would each trigger a new compilation).
    def plain(a):
        return np.array(a, dtype=np.float64, order="C", copy=True)

    coeff, factors, q, theta_c, gains, dist, scale = map(plain, (coeff, factors, q, theta_c, gains, dist, scale))
    per_flight_gain = bool(controller.per_flight)
    per_flight_dist = bool(dist.shape[1] > 1)
    chunks = [(a, min(a + chunk_size, N)) for a in range(0, N, chunk_size)]
    bar = None
    if progress and len(chunks) > 1:
        from tqdm import tqdm

        bar = tqdm(total=N, unit="flight", desc="simulating", leave=False)
    for a, b in chunks:
        n_rec_here = max(0, min(record - a, b - a))
        _kernel.run(
            coeff, plain(factors[:, a:b]), q, theta_c,
            plain(gains[a:b]) if per_flight_gain else gains, per_flight_gain,
            plain(dist[:, a:b]) if per_flight_dist else dist, per_flight_dist, plain(scale[a:b]),
            int(n_steps), float(dt), float(tg[0]), bool(cfg.gyro), gyro.natural_frequency_rad_s**2,
            2.0 * gyro.damping * gyro.natural_frequency_rad_s, servo.time_constant_s,
            float(servo.rate_limit), float(servo.position_limit), int(every), int(n_rec_here),
            hist[a:a + max(n_rec_here, 1)] if n_rec_here else hist[:1], summary[a:b],
            float(DIVERGENCE_LIMIT),
        )
        if bar is not None:
            bar.update(b - a)
    if bar is not None:
        bar.close()
    span = n_steps * dt
    deg = 180.0 / math.pi
    result_summary = FlightSummary(
        rms_rate_error_deg_s=np.sqrt(summary[:, 0] / span) * deg,
        peak_rate_error_deg_s=summary[:, 1] * deg,
        peak_pitch_error_deg=summary[:, 2] * deg,
        peak_delta_deg=summary[:, 3] * deg,
        peak_delta_rate_deg_s=summary[:, 4] * deg,
        time_at_rate_limit_s=summary[:, 5],
        diverged_at_s=summary[:, 6],
    )
    t_rec = tg[0] + dt * every * np.arange(n_rec)
    for n in range(record):  # nothing was integrated after a divergence
        if not math.isnan(summary[n, 6]):
            hist[n, t_rec > summary[n, 6]] = np.nan
    histories = {name: np.ascontiguousarray(hist[:record, :, j].T) for j, name in enumerate(HISTORY_NAMES)} if record else {}
    return SimulationResult(t=t_rec, histories=histories, summary=result_summary, n_flights=N, config=cfg)
