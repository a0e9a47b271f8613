"""Vehicle models: coefficient tables, the paper's design points, actuators."""

from lvhinf.vehicle.body import TrackingErrorPlant, tracking_error_plant
from lvhinf.vehicle.paper import PAPER_DESIGN_POINTS, paper_coefficients

__all__ = [
    "TrackingErrorPlant",
    "tracking_error_plant",
    "PAPER_DESIGN_POINTS",
    "paper_coefficients",
]
