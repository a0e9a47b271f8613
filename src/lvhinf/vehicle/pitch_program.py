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
        return t, sigma, u, decaying

    def rate(self, t):
        """qc(t), rad/s."""
        _, sigma, u, decaying = self._phases(t)
        ramp = 3 * sigma**2 - 2 * sigma**3
        decay = (1 + u / self.tau_s) * np.exp(-u / self.tau_s)
        return self._q * np.where(decaying, decay, ramp)

    def rate_derivative(self, t):
        """q̇c(t), rad/s²."""
        _, sigma, u, decaying = self._phases(t)
        ramp = 6 * sigma * (1 - sigma) / self.t_ramp_s
        decay = -(u / self.tau_s**2) * np.exp(-u / self.tau_s)
        return self._q * np.where(decaying, decay, ramp)

    def angle_change(self, t):
        """∫₀ᵗ qc dτ, rad."""
        _, sigma, u, decaying = self._phases(t)
        ramp = self.t_ramp_s * (sigma**3 - sigma**4 / 2)
        tau = self.tau_s
        decay = self.t_ramp_s / 2 + tau * (2 - (2 + u / tau) * np.exp(-u / tau))
        return self._q * np.where(decaying, decay, ramp)

    def attitude(self, t):
        """θc(t) = θ0 + ∫qc, rad."""
        return math.radians(self.theta0_deg) + self.angle_change(t)


DEFAULT_PROGRAM = PitchProgram()
