"""``--controller FILE``: a law written to a file flies, analyses and
campaigns exactly as the built-in law it was written from."""

from __future__ import annotations

import json

import numpy as np
import pytest

import lvhinf
from lvhinf.cli.main import main
from lvhinf.control.controller_file import write_controller
from lvhinf.control.paper import paper_ltv_controller


@pytest.fixture(scope="module")
def ltv_file(tmp_path_factory):
    # tabulated on the table's own 0.5 s grid and linear in between: a law of its own, close to the formula
    table = lvhinf.reference_vehicle()
    path = tmp_path_factory.mktemp("c") / "ltv_table.json"
    return write_controller(path, paper_ltv_controller(table), span=table.span, tabulate_s=0.05)


def _json(capsys):
    return json.loads(capsys.readouterr().out)


def test_simulate_a_file_is_the_written_law(tmp_path, capsys, ltv_file):
    assert main(["simulate", "--controller", str(ltv_file), "--out", str(tmp_path), "--json"]) == 0
    from_file = _json(capsys)
    assert from_file["controller"] == "ltv_table" and from_file["controller_file"] == str(ltv_file)
    assert (tmp_path / "flight_ltv_table.csv").exists()
    assert main(["simulate", "--controller", "ltv", "--out", str(tmp_path), "--json"]) == 0
    built_in = _json(capsys)
    for key in ("rms_rate_error_deg_s", "peak_pitch_error_deg", "peak_delta_deg"):
        assert from_file["summary"][key] == pytest.approx(built_in["summary"][key], rel=2e-3)


def test_margins_of_a_file_equal_the_laws_at_a_table_time(tmp_path, capsys, ltv_file):
    # at a multiple of the tabulation step the file's gain is the formula's to the last bits
    runs = []
    for law in (str(ltv_file), "ltv"):
        assert main(["margins", "--controller", law, "--time", "60", "--servo", "--gyro", "--out", str(tmp_path),
                     "--json"]) == 0
        runs.append(_json(capsys))
    for key in ("rigid_pm_deg", "aero_gm_db", "rigid_gm_db", "delay_margin_s"):
        assert runs[0][key] == pytest.approx(runs[1][key], rel=1e-9)


def test_campaign_of_a_file_flies_its_controller(tmp_path, capsys):
    from lvhinf.control.paper import paper_lti_controller

    path = write_controller(tmp_path / "lti_copy.json", paper_lti_controller())
    args = ["--n", "8", "--seed", "4", "--chunk", "4", "--json"]
    assert main(["campaign", "--controller", str(path), "--out", str(tmp_path / "a")] + args) == 0
    a = _json(capsys)
    assert main(["campaign", "--controller", "lti", "--out", str(tmp_path / "b")] + args) == 0
    b = _json(capsys)
    assert a["controller"] == "lti_copy"
    for key in ("flights_failed", "success_lower_bound"):
        assert a[key] == b[key]
    # resumes by the same file; another file's text is another campaign
    assert main(["campaign", "--controller", str(path), "--out", str(tmp_path / "a")] + args) == 0
    capsys.readouterr()
    other = write_controller(tmp_path / "lti_copy.json", np.array([[1.0, 2.0, 0.0]]))
    assert main(["campaign", "--controller", str(other), "--out", str(tmp_path / "a")] + args) == 2
    assert "holds a different campaign" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["simulate", "campaign", "margins"])
def test_unknown_law_or_bad_file_is_one_line(tmp_path, capsys, command):
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    extra = {"simulate": [], "campaign": ["--n", "2"], "margins": ["--time", "60"]}[command]
    for law, message in (("nonsense", "unknown controller"), (str(bad), "not valid JSON"),
                         (str(tmp_path / "none.json"), "does not exist")):
        assert main([command, "--controller", law, "--out", str(tmp_path / "o")] + extra) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_schedule_outside_the_flight_is_refused(tmp_path, capsys):
    from lvhinf.control.controllers import scheduled_gain

    path = write_controller(tmp_path / "late.json", scheduled_gain([1040.0, 1060.0], [[1.0, 2.0, 0.0]] * 2, name="late"))
    assert main(["simulate", "--controller", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "does not overlap the flight" in capsys.readouterr().err
