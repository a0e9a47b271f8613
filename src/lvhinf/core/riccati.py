"""Algebraic Riccati equations of H∞ and LQR state feedback, with checks.

For the plant ``ẋ = A x + B1 w + B2 u``, ``z = C1 x + D11 w + D12 u`` and the
cost ``‖z‖² - γ² ‖w‖²`` the H∞ state-feedback Riccati equation is

    Aᵀ X + X A + C1ᵀ C1 - (X B + S) R⁻¹ (Bᵀ X + Sᵀ) = 0,                (*)

    B = [B1  B2],   S = C1ᵀ [D11  D12],
    R = [D11ᵀD11 - γ² I   D11ᵀD12]
        [D12ᵀD11          D12ᵀD12].

The paper's Eq. 4 is the special case ``D11 = 0``, ``D12ᵀ [C1 D12] = [0 I]``:
then ``R = diag(-γ² I, I)``, ``S = 0`` and (*) reads
``XA + AᵀX - X (B2 B2ᵀ - γ⁻² B1 B1ᵀ) X + C1ᵀ C1 = 0``. The saddle point of the
game is ``[w; u] = -R⁻¹ (Bᵀ X + Sᵀ) x``; its u rows are the state-feedback gain
(``u = -K x``, paper Eq. 3: ``K = B2ᵀ X``), its w rows the worst disturbance.

A γ-suboptimal static state feedback exists iff γ > σ̄(D11) (u = -Kx cannot
touch the feedthrough), (*) has a stabilising solution (the closed loop with
the worst disturbance, ``A - B R⁻¹ (BᵀX + Sᵀ)``, is Hurwitz) and ``X ⪰ 0``
(Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, ch. 16-17).
The LQR equation is the limit γ → ∞ (drop the w block).

The equation is solved by SciPy's ``solve_continuous_are`` (ordered QZ of the
extended Hamiltonian pencil, which takes the indefinite R and the cross term
directly). Each solution is then checked here: relative residual, symmetry,
sign definiteness and closed-loop stability. A check that fails is an
existence failure (:class:`InfeasibleError`) only when one of the conditions
above fails beyond its computed error bound (eigenvalues proven on the axis;
X indefinite beyond round-off while its residual, a backward error, passes),
and a :class:`NumericalError` (undecided) otherwise; nothing unchecked is
returned.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from lvhinf._validate import readonly
from lvhinf.core._format import brief_matrix
from lvhinf.core.norms import is_hurwitz, stability_margin
from lvhinf.errors import InfeasibleError, NumericalError

__all__ = [
    "RiccatiSolution",
    "hinf_care",
    "lqr_care",
    "riccati_residual",
    "RESIDUAL_TOL",
    "PSD_TOL",
]

_EPS = np.finfo(float).eps
#: Largest accepted relative residual ‖(*)‖_F / (sum of the terms' norms).
RESIDUAL_TOL = 1e-8
#: X ⪰ 0 is accepted when λmin(X) ≥ -PSD_TOL ‖X‖₂.
PSD_TOL = 1e-9


@dataclass(frozen=True)
class RiccatiSolution:
    """A checked stabilising solution of the H∞ (or LQR) Riccati equation.

    Attributes
    ----------
    X : (n, n) ndarray
        Symmetric, ⪰ 0.
    K : (nu, n) ndarray
        State-feedback gain, ``u = -K x``.
    L : (nw, n) ndarray
        Worst-case disturbance gain, ``w = -L x`` (empty for LQR).
    gamma : float
        Level the equation was solved for (``inf`` for LQR).
    residual : float
        Relative Frobenius residual of the equation.
    asymmetry : float
        ``‖X - Xᵀ‖_F / ‖X‖_F`` of the solver's output before symmetrisation.
    min_eig : float
        ``λmin(X) / ‖X‖₂`` (≥ -PSD_TOL).
    closed_loop_poles : ndarray
        Eigenvalues of ``A - B R⁻¹(BᵀX + Sᵀ)`` (with the worst disturbance).
    stability_margin : float
        ``-max Re`` of those poles (> 0).
    cond : float
        Estimated relative condition number of X (``nan`` when not estimated):
        ``‖L⁻¹‖ (‖Q‖ + ‖X‖² ‖B R⁻¹ Bᵀ‖) / ‖X‖`` with L the closed-loop
        Lyapunov operator; relative perturbations of the data of size ε move
        X by about ``cond · ε``.
    """

    X: np.ndarray
    K: np.ndarray
    L: np.ndarray
    gamma: float
    residual: float
    asymmetry: float
    min_eig: float
    closed_loop_poles: np.ndarray
    stability_margin: float
    cond: float

    def __repr__(self) -> str:
        return (f"RiccatiSolution(γ = {self.gamma:.6g}, n = {self.X.shape[0]}, residual {self.residual:.2g}, "
                f"λmin(X)/‖X‖ {self.min_eig:.2g}, stability margin {self.stability_margin:.4g}, "
                f"cond {self.cond:.3g}, K {brief_matrix(self.K)})")


def _residual_terms(A, B, Q, R, S, X):
    """Residual matrix of (*) and the summed size of its terms."""
    XA = X @ A
    N = X @ B + S
    quad = N @ np.linalg.solve(R, N.T)
    scale = 2.0 * np.linalg.norm(XA) + np.linalg.norm(Q) + np.linalg.norm(quad)
    return XA.T + XA + Q - quad, scale


def riccati_residual(A, B, Q, R, S, X) -> float:
    """Relative residual of ``AᵀX + XA + Q - (XB + S) R⁻¹ (BᵀX + Sᵀ) = 0``.

    Relative to the size of the terms, so the measure is a backward error.
    """
    res, scale = _residual_terms(A, B, Q, R, S, X)
    return float(np.linalg.norm(res) / max(scale, np.finfo(float).tiny))


def _lyapunov_inverse_norm(Acl: np.ndarray, iterations: int = 4) -> float:
    """Power-iteration estimate of ‖L⁻¹‖₂ for L(Z) = Aclᵀ Z + Z Acl."""
    n = Acl.shape[0]
    rng = np.random.default_rng(12345)  # fixed: the estimate must be reproducible
    Z = rng.standard_normal((n, n))
    Z = Z + Z.T
    Z /= np.linalg.norm(Z)
    estimate = 0.0
    for _ in range(iterations):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # near-singular L: large estimate
            W = sla.solve_continuous_lyapunov(Acl.T, Z)  # L(W) = Z
            V = sla.solve_continuous_lyapunov(Acl, W)  # L*(V) = W
        norm_v = float(np.linalg.norm(V))
        if not math.isfinite(norm_v) or norm_v == 0.0:
            return math.inf
        estimate = math.sqrt(norm_v)
        Z = V / norm_v
    return estimate


def _newton_refine(A, B, Q, R, S, X, steps: int = 3):
    """Up to ``steps`` Newton steps ``Aclᵀ Δ + Δ Acl = -Res(X)``, kept while they help.

    Badly scaled plants (the paper mixes 1827 and 0.0003) leave the QZ
    solution with a residual far above round-off; one Newton step on the
    closed-loop Lyapunov equation usually restores it.
    """
    best = riccati_residual(A, B, Q, R, S, X)
    for _ in range(steps):
        if best <= 1e-14:
            break
        F = np.linalg.solve(R, B.T @ X + S.T)
        Acl = A - B @ F
        if not is_hurwitz(Acl):
            break
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # SciPy's near-singular note
            delta = sla.solve_continuous_lyapunov(Acl.T, -_residual_terms(A, B, Q, R, S, X)[0])
        candidate = X + 0.5 * (delta + delta.T)
        if not np.all(np.isfinite(candidate)):
            break
        res = riccati_residual(A, B, Q, R, S, candidate)
        if not res < 0.5 * best:
            break
        X, best = candidate, res
    return X, best


def _axis_eigenvalues(A, B, Q, R, S) -> tuple[np.ndarray, np.ndarray]:
    """(near, proven): ω ≥ 0 of the Hamiltonian's eigenvalues within their
    error bound of the imaginary axis, and of those *proven* on it.

    An eigenvalue λ̂ with first-order error bound r = 10 ε ‖H‖ / s (s its
    reciprocal condition number) is proven on the axis when |Re λ̂| ≤ r and no
    other computed eigenvalue lies within r + r' of it: the true eigenvalue μ
    in its disk has its mirror -μ̄ (a Hamiltonian's spectrum is symmetric
    about the axis) in the same disk, and a disk holding one eigenvalue makes
    μ = -μ̄. Near the axis but not isolated (a double eigenvalue, a pair about
    to meet) is undecided, not infeasible.
    """
    Ri_St = np.linalg.solve(R, S.T)
    A_t = A - B @ Ri_St
    H = np.block([[A_t, -B @ np.linalg.solve(R, B.T)], [-(Q - S @ Ri_St), -A_t.T]])
    lam, left, right = sla.eig(H, left=True, right=True)
    overlap = np.abs(np.sum(left.conj() * right, axis=0))
    overlap /= np.linalg.norm(left, axis=0) * np.linalg.norm(right, axis=0)
    bound = 10.0 * _EPS * float(np.linalg.norm(H)) / np.maximum(overlap, _EPS)
    near = np.abs(lam.real) <= np.maximum(bound, 1e-9 * np.abs(lam))
    proven = np.zeros(lam.size, bool)
    for i in np.flatnonzero(near):
        others = np.delete(np.arange(lam.size), i)
        proven[i] = abs(lam[i].real) <= bound[i] and bool(
            np.all(np.abs(lam[others] - lam[i]) > bound[others] + bound[i]))
    return np.unique(np.abs(lam[near].imag)), np.unique(np.abs(lam[proven].imag))


def _listed(omegas) -> str:
    return ", ".join(f"{w:.4g}" for w in omegas[:4])


def _schur_care(A, G, Q):
    """Stable invariant subspace of ``[[A, -G], [-Q, -Aᵀ]]`` by ordered real Schur.

    Laub's method, as a fallback free of SciPy's symmetry heuristic: the checks
    that follow judge the result by its residual, not by how it was found.
    """
    n = A.shape[0]
    H = np.block([[A, -G], [-Q, -A.T]])
    _, Z, sdim = sla.schur(H, output="real", sort="lhp")
    if sdim != n:
        raise np.linalg.LinAlgError(
            f"the Hamiltonian has {sdim} stable eigenvalues instead of {n}"
        )
    U1, U2 = Z[:n, :n], Z[n:, :n]
    if 1.0 / np.linalg.cond(U1) < _EPS:
        raise np.linalg.LinAlgError("the stable subspace is not a graph (U1 singular)")
    return np.linalg.solve(U1.T, U2.T).T


def _care_attempts(A, B, Q, R, S):
    """Yield candidate solutions of the general CARE from SciPy's solver.

    First with the cross term eliminated (``Ã = A - B R⁻¹ Sᵀ``,
    ``Q̃ = Q - S R⁻¹ Sᵀ``), then with SciPy's extended pencil taking S
    directly, then by an ordered Schur form of the Hamiltonian, then unbalanced. The variants are algebraically identical; they
    differ in round-off, and plants with repeated defective eigenvalues (e.g.
    COMPleib IH) defeat one but not another.
    """
    Ri_St = np.linalg.solve(R, S.T)
    A_t = A - B @ Ri_St
    Q_t = Q - S @ Ri_St
    Q_t = 0.5 * (Q_t + Q_t.T)
    variants = (
        lambda: sla.solve_continuous_are(A_t, B, Q_t, R),
        lambda: sla.solve_continuous_are(A, B, Q, R, s=S),
        lambda: _schur_care(A_t, B @ np.linalg.solve(R, B.T), Q_t),
        lambda: sla.solve_continuous_are(A_t, B, Q_t, R, balanced=False),
    )
    for solve in variants:
        try:
            with np.errstate(all="ignore"):
                X = solve()
        except (np.linalg.LinAlgError, ValueError) as exc:
            yield None, str(exc)
            continue
        if np.all(np.isfinite(X)):
            yield X, ""
        else:
            yield None, "the stable subspace of the Hamiltonian is not a graph"


def _solve_checked(A, B, Q, R, S, *, gamma, what, estimate_condition):
    """Solve the general CARE, run every check; return (X, F) and the checks.

    ``F = R⁻¹ (BᵀX + Sᵀ)`` is the saddle-point gain, ``[w; u] = -F x``.
    """
    X = None
    residual = math.inf
    failures = []
    for X_raw, message in _care_attempts(A, B, Q, R, S):
        if X_raw is None:
            failures.append(message)
            continue
        X_sym, res = _newton_refine(A, B, Q, R, S, 0.5 * (X_raw + X_raw.T))
        if res <= RESIDUAL_TOL:
            X, residual = X_sym, res
            x_norm = float(np.linalg.norm(X_raw))
            asymmetry = float(np.linalg.norm(X_raw - X_raw.T) / max(x_norm, np.finfo(float).tiny))
            break
        residual = min(residual, res)
        failures.append(f"relative residual {res:.3g}")
    if X is None:
        near, proven = _axis_eigenvalues(A, B, Q, R, S)
        if proven.size:
            raise InfeasibleError(
                f"{what}: the Hamiltonian has eigenvalues on the imaginary axis at "
                f"ω = {_listed(proven)} rad/s: no stabilising solution",
                gamma=gamma,
                gamma_lower=gamma,
                reason="the Hamiltonian has eigenvalues on the imaginary axis",
            )
        if near.size:
            raise NumericalError(
                f"{what}: the Hamiltonian has eigenvalues within their error bound of the imaginary axis at "
                f"ω = {_listed(near)} rad/s, not isolated enough to tell whether they are on it; undecided "
                "at this level"
            )
        if math.isfinite(residual):
            raise NumericalError(
                f"{what}: the Riccati solution fails its residual check (best relative "
                f"residual {residual:.3g} > {RESIDUAL_TOL:g}); the problem is too "
                "ill-conditioned at this level"
            )
        raise NumericalError(
            f"{what}: no solver found the stabilising solution ({'; '.join(dict.fromkeys(failures))}) although "
            "no Hamiltonian eigenvalue is near the imaginary axis; undecided at this level"
        )

    F = np.linalg.solve(R, B.T @ X + S.T)
    Acl = A - B @ F
    poles = np.linalg.eigvals(Acl)
    if not is_hurwitz(Acl):
        near, proven = _axis_eigenvalues(A, B, Q, R, S)
        if proven.size:
            raise InfeasibleError(
                f"{what}: the Riccati solution is not stabilising (closed-loop pole with real part "
                f"{-stability_margin(Acl):.3g}): the Hamiltonian has eigenvalues on the imaginary axis at "
                f"ω = {_listed(proven)} rad/s",
                gamma=gamma,
                gamma_lower=gamma,
                reason="the Hamiltonian has eigenvalues on the imaginary axis",
            )
        raise NumericalError(
            f"{what}: the computed solution is not stabilising (closed-loop pole with real part "
            f"{-stability_margin(Acl):.3g}), but no Hamiltonian eigenvalue is proven on the axis; undecided"
        )
    eig_x = np.linalg.eigvalsh(X)
    x2 = float(np.max(np.abs(eig_x)))
    G = B @ np.linalg.solve(R, B.T)
    q2 = float(np.linalg.norm(Q, 2))
    # X is "zero" below the round-off of its natural scale ‖Q‖ / rate, the rate
    # being ‖A‖ or sqrt(‖Q‖ ‖G‖) (the two ways the equation balances).
    rate = max(float(np.linalg.norm(A, 2)), math.sqrt(q2 * float(np.linalg.norm(G, 2))))
    floor = 1e6 * _EPS * q2 / max(rate, np.finfo(float).tiny)
    min_eig = float(eig_x[0] / x2) if x2 > 0.0 else 0.0
    if eig_x[0] < -(PSD_TOL * x2 + floor):
        # Indefinite beyond round-off, and X passed its residual check: X is
        # the exact stabilising solution of a plant within that backward error
        # of the given one, so γ is infeasible up to a perturbation of γ* of
        # the same relative size (≤ 1e-8; the bisection's rtol is far wider).
        raise InfeasibleError(
            f"{what}: the stabilising solution X is not positive semidefinite "
            f"(λmin(X)/‖X‖ = {min_eig:.3g}; residual {residual:.2g})",
            gamma=gamma,
            gamma_lower=gamma,
            reason="X is not positive semidefinite",
        )
    if asymmetry > 1e-6:
        raise NumericalError(f"{what}: the solver returned an asymmetric X ({asymmetry:.3g})")
    cond = math.nan
    if estimate_condition and x2 > 0.0:
        with np.errstate(over="ignore"):
            cond = _lyapunov_inverse_norm(Acl) * (q2 + x2**2 * float(np.linalg.norm(G, 2))) / x2
    checks = dict(
        residual=residual,
        asymmetry=asymmetry,
        min_eig=min_eig,
        closed_loop_poles=readonly(poles),
        stability_margin=stability_margin(Acl),
        cond=cond,
    )
    return X, F, checks


def _normalised_control(B2, D12):
    """``U`` with ``D12ᵀD12 = UᵀU``: ũ = U u has an identity weight."""
    return np.linalg.cholesky(D12.T @ D12).T


def hinf_care(A, B1, B2, C1, D12, D11, gamma: float, *, estimate_condition: bool = False):
    """Solve and check the H∞ state-feedback Riccati equation (*) at level γ.

    Inputs are assumed validated (finite float arrays of consistent shapes,
    D12 of full column rank); the public entry point
    :func:`lvhinf.hinf_state_feedback` does that.

    Returns
    -------
    RiccatiSolution

    Raises
    ------
    InfeasibleError
        Proven: γ ≤ σ̄(D11), Hamiltonian eigenvalues proven on the imaginary
        axis, or a stabilising solution that passes its residual check and is
        indefinite beyond round-off (the exact solution of a plant within the
        residual's backward error). No static state feedback reaches γ.
    NumericalError
        Undecided: a solution fails the residual or symmetry check, or an
        existence test falls within its error bound (the level is neither
        shown feasible nor infeasible).
    """
    nw = B1.shape[1]
    d11_norm = float(np.linalg.norm(D11, 2)) if D11.size else 0.0
    if not gamma > d11_norm * (1.0 + 1e-12):
        raise InfeasibleError(
            f"gamma = {gamma:.6g} is not above σ̄(D11) = {d11_norm:.6g}: a state "
            "feedback cannot change the direct feedthrough from w to z",
            gamma=gamma,
            gamma_lower=max(gamma, d11_norm),
            reason="gamma <= sigma_max(D11)",
        )
    # Solve in scaled variables w = γ w̃, ũ = U u: X is the same, but R stays
    # well conditioned for any γ (its w block is D11ᵀD11/γ² - I, u block I).
    U = _normalised_control(B2, D12)
    B2s = np.linalg.solve(U.T, B2.T).T
    D12s = np.linalg.solve(U.T, D12.T).T
    with np.errstate(over="ignore"):
        B = np.hstack([B1 / gamma, B2s])
        D1 = np.hstack([D11 / gamma, D12s])
    # Products of B1/γ must stay finite too (the Hamiltonian holds B1 B1ᵀ/γ²).
    big = max(float(np.linalg.norm(B1)), float(np.linalg.norm(D11)) if D11.size else 0.0)
    if not (np.all(np.isfinite(B)) and np.all(np.isfinite(D1))) or big / gamma > 1e150:
        raise NumericalError(
            f"gamma = {gamma:.3g} is so small against the data (‖B1‖ = {big:.3g}) that B1/gamma overflows: "
            "this level cannot be tested"
        )
    R = D1.T @ D1
    R[:nw, :nw] -= np.eye(nw)
    X, F, checks = _solve_checked(
        A,
        B,
        C1.T @ C1,
        R,
        C1.T @ D1,
        gamma=gamma,
        what=f"H∞ Riccati equation at gamma = {gamma:.6g}",
        estimate_condition=estimate_condition,
    )
    K = np.linalg.solve(U, F[nw:])
    L = F[:nw] / gamma  # w̃ = γ w = -F_w x
    return RiccatiSolution(X=readonly(X), K=readonly(K), L=readonly(L), gamma=float(gamma), **checks)


def lqr_care(A, B2, C1, D12, *, estimate_condition: bool = False) -> RiccatiSolution:
    """Solve and check the LQR equation, the γ → ∞ limit of (*).

    ``AᵀX + XA + C1ᵀC1 - (XB2 + C1ᵀD12)(D12ᵀD12)⁻¹(B2ᵀX + D12ᵀC1) = 0``.
    """
    U = _normalised_control(B2, D12)
    B2s = np.linalg.solve(U.T, B2.T).T
    D12s = np.linalg.solve(U.T, D12.T).T
    try:
        X, F, checks = _solve_checked(
            A,
            B2s,
            C1.T @ C1,
            np.eye(B2.shape[1]),
            C1.T @ D12s,
            gamma=math.inf,
            what="LQR Riccati equation",
            estimate_condition=estimate_condition,
        )
    except InfeasibleError as exc:
        # Under the checked assumptions the LQR solution always exists, so a
        # failure here is numerical, not an infeasible γ.
        raise NumericalError(f"{exc} (the assumptions were checked, so this is numerical)") from None
    K = np.linalg.solve(U, F)
    return RiccatiSolution(
        X=readonly(X), K=readonly(K), L=readonly(np.zeros((0, A.shape[0]))), gamma=math.inf, **checks
    )
