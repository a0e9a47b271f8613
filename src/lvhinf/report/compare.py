"""Rendering of the five-controller comparison
(:class:`~lvhinf.studies.comparison.Comparison`): the figures, the rows of
its table (CSV and ``--json``), the design notes, the verdict sentences and
the text summary of ``lvhinf compare``. Nothing here computes a result: the
sentences are chosen from the verdict fields of the comparison."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from lvhinf._files import atomic_open
from lvhinf.analysis.margins import format_intervals
from lvhinf.report._common import save
from lvhinf.studies.common import LOSS_OF_CONTROL_DEG
from lvhinf.studies.comparison import Comparison, ComparisonVerdict

__all__ = ["comparison_rows", "notes", "verdict_text", "write_rows_csv", "to_json", "text_summary",
           "tracking_figure", "gamma_figure", "write_gamma_csv", "LABELS", "SCENARIOS", "METRICS", "WORST_PM_NOTE"]

LABELS = {
    "paper_lti": "paper LTI (Eq. 15)",
    "paper_ltv": "paper LTV (Eqs. 12-13)",
    "scheduled": "scheduled H∞ (2-s grid)",
    "rde": "RDE time-varying H∞",
    "output_feedback": "H∞ output feedback (60 s)",
}
SCENARIOS = {"paper": "paper-style w1/w2", "wind": "jet-stream wind + 1-cos gust"}
METRICS = (
    ("rms_rate_error_deg_s", "RMS e [deg/s]"),
    ("peak_rate_error_deg_s", "peak e [deg/s]"),
    ("peak_pitch_error_deg", "peak pitch error [deg]"),
    ("peak_delta_deg", "peak δ [deg]"),
    ("peak_delta_rate_deg_s", "peak δ̇ [deg/s]"),
    ("time_at_rate_limit_s", "on rate limit [s]"),
    ("loss_of_control_s", f"pitch error > {LOSS_OF_CONTROL_DEG:g}° at [s]"),
    ("diverged_at_s", "diverged at [s]"),
)
#: What "worst PM" means in the tables (FlightMargins.worst_index is the definition).
WORST_PM_NOTE = ("worst PM: smallest rigid-body phase margin where the frozen loop (servo + gyro) is stable "
                 "(FlightMargins.worst)")


def comparison_rows(c: Comparison) -> list[dict]:
    """One row per (controller, scenario): flight figures, worst margins, γ
    (the rows of the CSV and of ``lvhinf compare --json``)."""
    rows = []
    for key, o in c.controllers.items():
        fm = o.margins
        for scenario in c.scenarios:
            f = o.flights[scenario].figures
            rows.append({"controller": key, "scenario": scenario, **{m: getattr(f, m) for m, _ in METRICS},
                         "worst_rigid_pm_deg": o.worst_rigid_pm.value,
                         "frozen_unstable_s": [list(iv) for iv in fm.violations.get("stable", [])],
                         "margin_violations": {fm.requirements.describe(k): [list(iv) for iv in v]
                                               for k, v in fm.violations.items()},
                         "max_frozen_hinf_norm": o.max_frozen_norm, "design_gamma": o.design_gamma})
    return rows


def notes(c: Comparison) -> dict:
    """One line on each designed controller, from the design facts."""
    s, r, of = c.schedule, c.rde, c.output_feedback
    rde_lower = ("RDE bounded on the flight down to gamma "
                 f"{r.gamma_lower:.4g}; " if r.gamma_lower is not None else "gamma given; ")
    return {
        "scheduled": f"interpolation checked every {s.check_step_s:g} s: frozen loop stable {s.all_stable}, "
                     f"norm at most {s.worst_ratio:.3f} x the neighbouring designs' gamma",
        "rde": f"{rde_lower}designed at {r.gamma:.4g}; X(tf) = 0, so the gains fade at the end of the horizon",
        "output_feedback": f"designed at t = {of.time_s:g} s (gamma* in [{of.gamma_lower:.4g}, {of.gamma_opt:.4g}]), "
                           f"sensor noise {of.noise_e:g} rad/s on e and {of.noise_vz:g} m/s on vz",
    }


def _names(keys) -> str:
    labels = [LABELS.get(k, k) for k in keys]
    return labels[0] if len(labels) == 1 else ", ".join(labels[:-1]) + " and " + labels[-1]


def _verb(keys, singular: str, plural: str) -> str:
    return singular if len(keys) == 1 else plural


def verdict_text(v: ComparisonVerdict) -> str:
    """The conclusions of the comparison, each sentence chosen by a verdict field."""
    fixed = v.fixed_lost + v.fixed_kept
    if fixed and not v.fixed_kept:
        lead = "Both" if len(fixed) == 2 else ("The" if len(fixed) == 1 else "All")
        noun = "design" if len(fixed) == 1 else "designs"
        first = (f"{lead} fixed LTI {noun} ({_names(fixed)}) {_verb(fixed, 'loses', 'lose')} the vehicle: "
                 "one gain cannot hold this flight.")
    elif fixed and not v.fixed_lost:
        first = (f"The fixed LTI {'design' if len(fixed) == 1 else 'designs'} ({_names(fixed)}) "
                 f"{_verb(fixed, 'keeps', 'keep')} the vehicle: one gain can hold this flight.")
    elif fixed:
        first = (f"Of the fixed LTI designs, {_names(v.fixed_lost)} {_verb(v.fixed_lost, 'loses', 'lose')} the "
                 f"vehicle and {_names(v.fixed_kept)} {_verb(v.fixed_kept, 'keeps', 'keep')} it.")
    else:
        first = ""
    if v.varying_kept and not v.varying_lost:
        second = "The time-varying laws fly it"
    elif v.varying_lost and not v.varying_kept:
        second = "The time-varying laws lose it too"
    else:
        second = (f"Of the time-varying laws, {_names(v.varying_kept)} {_verb(v.varying_kept, 'flies', 'fly')} it "
                  f"and {_names(v.varying_lost)} {_verb(v.varying_lost, 'loses', 'lose')} it")
    pm = v.schedule_worst_pm.value
    pm_text = "no stable time" if pm is None else f"{pm:.3g}°"
    need = "" if v.pm_requirement_deg is None else f" (requirement {v.pm_requirement_deg:g}°)"
    how = "does so" if "scheduled" in v.varying_kept else "loses the vehicle"
    second += (f"; the optimal-γ schedule {how} with a rigid PM down to {pm_text}{need} and deflection rates up "
               f"to {v.schedule_peak_rate_deg_s:.3g} deg/s (limit {v.rate_limit_deg_s:.3g})")
    if v.optimal_gamma_not_best:
        why = []
        if not v.schedule_meets_pm:
            why.append("its worst PM misses the requirement")
        if v.best_pm_kept not in (None, "scheduled"):
            why.append(f"{LABELS.get(v.best_pm_kept, v.best_pm_kept)} keeps the vehicle with a worst PM of {v.best_pm_kept_deg:.3g}°")
        second += ", so the optimal γ for these weights is not the best autopilot here (" + "; ".join(why) + ")."
    else:
        second += ", and it has the largest worst PM of the laws that keep the vehicle."
    return " ".join(s for s in (first, second) if s)


def write_rows_csv(rows: list[dict], path: Path) -> Path:
    with atomic_open(path, newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return Path(path)


def to_json(c: Comparison, rows: list[dict], files: dict) -> dict:
    """The ``lvhinf compare --json`` object; ``files``: figure, csv, gamma_figure, gamma_csv paths."""
    v = c.verdict
    return {"rows": rows, "notes": notes(c), "figure": str(files["figure"]), "csv": str(files["csv"]),
            "timings_s": c.timings_s,
            "gamma_curve": {"times_s": c.gamma_curve.times.tolist(), "gamma_lower": c.gamma_curve.gamma_lower.tolist(),
                            "gamma_opt": c.gamma_curve.gamma_opt.tolist()},
            "gamma_figure": str(files["gamma_figure"]), "gamma_csv": str(files["gamma_csv"]),
            "verdicts": {"fixed_lost": list(v.fixed_lost), "fixed_kept": list(v.fixed_kept),
                         "varying_lost": list(v.varying_lost), "varying_kept": list(v.varying_kept),
                         "schedule_meets_pm": v.schedule_meets_pm,
                         "optimal_gamma_not_best": v.optimal_gamma_not_best, "text": verdict_text(v)}}


def text_summary(c: Comparison, rows: list[dict], files: dict) -> str:
    """The text ``lvhinf compare`` prints."""
    head = f"{'controller':28s} {'scenario':7s} " + " ".join(f"{label:>14s}" for _, label in METRICS) + \
        f" {'worst PM':>9s} {'max ‖T‖∞':>9s}"
    lines = [head]
    for r in rows:
        lost = r["diverged_at_s"] is not None

        def cell(m, v, lost=lost):
            if lost and m not in ("loss_of_control_s", "diverged_at_s"):
                return "diverged"
            return "-" if v is None else format(v, ".4g")

        cells = " ".join(f"{cell(m, r[m]):>14s}" for m, _ in METRICS)
        pm = "-" if r["worst_rigid_pm_deg"] is None else f"{r['worst_rigid_pm_deg']:.3g}"
        lines.append(f"{LABELS.get(r['controller'], r['controller']):28s} {r['scenario']:7s} {cells} {pm:>9s} {r['max_frozen_hinf_norm']:9.3g}")
    lines += ["", f"{WORST_PM_NOTE}; max ‖T‖∞: the largest frozen-time closed-loop norm with the design weights "
              "(inf: unstable somewhere; nan: a dynamic controller on other measurements than the output-feedback design's, "
              "which has no generalised plant here).",
              "A diverged flight's figures are those of a lost vehicle (see 'diverged at')."]
    lines += [f"{LABELS[k]}: {v}" for k, v in notes(c).items()]
    violated = [f"{LABELS.get(k, k)}: " + ", ".join(f"{o.margins.requirements.describe(name)} {format_intervals(iv)}"
                                             for name, iv in o.margins.violations.items())
                for k, o in c.controllers.items() if o.margins.violations]
    lines.append("margin requirements violated (frozen loop, servo + gyro): " + ("; ".join(violated) or "none"))
    g = c.gamma_curve
    k = int(np.argmax(g.gamma_opt))
    lines.append(f"optimal γ*(t): {g.gamma_opt.min():.4g} to {g.gamma_opt.max():.4g} (largest at t = {g.times[k]:g} s)")
    lines.append(verdict_text(c.verdict))
    lines += [f"figures: {files['figure']}, {files['gamma_figure']}", f"tables: {files['csv']}, {files['gamma_csv']}"]
    return "\n".join(lines)


def tracking_figure(c: Comparison, path):
    import matplotlib.pyplot as plt

    limit = LOSS_OF_CONTROL_DEG
    fig, axes = plt.subplots(2, 2, figsize=(13, 7.5), sharex=True, constrained_layout=True)
    for col, scenario in enumerate(c.scenarios):
        for k, key in enumerate(c.controllers):
            f = c.flight(key, scenario)
            t, e, ie = f.t, np.degrees(f.e), np.degrees(f.pitch_error)
            lost = f.figures.loss_of_control_s
            keep = t < lost if lost is not None else np.ones_like(t, bool)
            axes[0, col].plot(t[keep], e[keep], color=f"C{k}", lw=1.0, label=LABELS.get(key, key))
            axes[1, col].plot(t[keep], ie[keep], color=f"C{k}", lw=1.0, label=LABELS.get(key, key))
            if lost is not None:  # mark the loss of control in this scenario's panels
                i = min(int(np.searchsorted(t, lost)), t.size - 1)
                y = float(np.sign(ie[i]) * limit)
                axes[1, col].plot(lost, y, "x", color=f"C{k}", ms=9, mew=2)
                axes[1, col].annotate(f"lost {lost:.0f} s", (lost, y), textcoords="offset points",
                                      xytext=(4, -12 if y > 0 else 6), fontsize=7, color=f"C{k}")
        axes[0, col].set_title(SCENARIOS[scenario], fontsize=10)
        axes[0, col].set_ylim(-2.0, 2.0)
        axes[1, col].set_ylim(-1.2 * limit, 1.2 * limit)
        axes[1, col].set_xlabel("flight time [s]")
    axes[0, 0].set_ylabel(r"pitch-rate error $e$ [deg/s]")
    axes[1, 0].set_ylabel(r"pitch error $\theta_c - \theta$ [deg]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle(f"{len(c.controllers)} pitch autopilots on the reference vehicle (a flight is drawn until its pitch error passes "
                 f"{limit:g}°, marked x)", fontsize=10)
    return save(fig, path)


def gamma_figure(c: Comparison, path):
    """γ*(t) of the frozen-time plants, and the frozen-time ‖T_zw‖∞ of each controller."""
    import matplotlib.pyplot as plt

    g = c.gamma_curve
    fig, ax = plt.subplots(figsize=(10, 4.5), constrained_layout=True)
    ax.fill_between(g.times, g.gamma_lower, g.gamma_opt, color="0.6", alpha=0.6)
    ax.plot(g.times, g.gamma_opt, color="black", lw=1.6, label=r"optimal $\gamma^*(t)$ (state feedback)")
    for k, (key, o) in enumerate(c.controllers.items()):
        norm = np.where(np.isfinite(o.frozen_norm), o.frozen_norm, np.nan)
        ax.plot(c.frozen_times, norm, "o-", color=f"C{k}", ms=3, lw=0.9, label=f"{LABELS.get(key, key)}: frozen ‖T_zw‖∞")
    ax.set_yscale("log")
    ax.set_xlabel("flight time [s]")
    ax.set_ylabel(r"$\gamma$, ‖T_zw‖∞ [-]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle("Optimal γ along the flight and each controller's frozen-time ‖T_zw‖∞\n(design model, no servo "
                 "or gyro; gaps: frozen loop unstable)", fontsize=10)
    return save(fig, path)


def write_gamma_csv(c: Comparison, path):
    g = c.gamma_curve
    with atomic_open(path, newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time [s]", "gamma_lower [-]", "gamma_opt [-]", "gamma_design [-]", "K_int_e", "K_e", "K_vz"])
        for i, t in enumerate(g.times):
            writer.writerow([f"{t:g}", repr(float(g.gamma_lower[i])), repr(float(g.gamma_opt[i])),
                             repr(float(g.gamma[i]))] + [repr(float(v)) for v in g.K[i]])
    return Path(path)
