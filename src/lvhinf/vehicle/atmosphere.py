"""Standard atmosphere: ICAO 1993 (= US-1976 below 81 km) from the ``ambiance``
package, with an exponential extension above its 81.02 km ceiling.

The trajectory integrator calls the atmosphere thousands of times, so the
package is sampled once on a 10 m grid and interpolated (linearly in the
logarithm of density and pressure; relative error below 1e-5 of the package's
values, checked in the tests). Above the ceiling density and pressure fall with
a fixed scale height and the speed of sound is held; the dynamic pressure there
is below 10 Pa, so the extension only keeps the coefficient histories defined.
Gravity: inverse square with the package's Earth radius.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ambiance import Atmosphere

__all__ = ["AtmosphereState", "atmosphere", "atmosphere_table", "CEILING_M", "SCALE_HEIGHT_M", "EARTH_RADIUS_M", "G0"]

CEILING_M = 81_000.0
SCALE_HEIGHT_M = 6_500.0
EARTH_RADIUS_M = 6_356_766.0
G0 = 9.80665
_GRID = np.linspace(0.0, CEILING_M, 8101)
_SAMPLE = Atmosphere(_GRID)
_LOG_RHO = np.log(_SAMPLE.density)
_LOG_P = np.log(_SAMPLE.pressure)
_SOUND = np.asarray(_SAMPLE.speed_of_sound, dtype=float)


@dataclass(frozen=True)
class AtmosphereState:
    density: np.ndarray  # kg/m³
    pressure: np.ndarray  # Pa
    speed_of_sound: np.ndarray  # m/s
    gravity: np.ndarray  # m/s²


def atmosphere(altitude_m) -> AtmosphereState:
    """Atmosphere at geometric altitudes (m; below 0 is clamped to 0)."""
    h = np.maximum(np.asarray(altitude_m, dtype=float), 0.0)
    below = np.minimum(h, CEILING_M)
    above = np.maximum(h - CEILING_M, 0.0) / SCALE_HEIGHT_M
    return AtmosphereState(
        density=np.exp(np.interp(below, _GRID, _LOG_RHO) - above),
        pressure=np.exp(np.interp(below, _GRID, _LOG_P) - above),
        speed_of_sound=np.interp(below, _GRID, _SOUND),
        gravity=G0 * (EARTH_RADIUS_M / (EARTH_RADIUS_M + h)) ** 2,
    )


def atmosphere_table() -> tuple[float, np.ndarray]:
    """(step in m, rows (3, n)) of what :func:`atmosphere` interpolates: log
    density, log pressure and speed of sound on the uniform grid from 0 m to
    the ceiling, for compiled code that evaluates the same atmosphere
    (linear in between, the fixed scale height above)."""
    return float(_GRID[1] - _GRID[0]), np.ascontiguousarray(np.stack([_LOG_RHO, _LOG_P, _SOUND]))
