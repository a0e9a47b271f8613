"""``lvhinf compare``: five pitch autopilots on the same flights."""

from __future__ import annotations

import argparse
import csv

import numpy as np

from lvhinf.cli._paths import output_dir

_METRICS = (
    ("rms_rate_error_deg_s", "RMS e [deg/s]"),
    ("peak_rate_error_deg_s", "peak e [deg/s]"),
    ("peak_pitch_error_deg", "peak pitch error [deg]"),
    ("peak_delta_deg", "peak δ [deg]"),
    ("peak_delta_rate_deg_s", "peak δ̇ [deg/s]"),
    ("time_at_rate_limit_s", "on rate limit [s]"),
    ("diverged_at_s", "diverged at [s]"),
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "compare",
        help="the paper's laws beside scheduled, RDE and output-feedback H∞ designs",
        description="Design the gain-scheduled H∞, the RDE-based time-varying H∞ and an H∞ output-feedback "
        "autopilot, fly them with the paper's LTI and LTV laws on the same flights (paper-style disturbances; "
        "wind + gust), and tabulate tracking, actuator use, margins along the flight and the frozen-time "
        "‖T_zw‖∞. About 40 s.",
    )
    p.add_argument("--out", default="comparison", help="output folder (default: comparison/)")
    p.add_argument("--quick", action="store_true", help="coarser margin and norm grids")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _figure(c, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lvhinf.report._common import save
    from lvhinf.report.compare import LABELS, SCENARIOS

    fig, axes = plt.subplots(2, 2, figsize=(13, 7.5), sharex=True, constrained_layout=True)
    for col, scenario in enumerate(SCENARIOS):
        for k, key in enumerate(LABELS):
            f = c.flights[(key, scenario)]
            t, e, ie = np.asarray(f["t"]), np.degrees(f["e"]), np.degrees(f["int_e"])
            lost = np.flatnonzero(np.abs(ie) > 10.0)  # loss of control: pitch error beyond 10 deg
            keep = t < t[lost[0]] if lost.size else np.ones_like(t, bool)
            label = LABELS[key] + ("" if not lost.size else f" (pitch error > 10° at {t[lost[0]]:.0f} s)")
            axes[0, col].plot(t[keep], e[keep], color=f"C{k}", lw=1.0, label=label)
            axes[1, col].plot(t[keep], ie[keep], color=f"C{k}", lw=1.0, label=label)
        axes[0, col].set_title(SCENARIOS[scenario], fontsize=10)
        axes[0, col].set_ylim(-2.0, 2.0)
        axes[1, col].set_ylim(-12.0, 12.0)
        axes[1, col].set_xlabel("flight time [s]")
    axes[0, 0].set_ylabel(r"pitch-rate error $e$ [deg/s]")
    axes[1, 0].set_ylabel(r"pitch error $\theta_c - \theta$ [deg]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle("Five pitch autopilots on the reference vehicle (a flight is drawn until its pitch error passes "
                 "10°)", fontsize=10)
    return save(fig, path)


def run(args: argparse.Namespace) -> tuple[dict, str]:
    from lvhinf.report.compare import LABELS, SCENARIOS, compare_controllers

    out = output_dir(args.out)
    c = compare_controllers(quick=args.quick)
    fig = _figure(c, out / "compare_tracking.png")
    rows = []
    for key in LABELS:
        fm = c.margins[key]
        stable = fm.stable
        pm = fm.series("rigid_pm_deg")[stable]
        worst_pm = float(np.nanmin(pm)) if np.isfinite(pm).any() else None
        max_norm = float(np.max(c.frozen_norm[key]))
        for scenario in SCENARIOS:
            f = c.flights[(key, scenario)]
            rows.append({"controller": key, "scenario": scenario, **{m: f[m] for m, _ in _METRICS},
                         "worst_rigid_pm_deg": worst_pm,
                         "frozen_unstable_s": [list(iv) for iv in fm.violations.get("stable", [])],
                         "max_frozen_hinf_norm": max_norm, "design_gamma": c.design_gamma[key]})
    csv_path = out / "compare.csv"
    with csv_path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    payload = {"rows": rows, "notes": c.notes, "figure": str(fig), "csv": str(csv_path), "timings_s": c.timings_s}
    head = f"{'controller':28s} {'scenario':7s} " + " ".join(f"{label:>14s}" for _, label in _METRICS) + \
        f" {'worst PM':>9s} {'max ‖T‖∞':>9s}"
    lines = [head]
    for r in rows:
        cells = " ".join(f"{'-' if r[m] is None else format(r[m], '.4g'):>14s}" for m, _ in _METRICS)
        pm = "-" if r["worst_rigid_pm_deg"] is None else f"{r['worst_rigid_pm_deg']:.3g}"
        lines.append(f"{LABELS[r['controller']]:28s} {r['scenario']:7s} {cells} {pm:>9s} {r['max_frozen_hinf_norm']:9.3g}")
    lines += ["", "worst PM: smallest rigid-body phase margin where the frozen loop (servo + gyro) is stable; "
              "max ‖T‖∞: the largest frozen-time closed-loop norm with the design weights (inf: unstable somewhere).",
              "A diverged flight's figures are those of a lost vehicle (see 'diverged at')."]
    lines += [f"{LABELS[k]}: {v}" for k, v in c.notes.items()]
    lines += [f"figure: {fig}", f"table: {csv_path}"]
    return payload, "\n".join(lines)
