"""Plant assembly: the tracking-error model of paper Eq. 11 from a coefficient
table, frozen at one time (LTI) or along the flight (LTV, for simulation)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lvhinf.vehicle.body import TrackingErrorPlant, tracking_error_plant
from lvhinf.vehicle.pitch_program import DEFAULT_PROGRAM, PitchProgram
from lvhinf.vehicle.table import CoefficientTable

__all__ = ["plant_at", "TimeVaryingPlant"]


def plant_at(table: CoefficientTable, t: float) -> TrackingErrorPlant:
    """Eq. 11's (A, B, Bw) with the coefficients of ``table`` frozen at ``t``."""
    return tracking_error_plant(table.at(t))


@dataclass(frozen=True)
class TimeVaryingPlant:
    """x̂' = A(t) x̂ + B(t) u + Bw w + r(t), x̂ = [∫e, e, vz] (paper Eq. 11).

    ``r(t) = [0, q̇c - Mq qc, Zq qc + Zθ ∫qc]``; all methods take arrays of
    times and return stacked matrices, so a simulator can evaluate a whole
    grid at once.
    """

    table: CoefficientTable
    program: PitchProgram = DEFAULT_PROGRAM

    def coefficients(self, t) -> dict[str, np.ndarray]:
        return {name: self.table.values(name, t) for name in self.table.REQUIRED}

    def A(self, t) -> np.ndarray:
        c = self.coefficients(t)
        t = np.asarray(t, float)
        out = np.zeros(t.shape + (3, 3))
        out[..., 0, 1] = 1.0
        out[..., 1, 1] = c["Mq"]
        out[..., 1, 2] = -c["Mv"]
        out[..., 2, 0] = -c["Ztheta"]
        out[..., 2, 1] = -c["Zq"]
        out[..., 2, 2] = c["Zv"]
        return out

    def B(self, t) -> np.ndarray:
        c = self.coefficients(t)
        t = np.asarray(t, float)
        out = np.zeros(t.shape + (3, 1))
        out[..., 1, 0] = -c["Mdelta"]
        out[..., 2, 0] = c["Zdelta"]
        return out

    @property
    def Bw(self) -> np.ndarray:
        return np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])

    def r(self, t) -> np.ndarray:
        c = self.coefficients(t)
        qc = self.program.rate(t)
        out = np.zeros(np.shape(t) + (3,))
        out[..., 1] = self.program.rate_derivative(t) - c["Mq"] * qc
        out[..., 2] = c["Zq"] * qc + c["Ztheta"] * self.program.angle_change(t)
        return out
