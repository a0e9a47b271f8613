"""The finite-horizon (RDE-based) time-varying H∞ pitch autopilot.

The paper's "LTV" law freezes X∞ at t = 100 s (Eq. 13). The genuinely
time-varying H∞ state feedback of the Eq. 11 plant integrates the Riccati
differential equation backwards over the flight with A(t), B(t) from the
vehicle table (:mod:`lvhinf.core.rde`) and flies ``u = -B(t)ᵀ X(t) x̂``
(unit control weight). A(t) and B(t) are sampled once on a fine grid and
interpolated linearly inside the integrator, which calls them thousands of
times.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lvhinf.control.controllers import Controller, scheduled_gain
from lvhinf.control.design import DEFAULT_WEIGHTS, Certificate
from lvhinf.control.weights import PitchWeights
from lvhinf.core.interp import uniform_interpolant
from lvhinf.core.rde import RdeSolution, hinf_rde, rde_optimal_gamma
from lvhinf.errors import InputError
from lvhinf.vehicle.plant import TimeVaryingPlant

__all__ = ["RdeDesign", "rde_design"]


@dataclass(frozen=True)
class RdeDesign:
    gamma: float  # the RDE is bounded at this level (the controller's design level)
    gamma_lower: float | None  # the RDE escapes here (None when gamma was given)
    gamma_upper: float | None  # the smallest level the bisection found bounded (None when gamma was given)
    solution: RdeSolution
    controller: Controller  # K(t) = B(t)ᵀ X(t) on the solution's grid
    weights: PitchWeights

    @property
    def certificate(self) -> Certificate:
        s = self.solution
        return Certificate(self.gamma, "the H∞ Riccati differential equation stays bounded and ⪰ 0 on the horizon",
                           float(s.max_norm), (float(s.times[0]), float(s.times[-1])), bool(s.exists), horizon=True)

    def summary(self) -> str:
        bracket = ("" if self.gamma_lower is None else
                   f", finite-horizon γ* in [{self.gamma_lower:.4g}, {self.gamma_upper:.4g}]")
        return (f"RDE time-varying H∞ over {self.solution.times[0]:g}-{self.solution.times[-1]:g} s: "
                f"γ = {self.gamma:.4g}{bracket}")

    def __repr__(self) -> str:
        return f"RdeDesign({self.summary()})"


def rde_design(table, *, gamma: float | None = None, weights: PitchWeights = DEFAULT_WEIGHTS,
               t_span: tuple[float, float] | None = None, dt_s: float = 0.5, sample_s: float = 0.01,
               rtol: float = 1e-3) -> RdeDesign:
    """RDE design over ``t_span`` (default: the table's span); ``gamma=None``
    bisects the smallest γ with a bounded solution and designs 1 % above it."""
    t0, tf = t_span if t_span is not None else table.span
    lo, hi = table.span
    if not (lo <= t0 < tf <= hi):
        raise InputError(f"t_span [{t0:g}, {tf:g}] s must lie inside the table's span [{lo:g}, {hi:g}] s")
    plant = TimeVaryingPlant(table)
    grid = np.arange(t0, tf + 0.5 * sample_s, sample_s)
    grid[-1] = min(grid[-1], tf)
    A = uniform_interpolant(grid[0], sample_s, plant.A(grid))
    B = uniform_interpolant(grid[0], sample_s, plant.B(grid))
    Bw = plant.Bw
    B1 = lambda t: Bw  # noqa: E731
    C1, D12 = weights.matrices()
    Q, R = C1.T @ C1, D12.T @ D12
    t_eval = np.arange(t0, tf + 0.5 * dt_s, dt_s)
    t_eval[-1] = min(t_eval[-1], tf)
    if gamma is None:
        lower, upper, _ = rde_optimal_gamma(A, B1, B, Q, R, t0, tf, rtol=rtol, t_eval=t_eval)
        gamma = upper * 1.01
    else:
        lower = upper = None
    sol = hinf_rde(A, B1, B, Q, R, gamma, t0, tf, t_eval=t_eval)
    if not sol.exists:
        raise InputError(f"the RDE escapes at t = {sol.escape_time:.4g} s for gamma = {gamma:.6g}: that level is "
                         "infeasible on this horizon (rde_design(gamma=None) finds the smallest feasible one)")
    Bt = plant.B(sol.times)[:, :, 0]  # (n, 3)
    K = np.einsum("ti,tij->tj", Bt, sol.X) / R[0, 0]
    controller = scheduled_gain(sol.times, K, name="rde",
                                description=f"finite-horizon (RDE) time-varying H∞ state feedback, gamma {gamma:.4g}")
    return RdeDesign(gamma=float(gamma), gamma_lower=lower, gamma_upper=upper, solution=sol, controller=controller,
                     weights=weights)
