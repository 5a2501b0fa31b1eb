"""The condensed interface solve of the full model's step (3-27, 3-28, 3-31; Appendix D).

The interface forces -- the bit-rock law on the bit's (u, theta_x) and the wall contact on the
(v, w, theta_x) of the nodes that touch the wall -- are solved exactly with the linear part of
the Newmark step: with K_eff^-1 precomputed, the step condenses onto the interface unknowns Y
(bit speeds, lateral displacements of the touching nodes), Y = Y_lin + D S F(Y) with
S = W^T K_eff^-1 W, and Newton solves that small system with the exact Jacobians of both laws.
Used by :mod:`drillstring.dynamics.kernels.full`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drillstring.dynamics.kernels import blocks
from drillstring.interactions.bit.laws import bit_law
from drillstring.interactions.bit.thesis import random_bit_force_torque
from drillstring.interactions.wall.contact import wall_contact

__all__ = ["MOTOR", "law", "motor_row", "motor_torque", "radial", "solve"]


@njit(cache=True)
def law(u_dot, omega, p):
    """Bit force, torque and Jacobian of the law in p (:func:`.laws.bit_law`; by default
    3-31, 4-13 with the germ (G11, G12, G22) in p[6:9])."""
    if p[9] == 0.0:     # the thesis' law, called directly: the hot path as compiled before
        return random_bit_force_torque(u_dot, omega, p[0], p[1], p[2], p[3], p[4], p[5], p[6],
                                       p[7], p[8])
    return bit_law(u_dot, omega, p)


@njit(cache=True)
def radial(lateral, q, nc):
    """Radial displacement sqrt(v^2 + w^2) of every candidate contact node at q; ``lateral``
    holds the rows of [Phi] at (v, w) of each node, interleaved, as a
    :class:`~drillstring.dynamics.kernels.blocks.BlockOperator` (each bending plane moves
    its own modes: half of the entries, one product)."""
    y = np.empty(2 * nc)
    blocks.apply(lateral, q, y)
    r = np.empty(nc)
    for k in range(nc):
        r[k] = math.sqrt(y[2 * k] ** 2 + y[2 * k + 1] ** 2)
    return r


#: layout of the ``motor`` array of :func:`solve` (:func:`motor_row`): on (1/0), the row of
#: e_r in Wt (tau_top's is the next), pc, g_, w_ of
#: :func:`drillstring.interactions.top.controller.motor_affine`, tau_min, tau_max, N m, and
#: the scale of tau_top's convergence test, N m
M_ON, M_ROW, M_PC, M_G, M_W, M_MIN, M_MAX, M_SCALE, MOTOR = range(9)


@njit(cache=True)
def motor_row(row, pc, g_, w_, tau_min, tau_max):
    """The ``motor`` array of :func:`solve` for a top drive whose speed q_r' is row ``row``
    of Wt (e_r) and the torque at the top tau_top row ``row + 1``."""
    m = np.empty(MOTOR)
    m[M_ON], m[M_ROW], m[M_PC], m[M_G], m[M_W] = 1.0, row, pc, g_, w_
    m[M_MIN], m[M_MAX], m[M_SCALE] = tau_min, tau_max, max(abs(tau_min), abs(tau_max))
    return m


@njit(cache=True)
def motor_torque(speed, tau_top, motor):
    """The motor torque tau_m1 = sat(pc - g_ q_r'1 - w_ tau_top1) of the step
    (:mod:`drillstring.dynamics.kernels.topdrive`) and its derivatives by q_r'1 and
    tau_top1 (zero where it is clamped to [tau_min, tau_max])."""
    tau = motor[M_PC] - motor[M_G] * speed - motor[M_W] * tau_top
    if tau > motor[M_MAX]:
        return motor[M_MAX], 0.0, 0.0
    if tau < motor[M_MIN]:
        return motor[M_MIN], 0.0, 0.0
    return tau, -motor[M_G], -motor[M_W]


@njit(cache=True)
def solve(kwt, G, Wt, q_lin, v_lin, v_est, active, bit_on, omega_top, p, clearance,
          r_out, k_ip, mu_ip, b1, tol, max_iter, newton, motor):
    """Solve the condensed interface system Y = Y_lin + D S F(Y) for the bit (if ``bit_on``)
    and the nodes in ``active``; D = b1 on the bit speeds (velocities: v1 - v_lin =
    b1 K_eff^-1 W F), 1 on the nodes' (v, w).  With a top drive (``motor``: :func:`motor_row`;
    without, MOTOR zeros) Y also holds the top drive's speed q_r' (D = b1) and the
    torque at the top tau_top (D = 1), F the motor torque.  Returns (converged, iterations,
    force columns, forces F, f_bit, t_bit); the motor torque is the last force."""
    n_act = active.size
    nb = 2 if bit_on else 0
    on = motor[M_ON] > 0.0
    ny = nb + 2 * n_act + (2 if on else 0)
    nf = nb + 3 * n_act + (1 if on else 0)
    iw = nb + 2 * n_act if on else -1          # Y index of q_r' (then tau_top)
    cols_f = np.empty(nf, dtype=np.int64)
    cols_y = np.empty(ny, dtype=np.int64)
    if bit_on:
        cols_f[0], cols_f[1] = 0, 1
        cols_y[0], cols_y[1] = 0, 1
    for j in range(n_act):
        c = 2 + 3 * active[j]
        cols_f[nb + 3 * j], cols_f[nb + 3 * j + 1], cols_f[nb + 3 * j + 2] = c, c + 1, c + 2
        cols_y[nb + 2 * j], cols_y[nb + 2 * j + 1] = c, c + 1
    if on:
        row = int(motor[M_ROW])      # e_r, then the row of tau_top
        cols_f[nf - 1], cols_y[iw], cols_y[iw + 1] = row, row, row + 1
    S = np.empty((ny, nf))
    for i in range(ny):
        d = b1 if i < nb or i == iw else 1.0
        for j in range(nf):
            S[i, j] = d * G[cols_y[i], cols_f[j]]
    y_lin = np.empty(ny)
    y = np.empty(ny)
    scale = np.empty(ny)
    spin = np.empty(n_act)
    if bit_on:
        y_lin[0] = Wt[0] @ v_lin
        y_lin[1] = omega_top + Wt[1] @ v_lin
        y[0] = Wt[0] @ v_est           # start from the bit speeds extrapolated over the step
        y[1] = omega_top + Wt[1] @ v_est
        scale[0], scale[1] = p[0], p[5]
    for j in range(n_act):
        c = 2 + 3 * active[j]
        i = nb + 2 * j
        y_lin[i] = Wt[c] @ q_lin
        y_lin[i + 1] = Wt[c + 1] @ q_lin
        y[i], y[i + 1] = y_lin[i], y_lin[i + 1]
        scale[i] = scale[i + 1] = clearance[active[j]]
        spin[j] = 1.0 if omega_top + Wt[c + 2] @ v_est >= 0.0 else -1.0
    if on:
        row = int(motor[M_ROW])
        y_lin[iw], y[iw] = Wt[row] @ v_lin, Wt[row] @ v_est
        y_lin[iw + 1] = y[iw + 1] = Wt[row + 1] @ q_lin
        scale[iw], scale[iw + 1] = abs(omega_top) + p[5], motor[M_SCALE]
    F = np.zeros(nf)
    J = np.zeros((nf, ny))
    jac = np.empty((ny, ny))
    r = np.empty(ny)
    f = t = 0.0
    for it in range(1, max_iter + 1):
        if bit_on:
            f, t, dfu, dfw, dtu, dtw = law(y[0], y[1], p)
            F[0], F[1] = f, t
            J[0, 0], J[0, 1], J[1, 0], J[1, 1] = dfu, dfw, dtu, dtw
        for j in range(n_act):
            k = active[j]
            i0, c0 = nb + 3 * j, nb + 2 * j
            fy, fz, tx, dyv, dyw, dzv, dzw, dtv, dtw2 = wall_contact(
                y[c0], y[c0 + 1], clearance[k], k_ip, mu_ip, r_out[k], spin[j])
            F[i0], F[i0 + 1], F[i0 + 2] = fy, fz, tx
            J[i0, c0], J[i0, c0 + 1] = dyv, dyw
            J[i0 + 1, c0], J[i0 + 1, c0 + 1] = dzv, dzw
            J[i0 + 2, c0], J[i0 + 2, c0 + 1] = dtv, dtw2
        if on:
            F[nf - 1], J[nf - 1, iw], J[nf - 1, iw + 1] = motor_torque(y[iw], y[iw + 1], motor)
        for i in range(ny):
            acc = y[i] - y_lin[i]
            for j in range(nf):
                acc -= S[i, j] * F[j]
            r[i] = acc
        if newton:
            for i in range(ny):
                for j in range(ny):
                    acc = 1.0 if i == j else 0.0
                    for k2 in range(nf):
                        acc -= S[i, k2] * J[k2, j]
                    jac[i, j] = acc
            if ny == 2:
                det = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
                dy = np.empty(2)
                dy[0] = -(jac[1, 1] * r[0] - jac[0, 1] * r[1]) / det
                dy[1] = -(-jac[1, 0] * r[0] + jac[0, 0] * r[1]) / det
            else:
                dy = -np.linalg.solve(jac, r)
        else:
            dy = -r
        done = True
        for i in range(ny):
            y[i] += dy[i]
            if not math.isfinite(y[i]):
                return False, it, cols_f, F, f, t
            if abs(dy[i]) > tol * (abs(y[i]) + scale[i]):
                done = False
        if done:
            if bit_on:
                f, t, _, _, _, _ = law(y[0], y[1], p)
                F[0], F[1] = f, t
            for j in range(n_act):
                k = active[j]
                c0 = nb + 2 * j
                res = wall_contact(y[c0], y[c0 + 1], clearance[k], k_ip, mu_ip, r_out[k],
                                   spin[j])
                F[nb + 3 * j], F[nb + 3 * j + 1], F[nb + 3 * j + 2] = res[0], res[1], res[2]
            if on:
                F[nf - 1] = motor_torque(y[iw], y[iw + 1], motor)[0]
            return True, it, cols_f, F, f, t
    return False, max_iter, cols_f, F, f, t
