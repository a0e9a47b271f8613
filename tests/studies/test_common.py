"""studies.common: the one loss-of-control definition, the one flight route,
and the one worst-margin definition (FlightMargins.worst)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lvhinf.analysis.margins import margins_along_flight
from lvhinf.control.paper import paper_lti_controller
from lvhinf.studies.common import LOSS_OF_CONTROL_DEG, WorstMargin, fly
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO
from lvhinf.vehicle.disturbances import PaperDisturbance
from lvhinf.vehicle.reference import reference_vehicle


def test_a_flight_through_fly_carries_its_loss_of_control():
    table = reference_vehicle()
    f = fly(table, paper_lti_controller(), PaperDisturbance(), (0.0, 90.0))
    assert f.result is not None and f.t.shape == f.e.shape == f.pitch_error.shape
    # The kernel's loss time (first 2 ms step beyond 10°) against the recorded pitch error.
    beyond = np.flatnonzero(np.abs(f.pitch_error) > math.radians(LOSS_OF_CONTROL_DEG))
    assert f.figures.loss_of_control_s <= f.t[beyond[0]] < f.figures.loss_of_control_s + 0.05 + 1e-9
    assert f.figures.lost  # the Eq. 15 gain does not hold the vehicle past its design point (tests/report)
    assert np.allclose(f.pitch_error, f.result.histories["theta_c"][:, 0] - f.result.histories["theta"][:, 0],
                       atol=1e-12, equal_nan=True)  # ∫e is the pitch error θc - θ


@pytest.fixture(scope="module")
def lti_margins():
    """The LTI gain's margins at a few times, two of them past the time its frozen loop goes unstable."""
    table = reference_vehicle()
    return margins_along_flight(table, paper_lti_controller(), np.array([0.0, 30.0, 40.0, 60.0, 100.0, 140.0]),
                                servo=PAPER_SERVO, gyro=PAPER_GYRO)


@pytest.mark.parametrize("name", ["rigid_pm_deg", "gm_increase_db", "delay_margin_s", "disk_alpha",
                                  "gm_reduction_db", "aero_gm_db"])
def test_the_worst_margin_is_over_the_stable_times(lti_margins, name):
    fm = lti_margins
    assert not fm.stable.all() and fm.stable.any()  # the grid has both kinds of time
    # Independently of FlightMargins.worst: straight from the LoopMargins objects.
    candidates = [(getattr(m, name) if name != "disk_alpha" else m.disk.alpha, t)
                  for m, t in zip(fm.margins, fm.times, strict=True)
                  if m.stable and (getattr(m, name) if name != "disk_alpha" else m.disk) is not None]
    reduction = name in ("gm_reduction_db", "aero_gm_db")
    value, time_s = (max if reduction else min)(candidates, key=lambda vt: vt[0])
    assert fm.worst(name) == value and fm.worst_time_s(name) == time_s
    assert WorstMargin.of(fm, name) == WorstMargin(name, value, time_s)
    if reduction:  # negative dB: the worst allows the smallest gain reduction
        assert value < 0 and value == max(v for v, _ in candidates)


def test_no_stable_time_means_no_worst_margin(lti_margins):
    from dataclasses import replace

    unstable_only = replace(lti_margins, margins=tuple(m for m in lti_margins.margins if not m.stable),
                            times=lti_margins.times[~lti_margins.stable])
    assert unstable_only.worst("rigid_pm_deg") is None and unstable_only.worst_time_s("rigid_pm_deg") is None
