"""The two design points the paper prints (its Tables 1 and 2).

Source: A. Graells, F. Carrabina, "Robust Design of H∞ Controller for a Launch
Vehicle Autopilot against Disturbances", Table 1 (t = 100 s)
and Table 2 (t = 60 s). Body-axis pitch coefficients of its Eq. 6, SI units
(1/s, m/s, m/s² per rad, 1/s² per rad) and the paper's sign convention.
The whole flight history (its Fig. 2) is only shown as a picture; the
reference-vehicle model rebuilds it.
"""

from __future__ import annotations

from types import MappingProxyType

from lvhinf.errors import InputError
from lvhinf.vehicle.table import PITCH

__all__ = ["PAPER_DESIGN_POINTS", "COEFFICIENT_NAMES", "paper_coefficients"]

#: Names of the pitch-channel coefficients, in the order of the paper's tables.
COEFFICIENT_NAMES = tuple(PITCH)

_TABLE_1 = {  # t = 100 s
    "Zv": -0.0020551,
    "Zq": 1827.8,
    "Ztheta": -6.4939,
    "Zdelta": -6.2007,
    "Mv": 0.0002725,
    "Mq": -0.014108,
    "Mdelta": -2.1086,
}
_TABLE_2 = {  # t = 60 s
    "Zv": -0.054252,
    "Zq": 608.84,
    "Ztheta": -6.4939,
    "Zdelta": -3.4855,
    "Mv": -0.003439,
    "Mq": -0.18404,
    "Mdelta": -1.9594,
}

#: Flight time (s) -> read-only coefficient mapping.
PAPER_DESIGN_POINTS = MappingProxyType(
    {60.0: MappingProxyType(_TABLE_2), 100.0: MappingProxyType(_TABLE_1)}
)


def paper_coefficients(time_s: float):
    """Coefficients printed in the paper at ``time_s`` (60 s or 100 s)."""
    for t, coefficients in PAPER_DESIGN_POINTS.items():
        if abs(float(time_s) - t) <= 1e-9:
            return coefficients
    known = ", ".join(f"{t:g} s" for t in PAPER_DESIGN_POINTS)
    raise InputError(
        f"time = {time_s!r} s: the paper prints coefficients only at {known} "
        "(Tables 2 and 1); other times need the reference vehicle model"
    )
