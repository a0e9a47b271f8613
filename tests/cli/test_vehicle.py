"""``lvhinf vehicle``: table and figures written, Tables 1-2 reproduced."""

from __future__ import annotations

import json

from lvhinf.cli.main import main
from lvhinf.vehicle.io import read_table


def test_vehicle_command_writes_table_and_figures(tmp_path, capsys):
    assert main(["vehicle", "--out", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    table = read_table(data["table"])
    assert len(table) >= 301 and table.span == (0.0, 150.0)
    assert len(data["figures"]) == 4
    for fig in data["figures"]:
        head = open(fig, "rb").read(8)
        assert head == b"\x89PNG\r\n\x1a\n"
    worst = max(abs(x) for d in data["paper_relative_error"].values() for x in d.values())
    assert worst < 1e-3
    assert 40.0 < data["max_qbar_time_s"] < 70.0  # max-q in the transonic/low-supersonic region
