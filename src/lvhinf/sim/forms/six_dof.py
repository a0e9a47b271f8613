"""The six-degree-of-freedom vehicle as a kernel form: the rigid body of
:func:`lvhinf.sim.six_dof.rigid_body_rhs` (paper Eq. 5 with gravity, the
quaternion attitude, thrust-vector control of the three axes through the
two nozzles) and the three autopilot loops, each with its own servo, rate
gyro and integrator, batched like every other form.

Loop states (25): the rigid body ``u, v, w, p, q, r, quat (4), X, Y, h``,
then the three deflections ``δ_pitch, δ_yaw, δ_roll`` (consecutive: the
kernel's three commands), the three gyro outputs and their rates, and the
three integrals of the measured rate errors. The controllers see

    pitch  int_e_m, e_m = qc - q_m, vz = w
    yaw    int_e_m_yaw, e_m_yaw = 0 - (-r)_m, vz_yaw = v   (the mirrored rate r' = -r)
    roll   int_ep_m, ep_m = 0 - p_m

and give the three commands; :func:`channel_controllers` packs one
controller per channel (any type) into the kernel's block-diagonal
controller. The common figures are the pitch channel's (rate error qc - q,
pitch error θc - θ, normal velocity w, δ = δ_pitch); the loss of control is
the larger of the pitch error and the yaw angle passing 10°. The form's own
figures: yaw and roll angles and rates, the yaw and roll deflections,
sideslip, total incidence and q̄ times it, crossrange, the quaternion's norm
error.

Wind: a horizontal wind of speed ``s W_profile(h) + gust(t)`` towards the
azimuth χ from downrange (per flight: s, χ and the gust), and the paper's
w1, w2 on the pitch rows. Misalignments: the pitch one is the common
per-flight bias; the yaw and the roll (differential) ones are the form's.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from lvhinf._jit import compiled, inlined
from lvhinf.errors import InputError
from lvhinf.sim.columns import S_PEAK_ALPHA, S_PEAK_LOAD, S_PEAK_QA, SUMMARY
from lvhinf.sim.forms import BLOCK, R_ALIVE, R_BAD, R_DB, R_PA, R_PL, R_PQA, R_RL, R_TAU, R_TZW, R_W, R_WN2, \
    KernelForm, PackedController, Prepared, command, layout, register_form, sampled_into, sel_max
from lvhinf.sim.forms.nonlinear import ALPHA_MIN_AIRSPEED_M_S, ROWS_NOTE
from lvhinf.vehicle.actuators import gyro_rhs, servo_rate
from lvhinf.vehicle.disturbances import jet_stream_speed
from lvhinf.vehicle.nonlinear import MACH_STEP, ROWS
from lvhinf.vehicle.rigid_body import altitude, euler_angles, ground_track, initial_quaternion, rigid_body_rhs

__all__ = ["SIX_DOF_FORM", "SixDofInputs", "MEASUREMENTS", "CHANNEL_MEASUREMENTS", "STATES", "HISTORIES",
           "channel_controllers"]

SixDofInputs = namedtuple("SixDofInputs", [
    "plant0",  # (13,): the rigid-body state at t0 (u, v, w, p, q, r, quat, X, Y, h)
    "geometry",  # (6,): S, d, x_gimbal, nozzle offset r_n, roll radius of gyration squared, C_lp
    "earth",  # (4,): 1/R (0: flat) and the Earth's rotation in the launch frame (rad/s)
    "atm", "atm_step", "aero", "mach_step",  # as the nonlinear form's
    "wind_params",  # (5, N or 1): scale x peak speed (m/s), peak altitude (m), cos χ, sin χ, altitude shift (m)
    "gust",  # (TW, MG, 2), MG = 1 or N: the gust along the wind (channel 0; channel 1 unused)
    "bias",  # (2, N or 1): the yaw and the roll (differential) misalignment (rad)
    "roll",  # (2, N or 1): factors on the roll radius of gyration squared and on C_lp
])

RIGID = ("u", "v", "w", "p", "q", "r", "q0", "q1", "q2", "q3", "x", "y", "h")
STATES = RIGID + ("delta_pitch", "delta_yaw", "delta_roll", "rate_m_pitch", "rate_m_yaw", "rate_m_roll",
                  "rate_m_dot_pitch", "rate_m_dot_yaw", "rate_m_dot_roll", "int_e_m_pitch", "int_e_m_yaw",
                  "int_e_m_roll")
_D, _GM, _GD, _IE = 13, 16, 19, 22  # first δ, gyro output, gyro rate, integral
CHANNEL_MEASUREMENTS = (("int_e_m", "e_m", "vz"), ("int_e_m_yaw", "e_m_yaw", "vz_yaw"), ("int_ep_m", "ep_m"))
#: What each channel's own controller calls them (the pitch loop's names on
#: pitch and yaw, :data:`lvhinf.control.channels.ROLL_MEASUREMENTS` on roll).
LOCAL_MEASUREMENTS = (("int_e_m", "e_m", "vz"), ("int_e_m", "e_m", "vz"), ("int_ep_m", "ep_m"))
MEASUREMENTS = CHANNEL_MEASUREMENTS[0] + CHANNEL_MEASUREMENTS[1] + CHANNEL_MEASUREMENTS[2]
#: The figures the common summary reads (rows the stage fills at each step's first evaluation).
FIGURES = ("rate_error", "pitch_error", "attitude_error")
_UNITS = {"theta": "rad", "psi": "rad", "phi": "rad", "p": "rad/s", "q": "rad/s", "r": "rad/s",
          "q_c": "rad/s", "e_pitch": "rad/s", "pitch_error": "rad", "delta_pitch": "rad", "delta_yaw": "rad", "delta_roll": "rad",
          "alpha": "rad", "beta": "rad", "qbar": "Pa", "u": "m/s", "v": "m/s", "w": "m/s", "downrange": "m",
          "crossrange": "m", "altitude": "m", "mach": "1", "load_factor": "g", "side_load_factor": "g",
          "quaternion_norm_error": "1", "airspeed": "m/s", "theta_c": "rad", "delta_c_pitch": "rad",
          "delta_c_yaw": "rad", "delta_c_roll": "rad", "delta_dot_pitch": "rad/s"}
HISTORIES = dict(_UNITS)
_H = {name: k for k, name in enumerate(HISTORIES)}
(H_THETA, H_PSI, H_PHI, H_P, H_Q, H_R, H_QC, H_EP, H_PE, H_DP, H_DY, H_DR, H_ALPHA, H_BETA, H_QBAR, H_U, H_V, H_W,
 H_X, H_Y, H_H, H_MACH, H_NZ, H_NY, H_QN, H_VA, H_THC, H_DCP, H_DCY, H_DCR, H_DDP) = range(len(HISTORIES))
#: The form's own summary columns (units in the names).
SUMMARY_EXTRA = {"peak_yaw_deg": "deg", "peak_roll_deg": "deg", "peak_yaw_rate_deg_s": "deg/s",
                 "peak_roll_rate_deg_s": "deg/s", "peak_delta_yaw_deg": "deg", "peak_delta_roll_deg": "deg",
                 "peak_beta_deg": "deg", "peak_total_alpha_deg": "deg", "peak_qbar_total_alpha_pa_deg": "Pa deg",
                 "peak_crossrange_m": "m", "quaternion_norm_error": "1"}
# The form's own rows (from AUX): wind parameters (5), the gust at the stage
# (2), the yaw and roll biases (2), the last evaluation's α, β, q̄, Mach,
# n_z, n_y, V_a, altitude (8), the running peaks of the extra columns (11)
# and of the load factor (1), the roll factors (2).
A_WP, A_GW, A_BIAS, A_OUT, A_PEAK, A_PNZ, A_ROLL = 0, 5, 7, 9, 17, 28, 29
N_AUX = 31
_DEG = 180.0 / math.pi


# Each channel's measurement rows (from M): ∫e_m, e_m and (pitch, yaw) vz.
_INT_ROWS = (0, 3, 6)
_E_ROWS = (1, 4, 7)


@compiled
def _stage(p, inp, i, a, last, rin, h, rk, G, g_on, g_off):
    """One stage for every flight of the block: the three loops' measurements,
    commands, servos, gyros and integrators, then the rigid body (one flight
    at a time: its transcendental functions do not vectorise)."""
    L = layout(p)
    X, C, AUX, FIG, M = L.X, L.C, L.AUX, L.FIG, L.M
    sampled_into(G, AUX + A_GW, p.gust, inp.dist_every, i, a, last)
    qc = inp.ref[0, i]
    y = np.empty(13)
    out = np.empty(13)
    aux = np.empty(8)
    wind = np.empty(3)
    rows = np.empty(len(ROWS))
    geometry = p.geometry.copy()
    curvature = p.earth[0]
    t = inp.t0 + 0.5 * inp.dt * i
    first = h == 0.0  # the step's first evaluation: the common figures read its values
    for b in range(BLOCK):
        for s in range(13):
            y[s] = G[X + s, b] + h * G[rin + s, b]
        rates = (y[4], -y[5], y[3])  # pitch q, yaw r' = -r, roll p
        commands = (qc, 0.0, 0.0)
        for c in range(3):
            rate_m = G[X + _GM + c, b] + h * G[rin + _GM + c, b]
            G[M + _INT_ROWS[c], b] = G[X + _IE + c, b] + h * G[rin + _IE + c, b]
            G[M + _E_ROWS[c], b] = commands[c] - (g_on * rate_m + g_off * rates[c])
        G[M + 2, b] = y[2]  # the pitch loop's vz: w
        G[M + 5, b] = y[1]  # the yaw loop's: v
        for c in range(3):
            u = command(G, L, b, c)
            G[L.U + c, b] = u
            delta = G[X + _D + c, b] + h * G[rin + _D + c, b]
            rate_m = G[X + _GM + c, b] + h * G[rin + _GM + c, b]
            rate_md = G[X + _GD + c, b] + h * G[rin + _GD + c, b]
            G[rk + _D + c, b] = servo_rate(delta, u, G[R_TAU, b], G[R_RL, b], G[R_PL, b])
            g0, g1 = gyro_rhs(rates[c], rate_m, rate_md, G[R_WN2, b], G[R_TZW, b])
            G[rk + _GM + c, b] = g_on * g0
            G[rk + _GD + c, b] = g_on * g1
            G[rk + _IE + c, b] = G[M + _E_ROWS[c], b]
        speed = jet_stream_speed(altitude(y, curvature) - G[AUX + A_WP + 4, b], G[AUX + A_WP, b],
                                 G[AUX + A_WP + 1, b]) \
            + G[AUX + A_GW, b]
        wind[0] = speed * G[AUX + A_WP + 2, b]
        wind[1] = speed * G[AUX + A_WP + 3, b]
        wind[2] = 0.0
        for j in range(len(ROWS)):
            rows[j] = G[C + j, b]
        d_pitch = G[X + _D, b] + h * G[rin + _D, b] + G[R_DB, b]
        d_yaw = G[X + _D + 1, b] + h * G[rin + _D + 1, b] + G[AUX + A_BIAS, b]
        d_roll = G[X + _D + 2, b] + h * G[rin + _D + 2, b] + G[AUX + A_BIAS + 1, b]
        geometry[4] = p.geometry[4] * G[AUX + A_ROLL, b]
        geometry[5] = p.geometry[5] * G[AUX + A_ROLL + 1, b]
        rigid_body_rhs(rows, geometry, p.earth, p.atm, p.atm_step, p.aero, p.mach_step, t, y, d_pitch, d_yaw,
                       d_roll, wind, G[R_W, b], G[R_W + 1, b], out, aux)
        for s in range(13):
            G[rk + s, b] = out[s]
        if first:
            for j in range(8):
                G[AUX + A_OUT + j, b] = aux[j]
            theta, psi, _ = euler_angles(y[6], y[7], y[8], y[9])
            G[FIG, b] = qc - y[4]
            G[FIG + 1, b] = inp.theta_c[i] - theta
            G[FIG + 2, b] = max(abs(inp.theta_c[i] - theta), abs(psi))


@compiled
def _start(p, inp, a, last, G):
    L = layout(p)
    one_w = p.wind_params.shape[1] == 1
    one_b = p.bias.shape[1] == 1
    one_r = p.roll.shape[1] == 1
    for b in range(BLOCK):
        n = min(a + b, last)
        for j in range(5):
            G[L.AUX + A_WP + j, b] = p.wind_params[j, 0 if one_w else n]
        for j in range(2):
            G[L.AUX + A_BIAS + j, b] = p.bias[j, 0 if one_b else n]
            G[L.AUX + A_ROLL + j, b] = p.roll[j, 0 if one_r else n]
        for s in range(13):
            G[L.X + s, b] = p.plant0[s]
        G[L.X + _GM, b] = inp.ref[0, 0]  # the pitch gyro at rest on the initial command


@compiled
def _observe(p, inp, i, k, G):
    """The form's running peaks at each step (values of its first evaluation)."""
    L = layout(p)
    X, AUX, PK = L.X, L.AUX, L.AUX + A_PEAK
    for b in range(BLOCK):
        live = G[R_ALIVE, b]
        theta, psi, phi = euler_angles(G[X + 6, b], G[X + 7, b], G[X + 8, b], G[X + 9, b])
        alpha, beta, qbar = G[AUX + A_OUT, b], G[AUX + A_OUT + 1, b], G[AUX + A_OUT + 2, b]
        calm = G[AUX + A_OUT + 6, b] >= ALPHA_MIN_AIRSPEED_M_S
        total = math.hypot(alpha, beta)
        qn = math.sqrt(G[X + 6, b] ** 2 + G[X + 7, b] ** 2 + G[X + 8, b] ** 2 + G[X + 9, b] ** 2) - 1.0
        values = (abs(psi), abs(phi), abs(G[X + 5, b]), abs(G[X + 3, b]), abs(G[X + _D + 1, b]),
                  abs(G[X + _D + 2, b]), abs(beta) if calm else 0.0, total if calm else 0.0, qbar * total,
                  abs(ground_track(G[X:X + 13, b], p.earth[0])[1]), abs(qn))
        for j in range(11):
            G[PK + j, b] = sel_max(G[PK + j, b], live * values[j])
        alpha_abs = abs(alpha) if calm else 0.0
        G[R_PA, b] = sel_max(G[R_PA, b], live * alpha_abs)
        G[R_PQA, b] = sel_max(G[R_PQA, b], live * alpha_abs * qbar)
        G[AUX + A_PNZ, b] = sel_max(G[AUX + A_PNZ, b], live * abs(G[AUX + A_OUT + 4, b]))


@inlined
def _bad(p, inp, a, last, G):
    L = layout(p)
    for b in range(BLOCK):
        # Below the ground (or NaN): the flight has ended.
        G[R_BAD, b] = G[R_BAD, b] if altitude(G[L.X:L.X + 13, b], p.earth[0]) > -1.0 else 1.0


@compiled
def _record(p, inp, hist, n, r, i, G, b):
    L = layout(p)
    X, AUX = L.X, L.AUX
    theta, psi, phi = euler_angles(G[X + 6, b], G[X + 7, b], G[X + 8, b], G[X + 9, b])
    qc = inp.ref[0, i]
    hist[n, r, H_THETA] = theta
    hist[n, r, H_PSI] = psi
    hist[n, r, H_PHI] = phi
    hist[n, r, H_P] = G[X + 3, b]
    hist[n, r, H_Q] = G[X + 4, b]
    hist[n, r, H_R] = G[X + 5, b]
    hist[n, r, H_QC] = qc
    hist[n, r, H_EP] = qc - G[X + 4, b]
    hist[n, r, H_PE] = inp.theta_c[i] - theta
    hist[n, r, H_DP] = G[X + _D, b]
    hist[n, r, H_DY] = G[X + _D + 1, b]
    hist[n, r, H_DR] = G[X + _D + 2, b]
    hist[n, r, H_ALPHA] = G[AUX + A_OUT, b]
    hist[n, r, H_BETA] = G[AUX + A_OUT + 1, b]
    hist[n, r, H_QBAR] = G[AUX + A_OUT + 2, b]
    hist[n, r, H_U] = G[X, b]
    hist[n, r, H_V] = G[X + 1, b]
    hist[n, r, H_W] = G[X + 2, b]
    hist[n, r, H_X], hist[n, r, H_Y] = ground_track(G[X:X + 13, b], p.earth[0])
    hist[n, r, H_H] = altitude(G[X:X + 13, b], p.earth[0])
    hist[n, r, H_MACH] = G[AUX + A_OUT + 3, b]
    hist[n, r, H_NZ] = G[AUX + A_OUT + 4, b]
    hist[n, r, H_NY] = G[AUX + A_OUT + 5, b]
    hist[n, r, H_QN] = math.sqrt(G[X + 6, b] ** 2 + G[X + 7, b] ** 2 + G[X + 8, b] ** 2 + G[X + 9, b] ** 2) - 1.0
    hist[n, r, H_VA] = G[AUX + A_OUT + 6, b]
    hist[n, r, H_THC] = inp.theta_c[i]
    hist[n, r, H_DCP] = G[L.U, b]
    hist[n, r, H_DCY] = G[L.U + 1, b]
    hist[n, r, H_DCR] = G[L.U + 2, b]
    hist[n, r, H_DDP] = G[L.K1 + _D, b]


@compiled
def _finish(p, inp, G, b, summary, n):
    L = layout(p)
    PK = L.AUX + A_PEAK
    summary[n, S_PEAK_ALPHA] = G[R_PA, b]
    summary[n, S_PEAK_QA] = G[R_PQA, b]
    summary[n, S_PEAK_LOAD] = G[L.AUX + A_PNZ, b]
    base = len(SUMMARY)
    for j in range(11):
        # Angles (and q̄ times the total incidence) in degrees, as the names say; crossrange and norm error as they are.
        summary[n, base + j] = G[PK + j, b] * (_DEG if j < 9 else 1.0)


def _plain(a) -> np.ndarray:
    return np.require(a, dtype=np.float64, requirements=("C", "A", "W"))


def _accepts(vehicle) -> bool:
    from lvhinf.sim.six_dof import SixDofVehicle

    return isinstance(vehicle, SixDofVehicle)


def _prepare(vehicle, *, program, disturbance, config, tg, stride, wind):
    """The 6-DOF vehicle's loop (its nonlinear vehicle's table, program and
    rows), its winds (:class:`~lvhinf.sim.six_dof.CrossWinds`) and biases."""
    from lvhinf.sim.forms.body import pitch_stage
    from lvhinf.sim.six_dof import six_dof_winds

    nl = vehicle.vehicle
    loop, stage = pitch_stage(nl, program, disturbance, config, tg, stride)
    winds = six_dof_winds(wind, tg[::stride] if stride > 1 else tg)
    data = nl.data
    geom = np.array([data.area_m2, data.diameter_m, data.x_gimbal_m, data.nozzle_offset_m,
                     data.roll_gyration_m ** 2, data.clp])
    step, atm = nl.atmosphere
    u0, _, q0, th0, h0 = nl.nominal_state(tg[0])
    x0 = float(np.interp(tg[0], nl.flight.t, nl.downrange))
    earth = nl.earth_parameters
    plant0 = np.zeros(13)
    plant0[0], plant0[4] = u0, q0
    plant0[6:10] = initial_quaternion(th0)
    if earth[0] == 0.0:
        plant0[10], plant0[12] = x0, h0
    else:  # the pitch plane's arc x0 at altitude h0 (as the 3-DOF plant's x, h)
        radius = 1.0 / earth[0]
        plant0[10] = (radius + h0) * math.sin(x0 / radius)
        plant0[12] = (radius + h0) * math.cos(x0 / radius) - radius
    yaw, roll = (np.atleast_1d(np.asarray(v, float)) for v in (vehicle.yaw_misalignment_rad,
                                                                 vehicle.roll_misalignment_rad))
    n = max(yaw.size, roll.size)
    if yaw.size not in (1, n) or roll.size not in (1, n):
        raise InputError(f"the yaw ({yaw.size}) and roll ({roll.size}) misalignments are for different numbers "
                         "of flights")
    bias = np.stack([np.broadcast_to(yaw, (n,)), np.broadcast_to(roll, (n,))])
    kx, clp = (np.atleast_1d(np.asarray(v, float)) for v in (vehicle.roll_inertia_factor,
                                                              vehicle.roll_damping_factor))
    nr = max(kx.size, clp.size)
    roll_factors = np.stack([np.broadcast_to(kx, (nr,)), np.broadcast_to(clp, (nr,))])
    sizes = {winds.n_flights, None if n == 1 else n, None if nr == 1 else nr} - {None}
    if len(sizes) > 1:
        raise InputError(f"the 6-DOF winds ({winds.n_flights}), misalignments ({n}) and roll factors ({nr}) are for "
                         "different numbers of flights")
    inputs = SixDofInputs(plant0=plant0, geometry=geom, earth=_plain(earth), atm=_plain(atm), atm_step=float(step), aero=_plain(nl.aero),
                          mach_step=float(MACH_STEP), wind_params=_plain(winds.parameters()),
                          gust=_plain(winds.time_part), bias=_plain(bias), roll=_plain(roll_factors))
    from lvhinf.vehicle.nonlinear import check_nonlinear_dispersion, nonlinear_basis

    return Prepared(loop=loop, stage=stage, inputs=inputs, n_flights=next(iter(sizes), None),
                    offset_basis=nonlinear_basis(tg), check_dispersion=check_nonlinear_dispersion,
                    dispersion_note=ROWS_NOTE,
                    jumps_s=nl.jumps_s, coefficients_at=nl.rows)


def channel_controllers(controllers, tg: np.ndarray) -> PackedController:
    """One controller per channel, (pitch, yaw, roll), each on its own
    measurements (any type: static, scheduled, dynamic, or a per-flight batch
    of static gains), as the kernel's one controller of three commands:
    block-diagonal states, each channel's measurements in its columns of the
    6-DOF measurement vector."""
    from lvhinf.control.controllers import as_controller

    if isinstance(controllers, (str, bytes)) or not (isinstance(controllers, (tuple, list)) and len(controllers) == 3):
        raise InputError("the 6-DOF vehicle takes three controllers, (pitch, yaw, roll), one per channel; got "
                         f"{type(controllers).__name__}")
    chans = []
    for c, (ctrl, names) in enumerate(zip(controllers, CHANNEL_MEASUREMENTS, strict=True)):
        local = LOCAL_MEASUREMENTS[c]
        k = as_controller(ctrl, measurements=local)
        unknown = [m for m in k.measurements if m not in local]
        if unknown:
            raise InputError(f"the {('pitch', 'yaw', 'roll')[c]} controller {k.name!r} measures "
                             f"{', '.join(unknown)}; the 6-DOF loop measures {', '.join(local)} on that channel")
        chans.append((k, [MEASUREMENTS.index(names[local.index(m)]) for m in k.measurements]))
    sizes = {k.n_flights for k, _ in chans} - {None}
    if len(sizes) > 1:
        raise InputError(f"the channels' per-flight gains are for different numbers of flights ({sorted(sizes)})")
    n_flights = next(iter(sizes), None)
    timed = any(not (k.times is None and k.dk_of_t is None) for k, _ in chans)
    TA = tg.size if timed else 1
    nks = [k.n_states for k, _ in chans]
    nk = sum(nks)
    ny = len(MEASUREMENTS)

    def arrays(N: int):
        cA = np.zeros((TA, nk, nk))
        cB = np.zeros((TA, nk, ny))
        cC = np.zeros((TA, 3, nk))
        cD = np.zeros((TA, 3, ny, 1)) if n_flights is None else np.zeros((1, 3, ny, N))
        base = 0
        for c, (k, cols) in enumerate(chans):
            Ak, Bk, Ck, Dk = k.matrices(tg)
            take = slice(0, TA) if Ak.shape[0] == TA else np.zeros(TA, int)  # a constant law on every stage
            rows = slice(base, base + nks[c])
            cA[:, rows, rows] = Ak[take]
            cB[:, rows, cols] = Bk[take]
            cC[:, c, rows] = Ck[take][:, 0, :]
            if n_flights is None:
                cD[:, c][:, cols, 0] = (Dk[take] if Dk.shape[0] == TA else Dk[np.zeros(TA, int)])[:, 0, :]
            elif k.per_flight:
                cD[0, c][cols, :] = np.broadcast_to(Dk[:, 0, :], (N, len(cols))).T
            else:
                if not (k.times is None and k.dk_of_t is None):
                    raise InputError("a batch of per-flight gains on one channel needs constant laws on the others")
                cD[0, c][cols, :] = Dk[0, 0, :][:, None]
            base += nks[c]
        return cA, cB, cC, cD

    return PackedController("+".join(k.name for k, _ in chans), nk, n_flights, arrays)


SIX_DOF_FORM = register_form(KernelForm(
    name="6dof", inputs=SixDofInputs, states=STATES, coefficients=ROWS, measurements=MEASUREMENTS,
    commands=("delta_c_pitch", "delta_c_yaw", "delta_c_roll"), histories=HISTORIES, stage=_stage,
    prepare=_prepare, accepts=_accepts, delta_state="delta_pitch", rate_error_state="rate_error",
    pitch_error_state="pitch_error", normal_velocity_state="w", loss_state="attitude_error", figures=FIGURES,
    alpha_from_speed=False, aux_rows=N_AUX, summary=SUMMARY_EXTRA, controllers=channel_controllers,
    per_flight_inputs={"wind_params": 1, "gust": 1, "bias": 1, "roll": 1}, start=_start, observe=_observe, bad=_bad,
    record=_record, finish=_finish,
))
