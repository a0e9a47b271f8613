"""Checks of the assumptions behind Riccati-based H∞ synthesis.

Each check returns quietly or raises :class:`AssumptionError` that names the
assumption, the offending mode or rank, and how to fix the weights. They run
once, up front, so that a violated assumption is never discovered as a hang or
a LAPACK failure deep inside a γ-iteration.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from lvhinf.errors import AssumptionError

__all__ = [
    "check_full_column_rank",
    "check_full_row_rank",
    "check_stabilizable",
    "check_detectable",
    "imaginary_axis_zeros",
    "check_no_imaginary_axis_zeros",
]

# Relative singular-value threshold for the rank and PBH tests, applied to the
# balanced matrices. Loose enough that round-off on a well-posed plant never
# triggers it, tight enough that a mode lost in round-off is reported.
_RANK_RTOL = 1e-10
# An eigenvalue within this relative distance of the imaginary axis is "on" it.
_AXIS_RTOL = 1e-9


def _balanced(A: np.ndarray, B: np.ndarray, C: np.ndarray | None = None):
    """Diagonal similarity that balances A; B and C transformed alike."""
    if A.shape[0] == 0:
        return A, B, C
    _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    Ab = A * scale[None, :] / scale[:, None]
    Bb = B / scale[:, None]
    Cb = None if C is None else C * scale[None, :]
    return Ab, Bb, Cb


def _rank(M: np.ndarray) -> int:
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > _RANK_RTOL * max(s[0], np.finfo(float).tiny) * max(M.shape)))


def _fmt_eig(lam: complex) -> str:
    if abs(lam.imag) <= 1e-12 * max(1.0, abs(lam)):
        return f"{lam.real:.6g}"
    return f"{lam.real:.6g}{lam.imag:+.6g}j"


def check_full_column_rank(D: np.ndarray, name: str, role: str, fix: str) -> None:
    """Raise unless ``D`` has full column rank."""
    rank = _rank(D)
    if rank < D.shape[1]:
        raise AssumptionError(
            f"{name} ({D.shape[0]}x{D.shape[1]}) has rank {rank} < {D.shape[1]}: "
            f"{role}; {fix}"
        )


def check_full_row_rank(D: np.ndarray, name: str, role: str, fix: str) -> None:
    """Raise unless ``D`` has full row rank."""
    rank = _rank(D)
    if rank < D.shape[0]:
        raise AssumptionError(
            f"{name} ({D.shape[0]}x{D.shape[1]}) has rank {rank} < {D.shape[0]}: "
            f"{role}; {fix}"
        )


def _uncontrollable_modes(A: np.ndarray, B: np.ndarray, *, unstable_only: bool):
    """Eigenvalues λ of A with rank [A - λI, B] < n (PBH), on balanced data."""
    n = A.shape[0]
    if n == 0:
        return []
    Ab, Bb, _ = _balanced(A, B)
    scale = max(np.linalg.norm(np.hstack([Ab, Bb]), 2), np.finfo(float).tiny)
    modes = []
    for lam in np.linalg.eigvals(Ab):
        if unstable_only and lam.real < -_AXIS_RTOL * max(1.0, abs(lam)):
            continue
        M = np.hstack([Ab - lam * np.eye(n), Bb.astype(complex)])
        smin = np.linalg.svd(M, compute_uv=False)[-1]
        if smin <= _RANK_RTOL * scale * n:
            modes.append(complex(lam))
    return modes


def check_stabilizable(A: np.ndarray, B: np.ndarray, name_b: str = "B2") -> None:
    """Raise unless every mode of A with Re λ ≥ 0 is controllable from B."""
    modes = _uncontrollable_modes(A, B, unstable_only=True)
    if modes:
        listed = ", ".join(_fmt_eig(m) for m in modes)
        raise AssumptionError(
            f"(A, {name_b}) is not stabilizable: the mode(s) at s = {listed} "
            f"cannot be moved by the control input ({name_b}); no controller "
            "can stabilise this plant. Check the plant model or add an actuator."
        )


def check_detectable(A: np.ndarray, C: np.ndarray, name_c: str = "C2") -> None:
    """Raise unless every mode of A with Re λ ≥ 0 is observable from C."""
    modes = _uncontrollable_modes(A.T, C.T, unstable_only=True)
    if modes:
        listed = ", ".join(_fmt_eig(m) for m in modes)
        raise AssumptionError(
            f"({name_c}, A) is not detectable: the mode(s) at s = {listed} do not "
            f"appear in the measurement ({name_c}); no controller can stabilise "
            "this plant from it. Measure a state that sees the mode."
        )


def imaginary_axis_zeros(A, B, C, D) -> list[complex]:
    """Invariant zeros of ``[A - sI, B; C, D]`` on the imaginary axis.

    Requires D of full column rank. Then the zeros are the unobservable modes
    of ``(C̃, Ã)`` with ``Ã = A - B D⁺ C`` and ``C̃ = (I - D D⁺) C``: the part of
    the output the input cannot cancel (Zhou, Doyle & Glover, *Robust and
    Optimal Control*, 1996, §13.3).
    """
    n = A.shape[0]
    if n == 0:
        return []
    D_pinv = np.linalg.pinv(D)
    A_t = A - B @ (D_pinv @ C)
    C_t = C - D @ (D_pinv @ C)
    Ab, Cbt, _ = _balanced(A_t.T, C_t.T)
    scale = max(np.linalg.norm(np.hstack([Ab, Cbt]), 2), np.finfo(float).tiny)
    zeros = []
    for lam in np.linalg.eigvals(Ab):
        if abs(lam.real) > _AXIS_RTOL * max(1.0, abs(lam)):
            continue
        M = np.hstack([Ab - lam * np.eye(n), Cbt.astype(complex)])
        if np.linalg.svd(M, compute_uv=False)[-1] <= _RANK_RTOL * scale * n:
            zeros.append(complex(lam))
    return zeros


def check_no_imaginary_axis_zeros(A, B, C, D, *, names=("B2", "C1", "D12")) -> None:
    """Raise if ``[A - jωI, B; C, D]`` loses column rank for some real ω."""
    zeros = imaginary_axis_zeros(A, B, C, D)
    if zeros:
        listed = ", ".join(f"s = {_fmt_eig(z)}" for z in zeros)
        b, c, d = names
        raise AssumptionError(
            f"the plant from the control to the performance output ({b}, {c}, {d}) "
            f"has invariant zero(s) on the imaginary axis at {listed}: assumption "
            f"'[A - jωI, {b}; {c}, {d}] has full column rank for all ω' fails, and "
            "no Riccati-based controller exists. Usually a state on the axis "
            f"(an integrator, an undamped mode) is not weighted in {c}: give it a "
            "nonzero weight."
        )
