"""The RDE-based time-varying H∞ autopilot on the reference vehicle."""

from __future__ import annotations

import numpy as np
import pytest

from lvhinf.control.rde_design import rde_design
from lvhinf.errors import InputError
from lvhinf.sim import simulate
from lvhinf.vehicle import reference_vehicle
from lvhinf.vehicle.disturbances import PaperDisturbance
from lvhinf.vehicle.plant import TimeVaryingPlant


@pytest.fixture(scope="module")
def design():
    return rde_design(reference_vehicle(), gamma=20.0)


def test_gain_is_B_transpose_X_and_vanishes_at_the_horizon(design):
    table = reference_vehicle()
    sol = design.solution
    B = TimeVaryingPlant(table).B(sol.times)[:, :, 0]
    K = design.controller.gains(sol.times)
    assert np.allclose(K, np.einsum("ti,tij->tj", B, sol.X))
    assert np.allclose(sol.X[-1], 0.0)  # terminal condition X(tf) = 0
    assert np.all([np.linalg.eigvalsh(x)[0] > -1e-10 for x in sol.X])


def test_flies_the_whole_flight(design):
    s = simulate(reference_vehicle(), design.controller, disturbance=PaperDisturbance()).summary.flight()
    assert s["diverged_at_s"] is None and s["peak_pitch_error_deg"] < 10.0


def test_infeasible_level_names_the_escape():
    with pytest.raises(InputError, match="the RDE escapes at t ="):
        rde_design(reference_vehicle(), gamma=0.5)
