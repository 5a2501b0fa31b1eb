"""Block-sparse products of the full model's step (dynamics/kernels/blocks.py): the blocks
of the modal basis and of the reduced matrices against the dense products they replace."""

from __future__ import annotations

import numpy as np
import pytest

from drillstring.config import Config, with_overrides
from drillstring.dynamics.full import FullString
from drillstring.dynamics.kernels import blocks
from drillstring.dynamics.kernels.full_plan import effective_inverse
from drillstring.dynamics.kernels.newmark import _constants as coefficients
from drillstring.fem import assembly

SMALL = ["simulation.modes.lateral=20", "simulation.modes.torsional=2",
         "simulation.modes.axial=2"]


@pytest.fixture(scope="module")
def reduced():
    return FullString(with_overrides(Config(), SMALL)).reduced_model


def test_basis_splits_into_axial_torsional_and_two_bending_blocks(reduced):
    phi = reduced.reduced.basis
    op = reduced.basis_blocks
    assert op.row_ptr.size - 1 == 4
    # every mode in one block; the dropped entries are round-off (< 1e-9 of the mode)
    assert np.array_equal(np.sort(op.cols), np.arange(phi.shape[1]))
    dropped = np.abs(phi - blocks.to_dense(op)) / np.abs(phi).max(axis=0)
    assert dropped.max() < 1e-9
    # the bending blocks are (v, theta_z) and (w, theta_y)
    fields = {frozenset(op.rows[op.row_ptr[b]:op.row_ptr[b + 1]] % assembly.NODE_DOFS)
              for b in range(4)}
    dof = assembly.DOF
    assert fields == {frozenset({dof["u"]}), frozenset({dof["theta_x"]}),
                      frozenset({dof["v"], dof["theta_z"]}),
                      frozenset({dof["w"], dof["theta_y"]})}


def test_block_products_equal_the_dense_products_of_the_blocks(reduced):
    op = reduced.basis_blocks
    dense = blocks.to_dense(op)
    rng = np.random.default_rng(3)
    x = rng.normal(size=(3, op.n_cols))
    f = rng.normal(size=op.n_rows)
    u = [np.empty(op.n_rows) for _ in range(3)]
    blocks.apply3(op, *x, *u)
    for k in range(3):   # a different summation order than numpy's: round-off apart
        exact = dense @ x[k]
        np.testing.assert_allclose(u[k], exact, rtol=0, atol=1e-13 * np.abs(exact).max())
    one = np.empty(op.n_rows)
    blocks.apply(op, x[0], one)
    np.testing.assert_array_equal(one, u[0])
    out = np.empty(op.n_cols)
    blocks.apply_transpose(op, f, out, -2.0)
    np.testing.assert_allclose(out, -2.0 * dense.T @ f, rtol=0,
                               atol=1e-13 * np.abs(dense.T @ f).max())


def test_coupled_groups_merge_into_one_block():
    rng = np.random.default_rng(4)
    A = rng.normal(size=(12, 5))
    op = blocks.block_operator(A, np.arange(12) % 3)       # every group moves every column
    assert op.row_ptr.size == 2
    np.testing.assert_array_equal(blocks.to_dense(op), A)
    M = np.diag(rng.uniform(1, 2, 6))
    M[1, 4] = M[4, 1] = 0.3                                 # couples modes 1 and 4
    index, ptr = blocks.coupled_groups((M, np.eye(6)))
    groups = [set(index[ptr[b]:ptr[b + 1]].tolist()) for b in range(ptr.size - 1)]
    assert sorted(groups, key=min) == [{0}, {1, 4}, {2}, {3}, {5}]
    index, ptr = blocks.coupled_groups((rng.normal(size=(6, 6)),))
    assert ptr.tolist() == [0, 6]                           # random matrices: one group


def test_effective_inverse_by_groups_is_the_inverse_of_the_block_diagonal_matrix(reduced):
    red = reduced.reduced
    M, C, K = red.mass, red.damping, red.stiffness
    index, ptr = blocks.coupled_groups((M, C, K))
    assert ptr.size - 1 > 1
    W = np.ascontiguousarray(reduced.interface.T)
    kinv, km, _, _, _, G = effective_inverse(M, C, K, W, red.source, 1e3, 1e-3, index, ptr)
    b0, b1 = coefficients(1e-3)[:2]
    exact = np.linalg.inv(K + b0 * M + b1 * C)              # dense, with the round-off
    scale = np.abs(exact).max()
    np.testing.assert_allclose(blocks.to_dense(kinv), exact, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(blocks.to_dense(km), exact @ M, rtol=0,
                               atol=1e-10 * np.abs(exact @ M).max())
    np.testing.assert_allclose(G, W.T @ exact @ W, rtol=1e-9, atol=1e-12 * np.abs(G).max())
