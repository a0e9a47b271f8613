"""Closed-loop flight of the Greensite drift-form model (regulation about the
nominal trajectory): state [z, ż, θ, q], servo with its limits, rate gyro on q,
static or per-flight gains δc = -K [z, ż, θ, q_m], wind angle αw(t) as input.

    z̈ = a1 ż + (a1 V + a4) θ + a3 δ - a1 V αw
    θ̈ = (A6/V) ż + A6 θ + K1 δ - A6 αw

Same numerics as :mod:`lvhinf.sim.closed_loop` (compiled RK4 on a stage grid,
summaries on the fly, divergence stopped and flagged).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numba import njit, prange

from lvhinf.errors import InputError
from lvhinf.sim._kernel import _servo, advance, stage
from lvhinf.sim.closed_loop import DIVERGENCE_LIMIT, SimulationConfig
from lvhinf.vehicle.table import DriftTable

__all__ = ["DriftSummary", "simulate_drift"]

_NAMES = ("V", "A6", "K1", "a1", "a3", "a4")


@dataclass(frozen=True)
class DriftSummary:
    """Per-flight figures (length-N arrays; degrees at this edge)."""

    peak_attitude_deg: np.ndarray
    peak_rate_deg_s: np.ndarray
    peak_drift_rate_m_s: np.ndarray
    peak_delta_deg: np.ndarray
    peak_delta_rate_deg_s: np.ndarray
    time_at_rate_limit_s: np.ndarray
    diverged_at_s: np.ndarray

    def flight(self, i: int = 0) -> dict:
        out = {k: float(getattr(self, k)[i]) for k in self.__dataclass_fields__}
        if math.isnan(out["diverged_at_s"]):
            out["diverged_at_s"] = None
        return out


@njit(cache=True, inline="always")
def _drift_rhs(i, x, d, c, K, aw, use_gyro, wn2, tzw, tau, rl, pl):
    V, A6, K1, a1, a3, a4 = c[0, i], c[1, i], c[2, i], c[3, i], c[4, i], c[5, i]
    q_m = x[5] if use_gyro else x[3]
    dc = -(K[0] * x[0] + K[1] * x[1] + K[2] * x[2] + K[3] * q_m)
    d[0] = x[1]
    d[1] = a1 * x[1] + (a1 * V + a4) * x[2] + a3 * x[4] - a1 * V * aw[i]
    d[2] = x[3]
    d[3] = (A6 / V) * x[1] + A6 * x[2] + K1 * x[4] - A6 * aw[i]
    d[4] = _servo(x[4], dc, tau, rl, pl)
    if use_gyro:
        d[5] = x[6]
        d[6] = wn2 * (x[3] - x[5]) - tzw * x[6]
    else:
        d[5] = 0.0
        d[6] = 0.0
    return dc


@njit(cache=True, parallel=True)
def _run(coeff, gains, aw, scale, n_steps, dt, t0, use_gyro, wn2, tzw, tau, rl, pl, summary, limit):
    N = gains.shape[0]
    for n in prange(N):
        K = gains[n]
        w = aw * scale[n]
        x = np.zeros(7)
        k1 = np.empty(7)
        k2 = np.empty(7)
        k3 = np.empty(7)
        k4 = np.empty(7)
        y = np.empty(7)
        p = np.zeros(5)
        t_lim = 0.0
        for k in range(n_steps + 1):
            i = 2 * k
            q_m = x[5] if use_gyro else x[3]
            dc = -(K[0] * x[0] + K[1] * x[1] + K[2] * x[2] + K[3] * q_m)
            ddot = _servo(x[4], dc, tau, rl, pl)
            p[0] = max(p[0], abs(x[2]))
            p[1] = max(p[1], abs(x[3]))
            p[2] = max(p[2], abs(x[1]))
            p[3] = max(p[3], abs(x[4]))
            p[4] = max(p[4], abs(ddot))
            if k > 0 and abs(ddot) >= rl * (1.0 - 1e-9):
                t_lim += dt
            if k == n_steps:
                break
            _drift_rhs(i, x, k1, coeff, K, w, use_gyro, wn2, tzw, tau, rl, pl)
            stage(y, x, 0.5 * dt, k1)
            _drift_rhs(i + 1, y, k2, coeff, K, w, use_gyro, wn2, tzw, tau, rl, pl)
            stage(y, x, 0.5 * dt, k2)
            _drift_rhs(i + 1, y, k3, coeff, K, w, use_gyro, wn2, tzw, tau, rl, pl)
            stage(y, x, dt, k3)
            _drift_rhs(i + 2, y, k4, coeff, K, w, use_gyro, wn2, tzw, tau, rl, pl)
            bounded = advance(x, dt, k1, k2, k3, k4, limit)
            x[4] = min(max(x[4], -pl), pl)
            if not bounded:
                summary[n, 6] = t0 + (k + 1) * dt
                break
        for j in range(5):
            summary[n, j] = p[j]
        summary[n, 5] = t_lim


def simulate_drift(
    table: DriftTable,
    gains,
    *,
    wind_angle: Callable[[np.ndarray], np.ndarray] | None = None,
    wind_scale=None,
    config: SimulationConfig = SimulationConfig(t_start_s=1.0),
) -> DriftSummary:
    """Fly the drift-form loop; ``gains`` (4,) or (N, 4) on [z, ż, θ, q].

    ``wind_angle(t)`` gives αw (rad) on an array of times; ``wind_scale`` (N,)
    scales it per flight. The model divides by V, so the flight must start
    where V > 1 m/s (the Greensite file has V = 0 at t = 0 s).
    """
    K = np.atleast_2d(np.asarray(gains, dtype=float))
    if K.shape[1] != 4 or not np.all(np.isfinite(K)):
        raise InputError(f"gains must be (4,) or (N, 4) on [z, zdot, theta, q]; got shape {K.shape}")
    cfg = config
    n_steps = int(round((cfg.t_end_s - cfg.t_start_s) / cfg.dt_s))
    dt = (cfg.t_end_s - cfg.t_start_s) / n_steps
    tg = cfg.t_start_s + 0.5 * dt * np.arange(2 * n_steps + 1)
    tg[-1] = cfg.t_end_s
    coeff = np.array(np.stack([table.values(name, tg) for name in _NAMES]), order="C")
    slow = coeff[0] <= 1.0
    if np.any(slow):
        raise InputError(
            f"drift model: V <= 1 m/s at t = {tg[slow][0]:g} s; the model divides by V "
            "(start the flight later, e.g. t_start_s = 1 for the Greensite file)"
        )
    aw = np.zeros(tg.size) if wind_angle is None else np.array(wind_angle(tg), dtype=float).reshape(tg.size)
    if not np.all(np.isfinite(aw)):
        raise InputError("wind_angle returned non-finite values")
    N = K.shape[0] if wind_scale is None else max(K.shape[0], np.size(wind_scale))
    K = np.array(np.broadcast_to(K, (N, 4)), order="C")
    scale = np.ones(N) if wind_scale is None else np.array(np.broadcast_to(np.asarray(wind_scale, float), (N,)))
    summary = np.zeros((N, 7))
    summary[:, 6] = np.nan
    servo, gyro = cfg.servo, cfg.rate_gyro
    _run(coeff, K, aw, scale, int(n_steps), float(dt), float(tg[0]), bool(cfg.gyro),
         gyro.natural_frequency_rad_s**2, 2.0 * gyro.damping * gyro.natural_frequency_rad_s,
         float(servo.time_constant_s), float(servo.rate_limit), float(servo.position_limit), summary,
         float(DIVERGENCE_LIMIT))
    deg = 180.0 / math.pi
    return DriftSummary(
        peak_attitude_deg=summary[:, 0] * deg,
        peak_rate_deg_s=summary[:, 1] * deg,
        peak_drift_rate_m_s=summary[:, 2],
        peak_delta_deg=summary[:, 3] * deg,
        peak_delta_rate_deg_s=summary[:, 4] * deg,
        time_at_rate_limit_s=summary[:, 5],
        diverged_at_s=summary[:, 6],
    )
