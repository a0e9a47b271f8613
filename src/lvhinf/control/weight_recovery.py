"""Recovering the performance weights the paper did not state.

The paper gives X∞ (Eqs. 12, 14) and the gain K (Eq. 15) but not the C, D of
its Eq. 1 beyond ``Dᵀ[C D] = [0 I]``. With z = [C1 x̂; u] and a state weight
Q = C1ᵀC1, its Eq. 4 reads

    XA + AᵀX - X (B Bᵀ - γ⁻² Bw Bwᵀ) X + Q = 0,

so a published X *implies* a Q (:func:`implied_state_weight`); that Q must be
positive semidefinite for the printed X to be a solution at all. And the
forward problem — which Q makes the checked Riccati solution closest to the
printed X (and K) — is a small least-squares fit (:func:`fit_weights`), over a
diagonal Q or a full Q = LLᵀ. The misfit is measured entry by entry against
the printed precision (four decimals: half a unit is 5e-5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize as so

from lvhinf._validate import readonly
from lvhinf.core.hinf import hinf_state_feedback
from lvhinf.core.riccati import riccati_residual
from lvhinf.errors import InputError, LvhinfError
from lvhinf.vehicle.body import TrackingErrorPlant

__all__ = ["WeightFit", "implied_state_weight", "fit_weights", "weight_matrices", "PRINTED_HALF_UNIT"]

#: Half a unit of the fourth decimal: the paper's printing precision.
PRINTED_HALF_UNIT = 5e-5


@dataclass(frozen=True)
class WeightFit:
    """The weight whose design comes closest to the printed X (and K)."""

    structure: str
    Q: np.ndarray  # 3x3 state weight C1ᵀC1
    X: np.ndarray  # Riccati solution with that weight (checked)
    K: np.ndarray  # its gain, u = -K x̂
    X_rel_error: np.ndarray  # (X - X_paper) / max(|X_paper|, 5e-5), entry by entry
    K_rel_error: np.ndarray | None
    max_rel_error: float  # over X (and K) entries
    max_printed_units: float  # max |X - X_paper| (and K) in half-units of the 4th decimal
    published_residual: float  # relative Riccati residual of the printed X with this Q


def weight_matrices(Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(C1, D12)`` with C1ᵀC1 = Q and a unit control weight (Dᵀ[C D] = [0 I])."""
    lam, V = np.linalg.eigh(0.5 * (Q + Q.T))
    C = np.sqrt(np.maximum(lam, 0.0))[:, None] * V.T
    C1 = np.vstack([C, np.zeros((1, 3))])
    D12 = np.array([[0.0], [0.0], [0.0], [1.0]])
    return C1, D12


def implied_state_weight(plant: TrackingErrorPlant, gamma: float, X) -> np.ndarray:
    """The Q for which ``X`` solves paper Eq. 4 exactly (symmetrised)."""
    X = np.asarray(X, dtype=float)
    A, B, Bw = plant.A, plant.B, plant.Bw
    Q = -(X @ A + A.T @ X - X @ (B @ B.T - Bw @ Bw.T / gamma**2) @ X)
    return 0.5 * (Q + Q.T)


def _design(plant, gamma, Q):
    C1, D12 = weight_matrices(Q)
    r = hinf_state_feedback(plant.A, plant.Bw, plant.B, C1, D12, gamma=gamma)
    return r.X, r.K


def _q_from(params, structure):
    if structure == "diagonal":
        return np.diag(np.exp(params))
    L = np.zeros((3, 3))
    L[np.tril_indices(3)] = params
    L[np.diag_indices(3)] = np.exp(np.diag(L))
    return L @ L.T


def fit_weights(
    plant: TrackingErrorPlant,
    gamma: float,
    X_paper,
    *,
    K_paper=None,
    structure: str = "diagonal",
    starts=None,
) -> WeightFit:
    """Least-squares fit of Q to the printed X (and K), relative to the printed precision."""
    if structure not in ("diagonal", "full"):
        raise InputError(f"structure must be 'diagonal' or 'full'; got {structure!r}")
    Xp = np.asarray(X_paper, float)
    Kp = None if K_paper is None else np.asarray(K_paper, float).reshape(1, 3)
    iu = np.triu_indices(3)
    # Misfit in units of the printed precision: a weight consistent with every
    # printed digit has residuals within ±1 (half a unit of the 4th decimal).
    x_scale = np.maximum(np.abs(Xp), PRINTED_HALF_UNIT)
    k_scale = None if Kp is None else np.maximum(np.abs(Kp), PRINTED_HALF_UNIT)
    unit = PRINTED_HALF_UNIT
    size = 6 + (0 if Kp is None else 3)

    def residuals(params):
        try:
            X, K = _design(plant, gamma, _q_from(params, structure))
        except LvhinfError:
            return np.full(size, 1e3)  # infeasible at the paper's γ with this weight
        r = ((X - Xp) / unit)[iu]
        if Kp is not None:
            r = np.concatenate([r, ((K - Kp) / unit).ravel()])
        return r

    if starts is None:
        diag_starts = [np.log([1.0, 1.0, 1e-6]), np.log([1.0, 1.0, 1e-4]), np.log([0.1, 1.0, 1e-8]), np.log([3.0, 2.0, 1e-6])]
        if structure == "diagonal":
            starts = diag_starts
        else:
            diagonal = fit_weights(plant, gamma, Xp, K_paper=Kp, structure="diagonal")
            d = np.sqrt(np.maximum(np.diag(diagonal.Q), 1e-300))
            # tril order: (0,0), (1,0), (1,1), (2,0), (2,1), (2,2)
            seed = np.array([np.log(d[0]), 0.0, np.log(d[1]), 0.0, 0.0, np.log(d[2])])
            starts = [seed]
    best = None
    for x0 in starts:
        fit = so.least_squares(residuals, x0, x_scale="jac", max_nfev=300)
        if best is None or fit.cost < best.cost:
            best = fit
    Q = _q_from(best.x, structure)
    X, K = _design(plant, gamma, Q)
    x_err = (X - Xp) / x_scale
    k_err = None if Kp is None else (K - Kp) / k_scale
    worst = float(np.max(np.abs(x_err)))
    if k_err is not None:
        worst = max(worst, float(np.max(np.abs(k_err))))
    units = float(np.max(np.abs(X - Xp))) / PRINTED_HALF_UNIT
    if Kp is not None:
        units = max(units, float(np.max(np.abs(K - Kp))) / PRINTED_HALF_UNIT)
    A, B, Bw = plant.A, plant.B, plant.Bw
    Bb = np.hstack([Bw, B])
    R = np.diag([-(gamma**2), -(gamma**2), 1.0])
    published = riccati_residual(A, Bb, Q, R, np.zeros((3, 3)), Xp)
    return WeightFit(
        structure=structure, Q=readonly(Q), X=X, K=K, X_rel_error=readonly(x_err),
        K_rel_error=None if k_err is None else readonly(k_err), max_rel_error=worst, max_printed_units=units,
        published_residual=published,
    )
