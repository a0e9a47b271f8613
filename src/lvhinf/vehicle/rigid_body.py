"""The rigid body of the six-degree-of-freedom vehicle, written once as a
compiled function (the 6-DOF kernel form, :mod:`lvhinf.sim.forms.six_dof`,
calls it for every flight and stage).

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

Options of the nonlinear vehicle (:class:`lvhinf.vehicle.nonlinear.NonlinearVehicle`),
in three dimensions:

* ``variable_mass``: the exhaust leaves through the two nozzle exits
  r_e = (-l, ±r_n, 0); its flux carries away ṁ Σ r_e × (ω × r_e)/2 =
  ṁ (r_n² p, l² q, (l² + r_n²) r) of angular momentum and gives the force
  ṁ ω × (-l, 0, 0) = ṁ (0, -l r, l q); the inertias change at İ (pitch and
  yaw) and İ_x = ṁ k_x² (roll): M += ṁ (...) - İ ω. With v = p = r = 0 these
  are the pitch plane's terms.
* ``earth="round"``: gravity points to the Earth's centre, (0, 0, -R) in the
  launch frame, and the altitude is the distance from it less R; the wind
  blows in the local horizontal (the launch frame's X, Y turned with the
  vertical).
* ``earth="rotating"``: also the Earth turns at Ω (launch-frame components
  from the latitude and azimuth). The states u, v, w are then the velocity
  relative to the Earth (body axes), the position is in the Earth-fixed
  launch frame, and the quaternion and p, q, r stay inertial (what the gyros
  integrate; the inertial frame is the launch frame at t = 0). With the
  body-to-Earth rotation R_e = R(Ω̂, -|Ω| t) R(quat) and Ω_b = R_eᵀ Ω:

      v̇ = F/m + R_eᵀ (g - Ω × (Ω × r)) - (ω + Ω_b) × v,   Ẋ = R_e v

  (Coriolis and centrifugal; the aerodynamic damping sees ω - Ω_b). On the
  equator, flying east, nothing leaves the plane and this is the pitch
  plane's rotating Earth.
"""

from __future__ import annotations

import math

import numpy as np

from lvhinf._jit import compiled
from lvhinf.vehicle.atmosphere import G0
from lvhinf.vehicle.nonlinear import aero_and_thrust, atmosphere_at

__all__ = ["rigid_body_rhs", "rotation", "initial_quaternion", "euler_angles", "altitude", "ground_track"]


@compiled
def rotation(qu):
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


@compiled
def altitude(y, curvature):
    """The altitude of the rigid-body state y (its Z on a flat Earth, the
    distance from the centre less R on a round one: curvature 1/R)."""
    if curvature == 0.0:
        return y[12]
    radius = 1.0 / curvature
    zc = y[12] + radius
    return math.sqrt(y[10] * y[10] + y[11] * y[11] + zc * zc) - radius


@compiled
def ground_track(y, curvature):
    """(downrange, crossrange) of the rigid-body state y: its X and Y on a
    flat Earth; on a round one the arcs along the surface, in the launch
    plane and across it (as the pitch plane's x)."""
    if curvature == 0.0:
        return y[10], y[11]
    radius = 1.0 / curvature
    zc = y[12] + radius
    return radius * math.atan2(y[10], zc), radius * math.atan2(y[11], math.sqrt(y[10] * y[10] + zc * zc))


@compiled
def _earth_frame(R, earth, t):
    """R ← R(Ω̂, -|Ω| t) R in place: the body-to-Earth rotation from the
    body-to-inertial one (Rodrigues' formula about the Earth's axis; no
    scratch array on the hot path)."""
    wx, wy, wz = earth[1], earth[2], earth[3]
    rate = math.sqrt(wx * wx + wy * wy + wz * wz)
    if rate == 0.0:
        return
    kx, ky, kz = wx / rate, wy / rate, wz / rate
    angle = -rate * t
    c, s = math.cos(angle), math.sin(angle)
    v = 1.0 - c
    e00, e01, e02 = c + kx * kx * v, kx * ky * v - kz * s, kx * kz * v + ky * s
    e10, e11, e12 = ky * kx * v + kz * s, c + ky * ky * v, ky * kz * v - kx * s
    e20, e21, e22 = kz * kx * v - ky * s, kz * ky * v + kx * s, c + kz * kz * v
    for j in range(3):
        r0, r1, r2 = R[0, j], R[1, j], R[2, j]
        R[0, j] = e00 * r0 + e01 * r1 + e02 * r2
        R[1, j] = e10 * r0 + e11 * r1 + e12 * r2
        R[2, j] = e20 * r0 + e21 * r1 + e22 * r2


@compiled
def rigid_body_rhs(rows, geom, earth, atm, atm_step, aero, mach_step, t, y, d_pitch, d_yaw, d_roll, wind, w1, w2,
                   out, aux):
    """Derivatives of the 13 rigid-body states y = (u, v, w, p, q, r, quat,
    X, Y, Z) into out[0:13]; aux = (α, β, q̄, Mach, n_z, n_y, V_a, altitude).
    rows: the nonlinear plant's rows (:data:`lvhinf.vehicle.nonlinear.ROWS`);
    geom = (S, d, x_gimbal, r_n, k_x², C_lp); earth = (1/R or 0, Ω in the
    launch frame); wind: in the local horizontal, launch-frame axes (3,).
    With earth = 0 (and zero rate rows) the arithmetic is the flat Earth's."""
    thrust_vac, exit_area, mass, inertia, x_cg, kappa = rows[0], rows[1], rows[2], rows[3], rows[4], rows[5]
    f_normal, f_static, xcp_shift, f_damping, f_cforce, f_cmoment = rows[6], rows[7], rows[8], rows[9], rows[10], \
        rows[11]
    mass_rate, inertia_rate = rows[12], rows[13]
    area, diameter, x_gimbal, r_n, kx2, clp = geom[0], geom[1], geom[2], geom[3], geom[4], geom[5]
    curvature = earth[0]
    rotating = earth[1] != 0.0 or earth[2] != 0.0 or earth[3] != 0.0
    u, v, w, p, q, r = y[0], y[1], y[2], y[3], y[4], y[5]
    qu = y[6:10]
    R = rotation(qu)
    if rotating:
        _earth_frame(R, earth, t)
    h = altitude(y, curvature)
    wl0, wl1, wl2 = wind[0], wind[1], wind[2]
    if curvature == 0.0:
        gl0, gl1, gl2 = 0.0, 0.0, -1.0
    else:
        radius = 1.0 / curvature
        zc = y[12] + radius
        rc = h + radius
        gl0, gl1, gl2 = -y[10] / rc, -y[11] / rc, -zc / rc  # down, towards the centre
        # The wind's launch-frame horizontal turned to the local one: the
        # rotation taking -Z to the local down (Rodrigues, about Z × up).
        ux, uy, uz = -gl0, -gl1, -gl2
        kx, ky = -uy, ux
        kw = kx * wl1 - ky * wl0
        f = (kx * wl0 + ky * wl1) / (1.0 + uz)
        wl0, wl1, wl2 = wl0 * uz + ky * wl2 + kx * f, wl1 * uz - kx * wl2 + ky * f, wl2 * uz + kw
    # Air-relative velocity and gravity in body axes (Rᵀ x).
    ua = u - (R[0, 0] * wl0 + R[1, 0] * wl1 + R[2, 0] * wl2)
    va = v - (R[0, 1] * wl0 + R[1, 1] * wl1 + R[2, 1] * wl2)
    wa = w - (R[0, 2] * wl0 + R[1, 2] * wl1 + R[2, 2] * wl2)
    rho, pressure, sound, g = atmosphere_at(h, atm, atm_step)
    ax, ay, az = g * gl0, g * gl1, g * gl2
    ob0, ob1, ob2 = 0.0, 0.0, 0.0  # the Earth's rate in body axes
    if rotating:
        o0, o1, o2 = earth[1], earth[2], earth[3]
        r0, r1, r2 = y[10], y[11], y[12] + 1.0 / curvature
        # -Ω × (Ω × r) = Ω² r - Ω (Ω·r)
        od = o0 * r0 + o1 * r1 + o2 * r2
        o2n = o0 * o0 + o1 * o1 + o2 * o2
        ax += o2n * r0 - o0 * od
        ay += o2n * r1 - o1 * od
        az += o2n * r2 - o2 * od
        ob0 = R[0, 0] * o0 + R[1, 0] * o1 + R[2, 0] * o2
        ob1 = R[0, 1] * o0 + R[1, 1] * o1 + R[2, 1] * o2
        ob2 = R[0, 2] * o0 + R[1, 2] * o1 + R[2, 2] * o2
    gx = R[0, 0] * ax + R[1, 0] * ay + R[2, 0] * az
    gy = R[0, 1] * ax + R[1, 1] * ay + R[2, 1] * az
    gz = R[0, 2] * ax + R[1, 2] * ay + R[2, 2] * az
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
    mx = damp * clp * (p - ob0)
    my = f_static * nz * arm + f_damping * damp * cmq * (q - ob1)
    mz = -f_static * ny * arm + f_damping * damp * cmq * (r - ob2)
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
    # The variable-mass terms (zero rate rows: none).
    jet_x = mass_rate * r_n * r_n - mass_rate * kx2
    jet_y = mass_rate * lever * lever - inertia_rate
    jet_z = mass_rate * (lever * lever + r_n * r_n) - inertia_rate
    out[0] = fx / mass - (q + ob1) * w + (r + ob2) * v + gx
    out[1] = fy / mass - (r + ob2) * u + (p + ob0) * w + gy - mass_rate * lever * r / mass
    out[2] = fz / mass - (p + ob0) * v + (q + ob1) * u + gz + w1 + mass_rate * lever * q / mass
    out[3] = mx / ix + jet_x * p / ix
    out[4] = (my - (ix - inertia) * p * r) / inertia - w2 + jet_y * q / inertia
    out[5] = (mz - (inertia - ix) * p * q) / inertia + jet_z * r / inertia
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
    aux[7] = h


@compiled
def euler_angles(q0, q1, q2, q3):
    """(θ, ψ, φ) of the pitch-yaw-roll sequence from the launch frame (θ in
    the pitch plane, ψ out of it, φ about the body axis) of the quaternion."""
    r00 = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    r10 = 2.0 * (q1 * q2 + q0 * q3)
    r20 = 2.0 * (q1 * q3 - q0 * q2)
    r11 = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    r12 = 2.0 * (q2 * q3 - q0 * q1)
    return math.atan2(r20, r00), math.asin(max(-1.0, min(1.0, -r10))), math.atan2(r12, -r11)


def initial_quaternion(theta: float) -> np.ndarray:
    """(q0, q1, q2, q3) of the body axes at pitch attitude θ on the pitch
    plane (body x = (cos θ, 0, sin θ), y = (0, -1, 0), z = (sin θ, 0, -cos θ)):
    the half-turn about (cos θ/2, 0, sin θ/2)."""
    return np.array([0.0, math.cos(0.5 * theta), 0.0, math.sin(0.5 * theta)])
