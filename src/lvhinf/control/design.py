"""H∞ state-feedback design of the pitch-rate autopilot at one flight time.

The performance output is ``z = [C x̂; u]`` (:class:`PitchWeights`), which meets
the paper's assumption ``Dᵀ[C D] = [0 I]``. The default weight is the one
recovered from the paper's LTI design (:data:`lvhinf.control.paper.PAPER_WEIGHTS`
``["lti"]``): with it the t = 60 s design at γ = 20 reproduces Eqs. 14-15 to
every printed digit. It was chosen over the LTV one as the default because it
is pinned by both a printed X∞ and a printed gain.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from lvhinf.control.paper import PAPER_WEIGHTS
from lvhinf.control.weights import PitchWeights
from lvhinf.core.hinf import StateFeedbackResult, hinf_state_feedback
from lvhinf.vehicle.body import TrackingErrorPlant, tracking_error_plant

__all__ = ["PitchWeights", "DEFAULT_WEIGHTS", "PitchDesign", "design_pitch_autopilot"]

DEFAULT_WEIGHTS = PAPER_WEIGHTS["lti"]


@dataclass(frozen=True)
class PitchDesign:
    """A certified pitch-autopilot design at one flight time."""

    time_s: float
    plant: TrackingErrorPlant
    weights: PitchWeights
    result: StateFeedbackResult
    gamma_requested: float | None


def design_pitch_autopilot(
    coefficients: Mapping[str, float],
    *,
    time_s: float,
    gamma: float | None = None,
    weights: PitchWeights = DEFAULT_WEIGHTS,
    rtol: float = 1e-4,
) -> PitchDesign:
    """Design ``u = -K x̂`` on the Eq. 11 plant with ``T_zw`` from ``w`` to ``z``.

    ``gamma=None`` searches the optimal γ; a given γ that cannot be met raises
    :class:`~lvhinf.errors.InfeasibleError` with the optimum's bracket.
    """
    plant = tracking_error_plant(coefficients)
    C1, D12 = weights.matrices()
    result = hinf_state_feedback(plant.A, plant.Bw, plant.B, C1, D12, gamma=gamma, rtol=rtol)
    return PitchDesign(
        time_s=float(time_s),
        plant=plant,
        weights=weights,
        result=result,
        gamma_requested=None if gamma is None else float(gamma),
    )
