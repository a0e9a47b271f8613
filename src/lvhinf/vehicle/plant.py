"""Plant assembly: the tracking-error model of paper Eq. 11 from a coefficient
table, frozen at one time (LTI) or along the flight (LTV, for simulation)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lvhinf.vehicle.body import TrackingErrorPlant, tracking_error_plant
from lvhinf.vehicle.equations import BODY, body_matrices, linear_matrices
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
    grid at once. The matrices come from the one equation
    (:func:`lvhinf.vehicle.equations.body_matrices`).
    """

    table: CoefficientTable
    program: PitchProgram = DEFAULT_PROGRAM

    def _coefficients(self, t) -> np.ndarray:
        t = np.asarray(t, float)
        return self.table.values_many(BODY.coefficients, t.ravel()), t.shape

    def coefficients(self, t) -> dict[str, np.ndarray]:
        c, shape = self._coefficients(t)
        return {name: c[k].reshape(shape) for k, name in enumerate(BODY.coefficients)}

    def A(self, t) -> np.ndarray:
        c, shape = self._coefficients(t)
        return body_matrices(c)[0].reshape(shape + (3, 3))

    def B(self, t) -> np.ndarray:
        c, shape = self._coefficients(t)
        return body_matrices(c)[1].reshape(shape + (3, 1))

    @property
    def Bw(self) -> np.ndarray:
        return linear_matrices(BODY, np.zeros(len(BODY.coefficients)))[2]

    def r(self, t) -> np.ndarray:
        c, shape = self._coefficients(t)
        qc, qc_dot, change, _ = self.program.profile(np.asarray(t, float).ravel())
        return body_matrices(c, np.stack([qc, qc_dot, change]))[2].reshape(shape + (3,))
