"""Drift-form (Greensite) closed loop against an independent adaptive reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate as si

from lvhinf import InputError
from lvhinf.sim import SimulationConfig
from lvhinf.control.controllers import static_gain
from lvhinf.sim import simulate
from lvhinf.vehicle.equations import DRIFT
from lvhinf.vehicle import read_greensite
from lvhinf.vehicle.disturbances import Gust
from reference_data import GREENSITE

# A stabilising attitude gain on [z, ż, θ, q] for the Greensite vehicle near max-q
# (an LQR design at t = 60 s; any stabilising gain would do for this check).
K = np.array([-1.0e-3, -1.54e-2, 10.709, 2.519])


@pytest.fixture(scope="module")
def table():
    return read_greensite(GREENSITE)


def reference(table, t0, t1, aw, dt):
    wn, zeta, tau, rl = 80 * math.pi, 0.25, 0.1, math.radians(25.0)

    def rhs(t, x):
        c = table.at(t)
        V, A6, K1, a1, a3, a4 = (c[k] for k in ("V", "A6", "K1", "a1", "a3", "a4"))
        z, zd, th, q, d, qm, qmd = x
        dc = -(K[0] * z + K[1] * zd + K[2] * th + K[3] * qm)
        a = float(aw(np.array([t]))[0])
        return [zd, a1 * zd + (a1 * V + a4) * th + a3 * d - a1 * V * a, q,
                (A6 / V) * zd + A6 * th + K1 * d - A6 * a,
                min(max((dc - d) / tau, -rl), rl), qmd, wn * wn * (q - qm) - 2 * zeta * wn * qmd]

    sol = si.solve_ivp(rhs, (t0, t1), np.zeros(7), method="DOP853", rtol=1e-10, atol=1e-13, dense_output=True)
    t = t0 + dt * np.arange(int(round((t1 - t0) / dt)) + 1)
    x = sol.sol(t)
    return np.degrees(np.max(np.abs(x[2]))), np.degrees(np.max(np.abs(x[3]))), np.degrees(np.max(np.abs(x[4])))


def test_drift_loop_agrees_with_adaptive_reference(table):
    gust = Gust(amplitude_m_s=10.0, start_s=60.5, duration_s=2.0)

    def aw(t):
        return gust(t) / table.values("V", t)

    got = simulate(table, static_gain(K, measurements=DRIFT.measurements), disturbance=aw,
                   config=SimulationConfig(t_start_s=60.0, t_end_s=64.0)).summary.flight()
    ref = reference(table, 60.0, 64.0, aw, 0.002)
    assert got["time_at_rate_limit_s"] == 0.0
    for value, expected in zip((got["peak_pitch_error_deg"], got["peak_rate_error_deg_s"], got["peak_delta_deg"]), ref):
        assert value == pytest.approx(expected, rel=1e-6)


def test_open_loop_airframe_diverges_and_is_flagged(table):
    r = simulate(table, static_gain(np.zeros(4), measurements=DRIFT.measurements),
                 disturbance=lambda t: np.full(t.shape, 0.01),
                 config=SimulationConfig(t_start_s=40.0, t_end_s=100.0)).summary.flight()
    assert r["diverged_at_s"] is not None  # A6 > 0: aerodynamically unstable


def test_zero_speed_start_is_refused(table):
    with pytest.raises(InputError, match=r"V <= 1 m/s at t = 0 s"):
        simulate(table, static_gain(K, measurements=DRIFT.measurements),
                 config=SimulationConfig(t_start_s=0.0, t_end_s=5.0))
    with pytest.raises(InputError, match="K has the wrong number of columns|expected 4|columns"):
        simulate(table, [1.0, 2.0], config=SimulationConfig(t_start_s=1.0, t_end_s=5.0))


def test_frozen_time_plant_is_a_constant_table(table):
    frozen = table.frozen(60.0, span=(1.0, 150.0))
    assert frozen.at(100.0)["A6"] == table.at(60.0)["A6"] and frozen.span == (1.0, 150.0)
