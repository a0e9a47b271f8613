"""An H∞ output-feedback pitch autopilot: the controller sees the gyro-measured
pitch-rate error and a noisy vz, not the full state.

Generalised plant on the Eq. 11 model at one flight time: w = [w1, w2, n_e,
n_vz] (the paper's disturbances and two sensor noises), z = [C x̂; u] (the
design weights), y = [e + σ_e n_e, vz + σ_vz n_vz]. The default noise levels
(σ_e = 1e-3 rad/s, σ_vz = 0.1 m/s) are a documented choice, not the paper's
(it has none). The controller is returned both as the synthesis result and as
a :class:`~lvhinf.control.controllers.Controller` on the named measurements
(e_m, vz) that it was designed for, to fly and to analyse.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lvhinf._validate import as_positive_float
from lvhinf.control.controllers import Controller, state_space
from lvhinf.control.design import DEFAULT_WEIGHTS, Certificate, coefficients_at
from lvhinf.control.weights import PitchWeights
from lvhinf.core.output_feedback import OutputFeedbackResult, hinf_output_feedback
from lvhinf.vehicle.body import tracking_error_plant

__all__ = ["PitchOutputFeedback", "pitch_output_feedback", "pitch_generalized_plant", "MEASUREMENTS"]

#: What the output-feedback controller sees (y of the generalised plant, noise-free in flight).
MEASUREMENTS = ("e_m", "vz")


@dataclass(frozen=True)
class PitchOutputFeedback:
    time_s: float
    result: OutputFeedbackResult
    controller: Controller
    noise_e: float
    noise_vz: float

    @property
    def gamma(self) -> float:
        return self.result.gamma

    @property
    def certificate(self) -> Certificate:
        return Certificate.of_norm(self.gamma, "generalised plant", self.result.closed_loop_norm, self.time_s)

    def summary(self) -> str:
        r = self.result
        given = r.gamma_lower == 0.0 and r.gamma_opt == r.gamma and r.backoff == 0.0
        bracket = " (given)" if given else f", γ* in [{r.gamma_lower:.4g}, {r.gamma_opt:.4g}]"
        return (f"H∞ output feedback at t = {self.time_s:g} s ({self.controller.n_states} states, on e_m and vz): "
                f"γ = {r.gamma:.4g}{bracket}")

    def __repr__(self) -> str:
        return f"PitchOutputFeedback({self.summary()})"


def pitch_generalized_plant(coefficients, *, weights: PitchWeights = DEFAULT_WEIGHTS, noise_e: float = 1e-3,
                            noise_vz: float = 0.1) -> tuple[np.ndarray, ...]:
    """``(A, B1, B2, C1, C2, D11, D12, D21)`` of the pitch problem at one time (module docstring)."""
    noise_e = as_positive_float(noise_e, "noise_e")
    noise_vz = as_positive_float(noise_vz, "noise_vz")
    p = tracking_error_plant(coefficients)
    C1, D12 = weights.matrices()
    B1 = np.hstack([p.Bw, np.zeros((3, 2))])
    C2 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    D21 = np.array([[0.0, 0.0, noise_e, 0.0], [0.0, 0.0, 0.0, noise_vz]])
    D11 = np.zeros((C1.shape[0], 4))
    return p.A, B1, p.B, C1, C2, D11, D12, D21


def pitch_output_feedback(vehicle, *, time_s: float, gamma: float | None = None,
                          weights: PitchWeights = DEFAULT_WEIGHTS, noise_e: float = 1e-3,
                          noise_vz: float = 0.1) -> PitchOutputFeedback:
    """The output-feedback design at ``time_s`` (a table, frozen there, or frozen coefficients)."""
    plant = pitch_generalized_plant(coefficients_at(vehicle, time_s), weights=weights, noise_e=noise_e,
                                    noise_vz=noise_vz)
    r = hinf_output_feedback(*plant, gamma=gamma)
    controller = state_space(r.Ak, r.Bk, r.Ck, r.Dk, measurements=MEASUREMENTS, name="output_feedback",
                             description=f"H∞ output feedback designed at t = {float(time_s):g} s on e_m and vz")
    return PitchOutputFeedback(float(time_s), r, controller, noise_e, noise_vz)
