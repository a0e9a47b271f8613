"""The reference vehicle: Tables 1-2 to 0.1 %, physics of the histories, plant assembly."""

from __future__ import annotations

import numpy as np
import pytest

from lvhinf.vehicle import PAPER_DESIGN_POINTS, paper_coefficients, tracking_error_plant
from lvhinf.vehicle.plant import TimeVaryingPlant, plant_at
from lvhinf.vehicle.reference import calibration_summary, reference_flight, reference_vehicle


@pytest.fixture(scope="module")
def table():
    return reference_vehicle()


@pytest.mark.parametrize("time_s", [60.0, 100.0])
def test_paper_tables_reproduced_to_a_tenth_of_a_percent(table, time_s):
    got = table.at(time_s)
    for name, value in PAPER_DESIGN_POINTS[time_s].items():
        assert got[name] == pytest.approx(value, rel=1e-3), name


def test_histories_follow_the_physics():
    f = reference_flight()
    c = f.coefficients
    # Zq is the speed; Zv and Mq vanish at lift-off (no dynamic pressure).
    assert np.array_equal(c["Zq"], f.velocity)
    assert c["Zv"][0] == 0.0 and c["Mq"][0] == 0.0
    # Dynamic pressure peaks once, in the transonic/low-supersonic region.
    k = int(np.argmax(f.qbar))
    assert 0.8 < f.mach[k] < 2.5 and 20e3 < f.qbar[k] < 80e3
    # Mass decreases while a stage burns; staging drops it once.
    drops = np.diff(f.mass)
    assert np.all(drops <= 0) and np.sum(drops < -1000) == 1
    # The speed rises; the altitude rises.
    assert np.all(np.diff(f.velocity) > 0) and np.all(np.diff(f.altitude) > 0)
    # Zdelta = -T_c/m and Mdelta = -T_c l_c / I from the same thrust.
    assert np.allclose(c["Zdelta"], -f.control_thrust / f.mass)


def test_calibration_values_are_physical():
    cal = calibration_summary()
    assert 0.0 < min(cal["kappa"]) and max(cal["kappa"]) < 1.0  # a fraction of the thrust gimbals
    assert all(5.0 < k2 < 100.0 for k2 in cal["gyration_m2"])  # radius of gyration 2-10 m
    assert all(0.5 < f < 3.0 for f in cal["cna_factor"])


def test_gravity_from_the_trajectory_is_available():
    physical = reference_vehicle(gravity="trajectory")
    z = physical.values("Ztheta", np.array([0.0, 60.0, 100.0]))
    assert z[0] == pytest.approx(-9.80665, rel=1e-6)  # vertical at lift-off
    assert z[1] < z[2] < 0  # pitching over: less gravity across the axis


def test_plant_at_matches_eq_11(table):
    p = plant_at(table, 60.0)
    ref = tracking_error_plant(paper_coefficients(60.0))
    assert np.allclose(p.A, ref.A, rtol=1e-9) and np.allclose(p.B, ref.B, rtol=1e-9)


def test_time_varying_plant_is_eq_11_along_the_flight(table):
    tv = TimeVaryingPlant(table)
    t = np.array([30.0, 60.0, 100.0])
    A, B, r = tv.A(t), tv.B(t), tv.r(t)
    for k, tk in enumerate(t):
        frozen = plant_at(table, tk)
        assert np.allclose(A[k], frozen.A) and np.allclose(B[k], frozen.B)
    c = table.at(60.0)
    prog = tv.program
    assert r[1, 1] == pytest.approx(prog.rate_derivative(60.0) - c["Mq"] * prog.rate(60.0))
    assert r[1, 2] == pytest.approx(c["Zq"] * prog.rate(60.0) + c["Ztheta"] * prog.angle_change(60.0))


def test_nominal_normal_wind_along_the_flight():
    from lvhinf.vehicle.disturbances import Gust, WindProfile
    from lvhinf.vehicle.reference import nominal_normal_wind

    f = reference_flight()
    calm = nominal_normal_wind(gust=Gust(amplitude_m_s=0.0))
    k = int(np.searchsorted(f.t, 60.0))
    expected = WindProfile()(f.altitude[k]) * np.sin(f.theta[k])  # horizontal wind, body at θ
    assert calm(np.array([60.0]))[0] == pytest.approx(expected, rel=1e-9)
    a = nominal_normal_wind(turbulence_sigma_m_s=2.0, seed=5)(np.array([30.0, 70.0]))
    b = nominal_normal_wind(turbulence_sigma_m_s=2.0, seed=5)(np.array([30.0, 70.0]))
    assert np.array_equal(a, b) and not np.allclose(a, nominal_normal_wind()(np.array([30.0, 70.0])))



@pytest.mark.slow
def test_the_calibration_start_is_where_a_cold_start_converges(monkeypatch):
    """The fit starts at its stored solution (a second instead of ten per
    process); from the old generic start it converges to the same vehicle."""
    import lvhinf.vehicle.reference as reference

    from_stored = reference.calibrate()
    assert (from_stored.thrust0_n / 1e6, from_stored.thrust_slope) == pytest.approx(reference._CALIBRATION_START,
                                                                                  rel=1e-15)
    monkeypatch.setattr(reference, "_CALIBRATION_START", (1.6, 0.3))
    cold = reference.calibrate()
    for name in ("thrust0_n", "thrust_slope", "kappa", "gyration_m2", "cna_factor", "xcp_offset_m", "cmq_factor"):
        assert np.asarray(getattr(cold, name)) == pytest.approx(np.asarray(getattr(from_stored, name)), rel=1e-9), name
