"""``lvhinf design``: an H∞ pitch-autopilot design at one flight time."""

from __future__ import annotations

import argparse

import numpy as np

from lvhinf.control.design import DEFAULT_WEIGHTS, PitchDesign, design_pitch_autopilot
from lvhinf.control.paper import PAPER_WEIGHTS
from lvhinf.vehicle.body import STATE_NAMES
from lvhinf.vehicle import reference_vehicle
from lvhinf.vehicle.io import read_table
from lvhinf.vehicle.paper import PAPER_DESIGN_POINTS, paper_coefficients


def add_parser(sub) -> None:
    p = sub.add_parser(
        "design",
        help="H∞ state-feedback design at one flight time",
        description="Design u = -K x̂ on the paper's Eq. 11 plant at a flight time, "
        "certify its gamma and print X, K, the closed-loop poles and ‖T_zw‖∞.",
    )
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
    coefficients, source = coefficients_at(args.time, args.vehicle)
    design = design_pitch_autopilot(
        coefficients, time_s=args.time, gamma=None if args.gamma_opt else args.gamma,
        weights=PAPER_WEIGHTS[args.weights],
    )
    payload = to_json(design, coefficients)
    payload["coefficients_source"] = source
    return payload, to_text(design) + f"\ncoefficients: {source}"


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
        "control_law": "u = -K x, x = [int_e, e, vz]",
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


def to_text(design: PitchDesign) -> str:
    r = design.result
    w = design.weights
    lines = [f"H∞ state-feedback pitch autopilot at t = {design.time_s:g} s (x = [{', '.join(STATE_NAMES)}])"]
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
