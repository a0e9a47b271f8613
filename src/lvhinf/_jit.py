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
"""

from __future__ import annotations

from numba import njit, vectorize

__all__ = ["compiled", "inlined", "parallel", "ufunc"]

compiled = njit(cache=True, error_model="numpy")
inlined = njit(cache=True, inline="always", error_model="numpy")
parallel = njit(cache=True, parallel=True, error_model="numpy")


def ufunc(*signatures: str):
    """A cached ufunc of the given signatures, e.g. ``ufunc("float64(float64, float64)")``."""
    return vectorize(list(signatures), cache=True)
