"""``lvhinf design``: text and JSON output, exit codes, and the certificate."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from lvhinf import hinf_norm
from lvhinf.cli.main import EXIT_INFEASIBLE, EXIT_INPUT, main
from lvhinf.control.paper import PAPER_K_LTI, PAPER_X_LTI, PAPER_X_LTV
from lvhinf.vehicle import paper_coefficients, tracking_error_plant


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_design_text_names_every_quantity(capsys):
    code, out, _ = run(capsys, "design", "--time", "60", "--gamma", "20")
    assert code == 0
    for needle in ("gamma bound", "X =", "K =", "closed-loop poles", "‖T_zw‖∞", "paper-lti"):
        assert needle in out


def test_design_json_is_consistent_and_certified(capsys):
    code, out, _ = run(capsys, "design", "--time", "100", "--gamma", "7.8", "--json")
    assert code == 0
    data = json.loads(out)
    for key in ("time_s", "gamma", "X", "K", "closed_loop_poles", "closed_loop_hinf_norm", "weights"):
        assert key in data
    assert data["gamma"] == 7.8 and data["time_s"] == 100.0
    X, K = np.array(data["X"]), np.array(data["K"])
    plant = tracking_error_plant(paper_coefficients(100.0))
    assert np.allclose(K, plant.B.T @ X, rtol=1e-10, atol=1e-14)  # Eq. 3
    # Recompute the closed-loop norm from the printed numbers alone.
    w = data["weights"]
    C1 = np.vstack([np.array(w["C"]), np.zeros((1, 3))])
    D12 = np.array([[0.0], [0.0], [0.0], [w["u"]]])
    norm = hinf_norm(plant.A - plant.B @ K, plant.Bw, C1 - D12 @ K)
    assert norm == pytest.approx(data["closed_loop_hinf_norm"], rel=1e-6)
    assert norm <= data["gamma"]


@pytest.mark.parametrize(
    ("time", "gamma", "weights", "X_paper", "K_paper"),
    [("60", "20", "lti", PAPER_X_LTI, PAPER_K_LTI), ("100", "7.8", "ltv", PAPER_X_LTV, None)],
)
def test_default_weights_reproduce_the_printed_design(capsys, time, gamma, weights, X_paper, K_paper):
    """Against the paper's printed numbers: every entry of Eq. 14 and Eq. 15
    (resp. Eq. 12) is reproduced to its last printed digit (within half a unit
    of the fourth decimal, 5e-5), which is the agreement the weight recovery
    achieves (0.69 / 0.41 half-units)."""
    code, out, _ = run(capsys, "design", "--time", time, "--gamma", gamma, "--weights", weights, "--json")
    assert code == 0
    data = json.loads(out)
    assert np.max(np.abs(np.array(data["X"]) - X_paper)) <= 5e-5
    if K_paper is not None:
        assert np.max(np.abs(np.array(data["K"]) - K_paper)) <= 5e-5


def test_gamma_opt_reports_the_bracket(capsys):
    code, out, _ = run(capsys, "design", "--time", "60", "--gamma-opt", "--json")
    data = json.loads(out)
    assert code == 0
    assert data["gamma_lower"] <= data["gamma_opt"] <= data["gamma"]
    assert data["gamma_opt"] / data["gamma_lower"] - 1 <= 1.01e-4


def test_infeasible_gamma_exits_3_with_the_bracket(capsys):
    code, out, err = run(capsys, "design", "--time", "100", "--gamma", "0.1", "--json")
    assert code == EXIT_INFEASIBLE
    error = json.loads(out)["error"]
    assert error["type"] == "InfeasibleError"
    lo, hi = error["bracket"]
    assert 0.1 < lo <= hi
    assert "optimum lies in" in err


def test_other_times_use_the_reference_vehicle(capsys):
    code, out, _ = run(capsys, "design", "--time", "75", "--gamma-opt", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["coefficients_source"] == "lvhinf reference vehicle"
    assert data["closed_loop_hinf_norm"] <= data["gamma"]


def test_time_outside_the_flight_exits_2(capsys):
    code, _, err = run(capsys, "design", "--time", "200", "--gamma", "5")
    assert code == EXIT_INPUT
    assert "outside the table's grid [0, 150] s" in err


def test_user_vehicle_file(tmp_path, capsys):
    from lvhinf.vehicle.io import write_csv
    from lvhinf.vehicle.reference import reference_vehicle

    path = write_csv(reference_vehicle(), tmp_path / "v.csv")
    code, out, _ = run(capsys, "design", "--time", "60", "--gamma", "20", "--vehicle", str(path), "--json")
    assert code == 0
    data = json.loads(out)
    assert data["coefficients_source"] == str(path)
    assert abs(data["coefficients"]["Zq"] / 608.84 - 1) < 1e-9
    code, _, err = run(capsys, "design", "--time", "60", "--gamma", "20", "--vehicle", str(tmp_path / "none.csv"))
    assert code == EXIT_INPUT and "no such file" in err


def test_gamma_and_gamma_opt_are_exclusive(capsys):
    with pytest.raises(SystemExit) as info:
        main(["design", "--time", "60", "--gamma", "5", "--gamma-opt"])
    assert info.value.code == 2


def test_module_entry_point_runs():
    proc = subprocess.run(
        [sys.executable, "-m", "lvhinf", "design", "--time", "60", "--gamma", "20", "--json"],
        capture_output=True, text=True, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["gamma"] == 20.0
