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
"""

from __future__ import annotations

import math

import numpy as np

from lvhinf._jit import compiled
from lvhinf.vehicle.atmosphere import G0
from lvhinf.vehicle.nonlinear import aero_and_thrust, atmosphere_at

__all__ = ["rigid_body_rhs", "rotation", "initial_quaternion", "euler_angles"]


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
    R = rotation(qu)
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
