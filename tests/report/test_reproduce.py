"""``lvhinf reproduce``: the report, the JSON contract, and the reproduced
numbers against the paper's printed ones and independent computations."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import re
from pathlib import Path

import control
import numpy as np
import pytest

from lvhinf.cli.main import main
from lvhinf.control.paper import PAPER_K_LTI, PAPER_X_LTI, PAPER_X_LTV
from lvhinf.report.reproduction_report import REPORT_SECTIONS
from lvhinf.vehicle import paper_coefficients, tracking_error_plant

HALF_UNIT = 5e-5  # half of the paper's fourth decimal


@pytest.fixture(scope="module")
def rep(reproduction):
    """The reproduction, computed once for the session (tests/conftest.py)."""
    return reproduction


@pytest.fixture(scope="module")
def run(tmp_path_factory, rep):
    """``lvhinf reproduce --json`` on the computed reproduction."""
    out = tmp_path_factory.mktemp("reproduction")
    buffer = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(buffer):
        mp.setattr("lvhinf.studies.reproduction.reproduce", lambda **_: rep)
        code = main(["reproduce", "--out", str(out), "--json"])
    assert code == 0
    # Strict JSON: no NaN or Infinity tokens (JavaScript and jq-strict readers refuse them).
    def refuse(token):
        raise AssertionError(f"non-standard JSON token {token}")

    return out, json.loads(buffer.getvalue(), parse_constant=refuse)


def test_json_has_every_key(run):
    _, data = run
    for key in ("designs", "simulations", "figures", "report", "margins"):
        assert key in data
    for name in ("lti", "ltv"):
        d = data["designs"][name]
        for key in ("time_s", "gamma", "X", "K", "paper", "gamma_opt", "closed_loop_hinf_norm"):
            assert key in d, (name, key)
        assert np.shape(d["X"]) == (3, 3) and np.shape(d["K"]) == (1, 3)
        assert "X" in d["paper"]
        s = data["simulations"][name]
        for key in ("rms_rate_error_deg_s", "peak_rate_error_deg_s", "peak_pitch_error_deg", "peak_delta_deg"):
            # A diverged flight (the paper's LTI gain over the whole flight) has no figures.
            assert (s[key] is None) if s["diverged_at_s"] is not None else np.isfinite(s[key]), (name, key)
    assert "K" in data["designs"]["lti"]["paper"]
    assert (data["designs"]["lti"]["time_s"], data["designs"]["lti"]["gamma"]) == (60.0, 20.0)
    assert (data["designs"]["ltv"]["time_s"], data["designs"]["ltv"]["gamma"]) == (100.0, 7.8)


def test_published_gain_and_riccati_solutions_are_reproduced(run):
    """Eq. 15's K and Eqs. 12/14's X∞ within half a unit of the printed fourth
    decimal: the agreement the weight recovery achieves (0.69 and 0.41
    half-units), i.e. every printed digit."""
    _, data = run
    lti, ltv = data["designs"]["lti"], data["designs"]["ltv"]
    assert np.max(np.abs(np.array(lti["K"]) - PAPER_K_LTI)) <= HALF_UNIT
    assert np.max(np.abs(np.array(lti["X"]) - PAPER_X_LTI)) <= HALF_UNIT
    assert np.max(np.abs(np.array(ltv["X"]) - PAPER_X_LTV)) <= HALF_UNIT
    assert np.allclose(lti["paper"]["X"], PAPER_X_LTI) and np.allclose(lti["paper"]["K"], PAPER_K_LTI)


@pytest.mark.parametrize("name", ["lti", "ltv"])
def test_reported_norms_agree_with_slicot(run, name):
    """‖T_zw‖∞ of the reported design, recomputed from the JSON numbers alone
    with python-control / SLICOT AB13DD; the optimal γ lies below the paper's."""
    _, data = run
    d = data["designs"][name]
    plant = tracking_error_plant(paper_coefficients(d["time_s"]))
    C = np.array(d["weights"]["C"])
    C1 = np.vstack([C, np.zeros((1, 3))])
    D12 = np.array([[0.0], [0.0], [0.0], [1.0]])
    K = np.array(d["K"])
    T = control.ss(plant.A - plant.B @ K, plant.Bw, C1 - D12 @ K, np.zeros((4, 2)))
    assert control.norm(T, "inf") == pytest.approx(d["closed_loop_hinf_norm"], rel=1e-6)
    assert d["closed_loop_hinf_norm"] <= d["gamma"]
    assert d["gamma_opt_lower"] <= d["gamma_opt"] < d["gamma"]


def test_lti_gain_does_not_stabilise_table_1_and_the_flight_diverges(run):
    _, data = run
    plant = tracking_error_plant(paper_coefficients(100.0))
    assert np.max(np.linalg.eigvals(plant.A - plant.B @ PAPER_K_LTI).real) > 0  # independent of the tool
    cross = {c["controller"]: c for c in data["cross_checks"]}
    assert cross["lti"]["stable"] is False and cross["ltv"]["stable"] is True
    assert data["simulations"]["ltv"]["diverged_at_s"] is None
    assert 60.0 < data["simulations"]["lti"]["diverged_at_s"] < 150.0
    assert data["simulations"]["lti"]["window"]["diverged_at_s"] is None


def test_report_has_every_section_and_its_links_resolve(run):
    out, data = run
    report = Path(data["report"])
    assert report.parent == out
    text = report.read_text(encoding="utf-8")
    headings = re.findall(r"^#+ (.+)$", text, flags=re.MULTILINE)
    for section in REPORT_SECTIONS:
        assert section in headings, section
    for link in re.findall(r"\]\(([^)]+)\)", text):
        assert (out / link).is_file(), link
    for figure in data["figures"]:
        assert Path(figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data["figures"]) >= 6  # Figs. 2-6 and more
    # Every paper number of Eq. 15 and Table 1 appears beside ours.
    for printed in ("1.4141", "1.5804", "0.0024", "63.3031", "1827.8", "-6.2007"):
        assert printed in text
    assert "{" not in text.replace("{-", "")  # no unformatted placeholders (a missing f-prefix)


def test_tables_are_csv_with_headers(run):
    out, data = run
    for path in data["tables"]:
        with open(path, newline="") as handle:
            rows = list(csv.reader(handle))
        assert len(rows) >= 2 and all(len(r) == len(rows[0]) for r in rows), path


def test_text_output(tmp_path, capsys, monkeypatch, rep):
    monkeypatch.setattr("lvhinf.studies.reproduction.reproduce", lambda **_: rep)
    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for needle in ("weights recovered", "LTV flight", "LTI flight", "margins along the flight", "report:"):
        assert needle in out
    assert (tmp_path / "report.md").is_file()


def test_out_onto_a_file_is_an_input_error(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["reproduce", "--out", str(target)]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err


def test_margins_section_agrees_with_the_frozen_scan(run):
    """The margins sweep (servo + gyro) and the frozen-time scan are separate
    computations of the same loop: they must agree on where the LTI gain stops
    stabilising it."""
    _, data = run
    lti = data["margins"]["lti"]
    first_unstable = lti["times_s"][lti["stable"].index(False)]
    frozen = data["frozen_unstable_intervals_s"]["lti:servo + gyro"][0][0]
    assert abs(first_unstable - frozen) <= 2.0  # the margins grid is 2 s
    assert data["simulations"]["lti"]["loss_of_control_s"] > frozen


# -- the report's conclusions are chosen from the verdict fields ---------------------------------------------
# Each test renders a sentence from the computed reproduction, then from a copy
# with a verdict flipped (dataclasses.replace): the sentence must follow the field.


def _with_design(rep, key, **changes):
    from dataclasses import replace

    return replace(rep, designs={**rep.designs, key: replace(rep.designs[key], **changes)})


def test_the_paper_conclusion_sentence_follows_the_verdict(rep):
    from dataclasses import replace

    from lvhinf.report.reproduction_report import conclusion_sentence
    from lvhinf.studies.reproduction import Reason

    c = rep.conclusion
    text = conclusion_sentence(c)
    assert ("does not hold" in text) == (not c.holds)
    if c.reason is Reason.LTI_LOST_TRACKS_BETTER_BEFORE:
        assert "holds because" in text and f"{c.lti_lost_s:g} s" in text
    # (a flight that keeps the vehicle has its figures; the real LTI flight diverged and has none)
    flipped = replace(c, holds=False, reason=Reason.LTI_TRACKS_BETTER, lti_lost_s=None, lti_rms_deg_s=0.1)
    text = conclusion_sentence(flipped)
    assert "does not hold here" in text and "holds because" not in text
    assert f"{flipped.lti_rms_deg_s:.3f} vs {flipped.ltv_rms_deg_s:.3f}" in text
    lost = replace(c, holds=False, reason=Reason.LTV_LOST, ltv_lost_s=42.0)
    assert "the LTV flight is lost" in conclusion_sentence(lost) and "42 s" in conclusion_sentence(lost)
    kept = replace(c, holds=True, reason=Reason.LTV_TRACKS_BETTER, lti_lost_s=None, lti_rms_deg_s=0.2)
    assert conclusion_sentence(kept).startswith("The paper's conclusion") and "holds:" in conclusion_sentence(kept)


def test_which_law_tracks_better_follows_the_verdict(rep):
    from dataclasses import replace

    from lvhinf.report.reproduction_report import flights_sentence

    c = rep.conclusion
    name = {"lti": "the LTI gain", "ltv": "the LTV law"}
    assert f"{name[c.window.better]} tracks better" in flights_sentence(rep)
    swapped = replace(c.window, better=c.window.worse, worse=c.window.better,
                      better_rms_deg_s=c.window.worse_rms_deg_s, worse_rms_deg_s=c.window.better_rms_deg_s)
    text = flights_sentence(replace(rep, conclusion=replace(c, window=swapped, window_lti_stable=False)))
    assert f"{name[c.window.worse]} tracks better" in text
    assert "before the LTI loop loses stability" not in text and "although the LTI loop is unstable" in text


def test_the_lti_stability_sentences_follow_the_cross_check_and_the_scan(rep):
    from dataclasses import replace

    from lvhinf.report.reproduction_report import lti_stability_sentence, stability_claim_sentence

    cross = rep.cross_check("lti")
    assert ("does not stabilise" in lti_stability_sentence(rep)) == (not cross.stable)
    stable = replace(rep, cross_checks=tuple(replace(x, stable=not x.stable) if x.controller == "lti" else x
                                             for x in rep.cross_checks))
    assert ("does not stabilise" in lti_stability_sentence(stable)) == cross.stable
    assert ("and not at" in stability_claim_sentence(rep)) == (not cross.stable)
    never = replace(rep, frozen={**rep.frozen, "lti": replace(rep.frozen["lti"], first_unstable_s=None, unstable_s=())})
    text = stability_claim_sentence(never)
    assert "up to about" not in text and "along the" in text
    assert "stable along the whole flight" in lti_stability_sentence(never)


def test_gamma_and_lqr_sentences_follow_the_verdicts(rep):
    from lvhinf.report.reproduction_report import gamma_sentence

    binds = [d.gamma_binds for d in rep.designs.values()]
    assert ("γ does not bind" in gamma_sentence(rep)) == (not any(binds))
    both = _with_design(_with_design(rep, "lti", gamma_binds=True), "ltv", gamma_binds=True)
    assert "**γ binds.**" in gamma_sentence(both)
    one = _with_design(_with_design(rep, "lti", gamma_binds=True), "ltv", gamma_binds=False)
    assert "binds for the LTI design only" in gamma_sentence(one)
    lqr = [d.lqr_reproduces for d in rep.designs.values()]
    assert ("cannot confirm the paper's γ" in gamma_sentence(rep)) == all(lqr)
    told = _with_design(_with_design(rep, "lti", lqr_reproduces=False), "ltv", lqr_reproduces=False)
    assert "do tell the paper's γ" in gamma_sentence(told)


def test_weight_sentences_follow_the_verdicts(rep):
    from dataclasses import replace

    from lvhinf.report.reproduction_report import weights_differ_sentence, weights_sentence

    assert ("re-weighted" in weights_differ_sentence(rep)) == rep.weights.differ
    same = replace(rep, weights=replace(rep.weights, differ=not rep.weights.differ))
    assert ("re-weighted" in weights_differ_sentence(same)) == (not rep.weights.differ)
    exact = [d.printed_X_exact for d in rep.designs.values()]
    assert ("Neither printed X∞" in weights_sentence(rep)) == (not any(exact))
    both = _with_design(_with_design(rep, "lti", printed_X_exact=True), "ltv", printed_X_exact=True)
    assert "Both printed X∞ are" in weights_sentence(both)
    assert ("different weights" in weights_sentence(same)) == (not rep.weights.differ)


def test_the_frozen_drift_sentence_follows_the_verdict(rep):
    from dataclasses import replace

    from lvhinf.report.reproduction_report import frozen_sentence

    scan = rep.frozen["ltv"]
    assert ("a slow drift, not a divergence" in frozen_sentence(scan, "LTV law")) == scan.slow_drift
    fast = frozen_sentence(replace(scan, slow_drift=not scan.slow_drift), "LTV law")
    assert ("a slow drift, not a divergence" in fast) == (not scan.slow_drift)


def test_the_cli_summary_follows_the_verdicts(rep, tmp_path):
    from dataclasses import replace

    from lvhinf.report.reproduction_report import ReportFiles, summary_lines
    from lvhinf.studies.reproduction import Reason

    files = ReportFiles(figures=[], tables=[], report=tmp_path / "report.md")
    text = "\n".join(summary_lines(rep, files))
    assert ("LOST" in text) == rep.flights["lti"].full.figures.lost
    assert ("conclusion (LTV tracks well, LTI errors noticeable) holds" in text) == rep.conclusion.holds
    flipped = replace(rep, conclusion=replace(rep.conclusion, holds=False, reason=Reason.LTI_TRACKS_BETTER))
    text = "\n".join(summary_lines(flipped, files))
    assert "does NOT hold" in text and Reason.LTI_TRACKS_BETTER.value in text


def test_loss_of_control_has_one_definition(rep):
    """The flights' loss times are the kernel's, the first step with the pitch
    error beyond the limit: at most one record interval before the first
    recorded sample beyond it."""
    from lvhinf.studies.common import LOSS_OF_CONTROL_DEG

    for f in rep.flights.values():
        for flight in (f.full, f.window):
            beyond = np.flatnonzero(np.abs(flight.pitch_error) > np.radians(LOSS_OF_CONTROL_DEG))
            assert flight.figures.lost == bool(beyond.size)
            if beyond.size:
                lost = flight.figures.loss_of_control_s
                assert lost <= flight.t[beyond[0]] < lost + 0.05 + 1e-9
