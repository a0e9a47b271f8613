"""Controller files: every kind of controller round-trips, and every
malformed file gets a named error."""

from __future__ import annotations

import json

import numpy as np
import pytest

import lvhinf
from lvhinf.control.controller_file import read_controller, write_controller
from lvhinf.control.controllers import scheduled_gain, state_space
from lvhinf.control.paper import paper_lti_controller, paper_ltv_controller
from lvhinf.errors import InputError

T = np.linspace(0.0, 150.0, 1201)


@pytest.mark.parametrize("make", [
    paper_lti_controller,
    lambda: scheduled_gain([0.0, 50.0, 150.0], [[1.0, 2.0, 0.01], [3.0, 1.0, 0.02], [0.5, 4.0, -0.003]], name="s"),
    lambda: state_space([[-1.0, 0.5], [0.0, -2.0]], [[1.0, 0.0], [0.0, 1.0]], [[0.3, -0.2]], [[0.1, 0.0]],
                        measurements=("e_m", "vz"), name="dyn"),
])
def test_round_trip_is_exact(tmp_path, make):
    c = make()
    f = read_controller(write_controller(tmp_path / "c.json", c, gamma=2.5, certificate="checked",
                                         metadata={"k": 1}))
    assert f.gamma == 2.5 and f.certificate == "checked" and f.metadata == {"k": 1}
    assert f.controller.measurements == c.measurements and f.controller.name == c.name
    for a, b in zip(f.controller.matrices(T), c.matrices(T), strict=True):
        np.testing.assert_array_equal(a, b)


def test_formula_law_is_tabulated(tmp_path):
    table = lvhinf.reference_vehicle()
    c = paper_ltv_controller(table)
    with pytest.raises(InputError, match="span"):
        write_controller(tmp_path / "x.json", c)
    f = read_controller(write_controller(tmp_path / "ltv.json", c, span=table.span, tabulate_s=0.1))
    assert "tabulated every 0.1 s" in f.controller.description
    # K(t) = B(t)ᵀX is smooth away from staging: linear interpolation on 0.1 s is within 1e-3 of the formula
    away = (T < 111.0) | (T > 113.0)
    err = np.abs(f.controller.gains(T) - c.gains(T))[away]
    assert err.max() < 1e-3 * np.abs(c.gains(T)).max()


def _doc(**change):
    doc = {"lvhinf_controller": 1, "name": "x", "measurements": ["int_e_m", "e_m", "vz"], "times": None,
           "Ak": [[[]]], "Bk": [[[]]], "Ck": [[[]]], "Dk": [[[-1.0, -2.0, -0.01]]]}
    doc.update(change)
    return doc


@pytest.mark.parametrize("content, message", [
    (b"\xff\xfe\x00binary", "not UTF-8"),
    (b"{not json", "not valid JSON"),
    (b"[1, 2]", "not an lvhinf controller"),
    (json.dumps(_doc(lvhinf_controller=7)).encode(), "format version 7"),
    (json.dumps(_doc(extra=1)).encode(), "unknown key"),
    (json.dumps({k: v for k, v in _doc().items() if k != "Dk"}).encode(), "missing key"),
    (json.dumps(_doc(measurements="e_m")).encode(), "measurements must be"),
    (json.dumps(_doc(Dk=[[[-1.0, -2.0]]])).encode(), r"Dk has shape \(1, 1, 2\)"),
    (json.dumps(_doc(Dk=[[[-1.0, "a", 0.0]]])).encode(), "not a regular stack"),
    (json.dumps(_doc(gamma=-1)).encode(), "gamma must be"),
    (json.dumps(_doc(Dk=[[["-1", "-2", "0"]]])).encode(), "not a number"),
    (json.dumps(_doc(Dk=[[[True, -2.0, 0.0]]])).encode(), "not a number"),
    (json.dumps(_doc(lvhinf_controller=True)).encode(), "format version"),
    (json.dumps(_doc(Dk=[[[-1e308, -2.0, 0.0]]])).encode(), "units"),
    (json.dumps(_doc(times=[0.0, 1.0])).encode(), "times"),
    (b'{"lvhinf_controller": 1, "measurements": ["e_m"], "Ak": [[[]]], "Bk": [[[]]], "Ck": [[[]]], "Dk": [[[NaN]]]}',
     "NaN is not a number"),
])
def test_malformed_files_are_named(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_bytes(content)
    with pytest.raises(InputError, match=message) as exc:
        read_controller(path)
    assert "bad.json" in str(exc.value)


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_controller(tmp_path / "none.json")
    with pytest.raises(InputError, match="is a folder"):
        read_controller(tmp_path)


def test_a_controller_file_prints_as_one_short_line(tmp_path):
    # (Its repr was 10 kB: every matrix of the schedule.)
    from lvhinf.control.controller_file import read_controller, write_controller
    from lvhinf.control.paper import paper_ltv_controller
    from lvhinf.vehicle import reference_vehicle

    path = tmp_path / "c.json"
    write_controller(path, paper_ltv_controller(reference_vehicle()), gamma=7.8, certificate="x" * 500, span=(0.0, 150.0))
    doc = json.loads(path.read_text())
    doc["name"] = "n" * 5000
    path.write_text(json.dumps(doc))
    text = repr(read_controller(path))
    assert len(text) < 400 and "\n" not in text and "gamma 7.8" in text and "c.json" in text


@pytest.mark.parametrize("flag", [True, False])
def test_a_boolean_level_is_refused(flag):
    from lvhinf.control.channels import design_channel
    from lvhinf.vehicle import reference_vehicle

    for channel in ("pitch", "roll"):
        with pytest.raises(InputError, match="gamma must be a positive number"):
            design_channel(reference_vehicle(), channel, time_s=60.0, gamma=flag)
