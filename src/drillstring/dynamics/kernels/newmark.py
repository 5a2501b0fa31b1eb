"""Compiled Newmark integration of a reduced model driven by the bit-rock law (Appendix D).

Plain arrays in, plain arrays out.  The equation in reduced coordinates q is

    M q'' + C q' + K q = g + b_u (f_bit + f_c) + b_t t_bit                 (3-49, 4-46)

with u_dot_bit = b_u . q', omega_bit = Omega + b_t . q' (the lifting of the imposed top rotation
turns the whole string at Omega) and the law (3-31) evaluated by
:func:`drillstring.interactions.bit.thesis.bit_force_torque`.  f_bit replaces the static reaction
-f_c
balanced by the prestress, so the load about u_S is f_bit + f_c (NOTES.md on 4-45).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drillstring.interactions.bit.thesis import random_bit_force_torque

# status codes returned by integrate_bit
OK, LIFTED_OFF, NOT_CONVERGED = 0, 1, 2
MAX_HALVINGS = 12


@njit(cache=True)
def _law(u_dot, omega, contact, p):
    """Bit force and torque at bit speeds (u_dot_bit, omega_bit), zero off-bottom, and
    their Jacobian d(f, t)/d(u_dot, omega).  p = (a1, a2, a3, a4, a5, e, G11, G12, G22): the
    law (3-31) with the germ [G_b] of the random law (4-15); G = I is the deterministic law."""
    if not contact:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    return random_bit_force_torque(u_dot, omega, p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7],
                                   p[8])


@njit(cache=True)
def _constants(h):
    """Newmark constants b0..b7 of Appendix D, average acceleration (alpha = 1/4, delta = 1/2)."""
    alpha_nm, delta_nm = 0.25, 0.5
    return (1.0 / (alpha_nm * h * h), delta_nm / (alpha_nm * h), 1.0 / (alpha_nm * h),
            1.0 / (2.0 * alpha_nm) - 1.0,          # Appendix D prints 1/(2 + alpha) - 1: typo
            delta_nm / alpha_nm - 1.0, h / 2.0 * (delta_nm / alpha_nm - 2.0),
            h * (1.0 - delta_nm), delta_nm * h)


@njit(cache=True)
def _step_matrices(M, C, K, g, U, f_c, h):
    """What a step of size h needs, computed once per step size: K_eff^-1 M and K_eff^-1 C
    (D-4), c = K_eff^-1 (g + b_u f_c), K_eff^-1 U and S = b1 U^T K_eff^-1 U.

    With them the linear part of a step costs two n x n matrix-vector products."""
    b0, b1 = _constants(h)[:2]
    kinv = np.linalg.inv(K + b0 * M + b1 * C)
    ku = kinv @ U
    return kinv @ M, kinv @ C, kinv @ (g + U[:, 0] * f_c), ku, b1 * (U.T @ ku)


@njit(cache=True, inline="always")
def _step(km, kc, c0, ku, S, U, omega_top, p, q, v, a, h, tol, max_iter, newton, contact,
          q1, v1, a1):
    """One implicit average-acceleration Newmark step of size h (Appendix D), from (q, v, a)
    into the buffers (q1, v1, a1).

    The only nonlinearity is the bit load U (f_bit + f_c, t_bit), U = [b_u b_t], so the step is
    condensed exactly onto the two bit speeds x = U^T v1:  q1 = K_eff^-1 (f_eff + U F(x)) and
    v1 = v1_lin + b1 K_eff^-1 U F(x)  give  x = x_lin + b1 S F(x),  S = U^T K_eff^-1 U.
    Newton solves this 2x2 system with the exact Jacobian of the law; the fixed-point scheme of
    Appendix D iterates it (the same iterates as re-solving the full system with the previous
    load).  Convergence: |dx_k| <= tol (|x_k| + s_k) with the law's scales s = (a1, e).
    Written as explicit loops: no temporary arrays in the hot path.
    Returns (converged, f_bit, t_bit, iterations).
    """
    b0, b1, b2, b3, b4, b5, b6, b7 = _constants(h)
    n = q.size
    # q_lin = K_eff^-1 (g + b_u f_c + M (b0 q + b2 v + b3 a) + C (b1 q + b4 v + b5 a)), into q1
    for i in range(n):
        q1[i] = b0 * q[i] + b2 * v[i] + b3 * a[i]      # M-part of f_eff, then C-part
        a1[i] = b1 * q[i] + b4 * v[i] + b5 * a[i]
    xl0 = xl1 = x0 = x1 = 0.0
    for i in range(n):
        s = c0[i]
        for j in range(n):
            s += km[i, j] * q1[j] + kc[i, j] * a1[j]
        v1[i] = s
    for i in range(n):
        q1[i] = v1[i]
        # v1_lin = v + b6 a + b7 (b0 (q_lin - q) - b2 v - b3 a); x_lin = U^T v1_lin
        vl = v[i] + b6 * a[i] + b7 * (b0 * (q1[i] - q[i]) - b2 * v[i] - b3 * a[i])
        xl0 += U[i, 0] * vl
        xl1 += U[i, 1] * vl
        ve = v[i] + h * a[i]    # start from the bit speeds extrapolated over the step
        x0 += U[i, 0] * ve
        x1 += U[i, 1] * ve
    xl1 += omega_top
    x1 += omega_top
    s00, s01, s10, s11 = S[0, 0], S[0, 1], S[1, 0], S[1, 1]
    for it in range(1, max_iter + 1):
        f, t, dfu, dfw, dtu, dtw = _law(x0, x1, contact, p)
        r0 = x0 - xl0 - (s00 * f + s01 * t)
        r1 = x1 - xl1 - (s10 * f + s11 * t)
        if newton:
            j00 = 1.0 - (s00 * dfu + s01 * dtu)
            j01 = -(s00 * dfw + s01 * dtw)
            j10 = -(s10 * dfu + s11 * dtu)
            j11 = 1.0 - (s10 * dfw + s11 * dtw)
            det = j00 * j11 - j01 * j10
            d0 = -(j11 * r0 - j01 * r1) / det
            d1 = -(-j10 * r0 + j00 * r1) / det
        else:
            d0, d1 = -r0, -r1
        x0 += d0
        x1 += d1
        if not (math.isfinite(x0) and math.isfinite(x1)):
            break
        if abs(d0) <= tol * (abs(x0) + p[0]) and abs(d1) <= tol * (abs(x1) + p[5]):
            f, t, _, _, _, _ = _law(x0, x1, contact, p)
            for i in range(n):
                q1[i] += ku[i, 0] * f + ku[i, 1] * t
                a1[i] = b0 * (q1[i] - q[i]) - b2 * v[i] - b3 * a[i]
                v1[i] = v[i] + b6 * a[i] + b7 * a1[i]
            return True, f, t, it
    return False, 0.0, 0.0, max_iter


@njit(cache=True, inline="always")
def _dot(x, y):
    """x . y without the call overhead of a BLAS dot on short vectors."""
    s = 0.0
    for i in range(x.size):
        s += x[i] * y[i]
    return s


# layout of the integrator state vector
TIME, CONTACT, HOLE, FIRST_LIFT, N_LIFT, ITERATIONS, HALVINGS, STATE_SIZE = range(8)


@njit(cache=True)
def initial_state(M, C, K, g, bu, bt, omega_top, f_c, p, q, v):
    """Acceleration at t = 0 from the equation of motion, and the state vector (bit on the
    rock, hole bottom at the bit)."""
    f, t, _, _, _, _ = _law(bu @ v, omega_top + bt @ v, True, p)
    a = np.linalg.solve(M, g + bu * (f + f_c) + bt * t - C @ v - K @ q)
    st = np.zeros(STATE_SIZE)
    st[CONTACT], st[HOLE], st[FIRST_LIFT] = 1.0, bu @ q, -1.0
    return a, st, f, t


@njit(cache=True, nogil=True)
def advance(M, C, K, g, bu, bt, omega_top, f_c, p, q, v, a, st, dt, n_steps, out_every, tol,
            max_iter, newton, bounce, qs, vs, fs, ts, cs, stored):
    """Advance the state (q, v, a and st, updated in place) by n_steps steps of dt, storing
    every out_every steps into qs, vs, fs, ts, cs from row ``stored`` on.

    Parameters
    ----------
    M, C, K : reduced matrices (n, n); g : constant reduced source (n,)
    bu, bt : rows of the basis at the bit's axial and rotation DOFs (n,)
    omega_top : imposed top speed Omega, rad/s; f_c : static bit reaction, N
    p : bit-rock constants (a1, a2, a3, a4, a5, e) and germ (G11, G12, G22) of (4-15)
    newton : Newton (True) or fixed point (False); bounce : unilateral contact (True) or stop
        at the first lift-off (False)

    Returns
    -------
    status (OK, LIFTED_OFF, NOT_CONVERGED), rows stored so far, time of the event
    (lift-off with ``bounce`` False, or failure; -1 otherwise)
    """
    n = q.size
    U = np.empty((n, 2))
    U[:, 0], U[:, 1] = bu, bt
    plan_dt = _step_matrices(M, C, K, g, U, f_c, dt)
    q1, v1, a1 = np.empty(n), np.empty(n), np.empty(n)
    contact = st[CONTACT] > 0.5
    f = t = 0.0
    full = 1 << MAX_HALVINGS   # a step in integer units, so sub-steps add up exactly
    for _ in range(n_steps):
        remaining, units, depth = full, full, 0
        while remaining > 0:
            units = min(units, remaining)
            h = dt * units / full
            km, kc, c0, ku, S = plan_dt if units == full else \
                _step_matrices(M, C, K, g, U, f_c, h)
            ok, f, t, it = _step(km, kc, c0, ku, S, U, omega_top, p, q, v, a, h, tol, max_iter,
                                 newton, contact, q1, v1, a1)
            st[ITERATIONS] += it
            if ok:
                switch = False
                now = st[TIME] + dt * (full - remaining + units) / full
                if contact and f > 0.0:          # the law would pull: the bit lifts off
                    if st[FIRST_LIFT] < 0.0:
                        st[FIRST_LIFT] = now
                    st[N_LIFT] += 1
                    if not bounce:  # the contact force has just fallen to zero
                        qs[stored], vs[stored], fs[stored], ts[stored] = q1, v1, 0.0, 0.0
                        cs[stored] = 1
                        q[:], v[:], a[:] = q1, v1, a1
                        st[TIME] = now
                        return LIFTED_OFF, stored + 1, now
                    contact, switch = False, True
                    st[HOLE] = _dot(bu, q1)
                elif not contact and _dot(bu, q1) >= st[HOLE]:    # back on the rock
                    contact, switch = True, True
                if switch:  # redo the step with the new contact state
                    ok, f, t, it = _step(km, kc, c0, ku, S, U, omega_top, p, q, v, a, h, tol,
                                         max_iter, newton, contact, q1, v1, a1)
                    st[ITERATIONS] += it
                    if not ok:
                        contact = not contact
            if ok:
                for i in range(n):
                    q[i], v[i], a[i] = q1[i], v1[i], a1[i]
                if contact:
                    st[HOLE] = max(st[HOLE], _dot(bu, q))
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
            qs[stored], vs[stored], fs[stored], ts[stored] = q, v, f, t
            cs[stored] = 1 if contact else 0
            stored += 1
    return OK, stored, -1.0
