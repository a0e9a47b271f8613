"""One flight with a dynamic (state-space) controller.

The compiled kernel flies static or scheduled gains; a dynamic controller
``ẋk = Ak xk + Bk y, δc = Ck xk + Dk y`` (y = [∫e_m, e_m, vz], the body-form
measurement of :mod:`lvhinf.control.loop`) is flown here with SciPy's
adaptive RK45 on the same equations: Eq. 11 plant, servo with its rate limit,
rate gyro, the pitch program and the disturbance. Coefficients are sampled
once on a fine grid. A static gain passed as a controller without states
reproduces the kernel's flight (tests), which is this loop's check.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from lvhinf.control.loop import LinearController
from lvhinf.core.interp import uniform_interpolant
from lvhinf.errors import InputError, NumericalError
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO
from lvhinf.vehicle.pitch_program import DEFAULT_PROGRAM

__all__ = ["simulate_dynamic"]

_NAMES = ("Zv", "Zq", "Ztheta", "Zdelta", "Mv", "Mq", "Mdelta")


def simulate_dynamic(table, controller: LinearController, *, disturbance=None, program=DEFAULT_PROGRAM,
                     t_span: tuple[float, float] | None = None, servo=PAPER_SERVO, gyro=PAPER_GYRO,
                     sample_s: float = 0.01, max_step_s: float = 0.01) -> dict:
    """Fly the loop; returns the summary figures (degrees at this edge) and histories."""
    if controller.n_inputs != 3:
        raise InputError(f"the controller must see the 3 body-form measurements [int_e_m, e_m, vz]; "
                         f"it has {controller.n_inputs} inputs")
    t0, t1 = t_span if t_span is not None else (table.span[0], min(table.span[1], 150.0))
    grid = np.arange(t0, t1 + 0.5 * sample_s, sample_s)
    grid[-1] = min(grid[-1], t1)
    coeff = np.array([table.values(k, grid) for k in _NAMES])  # (7, n)
    ref = np.array([program.rate(grid), program.rate_derivative(grid), program.angle_change(grid)])
    w = np.zeros((grid.size, 2)) if disturbance is None else np.asarray(disturbance(grid), float)
    tau, rl = servo.time_constant_s, servo.rate_limit
    pl = servo.position_limit
    wn2, tzw = gyro.natural_frequency_rad_s**2, 2.0 * gyro.damping * gyro.natural_frequency_rad_s
    Ak, Bk, Ck, Dk = (np.asarray(m, float) for m in (controller.Ak, controller.Bk, controller.Ck, controller.Dk))
    nk = Ak.shape[0]

    inputs = uniform_interpolant(t0, sample_s, np.hstack([coeff.T, ref.T, w]))  # (n, 7 + 3 + 2)

    def at(t):
        v = inputs(t)
        return v[:7], v[7:10], v[10:]

    def command(t, x):
        _, (qc, _, _), _ = at(t)
        y = np.array([x[6], qc - x[4], x[2]])
        return float((Ck @ x[7:] + Dk @ y)[0]) if nk else float((Dk @ y)[0]), y

    def servo_rate(delta, dc):
        rate = min(max((dc - delta) / tau, -rl), rl)
        if (delta >= pl and rate > 0) or (delta <= -pl and rate < 0):
            rate = 0.0
        return rate

    def rhs(t, x):
        (Zv, Zq, Zt, Zd, Mv, Mq, Md), (qc, qcd, iqc), (w1, w2) = at(t)
        dc, y = command(t, x)
        d = np.empty_like(x)
        d[0] = x[1]
        d[1] = Mq * x[1] - Mv * x[2] - Md * x[3] + (qcd - Mq * qc) + w2
        d[2] = -Zt * x[0] - Zq * x[1] + Zv * x[2] + Zd * x[3] + (Zq * qc + Zt * iqc) + w1
        d[3] = servo_rate(x[3], dc)
        d[4] = x[5]
        d[5] = wn2 * ((qc - x[1]) - x[4]) - tzw * x[5]
        d[6] = y[1]
        if nk:
            d[7:] = Ak @ x[7:] + Bk @ y
        return d

    x0 = np.zeros(7 + nk)
    x0[4] = float(program.rate(np.array([t0]))[0])
    diverge = lambda t, x: 1e6 - float(np.max(np.abs(x[:7])))  # noqa: E731
    diverge.terminal = True
    sol = solve_ivp(rhs, (t0, t1), x0, method="RK45", max_step=max_step_s, rtol=1e-7, atol=1e-10,
                    dense_output=True, events=diverge)
    if sol.status == -1:
        raise NumericalError(f"simulate_dynamic: the integrator failed ({sol.message})")
    t_end = float(sol.t[-1])
    t = np.arange(t0, t_end + 1e-9, 0.002)
    x = sol.sol(t)
    e, int_e, delta = x[1], x[0], x[3]
    ddot = np.array([servo_rate(x[3, k], command(tk, x[:, k])[0]) for k, tk in enumerate(t)])
    deg = 180.0 / math.pi
    span = max(t_end - t0, 1e-300)
    summary = {
        "rms_rate_error_deg_s": math.sqrt(np.trapezoid(e**2, t) / span) * deg,
        "peak_rate_error_deg_s": float(np.max(np.abs(e))) * deg,
        "peak_pitch_error_deg": float(np.max(np.abs(int_e))) * deg,
        "peak_delta_deg": float(np.max(np.abs(delta))) * deg,
        "peak_delta_rate_deg_s": float(np.max(np.abs(ddot))) * deg,
        "time_at_rate_limit_s": float(np.sum(np.abs(ddot[1:]) >= rl * (1 - 1e-9)) * 0.002),
        "diverged_at_s": float(sol.t_events[0][0]) if sol.t_events[0].size else None,
    }
    return {"summary": summary, "t": t[::25], "e": e[::25], "int_e": int_e[::25], "delta": delta[::25]}
