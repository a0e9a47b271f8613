"""Figure of one flight, like the paper's Figs. 5-6: pitch angle, pitch-rate
error and servo command."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lvhinf.report._common import save as _save  # noqa: E402
from lvhinf.studies.common import flight_from_result  # noqa: E402

__all__ = ["flight_figure", "comparison_figure", "frozen_stability_figure"]


def flight_figure(result, path, *, title: str, flight: int = 0) -> Path:
    h = {k: v[:, flight] for k, v in result.histories.items()}
    t = result.t
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(8, 8), sharex=True, constrained_layout=True)
    a1.plot(t, np.degrees(h["theta_c"]), "--", color="0.4", label=r"commanded $\theta_c$")
    a1.plot(t, np.degrees(h["theta"]), color="C0", label=r"$\theta$")
    a1.set_ylabel("pitch angle [deg]")
    a1.legend(loc="best", fontsize=8)
    a2.plot(t, np.degrees(h["e"]), color="C1")
    a2.set_ylabel(r"pitch-rate error $e = q_c - q$ [deg/s]")
    a3.plot(t, np.degrees(h["delta_c"]), color="C2", lw=1.0, label=r"command $\delta_c$")
    a3.plot(t, np.degrees(h["delta"]), color="C3", lw=1.0, label=r"deflection $\delta$")
    a3.set_ylabel("servo [deg]")
    a3.set_xlabel("flight time [s]")
    a3.legend(loc="best", fontsize=8)
    for ax in (a1, a2, a3):
        ax.grid(alpha=0.3)
    summary = result.summary.flight(flight)
    diverged, lost_at = summary["diverged_at_s"], summary["loss_of_control_s"]
    if lost_at is not None:
        for ax in (a1, a2, a3):
            ax.axvline(lost_at, color="darkorange", lw=1.0, ls="--")
    if lost_at is not None and diverged is None:
        a1.set_title(f"control lost at t = {lost_at:.1f} s (orange line: pitch error beyond 10°)", fontsize=8,
                     color="darkorange")
    if diverged is not None:
        # Scale the axes to the flight before control is lost (the one
        # definition of the studies; else 10 s before the blow-up), so it stays readable.
        lost = flight_from_result(result, flight).figures.loss_of_control_s
        calm = t < (lost if lost is not None else diverged - 10.0)
        for ax, keys in ((a1, ("theta", "theta_c")), (a2, ("e",)), (a3, ("delta_c", "delta"))):
            ax.axvline(diverged, color="red", lw=0.8)
            if np.any(calm):
                values = np.degrees(np.concatenate([h[k][calm] for k in keys]))
                lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
                pad = 0.5 * (hi - lo) + 1e-3
                ax.set_ylim(lo - pad, hi + pad)
        lost_text = f"control lost at {lost_at:.1f} s (orange), " if lost_at is not None else ""
        a1.set_title(f"{lost_text}states diverged at {diverged:.1f} s (red): the loop does not stabilise the vehicle\n"
                     "(axes scaled to the flight before control is lost)", fontsize=8, color="red")
    fig.suptitle(title)
    return _save(fig, path)


def comparison_figure(results: dict, path, *, title: str) -> Path:
    """Pitch-rate error and pitch-angle error of several flights on shared axes.

    ``results``: label -> SimulationResult (flight 0). A flight that diverged
    is drawn up to its divergence and marked; the axes are scaled to the
    bounded flights, so the comparison stays readable.
    """
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, constrained_layout=True)
    bounded = []
    for k, (label, result) in enumerate(results.items()):
        h = {name: v[:, 0] for name, v in result.histories.items()}
        t = result.t
        diverged = result.summary.flight()["diverged_at_s"]
        keep = t < diverged - 2.0 if diverged is not None else np.ones_like(t, dtype=bool)
        suffix = f" (diverged at {diverged:.1f} s)" if diverged is not None else ""
        a1.plot(t[keep], np.degrees(h["e"][keep]), color=f"C{k}", lw=1.0, label=label + suffix)
        a2.plot(t[keep], np.degrees(h["int_e"][keep]), color=f"C{k}", lw=1.0, label=label + suffix)
        if diverged is not None:
            for ax in (a1, a2):
                ax.axvline(diverged, color=f"C{k}", lw=0.8, ls=":", label=f"states of {label} blow up")
        else:
            bounded.append(h)
    if bounded:
        for ax, key in ((a1, "e"), (a2, "int_e")):
            values = np.degrees(np.concatenate([h[key] for h in bounded]))
            lo, hi = float(np.min(values)), float(np.max(values))
            pad = 0.6 * (hi - lo) + 1e-3
            ax.set_ylim(lo - pad, hi + pad)
    a1.set_ylabel(r"pitch-rate error $e = q_c - q$ [deg/s]")
    a2.set_ylabel(r"pitch-angle error $\theta_c - \theta$ [deg]")
    a2.set_xlabel("flight time [s]")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(title)
    return _save(fig, path)


def frozen_stability_figure(times, max_real: dict, path, *, design_times=(), title: str) -> Path:
    """Largest real part of the frozen-time closed-loop eigenvalues against
    flight time, one panel per controller (label -> {loop: values})."""
    fig, axes = plt.subplots(len(max_real), 1, figsize=(8, 3.2 * len(max_real)), sharex=True,
                             constrained_layout=True, squeeze=False)
    for ax, (label, loops) in zip(axes[:, 0], max_real.items()):
        for k, (loop, values) in enumerate(loops.items()):
            ax.plot(times, values, color=f"C{k}", lw=1.2 if k == 0 else 1.0, ls="-" if k == 0 else "--", label=loop)
            unstable = np.asarray(values) > 0
            if np.any(unstable) and k == 0:
                ax.fill_between(times, 0, 1, where=unstable, color="red", alpha=0.08,
                                transform=ax.get_xaxis_transform(), label="unstable (design model)")
        ax.axhline(0.0, color="black", lw=0.8)
        for tp in design_times:
            ax.axvline(tp, color="0.5", lw=0.8, ls=":")
        ax.set_ylabel(r"max Re $\lambda$ [1/s]")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("flight time [s] (dotted: the paper's design points)")
    fig.suptitle(title)
    return _save(fig, path)

