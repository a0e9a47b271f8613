"""Coefficient tables: interpolation, no extrapolation, and every bad-file case
with its own message naming the file, line and column."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lvhinf import InputError
from lvhinf.vehicle.io import read_table, write_csv, write_json
from lvhinf.vehicle.table import PITCH, CoefficientTable

HEADER = "time [s],Zv [1/s],Zq [m/s],Ztheta [m/s^2],Zdelta [m/s^2],Mv [1/(m s)],Mq [1/s],Mdelta [1/s^2]"


def sample_table(interpolation="linear") -> CoefficientTable:
    t = np.array([0.0, 10.0, 20.0, 30.0])
    cols = {name: np.array([1.0, 2.0, 4.0, 3.0]) * (k + 1) for k, name in enumerate(PITCH)}
    return CoefficientTable(t, cols, {}, interpolation)


def write(tmp_path, text, name="v.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_grid_values_are_exact_and_between_is_interpolated():
    lin = sample_table("linear")
    assert lin.at(10.0)["Zv"] == 2.0
    assert lin.at(15.0)["Zv"] == pytest.approx(3.0)
    pchip = sample_table("pchip")
    assert pchip.at(20.0)["Mq"] == 4.0 * 6
    # PCHIP is shape-preserving: no overshoot of the local data range.
    inside = pchip.values("Zv", np.linspace(20.0, 30.0, 101))
    assert inside.max() <= 4.0 + 1e-12 and inside.min() >= 3.0 - 1e-12


def test_yaw_defaults_to_pitch_for_an_axisymmetric_vehicle():
    c = sample_table().at(5.0)
    assert c["Zr"] == c["Zq"] and c["Mdelta_r"] == c["Mdelta"] and c["Mvy"] == c["Mv"]
    assert "Mp" not in c


def test_outside_the_grid_is_an_error_not_an_extrapolation():
    with pytest.raises(InputError, match=r"time 31.0 s is outside the table's grid \[0, 30\] s"):
        sample_table().at(31.0)


def test_csv_and_json_round_trip(tmp_path):
    table = sample_table("pchip")
    for path in (write_csv(table, tmp_path / "t.csv"), write_json(table, tmp_path / "t.json")):
        back = read_table(path)
        assert np.array_equal(back.time, table.time)
        for name in PITCH:
            assert np.array_equal(back.columns[name], table.columns[name])


def rows(*lines):
    return "\n".join([HEADER, *lines]) + "\n"


GOOD = ["0,1,2,3,4,5,6,7", "1,1,2,3,4,5,6,7"]


@pytest.mark.parametrize(
    "text, message",
    [
        (HEADER.replace(",Mdelta [1/s^2]", "") + "\n0,1,2,3,4,5,6\n1,1,2,3,4,5,6\n", r"missing required column\(s\) \['Mdelta'\]"),
        (HEADER + ",Zfoo [1/s]\n" + "0,1,2,3,4,5,6,7,8\n1,1,2,3,4,5,6,7,8\n", r"line 1, column 9: unknown column 'Zfoo'"),
        (rows("0,1,2,3,4,5,6,7", "1,1,2,abc,4,5,6,7"), r"line 3, column 4 \(Ztheta\): 'abc' is not a number"),
        (rows("0,1,2,3,4,5,6,7", "1,1,2,3,nan,5,6,7"), r"line 3, column 5 \(Zdelta\): 'nan' is not finite"),
        (rows("0,1,2,3,4,5,6,7", "1,1,2,3,inf,5,6,7"), r"line 3, column 5 \(Zdelta\): 'inf' is not finite"),
        (rows("0,1,2,3,4,5,6,7", "0,1,2,3,4,5,6,7"), r"line 3: time repeats \(0 s then 0 s\)"),
        (rows("1,1,2,3,4,5,6,7", "0,1,2,3,4,5,6,7"), r"line 3: time decreases \(1 s then 0 s\)"),
        (rows("0,1,2,3,4,5,6,7"), r"1 data row\(s\); a table needs at least 2"),
        (rows("0,1,2,3,4,5,6,7", "1,1,2,3,4,5,6"), r"line 3: 7 cells for 8 columns"),
        (HEADER.replace("Zq [m/s]", "Zq [ft/s]") + "\n" + "\n".join(GOOD) + "\n", r"column Zq is in 'ft/s'; expected 'm/s'"),
        (HEADER.replace("time [s]", "t [s]") + "\n" + "\n".join(GOOD) + "\n", r"line 1, column 1: the first column must be 'time \[s\]'"),
        (HEADER + ",Zv [1/s]\n0,1,2,3,4,5,6,7,8\n1,1,2,3,4,5,6,7,8\n", r"line 1, column 9: column 'Zv' appears twice"),
        ("# only a comment\n", r"no header row"),
    ],
)
def test_bad_csv_files_name_file_line_and_column(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(InputError, match=message) as info:
        read_table(path)
    assert str(path) in str(info.value)


def test_comments_and_source_are_kept(tmp_path):
    path = write(tmp_path, "# source: my vehicle\n" + rows(*GOOD))
    assert read_table(path).source == "my vehicle"


def test_bad_json_files(tmp_path):
    bad = write(tmp_path, "{not json", "b.json")
    with pytest.raises(InputError, match=r"not valid JSON \(line 1, column 2"):
        read_table(bad)
    doc = {"time": [0, 1], "columns": {name: [1, 2] for name in PITCH}}
    doc["columns"]["Zv"] = [1, "x"]
    bad = write(tmp_path, json.dumps(doc), "c.json")
    with pytest.raises(InputError, match="not a number"):
        read_table(bad)
    doc["columns"]["Zv"] = [1, 2, 3]
    bad = write(tmp_path, json.dumps(doc), "d.json")
    with pytest.raises(InputError, match="column Zv has 3 values for 2 times"):
        read_table(bad)


def test_missing_file():
    with pytest.raises(InputError, match="no such file"):
        read_table("does/not/exist.csv")


def test_binary_empty_device_and_bom_files(tmp_path):
    from lvhinf.vehicle import read_table, write_csv
    from lvhinf.vehicle.reference import reference_vehicle

    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"time [s],Zv\n\xc7\x00\xff")
    with pytest.raises(InputError, match=r"bin.csv: byte 12 \(line 2\) is 0xc7, not UTF-8"):
        read_table(binary)
    empty = tmp_path / "empty.json"
    empty.write_bytes(b"")
    with pytest.raises(InputError, match="empty.json: the file is empty"):
        read_table(empty)
    with pytest.raises(InputError, match="not a regular file"):
        read_table("/dev/null")
    # A UTF-8 byte-order mark (as spreadsheet programs write) is accepted.
    plain = write_csv(reference_vehicle(), tmp_path / "v.csv")
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    assert read_table(bom).at(60.0)["Zv"] == read_table(plain).at(60.0)["Zv"]
