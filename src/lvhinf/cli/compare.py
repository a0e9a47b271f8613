"""``lvhinf compare``: five pitch autopilots on the same flights."""

from __future__ import annotations

import argparse
import csv

import numpy as np

from lvhinf.cli._paths import output_dir


def add_parser(sub) -> None:
    p = sub.add_parser(
        "compare",
        help="the paper's laws beside scheduled, RDE and output-feedback H∞ designs",
        description="Design the gain-scheduled H∞, the RDE-based time-varying H∞ and an H∞ output-feedback "
        "autopilot, fly them with the paper's LTI and LTV laws on the same flights (paper-style disturbances; "
        "wind + gust), and tabulate tracking, actuator use, margins along the flight and the frozen-time "
        "‖T_zw‖∞. One to two minutes (--quick: about one).",
    )
    p.add_argument("--out", default="comparison", help="output folder (default: comparison/)")
    p.add_argument("--quick", action="store_true", help="coarser margin and norm grids")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run(args: argparse.Namespace) -> tuple[dict, str]:
    from lvhinf.report.compare import (
        LABELS, METRICS, compare_controllers, comparison_rows, gamma_figure, tracking_figure, write_gamma_csv,
    )

    out = output_dir(args.out)
    c = compare_controllers(quick=args.quick)
    fig = tracking_figure(c, out / "compare_tracking.png")
    gamma_fig = gamma_figure(c, out / "gamma_along_flight.png")
    gamma_csv = write_gamma_csv(c, out / "gamma_along_flight.csv")
    rows = comparison_rows(c)
    csv_path = out / "compare.csv"
    with csv_path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    payload = {"rows": rows, "notes": c.notes, "figure": str(fig), "csv": str(csv_path), "timings_s": c.timings_s,
               "gamma_curve": {"times_s": c.gamma_curve.times.tolist(), "gamma_lower": c.gamma_curve.gamma_lower.tolist(),
                               "gamma_opt": c.gamma_curve.gamma_opt.tolist()},
               "gamma_figure": str(gamma_fig), "gamma_csv": str(gamma_csv)}
    head = f"{'controller':28s} {'scenario':7s} " + " ".join(f"{label:>14s}" for _, label in METRICS) + \
        f" {'worst PM':>9s} {'max ‖T‖∞':>9s}"
    lines = [head]
    for r in rows:
        lost = r["diverged_at_s"] is not None

        def cell(m, v, lost=lost):
            if lost and m not in ("loss_of_control_s", "diverged_at_s"):
                return "diverged"
            return "-" if v is None else format(v, ".4g")

        cells = " ".join(f"{cell(m, r[m]):>14s}" for m, _ in METRICS)
        pm = "-" if r["worst_rigid_pm_deg"] is None else f"{r['worst_rigid_pm_deg']:.3g}"
        lines.append(f"{LABELS[r['controller']]:28s} {r['scenario']:7s} {cells} {pm:>9s} {r['max_frozen_hinf_norm']:9.3g}")
    lines += ["", "worst PM: smallest rigid-body phase margin where the frozen loop (servo + gyro) is stable; "
              "max ‖T‖∞: the largest frozen-time closed-loop norm with the design weights (inf: unstable somewhere).",
              "A diverged flight's figures are those of a lost vehicle (see 'diverged at')."]
    lines += [f"{LABELS[k]}: {v}" for k, v in c.notes.items()]
    from lvhinf.analysis.margins import format_intervals

    violated = [f"{LABELS[r['controller']]}: " + ", ".join(f"{name} {format_intervals(iv)}"
                                                           for name, iv in r["margin_violations"].items())
                for r in rows if r["scenario"] == "paper" and r["margin_violations"]]
    lines.append("margin requirements violated (frozen loop, servo + gyro): " + ("; ".join(violated) or "none"))
    g = c.gamma_curve
    k = int(np.argmax(g.gamma_opt))
    lines.append(f"optimal γ*(t): {g.gamma_opt.min():.4g} to {g.gamma_opt.max():.4g} (largest at t = {g.times[k]:g} s)")
    lines += [f"figures: {fig}, {gamma_fig}", f"tables: {csv_path}, {gamma_csv}"]
    return payload, "\n".join(lines)
