"""Greensite's rigid-body drift-form pitch model (Greensite, NASA CR-820 series; the
GreensiteLPV_DATA.txt course data set).

State ``x = [z, ż, θ, θ̇]``, input δ, disturbance the wind angle αw:

    z̈ = a1 ż + (a1 V + a4) θ + a3 δ - a1 V αw
    θ̈ = (A6/V) ż + A6 θ + K1 δ - A6 αw

(written once, in :mod:`lvhinf.vehicle.equations`; the matrices are read off it).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from lvhinf._validate import readonly
from lvhinf.errors import InputError
from lvhinf.vehicle.equations import DRIFT, linear_matrices

__all__ = ["DriftPlant", "drift_plant", "DRIFT_STATES"]

DRIFT_STATES = DRIFT.states


@dataclass(frozen=True)
class DriftPlant:
    A: np.ndarray  # (4, 4)
    B: np.ndarray  # (4, 1), δ
    Bw: np.ndarray  # (4, 1), αw


def drift_plant(c: Mapping[str, float], *, time_s: float | None = None) -> DriftPlant:
    """Matrices of the drift-form model from a mapping with V, A6, K1, a1, a3, a4."""
    try:
        values = [float(c[k]) for k in DRIFT.coefficients]
    except KeyError as exc:
        raise InputError(f"drift model: coefficient {exc.args[0]!r} is missing") from None
    V = values[0]
    if not V > 1.0:
        when = f" at t = {time_s:g} s" if time_s is not None else ""
        raise InputError(
            f"drift model: V = {V:g} m/s{when}; the model divides by V (A6/V) and is not "
            "defined at standstill (the Greensite file has V = 0 at t = 0 s: start at t >= 1 s)"
        )
    A, B, Bw = linear_matrices(DRIFT, values)
    return DriftPlant(readonly(A), readonly(B), readonly(Bw))
