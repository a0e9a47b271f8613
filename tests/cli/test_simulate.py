"""``lvhinf simulate``: files written, summary consistent, divergence reported."""

from __future__ import annotations

import json

import numpy as np

from lvhinf.cli.main import main


def test_simulate_ltv_writes_histories_figure_and_summary(tmp_path, capsys):
    assert main(["simulate", "--controller", "ltv", "--out", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    s = data["summary"]
    assert s["diverged_at_s"] is None and s["peak_delta_rate_deg_s"] <= 25.0 + 1e-9
    rows = np.genfromtxt(data["histories"], delimiter=",", names=True)
    e = rows["e_rads"]
    assert np.degrees(np.max(np.abs(e))) <= s["peak_rate_error_deg_s"] * (1 + 1e-9)
    assert open(data["figure"], "rb").read(4) == b"\x89PNG"


def test_simulate_reports_a_diverging_loop(tmp_path, capsys):
    assert main(["simulate", "--controller", "lti", "--out", str(tmp_path)]) == 0
    assert "DIVERGED" in capsys.readouterr().out


def test_simulate_with_seeded_turbulence_is_reproducible(tmp_path, capsys):
    runs = []
    for _ in range(2):
        assert main(["simulate", "--controller", "ltv", "--disturbance", "turbulence", "--seed", "3",
                     "--out", str(tmp_path), "--json"]) == 0
        runs.append(json.loads(capsys.readouterr().out)["summary"])
    assert runs[0] == runs[1] and runs[0]["diverged_at_s"] is None


def test_user_mistakes_are_errors_not_tracebacks(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert main(["simulate", "--controller", "ltv", "--out", str(afile)]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err
    assert main(["vehicle", "--out", str(afile)]) == 2
    assert main(["simulate", "--controller", "ltv", "--vehicle", str(tmp_path)]) == 2
    assert "is a folder, not a file" in capsys.readouterr().err
    import pytest

    with pytest.raises(SystemExit) as info:
        main(["simulate", "--controller", "ltv", "--disturbance", "turbulence", "--seed", "-1"])
    assert info.value.code == 2 and "negative" in capsys.readouterr().err
