"""Recovering the performance weights the paper did not state.

The paper gives X∞ (Eqs. 12, 14) and the gain K (Eq. 15) but not the C, D of
its Eq. 1 beyond ``Dᵀ[C D] = [0 I]``. With z = [C x̂; u] and Q = CᵀC its
Eq. 4 reads

    XA + AᵀX - X S X + Q = 0,    S = B Bᵀ - γ⁻² Bw Bwᵀ,

so a symmetric X *implies* a weight, Q(X) = -(XA + AᵀX - XSX)
(:func:`implied_state_weight`), and X is the design of that weight exactly
when Q(X) ⪰ 0 and A - S X is Hurwitz. The paper prints X to four decimals, so
the question is not "which Q gives the printed X" but "is there an X that
rounds to the printed one (and whose gain BᵀX rounds to the printed K) with
Q(X) ⪰ 0?". :func:`recover_weight` answers it directly in X-space — a
six-parameter minimax problem, no Riccati solve inside the loop — and then
checks the answer independently: the checked Riccati solver, given Q(X*), must
return X* itself. Agreement is counted in half-units of the printed last digit
(1 means "rounds to the printed value").

:func:`fit_weights` is the forward least-squares fit over a *diagonal* Q (the
usual textbook choice), kept to show how far that structure is from the
paper's numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize as so

from lvhinf._validate import readonly
from lvhinf.core.hinf import hinf_state_feedback
from lvhinf.core.norms import NormResult
from lvhinf.core.riccati import riccati_residual
from lvhinf.errors import InputError, LvhinfError, NumericalError
from lvhinf.vehicle.body import TrackingErrorPlant

__all__ = [
    "WeightFit",
    "WeightRecovery",
    "assess_weight",
    "implied_state_weight",
    "fit_weights",
    "recover_weight",
    "weight_matrices",
    "weight_factor",
    "PRINTED_HALF_UNIT",
]

#: Half a unit of the fourth decimal: the paper's printing precision.
PRINTED_HALF_UNIT = 5e-5
_IU = np.triu_indices(3)
#: Smallest eigenvalue the recovered Q keeps, relative to ‖Q‖ (Q ≻ 0 strictly,
#: so the Riccati problem stays well posed; far below anything the digits see).
_MIN_EIG_REL = 1e-9


@dataclass(frozen=True)
class WeightFit:
    """The diagonal weight whose design comes closest to the printed X (and K)."""

    Q: np.ndarray  # 3x3 diagonal state weight
    X: np.ndarray  # Riccati solution with that weight (checked)
    K: np.ndarray  # its gain, u = -K x̂
    X_units: np.ndarray  # |X - X_paper| in half-units of the printed last digit
    K_units: np.ndarray | None
    max_units: float


@dataclass(frozen=True)
class WeightRecovery:
    """A weight reproducing a printed design, and how closely.

    ``X`` and ``K`` come from the checked Riccati solver with ``Q`` (not from
    the optimiser), so the agreement figures are independent of it.
    """

    gamma: float
    Q: np.ndarray  # recovered state weight, Q = CᵀC ≻ 0
    C: np.ndarray  # a factor of Q (rows of the performance output)
    X: np.ndarray  # stabilising Riccati solution with Q (checked)
    K: np.ndarray  # u = -K x̂, K = BᵀX
    X_paper: np.ndarray
    K_paper: np.ndarray | None
    X_units: np.ndarray  # |X - X_paper| / half-unit, entry by entry
    K_units: np.ndarray | None
    max_units: float  # over X (and K): <= 1 means every printed digit is reproduced
    within_rounding: bool
    printed_min_eig: float  # smallest eigenvalue of Q(X_paper): < 0 -> printed X exact for no weight
    published_residual: float  # relative residual of X_paper in Eq. 4 with Q
    Q_spread: np.ndarray  # half-width of Q(X) over X in the rounding box of X_paper (first order + bound)
    closed_loop_norm: NormResult  # ‖T_zw‖∞ of the recovered design (certificate)
    diagonal: WeightFit  # best diagonal weight, for comparison
    half_unit: float


def weight_factor(Q: np.ndarray) -> np.ndarray:
    """A 3x3 ``C`` with ``CᵀC = Q``: the upper-triangular Cholesky factor when
    Q ≻ 0 (z1 weights ∫e, e and vz, z3 only vz), else an eigen-factor."""
    Q = 0.5 * (Q + Q.T)
    try:
        return np.linalg.cholesky(Q).T
    except np.linalg.LinAlgError:
        lam, V = np.linalg.eigh(Q)
        return np.sqrt(np.maximum(lam, 0.0))[:, None] * V.T


def weight_matrices(Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(C1, D12)`` with C1ᵀC1 = Q and a unit control weight (Dᵀ[C D] = [0 I])."""
    C1 = np.vstack([weight_factor(Q), np.zeros((1, 3))])
    D12 = np.array([[0.0], [0.0], [0.0], [1.0]])
    return C1, D12


def _S(plant: TrackingErrorPlant, gamma: float) -> np.ndarray:
    return plant.B @ plant.B.T - plant.Bw @ plant.Bw.T / gamma**2


def implied_state_weight(plant: TrackingErrorPlant, gamma: float, X) -> np.ndarray:
    """The Q for which ``X`` solves paper Eq. 4 exactly (symmetrised)."""
    X = np.asarray(X, dtype=float)
    A = plant.A
    Q = -(X @ A + A.T @ X - X @ _S(plant, gamma) @ X)
    return 0.5 * (Q + Q.T)


def _design(plant, gamma, Q):
    C1, D12 = weight_matrices(Q)
    return hinf_state_feedback(plant.A, plant.Bw, plant.B, C1, D12, gamma=gamma)


def _checked_printed(X_paper, K_paper):
    Xp = np.asarray(X_paper, dtype=float)
    if Xp.shape != (3, 3) or not np.all(np.isfinite(Xp)):
        raise InputError(f"X_paper must be a finite 3x3 matrix; got shape {Xp.shape}")
    if not np.allclose(Xp, Xp.T, rtol=0.0, atol=0.0):
        raise InputError("X_paper must be symmetric (a Riccati solution is)")
    if K_paper is None:
        return Xp, None
    Kp = np.asarray(K_paper, dtype=float)
    if Kp.size != 3 or not np.all(np.isfinite(Kp)):
        raise InputError(f"K_paper must be a finite 1x3 gain; got shape {Kp.shape}")
    return Xp, Kp.reshape(1, 3)


def fit_weights(plant: TrackingErrorPlant, gamma: float, X_paper, *, K_paper=None,
                half_unit: float = PRINTED_HALF_UNIT) -> WeightFit:
    """Least-squares fit of a diagonal Q to the printed X (and K), in half-units."""
    Xp, Kp = _checked_printed(X_paper, K_paper)
    size = 6 + (0 if Kp is None else 3)

    def residuals(log_q):
        try:
            r = _design(plant, gamma, np.diag(np.exp(log_q)))
        except LvhinfError:
            return np.full(size, 1e3)  # infeasible at this γ with this weight
        res = ((r.X - Xp) / half_unit)[_IU]
        return res if Kp is None else np.concatenate([res, ((r.K - Kp) / half_unit).ravel()])

    starts = [np.log([1.0, 1.0, 1e-6]), np.log([1.0, 1.0, 1e-4]), np.log([0.1, 1.0, 1e-8]), np.log([3.0, 2.0, 1e-6])]
    best = min((so.least_squares(residuals, x0, x_scale="jac", max_nfev=300) for x0 in starts), key=lambda f: f.cost)
    Q = np.diag(np.exp(best.x))
    r = _design(plant, gamma, Q)
    x_units = np.abs(r.X - Xp) / half_unit
    k_units = None if Kp is None else np.abs(r.K - Kp) / half_unit
    worst = float(x_units.max() if k_units is None else max(x_units.max(), k_units.max()))
    return WeightFit(Q=readonly(Q), X=r.X, K=r.K, X_units=readonly(x_units),
                     K_units=None if k_units is None else readonly(k_units), max_units=worst)


def _sym(d: np.ndarray) -> np.ndarray:
    D = np.zeros((3, 3))
    D[_IU] = d
    return D + np.triu(D, 1).T


def _q_spread(plant, gamma, X, half_unit) -> np.ndarray:
    """Half-width of Q(X + h D) - Q(X) over symmetric D with |D_ij| <= 1.

    Q(X + hD) = Q(X) - h (DA + AᵀD - DSX - XSD) + h² DSD: the linear part is
    bounded entry by entry by the sum of the magnitudes of its coefficients,
    the quadratic part by h² ‖S‖₂ ‖D‖₂² <= 9 h² ‖S‖₂.
    """
    A, S = plant.A, _S(plant, gamma)
    spread = np.zeros((3, 3))
    for i, j in zip(*_IU):
        E = np.zeros((3, 3))
        E[i, j] = E[j, i] = 1.0
        spread += np.abs(E @ A + A.T @ E - E @ S @ X - X @ S @ E)
    return half_unit * spread + 9.0 * half_unit**2 * np.linalg.norm(S, 2)


def recover_weight(
    plant: TrackingErrorPlant,
    gamma: float,
    X_paper,
    *,
    K_paper=None,
    half_unit: float = PRINTED_HALF_UNIT,
    seed: int = 0,
) -> WeightRecovery:
    """The PSD weight whose design is closest to a printed X∞ (and gain K).

    Minimises, over symmetric X, the largest deviation ``max |X - X_paper|``
    and ``max |BᵀX - K_paper|`` in half-units of the printed last digit,
    subject to ``Q(X) ⪰ 0`` (with a tiny relative floor on its smallest
    eigenvalue). The starting points are the best diagonal weight's design (a
    feasible point, so a weight is always found) and seeded perturbations of
    the printed X. The result is then re-derived by the checked Riccati solver
    from Q alone; a disagreement raises :class:`NumericalError`.
    """
    Xp, Kp = _checked_printed(X_paper, K_paper)
    diagonal = fit_weights(plant, gamma, Xp, K_paper=Kp, half_unit=half_unit)
    B = plant.B
    q_scale = max(float(np.linalg.norm(implied_state_weight(plant, gamma, Xp), 2)), np.finfo(float).tiny)
    floor = _MIN_EIG_REL * q_scale

    def X_of(d):
        return Xp + half_unit * _sym(d)

    def constraints(v):
        d, t = v[:6], v[6]
        parts = [t - d, t + d]
        if Kp is not None:
            k = ((B.T @ X_of(d) - Kp) / half_unit).ravel()
            parts += [t - k, t + k]
        lam = np.linalg.eigvalsh(implied_state_weight(plant, gamma, X_of(d)))[0]
        return np.concatenate(parts + [[lam / floor - 1.0]])

    d_diag = ((diagonal.X - Xp) / half_unit)[_IU]
    rng = np.random.default_rng(seed)
    starts = [np.append(d_diag, diagonal.max_units)]
    starts += [np.append(rng.uniform(-1.0, 1.0, 6), 2.0) for _ in range(6)]
    best = None
    for v0 in starts:
        fit = so.minimize(lambda v: v[6], v0, method="SLSQP",
                          constraints=[{"type": "ineq", "fun": constraints}],
                          options={"maxiter": 500, "ftol": 1e-12})
        if np.min(constraints(fit.x)) < -1e-6:
            continue  # not a feasible point
        if best is None or fit.x[6] < best[6]:
            best = fit.x
    if best is None:  # pragma: no cover - the diagonal start is feasible
        best = starts[0]
    Q = implied_state_weight(plant, gamma, X_of(best[:6]))
    lam, V = np.linalg.eigh(Q)
    Q = (V * np.maximum(lam, floor)) @ V.T  # clip round-off below the floor
    Q = 0.5 * (Q + Q.T)
    result = _assessed(plant, gamma, Q, Xp, Kp, half_unit, diagonal)
    X_star = X_of(best[:6])
    if np.max(np.abs(result.X - X_star)) > 1e-3 * half_unit + 1e-9 * np.max(np.abs(X_star)):
        raise NumericalError(
            "weight recovery: the Riccati solution for the recovered weight differs from the optimiser's X "
            f"by {np.max(np.abs(result.X - X_star)):.2g}; the recovered weight is not reported"
        )
    return result


def assess_weight(
    plant: TrackingErrorPlant,
    gamma: float,
    Q,
    X_paper,
    *,
    K_paper=None,
    half_unit: float = PRINTED_HALF_UNIT,
) -> WeightRecovery:
    """A given weight ``Q`` judged as :func:`recover_weight` judges its own:
    its design by the checked Riccati solver, the deviations from the printed
    X∞ (and K) in half-units, the spread and the certificate.

    The minimax optimum of :func:`recover_weight` is a value, not a point:
    where several weights reach it, the one an optimiser returns depends on
    its version. A shipped weight is therefore certified by assessing it and
    comparing its ``max_units`` with the recovery's, not its Q with the
    recovered Q."""
    Xp, Kp = _checked_printed(X_paper, K_paper)
    Q = np.asarray(Q, dtype=float)
    if Q.shape != (3, 3) or not np.all(np.isfinite(Q)) or not np.allclose(Q, Q.T, rtol=1e-12, atol=0.0):
        raise InputError(f"Q must be a finite symmetric 3x3 weight; got shape {Q.shape}")
    if np.min(np.linalg.eigvalsh(Q)) < 0.0:
        raise InputError("Q must be positive semidefinite (a state weight)")
    diagonal = fit_weights(plant, gamma, Xp, K_paper=Kp, half_unit=half_unit)
    return _assessed(plant, gamma, 0.5 * (Q + Q.T), Xp, Kp, half_unit, diagonal)


def _assessed(plant, gamma, Q, Xp, Kp, half_unit, diagonal) -> WeightRecovery:
    design = _design(plant, gamma, Q)  # independent: the checked Riccati solver from Q alone
    x_units = np.abs(design.X - Xp) / half_unit
    k_units = None if Kp is None else np.abs(design.K - Kp) / half_unit
    worst = float(x_units.max() if k_units is None else max(x_units.max(), k_units.max()))
    Bb = np.hstack([plant.Bw, plant.B])
    R = np.diag([-(gamma**2), -(gamma**2), 1.0])
    return WeightRecovery(
        gamma=float(gamma), Q=readonly(Q), C=readonly(weight_factor(Q)), X=design.X, K=design.K,
        X_paper=readonly(Xp), K_paper=None if Kp is None else readonly(Kp),
        X_units=readonly(x_units), K_units=None if k_units is None else readonly(k_units),
        max_units=worst, within_rounding=worst <= 1.0,
        printed_min_eig=float(np.linalg.eigvalsh(implied_state_weight(plant, gamma, Xp))[0]),
        published_residual=riccati_residual(plant.A, Bb, Q, R, np.zeros((3, 3)), Xp),
        Q_spread=readonly(_q_spread(plant, gamma, Xp, half_unit)),
        closed_loop_norm=design.closed_loop_norm, diagonal=diagonal, half_unit=float(half_unit),
    )
