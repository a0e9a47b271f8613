"""Figures of a flight on the nonlinear plant: attitude, rate error,
deflection, angle of attack, q̄α and normal load factor, with the linear
Eq. 11 flight of the same controller and disturbance beside it."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lvhinf.report._common import save as _save  # noqa: E402

__all__ = ["nonlinear_flight_figure"]


def nonlinear_flight_figure(result, linear, path, *, title: str, flight: int = 0) -> Path:
    """Six panels of flight ``flight``; ``linear`` (or None) is drawn dashed."""
    h = {k: v[:, flight] for k, v in result.histories.items()}
    lin = None if linear is None else {k: v[:, flight] for k, v in linear.histories.items()}
    t = result.t
    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5), sharex=True, constrained_layout=True)
    (a_th, a_al), (a_e, a_qa), (a_d, a_nz) = axes

    def pair(ax, key, scale, label, linear_key=None):
        ax.plot(t, scale * h[key], color="C0", lw=1.0, label="nonlinear")
        if lin is not None and (linear_key or key) in lin:
            ax.plot(linear.t, scale * lin[linear_key or key], "--", color="C1", lw=1.0, label="linear Eq. 11")
        ax.set_ylabel(label)

    deg = 180.0 / np.pi
    a_th.plot(t, deg * h["theta_c"], ":", color="0.4", lw=1.0, label=r"command $\theta_c$")
    pair(a_th, "theta", deg, "pitch attitude [deg]")
    pair(a_e, "e", deg, r"rate error $e = q_c - q$ [deg/s]")
    pair(a_d, "delta", deg, r"deflection $\delta$ [deg]")
    a_al.plot(t, deg * h["alpha"], color="C0", lw=1.0, label="nonlinear (air-relative)")
    if lin is not None and "alpha" in lin:
        a_al.plot(linear.t, deg * lin["alpha"], "--", color="C1", lw=1.0,
                  label=r"linear Eq. 11: $v_z/V$ (inertial: no wind in it)")
    a_al.set_ylabel(r"angle of attack $\alpha$ [deg]")
    a_qa.plot(t, h["qbar"] * deg * h["alpha"] / 1e3, color="C0", lw=1.0, label="nonlinear")
    if lin is not None and "alpha" in lin:
        qbar_lin = np.interp(linear.t, t, h["qbar"])  # the nominal trajectory's q̄ (Eq. 11 has no altitude)
        a_qa.plot(linear.t, qbar_lin * deg * lin["alpha"] / 1e3, "--", color="C1", lw=1.0,
                  label=r"linear Eq. 11 ($\bar q\,v_z/V$)")
    a_qa.set_ylabel(r"$\bar q\,\alpha$ [kPa deg]")
    a_nz.plot(t, h["load_factor"], color="C0", lw=1.0)
    a_nz.set_ylabel(r"normal load factor $n_z$ [g]")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("flight time [s]")
    for ax in (a_th, a_al, a_qa):
        ax.legend(loc="best", fontsize=7)
    fig.suptitle(title)
    return _save(fig, Path(path))
