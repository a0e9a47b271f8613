"""Extreme magnitudes: the H∞ norm and the syntheses are scale-covariant, so
a plant given in absurd units (1e-200 ... 1e200, a time scale of 1e70) has
the same γ as the unit-size one, scaled; what cannot be represented is a
named error, never a LAPACK traceback or a wrong bound."""

from __future__ import annotations

import numpy as np
import pytest

from lvhinf import InputError, hinf_norm, hinf_norm_peak, hinf_output_feedback, hinf_state_feedback
from lvhinf.core.output_feedback import closed_loop_output_feedback
from reference_data import compleib_problem

A = np.array([[0.0, 1.0], [-1.0, -0.02]])
B = np.array([[0.0], [1.0]])
C = np.array([[1.0, 0.0]])


@pytest.mark.parametrize(("time", "gain"), [(1.0, 1e150), (1.0, 1e-200), (1e70, 1.0), (1e-100, 1e100)])
def test_the_norm_of_a_scaled_system_is_the_scaled_norm(time, gain):
    ref = hinf_norm_peak(A, B, C)  # 1/(2ζ sqrt(1-ζ²)) = 50.0025 at ω ≈ 1
    r = hinf_norm_peak(time * A, time * gain * B, C)
    assert r.value == pytest.approx(gain * ref.value, rel=1e-12)
    assert r.value <= r.upper <= r.value * (1 + 2.1e-9)  # the bound is above the true norm, and tight
    assert r.peak_frequency == pytest.approx(time * ref.peak_frequency, rel=1e-9)


def test_a_norm_beyond_double_range_is_named():
    with pytest.raises(InputError, match="beyond double precision"):
        hinf_norm(A, 1e200 * B, 1e200 * C)
    assert hinf_norm(A, B, C, [[1e300]]) == pytest.approx(1e300)


SF = (np.array([[0.0, 1.0], [2.0, -1.0]]), np.array([[0.0], [1.0]]), np.array([[0.0], [1.0]]),
      np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]))


@pytest.mark.parametrize(("name", "f"), [("B1 x 1e200", 1e200), ("time x 1e70", 1.0), ("time x 1e-70", 1.0)])
def test_state_feedback_of_a_scaled_plant(name, f):
    A1, B1, B2, C1, D12 = SF
    ref = hinf_state_feedback(*SF)
    args = {"B1 x 1e200": (A1, 1e200 * B1, B2, C1, D12), "time x 1e70": (1e70 * A1, 1e70 * B1, 1e70 * B2, C1, D12),
            "time x 1e-70": (1e-70 * A1, 1e-70 * B1, 1e-70 * B2, C1, D12)}[name]
    r = hinf_state_feedback(*args)
    assert r.gamma_opt == pytest.approx(f * ref.gamma_opt, rel=1e-9)
    a = args
    assert hinf_norm(a[0] - a[2] @ r.K, a[1], a[3] - a[4] @ r.K) <= r.gamma  # certified in the given units
    assert "scaled exactly" in r.note


def test_a_given_level_of_a_scaled_plant_is_said_in_its_units():
    A1, B1, B2, C1, D12 = SF
    ref = hinf_state_feedback(*SF)
    with pytest.raises(Exception) as info:
        hinf_state_feedback(A1, 1e200 * B1, B2, C1, D12, gamma=0.5 * 1e200 * ref.gamma_lower)
    lo, hi = info.value.bracket  # in the given units: it overlaps the unit-size problem's bracket, scaled
    assert lo <= 1e200 * ref.gamma_opt and hi >= 1e200 * ref.gamma_lower
    assert 1e199 < hi < 1e201


def test_output_feedback_of_a_time_scaled_plant():
    P = compleib_problem("HE5")
    a = [P[k] for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")]
    ref = hinf_output_feedback(*a)
    s = 1e70
    scaled = [s * a[0], s * a[1], s * a[2], *a[3:]]
    r = hinf_output_feedback(*scaled)
    assert r.gamma_opt == pytest.approx(ref.gamma_opt, rel=1e-6)
    assert hinf_norm(*closed_loop_output_feedback(*scaled, r.Ak, r.Bk, r.Ck, r.Dk)) <= r.gamma


@pytest.mark.parametrize("units", [[1.0, 1e-8, 1e8], [1.0, 1e-20, 1e20], [1e-60, 1.0, 1e60]])
def test_states_in_wildly_different_units_change_nothing(units):
    """x → T x with T = diag(units) changes no γ*: the same optimum, no false
    imaginary-axis zero, and the controller certified in the given
    coordinates (the hostile trial found γ 7x too high and a zero at s = 0)."""
    rng = np.random.default_rng(0)
    A1 = rng.standard_normal((3, 3)) + 0.5 * np.eye(3)
    B1, B2 = rng.standard_normal((3, 2)), rng.standard_normal((3, 1))
    C1 = np.vstack([rng.standard_normal((2, 3)), np.zeros((1, 3))])
    D12 = np.vstack([np.zeros((2, 1)), [[1.0]]])
    ref = hinf_state_feedback(A1, B1, B2, C1, D12)
    T, Ti = np.diag(units), np.diag(1.0 / np.asarray(units))
    args = (T @ A1 @ Ti, T @ B1, T @ B2, C1 @ Ti, D12)
    r = hinf_state_feedback(*args)
    assert r.attained and r.gamma_opt == pytest.approx(ref.gamma_opt, rel=1e-6)
    Acl = args[0] - args[2] @ r.K
    assert hinf_norm(Acl, args[1], args[3] - args[4] @ r.K) <= r.gamma
    # and the norm itself, in those coordinates, is the unit-size one
    cl = (A1 - B2 @ ref.K, B1, C1 - D12 @ ref.K)
    assert hinf_norm(T @ cl[0] @ Ti, T @ cl[1], cl[2] @ Ti) == pytest.approx(hinf_norm(*cl), rel=1e-9)
