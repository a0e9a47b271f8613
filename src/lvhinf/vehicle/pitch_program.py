"""Pitch-rate program qc(t) and pitch attitude θc(t) = θ0 + ∫qc (paper Fig. 3).

Phases: vertical rise (qc = 0), a pitch-over whose rate ramps in smoothly
(3σ² - 2σ³), then a gravity-turn-like decay ``q_peak (1 + u/τ) e^{-u/τ}``,
which leaves the ramp with zero slope, so qc is C¹ and q̇c (needed by
paper Eq. 11) exists everywhere. Integrals are closed-form.

Sign: θ is the pitch attitude above the horizontal; pitching over from the
vertical towards the horizontal is a negative rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lvhinf.errors import InputError

__all__ = ["PitchProgram", "DEFAULT_PROGRAM"]


@dataclass(frozen=True)
class PitchProgram:
    """Parameterised pitch program (degrees only in the field names)."""

    theta0_deg: float = 90.0
    t_vertical_s: float = 8.0
    t_ramp_s: float = 12.0
    q_peak_deg_s: float = -0.9
    tau_s: float = 28.0

    def __post_init__(self) -> None:
        for name in ("t_vertical_s", "t_ramp_s", "tau_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise InputError(f"pitch program: {name} must be a positive number; got {value!r}")
        for name in ("theta0_deg", "q_peak_deg_s"):
            if not math.isfinite(getattr(self, name)):
                raise InputError(f"pitch program: {name} must be finite")

    @property
    def _q(self) -> float:
        return math.radians(self.q_peak_deg_s)

    def _phases(self, t):
        t = np.asarray(t, dtype=float)
        sigma = np.clip((t - self.t_vertical_s) / self.t_ramp_s, 0.0, 1.0)
        u = np.maximum(t - self.t_vertical_s - self.t_ramp_s, 0.0)
        decaying = t > self.t_vertical_s + self.t_ramp_s
        return sigma, u, decaying

    def profile(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(qc, q̇c, ∫qc, θc) at the times ``t``, in rad/s, rad/s², rad, rad,
        with the phase split and the exponential shared (a flight's set-up
        evaluates the program on 150,000 stage times).

        Vertical rise and pitch-over ramp, σ = clip((t - t_v)/t_r, 0, 1):
        qc = q (3σ² - 2σ³), q̇c = 6 q σ (1 - σ)/t_r, ∫qc = q t_r (σ³ - σ⁴/2);
        decay, u = t - t_v - t_r > 0: qc = q (1 + u/τ) e^{-u/τ},
        q̇c = -q (u/τ²) e^{-u/τ}, ∫qc = q (t_r/2 + τ (2 - (2 + u/τ) e^{-u/τ})).

        The expressions are kept as first written: the reference vehicle's
        trajectory integrates the program, and an optimal-γ design 1 % above
        γ* moves by 0.3 % when its coefficients move by 1e-14."""
        shape = np.shape(t)
        sigma, u, decaying = self._phases(np.atleast_1d(np.asarray(t, dtype=float)).ravel())
        tau, ramp_s = self.tau_s, self.t_ramp_s
        rate, rate_dot, change = np.empty(sigma.shape), np.empty(sigma.shape), np.empty(sigma.shape)
        # Each branch only where it applies (what np.where would keep), with the
        # same element-wise operations: the same numbers, a third of the work.
        ud = u[decaying]
        decay = np.exp(-ud / tau)
        rate[decaying] = (1 + ud / tau) * decay
        rate_dot[decaying] = -(ud / tau**2) * decay
        change[decaying] = ramp_s / 2 + tau * (2 - (2 + ud / tau) * decay)
        ramping = ~decaying
        sr = sigma[ramping]
        s2, s3, s4 = sr**2, sr**3, sr**4
        rate[ramping] = 3 * s2 - 2 * s3
        rate_dot[ramping] = 6 * sr * (1 - sr) / ramp_s
        change[ramping] = ramp_s * (s3 - s4 / 2)
        rate, rate_dot, change = (self._q * v for v in (rate, rate_dot, change))
        rate, rate_dot, change = (v.reshape(shape) for v in (rate, rate_dot, change))
        return rate, rate_dot, change, math.radians(self.theta0_deg) + change

    def rate(self, t):
        """qc(t), rad/s."""
        return self.profile(t)[0]

    def rate_derivative(self, t):
        """q̇c(t), rad/s²."""
        return self.profile(t)[1]

    def angle_change(self, t):
        """∫₀ᵗ qc dτ, rad."""
        return self.profile(t)[2]

    def attitude(self, t):
        """θc(t) = θ0 + ∫qc, rad."""
        return self.profile(t)[3]


DEFAULT_PROGRAM = PitchProgram()
