"""Servo (paper Eq. 7) and rate gyro (Eq. 8)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate as si

from lvhinf import InputError
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO, Servo


def fly_servo(servo, command, t_end=2.0):
    sol = si.solve_ivp(
        lambda t, d: servo.derivative(d, command(t)), (0.0, t_end), [0.0],
        rtol=1e-11, atol=1e-13, dense_output=True, max_step=1e-3,
    )
    t = np.linspace(0.0, t_end, 4001)
    delta = sol.sol(t)[0]
    rate = np.array([servo.derivative(d, command(tk)) for d, tk in zip(delta, t)]).ravel()
    return t, delta, rate


def test_rate_limit_is_never_exceeded_on_a_large_step():
    step = math.radians(10.0)
    t, delta, rate = fly_servo(PAPER_SERVO, lambda t: step)
    limit = math.radians(25.0)
    assert np.max(np.abs(rate)) <= limit * (1 + 1e-12)
    assert np.max(np.abs(np.diff(delta) / np.diff(t))) <= limit * (1 + 1e-6)
    # Rate-limited ramp first: 10 deg at 25 deg/s needs 0.4 s at least.
    assert delta[np.searchsorted(t, 0.3)] <= math.radians(25.0) * 0.3 + 1e-9


def test_small_signal_response_is_the_linear_lag():
    step = math.radians(0.1)  # peak rate 1 deg/s, far below the limit
    t, delta, _ = fly_servo(PAPER_SERVO, lambda t: step)
    assert np.allclose(delta, step * (1.0 - np.exp(-t / 0.1)), rtol=0, atol=1e-9 * step)
    A, B, C, D = PAPER_SERVO.linear()
    assert A[0, 0] == -10.0 and (C @ np.linalg.solve(-A, B))[0, 0] == pytest.approx(1.0)


def test_position_limit_holds():
    servo = Servo(position_limit_deg=5.0)
    _, delta, _ = fly_servo(servo, lambda t: math.radians(20.0), t_end=3.0)
    assert np.max(delta) <= math.radians(5.0) * (1 + 1e-9)
    assert servo.derivative(math.radians(5.0), 1.0) == 0.0  # outward: stopped
    assert servo.derivative(math.radians(5.0), 0.0) < 0.0  # inward: free


def test_servo_parameters_are_validated():
    with pytest.raises(InputError, match="time_constant_s must be > 0"):
        Servo(time_constant_s=0.0)
    with pytest.raises(InputError, match="rate_limit_deg_s must be a positive number or None"):
        Servo(rate_limit_deg_s=-1.0)


def test_gyro_state_space_is_eq_8():
    A, B, C, D = PAPER_GYRO.state_space()
    wn = 80 * math.pi
    for w in (0.0, 10.0, 100.0, 251.3, 1000.0):
        s = 1j * w
        ss = (C @ np.linalg.solve(s * np.eye(2) - A, B) + D)[0, 0]
        tf = wn**2 / (s**2 + 40 * math.pi * s + wn**2)
        assert ss == pytest.approx(tf, rel=1e-12)
    assert np.allclose(np.sort(np.abs(np.linalg.eigvals(A))), [wn, wn])
