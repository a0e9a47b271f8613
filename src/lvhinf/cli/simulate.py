"""``lvhinf simulate``: one closed-loop flight, its histories, figure and summary."""

from __future__ import annotations

import argparse
import sys
import textwrap


from lvhinf.cli._paths import non_negative_int, output_dir
from lvhinf.errors import InputError

from lvhinf.sim import SimulationConfig, simulate
from lvhinf.studies.laws import CONTROLLER_HELP, LAWS, controller_from
from lvhinf.vehicle.disturbances import PaperDisturbance, WindDisturbance
from lvhinf.vehicle.io import read_table

CONTROLLERS = {name: law.description for name, law in LAWS.items()}


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="fly one closed-loop flight",
        description="Fly the autopilot through the atmospheric phase (servo rate limit and rate gyro "
        "in the loop) and write the histories (CSV), a figure like the paper's Fig. 5/6 and the summary.",
    )
    p.add_argument("--controller", metavar="LAW|FILE", help=CONTROLLER_HELP)
    p.add_argument("--campaign", metavar="DIR", help="re-fly one flight of the campaign in DIR (with --flight): "
                   "its summary exactly as stored, with full histories and the figure")
    p.add_argument("--flight", type=non_negative_int, metavar="K", help="the flight index of --campaign")
    p.add_argument("--vehicle", metavar="FILE", help="coefficient table (default: the reference vehicle)")
    p.add_argument("--disturbance", choices=("paper", "wind", "turbulence", "none"), default="paper",
                   help="paper-style w1/w2 (default); jet-stream wind with a 1-cos gust; the same plus "
                   "Dryden turbulence (sigma 2 m/s, --seed); or none")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the turbulence (default 0)")
    p.add_argument("--ideal-gyro", action="store_true", help="the controller sees the true pitch rate")
    p.add_argument("--out", default="simulation", help="output folder (default: simulation/)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _wind_disturbance(table, *, turbulence_sigma_m_s: float = 0.0, seed: int = 0):
    """Jet-stream wind + 1-cos gust (+ Dryden turbulence) along the reference trajectory."""
    from lvhinf.vehicle.reference import nominal_normal_wind

    normal = nominal_normal_wind(turbulence_sigma_m_s=turbulence_sigma_m_s, seed=seed, t_end_s=table.span[1])
    return WindDisturbance(table, normal)


def run(args: argparse.Namespace) -> tuple[dict, str]:
    from lvhinf.report.flight_figures import flight_figure
    from lvhinf.vehicle.reference import reference_vehicle

    if (args.campaign is None) != (args.flight is None):
        raise InputError("--campaign and --flight go together (re-fly flight K of a campaign folder)")
    if args.campaign is None and args.controller is None:
        raise InputError("give --controller (a built-in law or a controller file), or --campaign DIR --flight K")
    out = output_dir(args.out)  # checked writable before the work
    if args.campaign is not None:
        return _campaign_flight(args, out)
    table = read_table(args.vehicle) if args.vehicle else reference_vehicle()
    controller, gamma, certificate, label = controller_from(args.controller, table)
    disturbance = {
        "paper": lambda: PaperDisturbance(),
        "wind": lambda: _wind_disturbance(table),
        "turbulence": lambda: _wind_disturbance(table, turbulence_sigma_m_s=2.0, seed=args.seed),
        "none": lambda: None,
    }[args.disturbance]()
    from lvhinf.sim import kernel as _kernel

    if not _kernel.compiled_before() and not args.json:
        print("lvhinf simulate: compiling the simulation kernel (first run only, about 30 s)...", file=sys.stderr)
    t0, t1 = table.span
    if t0 < 0.0 or t0 >= 150.0:
        raise InputError(f"{args.vehicle or 'the vehicle'}: the table spans {t0:g}-{t1:g} s, but flight time counts "
                         "from lift-off (the pitch program and the disturbances start at 0 s): give times from 0 s on")
    config = SimulationConfig(t_start_s=t0, t_end_s=min(t1, 150.0), gyro=not args.ideal_gyro)
    result = simulate(table, controller, disturbance=disturbance, config=config)
    csv_path = result.write_csv(out / f"flight_{label}.csv")
    json_path = result.write_json(out / f"summary_{label}.json")
    what = CONTROLLERS.get(args.controller) or controller.description or f"read from {args.controller}"
    fig = flight_figure(result, out / f"flight_{label}.png", title=textwrap.fill(f"{label} autopilot: {what}", 90))
    summary = result.summary.flight()
    payload = {"controller": label, "controller_file": None if args.controller in LAWS else args.controller,
               "gamma": gamma, "certificate": certificate,
               "disturbance": args.disturbance, "summary": summary,
               "t_start_s": config.t_start_s, "t_end_s": config.t_end_s,
               "histories": str(csv_path), "summary_file": str(json_path), "figure": str(fig)}
    lines = [f"{label.upper() if args.controller in LAWS else label} autopilot, {args.disturbance} disturbance, "
             f"{'ideal' if args.ideal_gyro else 'rate-gyro'} measurement, servo rate limit 25 deg/s, "
             f"flight {config.t_start_s:g}-{config.t_end_s:g} s"
             + ("" if (config.t_start_s, config.t_end_s) == (0.0, 150.0) else " (the table's span)"),
             f"  controller: {controller!r}; {certificate}"]
    lines += [f"  {k:24s} {v if v is None else f'{v:.6g}'}" for k, v in summary.items()]
    if summary["loss_of_control_s"] is not None:
        lines.append(f"  LOST: the pitch error passes 10 deg at t = {summary['loss_of_control_s']:.2f} s")
    if summary["diverged_at_s"] is not None:
        lines.append(f"  the loop DIVERGED at t = {summary['diverged_at_s']:.1f} s (the loop does not stabilise the vehicle)")
    lines += [f"histories: {csv_path}", f"figure: {fig}"]
    return payload, "\n".join(lines)


def _campaign_flight(args, out):
    from lvhinf.report.flight_figures import flight_figure
    from lvhinf.studies.campaign import refly

    if args.controller or args.vehicle or args.disturbance != "paper" or args.ideal_gyro:
        raise InputError("--campaign re-flies the campaign's own flight: --controller, --vehicle, --disturbance and "
                         "--ideal-gyro do not apply")
    spec, params, result = refly(args.campaign, args.flight)
    tag = f"campaign_flight_{args.flight}"
    csv_path = result.write_csv(out / f"{tag}.csv")
    json_path = result.write_json(out / f"summary_{tag}.json")
    fig = flight_figure(result, out / f"{tag}.png", title=textwrap.fill(
        f"flight {args.flight} of the {spec.controller} campaign ({spec.n} flights, seed {spec.seed}): "
        + ", ".join(f"{k} {v:.3g}" for k, v in params.items()), 80))
    summary = result.summary.flight()
    payload = {"campaign": str(args.campaign), "flight": args.flight, "controller": spec.controller,
               "parameters": params, "summary": summary, "histories": str(csv_path), "summary_file": str(json_path),
               "figure": str(fig)}
    lines = [f"flight {args.flight} of the {spec.controller} campaign in {args.campaign} (flown again alone; its "
             "summary is the stored one)"]
    lines += [f"  {k:26s} {v:.6g}" for k, v in params.items()]
    lines += [f"  {k:26s} {v if v is None else f'{v:.6g}'}" for k, v in summary.items()]
    lines += [f"histories: {csv_path}", f"figure: {fig}"]
    return payload, "\n".join(lines)
