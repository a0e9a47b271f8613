"""The shaped pitch program beside the paper's: attitude, angle of attack,
q̄α and δ with the attitude tracked perfectly (on the nominal coefficients,
or on the nonlinear plant for a program designed there)."""

from __future__ import annotations

import numpy as np

from lvhinf.report._common import save, wrap_title


def program_figure(design, path):
    """Four panels against flight time for a :class:`~lvhinf.studies.trajectory.ProgramDesign`."""
    import matplotlib.pyplot as plt

    t0, t1 = design.table.span
    t = np.arange(0.0, t1 + 1e-9, 0.05)
    (a0, d0, q0), (a1, d1, q1) = design.responses(t)
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True, constrained_layout=True)
    rows = [("pitch attitude θc [deg]", np.degrees(design.base.attitude(t)), np.degrees(design.program.attitude(t))),
            ("angle of attack α [deg]", np.degrees(a0), np.degrees(a1)),
            ("q̄α [Pa deg]", q0 * np.degrees(a0), q1 * np.degrees(a1)),
            ("gimbal angle δ [deg]", np.degrees(d0), np.degrees(d1))]
    for ax, (label, before, after) in zip(axes, rows, strict=True):
        ax.plot(t, before, lw=1.2, label="paper's program")
        ax.plot(t, after, lw=1.2, label=f"shaped: {design.program.note}")
        ax.set_ylabel(label, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("flight time [s]")
    b, a = design.before, design.after
    fig.suptitle(wrap_title(
        f"Pitch program shaped for near-zero α through high q̄ (attitude tracked perfectly, "
        + ("the nonlinear plant's physics and air-relative α" if design.plant == "nonlinear" else
           "nominal coefficients" + (", re-derived along it" if design.rederived else ""))
        + f"): peak q̄α {b['peak_qbar_alpha_pa_deg']:.0f} -> "
        f"{a['peak_qbar_alpha_pa_deg']:.0f} Pa deg, peak δ {b['peak_delta_deg']:.2f} -> {a['peak_delta_deg']:.2f} deg"),
        fontsize=10)
    return save(fig, path)
