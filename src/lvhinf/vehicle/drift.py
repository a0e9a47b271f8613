"""Greensite's rigid-body drift-form pitch model (shared/data/greensite README).

State ``x = [z, ż, θ, θ̇]``, input δ, disturbance the wind angle αw:

    z̈ = a1 ż + (a1 V + a4) θ + a3 δ - a1 V αw
    θ̈ = (A6/V) ż + A6 θ + K1 δ - A6 αw
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from lvhinf._validate import readonly
from lvhinf.errors import InputError

__all__ = ["DriftPlant", "drift_plant", "DRIFT_STATES"]

DRIFT_STATES = ("z", "zdot", "theta", "q")


@dataclass(frozen=True)
class DriftPlant:
    A: np.ndarray  # (4, 4)
    B: np.ndarray  # (4, 1), δ
    Bw: np.ndarray  # (4, 1), αw


def drift_plant(c: Mapping[str, float], *, time_s: float | None = None) -> DriftPlant:
    """Matrices of the drift-form model from a mapping with V, A6, K1, a1, a3, a4."""
    try:
        V, A6, K1, a1, a3, a4 = (float(c[k]) for k in ("V", "A6", "K1", "a1", "a3", "a4"))
    except KeyError as exc:
        raise InputError(f"drift model: coefficient {exc.args[0]!r} is missing") from None
    if not V > 1.0:
        when = f" at t = {time_s:g} s" if time_s is not None else ""
        raise InputError(
            f"drift model: V = {V:g} m/s{when}; the model divides by V (A6/V) and is not "
            "defined at standstill (the Greensite file has V = 0 at t = 0 s: start at t >= 1 s)"
        )
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [0.0, a1, a1 * V + a4, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, A6 / V, A6, 0.0],
        ]
    )
    B = np.array([[0.0], [a3], [0.0], [K1]])
    Bw = np.array([[0.0], [-a1 * V], [0.0], [-A6]])
    return DriftPlant(readonly(A), readonly(B), readonly(Bw))
