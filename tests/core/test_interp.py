"""The uniform-grid interpolant against numpy.interp."""

import numpy as np
import pytest

from lvhinf.core.interp import uniform_interpolant


def test_matches_numpy_interp_and_holds_outside():
    t = np.linspace(2.0, 7.0, 51)
    values = np.column_stack([np.sin(t), t**2])
    f = uniform_interpolant(2.0, 0.1, values)
    for x in (2.0, 2.03, 4.55, 7.0, 6.999):
        assert np.allclose(f(x), [np.interp(x, t, values[:, 0]), np.interp(x, t, values[:, 1])], rtol=1e-12)
    assert np.allclose(f(-1.0), values[0]) and np.allclose(f(9.0), values[-1])
    with pytest.raises(ValueError):
        uniform_interpolant(0.0, 0.0, values)
