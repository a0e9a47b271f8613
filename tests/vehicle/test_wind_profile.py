"""Measured wind profiles: the reader's named errors, units, and the
pitch-plane component against the geometry worked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lvhinf.errors import InputError
from lvhinf.vehicle.wind_profile import WindSounding, read_wind_profile

GOOD = "altitude [m],speed [m/s],direction [deg]\n0,5,270\n10000,40,270\n20000,10,90\n"


def _file(tmp_path, text, name="w.csv"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_a_good_file_and_its_units(tmp_path):
    s = read_wind_profile(_file(tmp_path, "# a comment\n" + GOOD))
    assert list(s.altitude_m) == [0.0, 10000.0, 20000.0] and s.top_m == 20000.0
    other = read_wind_profile(_file(tmp_path, "direction [deg],altitude [km],speed [kt]\n270,0,10\n270,10,20\n", "k.csv"))
    assert list(other.altitude_m) == [0.0, 10000.0]
    assert other.speed_m_s[1] == pytest.approx(20 * 1852 / 3600, rel=1e-15)


def test_the_component_along_downrange():
    """A wind from the west (270) blows east: +speed for a launch towards the
    east (90), -speed towards the west, zero towards the north; between
    levels the components are interpolated, so a wind veering through north
    does not swing the long way round."""
    s = WindSounding(np.array([0.0, 1000.0]), np.array([10.0, 10.0]), np.array([270.0, 270.0]))
    assert s.downrange([500.0], 90.0)[0] == pytest.approx(10.0, rel=1e-14)
    assert s.downrange([500.0], 270.0)[0] == pytest.approx(-10.0, rel=1e-14)
    assert s.downrange([500.0], 0.0)[0] == pytest.approx(0.0, abs=1e-14)
    veer = WindSounding(np.array([0.0, 1000.0]), np.array([10.0, 10.0]), np.array([350.0, 10.0]))
    # From 350 and from 10, midway: from the north at 10 cos(10°); along a southward launch it is a tailwind.
    assert veer.downrange([500.0], 180.0)[0] == pytest.approx(10 * math.cos(math.radians(10)), rel=1e-12)


def test_above_the_top(tmp_path):
    s = read_wind_profile(_file(tmp_path, GOOD))
    with pytest.raises(InputError, match="stops at 20000 m and the flight climbs to 30000 m; say what is assumed"):
        s.downrange([30000.0], 90.0)
    assert s.downrange([30000.0], 90.0, above="zero")[0] == 0.0
    assert s.downrange([30000.0], 90.0, above="hold")[0] == pytest.approx(-10.0)


@pytest.mark.parametrize(("text", "words"), [
    ("altitude [m],speed [m/s],direction [deg]\n0,5,270\n1000,5,270\n900,5,270\n", "w.csv:4: column 1 (altitude)"),
    ("altitude [m],speed [m/s],direction [deg]\n0,5,270\n1000,5,370\n", "w.csv:3: column 3 (direction): 370 deg is outside [0, 360]"),
    ("altitude [m],speed [m/s],direction [deg]\n0,5,270\n1000,-5,270\n", "column 2 (speed): -5 is negative"),
    ("altitude [m],speed [m/s],direction [deg]\n0,5,270\n1000,x,270\n", "w.csv:3: column 2 (speed): 'x' is not a number"),
    ("altitude [m],speed [m/s],direction [deg]\n0,5,270\n1000,nan,270\n", "is not finite"),
    ("altitude [m],speed [m/s]\n0,5\n1000,5\n", "no direction column"),
    ("altitude [mi],speed [m/s],direction [deg]\n0,5,270\n", "unit [mi] not known"),
    ("height,speed [m/s],direction [deg]\n0,5,270\n", "column 1 header 'height'"),
    ("altitude [m],speed [m/s],direction [deg]\n0,5,270\n", "at least two levels"),
    ("altitude [m],speed [m/s],direction [deg]\n0,5\n", "w.csv:2: 2 values; the header has 3 columns"),
    ("", "empty"),
])
def test_bad_files_are_named(tmp_path, text, words):
    with pytest.raises(InputError, match=words.replace("[", r"\[").replace("]", r"\]").replace("(", r"\(")
                       .replace(")", r"\)")):
        read_wind_profile(_file(tmp_path, text))


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_wind_profile(tmp_path / "none.csv")


def test_a_binary_file_or_a_folder_is_named(tmp_path):
    blob = tmp_path / "b.csv"
    blob.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    with pytest.raises(InputError, match="not UTF-8 text"):
        read_wind_profile(blob)
    with pytest.raises(InputError, match="is a folder"):
        read_wind_profile(tmp_path)


def test_a_spreadsheet_export_with_a_byte_order_mark_reads(tmp_path):
    p = tmp_path / "bom.csv"
    p.write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    assert read_wind_profile(p).top_m == 20000.0


def test_semicolons_are_pointed_out(tmp_path):
    text = "altitude [m];speed [m/s];direction [deg]\n0;5;270\n"
    with pytest.raises(InputError, match="separated by commas"):
        read_wind_profile(_file(tmp_path, text))
