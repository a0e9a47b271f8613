"""Controllers and the autopilot design on top of the synthesis core."""

from lvhinf.control.design import DEFAULT_WEIGHTS, PitchDesign, PitchWeights, design_pitch_autopilot

__all__ = ["PitchWeights", "DEFAULT_WEIGHTS", "PitchDesign", "design_pitch_autopilot"]
