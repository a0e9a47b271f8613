"""One flight study, as ``lvhinf simulate`` (and a notebook) runs it: the
scenario's disturbance on the linear model, the nonlinear flight beside the
linear one, and the 6-DOF flight with its three channel laws. The CLI only
parses, calls these and writes what they return.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lvhinf.errors import InputError

__all__ = ["SCENARIOS", "linear_disturbance", "linear_wind", "flight_difference", "NonlinearComparison",
           "nonlinear_comparison", "six_dof_laws", "six_dof_flight"]

#: The disturbance scenarios a flight study flies.
SCENARIOS = ("paper", "wind", "turbulence", "none")
#: The Dryden turbulence of the "turbulence" scenario (m/s) and its grid (s).
TURBULENCE_SIGMA_M_S = 2.0
TURBULENCE_STEP_S = 0.01


def _scenario(name: str) -> str:
    if name not in SCENARIOS:
        raise InputError(f"disturbance {name!r:.40}; expected one of {', '.join(SCENARIOS)}")
    return name


def linear_disturbance(table, scenario: str, *, seed: int = 0):
    """Eq. 11's w(t) of a scenario on ``table``: the paper's w1/w2, the
    jet-stream wind with its 1-cos gust along the reference trajectory (with
    Dryden turbulence, seeded, for "turbulence"), or None."""
    from lvhinf.vehicle.disturbances import PaperDisturbance, WindDisturbance
    from lvhinf.vehicle.reference import nominal_normal_wind

    scenario = _scenario(scenario)
    if scenario == "paper":
        return PaperDisturbance()
    if scenario == "none":
        return None
    sigma = TURBULENCE_SIGMA_M_S if scenario == "turbulence" else 0.0
    return WindDisturbance(table, nominal_normal_wind(turbulence_sigma_m_s=sigma, seed=seed, t_end_s=table.span[1]))


def linear_wind(vehicle, wind):
    """The linear model's w(t) of a PlaneWind along the nominal trajectory:
    the component of the wind normal to the body axis, vw⊥ = W sin(θ - ψ)
    (+ the normal turbulence), w1 = -Zv vw⊥, w2 = Mv vw⊥."""
    from lvhinf.vehicle.disturbances import WindDisturbance, normal_wind

    f = vehicle.flight
    psi = np.radians(wind.direction_deg)
    program = vehicle.program

    def normal(t):
        t = np.asarray(t, float)
        h = np.interp(t, f.t, f.altitude)
        speed = np.zeros(t.shape) if wind.profile is None else wind.scale * wind.profile(h - wind.altitude_shift_m)
        speed = speed + (0.0 if wind.gust is None else wind.gust(t))
        vw = normal_wind(speed, program.attitude(t), psi)
        return vw if wind.normal_turbulence is None else vw + wind.normal_turbulence(t)

    return WindDisturbance(vehicle.table, normal)


def flight_difference(result, linear) -> dict:
    """max |nonlinear - linear| / max |linear| of the pitch-rate error, the
    pitch error and the deflection histories."""
    out = {}
    for name in ("e", "int_e", "delta"):
        a, b = result.histories[name][:, 0], linear.histories[name][:, 0]
        out[name] = float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))
    return out


@dataclass(frozen=True)
class NonlinearComparison:
    """The flight on the nonlinear pitch plane and the same law, disturbance
    and wind on Eq. 11 beside it; ``difference`` is None where either diverged."""

    result: object
    linear: object
    wind: object  # the PlaneWind flown (None: none)
    difference: dict | None


def nonlinear_comparison(vehicle, controller, scenario: str, *, direction_deg: float = 0.0, seed: int = 0,
                         ideal_gyro: bool = False) -> NonlinearComparison:
    """Fly ``controller`` on the nonlinear vehicle and on its linear model
    under one scenario (the wind blowing towards ``direction_deg``)."""
    from lvhinf.sim import SimulationConfig, simulate
    from lvhinf.vehicle.disturbances import PaperDisturbance, dryden_turbulence, sampled
    from lvhinf.vehicle.nonlinear import PlaneWind

    scenario = _scenario(scenario)
    if scenario not in ("wind", "turbulence") and direction_deg != 0.0:
        raise InputError("--wind-direction-deg needs a wind: --disturbance wind or turbulence")
    paper = PaperDisturbance() if scenario == "paper" else None
    wind = None
    on_linear = paper
    if scenario in ("wind", "turbulence"):
        turbulence = None
        if scenario == "turbulence":
            grid = np.arange(0.0, 150.0 + 1e-9, TURBULENCE_STEP_S)
            speed = np.interp(grid, vehicle.flight.t, vehicle.flight.velocity)
            turbulence = sampled(grid, dryden_turbulence(grid, speed, sigma_m_s=TURBULENCE_SIGMA_M_S,
                                                         rng=np.random.default_rng(seed)))
        wind = PlaneWind(direction_deg=direction_deg, normal_turbulence=turbulence)
        on_linear = linear_wind(vehicle, wind)
    config = SimulationConfig(gyro=not ideal_gyro)
    result = simulate(vehicle, controller, disturbance=paper, wind=wind, config=config)
    linear = simulate(vehicle.table, controller, disturbance=on_linear, config=config)
    diverged = any(r.summary.flight()["diverged_at_s"] is not None for r in (result, linear))
    return NonlinearComparison(result, linear, wind, None if diverged else flight_difference(result, linear))


def six_dof_laws(pitch, table, *, yaw=None):
    """The three channel laws of a 6-DOF flight: ``pitch`` on pitch, on yaw
    ``yaw`` (default: ``pitch`` itself, the vehicle being axisymmetric) and
    the scheduled roll H∞ design on roll (designed on ``table``)."""
    from lvhinf.control.channels import scheduled_roll_design

    return pitch, pitch if yaw is None else yaw, scheduled_roll_design(table).controller


def six_dof_flight(vehicle, laws, scenario: str, *, azimuth_deg: float = 90.0, roll_misalignment_deg: float = 0.1,
                   ideal_gyro: bool = False):
    """The 6-DOF flight of ``laws`` (pitch, yaw, roll) under a scenario: the
    crosswind towards ``azimuth_deg`` ("wind"; "paper" adds the paper's w on
    the pitch rows), or calm ("none")."""
    import math

    from lvhinf.sim.six_dof import CrossWind, simulate_6dof
    from lvhinf.vehicle.disturbances import PaperDisturbance

    scenario = _scenario(scenario)
    if scenario == "none" and azimuth_deg != 90.0:
        raise InputError("--wind-azimuth-deg needs a wind: drop --disturbance none")
    if scenario == "turbulence":
        raise InputError("--plant 6dof takes --disturbance wind (the crosswind, the default), paper (the paper's w "
                         "on the pitch rows and the crosswind) or none; turbulence is flown on the linear and "
                         "nonlinear plants")
    wind = None if scenario == "none" else CrossWind(azimuth_deg=azimuth_deg)
    result = simulate_6dof(vehicle, *laws, wind=wind, disturbance=PaperDisturbance() if scenario == "paper" else None,
                           ideal_gyro=ideal_gyro, misalignment_rad=(0.0, 0.0, math.radians(roll_misalignment_deg)))
    return result, wind
