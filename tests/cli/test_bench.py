"""``lvhinf bench --quick --json``: the contract of its output (slow: ~10 s)."""

from __future__ import annotations

import json

import pytest

from lvhinf.cli.main import main


@pytest.mark.slow
def test_bench_quick_json_has_cases_and_ratios(capsys):
    assert main(["bench", "--quick", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {c["flights"] for c in data["cases"] if c["method"].startswith("lvhinf")} == {1, 100, 1000}
    assert data["ratio_vs_python_control"] > 1.0 and data["ratio_vs_solve_ivp"] > 1.0
    assert 0.0 < data["fraction_of_dgemm"] < 1.0
    d = data["design"]
    assert d["schedule_designs"] == 31 and d["schedule_wall_s"] > 0
    # Same RDE, two ways of evaluating A(t), B(t): the same X.
    assert d["rde_sampled_vs_direct_rel_diff"] < 1e-4
    assert 0.0 < d["gamma_opt_range"][0] <= d["gamma_opt_range"][1]
