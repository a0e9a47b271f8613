"""Controller objects for the pitch autopilot: state in, command out.

All laws are ``δc = -K(t) x̂m`` on the measured tracking-error state
``x̂m = [∫e, e, vz]`` (paper Eq. 3 sign). They differ in how K(t) is formed:

* :class:`StaticGain` — one gain for the whole flight (the paper's LTI design,
  Eq. 15); a batch of gains (one per flight) is allowed;
* :class:`PaperLTV` — the paper's Eq. 13: ``K(t) = B(t)ᵀ X`` with X fixed from
  one design point and B(t) from the vehicle table;
* :class:`ScheduledGain` — gains designed on a time grid, interpolated
  linearly in time in between (constant outside the grid).

A simulator asks for the gain on its whole time grid once (:meth:`gains`), so
the time loop does no interpolation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lvhinf._validate import as_matrix, readonly
from lvhinf.errors import InputError
from lvhinf.vehicle.table import CoefficientTable

__all__ = ["Controller", "StaticGain", "PaperLTV", "ScheduledGain"]


class Controller:
    """Interface: ``gains(t)`` -> (len(t), 3) or (N, 3) for per-flight gains."""

    per_flight = False

    def gains(self, t: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def command(self, t: float, x: np.ndarray) -> np.ndarray:
        """δc = -K(t) x for a state x of shape (..., 3)."""
        K = self.gains(np.array([t]))[0] if not self.per_flight else self.gains(np.array([t]))
        return -np.sum(np.asarray(x) * K, axis=-1)


@dataclass(frozen=True)
class StaticGain(Controller):
    """u = -K x̂ with K of shape (1, 3), or (N, 3): one gain per flight."""

    K: np.ndarray
    name: str = "lti"

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=float)
        if K.ndim == 2 and K.shape[0] != 1:
            object.__setattr__(self, "K", readonly(as_matrix(K, "K", cols=3)))
        else:
            object.__setattr__(self, "K", readonly(as_matrix(np.atleast_2d(K), "K", rows=1, cols=3)))

    @property
    def per_flight(self) -> bool:  # type: ignore[override]
        return self.K.shape[0] > 1

    def gains(self, t: np.ndarray) -> np.ndarray:
        if self.per_flight:
            return self.K
        return np.broadcast_to(self.K[0], (np.size(t), 3))


@dataclass(frozen=True)
class PaperLTV(Controller):
    """Paper Eq. 13: K(t) = B(t)ᵀ X, B(t) = [0, -Mδ(t), Zδ(t)]ᵀ."""

    X: np.ndarray
    table: CoefficientTable
    name: str = "ltv"

    def __post_init__(self) -> None:
        object.__setattr__(self, "X", readonly(as_matrix(self.X, "X", rows=3, cols=3)))

    def gains(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, float)
        B = np.zeros((t.size, 3))
        B[:, 1] = -self.table.values("Mdelta", t)
        B[:, 2] = self.table.values("Zdelta", t)
        return B @ self.X


@dataclass(frozen=True)
class ScheduledGain(Controller):
    """Gains K_i (n, 1, 3) or (n, 3) at times t_i, linear in between."""

    times: np.ndarray
    K: np.ndarray
    name: str = "scheduled"

    def __post_init__(self) -> None:
        times = np.asarray(self.times, float)
        K = np.asarray(self.K, float).reshape(times.size, 3) if np.size(self.K) == 3 * times.size else None
        if K is None:
            raise InputError(f"ScheduledGain: K has {np.size(self.K)} entries for {times.size} times (need 3 each)")
        if times.ndim != 1 or times.size < 1 or np.any(np.diff(times) <= 0):
            raise InputError("ScheduledGain: times must be a strictly increasing 1-D grid")
        if not np.all(np.isfinite(K)):
            raise InputError("ScheduledGain: K has non-finite entries")
        object.__setattr__(self, "times", readonly(times))
        object.__setattr__(self, "K", readonly(K))

    def gains(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, float)
        return np.stack([np.interp(t, self.times, self.K[:, j]) for j in range(3)], axis=-1)
