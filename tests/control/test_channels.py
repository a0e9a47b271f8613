"""The yaw and roll channels: their designs certified against independent
norms (SLICOT's AB13DD) and their margins against python-control."""

from __future__ import annotations

import json

import control
import numpy as np
import pytest
import slycot

from lvhinf import InputError
from lvhinf.analysis.channel_margins import channel_margins_at, roll_margins_at
from lvhinf.cli.main import main
from lvhinf.control.channels import (RollWeights, design_channel, design_roll_autopilot, roll_actuator_loop,
                                     scheduled_roll_design, yaw_table)
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO
from lvhinf.vehicle.reference import reference_vehicle
from lvhinf.vehicle.table import CoefficientTable


@pytest.fixture(scope="module")
def table():
    return reference_vehicle()


def _ab13dd(A, B, C, D) -> float:
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    gpeak, _ = slycot.ab13dd("C", "I", "N", "D", n, m, p, A, np.eye(n), B, C, D)
    return float(np.ravel(gpeak)[0])


def test_roll_designs_are_certified_by_an_independent_norm(table):
    for t in (0.0, 40.0, 100.0, 112.0, 150.0):
        d = design_roll_autopilot(table, time_s=t)
        C1, D12 = d.weights.matrices()
        Acl = d.A - d.B @ d.K
        assert np.all(np.linalg.eigvals(Acl).real < 0)
        norm = _ab13dd(Acl, d.Bw, C1 - D12 @ d.K, np.zeros((C1.shape[0], 1)))
        assert norm <= d.gamma * (1 + 1e-6)
        assert d.certificate.holds
        # Never below the proven infeasible level; the design sits 1 % above γ* (the back-off), not more.
        assert d.result.gamma_lower <= norm <= d.gamma
        assert d.gamma <= 1.011 * d.result.gamma_opt
    with pytest.raises(InputError, match="roll channel needs the column"):
        design_roll_autopilot(CoefficientTable(table.time, {k: table.columns[k] for k in
                                                            ("Zv", "Zq", "Ztheta", "Zdelta", "Mv", "Mq", "Mdelta")},
                                               {}), time_s=50.0)


def test_roll_margins_agree_with_python_control(table):
    for t in (20.0, 100.0):
        d = design_roll_autopilot(table, time_s=t)
        m = roll_margins_at(table, d, time_s=t)
        # The loop written independently as transfer functions: L = -(K1/s + K2) G_gyro Mδa/(s - Mp) G_servo
        # (δa_c = -K1 ∫e_m - K2 e_m with e_m = -p_m).
        mp, md = (table.at(t)[k] for k in ("Mp", "Mdelta_a"))
        s = control.tf("s")
        k1, k2 = d.K[0]
        wn, zeta = PAPER_GYRO.natural_frequency_rad_s, PAPER_GYRO.damping
        L = -(k1 / s + k2) * (wn**2 / (s**2 + 2 * zeta * wn * s + wn**2)) * (md / (s - mp)) \
            / (PAPER_SERVO.time_constant_s * s + 1)
        gm, pm = control.stability_margins(L)[:2]
        loop = roll_actuator_loop(mp, md, d.K, PAPER_SERVO, PAPER_GYRO)
        w = np.array([0.3, 3.0, 30.0])
        np.testing.assert_allclose(control.ss(loop.A, loop.B, loop.C, loop.D)(1j * w).ravel(), L(1j * w).ravel(),
                                   rtol=1e-9)
        assert m.rigid_pm_deg == pytest.approx(pm, rel=1e-5)
        assert m.rigid_gm_db == pytest.approx(20 * np.log10(gm), rel=1e-5)
        # The default weights give the requirements' margins (6 dB, 30°, 50 ms).
        assert m.rigid_pm_deg > 30.0 and m.rigid_gm_db > 6.0 and m.delay_margin_s > 0.05
    with pytest.raises(InputError, match="one static gain"):
        roll_margins_at(table, design_channel(table, "pitch", time_s=50.0).controller, time_s=50.0)


def test_the_yaw_channel_is_pitch_on_the_yaw_columns(table):
    # An axisymmetric vehicle: the yaw design is the pitch design.
    pitch = design_channel(table, "pitch", time_s=80.0, gamma=5.0)
    yaw = design_channel(table, "yaw", time_s=80.0, gamma=5.0)
    np.testing.assert_array_equal(pitch.K, yaw.K)
    # Its own yaw columns are used where given: a weaker yaw control moment, a different design and margins.
    cols = dict(table.columns)
    cols["Mdelta_r"] = 0.8 * cols["Mdelta"]
    asym = CoefficientTable(table.time, cols, {}, table.interpolation, source="asymmetric test vehicle")
    yt = yaw_table(asym)
    assert yt.at(80.0)["Mdelta"] == pytest.approx(0.8 * table.at(80.0)["Mdelta"])
    assert "its yaw columns Mdelta_r" in yt.source
    other = design_channel(asym, "yaw", time_s=80.0, gamma=5.0)
    assert not np.allclose(other.K, pitch.K)
    a = channel_margins_at(asym, other, "yaw", time_s=80.0)
    b = channel_margins_at(table, pitch, "pitch", time_s=80.0)
    assert a.stable and a.rigid_pm_deg != pytest.approx(b.rigid_pm_deg)


def test_the_roll_schedule_covers_the_flight_and_staging(table):
    s = scheduled_roll_design(table)
    assert s.times[0] == 0.0 and s.times[-1] == 150.0
    assert {111.5, 112.0} <= set(s.times.tolist())  # both table times of the staging jump
    assert all(d.certificate.holds for d in s.designs)
    c = s.controller
    _, _, _, D = c.matrices(np.array([55.0]))
    K50, K60 = (d.K[0] for d in s.designs if d.time_s in (50.0, 60.0))
    np.testing.assert_allclose(-D[0, 0], 0.5 * (K50 + K60), rtol=1e-12)
    with pytest.raises(InputError, match="roll weight u must be positive"):
        RollWeights(u=0.0)


def test_design_cli_designs_and_margins_each_channel(capsys):
    for channel in ("yaw", "roll"):
        assert main(["design", "--time", "100", "--gamma-opt", "--channel", channel, "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["channel"] == channel and out["margins"]["stable"]
        assert out["closed_loop_hinf_norm_upper"] <= out["gamma"]
    assert out["control_law"] == "u = -K x, x = [int_e_p, e_p]" and len(out["K"][0]) == 2
    assert main(["design", "--time", "100", "--gamma", "5", "--channel", "roll", "--weights", "ltv"]) == 2
    assert "the roll channel has its own" in capsys.readouterr().err


def test_margins_cli_sweeps_a_channel(tmp_path, capsys):
    assert main(["margins", "--channel", "roll", "--gain", "int_e=0.356", "--gain", "e=3.7", "--times", "0:150:50",
                 "--servo", "--gyro", "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["times_s"] == [0.0, 50.0, 100.0, 150.0] and all(m["stable"] for m in out["margins"])
    assert not out["violations"]
    assert main(["margins", "--channel", "roll", "--gain", "int_e=0.3", "--gain", "vz=1", "--time", "60",
                 "--out", str(tmp_path)]) == 2
    assert "the roll loop's states are int_e and e" in capsys.readouterr().err
    # Yaw on an axisymmetric vehicle: the pitch margins.
    assert main(["margins", "--channel", "yaw", "--controller", "ltv", "--time", "60", "--servo", "--gyro",
                 "--out", str(tmp_path), "--json"]) == 0
    yaw = json.loads(capsys.readouterr().out)
    assert main(["margins", "--controller", "ltv", "--time", "60", "--servo", "--gyro", "--out", str(tmp_path),
                 "--json"]) == 0
    pitch = json.loads(capsys.readouterr().out)
    assert yaw["rigid_pm_deg"] == pitch["rigid_pm_deg"] and yaw["delay_margin_s"] == pitch["delay_margin_s"]


def test_a_csv_without_roll_columns_is_named_by_its_path(tmp_path, capsys):
    # (It was named by its "# source:" comment, which says nothing of where the file is.)
    from lvhinf.vehicle.table import PITCH

    path = tmp_path / "noroll.csv"
    header = ",".join(["time [s]"] + [f"{name} [{unit}]" for name, unit in PITCH.items()])
    rows = ["0," + ",".join(["1.0"] * len(PITCH)), "150," + ",".join(["1.0"] * len(PITCH))]
    path.write_text("# source: my vehicle without roll data\n" + header + "\n" + "\n".join(rows) + "\n",
                    encoding="utf-8")
    assert main(["design", "--channel", "roll", "--time", "60", "--gamma-opt", "--vehicle", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: the roll channel needs the column(s) Mp, Mdelta_a" in err
