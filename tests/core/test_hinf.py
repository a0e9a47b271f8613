"""hinf_state_feedback: closed-form optima, the paper's design points,
assumption and input errors, D11 and cross terms against an LMI."""

from __future__ import annotations

import doctest
import math

import re

import numpy as np
import pytest

from lvhinf import AssumptionError, InfeasibleError, InputError, hinf_norm, hinf_state_feedback
from lvhinf.core import hinf as hinf_module
from lvhinf.vehicle import paper_coefficients, tracking_error_plant

slycot = pytest.importorskip("slycot")


def ab13dd_closed_loop(A, B1, B2, C1, D12, D11, K):
    Acl, Ccl = A - B2 @ K, C1 - D12 @ K
    D11 = np.zeros((C1.shape[0], B1.shape[1])) if D11 is None else D11
    n = A.shape[0]
    value, _ = slycot.ab13dd("C", "I", "N", "D", n, B1.shape[1], C1.shape[0], Acl, np.eye(n), B1, Ccl, D11, 1e-10)
    return float(value)


def scalar_plant(a: float):
    """ẋ = a x + w + u, z = [x; u]. With u = -kx, ‖T‖∞ = sqrt(1 + k²)/(k - a) at ω = 0:
    minimised at k = -1/a, γ* = 1/sqrt(1 + a²) for a < 0; for a ≥ 0 the infimum
    γ* = 1 is approached only as k -> ∞."""
    return (
        np.array([[a]]), np.array([[1.0]]), np.array([[1.0]]),
        np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]),
    )


@pytest.mark.parametrize("a", [-2.0, -0.5, -0.1])
def test_scalar_optimum_matches_closed_form(a):
    exact = 1.0 / math.sqrt(1.0 + a * a)
    r = hinf_state_feedback(*scalar_plant(a), rtol=1e-6)
    assert r.gamma_lower <= exact <= r.gamma_opt
    assert r.gamma_opt / r.gamma_lower - 1.0 <= 1e-6 * 1.001
    assert r.gamma == pytest.approx(r.gamma_opt * (1 + hinf_module.DEFAULT_BACKOFF), rel=1e-12)
    assert ab13dd_closed_loop(*scalar_plant(a), None, r.K) <= r.gamma * (1 + 1e-9)
    assert r.closed_loop_norm.upper <= r.gamma


def test_unstable_scalar_infimum_and_backoff_bound_the_gain():
    plant = scalar_plant(1.0)
    tight = hinf_state_feedback(*plant, backoff=1e-3)
    loose = hinf_state_feedback(*plant, backoff=1e-1)
    for r in (tight, loose):
        assert r.gamma_lower <= 1.0 <= r.gamma_opt * (1 + 1e-12)
        assert ab13dd_closed_loop(*plant, None, r.K) <= r.gamma * (1 + 1e-9)
    # At γ* the gain is unbounded; backing off more gives a much smaller gain.
    assert abs(loose.K[0, 0]) < 0.2 * abs(tight.K[0, 0])


def test_fixed_gamma_infeasible_carries_the_bracket():
    exact = 1.0 / math.sqrt(5.0)
    with pytest.raises(InfeasibleError) as info:
        hinf_state_feedback(*scalar_plant(-2.0), gamma=0.4)
    err = info.value
    lo, hi = err.bracket
    assert lo <= exact <= hi and hi / lo < 1.01
    assert err.gamma == 0.4 and err.gamma_feasible == hi
    assert "0.4" in str(err) and "optimum lies in" in str(err)


def test_fixed_gamma_is_certified_and_reported_as_given():
    r = hinf_state_feedback(*scalar_plant(-2.0), gamma=0.6)
    assert r.gamma == 0.6 and r.gamma_opt == 0.6 and r.iterations == 0
    assert r.closed_loop_norm.upper <= 0.6
    assert ab13dd_closed_loop(*scalar_plant(-2.0), None, r.K) <= 0.6


@pytest.mark.parametrize("time_s, gamma", [(60.0, 20.0), (100.0, 7.8)])
def test_paper_design_points(time_s, gamma):
    """Tables 1-2 / Eq. 11 at the paper's γ: the solution exists, is checked,
    K = B2ᵀX (Eq. 3) since the weights satisfy D12ᵀ[C1 D12] = [0 I]."""
    plant = tracking_error_plant(paper_coefficients(time_s))
    C1 = np.vstack([np.diag([1.0, 1.0, 1e-3]), np.zeros((1, 3))])
    D12 = np.array([[0.0], [0.0], [0.0], [1.0]])
    assert np.allclose(D12.T @ np.hstack([C1, D12]), [[0, 0, 0, 1]])
    r = hinf_state_feedback(plant.A, plant.Bw, plant.B, C1, D12, gamma=gamma)
    assert np.allclose(r.K, plant.B.T @ r.X, rtol=1e-10, atol=1e-14)
    assert np.all(np.linalg.eigvals(r.X) >= -1e-12 * np.linalg.norm(r.X))
    assert r.riccati.residual <= 1e-10
    assert np.all(r.closed_loop_poles.real < 0)
    assert ab13dd_closed_loop(plant.A, plant.Bw, plant.B, C1, D12, None, r.K) <= gamma


def test_gamma_zero_when_the_control_cancels_the_output():
    # ẋ = -x + w + u, z = x + u: u = -x cancels z exactly and the loop stays
    # stable (the zero of u -> z is at s = -2), so γ* = 0.
    A = np.array([[-1.0]])
    r = hinf_state_feedback(A, [[1.0]], [[1.0]], [[1.0]], [[1.0]])
    assert r.gamma_lower == 0.0 and r.gamma <= 1e-12
    assert r.K[0, 0] == pytest.approx(1.0)
    assert hinf_norm(A - r.K, [[1.0]], 1.0 - r.K) <= 1e-12


# --- assumption errors ----------------------------------------------------


def test_rank_deficient_d12_is_an_assumption_error():
    A = -np.eye(2)
    B2 = np.eye(2)
    C1 = np.vstack([np.eye(2), np.zeros((1, 2))])
    D12 = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(AssumptionError, match=r"D12 \(3x2\) has rank 1 < 2: the control is not penalised"):
        hinf_state_feedback(A, np.eye(2), B2, C1, D12)


def test_unstabilisable_plant_names_the_mode():
    A = np.diag([0.7, -1.0])
    B2 = np.array([[0.0], [1.0]])
    C1 = np.vstack([np.eye(2), np.zeros((1, 2))])
    D12 = np.array([[0.0], [0.0], [1.0]])
    with pytest.raises(AssumptionError, match=r"not stabilizable: the mode\(s\) at s = 0.7"):
        hinf_state_feedback(A, np.eye(2), B2, C1, D12)


def test_unweighted_integrator_is_an_imaginary_axis_zero():
    """An integrator whose state is not weighted: an invariant zero at s = 0
    from u to z (checked independently with SLICOT AB08ND)."""
    import scipy.linalg as sla

    A = np.array([[0.0, 1.0], [0.0, -1.0]])  # x1 integrates x2
    B2 = np.array([[0.0], [1.0]])
    C1 = np.array([[0.0, 1.0], [0.0, 0.0]])  # only x2 weighted
    D12 = np.array([[0.0], [1.0]])
    nu, *_, Af, Bf = slycot.ab08nd(2, 1, 2, A.copy(), B2.copy(), C1.copy(), D12.copy())
    zeros = sla.eigvals(Af[:nu, :nu], Bf[:nu, :nu])
    assert np.any(np.abs(zeros) < 1e-9)
    # Not an error: a stabilising controller has a finite norm, the infimum
    # is approached by regularised designs and said not attained.
    r = hinf_state_feedback(A, np.eye(2), B2, C1, D12)
    assert not r.attained and re.search(r"imaginary axis at s = \+0j.*nonzero weight", r.note)
    assert np.max(np.linalg.eigvals(A - B2 @ r.K).real) < 0
    assert hinf_norm(A - B2 @ r.K, np.eye(2), C1 - D12 @ r.K) <= r.gamma
    # Weighting the integrator removes the zero and the design goes through.
    C1[1, 0] = 1.0
    D12 = np.array([[0.0], [0.0], [1.0]])
    C1 = np.vstack([C1, np.zeros((1, 2))])
    assert hinf_state_feedback(A, np.eye(2), B2, C1, D12).gamma > 0


# --- input errors -----------------------------------------------------------


def test_input_errors_name_the_argument():
    A, B1, B2, C1, D12 = scalar_plant(-1.0)
    with pytest.raises(InputError, match="A has a non-finite entry nan at row 0, column 0"):
        hinf_state_feedback([[np.nan]], B1, B2, C1, D12)
    with pytest.raises(InputError, match="B2 has the wrong number of rows; expected 1 instead of 2"):
        hinf_state_feedback(A, B1, np.ones((2, 1)), C1, D12)
    with pytest.raises(InputError, match=r"B2 must be a 2-D array; got 1-D shape \(1,\).*reshape\(-1, 1\)"):
        hinf_state_feedback(A, B1, np.ones(1), C1, D12)
    with pytest.raises(InputError, match="D12 has the wrong number of rows; expected 2 instead of 1"):
        hinf_state_feedback(A, B1, B2, C1, [[1.0]])
    with pytest.raises(InputError, match="gamma must be a positive finite number"):
        hinf_state_feedback(A, B1, B2, C1, D12, gamma=-1.0)
    with pytest.raises(InputError, match="backoff must lie in"):
        hinf_state_feedback(A, B1, B2, C1, D12, backoff=2.0)
    with pytest.raises(InputError, match="backoff must be a number"):
        hinf_state_feedback(A, B1, B2, C1, D12, backoff="much")
    with pytest.raises(InputError, match="must be real; got a complex array"):
        hinf_state_feedback(A + 1j, B1, B2, C1, D12)
    with pytest.raises(InputError, match="B1 has no columns"):
        hinf_state_feedback(A, np.zeros((1, 0)), B2, C1, D12)


# --- D11 ≠ 0 and cross terms against the LMI reference ------------------------


def _random_general(seed):
    rng = np.random.default_rng(seed)
    nx, nw, nu, nz = 4, 2, 2, 5
    A = rng.standard_normal((nx, nx))
    B1 = rng.standard_normal((nx, nw))
    B2 = rng.standard_normal((nx, nu))
    C1 = rng.standard_normal((nz, nx))
    D12 = rng.standard_normal((nz, nu))  # full column rank, with cross terms
    D11 = 0.5 * rng.standard_normal((nz, nw))
    return A, B1, B2, C1, D12, D11


@pytest.mark.parametrize("seed", range(4))
def test_general_plant_against_lmi(seed):
    pytest.importorskip("cvxpy")
    from lmi_reference import lmi_state_feedback

    args = _random_general(seed)
    A, B1, B2, C1, D12, D11 = args
    r = hinf_state_feedback(*args)
    assert r.gamma_lower >= np.linalg.norm(D11, 2)  # u = -Kx cannot touch D11
    assert ab13dd_closed_loop(*args, r.K) <= r.gamma * (1 + 1e-9)
    lmi = lmi_state_feedback(*args)
    assert lmi.status == "optimal"
    lmi_norm = ab13dd_closed_loop(*args, lmi.K)
    # Rigorous: no stabilising K beats the level proven infeasible.
    assert r.gamma_lower <= lmi_norm * (1 + 1e-9)
    # And the search is at least as good as the LMI optimum (solver accuracy).
    assert r.gamma_opt <= lmi.gamma * (1 + 1e-4)


def test_docstring_examples_run():
    failures, tried = doctest.testmod(hinf_module)
    assert tried > 0 and failures == 0


# --- regressions found by an independent review -------------------------------


def test_stiff_but_stable_plant_is_stable():
    A = np.diag([-1e-6, -1e8])
    assert hinf_norm(A, [[1.0], [1.0]], [[1.0, 1.0]]) == pytest.approx(1e6, rel=1e-6)
    r = hinf_state_feedback(A, [[1.0], [1.0]], [[0.0], [1.0]], [[1.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]])
    assert r.closed_loop_norm.upper <= r.gamma


def test_zero_at_the_origin_hidden_in_round_off_is_found():
    # [A - sI, B2; C1, D12] is singular at s = 0: C1 lies in the range of D12
    # and the reduced pair (Ã, C̃) is round-off.
    # Any stabilising u = -Kx (K > 1) gives T(s) = -√2 a/(s + a), a = K - 1:
    # ‖T‖∞ = √2 at s = 0, whatever a. The regularised designs find it.
    r = hinf_state_feedback([[1.0]], [[1.0]], [[1.0]], [[1.0], [1.0]], [[1.0], [1.0]])
    assert "imaginary axis at s = +0j" in r.note
    assert 1.0 - r.K[0, 0] < 0 and r.gamma_opt == pytest.approx(np.sqrt(2.0), rel=1e-4)


def test_absurdly_small_gamma_is_infeasible_not_a_crash():
    with pytest.raises(InfeasibleError):
        hinf_state_feedback([[1.0]], [[1.0]], [[1.0]], [[1.0], [0.0]], [[0.0], [1.0]], gamma=1e-160)
