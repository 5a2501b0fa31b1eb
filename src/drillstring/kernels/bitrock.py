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


# Floors of the bit speeds in the random cross term, relative to a1 (m/s) and e (rad/s).
CROSS_FLOOR = 1e-3


@njit(cache=True)
def random_bit_force_torque(rop: float, omega: float, a1: float, a2: float, a3: float,
                            a4: float, a5: float, e: float, g11: float, g12: float, g22: float):
    """Random bit force and torque F = -L_b^T [G_b] L_b x_dot, Eqs. (4-12) to (4-15), with
    their partial derivatives.

    [A_b] = diag(-f/u_dot, -t/omega) (4-12) and L_b = diag(sqrt(A_11), sqrt(A_22)) give
        F_1 = G11 f - G12 k omega,   F_2 = G22 t - G12 k u_dot,   k = sqrt(A_11 A_22).
    [A_b] is positive definite only for u_dot > 0, omega > 0, f < 0, t < 0, and k grows like
    u_dot^(-1/2) or omega^(-1/2) towards its boundary.  Outside that region, and near it, the
    thesis is silent; here (docs/stochastic.md) A_11 and A_22 are taken as
    max(-f, 0)/max(u_dot, u_f) and max(-t, 0)/max(omega, w_f), u_f = 1e-3 a1, w_f = 1e-3 e:
    the diagonal part G11 f, G22 t applies everywhere, the cross term vanishes where the
    deterministic law stops pushing (f >= 0 or t >= 0) and stays bounded at stick.
    With G = I this is exactly :func:`bit_force_torque`.
    """
    f, t, fu, fw, tu, tw = bit_force_torque(rop, omega, a1, a2, a3, a4, a5, e)
    if g12 == 0.0:
        return g11 * f, g22 * t, g11 * fu, g11 * fw, g22 * tu, g22 * tw
    uf, wf = CROSS_FLOOR * a1, CROSS_FLOOR * e
    # A_11 = phi1 / psi1, A_22 = phi2 / psi2 and their derivatives (piecewise)
    phi1, dphi1_u, dphi1_w = (-f, -fu, -fw) if f < 0.0 else (0.0, 0.0, 0.0)
    psi1, dpsi1_u = (rop, 1.0) if rop > uf else (uf, 0.0)
    phi2, dphi2_u, dphi2_w = (-t, -tu, -tw) if t < 0.0 else (0.0, 0.0, 0.0)
    psi2, dpsi2_w = (omega, 1.0) if omega > wf else (wf, 0.0)
    A11, A22 = phi1 / psi1, phi2 / psi2
    dA11_u = dphi1_u / psi1 - phi1 * dpsi1_u / (psi1 * psi1)
    dA11_w = dphi1_w / psi1
    dA22_u = dphi2_u / psi2
    dA22_w = dphi2_w / psi2 - phi2 * dpsi2_w / (psi2 * psi2)
    k = math.sqrt(A11 * A22)
    if k > 0.0:
        dk_u = (dA11_u * A22 + A11 * dA22_u) / (2.0 * k)
        dk_w = (dA11_w * A22 + A11 * dA22_w) / (2.0 * k)
    else:
        dk_u = dk_w = 0.0
    F = g11 * f - g12 * k * omega
    T = g22 * t - g12 * k * rop
    return (F, T, g11 * fu - g12 * dk_u * omega, g11 * fw - g12 * (dk_w * omega + k),
            g22 * tu - g12 * (dk_u * rop + k), g22 * tw - g12 * dk_w * rop)
