"""Capture the numbers of reproduce and compare from the code before the one-kernel redesign (issue 11).

Run from the repository root at commit 43e7e53: python tests/data/golden/capture.py [SRC]; then gzip the two JSON files.
The tests compare the redesigned code against them (tests/studies/test_golden.py)."""
import json, sys, numpy as np
sys.path.insert(0, sys.argv[1] if len(sys.argv) > 1 else "src")
import lvhinf; 
from lvhinf.report.reproduction import reproduce
from lvhinf.report.reproduction_report import to_json, ReportFiles
from lvhinf.report.compare import compare_controllers, comparison_rows
from lvhinf.cli.main import _json_safe

rep = reproduce()
class F:  # files stub
    figures=[]; tables=[]; report=""
payload = to_json(rep, F)
for k in ("figures", "tables", "report", "timings_s"):
    payload.pop(k, None)
# flight histories (decimated) too: pitch error, delta, at 0.05 s
hist = {}
for key, f in rep.flights.items():
    for which in ("full", "window"):
        r = getattr(f, which)
        hist[f"{key}/{which}"] = {n: np.nan_to_num(r.histories[n][:, 0], nan=1e300).tolist() for n in ("e", "int_e", "vz", "delta", "delta_dot", "delta_c", "q_measured")}
payload["histories"] = hist
json.dump(_json_safe(payload), open("tests/data/golden/reproduce.json", "w"))
print("reproduce captured")
c = compare_controllers()
rows = comparison_rows(c)
out = {"rows": rows, "notes": c.notes,
       "gamma_curve": {"times_s": c.gamma_curve.times.tolist(), "gamma_lower": c.gamma_curve.gamma_lower.tolist(),
                       "gamma_opt": c.gamma_curve.gamma_opt.tolist(), "gamma": c.gamma_curve.gamma.tolist(), "K": c.gamma_curve.K.tolist()},
       "frozen_norm": {k: v.tolist() for k, v in c.frozen_norm.items()},
       "margins": {k: {name: fm.series(name).tolist() for name in ("rigid_pm_deg", "rigid_gm_db", "aero_gm_db", "delay_margin_s", "disk_alpha")} | {"stable": fm.stable.tolist()} for k, fm in c.margins.items()},
       "design_gamma": c.design_gamma,
       "flight_histories": {f"{k}/{s}": {n: np.asarray(f[n]).tolist() for n in ("t", "e", "int_e")} for (k, s), f in c.flights.items()},
       }
json.dump(_json_safe(out), open("tests/data/golden/compare.json", "w"))
print("compare captured")
