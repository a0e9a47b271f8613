"""H∞ state-feedback synthesis with optimal-γ search and certification.

Pipeline (each step below is a function or a commented block):

1. validate shapes and values, check the assumptions (D12 full column rank,
   (A, B2) stabilisable, no imaginary-axis zeros from u to z);
2. fixed γ: solve and check the Riccati equation (``riccati.hinf_care``);
   ``gamma=None``: bracket the optimum (upper end from the LQR controller's
   closed-loop norm, lower end σ̄(D11) or a descent by decades) and bisect
   geometrically, ``γ = sqrt(γ_lo γ_hi)``, the iteration count fixed up front;
3. build ``K`` from the saddle point (paper Eq. 3 in the special case);
4. certify: the closed-loop ‖T_zw‖∞ of ``u = -K x``, computed by the
   independent level-set algorithm of ``norms.hinf_norm_peak``, must not exceed
   the γ reported; otherwise nothing is returned.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as sla

from lvhinf._validate import as_matrix, as_positive_float, named_errors, readonly
from lvhinf.core import assumptions
from lvhinf.core._format import brief_matrix
from lvhinf.core.norms import NormResult, hinf_norm_peak, in_states as _in_states, state_balance
from lvhinf.core.riccati import RiccatiSolution, hinf_care, lqr_care
from lvhinf.errors import InfeasibleError, InputError, LvhinfError, NumericalError

__all__ = ["StateFeedbackResult", "hinf_state_feedback", "closed_loop_state_feedback", "DEFAULT_BACKOFF"]

#: After the search, K is computed at ``γ_opt (1 + DEFAULT_BACKOFF)``. At the
#: optimum itself X (and so K) can be unbounded; 1 % above it the gains stay
#: moderate while the performance given up is 1 % of γ.
DEFAULT_BACKOFF = 1e-2


@dataclass(frozen=True)
class StateFeedbackResult:
    """Result of :func:`hinf_state_feedback`.

    Attributes
    ----------
    K : (nu, nx) ndarray
        Gain of the control law ``u = -K x``.
    gamma : float
        The level the controller was designed for and certified at: the
        closed-loop ``‖T_zw‖∞`` of ``u = -K x`` is ≤ ``gamma``.
    X : (nx, nx) ndarray
        The Riccati solution at ``gamma`` (symmetric, ⪰ 0).
    gamma_lower : float
        Largest γ proven infeasible by an existence test beyond its error
        bound (σ̄(D11) or 0 if none was); a level that fails only numerically
        never counts. With a search, γ* lies in ``[gamma_lower, gamma_opt]``.
    gamma_opt : float
        Smallest γ shown feasible: the optimum to ``rtol`` after a search, the
        given γ otherwise.
    closed_loop_norm : NormResult
        The certificate: ``closed_loop_norm.upper ≤ gamma``.
    closed_loop_poles : ndarray
        Eigenvalues of ``A - B2 K``.
    riccati : RiccatiSolution
        The checked Riccati solution behind ``X`` and ``K`` (residual,
        conditioning, worst-case disturbance gain ``L``, w = -L x).
    iterations : int
        Riccati solves used by the search (0 for a fixed γ).
    backoff : float
        ``gamma / gamma_opt - 1`` (0 for a fixed γ).
    gamma_undecided : (float, float) or None
        Levels above ``gamma_lower`` the search could neither show feasible
        (a certified controller) nor infeasible (the Riccati solution failed
        its numerical checks, or its controller failed certification): the
        bracket is then wider than ``rtol``, and this says where and why it
        could not be closed. None when every level tested was decided.
    attained : bool
        False when (A, B2, C1, D12) has invariant zeros on the imaginary
        axis: every stabilising controller has a finite norm, but the
        infimum γ* is approached, not reached, and the Riccati test does not
        apply. The controller is then designed on a regularised plant (z
        extended by ε x, ε decreasing until γ stops improving) and certified
        on the given one; ``gamma_opt`` is the best certified level found,
        ``gamma_lower`` only σ̄(D11) (or 0), and ``note`` says so.
    note : str
        What the result's numbers mean when that is not the usual (see
        ``attained``).
    """

    K: np.ndarray
    gamma: float
    X: np.ndarray
    gamma_lower: float
    gamma_opt: float
    closed_loop_norm: NormResult
    closed_loop_poles: np.ndarray
    riccati: RiccatiSolution
    iterations: int
    backoff: float
    gamma_undecided: tuple[float, float] | None = None
    attained: bool = True
    note: str = ""

    def __repr__(self) -> str:
        if self.iterations:
            level = (f"γ = {self.gamma:.6g} ({100 * self.backoff:.3g} % above γ*, γ* in "
                     f"[{self.gamma_lower:.6g}, {self.gamma_opt:.6g}])")
            if self.gamma_undecided is not None:
                level += f", levels {self.gamma_undecided[0]:.6g} to {self.gamma_undecided[1]:.6g} undecided"
        else:
            level = f"γ = {self.gamma:.6g} (given)"
        if not self.attained:
            level += ", the infimum is not attained"
        return (f"StateFeedbackResult({level}, ‖T_zw‖∞ ≤ {self.closed_loop_norm.upper:.6g}, "
                f"K {brief_matrix(self.K, digits=6)})")


@dataclass(frozen=True)
class _Plant:
    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    D12: np.ndarray
    D11: np.ndarray


def _validated_plant(A, B1, B2, C1, D12, D11) -> _Plant:
    A = as_matrix(A, "A")
    nx = A.shape[0]
    if A.shape[1] != nx:
        raise InputError(f"A must be square; got shape {A.shape}")
    if nx == 0:
        raise InputError("A is empty: the plant has no states")
    B1 = as_matrix(B1, "B1", rows=nx)
    B2 = as_matrix(B2, "B2", rows=nx)
    C1 = as_matrix(C1, "C1", cols=nx)
    nz = C1.shape[0]
    D12 = as_matrix(D12, "D12", rows=nz, cols=B2.shape[1])
    if D11 is None:
        D11 = readonly(np.zeros((nz, B1.shape[1])))
    else:
        D11 = as_matrix(D11, "D11", rows=nz, cols=B1.shape[1])
    for name, size in (("B1", B1.shape[1]), ("B2", B2.shape[1]), ("C1", nz)):
        if size == 0:
            what = {"B1": "columns (no disturbance)", "B2": "columns (no control)", "C1": "rows (no performance output)"}
            raise InputError(f"{name} has no {what[name]}: the H∞ problem is empty")
    return _Plant(A, B1, B2, C1, D12, D11)


def _check_assumptions(p: _Plant) -> bool:
    """Raise for a violated assumption; return whether (A, B2, C1, D12) is
    free of imaginary-axis zeros (with them a controller exists, the
    infimum is not attained: :func:`_regularised`)."""
    assumptions.check_full_column_rank(
        p.D12,
        "D12",
        "the control is not penalised in every direction",
        "add a control weight (a row of D12 for each input)",
    )
    assumptions.check_stabilizable(p.A, p.B2, "B2")
    return not assumptions.imaginary_axis_zeros(p.A, p.B2, p.C1, p.D12)


def closed_loop_state_feedback(A, B1, B2, C1, D12, D11, K):
    """State-space matrices of T_zw under ``u = -K x``: (A - B2K, B1, C1 - D12K, D11)."""
    return A - B2 @ K, B1, C1 - D12 @ K, D11


FEASIBLE, INFEASIBLE, UNDECIDED = "feasible", "infeasible", "undecided"


def _balanced_care(p: _Plant, gamma: float) -> RiccatiSolution | None:
    """The Riccati equation solved again in balanced state coordinates
    (x = T x̃, T diagonal from ``scipy.linalg.matrix_balance``) and mapped back
    (X = T⁻ᵀ X̃ T⁻¹, K = K̃ T⁻¹): a retry for a level whose solution failed
    its numerical checks. None if balancing changes nothing or fails too."""
    _, (scale, _) = sla.matrix_balance(p.A, permute=False, separate=True)
    if np.all(scale == 1.0):
        return None
    Ti = 1.0 / scale
    try:
        sol = hinf_care(Ti[:, None] * p.A * scale, Ti[:, None] * p.B1, Ti[:, None] * p.B2, p.C1 * scale, p.D12,
                        p.D11, gamma)
    except NumericalError:
        return None
    return replace(sol, X=readonly(Ti[:, None] * sol.X * Ti), K=readonly(sol.K * Ti), L=readonly(sol.L * Ti))


def _try(p: _Plant, gamma: float, slack: float = 0.0):
    """Feasibility test at γ: (status, (solution, certificate) or None).

    FEASIBLE: the Riccati solution passes its checks *and* its controller
    reaches ``γ (1 + slack)`` by the independent norm computation, so the
    bracket's upper end is backed by a controller. (Just above γ* the central
    controller's norm approaches γ and round-off in K can lift it a hair
    above; ``slack`` absorbs that.) INFEASIBLE: an existence condition fails
    beyond its error bound (:func:`~lvhinf.core.riccati.hinf_care`); only this
    may raise the lower bound. UNDECIDED: the solution fails its numerical
    checks (also in balanced coordinates), or its controller misses γ (e.g.
    an uncontrollable mode on the edge of the axis fixes ‖T_zw‖ at a value
    the Riccati solver does not see, COMPleib AC14).
    """
    try:
        sol = hinf_care(p.A, p.B1, p.B2, p.C1, p.D12, p.D11, gamma)
    except InfeasibleError:
        return INFEASIBLE, None
    except NumericalError:
        try:
            sol = _balanced_care(p, gamma)
        except InfeasibleError:
            return INFEASIBLE, None
        if sol is None:
            return UNDECIDED, None
    norm = _certify(p, sol)
    if not norm.upper <= gamma * (1.0 + slack):
        return UNDECIDED, None
    return FEASIBLE, (sol, norm)


def _certify(p: _Plant, sol: RiccatiSolution) -> NormResult:
    Acl, Bcl, Ccl, Dcl = closed_loop_state_feedback(p.A, p.B1, p.B2, p.C1, p.D12, p.D11, sol.K)
    return hinf_norm_peak(Acl, Bcl, Ccl, Dcl)


def _result(p, sol, norm, *, gamma_lower, gamma_opt, iterations, undecided=None):
    poles = np.linalg.eigvals(p.A - p.B2 @ sol.K)
    return StateFeedbackResult(
        K=sol.K,
        gamma=sol.gamma,
        X=sol.X,
        gamma_lower=float(gamma_lower),
        gamma_opt=float(gamma_opt),
        closed_loop_norm=norm,
        closed_loop_poles=readonly(poles),
        riccati=sol,
        iterations=iterations,
        backoff=sol.gamma / gamma_opt - 1.0 if gamma_opt > 0.0 else 0.0,
        gamma_undecided=undecided,
    )


#: A given γ whose central controller misses γ by round-off (γ just above γ*)
#: is designed at these relative steps below it, each certified against γ.
_FIXED_STEPS = (0.0, 1e-9, 1e-7, 1e-5, 1e-4, 1e-3)


def _at_level(p: _Plant, gamma: float) -> StateFeedbackResult:
    """A controller certified at the given γ, or a named error.

    The central controller at γ; if it misses γ by round-off (just above γ*
    the gains grow without bound), controllers designed a hair below γ, each
    certified against γ itself. InfeasibleError only when γ is proven
    infeasible; a level that cannot be decided is a NumericalError that says
    so, with the optimum's bracket."""
    reason = ""
    for step in _FIXED_STEPS:
        level = gamma / (1.0 + step)
        try:
            sol = hinf_care(p.A, p.B1, p.B2, p.C1, p.D12, p.D11, level, estimate_condition=True)
        except InfeasibleError as exc:
            if step == 0.0:
                lo, hi, _ = _bracket(p, gamma)
                raise InfeasibleError(
                    f"gamma = {gamma:.6g} is infeasible for state feedback ({exc}); "
                    f"the optimum lies in [{lo:.6g}, {hi:.6g}]",
                    gamma=gamma, gamma_feasible=hi, gamma_lower=max(lo, gamma) if gamma < hi else lo,
                    reason=exc.reason,
                ) from None
            break  # lower levels are infeasible too
        except NumericalError as exc:
            reason = reason or str(exc)
            sol = _balanced_care(p, level)
            if sol is None:
                continue
        norm = _certify(p, sol)
        if norm.upper <= gamma:
            return _result(p, replace(sol, gamma=gamma) if step else sol, norm, gamma_lower=0.0, gamma_opt=gamma,
                           iterations=0)
        reason = reason or (f"its central controller's closed-loop norm is {norm.value:.6g} by the independent "
                            "level-set computation")
    lo, hi, best = _bracket(p, gamma)
    if best is not None:  # the search's own controller may reach γ (γ = a reported gamma_opt, say)
        norm = _certify(p, best)
        if norm.upper <= gamma:
            return _result(p, replace(best, gamma=gamma), norm, gamma_lower=0.0, gamma_opt=gamma, iterations=0)
    if lo >= gamma:
        raise InfeasibleError(f"gamma = {gamma:.6g} is infeasible for state feedback; the optimum lies in "
                              f"[{lo:.6g}, {hi:.6g}]", gamma=gamma, gamma_feasible=hi, gamma_lower=lo,
                              reason="a higher level was proven infeasible")
    raise NumericalError(
        f"gamma = {gamma:.6g}: no controller certified at this level ({reason}); the level is not proven "
        f"infeasible, and the optimum lies in [{lo:.6g}, {hi:.6g}]"
        + (f": ask for a level nearer {hi:.6g}" if math.isfinite(hi) else ": no level was certified; the plant may be "
           "beyond what the Riccati method resolves in double precision")
    )


def _bracket(p: _Plant, gamma: float):
    """(gamma_lower, gamma_opt, the search's controller or None) of a fine search."""
    try:
        lo, hi, sol, _, _ = _search(p, 1e-6)
    except NumericalError:
        return 0.0, math.inf, None  # the bracket is unknown
    return lo, hi, sol


def _negligible_gain(p: _Plant, lqr: RiccatiSolution) -> float:
    """A closed-loop norm below this is round-off of u cancelling z.

    Reference: the norm from w to the uncancelled part C1 x of z in the same
    loop; a T_zw 1e-10 times smaller than that is cancellation to round-off.
    """
    Acl = p.A - p.B2 @ lqr.K
    reference = hinf_norm_peak(Acl, p.B1, p.C1).upper
    d11 = float(np.linalg.norm(p.D11, 2)) if p.D11.size else 0.0
    return 1e-10 * (reference + d11)


def bisect_levels(attempt, lo: float, hi: float, best, proven: float, found: list, rtol: float):
    """The bisection both syntheses share: (proven, hi, best, solves, gap).

    ``attempt(γ)`` returns (FEASIBLE | INFEASIBLE | UNDECIDED, trial). Start:
    ``hi`` feasible with ``best``, ``lo`` the search's lower end, ``proven``
    the largest level proven infeasible, ``found`` the undecided levels so
    far. First a geometric bisection to hi/lo ≤ 1 + rtol/2 (the count known
    up front; with a certificate slack of rtol/2, γ_opt/γ_lower ≤ 1 + rtol),
    where an undecided level steers upward like an infeasible one but only a
    proven one raises ``proven``. Then the levels left undecided above the
    proven bound are bisected for a level proven infeasible (which decides
    every level below it) or one with a certified controller (every level
    above it). ``gap``: (proven, the largest still undecided level) or None.
    """
    solves = 0
    count = max(0, math.ceil(math.log2(max(math.log(hi / lo), 1e-300) / math.log1p(0.5 * rtol))))
    for _ in range(count):
        gamma = math.sqrt(lo * hi)
        status, trial = attempt(gamma)
        solves += 1
        if status == FEASIBLE:
            hi, best = gamma, trial
        else:
            lo = gamma
            if status == INFEASIBLE:
                proven = gamma
            else:
                found.append(gamma)
    a, b = proven, max(found, default=0.0)
    for _ in range(16 if b > a > 0.0 else 0):
        if b / a <= 1.0 + 0.5 * rtol:
            break
        gamma = math.sqrt(a * b)
        status, trial = attempt(gamma)
        solves += 1
        if status == INFEASIBLE:
            proven = a = gamma
        elif status == FEASIBLE:
            hi, best, b = gamma, trial, gamma
        else:
            found.append(gamma)
            b = gamma
    left = [u for u in found if proven < u < hi]
    return proven, hi, best, solves, ((proven, max(left)) if left else None)


def _search(p: _Plant, rtol: float):
    """Bracket and bisect γ*: (gamma_lower, gamma_opt, solution, solves, undecided).

    ``gamma_opt`` is the certified closed-loop norm of the controller at the
    smallest feasible level found, so a controller reaching it exists;
    ``gamma_lower`` is the largest level *proven* infeasible; ``undecided`` is
    (gamma_lower, the largest undecided level) when a level above the lower
    bound could not be decided, else None. An undecided level steers the
    bisection upward (the certified upper end is what it can still improve)
    but never raises the lower bound; afterwards a few bisection steps over
    the undecided range try to prove its levels infeasible.
    """
    solves = 0
    # Upper end: the LQR controller reaches its own closed-loop norm, and the
    # Riccati condition is necessary and sufficient, so any γ above it is
    # feasible. This bracket comes from the problem, not from a fixed 1e100.
    lqr = lqr_care(p.A, p.B2, p.C1, p.D12)
    lqr_norm = _certify(p, lqr).upper
    if lqr_norm <= _negligible_gain(p, lqr):
        # u can cancel z altogether (C1 lies in the range of D12, D11 = 0):
        # γ* = 0 and the LQR controller attains it to round-off.
        return 0.0, lqr_norm, None, solves, None
    slack = 0.5 * rtol
    hi = lqr_norm * (1.0 + 1e-3)
    best = None
    for _ in range(30):
        status, best = _try(p, hi, slack)
        solves += 1
        if status == FEASIBLE:
            break
        hi *= 2.0
    if best is None:
        raise NumericalError(
            "hinf_state_feedback: no γ up to "
            f"{hi:.3g} passed the Riccati checks although the LQR controller reaches "
            f"{lqr_norm:.6g}; the problem is too ill-conditioned for the Riccati method"
        )
    # Lower end: γ ≤ σ̄(D11) is infeasible. Without D11, descend by decades.
    proven = float(np.linalg.norm(p.D11, 2)) if p.D11.size else 0.0
    undecided = 0.0
    lo = proven
    if lo <= 0.0:
        gamma = hi
        for _ in range(16):
            gamma /= 10.0
            status, trial = _try(p, gamma, slack)
            solves += 1
            if status == FEASIBLE:
                hi, best = gamma, trial
                continue
            lo = gamma
            if status == INFEASIBLE:
                proven = gamma
            else:
                undecided = gamma
            break
        if lo <= 0.0:
            # γ* is below 1e-16 of the LQR level: T_zw can be made ~ 0.
            return 0.0, max(hi, best[1].upper), best[0], solves, None
    found = [undecided] if undecided > 0.0 else []
    proven, hi, best, more, gap = bisect_levels(lambda g: _try(p, g, slack), lo, hi, best, proven, found, rtol)
    solves += more
    return proven, max(hi, best[1].upper), best[0], solves, gap


@named_errors
def hinf_state_feedback(
    A,
    B1,
    B2,
    C1,
    D12,
    D11=None,
    *,
    gamma: float | None = None,
    rtol: float = 1e-4,
    backoff: float = DEFAULT_BACKOFF,
) -> StateFeedbackResult:
    """H∞ state feedback ``u = -K x`` with ``‖T_zw‖∞ ≤ γ``, certified.

    Plant: ``ẋ = A x + B1 w + B2 u``, ``z = C1 x + D11 w + D12 u``; the
    controller sees the whole state x.

    Parameters
    ----------
    A : (nx, nx) array_like
    B1 : (nx, nw) array_like
        Disturbance input matrix.
    B2 : (nx, nu) array_like
        Control input matrix.
    C1 : (nz, nx) array_like
    D12 : (nz, nu) array_like
        Must have full column rank (every control direction is weighted).
    D11 : (nz, nw) array_like, optional
        Direct feedthrough from w to z; zero when omitted.
    gamma : float, optional
        Performance level. When omitted, the optimal γ* is searched.
    rtol : float
        Relative width of the final bracket ``[gamma_lower, gamma_opt]`` of the
        search.
    backoff : float
        After a search the controller is designed at ``gamma_opt (1 + backoff)``
        so that its gains stay bounded (at γ* itself they can be infinite).
        Pass 0 for the controller at ``gamma_opt``.

    Returns
    -------
    StateFeedbackResult
        ``K``, the certified ``gamma``, ``X``, ``gamma_lower`` and more.

    Raises
    ------
    InputError
        Shapes that do not fit, NaN or inf entries, γ not positive.
    AssumptionError
        D12 rank-deficient, or (A, B2) not stabilisable. (An invariant zero
        of (A, B2, C1, D12) on the imaginary axis is not an error: see
        ``StateFeedbackResult.attained``.)
    InfeasibleError
        The given γ is infeasible; ``.bracket`` holds the optimum's bracket
        (found by a quick search) and ``.gamma_feasible`` its upper end.
    NumericalError
        A solution failed its checks, or its controller failed certification.

    Examples
    --------
    >>> import numpy as np
    >>> from lvhinf import hinf_state_feedback, hinf_norm
    >>> A = np.array([[0.0, 1.0], [2.0, -1.0]])      # an unstable plant
    >>> B1 = np.array([[0.0], [1.0]]); B2 = np.array([[0.0], [1.0]])
    >>> C1 = np.array([[1.0, 0.0], [0.0, 0.0]]); D12 = np.array([[0.0], [1.0]])
    >>> res = hinf_state_feedback(A, B1, B2, C1, D12)
    >>> bool(res.gamma_lower <= res.gamma_opt <= res.gamma)
    True
    >>> T = (A - B2 @ res.K, B1, C1 - D12 @ res.K)
    >>> bool(hinf_norm(*T) <= res.gamma)
    True
    """
    p = _validated_plant(A, B1, B2, C1, D12, D11)
    rtol = as_positive_float(rtol, "rtol")
    try:
        backoff = float(backoff)
    except (TypeError, ValueError):
        raise InputError(f"backoff must be a number in [0, 1); got {backoff!r}") from None
    if not 0.0 <= backoff < 1.0:
        raise InputError(f"backoff must lie in [0, 1); got {backoff!r}")
    if gamma is not None:
        gamma = as_positive_float(gamma, "gamma")
    scale = plant_scales(p.A, p.B1, p.B2, p.C1, p.D12, p.D11)
    if scale is not None:  # extreme magnitudes: solve the exactly scaled problem, report in the given units
        q = _Plant(*scale.state_feedback(p.A, p.B1, p.B2, p.C1, p.D12, p.D11))
        with scale.errors_in_given_units():
            return scale.unscale_state_feedback(_solve(q, None if gamma is None else gamma / scale.gain, rtol,
                                                       backoff))
    return _solve(p, gamma, rtol, backoff)


def _solve(p: _Plant, gamma: float | None, rtol: float, backoff: float) -> StateFeedbackResult:
    try:
        regular = _check_assumptions(p)
        if not regular:
            return _regularised(p, gamma, rtol, backoff)
        if gamma is not None:
            return _at_level(p, gamma)
        return _optimal(p, rtol, backoff)
    except LvhinfError:
        raise
    except (ValueError, OverflowError, np.linalg.LinAlgError, ZeroDivisionError) as exc:
        raise NumericalError(f"hinf_state_feedback: the problem is numerically singular in double precision "
                             f"({type(exc).__name__}: {str(exc)[:100]}); check the plant's units and weights") from None


#: Data within 2^±SCALE_FREE of unit size is solved as given (bit for bit as before).
SCALE_FREE = 30


@dataclass(frozen=True)
class PlantScales:
    """Exact (power-of-two) scalings of an H∞ problem: time by ``alpha``
    (A, B/α), the disturbance by ``kw`` (w̃ = kw w), the control by ``ku``
    (u = ku ũ), the performance output by ``kz`` (z̃ = z/kz), the measurement
    by ``ky`` (ỹ = y/ky). The closed-loop norm scales by ``gain = kz kw``."""

    alpha: float
    kw: float
    ku: float
    kz: float
    ky: float = 1.0
    #: Diagonal state coordinates x = diag(state) x̃ (powers of two, LAPACK's
    #: balancing of A), or None; they change no γ, only the conditioning.
    state: np.ndarray | None = None

    @property
    def gain(self) -> float:
        return self.kz * self.kw

    def _coordinates(self, A, B, C):
        return (A, B, C) if self.state is None else _in_states(self.state, A, B, C)

    def state_feedback(self, A, B1, B2, C1, D12, D11):
        a, kw, ku, kz = self.alpha, self.kw, self.ku, self.kz
        A, B, C1 = self._coordinates(A, np.hstack([B1, B2]), C1)
        B1, B2 = B[:, :B1.shape[1]], B[:, B1.shape[1]:]
        return A / a, B1 / (a * kw), B2 * (ku / a), C1 / kz, D12 * (ku / kz), D11 / (kz * kw)

    def output_feedback(self, A, B1, B2, C1, C2, D11, D12, D21):
        a, kw, ku, kz, ky = self.alpha, self.kw, self.ku, self.kz, self.ky
        A, B, C = self._coordinates(A, np.hstack([B1, B2]), np.vstack([C1, C2]))
        B1, B2, C1, C2 = B[:, :B1.shape[1]], B[:, B1.shape[1]:], C[:C1.shape[0]], C[C1.shape[0]:]
        return (A / a, B1 / (a * kw), B2 * (ku / a), C1 / kz, C2 / ky, D11 / (kz * kw), D12 * (ku / kz),
                D21 / (kw * ky))

    def x_back(self, X: np.ndarray) -> np.ndarray:
        """A quadratic form of the scaled state (X̃) in the given state: S⁻¹ X̃ S⁻¹."""
        return X if self.state is None else X / self.state[:, None] / self.state[None, :]

    def y_back(self, Y: np.ndarray) -> np.ndarray:
        """A covariance of the scaled state (Ỹ) in the given state: S Ỹ S."""
        return Y if self.state is None else Y * self.state[:, None] * self.state[None, :]

    def k_back(self, K: np.ndarray) -> np.ndarray:
        """A gain on the scaled state (K̃) on the given state: K̃ S⁻¹."""
        return K if self.state is None else K / self.state[None, :]

    @contextmanager
    def errors_in_given_units(self):
        """An error of the scaled problem, its levels said in the given units."""
        try:
            yield
        except InfeasibleError as exc:
            g = self.gain
            raise InfeasibleError(f"{exc} [levels of the problem scaled exactly by 2^{math.log2(g):.0f}; in the "
                                  f"given units the optimum lies in [{exc.bracket[0] * g:.6g}, "
                                  f"{exc.bracket[1] * g:.6g}]]", gamma=exc.gamma * g,
                                  gamma_feasible=exc.gamma_feasible * g, gamma_lower=exc.bracket[0] * g,
                                  reason=exc.reason) from None
        except NumericalError as exc:
            raise NumericalError(f"{exc} [levels of the problem scaled exactly: multiply them by "
                                 f"{self.gain:.6g} for the given units]") from None

    def _norm(self, n: NormResult) -> NormResult:
        return NormResult(n.value * self.gain, n.upper * self.gain, n.peak_frequency * self.alpha, n.iterations)

    def unscale_state_feedback(self, r: StateFeedbackResult) -> StateFeedbackResult:
        g, a = self.gain, self.alpha
        lx = 2.0 * math.log2(self.kz) - math.log2(a) + math.log2(float(np.max(np.abs(r.X))) or 1.0)
        if lx > 1000.0:
            raise InputError(f"hinf_state_feedback: the Riccati solution X of this plant is of order 2^{lx:.0f}, beyond "
                             "double precision (the performance output is weighted ~2^"
                             f"{math.log2(self.kz):.0f} against the time scale); express z in smaller units")
        x = math.ldexp(1.0, round(2.0 * math.log2(self.kz) - math.log2(a)))
        sol = r.riccati
        sol = replace(sol, X=readonly(self.x_back(sol.X) * x), K=readonly(self.k_back(sol.K) * self.ku),
                      L=readonly(self.k_back(sol.L) / self.kw),
                      gamma=sol.gamma * g, closed_loop_poles=readonly(sol.closed_loop_poles * a),
                      stability_margin=sol.stability_margin * a)
        undecided = None if r.gamma_undecided is None else (r.gamma_undecided[0] * g, r.gamma_undecided[1] * g)
        return replace(r, K=readonly(self.k_back(r.K) * self.ku), gamma=r.gamma * g, X=readonly(self.x_back(r.X) * x),
                       gamma_lower=r.gamma_lower * g, gamma_opt=r.gamma_opt * g,
                       closed_loop_norm=self._norm(r.closed_loop_norm),
                       closed_loop_poles=readonly(r.closed_loop_poles * a), riccati=sol, gamma_undecided=undecided,
                       note=r.note + (" " if r.note else "") + f"(solved with the problem scaled exactly: time by "
                       f"2^{math.log2(a):.0f}, γ by 2^{math.log2(g):.0f}"
                       + (", the states balanced" if self.state is not None else "") + ")")


def _pow2(x: float) -> float:
    return math.ldexp(1.0, round(math.log2(x))) if x > 0.0 and math.isfinite(x) else 1.0


def plant_scales(A, B1, B2, C1, D12, D11, C2=None, D21=None) -> PlantScales | None:
    """The exact scalings that bring a plant of extreme magnitudes near unit
    size, or None when every scale is within 2^±SCALE_FREE (then nothing is
    scaled, and results are those of the data as given). States in wildly
    different units are balanced first, and the other scales are those of
    the balanced plant."""
    norm = lambda M: float(np.max(np.abs(M))) if M is not None and M.size else 0.0  # noqa: E731
    state = None
    if A.size:
        t = state_balance(A, np.hstack([B1, B2]), C1 if C2 is None else np.vstack([C1, C2]))
        if float(np.max(t) / np.min(t)) > 2.0**SCALE_FREE:
            state = t
            A, B, C = _in_states(t, A, np.hstack([B1, B2]), C1 if C2 is None else np.vstack([C1, C2]))
            B1, B2 = B[:, :B1.shape[1]], B[:, B1.shape[1]:]
            C1, C2 = (C, None) if C2 is None else (C[:C1.shape[0]], C[C1.shape[0]:])
    eig = float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0
    alpha = _pow2(eig or norm(A) or 1.0)
    kw = _pow2(norm(B1) / alpha or 1.0)
    ku = _pow2(alpha / norm(B2) if norm(B2) else 1.0)
    kz = _pow2(max(norm(C1), norm(D12) * ku, norm(D11) / kw) or 1.0)
    ky = _pow2(max(norm(C2), norm(D21) / kw) or 1.0) if C2 is not None else 1.0
    scales = (alpha, kw, ku, kz, ky)
    if state is None and all(abs(math.log2(v)) <= SCALE_FREE for v in scales):
        return None
    return PlantScales(*scales, state)


#: Regularisation levels ε/‖[C1 D12]‖ tried when (A, B2, C1, D12) has
#: imaginary-axis zeros, largest first.
_REGULARISATION = tuple(10.0**-k for k in range(2, 10))


def _regularised(p: _Plant, gamma: float | None, rtol: float, backoff: float) -> StateFeedbackResult:
    """The imaginary-axis-zero case: designs on z extended by ε x (which
    removes the zeros; its γ*(ε) ≥ the infimum and tends to it as ε → 0),
    each controller certified on the given plant; the best one is returned,
    marked as not attaining the infimum."""
    zeros = assumptions.imaginary_axis_zeros(p.A, p.B2, p.C1, p.D12)
    listed = ", ".join(f"{complex(z).imag:+.4g}j" for z in zeros[:4])
    scale = float(np.linalg.norm(np.hstack([p.C1, p.D12]), 2))
    nx, nu, nw = p.A.shape[0], p.B2.shape[1], p.B1.shape[1]
    best, previous, failures = None, math.inf, []
    for rel in _REGULARISATION:
        eps = rel * scale
        q = replace(p, C1=np.vstack([p.C1, eps * np.eye(nx)]), D12=np.vstack([p.D12, np.zeros((nx, nu))]),
                    D11=np.vstack([p.D11, np.zeros((nx, nw))]))
        try:
            r = _at_level(q, gamma) if gamma is not None else _optimal(q, rtol, backoff)
        except (InfeasibleError, NumericalError) as exc:
            failures.append(f"ε = {rel:.0e}: {exc}")
            continue
        norm = _certify(p, r.riccati)  # on the given plant: z is a part of the regularised z
        if not norm.upper <= r.gamma:
            failures.append(f"ε = {rel:.0e}: the controller misses γ = {r.gamma:.6g} on the given plant")
            continue
        if best is None or r.gamma_opt < best[0].gamma_opt:
            best = (r, norm)
        if gamma is not None or r.gamma_opt > previous * (1.0 - 0.1 * rtol):
            break  # a fixed level is met, or a smaller ε no longer helps
        previous = r.gamma_opt
    if best is None:
        detail = failures[-1] if failures else "no regularised design"
        if gamma is not None:
            raise InfeasibleError(
                f"gamma = {gamma:.6g}: (A, B2, C1, D12) has invariant zeros on the imaginary axis (s = {listed}); "
                f"no design on the regularised plant reached this level ({detail})", gamma=gamma,
                reason="imaginary-axis zeros: the level was not reached by any regularised design")
        raise NumericalError(f"(A, B2, C1, D12) has imaginary-axis zeros (s = {listed}) and no regularised "
                             f"design could be certified ({detail})")
    r, norm = best
    d11 = float(np.linalg.norm(p.D11, 2)) if p.D11.size else 0.0
    note = (f"(A, B2, C1, D12) has invariant zeros on the imaginary axis at s = {listed}: the infimum γ* is not "
            f"attained and the Riccati test does not apply; the controller was designed on the plant with z "
            f"extended by ε x and is certified on the given plant at {r.gamma:.6g}"
            + ("" if gamma is not None else f"; γ* ≤ {r.gamma_opt:.6g}")
            + ". Usually a state on the axis (an integrator, an undamped mode) is not weighted in C1: a nonzero "
              "weight makes the optimum attained")
    poles = np.linalg.eigvals(p.A - p.B2 @ r.K)
    return replace(r, gamma_lower=d11 if gamma is None else 0.0, closed_loop_norm=norm,
                   closed_loop_poles=readonly(poles), gamma_undecided=None, attained=False, note=note)


def _optimal(p: _Plant, rtol: float, backoff: float) -> StateFeedbackResult:
    """The optimal-γ search and the design backed off from it (regular plant)."""
    lo, hi, sol, solves, gap = _search(p, rtol)
    if sol is None:
        lqr = lqr_care(p.A, p.B2, p.C1, p.D12, estimate_condition=True)
        norm = _certify(p, lqr)
        lqr = replace(lqr, gamma=norm.upper)
        return _result(p, lqr, norm, gamma_lower=0.0, gamma_opt=norm.upper, iterations=solves)
    # Back off from the optimum so K stays bounded; if the designed controller
    # fails its certificate (ill-conditioning right at γ*), back off further.
    factors = (backoff, 10.0 * backoff, 100.0 * backoff) if backoff > 0.0 else (0.0, 1e-4, 1e-3)
    for factor in factors:
        try:
            design = hinf_care(
                p.A, p.B1, p.B2, p.C1, p.D12, p.D11, hi * (1.0 + factor), estimate_condition=True
            )
        except (InfeasibleError, NumericalError):
            continue
        finally:
            solves += 1
        norm = _certify(p, design)
        if norm.upper <= design.gamma:
            return _result(p, design, norm, gamma_lower=lo, gamma_opt=hi, iterations=solves, undecided=gap)
    raise NumericalError(
        f"certification failed: no controller designed between gamma = {hi:.6g} and "
        f"{hi * (1.0 + factors[-1]):.6g} reaches its own gamma by the independent "
        "closed-loop norm computation"
    )
