"""The paper's body-axis pitch model in tracking-error form (its Eq. 11).

With ``e = qc - q`` (Eq. 9) and the state ``x̂ = [∫e, e, vz]``:

    x̂' = A x̂ + B u + Bw w + r(t),

    A  = [[0, 1, 0], [0, Mq, -Mv], [-Zθ, -Zq, Zv]],
    B  = [0, -Mδ, Zδ]ᵀ,
    Bw = [[0, 0], [0, 1], [1, 0]]   (w1 on the vz row, w2 on the error row),

and the command-driven term ``r(t) = [0, q̇c - Mq qc, Zq qc + Zθ ∫qc]ᵀ``.
The equation itself is written once, in :mod:`lvhinf.vehicle.equations`; the
matrices here are read off it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from lvhinf._validate import readonly
from lvhinf.errors import InputError
from lvhinf.vehicle.equations import BODY, linear_matrices

__all__ = ["TrackingErrorPlant", "tracking_error_plant", "STATE_NAMES"]

#: State names of x̂, as used by gains on named states.
STATE_NAMES = BODY.states


@dataclass(frozen=True)
class TrackingErrorPlant:
    """Matrices of Eq. 11 at one flight time."""

    A: np.ndarray
    B: np.ndarray
    Bw: np.ndarray


def _coefficient(coefficients: Mapping[str, float], name: str) -> float:
    try:
        value = float(coefficients[name])
    except KeyError:
        raise InputError(f"coefficient {name!r} is missing (have {sorted(coefficients)})") from None
    except (TypeError, ValueError):
        raise InputError(f"coefficient {name!r} is not a number: {coefficients[name]!r}") from None
    if not np.isfinite(value):
        raise InputError(f"coefficient {name!r} is not finite: {value}")
    return value


def tracking_error_plant(coefficients: Mapping[str, float]) -> TrackingErrorPlant:
    """Build the Eq. 11 matrices from a coefficient mapping (keys Zv ... Mdelta)."""
    A, B, Bw = linear_matrices(BODY, [_coefficient(coefficients, name) for name in BODY.coefficients])
    return TrackingErrorPlant(readonly(A), readonly(B), readonly(Bw))
