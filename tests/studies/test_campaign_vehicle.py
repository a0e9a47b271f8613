"""A campaign on the user's own vehicle (``campaign --vehicle FILE``), and a
controller file that says what it was made for.

The user vehicle here is the reference vehicle's table cut to 0-100 s, with
the reference flight's altitude as its ``altitude`` column, written to CSV:
its campaign must be, flight for flight, the reference vehicle's campaign
flown to 100 s (the same coefficients, winds and law), and a changed
coefficient must change it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from lvhinf.cli.main import main
from lvhinf.control.controller_file import made_for, read_controller, write_controller
from lvhinf.errors import InputError
from lvhinf.studies.campaign import CampaignSpec, read_chunks, run_campaign
from lvhinf.studies.dispersions import DEFAULT_DISPERSIONS, PHYSICAL_DISPERSIONS
from lvhinf.studies.laws import built_in_law
from lvhinf.vehicle.io import write_csv
from lvhinf.vehicle.reference import reference_flight, reference_vehicle
from lvhinf.vehicle.table import CoefficientTable

N = 6


def _user_table(t_end=100.0, scale_mv=1.0, altitude=True):
    ref, flight = reference_vehicle(), reference_flight()
    keep = ref.time <= t_end
    columns = {k: np.asarray(v)[keep] for k, v in ref.columns.items()}
    columns["Mv"] = columns["Mv"] * scale_mv
    if altitude:
        columns["altitude"] = np.interp(ref.time[keep], flight.t, flight.altitude)
    units = dict(ref.units)
    if altitude:
        units["altitude"] = "m"
    return CoefficientTable(ref.time[keep], columns, units, ref.interpolation, "a user's vehicle")


@pytest.fixture(scope="module")
def user_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("vehicle") / "my_vehicle.csv"
    write_csv(_user_table(), path)
    return path


def _metrics(folder):
    columns, t = read_chunks(folder)
    return {**{k: v for k, v in columns.items() if not k.startswith("param_")}, "history_t_s": t}


def test_a_campaign_on_a_vehicle_file_flies_that_vehicle_over_its_span(tmp_path, user_file, capsys):
    assert main(["campaign", "--controller", "lti", "--vehicle", str(user_file), "--n", str(N), "--seed", "4",
                 "--chunk", "4", "--out", str(tmp_path / "user"), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["vehicle"] == "my_vehicle.csv" and payload["span_s"] == [0.0, 100.0]
    # The reference vehicle flown to 100 s: the same flights, bit for bit.
    reference = CampaignSpec(controller="lti", n=N, seed=4, chunk=4, t_end_s=100.0)
    run_campaign(reference, tmp_path / "reference")
    user, ref = _metrics(tmp_path / "user"), _metrics(tmp_path / "reference")
    assert float(user["history_t_s"][-1]) == 100.0
    for name, values in ref.items():
        np.testing.assert_array_equal(user[name], values, err_msg=name)
    # And a vehicle with another Mv is another campaign.
    changed = tmp_path / "changed.csv"
    write_csv(_user_table(scale_mv=1.5), changed)
    assert main(["campaign", "--controller", "lti", "--vehicle", str(changed), "--n", str(N), "--seed", "4",
                 "--out", str(tmp_path / "changed"), "--json"]) == 0
    capsys.readouterr()
    assert not np.array_equal(_metrics(tmp_path / "changed")["peak_delta_deg"], ref["peak_delta_deg"])


def test_what_a_vehicle_file_cannot_give_is_named(tmp_path, user_file):
    no_altitude = _user_table(altitude=False)
    with pytest.raises(InputError, match="no altitude column"):
        CampaignSpec(controller="lti", n=4, seed=0, t_end_s=100.0, vehicle=no_altitude.as_dict())
    vehicle = _user_table().as_dict()
    with pytest.raises(InputError, match=r"re-derive the reference vehicle's coefficients"):
        CampaignSpec(controller="lti", n=4, seed=0, t_end_s=100.0, vehicle=vehicle, dispersions=PHYSICAL_DISPERSIONS)
    with pytest.raises(InputError, match="the nonlinear plant is the reference vehicle's physics"):
        CampaignSpec(controller="lti", n=4, seed=0, t_end_s=100.0, vehicle=vehicle, plant="nonlinear")
    with pytest.raises(InputError, match=r"spans 0-100 s; give t_end_s in \[1, 100\]"):
        CampaignSpec(controller="lti", n=4, seed=0, t_end_s=150.0, vehicle=vehicle, dispersions=DEFAULT_DISPERSIONS)


def test_a_controller_file_records_its_vehicle_and_span_and_a_mismatch_is_said(tmp_path, user_file, capsys):
    table = _user_table()
    law = built_in_law("lti", table)[0]
    path = write_controller(tmp_path / "lti.json", law, made_for=made_for(table))
    record = read_controller(path).made_for
    assert record == {"vehicle": "a user's vehicle", "vehicle_digest": table.digest, "span_s": [0.0, 100.0],
                      "channel": "pitch"}
    # Flown on its own vehicle over its span: nothing to say.
    assert main(["campaign", "--controller", str(path), "--vehicle", str(user_file), "--n", "2", "--seed", "1",
                 "--out", str(tmp_path / "own"), "--json"]) == 0
    assert "notes" not in json.loads(capsys.readouterr().out)
    # On the reference vehicle to 150 s: another vehicle, and beyond its span.
    assert main(["campaign", "--controller", str(path), "--n", "2", "--seed", "1", "--out", str(tmp_path / "ref"),
                 "--json"]) == 0
    note = json.loads(capsys.readouterr().out)["notes"][0]
    assert f"designed for the vehicle \"a user's vehicle\" (digest {table.digest})" in note
    assert "designed for 0-100 s and flies 0-150 s" in note
    # A malformed record is refused, naming the key.
    doc = json.loads(path.read_text())
    doc["made_for"] = {"vehicle": 3}
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="made_for must be an object of vehicle"):
        read_controller(bad)
