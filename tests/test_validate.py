"""The shared input checks: every rejection names the argument and the fault."""

from __future__ import annotations

import numpy as np
import pytest

from lvhinf._validate import as_matrix, as_positive_float
from lvhinf.errors import InputError


def test_matrix_is_a_readonly_float_copy():
    source = [[1, 2], [3, 4]]
    M = as_matrix(source, "A", rows=2, cols=2)
    assert M.dtype == np.float64 and not M.flags.writeable
    with pytest.raises(ValueError):
        M[0, 0] = 5.0
    assert as_matrix(3.0, "D").shape == (1, 1)


@pytest.mark.parametrize(
    "value, kwargs, message",
    [
        ([[1.0, 2.0]], {"rows": 2}, "X has the wrong number of rows; expected 2 instead of 1"),
        ([[1.0, 2.0]], {"cols": 3}, "X has the wrong number of columns; expected 3 instead of 2"),
        ([1.0, 2.0], {}, r"X must be a 2-D array; got 1-D shape \(2,\)"),
        (np.ones((2, 2, 2)), {}, "X must be a 2-D array; got 3-D"),
        ([[1.0, np.inf]], {}, "X has a non-finite entry inf at row 0, column 1"),
        ([["a", "b"]], {}, "X must be a real numeric array"),
        ([[1.0], [1.0, 2.0]], {}, "X is not a rectangular numeric array"),
        ([[1 + 2j]], {}, "X must be real"),
    ],
)
def test_matrix_errors(value, kwargs, message):
    with pytest.raises(InputError, match=message):
        as_matrix(value, "X", **kwargs)


def test_scalars():
    assert as_positive_float("2.5", "gamma") == 2.5
    for bad in (0, -1, float("nan"), float("inf"), "x", None):
        with pytest.raises(InputError, match="gamma must be a positive"):
            as_positive_float(bad, "gamma")
    assert as_positive_float(float("inf"), "gamma", allow_inf=True) == float("inf")
