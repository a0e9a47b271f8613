"""The dynamic-controller flight against the compiled kernel (a static gain
written as a controller without states flies the same flight)."""

from __future__ import annotations

import pytest

from lvhinf.control.loop import static_gain
from lvhinf.control.paper import PAPER_K_LTI, paper_lti_controller
from lvhinf.errors import InputError
from lvhinf.sim import SimulationConfig, simulate
from lvhinf.sim.dynamic import simulate_dynamic
from lvhinf.vehicle import reference_vehicle
from lvhinf.vehicle.disturbances import PaperDisturbance


def test_static_gain_flies_as_in_the_kernel():
    table = reference_vehicle()
    ours = simulate_dynamic(table, static_gain(PAPER_K_LTI), disturbance=PaperDisturbance(), t_span=(0.0, 45.0))
    kernel = simulate(table, paper_lti_controller(), disturbance=PaperDisturbance(),
                      config=SimulationConfig(t_end_s=45.0)).summary.flight()
    for key in ("rms_rate_error_deg_s", "peak_rate_error_deg_s", "peak_pitch_error_deg", "peak_delta_deg",
                "peak_delta_rate_deg_s"):
        assert ours["summary"][key] == pytest.approx(kernel[key], rel=1e-4), key


def test_controller_of_the_wrong_size_is_named():
    with pytest.raises(InputError, match="3 body-form measurements"):
        simulate_dynamic(reference_vehicle(), static_gain([[1.0, 2.0, 3.0, 4.0]], 4))
