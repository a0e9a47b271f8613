"""System norms of continuous-time LTI systems ``G(s) = C (sI - A)^-1 B + D``.

The H∞ norm is the certificate behind every γ the toolkit reports, so it is
computed here by a method that shares nothing with the Riccati solvers: the
level-set (Hamiltonian) algorithm of Boyd & Balakrishnan with the quadratically
convergent midpoint update of Bruinsma & Steinbuch.

References
----------
S. Boyd, V. Balakrishnan, "A regularity result for the singular values of a
transfer matrix and a quadratically convergent algorithm for computing its
L∞-norm", Systems & Control Letters 15 (1990) 1-7, doi:10.1016/0167-6911(90)90037-U.

N. A. Bruinsma, M. Steinbuch, "A fast algorithm to compute the H∞-norm of a
transfer function matrix", Systems & Control Letters 14 (1990) 287-293,
doi:10.1016/0167-6911(90)90049-Z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from lvhinf._validate import as_matrix, as_positive_float, named_errors
from lvhinf.core._format import count
from lvhinf.errors import InputError, NumericalError

__all__ = [
    "NormResult",
    "hinf_norm",
    "hinf_norm_peak",
    "h2_norm",
    "is_hurwitz",
    "sigma_max",
    "stability_margin",
]

_EPS = np.finfo(float).eps

# A Hamiltonian eigenvalue counts as imaginary when its real part is below this
# fraction of its modulus. Deliberately loose: a missed crossing would give a
# wrong (too small) norm, while a spurious one only costs an extra evaluation
# (see the soundness note in ``hinf_norm_peak``).
_AXIS_RTOL = 1e-6

# Smallest relative gap above σ̄(D) at which the Hamiltonian test is trusted.
_D_GAP = 1e-6


@dataclass(frozen=True)
class NormResult:
    """The H∞ norm of a stable system with what proves it.

    Attributes
    ----------
    value : float
        ``σ̄(G(jω))`` at ``peak_frequency``: a norm value that is attained, so
        a lower bound of the norm (``inf`` for an unstable system).
    upper : float
        A level ``γ ≥ value`` at which the Hamiltonian test showed
        ``σ̄(G(jω)) < γ`` for all ω: an upper bound, used for certificates.
        Within ``value (1 + 2 rtol)``, except when the norm lies within 1e-6
        (relative) of σ̄(D), where the test is run no closer than
        ``σ̄(D)(1 + 1e-6)`` because it is ill-conditioned nearer.
    peak_frequency : float
        Where ``value`` is attained, rad/s (``inf``: the peak is ``σ̄(D)`` at
        infinite frequency; ``nan`` for an unstable system).
    iterations : int
        Level-set iterations used.
    """

    value: float
    upper: float
    peak_frequency: float
    iterations: int

    def __repr__(self) -> str:
        where = ("at ω = ∞" if math.isinf(self.peak_frequency) else "unstable" if math.isnan(self.peak_frequency)
                 else f"at ω = {self.peak_frequency:.6g} rad/s")
        return (f"NormResult(value={self.value:.10g}, upper={self.upper:.10g}, {where}, "
                f"{count(self.iterations, 'iteration')})")


def _is_system(obj) -> bool:
    """Duck typing for a state-space object such as python-control's
    ``StateSpace`` (core does not import python-control)."""
    return all(hasattr(obj, k) for k in ("A", "B", "C", "D", "ninputs", "noutputs"))


def _unpack(A, B, C, D, where: str):
    """``(A, B, C, D)`` from four matrices or from a state-space object in ``A``."""
    if not _is_system(A):
        if B is None or C is None:
            raise InputError(f"{where} needs the matrices (A, B, C[, D]) or one state-space object with "
                             "A, B, C, D (a python-control StateSpace)")
        return A, B, C, D
    if B is not None or C is not None or D is not None:
        raise InputError(f"{where}: give a state-space object alone, or the matrices (A, B, C[, D]), not both")
    dt = getattr(A, "dt", 0)
    if dt is not None and dt is not False and dt != 0:
        raise InputError(f"{where}: the system is discrete-time (dt = {dt!r}); this norm is of continuous-time "
                         "systems (dt = 0)")
    sys = A
    return np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D)


def _check_system(A, B, C, D):
    A = as_matrix(A, "A")
    n = A.shape[0]
    if A.shape[1] != n:
        raise InputError(f"A must be square; got shape {A.shape}")
    B = as_matrix(B, "B", rows=n)
    C = as_matrix(C, "C", cols=n)
    if D is None:
        D = np.zeros((C.shape[0], B.shape[1]))
    else:
        D = as_matrix(D, "D", rows=C.shape[0], cols=B.shape[1])
    return A, B, C, D


def stability_margin(A: np.ndarray) -> float:
    """Return ``-max Re λ(A)`` (positive when A is Hurwitz); ``inf`` for n = 0."""
    if A.shape[0] == 0:
        return math.inf
    return float(-np.max(np.linalg.eigvals(A).real))


def is_hurwitz(A: np.ndarray) -> bool:
    """True when every eigenvalue λ of A has Re λ < -max(10 eps ‖A‖₁, 100 eps |λ|).

    The absolute floor keeps a pole that is zero in exact arithmetic, computed
    as ``-1e-17``, from being called stable; it is the size of the round-off
    in a computed eigenvalue, so a genuinely slow pole of a stiff system
    (``diag(-1e-6, -1e8)``) is still stable.
    """
    A = np.asarray(A, dtype=float)
    if A.shape[0] == 0:
        return True
    lam = np.linalg.eigvals(A)
    floor = 10.0 * _EPS * float(np.linalg.norm(A, 1))
    return bool(np.all(lam.real < -np.maximum(floor, 100.0 * _EPS * np.abs(lam))))


def sigma_max(A, B, C, D, omega: float) -> float:
    """Largest singular value of ``G(jω) = C (jωI - A)^-1 B + D``."""
    n = A.shape[0]
    if n == 0 or B.shape[1] == 0 or C.shape[0] == 0:
        return float(np.linalg.norm(D, 2)) if D.size else 0.0
    G = C @ np.linalg.solve(1j * omega * np.eye(n) - A, B) + D
    return float(np.linalg.svd(G, compute_uv=False)[0])


def sigma_max_many(A, B, C, D, omegas) -> np.ndarray:
    """:func:`sigma_max` at each of the frequencies ``omegas`` (1-D): one
    stacked solve and SVD (LAPACK on each matrix, the numbers of the one-by-one
    calls without their overhead)."""
    omegas = np.asarray(omegas, float).reshape(-1)
    n = A.shape[0]
    if n == 0 or B.shape[1] == 0 or C.shape[0] == 0:
        return np.full(omegas.shape, float(np.linalg.norm(D, 2)) if D.size else 0.0)
    G = C @ np.linalg.solve(1j * omegas[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (omegas.size,) + B.shape)) + D
    return np.linalg.svd(G, compute_uv=False)[:, 0]


def _first_above(values: np.ndarray, omegas, best: float, peak: float) -> tuple[float, float, bool]:
    """The first largest of ``values`` if it beats ``best`` (what a loop
    keeping a strictly larger value would end with), else ``best``."""
    if values.size:
        values = np.where(np.isnan(values), -np.inf, values)  # as the loop did: a NaN never beats
        k = int(np.argmax(values))
        if values[k] > best:
            return float(values[k]), float(omegas[k]), True
    return best, peak, False


def _hamiltonian(A, B, C, D, gamma):
    """Hamiltonian whose imaginary eigenvalues jω are where σ(G(jω)) = γ."""
    m, p = B.shape[1], C.shape[0]
    R = D.T @ D - gamma**2 * np.eye(m)
    S = D @ D.T - gamma**2 * np.eye(p)
    Ri_Dt_C = np.linalg.solve(R, D.T @ C)
    Ri_Bt = np.linalg.solve(R, B.T)
    top = np.hstack([A - B @ Ri_Dt_C, -gamma * B @ Ri_Bt])
    bottom = np.hstack([gamma * C.T @ np.linalg.solve(S, C), -A.T + C.T @ D @ Ri_Bt])
    return np.vstack([top, bottom])


def _crossing_frequencies(H: np.ndarray) -> np.ndarray:
    """Non-negative ω of the eigenvalues of H that may be imaginary, sorted.

    An eigenvalue counts as imaginary when its real part is within its own
    first-order error bound ``eps ||H|| / s`` (s: the reciprocal condition
    number from the left and right eigenvectors), times a safety factor, or
    within ``_AXIS_RTOL |λ|``. Near a tangency of σ̄ with γ the eigenvalues
    coalesce, s -> 0 and the bound widens, which is the safe direction.
    """
    lam, left, right = sla.eig(H, left=True, right=True, check_finite=False)
    overlap = np.abs(np.sum(left.conj() * right, axis=0))
    overlap /= np.linalg.norm(left, axis=0) * np.linalg.norm(right, axis=0)
    h_norm = float(np.linalg.norm(H))
    bound = 10.0 * _EPS * h_norm / np.maximum(overlap, _EPS)
    on_axis = np.abs(lam.real) <= np.maximum(bound, _AXIS_RTOL * np.abs(lam))
    omegas = np.abs(lam[on_axis].imag)
    return np.unique(omegas)


def _initial_frequency(A: np.ndarray) -> float:
    """Bruinsma-Steinbuch's first guess: the most resonant pole's frequency."""
    poles = np.linalg.eigvals(A)
    if np.all(np.abs(poles.imag) <= 1e-12 * np.maximum(1.0, np.abs(poles))):
        return float(np.min(np.abs(poles)))
    weight = np.abs(poles.imag / poles.real) / np.abs(poles)
    return float(np.abs(poles[int(np.argmax(weight))]))


@named_errors
def hinf_norm_peak(A, B=None, C=None, D=None, *, rtol: float = 1e-9) -> NormResult:
    """H∞ norm of a stable continuous-time system, with its peak frequency.

    ``‖G‖∞ = sup_ω σ̄(C (jωI - A)^-1 B + D)`` for Hurwitz A; ``inf`` otherwise.

    Parameters
    ----------
    A : (n, n) array_like, or a state-space object
        The state matrix, or the whole system as an object with attributes
        ``A, B, C, D, ninputs, noutputs`` (a python-control ``StateSpace``,
        continuous-time) given alone.
    B : (n, m) array_like
    C : (p, n) array_like
    D : (p, m) array_like, optional
        Zero when omitted.
    rtol : float
        Relative gap between the returned lower and upper bounds.

    Returns
    -------
    NormResult
        ``value`` (attained at ``peak_frequency``) and ``upper`` bracket the
        norm: ``value ≤ ‖G‖∞ ≤ upper``, ``upper ≤ value (1 + 2 rtol)`` unless the norm is within
        1e-6 of σ̄(D) (then ``upper ≤ σ̄(D)(1 + 1e-6)``, see :class:`NormResult`).

    Raises
    ------
    InputError
        Shapes that do not fit, NaN or inf entries, a discrete-time system.
    NumericalError
        The level-set iteration did not converge.

    Notes
    -----
    Soundness of the upper bound does not depend on the exact location of the
    Hamiltonian eigenvalues: every frequency where ``σ̄ = γ`` is among the
    detected crossings (the on-axis test is loose), and each interval where
    ``σ̄ > γ`` contains the midpoint of two consecutive detected crossings,
    where σ̄ is evaluated exactly. If no midpoint exceeds γ, none of those
    intervals exists and ``γ`` is an upper bound.
    """
    A, B, C, D = _check_system(*_unpack(A, B, C, D, "hinf_norm_peak"))
    rtol = as_positive_float(rtol, "rtol")
    if rtol < 1e-12:
        raise InputError(f"rtol = {rtol!r} is below 1e-12: the bounds cannot be separated in double precision")
    n = A.shape[0]
    d_norm = float(np.linalg.norm(D, 2)) if D.size else 0.0
    if B.shape[1] == 0 or C.shape[0] == 0:
        return NormResult(0.0, 0.0, 0.0, 0)
    if n == 0:
        return NormResult(d_norm, d_norm, math.inf, 0)
    # States in wildly different units: balanced first (powers of two, an
    # exact similarity; G does not change), also for the stability test.
    t = state_balance(A, B, C)
    if float(np.max(t) / np.min(t)) > 2.0**30:
        A, B, C = in_states(t, A, B, C)
    if not is_hurwitz(A):
        return NormResult(math.inf, math.inf, math.nan, 0)
    # The norm is scale-covariant: ‖G‖ of (A, B, C, D) is b c ‖G̃‖ with
    # (A/α, B/(α b), C/c, D/(b c)) and the peak frequency α ω̃. Powers of two
    # make the scaling exact, and data of any magnitude (1e-200 ... 1e200)
    # reaches the algorithm near 1, where nothing overflows.
    alpha = _power_of_two(float(np.max(np.abs(np.linalg.eigvals(A)))) or float(np.linalg.norm(A, 1)) or 1.0)
    As, Bs = A / alpha, B / alpha
    lb = math.log2(float(np.linalg.norm(Bs, 1)) or 1.0)
    lc = math.log2(float(np.linalg.norm(C, 1)) or 1.0)
    d1 = float(np.linalg.norm(D, 1)) if D.size else 0.0
    lg = max(lb + lc, math.log2(d1) if d1 > 0.0 else -math.inf)  # the gain scale, max(‖B‖‖C‖, ‖D‖)
    b = math.ldexp(1.0, round(lb + 0.5 * (lg - lb - lc)))
    c = math.ldexp(1.0, round(lg) - round(lb + 0.5 * (lg - lb - lc)))
    gain = b * c
    if not (math.isfinite(gain) and gain > 0.0):
        raise InputError(f"hinf_norm: the system's gain scale ≈ 2^{lg:.0f} is beyond double precision")
    with np.errstate(over="ignore"):
        Ds = D / gain
    if not np.all(np.isfinite(Ds)):
        raise InputError("hinf_norm: D is beyond double precision against ‖B‖‖C‖")
    r = _norm_scaled(As, Bs / b, C / c, Ds, rtol)
    with np.errstate(over="ignore"):
        value, upper = r.value * gain, r.upper * gain
    if not math.isfinite(upper):
        raise InputError(f"hinf_norm: the norm (about 2^{math.log2(r.upper) + math.log2(gain):.0f}) is beyond "
                         "double precision")
    return NormResult(value, upper, r.peak_frequency * alpha, r.iterations)


def in_states(t: np.ndarray, A, B, C):
    """(A, B, C) in the states x = diag(t) x̃: (T⁻¹AT, T⁻¹B, CT)."""
    return A * t[None, :] / t[:, None], B / t[:, None], C * t[None, :]


def state_balance(A, B, C, sweeps: int = 30) -> np.ndarray:
    """Diagonal state scaling t (powers of two) that balances each state's
    row of [A B] against its column of [A; C] (Osborne's iteration on the
    whole system, not on A alone: a state in absurd units shows in B and C
    too). x = diag(t) x̃ is an exact similarity; G does not change."""
    n = A.shape[0]
    t = np.ones(n)
    if n < 2:
        return t
    # The system's overall input and output gains are not the states' units:
    # B and C are brought to A's size first.
    size = float(np.max(np.abs(A))) or 1.0
    nb, nc = float(np.max(np.abs(B))) if B.size else 0.0, float(np.max(np.abs(C))) if C.size else 0.0
    B = B * (size / nb) if nb > 0.0 else B
    C = C * (size / nc) if nc > 0.0 else C
    Aoff = np.abs(A) * ~np.eye(n, dtype=bool)
    b2, c2 = np.sum(B * B, axis=1), np.sum(C * C, axis=0)
    for _ in range(sweeps):  # all states at once per sweep (O(n^2) each)
        scaled = (Aoff * (t[None, :] / t[:, None])) ** 2
        row = np.sqrt(np.sum(scaled, axis=1) + b2 / t**2)
        col = np.sqrt(np.sum(scaled, axis=0) + c2 * t**2)
        ok = (row > 0.0) & (col > 0.0)
        f = np.ones(n)
        f[ok] = np.ldexp(1.0, np.round(0.25 * np.log2(row[ok] / col[ok])).astype(int))  # half steps: damped
        if np.all(f == 1.0):
            break
        t *= f
    return t


def _power_of_two(x: float) -> float:
    """2^round(log2 x) for x > 0 (a scale that multiplies exactly)."""
    return math.ldexp(1.0, round(math.log2(x)))


def _norm_scaled(A, B, C, D, rtol: float) -> NormResult:
    """The level-set iteration on a (scaled) stable system."""
    d_norm = float(np.linalg.norm(D, 2)) if D.size else 0.0

    # Lower bound from D (ω = ∞), DC, the most resonant pole and a coarse sweep
    # over the poles' frequency range. The sweep matters when the peak is close
    # above σ̄(D): a level just above σ̄(D) makes the Hamiltonian (through
    # (DᵀD - γ²I)⁻¹) so ill-conditioned that its imaginary eigenvalues are lost.
    best, peak = d_norm, math.inf
    mags = np.abs(np.linalg.eigvals(A))
    mags = mags[mags > 0.0]
    lo_w, hi_w = (0.1 * mags.min(), 10.0 * mags.max()) if mags.size else (1e-3, 1e3)
    probes = np.concatenate([[0.0, _initial_frequency(A)], np.geomspace(lo_w, hi_w, 40)])
    best, peak, _ = _first_above(sigma_max_many(A, B, C, D, probes), probes, best, peak)
    if best == 0.0:
        # G may still be nonzero between the probes; start from a tiny level.
        probe = np.logspace(-6, 6, 61) * max(1.0, _initial_frequency(A))
        values = sigma_max_many(A, B, C, D, probe)
        k = int(np.argmax(values))
        best, peak = float(values[k]), float(probe[k])
        if best == 0.0:
            return NormResult(0.0, 0.0, 0.0, 0)

    for iteration in range(1, 101):
        gamma = (1.0 + 2.0 * rtol) * best
        # Within _D_GAP of σ̄(D) the test is unreliable (see above): test at
        # σ̄(D)(1 + _D_GAP) instead, which stays sound and costs tightness only
        # when the norm itself is that close to σ̄(D).
        gamma = max(gamma, d_norm * (1.0 + _D_GAP)) if d_norm > 0.0 else gamma
        omegas = _crossing_frequencies(_hamiltonian(A, B, C, D, gamma))
        if omegas.size == 0:
            return NormResult(best, gamma, peak, iteration)
        candidates = np.concatenate([[0.0], omegas]) if omegas[0] > 0 else omegas
        mids = [
            math.sqrt(lo * hi) if lo > 0.0 else 0.5 * hi
            for lo, hi in zip(candidates[:-1], candidates[1:])
        ]
        best, peak, improved = _first_above(sigma_max_many(A, B, C, D, mids), mids, best, peak)
        if not improved or best < gamma:
            # No interval with σ̄ > γ exists (see Notes): γ bounds the norm.
            return NormResult(best, gamma, peak, iteration)
    raise NumericalError(
        "hinf_norm: the level-set iteration did not converge in 100 steps "
        f"(last bounds {best:.6g} .. {gamma:.6g})"
    )


@named_errors
def hinf_norm(A, B=None, C=None, D=None) -> float:
    """H∞ norm of ``G(s) = C (sI - A)^-1 B + D``; ``inf`` if A is not Hurwitz.

    ``hinf_norm(A, B, C, D)`` or ``hinf_norm(sys)`` with ``sys`` a
    continuous-time python-control ``StateSpace`` (or any object with
    ``A, B, C, D, ninputs, noutputs``). See :func:`hinf_norm_peak` for the
    method, the peak frequency and the certified upper bound.

    Examples
    --------
    >>> import numpy as np
    >>> from lvhinf import hinf_norm
    >>> # 1/(s^2 + 0.2 s + 1) peaks at 1/(2 ζ sqrt(1 - ζ²)) with ζ = 0.1
    >>> A = np.array([[0.0, 1.0], [-1.0, -0.2]])
    >>> B = np.array([[0.0], [1.0]]); C = np.array([[1.0, 0.0]])
    >>> bool(np.isclose(hinf_norm(A, B, C), 1 / (0.2 * np.sqrt(1 - 0.01))))
    True
    """
    return hinf_norm_peak(*_unpack(A, B, C, D, "hinf_norm")).value


@named_errors
def h2_norm(A, B=None, C=None, D=None) -> float:
    """H2 norm ``sqrt(trace(C P Cᵀ))`` with ``A P + P Aᵀ + B Bᵀ = 0``.

    ``inf`` when A is not Hurwitz or D is nonzero (the impulse response then
    has infinite energy). Takes the matrices or one continuous-time
    state-space object, as :func:`hinf_norm`.
    """
    A, B, C, D = _check_system(*_unpack(A, B, C, D, "h2_norm"))
    if D.size and np.any(D != 0.0):
        return math.inf
    if A.shape[0] == 0 or B.shape[1] == 0 or C.shape[0] == 0:
        return 0.0
    if not is_hurwitz(A):
        return math.inf
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    value = float(np.trace(C @ P @ C.T))
    if value < -1e-9 * max(1.0, float(np.linalg.norm(C @ C.T))) * float(np.linalg.norm(P)):
        raise NumericalError(f"h2_norm: the Gramian trace is negative ({value:.3g})")
    return math.sqrt(max(value, 0.0))
