"""Test helpers: where the shared reference data lives, and its loaders."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]


def shared_dir() -> Path | None:
    """The project's shared/ folder: $LVHINF_SHARED, or ../shared beside the repo."""
    candidates = [os.environ.get("LVHINF_SHARED"), REPO.parent / "shared"]
    for candidate in candidates:
        if candidate and (Path(candidate) / "benchmarks" / "compleib").is_dir():
            return Path(candidate)
    return None


def require_shared() -> Path:
    """shared/ or a skip (a failure under CI, where it must be present)."""
    path = shared_dir()
    if path is None:
        message = "shared/ reference data not found (set LVHINF_SHARED or clone beside shared/)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return path


def compleib_problem(name: str) -> dict:
    """One COMPleib problem as float arrays (A, B1, B2, C1, C2, D11, D12, D21)."""
    data = json.loads((require_shared() / "benchmarks" / "compleib" / f"{name}.json").read_text())
    nx, nw, nu, nz, ny = (data[k] for k in ("nx", "nw", "nu", "nz", "ny"))
    shapes = {
        "A": (nx, nx), "B1": (nx, nw), "B2": (nx, nu), "C1": (nz, nx), "C2": (ny, nx),
        "D11": (nz, nw), "D12": (nz, nu), "D21": (ny, nw),
    }
    problem = {key: np.array(data[key], dtype=float).reshape(shape) for key, shape in shapes.items()}
    problem["name"] = data["name"]
    return problem


def compleib_names() -> list[str]:
    path = shared_dir()
    if path is None:
        return []
    return sorted(p.stem for p in (path / "benchmarks" / "compleib").glob("*.json"))


def state_feedback_args(problem: dict) -> tuple:
    return tuple(problem[k] for k in ("A", "B1", "B2", "C1", "D12", "D11"))
