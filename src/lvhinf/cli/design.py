"""``lvhinf design``: an H∞ pitch-autopilot design at one flight time."""

from __future__ import annotations

import argparse

import numpy as np

from lvhinf.analysis.margins import margins_at
from lvhinf.analysis.channel_margins import channel_margins_at
from lvhinf.control.channels import CHANNELS, design_channel, roll_coefficients, yaw_table
from lvhinf.control.design import DEFAULT_WEIGHTS, PitchDesign
from lvhinf.errors import InputError
from lvhinf.control.paper import PAPER_WEIGHTS
from lvhinf.vehicle.body import STATE_NAMES
from lvhinf.vehicle import reference_vehicle
from lvhinf.vehicle.io import read_table
from lvhinf.vehicle.paper import PAPER_DESIGN_POINTS, paper_coefficients


def add_parser(sub) -> None:
    p = sub.add_parser(
        "design",
        help="H∞ state-feedback design at one flight time",
        description="Design u = -K x̂ on the paper's Eq. 11 plant at a flight time (or on the yaw or roll "
        "channel's model), certify its gamma and print X, K, the closed-loop poles, ‖T_zw‖∞ and the loop's "
        "margins with the servo and the rate gyro.",
    )
    p.add_argument("--channel", choices=CHANNELS, default="pitch",
                   help="pitch (Eq. 11, the default); yaw (Eq. 6 rows 3-4: the table's yaw columns, the pitch ones "
                   "for an axisymmetric vehicle); roll (Eq. 6 row 5, dp/dt = Mp p + Mdelta_a delta_a)")
    p.add_argument("--time", type=float, required=True, metavar="T", help="flight time, s")
    p.add_argument(
        "--vehicle",
        metavar="FILE",
        help="coefficient table (CSV or JSON); default: the paper's Tables 1-2 at 60 s and "
        "100 s, the reference vehicle at other times",
    )
    level = p.add_mutually_exclusive_group(required=True)
    level.add_argument("--gamma", type=float, metavar="G", help="performance level γ")
    level.add_argument("--gamma-opt", action="store_true", help="search the optimal γ")
    p.add_argument(
        "--weights",
        choices=sorted(PAPER_WEIGHTS),
        default="lti",
        help="performance weight: recovered from the paper's LTI design (t = 60 s, Eqs. 14-15; the "
        "default) or from its LTV design (t = 100 s, Eq. 12); `lvhinf reproduce` shows how",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def coefficients_at(time_s: float, vehicle: str | None):
    """(coefficients, where they come from) at ``time_s``."""
    if vehicle is not None:
        return read_table(vehicle).at(time_s), str(vehicle)
    if time_s in PAPER_DESIGN_POINTS:
        table = "Table 2" if time_s == 60.0 else "Table 1"
        return paper_coefficients(time_s), f"paper {table}"
    return reference_vehicle().at(time_s), "lvhinf reference vehicle"


def run(args: argparse.Namespace) -> tuple[dict, str]:
    gamma = None if args.gamma_opt else args.gamma
    if args.channel == "pitch":
        coefficients, source = coefficients_at(args.time, args.vehicle)
        design = design_channel(coefficients, "pitch", time_s=args.time, gamma=gamma,
                                weights=PAPER_WEIGHTS[args.weights])
        margins = margins_at(coefficients, design, time_s=args.time)
    else:
        table = read_table(args.vehicle) if args.vehicle else reference_vehicle()
        source = str(args.vehicle) if args.vehicle else "lvhinf reference vehicle"
        if args.channel == "yaw":
            yaw = yaw_table(table)
            coefficients = yaw.at(args.time) if yaw.span[0] <= args.time <= yaw.span[1] else {}
            source = yaw.source
            design = design_channel(table, "yaw", time_s=args.time, gamma=gamma, weights=PAPER_WEIGHTS[args.weights])
        else:
            if args.weights != "lti":
                raise InputError("--weights chooses the pitch and yaw weights (the paper's); the roll channel has "
                                 "its own (lvhinf.control.channels.RollWeights)")
            design = design_channel(table, "roll", time_s=args.time, gamma=gamma)
            mp, md = roll_coefficients(table, args.time)
            coefficients = {"Mp": mp, "Mdelta_a": md}
        margins = channel_margins_at(table, design.controller, args.channel, time_s=args.time)
    payload = to_json(design, coefficients)
    payload["channel"] = args.channel
    payload["coefficients_source"] = source
    payload["margins"] = margin_json(margins)
    return payload, (to_text(design, args.channel) + f"\ncoefficients: {source}\n"
                     f"margins (servo and rate gyro in the loop): {margins.summary()}")


def margin_json(m) -> dict:
    """The checked margins of a design's loop."""
    return {"stable": bool(m.stable), "rigid_pm_deg": m.rigid_pm_deg, "rigid_gm_db": m.rigid_gm_db,
            "aero_gm_db": m.aero_gm_db, "delay_margin_s": m.delay_margin_s,
            "disk_alpha": None if m.disk is None else m.disk.alpha}


def _matrix(M) -> list:
    return np.asarray(M, dtype=float).tolist()


def to_json(design: PitchDesign, coefficients) -> dict:
    r = design.result
    return {
        "time_s": design.time_s,
        "coefficients": dict(coefficients),
        "gamma": r.gamma,
        "gamma_requested": design.gamma_requested,
        # Only a search brackets the optimum; at a given γ there is no bracket.
        "gamma_opt": r.gamma_opt if design.gamma_requested is None else None,
        "gamma_lower": r.gamma_lower if design.gamma_requested is None else None,
        "X": _matrix(r.X),
        "K": _matrix(r.K),
        "control_law": ("u = -K x, x = [int_e_p, e_p]" if getattr(design, "channel", "") == "roll"
                        else "u = -K x, x = [int_e, e, vz]"),
        "closed_loop_hinf_norm": r.closed_loop_norm.value,
        "closed_loop_hinf_norm_upper": r.closed_loop_norm.upper,
        "peak_frequency_rad_s": r.closed_loop_norm.peak_frequency,
        "closed_loop_poles": [[p.real, p.imag] for p in r.closed_loop_poles],
        "riccati": {
            "residual": r.riccati.residual,
            "min_eig_rel": r.riccati.min_eig,
            "cond_estimate": r.riccati.cond,
        },
        "weights": design.weights.as_dict(),
    }


def _fmt_matrix(M, indent: str = "    ") -> str:
    rows = np.atleast_2d(np.asarray(M, dtype=float))
    return "\n".join(indent + "  ".join(f"{v:12.6g}" for v in row) for row in rows)


def to_text(design: PitchDesign, channel: str = "pitch") -> str:
    r = design.result
    w = design.weights
    states = ("int_e_p", "e_p") if channel == "roll" else STATE_NAMES
    lines = [f"H∞ state-feedback {channel} autopilot at t = {design.time_s:g} s (x = [{', '.join(states)}])"]
    if design.gamma_requested is None:
        lines.append(
            f"optimal gamma in [{r.gamma_lower:.6g}, {r.gamma_opt:.6g}]; controller designed "
            f"{100 * r.backoff:.2g} % above it"
        )
    lines += [
        f"gamma bound            {r.gamma:.6g}  (certified: the closed loop meets ‖T_zw‖∞ <= gamma)",
        f"closed-loop ‖T_zw‖∞    {r.closed_loop_norm.value:.6g}  at {r.closed_loop_norm.peak_frequency:.4g} rad/s"
        "  (independent level-set computation)",
        "X =",
        _fmt_matrix(r.X),
        "K =  (u = -K x)",
        _fmt_matrix(r.K),
        "closed-loop poles:",
        "    " + ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in r.closed_loop_poles),
        f"Riccati check: relative residual {r.riccati.residual:.2g}, "
        f"condition estimate {r.riccati.cond:.2g}"
        + (
            "  (ill-conditioned: X solves these coefficients accurately, but small changes in them "
            "can change X a lot)"
            if r.riccati.cond > 1e10
            else ""
        ),
        f"weights: {w.name} ({w.source}); z = [C x; u] with C =",
        _fmt_matrix(w.C),
    ]
    return "\n".join(lines)


__all__ = ["add_parser", "run", "DEFAULT_WEIGHTS"]
