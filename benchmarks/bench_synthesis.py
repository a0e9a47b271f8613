"""Timing of lvhinf's H∞ state-feedback synthesis beside python-control's hinfsyn.

Run:  python benchmarks/bench_synthesis.py [--quick]

For the paper's 3-state problem (t = 60 s, Table 2) and a COMPleib subset it
prints, per problem, the median wall time of one fixed-γ solve (Riccati +
checks + certificate) and of one optimal-γ search, and beside them the time of
python-control's ``hinfsyn`` (SLICOT SB10AD, output feedback with its own
γ-iteration) on the problems that meet SB10AD's assumptions. The two solve
different problems (state vs output feedback) on the same plant; the ratio is a
scale, not a race. All in one process; needs the ``test`` extra (control,
slycot).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from lvhinf import LvhinfError, hinf_state_feedback
from lvhinf.control.design import DEFAULT_WEIGHTS
from lvhinf.vehicle import paper_coefficients, tracking_error_plant

HERE = Path(__file__).resolve().parent
COMPLEIB = HERE.parent / "tests" / "data" / "compleib"  # the COMPleib problems of the tests
SUBSET = ["AC4", "AC6", "AC15", "DIS2", "DIS4", "HE1", "HE4", "NN4", "REA1", "EB1", "AC10", "CM2"]


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def load(name: str) -> dict:
    d = json.loads((COMPLEIB / f"{name}.json").read_text())
    shapes = {
        "A": (d["nx"], d["nx"]), "B1": (d["nx"], d["nw"]), "B2": (d["nx"], d["nu"]),
        "C1": (d["nz"], d["nx"]), "C2": (d["ny"], d["nx"]), "D11": (d["nz"], d["nw"]),
        "D12": (d["nz"], d["nu"]), "D21": (d["ny"], d["nw"]),
    }
    return {k: np.array(d[k], float).reshape(s) for k, s in shapes.items()}


def _hinfsyn_worker(p: dict, repeats: int, queue) -> None:
    import control

    nu, ny = p["B2"].shape[1], p["C2"].shape[0]
    P = control.ss(
        p["A"],
        np.hstack([p["B1"], p["B2"]]),
        np.vstack([p["C1"], p["C2"]]),
        np.block([[p["D11"], p["D12"]], [p["D21"], np.zeros((ny, nu))]]),
    )
    try:
        control.hinfsyn(P, ny, nu)
    except Exception as exc:  # SB10AD's assumptions fail (D21 rank, j-axis zeros, ...)
        queue.put(f"fails: {type(exc).__name__}")
        return
    queue.put(median_time(lambda: control.hinfsyn(P, ny, nu), repeats))


def hinfsyn_time(p: dict, repeats: int, timeout_s: float) -> float | str:
    """Median time of python-control's hinfsyn, in a child process.

    SB10AD can iterate for minutes (python-control starts its γ-iteration at
    1e100), so it runs with a timeout in a process of its own.
    """
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_hinfsyn_worker, args=(p, repeats, queue))
    proc.start()
    proc.join(timeout_s)
    if proc.is_alive():
        proc.kill()
        proc.join()
        return f"> {timeout_s:g} s"
    return queue.get() if not queue.empty() else "crashed"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and problems")
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds allowed per hinfsyn run")
    args = parser.parse_args(argv)
    repeats = 3 if args.quick else 11

    plant = tracking_error_plant(paper_coefficients(60.0))
    C1, D12 = DEFAULT_WEIGHTS.matrices()
    problems = [("paper t=60 s", dict(A=plant.A, B1=plant.Bw, B2=plant.B, C1=C1, D12=D12, D11=None), 20.0)]
    if COMPLEIB.is_dir():
        for name in SUBSET[:5] if args.quick else SUBSET:
            p = load(name)
            problems.append((name, p, None))
    else:
        print(f"(COMPleib not found at {COMPLEIB}; paper problem only)", file=sys.stderr)

    header = f"{'problem':14s} {'nx':>3s} {'fixed-γ ms':>11s} {'γ-opt ms':>9s} {'solves':>6s} {'hinfsyn ms':>11s} {'γ-opt/hinfsyn':>13s}"
    print(header)
    print("-" * len(header))
    for name, p, gamma in problems:
        args5 = (p["A"], p["B1"], p["B2"], p["C1"], p["D12"], p["D11"])
        try:
            opt = hinf_state_feedback(*args5)
        except LvhinfError as exc:
            print(f"{name:14s} skipped: {type(exc).__name__}")
            continue
        gamma = gamma or 1.1 * opt.gamma_opt
        t_fixed = median_time(lambda: hinf_state_feedback(*args5, gamma=gamma), repeats)
        t_opt = median_time(lambda: hinf_state_feedback(*args5), repeats)
        t_syn = hinfsyn_time(p, repeats, args.timeout) if "C2" in p else "n/a"
        if isinstance(t_syn, float):
            syn, ratio = f"{1e3 * t_syn:11.2f}", f"{t_opt / t_syn:13.2f}"
        else:
            syn, ratio = f"{t_syn[:11]:>11s}", f"{'':>13s}"
        print(f"{name:14s} {p['A'].shape[0]:3d} {1e3 * t_fixed:11.2f} {1e3 * t_opt:9.2f} {opt.iterations:6d} {syn} {ratio}")
    print("\nfixed-γ: one Riccati solve + checks + closed-loop certificate; γ-opt: bracket,")
    print("bisection to rtol 1e-4 (each step certified), back-off design. hinfsyn: SB10AD")
    print("output-feedback synthesis of the same plant (fails: its assumptions do not hold;")
    print("> T s: did not finish within the timeout).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
