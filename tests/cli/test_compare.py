"""``lvhinf compare``: five controllers, two scenarios, one table (slow: ~40 s)."""

from __future__ import annotations

import json

import pytest

from lvhinf.cli.main import main


@pytest.mark.slow
def test_compare_json(capsys, tmp_path):
    assert main(["compare", "--quick", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    rows = {(r["controller"], r["scenario"]): r for r in data["rows"]}
    assert len(rows) == 10
    # The paper's LTV law and the two time-varying H∞ designs fly the whole flight ...
    for key in ("paper_ltv", "scheduled", "rde"):
        for scenario in ("paper", "wind"):
            assert rows[(key, scenario)]["diverged_at_s"] is None, (key, scenario)
    # ... the two fixed LTI designs do not: one gain cannot hold the whole flight.
    for key in ("paper_lti", "output_feedback"):
        assert rows[(key, "paper")]["diverged_at_s"] is not None
    assert rows[("scheduled", "paper")]["max_frozen_hinf_norm"] < 2.5
    # The verdicts are those of the rows: a law is lost when some scenario loses control.
    lost = {k for (k, _), r in rows.items() if r["loss_of_control_s"] is not None}
    v = data["verdicts"]
    assert set(v["fixed_lost"]) | set(v["varying_lost"]) == lost
    assert set(v["fixed_lost"]) == {"paper_lti", "output_feedback"} and not v["varying_lost"]
    assert "lose the vehicle" in v["text"] and "The time-varying laws fly it" in v["text"]
    assert (tmp_path / "compare_tracking.png").is_file() and (tmp_path / "compare.csv").is_file()


@pytest.mark.slow
def test_reproduce_with_the_comparison_section(tmp_path, capsys):
    from lvhinf.report.reproduction_report import COMPARE_SECTION

    assert main(["reproduce", "--compare", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert f"## {COMPARE_SECTION}" in text
    assert (tmp_path / "figures" / "gamma_along_flight.png").is_file()
