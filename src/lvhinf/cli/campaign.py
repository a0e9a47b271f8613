"""``lvhinf campaign``: a Monte Carlo dispersion campaign of one autopilot,
in this process or on Dask; resumable; report, figures, CSV and JSON."""

from __future__ import annotations

import argparse
import json
import sys

from lvhinf.cli._paths import GIMBAL_HELP, gimbal_limit, non_negative_int, number_in, output_dir, positive_int
from lvhinf.cli._physics import add_physics_arguments, physics_options
from lvhinf.cli._program import DESIGNED, PROGRAM_HELP, program_option
from lvhinf.errors import InputError


_confidence = number_in(0.0, 1.0, "a confidence lies in (0, 1), e.g. 0.9", open_interval=True)


def _times(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected flight times separated by commas, e.g. 30,60,90") from None
    if not values or any(not (0.0 <= v <= 150.0) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: flight times lie in [0, 150] s")
    return values


def add_parser(sub) -> None:
    from lvhinf.studies.dispersions import SAMPLINGS
    from lvhinf.studies.laws import CONTROLLER_HELP

    p = sub.add_parser(
        "campaign", help="Monte Carlo dispersion campaign of an autopilot (resumable; in-process or Dask)",
        description="Fly N dispersed flights of a built-in autopilot (aerodynamic, thrust, servo, gyro, "
        "misalignment and wind dispersions; the built-in default or a TOML file), check each against the "
        "requirements, and report the success probability with its Clopper-Pearson lower bound, percentiles, "
        "failure drivers and the worst flights. The run folder keeps one Parquet file per chunk: the same "
        "command again resumes an interrupted run.")
    p.add_argument("--controller", metavar="LAW|FILE", required=True, help=CONTROLLER_HELP)
    p.add_argument("--n", type=positive_int, help="number of flights (a vertex run: all corners, the default)")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the sampling (default 0)")
    p.add_argument("--dispersions", metavar="FILE|NAME",
                   help="dispersion file (TOML), or a built-in set: 'default' (on the coefficients) or 'physical' "
                        "(C_Nα, centres of pressure and gravity, thrust, mass, gimballed fraction, C_mq re-derived "
                        "into coefficients per flight); default: 'default'")
    p.add_argument("--requirements", metavar="FILE", help="requirements file (TOML; default: the built-in set)")
    p.add_argument("--sampling", choices=SAMPLINGS, default="mc", help="Monte Carlo (default), Latin hypercube, "
                   "scrambled Sobol, or the vertices of the ±kσ box")
    p.add_argument("--confidence", type=_confidence, default=0.9, help="confidence of the bounds (default 0.9)")
    p.add_argument("--chunk", type=positive_int, default=256, help="flights per chunk (default 256)")
    p.add_argument("--vehicle", metavar="FILE",
                   help="the vehicle's coefficient table (CSV or JSON, as lvhinf vehicle reads; default: the reference "
                   "vehicle); it needs an altitude column [m] for the jet stream (and V [m/s] for turbulence); the "
                   "flights run over its span (up to 150 s)")
    p.add_argument("--plant", choices=("linear", "nonlinear", "6dof"), default="linear",
                   help="linear: Eq. 11 on the reference vehicle's table (default); nonlinear: its rigid-body "
                   "pitch-plane ascent, the dispersions acting on the physics and the wind on each flight's own "
                   "trajectory (about 15x slower); 6dof: its six-degree-of-freedom flight with the law on pitch and "
                   "yaw and the scheduled roll H∞ design on roll, the wind from any azimuth (default dispersions: "
                   "the built-in '6dof' set; requirements add the yaw angle and the roll rate)")
    add_physics_arguments(p)
    p.add_argument("--gimbal-limit-deg", type=gimbal_limit, metavar="DEG", help=GIMBAL_HELP)
    p.add_argument("--wind-profile", metavar="FILE",
                   help="a measured wind profile (CSV: 'altitude [m],speed [m/s],direction [deg]', direction where "
                   "the wind blows from) in place of the built-in jet stream, scaled and shifted by the wind "
                   "dispersions (linear plant)")
    p.add_argument("--launch-azimuth-deg", type=number_in(-360.0, 360.0, "an azimuth lies in [-360, 360] deg"),
                   default=90.0, metavar="DEG",
                   help="the flight's azimuth, clockwise from north, for --wind-profile (default 90: east)")
    p.add_argument("--program", metavar="NAME|FILE", default="paper", help=PROGRAM_HELP)
    p.add_argument("--wind-above", choices=("zero", "hold"),
                   help="the wind above the profile's top, when the flight climbs above it: none, or the top "
                   "level's (without it such a profile is refused)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive_int, help="start a local Dask cluster of W processes")
    where.add_argument("--scheduler", metavar="ADDRESS", help="connect to a running Dask scheduler")
    p.add_argument("--margin-times", type=_times, metavar="T1,T2,...",
                   help="also the margins (servo + gyro) of each sampled flight's frozen loop at these flight times, "
                   "e.g. 30,60,90 (about 0.1 s per flight and time)")
    p.add_argument("--margin-samples", type=positive_int, default=100,
                   help="how many of the campaign's flights the margins are computed for (default 100)")
    p.add_argument("--bound-flights", type=positive_int, metavar="K",
                   help="also the smallest peak δ any law needs (holding the pitch-error requirement) on the K flights "
                   "with the largest peak δ, and the trade against the pitch error allowed: a linear programme per "
                   "flight, about 1-3 s each (linear plant)")
    p.add_argument("--out", required=True, help="run folder (created; the same folder resumes a run)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _controller(arg: str, table, span) -> tuple[str, str | None, str]:
    """(label, file text or None, note) of ``--controller``: a built-in law or
    a file (the note: its schedule or its design vehicle and span differ)."""
    from pathlib import Path

    from lvhinf.studies.laws import LAWS, controller_file_for

    if arg in LAWS:
        return arg, None, ""
    _, label, note = controller_file_for(arg, table, span=span)  # named errors for a missing or malformed file
    return label, Path(arg).read_text(encoding="utf-8"), note


def run(args: argparse.Namespace) -> tuple[dict, str]:
    from lvhinf.report.campaign_report import summary_lines, to_json, write_campaign_report
    from lvhinf.studies.campaign import CampaignSpec, run_campaign, summarize
    from lvhinf.studies.dispersions import dispersions_from, n_vertices
    from lvhinf.studies.requirements import (DEFAULT_MARGIN_REQUIREMENTS, DEFAULT_REQUIREMENTS,
                                             read_margin_requirements, read_requirements)

    six = args.plant == "6dof"
    dispersions = dispersions_from("6dof" if six and args.dispersions is None else args.dispersions)
    requirements = read_requirements(args.requirements) if args.requirements is not None else DEFAULT_REQUIREMENTS
    if six:
        from lvhinf.studies.requirements import six_dof_requirements

        requirements = six_dof_requirements(requirements)
    # The file's [margins] table is the one the margin verdict checks (as lvhinf tune does).
    margin_requirements = (read_margin_requirements(args.requirements) if args.requirements is not None
                           else DEFAULT_MARGIN_REQUIREMENTS)
    n = args.n
    if n is None:
        if args.sampling != "vertices":
            raise InputError("--n is required (the number of flights), except for --sampling vertices")
        n = n_vertices(dispersions)
    if args.vehicle is not None:
        from pathlib import Path

        from lvhinf.vehicle.io import read_table

        table = read_table(args.vehicle)
        vehicle = {**table.as_dict(), "name": Path(args.vehicle).name}
        t_end = min(150.0, table.span[1])
        span = (max(0.0, table.span[0]), t_end)
    else:
        from lvhinf.vehicle.reference import reference_vehicle

        table, vehicle, t_end, span = reference_vehicle(), None, 150.0, (0.0, 150.0)
    label, doc, note = _controller(args.controller, table, span)
    wind_profile = None
    if args.wind_profile is not None:
        from lvhinf.vehicle.wind_profile import read_wind_profile

        wind_profile = {**read_wind_profile(args.wind_profile).as_dict(), "azimuth_deg": args.launch_azimuth_deg,
                        "above": args.wind_above}
    elif args.wind_above is not None or args.launch_azimuth_deg != 90.0:
        raise InputError("--wind-above and --launch-azimuth-deg go with --wind-profile")
    physics = physics_options(args)
    if args.program in DESIGNED:
        output_dir(args.out)  # checked writable before the program is designed (10-20 s of work)
    program, program_note = program_option(args.program, table=None if args.vehicle is None else table, t_end_s=t_end,
                                           plant=args.plant, wind_profile=wind_profile, physics=physics)[1:]
    spec = CampaignSpec(controller=label, controller_doc=doc, n=n, seed=args.seed, sampling=args.sampling,
                        plant=args.plant, dispersions=dispersions, requirements=requirements,
                        confidence=args.confidence, chunk=args.chunk, vehicle=vehicle, t_end_s=t_end,
                        physics=physics, gimbal_limit_deg=args.gimbal_limit_deg,
                        wind_profile=wind_profile, program=program)
    if program_note and not args.json:
        print(program_note, file=sys.stderr)
    if args.bound_flights is not None:
        if spec.plant != "linear":
            raise InputError(f"--bound-flights: the any-law bound is computed on the linear plant; this campaign "
                             f"flies the {spec.plant} plant")
        if requirements.peak_pitch_error_deg is None or requirements.peak_delta_deg is None:
            raise InputError("--bound-flights needs both a pitch-error and a peak-δ requirement")
        if args.bound_flights > spec.n:
            raise InputError(f"--bound-flights {args.bound_flights}: the campaign has {spec.n} flights")
    if note and not args.json:
        print(note, file=sys.stderr)
    out = output_dir(args.out)
    state = {"saved": 0}

    def saved(k, total):
        state["saved"], state["total"] = k, total

    try:
        result_run = run_campaign(spec, out, workers=args.workers, scheduler=args.scheduler,
                                  progress=not args.json and sys.stderr.isatty(), on_chunk=saved)
    except KeyboardInterrupt:
        stored = sum(1 for _ in (out / "chunks").glob("chunk-*.parquet"))
        total = state.get("total", spec.n_chunks)
        print(f"interrupted: {stored} of {total} chunks saved; run the same command to resume",
              file=sys.stderr)
        raise SystemExit(130) from None
    spec = result_run.spec  # a resumed run keeps its folder's chunk size
    result = summarize(out, spec)
    margins = None
    if args.margin_times:
        from lvhinf.studies.campaign import channel_margin_dispersions

        margins = channel_margin_dispersions(spec, args.margin_times, flights=args.margin_samples,
                                             requirements=margin_requirements)
    bound = None
    if args.bound_flights is not None:
        from lvhinf.studies.feasibility import campaign_bound

        bound = campaign_bound(result, flights=args.bound_flights, progress=_bound_progress(args))
    files = write_campaign_report(result, out, result_run, margins, bound)
    if spec.program is not None:  # the program flown, as --program reads it back
        from lvhinf._files import atomic_write_text

        atomic_write_text(out / "program.json", json.dumps({"program": spec.program}, indent=1))
        files["program_file"] = str(out / "program.json")
    payload = to_json(result, result_run, files, margins, bound)
    if note:
        payload["notes"] = [note]
    lines = summary_lines(result, result_run)
    if bound is not None:
        from lvhinf.report.bound_report import bound_words

        lines.append(f"  any law: {bound_words(bound)}")
    lines += [f"report: {files['report']}", f"summary: {files['summary']}"]
    return payload, "\n".join(lines)


def _bound_progress(args):
    """A tqdm bar over the bound's programmes on a terminal (None otherwise)."""
    if args.json or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    bar = tqdm(total=1, desc="any-law bound", unit="LP", file=sys.stderr, leave=False)

    def tick(done, total):
        bar.total = total
        bar.n = done
        bar.refresh()
        if done >= total:
            bar.close()

    return tick
