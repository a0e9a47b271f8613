"""Exception hierarchy of lvhinf.

Every error the toolkit raises on purpose derives from :class:`LvhinfError`,
and the ones about bad input also derive from :class:`ValueError` so that
ordinary ``except ValueError`` code keeps working.
"""

from __future__ import annotations

import math

__all__ = [
    "LvhinfError",
    "InputError",
    "AssumptionError",
    "InfeasibleError",
    "NumericalError",
]


class LvhinfError(Exception):
    """Base class of every error raised by lvhinf."""


class InputError(LvhinfError, ValueError):
    """Malformed input: wrong shape, NaN/inf, non-monotonic grid, unknown name.

    The message names the argument and says what was expected.
    """


class AssumptionError(LvhinfError, ValueError):
    """A theory assumption fails (stabilisability, rank of D12, j-axis zeros).

    The message names the assumption and suggests a fix.
    """


class InfeasibleError(LvhinfError):
    """The requested performance level gamma cannot be met.

    Attributes
    ----------
    gamma : float
        The level that was asked for.
    gamma_feasible : float
        The best (smallest) level known to be feasible, or ``inf`` if none is
        known.
    bracket : tuple of float
        ``(gamma_lower, gamma_feasible)``: the optimum lies in this interval;
        ``gamma_lower`` is the largest level shown to be infeasible.
    reason : str
        Which existence condition failed at ``gamma``.
    """

    def __init__(
        self,
        message: str,
        *,
        gamma: float,
        gamma_feasible: float = math.inf,
        gamma_lower: float = 0.0,
        reason: str = "",
    ) -> None:
        super().__init__(message)
        self.gamma = float(gamma)
        self.gamma_feasible = float(gamma_feasible)
        self.bracket = (float(gamma_lower), float(gamma_feasible))
        self.reason = reason


class NumericalError(LvhinfError, ArithmeticError):
    """A solver produced a result that fails its own checks."""
