"""The H∞ Riccati differential equation: closed forms, the escape-time
optimum, and the infinite-horizon limit against the algebraic solver."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize as so

from lvhinf.core.rde import hinf_rde, rde_optimal_gamma
from lvhinf.core.riccati import hinf_care
from lvhinf.errors import InputError

a, q, T = -0.5, 1.0, 5.0


def scalar(x):
    return lambda t: np.array([[x]])


def test_scalar_closed_form():
    """-Ẋ = 2aX - cX² + q, c = 1 - γ⁻², X(T) = 0: X(τ) = x1 x2 (1 - e^{-kτ}) / (x2 - x1 e^{-kτ})."""
    g = 2.0
    c = 1 - g**-2
    r = hinf_rde(scalar(a), scalar(1.0), scalar(1.0), [[q]], [[1.0]], g, 0.0, T)
    x1, x2 = (a + math.sqrt(a * a + c * q)) / c, (a - math.sqrt(a * a + c * q)) / c
    k = c * (x1 - x2)
    tau = T - r.times
    exact = x1 * x2 * (1 - np.exp(-k * tau)) / (x2 - x1 * np.exp(-k * tau))
    assert r.exists
    assert np.max(np.abs(r.X[:, 0, 0] - exact)) < 1e-7


def test_optimal_gamma_is_where_the_escape_time_equals_the_horizon():
    """For γ < 1 the scalar RDE escapes after τ = (π/2 - atan(a/ω))/ω,
    ω = sqrt((γ⁻² - 1) q - a²): γ* solves τ(γ*) = T."""
    def escape(g):
        w = math.sqrt((g**-2 - 1) * q - a * a)
        return (math.pi / 2 - math.atan(a / w)) / w

    exact = so.brentq(lambda g: escape(g) - T, 0.3, 0.89)
    lo, hi, sol = rde_optimal_gamma(scalar(a), scalar(1.0), scalar(1.0), [[q]], [[1.0]], 0.0, T, rtol=1e-4)
    assert lo <= exact * (1 + 1e-3) and exact <= hi * (1 + 1e-3)
    assert sol.exists
    below = hinf_rde(scalar(a), scalar(1.0), scalar(1.0), [[q]], [[1.0]], 0.98 * exact, 0.0, T)
    assert not below.exists and below.escape_time is not None and 0.0 < below.escape_time < T


def test_long_horizon_tends_to_the_algebraic_solution():
    A = np.array([[0.0, 1.0], [-2.0, 0.3]])
    B1 = np.array([[0.0], [1.0]])
    B2 = np.array([[0.0], [1.0]])
    C1 = np.array([[1.0, 0.0], [0.0, 0.0]])
    D12 = np.array([[0.0], [1.0]])
    gamma = 5.0
    are = hinf_care(A, B1, B2, C1, D12, np.zeros((2, 1)), gamma)
    r = hinf_rde(lambda t: A, lambda t: B1, lambda t: B2, C1.T @ C1, [[1.0]], gamma, 0.0, 60.0)
    assert r.exists
    assert np.allclose(r.X[0], are.X, rtol=1e-6, atol=1e-8)


def test_bad_horizon_is_named():
    with pytest.raises(InputError, match="t0 < tf"):
        hinf_rde(scalar(a), scalar(1.0), scalar(1.0), [[q]], [[1.0]], 2.0, 5.0, 1.0)
