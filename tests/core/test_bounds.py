"""The γ bracket is proven: on seeded random unstable plants the reported
lower bound never exceeds what an independent LMI controller achieves (its
closed-loop norm by SLICOT's AB13DD), and γ_opt, documented as shown
feasible, is accepted as a fixed level."""

from __future__ import annotations

import numpy as np
import pytest

from lvhinf import hinf_output_feedback, hinf_state_feedback

cvxpy = pytest.importorskip("cvxpy")
slycot = pytest.importorskip("slycot")


def random_plant(seed: int, n: int = 5):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) + 0.5 * np.eye(n)  # unstable, as a rule
    B1, B2 = rng.standard_normal((n, 2)), rng.standard_normal((n, 2))
    C1 = np.vstack([rng.standard_normal((2, n)), np.zeros((2, n))])
    D12 = np.vstack([np.zeros((2, 2)), np.eye(2)])
    return A, B1, B2, C1, D12


def ab13dd(A, B, C):
    n = A.shape[0]
    value, _ = slycot.ab13dd("C", "I", "N", "Z", n, B.shape[1], C.shape[0], A, np.eye(n), B, C,
                             np.zeros((C.shape[0], B.shape[1])), 1e-10)
    return float(value)


def check_lower_bound_is_sound(seeds):
    from lmi_reference import lmi_state_feedback

    checked = 0
    for seed in seeds:
        A, B1, B2, C1, D12 = random_plant(seed)
        r = hinf_state_feedback(A, B1, B2, C1, D12, rtol=1e-6)
        assert r.gamma_lower <= r.gamma_opt <= r.gamma, seed
        ref = lmi_state_feedback(A, B1, B2, C1, D12)
        if ref.status != cvxpy.OPTIMAL or not np.all(np.isfinite(ref.K)):
            continue
        Acl = A - B2 @ ref.K
        if np.max(np.linalg.eigvals(Acl).real) >= 0.0:
            continue
        achieved = ab13dd(Acl, B1, C1 - D12 @ ref.K)
        assert r.gamma_lower <= achieved * (1 + 1e-9), (seed, r, achieved)
        checked += 1
    assert checked >= 0.8 * len(seeds)


def test_the_lower_bound_never_exceeds_an_lmi_controller():
    # Seeds 10, 23 and 33 were among those where a failed numerical check
    # used to count as infeasibility (lower bound above the LMI's level).
    check_lower_bound_is_sound([10, 23, 33, *range(40, 58)])


@pytest.mark.slow
def test_the_lower_bound_never_exceeds_an_lmi_controller_on_hundreds_of_plants():
    check_lower_bound_is_sound(range(400))


@pytest.mark.parametrize("seed", [0, 10, 23, 33, 123, 128])
def test_gamma_opt_is_accepted_as_a_fixed_level(seed):
    A, B1, B2, C1, D12 = random_plant(seed)
    r = hinf_state_feedback(A, B1, B2, C1, D12, rtol=1e-6)
    fixed = hinf_state_feedback(A, B1, B2, C1, D12, gamma=r.gamma_opt)
    assert fixed.closed_loop_norm.upper <= r.gamma_opt
    assert ab13dd(A - B2 @ fixed.K, B1, C1 - D12 @ fixed.K) <= r.gamma_opt * (1 + 1e-6)


@pytest.mark.parametrize("seed", [0, 33])
def test_output_feedback_gamma_opt_is_accepted_and_its_bound_is_below_it(seed):
    A, B1, B2, C1, D12 = random_plant(seed)
    rng = np.random.default_rng(seed + 1000)
    C2 = rng.standard_normal((2, 5))
    B1n = np.hstack([B1, np.zeros((5, 2))])
    D21 = np.hstack([np.zeros((2, 2)), 0.1 * np.eye(2)])
    D11 = np.zeros((4, 4))
    r = hinf_output_feedback(A, B1n, B2, C1, C2, D11, D12, D21, rtol=1e-5)
    assert r.gamma_lower <= r.gamma_opt
    fixed = hinf_output_feedback(A, B1n, B2, C1, C2, D11, D12, D21, gamma=r.gamma_opt)
    assert fixed.closed_loop_norm.upper <= r.gamma_opt
