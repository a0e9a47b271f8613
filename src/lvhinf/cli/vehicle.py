"""``lvhinf vehicle``: write the reference vehicle's table and figures."""

from __future__ import annotations

import argparse
import numpy as np

from lvhinf.cli._paths import output_dir

from lvhinf.vehicle.disturbances import PaperDisturbance, WindDisturbance
from lvhinf.vehicle.io import write_csv
from lvhinf.vehicle.pitch_program import DEFAULT_PROGRAM
from lvhinf.vehicle.reference import calibration_summary, nominal_normal_wind, reference_flight, reference_vehicle
from lvhinf.vehicle.paper import PAPER_DESIGN_POINTS


def add_parser(sub) -> None:
    p = sub.add_parser(
        "vehicle",
        help="write the reference vehicle's coefficient table and figures",
        description="Write the paper's reference vehicle (coefficient histories, CSV), "
        "and figures like the paper's Figs. 2-4 (PNG).",
    )
    p.add_argument("--out", default="vehicle", help="output folder (default: vehicle/)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run(args: argparse.Namespace) -> tuple[dict, str]:
    from lvhinf.report.vehicle_figures import coefficient_figure, disturbance_figure, pitch_program_figure

    out = output_dir(args.out)
    table = reference_vehicle()
    flight = reference_flight()
    csv_path = write_csv(table, out / "reference_vehicle.csv")
    t = np.linspace(0.0, table.span[1], 3001)
    paper_w = PaperDisturbance()(t)
    wind = nominal_normal_wind()(t)
    wind_w = WindDisturbance(table, lambda _: wind)(t)
    figures = [
        coefficient_figure(table, out / "fig2_coefficients.png"),
        pitch_program_figure(DEFAULT_PROGRAM, out / "fig3_pitch_program.png"),
        disturbance_figure(t, paper_w, out / "fig4_disturbances.png"),
        disturbance_figure(
            t, wind_w, out / "wind_disturbance.png", wind=wind,
            title="Wind (jet-stream profile + 1-cos gust at 60 s) as Eq. 11 disturbance",
        ),
    ]
    agreement = {
        f"{tp:g}": {k: table.at(tp)[k] / v - 1.0 for k, v in coeffs.items()} for tp, coeffs in PAPER_DESIGN_POINTS.items()
    }
    worst = max(abs(x) for d in agreement.values() for x in d.values())
    payload = {
        "table": str(csv_path),
        "figures": [str(f) for f in figures],
        "calibration": calibration_summary(),
        "paper_relative_error": agreement,
        "max_velocity_m_s": float(np.max(flight.velocity)),
        "max_qbar_pa": float(np.max(flight.qbar)),
        "max_qbar_time_s": float(flight.t[np.argmax(flight.qbar)]),
    }
    lines = [
        f"reference vehicle table: {csv_path} ({len(table)} rows, 0-{table.span[1]:g} s)",
        f"Tables 1-2 reproduced: largest relative difference {worst:.1e}",
        f"max dynamic pressure {np.max(flight.qbar) / 1e3:.1f} kPa at t = {flight.t[np.argmax(flight.qbar)]:g} s",
        "figures:",
        *[f"  {f}" for f in figures],
    ]
    return payload, "\n".join(lines)
