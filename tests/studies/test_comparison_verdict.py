"""The comparison's verdicts are computed from its per-controller outcomes
(synthetic outcomes here: the verdict logic, not the flights)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from lvhinf.analysis.margins import MarginRequirements
from lvhinf.studies.common import WorstMargin
from lvhinf.studies.comparison import CONTROLLERS, FIXED_GAIN, ControllerOutcome, comparison_verdict


def _outcome(key, *, lost=(), pm=40.0, rate=5.0):
    return ControllerOutcome(key=key, time_varying=key not in FIXED_GAIN, design_gamma=None, flights={},
                             margins=None, worst_rigid_pm=WorstMargin("rigid_pm_deg", pm, 0.0),
                             frozen_norm=np.array([1.0]), max_frozen_norm=1.0, lost_in=tuple(lost),
                             peak_delta_rate_deg_s=rate)


def _outcomes(**changes):
    out = {k: _outcome(k) for k in CONTROLLERS}
    for key, kwargs in changes.items():
        out[key] = _outcome(key, **kwargs)
    return out


def test_lost_and_kept_laws_are_sorted_by_kind():
    v = comparison_verdict(_outcomes(paper_lti={"lost": ("paper",)}, rde={"lost": ("wind",)}),
                           MarginRequirements(), 25.0)
    assert v.fixed_lost == ("paper_lti",) and v.fixed_kept == ("output_feedback",)
    assert v.varying_lost == ("rde",) and v.varying_kept == ("paper_ltv", "scheduled")


def test_the_schedule_verdicts_follow_its_margin_and_rate():
    req = MarginRequirements()
    poor = comparison_verdict(_outcomes(scheduled={"pm": req.rigid_pm_deg - 1.0, "rate": 20.0}), req, 25.0)
    assert not poor.schedule_meets_pm and poor.optimal_gamma_not_best
    assert poor.schedule_rate_fraction == 20.0 / 25.0
    best = comparison_verdict(_outcomes(scheduled={"pm": 80.0}), req, 25.0)
    assert best.schedule_meets_pm and best.best_pm_kept == "scheduled" and not best.optimal_gamma_not_best
    beaten = comparison_verdict(_outcomes(scheduled={"pm": 35.0}, paper_ltv={"pm": 50.0}), req, 25.0)
    assert beaten.schedule_meets_pm and beaten.best_pm_kept == "paper_ltv" and beaten.optimal_gamma_not_best
    # A lost law does not count as the best, whatever its margin.
    lost = comparison_verdict(_outcomes(scheduled={"pm": 35.0}, paper_lti={"pm": 90.0, "lost": ("paper",)}), req, 25.0)
    assert lost.best_pm_kept != "paper_lti"
    assert replace(best, schedule_meets_pm=False).optimal_gamma_not_best
