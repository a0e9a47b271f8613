"""Figures of the vehicle layer, like the paper's Figs. 2-4 (PNG)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lvhinf.report._common import save as _save  # noqa: E402

from lvhinf.vehicle.paper import PAPER_DESIGN_POINTS  # noqa: E402

__all__ = ["coefficient_figure", "pitch_program_figure", "disturbance_figure"]

_LABELS = {
    "Zv": ("$Z_v$", "1/s"),
    "Zq": ("$Z_q$", "m/s"),
    "Ztheta": (r"$Z_\theta$", "m/s²"),
    "Zdelta": (r"$Z_\delta$", "m/s² per rad"),
    "Mv": ("$M_v$", "1/(m s)"),
    "Mq": ("$M_q$", "1/s"),
    "Mdelta": (r"$M_\delta$", "1/s² per rad"),
}


def coefficient_figure(table, path) -> Path:
    """Fig. 2: the seven pitch coefficients against time, the paper's two
    tabulated points marked."""
    fig, axes = plt.subplots(4, 2, figsize=(10, 10), sharex=True, constrained_layout=True)
    t = np.linspace(*table.span, 601)
    for ax, name in zip(axes.flat, _LABELS):
        label, unit = _LABELS[name]
        ax.plot(t, table.values(name, t), lw=1.5, label="reference vehicle")
        for tp, coeffs in PAPER_DESIGN_POINTS.items():
            ax.plot(tp, coeffs[name], "o", color="C3", ms=5, label="paper Tables 1-2" if tp == 60.0 else None)
        ax.set_ylabel(f"{label} [{unit}]")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(loc="best", fontsize=8)
    axes.flat[-1].axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("flight time [s]")
    axes[-2, 1].set_xlabel("flight time [s]")
    axes[-2, 1].xaxis.set_tick_params(labelbottom=True)
    fig.suptitle("Longitudinal dynamic coefficients (cf. paper Fig. 2)")
    return _save(fig, path)


def pitch_program_figure(program, path, t_end_s: float = 150.0) -> Path:
    """Fig. 3: commanded pitch attitude and pitch rate."""
    t = np.linspace(0.0, t_end_s, 1501)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True, constrained_layout=True)
    a1.plot(t, np.degrees(program.attitude(t)))
    a1.set_ylabel(r"$\theta_c$ [deg]")
    a2.plot(t, np.degrees(program.rate(t)), color="C1")
    a2.set_ylabel(r"$q_c$ [deg/s]")
    a2.set_xlabel("flight time [s]")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
    fig.suptitle("Desired pitch and pitch rate (cf. paper Fig. 3)")
    return _save(fig, path)


def disturbance_figure(t, w, path, wind=None, title="Exogenous disturbances (cf. paper Fig. 4)") -> Path:
    """Fig. 4: w1 (vz row) and w2 (error row); optionally the wind used."""
    rows = 3 if wind is not None else 2
    fig, axes = plt.subplots(rows, 1, figsize=(8, 2.6 * rows), sharex=True, constrained_layout=True)
    axes[0].plot(t, w[:, 0])
    axes[0].set_ylabel("$w_1$ [m/s²]")
    axes[1].plot(t, np.degrees(w[:, 1]), color="C1")
    axes[1].set_ylabel("$w_2$ [deg/s²]")
    if wind is not None:
        axes[2].plot(t, wind, color="C2")
        axes[2].set_ylabel("normal wind [m/s]")
    axes[-1].set_xlabel("flight time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return _save(fig, path)

