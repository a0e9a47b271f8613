"""Six-degree-of-freedom flight of the reference vehicle with the pitch, yaw
and roll autopilots in the loop: the 6-DOF kernel form
(:mod:`lvhinf.sim.forms.six_dof`; the rigid body is
:func:`lvhinf.vehicle.rigid_body.rigid_body_rhs`) flown by the one kernel,
one flight or a batch.

Autopilots: three loops, each with its own servo (the paper's, rate-limited)
and rate gyro: pitch tracks qc(t) on (∫e_m, e_m = qc - q_m, vz = w), yaw holds
a zero heading rate on (∫e_m, e_m = 0 - (-r_m), vz = v), roll a zero roll rate
on (∫e_m, e_m = -p_m). Wind: a horizontal wind of speed s W_profile(h) + gust(t)
blowing towards the azimuth χ from downrange (90°: towards +Y, a crosswind),
and the paper's w1, w2 on the pitch rows.

``simulate(SixDofVehicle(...), (pitch, yaw, roll), wind=CrossWind(...))``
flies it like any plant (batches: per-flight winds :class:`CrossWinds`,
misalignments as arrays, per-flight gains, dispersions of the nonlinear
rows); :func:`simulate_6dof` is the one-flight shorthand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lvhinf._validate import named_errors
from lvhinf.errors import InputError
from lvhinf.sim.forms.six_dof import HISTORIES
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO
from lvhinf.vehicle.disturbances import Gust, WindProfile
from lvhinf.vehicle.nonlinear import NonlinearVehicle
from lvhinf.vehicle.rigid_body import initial_quaternion, rigid_body_rhs, rotation

__all__ = ["CrossWind", "CrossWinds", "SixDofVehicle", "SixDofResult", "simulate_6dof", "six_dof_winds",
           "SIX_DOF_HISTORY", "SIX_DOF_UNITS", "initial_quaternion", "rigid_body_rhs", "rotation"]

#: Recorded histories of a 6-DOF flight (SI, rad) and their units (the CSV's header says them).
SIX_DOF_HISTORY = tuple(HISTORIES)
SIX_DOF_UNITS = dict(HISTORIES)


@dataclass(frozen=True)
class CrossWind:
    """A horizontal wind towards ``azimuth_deg`` from downrange (0: along
    downrange, as :class:`~lvhinf.vehicle.nonlinear.PlaneWind` ψ = 0; 90:
    towards +Y, a crosswind), speed ``scale W_profile(h) + gust(t)``."""

    profile: WindProfile | None = WindProfile()
    gust: Gust | None = Gust()
    azimuth_deg: float = 90.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        for name, top in (("azimuth_deg", 360.0), ("scale", 1e3)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or abs(v) > top:
                raise InputError(f"CrossWind: {name} must be a finite number within ±{top:g}; got {v!r:.40}")


@dataclass(frozen=True)
class CrossWinds:
    """The winds of N 6-DOF flights: one profile shape, per-flight ``scale``
    and ``azimuth_deg`` ((N,) arrays), and the gust along each wind: an array
    (T, 1 or N) on the flight's disturbance grid, or a callable of those
    times that returns one, or None."""

    profile: WindProfile | None
    scale: np.ndarray
    azimuth_deg: np.ndarray
    gust: object = None
    altitude_shift_m: object = 0.0  # the profile's shift in altitude, one or (N,)

    def __post_init__(self) -> None:
        n = np.shape(self.scale)
        shift = np.asarray(self.altitude_shift_m, float)
        shift = np.full(n, float(shift)) if shift.ndim == 0 else shift
        object.__setattr__(self, "altitude_shift_m", shift)
        for name in ("scale", "azimuth_deg", "altitude_shift_m"):
            v = np.asarray(getattr(self, name), float)
            if v.ndim != 1 or v.shape != n or not np.all(np.isfinite(v)):
                raise InputError(f"CrossWinds: {name} must be a finite (N,) array like scale; got shape {v.shape}")
            object.__setattr__(self, name, v)

    @property
    def n_flights(self) -> int | None:
        return None if self.scale.size == 1 else int(self.scale.size)


@dataclass(frozen=True)
class _Winds:
    n_flights: int | None
    params: np.ndarray  # (4, N or 1)
    time_part: np.ndarray  # (T, M, 2)

    def parameters(self) -> np.ndarray:
        return self.params


def six_dof_winds(wind, t) -> _Winds:
    """The kernel's wind inputs of a CrossWind (one wind), CrossWinds (per
    flight) or None (calm) on the disturbance grid ``t``."""
    t = np.asarray(t, float)
    if wind is None:
        return _Winds(None, np.array([[0.0], [1.0], [1.0], [0.0], [0.0]]), np.zeros((t.size, 1, 2)))
    if isinstance(wind, CrossWind):
        wind = CrossWinds(wind.profile, np.array([wind.scale]), np.array([wind.azimuth_deg]), wind.gust)
    if not isinstance(wind, CrossWinds):
        raise InputError(f"the 6-DOF vehicle's wind must be a CrossWind, CrossWinds or None; got "
                         f"{type(wind).__name__}")
    chi = np.radians(wind.azimuth_deg)
    if wind.profile is None:
        peak = np.zeros_like(chi), np.ones_like(chi)
    else:
        peak = wind.scale * float(wind.profile.peak_speed_m_s), np.full_like(chi, float(wind.profile.peak_altitude_m))
    params = np.ascontiguousarray(np.stack([peak[0], peak[1], np.cos(chi), np.sin(chi), wind.altitude_shift_m]))
    gust = wind.gust
    if gust is None:
        part = np.zeros((t.size, 1))
    else:
        try:
            part = np.asarray(gust(t), float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"the 6-DOF gust could not be evaluated on the flight's grid: {exc}") from None
        if part.shape == (t.size,):
            part = part[:, None]
    if part.ndim != 2 or part.shape[0] != t.size or part.shape[1] not in (1, wind.scale.size) \
            or not np.all(np.isfinite(part)):
        raise InputError(f"the 6-DOF gust must be finite (T,) or (T, N) for T = {t.size} times; got {part.shape}")
    time_part = np.zeros(part.shape + (2,))
    time_part[..., 0] = part
    return _Winds(wind.n_flights, params, time_part)


@dataclass(frozen=True)
class SixDofVehicle:
    """The reference vehicle's physics in six degrees of freedom (its
    nonlinear pitch-plane vehicle's table, rows and program), with the yaw
    and the roll (differential) nozzle misalignments (rad; one value or one
    per flight). The pitch misalignment is every plant's: simulate's
    ``actuators={"misalignment_rad": ...}``."""

    vehicle: NonlinearVehicle = field(default_factory=NonlinearVehicle)
    yaw_misalignment_rad: object = 0.0
    roll_misalignment_rad: object = 0.0
    #: Factors on the roll inertia (its radius of gyration squared) and the
    #: roll damping C_lp: one, or one per flight.
    roll_inertia_factor: object = 1.0
    roll_damping_factor: object = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.vehicle, NonlinearVehicle):
            raise InputError(f"SixDofVehicle needs a NonlinearVehicle; got {type(self.vehicle).__name__}")
        for name in ("roll_inertia_factor", "roll_damping_factor"):
            v = np.atleast_1d(np.asarray(getattr(self, name), float))
            if v.ndim != 1 or not np.all(np.isfinite(v)) or np.any(v <= 0.0):
                raise InputError(f"SixDofVehicle: {name} must be positive factors (one, or one per flight); got "
                                 f"{getattr(self, name)!r:.60}")
        for name in ("yaw_misalignment_rad", "roll_misalignment_rad"):
            v = np.atleast_1d(np.asarray(getattr(self, name), float))
            if v.ndim != 1 or not np.all(np.isfinite(v)) or np.any(np.abs(v) > 0.1):
                raise InputError(f"SixDofVehicle: {name} must be finite angles within ±0.1 rad (one, or one per "
                                 f"flight); got {getattr(self, name)!r:.60}")

    @property
    def table(self):
        return self.vehicle.table

    @property
    def span(self) -> tuple[float, float]:
        return self.vehicle.span


@dataclass(frozen=True, repr=False)
class SixDofResult:
    """Histories of one 6-DOF flight (SI, rad) and its summary: the kernel's
    figures of every plant (``rms_rate_error_deg_s``, ``peak_delta_deg`` of the
    pitch channel, ...) and the 6-DOF ones, on the integration step."""

    t: np.ndarray
    histories: dict
    diverged_at_s: float | None
    flight_summary: object = None  # the kernel's FlightSummary (one flight)

    def summary(self) -> dict:
        return self.flight_summary.flight(0)

    @property
    def loss_of_control_s(self) -> float | None:
        """First time the pitch error or the yaw angle passes 10°, or None."""
        return self.summary()["loss_of_control_s"]

    def __repr__(self) -> str:
        s = self.summary()

        def g(v):
            return "-" if v is None else f"{v:.3g}"

        return (f"SixDofResult({self.t[0]:g}-{self.t[-1]:g} s: peak pitch error {g(s['peak_pitch_error_deg'])} deg, "
                f"yaw {g(s['peak_yaw_deg'])} deg, roll {g(s['peak_roll_deg'])} deg)")


@named_errors
def simulate_6dof(vehicle: NonlinearVehicle, pitch, yaw, roll, *, wind: CrossWind | None = None,
                  disturbance=None, t_end_s: float = 150.0, dt_s: float = 0.002, record_dt_s: float = 0.05,
                  servo=PAPER_SERVO, gyro=PAPER_GYRO, ideal_gyro: bool = False,
                  misalignment_rad=(0.0, 0.0, 0.0)) -> SixDofResult:
    """Fly the three autopilots on the 6-DOF vehicle from lift-off (one flight).

    ``pitch``, ``yaw``: controllers on (int_e_m, e_m, vz) (any the pitch loop
    takes); ``roll``: on (int_ep_m, ep_m). ``disturbance``: the paper's w(t)
    on the pitch rows (T,) -> (T, 2). ``misalignment_rad``: (pitch, yaw, roll)
    biases the nozzles add to the deflections (the roll one, a differential
    misalignment of the two nozzles, is the roll torque a symmetric vehicle
    otherwise lacks). Angles recorded: the pitch-yaw-roll sequence from the
    launch frame (θ in the plane, ψ out of it, φ about the body axis)."""
    from lvhinf.sim.closed_loop import SimulationConfig, simulate

    if not isinstance(vehicle, NonlinearVehicle):
        raise InputError(f"simulate_6dof needs a NonlinearVehicle; got {type(vehicle).__name__}")
    if not isinstance(ideal_gyro, bool):
        raise InputError(f"simulate_6dof: ideal_gyro must be True or False; got {ideal_gyro!r:.40}")
    if wind is not None and not isinstance(wind, CrossWind):
        raise InputError(f"wind must be a CrossWind or None; got {type(wind).__name__}")
    for name, value, lo, hi in (("t_end_s", t_end_s, 0.01, 150.0), ("dt_s", dt_s, 1e-4, 0.01),
                                ("record_dt_s", record_dt_s, 1e-4, 10.0)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
            raise InputError(f"simulate_6dof: {name} must lie in [{lo:g}, {hi:g}]; got {value!r:.40}")
    bias = np.asarray(misalignment_rad, dtype=float)
    if bias.shape != (3,) or not np.all(np.isfinite(bias)) or np.any(np.abs(bias) > 0.1):
        raise InputError(f"misalignment_rad must be three finite angles within ±0.1 rad; got {misalignment_rad!r:.60}")
    config = SimulationConfig(t_end_s=t_end_s, dt_s=dt_s, record_dt_s=min(record_dt_s, t_end_s), gyro=not ideal_gyro,
                              servo=servo, rate_gyro=gyro)
    result = simulate(SixDofVehicle(vehicle, float(bias[1]), float(bias[2])), (pitch, yaw, roll), wind=wind,
                      disturbance=disturbance, config=config, actuators={"misalignment_rad": np.array([bias[0]])})
    histories = {name: values[:, 0].copy() for name, values in result.histories.items()}
    diverged = result.summary.flight(0)["diverged_at_s"]
    return SixDofResult(result.t, histories, diverged, result.summary)
