"""``lvhinf reproduce``: the whole paper — designs, claims, flights, figures, report."""

from __future__ import annotations

import argparse
import sys
import time

from lvhinf.cli._paths import output_dir


def add_parser(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper end to end (designs, flights, figures, report)",
        description="Re-derive the paper's designs (with the weights recovered from its printed X∞ and K), "
        "check its claims at the design points, fly both controllers on the reference vehicle and write "
        "figures (PNG), tables (CSV) and a Markdown report with every paper number beside ours.",
    )
    p.add_argument("--out", default="reproduction", help="output folder (default: reproduction/)")
    p.add_argument("--compare", action="store_true",
                   help="add the five-controller comparison of `lvhinf compare` as a section (a minute or two more)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run(args: argparse.Namespace) -> tuple[dict, str]:
    from lvhinf.analysis.margins import format_intervals
    from lvhinf.report.reproduction import reproduce
    from lvhinf.report.reproduction_report import to_json, write_reproduction
    from lvhinf.sim import _kernel

    out = output_dir(args.out)
    if not _kernel.compiled_before() and not args.json:
        print("lvhinf reproduce: compiling the simulation kernel (first run only, about 30 s)...", file=sys.stderr)
    start = time.perf_counter()
    rep = reproduce()
    comparison = None
    if args.compare:
        from lvhinf.report.compare import compare_controllers, comparison_rows

        comparison = compare_controllers()
    files = write_reproduction(rep, out, comparison)
    payload = to_json(rep, files)
    if comparison is not None:
        payload["comparison"] = comparison_rows(comparison)
    payload["elapsed_s"] = time.perf_counter() - start
    d_lti, d_ltv = rep.designs["lti"], rep.designs["ltv"]
    unstable = rep.frozen_times[rep.frozen_max_real[("lti", "design model")] > 0]
    lost = f"after {unstable[0]:g} s" if unstable.size else "nowhere on the grid"
    s_lti, s_ltv = rep.flights["lti"].summary(), rep.flights["ltv"].summary()
    lines = [
        "Reproduction of Graells & Carrabina (H∞ launch-vehicle autopilot)",
        f"  weights recovered: Eq. 14-15 within {d_lti.recovery.max_units:.2f}, Eq. 12 within "
        f"{d_ltv.recovery.max_units:.2f} half-units (5e-5, half the printed fourth decimal; <= 1: every digit reproduced)",
        f"  K at t = 60 s, gamma 20: {', '.join(f'{v:.5f}' for v in d_lti.design.result.K[0])}  "
        "(paper Eq. 15: 1.4141, 1.5804, 0.0024)",
        f"  achieved ||T_zw||inf of the printed controllers: LTI {d_lti.paper_norm.value:.4f} (gamma 20), "
        f"LTV {d_ltv.paper_norm.value:.4f} (gamma 7.8); optimal gamma* {d_lti.optimal.result.gamma_opt:.4f} / "
        f"{d_ltv.optimal.result.gamma_opt:.4f}",
        f"  LTV flight: RMS rate error {s_ltv['rms_rate_error_deg_s']:.3f} deg/s, peak "
        f"{s_ltv['peak_rate_error_deg_s']:.3f} deg/s, peak pitch error {s_ltv['peak_pitch_error_deg']:.2f} deg, "
        f"peak delta {s_ltv['peak_delta_deg']:.2f} deg",
        "  margins along the flight (servo + gyro): " + "; ".join(
            f"{k.upper()} " + (", ".join(f"{fm.requirements.describe(name)} {format_intervals(iv)}"
                                         for name, iv in fm.violations.items()) or "all requirements met")
            for k, fm in rep.margins.items()),
        "  LTI flight: " + (f"LOST: pitch error > 10 deg at t = {s_lti['loss_of_control_s']:g} s, states blow up at "
                            f"{s_lti['diverged_at_s']:.1f} s (the Eq. 15 gain does not stabilise the vehicle "
                            f"{lost}, nor the paper's own Table 1 plant)"
                            if s_lti["diverged_at_s"] is not None else
                            f"RMS rate error {s_lti['rms_rate_error_deg_s']:.3f} deg/s"),
        f"report: {files.report}",
        f"figures: {len(files.figures)} PNG, tables: {len(files.tables)} CSV in {out}",
        f"done in {payload['elapsed_s']:.1f} s",
    ]
    return payload, "\n".join(lines)
