"""Independent reference for the optimal state-feedback γ: an LMI solved by cvxpy.

Bounded real lemma with the change of variables Y = P⁻¹, W = K Y (Boyd, El
Ghaoui, Feron & Balakrishnan, *Linear Matrix Inequalities in System and Control
Theory*, SIAM 1994, §7.5): u = -K x gives ‖T_zw‖∞ < γ iff there are Y ≻ 0 and W
with

    [ AY + YAᵀ - B2W - WᵀB2ᵀ   B1     (C1Y - D12W)ᵀ ]
    [ B1ᵀ                      -γI    D11ᵀ          ]  ≺ 0.
    [ C1Y - D12W               D11    -γI           ]

Used only in tests: it shares nothing with the Riccati code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LmiResult:
    gamma: float
    K: np.ndarray
    status: str


def lmi_state_feedback(A, B1, B2, C1, D12, D11=None, *, margin=1e-7) -> LmiResult:
    import cvxpy as cp

    nx, nw = B1.shape
    nu = B2.shape[1]
    nz = C1.shape[0]
    if D11 is None:
        D11 = np.zeros((nz, nw))
    Y = cp.Variable((nx, nx), symmetric=True)
    W = cp.Variable((nu, nx))
    g = cp.Variable()
    CY = C1 @ Y - D12 @ W
    top = A @ Y + Y @ A.T - B2 @ W - W.T @ B2.T
    M = cp.bmat(
        [
            [top, B1, CY.T],
            [B1.T, -g * np.eye(nw), D11.T],
            [CY, D11, -g * np.eye(nz)],
        ]
    )
    size = nx + nw + nz
    cons = [Y >> margin * np.eye(nx), 0.5 * (M + M.T) << -margin * np.eye(size)]
    prob = cp.Problem(cp.Minimize(g), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        return LmiResult(np.nan, np.full((nu, nx), np.nan), f"solver_error: {exc}")
    K = W.value @ np.linalg.inv(Y.value) if Y.value is not None else np.full((nu, nx), np.nan)
    return LmiResult(float(g.value) if g.value is not None else np.nan, K, prob.status)
