"""The paper's published controllers (A. Graells, F. Carrabina, "Robust
Design of H∞ Controller for a Launch Vehicle Autopilot against Disturbances").

* Eq. 12: X∞ of the "LTV" design at t = 100 s (Table 1), γ = 7.8, used through
  Eq. 13 as K(t) = B(t)ᵀ X with B(t) from the vehicle;
* Eq. 14: X∞ of the LTI design at t = 60 s (Table 2), γ = 20;
* Eq. 15: the LTI gain K = [1.4141, 1.5804, 0.0024] (u = -K x̂).

Numbers as printed (four decimals). The paper does not state its performance
weights; :data:`PAPER_WEIGHTS` are the weights recovered from these printed
matrices by :func:`lvhinf.control.weight_recovery.recover_weight` (``lvhinf
reproduce`` re-derives them and reports the agreement): designed on Table 2 at
γ = 20 (resp. Table 1 at γ = 7.8), they give an X∞ and K whose every entry
rounds to the printed one. The weights differ between the two designs — no
single weight reproduces both — so the paper apparently re-weighted between
them.
"""

from __future__ import annotations

import numpy as np

from lvhinf._validate import readonly
from lvhinf.control.controllers import Controller, paper_ltv, static_gain
from lvhinf.control.weights import PitchWeights
from lvhinf.vehicle.table import CoefficientTable

__all__ = [
    "PAPER_X_LTV",
    "PAPER_X_LTI",
    "PAPER_K_LTI",
    "PAPER_GAMMA",
    "PAPER_WEIGHTS",
    "paper_lti_controller",
    "paper_ltv_controller",
]

PAPER_X_LTV = readonly(np.array([[63.3031, 0.6819, 0.034], [0.6819, 1.8298, -0.0002], [0.034, -0.0002, 0.0]]))
PAPER_X_LTI = readonly(np.array([[25.4427, 0.7938, 0.0405], [0.7938, 0.809, 0.0013], [0.0405, 0.0013, 0.0001]]))
PAPER_K_LTI = readonly(np.array([[1.4141, 1.5804, 0.0024]]))
#: γ of each published design: "ltv" at t = 100 s (§4.1), "lti" at t = 60 s (§4.2).
PAPER_GAMMA = {"ltv": 7.8, "lti": 20.0}

# Upper-triangular factors C (Q = CᵀC) from recover_weight on Tables 1-2 and
# Eqs. 12, 14, 15 (10 significant digits; any C rounding to these reproduces
# the printed digits, see tests/control/test_weight_recovery.py).
PAPER_WEIGHTS = {
    "lti": PitchWeights(
        np.array([
            [1.2131491809e00, 1.3178467271e00, 1.9552314041e-03],
            [0.0, 1.0463519204e00, 3.8098456692e-04],
            [0.0, 0.0, 6.2042357173e-05],
        ]),
        name="paper-lti",
        source="recovered from the paper's LTI design (Table 2, gamma 20, Eqs. 14-15)",
    ),
    "ltv": PitchWeights(
        np.array([
            [1.0281217351e00, 3.4350294641e00, -4.5547073408e-04],
            [0.0, 1.0353591854e00, -6.3372522766e-07],
            [0.0, 0.0, 1.1746193319e-04],
        ]),
        name="paper-ltv",
        source="recovered from the paper's LTV design (Table 1, gamma 7.8, Eq. 12)",
    ),
}


def paper_lti_controller() -> Controller:
    """Eq. 15 as a static gain."""
    return static_gain(PAPER_K_LTI, name="lti", description="the paper's LTI gain (Eq. 15, designed at t = 60 s)")


def paper_ltv_controller(table: CoefficientTable) -> Controller:
    """Eq. 13 with the Eq. 12 X∞ and B(t) of ``table``."""
    return paper_ltv(PAPER_X_LTV, table, name="ltv",
                     description="the paper's LTV law K(t) = B(t)ᵀ X∞ (Eqs. 12-13, X∞ from t = 100 s)")
