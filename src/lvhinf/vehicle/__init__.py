"""Vehicle models: coefficient tables, the reference vehicle, the Greensite data
set, pitch program, actuators and disturbances.

Imports of the heavier parts (the reference vehicle needs the atmosphere) are
done on first use, so ``import lvhinf`` stays light.
"""

from lvhinf.vehicle.body import TrackingErrorPlant, tracking_error_plant
from lvhinf.vehicle.io import read_greensite, read_table, write_csv, write_json
from lvhinf.vehicle.paper import PAPER_DESIGN_POINTS, paper_coefficients
from lvhinf.vehicle.table import CoefficientTable, DriftTable

__all__ = [
    "TrackingErrorPlant",
    "tracking_error_plant",
    "PAPER_DESIGN_POINTS",
    "paper_coefficients",
    "CoefficientTable",
    "DriftTable",
    "read_table",
    "read_greensite",
    "write_csv",
    "write_json",
    "reference_vehicle",
    "plant_at",
]


def reference_vehicle(**kwargs) -> CoefficientTable:
    """The paper's reference vehicle (see :mod:`lvhinf.vehicle.reference`)."""
    from lvhinf.vehicle.reference import reference_vehicle as build

    return build(**kwargs)


def plant_at(table: CoefficientTable, t: float) -> TrackingErrorPlant:
    """Eq. 11 at a frozen time (see :mod:`lvhinf.vehicle.plant`)."""
    from lvhinf.vehicle.plant import plant_at as build

    return build(table, t)
