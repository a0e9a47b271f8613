"""Optimal state-feedback γ on COMPleib: lvhinf's certified search vs an LMI.

Run:  python benchmarks/compare_lmi.py [--max-states N] > docs/compleib_state_feedback.md

For each COMPleib problem whose assumptions hold, prints lvhinf's bracket
``[γ_lower, γ_opt]``, the LMI optimum (bounded real lemma, cvxpy + Clarabel,
see tests/lmi_reference.py), the closed-loop norm the LMI's own controller
reaches (by lvhinf.hinf_norm), and the relative difference. γ_lower must never
exceed the LMI controller's norm: that is the check of the infeasibility
claim. Problems with imaginary-axis zeros are included: their infimum is not
attained (marked "not attained"; γ_lower is then only σ̄(D11)); the levels a
search could not decide are listed. Needs the ``test`` extra.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from lmi_reference import lmi_state_feedback  # noqa: E402
from reference_data import compleib_names, compleib_problem, state_feedback_args  # noqa: E402

from lvhinf import AssumptionError, LvhinfError, hinf_norm, hinf_state_feedback  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-states", type=int, default=60)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    print("| problem | nx | γ_lower | γ_opt | γ_LMI (status) | ‖T(K_LMI)‖∞ | (γ_LMI − γ_opt)/γ_opt | γ_lower ≤ ‖T(K_LMI)‖ | lvhinf s | LMI s | note |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    counts = {"agree": 0, "lmi_worse": 0, "assumption": 0, "lmi_failed": 0, "violations": 0, "not_attained": 0,
              "undecided": 0}
    for name in compleib_names():
        p = compleib_problem(name)
        nx = p["A"].shape[0]
        if nx > args.max_states:
            continue
        sf = state_feedback_args(p)
        t0 = time.perf_counter()
        try:
            r = hinf_state_feedback(*sf)
        except AssumptionError:
            counts["assumption"] += 1
            continue
        except LvhinfError as exc:
            print(f"| {name} | {nx} | {type(exc).__name__} | | | | | | | | |")
            continue
        t_ours = time.perf_counter() - t0
        note = "not attained (imaginary-axis zeros)" if not r.attained else ""
        if r.gamma_undecided is not None:
            note = f"undecided {r.gamma_undecided[0]:.6g} to {r.gamma_undecided[1]:.6g}"
        counts["not_attained"] += not r.attained
        counts["undecided"] += r.gamma_undecided is not None
        t0 = time.perf_counter()
        lmi = lmi_state_feedback(*sf)
        t_lmi = time.perf_counter() - t0
        if not np.all(np.isfinite(lmi.K)):
            counts["lmi_failed"] += 1
            print(f"| {name} | {nx} | {r.gamma_lower:.6g} | {r.gamma_opt:.6g} | failed | | | | {t_ours:.2f} | "
                  f"{t_lmi:.2f} | {note} |")
            continue
        A, B1, B2, C1, D12, D11 = sf
        lmi_norm = hinf_norm(A - B2 @ lmi.K, B1, C1 - D12 @ lmi.K, D11)
        ok = r.gamma_lower <= lmi_norm * (1 + 1e-8)
        counts["violations"] += not ok
        rel = (lmi.gamma - r.gamma_opt) / r.gamma_opt if r.gamma_opt > 0 else float("nan")
        if lmi.status == "optimal" and abs(rel) <= 2e-4:
            counts["agree"] += 1
        elif rel > 0:
            counts["lmi_worse"] += 1
        print(
            f"| {name} | {nx} | {r.gamma_lower:.6g} | {r.gamma_opt:.6g} | {lmi.gamma:.6g} ({lmi.status}) "
            f"| {lmi_norm:.6g} | {rel:+.1e} | {'yes' if ok else '**NO**'} | {t_ours:.2f} | {t_lmi:.2f} | {note} |"
        )
    print()
    print(
        f"Summary: {counts['agree']} agree within 2e-4 with an 'optimal' LMI; {counts['lmi_worse']} where the "
        f"LMI is worse (higher); {counts['lmi_failed']} where the LMI solver failed; "
        f"{counts['assumption']} with a violated assumption (AssumptionError); {counts['not_attained']} whose "
        f"infimum is not attained (imaginary-axis zeros); {counts['undecided']} with levels left undecided; "
        f"{counts['violations']} violations of γ_lower ≤ ‖T(K_LMI)‖∞."
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
