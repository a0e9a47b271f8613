"""``lvhinf simulate``: one closed-loop flight, its histories, figure and summary."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


from lvhinf.cli._paths import non_negative_int, number_in, output_dir
from lvhinf.cli._physics import add_physics_arguments, physics_options, physics_words
from lvhinf.errors import InputError

from lvhinf.sim import SimulationConfig, simulate
from lvhinf.studies.laws import CONTROLLER_HELP, LAWS, controller_from
from lvhinf.studies.flights import linear_disturbance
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
    p.add_argument("--disturbance", choices=("paper", "wind", "turbulence", "none"), default=None,
                   help="paper-style w1/w2 (the default, except --plant 6dof: wind); jet-stream wind with a 1-cos "
                   "gust; the same plus Dryden turbulence (sigma 2 m/s, --seed; linear and nonlinear plants); or "
                   "none")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the turbulence (default 0)")
    p.add_argument("--ideal-gyro", action="store_true", help="the controller sees the true pitch rate")
    p.add_argument("--plant", choices=("linear", "nonlinear", "6dof"), default="linear",
                   help="linear: paper Eq. 11 on the coefficient table (default); nonlinear: the reference "
                   "vehicle's rigid-body pitch-plane ascent (lvhinf.vehicle.nonlinear), also compared with the "
                   "linear flight; 6dof: its six-degree-of-freedom ascent with the pitch, yaw (the same law on the "
                   "yaw channel) and roll (scheduled H∞) autopilots and a crosswind (lvhinf.sim.six_dof)")
    p.add_argument("--wind-azimuth-deg", type=number_in(-360.0, 360.0, "the wind azimuth lies in [-360, 360] deg"),
                   default=None, metavar="CHI",
                   help="--plant 6dof: the horizontal direction the wind blows towards, from downrange (90, the "
                   "default: a crosswind towards +Y; 0: along downrange)")
    p.add_argument("--roll-misalignment-deg", type=number_in(-5.0, 5.0, "the misalignment lies in [-5, 5] deg"),
                   default=None, metavar="DEG",
                   help="--plant 6dof: differential misalignment of the two nozzles, the roll torque the roll "
                   "autopilot holds (default 0.1 deg)")
    p.add_argument("--wind-direction-deg", type=number_in(-360.0, 360.0, "the wind direction lies in [-360, 360] deg"),
                   default=0.0, metavar="PSI",
                   help="nonlinear plant: the direction the wind blows towards, above the downrange horizontal "
                   "(0: along downrange, the linear model's wind; 180: head wind)")
    add_physics_arguments(p)
    p.add_argument("--out", default="simulation", help="output folder (default: simulation/)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run(args: argparse.Namespace) -> tuple[dict, str]:
    if (args.campaign is None) != (args.flight is None):
        raise InputError("--campaign and --flight go together (re-fly flight K of a campaign folder)")
    if args.campaign is None and args.controller is None:
        raise InputError("give --controller (a built-in law or a controller file), or --campaign DIR --flight K")
    six = args.plant == "6dof"
    given = [k for k, v in (("--wind-azimuth-deg", args.wind_azimuth_deg),
                            ("--roll-misalignment-deg", args.roll_misalignment_deg)) if v is not None]
    if not six and given:
        raise InputError(f"{', '.join(given)}: only with --plant 6dof")
    args.physics = physics_options(args)  # refused by name before any work
    args.wind_azimuth_deg = 90.0 if args.wind_azimuth_deg is None else args.wind_azimuth_deg
    args.roll_misalignment_deg = 0.1 if args.roll_misalignment_deg is None else args.roll_misalignment_deg
    if args.disturbance is None:
        args.disturbance = "wind" if six else "paper"
    out = output_dir(args.out)  # checked writable before the work
    from lvhinf._files import staged_outputs

    # A flight's histories, summary and figure appear together or not at all.
    with staged_outputs(out) as stage:
        payload, text = _flight(args, stage)
    payload = {k: (str(out / Path(v).name) if isinstance(v, str) and v.startswith(str(stage)) else v)
               for k, v in payload.items()}
    return payload, text.replace(str(stage), str(out))


def _flight(args, out):
    from lvhinf.report._common import wrap_title
    from lvhinf.report.flight_figures import flight_figure
    from lvhinf.vehicle.reference import reference_vehicle

    six = args.plant == "6dof"
    if args.campaign is not None:
        return _campaign_flight(args, out)
    if six:
        return _six_dof_flight(args, out)
    if args.plant == "nonlinear":
        return _nonlinear_flight(args, out)
    if args.wind_direction_deg != 0.0:
        raise InputError("--wind-direction-deg is the nonlinear plant's (--plant nonlinear); the linear model's "
                         "wind is the normal component along the nominal trajectory")
    table = read_table(args.vehicle) if args.vehicle else reference_vehicle()
    controller, gamma, certificate, label = controller_from(args.controller, table)
    disturbance = linear_disturbance(table, args.disturbance, seed=args.seed)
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
    fig = flight_figure(result, out / f"flight_{label}.png", title=wrap_title(f"{label} autopilot: {what}", 90))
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
    lines += _outcome_lines(summary, "the pitch error passes",
                            "the loop DIVERGED at t = {:.1f} s (the loop does not stabilise the vehicle)")
    lines += [f"histories: {csv_path}", f"figure: {fig}"]
    return payload, "\n".join(lines)


def physics_vehicle(args):
    """The reference vehicle's physics with the command line's options."""
    from lvhinf.vehicle.nonlinear import NonlinearVehicle

    return NonlinearVehicle(**(args.physics or {}))


def _physics_payload(vehicle) -> dict:
    return {"variable_mass": vehicle.variable_mass, "earth": vehicle.earth,
            "latitude_deg": vehicle.latitude_deg if vehicle.earth == "rotating" else None,
            "azimuth_deg": vehicle.azimuth_deg if vehicle.earth == "rotating" else None}


def _outcome_lines(summary: dict, lost: str, diverged: str) -> list[str]:
    """The LOST and DIVERGED lines of a flight's summary (none if neither happened)."""
    out = []
    if summary["loss_of_control_s"] is not None:
        out.append(f"  LOST: {lost} 10 deg at t = {summary['loss_of_control_s']:.2f} s")
    if summary["diverged_at_s"] is not None:
        out.append("  " + diverged.format(summary["diverged_at_s"]))
    return out


def _campaign_flight(args, out):
    from lvhinf.report._common import wrap_title
    from lvhinf.report.flight_figures import flight_figure
    from lvhinf.studies.campaign import refly

    if args.controller or args.vehicle or args.disturbance != "paper" or args.ideal_gyro or args.plant != "linear":
        raise InputError("--campaign re-flies the campaign's own flight: --controller, --vehicle, --disturbance, "
                         "--plant and --ideal-gyro do not apply")
    spec, params, result = refly(args.campaign, args.flight)
    tag = f"campaign_flight_{args.flight}"
    csv_path = result.write_csv(out / f"{tag}.csv")
    json_path = result.write_json(out / f"summary_{tag}.json")
    fig = flight_figure(result, out / f"{tag}.png", title=wrap_title(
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


def _nonlinear_flight(args, out):
    """The flight on the nonlinear pitch-plane plant, and the same controller,
    disturbance and wind on the linear Eq. 11 model beside it."""
    from lvhinf.report.nonlinear_figures import nonlinear_flight_figure
    from lvhinf.studies.flights import nonlinear_comparison

    if args.vehicle:
        raise InputError("--plant nonlinear flies the reference vehicle's physics (thrust, mass, aerodynamics, "
                         "atmosphere); a coefficient table has no physics to fly: drop --vehicle")
    vehicle = physics_vehicle(args)
    table = vehicle.table
    controller, gamma, certificate, label = controller_from(args.controller, table)
    flown = nonlinear_comparison(vehicle, controller, args.disturbance, direction_deg=args.wind_direction_deg,
                                 seed=args.seed, ideal_gyro=args.ideal_gyro)
    result, linear, wind = flown.result, flown.linear, flown.wind
    config = result.config
    csv_path = result.write_csv(out / f"flight_{label}_nonlinear.csv")
    json_path = result.write_json(out / f"summary_{label}_nonlinear.json")
    fig = nonlinear_flight_figure(result, linear, out / f"flight_{label}_nonlinear.png",
                                  title=f"{label} autopilot on the nonlinear vehicle, {args.disturbance} disturbance"
                                  + (f"; {physics_words(vehicle)}" if physics_words(vehicle) else ""))
    summary = result.summary.flight()
    difference = flown.difference
    payload = {"controller": label, "plant": "nonlinear", "controller_file": None if args.controller in LAWS
               else args.controller, "gamma": gamma, "certificate": certificate, "disturbance": args.disturbance,
               "wind_direction_deg": args.wind_direction_deg if wind is not None else None,
               "physics": _physics_payload(vehicle),
               "summary": summary, "linear_summary": linear.summary.flight(), "against_linear": difference,
               "t_start_s": config.t_start_s, "t_end_s": config.t_end_s,
               "histories": str(csv_path), "summary_file": str(json_path), "figure": str(fig)}
    lines = [f"{label} autopilot on the NONLINEAR pitch-plane vehicle, {args.disturbance} disturbance"
             + (f" (wind towards {args.wind_direction_deg:g} deg)" if wind is not None else "")
             + f", {'ideal' if args.ideal_gyro else 'rate-gyro'} measurement, servo rate limit 25 deg/s",
             f"  physics: {physics_words(vehicle) or 'rigid body, flat non-rotating Earth (the default)'}",
             f"  controller: {controller!r}; {certificate}",
             f"  {'figure':26s} {'nonlinear':>12s} {'linear Eq. 11':>14s}"]
    lin = linear.summary.flight()
    for k, v in summary.items():
        w = lin.get(k)
        lines.append(f"  {k:26s} {'-' if v is None else f'{v:.6g}':>12s} {'-' if w is None else f'{w:.6g}':>14s}")
    if difference is None:
        which = "the linear flight" if lin["diverged_at_s"] is not None else "the nonlinear flight"
        at = lin["diverged_at_s"] if lin["diverged_at_s"] is not None else summary["diverged_at_s"]
        payload["against_linear"] = {k: None for k in ("e", "int_e", "delta")}
        lines.append(f"  against the linear flight: no comparison, {which} diverged at {at:.1f} s")
    else:
        lines.append("  against the linear flight (max |difference| / max |linear|): "
                     + ", ".join(f"{k} {v:.3g}" for k, v in difference.items()))
    lines.append("  (the pitch program is not a zero-lift turn: the nonlinear vehicle flies at the trim angle of "
                 "attack that turns its velocity, and its speed and altitude respond; Eq. 11 drops those couplings)")
    lines += _outcome_lines(summary, "the pitch error passes",
                            "the flight DIVERGED (or reached the ground) at t = {:.1f} s")
    lines += [f"histories: {csv_path}", f"figure: {fig}"]
    return payload, "\n".join(lines)


def _six_dof_flight(args, out):
    """The 6-DOF flight: the law on pitch and (the vehicle being axisymmetric)
    on yaw, the scheduled roll H∞ design on roll, a crosswind."""
    from lvhinf._files import atomic_write_text, json_safe
    from lvhinf.control.channels import yaw_table
    from lvhinf.report.six_dof_figures import six_dof_figure
    from lvhinf.studies.flights import six_dof_flight, six_dof_laws

    if args.vehicle:
        raise InputError("--plant 6dof flies the reference vehicle's physics; a coefficient table has no physics to "
                         "fly: drop --vehicle")
    if args.wind_direction_deg != 0.0:
        raise InputError("--wind-direction-deg is the pitch-plane wind of --plant nonlinear; the 6-DOF wind's "
                         "direction is --wind-azimuth-deg")
    vehicle = physics_vehicle(args)
    table = vehicle.table
    pitch, gamma, certificate, label = controller_from(args.controller, table)
    yaw, _, _, _ = controller_from(args.controller, yaw_table(table))
    laws = six_dof_laws(pitch, table, yaw=yaw)
    result, wind = six_dof_flight(vehicle, laws, args.disturbance, azimuth_deg=args.wind_azimuth_deg,
                                  roll_misalignment_deg=args.roll_misalignment_deg, ideal_gyro=args.ideal_gyro)
    names = list(result.histories)
    from lvhinf.sim.six_dof import SIX_DOF_UNITS

    lines_csv = [",".join(["time [s]"] + [f"{n} [{SIX_DOF_UNITS.get(n, '?')}]" for n in names])]
    for k, t in enumerate(result.t):
        lines_csv.append(",".join([f"{t:.6f}"] + [repr(float(result.histories[n][k])) for n in names]))
    csv_path = atomic_write_text(out / f"flight_{label}_6dof.csv", "\n".join(lines_csv) + "\n")
    summary = result.summary()
    json_path = atomic_write_text(out / f"summary_{label}_6dof.json",
                                  json.dumps(json_safe(summary), indent=1, allow_nan=False))
    fig = six_dof_figure(result, out / f"flight_{label}_6dof.png",
                         title=f"{label} autopilot (pitch and yaw) and the roll H∞ schedule on the 6-DOF vehicle"
                         + (f"; {physics_words(vehicle)}" if physics_words(vehicle) else ""))
    payload = {"controller": label, "plant": "6dof", "gamma": gamma, "certificate": certificate,
               "roll_controller": laws[2].description, "disturbance": args.disturbance,
               "wind_azimuth_deg": None if wind is None else args.wind_azimuth_deg,
               "roll_misalignment_deg": args.roll_misalignment_deg, "physics": _physics_payload(vehicle),
               "summary": summary, "histories": str(csv_path),
               "summary_file": str(json_path), "figure": str(fig)}
    text = [f"{label} autopilot on pitch and yaw, {laws[2].description} on roll: 6-DOF reference vehicle, "
            f"{args.disturbance} disturbance"
            + ("" if wind is None else f" (wind towards azimuth {args.wind_azimuth_deg:g} deg)")
            + f", roll misalignment {args.roll_misalignment_deg:g} deg",
            f"  physics: {physics_words(vehicle) or 'rigid body, flat non-rotating Earth (the default)'}"]
    text += [f"  {k:30s} {'-' if v is None else f'{v:.6g}'}" for k, v in summary.items()]
    text += _outcome_lines(summary, "the pitch error or the yaw angle passes",
                           "the flight DIVERGED (or reached the ground) at t = {:.1f} s")
    text += [f"histories: {csv_path}", f"figure: {fig}"]
    return payload, "\n".join(text)
