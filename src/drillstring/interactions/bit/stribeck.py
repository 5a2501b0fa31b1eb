"""Static/kinetic friction torque with a Stribeck decay and a viscous term.

    T(omega) = B [T_k + (T_s - T_k) exp(-|omega| / omega_s)] Z(omega) + c_v omega,
    t_bit = -T

T_s, T_k: static and kinetic friction torques; omega_s: Stribeck speed (rad/s); c_v: viscous
coefficient (N m s/rad); Z(omega) = omega / sqrt(omega^2 + e^2) of (3-32) regularises
sign(omega) at zero speed.  Either constant torques (B = 1; T_s, T_k in N m: off-bottom
rotation, lab rigs) or proportional to the weight on bit (B = W = -f_bit, T_s = mu_s r,
T_k = mu_k r with an effective radius r).  Sources: the Stribeck curve as used for drill
strings by Brett (SPE Drilling Eng. 1992), Leine et al. (J. Vib. Acoust. 124, 2002), and the
exponential form of Armstrong-Helouvry's survey (Automatica 30, 1994).

exp(-|omega|/omega_s) has a kink at zero, but its product with Z (zero there) has a continuous
derivative, so the Jacobian is exact and continuous.  Axial law: the thesis' (3-31), with its
rate of penetration and lift-off (f_bit > 0: the bit leaves the rock, torque zero).
"""

from __future__ import annotations

import math

from numba import njit

from drillstring.interactions.bit.thesis import bit_force_torque

__all__ = ["torque_force"]


@njit(cache=True)
def torque_force(rop: float, omega: float, a1: float, a2: float, a3: float, e: float,
                 static: float, kinetic: float, omega_s: float, viscous: float,
                 on_wob: float):
    """f_bit (N) of (3-31) and t_bit (N m) at (rop m/s, omega rad/s), with the partial
    derivatives f, t, df/drop, df/domega, dt/drop, dt/domega.  ``on_wob`` 1: torques
    ``static``, ``kinetic`` per newton of weight on bit (m); 0: in N m."""
    f, _, fu, fw, _, _ = bit_force_torque(rop, omega, a1, a2, a3, 1.0, 1.0, e)
    w2e2 = omega * omega + e * e
    z = omega / math.sqrt(w2e2)
    dz = e * e / (w2e2 * math.sqrt(w2e2))
    ex = math.exp(-abs(omega) / omega_s)
    dex = -ex / omega_s if omega > 0.0 else (ex / omega_s if omega < 0.0 else 0.0)
    c = kinetic + (static - kinetic) * ex
    dc = (static - kinetic) * dex
    if on_wob != 0.0:
        b, db_u, db_w = -f, -fu, -fw
    else:
        b, db_u, db_w = 1.0, 0.0, 0.0
    t = -(b * c * z + viscous * omega)
    return f, t, fu, fw, -db_u * c * z, -(db_w * c * z + b * (dc * z + c * dz) + viscous)
