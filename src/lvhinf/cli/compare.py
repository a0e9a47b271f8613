"""``lvhinf compare``: five pitch autopilots on the same flights."""

from __future__ import annotations

import argparse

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
    p.add_argument("--controller", action="append", metavar="FILE", default=[],
                   help="also fly and analyse this controller file (.json, as lvhinf tune writes); repeat for more")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run(args: argparse.Namespace) -> tuple[dict, str]:
    from lvhinf.report.compare import (
        comparison_rows, gamma_figure, text_summary, to_json, tracking_figure, write_gamma_csv, write_rows_csv,
    )
    from lvhinf.studies.comparison import compare_controllers


    from lvhinf.errors import InputError
    from lvhinf.studies.laws import controller_file_for
    from lvhinf.vehicle.reference import reference_vehicle

    extra = {}
    notes = []
    for path in args.controller:
        f, label, note = controller_file_for(path, reference_vehicle())
        if note:
            notes.append(note)
        if label in extra:
            raise InputError(f"--controller {path}: another file is labelled {label!r} too (rename one)")
        extra[label] = (f.controller, f.gamma)
    out = output_dir(args.out)
    c = compare_controllers(quick=args.quick, extra=extra)
    rows = comparison_rows(c)
    files = {"figure": tracking_figure(c, out / "compare_tracking.png"),
             "gamma_figure": gamma_figure(c, out / "gamma_along_flight.png"),
             "gamma_csv": write_gamma_csv(c, out / "gamma_along_flight.csv"),
             "csv": write_rows_csv(rows, out / "compare.csv")}
    payload = to_json(c, rows, files)
    if notes:
        payload["notes"] = notes
    return payload, "\n".join([text_summary(c, rows, files), *notes])
