"""Impact and rubbing of the string against the borehole wall (3-27, 3-28), compiled.

This is the only place the contact law is written; the full-model integrator
(:mod:`drillstring.dynamics.kernels.interface`, :mod:`drillstring.dynamics.kernels.full`) calls
it per node.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def wall_contact(v: float, w: float, clearance: float, k_ip: float, mu_ip: float,
                 r_out: float, spin_sign: float):
    """Wall force (F_y, F_z) (N) and rubbing torque T_x (N m) on one node, with derivatives.

    Impact (3-27): F = -1_ip(r) k_ip (r - c) (v, w) / r with r = sqrt(v^2 + w^2) and the
    clearance c = R_ch - R_o; rubbing (3-28): T_x = -1_ip(r) mu_ip F_n R_o sign(theta_x dot),
    F_n = k_ip (r - c).  ``spin_sign`` is sign(theta_x dot) (+1 or -1), held fixed within a time
    step (its derivative is zero almost everywhere).

    Returns
    -------
    fy, fz, tx, dfy/dv, dfy/dw, dfz/dv, dfz/dw, dtx/dv, dtx/dw
    """
    r = math.sqrt(v * v + w * w)
    if r <= clearance:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    ratio = clearance / r
    s = 1.0 - ratio                      # (r - c) / r
    c3 = ratio / (r * r)                 # c / r^3
    fy, fz = -k_ip * s * v, -k_ip * s * w
    dyv = -k_ip * (s + c3 * v * v)
    dyw = -k_ip * c3 * v * w
    dzw = -k_ip * (s + c3 * w * w)
    torque_per_fn = -mu_ip * r_out * spin_sign
    fn = k_ip * (r - clearance)
    return (fy, fz, torque_per_fn * fn, dyv, dyw, dyw, dzw,
            torque_per_fn * k_ip * v / r, torque_per_fn * k_ip * w / r)
