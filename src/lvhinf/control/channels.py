"""The three attitude channels of paper Eq. 6: pitch, yaw and roll, each with
its tracking model, its certified H∞ design and its margins.

Pitch: Eq. 11 on the pitch columns (:mod:`lvhinf.control.design`).

Yaw: Eq. 6 rows 3-4,

    v̇y = Zv vy + Zr r + Zθ θ + Zδr δr,    ṙ = Mvy vy + Mr r + Mδr δr,

the same tracking-error model as pitch (Eq. 11) on the yaw columns (which
default to the pitch ones: an axisymmetric vehicle; Zv and Zθ are shared, as
the paper writes them) with a zero heading-rate command. Its rate is the yaw
rate in the mirrored sense r' = -r (body z points down in pitch, so a body
yaw rate turns the velocity the other way): with it the yaw rows are the
pitch rows symbol for symbol, and every pitch design, margin and flight
applies unchanged.

Roll: Eq. 6 row 5, ṗ = Mp p + Mδa δa, tracked to a zero roll-rate command
with the error e_p = p_c - p and its integral (state x = [∫e_p, e_p]):

    A = [[0, 1], [0, Mp]],  B = [0, -Mδa]ᵀ,  Bw = [0, 1]ᵀ  (a roll torque disturbance on ė_p)

designed as pitch is, u = -K x by the certified H∞ state feedback
(:func:`lvhinf.core.hinf.hinf_state_feedback`, γ checked by the closed-loop
level-set norm), with ``z = [w_i ∫e_p, w_e e_p, w_u u]``. Its loop broken at
the roll servo's command (servo lag and rate gyro, as in pitch) is
:func:`roll_actuator_loop`; the margins of every channel are in
:mod:`lvhinf.analysis.channel_margins`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lvhinf._validate import named_errors
from lvhinf.control.controllers import Controller, static_gain
from lvhinf.control.design import DEFAULT_WEIGHTS, Certificate, CertifiedStateFeedback, design_pitch_autopilot
from lvhinf.core.hinf import StateFeedbackResult, hinf_state_feedback
from lvhinf.errors import InputError
from lvhinf.vehicle.actuators import RateGyro, Servo
from lvhinf.vehicle.table import PITCH, ROLL, YAW_DEFAULTS, CoefficientTable

__all__ = ["CHANNELS", "yaw_table", "roll_coefficients", "RollWeights", "DEFAULT_ROLL_WEIGHTS", "RollDesign",
           "design_roll_autopilot", "design_channel", "roll_actuator_loop", "roll_plant", "ROLL_MEASUREMENTS",
           "RollSchedule", "scheduled_roll_design"]

CHANNELS = ("pitch", "yaw", "roll")
#: What the roll controller sees: the integral of the measured roll-rate error
#: and the error (names of their own: a roll gain is refused by the pitch and
#: yaw loops, a pitch law by the roll loop).
ROLL_MEASUREMENTS = ("int_ep_m", "ep_m")
#: Yaw column -> the pitch column it plays in Eq. 11.
_YAW_AS_PITCH = {yaw: pitch for yaw, pitch in YAW_DEFAULTS.items()}


def _table(vehicle, what: str) -> CoefficientTable:
    if not isinstance(vehicle, CoefficientTable):
        raise InputError(f"the {what} channel needs a coefficient table (read_table, reference_vehicle); got "
                         f"{type(vehicle).__name__}")
    return vehicle


@named_errors
def yaw_table(vehicle: CoefficientTable) -> CoefficientTable:
    """The yaw channel as a table in the pitch names (Eq. 11 then applies):
    Zr, Zδr, Mvy, Mr, Mδr where the table has them, else the pitch columns;
    Zv and Zθ shared."""
    table = _table(vehicle, "yaw")
    t = table.time
    columns, units = {}, {}
    for name, unit in PITCH.items():
        yaw = next((y for y, p in _YAW_AS_PITCH.items() if p == name), None)
        source = yaw if yaw is not None and yaw in table.columns else name
        columns[name] = table.columns[source]
        units[name] = unit
    for extra in ("V", "qbar"):
        if extra in table.columns:
            columns[extra] = table.columns[extra]
            units[extra] = table.units[extra]
    own = [y for y in _YAW_AS_PITCH if y in table.columns]
    how = f"its yaw columns {', '.join(own)}" if own else "the pitch columns (axisymmetric vehicle)"
    return CoefficientTable(t, columns, units, table.interpolation, source=f"yaw channel of {table.source}: {how}")


@named_errors
def roll_coefficients(vehicle, time_s) -> tuple[float, float]:
    """(Mp, Mδa) of a table at ``time_s`` or of a mapping."""
    if isinstance(vehicle, CoefficientTable):
        missing = [c for c in ROLL if c not in vehicle.columns]
        if missing:
            where = vehicle.path or vehicle.source or "the vehicle table"
            raise InputError(f"{where}: the roll channel needs the column(s) {', '.join(missing)} "
                             "(ṗ = Mp p + Mdelta_a δa; no axisymmetric default exists)")
        c = vehicle.at(float(time_s))
    elif isinstance(vehicle, dict) or hasattr(vehicle, "keys"):
        c = vehicle
        missing = [k for k in ROLL if k not in c]
        if missing:
            raise InputError(f"roll coefficients: missing {', '.join(missing)}")
    else:
        raise InputError(f"expected a CoefficientTable or a mapping of Mp, Mdelta_a; got {type(vehicle).__name__}")
    mp, md = float(c["Mp"]), float(c["Mdelta_a"])
    if not (math.isfinite(mp) and math.isfinite(md)):
        raise InputError(f"roll coefficients must be finite; got Mp = {mp!r}, Mdelta_a = {md!r}")
    if md == 0.0:
        raise InputError(f"Mdelta_a = 0 at t = {time_s}: the roll channel has no control authority there")
    return mp, md


def roll_plant(mp: float, md: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, Bw) of the roll tracking model, x = [∫e_p, e_p]."""
    return np.array([[0.0, 1.0], [0.0, mp]]), np.array([[0.0], [-md]]), np.array([[0.0], [1.0]])


@dataclass(frozen=True)
class RollWeights:
    """z = [int_e ∫e_p, e e_p, u u] (each finite, > 0 for u)."""

    int_e: float = 1.0
    e: float = 1.0
    u: float = 20.0
    name: str = "roll default"
    source: str = ("lvhinf: the control weighted so that the roll loop crosses over inside the servo's "
                   "bandwidth (reference vehicle, servo and gyro in the loop: rigid PM above 40 deg, GM above "
                   "29 dB, delay margin above 70 ms over the flight)")

    def __post_init__(self) -> None:
        for label in ("int_e", "e", "u"):
            v = getattr(self, label)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0.0:
                raise InputError(f"roll weight {label} must be a finite number >= 0; got {v!r}")
        if self.u <= 0.0:
            raise InputError("roll weight u must be positive (the control weight)")

    @property
    def C(self) -> np.ndarray:
        return np.diag([float(self.int_e), float(self.e)])

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        C1 = np.vstack([self.C, np.zeros((1, 2))])
        D12 = np.array([[0.0], [0.0], [float(self.u)]])
        return C1, D12

    def as_dict(self) -> dict:
        return {"name": self.name, "source": self.source, "C": self.C.tolist(), "Q": (self.C.T @ self.C).tolist(),
                "u": float(self.u)}


DEFAULT_ROLL_WEIGHTS = RollWeights()


@dataclass(frozen=True)
class RollDesign(CertifiedStateFeedback):
    """A certified roll-autopilot design at one flight time (δa_c = -K [∫e_p_m, e_p_m])."""

    time_s: float
    A: np.ndarray
    B: np.ndarray
    Bw: np.ndarray
    weights: RollWeights
    result: StateFeedbackResult
    gamma_requested: float | None
    channel: str = "roll"

    @property
    def controller(self) -> Controller:
        return static_gain(self.result.K, measurements=ROLL_MEASUREMENTS, name=f"roll-hinf@{self.time_s:g}s",
                           description=f"roll H∞ state feedback designed at t = {self.time_s:g} s, gamma "
                           f"{self.gamma:.6g}")

    @property
    def certificate(self) -> Certificate:
        return Certificate.of_norm(self.gamma, "roll design model", self.result.closed_loop_norm, self.time_s)

    def summary(self) -> str:
        r = self.result
        return (f"roll H∞ design at t = {self.time_s:g} s: γ = {self.gamma:.6g}, K = "
                f"[{', '.join(f'{v:.6g}' for v in r.K[0])}], ‖T_zw‖∞ = {r.closed_loop_norm.value:.6g}")

    def __repr__(self) -> str:
        return f"RollDesign({self.summary()})"


@named_errors
def design_roll_autopilot(vehicle, *, time_s: float | None = None, gamma: float | None = None,
                          weights: RollWeights = DEFAULT_ROLL_WEIGHTS, rtol: float = 1e-4) -> RollDesign:
    """The roll channel's certified H∞ state feedback at ``time_s``."""
    if time_s is None or isinstance(time_s, bool) or not isinstance(time_s, (int, float)) \
            or not math.isfinite(time_s):
        raise InputError(f"design_roll_autopilot needs time_s, a finite flight time in s; got {time_s!r}")
    if not isinstance(weights, RollWeights):
        raise InputError(f"weights must be RollWeights; got {type(weights).__name__}")
    span = getattr(vehicle, "span", None)
    if span is not None and not span[0] <= time_s <= span[1]:
        raise InputError(f"time_s = {time_s:g} s is outside the vehicle table's span [{span[0]:g}, {span[1]:g}] s")
    mp, md = roll_coefficients(vehicle, time_s)
    A, B, Bw = roll_plant(mp, md)
    C1, D12 = weights.matrices()
    result = hinf_state_feedback(A, Bw, B, C1, D12, gamma=gamma, rtol=rtol)
    return RollDesign(float(time_s), A, B, Bw, weights, result, None if gamma is None else float(gamma))


@named_errors
def design_channel(vehicle, channel: str, *, time_s: float, gamma: float | None = None, weights=None):
    """The certified design of ``channel`` (pitch, yaw or roll) at ``time_s``."""
    if channel not in CHANNELS:
        raise InputError(f"channel {channel!r:.40}; expected one of {', '.join(CHANNELS)}")
    if channel == "roll":
        return design_roll_autopilot(vehicle, time_s=time_s, gamma=gamma,
                                     weights=DEFAULT_ROLL_WEIGHTS if weights is None else weights)
    if channel == "yaw":
        vehicle = yaw_table(vehicle)
    return design_pitch_autopilot(vehicle, time_s=time_s, gamma=gamma,
                                  weights=DEFAULT_WEIGHTS if weights is None else weights)


def roll_actuator_loop(mp: float, md: float, K: np.ndarray, servo: Servo | None, gyro: RateGyro | None):
    """The roll loop broken at the servo command (perturbation form, p_c = 0):
    states [p, δa (servo), p_m, ṗ_m (gyro), ∫e_m]; δa_c = -K [∫e_m, e_m],
    e_m = -p_m. L = -(transfer from the injected command to δa_c)."""
    from lvhinf.control.loop import ActuatorLoop

    names = ["p"]
    n = 1 + (servo is not None) + 2 * (gyro is not None) + 1
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((1, n))
    A[0, 0] = mp
    k = 1
    if servo is not None:
        i_d = k
        names.append("delta_a")
        A[0, i_d] = md
        A[i_d, i_d] = -1.0 / servo.time_constant_s
        B[i_d, 0] = 1.0 / servo.time_constant_s
        k += 1
    else:
        B[0, 0] = md
    if gyro is not None:
        i_m = k
        names += ["p_m", "p_m_dot"]
        A[i_m, i_m + 1] = 1.0
        A[i_m + 1, 0] = gyro.wn2
        A[i_m + 1, i_m] = -gyro.wn2
        A[i_m + 1, i_m + 1] = -gyro.two_zeta_wn
        measured = np.zeros(n)
        measured[i_m] = 1.0
        k += 2
    else:
        measured = np.zeros(n)
        measured[0] = 1.0
    i_i = k
    names.append("int_e_m")
    A[i_i] = -measured  # d∫e_m/dt = e_m = -p_m
    # δa_c = -K1 ∫e_m - K2 e_m = -K1 ∫e_m + K2 p_m; L = -δa_c per unit injected command.
    C[0] = K[0, 0] * np.eye(n)[i_i] - K[0, 1] * measured
    return ActuatorLoop(A, B, C, np.zeros((1, 1)), tuple(names))


@dataclass(frozen=True)
class RollSchedule:
    """Roll designs at several flight times and their gains scheduled
    linearly in time between them (each design certified)."""

    designs: tuple[RollDesign, ...]

    @property
    def times(self) -> np.ndarray:
        return np.array([d.time_s for d in self.designs])

    @property
    def controller(self) -> Controller:
        from lvhinf.control.controllers import scheduled_gain

        K = np.stack([d.K[0] for d in self.designs])
        worst = max(d.gamma for d in self.designs)
        return scheduled_gain(self.times, K, measurements=ROLL_MEASUREMENTS, name="roll-hinf-scheduled",
                              description=f"roll H∞ state feedback at {len(self.designs)} times "
                              f"{self.times[0]:g}-{self.times[-1]:g} s, scheduled linearly (largest γ {worst:.4g})")


@named_errors
def scheduled_roll_design(vehicle, times=None, *, weights: RollWeights = DEFAULT_ROLL_WEIGHTS) -> RollSchedule:
    """Certified roll designs at ``times`` (default: every 10 s of the table's
    span, and both table times of a jump of Mδa such as staging), scheduled
    in time."""
    table = _table(vehicle, "roll")
    if times is None:
        t0, t1 = table.span
        roll_coefficients(table, t0)  # the columns exist
        step = np.abs(np.diff(table.columns["Mdelta_a"]))
        k = np.flatnonzero(step > 10.0 * max(float(np.median(step)), 1e-300))
        times = np.unique(np.concatenate([np.arange(t0, t1 + 1e-9, 10.0), [t1], table.time[k], table.time[k + 1]]))
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size < 1 or not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
        raise InputError("scheduled_roll_design: times must be an increasing 1-D grid of finite flight times")
    return RollSchedule(tuple(design_roll_autopilot(table, time_s=float(t), weights=weights) for t in times))
