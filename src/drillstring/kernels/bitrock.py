"""Bit-rock interaction law (3-30 to 3-32) as compiled scalar kernels.

This is the only place the law is written; :mod:`drillstring.forces.bitrock` exposes it to
Python and every integrator calls these functions.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def regularization(omega: float, e: float) -> float:
    """Z(omega) = omega / sqrt(omega^2 + e^2), Eq. (3-32)."""
    return omega / math.sqrt(omega * omega + e * e)


@njit(cache=True)
def bit_force_torque(rop: float, omega: float, a1: float, a2: float, a3: float, a4: float,
                     a5: float, e: float):
    """Axial force f_bit (N) and torque t_bit (N m) of the rock on the bit, Eq. (3-31),
    with their partial derivatives.

    f_bit = -rop / (a2 Z^2) + a3 omega / (a2 Z) - a1 / a2
    t_bit = -rop a4 Z^2 / omega - a5 Z

    1/Z^2 = 1 + e^2/omega^2, omega/Z = sqrt(omega^2 + e^2) and Z^2/omega = omega/(omega^2 + e^2)
    are evaluated in these forms, which stay finite except 1/Z^2 at omega = 0 (the bit cannot
    penetrate without turning: the axial dashpot 1/(a2 Z^2) becomes infinite).

    Returns
    -------
    f, t, df/drop, df/domega, dt/drop, dt/domega
    """
    w2e2 = omega * omega + e * e
    inv_z2 = w2e2 / (omega * omega) if omega != 0.0 else math.inf
    f = -rop * inv_z2 / a2 + a3 * math.sqrt(w2e2) / a2 - a1 / a2
    z = omega / math.sqrt(w2e2)
    z2_over_w = omega / w2e2
    t = -rop * a4 * z2_over_w - a5 * z
    df_drop = -inv_z2 / a2
    df_dw = (2.0 * rop * e * e / (omega * omega * omega) if omega != 0.0 else 0.0) / a2 \
        + a3 * z / a2
    dt_drop = -a4 * z2_over_w
    dt_dw = (-rop * a4 * (e * e - omega * omega) / (w2e2 * w2e2)
             - a5 * e * e / (w2e2 * math.sqrt(w2e2)))
    return f, t, df_drop, df_dw, dt_drop, dt_dw
