"""Performance weights of the pitch-autopilot design (the C, D of paper Eq. 1).

The performance output is ``z = [C x̂; u_w u]`` with ``x̂ = [∫e, e, vz]``:

    C1 = [C; 0],   D12 = [0, 0, 0, u_w]ᵀ,

so the state weight is ``Q = CᵀC`` and, for ``u_w = 1``, the paper's
assumption ``Dᵀ[C D] = [0 I]`` holds (no cross weighting, unit control
weight). ``C`` is any 3x3 matrix, so Q may have cross terms; the paper's own
weights do (see :mod:`lvhinf.control.weight_recovery`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lvhinf._validate import as_positive_float, readonly
from lvhinf.errors import InputError

__all__ = ["PitchWeights"]


@dataclass(frozen=True)
class PitchWeights:
    """State weight factor ``C`` (Q = CᵀC) and control weight ``u`` of one design."""

    C: np.ndarray
    u: float = 1.0
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        C = np.asarray(self.C, dtype=float)
        if C.shape != (3, 3):
            raise InputError(f"weights C must be 3x3 (rows of z on [int_e, e, vz]); got shape {C.shape}")
        if not np.all(np.isfinite(C)):
            raise InputError("weights C must be finite")
        object.__setattr__(self, "C", readonly(C))
        object.__setattr__(self, "u", as_positive_float(self.u, "weight u"))

    @classmethod
    def diagonal(cls, int_e: float, e: float, vz: float, u: float = 1.0, *, name: str = "diagonal") -> "PitchWeights":
        """z = [int_e ∫e, e e, vz vz, u u] (each weight finite and >= 0)."""
        for label, value in (("int_e", int_e), ("e", e), ("vz", vz)):
            if not (np.isfinite(value) and value >= 0.0):
                raise InputError(f"weight {label} must be a finite number >= 0; got {value!r}")
        return cls(np.diag([float(int_e), float(e), float(vz)]), u=u, name=name)

    @property
    def Q(self) -> np.ndarray:
        """State weight ``CᵀC``."""
        return self.C.T @ self.C

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """``(C1, D12)`` of the weighted performance output."""
        C1 = np.vstack([self.C, np.zeros((1, 3))])
        D12 = np.array([[0.0], [0.0], [0.0], [self.u]])
        return C1, D12

    def as_dict(self) -> dict:
        return {"name": self.name, "source": self.source, "C": self.C.tolist(), "Q": self.Q.tolist(), "u": self.u}
