"""Shared input checks: one place decides what a well-formed argument is.

Each check names the argument it rejects and what it expected, so that the
message is useful where the call was written, not deep inside LAPACK.
"""

from __future__ import annotations

import math
import numpy as np

from lvhinf.errors import InputError

__all__ = ["as_matrix", "as_positive_float", "readonly", "named_errors"]

#: What a wrong argument makes Python, NumPy or LAPACK raise deep inside.
_ARGUMENT_ERRORS = (TypeError, ValueError, AttributeError, OverflowError, ZeroDivisionError, IndexError, KeyError,
                    np.linalg.LinAlgError)


def named_errors(fn):
    """A public function whose every failure is an lvhinf error: a bad
    argument that slips past its checks and trips Python, NumPy or LAPACK
    inside comes out as an :class:`InputError` naming the function and the
    original error (chained, for debugging), never as a bare TypeError from
    three layers down. lvhinf's own errors pass unchanged."""
    import functools

    from lvhinf.errors import LvhinfError

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except LvhinfError:
            raise
        except RecursionError:
            raise InputError(f"{fn.__qualname__}: an argument is nested too deeply") from None
        except _ARGUMENT_ERRORS as exc:
            raise InputError(f"{fn.__qualname__}: an argument is not what it expects ({type(exc).__name__}: "
                             f"{str(exc)[:200]}); check the arguments' types, shapes and values") from exc

    return wrapper


def readonly(array: np.ndarray) -> np.ndarray:
    """Return ``array`` flagged read-only (results must not be mutated)."""
    array.setflags(write=False)
    return array


def as_matrix(
    value: object,
    name: str,
    *,
    rows: int | None = None,
    cols: int | None = None,
) -> np.ndarray:
    """Convert ``value`` to a finite real float64 matrix, checking its shape.

    Parameters
    ----------
    value : array_like
        A 2-D real array. A Python or NumPy scalar is accepted as 1x1.
    name : str
        The argument's name, used in error messages.
    rows, cols : int, optional
        The expected number of rows and columns.

    Returns
    -------
    ndarray
        A read-only C-contiguous float64 copy.

    Raises
    ------
    InputError
        Not numeric, complex, not 2-D, wrong number of rows or columns, or
        containing NaN or inf (the first offending entry is named).
    """
    try:
        array = np.array(value, dtype=None, copy=True)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise InputError(f"{name} is not a rectangular numeric array: {exc}") from None
    if array.dtype == object or not (
        np.issubdtype(array.dtype, np.number) or array.dtype == bool
    ):
        raise InputError(
            f"{name} must be a real numeric array; got dtype {array.dtype}"
        )
    if np.iscomplexobj(array):
        raise InputError(f"{name} must be real; got a complex array")
    if array.ndim == 0:
        array = array.reshape(1, 1)
    if array.ndim != 2:
        hint = ""
        if array.ndim == 1:
            hint = (
                f"; for a single column pass {name}.reshape(-1, 1), "
                f"for a single row {name}.reshape(1, -1)"
            )
        raise InputError(
            f"{name} must be a 2-D array; got {array.ndim}-D shape {array.shape}{hint}"
        )
    if rows is not None and array.shape[0] != rows:
        raise InputError(
            f"{name} has the wrong number of rows; expected {rows} instead of "
            f"{array.shape[0]} (shape {array.shape})"
        )
    if cols is not None and array.shape[1] != cols:
        raise InputError(
            f"{name} has the wrong number of columns; expected {cols} instead of "
            f"{array.shape[1]} (shape {array.shape})"
        )
    array = np.ascontiguousarray(array, dtype=np.float64)
    bad = ~np.isfinite(array)
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        raise InputError(
            f"{name} has a non-finite entry {array[i, j]} at row {i}, column {j} "
            f"({int(bad.sum())} non-finite entries in all)"
        )
    return readonly(array)


def as_positive_float(value: object, name: str, *, allow_inf: bool = False) -> float:
    """Return ``value`` as a float > 0, or raise :class:`InputError` (a bool,
    which Python counts as 1 or 0, is no number here)."""
    if isinstance(value, (bool, np.bool_)):
        raise InputError(f"{name} must be a positive number; got {value!r}")
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a positive number; got {value!r}") from None
    if math.isnan(number) or number <= 0.0 or (math.isinf(number) and not allow_inf):
        raise InputError(f"{name} must be a positive finite number; got {value!r}")
    return number
