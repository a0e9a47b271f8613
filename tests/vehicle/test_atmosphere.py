"""The sampled atmosphere agrees with the ambiance package it is built from."""

from __future__ import annotations

import numpy as np
from ambiance import Atmosphere

from lvhinf.vehicle.atmosphere import CEILING_M, atmosphere


def test_interpolated_atmosphere_matches_the_package():
    h = np.random.default_rng(3).uniform(0.0, CEILING_M, 2000)
    ours, ref = atmosphere(h), Atmosphere(h)
    assert np.max(np.abs(ours.density / ref.density - 1)) < 1e-5  # worst at the 32 km layer boundary
    assert np.max(np.abs(ours.pressure / ref.pressure - 1)) < 1e-5  # worst at the 32 km layer boundary
    assert np.max(np.abs(ours.speed_of_sound / ref.speed_of_sound - 1)) < 1e-5  # worst at the 32 km layer boundary
    assert np.allclose(ours.gravity, ref.grav_accel, rtol=1e-9)


def test_above_the_ceiling_density_keeps_falling():
    a = atmosphere(np.array([CEILING_M, CEILING_M + 6500.0, 150e3]))
    assert abs(a.density[1] / a.density[0] - np.exp(-1.0)) < 1e-12
    assert a.density[2] < a.density[1] < a.density[0]
