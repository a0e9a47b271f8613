"""Design benchmark: a schedule of frozen-time optimal-γ designs and the RDE
over the flight, each beside a baseline run in the same process."""

from __future__ import annotations

import time

import numpy as np

__all__ = ["run_design_benchmark"]


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def run_design_benchmark(*, quick: bool = False) -> dict:
    from lvhinf.control.design import DEFAULT_WEIGHTS, design_pitch_autopilot
    from lvhinf.control.rde_design import rde_design
    from lvhinf.control.schedule import optimal_gamma_curve
    from lvhinf.core.rde import hinf_rde
    from lvhinf.vehicle.plant import TimeVaryingPlant
    from lvhinf.vehicle.reference import reference_vehicle

    table = reference_vehicle()
    n = 31 if quick else 151
    times = np.linspace(0.0, 150.0, n)
    # Baseline: one certified fixed-γ design per time (what a search costs per step).
    fixed_s, _ = _timed(lambda: [design_pitch_autopilot(table.at(t), time_s=t, gamma=20.0) for t in times])
    schedule_s, curve = _timed(lambda: optimal_gamma_curve(table, times))
    t_end = 60.0 if quick else 150.0
    rde_s, design = _timed(lambda: rde_design(table, gamma=20.0, t_span=(0.0, t_end)))
    rde_opt_s, opt = _timed(lambda: rde_design(table, t_span=(0.0, t_end)))
    # Baseline: the same RDE with the vehicle table interpolated at every call.
    plant = TimeVaryingPlant(table)
    C1, D12 = DEFAULT_WEIGHTS.matrices()
    direct_s, direct = _timed(lambda: hinf_rde(plant.A, lambda t: plant.Bw, plant.B, C1.T @ C1, D12.T @ D12, 20.0,
                                               0.0, t_end, t_eval=design.solution.times))
    agreement = float(np.max(np.abs(direct.X - design.solution.X)) / max(np.max(np.abs(direct.X)), 1e-300))
    return {
        "schedule_designs": n,
        "schedule_wall_s": schedule_s,
        "schedule_per_design_s": schedule_s / n,
        "fixed_gamma_wall_s": fixed_s,
        "ratio_optimal_vs_fixed_gamma": schedule_s / fixed_s,
        "gamma_opt_range": [float(curve.gamma_opt.min()), float(curve.gamma_opt.max())],
        "rde_horizon_s": t_end,
        "rde_solve_s": rde_s,
        "rde_optimal_gamma_s": rde_opt_s,
        "rde_gamma_opt": opt.gamma_upper,
        "rde_direct_table_s": direct_s,
        "ratio_direct_vs_sampled": direct_s / rde_s,
        "rde_sampled_vs_direct_rel_diff": agreement,
    }
