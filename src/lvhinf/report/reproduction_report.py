"""Write a :class:`~lvhinf.report.reproduction.Reproduction` as figures (PNG),
tables (CSV) and a self-contained Markdown report with the figures linked."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lvhinf import __version__
from lvhinf.analysis.margins import format_intervals, intervals
from lvhinf.report.flight_figures import comparison_figure, flight_figure, frozen_stability_figure
from lvhinf.report.margin_figures import flight_margins_figure
from lvhinf.report.reproduction import LOSS_OF_CONTROL_DEG, WINDOW_S, Reproduction
from lvhinf.report.vehicle_figures import coefficient_figure, disturbance_figure, pitch_program_figure
from lvhinf.vehicle.pitch_program import DEFAULT_PROGRAM

__all__ = ["ReportFiles", "write_reproduction", "to_json", "REPORT_SECTIONS", "COMPARE_SECTION"]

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
#: Added by ``lvhinf reproduce --compare``.
COMPARE_SECTION = "8. Beyond the paper: five autopilots on the same flights"
_NAMES = ("int_e", "e", "vz")
_LABEL = {"lti": "LTI (Eq. 15)", "ltv": "LTV (Eqs. 12-13)"}


@dataclass(frozen=True)
class ReportFiles:
    figures: list
    tables: list
    report: Path


def _write_csv(path: Path, header, rows) -> Path:
    with path.open("w", newline="") as handle:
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
    ("loss_of_control_s", "pitch error > 10° at [s]"),
    ("diverged_at_s", "states blow up at [s]"),
)


def _simulation_rows(rep: Reproduction):
    keys = tuple(k for k, _ in _SIM_COLUMNS)
    rows = []
    for key, f in rep.flights.items():
        for which, window in (("full", f"{f.full.t[0]:g}-{f.full.t[-1]:g} s"), ("window", f"{WINDOW_S[0]:g}-{WINDOW_S[1]:g} s")):
            s = f.summary(which)
            rows.append([key, window] + [s[k] for k in keys])
    return keys, rows


def write_reproduction(rep: Reproduction, out: Path, comparison=None) -> ReportFiles:
    out = Path(out)
    fig_dir = out / "figures"
    table = rep.table
    t = np.linspace(*table.span, 3001)
    design_times = sorted(d.time_s for d in rep.designs.values())
    figures = {
        "fig2": coefficient_figure(table, fig_dir / "fig2_coefficients.png"),
        "fig3": pitch_program_figure(DEFAULT_PROGRAM, fig_dir / "fig3_pitch_program.png"),
        "fig4": disturbance_figure(t, rep.disturbance(t), fig_dir / "fig4_disturbances.png"),
        "fig5": flight_figure(rep.flights["lti"].full, fig_dir / "fig5_lti.png",
                              title="LTI autopilot (paper Eq. 15) on the reference vehicle (cf. paper Fig. 5)"),
        "fig6": flight_figure(rep.flights["ltv"].full, fig_dir / "fig6_ltv.png",
                              title="LTV autopilot (paper Eqs. 12-13) on the reference vehicle (cf. paper Fig. 6)"),
        "compare": comparison_figure({_LABEL[k]: f.full for k, f in rep.flights.items()},
                                     fig_dir / "tracking_comparison.png",
                                     title="Tracking errors of the paper's two controllers, same flight"),
        "frozen": frozen_stability_figure(
            rep.frozen_times,
            {f"{_LABEL[key]} gain": {loop: rep.frozen_max_real[(key, loop)] for loop in ("design model", "servo + gyro")}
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
    report = out / "report.md"
    text = _markdown(rep, {k: p.relative_to(out) for k, p in figures.items()}, [p.relative_to(out) for p in tables])
    if extra:
        text = text.replace("## Files\n", extra + "## Files\n")
    report.write_text(text, encoding="utf-8")
    return ReportFiles(figures=list(figures.values()), tables=tables, report=report)


def _write_tables(rep: Reproduction, out: Path) -> list[Path]:
    tables = [
        _write_csv(out / "coefficients.csv", ["time_s", "coefficient", "paper", "reference_vehicle", "relative_difference"],
                   [[tp, k, p, o, r] for tp, c in rep.coefficient_agreement.items() for k, (p, o, r) in c.items()]),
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
    loops = list(rep.frozen_max_real)
    tables.append(_write_csv(out / "frozen_stability.csv",
                             ["time_s"] + [f"{k}_{loop.replace(' ', '').replace('+', '_')}_max_real" for k, loop in loops],
                             [[tt] + [rep.frozen_max_real[lk][i] for lk in loops] for i, tt in enumerate(rep.frozen_times)]))
    return tables


def _matrix_md(M, digits: int = 6) -> str:
    rows = np.atleast_2d(M)
    return "<br>".join("[" + ", ".join(f"{v:.{digits}g}" for v in row) + "]" for row in rows)


def _markdown(rep: Reproduction, fig: dict, tables: list) -> str:
    d_lti, d_ltv = rep.designs["lti"], rep.designs["ltv"]
    f_lti, f_ltv = rep.flights["lti"], rep.flights["ltv"]
    s_lti, s_ltv = f_lti.summary(), f_ltv.summary()
    w_lti, w_ltv = f_lti.summary("window"), f_ltv.summary("window")
    frozen_lti = intervals(rep.frozen_times, rep.frozen_max_real[("lti", "design model")] > 0)
    frozen_ltv = intervals(rep.frozen_times, rep.frozen_max_real[("ltv", "design model")] > 0)
    cross_lti = next(c for c in rep.cross_checks if c["controller"] == "lti")
    cross_ltv = next(c for c in rep.cross_checks if c["controller"] == "ltv")
    worst_coeff = max(abs(r) for c in rep.coefficient_agreement.values() for (_, _, r) in c.values())
    L = []
    add = L.append
    add("# Reproduction of Graells & Carrabina, *Robust Design of H∞ Controller for a Launch Vehicle "
        "Autopilot against Disturbances*\n")
    add(f"Produced by `lvhinf reproduce` (lvhinf {__version__}). Every number below was computed by this run; "
        "the paper's numbers are quoted from the paper (`shared/reference/`). Half-units: differences are counted "
        "in units of 5e-5, half of the fourth decimal in which the paper prints almost every entry, so ≤ 1 means "
        "the value rounds to the printed one (the few entries printed with three decimals, 0.034 and 0.809, are "
        "held to the same, stricter, tolerance).\n")

    add("## Summary\n")
    add(f"- **Tables 1-2** are reproduced by the reference vehicle to {worst_coeff:.1e} (relative).")
    add(f"- **Weights.** The paper does not state the C, D of its Eq. 1. Neither printed X∞ is, as printed, an exact "
        f"Riccati solution for any positive semidefinite weight (the weight it implies has a negative eigenvalue: "
        f"{d_lti.recovery.printed_min_eig:.2g} for Eq. 14, {d_ltv.recovery.printed_min_eig:.2g} for Eq. 12), "
        f"but a weight exists whose design rounds to every printed digit: "
        f"Eq. 14 and Eq. 15 within {d_lti.recovery.max_units:.2f} half-units, Eq. 12 within "
        f"{d_ltv.recovery.max_units:.2f}. That weight is positive definite but, to within 1e-7 of its size, of "
        "rank 2: the digits leave vz essentially unweighted. The two designs need different weights, with cross "
        f"terms; the least-squares best *diagonal* weight misses by {d_lti.recovery.diagonal.max_units:.0f} and "
        f"{d_ltv.recovery.diagonal.max_units:.0f} half-units.")
    add(f"- **Eq. 15 reproduced**: K = [{', '.join(f'{v:.5f}' for v in d_lti.design.result.K[0])}] vs the printed "
        f"{_matrix_md(d_lti.recovery.K_paper, 5)}.")
    add(f"- **γ does not bind.** At the paper's γ = {d_lti.gamma:g} (LTI) and {d_ltv.gamma:g} (LTV) the printed "
        f"controllers achieve ‖T_zw‖∞ = {d_lti.paper_norm.value:.3f} and {d_ltv.paper_norm.value:.3f}; the optimal "
        f"γ* is about {d_lti.optimal.result.gamma_opt:.2f} and {d_ltv.optimal.result.gamma_opt:.2f} (for the "
        "recovered weights; the LTV value is uncertain in its second digit: it is sensitive to the vz weights, which the "
        "printed digits barely determine). The paper's γ is about "
        f"{d_lti.gamma / d_lti.optimal.result.gamma_opt:.0f}× and {d_ltv.gamma / d_ltv.optimal.result.gamma_opt:.0f}× "
        "the optimum. The printed digits cannot confirm the paper's γ: an LQR "
        "design (γ = ∞) with the weight Q + γ⁻²X∞BwBwᵀX∞ reproduces them as well, to "
        f"{d_lti.lqr_units:.2f} (Eq. 14) and {d_ltv.lqr_units:.2f} (Eq. 12) half-units.")
    add(f"- **The LTI gain does not stabilise the paper's own t = 100 s plant** (Table 1): closed-loop poles "
        f"{', '.join(f'{p.real:.4g}' for p in sorted(cross_lti['poles'], key=lambda p: p.real))}. On the reference "
        f"vehicle its frozen-time loop is unstable over {format_intervals(frozen_lti)}; in flight the pitch error "
        f"passes {LOSS_OF_CONTROL_DEG:g}° at t = {_g(s_lti['loss_of_control_s'], 4)} s and the states blow up at "
        f"{s_lti['diverged_at_s']:.1f} s." if s_lti["diverged_at_s"] is not None else
        "- **The LTI gain does not stabilise the paper's own t = 100 s plant** (Table 1).")
    add(f"- **Flights** (paper-style disturbances, servo rate limit, rate gyro): LTV RMS pitch-rate error "
        f"{s_ltv['rms_rate_error_deg_s']:.3f} deg/s, peak {s_ltv['peak_rate_error_deg_s']:.3f} deg/s, peak pitch "
        f"error {s_ltv['peak_pitch_error_deg']:.2f} deg, peak δ {s_ltv['peak_delta_deg']:.2f} deg over the whole "
        f"flight. Over {WINDOW_S[0]:g}-{WINDOW_S[1]:g} s, before the LTI loop loses stability, the LTI gain tracks "
        f"better (LTI vs LTV: RMS {w_lti['rms_rate_error_deg_s']:.3f} vs {w_ltv['rms_rate_error_deg_s']:.3f} deg/s, peak "
        f"{w_lti['peak_rate_error_deg_s']:.3f} vs {w_ltv['peak_rate_error_deg_s']:.3f} deg/s, peak pitch error "
        f"{w_lti['peak_pitch_error_deg']:.2f} vs {w_ltv['peak_pitch_error_deg']:.2f} deg). The paper's "
        "conclusion (\"LTV tracks well, LTI errors are noticeable\") holds because the LTI loop loses stability "
        "after its design point, not because it tracks worse while it is stable.")
    add("")

    add("## 1. Vehicle: Tables 1 and 2\n")
    add("The reference vehicle (`docs/reference_vehicle.md`) is a physical ascent model calibrated to the two "
        "tabulated points; between and beyond them its coefficients are the model's, not the paper's (the paper "
        "gives Fig. 2 only as a picture).\n")
    add("| t [s] | coefficient | paper | reference vehicle | relative difference |")
    add("|---|---|---|---|---|")
    for tp, c in rep.coefficient_agreement.items():
        for k, (p, o, r) in c.items():
            add(f"| {tp:g} | {k} | {p:g} | {o:.8g} | {r:+.1e} |")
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
        "optimiser's.\n")
    for d in (d_ltv, d_lti):
        r = d.recovery
        add(f"### {d.section}: {_LABEL[d.key]}, t = {d.time_s:g} s ({d.table_name}), γ = {d.gamma:g}\n")
        add(f"- Printed X∞ as it stands: the weight it implies has smallest eigenvalue {r.printed_min_eig:.3g} "
            f"(< 0: exact for no weight); its relative residual in Eq. 4 with the recovered weight is "
            f"{r.published_residual:.2g}.")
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
        "plus a bound on the quadratic one). It shows "
        "what the four printed decimals determine: the (∫e, e) block of the weight to about 1-2 %, the entries "
        "involving vz hardly at all (X13, X23, X33 carry one or two significant digits). The weights differ "
        "between the designs beyond that spread (Q22 "
        f"{d_lti.recovery.Q[1, 1]:.3g} vs {d_ltv.recovery.Q[1, 1]:.3g}), so the paper re-weighted between them. "
        "`lvhinf design` uses the LTI weight by default (`--weights ltv` for the other).\n")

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
    add(f"| γ left on the table (γ / γ*) | ≈{d_ltv.gamma / d_ltv.optimal.result.gamma_opt:.0f}× | "
        f"≈{d_lti.gamma / d_lti.optimal.result.gamma_opt:.0f}× |")
    add(f"| LQR (γ = ∞) with weight Q + γ⁻²XBwBwᵀX vs the printed X∞ [half-units] | {d_ltv.lqr_units:.2f} | "
        f"{d_lti.lqr_units:.2f} |")
    add(f"| gain of a design at γ* (+{100 * d_lti.optimal.result.backoff:.0f} %) | "
        f"{_matrix_md(d_ltv.optimal.result.K, 4)} | {_matrix_md(d_lti.optimal.result.K, 4)} |")
    add("")
    add(f"Cross-checks on the paper's own tables: the LTI gain on {cross_lti['plant']} gives poles "
        f"{', '.join(f'{p:.4g}' for p in cross_lti['poles'])} ({'stable' if cross_lti['stable'] else '**unstable**'}); "
        f"the LTV law B(60 s)ᵀX∞ on {cross_ltv['plant']} gives {', '.join(f'{p:.4g}' for p in cross_ltv['poles'])} "
        f"({'stable' if cross_ltv['stable'] else '**unstable**'}). The paper's statement that its LTI model "
        f"\"guarantees the stability of the whole system\" holds on the reference vehicle up to about "
        f"{frozen_lti[0][0] if frozen_lti else rep.frozen_times[-1]:g} s, and not at the paper's own t = 100 s point.\n")
    add(f"The printed controllers' norms peak at ω = {d_ltv.paper_norm.peak_frequency:.3g} rad/s (LTV) and "
        f"{d_lti.paper_norm.peak_frequency:.3g} rad/s (LTI): at low frequency, where the slowest closed-loop "
        f"poles ({min(d_ltv.paper_poles.real, key=abs):.3g} and {min(d_lti.paper_poles.real, key=abs):.3g} 1/s) and "
        "the least determined gain entry (K3, on vz) matter most. The norms and γ* are those of the *recovered* "
        "weights: other weights that also round to the printed digits differ mainly in the vz entries (the spread "
        "of section 2), to which the LTV figures are sensitive, so treat their second digit as uncertain. The "
        "conclusion (the paper's γ is one to two orders of magnitude above the optimum) holds for all of them.\n")

    add("## 4. Flights\n")
    add("Both controllers fly the reference vehicle 0-150 s on the same pitch program with the paper-style "
        "disturbances, the servo 1/(0.1 s + 1) with its 25 deg/s rate limit and the rate gyro in the loop "
        "(RK4 at 2 ms). The second window repeats the flight up to the LTI design point.\n")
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
        f"{rep.frozen_times[1] - rep.frozen_times[0]:g} s, on the design model (A - BK) and on the loop with "
        "the servo's linear part and the rate gyro (`lvhinf.control.frozen_closed_loop`).\n")
    add(f"- LTI gain: unstable over {format_intervals(frozen_lti)} (largest "
        f"{np.max(rep.frozen_max_real[('lti', 'design model')]):.3g} 1/s).")
    add(f"- LTV law: max Re λ > 0 over {format_intervals(frozen_ltv)}, never above "
        f"{np.max(rep.frozen_max_real[('ltv', 'design model')]):.2g} 1/s (a time constant of "
        f"{1 / max(np.max(rep.frozen_max_real[('ltv', 'design model')]), 1e-300):.0f} s, far longer than the "
        "flight: a slow drift, not a divergence).")
    add("- Frozen-time stability is neither necessary nor sufficient for a time-varying loop; the flights of "
        "section 4 are the time-varying answer.\n")
    add(f"![frozen]({fig['frozen']})\n")

    add("## 6. Stability margins along the flight\n")
    add("The loop broken at the servo command, with the servo's linear part and the rate gyro, every "
        f"{rep.margins['lti'].times[1] - rep.margins['lti'].times[0]:g} s (`lvhinf margins --controller lti|ltv "
        "--servo --gyro --times 0:150:1` for any grid). Requirements: |aero GM| ≥ "
        f"{rep.margins['lti'].requirements.aero_gm_db:g} dB, rigid GM ≥ {rep.margins['lti'].requirements.rigid_gm_db:g} dB, "
        f"rigid PM ≥ {rep.margins['lti'].requirements.rigid_pm_deg:g}°; each crossing is checked by the "
        "closed-loop poles of the loop scaled (or rotated) by its margin. The paper reports no margins.\n")
    add("| controller | worst rigid PM [deg] | worst gain-increase margin [dB] | worst gain-reduction margin [dB] "
        "| worst delay margin [s] | worst disk α | requirement violations |")
    add("|---|---|---|---|---|---|---|")
    for key, fm in rep.margins.items():
        stable = fm.stable
        def worst(name, fn=np.nanmin):
            values = fm.series(name)[stable]
            values = values[np.isfinite(values)]
            return "—" if values.size == 0 else f"{fn(values):.4g}"
        viol = "; ".join(f"{fm.requirements.describe(k)}: {format_intervals(v)}" for k, v in fm.violations.items()) or "none"
        add(f"| {_LABEL[key]} | {worst('rigid_pm_deg')} | {worst('gm_increase_db')} | "
            f"{worst('gm_reduction_db', np.nanmax)} | {worst('delay_margin_s')} | {worst('disk_alpha')} | {viol} |")
    add("")
    add("Worst values are over the times where the frozen loop is stable, and over every crossing (the "
        "aerodynamic and rigid-body margins of the figures are the ones below and above the control crossover). An unstable interval of the LTV law "
        "is its slow drift pole (section 5); the margins there are not drawn.\n")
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
    add(f"- The printed X∞ of Eq. 12 has X33 = 0.0000 and Eq. 14 has X33 = 0.0001: the gain's vz entry K3 "
        f"depends on them, so it is the least determined number (Eq. 15: 0.0024; reproduced "
        f"{d_lti.design.result.K[0, 2]:.5f}).")
    add("- The optimal γ designs (section 3) use the recovered weights and a 1 % back-off from the bracket; their "
        "gains are much larger than the paper's and would need the servo rate limit checked in flight.")
    add("- Timings of this run: " + ", ".join(f"{k} {v:.2f} s" for k, v in rep.timings_s.items()) + ".\n")

    add("## Files\n")
    add("Tables (CSV): " + ", ".join(f"[{p}]({p})" for p in tables) + ".")
    add("Figures (PNG): " + ", ".join(f"[{p}]({p})" for p in fig.values()) + ".\n")
    return "\n".join(L) + "\n"


def _compare_markdown(c, tracking_fig, gamma_fig) -> str:
    from lvhinf.report.compare import LABELS, METRICS, SCENARIOS, comparison_rows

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
    L += [f"- {LABELS[k]}: {v}." for k, v in c.notes.items()]
    sched = [r for r in comparison_rows(c) if r["controller"] == "scheduled"]
    rate = max(r["peak_delta_rate_deg_s"] for r in sched)
    L.append("- Both fixed LTI designs (the paper's gain and the output-feedback one) lose the vehicle: one gain "
             "cannot hold this flight. The time-varying laws fly it; the optimal-γ schedule does so with a rigid "
             f"PM down to {_g(sched[0]['worst_rigid_pm_deg'], 3)}° and deflection rates up to {rate:.3g} deg/s "
             "(limit 25), so the optimal γ for these weights is not the best autopilot here.\n")
    L.append(f"![tracking]({tracking_fig})\n")
    L.append(f"![gamma]({gamma_fig})\n")
    return "\n".join(L) + "\n"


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
    simulations = {key: {**f.summary("full"), "window": {"t_s": list(WINDOW_S), **f.summary("window")}}
                   for key, f in rep.flights.items()}
    margins = {key: {"times_s": fm.times.tolist(), "violations": {k: [list(iv) for iv in v] for k, v in fm.violations.items()},
                     **{name: fm.series(name).tolist() for name in ("rigid_pm_deg", "rigid_gm_db", "aero_gm_db",
                                                                     "delay_margin_s", "disk_alpha")},
                     "stable": fm.stable.tolist()}
               for key, fm in rep.margins.items()}
    return {
        "designs": designs,
        "simulations": simulations,
        "margins": margins,
        "frozen_unstable_intervals_s": {
            f"{k}:{loop}": intervals(rep.frozen_times, v > 0) for (k, loop), v in rep.frozen_max_real.items()
        },
        "cross_checks": [{"controller": c["controller"], "plant": c["plant"], "stable": c["stable"],
                          "closed_loop_poles": [[p.real, p.imag] for p in c["poles"]]} for c in rep.cross_checks],
        "figures": [str(p) for p in files.figures],
        "tables": [str(p) for p in files.tables],
        "report": str(files.report),
        "timings_s": rep.timings_s,
    }
