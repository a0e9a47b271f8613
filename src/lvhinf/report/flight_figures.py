"""Figure of one flight, like the paper's Figs. 5-6: pitch angle, pitch-rate
error and servo command."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["flight_figure"]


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
    diverged = result.summary.flight(flight)["diverged_at_s"]
    if diverged is not None:
        # Scale the axes to the flight before the blow-up, so it stays readable.
        calm = t < diverged - 10.0
        for ax, keys in ((a1, ("theta", "theta_c")), (a2, ("e",)), (a3, ("delta_c", "delta"))):
            ax.axvline(diverged, color="red", lw=0.8)
            if np.any(calm):
                values = np.degrees(np.concatenate([h[k][calm] for k in keys]))
                lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
                pad = 0.5 * (hi - lo) + 1e-3
                ax.set_ylim(lo - pad, hi + pad)
        a1.set_title(f"loop diverged at t = {diverged:.1f} s (red line): the gain does not stabilise the vehicle; "
                     "axes clipped to the flight before it", fontsize=8, color="red")
    fig.suptitle(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
