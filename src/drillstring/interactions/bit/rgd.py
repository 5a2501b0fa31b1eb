"""The regenerative cutting law of Richard, Germay and Detournay (RGD, 2004, 2007).

A drag bit with N identical blades: each blade cuts the surface left by the blade ahead of it,
so the depth of cut per blade is set by the bit's axial position one blade passage earlier,

    d_n(t) = u(t) - S(theta(t) - 2 pi / N),   d = N d_n (per revolution),

S(theta) the hole-bottom profile (axial position of the surface against the unwrapped bit angle),
and the delay tau_n of the blade passage solves theta(t) - theta(t - tau_n) = 2 pi / N (state
dependent: it grows without bound in stick).  The forces are those of Detournay and Defourny
(1992) with the regenerative d, unilateral: a blade above the surface (d_n <= 0) neither cuts
nor rubs,

    W = zeta eps a d+ + W_f,  T = 1/2 eps a^2 d+ + 1/2 mu gamma a W_f Z(omega),
    W_f = sigma a l h(d) s+(u_dot),

d+ = max(d, 0); h(d) = d+/sqrt(d^2 + d_e^2) switches the wear-flat contact on with the cut and
s+(u_dot) = max(u_dot, 0)/sqrt(u_dot^2 + v_e^2) regularises the set-valued contact force (it acts
only while the bit goes down, as in RGD 2007).  Thesis signs: f_bit = -W, t_bit = -T <= 0, so
the law never pulls: the bit leaves the rock when its blades rise above the profile (d_n <= 0) and
the law itself brings it back; the driver's lift-off test (f_bit > 0) never fires.

The history is the profile S and the time of each passage, stored on a ring of M bins of angle
Delta theta covering two blade sectors (M Delta theta = 4 pi / N): the bin of theta is overwritten
one sector after it was read.  When the bit turns forwards over a bin the surface becomes
max(u, S(theta - 2 pi / N)) (a blade above the surface leaves it as it was); turning backwards
leaves the profile unchanged.  The law reads S at theta(t) - 2 pi/N by linear interpolation.
Within a Newmark step of size h (average acceleration) the position and angle at the end of
the step are u_n + h/2 (u_dot_n + u_dot) and theta_n + h/2 (omega_n + omega): the law of the
step's end speeds, with its exact Jacobian.
Both models keep the history the same way (their ``Regenerative`` bundles,
:mod:`drillstring.dynamics.kernels.newmark` and
:mod:`drillstring.dynamics.kernels.full_regenerative`):
:func:`begin_step` before each trial step, :func:`accept_bit` with the bit's rows of the basis
at each accepted one.

Layout of the law's vector p (:func:`drillstring.interactions.bit.laws.law_parameters`): the
constants c in p[10:21] (m, eps, zeta, sigma, l, mu, gamma, a, v_e, N, d_e), then the state
p[STATE:] = (h, u_n, u_dot_n, theta_n, omega_n, t_n, M, Delta theta) and the two rings.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "STATE",
    "H",
    "accept_bit",
    "advance_history",
    "begin_step",
    "depth_and_delay",
    "initial_history",
    "torque_force",
]

#: index of the state in p: h, u_n, u_dot_n, theta_n, omega_n, t_n, M, Delta theta; then rings
STATE = 21
H, U, V, THETA, OMEGA, TIME, BINS, DTHETA, RING = range(STATE, STATE + 9)


def initial_history(p: np.ndarray, bins_per_sector: int, u0: float, v0: float,
                    omega0: float) -> np.ndarray:
    """p with the RGD state appended: the bit at u0 (m), theta = 0, t = 0, moving at (v0 m/s,
    omega0 rad/s), on the profile of steady drilling at these speeds, S(theta) =
    u0 + v0 theta / omega0 for theta <= 0 (omega0 > 0 required), the passage times
    theta / omega0."""
    n_blades = p[19]
    m = 2 * bins_per_sector
    dth = 2 * math.pi / n_blades / bins_per_sector
    theta = -np.arange(m) * dth            # theta = 0 and the two sectors behind it
    k = np.mod(np.rint(theta / dth).astype(np.int64), m)
    ring_u, ring_t = np.empty(m), np.empty(m)
    ring_u[k], ring_t[k] = u0 + v0 * theta / omega0, theta / omega0
    return np.concatenate([p[:STATE], [0.0, u0, v0, 0.0, omega0, 0.0, float(m), dth],
                           ring_u, ring_t])


@njit(cache=True)
def _read(p, theta):
    """Profile S and passage time at angle theta (linear interpolation on the ring), and
    dS/dtheta."""
    m, dth = int(p[BINS]), p[DTHETA]
    x = theta / dth
    k0 = math.floor(x)
    w = x - k0
    i0, i1 = k0 % m, (k0 + 1) % m
    su0, su1 = p[RING + i0], p[RING + i1]
    st0, st1 = p[RING + m + i0], p[RING + m + i1]
    return su0 + w * (su1 - su0), st0 + w * (st1 - st0), (su1 - su0) / dth


@njit(cache=True)
def depth_and_delay(p, u, theta, t):
    """Depth of cut per blade d_n = u - S(theta - 2 pi/N) (m), the delay tau_n of the blade
    passage (s) and dS/dtheta at the lagged angle, for the bit at (u m, theta rad) at time t."""
    s, t_pass, ds = _read(p, theta - 2.0 * math.pi / p[19])
    return u - s, t - t_pass, ds


@njit(cache=True)
def advance_history(p, u1, v1, omega1, h):
    """Accept a step of size h ending at (u1 m, u_dot v1, omega1): the angle advances by
    h/2 (omega_n + omega1); every bin passed forwards gets the new surface
    max(u, S(theta - 2 pi/N)) (u interpolated along the step) and its passage time."""
    m, dth = int(p[BINS]), p[DTHETA]
    th0 = p[THETA]
    th1 = th0 + 0.5 * h * (p[OMEGA] + omega1)
    u0, t0 = p[U], p[TIME]
    if th1 > th0:
        lag = 2.0 * math.pi / p[19]
        k = math.floor(th0 / dth) + 1
        while k * dth <= th1:
            w = (k * dth - th0) / (th1 - th0)
            ub = u0 + w * (u1 - u0)
            s_prev = _read(p, k * dth - lag)[0]
            i = k % m
            p[RING + i] = ub if ub > s_prev else s_prev
            p[RING + m + i] = t0 + w * h
            k += 1
    p[U], p[V], p[THETA], p[OMEGA], p[TIME] = u1, v1, th1, omega1, t0 + h


@njit(cache=True)
def begin_step(p, h):
    """Store the size h (s) of the step about to be solved: the law integrates the bit's
    position and angle over it from the step's end speeds (:func:`torque_force`)."""
    p[H] = h


@njit(cache=True)
def accept_bit(p, axial, rotation, omega_top, q, v, h):
    """:func:`advance_history` for an accepted step of size h of a reduced model, whatever the
    model: the bit's u = axial . q (m), u_dot = axial . v and omega = omega_top + rotation . v
    (rad/s), ``axial`` and ``rotation`` the rows of its basis at the bit's axial and rotation
    DOFs (the lifting turns the bit at omega_top)."""
    u = v_u = w = 0.0
    for i in range(q.size):
        u += axial[i] * q[i]
        v_u += axial[i] * v[i]
        w += rotation[i] * v[i]
    advance_history(p, u, v_u, omega_top + w, h)


@njit(cache=True)
def torque_force(rop, omega, p):
    """f_bit = -W (N), t_bit = -T (N m) at the end of the step (p[H]) with end speeds
    (rop m/s, omega rad/s), and df/drop, df/domega, dt/drop, dt/domega."""
    eps, zeta, sigma, wear = p[11], p[12], p[13], p[14]
    mu, gamma, a, v_e, n_blades, d_e = p[15], p[16], p[17], p[18], p[19], p[20]
    h = p[H]
    e = p[5]
    u = p[U] + 0.5 * h * (p[V] + rop)
    theta = p[THETA] + 0.5 * h * (p[OMEGA] + omega)
    dn, _, ds = depth_and_delay(p, u, theta, p[TIME] + h)
    # d = N d_n; dd/drop = N h/2, dd/domega = -N dS/dtheta h/2
    d = n_blades * dn
    dd_u, dd_w = n_blades * 0.5 * h, -n_blades * ds * 0.5 * h
    if d <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    r = math.sqrt(d * d + d_e * d_e)
    hd, dhd = d / r, d_e * d_e / (r * r * r)
    if rop > 0.0:
        q = math.sqrt(rop * rop + v_e * v_e)
        sv, dsv = rop / q, v_e * v_e / (q * q * q)
    else:
        sv, dsv = 0.0, 0.0
    w_max = sigma * a * wear
    wf = w_max * hd * sv
    wf_u = w_max * (dhd * dd_u * sv + hd * dsv)
    wf_w = w_max * dhd * dd_w * sv
    w2e2 = omega * omega + e * e
    z = omega / math.sqrt(w2e2)
    dz = e * e / (w2e2 * math.sqrt(w2e2))
    kc, tc, k = zeta * eps * a, 0.5 * eps * a * a, 0.5 * mu * gamma * a
    f = -(kc * d + wf)
    t = -(tc * d + k * wf * z)
    return (f, t, -(kc * dd_u + wf_u), -(kc * dd_w + wf_w),
            -(tc * dd_u + k * wf_u * z), -(tc * dd_w + k * (wf_w * z + wf * dz)))
