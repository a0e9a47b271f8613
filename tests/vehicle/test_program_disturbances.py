"""Pitch program (Fig. 3) and disturbances (Fig. 4, wind, gust, Dryden)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate as si

from lvhinf import InputError
from lvhinf.vehicle.disturbances import (
    Gust,
    PaperDisturbance,
    WindProfile,
    dryden_turbulence,
    wind_angle,
    wind_to_disturbance,
)
from lvhinf.vehicle.pitch_program import DEFAULT_PROGRAM, PitchProgram


def test_program_rate_integral_and_derivative_are_consistent():
    t = np.linspace(0.0, 150.0, 300_001)
    q = DEFAULT_PROGRAM.rate(t)
    integral = si.cumulative_trapezoid(q, t, initial=0.0)
    assert np.max(np.abs(integral - DEFAULT_PROGRAM.angle_change(t))) < 1e-9
    assert np.max(np.abs(np.gradient(q, t) - DEFAULT_PROGRAM.rate_derivative(t))) < 1e-6
    # C¹: no jump of q̇c anywhere (largest step change over 0.5 ms is tiny).
    assert np.max(np.abs(np.diff(DEFAULT_PROGRAM.rate_derivative(t)))) < 1e-5


def test_program_phases():
    p = DEFAULT_PROGRAM
    assert p.rate(5.0) == 0.0 and math.degrees(p.attitude(5.0)) == 90.0  # vertical rise
    assert p.rate(20.0) == pytest.approx(math.radians(-0.9))  # peak of the pitch-over
    assert 30.0 < math.degrees(p.attitude(150.0)) < 45.0  # gravity-turn-like decrease
    with pytest.raises(InputError, match="tau_s must be a positive number"):
        PitchProgram(tau_s=0.0)


def test_paper_disturbance_profiles():
    t = np.linspace(0.0, 150.0, 1501)
    w = PaperDisturbance()(t)
    assert w.shape == (1501, 2)
    assert w[:, 0].max() == pytest.approx(2.0, rel=1e-3) and w[0, 0] == 0.0
    assert abs(w[:, 1].max() + w[:, 1].min()) < 1e-12  # a +/- pulse pair


def test_wind_gust_and_conversion():
    assert WindProfile()(12_000.0) == pytest.approx(50.0)
    assert WindProfile()(0.0) == 0.0
    g = Gust(amplitude_m_s=10.0, start_s=60.0, duration_s=2.0)
    assert g(61.0) == pytest.approx(10.0) and g(59.0) == 0.0 and g(62.5) == 0.0
    w = wind_to_disturbance(10.0, -0.05, -0.003)
    assert np.allclose(w, [0.5, -0.03])
    assert wind_angle(10.0, 500.0) == pytest.approx(0.02)
    with pytest.raises(InputError, match="speed must be positive"):
        wind_angle(10.0, 0.0)


def test_dryden_is_seeded_and_has_the_requested_intensity():
    t = np.arange(0.0, 1500.0, 0.05)
    a = dryden_turbulence(t, 300.0, sigma_m_s=2.0, rng=np.random.default_rng(7))
    b = dryden_turbulence(t, 300.0, sigma_m_s=2.0, rng=np.random.default_rng(7))
    c = dryden_turbulence(t, 300.0, sigma_m_s=2.0, rng=np.random.default_rng(8))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a.std() == pytest.approx(2.0, rel=0.1)
    with pytest.raises(InputError, match="numpy.random.Generator"):
        dryden_turbulence(t, 300.0, rng=7)


def test_sampled_signal_and_wind_disturbance():
    from lvhinf.vehicle.disturbances import WindDisturbance, sampled
    from lvhinf.vehicle.table import PITCH, CoefficientTable

    s = sampled([0.0, 1.0, 2.0], [0.0, 2.0, 0.0])
    assert s(np.array([0.5, 1.5])).tolist() == [1.0, 1.0]
    with pytest.raises(InputError, match="outside"):
        s(np.array([3.0]))
    cols = {name: np.full(2, 1.0) for name in PITCH}
    cols["Zv"] = np.array([-0.05, -0.05])
    cols["Mv"] = np.array([-0.003, -0.003])
    table = CoefficientTable(np.array([0.0, 10.0]), cols, {})
    w = WindDisturbance(table, lambda t: np.full(np.shape(t), 10.0))(np.array([1.0, 2.0]))
    assert np.allclose(w, [[0.5, -0.03], [0.5, -0.03]])


def test_controller_gain_is_minus_dk():
    from lvhinf.control.controllers import scheduled_gain, static_gain

    c = static_gain([[1.0, 2.0, 3.0]])
    assert np.array_equal(c.Dk[0], [[-1.0, -2.0, -3.0]]) and np.array_equal(c.K, [[1.0, 2.0, 3.0]])
    per_flight = static_gain([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    assert per_flight.per_flight and np.array_equal(per_flight.gains(np.array([0.0])), [[1.0, 0, 0], [0, 2.0, 0]])
    sched = scheduled_gain([0.0, 10.0], [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    assert sched.gains(np.array([5.0]))[0, 0] == pytest.approx(5.0)
    assert sched.gains(np.array([20.0]))[0, 0] == 10.0  # constant outside the grid


def test_campaign_turbulence_is_the_dryden_filter():
    """The compiled recursion that campaigns use (shared discretisation, each
    flight its own noise) against dryden_turbulence with the same noise; the
    speed rounding of the shared discretisation moves it by under 0.2 %."""
    from lvhinf.vehicle.disturbances import dryden_discretisation, dryden_realisation, dryden_turbulence

    t = np.arange(0.0, 20.0 + 1e-9, 0.01)
    speed = np.linspace(300.0, 600.0, t.size)
    reference = dryden_turbulence(t, speed, sigma_m_s=2.0, rng=np.random.default_rng(3))
    exact = dryden_realisation(dryden_discretisation(t, speed, speed_step_m_s=1e-9), 2.0, np.random.default_rng(3))
    assert np.max(np.abs(exact - reference)) < 1e-12 * np.max(np.abs(reference))
    rounded = dryden_realisation(dryden_discretisation(t, speed), 2.0, np.random.default_rng(3))
    assert np.max(np.abs(rounded - reference)) < 2e-3 * np.max(np.abs(reference))
