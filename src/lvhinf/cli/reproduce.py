"""``lvhinf reproduce``: the whole paper — designs, claims, flights, figures, report."""

from __future__ import annotations

import argparse
import sys
import time

from lvhinf.cli._paths import non_negative_int, output_dir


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
    p.add_argument("--campaign-flights", type=non_negative_int, default=200, metavar="N",
                   help="fly both paper laws through the default dispersion campaign with N flights each "
                   "(default 200, a few seconds; 0 leaves the section out)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run(args: argparse.Namespace) -> tuple[dict, str]:
    from lvhinf.report.reproduction_report import summary_lines, to_json, write_reproduction
    from lvhinf.sim import kernel as _kernel
    from lvhinf.studies import reproduction

    out = output_dir(args.out)
    if args.campaign_flights:  # the campaign's spec is checked before the reproduction's work, not after it
        from lvhinf.studies.campaign import CampaignSpec

        CampaignSpec(controller="ltv", n=args.campaign_flights, seed=0)
    if not _kernel.compiled_before() and not args.json:
        print("lvhinf reproduce: compiling the simulation kernel (first run only, about 30 s)...", file=sys.stderr)
    start = time.perf_counter()
    rep = reproduction.reproduce()
    comparison = None
    if args.compare:
        from lvhinf.studies.comparison import compare_controllers

        comparison = compare_controllers()
    campaigns = {}
    if args.campaign_flights:
        from lvhinf.studies.campaign import CampaignSpec, run_campaign, summarize

        for key in ("lti", "ltv"):
            spec = CampaignSpec(controller=key, n=args.campaign_flights, seed=0)
            run_campaign(spec, out / f"campaign_{key}")
            campaigns[key] = summarize(out / f"campaign_{key}", spec)
    files = write_reproduction(rep, out, comparison, campaigns)
    payload = to_json(rep, files)
    if campaigns:
        from lvhinf.report.campaign_report import to_json as campaign_json

        payload["campaigns"] = {key: campaign_json(r) for key, r in campaigns.items()}
    if comparison is not None:
        from lvhinf.report.compare import comparison_rows

        payload["comparison"] = comparison_rows(comparison)
    payload["elapsed_s"] = time.perf_counter() - start
    lines = summary_lines(rep, files)
    for key, r in campaigns.items():
        lines.insert(-3 if len(lines) > 3 else len(lines), f"  campaign ({r.spec.n} dispersed flights): {key.upper()} "
                     f"{r.flights_failed} failing a requirement, success >= {100 * r.success_lower_bound:.1f} % at "
                     f"{100 * r.spec.confidence:g} % confidence")
    lines.append(f"done in {payload['elapsed_s']:.1f} s")
    return payload, "\n".join(lines)
