"""Rendering of the comparison: the verdict sentence is chosen from the
verdict fields (a synthetic verdict: the rendering, not the study)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from lvhinf.report.compare import LABELS, verdict_text
from lvhinf.studies.common import WorstMargin
from lvhinf.studies.comparison import CONTROLLERS, ComparisonVerdict


@pytest.fixture()
def verdict():
    """Synthetic: both fixed laws lost, the time-varying ones kept, the schedule below its PM requirement."""
    return ComparisonVerdict(
        fixed_lost=("paper_lti", "output_feedback"), fixed_kept=(),
        varying_lost=(), varying_kept=("paper_ltv", "scheduled", "rde"),
        schedule_worst_pm=WorstMargin("rigid_pm_deg", 12.0, 80.0), pm_requirement_deg=30.0, schedule_meets_pm=False,
        schedule_peak_rate_deg_s=18.0, rate_limit_deg_s=25.0, schedule_rate_fraction=18.0 / 25.0,
        best_pm_kept="paper_ltv", best_pm_kept_deg=49.0,
    )


def test_labels_cover_the_controllers_in_order():
    assert tuple(LABELS) == CONTROLLERS


def test_the_lost_laws_sentence_follows_the_verdict(verdict):
    text = verdict_text(verdict)
    assert "Both fixed LTI designs" in text and "lose the vehicle: one gain cannot hold this flight" in text
    assert "The time-varying laws fly it" in text
    kept = replace(verdict, fixed_lost=(), fixed_kept=("paper_lti", "output_feedback"))
    assert "keep the vehicle: one gain can hold this flight" in verdict_text(kept)
    assert "cannot hold" not in verdict_text(kept)
    mixed = replace(verdict, fixed_lost=("output_feedback",), fixed_kept=("paper_lti",),
                    varying_lost=("rde",), varying_kept=("paper_ltv", "scheduled"))
    text = verdict_text(mixed)
    assert f"{LABELS['output_feedback']} loses the vehicle and {LABELS['paper_lti']} keeps it" in text
    assert f"{LABELS['rde']} loses it" in text and "The time-varying laws fly it" not in text


def test_the_optimal_gamma_sentence_follows_the_verdict(verdict):
    text = verdict_text(verdict)
    assert "is not the best autopilot here" in text and "misses the requirement" in text
    assert "12°" in text and "18 deg/s (limit 25)" in text
    best = replace(verdict, schedule_meets_pm=True, best_pm_kept="scheduled", best_pm_kept_deg=12.0)
    text = verdict_text(best)
    assert "not the best autopilot" not in text and "largest worst PM of the laws that keep the vehicle" in text
    lost = replace(verdict, varying_kept=("paper_ltv", "rde"), varying_lost=("scheduled",))
    assert "the optimal-γ schedule loses the vehicle" in verdict_text(lost)
