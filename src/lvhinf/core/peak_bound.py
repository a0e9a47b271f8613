"""The smallest peak input that keeps a time-varying linear system within
state bounds: a linear programme, and its dual certificate.

For the affine LTV system

    ẋ = A(t) x + B(t) u + d(t),    x(t0) = x0,    u(t0) = u0,

on a time grid t0 < t1 < ... < tK, find the input with the smallest peak

    s* = min over u of  max_k |u(tk)|
         subject to |x_i(tk)| <= b_i  (the bounded states, k >= 1)
                    |u(tk+1) - u(tk)| <= r (tk+1 - tk)   (a rate limit).

No causality and no law structure are imposed: s* bounds from below the
peak input of *every* controller, linear or not, scheduled or not, that
keeps the states within their bounds on the same disturbance. The dynamics
are discretised by the trapezoidal rule with u linear between the nodes
(implicit, A-stable, second order), so s* is the bound of the discretised
problem; the state bounds hold at the nodes.

The programme is solved by HiGHS (:func:`scipy.optimize.linprog`; its
interior-point method, then its dual simplex if that ends undecided or
fails the checks below). The
number is not reported on the solver's word: :func:`min_peak_input` checks
the returned multipliers for dual feasibility and recomputes the dual
objective from them, which by weak duality bounds the programme's minimum
from below (:attr:`PeakBound.dual_bound`); it must equal the primal peak to
a tolerance, else :class:`NumericalError`. It also recomputes the one-step
defects of the solution from the dynamics directly (not from the programme's
assembled rows) and checks the state bounds. (Integrating the optimal input
forward again is no check: an open-loop unstable airframe multiplies the
solver's 1e-7 tolerances by e^(λ t).)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from lvhinf._validate import named_errors
from lvhinf.errors import InputError, NumericalError

__all__ = ["PeakBound", "min_peak_input", "trapezoid_defects"]

#: Relative agreement required between the primal peak and the dual bound.
DUAL_TOLERANCE = 1e-6
#: HiGHS's interior-point method first (2-3x faster than the simplex on
#: these banded programmes), its dual simplex if that ends undecided or its
#: answer fails the checks (an interior point short of a vertex).
_METHODS = ("highs-ipm", "highs-ds")
#: Tighter than HiGHS's 1e-7 defaults: the airframe's unstable, lightly
#: scaled rows otherwise leave defects of 1e-6 in the rate-error row.
_OPTIONS = {"primal_feasibility_tolerance": 1e-9, "dual_feasibility_tolerance": 1e-9}
_IPM_OPTIONS = {**_OPTIONS, "ipm_optimality_tolerance": 1e-10}


@dataclass(frozen=True)
class PeakBound:
    """The programme's answer. ``feasible`` False: no input within the rate
    limit keeps the states within their bounds (``peak`` is inf)."""

    feasible: bool
    peak: float  # s*, the smallest achievable max |u(tk)| (inf if infeasible)
    dual_bound: float  # the weak-duality bound recomputed from the multipliers (inf if infeasible)
    t: np.ndarray  # (K+1,)
    u: np.ndarray | None  # (K+1,) an optimal input (None if infeasible)
    x: np.ndarray | None  # (K+1, n) its states
    message: str = ""


def _as_stack(name: str, a, shape: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.shape != shape:
        raise InputError(f"{name} must have shape {shape}; got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} has non-finite entries")
    return a


def trapezoid_defects(t, A, B, d, x, u) -> np.ndarray:
    """The one-step defects of states ``x`` (K+1, n) under input ``u``:
    (I - h/2 A_{k+1}) x_{k+1} - (I + h/2 A_k) x_k - h/2 (B_k u_k + d_k +
    B_{k+1} u_{k+1} + d_{k+1}), (K, n); zero for the discretised dynamics."""
    t = np.asarray(t, float)
    h2 = 0.5 * np.diff(t)[:, None]
    ax = np.einsum("kij,kj->ki", A, x)
    return (x[1:] - h2 * ax[1:]) - (x[:-1] + h2 * ax[:-1]) \
        - h2 * (B[:-1] * u[:-1, None] + d[:-1] + B[1:] * u[1:, None] + d[1:])


@named_errors
def min_peak_input(t, A, B, d, *, x0, state_bounds: dict[int, float], u0: float = 0.0,
                   rate_limit: float = math.inf) -> PeakBound:
    """s*, the smallest peak |u| over the grid ``t`` that keeps ``|x_i| <=
    state_bounds[i]`` at every node after the first (see the module).

    ``A`` (K+1, n, n), ``B`` (K+1, n) and ``d`` (K+1, n) on the nodes;
    ``rate_limit`` bounds |u̇| (per second; inf: none)."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise InputError("the time grid must be a strictly increasing array of at least two finite times")
    K1 = t.size
    A = np.asarray(A, dtype=float)
    if A.ndim != 3 or A.shape[0] != K1 or A.shape[1] != A.shape[2]:
        raise InputError(f"A must be stacked on the {K1} nodes as (K+1, n, n); got {A.shape}")
    n = A.shape[1]
    A = _as_stack("A", A, (K1, n, n))
    B = _as_stack("B", B, (K1, n))
    d = _as_stack("d", d, (K1, n))
    x0 = _as_stack("x0", x0, (n,))
    if not math.isfinite(u0):
        raise InputError(f"u0 must be finite; got {u0!r}")
    if not (rate_limit > 0):
        raise InputError(f"the rate limit must be > 0 (inf: none); got {rate_limit!r}")
    bounds_of = {}
    for i, b in state_bounds.items():
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n:
            raise InputError(f"state_bounds: state index {i!r} is not one of 0..{n - 1}")
        if not (math.isfinite(b) and b > 0):
            raise InputError(f"state_bounds[{i}] must be a positive finite bound; got {b!r}")
        if abs(x0[i]) > b:
            raise InputError(f"the initial state x0[{i}] = {x0[i]:g} is outside its bound {b:g}")
        bounds_of[int(i)] = float(b)

    nv = n + 1  # per node: x (n), u
    n_var = K1 * nv + 1
    s_col = n_var - 1
    h2 = 0.5 * np.diff(t)
    # Equality rows: node k -> k+1, n rows each.
    rows, cols, vals = [], [], []
    base = np.arange(K1 - 1) * n
    for i in range(n):
        for j in range(n):
            # x_k: -(δij + h2 A_k[i, j]); x_{k+1}: δij - h2 A_{k+1}[i, j]
            rows.append(base + i)
            cols.append(np.arange(K1 - 1) * nv + j)
            vals.append(-(float(i == j)) - h2 * A[:-1, i, j])
            rows.append(base + i)
            cols.append(np.arange(1, K1) * nv + j)
            vals.append(float(i == j) - h2 * A[1:, i, j])
        rows.append(base + i)
        cols.append(np.arange(K1 - 1) * nv + n)
        vals.append(-h2 * B[:-1, i])
        rows.append(base + i)
        cols.append(np.arange(1, K1) * nv + n)
        vals.append(-h2 * B[1:, i])
    A_eq = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=((K1 - 1) * n, n_var))
    b_eq = (h2[:, None] * (d[:-1] + d[1:])).ravel()
    # Inequality rows: ±u_k - s <= 0; ±(u_{k+1} - u_k) <= r h.
    uc = np.arange(K1) * nv + n
    k_idx = np.arange(K1)
    r_list = [np.concatenate([k_idx, k_idx, K1 + k_idx, K1 + k_idx])]
    c_list = [np.concatenate([uc, np.full(K1, s_col), uc, np.full(K1, s_col)])]
    v_list = [np.concatenate([np.ones(K1), -np.ones(K1), -np.ones(K1), -np.ones(K1)])]
    b_list = [np.zeros(2 * K1)]
    n_ub = 2 * K1
    if math.isfinite(rate_limit):
        m = np.arange(K1 - 1)
        for sign in (1.0, -1.0):
            r_list.append(np.concatenate([n_ub + m, n_ub + m]))
            c_list.append(np.concatenate([uc[1:], uc[:-1]]))
            v_list.append(np.concatenate([np.full(K1 - 1, sign), np.full(K1 - 1, -sign)]))
            b_list.append(rate_limit * 2.0 * h2)
            n_ub += K1 - 1
    A_ub = sp.csr_matrix((np.concatenate(v_list), (np.concatenate(r_list), np.concatenate(c_list))),
                         shape=(n_ub, n_var))
    b_ub = np.concatenate(b_list)
    lower = np.full(n_var, -np.inf)
    upper = np.full(n_var, np.inf)
    for i, b in bounds_of.items():
        lower[nv + i::nv][:K1 - 1] = -b
        upper[nv + i::nv][:K1 - 1] = b
    lower[:n], upper[:n] = x0, x0
    lower[n] = upper[n] = u0
    lower[s_col] = 0.0
    c = np.zeros(n_var)
    c[s_col] = 1.0
    failure = None
    for method in _METHODS:
        res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=np.column_stack([lower, upper]),
                      method=method, options=_IPM_OPTIONS if method == "highs-ipm" else _OPTIONS)
        if res.status == 2:
            return PeakBound(False, math.inf, math.inf, t, None, None, "no input within the rate limit keeps the "
                             "states within their bounds")
        if res.status != 0:
            failure = NumericalError(f"the peak-input programme did not solve: {res.message}")
            continue
        try:
            peak, dual, u, x = _checked(res, c, A_ub, b_ub, A_eq, b_eq, lower, upper, t, A, B, d, bounds_of,
                                        n, nv, K1, uc, s_col)
        except NumericalError as exc:  # an interior point short of a vertex: the simplex next
            failure = exc
            continue
        return PeakBound(True, peak, dual, t, u, x)
    raise failure


def _checked(res, c, A_ub, b_ub, A_eq, b_eq, lower, upper, t, A, B, d, bounds_of, n, nv, K1, uc, s_col):
    """(peak, dual bound, u, x) of a solved programme, or NumericalError: the
    dual certificate, the dynamics' one-step defects and the state bounds."""
    z = res.x
    peak = float(z[s_col])
    dual = _dual_bound(c, A_ub, b_ub, A_eq, b_eq, lower, upper, res)
    scale = max(1.0, abs(peak))
    if not abs(dual - peak) <= DUAL_TOLERANCE * scale + 1e-9:
        raise NumericalError(f"the peak-input programme's dual certificate {dual:.9g} does not match its "
                             f"peak {peak:.9g}")
    u = z[uc]
    x = z[:K1 * nv].reshape(K1, nv)[:, :n]
    defect = np.abs(trapezoid_defects(t, A, B, d, x, u))
    size = 1.0 + np.max(np.abs(x), axis=0) + np.max(np.abs(d), axis=0) * float(np.max(np.diff(t)))
    if np.any(defect > 1e-5 * size):  # an assembly error is O(1); the solver's tolerances are far below this
        k, i = np.unravel_index(int(np.argmax(defect / size)), defect.shape)
        raise NumericalError(f"the peak-input programme's solution misses the dynamics at node {k + 1}, state {i} "
                             f"(defect {defect[k, i]:.3g})")
    for i, b in bounds_of.items():
        worst = float(np.max(np.abs(x[1:, i])))
        if worst > b * (1.0 + 1e-6) + 1e-6:  # HiGHS holds bounds to its 1e-7 feasibility tolerance, scaled
            raise NumericalError(f"the peak-input programme's solution takes state {i} to {worst:.6g}, beyond its "
                                 f"bound {b:.6g}")
    return peak, dual, u, x


def _dual_bound(c, A_ub, b_ub, A_eq, b_eq, lower, upper, res) -> float:
    """Weak duality from HiGHS's multipliers: with λ_ub <= 0, the residual
    reduced cost ρ = c - A_ubᵀ λ_ub - A_eqᵀ λ_eq is split on the finite
    bounds (ρ_i >= 0 on a lower bound, <= 0 on an upper one); the dual
    objective b_ubᵀ λ_ub + b_eqᵀ λ_eq + Σ ρ_i (l_i or u_i) bounds the minimum
    from below. A negative multiplier or a reduced cost on an infinite bound
    beyond round-off is a certificate failure (NumericalError)."""
    lam_ub = np.minimum(np.asarray(res.ineqlin.marginals, float), 0.0)
    lam_eq = np.asarray(res.eqlin.marginals, float)
    rho = c - A_ub.T @ lam_ub - A_eq.T @ lam_eq
    scale = 1.0 + float(np.max(np.abs(lam_ub), initial=0.0)) + float(np.max(np.abs(lam_eq), initial=0.0))
    fixed = lower == upper
    on_lower = (rho > 0) & ~fixed
    on_upper = (rho < 0) & ~fixed
    if np.any(on_lower & ~np.isfinite(lower)) or np.any(on_upper & ~np.isfinite(upper)):
        bad = np.abs(rho[(on_lower & ~np.isfinite(lower)) | (on_upper & ~np.isfinite(upper))]).max()
        if bad > 1e-6 * scale:
            raise NumericalError(f"the peak-input programme's multipliers are not dual feasible (reduced cost "
                                 f"{bad:.3g} on an unbounded variable)")
    lo = np.where(np.isfinite(lower), lower, 0.0)
    up = np.where(np.isfinite(upper), upper, 0.0)
    term = np.where(fixed | on_lower, rho * lo, np.where(on_upper, rho * up, 0.0))
    return float(b_ub @ lam_ub + b_eq @ lam_eq + np.sum(term))
