"""The linearised pitch loop at a frozen flight time, as the simulation flies it.

Design model (``servo=None, gyro=None``): ``x̂' = (A - B K) x̂``. With the servo
alone: the four states ``[∫e, e, vz, δ]``. With the servo and the rate gyro the
simulation kernel has seven states ``[∫e, e, vz, δ, q_m, q̇_m, ∫e_m]``: the
controller integrates the *measured* error ``e_m = q_c - q_m`` while the
plant's attitude term uses the true ``∫e``. The two integrals differ by a
conserved quantity: from the gyro equation
``q̈_m = ωn² (q - q_m) - 2ζωn q̇_m`` with ``q = q_c - e``,

    ∫e - ∫e_m + (2ζ/ωn) q_m + q̇_m / ωn² = const,

which is zero for a flight started at rest. That eigenvalue at exactly 0 is a
bookkeeping mode, not a stability question, so the loop is returned on the six
states :data:`LOOP_STATE_NAMES` with ∫e eliminated through it. The servo enters
through its linear part (rate limit inactive). Perturbation form: the
reference terms ``q_c``, ``r(t)`` drop out.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from lvhinf._validate import as_matrix
from lvhinf.errors import InputError
from lvhinf.vehicle.actuators import RateGyro, Servo
from lvhinf.vehicle.body import tracking_error_plant

__all__ = ["frozen_closed_loop", "LOOP_STATE_NAMES"]

LOOP_STATE_NAMES = ("e", "vz", "delta", "q_m", "q_m_dot", "int_e_m")


def frozen_closed_loop(
    coefficients: Mapping[str, float], K, *, servo: Servo | None = None, gyro: RateGyro | None = None
) -> np.ndarray:
    """Closed-loop state matrix of ``u = -K x̂`` at one flight time.

    Without servo and gyro: the 3x3 design-model matrix A - B K; servo only:
    4x4 on ``[∫e, e, vz, δ]``; servo and gyro: 6x6 on :data:`LOOP_STATE_NAMES`.
    A gyro without the servo is refused (the simulation always has the servo).
    """
    plant = tracking_error_plant(coefficients)
    K = as_matrix(K, "K", rows=1, cols=3)
    if servo is None and gyro is None:
        return plant.A - plant.B @ K
    if servo is None:
        raise InputError("frozen_closed_loop: the 7-state loop needs the servo (pass servo= with gyro=)")
    n = 4 if gyro is None else 7
    A = np.zeros((n, n))
    A[:3, :3] = plant.A
    A[:3, 3] = plant.B[:, 0]
    tau = servo.time_constant_s
    k_int, k_e, k_vz = K[0]
    A[3, 3] = -1.0 / tau
    # δ' = (δc - δ)/τ, δc = -(k_int ∫e_m + k_e e_m + k_vz vz)
    if gyro is None:
        A[3, :3] -= np.array([k_int, k_e, k_vz]) / tau  # e_m = e, ∫e_m = ∫e
        return A
    ga, _, _, _ = gyro.state_space()
    # q = q_c - e, so in perturbation form the gyro sees -e, and e_m = -q_m.
    A[3, 6] -= k_int / tau
    A[3, 4] += k_e / tau
    A[3, 2] -= k_vz / tau
    A[4, 5] = 1.0
    A[5, 1] = ga[1, 0]  # ωn² (-e - q_m)
    A[5, 4] = ga[1, 0]
    A[5, 5] = ga[1, 1]
    A[6, 4] = -1.0
    # Restrict to the invariant subspace ∫e = ∫e_m - (2ζ/ωn) q_m - q̇_m/ωn².
    wn2, two_zeta_wn = -ga[1, 0], -ga[1, 1]
    T = np.zeros((7, 6))
    T[1:, :] = np.eye(6)
    T[0, 5], T[0, 3], T[0, 4] = 1.0, -two_zeta_wn / wn2, -1.0 / wn2
    return A[1:, :] @ T
