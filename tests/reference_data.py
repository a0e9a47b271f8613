"""Test helpers: the reference data in tests/data and its loaders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


#: The reference data the tests use, copied into the repository with their
#: sources (each folder's README.md): a clone with nothing beside it passes.
DATA = REPO / "tests" / "data"
COMPLEIB = DATA / "compleib"
GREENSITE = DATA / "greensite" / "GreensiteLPV_DATA.txt"


def compleib_problem(name: str) -> dict:
    """One COMPleib problem as float arrays (A, B1, B2, C1, C2, D11, D12, D21)."""
    data = json.loads((COMPLEIB / f"{name}.json").read_text())
    nx, nw, nu, nz, ny = (data[k] for k in ("nx", "nw", "nu", "nz", "ny"))
    shapes = {
        "A": (nx, nx), "B1": (nx, nw), "B2": (nx, nu), "C1": (nz, nx), "C2": (ny, nx),
        "D11": (nz, nw), "D12": (nz, nu), "D21": (ny, nw),
    }
    problem = {key: np.array(data[key], dtype=float).reshape(shape) for key, shape in shapes.items()}
    problem["name"] = data["name"]
    return problem


def compleib_names() -> list[str]:
    names = sorted(p.stem for p in COMPLEIB.glob("*.json"))
    assert names, f"{COMPLEIB}: no COMPleib problems (the test data are part of the repository)"
    return names


def state_feedback_args(problem: dict) -> tuple:
    return tuple(problem[k] for k in ("A", "B1", "B2", "C1", "D12", "D11"))
