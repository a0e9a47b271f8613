"""Physical dispersions of the reference vehicle: the factor-and-offset form
against the coefficients recomputed from the dispersed physical quantities,
the kernel's offsets against a table holding the dispersed coefficients, and
physical campaigns (re-flown bit for bit, malformed sets named)."""

from __future__ import annotations

import numpy as np
import pytest

from lvhinf.errors import InputError
from lvhinf.vehicle.physical import offset_basis, physical_coefficients
from lvhinf.vehicle.reference import VehicleData, reference_flight
from lvhinf.vehicle.table import PITCH, CoefficientTable

PARAMS = {"CNalpha": np.array([1.0, 1.2, 0.85]), "xcp_shift_m": np.array([0.0, 0.3, -0.2]),
          "xcg_shift_m": np.array([0.0, -0.1, 0.12]), "thrust": np.array([1.0, 1.04, 0.97]),
          "mass": np.array([1.0, 0.98, 1.03]), "gimballed_fraction": np.array([1.0, 1.02, 0.99]),
          "Cmq": np.array([1.0, 0.6, 1.4])}


def _recomputed(flight, k):
    """Eq. 6's coefficients from the physics with flight k's quantities
    (the reference model's formulas, written out again here)."""
    data = VehicleData()
    p = {name: v[k] for name, v in PARAMS.items()}
    mass = flight.mass * p["mass"]
    inertia = flight.inertia * p["mass"]
    V = flight.velocity
    n_alpha_over_v = 0.5 * flight.density * V * data.area_m2 * flight.cna * p["CNalpha"]
    x_cg = flight.x_cg + p["xcg_shift_m"]
    x_cp = flight.x_cp + p["xcp_shift_m"]
    tc = flight.control_thrust * p["thrust"] * p["gimballed_fraction"]
    return {
        "Zv": -n_alpha_over_v / mass,
        "Zq": V,
        "Ztheta": flight.coefficients["Ztheta"],
        "Zdelta": -tc / mass,
        "Mv": n_alpha_over_v * (x_cg - x_cp) / inertia,
        "Mq": 0.25 * flight.density * V * data.area_m2 * data.diameter_m**2 * flight.cmq * p["Cmq"] / inertia,
        "Mdelta": -tc * (data.x_gimbal_m - x_cg) / inertia,
    }


def test_factors_and_offsets_are_the_recomputed_physics():
    flight = reference_flight()
    factors, offsets = physical_coefficients(PARAMS, 3)
    basis = offset_basis(flight)
    for k in range(3):
        want = _recomputed(flight, k)
        for j, name in enumerate(PITCH):
            got = factors[k, j] * flight.coefficients[name] + offsets[k, j] * basis.columns[name]
            scale = np.max(np.abs(want[name])) + 1e-300
            assert np.max(np.abs(got - want[name])) <= 1e-12 * scale, (k, name)
    assert np.array_equal(factors[0], np.ones(7)) and np.array_equal(offsets[0], np.zeros(7))


def test_a_physical_factor_must_be_positive():
    with pytest.raises(InputError, match=r"mass must be a positive factor \(1e-6 to 1e6\); flight 1"):
        physical_coefficients({"mass": np.array([1.0, -0.1])}, 2)
    with pytest.raises(InputError, match="unknown parameter"):
        physical_coefficients({"CNa": np.ones(1)}, 1)


def test_the_kernel_flies_offsets_as_a_table_of_the_dispersed_coefficients():
    """With linear interpolation (linear in the data) a flight with factors and
    offsets is the flight of a table holding its coefficients."""
    from lvhinf.control.paper import paper_ltv_controller
    from lvhinf.sim import SimulationConfig, simulate

    flight = reference_flight()
    names = tuple(PITCH)
    table = CoefficientTable(flight.t, {n: flight.coefficients[n] for n in names}, dict(PITCH), "linear")
    basis = offset_basis(flight, interpolation="linear")
    factors, offsets = physical_coefficients(PARAMS, 3)
    ctrl = paper_ltv_controller(table)
    cfg = SimulationConfig(t_end_s=40.0)
    batch = simulate(table, ctrl, dispersion=factors, offsets=offsets, offset_basis=basis, config=cfg)
    for k in (1, 2):
        own = CoefficientTable(flight.t, {n: factors[k, j] * flight.coefficients[n]
                                          + offsets[k, j] * basis.columns[n] for j, n in enumerate(names)},
                               dict(PITCH), "linear")
        alone = simulate(own, ctrl, config=cfg)
        for field in ("peak_rate_error_deg_s", "peak_delta_deg", "peak_delta_rate_deg_s", "rms_rate_error_deg_s"):
            assert getattr(batch.summary, field)[k] == pytest.approx(getattr(alone.summary, field)[0], rel=1e-9)
        assert batch.summary.peak_delta_deg[k] != pytest.approx(batch.summary.peak_delta_deg[0], rel=1e-3)
    with pytest.raises(InputError, match="go together"):
        simulate(table, ctrl, offsets=offsets, config=cfg)


def test_a_physical_campaign_reflies_bit_for_bit(tmp_path):
    from lvhinf.studies.campaign import METRICS, CampaignSpec, read_chunks, refly, run_campaign
    from lvhinf.studies.dispersions import PHYSICAL_DISPERSIONS

    spec = CampaignSpec(controller="ltv", n=12, seed=5, chunk=12, t_end_s=20.0, dispersions=PHYSICAL_DISPERSIONS)
    run_campaign(spec, tmp_path / "c")
    cols, _ = read_chunks(tmp_path / "c")
    assert np.ptp(cols["param_xcp_shift_m"]) > 0.05
    for k in (3, 11):
        _, params, result = refly(tmp_path / "c", k)
        f = result.summary.flight()
        assert all((f[m] is None and np.isnan(cols[m][k])) or f[m] == float(cols[m][k]) for m in METRICS)
        assert params["CNalpha"] == cols["param_CNalpha"][k]


@pytest.mark.parametrize(("entry", "message"), [
    ({"name": "mass", "distribution": "normal", "sigma": 0.5}, "must stay positive"),
    ({"name": "thrust", "distribution": "normal", "sigma": 0.4, "truncate_sigma": 3.0}, "reaches -0.2"),
    ({"name": "CNalpha", "distribution": "uniform", "low": -0.1, "high": 1.2}, "must stay positive"),
])
def test_a_physical_factor_that_can_reach_zero_is_refused_when_read(entry, message):
    from lvhinf.studies.dispersions import dispersion_set

    with pytest.raises(InputError, match=message):
        dispersion_set([entry], source="d.toml")


def test_built_in_sets_by_name(tmp_path):
    from lvhinf.studies.dispersions import DEFAULT_DISPERSIONS, PHYSICAL_DISPERSIONS, dispersions_from

    assert dispersions_from("physical") is PHYSICAL_DISPERSIONS and dispersions_from(None) is DEFAULT_DISPERSIONS
    with pytest.raises(InputError, match="cannot read"):
        dispersions_from(str(tmp_path / "nothing.toml"))
