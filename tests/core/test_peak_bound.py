"""The smallest-peak-input programme against problems solved by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lvhinf.core.peak_bound import min_peak_input, trapezoid_defects
from lvhinf.errors import InputError


def _integrator(t, d, a=0.0):
    n = t.size
    return np.full((n, 1, 1), -a), np.ones((n, 1)), np.asarray(d, float)[:, None]


@pytest.mark.parametrize("h", [0.02, 0.005])
def test_a_disturbance_pulse_on_an_integrator(h):
    """ẋ = d + u, d = 1 on [0, 2] s, |x| <= 0.5: any input with |u| <= c
    leaves x(2) >= 2 - 2c, so c >= 0.75, and u = -0.75 on the pulse achieves
    it. The discretised programme (u(0) = 0 fixed) converges to it as O(h)."""
    t = np.arange(0.0, 6.0 + h / 2, h)
    A, B, d = _integrator(t, t <= 2.0 + 1e-12)
    r = min_peak_input(t, A, B, d, x0=[0.0], state_bounds={0: 0.5})
    assert r.feasible
    assert r.peak == pytest.approx(0.75, abs=2 * h)
    assert r.peak >= 0.75 - 1e-9  # the discrete pulse is no shorter than the continuous one
    assert r.dual_bound == pytest.approx(r.peak, rel=1e-6)
    assert np.max(np.abs(r.x[:, 0])) <= 0.5 + 1e-6
    assert np.max(np.abs(trapezoid_defects(t, A, B, d, r.x, r.u))) < 1e-7


def test_a_steady_disturbance_on_a_stable_lag():
    """ẋ = -x + 1 + u, |x| <= 0.4: the state settles at 1 + u, so holding it
    needs u = -0.6 for ever; nothing less does."""
    t = np.linspace(0.0, 30.0, 601)
    A, B, d = _integrator(t, np.ones(t.size), a=1.0)
    r = min_peak_input(t, A, B, d, x0=[0.0], state_bounds={0: 0.4})
    assert r.peak == pytest.approx(0.6, rel=1e-6)


def test_the_rate_limit_binds_and_can_make_it_impossible():
    t = np.linspace(0.0, 6.0, 301)
    A, B, d = _integrator(t, t <= 2.0)
    free = min_peak_input(t, A, B, d, x0=[0.0], state_bounds={0: 0.5})
    limited = min_peak_input(t, A, B, d, x0=[0.0], state_bounds={0: 0.5}, rate_limit=2.0)
    assert limited.peak > free.peak
    assert np.max(np.abs(np.diff(limited.u)) / np.diff(t)) <= 2.0 * (1 + 1e-6)
    # Ramping at 0.5 /s removes at most 1 of the pulse's 2 by t = 2 s: x(2) >= 1 > 0.5.
    none = min_peak_input(t, A, B, d, x0=[0.0], state_bounds={0: 0.5}, rate_limit=0.5)
    assert not none.feasible and math.isinf(none.peak) and "rate limit" in none.message


@pytest.mark.parametrize("h", [0.05, 0.01])
def test_an_unstable_plant_is_held_without_the_forward_integration_blowing_up(h):
    """ẋ = 3 x + 1 + u from x = 0: with |u| <= c < 1, ẋ > 0 wherever x >= 0,
    so x leaves any bound; just above 1 it can be pushed below 0 and held at
    -0.1 with u = -0.7. The infimum is 1; the discretised programme, with
    u(0) = 0 fixed, approaches it from above as O(h). The open loop grows
    like e^(3 t) over 40 s."""
    t = np.arange(0.0, 40.0 + h / 2, h)
    A, B, d = _integrator(t, np.ones(t.size), a=-3.0)
    r = min_peak_input(t, A, B, d, x0=[0.0], state_bounds={0: 0.1})
    assert 1.0 - 1e-9 <= r.peak <= 1.0 + 2 * h


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"state_bounds": {0: 0.0}}, "positive finite bound"),
    ({"state_bounds": {3: 1.0}}, "state index 3"),
    ({"state_bounds": {0: 0.1}, "x0": [0.2]}, "outside its bound"),
    ({"state_bounds": {0: 1.0}, "rate_limit": 0.0}, "rate limit must be > 0"),
    ({"state_bounds": {0: 1.0}, "x0": [0.0, 0.0]}, "x0 must have shape"),
])
def test_bad_input_is_named(kwargs, words):
    t = np.linspace(0.0, 1.0, 11)
    A, B, d = _integrator(t, np.ones(t.size))
    kwargs = {"x0": [0.0], **kwargs}
    with pytest.raises(InputError, match=words):
        min_peak_input(t, A, B, d, **kwargs)


def test_a_bad_grid_is_named():
    with pytest.raises(InputError, match="strictly increasing"):
        min_peak_input(np.array([0.0, 0.0]), np.zeros((2, 1, 1)), np.ones((2, 1)), np.ones((2, 1)), x0=[0.0],
                       state_bounds={0: 1.0})
    with pytest.raises(InputError, match="non-finite"):
        d = np.ones((3, 1))
        d[1] = np.nan
        min_peak_input(np.arange(3.0), np.zeros((3, 1, 1)), np.ones((3, 1)), d, x0=[0.0], state_bounds={0: 1.0})
