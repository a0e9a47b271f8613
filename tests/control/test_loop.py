"""The frozen-time loop against the same loop assembled block by block with
python-control (plant, servo, gyro and controller transfer functions)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from lvhinf.control.loop import frozen_closed_loop
from lvhinf.control.paper import PAPER_K_LTI
from lvhinf.errors import InputError
from lvhinf.vehicle import reference_vehicle, tracking_error_plant
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO


def static(D, inputs, outputs):
    D = np.atleast_2d(np.asarray(D, float))
    ny, nu = D.shape
    return control.ss(np.zeros((0, 0)), np.zeros((0, nu)), np.zeros((ny, 0)), D, inputs=inputs, outputs=outputs)


def reference_poles(coefficients, K, *, gyro: bool, ka: float = 0.0) -> np.ndarray:
    """Closed-loop poles of the loop wired from named blocks (python-control);
    ``ka``: δc -= ka a_n, the accelerometer a_n = Zv vz + Zδ δ."""
    plant = tracking_error_plant(coefficients)
    k_int, k_e, k_vz = np.asarray(K, float).ravel()
    tau = PAPER_SERVO.time_constant_s
    blocks = [
        control.ss(plant.A, plant.B, np.eye(3), np.zeros((3, 1)), inputs="delta", outputs=["ie", "e", "vz"]),
        control.tf2ss(control.tf([1.0], [tau, 1.0]), inputs="dc0", outputs="delta"),
        static([[float(coefficients["Zv"]), float(coefficients["Zdelta"])]], inputs=["vz", "delta"], outputs="an"),
        static([[1.0, -ka]], inputs=["dc", "an"], outputs="dc0"),
    ]
    if gyro:
        wn, z = PAPER_GYRO.natural_frequency_rad_s, PAPER_GYRO.damping
        blocks += [
            static([[-1.0]], inputs="e", outputs="q"),  # q = q_c - e, q_c = 0
            control.tf2ss(control.tf([wn**2], [1.0, 2 * z * wn, wn**2]), inputs="q", outputs="qm"),
            static([[-1.0]], inputs="qm", outputs="em"),  # e_m = q_c - q_m
            control.tf2ss(control.tf([1.0], [1.0, 0.0]), inputs="em", outputs="iem"),
            static([[-k_int, -k_e, -k_vz]], inputs=["iem", "em", "vz"], outputs="dc"),
        ]
    else:
        blocks.append(static([[-k_int, -k_e, -k_vz]], inputs=["ie", "e", "vz"], outputs="dc"))
    loop = control.interconnect(blocks, inplist=["delta"], outlist=["e"], check_unused=False)
    return np.linalg.eigvals(loop.A)


def matched(a, b) -> float:
    a, b = np.sort_complex(a), np.sort_complex(b)
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


@pytest.mark.parametrize("t", [20.0, 60.0, 80.0, 130.0])
def test_servo_and_gyro_loop_matches_python_control(t):
    coefficients = reference_vehicle().at(t)
    ours = np.linalg.eigvals(frozen_closed_loop(coefficients, PAPER_K_LTI, servo=PAPER_SERVO, gyro=PAPER_GYRO))
    ref = reference_poles(coefficients, PAPER_K_LTI, gyro=True)
    # python-control keeps both integrators: one more pole, at the origin (the
    # conserved offset between true and measured attitude error).
    k = int(np.argmin(np.abs(ref)))
    assert abs(ref[k]) < 1e-6
    assert matched(ours, np.delete(ref, k)) < 1e-6


@pytest.mark.parametrize("t", [20.0, 100.0])
def test_servo_loop_and_design_model(t):
    coefficients = reference_vehicle().at(t)
    ours = np.linalg.eigvals(frozen_closed_loop(coefficients, PAPER_K_LTI, servo=PAPER_SERVO))
    assert matched(ours, reference_poles(coefficients, PAPER_K_LTI, gyro=False)) < 1e-6
    plant = tracking_error_plant(coefficients)
    assert np.allclose(frozen_closed_loop(coefficients, PAPER_K_LTI), plant.A - plant.B @ PAPER_K_LTI)


@pytest.mark.parametrize("t", [20.0, 60.0, 100.0])
def test_an_accelerometer_gain_matches_python_control(t):
    """A load-relief gain on an_m beside the paper's gain: the loop broken at
    δc against the blocks wired by python-control (servo, gyro, accelerometer)."""
    from lvhinf.control.controllers import static_gain

    coefficients = reference_vehicle().at(t)
    ka = 0.005
    law = static_gain(np.append(np.asarray(PAPER_K_LTI, float).ravel(), ka)[None, :],
                      measurements=("int_e_m", "e_m", "vz", "an_m"))
    ours = np.linalg.eigvals(frozen_closed_loop(coefficients, law, servo=PAPER_SERVO, gyro=PAPER_GYRO))
    ref = reference_poles(coefficients, PAPER_K_LTI, gyro=True, ka=ka)
    k = int(np.argmin(np.abs(ref)))
    assert abs(ref[k]) < 1e-6
    assert matched(ours, np.delete(ref, k)) < 1e-6
    plain = np.linalg.eigvals(frozen_closed_loop(coefficients, PAPER_K_LTI, servo=PAPER_SERVO, gyro=PAPER_GYRO))
    assert matched(ours, plain) > 1e-3  # the gain moves the poles
    with pytest.raises(InputError, match="without the servo"):
        frozen_closed_loop(coefficients, law)


def test_bad_loop_requests_are_named():
    coefficients = reference_vehicle().at(60.0)
    with pytest.raises(InputError, match="needs the servo"):
        frozen_closed_loop(coefficients, PAPER_K_LTI, gyro=PAPER_GYRO)
    with pytest.raises(InputError, match="K"):
        frozen_closed_loop(coefficients, [[1.0, 2.0]])


def test_a_controller_integrating_the_rate_error_has_the_static_gains_margins():
    # δc = -12 xk - 4.5 e_m with ẋk = e_m is the static gain [12, 4.5, 0] on
    # [∫e_m, e_m, vz]: the same loop, with one more integrator whose difference
    # from ∫e_m is a conserved quantity (an exact zero eigenvalue), which the
    # loop leaves out; the margins must agree.
    import lvhinf
    from lvhinf.analysis.margins import margins_at
    from lvhinf.control.controllers import state_space

    table = lvhinf.reference_vehicle()
    pi = state_space([[0.0]], [[1.0, 0.0]], [[-12.0]], [[-4.5, -0.01]], measurements=("e_m", "vz"))
    for t in (20.0, 50.0, 90.0):
        a = margins_at(table, pi, time_s=t).margins
        b = margins_at(table, np.array([[12.0, 4.5, 0.01]]), time_s=t).margins
        assert a.stable == b.stable
        for name in ("rigid_pm_deg", "gm_reduction_db", "gm_increase_db", "delay_margin_s"):
            x, y = getattr(a, name), getattr(b, name)
            assert (x is None) == (y is None) and (x is None or abs(x - y) <= 1e-7 * max(1.0, abs(y))), (t, name)
