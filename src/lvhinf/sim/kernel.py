"""The compiled flight kernel (numba): any controller, either plant form, a
batch of flights, fixed-step RK4, summaries on the fly.

Per flight the state is ``[plant (3 body / 4 drift), δ, q_m, q̇_m, ∫e_m,
controller xk]``. The plant equation, the servo law and the gyro are the
compiled functions of :mod:`lvhinf.vehicle.equations` and
:mod:`lvhinf.vehicle.actuators`, inlined here; the controller is the
time-scheduled state space of :mod:`lvhinf.control.controllers`, its matrices
given on the stage grid (or constant, or one static gain per flight).

Layout: flights are processed in blocks of :data:`BLOCK`, blocks in parallel.
Inside a block every quantity is an array over the block's flights (structure
of arrays) and every inner loop runs over those flights with selects instead
of branches, so the compiler emits SIMD code. There is no fast-math: each
flight's arithmetic is the same IEEE sequence whichever lane or block it
falls in, so a flight's results do not depend on the batch around it (campaign
results are identical whatever the chunking).

A flight whose state leaves ±``divergence_limit`` (or turns NaN) is stopped:
its divergence time is recorded, its state zeroed and its summaries frozen.
"""

from __future__ import annotations

import math
from collections import namedtuple
from contextlib import contextmanager
from pathlib import Path

import numba.core.config as _numba_config
import numpy as np
from numba import njit, prange

from lvhinf.sim.columns import (
    H_ALPHA, H_ALPHA_W, H_ALTITUDE, H_DELTA, H_DELTA_C, H_DELTA_DOT, H_DOWNRANGE, H_E, H_INT_E, H_LOAD, H_MACH,
    H_Q, H_QBAR, H_QC, H_QM, H_THETA, H_THETA_C, H_U, H_VZ, H_W1, H_W2, H_Z, H_ZDOT, S_DIVERGED, S_FLOWN,
    S_INTEGRAL_E2, S_LOST, S_PEAK_ALPHA, S_PEAK_DELTA, S_PEAK_DELTA_RATE, S_PEAK_E, S_PEAK_LOAD, S_PEAK_PITCH,
    S_PEAK_QA, S_PEAK_VN, S_T_LIMIT,
)
from lvhinf.vehicle.actuators import gyro_rhs, servo_rate
from lvhinf.vehicle.equations import body_rhs, drift_rhs
from lvhinf.vehicle.nonlinear import pitch_plane_rhs

__all__ = ["KernelInputs", "run", "fly", "BLOCK", "compiled_before", "flops_per_step"]

#: Flights per block: a multiple of the SIMD width, small enough that a
#: block's work array (103 rows of BLOCK doubles, 26 kB) stays in L1.
BLOCK = 32

#: The kernel's inputs, by name (numba compiles a named tuple of arrays).
KernelInputs = namedtuple("KernelInputs", [
    "form",  # 0: body (Eq. 11), 1: drift
    "use_gyro",  # False: the controller sees the true rate
    "n_steps", "dt", "t0",
    "coeff",  # (n_coefficients, T) on the stage grid t0 + (dt/2) i
    "factors",  # (n_coefficients, N) per-flight factors on the coefficients
    "basis",  # (n_coefficients, TB); TB = 1 (none: zeros) or T: profiles the offsets multiply
    "offsets",  # (n_coefficients, N): flight n's coefficient j is factors[j, n] coeff[j] + offsets[j, n] basis[j]
    "ref",  # (3, T): qc, q̇c, ∫qc
    "theta_c",  # (T,)
    "speed",  # (T,) V for α (NaN: unknown)
    "qbar",  # (T,) dynamic pressure for q̄α (NaN: unknown)
    "dist",  # (TW, M, 2), M = 1 or N: the disturbance every dist_every stages, TW = (T - 1) / dist_every + 1
    "dist_every",
    "dist_scale",  # (N, 2)
    "tau", "rate_limit", "position_limit", "wn2", "two_zeta_wn",  # (N,) servo and gyro per flight
    "delta_bias",  # (N,) thrust misalignment: the plant sees δ + bias (rad)
    "cA", "cB", "cC",  # (TA, nk, nk), (TA, nk, ny), (TA, nk); TA = 1 (constant) or T
    "cD",  # (TD, ny, ND); TD = 1 or T, ND = 1 or N (one static gain per flight)
    "every", "n_record",  # histories: every `every` steps for the first n_record flights
    "divergence_limit", "loss_limit",
    # The nonlinear plant (form 2, lvhinf.vehicle.nonlinear); placeholders of one element otherwise.
    "plant0",  # (3,): u, x, h at t0
    "geometry",  # (3,): reference area S, diameter d, gimbal station (m from the nose)
    "atm", "atm_step",  # (3, NA) log ρ, log p, speed of sound on the uniform altitude grid
    "aero", "mach_step",  # (4, NM) C_Nα, x_cp, C_mq, C_A on the uniform Mach grid
    "wind_profile",  # (2,): jet-stream peak speed (m/s) and altitude (m) of the wind profile
    "wind_params",  # (4, N): profile scale, altitude shift (m), cos and sin of the wind's direction
    "gust",  # (TW, MG, 2), MG = 1 or N: the wind's time part along its direction and the body-normal turbulence
])


def compiled_before() -> bool:
    """Whether numba's on-disk cache of this kernel exists (a heuristic: the
    first flight on a new install spends up to a minute compiling)."""
    cache = Path(__file__).resolve().parent / "__pycache__"
    return any(cache.glob("kernel.fly-*.nbi"))


@njit(cache=True, inline="always", error_model="numpy")
def _sel_max(a, b):
    return b if b > a else a


# Rows of a block's work array (one allocation, BLOCK columns: one per flight).
# Every row offset is a compile-time constant and every inner loop runs over
# exactly BLOCK flights, so the compiler can prove the rows disjoint and
# vectorise without run-time alias checks.
#: Loop states of the linear forms: plant (3 body / 4 drift), δ, q_m, q̇_m,
#: ∫e_m (drift: the last unused). The nonlinear plant adds u, x, h in rows
#: 8-10 (its first three states are the body form's ∫e, e, vz = w).
NX = 8
NX_NONLINEAR = 11
NC = 12  # coefficient rows: 7 body, 6 drift, 12 nonlinear
#: The nonlinear plant's peak angle of attack counts from this airspeed on: at
#: lift-off, metres per second of turbulence over a few of airspeed make any
#: angle (at no dynamic pressure: q̄α counts throughout).
ALPHA_MIN_AIRSPEED_M_S = 50.0
R_X, R_K1, R_K2, R_K3, R_K4 = 0, 12, 24, 36, 48  # 12 rows each
R_W = 60  # 2 disturbance channels
R_M = 62  # 4 measurements
R_U = 66  # the command δc
R_UK = 67  # Ck xk, the controller-state part of δc
R_D = 68  # 4 entries of Dk
R_TAU, R_RL, R_PL, R_WN2, R_TZW = 72, 73, 74, 75, 76
R_F = 77  # NC coefficient factors
R_DS = 89  # 2 disturbance scales
R_ALIVE, R_BAD = 91, 92
R_SE2, R_E2P, R_PE, R_PP, R_PD, R_PDD, R_TL, R_PVN, R_PA, R_LOST, R_DIV = range(93, 104)
R_DB = 104  # misalignment (a deflection bias the plant sees)
R_PQA = 105  # peak q̄ |α|
R_O = 106  # NC coefficient offsets (on the basis profiles)
R_C = 118  # NC coefficients of the stage being evaluated
R_WP = 130  # nonlinear: 4 wind parameters (scale, altitude shift, cos ψ, sin ψ)
R_GW = 134  # nonlinear: the wind's 2 time-dependent channels at this stage
R_AUX = 136  # nonlinear, at the last evaluation: α, q̄, airspeed, load factor, Mach
R_PNZ = 141  # nonlinear: peak |load factor|
N_ROWS = 142


@njit(cache=True, inline="always", error_model="numpy")
def _sampled_into(G, row, samples, every, i, a, last):
    """Rows row, row + 1 of G: the two channels of ``samples`` (TW, 1 or N, 2),
    given every ``every`` stages, at stage i, linear in between (every stage:
    d[i] + 0 (d[i+1] - d[i]) = d[i] exactly); per flight when N > 1."""
    r = i // every
    r1 = min(r + 1, samples.shape[0] - 1)
    f = (i - r * every) / every
    if samples.shape[1] > 1:
        for j in range(2):
            for b in range(BLOCK):
                n = min(a + b, last)
                d0 = samples[r, n, j]
                G[row + j, b] = d0 + f * (samples[r1, n, j] - d0)
    else:
        for j in range(2):
            d0 = samples[r, 0, j]
            wj = d0 + f * (samples[r1, 0, j] - d0)
            for b in range(BLOCK):
                G[row + j, b] = wj


@njit(cache=True, inline="always", error_model="numpy")
def _body_measure(G, b, rin, h, qc, g_on, g_off):
    """The body form's loop states at the stage point (∫e, e, vz, δ, q_m, q̇_m),
    its measurements into rows R_M and the command into R_U (the nonlinear
    plant's first states are the same): returns the states, e_m and δc."""
    int_e = G[R_X, b] + h * G[rin, b]
    e = G[R_X + 1, b] + h * G[rin + 1, b]
    vz = G[R_X + 2, b] + h * G[rin + 2, b]
    delta = G[R_X + 3, b] + h * G[rin + 3, b]
    q_m = G[R_X + 4, b] + h * G[rin + 4, b]
    q_md = G[R_X + 5, b] + h * G[rin + 5, b]
    y0 = G[R_X + 6, b] + h * G[rin + 6, b]
    e_m = g_on * (qc - q_m) + g_off * e
    G[R_M, b] = y0
    G[R_M + 1, b] = e_m
    G[R_M + 2, b] = vz
    u = G[R_UK, b] + G[R_D, b] * y0
    u += G[R_D + 1, b] * e_m
    u += G[R_D + 2, b] * vz
    G[R_U, b] = u
    return int_e, e, vz, delta, q_m, q_md, e_m, u


@njit(cache=True, inline="always", error_model="numpy")
def _body_actuate(G, b, rk, delta, u, rate, q_m, q_md, e_m, g_on):
    """The servo, the gyro (on the true rate) and ∫e_m rows of the derivative."""
    G[rk + 3, b] = servo_rate(delta, u, G[R_TAU, b], G[R_RL, b], G[R_PL, b])
    g0, g1 = gyro_rhs(rate, q_m, q_md, G[R_WN2, b], G[R_TZW, b])
    G[rk + 4, b] = g_on * g0
    G[rk + 5, b] = g_on * g1
    G[rk + 6, b] = e_m
    G[rk + 7, b] = 0.0


@njit(cache=True, error_model="numpy")
def _nonlinear_stage(inp, i, a, last, rin, h, rk, G, g_on, g_off):
    """The nonlinear plant's part of :func:`_derivatives` (same rows, same
    measurements and command as the body form). Its own function, not
    inlined: the four RK4 stages call one compiled copy (inlined, the plant's
    transcendental functions would be compiled four times over). The wind's
    time part is interpolated here as the disturbance is in :func:`_stage_inputs`."""
    _sampled_into(G, R_GW, inp.gust, inp.dist_every, i, a, last)
    qc, qcd, thc = inp.ref[0, i], inp.ref[1, i], inp.theta_c[i]
    area, diameter, x_gimbal = inp.geometry[0], inp.geometry[1], inp.geometry[2]
    peak_speed, peak_altitude = inp.wind_profile[0], inp.wind_profile[1]
    for b in range(BLOCK):
        int_e, e, vz, delta, q_m, q_md, e_m, cmd = _body_measure(G, b, rin, h, qc, g_on, g_off)
        u = G[R_X + 8, b] + h * G[rin + 8, b]
        alt = G[R_X + 10, b] + h * G[rin + 10, b]
        hw = alt - G[R_WP + 1, b]
        hw = (hw if hw > 0.0 else 0.0) / peak_altitude
        wind = G[R_WP, b] * peak_speed * hw * math.exp(1.0 - hw) + G[R_GW, b]
        r = pitch_plane_rhs(G[R_C, b], G[R_C + 1, b], G[R_C + 2, b], G[R_C + 3, b], G[R_C + 4, b],
                            G[R_C + 5, b], G[R_C + 6, b], G[R_C + 7, b], G[R_C + 8, b], G[R_C + 9, b],
                            G[R_C + 10, b], G[R_C + 11, b], area, diameter, x_gimbal, inp.atm, inp.atm_step,
                            inp.aero, inp.mach_step, qc - e, thc - int_e, vz, u, alt, delta + G[R_DB, b],
                            G[R_W, b], G[R_W + 1, b], wind * G[R_WP + 2, b], wind * G[R_WP + 3, b],
                            G[R_GW + 1, b])
        G[rk, b] = e
        G[rk + 1, b] = qcd - r[2]
        G[rk + 2, b] = r[1]
        _body_actuate(G, b, rk, delta, cmd, qc - e, q_m, q_md, e_m, g_on)
        G[rk + 8, b] = r[0]
        G[rk + 9, b] = r[3]
        G[rk + 10, b] = r[4]
        G[R_AUX, b] = r[5]
        G[R_AUX + 1, b] = r[6]
        G[R_AUX + 2, b] = r[7]
        G[R_AUX + 3, b] = r[8]
        G[R_AUX + 4, b] = r[9]


@njit(cache=True, inline="always", error_model="numpy")
def _derivatives(inp, i, a, last, rin, h, rk, G, XK, KIN, YK, KK):
    """G[rk:rk+8] = f(x + h G[rin:rin+8]) at stage index i, x = G[R_X:R_X+8]
    (the RK4 stage point formed on the fly, never stored), and KK = f of the
    controller states YK = XK + h KIN; fills the measurement rows R_M and the
    command row R_U."""
    nk = inp.cA.shape[1]
    ny = inp.cD.shape[1]
    ia = i if inp.cA.shape[0] > 1 else 0
    # The gyro switch as factors, not branches: a branch inside the loop would
    # split it and keep it scalar. (With the gyro: 1 x a + 0 x b = a exactly.)
    g_on = 1.0 if inp.use_gyro else 0.0
    g_off = 1.0 - g_on
    for m in range(nk):
        for b in range(BLOCK):
            YK[m, b] = XK[m, b] + h * KIN[m, b]
    for b in range(BLOCK):
        G[R_UK, b] = 0.0
    for m in range(nk):
        cm = inp.cC[ia, m]
        for b in range(BLOCK):
            G[R_UK, b] += cm * YK[m, b]
    # Each flight's coefficients at this stage into rows R_C: factor x table
    # value, plus offset x basis profile when there are offsets (a branch
    # outside the flight loops: flights without offsets pay nothing).
    nc = inp.factors.shape[0]
    if inp.basis.shape[1] > 1:
        for j in range(nc):
            cj, sj = inp.coeff[j, i], inp.basis[j, i]
            for b in range(BLOCK):
                G[R_C + j, b] = cj * G[R_F + j, b] + sj * G[R_O + j, b]
    else:
        for j in range(nc):
            cj = inp.coeff[j, i]
            for b in range(BLOCK):
                G[R_C + j, b] = cj * G[R_F + j, b]
    if inp.form == 0:
        qc, qcd, iqc = inp.ref[0, i], inp.ref[1, i], inp.ref[2, i]
        for b in range(BLOCK):
            int_e, e, vz, delta, q_m, q_md, e_m, u = _body_measure(G, b, rin, h, qc, g_on, g_off)
            d0, d1, d2 = body_rhs(G[R_C, b], G[R_C + 1, b], G[R_C + 2, b], G[R_C + 3, b], G[R_C + 4, b],
                                  G[R_C + 5, b], G[R_C + 6, b],
                                  int_e, e, vz, delta + G[R_DB, b], G[R_W, b], G[R_W + 1, b], qc, qcd, iqc)
            G[rk, b] = d0
            G[rk + 1, b] = d1
            G[rk + 2, b] = d2
            _body_actuate(G, b, rk, delta, u, qc - e, q_m, q_md, e_m, g_on)
    elif inp.form == 2:
        _nonlinear_stage(inp, i, a, last, rin, h, rk, G, g_on, g_off)
    else:
        for b in range(BLOCK):
            z = G[R_X, b] + h * G[rin, b]
            zd = G[R_X + 1, b] + h * G[rin + 1, b]
            th = G[R_X + 2, b] + h * G[rin + 2, b]
            q = G[R_X + 3, b] + h * G[rin + 3, b]
            delta = G[R_X + 4, b] + h * G[rin + 4, b]
            g_state = G[R_X + 5, b] + h * G[rin + 5, b]
            g_rate = G[R_X + 6, b] + h * G[rin + 6, b]
            q_m = g_on * g_state + g_off * q
            G[R_M, b] = z
            G[R_M + 1, b] = zd
            G[R_M + 2, b] = th
            G[R_M + 3, b] = q_m
            u = G[R_UK, b] + G[R_D, b] * z
            u += G[R_D + 1, b] * zd
            u += G[R_D + 2, b] * th
            u += G[R_D + 3, b] * q_m
            G[R_U, b] = u
            d0, d1, d2, d3 = drift_rhs(G[R_C, b], G[R_C + 1, b], G[R_C + 2, b], G[R_C + 3, b], G[R_C + 4, b],
                                       G[R_C + 5, b], z, zd, th, q, delta + G[R_DB, b],
                                       G[R_W, b])
            G[rk, b] = d0
            G[rk + 1, b] = d1
            G[rk + 2, b] = d2
            G[rk + 3, b] = d3
            G[rk + 4, b] = servo_rate(delta, u, G[R_TAU, b], G[R_RL, b], G[R_PL, b])
            g0, g1 = gyro_rhs(q, g_state, g_rate, G[R_WN2, b], G[R_TZW, b])
            G[rk + 5, b] = g_on * g0
            G[rk + 6, b] = g_on * g1
            G[rk + 7, b] = 0.0
    # The controller's states: ẋk = Ak xk + Bk y.
    for m in range(nk):
        for b in range(BLOCK):
            KK[m, b] = 0.0
        for l in range(nk):
            aml = inp.cA[ia, m, l]
            for b in range(BLOCK):
                KK[m, b] += aml * YK[l, b]
        for j in range(ny):
            bmj = inp.cB[ia, m, j]
            for b in range(BLOCK):
                KK[m, b] += bmj * G[R_M + j, b]


@njit(cache=True, inline="always", error_model="numpy")
def _stage_inputs(inp, i, a, last, G, per_flight_gain):
    """The disturbance (and a time-varying gain) at stage i into the work array.
    The disturbance is given every ``dist_every`` stages, linear in between
    (every stage: w = d[i] + 0 (d[i+1] - d[i]) = d[i] exactly)."""
    _sampled_into(G, R_W, inp.dist, inp.dist_every, i, a, last)
    for j in range(2):
        for b in range(BLOCK):
            G[R_W + j, b] = G[R_W + j, b] * G[R_DS + j, b]
    if inp.cD.shape[0] > 1 and not per_flight_gain:
        for j in range(inp.cD.shape[1]):
            dj = inp.cD[i, j, 0]
            for b in range(BLOCK):
                G[R_D + j, b] = dj


@njit(cache=True, error_model="numpy")
def _fly_block(inp, a, nb, summary, hist):
    nonlinear = inp.form == 2
    body = inp.form == 0 or nonlinear  # the nonlinear plant's first states are the body form's
    nx = NX_NONLINEAR if nonlinear else NX  # the linear forms touch only their own rows
    nk = inp.cA.shape[1]
    ny = inp.cD.shape[1]
    dt, t0 = inp.dt, inp.t0
    last = inp.factors.shape[1] - 1  # flights past the batch's end pad the block (copies of the last one)
    G = np.zeros((N_ROWS, BLOCK))
    XK = np.zeros((nk, BLOCK))
    YK = np.zeros((nk, BLOCK))
    KK1 = np.zeros((nk, BLOCK))
    KK2 = np.zeros((nk, BLOCK))
    KK3 = np.zeros((nk, BLOCK))
    KK4 = np.zeros((nk, BLOCK))
    for b in range(BLOCK):
        n = min(a + b, last)
        G[R_TAU, b] = inp.tau[n]
        G[R_RL, b] = inp.rate_limit[n]
        G[R_PL, b] = inp.position_limit[n]
        G[R_WN2, b] = inp.wn2[n]
        G[R_TZW, b] = inp.two_zeta_wn[n]
        G[R_DB, b] = inp.delta_bias[n]
        for j in range(inp.factors.shape[0]):
            G[R_F + j, b] = inp.factors[j, n]
            G[R_O + j, b] = inp.offsets[j, n]
        G[R_DS, b] = inp.dist_scale[n, 0]
        G[R_DS + 1, b] = inp.dist_scale[n, 1]
        if nonlinear:
            for j in range(4):
                G[R_WP + j, b] = inp.wind_params[j, n]
            for j in range(3):
                G[R_X + 8 + j, b] = inp.plant0[j]
        G[R_ALIVE, b] = 1.0
        G[R_LOST, b] = np.nan
        G[R_DIV, b] = np.nan
    per_flight_gain = inp.cD.shape[2] > 1
    for j in range(ny):
        for b in range(BLOCK):
            G[R_D + j, b] = inp.cD[0, j, min(a + b, last) if per_flight_gain else 0]
    i_delta = 3 if body else 4
    if body and inp.use_gyro:
        for b in range(BLOCK):
            G[R_X + 4, b] = inp.ref[0, 0]  # the gyro at rest on the initial command

    n_alive = nb
    limit = inp.divergence_limit
    for k in range(inp.n_steps + 1):
        i = 2 * k
        t = t0 + k * dt
        # Observe the state at the step boundary (K1 = f(x) serves the first stage too).
        _stage_inputs(inp, i, a, last, G, per_flight_gain)
        # h = 0 on the state itself: f(x) exactly (x + 0 x = x for finite x).
        _derivatives(inp, i, a, last, R_X, 0.0, R_K1, G, XK, XK, YK, KK1)
        V = inp.speed[i]
        inv_v = 1.0 / V if (V > 1.0 and not nonlinear) else 0.0  # the nonlinear α is its own (below)
        qbar = inp.qbar[i] if inp.qbar[i] > 0.0 else 0.0  # NaN (unknown) counts as 0; the summary says NaN
        ro = 1 if body else 3  # rate error row
        rp = 0 if body else 2  # pitch error row
        rv = 2 if body else 1  # normal velocity row
        after_start = 1.0 if k > 0 else 0.0  # the integrals start after the first sample
        for b in range(BLOCK):
            live = G[R_ALIVE, b]
            counted = live * after_start
            rate_err = G[R_X + ro, b]
            pitch_err = G[R_X + rp, b]
            vn = abs(G[R_X + rv, b])
            ddot = G[R_K1 + i_delta, b]
            G[R_PE, b] = _sel_max(G[R_PE, b], live * abs(rate_err))
            G[R_PP, b] = _sel_max(G[R_PP, b], live * abs(pitch_err))
            G[R_PD, b] = _sel_max(G[R_PD, b], live * abs(G[R_X + i_delta, b]))
            G[R_PDD, b] = _sel_max(G[R_PDD, b], live * abs(ddot))
            G[R_PVN, b] = _sel_max(G[R_PVN, b], live * vn)
            G[R_PA, b] = _sel_max(G[R_PA, b], live * vn * inv_v)
            G[R_PQA, b] = _sel_max(G[R_PQA, b], live * vn * inv_v * qbar)
            e2 = rate_err * rate_err
            G[R_SE2, b] += counted * (0.5 * (e2 + G[R_E2P, b]) * dt)
            G[R_TL, b] += counted * dt if abs(ddot) >= G[R_RL, b] * (1.0 - 1e-9) else 0.0
            G[R_E2P, b] = e2
            first_loss = (live > 0.0) & (abs(pitch_err) > inp.loss_limit) & math.isnan(G[R_LOST, b])
            G[R_LOST, b] = t if first_loss else G[R_LOST, b]
        if nonlinear:  # the air-relative α, q̄ and load factor of the plant's last evaluation (K1, this step)
            for b in range(BLOCK):
                live = G[R_ALIVE, b]
                alpha_abs = abs(G[R_AUX, b]) if G[R_AUX + 2, b] >= ALPHA_MIN_AIRSPEED_M_S else 0.0
                G[R_PA, b] = _sel_max(G[R_PA, b], live * alpha_abs)
                G[R_PQA, b] = _sel_max(G[R_PQA, b], live * alpha_abs * G[R_AUX + 1, b])
                G[R_PNZ, b] = _sel_max(G[R_PNZ, b], live * abs(G[R_AUX + 3, b]))
        if k % inp.every == 0:
            r = k // inp.every
            for b in range(min(nb, inp.n_record - a)):
                if G[R_ALIVE, b] != 0.0:
                    _record(inp, hist, a + b, r, i, body, G, b, i_delta, V)
        if k == inp.n_steps or n_alive == 0:
            break
        _stage_inputs(inp, i + 1, a, last, G, per_flight_gain)
        _derivatives(inp, i + 1, a, last, R_K1, 0.5 * dt, R_K2, G, XK, KK1, YK, KK2)
        _derivatives(inp, i + 1, a, last, R_K2, 0.5 * dt, R_K3, G, XK, KK2, YK, KK3)
        _stage_inputs(inp, i + 2, a, last, G, per_flight_gain)
        _derivatives(inp, i + 2, a, last, R_K3, dt, R_K4, G, XK, KK3, YK, KK4)
        for s in range(nx):
            for b in range(BLOCK):
                G[R_X + s, b] += dt / 6.0 * (G[R_K1 + s, b] + 2.0 * G[R_K2 + s, b] + 2.0 * G[R_K3 + s, b]
                                             + G[R_K4 + s, b])
        for m in range(nk):
            for b in range(BLOCK):
                XK[m, b] += dt / 6.0 * (KK1[m, b] + 2.0 * KK2[m, b] + 2.0 * KK3[m, b] + KK4[m, b])
        for b in range(BLOCK):
            lim = G[R_PL, b]
            d = G[R_X + i_delta, b]
            G[R_X + i_delta, b] = lim if d > lim else (-lim if d < -lim else d)
        # A diverging loop (a gain that does not stabilise the vehicle at this
        # time) is stopped and flagged, not integrated into inf/NaN.
        for b in range(BLOCK):
            G[R_BAD, b] = 0.0
        for s in range(nx):
            for b in range(BLOCK):
                G[R_BAD, b] = G[R_BAD, b] if abs(G[R_X + s, b]) < limit else 1.0  # NaN is out of bounds too
        for m in range(nk):
            for b in range(BLOCK):
                G[R_BAD, b] = G[R_BAD, b] if abs(XK[m, b]) < limit else 1.0
        if nonlinear:  # the ground: a flight below it has ended (reported as its divergence time)
            for b in range(BLOCK):
                G[R_BAD, b] = G[R_BAD, b] if G[R_X + 10, b] > -1.0 else 1.0
        n_bad = 0.0
        for b in range(nb):
            n_bad += G[R_BAD, b] * G[R_ALIVE, b]
        if n_bad > 0.0:
            for b in range(nb):
                if G[R_BAD, b] * G[R_ALIVE, b] > 0.0:
                    G[R_DIV, b] = t0 + (k + 1) * dt
                    G[R_ALIVE, b] = 0.0
                    n_alive -= 1
                    for s in range(nx):
                        G[R_X + s, b] = 0.0
                    for m in range(nk):
                        XK[m, b] = 0.0
    for b in range(nb):
        n = a + b
        summary[n, S_INTEGRAL_E2] = G[R_SE2, b]
        summary[n, S_PEAK_E] = G[R_PE, b]
        summary[n, S_PEAK_PITCH] = G[R_PP, b]
        summary[n, S_PEAK_DELTA] = G[R_PD, b]
        summary[n, S_PEAK_DELTA_RATE] = G[R_PDD, b]
        summary[n, S_T_LIMIT] = G[R_TL, b]
        summary[n, S_DIVERGED] = G[R_DIV, b]
        summary[n, S_LOST] = G[R_LOST, b]
        summary[n, S_PEAK_VN] = G[R_PVN, b]
        summary[n, S_PEAK_ALPHA] = G[R_PA, b] if (nonlinear or not math.isnan(inp.speed[0])) else np.nan
        known = nonlinear or not (math.isnan(inp.speed[0]) or math.isnan(inp.qbar[0]))
        summary[n, S_PEAK_QA] = G[R_PQA, b] if known else np.nan
        summary[n, S_PEAK_LOAD] = G[R_PNZ, b] if nonlinear else np.nan
        div = G[R_DIV, b]
        summary[n, S_FLOWN] = (div - t0) if not math.isnan(div) else inp.n_steps * dt


@njit(cache=True, error_model="numpy")
def _record(inp, hist, n, r, i, body, G, b, i_delta, V):
    X = G[R_X:R_X + NX_NONLINEAR]
    hist[n, r, H_DELTA_C] = G[R_U, b]
    hist[n, r, H_DELTA] = X[i_delta, b]
    hist[n, r, H_DELTA_DOT] = G[R_K1 + i_delta, b]
    if body:
        qc = inp.ref[0, i]
        hist[n, r, H_THETA] = inp.theta_c[i] - X[0, b]
        hist[n, r, H_THETA_C] = inp.theta_c[i]
        hist[n, r, H_Q] = qc - X[1, b]
        hist[n, r, H_QC] = qc
        hist[n, r, H_QM] = X[4, b] if inp.use_gyro else qc - X[1, b]
        hist[n, r, H_E] = X[1, b]
        hist[n, r, H_INT_E] = X[0, b]
        hist[n, r, H_VZ] = X[2, b]
        hist[n, r, H_W1] = G[R_W, b]
        hist[n, r, H_W2] = G[R_W + 1, b]
        if inp.form == 2:
            hist[n, r, H_ALPHA] = G[R_AUX, b]
            hist[n, r, H_U] = X[8, b]
            hist[n, r, H_DOWNRANGE] = X[9, b]
            hist[n, r, H_ALTITUDE] = X[10, b]
            hist[n, r, H_QBAR] = G[R_AUX + 1, b]
            hist[n, r, H_LOAD] = G[R_AUX + 3, b]
            hist[n, r, H_MACH] = G[R_AUX + 4, b]
        else:
            hist[n, r, H_ALPHA] = X[2, b] / V if V > 1.0 else (0.0 if not math.isnan(V) else np.nan)
    else:
        hist[n, r, H_Z] = X[0, b]
        hist[n, r, H_ZDOT] = X[1, b]
        hist[n, r, H_THETA] = X[2, b]
        hist[n, r, H_Q] = X[3, b]
        hist[n, r, H_QM] = X[5, b] if inp.use_gyro else X[3, b]
        hist[n, r, H_ALPHA_W] = G[R_W, b]


@contextmanager
def _slp_vectorizer():
    """LLVM's SLP vectorizer on while the kernel compiles. numba leaves it
    off by default; the kernel's inner loops run over a fixed BLOCK of
    flights, which the compiler unrolls, and only the SLP vectorizer turns
    that straight-line code into SIMD (about 3x the flight rate here). The
    flag is read when a function is compiled and restored at once, so no other
    numba code of the process is affected; a kernel loaded from numba's cache
    is not recompiled."""
    before = _numba_config.SLP_VECTORIZE
    _numba_config.SLP_VECTORIZE = 1
    try:
        yield
    finally:
        _numba_config.SLP_VECTORIZE = before


def run(inp: KernelInputs, summary: np.ndarray, hist: np.ndarray) -> None:
    """Fly every flight of ``inp`` (see :func:`fly`), compiling with the SLP
    vectorizer on if the kernel is not in the cache yet."""
    with _slp_vectorizer():
        fly(inp, summary, hist)


@njit(cache=True, parallel=True, error_model="numpy")
def fly(inp, summary, hist):
    """Fly every flight of ``inp``; ``summary`` (N, len(SUMMARY)) and ``hist``
    (n_record, n_rec, len(HISTORY)) are filled in place."""
    N = inp.factors.shape[1]
    n_blocks = (N + BLOCK - 1) // BLOCK
    for blk in prange(n_blocks):
        a = blk * BLOCK
        _fly_block(inp, a, min(BLOCK, N - a), summary, hist)


def flops_per_step(form: int, n_controller_states: int, gyro: bool = True, offsets: bool = False) -> dict:
    """Floating-point operations the kernel performs per flight per RK4 step,
    counted from the code above (an add, subtract, multiply, divide, negation,
    comparison or absolute value is one operation; loads, stores and the
    selects that replace branches are not counted). Returns the breakdown.

    Per right-hand-side evaluation (four per step): the coefficient factors
    (7 body / 6 drift multiplies; with offsets two more operations each), the disturbance scaling (2), the
    measurement and the command (body: 1 + 6; drift: 8), the plant equation
    (body Eq. 11: 22; drift: 14, with its division by V), the servo law
    (subtract, divide, four comparisons, two negations: 8), the gyro (5); and
    the controller: Ck xk (2 nk) and ẋk = Ak xk + Bk y (2 nk (nk + ny)).
    Per step: three RK4 stage points (2 per state), the update (7 per state),
    the position clamp (2), the divergence test (2 per state) and the
    on-the-fly summary (about 35: peaks, the trapezoidal ∫e², the time on the
    rate limit, the loss-of-control test).
    """
    body = form == 0
    nk = int(n_controller_states)
    ny = 3 if body else 4
    ns = 8 + nk
    rhs = {
        "coefficients": (3 if offsets else 1) * (7 if body else 6),
        "disturbance": 2,
        "measurement_and_command": 7 if body else 8,
        "plant": 22 if body else 14,
        "servo": 8,
        "gyro": 5 if gyro else 0,
        "controller": 2 * nk + 2 * nk * (nk + ny),
    }
    per_rhs = sum(rhs.values())
    step = {
        "right_hand_sides": 4 * per_rhs,
        "stage_points": 3 * 2 * ns,
        "update": 7 * ns,
        "clamp": 2,
        "divergence_test": 2 * ns,
        "summary": 35,
    }
    return {"per_rhs": rhs, "per_step": step, "total": sum(step.values())}
