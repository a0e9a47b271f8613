"""H∞ state-feedback design of the pitch-rate autopilot at one flight time.

The paper's Eq. 1 leaves the performance output ``y = Cx + Du`` unstated beyond
its assumption ``Dᵀ[C D] = [0 I]``. Here it is a diagonal weighting of the
state and the control:

    z = [w_int ∫e, w_e e, w_vz vz, w_u u],
    C1 = [diag(w_int, w_e, w_vz); 0],   D12 = [0, 0, 0, w_u]ᵀ,

which meets the assumption for ``w_u = 1``. The defaults are provisional:
unit weights on the tracking error and its integral, the control and a small
weight on vz (in m/s, three orders of magnitude above the rad-scale errors),
until the weight recovery of the reproduction work settles them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from lvhinf._validate import as_positive_float
from lvhinf.core.hinf import StateFeedbackResult, hinf_state_feedback
from lvhinf.errors import InputError
from lvhinf.vehicle.body import TrackingErrorPlant, tracking_error_plant

__all__ = ["PitchWeights", "DEFAULT_WEIGHTS", "PitchDesign", "design_pitch_autopilot"]


@dataclass(frozen=True)
class PitchWeights:
    """Diagonal performance weights on ``[∫e, e, vz]`` and on the control."""

    int_e: float = 1.0
    e: float = 1.0
    vz: float = 1e-3
    u: float = 1.0
    provisional: bool = True

    def __post_init__(self) -> None:
        for name in ("int_e", "e", "vz"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise InputError(f"weight {name} must be a finite number >= 0; got {value!r}")
        as_positive_float(self.u, "weight u")

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """``(C1, D12)`` of the weighted performance output."""
        C1 = np.vstack([np.diag([self.int_e, self.e, self.vz]), np.zeros((1, 3))])
        D12 = np.array([[0.0], [0.0], [0.0], [self.u]])
        return C1, D12

    def as_dict(self) -> dict:
        return asdict(self)


DEFAULT_WEIGHTS = PitchWeights()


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
