"""The any-law bound in a report: Markdown lines and the trade figure, from
a :class:`~lvhinf.studies.feasibility.CampaignBound`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lvhinf.report._common import save

__all__ = ["bound_markdown", "bound_figure", "bound_words"]


def _deg(v: float) -> str:
    return "none (no δ within the rate limit holds it)" if not np.isfinite(v) else f"{v:.3g} deg"


def _flown(v: float, lost: bool) -> str:
    if not np.isfinite(v):
        return "lost (diverged)"
    return f"{v:.4g}" + (" (lost)" if lost else "")


def bound_words(bound) -> str:
    """One sentence: what the bound says of every law on this campaign."""
    v = bound.verdict
    if v.infeasible:
        none = int(np.sum(~np.isfinite(bound.bound_deg)))
        over = v.infeasible - none
        parts = []
        if over:
            parts.append(f"{over} need more than {v.limit_deg:g} deg of δ")
        if none:
            g = bound.gimbal_limit_deg
            within = "the servo's rate limit" + ("" if g is None else f" and the ±{g:g} deg gimbal stop")
            parts.append(f"{none} cannot be held at all by δ within {within}")
        words = (f"of the {v.examined} flights examined, to hold the pitch error within {v.pitch_error_deg:g} deg "
                 "under any law, " + " and ".join(parts))
        if v.campaign_impossible:
            allowed = "none is" if v.failures_allowed == 0 else f"{v.failures_allowed} are"
            words += f", so no law passes this campaign ({allowed} allowed)"
        if v.necessary_limit_deg is not None and not np.isfinite(v.necessary_limit_deg):
            words += ("; no peak-δ limit makes it possible at this pitch-error requirement (the trade below says "
                      "what pitch error would)")
        elif v.necessary_limit_deg is not None and v.necessary_limit_deg > v.limit_deg:
            words += f"; below {v.necessary_limit_deg:.3g} deg no law meets the peak-δ requirement here"
        return words
    largest = float(np.max(bound.bound_deg))
    return (f"some law can fly each of the {v.examined} flights examined within both requirements "
            f"(the most any of them needs is {_deg(largest)}, against {v.limit_deg:g} deg): the peak-δ failures "
            f"are the law's, not the vehicle's")


def bound_stop(bound) -> str:
    """The gimbal stop's words in the section (empty without one)."""
    g = bound.gimbal_limit_deg
    return "" if g is None else f" and no further than the ±{g:g} deg gimbal stop"


def bound_figure(bound, path: Path, law: str, *, also: dict | None = None) -> Path:
    """The trade: the smallest peak δ any law needs against the pitch error
    allowed (the flight with the largest bound), the requirement lines, and
    the examined flights as this law flew them and as the bound allows;
    ``also``: {label: (peak pitch error, peak δ)} of other laws on the same
    flights (deg; NaN for a flight they lost)."""
    import matplotlib.pyplot as plt

    v = bound.verdict
    fig, ax = plt.subplots(figsize=(7.5, 5), constrained_layout=True)
    ok = np.isfinite(bound.trade_bound_deg)
    ax.plot(bound.trade_pitch_error_deg[ok], bound.trade_bound_deg[ok], "o-", color="C0",
            label=f"any law, flight {bound.trade_flight} (the largest bound)")
    flown = np.isfinite(bound.flown_peak_delta_deg) & ~bound.flown_lost
    if flown.any():
        ax.scatter(bound.flown_peak_pitch_error_deg[flown], bound.flown_peak_delta_deg[flown], color="C1",
                   marker="x", label=f"{law} as flown (the examined flights it kept)")
    for k, (label, (pitch, delta)) in enumerate((also or {}).items()):
        pitch, delta = np.asarray(pitch, float), np.asarray(delta, float)
        keep = np.isfinite(pitch) & np.isfinite(delta)
        ax.scatter(pitch[keep], delta[keep], color=f"C{k + 2}", marker="+", s=60,
                   label=f"{label} as flown (the same flights)")
    finite = np.isfinite(bound.bound_deg)
    ax.scatter(np.full(int(finite.sum()), v.pitch_error_deg), bound.bound_deg[finite], color="C0", marker=".",
               label="any law, the same flights, at the pitch requirement")
    ax.axhline(v.limit_deg, color="C3", lw=1.2, label=f"peak δ requirement {v.limit_deg:g} deg")
    g = bound.gimbal_limit_deg
    if g is not None:
        ax.axhline(g, color="k", lw=1.1, ls="--", label=f"gimbal limit ±{g:g} deg")
    ax.axvline(v.pitch_error_deg, color="C3", lw=1.2, ls="--", label=f"pitch error requirement {v.pitch_error_deg:g} deg")
    ax.set_xlabel("peak |pitch error| allowed or flown [deg]")
    ax.set_ylabel("peak |δ| [deg]")
    ax.set_ylim(bottom=0.0)
    ax.set_xlim(left=0.0)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("The smallest peak δ any autopilot needs (lower bound: linear programme on Eq. 11)", fontsize=10)
    return save(fig, path)


def bound_markdown(bound, figure_name: str, law: str) -> list[str]:
    """The report section (its figure written separately by :func:`bound_figure`)."""
    v = bound.verdict
    stop = bound_stop(bound)
    md = ["## What any law needs (a lower bound on peak δ)", "",
          f"For the {v.examined} flights {law} lost or flew with the largest peak δ: the smallest peak δ with which "
          f"*any* autopilot holds the pitch error within {v.pitch_error_deg:g} deg, δ moving no faster than the "
          f"flight's servo rate limit{stop} (a linear programme on Eq. 11 with the flight's coefficients, wind, gust, turbulence "
          f"and misalignment, on a {bound.step_s:g} s grid, certified by its dual; no law structure and no "
          "causality imposed, so no law, with any measurement, does better).", "",
          f"**Verdict**: {bound_words(bound)}. At {100 * v.confidence:g} % confidence no law's success probability "
          f"exceeds {100 * v.success_upper_bound:.3f} % on these flights' evidence "
          f"({'below' if v.impossible else 'not below'} the {100 * v.target:g} % target).", "",
          "| flight | this law: peak δ [deg] | this law: peak pitch error [deg] | any law: peak δ [deg] (none: no δ holds it) |",
          "|---:|---:|---:|---:|"]
    md += [f"| {int(f)} | {_flown(a, lo)} | {_flown(p, lo)} | {'none' if not np.isfinite(b) else format(b, '.4g')} |"
           for f, lo, a, p, b in zip(bound.flights, bound.flown_lost, bound.flown_peak_delta_deg,
                                     bound.flown_peak_pitch_error_deg, bound.bound_deg, strict=True)]
    md += ["", f"The trade on flight {bound.trade_flight}: the pitch error allowed against the peak δ any law needs.",
           "", "| pitch error allowed [deg] | " + " | ".join(f"{x:g}" for x in bound.trade_pitch_error_deg) + " |",
           "|---|" + "---:|" * len(bound.trade_pitch_error_deg),
           "| any law: peak δ [deg] | " + " | ".join("—" if not np.isfinite(b) else f"{b:.3g}"
                                                     for b in bound.trade_bound_deg) + " |",
           "", f"![any-law bound]({figure_name})", ""]
    return md
