"""Weight recovery: a synthetic round trip, and the paper's Eq. 15 gain."""

from __future__ import annotations

import numpy as np
import pytest

from lvhinf.control.paper import PAPER_K_LTI, PAPER_X_LTI
from lvhinf.control.weight_recovery import fit_weights, implied_state_weight, weight_matrices
from lvhinf.core.hinf import hinf_state_feedback
from lvhinf.vehicle import paper_coefficients, tracking_error_plant


@pytest.fixture(scope="module")
def plant60():
    return tracking_error_plant(paper_coefficients(60.0))


def test_implied_weight_of_an_exact_solution_is_the_weight(plant60):
    Q = np.diag([2.0, 1.5, 1e-5])
    C1, D12 = weight_matrices(Q)
    X = hinf_state_feedback(plant60.A, plant60.Bw, plant60.B, C1, D12, gamma=20.0).X
    assert np.allclose(implied_state_weight(plant60, 20.0, X), Q, atol=1e-9)


def test_round_trip_through_four_printed_decimals(plant60):
    """Design with a known Q, print X to four decimals as the paper does,
    recover Q: its design reproduces the printed X to the printing precision."""
    Q = np.diag([2.0, 1.5, 1e-5])
    C1, D12 = weight_matrices(Q)
    X_printed = np.round(hinf_state_feedback(plant60.A, plant60.Bw, plant60.B, C1, D12, gamma=20.0).X, 4)
    fit = fit_weights(plant60, 20.0, X_printed)
    big = np.abs(X_printed) > 0.01  # entries printed with at least 3 significant digits
    assert np.all(np.abs(fit.X - X_printed)[big] <= 1e-3 * np.abs(X_printed)[big] + 5e-5)
    assert np.allclose(np.diag(fit.Q)[:2], [2.0, 1.5], rtol=1e-2)


def test_paper_lti_gain_is_reproduced_by_a_full_weight(plant60):
    """The two leading entries of Eq. 15 within 0.5 %. The third (0.0024) is not
    asserted: K3 = -Mδ X23 + Zδ X33 and X33 is printed as 0.0001 (one digit),
    so the printed X alone allows K3 anywhere in about [0.0019, 0.0025]."""
    fit = fit_weights(plant60, 20.0, PAPER_X_LTI, K_paper=PAPER_K_LTI, structure="full")
    assert np.allclose(fit.K[0, :2], PAPER_K_LTI[0, :2], rtol=5e-3)
    assert np.all(np.linalg.eigvalsh(fit.Q) >= -1e-12)
    assert fit.max_printed_units < 20  # X within 1e-3 absolute of every printed entry
    # The printed X itself is not an exact solution for any PSD weight:
    assert np.linalg.eigvalsh(implied_state_weight(plant60, 20.0, PAPER_X_LTI))[0] < 0
