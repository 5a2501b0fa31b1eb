"""The full model's step matrices, computed once per step size (Appendix D, Eq. D-4).

K_eff = K + b0 M + b1 C of the Newmark step (b0, b1:
:func:`drillstring.dynamics.kernels.newmark._constants`) inverted by mode group, and the
products the step of :mod:`drillstring.dynamics.kernels.full` takes from it: with them the
linear part of a step costs two n x n matrix-vector products.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from drillstring.dynamics.kernels import blocks
from drillstring.dynamics.kernels.newmark import _constants as coefficients

__all__ = ["Plan", "effective_inverse"]


class Plan(NamedTuple):
    """What a step of size h needs (:func:`effective_inverse`); the n x n products are
    block-diagonal over the mode groups (blocks.BlockOperator)."""

    kinv: tuple              # K_eff^-1
    km: tuple                # K_eff^-1 M
    kc: tuple                # K_eff^-1 C
    c0: np.ndarray           # K_eff^-1 (g + b_u f_c)
    kwt: np.ndarray          # (K_eff^-1 W)^T
    G: np.ndarray            # W^T K_eff^-1 W


@njit(cache=True)
def effective_inverse(M, C, K, W, g, f_c, h, groups, group_ptr):
    """What a step of size h needs, computed once per step size: K_eff^-1 (D-4),
    K_eff^-1 M, K_eff^-1 C, c = K_eff^-1 (g + b_u f_c), (K_eff^-1 W)^T and G = W^T K_eff^-1 W.
    With them the linear part of a step costs two n x n matrix-vector products.

    M, C, K couple only the modes within each group (``groups``, ``group_ptr``:
    :func:`drillstring.dynamics.kernels.blocks.coupled_groups`; the entries between groups
    are round-off), so K_eff^-1 is inverted group by group and the three n x n products are
    block-diagonal :class:`~drillstring.dynamics.kernels.blocks.BlockOperator`."""
    b0, b1 = coefficients(h)[:2]
    n = M.shape[0]
    kinv, km, kc = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    for b in range(group_ptr.size - 1):
        gr = groups[group_ptr[b]:group_ptr[b + 1]]
        m = gr.size
        keff, mb, cb = np.empty((m, m)), np.empty((m, m)), np.empty((m, m))
        for i in range(m):
            for j in range(m):
                mb[i, j], cb[i, j] = M[gr[i], gr[j]], C[gr[i], gr[j]]
                keff[i, j] = K[gr[i], gr[j]] + b0 * mb[i, j] + b1 * cb[i, j]
        inv = np.linalg.inv(keff)
        inv_m, inv_c = inv @ mb, inv @ cb
        for i in range(m):
            for j in range(m):
                kinv[gr[i], gr[j]] = inv[i, j]
                km[gr[i], gr[j]], kc[gr[i], gr[j]] = inv_m[i, j], inv_c[i, j]
    kw = kinv @ W
    return (blocks.square_blocks(kinv, groups, group_ptr),
            blocks.square_blocks(km, groups, group_ptr),
            blocks.square_blocks(kc, groups, group_ptr), kinv @ (g + W[:, 0] * f_c),
            np.ascontiguousarray(kw.T), W.T @ kw)
