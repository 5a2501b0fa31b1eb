"""The vector products of the axial-torsional step (dynamics/kernels/simd.py): the same bits as
the row-by-row product that sums the same terms in the same order, for any number of modes
(blocks of 12, 8, 4 rows and the rows left over)."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from drillstring.dynamics.kernels.simd import transposed_products


@njit(cache=True)
def _vector(a_t, b_t, c, x, z, y):
    transposed_products(a_t, b_t, c, x, z, y)


def _row_by_row(a, b, c, x, z):
    """y_i = c_i + sum_j (A_ij x_j + B_ij z_j), one term at a time, j = 0, 1, ... (Python
    floats: the reference order of the sums)."""
    n = x.size
    y = np.empty(n)
    for i in range(n):
        s = float(c[i])
        for j in range(n):
            s += float(a[i, j]) * float(x[j]) + float(b[i, j]) * float(z[j])
        y[i] = s
    return y


@pytest.mark.parametrize("n", [1, 3, 4, 8, 12, 15, 20, 29])
def test_the_same_bits_as_the_ordered_sums(n):
    rng = np.random.default_rng(n)
    a, b = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    c, x, z = rng.standard_normal(n), rng.standard_normal(n), rng.standard_normal(n)
    y = np.full(n, np.nan)
    _vector(np.ascontiguousarray(a.T), np.ascontiguousarray(b.T), c, x, z, y)
    assert np.array_equal(y, _row_by_row(a, b, c, x, z))
    np.testing.assert_allclose(y, c + a @ x + b @ z, rtol=1e-12, atol=1e-12)


def test_arrays_that_are_not_c_contiguous_are_refused():
    """The vector loads read 4 consecutive entries: a strided array would give wrong sums, so
    it does not compile."""
    from numba.core.errors import TypingError

    n = 8
    rng = np.random.default_rng(0)
    a_t = rng.standard_normal((n, 2 * n))[:, ::2]          # rows strided: layout "A"
    b_t, c, x, z = np.eye(n), np.zeros(n), np.ones(n), np.ones(n)
    with pytest.raises(TypingError, match="C-contiguous"):
        njit(lambda a_t, b_t, c, x, z, y: transposed_products(a_t, b_t, c, x, z, y))(
            a_t, b_t, c, x, z, np.empty(n))
