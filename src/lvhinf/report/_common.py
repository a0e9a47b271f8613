"""Shared helpers of the figure modules."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def wrap_title(text: str, width: int = 90, max_lines: int = 4) -> str:
    """``text`` wrapped at ``width`` to at most ``max_lines`` lines, cut with an
    ellipsis where longer (a title taken from a file's description stays a title)."""
    import textwrap

    limit = width * max_lines
    text = " ".join(str(text)[: limit + 1].split())
    if len(text) > limit:
        text = text[: limit - 3].rstrip() + "..."
    return "\n".join(textwrap.wrap(text, width, max_lines=max_lines, placeholder=" ...") or [""])


def save(fig, path) -> Path:
    """Write ``fig`` as PNG at ``path`` (folders created) and close it; the
    file is written to a temporary name and renamed (never half a PNG)."""
    from lvhinf._files import atomic_write

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    finally:
        plt.close(fig)
    return path
