"""Block-sparse products with the modal basis: u = [Phi] q and [Phi]^T f (3-48, 3-49).

The normal modes of the prestressed straight string do not couple its DOF groups: the
prestress u_S is axial, so (K + K_g(u_S), M) splits into axial (u), torsional (theta_x) and
two bending planes ((v, theta_z) and (w, theta_y)), and each mode moves one group only.  The
eigensolver leaves round-off there (entries of 1e-17 to 3e-12 of a mode's largest, against
3e-3 and more for the smallest genuine one on the thesis' mesh): :func:`block_operator`
drops them and keeps the dense blocks (rows of a group x the modes that move it), a third
of [Phi] for the thesis case.  The products then read a third of the memory, which is what
the full model's step spends its time on.  Where the groups do couple (a mode moving two
groups beyond the threshold) they merge into one block; a fully coupled basis gives one
dense block and the plain product.

The kernels run through every block as contiguous axpy loops (no reductions: numba
vectorises them without reassociating, so the result does not depend on the SIMD width).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.sparse.csgraph import connected_components

__all__ = [
    "THRESHOLD",
    "BlockOperator",
    "apply",
    "apply3",
    "apply_transpose",
    "block_operator",
    "coupled_groups",
    "square_blocks",
    "to_dense",
]

#: an entry is round-off when below this fraction of its column's largest (module docstring)
THRESHOLD = 1e-9


class BlockOperator(NamedTuple):
    """A matrix A (n_rows, n_cols) as dense blocks A[rows_b][:, cols_b], every other entry
    zero.  Block b's rows are ``rows[row_ptr[b]:row_ptr[b + 1]]`` (likewise its columns),
    its values ``vals[val_ptr[b]:val_ptr[b + 1]]`` row-major (n_r, n_c) and ``vals_t`` the
    same block transposed, row-major (n_c, n_r)."""

    rows: np.ndarray
    cols: np.ndarray
    row_ptr: np.ndarray
    col_ptr: np.ndarray
    val_ptr: np.ndarray
    vals: np.ndarray
    vals_t: np.ndarray
    n_rows: int
    n_cols: int


def block_operator(A: np.ndarray, row_group: np.ndarray, scale: np.ndarray | None = None,
                   threshold: float = THRESHOLD) -> BlockOperator:
    """The blocks of A whose rows are labelled by ``row_group`` (e.g. the DOF of each row
    in its node): a (group, column) pair counts when some entry of the group's rows in that
    column exceeds ``threshold`` times the column's ``scale`` (default: its largest entry;
    for rows taken from a basis, the mode's largest over the whole basis); groups that share
    a column merge (connected components).  Entries outside the blocks are dropped (below
    the threshold by construction)."""
    A = np.asarray(A, dtype=float)
    row_group = np.asarray(row_group)
    labels = np.unique(row_group)
    scale = np.abs(A).max(axis=0) if scale is None else np.asarray(scale, dtype=float)
    sig = np.array([np.abs(A[row_group == g]).max(axis=0, initial=0.0) > threshold * scale
                    for g in labels]) & (scale > 0.0)
    _, component = connected_components(sp.csr_matrix(sig.astype(float) @ sig.T.astype(float)),
                                        directed=False)
    rows, cols, vals, vals_t = [], [], [], []
    for r in np.unique(component):
        members = np.flatnonzero(component == r)
        c = np.flatnonzero(sig[members].any(axis=0))
        if c.size == 0:
            continue
        rw = np.flatnonzero(np.isin(row_group, labels[members]))
        block = A[np.ix_(rw, c)]
        rows.append(rw)
        cols.append(c)
        vals.append(block.ravel())
        vals_t.append(block.T.ravel())

    def ptr(parts):
        return np.concatenate([[0], np.cumsum([p.size for p in parts])]).astype(np.int64)

    def cat(parts, dtype):
        return np.ascontiguousarray(np.concatenate(parts) if parts else np.zeros(0), dtype)

    return BlockOperator(rows=cat(rows, np.int64), cols=cat(cols, np.int64),
                         row_ptr=ptr(rows), col_ptr=ptr(cols), val_ptr=ptr(vals),
                         vals=cat(vals, float), vals_t=cat(vals_t, float),
                         n_rows=A.shape[0], n_cols=A.shape[1])


def coupled_groups(matrices, threshold: float = THRESHOLD) -> tuple[np.ndarray, np.ndarray]:
    """Groups of modes that the reduced matrices couple: i and j are linked when
    |A_ij| > threshold sqrt(|A_ii A_jj|) in one of ``matrices`` (n, n); the groups are the
    connected components (a fully coupled set, e.g. random matrices (4-2), is one group).
    Returns (index, ptr): group b is ``index[ptr[b]:ptr[b + 1]]``, ascending."""
    n = matrices[0].shape[0]
    linked = np.zeros((n, n), dtype=bool)
    for A in matrices:
        d = np.sqrt(np.abs(np.diag(A)))
        linked |= np.abs(A) > threshold * np.outer(d, d)
    count, label = connected_components(sp.csr_matrix(linked), directed=False)
    index = np.argsort(label, kind="stable").astype(np.int64)
    ptr = np.concatenate([[0], np.cumsum(np.bincount(label, minlength=count))]).astype(np.int64)
    return index, ptr


@njit(cache=True)
def square_blocks(A, index, ptr):
    """The square diagonal blocks A[g][:, g] of the groups (``index``, ``ptr``) of
    :func:`coupled_groups` as a :class:`BlockOperator`."""
    size = 0
    for b in range(ptr.size - 1):
        size += (ptr[b + 1] - ptr[b]) ** 2
    vals, vals_t = np.empty(size), np.empty(size)
    val_ptr = np.zeros(ptr.size, dtype=np.int64)
    for b in range(ptr.size - 1):
        g = index[ptr[b]:ptr[b + 1]]
        m, v0 = g.size, val_ptr[b]
        for i in range(m):
            for j in range(m):
                vals[v0 + i * m + j] = vals_t[v0 + j * m + i] = A[g[i], g[j]]
        val_ptr[b + 1] = v0 + m * m
    return BlockOperator(index, index, ptr, ptr, val_ptr, vals, vals_t, A.shape[0], A.shape[1])


def to_dense(op: BlockOperator) -> np.ndarray:
    """The matrix the blocks stand for (dropped entries zero)."""
    A = np.zeros((op.n_rows, op.n_cols))
    for b in range(op.row_ptr.size - 1):
        rw = op.rows[op.row_ptr[b]:op.row_ptr[b + 1]]
        c = op.cols[op.col_ptr[b]:op.col_ptr[b + 1]]
        A[np.ix_(rw, c)] = op.vals[op.val_ptr[b]:op.val_ptr[b + 1]].reshape(rw.size, c.size)
    return A


@njit(cache=True)
def apply3(op, x0, x1, x2, u0, u1, u2):
    """u_k <- A x_k for three vectors in one pass over A (u = Phi q, u' and u'')."""
    rows, cols, rp, cp, vp, vt = op.rows, op.cols, op.row_ptr, op.col_ptr, op.val_ptr, op.vals_t
    u0[:] = 0.0
    u1[:] = 0.0
    u2[:] = 0.0
    w = np.empty((3, op.n_rows))
    for b in range(rp.size - 1):
        r0, nr, c0, nc, v0 = rp[b], rp[b + 1] - rp[b], cp[b], cp[b + 1] - cp[b], vp[b]
        w0, w1, w2 = w[0, :nr], w[1, :nr], w[2, :nr]
        w0[:] = 0.0
        w1[:] = 0.0
        w2[:] = 0.0
        for j in range(nc):
            c = cols[c0 + j]
            a0, a1, a2 = x0[c], x1[c], x2[c]
            col = vt[v0 + j * nr:v0 + (j + 1) * nr]
            for i in range(nr):
                w0[i] += col[i] * a0
                w1[i] += col[i] * a1
                w2[i] += col[i] * a2
        for i in range(nr):
            r = rows[r0 + i]
            u0[r], u1[r], u2[r] = w0[i], w1[i], w2[i]


@njit(cache=True)
def apply(op, x, u):
    """u <- A x."""
    rows, cols, rp, cp, vp, vt = op.rows, op.cols, op.row_ptr, op.col_ptr, op.val_ptr, op.vals_t
    u[:] = 0.0
    w = np.empty(op.n_rows)
    for b in range(rp.size - 1):
        r0, nr, c0, nc, v0 = rp[b], rp[b + 1] - rp[b], cp[b], cp[b + 1] - cp[b], vp[b]
        wb = w[:nr]
        wb[:] = 0.0
        for j in range(nc):
            a = x[cols[c0 + j]]
            col = vt[v0 + j * nr:v0 + (j + 1) * nr]
            for i in range(nr):
                wb[i] += col[i] * a
        for i in range(nr):
            u[rows[r0 + i]] = wb[i]


@njit(cache=True)
def apply_transpose(op, f, out, scale):
    """out <- scale A^T f (the reduced force of a global one: scale -1 gives -Phi^T f)."""
    rows, cols, rp, cp, vp, vals = op.rows, op.cols, op.row_ptr, op.col_ptr, op.val_ptr, op.vals
    out[:] = 0.0
    acc = np.empty(op.n_cols)
    for b in range(rp.size - 1):
        r0, nr, c0, nc, v0 = rp[b], rp[b + 1] - rp[b], cp[b], cp[b + 1] - cp[b], vp[b]
        ab = acc[:nc]
        ab[:] = 0.0
        for i in range(nr):
            fi = f[rows[r0 + i]]
            row = vals[v0 + i * nc:v0 + (i + 1) * nc]
            for j in range(nc):
                ab[j] += row[j] * fi
        for j in range(nc):
            out[cols[c0 + j]] = scale * ab[j]
