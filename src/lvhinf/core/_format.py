"""One-line text of result objects (their ``__repr__``): a few significant
digits and the shapes of arrays, never whole arrays."""

from __future__ import annotations

import numpy as np

__all__ = ["brief_matrix", "count"]


def brief_matrix(M, *, digits: int = 4, max_entries: int = 6) -> str:
    """'(1x3) [[1.414, 1.58, 0.002374]]' for a small matrix, '(5x12) array'
    for a larger one."""
    M = np.asarray(M)
    shape = "x".join(str(n) for n in M.shape) or "scalar"
    if M.size == 0 or M.size > max_entries or np.iscomplexobj(M):
        return f"({shape}) array" if M.size else f"({shape}) empty"
    rows = np.atleast_2d(M)
    body = "; ".join(", ".join(f"{float(v):.{digits}g}" for v in row) for row in rows)
    return f"({shape}) [{body}]"


def count(n: int, noun: str) -> str:
    """'1 state', '3 states'."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"
