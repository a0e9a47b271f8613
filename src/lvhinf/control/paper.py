"""The paper's published controllers (Graells & Carrabina, shared/reference).

* Eq. 12: X∞ of the "LTV" design at t = 100 s (Table 1), γ = 7.8, used through
  Eq. 13 as K(t) = B(t)ᵀ X with B(t) from the vehicle;
* Eq. 14: X∞ of the LTI design at t = 60 s (Table 2), γ = 20;
* Eq. 15: the LTI gain K = [1.4141, 1.5804, 0.0024] (u = -K x̂).

Numbers as printed (four decimals); the reproduction report discusses how far
that rounding goes.
"""

from __future__ import annotations

import numpy as np

from lvhinf._validate import readonly
from lvhinf.control.controllers import PaperLTV, StaticGain
from lvhinf.vehicle.table import CoefficientTable

__all__ = ["PAPER_X_LTV", "PAPER_X_LTI", "PAPER_K_LTI", "paper_lti_controller", "paper_ltv_controller"]

PAPER_X_LTV = readonly(np.array([[63.3031, 0.6819, 0.034], [0.6819, 1.8298, -0.0002], [0.034, -0.0002, 0.0]]))
PAPER_X_LTI = readonly(np.array([[25.4427, 0.7938, 0.0405], [0.7938, 0.809, 0.0013], [0.0405, 0.0013, 0.0001]]))
PAPER_K_LTI = readonly(np.array([[1.4141, 1.5804, 0.0024]]))


def paper_lti_controller() -> StaticGain:
    """Eq. 15 as a static gain."""
    return StaticGain(PAPER_K_LTI, name="lti")


def paper_ltv_controller(table: CoefficientTable) -> PaperLTV:
    """Eq. 13 with the Eq. 12 X∞ and B(t) of ``table``."""
    return PaperLTV(PAPER_X_LTV, table, name="ltv")
