"""A plant form is one declaration and one registration: a first-order toy
plant, declared and registered here (the kernel is not edited), flies
through ``simulate`` and a campaign and agrees with an independent
integration (SciPy's DOP853 on the same equations, written here again).

Toy loop: ẋ = a(t) x + b (δ + misalignment) + w(t), a(t) = a0 + a1 t, the
paper's servo δ̇ = sat((δc - δ)/τ), and a static law δc = -k x on the one
measurement x. The form adds one summary column (x at the end) and four
histories.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

import lvhinf.sim.kernel as kernel_module
from lvhinf.control.controller_file import write_controller
from lvhinf.control.controllers import Controller
from lvhinf.errors import InputError
from lvhinf.sim import SimulationConfig, simulate
from lvhinf.sim.columns import SUMMARY
from lvhinf.sim.forms import (
    BLOCK, R_DB, R_PL, R_RL, R_TAU, R_W, KernelForm, Prepared, command, kernel_form, layout, register_form,
    registered_forms,
)
from lvhinf.vehicle.actuators import servo_rate
from lvhinf.vehicle.loop import StageInputs

ToyInputs = namedtuple("ToyInputs", ["x0"])  # (N or 1,) each flight's initial x


@njit(inline="always", error_model="numpy")
def _toy_stage(p, inp, i, a, last, rin, h, rk, G, g_on, g_off):
    L = layout(p)
    X, C = L.X, L.C
    for b in range(BLOCK):
        x = G[X, b] + h * G[rin, b]
        delta = G[X + 1, b] + h * G[rin + 1, b]
        G[L.M, b] = x
        u = command(G, L, b, 0)
        G[L.U, b] = u
        G[rk, b] = G[C, b] * x + G[C + 1, b] * (delta + G[R_DB, b]) + G[R_W, b]
        G[rk + 1, b] = servo_rate(delta, u, G[R_TAU, b], G[R_RL, b], G[R_PL, b])


@njit(inline="always", error_model="numpy")
def _toy_start(p, inp, a, last, G):
    L = layout(p)
    one = p.x0.shape[0] == 1
    for b in range(BLOCK):
        G[L.X, b] = p.x0[0 if one else min(a + b, last)]


@njit(error_model="numpy")
def _toy_record(p, inp, hist, n, r, i, G, b):
    L = layout(p)
    hist[n, r, 0] = G[L.X, b]
    hist[n, r, 1] = G[L.X + 1, b]
    hist[n, r, 2] = G[L.U, b]
    hist[n, r, 3] = G[L.K1 + 1, b]


@njit(inline="always", error_model="numpy")
def _toy_finish(p, inp, G, b, summary, n):
    L = layout(p)
    summary[n, len(SUMMARY)] = G[L.X, b]


@dataclass(frozen=True)
class FirstOrderVehicle:
    a0: float = -0.5
    a1: float = 0.01
    b: float = 2.0
    x0: tuple = (0.02,)
    span: tuple = (0.0, 20.0)


def _toy_prepare(vehicle, *, program, disturbance, config, tg, stride, wind):
    t = tg[::stride] if stride > 1 else tg
    w = np.zeros((t.size, 1, 2))
    if disturbance is not None:
        w[:, 0, 0] = disturbance(t)
    stage = StageInputs(coefficients=np.stack([vehicle.a0 + vehicle.a1 * tg, np.full(tg.size, vehicle.b)]),
                        reference=np.zeros((3, tg.size)), attitude_command=np.zeros(tg.size),
                        speed=np.full(tg.size, np.nan), dynamic_pressure=np.full(tg.size, np.nan), disturbance=w)
    x0 = np.asarray(vehicle.x0, float)
    return Prepared(loop=SimpleNamespace(servo=config.servo, gyro=None, vehicle=vehicle), stage=stage,
                    inputs=ToyInputs(x0), n_flights=None if x0.size == 1 else x0.size)


TOY = register_form(KernelForm(
    name="toy_first_order", inputs=ToyInputs, states=("x", "delta"), coefficients=("a", "b"), measurements=("x",),
    histories={"x": "1", "delta": "rad", "delta_c": "rad", "delta_dot": "rad/s"}, summary={"final_x": "1"}, stage=_toy_stage,
    prepare=_toy_prepare, accepts=lambda v: isinstance(v, FirstOrderVehicle), rate_error_state="x",
    pitch_error_state="x", normal_velocity_state="x", alpha_from_speed=False, disturbances=1,
    per_flight_inputs={"x0": 0}, start=_toy_start, record=_toy_record, finish=_toy_finish,
))

K = 1.0
LAW = Controller(("x",), np.zeros((1, 0, 0)), np.zeros((1, 0, 1)), np.zeros((1, 1, 0)), np.array([[[-K]]]),
                 name="toy law")
CONFIG = SimulationConfig(t_end_s=20.0, dt_s=0.002, record_dt_s=0.1, gyro=False)


def _gust(t):
    return 0.01 * np.sin(0.7 * np.asarray(t))


def _reference(vehicle, x0, tau, bias, rate_limit, t_eval, gust=True):
    """x, δ and ∫x² of the toy loop by DOP853 (the equations written again here)."""

    def f(t, y):
        x, d, _ = y
        rate = min(max((-K * x - d) / tau, -rate_limit), rate_limit)
        return [(vehicle.a0 + vehicle.a1 * t) * x + vehicle.b * (d + bias) + (_gust(t) if gust else 0.0), rate, x * x]

    sol = solve_ivp(f, (0.0, 20.0), [x0, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t_eval)
    assert sol.success
    return sol.y


#: A form defined outside the package compiles its own kernel in each process
#: (about 40 s, never disk-cached): its flights run with the slow sweeps.
TOY_COMPILES = pytest.mark.slow


@TOY_COMPILES
def test_a_registered_toy_form_flies_through_simulate_as_an_independent_integration():
    vehicle = FirstOrderVehicle(x0=(0.01, 0.02, 0.03))
    bias = np.array([0.0, 0.002, -0.001])
    result = simulate(vehicle, LAW, disturbance=_gust, config=CONFIG, actuators={"misalignment_rad": bias})
    assert result.form == "toy_first_order" and result.n_flights == 3
    assert set(result.histories) == {"x", "delta", "delta_c", "delta_dot"}
    servo = CONFIG.servo
    for n in range(3):
        x, d, x2 = _reference(vehicle, vehicle.x0[n], servo.time_constant_s, bias[n], servo.rate_limit, result.t)
        np.testing.assert_allclose(result.histories["x"][:, n], x, rtol=0, atol=1e-10)
        np.testing.assert_allclose(result.histories["delta"][:, n], d, rtol=0, atol=1e-10)
        np.testing.assert_allclose(result.histories["delta_c"][:, n], -K * x, rtol=0, atol=1e-10)
        assert result.summary.extra["final_x"][n] == pytest.approx(x[-1], abs=1e-10)
        # The common figures read the declared states: rate error = x.
        assert result.summary.peak_rate_error_deg_s[n] == pytest.approx(math.degrees(np.max(np.abs(x))), rel=1e-6)
        assert result.summary.rms_rate_error_deg_s[n] == pytest.approx(math.degrees(math.sqrt(x2[-1] / 20.0)),
                                                                      rel=1e-5)
        assert result.summary.peak_delta_deg[n] == pytest.approx(math.degrees(np.max(np.abs(d))), rel=1e-3)
    one = result.summary.flight(1)
    assert one["final_x"] == pytest.approx(float(result.summary.extra["final_x"][1]))
    assert math.isnan(one["peak_alpha_deg"] or math.nan)  # no V: no α


@TOY_COMPILES
def test_the_toy_form_is_not_written_into_the_kernels_disk_cache():
    simulate(FirstOrderVehicle(), LAW, config=CONFIG)
    cache = Path(kernel_module.__file__).parent / "__pycache__"
    for index in cache.glob("kernel.*.nbi"):
        assert b"ToyInputs" not in index.read_bytes(), index.name


def test_forms_are_named_and_an_unknown_one_is_an_error():
    assert {"body", "drift", "nonlinear", "toy_first_order"} <= set(registered_forms())
    assert kernel_form("toy_first_order") is TOY
    with pytest.raises(InputError, match=r"no plant form named 'bogus'.*body, drift, nonlinear"):
        kernel_form("bogus")
    with pytest.raises(InputError, match="registered already"):
        register_form(KernelForm(name="toy_first_order", inputs=namedtuple("Other", ["a"]), states=("x", "delta"),
                                 coefficients=(), measurements=("x",), histories={}, stage=_toy_stage,
                                 prepare=_toy_prepare, accepts=lambda v: False, rate_error_state="x",
                                 pitch_error_state="x", normal_velocity_state="x"))
    with pytest.raises(InputError, match="rate_error_state 'e' is not one of its states"):
        KernelForm(name="x", inputs=ToyInputs, states=("x", "delta"), coefficients=(), measurements=("x",),
                   histories={}, stage=_toy_stage, prepare=_toy_prepare, accepts=lambda v: False,
                   pitch_error_state="x", normal_velocity_state="x")
    with pytest.raises(InputError, match="got str"):
        simulate("a vehicle", LAW)
    with pytest.raises(InputError, match="batch sizes disagree: the toy_first_order form.s inputs 2, n_flights 3"):
        simulate(FirstOrderVehicle(x0=(0.01, 0.02)), LAW, config=CONFIG, n_flights=3)


def test_the_built_in_laws_are_refused_on_a_form_with_other_measurements():
    with pytest.raises(InputError, match="toy_first_order form takes a controller on its own measurements"):
        simulate(FirstOrderVehicle(), "lti", config=CONFIG)


@TOY_COMPILES
def test_a_campaign_flies_the_toy_plant_registered_beside_it(tmp_path):
    from lvhinf.studies.campaign import (CampaignPlant, CampaignSpec, read_chunks, register_campaign_plant,
                                         run_campaign)
    from lvhinf.studies.dispersions import dispersion_set, sample

    register_campaign_plant(CampaignPlant("toy", lambda spec, index, params, factors, offsets, turbulence:
                                          (FirstOrderVehicle(), {}), ("x",), pitch_error_history="x"))
    write_controller(tmp_path / "toy.json", LAW)
    dispersions = dispersion_set([
        {"name": "servo_time_constant", "distribution": "normal", "sigma": 0.2, "truncate_sigma": 3.0},
        {"name": "misalignment_deg", "distribution": "normal", "sigma": 0.2, "truncate_sigma": 3.0},
    ], source="toy dispersions")
    spec = CampaignSpec(controller="toy law", controller_doc=(tmp_path / "toy.json").read_text(), n=40, seed=3,
                        dispersions=dispersions, chunk=16, t_end_s=20.0, plant="toy")
    run_campaign(spec, tmp_path / "run")
    columns, _ = read_chunks(tmp_path / "run")
    assert columns["flight"].tolist() == list(range(40))
    values = sample(dispersions, n=40, seed=3)
    tau = 0.1 * values[:, 0]
    bias = np.radians(values[:, 1])
    servo = CONFIG.servo
    for n in (0, 17, 39):  # each flight as the independent integration of its own servo and misalignment
        t = np.linspace(0.0, 20.0, 201)
        x, d, x2 = _reference(FirstOrderVehicle(), 0.02, tau[n], bias[n], servo.rate_limit, t, gust=False)
        assert columns["peak_rate_error_deg_s"][n] == pytest.approx(math.degrees(np.max(np.abs(x))), rel=1e-4)
        assert columns["rms_rate_error_deg_s"][n] == pytest.approx(math.degrees(math.sqrt(x2[-1] / 20.0)), rel=1e-5)
    with pytest.raises(InputError, match="the built-in laws are Eq. 11 laws; the toy plant measures x"):
        CampaignSpec(controller="lti", n=4, seed=1, plant="toy")


def test_the_session_warm_up_flies_every_built_in_form():
    # conftest.py runs tests/warm_kernels.py in the background, silently; a
    # warm-up that fails would only cost time, so its flights are checked here.
    import warm_kernels

    warm_kernels.main()
