"""H∞ / LQR Riccati solutions: closed forms, SLICOT SB02MD, python-control, and
hypothesis properties on random (also badly scaled) stabilisable plants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lvhinf import InfeasibleError
from lvhinf.core.norms import hinf_norm_peak, is_hurwitz
from lvhinf.core.riccati import RESIDUAL_TOL, hinf_care, lqr_care, riccati_residual

slycot = pytest.importorskip("slycot")
control = pytest.importorskip("control")


def random_plant(seed: int, nx: int, nw: int, nu: int, *, spread: float = 0.0, cross: bool = False):
    """Random plant with z = [Cq x; u] (+ optional cross term), D12 full column rank."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((nx, nx)) + rng.uniform(-1.0, 1.0) * np.eye(nx)
    B1 = rng.standard_normal((nx, nw))
    B2 = rng.standard_normal((nx, nu))
    Cq = rng.standard_normal((nx, nx))
    C1 = np.vstack([Cq, np.zeros((nu, nx))])
    D12 = np.vstack([np.zeros((nx, nu)), np.diag(rng.uniform(0.5, 2.0, nu))])
    if cross:
        D12[:nx] = 0.3 * rng.standard_normal((nx, nu))
    if spread:
        T = np.diag(10.0 ** rng.uniform(-spread, spread, nx))
        Ti = np.linalg.inv(T)
        A, B1, B2, C1 = T @ A @ Ti, T @ B1, T @ B2, C1 @ Ti
    return A, B1, B2, C1, D12, np.zeros((C1.shape[0], nw))


def feasible_gamma(A, B1, B2, C1, D12, D11):
    """10x the LQR loop's norm: feasible by the Riccati theorem, independent of hinf."""
    lqr = lqr_care(A, B2, C1, D12)
    return 10.0 * hinf_norm_peak(A - B2 @ lqr.K, B1, C1 - D12 @ lqr.K).upper


def sb02md(A, G, Q):
    n = A.shape[0]
    X, *_ = slycot.sb02md(n, A.copy(), G.copy(), Q.copy(), "C")
    return X


# --- closed forms ----------------------------------------------------------


def test_scalar_hinf_riccati_closed_form():
    # ẋ = a x + w + u, z = [x; u]:  2aX + 1 - X²(1 - γ⁻²) = 0, K = X.
    a, gamma = -2.0, 2.0
    c = 1.0 - gamma**-2
    X = (a + math.sqrt(a * a + c)) / c
    sol = hinf_care(
        np.array([[a]]), np.array([[1.0]]), np.array([[1.0]]),
        np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]), np.zeros((2, 1)), gamma,
    )
    assert sol.X[0, 0] == pytest.approx(X, rel=1e-12)
    assert sol.K[0, 0] == pytest.approx(X, rel=1e-12)  # paper Eq. 3: K = B2ᵀX
    assert sol.L[0, 0] == pytest.approx(-X / gamma**2, rel=1e-12)  # w = -L x = γ⁻² B1ᵀX x


def test_scalar_below_the_optimum_is_infeasible():
    # a = -2: γ* = 1/sqrt(1 + a²) = 0.4472 (see test_hinf); γ = 0.4 must fail.
    with pytest.raises(InfeasibleError) as info:
        hinf_care(
            np.array([[-2.0]]), np.array([[1.0]]), np.array([[1.0]]),
            np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]), np.zeros((2, 1)), 0.4,
        )
    assert info.value.gamma == 0.4 and info.value.reason


def test_gamma_not_above_sigma_max_d11_is_infeasible():
    D11 = np.array([[0.0], [0.0], [0.5]])
    A = np.array([[-1.0]])
    with pytest.raises(InfeasibleError, match="σ̄\\(D11\\)"):
        one = np.array([[1.0]])
        hinf_care(A, one, one, np.array([[1.0], [0.0], [0.0]]), np.array([[0.0], [1.0], [0.0]]), D11, 0.5)


# --- independent solvers ----------------------------------------------------


@pytest.mark.parametrize("seed", range(12))
def test_hinf_riccati_matches_slycot_sb02md(seed):
    A, B1, B2, C1, D12, D11 = random_plant(seed, 5, 2, 2)
    # Paper form needs D12ᵀ[C1 D12] = [0 I]: normalise the control weight.
    D12 = np.vstack([np.zeros((5, 2)), np.eye(2)])
    gamma = feasible_gamma(A, B1, B2, C1, D12, D11)
    sol = hinf_care(A, B1, B2, C1, D12, D11, gamma)
    X_ref = sb02md(A, B2 @ B2.T - B1 @ B1.T / gamma**2, C1.T @ C1)
    assert np.allclose(sol.X, X_ref, rtol=1e-8, atol=1e-10 * np.linalg.norm(X_ref))
    assert np.allclose(sol.K, B2.T @ sol.X, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("seed", range(8))
def test_lqr_matches_python_control_with_cross_term(seed):
    A, B1, B2, C1, D12, D11 = random_plant(seed, 4, 1, 2, cross=True)
    sol = lqr_care(A, B2, C1, D12)
    K_ref, X_ref, _ = control.lqr(A, B2, C1.T @ C1, D12.T @ D12, C1.T @ D12)
    assert np.allclose(sol.X, X_ref, rtol=1e-8)
    assert np.allclose(sol.K, K_ref, rtol=1e-8)


def test_residual_measure_is_zero_for_exact_and_large_for_wrong_solution():
    A = np.array([[-1.0]])
    B = np.array([[1.0]])
    Q = np.array([[3.0]])
    R = np.array([[1.0]])
    S = np.zeros((1, 1))
    X = -1 + 2.0  # -2X + 3 - X² = 0 -> X = 1
    assert riccati_residual(A, B, Q, R, S, np.array([[X]])) == 0.0
    assert riccati_residual(A, B, Q, R, S, np.array([[1.5]])) > 0.1


# --- properties --------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    nx=st.integers(1, 7),
    nw=st.integers(1, 3),
    nu=st.integers(1, 3),
    spread=st.sampled_from([0.0, 1.5, 3.0]),
    cross=st.booleans(),
)
def test_riccati_invariants_on_random_plants(seed, nx, nw, nu, spread, cross):
    """Residual, symmetry, X ⪰ 0, stabilising, and the BRL bound ‖T_zw‖∞ ≤ γ."""
    A, B1, B2, C1, D12, D11 = random_plant(seed, nx, nw, nu, spread=spread, cross=cross)
    gamma = feasible_gamma(A, B1, B2, C1, D12, D11)
    sol = hinf_care(A, B1, B2, C1, D12, D11, gamma, estimate_condition=True)
    X = sol.X
    assert np.array_equal(X, X.T)
    assert sol.residual <= RESIDUAL_TOL
    # Residual recomputed here from the textbook form (*), not the solver's.
    Bb = np.hstack([B1, B2])
    D1 = np.hstack([D11, D12])
    R = D1.T @ D1 - np.block([[gamma**2 * np.eye(nw), np.zeros((nw, nu))], [np.zeros((nu, nw + nu))]])
    assert riccati_residual(A, Bb, C1.T @ C1, R, C1.T @ D1, X) <= 1e-7
    assert np.linalg.eigvalsh(X)[0] >= -1e-8 * np.linalg.norm(X, 2)
    assert is_hurwitz(A - B2 @ sol.K)
    assert is_hurwitz(A - B2 @ sol.K - B1 @ sol.L)  # worst-case loop
    assert sol.cond >= 1.0 - 1e-9 or math.isnan(sol.cond)  # = 1 for n = 1
    cl = hinf_norm_peak(A - B2 @ sol.K, B1, C1 - D12 @ sol.K, D11)
    assert cl.upper <= gamma


def test_paper_scaling_is_solved_to_round_off():
    """The paper's t = 100 s plant mixes Zq = 1827.8 with Mv = 2.7e-4 (Table 1).

    SLICOT SB02MD (Schur method, no scaling) leaves a relative residual of
    about 3e-4 on this LQR problem; the checked solution must be at round-off
    and agree with SB02MD to that residual's accuracy.
    """
    A = np.array([[0.0, 1.0, 0.0], [0.0, -0.014108, -0.0002725], [6.4939, -1827.8, -0.0020551]])
    B2 = np.array([[0.0], [2.1086], [-6.2007]])
    C1 = np.vstack([np.eye(3), np.zeros((1, 3))])
    D12 = np.array([[0.0], [0.0], [0.0], [1.0]])
    sol = lqr_care(A, B2, C1, D12)
    X_ref = sb02md(A, B2 @ B2.T, C1.T @ C1)
    args = (A, B2, C1.T @ C1, np.eye(1), np.zeros((3, 1)))
    ref_residual = riccati_residual(*args, X_ref)
    assert sol.residual <= 1e-12
    assert riccati_residual(*args, sol.X) <= 1e-3 * ref_residual
    assert np.allclose(sol.X, X_ref, rtol=1e-2)
