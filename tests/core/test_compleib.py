"""hinf_state_feedback on the COMPleib benchmark (tests/data/compleib).

For every problem: D12 rank-deficient -> AssumptionError naming D12; (A, B2)
not stabilisable -> AssumptionError, confirmed here independently (PBH test
with NumPy); imaginary-axis zeros (SLICOT AB08ND) -> a certified controller
within 1 % of the LMI's, marked as not attaining the infimum; otherwise the
returned K is certified: its closed-loop norm by SLICOT AB13DD is <= γ.
Against the LMI reference (cvxpy): γ_lower never exceeds the closed-loop norm
the LMI's controller reaches (a rigorous check of the infeasibility claim),
and the search is never worse than the LMI optimum.

Default run: a representative subset. ``-m slow``: every problem.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from reference_data import compleib_names, compleib_problem, state_feedback_args
from lvhinf import AssumptionError, hinf_state_feedback

slycot = pytest.importorskip("slycot")

# Small and well-conditioned for the LMI, covering aircraft, helicopter,
# decentralised, reactor and academic problems, D11 = 0 and D11 != 0 (AC4),
# an uncontrollable mode fixing γ* = 100 (AC14), and each kind of violation.
FAST = ["AC4", "AC14", "AC15", "AC17", "DIS2", "DIS4", "HE1", "NN2", "NN4", "NN13", "REA1", "EB1"]
FAST_ASSUMPTION = ["AC1", "NN11", "REA4", "TMD", "NN16"]
LMI_EXEMPT: set[str] = set()  # problems where Clarabel fails or is inaccurate are skipped by status


def independent_violation(p) -> str | None:
    """Which Riccati assumption fails, decided without lvhinf's code."""
    A, B2, C1, D12 = p["A"], p["B2"], p["C1"], p["D12"]
    n, m, q = A.shape[0], B2.shape[1], C1.shape[0]
    if np.linalg.matrix_rank(D12) < m:
        return "D12"
    for lam in np.linalg.eigvals(A):
        if lam.real >= -1e-9:
            s = np.linalg.svd(np.hstack([A - lam * np.eye(n), B2]), compute_uv=False)
            if s[-1] < 1e-9 * s[0]:
                return "stabilizable"
    nu, *_, Af, Bf = slycot.ab08nd(n, m, q, A.copy(), B2.copy(), C1.copy(), D12.copy())
    zeros = sla.eigvals(Af[:nu, :nu], Bf[:nu, :nu]) if nu else np.zeros(0)
    zeros = zeros[np.isfinite(zeros)]
    if np.any(np.abs(zeros.real) <= 1e-8 * np.maximum(1.0, np.abs(zeros))):
        return "imaginary axis"
    return None


def closed_loop_ab13dd(p, K):
    A, B1, B2, C1, D12, D11 = state_feedback_args(p)
    n = A.shape[0]
    value, _ = slycot.ab13dd(
        "C", "I", "N", "D", n, B1.shape[1], C1.shape[0], A - B2 @ K, np.eye(n), B1, C1 - D12 @ K, D11, 1e-10
    )
    return float(value)


def check_problem(name: str, *, lmi: bool):
    p = compleib_problem(name)
    violation = independent_violation(p)
    if violation == "imaginary axis":
        # A stabilising controller with a finite norm exists; the infimum is
        # approached (regularised designs), certified, and said not attained.
        r = hinf_state_feedback(*state_feedback_args(p))
        assert not r.attained and "not attained" in r.note
        assert r.closed_loop_norm.upper <= r.gamma
        assert closed_loop_ab13dd(p, r.K) <= r.gamma * (1 + 1e-5)
        if lmi:
            cvxpy = pytest.importorskip("cvxpy")
            from lmi_reference import lmi_state_feedback

            ref = lmi_state_feedback(*state_feedback_args(p))
            if ref.status == cvxpy.OPTIMAL:
                assert r.gamma_opt <= closed_loop_ab13dd(p, ref.K) * (1 + 1e-2)
        return
    if violation is not None:
        with pytest.raises(AssumptionError, match=violation):
            hinf_state_feedback(*state_feedback_args(p))
        return
    r = hinf_state_feedback(*state_feedback_args(p))
    assert r.gamma_lower <= r.gamma_opt <= r.gamma
    # The bracket is within rtol, or the result names the levels it could not
    # decide (e.g. AC14: a mode the Riccati test is blind to fixes γ* = 100).
    undecided = r.gamma_undecided
    assert (r.gamma_opt <= r.gamma_lower * (1 + 1.01e-4) or r.gamma_lower == 0.0
            or (undecided[0] == r.gamma_lower and undecided[1] <= r.gamma_opt * (1 + 1.01e-4)))
    assert r.closed_loop_norm.upper <= r.gamma
    # AB13DD can sit a few 1e-6 above the true peak (see test_norms).
    assert closed_loop_ab13dd(p, r.K) <= r.gamma * (1 + 1e-5)
    if lmi:
        cvxpy = pytest.importorskip("cvxpy")
        from lmi_reference import lmi_state_feedback

        ref = lmi_state_feedback(*state_feedback_args(p))
        if ref.status != cvxpy.OPTIMAL:
            pytest.skip(f"{name}: the LMI solver reports {ref.status}")
        lmi_norm = closed_loop_ab13dd(p, ref.K)
        assert r.gamma_lower <= lmi_norm * (1 + 1e-8)
        assert r.gamma_opt <= ref.gamma * (1 + 1e-4)


@pytest.mark.parametrize("name", FAST)
def test_fast_subset(name):
    check_problem(name, lmi=True)


@pytest.mark.parametrize("name", FAST_ASSUMPTION)
def test_fast_assumption_violations(name):
    p = compleib_problem(name)
    assert independent_violation(p) is not None
    check_problem(name, lmi=independent_violation(p) == "imaginary axis")


@pytest.mark.slow
@pytest.mark.parametrize("name", compleib_names())
def test_every_problem(name):
    p = compleib_problem(name)
    small = p["A"].shape[0] <= 20
    check_problem(name, lmi=small)
