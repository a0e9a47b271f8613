"""One description of the pitch loop around a controller: the vehicle table
(body form, paper Eq. 11, or Greensite's drift form), the servo, the rate gyro,
the pitch program and the disturbance.

From it come both the frozen LTI plant at a flight time (design, margins:
:meth:`PitchLoop.plant_at`, and :func:`lvhinf.control.loop.actuator_loop`
around a controller) and the time-varying inputs of the compiled flight kernel
on its stage grid (:meth:`PitchLoop.stage_inputs`). The equations live in
:mod:`lvhinf.vehicle.equations` and :mod:`lvhinf.vehicle.actuators`; nothing
here writes them again.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lvhinf.errors import InputError
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO, RateGyro, Servo
from lvhinf.vehicle.equations import BODY, DRIFT, PlantForm, linear_matrices
from lvhinf.vehicle.pitch_program import DEFAULT_PROGRAM, PitchProgram
from lvhinf.vehicle.table import CoefficientTable, DriftTable

__all__ = ["PitchLoop", "StageInputs", "as_loop", "MAX_DISTURBANCE_BYTES"]

#: Largest per-flight disturbance array accepted (bytes); beyond it give one
#: common profile with a per-flight scale.
MAX_DISTURBANCE_BYTES = 2 * 1024**3


@dataclass(frozen=True)
class StageInputs:
    """The loop's time-varying inputs on a time grid (the kernel's stage grid)."""

    coefficients: np.ndarray  # (n_coefficients, T), in form.coefficients order
    reference: np.ndarray  # (3, T): qc, q̇c, ∫qc (body form; zeros in the drift form)
    attitude_command: np.ndarray  # (T,) θc (body form; zeros in the drift form)
    speed: np.ndarray  # (T,) V (NaN where the table has none)
    dynamic_pressure: np.ndarray  # (T,) q̄ in Pa (NaN where the table has none)
    disturbance: np.ndarray  # (T, M, 2), M = 1 (all flights) or N (per flight); unused channels zero


@dataclass(frozen=True)
class PitchLoop:
    """Vehicle, servo, gyro (None: the controller sees the true rate), pitch
    program (body form) and disturbance ``w(t)`` (times (T,) -> (T, 2) or
    (T, N, 2) in the body form: w1 on the vz row, w2 on the error row; (T,) or
    (T, N) wind angle αw in rad in the drift form)."""

    vehicle: CoefficientTable | DriftTable
    servo: Servo = PAPER_SERVO
    gyro: RateGyro | None = PAPER_GYRO
    program: PitchProgram = DEFAULT_PROGRAM
    disturbance: Callable[[np.ndarray], np.ndarray] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.vehicle, (CoefficientTable, DriftTable)):
            raise InputError(f"the loop's vehicle must be a CoefficientTable or a DriftTable; got "
                             f"{type(self.vehicle).__name__}")
        if not isinstance(self.servo, Servo):
            raise InputError(f"servo must be a Servo; got {type(self.servo).__name__}")
        if self.gyro is not None and not isinstance(self.gyro, RateGyro):
            raise InputError(f"gyro must be a RateGyro or None; got {type(self.gyro).__name__}")
        if self.disturbance is not None and not callable(self.disturbance):
            raise InputError("disturbance must be a callable of an array of times, or None")

    @property
    def form(self) -> PlantForm:
        return DRIFT if isinstance(self.vehicle, DriftTable) else BODY

    @property
    def span(self) -> tuple[float, float]:
        return self.vehicle.span

    def coefficients_at(self, t: float) -> tuple[float, ...]:
        c = self.vehicle.at(t)
        return tuple(float(c[name]) for name in self.form.coefficients)

    def plant_at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, Bw) of the frozen plant at flight time ``t``."""
        c = self.coefficients_at(t)
        if self.form is DRIFT and not c[0] > 1.0:
            raise InputError(f"drift model: V = {c[0]:g} m/s at t = {t:g} s; the model divides by V "
                             "(the Greensite file has V = 0 at t = 0 s: start at t >= 1 s)")
        return linear_matrices(self.form, c)

    def stage_inputs(self, t: np.ndarray, disturbance_t: np.ndarray | None = None) -> StageInputs:
        """Every time-varying input on the grid ``t`` (checked finite); the
        disturbance on ``disturbance_t`` if given (a coarser grid)."""
        t = np.asarray(t, float)
        table = self.vehicle
        has_speed = "V" in table.columns and "V" not in self.form.coefficients
        has_qbar = "qbar" in table.columns
        names = self.form.coefficients + (("V",) if has_speed else ()) + (("qbar",) if has_qbar else ())
        values = table.values_many(names, t)
        coeff = values[:len(self.form.coefficients)]
        if self.form is BODY:
            qc, qc_dot, change, theta_c = self.program.profile(t)
            reference = np.stack([qc, qc_dot, change])
        else:
            slow = coeff[0] <= 1.0
            if np.any(slow):
                raise InputError(f"drift model: V <= 1 m/s at t = {t[slow][0]:g} s; the model divides by V "
                                 "(start the flight later, e.g. t_start_s = 1 for the Greensite file)")
            reference = np.zeros((3, t.size))
            theta_c = np.zeros(t.size)
        qbar = values[-1] if has_qbar else np.full(t.size, math.nan)
        if has_speed:
            speed = values[len(self.form.coefficients)]
        else:  # the drift form's α is not vz / V (it has no vz): not reported
            speed = np.full(t.size, math.nan)
        return StageInputs(coeff, reference, theta_c, speed, qbar,
                           self._disturbance(t if disturbance_t is None else np.asarray(disturbance_t, float)))

    def _disturbance(self, t: np.ndarray) -> np.ndarray:
        if self.disturbance is None:
            return np.zeros((t.size, 1, 2))
        try:
            w = np.asarray(self.disturbance(t), float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"the disturbance could not be evaluated on the flight's time grid: {exc}") from None
        if self.form is DRIFT:  # a scalar wind angle: (T,) or (T, N)
            if w.shape == (t.size,):
                w = w[:, None]
            if not (w.ndim == 2 and w.shape[0] == t.size):
                raise InputError(f"the drift form's disturbance (wind angle) must return (T,) or (T, N) for "
                                 f"T = {t.size} times; got {w.shape}")
            w = np.stack([w, np.zeros_like(w)], axis=-1)
        elif w.shape == (t.size, 2):
            w = w[:, None, :]
        elif not (w.ndim == 3 and w.shape[0] == t.size and w.shape[2] == 2):
            raise InputError(f"the disturbance must return (T, 2) or (T, N, 2) for T = {t.size} times; "
                             f"got {w.shape}")
        if not np.all(np.isfinite(w)):
            raise InputError("the disturbance returned non-finite values")
        if w.nbytes > MAX_DISTURBANCE_BYTES:
            raise InputError(f"a per-flight disturbance of {w.nbytes / 1e9:.1f} GB is too large; "
                             "give one common profile and disturbance_scale per flight")
        return w


def as_loop(vehicle, *, servo: Servo | None = PAPER_SERVO, gyro: RateGyro | None = PAPER_GYRO,
            program: PitchProgram = DEFAULT_PROGRAM, disturbance=None) -> PitchLoop:
    """A :class:`PitchLoop` from a loop (returned as is) or a vehicle table."""
    if isinstance(vehicle, PitchLoop):
        return vehicle
    return PitchLoop(vehicle, servo=PAPER_SERVO if servo is None else servo, gyro=gyro, program=program,
                     disturbance=disturbance)
