"""The two pitch-plane plant forms, each written once as a compiled function.

Every user of a plant equation calls these: the compiled flight kernel
(inlined, once per flight and RK4 stage) and the frozen-time matrices of the
design and margin analyses, which are read off the same function by
evaluating it on unit vectors (exact: the equations are linear in the state,
the input and the disturbance).

Body form, the paper's Eq. 11 (state ``x̂ = [∫e, e, vz]``, e = qc - q, Eq. 9):

    d∫e/dt = e
    ė  = Mq e - Mv vz - Mδ δ + (q̇c - Mq qc) + w2
    v̇z = -Zθ ∫e - Zq e + Zv vz + Zδ δ + (Zq qc + Zθ ∫qc) + w1

i.e. A = [[0, 1, 0], [0, Mq, -Mv], [-Zθ, -Zq, Zv]], B = [0, -Mδ, Zδ]ᵀ,
Bw = [[0, 0], [0, 1], [1, 0]] and r(t) = [0, q̇c - Mq qc, Zq qc + Zθ ∫qc]ᵀ.
The pitch rate the gyro sees is q = qc - e.

Drift form (Greensite; state ``[z, ż, θ, q]``, disturbance the wind angle αw):

    z̈ = a1 ż + (a1 V + a4) θ + a3 δ - a1 V αw
    q̇ = (A6/V) ż + A6 θ + K1 δ - A6 αw

The gyro sees q itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["PlantForm", "BODY", "DRIFT", "FORMS", "body_rhs", "drift_rhs", "linear_matrices"]


@njit(cache=True, inline="always", error_model="numpy")
def body_rhs(Zv, Zq, Zt, Zd, Mv, Mq, Md, int_e, e, vz, delta, w1, w2, qc, qc_dot, int_qc):
    """Eq. 11: (d∫e/dt, ė, v̇z)."""
    d_e = Mq * e - Mv * vz - Md * delta + (qc_dot - Mq * qc) + w2
    d_vz = -Zt * int_e - Zq * e + Zv * vz + Zd * delta + (Zq * qc + Zt * int_qc) + w1
    return e, d_e, d_vz


@njit(cache=True, inline="always", error_model="numpy")
def drift_rhs(V, A6, K1, a1, a3, a4, z, zdot, theta, q, delta, alpha_w):
    """Drift form: (ż, z̈, θ̇, q̇)."""
    zddot = a1 * zdot + (a1 * V + a4) * theta + a3 * delta - a1 * V * alpha_w
    qdot = (A6 / V) * zdot + A6 * theta + K1 * delta - A6 * alpha_w
    return zdot, zddot, q, qdot


@dataclass(frozen=True)
class PlantForm:
    """What the rest of the toolkit needs to know of a plant form."""

    name: str
    coefficients: tuple[str, ...]  # the table columns the equation takes, in order
    states: tuple[str, ...]
    measurements: tuple[str, ...]  # what a controller may see (gyro-measured rate where the rate enters)
    disturbances: tuple[str, ...]
    code: int  # the kernel's switch


#: Paper Eq. 11. The controller sees ∫e_m, e_m = qc - q_m (gyro) and vz.
BODY = PlantForm("body", ("Zv", "Zq", "Ztheta", "Zdelta", "Mv", "Mq", "Mdelta"), ("int_e", "e", "vz"),
                 ("int_e_m", "e_m", "vz"), ("w1", "w2"), 0)
#: Greensite's drift form. The controller sees z, ż, θ and the gyro's q_m.
DRIFT = PlantForm("drift", ("V", "A6", "K1", "a1", "a3", "a4"), ("z", "zdot", "theta", "q"),
                  ("z", "zdot", "theta", "q_m"), ("alpha_w",), 1)
FORMS = {"body": BODY, "drift": DRIFT}


def _evaluate(form: PlantForm, c, x, delta, w):
    if form is BODY:
        return np.array(body_rhs(*c, *x, delta, w[0], w[1], 0.0, 0.0, 0.0))
    return np.array(drift_rhs(*c, *x, delta, w[0]))


def linear_matrices(form: PlantForm, coefficients) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, Bw) of the form at frozen coefficients (a sequence in
    ``form.coefficients`` order), read off the compiled equation column by
    column (reference terms zero)."""
    c = tuple(float(v) for v in coefficients)
    n, nw = len(form.states), len(form.disturbances)
    zero_w = np.zeros(nw)
    A = np.column_stack([_evaluate(form, c, np.eye(n)[j], 0.0, zero_w) for j in range(n)])
    B = _evaluate(form, c, np.zeros(n), 1.0, zero_w)[:, None]
    Bw = np.column_stack([_evaluate(form, c, np.zeros(n), 0.0, np.eye(nw)[j]) for j in range(nw)])
    # + 0.0 turns the -0.0 of a product with a zero state into +0.0.
    return A + 0.0, B + 0.0, Bw + 0.0
