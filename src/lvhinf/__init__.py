"""lvhinf: robust H∞ autopilot design, analysis and simulation for launch vehicles."""

from lvhinf.core.hinf import StateFeedbackResult, hinf_state_feedback
from lvhinf.core.norms import NormResult, h2_norm, hinf_norm, hinf_norm_peak
from lvhinf.core.output_feedback import OutputFeedbackResult, hinf_output_feedback
from lvhinf.errors import (
    AssumptionError,
    InfeasibleError,
    InputError,
    LvhinfError,
    NumericalError,
)

__version__ = "0.1.0"

__all__ = [
    "hinf_state_feedback",
    "StateFeedbackResult",
    "hinf_output_feedback",
    "OutputFeedbackResult",
    "hinf_norm",
    "hinf_norm_peak",
    "h2_norm",
    "NormResult",
    "LvhinfError",
    "InputError",
    "AssumptionError",
    "InfeasibleError",
    "NumericalError",
    "__version__",
]
