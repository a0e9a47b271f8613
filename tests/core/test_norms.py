"""hinf_norm / h2_norm against closed forms, SLICOT AB13DD and python-control."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
import scipy.optimize as so
from hypothesis import given, settings
from hypothesis import strategies as st

from lvhinf import InputError, h2_norm, hinf_norm, hinf_norm_peak
from lvhinf.core import norms
from lvhinf.core.norms import sigma_max

slycot = pytest.importorskip("slycot")
control = pytest.importorskip("control")


def random_stable(seed: int, n: int, m: int, p: int, *, scale_spread: float = 0.0):
    """A random stable system; ``scale_spread`` decades of state scaling."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.05, 2.0)) * np.eye(n)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if rng.random() < 0.5 else np.zeros((p, m))
    if scale_spread:
        T = np.diag(10.0 ** rng.uniform(-scale_spread, scale_spread, n))
        A, B, C = T @ A @ np.linalg.inv(T), T @ B, C @ np.linalg.inv(T)
    return A, B, C, D


def ab13dd(A, B, C, D):
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    value, freq = slycot.ab13dd("C", "I", "N", "D", n, m, p, A, np.eye(n), B, C, D, 1e-10)
    return float(value), float(freq)


# --- closed forms ----------------------------------------------------------


@pytest.mark.parametrize("zeta", [0.01, 0.1, 0.5, 0.7])
def test_second_order_resonance_peak(zeta):
    # 1/(s² + 2ζs + 1): peak 1/(2ζ sqrt(1-ζ²)) at ω = sqrt(1 - 2ζ²) (ζ < 1/√2).
    A = np.array([[0.0, 1.0], [-1.0, -2 * zeta]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    r = hinf_norm_peak(A, B, C)
    exact = 1.0 / (2 * zeta * math.sqrt(1 - zeta**2))
    assert r.value == pytest.approx(exact, rel=1e-9)
    assert r.value <= exact * (1 + 1e-12) <= r.upper * (1 + 1e-12)
    # The value is exact to 1e-9; a flat peak (ζ = 0.7) pins ω only to ~sqrt(1e-9).
    assert r.peak_frequency == pytest.approx(math.sqrt(1 - 2 * zeta**2), rel=1e-3)


def test_first_order_peaks_at_dc_and_pure_feedthrough_at_infinity():
    A = np.array([[-3.0]])
    assert hinf_norm(A, [[2.0]], [[1.5]]) == pytest.approx(1.0, rel=1e-12)
    # (s - 1)/(s + 1) + 0 = all-pass of gain 1; with D = 2: 2 + ... peaks at ω = 0 or ∞
    r = hinf_norm_peak([[-1.0]], [[1.0]], [[-2.0]], [[1.0]])  # (s - 1)/(s + 1): |G| = 1
    assert r.value == pytest.approx(1.0, rel=1e-9)
    r = hinf_norm_peak(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((3, 0)), np.ones((3, 2)))
    assert r.value == pytest.approx(math.sqrt(6.0))


def test_unstable_and_marginal_systems_have_infinite_norm():
    assert hinf_norm([[0.5]], [[1.0]], [[1.0]]) == math.inf
    assert hinf_norm([[0.0, 1.0], [-1.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]]) == math.inf
    assert h2_norm([[0.1]], [[1.0]], [[1.0]]) == math.inf


def test_h2_norm_closed_form_and_feedthrough():
    # ‖1/(s + a)‖₂ = 1/sqrt(2a)
    assert h2_norm([[-2.0]], [[1.0]], [[1.0]]) == pytest.approx(0.5, rel=1e-12)
    assert h2_norm([[-2.0]], [[1.0]], [[1.0]], [[0.1]]) == math.inf


def test_norm_input_errors_name_the_argument():
    with pytest.raises(InputError, match="B has the wrong number of rows; expected 2 instead of 3"):
        hinf_norm(np.eye(2) * -1, np.ones((3, 1)), np.ones((1, 2)))
    with pytest.raises(InputError, match="A has a non-finite entry nan at row 0, column 1"):
        hinf_norm([[-1.0, np.nan], [0.0, -1.0]], np.ones((2, 1)), np.ones((1, 2)))
    with pytest.raises(InputError, match="A must be square"):
        hinf_norm(np.ones((2, 3)), np.ones((2, 1)), np.ones((1, 3)))


# --- independent references --------------------------------------------------


@pytest.mark.parametrize("seed", range(40))
def test_against_slycot_ab13dd_and_local_maximisation(seed):
    rng = np.random.default_rng(1000 + seed)
    n, m, p = int(rng.integers(1, 13)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
    A, B, C, D = random_stable(seed, n, m, p, scale_spread=3.0 if seed % 3 == 0 else 0.0)
    r = hinf_norm_peak(A, B, C, D)
    ref, ref_freq = ab13dd(A, B, C, D)
    # AB13DD's value is itself accurate to its tolerance; it can sit a little
    # above the true peak (seen up to 5e-6 relative), never below.
    assert r.value == pytest.approx(ref, rel=1e-5)
    # The attained value is a true lower bound: polishing the peak with a
    # scalar optimiser (independent of both algorithms) cannot beat r.upper.
    omega0 = r.peak_frequency if math.isfinite(r.peak_frequency) else 1e6
    res = so.minimize_scalar(
        lambda w: -sigma_max(A, B, C, D, w),
        bounds=(0.8 * omega0, 1.2 * omega0 + 1e-3),
        method="bounded",
        options={"xatol": 1e-12},
    )
    polished = max(-res.fun, sigma_max(A, B, C, D, ref_freq) if math.isfinite(ref_freq) else 0.0)
    assert polished <= r.upper * (1 + 1e-12)
    assert r.value <= polished * (1 + 1e-12) or r.peak_frequency == math.inf


def test_against_python_control_norm():
    # python-control's own (SciPy, bisection) implementation: D = 0 only.
    for seed in range(10):
        A, B, C, _ = random_stable(seed, 6, 2, 2)
        sys = control.ss(A, B, C, np.zeros((2, 2)))
        ref = control.norm(sys, "inf", tol=1e-10, method="scipy")
        assert hinf_norm(A, B, C) == pytest.approx(ref, rel=1e-6)
        A, B, C, _ = random_stable(seed + 50, 6, 2, 2)
        ref = control.norm(control.ss(A, B, C, np.zeros((2, 2))), 2)
        assert h2_norm(A, B, C) == pytest.approx(ref, rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(min_value=0, max_value=2**31 - 1),
    st.integers(min_value=1, max_value=8),
    st.floats(min_value=0.0, max_value=4.0),
)
def test_upper_bound_is_never_below_a_dense_sweep(seed, n, spread):
    """Property: no frequency in a dense log sweep exceeds the certified upper bound."""
    A, B, C, D = random_stable(seed, n, 2, 2, scale_spread=spread)
    r = hinf_norm_peak(A, B, C, D)
    poles = np.abs(np.linalg.eigvals(A))
    grid = np.concatenate([[0.0], np.logspace(np.log10(poles.min()) - 3, np.log10(poles.max()) + 3, 2000)])
    sweep = max(sigma_max(A, B, C, D, w) for w in grid)
    assert sweep <= r.upper * (1 + 1e-12)
    # The attained value is within the bracket's width of the sweep; the width
    # is 2 rtol except within 1e-6 of σ̄(D) (NormResult).
    width = r.upper / r.value - 1.0
    assert r.value >= sweep * (1 - max(1e-12, width)) or r.value >= sweep - 1e-12 * r.upper


@pytest.mark.parametrize("seed", [25700])
def test_peak_just_above_the_feedthrough_is_found(seed):
    """Regression (found by the property test above): the peak 2e-5 above
    σ̄(D) was missed because the first level, 2e-9 above σ̄(D), made the
    Hamiltonian too ill-conditioned to show its imaginary eigenvalues."""
    A, B, C, D = random_stable(seed, 3, 2, 2)
    r = hinf_norm_peak(A, B, C, D)
    exact, _ = ab13dd(A, B, C, D)
    assert r.value <= exact * (1 + 1e-9) <= r.upper * (1 + 1e-9)
    assert np.linalg.norm(D, 2) < exact


def test_docstring_examples_run():
    failures, tried = doctest.testmod(norms)
    assert tried > 0 and failures == 0


def test_rtol_below_double_precision_is_refused():
    with pytest.raises(InputError, match="below 1e-12"):
        hinf_norm_peak([[-1.0]], [[1.0]], [[1.0]], rtol=1e-17)


# --- a python-control StateSpace in place of (A, B, C, D) ---------------------


@pytest.mark.parametrize("seed", range(8))
def test_statespace_argument_against_python_control_linfnorm(seed):
    """hinf_norm(sys) and hinf_norm_peak(sys) on a python-control StateSpace
    (D ≠ 0 in half the cases) agree with python-control's own linfnorm
    (SLICOT AB13DD through slycot) and with the matrix call."""
    rng = np.random.default_rng(7000 + seed)
    n, m, p = int(rng.integers(1, 9)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
    A, B, C, D = random_stable(seed + 300, n, m, p)
    sys = control.ss(A, B, C, D)
    ref_value, ref_freq = control.linfnorm(sys, tol=1e-10)
    assert hinf_norm(sys) == hinf_norm(A, B, C, D)
    assert hinf_norm(sys) == pytest.approx(float(ref_value), rel=1e-6)
    r = hinf_norm_peak(sys, rtol=1e-10)
    assert r.value <= float(ref_value) * (1 + 1e-6) and float(ref_value) <= r.upper * (1 + 1e-6)
    if math.isfinite(r.peak_frequency) and math.isfinite(float(ref_freq)):
        # Both peaks reach the norm (the frequencies of a flat peak may differ).
        assert sigma_max(A, B, C, D, float(ref_freq)) == pytest.approx(r.value, rel=1e-6)
    assert h2_norm(control.ss(A, B, C, 0 * D)) == pytest.approx(control.norm(control.ss(A, B, C, 0 * D), 2),
                                                                rel=1e-9)


def test_statespace_argument_against_a_dense_sweep_of_python_control():
    """The resonance 1/(s² + 0.2 s + 1) in series with a lag, swept by
    python-control's own frequency response."""
    sys = control.ss(control.tf([1.0], [1.0, 0.2, 1.0]) * control.tf([5.0], [1.0, 5.0]))
    r = hinf_norm_peak(sys)
    coarse = np.abs(sys(1j * np.concatenate([[0.0], np.geomspace(1e-3, 1e3, 2001)])))
    assert np.max(coarse) <= r.upper
    fine_w = np.linspace(0.9, 1.1, 20001)  # around the resonance, steps of 1e-5 rad/s
    fine = np.abs(sys(1j * fine_w))
    assert r.value == pytest.approx(float(np.max(fine)), rel=1e-8)
    assert r.upper >= np.max(fine)
    assert r.peak_frequency == pytest.approx(fine_w[np.argmax(fine)], abs=1e-4)


def test_statespace_special_cases():
    # A static gain (no states): σ̄(D), at infinite frequency.
    gain = control.ss([], [], [], [[3.0, 4.0]])
    assert hinf_norm(gain) == pytest.approx(5.0, rel=1e-15)
    assert hinf_norm_peak(gain).peak_frequency == math.inf
    # An unstable StateSpace: inf, as for matrices.
    assert hinf_norm(control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]])) == math.inf
    # A discrete-time one is refused, by name.
    stable = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(InputError, match="discrete-time"):
        hinf_norm(control.c2d(stable, 0.1))
    with pytest.raises(InputError, match="discrete-time"):
        hinf_norm_peak(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], True))
    # A system and matrices at once, or too few matrices.
    with pytest.raises(InputError, match="not both"):
        hinf_norm(stable, [[1.0]])
    with pytest.raises(InputError, match=r"needs the matrices \(A, B, C\[, D\]\)"):
        hinf_norm([[-1.0]])


def test_the_stacked_sigma_max_is_the_one_by_one_value():
    from lvhinf.core.norms import sigma_max, sigma_max_many

    rng = np.random.default_rng(11)
    for n, m, p in ((1, 1, 1), (4, 2, 3), (9, 1, 2)):
        A = rng.normal(size=(n, n)) - 3.0 * np.eye(n)
        B, C, D = rng.normal(size=(n, m)), rng.normal(size=(p, n)), rng.normal(size=(p, m))
        w = np.concatenate([[0.0], np.geomspace(1e-3, 1e3, 50)])
        one_by_one = np.array([sigma_max(A, B, C, D, x) for x in w])
        assert np.array_equal(sigma_max_many(A, B, C, D, w), one_by_one)
