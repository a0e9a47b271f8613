"""Render a :class:`~lvhinf.studies.reproduction.Reproduction` as figures
(PNG), tables (CSV), a self-contained Markdown report with the figures linked,
the ``--json`` object and the text summary of ``lvhinf reproduce``.

Nothing here computes a result. Every sentence that states a conclusion is
chosen from a verdict field of the reproduction (if/else on the field, the
numbers inserted), so a different outcome gives a different, true sentence;
the sentence functions are public so that tests can flip the fields.
"""

from __future__ import annotations

import csv
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from lvhinf import __version__
from lvhinf._files import atomic_open, atomic_write_text
from lvhinf.analysis.margins import format_intervals, intervals
from lvhinf.report.flight_figures import (
    comparison_figure,
    flight_figure,
    frozen_stability_figure,
)
from lvhinf.report.margin_figures import flight_margins_figure
from lvhinf.report.vehicle_figures import (
    coefficient_figure,
    disturbance_figure,
    pitch_program_figure,
)
from lvhinf.studies.common import LOSS_OF_CONTROL_DEG, Flight
from lvhinf.studies.reproduction import (
    DETERMINED_RTOL,
    FROZEN_LOOPS,
    WEIGHT_RANK_RTOL,
    WINDOW_S,
    DesignCheck,
    FrozenScan,
    PaperConclusion,
    Reason,
    Reproduction,
)
from lvhinf.vehicle.body import STATE_NAMES
from lvhinf.vehicle.pitch_program import DEFAULT_PROGRAM

__all__ = ["ReportFiles", "write_reproduction", "to_json", "summary_lines", "REPORT_SECTIONS", "COMPARE_SECTION",
           "tables_sentence", "weights_sentence", "gain_sentence", "gamma_sentence", "lti_stability_sentence",
           "flights_sentence", "conclusion_sentence", "stability_claim_sentence", "gamma_ratio_sentence",
           "frozen_sentence", "weight_spread_sentence", "weights_differ_sentence", "optimal_gain_sentence"]

REPORT_SECTIONS = (
    "Summary",
    "1. Vehicle: Tables 1 and 2",
    "2. Weight recovery",
    "3. The paper's claims at its design points",
    "4. Flights",
    "5. Frozen-time stability along the flight",
    "6. Stability margins along the flight",
    "7. Deviations and notes",
    "Files",
)
#: Added by ``lvhinf reproduce`` when it runs the campaigns (``--campaign-flights``, default 200).
CAMPAIGN_SECTION = "9. The paper's laws through a dispersion campaign"
#: Added by ``lvhinf reproduce --compare``.
COMPARE_SECTION = "8. Beyond the paper: five autopilots on the same flights"
_NAMES = ("int_e", "e", "vz")
_LABEL = {"lti": "LTI (Eq. 15)", "ltv": "LTV (Eqs. 12-13)"}
_SHORT = {"lti": "LTI", "ltv": "LTV"}
#: The paper's equations of each design: (X∞, gain).
_EQ = {"lti": ("Eq. 14", "Eq. 15"), "ltv": ("Eq. 12", "Eq. 13")}
_WORST_COLUMNS = (
    ("rigid_pm_deg", "worst rigid PM [deg]"),
    ("gm_increase_db", "worst gain-increase margin [dB]"),
    ("gm_reduction_db", "worst gain-reduction margin [dB]"),
    ("delay_margin_s", "worst delay margin [s]"),
    ("disk_alpha", "worst disk α"),
)


@dataclass(frozen=True)
class ReportFiles:
    figures: list
    tables: list
    report: Path


def _write_csv(path: Path, header, rows) -> Path:
    with atomic_open(path, newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)
    return path


def _g(x, digits: int = 6) -> str:
    return "—" if x is None else f"{x:.{digits}g}"


def _rel(ours, paper) -> str:
    if paper == 0:
        return "—"
    return f"{ours / paper - 1:+.2e}"


def _tol(x: float) -> str:
    """1e-07 -> 1e-7."""
    mantissa, exponent = f"{x:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def _both(items) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _figures(flight: Flight) -> dict:
    """A flight's summary figures as the JSON/CSV mapping (the simulators' names)."""
    return asdict(flight.figures)


def _entries(rep: Reproduction):
    """(design, quantity, entry, paper, ours, half-units) of every printed number."""
    rows = []
    for key, d in rep.designs.items():
        r = d.recovery
        for i in range(3):
            for j in range(i, 3):
                rows.append((key, "X", f"X{i + 1}{j + 1}", r.X_paper[i, j], r.X[i, j], r.X_units[i, j]))
        if r.K_paper is not None:
            for j in range(3):
                rows.append((key, "K", f"K{j + 1}", r.K_paper[0, j], r.K[0, j], r.K_units[0, j]))
    return rows


_SIM_COLUMNS = (
    ("rms_rate_error_deg_s", "RMS pitch-rate error [deg/s]"),
    ("peak_rate_error_deg_s", "peak pitch-rate error [deg/s]"),
    ("peak_pitch_error_deg", "peak pitch error [deg]"),
    ("peak_delta_deg", "peak δ [deg]"),
    ("peak_delta_rate_deg_s", "peak δ̇ [deg/s]"),
    ("time_at_rate_limit_s", "time on the rate limit [s]"),
    ("loss_of_control_s", f"pitch error > {LOSS_OF_CONTROL_DEG:g}° at [s]"),
    ("diverged_at_s", "states blow up at [s]"),
)


def _simulation_rows(rep: Reproduction):
    keys = tuple(k for k, _ in _SIM_COLUMNS)
    rows = []
    for key, f in rep.flights.items():
        for flight, window in ((f.full, f"{f.full.t[0]:g}-{f.full.t[-1]:g} s"),
                               (f.window, f"{WINDOW_S[0]:g}-{WINDOW_S[1]:g} s")):
            s = _figures(flight)
            rows.append([key, window] + [s[k] for k in keys])
    return keys, rows


def _campaign_markdown(campaigns: dict, out: Path, figures: dict) -> str:
    """The section of the paper's laws through a default dispersion campaign;
    every conclusion chosen from the campaigns' fields."""
    from lvhinf.report.campaign_report import envelope_figure

    first = next(iter(campaigns.values()))
    conf = f"{100 * first.spec.confidence:g} %"
    L = [f"## {CAMPAIGN_SECTION}", "",
         f"Both laws flown through the default dispersion campaign of `lvhinf campaign` ({first.spec.n} Monte Carlo "
         f"flights each, seed {first.spec.seed}; {len(first.spec.dispersions.parameters)} dispersed parameters: "
         f"{', '.join(first.spec.dispersions.names)}), against the default requirements.", "",
         "| law | flights failing a requirement | success lower bound | lost control | P99.73 peak pitch error "
         "[deg] | P99.73 peak δ [deg] | strongest driver of the most failed requirement |", "|---|---:|---:|---:|---:|---:|---|"]
    # Percentiles and drivers are over the flights that stayed in control (a lost flight's figures are a blow-up's).
    for key, r in campaigns.items():
        lost = next((x.failures for x in r.requirements if x.name == "loss_of_control"), None)
        d = r.drivers[0] if r.drivers and r.drivers[0].fails else None  # failing requirements' drivers sort first
        pp, pd = r.percentiles["peak_pitch_error_deg"]["p99_73"], r.percentiles["peak_delta_deg"]["p99_73"]
        L.append(f"| {_LABEL[key]} | {r.flights_failed} of {r.flights_completed} | "
                 f"{100 * r.success_lower_bound:.2f} % | {'—' if lost is None else lost} | {_g(pp, 4)} | {_g(pd, 4)} | "
                 + (f"{d.parameter} on {d.metric} (ρ {d.spearman:+.2f})" if d else "—") + " |")
        figures[f"campaign_{key}"] = envelope_figure(r, out / "figures" / f"campaign_envelopes_{key}.png")
    L.append("")
    met = [k for k, r in campaigns.items() if r.target_met]
    if met:
        L.append(f"The 99.73 % target is shown at {conf} confidence for: {', '.join(_LABEL[k] for k in met)}.")
    else:
        L.append(f"Neither law shows the 99.73 % success target at {conf} confidence (with no failure that takes at "
                 f"least {first.runs_needed_no_failure} flights).")
    fewer = min(campaigns, key=lambda k: campaigns[k].flights_failed)
    others = [k for k in campaigns if k != fewer]
    if others and campaigns[fewer].flights_failed < campaigns[others[0]].flights_failed:
        L.append(f"The {_LABEL[fewer]} law fails fewer flights ({campaigns[fewer].flights_failed} against "
                 f"{campaigns[others[0]].flights_failed}).")
    elif others:
        L.append(f"Both laws fail the same number of flights ({campaigns[fewer].flights_failed}).")
    L += ["", "Percentiles and drivers are over the flights that stayed in control (a lost flight's figures are "
          "those of a blow-up); \"—\" where none did.", "",
          *(f"![campaign {k}]({figures[f'campaign_{k}'].relative_to(out)})" for k in campaigns), "",
          "Each campaign's folder (`campaign_lti/`, `campaign_ltv/`) holds its flights, one Parquet file per chunk "
          "(a later run resumes or reuses them); `lvhinf campaign --controller ltv --n 200 --out DIR` writes the "
          "full campaign report, and runs any law with other dispersions, requirements, sampling or on Dask.", ""]
    return "\n".join(L)


def write_reproduction(rep: Reproduction, out: Path, comparison=None, campaigns: dict | None = None) -> ReportFiles:
    out = Path(out)
    fig_dir = out / "figures"
    table = rep.table
    t = np.linspace(*table.span, 3001)
    design_times = sorted(d.time_s for d in rep.designs.values())
    figures = {
        "fig2": coefficient_figure(table, fig_dir / "fig2_coefficients.png"),
        "fig3": pitch_program_figure(DEFAULT_PROGRAM, fig_dir / "fig3_pitch_program.png"),
        "fig4": disturbance_figure(t, rep.disturbance(t), fig_dir / "fig4_disturbances.png"),
        "fig5": flight_figure(rep.flights["lti"].full.result, fig_dir / "fig5_lti.png",
                              title="LTI autopilot (paper Eq. 15) on the reference vehicle (cf. paper Fig. 5)"),
        "fig6": flight_figure(rep.flights["ltv"].full.result, fig_dir / "fig6_ltv.png",
                              title="LTV autopilot (paper Eqs. 12-13) on the reference vehicle (cf. paper Fig. 6)"),
        "compare": comparison_figure({_LABEL[k]: f.full.result for k, f in rep.flights.items()},
                                     fig_dir / "tracking_comparison.png",
                                     title="Tracking errors of the paper's two controllers, same flight"),
        "frozen": frozen_stability_figure(
            rep.frozen["lti"].times,
            {f"{_LABEL[key]} gain": {loop: rep.frozen[key].loop(loop) for loop in FROZEN_LOOPS}
             for key in ("lti", "ltv")},
            fig_dir / "frozen_stability.png", design_times=design_times,
            title="Frozen-time closed-loop stability on the reference vehicle"),
        **{f"margins_{key}": flight_margins_figure(
            fm, fig_dir / f"margins_{key}.png",
            title=f"Margins along the flight, {_LABEL[key]}, servo + gyro, loop broken at the servo command")
           for key, fm in rep.margins.items()},
    }
    tables = _write_tables(rep, out)
    extra = ""
    if comparison is not None:
        from lvhinf.report.compare import gamma_figure, tracking_figure, write_gamma_csv

        figures["compare_tracking"] = tracking_figure(comparison, fig_dir / "compare_tracking.png")
        figures["compare_gamma"] = gamma_figure(comparison, fig_dir / "gamma_along_flight.png")
        tables.append(write_gamma_csv(comparison, out / "gamma_along_flight.csv"))
        extra = _compare_markdown(comparison, figures["compare_tracking"].relative_to(out),
                                  figures["compare_gamma"].relative_to(out))
    if campaigns:
        extra += _campaign_markdown(campaigns, out, figures)
    report = out / "report.md"
    text = _markdown(rep, {k: p.relative_to(out) for k, p in figures.items()}, [p.relative_to(out) for p in tables])
    if extra:
        text = text.replace("## Files\n", extra + "## Files\n")
    atomic_write_text(report, text)
    return ReportFiles(figures=list(figures.values()), tables=tables, report=report)


def _write_tables(rep: Reproduction, out: Path) -> list[Path]:
    tables = [
        _write_csv(out / "coefficients.csv", ["time_s", "coefficient", "paper", "reference_vehicle", "relative_difference"],
                   [[c.time_s, c.name, c.paper, c.ours, c.relative] for c in rep.coefficients]),
        _write_csv(out / "design_entries.csv", ["design", "matrix", "entry", "paper", "lvhinf", "half_units_of_last_digit"],
                   _entries(rep)),
    ]
    rows = []
    for key, d in rep.designs.items():
        r = d.recovery
        for i in range(3):
            for j in range(i, 3):
                rows.append([key, f"Q{i + 1}{j + 1}", r.Q[i, j], r.Q_spread[i, j]])
    tables.append(_write_csv(out / "recovered_weights.csv", ["design", "entry", "Q", "spread_over_rounding_box"], rows))
    rows = []
    for key, d in rep.designs.items():
        rows.append([key, d.time_s, d.gamma, d.paper_stable, max(d.paper_poles.real), d.paper_norm.value,
                     d.design.result.closed_loop_norm.value, d.optimal.result.gamma_lower, d.optimal.result.gamma_opt,
                     d.optimal.result.gamma])
    tables.append(_write_csv(out / "design_claims.csv", [
        "design", "time_s", "gamma_paper", "printed_controller_stable", "printed_max_real_pole",
        "printed_controller_hinf_norm", "redesign_hinf_norm", "gamma_opt_lower", "gamma_opt_upper", "gamma_opt_design"], rows))
    keys, rows = _simulation_rows(rep)
    tables.append(_write_csv(out / "simulations.csv", ["controller", "window"] + list(keys), rows))
    scans = [(key, loop) for key in rep.frozen for loop in FROZEN_LOOPS]
    times = rep.frozen["lti"].times
    tables.append(_write_csv(out / "frozen_stability.csv",
                             ["time_s"] + [f"{k}_{loop.replace(' ', '').replace('+', '_')}_max_real" for k, loop in scans],
                             [[tt] + [rep.frozen[k].loop(loop)[i] for k, loop in scans] for i, tt in enumerate(times)]))
    return tables


def _matrix_md(M, digits: int = 6) -> str:
    rows = np.atleast_2d(M)
    return "<br>".join("[" + ", ".join(f"{v:.{digits}g}" for v in row) + "]" for row in rows)


# -- sentences chosen from the verdicts ---------------------------------------------------------------------


def tables_sentence(rep: Reproduction) -> str:
    x = rep.coefficients_max_relative
    if rep.coefficients_reproduced:
        return f"- **Tables 1-2** are reproduced by the reference vehicle to {x:.1e} (relative)."
    return f"- **Tables 1-2** are NOT reproduced by the reference vehicle: its coefficients differ by up to {x:.1e} (relative)."


def weights_sentence(rep: Reproduction) -> str:
    lti, ltv = rep.designs["lti"], rep.designs["ltv"]
    eigs = (f"{lti.recovery.printed_min_eig:.2g} for {_EQ['lti'][0]}, "
            f"{ltv.recovery.printed_min_eig:.2g} for {_EQ['ltv'][0]}")
    inexact = [d for d in (lti, ltv) if not d.printed_X_exact]
    if len(inexact) == 2:
        first = ("Neither printed X∞ is, as printed, an exact Riccati solution for any positive semidefinite weight "
                 f"(the weight it implies has a negative eigenvalue: {eigs}), ")
    elif not inexact:
        first = ("Both printed X∞ are, as printed, Riccati solutions for a positive semidefinite weight (smallest "
                 f"eigenvalues of the weights they imply: {eigs}), ")
    else:
        first = (f"The printed X∞ of {_EQ[inexact[0].key][0]} is, as printed, an exact Riccati solution for no "
                 f"positive semidefinite weight, the other is for one (smallest eigenvalues of the implied weights: "
                 f"{eigs}), ")
    units = (f"{_EQ['lti'][0]} and {_EQ['lti'][1]} within {lti.recovery.max_units:.2f} half-units, "
             f"{_EQ['ltv'][0]} within {ltv.recovery.max_units:.2f}")
    if lti.recovery.within_rounding and ltv.recovery.within_rounding:
        first += ("but" if inexact else "and") + f" a weight exists whose design rounds to every printed digit: {units}."
    else:
        first += f"and the closest recovered weights do NOT round to every printed digit: {units} (more than 1)."
    ranks = {d.weight_rank for d in (lti, ltv)}
    states = {d.weight_unweighted_state for d in (lti, ltv)}
    definite = all(d.weight_eigenvalues[0] > 0 for d in (lti, ltv))
    if ranks == {2} and len(states) == 1 and definite:
        rank = (f" That weight is positive definite but, to within {_tol(WEIGHT_RANK_RTOL)} of its size, of rank 2: the "
                f"digits leave {states.pop()} essentially unweighted.")
    elif ranks == {3}:
        ratio = min(d.weight_eigenvalues[0] / d.weight_eigenvalues[-1] for d in (lti, ltv))
        rank = f" The recovered weights have full rank (smallest eigenvalue at least {ratio:.2g} of the largest)."
    else:
        rank = " " + " ".join(
            f"The {_SHORT[d.key]} weight has numerical rank {d.weight_rank} (at {_tol(WEIGHT_RANK_RTOL)})"
            + (f", leaving {d.weight_unweighted_state} essentially unweighted." if d.weight_unweighted_state else ".")
            for d in (lti, ltv))
    differ = ("The two designs need different weights" if rep.weights.differ else
              "The two designs can share one weight (they agree within the spread of the printed digits)")
    if not lti.diagonal_within_rounding and not ltv.diagonal_within_rounding:
        diag = (f", with cross terms; the least-squares best *diagonal* weight misses by "
                f"{lti.recovery.diagonal.max_units:.0f} and {ltv.recovery.diagonal.max_units:.0f} half-units.")
    elif lti.diagonal_within_rounding and ltv.diagonal_within_rounding:
        diag = (f"; a *diagonal* weight reproduces the printed digits too ({lti.recovery.diagonal.max_units:.2f} and "
                f"{ltv.recovery.diagonal.max_units:.2f} half-units).")
    else:
        diag = (f"; the best *diagonal* weight misses by {lti.recovery.diagonal.max_units:.1f} (LTI) and "
                f"{ltv.recovery.diagonal.max_units:.1f} (LTV) half-units.")
    return "- **Weights.** The paper does not state the C, D of its Eq. 1. " + first + rank + " " + differ + diag


def gain_sentence(d: DesignCheck) -> str:
    ok = "reproduced" if d.K_within_rounding else "NOT reproduced to the printed digits"
    return (f"- **{_EQ[d.key][1]} {ok}**: K = [{', '.join(f'{v:.5f}' for v in d.design.result.K[0])}] vs the printed "
            f"{_matrix_md(d.recovery.K_paper, 5)}.")


def gamma_sentence(rep: Reproduction) -> str:
    lti, ltv = rep.designs["lti"], rep.designs["ltv"]
    binding = [d for d in (lti, ltv) if d.gamma_binds]
    if not binding:
        head = "**γ does not bind.**"
    elif len(binding) == 2:
        head = "**γ binds.**"
    else:
        head = f"**γ binds for the {_SHORT[binding[0].key]} design only.**"
    caveat = ("; the LTV value is uncertain in its second digit: it is sensitive to the vz weights, which the "
              "printed digits barely determine" if not rep.weights.vz_determined else "")
    text = (f"- {head} At the paper's γ = {lti.gamma:g} (LTI) and {ltv.gamma:g} (LTV) the printed "
            f"controllers achieve ‖T_zw‖∞ = {lti.paper_norm.value:.3f} and {ltv.paper_norm.value:.3f}; the optimal "
            f"γ* is about {lti.optimal.result.gamma_opt:.2f} and {ltv.optimal.result.gamma_opt:.2f} (for the "
            f"recovered weights{caveat}). The paper's γ is about {lti.gamma_ratio:.0f}× and {ltv.gamma_ratio:.0f}× "
            "the optimum.")
    units = f"{lti.lqr_units:.2f} ({_EQ['lti'][0]}) and {ltv.lqr_units:.2f} ({_EQ['ltv'][0]}) half-units"
    if lti.lqr_reproduces and ltv.lqr_reproduces:
        text += (" The printed digits cannot confirm the paper's γ: an LQR design (γ = ∞) with the weight "
                 f"Q + γ⁻²X∞BwBwᵀX∞ reproduces them as well, to {units}.")
    elif not lti.lqr_reproduces and not ltv.lqr_reproduces:
        text += (" The printed digits do tell the paper's γ: an LQR design (γ = ∞) with the weight Q + γ⁻²X∞BwBwᵀX∞ "
                 f"misses them ({units}).")
    else:
        same = next(d for d in (lti, ltv) if d.lqr_reproduces)
        text += (f" An LQR design (γ = ∞) with the weight Q + γ⁻²X∞BwBwᵀX∞ reproduces the {_SHORT[same.key]} digits "
                 f"but not the other's ({units}): only the other design's digits tell its γ.")
    return text


def lti_stability_sentence(rep: Reproduction) -> str:
    cross, scan, f = rep.cross_check("lti"), rep.frozen["lti"], rep.flights["lti"].full.figures
    poles = ", ".join(f"{p.real:.4g}" for p in sorted(cross.poles, key=lambda p: p.real))
    head = ("**The LTI gain does not stabilise the paper's own t = 100 s plant**" if not cross.stable else
            "**The LTI gain stabilises the paper's t = 100 s plant**")
    plant = cross.plant.split(" (")[0]
    text = f"- {head} ({plant}): closed-loop poles {poles}. On the reference vehicle its frozen-time loop is "
    text += (f"unstable over {format_intervals(scan.unstable_s)}" if scan.unstable_s else "stable along the whole flight")
    if f.lost:
        text += f"; in flight the pitch error passes {LOSS_OF_CONTROL_DEG:g}° at t = {_g(f.loss_of_control_s, 4)} s"
        text += (f" and the states blow up at {f.diverged_at_s:.1f} s." if f.diverged_at_s is not None else
                 ", though its states stay bounded.")
    else:
        text += f"; in flight it keeps the vehicle (peak pitch error {f.peak_pitch_error_deg:.2f} deg)."
    return text


def flights_sentence(rep: Reproduction) -> str:
    """The flight figures and which law tracks better over the early window."""
    s_ltv = rep.flights["ltv"].full.figures
    w = {k: f.window.figures for k, f in rep.flights.items()}
    c = rep.conclusion
    tr = c.window
    if c.lti_unstable_from_s is None:
        when = ""
    elif c.window_lti_stable:
        when = ", before the LTI loop loses stability"
    else:
        when = f", although the LTI loop is unstable from {c.lti_unstable_from_s:g} s"
    law = {"lti": "the LTI gain", "ltv": "the LTV law"}
    return (f"- **Flights** (paper-style disturbances, servo rate limit, rate gyro): LTV RMS pitch-rate error "
            f"{s_ltv.rms_rate_error_deg_s:.3f} deg/s, peak {s_ltv.peak_rate_error_deg_s:.3f} deg/s, peak pitch "
            f"error {s_ltv.peak_pitch_error_deg:.2f} deg, peak δ {s_ltv.peak_delta_deg:.2f} deg over the whole "
            f"flight. Over {tr.window_s[0]:g}-{tr.window_s[1]:g} s{when}, {law[tr.better]} tracks better "
            f"({100 * tr.relative_improvement:.0f} % lower RMS pitch-rate error; LTI vs LTV: RMS "
            f"{w['lti'].rms_rate_error_deg_s:.3f} vs {w['ltv'].rms_rate_error_deg_s:.3f} deg/s, peak "
            f"{w['lti'].peak_rate_error_deg_s:.3f} vs {w['ltv'].peak_rate_error_deg_s:.3f} deg/s, peak pitch error "
            f"{w['lti'].peak_pitch_error_deg:.2f} vs {w['ltv'].peak_pitch_error_deg:.2f} deg). "
            + conclusion_sentence(c))


def conclusion_sentence(c: PaperConclusion) -> str:
    """Whether the paper's conclusion holds, and the quantitative reason."""
    quote = "The paper's conclusion (\"LTV tracks well, LTI errors are noticeable\")"
    if c.reason is Reason.LTI_LOST_TRACKS_BETTER_BEFORE:
        if c.lti_unstable_from_s is not None and c.lti_unstable_from_s > c.lti_design_time_s:
            lose = (f"the LTI loop loses stability after its design point (frozen loop unstable from "
                    f"{c.lti_unstable_from_s:g} s, designed at {c.lti_design_time_s:g} s; control lost at "
                    f"{c.lti_lost_s:g} s)")
        else:
            lose = f"the LTI flight is lost (pitch error past {LOSS_OF_CONTROL_DEG:g}° at {c.lti_lost_s:g} s)"
        return f"{quote} holds because {lose}, not because it tracks worse while it is stable."
    if c.reason is Reason.LTI_LOST_TRACKS_WORSE_BEFORE:
        return (f"{quote} holds: the LTV law tracks better over {c.window.window_s[0]:g}-{c.window.window_s[1]:g} s "
                f"as well ({c.window.better_rms_deg_s:.3f} vs {c.window.worse_rms_deg_s:.3f} deg/s RMS), and the LTI "
                f"flight is lost at {c.lti_lost_s:g} s.")
    if c.reason is Reason.LTV_LOST:
        also = " too" if c.lti_lost_s is not None else ""
        return (f"{quote} does not hold here: the LTV flight is lost{also} (pitch error past "
                f"{LOSS_OF_CONTROL_DEG:g}° at {c.ltv_lost_s:g} s).")
    if c.reason is Reason.LTV_TRACKS_BETTER:
        return (f"{quote} holds: both flights keep the vehicle and the LTV law has the lower RMS pitch-rate error "
                f"over the whole flight ({c.ltv_rms_deg_s:.3f} vs {c.lti_rms_deg_s:.3f} deg/s).")
    return (f"{quote} does not hold here: both flights keep the vehicle and the LTI gain has the lower RMS "
            f"pitch-rate error over the whole flight ({c.lti_rms_deg_s:.3f} vs {c.ltv_rms_deg_s:.3f} deg/s).")


def weight_spread_sentence(rep: Reproduction) -> str:
    w = rep.weights
    vz = ("the entries involving vz hardly at all (their spread is at least "
          f"{100 * w.vz_relative_spread:.0f} % of their value; X13, X23, X33 carry one or two significant digits)"
          if not w.vz_determined else f"the entries involving vz to {100 * w.vz_relative_spread:.0f} % at best")
    block = (f"to {100 * w.block_relative_spread:.1f} % or better" if w.block_relative_spread < DETERMINED_RTOL else
             f"only to {100 * w.block_relative_spread:.0f} %")
    return f"It shows what the four printed decimals determine: the (∫e, e) block of the weight {block}, {vz}."


def weights_differ_sentence(rep: Reproduction) -> str:
    w = rep.weights
    if w.differ:
        return (f"The weights differ between the designs beyond that spread ({w.entry} {w.lti:.3g} vs {w.ltv:.3g}, "
                f"{w.separation:.0f}× the combined spread), so the paper re-weighted between them.")
    return (f"The two weights agree within that spread (largest difference at {w.entry}: {w.separation:.2g}× the "
            "combined spread): the printed digits allow one weight for both designs.")


def stability_claim_sentence(rep: Reproduction) -> str:
    """The paper's claim that its LTI model "guarantees the stability of the whole system"."""
    first, cross = rep.frozen["lti"].first_unstable_s, rep.cross_check("lti")
    quote = "The paper's statement that its LTI model \"guarantees the stability of the whole system\""
    at = f"the paper's own t = {cross.time_s:g} s point"
    if first is not None and not cross.stable:
        return f"{quote} holds on the reference vehicle up to about {first:g} s, and not at {at}."
    if first is not None:
        return f"{quote} holds on the reference vehicle up to about {first:g} s; at {at} the gain does stabilise the plant."
    if not cross.stable:
        return f"{quote} holds along the flight of the reference vehicle, but not at {at}."
    return f"{quote} holds along the whole flight of the reference vehicle and at {at}."


def gamma_ratio_sentence(rep: Reproduction) -> str:
    ratios = [rep.designs[k].gamma_ratio for k in ("ltv", "lti")]
    low = min(ratios)
    how = ("more than an order of magnitude above" if low >= 10 else
           "several times" if low >= 2 else "close to")
    return (f"For the recovered weights the paper's γ is {how} the optimum ({ratios[0]:.0f}× for LTV, "
            f"{ratios[1]:.0f}× for LTI).")


def _peak_sentence(rep: Reproduction) -> str:
    ltv, lti = rep.designs["ltv"], rep.designs["lti"]
    slow = (f"{min(ltv.paper_poles.real, key=abs):.3g} and {min(lti.paper_poles.real, key=abs):.3g} 1/s")
    if lti.least_determined_gain == ltv.least_determined_gain:
        i = lti.least_determined_gain
        entry = f"K{i + 1}, on {STATE_NAMES[i]}"
    else:
        entry = f"K{lti.least_determined_gain + 1} (LTI) and K{ltv.least_determined_gain + 1} (LTV)"
    head = (f"The printed controllers' norms peak at ω = {ltv.paper_norm.peak_frequency:.3g} rad/s (LTV) and "
            f"{lti.paper_norm.peak_frequency:.3g} rad/s (LTI)")
    if ltv.peak_at_low_frequency and lti.peak_at_low_frequency:
        return (f"{head}: at low frequency (below every closed-loop pole but the slowest), where the slowest "
                f"closed-loop poles ({slow}) and the least determined gain entry ({entry}) matter most.")
    return (f"{head}: not below all the closed-loop poles but the slowest ({slow} the slowest) for "
            f"{_both(_SHORT[d.key] for d in (ltv, lti) if not d.peak_at_low_frequency)}, so the faster loop "
            "dynamics set the norm there.")


def frozen_sentence(scan: FrozenScan, label: str) -> str:
    """One controller's frozen-time stability along the flight."""
    if not scan.unstable_s:
        return f"- {label}: stable along the whole flight (max Re λ at most {scan.largest_max_real:.3g} 1/s)."
    if scan.slow_drift:
        return (f"- {label}: max Re λ > 0 over {format_intervals(scan.unstable_s)}, never above "
                f"{scan.largest_max_real:.2g} 1/s (a time constant of {scan.time_constant_s:.0f} s, far longer than "
                "the flight: a slow drift, not a divergence).")
    return (f"- {label}: unstable over {format_intervals(scan.unstable_s)} (largest {scan.largest_max_real:.3g} 1/s, "
            f"a time constant of {scan.time_constant_s:.3g} s, within the flight).")


def optimal_gain_sentence(rep: Reproduction) -> str:
    lti, ltv = rep.designs["lti"], rep.designs["ltv"]
    backoff = 100 * lti.optimal.result.backoff
    ratios = f"{lti.optimal_gain_ratio:.1f}× (LTI) and {ltv.optimal_gain_ratio:.1f}× (LTV)"
    head = (f"- The optimal γ designs (section 3) use the recovered weights and a {backoff:.0f} % back-off from the "
            "bracket; ")
    if lti.optimal_gain_ratio > 1 and ltv.optimal_gain_ratio > 1:
        return (head + f"their largest gain entries are {ratios} the printed controllers', so they would need the "
                "servo rate limit checked in flight.")
    return head + f"their largest gain entries are {ratios} the printed controllers'."


def _k3_sentence(rep: Reproduction) -> str:
    d = rep.designs["lti"]
    r = d.recovery
    i = d.least_determined_gain
    vz = STATE_NAMES.index("vz")
    ltv_x33, lti_x33 = rep.designs["ltv"].recovery.X_paper[2, 2], r.X_paper[2, 2]
    head = (f"- The printed X∞ of {_EQ['ltv'][0]} has X33 = {ltv_x33:.4f} and {_EQ['lti'][0]} has X33 = "
            f"{lti_x33:.4f}: the gain's vz entry K{vz + 1} depends on them")
    if i == vz:
        return (head + f", so it is the least determined number ({_EQ['lti'][1]}: {r.K_paper[0, vz]:.4g}; "
                f"reproduced {d.design.result.K[0, vz]:.5f}, {100 * d.gain_relative_difference[vz]:.1f} % off).")
    return (head + f", yet the least determined entry is K{i + 1} ({100 * d.gain_relative_difference[i]:.1f} % off; "
            f"K{vz + 1} {100 * d.gain_relative_difference[vz]:.1f} %).")


def _margins_note(rep: Reproduction) -> str:
    ltv_unstable = "stable" in rep.margins["ltv"].violations
    if not ltv_unstable:
        return "The margins are not drawn where the frozen loop is unstable.\n"
    if rep.frozen["ltv"].slow_drift:
        return ("An unstable interval of the LTV law is its slow drift pole (section 5); the margins there are not "
                "drawn.\n")
    return "The LTV law's unstable intervals are not a slow drift (section 5); the margins there are not drawn.\n"


def _markdown(rep: Reproduction, fig: dict, tables: list) -> str:
    d_lti, d_ltv = rep.designs["lti"], rep.designs["ltv"]
    frozen_lti, frozen_ltv = rep.frozen["lti"], rep.frozen["ltv"]
    cross_lti, cross_ltv = rep.cross_check("lti"), rep.cross_check("ltv")
    L = []
    add = L.append
    add("# Reproduction of Graells & Carrabina, *Robust Design of H∞ Controller for a Launch Vehicle "
        "Autopilot against Disturbances*\n")
    add(f"Produced by `lvhinf reproduce` (lvhinf {__version__}). Every number below was computed by this run; "
        "the paper's numbers are quoted from the paper (A. Graells, F. Carrabina, *Robust Design of H∞ Controller for a Launch Vehicle Autopilot against Disturbances*, Technical University of Madrid). Half-units: differences are counted "
        "in units of 5e-5, half of the fourth decimal in which the paper prints almost every entry, so ≤ 1 means "
        "the value rounds to the printed one (the few entries printed with three decimals, 0.034 and 0.809, are "
        "held to the same, stricter, tolerance).\n")

    add("## Summary\n")
    add(tables_sentence(rep))
    add(weights_sentence(rep))
    add(gain_sentence(d_lti))
    add(gamma_sentence(rep))
    add(lti_stability_sentence(rep))
    add(flights_sentence(rep))
    add("")

    add("## 1. Vehicle: Tables 1 and 2\n")
    add("The reference vehicle (`docs/reference_vehicle.md`) is a physical ascent model calibrated to the two "
        "tabulated points; between and beyond them its coefficients are the model's, not the paper's (the paper "
        "gives Fig. 2 only as a picture).\n")
    add("| t [s] | coefficient | paper | reference vehicle | relative difference |")
    add("|---|---|---|---|---|")
    for c in rep.coefficients:
        add(f"| {c.time_s:g} | {c.name} | {c.paper:g} | {c.ours:.8g} | {c.relative:+.1e} |")
    add("")
    add(f"![Fig. 2]({fig['fig2']})\n")
    add(f"![Fig. 3]({fig['fig3']})\n")
    add(f"![Fig. 4]({fig['fig4']})\n")
    add("Figs. 3 and 4 of the paper are pictures without numbers; the pitch program and the disturbances here "
        "are parameterised look-alikes (`lvhinf.vehicle.pitch_program`, `PaperDisturbance`), not digitised.\n")

    add("## 2. Weight recovery\n")
    add("With z = [C x̂; u] (the paper's assumption Dᵀ[C D] = [0 I]) and Q = CᵀC, a symmetric X implies the weight "
        "Q(X) = -(XA + AᵀX - X(BBᵀ - γ⁻²BwBwᵀ)X); X is the H∞ design for that weight exactly when Q(X) ⪰ 0 and the "
        "closed loop is stable. `recover_weight` searches the X closest to the printed one (largest deviation in "
        "half-units, over X∞ and, for the LTI design, the gain) subject to Q(X) ⪰ 0, then hands Q to the checked "
        "Riccati solver, which must return that X; the agreement below is of the solver's X, not the "
        "optimiser's. The optimum (the smallest largest deviation) is a value that several weights can reach; "
        "the one shipped as `PAPER_WEIGHTS` (the toolkit's default weight) is certified by this run to reach it, "
        "to 1e-3 half-units, and the figures below are of that weight.\n")
    for d in (d_ltv, d_lti):
        r = d.recovery
        add(f"### {d.section}: {_LABEL[d.key]}, t = {d.time_s:g} s ({d.table_name}), γ = {d.gamma:g}\n")
        add(f"- Printed X∞ as it stands: the weight it implies has smallest eigenvalue {r.printed_min_eig:.3g} "
            f"({'< 0: exact for no weight' if not d.printed_X_exact else '≥ 0: exact for that weight'}); its "
            f"relative residual in Eq. 4 with the recovered weight is {r.published_residual:.2g}.")
        add(f"- Recovered: every printed entry within **{r.max_units:.3f} half-units** "
            f"({'reproduced to the printed digit' if r.within_rounding else 'NOT within the printed rounding'}). "
            f"Best diagonal weight: {r.diagonal.max_units:.1f} half-units.")
        add(f"- Recovered weight, rows of C (z = C x̂ on [∫e, e, vz]): {_matrix_md(r.C, 6)}")
        add(f"- ‖T_zw‖∞ of the recovered design: {r.closed_loop_norm.value:.6g} (level sets), γ = {d.gamma:g}.\n")
        add("| entry | paper | lvhinf | relative difference | half-units |")
        add("|---|---|---|---|---|")
        for key, _, name, p, o, u in _entries(rep):
            if key == d.key:
                add(f"| {name} | {p:g} | {o:.6g} | {_rel(o, p)} | {u:.3f} |")
        add("")
        add("| Q entry | recovered | ± spread the printed digits allow |")
        add("|---|---|---|")
        for i in range(3):
            for j in range(i, 3):
                add(f"| Q{i + 1}{j + 1} ({_NAMES[i]}, {_NAMES[j]}) | {r.Q[i, j]:.6g} | {r.Q_spread[i, j]:.2g} |")
        add("")
    add("The spread is a rigorous outer bound of Q(X) over X in the rounding box of the printed X∞ (linear part "
        "plus a bound on the quadratic one). " + weight_spread_sentence(rep) + " " + weights_differ_sentence(rep)
        + " `lvhinf design` uses the LTI weight by default (`--weights ltv` for the other).\n")

    add("## 3. The paper's claims at its design points\n")
    add("| | LTV, t = 100 s | LTI, t = 60 s |")
    add("|---|---|---|")
    add(f"| printed controller | {d_ltv.paper_K_source} | {d_lti.paper_K_source} |")
    add(f"| its gain K (u = -K x̂) | {_matrix_md(d_ltv.paper_K, 5)} | {_matrix_md(d_lti.paper_K, 5)} |")
    add(f"| closed-loop poles (design plant) | {', '.join(f'{p:.4g}' for p in d_ltv.paper_poles)} | "
        f"{', '.join(f'{p:.4g}' for p in d_lti.paper_poles)} |")
    add(f"| stable | {'yes' if d_ltv.paper_stable else 'NO'} | {'yes' if d_lti.paper_stable else 'NO'} |")
    add(f"| γ used by the paper | {d_ltv.gamma:g} | {d_lti.gamma:g} |")
    add(f"| achieved ‖T_zw‖∞ (printed controller, recovered weight) | {d_ltv.paper_norm.value:.6g} | "
        f"{d_lti.paper_norm.value:.6g} |")
    add(f"| ‖T_zw‖∞ of the redesign at the paper's γ (recovered weight) | "
        f"{d_ltv.design.result.closed_loop_norm.value:.6g} | {d_lti.design.result.closed_loop_norm.value:.6g} |")
    add(f"| ‖T_zw‖∞ by frequency sweep (check of the printed controller's) | {d_ltv.paper_norm_swept:.6g} | {d_lti.paper_norm_swept:.6g} |")
    for label, attr in (("optimal γ*: lower bound (proven infeasible)", "gamma_lower"),
                        ("optimal γ*: upper bound (certified)", "gamma_opt")):
        add(f"| {label} | {getattr(d_ltv.optimal.result, attr):.6g} | {getattr(d_lti.optimal.result, attr):.6g} |")
    add(f"| γ left on the table (γ / γ*) | ≈{d_ltv.gamma_ratio:.0f}× | ≈{d_lti.gamma_ratio:.0f}× |")
    add(f"| LQR (γ = ∞) with weight Q + γ⁻²XBwBwᵀX vs the printed X∞ [half-units] | {d_ltv.lqr_units:.2f} | "
        f"{d_lti.lqr_units:.2f} |")
    add(f"| gain of a design at γ* (+{100 * d_lti.optimal.result.backoff:.0f} %) | "
        f"{_matrix_md(d_ltv.optimal.result.K, 4)} | {_matrix_md(d_lti.optimal.result.K, 4)} |")
    add("")
    add(f"Cross-checks on the paper's own tables: the LTI gain on {cross_lti.plant} gives poles "
        f"{', '.join(f'{p:.4g}' for p in cross_lti.poles)} ({'stable' if cross_lti.stable else '**unstable**'}); "
        f"the LTV law B(60 s)ᵀX∞ on {cross_ltv.plant} gives {', '.join(f'{p:.4g}' for p in cross_ltv.poles)} "
        f"({'stable' if cross_ltv.stable else '**unstable**'}). " + stability_claim_sentence(rep) + "\n")
    vz_note = (" The norms and γ* are those of the *recovered* weights: other weights that also round to the printed "
               "digits differ mainly in the vz entries (the spread of section 2), to which the LTV figures are "
               "sensitive, so treat their second digit as uncertain." if not rep.weights.vz_determined else
               " The norms and γ* are those of the *recovered* weights (the printed digits determine them to the "
               "spread of section 2).")
    add(_peak_sentence(rep) + vz_note + " " + gamma_ratio_sentence(rep) + "\n")

    add("## 4. Flights\n")
    full = rep.flights["lti"].full
    add(f"Both controllers fly the reference vehicle {full.t[0]:g}-{full.t[-1]:g} s on the same pitch program with "
        "the paper-style disturbances, the servo 1/(0.1 s + 1) with its 25 deg/s rate limit and the rate gyro in "
        "the loop (RK4 at 2 ms). The second window repeats the flight up to the LTI design point.\n")
    keys, rows = _simulation_rows(rep)
    add("| controller | window | " + " | ".join(label for _, label in _SIM_COLUMNS) + " |")
    add("|" + "---|" * (len(keys) + 2))
    for row in rows:
        diverged = row[-1] is not None
        cells = [("diverged" if diverged and k not in ("loss_of_control_s", "diverged_at_s") else _g(v, 4))
                 for k, v in zip(keys, row[2:], strict=True)]
        add(f"| {_LABEL[row[0]]} | {row[1]} | " + " | ".join(cells) + " |")
    add("")
    add(f"A flight counts as lost when its pitch error first exceeds {LOSS_OF_CONTROL_DEG:g}°; the simulator "
        "stops it when its states blow up, later. The figures of a diverged flight are meaningless after the loss "
        "and are not tabulated (the CSV keeps them). There is no servo position limit in the paper, so none is "
        "flown here.\n")
    add(f"![Fig. 5]({fig['fig5']})\n")
    add(f"![Fig. 6]({fig['fig6']})\n")
    add(f"![comparison]({fig['compare']})\n")

    add("## 5. Frozen-time stability along the flight\n")
    add(f"Largest real part of the closed-loop eigenvalues with each printed controller, every "
        f"{frozen_lti.times[1] - frozen_lti.times[0]:g} s, on the design model (A - BK) and on the loop with "
        "the servo's linear part and the rate gyro (`lvhinf.control.frozen_closed_loop`).\n")
    add(frozen_sentence(frozen_lti, "LTI gain"))
    add(frozen_sentence(frozen_ltv, "LTV law"))
    add("- Frozen-time stability is neither necessary nor sufficient for a time-varying loop; the flights of "
        "section 4 are the time-varying answer.\n")
    add(f"![frozen]({fig['frozen']})\n")

    add("## 6. Stability margins along the flight\n")
    req = rep.margins["lti"].requirements
    add("The loop broken at the servo command, with the servo's linear part and the rate gyro, every "
        f"{rep.margins['lti'].times[1] - rep.margins['lti'].times[0]:g} s (`lvhinf margins --controller lti|ltv "
        "--servo --gyro --times 0:150:1` for any grid). Requirements: |aero GM| ≥ "
        f"{req.aero_gm_db:g} dB, rigid GM ≥ {req.rigid_gm_db:g} dB, rigid PM ≥ {req.rigid_pm_deg:g}°; each crossing "
        "is checked by the closed-loop poles of the loop scaled (or rotated) by its margin. The paper reports no "
        "margins.\n")
    add("| controller | " + " | ".join(label for _, label in _WORST_COLUMNS) + " | requirement violations |")
    add("|" + "---|" * (len(_WORST_COLUMNS) + 2))
    for key, fm in rep.margins.items():
        worst = rep.worst_margins[key]
        viol = "; ".join(f"{fm.requirements.describe(k)}: {format_intervals(v)}" for k, v in fm.violations.items()) or "none"
        add(f"| {_LABEL[key]} | " + " | ".join(_g(getattr(worst, name).value, 4) for name, _ in _WORST_COLUMNS)
            + f" | {viol} |")
    add("")
    add("Worst values are over the times where the frozen loop is stable, and over every crossing (the "
        "aerodynamic and rigid-body margins of the figures are the ones below and above the control crossover); "
        "for a gain-reduction margin (negative dB) the worst is the one allowing the smallest reduction. "
        + _margins_note(rep))
    for key in rep.margins:
        add(f"![margins {key}]({fig[f'margins_{key}']})\n")

    add("## 7. Deviations and notes\n")
    add("- The paper's text says Fig. 5 shows the LTV and Fig. 6 the LTI results; its captions say the opposite. "
        "Here Fig. 5 is LTI and Fig. 6 LTV, as in the captions.")
    add("- The paper's Zθ is identical at 60 s and 100 s (-6.4939); the reference vehicle keeps it constant "
        "(`gravity=\"paper\"`).")
    add("- The reference vehicle stages at 112 s: Zδ and Mδ jump there (Fig. 2) and so do the frozen-time "
        "eigenvalues and margins. The paper's Fig. 2 shows no staging; its flight may end before it.")
    add("- The paper's Table 1 / Table 2 coefficients are used for the designs (as the paper does); the flights use "
        "the reference vehicle, which equals them at 60 s and 100 s.")
    add(_k3_sentence(rep))
    add(optimal_gain_sentence(rep))
    add("- Timings of this run: " + ", ".join(f"{k} {v:.2f} s" for k, v in rep.timings_s.items()) + ".\n")

    add("## Files\n")
    add("Tables (CSV): " + ", ".join(f"[{p}]({p})" for p in tables) + ".")
    add("Figures (PNG): " + ", ".join(f"[{p}]({p})" for p in fig.values()) + ".\n")
    return "\n".join(L) + "\n"


def _compare_markdown(c, tracking_fig, gamma_fig) -> str:
    from lvhinf.report.compare import (
        LABELS,
        METRICS,
        SCENARIOS,
        comparison_rows,
        notes,
        verdict_text,
    )

    L = [f"## {COMPARE_SECTION}\n",
         "The designs a robust-control engineer would compare the paper's with (`lvhinf compare`): a gain-scheduled "
         "H∞ state feedback (optimal designs every 2 s, interpolated linearly, checked in between), the "
         "finite-horizon time-varying H∞ state feedback from the Riccati differential equation, and an LTI H∞ "
         "output-feedback autopilot designed at 60 s that sees only the gyro rate error and a noisy vz. Same "
         "vehicle, servo, gyro and program as section 4; worst PM over the times where the frozen loop (servo + "
         "gyro) is stable; max ‖T_zw‖∞ over the flight on the design model (∞: unstable at some time).\n"]
    L.append("| controller | scenario | " + " | ".join(label for _, label in METRICS) + " | worst PM [deg] | max ‖T_zw‖∞ |")
    L.append("|" + "---|" * (len(METRICS) + 4))
    for r in comparison_rows(c):
        diverged = r["diverged_at_s"] is not None
        cells = ["diverged" if diverged and m != "diverged_at_s" else _g(r[m], 4) for m, _ in METRICS]
        L.append(f"| {LABELS[r['controller']]} | {SCENARIOS[r['scenario']]} | " + " | ".join(cells)
                 + f" | {_g(r['worst_rigid_pm_deg'], 3)} | {_g(r['max_frozen_hinf_norm'], 3)} |")
    L.append("")
    L += [f"- {LABELS[k]}: {v}." for k, v in notes(c).items()]
    L.append(f"- {verdict_text(c.verdict)}\n")
    L.append(f"![tracking]({tracking_fig})\n")
    L.append(f"![gamma]({gamma_fig})\n")
    return "\n".join(L) + "\n"


def summary_lines(rep: Reproduction, files: ReportFiles) -> list[str]:
    """The text summary ``lvhinf reproduce`` prints (without the timing line)."""
    d_lti, d_ltv = rep.designs["lti"], rep.designs["ltv"]
    s_lti, s_ltv = rep.flights["lti"].full.figures, rep.flights["ltv"].full.figures
    digits = ("every digit reproduced" if d_lti.recovery.within_rounding and d_ltv.recovery.within_rounding
              else "NOT every digit reproduced")
    cross, scan = rep.cross_check("lti"), rep.frozen["lti"]
    if s_lti.lost:
        blow = (f", states blow up at {s_lti.diverged_at_s:.1f} s" if s_lti.diverged_at_s is not None else
                ", states stay bounded")
        why = []
        if scan.first_unstable_s is not None:
            why.append(f"does not stabilise the vehicle after {scan.first_unstable_s:g} s")
        if not cross.stable:
            why.append(f"nor the paper's own {cross.plant.split(' (')[0]} plant" if why else
                       f"does not stabilise the paper's own {cross.plant.split(' (')[0]} plant")
        reason = f" (the {_EQ['lti'][1]} gain {', '.join(why)})" if why else ""
        lti_line = (f"LOST: pitch error > {LOSS_OF_CONTROL_DEG:g} deg at t = {s_lti.loss_of_control_s:g} s"
                    f"{blow}{reason}")
    else:
        lti_line = f"RMS rate error {s_lti.rms_rate_error_deg_s:.3f} deg/s (vehicle kept)"
    holds = "holds" if rep.conclusion.holds else "does NOT hold"
    return [
        "Reproduction of Graells & Carrabina (H∞ launch-vehicle autopilot)",
        f"  weights recovered: {_EQ['lti'][0]}-{_EQ['lti'][1].split()[-1]} within {d_lti.recovery.max_units:.2f}, "
        f"{_EQ['ltv'][0]} within {d_ltv.recovery.max_units:.2f} half-units (5e-5, half the printed fourth decimal; "
        f"{digits})",
        f"  K at t = {d_lti.time_s:g} s, gamma {d_lti.gamma:g}: {', '.join(f'{v:.5f}' for v in d_lti.design.result.K[0])}  "
        f"(paper {_EQ['lti'][1]}: {', '.join(f'{v:.4f}' for v in d_lti.recovery.K_paper[0])})",
        f"  achieved ||T_zw||inf of the printed controllers: LTI {d_lti.paper_norm.value:.4f} (gamma {d_lti.gamma:g}), "
        f"LTV {d_ltv.paper_norm.value:.4f} (gamma {d_ltv.gamma:g}); optimal gamma* {d_lti.optimal.result.gamma_opt:.4f} / "
        f"{d_ltv.optimal.result.gamma_opt:.4f}",
        f"  LTV flight: RMS rate error {s_ltv.rms_rate_error_deg_s:.3f} deg/s, peak "
        f"{s_ltv.peak_rate_error_deg_s:.3f} deg/s, peak pitch error {s_ltv.peak_pitch_error_deg:.2f} deg, "
        f"peak delta {s_ltv.peak_delta_deg:.2f} deg",
        "  margins along the flight (servo + gyro): " + "; ".join(
            f"{k.upper()} " + (", ".join(f"{fm.requirements.describe(name)} {format_intervals(iv)}"
                                         for name, iv in fm.violations.items()) or "all requirements met")
            for k, fm in rep.margins.items()),
        f"  LTI flight: {lti_line}",
        f"  the paper's conclusion (LTV tracks well, LTI errors noticeable) {holds}: {rep.conclusion.reason.value}",
        f"report: {files.report}",
        f"figures: {len(files.figures)} PNG, tables: {len(files.tables)} CSV in {files.report.parent}",
    ]


def to_json(rep: Reproduction, files: ReportFiles) -> dict:
    """The ``lvhinf reproduce --json`` object."""
    designs = {}
    for key, d in rep.designs.items():
        r, res, opt = d.recovery, d.design.result, d.optimal.result
        designs[key] = {
            "time_s": d.time_s,
            "gamma": res.gamma,
            "X": res.X.tolist(),
            "K": res.K.tolist(),
            "paper": {"X": r.X_paper.tolist(), **({"K": r.K_paper.tolist()} if r.K_paper is not None else {}),
                      "gamma": d.gamma, "controller_K": d.paper_K.tolist(),
                      "closed_loop_poles": [[p.real, p.imag] for p in d.paper_poles],
                      "stable": d.paper_stable, "closed_loop_hinf_norm": d.paper_norm.value},
            "gamma_opt": opt.gamma_opt,
            "gamma_opt_lower": opt.gamma_lower,
            "closed_loop_hinf_norm": res.closed_loop_norm.value,
            "weights": d.weights.as_dict(),
            "max_half_units": r.max_units,
            "within_rounding": r.within_rounding,
            "printed_X_implied_weight_min_eig": r.printed_min_eig,
            "published_X_residual": r.published_residual,
            "diagonal_weight_max_half_units": r.diagonal.max_units,
        }
    simulations = {key: {**_figures(f.full), "window": {"t_s": list(WINDOW_S), **_figures(f.window)}}
                   for key, f in rep.flights.items()}
    margins = {key: {"times_s": fm.times.tolist(), "violations": {k: [list(iv) for iv in v] for k, v in fm.violations.items()},
                     **{name: fm.series(name).tolist() for name in ("rigid_pm_deg", "rigid_gm_db", "aero_gm_db",
                                                                     "delay_margin_s", "disk_alpha")},
                     "stable": fm.stable.tolist()}
               for key, fm in rep.margins.items()}
    c = rep.conclusion
    return {
        "designs": designs,
        "simulations": simulations,
        "margins": margins,
        "frozen_unstable_intervals_s": {
            f"{k}:{loop}": intervals(scan.times, scan.loop(loop) > 0) for k, scan in rep.frozen.items()
            for loop in FROZEN_LOOPS
        },
        "cross_checks": [{"controller": x.controller, "plant": x.plant, "stable": x.stable,
                          "closed_loop_poles": [[p.real, p.imag] for p in x.poles]} for x in rep.cross_checks],
        "verdicts": {
            "paper_conclusion_holds": c.holds, "paper_conclusion_reason": c.reason.name,
            "window_better_tracking": c.window.better, "window_rms_improvement": c.window.relative_improvement,
            "loss_of_control_s": {"lti": c.lti_lost_s, "ltv": c.ltv_lost_s},
            "worst_rigid_pm_deg": {k: w.rigid_pm_deg.value for k, w in rep.worst_margins.items()},
            "gamma_binds": {k: d.gamma_binds for k, d in rep.designs.items()},
        },
        "figures": [str(p) for p in files.figures],
        "tables": [str(p) for p in files.tables],
        "report": str(files.report),
        "timings_s": rep.timings_s,
    }
