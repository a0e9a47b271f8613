"""Six-degree-of-freedom flight of the reference vehicle with the pitch, yaw
and roll autopilots in the loop (one flight, compiled fixed-step RK4).

Rigid body (paper Eq. 5, written out with gravity; I_y = I_z = I, the pitch
inertia, I_x = m k_x²):

    u̇ = F_x/m - q w + r v + g_x      ṗ = M_x / I_x
    v̇ = F_y/m - r u + p w + g_y      q̇ = (M_y - (I_x - I_z) p r) / I_y - w2
    ẇ = F_z/m - p v + q u + g_z + w1  ṙ = (M_z - (I_y - I_x) p q) / I_z

(the ω × Iω terms are the inertial and gyroscopic coupling), attitude by the
quaternion of the body-to-inertial rotation, q̇uat = ½ quat ⊗ (0, ω), and the
position Ẋ = R v_body in an inertial frame with X downrange, Z up and
Y = Z × X. Body axes: x forward, y right, z down; on the pitch plane the body
y axis is -Y, so the 3-DOF plant (:mod:`lvhinf.vehicle.nonlinear`) is the
special case v = p = r = 0, and the gravity in body axes g_body = Rᵀ(0, 0, -g).

Aerodynamics of the axisymmetric body (crossflow form): air-relative body
velocity (u_a, v_a, w_a) = v_body - Rᵀ W, α = atan2(w_a, u_a), β = atan2(v_a,
u_a), normal forces N_z = q̄ S C_Nα α and N_y = q̄ S C_Nα β at x_cp (F_z = -N_z,
F_y = -N_y, M_y = (x_cg - x_cp) N_z, M_z = -(x_cg - x_cp) N_y), axial force
q̄ S C_A, damping ¼ρV S d² C_mq (q, r) in pitch and yaw and ¼ρV S d² C_lp p in
roll.

Thrust-vector control of all three axes (the mixing): the gimballed thrust
κT is shared by two nozzles at (-(x_gimbal - x_cg), ±r_n, 0), nozzle i
pointing along (cos δz_i cos δy_i, -cos δz_i sin δy_i, -sin δz_i) with

    δz_1 = δ_pitch + δ_roll,   δz_2 = δ_pitch - δ_roll,   δy_1 = δy_2 = δ_yaw.

So δ_pitch is exactly the 3-DOF deflection (Zδ = -κT/m, Mδ = -κT l/I), δ_yaw
acts on the yaw rows with the same coefficients in the mirrored rate r' = -r
(:mod:`lvhinf.control.channels`), and δ_roll makes the roll moment
M_x = (κT/2) r_n (sin δz_2 - sin δz_1) ≈ -κT r_n δ_roll (Mδa = -κT r_n / I_x).
The rest of the thrust, (1 - κ)T, acts on the axis.

Autopilots: three loops, each with its own servo (the paper's, rate-limited)
and rate gyro: pitch tracks qc(t) on (∫e_m, e_m = qc - q_m, vz = w), yaw holds
a zero heading rate on (∫e_m, e_m = 0 - (-r_m), vz = v), roll a zero roll rate
on (∫e_m, e_m = -p_m). Wind: a horizontal wind of speed s W_profile(h) + gust(t)
blowing towards the azimuth χ from downrange (90°: towards +Y, a crosswind),
and the paper's w1, w2 on the pitch rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from lvhinf._validate import named_errors
from lvhinf.control.channels import ROLL_MEASUREMENTS
from lvhinf.control.controllers import as_controller
from lvhinf.errors import InputError
from lvhinf.sim.forms.nonlinear import ALPHA_MIN_AIRSPEED_M_S
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO, gyro_rhs, servo_rate
from lvhinf.vehicle.atmosphere import G0
from lvhinf.vehicle.disturbances import Gust, WindProfile
from lvhinf.vehicle.equations import BODY
from lvhinf.vehicle.disturbances import jet_stream_speed
from lvhinf.vehicle.nonlinear import MACH_STEP, NonlinearVehicle, aero_and_thrust, atmosphere_at

__all__ = ["CrossWind", "SixDofResult", "simulate_6dof", "SIX_DOF_HISTORY", "SIX_DOF_UNITS", "initial_quaternion"]

#: Recorded histories of a 6-DOF flight (SI, rad).
SIX_DOF_HISTORY = ("theta", "psi", "phi", "p", "q", "r", "q_c", "e_pitch", "delta_pitch", "delta_yaw",
                   "delta_roll", "alpha", "beta", "qbar", "u", "v", "w", "downrange", "crossrange", "altitude",
                   "mach", "load_factor", "side_load_factor", "quaternion_norm_error", "airspeed")
_NH = len(SIX_DOF_HISTORY)
#: The unit of each 6-DOF history (the CSV's header says it).
SIX_DOF_UNITS = {"theta": "rad", "psi": "rad", "phi": "rad", "p": "rad/s", "q": "rad/s", "r": "rad/s",
                 "q_c": "rad/s", "e_pitch": "rad/s", "delta_pitch": "rad", "delta_yaw": "rad", "delta_roll": "rad",
                 "alpha": "rad", "beta": "rad", "qbar": "Pa", "u": "m/s", "v": "m/s", "w": "m/s", "downrange": "m",
                 "crossrange": "m", "altitude": "m", "mach": "1", "load_factor": "g", "side_load_factor": "g",
                 "quaternion_norm_error": "1", "airspeed": "m/s", "theta_c": "rad"}
#: State layout: rigid body 13, then per channel (pitch, yaw, roll) δ, rate_m, rate_m', ∫e_m; then controllers.
_RB = 13
_CH = 4


@dataclass(frozen=True)
class CrossWind:
    """A horizontal wind towards ``azimuth_deg`` from downrange (0: along
    downrange, as :class:`~lvhinf.vehicle.nonlinear.PlaneWind` ψ = 0; 90:
    towards +Y, a crosswind), speed ``scale W_profile(h) + gust(t)``."""

    profile: WindProfile | None = WindProfile()
    gust: Gust | None = Gust()
    azimuth_deg: float = 90.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        for name, top in (("azimuth_deg", 360.0), ("scale", 1e3)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or abs(v) > top:
                raise InputError(f"CrossWind: {name} must be a finite number within ±{top:g}; got {v!r:.40}")


@njit(cache=True, error_model="numpy")
def _rotation(qu):
    q0, q1, q2, q3 = qu[0], qu[1], qu[2], qu[3]
    R = np.empty((3, 3))
    R[0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    R[0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    R[0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    R[1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    R[1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    R[1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    R[2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    R[2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    R[2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    return R


@njit(cache=True, error_model="numpy")
def rigid_body_rhs(rows, geom, atm, atm_step, aero, mach_step, y, d_pitch, d_yaw, d_roll, wind, w1, w2, out, aux):
    """Derivatives of the 13 rigid-body states y = (u, v, w, p, q, r, quat,
    X, Y, Z) into out[0:13]; aux = (α, β, q̄, Mach, n_z, n_y, V_a).
    rows: the nonlinear plant's rows (:data:`lvhinf.vehicle.nonlinear.ROWS`);
    geom = (S, d, x_gimbal, r_n, k_x², C_lp); wind: inertial (3,)."""
    thrust_vac, exit_area, mass, inertia, x_cg, kappa = rows[0], rows[1], rows[2], rows[3], rows[4], rows[5]
    f_normal, f_static, xcp_shift, f_damping, f_cforce, f_cmoment = rows[6], rows[7], rows[8], rows[9], rows[10], \
        rows[11]
    area, diameter, x_gimbal, r_n, kx2, clp = geom[0], geom[1], geom[2], geom[3], geom[4], geom[5]
    u, v, w, p, q, r = y[0], y[1], y[2], y[3], y[4], y[5]
    qu = y[6:10]
    R = _rotation(qu)
    h = y[12]
    # Air-relative velocity and gravity in body axes (Rᵀ x).
    ua = u - (R[0, 0] * wind[0] + R[1, 0] * wind[1] + R[2, 0] * wind[2])
    va = v - (R[0, 1] * wind[0] + R[1, 1] * wind[1] + R[2, 1] * wind[2])
    wa = w - (R[0, 2] * wind[0] + R[1, 2] * wind[1] + R[2, 2] * wind[2])
    rho, pressure, sound, g = atmosphere_at(h, atm, atm_step)
    gx, gy, gz = -g * R[2, 0], -g * R[2, 1], -g * R[2, 2]
    va_total = math.sqrt(ua * ua + va * va + wa * wa)
    alpha = math.atan2(wa, ua)
    beta = math.atan2(va, ua)
    mach = va_total / sound
    qbar = 0.5 * rho * va_total * va_total
    cna, xcp, cmq, ca, thrust = aero_and_thrust(aero, mach, mach_step, xcp_shift, thrust_vac, exit_area, pressure)
    tc = kappa * thrust
    nz = qbar * area * cna * alpha
    ny = qbar * area * cna * beta
    arm = x_cg - xcp
    lever = x_gimbal - x_cg
    damp = 0.25 * rho * va_total * area * diameter * diameter
    # The two nozzles (forces of each: half the gimballed thrust).
    fx = thrust - tc - qbar * area * ca
    fy = -f_normal * ny
    fz = -f_normal * nz
    mx = damp * clp * p
    my = f_static * nz * arm + f_damping * damp * cmq * q
    mz = -f_static * ny * arm + f_damping * damp * cmq * r
    for side in range(2):
        dz = d_pitch + d_roll if side == 0 else d_pitch - d_roll
        yn = r_n if side == 0 else -r_n
        cz = math.cos(dz)
        ex = cz * math.cos(d_yaw)
        ey = -cz * math.sin(d_yaw)
        ez = -math.sin(dz)
        half = 0.5 * tc
        fxi, fyi, fzi = half * ex, half * ey, half * ez
        fx += fxi
        fy += f_cforce * fyi
        fz += f_cforce * fzi
        # r_i × F_i with r_i = (-lever, yn, 0)
        mx += yn * fzi
        my += f_cmoment * (lever * fzi)
        mz += f_cmoment * (-lever * fyi - yn * fxi)
    ix = mass * kx2
    out[0] = fx / mass - q * w + r * v + gx
    out[1] = fy / mass - r * u + p * w + gy
    out[2] = fz / mass - p * v + q * u + gz + w1
    out[3] = mx / ix
    out[4] = (my - (ix - inertia) * p * r) / inertia - w2
    out[5] = (mz - (inertia - ix) * p * q) / inertia
    q0, q1, q2, q3 = qu[0], qu[1], qu[2], qu[3]
    out[6] = 0.5 * (-q1 * p - q2 * q - q3 * r)
    out[7] = 0.5 * (q0 * p + q2 * r - q3 * q)
    out[8] = 0.5 * (q0 * q - q1 * r + q3 * p)
    out[9] = 0.5 * (q0 * r + q1 * q - q2 * p)
    out[10] = R[0, 0] * u + R[0, 1] * v + R[0, 2] * w
    out[11] = R[1, 0] * u + R[1, 1] * v + R[1, 2] * w
    out[12] = R[2, 0] * u + R[2, 1] * v + R[2, 2] * w
    aux[0] = alpha
    aux[1] = beta
    aux[2] = qbar
    aux[3] = mach
    aux[4] = -fz / (mass * G0)
    aux[5] = -fy / (mass * G0)
    aux[6] = va_total


@njit(cache=True, error_model="numpy")
def _channel_command(i, y, base, ymeas, A, B, C, D):
    """δc of a channel at stage i from its measurements and its controller
    states y[base:base+nk] (δc = C xk + D y)."""
    ta = i if A.shape[0] > 1 else 0
    nk = A.shape[1]
    cmd = 0.0
    for j in range(ymeas.size):
        cmd += D[ta, 0, j] * ymeas[j]
    for m in range(nk):
        cmd += C[ta, 0, m] * y[base + m]
    return cmd


@njit(cache=True, error_model="numpy")
def _loop_rhs(i, y, rows_all, geom, atm, atm_step, aero, mach_step, ref, wind_p, gust, dist, servo, gyros,
              mats, bases, out, aux, scratch):
    """The closed loop's derivatives at stage i; the wind at the flight's own
    altitude. ``scratch`` (6,): the measurement vector and the wind (no
    allocation per evaluation)."""
    rows = rows_all[:, i]
    speed = jet_stream_speed(y[12], wind_p[0], wind_p[1]) + gust[i]
    wind = scratch[3:6]
    wind[0], wind[1], wind[2] = speed * wind_p[2], speed * wind_p[3], 0.0
    qc = ref[0, i]
    ymeas = scratch[0:3]
    rates = (y[4], -y[5], y[3])  # pitch q, yaw r' = -r, roll p
    lateral = (y[2], y[1], 0.0)  # the "vz" each loop sees: w, v (roll: none)
    commands = (qc, 0.0, 0.0)
    for c in range(3):
        k = _RB + _CH * c
        rate_m = y[k + 1]
        e_m = commands[c] - (gyros[c, 2] * rate_m + (1.0 - gyros[c, 2]) * rates[c])
        ymeas[0] = y[k + 3]
        ymeas[1] = e_m
        ymeas[2] = lateral[c]
        A, B, C, D = mats[c]
        ny = 2 if c == 2 else 3
        cmd = _channel_command(i, y, bases[c], ymeas[:ny], A, B, C, D)
        ta = i if A.shape[0] > 1 else 0
        for m in range(A.shape[1]):
            acc = 0.0
            for l2 in range(A.shape[1]):
                acc += A[ta, m, l2] * y[bases[c] + l2]
            for j in range(ny):
                acc += B[ta, m, j] * ymeas[j]
            out[bases[c] + m] = acc
        out[k] = servo_rate(y[k], cmd, servo[c, 0], servo[c, 1], servo[c, 2])
        g0, g1 = gyro_rhs(rates[c], rate_m, y[k + 2], gyros[c, 0], gyros[c, 1])
        out[k + 1] = gyros[c, 2] * g0
        out[k + 2] = gyros[c, 2] * g1
        out[k + 3] = e_m
    rigid_body_rhs(rows, geom, atm, atm_step, aero, mach_step, y, y[_RB] + servo[0, 3], y[_RB + _CH] + servo[1, 3],
                   y[_RB + 2 * _CH] + servo[2, 3], wind, dist[i, 0], dist[i, 1], out, aux)


@njit(cache=True, inline="always", error_model="numpy")
def _stage_point(out, y, h, k):
    for j in range(y.size):
        out[j] = y[j] + h * k[j]


@njit(cache=True, error_model="numpy")
def _fly(y0, n_steps, dt, every, rows_all, geom, atm, atm_step, aero, mach_step, ref, wind_p, gust, dist, servo,
         gyros, mats, bases, hist):
    n = y0.size
    y = y0.copy()
    k1, k2, k3, k4, tmp = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    aux = np.zeros(7)
    scratch = np.zeros(6)
    for s in range(n_steps + 1):
        i = 2 * s
        _loop_rhs(i, y, rows_all, geom, atm, atm_step, aero, mach_step, ref, wind_p, gust, dist, servo, gyros,
                  mats, bases, k1, aux, scratch)
        if s % every == 0:
            _record(hist, s // every, y, aux, ref[0, i])
        if s == n_steps:
            break
        _stage_point(tmp, y, 0.5 * dt, k1)
        _loop_rhs(i + 1, tmp, rows_all, geom, atm, atm_step, aero, mach_step, ref, wind_p, gust, dist, servo, gyros,
                  mats, bases, k2, aux, scratch)
        _stage_point(tmp, y, 0.5 * dt, k2)
        _loop_rhs(i + 1, tmp, rows_all, geom, atm, atm_step, aero, mach_step, ref, wind_p, gust, dist, servo, gyros,
                  mats, bases, k3, aux, scratch)
        _stage_point(tmp, y, dt, k3)
        _loop_rhs(i + 2, tmp, rows_all, geom, atm, atm_step, aero, mach_step, ref, wind_p, gust, dist, servo, gyros,
                  mats, bases, k4, aux, scratch)
        for j in range(n):
            y[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        bad = not y[12] > -1.0  # below the ground: the flight has ended
        for j in range(n):
            if not abs(y[j]) < 1e9:
                bad = True
        if bad:
            return (s + 1) * dt
    return -1.0


@njit(cache=True, error_model="numpy")
def _record(hist, r, y, aux, qc):
    R = _rotation(y[6:10])
    hist[r, 0] = math.atan2(R[2, 0], R[0, 0])
    hist[r, 1] = math.asin(max(-1.0, min(1.0, -R[1, 0])))
    hist[r, 2] = math.atan2(R[1, 2], -R[1, 1])
    hist[r, 3] = y[3]
    hist[r, 4] = y[4]
    hist[r, 5] = y[5]
    hist[r, 6] = qc
    hist[r, 7] = qc - y[4]
    hist[r, 8] = y[_RB]
    hist[r, 9] = y[_RB + _CH]
    hist[r, 10] = y[_RB + 2 * _CH]
    hist[r, 11] = aux[0]
    hist[r, 12] = aux[1]
    hist[r, 13] = aux[2]
    hist[r, 14] = y[0]
    hist[r, 15] = y[1]
    hist[r, 16] = y[2]
    hist[r, 17] = y[10]
    hist[r, 18] = y[11]
    hist[r, 19] = y[12]
    hist[r, 20] = aux[3]
    hist[r, 21] = aux[4]
    hist[r, 22] = aux[5]
    hist[r, 23] = math.sqrt(y[6] ** 2 + y[7] ** 2 + y[8] ** 2 + y[9] ** 2) - 1.0
    hist[r, 24] = aux[6]


def initial_quaternion(theta: float) -> np.ndarray:
    """(q0, q1, q2, q3) of the body axes at pitch attitude θ on the pitch
    plane (body x = (cos θ, 0, sin θ), y = (0, -1, 0), z = (sin θ, 0, -cos θ)):
    the half-turn about (cos θ/2, 0, sin θ/2)."""
    return np.array([0.0, math.cos(0.5 * theta), 0.0, math.sin(0.5 * theta)])


@dataclass(frozen=True, repr=False)
class SixDofResult:
    """Histories of one 6-DOF flight (SI, rad) and its summary."""

    t: np.ndarray
    histories: dict
    diverged_at_s: float | None

    def summary(self) -> dict:
        h = self.histories
        deg = 180.0 / math.pi
        calm = h["airspeed"] >= ALPHA_MIN_AIRSPEED_M_S  # as the kernel's peak α (lvhinf.sim.kernel)

        def peak(name, scale=deg):
            return float(np.nanmax(np.abs(h[name]))) * scale

        qa = np.abs(h["qbar"] * np.hypot(h["alpha"], h["beta"]))
        return {
            "peak_pitch_error_deg": float(np.nanmax(np.abs(h["theta"] - h["theta_c"]))) * deg,
            "peak_yaw_deg": peak("psi"), "peak_roll_deg": peak("phi"),
            "peak_yaw_rate_deg_s": peak("r"), "peak_roll_rate_deg_s": peak("p"),
            "peak_delta_pitch_deg": peak("delta_pitch"), "peak_delta_yaw_deg": peak("delta_yaw"),
            "peak_delta_roll_deg": peak("delta_roll"),
            "peak_alpha_deg": float(np.nanmax(np.abs(h["alpha"][calm]))) * deg if np.any(calm) else None,
            "peak_beta_deg": float(np.nanmax(np.abs(h["beta"][calm]))) * deg if np.any(calm) else None,
            "peak_qbar_alpha_total_pa_deg": float(np.nanmax(qa)) * deg,
            "peak_crossrange_m": peak("crossrange", 1.0),
            "quaternion_norm_error": peak("quaternion_norm_error", 1.0),
            "loss_of_control_s": self.loss_of_control_s,
            "diverged_at_s": self.diverged_at_s,
        }

    @property
    def loss_of_control_s(self) -> float | None:
        """First time the pitch error or the yaw angle passes 10° (the 3-DOF
        loss-of-control test, on both attitude channels), or None."""
        from lvhinf.sim.closed_loop import LOSS_OF_CONTROL_DEG

        h = self.histories
        off = np.maximum(np.abs(h["theta"] - h["theta_c"]), np.abs(h["psi"])) > math.radians(LOSS_OF_CONTROL_DEG)
        return float(self.t[np.argmax(off)]) if np.any(off) else None

    def __repr__(self) -> str:
        s = self.summary()
        return (f"SixDofResult({self.t[0]:g}-{self.t[-1]:g} s: peak pitch error {s['peak_pitch_error_deg']:.3g} deg, "
                f"yaw {s['peak_yaw_deg']:.3g} deg, roll {s['peak_roll_deg']:.3g} deg)")


def _matrices(controller, measurements, tg):
    c = as_controller(controller, measurements=measurements)
    unknown = [m for m in c.measurements if m not in measurements]
    if unknown or c.per_flight:
        raise InputError(f"controller {c.name!r}: the 6-DOF loop measures {', '.join(measurements)} (one "
                         "controller per channel, not a per-flight batch)")
    Ak, Bk, Ck, Dk = c.matrices(tg)
    constant = c.times is None and c.dk_of_t is None
    TA = 1 if constant else tg.size
    cols = [measurements.index(m) for m in c.measurements]
    B = np.zeros((TA, c.n_states, len(measurements)))
    B[:, :, cols] = Bk[:TA]
    D = np.zeros((TA, 1, len(measurements)))
    D[:, :, cols] = Dk[:TA]
    # Writable copies: numba types a read-only array differently, and the three channels share one tuple type.
    return (np.array(Ak[:TA], dtype=float, order="C"), B, np.array(Ck[:TA], dtype=float, order="C"), D), c.n_states


@named_errors
def simulate_6dof(vehicle: NonlinearVehicle, pitch, yaw, roll, *, wind: CrossWind | None = None,
                  disturbance=None, t_end_s: float = 150.0, dt_s: float = 0.002, record_dt_s: float = 0.05,
                  servo=PAPER_SERVO, gyro=PAPER_GYRO, ideal_gyro: bool = False,
                  misalignment_rad=(0.0, 0.0, 0.0)) -> SixDofResult:
    """Fly the three autopilots on the 6-DOF vehicle from lift-off.

    ``pitch``, ``yaw``: controllers on (int_e_m, e_m, vz) (any the pitch loop
    takes); ``roll``: on (int_e_m, e_m). ``disturbance``: the paper's w(t) on
    the pitch rows (T,) -> (T, 2). ``misalignment_rad``: (pitch, yaw, roll)
    biases the nozzles add to the deflections (the roll one, a differential
    misalignment of the two nozzles, is the roll torque a symmetric vehicle
    otherwise lacks). Angles recorded: the pitch-yaw-roll sequence from the
    launch frame (θ in the plane, ψ out of it, φ about the body axis)."""
    if not isinstance(vehicle, NonlinearVehicle):
        raise InputError(f"simulate_6dof needs a NonlinearVehicle; got {type(vehicle).__name__}")
    if not isinstance(ideal_gyro, bool):
        raise InputError(f"simulate_6dof: ideal_gyro must be True or False; got {ideal_gyro!r:.40}")
    if wind is not None and not isinstance(wind, CrossWind):
        raise InputError(f"wind must be a CrossWind or None; got {type(wind).__name__}")
    for name, value, lo, hi in (("t_end_s", t_end_s, 0.01, 150.0), ("dt_s", dt_s, 1e-4, 0.01),
                                ("record_dt_s", record_dt_s, 1e-4, 10.0)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
            raise InputError(f"simulate_6dof: {name} must lie in [{lo:g}, {hi:g}]; got {value!r:.40}")
    n_steps = int(round(t_end_s / dt_s))
    dt = t_end_s / n_steps
    tg = 0.5 * dt * np.arange(2 * n_steps + 1)
    tg[-1] = t_end_s
    rows = np.ascontiguousarray(vehicle.rows(tg))
    data = vehicle.data
    geom = np.array([data.area_m2, data.diameter_m, data.x_gimbal_m, data.nozzle_offset_m,
                     data.roll_gyration_m ** 2, data.clp])
    step, atm = vehicle.atmosphere
    qc, qcd, _, theta_c = vehicle.program.profile(tg)
    ref = np.ascontiguousarray(np.stack([qc, qcd]))
    wind_p = np.array([0.0, 1.0, 1.0, 0.0])
    gust = np.zeros(tg.size)
    if wind is not None:
        chi = math.radians(wind.azimuth_deg)
        if wind.profile is not None:
            wind_p[:2] = wind.scale * wind.profile.peak_speed_m_s, wind.profile.peak_altitude_m
        wind_p[2:] = math.cos(chi), math.sin(chi)
        if wind.gust is not None:
            gust = np.ascontiguousarray(wind.gust(tg), dtype=float)
    dist = np.zeros((tg.size, 2)) if disturbance is None else np.ascontiguousarray(np.asarray(disturbance(tg), float))
    if dist.shape != (tg.size, 2) or not np.all(np.isfinite(dist)):
        raise InputError(f"the disturbance must return finite (T, 2) values; got {dist.shape}")
    mats, bases = [], []
    base = _RB + 3 * _CH
    for controller, meas in ((pitch, BODY.measurements), (yaw, BODY.measurements), (roll, ROLL_MEASUREMENTS)):
        m, nk = _matrices(controller, tuple(meas), tg)
        mats.append(m)
        bases.append(base)
        base += nk
    bias = np.asarray(misalignment_rad, dtype=float)
    if bias.shape != (3,) or not np.all(np.isfinite(bias)) or np.any(np.abs(bias) > 0.1):
        raise InputError(f"misalignment_rad must be three finite angles within ±0.1 rad; got {misalignment_rad!r:.60}")
    servo_arr = np.array([[servo.time_constant_s, servo.rate_limit, servo.position_limit, b] for b in bias])
    use = 0.0 if ideal_gyro else 1.0
    gyro_arr = np.array([[gyro.wn2, gyro.two_zeta_wn, use]] * 3)
    y0 = np.zeros(base)
    u0, _, _, th0, h0 = vehicle.nominal_state(0.0)
    y0[0], y0[12] = u0, h0
    y0[6:10] = initial_quaternion(th0)
    y0[_RB + 1] = qc[0]  # the pitch gyro at rest on the initial command
    every = max(1, int(round(record_dt_s / dt)))
    n_rec = n_steps // every + 1
    hist = np.full((n_rec, _NH), np.nan)
    div = _fly(y0, n_steps, dt, every, rows, geom, atm, float(step), vehicle.aero, float(MACH_STEP), ref,
               wind_p, gust, dist, servo_arr, gyro_arr, tuple(mats), np.array(bases), hist)
    t_rec = dt * every * np.arange(n_rec)
    histories = {name: hist[:, k].copy() for k, name in enumerate(SIX_DOF_HISTORY)}
    histories["theta_c"] = np.interp(t_rec, tg, theta_c)
    return SixDofResult(t_rec, histories, None if div < 0 else float(div))

