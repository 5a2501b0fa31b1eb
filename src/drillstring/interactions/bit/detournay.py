"""Cutting plus frictional contact: the bit law of Detournay and Defourny (1992).

A drag (PDC) bit of radius a removes a depth of cut d per revolution; the weight W and the
torque T on the bit each add a cutting part and a frictional-contact part on the wear flats:

    W = W_c + W_f,   W_c = zeta eps a d,        W_f = sigma a l              (DD92 Eq. 4)
    T = T_c + T_f,   T_c = 1/2 eps a^2 d,       T_f = 1/2 mu gamma a W_f

eps: intrinsic specific energy (Pa); zeta: ratio of the cutting forces (-); sigma: contact
strength (Pa); l: total wear-flat length (m); mu: friction coefficient (-); gamma: bit
constant of the contact torque (-).  Sources: Detournay E., Defourny P., Int. J. Rock Mech.
Min. Sci. 29 (1992) 13-23; Richard T., Germay C., Detournay E., J. Sound Vib. 305 (2007)
432-456 (the drill-string use, with a regenerative d: see the ``rgd`` law of the docs).

In the model the bit has its speeds, not an imposed weight: the depth of cut per revolution is
d = 2 pi u_dot / omega, regularised as the thesis regularises its DOC (3-31, 3-32),

    d = 2 pi u_dot omega / (omega^2 + e^2)    (-> 2 pi u_dot / omega when e -> 0),

and the contact force, which the set-valued law makes any value in [0, sigma a l] at
u_dot = 0 and sigma a l when the bit goes down, is regularised with a speed v_e:
W_f = sigma a l u_dot / sqrt(u_dot^2 + v_e^2).  The contact torque turns with the bit:
T_f = 1/2 mu(omega) gamma a W_f Z(omega), Z of (3-32); the optional velocity weakening
mu(omega) = mu (1 + kappa exp(-(omega/omega_w)^2)) raises the friction at low speed
(kappa = 0: none, DD92).  Thesis signs: f_bit = -W, t_bit = -T.  Lift-off: when the bit
goes up (u_dot < 0) or turns backwards the law would pull (f_bit > 0) and the bit leaves the
rock (the driver's unilateral contact).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["depth_of_cut", "torque_force"]


@njit(cache=True)
def depth_of_cut(rop: float, omega: float, e: float):
    """Depth of cut per revolution d = 2 pi rop omega / (omega^2 + e^2), m, and its
    derivatives dd/drop, dd/domega."""
    w2e2 = omega * omega + e * e
    return (2.0 * math.pi * rop * omega / w2e2, 2.0 * math.pi * omega / w2e2,
            2.0 * math.pi * rop * (e * e - omega * omega) / (w2e2 * w2e2))


@njit(cache=True)
def torque_force(rop: float, omega: float, e: float, eps: float, zeta: float, sigma: float,
                 wear: float, mu: float, gamma: float, radius: float, v_e: float,
                 kappa: float, omega_w: float):
    """f_bit = -W (N) and t_bit = -T (N m) at (rop m/s, omega rad/s), with the partial
    derivatives f, t, df/drop, df/domega, dt/drop, dt/domega."""
    d, dd_u, dd_w = depth_of_cut(rop, omega, e)
    wc = zeta * eps * radius
    tc = 0.5 * eps * radius * radius
    r2 = math.sqrt(rop * rop + v_e * v_e)
    s = rop / r2
    ds = v_e * v_e / (r2 * r2 * r2)
    w_max = sigma * radius * wear
    wf = w_max * s
    w2e2 = omega * omega + e * e
    z = omega / math.sqrt(w2e2)
    dz = e * e / (w2e2 * math.sqrt(w2e2))
    ex = math.exp(-(omega / omega_w) ** 2)
    mu_w = mu * (1.0 + kappa * ex)
    dmu = -mu * kappa * ex * 2.0 * omega / (omega_w * omega_w)
    k = 0.5 * gamma * radius
    f = -(wc * d + wf)
    t = -(tc * d + k * mu_w * wf * z)
    return (f, t, -(wc * dd_u + w_max * ds), -wc * dd_w,
            -(tc * dd_u + k * mu_w * z * w_max * ds),
            -(tc * dd_w + k * wf * (dmu * z + mu_w * dz)))
