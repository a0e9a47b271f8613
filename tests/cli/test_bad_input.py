"""One regression test per class of bad input a hostile trial found: each is
a named one-line error (exit 2), and nothing is left that looks complete."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lvhinf import InputError
from lvhinf.cli.main import main
from lvhinf.vehicle.table import PITCH

GOOD = {"time": [0.0, 150.0], "columns": {name: [1.0, 1.0] for name in PITCH}}


def _fails(argv, capsys, message: str, code: int = 2) -> None:
    try:
        got = main(argv)
    except SystemExit as exc:  # argparse's own usage error
        got = exc.code
    err = capsys.readouterr().err
    assert got == code, (argv, got, err)
    assert message in err, (argv, err)
    assert "internal error" not in err and "Traceback" not in err


def _json(tmp_path, doc, name="v.json"):
    path = tmp_path / name
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc), encoding="utf-8")
    return str(path)


@pytest.mark.parametrize(("doc", "message"), [
    ({**GOOD, "units": ["Zv"]}, "'units' must be an object"),
    ({**GOOD, "units": None}, "'units' must be an object"),
    ({**GOOD, "columns": [1, 2]}, "'columns' must be an object"),
    ({**GOOD, "source": 5}, "'source' must be a string"),
    ('{"time": ' + "[" * 5000 + "]" * 5000 + "}", "nested too deeply"),
    ('{"time": [' + "9" * 5000 + "]}", "cannot be read"),
    ({"time": [[0.0], [150.0]], "columns": {name: [[1.0], [1.0]] for name in PITCH}}, "flat array"),
])
def test_malformed_json_vehicles_are_named(tmp_path, capsys, doc, message):
    _fails(["design", "--time", "60", "--gamma", "20", "--vehicle", _json(tmp_path, doc)], capsys, message)


def test_a_csv_cell_beyond_the_field_limit_is_named(tmp_path, capsys):
    path = tmp_path / "v.csv"
    path.write_text("time [s],Zv [1/s]\n0," + "1" * 200_000 + "\n", encoding="utf-8")
    _fails(["design", "--time", "60", "--gamma", "20", "--vehicle", str(path)], capsys, "line 2: not CSV")


def test_an_over_long_path_is_named(tmp_path, capsys):
    _fails(["design", "--time", "60", "--gamma", "20", "--vehicle", str(tmp_path / ("a" * 300 + ".csv"))], capsys,
           "cannot be opened")
    _fails(["vehicle", "--out", str(tmp_path / ("b" * 300))], capsys, "--out")


def test_a_folder_where_an_output_file_goes_is_named_and_nothing_is_left(tmp_path, capsys):
    (tmp_path / "s" / "flight_lti.csv").mkdir(parents=True)
    _fails(["simulate", "--controller", "lti", "--out", str(tmp_path / "s")], capsys, "a folder of that name")
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == ["flight_lti.csv"]  # no temporary left


def test_an_empty_out_is_refused(capsys):
    _fails(["vehicle", "--out", ""], capsys, "an empty name")


@pytest.mark.parametrize("argv", [
    ["margins", "--controller", "lti", "--time", "-1e-9"],
    ["design", "--time", "60", "--gamma", "-inf"],
    ["margins", "--controller", "lti", "--times", "-10:0:1"],
])
def test_negative_numbers_are_values_not_options(argv, tmp_path, capsys):
    try:
        main([*argv, "--out", str(tmp_path)] if argv[0] == "margins" else argv)
    except SystemExit as exc:
        assert exc.code == 2
    assert "expected one argument" not in capsys.readouterr().err


@pytest.mark.parametrize(("times", "message"), [
    ("0:150:1e-9", "more than the 20,001"),
    ("90,30", "must be increasing"),
    ("0:inf:1", "must be finite"),
])
def test_margin_sweeps_are_bounded_and_ordered(times, message, tmp_path, capsys):
    _fails(["margins", "--controller", "lti", "--times", times, "--out", str(tmp_path)], capsys, message)


def test_a_sweep_never_passes_its_stop():
    from lvhinf.cli.margins import _times

    assert _times("0:149:10")[-1] == 140.0 and _times("0:150:10")[-1] == 150.0
    assert np.all(_times("1:150:0.7") <= 150.0)


def test_a_huge_skew_is_refused(tmp_path, capsys):
    _fails(["margins", "--controller", "lti", "--time", "60", "--skew", "1e300", "--out", str(tmp_path)], capsys,
           "within ±1000")


def test_a_flight_shorter_than_a_step_and_a_table_before_lift_off(tmp_path, capsys):
    tiny = {"time": [0.0, 1.5e-10], "columns": {name: [1.0, 1.0] for name in PITCH}}
    _fails(["simulate", "--controller", "lti", "--vehicle", _json(tmp_path, tiny), "--out", str(tmp_path / "o")],
           capsys, "shorter than one step")
    early = {"time": [-200.0, -50.0], "columns": {name: [1.0, 1.0] for name in PITCH}}
    _fails(["simulate", "--controller", "lti", "--vehicle", _json(tmp_path, early, "e.json"),
            "--out", str(tmp_path / "o")], capsys, "counts from lift-off")


@pytest.mark.parametrize(("text", "message"), [
    ('[[parameter]]\nname = ["Zv"]\ndistribution = "normal"\nsigma = 0.1\n', "not a dispersable parameter"),
    ('[[parameter]]\nname = "Zv"\ndistribution = ["normal"]\nsigma = 0.1\n', "distribution"),
    ('correlation = 5\n[[parameter]]\nname = "Zv"\ndistribution = "normal"\nsigma = 0.1\n', "correlation must be"),
    ("x = " + "[" * 3000 + "]" * 3000 + "\n", "nested too deeply"),
    ('[[parameter]]\nname = "turbulence_sigma_m_s"\ndistribution = "uniform"\nlow = -5.0\nhigh = -1.0\n',
     "cannot be negative"),
    ('[[parameter]]\nname = "gust_amplitude_m_s"\ndistribution = "lognormal"\nsigma = 0.3\n', "needs its median"),
])
def test_malformed_dispersion_files_are_named(tmp_path, capsys, text, message):
    path = tmp_path / "d.toml"
    path.write_text(text, encoding="utf-8")
    _fails(["campaign", "--controller", "lti", "--n", "4", "--dispersions", str(path), "--out", str(tmp_path / "c")],
           capsys, message)


def test_damaged_campaign_folders(tmp_path, capsys):
    from lvhinf.studies.campaign import CampaignSpec, read_chunks, run_campaign

    spec = CampaignSpec(controller="ltv", n=8, seed=1, chunk=4, t_end_s=5.0)
    run_campaign(spec, tmp_path / "c")
    before, _ = read_chunks(tmp_path / "c")
    manifest = tmp_path / "c" / "manifest.json"
    good = manifest.read_text()
    for bad, message in (("[1, 2]", "not a campaign manifest"), ("[" * 5000 + "]" * 5000, "unreadable"),
                         (json.dumps({"spec": "abc"}), "no 'spec' object")):
        manifest.write_text(bad)
        _fails(["simulate", "--campaign", str(tmp_path / "c"), "--flight", "1", "--out", str(tmp_path / "s")], capsys,
               message)
    d = json.loads(good)
    del d["spec"]["seed"]
    manifest.write_text(json.dumps(d))
    _fails(["simulate", "--campaign", str(tmp_path / "c"), "--flight", "1", "--out", str(tmp_path / "s")], capsys,
           "'seed' is missing")
    manifest.write_text(good)
    # A damaged chunk is named when read, and flown again when the run resumes.
    chunk = tmp_path / "c" / "chunks" / "chunk-00001.parquet"
    chunk.write_bytes(b"not parquet")
    with pytest.raises(InputError, match="damaged chunk file"):
        read_chunks(tmp_path / "c")
    again = run_campaign(spec, tmp_path / "c")
    assert (again.chunks_run, again.chunks_skipped) == (1, 1)
    after, _ = read_chunks(tmp_path / "c")
    assert all(np.array_equal(before[k], after[k], equal_nan=True) for k in before)


def test_an_unreachable_scheduler_is_named(tmp_path, capsys, monkeypatch):
    import lvhinf.studies.campaign as campaign

    monkeypatch.setattr(campaign, "SCHEDULER_TIMEOUT_S", 2)  # the message, not the wait, is under test
    _fails(["campaign", "--controller", "lti", "--n", "2", "--scheduler", "tcp://127.0.0.1:9", "--out",
            str(tmp_path / "c")], capsys, "cannot connect to a Dask scheduler")


def test_a_diverged_flight_reports_no_figures(tmp_path, capsys):
    absurd = {"time": [0.0, 150.0], "columns": {name: [1.0, 1.0] for name in PITCH}}
    absurd["columns"]["Mv"] = [1e150, 1e150]
    absurd["columns"]["Mdelta"] = [1e150, 1e150]
    assert main(["simulate", "--controller", "lti", "--vehicle", _json(tmp_path, absurd),
                 "--out", str(tmp_path / "o"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)["summary"]
    assert summary["diverged_at_s"] is not None
    assert summary["peak_pitch_error_deg"] is None and summary["rms_rate_error_deg_s"] is None


def test_runs_needed_for_an_extreme_target():
    # (This took minutes by a linear search; it is a bisection now.)
    from lvhinf.studies.requirements import clopper_pearson_lower, runs_needed

    n = runs_needed(1 - 1e-12)
    assert clopper_pearson_lower(n, n, 0.9) >= 1 - 1e-12 > clopper_pearson_lower(n - 1, n - 1, 0.9)
