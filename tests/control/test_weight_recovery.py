"""Weight recovery: synthetic round trips with a known weight, and the paper's
printed X∞ (Eqs. 12, 14) and gain (Eq. 15) checked against an independent
Riccati solver (SLICOT SB02MD)."""

from __future__ import annotations

import numpy as np
import pytest
import slycot

from lvhinf.control.paper import PAPER_GAMMA, PAPER_K_LTI, PAPER_WEIGHTS, PAPER_X_LTI, PAPER_X_LTV
from lvhinf.control.weight_recovery import (
    PRINTED_HALF_UNIT,
    fit_weights,
    implied_state_weight,
    recover_weight,
    weight_matrices,
)
from lvhinf.core.hinf import hinf_state_feedback
from lvhinf.errors import InputError
from lvhinf.vehicle import paper_coefficients, tracking_error_plant

H = PRINTED_HALF_UNIT


@pytest.fixture(scope="module")
def plant60():
    return tracking_error_plant(paper_coefficients(60.0))


@pytest.fixture(scope="module")
def plant100():
    return tracking_error_plant(paper_coefficients(100.0))


def sb02md_X(plant, gamma, Q):
    """The stabilising solution of paper Eq. 4 by SLICOT (independent of lvhinf)."""
    G = plant.B @ plant.B.T - plant.Bw @ plant.Bw.T / gamma**2
    X, *_ = slycot.sb02md(3, plant.A.copy(), G.copy(), np.array(Q, dtype=float), "C")
    return X


def test_implied_weight_of_an_exact_solution_is_the_weight(plant60):
    Q = np.diag([2.0, 1.5, 1e-5])
    C1, D12 = weight_matrices(Q)
    X = hinf_state_feedback(plant60.A, plant60.Bw, plant60.B, C1, D12, gamma=20.0).X
    assert np.allclose(implied_state_weight(plant60, 20.0, X), Q, atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_round_trip_of_a_full_weight_through_four_printed_decimals(plant60, seed):
    """A known weight with cross terms, its X and K printed to four decimals as
    the paper does: the recovery reproduces every printed digit, and the
    recovered weight lies within the spread the digits allow of the true one."""
    rng = np.random.default_rng(seed)
    L = np.array([[1.0, 0.0, 0.0], [1.2, 1.0, 0.0], [2e-3, 1e-3, 1e-3]]) * rng.uniform(0.7, 1.4, (3, 3))
    Q_true = L @ L.T
    C1, D12 = weight_matrices(Q_true)
    true = hinf_state_feedback(plant60.A, plant60.Bw, plant60.B, C1, D12, gamma=20.0)
    X_printed, K_printed = np.round(true.X, 4), np.round(true.K, 4)
    rec = recover_weight(plant60, 20.0, X_printed, K_paper=K_printed)
    assert rec.within_rounding and rec.max_units <= 1.0
    assert np.all(np.abs(rec.Q - Q_true) <= 2 * rec.Q_spread)
    assert np.all(np.linalg.eigvalsh(rec.Q) > 0)


@pytest.mark.parametrize(("key", "plant", "X_paper", "K_paper"), [
    ("lti", "plant60", PAPER_X_LTI, PAPER_K_LTI),
    ("ltv", "plant100", PAPER_X_LTV, None),
])
def test_paper_designs_are_reproduced_to_every_printed_digit(request, key, plant, X_paper, K_paper):
    """The published X∞ (and Eq. 15) against SB02MD's solution for the recovered
    weight: every entry within half a unit of the printed fourth decimal. That
    is the tolerance of the claim, because it is the information the printed
    numbers carry; the printed X itself is exact for no weight."""
    plant = request.getfixturevalue(plant)
    gamma = PAPER_GAMMA[key]
    rec = recover_weight(plant, gamma, X_paper, K_paper=K_paper)
    X_ref = sb02md_X(plant, gamma, rec.Q)
    assert np.max(np.abs(X_ref - X_paper)) <= H
    assert np.allclose(rec.X, X_ref, rtol=1e-7, atol=1e-9)
    if K_paper is not None:
        assert np.max(np.abs(plant.B.T @ X_ref - K_paper)) <= H
    assert rec.printed_min_eig < 0  # the printed X is not an exact solution
    assert rec.closed_loop_norm.value < gamma
    # The shipped default weights attain this recovery's optimum. The minimax
    # optimum is a value, not a point: the set of weights that reach it is not
    # one Q (SciPy 1.16's new SLSQP lands elsewhere in it than the older one
    # did, 0.5 % away in Q), so the check is on the worst deviation reached,
    # and Q lies within the recovery's spread of the rounding box.
    X_shipped = sb02md_X(plant, gamma, PAPER_WEIGHTS[key].Q)
    shipped_units = np.max(np.abs(X_shipped - X_paper)) / H
    if K_paper is not None:
        shipped_units = max(shipped_units, np.max(np.abs(plant.B.T @ X_shipped - K_paper)) / H)
    assert shipped_units <= 1.0
    assert abs(shipped_units - rec.max_units) <= 1e-3  # SB02MD and the toolkit's solver differ by ~1e-4 units
    assert np.all(np.abs(PAPER_WEIGHTS[key].Q - rec.Q) <= rec.Q_spread + 1e-12)


def test_no_diagonal_weight_reproduces_the_paper(plant60, plant100):
    """The best diagonal weight misses by tens of half-units: the paper's weights
    have cross terms (which the recovery finds)."""
    assert fit_weights(plant60, 20.0, PAPER_X_LTI, K_paper=PAPER_K_LTI).max_units > 10
    assert fit_weights(plant100, 7.8, PAPER_X_LTV).max_units > 10


def test_bad_printed_matrices_are_named(plant60):
    with pytest.raises(InputError, match="X_paper must be symmetric"):
        recover_weight(plant60, 20.0, PAPER_X_LTI + np.triu(np.ones((3, 3)), 1) * 1e-3)
    with pytest.raises(InputError, match="X_paper must be a finite 3x3"):
        recover_weight(plant60, 20.0, np.eye(2))
    with pytest.raises(InputError, match="K_paper"):
        recover_weight(plant60, 20.0, PAPER_X_LTI, K_paper=[1.0, np.nan, 0.0])
