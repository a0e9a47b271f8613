"""Throughput of the closed-loop simulator beside two baselines on the same loop.

Baselines, run in the same process on the same closed loop (plant Eq. 11 with
the reference vehicle's time-varying coefficients, servo with rate limit,
rate gyro, paper LTV law, paper-style disturbance):

* python-control's ``input_output_response`` on an equivalent nonlinear I/O
  system (``control.nlsys``), one flight at a time;
* a plain ``scipy.integrate.solve_ivp`` loop (RK45, default tolerances).

Both are slow enough that they fly a shorter horizon; every rate is expressed
in simulated flight-seconds per wall-second, so horizons compare.
"""

from __future__ import annotations

import math
import time
import tracemalloc
from dataclasses import asdict, dataclass

import numpy as np

from lvhinf.control.paper import paper_ltv_controller
from lvhinf.sim.closed_loop import SimulationConfig, simulate
from lvhinf.vehicle.disturbances import PaperDisturbance
from lvhinf.vehicle.pitch_program import DEFAULT_PROGRAM

__all__ = ["run_benchmark", "FLOPS_PER_STEP"]

#: Floating-point operations per RK4 step per flight, counted from the kernel:
#: 4 stages x (12 input scalings + 31 right-hand side + 6 servo) + 7 x 8 for the
#: stage combinations and update + about 20 for the on-the-fly summary.
FLOPS_PER_STEP = 4 * (12 + 31 + 6) + 7 * 8 + 20


@dataclass(frozen=True)
class Case:
    method: str
    flights: int
    horizon_s: float
    wall_s: float
    flight_seconds_per_s: float
    flights_per_s: float  # at the 150 s flight length
    peak_memory_mb: float | None = None


def _loop_functions(table, controller, disturbance, gyro=True):
    """Scalar right-hand side shared by the two baselines."""
    servo_tau, rate_limit = 0.1, math.radians(25.0)
    wn, zeta = 80 * math.pi, 0.25
    prog = DEFAULT_PROGRAM

    def rhs(t, x):
        c = [float(table.values(k, t)) for k in ("Zv", "Zq", "Ztheta", "Zdelta", "Mv", "Mq", "Mdelta")]
        Zv, Zq, Zt, Zd, Mv, Mq, Md = c
        qc, qcd, iqc = float(prog.rate(t)), float(prog.rate_derivative(t)), float(prog.angle_change(t))
        w1, w2 = disturbance(np.array([t]))[0]
        K = controller.gains(np.array([t]))[0]
        e_m = qc - x[4]
        dc = -(K[0] * x[6] + K[1] * e_m + K[2] * x[2])
        return [
            x[1],
            Mq * x[1] - Mv * x[2] - Md * x[3] + qcd - Mq * qc + w2,
            -Zt * x[0] - Zq * x[1] + Zv * x[2] + Zd * x[3] + Zq * qc + Zt * iqc + w1,
            min(max((dc - x[3]) / servo_tau, -rate_limit), rate_limit),
            x[5],
            wn * wn * ((qc - x[1]) - x[4]) - 2 * zeta * wn * x[5],
            e_m,
        ]

    return rhs


def _time(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def run_benchmark(*, quick: bool = False, progress: bool = False) -> dict:
    """Measure and return the cases, ratios and the arithmetic-limit estimate."""
    import scipy.integrate as si

    from lvhinf.vehicle.reference import reference_vehicle

    table = reference_vehicle()
    controller = paper_ltv_controller(table)
    disturbance = PaperDisturbance()
    flight_s = 150.0
    config = SimulationConfig(t_end_s=flight_s, record_flights=0)
    steps = round(flight_s / config.dt_s)
    simulate(table, controller, disturbance=disturbance, config=SimulationConfig(t_end_s=1.0))  # compile
    cases = []
    sizes = (1, 100, 1000) if quick else (1, 100, 10_000)
    for n in sizes:
        rng = np.random.default_rng(n)
        scale = 1.0 + 0.2 * rng.standard_normal((n, 2))
        tracemalloc.start()
        wall = _time(lambda: simulate(table, controller, disturbance=disturbance, disturbance_scale=scale,
                                      config=config, progress=progress))
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
        cases.append(Case("lvhinf (compiled RK4, batched)", n, flight_s, wall, n * flight_s / wall, n / wall, peak))

    horizon = 2.0 if quick else 10.0
    t0, t1 = 60.0, 60.0 + horizon
    rhs = _loop_functions(table, controller, disturbance)
    x0 = [0, 0, 0, 0, float(DEFAULT_PROGRAM.rate(t0)), 0, 0]
    wall = _time(lambda: si.solve_ivp(rhs, (t0, t1), x0))
    cases.append(Case("scipy solve_ivp loop (RK45)", 1, horizon, wall, horizon / wall, horizon / wall / flight_s))
    try:
        import control

        sys = control.nlsys(lambda t, x, u, params: rhs(t, x), None, states=7, inputs=0, outputs=7)
        T = np.arange(t0, t1 + 1e-9, 0.05)
        wall = _time(lambda: control.input_output_response(sys, T, 0, x0))
        cases.append(Case("python-control input_output_response", 1, horizon, wall, horizon / wall,
                          horizon / wall / flight_s))
    except ImportError:
        pass

    best = max(c.flight_seconds_per_s for c in cases if c.method.startswith("lvhinf"))
    single = next(c.flight_seconds_per_s for c in cases if c.method.startswith("lvhinf") and c.flights == 1)
    baseline = {c.method: c.flight_seconds_per_s for c in cases if not c.method.startswith("lvhinf")}
    a = np.random.default_rng(0).standard_normal((1500, 1500))
    gemm = 2 * 1500**3 / min(_time(lambda: a @ a) for _ in range(3))
    achieved = best / config.dt_s * FLOPS_PER_STEP
    return {
        "cases": [asdict(c) for c in cases],
        "ratio_vs_python_control": best / baseline.get("python-control input_output_response", float("nan")),
        "ratio_vs_solve_ivp": best / baseline["scipy solve_ivp loop (RK45)"],
        "ratio_single_vs_python_control": single / baseline.get("python-control input_output_response", float("nan")),
        "flops_per_step_per_flight": FLOPS_PER_STEP,
        "achieved_gflops": achieved / 1e9,
        "dgemm_gflops": gemm / 1e9,
        "fraction_of_dgemm": achieved / gemm,
        "steps_per_flight": steps,
        "dt_s": config.dt_s,
    }
