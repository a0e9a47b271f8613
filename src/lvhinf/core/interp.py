"""Fast linear interpolation on a uniform time grid, for integrators that call
their right-hand side thousands of times with a scalar t."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["uniform_interpolant"]


def uniform_interpolant(t0: float, dt: float, values):
    """``f(t)`` linear in t between samples ``values[i]`` at ``t0 + i dt``
    (first axis); held constant outside the grid."""
    values = np.asarray(values, float)
    n = values.shape[0]
    if n < 2 or not dt > 0:
        raise ValueError("uniform_interpolant needs at least two samples and dt > 0")

    def at(t: float) -> np.ndarray:
        x = (t - t0) / dt
        i = int(min(max(math.floor(x), 0), n - 2))
        f = min(max(x - i, 0.0), 1.0)
        return (1.0 - f) * values[i] + f * values[i + 1]

    return at
