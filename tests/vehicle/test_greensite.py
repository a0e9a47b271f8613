"""Greensite data set: the file's own values at grid times, interpolation between,
the drift-form matrices, and bad files."""

from __future__ import annotations

import numpy as np
import pytest

from lvhinf import InputError
from lvhinf.vehicle import read_greensite
from lvhinf.vehicle.drift import drift_plant
from reference_data import GREENSITE


@pytest.fixture(scope="module")
def path():
    return GREENSITE


def raw_rows(path):
    """The file parsed independently: row name -> list of floats."""
    out = {}
    for line in path.read_text().splitlines():
        parts = line.split()
        if parts:
            out[parts[0]] = [float(x) for x in parts[1:]]
    return out


def test_grid_values_are_the_files_values(path):
    table = read_greensite(path)
    raw = raw_rows(path)
    assert len(table) == len(raw["time"]) == 151
    for k in (0, 1, 60, 100, 150):
        t = raw["time"][k]
        values = table.at(t)
        for name in ("V", "A6", "K1", "a1", "a3", "a4", "Q", "Mach"):
            assert values[name] == raw[name][k], (name, t)


def test_interpolation_between_grid_times(path):
    table = read_greensite(path)
    raw = raw_rows(path)
    mid = table.at(60.5)
    assert mid["V"] == pytest.approx(0.5 * (raw["V"][60] + raw["V"][61]), rel=1e-14)
    pchip = table.with_interpolation("pchip").at(60.5)["V"]
    assert min(raw["V"][60], raw["V"][61]) <= pchip <= max(raw["V"][60], raw["V"][61])
    with pytest.raises(InputError, match="outside the table's grid"):
        table.at(150.5)


def test_drift_plant_matrices(path):
    c = read_greensite(path).at(60.0)
    p = drift_plant(c)
    V = c["V"]
    assert p.A[1, 2] == c["a1"] * V + c["a4"] and p.A[3, 1] == c["A6"] / V and p.A[3, 2] == c["A6"]
    assert p.B[1, 0] == c["a3"] and p.B[3, 0] == c["K1"]
    assert p.Bw[1, 0] == -c["a1"] * V and p.Bw[3, 0] == -c["A6"]
    # A6 > 0 at max-q: an aerodynamically unstable airframe (an unstable pole).
    assert np.max(np.linalg.eigvals(p.A).real) > 0


def test_zero_speed_quirk_is_a_clear_error(path):
    with pytest.raises(InputError, match=r"V = 0 m/s at t = 0 s.*start at t >= 1 s"):
        drift_plant(read_greensite(path).at(0.0), time_s=0.0)


def test_bad_greensite_files(tmp_path):
    bad = tmp_path / "g.txt"
    bad.write_text("time 0 1 2\nV 1 2 3\nA6 1 2\n")
    with pytest.raises(InputError, match=r"line 3 \(A6\): 2 values for 3 times"):
        read_greensite(bad)
    bad.write_text("time 0 1 2\nV 1 2 x\n")
    with pytest.raises(InputError, match=r"line 2 \(V\), column 4: 'x' is not a number"):
        read_greensite(bad)
    bad.write_text("time 0 1 2\nWind 1 2 3\n")
    with pytest.raises(InputError, match=r"line 2: unknown row 'Wind'"):
        read_greensite(bad)
    bad.write_text("time 0 1 2\nV 1 2 3\n")
    with pytest.raises(InputError, match=r"missing required column\(s\)"):
        read_greensite(bad)
