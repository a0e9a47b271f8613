"""The numbers of ``lvhinf reproduce`` and ``lvhinf compare`` against the golden
files captured from the code before the studies/kernel redesign.

Source of the expected numbers: tests/data/golden/reproduce.json.gz and
compare.json.gz, written by tests/data/golden/capture.py at commit 43e7e53
(the one exception to "no copies of code output in tests": they are the
reference the redesign is held to). File paths and timings are not compared.
A mismatch in a flight number may come from the simulation kernel rather than
the studies: the message names the JSON path of the first differing number.

Five documented exceptions to the 1e-9 rule, where the old code was the
less exact one or reported what it should not have:

* a diverged flight (its states beyond the divergence limit) has no figures
  now: its RMS, peaks and time on the rate limit are None, where the old code
  reported the numbers of the blow-up; its times (divergence, loss of
  control) are still compared.

* the optimal-γ schedule: the old search counted a level whose Riccati
  solution failed a numerical check (or whose controller missed its
  certificate) as infeasible; now only a proven existence failure is (issue
  13: the old lower bound was unsound). Some brackets of the schedule's
  151 searches therefore end one bisection step apart (γ_lower, γ_opt to
  SCHEDULE_GAMMA_RTOL, inside the search's rtol of 1e-4), which moves the
  gains designed 1 % above γ_opt by up to 0.4 % and the scheduled law's
  flights (peak δ̇ by up to 0.2 %, the rate-error histories pointwise by
  up to 2 % of their peak; the new brackets are the lower ones) and margins: the gamma curve, its gains
  and the scheduled law's rows, margins and frozen norms agree to
  SCHEDULE_RTOL, its histories to SCHEDULE_HISTORY_ATOL.
* loss of control: the old code took the first *recorded* sample (every
  0.05 s) beyond 10°; the kernel now reports the first integration step
  (2 ms). So the golden time is the kernel's rounded up to the record grid:
  new <= golden < new + 0.05 s.
* the output-feedback law: its design's γ_opt is now a level whose own
  central controller certifies with no slack (issue 13; the old search's
  controller could miss γ_opt by round-off), 3.7e-5 higher (OF_DESIGN_RTOL).
  That is a different controller (on flights that lose the vehicle it loses
  it about 1 s later; its worst rigid PM is 1.63°, not 1.52°), and the old
  code flew it with SciPy's RK45 besides. So only its design γ is compared to
  the golden file; its flights are checked against an independent DOP853
  integration (tests/sim/test_dynamic.py), its synthesis against SB10AD
  (tests/core/test_output_feedback.py).

Three tolerances follow the libraries, not the code (found when SciPy 1.17,
with its rewritten SLSQP and LSODA, replaced the version of the capture):

* the RDE law: its Riccati differential equation is integrated by SciPy's
  LSODA to rtol 1e-8, and a new LSODA takes other steps within that
  tolerance: its figures, margins and frozen norms agree to RDE_RTOL, its
  histories pointwise to RDE_ATOL;
* the weight recovery's own figures (the worst deviation from the printed
  digits, the diagonal weight's, the printed X's residual) are optimiser
  results: to RECOVERY_RTOL (the weight itself is the shipped constant, which
  the reproduction certifies against the recovery, so every number derived
  from it is still held to 1e-9);
* histories near zero: to HISTORY_ATOL (1e-13 rad, round-off of NumPy's sums).

And one change of meaning (issue 21): an unstable frozen loop has no delay
margin, None where the golden file has 0.0.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

from lvhinf._files import json_safe as _json_safe

GOLDEN = Path(__file__).resolve().parents[1] / "data" / "golden"
RTOL = 1e-9
RECORD_DT_S = 0.05
OF_RTOL = 1e-3
OF_ATOL = 1e-6
OF_BLOWUP_RTOL = 1e-3
OF_HISTORY_S = 20.0
OF_DESIGN_RTOL = 1e-4
SCHEDULE_GAMMA_RTOL = 1e-4
SCHEDULE_RTOL = 5e-3
SCHEDULE_ATOL = 1e-6
SCHEDULE_HISTORY_ATOL = 5e-4  # rad/s and rad: 2 % of the scheduled flights' peak rate error (0.022 rad/s)
RDE_RTOL = 1e-5
RDE_ATOL = 1e-8  # rad/s and rad: 5e-7 of the RDE flights' peak rate error
RECOVERY_RTOL = 1e-6
RECOVERY_FIGURES = ("max_half_units", "diagonal_weight_max_half_units", "published_X_residual")
HISTORY_ATOL = 1e-13
#: The figures a diverged flight does not report (first exception).
DIVERGED_HAS_NO = ("rms_rate_error_deg_s", "peak_rate_error_deg_s", "peak_pitch_error_deg", "peak_delta_deg",
                   "peak_delta_rate_deg_s", "time_at_rate_limit_s", "peak_normal_velocity_m_s", "peak_alpha_deg",
                   "peak_qbar_alpha_pa_deg")
#: The histories the capture script stored (NaN after a divergence written as 1e300).
HISTORY_NAMES = ("e", "int_e", "vz", "delta", "delta_dot", "delta_c", "q_measured")


def _load(name: str) -> dict:
    with gzip.open(GOLDEN / name, "rt", encoding="utf-8") as handle:
        return json.load(handle)


def _tolerance(path: str) -> tuple[float, float]:
    if ":rde:" in path or path.startswith(("margins/rde/", "frozen_norm/rde", "flight_histories/rde/")):
        return RDE_RTOL, RDE_ATOL
    if path.startswith("designs/") and path.rsplit("/", 1)[-1] in RECOVERY_FIGURES:
        return RECOVERY_RTOL, 0.0
    if path == "design_gamma/output_feedback":
        return OF_DESIGN_RTOL, 0.0
    if path.startswith("gamma_curve/gamma"):
        return SCHEDULE_GAMMA_RTOL, 0.0
    if path.startswith("flight_histories/scheduled/"):
        return SCHEDULE_RTOL, SCHEDULE_HISTORY_ATOL
    if path.startswith("gamma_curve/K") or ":scheduled:" in path or path.startswith(
            ("margins/scheduled/", "frozen_norm/scheduled")):
        return SCHEDULE_RTOL, SCHEDULE_ATOL
    if "output_feedback" not in path:
        return RTOL, (HISTORY_ATOL if path.startswith(("flight_histories/", "histories/")) else 0.0)
    blowup = path.startswith("rows[") and path.rsplit("/", 1)[-1].startswith(("rms_", "peak_"))
    return (OF_BLOWUP_RTOL if blowup else OF_RTOL), OF_ATOL


def _old_dynamic_rows_on_the_kernel_span(rows: list, span_s: float) -> list:
    """The golden output-feedback rows with the RMS on the whole flight's span
    and the path tag that selects the old path's tolerance (module docstring)."""
    out = []
    for row in rows:
        if row["controller"] == "output_feedback":
            row = dict(row)
            if row["diverged_at_s"] is not None:
                row["rms_rate_error_deg_s"] *= math.sqrt(row["diverged_at_s"] / span_s)
        out.append(row)
    return out


def assert_matches(expected, actual, path: str = "") -> None:
    """Every number of ``expected`` in ``actual`` to RTOL (see the module
    docstring for the two exceptions); keys only ``actual`` has are ignored."""
    if "output_feedback" in path and path != "design_gamma/output_feedback":
        return  # the law changed (module docstring): checked independently elsewhere
    if path.endswith("loss_of_control_s") and isinstance(expected, (int, float)) and isinstance(actual, (int, float)):
        assert actual <= expected + 1e-9 < actual + RECORD_DT_S + 2e-9, \
            f"{path}: {actual!r} is not the golden {expected!r} (on the 0.05 s record grid) to the step"
        return
    if "delay_margin_s" in path and expected == 0.0 and actual is None:
        return  # an unstable loop's delay margin: none, not zero (module docstring)
    if isinstance(expected, dict):
        assert isinstance(actual, dict), f"{path}: expected a mapping, got {type(actual).__name__}"
        diverged = actual.get("diverged_at_s") is not None
        for key, value in expected.items():
            assert key in actual, f"{path}/{key}: missing"
            if diverged and key in DIVERGED_HAS_NO:
                assert actual[key] is None, f"{path}/{key}: a diverged flight reports {actual[key]!r}"
                continue
            assert_matches(value, actual[key], f"{path}/{key}")
    elif isinstance(expected, list):
        assert isinstance(actual, (list, tuple)), f"{path}: expected a list, got {type(actual).__name__}"
        assert len(actual) == len(expected), f"{path}: length {len(actual)}, golden {len(expected)}"
        for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
            assert_matches(e, a, f"{path}[{i}]")
    elif isinstance(expected, bool) or expected is None or isinstance(expected, str):
        assert actual == expected, f"{path}: {actual!r}, golden {expected!r}"
    else:
        assert isinstance(actual, (int, float)) and not isinstance(actual, bool), f"{path}: {actual!r} is no number"
        rtol, atol = _tolerance(path)
        assert math.isclose(actual, expected, rel_tol=rtol, abs_tol=atol), f"{path}: {actual!r}, golden {expected!r}"


def _history(values) -> list:
    return np.nan_to_num(np.asarray(values, float), nan=1e300).tolist()


@pytest.fixture(scope="module")
def reproduction_payload(reproduction):
    from lvhinf.report.reproduction_report import ReportFiles, to_json

    rep = reproduction
    payload = _json_safe(to_json(rep, ReportFiles(figures=[], tables=[], report=Path("report.md"))))
    payload["histories"] = {
        f"{key}/{which}": {name: _history(getattr(f, which).result.histories[name][:, 0]) for name in HISTORY_NAMES}
        for key, f in rep.flights.items() for which in ("full", "window")
    }
    return payload


@pytest.mark.parametrize("part", ["designs", "simulations", "margins", "frozen_unstable_intervals_s", "cross_checks",
                                  "histories"])
def test_reproduce_numbers_are_the_golden_ones(reproduction_payload, part):
    golden = _load("reproduce.json.gz")
    assert set(golden) == {"designs", "simulations", "margins", "frozen_unstable_intervals_s", "cross_checks",
                           "histories"}  # the parametrisation covers the whole file
    assert_matches(golden[part], reproduction_payload[part], part)


def test_the_comparison_checker_sees_a_difference():
    with pytest.raises(AssertionError, match="a/b"):
        assert_matches({"a": {"b": 1.0}}, {"a": {"b": 1.0 + 1e-6}})
    with pytest.raises(AssertionError, match="missing"):
        assert_matches({"a": None}, {})


def test_compare_numbers_are_the_golden_ones():
    from lvhinf.report.compare import comparison_rows, notes
    from lvhinf.studies.comparison import compare_controllers

    golden = _load("compare.json.gz")
    c = compare_controllers()
    g = c.gamma_curve
    actual = _json_safe({
        "rows": comparison_rows(c),
        "notes": notes(c),
        "gamma_curve": {"times_s": g.times.tolist(), "gamma_lower": g.gamma_lower.tolist(),
                        "gamma_opt": g.gamma_opt.tolist(), "gamma": g.gamma.tolist(), "K": g.K.tolist()},
        "frozen_norm": {k: o.frozen_norm.tolist() for k, o in c.controllers.items()},
        "margins": {k: {name: o.margins.series(name).tolist() for name in
                        ("rigid_pm_deg", "rigid_gm_db", "aero_gm_db", "delay_margin_s", "disk_alpha")}
                    | {"stable": o.margins.stable.tolist()} for k, o in c.controllers.items()},
        "design_gamma": {k: o.design_gamma for k, o in c.controllers.items()},
        "flight_histories": {f"{k}/{s}": {"t": f.t.tolist(), "e": f.e.tolist(), "int_e": f.pitch_error.tolist()}
                             for k, o in c.controllers.items() for s, f in o.flights.items()},
    })
    assert set(golden) == set(actual)
    golden["rows"] = _old_dynamic_rows_on_the_kernel_span(golden["rows"], span_s=150.0)
    for i, row in enumerate(golden["rows"]):
        assert_matches(row, actual["rows"][i], f"rows[{i}:{row['controller']}:{row['scenario']}]")
    # The old dynamic path's histories end where it stopped; the kernel's go on
    # to the end of the flight with NaN after the divergence.
    for key, history in golden["flight_histories"].items():
        if key.startswith("output_feedback/"):  # the law changed (module docstring): not compared
            actual["flight_histories"][key] = golden["flight_histories"][key] = {}
    for part in golden:
        if part != "rows":
            assert_matches(golden[part], actual[part], part)
