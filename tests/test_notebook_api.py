"""The notebook workflow of DESIGN.md's public contract, through the top-level
names only: ``import lvhinf`` stays light, a design at a flight time of a table
reproduces the paper, a design flies and is analysed as returned, a controller
survives the round trip through python-control, and every result a notebook
user meets prints as one short line."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import lvhinf
from lvhinf import InputError
from reference_data import GREENSITE

control = pytest.importorskip("control")

WORKFLOW = ("reference_vehicle", "design_pitch_autopilot", "simulate", "margins_at", "margins_along_flight",
            "Controller", "read_table")
SHORT = lvhinf.SimulationConfig(t_end_s=60.0)


@pytest.fixture(scope="module")
def vehicle():
    return lvhinf.reference_vehicle()


@pytest.fixture(scope="module")
def design(vehicle):
    return lvhinf.design_pitch_autopilot(vehicle, time_s=60.0, gamma=20.0)


@pytest.fixture(scope="module")
def optimal(vehicle):
    return lvhinf.design_pitch_autopilot(vehicle, time_s=60.0)


# --- the top-level names ---------------------------------------------------


def test_import_lvhinf_is_light_and_names_the_workflow():
    """In a fresh interpreter: `import lvhinf` loads neither numba nor
    matplotlib nor the atmosphere, nor even NumPy and SciPy (the command line
    answers Ctrl-C before any heavy import), yet lists every workflow name;
    the first access of a name imports what it needs."""
    code = (
        "import sys, json, lvhinf\n"
        "heavy = ['numba', 'matplotlib', 'ambiance', 'lvhinf.vehicle.atmosphere', 'lvhinf.vehicle', 'control',\n"
        "         'scipy', 'numpy']\n"
        "before = [m for m in heavy if m in sys.modules]\n"
        "f = lvhinf.simulate\n"
        "print(json.dumps({'before': before, 'all': lvhinf.__all__, 'dir': dir(lvhinf),\n"
        "                  'after': 'numba' in sys.modules}))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    got = json.loads(out.stdout)
    assert got["before"] == []
    for name in WORKFLOW:
        assert name in got["all"] and name in got["dir"], name
    assert set(got["all"]) <= set(got["dir"])
    assert got["after"]  # simulate needs the compiled kernel


def test_top_level_names_are_the_library_objects():
    from lvhinf.analysis import margins
    from lvhinf.control import controllers, design
    from lvhinf.sim import closed_loop
    from lvhinf.vehicle import io

    assert lvhinf.design_pitch_autopilot is design.design_pitch_autopilot
    assert lvhinf.simulate is closed_loop.simulate
    assert lvhinf.margins_at is margins.margins_at
    assert lvhinf.margins_along_flight is margins.margins_along_flight
    assert lvhinf.Controller is controllers.Controller
    assert lvhinf.read_table is io.read_table
    for name in lvhinf.__all__:
        assert getattr(lvhinf, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        lvhinf.not_a_name  # noqa: B018


# --- design at a time of a table ---------------------------------------------


def test_design_at_a_table_time_reproduces_the_paper(vehicle, design):
    # Paper Eq. 15 (γ = 20 at t = 60 s), the printed digits.
    assert design.K.round(4).tolist() == [[1.4141, 1.5804, 0.0024]]
    assert design.gamma == 20.0 and design.time_s == 60.0
    assert design.certificate.holds and design.certificate.achieved <= 20.0
    # The table frozen at 60 s and the frozen coefficients give the same design.
    frozen = lvhinf.design_pitch_autopilot(vehicle.at(60.0), time_s=60.0, gamma=20.0)
    np.testing.assert_array_equal(frozen.K, design.K)
    # The controller is the gain, with the paper's sign.
    np.testing.assert_array_equal(design.controller.K, design.K)


def test_optimal_design_brackets_gamma_star_below_the_paper_level(optimal):
    r = optimal.result
    assert r.gamma_lower <= r.gamma_opt <= optimal.gamma < 20.0
    assert optimal.gamma == pytest.approx(1.01 * r.gamma_opt, rel=1e-12)  # designed 1 % above γ*
    assert optimal.certificate.holds


def test_design_input_errors_are_clear(vehicle):
    with pytest.raises(InputError, match="needs time_s"):
        lvhinf.design_pitch_autopilot(vehicle, gamma=20.0)
    with pytest.raises(InputError, match="needs time_s"):
        lvhinf.design_pitch_autopilot(vehicle.at(60.0))
    with pytest.raises(InputError, match="finite flight time"):
        lvhinf.design_pitch_autopilot(vehicle, time_s=math.nan)
    with pytest.raises(InputError, match="flight time in seconds"):
        lvhinf.design_pitch_autopilot(vehicle, time_s="sixty")
    with pytest.raises(InputError, match=r"time_s = 200 s is outside the vehicle table's span"):
        lvhinf.design_pitch_autopilot(vehicle, time_s=200.0)
    with pytest.raises(InputError, match="expected a CoefficientTable"):
        lvhinf.design_pitch_autopilot([1.0, 2.0], time_s=60.0)


def test_a_drift_form_table_is_refused_by_name():
    greensite = lvhinf.read_greensite(GREENSITE)
    for time_s in (60.0, None):
        with pytest.raises(InputError, match="drift-form table"):
            lvhinf.design_pitch_autopilot(greensite, time_s=time_s)


# --- flying and analysing a design as returned --------------------------------


def summaries_equal(a, b) -> bool:
    return all(np.array_equal(getattr(a, f.name), getattr(b, f.name), equal_nan=True)
               for f in dataclasses.fields(a))


def test_a_design_flies_as_returned(vehicle, design):
    flown = lvhinf.simulate(vehicle, design, config=SHORT)
    assert summaries_equal(flown.summary, lvhinf.simulate(vehicle, design.controller, config=SHORT).summary)
    assert summaries_equal(flown.summary, lvhinf.simulate(vehicle, design.K, config=SHORT).summary)
    # The python-control form of the controller flies the same flight.
    as_ss = lvhinf.simulate(vehicle, design.controller.to_statespace(60.0), config=SHORT)
    assert summaries_equal(flown.summary, as_ss.summary)
    f = flown.summary.flight(0)
    assert f["loss_of_control_s"] is None and f["diverged_at_s"] is None
    assert 0.0 < f["peak_delta_deg"] < 20.0 and 0.0 < f["rms_rate_error_deg_s"] < 1.0
    assert float(flown.t[-1]) == 60.0


def margin_figures(m) -> tuple:
    return (m.stable, m.rigid_pm_deg, m.rigid_gm_db, m.aero_gm_db, m.delay_margin_s,
            None if m.disk is None else m.disk.alpha)


def test_margins_of_a_design_controller_and_statespace_agree(vehicle, design):
    ours = lvhinf.margins_at(vehicle, design, time_s=60.0)
    assert ours.stable and ours.rigid_pm_deg > 30.0 and ours.delay_margin_s > 0.0
    for other in (design.controller, design.K, design.controller.to_statespace(60.0)):
        assert margin_figures(lvhinf.margins_at(vehicle, other, time_s=60.0)) == pytest.approx(margin_figures(ours),
                                                                                                rel=1e-12)
    # Servo and gyro are in the loop by default (3 plant + 1 servo + 2 gyro states).
    assert ours.loop.A.shape == (6, 6)
    bare = lvhinf.margins_at(vehicle, design, time_s=60.0, servo=None, gyro=None)
    assert bare.loop.A.shape == (3, 3) and bare.delay_margin_s > ours.delay_margin_s
    with pytest.raises(InputError, match="need the flight time"):
        lvhinf.margins_at(vehicle, design)


def test_margins_of_a_dynamic_statespace_equal_those_of_the_controller(vehicle, design):
    """A 1-state controller (the gain behind a 50 rad/s low-pass), once as a
    Controller and once as its python-control StateSpace."""
    from lvhinf.control.controllers import state_space

    K = design.K
    lag = state_space([[-50.0]], 50.0 * K, [[-1.0]], np.zeros((1, 3)), measurements=("int_e_m", "e_m", "vz"))
    ss = lag.to_statespace(60.0)
    np.testing.assert_allclose(control.dcgain(ss).reshape(1, 3), -K, rtol=1e-12)
    a = lvhinf.margins_at(vehicle, lag, time_s=60.0)
    b = lvhinf.margins_at(vehicle, ss, time_s=60.0)
    assert a.loop.A.shape == (7, 7)
    assert margin_figures(b) == pytest.approx(margin_figures(a), rel=1e-12)
    # The lag costs phase: less margin than the static gain.
    assert a.rigid_pm_deg < lvhinf.margins_at(vehicle, design, time_s=60.0).rigid_pm_deg


def test_margins_along_flight_of_a_design(vehicle, design):
    along = lvhinf.margins_along_flight(vehicle, design, [30.0, 60.0, 90.0])
    assert along.stable.tolist() == [True, True, False]
    assert along.violations["stable"] == [(90.0, 90.0)]
    assert along.series("rigid_pm_deg")[1] == pytest.approx(lvhinf.margins_at(vehicle, design, time_s=60.0)
                                                            .rigid_pm_deg, rel=1e-12)


# --- python-control --------------------------------------------------------------


def test_statespace_of_a_static_gain_is_minus_K(design):
    ss = design.controller.to_statespace(60.0)
    assert isinstance(ss, control.StateSpace)
    assert ss.nstates == 0 and ss.ninputs == 3 and ss.noutputs == 1
    assert ss.input_labels == ["int_e_m", "e_m", "vz"] and ss.output_labels == ["delta_c"]
    np.testing.assert_array_equal(ss.D, -design.K)
    np.testing.assert_array_equal(np.asarray(control.dcgain(ss)).reshape(1, 3), -design.K)


def test_statespace_of_a_schedule_is_the_gain_at_that_time():
    from lvhinf.control.controllers import scheduled_gain

    K0, K1 = np.array([1.0, 2.0, 0.01]), np.array([3.0, 1.0, 0.03])
    schedule = scheduled_gain([0.0, 10.0], [K0, K1])
    np.testing.assert_allclose(schedule.to_statespace(2.5).D, -(0.75 * K0 + 0.25 * K1)[None], rtol=1e-15)
    np.testing.assert_array_equal(schedule.to_statespace(10.0).D, -K1[None])


def test_statespace_of_a_dynamic_controller_keeps_its_matrices():
    from lvhinf.control.controllers import state_space

    Ak, Bk, Ck, Dk = [[-2.0, 1.0], [0.0, -3.0]], [[1.0, 0.0], [0.0, 1.0]], [[1.0, -1.0]], [[0.5, 0.0]]
    c = state_space(Ak, Bk, Ck, Dk, measurements=("e_m", "vz"))
    ss = c.to_statespace(0.0)
    for got, want in zip((ss.A, ss.B, ss.C, ss.D), (Ak, Bk, Ck, Dk), strict=True):
        np.testing.assert_array_equal(got, want)
    # DC gain D - C A⁻¹ B.
    want = np.array(Dk) - np.array(Ck) @ np.linalg.solve(Ak, Bk)
    np.testing.assert_allclose(np.asarray(control.dcgain(ss)).reshape(1, 2), want, rtol=1e-12)
    assert lvhinf.Controller is type(c)


# --- one-line results ----------------------------------------------------------


def one_line(obj, limit: int = 300) -> str:
    text = repr(obj)
    assert "\n" not in text, f"{type(obj).__name__} repr spans lines:\n{text[:500]}"
    assert len(text) <= limit, f"{type(obj).__name__} repr has {len(text)} characters:\n{text[:500]}"
    assert text.startswith(type(obj).__name__ + "("), text
    return text


def test_results_print_as_one_short_line(vehicle, design, optimal):
    from lvhinf.control.output_feedback_design import pitch_output_feedback
    from lvhinf.control.rde_design import rde_design
    from lvhinf.control.schedule import scheduled_design

    schedule = scheduled_design(vehicle, [50.0, 60.0, 70.0])
    rde = rde_design(vehicle, gamma=20.0, t_span=(50.0, 70.0))
    of_given = pitch_output_feedback(vehicle, time_s=60.0, gamma=20.0)
    flight = lvhinf.simulate(vehicle, design, config=SHORT)
    along = lvhinf.margins_along_flight(vehicle, design, [30.0, 60.0, 90.0])
    at = lvhinf.margins_at(vehicle, design, time_s=60.0)
    greensite = lvhinf.read_greensite(GREENSITE)
    results = [
        design, optimal, design.result, optimal.result, design.result.riccati, design.result.closed_loop_norm,
        design.certificate, design.controller, schedule, schedule.curve, schedule.certificate, rde, rde.solution,
        of_given, of_given.result, flight, flight.summary, along, along.margins[0], along.margins[2], at,
        vehicle, greensite,
    ]
    for r in results:
        one_line(r)
    assert {type(r).__name__ for r in results} >= {
        "PitchDesign", "ScheduleCheck", "RdeDesign", "PitchOutputFeedback", "StateFeedbackResult",
        "OutputFeedbackResult", "NormResult", "FlightMargins", "MarginsAt", "CoefficientTable", "DriftTable",
        "SimulationResult", "FlightSummary", "Controller", "Certificate", "LoopMargins", "GammaCurve",
        "RdeSolution", "RiccatiSolution"}
    # They name what matters: γ, the bracket, the gain briefly, the verdicts.
    assert "γ = 20" in one_line(design) and "1.41407" in one_line(design)
    assert "γ* in [" in one_line(optimal)
    assert "γ = 20 (given)" in one_line(design.result)
    assert "K (1x3) [1.41407, 1.58043, 0.0023735]" in repr(design.result)
    assert "γ* in [" in one_line(optimal.result) and "above γ*" in repr(optimal.result)
    assert "γ = 20 (given)" in one_line(of_given.result) and "3 states" in repr(of_given.result)
    assert "(given)" in one_line(of_given)
    assert "value=0.85694676" in one_line(design.result.closed_loop_norm)
    assert "unstable at 90 s" in one_line(along) and "requirements failed: stable" in repr(along)
    assert along.summary() in repr(along)
    assert "0-150 s, 301 rows" in one_line(vehicle) and "Mdelta" in repr(vehicle)
    assert "drift table" in one_line(greensite) and "A6" in repr(greensite) and "GreensiteLPV" in repr(greensite)
    assert "UNSTABLE" in one_line(along.margins[2])
    # A batch summary is one line too.
    batch = lvhinf.simulate(vehicle, np.vstack([design.K, optimal.K]), config=lvhinf.SimulationConfig(t_end_s=5.0))
    assert "2 flights" in one_line(batch.summary)


@pytest.mark.parametrize("bad", ["abc", None, {"K": 1}, [[1.0, 2.0]]])
def test_a_controller_that_is_not_one_is_named(bad):
    import lvhinf

    vehicle = lvhinf.reference_vehicle()
    with pytest.raises(lvhinf.InputError, match="controller|K"):
        lvhinf.margins_at(vehicle, bad, time_s=60.0)
    with pytest.raises(lvhinf.InputError, match="controller|K"):
        lvhinf.simulate(vehicle, bad)


def test_a_built_in_law_by_name_flies_as_its_controller(vehicle):
    from lvhinf.control.paper import paper_ltv_controller

    by_name = lvhinf.simulate(vehicle, "ltv")
    assert by_name.summary.flight() == lvhinf.simulate(vehicle, paper_ltv_controller(vehicle)).summary.flight()
    with pytest.raises(InputError, match="unknown controller 'ltw'"):
        lvhinf.simulate(vehicle, "ltw")
    with pytest.raises(InputError, match="Eq. 11"):
        lvhinf.simulate(lvhinf.read_greensite(GREENSITE), "ltv")


def test_a_shorter_table_is_flown_to_its_end(vehicle, design):
    # (It died with an error about 100.001 s, where the CLI flies the table's span.)
    from lvhinf.vehicle.table import CoefficientTable

    keep = vehicle.time <= 100.0
    short = CoefficientTable(vehicle.time[keep], {k: v[keep] for k, v in vehicle.columns.items()}, vehicle.units)
    flight = lvhinf.simulate(short, "ltv")
    assert flight.t[-1] == pytest.approx(100.0) and flight.summary.flight()["diverged_at_s"] is None
    assert lvhinf.simulate(short, design).t[-1] == pytest.approx(100.0)


def test_a_one_flight_summary_formats_and_converts_as_its_numbers(vehicle):
    # (A notebook's f"{s.peak_delta_deg:.2f}" failed on the length-1 array.)
    s = lvhinf.simulate(vehicle, "ltv").summary
    f = s.flight()
    assert f"{s.peak_delta_deg:.2f}" == f"{f['peak_delta_deg']:.2f}"
    assert float(s.rms_rate_error_deg_s) == f["rms_rate_error_deg_s"]
    assert s.peak_delta_deg.shape == (1,) and s.peak_delta_deg[0] == f["peak_delta_deg"]  # still an array
    two = lvhinf.simulate(vehicle, "ltv", n_flights=2).summary
    with pytest.raises(TypeError, match="one-flight"):
        float(two.peak_delta_deg)
    assert math.isnan(float(s.peak_load_factor_g)) and f["peak_load_factor_g"] is None  # NaN here, None in JSON
