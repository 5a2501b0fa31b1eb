"""Friction between the string and the wall along a deviated well: a regularised 2D Coulomb
law with a static-to-kinetic (Stribeck) transition, compiled.

At a node lying on the wall with the normal force N (N, from the static torque and drag,
:func:`drillstring.fem.torque_drag.node_normal_forces`), the sliding velocity of the contact
point is w = (u', r theta_x'): the axial speed and the circumferential speed of the contact
radius r.  The friction force opposes it, split by its direction as in a 2D Coulomb law,

    F = -mu(s) N w / s,     s = sqrt(|w|^2 + eps^2),
    mu(s) = mu_k + (mu_s - mu_k) exp(-s / v_s),

so the axial force is F_0 and the torque on the node r F_1.  eps (m/s) regularises the
direction at rest (the law is a steep viscous one, slope mu_s N / eps, for |w| << eps:
"sticking" is a creep at speeds of order eps |F| / (mu_s N)); v_s (m/s) is the Stribeck speed
of the decay from mu_s to mu_k (Armstrong-Helouvry, Automatica 30, 1994; as in Aarsnes &
Shor, J. Petrol. Sci. Eng. 163, 2018, with a smooth exponential instead of their switch).
With eps << v_s the coefficient at rest is mu(eps) ~ mu_s; with mu_s = mu_k the law is the
regularised Coulomb law of the soft-string torque and drag (rotating: all the friction goes
to the torque, mu N r).

The Jacobian, with ds/dw = w / s,

    dF/dw = -N [ (mu/s) I + (mu'(s)/s - mu/s^2) w w^T / s ],   mu'(s) = -(mu_s - mu_k)/v_s
                                                                         exp(-s / v_s),

is continuous (s >= eps > 0): the Newton step of
:mod:`drillstring.dynamics.kernels.along_string` uses it exactly
(:mod:`drillstring.dynamics.kernels.along_string_loads`).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["wall_friction"]


@njit(cache=True)
def wall_friction(u_dot: float, w_dot: float, normal: float, mu_k: float, mu_s: float,
                  eps: float, v_s: float):
    """Friction force on one node against its sliding velocity (u_dot, w_dot) (m/s: axial,
    circumferential r theta_x'), and its Jacobian (module docstring).

    Parameters
    ----------
    normal : the node's normal force N, N
    mu_k, mu_s : kinetic and static friction coefficients, -
    eps : regularisation speed, m/s (> 0); v_s : Stribeck speed, m/s (> 0)

    Returns
    -------
    f_u, f_w (N), df_u/du_dot, df_u/dw_dot, df_w/du_dot, df_w/dw_dot (N s/m; symmetric)
    """
    s = math.sqrt(u_dot * u_dot + w_dot * w_dot + eps * eps)
    inv_s, inv_v = 1.0 / s, 1.0 / v_s           # two divisions (the dynamics' hot path)
    ex = math.exp(-s * inv_v)
    mu = mu_k + (mu_s - mu_k) * ex
    dmu = -(mu_s - mu_k) * inv_v * ex
    a = mu * inv_s                              # F = -N a w
    b = (dmu - a) * inv_s * inv_s               # d a / dw = b w = (mu'/s - mu/s^2) w / s
    fu, fw = -normal * a * u_dot, -normal * a * w_dot
    duu = -normal * (a + b * u_dot * u_dot)
    duw = -normal * b * u_dot * w_dot
    dww = -normal * (a + b * w_dot * w_dot)
    return fu, fw, duu, duw, duw, dww
