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

# Relative singular-value threshold for the rank and PBH tests. Loose enough that round-off on a well-posed plant never
# triggers it, tight enough that a mode lost in round-off is reported.
_RANK_RTOL = 1e-10
# An eigenvalue within this relative distance of the imaginary axis is "on" it.
_AXIS_RTOL = 1e-9


def _rank(M: np.ndarray) -> int:
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > _RANK_RTOL * max(s[0], np.finfo(float).tiny) * max(M.shape)))


def _fmt_eig(lam: complex) -> str:
    lam = complex(lam.real if abs(lam.real) > 1e-12 else 0.0, lam.imag if abs(lam.imag) > 1e-12 else 0.0)
    if abs(lam.imag) <= 1e-12 * max(1.0, abs(lam)):
        return f"{lam.real:.6g}"
    return f"{lam.real:.6g}{lam.imag:+.6g}j"


def _check_rank(D: np.ndarray, name: str, needed: int, role: str, fix: str) -> None:
    rank = _rank(D)
    if rank < needed:
        raise AssumptionError(
            f"{name} ({D.shape[0]}x{D.shape[1]}) has rank {rank} < {needed}: {role}; {fix}"
        )


def check_full_column_rank(D: np.ndarray, name: str, role: str, fix: str) -> None:
    """Raise unless ``D`` has full column rank."""
    _check_rank(D, name, D.shape[1], role, fix)


def check_full_row_rank(D: np.ndarray, name: str, role: str, fix: str) -> None:
    """Raise unless ``D`` has full row rank."""
    _check_rank(D, name, D.shape[0], role, fix)


def _balance(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal similarity T⁻¹AT, T⁻¹B that balances A (LAPACK xGEBAL)."""
    _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    return A * scale[None, :] / scale[:, None], B / scale[:, None]


def _pbh_lost_modes(A: np.ndarray, B: np.ndarray, modes: np.ndarray, scale: float = 0.0) -> list[complex]:
    """Modes λ among ``modes`` with σmin([A - λI, B]) below the rank threshold,
    relative to ``‖[A B]‖`` or to ``scale`` (the original data) if larger.
    B is first brought to the size of A (an input's units do not change what
    it controls: B = 1e200 must not make every mode of A look lost)."""
    n = A.shape[0]
    norm_a, norm_b = float(np.linalg.norm(A, 2)), float(np.linalg.norm(B, 2))
    if norm_b > 0.0:
        B = B * (max(norm_a, float(np.max(np.abs(modes))) if modes.size else 0.0, np.finfo(float).tiny) / norm_b)
    scale = max(np.linalg.norm(np.hstack([A, B]), 2), scale, np.finfo(float).tiny)
    lost = []
    for lam in modes:
        M = np.hstack([A - lam * np.eye(n), B.astype(complex)])
        if np.linalg.svd(M, compute_uv=False)[-1] <= _RANK_RTOL * scale * n:
            lost.append(complex(lam))
    return lost


def _uncontrollable_modes(A: np.ndarray, B: np.ndarray, *, select, scale: float = 0.0) -> list[complex]:
    """Eigenvalues λ of A (those ``select`` keeps) with rank [A - λI, B] < n.

    Controllability is invariant under a change of state coordinates, but the
    numerical PBH test is not: balancing rescues weakly coupled aircraft
    models (COMPleib AC10) and ruins chains of integrators (TF1), where it
    scales states by 1e10. A mode is declared lost only if the test finds it
    lost both in the given and in the balanced coordinates.
    """
    n = A.shape[0]
    if n == 0:
        return []
    eigs = np.linalg.eigvals(A)
    # Round-off of an eigenvalue of A, relative to the data's own size (the
    # original data's when A is a reduced pair, see imaginary_axis_zeros), and
    # never above the 1e-9 of a unit-sized plant.
    size = max(float(np.linalg.norm(A, 2)), scale)
    floor = max(10.0 * np.finfo(float).eps * size, 1e-9 * min(1.0, size))
    modes = eigs[[bool(select(lam, floor)) for lam in eigs]]
    if modes.size == 0:
        return []
    lost = _pbh_lost_modes(A, B, modes, scale)
    if not lost:
        return []
    Ab, Bb = _balance(A, B)
    lost_balanced = _pbh_lost_modes(Ab, Bb, np.array(lost), scale)
    return lost_balanced


def _on_or_right_of_axis(lam: complex, floor: float) -> bool:
    """Re λ ≥ 0 to within _AXIS_RTOL |λ| and the round-off ``floor`` of A's
    eigenvalues (relative to A's own size, so a time-scaled plant's stable
    mode at -2e-10 is not "on the axis")."""
    return lam.real >= -(_AXIS_RTOL * abs(lam) + floor)


def _on_axis(lam: complex, floor: float) -> bool:
    return abs(lam.real) <= _AXIS_RTOL * abs(lam) + floor


def check_stabilizable(A: np.ndarray, B: np.ndarray, name_b: str = "B2") -> None:
    """Raise unless every mode of A with Re λ ≥ 0 is controllable from B."""
    modes = _uncontrollable_modes(A, B, select=_on_or_right_of_axis)
    if modes:
        listed = ", ".join(_fmt_eig(m) for m in modes)
        raise AssumptionError(
            f"(A, {name_b}) is not stabilizable: the mode(s) at s = {listed} "
            f"cannot be moved by the control input ({name_b}); no controller "
            "can stabilise this plant. Check the plant model or add an actuator."
        )


def check_detectable(A: np.ndarray, C: np.ndarray, name_c: str = "C2") -> None:
    """Raise unless every mode of A with Re λ ≥ 0 is observable from C."""
    modes = _uncontrollable_modes(A.T, C.T, select=_on_or_right_of_axis)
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
    # The reduced pair can be pure round-off (C1 in the range of D12), so the
    # threshold is relative to the original data, not to the reduced pair.
    scale = float(np.linalg.norm(np.block([[A, B], [C, D]]), 2))
    return _uncontrollable_modes(A_t.T, C_t.T, select=_on_axis, scale=scale)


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
