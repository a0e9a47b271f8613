"""γ*(t) against an LMI, and the schedule's own check across staging."""

from __future__ import annotations

import numpy as np
import pytest

from lvhinf.control.design import DEFAULT_WEIGHTS
from lvhinf.control.schedule import optimal_gamma_curve, scheduled_design
from lvhinf.errors import InputError
from lvhinf.vehicle import reference_vehicle, tracking_error_plant
from lmi_reference import lmi_state_feedback


@pytest.fixture(scope="module")
def table():
    return reference_vehicle()


def test_gamma_curve_brackets_the_lmi_optimum(table):
    """At three flight times the LMI optimum (cvxpy, shares nothing with the
    Riccati code) lies in the certified bracket, to the LMI solver's accuracy."""
    times = np.array([20.0, 40.0, 60.0])  # later, Zq ~ 10³ and the LMI solver fails
    curve = optimal_gamma_curve(table, times)
    C1, D12 = DEFAULT_WEIGHTS.matrices()
    for i, t in enumerate(times):
        plant = tracking_error_plant(table.at(t))
        lmi = lmi_state_feedback(plant.A, plant.Bw, plant.B, C1, D12)
        if lmi.status != "optimal":
            pytest.skip(f"LMI solver: {lmi.status} at t = {t}")
        assert curve.gamma_lower[i] <= lmi.gamma * (1 + 2e-3)
        assert lmi.gamma <= curve.gamma_opt[i] * (1 + 2e-3)
        assert curve.gamma_opt[i] <= curve.gamma[i]


def test_schedule_check_catches_interpolation_across_staging(table):
    """Gains interpolated linearly over the staging jump at 112 s (10-s design
    grid) lose frozen-time stability there; a 2-s grid does not."""
    coarse = scheduled_design(table, np.arange(100.0, 131.0, 10.0))
    assert not coarse.all_stable
    unstable = coarse.check_times[coarse.max_real_pole >= 0]
    assert np.all((unstable > 110.0) & (unstable < 120.0))
    fine = scheduled_design(table, np.arange(100.0, 131.0, 2.0))
    assert fine.all_stable and fine.worst_ratio < 1.2
    # At the design points the schedule is the design.
    assert np.allclose(fine.controller.gains(fine.curve.times), fine.curve.K)


def test_bad_grids_are_named(table):
    with pytest.raises(InputError, match="strictly increasing"):
        optimal_gamma_curve(table, [10.0, 5.0])
    with pytest.raises(InputError, match="leave the table's span"):
        optimal_gamma_curve(table, [10.0, 200.0])
