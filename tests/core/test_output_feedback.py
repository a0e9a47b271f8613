"""H∞ output feedback against SLICOT SB10AD (via slycot) on COMPleib, with
every controller's closed loop re-measured by SLICOT AB13DD."""

from __future__ import annotations

import numpy as np
import pytest
import slycot

import lvhinf
from lvhinf.core.output_feedback import closed_loop_output_feedback, hinf_output_feedback
from lvhinf.errors import AssumptionError, InfeasibleError
from reference_data import compleib_problem


def ab13dd(A, B, C, D):
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return np.inf
    value, _ = slycot.ab13dd("C", "I", "N", "D", n, m, p, A, np.eye(n), B, C, D, 1e-10)
    return float(value)


def sb10ad(P, gamma_start):
    A, B1, B2, C1, C2, D11, D12, D21 = (P[k] for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21"))
    n, nw, nu, nz, ny = A.shape[0], B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]
    B, C = np.hstack([B1, B2]), np.vstack([C1, C2])
    D = np.block([[D11, D12], [D21, np.zeros((ny, nu))]])
    gamma, Ak, Bk, Ck, Dk, *_ = slycot.sb10ad(n, nw + nu, nz + ny, nu, ny, gamma_start, A, B, C, D, job=3)
    achieved = ab13dd(*closed_loop_output_feedback(A, B1, B2, C1, C2, D11, D12, D21, Ak, Bk, Ck, Dk))
    return float(gamma), achieved


# The COMPleib problems up to 20 states that meet the assumptions (D12, D21 full
# rank, no imaginary-axis zeros, D11 = 0).
PROBLEMS = ["AC8", "HE5", "NN14", "EB4", "DIS5", "EB1", "EB2", "EB3"]


@pytest.mark.parametrize("name", PROBLEMS)
def test_against_sb10ad(name):
    P = compleib_problem(name)
    args = [P[k] for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")]
    r = hinf_output_feedback(*args)
    # Our certificate, re-measured by an independent norm (AB13DD).
    cl = closed_loop_output_feedback(*args, r.Ak, r.Bk, r.Ck, r.Dk)
    assert ab13dd(*cl) <= r.gamma * (1 + 1e-6)
    assert r.gamma_lower <= r.gamma_opt <= r.gamma
    assert r.spectral_radius < r.gamma**2
    gamma_sb, achieved_sb = sb10ad(P, 1e3 * r.gamma)
    # Rigorous check of our lower bound: no controller, SB10AD's included, can
    # do better than a level we declared infeasible.
    assert achieved_sb >= r.gamma_lower * (1 - 1e-6)
    if achieved_sb <= gamma_sb * (1 + 1e-4):
        # SB10AD's controller reaches its γ: the optima agree.
        assert r.gamma_opt == pytest.approx(gamma_sb, rel=2e-4)
    else:
        # SB10AD reports a γ its own controller does not reach (it happens, and
        # depends on its starting γ: here DIS5's closed loop is unstable, EB1's
        # norm is above the reported γ). That γ is not copied; ours is
        # certified and no worse than what SB10AD's controller achieves.
        assert r.gamma <= achieved_sb * (1 + 1e-6)


def test_public_name_and_fixed_gamma():
    P = compleib_problem("HE5")
    args = [P[k] for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")]
    assert lvhinf.hinf_output_feedback is hinf_output_feedback
    opt = hinf_output_feedback(*args)
    r = hinf_output_feedback(*args, gamma=2.0 * opt.gamma_opt)
    assert r.gamma == 2.0 * opt.gamma_opt
    assert ab13dd(*closed_loop_output_feedback(*args, r.Ak, r.Bk, r.Ck, r.Dk)) <= r.gamma
    with pytest.raises(InfeasibleError) as info:
        hinf_output_feedback(*args, gamma=0.5 * opt.gamma_lower)
    lo, hi = info.value.bracket
    assert lo <= opt.gamma_opt * (1 + 1e-3) and hi >= opt.gamma_lower * (1 - 1e-3)


def test_assumptions_are_named():
    P = compleib_problem("HE5")
    args = [P[k] for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")]
    bad = list(args)
    bad[5] = np.ones_like(args[5])
    with pytest.raises(AssumptionError, match="D11"):
        hinf_output_feedback(*bad)
    bad = list(args)
    bad[7] = np.zeros_like(args[7])
    with pytest.raises(AssumptionError, match="D21"):
        hinf_output_feedback(*bad)
