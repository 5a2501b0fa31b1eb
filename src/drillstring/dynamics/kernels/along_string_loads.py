"""The loads of the along-string step and their Jacobian on the reduced coordinates.

The step of :mod:`drillstring.dynamics.kernels.along_string` loads every node i lying on the
wall by the friction of :func:`drillstring.interactions.wall.along_string.wall_friction`
against the node's sliding velocity (u'_i, r_i omega_i), u'_i = P_u,i . q',
omega_i = Omega + P_t,i . q' (P_u, P_t: the rows of the basis at the node's DOFs), and the
bit by the bit-rock law at the bit's speeds (U = [b_u b_t]):

    G(q') = sum_i (P_u,i F_u,i + r_i P_t,i F_w,i) + b_u f_bit + b_t t_bit,

    dG/dq' = sum_i P_i^T D_i P_i + U^T D_bit U,

D_i the 2x2 Jacobian of the wall friction (scaled by r_i in its circumferential row and
column), D_bit that of the bit-rock law (on bottom only).  The functions here add G to the
step's residual and subtract b1 dG/dq' from its Jacobian (b1 = delta_NM / (alpha_NM h)).

Cost.  An evaluation costs the m laws and the friction's Jacobian, O(m n^2).  D_i is
symmetric (d F_u / d w = d F_w / d u), so the Jacobian is the symmetric Gram product
P^T (D P), P = [P_u; P_t] (2 m, n): Y = D P node by node, then the upper triangle of
P_u^T Y_u + P_t^T Y_t, each entry a sum over the nodes of rows stored contiguously
(vectorised: :func:`project`, fastmath reassociation).  Also: the nodes' speeds read column
by column (the transposed rows, vectorised over the nodes) and the laws inlined.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from drillstring.dynamics.kernels.topdrive import _law
from drillstring.interactions.wall.along_string import wall_friction

__all__ = [
    "CTT",
    "CUT",
    "CUU",
    "FU",
    "TW",
    "WORK_SIZE",
    "U",
    "W",
    "bit_loads",
    "loads",
    "node_speeds",
    "project",
    "unpack",
    "wall_laws",
]

# the laws inlined into the step: the bit-rock law of kernels/topdrive.py (inlined down to the
# thesis' law) and the wall friction; called, each evaluation stores and reloads the step's
# live scalars around the call
_wall_friction = njit(inline="always")(wall_friction.py_func)


# rows of the step's work buffer: the wall nodes' u', omega, F_u, r F_w and b1 times the
# Jacobian of (F_u, r F_w) by (u', omega): d/du', d/domega of F_u, d/domega of r F_w
U, W, FU, TW, CUU, CUT, CTT, WORK_SIZE = range(8)


@njit(cache=True, inline="always")
def node_speeds(model, v1, ud, wd):
    """The wall nodes' axial speeds ud = P_u q' and rotation speeds wd = Omega + P_t q',
    column by column (the loop over the nodes vectorises; each sum in the order of j)."""
    PuT, PtT = model.PuT, model.PtT
    m = ud.size
    for i in range(m):
        ud[i] = 0.0
        wd[i] = model.omega_top
    for j in range(v1.size):
        vj = v1[j]
        for i in range(m):
            ud[i] += PuT[j, i] * vj
            wd[i] += PtT[j, i] * vj


@njit(cache=True, inline="always")
def wall_laws(model, work, b1):
    """The wall friction at the nodes' speeds work[U], work[W]: the axial force work[FU],
    the torque work[TW] and b1 times the Jacobian of (F_u, r F_w) by (u', omega), symmetric
    (d F_u / d w = d F_w / d u): work[CUU], work[CUT], work[CTT]."""
    for i in range(model.normal.size):
        r = model.radius[i]
        fu, fw, duu, duw, _, dww = _wall_friction(work[U, i], r * work[W, i], model.normal[i],
                                                  model.mu_k[i], model.mu_s[i], model.eps,
                                                  model.v_s)
        work[FU, i] = fu
        work[TW, i] = r * fw
        work[CUU, i] = b1 * duu
        work[CUT, i] = b1 * duw * r
        work[CTT, i] = b1 * dww * r * r


@njit(cache=True, fastmath={"reassoc", "contract"})
def project(PuT, PtT, work, Y, rhs, jp):
    """rhs += P_u^T F_u + P_t^T (r F_w) and jp -= the packed upper triangle of
    P^T D P = P_u^T Y_u + P_t^T Y_t with Y = D P (module docstring), every row of P^T and Y
    contiguous over the nodes: sums over the nodes, vectorised (fastmath reassoc: the order
    of the sums is the compiler's, a round-off change)."""
    n, m = PuT.shape
    cuu, cut, ctt = work[CUU], work[CUT], work[CTT]
    for k in range(n):
        for i in range(m):
            Y[0, k, i] = cuu[i] * PuT[k, i] + cut[i] * PtT[k, i]
            Y[1, k, i] = cut[i] * PuT[k, i] + ctt[i] * PtT[k, i]
    fu, tw = work[FU], work[TW]
    e = 0
    for j in range(n):
        s = 0.0
        for i in range(m):
            s += PuT[j, i] * fu[i] + PtT[j, i] * tw[i]
        rhs[j] += s
        # the row's entries four at a time: four independent sums, so that the vectorised
        # sums over the nodes overlap instead of waiting on one another
        k = j
        while k < n:
            s0 = s1 = s2 = s3 = 0.0
            if k + 3 < n:
                for i in range(m):
                    pu, pt = PuT[j, i], PtT[j, i]
                    s0 += pu * Y[0, k, i] + pt * Y[1, k, i]
                    s1 += pu * Y[0, k + 1, i] + pt * Y[1, k + 1, i]
                    s2 += pu * Y[0, k + 2, i] + pt * Y[1, k + 2, i]
                    s3 += pu * Y[0, k + 3, i] + pt * Y[1, k + 3, i]
                jp[e] -= s0
                jp[e + 1] -= s1
                jp[e + 2] -= s2
                jp[e + 3] -= s3
                e += 4
                k += 4
            elif k + 1 < n:
                for i in range(m):
                    pu, pt = PuT[j, i], PtT[j, i]
                    s0 += pu * Y[0, k, i] + pt * Y[1, k, i]
                    s1 += pu * Y[0, k + 1, i] + pt * Y[1, k + 1, i]
                jp[e] -= s0
                jp[e + 1] -= s1
                e += 2
                k += 2
            else:
                for i in range(m):
                    s0 += PuT[j, i] * Y[0, k, i] + PtT[j, i] * Y[1, k, i]
                jp[e] -= s0
                e += 1
                k += 1


@njit(cache=True, inline="always")
def unpack(jp, jac):
    """jac <- the symmetric matrix of the packed upper triangle jp."""
    n = jac.shape[0]
    e = 0
    for j in range(n):
        for k in range(j, n):
            jac[j, k] = jp[e]
            jac[k, j] = jp[e]
            e += 1


@njit(cache=True, inline="always")
def bit_loads(model, v1, contact, rhs, jac, b1):
    """Add the bit load at the speeds v1 to ``rhs`` and subtract b1 times its projected
    Jacobian from ``jac`` (on bottom).  Returns (f_bit, t_bit)."""
    bu, bt = model.bu, model.bt
    n = v1.size
    x0 = 0.0
    x1 = model.omega_top
    for j in range(n):
        x0 += bu[j] * v1[j]
        x1 += bt[j] * v1[j]
    f, t, dfu, dfw, dtu, dtw = _law(x0, x1, contact, model.p)
    if contact:
        for j in range(n):
            rhs[j] += bu[j] * f + bt[j] * t
            au = b1 * (dfu * bu[j] + dtu * bt[j])
            at = b1 * (dfw * bu[j] + dtw * bt[j])
            for k in range(n):
                jac[j, k] -= au * bu[k] + at * bt[k]
    return f, t


@njit(cache=True)
def loads(model, v1, contact, rhs, jac, b1):
    """Add the friction and bit loads at the speeds v1 to ``rhs`` and b1 times their
    projected Jacobian to ``jac`` (subtracted: J = K_eff - b1 dG/dq'), with buffers of its
    own (off the stepping: the initial state).  Returns (f_bit, t_bit)."""
    n, m = v1.size, model.normal.size
    work, Y = np.empty((WORK_SIZE, m)), np.empty((2, n, m))
    jp = np.zeros(n * (n + 1) // 2)
    node_speeds(model, v1, work[U], work[W])
    wall_laws(model, work, b1)
    project(model.PuT, model.PtT, work, Y, rhs, jp)
    full = np.empty((n, n))
    unpack(jp, full)
    for j in range(n):
        for k in range(n):
            jac[j, k] += full[j, k]
    return bit_loads(model, v1, contact, rhs, jac, b1)
