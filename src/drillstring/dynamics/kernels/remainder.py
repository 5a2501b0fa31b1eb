"""f_se, the strain-energy remainder of the geometric nonlinearity (3-26, 3-46), compiled.

    f_se(u) = grad U(u_S + u) - grad U(u_S) - H(u_S) u,   U = sum_eq w_q l_e e(B_eq u_e)

with the element B matrices, Gauss weights and section constants of
:func:`drillstring.dynamics.kernels.nonlinear.nonlinear_data` and the prestressed state of
:func:`~drillstring.dynamics.kernels.nonlinear.prestressed`.

The full model evaluates f_se at every step, so :class:`RemainderData` stores them with the
element index innermost and the kernel runs each operation across all elements at once
(numba vectorises these loops; the density gradient runs across all Gauss points).  Every
element still sees the same operations in the same order as a loop over the elements would
do (products with exact zeros skipped), so the result does not depend on the layout.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from drillstring.dynamics.kernels import _nonlinear_generated as gen

__all__ = ["STRAIN_TERMS", "RemainderData", "remainder_data", "remainder_force_kernel"]

# entries of each strain row of STRAIN_DOFS that are not padding (u' and theta_x' depend on
# two local DOFs; their rows are padded to four with zeros)
STRAIN_TERMS = np.array([2, 4, 4, 2, 4, 4, 4, 4])


class RemainderData(NamedTuple):
    """The arrays of :func:`remainder_force_kernel`, element index last.

    g_s : strains at u_S, (n_q, 8, n_el); b : B at the Gauss points, (n_q, 8, 4, n_el)
    b_dofs : STRAIN_DOFS (8, 4); wl : Gauss weight x l_e, (n_q, n_el), m
    section : the section constants at each Gauss point p = q n_el + e, (6, n_q n_el)
    grad_s : element gradients of U at u_S, (12, n_el), N
    h_cols : the columns of H(u_S) that are non-zero in some element, per row (12, m),
        h_count (12,) of them; h_vals : their values, (12, m, n_el), N/m
    """

    g_s: np.ndarray
    b: np.ndarray
    b_dofs: np.ndarray
    wl: np.ndarray
    section: np.ndarray
    grad_s: np.ndarray
    h_cols: np.ndarray
    h_count: np.ndarray
    h_vals: np.ndarray


def remainder_data(b_dofs, b_vals, wl, section, g_s, grad_s, hess_s) -> RemainderData:
    """:class:`RemainderData` from the element arrays (n_el first) of
    :class:`~drillstring.dynamics.kernels.nonlinear.NonlinearData` and
    :class:`~drillstring.dynamics.kernels.nonlinear.Prestressed`."""
    n_el, n_q = wl.shape
    nz = np.any(hess_s != 0.0, axis=0)                   # (12, 12) union over the elements
    count = nz.sum(axis=1).astype(np.int64)
    cols = np.zeros((12, max(int(count.max()), 1)), dtype=np.int64)
    vals = np.zeros((12, cols.shape[1], n_el))
    for i in range(12):
        c = np.flatnonzero(nz[i])
        cols[i, :c.size] = c
        vals[i, :c.size] = hess_s[:, i, c].T

    def c_(a):
        return np.ascontiguousarray(a, dtype=float)
    return RemainderData(
        g_s=c_(np.moveaxis(g_s, 0, -1)), b=c_(np.moveaxis(b_vals, 0, -1)),
        b_dofs=np.ascontiguousarray(b_dofs, dtype=np.int64), wl=c_(wl.T),
        section=c_(np.repeat(section.T[:, None, :], n_q, axis=1).reshape(6, n_q * n_el)),
        grad_s=c_(grad_s.T), h_cols=cols, h_count=count, h_vals=vals)


@njit(cache=True)
def remainder_force_kernel(u, rd, out):
    """out <- f_se(u) = grad U(u_S + u) - grad U(u_S) - H(u_S) u, N (Eq. 3-46).

    ``u`` is the displacement about the prestressed state (the u of 3-46), a global vector
    of 6 n_nodes entries; u_S enters only through ``rd`` (:func:`remainder_data`):
    its strains, element gradients and the element Hessians H(u_S) = [K] + [K_g(u_S)]
    (3-24, 3-25) by their non-zero entries (the axial prestress couples 40 of the 144).
    """
    n_q, _, n_el = rd.g_s.shape
    b, b_dofs = rd.b, rd.b_dofs
    ue = np.empty((12, n_el))                 # the element DOFs, element index innermost
    fe = np.empty((12, n_el))
    for j in range(12):
        for e in range(n_el):
            ue[j, e] = u[6 * e + j]
    for i in range(12):                       # -grad U(u_S) - H(u_S) u_e
        fi = fe[i]
        for e in range(n_el):
            fi[e] = -rd.grad_s[i, e]
        for m in range(rd.h_count[i]):
            hv, uj = rd.h_vals[i, m], ue[rd.h_cols[i, m]]
            for e in range(n_el):
                fi[e] -= hv[e] * uj[e]
    g = np.empty((8, n_q * n_el))             # strains B u_e + g_s at every Gauss point
    for q in range(n_q):
        for k in range(8):
            gk = g[k, q * n_el:(q + 1) * n_el]
            gk[:] = rd.g_s[q, k]
            for m in range(STRAIN_TERMS[k]):
                bm, ud = b[q, k, m], ue[b_dofs[k, m]]
                for e in range(n_el):
                    gk[e] += bm[e] * ud[e]
    f = np.empty((8, n_q * n_el))
    gen.density_gradients(g, rd.section, f)
    fk = np.empty(n_el)
    for q in range(n_q):                      # + sum_q w_q l_e B^T de/dg
        w = rd.wl[q]
        for k in range(8):
            fq = f[k, q * n_el:(q + 1) * n_el]
            for e in range(n_el):
                fk[e] = w[e] * fq[e]
            for m in range(STRAIN_TERMS[k]):
                bm, fd = b[q, k, m], fe[b_dofs[k, m]]
                for e in range(n_el):
                    fd[e] += bm[e] * fk[e]
    out[:] = 0.0
    for e in range(n_el):
        for i in range(12):
            out[6 * e + i] += fe[i, e]
