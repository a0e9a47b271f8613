"""The toolkit's numba settings, said once: every compiled function of
lvhinf is made by one of these decorators.

* ``compiled``: a compiled function, cached on disk (numba's ``cache=True``:
  a new install compiles once), with NumPy's error model (a division by zero
  gives inf or NaN as NumPy's would, not an exception: the flight kernel
  detects a diverging flight by its values);
* ``inlined``: the same, inlined into its callers at numba's IR level (the
  kernel's per-flight laws: the loops over a block of flights then compile to
  straight-line SIMD code);
* ``parallel``: the same, with ``prange`` loops run on numba's threads (the
  kernel's blocks of flights, the campaign's per-flight winds);
* ``ufunc(signature)``: a cached NumPy ufunc of a compiled scalar law (the
  NumPy-facing side of a law the kernel also inlines).

No fast-math anywhere: each flight's arithmetic is the same IEEE sequence
whatever its batch (campaign results do not depend on the chunking).

numba stamps a cached function with its own source file only, yet the
machine code of everything it calls (the kernel inlines every form's hooks
and the plants' laws) is cached with it: an edited law would fly stale in
the kernel. So on import the sources of every module that compiles with
these decorators are hashed together, and when the hash is not the one the
caches were made with, lvhinf's numba caches are removed (they are then
compiled afresh, once).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from numba import njit, vectorize

__all__ = ["compiled", "inlined", "parallel", "ufunc"]

compiled = njit(cache=True, error_model="numpy")
inlined = njit(cache=True, inline="always", error_model="numpy")
parallel = njit(cache=True, parallel=True, error_model="numpy")


def ufunc(*signatures: str):
    """A cached ufunc of the given signatures, e.g. ``ufunc("float64(float64, float64)")``."""
    return vectorize(list(signatures), cache=True)


_STAMP = "numba_sources.sha256"


def _sources_digest(root: Path) -> str:
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        text = path.read_bytes()
        if path.name == "_jit.py" or b"lvhinf._jit" in text:
            digest.update(path.relative_to(root).as_posix().encode() + b"\0" + text + b"\0")
    return digest.hexdigest()


def _refresh_stale_caches(root: Path | None = None) -> None:
    """Remove lvhinf's numba caches made from other sources (see the module
    docstring); best effort: a read-only install keeps what it has."""
    root = Path(__file__).resolve().parent if root is None else root
    try:
        digest = _sources_digest(root)
        stamp = root / "__pycache__" / _STAMP
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return
        places = [d for d in root.rglob("__pycache__") if d.is_dir()]
        if os.environ.get("NUMBA_CACHE_DIR"):
            places.append(Path(os.environ["NUMBA_CACHE_DIR"]))
        for place in places:
            for pattern in ("*.nbi", "*.nbc"):
                for path in place.rglob(pattern):
                    if "lvhinf" in path.as_posix():
                        path.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        partial = stamp.with_name(f"{_STAMP}.{os.getpid()}.tmp")
        partial.write_text(digest + "\n")
        os.replace(partial, stamp)
    except OSError:
        pass


_refresh_stale_caches()
