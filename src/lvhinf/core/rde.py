"""Finite-horizon H∞ state feedback: the Riccati differential equation.

For ``ẋ = A(t) x + B1(t) w + B2(t) u``, ``z = [C x; D u]`` with state weight
``Q = CᵀC`` and control weight ``R = DᵀD`` (no cross term), the
finite-horizon H∞ problem on [t0, tf] with terminal weight ``Xf`` has a
solution at level γ iff the Riccati differential equation

    -Ẋ = AᵀX + XA - X (B2 R⁻¹ B2ᵀ - γ⁻² B1 B1ᵀ) X + Q,   X(tf) = Xf,

integrated backwards from tf, stays bounded on [t0, tf] (no finite escape);
then ``u = -R⁻¹ B2(t)ᵀ X(t) x`` achieves ``‖z‖₂ < γ ‖w‖₂`` for x(t0) = 0
(Basar & Bernhard, *H∞-Optimal Control and Related Minimax Design Problems*,
1995, ch. 3; Green & Limebeer, *Linear Robust Control*, 1995, ch. 6). The
solution is integrated with SciPy's stiff-capable ``solve_ivp`` (LSODA) in
reversed time; "bounded" is checked along the way: symmetric, X ⪰ 0 (to
round-off) and below ``escape`` times the scale of the problem.
:func:`rde_optimal_gamma` bisects the smallest γ with a bounded solution.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from lvhinf._validate import as_matrix, as_positive_float
from lvhinf.errors import InputError, NumericalError

__all__ = ["RdeSolution", "hinf_rde", "rde_optimal_gamma"]


@dataclass(frozen=True)
class RdeSolution:
    gamma: float
    times: np.ndarray  # increasing, t0 .. tf
    X: np.ndarray  # (len(times), n, n)
    exists: bool  # bounded and ⪰ 0 on the whole horizon
    escape_time: float | None  # where the solution left the bounds (backwards from tf), if it did
    max_norm: float
    min_eig: float  # smallest eigenvalue of X over the horizon, relative to max_norm

    def __repr__(self) -> str:
        verdict = ("bounded and ⪰ 0" if self.exists else
                   f"escapes at t = {self.escape_time:g} s" if self.escape_time is not None else "fails")
        return (f"RdeSolution(γ = {self.gamma:.6g} over {self.times[0]:g}-{self.times[-1]:g} s on {self.times.size} "
                f"points, n = {self.X.shape[-1]}: {verdict}, max ‖X‖ {self.max_norm:.4g})")


def _sym(v, n):
    X = v.reshape(n, n)
    return 0.5 * (X + X.T)


def hinf_rde(
    A: Callable[[float], np.ndarray],
    B1: Callable[[float], np.ndarray],
    B2: Callable[[float], np.ndarray],
    Q,
    R,
    gamma: float,
    t0: float,
    tf: float,
    *,
    Xf=None,
    t_eval=None,
    escape: float = 1e8,
    rtol: float = 1e-8,
) -> RdeSolution:
    """Integrate the H∞ Riccati differential equation backwards from ``tf`` to ``t0``."""
    gamma = as_positive_float(gamma, "gamma", allow_inf=True)
    if not (math.isfinite(t0) and math.isfinite(tf) and tf > t0):
        raise InputError(f"the horizon must satisfy t0 < tf (finite); got [{t0}, {tf}]")
    Q = as_matrix(Q, "Q")
    n = Q.shape[0]
    R = as_matrix(R, "R")
    Ri = np.linalg.inv(R)
    Xf = np.zeros((n, n)) if Xf is None else as_matrix(Xf, "Xf", rows=n, cols=n)
    g2 = 0.0 if math.isinf(gamma) else gamma**-2
    scale = max(1.0, float(np.linalg.norm(Q)), float(np.linalg.norm(Xf)))
    limit = escape * scale

    def rhs(tau, v):  # τ = tf - t, so dX/dτ = -dX/dt
        t = tf - tau
        X = _sym(v, n)
        a, b1, b2 = A(t), B1(t), B2(t)
        S = b2 @ Ri @ b2.T - g2 * b1 @ b1.T
        return (a.T @ X + X @ a - X @ S @ X + Q).ravel()

    def blow_up(tau, v):
        return limit - float(np.max(np.abs(v)))

    blow_up.terminal = True
    if t_eval is None:
        t_eval = np.linspace(t0, tf, 301)
    t_eval = np.asarray(t_eval, float)
    if t_eval[0] < t0 or t_eval[-1] > tf or np.any(np.diff(t_eval) <= 0):
        raise InputError("t_eval must be increasing and inside [t0, tf]")
    sol = solve_ivp(rhs, (0.0, tf - t0), Xf.ravel(), method="LSODA", t_eval=(tf - t_eval)[::-1],
                    events=blow_up, rtol=rtol, atol=rtol * scale * 1e-3)
    if sol.status == -1 and not sol.t_events[0].size:
        # The integrator gave up: near an escape the solution is too steep.
        escape_at = tf - float(sol.t[-1]) if sol.t.size else tf
        return RdeSolution(gamma, np.array([]), np.zeros((0, n, n)), False, escape_at, math.inf, -math.inf)
    times = (tf - sol.t)[::-1]
    X = np.array([_sym(v, n) for v in sol.y.T])[::-1]
    escaped = bool(sol.t_events[0].size)
    escape_at = float(tf - sol.t_events[0][0]) if escaped else None
    max_norm = float(np.max(np.abs(X))) if X.size else 0.0
    min_eig = float(min(np.linalg.eigvalsh(x)[0] for x in X)) / max(max_norm, 1e-300) if X.size else 0.0
    exists = (not escaped) and times.size == t_eval.size and min_eig > -1e-8
    return RdeSolution(float(gamma), times, X, exists, escape_at, max_norm, min_eig)


def rde_optimal_gamma(A, B1, B2, Q, R, t0, tf, *, Xf=None, rtol: float = 1e-3, gamma_hi: float | None = None,
                      t_eval=None) -> tuple[float, float, RdeSolution]:
    """Smallest γ whose RDE solution is bounded on [t0, tf], by geometric bisection.

    Returns ``(gamma_lower, gamma_upper, solution at gamma_upper)``: the RDE
    escapes at ``gamma_lower`` and stays bounded at ``gamma_upper``, with
    ``gamma_upper / gamma_lower - 1 <= rtol``.
    """
    rtol = as_positive_float(rtol, "rtol")
    hi = gamma_hi if gamma_hi is not None else 1.0
    best = hinf_rde(A, B1, B2, Q, R, hi, t0, tf, Xf=Xf, t_eval=t_eval)
    for _ in range(60):
        if best.exists:
            break
        hi *= 4.0
        best = hinf_rde(A, B1, B2, Q, R, hi, t0, tf, Xf=Xf, t_eval=t_eval)
    if not best.exists:
        raise NumericalError(f"rde_optimal_gamma: no bounded RDE solution up to γ = {hi:.3g}")
    lo = hi / 4.0
    trial = hinf_rde(A, B1, B2, Q, R, lo, t0, tf, Xf=Xf, t_eval=t_eval)
    while trial.exists and lo > 1e-12:
        hi, best = lo, trial
        lo /= 4.0
        trial = hinf_rde(A, B1, B2, Q, R, lo, t0, tf, Xf=Xf, t_eval=t_eval)
    while hi / lo - 1.0 > rtol:
        mid = math.sqrt(lo * hi)
        trial = hinf_rde(A, B1, B2, Q, R, mid, t0, tf, Xf=Xf, t_eval=t_eval)
        if trial.exists:
            hi, best = mid, trial
        else:
            lo = mid
    return lo, hi, best
