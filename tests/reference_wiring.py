"""The pitch loop wired block by block with python-control (plant, servo,
gyro, accelerometer and a static law): an independent reference for the
toolkit's own loop assembly, used only in tests."""

from __future__ import annotations

import control
import numpy as np

from lvhinf.vehicle import tracking_error_plant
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
