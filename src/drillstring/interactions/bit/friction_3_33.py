"""The friction-type bit torque of Eq. (3-33), paired with the thesis' axial law (3-31).

    t_bit = mu_bit f_bit [tanh(omega_bit) + alpha1 omega_bit / (1 + alpha2 omega_bit^2)]   (3-33)

The thesis quotes (3-33) from [101, 55] (Navarro-Lopez and Suarez; Khulief et al.), where the
bit cannot move axially and the weight on bit is imposed; it is compared with (3-31) in
Fig. 3.9 at f_bit = -100 kN, alpha1 = alpha2 = 1, mu_bit = 0.04.  The speed enters tanh and the
velocity-weakening term in rad/s (the printed form; alpha1 in s/rad, alpha2 in s^2/rad^2).

Axial law: the thesis' (3-31), f_bit = -u_dot/(a2 Z^2) + a3 omega/(a2 Z) - a1/a2, so that the
model keeps its axial degree of freedom, its rate of penetration and its lift-off (f_bit > 0:
the law would pull, the bit leaves the rock).  tanh(omega) is smooth at omega = 0: no other
regularisation is needed.  Signs as in the thesis: f_bit < 0 pushes the bit up, and then
t_bit < 0 resists a forward rotation.
"""

from __future__ import annotations

import math

from numba import njit

from drillstring.interactions.bit.thesis import bit_force_torque

__all__ = ["speed_function", "torque_force"]


@njit(cache=True)
def speed_function(omega: float, alpha1: float, alpha2: float):
    """g(omega) = tanh(omega) + alpha1 omega / (1 + alpha2 omega^2) of (3-33), and dg/domega."""
    th = math.tanh(omega)
    den = 1.0 + alpha2 * omega * omega
    g = th + alpha1 * omega / den
    dg = 1.0 - th * th + alpha1 * (1.0 - alpha2 * omega * omega) / (den * den)
    return g, dg


@njit(cache=True)
def torque_force(rop: float, omega: float, a1: float, a2: float, a3: float, e: float,
                 mu_bit: float, alpha1: float, alpha2: float):
    """f_bit (N) of (3-31) and t_bit (N m) of (3-33) at (rop m/s, omega rad/s), with the
    partial derivatives f, t, df/drop, df/domega, dt/drop, dt/domega."""
    f, _, fu, fw, _, _ = bit_force_torque(rop, omega, a1, a2, a3, 1.0, 1.0, e)
    g, dg = speed_function(omega, alpha1, alpha2)
    t = mu_bit * f * g
    return f, t, fu, fw, mu_bit * g * fu, mu_bit * (fw * g + f * dg)
