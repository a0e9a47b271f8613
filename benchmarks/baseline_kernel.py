"""The kernel as it was before the one-kernel redesign (issue 11), kept only
as the same-process baseline of ``lvhinf bench``: a static or scheduled
3-entry gain on the body-form loop, one flight per thread, 23 positional
arguments. Nothing else flies with it; :mod:`lvhinf.sim.kernel` is the kernel.
A pinned copy, outside the installed package: ``lvhinf bench`` loads it from
here when it runs from a checkout of the repository.

The compiled time loop (numba): RK4 over every flight, summaries on the fly.

Flights are independent, so the outer loop runs over flights in parallel and
each flight's 7 states stay in registers through its whole time loop. All
time-varying inputs arrive precomputed on the RK4 stage grid (index i for t,
i + 1 for t + dt/2, i + 2 for t + dt).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _servo(delta, command, tau, rate_limit, position_limit):
    rate = (command - delta) / tau
    if rate > rate_limit:
        rate = rate_limit
    elif rate < -rate_limit:
        rate = -rate_limit
    if (delta >= position_limit and rate > 0.0) or (delta <= -position_limit and rate < 0.0):
        rate = 0.0
    return rate


@njit(cache=True, inline="always")
def stage(y, x, h, k):
    """y = x + h k (an RK4 stage point)."""
    for j in range(x.size):
        y[j] = x[j] + h * k[j]


@njit(cache=True, inline="always")
def advance(x, dt, k1, k2, k3, k4, limit):
    """x += dt/6 (k1 + 2k2 + 2k3 + k4); False if a state leaves ±limit (divergence)."""
    ok = True
    for j in range(x.size):
        x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        if not abs(x[j]) < limit:
            ok = False
    return ok


@njit(cache=True, inline="always")
def _rhs(i, x, d, c, q, Kn, wn, use_gyro, wn2, tzw, tau, rl, pl):
    """Right-hand side at stage index i; c, Kn, wn already scaled for this flight."""
    Zv, Zq, Zt, Zd, Mv, Mq, Md = c[0], c[1], c[2], c[3], c[4], c[5], c[6]
    qc, qcd, iqc = q[0, i], q[1, i], q[2, i]
    e_m = qc - x[4] if use_gyro else x[1]
    dc = -(Kn[0] * x[6] + Kn[1] * e_m + Kn[2] * x[2])
    d[0] = x[1]
    d[1] = Mq * x[1] - Mv * x[2] - Md * x[3] + (qcd - Mq * qc) + wn[1]
    d[2] = -Zt * x[0] - Zq * x[1] + Zv * x[2] + Zd * x[3] + (Zq * qc + Zt * iqc) + wn[0]
    d[3] = _servo(x[3], dc, tau, rl, pl)
    if use_gyro:
        d[4] = x[5]
        d[5] = wn2 * ((qc - x[1]) - x[4]) - tzw * x[5]
    else:
        d[4] = 0.0
        d[5] = 0.0
    d[6] = e_m
    return dc


@njit(cache=True, inline="always")
def _inputs(i, n, coeff, factors, gains, gain_per_flight, dist, dist_per_flight, dist_scale, c, Kn, wn):
    """This flight's coefficients, gain and disturbance at stage index i."""
    for j in range(7):
        c[j] = coeff[j, i] * factors[j, n]
    for j in range(3):
        Kn[j] = gains[n, j] if gain_per_flight else gains[i, j]
    for j in range(2):
        wn[j] = (dist[i, n, j] if dist_per_flight else dist[i, 0, j]) * dist_scale[n, j]


@njit(cache=True, parallel=True)
def run(
    coeff, factors, q, theta_c, gains, gain_per_flight, dist, dist_per_flight, dist_scale,
    n_steps, dt, t0, use_gyro, wn2, tzw, tau, rl, pl, every, n_record, hist, summary, divergence_limit,
):
    """Integrate every flight. ``summary[n]`` gets: ∫e² dt, max|e|, max|∫e|,
    max|δ|, max|δ̇|, time at the rate limit, time of divergence (left as is,
    NaN, if the flight stays bounded). ``hist[n, r, j]`` the histories
    of the first ``n_record`` flights every ``every`` steps (see HISTORY_NAMES)."""
    N = factors.shape[1]
    for n in prange(N):
        x = np.zeros(7)
        if use_gyro:
            x[4] = q[0, 0]
        k1 = np.empty(7)
        k2 = np.empty(7)
        k3 = np.empty(7)
        k4 = np.empty(7)
        y = np.empty(7)
        c = np.empty(7)
        Kn = np.empty(3)
        wn = np.empty(2)
        s_e2 = 0.0
        p_e = 0.0
        p_ie = 0.0
        p_d = 0.0
        p_dd = 0.0
        t_lim = 0.0
        e2_prev = 0.0
        for k in range(n_steps + 1):
            i = 2 * k
            # Observe the state at the step boundary.
            _inputs(i, n, coeff, factors, gains, gain_per_flight, dist, dist_per_flight, dist_scale, c, Kn, wn)
            e_m = q[0, i] - x[4] if use_gyro else x[1]
            dc = -(Kn[0] * x[6] + Kn[1] * e_m + Kn[2] * x[2])
            ddot = _servo(x[3], dc, tau, rl, pl)
            p_e = max(p_e, abs(x[1]))
            p_ie = max(p_ie, abs(x[0]))
            p_d = max(p_d, abs(x[3]))
            p_dd = max(p_dd, abs(ddot))
            e2 = x[1] * x[1]
            if k > 0:
                s_e2 += 0.5 * (e2 + e2_prev) * dt
                if abs(ddot) >= rl * (1.0 - 1e-9):
                    t_lim += dt
            e2_prev = e2
            if n < n_record and k % every == 0:
                r = k // every
                V = c[1]
                hist[n, r, 0] = theta_c[i] - x[0]
                hist[n, r, 1] = theta_c[i]
                hist[n, r, 2] = q[0, i] - x[1]
                hist[n, r, 3] = q[0, i]
                hist[n, r, 4] = x[4] if use_gyro else q[0, i] - x[1]
                hist[n, r, 5] = x[1]
                hist[n, r, 6] = x[0]
                hist[n, r, 7] = x[2]
                hist[n, r, 8] = x[2] / V if V > 1.0 else 0.0
                hist[n, r, 9] = dc
                hist[n, r, 10] = x[3]
                hist[n, r, 11] = ddot
                hist[n, r, 12] = wn[0]
                hist[n, r, 13] = wn[1]
            if k == n_steps:
                break
            _rhs(i, x, k1, c, q, Kn, wn, use_gyro, wn2, tzw, tau, rl, pl)
            _inputs(i + 1, n, coeff, factors, gains, gain_per_flight, dist, dist_per_flight, dist_scale, c, Kn, wn)
            stage(y, x, 0.5 * dt, k1)
            _rhs(i + 1, y, k2, c, q, Kn, wn, use_gyro, wn2, tzw, tau, rl, pl)
            stage(y, x, 0.5 * dt, k2)
            _rhs(i + 1, y, k3, c, q, Kn, wn, use_gyro, wn2, tzw, tau, rl, pl)
            _inputs(i + 2, n, coeff, factors, gains, gain_per_flight, dist, dist_per_flight, dist_scale, c, Kn, wn)
            stage(y, x, dt, k3)
            _rhs(i + 2, y, k4, c, q, Kn, wn, use_gyro, wn2, tzw, tau, rl, pl)
            bounded = advance(x, dt, k1, k2, k3, k4, divergence_limit)
            x[3] = min(max(x[3], -pl), pl)
            # A diverging loop (a gain that does not stabilise the vehicle at
            # this time) is stopped and flagged, not integrated into inf/NaN.
            if not bounded:
                summary[n, 6] = t0 + (k + 1) * dt
                break
        summary[n, 0] = s_e2
        summary[n, 1] = p_e
        summary[n, 2] = p_ie
        summary[n, 3] = p_d
        summary[n, 4] = p_dd
        summary[n, 5] = t_lim
