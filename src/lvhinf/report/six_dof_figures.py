"""Figure of a 6-DOF flight: attitude and rates of the three axes, the three
deflections, angle of attack and sideslip, q̄ times the total incidence, and
the ground track."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lvhinf.report._common import save as _save  # noqa: E402

__all__ = ["six_dof_figure"]


def six_dof_figure(result, path, *, title: str) -> Path:
    h = result.histories
    t = result.t
    deg = 180.0 / np.pi
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True, constrained_layout=True)
    (a_att, a_rate), (a_def, a_inc), (a_lat, a_qa) = axes
    a_att.plot(t, deg * (h["theta_c"] - h["theta"]), color="C0", lw=1.0, label=r"pitch error $\theta_c - \theta$")
    a_att.plot(t, deg * h["psi"], color="C1", lw=1.0, label=r"yaw $\psi$")
    a_att.plot(t, deg * h["phi"], color="C2", lw=1.0, label=r"roll $\phi$ (Euler: includes the coning of pitch and yaw)")
    a_att.set_ylabel("attitude [deg]")
    a_rate.plot(t, deg * h["e_pitch"], color="C0", lw=1.0, label=r"pitch-rate error $q_c - q$")
    a_rate.plot(t, deg * h["r"], color="C1", lw=1.0, label=r"yaw rate $r$")
    a_rate.plot(t, deg * h["p"], color="C2", lw=1.0, label=r"roll rate $p$")
    a_rate.set_ylabel("rates [deg/s]")
    a_def.plot(t, deg * h["delta_pitch"], color="C0", lw=1.0, label=r"$\delta_{pitch}$")
    a_def.plot(t, deg * h["delta_yaw"], color="C1", lw=1.0, label=r"$\delta_{yaw}$")
    a_def.plot(t, deg * h["delta_roll"], color="C2", lw=1.0, label=r"$\delta_{roll}$ (differential)")
    a_def.set_ylabel("deflections [deg]")
    a_inc.plot(t, deg * h["alpha"], color="C0", lw=1.0, label=r"angle of attack $\alpha$")
    a_inc.plot(t, deg * h["beta"], color="C1", lw=1.0, label=r"sideslip $\beta$")
    a_inc.set_ylabel("incidence [deg]")
    a_inc.set_ylim(-15, 15)
    a_lat.plot(t, h["crossrange"] / 1e3, color="C1", lw=1.0, label="crossrange Y")
    a_lat.set_ylabel("crossrange [km]")
    a_alt = a_lat.twinx()  # altitude on its own axis, in the same unit
    a_alt.plot(t, h["altitude"] / 1e3, color="0.4", lw=1.0, ls=":", label="altitude")
    a_alt.set_ylabel("altitude [km]", color="0.4")
    a_alt.tick_params(axis="y", colors="0.4")
    a_alt.legend(loc="lower right", fontsize=7)
    total = np.hypot(h["alpha"], h["beta"])
    a_qa.plot(t, h["qbar"] * deg * total / 1e3, color="C3", lw=1.0)
    a_qa.set_ylabel(r"$\bar q\,\sqrt{\alpha^2+\beta^2}$ [kPa deg]")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("flight time [s]")
    if result.diverged_at_s is not None:
        for ax in axes.ravel():
            ax.axvline(result.diverged_at_s, color="red", lw=0.8)
    fig.suptitle(title, fontsize=10)
    return _save(fig, Path(path))
