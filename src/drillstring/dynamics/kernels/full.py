"""Compiled Newmark integration of the full 3D reduced model (3-46, 3-49, Appendix D).

Plain arrays in, plain arrays out.  In reduced coordinates q (u = Omega t r + [Phi] q about u_S)

    M q'' + C q' + K q = g + Phi^T (f_bit + f_wall - f_NL(u, u', u''))

The forces split in two by how stiff they are:

* interface forces, stiff and local: the bit-rock law (3-31) on the bit's (u, theta_x) and
  the wall contact (3-27, 3-28) on the (v, w, theta_x) of the nodes that touch the wall.
  They are solved *exactly* with the linear part: with K_eff^-1 precomputed, the step
  condenses onto the interface unknowns Y (bit speeds, lateral displacements of the touching
  nodes), Y = Y_lin + D S F(Y) with S = W^T K_eff^-1 W, and Newton solves that small system
  with the exact Jacobians of both laws (a contact stiffness of 1e8 N/m would need a step of
  ~1e-5 s with fixed-point iterations).
* the geometric and gyroscopic forces f_NL = f_se + f_ke (1e-4 of the linear ones at the
  thesis' operating point): outer fixed-point iterations around the interface solve, until
  they no longer change q beyond the tolerance.

The contact set is the nodes whose radial displacement exceeds the clearance; it is updated
within the step until no new node penetrates.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drillstring.dynamics.kernels.newmark import LIFTED_OFF, MAX_HALVINGS, NOT_CONVERGED, OK
from drillstring.dynamics.kernels.newmark import _constants as coefficients
from drillstring.dynamics.kernels.nonlinear import kinetic_force_kernel, remainder_force_kernel
from drillstring.interactions.bit.thesis import random_bit_force_torque
from drillstring.interactions.wall.contact import wall_contact

__all__ = ["LIFTED_OFF", "NOT_CONVERGED", "OK", "advance", "effective_inverse",
           "initial_state", "structural_force"]

# layout of the integrator state vector
(TIME, CONTACT, HOLE, FIRST_LIFT, N_LIFT, ITERATIONS, HALVINGS, OUTER, WALL_STEPS,
 STATE_SIZE) = range(10)
# layout of the flags vector
NEWTON, BOUNCE, BIT_ON, WALL_ON, NONLINEAR_ON = range(5)
MAX_OUTER = 20


@njit(cache=True)
def _law(u_dot, omega, p):
    """Bit force, torque and Jacobian (3-31, 4-13) with the germ (G11, G12, G22) in p[6:9]."""
    return random_bit_force_torque(u_dot, omega, p[0], p[1], p[2], p[3], p[4], p[5], p[6],
                                   p[7], p[8])


@njit(cache=True)
def effective_inverse(M, C, K, W, g, f_c, h):
    """What a step of size h needs, computed once per step size: K_eff^-1 (D-4),
    K_eff^-1 M, K_eff^-1 C, c = K_eff^-1 (g + b_u f_c), (K_eff^-1 W)^T and G = W^T K_eff^-1 W.
    With them the linear part of a step costs two n x n matrix-vector products."""
    b0, b1 = coefficients(h)[:2]
    kinv = np.linalg.inv(K + b0 * M + b1 * C)
    kw = kinv @ W
    return (kinv, kinv @ M, kinv @ C, kinv @ (g + W[:, 0] * f_c),
            np.ascontiguousarray(kw.T), W.T @ kw)


@njit(cache=True)
def structural_force(u, u_dot, u_ddot, nl_data):
    """f_NL = f_se + f_ke (3-46) over all DOFs, N: the strain-energy remainder (3-26) and the
    gyroscopic force (3-11) of :mod:`drillstring.dynamics.kernels.nonlinear`.  ``nl_data`` =
    (g_s, grad_s, hess_s, b_dofs, b_vals, wl, section, nk, wlk, rho_ip)."""
    g_s, grad_s, hess_s, b_dofs, b_vals, wl, section, nk, wlk, rho_ip = nl_data
    out = np.empty(u.size)
    kin = np.empty(u.size)
    remainder_force_kernel(u, g_s, grad_s, hess_s, b_dofs, b_vals, wl, section, out)
    kinetic_force_kernel(u, u_dot, u_ddot, nk, wlk, rho_ip, kin)
    return out + kin


@njit(cache=True)
def nonlinear_force(phi, phi_t, lift_rows, omega_top, q, v, a, nl_data):
    """Reduced -Phi^T f_NL at (q, q', q'') with u = Phi q, u' = Phi q' + Omega r (the lifting
    spins every theta_x), u'' = Phi q''.  ``phi_t`` is [Phi]^T stored contiguously."""
    X = np.empty((q.size, 3))
    X[:, 0], X[:, 1], X[:, 2] = q, v, a
    U = phi @ X                                   # one matrix product for u, u', u''
    ud = U[:, 1].copy()
    ud[lift_rows] += omega_top
    return -(phi_t @ structural_force(U[:, 0].copy(), ud, U[:, 2].copy(), nl_data))


@njit(cache=True)
def _radial(Wt, q, nc):
    """Radial displacement sqrt(v^2 + w^2) of every candidate contact node at q (one
    matrix-vector product over all interface rows)."""
    y = Wt @ q
    r = np.empty(nc)
    for k in range(nc):
        r[k] = math.sqrt(y[2 + 3 * k] ** 2 + y[3 + 3 * k] ** 2)
    return r


@njit(cache=True)
def _interface(kwt, G, Wt, q_lin, v_lin, v_est, active, bit_on, omega_top, p, clearance,
               r_out, k_ip, mu_ip, b1, tol, max_iter, newton):
    """Solve the condensed interface system Y = Y_lin + D S F(Y) for the bit (if ``bit_on``)
    and the nodes in ``active``; D = b1 on the bit speeds (velocities: v1 - v_lin =
    b1 K_eff^-1 W F), 1 on the nodes' (v, w).  Returns (converged, iterations, force columns,
    forces F, f_bit, t_bit)."""
    n_act = active.size
    nb = 2 if bit_on else 0
    ny = nb + 2 * n_act
    nf = nb + 3 * n_act
    cols_f = np.empty(nf, dtype=np.int64)
    cols_y = np.empty(ny, dtype=np.int64)
    if bit_on:
        cols_f[0], cols_f[1] = 0, 1
        cols_y[0], cols_y[1] = 0, 1
    for j in range(n_act):
        c = 2 + 3 * active[j]
        cols_f[nb + 3 * j], cols_f[nb + 3 * j + 1], cols_f[nb + 3 * j + 2] = c, c + 1, c + 2
        cols_y[nb + 2 * j], cols_y[nb + 2 * j + 1] = c, c + 1
    S = np.empty((ny, nf))
    for i in range(ny):
        d = b1 if i < nb else 1.0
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
    F = np.zeros(nf)
    J = np.zeros((nf, ny))
    jac = np.empty((ny, ny))
    r = np.empty(ny)
    f = t = 0.0
    for it in range(1, max_iter + 1):
        if bit_on:
            f, t, dfu, dfw, dtu, dtw = _law(y[0], y[1], p)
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
                f, t, _, _, _, _ = _law(y[0], y[1], p)
                F[0], F[1] = f, t
            for j in range(n_act):
                k = active[j]
                c0 = nb + 2 * j
                res = wall_contact(y[c0], y[c0 + 1], clearance[k], k_ip, mu_ip, r_out[k],
                                   spin[j])
                F[nb + 3 * j], F[nb + 3 * j + 1], F[nb + 3 * j + 2] = res[0], res[1], res[2]
            return True, it, cols_f, F, f, t
    return False, max_iter, cols_f, F, f, t


@njit(cache=True)
def _step(kinv, km, kc, c0, kwt, G, Wt, phi, phi_t, lift_rows, omega_top, p, clearance,
          r_out, k_ip, mu_ip, q, v, a, fnl, fnl_rate, h, tol, max_iter, flags, bit_contact,
          nl_data):
    """One Newmark step of size h from (q, v, a).  ``fnl`` (reduced -Phi^T f_NL) is the value
    at the start of the step and ``fnl_rate`` its rate over the last step: the outer
    iterations start from the extrapolation fnl + h fnl_rate, which usually converges at
    once (one evaluation of f_NL per step).  The step returns f_NL at its end.
    Returns (converged, q1, v1, a1, fnl1, f_bit, t_bit, iterations, outer iterations, nodes on
    the wall, largest normal wall force)."""
    b0, b1, b2, b3, b4, b5, b6, b7 = coefficients(h)
    newton = flags[NEWTON] > 0
    bit_on = flags[BIT_ON] > 0 and bit_contact
    wall_on = flags[WALL_ON] > 0
    nonlinear_on = flags[NONLINEAR_ON] > 0
    nc = clearance.size
    q_base = km @ (b0 * q + b2 * v + b3 * a) + kc @ (b1 * q + b4 * v + b5 * a) + c0
    if wall_on:   # contact set: the nodes beyond the clearance at the predicted end of step
        r = _radial(Wt, q + h * v + 0.5 * h * h * a, nc)
        active = np.flatnonzero(r > clearance)
    else:
        r = np.zeros(nc)
        active = np.zeros(0, dtype=np.int64)
    v_est = v + h * a
    iters = 0
    f_now = fnl + h * fnl_rate       # f_NL extrapolated to the end of the step
    q_nl = kinv @ f_now if nonlinear_on else np.zeros(q.size)
    q1 = q.copy()
    v1 = v.copy()
    a1 = a.copy()
    f = t = 0.0
    for outer in range(1, MAX_OUTER + 1):
        q_lin = q_base + q_nl
        v_lin = v + b6 * a + b7 * (b0 * (q_lin - q) - b2 * v - b3 * a)
        while True:
            ok, it, cols, F, f, t = _interface(kwt, G, Wt, q_lin, v_lin, v_est, active, bit_on,
                                               omega_top, p, clearance, r_out, k_ip, mu_ip,
                                               b1, tol, max_iter, newton)
            iters += it
            if not ok:
                return (False, q, v, a, fnl, 0.0, 0.0, iters, outer, 0, 0.0)
            q1[:] = q_lin
            for j in range(cols.size):
                q1 += kwt[cols[j]] * F[j]
            if not wall_on:
                break
            r = _radial(Wt, q1, nc)
            beyond = np.flatnonzero(r > clearance)
            grown = False
            for k in beyond:
                if not np.any(active == k):
                    grown = True
            if not grown:
                break
            active = np.union1d(active, beyond)
        a1[:] = b0 * (q1 - q) - b2 * v - b3 * a
        v1[:] = v + b6 * a + b7 * a1
        v_est = v1
        if not nonlinear_on:
            break
        f_new = nonlinear_force(phi, phi_t, lift_rows, omega_top, q1, v1, a1, nl_data)
        q_new = kinv @ f_new
        change = np.abs(q_new - q_nl).max()
        f_now, q_nl = f_new, q_new
        # converged when the update would move q1 by less than tol of the step's increment
        if change <= tol * np.abs(q1 - q).max() + 1e-300:
            break
        if outer == MAX_OUTER:
            return (False, q, v, a, fnl, 0.0, 0.0, iters, outer, 0, 0.0)
    n_wall = 0
    f_max = 0.0
    if wall_on:       # r: the radial displacements at the final q1 (last pass above)
        for k in active:
            if r[k] > clearance[k]:
                n_wall += 1
                f_max = max(f_max, k_ip * (r[k] - clearance[k]))
    return (True, q1, v1, a1, f_now, f, t, iters, outer, n_wall, f_max)


@njit(cache=True)
def initial_state(M, C, K, Wt, phi, phi_t, lift_rows, g, omega_top, f_c, p, clearance, r_out,
                  k_ip, mu_ip, q, v, flags, nl_data):
    """Acceleration at t = 0 from the equation of motion (f_ke's dependence on q'' resolved
    by a few fixed-point passes), the reduced f_NL and the state vector (bit on the rock,
    hole bottom at the bit)."""
    rhs = g - C @ v - K @ q
    if flags[BIT_ON] > 0:
        f, t, _, _, _, _ = _law(Wt[0] @ v, omega_top + Wt[1] @ v, p)
        rhs += Wt[0] * (f + f_c) + Wt[1] * t
    if flags[WALL_ON] > 0:
        for k in range(clearance.size):
            c = 2 + 3 * k
            spin = 1.0 if omega_top + Wt[c + 2] @ v >= 0.0 else -1.0
            res = wall_contact(Wt[c] @ q, Wt[c + 1] @ q, clearance[k], k_ip, mu_ip, r_out[k],
                               spin)
            rhs += Wt[c] * res[0] + Wt[c + 1] * res[1] + Wt[c + 2] * res[2]
    a = np.linalg.solve(M, rhs)
    fnl = np.zeros(q.size)
    if flags[NONLINEAR_ON] > 0:
        for _ in range(5):
            fnl = nonlinear_force(phi, phi_t, lift_rows, omega_top, q, v, a, nl_data)
            a = np.linalg.solve(M, rhs + fnl)
    st = np.zeros(STATE_SIZE)
    st[CONTACT], st[HOLE], st[FIRST_LIFT] = 1.0, Wt[0] @ q, -1.0
    return a, fnl, st


@njit(cache=True)
def advance(M, C, K, Wt, phi, phi_t, lift_rows, g, omega_top, f_c, p, clearance, r_out, k_ip,
            mu_ip, q, v, a, fnl, fnl_rate, st, dt, n_steps, out_every, tol, max_iter, flags,
            nl_data, qs, vs, fs, ts, cs, ws, fw, stored):
    """Advance (q, v, a, fnl, fnl_rate, st updated in place) by n_steps steps of dt, storing
    every out_every steps from row ``stored`` on: q, q', f_bit, t_bit, bit contact (qs, vs, fs, ts,
    cs) and, over the output interval, the largest number of nodes touching the wall (ws) and
    the largest normal wall force, N (fw).

    Parameters
    ----------
    M, C, K : reduced matrices (n, n); g : reduced source of the imposed top speed (n,)
    Wt : interface rows (2 + 3 n_c, n): the rows of [Phi] at the bit's u and theta_x, then at
        (v, w, theta_x) of each candidate contact node
    phi : the basis over all DOFs (n_dof, n); lift_rows : theta_x DOFs (the lifting r)
    omega_top : Omega, rad/s; f_c : static bit reaction, N
    p : bit-rock constants (a1..a5, e) and germ (G11, G12, G22) of (4-15)
    clearance, r_out : R_ch - R_o and R_o of each candidate node, m; k_ip (N/m), mu_ip (-)
    flags : (newton, bounce, bit-rock on, wall contact on, nonlinear structure on) as 0/1
    nl_data : the arrays of :func:`structural_force`

    Returns
    -------
    status (OK, LIFTED_OFF, NOT_CONVERGED), rows stored so far, time of the event (-1: none)
    """
    W = np.ascontiguousarray(Wt.T)
    f_c_on = f_c if flags[BIT_ON] > 0 else 0.0   # f_c acts whether or not the bit touches
    mats_dt = effective_inverse(M, C, K, W, g, f_c_on, dt)
    contact = st[CONTACT] > 0.5
    bounce = flags[BOUNCE] > 0
    f = t = 0.0
    n_wall_max = 0
    f_wall_max = 0.0
    full = 1 << MAX_HALVINGS
    for _ in range(n_steps):
        remaining, units, depth = full, full, 0
        while remaining > 0:
            units = min(units, remaining)
            h = dt * units / full
            mats = mats_dt if units == full else effective_inverse(M, C, K, W, g, f_c_on, h)
            kinv, km, kc, c0, kwt, G = mats
            res = _step(kinv, km, kc, c0, kwt, G, Wt, phi, phi_t, lift_rows, omega_top, p,
                        clearance, r_out, k_ip, mu_ip, q, v, a, fnl, fnl_rate, h, tol,
                        max_iter, flags, contact, nl_data)
            ok = res[0]
            st[ITERATIONS] += res[7]
            st[OUTER] += res[8]
            if ok and flags[BIT_ON] > 0:
                switch = False
                now = st[TIME] + dt * (full - remaining + units) / full
                if contact and res[5] > 0.0:     # the law would pull: the bit lifts off
                    if st[FIRST_LIFT] < 0.0:
                        st[FIRST_LIFT] = now
                    st[N_LIFT] += 1
                    if not bounce:
                        q[:], v[:], a[:], fnl[:] = res[1], res[2], res[3], res[4]
                        qs[stored], vs[stored], fs[stored], ts[stored] = q, v, 0.0, 0.0
                        cs[stored], ws[stored], fw[stored] = 1, res[9], res[10]
                        st[TIME] = now
                        return LIFTED_OFF, stored + 1, now
                    contact, switch = False, True
                    st[HOLE] = Wt[0] @ res[1]
                elif not contact and Wt[0] @ res[1] >= st[HOLE]:    # back on the rock
                    contact, switch = True, True
                if switch:
                    res = _step(kinv, km, kc, c0, kwt, G, Wt, phi, phi_t, lift_rows, omega_top, p,
                                clearance, r_out, k_ip, mu_ip, q, v, a, fnl, fnl_rate, h, tol,
                                max_iter, flags, contact, nl_data)
                    ok = res[0]
                    st[ITERATIONS] += res[7]
                    st[OUTER] += res[8]
                    if not ok:
                        contact = not contact
            if ok:
                fnl_rate[:] = (res[4] - fnl) / h
                q[:], v[:], a[:], fnl[:] = res[1], res[2], res[3], res[4]
                f, t = res[5], res[6]
                if res[9] > 0:
                    st[WALL_STEPS] += 1
                n_wall_max = max(n_wall_max, res[9])
                f_wall_max = max(f_wall_max, res[10])
                if contact:
                    st[HOLE] = max(st[HOLE], Wt[0] @ q)
                remaining -= units
            else:
                depth += 1
                st[HALVINGS] += 1
                units //= 2
                if depth > MAX_HALVINGS:
                    st[CONTACT] = 1.0 if contact else 0.0
                    return NOT_CONVERGED, stored, st[TIME] + dt * (full - remaining) / full
        st[TIME] += dt
        st[CONTACT] = 1.0 if contact else 0.0
        k = round(st[TIME] / dt)
        if k % out_every == 0 and stored < qs.shape[0]:
            qs[stored], vs[stored] = q, v
            fs[stored], ts[stored] = (f, t) if contact else (0.0, 0.0)
            cs[stored] = 1 if contact else 0
            ws[stored], fw[stored] = n_wall_max, f_wall_max
            n_wall_max, f_wall_max = 0, 0.0
            stored += 1
    return OK, stored, -1.0
