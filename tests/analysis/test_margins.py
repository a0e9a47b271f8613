"""Margins of the pitch loop: the paper's controllers against python-control
on the same loop wired from blocks, the Greensite drift form, along the flight,
and bad input."""

from __future__ import annotations

import control
import numpy as np
import pytest

from lvhinf.analysis.margins import MarginRequirements, gain_vector, margins_along_flight, margins_at
from lvhinf.control.controllers import state_space
from lvhinf.vehicle.equations import DRIFT
from lvhinf.control.paper import PAPER_K_LTI, paper_ltv_controller
from lvhinf.errors import InputError
from lvhinf.vehicle import reference_vehicle, tracking_error_plant
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO
from lvhinf.vehicle.io import read_greensite
from reference_data import GREENSITE


def static(D, inputs, outputs):
    D = np.atleast_2d(np.asarray(D, float))
    ny, nu = D.shape
    return control.ss(np.zeros((0, 0)), np.zeros((0, nu)), np.zeros((ny, 0)), D, inputs=inputs, outputs=outputs)


def python_control_loop(coefficients, K):
    """The body-form loop with servo and gyro, broken at the servo command, from
    named blocks: L = -(dc_out / dc_in)."""
    plant = tracking_error_plant(coefficients)
    k_int, k_e, k_vz = np.asarray(K, float).ravel()
    wn, z = PAPER_GYRO.natural_frequency_rad_s, PAPER_GYRO.damping
    blocks = [
        control.ss(plant.A, plant.B, np.eye(3), np.zeros((3, 1)), inputs="delta", outputs=["ie", "e", "vz"]),
        control.tf2ss(control.tf([1.0], [PAPER_SERVO.time_constant_s, 1.0]), inputs="dc_in", outputs="delta"),
        static([[-1.0]], inputs="e", outputs="q"),
        control.tf2ss(control.tf([wn**2], [1.0, 2 * z * wn, wn**2]), inputs="q", outputs="qm"),
        static([[-1.0]], inputs="qm", outputs="em"),
        control.tf2ss(control.tf([1.0], [1.0, 0.0]), inputs="em", outputs="iem"),
        static([[k_int, k_e, k_vz]], inputs=["iem", "em", "vz"], outputs="L"),  # L = -u = K y
    ]
    return control.interconnect(blocks, inplist=["dc_in"], outlist=["L"], check_unused=False)


@pytest.mark.parametrize("t", [20.0, 60.0])
def test_paper_lti_margins_match_python_control(t):
    coefficients = reference_vehicle().at(t)
    m = margins_at(coefficients, PAPER_K_LTI, servo=PAPER_SERVO, gyro=PAPER_GYRO).margins
    gm, pm, _, wpc, wgc, _ = control.stability_margins(python_control_loop(coefficients, PAPER_K_LTI), returnall=True)
    ours_gain = sorted(c.frequency for c in m.crossings if c.kind == "gain")
    ours_phase = sorted(c.frequency for c in m.crossings if c.kind == "phase" and c.frequency > 0)
    assert np.allclose(ours_gain, np.sort(wgc), rtol=1e-6)
    assert np.allclose(ours_phase, np.sort(wpc[np.isfinite(wpc) & (wpc > 0)]), rtol=1e-6)
    # python-control's stability_margins does not report the crossing at ω = 0;
    # its frequency response just above ω = 0 gives it independently (its loop
    # keeps the cancelled integrator pair, so the DC gain itself is singular).
    low = complex(python_control_loop(coefficients, PAPER_K_LTI)(1e-9j))
    assert abs(low.imag) < 1e-6 * abs(low)
    dc = low.real
    zero = [c for c in m.crossings if c.frequency == 0.0]
    if dc < 0:
        assert len(zero) == 1 and zero[0].gain_db == pytest.approx(20 * np.log10(-dc), rel=1e-6)
    else:
        assert not zero
    by_freq = dict(zip(wgc, pm, strict=True))
    assert m.rigid_pm_deg == pytest.approx(by_freq[max(wgc)], rel=1e-6)
    assert m.stable


def test_greensite_drift_loop_is_conditionally_stable():
    """An attitude PD law on the Greensite vehicle at 60 s (A6 > 0: unstable
    airframe): an aerodynamic gain-reduction margin below the crossover and a
    rigid-body gain margin above it; the drift z (no gain on it) is not a loop
    state."""
    table = read_greensite(GREENSITE)
    at = margins_at(table, gain_vector({"theta": 2.0, "q": 0.5}, "drift"), time_s=60.0)
    loop, m = at.loop, at.margins
    assert "z" not in loop.state_names
    assert m.stable and m.aero_gm_db < 0 < m.rigid_gm_db
    assert m.aero_gm_freq < m.rigid_pm_freq < m.rigid_gm_freq
    # A dynamic controller equal to the static law gives the same margins.
    dyn = state_space([[-1.0]], np.zeros((1, 4)), [[0.0]], [[0, 0, -2.0, -0.5]], measurements=DRIFT.measurements)
    m2 = margins_at(table.at(60.0), dyn, model="drift", servo=PAPER_SERVO, gyro=PAPER_GYRO, time_s=60.0)
    assert m2.rigid_pm_deg == pytest.approx(m.rigid_pm_deg, rel=1e-9)


def test_margins_along_the_flight_flag_the_lti_loss_of_stability():
    table = reference_vehicle()
    times = np.arange(50.0, 81.0, 2.0)
    fm = margins_along_flight(table, PAPER_K_LTI, times, servo=PAPER_SERVO, gyro=PAPER_GYRO,
                              requirements=MarginRequirements())
    assert fm.stable[0] and not fm.stable[-1]
    first_unstable = times[np.argmin(fm.stable)]
    assert 66.0 <= first_unstable <= 72.0
    assert fm.violations["stable"][0][0] == first_unstable
    ltv = margins_along_flight(table, paper_ltv_controller(table), times, servo=PAPER_SERVO, gyro=PAPER_GYRO)
    assert ltv.stable.all() and np.all(ltv.series("rigid_pm_deg") > 30.0)


def test_bad_input_is_named():
    table = reference_vehicle()
    with pytest.raises(InputError, match="unknown state name.*theta"):
        gain_vector({"theta": 1.0}, "body")
    with pytest.raises(InputError, match="leave the table's span"):
        margins_along_flight(table, PAPER_K_LTI, [10.0, 200.0])
    with pytest.raises(InputError, match="K"):
        margins_at(table.at(60.0), [[1.0, 2.0]])
    with pytest.raises(InputError, match="Bk"):
        state_space(np.zeros((1, 1)), np.zeros((1, 2)), np.zeros((1, 1)), np.zeros((1, 3)),
                    measurements=("int_e_m", "e_m", "vz"))
    with pytest.raises(InputError, match="measurement.*theta"):
        margins_at(table.at(60.0), state_space([], [], [], [[1.0]], measurements=("theta",)))
